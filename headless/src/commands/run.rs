//! `wec run`: a scenario through a model, to `summary.json` and `timeseries.csv`.
//!
//! Outputs are written to temporary names and renamed into place only when the run has
//! finished, summary last, so a folder never holds a half-written result presented as
//! complete.

use std::io::Write;
use std::path::{Path, PathBuf};

use twin::run::{self, RunOutput};
use twin::scenario::Scenario;
use twin::ModelKind;

use crate::error::{CliError, CliResult};
use crate::outputs::{io_err, prepare_out_dir, summary_json, write_atomic};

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
    run_live(scenario, model, set, out_dir, record, None)
}

/// [`run_recorded`], also served live to Foxglove when `live` asks (`crate::live`).
pub fn run_live(
    scenario: &Path,
    model: ModelKind,
    set: &[String],
    out_dir: Option<PathBuf>,
    record: bool,
    live: Option<&crate::live::LiveArgs>,
) -> CliResult<()> {
    let scn = Scenario::load(scenario, set)?;
    let out_dir = out_dir.unwrap_or_else(|| crate::outputs::default_out_dir(scenario, ""));
    // Everything that can be checked before the run is: the output folder can be
    // written, the database, the radiation fit, the controllers and the model can be
    // made. Bad input leaves a previous run's files as they were.
    prepare_out_dir(&out_dir)?;
    let cache = crate::fit_cache::DiskFitCache::from_env();
    let preparations = run::Preparations::new(&cache);
    let setup = preparations.setup(&scn)?;
    // The scenario's controllers under its timed changes (`[[changes]]`) and the live
    // ones: as `run::scenario_hooks`, with the changes' journal kept.
    let controllers = twin::control::hooks_for(&setup).map_err(run::RunError::Model)?;
    let mut hooks = twin::changes::Timed::new(&scn, controllers);
    let journal = hooks.journal();
    let mut built = run::build(model, &setup)?;
    twin::changes::check_declared(&scn, built.declared_actuators(), model.name())?;
    // A previous result must not pass for this run's if this run fails.
    clear_previous(&out_dir)?;
    let interrupt = crate::interrupt::Interrupt::install().unwrap_or_else(|e| {
        eprintln!("warning: {e}; Ctrl-C will not keep the run's data");
        crate::interrupt::Interrupt::never()
    });
    let mut observer =
        crate::record::RunObserver::start(&scn, model.name(), &out_dir, record, interrupt.clone())?;
    observer.follow(journal.clone());
    let mut live = match live.filter(|l| l.live) {
        Some(args) => Some(crate::live::LiveServer::bind(
            args,
            &scn,
            crate::record::mechanism_for(&scn)?,
            hooks.requests(built.declared_actuators(), model.name()),
            journal.clone(),
            interrupt,
        )?),
        None => None,
    };
    // As `run::run_prepared`, with the model made before the folder was cleared.
    let wall = std::time::Instant::now();
    let result = match live.as_mut() {
        Some(server) => run::drive(
            built.as_mut(),
            &setup,
            &mut hooks,
            &mut crate::live::Both(&mut observer, server),
        ),
        None => run::drive(built.as_mut(), &setup, &mut hooks, &mut observer),
    };
    // The writer threads write the samples' files: the wall time covers them.
    observer.catch_up();
    let result = result.map(|mut output| {
        output.summary.wall_time_s = wall.elapsed().as_secs_f64();
        output
    });
    let output = match result {
        Ok(output) => output,
        Err(e) => return Err(observer.abandon(&out_dir, e)),
    };
    let changes = journal.all();
    let (recording, summary) = write_outputs(&out_dir, &scn, &output, &mut observer, &changes)?;
    let live_changes = changes
        .iter()
        .any(|c| c.origin == twin::changes::Origin::Live);
    if live_changes {
        write_changes(&out_dir, &changes)?;
    }
    print_summary(&output, &out_dir);
    if live_changes {
        let _ = writeln!(
            std::io::stdout().lock(),
            "  wrote {} (the session's changes as [[changes]] tables)",
            out_dir.join(CHANGES_FILE).display()
        );
    }
    if let Some(p) = recording {
        let _ = writeln!(std::io::stdout().lock(), "  recorded {}", p.display());
    }
    if let Some(server) = live {
        server.finish(&summary);
    }
    Ok(())
}

/// The changes a run's scenario took (its `[[changes]]` and the live ones) as a
/// scenario's `[[changes]]` tables: `DIR/changes.toml`. Added to the scenario as run (in
/// place of its own `[[changes]]`), they replay the session.
fn write_changes(out_dir: &Path, changes: &[twin::changes::Applied]) -> CliResult<()> {
    let mut text = String::from(
        "# The changes of a wec run --live session, at the steps they acted at: put these\n\
         # [[changes]] tables in the scenario as run (instead of its own) to replay it.\n",
    );
    for c in changes {
        text.push('\n');
        text.push_str(&c.change.to_toml());
    }
    write_atomic(&out_dir.join(CHANGES_FILE), text.as_bytes())
}

/// The session's changes, written by a live run that had some.
pub const CHANGES_FILE: &str = "changes.toml";

/// The files of a run in its folder: those of a finished run, and those a failed one
/// leaves (`*.incomplete.*`); the recording's are `crate::record`'s.
pub const RUN_FILES: [&str; 10] = [
    "summary.json",
    CHANGES_FILE,
    "timeseries.csv",
    "mechanism.csv",
    "sensors.csv",
    "events.csv",
    "summary.incomplete.json",
    "timeseries.incomplete.csv",
    "mechanism.incomplete.csv",
    "sensors.incomplete.csv",
];

/// Removes the files a previous run left in `out_dir` (created if missing), so that
/// they cannot pass for this run's if it fails.
fn clear_previous(out_dir: &Path) -> CliResult<()> {
    prepare_out_dir(out_dir)?;
    for name in RUN_FILES {
        let path = out_dir.join(name);
        if path.exists() {
            std::fs::remove_file(&path).map_err(|e| io_err(&path, e))?;
        }
    }
    crate::record::remove_stale(out_dir)
}

/// Writes a finished run's files into `out_dir`: timeseries.csv, mechanism.csv and
/// events.csv (a model with a mechanism), the recording `observer` has made (finished
/// with the summary), and summary.json last. Returns the recording's path.
fn write_outputs(
    out_dir: &Path,
    scn: &Scenario,
    output: &RunOutput,
    observer: &mut crate::record::RunObserver,
    changes: &[twin::changes::Applied],
) -> CliResult<(Option<PathBuf>, serde_json::Value)> {
    // The observer streamed the CSVs while the run went on.
    observer.finish_csv()?;
    crate::outputs::write_events(out_dir, output)?;
    let mut json = summary_json(output, scn);
    if !changes.is_empty() {
        if let Some(obj) = json.as_object_mut() {
            obj.insert("changes".into(), crate::record::changes_json(changes));
        }
    }
    let recording = observer.finish(&json)?;
    let text = serde_json::to_string_pretty(&json)
        .map_err(|e| CliError::Failed(format!("cannot format the summary: {e}")))?;
    write_atomic(&out_dir.join("summary.json"), text.as_bytes())?;
    Ok((recording, json))
}

/// Writes a run made elsewhere (the Python package's `Run.save`) into `out_dir` as
/// `wec run` does: the same files, summary.json last; with `record`, `run.mcap` made from
/// the run's samples after the run (the messages a recording streamed during the run
/// would hold, the changes `changes` it took among them, each before the first sample
/// after it acted, as `wec run` records them). summary.json carries the changes as `wec
/// run` writes them. Returns the recording's path.
pub fn save_run(
    scn: &Scenario,
    model: ModelKind,
    output: &RunOutput,
    out_dir: &Path,
    record: bool,
    changes: &[twin::changes::Applied],
) -> CliResult<Option<PathBuf>> {
    clear_previous(out_dir)?;
    let mut observer = crate::record::RunObserver::start(
        scn,
        model.name(),
        out_dir,
        record,
        crate::interrupt::Interrupt::never(),
    )?;
    let journal = twin::changes::Journal::default();
    observer.follow(journal.clone());
    let mut next = 0;
    for (k, sample) in output.samples.iter().enumerate() {
        // A change acted at the start of a step: the samples after it show it.
        while let Some(c) = changes.get(next).filter(|c| c.change.at_s < sample.time_s) {
            journal.push(c.clone());
            next += 1;
        }
        if !run::Observer::sample_with_mechanism(&mut observer, sample, output.mechanism.get(k)) {
            if let Some(e) = observer.recording_error() {
                return Err(e);
            }
        }
    }
    write_outputs(out_dir, scn, output, &mut observer, changes).map(|(recording, _)| recording)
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
    let mut terms = format!(
        "brake {:.2} + friction {:.2} + radiated {:.2} + drag {:.2}",
        a.brake_j, a.friction_j, a.radiated_j, a.drag_j
    );
    for (name, j) in [
        ("guide", a.guide_friction_j),
        ("mesh", a.mesh_friction_j),
        ("clutch drag", a.clutch_drag_j),
        ("bearings", a.bearing_drag_j),
        ("coupling damping", a.coupling_j),
        ("end-stops", a.end_stop_j),
    ] {
        if j != 0.0 {
            terms.push_str(&format!(" + {name} {j:.2}"));
        }
    }
    let input = if a.control_work_j != 0.0 {
        format!(
            "excitation {:.2} J + control {:.2} J",
            a.excitation_work_j, a.control_work_j
        )
    } else {
        format!("excitation {:.2} J", a.excitation_work_j)
    };
    let _ = writeln!(
        w,
        "  energy audit: {input} = {terms} + stored {:.2}; residual {:.2e} J ({:.2e})",
        a.stored_change_j, a.residual_j, a.residual_fraction
    );
    let _ = writeln!(
        w,
        "  wrote {}/summary.json and timeseries.csv",
        dir.display()
    );
}
