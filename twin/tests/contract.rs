//! The model contract: hooks reach both models through the one driver, with the same
//! effect; actuator work is booked so the energy audit still closes; a model refuses an
//! input it does not declare; an interrupted run keeps its samples and its figures; the
//! multibody model counts its clutch engagements.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use twin::energy::{Summary, WindowStats};
use twin::model::{Actuators, Hooks, LoadStep, NoHooks};
use twin::run::{self, NoObserver, Observer, RunError, RunOutput, Sample};
use twin::scenario::Scenario;
use twin::setup::Setup;
use twin::ModelKind;

fn scenario(set: &[&str]) -> Scenario {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/scenarios/thesis/ch3-case2.toml");
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    Scenario::load(&path, &set).unwrap()
}

fn run_with(kind: ModelKind, setup: &Setup, hooks: &mut dyn Hooks) -> RunOutput {
    run::run_setup(kind, setup, hooks, &mut NoObserver).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The brake torque (3.16) at a sample's flywheel speed, for load coefficient `r_u`.
fn brake_law(scn: &Scenario, r_u: f64, w: f64) -> f64 {
    let mut law = match run::pto_model(scn) {
        twin::pto::PtoModel::Brmc(b) => b.brake,
        _ => unreachable!(),
    };
    law.load_coefficient_n_m_s_rad = r_u;
    law.torque_n_m(w)
}

/// A load step at t = 20 s reaches both models the same way: every sample before it
/// follows the brake law with the old R_u, every sample after it with the new one, and
/// the window's figures equal those of a run at the new load from the start.
#[test]
fn load_step_hook_reaches_both_models_identically() {
    let scn = scenario(&[]);
    let setup = run::setup(&scn).unwrap();
    let stepped_scn = scenario(&["pto.load_coefficient=0.2"]);
    let stepped_setup = run::setup(&stepped_scn).unwrap();
    for kind in ModelKind::ALL {
        let mut hook = LoadStep {
            at_s: 20.0,
            load_coefficient_n_m_s_rad: 0.2,
        };
        let out = run_with(kind, &setup, &mut hook);
        let mut checked = [0, 0];
        for s in out.samples.iter().filter(|s| s.flywheel_speed_rad_s > 0.1) {
            // The sample at a step's end shows the load that step used.
            let r_u = if s.time_s <= 20.0 + 1e-9 { 0.1 } else { 0.2 };
            let want = brake_law(&scn, r_u, s.flywheel_speed_rad_s);
            assert!(
                rel(s.brake_torque_n_m, want) < 1e-9,
                "{kind} t = {} s: brake torque {} N·m, law with R_u = {r_u} gives {want}",
                s.time_s,
                s.brake_torque_n_m
            );
            checked[usize::from(r_u > 0.15)] += 1;
        }
        assert!(checked[0] > 100 && checked[1] > 100, "{kind}: {checked:?}");
        let reference = run_with(kind, &stepped_setup, &mut NoHooks);
        let unchanged = run_with(kind, &setup, &mut NoHooks);
        let (p, p_ref, p0) = (
            out.summary.mean_generated_power_w,
            reference.summary.mean_generated_power_w,
            unchanged.summary.mean_generated_power_w,
        );
        assert!(
            rel(p, p_ref) < 0.01,
            "{kind}: {p} W after the step, {p_ref} W at 0.2"
        );
        assert!(
            rel(p, p0) > 0.05,
            "{kind}: the step changed nothing ({p} vs {p0} W)"
        );
        assert!(out.summary.energy_audit.residual_fraction < 5e-3);
    }
}

/// A force on the buoy that an actuator applies (here a harmonic force in still water)
/// does work that the ledger books as control work, and the audit closes with it.
#[test]
fn buoy_force_work_is_booked_in_both_models() {
    struct Shaker;
    impl Hooks for Shaker {
        fn before_step(&mut self, t: f64, _s: &Sample, a: &mut Actuators) {
            a.buoy_force_n = 100.0 * (2.4 * t).sin();
        }
    }
    let scn = scenario(&[
        "wave.kind=still",
        "simulation.duration_s=30",
        "pto.flywheel_inertia_kg_m2=0.0175",
    ]);
    let setup = run::setup(&scn).unwrap();
    for kind in ModelKind::ALL {
        let out = run_with(kind, &setup, &mut Shaker);
        let audit = out.summary.energy_audit;
        assert!(audit.control_work_j > 1.0, "{kind}: {audit:?}");
        assert_eq!(audit.excitation_work_j, 0.0);
        assert!(audit.residual_fraction < 5e-3, "{kind}: residual {audit:?}");
        assert!(out.summary.buoy_amplitude_m > 5e-3, "{kind}: did not move");
    }
}

/// Both models declare the flywheel inertia: a step of it at 30 s keeps the angular
/// momentum of what turns with the flywheel, the energy it takes or gives is control
/// work (so the audit closes), and the window's figures are those of a run with the new
/// inertia from the start.
#[test]
fn flywheel_inertia_step_reaches_both_models_and_closes_the_audit() {
    struct Heavier;
    impl Hooks for Heavier {
        fn before_step(&mut self, t: f64, _s: &Sample, a: &mut Actuators) {
            if t >= 30.0 {
                a.flywheel_inertia_kg_m2 = 0.05;
            }
        }
    }
    let setup = run::setup(&scenario(&[])).unwrap();
    let heavy = run::setup(&scenario(&["pto.flywheel_inertia_kg_m2=0.05"])).unwrap();
    for (kind, tol) in [(ModelKind::Lumped, 1e-6), (ModelKind::Multibody, 5e-3)] {
        let out = run_with(kind, &setup, &mut Heavier);
        let audit = out.summary.energy_audit;
        assert!(audit.control_work_j.abs() > 1e-3, "{kind}: {audit:?}");
        assert!(audit.residual_fraction < tol, "{kind}: {audit:?}");
        let reference = run_with(kind, &heavy, &mut NoHooks).summary;
        let (p, p_ref) = (
            out.summary.mean_generated_power_w,
            reference.mean_generated_power_w,
        );
        assert!(
            rel(p, p_ref) < 0.02,
            "{kind}: {p} W after the step, {p_ref} W heavy"
        );
    }
}

/// A hook that writes an input the model does not declare is refused with a clear error
/// (the lumped model without its PTO has no brake to load).
#[test]
fn undeclared_actuator_is_an_error() {
    struct Load;
    impl Hooks for Load {
        fn before_step(&mut self, _t: f64, _s: &Sample, a: &mut Actuators) {
            a.load_coefficient_n_m_s_rad = 0.3;
        }
    }
    let scn = scenario(&[
        "simulation.duration_s=1",
        "simulation.window_s=0.5",
        "pto.enabled=false",
    ]);
    let setup = run::setup(&scn).unwrap();
    let err = run::run_setup(ModelKind::Lumped, &setup, &mut Load, &mut NoObserver).unwrap_err();
    assert!(
        err.to_string()
            .contains("no actuator input load_coefficient_n_m_s_rad"),
        "{err}"
    );
}

/// An observer that stops the run gets its samples and the figures of the window so
/// far, with the audit closed up to the stop.
#[test]
fn interrupted_run_keeps_samples_and_figures() {
    struct StopAt(f64);
    impl Observer for StopAt {
        fn sample(&mut self, s: &Sample) -> bool {
            s.time_s < self.0
        }
    }
    let setup = run::setup(&scenario(&[])).unwrap();
    for (kind, at) in [(ModelKind::Lumped, 45.0), (ModelKind::Multibody, 20.0)] {
        let err = run::run_setup(kind, &setup, &mut NoHooks, &mut StopAt(at)).unwrap_err();
        let RunError::Interrupted { time_s, output } = err else {
            panic!("{kind}: not an interruption");
        };
        assert!((time_s - at).abs() < 0.02, "{kind}: stopped at {time_s}");
        let last = output.samples.last().unwrap();
        assert!((last.time_s - time_s).abs() < 1e-9);
        let s = &output.summary;
        assert!(!s.complete);
        assert!(s.energy_audit.residual_fraction < 5e-3, "{kind}: {s:?}");
        assert!(s.mean_generated_power_w > 0.0);
        // Before the window (multibody at 20 s) the figures are over the whole run.
        let window_begun = at > 35.0;
        assert_eq!(s.window_start_s == 0.0, !window_begun, "{kind}: {s:?}");
    }
}

/// The multibody model counts clutch engagements from its sprags' transitions, as the
/// lumped model counts its located engagement events: about two per wave period.
#[test]
fn multibody_counts_its_events_for_real() {
    let setup = run::setup(&scenario(&[])).unwrap();
    let l = run_with(ModelKind::Lumped, &setup, &mut NoHooks).summary;
    let m = run_with(ModelKind::Multibody, &setup, &mut NoHooks).summary;
    // Two engagements per wave period in the window (one each stroke).
    let periods = (m.window_end_s - m.window_start_s) * 2.618 / std::f64::consts::TAU;
    for s in [&l, &m] {
        let per_period = s.clutch_engagements as f64 / periods;
        assert!(
            (1.5..=2.5).contains(&per_period),
            "{}: {} engagements over {periods:.1} periods",
            s.model,
            s.clutch_engagements
        );
        assert!(s.events >= s.clutch_engagements);
    }
    assert!((m.window_start_s - l.window_start_s).abs() < 0.01);
}

/// `Summary::from_window` over an empty window gives no energy and no power.
#[test]
fn empty_window_has_no_energy() {
    let setup = run::setup(&scenario(&[])).unwrap();
    let mut model = run::build(ModelKind::Lumped, &setup).unwrap();
    let ledger = model.ledger();
    let stats = WindowStats::start(model.shaft_position_m(), model.dt_s(), false);
    let s = Summary::from_window(&ledger, &ledger, &stats, &setup);
    assert_eq!(s.generated_energy_j, 0.0);
    assert_eq!(s.mean_absorbed_power_w, 0.0);
    assert_eq!(s.buoy_amplitude_m, 0.0);
}

/// An observer that writes the samples away itself gets every sample and mechanism state
/// the driver would have kept, the driver keeps none, and the figures are the same.
#[test]
fn an_observer_that_streams_the_samples_gets_them_all_and_none_are_kept() {
    struct Streams {
        samples: Vec<Sample>,
        mechanism: Vec<twin::signals::MechanismState>,
    }
    impl Observer for Streams {
        fn keeps_samples(&self) -> bool {
            false
        }
        fn sample_with_mechanism(
            &mut self,
            s: &Sample,
            m: Option<&twin::signals::MechanismState>,
        ) -> bool {
            self.samples.push(*s);
            self.mechanism.extend(m.copied());
            true
        }
    }
    let setup = run::setup(&scenario(&[
        "simulation.duration_s=4",
        "simulation.window_s=2",
    ]))
    .unwrap();
    for kind in [ModelKind::Lumped, ModelKind::Multibody] {
        let kept = run::run_setup(kind, &setup, &mut NoHooks, &mut NoObserver).unwrap();
        let mut streams = Streams {
            samples: Vec::new(),
            mechanism: Vec::new(),
        };
        let streamed = run::run_setup(kind, &setup, &mut NoHooks, &mut streams).unwrap();
        assert!(
            streamed.samples.is_empty() && streamed.mechanism.is_empty(),
            "{kind}"
        );
        assert!(kept.samples.len() > 100, "{kind}");
        assert_eq!(streams.samples, kept.samples, "{kind}");
        assert_eq!(streams.mechanism, kept.mechanism, "{kind}");
        assert_eq!(
            kind == ModelKind::Multibody,
            !kept.mechanism.is_empty(),
            "{kind}"
        );
        let (mut a, mut b) = (streamed.summary.clone(), kept.summary.clone());
        a.wall_time_s = 0.0;
        b.wall_time_s = 0.0;
        assert_eq!(a, b, "{kind}");
    }
}
