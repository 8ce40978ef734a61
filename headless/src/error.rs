//! Errors of the command line and their exit codes.

use std::fmt;

/// A failed command: bad input (exit 2) or anything else (exit 1).
#[derive(Debug)]
pub enum CliError {
    /// The user's input is wrong: a file, a key, a value. Exit code 2.
    BadInput(String),
    /// Something failed that the input does not explain. Exit code 1.
    Failed(String),
    /// The run was stopped by a signal and finished its files (exit code 130 for
    /// SIGINT, 143 for SIGTERM).
    Interrupted {
        /// What was stopped and what was kept.
        message: String,
        /// The exit code.
        code: u8,
    },
}

impl CliError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::BadInput(_) => 2,
            CliError::Failed(_) => 1,
            CliError::Interrupted { code, .. } => *code,
        }
    }

    /// Bad input with a message.
    pub fn bad(message: impl Into<String>) -> Self {
        CliError::BadInput(message.into())
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::BadInput(m) | CliError::Failed(m) => f.write_str(m),
            CliError::Interrupted { message, .. } => f.write_str(message),
        }
    }
}

impl From<twin::hydro::HydroError> for CliError {
    fn from(e: twin::hydro::HydroError) -> Self {
        CliError::BadInput(e.to_string())
    }
}

impl From<twin::run::RunError> for CliError {
    fn from(e: twin::run::RunError) -> Self {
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

impl From<twin::validation::ValidationError> for CliError {
    fn from(e: twin::validation::ValidationError) -> Self {
        if e.is_bad_input() {
            CliError::BadInput(e.to_string())
        } else {
            CliError::Failed(e.to_string())
        }
    }
}

/// Result of a command.
pub type CliResult<T> = Result<T, CliError>;
