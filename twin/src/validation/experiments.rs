//! The plan of the standard bench and tank tests that would identify each fitted or
//! uncertain parameter (`wec validate --experiments`), each simulated by the twin at the
//! values in use, with the signal it gives, its change for a stated change of the
//! parameter and the sensor resolution needed to see that change; and the estimator of
//! the clutch drag from a spin-down record.
//!
//! - **Flywheel spin-down** (`scenarios/experiments/spin-down.toml`): brake off, buoy at
//!   rest in still water, flywheel started spinning; both clutches over-run and
//!   I_fl·dθ̇/dt = −(2·T_sd/k_g + T_b0 + c_b·θ̇) (`MechanismLosses`: the two clutches'
//!   drag reflected to the output shaft, the bearings' constant and viscous drag).
//! - **Heave free decay**: the rig in still water, the buoy released from 0.1 m with the
//!   PTO engaged as in the tank. The engaged flywheel (0.175 kg·m² reflects to about
//!   1100 kg at the rack) makes the decay dead-beat, so there is no decrement per cycle
//!   to read: the signals are the undershoot below equilibrium (C_d, friction) and the
//!   offset the buoy comes to rest at (the shaft's Coulomb and break-away friction).
//! - **Tilt test**: wave case 2 at β = 0 and 15°; the guide friction acts on the side
//!   load only when the frame is tilted, so the change of generated power between the
//!   two tilts carries μ_g.
//! - **Two-load efficiency**: wave case 2 at R_u = 0.05 and 0.2 N·m·s/rad, generated
//!   power P_g = T_u·θ̇ against absorbed power P_a (a load cell on the shaft × the buoy's
//!   velocity); η_pto changes with the mesh efficiency.
//!
//! The stated change of a parameter is 10 % of its bound range (a fitted parameter) or
//! of its value (the others); the resolution needed is half the change of the signal it
//! causes, so that the change spans two counts of the sensor.

use std::path::Path;

use serde::Serialize;

use crate::model::ModelKind;
use crate::run::{self, RunOutput, Sample, Setup};
use crate::scenario::Scenario;

use super::fit::{get_parameter, set_parameter, Applied};
use super::protocol::ParameterKind;
use super::{pct, run_model, Protocol, Result, ValidationError};

/// The spin-down scenario (built in).
pub const SPIN_DOWN_SCENARIO: &str = "builtin:scenarios/experiments/spin-down.toml";
/// The keys the spin-down sets after any override: brake off, buoy at rest.
pub const SPIN_DOWN_KEYS: [&str; 5] = [
    "pto.load_coefficient=0",
    "pto.brake.breakaway_torque_n_m=0",
    "pto.brake.coulomb_torque_n_m=0",
    "buoy.initial_position_m=0",
    "buoy.initial_velocity_m_s=0",
];
/// The keys the free decay sets on wave case 2.
pub const DECAY_KEYS: [&str; 5] = [
    "wave.kind=\"still\"",
    "simulation.ramp_s=0",
    "simulation.duration_s=20",
    "simulation.window_s=20",
    "buoy.initial_position_m=0.1",
];
/// The stated change of a parameter: this fraction of its bound range (or value).
pub const CHANGE_FRACTION: f64 = 0.1;
/// The rule of the stated changes and resolutions, as the plan states it.
pub const RULES: &str = "the stated change of a parameter is 10 % of its bound range \
    (fitted parameters) or of its value (the others), downwards when upwards would leave \
    the bounds; the sensor resolution needed is half the change of the signal, so that \
    the change spans two counts";

/// What the spin-down estimator knows of the output shaft besides the clutch drag.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KnownShaft {
    /// I_fl.
    pub inertia_kg_m2: f64,
    /// k_g.
    pub gear_ratio: f64,
    /// T_b0.
    pub bearing_drag_n_m: f64,
    /// c_b.
    pub bearing_viscous_n_m_s_rad: f64,
}

impl KnownShaft {
    /// The values of a setup.
    pub fn of(setup: &Setup) -> Self {
        let p = &setup.scenario.pto;
        KnownShaft {
            inertia_kg_m2: p.flywheel_inertia_kg_m2,
            gear_ratio: p.gear_ratio,
            bearing_drag_n_m: p.losses.bearing_drag_torque_n_m,
            bearing_viscous_n_m_s_rad: p.losses.bearing_viscous_n_m_s_rad,
        }
    }
}

/// The least-squares fit of a spin-down record.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SpinDownFit {
    /// The constant part of the deceleration, (2·T_sd/k_g + T_b0)/I_fl, rad/s².
    pub deceleration_rad_s2: f64,
    /// T_sd recovered.
    pub clutch_drag_n_m: f64,
    /// Samples used (while θ̇ ≥ max(5 % of its start, 0.5 rad/s)).
    pub samples: usize,
    /// Speed at the first and last sample used, rad/s.
    pub speeds_rad_s: [f64; 2],
}

/// Fits T_sd to a spin-down record by least squares on the deceleration law integrated
/// in time: θ̇_i + (c_b/I)·∫₀^{t_i} θ̇ dt = θ̇_0 − (A/I)·t_i with A = 2·T_sd/k_g + T_b0
/// (unknowns θ̇_0 and A; the integral by the trapezoidal rule), so T_sd = (A − T_b0)·k_g/2.
/// Uses the samples from the start while θ̇ ≥ max(5 % of its start, 0.5 rad/s) (at rest
/// the drags vanish); `None` with fewer than three.
pub fn fit_clutch_drag(samples: &[Sample], known: &KnownShaft) -> Option<SpinDownFit> {
    let first = samples.first()?;
    let w0 = first.flywheel_speed_rad_s;
    let cut = (0.05 * w0).max(0.5);
    let used: Vec<&Sample> = samples
        .iter()
        .take_while(|s| s.flywheel_speed_rad_s >= cut)
        .collect();
    if used.len() < 3 {
        return None;
    }
    let k = known.bearing_viscous_n_m_s_rad / known.inertia_kg_m2;
    let mut integral = 0.0;
    let mut prev: Option<&Sample> = None;
    let (mut st, mut sy, mut stt, mut sty) = (0.0, 0.0, 0.0, 0.0);
    let t0 = first.time_s;
    for s in &used {
        if let Some(p) = prev {
            integral +=
                0.5 * (p.flywheel_speed_rad_s + s.flywheel_speed_rad_s) * (s.time_s - p.time_s);
        }
        prev = Some(s);
        let t = s.time_s - t0;
        let y = s.flywheel_speed_rad_s + k * integral;
        st += t;
        sy += y;
        stt += t * t;
        sty += t * y;
    }
    let n = used.len() as f64;
    let slope = (n * sty - st * sy) / (n * stt - st * st);
    let a = -slope * known.inertia_kg_m2;
    Some(SpinDownFit {
        deceleration_rad_s2: -slope,
        clutch_drag_n_m: (a - known.bearing_drag_n_m) * known.gear_ratio / 2.0,
        samples: used.len(),
        speeds_rad_s: [w0, used.last().map_or(w0, |s| s.flywheel_speed_rad_s)],
    })
}

/// The spin-down's setup: the built-in scenario with `overrides`, then [`SPIN_DOWN_KEYS`],
/// then the values `applied`.
pub fn spin_down_setup(overrides: &[String], applied: &Applied) -> Result<Setup> {
    let mut sets = overrides.to_vec();
    sets.extend(SPIN_DOWN_KEYS.iter().map(|s| s.to_string()));
    let scn = Scenario::load(Path::new(SPIN_DOWN_SCENARIO), &sets)?;
    if scn.pto.initial_flywheel_speed_rad_s <= 0.0 {
        return Err(ValidationError::BadExperiment {
            key: "pto.initial_flywheel_speed_rad_s".into(),
            reason: "the spin-down needs the flywheel turning at the start (> 0 rad/s)".into(),
        });
    }
    Ok(applied.apply(&run::setup(&scn)?))
}

/// One recorded spin-down: the fit and the speed lost over the record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpinDownRun {
    /// The model.
    pub model: String,
    /// T_sd of the run.
    pub true_clutch_drag_n_m: f64,
    /// What the estimator knew.
    pub known: KnownShaft,
    /// The fit (`None`: the flywheel stopped at once).
    pub fit: Option<SpinDownFit>,
    /// (T_sd recovered − T_sd) / T_sd.
    pub relative_error: Option<f64>,
    /// The closed-form deceleration at the start, (2·T_sd/k_g + T_b0 + c_b·θ̇_0)/I_fl.
    pub law_deceleration_rad_s2: f64,
    /// θ̇ at the start minus θ̇ at the end of the record, rad/s.
    pub speed_lost_rad_s: f64,
    /// The record's length, s.
    pub record_s: f64,
}

/// Runs a spin-down setup with `model` and fits it.
pub fn spin_down(model: ModelKind, setup: &Setup) -> Result<SpinDownRun> {
    let out = run_model(model, setup)?;
    let known = KnownShaft::of(setup);
    let t_sd = setup.scenario.pto.losses.clutch_drag_torque_n_m;
    let w0 = setup.scenario.pto.initial_flywheel_speed_rad_s;
    let fit = fit_clutch_drag(&out.samples, &known);
    let (first, last) = match (out.samples.first(), out.samples.last()) {
        (Some(a), Some(b)) => (a, b),
        _ => {
            return Err(ValidationError::MissingFigure {
                run: "spin-down".into(),
                figure: "sample".into(),
            })
        }
    };
    Ok(SpinDownRun {
        model: model.name().into(),
        true_clutch_drag_n_m: t_sd,
        known,
        relative_error: fit
            .filter(|_| t_sd > 0.0)
            .map(|f| (f.clutch_drag_n_m - t_sd) / t_sd),
        fit,
        law_deceleration_rad_s2: (2.0 * t_sd / known.gear_ratio
            + known.bearing_drag_n_m
            + known.bearing_viscous_n_m_s_rad * w0)
            / known.inertia_kg_m2,
        speed_lost_rad_s: first.flywheel_speed_rad_s - last.flywheel_speed_rad_s,
        record_s: last.time_s - first.time_s,
    })
}

/// A signal of a test at the values in use.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Signal {
    /// What is measured.
    pub quantity: String,
    /// Its unit.
    pub unit: String,
    /// The lumped model's value (`null` when the run gives none).
    pub value: f64,
    /// The multibody model's, when it was run.
    pub multibody: Option<f64>,
}

/// How a signal changes with a parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SignalChange {
    /// The parameter.
    pub parameter: String,
    /// Its scenario keys.
    pub keys: Vec<String>,
    /// Its value in use.
    pub value: f64,
    /// The stated change.
    pub change: f64,
    /// The parameter's unit.
    pub unit: String,
    /// The signal.
    pub quantity: String,
    /// The signal's unit.
    pub signal_unit: String,
    /// The signal's change for the parameter's.
    pub signal_change: f64,
    /// The sensor resolution needed: half the signal's change.
    pub resolution: f64,
}

/// One test of the plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Experiment {
    /// Its name.
    pub name: String,
    /// The parameters it identifies.
    pub identifies: Vec<String>,
    /// The scenario it starts from.
    pub scenario: String,
    /// The keys it sets on it (each run's `--set` arguments).
    pub keys: Vec<Vec<String>>,
    /// What to measure, and how the parameter follows.
    pub measure: String,
    /// The expected signals.
    pub signals: Vec<Signal>,
    /// Their sensitivities.
    pub sensitivities: Vec<SignalChange>,
}

/// A parameter without a test here, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Untested {
    /// The parameter.
    pub parameter: String,
    /// Why.
    pub reason: String,
}

/// The plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExperimentPlan {
    /// The rule of the stated changes and resolutions.
    pub rules: String,
    /// The tests.
    pub experiments: Vec<Experiment>,
    /// The estimator on the simulated spin-downs (one per model run).
    pub spin_down_estimates: Vec<SpinDownRun>,
    /// What the tests leave open.
    pub untested: Vec<Untested>,
}

/// A parameter's name, unit and stated change at `value`.
fn change_of(protocol: &Protocol, kind: ParameterKind, value: f64) -> (String, String, f64) {
    if let Some(p) = protocol.parameters.iter().find(|p| p.kind == kind) {
        let d = CHANGE_FRACTION * (p.bounds[1] - p.bounds[0]);
        let d = if value + d > p.bounds[1] { -d } else { d };
        return (p.name.clone(), p.unit.clone(), d);
    }
    let name = protocol
        .fixed
        .iter()
        .find(|f| f.kind == kind)
        .map_or_else(|| format!("{kind:?}"), |f| f.name.clone());
    let unit = match kind {
        ParameterKind::BearingDrag | ParameterKind::ClutchDrag => "N·m",
        ParameterKind::FlywheelInertia => "kg·m²",
        _ => "",
    };
    (name, unit.into(), CHANGE_FRACTION * value)
}

/// A [`SignalChange`] from the signal at the values in use and with the change.
#[allow(clippy::too_many_arguments)]
fn signal_change(
    parameter: (String, String, f64),
    keys: &[&str],
    value: f64,
    quantity: &str,
    signal_unit: &str,
    base: f64,
    changed: f64,
) -> SignalChange {
    let (name, unit, change) = parameter;
    let d = changed - base;
    SignalChange {
        parameter: name,
        keys: keys.iter().map(|s| s.to_string()).collect(),
        value,
        change,
        unit,
        quantity: quantity.into(),
        signal_unit: signal_unit.into(),
        signal_change: d,
        resolution: 0.5 * d.abs(),
    }
}

fn with_param(setup: &Setup, kind: ParameterKind, value: f64) -> Setup {
    let mut s = setup.clone();
    set_parameter(&mut s, kind, value);
    s
}

/// The undershoot of a release from above: how far below equilibrium the buoy goes
/// after it first crosses it, mm (0 when it never crosses).
fn undershoot_mm(out: &RunOutput) -> f64 {
    let x: Vec<f64> = out.samples.iter().map(|s| s.buoy_position_m).collect();
    match x.iter().position(|&v| v < 0.0) {
        Some(i) => -1000.0 * x[i..].iter().copied().fold(0.0, f64::min),
        None => 0.0,
    }
}

/// Where the buoy comes to rest: its displacement at the end of the run, mm.
fn rest_offset_mm(out: &RunOutput) -> f64 {
    out.samples
        .last()
        .map_or(f64::NAN, |s| 1000.0 * s.buoy_position_m)
}

/// Wave case 2 of the protocol with `overrides` then `keys`, the values `applied`.
fn case2_setup(
    protocol: &Protocol,
    overrides: &[String],
    keys: &[String],
    applied: &Applied,
) -> Result<(Setup, String)> {
    let case = protocol
        .cases
        .get(1)
        .ok_or_else(|| ValidationError::MissingFigure {
            run: "experiments".into(),
            figure: "wave case 2".into(),
        })?;
    let mut sets = overrides.to_vec();
    sets.extend(keys.iter().cloned());
    let scn = Scenario::load(&case.scenario, &sets)?;
    Ok((
        applied.apply(&run::setup(&scn)?),
        case.scenario.display().to_string(),
    ))
}

/// η_pto of a run, %.
fn eta_pct(out: &RunOutput) -> f64 {
    out.summary.pto_efficiency.map_or(f64::NAN, pct)
}

/// The plan at the values `applied` (the fit, or none: the scenario files'), the
/// overrides applied to every scenario; the spin-down also through the multibody model
/// when `models` has it.
pub fn plan(
    protocol: &Protocol,
    models: &[ModelKind],
    overrides: &[String],
    applied: &Applied,
) -> Result<ExperimentPlan> {
    let lumped = ModelKind::Lumped;
    let mut experiments = Vec::new();
    let mut estimates = Vec::new();

    // Spin-down.
    let sd = spin_down_setup(overrides, applied)?;
    let base = spin_down(lumped, &sd)?;
    let t_sd = get_parameter(&sd, ParameterKind::ClutchDrag);
    let t_b0 = get_parameter(&sd, ParameterKind::BearingDrag);
    let mut multibody = None;
    if models.contains(&ModelKind::Multibody) {
        let mb = spin_down(ModelKind::Multibody, &sd)?;
        multibody = Some(mb.clone());
        estimates.push(mb);
    }
    let decel = |r: &SpinDownRun| r.fit.map_or(f64::NAN, |f| f.deceleration_rad_s2);
    let mut sens = Vec::new();
    for (kind, v) in [
        (ParameterKind::ClutchDrag, t_sd),
        (ParameterKind::BearingDrag, t_b0),
    ] {
        let c = change_of(protocol, kind, v);
        let changed = spin_down(lumped, &with_param(&sd, kind, v + c.2))?;
        sens.push(signal_change(
            c.clone(),
            kind.keys(),
            v,
            "speed lost over the record",
            "rad/s",
            base.speed_lost_rad_s,
            changed.speed_lost_rad_s,
        ));
        sens.push(signal_change(
            c,
            kind.keys(),
            v,
            "deceleration",
            "rad/s²",
            decel(&base),
            decel(&changed),
        ));
    }
    let mut keys: Vec<String> = overrides.to_vec();
    keys.extend(SPIN_DOWN_KEYS.iter().map(|s| s.to_string()));
    experiments.push(Experiment {
        name: "flywheel spin-down, brake off".into(),
        identifies: vec![
            change_of(protocol, ParameterKind::ClutchDrag, t_sd).0,
            change_of(protocol, ParameterKind::BearingDrag, t_b0).0,
        ],
        scenario: SPIN_DOWN_SCENARIO.into(),
        keys: vec![keys],
        measure: format!(
            "the flywheel (output shaft) speed θ̇(t) with an encoder from {} rad/s, buoy at \
             rest, brake off: I_fl·dθ̇/dt = −(2·T_sd/k_g + T_b0 + c_b·θ̇); the least-squares \
             slope gives A = 2·T_sd/k_g + T_b0, so T_sd = (A − T_b0)·k_g/2 with T_b0 known \
             (the test sees the sum only)",
            sd.scenario.pto.initial_flywheel_speed_rad_s
        ),
        signals: vec![
            Signal {
                quantity: format!("speed lost over the {:.0} s record", base.record_s),
                unit: "rad/s".into(),
                value: base.speed_lost_rad_s,
                multibody: multibody.as_ref().map(|m| m.speed_lost_rad_s),
            },
            Signal {
                quantity: "deceleration (least squares)".into(),
                unit: "rad/s²".into(),
                value: decel(&base),
                multibody: multibody.as_ref().map(decel),
            },
        ],
        sensitivities: sens,
    });
    estimates.insert(0, base);

    // Heave free decay.
    let decay_keys: Vec<String> = DECAY_KEYS.iter().map(|s| s.to_string()).collect();
    let (dc, case2) = case2_setup(protocol, overrides, &decay_keys, applied)?;
    let out = run_model(lumped, &dc)?;
    let (u0, r0) = (undershoot_mm(&out), rest_offset_mm(&out));
    let mut sens = Vec::new();
    let c_d = get_parameter(&dc, ParameterKind::DragCoefficient);
    let c = change_of(protocol, ParameterKind::DragCoefficient, c_d);
    let changed = run_model(
        lumped,
        &with_param(&dc, ParameterKind::DragCoefficient, c_d + c.2),
    )?;
    for (q, base, new) in [
        ("undershoot", u0, undershoot_mm(&changed)),
        ("rest offset", r0, rest_offset_mm(&changed)),
    ] {
        sens.push(signal_change(
            c.clone(),
            ParameterKind::DragCoefficient.keys(),
            c_d,
            q,
            "mm",
            base,
            new,
        ));
    }
    let f_c = dc.scenario.pto.friction.coulomb_force_n;
    let mut fc = dc.clone();
    fc.scenario.pto.friction.coulomb_force_n = f_c * (1.0 + CHANGE_FRACTION);
    let changed = run_model(lumped, &fc)?;
    for (q, base, new) in [
        ("undershoot", u0, undershoot_mm(&changed)),
        ("rest offset", r0, rest_offset_mm(&changed)),
    ] {
        sens.push(signal_change(
            (
                "shaft Coulomb friction F_c".into(),
                "N".into(),
                CHANGE_FRACTION * f_c,
            ),
            &["pto.friction.coulomb_force_n"],
            f_c,
            q,
            "mm",
            base,
            new,
        ));
    }
    experiments.push(Experiment {
        name: "heave free decay, PTO engaged".into(),
        identifies: vec![
            change_of(protocol, ParameterKind::DragCoefficient, c_d).0,
            "shaft Coulomb friction F_c".into(),
        ],
        scenario: case2.clone(),
        keys: vec![decay_keys],
        measure: "the buoy's displacement along the shaft (a draw-wire or laser sensor) \
                  after release from 0.1 m in still water, PTO engaged: the engaged \
                  flywheel makes the decay dead-beat (no second maximum, so no decrement \
                  per cycle), so the signals are the undershoot below equilibrium, which \
                  the drag C_d and the friction reduce, and the offset the buoy comes to \
                  rest at, which the shaft's Coulomb and break-away friction set"
            .into(),
        signals: vec![
            Signal {
                quantity: "undershoot".into(),
                unit: "mm".into(),
                value: u0,
                multibody: None,
            },
            Signal {
                quantity: "rest offset".into(),
                unit: "mm".into(),
                value: r0,
                multibody: None,
            },
        ],
        sensitivities: sens,
    });

    // Tilt test.
    let load = format!(
        "pto.load_coefficient={:?}",
        protocol.amplitude_load_n_m_s_rad
    );
    let tilt_keys = |deg: f64| vec![format!("frame.tilt_deg={deg:?}"), load.clone()];
    let (t0, _) = case2_setup(protocol, overrides, &tilt_keys(0.0), applied)?;
    let (t15, _) = case2_setup(protocol, overrides, &tilt_keys(15.0), applied)?;
    let power =
        |s: &Setup| -> Result<f64> { Ok(run_model(lumped, s)?.summary.mean_generated_power_w) };
    let (p0, p15) = (power(&t0)?, power(&t15)?);
    let mu = get_parameter(&t15, ParameterKind::GuideFriction);
    let c = change_of(protocol, ParameterKind::GuideFriction, mu);
    let p0c = power(&with_param(&t0, ParameterKind::GuideFriction, mu + c.2))?;
    let p15c = power(&with_param(&t15, ParameterKind::GuideFriction, mu + c.2))?;
    experiments.push(Experiment {
        name: "tilt test, wave case 2".into(),
        identifies: vec![c.0.clone()],
        scenario: case2.clone(),
        keys: vec![tilt_keys(0.0), tilt_keys(15.0)],
        measure: "the mean generated power P_g = T_u·θ̇ (brake torque and flywheel speed) \
                  over whole wave periods at β = 0 and 15°: the guide friction acts on the \
                  bushings' reactions, to which the tilt adds the weight's couple \
                  c·M·g·sin β, so P_g(15°) − P_g(0°) carries μ_g (besides the tilt's \
                  other paths, the same at any μ_g); the bushing reactions themselves, \
                  from strain gauges on the guide, give it directly"
            .into(),
        signals: vec![
            Signal {
                quantity: "mean generated power, β = 0°".into(),
                unit: "W".into(),
                value: p0,
                multibody: None,
            },
            Signal {
                quantity: "mean generated power, β = 15°".into(),
                unit: "W".into(),
                value: p15,
                multibody: None,
            },
            Signal {
                quantity: "P_g(15°) − P_g(0°)".into(),
                unit: "W".into(),
                value: p15 - p0,
                multibody: None,
            },
        ],
        sensitivities: vec![signal_change(
            c,
            ParameterKind::GuideFriction.keys(),
            mu,
            "P_g(15°) − P_g(0°)",
            "W",
            p15 - p0,
            p15c - p0c,
        )],
    });

    // Two-load efficiency.
    let mut signals = Vec::new();
    let mut sens = Vec::new();
    let mut keys = Vec::new();
    for r_u in [0.05, 0.2] {
        let k = vec![format!("pto.load_coefficient={r_u:?}")];
        let (s, _) = case2_setup(protocol, overrides, &k, applied)?;
        let out = run_model(lumped, &s)?;
        let eta = eta_pct(&out);
        let quantity = format!("η_pto = P_g/P_a at R_u = {r_u}");
        signals.push(Signal {
            quantity: quantity.clone(),
            unit: "%".into(),
            value: eta,
            multibody: None,
        });
        for kind in [ParameterKind::MeshEfficiency, ParameterKind::ClutchDrag] {
            let v = get_parameter(&s, kind);
            let c = change_of(protocol, kind, v);
            let changed = eta_pct(&run_model(lumped, &with_param(&s, kind, v + c.2))?);
            sens.push(signal_change(
                c,
                kind.keys(),
                v,
                &quantity,
                "%",
                eta,
                changed,
            ));
        }
        keys.push(k);
    }
    experiments.push(Experiment {
        name: "two-load efficiency, wave case 2".into(),
        identifies: vec![change_of(protocol, ParameterKind::MeshEfficiency, 0.0).0],
        scenario: case2,
        keys,
        measure: "generated power P_g = T_u·θ̇ and absorbed power P_a = −F_pto·l̇ (a load cell \
                  at the rack and the buoy's velocity) at two loads: with T_sd from the \
                  spin-down, the loss proportional to the transmitted power (1 − η) is what \
                  remains of P_a − P_g, and the two loads separate it from the losses that \
                  go with speed"
            .into(),
        signals,
        sensitivities: sens,
    });

    Ok(ExperimentPlan {
        rules: RULES.into(),
        experiments,
        spin_down_estimates: estimates,
        untested: vec![
            Untested {
                parameter: "bearing drag torque, apart from the clutch drag".into(),
                reason: "the spin-down sees 2·T_sd/k_g + T_b0 only; T_b0 is held at the \
                         protocol's fixed value. Measuring it alone needs the output shaft \
                         spun with the drive gears out of mesh (the bearings alone), which \
                         the rig's scenario cannot represent"
                    .into(),
            },
            Untested {
                parameter: "flywheel inertia".into(),
                reason: "not simulated here: a second spin-down with the brake's viscous \
                         load R_u on decays with the time constant I_fl/R_u, which gives \
                         I_fl once T_sd and T_b0 are known"
                    .into(),
            },
        ],
    })
}

impl ExperimentPlan {
    /// `experiments.md`.
    pub fn to_markdown(&self) -> String {
        let num = |x: f64| {
            if !x.is_finite() {
                "—".to_string()
            } else if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e4) {
                format!("{x:.3e}")
            } else {
                format!("{x:.4}")
            }
        };
        let mut m = String::from("# Identification tests\n\n");
        m.push_str(&format!(
            "Each test simulated by the twin (lumped model) at the values in use; {RULES}.\n"
        ));
        for e in &self.experiments {
            m.push_str(&format!(
                "\n## {}\n\nIdentifies: {}.\n\n",
                e.name,
                e.identifies.join(", ")
            ));
            m.push_str(&format!("Scenario: `{}`", e.scenario));
            for k in &e.keys {
                let sets: Vec<String> = k.iter().map(|s| format!("--set {s}")).collect();
                m.push_str(&format!("; run: `{}`", sets.join(" ")));
            }
            m.push_str(&format!(".\n\nMeasure: {}.\n\n", e.measure));
            m.push_str("| signal | lumped | multibody |\n|---|---|---|\n");
            for s in &e.signals {
                m.push_str(&format!(
                    "| {} | {} {} | {} |\n",
                    s.quantity,
                    num(s.value),
                    s.unit,
                    s.multibody
                        .map_or("—".to_string(), |v| format!("{} {}", num(v), s.unit))
                ));
            }
            m.push_str(
                "\n| parameter | value | change | signal | signal change | resolution needed |\n\
                 |---|---|---|---|---|---|\n",
            );
            for c in &e.sensitivities {
                m.push_str(&format!(
                    "| {} | {} {} | {:+} {} | {} | {} {} | {} {} |\n",
                    c.parameter,
                    num(c.value),
                    c.unit,
                    num(c.change),
                    c.unit,
                    c.quantity,
                    num(c.signal_change),
                    c.signal_unit,
                    num(c.resolution),
                    c.signal_unit
                ));
            }
        }
        m.push_str(
            "\n## Clutch drag from the simulated spin-down\n\n\
             | model | T_sd true | T_sd recovered | error | deceleration | law at start | samples |\n\
             |---|---|---|---|---|---|---|\n",
        );
        for r in &self.spin_down_estimates {
            let (rec, dec, n) = r.fit.map_or((f64::NAN, f64::NAN, 0), |f| {
                (f.clutch_drag_n_m, f.deceleration_rad_s2, f.samples)
            });
            m.push_str(&format!(
                "| {} | {} N·m | {} N·m | {} | {} rad/s² | {} rad/s² | {} |\n",
                r.model,
                num(r.true_clutch_drag_n_m),
                num(rec),
                r.relative_error
                    .map_or("—".to_string(), |e| format!("{:+.2} %", 100.0 * e)),
                num(dec),
                num(r.law_deceleration_rad_s2),
                n
            ));
        }
        m.push_str("\n## Not covered\n\n");
        for u in &self.untested {
            m.push_str(&format!("- **{}**: {}.\n", u.parameter, u.reason));
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn recovered(t_sd: f64) -> SpinDownRun {
        let overrides = vec![format!("pto.losses.clutch_drag_torque_n_m={t_sd}")];
        let setup = spin_down_setup(&overrides, &Applied::default()).unwrap();
        assert_eq!(setup.scenario.pto.losses.bearing_drag_torque_n_m, 0.01);
        spin_down(ModelKind::Lumped, &setup).unwrap()
    }

    #[test]
    fn the_simulated_spin_down_recovers_the_clutch_drag() {
        for t_sd in [0.03, 0.01] {
            let r = recovered(t_sd);
            let fit = r.fit.unwrap();
            assert!(
                (fit.clutch_drag_n_m - t_sd).abs() <= 0.05 * t_sd,
                "T_sd {t_sd}: recovered {}",
                fit.clutch_drag_n_m
            );
            // (2·T_sd/4 + 0.01)/0.175 rad/s², the law of `MechanismLosses`.
            let law = (2.0 * t_sd / 4.0 + 0.01) / 0.175;
            assert!((r.law_deceleration_rad_s2 - law).abs() < 1e-12);
            assert!(
                (fit.deceleration_rad_s2 - law).abs() < 0.02 * law,
                "{fit:?}"
            );
            assert!((r.speed_lost_rad_s - law * 60.0).abs() < 0.02 * law * 60.0);
        }
    }

    #[test]
    fn the_estimator_inverts_the_law_with_viscous_drag() {
        let known = KnownShaft {
            inertia_kg_m2: 0.2,
            gear_ratio: 4.0,
            bearing_drag_n_m: 0.01,
            bearing_viscous_n_m_s_rad: 0.002,
        };
        // θ̇ = (θ̇0 + a/k)·e^(−k t) − a/k, k = c_b/I, a = A/I, A = 2·0.02/4 + 0.01.
        let (k, a) = (0.002 / 0.2, (0.01 + 0.01) / 0.2);
        let samples: Vec<Sample> = (0..600)
            .map(|i| {
                let t = 0.1 * f64::from(i);
                Sample {
                    time_s: t,
                    flywheel_speed_rad_s: (20.0 + a / k) * (-k * t).exp() - a / k,
                    ..Sample::default()
                }
            })
            .collect();
        let fit = fit_clutch_drag(&samples, &known).unwrap();
        assert!((fit.clutch_drag_n_m - 0.02).abs() < 1e-5, "{fit:?}");
    }

    #[test]
    fn the_shipped_spin_down_is_case_2_with_the_brake_off() {
        let sd = Scenario::load(Path::new(SPIN_DOWN_SCENARIO), &[]).unwrap();
        let mut sets: Vec<String> = SPIN_DOWN_KEYS.iter().map(|s| s.to_string()).collect();
        sets.push("pto.initial_flywheel_speed_rad_s=20".into());
        let c2 = Scenario::load(
            &super::super::default_scenario_dir().join("ch3-case2.toml"),
            &sets,
        )
        .unwrap();
        assert_eq!(sd.pto, c2.pto);
        assert_eq!(sd.buoy.mass_kg, c2.buoy.mass_kg);
        assert_eq!(sd.buoy.radius_m, c2.buoy.radius_m);
        assert_eq!(sd.buoy.drag_coefficient, c2.buoy.drag_coefficient);
        assert_eq!(sd.buoy.initial_position_m, 0.0);
        assert_eq!(sd.water, c2.water);
        assert_eq!(sd.frame.tilt_deg, c2.frame.tilt_deg);
        assert_eq!(sd.wave, crate::scenario::Wave::Still);
    }

    #[test]
    fn a_spin_down_without_speed_names_the_key() {
        for set in [
            "pto.initial_flywheel_speed_rad_s=0",
            "pto.initial_flywheel_speed_rad_s=-3",
        ] {
            let e = spin_down_setup(&[set.into()], &Applied::default()).unwrap_err();
            assert!(
                e.to_string().contains("pto.initial_flywheel_speed_rad_s"),
                "{e}"
            );
            assert!(e.is_bad_input());
        }
    }
}
