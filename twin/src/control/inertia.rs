//! The supplementary-inertia controller (MODEL.md §6) as [`Hooks`]: the wave identified
//! from the buoy's motion sets a desired supplementary mass, a fuzzy-tuned PID drives the
//! EHA's motor from the mass error, the EHA moves the HFW chamber's piston, and the
//! chamber's inertia goes to the model through an inertia actuator (which changes it at
//! constant momentum and books the work): the HFW's own on its rack branch
//! (`control.inertia.branch = "rack"`, the study's layout), or the flywheel's on the
//! output shaft (`"output"`, where the chamber replaces the conventional flywheel). Both
//! models take it the same way.
//!
//! Desired mass: the engaged buoy's natural frequency is ω_n² = S/(M + A + m_s), S the
//! hydrostatic stiffness and M + A the buoy's mass with its added mass along the shaft,
//! m_s = I·(k_h/r_h)² the chamber's inertia reflected at the rack through its own pinion
//! and gear stage (on the output shaft: I·(k_g/r_p)² with the flywheel's other parts). The controller asks
//! for m_s = S/ω² − (M + A) at the identified frequency ω, within what the chamber can
//! reach, and backs it off by a tenth of the chamber's span whenever the buoy's largest
//! excursion over the last interval passes `stroke_margin × buoy.stroke_m` (more mass
//! near resonance means more motion). Between updates the mass loop tracks a steady
//! target; within 2 kg of it the EHA locks and holds the inertia without power.

use super::fuzzy::{FuzzyPid, FuzzyPidConfig, FuzzyTuner, PidGains};
use super::hydraulics::{Eha, HfwChamber};
use super::identify::{IdentifierConfig, PeriodMethod, WaveIdentifier};
use super::seek::{SeekConfig, Seeker};
use crate::hydro::force::{HEAVE, SURGE};
use crate::model::{Actuators, Hooks, ModelError};
use crate::scenario::{HfwBranchPlace, InertiaMode};
use crate::setup::Setup;
use crate::signals::Sample;
use std::f64::consts::TAU;

/// The mass error (kg) inside which the EHA locks.
const LOCK_BAND_KG: f64 = 2.0;

/// The fuzzy PID of the mass loop. The plant is an integrator: the motor speed moves
/// the piston at D_p·ω_m/A and the reflected mass by dm/dx per metre, about 0.9 kg/s
/// per rad/s for the default chamber; K_P from 0.5 to 2 rad/s per kg gives closed-loop
/// time constants of 2 s to 0.6 s, the fuzzy tuner raising it for large errors.
fn mass_loop(motor_speed_max_rad_s: f64) -> FuzzyPidConfig {
    FuzzyPidConfig {
        gains_min: PidGains {
            proportional_rad_s_per_kg: 0.5,
            integral_rad_s_per_kg_s: 0.0,
            derivative_rad_per_kg: 0.0,
        },
        gains_span: PidGains {
            proportional_rad_s_per_kg: 1.5,
            integral_rad_s_per_kg_s: 0.2,
            derivative_rad_per_kg: 0.05,
        },
        error_scale_kg: 500.0,
        error_rate_scale_kg_s: 500.0,
        speed_min_rad_s: -motor_speed_max_rad_s,
        speed_max_rad_s: motor_speed_max_rad_s,
        derivative_filter_s: 0.1,
        tuner: FuzzyTuner::default(),
    }
}

/// The HFW-EHA with its controller.
#[derive(Debug)]
pub struct InertiaController {
    identifier: WaveIdentifier,
    pid: FuzzyPid,
    eha: Eha,
    /// (k_h/r_h)² on the rack branch, (k_g/r_p)² on the output shaft.
    ratio_sq_per_m2: f64,
    /// Whether the chamber is on its rack branch (else on the output shaft).
    on_rack: bool,
    /// The scenario's flywheel inertia minus the empty chamber's: what turns besides it.
    other_inertia_kg_m2: f64,
    stiffness_n_m: f64,
    mass_kg: f64,
    stroke_limit_m: f64,
    update_interval_s: f64,
    next_update_s: f64,
    /// The sample period and the index of the next sample.
    sample_interval_s: f64,
    next_sample: u64,
    reach_kg: (f64, f64),
    desired_kg: f64,
    frequency_rad_s: f64,
    excursion_m: f64,
    last_time_s: Option<f64>,
    failure: Option<String>,
    /// The extremum seeker of `mode = "seek"` (over the reach, kg).
    seeker: Option<Seeker>,
    /// Its measured settings so far (the stroke is judged per setting).
    seeker_evaluations: u64,
}

fn setup_error(what: impl std::fmt::Display) -> ModelError {
    ModelError::Actuator(format!("the inertia controller: {what}"))
}

impl InertiaController {
    /// The controller of a prepared scenario with a BRMC (`control.inertia`).
    pub fn new(setup: &Setup) -> Result<Self, ModelError> {
        let scn = &setup.scenario;
        let chamber = HfwChamber::new(scn.control.inertia.chamber)
            .map_err(|e| setup_error(format!("[control.inertia.chamber]: {e}")))?;
        let (i_min, i_max) = chamber.inertia_span_kg_m2();
        let on_rack = scn.control.inertia.branch == HfwBranchPlace::Rack;
        let ratio = if on_rack {
            scn.control.inertia.gear_ratio / scn.control.inertia.pinion_radius_m
        } else {
            scn.pto.gear_ratio / scn.pto.pinion_radius_m
        };
        let beta = scn.frame.tilt_deg.to_radians();
        let a = setup.hydro.added_mass_kg();
        let mass_kg =
            scn.buoy.mass_kg + a[SURGE] * beta.sin().powi(2) + a[HEAVE] * beta.cos().powi(2);
        let identifier = WaveIdentifier::new(IdentifierConfig {
            method: PeriodMethod::ZeroCrossing,
            ..IdentifierConfig::default()
        })
        .map_err(setup_error)?;
        // On the output shaft the chamber replaces the flywheel, whose other parts turn
        // with it; on its rack branch it turns alone.
        let other = if on_rack {
            0.0
        } else {
            scn.pto.flywheel_inertia_kg_m2 - i_min
        };
        let reach_kg = (
            (other + i_min) * ratio * ratio,
            (other + i_max) * ratio * ratio,
        );
        let seeker = (scn.control.inertia.mode == InertiaMode::Seek)
            .then(|| Seeker::new(reach_kg.0, reach_kg.0, reach_kg.1, SeekConfig::default()));
        Ok(Self {
            identifier,
            pid: FuzzyPid::new(mass_loop(scn.control.inertia.eha.motor_speed_max_rad_s))
                .map_err(setup_error)?,
            eha: Eha::new(scn.control.inertia.eha, chamber, 0.0)
                .map_err(|e| setup_error(format!("[control.inertia.eha]: {e}")))?,
            ratio_sq_per_m2: ratio * ratio,
            on_rack,
            other_inertia_kg_m2: other,
            stiffness_n_m: setup.hydro.heave_stiffness_n_m * beta.cos().powi(2),
            mass_kg,
            stroke_limit_m: scn.control.inertia.stroke_margin * scn.buoy.stroke_m,
            update_interval_s: scn.control.inertia.update_interval_s,
            next_update_s: 0.0,
            sample_interval_s: scn.control.inertia.sample_interval_s,
            next_sample: 0,
            reach_kg,
            desired_kg: reach_kg.0,
            frequency_rad_s: 0.0,
            excursion_m: 0.0,
            last_time_s: None,
            failure: None,
            seeker,
            seeker_evaluations: 0,
        })
    }

    /// The inertia the chamber gives now (what the actuator is set to: the chamber's on
    /// its rack branch, the flywheel's on the output shaft).
    pub fn inertia_kg_m2(&self) -> f64 {
        self.other_inertia_kg_m2 + self.eha.inertia_kg_m2()
    }

    /// That inertia reflected at the rack.
    pub fn supplementary_mass_kg(&self) -> f64 {
        self.inertia_kg_m2() * self.ratio_sq_per_m2
    }

    /// The mass the controller asks for.
    pub fn desired_mass_kg(&self) -> f64 {
        self.desired_kg
    }

    /// The supplementary mass that tunes the buoy to `omega_rad_s`, within reach.
    pub fn tuned_mass_kg(&self, omega_rad_s: f64) -> f64 {
        let (lo, hi) = self.reach_kg;
        (self.stiffness_n_m / (omega_rad_s * omega_rad_s) - self.mass_kg).clamp(lo, hi)
    }

    /// The energy the EHA's motor has drawn.
    pub fn pump_work_j(&self) -> f64 {
        self.eha.energy().pump_work_j
    }

    /// `seek`: the seeker's mass, kept below the present one while the buoy has gone
    /// past the stroke margin during the last setting.
    fn seek_target(&mut self, time_s: f64, generated_energy_j: f64) {
        let Some(seeker) = self.seeker.as_mut() else {
            return;
        };
        let Some(omega) = self.identifier.frequency_after_rad_s(2.0) else {
            return;
        };
        self.frequency_rad_s = omega;
        let net_j = generated_energy_j - self.eha.energy().pump_work_j;
        let mut target = seeker.update(time_s, net_j, TAU / omega);
        if seeker.evaluations() != self.seeker_evaluations {
            self.seeker_evaluations = seeker.evaluations();
            if self.excursion_m > self.stroke_limit_m {
                let (lo, hi) = self.reach_kg;
                target = target
                    .min(self.supplementary_mass_kg() - 0.1 * (hi - lo))
                    .max(lo);
            }
            self.excursion_m = 0.0;
        }
        self.desired_kg = target;
    }

    fn choose_target(&mut self) {
        let Some(omega) = self.identifier.frequency_after_rad_s(2.0) else {
            return;
        };
        self.frequency_rad_s = omega;
        let mut target = self.tuned_mass_kg(omega);
        if self.excursion_m > self.stroke_limit_m {
            let (lo, hi) = self.reach_kg;
            target = target
                .min(self.supplementary_mass_kg() - 0.1 * (hi - lo))
                .max(lo);
        }
        self.desired_kg = target;
        self.excursion_m = 0.0;
    }
}

impl Hooks for InertiaController {
    /// `control.inertia.mode` between `rule` and `seek`: `seek` starts its search from the
    /// mass asked for now, `rule` re-chooses at once.
    fn retune(&mut self, control: &crate::scenario::Control) -> Result<(), String> {
        match control.inertia.mode {
            InertiaMode::Seek => {
                if self.seeker.is_none() {
                    let start = self.desired_kg.clamp(self.reach_kg.0, self.reach_kg.1);
                    self.seeker = Some(Seeker::new(
                        start,
                        self.reach_kg.0,
                        self.reach_kg.1,
                        SeekConfig::default(),
                    ));
                    self.seeker_evaluations = 0;
                }
            }
            InertiaMode::Rule => {
                if self.seeker.take().is_some() {
                    self.next_update_s = 0.0;
                }
            }
            InertiaMode::Locked => {
                return Err("control.inertia.mode: expected rule or seek during a run".into())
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
        self.excursion_m = self.excursion_m.max(sample.buoy_position_m.abs());
        if self.seeker.is_some() {
            self.seek_target(time_s, sample.generated_energy_j);
        } else if time_s >= self.next_update_s {
            self.choose_target();
            self.next_update_s = time_s + self.update_interval_s;
        }
        // A sampled-data controller: the mass loop and the EHA act at its own sample
        // times (k·T, within rounding of the step grid); between them the actuator holds.
        let tick_s = self.next_sample as f64 * self.sample_interval_s;
        if time_s + 1e-9 * self.sample_interval_s < tick_s {
            return;
        }
        self.next_sample = (time_s / self.sample_interval_s + 1e-9).floor() as u64 + 1;
        let Some(t0) = self.last_time_s.replace(time_s) else {
            return;
        };
        let dt = time_s - t0;
        let error = self.desired_kg - self.supplementary_mass_kg();
        let lock = error.abs() < LOCK_BAND_KG;
        self.eha.set_lock(lock);
        let speed = if lock {
            0.0
        } else {
            self.pid.update(error, dt)
        };
        let chamber_speed = if self.on_rack {
            sample.hfw_speed_rad_s
        } else {
            sample.flywheel_speed_rad_s
        };
        if let Err(e) = self.eha.step(dt, speed, chamber_speed) {
            self.failure = Some(format!(
                "the inertia controller's EHA at t = {time_s:.3} s: {e}"
            ));
            return;
        }
        if self.on_rack {
            actuators.hfw_inertia_kg_m2 = self.inertia_kg_m2();
        } else {
            actuators.flywheel_inertia_kg_m2 = self.inertia_kg_m2();
        }
    }

    fn energy_drawn_j(&self) -> f64 {
        self.pump_work_j()
    }

    fn fill_sample(&self, s: &mut Sample) {
        s.identified_frequency_rad_s = self.frequency_rad_s;
        s.desired_mass_kg = self.desired_kg;
        s.supplementary_mass_kg = self.supplementary_mass_kg();
        s.hfw_piston_position_m = self.eha.position_m();
        s.hfw_motor_speed_rad_s = self.eha.motor_speed_rad_s();
        s.hfw_fill_fraction = self.eha.position_m() / self.eha.chamber().params().stroke_m;
        (s.hfw_pressure_a_pa, s.hfw_pressure_b_pa) = self.eha.pressures_pa();
        s.hfw_locked = u8::from(self.eha.locked());
        s.control_energy_j = self.pump_work_j();
    }

    fn failure(&self) -> Option<String> {
        self.failure.clone()
    }
}
