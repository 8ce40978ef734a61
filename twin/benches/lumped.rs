//! 60 s of the chapter-3 case 2 with the lumped model (the setup — database resolution
//! and state-space fit — is timed separately), 300 s of chapter 4's irregular sea, and
//! 90 s of chapter 4's regular case 2 with the supplementary-inertia controller on and
//! off. Real-time factor = simulated
//! time / time per run.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion};
use twin::run::{self, NoObserver};
use twin::scenario::Scenario;

fn scenario(set: &[&str]) -> Scenario {
    scenario_file("ch3-case2.toml", set)
}

fn scenario_file(name: &str, set: &[&str]) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/scenarios/thesis")
        .join(name);
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    Scenario::load(&path, &set).unwrap()
}

fn bench(c: &mut Criterion) {
    let scn = scenario(&[]);
    let setup = run::setup(&scn).unwrap();
    let mut g = c.benchmark_group("lumped");
    g.sample_size(30);
    g.bench_function("ch3-case2 60 s", |b| {
        b.iter(|| {
            run::run_setup(
                twin::ModelKind::Lumped,
                &setup,
                &mut twin::model::NoHooks,
                &mut NoObserver,
            )
            .unwrap()
        })
    });
    // The same run for its summary alone, as `wec sweep` runs it: no sample computed.
    g.bench_function("ch3-case2 60 s figures only", |b| {
        b.iter(|| {
            run::run_setup(
                twin::ModelKind::Lumped,
                &setup,
                &mut twin::model::NoHooks,
                &mut run::FiguresOnly,
            )
            .unwrap()
        })
    });
    let constant = run::setup(&scenario(&["hydro.radiation=constant"])).unwrap();
    g.bench_function("ch3-case2 60 s constant radiation", |b| {
        b.iter(|| {
            run::run_setup(
                twin::ModelKind::Lumped,
                &constant,
                &mut twin::model::NoHooks,
                &mut NoObserver,
            )
            .unwrap()
        })
    });
    // The study's irregular sea (200 components) without its controller: the cost of
    // the wave's sums (README, speed).
    let irregular = run::setup(&scenario_file(
        "ch4-irregular-pm.toml",
        &["control.inertia.enabled=false"],
    ))
    .unwrap();
    g.sample_size(10);
    g.bench_function("ch4-irregular-pm 300 s control off", |b| {
        b.iter(|| {
            run::run_setup(
                twin::ModelKind::Lumped,
                &irregular,
                &mut twin::model::NoHooks,
                &mut NoObserver,
            )
            .unwrap()
        })
    });
    // The same sea at the regular waves' 10 ms step (without the controller the step
    // meets the accuracy rule there: README, speed).
    let irregular_10ms = run::setup(&scenario_file(
        "ch4-irregular-pm.toml",
        &["control.inertia.enabled=false", "simulation.dt_s=0.01"],
    ))
    .unwrap();
    g.bench_function("ch4-irregular-pm 300 s control off, 10 ms step", |b| {
        b.iter(|| {
            run::run_setup(
                twin::ModelKind::Lumped,
                &irregular_10ms,
                &mut twin::model::NoHooks,
                &mut NoObserver,
            )
            .unwrap()
        })
    });
    // At the regular waves' 20 ms step (within 1e-5 of the converged reference
    // without the controller: README, speed), for the summary alone.
    let irregular_20ms = run::setup(&scenario_file(
        "ch4-irregular-pm.toml",
        &["control.inertia.enabled=false", "simulation.dt_s=0.02"],
    ))
    .unwrap();
    g.bench_function(
        "ch4-irregular-pm 300 s control off, 20 ms step, figures only",
        |b| {
            b.iter(|| {
                run::run_setup(
                    twin::ModelKind::Lumped,
                    &irregular_20ms,
                    &mut twin::model::NoHooks,
                    &mut run::FiguresOnly,
                )
                .unwrap()
            })
        },
    );
    g.sample_size(30);
    for (name, file, set) in [
        (
            "ch4-regular-case2 90 s control on",
            "ch4-regular-case2.toml",
            "control.inertia.enabled=true",
        ),
        (
            "ch4-regular-case2 90 s control off",
            "ch4-regular-case2.toml",
            "control.inertia.enabled=false",
        ),
        (
            "ch5-case3 60 s CSM auto",
            "ch5-case3.toml",
            "control.stiffness.mode=auto",
        ),
        (
            "ch5-case3 60 s CSM off",
            "ch5-case3.toml",
            "control.stiffness.mode=off",
        ),
    ] {
        let setup = run::setup(&scenario_file(file, &[set])).unwrap();
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut hooks = run::scenario_hooks(&setup).unwrap();
                run::run_setup(
                    twin::ModelKind::Lumped,
                    &setup,
                    hooks.as_mut(),
                    &mut NoObserver,
                )
                .unwrap()
            })
        });
    }
    g.sample_size(10);
    g.bench_function("ch3-case2 setup (database + state-space fit)", |b| {
        b.iter(|| run::setup(&scn).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
