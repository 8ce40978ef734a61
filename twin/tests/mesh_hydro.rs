//! The hull mesh models as scenario keys: defaults, the mesh hydrostatics' equilibrium,
//! and a bad hull refused naming its file and edge.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use twin::hydro::force::{FroudeKrylovChoice, HydrostaticChoice};
use twin::run;
use twin::scenario::Scenario;

fn scenario(name: &str, set: &[String]) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/scenarios")
        .join(name);
    Scenario::load(&path, set).unwrap()
}

#[test]
fn defaults_are_sphere_cap_and_linear_fk() {
    let s = scenario("thesis/ch3-case2.toml", &[]);
    let setup = run::setup(&s).unwrap();
    assert_eq!(
        setup.hydro.config().hydrostatics,
        HydrostaticChoice::SphereCap
    );
    assert_eq!(
        setup.hydro.config().froude_krylov,
        FroudeKrylovChoice::Linear
    );
    assert!(setup.hydro.mesh.is_none());
}

#[test]
fn mesh_hydrostatics_float_at_rest_and_stiffen_like_the_cap() {
    let s = scenario(
        "thesis/ch3-case2.toml",
        &["hydro.hydrostatics=\"mesh\"".into()],
    );
    let h = run::setup(&s).unwrap().hydro;
    assert!(h.mesh.is_some());
    assert!(
        h.buoyancy_net_n(0.0).abs() < 1e-6,
        "{}",
        h.buoyancy_net_n(0.0)
    );
    let dz = 1e-3;
    let k = -(h.buoyancy_net_n(dz) - h.buoyancy_net_n(-dz)) / (2.0 * dz);
    let r_wl = twin::hydro::hydrostatics::waterplane_radius_m(0.6, h.draft_m);
    let k_cap = 1000.0 * 9.81 * std::f64::consts::PI * r_wl * r_wl;
    assert!((k - k_cap).abs() < 0.03 * k_cap, "{k} vs {k_cap}");
}

#[test]
fn an_open_hull_is_refused_naming_the_file_and_edge() {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("open.obj");
    // A tetrahedron missing a face.
    std::fs::write(
        &obj,
        "v 0 0 -1\nv 1 0 -1\nv 0 1 -1\nv 0 0 0\nf 1 3 2\nf 1 2 4\nf 2 3 4\n",
    )
    .unwrap();
    let s = scenario(
        "thesis/ch3-case2.toml",
        &[
            "hydro.hydrostatics=\"mesh\"".into(),
            format!("buoy.mesh={:?}", obj.display().to_string()),
        ],
    );
    let e = run::setup(&s).unwrap_err().to_string();
    assert!(e.contains("open.obj") && e.contains("not closed"), "{e}");
    assert!(e.contains("edge between vertices"), "{e}");
}

/// The mesh Froude–Krylov force on its 10 ms clock against integrating it at every
/// evaluation (`hydro.mesh_dt_s = 0`), in both models on ch3-case2: the generated
/// energy within 0.2 %, both audits closed; and the multibody buoy's poses are served by
/// the still water's shaft table.
#[test]
fn the_froude_krylov_clock_keeps_the_energy_of_every_evaluation() {
    use twin::model::ModelKind;
    let base = [
        "hydro.hydrostatics=\"mesh\"".to_string(),
        "hydro.froude_krylov=\"mesh\"".into(),
        "simulation.duration_s=30".into(),
        "simulation.window_s=10".into(),
    ];
    for kind in [ModelKind::Lumped, ModelKind::Multibody] {
        let run = |extra: &[&str]| {
            let mut set = base.to_vec();
            set.extend(extra.iter().map(|s| s.to_string()));
            let scn = scenario("thesis/ch3-case2.toml", &set);
            run::run(kind, &scn, &mut run::NoObserver).unwrap().summary
        };
        let (clock, every) = (run(&[]), run(&["hydro.mesh_dt_s=0"]));
        let rel =
            (clock.generated_energy_j - every.generated_energy_j).abs() / every.generated_energy_j;
        assert!(
            rel < 2e-3,
            "{kind:?}: {} vs {} J",
            clock.generated_energy_j,
            every.generated_energy_j
        );
        assert!(
            clock.energy_audit.residual_fraction < 5e-3,
            "{:?}",
            clock.energy_audit
        );
    }
    let scn = scenario("thesis/ch3-case2.toml", &base);
    let setup = run::setup(&scn).unwrap();
    let mut m = twin::multibody::build(&setup, twin::multibody::CouplingParams::default()).unwrap();
    for _ in 0..500 {
        m.step().unwrap();
        let pose = m.hull_pose();
        assert!(
            m.hydro().mesh.as_ref().unwrap().table_serves(&pose),
            "{pose:?}"
        );
    }
}
