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
//! pressure unit, each with its pump work booked; [`seek`] the perturb-and-observe
//! extremum seeker that tunes a set-point on the measured net power. [`inertia`] puts
//! them together as the supplementary-inertia controller, [`stiffness`] as the CSM's;
//! [`hooks_for`] gives the controllers a scenario enables.

pub mod fuzzy;
pub mod hydraulics;
pub mod identify;
pub mod inertia;
pub mod seek;
pub mod stiffness;

use crate::model::{Actuators, Hooks, ModelError, NoHooks};
use crate::pto::PtoModel;
use crate::scenario::{InertiaMode, StiffnessMode};
use crate::setup::{self, Setup};
use crate::signals::Sample;

pub use inertia::InertiaController;
pub use stiffness::StiffnessController;

/// Several controllers acting together, in order: each sees the actuators as the one
/// before left them.
pub struct Controllers(pub Vec<Box<dyn Hooks>>);

impl Hooks for Controllers {
    fn before_step(&mut self, time_s: f64, sample: &Sample, actuators: &mut Actuators) {
        for h in &mut self.0 {
            h.before_step(time_s, sample, actuators);
        }
    }
    fn samples_every_step(&self) -> bool {
        self.0.iter().any(|h| h.samples_every_step())
    }
    fn reads_samples(&self) -> bool {
        self.0.iter().any(|h| h.reads_samples())
    }
    fn energy_drawn_j(&self) -> f64 {
        self.0.iter().map(|h| h.energy_drawn_j()).sum()
    }
    fn fill_sample(&self, sample: &mut Sample) {
        for h in &self.0 {
            h.fill_sample(sample);
        }
    }
    fn failure(&self) -> Option<String> {
        self.0.iter().find_map(|h| h.failure())
    }
    /// Every controller takes the settings; the first that cannot says why (the others
    /// have taken theirs: a change is checked before it is applied).
    fn retune(&mut self, control: &crate::scenario::Control) -> Result<(), String> {
        let mut first = Ok(());
        let mut any = false;
        for h in &mut self.0 {
            match h.retune(control) {
                Ok(()) => any = true,
                Err(e) if first.is_ok() => first = Err(e),
                Err(_) => {}
            }
        }
        if any {
            Ok(())
        } else {
            first
        }
    }
}

/// The controllers a scenario's `[control]` table enables, as hooks (the passive rig's
/// [`NoHooks`] when none is).
pub fn hooks_for(setup: &Setup) -> Result<Box<dyn Hooks>, ModelError> {
    let c = &setup.scenario.control;
    let inertia = c.inertia.enabled;
    let stiffness = c.stiffness.mode != StiffnessMode::Off;
    if inertia && !matches!(setup::pto_model(&setup.scenario), PtoModel::Brmc(_)) {
        return Err(ModelError::Actuator(
            "control.inertia.enabled = true needs the rig's PTO (pto.enabled = true, no \
             pto.linear_damping_n_s_m): the inertia acts through the flywheel"
                .into(),
        ));
    }
    // A locked HFW is part of the rig (its branch is the model's), with no controller.
    let inertia = inertia && c.inertia.mode != InertiaMode::Locked;
    if !inertia && !stiffness {
        return Ok(Box::new(NoHooks));
    }
    let mut all: Vec<Box<dyn Hooks>> = Vec::new();
    if inertia {
        all.push(Box::new(InertiaController::new(setup)?));
    }
    if stiffness {
        all.push(Box::new(StiffnessController::new(setup)?));
    }
    Ok(if all.len() == 1 {
        all.remove(0)
    } else {
        Box::new(Controllers(all))
    })
}
