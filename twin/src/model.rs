//! The model contract. A model is "how the mechanism between buoy and brake is
//! represented"; the driver ([`crate::run::drive`]) owns the loop, as with Rapier's
//! pipeline or diffsol's solvers: it asks the model to advance one fixed step, reads its
//! time, its current [`Sample`] and its energy [`Ledger`], and between steps lets the
//! [`Hooks`] (controllers) write the actuator inputs the model declares.

use std::fmt;
use std::str::FromStr;

use crate::energy::Ledger;
use crate::scenario::ScenarioError;
use crate::signals::{MechanismState, Sample};

/// Which model represents the mechanism.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ModelKind {
    /// The study's lumped hybrid model (MODEL.md §2).
    Lumped,
    /// The mechanism as rigid bodies in Rapier, with compliant meshes and clutches.
    Multibody,
}

impl ModelKind {
    /// Every model, in a stable order.
    pub const ALL: [ModelKind; 2] = [ModelKind::Lumped, ModelKind::Multibody];

    /// The model's name as the command line and the outputs spell it.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Lumped => "lumped",
            ModelKind::Multibody => "multibody",
        }
    }
}

impl fmt::Display for ModelKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ModelKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        ModelKind::ALL
            .into_iter()
            .find(|k| k.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| {
                let known: Vec<&str> = ModelKind::ALL.iter().map(|k| k.name()).collect();
                format!("unknown model {s:?}: expected one of {}", known.join(", "))
            })
    }
}

/// Why a model could not be built or could not go on.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The state blew up: a state not finite, the buoy off the shaft or past its
    /// end-stops, a gear mesh's teeth through each other, a runaway energy residual.
    #[error(
        "the simulation went unstable at t = {time_s:.4} s: {what}; the model stepped at \
         {dt_s} s: if that is too large, try simulation.dt_s = {try_dt_s}; else check the \
         scenario's parameters"
    )]
    Unstable {
        /// When.
        time_s: f64,
        /// What diverged, and its likely cause.
        what: String,
        /// The step that was used.
        dt_s: f64,
        /// A step that should work ([`step_that_works_s`]).
        try_dt_s: f64,
    },
    /// The step is too large for the integrator.
    #[error("{0}")]
    StepTooLarge(String),
    /// The mechanism description or a model parameter is wrong.
    #[error("{0}")]
    Mechanism(String),
    /// A hook wrote an actuator input the model does not have, or an impossible value.
    #[error("{0}")]
    Actuator(String),
    /// The scenario does not fit the model.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
}

/// A time step that should work where `dt_s` blew up, at most `limit_s` (a stability
/// bound, e.g. 1/√(k/m)/2 of the stiffest element involved; infinite when none is
/// known): a quarter of `dt_s`, or the limit if smaller, rounded down to 1, 2 or 5 × 10ⁿ
/// s so that it reads as a value to type.
pub fn step_that_works_s(dt_s: f64, limit_s: f64) -> f64 {
    let x = (0.25 * dt_s).min(limit_s);
    if !(x.is_finite() && x > 0.0) {
        return 1e-4;
    }
    let decade = 10f64.powf(x.log10().floor());
    let mantissa = x / decade;
    let nice = if mantissa >= 5.0 {
        5.0
    } else if mantissa >= 2.0 {
        2.0
    } else {
        1.0
    };
    // Formatted through the shortest round-trip text: 0.0005, not 0.0005000000000000001.
    format!("{:.1e}", nice * decade)
        .parse()
        .unwrap_or(nice * decade)
}

impl ModelError {
    /// [`ModelError::Unstable`] at `time_s`: `what` went wrong with the step `dt_s`; the
    /// step suggested is [`step_that_works_s`]`(dt_s, limit_s)`.
    pub fn unstable(time_s: f64, what: impl Into<String>, dt_s: f64, limit_s: f64) -> Self {
        ModelError::Unstable {
            time_s,
            what: what.into(),
            dt_s,
            try_dt_s: step_that_works_s(dt_s, limit_s),
        }
    }

    /// Whether the error is the user's input (exit code 2) rather than a failed run.
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, ModelError::Unstable { .. })
    }
}

/// What happened in one step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StepReport {
    /// Mode-switch events in the step (located events of the lumped model; clutch
    /// engagements and releases, mesh impacts and stiction onsets of the multibody one).
    pub events: u64,
}

/// A clutch that engages again within this time of its release is still in the same
/// engagement, s: a compliant sprag (the multibody model's, 2e4 N·m/rad with a damping
/// ratio of about 0.05) rings at about 6 ms when it takes the flywheel, and a step fine
/// enough to resolve the ring lets its torque touch zero and come back once or twice,
/// 0.2–16 ms apart. Counted raw, its engagements then grow as the step shrinks (20, 30,
/// 52 in ch3-case2's window at 5, 0.3125 and 0.156 ms), while its episodes stay 20. A
/// wave's free-running intervals are hundreds of milliseconds.
pub const ENGAGEMENT_CHATTER_S: f64 = 0.025;

/// Running counts of a model since t = 0.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counters {
    /// Fixed steps taken.
    pub steps: u64,
    /// Mode-switch events.
    pub events: u64,
    /// Clutch engagements.
    pub engagements: u64,
    /// Clutch engagements that follow at least [`ENGAGEMENT_CHATTER_S`] of free running:
    /// the engagements without the chatter of a compliant sprag's ring-down.
    pub engagement_episodes: u64,
    /// Times the shaft stuck.
    pub sticks: u64,
    /// Mesh impacts (teeth closing after separating across the backlash).
    pub impacts: u64,
    /// Contacts with the shaft's end-stops.
    pub end_stop_hits: u64,
}

/// Actuator inputs: what a controller may change between steps.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Actuators {
    /// R_u of the brake law (3.16).
    pub load_coefficient_n_m_s_rad: f64,
    /// Flywheel inertia on the output shaft.
    pub flywheel_inertia_kg_m2: f64,
    /// An extra force on the buoy along the shaft (an actuator between frame and shaft).
    pub buoy_force_n: f64,
    /// The inertia of the variable-inertia flywheel on its rack branch (the chamber's,
    /// `control.inertia.branch = "rack"`).
    pub hfw_inertia_kg_m2: f64,
    /// The target of the frame's tilt servo, rad (the frame follows it at
    /// `scenario::TILT_CHANGE_RATE_RAD_S`; a model whose frame is held fixed keeps it at
    /// its tilt and does not declare it).
    pub frame_tilt_rad: f64,
}

impl Actuators {
    /// Actuator values a model can take: finite, a non-negative load, a positive inertia
    /// (checked where they change from `self`).
    pub fn check_change(&self, a: &Actuators) -> Result<(), ModelError> {
        if !(a.load_coefficient_n_m_s_rad.is_finite() && a.load_coefficient_n_m_s_rad >= 0.0) {
            return Err(ModelError::Actuator(format!(
                "load coefficient must be finite and ≥ 0 N·m·s/rad, got {}",
                a.load_coefficient_n_m_s_rad
            )));
        }
        let inertia_changed = a.flywheel_inertia_kg_m2 != self.flywheel_inertia_kg_m2;
        if inertia_changed
            && !(a.flywheel_inertia_kg_m2.is_finite() && a.flywheel_inertia_kg_m2 > 0.0)
        {
            return Err(ModelError::Actuator(format!(
                "flywheel inertia must be finite and > 0 kg·m², got {}",
                a.flywheel_inertia_kg_m2
            )));
        }
        if a.hfw_inertia_kg_m2 != self.hfw_inertia_kg_m2
            && !(a.hfw_inertia_kg_m2.is_finite() && a.hfw_inertia_kg_m2 > 0.0)
        {
            return Err(ModelError::Actuator(format!(
                "the HFW's inertia must be finite and > 0 kg·m², got {}",
                a.hfw_inertia_kg_m2
            )));
        }
        if a.frame_tilt_rad != self.frame_tilt_rad
            && !(a.frame_tilt_rad.is_finite()
                && (0.0..std::f64::consts::FRAC_PI_2).contains(&a.frame_tilt_rad))
        {
            return Err(ModelError::Actuator(format!(
                "the frame's tilt must be finite, 0 ≤ β < 90°, got {} rad",
                a.frame_tilt_rad
            )));
        }
        if !a.buoy_force_n.is_finite() {
            return Err(ModelError::Actuator(format!(
                "the force on the buoy must be finite, got {} N",
                a.buoy_force_n
            )));
        }
        Ok(())
    }
}

/// Which actuator inputs a model has.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ActuatorSet {
    /// The brake's load coefficient.
    pub load_coefficient: bool,
    /// The flywheel inertia.
    pub flywheel_inertia: bool,
    /// An extra force on the buoy.
    pub buoy_force: bool,
    /// The HFW's inertia on its rack branch.
    pub hfw_inertia: bool,
    /// The frame's tilt (a frame on its servo).
    pub frame_tilt: bool,
}

impl ActuatorSet {
    /// Names the first input that `next` changes from `now` but the set does not have.
    pub fn undeclared_change(&self, now: &Actuators, next: &Actuators) -> Option<&'static str> {
        if !self.load_coefficient
            && next.load_coefficient_n_m_s_rad != now.load_coefficient_n_m_s_rad
        {
            return Some("load_coefficient_n_m_s_rad");
        }
        if !self.flywheel_inertia && next.flywheel_inertia_kg_m2 != now.flywheel_inertia_kg_m2 {
            return Some("flywheel_inertia_kg_m2");
        }
        if !self.buoy_force && next.buoy_force_n != now.buoy_force_n {
            return Some("buoy_force_n");
        }
        if !self.hfw_inertia && next.hfw_inertia_kg_m2 != now.hfw_inertia_kg_m2 {
            return Some("hfw_inertia_kg_m2");
        }
        if !self.frame_tilt && next.frame_tilt_rad != now.frame_tilt_rad {
            return Some("frame_tilt_rad");
        }
        None
    }
}

/// A change of the model itself between two steps: not an actuator input (a controller's
/// set-point, [`Actuators`]) nor a controller's setting ([`Hooks::retune`]), but what
/// the model is made of — its wave and its mechanism's losses. The hooks hand them
/// to the driver ([`Hooks::take_model_changes`]), which gives them to the model
/// ([`Model::apply_change`]) before the step, for every user of the driver.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ModelChange {
    /// A new incident wave: its field with the phases continued at the change, faded in
    /// over one of its periods ([`crate::waves::WaveChange`]).
    Wave(Box<crate::waves::WaveChange>),
    /// New losses of the mechanism (`[pto.losses]` as the change leaves it: a clutch
    /// that drags more, a worn mesh), from the next step on. Losses dissipate and store
    /// nothing, so the energy audit needs no booking at the change.
    Losses(crate::pto::MechanismLosses),
}

impl ModelChange {
    /// What changes, for messages (`the wave`).
    pub fn what(&self) -> &'static str {
        match self {
            ModelChange::Wave(_) => "the wave",
            ModelChange::Losses(_) => "the mechanism's losses",
        }
    }
}

/// The contract every model implements. The caller owns the loop.
pub trait Model {
    /// Which model this is.
    fn kind(&self) -> ModelKind;
    /// The fixed step the model advances by.
    fn dt_s(&self) -> f64;
    /// The model's clock (steps × dt, on the grid).
    fn time_s(&self) -> f64;
    /// Advances one step; `Err` when the state went unstable (the error names the step).
    fn step(&mut self) -> Result<StepReport, ModelError>;
    /// The output sample at the current time.
    fn sample(&mut self) -> Sample;
    /// Keeps, from now on, what each step needs for [`Model::sample_inside`] (its
    /// dense output); false when the model has none (it is then sampled only at the
    /// ends of its steps).
    fn keep_dense_output(&mut self) -> bool {
        false
    }
    /// The output sample at `time_s` inside the last step (from its start to its end),
    /// from the step's dense output; `None` without one.
    fn sample_inside(&mut self, _time_s: f64) -> Option<Sample> {
        None
    }
    /// Cumulative work of every force element and loss, and the stored energy, now.
    fn ledger(&mut self) -> Ledger;
    /// Running counts since t = 0.
    fn counters(&self) -> Counters;
    /// Shaft displacement now (the window's amplitude is taken from it).
    fn shaft_position_m(&self) -> f64;
    /// Whether a clutch is engaged now.
    fn clutch_engaged(&self) -> bool;
    /// The lowest and highest shaft position within the last step (the figures' buoy
    /// amplitude): by default its end's, which a model that knows its turning points
    /// inside the step refines.
    fn step_position_range_m(&self) -> (f64, f64) {
        let p = self.shaft_position_m();
        (p, p)
    }
    /// The time a clutch was engaged during the last step: by default the whole step
    /// when it ends engaged, which a model that locates its engagements refines.
    fn step_engaged_time_s(&self) -> f64 {
        if self.clutch_engaged() {
            self.dt_s()
        } else {
            0.0
        }
    }
    /// The impacts and engagements since the last call, each with the coupling damping
    /// its episode took since then ([`crate::impacts`]); none for a model without a
    /// mechanism.
    fn take_priced_events(&mut self) -> Vec<crate::impacts::PricedEvent> {
        Vec::new()
    }
    /// The mechanism's internal forces now (models that have them).
    fn mechanism_state(&self) -> Option<MechanismState> {
        None
    }
    /// The actuator inputs the model has.
    fn declared_actuators(&self) -> ActuatorSet;
    /// The actuator inputs now.
    fn actuators(&self) -> Actuators;
    /// Sets actuator inputs (only those the model declares may differ from
    /// [`Model::actuators`]; the driver checks). Work an actuator does on the mechanism
    /// is booked in the ledger's control work.
    fn set_actuators(&mut self, next: &Actuators) -> Result<(), ModelError>;
    /// Takes a change of the model itself between two steps ([`ModelChange`]), from the
    /// next step on. By default a model takes none: `Err` says which.
    fn apply_change(&mut self, change: &ModelChange) -> Result<(), ModelError> {
        Err(ModelError::Actuator(format!(
            "the {} model cannot take a change of {} during a run",
            self.kind(),
            change.what()
        )))
    }
}

/// Called by the driver between steps: read the latest sample, write the actuator
/// inputs. The defaults do nothing.
pub trait Hooks {
    /// Before the step that starts at `time_s`. `sample` is the latest output sample
    /// (or, when [`Hooks::samples_every_step`] is true, the sample at `time_s`).
    fn before_step(&mut self, _time_s: f64, _sample: &Sample, _actuators: &mut Actuators) {}
    /// Whether [`Hooks::before_step`] needs a fresh sample at every step (costs a sample
    /// evaluation per step); otherwise it sees the latest output sample.
    fn samples_every_step(&self) -> bool {
        false
    }
    /// Whether [`Hooks::before_step`] reads the sample it is given (by default it
    /// does). Hooks that do not, with an observer that reads none
    /// ([`crate::run::Observer::reads_samples`]), let the driver compute no sample.
    fn reads_samples(&self) -> bool {
        true
    }
    /// Energy the hooks have drawn from outside the mechanism since t = 0 (a
    /// controller's pump work), J; the driver reports it and the net generated energy.
    fn energy_drawn_j(&self) -> f64 {
        0.0
    }
    /// Writes the hooks' own state into an output sample (their rows of the signal
    /// table: a controller's targets, plant states, identified wave).
    fn fill_sample(&self, _sample: &mut Sample) {}
    /// Why the hooks cannot go on (a controller's plant failed); the driver stops the
    /// run with it after [`Hooks::before_step`].
    fn failure(&self) -> Option<String> {
        None
    }
    /// Takes the settings of `[control]` a timed change has left (a controller's mode or
    /// set-point, `scenario::CHANGE_KEYS`), from the next step on; `Err` says why the
    /// hooks cannot (by default they have nothing to retune).
    fn retune(&mut self, _control: &crate::scenario::Control) -> Result<(), String> {
        Err("no controller of this run takes that setting".into())
    }
    /// The changes of the model itself the hooks asked for at the last
    /// [`Hooks::before_step`] ([`ModelChange`]: a new wave), taken: the driver applies
    /// them before the step. By default none.
    fn take_model_changes(&mut self) -> Vec<ModelChange> {
        Vec::new()
    }
}

/// Hooks that do nothing: the passive rig.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoHooks;
impl Hooks for NoHooks {
    fn reads_samples(&self) -> bool {
        false
    }
}

/// A load coefficient that steps to a new value at a given time (a scheduled change of
/// the brake's set point).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadStep {
    /// When the load changes.
    pub at_s: f64,
    /// R_u from then on.
    pub load_coefficient_n_m_s_rad: f64,
}

impl Hooks for LoadStep {
    fn reads_samples(&self) -> bool {
        false
    }
    fn before_step(&mut self, time_s: f64, _sample: &Sample, actuators: &mut Actuators) {
        if time_s >= self.at_s {
            actuators.load_coefficient_n_m_s_rad = self.load_coefficient_n_m_s_rad;
        }
    }
}
