//! Cost of recording a run: the chapter-3 case 2 over 20 s (2001 samples at 100 Hz) run
//! without an observer, recorded from its samples alone, and run while recording.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion};
use twin::run::{self, Observer};
use twin::scenario::Scenario;
use wec::record::{mechanism_for, DatabaseIdentity, Recorder, RecordingInfo, RunStatus};

fn scenario() -> Scenario {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/scenarios/thesis/ch3-case2.toml");
    Scenario::load(
        &path,
        &[
            "simulation.duration_s=20".into(),
            "simulation.window_s=5".into(),
        ],
    )
    .unwrap()
}

fn bench(c: &mut Criterion) {
    let scn = scenario();
    let setup = run::setup(&scn).unwrap();
    let samples = run::run_setup(
        twin::ModelKind::Lumped,
        &setup,
        &mut twin::model::NoHooks,
        &mut run::NoObserver,
    )
    .unwrap()
    .samples;
    let mech = mechanism_for(&scn).unwrap();
    let db = DatabaseIdentity::of(&setup.database.source, &run::default_database());
    let info = RecordingInfo {
        scenario: &scn,
        model: "lumped",
        database: &db,
        wave: &setup.wave,
        mechanism: &mech,
    };
    let dir = tempfile::tempdir().unwrap();
    let mut g = c.benchmark_group("ch3-case2 20 s");
    g.sample_size(10);
    g.bench_function("run, no recording", |b| {
        b.iter(|| {
            run::run_setup(
                twin::ModelKind::Lumped,
                &setup,
                &mut twin::model::NoHooks,
                &mut run::NoObserver,
            )
            .unwrap()
        })
    });
    g.bench_function("record 2001 samples", |b| {
        b.iter(|| {
            let mut r = Recorder::create(dir.path(), &info).unwrap();
            for s in &samples {
                assert!(r.sample(s));
            }
            r.finish(None, &RunStatus::Complete).unwrap()
        })
    });
    g.bench_function("run while recording", |b| {
        b.iter(|| {
            let mut r = Recorder::create(dir.path(), &info).unwrap();
            run::run_setup(
                twin::ModelKind::Lumped,
                &setup,
                &mut twin::model::NoHooks,
                &mut r,
            )
            .unwrap();
            r.finish(None, &RunStatus::Complete).unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
