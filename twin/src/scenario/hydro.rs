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
    /// Froude–Krylov model (default linear, inside the BEM excitation).
    pub froude_krylov: FroudeKrylov,
    /// Velocity of the Morison drag law (default absolute, the study's (3.10)–(3.11)).
    pub drag_velocity: DragVelocity,
    /// Reference areas of the drag law (default rest).
    pub drag_area: DragArea,
}

/// The velocity the Morison drag acts on (`hydro.drag_velocity`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DragVelocity {
    /// The buoy's own velocity in still water, as the study's (3.10)–(3.11) (`"absolute"`).
    #[default]
    Absolute,
    /// The buoy's velocity relative to the undisturbed water particles at the centre of
    /// the submerged cap (Morison's original form; `"relative"`).
    Relative,
}

/// The reference areas of the drag law (`hydro.drag_area`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DragArea {
    /// Frozen at the rest draft: heave the waterplane disk, surge the submerged circular
    /// segment (`"rest"`).
    #[default]
    Rest,
    /// The same areas at the instantaneous draft (`"instantaneous"`).
    Instantaneous,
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
    /// Still-water pressure on the wetted panels of the hull mesh `buoy.mesh`, all six
    /// DOF (`"mesh"`).
    Mesh,
}

/// Froude–Krylov model (`hydro.froude_krylov`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FroudeKrylov {
    /// Linear, inside the BEM excitation (`"linear"`).
    #[default]
    Linear,
    /// The incident wave's pressure on the hull mesh under the instantaneous surface
    /// (Wheeler-stretched linear kinematics); the BEM excitation keeps its diffraction
    /// part (`"mesh"`).
    Mesh,
}

/// The sub-models a `[hydro]` table chooses, defaults filled in.
pub(super) fn build_hydro(raw: RawHydro) -> HydroOptions {
    HydroOptions {
        radiation: raw.radiation.unwrap_or_default(),
        hydrostatics: raw.hydrostatics.unwrap_or_default(),
        froude_krylov: raw.froude_krylov.unwrap_or_default(),
        drag_velocity: raw.drag_velocity.unwrap_or_default(),
        drag_area: raw.drag_area.unwrap_or_default(),
    }
}
