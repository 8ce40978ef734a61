//! `wec compare` spawned as users run it.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::process::Command;

#[test]
fn compare_writes_both_summaries_and_their_differences() {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let t = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_wec"))
        .args([
            "compare",
            "assets/scenarios/thesis/ch3-case2.toml",
            "--set",
            "simulation.duration_s=20",
            "--set",
            "simulation.window_s=8",
            "--out",
        ])
        .arg(t.path())
        .current_dir(&repo)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(t.path().join("compare.json")).unwrap())
            .unwrap();
    assert_eq!(v["lumped"]["model"], "lumped");
    assert_eq!(v["multibody"]["model"], "multibody");
    // The figure, SVG and PNG, with the ledgers' waterfall: both models' excitation bars.
    let svg = std::fs::read_to_string(t.path().join("compare.svg")).unwrap();
    assert!(svg.contains("where the excitation work of the window goes"));
    let png = std::fs::read(t.path().join("compare.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let de = v["generated_energy_rel_diff"].as_f64().unwrap();
    let da = v["buoy_amplitude_rel_diff"].as_f64().unwrap();
    assert!(de.abs() < 0.02 && da.abs() < 0.02, "{de} {da}");
    assert!(
        v["multibody"]["multibody"]["peak_rack_mesh_force_n"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    assert!(t.path().join("multibody/timeseries.csv").exists());
    let mech = std::fs::read_to_string(t.path().join("multibody/mechanism.csv")).unwrap();
    assert!(mech.starts_with("time_s,rack_mesh_up_force_n"));
    assert_eq!(mech.lines().count(), 1 + 2001);
    assert!(!t.path().join("lumped/mechanism.csv").exists());
    // A negative backlash is bad input.
    let out = Command::new(env!("CARGO_BIN_EXE_wec"))
        .args([
            "compare",
            "assets/scenarios/thesis/ch3-case2.toml",
            "--set",
            "pto.backlash_m=-1",
            "--out",
        ])
        .arg(t.path().join("bad"))
        .current_dir(&repo)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("pto.backlash_m"));
}

/// `--against` compares one model with itself under other settings: the inertia
/// controller on (as given) and off.
#[test]
fn compare_against_runs_one_model_with_two_settings() {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let t = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_wec"))
        .args([
            "compare",
            "assets/scenarios/thesis/ch4-regular-case2.toml",
            "--against",
            "control.inertia.enabled=false",
            "--out",
        ])
        .arg(t.path())
        .current_dir(&repo)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(t.path().join("compare.json")).unwrap())
            .unwrap();
    assert_eq!(v["base"]["model"], "lumped");
    assert_eq!(v["against"]["model"], "lumped");
    // Without the controller the buoy takes less energy.
    assert!(v["generated_energy_rel_diff"].as_f64().unwrap() < -0.05);
    let header = std::fs::read_to_string(t.path().join("base/timeseries.csv")).unwrap();
    assert!(header
        .lines()
        .next()
        .unwrap()
        .contains("supplementary_mass_kg"));
    // The controlled and uncontrolled responses and the controller's trajectories.
    let svg = std::fs::read_to_string(t.path().join("control.svg")).unwrap();
    for title in [
        "buoy displacement",
        "generated energy",
        "base: supplementary mass (HFW-EHA)",
        "base: EHA motor and chamber fill",
        "base: EHA chamber pressures",
    ] {
        assert!(svg.contains(title), "control.svg lacks {title}");
    }
    assert!(
        !svg.contains("against: supplementary mass"),
        "the uncontrolled run has no HFW"
    );
}
