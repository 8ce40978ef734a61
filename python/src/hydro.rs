//! Hydrodynamic databases read by the twin's own readers (`twin::hydro`), their
//! coefficients handed to Python as bytes of f64 for numpy.

use std::path::PathBuf;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use twin::hydro::{self, BuoyQuery, Dimensions, HydroDatabase};

use crate::errors::{raise, Failure};
use crate::scenario::PyScenario;

fn bytes_of(values: impl IntoIterator<Item = f64>) -> Vec<u8> {
    values.into_iter().flat_map(f64::to_le_bytes).collect()
}

/// A 3 × 3 matrix, row after row.
fn rows(m: &nalgebra::Matrix3<f64>) -> [f64; 9] {
    std::array::from_fn(|k| m[(k / 3, k % 3)])
}

/// The database as a dict: its geometry and water, and every coefficient array as
/// little-endian f64 bytes (`omega_rad_s` (n), `added_mass`, `radiation_damping` (n × 3 ×
/// 3), `excitation_re`, `excitation_im` (n × 3), `added_mass_inf`,
/// `hydrostatic_stiffness` (3 × 3)).
fn to_dict<'py>(py: Python<'py>, db: &HydroDatabase) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("source", &db.source)?;
    d.set_item("radius_m", db.radius_m)?;
    d.set_item("draft_m", db.draft_m)?;
    d.set_item("depth_m", db.depth_m)?;
    d.set_item("density_kg_m3", db.density_kg_m3)?;
    d.set_item("gravity_m_s2", db.gravity_m_s2)?;
    d.set_item("displaced_volume_m3", db.displaced_volume_m3)?;
    d.set_item("added_mass_inf_estimated", db.added_mass_inf_estimated)?;
    let put = |name: &str, b: Vec<u8>| d.set_item(name, PyBytes::new(py, &b));
    put("omega_rad_s", bytes_of(db.omega_rad_s.iter().copied()))?;
    put("added_mass", bytes_of(db.added_mass.iter().flat_map(rows)))?;
    put(
        "radiation_damping",
        bytes_of(db.damping.iter().flat_map(rows)),
    )?;
    put(
        "excitation_re",
        bytes_of(
            db.excitation
                .iter()
                .flat_map(|x| x.iter().map(|c| c.re).collect::<Vec<_>>()),
        ),
    )?;
    put(
        "excitation_im",
        bytes_of(
            db.excitation
                .iter()
                .flat_map(|x| x.iter().map(|c| c.im).collect::<Vec<_>>()),
        ),
    )?;
    put("added_mass_inf", bytes_of(rows(&db.added_mass_inf)))?;
    put(
        "hydrostatic_stiffness",
        bytes_of(rows(&db.hydrostatic_stiffness)),
    )?;
    Ok(d)
}

/// Reads a database: a WAMIT root or one of its files (`.1`, `.3`, `.hst`, `.json`) or a
/// `.out` report, dimensioned with `density_kg_m3`; or, given the buoy (`radius_m`,
/// `draft_m`, `depth_m`), the database of a folder of drafts interpolated for it, as a
/// run resolves it.
#[pyfunction]
#[pyo3(signature = (path, density_kg_m3=1000.0, radius_m=None, draft_m=None, depth_m=None))]
pub(crate) fn load_database<'py>(
    py: Python<'py>,
    path: PathBuf,
    density_kg_m3: f64,
    radius_m: Option<f64>,
    draft_m: Option<f64>,
    depth_m: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let db = match (radius_m, draft_m, depth_m) {
        (None, None, None) => py.detach(|| {
            hydro::load(
                &path,
                Dimensions {
                    density_kg_m3,
                    gravity_m_s2: None,
                },
            )
        }),
        (Some(radius_m), Some(draft_m), Some(depth_m)) => py.detach(|| {
            hydro::resolve(
                &path,
                &BuoyQuery {
                    radius_m,
                    draft_m,
                    depth_m,
                    density_kg_m3,
                },
            )
        }),
        _ => {
            return Err(PyValueError::new_err(
                "give all of radius_m, draft_m and depth_m (to resolve a folder of drafts for \
                 a buoy), or none",
            ))
        }
    };
    let db = raise(py, db.map_err(Failure::from))?;
    to_dict(py, &db)
}

/// The database a run of `scenario` uses: its `buoy.hydro_database` (or the built-in
/// default) resolved for the buoy's radius and draft, the water's depth and density.
#[pyfunction]
pub(crate) fn scenario_database<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
) -> PyResult<Bound<'py, PyDict>> {
    let scn = &scenario.scenario;
    let db = py.detach(|| -> Result<HydroDatabase, Failure> {
        let (path, query) = twin::setup::database_query(scn)?;
        Ok(hydro::resolve(&path, &query)?)
    });
    let db = raise(py, db)?;
    to_dict(py, &db)
}
