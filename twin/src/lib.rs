//! wec-twin core: the physics of a heaving-buoy wave energy converter with a mechanical
//! power take-off. No rendering, no video, no command line here.

pub mod builtin;
pub mod energy;
pub mod hydro;
pub mod lumped;
pub mod mechanism;
pub mod multibody;
pub mod pose;
pub mod pto;
pub mod run;
pub mod scenario;
pub mod validation;
pub mod waves;
