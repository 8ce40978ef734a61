//! The twin follows a stand-in rig: the lumped model with parameters that differ from the
//! twin's (the brake's load coefficient 30 % off), on the study's irregular PM sea, its
//! sensors' noise added here; a fault (the clutch drag tripled) injected mid-run by this
//! test's own loop.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use twin::follow::{Channel, FollowConfig, Follower, Measured, Row};
use twin::lumped::{Lumped, Parameter};
use twin::model::Model;
use twin::scenario::Scenario;

const SCENARIO: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../assets/scenarios/follow/pm-rig.toml"
);

/// The twin's scenario: the study's PM sea without the inertia controller, at a 20 ms
/// step.
fn scenario(duration_s: f64) -> Scenario {
    Scenario::load(
        std::path::Path::new(SCENARIO),
        &[
            format!("simulation.duration_s={duration_s}"),
            format!("simulation.window_s={}", duration_s.min(100.0)),
        ],
    )
    .expect("scenario")
}

/// The rig's true state at a step.
#[derive(Debug, Clone, Copy)]
struct Truth {
    position_m: f64,
    velocity_m_s: f64,
    flywheel_rad_s: f64,
    excitation_n: f64,
    elevation_m: f64,
}

/// Runs the rig: its scenario with `load` and, from `fault_at_s`, the clutch drag
/// multiplied by `fault_factor`; returns the truth and the noisy samples.
fn rig(
    setup: &twin::setup::Setup,
    duration_s: f64,
    load: f64,
    fault: Option<(f64, f64)>,
    config: &FollowConfig,
) -> (Vec<Truth>, Vec<Measured>) {
    let mut m = Lumped::new(setup).expect("rig");
    m.set_parameter(Parameter::LoadCoefficient, load)
        .expect("load");
    let drag0 = m.parameter(Parameter::ClutchDrag).expect("drag");
    let mut noise = twin::sensors::Normal::new(7);
    let sigma = |c: Channel| {
        config
            .channels
            .iter()
            .find(|x| x.channel == c)
            .map_or(0.0, |x| x.noise)
    };
    let (sp, sw, st) = (
        sigma(Channel::BuoyPosition),
        sigma(Channel::FlywheelSpeed),
        sigma(Channel::BrakeTorque),
    );
    let se = config.wave.noise_m;
    let mut truth = Vec::new();
    let mut meas = Vec::new();
    let n = (duration_s / m.dt_s()).round() as usize;
    let mut faulted = false;
    for _ in 0..n {
        if let Some((at, factor)) = fault {
            if !faulted && m.time_s() >= at {
                m.set_parameter(Parameter::ClutchDrag, drag0 * factor)
                    .expect("fault");
                faulted = true;
            }
        }
        m.step().expect("rig step");
        let s = m.sample();
        truth.push(Truth {
            position_m: s.buoy_position_m,
            velocity_m_s: s.buoy_velocity_m_s,
            flywheel_rad_s: s.flywheel_speed_rad_s,
            excitation_n: s.excitation_force_n,
            elevation_m: s.wave_elevation_m,
        });
        meas.push(Measured {
            time_s: s.time_s,
            channels: [
                Some(s.buoy_position_m + sp * noise.normal()),
                Some(s.flywheel_speed_rad_s + sw * noise.normal()),
                Some(s.brake_torque_n_m + st * noise.normal()),
            ],
            wave_elevation_m: Some(s.wave_elevation_m + se * noise.normal()),
        });
    }
    (truth, meas)
}

fn follow(
    setup: &twin::setup::Setup,
    config: FollowConfig,
    meas: &[Measured],
) -> (Follower, Vec<Row>) {
    let mut f = Follower::new(setup, config).expect("follower");
    let mut rows = Vec::new();
    for m in meas {
        rows.extend(f.push(*m).expect("push"));
    }
    rows.extend(f.finish().expect("finish"));
    (f, rows)
}

/// The fraction of rows after `from_s` where |estimate − truth| ≤ 2σ, for position,
/// velocity and flywheel speed.
fn coverage(rows: &[Row], truth: &[Truth], from_s: f64, dt_s: f64) -> [f64; 3] {
    let mut hit = [0usize; 3];
    let mut n = 0usize;
    for r in rows.iter().filter(|r| r.time_s >= from_s) {
        let tr = truth[(r.time_s / dt_s).round() as usize - 1];
        let tv = [tr.position_m, tr.velocity_m_s, tr.flywheel_rad_s];
        n += 1;
        for k in 0..3 {
            if (r.state[k] - tv[k]).abs() <= 2.0 * r.state_sigma[k] {
                hit[k] += 1;
            }
        }
    }
    hit.map(|h| h as f64 / n.max(1) as f64)
}

/// 300 s of the rig at R_u = 0.13 N·m·s/rad (the twin's prior 0.1, 30 % off) with its
/// clutch drag tripled at 200 s (0.05 → 0.15 N·m); sensors: displacement σ 1 mm,
/// output speed σ 0.2 rad/s, brake torque σ 0.01 N·m, elevation σ 2 mm, all at 50 Hz.
#[test]
fn follows_a_rig_with_its_load_30_percent_off_and_alarms_a_tripled_clutch_drag() {
    let (d, fault_s, load) = (300.0, 200.0, 0.13);
    let scn = scenario(d);
    let setup = twin::setup::setup(&scn).expect("setup");
    let mut config = FollowConfig::defaults(&scn);
    config.forecast.horizon_s = 4.0;
    config.forecast.every_s = 10.0;
    let (truth, meas) = rig(&setup, d, load, Some((fault_s, 3.0)), &config);
    let (f, rows) = follow(&setup, config.clone(), &meas);
    let s = f.summary();
    let dt = f.dt_s();
    assert_eq!(rows.len(), truth.len(), "a row per step");

    // Innovations: the displacement's RMS within 1.5× its sensor noise.
    let (_, pos) = s
        .innovations
        .iter()
        .find(|(n, _)| n == "buoy_position_m")
        .expect("position stats");
    eprintln!("innovations {:?}", s.innovations);
    assert!(
        pos.rms_over_noise < 1.5,
        "displacement innovation RMS {} m is {}× the noise",
        pos.rms,
        pos.rms_over_noise
    );

    // The 2σ bands cover the true states ≥ 90 % of the time after 30 s.
    let cover = coverage(&rows, &truth, 30.0, dt);
    eprintln!("2σ coverage (position, velocity, flywheel speed) {cover:?}");
    for (k, c) in cover.iter().enumerate() {
        assert!(*c >= 0.90, "state {k}: 2σ coverage {c}");
    }

    // The load coefficient, 30 % off in the prior, within 10 % from 30 s on.
    let worst = rows
        .iter()
        .filter(|r| r.time_s >= 30.0)
        .map(|r| (r.parameters[1].value / load - 1.0).abs())
        .fold(0.0f64, f64::max);
    eprintln!("load coefficient: worst relative error after 30 s {worst}");
    assert_eq!(rows[0].parameters[1].parameter, Parameter::LoadCoefficient);
    assert!(worst < 0.10, "R_u off by {worst} after 30 s");
    let at = |t: f64| &rows[(t / dt).round() as usize - 1];
    let r5 = at(5.0).parameters[1].value;
    eprintln!("R_u at 5 s {r5}, at the end {}", s.parameters[1].value);

    // The fault: alarmed within two windows (20 s, 9 peak periods of 2.2 s), no alarm
    // before it, and the clutch drag named.
    eprintln!("alarms {:?}", s.alarms);
    assert!(
        s.alarms.iter().all(|a| a.window_s[1] > fault_s),
        "an alarm before the fault: {:?}",
        s.alarms.first()
    );
    let first = s.alarms.first().expect("the fault is alarmed");
    assert!(
        first.window_s[1] <= fault_s + 20.0,
        "alarmed late: {first:?}"
    );
    assert_eq!(first.parameter, Some("clutch_drag_torque_n_m"), "{first:?}");
    assert!(first.parameter_change > 0.0, "{first:?}");
    // And re-estimated: within 20 % of the new 0.15 N·m by the end.
    let drag = s.parameters[2].value;
    eprintln!("clutch drag at the end {drag}");
    assert!((drag / 0.15 - 1.0).abs() < 0.2, "clutch drag {drag}");

    // The wave input against the known wave: the identified elevation and the twin's
    // excitation from it within 5 % RMS of the rig's after 30 s.
    let (mut e_exc, mut s_exc, mut e_eta, mut s_eta) = (0.0, 0.0, 0.0, 0.0);
    for r in rows.iter().filter(|r| r.time_s >= 30.0) {
        let tr = truth[(r.time_s / dt).round() as usize - 1];
        e_exc += (r.excitation_force_n - tr.excitation_n).powi(2);
        s_exc += tr.excitation_n.powi(2);
        e_eta += (r.wave_elevation_m - tr.elevation_m).powi(2);
        s_eta += tr.elevation_m.powi(2);
    }
    let (rel_exc, rel_eta) = ((e_exc / s_exc).sqrt(), (e_eta / s_eta).sqrt());
    eprintln!("wave input: excitation RMS error {rel_exc}, elevation {rel_eta} (relative)");
    assert!(rel_exc < 0.05 && rel_eta < 0.05, "{rel_exc} {rel_eta}");

    // Forecasts: 4 s ahead, the displacement's RMS error below half its RMS.
    let fc = s.forecast;
    eprintln!("forecast {fc:?}");
    assert!(fc.forecasts >= 20, "{fc:?}");
    assert!(
        fc.buoy_position_m.rms_error < 0.5 * fc.buoy_position_m.rms_measured,
        "{fc:?}"
    );
    assert!(
        fc.generated_power_w.rms_error < fc.generated_power_w.rms_measured,
        "{fc:?}"
    );
}

/// The same input gives the same bits on one thread or several.
#[test]
fn following_is_deterministic_across_threads() {
    let d = 12.0;
    let scn = scenario(d);
    let setup = twin::setup::setup(&scn).expect("setup");
    let config = FollowConfig::defaults(&scn);
    let (_, meas) = rig(&setup, d, 0.13, None, &config);
    let run = |threads: usize| {
        let mut f = Follower::new(&setup, config.clone()).expect("follower");
        f.set_threads(threads);
        let mut rows = Vec::new();
        for m in &meas {
            rows.extend(f.push(*m).expect("push"));
        }
        rows.extend(f.finish().expect("finish"));
        rows
    };
    let (a, b) = (run(1), run(3));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x, y, "rows differ at t = {} s", x.time_s);
    }
}

/// Bad configurations and inputs name what is wrong.
#[test]
fn bad_configuration_and_input_are_named() {
    let scn = scenario(10.0);
    let setup = twin::setup::setup(&scn).expect("setup");
    let mut c = FollowConfig::defaults(&scn);
    c.channels[0].noise = 0.0;
    let e = Follower::new(&setup, c).expect_err("zero noise");
    assert!(e.to_string().contains("buoy_position_m: noise"), "{e}");
    let mut c = FollowConfig::defaults(&scn);
    c.priors[1].bounds = [0.5, 0.1];
    let e = Follower::new(&setup, c).expect_err("bounds");
    assert!(
        e.to_string().contains("load_coefficient_n_m_s_rad: bounds"),
        "{e}"
    );
    let mut f = Follower::new(&setup, FollowConfig::defaults(&scn)).expect("follower");
    let m = Measured {
        time_s: 1.0,
        ..Measured::default()
    };
    f.push(m).expect("first");
    let e = f.push(m).expect_err("time not increasing");
    assert!(e.to_string().contains("increasing"), "{e}");
}

/// The estimator's narrow API leaves the model's results as they were: a model set to
/// its own state before every step, its parameters to their own values and its wave to
/// its own components, follows the same trajectory as one left alone.
#[test]
fn setting_a_model_to_its_own_state_parameters_and_wave_keeps_its_run() {
    let scn = scenario(20.0);
    let setup = twin::setup::setup(&scn).expect("setup");
    let mut a = Lumped::new(&setup).expect("model");
    let mut b = a.clone();
    let wave = b.equations.hydro.wave().clone();
    let amp: Vec<f64> = wave.components.iter().map(|c| c.amplitude_m).collect();
    let phase: Vec<f64> = wave.components.iter().map(|c| c.phase_rad).collect();
    b.set_wave_amplitudes_phases(&amp, &phase).expect("wave");
    let mut worst = 0.0f64;
    for _ in 0..1000 {
        a.step().expect("a");
        let y = b.state.y.clone();
        let rad = y[twin::lumped::idx::RADIATION..].to_vec();
        b.set_continuous_state(y[0], y[1], y[2], &rad)
            .expect("state");
        for p in Parameter::ALL {
            let v = b.parameter(p).expect("parameter");
            b.set_parameter(p, v).expect("set");
        }
        b.step().expect("b");
        worst = worst.max((a.state.position_m() - b.state.position_m()).abs());
    }
    eprintln!("largest position difference over 20 s: {worst} m");
    assert_eq!(worst, 0.0, "the same bits");
    let (sa, sb) = (a.sample(), b.sample());
    assert!((sa.excitation_force_n - sb.excitation_force_n).abs() < 1e-9);
}

const RIG_MULTIBODY: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../assets/scenarios/follow/pm-rig-multibody.toml"
);

/// The multibody stand-in rig: pm-rig-multibody.toml (R_u = 0.13, the twin's 0.1 30 %
/// off; its `[sensors]`) for `duration_s`, with the `--set` overrides `set` and
/// `changes` (`[[changes]]` tables, the fault case) added to its text. Returns its true samples and its sensors' readings as
/// the follower's measurements.
fn multibody_rig(
    duration_s: f64,
    set: &[&str],
    changes: &str,
) -> (Vec<twin::signals::Sample>, Vec<Measured>) {
    let path = std::path::Path::new(RIG_MULTIBODY);
    let text = std::fs::read_to_string(path).expect("rig scenario") + changes;
    let mut overrides = vec![
        format!("simulation.duration_s={duration_s}"),
        format!("simulation.window_s={}", duration_s.min(100.0)),
    ];
    overrides.extend(set.iter().map(|s| s.to_string()));
    let scn = Scenario::from_str(&text, Some(path), &overrides).expect("rig scenario");
    let out = twin::run::run(twin::ModelKind::Multibody, &scn, &mut twin::run::NoObserver)
        .expect("multibody rig");
    let mut sensors = twin::sensors::SensorNoise::of(&scn).expect("[sensors]");
    let names = sensors.names();
    let get = |r: &twin::sensors::Reading, n: &str| {
        names.iter().position(|x| *x == n).map(|i| r.values[i])
    };
    let mut meas = Vec::new();
    for s in &out.samples {
        if let Some(r) = sensors.read(s) {
            meas.push(Measured {
                time_s: r.time_s,
                channels: Channel::ALL.map(|c| get(&r, c.signal())),
                wave_elevation_m: get(&r, twin::follow::ELEVATION_SIGNAL),
            });
        }
    }
    (out.samples, meas)
}

/// The true sample at `time_s` (the rig's samples are on the output grid).
fn truth_at(samples: &[twin::signals::Sample], time_s: f64) -> &twin::signals::Sample {
    let (t0, dt) = (samples[0].time_s, samples[1].time_s - samples[0].time_s);
    let i = ((time_s - t0) / dt).round().max(0.0) as usize;
    &samples[i.min(samples.len() - 1)]
}

/// Per state (position, velocity, flywheel speed) the fraction of rows after `from_s`
/// whose 2σ band holds the rig's true state.
fn coverage_of(rows: &[Row], samples: &[twin::signals::Sample], from_s: f64) -> [f64; 3] {
    let mut hit = [0usize; 3];
    let mut n = 0usize;
    for r in rows.iter().filter(|r| r.time_s >= from_s) {
        let s = truth_at(samples, r.time_s);
        let tv = [
            s.buoy_position_m,
            s.buoy_velocity_m_s,
            s.flywheel_speed_rad_s,
        ];
        n += 1;
        for k in 0..3 {
            if (r.state[k] - tv[k]).abs() <= 2.0 * r.state_sigma[k] {
                hit[k] += 1;
            }
        }
    }
    hit.map(|h| h as f64 / n.max(1) as f64)
}

/// How long the multibody rig runs in the test, s (the 10 minutes).
const MULTIBODY_RIG_S: f64 = 600.0;

/// What following the multibody rig measured.
#[derive(Debug)]
struct RigFigures {
    /// The displacement innovations' RMS over the sensor noise.
    position_rms_over_noise: f64,
    /// 2σ coverage of position, velocity and flywheel speed after 30 s.
    coverage: [f64; 3],
    /// R_u's worst relative error from 30 s on.
    load_error_after_30_s: f64,
    /// The first time from which R_u stays within 10 %, s.
    load_within_10_percent_from_s: f64,
    alarms: Vec<twin::follow::Alarm>,
    /// The clutch drag's estimate at the end, N·m.
    clutch_drag_n_m: f64,
}

/// Runs the multibody rig (its scenario, `set` added, `changes` appended) and follows it
/// with the twin's scenario; prints and returns the figures.
fn follow_the_multibody_rig(d: f64, set: &[&str], changes: &str) -> RigFigures {
    let load = 0.13;
    let wall = std::time::Instant::now();
    let (samples, meas) = multibody_rig(d, set, changes);
    let rig_s = wall.elapsed().as_secs_f64();
    let scn = scenario(d);
    let setup = twin::setup::setup(&scn).expect("setup");
    let config = FollowConfig::defaults(&scn);
    let wall = std::time::Instant::now();
    let (f, rows) = follow(&setup, config, &meas);
    let follow_s = wall.elapsed().as_secs_f64();
    let s = f.summary();
    eprintln!(
        "multibody rig {set:?}: {d} s simulated in {rig_s:.1} s ({:.1}× real time); followed \
         in {follow_s:.1} s ({:.1}× real time)",
        d / rig_s,
        d / follow_s
    );
    eprintln!("innovations {:?}", s.innovations);
    let coverage = coverage_of(&rows, &samples, 30.0);
    eprintln!("2σ coverage (position, velocity, flywheel speed) {coverage:?}");
    let err = |r: &Row| (r.parameters[1].value / load - 1.0).abs();
    assert_eq!(rows[0].parameters[1].parameter, Parameter::LoadCoefficient);
    let load_error_after_30_s = rows
        .iter()
        .filter(|r| r.time_s >= 30.0)
        .map(err)
        .fold(0.0f64, f64::max);
    let load_within_10_percent_from_s = rows
        .iter()
        .rev()
        .find(|r| err(r) >= 0.10)
        .map_or(0.0, |r| r.time_s + f.dt_s());
    eprintln!(
        "R_u within 10 % from {load_within_10_percent_from_s} s on; worst error after 30 s \
         {load_error_after_30_s}; at the end {}",
        s.parameters[1].value
    );
    for p in &s.parameters {
        eprintln!("  {} = {} {:?}", p.parameter.name(), p.value, p.interval_95);
    }
    eprintln!("alarms {:?}", s.alarms);
    let (_, pos) = s
        .innovations
        .iter()
        .find(|(n, _)| n == "buoy_position_m")
        .expect("position stats");
    RigFigures {
        position_rms_over_noise: pos.rms_over_noise,
        coverage,
        load_error_after_30_s,
        load_within_10_percent_from_s,
        alarms: s.alarms.clone(),
        clutch_drag_n_m: s.parameters[2].value,
    }
}

/// The lumped twin follows the multibody rig (pm-rig-multibody.toml: R_u 30 % off, the
/// sensors' noise of its `[sensors]`, the meshes' compliance, the sprags and the guide's
/// stiction the twin does not model, at a 1 ms step) over 600 s of the PM sea,
/// fault-free: displacement innovations within 1.5× the sensor noise, the 2σ bands over
/// the true states ≥ 90 % of the time after 30 s, R_u within 10 % from 30 s on, and no
/// alarm.
/// The fault case is [`the_multibody_rig_s_tripled_clutch_drag_is_alarmed_and_named`].
#[test]
fn follows_the_multibody_rig_with_its_load_30_percent_off() {
    let f = follow_the_multibody_rig(MULTIBODY_RIG_S, &[], "");
    assert!(
        f.position_rms_over_noise < 1.5,
        "displacement innovation RMS {}× the noise",
        f.position_rms_over_noise
    );
    for (k, c) in f.coverage.iter().enumerate() {
        assert!(*c >= 0.90, "state {k}: 2σ coverage {c}");
    }
    assert!(
        f.load_within_10_percent_from_s <= 30.0,
        "R_u within 10 % only from {} s",
        f.load_within_10_percent_from_s
    );
    assert!(
        f.load_error_after_30_s < 0.10,
        "R_u off by {} after 30 s",
        f.load_error_after_30_s
    );
    assert!(f.alarms.is_empty(), "a false alarm: {:?}", f.alarms.first());
}

/// The same rig at the multibody model's default 5 ms step, to measure (`cargo test -p
/// twin --test follow -- --ignored --nocapture`): its speeds are the steps' mean speeds,
/// half a step behind its positions, and the twin, trusting the output speed, puts the
/// displacement behind the truth (see pm-rig-multibody.toml).
#[test]
#[ignore = "a measurement: prints what the 5 ms rig gives"]
fn the_multibody_rig_at_a_5_ms_step() {
    let f = follow_the_multibody_rig(MULTIBODY_RIG_S, &["simulation.dt_s=0.005"], "");
    eprintln!("{f:?}");
}

/// The multibody rig with a fault injected by its scenario's `[[changes]]` (the
/// clutches' drag tripled at 120 s, 0.05 → 0.15 N·m, `ModelChange::Losses`): no alarm
/// before it, the first within two windows (20 s, 9 peak periods) naming the clutch
/// drag, and the drag re-estimated within 20 % of 0.15 N·m by the end (200 s).
#[test]
fn the_multibody_rig_s_tripled_clutch_drag_is_alarmed_and_named() {
    let fault_s = 120.0;
    let f = follow_the_multibody_rig(
        200.0,
        &[],
        "\n[[changes]]\nat_s = 120.0\nset = { \"pto.losses.clutch_drag_torque_n_m\" = 0.15 }\n",
    );
    assert!(
        f.alarms.iter().all(|a| a.window_s[1] > fault_s),
        "an alarm before the fault: {:?}",
        f.alarms.first()
    );
    let first = f.alarms.first().expect("the fault is alarmed");
    assert!(
        first.window_s[1] <= fault_s + 20.0,
        "alarmed late: {first:?}"
    );
    assert_eq!(first.parameter, Some("clutch_drag_torque_n_m"), "{first:?}");
    assert!(first.parameter_change > 0.0, "{first:?}");
    eprintln!("clutch drag at the end {}", f.clutch_drag_n_m);
    assert!(
        (f.clutch_drag_n_m / 0.15 - 1.0).abs() < 0.2,
        "clutch drag {}",
        f.clutch_drag_n_m
    );
}
