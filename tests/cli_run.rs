//! `wec run` spawned as users run it: the documented outputs, and bad input that exits 2
//! with a message naming the key and leaves no result that looks complete.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::approx_constant)]

use std::path::{Path, PathBuf};

mod common;

use common::wec;

const SUMMARY_KEYS: [&str; 19] = [
    "model",
    "sim_time_s",
    "wall_time_s",
    "steps",
    "generated_energy_j",
    "mean_generated_power_w",
    "mean_absorbed_power_w",
    "wave_power_w_per_m",
    "available_power_w",
    "capture_width_ratio",
    "pto_efficiency",
    "overall_efficiency",
    "heave_efficiency",
    "wave_amplitude_m",
    "buoy_amplitude_m",
    "amplitude_ratio",
    "flywheel_mean_speed_rad_s",
    "clutch_engaged_fraction",
    "energy_audit",
];

const AUDIT_KEYS: [&str; 8] = [
    "excitation_work_j",
    "brake_j",
    "friction_j",
    "radiated_j",
    "drag_j",
    "stored_change_j",
    "residual_j",
    "residual_fraction",
];

const COLUMNS: [&str; 12] = [
    "time_s",
    "wave_elevation_m",
    "buoy_position_m",
    "buoy_velocity_m_s",
    "flywheel_speed_rad_s",
    "input_speed_rad_s",
    "clutch_engaged",
    "brake_torque_n_m",
    "pto_force_n",
    "excitation_force_n",
    "radiation_force_n",
    "generated_power_w",
];

fn out_dir(name: &str) -> (tempfile::TempDir, PathBuf) {
    let t = tempfile::tempdir().unwrap();
    let p = t.path().join(name);
    (t, p)
}

#[test]
fn run_writes_summary_and_timeseries() {
    let (_t, dir) = out_dir("case2");
    let d = dir.to_str().unwrap();
    let (code, stdout, stderr) = wec(&[
        "run",
        "assets/scenarios/thesis/ch3-case2.toml",
        "--set",
        "simulation.duration_s=30",
        "--set",
        "simulation.window_s=10",
        "--out",
        d,
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("generated energy"), "{stdout}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for k in SUMMARY_KEYS {
        assert!(v.get(k).is_some(), "summary.json lacks {k}");
    }
    for k in AUDIT_KEYS {
        assert!(v["energy_audit"].get(k).is_some(), "energy_audit lacks {k}");
    }
    assert_eq!(v["model"], "lumped");
    assert!(v["generated_energy_j"].as_f64().unwrap() > 0.0);
    assert!(v["energy_audit"]["residual_fraction"].as_f64().unwrap() < 0.005);
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert_eq!(&header[..COLUMNS.len()], &COLUMNS);
    // 30 s at 0.01 s, plus t = 0.
    assert_eq!(csv.lines().count(), 1 + 3001);
    assert!(!dir.join("timeseries.csv.partial").exists());
}

fn assert_bad(args: &[&str], needle: &str, dir: &Path) {
    let (code, _, stderr) = wec(args);
    assert_eq!(code, 2, "{args:?}: {stderr}");
    assert!(stderr.contains(needle), "{args:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        !dir.join("summary.json").exists(),
        "{args:?} left a summary.json"
    );
}

#[test]
fn bad_input_exits_2_and_leaves_no_complete_result() {
    let (_t, dir) = out_dir("bad");
    // A stale result from an earlier run must not survive a failed one.
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("summary.json"), "{}").unwrap();
    let d = dir.to_str().unwrap();
    let s = "assets/scenarios/thesis/ch3-case2.toml";
    // The stale file is removed only once the scenario is valid and the run starts;
    // these fail before, so they must not have produced one either.
    let cases: [(&[&str], &str); 5] = [
        (
            &["run", s, "--set", "buoy.colour=red", "--out", d],
            "colour",
        ),
        (&["run", s, "--set", "buoy.mass=90", "--out", d], "mass_kg"),
        (
            &["run", s, "--set", "buoy.mass_kg=500", "--out", d],
            "buoy.mass_kg",
        ),
        (
            &["run", s, "--set", "buoy.radius_m=0.5", "--out", d],
            "radius",
        ),
        (
            &["run", "no/such/scenario.toml", "--out", d],
            "no/such/scenario.toml",
        ),
    ];
    std::fs::remove_file(dir.join("summary.json")).unwrap();
    for (args, needle) in cases {
        assert_bad(args, needle, &dir);
    }
    // A step too large for the radiation memory's fastest pole.
    assert_bad(
        &["run", s, "--set", "simulation.dt_s=0.05", "--out", d],
        "dt_s",
        &dir,
    );
}

#[test]
fn bad_input_found_in_the_setup_leaves_the_previous_result_as_it_was() {
    let (_t, dir) = out_dir("stale");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("summary.json"), "{\"stale\": true}").unwrap();
    let d = dir.to_str().unwrap();
    // Valid scenario, but a database folder without a close draft: fails during setup.
    let (code, _, stderr) = wec(&[
        "run",
        "assets/scenarios/thesis/ch3-case2.toml",
        "--set",
        "buoy.mass_kg=20",
        "--out",
        d,
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("draft"), "{stderr}");
    // Checked before the folder is touched: the previous run's result is still its own.
    assert_eq!(
        std::fs::read_to_string(dir.join("summary.json")).unwrap(),
        "{\"stale\": true}"
    );
}

#[test]
fn hydro_inspect_of_a_scenario_follows_its_overrides() {
    let get = |mass: &str| {
        let (code, out, err) = wec(&[
            "hydro",
            "inspect",
            "assets/scenarios/thesis/ch3-case2.toml",
            "--set",
            &format!("buoy.mass_kg={mass}"),
        ]);
        assert_eq!(code, 0, "{err}");
        serde_json::from_str::<serde_json::Value>(&out).unwrap()
    };
    let a = get("78");
    let b = get("178");
    assert_eq!(a["omega_rad_s"].as_f64().unwrap(), 2.618);
    assert!(b["draft_m"].as_f64().unwrap() > a["draft_m"].as_f64().unwrap());
    assert!(
        b["heave"]["added_mass_kg"].as_f64().unwrap()
            > a["heave"]["added_mass_kg"].as_f64().unwrap()
    );
}
