//! The hull-mesh pressure element (`twin::hydro::mesh`): one evaluation in still water
//! and one under ch3-case2's wave, for hemispheres of 1024, 4096 and 16384 panels
//! (throughput in panels × evaluations per second), and 60 s of ch3-case2 in both models
//! with the mesh hydrostatics and the mesh Froude–Krylov force on (real-time factor =
//! 60 s / time per run).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use nalgebra::{UnitQuaternion, Vector3};
use twin::hydro::mesh::{HullMesh, HullPose, MeshHydro};
use twin::run::{self, NoObserver};
use twin::scenario::Scenario;

fn scenario(set: &[&str]) -> Scenario {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/scenarios/thesis/ch3-case2.toml");
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    Scenario::load(&path, &set).unwrap()
}

fn element(c: &mut Criterion) {
    let setup = run::setup(&scenario(&[])).unwrap();
    let mut g = c.benchmark_group("mesh element");
    // A displaced, tilted pose and a time well after the ramp.
    let pose = HullPose {
        displacement_m: Vector3::new(0.01, 0.0, 0.05),
        rotation: UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.1),
    };
    let t_s = 30.3;
    for (rings, segments) in [(16, 32), (32, 64), (64, 128)] {
        let hull = HullMesh::hemisphere(0.6, rings, segments);
        let mesh = MeshHydro::new(&hull, 78.0, 1000.0, 9.81, &setup.wave).unwrap();
        g.throughput(Throughput::Elements(mesh.panels as u64));
        g.bench_function(format!("still water {} panels", mesh.panels), |b| {
            b.iter(|| mesh.hydrostatic_net(std::hint::black_box(&pose)))
        });
        g.bench_function(format!("wave {} panels", mesh.panels), |b| {
            b.iter(|| mesh.wave_pressure(std::hint::black_box(t_s), &pose))
        });
    }
    g.finish();
}

fn runs(c: &mut Criterion) {
    let mut g = c.benchmark_group("mesh models ch3-case2 60 s");
    g.sample_size(10);
    for (name, set) in [
        ("mesh hydrostatics", &["hydro.hydrostatics=\"mesh\""][..]),
        (
            "mesh hydrostatics and Froude-Krylov",
            &[
                "hydro.hydrostatics=\"mesh\"",
                "hydro.froude_krylov=\"mesh\"",
            ][..],
        ),
    ] {
        let setup = run::setup(&scenario(set)).unwrap();
        for kind in [twin::ModelKind::Lumped, twin::ModelKind::Multibody] {
            g.bench_function(format!("{kind:?} {name}"), |b| {
                b.iter(|| {
                    run::run_setup(kind, &setup, &mut twin::model::NoHooks, &mut NoObserver)
                        .unwrap()
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, element, runs);
criterion_main!(benches);
