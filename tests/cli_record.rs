//! `wec run` recordings (issue 5) spawned as users run them: the file reads back exactly
//! with the Rust reader and with the independent PyPI `mcap` reader, is the same for the
//! same inputs, survives Ctrl-C (finished, summary incomplete, exit 130) and kill -9
//! (readable up to its last complete chunk); `wec inspect` lists it and rejects a cut or
//! garbage file with exit code 2, never a panic.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::approx_constant)]

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use wec::record::{self, RecordingEnd};

const CASE: &str = "assets/scenarios/thesis/ch3-case2.toml";

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn wec(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_wec"))
        .args(args)
        .current_dir(repo())
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A short ch3-case2 run (12 s at 100 Hz output) into `dir`.
fn short_run(dir: &Path) {
    let (code, _, err) = wec(&[
        "run",
        CASE,
        "--set",
        "simulation.duration_s=12",
        "--set",
        "simulation.window_s=5",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
}

fn csv_rows(path: &Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect()
}

#[test]
fn run_records_every_signal_bit_for_bit_with_transforms_scene_and_metadata() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("run");
    short_run(&dir);
    let mcap = dir.join("run.mcap");
    assert!(!dir.join("run.partial.mcap").exists());

    let rec = record::read_run(&mcap).unwrap();
    assert_eq!(rec.end, RecordingEnd::Finished);
    assert_eq!(rec.model(), Some("lumped"));
    assert!(rec.complete());
    // The signals are the CSV's values, bit for bit.
    let rows = csv_rows(&dir.join("timeseries.csv"));
    assert_eq!(rec.samples.len(), rows.len());
    assert_eq!(rec.samples.len(), 1201);
    for (s, row) in rec.samples.iter().zip(&rows) {
        let v = s.values();
        for (a, b) in v.iter().zip(row) {
            assert_eq!(a.to_bits(), b.to_bits(), "t = {}", s.time_s);
        }
    }
    // And so are the messages' own bytes, decoded by the `mcap` crate and serde_json
    // rather than the project's reader: every column of the CSV's header in its order,
    // each value the same f64 (NaN written `NaN` in the CSV, `null` in the JSON), the
    // flags integers; the message's time is the sample's.
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(header, twin::signals::SAMPLE_COLUMNS);
    let bytes = std::fs::read(&mcap).unwrap();
    let mut k = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic != "/wec/signals" {
            continue;
        }
        let json: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        let object = json.as_object().unwrap();
        assert_eq!(object.len(), header.len());
        let text = std::str::from_utf8(&m.data).unwrap();
        let mut at = 0;
        for ((name, csv), sig) in header.iter().zip(&rows[k]).zip(&twin::signals::SIGNALS) {
            // The keys in the CSV's order; each number's text read by Rust's exact
            // parser (serde_json's own may be an ulp off without `float_roundtrip`).
            let key = format!("\"{name}\":");
            at += text[at..]
                .find(&key)
                .unwrap_or_else(|| panic!("{name} out of order"));
            at += key.len();
            let token = &text[at..at + text[at..].find([',', '}']).unwrap()];
            assert!(!object[*name].is_string(), "{name}: {token}");
            if csv.is_nan() {
                assert_eq!(token, "null", "{name} at sample {k}");
            } else if sig.kind == twin::signals::SignalKind::Discrete {
                assert_eq!(
                    token.parse::<i64>().unwrap() as f64,
                    *csv,
                    "{name} at sample {k}"
                );
            } else {
                assert_eq!(
                    token.parse::<f64>().unwrap().to_bits(),
                    csv.to_bits(),
                    "{name} at sample {k}: {token} vs {csv}"
                );
            }
        }
        assert_eq!(m.log_time, record::time_ns(rows[k][0]));
        k += 1;
    }
    assert_eq!(k, rows.len());
    // The recorded summary is summary.json's, less the wall time.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let mut expected = summary.clone();
    expected.as_object_mut().unwrap().remove("wall_time_s");
    assert_eq!(rec.summary.as_ref(), Some(&expected));
    // Metadata: the scenario as run, the version, the database and its hash.
    let scn = twin::scenario::Scenario::load(
        &repo().join(CASE),
        &[
            "simulation.duration_s=12".into(),
            "simulation.window_s=5".into(),
        ],
    )
    .unwrap();
    // The text as run (its header line names the path the scenario was given by).
    let body = |t: &str| t.lines().skip(1).collect::<Vec<_>>().join("\n");
    assert_eq!(body(rec.scenario_text().unwrap()), body(&scn.text));
    assert!(rec.scenario_text().unwrap().contains("duration_s = 12"));
    assert_eq!(rec.metadata["wec"]["version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(
        rec.metadata["hydro_database"]["source"],
        summary["hydro_database"].as_str().unwrap()
    );
    assert_eq!(rec.metadata["hydro_database"]["sha256"].len(), 64);
    assert_eq!(rec.metadata["run_status"]["complete"], "true");

    let info = record::inspect(&mcap).unwrap();
    let count = |topic: &str| {
        info.topics
            .iter()
            .find(|x| x.topic == topic)
            .map(|x| x.messages)
            .unwrap_or(0)
    };
    assert_eq!(count("/wec/signals"), 1201);
    assert_eq!(count("/tf"), 1201);
    assert_eq!(count("/scene"), 1);
    assert_eq!(count("/scene/water"), 301);
    assert_eq!(count("/wec/summary"), 1);
    assert_eq!(info.time_range_ns(), Some((0, 12_000_000_000)));
    // A chunk per second of simulated time, zstd-compressed.
    assert!((12..=14).contains(&info.chunks), "{} chunks", info.chunks);
    assert_eq!(info.compression, ["zstd"]);
    for t in &info.topics {
        assert_eq!(t.message_encoding, "json");
        assert_eq!(t.schema_encoding, "jsonschema");
    }
    let schemas: Vec<&str> = info.topics.iter().map(|t| t.schema_name.as_str()).collect();
    assert_eq!(
        schemas,
        [
            "wec.Signals",
            "foxglove.FrameTransforms",
            "foxglove.SceneUpdate",
            "foxglove.SceneUpdate",
            "wec.Summary",
            "wec.Change"
        ]
    );

    let (code, out, err) = wec(&["inspect", mcap.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    for needle in [
        "/wec/signals",
        "foxglove.FrameTransforms",
        "1201 messages",
        "0.000 – 12.000 s",
        "run_status.complete: true",
        "hydro_database.sha256",
    ] {
        assert!(out.contains(needle), "{needle} not in\n{out}");
    }
}

/// A write that fails in the middle of a run (the CSV's writer thread meets a full disk)
/// stops the run with that file's error, exit code 2, and leaves nothing that passes for
/// a finished run: no summary, no CSV, no recording under any name.
#[cfg(target_os = "linux")]
#[test]
fn a_write_failing_mid_run_stops_it_with_the_files_error() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("run");
    std::fs::create_dir_all(&dir).unwrap();
    // The stream opens its temporary name: here /dev/full, which fails every write once
    // the first 64 KiB buffer fills.
    std::os::unix::fs::symlink("/dev/full", dir.join("timeseries.csv.partial")).unwrap();
    let (code, out, err) = wec(&[
        "run",
        CASE,
        "--set",
        "simulation.duration_s=60",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{out}{err}");
    assert!(err.contains("timeseries.csv"), "{err}");
    assert!(err.to_lowercase().contains("space"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    for name in [
        "summary.json",
        "timeseries.csv",
        "run.mcap",
        "run.partial.mcap",
        "run.incomplete.mcap",
    ] {
        assert!(!dir.join(name).exists(), "{name} left");
    }
}

#[test]
fn the_same_run_gives_the_same_file() {
    let t = tempfile::tempdir().unwrap();
    short_run(&t.path().join("a"));
    short_run(&t.path().join("b"));
    let a = std::fs::read(t.path().join("a/run.mcap")).unwrap();
    let b = std::fs::read(t.path().join("b/run.mcap")).unwrap();
    assert!(
        a == b,
        "two runs of the same scenario wrote different recordings"
    );
}

#[test]
fn no_record_writes_no_recording_and_removes_a_stale_one() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("run");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("run.mcap"), b"stale").unwrap();
    let (code, _, err) = wec(&[
        "run",
        CASE,
        "--set",
        "simulation.duration_s=2",
        "--set",
        "simulation.window_s=1",
        "--out",
        dir.to_str().unwrap(),
        "--no-record",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(dir.join("summary.json").exists());
    assert!(!dir.join("run.mcap").exists());
}

/// python3, or None (the caller skips with a message).
fn python() -> Option<&'static str> {
    let ok = Command::new("python3")
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    ok.then_some("python3")
}

fn python_check(file: &Path, truncated: bool) -> Option<serde_json::Value> {
    let Some(py) = python() else {
        eprintln!(
            "SKIPPED: python3 is not installed; the independent MCAP reader check did not run"
        );
        return None;
    };
    let mut cmd = Command::new(py);
    cmd.arg(repo().join("tests/mcap_check.py")).arg(file);
    if truncated {
        cmd.arg("--truncated");
    }
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "tests/mcap_check.py failed (pip install -r tests/requirements.txt installs its reader):\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    Some(serde_json::from_slice(&out.stdout).unwrap())
}

#[test]
fn the_pypi_mcap_reader_decodes_every_message() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("run");
    short_run(&dir);
    let Some(report) = python_check(&dir.join("run.mcap"), false) else {
        return;
    };
    assert_eq!(report["counts"]["/wec/signals"], 1201);
    assert_eq!(report["counts"]["/tf"], 1201);
    assert_eq!(report["counts"]["/scene/water"], 301);
    assert_eq!(report["last_s"], 12.0);
    let frames: Vec<&str> = report["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    let mut links: Vec<&str> = twin::mechanism::LINKS[1..].to_vec();
    links.sort();
    assert_eq!(frames, links);
    for e in [
        "buoy",
        "flywheel",
        "water",
        "frame",
        "pinion_up",
        "drive_gear_down",
    ] {
        assert!(
            report["entities"]
                .as_array()
                .unwrap()
                .iter()
                .any(|x| x == e),
            "{e}"
        );
    }
}

/// Starts a long run and waits until its recording holds some chunks.
fn start_long_run(dir: &Path) -> Child {
    let child = Command::new(env!("CARGO_BIN_EXE_wec"))
        .args([
            "run",
            CASE,
            "--set",
            "simulation.duration_s=5000",
            "--out",
            dir.to_str().unwrap(),
        ])
        .current_dir(repo())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let partial = dir.join("run.partial.mcap");
    let start = Instant::now();
    // About ten chunks of one simulated second each.
    while std::fs::metadata(&partial).map(|m| m.len()).unwrap_or(0) < 400_000 {
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "the recording did not grow"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    child
}

#[test]
fn a_killed_run_leaves_a_file_readable_to_its_last_chunk() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("run");
    let mut child = start_long_run(&dir);
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let partial = dir.join("run.partial.mcap");
    assert!(!dir.join("summary.json").exists());

    let rec = record::read_run(&partial).unwrap();
    assert!(
        matches!(rec.end, RecordingEnd::Truncated { .. }),
        "{:?}",
        rec.end
    );
    assert!(rec.summary.is_none());
    assert!(rec.samples.len() >= 500, "{} samples", rec.samples.len());
    for (k, s) in rec.samples.iter().enumerate() {
        // Every sample from t = 0, on the 0.01 s grid, none lost before the cut.
        assert!(
            (s.time_s - k as f64 * 0.01).abs() < 1e-9,
            "sample {k} at {}",
            s.time_s
        );
    }
    assert!(rec.metadata.contains_key("scenario"));

    if let Some(report) = python_check(&partial, true) {
        assert_eq!(report["counts"]["/wec/signals"], rec.samples.len());
    }

    let (code, out, err) = wec(&["inspect", partial.to_str().unwrap()]);
    assert_eq!(code, 2, "{out}{err}");
    assert!(err.contains("not a complete recording"), "{err}");
    assert!(err.contains(partial.to_str().unwrap()), "{err}");
    assert!(out.contains("/wec/signals"), "{out}");
    assert!(!err.contains("panicked"), "{err}");
}

#[cfg(unix)]
#[test]
fn ctrl_c_finishes_the_recording_and_marks_the_summary_incomplete() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("run");
    let child = start_long_run(&dir);
    let out = common::interrupt(child);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["complete"], false);
    let at = summary["interrupted_at_s"].as_f64().unwrap();
    assert!(at > 5.0 && at < 5000.0, "{at}");

    let mcap = dir.join("run.mcap");
    assert!(!dir.join("run.partial.mcap").exists());
    let rec = record::read_run(&mcap).unwrap();
    assert_eq!(rec.end, RecordingEnd::Finished);
    assert!(!rec.complete());
    assert_eq!(rec.metadata["run_status"]["complete"], "false");
    // (summary.json's number is read back by serde_json, which may differ in the last bit.)
    assert!((rec.samples.last().unwrap().time_s - at).abs() < 1e-9);
    let rows = csv_rows(&dir.join("timeseries.csv"));
    assert_eq!(rows.len(), rec.samples.len());
    let (code, _, err) = wec(&["inspect", mcap.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn inspect_rejects_cut_and_garbage_files_with_exit_2() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("run");
    short_run(&dir);
    let good = std::fs::read(dir.join("run.mcap")).unwrap();
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty.mcap", Vec::new(), "not an MCAP file"),
        (
            "text.mcap",
            b"time_s,wave_elevation_m\n0,0\n".to_vec(),
            "not an MCAP file",
        ),
        (
            "magic.mcap",
            good[..12].to_vec(),
            "not a complete recording",
        ),
        (
            "half.mcap",
            good[..good.len() / 2].to_vec(),
            "not a complete recording",
        ),
        (
            "tail.mcap",
            good[..good.len() - 30].to_vec(),
            "not a complete recording",
        ),
        (
            "noise.mcap",
            {
                let mut v = good[..4096].to_vec();
                for (i, b) in v.iter_mut().enumerate().skip(200) {
                    *b = (i * 7919 % 251) as u8;
                }
                v
            },
            "not a complete recording",
        ),
    ];
    for (name, bytes, expect) in cases {
        let p = t.path().join(name);
        std::fs::write(&p, &bytes).unwrap();
        let (code, out, err) = wec(&["inspect", p.to_str().unwrap()]);
        assert_eq!(code, 2, "{name}: {out}{err}");
        assert!(err.contains(expect), "{name}: {err}");
        assert!(err.contains(p.to_str().unwrap()), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
        if name != "empty.mcap" && name != "text.mcap" {
            // The reader for playback gives what there is, or a clear error.
            let _ = record::read_run(&p);
        }
    }
    let missing = t.path().join("missing.mcap");
    let (code, _, err) = wec(&["inspect", missing.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("missing.mcap"), "{err}");
}
