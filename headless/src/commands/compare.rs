//! `wec compare`: a scenario through both models, side by side.

use std::io::Write;
use std::path::{Path, PathBuf};

use twin::run::{self, RunOutput};
use twin::scenario::Scenario;

use crate::error::{CliError, CliResult};
use crate::outputs::{prepare_out_dir, summary_json, timeseries_csv, write_atomic};

fn rel_diff(multibody: f64, lumped: f64) -> Option<f64> {
    (lumped != 0.0 && lumped.is_finite() && multibody.is_finite())
        .then(|| (multibody - lumped) / lumped)
}

/// The comparison document.
pub fn compare_json(
    scn: &Scenario,
    lumped: &RunOutput,
    multibody: &RunOutput,
) -> serde_json::Value {
    serde_json::json!({
        "scenario": scn.source.as_ref().map(|p| p.display().to_string()),
        "lumped": summary_json(lumped, scn),
        "multibody": summary_json(multibody, scn),
        "generated_energy_rel_diff": rel_diff(
            multibody.summary.generated_energy_j,
            lumped.summary.generated_energy_j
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

fn write_run(dir: &Path, out: &RunOutput, scn: &Scenario) -> CliResult<()> {
    prepare_out_dir(dir)?;
    write_atomic(&dir.join("timeseries.csv"), timeseries_csv(out).as_bytes())?;
    if !out.mechanism.is_empty() {
        write_atomic(
            &dir.join("mechanism.csv"),
            crate::outputs::mechanism_csv(out).as_bytes(),
        )?;
    }
    let text = serde_json::to_string_pretty(&summary_json(out, scn))
        .map_err(|e| CliError::Failed(format!("cannot format the summary: {e}")))?;
    write_atomic(&dir.join("summary.json"), text.as_bytes())
}

/// Runs both models of a scenario and writes `DIR/compare.json` (and each run in
/// `DIR/lumped/`, `DIR/multibody/`).
pub fn compare(scenario: &Path, set: &[String], out_dir: Option<PathBuf>) -> CliResult<()> {
    let scn = Scenario::load(scenario, set)?;
    let out_dir = out_dir.unwrap_or_else(|| crate::outputs::default_out_dir(scenario, "-compare"));
    prepare_out_dir(&out_dir)?;
    let compare_path = out_dir.join("compare.json");
    if compare_path.exists() {
        std::fs::remove_file(&compare_path).map_err(|e| {
            CliError::bad(format!("{}: cannot replace: {e}", compare_path.display()))
        })?;
    }
    let setup = run::setup(&scn)?;
    let [lumped, multibody] = twin::ModelKind::ALL.map(|kind| {
        let mut hooks = run::scenario_hooks(&setup)?;
        run::run_setup(kind, &setup, hooks.as_mut(), &mut run::NoObserver)
    });
    let (lumped, multibody) = (lumped?, multibody?);
    write_run(&out_dir.join("lumped"), &lumped, &scn)?;
    write_run(&out_dir.join("multibody"), &multibody, &scn)?;
    let json = compare_json(&scn, &lumped, &multibody);
    let text = serde_json::to_string_pretty(&json)
        .map_err(|e| CliError::Failed(format!("cannot format the comparison: {e}")))?;
    write_atomic(&compare_path, text.as_bytes())?;
    print_table(&lumped, &multibody, &compare_path);
    Ok(())
}

fn opt(x: Option<f64>, scale: f64) -> String {
    x.map(|v| format!("{:.2}", v * scale))
        .unwrap_or_else(|| "—".into())
}

fn print_table(l: &RunOutput, m: &RunOutput, path: &Path) {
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
        "", "lumped", "multibody", "diff"
    );
    row(
        &mut w,
        "generated energy",
        a.generated_energy_j,
        b.generated_energy_j,
        "J",
    );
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
    if let Some(f) = &b.multibody {
        let _ = writeln!(
            w,
            "  multibody: peak rack mesh force {:.1} N, peak gear mesh force {:.1} N, {} mesh impacts, mesh/clutch damping {:.2} J",
            f.peak_rack_mesh_force_n, f.peak_gear_mesh_force_n, f.mesh_impacts, f.coupling_loss_j
        );
    }
    let _ = writeln!(w, "  wrote {}", path.display());
}
