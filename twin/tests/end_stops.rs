//! The shaft's end-stops in both models: a contact's restitution against the closed form
//! of the linear spring–dashpot that lets go at zero force, the audits closing with the
//! end-stops' losses, the two models agreeing on contacts and energy, and a contact
//! shorter than the step resolved by the lumped model's sub-steps.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common_paths;

use common_paths::scenario;
use twin::lumped::Lumped;
use twin::model::ModelKind;
use twin::run::{self, NoObserver};

/// Restitution of a linear spring–dashpot contact (mass m, stiffness k, damping c) that
/// ends when its force returns to zero (Schwager & Pöschel 2007, Phys. Rev. E 75,
/// 051304, eq. 19; valid for β < ω₀/√2): e = exp(−β/ω·(π − arctan(2βω/(ω² − β²)))),
/// β = c/2m, ω₀² = k/m, ω² = ω₀² − β².
fn restitution_closed_form(m: f64, k: f64, c: f64) -> f64 {
    let beta = c / (2.0 * m);
    let w0 = (k / m).sqrt();
    assert!(beta < w0 / 2f64.sqrt());
    let w = (w0 * w0 - beta * beta).sqrt();
    (-beta / w * (std::f64::consts::PI - (2.0 * beta * w / (w * w - beta * beta)).atan())).exp()
}

/// The bare buoy thrown at the top end-stop in still water, with a contact so stiff (4 ms)
/// that buoyancy and radiation hardly act during it: its rebound speed over its impact
/// speed is the closed form's restitution, and the energy the end-stop took is the
/// kinetic energy the rebound lost.
#[test]
fn a_contact_rebounds_with_the_spring_dashpots_restitution() {
    let (k, zeta) = (1e8, 0.2);
    let base = scenario("thesis/free-decay.toml", &[]);
    let m = Lumped::new(&run::setup(&base).unwrap())
        .unwrap()
        .equations
        .effective_mass_kg();
    let c = 2.0 * zeta * (k * m).sqrt();
    let set = [
        "buoy.stroke_m=0.01".to_string(),
        "buoy.initial_position_m=0".into(),
        "buoy.initial_velocity_m_s=0.5".into(),
        format!("buoy.end_stop_stiffness_n_m={k}"),
        format!("buoy.end_stop_damping_n_s_m={c}"),
        "simulation.dt_s=2e-5".into(),
        "simulation.output_interval_s=2e-5".into(),
        "simulation.duration_s=0.06".into(),
        "simulation.window_s=0.06".into(),
    ];
    let scn = scenario(
        "thesis/free-decay.toml",
        &set.iter().map(String::as_str).collect::<Vec<_>>(),
    );
    let out = run::run(ModelKind::Lumped, &scn, &mut NoObserver).unwrap();
    assert_eq!(out.summary.end_stop_hits, 1);
    let s = &out.samples;
    let first = s.iter().position(|x| x.end_stop_force_n != 0.0).unwrap();
    let last = first
        + s[first..]
            .iter()
            .position(|x| x.end_stop_force_n == 0.0)
            .unwrap();
    let (v_in, v_out) = (s[first - 1].buoy_velocity_m_s, s[last].buoy_velocity_m_s);
    assert!(v_in > 0.4 && v_out < 0.0, "{v_in} {v_out}");
    let e = -v_out / v_in;
    let expect = restitution_closed_form(m, k, c);
    assert!(
        (e - expect).abs() < 0.01 * expect,
        "e = {e}, closed form {expect}"
    );
    // Peak force near the undamped k·v/ω₀.
    let peak = s.iter().map(|x| -x.end_stop_force_n).fold(0.0, f64::max);
    let undamped = v_in * (k * m).sqrt();
    assert!(
        peak > 0.6 * undamped && peak < undamped,
        "{peak} vs {undamped}"
    );
    let a = out.summary.energy_audit;
    let lost = 0.5 * m * (v_in * v_in - v_out * v_out);
    assert!(
        (a.end_stop_j - lost).abs() < 0.02 * lost,
        "end-stop {} J vs kinetic energy lost {lost} J",
        a.end_stop_j
    );
    assert!(a.residual_fraction < 1e-6, "{a:?}");
}

/// ch3-case2 with its stroke cut to 4 cm, so the buoy meets both end-stops on every
/// wave: the audits close with the end-stops' losses, and the two models see the same
/// contacts, take about the same energy into the end-stops and generate the same.
#[test]
fn both_models_hit_the_same_end_stops_and_close_their_audits() {
    let scn = scenario("thesis/ch3-case2.toml", &["buoy.stroke_m=0.04"]);
    let l = run::run(ModelKind::Lumped, &scn, &mut NoObserver)
        .unwrap()
        .summary;
    let m = run::run(ModelKind::Multibody, &scn, &mut NoObserver)
        .unwrap()
        .summary;
    for s in [&l, &m] {
        assert!(
            s.end_stop_hits >= 40,
            "{}: {} hits",
            s.model,
            s.end_stop_hits
        );
        assert!(s.window_energy.end_stop_j > 0.05 * s.generated_energy_j);
        // The end-stops hold the buoy near the stroke.
        assert!(s.buoy_amplitude_m < 0.045, "{}", s.buoy_amplitude_m);
    }
    assert!(
        l.energy_audit.residual_fraction < 1e-4,
        "{:?}",
        l.energy_audit
    );
    assert!(
        m.energy_audit.residual_fraction < 5e-3,
        "{:?}",
        m.energy_audit
    );
    assert!(l.end_stop_hits.abs_diff(m.end_stop_hits) <= 2);
    let rel = |a: f64, b: f64| (a - b).abs() / a.abs();
    // The energy the multibody model's end-stops take is first order in its fixed step
    // (a contact lasts about 18 steps at 5 ms; the implicit spring at the step's mean
    // deflection leads the explicit hydrostatics by half a step): +17 % at the 5 ms step,
    // +3 % at 1 ms, +0.3 % at 0.5 ms. It converges to the lumped model's located events.
    let fine = run::run(
        ModelKind::Multibody,
        &scenario(
            "thesis/ch3-case2.toml",
            &["buoy.stroke_m=0.04", "simulation.dt_s=0.001"],
        ),
        &mut NoObserver,
    )
    .unwrap()
    .summary;
    let (e_l, e_m, e_fine) = (
        l.window_energy.end_stop_j,
        m.window_energy.end_stop_j,
        fine.window_energy.end_stop_j,
    );
    assert!(rel(e_l, e_m) < 0.20, "{e_l} vs {e_m}");
    assert!(rel(e_l, e_fine) < 0.05, "{e_l} vs {e_fine} at 1 ms");
    assert!(
        rel(e_l, e_fine) < 0.3 * rel(e_l, e_m),
        "{e_l}: {e_m}, {e_fine} at 1 ms"
    );
    assert!(rel(l.generated_energy_j, m.generated_energy_j) < 0.03);
    // Without the cut stroke neither model reaches an end-stop.
    let free = run::run(
        ModelKind::Lumped,
        &scenario("thesis/ch3-case2.toml", &[]),
        &mut NoObserver,
    )
    .unwrap()
    .summary;
    assert_eq!(free.end_stop_hits, 0);
    assert_eq!(free.energy_audit.end_stop_j, 0.0);
}

/// A step longer than a contact lasts is split inside the contact, so the lumped model
/// resolves a stiff bumper at any step: with 1e9 N/m (ω ≈ 2,340 rad/s, a contact of about
/// 1.3 ms) the scenario's 10 ms step gives the hits, the end-stops' energy and the
/// generated energy of a 0.25 ms step, and the audit closes.
#[test]
fn a_contact_shorter_than_the_step_is_resolved_by_sub_steps() {
    let set = ["buoy.end_stop_stiffness_n_m=1e9", "buoy.stroke_m=0.04"];
    let coarse = run::run(
        ModelKind::Lumped,
        &scenario("thesis/ch3-case2.toml", &set),
        &mut NoObserver,
    )
    .unwrap()
    .summary;
    let mut fine_set = set.to_vec();
    fine_set.push("simulation.dt_s=0.00025");
    let fine = run::run(
        ModelKind::Lumped,
        &scenario("thesis/ch3-case2.toml", &fine_set),
        &mut NoObserver,
    )
    .unwrap()
    .summary;
    assert!(coarse.end_stop_hits >= 40, "{} hits", coarse.end_stop_hits);
    assert_eq!(coarse.end_stop_hits, fine.end_stop_hits);
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    let (e, e_fine) = (
        coarse.window_energy.end_stop_j,
        fine.window_energy.end_stop_j,
    );
    assert!(
        rel(e, e_fine) < 1e-3,
        "end-stops {e} J, {e_fine} J at 0.25 ms"
    );
    assert!(
        rel(coarse.generated_energy_j, fine.generated_energy_j) < 1e-4,
        "{} J, {} J at 0.25 ms",
        coarse.generated_energy_j,
        fine.generated_energy_j
    );
    assert!(coarse.energy_audit.residual_fraction < 1e-4);
}
