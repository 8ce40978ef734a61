//! Errors of the hydrodynamic database: every one names the file and, where there is one,
//! the line and what was expected there.

use std::path::PathBuf;

/// Result of the hydro module.
pub type Result<T> = std::result::Result<T, HydroError>;

/// Anything that can be wrong with hydrodynamic input. All of these are the user's input
/// (a file, a path, a parameter), never an internal fault.
#[derive(Debug, thiserror::Error)]
pub enum HydroError {
    /// The file could not be opened or read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// A line of a file does not have the expected form.
    #[error("{path}:{line}: expected {expected}, found {found:?}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What the reader expected there.
        expected: String,
        /// What it found (the line or the token).
        found: String,
    },
    /// The file reads, but its content is not usable (missing DOF, unsorted frequencies…).
    #[error("{path}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A database could not be chosen for the requested buoy.
    #[error("{0}")]
    Resolve(String),
    /// A parameter given to the hydro module is out of its domain.
    #[error("{0}")]
    Parameter(String),
}

impl HydroError {
    pub(crate) fn parse(
        path: &std::path::Path,
        line: usize,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) -> Self {
        Self::Parse {
            path: path.to_path_buf(),
            line,
            expected: expected.into(),
            found: found.into(),
        }
    }

    pub(crate) fn invalid(path: &std::path::Path, message: impl Into<String>) -> Self {
        Self::Invalid {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }
}

/// Reads a whole text file (a file, or a `builtin:` name: see [`crate::builtin`]), mapping
/// the error to [`HydroError::Io`].
pub(crate) fn read_text(path: &std::path::Path) -> Result<String> {
    crate::builtin::read_to_string(path).map_err(|source| HydroError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The entries of a folder (a folder, or a `builtin:` folder), each as `path` joined with
/// its name, mapping the error to [`HydroError::Io`].
pub(crate) fn list_dir(path: &std::path::Path) -> Result<Vec<PathBuf>> {
    crate::builtin::read_dir(path).map_err(|source| HydroError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Whether `path` is a file (or a `builtin:` file).
pub(crate) fn is_file(path: &std::path::Path) -> bool {
    crate::builtin::is_file(path)
}

/// Whether `path` is a folder (or a `builtin:` folder).
pub(crate) fn is_dir(path: &std::path::Path) -> bool {
    crate::builtin::is_dir(path)
}
