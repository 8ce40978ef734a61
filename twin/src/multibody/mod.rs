//! The multibody twin: the mechanism of `urdf/wec.urdf` as rigid bodies in Rapier (f64),
//! driven by the same hydrodynamic force element and PTO laws as the lumped model.
//!
//! Rapier carries the bodies and their joints: the tilting frame on a revolute joint to
//! the ground, held by a position motor that follows the tilt profile (its impulse is the
//! actuator's effort); the buoy with shaft and rack on a prismatic joint along the frame
//! axis; pinions, drive gears and the output shaft (driven gear + flywheel + brake rotor,
//! one rigid body) on revolute joints to the frame. Rapier has no gear or rack-and-pinion
//! joint, so the couplings are ours, computed each step from the bodies' joint
//! coordinates and applied to the bodies as impulses before Rapier steps:
//!
//! - **meshes** (rack–pinion ×2, drive gear–driven gear ×2): compliant contacts with a
//!   backlash dead zone of total width `pto.backlash_m` (±b/2 about the centred mesh), a
//!   spring–damper law that never pulls (as Modelica's ElastoBacklash);
//! - **one-way clutches** (sprags) between each pinion and its drive gear: a stiff
//!   torsional spring–damper that only carries torque driving the gear forward; when the
//!   gear overruns, the spring's rest angle follows (the sprag slips at zero torque).
//!
//! Each coupling is solved implicitly (force from the mean of the spring's deflection at
//! the start and end of the step, end-of-step velocities), and so are the shaft friction,
//! the brake and the bearings (bounded impulses that hold a coordinate at rest or slide
//! with their law at the step's end speed). The couplings' linear system is solved
//! exactly for the active set Gauss–Seidel sweeps find (contacts, sides, holding
//! frictions), so the solve's error does not depend on the step: stiff meshes are stable
//! at 5 ms. The smooth forces (hydrodynamics, weights) are explicit, at the positions the
//! step starts from, as Rapier's symplectic step wants; the radiation memory advances
//! with the velocity the step moves the buoy with. Every impulse's work is booked with
//! the mean of the velocities before and after the step (ΔE_kin = ū·ΣP exactly), so the
//! audit closes to the step's own error.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Pose, Rotation, Vector};
use rapier3d_f64::prelude::{ImpulseJointHandle, PhysicsWorld, RigidBodyHandle};

use crate::hydro::force::BuoyHydro;
use crate::mechanism::{Mechanism, MechanismError};
use crate::pto::Brmc;
pub use crate::signals::MechanismState;

mod build;
mod coupling;
mod model;
mod pricing;

use crate::hydro::memory::DiscreteStateSpace;
pub use build::{build, build_with_mechanism, step_s, tilt_profile, HFW_MAX_DT_S};
use coupling::{CoordinateFriction, Coupling, Solution};

/// Stiffness and damping of the couplings, and the integration step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CouplingParams {
    /// Rack–pinion mesh stiffness (N/m along the rack).
    pub rack_stiffness_n_m: f64,
    /// Rack–pinion mesh damping.
    pub rack_damping_n_s_m: f64,
    /// Drive gear–driven gear mesh stiffness (N/m along the pitch line).
    pub gear_stiffness_n_m: f64,
    /// Gear mesh damping.
    pub gear_damping_n_s_m: f64,
    /// One-way clutch torsional stiffness.
    pub sprag_stiffness_n_m_rad: f64,
    /// One-way clutch torsional damping.
    pub sprag_damping_n_m_s_rad: f64,
    /// Total backlash of each mesh (m at the pitch line).
    pub backlash_m: f64,
    /// Kept for parameter sets written before the shaft friction became an implicit,
    /// bounded impulse with true stiction; no longer read.
    pub friction_speed_m_s: f64,
    /// Kept for parameter sets written before the brake's break-away became an implicit,
    /// bounded impulse; no longer read.
    pub brake_speed_rad_s: f64,
    /// Rapier time step.
    pub dt_s: f64,
    /// Tilt actuator stiffness (N·m/rad) and damping (N·m·s/rad) of its position servo.
    pub tilt_servo: (f64, f64),
    /// Rapier solver iterations per step.
    pub solver_iterations: usize,
}

impl Default for CouplingParams {
    fn default() -> Self {
        Self {
            rack_stiffness_n_m: 5.0e6,
            rack_damping_n_s_m: 2.0e3,
            gear_stiffness_n_m: 5.0e6,
            gear_damping_n_s_m: 2.0e2,
            sprag_stiffness_n_m_rad: 2.0e4,
            sprag_damping_n_m_s_rad: 2.0,
            backlash_m: 0.0,
            friction_speed_m_s: 1e-3,
            brake_speed_rad_s: 0.05,
            dt_s: 5e-3,
            tilt_servo: (2.0e7, 2.0e5),
            solver_iterations: 1,
        }
    }
}

/// A tilt profile: constant, or a linear ramp between two angles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TiltProfile {
    /// Angle before the ramp.
    pub start_rad: f64,
    /// Angle after the ramp.
    pub end_rad: f64,
    /// Ramp start.
    pub ramp_start_s: f64,
    /// Ramp end.
    pub ramp_end_s: f64,
    /// The frame on its servo even at a constant tilt (`frame.tilt_servo`), so its tilt
    /// actuator can move it.
    pub servo: bool,
}

impl TiltProfile {
    /// A constant tilt.
    pub fn constant(rad: f64) -> Self {
        Self {
            start_rad: rad,
            end_rad: rad,
            ramp_start_s: 0.0,
            ramp_end_s: 0.0,
            servo: false,
        }
    }

    /// Whether the frame is held fixed (a constant tilt and no servo asked for).
    pub fn fixed(&self) -> bool {
        !self.servo && (self.start_rad == self.end_rad || self.ramp_end_s <= self.ramp_start_s)
    }

    /// The angle at time t.
    pub fn at(&self, t_s: f64) -> f64 {
        if t_s <= self.ramp_start_s || self.ramp_end_s <= self.ramp_start_s {
            if t_s > self.ramp_end_s && self.ramp_end_s > self.ramp_start_s {
                return self.end_rad;
            }
            return if t_s <= self.ramp_start_s {
                self.start_rad
            } else {
                self.end_rad
            };
        }
        if t_s >= self.ramp_end_s {
            return self.end_rad;
        }
        let u = (t_s - self.ramp_start_s) / (self.ramp_end_s - self.ramp_start_s);
        self.start_rad + (self.end_rad - self.start_rad) * u
    }
}

/// Why the multibody model cannot be built or run.
#[derive(Debug, thiserror::Error)]
pub enum MultibodyError {
    /// The URDF is wrong.
    #[error(transparent)]
    Mechanism(#[from] MechanismError),
    /// A parameter is out of its domain.
    #[error("{0}")]
    Parameter(String),
    /// The simulation diverged.
    #[error(
        "the multibody simulation went unstable at t = {time_s:.4} s ({what}); reduce the step"
    )]
    Unstable {
        /// When.
        time_s: f64,
        /// What.
        what: String,
        /// The step.
        dt_s: f64,
        /// The largest step the element that failed allows, if known (else infinite).
        limit_s: f64,
    },
}

/// Result of this module.
pub type Result<T> = std::result::Result<T, MultibodyError>;

fn v(n: &Vector3<f64>) -> Vector {
    Vector::new(n.x, n.y, n.z)
}

fn n3(g: Vector) -> Vector3<f64> {
    Vector3::new(g.x, g.y, g.z)
}

fn pose_of(iso: &Isometry3<f64>) -> Pose {
    let q = iso.rotation.quaternion();
    Pose::from_parts(
        v(&iso.translation.vector),
        Rotation::from_xyzw(q.i, q.j, q.k, q.w),
    )
}

fn iso_of(p: &Pose) -> Isometry3<f64> {
    let r = p.rotation;
    Isometry3::from_parts(
        Translation3::new(p.translation.x, p.translation.y, p.translation.z),
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(r.w, r.x, r.y, r.z)),
    )
}

/// Generalized coordinates: l, φ_pinion_up, φ_pinion_down, φ_drive_up, φ_drive_down, θ.
const NQ: usize = 8;
const L: usize = 0;
const PU: usize = 1;
const PD: usize = 2;
const DU: usize = 3;
const DD: usize = 4;
const TH: usize = 5;
/// The HFW branch's pinion and chamber (at rest, with unit inertia, without the branch).
const HP: usize = 6;
const HC: usize = 7;
/// Most turning bodies: the five of the rectifier and the HFW's two.
const GEARS_MAX: usize = 7;

/// The multibody model of one scenario.
pub struct MultibodyModel {
    world: PhysicsWorld,
    frame: RigidBodyHandle,
    buoy: RigidBodyHandle,
    /// The turning bodies: [`GEAR_LINKS`], then the HFW branch's (body k has coordinate
    /// k + 1).
    gears: Vec<RigidBodyHandle>,
    tilt_joint: Option<ImpulseJointHandle>,
    /// The buoy's prismatic joint on the frame (its reaction is the side load); `None`
    /// on a fixed frame, where the buoy rides locked axes.
    shaft_joint: Option<ImpulseJointHandle>,
    /// The loads applied to the buoy across the shaft over the last step, as force along
    /// the frame's x (N) and moment about its y at the centre of mass (N·m): on locked
    /// axes the bushings' reactions are their opposite.
    buoy_across: (f64, f64),
    hydro: BuoyHydro,
    brmc: Brmc,
    params: CouplingParams,
    tilt: TiltProfile,
    /// The radiation memory of surge and heave, discretised exactly for the step.
    memory: Option<[DiscreteStateSpace; 2]>,
    mass_kg: f64,
    sphere_rest_z_m: f64,
    couplings: [Coupling; coupling::COUPLINGS],
    /// Whether the end-stops pushed in the last step.
    end_stop_contact: bool,
    /// The mesh Froude–Krylov force's clock (`None`: integrated at every evaluation).
    fk_clock: Option<crate::hydro::mesh::FkClock>,
    /// The wave's sums at the buoy per step (the lumped model's, on this model's grid of
    /// whole steps; see [`crate::hydro::sums`]).
    sums: crate::hydro::sums::BuoyWaveSums,
    q: [f64; NQ],
    inertia: [f64; NQ],
    rotations_prev: [UnitQuaternion<f64>; GEARS_MAX],
    /// Time.
    pub t_s: f64,
    /// Work of every force element and loss so far (the ledger's integrals; its time,
    /// stored energy and flywheel angle are filled when it is read).
    pub energies: crate::energy::Ledger,
    /// The mechanism after the last step.
    pub last: MechanismState,
    /// Impacts: times a mesh came into contact after being open.
    pub impacts: u64,
    open: [bool; coupling::MESHES.len()],
    /// The impacts and engagements priced one by one.
    pricer: pricing::Pricer,
    weights: Vec<(RigidBodyHandle, f64)>,
    frame_pivot_z_m: f64,
    /// The mechanism description (poses are taken through it).
    pub mechanism: Mechanism,
    fixed_offsets: [Isometry3<f64>; 2],
    /// The output shaft's merged link (with flywheel and brake rotor) and its axis in the
    /// body's frame: the mass properties a change of flywheel inertia rewrites.
    output_body: (crate::mechanism::Link, Vector3<f64>),
    /// The HFW branch (its chamber's inertia now) and the chamber's link and axis: the
    /// mass properties a change of the HFW's inertia rewrites.
    hfw: Option<(crate::pto::HfwBranch, crate::mechanism::Link, Vector3<f64>)>,
    /// Steps taken (the clock is steps × dt).
    steps: u64,
    counters: crate::model::Counters,
    /// Whether each sprag carried torque after the last step.
    sprag_engaged: [bool; 2],
    /// When each sprag last released, s (for the engagement episodes,
    /// [`crate::model::ENGAGEMENT_CHATTER_S`]).
    sprag_released_s: [f64; 2],
    /// Whether the shaft is held in the friction law's stiction band.
    stuck: bool,
    /// Net force along the shaft at the start of the last step, without friction.
    net_shaft_force_n: f64,
    /// The extra force on the buoy along the shaft (an actuator input).
    control_force_n: f64,
    /// Joint coordinates and rates after the last step.
    end_state: ([f64; NQ], [f64; NQ]),
    /// Whether `q`, the angles' unwrapping state and `end_state` are the bodies' own
    /// (a step's end computes them; whatever moves a body outside a step clears it), so
    /// the next step starts from them instead of computing them again.
    coordinates_current: bool,
    /// The buoy link as the URDF gives it and the buoy body's mass without added mass
    /// (the mass properties a tilt ramp rewrites as the added mass follows the frame).
    buoy_body: (crate::mechanism::Link, f64),
    /// The frictions of the last step on the shaft and on the output, and the solve.
    frictions: [CoordinateFriction; 2],
    last_solution: Solution,
    /// Shares of the last step's frictions: guide friction in the shaft's (sliding,
    /// held), brake and its load part in the output's.
    friction_shares: FrictionShares,
    /// Side load on the shaft's linear bearings after the last step (N, + frame x).
    side_load_n: f64,
    /// The shaft guide's bushings (`None`: the URDF gives none, and μ_g = 0).
    guide: Option<crate::pto::Guide>,
    /// Their reactions on the shaft after the last step (lower, upper; N, + frame x),
    /// from the prismatic joint's force and torque.
    bushing_n: [f64; 2],
    /// The bushings' reactions to the explicit forces at the start of the last step.
    explicit_bushing_n: [f64; 2],
    /// Side load of the explicit forces at the start of the last step (the first step's
    /// estimate, before the joint has a reaction).
    explicit_side_n: f64,
}

/// How the frictions' impulses divide among the ledger's lines.
#[derive(Debug, Clone, Copy, Default)]
struct FrictionShares {
    /// Guide friction's share of the shaft's sliding impulse.
    guide_sliding: f64,
    /// Its share of the holding impulse.
    guide_held: f64,
    /// The brake's share of the output's impulse (the rest is the bearings').
    brake: f64,
    /// The R_u·θ̇ load's share of it.
    load: f64,
}

impl std::fmt::Debug for MultibodyModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MultibodyModel")
            .field("t_s", &self.t_s)
            .field("q", &self.q)
            .finish()
    }
}

pub(crate) const GEAR_LINKS: [&str; 5] = [
    "pinion_up",
    "pinion_down",
    "drive_gear_up",
    "drive_gear_down",
    "output_shaft",
];
pub(crate) const GEAR_JOINTS: [&str; 5] = [
    "pinion_up_joint",
    "pinion_down_joint",
    "drive_gear_up_joint",
    "drive_gear_down_joint",
    "output_joint",
];
