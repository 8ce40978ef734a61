//! Sweeps of the design space: a sweep file (TOML, `format = 1`) names a base scenario,
//! the models, overrides for every run, axes of values and optionally pairings; it
//! expands into runs in one deterministic order. Pure: no simulation, no files besides
//! the sweep file and the scenarios it loads. The command line (`wec sweep`) runs them.
//!
//! ```toml
//! format = 1
//! scenario = "builtin:scenarios/thesis/ch3-case2.toml"  # or a path relative to this file
//! models = ["lumped"]                  # optional; lumped, multibody or both
//!
//! [set]                                # optional: overrides of every run
//! "simulation.duration_s" = 40.0
//!
//! [axes]                               # dotted scenario keys, in the order written
//! "buoy.mass_kg" = [78.0, 178.0, 278.0]
//! "wave.height_m" = { from = 0.05, to = 0.2, step = 0.05 }
//! "pto.load_coefficient" = { from = 0.1, to = 1.0, count = 10 }
//!
//! [pairs]                              # optional: each grid point runs under each
//! "control.inertia.enabled" = [true, false]   # pairing j, every key at its j-th value
//!
//! [replicates]                         # optional, one key: every grid point and pairing
//! "buoy.initial_position_m" = [0.0, 1e-6, 2e-6]   # runs again at each value
//! ```
//!
//! Runs are numbered from 0: the model varies slowest, then the axes in the order
//! written (the last fastest), then the pairing, then the replicate. See [`file`] for the
//! values an axis takes, [`expand`] for the runs, shards and their identities, [`figures`]
//! for the results' columns and [`optima`] for the best load of each combination.
//!
//! Replicates are not a design axis: they repeat every run under a small perturbation
//! (a micrometre of start position, say) to show how far a chaotic run's figures spread
//! — a multibody run with gear backlash — where a smooth one does not move. Each
//! replicate is a run of its own (its scenario, and so its identity, carries the value);
//! results.csv gives the key its column after the axes and pair keys, named
//! `replicate:KEY` ([`file::REPLICATE_PREFIX`]), so whatever reads the table (`wec
//! plot`, pandas, a merged shard) tells a replicate from an axis by the table alone;
//! summary.json and sweep.json carry the table as `replicates`. A replicates table with
//! more than one key, an empty list or a key the scenario does not have is bad input
//! naming the file, the line and the key.

pub mod expand;
pub mod figures;
pub mod file;
pub mod optima;

use std::path::PathBuf;

use crate::scenario::ScenarioError;

pub use expand::{Run, Shard};
pub use file::{Axis, Pairs, Sweep, Value};

/// Why a sweep file is wrong. Every variant is the user's input (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The file could not be read.
    #[error("{}: cannot read the sweep file: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// A key of the sweep file is missing, unknown or wrong.
    #[error("{origin}{}: {key}: {message}", line.map(|l| format!(":{l}")).unwrap_or_default())]
    Invalid {
        /// The sweep file.
        origin: String,
        /// 1-based line of the key, when known.
        line: Option<usize>,
        /// The key (`axes."buoy.mass_kg"`, `models`, …).
        key: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A run's scenario is wrong (an axis key the scenario does not have, a value out of
    /// its range).
    #[error("{origin}{}: {what}: {source}", line.map(|l| format!(":{l}")).unwrap_or_default())]
    Scenario {
        /// The sweep file.
        origin: String,
        /// 1-based line of the key that brought the value, when known.
        line: Option<usize>,
        /// Which key or run.
        what: String,
        /// The scenario's error.
        source: Box<ScenarioError>,
    },
    /// A shard is not `K/N` with 1 ≤ K ≤ N.
    #[error("--shard {given:?}: {message}")]
    Shard {
        /// As given.
        given: String,
        /// What was expected.
        message: String,
    },
}

/// Result of this module.
pub type Result<T> = std::result::Result<T, SweepError>;
