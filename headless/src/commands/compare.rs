//! `wec compare`: a scenario through both models, side by side; or, with `--against`,
//! one model with two settings (e.g. a controller on and off).

use std::io::Write;
use std::path::{Path, PathBuf};

use twin::run::{self, RunOutput};
use twin::scenario::Scenario;

use crate::error::{CliError, CliResult};
use crate::outputs::{prepare_out_dir, summary_json, write_atomic};

fn rel_diff(multibody: f64, lumped: f64) -> Option<f64> {
    (lumped != 0.0 && lumped.is_finite() && multibody.is_finite())
        .then(|| (multibody - lumped) / lumped)
}

/// The comparison document: the two runs under their labels (`lumped`/`multibody`, or
/// `base`/`against`), the relative differences of the second from the first.
pub fn compare_json(
    scn: &Scenario,
    labels: [&str; 2],
    lumped: &RunOutput,
    multibody: &RunOutput,
) -> serde_json::Value {
    let mut events = serde_json::Map::new();
    for (label, out) in labels.iter().zip([lumped, multibody]) {
        if out.summary.multibody.is_some() {
            events.insert(
                (*label).to_string(),
                crate::plots::events::priced_json(out, scn),
            );
        }
    }
    let losses: serde_json::Map<String, serde_json::Value> = labels
        .iter()
        .zip([lumped, multibody])
        .map(|(label, out)| {
            let b = twin::validation::loss_breakdown(label, &out.summary);
            (
                (*label).to_string(),
                serde_json::to_value(b).unwrap_or(serde_json::Value::Null),
            )
        })
        .collect();
    serde_json::json!({
        "loss_breakdown": losses,
        "priced_events": events,
        "scenario": scn.source.as_ref().map(|p| p.display().to_string()),
        labels[0]: summary_json(lumped, scn),
        labels[1]: summary_json(multibody, scn),
        "generated_energy_rel_diff": rel_diff(
            multibody.summary.generated_energy_j,
            lumped.summary.generated_energy_j
        ),
        "net_generated_energy_rel_diff": rel_diff(
            multibody.summary.net_generated_energy_j,
            lumped.summary.net_generated_energy_j
        ),
        "buoy_amplitude_rel_diff": rel_diff(
            multibody.summary.buoy_amplitude_m,
            lumped.summary.buoy_amplitude_m
        ),
        "mean_generated_power_rel_diff": rel_diff(
            multibody.summary.mean_generated_power_w,
            lumped.summary.mean_generated_power_w
        ),
    })
}

/// The two runs in one recording (`record::write_compare`), frames under their labels.
fn write_compare_mcap(
    path: &Path,
    labels: [&str; 2],
    scenarios: [&Scenario; 2],
    outs: [&RunOutput; 2],
) -> CliResult<()> {
    let mechanisms = [
        crate::record::mechanism_for(scenarios[0])?,
        crate::record::mechanism_for(scenarios[1])?,
    ];
    let runs: Vec<crate::record::ComparedRun<'_>> = (0..2)
        .map(|i| crate::record::ComparedRun {
            label: labels[i],
            scenario: scenarios[i],
            mechanism: &mechanisms[i],
            samples: &outs[i].samples,
        })
        .collect();
    crate::record::write_compare(path, &runs)
        .map(|_| ())
        .map_err(|e| CliError::Failed(e.to_string()))
}

fn write_run(dir: &Path, out: &RunOutput, scn: &Scenario) -> CliResult<()> {
    prepare_out_dir(dir)?;
    crate::outputs::write_atomic_with(&dir.join("timeseries.csv"), true, |w| {
        crate::outputs::write_timeseries_csv(out, w)
    })?;
    if !out.mechanism.is_empty() {
        crate::outputs::write_atomic_with(&dir.join("mechanism.csv"), true, |w| {
            crate::outputs::write_mechanism_csv(out, w)
        })?;
    }
    crate::outputs::write_events(dir, out)?;
    let text = serde_json::to_string_pretty(&summary_json(out, scn))
        .map_err(|e| CliError::Failed(format!("cannot format the summary: {e}")))?;
    write_atomic(&dir.join("summary.json"), text.as_bytes())
}

/// Runs both models of a scenario and writes `DIR/compare.json` (and each run in
/// `DIR/lumped/`, `DIR/multibody/`); with `against` overrides, runs `model` as given and
/// with them (`DIR/base/`, `DIR/against/`).
pub fn compare(
    scenario: &Path,
    set: &[String],
    against: &[String],
    model: twin::ModelKind,
    out_dir: Option<PathBuf>,
) -> CliResult<()> {
    let scn = Scenario::load(scenario, set)?;
    let other = if against.is_empty() {
        None
    } else {
        let all: Vec<String> = set.iter().chain(against).cloned().collect();
        Some(Scenario::load(scenario, &all)?)
    };
    let out_dir = out_dir.unwrap_or_else(|| crate::outputs::default_out_dir(scenario, "-compare"));
    clear_previous(&out_dir)?;
    let (labels, first, second) = compare_runs(&scn, other.as_ref(), model, &mut run::NoObserver)?;
    let name = scenario
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let compare_path = write_comparison(
        &out_dir,
        &name,
        &scn,
        other.as_ref(),
        labels,
        &first,
        &second,
    )?;
    if other.is_some() {
        let _ = writeln!(
            std::io::stdout().lock(),
            "  {model} model, base = as given, against = {}",
            against.join(" ")
        );
    }
    print_table(labels, &first, &second, &compare_path);
    Ok(())
}

/// Creates `out_dir` and removes the compare.json a previous comparison left there.
fn clear_previous(out_dir: &Path) -> CliResult<()> {
    prepare_out_dir(out_dir)?;
    let compare_path = out_dir.join("compare.json");
    if compare_path.exists() {
        std::fs::remove_file(&compare_path).map_err(|e| {
            CliError::bad(format!("{}: cannot replace: {e}", compare_path.display()))
        })?;
    }
    Ok(())
}

/// The two runs of a comparison and their labels: both models of `scn` (`lumped`,
/// `multibody`), or, with `other`, `model` on `scn` and on `other` (`base`, `against`),
/// each with the controllers its scenario enables. `observer` sees both runs' samples.
pub fn compare_runs(
    scn: &Scenario,
    other: Option<&Scenario>,
    model: twin::ModelKind,
    observer: &mut dyn run::Observer,
) -> run::Result<([&'static str; 2], RunOutput, RunOutput)> {
    let mut go = |kind: twin::ModelKind, scn: &Scenario| -> run::Result<RunOutput> {
        let setup = run::setup(scn)?;
        let mut hooks = run::scenario_hooks(&setup)?;
        run::run_setup(kind, &setup, hooks.as_mut(), observer)
    };
    Ok(match other {
        None => (
            ["lumped", "multibody"],
            go(twin::ModelKind::Lumped, scn)?,
            go(twin::ModelKind::Multibody, scn)?,
        ),
        Some(o) => (["base", "against"], go(model, scn)?, go(model, o)?),
    })
}

/// Writes a comparison into `out_dir` as `wec compare` does: each run's folder under its
/// label, `compare.json` (last), `compare.svg` and `compare.png` (the windows' motion,
/// energy and ledger) and, when a scenario enables controllers,
/// `control.svg` and `control.png`; `name` (the scenario file's stem) titles the figures.
/// Returns compare.json's path.
pub fn write_comparison(
    out_dir: &Path,
    name: &str,
    scn: &Scenario,
    other: Option<&Scenario>,
    labels: [&str; 2],
    first: &RunOutput,
    second: &RunOutput,
) -> CliResult<PathBuf> {
    clear_previous(out_dir)?;
    let compare_path = out_dir.join("compare.json");
    write_run(&out_dir.join(labels[0]), first, scn)?;
    write_run(&out_dir.join(labels[1]), second, other.unwrap_or(scn))?;
    write_compare_mcap(
        &out_dir.join("compare.mcap"),
        labels,
        [scn, other.unwrap_or(scn)],
        [first, second],
    )?;
    write_plot(
        &out_dir.join("compare.svg"),
        name,
        labels,
        (first, second),
        twin::impacts::wave_period_s(scn),
    )?;
    if let Some(figure) = crate::plots::control::control_figure(
        &format!(
            "{name}: {} and {}, with their controllers",
            labels[0], labels[1]
        ),
        &[
            (labels[0], scn, first),
            (labels[1], other.unwrap_or(scn), second),
        ],
    ) {
        let svg = figure.svg().map_err(CliError::Failed)?;
        let png = figure.png().map_err(CliError::Failed)?;
        write_atomic(&out_dir.join("control.svg"), svg.as_bytes())?;
        write_atomic(&out_dir.join("control.png"), &png)?;
    }
    let json = compare_json(scn, labels, first, second);
    let text = serde_json::to_string_pretty(&json)
        .map_err(|e| CliError::Failed(format!("cannot format the comparison: {e}")))?;
    write_atomic(&compare_path, text.as_bytes())?;
    Ok(compare_path)
}

/// The two runs' steady-state windows, displacement (with the wave) and generated
/// energy, one line each, and where each window's excitation work goes, a waterfall of
/// the ledger with the second run's difference on every step (`DIR/compare.svg`,
/// `DIR/compare.png`).
fn write_plot(
    path: &Path,
    name: &str,
    labels: [&str; 2],
    (a, b): (&RunOutput, &RunOutput),
    period_s: Option<f64>,
) -> CliResult<()> {
    let window = |o: &RunOutput| -> Vec<twin::run::Sample> {
        let start = o.summary.window_start_s;
        o.samples
            .iter()
            .filter(|s| s.time_s >= start - 1e-9)
            .copied()
            .collect()
    };
    let group = twin::validation::TraceGroup {
        title: format!("{name}, steady-state window"),
        traces: vec![
            crate::plots::trace_of(labels[0], &window(a)),
            crate::plots::trace_of(labels[1], &window(b)),
        ],
    };
    let mut figure = crate::plots::traces_figure(
        &format!("{name}: {} and {}", labels[0], labels[1]),
        &[
            (&group, crate::plots::Quantity::Displacement),
            (&group, crate::plots::Quantity::Energy),
        ],
    );
    figure.panels.push(crate::plots::breakdown::panel(
        "where the excitation work of the window goes (Δ: the second run's difference)",
        &labels,
        &[&a.summary, &b.summary],
    ));
    figure.panels.extend(crate::plots::events::panels(
        &[(labels[0], a), (labels[1], b)],
        period_s,
    ));
    figure.panel_px = (1280, 300);
    let svg = figure.svg().map_err(CliError::Failed)?;
    write_atomic(path, svg.as_bytes())?;
    let png = figure.png().map_err(CliError::Failed)?;
    write_atomic(&path.with_extension("png"), &png)
}

fn opt(x: Option<f64>, scale: f64) -> String {
    x.map(|v| format!("{:.2}", v * scale))
        .unwrap_or_else(|| "—".into())
}

fn print_table(labels: [&str; 2], l: &RunOutput, m: &RunOutput, path: &Path) {
    let mut w = std::io::stdout().lock();
    let (a, b) = (&l.summary, &m.summary);
    let row = |w: &mut std::io::StdoutLock, name: &str, x: f64, y: f64, unit: &str| {
        let d = rel_diff(y, x)
            .map(|d| format!("{:+.2} %", d * 100.0))
            .unwrap_or_else(|| "—".into());
        let _ = writeln!(w, "  {name:<28} {x:>12.4} {y:>12.4}  {d:>9}  {unit}");
    };
    let _ = writeln!(
        w,
        "  {:<28} {:>12} {:>12}  {:>9}",
        "", labels[0], labels[1], "diff"
    );
    row(
        &mut w,
        "generated energy",
        a.generated_energy_j,
        b.generated_energy_j,
        "J",
    );
    if a.control_energy_j != 0.0 || b.control_energy_j != 0.0 {
        row(
            &mut w,
            "control energy drawn",
            a.control_energy_j,
            b.control_energy_j,
            "J",
        );
        row(
            &mut w,
            "net generated energy",
            a.net_generated_energy_j,
            b.net_generated_energy_j,
            "J",
        );
    }
    row(
        &mut w,
        "mean generated power",
        a.mean_generated_power_w,
        b.mean_generated_power_w,
        "W",
    );
    row(
        &mut w,
        "mean absorbed power",
        a.mean_absorbed_power_w,
        b.mean_absorbed_power_w,
        "W",
    );
    row(
        &mut w,
        "buoy amplitude",
        a.buoy_amplitude_m,
        b.buoy_amplitude_m,
        "m",
    );
    row(
        &mut w,
        "flywheel mean speed",
        a.flywheel_mean_speed_rad_s,
        b.flywheel_mean_speed_rad_s,
        "rad/s",
    );
    row(
        &mut w,
        "clutch engaged fraction",
        a.clutch_engaged_fraction,
        b.clutch_engaged_fraction,
        "",
    );
    let _ = writeln!(
        w,
        "  {:<28} {:>12} {:>12}",
        "PTO efficiency %",
        opt(a.pto_efficiency, 100.0),
        opt(b.pto_efficiency, 100.0)
    );
    for (label, s) in labels.iter().zip([a, b]) {
        if let Some(f) = &s.multibody {
            let _ = writeln!(
                w,
                "  {label}: peak rack mesh force {:.1} N, peak gear mesh force {:.1} N, {} mesh impacts, mesh/clutch damping {:.2} J",
                f.peak_rack_mesh_force_n, f.peak_gear_mesh_force_n, f.mesh_impacts, f.coupling_loss_j
            );
            let _ = writeln!(
                w,
                "  {label}: of it, impacts {:.2} J ({} impacts), engagements {:.2} J ({} engagements), teeth that never part {:.2} J",
                f.impact_loss_j,
                f.mesh_impacts,
                f.engagement_loss_j,
                s.clutch_engagements,
                f.continuous_coupling_loss_j
            );
        }
    }
    let _ = writeln!(w, "  wrote {}", path.display());
}
