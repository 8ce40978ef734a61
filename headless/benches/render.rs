//! Frames per second of the offscreen renderer and the H.264/MP4 encoder at 1280×720 on
//! whatever adapter `WGPU_BACKEND` selects (the CPU adapter, llvmpipe through GL, on the
//! project's machines): `cargo bench -p wec --bench render`. Each iteration is one
//! frame, so frames/s = 1 / time per iteration. `end_to_end` renders and encodes one
//! frame on one thread (`wec render` overlaps the two on two threads).

use criterion::{criterion_group, criterion_main, Criterion};

use wec::playback::sample_at;
use wec::render::video::Mp4Encoder;
use wec::render::{CameraPreset, Renderer, View};
use wec::run_source::{scene_of, LoadedRun};

const W: u32 = 1280;
const H: u32 = 720;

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
    let mut renderer = match Renderer::new(&mech, W, H, 1) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("no renderer: {e}");
            return;
        }
    };
    eprintln!("adapter: {}", renderer.adapter());
    let tmp = std::env::temp_dir().join("wec-bench-render");
    let _ = std::fs::create_dir_all(&tmp);
    let mut group = c.benchmark_group("frame_1280x720");
    group.sample_size(20);
    group.measurement_time(std::time::Duration::from_secs(8));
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
    let Ok(mut enc) = Mp4Encoder::create(&tmp.join("encode.mp4"), W, H, 30) else {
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
    let Ok(mut enc2) = Mp4Encoder::create(&tmp.join("e2e.mp4"), W, H, 30) else {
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
