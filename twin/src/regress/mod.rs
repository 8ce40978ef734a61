//! Regression cases of users' mechanism changes (`wec regress`): the case format, the
//! comparison of a run's figures and signals with the expectations, and the rewriting of
//! the expectations after an intended change. Pure: no simulation and no file writing
//! here (the command runs the cases and writes); only the case file and its reference
//! signals are read.
//!
//! A case file (TOML, `format = 1`) names a scenario (a path relative to the case file,
//! or a `builtin:` name), `--set`-style overrides in `[set]` (dotted keys; the path keys
//! `frame.urdf`, `buoy.hydro_database`, `wave.elevation_csv` relative to the case file),
//! the models, and for each model the expected figures of summary.json (dotted names,
//! e.g. `energy_audit.residual_j`) with their tolerances and optional signal checks
//! against a stored reference CSV:
//!
//! ```toml
//! format = 1
//! scenario = "../../assets/scenarios/thesis/ch3-case2.toml"
//! models = ["lumped", "multibody"]
//!
//! [set]
//! simulation.duration_s = 20.0
//! pto.backlash_m = 0.001
//!
//! [tolerance]                 # for the figures that give none
//! rel = 1e-6
//!
//! [multibody.figures]
//! generated_energy_j = 80.94136117760418
//! energy_audit.residual_j = { value = -1.0813, abs = 1e-4 }
//! clutch_engagements = { value = 4, abs = 0 }
//!
//! [multibody.signals]
//! reference = "ch3-case2.multibody.csv"   # default <case>.<model>.csv
//! every = 10                              # keep every 10th output sample
//! rack_mesh_up_force_n = { rms = 0.01, max = 0.1 }
//! ```
//!
//! A figure passes when |got − expected| ≤ max(abs, rel × |expected|) (either bound that
//! is given); a signal when the RMS and the largest absolute difference from the
//! reference, over the reference's samples, are within `rms` and `max` (in the signal's
//! unit).

mod case;
mod figures;
mod reference;
mod update;

use std::fmt;
use std::path::{Path, PathBuf};

pub use case::{Case, Figure, ModelCase, SignalCheck, SignalSet, SignalTable, Tolerance, FORMAT};
pub use figures::{compare_figures, lookup_figure, FigureResult, FigureValue};
pub use reference::{
    check_reference, compare_signals, extract_signals, parse_reference, reference_csv,
    signal_changes, Series, SignalChange, SignalResult,
};
pub use update::{update_case_text, FigureUpdate};

/// A case that cannot be run or compared as written: the file (and line) and what was
/// expected. Always the user's input (exit code 2).
#[derive(Debug, Clone, PartialEq)]
pub struct RegressError {
    /// The case or reference file.
    pub path: PathBuf,
    /// The line in it, when one is to blame.
    pub line: Option<usize>,
    /// What is wrong and what was expected.
    pub message: String,
}

impl RegressError {
    pub(crate) fn new(path: &Path, line: Option<usize>, message: impl Into<String>) -> Self {
        Self {
            path: path.to_path_buf(),
            line,
            message: message.into(),
        }
    }
}

impl fmt::Display for RegressError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{l}: {}", self.path.display(), self.message),
            None => write!(f, "{}: {}", self.path.display(), self.message),
        }
    }
}

impl std::error::Error for RegressError {}

/// Result of the regression functions.
pub type Result<T> = std::result::Result<T, RegressError>;
