//! Hydrodynamics of the buoy: the BEM database (WAMIT readers, draft resolution), radiation
//! memory and its state-space approximation, and the sphere-cap hydrostatics.
//!
//! The modules are layered, each using only those before it: [`dof`] → [`wamit`] →
//! [`memory`] → [`fitted`] → [`database`] → [`load`](mod@load) → [`force`], with [`error`], `files` and
//! [`hydrostatics`] as leaves. Every file the readers touch goes through the two
//! functions of `files` (one reads a text file, one lists a directory).

pub mod database;
pub mod dof;
pub mod error;
pub(crate) mod files;
pub mod fitted;
pub mod force;
pub mod hydrostatics;
pub mod load;
pub mod memory;
pub mod mesh;
pub mod sums;
pub mod wamit;

pub use database::{Dimensions, HydroDatabase, ModeCoefficients};
pub use dof::Dof;
pub use error::{HydroError, Result};
pub use load::{load, resolve, BuoyQuery};
