//! The validation report: the records of the runs and of the mass test's wave, the
//! traces behind the plots, one part per model, and the report as `validation.json`
//! and `calibrated.toml` (`validation.md` is written by `markdown`).

use serde::Serialize;
use serde_json::Value;

use crate::run::{RunOutput, Sample, Setup};

use super::fit::{Applied, Calibration};
use super::identify::Identifiability;
use super::protocol::regular;
use super::trend::{LossBreakdown, TiltPoint};
use super::{pct, Observation, Result, Sensitivity, ValidationError};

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

/// A parameter of the calibration as reported: its value in every run, its bounds and,
/// after `--calibrate`, its interval.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterRecord {
    /// Its name.
    pub name: String,
    /// The scenario keys it sets.
    pub keys: Vec<String>,
    /// The value every chapter-3 run used.
    pub value: f64,
    /// Its unit (empty when dimensionless).
    pub unit: String,
    /// The admissible bounds (a fixed parameter's are its value).
    pub bounds: [f64; 2],
    /// Values with profile χ² ≤ χ²_min + 1 (`null` without `--calibrate` or when fixed).
    pub interval: Option<[f64; 2]>,
    /// `fitted`, `fixed` (held by the calibration) or `scenario` (the files' value).
    pub status: String,
    /// Why the bounds (or the fixed value).
    pub reason: String,
}

impl ParameterRecord {
    /// Whether the value lies within its bounds.
    pub fn within_bounds(&self) -> bool {
        let [lo, hi] = self.bounds;
        self.value >= lo - 1e-12 && self.value <= hi + 1e-12
    }
}

/// One model's part of the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelReport {
    /// The model.
    pub model: String,
    /// Observations of MODEL.md §5.
    pub observations: Vec<Observation>,
    /// Every run of the protocol.
    pub runs: Vec<RunRecord>,
    /// Diagnostic runs behind the explanations of the disagreements.
    pub sensitivity: Vec<Sensitivity>,
    /// Mean generated power against frame tilt.
    pub tilt_trend: Vec<TiltPoint>,
    /// Where the excitation work of the mass test's heaviest buoy goes.
    pub loss_breakdown: Option<LossBreakdown>,
    /// Displacement/energy records per wave case, at the loads tried (for plots).
    #[serde(skip)]
    pub case_traces: Vec<TraceGroup>,
    /// Records of the mass test (for plots).
    #[serde(skip)]
    pub mass_traces: TraceGroup,
}

impl ModelReport {
    /// Number of observations that pass.
    pub fn passed(&self) -> usize {
        self.observations.iter().filter(|o| o.pass).count()
    }
}

/// The validation report: the protocol run through one or more models with the same
/// parameter values.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// C_d of every run.
    pub drag_coefficient: f64,
    /// The calibration (or, without `--calibrate`, χ² at the scenario files' values).
    pub calibration: Calibration,
    /// The parameters with their values, bounds and intervals.
    pub parameters: Vec<ParameterRecord>,
    /// The mass test's wave.
    pub mass_test: MassTestRecord,
    /// Record length of energies and plots, s.
    pub record_s: f64,
    /// Tolerances and their reasons.
    pub tolerance_basis: Vec<[String; 2]>,
    /// One part per model, in the order asked for (at least one).
    pub models: Vec<ModelReport>,
    /// What the χ² terms can tell apart at the values in use.
    pub identifiability: Identifiability,
    /// The values every chapter-3 run used (none: the scenario files').
    pub applied: Applied,
}

/// A value as JSON (null when it cannot be one).
fn to_value<T: Serialize>(x: &T) -> Value {
    serde_json::to_value(x).unwrap_or(Value::Null)
}

impl Report {
    /// The first model's part.
    pub fn first(&self) -> Option<&ModelReport> {
        self.models.first()
    }

    /// The part of model `name`.
    pub fn model(&self, name: &str) -> Option<&ModelReport> {
        self.models.iter().find(|m| m.model == name)
    }

    /// `validation.json`: `{"drag_coefficient", "observations": [{"name", "measured",
    /// "twin", "tolerance", "pass", …}] (the first model's), "model", "calibration",
    /// "mass_test", "runs", "record_s", "tolerance_basis", "sensitivity", "parameters",
    /// "models": {"lumped": {"observations", …}, …}, "tilt_trend": {model: […]},
    /// "loss_breakdown": {model: {…}}, "identifiability": {"parameters",
    /// "sensitivities", "fisher", "eigenvalues", "eigenvectors", "condition_number",
    /// "rank", "unidentified_directions", "correlation", "verdicts", "rule"}}`.
    pub fn to_json(&self) -> Value {
        let first = self.first();
        let mut models = serde_json::Map::new();
        let mut tilt = serde_json::Map::new();
        let mut losses = serde_json::Map::new();
        for m in &self.models {
            models.insert(m.model.clone(), to_value(m));
            tilt.insert(m.model.clone(), to_value(&m.tilt_trend));
            losses.insert(m.model.clone(), to_value(&m.loss_breakdown));
        }
        serde_json::json!({
            "drag_coefficient": self.drag_coefficient,
            "observations": to_value(&first.map(|m| &m.observations)),
            "model": first.map(|m| m.model.clone()),
            "calibration": to_value(&self.calibration),
            "mass_test": to_value(&self.mass_test),
            "runs": to_value(&first.map(|m| &m.runs)),
            "record_s": self.record_s,
            "tolerance_basis": to_value(&self.tolerance_basis),
            "sensitivity": to_value(&first.map(|m| &m.sensitivity)),
            "parameters": to_value(&self.parameters),
            "models": models,
            "tilt_trend": tilt,
            "loss_breakdown": losses,
            "identifiability": to_value(&self.identifiability),
        })
    }

    /// Number of the first model's observations that pass.
    pub fn passed(&self) -> usize {
        self.first().map_or(0, ModelReport::passed)
    }

    /// `calibrated.toml` after `--calibrate`: the fitted and fixed values as `--set`
    /// lines and as a TOML fragment for the thesis scenarios (None without a fit).
    pub fn calibrated_toml(&self) -> Option<String> {
        let c = &self.calibration;
        if !c.fitted {
            return None;
        }
        let favoured = c
            .hypotheses
            .iter()
            .find(|h| Some(&h.name) == c.favoured.as_ref());
        let mut sets = Vec::new();
        for p in &self.parameters {
            for k in &p.keys {
                sets.push((k.clone(), p.value));
            }
        }
        let mut t = String::from(
            "# Calibrated by `wec validate --calibrate` on every quantitative tank observation\n",
        );
        t.push_str(&format!(
            "# (MODEL.md §5), lumped model, chi2 = {:.3}",
            c.chi_square
        ));
        if let Some(h) = favoured {
            t.push_str(&format!(
                ", flywheel hypothesis {} (I_fl = {} kg·m²)",
                h.name, h.flywheel_inertia_kg_m2
            ));
        }
        t.push_str(".\n#\n# As --set arguments:\n");
        for (k, v) in &sets {
            t.push_str(&format!("#   --set {k}={v}\n"));
        }
        t.push_str("#\n# As a fragment of the thesis scenarios:\n\n[buoy]\n");
        let mut losses = String::from("\n[pto.losses]\n");
        let mut pto = String::from("\n[pto]\n");
        for (k, v) in &sets {
            if let Some(key) = k.strip_prefix("buoy.") {
                t.push_str(&format!("{key} = {v}\n"));
            } else if let Some(key) = k.strip_prefix("pto.losses.") {
                losses.push_str(&format!("{key} = {v}\n"));
            } else if let Some(key) = k.strip_prefix("pto.") {
                pto.push_str(&format!("{key} = {v}\n"));
            }
        }
        t.push_str(&pto);
        t.push_str(&losses);
        Some(t)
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

/// An observation's value as the report writes it: numbers with their unit (% to one
/// decimal, W to two), strings as they are, booleans as yes/no.
pub fn value_text(v: &Value, unit: &str) -> String {
    match v {
        Value::Number(n) => {
            let x = n.as_f64().unwrap_or(f64::NAN);
            match unit {
                "%" => format!("{x:.1} %"),
                "W" => format!("{x:.2} W"),
                "" => format!("{x}"),
                u => format!("{x} {u}"),
            }
        }
        Value::String(s) => s.clone(),
        Value::Bool(b) => if *b { "yes" } else { "no" }.to_string(),
        other => other.to_string(),
    }
}

/// An observation's tolerance as the report writes it.
pub(super) fn tolerance_text(o: &Observation) -> String {
    match &o.tolerance {
        Value::Number(n) => {
            let x = n.as_f64().unwrap_or(f64::NAN);
            match o.unit.as_str() {
                "%" => format!("±{x:.0} pp"),
                "W" => format!("±{x:.2} W"),
                u if x == 0.0 => format!("exact ({u})"),
                u => format!("±{x} {u}"),
            }
        }
        other => value_text(other, ""),
    }
}

/// An observation's twin − measured as the report writes it ("—" for qualitative ones).
pub(super) fn difference_text(o: &Observation) -> String {
    match o.difference {
        Some(d) => match o.unit.as_str() {
            "%" => format!("{d:+.1} pp"),
            "W" => format!("{d:+.2} W"),
            _ => format!("{d:+.3}"),
        },
        None => "—".into(),
    }
}

/// Text made safe for a markdown table cell.
pub(super) fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// A percentage to one decimal, or "—" without one.
pub(super) fn pct_text(x: Option<f64>) -> String {
    x.map_or("—".to_string(), |v| format!("{v:.1} %"))
}
