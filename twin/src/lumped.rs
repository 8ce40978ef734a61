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

use crate::hydro::force::{BuoyHydro, HEAVE, SURGE};
use crate::pto::Brmc;

/// The power take-off of the lumped model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PtoModel {
    /// No PTO: the buoy is free on its shaft (no friction either).
    None,
    /// An ideal linear damper on the shaft, F = −c·l̇.
    LinearDamper {
        /// c.
        damping_n_s_m: f64,
    },
    /// The rig's rack, pinions, one-way clutches, flywheel and brake.
    Brmc(Brmc),
}

/// Clutch mode of the BRMC.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Clutch {
    /// Free-wheeling: the flywheel turns faster than the input imposes (or both rest).
    Free,
    /// Engaged on the up-stroke (+1) or the down-stroke (−1).
    Engaged(i8),
}

/// The discrete part of the state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mode {
    /// Clutch state.
    pub clutch: Clutch,
    /// Whether stiction holds the shaft.
    pub stuck: bool,
}

/// Index of each continuous state.
pub mod idx {
    /// Displacement along the shaft l (m) from static equilibrium.
    pub const POSITION: usize = 0;
    /// l̇ (m/s).
    pub const VELOCITY: usize = 1;
    /// Flywheel speed θ̇ (rad/s), ≥ 0.
    pub const FLYWHEEL_SPEED: usize = 2;
    /// Flywheel angle θ (rad).
    pub const FLYWHEEL_ANGLE: usize = 3;
    /// ∫ F_exc·l̇ dt.
    pub const W_EXCITATION: usize = 4;
    /// ∫ T_u·θ̇ dt (or c·l̇² for the linear damper): generated energy.
    pub const E_BRAKE: usize = 5;
    /// ∫ −F_f·l̇ dt.
    pub const E_FRICTION: usize = 6;
    /// ∫ −F_rad·l̇ dt (radiated, without the added-mass term).
    pub const E_RADIATED: usize = 7;
    /// ∫ −F_drag·l̇ dt.
    pub const E_DRAG: usize = 8;
    /// ∫ R_u·θ̇² dt: the part of the brake energy that is the controlled load.
    pub const E_LOAD: usize = 9;
    /// First radiation state.
    pub const RADIATION: usize = 10;
}

/// Forces and torques at one instant, for outputs and events.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Forces {
    /// Excitation along the shaft.
    pub excitation_n: f64,
    /// Excitation in surge and heave.
    pub excitation_dof_n: [f64; 2],
    /// Radiation along the shaft (without the added-mass term).
    pub radiation_n: f64,
    /// Drag along the shaft.
    pub drag_n: f64,
    /// Buoyancy and weight along the shaft.
    pub hydrostatic_n: f64,
    /// Shaft friction.
    pub friction_n: f64,
    /// Force of the PTO load on the shaft (brake through the BRMC, or damper).
    pub load_n: f64,
    /// Brake torque.
    pub brake_torque_n_m: f64,
    /// Torque through the engaged clutch (0 when free).
    pub clutch_torque_n_m: f64,
    /// l̈.
    pub acceleration_m_s2: f64,
}

impl Forces {
    /// Total PTO force on the shaft (load + friction), F_pto of (3.14).
    pub fn pto_n(&self) -> f64 {
        self.load_n + self.friction_n
    }
}

/// Why a simulation could not finish.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LumpedError {
    /// The state blew up.
    #[error(
        "the simulation went unstable at t = {time_s:.4} s ({what}); reduce simulation.dt_s \
         (now {dt_s} s) or check the scenario's parameters"
    )]
    Unstable {
        /// When.
        time_s: f64,
        /// What diverged.
        what: String,
        /// The step.
        dt_s: f64,
    },
    /// The step is too large for the explicit integrator.
    #[error("{0}")]
    StepTooLarge(String),
}

/// Result of the lumped module.
pub type Result<T> = std::result::Result<T, LumpedError>;

/// The lumped model: the force element, the PTO, the frame tilt, the buoy mass.
#[derive(Debug, Clone)]
pub struct LumpedModel {
    /// Hydrodynamics of the buoy.
    pub hydro: BuoyHydro,
    /// PTO.
    pub pto: PtoModel,
    /// Buoy mass (with shaft and rack).
    pub mass_kg: f64,
    /// Frame tilt β from the vertical.
    pub tilt_rad: f64,
    sin_b: f64,
    cos_b: f64,
    mass_eff_kg: f64,
}

/// Continuous and discrete state of a run.
#[derive(Debug, Clone)]
pub struct State {
    /// Time.
    pub t_s: f64,
    /// Continuous states (see [`idx`]).
    pub y: Vec<f64>,
    /// Discrete mode.
    pub mode: Mode,
}

impl State {
    /// Shaft displacement.
    pub fn position_m(&self) -> f64 {
        self.y[idx::POSITION]
    }
    /// Shaft velocity.
    pub fn velocity_m_s(&self) -> f64 {
        self.y[idx::VELOCITY]
    }
    /// Flywheel speed.
    pub fn flywheel_speed_rad_s(&self) -> f64 {
        self.y[idx::FLYWHEEL_SPEED]
    }
    /// Flywheel angle.
    pub fn flywheel_angle_rad(&self) -> f64 {
        self.y[idx::FLYWHEEL_ANGLE]
    }
}

/// Event kinds, located within a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Event {
    Engage,
    Release,
    FlywheelStops,
    VelocityZero,
    BreakAway,
}

/// Statistics of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counters {
    /// Fixed steps taken.
    pub steps: u64,
    /// Events located.
    pub events: u64,
    /// Clutch engagements.
    pub engagements: u64,
    /// Times the shaft stuck.
    pub sticks: u64,
}

const EVENT_TIME_TOL_S: f64 = 1e-12;

impl LumpedModel {
    /// A model; errors if `dt_s` is too large for the fastest radiation pole.
    pub fn new(hydro: BuoyHydro, pto: PtoModel, mass_kg: f64, tilt_rad: f64) -> Self {
        let (sin_b, cos_b) = tilt_rad.sin_cos();
        let a = hydro.added_mass_kg();
        let mass_eff_kg = mass_kg + a[SURGE] * sin_b * sin_b + a[HEAVE] * cos_b * cos_b;
        Self {
            hydro,
            pto,
            mass_kg,
            tilt_rad,
            sin_b,
            cos_b,
            mass_eff_kg,
        }
    }

    /// Largest step RK4 stays stable at for the fastest radiation pole (|λ·dt| ≤ 2.5).
    pub fn max_stable_dt_s(&self) -> f64 {
        let p = self.hydro.fastest_pole_rad_s();
        if p > 0.0 {
            2.5 / p
        } else {
            f64::INFINITY
        }
    }

    /// Checks a time step against [`Self::max_stable_dt_s`].
    pub fn check_dt(&self, dt_s: f64) -> Result<()> {
        let max = self.max_stable_dt_s();
        if dt_s > max {
            return Err(LumpedError::StepTooLarge(format!(
                "simulation.dt_s = {dt_s} s is too large for stability: the radiation memory's \
                 fastest pole is {:.1} rad/s, so the step must be at most {max:.5} s",
                self.hydro.fastest_pole_rad_s()
            )));
        }
        Ok(())
    }

    /// Mass along the shaft including the added mass carried as inertia.
    pub fn effective_mass_kg(&self) -> f64 {
        self.mass_eff_kg
    }

    /// Number of continuous states.
    pub fn state_len(&self) -> usize {
        idx::RADIATION + self.hydro.radiation_state_len()
    }

    /// The initial state at rest in equilibrium, displaced by `position_m` and moving at
    /// `velocity_m_s` along the shaft.
    pub fn initial_state(&self, position_m: f64, velocity_m_s: f64) -> State {
        let mut y = vec![0.0; self.state_len()];
        y[idx::POSITION] = position_m;
        y[idx::VELOCITY] = velocity_m_s;
        let mut s = State {
            t_s: 0.0,
            y,
            mode: Mode {
                clutch: Clutch::Free,
                stuck: false,
            },
        };
        self.settle(&mut s);
        s
    }

    /// Heave and surge displacement of the buoy for shaft position l.
    pub fn heave_surge_m(&self, position_m: f64) -> (f64, f64) {
        (position_m * self.cos_b, position_m * self.sin_b)
    }

    fn brmc(&self) -> Option<&Brmc> {
        match &self.pto {
            PtoModel::Brmc(b) => Some(b),
            _ => None,
        }
    }

    /// Forces acting on the shaft other than the PTO, at time t with state y.
    fn external(&self, t_s: f64, y: &[f64], f: &mut Forces) {
        let v = y[idx::VELOCITY];
        let vel = [v * self.sin_b, v * self.cos_b];
        let exc = self.hydro.excitation_n(t_s);
        let rad = self.hydro.radiation_n(&y[idx::RADIATION..], vel);
        let drag = self.hydro.drag_n(vel);
        let z = y[idx::POSITION] * self.cos_b;
        f.excitation_dof_n = exc;
        f.excitation_n = exc[SURGE] * self.sin_b + exc[HEAVE] * self.cos_b;
        f.radiation_n = rad[SURGE] * self.sin_b + rad[HEAVE] * self.cos_b;
        f.drag_n = drag[SURGE] * self.sin_b + drag[HEAVE] * self.cos_b;
        f.hydrostatic_n = self.hydro.buoyancy_net_n(z) * self.cos_b;
    }

    fn external_sum(f: &Forces) -> f64 {
        f.excitation_n + f.radiation_n + f.drag_n + f.hydrostatic_n
    }

    /// Evaluates forces and the state derivative in a given mode.
    pub fn derivative(&self, t_s: f64, y: &[f64], mode: Mode, dy: &mut [f64]) -> Forces {
        let mut f = Forces::default();
        self.external(t_s, y, &mut f);
        let v = y[idx::VELOCITY];
        let mut w_fly = y[idx::FLYWHEEL_SPEED].max(0.0);
        let f_ext = Self::external_sum(&f);
        let mut load_power = 0.0;
        let mut load_only_power = 0.0;
        let mut accel: f64;
        let mut w_dot = 0.0;
        match &self.pto {
            PtoModel::None => {
                accel = f_ext / self.mass_eff_kg;
            }
            PtoModel::LinearDamper { damping_n_s_m } => {
                f.load_n = -damping_n_s_m * v;
                accel = (f_ext + f.load_n) / self.mass_eff_kg;
                load_power = damping_n_s_m * v * v;
                load_only_power = load_power;
            }
            PtoModel::Brmc(b) => {
                let r = b.ratio_rad_per_m();
                if !mode.stuck {
                    f.friction_n = b.friction.sliding_force_n(v);
                }
                match mode.clutch {
                    Clutch::Engaged(s) => {
                        let s = f64::from(s);
                        w_fly = (r * s * v).max(0.0);
                        let tu = b.brake.torque_n_m(w_fly);
                        f.brake_torque_n_m = tu;
                        f.load_n = -s * r * tu;
                        let m = self.mass_eff_kg + b.reflected_inertia_kg();
                        accel = if mode.stuck {
                            0.0
                        } else {
                            (f_ext + f.friction_n + f.load_n) / m
                        };
                        w_dot = r * s * accel;
                        f.clutch_torque_n_m = b.flywheel_inertia_kg_m2 * w_dot + tu;
                        load_power = tu * w_fly;
                        load_only_power = b.brake.load_torque_n_m(w_fly) * w_fly;
                    }
                    Clutch::Free => {
                        let tu = b.brake.torque_n_m(w_fly);
                        f.brake_torque_n_m = tu;
                        w_dot = if w_fly > 0.0 {
                            -tu / b.flywheel_inertia_kg_m2
                        } else {
                            0.0
                        };
                        accel = if mode.stuck {
                            0.0
                        } else {
                            (f_ext + f.friction_n) / self.mass_eff_kg
                        };
                        load_power = tu * w_fly;
                        load_only_power = b.brake.load_torque_n_m(w_fly) * w_fly;
                    }
                }
            }
        }
        if mode.stuck {
            accel = 0.0;
        }
        f.acceleration_m_s2 = accel;
        dy[idx::POSITION] = if mode.stuck { 0.0 } else { v };
        dy[idx::VELOCITY] = accel;
        dy[idx::FLYWHEEL_SPEED] = w_dot;
        dy[idx::FLYWHEEL_ANGLE] = w_fly;
        dy[idx::W_EXCITATION] = f.excitation_n * v;
        dy[idx::E_BRAKE] = load_power;
        dy[idx::E_FRICTION] = -f.friction_n * v;
        dy[idx::E_RADIATED] = -f.radiation_n * v;
        dy[idx::E_DRAG] = -f.drag_n * v;
        dy[idx::E_LOAD] = load_only_power;
        let vel = [v * self.sin_b, v * self.cos_b];
        self.hydro
            .radiation_derivative(&y[idx::RADIATION..], vel, &mut dy[idx::RADIATION..]);
        f
    }

    /// Mechanical energy stored in the buoy, flywheel and hydrostatic spring.
    pub fn stored_energy_j(&self, s: &State) -> f64 {
        let v = s.velocity_m_s();
        let mut e = 0.5 * self.mass_eff_kg * v * v
            + self.hydro.potential_energy_j(s.position_m() * self.cos_b);
        if let Some(b) = self.brmc() {
            let w = s.flywheel_speed_rad_s();
            e += 0.5 * b.flywheel_inertia_kg_m2 * w * w;
        }
        e
    }

    /// The net force on a resting shaft and the force it must exceed to move.
    fn static_balance(&self, t_s: f64, y: &[f64]) -> (f64, f64) {
        let mut f = Forces::default();
        let mut yy = y.to_vec();
        yy[idx::VELOCITY] = 0.0;
        self.external(t_s, &yy, &mut f);
        let net = Self::external_sum(&f);
        let threshold = match self.brmc() {
            Some(b) => {
                let fly_rest = y[idx::FLYWHEEL_SPEED] <= 0.0;
                b.friction.breakaway_n()
                    + if fly_rest {
                        b.ratio_rad_per_m() * b.brake.breakaway_n_m()
                    } else {
                        0.0
                    }
            }
            None => 0.0,
        };
        (net, threshold)
    }

    /// Makes the discrete mode consistent with the continuous state (after an event, at
    /// the start): engages a clutch whose input has caught up, frees one that would pull.
    fn settle(&self, s: &mut State) {
        let Some(b) = self.brmc().copied() else {
            s.mode = Mode {
                clutch: Clutch::Free,
                stuck: false,
            };
            return;
        };
        let r = b.ratio_rad_per_m();
        if s.y[idx::FLYWHEEL_SPEED] < 0.0 {
            s.y[idx::FLYWHEEL_SPEED] = 0.0;
        }
        let v = s.y[idx::VELOCITY];
        if s.mode.stuck {
            s.mode.clutch = Clutch::Free;
            return;
        }
        if v == 0.0 {
            // At rest: stick unless the load beats break-away.
            let (net, threshold) = self.static_balance(s.t_s, &s.y);
            if net.abs() <= threshold {
                s.mode = Mode {
                    clutch: Clutch::Free,
                    stuck: true,
                };
                return;
            }
            // Leaves rest in the direction of the net force.
            let dir: i8 = if net > 0.0 { 1 } else { -1 };
            s.mode.clutch = if s.y[idx::FLYWHEEL_SPEED] <= 0.0 {
                Clutch::Engaged(dir)
            } else {
                Clutch::Free
            };
            return;
        }
        let n = r * v.abs();
        let w = s.y[idx::FLYWHEEL_SPEED];
        let dir: i8 = if v > 0.0 { 1 } else { -1 };
        match s.mode.clutch {
            Clutch::Free => {
                if n >= w - 1e-12 * (1.0 + w) {
                    // Speeds equal (or the input ahead): engage if the input would
                    // accelerate faster than the free flywheel.
                    let mut dy = vec![0.0; s.y.len()];
                    let free = self.derivative(s.t_s, &s.y, s.mode, &mut dy);
                    let input_accel = r * f64::from(dir) * free.acceleration_m_s2;
                    let fly_accel = dy[idx::FLYWHEEL_SPEED];
                    // At a tie (as right after a release, where the two accelerations are
                    // equal up to rounding) the clutch stays free.
                    let margin = 1e-9 * (1.0 + fly_accel.abs());
                    if n > w + 1e-9 * (1.0 + w) || input_accel > fly_accel + margin {
                        s.mode.clutch = Clutch::Engaged(dir);
                        s.y[idx::FLYWHEEL_SPEED] = n;
                    }
                }
            }
            Clutch::Engaged(d) => {
                if d != dir {
                    s.mode.clutch = Clutch::Free;
                } else {
                    s.y[idx::FLYWHEEL_SPEED] = n;
                    let mut dy = vec![0.0; s.y.len()];
                    let f = self.derivative(s.t_s, &s.y, s.mode, &mut dy);
                    if f.clutch_torque_n_m < 0.0 {
                        s.mode.clutch = Clutch::Free;
                    }
                }
            }
        }
    }

    /// Event functions of the current mode: (event, value). Each event fires when its
    /// value crosses zero from negative to non-negative.
    fn event_values(
        &self,
        t_s: f64,
        y: &[f64],
        mode: Mode,
        v_sign0: f64,
        scratch: &mut [f64],
        out: &mut Vec<(Event, f64)>,
    ) {
        out.clear();
        let Some(b) = self.brmc() else {
            return;
        };
        let r = b.ratio_rad_per_m();
        let v = y[idx::VELOCITY];
        if mode.stuck {
            let (net, threshold) = self.static_balance(t_s, y);
            out.push((Event::BreakAway, net.abs() - threshold));
            if y[idx::FLYWHEEL_SPEED] > 0.0 {
                out.push((Event::FlywheelStops, -y[idx::FLYWHEEL_SPEED]));
            }
            return;
        }
        match mode.clutch {
            Clutch::Engaged(d) => {
                let f = self.derivative(t_s, y, mode, scratch);
                out.push((Event::Release, -f.clutch_torque_n_m));
                out.push((Event::VelocityZero, -f64::from(d) * v));
            }
            Clutch::Free => {
                let w = y[idx::FLYWHEEL_SPEED];
                if w > 0.0 {
                    out.push((Event::Engage, r * v.abs() - w));
                    out.push((Event::FlywheelStops, -w));
                }
                if v_sign0 != 0.0 {
                    out.push((Event::VelocityZero, -v_sign0 * v));
                }
            }
        }
    }
}

/// Scratch buffers of the integrator.
#[derive(Debug, Clone)]
pub struct Integrator {
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
    y_try: Vec<f64>,
    y0: Vec<f64>,
    y1: Vec<f64>,
    scratch: Vec<f64>,
    ev0: Vec<(Event, f64)>,
    ev1: Vec<(Event, f64)>,
    /// Counters of the run.
    pub counters: Counters,
    velocity_sign: f64,
    recent: [Option<(f64, Event)>; 6],
}

impl Integrator {
    /// Buffers for a model.
    pub fn new(model: &LumpedModel) -> Self {
        let n = model.state_len();
        Self {
            k: [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            tmp: vec![0.0; n],
            y_try: vec![0.0; n],
            y0: vec![0.0; n],
            y1: vec![0.0; n],
            scratch: vec![0.0; n],
            ev0: Vec::new(),
            ev1: Vec::new(),
            counters: Counters::default(),
            velocity_sign: 0.0,
            recent: [None; 6],
        }
    }

    fn rk4(&mut self, m: &LumpedModel, t: f64, y: &[f64], mode: Mode, h: f64) {
        let n = y.len();
        let [k1, k2, k3, k4] = &mut self.k;
        m.derivative(t, y, mode, k1);
        for i in 0..n {
            self.tmp[i] = y[i] + 0.5 * h * k1[i];
        }
        m.derivative(t + 0.5 * h, &self.tmp, mode, k2);
        for i in 0..n {
            self.tmp[i] = y[i] + 0.5 * h * k2[i];
        }
        m.derivative(t + 0.5 * h, &self.tmp, mode, k3);
        for i in 0..n {
            self.tmp[i] = y[i] + h * k3[i];
        }
        m.derivative(t + h, &self.tmp, mode, k4);
        for i in 0..n {
            self.y_try[i] = y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        if mode.stuck {
            self.y_try[idx::VELOCITY] = 0.0;
        }
        if let (Clutch::Engaged(d), Some(b)) = (mode.clutch, m.brmc()) {
            // Engaged, the flywheel speed is the input's: keep them equal to the last bit.
            self.y_try[idx::FLYWHEEL_SPEED] =
                (b.ratio_rad_per_m() * f64::from(d) * self.y_try[idx::VELOCITY]).max(0.0);
        }
        if let Clutch::Free = mode.clutch {
            if self.y_try[idx::FLYWHEEL_SPEED] < 0.0 && y[idx::FLYWHEEL_SPEED] <= 0.0 {
                self.y_try[idx::FLYWHEEL_SPEED] = 0.0;
            }
        }
    }

    /// Advances the state by one fixed step `h`, locating and handling every event in it.
    pub fn step(&mut self, m: &LumpedModel, s: &mut State, h: f64) -> Result<()> {
        let t_end = s.t_s + h;
        let mut guard = 0;
        loop {
            let remaining = t_end - s.t_s;
            if remaining <= EVENT_TIME_TOL_S {
                s.t_s = t_end;
                break;
            }
            guard += 1;
            if guard > 64 {
                return Err(LumpedError::Unstable {
                    time_s: s.t_s,
                    what: format!(
                        "more than 64 mode switches in one step (chattering; last events {:?}, mode {:?})",
                        self.recent.iter().flatten().collect::<Vec<_>>(),
                        s.mode
                    ),
                    dt_s: h,
                });
            }
            let mut y0 = std::mem::take(&mut self.y0);
            y0.copy_from_slice(&s.y);
            let mode = s.mode;
            self.velocity_sign = y0[idx::VELOCITY].signum();
            m.event_values(
                s.t_s,
                &y0,
                mode,
                self.velocity_sign,
                &mut self.scratch,
                &mut self.ev0,
            );
            // A mode already violated at the start of the sub-step (a tie resolved the
            // wrong way by rounding at the previous event) switches at once.
            if let Some(&(ev, _)) = self.ev0.iter().find(|(_, v)| *v > 0.0) {
                self.apply(m, s, ev);
                self.counters.events += 1;
                self.y0 = y0;
                continue;
            }
            self.rk4(m, s.t_s, &y0, mode, remaining);
            let mut y1 = std::mem::take(&mut self.y1);
            y1.copy_from_slice(&self.y_try);
            m.event_values(
                s.t_s + remaining,
                &y1,
                mode,
                self.velocity_sign,
                &mut self.scratch,
                &mut self.ev1,
            );
            let mut fired: [Option<Event>; 4] = [None; 4];
            for (slot, (a, b)) in fired.iter_mut().zip(
                self.ev0
                    .iter()
                    .zip(self.ev1.iter())
                    .filter(|(a, b)| a.1 < 0.0 && b.1 >= 0.0),
            ) {
                *slot = Some(a.0);
                debug_assert_eq!(a.0, b.0);
            }
            if fired[0].is_none() {
                s.y.copy_from_slice(&y1);
                s.t_s = t_end;
                self.y0 = y0;
                self.y1 = y1;
                break;
            }
            // Locate the earliest event.
            let mut best: Option<(f64, Event)> = None;
            for ev in fired.into_iter().flatten() {
                let tau = self.locate(m, s.t_s, &y0, mode, remaining, ev);
                if best.is_none_or(|(bt, _)| tau < bt) {
                    best = Some((tau, ev));
                }
            }
            let Some((tau, ev)) = best else {
                self.y0 = y0;
                self.y1 = y1;
                break;
            };
            self.rk4(m, s.t_s, &y0, mode, tau);
            s.y.copy_from_slice(&self.y_try);
            s.t_s += tau;
            self.y0 = y0;
            self.y1 = y1;
            self.apply(m, s, ev);
            self.counters.events += 1;
        }
        self.counters.steps += 1;
        let bad = s.y.iter().position(|v| !v.is_finite());
        if let Some(i) = bad {
            return Err(LumpedError::Unstable {
                time_s: s.t_s,
                what: format!("state {i} is not finite"),
                dt_s: h,
            });
        }
        let limit = 50.0 * m.hydro.config().radius_m.max(1.0);
        if s.position_m().abs() > limit {
            return Err(LumpedError::Unstable {
                time_s: s.t_s,
                what: format!(
                    "the buoy left the shaft's range: l = {:.3} m",
                    s.position_m()
                ),
                dt_s: h,
            });
        }
        Ok(())
    }

    fn event_value(
        &mut self,
        m: &LumpedModel,
        t: f64,
        y0: &[f64],
        mode: Mode,
        tau: f64,
        ev: Event,
    ) -> f64 {
        self.rk4(m, t, y0, mode, tau);
        let y = std::mem::take(&mut self.y_try);
        m.event_values(
            t + tau,
            &y,
            mode,
            self.velocity_sign,
            &mut self.scratch,
            &mut self.ev1,
        );
        self.y_try = y;
        self.ev1
            .iter()
            .find(|(e, _)| *e == ev)
            .map(|(_, v)| *v)
            .unwrap_or(0.0)
    }

    /// Illinois regula falsi for the sub-step at which event `ev` fires.
    fn locate(
        &mut self,
        m: &LumpedModel,
        t: f64,
        y0: &[f64],
        mode: Mode,
        h: f64,
        ev: Event,
    ) -> f64 {
        let (mut a, mut b) = (0.0, h);
        let mut fa = self
            .ev0
            .iter()
            .find(|(e, _)| *e == ev)
            .map(|(_, v)| *v)
            .unwrap_or(-1.0);
        let mut fb = self.event_value(m, t, y0, mode, h, ev);
        let mut side = 0;
        for _ in 0..100 {
            if b - a <= EVENT_TIME_TOL_S {
                break;
            }
            let mut c = if fb != fa {
                b - fb * (b - a) / (fb - fa)
            } else {
                0.5 * (a + b)
            };
            if !(c > a && c < b) {
                c = 0.5 * (a + b);
            }
            let fc = self.event_value(m, t, y0, mode, c, ev);
            if fc >= 0.0 {
                b = c;
                fb = fc;
                if side == 1 {
                    fa *= 0.5;
                }
                side = 1;
            } else {
                a = c;
                fa = fc;
                if side == -1 {
                    fb *= 0.5;
                }
                side = -1;
            }
        }
        // The event state is taken at the right end, where the event has fired.
        b
    }

    /// Switches the mode at an event.
    fn apply(&mut self, m: &LumpedModel, s: &mut State, ev: Event) {
        let before = s.mode;
        self.recent.rotate_left(1);
        self.recent[self.recent.len() - 1] = Some((s.t_s, ev));
        match ev {
            Event::Engage => {
                let v = s.velocity_m_s();
                let dir: i8 = if v > 0.0 { 1 } else { -1 };
                s.mode.clutch = Clutch::Engaged(dir);
                if let Some(b) = m.brmc() {
                    s.y[idx::FLYWHEEL_SPEED] = b.imposed_speed_rad_s(v);
                }
            }
            Event::Release => {
                s.mode.clutch = Clutch::Free;
            }
            Event::FlywheelStops => {
                s.y[idx::FLYWHEEL_SPEED] = 0.0;
            }
            Event::VelocityZero => {
                s.y[idx::VELOCITY] = 0.0;
                s.mode.clutch = Clutch::Free;
                let (net, threshold) = m.static_balance(s.t_s, &s.y);
                if net.abs() <= threshold {
                    s.mode.stuck = true;
                    self.counters.sticks += 1;
                }
            }
            Event::BreakAway => {
                s.mode.stuck = false;
            }
        }
        m.settle(s);
        if before.clutch == Clutch::Free && matches!(s.mode.clutch, Clutch::Engaged(_)) {
            self.counters.engagements += 1;
        }
        if !before.stuck && s.mode.stuck && ev != Event::VelocityZero {
            self.counters.sticks += 1;
        }
    }
}
