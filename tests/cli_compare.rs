//! `wec compare` spawned as users run it.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::process::Command;

/// `wec compare` of chapter 3's case 2 for 20 s (an 8 s window) with `extra` arguments,
/// into `out`.
fn short_compare(extra: &[&str], out: &std::path::Path) -> std::process::Output {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    Command::new(env!("CARGO_BIN_EXE_wec"))
        .args([
            "compare",
            "assets/scenarios/thesis/ch3-case2.toml",
            "--set",
            "simulation.duration_s=20",
            "--set",
            "simulation.window_s=8",
        ])
        .args(extra)
        .arg("--out")
        .arg(out)
        .current_dir(&repo)
        .output()
        .unwrap()
}

#[test]
fn compare_writes_both_summaries_and_their_differences() {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let t = tempfile::tempdir().unwrap();
    let out = short_compare(&[], t.path());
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

/// With backlash, every impact and engagement of the multibody run is priced: the
/// comparison's totals, periods, histograms and the run's events.csv all hold the
/// window's coupling loss, within 1 %, and its counts.
#[test]
fn compare_prices_the_impacts_and_engagements() {
    let t = tempfile::tempdir().unwrap();
    let out = short_compare(&["--set", "pto.backlash_m=0.001"], t.path());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("of it, impacts"), "{stdout}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(t.path().join("compare.json")).unwrap())
            .unwrap();
    let p = &v["priced_events"]["multibody"];
    assert!(
        v["priced_events"]["lumped"].is_null(),
        "the lumped model has no mechanism"
    );
    let loss = p["coupling_loss_j"].as_f64().unwrap();
    assert_eq!(
        loss,
        v["multibody"]["window_energy"]["coupling_j"]
            .as_f64()
            .unwrap()
    );
    let t_ = &p["totals"];
    let f = |k: &str| t_[k].as_f64().unwrap();
    let priced = f("impact_j") + f("engagement_j") + f("continuous_j");
    assert!(loss > 1.0, "{loss}");
    assert!((priced - loss).abs() <= 0.01 * loss, "{priced} vs {loss}");
    assert_eq!(t_["impacts"], v["multibody"]["multibody"]["mesh_impacts"]);
    assert_eq!(t_["engagements"], v["multibody"]["clutch_engagements"]);
    let periods = p["per_period"].as_array().unwrap();
    assert_eq!(periods.len(), 3, "8 s of 2.4 s periods, cut to whole ones");
    let by_period: f64 = periods
        .iter()
        .map(|b| {
            b["impact_j"].as_f64().unwrap()
                + b["engagement_j"].as_f64().unwrap()
                + b["continuous_j"].as_f64().unwrap()
        })
        .sum();
    assert!((by_period - priced).abs() <= 1e-9 * priced);
    let counted: u64 = p["histogram"]["impact"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["count"].as_u64().unwrap())
        .sum();
    assert_eq!(counted, t_["impacts"].as_u64().unwrap());
    // The run's events.csv, event by event.
    let csv = std::fs::read_to_string(t.path().join("multibody/events.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("time_s,kind,element,energy_j,continued"));
    let (mut sum, mut impacts) = (0.0, 0);
    for l in lines {
        let cells: Vec<&str> = l.split(',').collect();
        assert_eq!(cells.len(), 5, "{l}");
        sum += cells[3].parse::<f64>().unwrap();
        impacts += usize::from(cells[1] == "impact" && cells[4] == "false");
    }
    assert!((sum - priced).abs() <= 1e-9 * priced, "{sum} vs {priced}");
    assert_eq!(impacts as u64, t_["impacts"].as_u64().unwrap());
    assert!(!t.path().join("lumped/events.csv").exists());
    let svg = std::fs::read_to_string(t.path().join("compare.svg")).unwrap();
    assert!(svg.contains("what the impacts and engagements dissipate, per wave period"));
    assert!(svg.contains("energy of one impact"));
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
