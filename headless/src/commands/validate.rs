//! `wec validate`: the test protocol of the source study (MODEL.md §5) through one or
//! both models side by side, optionally after calibrating C_d and the mechanism's losses
//! within admissible bounds, to `validation.json`, `validation.md`, SVG plots, (with
//! `--calibrate`) `calibrated.toml` and (with `--experiments`) the identification tests'
//! plan, `experiments.json` and `experiments.md`.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use plotters::prelude::*;
use serde_json::Value;
use twin::validation::{self, value_text, Protocol, Report, TraceGroup};
use twin::ModelKind;

use crate::error::{CliError, CliResult};
use crate::outputs::{prepare_out_dir, write_atomic};
use crate::plots::{self, Quantity};

/// One panel of a plot: a group of traces and what to show of them.
type Panel<'a> = (&'a TraceGroup, Quantity);

/// The plots every validation writes, in the order they are written (then
/// `profile_N.svg` per fitted parameter with `--calibrate`).
pub const PLOT_FILES: [&str; 5] = [
    "displacement.svg",
    "energy.svg",
    "mass.svg",
    "tilt.svg",
    "loss_breakdown.svg",
];

/// The models of `--model`: one, or both.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelChoice(pub Vec<ModelKind>);

/// Parses `--model`: `lumped`, `multibody` or `both`.
pub fn model_choice(value: &str) -> Result<ModelChoice, String> {
    if value.trim().eq_ignore_ascii_case("both") {
        return Ok(ModelChoice(ModelKind::ALL.to_vec()));
    }
    value
        .parse::<ModelKind>()
        .map(|k| ModelChoice(vec![k]))
        .map_err(|e| format!("{e}, or both"))
}

/// Runs the protocol and writes its outputs into `out_dir` (default `out/validation`).
pub fn run(
    models: &[ModelKind],
    calibrate: bool,
    experiments: bool,
    set: &[String],
    out_dir: Option<PathBuf>,
) -> CliResult<()> {
    let out_dir = out_dir.unwrap_or_else(|| PathBuf::from("out").join("validation"));
    prepare_out_dir(&out_dir)?;
    let json_path = out_dir.join("validation.json");
    let md_path = out_dir.join("validation.md");
    let toml_path = out_dir.join("calibrated.toml");
    let plan_json_path = out_dir.join("experiments.json");
    let plan_md_path = out_dir.join("experiments.md");
    let mut stale = vec![&json_path, &md_path, &toml_path];
    if experiments {
        stale.extend([&plan_json_path, &plan_md_path]);
    }
    // A previous report must not pass for this one if this one fails.
    for p in stale {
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
    let report = validation::validate(&protocol, models, set, calibrate)?;
    let elapsed_s = wall.elapsed().as_secs_f64();

    let mut written = write_plots(&report, &out_dir)?;
    let plot_names: Vec<String> = written
        .iter()
        .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect();
    let mut json = report.to_json();
    if let Some(obj) = json.as_object_mut() {
        obj.insert("plots".into(), Value::from(plot_names));
        obj.insert("overrides".into(), Value::from(set.to_vec()));
        obj.insert("wec_version".into(), Value::from(env!("CARGO_PKG_VERSION")));
        obj.insert("wall_time_s".into(), Value::from(elapsed_s));
    }
    let text = serde_json::to_string_pretty(&json)
        .map_err(|e| CliError::Failed(format!("cannot format the report: {e}")))?;
    if let Some(toml) = report.calibrated_toml() {
        write_atomic(&toml_path, toml.as_bytes())?;
        written.push(toml_path);
    }
    let plan = if experiments {
        let plan = validation::experiments::plan(&protocol, models, set, &report.applied)?;
        let mut v = serde_json::to_value(&plan)
            .map_err(|e| CliError::Failed(format!("cannot format the plan: {e}")))?;
        if let Some(obj) = v.as_object_mut() {
            obj.insert("overrides".into(), Value::from(set.to_vec()));
            obj.insert("wec_version".into(), Value::from(env!("CARGO_PKG_VERSION")));
        }
        let text = serde_json::to_string_pretty(&v)
            .map_err(|e| CliError::Failed(format!("cannot format the plan: {e}")))?;
        write_atomic(&plan_md_path, plan.to_markdown().as_bytes())?;
        write_atomic(&plan_json_path, text.as_bytes())?;
        Some(plan)
    } else {
        None
    };
    write_atomic(&md_path, markdown(&report, set).as_bytes())?;
    write_atomic(&json_path, text.as_bytes())?;
    written.push(md_path);
    written.push(json_path);
    if plan.is_some() {
        written.push(plan_md_path);
        written.push(plan_json_path);
    }
    print_summary(&report, &written, elapsed_s);
    if let Some(plan) = &plan {
        print_plan(plan);
    }
    Ok(())
}

/// The plan's estimates and identifiability verdicts, one line each.
fn print_plan(plan: &validation::experiments::ExperimentPlan) {
    let mut w = std::io::stdout().lock();
    for r in &plan.spin_down_estimates {
        let _ = writeln!(
            w,
            "spin-down ({}): clutch drag {} N·m, recovered {}",
            r.model,
            r.true_clutch_drag_n_m,
            r.fit.map_or("—".to_string(), |f| format!(
                "{:.5} N·m ({:+.2} %)",
                f.clutch_drag_n_m,
                100.0 * r.relative_error.unwrap_or(f64::NAN)
            ))
        );
    }
}

/// Writes the plots: the first model's records, the tilt trend and the profiles.
fn write_plots(report: &Report, out_dir: &Path) -> CliResult<Vec<PathBuf>> {
    let mut written = Vec::new();
    let first = report
        .first()
        .ok_or_else(|| CliError::Failed("the validation ran no model".into()))?;
    let cases = &first.case_traces;
    let mass = &first.mass_traces;
    let model = &first.model;
    let documents: [(&str, String, Vec<Panel>); 3] = [
        (
            PLOT_FILES[0],
            format!("Buoy displacement and wave elevation, the last 10 s of each run (M1, {model})"),
            cases.iter().map(|g| (g, Quantity::Displacement)).collect(),
        ),
        (
            PLOT_FILES[1],
            format!("Generated energy over the last 10 s of each run (M1, {model})"),
            cases.iter().map(|g| (g, Quantity::Energy)).collect(),
        ),
        (
            PLOT_FILES[2],
            format!("Mass test ({model}): displacement (top) and generated energy (bottom), the last 10 s"),
            vec![(mass, Quantity::Displacement), (mass, Quantity::Energy)],
        ),
    ];
    for (name, heading, panels) in documents {
        let svg = plots::render_svg(&heading, &panels).map_err(CliError::Failed)?;
        let path = out_dir.join(name);
        write_atomic(&path, svg.as_bytes())?;
        written.push(path);
    }
    // The change of each case's power from its first tilt, against the tank's direction
    // (its amplitudes were not printed): below the zero line where the tank's fell,
    // above where it rose.
    let mut tilt_lines = Vec::new();
    for r in &report.models {
        let mut cases: Vec<&str> = r.tilt_trend.iter().map(|p| p.case.as_str()).collect();
        cases.dedup();
        for c in cases {
            let points: Vec<&validation::TiltPoint> =
                r.tilt_trend.iter().filter(|p| p.case == c).collect();
            let Some(p0) = points.first().map(|p| p.mean_generated_power_w) else {
                continue;
            };
            let tank = r
                .observations
                .iter()
                .find(|o| o.name.starts_with("energy vs frame tilt") && o.name.contains(c))
                .and_then(|o| o.measured.as_str())
                .map(|m| {
                    if m.starts_with("falls") {
                        "fell"
                    } else {
                        "rose"
                    }
                })
                .unwrap_or("not observed");
            tilt_lines.push(Line {
                label: format!("{}, {c} (tank: {tank})", r.model),
                points: points
                    .iter()
                    .map(|p| (p.tilt_deg, 100.0 * (p.mean_generated_power_w / p0 - 1.0)))
                    .collect(),
            });
        }
    }
    let svg = xy_svg(
        "Change of mean generated power with frame tilt from 0° (M1, R_u = 0.1), against the tank's directions",
        "frame tilt β (°)",
        "change of mean generated power (%)",
        &tilt_lines,
        Some((0.0, "0: the tank fell below, rose above")),
        SeriesLabelPosition::LowerRight,
    )?;
    let path = out_dir.join(PLOT_FILES[3]);
    write_atomic(&path, svg.as_bytes())?;
    written.push(path);
    // The loss breakdown of the mass test's heaviest buoy, per model, as a waterfall.
    let (labels, ledgers): (Vec<&str>, Vec<validation::LossBreakdown>) = report
        .models
        .iter()
        .filter_map(|m| Some((m.model.as_str(), m.loss_breakdown.clone()?)))
        .unzip();
    if let Some(run) = ledgers.first().map(|l| l.run.clone()) {
        let title = if labels.len() == 2 {
            format!(
                "{run}: where the window's excitation work goes (Δ: {} against {})",
                labels[1], labels[0]
            )
        } else {
            format!("{run}: where the window's excitation work goes")
        };
        let figure = plots::figure::Figure {
            title: "Loss breakdown of the mass test's heaviest buoy".into(),
            columns: 1,
            panel_px: (1280, 420),
            panels: vec![plots::breakdown::panel_of(&title, &labels, &ledgers)],
            colour_bar: None,
        };
        let path = out_dir.join(PLOT_FILES[4]);
        write_atomic(&path, figure.svg().map_err(CliError::Failed)?.as_bytes())?;
        written.push(path);
    }
    let c = &report.calibration;
    for (i, p) in c.profiles.iter().enumerate() {
        if p.points.is_empty() {
            continue;
        }
        let x_label = if p.unit.is_empty() {
            p.parameter.clone()
        } else {
            format!("{} ({})", p.parameter, p.unit)
        };
        let line = Line {
            label: "profile χ²".into(),
            points: p.points.iter().map(|q| (q.value, q.chi_square)).collect(),
        };
        let min = p
            .points
            .iter()
            .map(|q| q.chi_square)
            .fold(c.chi_square, f64::min);
        let svg = xy_svg(
            &format!("Profile of {} (the others re-optimised)", p.parameter),
            &x_label,
            "χ²",
            &[line],
            Some((min + 1.0, "χ²_min + 1")),
            SeriesLabelPosition::UpperRight,
        )?;
        let path = out_dir.join(format!("profile_{}.svg", i + 1));
        write_atomic(&path, svg.as_bytes())?;
        written.push(path);
    }
    Ok(written)
}

/// A line of an x–y plot.
struct Line {
    label: String,
    points: Vec<(f64, f64)>,
}

const LINE_COLOURS: [RGBColor; 4] = [
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

fn plot_err<E: std::fmt::Display>(e: E) -> CliError {
    CliError::Failed(format!("cannot draw the plot: {e}"))
}

/// An x–y plot with markers, and a dashed horizontal `level` (χ²_min + 1) if given.
fn xy_svg(
    heading: &str,
    x_label: &str,
    y_label: &str,
    lines: &[Line],
    level: Option<(f64, &str)>,
    legend: SeriesLabelPosition,
) -> CliResult<String> {
    let all = lines
        .iter()
        .flat_map(|l| l.points.iter())
        .filter(|p| p.0.is_finite() && p.1.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in all {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    if let Some((l, _)) = level {
        (y0, y1) = (y0.min(l), y1.max(l));
    }
    if !(x0.is_finite() && y0.is_finite()) {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    let xp = ((x1 - x0) * 0.05).max(1e-9);
    let yp = ((y1 - y0) * 0.08).max(1e-6);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(heading, ("sans-serif", 18))
            .margin(14)
            .x_label_area_size(40)
            .y_label_area_size(64)
            .build_cartesian_2d((x0 - xp)..(x1 + xp), (y0 - yp)..(y1 + yp))
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(plot_err)?;
        if let Some((l, level_label)) = level {
            chart
                .draw_series(DashedLineSeries::new(
                    [(x0 - xp, l), (x1 + xp, l)],
                    6,
                    4,
                    RGBColor(120, 120, 120).stroke_width(1),
                ))
                .map_err(plot_err)?
                .label(level_label)
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], RGBColor(120, 120, 120))
                });
        }
        for (i, line) in lines.iter().enumerate() {
            let colour = LINE_COLOURS[i % LINE_COLOURS.len()];
            chart
                .draw_series(LineSeries::new(
                    line.points.iter().copied(),
                    colour.stroke_width(2),
                ))
                .map_err(plot_err)?
                .label(line.label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            chart
                .draw_series(
                    line.points
                        .iter()
                        .map(|&p| Circle::new(p, 3, colour.filled())),
                )
                .map_err(plot_err)?;
        }
        chart
            .configure_series_labels()
            .position(legend)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(plot_err)?;
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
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
        "C_d = {:.4} ({}), χ² = {:.3} (lumped, {} terms){} — {:.1} s",
        report.drag_coefficient,
        if c.fitted {
            "calibrated"
        } else {
            "scenario files"
        },
        c.chi_square,
        c.terms.len(),
        if c.fitted {
            format!(
                "; calibration {:.1} s, {} evaluations ({} failed), favoured flywheel {}, Δχ² = {:.3}",
                c.run_time_s,
                c.evaluations,
                c.failed_evaluations,
                c.favoured.as_deref().unwrap_or("?"),
                c.delta_chi_square.unwrap_or(f64::NAN)
            )
        } else {
            String::new()
        },
        elapsed_s
    );
    for p in &report.parameters {
        let _ = writeln!(
            w,
            "  {} = {}{} [{}, {}]{}",
            p.name,
            p.value,
            if p.unit.is_empty() {
                String::new()
            } else {
                format!(" {}", p.unit)
            },
            p.bounds[0],
            p.bounds[1],
            p.interval.map_or(String::new(), |[a, b]| format!(
                ", interval [{a:.4}, {b:.4}]"
            ))
        );
    }
    let id = &report.identifiability;
    let verdicts: Vec<String> = id
        .verdicts
        .iter()
        .map(|v| format!("{} {}", v.parameter, v.verdict))
        .collect();
    let _ = writeln!(
        w,
        "identifiability: condition number {}, rank {} of {}; {}",
        id.condition_number
            .map_or("∞".to_string(), |c| format!("{c:.3e}")),
        id.rank,
        id.parameters.len(),
        verdicts.join(", ")
    );
    let names: Vec<&str> = report.models.iter().map(|m| m.model.as_str()).collect();
    let passes: Vec<String> = report
        .models
        .iter()
        .map(|m| format!("{} {} of {}", m.model, m.passed(), m.observations.len()))
        .collect();
    let _ = writeln!(w, "observations agree: {}", passes.join(", "));
    if let Some(first) = report.first() {
        for (i, o) in first.observations.iter().enumerate() {
            let twins: Vec<String> = report
                .models
                .iter()
                .zip(&names)
                .filter_map(|(m, n)| {
                    m.observations.get(i).map(|x| {
                        format!(
                            "{n} {} [{}]",
                            value_text(&x.twin, &x.unit),
                            if x.pass { "ok" } else { "no" }
                        )
                    })
                })
                .collect();
            let _ = writeln!(
                w,
                "  {}: measured {}; {}",
                o.name,
                value_text(&o.measured, &o.unit),
                twins.join("; ")
            );
        }
    }
    for f in files {
        let _ = writeln!(w, "  wrote {}", display(f));
    }
}

fn display(p: &Path) -> String {
    p.display().to_string()
}
