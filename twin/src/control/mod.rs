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
//! pressure unit, each with its pump work booked. [`inertia`] puts them together as the
//! supplementary-inertia controller; [`hooks_for`] gives the controllers a scenario
//! enables.

pub mod fuzzy;
pub mod hydraulics;
pub mod identify;
pub mod inertia;

use crate::model::{Hooks, ModelError, NoHooks};
use crate::pto::PtoModel;
use crate::setup::{self, Setup};

pub use inertia::InertiaController;

/// The controllers a scenario's `[control]` table enables, as hooks (the passive rig's
/// [`NoHooks`] when none is).
pub fn hooks_for(setup: &Setup) -> Result<Box<dyn Hooks>, ModelError> {
    if !setup.scenario.control.inertia.enabled {
        return Ok(Box::new(NoHooks));
    }
    if !matches!(setup::pto_model(&setup.scenario), PtoModel::Brmc(_)) {
        return Err(ModelError::Actuator(
            "control.inertia.enabled = true needs the rig's PTO (pto.enabled = true, no \
             pto.linear_damping_n_s_m): the inertia acts through the flywheel"
                .into(),
        ));
    }
    Ok(Box::new(InertiaController::new(setup)?))
}
