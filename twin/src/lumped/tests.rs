//! The integrator's shortcuts against the long way (the surge radiation memory left out
//! of an upright shaft's state), and its located events against closed forms.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use super::model::{idx, Lumped, LumpedEquations, State};
use super::Integrator;
use crate::model::Model;

fn ch3_case2(set: &[&str]) -> Lumped {
    scenario("thesis/ch3-case2.toml", set)
}

fn scenario(name: &str, set: &[&str]) -> Lumped {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/scenarios")
        .join(name);
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    let scn = crate::scenario::Scenario::load(&path, &set).unwrap();
    let setup = crate::run::setup(&scn).unwrap();
    Lumped::new(&setup).unwrap()
}

/// Steps the equations `seconds` on the grid of `dt_s`, as `Lumped::step` does.
fn integrate(m: &LumpedEquations, integ: &mut Integrator, s: &mut State, dt_s: f64, seconds: f64) {
    let n = (seconds / dt_s).round() as u64;
    for k in 0..n {
        let t_end = (k + 1) as f64 * dt_s;
        integ.step_to(m, s, t_end).unwrap();
        s.t_s = t_end;
    }
}

/// On a vertical shaft the surge memory is never forced: the run without its states is
/// the run with them to the last bit, and those states stay zero.
#[test]
fn an_upright_shaft_without_the_surge_memory_is_the_run_with_it() {
    let lumped = ch3_case2(&[]);
    let lean = lumped.equations.clone();
    assert!(!lean.surge_memory, "ch3-case2 is upright");
    let mut full = lean.clone();
    full.surge_memory = true;
    let n_surge = full.state_len() - lean.state_len();
    assert!(n_surge > 0, "the surge memory has states");
    let dt = lumped.dt_s();
    let mut runs = Vec::new();
    for m in [&lean, &full] {
        let mut integ = Integrator::new(m);
        let mut s = m.initial_state(0.0, 0.0);
        integrate(m, &mut integ, &mut s, dt, 20.0);
        assert!(integ.counters.events > 10, "the run switched modes");
        runs.push((s, integ.counters.events));
    }
    let (a, b) = (&runs[0].0, &runs[1].0);
    assert_eq!(runs[0].1, runs[1].1);
    assert_eq!(a.mode, b.mode);
    let r = idx::RADIATION;
    assert!(b.y[r..r + n_surge].iter().all(|&z| z == 0.0));
    let bits = |y: &[f64]| y.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(
        bits(&a.y[..r]),
        bits(&b.y[..r]),
        "mechanical and energy states"
    );
    assert_eq!(
        bits(&a.y[r..]),
        bits(&b.y[r + n_surge..]),
        "heave memory states"
    );
}

/// A free flywheel spinning down against a Coulomb torque T₀ and a viscous R: I·ω̇ =
/// −(T₀ + R·ω), so it stops at t* = (I/R)·ln(1 + R·ω₀/T₀). The stop is an event located
/// inside a step of the scenario's own 10 ms: within 1e-6 s of t*, and the flywheel at
/// rest after it.
#[test]
fn a_free_flywheel_stops_at_the_closed_form_time() {
    let (i, w0, r, t_c): (f64, f64, f64, f64) = (0.175, 20.0, 0.1, 0.11);
    let mut lumped = scenario(
        "experiments/spin-down.toml",
        &[
            "pto.load_coefficient=0.1",
            "pto.brake.coulomb_torque_n_m=0.11",
            "pto.brake.breakaway_torque_n_m=0.11",
        ],
    );
    // T₀: the brake's Coulomb torque, the output bearings' drag and both over-running
    // clutches' drag, reflected to the output shaft (the scenario's losses).
    let t0 = t_c + 0.01 + 2.0 * 0.05 / 4.0;
    let expected_s = i / r * (1.0 + r * w0 / t0).ln();
    let dt = lumped.dt_s();
    assert_eq!(dt, 0.01, "the scenario's step");
    let mut stopped_at = None;
    for _ in 0..((expected_s + 1.0) / dt) as usize {
        lumped.step().unwrap();
        if stopped_at.is_none() {
            stopped_at = lumped
                .integrator
                .recent_events()
                .find(|(_, e)| *e == super::events::Event::FlywheelStops)
                .map(|(t, _)| t);
        }
    }
    let t = stopped_at.expect("the flywheel stopped");
    assert!(
        (t - expected_s).abs() < 1e-6,
        "stopped at {t:.9} s, closed form {expected_s:.9} s"
    );
    assert_eq!(lumped.state.flywheel_speed_rad_s(), 0.0);
}

/// A free shaft at its turning point with its speed within rounding of zero (6e-26 m/s,
/// as the event located there left it) and the flywheel stopped, the state a 3 h run of
/// `ch4-irregular-pm` (its inertia control on, the HFW chamber at 0.149 kg·m²) reached at
/// t = 520.66 s: it rests, held by the static friction or leaving the way the net force
/// says, instead of engaging the clutch on the stopped flywheel and turning the sliding
/// friction and the HFW's power sign at every sub-step of no length until the step gave
/// up ("more than 64 mode switches in one step").
#[test]
fn a_shaft_at_rest_within_rounding_rests() {
    let lumped = scenario("thesis/ch4-irregular-pm.toml", &[]);
    let mut m = lumped.equations.clone();
    if let Some(h) = m.hfw.as_mut() {
        h.inertia_kg_m2 = 0.148_780_154_077_706_28;
    }
    let y = [
        -0.003310100397948788,
        6.381161725032036e-26,
        0.0,
        2852.626250836421,
        6735.852557559753,
        2997.4831802687954,
        899.7175473076561,
        1061.361952316993,
        97.80209132223891,
        2683.671239470803,
        0.0,
        1570.9618072747064,
        71.31565627090961,
        28.52626250836345,
        0.0,
        0.0,
        -0.013112539199796472,
        -0.002225780305954433,
        -0.7445132885789079,
        -1.733371641016496,
        0.02989252257412485,
        0.0317178497415492,
        -0.0026481119271737612,
    ];
    let dt = lumped.dt_s();
    let t0 = 520.655_914_932_230_4;
    for v0 in [6.381161725032036e-26, -3.880_438_102_908_077e-22] {
        let mut integ = Integrator::new(&m);
        let mut s = m.initial_state(y[idx::POSITION], v0);
        assert_eq!(s.y.len(), y.len(), "the scenario's state");
        s.y.copy_from_slice(&y);
        s.y[idx::VELOCITY] = v0;
        s.t_s = t0;
        s.mode.clutch = super::model::Clutch::Free;
        s.mode.stuck = false;
        s.mode.slide = if v0 > 0.0 { 1 } else { -1 };
        s.mode.hfw_power = -1;
        let mut t_end = (t0 / dt).ceil() * dt;
        for _ in 0..20 {
            integ
                .step_to(&m, &mut s, t_end)
                .unwrap_or_else(|e| panic!("v0 = {v0:e}: {e}"));
            s.t_s = t_end;
            t_end += dt;
        }
        assert!(
            integ.counters.events < 20,
            "v0 = {v0:e}: {} mode switches in 20 steps",
            integ.counters.events
        );
    }
}
