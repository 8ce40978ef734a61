//! `wec sweep`: the runs of a sweep file in parallel, into `DIR/results.csv` (one row per
//! run, in the sweep's order whatever `--jobs`), `DIR/optima.csv` (the best load of each
//! combination, with a `pto.load_coefficient` axis) and `DIR/summary.json` (the sweep,
//! counts, wall time, the cost of the runs); `wec sweep merge` joins shards.
//!
//! Every finished run is kept at once as `DIR/rows/NNNNN.json` (written atomically), so
//! an interrupted sweep (Ctrl-C, a killed job) goes on where it stopped when run again
//! with the same folder. Each row carries the SHA-256 of its run's identity (model and
//! scenario as run): a folder whose rows are of another sweep (the sweep file, its base
//! scenario or its axes changed) is refused, never mixed. The databases are prepared
//! once per sweep (one per buoy draft), in parallel, and their radiation fits come from
//! the disk cache ([`crate::fit_cache`]) when it has them.

mod merge;
mod pool;
mod store;

use std::collections::{BTreeMap, HashSet};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::json;
use twin::run::{self, Observer, PreparationKey, Preparations, RunError, Sample};
use twin::scenario::Scenario;
use twin::sweep::expand::run_identity;
use twin::sweep::figures::{self, csv_field, POWER_FIGURE};
use twin::sweep::optima::{self, Group, LOAD_KEY};
use twin::sweep::{Run, Shard, Sweep, SweepError, Value};
use twin::ModelKind;

use crate::error::{CliError, CliResult};
use crate::fit_cache::{sha256_hex, DiskFitCache};
use crate::interrupt::Interrupt;
use crate::outputs::{prepare_out_dir, write_atomic};
use crate::progress::Progress;
use store::{Cost, Manifest, Row, StoredOptimum};

/// `wec sweep SWEEP.toml …` or `wec sweep merge DIR… --out DIR`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    command: Option<SweepCommand>,
    /// The sweep file (TOML, `format = 1`; e.g. assets/sweeps/thesis-grid.toml).
    #[arg(required = true)]
    sweep: Option<PathBuf>,
    /// Output folder (default out/<sweep name>, out/<sweep name>-shard-K-of-N with --shard).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Runs at a time (default: the number of cores). Results do not depend on it.
    #[arg(long)]
    jobs: Option<usize>,
    /// Run every grid point with this model instead of the sweep file's models.
    #[arg(long, value_parser = super::model_kind)]
    model: Option<ModelKind>,
    /// Run only shard K of N (1 ≤ K ≤ N): the runs numbered i with i mod N = K − 1.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
}

#[derive(Debug, clap::Subcommand)]
enum SweepCommand {
    /// Join the folders of a sweep's shards into one with its results.csv (refuses shards
    /// of different sweeps, overlapping shards and missing rows).
    Merge {
        /// The shards' output folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// The merged folder.
        #[arg(long)]
        out: PathBuf,
    },
}

impl SweepArgs {
    /// Runs the command.
    pub fn run(self) -> CliResult<()> {
        match self.command {
            Some(SweepCommand::Merge { dirs, out }) => merge::merge(&dirs, &out),
            None => {
                let Some(path) = self.sweep else {
                    return Err(CliError::bad("wec sweep: give a sweep file"));
                };
                sweep(
                    &path,
                    self.out,
                    self.jobs,
                    self.model,
                    self.shard.as_deref(),
                    None,
                )
            }
        }
    }
}

fn bad(e: SweepError) -> CliError {
    CliError::BadInput(e.to_string())
}

/// The default number of jobs: the cores the process may use.
fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// An observer that stops a run when a signal came (the run's output keeps its samples).
pub struct StopOnSignal<'a>(pub &'a Interrupt);

impl Observer for StopOnSignal<'_> {
    fn sample(&mut self, _sample: &Sample) -> bool {
        self.0.received().is_none()
    }
}

/// The same for a run whose summary alone is used (a sweep's runs, a search's): no
/// sample is computed or kept.
pub struct FiguresUntilSignal<'a>(pub &'a Interrupt);

impl Observer for FiguresUntilSignal<'_> {
    fn keeps_samples(&self) -> bool {
        false
    }
    fn reads_samples(&self) -> bool {
        false
    }
    fn go_on(&mut self) -> bool {
        self.0.received().is_none()
    }
}

/// A run with its scenario and identity.
struct Planned {
    run: Run,
    scenario: Scenario,
    hash: String,
}

/// What the runs cost, for summary.json.
#[derive(Default)]
struct Totals {
    runs: usize,
    cost: Cost,
}

impl Totals {
    fn add(&mut self, c: &Cost) {
        self.runs += 1;
        self.cost.prepare_s += c.prepare_s;
        self.cost.simulate_s += c.simulate_s;
        self.cost.output_s += c.output_s;
    }

    fn json(&self) -> serde_json::Value {
        let n = self.runs.max(1) as f64;
        json!({
            "runs": self.runs,
            "total_s": {
                "prepare": self.cost.prepare_s,
                "simulate": self.cost.simulate_s,
                "output": self.cost.output_s,
            },
            "per_run_s": {
                "prepare": self.cost.prepare_s / n,
                "simulate": self.cost.simulate_s / n,
                "output": self.cost.output_s / n,
            },
        })
    }
}

/// Expands a sweep: every run's scenario (an error is bad input) and identity.
fn expand(sweep: &Sweep, jobs: usize) -> CliResult<Vec<Planned>> {
    let n = sweep.len();
    let f = |i: usize| -> Result<Planned, SweepError> {
        let run = sweep.run(i);
        let scenario = sweep.scenario(&run, None)?;
        let hash = sha256_hex(run_identity(run.model, &scenario).as_bytes());
        Ok(Planned {
            run,
            scenario,
            hash,
        })
    };
    let out = pool::map(jobs, n, &f, &|| false, &mut |_, _| {});
    out.into_iter()
        .map(|r| match r {
            Some(Ok(p)) => Ok(p),
            Some(Err(e)) => Err(bad(e)),
            None => Err(CliError::Failed("a run was not expanded".into())),
        })
        .collect()
}

/// Prepares (in parallel) the database of every preparation key the runs `pending` need.
fn prepare_all(
    planned: &[Planned],
    pending: &[usize],
    sweep: &Sweep,
    preparations: &Preparations,
    jobs: usize,
) -> CliResult<()> {
    let mut seen: HashSet<PreparationKey> = HashSet::new();
    let mut firsts = Vec::new();
    for &i in pending {
        let key = PreparationKey::of(&planned[i].scenario).map_err(CliError::from)?;
        if seen.insert(key) {
            firsts.push(i);
        }
    }
    let f = |j: usize| preparations.get(&planned[firsts[j]].scenario).map(|_| ());
    let results = pool::map(jobs, firsts.len(), &f, &|| false, &mut |_, _| {});
    for (j, r) in results.into_iter().enumerate() {
        if let Some(Err(e)) = r {
            let p = &planned[firsts[j]];
            return Err(CliError::bad(format!(
                "{}: run {} ({}): {e}",
                sweep.source.display(),
                p.run.index,
                sweep.describe(&p.run)
            )));
        }
    }
    Ok(())
}

/// Runs one planned run and writes its row; `None` when a signal stopped it.
fn run_one(
    p: &Planned,
    keys_cells: Vec<String>,
    preparations: &Preparations,
    interrupt: &Interrupt,
    dir: &Path,
) -> CliResult<Option<Row>> {
    let t0 = Instant::now();
    let mut cost = Cost::default();
    let result = match preparations
        .setup(&p.scenario)
        .map_err(RunError::from)
        .and_then(|setup| run::scenario_hooks(&setup).map(|h| (setup, h)))
    {
        Ok((setup, mut hooks)) => {
            let t1 = Instant::now();
            cost.prepare_s = (t1 - t0).as_secs_f64();
            let r = run::run_setup(
                p.run.model,
                &setup,
                hooks.as_mut(),
                &mut FiguresUntilSignal(interrupt),
            );
            cost.simulate_s = t1.elapsed().as_secs_f64();
            r
        }
        Err(e) => Err(e),
    };
    let t2 = Instant::now();
    let (figures, error) = match result {
        Ok(out) => (
            figures::flatten(&out.summary)
                .into_iter()
                .map(|(k, v)| (k, figures::cell(&v)))
                .collect(),
            None,
        ),
        Err(RunError::Interrupted { .. }) => return Ok(None),
        Err(e) => (BTreeMap::new(), Some(e.to_string())),
    };
    let mut row = Row {
        format: store::FORMAT,
        run: p.run.index,
        model: p.run.model.name().to_string(),
        hash: p.hash.clone(),
        values: keys_cells,
        figures,
        error,
        cost,
    };
    row.cost.output_s = t2.elapsed().as_secs_f64();
    store::write_record(&store::row_path(dir, p.run.index), &row)?;
    row.cost.output_s = t2.elapsed().as_secs_f64();
    Ok(Some(row))
}

/// Removes a file if it is there.
fn remove_stale(path: &Path) -> CliResult<()> {
    if path.exists() {
        std::fs::remove_file(path)
            .map_err(|e| CliError::bad(format!("{}: cannot remove: {e}", path.display())))?;
    }
    Ok(())
}

/// `wec sweep SWEEP.toml [--out DIR] [--jobs N] [--model M] [--shard K/N]`. `interrupt`
/// is the flag that stops it; `None` installs the process's Ctrl-C and SIGTERM handlers
/// once the runs are about to start (an embedding that handles its own signals, like
/// the Python package, passes its flag).
pub fn sweep(
    path: &Path,
    out: Option<PathBuf>,
    jobs: Option<usize>,
    model: Option<ModelKind>,
    shard: Option<&str>,
    interrupt: Option<&Interrupt>,
) -> CliResult<()> {
    let wall = Instant::now();
    let mut sweep = Sweep::load(path).map_err(bad)?;
    if let Some(m) = model {
        sweep = sweep.with_models(vec![m]);
    }
    let shard = match shard {
        Some(s) => s.parse::<Shard>().map_err(bad)?,
        None => Shard::ALL,
    };
    let jobs = jobs.unwrap_or_else(default_jobs);
    if jobs == 0 {
        return Err(CliError::bad("--jobs 0: give at least 1 job"));
    }
    sweep.check_keys().map_err(bad)?;
    let planned = expand(&sweep, jobs)?;
    let expand_s = wall.elapsed().as_secs_f64();
    let manifest = manifest_of(path, &sweep, &planned);
    let dir = out.unwrap_or_else(|| default_dir(path, shard));
    prepare_out_dir(&dir)?;
    let mut rows = store::existing_rows(&dir, &manifest)?;
    let finished_before = rows.keys().filter(|&&i| shard.contains(i)).count();
    for name in ["results.csv", "optima.csv", "summary.json"] {
        remove_stale(&dir.join(name))?;
    }
    manifest.write(&dir)?;
    let pending: Vec<usize> = (0..sweep.len())
        .filter(|&i| shard.contains(i) && !rows.contains_key(&i))
        .collect();

    let cache = DiskFitCache::from_env();
    let preparations = Preparations::new(&cache);
    let t_prep = Instant::now();
    prepare_all(&planned, &pending, &sweep, &preparations, jobs)?;
    let prepare_s = t_prep.elapsed().as_secs_f64();

    let interrupt = interrupt_flag(interrupt);
    let t_runs = Instant::now();
    let mut progress = Progress::new(pending.len(), "sweep").with_unit("runs");
    let f = |j: usize| {
        let p = &planned[pending[j]];
        let cells = p.run.values.iter().map(Value::cell).collect();
        run_one(p, cells, &preparations, &interrupt, &dir)
    };
    let stop = || interrupt.received().is_some();
    let outcomes = pool::map(jobs, pending.len(), &f, &stop, &mut |_, _| progress.inc(1));
    progress.finish();
    let runs_s = t_runs.elapsed().as_secs_f64();
    let mut totals = Totals::default();
    for o in outcomes.into_iter().flatten() {
        if let Some(row) = o? {
            totals.add(&row.cost);
            rows.insert(row.run, row);
        }
    }
    let in_shard = rows.keys().filter(|&&i| shard.contains(i)).count();
    let shard_total = (0..sweep.len()).filter(|&i| shard.contains(i)).count();
    let failed = failures(&rows);
    let mut summary = json!({
        "sweep": path.display().to_string(),
        "scenario": sweep.scenario.display().to_string(),
        "models": manifest.models,
        "set": sweep.set.iter().map(|(k, v, _)| format!("{k}={}", v.toml_literal())).collect::<Vec<_>>(),
        "axes": sweep.axes,
        "pairs": sweep.pairs,
        "replicates": sweep.replicates,
        "sweep_hash": manifest.sweep_hash,
        "shard": shard.to_string(),
        "jobs": jobs,
        "counts": {
            "runs": sweep.len(),
            "in_shard": shard_total,
            "finished": in_shard,
            "finished_before": finished_before,
            "run_now": totals.runs,
            "failed": failed.len(),
        },
        "failed": failed,
        "preparations": preparations_json(&preparations, &cache),
        "cost": totals.json(),
        "phases_s": { "expand": expand_s, "prepare": prepare_s, "runs": runs_s },
        "complete": false,
    });
    if let Some(code) = interrupt.received() {
        let message = format!(
            "sweep stopped by {}: {in_shard} of {shard_total} runs finished, kept in {}; \
             run the same command again to go on",
            interrupt.name(),
            dir.join("rows").display()
        );
        return Err(stopped(&mut summary, wall, &dir, message, code));
    }
    let mut w = std::io::stdout().lock();
    if shard == Shard::ALL {
        write_atomic(
            &dir.join("results.csv"),
            store::results_csv(&manifest, &rows).as_bytes(),
        )?;
        let t_opt = Instant::now();
        if let Some(report) = optimum_loads(
            &sweep,
            &manifest,
            &rows,
            &preparations,
            &interrupt,
            &dir,
            jobs,
        )? {
            summary["optima"] = json!({
                "groups": report.groups,
                "refined_now": report.refined_now,
                "evaluations": report.evaluations,
                "wall_s": t_opt.elapsed().as_secs_f64(),
            });
            if let Some(code) = interrupt.received() {
                let message = format!(
                    "sweep stopped by {} while refining the optimum loads; every run is in {}/results.csv; \
                     run the same command again to finish optima.csv",
                    interrupt.name(),
                    dir.display()
                );
                return Err(stopped(&mut summary, wall, &dir, message, code));
            }
        }
    }
    summary["complete"] = json!(true);
    summary["preparations"] = preparations_json(&preparations, &cache);
    summary["wall_time_s"] = json!(wall.elapsed().as_secs_f64());
    store::write_json(&dir.join("summary.json"), &summary)?;
    let done = Done {
        in_shard,
        run_now: totals.runs,
        finished_before,
        wall_s: wall.elapsed().as_secs_f64(),
    };
    report_done(&mut w, path, shard, &dir, jobs, &done, &failed)
}

/// A sweep stopped by a signal: its summary.json written with the time so far (marked
/// incomplete), and the error that says what was kept.
fn stopped(
    summary: &mut serde_json::Value,
    wall: Instant,
    dir: &Path,
    message: String,
    code: u8,
) -> CliError {
    summary["wall_time_s"] = json!(wall.elapsed().as_secs_f64());
    if let Err(e) = store::write_json(&dir.join("summary.json"), summary) {
        return e;
    }
    CliError::Interrupted { message, code }
}

/// The default output folder of a sweep file (of one shard of it).
fn default_dir(path: &Path, shard: Shard) -> PathBuf {
    let suffix = if shard == Shard::ALL {
        String::new()
    } else {
        format!("-shard-{}-of-{}", shard.k, shard.n)
    };
    crate::outputs::default_out_dir(path, &suffix)
}

/// The manifest of a sweep's planned runs (what a resumed sweep must match).
fn manifest_of(path: &Path, sweep: &Sweep, planned: &[Planned]) -> Manifest {
    let keys: Vec<String> = sweep.columns();
    let figure_columns = figures::columns(&sweep.models);
    let run_hashes: Vec<String> = planned.iter().map(|p| p.hash.clone()).collect();
    Manifest {
        format: store::FORMAT,
        sweep_hash: Manifest::hash_of(&keys, &figure_columns, &run_hashes),
        sweep: path.display().to_string(),
        scenario: sweep.scenario.display().to_string(),
        models: sweep.models.iter().map(|m| m.name().to_string()).collect(),
        keys,
        figures: figure_columns,
        axes: json!({ "axes": sweep.axes, "pairs": sweep.pairs, "replicates": sweep.replicates }),
        runs: sweep.len(),
        run_hashes,
    }
}

/// The flag that stops the sweep: the caller's, or the process's Ctrl-C and SIGTERM
/// handlers installed now.
fn interrupt_flag(interrupt: Option<&Interrupt>) -> Interrupt {
    match interrupt {
        Some(flag) => flag.clone(),
        None => Interrupt::install().unwrap_or_else(|e| {
            eprintln!(
                "warning: {e}; Ctrl-C will stop the sweep without keeping the runs in progress"
            );
            Interrupt::never()
        }),
    }
}

/// The failed runs of the rows, for summary.json: `{ run, error }` each.
fn failures(rows: &BTreeMap<usize, Row>) -> Vec<serde_json::Value> {
    rows.values()
        .filter_map(|r| {
            r.error
                .as_ref()
                .map(|e| json!({ "run": r.run, "error": e }))
        })
        .collect()
}

/// What a finished sweep (or shard) counted.
struct Done {
    in_shard: usize,
    run_now: usize,
    finished_before: usize,
    wall_s: f64,
}

/// The closing lines of a finished sweep, and its error when runs failed.
fn report_done(
    w: &mut impl Write,
    path: &Path,
    shard: Shard,
    dir: &Path,
    jobs: usize,
    done: &Done,
    failed: &[serde_json::Value],
) -> CliResult<()> {
    let _ = writeln!(
        w,
        "sweep {}: {} runs ({} now, {} finished before) in {:.2} s with {jobs} jobs",
        if shard == Shard::ALL {
            path.display().to_string()
        } else {
            format!("{} shard {shard}", path.display())
        },
        done.in_shard,
        done.run_now,
        done.finished_before,
        done.wall_s,
    );
    if shard == Shard::ALL {
        let optima = if dir.join("optima.csv").exists() {
            " and optima.csv"
        } else {
            ""
        };
        let _ = writeln!(w, "  wrote {}/results.csv{optima}", dir.display());
    } else {
        let _ = writeln!(
            w,
            "  rows in {}; join the shards with `wec sweep merge DIR… --out DIR`",
            dir.join("rows").display()
        );
    }
    if !failed.is_empty() {
        return Err(CliError::Failed(format!(
            "{} of {} runs failed (their rows have empty figures; see {}/summary.json), first: run {}",
            failed.len(),
            done.in_shard,
            dir.display(),
            failed[0]["run"]
        )));
    }
    Ok(())
}

/// The preparations made, for summary.json.
fn preparations_json(preparations: &Preparations, cache: &DiskFitCache) -> serde_json::Value {
    let mut list: Vec<serde_json::Value> = preparations
        .prepared()
        .iter()
        .map(|p| {
            json!({
                "database": p.database.source,
                "draft_m": p.key.draft_m(),
                "fits_from_cache": p.fits_stored,
            })
        })
        .collect();
    list.sort_by_key(|v| v["database"].as_str().unwrap_or("").to_string());
    let (hits, misses) = cache.counts();
    json!({
        "made": list.len(),
        "databases": list,
        "fit_cache": cache.dir().map(|d| d.display().to_string()),
        "fit_cache_hits": hits,
        "fit_cache_misses": misses,
    })
}

/// What the optimum-load phase did.
struct OptimaReport {
    groups: usize,
    refined_now: usize,
    evaluations: usize,
}

/// optima.csv: for each combination of the model and the other keys, the grid's best
/// load and the refined best (`None` without a load axis).
fn optimum_loads(
    sweep: &Sweep,
    manifest: &Manifest,
    rows: &BTreeMap<usize, Row>,
    preparations: &Preparations,
    interrupt: &Interrupt,
    dir: &Path,
    jobs: usize,
) -> CliResult<Option<OptimaReport>> {
    let power = |i: usize| -> Option<f64> {
        rows.get(&i)
            .and_then(|r| r.figures.get(POWER_FIGURE))
            .and_then(|c| c.parse::<f64>().ok())
    };
    let Some(groups) = optima::groups(sweep, &power) else {
        return Ok(None);
    };
    let group_hash = |g: &Group| {
        let mut text = format!(
            "wec-sweep-optimum-1\n{}\n{}\n",
            optima::RELATIVE_TOLERANCE,
            POWER_FIGURE
        );
        for p in &g.points {
            text.push_str(&manifest.run_hashes[p.run]);
            text.push('\n');
        }
        sha256_hex(text.as_bytes())
    };
    let mut lines: Vec<Option<String>> = vec![None; groups.len()];
    for (n, path) in store::numbered_files(&dir.join("optima"))? {
        let stored: Option<StoredOptimum> = std::fs::read_to_string(&path)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
        if let Some(s) = stored {
            if n < groups.len() && s.group == n && s.hash == group_hash(&groups[n]) {
                lines[n] = Some(s.line);
            }
        }
    }
    let pending: Vec<usize> = (0..groups.len()).filter(|&g| lines[g].is_none()).collect();
    let mut progress = Progress::new(pending.len(), "optima").with_unit("combinations");
    let f = |j: usize| -> CliResult<Option<(String, usize)>> {
        let g = &groups[pending[j]];
        let Some((best, _)) = g.bracket() else {
            let line = optimum_line(g, None);
            return Ok(Some((line, 0)));
        };
        let run = sweep.run(best.run);
        let mut stopped = false;
        let mut power_at = |x: f64| -> Result<f64, ()> {
            match run_at_load(sweep, &run, x, preparations, interrupt) {
                AtLoad::Power(p) => Ok(p),
                AtLoad::Interrupted => {
                    stopped = true;
                    Err(())
                }
                // A load the model cannot run at is no optimum.
                AtLoad::Failed => Ok(f64::NEG_INFINITY),
            }
        };
        let optimum = match g.refine(&mut power_at) {
            Ok(o) => o,
            Err(()) => return Ok(None),
        };
        if stopped {
            return Ok(None);
        }
        let evaluations = optimum.map_or(0, |o| o.evaluations);
        let line = optimum_line(g, optimum.as_ref());
        store::write_record(
            &store::optimum_path(dir, pending[j]),
            &StoredOptimum {
                format: store::FORMAT,
                group: pending[j],
                hash: group_hash(g),
                line: line.clone(),
            },
        )?;
        Ok(Some((line, evaluations)))
    };
    let stop = || interrupt.received().is_some();
    let results = pool::map(jobs, pending.len(), &f, &stop, &mut |_, _| progress.inc(1));
    progress.finish();
    let mut report = OptimaReport {
        groups: groups.len(),
        refined_now: 0,
        evaluations: 0,
    };
    for (j, r) in results.into_iter().enumerate() {
        if let Some(Some((line, evals))) = r.transpose()? {
            lines[pending[j]] = Some(line);
            report.refined_now += 1;
            report.evaluations += evals;
        }
    }
    if interrupt.received().is_some() || lines.iter().any(Option::is_none) {
        return Ok(Some(report));
    }
    let mut csv = String::from("model");
    for k in optima::other_keys(sweep) {
        csv.push(',');
        csv.push_str(&csv_field(&k));
    }
    csv.push_str(",grid_best_load_coefficient,grid_best_power_w,best_load_coefficient,best_power_w,evaluations\n");
    for line in lines.into_iter().flatten() {
        csv.push_str(&line);
        csv.push('\n');
    }
    write_atomic(&dir.join("optima.csv"), csv.as_bytes())?;
    Ok(Some(report))
}

/// A line of optima.csv.
fn optimum_line(g: &Group, o: Option<&optima::Optimum>) -> String {
    let mut s = csv_field(g.model.name());
    for v in &g.values {
        s.push(',');
        s.push_str(&csv_field(&v.cell()));
    }
    match o {
        Some(o) => s.push_str(&format!(
            ",{},{},{},{},{}",
            o.grid_best_load_coefficient,
            o.grid_best_power_w,
            o.best_load_coefficient,
            o.best_power_w,
            o.evaluations
        )),
        None => s.push_str(",,,,,0"),
    }
    s
}

/// What a run at another load gave.
enum AtLoad {
    /// Its mean generated power.
    Power(f64),
    /// It failed (the model could not run there).
    Failed,
    /// A signal stopped it.
    Interrupted,
}

/// The mean generated power of a run at another load.
fn run_at_load(
    sweep: &Sweep,
    run: &Run,
    load: f64,
    preparations: &Preparations,
    interrupt: &Interrupt,
) -> AtLoad {
    let Ok(scn) = sweep.scenario(run, Some((LOAD_KEY, &Value::Float(load)))) else {
        return AtLoad::Failed;
    };
    match run::run_prepared(
        run.model,
        &scn,
        preparations,
        &mut FiguresUntilSignal(interrupt),
    ) {
        Ok(out) => AtLoad::Power(out.summary.mean_generated_power_w),
        Err(RunError::Interrupted { .. }) => AtLoad::Interrupted,
        Err(_) => AtLoad::Failed,
    }
}
