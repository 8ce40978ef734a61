//! The equations of the lumped model: states, forces, derivative and stored energy in a
//! given mode, and [`Lumped`], the model that owns its state and implements the
//! [`Model`](crate::model::Model) contract.

use super::integrator::Integrator;
use crate::energy::Ledger;
use nalgebra::{UnitQuaternion, Vector3};

use crate::hydro::force::FroudeKrylovChoice;
use crate::hydro::force::{BuoyHydro, HEAVE, SURGE};
use crate::hydro::mesh::{FkClock, HullPose};
use crate::mechanism::GuideGeometry;
use crate::model::{
    ActuatorSet, Actuators, Counters, Model, ModelChange, ModelError, ModelKind, StepReport,
};
use crate::pose::JointValues;
use crate::pto::{AcrossLoads, Brmc, EndStops, Guide, HfwBranch, PtoModel};
use crate::setup::{self, Setup};
use crate::signals::Sample;

/// Result of the lumped module.
pub type Result<T> = std::result::Result<T, ModelError>;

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
    /// The end-stop in contact: +1 the top one, −1 the bottom one, 0 none.
    pub end_stop: i8,
    /// The direction the shaft slides in over the sub-step (±1; 0 where the state's own
    /// velocity, or at rest the net force, says): the friction laws keep this side's
    /// branch, smoothly continued, at every RK4 stage, also at a stage beyond the
    /// velocity's zero. The sub-step that crosses is then seen to cross at its end and
    /// located, instead of taking part of the other branch into its stages (which cost
    /// the integration its order: O(h) at every stroke reversal).
    pub slide: i8,
    /// The sign of the HFW branch's power l̈·l̇ over the sub-step (+1 the chamber speeds
    /// up and the rack feels m_s/η_h, −1 it gives back and the rack feels m_s·η_h; 0
    /// where the state's forces say): held, like the sliding direction, so that each
    /// stage keeps one branch of the mass law, and its reversal is an event.
    pub hfw_power: i8,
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
    /// ∫ F_control·l̇ dt: work of the extra force on the buoy (an actuator input).
    pub const W_CONTROL: usize = 10;
    /// Tooth friction of the meshes on the engaged path: (1/η − 1)·θ̇·T_clutch.
    pub const E_MESH: usize = 11;
    /// Drag of the over-running clutches: T_sd × their slip speeds.
    pub const E_CLUTCH_DRAG: usize = 12;
    /// Output shaft bearings: T_b(θ̇)·θ̇.
    pub const E_BEARING: usize = 13;
    /// Linear bearings of the shaft under side load: μ_g·|N|·|l̇|.
    pub const E_GUIDE: usize = 14;
    /// The end-stops: c·l̇² in contact, and the spring energy of a bumper letting go.
    pub const E_END_STOP: usize = 15;
    /// First radiation state: the surge memory's, then the heave memory's (the heave
    /// memory's only on a vertical shaft, where the surge one stays at rest).
    pub const RADIATION: usize = 16;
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
    /// The extra force on the buoy along the shaft (actuator input).
    pub control_n: f64,
    /// Force across the shaft in the tilt plane (+ along the frame's x axis) that its
    /// linear bearings carry: the hydrodynamic and hydrostatic forces' component, plus
    /// the engaged rack mesh's separating force.
    pub side_load_n: f64,
    /// Friction of the linear bearings from their reactions, μ_g·(|N₁| + |N₂|) against
    /// the motion.
    pub guide_n: f64,
    /// The guide's bushing reactions on the shaft (lower, upper; + along the frame's x).
    pub bushing_n: [f64; 2],
    /// The across-shaft loads at their points of action, without the separating forces.
    pub across: AcrossLoads,
    /// Net force of the over-running clutches' drag on the rack.
    pub clutch_drag_n: f64,
    /// Force of the end-stop in contact along the shaft.
    pub end_stop_n: f64,
}

impl Forces {
    /// Total PTO force on the shaft (load + friction + the mechanism's losses), F_pto of
    /// (3.14).
    pub fn pto_n(&self) -> f64 {
        self.load_n + self.friction_n + self.guide_n + self.clutch_drag_n
    }
}

/// What an evaluation of the equations is for (see [`LumpedEquations::rates`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Need {
    /// Every force and rate.
    All,
    /// The rates, and the forces the events read.
    Rates,
    /// Every force, the rates but the radiation memory's (an output sample).
    Sample,
}

/// The BRMC's rates at one instant (see [`LumpedEquations::brmc_derivative`]).
#[derive(Debug, Clone, Copy, Default)]
struct BrmcRates {
    accel_m_s2: f64,
    w_dot_rad_s2: f64,
    w_fly_rad_s: f64,
    brake_power_w: f64,
    load_power_w: f64,
    /// Mesh friction, clutch drag, bearing drag, guide friction (W).
    losses_w: [f64; 4],
}

/// The engaged shaft's equation with the guide friction: m·l̈ = F − sign(l̇)·μ·(|N₁| +
/// |N₂|), the bushing reactions N₁, N₂ balancing the across loads, among them the
/// separating force S = S₀ + k·|F_A| at the pinions, k the signed separating ratio and
/// F_A = a₁·l̈ + a₀ the engaged rack mesh's force.
struct GuideTerms<'a> {
    mass_kg: f64,
    force_n: f64,
    sign_v: f64,
    guide: &'a Guide,
    position_m: f64,
    across: AcrossLoads,
    separating_n: f64,
    sep_per_force: f64,
    mesh_force_n: [f64; 2],
}

/// Solves [`GuideTerms`] for (l̈, [N₁, N₂]): the reactions are linear in S, so the
/// equation is piecewise linear and increasing in l̈ (the friction's slope is far below
/// the mass), and one of the eight sign combinations of F_A, N₁ and N₂ is consistent.
fn guide_solve(g: &GuideTerms) -> (f64, [f64; 2]) {
    let [a1, a0] = g.mesh_force_n;
    let mu = g.guide.friction_coefficient;
    let mut first = None;
    for sf in [1.0, -1.0] {
        // N = c + d·l̈ on this branch of F_A's sign.
        let c = g.guide.reactions_n(
            g.position_m,
            &AcrossLoads {
                at_pinions_n: g.separating_n + g.sep_per_force * sf * a0,
                ..g.across
            },
        );
        let d = g.guide.reactions_n(
            g.position_m,
            &AcrossLoads {
                at_pinions_n: g.sep_per_force * sf * a1,
                ..AcrossLoads::default()
            },
        );
        for s1 in [1.0, -1.0] {
            for s2 in [1.0, -1.0] {
                let k = g.sign_v * mu;
                let acc = (g.force_n - k * (s1 * c[0] + s2 * c[1]))
                    / (g.mass_kg + k * (s1 * d[0] + s2 * d[1]));
                let n = [c[0] + d[0] * acc, c[1] + d[1] * acc];
                let out = (acc, n);
                first.get_or_insert(out);
                if sf * (a1 * acc + a0) >= 0.0 && s1 * n[0] >= 0.0 && s2 * n[1] >= 0.0 {
                    return out;
                }
            }
        }
    }
    first.unwrap_or((g.force_n / g.mass_kg, [0.0; 2]))
}

/// The frame tilt each path of the tilt's effect sees (rad): all the frame's tilt in a
/// run, one at a time in [`LumpedEquations::set_path_tilts`]'s analysis of which path
/// moves the energy. The geometry (hull pose, heave and surge, the load across the
/// shaft) always follows the frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathTilts {
    /// Hydrostatic restoring force: z = l·cos β, projected with cos β (S·cos²β).
    pub hydrostatic_rad: f64,
    /// Excitation: F₁·sin β + F₃·cos β.
    pub excitation_rad: f64,
    /// Radiation memory: the velocity's surge and heave parts and the force's
    /// projection.
    pub radiation_rad: f64,
    /// Drag: the same for the Morison drag.
    pub drag_rad: f64,
    /// Added mass along the shaft, A₁·sin²β + A₃·cos²β.
    pub added_mass_rad: f64,
}

impl PathTilts {
    /// Every path at the frame's tilt.
    pub fn all(tilt_rad: f64) -> Self {
        PathTilts {
            hydrostatic_rad: tilt_rad,
            excitation_rad: tilt_rad,
            radiation_rad: tilt_rad,
            drag_rad: tilt_rad,
            added_mass_rad: tilt_rad,
        }
    }
}

/// (sin, cos) of each path's tilt.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PathTrig {
    hydrostatic: (f64, f64),
    excitation: (f64, f64),
    radiation: (f64, f64),
    drag: (f64, f64),
}

/// The lumped model: the force element, the PTO, the frame tilt, the buoy mass.
#[derive(Debug, Clone)]
pub struct LumpedEquations {
    /// Hydrodynamics of the buoy.
    pub hydro: BuoyHydro,
    /// PTO.
    pub pto: PtoModel,
    /// Buoy mass (with shaft and rack).
    pub mass_kg: f64,
    /// Frame tilt β from the vertical.
    pub tilt_rad: f64,
    /// An extra force on the buoy along the shaft (an actuator input; 0 when absent).
    pub control_force_n: f64,
    /// The shaft's end-stops (`None`: an unlimited stroke).
    pub end_stops: Option<EndStops>,
    /// The mesh Froude–Krylov force's clock (`None`: integrated at every evaluation).
    pub fk_clock: Option<FkClock>,
    /// The HFW's branch on the rack (`None`: no branch): its reflected mass moves with
    /// the buoy in every mode, free, engaged and stuck.
    pub hfw: Option<HfwBranch>,
    /// The shaft's guide (`None`: no bushings known, and no guide friction).
    pub guide: Option<Guide>,
    /// The wave's sums at the buoy per instant of the step's grid (tables), and the
    /// instants made (see [`crate::hydro::sums`]).
    sums: crate::hydro::sums::BuoyWaveSums,
    pub(crate) sin_b: f64,
    pub(crate) cos_b: f64,
    pub(crate) paths: PathTrig,
    /// Whether the state carries the surge radiation memory: not on a vertical shaft
    /// (sin β = 0), where the buoy never moves in surge and that memory stays at rest
    /// (unless the frame is on its servo, whose tilt may leave the vertical).
    pub(crate) surge_memory: bool,
    /// Whether the frame is on its tilt servo (`frame.tilt_servo`): its tilt may change
    /// between steps ([`LumpedEquations::set_tilt`]).
    pub tilt_servo: bool,
    /// Whether every path of the tilt's effect follows the frame (false after
    /// [`LumpedEquations::set_path_tilts`]).
    paths_follow_frame: bool,
    pub(crate) mass_eff_kg: f64,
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

impl LumpedEquations {
    /// A model; errors if `dt_s` is too large for the fastest radiation pole.
    pub fn new(hydro: BuoyHydro, pto: PtoModel, mass_kg: f64, tilt_rad: f64) -> Self {
        let (sin_b, cos_b) = tilt_rad.sin_cos();
        let a = hydro.added_mass_kg();
        let mass_eff_kg = mass_kg + a[SURGE] * sin_b * sin_b + a[HEAVE] * cos_b * cos_b;
        let t = (sin_b, cos_b);
        let sums = crate::hydro::sums::BuoyWaveSums::new(&hydro, 0.0);
        Self {
            hydro,
            pto,
            mass_kg,
            tilt_rad,
            control_force_n: 0.0,
            end_stops: None,
            fk_clock: None,
            hfw: None,
            guide: None,
            sums,
            sin_b,
            cos_b,
            paths: PathTrig {
                hydrostatic: t,
                excitation: t,
                radiation: t,
                drag: t,
            },
            surge_memory: sin_b != 0.0,
            tilt_servo: false,
            paths_follow_frame: true,
            mass_eff_kg,
        }
    }

    /// Turns the frame to `tilt_rad` (the tilt servo's motion, between two steps): the
    /// hull's pose, heave and surge, the load across the shaft, every path's projection
    /// (those that follow the frame: all of them but in the path analysis) and the added
    /// mass along the shaft, A₁·sin²β + A₃·cos²β. The state is kept: the change of
    /// stored energy it makes (potential and kinetic, at the same shaft position and
    /// velocity) is the servo's work, which the caller books. The state must carry the
    /// surge memory ([`LumpedEquations::tilt_servo`] makes it do so from the start).
    pub fn set_tilt(&mut self, tilt_rad: f64) {
        let (sin_b, cos_b) = tilt_rad.sin_cos();
        self.tilt_rad = tilt_rad;
        self.sin_b = sin_b;
        self.cos_b = cos_b;
        if self.paths_follow_frame {
            let t = (sin_b, cos_b);
            self.paths = PathTrig {
                hydrostatic: t,
                excitation: t,
                radiation: t,
                drag: t,
            };
            let a = self.hydro.added_mass_kg();
            self.mass_eff_kg = self.mass_kg + a[SURGE] * sin_b * sin_b + a[HEAVE] * cos_b * cos_b;
        }
    }

    /// Sets the fixed step the integrator takes: the wave's sums are then made once per
    /// step end, phases by rotation, and interpolated at the half steps (see
    /// [`crate::hydro::sums`]).
    pub fn set_step(&mut self, dt_s: f64) {
        self.sums = crate::hydro::sums::BuoyWaveSums::with_half_steps(&self.hydro, 0.5 * dt_s);
    }

    /// Gives each path of the tilt's effect its own tilt (an analysis: a run with one
    /// path tilted and the others vertical isolates that path's share). Before the first
    /// state is made; the surge memory is carried whenever the frame or the radiation
    /// path is tilted.
    pub fn set_path_tilts(&mut self, p: PathTilts) {
        self.paths_follow_frame = false;
        let a = self.hydro.added_mass_kg();
        let (sa, ca) = p.added_mass_rad.sin_cos();
        self.mass_eff_kg = self.mass_kg + a[SURGE] * sa * sa + a[HEAVE] * ca * ca;
        self.paths = PathTrig {
            hydrostatic: p.hydrostatic_rad.sin_cos(),
            excitation: p.excitation_rad.sin_cos(),
            radiation: p.radiation_rad.sin_cos(),
            drag: p.drag_rad.sin_cos(),
        };
        self.surge_memory = self.sin_b != 0.0 || self.paths.radiation.0 != 0.0;
    }

    /// Largest step RK4 stays stable at on the radiation memory the state carries: every
    /// pole within 95 % of the stability region along its ray
    /// ([`BuoyHydro::rk4_stable_dt_of_s`]; for the study's buoy the surge pair
    /// −93 ± 85i rad/s gives 20.5 ms, the heave memory alone, on a vertical shaft, its
    /// real pole at −72.4 rad/s 36.6 ms).
    pub fn max_stable_dt_s(&self) -> f64 {
        self.hydro.rk4_stable_dt_of_s(self.surge_memory)
    }

    /// Largest sub-step that resolves an end-stop contact of the free buoy (ω·dt ≤ ¼
    /// with ω = √(k/m), m the buoy with its added mass: about a dozen sub-steps per
    /// contact, where its energy agrees with a 40 times finer step to 0.1 %).
    pub fn max_end_stop_dt_s(&self) -> f64 {
        self.end_stops.map_or(f64::INFINITY, |e| {
            0.25 / e.contact_frequency_rad_s(self.mass_eff_kg)
        })
    }

    /// Checks a time step against [`Self::max_stable_dt_s`] (an end-stop's contact is
    /// sub-stepped by the integrator to [`Self::max_end_stop_dt_s`], whatever the step).
    pub fn check_dt(&self, dt_s: f64) -> Result<()> {
        let max = self.max_stable_dt_s();
        if dt_s > max {
            return Err(ModelError::StepTooLarge(format!(
                "simulation.dt_s = {dt_s} s is too large for stability: the radiation memory's \
                 fastest pole is {:.1} rad/s, so the step must be at most {max:.5} s (95 % of \
                 RK4's stability region along each pole's ray)",
                self.hydro.fastest_pole_of_rad_s(self.surge_memory)
            )));
        }
        Ok(())
    }

    /// Mass along the shaft including the added mass carried as inertia.
    pub fn effective_mass_kg(&self) -> f64 {
        self.mass_eff_kg
    }

    /// The HFW branch's mass as the rack feels it when the net force `force_n` (the
    /// sign of the acceleration) acts at velocity `v`: m_s/η_h while the chamber speeds
    /// up, m_s·η_h while it gives its energy back (0 without the branch).
    fn hfw_mass_kg(&self, force_n: f64, v: f64) -> f64 {
        self.hfw.map_or(0.0, |h| h.effective_mass_kg(force_n * v))
    }

    /// The HFW branch's mass in `mode`: the held sign of its power, or where none is
    /// held the sign of `force_n`·`v` ([`Self::hfw_mass_kg`]).
    fn hfw_mass_for(&self, mode: Mode, force_n: f64, v: f64) -> f64 {
        match (self.hfw, mode.hfw_power) {
            (Some(h), p) if p != 0 => h.effective_mass_kg(f64::from(p)),
            _ => self.hfw_mass_kg(force_n, v),
        }
    }

    /// The branch's mesh loss at acceleration `accel` and velocity `v` with the mass
    /// `mass_kg` the rack felt: what the rack gave the branch beyond the chamber's gain
    /// of kinetic energy, (m − m_s)·l̈·l̇ (≥ 0).
    fn hfw_loss_w(&self, mass_kg: f64, accel: f64, v: f64) -> f64 {
        self.hfw
            .map_or(0.0, |h| (mass_kg - h.reflected_mass_kg()) * accel * v)
    }

    /// Number of continuous states.
    pub fn state_len(&self) -> usize {
        idx::RADIATION + self.hydro.radiation_state_len_of(self.surge_memory)
    }

    /// The initial state at rest in equilibrium, displaced by `position_m` and moving at
    /// `velocity_m_s` along the shaft.
    pub fn initial_state(&self, position_m: f64, velocity_m_s: f64) -> State {
        self.initial_state_spinning(position_m, velocity_m_s, 0.0)
    }

    /// [`Self::initial_state`] with the flywheel turning at `flywheel_rad_s` ≥ 0
    /// (`pto.initial_flywheel_speed_rad_s`).
    pub fn initial_state_spinning(
        &self,
        position_m: f64,
        velocity_m_s: f64,
        flywheel_rad_s: f64,
    ) -> State {
        let mut y = vec![0.0; self.state_len()];
        y[idx::POSITION] = position_m;
        y[idx::VELOCITY] = velocity_m_s;
        y[idx::FLYWHEEL_SPEED] = flywheel_rad_s;
        let mut s = State {
            t_s: 0.0,
            y,
            mode: Mode {
                slide: 0,
                hfw_power: 0,
                clutch: Clutch::Free,
                stuck: false,
                end_stop: 0,
            },
        };
        self.settle(&mut s);
        s
    }

    /// Heave and surge displacement of the buoy for shaft position l.
    pub fn heave_surge_m(&self, position_m: f64) -> (f64, f64) {
        (position_m * self.cos_b, position_m * self.sin_b)
    }

    /// The hull's pose at shaft position l: displaced along the shaft, tilted with it.
    pub fn hull_pose(&self, position_m: f64) -> HullPose {
        HullPose {
            displacement_m: Vector3::new(position_m * self.sin_b, 0.0, position_m * self.cos_b),
            rotation: UnitQuaternion::from_axis_angle(&Vector3::y_axis(), self.tilt_rad),
        }
    }

    pub(crate) fn brmc(&self) -> Option<&Brmc> {
        match &self.pto {
            PtoModel::Brmc(b) => Some(b),
            _ => None,
        }
    }

    /// Whether the loads across the shaft act on the derivative: through the guide's
    /// friction on the bushings' reactions (μ_g ≠ 0), or with the hull mesh. Otherwise
    /// they, and the surge drag where the drag path is upright, are outputs only.
    fn across_loads_act(&self) -> bool {
        self.hydro.mesh.is_some()
            || self
                .brmc()
                .is_some_and(|b| b.losses.guide_friction_coefficient != 0.0)
    }

    /// Forces acting on the shaft other than the PTO, at time t with state y. With
    /// `full` false, what acts only on the outputs is left out (see
    /// [`LumpedEquations::rates`]).
    pub(crate) fn external(&self, t_s: f64, y: &[f64], mode_stop: i8, f: &mut Forces) {
        self.external_of(t_s, y, mode_stop, f, true, None);
    }

    /// [`Self::external`]; with `radiation_rates`, the radiation memory's rates written
    /// there in the same pass as its force.
    fn external_of(
        &self,
        t_s: f64,
        y: &[f64],
        mode_stop: i8,
        f: &mut Forces,
        full: bool,
        radiation_rates: Option<&mut [f64]>,
    ) {
        let across = full || self.across_loads_act();
        let v = y[idx::VELOCITY];
        let PathTrig {
            hydrostatic: (_, ch),
            excitation: (se, ce),
            radiation: (sr, cr),
            drag: (sd, cd),
            ..
        } = self.paths;
        let states = &y[idx::RADIATION..];
        let rad_vel = [v * sr, v * cr];
        let rad = match radiation_rates {
            Some(out) => {
                self.hydro
                    .radiation_with_derivative_of_n(states, rad_vel, out, self.surge_memory)
            }
            None => self
                .hydro
                .radiation_of_n(states, rad_vel, self.surge_memory),
        };
        let vel = [v * sd, v * cd];
        let z = y[idx::POSITION] * cd;
        // The excitation and the drag's water velocity from one look-up of the instant.
        let draft = self.hydro.drag_draft_m(z);
        let (exc, water) = self.sums.excitation_and_water(
            &self.hydro,
            t_s,
            self.hydro.drag_water_depth_m_at(draft),
        );
        let surge_drag = across || sd != 0.0;
        let drag = self.hydro.drag_at_draft_n(draft, vel, surge_drag, water);
        f.excitation_dof_n = exc;
        f.excitation_n = exc[SURGE] * se + exc[HEAVE] * ce;
        f.radiation_n = rad[SURGE] * sr + rad[HEAVE] * cr;
        f.drag_n = if surge_drag {
            drag[SURGE] * sd + drag[HEAVE] * cd
        } else {
            drag[HEAVE] * cd
        };
        f.control_n = self.control_force_n;
        if let (Some(e), side @ (1 | -1)) = (self.end_stops, mode_stop) {
            f.end_stop_n = e.contact_force_n(side, y[idx::POSITION], v);
        }
        if self.hydro.mesh.is_none() {
            let buoyancy = self.hydro.buoyancy_net_n(y[idx::POSITION] * ch);
            f.hydrostatic_n = buoyancy * ch;
            if !across {
                return;
            }
            // Across the shaft, along the frame's x axis (cos β, 0, −sin β).
            let surge = exc[SURGE] + rad[SURGE] + drag[SURGE];
            let heave = exc[HEAVE] + rad[HEAVE] + drag[HEAVE] + buoyancy;
            f.side_load_n = surge * self.cos_b - heave * self.sin_b;
            self.split_across(y[idx::POSITION], f);
            return;
        }
        // The hull mesh's wrenches at the buoy's pose (tilted with the frame); only their
        // components along and across the shaft act in this model.
        let pose = self.hull_pose(y[idx::POSITION]);
        let hs = self.hydro.hydrostatic_wrench(&pose).force_n;
        let fk = match &self.fk_clock {
            Some(c) => c.at(t_s).force_n,
            None => self.hydro.froude_krylov_wrench(t_s, &pose).force_n,
        };
        f.excitation_dof_n = [exc[SURGE] + fk.x, exc[HEAVE] + fk.z];
        f.excitation_n += fk.x * self.sin_b + fk.z * self.cos_b;
        f.hydrostatic_n = hs.x * self.sin_b + hs.z * self.cos_b;
        let surge = f.excitation_dof_n[SURGE] + rad[SURGE] + drag[SURGE] + hs.x;
        let heave = f.excitation_dof_n[HEAVE] + rad[HEAVE] + drag[HEAVE] + hs.z;
        f.side_load_n = surge * self.cos_b - heave * self.sin_b;
        self.split_across(y[idx::POSITION], f);
    }

    /// Splits the side load (hydrodynamic and hydrostatic forces with the weight, net of
    /// buoyancy) into the weight's component at the centre of mass, M·g·sin β, and the
    /// rest at the sphere centre, and sets the bushings' reactions to them.
    fn split_across(&self, position_m: f64, f: &mut Forces) {
        let weight = self.mass_kg * self.hydro.config().gravity_m_s2 * self.sin_b;
        f.across = AcrossLoads {
            at_centre_n: f.side_load_n - weight,
            at_mass_n: weight,
            at_pinions_n: 0.0,
        };
        if let Some(g) = &self.guide {
            f.bushing_n = g.reactions_n(position_m, &f.across);
        }
    }

    /// The linear bearings' friction μ_g·(|N₁| + |N₂|) on the reactions `bushing_n`, or
    /// μ_g·|side load| for a guide of unknown bushings.
    pub(crate) fn guide_friction_n(&self, mu: f64, f: &Forces) -> f64 {
        match &self.guide {
            Some(g) => g.friction_n(f.bushing_n),
            None => mu * f.side_load_n.abs(),
        }
    }

    pub(crate) fn external_sum(f: &Forces) -> f64 {
        let passive = f.excitation_n + f.radiation_n + f.drag_n + f.hydrostatic_n + f.end_stop_n;
        if f.control_n != 0.0 {
            passive + f.control_n
        } else {
            passive
        }
    }

    /// The BRMC's part of the derivative in `mode`: the shaft's acceleration and the
    /// flywheel's, with the forces on the shaft written into `f`. Engaged, buoy and
    /// flywheel move as one body whose reflected inertia and load are divided by the
    /// path's efficiency η = η_r·η_g; the over-running clutch drags both its races, the
    /// output bearings resist the flywheel, and the linear bearings' friction μ_g·|N| on
    /// the side load N (which includes the engaged rack mesh's separating force, so it
    /// depends on l̈) is solved exactly with l̈, one linear equation per sign of N.
    #[allow(clippy::too_many_arguments)]
    fn brmc_derivative(
        &self,
        b: &Brmc,
        y: &[f64],
        w_fly: f64,
        mode: Mode,
        f_ext: f64,
        f: &mut Forces,
        full: bool,
    ) -> BrmcRates {
        let (v, position_m) = (y[idx::VELOCITY], y[idx::POSITION]);
        let r = b.ratio_rad_per_m();
        let l = &b.losses;
        let inertia = b.flywheel_inertia_kg_m2;
        let mu = l.guide_friction_coefficient;
        // The direction the shaft slides in: at v = 0 (a step that starts where it left
        // rest) the one it leaves in, so that every law discontinuous at rest is taken
        // from that side and the step sees one smooth vector field (RK4 keeps its order).
        let direction = if mode.stuck {
            0.0
        } else {
            match mode.clutch {
                Clutch::Engaged(s) => f64::from(s),
                Clutch::Free if mode.slide != 0 => f64::from(mode.slide),
                Clutch::Free if v != 0.0 => v.signum(),
                Clutch::Free if f_ext != 0.0 => f_ext.signum(),
                Clutch::Free => 0.0,
            }
        };
        let sliding = direction != 0.0;
        if !mode.stuck {
            f.friction_n = b.friction.sliding_force_toward_n(v, direction);
        }
        let mut out = BrmcRates::default();
        match mode.clutch {
            Clutch::Engaged(s) => {
                let s = f64::from(s);
                // Engaged, the output turns with the shaft (its laws continued smoothly
                // to a stage beyond the velocity's zero, as the friction's).
                let w_ext = r * s * v;
                let w = w_ext.max(0.0);
                let (tu, tb) = (
                    b.brake.torque_continued_n_m(w_ext),
                    l.bearing_torque_continued_n_m(w_ext),
                );
                // Torque the output demands besides the flywheel's inertia: brake,
                // bearings, and the other clutch's outer race dragged along.
                let t0 = tu + tb + l.clutch_drag_torque_n_m / b.gear_ratio;
                f.brake_torque_n_m = tu;
                // The other clutch's inner race (its pinion, turning backwards).
                f.clutch_drag_n = -s * l.clutch_drag_torque_n_m / b.pinion_radius_m;
                let side0 = f.side_load_n;
                let eta_path = l.transmission_efficiency();
                // The efficiency applies while the clutch drives the output (T_cl ≥ 0);
                // inside the drag's hold band (−T_sd/k_g ≤ T_cl < 0) the little power
                // flows back losslessly, as the over-running clutches' drag paths do, so
                // that the engaged and free equations meet at the release.
                let mut eta = eta_path;
                // The branch's mass follows the sign of l̈·l̇, which the guide's friction
                // may turn: guessed from the forces without it, checked after the solve.
                let mut hfw_guess = f_ext + f.friction_n + f.clutch_drag_n - s * r * t0;
                let mut hfw_m = self.hfw_mass_for(mode, hfw_guess, v);
                let mut hfw_checked = self.hfw.is_none() || mode.hfw_power != 0;
                let accel = loop {
                    let rf = if eta == 1.0 {
                        r
                    } else {
                        b.engaged_force_per_torque_per_m()
                    };
                    f.load_n = -s * rf * t0;
                    let m = self.mass_eff_kg
                        + hfw_m
                        + if eta == 1.0 {
                            b.reflected_inertia_kg()
                        } else {
                            b.reflected_inertia_kg() / eta
                        };
                    let g = f_ext + f.friction_n + f.load_n + f.clutch_drag_n;
                    f.side_load_n = side0;
                    f.guide_n = 0.0;
                    // The over-running clutch's pinion pushes the rack the other way
                    // with its drag's mesh force.
                    let separating0 =
                        s * l.separating_ratio * l.clutch_drag_torque_n_m / b.pinion_radius_m;
                    let accel = if mode.stuck {
                        0.0
                    } else if sliding && mu > 0.0 {
                        let fallback;
                        let guide = match &self.guide {
                            Some(guide) => guide,
                            None => {
                                // Unknown bushings: every load at the middle of two,
                                // so that |N₁| + |N₂| is the whole side load.
                                fallback = Guide {
                                    geometry: GuideGeometry {
                                        bushings_m: [-1.0, 1.0],
                                        centre_of_mass_m: 0.0,
                                        pinion_contact_m: 0.0,
                                    },
                                    friction_coefficient: mu,
                                };
                                &fallback
                            }
                        };
                        let (a, n) = guide_solve(&GuideTerms {
                            mass_kg: m,
                            force_n: g,
                            sign_v: direction,
                            guide,
                            position_m: if self.guide.is_some() {
                                position_m
                            } else {
                                0.0
                            },
                            across: f.across,
                            separating_n: separating0,
                            sep_per_force: -s * l.separating_ratio,
                            mesh_force_n: [rf * inertia * r * s, rf * t0],
                        });
                        f.side_load_n = -(n[0] + n[1]);
                        if self.guide.is_some() {
                            f.bushing_n = n;
                        }
                        f.guide_n = -direction * guide.friction_n(n);
                        a
                    } else {
                        g / m
                    };
                    if !hfw_checked && accel * hfw_guess < 0.0 {
                        hfw_checked = true;
                        hfw_guess = accel;
                        hfw_m = self.hfw_mass_kg(accel, v);
                        eta = eta_path;
                        continue;
                    }
                    out.w_dot_rad_s2 = r * s * accel;
                    f.clutch_torque_n_m = inertia * out.w_dot_rad_s2 + t0;
                    if eta == 1.0 || f.clutch_torque_n_m >= 0.0 {
                        break accel;
                    }
                    eta = 1.0;
                };
                let rf = if eta == 1.0 {
                    r
                } else {
                    b.engaged_force_per_torque_per_m()
                };
                // The separating force and the bushings' reactions on it: outputs only
                // when the guide's friction does not take them (it did, in the solve).
                if full && !(mu > 0.0 && sliding) {
                    let separating = s
                        * l.separating_ratio
                        * (l.clutch_drag_torque_n_m / b.pinion_radius_m
                            - (rf * f.clutch_torque_n_m).abs());
                    f.side_load_n += separating;
                    if let Some(g) = &self.guide {
                        f.bushing_n = g.reactions_n(
                            position_m,
                            &AcrossLoads {
                                at_pinions_n: separating,
                                ..f.across
                            },
                        );
                    }
                }
                out.accel_m_s2 = accel;
                out.w_fly_rad_s = w;
                out.brake_power_w = tu * w;
                out.load_power_w = b.brake.load_torque_n_m(w) * w;
                if l.any() {
                    out.losses_w = [
                        (1.0 / eta - 1.0) * w * f.clutch_torque_n_m
                            + self.hfw_loss_w(hfw_m, accel, v),
                        l.clutch_drag_torque_n_m * (w / b.gear_ratio + v.abs() / b.pinion_radius_m),
                        tb * w,
                        -f.guide_n * v,
                    ];
                }
            }
            Clutch::Free => {
                // A resting flywheel is at exactly zero; a negative speed is an
                // integration stage beyond the stop, where the turning laws go on,
                // continued smoothly (the stop is then seen at the sub-step's end and
                // located, as the friction's reversal is).
                let w_raw = y[idx::FLYWHEEL_SPEED];
                let turning = w_raw != 0.0;
                let tu = if turning {
                    b.brake.torque_continued_n_m(w_raw)
                } else {
                    0.0
                };
                f.brake_torque_n_m = if w_fly > 0.0 { tu } else { 0.0 };
                let (tb, drag) = if turning {
                    (
                        l.bearing_torque_continued_n_m(w_raw),
                        2.0 * l.clutch_drag_torque_n_m / b.gear_ratio,
                    )
                } else {
                    (0.0, 0.0)
                };
                out.w_dot_rad_s2 = if turning {
                    -(tu + tb + drag) / inertia
                } else {
                    0.0
                };
                let (tu, tb, drag) = if w_fly > 0.0 {
                    (tu, tb, drag)
                } else {
                    (0.0, 0.0, 0.0)
                };
                if sliding && mu > 0.0 {
                    f.guide_n = -direction * self.guide_friction_n(mu, f);
                }
                let push = f_ext + f.friction_n + f.guide_n;
                let hfw_m = self.hfw_mass_for(mode, push, v);
                out.accel_m_s2 = if mode.stuck {
                    0.0
                } else {
                    push / (self.mass_eff_kg + hfw_m)
                };
                out.w_fly_rad_s = w_fly;
                out.brake_power_w = tu * w_fly;
                out.load_power_w = b.brake.load_torque_n_m(w_fly) * w_fly;
                if l.any() {
                    out.losses_w = [
                        self.hfw_loss_w(hfw_m, out.accel_m_s2, v),
                        drag * w_fly,
                        tb * w_fly,
                        -f.guide_n * v,
                    ];
                }
            }
        }
        out
    }

    /// Evaluates forces and the state derivative in a given mode.
    pub fn derivative(&self, t_s: f64, y: &[f64], mode: Mode, dy: &mut [f64]) -> Forces {
        let mut f = Forces::default();
        self.evaluate_into(Need::All, t_s, y, mode, dy, &mut f);
        f
    }

    /// The derivative of [`Self::derivative`], the same bits, with the forces only as
    /// far as the derivative and the event functions take them (the acceleration, the
    /// clutch torque): where the loads across the shaft do not act on it (no guide
    /// friction, no hull mesh) the side load, the bushings' reactions, the separating
    /// force and, on an upright drag path, the surge drag (its area an arc cosine) are
    /// left out. For the RK4 stages and the event location, whose forces are not output.
    pub(crate) fn rates(&self, t_s: f64, y: &[f64], mode: Mode, dy: &mut [f64]) -> Forces {
        let mut f = Forces::default();
        self.evaluate_into(Need::Rates, t_s, y, mode, dy, &mut f);
        f
    }

    /// The evaluation `need` asks for into `f`, reset first: [`Need::All`] is
    /// [`Self::derivative`], [`Need::Rates`] [`Self::rates`], and [`Need::Sample`] the
    /// forces of [`Self::derivative`] with the rates of the state other than the radiation
    /// memory's (left as they are in `dy`): an output sample's, which reads no radiation
    /// rate.
    pub(crate) fn evaluate_into(
        &self,
        need: Need,
        t_s: f64,
        y: &[f64],
        mode: Mode,
        dy: &mut [f64],
        f: &mut Forces,
    ) {
        *f = Forces::default();
        self.evaluate(t_s, y, mode, dy, need, f);
    }

    /// The derivative and the forces `need` asks for, into `f` (at its defaults).
    fn evaluate(
        &self,
        t_s: f64,
        y: &[f64],
        mode: Mode,
        dy: &mut [f64],
        need: Need,
        f: &mut Forces,
    ) {
        let full = need != Need::Rates;
        // The radiation memory's rates in the pass that makes its force (a sample reads
        // none).
        let (dy_head, dy_radiation) = dy.split_at_mut(idx::RADIATION);
        let radiation_rates = (need != Need::Sample).then_some(dy_radiation);
        self.external_of(t_s, y, mode.end_stop, f, full, radiation_rates);
        let dy = dy_head;
        let v = y[idx::VELOCITY];
        let mut w_fly = y[idx::FLYWHEEL_SPEED].max(0.0);
        let f_ext = Self::external_sum(f);
        let mut load_power = 0.0;
        let mut load_only_power = 0.0;
        let mut accel: f64;
        let mut w_dot = 0.0;
        let mut losses = [0.0; 4];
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
                let p = self.brmc_derivative(b, y, w_fly, mode, f_ext, f, full);
                accel = p.accel_m_s2;
                w_dot = p.w_dot_rad_s2;
                w_fly = p.w_fly_rad_s;
                load_power = p.brake_power_w;
                load_only_power = p.load_power_w;
                losses = p.losses_w;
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
        dy[idx::W_CONTROL] = f.control_n * v;
        dy[idx::E_MESH..=idx::E_GUIDE].copy_from_slice(&losses);
        dy[idx::E_END_STOP] = match self.end_stops {
            Some(e) if mode.end_stop != 0 => e.damping_n_s_m * v * v,
            _ => 0.0,
        };
    }

    /// Mechanical energy stored in the buoy, flywheel and hydrostatic spring.
    pub fn stored_energy_j(&self, s: &State) -> f64 {
        let v = s.velocity_m_s();
        let m_s = self.hfw.map_or(0.0, |h| h.reflected_mass_kg());
        let mut e = 0.5 * (self.mass_eff_kg + m_s) * v * v
            + if self.hydro.mesh.is_some() {
                self.hydro
                    .potential_energy_at_j(&self.hull_pose(s.position_m()))
            } else {
                self.hydro
                    .potential_energy_j(s.position_m() * self.paths.hydrostatic.1)
            };
        if let Some(b) = self.brmc() {
            let w = s.flywheel_speed_rad_s();
            e += 0.5 * b.flywheel_inertia_kg_m2 * w * w;
        }
        e + self.end_stop_energy_j(s)
    }

    /// Spring energy of the end-stop in contact.
    pub fn end_stop_energy_j(&self, s: &State) -> f64 {
        match self.end_stops {
            Some(e) if s.mode.end_stop != 0 => {
                let delta = f64::from(s.mode.end_stop) * s.position_m() - e.stroke_m;
                e.spring_energy_j(delta)
            }
            _ => 0.0,
        }
    }
}

/// The longest step the CSM's force is held over (its hooks act between steps, and its
/// force is a spring's, of the heave): the step the CSM's results were made at.
pub const CSM_MAX_DT_S: f64 = 0.01;

/// The lumped model's step: the scenario's `simulation.dt_s`, at most the mesh
/// Froude–Krylov force's interval (`hydro.mesh_dt_s`, over which it is extrapolated
/// linearly) when that force is the mesh's, and at most [`CSM_MAX_DT_S`] with the CSM
/// on. The samples keep the output interval either way.
pub fn step_s(scn: &crate::scenario::Scenario, mesh_froude_krylov: bool) -> f64 {
    let mut dt_s = scn.simulation.dt_s;
    if mesh_froude_krylov && scn.hydro.mesh_dt_s > 0.0 {
        dt_s = dt_s.min(scn.hydro.mesh_dt_s);
    }
    if scn.control.stiffness.mode != crate::scenario::StiffnessMode::Off {
        dt_s = dt_s.min(CSM_MAX_DT_S);
    }
    dt_s
}

/// The frame's motion toward a new tilt: from `from_rad` at `start_s`, at
/// [`crate::scenario::TILT_CHANGE_RATE_RAD_S`], to `to_rad`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct TiltMotion {
    from_rad: f64,
    to_rad: f64,
    start_s: f64,
}

impl TiltMotion {
    /// The tilt at `t_s`.
    fn at(&self, t_s: f64) -> f64 {
        let d = self.to_rad - self.from_rad;
        let moved = crate::scenario::TILT_CHANGE_RATE_RAD_S * (t_s - self.start_s).max(0.0);
        if moved >= d.abs() {
            self.to_rad
        } else {
            self.from_rad + d.signum() * moved
        }
    }
}

/// The lumped model of a scenario with its state: what the driver steps.
#[derive(Debug, Clone)]
pub struct Lumped {
    /// The equations.
    pub equations: LumpedEquations,
    /// The state.
    pub state: State,
    pub(crate) integrator: Integrator,
    dt_s: f64,
    steps: u64,
    /// Work done by changing the flywheel inertia (booked as control work).
    inertia_work_j: f64,
    /// The tilt servo's target, rad (the frame's tilt when it has no servo).
    tilt_target_rad: f64,
    /// The frame's motion toward the target after a change (`None`: at rest).
    tilt_motion: Option<TiltMotion>,
    /// The tilt servo's work on the mechanism: the change of stored energy at the same
    /// shaft state as the frame turns (booked as control work).
    tilt_work_j: f64,
    /// Pinion radius and gear ratio of the mechanism's kinematics (the joint signals),
    /// whether or not the PTO takes part.
    kinematics: (f64, f64),
    /// Scratch state and derivative of the samples inside a step.
    dense_y: Vec<f64>,
    dense_dy: Vec<f64>,
}

impl Lumped {
    /// The lumped model of a prepared scenario, at rest in equilibrium displaced by the
    /// scenario's initial position and velocity.
    pub fn new(setup: &Setup) -> Result<Self> {
        Self::build(setup, None)
    }

    /// The lumped model of a prepared scenario with each path of the tilt's effect at
    /// its own tilt ([`PathTilts`]; the frame at the scenario's): the analysis of which
    /// path moves the energy.
    pub fn with_path_tilts(setup: &Setup, paths: PathTilts) -> Result<Self> {
        Self::build(setup, Some(paths))
    }

    fn build(setup: &Setup, paths: Option<PathTilts>) -> Result<Self> {
        let scn = &setup.scenario;
        let mut equations = LumpedEquations::new(
            setup.hydro.clone(),
            setup::pto_model(scn),
            scn.buoy.mass_kg,
            scn.frame.tilt_deg.to_radians(),
        );
        if let Some(p) = paths {
            equations.set_path_tilts(p);
        }
        if scn.frame.tilt_servo {
            // The frame may leave the vertical: the surge memory is carried from the start
            // (at rest while the shaft is upright, so the run is the same until it turns).
            equations.tilt_servo = true;
            equations.surge_memory = true;
        }
        equations.end_stops = Some(EndStops::of_buoy(&scn.buoy));
        equations.hfw = setup::hfw_branch(scn);
        equations.guide = setup::guide(scn).map_err(|e| ModelError::Mechanism(e.to_string()))?;
        let mesh_fk = setup.hydro.config().froude_krylov == FroudeKrylovChoice::Mesh;
        let dt_s = step_s(scn, mesh_fk);
        if mesh_fk {
            equations.fk_clock = FkClock::new(scn.hydro.mesh_dt_s, dt_s);
        }
        equations.check_dt(dt_s)?;
        equations.set_step(dt_s);
        let integrator = Integrator::new(&equations);
        let state = equations.initial_state_spinning(
            scn.buoy.initial_position_m,
            scn.buoy.initial_velocity_m_s,
            scn.pto.initial_flywheel_speed_rad_s,
        );
        Ok(Self {
            equations,
            state,
            integrator,
            dt_s,
            steps: 0,
            inertia_work_j: 0.0,
            tilt_target_rad: scn.frame.tilt_deg.to_radians(),
            tilt_motion: None,
            tilt_work_j: 0.0,
            kinematics: (scn.pto.pinion_radius_m, scn.pto.gear_ratio),
            dense_y: Vec::new(),
            dense_dy: Vec::new(),
        })
    }

    /// A changed flywheel inertia at constant angular momentum of what turns with it: the
    /// free flywheel alone, or, engaged, buoy and flywheel together through the clutch.
    /// Returns the change of kinetic energy (the actuator's work).
    fn change_inertia(&mut self, inertia_kg_m2: f64) -> f64 {
        let e0 = self.equations.stored_energy_j(&self.state);
        let PtoModel::Brmc(b) = &mut self.equations.pto else {
            return 0.0;
        };
        let old = *b;
        b.flywheel_inertia_kg_m2 = inertia_kg_m2;
        let y = &mut self.state.y;
        match self.state.mode.clutch {
            Clutch::Free => {
                y[idx::FLYWHEEL_SPEED] *= old.flywheel_inertia_kg_m2 / inertia_kg_m2;
            }
            Clutch::Engaged(d) => {
                let m = self.equations.mass_eff_kg
                    + self.equations.hfw.map_or(0.0, |h| h.reflected_mass_kg());
                let v = y[idx::VELOCITY] * (m + old.reflected_inertia_kg())
                    / (m + b.reflected_inertia_kg());
                y[idx::VELOCITY] = v;
                y[idx::FLYWHEEL_SPEED] = (b.ratio_rad_per_m() * f64::from(d) * v).max(0.0);
            }
        }
        self.equations.stored_energy_j(&self.state) - e0
    }

    /// A changed HFW inertia on its rack branch at constant momentum of what moves with
    /// the rack: buoy and chamber, with the flywheel through an engaged clutch. Returns
    /// the change of kinetic energy (the actuator's work).
    fn change_hfw_inertia(&mut self, inertia_kg_m2: f64) -> f64 {
        let e0 = self.equations.stored_energy_j(&self.state);
        let Some(h) = self.equations.hfw.as_mut() else {
            return 0.0;
        };
        let m_old = h.reflected_mass_kg();
        h.inertia_kg_m2 = inertia_kg_m2;
        let m_new = h.reflected_mass_kg();
        let engaged = match (&self.equations.pto, self.state.mode.clutch) {
            (PtoModel::Brmc(b), Clutch::Engaged(d)) => {
                Some((b.reflected_inertia_kg(), b.ratio_rad_per_m(), d))
            }
            _ => None,
        };
        let m = self.equations.mass_eff_kg + engaged.map_or(0.0, |e| e.0);
        let y = &mut self.state.y;
        let v = y[idx::VELOCITY] * (m + m_old) / (m + m_new);
        y[idx::VELOCITY] = v;
        if let Some((_, r, d)) = engaged {
            y[idx::FLYWHEEL_SPEED] = (r * f64::from(d) * v).max(0.0);
        }
        self.equations.stored_energy_j(&self.state) - e0
    }
}

/// A parameter of the lumped model that an estimator may change between steps (the ones
/// `wec validate --calibrate` fits, and the brake's load coefficient).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Parameter {
    /// Morison drag coefficient C_d (`buoy.drag_coefficient`).
    DragCoefficient,
    /// R_u of the brake law (`pto.load_coefficient`), N·m·s/rad.
    LoadCoefficient,
    /// T_sd, drag torque of an over-running clutch (`pto.losses.clutch_drag_torque_n_m`).
    ClutchDrag,
    /// η of the rack and the gear meshes, one value for both
    /// (`pto.losses.rack_mesh_efficiency`, `pto.losses.gear_mesh_efficiency`).
    MeshEfficiency,
    /// μ_g of the shaft's linear bearings (`pto.losses.guide_friction_coefficient`).
    GuideFriction,
}

impl serde::Serialize for Parameter {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl Parameter {
    /// Every parameter, in a stable order.
    pub const ALL: [Parameter; 5] = [
        Parameter::DragCoefficient,
        Parameter::LoadCoefficient,
        Parameter::ClutchDrag,
        Parameter::MeshEfficiency,
        Parameter::GuideFriction,
    ];

    /// Its name in outputs, with its unit.
    pub fn name(self) -> &'static str {
        match self {
            Parameter::DragCoefficient => "drag_coefficient",
            Parameter::LoadCoefficient => "load_coefficient_n_m_s_rad",
            Parameter::ClutchDrag => "clutch_drag_torque_n_m",
            Parameter::MeshEfficiency => "mesh_efficiency",
            Parameter::GuideFriction => "guide_friction_coefficient",
        }
    }

    /// The values the model admits: C_d ≥ 0, R_u ≥ 0, T_sd ≥ 0, 0 < η ≤ 1, μ_g ≥ 0.
    fn admits(self, value: f64) -> bool {
        value.is_finite()
            && match self {
                Parameter::MeshEfficiency => value > 0.0 && value <= 1.0,
                _ => value >= 0.0,
            }
    }
}

impl Lumped {
    /// The value of a parameter (`None` for a BRMC parameter of a model without one).
    pub fn parameter(&self, p: Parameter) -> Option<f64> {
        let b = self.equations.brmc();
        match p {
            Parameter::DragCoefficient => Some(self.equations.hydro.config().drag_coefficient),
            Parameter::LoadCoefficient => b.map(|b| b.brake.load_coefficient_n_m_s_rad),
            Parameter::ClutchDrag => b.map(|b| b.losses.clutch_drag_torque_n_m),
            Parameter::MeshEfficiency => b.map(|b| b.losses.rack_mesh_efficiency),
            Parameter::GuideFriction => b.map(|b| b.losses.guide_friction_coefficient),
        }
    }

    /// Sets a parameter between steps; the state and its mode are kept (the next step's
    /// events meet any change of mode it causes, as for an actuator input).
    ///
    /// # Errors
    /// [`ModelError::Mechanism`] for a value the model does not admit or a BRMC
    /// parameter of a model without one.
    pub fn set_parameter(&mut self, p: Parameter, value: f64) -> Result<()> {
        if !p.admits(value) {
            return Err(ModelError::Mechanism(format!(
                "{} = {value} is not admitted (C_d, R_u, T_sd and μ_g finite and ≥ 0, η in (0, 1])",
                p.name()
            )));
        }
        self.integrator.invalidate();
        if p == Parameter::DragCoefficient {
            self.equations.hydro.set_drag_coefficient(value);
            return Ok(());
        }
        let PtoModel::Brmc(b) = &mut self.equations.pto else {
            return Err(ModelError::Mechanism(format!(
                "{} needs the BRMC power take-off",
                p.name()
            )));
        };
        match p {
            Parameter::DragCoefficient => {}
            Parameter::LoadCoefficient => b.brake.load_coefficient_n_m_s_rad = value,
            Parameter::ClutchDrag => b.losses.clutch_drag_torque_n_m = value,
            Parameter::MeshEfficiency => {
                b.losses.rack_mesh_efficiency = value;
                b.losses.gear_mesh_efficiency = value;
            }
            Parameter::GuideFriction => {
                b.losses.guide_friction_coefficient = value;
                if let Some(g) = self.equations.guide.as_mut() {
                    g.friction_coefficient = value;
                }
            }
        }
        Ok(())
    }

    /// The number of radiation states in the continuous state.
    pub fn radiation_state_len(&self) -> usize {
        self.state.y.len() - idx::RADIATION
    }

    /// Sets the continuous dynamic state (shaft position and velocity, flywheel speed, the
    /// radiation states; the flywheel angle and the energy integrals are kept) and settles
    /// the mode from it, as at the start of a run: an input that the state says turns
    /// faster than the flywheel engages its clutch, buoy and flywheel taking one speed
    /// at their joint momentum (a plastic engagement, m·v + I·r·θ̇ = (m + I·r²)·v′ with
    /// r = k_g/r_p), a clutch that would pull is freed, a shaft at rest under a force
    /// below break-away sticks, an end-stop reached is in contact.
    ///
    /// # Errors
    /// [`ModelError::Mechanism`] for a value not finite or a radiation part of another
    /// length than [`Lumped::radiation_state_len`].
    pub fn set_continuous_state(
        &mut self,
        position_m: f64,
        velocity_m_s: f64,
        flywheel_speed_rad_s: f64,
        radiation: &[f64],
    ) -> Result<()> {
        if radiation.len() != self.radiation_state_len() {
            return Err(ModelError::Mechanism(format!(
                "the model has {} radiation states, got {}",
                self.radiation_state_len(),
                radiation.len()
            )));
        }
        let finite = [position_m, velocity_m_s, flywheel_speed_rad_s]
            .iter()
            .chain(radiation)
            .all(|x| x.is_finite());
        if !finite {
            return Err(ModelError::Mechanism(
                "a continuous state must be finite".into(),
            ));
        }
        let mut v = velocity_m_s;
        let mut w = flywheel_speed_rad_s.max(0.0);
        if let Some(b) = self.equations.brmc() {
            let r = b.ratio_rad_per_m();
            if r * v.abs() > w {
                let m = self.equations.mass_eff_kg
                    + self.equations.hfw.map_or(0.0, |h| h.reflected_mass_kg());
                let i_r = b.reflected_inertia_kg();
                let s = v.signum();
                v = (m * v + s * r * b.flywheel_inertia_kg_m2 * w) / (m + i_r);
                w = r * v.abs();
            }
        }
        let y = &mut self.state.y;
        y[idx::POSITION] = position_m;
        y[idx::VELOCITY] = v;
        y[idx::FLYWHEEL_SPEED] = w;
        y[idx::RADIATION..].copy_from_slice(radiation);
        self.state.mode = Mode {
            clutch: Clutch::Free,
            stuck: false,
            end_stop: 0,
            slide: 0,
            hfw_power: 0,
        };
        self.equations.settle(&mut self.state);
        self.integrator.invalidate();
        Ok(())
    }

    /// Gives the wave new amplitudes and phases of its components, the frequencies kept
    /// ([`BuoyHydro::set_wave_amplitudes_phases`](crate::hydro::force::BuoyHydro)), and
    /// makes the wave's sums anew.
    ///
    /// # Errors
    /// As [`crate::hydro::force::BuoyHydro::set_wave_amplitudes_phases`], as
    /// [`ModelError::Mechanism`].
    pub fn set_wave_amplitudes_phases(
        &mut self,
        amplitude_m: &[f64],
        phase_rad: &[f64],
    ) -> Result<()> {
        self.equations
            .hydro
            .set_wave_amplitudes_phases(amplitude_m, phase_rad)
            .map_err(|e| ModelError::Mechanism(e.to_string()))?;
        self.equations.set_step(self.dt_s);
        self.integrator.invalidate();
        Ok(())
    }
}

impl Model for Lumped {
    fn kind(&self) -> ModelKind {
        ModelKind::Lumped
    }

    fn dt_s(&self) -> f64 {
        self.dt_s
    }

    fn time_s(&self) -> f64 {
        self.state.t_s
    }

    fn step(&mut self) -> Result<StepReport> {
        self.equations.sums.settle(self.state.t_s);
        if let Some(motion) = self.tilt_motion {
            // The frame holds, over the step, the servo's tilt at the step's middle; the
            // turn's change of stored energy is the servo's work.
            let tilt = motion.at(self.state.t_s + 0.5 * self.dt_s);
            if tilt != self.equations.tilt_rad {
                let e0 = self.equations.stored_energy_j(&self.state);
                self.equations.set_tilt(tilt);
                self.tilt_work_j += self.equations.stored_energy_j(&self.state) - e0;
                self.integrator.invalidate();
            }
            if tilt == motion.to_rad {
                self.tilt_motion = None;
            }
        }
        if let Some(mut clock) = self.equations.fk_clock {
            if clock.due(self.steps) {
                let pose = self.equations.hull_pose(self.state.position_m());
                let t = self.state.t_s;
                clock.update(t, self.equations.hydro.froude_krylov_wrench(t, &pose));
                self.equations.fk_clock = Some(clock);
                self.integrator.invalidate();
            }
        }
        let before = self.integrator.counters.events;
        // Each step ends on the grid, so the clock does not drift.
        let t_end = (self.steps + 1) as f64 * self.dt_s;
        self.integrator
            .step_to(&self.equations, &mut self.state, t_end)?;
        self.steps += 1;
        self.state.t_s = t_end;
        Ok(StepReport {
            events: self.integrator.counters.events - before,
        })
    }

    fn sample(&mut self) -> Sample {
        let (m, state) = (&self.equations, &self.state);
        let (f, dy) = self
            .integrator
            .derivative_kept(m, state.t_s, &state.y, state.mode);
        sample_of(m, self.kinematics, state.t_s, &state.y, state.mode, &f, dy)
    }

    fn keep_dense_output(&mut self) -> bool {
        self.integrator.keep_dense_output();
        true
    }

    fn sample_inside(&mut self, time_s: f64) -> Option<Sample> {
        let m = &self.equations;
        let mut y = std::mem::take(&mut self.dense_y);
        y.resize(self.state.y.len(), 0.0);
        let mut dy = std::mem::take(&mut self.dense_dy);
        dy.resize(self.state.y.len(), 0.0);
        let sample = self.integrator.state_at(m, time_s, &mut y).map(|mode| {
            let mut f = Forces::default();
            m.evaluate_into(Need::Sample, time_s, &y, mode, &mut dy, &mut f);
            sample_of(m, self.kinematics, time_s, &y, mode, &f, &dy)
        });
        self.dense_y = y;
        self.dense_dy = dy;
        sample
    }

    fn ledger(&mut self) -> Ledger {
        let y = &self.state.y;
        Ledger {
            time_s: self.state.t_s,
            excitation_j: y[idx::W_EXCITATION],
            brake_j: y[idx::E_BRAKE],
            load_j: y[idx::E_LOAD],
            friction_j: y[idx::E_FRICTION],
            radiated_j: y[idx::E_RADIATED],
            drag_j: y[idx::E_DRAG],
            coupling_j: 0.0,
            mesh_j: y[idx::E_MESH],
            clutch_drag_j: y[idx::E_CLUTCH_DRAG],
            bearing_j: y[idx::E_BEARING],
            guide_j: y[idx::E_GUIDE],
            end_stop_j: y[idx::E_END_STOP],
            control_j: y[idx::W_CONTROL] + self.inertia_work_j + self.tilt_work_j,
            stored_j: self.equations.stored_energy_j(&self.state),
            flywheel_angle_rad: y[idx::FLYWHEEL_ANGLE],
        }
    }

    fn counters(&self) -> Counters {
        self.integrator.counters
    }

    fn shaft_position_m(&self) -> f64 {
        self.state.position_m()
    }

    fn clutch_engaged(&self) -> bool {
        matches!(self.state.mode.clutch, Clutch::Engaged(_))
    }

    fn step_position_range_m(&self) -> (f64, f64) {
        let c = self.integrator.last_step;
        (c.low_m, c.high_m)
    }

    fn step_engaged_time_s(&self) -> f64 {
        self.integrator.last_step.engaged_s
    }

    fn declared_actuators(&self) -> ActuatorSet {
        let brmc = matches!(self.equations.pto, PtoModel::Brmc(_));
        ActuatorSet {
            load_coefficient: brmc,
            flywheel_inertia: brmc,
            buoy_force: true,
            hfw_inertia: self.equations.hfw.is_some(),
            frame_tilt: self.equations.tilt_servo,
        }
    }

    fn actuators(&self) -> Actuators {
        let (load, inertia) = match &self.equations.pto {
            PtoModel::Brmc(b) => (b.brake.load_coefficient_n_m_s_rad, b.flywheel_inertia_kg_m2),
            _ => (0.0, 0.0),
        };
        Actuators {
            load_coefficient_n_m_s_rad: load,
            flywheel_inertia_kg_m2: inertia,
            buoy_force_n: self.equations.control_force_n,
            hfw_inertia_kg_m2: self.equations.hfw.map_or(0.0, |h| h.inertia_kg_m2),
            frame_tilt_rad: self.tilt_target_rad,
        }
    }

    fn set_actuators(&mut self, next: &Actuators) -> Result<()> {
        let now = self.actuators();
        now.check_change(next)?;
        self.integrator.invalidate();
        if let PtoModel::Brmc(b) = &mut self.equations.pto {
            b.brake.load_coefficient_n_m_s_rad = next.load_coefficient_n_m_s_rad;
        }
        let flywheel_changed = next.flywheel_inertia_kg_m2 != now.flywheel_inertia_kg_m2;
        if flywheel_changed {
            self.inertia_work_j += self.change_inertia(next.flywheel_inertia_kg_m2);
        }
        if next.hfw_inertia_kg_m2 != now.hfw_inertia_kg_m2 {
            self.inertia_work_j += self.change_hfw_inertia(next.hfw_inertia_kg_m2);
        }
        self.equations.control_force_n = next.buoy_force_n;
        if next.frame_tilt_rad != now.frame_tilt_rad {
            // The frame turns from where it is toward the new target at the servo's rate.
            self.tilt_target_rad = next.frame_tilt_rad;
            self.tilt_motion = Some(TiltMotion {
                from_rad: self.equations.tilt_rad,
                to_rad: next.frame_tilt_rad,
                start_s: self.state.t_s,
            });
        }
        // A new flywheel speed may engage or free the clutch at once. Any other change
        // (a load, a force, the HFW's mass with the speed it shares) is met by the mode's
        // events, which the next sub-step's start finds violated if it is: settling here
        // would also re-decide a tie the last event resolved (a clutch just released
        // engaged again, to be released at the next step's start, unlocated).
        if flywheel_changed {
            self.equations.settle(&mut self.state);
        }
        Ok(())
    }

    fn apply_change(&mut self, change: &ModelChange) -> Result<()> {
        match change {
            ModelChange::Wave(w) => self.change_wave(w),
            ModelChange::Losses(l) => {
                let PtoModel::Brmc(b) = &mut self.equations.pto else {
                    return Err(ModelError::Mechanism(
                        "a change of the mechanism's losses needs the BRMC power take-off".into(),
                    ));
                };
                b.losses = *l;
                if let Some(g) = self.equations.guide.as_mut() {
                    g.friction_coefficient = l.guide_friction_coefficient;
                }
                self.integrator.invalidate();
                Ok(())
            }
        }
    }
}

impl Lumped {
    /// A change of the wave: the force element's excitation made for the new field, the
    /// wave's sums fading from the old field's to the new one's.
    fn change_wave(&mut self, change: &crate::waves::WaveChange) -> Result<()> {
        let old = self.equations.hydro.wave().clone();
        self.equations
            .hydro
            .set_wave(&change.field)
            .map_err(|e| ModelError::Mechanism(e.to_string()))?;
        self.equations
            .sums
            .change(&self.equations.hydro, old, change.clone());
        self.integrator.invalidate();
        Ok(())
    }
}

/// The output sample of the state `y` in `mode` at `t_s`, with the forces `f` and the
/// derivative `dy` there: at a step's end or, from the dense output, inside a step.
fn sample_of(
    m: &LumpedEquations,
    kinematics: (f64, f64),
    t_s: f64,
    y: &[f64],
    mode: Mode,
    f: &Forces,
    dy: &[f64],
) -> Sample {
    let generated_power_w = dy[idx::E_BRAKE];
    let (heave, surge) = m.heave_surge_m(y[idx::POSITION]);
    let (input, dir) = match &m.pto {
        PtoModel::Brmc(b) => (
            b.imposed_speed_rad_s(y[idx::VELOCITY]),
            match mode.clutch {
                Clutch::Engaged(d) => d,
                Clutch::Free => 0,
            },
        ),
        _ => (0.0, 0),
    };
    let (r_p, k_g) = kinematics;
    let mut s = Sample {
        time_s: t_s,
        wave_elevation_m: m.sums.elevation_m(&m.hydro, t_s),
        buoy_position_m: y[idx::POSITION],
        buoy_velocity_m_s: y[idx::VELOCITY],
        flywheel_speed_rad_s: y[idx::FLYWHEEL_SPEED],
        input_speed_rad_s: input,
        clutch_engaged: u8::from(dir != 0),
        clutch_direction: dir,
        brake_torque_n_m: f.brake_torque_n_m,
        pto_force_n: f.pto_n(),
        excitation_force_n: f.excitation_n,
        radiation_force_n: f.radiation_n,
        generated_power_w,
        hydrostatic_force_n: f.hydrostatic_n,
        drag_force_n: f.drag_n,
        friction_force_n: f.friction_n,
        clutch_torque_n_m: f.clutch_torque_n_m,
        flywheel_angle_rad: y[idx::FLYWHEEL_ANGLE],
        shaft_stuck: u8::from(mode.stuck),
        heave_m: heave,
        surge_m: surge,
        generated_energy_j: y[idx::E_BRAKE],
        side_load_n: f.side_load_n,
        guide_friction_force_n: f.guide_n,
        bushing_lower_n: f.bushing_n[0],
        bushing_upper_n: f.bushing_n[1],
        end_stop_force_n: f.end_stop_n,
        load_coefficient_n_m_s_rad: match &m.pto {
            PtoModel::Brmc(b) => b.brake.load_coefficient_n_m_s_rad,
            _ => 0.0,
        },
        ..Sample::default()
    };
    let mut joints = JointValues::rigid(
        m.tilt_rad,
        y[idx::POSITION],
        y[idx::FLYWHEEL_ANGLE],
        r_p,
        k_g,
    );
    if let Some(h) = m.hfw {
        joints = joints.with_hfw(h.pinion_radius_m, h.gear_ratio);
        s.hfw_speed_rad_s = h.ratio_rad_per_m() * y[idx::VELOCITY];
    }
    s.set_joints(&joints);
    s
}
