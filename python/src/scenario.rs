//! `wec_twin.Scenario`: a scenario file (or text) with `--set` overrides, validated by
//! `twin::scenario` at every step, so a bad key or value is an exception where it is
//! set. Scenarios are immutable: `set` returns a new one.

use std::path::{Path, PathBuf};

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use twin::scenario::Scenario;

use crate::errors::{raise, Failure};

/// Where a scenario's text comes from.
#[derive(Debug, Clone)]
enum Source {
    /// A file (or a `builtin:` name), read again at every `set`.
    File(PathBuf),
    /// Text, with the file relative paths in it are taken against.
    Text {
        text: String,
        origin: Option<PathBuf>,
    },
}

/// A validated scenario: a file or text, and `--set` overrides applied in order.
///
/// ``Scenario.load(path)`` reads a scenario file (or a ``builtin:`` name),
/// ``Scenario.from_toml(text)`` takes TOML text. ``set(key, value)`` returns a new
/// scenario with one more override, checked at once (unknown keys, keys without their
/// unit and out-of-range values raise ``ScenarioError`` naming the key and file).
/// ``to_toml()`` is the scenario as run (canonical TOML, the overrides listed in its
/// header); ``to_dict()`` every value, defaults included.
#[pyclass(frozen, name = "Scenario", module = "wec_twin")]
#[derive(Debug, Clone)]
pub(crate) struct PyScenario {
    source: Source,
    overrides: Vec<String>,
    pub(crate) scenario: Scenario,
}

impl PyScenario {
    fn build(source: Source, overrides: Vec<String>) -> Result<Self, Failure> {
        let scenario = match &source {
            Source::File(path) => Scenario::load(path, &overrides)?,
            Source::Text { text, origin } => {
                Scenario::from_str(text, origin.as_deref(), &overrides)?
            }
        };
        Ok(Self {
            source,
            overrides,
            scenario,
        })
    }

    /// The file the scenario was loaded from (`None` for text).
    pub(crate) fn file(&self) -> Option<&Path> {
        match &self.source {
            Source::File(p) => Some(p),
            Source::Text { .. } => None,
        }
    }

    /// The overrides, `key=value` as `--set` takes them.
    pub(crate) fn override_list(&self) -> &[String] {
        &self.overrides
    }

    /// The name its figures are titled with: the file's stem, else `scenario`.
    pub(crate) fn stem(&self) -> String {
        self.scenario
            .source
            .as_ref()
            .and_then(|p| p.file_stem())
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scenario".into())
    }
}

/// A Python value as a TOML value: bool, int, float, str or path, and lists and dicts
/// of them.
pub(crate) fn toml_value(v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, item) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err("the keys of a table value must be str"))?;
            table.insert(key, toml_value(&item)?);
        }
        return Ok(toml::Value::Table(table));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.extract()?;
        return Ok(toml::Value::Array(
            items.iter().map(toml_value).collect::<PyResult<_>>()?,
        ));
    }
    // numpy scalars and other number types: by their Python protocols.
    let py = v.py();
    let numbers = py.import("numbers")?;
    if v.is_instance(&numbers.getattr("Integral")?)? {
        return Ok(toml::Value::Integer(
            v.call_method0("__index__")?.extract()?,
        ));
    }
    if v.is_instance(&numbers.getattr("Real")?)? {
        return Ok(toml::Value::Float(v.call_method0("__float__")?.extract()?));
    }
    if let Ok(p) = py.import("os")?.call_method1("fspath", (v,)) {
        return Ok(toml::Value::String(p.extract()?));
    }
    if let Ok(items) = py
        .import("builtins")?
        .getattr("list")?
        .call1((v,))
        .and_then(|l| l.extract::<Vec<Bound<'_, PyAny>>>())
    {
        return Ok(toml::Value::Array(
            items.iter().map(toml_value).collect::<PyResult<_>>()?,
        ));
    }
    Err(PyTypeError::new_err(format!(
        "cannot give a scenario key a value of type {}: expected bool, int, float, str, a path, \
         or a list or dict of them",
        v.get_type().name()?
    )))
}

/// `key=value` as `--set` takes it.
fn override_text(key: &str, value: &Bound<'_, PyAny>) -> PyResult<String> {
    let key = key.trim();
    if key.is_empty() || key.contains('=') {
        return Err(PyValueError::new_err(format!(
            "{key:?} is not a dotted scenario key (e.g. \"pto.load_coefficient\")"
        )));
    }
    Ok(format!("{key}={}", toml_value(value)?))
}

#[pymethods]
impl PyScenario {
    /// Reads a scenario file (a path, or a ``builtin:`` name such as
    /// ``"builtin:scenarios/thesis/ch3-case2.toml"``). Relative paths in it are taken
    /// against its folder.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        raise(py, Self::build(Source::File(path), Vec::new()))
    }

    /// A scenario from TOML text; relative paths in it are taken against the folder of
    /// ``path`` when given, else the current directory.
    #[staticmethod]
    #[pyo3(signature = (text, path=None))]
    fn from_toml(py: Python<'_>, text: String, path: Option<PathBuf>) -> PyResult<Self> {
        raise(
            py,
            Self::build(Source::Text { text, origin: path }, Vec::new()),
        )
    }

    /// A new scenario with ``key`` set to ``value`` (``set("pto.load_coefficient",
    /// 0.2)``), or with every ``key: value`` of a mapping set in order
    /// (``set({"wave.height_m": 0.1, "buoy.mass_kg": 178.0})``), as ``wec … --set``
    /// does. Values are bool, int, float, str or paths (relative paths of path keys are
    /// taken against the current directory). Raises ``ScenarioError`` naming the key.
    #[pyo3(signature = (key, value=None))]
    fn set(
        &self,
        py: Python<'_>,
        key: &Bound<'_, PyAny>,
        value: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let mut overrides = self.overrides.clone();
        let mut add = |k: &str, v: &Bound<'_, PyAny>| -> PyResult<()> {
            let text = override_text(k, v)?;
            let dotted = text.split_once('=').map_or("", |(k, _)| k).to_string();
            // The last value of a key wins; the others go, so the list stays short.
            overrides.retain(|o| o.split_once('=').map(|(k, _)| k) != Some(dotted.as_str()));
            overrides.push(text);
            Ok(())
        };
        match (key.cast::<PyDict>(), value) {
            (Ok(mapping), None) => {
                for (k, v) in mapping.iter() {
                    let k: String = k.extract().map_err(|_| {
                        PyTypeError::new_err("the keys of the mapping must be dotted keys (str)")
                    })?;
                    add(&k, &v)?;
                }
            }
            (Err(_), Some(v)) => {
                let k: String = key.extract().map_err(|_| {
                    PyTypeError::new_err("set(key, value): the key must be a dotted key (str)")
                })?;
                add(&k, v)?;
            }
            (Ok(_), Some(_)) => {
                return Err(PyTypeError::new_err(
                    "set(mapping) takes no value; set(key, value) takes a str key",
                ))
            }
            (Err(_), None) => {
                return Err(PyTypeError::new_err(
                    "set(key, value) needs a value (or give a mapping of keys to values)",
                ))
            }
        }
        raise(py, Self::build(self.source.clone(), overrides))
    }

    /// The scenario as run: canonical TOML (comments dropped, the overrides applied) under
    /// a header naming the source and the overrides, as recorded in run.mcap.
    fn to_toml(&self) -> String {
        self.scenario.text.clone()
    }

    /// Every value of the validated scenario, defaults included, as nested dicts.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.scenario)
            .map_err(|e| PyValueError::new_err(format!("cannot serialise the scenario: {e}")))?;
        py.import("json")?.call_method1("loads", (text,))
    }

    /// The scenario file, or ``None`` for text.
    #[getter]
    fn path(&self) -> Option<String> {
        self.file().map(|p| p.display().to_string())
    }

    /// The overrides applied, ``"key=value"`` in order.
    #[getter]
    fn overrides(&self) -> Vec<String> {
        self.overrides.clone()
    }

    fn __repr__(&self) -> String {
        let what = match &self.source {
            Source::File(p) => format!("{:?}", p.display().to_string()),
            Source::Text { origin, .. } => match origin {
                Some(p) => format!("<text, paths relative to {:?}>", p.display().to_string()),
                None => "<text>".into(),
            },
        };
        if self.overrides.is_empty() {
            format!("Scenario({what})")
        } else {
            format!("Scenario({what}, set={:?})", self.overrides)
        }
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyScenario>()
            .is_ok_and(|o| o.get().scenario == self.scenario)
    }

    /// For pickling (multiprocessing, joblib): the source and the overrides.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let me = slf.get();
        let (path, text, origin) = match &me.source {
            Source::File(p) => (Some(p.clone()), None, None),
            Source::Text { text, origin } => (None, Some(text.clone()), origin.clone()),
        };
        let restore = slf.get_type().getattr("_from_parts")?;
        let args = PyTuple::new(
            py,
            [
                path.into_pyobject(py)?.into_any(),
                text.into_pyobject(py)?.into_any(),
                origin.into_pyobject(py)?.into_any(),
                me.overrides.clone().into_pyobject(py)?.into_any(),
            ],
        )?;
        Ok((restore, args))
    }

    /// The inverse of ``__reduce__``.
    #[staticmethod]
    fn _from_parts(
        py: Python<'_>,
        path: Option<PathBuf>,
        text: Option<String>,
        origin: Option<PathBuf>,
        overrides: Vec<String>,
    ) -> PyResult<Self> {
        let source = match (path, text) {
            (Some(p), _) => Source::File(p),
            (None, Some(text)) => Source::Text { text, origin },
            (None, None) => return Err(PyValueError::new_err("a scenario needs a path or a text")),
        };
        raise(py, Self::build(source, overrides))
    }
}
