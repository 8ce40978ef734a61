//! Why a scenario could not be read, and the helpers that shape its messages.

use std::path::PathBuf;

/// Why a scenario could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{}: cannot read the scenario file: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The text is not valid TOML.
    #[error("{origin}{}: not valid TOML: {message}", line_part(*line))]
    Syntax {
        /// The file, or `<scenario>`.
        origin: String,
        /// 1-based line of the error, when the parser gives one.
        line: Option<usize>,
        /// What the parser said.
        message: String,
    },
    /// A `--set` override is malformed.
    #[error("{origin}: --set {text:?}: {message}")]
    Override {
        /// The file, or `<scenario>`.
        origin: String,
        /// The override as given.
        text: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A key is unknown, has the wrong type, is missing, or has a value out of range.
    #[error("{}{key}: {message}", invalid_prefix(origin, *line, set.as_deref()))]
    Invalid {
        /// The file, or `<scenario>`.
        origin: String,
        /// 1-based line of the key in the file (none when the key came from `--set` or
        /// is absent from the file).
        line: Option<usize>,
        /// The dotted key, e.g. `wave.height_m`.
        key: String,
        /// The `--set` override the value came from, if any.
        set: Option<String>,
        /// What is wrong and what was expected.
        message: String,
    },
}

impl ScenarioError {
    /// The dotted key the error is about, when it is about one.
    pub fn key(&self) -> Option<&str> {
        match self {
            ScenarioError::Invalid { key, .. } => Some(key),
            _ => None,
        }
    }

    /// The 1-based line in the file, when known.
    pub fn line(&self) -> Option<usize> {
        match self {
            ScenarioError::Syntax { line, .. } | ScenarioError::Invalid { line, .. } => *line,
            _ => None,
        }
    }
}

fn line_part(line: Option<usize>) -> String {
    line.map(|l| format!(":{l}")).unwrap_or_default()
}

fn invalid_prefix(origin: &str, line: Option<usize>, set: Option<&str>) -> String {
    match (set, line) {
        (Some(s), _) => format!("{origin}: --set {s}: "),
        (None, Some(l)) => format!("{origin}:{l}: "),
        (None, None) => format!("{origin}: "),
    }
}

/// Collapses a multi-line parser message to one line.
pub(super) fn one_line(message: &str) -> String {
    message
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}
