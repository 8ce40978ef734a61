//! 60 s of the chapter-3 case 2 with the multibody model (setup excluded). Real-time
//! factor = 60 s / time per run.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion};
use twin::run::{self, NoObserver};
use twin::scenario::Scenario;

fn bench(c: &mut Criterion) {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/scenarios/thesis/ch3-case2.toml");
    let scn = Scenario::load(&path, &[]).unwrap();
    let setup = run::setup(&scn).unwrap();
    let mut g = c.benchmark_group("multibody");
    g.sample_size(10);
    g.bench_function("ch3-case2 60 s", |b| {
        b.iter(|| {
            run::run_setup(
                twin::ModelKind::Multibody,
                &setup,
                &mut twin::model::NoHooks,
                &mut NoObserver,
            )
            .unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
