//! Sweeps: a sweep file run by `wec sweep`'s own code into its folder (results.csv,
//! optima.csv, summary.json, resumable rows), and the sweep file of a scenario and axes
//! given in Python.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use twin::run::PreparationKey;
use twin::scenario::PATH_KEYS;
use twin::sweep::Sweep;
use wec::error::CliError;

use crate::errors::{raise, Failure};
use crate::runs::model_kind;
use crate::scenario::{toml_value, PyScenario};
use crate::work::detached;

/// A dotted key as a TOML key (quoted).
fn quoted(key: &str) -> String {
    toml::Value::String(key.to_string()).to_string()
}

/// A path key's value made absolute against the current directory (the sweep file may
/// live elsewhere), other values as they are.
fn absolute_value(key: &str, value: toml::Value) -> toml::Value {
    match (&value, PATH_KEYS.contains(&key)) {
        (toml::Value::String(s), true) if !s.starts_with("builtin:") => {
            match std::path::absolute(Path::new(s)) {
                Ok(p) => toml::Value::String(p.display().to_string()),
                Err(_) => value,
            }
        }
        _ => value,
    }
}

/// `key = value` lines of a mapping, in its order.
fn lines_of(mapping: &Bound<'_, PyDict>, what: &str) -> PyResult<Vec<(String, toml::Value)>> {
    mapping
        .iter()
        .map(|(k, v)| {
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "the keys of {what} must be dotted scenario keys (str)"
                ))
            })?;
            let value = toml_value(&v)?;
            Ok((key.trim().to_string(), absolute_value(key.trim(), value)))
        })
        .collect()
}

/// The text of a sweep file (format 1) over `scenario`: its file, its overrides and
/// `set` as `[set]`, `axes` as `[axes]` (each a list of values or a `{from, to, step}` /
/// `{from, to, count}` dict, the last varying fastest), `pairs` as `[pairs]`,
/// `replicates` (one key) as `[replicates]`.
#[pyfunction]
#[pyo3(signature = (scenario, axes, pairs=None, models=None, set=None, replicates=None))]
pub(crate) fn sweep_toml(
    scenario: &PyScenario,
    axes: &Bound<'_, PyDict>,
    pairs: Option<&Bound<'_, PyDict>>,
    models: Option<Vec<String>>,
    set: Option<&Bound<'_, PyDict>>,
    replicates: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    let Some(file) = scenario.file() else {
        return Err(PyValueError::new_err(
            "a sweep over axes needs a scenario read from a file (Scenario.load): the sweep \
             file names it",
        ));
    };
    let file_text = file.display().to_string();
    let scenario_path = if file_text.starts_with("builtin:") {
        file_text
    } else {
        std::path::absolute(file)
            .map_err(|e| PyValueError::new_err(format!("{file_text}: {e}")))?
            .display()
            .to_string()
    };
    let mut fixed: Vec<(String, toml::Value)> = Vec::new();
    for o in scenario.override_list() {
        if let Some((k, v)) = o.split_once('=') {
            let value = toml::from_str::<toml::Table>(&format!("v = {v}"))
                .ok()
                .and_then(|mut t| t.remove("v"))
                .unwrap_or_else(|| toml::Value::String(v.to_string()));
            fixed.push((k.trim().to_string(), absolute_value(k.trim(), value)));
        }
    }
    if let Some(s) = set {
        for (k, v) in lines_of(s, "set")? {
            fixed.retain(|(key, _)| *key != k);
            fixed.push((k, v));
        }
    }
    let mut text = String::from(
        "# Written by wec_twin.sweep: rerun with `wec sweep FILE --out DIR`.\nformat = 1\n",
    );
    text.push_str(&format!(
        "scenario = {}\n",
        toml::Value::String(scenario_path)
    ));
    if let Some(models) = models {
        for m in &models {
            model_kind(m)?;
        }
        let list = toml::Value::Array(models.into_iter().map(toml::Value::String).collect());
        text.push_str(&format!("models = {list}\n"));
    }
    if !fixed.is_empty() {
        text.push_str("\n[set]\n");
        for (k, v) in &fixed {
            text.push_str(&format!("{} = {v}\n", quoted(k)));
        }
    }
    text.push_str("\n[axes]\n");
    for (k, v) in lines_of(axes, "axes")? {
        text.push_str(&format!("{} = {v}\n", quoted(&k)));
    }
    for (table, mapping) in [("pairs", pairs), ("replicates", replicates)] {
        if let Some(m) = mapping {
            text.push_str(&format!("\n[{table}]\n"));
            for (k, v) in lines_of(m, table)? {
                text.push_str(&format!("{} = {v}\n", quoted(&k)));
            }
        }
    }
    Ok(text)
}

/// Checks a sweep file as `wec sweep` does before it runs anything (the file, its keys
/// against the scenario, every run's scenario, each database against its buoys), so
/// the error is raised as the exception of what is at fault.
fn check(path: &Path, model: Option<twin::ModelKind>) -> Result<usize, Failure> {
    let mut sweep = Sweep::load(path)?;
    if let Some(m) = model {
        sweep = sweep.with_models(vec![m]);
    }
    sweep.check_keys()?;
    let mut keys = HashSet::new();
    for run in sweep.runs() {
        let scn = sweep.scenario(&run, None)?;
        // Each database once (no fit): one that does not fit a run's buoy is its error.
        if keys.insert(PreparationKey::of(&scn)?) {
            let (path, query) = twin::setup::database_query(&scn)?;
            twin::hydro::resolve(&path, &query)?;
        }
    }
    Ok(sweep.len())
}

/// Runs a sweep file into `out` with `wec sweep`'s code (results.csv, optima.csv,
/// summary.json, rows/ to resume from), without the GIL. Returns a warning when runs
/// failed (their rows have empty figures).
#[pyfunction]
#[pyo3(signature = (path, out, jobs=None, model=None))]
pub(crate) fn sweep(
    py: Python<'_>,
    path: PathBuf,
    out: PathBuf,
    jobs: Option<usize>,
    model: Option<&str>,
) -> PyResult<Option<String>> {
    let kind = model.map(model_kind).transpose()?;
    if jobs == Some(0) {
        return Err(PyValueError::new_err("jobs=0: give at least 1 job"));
    }
    let p = path.clone();
    raise(py, py.detach(move || check(&p, kind)))?;
    detached(py, move |interrupt| {
        match wec::commands::sweep::sweep(
            &path,
            Some(out.clone()),
            jobs,
            kind,
            None,
            Some(interrupt),
        ) {
            Ok(()) => Ok(None),
            Err(CliError::Failed(message)) if out.join("results.csv").exists() => Ok(Some(message)),
            Err(e) => Err(Failure::from(e)),
        }
    })
}

/// The lumped-vs-multibody table of a sweep's results.csv (`path`), as `wec plot` maps
/// it (`wec::plots::sweep::maps::differences`): one dict per (case, backlash, tilt), the
/// case's columns as text; `None` when the table has not both models over
/// `pto.backlash_m` and `frame.tilt_deg`.
#[pyfunction]
pub(crate) fn sweep_differences<'py>(
    py: Python<'py>,
    path: PathBuf,
) -> PyResult<Option<Vec<Bound<'py, PyDict>>>> {
    use wec::plots::sweep::maps;
    let cells = raise(
        py,
        wec::plots::table::Table::read(&path)
            .and_then(|t| maps::differences(&t))
            .map_err(Failure::from),
    )?;
    let Some(cells) = cells else {
        return Ok(None);
    };
    let rows: PyResult<Vec<Bound<'py, PyDict>>> = cells
        .iter()
        .map(|c| {
            let d = PyDict::new(py);
            for (k, v) in &c.case {
                d.set_item(k, v)?;
            }
            d.set_item(maps::BACKLASH, c.backlash_m)?;
            d.set_item(maps::TILT, c.tilt_deg)?;
            d.set_item("replicates", c.replicates)?;
            d.set_item("lumped_energy_j", c.lumped_energy_j)?;
            d.set_item("multibody_energy_j", c.multibody_energy_j)?;
            d.set_item("relative_difference", c.relative_difference)?;
            d.set_item("relative_difference_spread", c.relative_difference_spread)?;
            d.set_item("impact_loss_j", c.impact_loss_j)?;
            d.set_item("impact_loss_spread_j", c.impact_loss_spread_j)?;
            Ok(d)
        })
        .collect();
    rows.map(Some)
}
