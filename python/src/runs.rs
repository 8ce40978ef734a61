//! Runs and comparisons: `twin::run` through the `wec` command's own preparation (the disk
//! cache of radiation fits) with the GIL released, and their files written by the `wec`
//! commands' writers.

use std::path::PathBuf;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use twin::run::{self, Preparations, RunOutput};
use twin::scenario::Scenario;
use twin::signals::{MECHANISM_SIGNALS, SIGNALS};
use twin::ModelKind;
use wec::commands::sweep::StopOnSignal;
use wec::fit_cache::DiskFitCache;

use crate::errors::Failure;
use crate::scenario::PyScenario;
use crate::work::detached;

/// A finished run: the twin's output, its scenario and model. Wrapped by `wec_twin.Run`.
#[pyclass(frozen, name = "NativeRun", module = "wec_twin._native")]
pub(crate) struct NativeRun {
    output: RunOutput,
    scenario: Scenario,
    model: ModelKind,
    /// The changes its `[[changes]]` made, as they acted (summary.json's `changes`).
    changes: Vec<twin::changes::Applied>,
}

/// A model's name as the package takes it.
pub(crate) fn model_kind(name: &str) -> PyResult<ModelKind> {
    name.parse::<ModelKind>().map_err(PyValueError::new_err)
}

/// Values of `rows` as one column after another (column-major), as bytes of f64.
fn column_major<const N: usize>(rows: impl ExactSizeIterator<Item = [f64; N]>) -> Vec<u8> {
    let n = rows.len();
    let mut cols = vec![0.0_f64; n * N];
    for (i, row) in rows.enumerate() {
        for (j, v) in row.iter().enumerate() {
            cols[j * n + i] = *v;
        }
    }
    cols.iter().flat_map(|v| v.to_le_bytes()).collect()
}

#[pymethods]
impl NativeRun {
    /// `lumped` or `multibody`.
    #[getter]
    fn model(&self) -> &'static str {
        self.model.name()
    }

    /// The window's impacts and engagements priced one by one (events.csv's rows) as
    /// JSON; `None` for a model without a mechanism.
    fn priced_events_json(&self) -> PyResult<Option<String>> {
        if self.output.summary.multibody.is_none() {
            return Ok(None);
        }
        serde_json::to_string(&self.output.priced_events)
            .map(Some)
            .map_err(|e| PyValueError::new_err(format!("cannot format the events: {e}")))
    }

    /// summary.json's text, as `wec run` writes it (with its `changes` when the scenario
    /// had `[[changes]]`).
    fn summary_json(&self) -> PyResult<String> {
        let mut json = wec::outputs::summary_json(&self.output, &self.scenario);
        if let (false, Some(obj)) = (self.changes.is_empty(), json.as_object_mut()) {
            obj.insert("changes".into(), wec::record::changes_json(&self.changes));
        }
        serde_json::to_string(&json)
            .map_err(|e| PyValueError::new_err(format!("cannot format the summary: {e}")))
    }

    /// Number of output samples.
    fn __len__(&self) -> usize {
        self.output.samples.len()
    }

    /// The signals, column after column: little-endian f64 bytes, in `SIGNALS` order.
    fn signal_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        let bytes = column_major(self.output.samples.iter().map(|s| s.values()));
        PyBytes::new(py, &bytes)
    }

    /// The mechanism signals (time first, then `MECHANISM_SIGNALS`), column after
    /// column; `None` for a model without a mechanism.
    fn mechanism_bytes<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyBytes>> {
        if self.output.mechanism.is_empty() {
            return None;
        }
        let rows = self
            .output
            .samples
            .iter()
            .zip(&self.output.mechanism)
            .map(|(s, m)| {
                let mut row = [0.0; 11];
                row[0] = s.time_s;
                row[1..].copy_from_slice(&m.values());
                row
            });
        Some(PyBytes::new(py, &column_major(rows)))
    }

    /// Writes the run's files into `out_dir` as `wec run` does (see `save_run`); returns
    /// the recording's path when `record`.
    fn save(&self, py: Python<'_>, out_dir: PathBuf, record: bool) -> PyResult<Option<String>> {
        let path = detached(py, |_| {
            wec::commands::run::save_run(
                &self.scenario,
                self.model,
                &self.output,
                &out_dir,
                record,
                &self.changes,
            )
            .map_err(Failure::from)
        })?;
        Ok(path.map(|p| p.display().to_string()))
    }
}

/// The signal tables: (name, unit, kind, description) of every timeseries signal, and of
/// every mechanism signal after `time_s`.
#[pyfunction]
#[allow(clippy::type_complexity)]
pub(crate) fn signal_tables() -> (
    Vec<(&'static str, &'static str, &'static str, &'static str)>,
    Vec<(&'static str, &'static str, &'static str, &'static str)>,
) {
    let kind = |k: twin::signals::SignalKind| match k {
        twin::signals::SignalKind::Continuous => "continuous",
        twin::signals::SignalKind::Discrete => "discrete",
    };
    let row = |s: &twin::signals::Signal| (s.name, s.unit, kind(s.kind), s.description);
    (
        SIGNALS.iter().map(row).collect(),
        MECHANISM_SIGNALS.iter().map(row).collect(),
    )
}

/// One run of a scenario through a model, as `wec run` makes it (the same preparation and
/// fit cache, so the same summary), without the GIL.
#[pyfunction]
#[pyo3(name = "run")]
pub(crate) fn run_scenario(
    py: Python<'_>,
    scenario: &PyScenario,
    model: &str,
) -> PyResult<NativeRun> {
    let kind = model_kind(model)?;
    let scn = scenario.scenario.clone();
    detached(py, move |interrupt| {
        let cache = DiskFitCache::from_env();
        let preparations = Preparations::new(&cache);
        let (output, changes) =
            run::run_prepared_journalled(kind, &scn, &preparations, &mut StopOnSignal(interrupt))?;
        Ok(NativeRun {
            output,
            scenario: scn,
            model: kind,
            changes,
        })
    })
}

/// The two runs of `wec compare`: both models of `scenario`, or `model` on `scenario`
/// and on `against`. Returns the labels and the runs.
#[pyfunction]
#[pyo3(signature = (scenario, against, model))]
pub(crate) fn compare(
    py: Python<'_>,
    scenario: &PyScenario,
    against: Option<&PyScenario>,
    model: &str,
) -> PyResult<((String, String), NativeRun, NativeRun)> {
    let kind = model_kind(model)?;
    let scn = scenario.scenario.clone();
    let other = against.map(|a| a.scenario.clone());
    detached(py, move |interrupt| {
        let (labels, first, second) = wec::commands::compare::compare_runs(
            &scn,
            other.as_ref(),
            kind,
            &mut StopOnSignal(interrupt),
        )?;
        let models = match other {
            None => [ModelKind::Lumped, ModelKind::Multibody],
            Some(_) => [kind, kind],
        };
        let second_scenario = other.unwrap_or_else(|| scn.clone());
        Ok((
            (labels[0].to_string(), labels[1].to_string()),
            NativeRun {
                output: first,
                scenario: scn,
                model: models[0],
                changes: Vec::new(),
            },
            NativeRun {
                output: second,
                scenario: second_scenario,
                model: models[1],
                changes: Vec::new(),
            },
        ))
    })
}

/// Writes a comparison's files into `out_dir` as `wec compare` does; returns
/// compare.json's path.
#[pyfunction]
pub(crate) fn save_comparison(
    py: Python<'_>,
    out_dir: PathBuf,
    name: String,
    labels: (String, String),
    first: &NativeRun,
    second: &NativeRun,
    paired: bool,
) -> PyResult<String> {
    let path = detached(py, |_| {
        let other = paired.then_some(&second.scenario);
        wec::commands::compare::write_comparison(
            &out_dir,
            &name,
            &first.scenario,
            other,
            [labels.0.as_str(), labels.1.as_str()],
            &first.output,
            &second.output,
        )
        .map_err(Failure::from)
    })?;
    Ok(path.display().to_string())
}

/// compare.json's text for two runs under their labels (the first run's scenario named).
#[pyfunction]
pub(crate) fn compare_json(
    labels: (String, String),
    first: &NativeRun,
    second: &NativeRun,
) -> PyResult<String> {
    let json = wec::commands::compare::compare_json(
        &first.scenario,
        [labels.0.as_str(), labels.1.as_str()],
        &first.output,
        &second.output,
    );
    serde_json::to_string(&json)
        .map_err(|e| PyValueError::new_err(format!("cannot format the comparison: {e}")))
}

/// The name `wec compare` titles a scenario's figures with.
#[pyfunction]
pub(crate) fn scenario_stem(scenario: &PyScenario) -> String {
    scenario.stem()
}
