//! The twin's errors as the package's Python exceptions (`wec_twin.errors`): a
//! [`Failure`] is made from any error without the GIL (on the thread that simulated),
//! and raised as the exception class of its kind, with the file, key and line it names.

use std::path::Path;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use twin::hydro::HydroError;
use twin::model::ModelError;
use twin::run::RunError;
use twin::scenario::{ScenarioError, NO_FILE};
use twin::setup::SetupError;
use twin::sweep::SweepError;
use wec::error::CliError;

/// Which exception class of `wec_twin.errors`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// `WecError`, the base (an output folder that cannot be written, …).
    Wec,
    /// `ScenarioError`: a scenario file, key or value.
    Scenario,
    /// `HydroError`: a hydrodynamic database.
    Hydro,
    /// `SimulationError`: a run that went unstable or whose energy audit did not close.
    Simulation,
    /// `SweepError`: a sweep file or its axes.
    Sweep,
}

impl Kind {
    fn class_name(self) -> &'static str {
        match self {
            Kind::Wec => "WecError",
            Kind::Scenario => "ScenarioError",
            Kind::Hydro => "HydroError",
            Kind::Simulation => "SimulationError",
            Kind::Sweep => "SweepError",
        }
    }
}

/// An error on its way to Python: its class, message and where it points.
#[derive(Debug, Clone)]
pub(crate) struct Failure {
    pub(crate) kind: Kind,
    pub(crate) message: String,
    pub(crate) file: Option<String>,
    pub(crate) key: Option<String>,
    pub(crate) line: Option<usize>,
}

impl Failure {
    /// An error of `kind` that points nowhere in particular.
    pub(crate) fn new(kind: Kind, message: impl Into<String>) -> Self {
        Self {
            kind,
            message: message.into(),
            file: None,
            key: None,
            line: None,
        }
    }

    fn file(mut self, file: impl Into<String>) -> Self {
        let f = file.into();
        self.file = (f != NO_FILE).then_some(f);
        self
    }

    fn key(mut self, key: impl Into<String>) -> Self {
        self.key = Some(key.into());
        self
    }

    fn line(mut self, line: Option<usize>) -> Self {
        self.line = line;
        self
    }

    /// The exception: `wec_twin.errors.<Class>(message, file=…, key=…, line=…)`.
    pub(crate) fn into_pyerr(self, py: Python<'_>) -> PyErr {
        match self.build(py) {
            Ok(e) => e,
            Err(e) => e,
        }
    }

    fn build(self, py: Python<'_>) -> PyResult<PyErr> {
        let class = py
            .import("wec_twin.errors")?
            .getattr(self.kind.class_name())?;
        let kwargs = PyDict::new(py);
        kwargs.set_item("file", self.file)?;
        kwargs.set_item("key", self.key)?;
        kwargs.set_item("line", self.line)?;
        let value = class.call((self.message,), Some(&kwargs))?;
        Ok(PyErr::from_value(value))
    }
}

fn path_text(p: &Path) -> String {
    p.display().to_string()
}

impl From<ScenarioError> for Failure {
    fn from(e: ScenarioError) -> Self {
        let message = e.to_string();
        let f = Failure::new(Kind::Scenario, message);
        match e {
            ScenarioError::Io { path, .. } => f.file(path_text(&path)),
            ScenarioError::Syntax { origin, line, .. } => f.file(origin).line(line),
            ScenarioError::Override { origin, text, .. } => {
                let key = text
                    .split_once('=')
                    .map_or(text.as_str(), |(k, _)| k)
                    .trim();
                f.file(origin).key(key)
            }
            ScenarioError::Invalid {
                origin, line, key, ..
            } => f.file(origin).key(key).line(line),
        }
    }
}

impl From<HydroError> for Failure {
    fn from(e: HydroError) -> Self {
        let message = e.to_string();
        let f = Failure::new(Kind::Hydro, message);
        match e {
            HydroError::Io { path, .. } | HydroError::Invalid { path, .. } => {
                f.file(path_text(&path))
            }
            HydroError::Parse { path, line, .. } => f.file(path_text(&path)).line(Some(line)),
            HydroError::Resolve(_) | HydroError::Parameter(_) => f,
        }
    }
}

impl From<SetupError> for Failure {
    fn from(e: SetupError) -> Self {
        match e {
            SetupError::Scenario(e) => e.into(),
            SetupError::Hydro(e) => e.into(),
            SetupError::Wave(e) => Failure::new(Kind::Scenario, e.to_string()).key("wave"),
        }
    }
}

impl From<ModelError> for Failure {
    fn from(e: ModelError) -> Self {
        match e {
            ModelError::Scenario(e) => e.into(),
            ModelError::StepTooLarge(m) => Failure::new(Kind::Scenario, m).key("simulation.dt_s"),
            ModelError::Mechanism(m) => Failure::new(Kind::Scenario, m),
            e @ (ModelError::Unstable { .. } | ModelError::Actuator(_)) => {
                Failure::new(Kind::Simulation, e.to_string())
            }
        }
    }
}

impl From<RunError> for Failure {
    fn from(e: RunError) -> Self {
        match e {
            RunError::Setup(e) => e.into(),
            RunError::Model(e) => e.into(),
            e @ (RunError::Audit { .. }
            | RunError::Interrupted { .. }
            | RunError::Diverged { .. }) => Failure::new(Kind::Simulation, e.to_string()),
        }
    }
}

impl From<SweepError> for Failure {
    fn from(e: SweepError) -> Self {
        let message = e.to_string();
        match e {
            SweepError::Io { path, .. } => {
                Failure::new(Kind::Sweep, message).file(path_text(&path))
            }
            SweepError::Invalid {
                origin, line, key, ..
            } => Failure::new(Kind::Sweep, message)
                .file(origin)
                .key(key)
                .line(line),
            // A run's scenario is wrong: a scenario error, pointing at the sweep file's
            // line that brought the value and at the scenario's key.
            SweepError::Scenario {
                origin,
                line,
                source,
                ..
            } => {
                let key = source.key().map(str::to_string);
                let mut f = Failure::new(Kind::Scenario, message)
                    .file(origin)
                    .line(line);
                f.key = key;
                f
            }
            SweepError::Shard { .. } => Failure::new(Kind::Sweep, message),
        }
    }
}

impl From<CliError> for Failure {
    fn from(e: CliError) -> Self {
        let kind = match e {
            CliError::Failed(_) => Kind::Simulation,
            CliError::BadInput(_) | CliError::Interrupted { .. } => Kind::Wec,
        };
        Failure::new(kind, e.to_string())
    }
}

/// Raises a failure in Python.
pub(crate) fn raise<T>(py: Python<'_>, r: Result<T, Failure>) -> PyResult<T> {
    r.map_err(|f| f.into_pyerr(py))
}
