//! `wec_twin._native`, the compiled half of the Python package `wec_twin` (the other half,
//! `python/wec_twin/`, turns what this returns into numpy arrays, pandas tables and
//! classes with docstrings). Everything here calls the `twin` crate and the `wec`
//! commands' own functions: no physics and no file writer of its own.
//!
//! Simulations run with the GIL released (`work::detached`), so Python threads run
//! side by side and Ctrl-C (KeyboardInterrupt) stops a run or a sweep at its next
//! sample. Errors are raised as the exceptions of `wec_twin.errors`, with the file, key
//! and line they name (`errors`).

mod errors;
mod hydro;
mod runs;
mod scenario;
mod sweep;
mod work;

use pyo3::prelude::*;

/// The compiled core of wec_twin.
#[pymodule]
#[pyo3(name = "_native")]
fn native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<runs::NativeRun>()?;
    m.add_function(wrap_pyfunction!(runs::run_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(runs::compare, m)?)?;
    m.add_function(wrap_pyfunction!(runs::save_comparison, m)?)?;
    m.add_function(wrap_pyfunction!(runs::compare_json, m)?)?;
    m.add_function(wrap_pyfunction!(runs::scenario_stem, m)?)?;
    m.add_function(wrap_pyfunction!(runs::signal_tables, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_toml, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_differences, m)?)?;
    m.add_function(wrap_pyfunction!(hydro::load_database, m)?)?;
    m.add_function(wrap_pyfunction!(hydro::scenario_database, m)?)?;
    m.add("IMPACT_LOSS_COLUMN", wec::plots::sweep::maps::IMPACT_LOSS)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
