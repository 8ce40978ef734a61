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
//! Each coupling is solved implicitly with the trapezoidal rule (force from the mean of
//! the spring's deflection at the start and end of the step, end-of-step velocities),
//! Gauss–Seidel over the chain of couplings. With Rapier's symplectic position update
//! this makes a coupling's work equal to minus its change of spring energy (plus its
//! damping), whatever the stiffness: stiff meshes are stable at a millisecond step and a
//! lossless mechanism does not create energy. The smooth forces (hydrodynamics,
//! friction, brake, weights) are explicit.

use std::collections::VecDeque;

use nalgebra::{DMatrix, DVector, Isometry3, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Pose, Rotation, Vector};
use rapier3d_f64::prelude::{
    GenericJointBuilder, ImpulseJointHandle, JointAxesMask, JointAxis, MassProperties,
    PhysicsWorld, PrismaticJointBuilder, RevoluteJointBuilder, RigidBodyBuilder, RigidBodyHandle,
};

use crate::hydro::force::{BuoyHydro, Radiation, HEAVE, SURGE};
use crate::mechanism::{Mechanism, MechanismError};
use crate::pto::Brmc;

pub mod run;
pub use run::{run_multibody, run_multibody_setup};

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
    /// Pitch radius of the drive gears (m); the driven gear's is this / k_g.
    pub drive_gear_radius_m: f64,
    /// Speed under which shaft friction is a steep viscous law (regularised stiction).
    pub friction_speed_m_s: f64,
    /// Speed under which the brake torque is a steep viscous law.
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
            drive_gear_radius_m: 0.08,
            friction_speed_m_s: 1e-3,
            brake_speed_rad_s: 0.05,
            dt_s: 2e-3,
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
}

impl TiltProfile {
    /// A constant tilt.
    pub fn constant(rad: f64) -> Self {
        Self {
            start_rad: rad,
            end_rad: rad,
            ramp_start_s: 0.0,
            ramp_end_s: 0.0,
        }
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

/// The radiation memory of one mode discretised exactly for the step (zero-order hold on
/// the velocity): z ← Φ z + Γ v.
#[derive(Debug, Clone)]
struct DiscreteMemory {
    phi: DMatrix<f64>,
    gamma: DVector<f64>,
    c: DVector<f64>,
    d: f64,
    z: DVector<f64>,
}

impl DiscreteMemory {
    fn new(ss: &crate::hydro::memory::StateSpace, dt: f64) -> Self {
        let n = ss.order();
        // Augmented exponential [[A, B], [0, 0]]·dt gives Φ and Γ together.
        let mut m = DMatrix::<f64>::zeros(n + 1, n + 1);
        m.view_mut((0, 0), (n, n)).copy_from(&(&ss.a * dt));
        m.view_mut((0, n), (n, 1)).copy_from(&(&ss.b * dt));
        let e = m.exp();
        Self {
            phi: e.view((0, 0), (n, n)).into_owned(),
            gamma: e.view((0, n), (n, 1)).column(0).into_owned(),
            c: ss.c.clone(),
            d: ss.d,
            z: DVector::zeros(n),
        }
    }

    fn output(&self, velocity: f64) -> f64 {
        self.c.dot(&self.z) + self.d * velocity
    }

    fn advance(&mut self, velocity: f64) {
        self.z = &self.phi * &self.z + &self.gamma * velocity;
    }
}

/// The memory states rebuilt from the force element's state-space models.
fn memories(hydro: &BuoyHydro, dt: f64) -> Option<[DiscreteMemory; 2]> {
    match &hydro.radiation {
        Radiation::Memory { .. } => {
            let (s, h) = hydro.state_spaces()?;
            Some([DiscreteMemory::new(&s, dt), DiscreteMemory::new(&h, dt)])
        }
        _ => None,
    }
}

/// One implicit coupling: a unilateral (or two-sided with a gap) spring–damper on a
/// generalized deflection δ = J·q between joint coordinates.
#[derive(Debug, Clone, Copy)]
struct Coupling {
    /// Indices into the joint-coordinate vector and their coefficients.
    terms: [(usize, f64); 2],
    stiffness: f64,
    damping: f64,
    /// Half width of the dead zone.
    half_gap: f64,
    /// Only compression above the gap transmits (one-way clutch).
    one_way: bool,
    /// Rest offset (the sprag's ratchet angle).
    rest: f64,
}

/// Generalized coordinates: l, φ_pinion_up, φ_pinion_down, φ_drive_up, φ_drive_down, θ.
const NQ: usize = 6;
const L: usize = 0;
const PU: usize = 1;
const PD: usize = 2;
const DU: usize = 3;
const DD: usize = 4;
const TH: usize = 5;

/// What happened in the mechanism at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct MechanismState {
    /// Mesh forces: rack–pinion up, rack–pinion down, gear up, gear down (N).
    pub mesh_force_n: [f64; 4],
    /// Deflection beyond the dead zone (positive = contact), same order (m).
    pub mesh_deflection_m: [f64; 4],
    /// Position inside the backlash gap of each rack–pinion mesh (m, ±b/2 at contact).
    pub backlash_gap_m: [f64; 2],
    /// Clutch torques, up and down (N·m).
    pub clutch_torque_n_m: [f64; 2],
    /// Tilt actuator torque about the tilt axis (N·m).
    pub actuator_torque_n_m: f64,
    /// Frame tilt.
    pub tilt_rad: f64,
}

/// Energy terms integrated by the multibody model (J).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Energies {
    /// Work of excitation.
    pub excitation_j: f64,
    /// Brake energy.
    pub brake_j: f64,
    /// R_u part of it.
    pub load_j: f64,
    /// Shaft friction.
    pub friction_j: f64,
    /// Radiated.
    pub radiated_j: f64,
    /// Drag.
    pub drag_j: f64,
    /// Mesh and clutch damping.
    pub coupling_damping_j: f64,
    /// Work of the tilt actuator.
    pub actuator_j: f64,
}

/// The multibody model of one scenario.
pub struct MultibodyModel {
    world: PhysicsWorld,
    frame: RigidBodyHandle,
    buoy: RigidBodyHandle,
    gears: [RigidBodyHandle; 5],
    tilt_joint: Option<ImpulseJointHandle>,
    hydro: BuoyHydro,
    brmc: Brmc,
    params: CouplingParams,
    tilt: TiltProfile,
    memory: Option<[DiscreteMemory; 2]>,
    mass_kg: f64,
    sphere_rest_z_m: f64,
    couplings: [Coupling; 6],
    q: [f64; NQ],
    inertia: [f64; NQ],
    rotations_prev: [UnitQuaternion<f64>; 5],
    /// Time.
    pub t_s: f64,
    /// Energy terms so far.
    pub energies: Energies,
    /// The mechanism after the last step.
    pub last: MechanismState,
    /// Impacts: times a mesh came into contact after being open.
    pub impacts: u64,
    open: [bool; 4],
    weights: Vec<(RigidBodyHandle, f64)>,
    frame_pivot_z_m: f64,
    history: VecDeque<f64>,
    /// The mechanism description (poses are taken through it).
    pub mechanism: Mechanism,
    fixed_offsets: [Isometry3<f64>; 2],
}

impl std::fmt::Debug for MultibodyModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MultibodyModel")
            .field("t_s", &self.t_s)
            .field("q", &self.q)
            .finish()
    }
}

const GEAR_LINKS: [&str; 5] = [
    "pinion_up",
    "pinion_down",
    "drive_gear_up",
    "drive_gear_down",
    "output_shaft",
];
const GEAR_JOINTS: [&str; 5] = [
    "pinion_up_joint",
    "pinion_down_joint",
    "drive_gear_up_joint",
    "drive_gear_down_joint",
    "output_joint",
];

fn mass_props(link: &crate::mechanism::Link) -> MassProperties {
    let i = link.inertia_kg_m2;
    MassProperties::with_inertia_matrix(
        v(&link.com_m),
        link.mass_kg,
        rapier3d_f64::math::Matrix::from_cols_array(&[
            i[(0, 0)],
            i[(1, 0)],
            i[(2, 0)],
            i[(0, 1)],
            i[(1, 1)],
            i[(2, 1)],
            i[(0, 2)],
            i[(1, 2)],
            i[(2, 2)],
        ]),
    )
}

impl MultibodyModel {
    /// Builds the model. `mechanism` must already be adapted to the scenario
    /// ([`Mechanism::adapt`]); `mass_kg` is the buoy's (the hydrostatic weight).
    pub fn new(
        mut mechanism: Mechanism,
        hydro: BuoyHydro,
        brmc: Brmc,
        mass_kg: f64,
        tilt: TiltProfile,
        params: CouplingParams,
    ) -> Result<Self> {
        if params.backlash_m.is_nan() || params.backlash_m < 0.0 {
            return Err(MultibodyError::Parameter(format!(
                "pto.backlash_m must be ≥ 0, found {} m",
                params.backlash_m
            )));
        }
        let r_p = brmc.pinion_radius_m;
        let k_g = brmc.gear_ratio;
        let r_d = params.drive_gear_radius_m;
        let r_n = r_d / k_g;
        // Output-side inertia consistent with the lumped I_fl: the flywheel carries what
        // the output shaft, brake rotor and both drive gears (through k_g) do not.
        let link_iyy =
            |m: &Mechanism, n: &str| m.link(n).map(|l| l.inertia_kg_m2[(1, 1)]).unwrap_or(0.0);
        let others = link_iyy(&mechanism, "output_shaft")
            + link_iyy(&mechanism, "brake_rotor")
            + 2.0 * link_iyy(&mechanism, "drive_gear_up") / (k_g * k_g);
        let fly_iyy = brmc.flywheel_inertia_kg_m2 - others;
        if fly_iyy <= 0.0 {
            return Err(MultibodyError::Parameter(format!(
                "pto.flywheel_inertia_kg_m2 = {} kg·m² is less than the inertia of the output \
                 shaft, brake rotor and drive gears ({others:.5} kg·m²) in {}",
                brmc.flywheel_inertia_kg_m2,
                mechanism.source.display()
            )));
        }
        if let Some(f) = mechanism.link_mut("flywheel") {
            let s = fly_iyy / f.inertia_kg_m2[(1, 1)];
            f.inertia_kg_m2 *= s;
        }
        // The pinions turn with the rack: their inertia is part of the moving mass the
        // lumped model calls M_b, so the buoy body carries the rest.
        let pinion_equiv = 2.0 * link_iyy(&mechanism, "pinion_up") / (r_p * r_p);
        let added = hydro.added_mass_kg();
        let beta0 = tilt.at(0.0);
        let added_along = added[SURGE] * beta0.sin().powi(2) + added[HEAVE] * beta0.cos().powi(2);
        let buoy_body_mass = mass_kg - pinion_equiv + added_along;
        if buoy_body_mass <= 0.0 {
            return Err(MultibodyError::Parameter(format!(
                "buoy.mass_kg = {mass_kg} kg is less than the pinions' equivalent mass {pinion_equiv:.3} kg"
            )));
        }

        let fk = mechanism.forward_kinematics(|j| if j == "tilt" { beta0 } else { 0.0 });
        let world_of = |name: &str| {
            fk.iter()
                .find(|(n, ..)| n == name)
                .map(|(.., w)| *w)
                .unwrap_or_else(Isometry3::identity)
        };
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO;
        world.integration_parameters.dt = params.dt_s;
        world.integration_parameters.num_solver_iterations = params.solver_iterations;
        let ground = world.bodies.insert(RigidBodyBuilder::fixed().build());

        let link = |m: &Mechanism, n: &str| -> Result<crate::mechanism::Link> {
            m.link(n).cloned().ok_or_else(|| {
                MultibodyError::Mechanism(MechanismError::Element {
                    path: m.source.clone(),
                    element: format!("link {n}"),
                    message: "missing".into(),
                })
            })
        };
        let joint = |m: &Mechanism, n: &str| -> Result<crate::mechanism::Joint> {
            m.joint(n).cloned().ok_or_else(|| {
                MultibodyError::Mechanism(MechanismError::Element {
                    path: m.source.clone(),
                    element: format!("joint {n}"),
                    message: "missing".into(),
                })
            })
        };

        // Frame on the tilt joint.
        let frame_link = link(&mechanism, "tilt_frame")?;
        let tilt_j = joint(&mechanism, "tilt")?;
        let frame_world = world_of("tilt_frame");
        // A constant tilt holds the frame exactly (a fixed body); a profile drives it with a
        // position servo on the tilt joint, whose impulse is the actuator's effort.
        let constant_tilt = tilt.start_rad == tilt.end_rad || tilt.ramp_end_s <= tilt.ramp_start_s;
        let frame_builder = if constant_tilt {
            RigidBodyBuilder::fixed()
        } else {
            RigidBodyBuilder::dynamic()
        };
        let frame = world.bodies.insert(
            frame_builder
                .pose(pose_of(&frame_world))
                .additional_mass_properties(mass_props(&frame_link))
                .can_sleep(false)
                .build(),
        );
        let (ks, cs) = params.tilt_servo;
        let tilt_axis = v(&tilt_j.axis.into_inner());
        let tilt_builder = RevoluteJointBuilder::new(tilt_axis)
            .local_anchor1(v(&tilt_j.parent_from_joint.translation.vector))
            .local_anchor2(Vector::ZERO)
            .motor_position(beta0, ks, cs)
            .motor_max_force(1e9);
        let tilt_joint = (!constant_tilt).then(|| {
            world
                .impulse_joints
                .insert(ground, frame, tilt_builder, true)
        });

        // Buoy on the prismatic shaft joint.
        let mut buoy_link = link(&mechanism, "buoy")?;
        let shaft_j = joint(&mechanism, "shaft")?;
        let inertia_scale = buoy_body_mass / buoy_link.mass_kg;
        buoy_link.mass_kg = buoy_body_mass;
        buoy_link.inertia_kg_m2 *= inertia_scale;
        let buoy = world.bodies.insert(
            RigidBodyBuilder::dynamic()
                .pose(pose_of(&world_of("buoy")))
                .additional_mass_properties(mass_props(&buoy_link))
                .can_sleep(false)
                .build(),
        );
        let axis = v(&(shaft_j.parent_from_joint.rotation * shaft_j.axis.into_inner()));
        let prism = PrismaticJointBuilder::new(axis)
            .local_anchor1(v(&shaft_j.parent_from_joint.translation.vector))
            .local_anchor2(Vector::ZERO);
        world.impulse_joints.insert(frame, buoy, prism, true);

        // Gears. The output shaft carries the flywheel and brake rotor (fixed joints).
        let mut gears = [ground; 5];
        let mut inertia = [0.0; NQ];
        inertia[L] = buoy_body_mass;
        let mut fixed_offsets = [Isometry3::identity(); 2];
        for (k, (ln, jn)) in GEAR_LINKS.iter().zip(GEAR_JOINTS).enumerate() {
            let mut l = link(&mechanism, ln)?;
            let j = joint(&mechanism, jn)?;
            if *ln == "output_shaft" {
                // Merge the fixed children into one body.
                let mut total_m = l.mass_kg;
                let mut mom = l.com_m * l.mass_kg;
                let mut parts = vec![(l.mass_kg, l.com_m, l.inertia_kg_m2)];
                for (i, (child, cj)) in [
                    ("flywheel", "flywheel_joint"),
                    ("brake_rotor", "brake_joint"),
                ]
                .iter()
                .enumerate()
                {
                    let c = link(&mechanism, child)?;
                    let fj = joint(&mechanism, cj)?;
                    fixed_offsets[i] = fj.parent_from_joint;
                    let com = fj.parent_from_joint * nalgebra::Point3::from(c.com_m);
                    let rot = fj.parent_from_joint.rotation.to_rotation_matrix();
                    let ic = rot.matrix() * c.inertia_kg_m2 * rot.matrix().transpose();
                    total_m += c.mass_kg;
                    mom += com.coords * c.mass_kg;
                    parts.push((c.mass_kg, com.coords, ic));
                }
                let com = mom / total_m;
                let mut itot = nalgebra::Matrix3::zeros();
                for (m, c, i) in parts {
                    let d = c - com;
                    itot += i + m * (nalgebra::Matrix3::identity() * d.dot(&d) - d * d.transpose());
                }
                l.mass_kg = total_m;
                l.com_m = com;
                l.inertia_kg_m2 = itot;
            }
            let axis_local = j.parent_from_joint.rotation * j.axis.into_inner();
            // Inertia about the joint axis (through the anchor).
            let d = l.com_m - l.com_m.dot(&j.axis) * j.axis.into_inner();
            inertia[k + 1] = (j.axis.transpose() * l.inertia_kg_m2 * j.axis.into_inner())[(0, 0)]
                + l.mass_kg * d.norm_squared();
            let body = world.bodies.insert(
                RigidBodyBuilder::dynamic()
                    .pose(pose_of(&world_of(ln)))
                    .additional_mass_properties(mass_props(&l))
                    .can_sleep(false)
                    .build(),
            );
            // The joint axis: in the frame's coordinates, and the URDF axis in the body's.
            let rev = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                .local_axis1(v(&axis_local))
                .local_axis2(v(&j.axis.into_inner()))
                .local_anchor1(v(&j.parent_from_joint.translation.vector))
                .local_anchor2(Vector::ZERO);
            world.impulse_joints.insert(frame, body, rev, true);
            gears[k] = body;
        }
        // The output joint turns about −y: its coordinate θ is the angle about that axis.
        let weights = {
            let mut w = vec![(frame, frame_link.mass_kg)];
            for (k, ln) in GEAR_LINKS.iter().enumerate() {
                let m = mechanism.link(ln).map(|l| l.mass_kg).unwrap_or(0.0);
                w.push((gears[k], m));
            }
            w
        };
        let half = 0.5 * params.backlash_m;
        let couplings = [
            // δ = l − r_p φ_up
            Coupling {
                terms: [(L, 1.0), (PU, -r_p)],
                stiffness: params.rack_stiffness_n_m,
                damping: params.rack_damping_n_s_m,
                half_gap: half,
                one_way: false,
                rest: 0.0,
            },
            // δ = l + r_p φ_down
            Coupling {
                terms: [(L, 1.0), (PD, r_p)],
                stiffness: params.rack_stiffness_n_m,
                damping: params.rack_damping_n_s_m,
                half_gap: half,
                one_way: false,
                rest: 0.0,
            },
            // Sprags: ψ = φ_pinion − φ_drive (drive gear turns +y when driven).
            Coupling {
                terms: [(PU, 1.0), (DU, -1.0)],
                stiffness: params.sprag_stiffness_n_m_rad,
                damping: params.sprag_damping_n_m_s_rad,
                half_gap: 0.0,
                one_way: true,
                rest: 0.0,
            },
            Coupling {
                terms: [(PD, 1.0), (DD, -1.0)],
                stiffness: params.sprag_stiffness_n_m_rad,
                damping: params.sprag_damping_n_m_s_rad,
                half_gap: 0.0,
                one_way: true,
                rest: 0.0,
            },
            // Gear meshes: δ = R_d φ_drive − R_n θ.
            Coupling {
                terms: [(DU, r_d), (TH, -r_n)],
                stiffness: params.gear_stiffness_n_m,
                damping: params.gear_damping_n_s_m,
                half_gap: half,
                one_way: false,
                rest: 0.0,
            },
            Coupling {
                terms: [(DD, r_d), (TH, -r_n)],
                stiffness: params.gear_stiffness_n_m,
                damping: params.gear_damping_n_s_m,
                half_gap: half,
                one_way: false,
                rest: 0.0,
            },
        ];
        let r_sphere = shaft_j.parent_from_joint.translation.vector.z;
        let frame_pivot_z_m = tilt_j.parent_from_joint.translation.vector.z;
        let memory = memories(&hydro, params.dt_s);
        let rotations_prev = [UnitQuaternion::identity(); 5];
        let mut model = Self {
            world,
            frame,
            buoy,
            gears,
            tilt_joint,
            hydro,
            brmc,
            params,
            tilt,
            memory,
            mass_kg,
            sphere_rest_z_m: frame_pivot_z_m + r_sphere,
            couplings,
            q: [0.0; NQ],
            inertia,
            rotations_prev,
            t_s: 0.0,
            energies: Energies::default(),
            last: MechanismState {
                tilt_rad: beta0,
                ..Default::default()
            },
            impacts: 0,
            open: [false; 4],
            weights,
            frame_pivot_z_m,
            history: VecDeque::new(),
            mechanism,
            fixed_offsets,
        };
        // A step of zero length makes Rapier compute the bodies' mass properties and
        // world centres of mass before anything reads them.
        model.world.integration_parameters.dt = 0.0;
        model.world.step();
        model.world.integration_parameters.dt = model.params.dt_s;
        model.rotations_prev = model.relative_rotations();
        Ok(model)
    }

    fn relative_rotations(&self) -> [UnitQuaternion<f64>; 5] {
        let f = iso_of(self.world.bodies[self.frame].position());
        let mut out = [UnitQuaternion::identity(); 5];
        for (k, h) in self.gears.iter().enumerate() {
            let b = iso_of(self.world.bodies[*h].position());
            out[k] = f.rotation.inverse() * b.rotation;
        }
        out
    }

    /// Sets the buoy's initial displacement and velocity along the shaft.
    pub fn set_initial(&mut self, position_m: f64, velocity_m_s: f64) {
        let f = iso_of(self.world.bodies[self.frame].position());
        let e = f.rotation * Vector3::z();
        if let Some(b) = self.world.bodies.get_mut(self.buoy) {
            let p = n3(b.translation()) + e * position_m;
            let rot = *b.rotation();
            b.set_position(Pose::from_parts(v(&p), rot), true);
            b.set_linvel(v(&(e * velocity_m_s)), true);
        }
        let r_p = self.brmc.pinion_radius_m;
        // Pinions follow the rack kinematically at the start.
        for (k, sign) in [(0usize, 1.0), (1, -1.0)] {
            let phi = sign * position_m / r_p;
            let w = sign * velocity_m_s / r_p;
            let fpose = iso_of(self.world.bodies[self.frame].position());
            if let Some(b) = self.world.bodies.get_mut(self.gears[k]) {
                let cur = iso_of(b.position());
                let rot = fpose.rotation * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), phi);
                let p = Isometry3::from_parts(cur.translation, rot);
                b.set_position(pose_of(&p), true);
                b.set_angvel(v(&(fpose.rotation * Vector3::y() * w)), true);
            }
            self.q[k + 1] = phi;
        }
        self.q[L] = position_m;
        self.rotations_prev = self.relative_rotations();
        // The clutches start free: their springs rest at the initial relative angles.
        let q = self.q;
        for c in self.couplings.iter_mut().filter(|c| c.one_way) {
            c.rest = c.terms[0].1 * q[c.terms[0].0] + c.terms[1].1 * q[c.terms[1].0];
        }
    }

    /// Joint coordinates and their rates from the bodies (angles unwrapped).
    fn coordinates(&mut self) -> ([f64; NQ], [f64; NQ]) {
        let fb = &self.world.bodies[self.frame];
        let f = iso_of(fb.position());
        let fw = n3(fb.angvel());
        let fv = n3(fb.linvel());
        let fc = n3(fb.center_of_mass());
        let e = f.rotation * Vector3::z();
        let y = f.rotation * Vector3::y();
        let bb = &self.world.bodies[self.buoy];
        let p = n3(bb.translation());
        let local = f.inverse_transform_point(&nalgebra::Point3::from(p));
        let mut q = self.q;
        let mut u = [0.0; NQ];
        let rest = self.sphere_rest_z_m - self.frame_pivot_z_m;
        q[L] = local.z - rest;
        let frame_vel_at = fv + fw.cross(&(p - fc));
        u[L] = (n3(bb.linvel()) - frame_vel_at).dot(&e);
        let rots = self.relative_rotations();
        for k in 0..5 {
            let delta = self.rotations_prev[k].inverse() * rots[k];
            // Angle of the incremental rotation about the body's axis (local y; the output
            // shaft's coordinate is about −y).
            let sa = delta.scaled_axis();
            let inc = sa.y;
            let sign = if k == 4 { -1.0 } else { 1.0 };
            q[k + 1] += sign * inc;
            let w = n3(self.world.bodies[self.gears[k]].angvel());
            u[k + 1] = sign * (w - fw).dot(&y);
        }
        self.rotations_prev = rots;
        self.q = q;
        (q, u)
    }

    /// The generalized explicit forces on each coordinate, and the world forces to apply.
    fn apply_explicit(&mut self, q: &[f64; NQ], u: &[f64; NQ]) -> ([f64; NQ], [f64; 6]) {
        let t = self.t_s;
        let fb = &self.world.bodies[self.frame];
        let f = iso_of(fb.position());
        let e = f.rotation * Vector3::z();
        let y = f.rotation * Vector3::y();
        let bb = &self.world.bodies[self.buoy];
        let p = n3(bb.translation());
        let vel = n3(bb.linvel());
        let heave = p.z - self.sphere_rest_z_m;
        let vel2 = [vel.x, vel.z];
        let exc = self.hydro.excitation_n(t);
        let rad = match &self.memory {
            Some(m) => [-m[0].output(vel2[0]), -m[1].output(vel2[1])],
            None => self.hydro.radiation_n(&[], vel2),
        };
        let drag = self.hydro.drag_n(vel2);
        let hs = self.hydro.buoyancy_net_n(heave);
        // Shaft friction, regularised below friction_speed_m_s.
        let ul = u[L];
        let friction = self.shaft_friction_n(ul);
        // Brake on the output shaft.
        let w = u[TH];
        let brake = self.brake_torque_n_m(w);
        let f_hydro = Vector3::new(
            exc[SURGE] + rad[SURGE] + drag[SURGE],
            0.0,
            exc[HEAVE] + rad[HEAVE] + drag[HEAVE] + hs,
        );
        let f_fric = e * friction;
        // Apply.
        for h in std::iter::once(self.buoy)
            .chain(std::iter::once(self.frame))
            .chain(self.gears)
        {
            if let Some(b) = self.world.bodies.get_mut(h) {
                b.reset_forces(true);
                b.reset_torques(true);
            }
        }
        let p_contact = p;
        if let Some(b) = self.world.bodies.get_mut(self.buoy) {
            b.add_force(v(&(f_hydro + f_fric)), true);
        }
        if let Some(b) = self.world.bodies.get_mut(self.frame) {
            // Friction and brake react on the frame.
            b.add_force_at_point(v(&(-f_fric)), v(&p_contact), true);
            b.add_torque(v(&(-y * brake)), true);
        }
        if let Some(b) = self.world.bodies.get_mut(self.gears[4]) {
            // θ is about −y: a resisting brake torque is +y·brake.
            b.add_torque(v(&(y * brake)), true);
        }
        for (h, m) in &self.weights {
            if let Some(b) = self.world.bodies.get_mut(*h) {
                b.add_force(
                    Vector::new(0.0, 0.0, -m * self.hydro.config().gravity_m_s2),
                    true,
                );
            }
        }
        let mut gen = [0.0; NQ];
        gen[L] = (f_hydro + f_fric).dot(&e);
        gen[TH] = -brake;
        let _ = q;
        // Powers at the start of the step (for the energy integrals, midpoint later).
        let powers = [
            (exc[SURGE] * vel.x + exc[HEAVE] * vel.z),
            brake * w,
            -friction * ul,
            -(rad[SURGE] * vel.x + rad[HEAVE] * vel.z),
            -(drag[SURGE] * vel.x + drag[HEAVE] * vel.z),
            self.brmc.brake.load_coefficient_n_m_s_rad * w * w,
        ];
        (gen, powers)
    }

    /// Solves the couplings implicitly and applies their impulses. Returns the impulses.
    fn solve_couplings(&mut self, q: &[f64; NQ], u_star: &[f64; NQ]) -> [f64; 6] {
        let h = self.params.dt_s;
        // Sprag ratchets: the rest angle follows a slipping clutch.
        for c in self.couplings.iter_mut().filter(|c| c.one_way) {
            let psi = c.terms[0].1 * q[c.terms[0].0] + c.terms[1].1 * q[c.terms[1].0];
            if psi < c.rest {
                c.rest = psi;
            }
        }
        let mut lambda = [0.0; 6];
        let mut du = [0.0; NQ];
        for _ in 0..12 {
            let mut change = 0.0f64;
            for (i, c) in self.couplings.iter().enumerate() {
                let delta =
                    c.terms[0].1 * q[c.terms[0].0] + c.terms[1].1 * q[c.terms[1].0] - c.rest;
                let ju = c.terms[0].1 * (u_star[c.terms[0].0] + du[c.terms[0].0])
                    + c.terms[1].1 * (u_star[c.terms[1].0] + du[c.terms[1].0]);
                let w = c.terms[0].1.powi(2) / self.inertia[c.terms[0].0]
                    + c.terms[1].1.powi(2) / self.inertia[c.terms[1].0];
                // Velocity without this coupling's own current impulse.
                let ju0 = ju - w * lambda[i];
                let k = c.stiffness;
                let cd = c.damping;
                // Try each side of the dead zone.
                let solve = |offset: f64| -> f64 {
                    -h * (k * (delta - offset) + (0.5 * k * h + cd) * ju0)
                        / (1.0 + h * (0.5 * k * h + cd) * w)
                };
                let mut new = 0.0;
                // Compression beyond +gap (pushes δ back: λ < 0).
                let lp = solve(c.half_gap);
                let end_p = delta + h * (ju0 + w * lp);
                if 0.5 * (delta + end_p) > c.half_gap && lp < 0.0 {
                    new = lp;
                } else if !c.one_way {
                    let ln = solve(-c.half_gap);
                    let end_n = delta + h * (ju0 + w * ln);
                    if 0.5 * (delta + end_n) < -c.half_gap && ln > 0.0 {
                        new = ln;
                    }
                }
                let d = new - lambda[i];
                if d != 0.0 {
                    du[c.terms[0].0] += c.terms[0].1 * d / self.inertia[c.terms[0].0];
                    du[c.terms[1].0] += c.terms[1].1 * d / self.inertia[c.terms[1].0];
                    lambda[i] = new;
                    change = change.max(d.abs());
                }
            }
            if change < 1e-12 {
                break;
            }
        }
        // Apply the generalized impulses to the bodies: each coordinate's impulse
        // Σ λ_c J_cj acts along that coordinate's axis, with the linear reaction of the
        // rack–pinion contact on the pinion body (its bearing passes it to the frame).
        let mut gen = [0.0; NQ];
        for (i, c) in self.couplings.iter().enumerate() {
            for (j, a) in c.terms {
                gen[j] += a * lambda[i];
            }
        }
        let f = iso_of(self.world.bodies[self.frame].position());
        let e = f.rotation * Vector3::z();
        let y = f.rotation * Vector3::y();
        if let Some(b) = self.world.bodies.get_mut(self.buoy) {
            b.apply_impulse(v(&(e * gen[L])), true);
        }
        let rack_linear = [-(lambda[0]), -(lambda[1])];
        for k in 0..5 {
            let sign = if k == 4 { -1.0 } else { 1.0 };
            if let Some(b) = self.world.bodies.get_mut(self.gears[k]) {
                b.apply_torque_impulse(v(&(y * (sign * gen[k + 1]))), true);
                if k < 2 {
                    b.apply_impulse(v(&(e * rack_linear[k])), true);
                }
            }
        }
        lambda
    }

    /// Advances one step of `params.dt_s`.
    pub fn step(&mut self) -> Result<()> {
        let h = self.params.dt_s;
        let (q, u) = self.coordinates();
        let (gen_f, p0) = self.apply_explicit(&q, &u);
        let mut u_star = u;
        for j in 0..NQ {
            u_star[j] += h * gen_f[j] / self.inertia[j];
        }
        let lambda = self.solve_couplings(&q, &u_star);
        // Tilt servo target.
        let target = self.tilt.at(self.t_s + h);
        if let Some(j) = self
            .tilt_joint
            .and_then(|h| self.world.impulse_joints.get_mut(h, true))
        {
            let (ks, cs) = self.params.tilt_servo;
            j.data.set_motor_position(JointAxis::AngX, target, ks, cs);
        }
        let vel_before = n3(self.world.bodies[self.buoy].linvel());
        self.world.step();
        self.t_s += h;
        // Radiation memory with the mean velocity of the step.
        let vel_after = n3(self.world.bodies[self.buoy].linvel());
        if let Some(m) = &mut self.memory {
            let vm = 0.5 * (vel_before + vel_after);
            m[0].advance(vm.x);
            m[1].advance(vm.z);
        }
        // Energy integrals: trapezoid on the powers, using the end-of-step state.
        let (q1, u1) = self.peek_coordinates();
        let p1 = self.powers_now(&u1);
        let en = &mut self.energies;
        en.excitation_j += 0.5 * h * (p0[0] + p1[0]);
        en.brake_j += 0.5 * h * (p0[1] + p1[1]);
        en.friction_j += 0.5 * h * (p0[2] + p1[2]);
        en.radiated_j += 0.5 * h * (p0[3] + p1[3]);
        en.drag_j += 0.5 * h * (p0[4] + p1[4]);
        en.load_j += 0.5 * h * (p0[5] + p1[5]);
        // Coupling damping: c·(J u)² over the step.
        for (i, c) in self.couplings.iter().enumerate() {
            if lambda[i] != 0.0 {
                let ju = c.terms[0].1 * u1[c.terms[0].0] + c.terms[1].1 * u1[c.terms[1].0];
                let k = c.stiffness;
                let _ = k;
                en.coupling_damping_j += h * c.damping * ju * ju;
            }
        }
        // Actuator: motor impulse × frame angular velocity.
        let motor_impulse = self
            .tilt_joint
            .and_then(|h| self.world.impulse_joints.get(h))
            .map(|j| j.data.motors[3].impulse)
            .unwrap_or(0.0);
        let fw = n3(self.world.bodies[self.frame].angvel());
        let fr = iso_of(self.world.bodies[self.frame].position());
        let wy = fw.dot(&(fr.rotation * Vector3::y()));
        en.actuator_j += motor_impulse * wy;
        // State of the mechanism.
        let mut st = MechanismState {
            tilt_rad: self.tilt_angle(),
            actuator_torque_n_m: motor_impulse / h,
            ..Default::default()
        };
        for (i, c) in self.couplings.iter().enumerate() {
            let delta = c.terms[0].1 * q1[c.terms[0].0] + c.terms[1].1 * q1[c.terms[1].0] - c.rest;
            let force = -lambda[i] / h;
            match i {
                0 | 1 => {
                    st.mesh_force_n[i] = force;
                    st.backlash_gap_m[i] = delta;
                    st.mesh_deflection_m[i] = if delta > c.half_gap {
                        delta - c.half_gap
                    } else if delta < -c.half_gap {
                        delta + c.half_gap
                    } else {
                        0.0
                    };
                }
                2 | 3 => st.clutch_torque_n_m[i - 2] = force,
                _ => {
                    st.mesh_force_n[i - 2] = force;
                    st.mesh_deflection_m[i - 2] = delta;
                }
            }
        }
        // An impact: a mesh closes after its teeth had separated by at least a tenth of
        // the backlash (with no backlash there are none: the teeth never part).
        for m in 0..4 {
            let c = &self.couplings[if m < 2 { m } else { m + 2 }];
            let delta = c.terms[0].1 * q1[c.terms[0].0] + c.terms[1].1 * q1[c.terms[1].0] - c.rest;
            let closed = st.mesh_force_n[m] != 0.0;
            if c.half_gap > 0.0 {
                if closed && self.open[m] {
                    self.impacts += 1;
                    self.open[m] = false;
                } else if !closed && delta.abs() < 0.9 * c.half_gap {
                    self.open[m] = true;
                }
            }
        }
        self.last = st;
        self.history.push_back(u1[L]);
        if self.history.len() > 4 {
            self.history.pop_front();
        }
        let bad = !q1.iter().chain(u1.iter()).all(|x| x.is_finite()) || q1[L].abs() > 10.0;
        if bad {
            return Err(MultibodyError::Unstable {
                time_s: self.t_s,
                what: format!("shaft displacement {} m", q1[L]),
            });
        }
        Ok(())
    }

    /// Coordinates without advancing the unwrapping state.
    fn peek_coordinates(&mut self) -> ([f64; NQ], [f64; NQ]) {
        let save_q = self.q;
        let save_r = self.rotations_prev;
        let out = self.coordinates();
        self.q = save_q;
        self.rotations_prev = save_r;
        out
    }

    fn powers_now(&self, u: &[f64; NQ]) -> [f64; 6] {
        let bb = &self.world.bodies[self.buoy];
        let vel = n3(bb.linvel());
        let vel2 = [vel.x, vel.z];
        let exc = self.hydro.excitation_n(self.t_s);
        let rad = match &self.memory {
            Some(m) => [-m[0].output(vel2[0]), -m[1].output(vel2[1])],
            None => self.hydro.radiation_n(&[], vel2),
        };
        let drag = self.hydro.drag_n(vel2);
        let ul = u[L];
        let friction = self.shaft_friction_n(ul);
        let w = u[TH];
        let brake = self.brake_torque_n_m(w);
        [
            exc[SURGE] * vel.x + exc[HEAVE] * vel.z,
            brake * w,
            -friction * ul,
            -(rad[SURGE] * vel.x + rad[HEAVE] * vel.z),
            -(drag[SURGE] * vel.x + drag[HEAVE] * vel.z),
            self.brmc.brake.load_coefficient_n_m_s_rad * w * w,
        ]
    }

    /// Shaft friction (3.17), a steep viscous law below `friction_speed_m_s` standing in
    /// for stiction.
    fn shaft_friction_n(&self, ul: f64) -> f64 {
        let fr = &self.brmc.friction;
        let eps = self.params.friction_speed_m_s;
        if ul.abs() >= eps {
            fr.sliding_force_n(ul)
        } else {
            -fr.breakaway_force_n * ul / eps - fr.viscous_coefficient_n_s_m * ul
        }
    }

    /// Brake torque (3.16) resisting the output speed, a steep viscous law below
    /// `brake_speed_rad_s`.
    fn brake_torque_n_m(&self, w: f64) -> f64 {
        let b = &self.brmc.brake;
        let eps = self.params.brake_speed_rad_s;
        if w >= eps {
            b.torque_n_m(w)
        } else if w <= -eps {
            -b.torque_n_m(-w)
        } else {
            b.breakaway_torque_n_m * w / eps + b.load_coefficient_n_m_s_rad * w
        }
    }

    /// Current frame tilt.
    pub fn tilt_angle(&self) -> f64 {
        let f = iso_of(self.world.bodies[self.frame].position());
        let z = f.rotation * Vector3::z();
        z.x.atan2(z.z)
    }

    /// Joint coordinates (l, pinion angles, drive gear angles, θ) and rates.
    pub fn joint_state(&mut self) -> ([f64; NQ], [f64; NQ]) {
        self.peek_coordinates()
    }

    /// Stored energy: kinetic energy of every body (the buoy with its added mass),
    /// hydrostatic potential, weights, and the couplings' springs.
    pub fn stored_energy_j(&mut self) -> f64 {
        let mut e = 0.0;
        for h in std::iter::once(self.buoy)
            .chain(std::iter::once(self.frame))
            .chain(self.gears)
        {
            let b = &self.world.bodies[h];
            let vlin = n3(b.linvel());
            let w = n3(b.angvel());
            let r = iso_of(b.position()).rotation.to_rotation_matrix();
            let ilocal = b
                .mass_properties()
                .local_mprops
                .reconstruct_inertia_matrix();
            let il = nalgebra::Matrix3::from_column_slice(&ilocal.to_cols_array());
            let iw = r.matrix() * il * r.matrix().transpose();
            e += 0.5 * b.mass() * vlin.norm_squared() + 0.5 * w.dot(&(iw * w));
        }
        let heave = n3(self.world.bodies[self.buoy].translation()).z - self.sphere_rest_z_m;
        e += self.hydro.potential_energy_j(heave);
        let g = self.hydro.config().gravity_m_s2;
        for (h, m) in &self.weights {
            e += m * g * n3(self.world.bodies[*h].center_of_mass()).z;
        }
        let (q, _) = self.peek_coordinates();
        for c in &self.couplings {
            let delta = c.terms[0].1 * q[c.terms[0].0] + c.terms[1].1 * q[c.terms[1].0] - c.rest;
            let x = if delta > c.half_gap {
                delta - c.half_gap
            } else if delta < -c.half_gap && !c.one_way {
                delta + c.half_gap
            } else {
                0.0
            };
            e += 0.5 * c.stiffness * x * x;
        }
        e
    }

    /// World poses of every link (flywheel and brake rotor from the output shaft).
    pub fn link_poses(&self) -> Vec<(String, Isometry3<f64>)> {
        let mut out = vec![
            (
                "tilt_frame".to_string(),
                iso_of(self.world.bodies[self.frame].position()),
            ),
            (
                "buoy".to_string(),
                iso_of(self.world.bodies[self.buoy].position()),
            ),
        ];
        for (k, n) in GEAR_LINKS.iter().enumerate() {
            out.push((
                n.to_string(),
                iso_of(self.world.bodies[self.gears[k]].position()),
            ));
        }
        let out_pose = iso_of(self.world.bodies[self.gears[4]].position());
        out.push(("flywheel".into(), out_pose * self.fixed_offsets[0]));
        out.push(("brake_rotor".into(), out_pose * self.fixed_offsets[1]));
        out
    }

    /// Buoy velocity in the world.
    pub fn buoy_velocity(&self) -> Vector3<f64> {
        n3(self.world.bodies[self.buoy].linvel())
    }

    /// Buoy position (sphere centre) relative to its rest point, in the world.
    pub fn buoy_displacement(&self) -> Vector3<f64> {
        let p = n3(self.world.bodies[self.buoy].translation());
        p - Vector3::new(0.0, 0.0, self.sphere_rest_z_m)
    }

    /// The force element.
    pub fn hydro(&self) -> &BuoyHydro {
        &self.hydro
    }

    /// The coupling parameters.
    pub fn params(&self) -> &CouplingParams {
        &self.params
    }

    /// Buoy mass.
    pub fn mass_kg(&self) -> f64 {
        self.mass_kg
    }

    /// Fills the force columns of a sample (along the shaft) from the current state.
    pub fn fill_forces(&mut self, s: &mut crate::run::Sample) {
        let (_, u) = self.peek_coordinates();
        let f = iso_of(self.world.bodies[self.frame].position());
        let e = f.rotation * Vector3::z();
        let bb = &self.world.bodies[self.buoy];
        let p = n3(bb.translation());
        let vel = n3(bb.linvel());
        let vel2 = [vel.x, vel.z];
        let exc = self.hydro.excitation_n(self.t_s);
        let rad = match &self.memory {
            Some(m) => [-m[0].output(vel2[0]), -m[1].output(vel2[1])],
            None => self.hydro.radiation_n(&[], vel2),
        };
        let drag = self.hydro.drag_n(vel2);
        let hs = self.hydro.buoyancy_net_n(p.z - self.sphere_rest_z_m);
        let along = |a: [f64; 2]| a[SURGE] * e.x + a[HEAVE] * e.z;
        s.excitation_force_n = along(exc);
        s.radiation_force_n = along(rad);
        s.drag_force_n = along(drag);
        s.hydrostatic_force_n = hs * e.z;
        let p_now = self.powers_now(&u);
        s.generated_power_w = p_now[1];
        let w = u[TH];
        s.brake_torque_n_m = if w.abs() > 1e-12 { p_now[1] / w } else { 0.0 };
        s.friction_force_n = if u[L].abs() > 1e-12 {
            -p_now[2] / u[L]
        } else {
            0.0
        };
        s.pto_force_n += s.friction_force_n;
    }
}
