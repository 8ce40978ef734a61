//! Why a validation could not be carried out.

use crate::run::RunError;
use crate::scenario::ScenarioError;
use crate::waves::WaveError;

/// Why a validation could not be carried out.
#[derive(Debug, thiserror::Error)]
pub enum ValidationError {
    /// A run of the protocol failed.
    #[error(transparent)]
    Run(#[from] RunError),
    /// A scenario of the protocol (with the overrides) is wrong.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A wave computation is wrong.
    #[error(transparent)]
    Wave(#[from] WaveError),
    /// An override names a key the protocol sets itself.
    #[error("--set {key}: {reason}")]
    ReservedKey {
        /// The key.
        key: String,
        /// Why it cannot be overridden.
        reason: String,
    },
    /// A scenario of the protocol is not a regular wave.
    #[error("{scenario}: the validation protocol needs a regular wave")]
    NotRegular {
        /// The scenario file.
        scenario: String,
    },
    /// An identification test cannot be run with the values given.
    #[error("{key}: {reason}")]
    BadExperiment {
        /// The scenario key.
        key: String,
        /// Why.
        reason: String,
    },
    /// A run produced no value for a figure the protocol needs.
    #[error("{run}: the run gave no {figure}")]
    MissingFigure {
        /// Which run.
        run: String,
        /// Which figure.
        figure: String,
    },
}

impl ValidationError {
    /// Whether the error is the user's input (exit code 2).
    pub fn is_bad_input(&self) -> bool {
        match self {
            ValidationError::Run(e) => e.is_bad_input(),
            ValidationError::Scenario(_)
            | ValidationError::Wave(_)
            | ValidationError::ReservedKey { .. }
            | ValidationError::NotRegular { .. }
            | ValidationError::BadExperiment { .. } => true,
            ValidationError::MissingFigure { .. } => false,
        }
    }
}

/// Result of a validation step.
pub type Result<T> = std::result::Result<T, ValidationError>;
