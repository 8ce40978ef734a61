//! `wec hydro inspect` spawned as users run it: the JSON shape, interpolation, and exit
//! code 2 with a clear message on bad input.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::approx_constant)]

mod common;

use common::wec;

#[test]
fn inspect_out_file_prints_the_documented_shape() {
    let (code, stdout, stderr) = wec(&[
        "hydro",
        "inspect",
        "assets/reference/wamit/sphere_deep.out",
        "--omega",
        "1.0",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    for key in [
        "omega_rad_s",
        "draft_m",
        "depth_m",
        "source",
        "hydrostatic_stiffness_n_m",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["depth_m"], "inf");
    for mode in ["heave", "surge"] {
        for key in [
            "added_mass_kg",
            "damping_n_s_m",
            "excitation_n_per_m",
            "excitation_phase_rad",
            "added_mass_inf_kg",
            "state_space_order",
            "state_space_fit_error",
        ] {
            assert!(v[mode].get(key).is_some(), "missing {mode}.{key}");
        }
    }
    // C33 = 78.531 ρ g L² with ρ = 1000, g = 9.81 from the file.
    let c33 = v["hydrostatic_stiffness_n_m"].as_f64().unwrap();
    assert!((c33 - 78.531 * 9810.0).abs() < 1e-6 * c33);
}

#[test]
fn inspect_interpolates_between_table_frequencies() {
    // sphere_deep has periods 6.2832 s (ω = 1.0000) and 5.9840 s (ω = 1.0500) neighbours;
    // halfway the damping is the mean of the two rows.
    let get = |w: &str| {
        let (code, out, err) = wec(&[
            "hydro",
            "inspect",
            "assets/reference/wamit/sphere_deep.out",
            "--omega",
            w,
        ]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        v["heave"]["added_mass_kg"].as_f64().unwrap()
    };
    let (a0, a1) = (get("1.0"), get("1.05"));
    let mid = get("1.025");
    assert!(
        (mid - 0.5 * (a0 + a1)).abs() < 1e-3 * mid.abs(),
        "{a0} {mid} {a1}"
    );
}

#[test]
fn inspect_bad_input_exits_2_with_a_message() {
    let cases: [(&[&str], &str); 5] = [
        (
            &["hydro", "inspect", "no/such/database", "--omega", "1"],
            "no/such/database",
        ),
        (
            &["hydro", "inspect", "assets/reference/wamit/sphere_deep.out"],
            "--omega",
        ),
        (
            &[
                "hydro",
                "inspect",
                "assets/reference/wamit/sphere_deep.out",
                "--omega",
                "99",
            ],
            "outside the database",
        ),
        (
            &[
                "hydro",
                "inspect",
                "assets/reference/wamit/sphere_deep.out",
                "--omega",
                "1",
                "--set",
                "buoy.colour=red",
            ],
            "buoy.colour",
        ),
        (
            &[
                "hydro",
                "inspect",
                "assets/reference/wamit/sphere_deep.out",
                "--omega",
                "1",
                "--set",
                "water.density_kg_m3=-5",
            ],
            "water.density_kg_m3",
        ),
    ];
    for (args, needle) in cases {
        let (code, _, stderr) = wec(args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}
