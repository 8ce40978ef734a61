//! The lumped model against known answers: the free decay of the linearised buoy in
//! closed form, the frequency response of Cummins' equation, a lossless PTO that
//! conserves energy, stiction that holds, Falnes' optimum load, step-size convergence,
//! determinism, and the energy audit on every shipped scenario.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::approx_constant)]

mod common_paths;

use std::path::PathBuf;

use common_paths::scenario;
use twin::hydro::force::{BuoyHydro, HydroConfig, HydrostaticChoice, Radiation, RadiationChoice};
use twin::hydro::{hydrostatics, Dof};
use twin::lumped::{Integrator, LumpedEquations, PtoModel};
use twin::pto::{BrakeLaw, Brmc, MechanismLosses, ShaftFriction};
use twin::run::{self, NoObserver};
use twin::scenario::Scenario;
use twin::waves::WaveField;

/// Runs a prepared setup through a model with the one driver, no hooks.
fn run_model(kind: twin::ModelKind, setup: &run::Setup) -> Result<run::RunOutput, run::RunError> {
    run::run_setup(kind, setup, &mut twin::model::NoHooks, &mut NoObserver)
}

/// (M + A) z̈ + B ż + S z = 0 with the study's constant coefficients: the model's trace
/// must be the damped oscillator's closed form.
#[test]
fn free_decay_matches_closed_form() {
    let scn = scenario(
        "thesis/free-decay.toml",
        &[
            "hydro.radiation=constant",
            "hydro.hydrostatics=linear",
            "simulation.dt_s=0.005",
        ],
    );
    let setup = run::setup(&scn).unwrap();
    let Radiation::Constant {
        added_mass_kg,
        damping_n_s_m,
    } = setup.hydro.radiation.clone()
    else {
        panic!("constant radiation expected");
    };
    let m = scn.buoy.mass_kg + added_mass_kg[1];
    let b = damping_n_s_m[1];
    let s = setup.hydro.heave_stiffness_n_m;
    let wn = (s / m).sqrt();
    let zeta = b / (2.0 * (s * m).sqrt());
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let z0 = scn.buoy.initial_position_m;
    let out = run_model(twin::ModelKind::Lumped, &setup).unwrap();
    let mut worst = 0.0f64;
    for smp in &out.samples {
        let t = smp.time_s;
        let exact =
            z0 * (-zeta * wn * t).exp() * ((wd * t).cos() + zeta * wn / wd * (wd * t).sin());
        worst = worst.max((smp.buoy_position_m - exact).abs());
    }
    assert!(
        worst < 1e-7 * z0.max(1.0),
        "worst deviation {worst} m (ζ = {zeta}, ω_n = {wn})"
    );
    assert!(zeta > 0.05 && zeta < 1.0, "ζ = {zeta}");
}

/// Regular wave, no PTO, linear hydrostatics, memory radiation: the steady-state
/// amplitude must be the frequency-domain response |X|·A / |S − ω²(M + A(ω)) + iωB(ω)|
/// with A(ω), B(ω) from the database — an independent check of the state-space memory
/// inside the model.
#[test]
fn memory_radiation_reproduces_frequency_domain_response() {
    for omega in [2.244, 2.618, 3.142, 4.5] {
        let scn = scenario(
            "thesis/ch3-case1.toml",
            &[
                "pto.enabled=false",
                "hydro.hydrostatics=linear",
                "buoy.drag_coefficient=0", // the linear response has no drag
                &format!("wave.frequency_rad_s={omega}"),
                "wave.height_m=0.02",
                "simulation.duration_s=80",
                "simulation.window_s=20",
            ],
        );
        let setup = run::setup(&scn).unwrap();
        let out = run_model(twin::ModelKind::Lumped, &setup).unwrap();
        let c = setup.database.mode_at(Dof::Heave, omega).unwrap();
        let s = setup.hydro.heave_stiffness_n_m;
        let z = num_complex_abs(
            s - omega * omega * (scn.buoy.mass_kg + c.added_mass),
            omega * c.damping,
        );
        let expect = c.excitation.norm() * 0.01 / z;
        let got = out.summary.buoy_amplitude_m;
        let rel = (got - expect).abs() / expect;
        assert!(
            rel < 0.01,
            "ω = {omega}: amplitude {got} vs {expect} ({rel})"
        );
    }
}

fn num_complex_abs(re: f64, im: f64) -> f64 {
    (re * re + im * im).sqrt()
}

fn lossless_model(wave: &WaveField) -> (LumpedEquations, f64) {
    let scn = scenario("thesis/free-decay.toml", &["hydro.hydrostatics=sphere-cap"]);
    let setup = run::setup(&scn).unwrap();
    let config = HydroConfig {
        radiation: RadiationChoice::None,
        drag_coefficient: 0.0,
        hydrostatics: HydrostaticChoice::SphereCap,
        froude_krylov: twin::hydro::force::FroudeKrylovChoice::Linear,
        ..*setup.hydro.config()
    };
    let hydro = BuoyHydro::new(&setup.database, wave, config).unwrap();
    let brmc = Brmc {
        pinion_radius_m: 0.05,
        gear_ratio: 4.0,
        flywheel_inertia_kg_m2: 0.0175,
        brake: BrakeLaw::NONE,
        friction: ShaftFriction::NONE,
        losses: MechanismLosses::NONE,
    };
    (
        LumpedEquations::new(hydro, PtoModel::Brmc(brmc), scn.buoy.mass_kg, 0.0),
        scn.buoy.mass_kg,
    )
}

/// No radiation, no drag, no friction, no brake: released from an offset, the buoy spins
/// the flywheel up through the clutch and the total energy stays what it was.
#[test]
fn lossless_pto_conserves_energy_in_free_decay() {
    let (model, _) = lossless_model(&WaveField::still(1.2, 9.81));
    let mut integ = Integrator::new(&model);
    let mut state = model.initial_state(0.1, 0.0);
    let e0 = model.stored_energy_j(&state);
    let dt = 0.002;
    for k in 0..(60.0 / dt) as usize {
        integ.step(&model, &mut state, dt).unwrap();
        state.t_s = (k + 1) as f64 * dt;
    }
    let e1 = model.stored_energy_j(&state);
    assert!(
        state.flywheel_speed_rad_s() > 1.0,
        "the flywheel was not driven"
    );
    let rel = (e1 - e0).abs() / e0;
    assert!(rel < 1e-6, "energy drift {rel} ({e0} J → {e1} J)");
}

/// The same lossless mechanism driven by a wave over 60 s, through many engagements and
/// releases: the stored energy grows by exactly the work the excitation does.
#[test]
fn lossless_pto_creates_no_energy_when_driven() {
    let wave = WaveField::regular(0.1, 2.618, 1.2, 9.81, 5.0).unwrap();
    let (model, _) = lossless_model(&wave);
    let mut integ = Integrator::new(&model);
    let mut state = model.initial_state(0.0, 0.0);
    let e0 = model.stored_energy_j(&state);
    let dt = 0.002;
    for k in 0..(60.0 / dt) as usize {
        integ.step(&model, &mut state, dt).unwrap();
        state.t_s = (k + 1) as f64 * dt;
    }
    let work = state.y[twin::lumped::idx::W_EXCITATION];
    let gained = model.stored_energy_j(&state) - e0;
    assert!(integ.counters.engagements >= 5, "{:?}", integ.counters);
    assert!(work > 1.0, "excitation work {work} J");
    let rel = (gained - work).abs() / work;
    assert!(
        rel < 1e-3,
        "stored {gained} J vs excitation work {work} J ({rel})"
    );
}

/// A wave too small to beat the break-away force: the shaft does not move at all.
#[test]
fn stiction_holds_the_buoy_in_a_small_wave() {
    let scn = scenario(
        "thesis/ch3-case2.toml",
        &[
            "wave.height_m=0.004",
            "simulation.duration_s=30",
            "simulation.window_s=10",
        ],
    );
    let setup = run::setup(&scn).unwrap();
    // The excitation amplitude is well below F_br + reflected brake break-away.
    let c = setup.database.mode_at(Dof::Heave, 2.618).unwrap();
    assert!(c.excitation.norm() * 0.002 < 30.55);
    let out = run_model(twin::ModelKind::Lumped, &setup).unwrap();
    assert!(out
        .samples
        .iter()
        .all(|s| s.buoy_position_m == 0.0 && s.shaft_stuck == 1));
    assert_eq!(out.summary.generated_energy_j, 0.0);
    // A wave ten times larger breaks it free.
    let scn = scenario(
        "thesis/ch3-case2.toml",
        &[
            "wave.height_m=0.04",
            "simulation.duration_s=30",
            "simulation.window_s=10",
        ],
    );
    let out = run::run(twin::ModelKind::Lumped, &scn, &mut NoObserver).unwrap();
    assert!(out.summary.buoy_amplitude_m > 0.001);
}

/// Falnes: with an ideal linear damper the absorbed power peaks at
/// R_opt = sqrt(B² + (ω(M + A) − S/ω)²). Brute force over the damper finds it within 5 %.
#[test]
fn linear_damper_optimum_matches_falnes() {
    let omega = 2.618;
    let base = [
        "hydro.radiation=constant",
        "hydro.hydrostatics=linear",
        "buoy.drag_coefficient=0", // the closed form has no drag
        "simulation.duration_s=50",
        "simulation.window_s=20",
        "simulation.dt_s=0.005",
    ];
    let scn = scenario("thesis/ch3-case2.toml", &base);
    let setup = run::setup(&scn).unwrap();
    let c = setup.database.mode_at(Dof::Heave, omega).unwrap();
    let s = setup.hydro.heave_stiffness_n_m;
    let reactance = omega * (scn.buoy.mass_kg + c.added_mass) - s / omega;
    let r_opt = (c.damping * c.damping + reactance * reactance).sqrt();
    let mut best = (0.0, f64::NEG_INFINITY);
    let mut log_r = (0.3 * r_opt).ln();
    let step = (3.0f64 / 0.3).ln() / 48.0;
    while log_r <= (3.0 * r_opt).ln() + 1e-9 {
        let r = log_r.exp();
        let mut set: Vec<String> = base.iter().map(|s| s.to_string()).collect();
        set.push(format!("pto.linear_damping_n_s_m={r}"));
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../assets/scenarios/thesis/ch3-case2.toml");
        let scn = Scenario::load(&path, &set).unwrap();
        let out = run::run(twin::ModelKind::Lumped, &scn, &mut NoObserver).unwrap();
        let p = out.summary.mean_generated_power_w;
        // And the power itself is the closed form ½ R |F|² / |Z|².
        let f = c.excitation.norm() * 0.085;
        let z2 = (c.damping + r).powi(2) + reactance * reactance;
        let p_exact = 0.5 * r * f * f / z2;
        assert!(
            (p - p_exact).abs() / p_exact < 0.01,
            "R = {r}: {p} W vs {p_exact} W"
        );
        if p > best.1 {
            best = (r, p);
        }
        log_r += step;
    }
    let rel = (best.0 - r_opt).abs() / r_opt;
    assert!(
        rel < 0.05,
        "brute-force optimum {} vs Falnes {r_opt}",
        best.0
    );
}

/// Halving the step changes generated energy by less than 0.1 % on the thesis cases.
#[test]
fn halving_the_step_converges() {
    for case in ["ch3-case1", "ch3-case2", "ch3-case3", "ch5-case2"] {
        let file = format!("thesis/{case}.toml");
        let a = run::run(
            twin::ModelKind::Lumped,
            &scenario(&file, &[]),
            &mut NoObserver,
        )
        .unwrap();
        let dt = scenario(&file, &[]).simulation.dt_s;
        let b = run::run(
            twin::ModelKind::Lumped,
            &scenario(&file, &[&format!("simulation.dt_s={}", dt / 2.0)]),
            &mut NoObserver,
        )
        .unwrap();
        let (ea, eb) = (a.summary.generated_energy_j, b.summary.generated_energy_j);
        assert!(ea > 0.0);
        assert!(
            (ea - eb).abs() / eb < 1e-3,
            "{case}: {ea} J at dt, {eb} J at dt/2"
        );
    }
}

/// The same scenario gives bit-identical samples and figures.
#[test]
fn runs_are_deterministic() {
    let scn = scenario(
        "thesis/ch3-case2.toml",
        &["simulation.duration_s=30", "simulation.window_s=10"],
    );
    let a = run::run(twin::ModelKind::Lumped, &scn, &mut NoObserver).unwrap();
    let b = run::run(twin::ModelKind::Lumped, &scn, &mut NoObserver).unwrap();
    assert_eq!(a.samples, b.samples);
    let mut sa = a.summary.clone();
    let mut sb = b.summary.clone();
    sa.wall_time_s = 0.0;
    sb.wall_time_s = 0.0;
    assert_eq!(sa, sb);
}

/// Every shipped scenario closes its energy audit to 0.5 % of the energy put in.
#[test]
fn energy_audit_closes_on_every_shipped_scenario() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/scenarios");
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir.join("thesis"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .chain(std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 8);
    for f in files {
        let scn = Scenario::load(&f, &[]).unwrap();
        let out = run::run(twin::ModelKind::Lumped, &scn, &mut NoObserver).unwrap();
        let a = out.summary.energy_audit;
        assert!(a.residual_fraction < 0.005, "{}: {a:?}", f.display());
    }
}

/// The sphere-cap potential is the integral of the restoring force (and the linear
/// stiffness its slope at rest).
#[test]
fn sphere_cap_potential_is_consistent_with_its_force() {
    let scn = scenario("thesis/ch3-case2.toml", &[]);
    let setup = run::setup(&scn).unwrap();
    let h = &setup.hydro;
    for z in [-0.15, -0.05, 0.0, 0.05, 0.15, 0.3] {
        let dz = 1e-6;
        let slope = (h.potential_energy_j(z + dz) - h.potential_energy_j(z - dz)) / (2.0 * dz);
        let f = h.buoyancy_net_n(z);
        assert!(
            (slope + f).abs() < 1e-3 * f.abs().max(1.0),
            "z = {z}: −dU/dz {} vs F {f}",
            -slope
        );
    }
    let r = hydrostatics::waterplane_radius_m(0.6, h.draft_m);
    let k = 1000.0 * 9.81 * std::f64::consts::PI * r * r;
    let slope = -(h.buoyancy_net_n(1e-6) - h.buoyancy_net_n(-1e-6)) / 2e-6;
    assert!((slope - k).abs() / k < 1e-6);
    // The BEM hydrostatic stiffness agrees with the geometry.
    assert!(
        (h.heave_stiffness_n_m - k).abs() / k < 0.01,
        "{} vs {k}",
        h.heave_stiffness_n_m
    );
}

/// The step the radiation memory allows is that of the memories the state carries: on a
/// vertical shaft the heave memory's alone (its real pole at −72.4 rad/s: 36.6 ms), tilted
/// also the surge memory's (its pair −93 ± 85i rad/s: 20.5 ms). A level run at 30 ms is
/// stable and within 1e-5 of the file's 20 ms; tilted 5°, 30 ms is refused naming the
/// step, the pole and the bound.
#[test]
fn the_step_bound_is_the_carried_memories() {
    let at = |set: &[&str]| {
        let setup = run::setup(&scenario("thesis/ch3-case2.toml", set)).unwrap();
        run_model(twin::ModelKind::Lumped, &setup).map(|o| o.summary)
    };
    let level = at(&["simulation.dt_s=0.03"]).unwrap();
    let file = at(&[]).unwrap();
    let d = (level.generated_energy_j - file.generated_energy_j).abs() / file.generated_energy_j;
    assert!(d < 1e-5, "30 ms against 20 ms: {d:.2e}");
    for (set, pole, bound) in [
        (&["simulation.dt_s=0.04"][..], "72.4 rad/s", "0.03656 s"),
        (
            &["simulation.dt_s=0.03", "frame.tilt_deg=5"][..],
            "126.4 rad/s",
            "0.02053 s",
        ),
    ] {
        let e = at(set).unwrap_err().to_string();
        for needle in ["simulation.dt_s", "too large for stability", pole, bound] {
            assert!(e.contains(needle), "{set:?}: {e}");
        }
    }
}
