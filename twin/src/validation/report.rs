//! The validation report: the records of the runs and of the mass test's wave, the
//! traces behind the plots, and the report as `validation.json` and `validation.md`.

use serde::Serialize;
use serde_json::Value;

use crate::run::{RunOutput, Sample, Setup};

use super::protocol::regular;
use super::{
    pct, Calibration, Observation, Result, Sensitivity, ValidationError, DRAG_RANGE_REASON,
};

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
fn tolerance_text(o: &Observation) -> String {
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
fn difference_text(o: &Observation) -> String {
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
fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// A percentage to one decimal, or "—" without one.
fn pct_text(x: Option<f64>) -> String {
    x.map_or("—".to_string(), |v| format!("{v:.1} %"))
}

impl Report {
    /// `validation.md`: the observations, the calibration, where the twin disagrees and
    /// why, the diagnostic runs, the mass test's wave, every run, the tolerances and the
    /// plots. `overrides` are the `--set` arguments of the command, shown in it.
    pub fn to_markdown(&self, overrides: &[String]) -> String {
        let mut m = String::new();
        self.write_header(&mut m, overrides);
        self.write_observations(&mut m);
        self.write_calibration(&mut m);
        self.write_scan(&mut m);
        self.write_disagreements(&mut m);
        self.write_sensitivity(&mut m);
        self.write_mass_test(&mut m);
        self.write_runs(&mut m);
        write_tolerances_and_plots(&mut m, &self.tolerance_basis);
        m
    }

    /// The title and the line with the model, the command, C_d and the pass count.
    fn write_header(&self, m: &mut String, overrides: &[String]) {
        let c = &self.calibration;
        let mut command = String::from("wec validate");
        for s in overrides {
            command.push_str(&format!(" --set {s}"));
        }
        m.push_str("# Validation against the tank tests (MODEL.md §5)\n\n");
        m.push_str(&format!(
            "Model: **{}**. Command: `{command}`. Drag coefficient C_d = **{:.4}** ({}). \
             {} of {} observations agree within their tolerance.\n\n",
            self.model,
            self.drag_coefficient,
            if c.fitted {
                "fitted here on the three M1 amplitude ratios"
            } else {
                "given with --set, not fitted"
            },
            self.passed(),
            self.observations.len()
        ));
    }

    /// The table of observations, the convention and the details.
    fn write_observations(&self, m: &mut String) {
        m.push_str("## Observations\n\n");
        m.push_str("| # | observation | measured | twin | difference | tolerance | pass |\n");
        m.push_str("|---|---|---|---|---|---|---|\n");
        for (i, o) in self.observations.iter().enumerate() {
            m.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} |\n",
                i + 1,
                cell(&o.name),
                cell(&value_text(&o.measured, &o.unit)),
                cell(&value_text(&o.twin, &o.unit)),
                difference_text(o),
                cell(&tolerance_text(o)),
                if o.pass { "yes" } else { "**no**" }
            ));
        }
        m.push_str(
            "\nConvention: numbers are compared as |twin − measured| ≤ tolerance (ratios and \
             efficiencies in %, pp = percentage points); qualitative observations pass when the \
             twin's statement is the study's. Energies are those of a 10 s record (mean generated \
             power over the steady-state window × 10 s).\n\n",
        );
        m.push_str("Details:\n\n");
        for (i, o) in self.observations.iter().enumerate() {
            if !o.note.is_empty() {
                m.push_str(&format!("{}. {} — {}\n", i + 1, o.name, o.note));
            }
        }
    }

    /// How C_d was found, its residual, the cases, the drag area and the scenario files'
    /// C_d.
    fn write_calibration(&self, m: &mut String) {
        let c = &self.calibration;
        m.push_str("\n## Calibration of C_d\n\n");
        m.push_str(&format!(
            "Least squares on the three M1 amplitude ratios only, at R_u = {} N·m·s/rad: \
             S(C_d) = Σ (ratio_twin − ratio_measured)² (ratios as fractions), minimised over \
             [{}, {}] by a {}-point scan and golden-section search in the best bracket ({} \
             evaluations of S, three runs each). Nothing else is tuned to the observations: \
             every other parameter is the study's (MODEL.md §4) or our BEM. {}.\n\n",
            c.load_n_m_s_rad,
            c.range[0],
            c.range[1],
            c.scan.len(),
            c.evaluations,
            DRAG_RANGE_REASON
        ));
        m.push_str(&format!(
            "- **C_d = {:.4}**; residual S = {:.5}, RMS {:.2} percentage points of amplitude \
             ratio (without drag: S = {:.5}, RMS {:.2} pp).{}\n",
            c.drag_coefficient,
            c.residual_sum_of_squares,
            c.residual_rms_percentage_points,
            c.without_drag.residual_sum_of_squares,
            100.0 * (c.without_drag.residual_sum_of_squares / c.cases.len().max(1) as f64).sqrt(),
            if c.at_bound {
                " **The fit lies on an end of the interval.**"
            } else {
                ""
            }
        ));
        for (i, k) in c.cases.iter().enumerate() {
            m.push_str(&format!(
                "- {}: measured {:.0} %, twin {:.1} % (without drag {:.1} %)\n",
                k.name,
                k.measured_amplitude_ratio_pct,
                k.twin_amplitude_ratio_pct,
                c.without_drag
                    .ratios_pct
                    .get(i)
                    .copied()
                    .unwrap_or(f64::NAN)
            ));
        }
        m.push_str(&format!(
            "- Drag area: {}. For M1 (draft {:.4} m): heave {:.4} m², surge {:.4} m².\n",
            c.drag_area.definition, c.drag_area.draft_m, c.drag_area.heave_m2, c.drag_area.surge_m2
        ));
        write_scenario_files_drag(m, c);
    }

    /// The coarse scan of C_d, when there was one.
    fn write_scan(&self, m: &mut String) {
        let c = &self.calibration;
        if c.scan.is_empty() {
            return;
        }
        m.push_str("\nThe scan:\n\n| C_d | S | RMS (pp) |");
        for k in &c.cases {
            m.push_str(&format!(" {} |", k.name));
        }
        m.push_str("\n|---|---|---|");
        for _ in &c.cases {
            m.push_str("---|");
        }
        m.push('\n');
        for p in &c.scan {
            m.push_str(&format!(
                "| {:.2} | {:.5} | {:.2} |",
                p.drag_coefficient,
                p.residual_sum_of_squares,
                100.0 * (p.residual_sum_of_squares / p.ratios_pct.len().max(1) as f64).sqrt()
            ));
            for r in &p.ratios_pct {
                m.push_str(&format!(" {r:.1} % |"));
            }
            m.push('\n');
        }
    }

    /// The failed observations, farthest first, each with its cause.
    fn write_disagreements(&self, m: &mut String) {
        m.push_str("\n## Where the twin disagrees\n\n");
        m.push_str(
            "Ordered by distance in tolerances (exact and qualitative criteria count as one), \
             each with the physical reason we believe.\n\n",
        );
        let mut off: Vec<&Observation> = self.observations.iter().filter(|o| !o.pass).collect();
        off.sort_by(|a, b| b.severity().total_cmp(&a.severity()));
        if off.is_empty() {
            m.push_str("Nowhere: every observation agrees within its tolerance.\n");
        }
        for o in off {
            let how_far = match o.tolerance.as_f64() {
                Some(t) if t > 0.0 => format!(" ({:.1}× the tolerance)", o.severity()),
                _ => String::new(),
            };
            m.push_str(&format!(
                "- **{}**: measured {}, twin {}{}. {}\n",
                o.name,
                value_text(&o.measured, &o.unit),
                value_text(&o.twin, &o.unit),
                how_far,
                o.cause
            ));
        }
    }

    /// The table of diagnostic runs, when there are any.
    fn write_sensitivity(&self, m: &mut String) {
        if self.sensitivity.is_empty() {
            return;
        }
        m.push_str("\n## Sensitivity (diagnostic runs, not observations)\n\n");
        m.push_str("| run | changed | P_g (W) | P_a (W) | η_pto | η_a | ratio |\n|---|---|---|---|---|---|---|\n");
        for s in &self.sensitivity {
            m.push_str(&format!(
                "| {} | {} | {:.2} | {:.2} | {} | {} | {:.1} % |\n",
                s.name,
                s.changed,
                s.run.mean_generated_power_w,
                s.run.mean_absorbed_power_w,
                pct_text(s.run.pto_efficiency_pct),
                pct_text(s.run.capture_width_ratio_pct),
                s.run.amplitude_ratio_pct
            ));
        }
    }

    /// Why the mass test's height, and ½·P_c at the candidate heights.
    fn write_mass_test(&self, m: &mut String) {
        let mt = &self.mass_test;
        m.push_str("\n## The mass test's wave height\n\n");
        m.push_str(&format!("{}.\n\n", mt.reason));
        m.push_str("| H (m) | ½·P_c (W) |\n|---|---|\n");
        for h in &mt.height_check {
            m.push_str(&format!(
                "| {:.4} | {:.2} |\n",
                h.height_m, h.half_available_power_w
            ));
        }
    }

    /// The table of every run of the protocol.
    fn write_runs(&self, m: &mut String) {
        m.push_str("\n## Runs\n\n");
        m.push_str(
            "| test | case | M (kg) | H (m) | ω (rad/s) | R_u (N·m·s/rad) | amplitude (mm) | ratio | energy / 10 s (J) | P_g (W) | P_a (W) | P_c (W) | η_pto | η_a |\n",
        );
        m.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        for r in &self.runs {
            m.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {:.1} | {:.1} % | {:.1} | {:.2} | {:.2} | {:.2} | {} | {} |\n",
                r.test,
                r.case,
                r.mass_kg,
                r.height_m,
                r.frequency_rad_s,
                r.load_n_m_s_rad,
                r.buoy_amplitude_m * 1e3,
                r.amplitude_ratio_pct,
                r.record_energy_j,
                r.mean_generated_power_w,
                r.mean_absorbed_power_w,
                r.available_power_w,
                pct_text(r.pto_efficiency_pct),
                pct_text(r.capture_width_ratio_pct)
            ));
        }
    }
}

/// Whether the thesis scenario files carry the C_d used, and what to do when not.
fn write_scenario_files_drag(m: &mut String, c: &Calibration) {
    let files = c.scenario_files_drag_coefficient;
    if (files - c.drag_coefficient).abs() > 5e-3 * c.drag_coefficient.abs().max(1e-3) {
        m.push_str(&format!(
            "- **The thesis scenario files carry C_d = {files}**, not the value used here: \
             update `buoy.drag_coefficient` and its comment in \
             assets/scenarios/thesis/ch*.toml.\n"
        ));
    } else {
        m.push_str(&format!(
            "- The thesis scenario files carry C_d = {files} (the comment above \
             `buoy.drag_coefficient` in assets/scenarios/thesis/ch*.toml records this \
             calibration).\n"
        ));
    }
}

/// The tolerances with their reasons, and what each plot shows.
fn write_tolerances_and_plots(m: &mut String, tolerance_basis: &[[String; 2]]) {
    m.push_str("\n## Tolerances\n\n");
    for [k, v] in tolerance_basis {
        m.push_str(&format!("- {k}: {v}.\n"));
    }
    m.push_str("\n## Plots\n\n");
    m.push_str(
        "- `displacement.svg`: buoy displacement along the shaft and wave elevation, the last \
         10 s of each run, one panel per wave case, one line per load tried (M1).\n\
         - `energy.svg`: generated energy from the start of that record, same layout.\n\
         - `mass.svg`: the mass test, displacement above and generated energy below.\n",
    );
}
