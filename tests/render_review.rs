#![allow(clippy::unwrap_used, clippy::expect_used)]
//! The review overlays and time control of `wec render` (issue 17): an overlay arrow's
//! length in the image follows the simulated force; `--around impact` cuts the video to
//! windows that hold the impacts of the run's mechanism.csv; `--speed` slows it down; bad
//! values are exit 2. On the CPU adapter (llvmpipe through GL), small frames.

mod common;

use std::path::{Path, PathBuf};

use wec::commands::render::frame_instants;
use wec::playback::sample_at;
use wec::render::overlay::{EventKind, Overlays, RunOverlay, RACK_RGB};
use wec::render::{CameraPreset, Renderer, View};
use wec::run_source::{load_source, scene_of, LoadedRun};

fn scenario() -> PathBuf {
    common::repo().join("assets/scenarios/thesis/ch3-case2.toml")
}

fn force_cpu_adapter() {
    std::env::set_var("WGPU_BACKEND", "gl");
    std::env::set_var("LIBGL_ALWAYS_SOFTWARE", "1");
}

/// A short multibody run with backlash, so its meshes rattle.
fn rattling_run(duration_s: f64) -> LoadedRun {
    load_source(
        &scenario(),
        twin::ModelKind::Multibody,
        &[
            format!("simulation.duration_s={duration_s}"),
            "simulation.window_s=1".to_string(),
            "pto.backlash_m=0.002".to_string(),
        ],
    )
    .unwrap()
}

/// Rows spanned by pixels within 40 of `rgb` in every channel.
fn rows_of(rgba: &[u8], w: usize, rgb: [u8; 3]) -> Option<(usize, usize)> {
    let mut lo = None;
    let mut hi = None;
    for (y, row) in rgba.chunks_exact(w * 4).enumerate() {
        if row
            .chunks_exact(4)
            .any(|p| (0..3).all(|c| p[c].abs_diff(rgb[c]) <= 40))
        {
            lo.get_or_insert(y);
            hi = Some(y);
        }
    }
    lo.zip(hi)
}

#[test]
fn a_force_arrow_is_as_long_as_its_force() {
    force_cpu_adapter();
    let run = rattling_run(3.0);
    let scene = scene_of(&run).unwrap();
    let mech = twin::mechanism::Mechanism::load(&twin::mechanism::default_urdf()).unwrap();
    let (w, h) = (640u32, 360u32);
    let mut r = Renderer::new(&mech, w, h, 1).unwrap();
    if !r.adapter().to_lowercase().contains("llvmpipe") {
        eprintln!("SKIPPED: not the CPU adapter ({})", r.adapter());
        return;
    }
    r.set_overlays(Overlays {
        forces: true,
        ..Overlays::default()
    });
    let base = twin::run::Sample {
        frame_tilt_rad: 0.0,
        clutch_direction: 0,
        ..sample_at(&run.samples, 2.0)
    };
    let reference = scene.overlay.force_ref_n;
    let mut lengths = Vec::new();
    for share in [0.4, 0.8] {
        let s = twin::run::Sample {
            pto_force_n: share * reference,
            ..base
        };
        let mut rgba = Vec::new();
        r.render(
            &[View {
                scene: &scene,
                sample: &s,
                camera: CameraPreset::Side,
            }],
            false,
            &mut rgba,
        )
        .unwrap();
        let (lo, hi) = rows_of(&rgba, w as usize, RACK_RGB).expect("no rack-force arrow drawn");
        lengths.push((hi - lo) as f64);
    }
    let ratio = lengths[1] / lengths[0];
    assert!(lengths[0] > 10.0, "arrow of {} px", lengths[0]);
    assert!(
        (ratio - 2.0).abs() < 0.15,
        "twice the force gave {ratio:.3} × the arrow ({lengths:?} px)"
    );
}

#[test]
fn around_impact_windows_hold_the_impacts() {
    let run = rattling_run(3.0);
    let data = RunOverlay::new(&run.samples, &run.mechanism);
    let impacts: Vec<f64> = data
        .events
        .iter()
        .filter(|e| e.kind == EventKind::Impact)
        .map(|e| e.time_s)
        .collect();
    assert!(
        !impacts.is_empty(),
        "a rattling run with 2 mm of backlash had no impacts"
    );
    let events: Vec<(f64, EventKind)> = data.events.iter().map(|e| (e.time_s, e.kind)).collect();
    let end = run.samples.last().unwrap().time_s;
    let (fps, speed, window) = (30, 0.25, 0.05);
    let times = frame_instants(0.0, end, fps, speed, &events, &[EventKind::Impact], window);
    let step = speed / f64::from(fps);
    for t in &impacts {
        assert!(
            times.iter().any(|f| (f - t).abs() <= step),
            "no frame within {step} s of the impact at {t} s"
        );
    }
    for f in &times {
        assert!(
            impacts.iter().any(|t| (f - t).abs() <= window + 1e-9),
            "frame at {f} s is outside every impact's window"
        );
    }
    // In slow motion the frames are `speed`/fps apart inside a window.
    assert!(times.windows(2).all(|p| p[1] > p[0]));
    assert!(times
        .windows(2)
        .any(|p| ((p[1] - p[0]) - step).abs() < 1e-9));
    // No impact kind asked: the whole span at real time.
    let all = frame_instants(0.0, 1.0, fps, 1.0, &events, &[], window);
    assert_eq!(all.len(), 31);
}

#[test]
fn render_around_impacts_end_to_end_and_bad_values() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let s = scenario();
    let (code, _, err) = common::wec(&[
        "run",
        s.to_str().unwrap(),
        "--model",
        "multibody",
        "--set",
        "simulation.duration_s=3",
        "--set",
        "simulation.window_s=1",
        "--set",
        "pto.backlash_m=0.002",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let run = load_source(&dir, twin::ModelKind::Multibody, &[]).unwrap();
    assert!(!run.mechanism.is_empty(), "mechanism.csv was not read back");
    let out = tmp.path().join("a.mp4");
    let frames = tmp.path().join("frames");
    let args = |extra: &[&str]| -> Vec<String> {
        let mut v: Vec<String> = [
            "render",
            dir.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--width",
            "160",
            "--height",
            "90",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    let env = [("WGPU_BACKEND", "gl"), ("LIBGL_ALWAYS_SOFTWARE", "1")];
    let a = args(&[
        "--around",
        "impact",
        "--window",
        "0.05",
        "--speed",
        "0.5",
        "--overlay",
        "forces,events,chart",
        "--hud",
        "--frames",
        frames.to_str().unwrap(),
    ]);
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    let (code, _, err) = common::wec_env(&a, &env);
    assert_eq!(code, 0, "{err}");
    let data = RunOverlay::new(&run.samples, &run.mechanism);
    let events: Vec<(f64, EventKind)> = data.events.iter().map(|e| (e.time_s, e.kind)).collect();
    let end = run.samples.last().unwrap().time_s;
    let expected = frame_instants(0.0, end, 30, 0.5, &events, &[EventKind::Impact], 0.05);
    let written = std::fs::read_dir(&frames).unwrap().count();
    assert_eq!(written, expected.len());
    for bad in [
        &["--speed", "0"][..],
        &["--window", "-1"],
        &["--overlay", "sparks"],
    ] {
        let a = args(bad);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let (code, _, err) = common::wec_env(&a, &env);
        assert_eq!(code, 2, "{bad:?}: {err}");
    }
    assert!(Path::new(&out).is_file());
}

/// `wec compare` records both models in one MCAP: each model's signals and its meshes
/// under its label, and one `/tf` whose `lumped/…` and `multibody/…` transforms follow
/// each model's own buoy position.
#[test]
fn compare_mcap_holds_both_models_transforms() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("cmp");
    let s = scenario();
    let (code, _, err) = common::wec(&[
        "compare",
        s.to_str().unwrap(),
        "--set",
        "simulation.duration_s=3",
        "--set",
        "simulation.window_s=1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let bytes = std::fs::read(out.join("compare.mcap")).unwrap();
    let csv_position = |model: &str| -> Vec<(f64, f64)> {
        let text = std::fs::read_to_string(out.join(model).join("timeseries.csv")).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let (it, ip) = (
            header.iter().position(|h| *h == "time_s").unwrap(),
            header.iter().position(|h| *h == "buoy_position_m").unwrap(),
        );
        lines
            .map(|l| {
                let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
                (f[it], f[ip])
            })
            .collect()
    };
    let expected = [
        ("lumped", csv_position("lumped")),
        ("multibody", csv_position("multibody")),
    ];
    assert_ne!(
        expected[0].1, expected[1].1,
        "the two models gave the same motion"
    );
    let mut tf_messages = 0;
    let mut scenes = std::collections::BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let body: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        let t = m.log_time as f64 * 1e-9;
        match m.channel.topic.as_str() {
            "/tf" => {
                tf_messages += 1;
                for (model, series) in &expected {
                    let child = format!("{model}/buoy");
                    let tr = body["transforms"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .find(|x| x["child_frame_id"] == child.as_str())
                        .unwrap_or_else(|| panic!("no {child} at {t}"));
                    assert_eq!(
                        tr["parent_frame_id"],
                        format!("{model}/tilt_frame").as_str()
                    );
                    let z = tr["translation"]["z"].as_f64().unwrap();
                    let (_, l) = series
                        .iter()
                        .find(|(ts, _)| (ts - t).abs() < 1e-9)
                        .unwrap_or_else(|| panic!("{model}: no sample at {t}"));
                    assert!((z - l).abs() < 1e-6, "{model} at {t}: {z} vs {l}");
                }
            }
            topic if topic.ends_with("/scene") => {
                let ids: Vec<String> = body["entities"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .filter(|e| !e["triangles"].as_array().unwrap().is_empty())
                    .map(|e| e["frame_id"].as_str().unwrap().to_string())
                    .collect();
                scenes.insert(topic.to_string(), ids);
            }
            _ => {}
        }
    }
    assert_eq!(tf_messages, expected[0].1.len());
    for model in ["lumped", "multibody"] {
        let frames = &scenes[&format!("/{model}/scene")];
        for link in [
            "buoy",
            "pinion_up",
            "drive_gear_down",
            "tilt_frame",
            "flywheel",
        ] {
            assert!(
                frames.contains(&format!("{model}/{link}")),
                "/{model}/scene has no mesh on {link}: {frames:?}"
            );
        }
    }
}
