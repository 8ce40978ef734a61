//! The control layer: controllers that act on a model through the contract's
//! [`Hooks`](crate::model::Hooks), reading the latest [`Sample`](crate::signals::Sample)
//! and writing the [`Actuators`](crate::model::Actuators) the model declares (MODEL.md
//! §6–§7: the supplementary inertia of the HFW-EHA, the control stiffness mechanism).
//!
//! The building blocks here know no model: [`fuzzy`] is the fuzzy-tuned PID of MODEL.md
//! §6 (five triangular sets, the study's rule table, max–min inference, centroid and
//! sigmoid), [`identify`] the wave identifier that estimates the period of the sea from
//! a measured signal (buoy motion or a wave gauge) one sample at a time, and
//! [`hydraulics`] the plants they drive: the variable-inertia flywheel's chamber and its
//! electro-hydrostatic actuator, and the control stiffness mechanism's cylinders and
//! pressure unit, each with its pump work booked.

pub mod fuzzy;
pub mod hydraulics;
pub mod identify;
