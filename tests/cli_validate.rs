//! `wec validate` spawned as users run it: both models side by side in one report, the
//! plots written and the command exits 0; overrides of unknown keys or of keys the protocol sets exit 2
//! and leave no report behind.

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
        assert_eq!(obs.len(), 16, "{model}");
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
    // Without --calibrate there is no calibrated.toml.
    assert!(!out.join("calibrated.toml").exists());
    // The markdown carries both models side by side and C_d.
    let md = std::fs::read_to_string(out.join("validation.md")).unwrap();
    assert!(md
        .contains("| # | observation | measured | tolerance | lumped | pass | multibody | pass |"));
    assert!(md.contains("## Tilt trend") && md.contains("## Loss breakdown"));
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
