//! Argument parsing and dispatch.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::error::{CliError, CliResult};

/// wec-twin: a digital twin of a wave energy converter with a mechanical power take-off.
#[derive(Debug, Parser)]
#[command(name = "wec", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a scenario: writes DIR/summary.json, DIR/timeseries.csv and DIR/run.mcap.
    Run {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Which model: lumped or multibody.
        #[arg(long, default_value = "lumped", value_parser = crate::commands::model_kind)]
        model: twin::ModelKind,
        /// Override a scenario key, e.g. --set pto.load_coefficient=0.2 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output folder (default out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Do not write the MCAP recording (DIR/run.mcap).
        #[arg(long)]
        no_record: bool,
        /// Live view: --live [--rate R] [--live-port P].
        #[command(flatten)]
        live: crate::live::LiveArgs,
    },
    /// Follow a running rig: the lumped twin estimates its state and parameters from its
    /// measured channels (an unscented Kalman filter), flags faults and forecasts its
    /// power; writes DIR/follow.csv, DIR/summary.json and DIR/follow.mcap.
    Follow {
        /// The measurements: a recording (*.mcap, `wec run`'s or a rig logger's with the
        /// signal names), a CSV (columns and units from --channels), or a rig logger's
        /// line stream, tcp://HOST:PORT (CSV with its header first, or JSON lines).
        source: PathBuf,
        /// The twin's scenario (TOML): geometry, wave components, prior parameters.
        #[arg(long)]
        scenario: PathBuf,
        /// Override a scenario key (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Column map (TOML): which columns hold which signals, their units, noise σ and
        /// rates (module docs of `wec follow`).
        #[arg(long)]
        channels: Option<PathBuf>,
        /// Forecast horizon (s): the twin's motion and power that far ahead, every 10 s,
        /// scored against what then arrives (0: none).
        #[arg(long = "forecast-s", default_value_t = 0.0)]
        forecast_s: f64,
        /// Output folder (default out/<source name>-follow).
        #[arg(long)]
        out: Option<PathBuf>,
        /// A CSV still being written: wait this long (s) for it to grow at its end before
        /// taking the data as ended (0: its end is the end). A TCP stream: the time to
        /// connect and the time without data after which it is taken as stalled and
        /// ended (0: 10 s).
        #[arg(long = "wait-s", default_value_t = 0.0)]
        wait_s: f64,
        /// Live view: --live [--rate R] [--live-port P] (measured and estimated side by
        /// side, alarms as events).
        #[command(flatten)]
        live: crate::live::LiveArgs,
    },
    /// Run a scenario through both models: writes DIR/compare.json (both summaries and the
    /// relative differences) and each run in DIR/lumped/, DIR/multibody/.
    Compare {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Override a scenario key (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Compare one model with itself under these overrides instead of the two models
        /// (repeatable; e.g. --against control.inertia.enabled=false).
        #[arg(long = "against", value_name = "KEY=VALUE")]
        against: Vec<String>,
        /// The model of an --against comparison.
        #[arg(long, default_value = "lumped", value_parser = crate::commands::model_kind)]
        model: twin::ModelKind,
        /// Output folder (default out/<scenario name>-compare).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Print what an MCAP recording holds: channels, schemas, message counts, time range,
    /// metadata. A file cut short is read up to its last complete chunk (exit code 2).
    Inspect {
        /// The recording (e.g. out/ch3-case2/run.mcap).
        file: PathBuf,
    },
    /// Render a run offscreen to an H.264 MP4 (optionally PNG frames, a HUD, two runs
    /// side by side).
    Render(crate::commands::render::RenderArgs),
    /// The demo: chapter-3 case 2 run, its plots and a 20 s video into demo-output/.
    Demo(crate::commands::demo::DemoArgs),
    /// The study's figures of a run folder or a sweep folder (results.csv), PNG and SVG,
    /// into DIR/plots/.
    Plot(crate::commands::plot::PlotArgs),
    /// Regenerate the mechanism's visual meshes (assets/meshes/*.obj).
    #[command(hide = true)]
    Meshes(crate::commands::meshes::MeshesArgs),
    /// Run regression cases (tests/regression by default) and compare their figures and
    /// signals with the recorded expectations: a table, a failure report with plots in
    /// DIR (default out/regress), exit code 1 on any drift; --update re-records them.
    Regress(crate::commands::regress::RegressArgs),
    /// Run a sweep file's grid of scenarios in parallel: DIR/results.csv (one row per
    /// run), DIR/optima.csv (the best load of each combination), DIR/summary.json;
    /// resumable, shardable (--shard K/N, then `wec sweep merge`).
    Sweep(crate::commands::sweep::SweepArgs),
    /// Search one scenario key within a range for the best value of a summary figure
    /// (mean generated power by default): prints and writes DIR/optimum.json.
    Optimize(crate::commands::optimize::OptimizeArgs),
    /// Hydrodynamic databases.
    Hydro {
        #[command(subcommand)]
        command: HydroCommand,
    },
    /// Reproduce the study's tank tests (MODEL.md §5) in both models side by side:
    /// writes DIR/validation.md, DIR/validation.json and SVG plots; with --calibrate, C_d
    /// and the mechanism's losses are first fitted within admissible bounds
    /// (DIR/calibrated.toml); with --experiments, the plan of the tests that would
    /// identify them (DIR/experiments.json, DIR/experiments.md).
    Validate {
        /// Which model: lumped, multibody or both.
        #[arg(long, default_value = "both", value_parser = crate::commands::validate::model_choice)]
        model: crate::commands::validate::ModelChoice,
        /// Fit C_d, the mesh efficiency, the guide friction and the clutch drag to every
        /// quantitative observation (lumped model, both flywheel hypotheses, profiles);
        /// without it the scenario files' values are used as they are.
        #[arg(long)]
        calibrate: bool,
        /// Also write DIR/experiments.json and DIR/experiments.md: the standard tests
        /// that would identify each parameter (spin-down, free decay, tilt, two loads),
        /// simulated at the values in use, with their expected signals, sensitivities and
        /// the sensor resolutions needed, and the clutch drag recovered from the
        /// simulated spin-down.
        #[arg(long)]
        experiments: bool,
        /// Override a key of every protocol scenario, e.g. --set simulation.dt_s=0.0025
        /// (repeatable); with --calibrate an override of a fitted key holds it fixed. The
        /// keys the protocol sets (loads, masses, waves) cannot be overridden.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output folder (default out/validation).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

#[derive(Debug, Subcommand)]
enum HydroCommand {
    /// Print the coefficients of a database at one frequency as JSON.
    Inspect {
        /// A WAMIT file root (ROOT.1, ROOT.3, ROOT.hst), a WAMIT .out report, a folder of
        /// generated databases (resolved by the buoy's draft), or a scenario file (the
        /// database it resolves to, after the --set overrides).
        path: PathBuf,
        /// Wave frequency in rad/s (default: a scenario's regular-wave frequency).
        #[arg(long = "omega")]
        omega_rad_s: Option<f64>,
        /// Override a scenario key (with a scenario), or for a bare database one of
        /// buoy.radius_m, buoy.mass_kg, water.density_kg_m3, water.depth_m (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
}

/// Runs the command line and maps the outcome to an exit code.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

fn run(cli: Cli) -> CliResult<()> {
    match cli.command {
        Command::Run {
            scenario,
            model,
            set,
            out,
            no_record,
            live,
        } => crate::commands::run::run_live(&scenario, model, &set, out, !no_record, Some(&live)),
        Command::Compare {
            scenario,
            set,
            against,
            model,
            out,
        } => crate::commands::compare::compare(&scenario, &set, &against, model, out),
        Command::Follow {
            source,
            scenario,
            set,
            channels,
            forecast_s,
            out,
            wait_s,
            live,
        } => crate::commands::follow::run(&crate::commands::follow::FollowArgs {
            source,
            scenario,
            set,
            channels,
            forecast_s,
            out,
            wait_s,
            live: Some(live),
        }),
        Command::Inspect { file } => crate::commands::inspect::run(&file),
        Command::Validate {
            model,
            calibrate,
            experiments,
            set,
            out,
        } => crate::commands::validate::run(&model.0, calibrate, experiments, &set, out),
        Command::Render(args) => args.run(),
        Command::Demo(args) => args.run(),
        Command::Plot(args) => args.run(),
        Command::Meshes(args) => args.run(),
        Command::Regress(args) => args.run(),
        Command::Sweep(args) => args.run(),
        Command::Optimize(args) => args.run(),
        Command::Hydro {
            command:
                HydroCommand::Inspect {
                    path,
                    omega_rad_s,
                    set,
                },
        } => {
            let json = crate::commands::hydro::inspect(&path, omega_rad_s, &set)?;
            let text = serde_json::to_string_pretty(&json)
                .map_err(|e| CliError::Failed(format!("cannot format JSON: {e}")))?;
            let mut w = std::io::stdout().lock();
            let _ = writeln!(w, "{text}");
            Ok(())
        }
    }
}
