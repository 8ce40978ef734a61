//! `wec validate` spawned as users run it: both models side by side in one report, the
//! plots written and the command exits 0; overrides of unknown keys or of keys the protocol sets exit 2
//! and leave no report behind; `--experiments` writes the identification tests' plan, whose
//! simulated spin-down gives back the clutch drag it was run with.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::approx_constant)]

use std::path::Path;

mod common;

use common::wec;

fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn validate_writes_both_reports_and_the_plots() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v");
    let (code, stdout, stderr) = wec(&["validate", "--out", path_str(&out)]);
    assert_eq!(code, 0, "stdout:\n{stdout}\nstderr:\n{stderr}");
    for f in [
        "validation.json",
        "validation.md",
        "displacement.svg",
        "energy.svg",
        "mass.svg",
        "tilt.svg",
        "loss_breakdown.svg",
    ] {
        let p = out.join(f);
        assert!(p.is_file(), "{f} is missing");
        assert!(
            stdout.contains(path_str(&p)),
            "stdout does not say where {f} is"
        );
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("validation.json")).unwrap())
            .unwrap();
    let c_d = v["drag_coefficient"].as_f64().unwrap();
    assert_eq!(v["observations"], v["models"]["lumped"]["observations"]);
    for model in ["lumped", "multibody"] {
        let obs = v["models"][model]["observations"].as_array().unwrap();
        assert_eq!(obs.len(), 18, "{model}");
        for o in obs {
            for key in ["name", "measured", "twin", "tolerance", "pass"] {
                assert!(o.get(key).is_some(), "{key} missing in {o}");
            }
            assert!(o["pass"].is_boolean());
        }
        assert_eq!(v["tilt_trend"][model].as_array().unwrap().len(), 8);
        assert!(v["loss_breakdown"][model]["items"].is_array());
    }
    for p in v["parameters"].as_array().unwrap() {
        assert_eq!(p["bounds"].as_array().unwrap().len(), 2, "{p}");
        assert!(p["interval"].is_null(), "{p}");
    }
    for key in [
        "calibration",
        "mass_test",
        "runs",
        "record_s",
        "tolerance_basis",
        "sensitivity",
        "model",
        "plots",
    ] {
        assert!(v.get(key).is_some(), "{key} missing");
    }
    // Without --calibrate there is no calibrated.toml, without --experiments no plan.
    assert!(!out.join("calibrated.toml").exists());
    assert!(!out.join("experiments.json").exists());
    assert!(!out.join("experiments.md").exists());
    // The identifiability: one verdict per fitted parameter, one row per χ² term.
    let id = &v["identifiability"];
    let n_terms = v["calibration"]["terms"].as_array().unwrap().len();
    assert_eq!(id["sensitivities"].as_array().unwrap().len(), n_terms);
    let verdicts = id["verdicts"].as_array().unwrap();
    assert_eq!(verdicts.len(), id["parameters"].as_array().unwrap().len());
    for verdict in verdicts {
        let text = verdict["verdict"].as_str().unwrap();
        assert!(
            ["identified", "weakly identified", "not identified"].contains(&text),
            "{verdict}"
        );
    }
    // The markdown carries both models side by side and C_d.
    let md = std::fs::read_to_string(out.join("validation.md")).unwrap();
    assert!(md
        .contains("| # | observation | measured | tolerance | lumped | pass | multibody | pass |"));
    assert!(md.contains("## Tilt trend") && md.contains("## Loss breakdown"));
    assert!(md.contains("## Identifiability of the calibration"));
    assert!(md.contains(&format!("C_d = **{c_d:.4}**")), "{md}");
    let rows = md
        .lines()
        .filter(|l| l.starts_with("| ") && l.contains(" | "))
        .count();
    assert!(rows > 16);
    // The plots are SVG documents with one panel per wave case.
    let svg = std::fs::read_to_string(out.join("displacement.svg")).unwrap();
    assert!(svg.starts_with("<svg"));
    for case in ["case 1:", "case 2:", "case 3:"] {
        assert!(svg.contains(case), "displacement.svg has no panel {case}");
    }
    // No temporary files are left.
    for e in std::fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        assert!(!name.ends_with(".partial"), "{name}");
    }
}

#[test]
fn unknown_key_exits_2_and_names_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v");
    let (code, _, stderr) = wec(&[
        "validate",
        "--out",
        path_str(&out),
        "--set",
        "buoy.colour_m=3",
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("buoy.colour_m"), "{stderr}");
    assert!(!out.join("validation.json").exists());
    assert!(!out.join("validation.md").exists());
}

#[test]
fn protocol_keys_exit_2() {
    for set in [
        "pto.load_coefficient=0.3",
        "buoy.mass_kg=100",
        "wave.height_m=0.2",
    ] {
        let dir = tempfile::tempdir().unwrap();
        let (code, _, stderr) = wec(&["validate", "--out", path_str(dir.path()), "--set", set]);
        assert_eq!(code, 2, "{set}: {stderr}");
        let key = set.split('=').next().unwrap();
        assert!(stderr.contains(key), "{set}: {stderr}");
    }
}

#[test]
fn an_unknown_model_is_bad_input_naming_the_models() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, stderr) = wec(&[
        "validate",
        "--model",
        "rigid",
        "--out",
        path_str(dir.path()),
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("lumped") && stderr.contains("multibody"),
        "{stderr}"
    );
}

#[test]
fn experiments_write_the_plan_and_recover_the_clutch_drag() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v");
    let (code, stdout, stderr) = wec(&[
        "validate",
        "--model",
        "lumped",
        "--experiments",
        "--out",
        path_str(&out),
        "--set",
        "pto.losses.clutch_drag_torque_n_m=0.03",
    ]);
    assert_eq!(code, 0, "stdout:\n{stdout}\nstderr:\n{stderr}");
    for f in ["experiments.json", "experiments.md", "validation.json"] {
        assert!(out.join(f).is_file(), "{f} is missing");
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("experiments.json")).unwrap())
            .unwrap();
    let est = &v["spin_down_estimates"][0];
    assert_eq!(est["model"], "lumped");
    assert_eq!(est["true_clutch_drag_n_m"].as_f64().unwrap(), 0.03);
    let recovered = est["fit"]["clutch_drag_n_m"].as_f64().unwrap();
    assert!((recovered - 0.03).abs() <= 0.05 * 0.03, "{recovered}");
    let names: Vec<&str> = v["experiments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["name"].as_str().unwrap())
        .collect();
    assert_eq!(names.len(), 4, "{names:?}");
    assert!(names[0].contains("spin-down") && names[1].contains("decay"));
    assert!(names[2].contains("tilt") && names[3].contains("efficiency"));
    // The spin-down's sensitivity to the clutch drag: 10 % of its range, 0.005 N·m,
    // changes the deceleration by 2·0.005/(k_g·I_fl) = 0.01/(4·0.175) rad/s².
    let s = &v["experiments"][0]["sensitivities"][1];
    assert_eq!(s["quantity"], "deceleration");
    let expected = 0.01 / (4.0 * 0.175);
    let got = s["signal_change"].as_f64().unwrap();
    assert!((got - expected).abs() < 0.02 * expected, "{s}");
    assert!((s["resolution"].as_f64().unwrap() - 0.5 * got.abs()).abs() < 1e-12);
    let md = std::fs::read_to_string(out.join("experiments.md")).unwrap();
    assert!(
        md.contains("## Clutch drag from the simulated spin-down"),
        "{md}"
    );
}

#[test]
fn a_negative_initial_flywheel_speed_exits_2_and_names_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v");
    let (code, _, stderr) = wec(&[
        "validate",
        "--experiments",
        "--out",
        path_str(&out),
        "--set",
        "pto.initial_flywheel_speed_rad_s=-1",
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("pto.initial_flywheel_speed_rad_s"),
        "{stderr}"
    );
    assert!(!out.join("experiments.json").exists());
    assert!(!out.join("validation.json").exists());
}
