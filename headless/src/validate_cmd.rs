//! `wec validate`: the test protocol of the source study (MODEL.md §5) through a model,
//! with C_d calibrated on the M1 amplitude ratios, to `validation.json`,
//! `validation.md` and SVG plots.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::Value;
use twin::validation::{self, Model, Observation, Protocol, Report, TraceGroup, ValidationError};

use crate::error::{CliError, CliResult};
use crate::plots::{self, Quantity};
use crate::run_cmd::{prepare_out_dir, write_atomic};

impl From<ValidationError> for CliError {
    fn from(e: ValidationError) -> Self {
        if e.is_bad_input() {
            CliError::BadInput(e.to_string())
        } else {
            CliError::Failed(e.to_string())
        }
    }
}

/// One panel of a plot: a group of traces and what to show of them.
type Panel<'a> = (&'a TraceGroup, Quantity);

/// The files a validation writes, in the order they are written.
pub const PLOT_FILES: [&str; 3] = ["displacement.svg", "energy.svg", "mass.svg"];

/// Runs the protocol and writes its outputs into `out_dir` (default `out/validation`).
pub fn run(model: twin::ModelKind, set: &[String], out_dir: Option<PathBuf>) -> CliResult<()> {
    let out_dir = out_dir.unwrap_or_else(|| PathBuf::from("out").join("validation"));
    prepare_out_dir(&out_dir)?;
    let json_path = out_dir.join("validation.json");
    let md_path = out_dir.join("validation.md");
    // A previous report must not pass for this one if this one fails.
    for p in [&json_path, &md_path] {
        if p.exists() {
            std::fs::remove_file(p).map_err(|e| {
                CliError::bad(format!(
                    "{}: cannot remove the old report: {e}",
                    p.display()
                ))
            })?;
        }
    }
    let wall = Instant::now();
    let protocol = Protocol::thesis(&validation::default_scenario_dir());
    let model = match model {
        twin::ModelKind::Lumped => Model::Lumped,
        twin::ModelKind::Multibody => {
            return Err(CliError::bad(
                "--model multibody: the validation protocol runs the lumped model".to_string(),
            ))
        }
    };
    let report = validation::validate(&protocol, model, set)?;
    let elapsed_s = wall.elapsed().as_secs_f64();

    let mut written = Vec::new();
    let cases = &report.case_traces;
    let mass = &report.mass_traces;
    let documents: [(&str, &str, Vec<Panel>); 3] = [
        (
            PLOT_FILES[0],
            "Buoy displacement and wave elevation, the last 10 s of each run (M1)",
            cases.iter().map(|g| (g, Quantity::Displacement)).collect(),
        ),
        (
            PLOT_FILES[1],
            "Generated energy over the last 10 s of each run (M1)",
            cases.iter().map(|g| (g, Quantity::Energy)).collect(),
        ),
        (
            PLOT_FILES[2],
            "Mass test: displacement (top) and generated energy (bottom), the last 10 s",
            vec![(mass, Quantity::Displacement), (mass, Quantity::Energy)],
        ),
    ];
    for (name, heading, panels) in documents {
        let svg = plots::render_svg(heading, &panels).map_err(CliError::Failed)?;
        let path = out_dir.join(name);
        write_atomic(&path, svg.as_bytes())?;
        written.push(path);
    }
    let mut json = report.to_json();
    if let Some(obj) = json.as_object_mut() {
        obj.insert(
            "plots".into(),
            Value::from(PLOT_FILES.iter().map(|s| s.to_string()).collect::<Vec<_>>()),
        );
        obj.insert("overrides".into(), Value::from(set.to_vec()));
        obj.insert("wec_version".into(), Value::from(env!("CARGO_PKG_VERSION")));
    }
    let text = serde_json::to_string_pretty(&json)
        .map_err(|e| CliError::Failed(format!("cannot format the report: {e}")))?;
    write_atomic(&md_path, markdown(&report, set).as_bytes())?;
    write_atomic(&json_path, text.as_bytes())?;
    written.push(md_path);
    written.push(json_path);
    print_summary(&report, &written, elapsed_s);
    Ok(())
}

fn value_text(v: &Value, unit: &str) -> String {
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

fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// The markdown report.
pub fn markdown(report: &Report, set: &[String]) -> String {
    let mut m = String::new();
    let c = &report.calibration;
    let mut command = String::from("wec validate");
    for s in set {
        command.push_str(&format!(" --set {s}"));
    }
    m.push_str("# Validation against the tank tests (MODEL.md §5)\n\n");
    m.push_str(&format!(
        "Model: **{}**. Command: `{command}`. Drag coefficient C_d = **{:.4}** ({}). \
         {} of {} observations agree within their tolerance.\n\n",
        report.model,
        report.drag_coefficient,
        if c.fitted {
            "fitted here on the three M1 amplitude ratios"
        } else {
            "given with --set, not fitted"
        },
        report.passed(),
        report.observations.len()
    ));
    m.push_str("## Observations\n\n");
    m.push_str("| # | observation | measured | twin | difference | tolerance | pass |\n");
    m.push_str("|---|---|---|---|---|---|---|\n");
    for (i, o) in report.observations.iter().enumerate() {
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
    for (i, o) in report.observations.iter().enumerate() {
        if !o.note.is_empty() {
            m.push_str(&format!("{}. {} — {}\n", i + 1, o.name, o.note));
        }
    }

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
        validation::DRAG_RANGE_REASON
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
    if !c.scan.is_empty() {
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

    m.push_str("\n## Where the twin disagrees\n\n");
    m.push_str(
        "Ordered by distance in tolerances (exact and qualitative criteria count as one), \
         each with the physical reason we believe.\n\n",
    );
    let mut off: Vec<&Observation> = report.observations.iter().filter(|o| !o.pass).collect();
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
    if !report.sensitivity.is_empty() {
        m.push_str("\n## Sensitivity (diagnostic runs, not observations)\n\n");
        m.push_str("| run | changed | P_g (W) | P_a (W) | η_pto | η_a | ratio |\n|---|---|---|---|---|---|---|\n");
        let opt = |x: Option<f64>| x.map_or("—".to_string(), |v| format!("{v:.1} %"));
        for s in &report.sensitivity {
            m.push_str(&format!(
                "| {} | {} | {:.2} | {:.2} | {} | {} | {:.1} % |\n",
                s.name,
                s.changed,
                s.run.mean_generated_power_w,
                s.run.mean_absorbed_power_w,
                opt(s.run.pto_efficiency_pct),
                opt(s.run.capture_width_ratio_pct),
                s.run.amplitude_ratio_pct
            ));
        }
    }

    let mt = &report.mass_test;
    m.push_str("\n## The mass test's wave height\n\n");
    m.push_str(&format!("{}.\n\n", mt.reason));
    m.push_str("| H (m) | ½·P_c (W) |\n|---|---|\n");
    for h in &mt.height_check {
        m.push_str(&format!(
            "| {:.4} | {:.2} |\n",
            h.height_m, h.half_available_power_w
        ));
    }

    m.push_str("\n## Runs\n\n");
    m.push_str(
        "| test | case | M (kg) | H (m) | ω (rad/s) | R_u (N·m·s/rad) | amplitude (mm) | ratio | energy / 10 s (J) | P_g (W) | P_a (W) | P_c (W) | η_pto | η_a |\n",
    );
    m.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    let opt = |x: Option<f64>| x.map_or("—".to_string(), |v| format!("{v:.1} %"));
    for r in &report.runs {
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
            opt(r.pto_efficiency_pct),
            opt(r.capture_width_ratio_pct)
        ));
    }

    m.push_str("\n## Tolerances\n\n");
    for [k, v] in &report.tolerance_basis {
        m.push_str(&format!("- {k}: {v}.\n"));
    }
    m.push_str("\n## Plots\n\n");
    m.push_str(
        "- `displacement.svg`: buoy displacement along the shaft and wave elevation, the last \
         10 s of each run, one panel per wave case, one line per load tried (M1).\n\
         - `energy.svg`: generated energy from the start of that record, same layout.\n\
         - `mass.svg`: the mass test, displacement above and generated energy below.\n",
    );
    m
}

fn print_summary(report: &Report, files: &[PathBuf], elapsed_s: f64) {
    let mut w = std::io::stdout().lock();
    let c = &report.calibration;
    let _ = writeln!(
        w,
        "{} model: C_d = {:.4} ({}; residual S = {:.5}, RMS {:.2} pp), {} of {} observations agree ({:.1} s)",
        report.model,
        c.drag_coefficient,
        if c.fitted { "fitted" } else { "given" },
        c.residual_sum_of_squares,
        c.residual_rms_percentage_points,
        report.passed(),
        report.observations.len(),
        elapsed_s
    );
    for o in &report.observations {
        let _ = writeln!(
            w,
            "  [{}] {}: measured {}, twin {}",
            if o.pass { "ok" } else { "no" },
            o.name,
            value_text(&o.measured, &o.unit),
            value_text(&o.twin, &o.unit)
        );
    }
    for f in files {
        let _ = writeln!(w, "  wrote {}", display(f));
    }
}

fn display(p: &Path) -> String {
    p.display().to_string()
}
