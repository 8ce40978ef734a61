//! The validation report: the records of the runs and of the mass test's wave, the
//! traces behind the plots, and the report as `validation.json`.

use serde::Serialize;
use serde_json::Value;

use crate::run::{RunOutput, Sample, Setup};

use super::protocol::regular;
use super::{pct, Calibration, Observation, Result, Sensitivity, ValidationError};

/// One run of the protocol, as reported.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunRecord {
    /// `load` (wave cases) or `mass`.
    pub test: String,
    /// Case name.
    pub case: String,
    /// Buoy mass, kg.
    pub mass_kg: f64,
    /// Wave height, m.
    pub height_m: f64,
    /// Wave frequency, rad/s.
    pub frequency_rad_s: f64,
    /// R_u, N·m·s/rad.
    pub load_n_m_s_rad: f64,
    /// Buoy amplitude, m.
    pub buoy_amplitude_m: f64,
    /// Buoy ÷ wave amplitude, %.
    pub amplitude_ratio_pct: f64,
    /// Energy of a record: mean generated power × record length, J.
    pub record_energy_j: f64,
    /// Mean generated power, W.
    pub mean_generated_power_w: f64,
    /// Mean absorbed power, W.
    pub mean_absorbed_power_w: f64,
    /// P_c, W.
    pub available_power_w: f64,
    /// P_g / P_a, %.
    pub pto_efficiency_pct: Option<f64>,
    /// P_a / P_c, %.
    pub capture_width_ratio_pct: Option<f64>,
}

/// A plotted record: the last [`Protocol::record_s`](super::Protocol::record_s) of a run, time from 0.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    /// Legend, e.g. "R_u = 0.1".
    pub label: String,
    /// Time from the start of the record, s.
    pub time_s: Vec<f64>,
    /// Wave elevation at the buoy, m.
    pub wave_elevation_m: Vec<f64>,
    /// Buoy displacement along the shaft, m.
    pub displacement_m: Vec<f64>,
    /// Generated energy since the start of the record, J.
    pub generated_energy_j: Vec<f64>,
}

impl Trace {
    /// The last `record_s` of `samples`, time and generated energy counted from the
    /// start of that record.
    pub(super) fn from_samples(label: String, samples: &[Sample], record_s: f64) -> Self {
        let end = samples.last().map_or(0.0, |s| s.time_s);
        let start = (end - record_s).max(0.0);
        let rec: Vec<&Sample> = samples
            .iter()
            .filter(|s| s.time_s >= start - 1e-9)
            .collect();
        let t0 = rec.first().map_or(0.0, |s| s.time_s);
        let e0 = rec.first().map_or(0.0, |s| s.generated_energy_j);
        Trace {
            label,
            time_s: rec.iter().map(|s| s.time_s - t0).collect(),
            wave_elevation_m: rec.iter().map(|s| s.wave_elevation_m).collect(),
            displacement_m: rec.iter().map(|s| s.buoy_position_m).collect(),
            generated_energy_j: rec.iter().map(|s| s.generated_energy_j - e0).collect(),
        }
    }
}

/// The traces of one panel (one wave case, or the mass test).
#[derive(Debug, Clone, PartialEq)]
pub struct TraceGroup {
    /// Panel title.
    pub title: String,
    /// Its traces.
    pub traces: Vec<Trace>,
}

/// ½·P_c at one wave height (the mass test's height check).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HeightCheck {
    /// Wave height, m.
    pub height_m: f64,
    /// ½·P_c = ½ · ρ g H²/8 · c_g · 2a, W.
    pub half_available_power_w: f64,
}

/// The mass test's wave and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MassTestRecord {
    /// The height used, m.
    pub height_m: f64,
    /// The frequency (case 2), rad/s.
    pub frequency_rad_s: f64,
    /// The load, N·m·s/rad.
    pub load_n_m_s_rad: f64,
    /// ½·P_c at candidate heights.
    pub height_check: Vec<HeightCheck>,
    /// The height that gives the study's ½·P_c exactly, m.
    pub height_for_measured_half_available_m: f64,
    /// The height that gives P_c = P_a / η_a (31.1 W / 41.6 %), m.
    pub height_for_measured_capture_width_m: f64,
    /// Why this height.
    pub reason: String,
}

/// The validation report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// C_d of every run.
    pub drag_coefficient: f64,
    /// Observations of MODEL.md §5.
    pub observations: Vec<Observation>,
    /// The model.
    pub model: String,
    /// The calibration.
    pub calibration: Calibration,
    /// The mass test's wave.
    pub mass_test: MassTestRecord,
    /// Every run of the protocol.
    pub runs: Vec<RunRecord>,
    /// Record length of energies and plots, s.
    pub record_s: f64,
    /// Tolerances and their reasons.
    pub tolerance_basis: Vec<[String; 2]>,
    /// Diagnostic runs behind the explanations of the disagreements.
    pub sensitivity: Vec<Sensitivity>,
    /// Displacement/energy records per wave case, at the loads tried (for plots).
    #[serde(skip)]
    pub case_traces: Vec<TraceGroup>,
    /// Records of the mass test (for plots).
    #[serde(skip)]
    pub mass_traces: TraceGroup,
}

impl Report {
    /// `validation.json`: `{"drag_coefficient", "observations": [{"name", "measured",
    /// "twin", "tolerance", "pass", …}], …}`.
    pub fn to_json(&self) -> Value {
        serde_json::to_value(self).unwrap_or(Value::Null)
    }

    /// Number of observations that pass.
    pub fn passed(&self) -> usize {
        self.observations.iter().filter(|o| o.pass).count()
    }
}

/// The amplitude ratio (fraction) of run `run`.
pub(super) fn amplitude_ratio(out: &RunOutput, run: &str) -> Result<f64> {
    out.summary
        .amplitude_ratio
        .ok_or_else(|| ValidationError::MissingFigure {
            run: run.to_string(),
            figure: "amplitude ratio".into(),
        })
}

/// The record of a run of test `test` (`load` or `mass`) in case `case`.
pub(super) fn record_of(
    test: &str,
    case: &str,
    setup: &Setup,
    out: &RunOutput,
    record_s: f64,
) -> Result<RunRecord> {
    let scn = &setup.scenario;
    let (height_m, frequency_rad_s) = regular(scn)?;
    let s = &out.summary;
    Ok(RunRecord {
        test: test.into(),
        case: case.into(),
        mass_kg: scn.buoy.mass_kg,
        height_m,
        frequency_rad_s,
        load_n_m_s_rad: scn.pto.load_coefficient,
        buoy_amplitude_m: s.buoy_amplitude_m,
        amplitude_ratio_pct: pct(amplitude_ratio(out, case)?),
        record_energy_j: s.mean_generated_power_w * record_s,
        mean_generated_power_w: s.mean_generated_power_w,
        mean_absorbed_power_w: s.mean_absorbed_power_w,
        available_power_w: s.available_power_w,
        pto_efficiency_pct: s.pto_efficiency.map(pct),
        capture_width_ratio_pct: s.capture_width_ratio.map(pct),
    })
}
