//! `wec run`: a scenario through a model, to `summary.json` and `timeseries.csv`.
//!
//! Outputs are written to temporary names and renamed into place only when the run has
//! finished, summary last, so a folder never holds a half-written result presented as
//! complete.

use std::io::Write;
use std::path::{Path, PathBuf};

use twin::run::{self, RunError, RunOutput};
use twin::scenario::Scenario;
use twin::signals::{MECHANISM_SIGNALS, SAMPLE_COLUMNS};
use twin::ModelKind;

use crate::error::{CliError, CliResult};

impl From<RunError> for CliError {
    fn from(e: RunError) -> Self {
        if e.is_bad_input() {
            CliError::BadInput(e.to_string())
        } else {
            CliError::Failed(e.to_string())
        }
    }
}

impl From<twin::setup::SetupError> for CliError {
    fn from(e: twin::setup::SetupError) -> Self {
        CliError::BadInput(e.to_string())
    }
}

impl From<twin::scenario::ScenarioError> for CliError {
    fn from(e: twin::scenario::ScenarioError) -> Self {
        CliError::BadInput(e.to_string())
    }
}

fn io_err(path: &Path, e: std::io::Error) -> CliError {
    CliError::BadInput(format!("{}: cannot write: {e}", path.display()))
}

/// Writes `bytes` to `path` through a temporary file in the same folder.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> CliResult<()> {
    let tmp = path.with_extension("partial");
    let mut f = std::fs::File::create(&tmp).map_err(|e| io_err(&tmp, e))?;
    f.write_all(bytes).map_err(|e| io_err(&tmp, e))?;
    f.sync_all().map_err(|e| io_err(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| io_err(path, e))?;
    Ok(())
}

/// The multibody model's mechanism signals at each sample (mechanism.csv), columns
/// `time_s` and [`MECHANISM_SIGNALS`].
pub fn mechanism_csv(out: &RunOutput) -> String {
    let mut s = String::from("time_s");
    for sig in &MECHANISM_SIGNALS {
        s.push(',');
        s.push_str(sig.name);
    }
    s.push('\n');
    for (sample, m) in out.samples.iter().zip(&out.mechanism) {
        s.push_str(&format!("{}", sample.time_s));
        for v in m.values() {
            s.push_str(&format!(",{v}"));
        }
        s.push('\n');
    }
    s
}

/// The CSV text of a run's samples.
pub fn timeseries_csv(out: &RunOutput) -> String {
    let mut s = String::with_capacity(out.samples.len() * 200);
    s.push_str(&SAMPLE_COLUMNS.join(","));
    s.push('\n');
    for row in &out.samples {
        let vals = row.values();
        for (i, v) in vals.iter().enumerate() {
            if i > 0 {
                s.push(',');
            }
            // Shortest representation that round-trips.
            s.push_str(&format!("{v}"));
        }
        s.push('\n');
    }
    s
}

/// The summary.json document: the summary, plus provenance.
pub fn summary_json(out: &RunOutput, scenario: &Scenario) -> serde_json::Value {
    let mut v = serde_json::to_value(&out.summary).unwrap_or(serde_json::Value::Null);
    if let Some(obj) = v.as_object_mut() {
        obj.insert(
            "scenario".into(),
            serde_json::json!(scenario.source.as_ref().map(|p| p.display().to_string())),
        );
        obj.insert("hydro_database".into(), serde_json::json!(out.hydro_source));
        obj.insert(
            "radiation".into(),
            serde_json::to_value(&out.radiation).unwrap_or(serde_json::Value::Null),
        );
        obj.insert(
            "wec_version".into(),
            serde_json::json!(env!("CARGO_PKG_VERSION")),
        );
    }
    v
}

/// Prepares an output folder: creates it, and checks it can be written.
pub fn prepare_out_dir(dir: &Path) -> CliResult<()> {
    std::fs::create_dir_all(dir).map_err(|e| {
        CliError::bad(format!(
            "{}: cannot create the output folder: {e}",
            dir.display()
        ))
    })?;
    let probe = dir.join(".wec-write-probe");
    std::fs::write(&probe, b"").map_err(|e| {
        CliError::bad(format!(
            "{}: the output folder is not writable: {e}",
            dir.display()
        ))
    })?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}

/// Runs a scenario and writes its outputs, with the MCAP recording.
pub fn run(
    scenario: &Path,
    model: ModelKind,
    set: &[String],
    out_dir: Option<PathBuf>,
) -> CliResult<()> {
    run_recorded(scenario, model, set, out_dir, true)
}

/// Runs a scenario and writes its outputs; with `record`, also `DIR/run.mcap` (streamed
/// as the run goes, see [`crate::record`]). Ctrl-C stops the run and keeps its data
/// (exit code 130).
pub fn run_recorded(
    scenario: &Path,
    model: ModelKind,
    set: &[String],
    out_dir: Option<PathBuf>,
    record: bool,
) -> CliResult<()> {
    let scn = Scenario::load(scenario, set)?;
    let out_dir = out_dir.unwrap_or_else(|| {
        let stem = scenario
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "run".into());
        PathBuf::from("out").join(stem)
    });
    prepare_out_dir(&out_dir)?;
    // A previous complete result must not pass for this run's if this run fails.
    let summary_path = out_dir.join("summary.json");
    if summary_path.exists() {
        std::fs::remove_file(&summary_path).map_err(|e| io_err(&summary_path, e))?;
    }
    crate::record::remove_stale(&out_dir)?;
    let interrupt = crate::interrupt::Interrupt::install().unwrap_or_else(|e| {
        eprintln!("warning: {e}; Ctrl-C will not keep the run's data");
        crate::interrupt::Interrupt::never()
    });
    let mut observer =
        crate::record::RunObserver::start(&scn, model.name(), &out_dir, record, interrupt)?;
    let output = match run::run(model, &scn, &mut observer) {
        Ok(output) => output,
        Err(e) => return Err(observer.abandon(&out_dir, e)),
    };
    let csv_path = out_dir.join("timeseries.csv");
    write_atomic(&csv_path, timeseries_csv(&output).as_bytes())?;
    if !output.mechanism.is_empty() {
        write_atomic(
            &out_dir.join("mechanism.csv"),
            mechanism_csv(&output).as_bytes(),
        )?;
    }
    let json = summary_json(&output, &scn);
    let recording = observer.finish(&json)?;
    let text = serde_json::to_string_pretty(&json)
        .map_err(|e| CliError::Failed(format!("cannot format the summary: {e}")))?;
    write_atomic(&summary_path, text.as_bytes())?;
    print_summary(&output, &out_dir);
    if let Some(p) = recording {
        let _ = writeln!(std::io::stdout().lock(), "  recorded {}", p.display());
    }
    Ok(())
}

fn pct(x: Option<f64>) -> String {
    x.map(|v| format!("{:.1} %", v * 100.0))
        .unwrap_or_else(|| "—".into())
}

fn print_summary(out: &RunOutput, dir: &Path) {
    // A closed stdout (`| head`) must not turn a finished run into a failure.
    let mut w = std::io::stdout().lock();
    let s = &out.summary;
    let _ = writeln!(
        w,
        "{} model: {:.1} s simulated in {:.3} s ({:.0}× real time), {} steps, {} events",
        s.model,
        s.sim_time_s,
        s.wall_time_s,
        s.sim_time_s / s.wall_time_s.max(1e-9),
        s.steps,
        s.events
    );
    let _ = writeln!(
        w,
        "  window {:.1}–{:.1} s",
        s.window_start_s, s.window_end_s
    );
    let _ = writeln!(
        w,
        "  generated energy {:.2} J, mean power {:.3} W (absorbed {:.3} W, available {:.3} W)",
        s.generated_energy_j,
        s.mean_generated_power_w,
        s.mean_absorbed_power_w,
        s.available_power_w
    );
    let _ = writeln!(
        w,
        "  buoy amplitude {:.4} m, wave amplitude {:.4} m, ratio {}",
        s.buoy_amplitude_m,
        s.wave_amplitude_m,
        pct(s.amplitude_ratio)
    );
    let _ = writeln!(
        w,
        "  capture width ratio {}, PTO efficiency {}, overall {}, heave-mode {}",
        pct(s.capture_width_ratio),
        pct(s.pto_efficiency),
        pct(s.overall_efficiency),
        pct(s.heave_efficiency)
    );
    let _ = writeln!(
        w,
        "  flywheel {:.2} rad/s mean, clutch engaged {:.1} % of the window",
        s.flywheel_mean_speed_rad_s,
        s.clutch_engaged_fraction * 100.0
    );
    let a = &s.energy_audit;
    let _ = writeln!(
        w,
        "  energy audit: excitation {:.2} J = brake {:.2} + friction {:.2} + radiated {:.2} + drag {:.2} + stored {:.2}; residual {:.2e} J ({:.2e})",
        a.excitation_work_j, a.brake_j, a.friction_j, a.radiated_j, a.drag_j, a.stored_change_j, a.residual_j, a.residual_fraction
    );
    let _ = writeln!(
        w,
        "  wrote {}/summary.json and timeseries.csv",
        dir.display()
    );
}
