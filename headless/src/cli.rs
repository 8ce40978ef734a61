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
    /// Run a scenario: writes DIR/summary.json and DIR/timeseries.csv.
    Run {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Which model.
        #[arg(long, value_enum, default_value = "lumped")]
        model: crate::run_cmd::ModelKind,
        /// Override a scenario key, e.g. --set pto.load_coefficient=0.2 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output folder (default out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Hydrodynamic databases.
    Hydro {
        #[command(subcommand)]
        command: HydroCommand,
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
        } => crate::run_cmd::run(&scenario, model, &set, out),
        Command::Hydro {
            command:
                HydroCommand::Inspect {
                    path,
                    omega_rad_s,
                    set,
                },
        } => {
            let json = crate::hydro_cmd::inspect(&path, omega_rad_s, &set)?;
            let text = serde_json::to_string_pretty(&json)
                .map_err(|e| CliError::Failed(format!("cannot format JSON: {e}")))?;
            let mut w = std::io::stdout().lock();
            let _ = writeln!(w, "{text}");
            Ok(())
        }
    }
}
