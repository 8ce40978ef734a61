//! Output between steps: the lumped model samples inside its steps from their dense
//! output (the cubic Hermite interpolant of each sub-step's ends and derivatives), at
//! every multiple of the output interval; the multibody model, which has none, steps at
//! the output interval when that is shorter than its step.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use twin::run::{self, NoObserver, Sample};
use twin::scenario::Scenario;
use twin::ModelKind;

fn scenario(set: &[&str]) -> Scenario {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/scenarios/thesis/ch3-case2.toml");
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    Scenario::load(&path, &set).unwrap()
}

fn samples(kind: ModelKind, set: &[&str]) -> Vec<Sample> {
    run::run(kind, &scenario(set), &mut NoObserver)
        .unwrap()
        .samples
}

/// The largest difference of a signal between two runs' samples, over its range in the
/// second.
fn worst(a: &[Sample], b: &[Sample], signal: impl Fn(&Sample) -> f64) -> f64 {
    let range = b.iter().map(&signal).fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .map(|(x, y)| (signal(x) - signal(y)).abs())
        .fold(0.0, f64::max)
        / range
}

/// A signal's name, the signal, and the largest difference allowed over its range.
type Check = (&'static str, fn(&Sample) -> f64, f64);

#[test]
fn samples_inside_the_steps_follow_a_converged_run() {
    // The shipped step (20 ms) with 10 ms samples, against the same at 1/32 of it, whose
    // samples all fall at its steps' ends.
    let set = ["simulation.duration_s=20", "simulation.window_s=10"];
    let scn = scenario(&set);
    assert!(scn.simulation.output_interval_s < scn.simulation.dt_s);
    let dense = samples(ModelKind::Lumped, &set);
    let fine_dt = format!("simulation.dt_s={}", scn.simulation.dt_s / 32.0);
    let fine = samples(ModelKind::Lumped, &[set[0], set[1], &fine_dt]);
    assert_eq!(dense.len(), 2001);
    assert_eq!(dense.len(), fine.len());
    for (j, (d, f)) in dense.iter().zip(&fine).enumerate() {
        // Every multiple of the output interval, inside the steps or at their ends.
        assert!(
            (d.time_s - j as f64 * 0.01).abs() < 1e-12,
            "sample {j} at {}",
            d.time_s
        );
        assert!((d.time_s - f.time_s).abs() < 1e-9);
    }
    let checks: [Check; 7] = [
        ("position", |s| s.buoy_position_m, 1e-5),
        ("velocity", |s| s.buoy_velocity_m_s, 1e-4),
        ("PTO force", |s| s.pto_force_n, 1e-4),
        ("excitation", |s| s.excitation_force_n, 1e-6),
        ("generated power", |s| s.generated_power_w, 1e-4),
        ("generated energy", |s| s.generated_energy_j, 1e-5),
        // A free flywheel near rest turns on the bearing's regularised torque, sharply
        // curved there: 2.6e-3 rad/s once, at 7 mrad/s in the start-up.
        ("flywheel speed", |s| s.flywheel_speed_rad_s, 5e-4),
    ];
    for (what, signal, within) in checks {
        let err = worst(&dense, &fine, signal);
        assert!(
            err < within,
            "{what}: {err:.2e} of its range off the converged run"
        );
    }
    // The clutch's state at the samples: the same but where an engagement's instant
    // falls within the events' located time of a sample.
    let differ = dense
        .iter()
        .zip(&fine)
        .filter(|(d, f)| d.clutch_engaged != f.clutch_engaged)
        .count();
    assert!(differ <= 2, "{differ} samples see another clutch state");
}

#[test]
fn an_interior_sample_is_the_interpolant_not_a_neighbour() {
    // Halfway through each 20 ms step where the buoy moves, the sample is neither end
    // nor their mean: the interpolant's own value (its curvature).
    let s = samples(
        ModelKind::Lumped,
        &["simulation.duration_s=20", "simulation.window_s=10"],
    );
    let steps: Vec<_> = s
        .windows(3)
        .step_by(2)
        .map(|w| {
            (
                w[0].buoy_position_m,
                w[1].buoy_position_m,
                w[2].buoy_position_m,
            )
        })
        .filter(|(a, _, c)| a != c)
        .collect();
    assert!(steps.len() > 500, "{} moving steps", steps.len());
    let own = steps
        .iter()
        .filter(|(a, b, c)| b != a && b != c && *b != 0.5 * (a + c))
        .count();
    assert!(
        own * 100 >= steps.len() * 99,
        "{own} of {} moving steps have their own mid-step sample",
        steps.len()
    );
}

#[test]
fn the_multibody_model_steps_at_an_output_interval_shorter_than_its_step() {
    let out = run::run(
        ModelKind::Multibody,
        &scenario(&[
            "simulation.duration_s=0.2",
            "simulation.window_s=0.1",
            "simulation.output_interval_s=0.002",
        ]),
        &mut NoObserver,
    )
    .unwrap();
    assert_eq!(out.samples.len(), 101);
    for (j, s) in out.samples.iter().enumerate() {
        assert!((s.time_s - j as f64 * 0.002).abs() < 1e-12);
    }
}
