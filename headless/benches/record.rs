//! Cost of recording a run, in a regular and an irregular sea: the run without an
//! observer, its samples recorded alone (queued to the recorder's writer thread, the file
//! finished: the encoding and writing's whole cost), and the run while recording.
//!
//! - ch3-case2 over 20 s (2001 samples at 100 Hz), a regular wave;
//! - ch4-irregular-pm over 60 s (6001 samples) with the inertia controller off, 200
//!   components: the water surface's costliest sea.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion};
use twin::run::{self, Observer};
use twin::scenario::Scenario;
use wec::record::{mechanism_for, DatabaseIdentity, Recorder, RecordingInfo, RunStatus};

fn scenario(file: &str, set: &[&str]) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/scenarios/thesis")
        .join(file);
    let set: Vec<String> = set.iter().map(|s| (*s).to_string()).collect();
    Scenario::load(&path, &set).unwrap()
}

fn case(c: &mut Criterion, name: &str, scn: &Scenario) {
    let setup = run::setup(scn).unwrap();
    let samples = run::run_setup(
        twin::ModelKind::Lumped,
        &setup,
        &mut twin::model::NoHooks,
        &mut run::NoObserver,
    )
    .unwrap()
    .samples;
    let mech = mechanism_for(scn).unwrap();
    let db = DatabaseIdentity::of(&setup.database.source, &run::default_database());
    let info = RecordingInfo {
        scenario: scn,
        model: "lumped",
        database: &db,
        wave: &setup.wave,
        mechanism: &mech,
    };
    let dir = tempfile::tempdir().unwrap();
    let mut g = c.benchmark_group(name);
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
    g.bench_function(format!("record {} samples", samples.len()), |b| {
        b.iter(|| {
            let mut r = Recorder::create(dir.path(), &info, None).unwrap();
            for s in &samples {
                assert!(r.sample(s));
            }
            r.finish(None, &RunStatus::Complete).unwrap()
        })
    });
    g.bench_function("run while recording", |b| {
        b.iter(|| {
            let mut r = Recorder::create(dir.path(), &info, None).unwrap();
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

fn bench(c: &mut Criterion) {
    let regular = scenario(
        "ch3-case2.toml",
        &["simulation.duration_s=20", "simulation.window_s=5"],
    );
    case(c, "ch3-case2 20 s", &regular);
    let irregular = scenario(
        "ch4-irregular-pm.toml",
        &[
            "simulation.duration_s=60",
            "simulation.window_s=30",
            "control.inertia.enabled=false",
        ],
    );
    case(c, "ch4-irregular-pm 60 s, inertia off", &irregular);
}

criterion_group!(benches, bench);
criterion_main!(benches);
