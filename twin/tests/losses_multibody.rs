//! The mechanism's losses in the multibody model against known answers: mesh efficiency
//! under a steady load, side-load friction holding a tilted shaft, clutch drag on a
//! free-wheeling flywheel, true stiction, and the energy audit with every loss on.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use twin::hydro::force::{BuoyHydro, HydroConfig, RadiationChoice};
use twin::model::{Model, NoHooks};
use twin::multibody::CouplingParams;
use twin::run::{self, NoObserver};
use twin::scenario::Scenario;
use twin::waves::WaveField;
use twin::ModelKind;

/// A shipped scenario with the study's lossless mechanism and chapter-3 flywheel (the
/// calibrated losses off), then `set`.
fn scenario(name: &str, set: &[&str]) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/scenarios")
        .join(name);
    let base = [
        "pto.flywheel_inertia_kg_m2=0.0175",
        "pto.losses.rack_mesh_efficiency=1",
        "pto.losses.gear_mesh_efficiency=1",
        "pto.losses.clutch_drag_torque_n_m=0",
        "pto.losses.bearing_drag_torque_n_m=0",
        "pto.losses.bearing_viscous_n_m_s_rad=0",
        "pto.losses.guide_friction_coefficient=0",
    ];
    let set: Vec<String> = base.iter().chain(set).map(|s| s.to_string()).collect();
    Scenario::load(&path, &set).unwrap()
}

/// Still water, no radiation or drag: the setup of a scenario with the force element
/// rebuilt for a quiet tank.
fn quiet_setup(scn: &Scenario) -> run::Setup {
    let mut setup = run::setup(scn).unwrap();
    let config = HydroConfig {
        radiation: RadiationChoice::None,
        drag_coefficient: 0.0,
        ..*setup.hydro.config()
    };
    setup.hydro = BuoyHydro::new(&setup.database, &WaveField::still(1.2, 9.81), config).unwrap();
    setup
}

const NO_BRAKE_OR_FRICTION: [&str; 6] = [
    "pto.brake.breakaway_torque_n_m=0",
    "pto.brake.coulomb_torque_n_m=0",
    "pto.friction.breakaway_force_n=0",
    "pto.friction.coulomb_force_n=0",
    "pto.friction.viscous_coefficient_n_s_m=0",
    "wave.kind=\"still\"",
];

fn steps(m: &mut dyn Model, seconds: f64) {
    for _ in 0..(seconds / m.dt_s()).round() as usize {
        m.step().unwrap();
    }
}

/// A constant force through the engaged path against a linear brake: the steady speed
/// is v = η_r η_g F / (R_u (k_g/r_p)²) and the output power η_r η_g × the input power.
#[test]
fn steady_load_through_lossy_meshes() {
    let mut set = NO_BRAKE_OR_FRICTION.to_vec();
    set.extend([
        "hydro.hydrostatics=\"linear\"",
        "pto.load_coefficient=0.1",
        "pto.losses.rack_mesh_efficiency=0.95",
        "pto.losses.gear_mesh_efficiency=0.95",
        // The buoy travels 0.35 m in the 5 s: a stroke that keeps the end-stops out.
        "buoy.stroke_m=10",
    ]);
    let scn = scenario("thesis/ch3-case2.toml", &set);
    let mut setup = quiet_setup(&scn);
    setup.hydro.heave_stiffness_n_m = 0.0;
    let mut m = run::build(ModelKind::Multibody, &setup).unwrap();
    let force = 50.0;
    let a = m.actuators();
    m.set_actuators(&twin::model::Actuators {
        buoy_force_n: force,
        ..a
    })
    .unwrap();
    steps(m.as_mut(), 5.0);
    let s = m.sample();
    let (eta, r_u, ratio) = (0.95 * 0.95, 0.1, 4.0 / 0.05);
    let v_expect = eta * force / (r_u * ratio * ratio);
    let v = s.buoy_velocity_m_s;
    assert!((v / v_expect - 1.0).abs() < 0.01, "v {v} vs {v_expect} m/s");
    let p_out = r_u * s.flywheel_speed_rad_s.powi(2);
    let p_in = force * v;
    assert!(
        (p_out / (eta * p_in) - 1.0).abs() < 0.01,
        "output {p_out} W, input {p_in} W"
    );
    let l = m.ledger();
    assert!(l.mesh_j > 0.0, "{l:?}");
}

/// A tilted shaft displaced so the restoring force along it is just above the break-away
/// force: the side load's guide friction holds it, and without guide friction it moves.
#[test]
fn side_load_friction_holds_a_tilted_shaft() {
    let beta = 15f64.to_radians();
    let l0 = 0.01;
    let probe = scenario("thesis/ch3-case2.toml", &["hydro.hydrostatics=\"linear\""]);
    let stiffness = run::setup(&probe).unwrap().hydro.heave_stiffness_n_m;
    let along = stiffness * l0 * beta.cos().powi(2);
    let f_br = 0.95 * along;
    for (mu, held) in [(0.3, true), (0.0, false)] {
        let set = [
            "pto.brake.breakaway_torque_n_m=0".to_string(),
            "pto.brake.coulomb_torque_n_m=0".to_string(),
            "wave.kind=\"still\"".to_string(),
            "hydro.hydrostatics=\"linear\"".to_string(),
            "frame.tilt_deg=15".to_string(),
            format!("buoy.initial_position_m={l0}"),
            format!("pto.friction.breakaway_force_n={f_br}"),
            format!("pto.friction.coulomb_force_n={}", 0.9 * f_br),
            format!("pto.losses.guide_friction_coefficient={mu}"),
        ];
        let set: Vec<&str> = set.iter().map(|s| s.as_str()).collect();
        let scn = scenario("thesis/ch3-case2.toml", &set);
        let setup = quiet_setup(&scn);
        let mut m = run::build(ModelKind::Multibody, &setup).unwrap();
        let mut moved = 0.0f64;
        let mut side = 0.0;
        for _ in 0..(2.0 / m.dt_s()) as usize {
            m.step().unwrap();
            moved = moved.max((m.shaft_position_m() - l0).abs());
            side = m.sample().side_load_n;
        }
        if held {
            assert!(moved < 1e-6, "μ_g {mu}: moved {moved} m");
            // The bearings carry the across-shaft part of the hydrostatic force.
            let expect = stiffness * l0 * beta.cos() * beta.sin();
            assert!(
                (side / expect - 1.0).abs() < 0.01,
                "side load {side} vs {expect} N"
            );
            assert_eq!(m.sample().shaft_stuck, 1);
        } else {
            assert!(moved > 1e-4, "μ_g {mu}: moved only {moved} m");
        }
    }
}

/// The flywheel free-wheels with the buoy held: both drive gears turn with it while their
/// sprags slip over the resting pinions, and their drag decelerates it at 2·T_sd/k_g / I.
#[test]
fn overrun_drag_decelerates_the_free_flywheel() {
    let t_sd = 0.02;
    let set = [
        "pto.brake.breakaway_torque_n_m=0",
        "pto.brake.coulomb_torque_n_m=0",
        "pto.load_coefficient=0",
        "wave.kind=\"still\"",
        "pto.losses.clutch_drag_torque_n_m=0.02",
    ];
    let scn = scenario("thesis/ch3-case2.toml", &set);
    let setup = quiet_setup(&scn);
    let mut m = twin::multibody::build(&setup, CouplingParams::default()).unwrap();
    m.set_output_speed(10.0);
    steps(&mut m, 1.0);
    let w1 = m.sample().flywheel_speed_rad_s;
    steps(&mut m, 3.0);
    let w4 = m.sample().flywheel_speed_rad_s;
    let rate = (w1 - w4) / 3.0;
    let expect = 2.0 * t_sd / 4.0 / 0.0175;
    assert!(w4 > 1.0, "flywheel stopped: {w4} rad/s");
    assert!(
        (rate / expect - 1.0).abs() < 0.02,
        "deceleration {rate} vs {expect} rad/s²"
    );
    assert!(m.shaft_position_m().abs() < 1e-6, "the held shaft moved");
    let l = m.ledger();
    assert!(l.clutch_drag_j > 0.0, "{l:?}");
}

/// Released from a displacement whose restoring force is below the break-away force,
/// the shaft never moves (true stiction, not a steep viscous law that creeps).
#[test]
fn true_stiction_holds_a_small_free_decay() {
    let scn = scenario(
        "thesis/free-decay.toml",
        &[
            "pto.enabled=true",
            "buoy.initial_position_m=0.003",
            "simulation.duration_s=5",
            "simulation.window_s=5",
        ],
    );
    let setup = run::setup(&scn).unwrap();
    let mut m = run::build(ModelKind::Multibody, &setup).unwrap();
    let mut moved = 0.0f64;
    for _ in 0..(5.0 / m.dt_s()) as usize {
        m.step().unwrap();
        moved = moved.max((m.shaft_position_m() - 0.003).abs());
    }
    assert!(moved < 1e-9, "moved {moved} m");
    assert_eq!(m.sample().shaft_stuck, 1);
    assert_eq!(m.counters().sticks, 1);
}

fn every_loss(extra: &[&str]) -> twin::energy::Summary {
    let mut set = vec![
        "pto.losses.rack_mesh_efficiency=0.95",
        "pto.losses.gear_mesh_efficiency=0.95",
        "pto.losses.clutch_drag_torque_n_m=0.02",
        "pto.losses.bearing_drag_torque_n_m=0.01",
        "pto.losses.bearing_viscous_n_m_s_rad=1e-4",
        "pto.losses.guide_friction_coefficient=0.15",
        "simulation.duration_s=40",
        "simulation.window_s=15",
    ];
    set.extend_from_slice(extra);
    let scn = scenario("thesis/ch3-case2.toml", &set);
    let setup = run::setup(&scn).unwrap();
    run::run_setup(ModelKind::Multibody, &setup, &mut NoHooks, &mut NoObserver)
        .unwrap()
        .summary
}

/// Every loss on, at a constant tilt of 10° and through a tilt ramp 0 → 10°: the audit
/// closes and every loss takes energy.
#[test]
fn audit_closes_with_every_loss() {
    for (extra, tolerance) in [
        (vec!["frame.tilt_deg=10"], 0.005),
        // A servo-driven frame: the actuator-work estimate (motor impulse × frame rate)
        // leaves about 0.9 % of the lossless mechanism's audit open already.
        (
            vec![
                "frame.tilt_final_deg=10",
                "frame.tilt_ramp_start_s=10",
                "frame.tilt_ramp_end_s=30",
            ],
            0.012,
        ),
    ] {
        let s = every_loss(&extra);
        let a = s.energy_audit;
        assert!(a.residual_fraction < tolerance, "{extra:?}: {a:?}");
        for (name, j) in [
            ("mesh", a.mesh_friction_j),
            ("clutch drag", a.clutch_drag_j),
            ("bearings", a.bearing_drag_j),
            ("guide", a.guide_friction_j),
        ] {
            assert!(j > 0.0, "{extra:?}: {name} {j} J");
        }
    }
}
