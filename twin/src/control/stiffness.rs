//! The control stiffness mechanism (MODEL.md §7) as [`Hooks`]: four cylinders in the
//! buoy whose net vertical force n·F_cyl·z/√(z² + R²) is a negative spring, softening the
//! hydrostatic stiffness S_b so the natural frequency √((S_b + K_add)/(M + A)) moves down
//! to the wave's. `fixed` holds the cylinder force given; `auto` chooses the force that
//! brings the natural frequency to the identified wave frequency (bounded to what the
//! pressure unit can give); `seek` finds the force whose measured mean power, net of the
//! pump's, is highest ([`super::seek`]), whatever a model of the rig says. A PID pressure loop realises the force; the force on
//! the buoy goes to the model through the buoy-force actuator (its work booked as control
//! work), the pump's energy is what the hooks draw.

use super::hydraulics::Csm;
use super::identify::{IdentifierConfig, PeriodMethod, WaveIdentifier};
use super::seek::{SeekConfig, Seeker};
use crate::hydro::force::{HEAVE, SURGE};
use crate::model::{Actuators, Hooks, ModelError};
use crate::scenario::StiffnessMode;
use crate::setup::Setup;
use crate::signals::Sample;
use std::f64::consts::TAU;

/// The CSM with its force set-point.
#[derive(Debug)]
pub struct StiffnessController {
    csm: Csm,
    identifier: WaveIdentifier,
    /// `Some(F)` for `fixed`, `None` for `auto` and `seek`.
    fixed_force_n: Option<f64>,
    /// The extremum seeker of `seek`.
    seeker: Option<Seeker>,
    /// The range `seek` searches, N (0 to the unit's maximum or the stable share).
    seek_max_n: f64,
    set_point_n: f64,
    stiffness_n_m: f64,
    mass_kg: f64,
    cos_b: f64,
    frequency_rad_s: f64,
    last_time_s: Option<f64>,
    next_update_s: f64,
    failure: Option<String>,
}

/// The share of the hydrostatic stiffness S_b that `seek` may cancel: the cylinders'
/// negative spring n·F_cyl/R at small heave stays below 0.9 S_b, so the buoy keeps a
/// restoring force (past S_b it has none, sits on an end-stop and generates nothing,
/// a flat result a seeker cannot climb out of).
const STABLE_SHARE: f64 = 0.9;

/// How often `auto` re-chooses the force from the identified wave, s.
const UPDATE_INTERVAL_S: f64 = 2.0;

fn setup_error(what: impl std::fmt::Display) -> ModelError {
    ModelError::Actuator(format!("the stiffness controller: {what}"))
}

impl StiffnessController {
    /// The controller of a prepared scenario (`control.stiffness`, mode `fixed` or
    /// `auto`). The mass it tunes is the buoy's with its added mass along the shaft, as
    /// MODEL.md §7's ω_n = √((S_b + K_add)/(m_b + m_∞)) has it: not the conventional
    /// flywheel's inertia reflected at the rack, which moves with the buoy only while a
    /// one-way clutch drives it (adding its 1,120 kg put the chapter-5 rig's natural
    /// frequency below every wave, and the rule then asked for no force at all).
    pub fn new(setup: &Setup) -> Result<Self, ModelError> {
        let scn = &setup.scenario;
        let c = &scn.control.stiffness;
        let fixed = match c.mode {
            StiffnessMode::Fixed => Some(c.cylinder_force_n),
            _ => None,
        };
        let beta = scn.frame.tilt_deg.to_radians();
        let a = setup.hydro.added_mass_kg();
        let mass_kg =
            scn.buoy.mass_kg + a[SURGE] * beta.sin().powi(2) + a[HEAVE] * beta.cos().powi(2);
        let params = c.unit;
        let stable_n = STABLE_SHARE * setup.hydro.heave_stiffness_n_m * params.lever_radius_m
            / f64::from(params.cylinder_count.max(1));
        let seek_max_n = params.force_max_n.min(stable_n);
        let seeker = (c.mode == StiffnessMode::Seek)
            .then(|| Seeker::new(c.cylinder_force_n, 0.0, seek_max_n, SeekConfig::default()));
        let initial = match (&seeker, fixed) {
            (Some(s), _) => s.value(),
            (None, f) => f.unwrap_or(0.0),
        };
        Ok(Self {
            csm: Csm::new(params, initial)
                .map_err(|e| setup_error(format!("[control.stiffness.unit]: {e}")))?,
            identifier: WaveIdentifier::new(IdentifierConfig {
                method: PeriodMethod::ZeroCrossing,
                ..IdentifierConfig::default()
            })
            .map_err(setup_error)?,
            fixed_force_n: fixed,
            seeker,
            seek_max_n,
            set_point_n: initial,
            stiffness_n_m: setup.hydro.heave_stiffness_n_m,
            mass_kg,
            cos_b: beta.cos(),
            frequency_rad_s: 0.0,
            last_time_s: None,
            next_update_s: 0.0,
            failure: None,
        })
    }

    /// The cylinder force the pressure unit gives now.
    pub fn cylinder_force_n(&self) -> f64 {
        self.csm.cylinder_force_n()
    }

    /// The energy the pump has drawn.
    pub fn pump_work_j(&self) -> f64 {
        self.csm.energy().pump_work_j
    }
}

impl Hooks for StiffnessController {
    /// `control.stiffness.mode` among `fixed`, `auto` and `seek`, and the force `fixed`
    /// holds (`seek` starts from it).
    fn retune(&mut self, control: &crate::scenario::Control) -> Result<(), String> {
        let c = &control.stiffness;
        match c.mode {
            StiffnessMode::Fixed => {
                self.fixed_force_n = Some(c.cylinder_force_n);
                self.seeker = None;
                self.set_point_n = c.cylinder_force_n;
            }
            StiffnessMode::Auto => {
                if self.fixed_force_n.take().is_some() | self.seeker.take().is_some() {
                    self.next_update_s = 0.0;
                }
            }
            StiffnessMode::Seek => {
                self.fixed_force_n = None;
                if self.seeker.is_none() {
                    let start = c.cylinder_force_n.clamp(0.0, self.seek_max_n);
                    self.seeker = Some(Seeker::new(
                        start,
                        0.0,
                        self.seek_max_n,
                        SeekConfig::default(),
                    ));
                }
            }
            StiffnessMode::Off => {
                return Err(
                    "control.stiffness.mode: expected fixed, auto or seek during a run".into(),
                )
            }
        }
        Ok(())
    }

    fn before_step(&mut self, time_s: f64, sample: &Sample, actuators: &mut Actuators) {
        if self.failure.is_some() {
            return;
        }
        // The identifier ignores a sample it has seen (the latest output sample repeats
        // between output times).
        self.identifier.push(sample.time_s, sample.buoy_position_m);
        if let Some(seeker) = self.seeker.as_mut() {
            if let Some(omega) = self.identifier.frequency_after_rad_s(2.0) {
                self.frequency_rad_s = omega;
                let net_j = sample.generated_energy_j - self.csm.energy().pump_work_j;
                self.set_point_n = seeker.update(time_s, net_j, TAU / omega);
            }
        } else if self.fixed_force_n.is_none() && time_s >= self.next_update_s {
            if let Some(omega) = self.identifier.frequency_after_rad_s(2.0) {
                self.next_update_s = time_s + UPDATE_INTERVAL_S;
                self.frequency_rad_s = omega;
                self.set_point_n = self
                    .csm
                    .stiffness_for(omega, self.mass_kg, self.stiffness_n_m);
            }
        }
        let Some(t0) = self.last_time_s.replace(time_s) else {
            actuators.buoy_force_n = self.csm.force_n(sample.heave_m) * self.cos_b;
            return;
        };
        let dt = time_s - t0;
        let z = sample.heave_m;
        let z_dot = sample.buoy_velocity_m_s * self.cos_b;
        let stepped = self
            .csm
            .set_motion(z, z_dot)
            .and_then(|()| self.csm.step(dt, self.set_point_n));
        if let Err(e) = stepped {
            self.failure = Some(format!(
                "the stiffness controller at t = {time_s:.3} s: {e}"
            ));
            return;
        }
        actuators.buoy_force_n = self.csm.force_n(z) * self.cos_b;
    }

    fn energy_drawn_j(&self) -> f64 {
        self.pump_work_j()
    }

    fn fill_sample(&self, s: &mut Sample) {
        if self.fixed_force_n.is_none() {
            s.identified_frequency_rad_s = self.frequency_rad_s;
        }
        s.csm_cylinder_force_n = self.csm.cylinder_force_n();
        s.csm_force_n = self.csm.force_n(s.heave_m);
        s.csm_set_point_n = self.set_point_n;
        s.csm_node_pressure_pa = self.csm.node_pressure_pa();
        s.csm_low_pressure_pa = self.csm.low_pressure_pa();
        s.csm_command_fraction = self.csm.command();
        s.control_energy_j += self.pump_work_j();
    }

    fn failure(&self) -> Option<String> {
        self.failure.clone()
    }
}
