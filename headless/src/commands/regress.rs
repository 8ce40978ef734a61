//! `wec regress`: regression cases of the mechanism. Each case (a TOML file,
//! see `twin::regress`) is a scenario with overrides, run in one or both models; its
//! figures of summary.json and its signals are compared with the recorded expectations.
//! The runs go in parallel (`--jobs`, each run single-threaded, so the results are the
//! same whatever the number of jobs); the table, the failure report and the JUnit XML are
//! in case order. `--update` re-records the expectations instead: the case files' values
//! (comments and layout kept) and the reference signal files, printing what changed.
//!
//! Every case is read and checked, scenario and references included, before anything
//! runs: a bad case is exit code 2 without a simulation. A drift, or a run that fails,
//! is exit code 1.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use twin::regress::{self, Case, FigureUpdate, Series, SignalChange};
use twin::run::{self, NoObserver};
use twin::scenario::Scenario;

use crate::error::{CliError, CliResult};
use crate::outputs::{prepare_out_dir, summary_json, write_atomic};
use crate::progress::Progress;
use crate::regress::plot::Overlay;
use crate::regress::report::{self, Outcome, RunReport};

/// The default folder of cases.
pub const DEFAULT_CASES: &str = "tests/regression";

/// `wec regress` arguments.
#[derive(Debug, clap::Args)]
pub struct RegressArgs {
    /// Case files, or folders whose *.toml files (below them) are all cases (default
    /// tests/regression).
    #[arg(value_name = "CASES")]
    pub cases: Vec<PathBuf>,
    /// After an intended change: rewrite the expected values in the case files (comments
    /// and layout kept) and the reference signal files from these runs, and print what
    /// changed.
    #[arg(long, conflicts_with = "junit")]
    pub update: bool,
    /// Write the results as JUnit XML to FILE.
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// Runs at a time (default: the number of CPUs).
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Folder of the report, each run's summary.json and the plots of drifted signals
    /// (default out/regress).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

impl RegressArgs {
    /// Runs the command.
    pub fn run(self) -> CliResult<()> {
        let jobs = match self.jobs {
            Some(0) => return Err(CliError::bad("--jobs 0: expected at least 1 run at a time")),
            Some(n) => n,
            None => std::thread::available_parallelism().map_or(1, usize::from),
        };
        let paths = if self.cases.is_empty() {
            vec![PathBuf::from(DEFAULT_CASES)]
        } else {
            self.cases.clone()
        };
        let suite = Suite::load(&paths, self.update)?;
        let out = self
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("out/regress"));
        if !self.update {
            prepare_out_dir(&out)?;
        }
        if let Some(path) = &self.junit {
            check_junit_path(path)?;
        }
        let start = Instant::now();
        let results = suite.run_all(jobs);
        let _ = writeln!(
            std::io::stderr().lock(),
            "regress: {} runs of {} cases in {:.1} s ({} at a time)",
            suite.jobs.len(),
            suite.cases.len(),
            start.elapsed().as_secs_f64(),
            jobs.min(suite.jobs.len()).max(1)
        );
        if self.update {
            suite.update(&results)
        } else {
            suite.compare(&results, &out, self.junit.as_deref())
        }
    }
}

/// Checks before the runs that the JUnit report can be written at `path`: its folder
/// is created and probed, and `path` is not a folder.
fn check_junit_path(path: &Path) -> CliResult<()> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        prepare_out_dir(parent)
            .map_err(|e| CliError::bad(format!("--junit {}: {e}", path.display())))?;
    }
    if path.is_dir() {
        return Err(CliError::bad(format!(
            "--junit {}: is a folder; expected the report's file name, e.g. {}/junit.xml",
            path.display(),
            path.display()
        )));
    }
    Ok(())
}

/// A case, its scenario and, per model, its reference signals.
struct Loaded {
    case: Case,
    scenario: Scenario,
    references: Vec<Option<Series>>,
}

/// One run: a case and one of its models.
#[derive(Clone, Copy)]
struct Job {
    case: usize,
    model: usize,
}

/// What a run gives back for the comparison.
struct RunData {
    summary: serde_json::Value,
    signals: Option<Series>,
}

/// A run's failure: whether it is the input's fault (exit code 2), and the message.
struct RunFailure {
    bad_input: bool,
    message: String,
}

type RunResult = Result<RunData, RunFailure>;

struct Suite {
    cases: Vec<Loaded>,
    jobs: Vec<Job>,
}

/// The cases below a folder, sorted, named by their path below it without `.toml`.
fn cases_in(dir: &Path, out: &mut Vec<(PathBuf, String)>) -> CliResult<()> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<(PathBuf, String)>) -> CliResult<()> {
        let entries = std::fs::read_dir(dir).map_err(|e| {
            CliError::bad(format!("{}: cannot read the folder: {e}", dir.display()))
        })?;
        let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
        paths.sort();
        for p in paths {
            if p.is_dir() {
                walk(root, &p, out)?;
            } else if p.extension().is_some_and(|e| e == "toml") {
                let rel = p.strip_prefix(root).unwrap_or(&p).with_extension("");
                let name = rel
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect::<Vec<_>>()
                    .join("/");
                out.push((p, name));
            }
        }
        Ok(())
    }
    walk(dir, dir, out)
}

fn bad_all(errors: Vec<String>) -> CliError {
    CliError::BadInput(errors.join("\n"))
}

impl Suite {
    /// Reads and checks every case, its scenario and (unless updating) its references.
    fn load(paths: &[PathBuf], update: bool) -> CliResult<Suite> {
        let mut files = Vec::new();
        for p in paths {
            if p.is_dir() {
                let before = files.len();
                cases_in(p, &mut files)?;
                if files.len() == before {
                    return Err(CliError::bad(format!(
                        "{}: no case files (*.toml) in this folder",
                        p.display()
                    )));
                }
            } else if p.is_file() {
                let name = p
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default();
                files.push((p.clone(), name));
            } else {
                return Err(CliError::bad(format!(
                    "{}: no such case file or folder",
                    p.display()
                )));
            }
        }
        for (i, (p, name)) in files.iter().enumerate() {
            if let Some((q, _)) = files[..i].iter().find(|(_, n)| n == name) {
                return Err(CliError::bad(format!(
                    "two cases are called {name}: {} and {}; give one another file name",
                    q.display(),
                    p.display()
                )));
            }
        }
        let mut errors = Vec::new();
        let mut cases = Vec::new();
        for (path, name) in &files {
            match Self::load_case(path, name, update) {
                Ok(c) => cases.push(c),
                Err(e) => errors.push(e),
            }
        }
        if !errors.is_empty() {
            return Err(bad_all(errors));
        }
        let jobs = cases
            .iter()
            .enumerate()
            .flat_map(|(c, l)| (0..l.case.models.len()).map(move |m| Job { case: c, model: m }))
            .collect();
        Ok(Suite { cases, jobs })
    }

    fn load_case(path: &Path, name: &str, update: bool) -> Result<Loaded, String> {
        let case = Case::load(path, name).map_err(|e| e.to_string())?;
        // The scenario's messages name the file, or the override (`--set key=value`) that
        // the case's [set] gave.
        let scenario = Scenario::load(&case.scenario, &case.overrides)
            .map_err(|e| format!("{}: scenario: {e}", path.display()))?;
        let mut references = Vec::new();
        for m in &case.models {
            let reference = match (&m.signals, update) {
                (Some(set), false) => {
                    let text = std::fs::read_to_string(&set.reference).map_err(|e| {
                        format!(
                            "{}: the reference signals of [{}.signals], {}, cannot be read ({e}); \
                             record them with `wec regress --update {}`",
                            path.display(),
                            m.model,
                            set.reference.display(),
                            path.display()
                        )
                    })?;
                    let of_case = |e: regress::RegressError| format!("{}: {e}", path.display());
                    let series =
                        regress::parse_reference(&set.reference, &text).map_err(of_case)?;
                    regress::check_reference(set, &series).map_err(of_case)?;
                    Some(series)
                }
                _ => None,
            };
            references.push(reference);
        }
        Ok(Loaded {
            case,
            scenario,
            references,
        })
    }

    /// One run, single-threaded.
    fn run_one(&self, job: Job) -> RunResult {
        let loaded = &self.cases[job.case];
        let model = &loaded.case.models[job.model];
        let output =
            run::run(model.model, &loaded.scenario, &mut NoObserver).map_err(|e| RunFailure {
                bad_input: e.is_bad_input(),
                message: e.to_string(),
            })?;
        Ok(RunData {
            summary: summary_json(&output, &loaded.scenario),
            signals: model
                .signals
                .as_ref()
                .map(|set| regress::extract_signals(set, &output)),
        })
    }

    /// Every run, `jobs` at a time, results in job order.
    fn run_all(&self, jobs: usize) -> Vec<RunResult> {
        let next = AtomicUsize::new(0);
        let results: Mutex<Vec<Option<RunResult>>> =
            Mutex::new((0..self.jobs.len()).map(|_| None).collect());
        let progress = Mutex::new(Progress::new(self.jobs.len(), "regress").with_unit("runs"));
        std::thread::scope(|scope| {
            for _ in 0..jobs.min(self.jobs.len()).max(1) {
                scope.spawn(|| loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(job) = self.jobs.get(i) else { break };
                    let r = self.run_one(*job);
                    if let Ok(mut all) = results.lock() {
                        all[i] = Some(r);
                    }
                    if let Ok(mut p) = progress.lock() {
                        p.inc(1);
                    }
                });
            }
        });
        if let Ok(p) = progress.into_inner() {
            p.finish();
        }
        results
            .into_inner()
            .unwrap_or_default()
            .into_iter()
            .map(|r| {
                r.unwrap_or(Err(RunFailure {
                    bad_input: false,
                    message: "the run did not finish (a worker stopped)".into(),
                }))
            })
            .collect()
    }

    /// Runs that failed because of their input, as bad input.
    fn bad_runs(&self, results: &[RunResult]) -> Vec<String> {
        self.jobs
            .iter()
            .zip(results)
            .filter_map(|(job, r)| match r {
                Err(f) if f.bad_input => {
                    let l = &self.cases[job.case];
                    Some(format!(
                        "{}: the {} model cannot run this case: {}",
                        l.case.path.display(),
                        l.case.models[job.model].model,
                        f.message
                    ))
                }
                _ => None,
            })
            .collect()
    }

    fn compare(&self, results: &[RunResult], out: &Path, junit: Option<&Path>) -> CliResult<()> {
        let mut errors = self.bad_runs(results);
        let mut reports = Vec::new();
        let mut summaries = Vec::new();
        for (job, result) in self.jobs.iter().zip(results) {
            let loaded = &self.cases[job.case];
            let case = &loaded.case;
            let model = &case.models[job.model];
            let outcome = match result {
                Err(f) => Outcome::Failed(f.message.clone()),
                Ok(data) => {
                    summaries.push((*job, &data.summary));
                    let figures = regress::compare_figures(case, model, &data.summary);
                    let signals =
                        match (&model.signals, &loaded.references[job.model], &data.signals) {
                            (Some(set), Some(reference), Some(got)) => {
                                regress::compare_signals(set, reference, got)
                            }
                            _ => Ok(Vec::new()),
                        };
                    match (figures, signals) {
                        (Ok(figures), Ok(signals)) => Outcome::Checked {
                            figures,
                            signals,
                            plots: Vec::new(),
                        },
                        (f, s) => {
                            errors.extend(f.err().map(|e| e.to_string()));
                            errors.extend(s.err().map(|e| format!("{}: {e}", case.path.display())));
                            continue;
                        }
                    }
                }
            };
            reports.push(RunReport {
                case: case.name.clone(),
                case_path: case.path.clone(),
                model: model.model,
                outcome,
            });
        }
        if !errors.is_empty() {
            return Err(bad_all(errors));
        }
        for (job, summary) in summaries {
            let dir = self.run_dir(out, job);
            prepare_out_dir(&dir)?;
            remove_stale_plots(&dir)?;
            let text = serde_json::to_string_pretty(summary)
                .map_err(|e| CliError::Failed(format!("cannot format the summary: {e}")))?;
            write_atomic(&dir.join("summary.json"), text.as_bytes())?;
        }
        for (job, r) in self.jobs.iter().zip(reports.iter_mut()) {
            let label = r.label();
            let dir = self.run_dir(out, *job);
            if let Outcome::Checked { signals, plots, .. } = &mut r.outcome {
                for s in signals.iter().filter(|s| !s.pass) {
                    let png = dir.join(format!("{}.png", s.name));
                    write_overlay(&png, &label, s)?;
                    plots.push((s.name.clone(), png));
                }
            }
        }
        let table = report::table(&reports);
        let failures = report::failure_report(&reports);
        let text = format!("{table}\n{failures}");
        write_atomic(&out.join("report.txt"), text.as_bytes())?;
        if let Some(path) = junit {
            if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
                prepare_out_dir(parent)?;
            }
            write_atomic(path, report::junit_xml(&reports).as_bytes())?;
        }
        let mut w = std::io::stdout().lock();
        let _ = write!(w, "{text}");
        let _ = writeln!(w, "report in {}", out.join("report.txt").display());
        let failed = reports.iter().filter(|r| !r.passed()).count();
        if failed > 0 {
            return Err(CliError::Failed(format!(
                "{failed} of {} regression runs failed (report: {})",
                reports.len(),
                out.join("report.txt").display()
            )));
        }
        Ok(())
    }

    fn run_dir(&self, out: &Path, job: Job) -> PathBuf {
        let case = &self.cases[job.case].case;
        out.join(&case.name)
            .join(case.models[job.model].model.name())
    }

    fn update(&self, results: &[RunResult]) -> CliResult<()> {
        let mut errors = self.bad_runs(results);
        let mut lines = Vec::new();
        let mut writes: Vec<(PathBuf, String)> = Vec::new();
        let mut failed = Vec::new();
        let (mut changed_figures, mut changed_files) = (0usize, 0usize);
        for (c, loaded) in self.cases.iter().enumerate() {
            let case = &loaded.case;
            let runs: Vec<(&twin::regress::ModelCase, &RunResult)> = self
                .jobs
                .iter()
                .zip(results)
                .filter(|(j, _)| j.case == c)
                .map(|(j, r)| (&case.models[j.model], r))
                .collect();
            if let Some((m, Err(f))) = runs.iter().find(|(_, r)| r.is_err()) {
                if !f.bad_input {
                    failed.push(format!("{} [{}]: {}", case.name, m.model, f.message));
                }
                continue;
            }
            let mut updates = Vec::new();
            let mut case_lines = Vec::new();
            let mut references = Vec::new();
            for (m, r) in &runs {
                let Ok(data) = r else { continue };
                for f in &m.figures {
                    let got = match regress::lookup_figure(&data.summary, &f.name) {
                        Ok(Some(v)) => v,
                        Ok(None) => {
                            errors.push(format!(
                                "{}:{}: [{}] {} is null in this run's summary: it is not a figure \
                                 of this case",
                                case.path.display(),
                                f.line.unwrap_or(0),
                                m.model,
                                f.name
                            ));
                            continue;
                        }
                        Err(e) => {
                            errors.push(format!(
                                "{}:{}: [{}] {e}",
                                case.path.display(),
                                f.line.unwrap_or(0),
                                m.model
                            ));
                            continue;
                        }
                    };
                    if f.expected.map(f64::to_bits) != Some(got.value.to_bits()) {
                        let show = |v: f64| {
                            if got.integer {
                                format!("{v}")
                            } else {
                                format!("{v:?}")
                            }
                        };
                        case_lines.push(format!(
                            "  {} {}: {} → {}{}",
                            m.model,
                            f.name,
                            f.expected.map_or("(none)".to_string(), show),
                            show(got.value),
                            f.expected
                                .map(|e| format!(" ({:+.3e})", got.value - e))
                                .unwrap_or_default()
                        ));
                        changed_figures += 1;
                    }
                    updates.push(FigureUpdate {
                        key_path: f.key_path.clone(),
                        value: got,
                    });
                }
                if let (Some(set), Some(series)) = (&m.signals, &data.signals) {
                    references.push((set.reference.clone(), series.clone()));
                }
            }
            let text = regress::update_case_text(&case.path, &case.text, &updates)
                .map_err(|e| CliError::Failed(e.to_string()))?;
            if text != case.text {
                lines.push(case.path.display().to_string());
                lines.append(&mut case_lines);
                writes.push((case.path.clone(), text));
                changed_files += 1;
            }
            for (path, series) in references {
                let new_text = regress::reference_csv(&series);
                let old_text = std::fs::read_to_string(&path).ok();
                if old_text.as_deref() == Some(new_text.as_str()) {
                    continue;
                }
                let old = old_text
                    .as_deref()
                    .and_then(|t| regress::parse_reference(&path, t).ok());
                lines.push(format!(
                    "{}{}",
                    path.display(),
                    if old_text.is_none() { " (new)" } else { "" }
                ));
                for (name, change) in regress::signal_changes(old.as_ref(), &series) {
                    let what = match change {
                        SignalChange::Added => "recorded".to_string(),
                        SignalChange::Regridded { old_rows, new_rows } => {
                            format!("re-recorded on a new time grid ({old_rows} → {new_rows} rows)")
                        }
                        SignalChange::Changed { max_change, time_s } => {
                            format!("largest change {max_change:.3e} at t = {time_s:.3} s")
                        }
                        SignalChange::Unchanged => "unchanged".to_string(),
                    };
                    lines.push(format!("  {name}: {what}"));
                }
                writes.push((path, new_text));
                changed_files += 1;
            }
        }
        if !errors.is_empty() {
            return Err(bad_all(errors));
        }
        for (path, text) in &writes {
            write_atomic(path, text.as_bytes())?;
        }
        let mut w = std::io::stdout().lock();
        for l in &lines {
            let _ = writeln!(w, "{l}");
        }
        let _ = writeln!(
            w,
            "updated {changed_figures} figures; rewrote {changed_files} files ({} runs)",
            results.len()
        );
        if !failed.is_empty() {
            return Err(CliError::Failed(format!(
                "these runs failed and their cases were not updated:\n{}",
                failed.join("\n")
            )));
        }
        Ok(())
    }
}

/// Removes the overlay plots a previous comparison left in a run's folder, so none
/// passes for this one's.
fn remove_stale_plots(dir: &Path) -> CliResult<()> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.extension().is_some_and(|x| x == "png" || x == "svg") {
            std::fs::remove_file(&p)
                .map_err(|err| CliError::bad(format!("{}: cannot remove: {err}", p.display())))?;
        }
    }
    Ok(())
}

/// The overlay plot of a drifted signal: `png`, and the SVG beside it.
fn write_overlay(png: &Path, label: &str, s: &twin::regress::SignalResult) -> CliResult<()> {
    let title = format!("{label}: {}", s.name);
    let overlay = Overlay {
        title: &title,
        unit: s.unit,
        time_s: &s.time_s,
        expected: &s.expected,
        got: &s.got,
        time_of_max_s: s.time_of_max_s,
        max_difference: s.max_difference,
        max_tolerance: s.max_tolerance,
    };
    let figure = overlay.figure();
    let bytes = figure.png().map_err(CliError::Failed)?;
    let svg = figure.svg().map_err(CliError::Failed)?;
    write_atomic(png, &bytes)?;
    write_atomic(&png.with_extension("svg"), svg.as_bytes())
}
