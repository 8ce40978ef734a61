//! `wec optimize SCENARIO --param KEY --range A..B`: the value of one scenario key in
//! [A, B] that maximises (or, `--minimize`, minimises) a figure of the run's summary, by
//! Brent's bounded search ([`twin::search`]) to 10⁻³ relative, the bounds evaluated too.
//! Prints the optimum as JSON and writes it to `DIR/optimum.json`. The database is
//! prepared once for the search (and per draft, when the key changes the buoy's mass).

use std::io::Write;
use std::path::{Path, PathBuf};

use serde_json::json;
use twin::run::{self, Preparations, RunError};
use twin::scenario::Scenario;
use twin::search::{maximise_bounded, minimise_bounded, ScalarOptions};
use twin::sweep::figures;
use twin::ModelKind;

use crate::commands::sweep::FiguresUntilSignal;
use crate::error::{CliError, CliResult};
use crate::fit_cache::DiskFitCache;
use crate::interrupt::Interrupt;
use crate::outputs::prepare_out_dir;

/// `wec optimize`'s arguments.
#[derive(Debug, clap::Args)]
pub struct OptimizeArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
    /// The dotted scenario key to vary, e.g. pto.load_coefficient.
    #[arg(long, value_name = "KEY")]
    param: String,
    /// The interval searched, A..B (A < B), e.g. 0.05..1.0.
    #[arg(long, value_name = "A..B")]
    range: String,
    /// Which model: lumped or multibody.
    #[arg(long, default_value = "lumped", value_parser = super::model_kind)]
    model: ModelKind,
    /// Override a scenario key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// The summary figure to optimise, by its summary.json name (nested ones with dots).
    #[arg(long, default_value = figures::POWER_FIGURE)]
    figure: String,
    /// Minimise the figure instead of maximising it.
    #[arg(long)]
    minimize: bool,
    /// Output folder (default out/<scenario name>-optimize).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// The interval of `--range A..B`.
fn parse_range(s: &str) -> CliResult<(f64, f64)> {
    let bad = |m: &str| CliError::bad(format!("--range {s:?}: {m}"));
    let (a, b) = s
        .split_once("..")
        .ok_or_else(|| bad("expected A..B, e.g. 0.05..1.0"))?;
    let num = |t: &str| {
        t.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| bad(&format!("{t:?} is not a number")))
    };
    let (a, b) = (num(a)?, num(b)?);
    if a >= b {
        return Err(bad("A must be below B"));
    }
    Ok((a, b))
}

impl OptimizeArgs {
    /// Runs the search.
    pub fn run(self) -> CliResult<()> {
        let (lo, hi) = parse_range(&self.range)?;
        let columns = figures::columns(&[self.model]);
        if !columns.contains(&self.figure) {
            return Err(CliError::bad(format!(
                "--figure {}: not a figure of a {} run's summary; the figures are {}",
                self.figure,
                self.model,
                columns.join(", ")
            )));
        }
        let load = |x: f64| -> CliResult<Scenario> {
            let mut set = self.set.clone();
            set.push(format!("{}={x:?}", self.param));
            Ok(Scenario::load(&self.scenario, &set)?)
        };
        // Both ends must make valid scenarios (an unknown key fails here).
        load(lo)?;
        load(hi)?;
        let out_dir = self
            .out
            .clone()
            .unwrap_or_else(|| crate::outputs::default_out_dir(&self.scenario, "-optimize"));
        prepare_out_dir(&out_dir)?;
        let cache = DiskFitCache::from_env();
        let preparations = Preparations::new(&cache);
        let interrupt = Interrupt::install().unwrap_or_else(|_| Interrupt::never());
        let figure = self.figure.clone();
        let model = self.model;
        let mut objective = |x: f64| -> CliResult<f64> {
            let scn = load(x)?;
            let out = run::run_prepared(
                model,
                &scn,
                &preparations,
                &mut FiguresUntilSignal(&interrupt),
            )
            .map_err(|e| match e {
                RunError::Interrupted { .. } => CliError::Interrupted {
                    message: format!("search stopped by {}", interrupt.name()),
                    code: interrupt.received().unwrap_or(130),
                },
                other => {
                    CliError::Failed(format!("the run at {} = {x} failed: {other}", self.param))
                }
            })?;
            figures::flatten(&out.summary)
                .into_iter()
                .find(|(k, _)| *k == figure)
                .and_then(|(_, v)| v.as_f64())
                .ok_or_else(|| {
                    CliError::Failed(format!(
                        "the run at {} = {x} has no value of {figure}",
                        self.param
                    ))
                })
        };
        let options = ScalarOptions {
            evaluate_bounds: true,
            absolute_tolerance: 1e-9 * (hi - lo),
            ..ScalarOptions::default()
        };
        let found = if self.minimize {
            minimise_bounded(&mut objective, lo, hi, options)?
        } else {
            maximise_bounded(&mut objective, lo, hi, options)?
        };
        let doc = json!({
            "scenario": self.scenario.display().to_string(),
            "model": self.model.name(),
            "set": self.set,
            "param": self.param,
            "range": [lo, hi],
            "figure": self.figure,
            "goal": if self.minimize { "minimum" } else { "maximum" },
            "relative_tolerance": options.relative_tolerance,
            "best": { "value": found.x, "figure": found.value },
            "at_bound": found.x == lo || found.x == hi,
            "evaluations": found.evaluations,
            "points": found.points.iter().map(|(x, v)| json!({ "value": x, "figure": v })).collect::<Vec<_>>(),
        });
        let text = serde_json::to_string_pretty(&doc)
            .map_err(|e| CliError::Failed(format!("cannot format JSON: {e}")))?;
        let path: &Path = &out_dir.join("optimum.json");
        crate::outputs::write_atomic(path, text.as_bytes())?;
        let mut w = std::io::stdout().lock();
        let _ = writeln!(w, "{text}");
        Ok(())
    }
}
