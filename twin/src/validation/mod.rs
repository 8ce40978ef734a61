//! Validation against the tank tests of the source study (MODEL.md §5): the test
//! protocol, the observations with their tolerances, the calibration of the drag
//! coefficient and the mechanism's losses within admissible bounds, and one report with
//! every model asked for side by side.
//!
//! The protocol (the thesis scenarios, [`Protocol::thesis`]):
//! - **Wave cases.** The chapter-3 files `ch3-case1..3.toml` (M1 = 78 kg, I_fl =
//!   0.0175 kg·m²), each run at the union of the loads R_u tried in any case, so that
//!   "case 2 gives the most energy at every R_u" compares the three waves at the same
//!   load. The amplitude ratios are taken at R_u = 0.1 N·m·s/rad, the one load tried in
//!   all three cases (and the load of the scenario files).
//! - **Mass test.** Case 2's frequency, R_u = 0.15 N·m·s/rad, M = 78 / 178 / 278 kg, at
//!   H = 0.150 m: the study's ½·P_c = 37.5 W is what H ≈ 0.151 m gives with ρ = 1000 kg/m³
//!   (0.170 m would give 47.5 W), and 0.150 m is the measured case-2 height of the
//!   chapter-5 re-run of the same rig — a recorded height, not one fitted to the 37.5 W.
//! - **Energy** of a test is that of the study's records: the mean generated power over
//!   the steady-state window (whole wave periods) × 10 s.
//! - **Tilt trend.** Cases 2 and 3 (M1, R_u = 0.1) at β = 0, 5, 10, 15°: two
//!   observations (the tank's case-2 energy fell at every step, case 3's rose), and two
//!   one-sided χ² terms on the relative change of energy from 0 to 15° (zero on the
//!   tank's side, (change)/1 % on the wrong one).
//!
//! Calibration (`calibrate = true`, `fit`): χ² = Σ ((twin − measured)/tolerance)² over
//! the three M1 amplitude ratios, the M3 generated and absorbed power, PTO efficiency
//! and capture width ratio, and the two tilt terms, each tolerance one standard
//! uncertainty; minimised with the
//! lumped model over C_d, the mesh efficiency, the guide friction coefficient and the
//! clutch drag torque within the bounds of [`Protocol::parameters`] (a start grid and a
//! projected compass search, [`optimise`]), once per flywheel hypothesis; a profile and
//! an interval (Δχ² ≤ 1) per parameter; per observation the closest any admissible
//! point came. Every model then runs the protocol at the favoured fit. Without it the
//! scenario files' values are used as they are.
//!
//! Identifiability (`identify`, `validation.json` → `identifiability`, a section of
//! `validation.md`): at the values in use (the fit with `calibrate`, else the scenario
//! values), the sensitivity S_ij = ∂twin_i/∂p_j of every χ² term to every fitted
//! parameter by finite differences (step 2 % of the bound range, central, one-sided
//! inward within a step of a bound), normalised to J_ij = S_ij·range_j/tolerance_i; the
//! Fisher matrix F = JᵀJ in range-scaled units, its eigenvalues and condition number;
//! eigenvalues below 1e-12 × the largest are unidentified directions, reported with
//! their eigenvectors and left out of the pseudo-inverse that gives the correlations and
//! each parameter's 1σ half-width σ_j; a parameter is "identified" when 2σ_j ≤ 20 % of
//! its range, "weakly identified" when 2σ_j ≤ its range, "not identified" beyond or
//! when it lies in an unidentified direction. It works on whatever terms
//! [`ChiSquareObjective::terms`] returns.
//!
//! Identification tests (`experiments`, `wec validate --experiments` →
//! `experiments.json`, `experiments.md`): the standard tests that would pin down each
//! parameter, each simulated at the values in use — a flywheel spin-down with the brake
//! off (`scenarios/experiments/spin-down.toml`, `pto.initial_flywheel_speed_rad_s`:
//! clutch drag and bearing drag), a heave free decay with the PTO engaged (C_d and the
//! shaft's Coulomb friction, from the undershoot and the rest offset), a tilt test at 0
//! and 15° in wave case 2 (guide friction) and a two-load efficiency test (mesh
//! efficiency) — with the expected signal, its change for a change of the parameter
//! of 10 % of its range (or value), and the sensor resolution needed (half that change);
//! and the clutch drag recovered by least squares on the deceleration law from the simulated
//! spin-down record, against the true value.
//!
//! Observation convention (`validation.json`): a numeric observation has numbers for
//! `measured`, `twin` and `tolerance` (absolute, in `unit`; ratios and efficiencies in %,
//! powers in W, loads in N·m·s/rad) and passes when |twin − measured| ≤ tolerance; a
//! qualitative one has short strings (or booleans) for `measured` and `twin`, a string
//! criterion for `tolerance`, and passes when they are equal.
//!
//! Parts: `protocol` (the test protocol, tolerances and parameter bounds), `optimise`
//! (bounded minimisation and profiles), `fit` (χ² and the calibration), `identify`
//! (sensitivities, Fisher matrix, verdicts), `experiments` (the identification tests'
//! plan and the spin-down estimator), `calibration`
//! (the runs of the protocol), `trend` (tilt trend, loss breakdown), `observations` (the
//! checks of MODEL.md §5), `report` (records, `validation.json`, `calibrated.toml`),
//! `markdown` (`validation.md`); [`validate`] runs them in turn.

mod calibration;
mod error;
pub mod experiments;
mod fit;
pub mod identify;
mod markdown;
mod observations;
pub mod optimise;
mod protocol;
mod report;
mod trend;

use crate::model::{ModelKind, NoHooks};
use crate::run::{self, RunError, RunOutput, Setup};
use crate::scenario::Scenario;

pub use calibration::{Sensitivity, CHAPTER5_FLYWHEEL_KG_M2};
pub use error::{Result, ValidationError};
pub use fit::{
    chi_square, Applied, Calibration, ChiSquareObjective, ChiSquareTerm, Hypothesis, Profile, Reach,
};
pub use identify::Identifiability;
pub use observations::{within_tolerance, Observation};
pub use protocol::{
    default_scenario_dir, FixedParameter, MassTest, ParameterKind, ParameterSpec, Protocol,
    Tolerances, WaveCase, TOLERANCE_BASIS,
};
pub use report::{
    value_text, HeightCheck, MassTestRecord, ModelReport, ParameterRecord, Report, RunRecord,
    Trace, TraceGroup,
};
pub use trend::{loss_breakdown, LossBreakdown, LossItem, TiltPoint};

use fit::Calibrated;
use observations::Evidence;

/// Runs a prepared setup with `model` (the one driver, no hooks, no observer).
fn run_model(model: ModelKind, setup: &Setup) -> std::result::Result<RunOutput, RunError> {
    run::run_setup(model, setup, &mut NoHooks, &mut run::NoObserver)
}

/// A fraction in percent.
fn pct(x: f64) -> f64 {
    100.0 * x
}

/// Runs the whole protocol with each of `models` (at least one), the overrides applied
/// to every scenario. With `calibrate`, the parameters are first fitted with the lumped
/// model (see the module documentation) and every run uses the fit; without, the
/// scenario files' values (with the overrides) are used as they are.
pub fn validate(
    protocol: &Protocol,
    models: &[ModelKind],
    overrides: &[String],
    calibrate: bool,
) -> Result<Report> {
    let given = protocol::check_overrides(overrides)?;
    let files_c_d = match protocol.cases.first() {
        Some(c) => Scenario::load(&c.scenario, &[])?.buoy.drag_coefficient,
        None => f64::NAN,
    };
    let objective = ChiSquareObjective::new(protocol, ModelKind::Lumped, overrides)?;
    let Calibrated { record, applied } = if calibrate {
        fit::calibrate(protocol, &objective, &given, files_c_d)?
    } else {
        fit::uncalibrated(&objective, files_c_d)?
    };
    let mut parts = Vec::with_capacity(models.len());
    for &model in models {
        parts.push(model_report(
            protocol,
            model,
            overrides,
            &objective.cases,
            &applied,
        )?);
    }
    let mass_test = calibration::mass_test_record(
        protocol,
        &objective.cases,
        protocol::regular(&objective.heaviest.scenario)?,
    )?;
    let reference = applied.apply(&objective.heaviest);
    let identifiability = identifiability_at(protocol, &objective, &applied)?;
    Ok(Report {
        identifiability,
        applied,
        drag_coefficient: reference.scenario.buoy.drag_coefficient,
        parameters: parameter_records(protocol, &reference, &record),
        calibration: record,
        mass_test,
        record_s: protocol.record_s,
        tolerance_basis: TOLERANCE_BASIS
            .iter()
            .map(|(k, v)| [k.to_string(), v.to_string()])
            .collect(),
        models: parts,
    })
}

/// The identifiability of the calibration ([`identify`]) at the values `applied` (the
/// first wave case's values where `applied` gives none).
fn identifiability_at(
    protocol: &Protocol,
    objective: &ChiSquareObjective,
    applied: &Applied,
) -> Result<Identifiability> {
    let base = objective
        .cases
        .first()
        .ok_or_else(|| ValidationError::MissingFigure {
            run: "identifiability".into(),
            figure: "wave case".into(),
        })?;
    let reference = applied.apply(base);
    let values: Vec<f64> = protocol
        .parameters
        .iter()
        .map(|p| fit::get_parameter(&reference, p.kind))
        .collect();
    identify::identify(&protocol.parameters, &values, |x| {
        let mut at = applied.clone();
        at.0.extend(protocol.parameters.iter().zip(x).map(|(p, &v)| (p.kind, v)));
        objective.terms(&at)
    })
}

/// The protocol through one model with the values `applied`.
fn model_report(
    protocol: &Protocol,
    model: ModelKind,
    overrides: &[String],
    setups: &[Setup],
    applied: &Applied,
) -> Result<ModelReport> {
    let sweep = calibration::load_sweep(protocol, model, setups, applied)?;
    let mass_case = calibration::mass_case(protocol)?;
    let mass = calibration::mass_runs(protocol, model, overrides, applied, mass_case)?;
    let c_d = mass
        .heaviest
        .as_ref()
        .map_or(f64::NAN, |s| s.scenario.buoy.drag_coefficient);
    let sensitivity =
        calibration::sensitivity_runs(model, &mass, c_d, mass_case, protocol.record_s)?;
    let mut without_drag_pct = Vec::with_capacity(setups.len());
    for s in setups {
        let s0 = calibration::with_drag(&applied.apply(s), 0.0);
        let out = run_model(model, &s0)?;
        without_drag_pct.push(pct(report::amplitude_ratio(
            &out,
            &protocol::source_name(&s.scenario),
        )?));
    }
    let applied_setups: Vec<Setup> = setups.iter().map(|s| applied.apply(s)).collect();
    let tilt_trend = trend::tilt_trend(protocol, model, overrides, applied)?;
    let observations = observations::observations(&Evidence {
        protocol,
        setups: &applied_setups,
        without_drag_pct: &without_drag_pct,
        c_d,
        sweep: &sweep,
        mass_case,
        mass: &mass,
        sensitivity: &sensitivity,
        tilt: &tilt_trend,
    })?;
    let loss_breakdown = match (&mass.heaviest_summary, mass.records.last()) {
        (Some(s), Some((name, r))) => Some(trend::loss_breakdown(
            &format!("{name} = {} kg, {}", r.mass_kg, mass_case.name),
            s,
        )),
        _ => None,
    };
    let mut runs = sweep.runs;
    runs.extend(mass.records.into_iter().map(|(_, r)| r));
    Ok(ModelReport {
        model: model.name().into(),
        observations,
        runs,
        sensitivity,
        tilt_trend,
        loss_breakdown,
        case_traces: sweep.traces,
        mass_traces: mass.traces,
    })
}

/// The parameters as reported: the fitted ones with bounds and intervals, then the
/// fixed ones; values read from `reference` (a setup with the values in use).
fn parameter_records(
    protocol: &Protocol,
    reference: &Setup,
    calibration: &Calibration,
) -> Vec<ParameterRecord> {
    let keys = |k: ParameterKind| k.keys().iter().map(|s| s.to_string()).collect();
    let mut out: Vec<ParameterRecord> = protocol
        .parameters
        .iter()
        .enumerate()
        .map(|(i, p)| ParameterRecord {
            name: p.name.clone(),
            keys: keys(p.kind),
            value: fit::get_parameter(reference, p.kind),
            unit: p.unit.clone(),
            bounds: p.bounds,
            interval: calibration.profiles.get(i).and_then(|q| q.interval),
            status: if calibration.fitted {
                "fitted"
            } else {
                "scenario"
            }
            .into(),
            reason: p.reason.clone(),
        })
        .collect();
    for f in &protocol.fixed {
        let value = fit::get_parameter(reference, f.kind);
        out.push(ParameterRecord {
            name: f.name.clone(),
            keys: keys(f.kind),
            value,
            unit: f.unit.clone(),
            bounds: [f.value, f.value],
            interval: None,
            status: if calibration.fitted {
                "fixed"
            } else {
                "scenario"
            }
            .into(),
            reason: f.reason.clone(),
        });
    }
    let (lo, hi) = protocol
        .flywheel_hypotheses
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (_, v)| {
            (a.min(*v), b.max(*v))
        });
    out.push(ParameterRecord {
        name: "flywheel inertia of the chapter-3 tests".into(),
        keys: keys(ParameterKind::FlywheelInertia),
        value: fit::get_parameter(reference, ParameterKind::FlywheelInertia),
        unit: "kg·m²".into(),
        bounds: [lo, hi],
        interval: None,
        status: if calibration.fitted {
            "hypothesis"
        } else {
            "scenario"
        }
        .into(),
        reason: "one of the study's two values (chapter 3, chapter 5 for the same rig); the                  calibration compares the two"
            .into(),
    });
    out
}
