//! Hydrodynamics of the buoy: the BEM database (WAMIT readers, draft resolution), radiation
//! memory and its state-space approximation, and the sphere-cap hydrostatics.

pub mod database;
pub mod error;
pub mod force;
pub mod hydrostatics;
pub mod memory;
pub mod wamit;

pub use database::{load, resolve, BuoyQuery, Dimensions, Dof, HydroDatabase, ModeCoefficients};
pub use error::{HydroError, Result};
