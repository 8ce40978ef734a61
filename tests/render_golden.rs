#![allow(clippy::unwrap_used, clippy::expect_used, clippy::approx_constant)]
//! Golden images of the renderer on the CPU adapter (Mesa's llvmpipe through GL/EGL):
//! a few fixed frames of chapter-3 case 2 at 320×180, compared with `tests/golden/*.png`
//! within a tolerance. Regenerate with `WEC_BLESS=1 cargo test -p wec --test
//! render_golden` (see tests/golden/README.md) after a deliberate change to the scene.

use std::path::{Path, PathBuf};

use wec::playback::sample_at;
use wec::render::video::{read_png, write_png};
use wec::render::{Antialias, CameraPreset, Renderer, View};
use wec::run_source::{scene_of, LoadedRun};

const W: u32 = 320;
const H: u32 = 180;

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/golden")
}

/// The CPU adapter: GL through EGL, Mesa's software rasteriser.
fn force_cpu_adapter() {
    std::env::set_var("WGPU_BACKEND", "gl");
    std::env::set_var("LIBGL_ALWAYS_SOFTWARE", "1");
}

fn short_run() -> LoadedRun {
    let path = wec::commands::demo::demo_scenario();
    let scenario = twin::scenario::Scenario::load(
        &path,
        &[
            "simulation.duration_s=13".to_string(),
            "simulation.window_s=2".to_string(),
        ],
    )
    .unwrap();
    let out = twin::run::run(
        twin::ModelKind::Lumped,
        &scenario,
        &mut twin::run::NoObserver,
    )
    .unwrap();
    LoadedRun {
        samples: out.samples,
        scenario,
        label: "lumped".into(),
        mechanism: Vec::new(),
    }
}

/// Mean absolute channel difference, and the fraction of pixels whose largest channel
/// difference exceeds 40.
fn compare(a: &[u8], b: &[u8]) -> (f64, f64) {
    let mut sum = 0u64;
    let mut bad = 0usize;
    for (p, q) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        let mut worst = 0u8;
        for c in 0..3 {
            let d = p[c].abs_diff(q[c]);
            sum += u64::from(d);
            worst = worst.max(d);
        }
        if worst > 40 {
            bad += 1;
        }
    }
    let n = (a.len() / 4).max(1);
    (sum as f64 / (3 * n) as f64, bad as f64 / n as f64)
}

#[test]
fn golden_frames_on_the_cpu_adapter() {
    force_cpu_adapter();
    let run = short_run();
    let scene = scene_of(&run).unwrap();
    let mech = twin::mechanism::Mechanism::load(&twin::mechanism::default_urdf()).unwrap();
    let mut renderer = Renderer::new(&mech, W, H, 1).unwrap();
    let adapter = renderer.adapter();
    if !adapter.to_lowercase().contains("llvmpipe") {
        eprintln!("SKIPPED: golden images are for Mesa's llvmpipe; this adapter is {adapter}");
        return;
    }
    let bless = std::env::var_os("WEC_BLESS").is_some();
    let cases = [
        ("overview_t11.0_hud", CameraPreset::Overview, 11.0, true),
        ("pto_t11.5", CameraPreset::Pto, 11.5, false),
        ("side_t12.0", CameraPreset::Side, 12.0, false),
        ("flywheel_t12.5", CameraPreset::Flywheel, 12.5, false),
    ];
    let mut failures = Vec::new();
    let out_dir = std::env::temp_dir().join("wec-golden-actual");
    std::fs::create_dir_all(&out_dir).unwrap();
    let mut first: Option<Vec<u8>> = None;
    for (name, camera, t, hud) in cases {
        let sample = sample_at(&run.samples, t);
        let mut rgba = Vec::new();
        renderer
            .render(
                &[View {
                    scene: &scene,
                    sample: &sample,
                    camera,
                }],
                hud,
                &mut rgba,
            )
            .unwrap();
        // Same inputs, same adapter: the same frame.
        if first.is_none() {
            let mut again = Vec::new();
            renderer
                .render(
                    &[View {
                        scene: &scene,
                        sample: &sample,
                        camera,
                    }],
                    hud,
                    &mut again,
                )
                .unwrap();
            assert!(
                again == rgba,
                "rendering the same frame twice gave different pixels"
            );
            first = Some(rgba.clone());
        }
        let golden = golden_dir().join(format!("{name}.png"));
        if bless {
            std::fs::create_dir_all(golden_dir()).unwrap();
            write_png(&golden, W, H, &rgba).unwrap();
            continue;
        }
        let (gw, gh, expected) = read_png(&golden).unwrap_or_else(|e| {
            panic!("{e}; regenerate the goldens with WEC_BLESS=1 (tests/golden/README.md)")
        });
        assert_eq!((gw, gh), (W, H), "{}", golden.display());
        let (mean, frac) = compare(&rgba, &expected);
        let actual = out_dir.join(format!("{name}.png"));
        write_png(&actual, W, H, &rgba).unwrap();
        if mean > 2.0 || frac > 0.01 {
            failures.push(format!(
                "{name}: mean difference {mean:.2}, {:.2} % of pixels off by > 40 (actual in {})",
                frac * 100.0,
                actual.display()
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "golden images differ:\n{}",
        failures.join("\n")
    );
}

#[test]
fn views_side_by_side_fill_their_halves() {
    force_cpu_adapter();
    let run = short_run();
    let scene = scene_of(&run).unwrap();
    let mech = twin::mechanism::Mechanism::load(&twin::mechanism::default_urdf()).unwrap();
    let mut one = Renderer::new(&mech, W / 2, H, 1).unwrap();
    let mut two = Renderer::new(&mech, W, H, 2).unwrap();
    let (a, b) = (sample_at(&run.samples, 11.0), sample_at(&run.samples, 12.0));
    let view = |s| View {
        scene: &scene,
        sample: s,
        camera: CameraPreset::Side,
    };
    let mut left = Vec::new();
    let mut right = Vec::new();
    let mut both = Vec::new();
    one.render(&[view(&a)], false, &mut left).unwrap();
    one.render(&[view(&b)], false, &mut right).unwrap();
    two.render(&[view(&a), view(&b)], false, &mut both).unwrap();
    let half = (W / 2 * 4) as usize;
    let mut l2 = Vec::new();
    let mut r2 = Vec::new();
    for row in both.chunks_exact((W * 4) as usize) {
        l2.extend_from_slice(&row[..half]);
        r2.extend_from_slice(&row[half..]);
    }
    let (ml, _) = compare(&left, &l2);
    let (mr, _) = compare(&right, &r2);
    assert!(
        ml < 1.0 && mr < 1.0,
        "halves differ from single views: {ml:.2}, {mr:.2}"
    );
    let (mab, _) = compare(&left, &right);
    assert!(mab > 0.2, "the two instants look the same ({mab:.3})");
}

/// Pixels of a frame that are neither of their two horizontal neighbours' colours nor
/// between them in any channel wider than 8: a measure of how many intermediate tones
/// edges carry, so an anti-aliased frame has more of them.
fn blended_edge_pixels(rgba: &[u8], w: usize) -> usize {
    let mut n = 0;
    for row in rgba.chunks_exact(w * 4) {
        for x in 1..w - 1 {
            let (l, m, r) = (&row[(x - 1) * 4..], &row[x * 4..], &row[(x + 1) * 4..]);
            let strictly_between = (0..3).any(|c| {
                let (lo, hi) = (u16::from(l[c].min(r[c])), u16::from(l[c].max(r[c])));
                let mid = u16::from(m[c]);
                hi - lo > 24 && mid > lo + 8 && mid + 8 < hi
            });
            if strictly_between {
                n += 1;
            }
        }
    }
    n
}

/// FXAA is on by default: the frame differs from the raw one only near edges, and it
/// has more intermediate tones across edges than the raw frame.
#[test]
fn fxaa_smooths_edges_and_leaves_flat_areas() {
    force_cpu_adapter();
    let run = short_run();
    let scene = scene_of(&run).unwrap();
    let mech = twin::mechanism::Mechanism::load(&twin::mechanism::default_urdf()).unwrap();
    let mut fxaa = Renderer::new(&mech, W, H, 1).unwrap();
    let mut raw = Renderer::with_antialias(&mech, W, H, 1, Antialias::None).unwrap();
    assert!(fxaa.adapter().ends_with("FXAA"), "{}", fxaa.adapter());
    let sample = sample_at(&run.samples, 11.5);
    let view = View {
        scene: &scene,
        sample: &sample,
        camera: CameraPreset::Pto,
    };
    let (mut a, mut b) = (Vec::new(), Vec::new());
    fxaa.render(&[view], false, &mut a).unwrap();
    raw.render(&[view], false, &mut b).unwrap();
    let (changed_px, _) = changed(&a, &b);
    let (mean, _) = compare(&a, &b);
    assert!(changed_px > 100, "FXAA changed only {changed_px} pixels");
    assert!(mean < 5.0, "FXAA changed flat areas too (mean {mean:.2})");
    let (ea, eb) = (
        blended_edge_pixels(&a, W as usize),
        blended_edge_pixels(&b, W as usize),
    );
    assert!(
        ea as f64 > 1.2 * eb as f64,
        "edge tones: {ea} with FXAA, {eb} without"
    );
}

/// Pixels whose largest channel differs by more than 40 between two frames, and the mean
/// red-minus-green of those pixels in `a`.
fn changed(a: &[u8], b: &[u8]) -> (usize, f64) {
    let mut n = 0usize;
    let mut warmth = 0.0;
    for (p, q) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        if (0..3).any(|c| p[c].abs_diff(q[c]) > 40) {
            n += 1;
            warmth += f64::from(p[0]) - f64::from(p[1]);
        }
    }
    (n, if n > 0 { warmth / n as f64 } else { 0.0 })
}

/// The controllers are drawn from their signals: the HFW's oil covers more of the
/// flywheel as the fill grows, and the CSM's cylinders show through the cut-away hull,
/// redder at a higher cylinder force.
#[test]
fn controllers_are_drawn_from_their_signals() {
    force_cpu_adapter();
    let run = short_run();
    let plain = scene_of(&run).unwrap();
    let mech = twin::mechanism::Mechanism::load(&twin::mechanism::default_urdf()).unwrap();
    let mut renderer = Renderer::new(&mech, W, H, 1).unwrap();
    let base = sample_at(&run.samples, 12.0);
    let mut frame = |scene: &wec::render::RunScene, sample: &twin::run::Sample, camera| {
        let mut rgba = Vec::new();
        renderer
            .render(
                &[View {
                    scene,
                    sample,
                    camera,
                }],
                false,
                &mut rgba,
            )
            .unwrap();
        rgba
    };
    let hfw = plain.clone().with_controls(wec::render::ControlVisuals {
        hfw: true,
        csm_force_max_n: None,
    });
    let reference = frame(&plain, &base, CameraPreset::Flywheel);
    let mut counts = Vec::new();
    for fill in [0.0, 0.25, 0.5, 1.0] {
        let s = twin::run::Sample {
            hfw_fill_fraction: fill,
            ..base
        };
        let (n, warmth) = changed(&frame(&hfw, &s, CameraPreset::Flywheel), &reference);
        if fill > 0.0 {
            assert!(
                warmth > 25.0,
                "fill {fill}: the oil is not orange ({warmth})"
            );
        }
        counts.push(n);
    }
    assert_eq!(counts[0], 0, "an empty channel changed the frame");
    assert!(
        counts.windows(2).all(|w| w[1] > w[0]),
        "oil pixels do not grow with the fill: {counts:?}"
    );
    let csm = plain.clone().with_controls(wec::render::ControlVisuals {
        hfw: false,
        csm_force_max_n: Some(4000.0),
    });
    let reference = frame(&plain, &base, CameraPreset::Side);
    let at = |force: f64| twin::run::Sample {
        csm_cylinder_force_n: force,
        ..base
    };
    let low = frame(&csm, &at(0.0), CameraPreset::Side);
    let high = frame(&csm, &at(4000.0), CameraPreset::Side);
    let (n_cut, _) = changed(&low, &reference);
    assert!(
        n_cut > 200,
        "the cut-away hull and cylinders changed {n_cut} pixels"
    );
    // Between no force and the largest only the barrels change: grey to red.
    let (n_high, warm_high) = changed(&high, &low);
    let (_, warm_low) = changed(&low, &high);
    assert!(n_high > 20, "{n_high} barrel pixels changed");
    assert!(
        warm_high > warm_low + 30.0,
        "the barrels do not redden with the force: {warm_low} → {warm_high}"
    );
}
