//! The integrator's shortcuts against the long way: the surge radiation memory left out
//! of an upright shaft's state.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use super::model::{idx, Lumped, LumpedEquations, State};
use super::Integrator;
use crate::model::Model;

fn ch3_case2(set: &[&str]) -> Lumped {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/scenarios/thesis/ch3-case2.toml");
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
