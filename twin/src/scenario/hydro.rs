//! Choice of hydrodynamic sub-models (`[hydro]`).

use serde::{Deserialize, Serialize};

use super::ctx::{non_negative, Ctx};
use super::raw::RawHydro;
use super::Result;

/// Choice of hydrodynamic sub-models (`[hydro]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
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
    /// Clock of the mesh Froude–Krylov force, s (≥ 0, default 0.01): the hull's wave
    /// pressure is integrated every `mesh_dt_s` (a whole number of steps, at least one)
    /// and extrapolated linearly from its last two values in between, as WEC-Sim's
    /// `simu.nonlinearDt`; 0 integrates it at every force evaluation.
    pub mesh_dt_s: f64,
}

impl Default for HydroOptions {
    fn default() -> Self {
        Self {
            radiation: Radiation::default(),
            hydrostatics: Hydrostatics::default(),
            froude_krylov: FroudeKrylov::default(),
            drag_velocity: DragVelocity::default(),
            drag_area: DragArea::default(),
            mesh_dt_s: DEFAULT_MESH_DT_S,
        }
    }
}

/// Default of `hydro.mesh_dt_s`: linear extrapolation over it is off by about
/// (ω·Δt)²/2 ≈ 3e-4 of the force's amplitude at the study's ω = 2.6 rad/s.
pub const DEFAULT_MESH_DT_S: f64 = 0.01;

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
pub(super) fn build_hydro(ctx: &Ctx, raw: RawHydro) -> Result<HydroOptions> {
    Ok(HydroOptions {
        radiation: raw.radiation.unwrap_or_default(),
        hydrostatics: raw.hydrostatics.unwrap_or_default(),
        froude_krylov: raw.froude_krylov.unwrap_or_default(),
        drag_velocity: raw.drag_velocity.unwrap_or_default(),
        drag_area: raw.drag_area.unwrap_or_default(),
        mesh_dt_s: non_negative(
            ctx,
            "hydro.mesh_dt_s",
            raw.mesh_dt_s.unwrap_or(DEFAULT_MESH_DT_S),
            "the clock of the mesh Froude–Krylov force in s (0: every evaluation)",
        )?,
    })
}
