//! The lumped model of the source study (MODEL.md §2), done as a hybrid system.
//!
//! One coordinate l along the (possibly tilted) shaft carries the buoy, shaft and rack.
//! The power take-off is either absent, an ideal linear damper (for reference answers),
//! or the BRMC: two one-way clutches onto a flywheel and brake. The BRMC has discrete
//! modes, switched by located events, never smoothed:
//!
//! - **free-wheeling**: buoy and flywheel move separately; the flywheel slows under the
//!   brake and stops (and stays stopped) when its speed reaches zero;
//! - **engaged** (direction s = ±1): the input side drives the flywheel, θ̇ = s·(k_g/r_p)·l̇,
//!   and the buoy carries the reflected inertia I_fl·(k_g/r_p)²; the clutch releases when
//!   the torque it would have to carry, T_c = I_fl·θ̈ + T_u, changes sign;
//! - **stuck**: the shaft is held by stiction (l̇ = 0) while the net force on it stays at
//!   or below the break-away force (plus the brake's break-away torque reflected to the
//!   rack when the flywheel is at rest, since starting the shaft then starts the flywheel).
//!
//! Engagement happens when the speed the input imposes on the output, n = k_g·|l̇|/r_p,
//! rises to θ̇; at that instant the two speeds are equal, so engagement is lossless.
//! Integration is classic RK4 at a fixed step; within a step, every event is located by
//! regula falsi (Illinois) on the sub-step length to 1e-12 s and the step is resumed from
//! the event in the new mode. Energies are integrated as part of the state, so the energy
//! audit is as accurate as the motion.

mod events;
mod integrator;
mod model;
#[cfg(test)]
mod tests;

pub use crate::pto::PtoModel;
pub use integrator::Integrator;
pub use model::{idx, Clutch, Forces, Lumped, LumpedEquations, Mode, Parameter, PathTilts, State};
