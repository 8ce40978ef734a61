//! `wec validate`: the test protocol of the source study (MODEL.md §5) through a model,
//! with C_d calibrated on the M1 amplitude ratios, to `validation.json`,
//! `validation.md` and SVG plots.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::Value;
use twin::validation::{self, value_text, Protocol, Report, TraceGroup};

use crate::error::{CliError, CliResult};
use crate::outputs::{prepare_out_dir, write_atomic};
use crate::plots::{self, Quantity};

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

/// The markdown report ([`Report::to_markdown`]).
pub fn markdown(report: &Report, set: &[String]) -> String {
    report.to_markdown(set)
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
