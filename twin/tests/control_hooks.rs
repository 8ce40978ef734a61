//! The resonance controllers in both models: the supplementary-inertia controller
//! (MODEL.md §6) identifies the wave, tracks the desired mass it steps to, the audit
//! closes with it on, and the two models agree on the gain; the control stiffness
//! mechanism (§7) applies its force law, closes the audit and agrees across models.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common_paths;

use common_paths::scenario;
use twin::control::InertiaController;
use twin::model::{ModelKind, NoHooks};
use twin::run::{self, NoObserver, RunOutput};

fn run_ch4(kind: ModelKind, set: &[&str]) -> RunOutput {
    let scn = scenario("thesis/ch4-regular-case2.toml", set);
    run::run(kind, &scn, &mut NoObserver).unwrap()
}

/// After the identifier has two periods the desired mass steps from the empty chamber's
/// 112 kg to the mass that tunes the buoy to the wave; the loop follows the step and
/// locks within its band, and the identified frequency is the wave's.
#[test]
fn mass_loop_tracks_the_step_to_the_tuned_mass() {
    let setup = run::setup(&scenario("thesis/ch4-regular-case2.toml", &[])).unwrap();
    let tuned = InertiaController::new(&setup).unwrap().tuned_mass_kg(2.618);
    let out = run_ch4(ModelKind::Lumped, &[]);
    let first = &out.samples[0];
    assert!((first.supplementary_mass_kg - 112.0).abs() < 1e-6);
    // On the rack branch the tuned buoy's own mode, at nearly the wave's frequency, beats
    // with the forced motion after the step for some 30 s; by 50 s it has died away.
    let late: Vec<_> = out.samples.iter().filter(|s| s.time_s >= 50.0).collect();
    for s in &late {
        assert!(
            (s.identified_frequency_rad_s - 2.618).abs() < 0.01 * 2.618,
            "identified {} rad/s at {} s",
            s.identified_frequency_rad_s,
            s.time_s
        );
        assert!(
            (s.desired_mass_kg - tuned).abs() < 0.01 * tuned,
            "{}",
            s.desired_mass_kg
        );
        // Within the lock band, or catching up with the latest re-choice of the target.
        assert!(
            (s.supplementary_mass_kg - s.desired_mass_kg).abs() < 0.01 * s.desired_mass_kg,
            "mass {} kg vs desired {} kg at {} s",
            s.supplementary_mass_kg,
            s.desired_mass_kg,
            s.time_s
        );
    }
    // The step was taken: by 30 s the loop has moved most of the way.
    let at30 = out.samples.iter().find(|s| s.time_s >= 30.0).unwrap();
    assert!(at30.supplementary_mass_kg > 112.0 + 0.9 * (tuned - 112.0));
}

/// With control on the audit closes in both models, the controller draws pump work, the
/// summary's net energy is the generated minus the drawn, and control raises the energy.
#[test]
fn control_closes_the_audit_and_raises_the_energy_in_both_models() {
    let mut gains = Vec::new();
    for kind in ModelKind::ALL {
        let on = run_ch4(kind, &[]);
        let off = run_ch4(kind, &["control.inertia.enabled=false"]);
        let s = &on.summary;
        assert!(
            s.energy_audit.residual_fraction < 5e-3,
            "{kind}: {:?}",
            s.energy_audit
        );
        assert!(
            on.samples.last().unwrap().control_energy_j > 0.0,
            "{kind}: no pump work"
        );
        assert_eq!(
            s.net_generated_energy_j,
            s.generated_energy_j - s.control_energy_j
        );
        assert_eq!(off.summary.control_energy_j, 0.0);
        let gain = s.net_generated_energy_j / off.summary.generated_energy_j - 1.0;
        assert!(gain > 0.05, "{kind}: gain {gain}");
        gains.push(gain);
    }
    // The two models agree on the controlled gain E_on/E_off within 3 % (they give
    // +10.7 % and +10.3 %).
    assert!(
        ((1.0 + gains[0]) / (1.0 + gains[1]) - 1.0).abs() < 0.03,
        "gains {gains:?}"
    );
}

/// Disabled, the controller is absent: the run is the passive rig's, bit for bit.
#[test]
fn disabled_control_is_the_passive_rig() {
    let scn = scenario(
        "thesis/ch4-regular-case2.toml",
        &["control.inertia.enabled=false"],
    );
    let setup = run::setup(&scn).unwrap();
    let a = run::run(ModelKind::Lumped, &scn, &mut NoObserver).unwrap();
    let b = run::run_setup(ModelKind::Lumped, &setup, &mut NoHooks, &mut NoObserver).unwrap();
    assert_eq!(a.summary.generated_energy_j, b.summary.generated_energy_j);
    assert_eq!(a.samples.len(), b.samples.len());
}

/// The CSM's pressure unit as the chapter-5 scenarios ship it.
fn scn_unit() -> twin::control::hydraulics::CsmParams {
    scenario("thesis/ch5-case2.toml", &[])
        .control
        .stiffness
        .unit
}

fn run_ch5(kind: ModelKind, set: &[&str]) -> RunOutput {
    let scn = scenario("thesis/ch5-case2.toml", set);
    run::run(kind, &scn, &mut NoObserver).unwrap()
}

/// The CSM with a fixed cylinder force: the force on the buoy is the §7 law of the
/// heave, the pressure loop holds the cylinder force, the audit closes in both models,
/// the softened buoy takes more energy, and the two models agree on the gain within 3 %.
#[test]
fn fixed_csm_softens_the_buoy_in_both_models() {
    let set = [
        "control.stiffness.mode=fixed",
        "control.stiffness.cylinder_force_n=500",
    ];
    let mut ratios = Vec::new();
    for kind in ModelKind::ALL {
        let on = run_ch5(kind, &set);
        let off = run_ch5(kind, &[]);
        let s = &on.summary;
        assert!(
            s.energy_audit.residual_fraction < 5e-3,
            "{kind}: {:?}",
            s.energy_audit
        );
        assert!(s.control_energy_j > 0.0, "{kind}: the pump drew nothing");
        // The loop holds the force's mean within its dead band; the accumulator takes
        // the cylinders' breathing.
        let held: Vec<_> = on.samples.iter().filter(|x| x.time_s > 20.0).collect();
        let mean = held.iter().map(|x| x.csm_cylinder_force_n).sum::<f64>() / held.len() as f64;
        let band = scn_unit().force_dead_band_n;
        assert!((mean - 500.0).abs() <= band, "{kind}: mean F_cyl {mean} N");
        // The swing is the HP accumulator's polytropic law for the oil the cylinders
        // breathe, n·A_c·(√(z² + R²) − R) at the largest heave (plus a quarter for the
        // loop's corrections and the LP line).
        let unit = scn_unit();
        let z_max = held.iter().map(|x| x.heave_m.abs()).fold(0.0, f64::max);
        let r = unit.lever_radius_m;
        let a_c = unit.cylinder_area_m2();
        let breathed_m3 =
            f64::from(unit.cylinder_count) * a_c * ((z_max * z_max + r * r).sqrt() - r);
        let p_mean = held.iter().map(|x| x.csm_node_pressure_pa).sum::<f64>() / held.len() as f64;
        let gas_m3 = unit.hp_gas_volume_m3
            * (unit.hp_precharge_pa / p_mean).powf(1.0 / unit.polytropic_index);
        let swing_n =
            |dv: f64| p_mean * ((gas_m3 / (gas_m3 + dv)).powf(unit.polytropic_index) - 1.0) * a_c;
        let (drop_n, rise_n) = (swing_n(breathed_m3), swing_n(-breathed_m3));
        assert!(drop_n < 0.0 && rise_n > 0.0);
        for x in &held {
            let deviation = x.csm_cylinder_force_n - 500.0;
            assert!(
                deviation > 1.25 * drop_n - band && deviation < 1.25 * rise_n + band,
                "{kind}: F_cyl {} N outside {drop_n}..{rise_n} N of the accumulator law",
                x.csm_cylinder_force_n
            );
            let law = 4.0 * x.csm_cylinder_force_n * x.heave_m / (x.heave_m.powi(2) + 0.36).sqrt();
            assert!(
                (x.csm_force_n - law).abs() < 1e-9 * (1.0 + law.abs()),
                "{} vs {law}",
                x.csm_force_n
            );
        }
        let ratio = s.generated_energy_j / off.summary.generated_energy_j;
        assert!(ratio > 1.2, "{kind}: {ratio}");
        ratios.push(ratio);
    }
    assert!((ratios[0] / ratios[1] - 1.0).abs() < 0.03, "{ratios:?}");
}

/// `auto` chooses the force that brings the natural frequency to the identified wave's,
/// by MODEL.md §7's rule ω² (M + A) = S_b + K_add with the cylinders' negative spring
/// K_add = −n F_cyl / R at small heave: F_cyl = (S_b − ω² (M + A)) R / n, the mass the
/// buoy's with its added mass (not the clutched flywheel's), here ≈ 1,000 N; and the
/// softened buoy takes far more energy than the rig without the CSM.
#[test]
fn auto_csm_identifies_the_wave_and_softens_by_the_studys_rule() {
    let set = ["control.stiffness.mode=auto"];
    let out = run_ch5(ModelKind::Lumped, &set);
    let last = out.samples.last().unwrap();
    let omega = last.identified_frequency_rad_s;
    assert!((omega - 2.618).abs() < 0.01 * 2.618, "{omega}");
    let scn = scenario("thesis/ch5-case2.toml", &set);
    let setup = run::setup(&scn).unwrap();
    let unit = scn.control.stiffness.unit;
    let mass_kg = scn.buoy.mass_kg + setup.hydro.added_mass_kg()[1];
    let rule_n = (setup.hydro.heave_stiffness_n_m - omega * omega * mass_kg) * unit.lever_radius_m
        / f64::from(unit.cylinder_count);
    assert!(rule_n > 500.0 && rule_n < unit.force_max_n, "{rule_n}");
    let f = last.csm_set_point_n;
    assert!(
        (f - rule_n).abs() < 0.01 * rule_n,
        "set-point {f} N, the rule {rule_n} N"
    );
    assert!(out.summary.energy_audit.residual_fraction < 5e-3);
    let off = run_ch5(ModelKind::Lumped, &["control.stiffness.mode=off"]);
    let gain = out.summary.net_generated_energy_j / off.summary.generated_energy_j;
    assert!(gain > 1.5, "net gain {gain}");
}

/// The hydraulic parameters are scenario keys: a slower motor moves the mass more
/// slowly, and a bad value is refused with its table and key.
#[test]
fn hydraulic_parameters_are_scenario_keys() {
    let at = |out: &RunOutput, t: f64| {
        out.samples
            .iter()
            .find(|s| s.time_s >= t)
            .unwrap()
            .supplementary_mass_kg
    };
    let fast = run_ch4(ModelKind::Lumped, &[]);
    let slow = run_ch4(
        ModelKind::Lumped,
        &["control.inertia.eha.motor_speed_max_rad_s=20"],
    );
    assert!(at(&slow, 25.0) < at(&fast, 25.0) - 50.0);
    let scn = scenario(
        "thesis/ch4-regular-case2.toml",
        &["control.inertia.eha.pump_efficiency=-1"],
    );
    let err = run::run(ModelKind::Lumped, &scn, &mut NoObserver).unwrap_err();
    let text = err.to_string();
    assert!(err.is_bad_input(), "{text}");
    assert!(
        text.contains("[control.inertia.eha]") && text.contains("pump_efficiency"),
        "{text}"
    );
}

/// Net mean power of a case (`run`: [`run_ch4`], [`run_ch5`]) with `set`, over the
/// last `window_s` of a run of `duration_s`, in `kind`; its audit closed.
fn net_power_w(
    run: fn(ModelKind, &[&str]) -> RunOutput,
    kind: ModelKind,
    set: &[&str],
    duration_s: f64,
    window_s: f64,
) -> f64 {
    let (duration, window) = (
        format!("simulation.duration_s={duration_s}"),
        format!("simulation.window_s={window_s}"),
    );
    let mut all: Vec<&str> = set.to_vec();
    all.extend([duration.as_str(), window.as_str()]);
    let out = run(kind, &all);
    assert!(out.summary.energy_audit.residual_fraction < 5e-3);
    out.summary.net_generated_energy_j / window_s
}

/// The best of `f` over `grid`, refined by `refine` offsets around the grid's best: that
/// grid point and the best value found.
fn best_on_grid(grid: &[f64], refine: &[f64], f: impl Fn(f64) -> f64) -> (f64, f64) {
    let on_grid: Vec<(f64, f64)> = grid.iter().map(|&x| (x, f(x))).collect();
    let (x_best, _) = on_grid
        .iter()
        .copied()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    let best = refine
        .iter()
        .map(|d| f(x_best + d))
        .fold(f64::NEG_INFINITY, f64::max);
    (x_best, best)
}

/// `seek` finds by itself what the best fixed cylinder force gives (the yardstick: a
/// grid of fixed forces every 200 N, refined by 50 N around its best), from a start at no force and from
/// one beyond the range it may use, within 100 s (42 periods of the 2.4 s wave): its net
/// power from then on is within 5 % of the best fixed force's; and the two models agree
/// on its gain over the rig without the CSM within 3 %.
#[test]
fn seek_csm_reaches_the_best_fixed_force_from_any_start_in_both_models() {
    let fixed = |f: f64| {
        let force = format!("control.stiffness.cylinder_force_n={f}");
        let set = ["control.stiffness.mode=fixed", force.as_str()];
        net_power_w(run_ch5, ModelKind::Lumped, &set, 120.0, 60.0)
    };
    let grid: Vec<f64> = (0..=6).map(|k| 200.0 * k as f64).collect();
    let (f_grid, best_w) = best_on_grid(&grid, &[-100.0, -50.0, 0.0, 50.0, 100.0], fixed);
    eprintln!("best fixed force about {f_grid} N: {best_w:.3} W net");
    // An optimum inside the range, not at a bound: the seeker has something to find.
    assert!(f_grid > 0.0 && f_grid < 1200.0, "{f_grid}");
    for start in [0.0, 4000.0] {
        let from = format!("control.stiffness.cylinder_force_n={start}");
        let set = ["control.stiffness.mode=seek", from.as_str()];
        let seek = net_power_w(run_ch5, ModelKind::Lumped, &set, 160.0, 60.0);
        eprintln!("seek from {start} N: {seek:.3} W net over 100–160 s");
        assert!(
            seek > 0.95 * best_w,
            "from {start} N: {seek} W, best fixed {best_w} W"
        );
    }
    let gain = |kind| {
        let seek = net_power_w(run_ch5, kind, &["control.stiffness.mode=seek"], 300.0, 60.0);
        let off = net_power_w(run_ch5, kind, &["control.stiffness.mode=off"], 300.0, 60.0);
        seek / off
    };
    let (lumped, multibody) = (gain(ModelKind::Lumped), gain(ModelKind::Multibody));
    eprintln!("seek gains: lumped {lumped:.3}, multibody {multibody:.3}");
    assert!(lumped > 2.0, "{lumped}");
    assert!(
        (lumped / multibody - 1.0).abs() < 0.03,
        "{lumped} vs {multibody}"
    );
}

/// `control.inertia.mode = "seek"` finds by itself the best locked inertia (the yardstick:
/// the HFW on its rack branch locked at each inertia of the chamber's reach, on a grid
/// refined around its best), within 5 % of its net power, and does at least as well as
/// the rule; both models agree on its gain over the uncontrolled rig (the HFW locked
/// empty) within 3 %.
#[test]
fn seek_hfw_reaches_the_best_locked_inertia_in_both_models() {
    let ch4 = |kind, set: &[&str], duration_s| net_power_w(run_ch4, kind, set, duration_s, 60.0);
    let locked = |i: f64| {
        let inertia = format!("control.inertia.chamber.inertia_empty_kg_m2={i}");
        ch4(
            ModelKind::Lumped,
            &["control.inertia.mode=locked", inertia.as_str()],
            120.0,
        )
    };
    let grid: Vec<f64> = (1..=8).map(|k| 0.02 * k as f64).collect();
    let (i_grid, best_w) = best_on_grid(&grid, &[-0.01, 0.0, 0.01], locked);
    assert!(i_grid > 0.02 && i_grid < 0.16, "{i_grid}");
    let seek_w = ch4(ModelKind::Lumped, &["control.inertia.mode=seek"], 300.0);
    let rule_w = ch4(ModelKind::Lumped, &["control.inertia.mode=rule"], 300.0);
    eprintln!(
        "best locked about {i_grid} kg·m²: {best_w:.3} W; seek {seek_w:.3} W; rule {rule_w:.3} W"
    );
    assert!(
        seek_w > 0.95 * best_w,
        "seek {seek_w} W, best locked {best_w} W"
    );
    assert!(seek_w > 0.99 * rule_w, "seek {seek_w} W, rule {rule_w} W");
    let gain = |kind| {
        ch4(kind, &["control.inertia.mode=seek"], 300.0)
            / ch4(kind, &["control.inertia.mode=locked"], 300.0)
    };
    let (lumped, multibody) = (gain(ModelKind::Lumped), gain(ModelKind::Multibody));
    eprintln!("HFW seek gains: lumped {lumped:.3}, multibody {multibody:.3}");
    assert!(lumped > 1.05, "{lumped}");
    assert!(
        (lumped / multibody - 1.0).abs() < 0.03,
        "{lumped} vs {multibody}"
    );
}

/// The CSM seeking through a sea whose period steps at 100 s (the shipped
/// `ch5-period-step-seek.toml`, case 2's wave then case 3's): before the step it holds
/// case 2's best force (about 800 N), after it it restarts and climbs to case 3's (about
/// 1,000 N), its net power over the last 40 s within 5 % of the best of the fixed forces
/// around that optimum in the same sea.
#[test]
fn seek_csm_follows_a_sea_whose_period_steps() {
    let run_with = |set: &[&str]| {
        let scn = scenario("ch5-period-step-seek.toml", set);
        run::run(ModelKind::Lumped, &scn, &mut NoObserver).unwrap()
    };
    let seek = run_with(&[]);
    let mean_set_point = |from: f64, to: f64| {
        let xs: Vec<f64> = seek
            .samples
            .iter()
            .filter(|s| s.time_s >= from && s.time_s < to)
            .map(|s| s.csm_set_point_n)
            .collect();
        xs.iter().sum::<f64>() / xs.len() as f64
    };
    let (before, after) = (mean_set_point(60.0, 100.0), mean_set_point(210.0, 250.0));
    eprintln!("set-point before the step {before:.0} N, after {after:.0} N");
    assert!(before > 600.0 && before < 950.0, "{before}");
    assert!(after > 900.0 && after < 1200.0, "{after}");
    let net_w = |out: &RunOutput| out.summary.net_generated_energy_j / 40.0;
    let best_w = [900.0, 1000.0, 1100.0]
        .iter()
        .map(|f| {
            let force = format!("control.stiffness.cylinder_force_n={f}");
            net_w(&run_with(&["control.stiffness.mode=fixed", &force]))
        })
        .fold(f64::NEG_INFINITY, f64::max);
    eprintln!(
        "seek {:.3} W net after the step, best fixed {best_w:.3} W",
        net_w(&seek)
    );
    assert!(net_w(&seek) > 0.95 * best_w, "{} vs {best_w}", net_w(&seek));
    assert!(seek.summary.energy_audit.residual_fraction < 5e-3);
}
