#![allow(clippy::unwrap_used, clippy::expect_used)]
//! Timed changes (`[[changes]]`, `twin::changes`): read and checked as `--set` checks
//! values, applied at the first step at or after their time through the actuators and the
//! controllers' retune, in both models; a live request is checked and queued the same way.

use std::path::PathBuf;

use twin::changes::Timed;
use twin::model::{ActuatorSet, Hooks};
use twin::run::{self, NoObserver};
use twin::scenario::Scenario;
use twin::ModelKind;

fn path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/scenarios/thesis/ch3-case2.toml")
}

/// ch3-case2, 1 s, with `extra` TOML appended and `set` overrides.
fn scenario(extra: &str, set: &[&str]) -> Result<Scenario, twin::scenario::ScenarioError> {
    let text = std::fs::read_to_string(path()).unwrap();
    let mut set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    set.extend(
        [
            "simulation.duration_s=1",
            "simulation.window_s=0.5",
            "simulation.ramp_s=0.2",
        ]
        .map(String::from),
    );
    Scenario::from_str(&format!("{text}\n{extra}"), Some(&path()), &set)
}

#[test]
fn changes_are_read_flat_or_nested_and_in_order_of_time() {
    let scn = scenario(
        "[[changes]]\nat_s = 0.8\nset = { pto = { load_coefficient = 0.2 } }\n\n\
         [[changes]]\nat_s = 0.5\nset = { \"pto.load_coefficient\" = 0.3 }\n",
        &[],
    )
    .unwrap();
    let at: Vec<f64> = scn.changes.iter().map(|c| c.at_s).collect();
    assert_eq!(at, [0.5, 0.8]);
    assert_eq!(scn.changes[1].set[0].0, "pto.load_coefficient");
    assert_eq!(scn.changes[1].set[0].1.as_float(), Some(0.2));
    // Written back as a table, they read back the same.
    let again = scenario(
        &scn.changes
            .iter()
            .map(|c| c.to_toml())
            .collect::<Vec<_>>()
            .join("\n"),
        &[],
    )
    .unwrap();
    assert_eq!(again.changes, scn.changes);
}

#[test]
fn a_bad_change_names_its_line_key_and_what_was_expected() {
    let bad = |extra: &str| scenario(extra, &[]).unwrap_err().to_string();
    let lines = std::fs::read_to_string(path()).unwrap().lines().count();
    let e = bad("[[changes]]\nat_s = 0.5\nset = { \"pto.load_coefficient\" = -1.0 }\n");
    assert!(e.contains(&format!(":{}:", lines + 4)), "{e}");
    assert!(
        e.contains("pto.load_coefficient") && e.contains("≥ 0; got -1"),
        "{e}"
    );
    let e = bad("[[changes]]\nat_s = 2.0\nset = { \"pto.load_coefficient\" = 0.3 }\n");
    assert!(
        e.contains("changes.at_s") && e.contains("simulation.duration_s = 1"),
        "{e}"
    );
    let e = bad("[[changes]]\nat_s = 0.5\nset = { \"buoy.mass_kg\" = 80.0 }\n");
    assert!(
        e.contains("buoy.mass_kg") && e.contains("cannot change during a run"),
        "{e}"
    );
    let e = bad("[[changes]]\nat_s = 0.5\nset = { \"frame.tilt_deg\" = 3.0 }\n");
    assert!(e.contains("frame.tilt_servo = true"), "{e}");
    let e = bad("[[changes]]\nat_s = 0.5\nset = { \"control.stiffness.mode\" = \"fixed\" }\n");
    assert!(e.contains("the CSM is not in this run"), "{e}");
    let e = bad("[[changes]]\nat = 0.5\nset = { \"pto.load_coefficient\" = 0.3 }\n");
    assert!(
        e.contains("changes.at") && e.contains("expected at_s and set"),
        "{e}"
    );
}

/// The load coefficient of each output sample of a run of `scn`.
fn loads(kind: ModelKind, scn: &Scenario) -> Vec<(f64, f64)> {
    let out = run::run(kind, scn, &mut NoObserver).unwrap();
    out.samples
        .iter()
        .map(|s| (s.time_s, s.load_coefficient_n_m_s_rad))
        .collect()
}

#[test]
fn a_change_acts_at_the_first_step_at_or_after_its_time_in_both_models() {
    for kind in ModelKind::ALL {
        for at_s in [0.5, 0.505, 0.5051] {
            let scn = scenario(
                &format!(
                    "[[changes]]\nat_s = {at_s}\nset = {{ \"pto.load_coefficient\" = 0.3 }}\n"
                ),
                &["simulation.output_interval_s=0.01"],
            )
            .unwrap();
            // The first step that starts at or after the change (the models' steps differ).
            let dt = run::build(kind, &run::setup(&scn).unwrap()).unwrap().dt_s();
            let first_s = (at_s / dt - 1e-9).ceil() * dt;
            for (t, r) in loads(kind, &scn) {
                // The sample at a step's end shows what the step ran with.
                let expect = if t > first_s + 1e-9 { 0.3 } else { 0.1 };
                assert_eq!(r, expect, "{kind} at t = {t} s, change at {at_s} s");
            }
        }
    }
}

#[test]
fn the_tilt_servo_follows_a_change_at_its_rate_and_its_work_is_booked() {
    let scn = scenario(
        "[[changes]]\nat_s = 0.2\nset = { \"frame.tilt_deg\" = 1.0 }\n",
        &["frame.tilt_servo=true"],
    )
    .unwrap();
    let out = run::run(ModelKind::Multibody, &scn, &mut NoObserver).unwrap();
    let last = out.samples.last().unwrap();
    // 1° at 1°/s: reached at 1.2 s, so 0.8° at the end (the servo lags a little).
    let target = 0.8_f64.to_radians();
    assert!(
        (last.frame_tilt_rad - target).abs() < 0.05 * target,
        "{} rad against {target}",
        last.frame_tilt_rad
    );
    let audit = &out.summary.energy_audit;
    assert!(audit.control_work_j != 0.0);
    assert!(audit.residual_fraction < 1e-3, "{audit:?}");
    // Without the servo, neither model's frame moves: the change is refused before the
    // run.
    let fixed = scenario("", &[]).unwrap();
    let setup = run::setup(&fixed).unwrap();
    for kind in ModelKind::ALL {
        let model = run::build(kind, &setup).unwrap();
        assert!(!model.declared_actuators().frame_tilt, "{kind}");
    }
    let lumped = run::build(ModelKind::Lumped, &run::setup(&scn).unwrap()).unwrap();
    assert!(lumped.declared_actuators().frame_tilt);
    let e = twin::changes::check_declared(&scn, ActuatorSet::default(), "lumped")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("frame.tilt_deg") && e.contains("no actuator"),
        "{e}"
    );
}

/// The lumped model's frame on its servo: without a change the run is the fixed frame's
/// bit for bit (the surge memory it carries stays at rest); after a change of
/// `frame.tilt_deg` the frame turns at 1°/s to the target, held at the servo's tilt at
/// each step's middle; the turn's work is control work and the audit closes; once
/// settled, the buoy's mean position and amplitude are those of a run started at the new
/// tilt.
#[test]
fn the_lumped_frame_follows_the_tilt_servo_and_the_audit_closes() {
    let base = |extra: &str, set: &[&str]| {
        let text = std::fs::read_to_string(path()).unwrap();
        let mut all = vec!["simulation.duration_s=40", "simulation.window_s=12"];
        all.extend_from_slice(set);
        let all: Vec<String> = all.iter().map(|s| s.to_string()).collect();
        Scenario::from_str(&format!("{text}\n{extra}"), Some(&path()), &all).unwrap()
    };
    let plain = run::run(ModelKind::Lumped, &base("", &[]), &mut NoObserver).unwrap();
    let servo = run::run(
        ModelKind::Lumped,
        &base("", &["frame.tilt_servo=true"]),
        &mut NoObserver,
    )
    .unwrap();
    assert_eq!(plain.samples, servo.samples);
    assert_eq!(
        plain.summary.generated_energy_j,
        servo.summary.generated_energy_j
    );
    let target_deg = 5.0;
    let t0 = 2.0;
    let turned = base(
        &format!("[[changes]]\nat_s = {t0}\nset = {{ \"frame.tilt_deg\" = {target_deg} }}\n"),
        &["frame.tilt_servo=true"],
    );
    let out = run::run(ModelKind::Lumped, &turned, &mut NoObserver).unwrap();
    let dt = turned.simulation.dt_s;
    let rate = twin::scenario::TILT_CHANGE_RATE_RAD_S;
    let target = f64::to_radians(target_deg);
    for s in &out.samples {
        // The sample at a step's end shows the tilt the step held: the servo's at its
        // middle (samples inside a step show that step's).
        let step_end = (s.time_s / dt - 1e-9).ceil() * dt;
        let held = (rate * (step_end - 0.5 * dt - t0)).clamp(0.0, target);
        let expect = if step_end <= t0 + 1e-9 { 0.0 } else { held };
        assert!(
            (s.frame_tilt_rad - expect).abs() < 1e-12,
            "t = {}: {} rad against {expect}",
            s.time_s,
            s.frame_tilt_rad
        );
    }
    assert_eq!(out.samples.last().unwrap().frame_tilt_rad, target);
    let audit = &out.summary.energy_audit;
    println!(
        "lumped tilt 0 → {target_deg}°: control work {:.4} J, audit residual {:.2e} (fixed frame {:.2e})",
        audit.control_work_j,
        audit.residual_fraction,
        plain.summary.energy_audit.residual_fraction
    );
    assert!(audit.control_work_j != 0.0);
    assert!(audit.residual_fraction < 1e-6, "{audit:?}");
    // Settled (the turn ends at 7 s, the window is the last 12 s): the run started at
    // the new tilt.
    let reference = run::run(
        ModelKind::Lumped,
        &base("", &[&format!("frame.tilt_deg={target_deg}")]),
        &mut NoObserver,
    )
    .unwrap();
    let mean = |o: &run::RunOutput| {
        let w: Vec<f64> = o
            .samples
            .iter()
            .filter(|s| s.time_s >= 28.0)
            .map(|s| s.buoy_position_m)
            .collect();
        w.iter().sum::<f64>() / w.len() as f64
    };
    let (m1, m2) = (mean(&out), mean(&reference));
    let (a1, a2) = (
        out.summary.buoy_amplitude_m,
        reference.summary.buoy_amplitude_m,
    );
    let (p1, p2) = (
        out.summary.mean_generated_power_w,
        reference.summary.mean_generated_power_w,
    );
    println!(
        "settled: mean position {m1:.6} m against {m2:.6} m, amplitude {a1:.6} against {a2:.6} m, power {p1:.5} against {p2:.5} W"
    );
    assert!((m1 - m2).abs() < 1e-3 * a2, "{m1} against {m2}");
    assert!((a1 - a2).abs() < 1e-3 * a2, "{a1} against {a2}");
    assert!((p1 - p2).abs() < 1e-2 * p2, "{p1} against {p2}");
}

#[test]
fn a_controller_takes_a_new_mode_and_set_point() {
    let scn = scenario(
        "[[changes]]\nat_s = 0.5\nset = { \"control.stiffness.cylinder_force_n\" = 400.0 }\n",
        &[
            "control.stiffness.mode=fixed",
            "control.stiffness.cylinder_force_n=100",
        ],
    )
    .unwrap();
    let out = run::run(ModelKind::Lumped, &scn, &mut NoObserver).unwrap();
    for s in &out.samples {
        let expect = if s.time_s > 0.5 + 1e-9 { 400.0 } else { 100.0 };
        assert_eq!(s.csm_set_point_n, expect, "t = {} s", s.time_s);
    }
}

#[test]
fn a_live_request_is_checked_as_set_and_applied_at_the_next_step() {
    let scn = scenario("", &[]).unwrap();
    let setup = run::setup(&scn).unwrap();
    let mut timed = Timed::new(&scn, run::scenario_hooks(&setup).unwrap());
    let requests = timed.requests(
        ActuatorSet {
            load_coefficient: true,
            ..ActuatorSet::default()
        },
        "lumped",
    );
    let e = requests
        .ask(vec![(
            "pto.load_coefficient".into(),
            toml::Value::Float(-2.0),
        )])
        .unwrap_err();
    assert!(
        e.contains("--set pto.load_coefficient=-2") && e.contains("≥ 0"),
        "{e}"
    );
    let e = requests
        .ask(vec![("buoy.mass_kg".into(), toml::Value::Float(80.0))])
        .unwrap_err();
    assert!(e.contains("cannot change during a run"), "{e}");
    requests
        .ask(vec![(
            "pto.load_coefficient".into(),
            toml::Value::Float(0.25),
        )])
        .unwrap();
    assert_eq!(requests.scenario().pto.load_coefficient, 0.25);
    let mut a = twin::model::Actuators {
        load_coefficient_n_m_s_rad: 0.1,
        ..Default::default()
    };
    timed.before_step(0.37, &twin::signals::Sample::default(), &mut a);
    assert_eq!(a.load_coefficient_n_m_s_rad, 0.25);
    let applied = timed.journal().all();
    assert_eq!(applied.len(), 1);
    assert_eq!(applied[0].change.at_s, 0.37);
    assert_eq!(applied[0].origin, twin::changes::Origin::Live);
}

/// ch3-case2 with a wave change at `at_s` (`set`), run for `duration_s` (the start-up
/// ramp 1 s, samples every 10 ms).
fn wave_scenario(set: &str, at_s: f64, duration_s: f64, extra_set: &[&str]) -> Scenario {
    let extra = if set.is_empty() {
        String::new()
    } else {
        format!("[[changes]]\nat_s = {at_s}\nset = {{ {set} }}\n")
    };
    let text = std::fs::read_to_string(path()).unwrap();
    let mut all = vec![
        format!("simulation.duration_s={duration_s}"),
        "simulation.window_s=2".to_string(),
        "simulation.ramp_s=1".to_string(),
    ];
    all.extend(extra_set.iter().map(|s| s.to_string()));
    Scenario::from_str(&format!("{text}\n{extra}"), Some(&path()), &all).unwrap()
}

/// The heave excitation coefficient X₃(ω) of the scenario's database.
fn heave_x(setup: &run::Setup, omega_rad_s: f64) -> nalgebra::Complex<f64> {
    setup
        .database
        .mode_at(twin::hydro::Dof::Heave, omega_rad_s)
        .unwrap()
        .excitation
}

/// A regular wave's change of height (and of period) in both models: until the change
/// the run is the unchanged one bit for bit; the elevation at the buoy moves on without a
/// jump (no step between two samples larger than the wave's own rate allows); after the
/// fade (one period) the elevation is the new wave's closed form H'/2·cos(ω't + φ') with
/// φ' = (ω − ω')·t₀, and the excitation along the (vertical) shaft is
/// Re(X₃(ω')·H'/2·e^{i(ω't + φ')}) to 1e-9 of its amplitude; the energy audit closes at
/// the unchanged run's level.
#[test]
fn a_regular_wave_changes_height_and_period_continuously_in_both_models() {
    let omega0 = 2.618_f64;
    let t0 = 3.0;
    for (set, h1, omega1) in [
        ("\"wave.height_m\" = 0.25", 0.25, omega0),
        ("\"wave.period_s\" = 2.0", 0.17, std::f64::consts::TAU / 2.0),
        (
            "\"wave.period_s\" = 2.0, \"wave.height_m\" = 0.12",
            0.12,
            std::f64::consts::TAU / 2.0,
        ),
    ] {
        for kind in ModelKind::ALL {
            let plain = wave_scenario("", t0, 8.0, &[]);
            let changed = wave_scenario(set, t0, 8.0, &[]);
            let setup = run::setup(&changed).unwrap();
            let a = run::run(kind, &plain, &mut NoObserver).unwrap();
            let b = run::run(kind, &changed, &mut NoObserver).unwrap();
            let dt = run::build(kind, &setup).unwrap().dt_s();
            let t_first = (t0 / dt - 1e-9).ceil() * dt;
            for (x, y) in a.samples.iter().zip(&b.samples) {
                if x.time_s <= t_first + 1e-9 {
                    assert_eq!(x, y, "{kind} {set}: before the change, t = {}", x.time_s);
                }
            }
            // No jump: consecutive samples differ by at most what the faster of the two
            // waves moves in 10 ms (the fade's own rate adds a few per cent).
            let a_max = 0.17_f64.max(h1) / 2.0;
            let rate = a_max * omega0.max(omega1) * 0.01;
            let mut worst = 0.0_f64;
            for w in b.samples.windows(2) {
                if w[1].time_s > t_first - 0.05 && w[1].time_s < t_first + 0.05 {
                    let step = (w[1].wave_elevation_m - w[0].wave_elevation_m).abs();
                    worst = worst.max(step / rate);
                }
            }
            assert!(
                worst < 1.1,
                "{kind} {set}: a step of {worst} × the wave's rate"
            );
            // After the fade: the new wave's closed forms.
            let phi1 = (omega0 - omega1) * t_first;
            let x3 = heave_x(&setup, omega1);
            let f_amp = x3.norm() * h1 / 2.0;
            let fade_end = t_first + std::f64::consts::TAU / omega1;
            let (mut e_eta, mut e_f) = (0.0_f64, 0.0_f64);
            for s in b.samples.iter().filter(|s| s.time_s > fade_end + 1e-9) {
                let theta = omega1 * s.time_s + phi1;
                let eta = h1 / 2.0 * theta.cos();
                let f = (x3 * h1 / 2.0 * nalgebra::Complex::from_polar(1.0, theta)).re;
                e_eta = e_eta.max((s.wave_elevation_m - eta).abs());
                e_f = e_f.max((s.excitation_force_n - f).abs() / f_amp);
            }
            assert!(e_eta < 1e-9, "{kind} {set}: elevation off by {e_eta} m");
            assert!(
                e_f < 1e-9,
                "{kind} {set}: excitation off by {e_f} of its amplitude"
            );
            // The window (the last whole period, from 5.6 s) begins after the fade: its
            // incident flux is the new wave's.
            let rho = changed.water.density_kg_m3;
            let new_wave = twin::waves::WaveField::regular(h1, omega1, 1.2, 9.81, 0.0).unwrap();
            let p_new = new_wave.energy_flux_w_per_m(rho);
            assert!(!b.summary.wave_changed_in_window);
            assert!(
                (b.summary.wave_power_w_per_m - p_new).abs() < 1e-12 * p_new,
                "{kind} {set}: {} W/m against {p_new}",
                b.summary.wave_power_w_per_m
            );
            assert_eq!(b.summary.wave_amplitude_m, h1 / 2.0);
            let (ra, rb) = (
                a.summary.energy_audit.residual_fraction,
                b.summary.energy_audit.residual_fraction,
            );
            println!("{kind} {set}: audit residual {rb:.2e} (unchanged run {ra:.2e}), elevation step ≤ {worst:.3} × rate, elevation error {e_eta:.1e} m, excitation error {e_f:.1e}");
            assert!(
                rb < 1e-3 && rb < 10.0 * ra.max(1e-7),
                "{kind} {set}: {rb} against {ra}"
            );
        }
    }
}

/// ch3-case2 in a JONSWAP sea (Hs 0.1 m, Tp 2.4 s, 200 components over 1.5–4 rad/s),
/// with `extra` TOML appended and `set` overrides.
fn sea(extra: &str, set: &[&str]) -> Result<Scenario, twin::scenario::ScenarioError> {
    let text = std::fs::read_to_string(path()).unwrap();
    let start = text.find("[wave]").unwrap();
    let end = start + text[start..].find("[buoy]").unwrap();
    let text = format!(
        "{}[wave]\nkind = \"irregular\"\nspectrum = \"jonswap\"\nsignificant_height_m = 0.1\n\
         peak_period_s = 2.4\n\n{}\n{extra}",
        &text[..start],
        &text[end..]
    );
    let mut all = vec![
        "simulation.duration_s=7",
        "simulation.window_s=2",
        "simulation.ramp_s=1",
    ];
    all.extend_from_slice(set);
    let all: Vec<String> = all.iter().map(|s| s.to_string()).collect();
    Scenario::from_str(&text, Some(&path()), &all)
}

/// An irregular sea's significant height and peak period in both models: the components
/// keep their frequencies and phases (the same seed), so after the fade (one peak period)
/// a new Hs is the old sea's elevation and excitation scaled by Hs'/Hs, and a new Tp is
/// the sea of a run started with it, both to 1e-9 of their scale.
#[test]
fn an_irregular_sea_changes_its_significant_height_and_peak_period() {
    let t0 = 3.0;
    let change = |set: &str| format!("[[changes]]\nat_s = {t0}\nset = {{ {set} }}\n");
    for kind in ModelKind::ALL {
        let plain = run::run(kind, &sea("", &[]).unwrap(), &mut NoObserver).unwrap();
        let higher = run::run(
            kind,
            &sea(&change("\"wave.significant_height_m\" = 0.15"), &[]).unwrap(),
            &mut NoObserver,
        )
        .unwrap();
        let longer = run::run(
            kind,
            &sea(&change("\"wave.peak_period_s\" = 2.0"), &[]).unwrap(),
            &mut NoObserver,
        )
        .unwrap();
        let started = run::run(
            kind,
            &sea("", &["wave.peak_period_s=2.0"]).unwrap(),
            &mut NoObserver,
        )
        .unwrap();
        let scale_eta = 0.15;
        let scale_f = plain
            .samples
            .iter()
            .map(|s| s.excitation_force_n.abs())
            .fold(0.0, f64::max);
        let (mut e_hs, mut e_hs_f, mut e_tp, mut e_tp_f) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
        // After the fade of the slowest of the two strongest components (≤ 2.5 s).
        for (((p, h), l), s) in plain
            .samples
            .iter()
            .zip(&higher.samples)
            .zip(&longer.samples)
            .zip(&started.samples)
            .filter(|(((p, _), _), _)| p.time_s > t0 + 2.6)
        {
            e_hs = e_hs.max((h.wave_elevation_m - 1.5 * p.wave_elevation_m).abs() / scale_eta);
            e_hs_f =
                e_hs_f.max((h.excitation_force_n - 1.5 * p.excitation_force_n).abs() / scale_f);
            e_tp = e_tp.max((l.wave_elevation_m - s.wave_elevation_m).abs() / scale_eta);
            e_tp_f = e_tp_f.max((l.excitation_force_n - s.excitation_force_n).abs() / scale_f);
        }
        println!(
            "{kind}: Hs change: elevation {e_hs:.1e}, excitation {e_hs_f:.1e}; Tp change: \
             elevation {e_tp:.1e}, excitation {e_tp_f:.1e} (of their scales); audit {:.2e}, {:.2e}",
            higher.summary.energy_audit.residual_fraction,
            longer.summary.energy_audit.residual_fraction
        );
        assert!(e_hs < 1e-9 && e_hs_f < 1e-9, "{kind}: {e_hs} {e_hs_f}");
        assert!(e_tp < 1e-9 && e_tp_f < 1e-9, "{kind}: {e_tp} {e_tp_f}");
        assert!(higher.summary.energy_audit.residual_fraction < 1e-3);
        assert!(longer.summary.energy_audit.residual_fraction < 1e-3);
    }
}

/// What a running wave cannot take is refused as `--set` refuses a value, naming the key
/// and what was expected: a key of the other kind of wave, a constant radiation's new
/// period, the mesh Froude–Krylov force, a height not > 0.
#[test]
fn a_wave_change_that_cannot_act_is_refused() {
    let at = |set: &str| format!("[[changes]]\nat_s = 0.5\nset = {{ {set} }}\n");
    let e = sea(&at("\"wave.period_s\" = 2.0"), &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("wave.period_s")
            && e.contains("does not apply to a wave of kind = \"irregular\""),
        "{e}"
    );
    let e = scenario(&at("\"wave.significant_height_m\" = 0.2"), &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("wave.significant_height_m") && e.contains("kind = \"regular\""),
        "{e}"
    );
    let e = scenario(
        &at("\"wave.period_s\" = 2.0"),
        &["hydro.radiation=constant"],
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("wave.period_s") && e.contains("hydro.radiation = \"memory\""),
        "{e}"
    );
    // A new height with constant radiation is fine.
    scenario(
        &at("\"wave.height_m\" = 0.2"),
        &["hydro.radiation=constant"],
    )
    .unwrap();
    let e = scenario(
        &at("\"wave.height_m\" = 0.2"),
        &["hydro.froude_krylov=mesh"],
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("wave.height_m") && e.contains("hydro.froude_krylov = \"linear\""),
        "{e}"
    );
    let e = scenario(&at("\"wave.height_m\" = -0.2"), &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("wave.height_m") && e.contains("> 0"), "{e}");
}

/// Asks for `set` through the live requests at the first sample at or after `at_s`.
struct AskAt {
    requests: twin::changes::Requests,
    at_s: f64,
    set: Vec<(String, toml::Value)>,
    asked: bool,
}

impl run::Observer for AskAt {
    fn sample(&mut self, s: &twin::signals::Sample) -> bool {
        if !self.asked && s.time_s >= self.at_s {
            self.asked = true;
            self.requests.ask(self.set.clone()).unwrap();
        }
        true
    }
}

/// A live session's wave changes, written back as `[[changes]]`, replay it bit for bit in
/// both models.
#[test]
fn a_live_wave_change_replays_bit_for_bit_as_changes() {
    for kind in ModelKind::ALL {
        let scn = wave_scenario("", 0.0, 5.0, &[]);
        let setup = run::setup(&scn).unwrap();
        let mut model = run::build(kind, &setup).unwrap();
        let mut timed = Timed::new(&scn, run::scenario_hooks(&setup).unwrap());
        let journal = timed.journal();
        let mut observer = AskAt {
            requests: timed.requests(model.declared_actuators(), kind.name()),
            at_s: 2.013,
            set: vec![
                ("wave.period_s".into(), toml::Value::Float(2.2)),
                ("wave.height_m".into(), toml::Value::Float(0.2)),
            ],
            asked: false,
        };
        let live = run::drive(model.as_mut(), &setup, &mut timed, &mut observer).unwrap();
        let applied = journal.all();
        assert_eq!(applied.len(), 1);
        assert!(applied[0].wave.is_some());
        let tables: String = applied.iter().map(|a| a.change.to_toml()).collect();
        let replay = Scenario::from_str(
            &format!("{}\n{tables}", std::fs::read_to_string(path()).unwrap()),
            Some(&path()),
            &[
                "simulation.duration_s=5".to_string(),
                "simulation.window_s=2".to_string(),
                "simulation.ramp_s=1".to_string(),
            ],
        )
        .unwrap();
        assert_eq!(replay.wave, scn.wave);
        let again = run::run(kind, &replay, &mut NoObserver).unwrap();
        assert_eq!(live.samples, again.samples, "{kind}");
        assert_eq!(
            serde_json::to_string(&live.summary.energy_audit).unwrap(),
            serde_json::to_string(&again.summary.energy_audit).unwrap()
        );
        // The fade (2.2 s from about 2.02 s) reaches into the window (the last 2 s): its
        // incident flux lies between the two waves'.
        assert!(live.summary.wave_changed_in_window);
        let flux = |h: f64, omega: f64| {
            twin::waves::WaveField::regular(h, omega, 1.2, 9.81, 0.0)
                .unwrap()
                .energy_flux_w_per_m(1000.0)
        };
        let (p0, p1) = (flux(0.17, 2.618), flux(0.2, std::f64::consts::TAU / 2.2));
        let p = live.summary.wave_power_w_per_m;
        assert!(
            p > p0.min(p1) && p < p0.max(p1),
            "{p} W/m, between {p0} and {p1}"
        );
        assert!(
            !run::run(kind, &scn, &mut NoObserver)
                .unwrap()
                .summary
                .wave_changed_in_window
        );
    }
}

/// ch3-case2 for 40 s, its window the last 10 s, with `extra` TOML and `set`.
fn fault_scenario(extra: &str, set: &[&str]) -> Scenario {
    let text = std::fs::read_to_string(path()).unwrap();
    let mut set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    set.extend(
        [
            "simulation.duration_s=40",
            "simulation.window_s=10",
            "simulation.ramp_s=5",
        ]
        .map(String::from),
    );
    Scenario::from_str(&format!("{text}\n{extra}"), Some(&path()), &set).unwrap()
}

/// A fault injected by a timed change of the mechanism's losses (the clutches' drag
/// tripled at 20 s, `ModelChange::Losses`), in both models: the run is the fault-free
/// one's bit for bit until the change; ten seconds later the clutches dissipate what a
/// run with the new drag from the start dissipates; the audit closes.
#[test]
fn a_clutch_that_drags_more_from_a_change_dissipates_as_a_run_made_with_it() {
    for kind in ModelKind::ALL {
        let before = fault_scenario("", &[]);
        let t_sd = before.pto.losses.clutch_drag_torque_n_m;
        assert!(t_sd > 0.0);
        let faulty = fault_scenario(
            &format!(
                "[[changes]]\nat_s = 20.0\nset = {{ \"pto.losses.clutch_drag_torque_n_m\" = {} }}\n",
                3.0 * t_sd
            ),
            &[],
        );
        let after = fault_scenario(
            "",
            &[&format!("pto.losses.clutch_drag_torque_n_m={}", 3.0 * t_sd)],
        );
        let run_of = |scn: &Scenario| run::run(kind, scn, &mut NoObserver).unwrap();
        let (a, f, b) = (run_of(&before), run_of(&faulty), run_of(&after));
        // Until the change, the fault-free run.
        for (x, y) in a.samples.iter().zip(&f.samples) {
            if x.time_s > 20.0 - 1e-9 {
                break;
            }
            assert_eq!(
                x.buoy_position_m, y.buoy_position_m,
                "{kind} at {} s",
                x.time_s
            );
            assert_eq!(x.flywheel_speed_rad_s, y.flywheel_speed_rad_s);
        }
        let drag = |o: &run::RunOutput| o.summary.window_energy.clutch_drag_j;
        let (da, df, db) = (drag(&a), drag(&f), drag(&b));
        assert!(
            df > 2.5 * da,
            "{kind}: the window's clutch drag {df} J against {da} J without the fault"
        );
        assert!(
            (df - db).abs() < 0.02 * db,
            "{kind}: the window's clutch drag {df} J against {db} J with the drag from the start"
        );
        let gen = |o: &run::RunOutput| o.summary.generated_energy_j;
        assert!(gen(&f) < gen(&a), "{kind}: the fault costs power");
        assert!(
            (gen(&f) - gen(&b)).abs() < 0.01 * gen(&b),
            "{kind}: generated {} J against {} J",
            gen(&f),
            gen(&b)
        );
        let audit = &f.summary.energy_audit;
        assert!(audit.residual_fraction < 2e-4, "{kind}: {audit:?}");
        eprintln!(
            "{kind}: clutch drag in the window {da:.4} J → {df:.4} J (from the start {db:.4} J); \
             generated {:.3} → {:.3} J ({:.3}); audit residual {:.1e}",
            gen(&a),
            gen(&f),
            gen(&b),
            audit.residual_fraction
        );
    }
}

/// A change of the losses where there is no mechanism is refused as `--set` refuses.
#[test]
fn a_change_of_the_losses_without_a_mechanism_is_refused() {
    let text = std::fs::read_to_string(path()).unwrap();
    let e = Scenario::from_str(
        &format!(
            "{text}\n[[changes]]\nat_s = 1.0\nset = {{ \"pto.losses.clutch_drag_torque_n_m\" = 0.2 }}\n"
        ),
        Some(&path()),
        &["pto.linear_damping_n_s_m=100".to_string()],
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("pto.losses.clutch_drag_torque_n_m") && e.contains("no mechanism"),
        "{e}"
    );
}

/// The changes read no sample themselves: wrapped around controllers that read none (a
/// sweep's run without control), the driver computes none; around one that reads them, it
/// does.
#[test]
fn timed_changes_read_the_samples_their_controllers_read() {
    let scn = scenario(
        "[[changes]]\nat_s = 0.5\nset = { \"pto.load_coefficient\" = 0.2 }\n",
        &[],
    )
    .unwrap();
    let quiet = Timed::new(&scn, Box::new(twin::model::NoHooks));
    assert!(!quiet.reads_samples());
    /// A controller that reads its samples (the default).
    struct Reads;
    impl Hooks for Reads {}
    let controlled = Timed::new(&scn, Box::new(Reads));
    assert!(controlled.reads_samples());
}
