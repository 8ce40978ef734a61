//! `wec follow` spawned as users run it: a `wec run` recording of the stand-in rig (the
//! twin's scenario with the brake's load coefficient 30 % off) and the same data as a
//! CSV in other units through a column map are followed; bad input exits 2 naming the
//! file, key or line, and keeps what was estimated before it.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

mod common;

use common::wec;

const SCENARIO: &str = "assets/scenarios/follow/pm-rig.toml";

fn summary(dir: &Path, name: &str) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join(name)).unwrap()).unwrap()
}

fn load_estimate(s: &serde_json::Value) -> f64 {
    s["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["parameter"] == "load_coefficient_n_m_s_rad")
        .unwrap()["value"]
        .as_f64()
        .unwrap()
}

/// The rig's run (40 s at R_u = 0.13) as a CSV: time in ms, displacement in mm, output
/// speed in rpm; the first `rows` rows, then `tail` as a last line.
fn rig_csv(timeseries: &Path, out: &Path, rows: usize, tail: Option<&str>) {
    let text = std::fs::read_to_string(timeseries).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (t, x, w, tq, eta) = (
        col("time_s"),
        col("buoy_position_m"),
        col("flywheel_speed_rad_s"),
        col("brake_torque_n_m"),
        col("wave_elevation_m"),
    );
    let mut csv = String::from("t_ms,x_mm,speed_rpm,torque,eta\n");
    for l in lines.take(rows) {
        let v: Vec<f64> = l.split(',').map(|s| s.parse().unwrap_or(0.0)).collect();
        csv.push_str(&format!(
            "{},{},{},{},{}\n",
            v[t] * 1e3,
            v[x] * 1e3,
            v[w] * 60.0 / std::f64::consts::TAU,
            v[tq],
            v[eta]
        ));
    }
    if let Some(tail) = tail {
        csv.push_str(tail);
        csv.push('\n');
    }
    std::fs::write(out, csv).unwrap();
}

const MAP: &str = r#"[time]
column = "t_ms"
unit = "ms"

[channels.buoy_position_m]
column = "x_mm"
unit = "mm"
noise = 0.001
rate_hz = 50

[channels.flywheel_speed_rad_s]
column = "speed_rpm"
unit = "rpm"
noise = 0.2

[channels.brake_torque_n_m]
column = "torque"
unit = "N·m"
noise = 0.01

[channels.wave_elevation_m]
column = "eta"
noise = 0.002
rate_hz = 10
"#;

#[test]
fn follows_a_recording_and_a_csv_through_a_column_map() {
    let tmp = tempfile::tempdir().unwrap();
    let rig = tmp.path().join("rig");
    let (code, out, err) = wec(&[
        "run",
        SCENARIO,
        "--set",
        "pto.load_coefficient=0.13",
        "--set",
        "simulation.duration_s=40",
        "--set",
        "simulation.window_s=20",
        "--out",
        rig.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");

    // The recording.
    let dir = tmp.path().join("follow");
    let (code, out, err) = wec(&[
        "follow",
        rig.join("run.mcap").to_str().unwrap(),
        "--scenario",
        SCENARIO,
        "--forecast-s",
        "4",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    let s = summary(&dir, "summary.json");
    assert_eq!(s["complete"], true);
    let r_u = load_estimate(&s);
    assert!((r_u / 0.13 - 1.0).abs() < 0.1, "R_u {r_u}");
    assert!(s["real_time_factor"].as_f64().unwrap() > 0.0);
    assert!(
        s["forecast"]["forecasts"].as_u64().unwrap() >= 1,
        "{}",
        s["forecast"]
    );
    let csv = std::fs::read_to_string(dir.join("follow.csv")).unwrap();
    assert_eq!(
        csv.lines().count(),
        1 + 2000,
        "a row per 20 ms step over 40 s"
    );
    let mcap = std::fs::read(dir.join("follow.mcap")).unwrap();
    assert_eq!(&mcap[..8], b"\x89MCAP0\r\n");
    let (code, out, err) = wec(&["inspect", dir.join("follow.mcap").to_str().unwrap()]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(
        out.contains("/wec/measured") && out.contains("/wec/estimate"),
        "{out}"
    );

    // The same data as a CSV in ms, mm and rpm.
    let csv_path = tmp.path().join("rig.csv");
    rig_csv(&rig.join("timeseries.csv"), &csv_path, usize::MAX, None);
    let map = tmp.path().join("map.toml");
    std::fs::write(&map, MAP).unwrap();
    let dir2 = tmp.path().join("follow-csv");
    let (code, out, err) = wec(&[
        "follow",
        csv_path.to_str().unwrap(),
        "--scenario",
        SCENARIO,
        "--channels",
        map.to_str().unwrap(),
        "--out",
        dir2.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    let s2 = summary(&dir2, "summary.json");
    let r_u2 = load_estimate(&s2);
    assert!(
        (r_u2 / r_u - 1.0).abs() < 1e-3,
        "CSV {r_u2} against MCAP {r_u}"
    );

    // A malformed line 1001 (20 s in): exit 2 naming the file and line; the 19 s
    // estimated before it kept as follow.incomplete.*.
    let bad_csv = tmp.path().join("bad.csv");
    rig_csv(
        &rig.join("timeseries.csv"),
        &bad_csv,
        999,
        Some("20000,abc,0,0,0"),
    );
    let dir3 = tmp.path().join("follow-bad");
    let (code, out, err) = wec(&[
        "follow",
        bad_csv.to_str().unwrap(),
        "--scenario",
        SCENARIO,
        "--channels",
        map.to_str().unwrap(),
        "--out",
        dir3.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{out}\n{err}");
    assert!(
        err.contains("bad.csv: line 1001") && err.contains("x_mm"),
        "{err}"
    );
    assert!(!dir3.join("summary.json").exists());
    let s3 = summary(&dir3, "summary.incomplete.json");
    assert_eq!(s3["complete"], false);
    assert!(
        s3["end_time_s"].as_f64().unwrap() > 15.0,
        "{}",
        s3["end_time_s"]
    );
    assert!(dir3.join("follow.incomplete.csv").exists());
    assert!(dir3.join("follow.incomplete.mcap").exists());

    // A file still being written: its first half there when `wec follow` starts, the
    // rest appended in pieces (the last one without its newline yet); it ends 5 s after
    // the file stops growing, with every sample followed.
    let whole = std::fs::read_to_string(&csv_path).unwrap();
    let lines: Vec<&str> = whole.lines().collect();
    let grow = tmp.path().join("grow.csv");
    std::fs::write(&grow, lines[..1000].join("\n") + "\n").unwrap();
    let dir4 = tmp.path().join("follow-grow");
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_wec"))
        .args([
            "follow",
            grow.to_str().unwrap(),
            "--scenario",
            SCENARIO,
            "--channels",
            map.to_str().unwrap(),
            "--wait-s",
            "5",
            "--out",
            dir4.to_str().unwrap(),
        ])
        .current_dir(common::repo())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    for chunk in lines[1000..].chunks(250) {
        std::thread::sleep(std::time::Duration::from_millis(300));
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(&grow)
            .unwrap();
        use std::io::Write;
        f.write_all((chunk.join("\n") + "\n").as_bytes()).unwrap();
    }
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", common::text(&out));
    let s4 = summary(&dir4, "summary.json");
    assert_eq!(s4["wait_s"], 5.0);
    assert_eq!(
        s4["end_time_s"], s2["end_time_s"],
        "every appended sample followed"
    );
    assert_eq!(
        load_estimate(&s4),
        r_u2,
        "the same estimate as the whole file's"
    );
}

#[test]
fn a_bad_column_map_names_its_file_key_and_line() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("m.csv");
    std::fs::write(&csv, "time_s,x\n0,0\n").unwrap();
    let cases = [
        (
            "[channels.buoy_position_m]\ncolumn = \"x\"\n[channels.buoy_speed]\nnoise = 1\n",
            "line 3: channels.buoy_speed: unknown channel: expected one of buoy_position_m",
        ),
        (
            "[channels.buoy_position_m]\ncolumn = \"x\"\nunit = \"kg\"\n[channels.wave_elevation_m]\n",
            "line 3: channels.buoy_position_m.unit: unit \"kg\" does not measure buoy_position_m (m): expected m, cm or mm",
        ),
        (
            "[channels.buoy_position_m]\ncolumn = \"x\"\n",
            "the wave input needs [channels.wave_elevation_m]",
        ),
        (
            "[channels.buoy_position_m]\ncolumn = \"x\"\n[channels.wave_elevation_m]\ncolumn = \"eta\"\n",
            "m.csv: line 1: no column \"eta\"",
        ),
    ];
    for (i, (text, expected)) in cases.iter().enumerate() {
        let map = tmp.path().join(format!("map{i}.toml"));
        std::fs::write(&map, text).unwrap();
        let out = tmp.path().join(format!("out{i}"));
        let (code, o, err) = wec(&[
            "follow",
            csv.to_str().unwrap(),
            "--scenario",
            SCENARIO,
            "--channels",
            map.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 2, "case {i}: {o}\n{err}");
        assert!(err.contains(expected), "case {i}: {err}");
        if i < 3 {
            assert!(err.contains(&format!("map{i}.toml")), "case {i}: {err}");
        }
    }
}
