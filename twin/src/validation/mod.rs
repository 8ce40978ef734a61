//! Validation against the tank tests of the source study (MODEL.md §5): the test
//! protocol, the observations with their tolerances, and the calibration of the one free
//! parameter, the Morison drag coefficient C_d, on the three M1 amplitude ratios.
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
//!
//! Calibration: C_d minimises S(C_d) = Σ_cases (ratio_twin − ratio_measured)² over
//! [0, 5] (a coarse scan, then golden-section search in the best bracket). Nothing else
//! is fitted to the observations.
//!
//! Observation convention (`validation.json`): a numeric observation has numbers for
//! `measured`, `twin` and `tolerance` (absolute, in `unit`; ratios and efficiencies in %,
//! powers in W, loads in N·m·s/rad) and passes when |twin − measured| ≤ tolerance; a
//! qualitative one has short strings (or booleans) for `measured` and `twin`, a string
//! criterion for `tolerance`, and passes when they are equal.

//!
//! Parts: `protocol` (the test protocol and its tolerances), `calibration` (the C_d fit
//! and the runs of the protocol), `observations` (the checks of MODEL.md §5), `report`
//! (the records, `validation.json` and `validation.md`); [`validate`] runs them in turn.

mod calibration;
mod error;
mod observations;
mod protocol;
mod report;

use crate::model::{ModelKind, NoHooks};
use crate::run::{self, RunError, RunOutput, Setup};

pub use calibration::{
    AmplitudeObjective, Calibration, CalibrationCase, DragArea, Fit, ScanPoint, Sensitivity,
    CHAPTER5_FLYWHEEL_KG_M2, DRAG_AREA_DEFINITION, DRAG_RANGE_REASON,
};
pub use error::{Result, ValidationError};
pub use observations::Observation;
pub use protocol::{
    default_scenario_dir, MassTest, Protocol, Tolerances, WaveCase, TOLERANCE_BASIS,
};
pub use report::{value_text, HeightCheck, MassTestRecord, Report, RunRecord, Trace, TraceGroup};

use calibration::Calibrated;
use observations::Evidence;

/// Runs a prepared setup with `model` (the one driver, no hooks, no observer).
fn run_model(model: ModelKind, setup: &Setup) -> std::result::Result<RunOutput, RunError> {
    run::run_setup(model, setup, &mut NoHooks, &mut run::NoObserver)
}

/// A fraction in percent.
fn pct(x: f64) -> f64 {
    100.0 * x
}

/// Runs the whole protocol with `model`, the overrides applied to every scenario.
/// C_d is fitted unless the overrides give `buoy.drag_coefficient`.
pub fn validate(protocol: &Protocol, model: ModelKind, overrides: &[String]) -> Result<Report> {
    let calibrated = Calibrated::new(protocol, model, overrides)?;
    let c_d = calibrated.drag_coefficient();
    let setups = &calibrated.objective.setups;
    let sweep = calibration::load_sweep(protocol, model, setups, c_d)?;
    let mass_case = calibration::mass_case(protocol)?;
    let mass = calibration::mass_runs(protocol, model, overrides, c_d, mass_case)?;
    let sensitivity =
        calibration::sensitivity_runs(model, &mass, c_d, mass_case, protocol.record_s)?;
    let observations = observations::observations(&Evidence {
        protocol,
        setups,
        without_drag: &calibrated.without_drag,
        c_d,
        sweep: &sweep,
        mass_case,
        mass: &mass,
        sensitivity: &sensitivity,
    })?;
    let mass_test = calibration::mass_test_record(protocol, setups, &mass)?;
    let calibration = calibrated.into_record(protocol, &sweep.ratio);
    let mut runs = sweep.runs;
    runs.extend(mass.records.into_iter().map(|(_, r)| r));
    Ok(Report {
        drag_coefficient: c_d,
        observations,
        model: model.name().into(),
        calibration,
        mass_test,
        runs,
        record_s: protocol.record_s,
        tolerance_basis: TOLERANCE_BASIS
            .iter()
            .map(|(k, v)| [k.to_string(), v.to_string()])
            .collect(),
        sensitivity,
        case_traces: sweep.traces,
        mass_traces: mass.traces,
    })
}
