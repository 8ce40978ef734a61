//! Frames per second of the offscreen renderer and the H.264/MP4 encoder on whatever
//! adapter `WGPU_BACKEND` selects (the CPU adapter, llvmpipe through GL, on the
//! project's machines): `cargo bench -p wec --bench render`. Each iteration is one
//! frame, so frames/s = 1 / time per iteration. `end_to_end` renders and encodes one
//! frame on one thread (`wec render` overlaps the two on two threads). The frame size
//! is `WEC_BENCH_SIZE` (default `1280x720`), the anti-aliasing `WEC_BENCH_AA` (`fxaa`,
//! the default; `msaa`; `none`); `fxaa` times the FXAA pass alone on a rendered frame.

use criterion::{criterion_group, criterion_main, Criterion};

use wec::playback::sample_at;
use wec::render::fxaa::Fxaa;
use wec::render::video::Mp4Encoder;
use wec::render::{Antialias, CameraPreset, Renderer, View};
use wec::run_source::{scene_of, LoadedRun};

/// The frame size of `WEC_BENCH_SIZE` (`WIDTHxHEIGHT`), 1280×720 by default.
fn size() -> (u32, u32) {
    std::env::var("WEC_BENCH_SIZE")
        .ok()
        .and_then(|v| {
            let (w, h) = v.split_once('x')?;
            Some((w.trim().parse().ok()?, h.trim().parse().ok()?))
        })
        .unwrap_or((1280, 720))
}

/// The anti-aliasing of `WEC_BENCH_AA`, FXAA by default.
fn antialias() -> Antialias {
    match std::env::var("WEC_BENCH_AA").ok().as_deref() {
        Some("msaa") => Antialias::Msaa,
        Some("none") => Antialias::None,
        _ => Antialias::Fxaa,
    }
}

fn run() -> Option<LoadedRun> {
    let path = wec::commands::demo::demo_scenario();
    let scenario = twin::scenario::Scenario::load(
        &path,
        &[
            "simulation.duration_s=14".to_string(),
            "simulation.window_s=2".to_string(),
        ],
    )
    .ok()?;
    let out = twin::run::run(
        twin::ModelKind::Lumped,
        &scenario,
        &mut twin::run::NoObserver,
    )
    .ok()?;
    Some(LoadedRun {
        samples: out.samples,
        scenario,
        label: "lumped".into(),
        mechanism: Vec::new(),
    })
}

fn bench(c: &mut Criterion) {
    let Some(run) = run() else {
        eprintln!("cannot run the benchmark scenario");
        return;
    };
    let Ok(scene) = scene_of(&run) else { return };
    let Ok(mech) = twin::mechanism::Mechanism::load(&twin::mechanism::default_urdf()) else {
        return;
    };
    let (w, h) = size();
    let mut renderer = match Renderer::with_antialias(&mech, w, h, 1, antialias()) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("no renderer: {e}");
            return;
        }
    };
    eprintln!("adapter: {}", renderer.adapter());
    let tmp = std::env::temp_dir().join("wec-bench-render");
    let _ = std::fs::create_dir_all(&tmp);
    let mut group = c.benchmark_group(format!("frame_{w}x{h}"));
    group.sample_size(10);
    group.measurement_time(std::time::Duration::from_secs(4));
    let mut rgba = Vec::new();
    let mut t = 10.0;
    group.bench_function("render", |b| {
        b.iter(|| {
            t += 1.0 / 30.0;
            if t > 13.5 {
                t = 10.0;
            }
            let s = sample_at(&run.samples, t);
            let view = View {
                scene: &scene,
                sample: &s,
                camera: CameraPreset::Overview,
            };
            let _ = renderer.render(&[view], true, &mut rgba);
        })
    });
    let raw = {
        let s = sample_at(&run.samples, 11.0);
        let view = View {
            scene: &scene,
            sample: &s,
            camera: CameraPreset::Overview,
        };
        let mut o = Vec::new();
        let _ = renderer.render_scene(&[view], false, &mut o);
        o
    };
    let mut fxaa = Fxaa::default();
    let mut frame = raw.clone();
    group.bench_function("fxaa", |b| {
        b.iter(|| {
            frame.copy_from_slice(&raw);
            fxaa.apply(&mut frame, w as usize, [0, 0, w as usize, h as usize])
        })
    });
    let Ok(mut enc) = Mp4Encoder::create(&tmp.join("encode.mp4"), w, h, 30) else {
        return;
    };
    // Two different frames alternately, so the P-frames carry real motion.
    let other = {
        let s = sample_at(&run.samples, 11.5);
        let view = View {
            scene: &scene,
            sample: &s,
            camera: CameraPreset::Overview,
        };
        let mut o = Vec::new();
        let _ = renderer.render(&[view], true, &mut o);
        o
    };
    let mut flip = false;
    group.bench_function("encode", |b| {
        b.iter(|| {
            flip = !flip;
            enc.push(if flip { &rgba } else { &other })
        })
    });
    let Ok(mut enc2) = Mp4Encoder::create(&tmp.join("e2e.mp4"), w, h, 30) else {
        return;
    };
    group.bench_function("end_to_end", |b| {
        b.iter(|| {
            t += 1.0 / 30.0;
            if t > 13.5 {
                t = 10.0;
            }
            let s = sample_at(&run.samples, t);
            let view = View {
                scene: &scene,
                sample: &s,
                camera: CameraPreset::Overview,
            };
            let _ = renderer.render(&[view], true, &mut rgba);
            let _ = enc2.push(&rgba);
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
