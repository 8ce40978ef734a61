//! wec-twin core: the physics of a heaving-buoy wave energy converter with a mechanical
//! power take-off. No rendering, no video, no command line here.

pub mod hydro;
pub mod scenario;
pub mod waves;
