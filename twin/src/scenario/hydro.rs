//! Choice of hydrodynamic sub-models (`[hydro]`).

use serde::{Deserialize, Serialize};

use super::raw::RawHydro;

/// Choice of hydrodynamic sub-models (`[hydro]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct HydroOptions {
    /// Radiation model (default memory).
    pub radiation: Radiation,
    /// Hydrostatic model (default sphere-cap).
    pub hydrostatics: Hydrostatics,
}

/// Radiation model (`hydro.radiation`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Radiation {
    /// Cummins equation: infinite-frequency added mass and memory convolution (`"memory"`).
    #[default]
    Memory,
    /// The study's constant coefficients at the wave frequency (`"constant"`).
    Constant,
}

/// Hydrostatic model (`hydro.hydrostatics`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Hydrostatics {
    /// Exact buoyancy of the submerged spherical cap (`"sphere-cap"`).
    #[default]
    SphereCap,
    /// Linear stiffness at the equilibrium draft (`"linear"`).
    Linear,
}

/// The sub-models a `[hydro]` table chooses, defaults filled in.
pub(super) fn build_hydro(raw: RawHydro) -> HydroOptions {
    HydroOptions {
        radiation: raw.radiation.unwrap_or_default(),
        hydrostatics: raw.hydrostatics.unwrap_or_default(),
    }
}
