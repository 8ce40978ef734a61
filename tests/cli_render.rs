#![allow(clippy::unwrap_used, clippy::expect_used, clippy::approx_constant)]
//! `wec render` end to end on the CPU adapter: the MP4 checked by an independent decoder
//! (ffprobe/ffmpeg from Debian; these checks skip with a message when ffprobe is absent),
//! frames that differ where the mechanism moves, the flywheel's angle in the image
//! against the simulated angle, and the bad-input errors (exit 2).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use wec::playback::sample_at;
use wec::render::video::read_png;
use wec::run_source::read_run_samples;

fn wec() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_wec"));
    c.env("WGPU_BACKEND", "gl")
        .env("LIBGL_ALWAYS_SOFTWARE", "1");
    c
}

fn scenario() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/scenarios/thesis/ch3-case2.toml")
}

const SHORT: [&str; 4] = [
    "--set",
    "simulation.duration_s=14",
    "--set",
    "simulation.window_s=2",
];

fn have(tool: &str) -> bool {
    Command::new(tool).arg("-version").output().is_ok()
}

/// A run folder of the short scenario (made once per test that needs it).
fn run_dir(root: &Path) -> PathBuf {
    let dir = root.join("run");
    let o = Command::new(env!("CARGO_BIN_EXE_wec"))
        .arg("run")
        .arg(scenario())
        .args(SHORT)
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", common::text(&o));
    dir
}

#[test]
fn mp4_is_h264_with_the_asked_size_frames_and_duration() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("a.mp4");
    let frames = tmp.path().join("frames");
    let o = wec()
        .arg("render")
        .arg(scenario())
        .args(SHORT)
        .args(["--from", "10", "--to", "12", "--fps", "30"])
        .args([
            "--width", "320", "--height", "180", "--camera", "pto", "--hud",
        ])
        .arg("--out")
        .arg(&out)
        .arg("--frames")
        .arg(&frames)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", common::text(&o));
    assert!(out.is_file());
    assert!(!tmp.path().join("a.mp4.partial").exists());
    let n_png = std::fs::read_dir(&frames).unwrap().count();
    assert_eq!(n_png, 60);

    // Frames at different times differ where the mechanism moves (the gearbox, centre of
    // the pto view), and the HUD's time changes.
    let (w, h, f0) = read_png(&frames.join("frame_00000.png")).unwrap();
    let (_, _, f1) = read_png(&frames.join("frame_00030.png")).unwrap();
    assert_eq!((w, h), (320, 180));
    let changed = f0
        .chunks_exact(4)
        .zip(f1.chunks_exact(4))
        .enumerate()
        .filter(|(i, (a, b))| {
            let (x, y) = (i % 320, i / 320);
            (80..240).contains(&x)
                && (40..160).contains(&y)
                && (0..3).any(|c| a[c].abs_diff(b[c]) > 30)
        })
        .count();
    assert!(
        changed > 300,
        "only {changed} pixels of the gearbox changed in 1 s"
    );

    if !have("ffprobe") {
        eprintln!("SKIPPED the decoder checks: ffprobe not found (apt-get install ffmpeg)");
        return;
    }
    let probe = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=codec_name,width,height,nb_read_frames,r_frame_rate:format=duration",
        ])
        .args(["-of", "json"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(probe.status.success(), "{}", common::text(&probe));
    let j: serde_json::Value = serde_json::from_slice(&probe.stdout).unwrap();
    let s = &j["streams"][0];
    assert_eq!(s["codec_name"], "h264", "{j}");
    assert_eq!(s["width"], 320);
    assert_eq!(s["height"], 180);
    assert_eq!(s["nb_read_frames"], "60");
    assert_eq!(s["r_frame_rate"], "30/1");
    let dur: f64 = j["format"]["duration"].as_str().unwrap().parse().unwrap();
    assert!((dur - 2.0).abs() < 0.05, "duration {dur}");

    // The decoded video matches the rendered frames (PSNR of frame 30).
    if have("ffmpeg") {
        let dec = Command::new("ffmpeg")
            .args(["-v", "error", "-i"])
            .arg(&out)
            .args(["-f", "rawvideo", "-pix_fmt", "rgba", "-"])
            .output()
            .unwrap();
        assert!(dec.status.success(), "{}", common::text(&dec));
        let frame = 320 * 180 * 4;
        assert_eq!(dec.stdout.len(), 60 * frame);
        let decoded = &dec.stdout[30 * frame..31 * frame];
        let mse: f64 = decoded
            .chunks_exact(4)
            .zip(f1.chunks_exact(4))
            .map(|(a, b)| {
                (0..3)
                    .map(|c| (f64::from(a[c]) - f64::from(b[c])).powi(2))
                    .sum::<f64>()
            })
            .sum::<f64>()
            / (320.0 * 180.0 * 3.0);
        let psnr = 10.0 * (255.0f64.powi(2) / mse.max(1e-9)).log10();
        assert!(
            psnr > 28.0,
            "decoded frame 30 is far from the rendered one: PSNR {psnr:.1} dB"
        );
    }
}

#[test]
fn flywheel_angle_in_the_image_follows_the_simulated_angle() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = run_dir(tmp.path());
    let frames = tmp.path().join("frames");
    let (from, fps) = (11.0, 10u32);
    let o = wec()
        .arg("render")
        .arg(&dir)
        .args(["--from", "11", "--to", "13", "--fps", "10"])
        .args(["--width", "240", "--height", "240", "--camera", "flywheel"])
        .arg("--out")
        .arg(tmp.path().join("fly.mp4"))
        .arg("--frames")
        .arg(&frames)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", common::text(&o));
    let samples = read_run_samples(&dir).unwrap();
    let mut checked = 0;
    let mut moved = 0.0f64;
    let mut previous: Option<f64> = None;
    let mut seen = Vec::new();
    for k in 0..20 {
        let t = from + k as f64 / f64::from(fps);
        let expected = sample_at(&samples, t).flywheel_angle_rad;
        if let Some(p) = previous {
            moved += (expected - p).abs();
        }
        previous = Some(expected);
        let (w, h, img) = read_png(&frames.join(format!("frame_{k:05}.png"))).unwrap();
        // The marker spoke: magenta, a hue found nowhere else in the scene.
        let (cx, cy) = (f64::from(w) / 2.0, f64::from(h) / 2.0);
        let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
        for (i, p) in img.chunks_exact(4).enumerate() {
            let (r, g, b) = (i32::from(p[0]), i32::from(p[1]), i32::from(p[2]));
            if r > 90 && b > 80 && 5 * g < 3 * r.min(b) {
                let x = (i % w as usize) as f64 + 0.5 - cx;
                let y = cy - ((i / w as usize) as f64 + 0.5);
                if (x * x + y * y).sqrt() > 0.15 * f64::from(w) {
                    sx += x;
                    sy += y;
                    n += 1;
                }
            }
        }
        if n < 15 {
            // Hidden behind the caliper or a pedestal at this instant.
            continue;
        }
        seen.push((k, t, n, sx, sy, expected));
    }
    // A spoke partly hidden (behind the caliper) has its visible part's centroid off its
    // axis: judged only where most of it shows.
    let most = seen.iter().map(|f| f.2).max().unwrap_or(0);
    for &(k, t, n, sx, sy, expected) in &seen {
        if 10 * n < 7 * most {
            continue;
        }
        // Seen from +y with z up, screen right is −x: the spoke at world angle θ (from +x
        // towards +z) appears at screen angle π − θ.
        let psi = sy.atan2(sx);
        let theta = std::f64::consts::PI - psi;
        let diff = (theta - expected).rem_euclid(std::f64::consts::TAU);
        let diff = diff.min(std::f64::consts::TAU - diff);
        assert!(
            diff < 5f64.to_radians(),
            "frame {k} (t = {t:.2} s): spoke at {:.1}°, simulated {:.1}° (mod 360)",
            theta.to_degrees().rem_euclid(360.0),
            expected.to_degrees().rem_euclid(360.0)
        );
        checked += 1;
    }
    assert!(
        checked >= 12,
        "the marker spoke was found in only {checked} of 20 frames"
    );
    assert!(
        moved > 1.0,
        "the flywheel hardly turned ({moved:.2} rad): a weak test"
    );
}

#[test]
fn two_run_folders_side_by_side() {
    let tmp = tempfile::tempdir().unwrap();
    let a = run_dir(tmp.path());
    let b = tmp.path().join("heavy");
    let o = Command::new(env!("CARGO_BIN_EXE_wec"))
        .arg("run")
        .arg(scenario())
        .args(SHORT)
        .args(["--set", "pto.load_coefficient=0.4", "--out"])
        .arg(&b)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", common::text(&o));
    let out = tmp.path().join("sbs.mp4");
    let o = wec()
        .arg("render")
        .arg(&a)
        .arg("--side-by-side")
        .arg(&b)
        .args([
            "--from", "12", "--to", "12.5", "--width", "320", "--height", "120", "--hud",
        ])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    // The second run was made with --set: its scenario file alone does not describe it,
    // unless the override leaves the wave alone (it does: only the load changes).
    assert!(o.status.success(), "{}", common::text(&o));
    assert!(out.is_file());
}

fn bad(args: &[&str], env: Option<(&str, &str)>) -> String {
    let mut c = wec();
    if let Some((k, v)) = env {
        c.env(k, v);
    }
    let o = c.args(args).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", common::text(&o));
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn no_adapter_is_bad_input() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("x.mp4");
    let s = scenario();
    let err = bad(
        &[
            "render",
            s.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        Some(("WGPU_BACKEND", "metal")),
    );
    assert!(err.contains("no graphics adapter"), "{err}");
    assert!(err.contains("WGPU_BACKEND"), "{err}");
}

#[test]
fn unwritable_output_is_bad_input() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("plain-file");
    std::fs::write(&file, b"x").unwrap();
    let out = file.join("x.mp4");
    let s = scenario();
    let err = bad(
        &[
            "render",
            s.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        None,
    );
    assert!(err.contains("--out"), "{err}");
    let err = bad(
        &[
            "render",
            s.to_str().unwrap(),
            "--out",
            tmp.path().to_str().unwrap(),
        ],
        None,
    );
    assert!(err.contains("is a folder"), "{err}");
}

#[test]
fn sizes_out_of_range_are_bad_input() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("x.mp4");
    let s = scenario();
    let (s, o) = (s.to_str().unwrap(), out.to_str().unwrap());
    let err = bad(&["render", s, "--out", o, "--width", "0"], None);
    assert!(err.contains("--width"), "{err}");
    let err = bad(
        &["render", s, "--out", o, "--width", "321", "--height", "180"],
        None,
    );
    assert!(err.contains("even"), "{err}");
    let err = bad(
        &[
            "render", s, "--out", o, "--width", "400000", "--height", "180",
        ],
        None,
    );
    assert!(err.contains("largest texture"), "{err}");
    let err = bad(&["render", s, "--out", o, "--fps", "0"], None);
    assert!(err.contains("--fps"), "{err}");
}

#[test]
fn run_folder_without_poses_is_bad_input() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("empty-run");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("summary.json"), b"{}").unwrap();
    let out = tmp.path().join("x.mp4");
    let err = bad(
        &[
            "render",
            dir.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        None,
    );
    assert!(err.contains("no poses"), "{err}");
    assert!(err.contains("wec run"), "{err}");
    // A timeseries without the joint columns (an older run) has no poses either.
    std::fs::write(
        dir.join("timeseries.csv"),
        b"time_s,buoy_position_m\n0,0\n0.01,0\n",
    )
    .unwrap();
    let err = bad(
        &[
            "render",
            dir.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        None,
    );
    assert!(
        err.contains("no poses") && err.contains("pinion_up_angle_rad"),
        "{err}"
    );
}

#[test]
fn unknown_model_is_bad_input() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("x.mp4");
    let s = scenario();
    let err = bad(
        &[
            "render",
            s.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--model",
            "bogus",
        ],
        None,
    );
    assert!(
        err.contains("--model bogus") && err.contains("lumped"),
        "{err}"
    );
}

/// Mesa's Vulkan device-select layer, the part of the graphics stack that prints
/// "XDG_RUNTIME_DIR is invalid or not set" when there is no desktop session.
const DEVICE_SELECT_LAYER: &str =
    "/usr/share/vulkan/implicit_layer.d/VkLayer_MESA_device_select.json";

/// Renders two small frames with every backend the machine has (no `WGPU_BACKEND`) and
/// no desktop session (`XDG_RUNTIME_DIR` unset); (status ok, stderr).
fn render_two_frames(extra_env: &[(&str, &str)]) -> (bool, String) {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("two.mp4");
    let o = Command::new(env!("CARGO_BIN_EXE_wec"))
        .env_remove("WGPU_BACKEND")
        .env_remove("XDG_RUNTIME_DIR")
        .env_remove("WEC_GRAPHICS_LOG")
        .envs(extra_env.iter().copied())
        .arg("render")
        .arg(scenario())
        .args(SHORT)
        .args([
            "--out",
            out.to_str().unwrap(),
            "--width",
            "96",
            "--height",
            "64",
        ])
        .args(["--fps", "2", "--from", "12", "--to", "13"])
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// A render that works prints only its own lines: what the graphics stack says while it
/// starts is held back (and `WEC_GRAPHICS_LOG=1` lets it through, which on a machine with
/// Mesa's device-select layer is the XDG_RUNTIME_DIR message itself).
#[test]
fn a_working_render_shows_no_graphics_stack_messages() {
    let (ok, err) = render_two_frames(&[]);
    if !ok && err.contains("no graphics adapter") {
        eprintln!("SKIPPED: no graphics adapter (install Mesa's EGL: libegl1 libgl1-mesa-dri)");
        return;
    }
    assert!(ok, "{err}");
    let ours = ["rendering", "wrote ", "  render "];
    for line in err.lines() {
        assert!(
            ours.iter().any(|p| line.starts_with(p)),
            "a line that is not the renderer's: {line:?}\n{err}"
        );
    }
    assert!(!err.contains("XDG_RUNTIME_DIR"), "{err}");
    if Path::new(DEVICE_SELECT_LAYER).is_file() {
        let (ok, loud) = render_two_frames(&[("WEC_GRAPHICS_LOG", "1")]);
        assert!(ok, "{loud}");
        assert!(loud.contains("XDG_RUNTIME_DIR"), "{loud}");
    } else {
        eprintln!("(no Mesa Vulkan device-select layer here: the loud run is not checked)");
    }
}

/// `wec render` of a followed rig's folder: the rig as its sensors saw it beside the twin
/// as it estimated it. The two runs are the follow.csv's columns (the measured ones held
/// between readings, the flywheel angles the speeds integrated), and the video shows both
/// halves moving.
#[test]
fn a_followed_rig_renders_measured_beside_the_twin() {
    let tmp = tempfile::tempdir().unwrap();
    // Absolute: the followed folder's summary names it, and this test reads the folder
    // from the package's directory.
    let rig_scn = common::repo().join("assets/scenarios/follow/pm-rig.toml");
    let rig_scn = rig_scn.to_str().unwrap();
    let short = [
        "--set",
        "simulation.duration_s=16",
        "--set",
        "simulation.window_s=4",
    ];
    let mut rig_args = vec!["--set", "pto.load_coefficient=0.13"];
    rig_args.extend_from_slice(&short);
    let rig = common::run_rig(tmp.path(), rig_scn, &rig_args);
    let follow = common::follow_rig(tmp.path(), &rig, rig_scn, &short);

    // The two runs are follow.csv's columns.
    let [measured, twin] = wec::run_source::load_follow(&follow).unwrap();
    let text = std::fs::read_to_string(follow.join("follow.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (c_x, c_xe, c_w) = (
        col("buoy_position_m_measured"),
        col("buoy_position_m_estimate"),
        col("flywheel_speed_rad_s_estimate"),
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(measured.samples.len(), rows.len());
    assert_eq!(twin.samples.len(), rows.len());
    let mut angle = 0.0;
    let mut last_x = f64::NAN;
    for (i, r) in rows.iter().enumerate() {
        if let Ok(x) = r[c_x].parse::<f64>() {
            last_x = x;
        }
        assert_eq!(measured.samples[i].buoy_position_m, last_x, "row {i}");
        assert_eq!(
            twin.samples[i].buoy_position_m,
            r[c_xe].parse::<f64>().unwrap()
        );
        if i > 0 {
            let w0: f64 = rows[i - 1][c_w].parse().unwrap();
            let w1: f64 = r[c_w].parse().unwrap();
            angle += 0.5 * (w0 + w1) * (twin.samples[i].time_s - twin.samples[i - 1].time_s);
        }
    }
    let end = twin.samples.last().unwrap().flywheel_angle_rad;
    assert!(
        (end - angle).abs() <= 1e-9 * angle.abs(),
        "{end} against {angle}"
    );
    assert!(angle > 1.0, "the twin's flywheel turned: {angle} rad");

    // The video: both halves move.
    let out = tmp.path().join("follow.mp4");
    let frames = tmp.path().join("frames");
    let o = wec()
        .arg("render")
        .arg(&follow)
        .args(["--from", "12", "--to", "13", "--fps", "10"])
        .args([
            "--width", "640", "--height", "180", "--camera", "pto", "--hud",
        ])
        .arg("--out")
        .arg(&out)
        .arg("--frames")
        .arg(&frames)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", common::text(&o));
    assert!(out.is_file());
    let (w, h, f0) = read_png(&frames.join("frame_00000.png")).unwrap();
    let (_, _, f1) = read_png(&frames.join("frame_00005.png")).unwrap();
    assert_eq!((w, h), (640, 180));
    for half in 0..2 {
        let changed = f0
            .chunks_exact(4)
            .zip(f1.chunks_exact(4))
            .enumerate()
            .filter(|(i, (a, b))| {
                (i % 640) / 320 == half && (0..3).any(|c| a[c].abs_diff(b[c]) > 30)
            })
            .count();
        assert!(
            changed > 200,
            "half {half}: only {changed} pixels changed in 0.5 s"
        );
    }
    // --side-by-side does not apply to a followed rig's folder.
    let o = wec()
        .arg("render")
        .arg(&follow)
        .arg("--side-by-side")
        .arg(&follow)
        .arg("--out")
        .arg(tmp.path().join("x.mp4"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", common::text(&o));
}
