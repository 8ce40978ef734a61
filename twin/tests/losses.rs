//! The mechanism's losses in the lumped model against closed forms: a steady load
//! through meshes of efficiency η, a tilted shaft held by the side-load friction of its
//! linear bearings, the over-running clutches' drag decelerating a free flywheel, the
//! bearing drag, and the energy audit with every loss on.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common_paths;

use common_paths::scenario;
use twin::hydro::force::{BuoyHydro, HydroConfig, HydrostaticChoice, RadiationChoice};
use twin::lumped::{idx, Integrator, LumpedEquations, PtoModel, State};
use twin::model::{ModelKind, NoHooks};
use twin::pto::{BrakeLaw, Brmc, MechanismLosses, ShaftFriction};
use twin::run::{self, NoObserver};
use twin::waves::WaveField;

/// The buoy in still water with no radiation and no drag; `stiffness` replaces the linear
/// heave stiffness (0: no restoring force at all).
fn still_buoy(stiffness_n_m: Option<f64>) -> BuoyHydro {
    let scn = scenario("thesis/free-decay.toml", &["hydro.hydrostatics=linear"]);
    let setup = run::setup(&scn).unwrap();
    let config = HydroConfig {
        radiation: RadiationChoice::None,
        drag_coefficient: 0.0,
        hydrostatics: HydrostaticChoice::Linear,
        froude_krylov: twin::hydro::force::FroudeKrylovChoice::Linear,
        ..*setup.hydro.config()
    };
    let mut hydro = BuoyHydro::new(&setup.database, &WaveField::still(1.2, 9.81), config).unwrap();
    if let Some(k) = stiffness_n_m {
        hydro.heave_stiffness_n_m = k;
    }
    hydro
}

fn brmc(losses: MechanismLosses) -> Brmc {
    Brmc {
        pinion_radius_m: 0.05,
        gear_ratio: 4.0,
        flywheel_inertia_kg_m2: 0.0175,
        brake: BrakeLaw::NONE,
        friction: ShaftFriction::NONE,
        losses,
    }
}

fn advance(model: &LumpedEquations, state: &mut State, integ: &mut Integrator, t_end_s: f64) {
    let dt = 0.002;
    let mut k = (state.t_s / dt).round() as u64;
    while state.t_s < t_end_s - 1e-12 {
        integ.step(model, state, dt).unwrap();
        k += 1;
        state.t_s = k as f64 * dt;
    }
}

/// A constant force F drives the shaft against a purely viscous load R_u through meshes
/// of efficiency η_r·η_g: the steady speed is v = η F /(R_u (k_g/r_p)²), and the load
/// takes η of the power the force puts in; the rest is booked as mesh friction.
#[test]
fn steady_load_through_meshes_delivers_eta_of_the_input() {
    let losses = MechanismLosses {
        rack_mesh_efficiency: 0.95,
        gear_mesh_efficiency: 0.92,
        ..MechanismLosses::NONE
    };
    let mut b = brmc(losses);
    b.brake.load_coefficient_n_m_s_rad = 0.1;
    let force_n = 50.0;
    let mut model = LumpedEquations::new(still_buoy(Some(0.0)), PtoModel::Brmc(b), 78.0, 0.0);
    model.control_force_n = force_n;
    let mut integ = Integrator::new(&model);
    let mut state = model.initial_state(0.0, 0.0);
    advance(&model, &mut state, &mut integ, 6.0);
    let eta = 0.95 * 0.92;
    let r = 4.0 / 0.05;
    let v_expect = eta * force_n / (0.1 * r * r);
    let v = state.velocity_m_s();
    assert!(
        (v - v_expect).abs() < 1e-6 * v_expect,
        "steady speed {v} m/s, expected {v_expect} m/s"
    );
    // Powers at the steady state: load R_u θ̇², input F·v, mesh loss (1 − η)·F·v.
    let mut dy = vec![0.0; state.y.len()];
    model.derivative(state.t_s, &state.y, state.mode, &mut dy);
    let input_w = force_n * v;
    assert!((dy[idx::E_BRAKE] - eta * input_w).abs() < 1e-6 * input_w);
    assert!((dy[idx::E_MESH] - (1.0 - eta) * input_w).abs() < 1e-6 * input_w);
}

/// A tilted shaft at rest, displaced so that its along-shaft restoring force is above the
/// break-away force: the side load across the tilted shaft, times the bearings' friction
/// coefficient, holds it; without that friction it moves.
#[test]
fn tilted_shaft_held_by_side_load_friction_below_breakaway() {
    let tilt = 15f64.to_radians();
    let hydro = still_buoy(None);
    let c = hydro.heave_stiffness_n_m;
    let l0 = 0.02;
    let along = c * l0 * tilt.cos().powi(2);
    let side = c * l0 * tilt.cos() * tilt.sin();
    let held = |mu: f64| {
        let mut b = brmc(MechanismLosses {
            guide_friction_coefficient: mu,
            separating_ratio: 20f64.to_radians().tan(),
            ..MechanismLosses::NONE
        });
        b.friction = ShaftFriction {
            breakaway_force_n: 0.95 * along,
            coulomb_force_n: 0.8 * along,
            velocity_coefficient_s_m: 10.0,
            viscous_coefficient_n_s_m: 0.0,
        };
        let model = LumpedEquations::new(hydro.clone(), PtoModel::Brmc(b), 78.0, tilt);
        let mut integ = Integrator::new(&model);
        let mut state = model.initial_state(l0, 0.0);
        let mut dy = vec![0.0; state.y.len()];
        let f = model.derivative(0.0, &state.y, state.mode, &mut dy);
        // At rest the side load is the restoring force's component across the shaft (a
        // shaft that moves has the engaged mesh's separating force on top).
        assert!(
            !state.mode.stuck || (f.side_load_n - side).abs() < 1e-9 * side,
            "side load {} N, expected {side} N",
            f.side_load_n
        );
        advance(&model, &mut state, &mut integ, 2.0);
        (state.position_m() - l0).abs()
    };
    assert!(0.95 * along + 0.3 * side > along);
    assert!(held(0.3) < 1e-12, "moved {} m with μ_g = 0.3", held(0.3));
    assert!(held(0.0) > 1e-3, "did not move without side-load friction");
}

/// The shaft held at rest, the flywheel spinning free: both clutches over-run, and their
/// drag T_sd (at the input shafts, k_g slower than the output) plus the bearings' drag
/// decelerate the flywheel at (2·T_sd/k_g + T_b0 + c_b·θ̇)/I_fl.
#[test]
fn overrun_drag_decelerates_a_free_flywheel() {
    let t_sd = 0.02;
    let (t_b0, c_b) = (0.004, 2.0e-4);
    let mut b = brmc(MechanismLosses {
        clutch_drag_torque_n_m: t_sd,
        bearing_drag_torque_n_m: t_b0,
        bearing_viscous_n_m_s_rad: c_b,
        ..MechanismLosses::NONE
    });
    b.friction.breakaway_force_n = 30.0;
    b.friction.coulomb_force_n = 20.0;
    let inertia = b.flywheel_inertia_kg_m2;
    let model = LumpedEquations::new(still_buoy(None), PtoModel::Brmc(b), 78.0, 0.0);
    let mut integ = Integrator::new(&model);
    let mut state = model.initial_state(0.0, 0.0);
    assert!(state.mode.stuck);
    let w0 = 40.0;
    state.y[idx::FLYWHEEL_SPEED] = w0;
    advance(&model, &mut state, &mut integ, 1.0);
    // I θ̈ = −(a + c_b θ̇), a = 2 T_sd/k_g + T_b0: θ̇(t) = (θ̇₀ + a/c_b) e^{−c_b t/I} − a/c_b.
    let a = 2.0 * t_sd / 4.0 + t_b0;
    let expect = (w0 + a / c_b) * (-c_b * 1.0 / inertia).exp() - a / c_b;
    let w = state.flywheel_speed_rad_s();
    assert!(
        (w - expect).abs() < 1e-7,
        "θ̇ = {w} rad/s, expected {expect}"
    );
    assert_eq!(state.position_m(), 0.0, "the shaft must stay held");
    // The energy the flywheel lost is in the clutch-drag and bearing lines.
    let lost = 0.5 * inertia * (w0 * w0 - w * w);
    let booked = state.y[idx::E_CLUTCH_DRAG] + state.y[idx::E_BEARING];
    assert!(
        (lost - booked).abs() < 1e-6 * lost,
        "{lost} J vs {booked} J"
    );
}

/// Every loss on, tilted frame, waves: the audit closes and each loss has a positive line.
#[test]
fn audit_closes_with_every_loss_on() {
    for tilt in ["frame.tilt_deg=0", "frame.tilt_deg=10"] {
        let scn = scenario(
            "thesis/ch3-case2.toml",
            &[
                tilt,
                "pto.losses.rack_mesh_efficiency=0.95",
                "pto.losses.gear_mesh_efficiency=0.96",
                "pto.losses.clutch_drag_torque_n_m=0.02",
                "pto.losses.bearing_drag_torque_n_m=0.01",
                "pto.losses.bearing_viscous_n_m_s_rad=1e-4",
                "pto.losses.guide_friction_coefficient=0.15",
                "hydro.drag_velocity=relative",
                "hydro.drag_area=instantaneous",
                "buoy.drag_coefficient=1.0",
            ],
        );
        let setup = run::setup(&scn).unwrap();
        let out = run::run_setup(ModelKind::Lumped, &setup, &mut NoHooks, &mut NoObserver).unwrap();
        let a = out.summary.energy_audit;
        assert!(a.residual_fraction < 1e-5, "{tilt}: {a:?}");
        for (name, j) in [
            ("mesh", a.mesh_friction_j),
            ("clutch drag", a.clutch_drag_j),
            ("bearing", a.bearing_drag_j),
            ("guide", a.guide_friction_j),
        ] {
            assert!(j > 0.1, "{tilt}: {name} loss {j} J");
        }
        // The window's flows are the same terms over the window.
        let w = out.summary.window_energy;
        assert!(w.mesh_friction_j > 0.0 && w.mesh_friction_j < a.mesh_friction_j);
    }
}

/// The losses cost energy: every one of them, alone on the study's lossless mechanism,
/// lowers the generated energy of ch3-case2.
#[test]
fn each_loss_lowers_the_generated_energy() {
    let lossless = [
        "pto.losses.rack_mesh_efficiency=1",
        "pto.losses.gear_mesh_efficiency=1",
        "pto.losses.clutch_drag_torque_n_m=0",
        "pto.losses.bearing_drag_torque_n_m=0",
        "pto.losses.guide_friction_coefficient=0",
    ];
    let run = |set: &[&str]| {
        let all: Vec<&str> = lossless.iter().chain(set).copied().collect();
        let setup = run::setup(&scenario("thesis/ch3-case2.toml", &all)).unwrap();
        run::run_setup(ModelKind::Lumped, &setup, &mut NoHooks, &mut NoObserver)
            .unwrap()
            .summary
            .generated_energy_j
    };
    let base = run(&[]);
    for set in [
        "pto.losses.rack_mesh_efficiency=0.9",
        "pto.losses.clutch_drag_torque_n_m=0.03",
        "pto.losses.bearing_drag_torque_n_m=0.02",
        "pto.losses.guide_friction_coefficient=0.3",
    ] {
        let e = run(&[set]);
        assert!(e < base, "{set}: {e} J ≥ {base} J");
    }
}
