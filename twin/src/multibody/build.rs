//! Building the multibody model: URDF links and joints as Rapier bodies and joints, the
//! output-side inertias made consistent with the lumped model's, the couplings, the
//! initial state; and the model of a prepared scenario ([`build`]).

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Pose, Vector};
use rapier3d_f64::prelude::{
    GenericJointBuilder, ImpulseJointHandle, JointAxesMask, LockedAxes, MassProperties,
    PhysicsWorld, PrismaticJointBuilder, RevoluteJointBuilder, RigidBodyBuilder, RigidBodyHandle,
};

use super::coupling;
use super::{
    iso_of, n3, pose_of, v, CouplingParams, MultibodyError, MultibodyModel, Result, TiltProfile,
    GEARS_MAX, GEAR_JOINTS, GEAR_LINKS, HC, HP, L, NQ,
};
use crate::energy::Ledger;
use crate::hydro::force::{BuoyHydro, HEAVE, SURGE};
use crate::mechanism::{
    default_urdf, Joint, Link, Mechanism, MechanismError, HFW_JOINTS, HFW_LINKS,
};
use crate::model::ModelError;
use crate::pto::{Brmc, HfwBranch, PtoModel};
use crate::setup::{self, Setup};
use crate::signals::MechanismState;

pub(super) fn mass_props(link: &Link) -> MassProperties {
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

fn link_of(m: &Mechanism, n: &str) -> Result<Link> {
    m.link(n).cloned().ok_or_else(|| {
        MultibodyError::Mechanism(MechanismError::Element {
            path: m.source.clone(),
            element: format!("link {n}"),
            message: "missing".into(),
        })
    })
}

fn joint_of(m: &Mechanism, n: &str) -> Result<Joint> {
    m.joint(n).cloned().ok_or_else(|| {
        MultibodyError::Mechanism(MechanismError::Element {
            path: m.source.clone(),
            element: format!("joint {n}"),
            message: "missing".into(),
        })
    })
}
/// An empty physics world on the coupling solve's clock, and its fixed ground body.
fn empty_world(params: &CouplingParams) -> (PhysicsWorld, RigidBodyHandle) {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::ZERO;
    world.integration_parameters.dt = params.dt_s;
    world.integration_parameters.num_solver_iterations = params.solver_iterations;
    // No contacts: the bodies collide with nothing, so continuous collision detection
    // has nothing to find.
    world.integration_parameters.max_ccd_substeps = 0;
    let ground = world.bodies.insert(RigidBodyBuilder::fixed().build());
    (world, ground)
}

/// The tilting frame (its link and tilt joint) at its pose: a fixed body under a
/// constant tilt, else a dynamic one driven by the position servo `servo` (stiffness,
/// damping) on the tilt joint, whose impulse is the actuator's effort.
fn insert_frame(
    world: &mut PhysicsWorld,
    ground: RigidBodyHandle,
    (frame_link, tilt_j): (&Link, &Joint),
    frame_world: &Isometry3<f64>,
    tilt: &TiltProfile,
    servo: (f64, f64),
) -> (RigidBodyHandle, Option<ImpulseJointHandle>) {
    let beta0 = tilt.at(0.0);
    let constant_tilt = tilt.fixed();
    let frame_builder = if constant_tilt {
        RigidBodyBuilder::fixed()
    } else {
        RigidBodyBuilder::dynamic()
    };
    let frame = world.bodies.insert(
        frame_builder
            .pose(pose_of(frame_world))
            .additional_mass_properties(mass_props(frame_link))
            .can_sleep(false)
            .build(),
    );
    let (ks, cs) = servo;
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
    (frame, tilt_joint)
}

/// The buoy body (its URDF link, scaled to `body_mass_kg` with its added mass) at its
/// pose, on the prismatic shaft joint to a frame that moves; on a fixed frame with no
/// joint (`None`) but its rotations and the world's translations across the shaft locked
/// ([`locked_shaft`]), the model applying only the loads along the shaft (the bushings'
/// reactions are then the loads across it, [`MultibodyModel::measured_reactions_n`]).
fn insert_buoy(
    world: &mut PhysicsWorld,
    (frame, frame_fixed): (RigidBodyHandle, bool),
    (buoy_urdf, shaft_j): (&Link, &Joint),
    (buoy_world, frame_world): (&Isometry3<f64>, &Isometry3<f64>),
    body_mass_kg: f64,
) -> (RigidBodyHandle, Option<ImpulseJointHandle>) {
    let mut buoy_link = buoy_urdf.clone();
    let inertia_scale = body_mass_kg / buoy_link.mass_kg;
    buoy_link.mass_kg = body_mass_kg;
    buoy_link.inertia_kg_m2 *= inertia_scale;
    let axis_frame = shaft_j.parent_from_joint.rotation * shaft_j.axis.into_inner();
    let locked = frame_fixed.then(|| locked_shaft(&(frame_world.rotation * axis_frame)));
    let mut builder = RigidBodyBuilder::dynamic().pose(pose_of(buoy_world));
    if let Some(axes) = locked {
        builder = builder.locked_axes(axes).gyroscopic_forces_enabled(false);
    }
    let buoy = world.bodies.insert(
        builder
            .additional_mass_properties(mass_props(&buoy_link))
            .can_sleep(false)
            .build(),
    );
    if locked.is_some() {
        return (buoy, None);
    }
    let prism = PrismaticJointBuilder::new(v(&axis_frame))
        .local_anchor1(v(&shaft_j.parent_from_joint.translation.vector))
        .local_anchor2(Vector::ZERO);
    let shaft_joint = world.impulse_joints.insert(frame, buoy, prism, true);
    (buoy, Some(shaft_joint))
}

/// The locked axes of a shaft along `axis_world` on a fixed frame: every rotation and the
/// translations along the world axes across it (within 1e-12; a level shaft keeps only
/// z, one tilted about y x and z, where the model applies the loads along the shaft
/// alone, so the velocity stays along it).
fn locked_shaft(axis_world: &Vector3<f64>) -> LockedAxes {
    const TRANSLATIONS: [LockedAxes; 3] = [
        LockedAxes::TRANSLATION_LOCKED_X,
        LockedAxes::TRANSLATION_LOCKED_Y,
        LockedAxes::TRANSLATION_LOCKED_Z,
    ];
    (0..3)
        .filter(|&k| axis_world[k].abs() <= LOCKED_AXIS_TOLERANCE)
        .fold(LockedAxes::ROTATION_LOCKED, |m, k| m | TRANSLATIONS[k])
}

/// Every translation and the rotations about the world axes but `free` (0, 1, 2: x, y, z).
fn locked_all_but_rotation(free: usize) -> LockedAxes {
    const ROTATIONS: [LockedAxes; 3] = [
        LockedAxes::ROTATION_LOCKED_X,
        LockedAxes::ROTATION_LOCKED_Y,
        LockedAxes::ROTATION_LOCKED_Z,
    ];
    (0..3)
        .filter(|&k| k != free)
        .fold(LockedAxes::TRANSLATION_LOCKED, |m, k| m | ROTATIONS[k])
}

/// The world axis (0, 1, 2) the unit vector `a` lies along, within 1e-12.
fn world_axis(a: &Vector3<f64>) -> Option<usize> {
    (0..3).find(|&k| (a[k].abs() - 1.0).abs() <= LOCKED_AXIS_TOLERANCE)
}

/// How far from a world axis (and from the centre of mass, m) a joint axis may be for
/// its body to ride locked axes.
const LOCKED_AXIS_TOLERANCE: f64 = 1e-12;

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
        hfw: Option<HfwBranch>,
    ) -> Result<Self> {
        if params.backlash_m.is_nan() || params.backlash_m < 0.0 {
            return Err(MultibodyError::Parameter(format!(
                "pto.backlash_m must be ≥ 0, found {} m",
                params.backlash_m
            )));
        }
        // The transmission's geometry is the URDF's; the laws' r_p and k_g must agree.
        mechanism.check_transmission(brmc.pinion_radius_m, brmc.gear_ratio)?;
        let hfw_radii = match &hfw {
            Some(h) => {
                mechanism.check_hfw(h.pinion_radius_m, h.gear_ratio)?;
                Some(mechanism.hfw_radii_m()?)
            }
            None => None,
        };
        let r_p = brmc.pinion_radius_m;
        let r_d = mechanism.drive_gear_radius_m()?;
        let r_n = mechanism.driven_gear_radius_m()?;
        let beta0 = tilt.at(0.0);
        let mu = brmc.losses.guide_friction_coefficient;
        let guide = match mechanism.guide_geometry() {
            Ok(geometry) => Some(crate::pto::Guide {
                geometry,
                friction_coefficient: mu,
            }),
            Err(_) if mu == 0.0 => None,
            Err(e) => return Err(e.into()),
        };
        let buoy_base_mass = adapt_inertias(&mut mechanism, &brmc, hfw.as_ref(), mass_kg)?;
        let buoy_body_mass = buoy_base_mass + added_mass_along_kg(&hydro, beta0);

        let fk = mechanism.forward_kinematics(|j| if j == "tilt" { beta0 } else { 0.0 });
        let world_of = |name: &str| {
            fk.iter()
                .find(|(n, ..)| n == name)
                .map(|(.., w)| *w)
                .unwrap_or_else(Isometry3::identity)
        };
        let (mut world, ground) = empty_world(&params);
        // Frame on the tilt joint.
        let frame_link = link_of(&mechanism, "tilt_frame")?;
        let tilt_j = joint_of(&mechanism, "tilt")?;
        let (frame, tilt_joint) = insert_frame(
            &mut world,
            ground,
            (&frame_link, &tilt_j),
            &world_of("tilt_frame"),
            &tilt,
            params.tilt_servo,
        );

        // Buoy on the shaft: on its prismatic joint, or on locked axes on a fixed frame.
        let buoy_urdf = link_of(&mechanism, "buoy")?;
        let shaft_j = joint_of(&mechanism, "shaft")?;
        let frame_fixed = world.bodies[frame].is_fixed();
        let (buoy, shaft_joint) = insert_buoy(
            &mut world,
            (frame, frame_fixed),
            (&buoy_urdf, &shaft_j),
            (&world_of("buoy"), &world_of("tilt_frame")),
            buoy_body_mass,
        );

        // Gears. The output shaft carries the flywheel and brake rotor (fixed joints).
        let turning: Vec<(&str, &str)> = GEAR_LINKS
            .iter()
            .copied()
            .zip(GEAR_JOINTS)
            .chain(
                hfw.iter()
                    .flat_map(|_| HFW_LINKS.iter().copied().zip(HFW_JOINTS)),
            )
            .collect();
        let placed = insert_gears(
            &mut world,
            (frame, frame_fixed),
            &mechanism,
            &world_of,
            &turning,
        )?;
        let gears = placed.bodies;
        // Coordinates of parts the mechanism does not have stay at rest with unit inertia.
        let mut inertia = [1.0; NQ];
        inertia[L] = buoy_body_mass;
        inertia[1..=placed.inertia.len()].copy_from_slice(&placed.inertia);
        // The output joint turns about −y: its coordinate θ is the angle about that axis.
        let weights = {
            let mut w = vec![(frame, frame_link.mass_kg)];
            for (k, (ln, _)) in turning.iter().enumerate() {
                let m = mechanism.link(ln).map(|l| l.mass_kg).unwrap_or(0.0);
                w.push((gears[k], m));
            }
            w
        };
        let mut couplings = coupling::mechanism_couplings(&params, &brmc.losses, r_p, r_d, r_n);
        if let Some(radii) = hfw_radii {
            [couplings[coupling::HFW_RACK], couplings[coupling::HFW_GEAR]] =
                coupling::hfw_couplings(&params, &brmc.losses, radii);
        }
        let r_sphere = shaft_j.parent_from_joint.translation.vector.z;
        let frame_pivot_z_m = tilt_j.parent_from_joint.translation.vector.z;
        let memory = hydro.discrete_radiation(params.dt_s);
        let sums = crate::hydro::sums::BuoyWaveSums::new(&hydro, params.dt_s);
        let rotations_prev = [UnitQuaternion::identity(); GEARS_MAX];
        let mut model = Self {
            world,
            frame,
            buoy,
            gears,
            tilt_joint,
            shaft_joint,
            hydro,
            brmc,
            params,
            tilt,
            memory,
            mass_kg,
            sphere_rest_z_m: frame_pivot_z_m + r_sphere,
            couplings,
            end_stop_contact: false,
            fk_clock: None,
            sums,
            q: [0.0; NQ],
            inertia,
            rotations_prev,
            t_s: 0.0,
            energies: Ledger::default(),
            last: MechanismState {
                tilt_rad: beta0,
                ..Default::default()
            },
            impacts: 0,
            open: [false; coupling::MESHES.len()],
            pricer: Default::default(),
            weights,
            frame_pivot_z_m,
            mechanism,
            fixed_offsets: placed.fixed_offsets,
            output_body: placed.output_body,
            hfw: hfw.zip(placed.chamber).map(|(h, (l, a))| (h, l, a)),
            steps: 0,
            counters: Default::default(),
            sprag_engaged: [false; 2],
            sprag_released_s: [f64::NEG_INFINITY; 2],
            stuck: false,
            net_shaft_force_n: 0.0,
            control_force_n: 0.0,
            end_state: ([0.0; NQ], [0.0; NQ]),
            coordinates_current: false,
            buoy_body: (buoy_urdf, buoy_base_mass),
            frictions: Default::default(),
            last_solution: Default::default(),
            friction_shares: Default::default(),
            side_load_n: 0.0,
            buoy_across: (0.0, 0.0),
            guide,
            bushing_n: [0.0; 2],
            explicit_bushing_n: [0.0; 2],
            explicit_side_n: 0.0,
        };
        // A step of zero length makes Rapier compute the bodies' mass properties and
        // world centres of mass before anything reads them.
        model.world.integration_parameters.dt = 0.0;
        model.world.step();
        model.world.integration_parameters.dt = model.params.dt_s;
        model.rotations_prev = model.relative_rotations();
        model.end_state = model.peek_coordinates();
        Ok(model)
    }

    pub(super) fn relative_rotations(&self) -> [UnitQuaternion<f64>; GEARS_MAX] {
        let f = iso_of(self.world.bodies[self.frame].position());
        let mut out = [UnitQuaternion::identity(); GEARS_MAX];
        for (k, h) in self.gears.iter().enumerate() {
            let b = iso_of(self.world.bodies[*h].position());
            out[k] = f.rotation.inverse() * b.rotation;
        }
        out
    }

    /// Sets the shaft's end-stops (`None`: an unlimited stroke).
    pub fn set_end_stops(&mut self, stops: Option<crate::pto::EndStops>) {
        self.couplings[coupling::END_STOP] = coupling::Coupling::end_stop(stops);
    }

    /// Sets the buoy's initial displacement and velocity along the shaft.
    pub fn set_initial(&mut self, position_m: f64, velocity_m_s: f64) {
        self.coordinates_current = false;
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
        // The HFW branch turns with the rack: its pinion as pinion_up, its chamber k_h
        // times faster about −y.
        if let Some((h, ..)) = self.hfw {
            let fpose = iso_of(self.world.bodies[self.frame].position());
            let phi = position_m / h.pinion_radius_m;
            let w = velocity_m_s / h.pinion_radius_m;
            for (k, angle, rate) in [
                (HP - 1, phi, w),
                (HC - 1, -h.gear_ratio * phi, -h.gear_ratio * w),
            ] {
                if let Some(b) = self.world.bodies.get_mut(self.gears[k]) {
                    let cur = iso_of(b.position());
                    let rot =
                        fpose.rotation * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), angle);
                    b.set_position(pose_of(&Isometry3::from_parts(cur.translation, rot)), true);
                    b.set_angvel(v(&(fpose.rotation * Vector3::y() * rate)), true);
                }
            }
            self.q[HP] = phi;
            self.q[HC] = h.gear_ratio * phi;
        }
        self.q[L] = position_m;
        self.rotations_prev = self.relative_rotations();
        // The clutches start free: their springs rest at the initial relative angles.
        let q = self.q;
        for c in self.couplings.iter_mut().filter(|c| c.one_way) {
            c.rest = c.terms[0].1 * q[c.terms[0].0] + c.terms[1].1 * q[c.terms[1].0];
        }
        self.end_state = self.peek_coordinates();
    }
}

/// The turning bodies [`insert_gears`] placed.
struct PlacedGears {
    bodies: Vec<RigidBodyHandle>,
    /// Their inertias about their axes.
    inertia: Vec<f64>,
    /// The flywheel's and brake rotor's offsets on the output shaft.
    fixed_offsets: [Isometry3<f64>; 2],
    /// The output shaft's merged link and its axis.
    output_body: (Link, Vector3<f64>),
    /// The HFW chamber's link and axis, when it is among them.
    chamber: Option<(Link, Vector3<f64>)>,
}

/// Inserts the turning links `names` (link, joint): pinions, drive gears, the output
/// shaft (merged with the flywheel and brake rotor it carries) and, with the HFW branch,
/// its pinion and chamber, on revolute joints to the frame.
///
/// On a fixed frame a link whose axis lies along a world axis and through its centre of
/// mass turns on locked axes instead ([`locked_revolute`]): its translations and its
/// rotations across the axis are removed from its dynamics, the revolute joint exactly,
/// with no constraint for the solver to assemble and solve each step.
fn insert_gears(
    world: &mut PhysicsWorld,
    (frame, frame_fixed): (RigidBodyHandle, bool),
    mechanism: &Mechanism,
    world_of: &dyn Fn(&str) -> Isometry3<f64>,
    names: &[(&str, &str)],
) -> Result<PlacedGears> {
    let mut placed = PlacedGears {
        bodies: Vec::with_capacity(names.len()),
        inertia: Vec::with_capacity(names.len()),
        fixed_offsets: [Isometry3::identity(); 2],
        output_body: (link_of(mechanism, "output_shaft")?, Vector3::y()),
        chamber: None,
    };
    for (ln, jn) in names {
        let mut l = link_of(mechanism, ln)?;
        let j = joint_of(mechanism, jn)?;
        if *ln == "output_shaft" {
            merge_fixed_children(mechanism, &mut l, &mut placed.fixed_offsets)?;
        }
        let axis_local = j.parent_from_joint.rotation * j.axis.into_inner();
        // Inertia about the joint axis (through the anchor).
        let d = l.com_m - l.com_m.dot(&j.axis) * j.axis.into_inner();
        placed.inertia.push(
            (j.axis.transpose() * l.inertia_kg_m2 * j.axis.into_inner())[(0, 0)]
                + l.mass_kg * d.norm_squared(),
        );
        let pose = world_of(ln);
        let locked = if frame_fixed {
            locked_revolute(&pose, &j.axis.into_inner(), &l.com_m)
        } else {
            None
        };
        let mut builder = RigidBodyBuilder::dynamic().pose(pose_of(&pose));
        if let Some(axes) = locked {
            l.inertia_kg_m2 = axial_principal(&l.inertia_kg_m2, &j.axis.into_inner());
            // The bearings carry the gyroscopic moment of a spin about a fixed axis; left
            // on, Rapier's explicit gyroscopic correction (in the principal frame, past
            // the locks) feeds roundoff into the locked rotations, where nothing damps it.
            builder = builder.locked_axes(axes).gyroscopic_forces_enabled(false);
        }
        let body = world.bodies.insert(
            builder
                .additional_mass_properties(mass_props(&l))
                .can_sleep(false)
                .build(),
        );
        if locked.is_none() {
            // The joint axis: in the frame's coordinates, and the URDF axis in the body's.
            let rev = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                .local_axis1(v(&axis_local))
                .local_axis2(v(&j.axis.into_inner()))
                .local_anchor1(v(&j.parent_from_joint.translation.vector))
                .local_anchor2(Vector::ZERO);
            world.impulse_joints.insert(frame, body, rev, true);
        }
        placed.bodies.push(body);
        if *ln == "output_shaft" {
            placed.output_body = (l, j.axis.into_inner());
        } else if *ln == HFW_LINKS[1] {
            placed.chamber = Some((l, j.axis.into_inner()));
        }
    }
    Ok(placed)
}

/// The locked axes that make a body at `pose` a revolute joint about `axis_local` (its
/// link's coordinates) on a fixed frame: every translation and the rotations about the
/// two world axes across it. `None` unless the axis lies along a world axis (within
/// 1e-12) and passes through the centre of mass `com_local` (within 1e-12 m): Rapier
/// locks world axes and turns a body about its centre of mass.
fn locked_revolute(
    pose: &Isometry3<f64>,
    axis_local: &Vector3<f64>,
    com_local: &Vector3<f64>,
) -> Option<LockedAxes> {
    let off_axis = com_local - com_local.dot(axis_local) * axis_local;
    if off_axis.norm() > LOCKED_AXIS_TOLERANCE {
        return None;
    }
    let free = world_axis(&(pose.rotation * axis_local))?;
    Some(locked_all_but_rotation(free))
}

/// The inertia `inertia` (about the centre of mass) without its products between `axis`
/// and the plane across it. A body on a revolute joint about `axis` turns with the
/// inertia about it alone, τ = I_aa·α; on locked axes Rapier uses (I⁻¹)_aa, which equals
/// 1/I_aa once those products are gone. The kinetic energy of a spin about `axis` is
/// unchanged.
fn axial_principal(
    inertia: &nalgebra::Matrix3<f64>,
    axis: &Vector3<f64>,
) -> nalgebra::Matrix3<f64> {
    let along = axis * axis.transpose();
    let across = nalgebra::Matrix3::identity() - along;
    across * inertia * across + along * inertia * along
}

/// Merges the output shaft's fixed children (flywheel, brake rotor) into its link `l`,
/// writing their offsets on the shaft.
fn merge_fixed_children(
    mechanism: &Mechanism,
    l: &mut Link,
    fixed_offsets: &mut [Isometry3<f64>; 2],
) -> Result<()> {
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
        let c = link_of(mechanism, child)?;
        let fj = joint_of(mechanism, cj)?;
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
    Ok(())
}

/// Makes the output-side inertia consistent with the lumped I_fl (the flywheel carries
/// what the output shaft, brake rotor and both drive gears, through k_g, do not) and
/// returns the buoy body's mass without added mass: the buoy's, less the pinions'
/// equivalent mass (they turn with the rack and are part of the lumped model's M_b).
///
/// With the HFW branch, the chamber link's inertia about its axis is the branch's I_hfw,
/// and its pinion (with its gear) is part of M_b as the PTO's pinions are.
fn adapt_inertias(
    mechanism: &mut Mechanism,
    brmc: &Brmc,
    hfw: Option<&HfwBranch>,
    mass_kg: f64,
) -> Result<f64> {
    let (r_p, k_g) = (brmc.pinion_radius_m, brmc.gear_ratio);
    let link_iyy =
        |m: &Mechanism, n: &str| m.link(n).map(|l| l.inertia_kg_m2[(1, 1)]).unwrap_or(0.0);
    let others = link_iyy(mechanism, "output_shaft")
        + link_iyy(mechanism, "brake_rotor")
        + 2.0 * link_iyy(mechanism, "drive_gear_up") / (k_g * k_g);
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
    let mut pinion_equiv = 2.0 * link_iyy(mechanism, "pinion_up") / (r_p * r_p);
    if let Some(h) = hfw {
        pinion_equiv += link_iyy(mechanism, HFW_LINKS[0]) / h.pinion_radius_m.powi(2);
        if let Some(c) = mechanism.link_mut(HFW_LINKS[1]) {
            let s = h.inertia_kg_m2 / c.inertia_kg_m2[(1, 1)];
            c.inertia_kg_m2 *= s;
        }
    }
    let buoy_body_mass = mass_kg - pinion_equiv;
    if buoy_body_mass <= 0.0 {
        return Err(MultibodyError::Parameter(format!(
            "buoy.mass_kg = {mass_kg} kg is less than the pinions' equivalent mass {pinion_equiv:.3} kg"
        )));
    }
    Ok(buoy_body_mass)
}

/// The added mass along a shaft tilted by `beta_rad`: A11 sin²β + A33 cos²β.
pub(super) fn added_mass_along_kg(hydro: &BuoyHydro, beta_rad: f64) -> f64 {
    let added = hydro.added_mass_kg();
    added[SURGE] * beta_rad.sin().powi(2) + added[HEAVE] * beta_rad.cos().powi(2)
}

impl From<MultibodyError> for ModelError {
    fn from(e: MultibodyError) -> Self {
        match e {
            MultibodyError::Mechanism(m) => ModelError::Mechanism(m.to_string()),
            MultibodyError::Parameter(p) => ModelError::Mechanism(p),
            MultibodyError::Unstable {
                time_s,
                what,
                dt_s,
                limit_s,
            } => ModelError::unstable(time_s, what, dt_s, limit_s),
        }
    }
}

/// The tilt profile of a scenario.
pub fn tilt_profile(scn: &crate::scenario::Scenario) -> TiltProfile {
    let f = &scn.frame;
    let profile = match f.tilt_final_deg {
        Some(end) => TiltProfile {
            start_rad: f.tilt_deg.to_radians(),
            end_rad: end.to_radians(),
            ramp_start_s: f.tilt_ramp_start_s,
            ramp_end_s: f.tilt_ramp_end_s,
            servo: false,
        },
        None => TiltProfile::constant(f.tilt_deg.to_radians()),
    };
    TiltProfile {
        servo: f.tilt_servo,
        ..profile
    }
}

/// The multibody model of a prepared scenario, with coupling parameters `params` (the
/// scenario's backlash replaces theirs).
pub fn build(
    setup: &Setup,
    params: CouplingParams,
) -> std::result::Result<MultibodyModel, ModelError> {
    let scn = &setup.scenario;
    let brmc =
        match setup::pto_model(scn) {
            PtoModel::Brmc(b) => b,
            PtoModel::None => return Err(ModelError::Mechanism(
                "pto.enabled = false: the multibody model is the mechanism; run the lumped model \
                 for a buoy without its power take-off"
                    .into(),
            )),
            PtoModel::LinearDamper { .. } => {
                return Err(ModelError::Mechanism(
                    "pto.linear_damping_n_s_m: the multibody model has the rack, clutches and \
                 flywheel, not an ideal damper; run the lumped model"
                        .into(),
                ))
            }
        };
    let path = scn.frame.urdf.clone().unwrap_or_else(default_urdf);
    let mech = Mechanism::load(&path).map_err(|e| ModelError::Mechanism(e.to_string()))?;
    build_with_mechanism(setup, params, mech, brmc)
}

/// The longest step with the HFW branch on the rack: its rack mesh carries the HFW's
/// reflected mass (112 kg empty, 1,136 kg full) against the buoy's, and at 5 ms its
/// damping books a negative loss (−0.25 J over the ch4-control-on regression run, against
/// +0.012 J at 2.5 ms and +0.065 J at 0.3125 ms, and 0.48 % off that run's generated
/// energy, against 0.27 % at 2.5 ms).
pub const HFW_MAX_DT_S: f64 = 0.0025;

/// The multibody model's step for `scn` with the coupling solve's own step `own_s`: that,
/// or the scenario's if smaller (the step a blow-up's error suggests is then one a user
/// can set), or the output interval if smaller still (the model has no output between
/// steps), and at most [`HFW_MAX_DT_S`] with the HFW branch.
pub fn step_s(scn: &crate::scenario::Scenario, own_s: f64) -> f64 {
    let dt_s = own_s
        .min(scn.simulation.dt_s)
        .min(scn.simulation.output_interval_s);
    if setup::hfw_branch(scn).is_some() {
        dt_s.min(HFW_MAX_DT_S)
    } else {
        dt_s
    }
}

/// The multibody model of a prepared scenario built from `mech` (as loaded, not yet
/// adapted to the scenario) instead of the scenario's URDF, with the transmission laws
/// `brmc` ([`setup::pto_model`]).
pub fn build_with_mechanism(
    setup: &Setup,
    params: CouplingParams,
    mut mech: Mechanism,
    brmc: Brmc,
) -> std::result::Result<MultibodyModel, ModelError> {
    let scn = &setup.scenario;
    mech.adapt(
        scn.buoy.mass_kg,
        scn.pto.flywheel_inertia_kg_m2,
        scn.buoy.radius_m,
        scn.draft_m()?,
        setup::hfw_branch(scn).is_some(),
    );
    let params = CouplingParams {
        backlash_m: scn.pto.backlash_m,
        dt_s: step_s(scn, params.dt_s),
        ..params
    };
    let mut model = MultibodyModel::new(
        mech,
        setup.hydro.clone(),
        brmc,
        scn.buoy.mass_kg,
        tilt_profile(scn),
        params,
        setup::hfw_branch(scn),
    )?;
    model.set_end_stops(Some(crate::pto::EndStops::of_buoy(&scn.buoy)));
    if setup.hydro.config().froude_krylov == crate::hydro::force::FroudeKrylovChoice::Mesh {
        model.fk_clock = crate::hydro::mesh::FkClock::new(scn.hydro.mesh_dt_s, params.dt_s);
    }
    model.set_initial(scn.buoy.initial_position_m, scn.buoy.initial_velocity_m_s);
    if scn.pto.initial_flywheel_speed_rad_s > 0.0 {
        model.set_output_speed(scn.pto.initial_flywheel_speed_rad_s);
    }
    Ok(model)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    fn tilted(beta_rad: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            nalgebra::Translation3::new(0.1, 0.2, 0.9),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), beta_rad),
        )
    }

    #[test]
    fn a_gear_about_the_tilt_axis_turns_on_locked_axes_at_any_tilt() {
        let axes = LockedAxes::TRANSLATION_LOCKED
            | LockedAxes::ROTATION_LOCKED_X
            | LockedAxes::ROTATION_LOCKED_Z;
        for beta in [0.0, 0.17, -0.5] {
            let pose = tilted(beta);
            // About ±y, its centre of mass anywhere along the axis.
            for axis in [Vector3::y(), -Vector3::y()] {
                let com = Vector3::new(0.0, -0.25, 0.0);
                assert_eq!(locked_revolute(&pose, &axis, &com), Some(axes));
            }
            // Off the axis, the body would turn about its centre of mass: a joint.
            let com = Vector3::new(1e-6, 0.0, 0.0);
            assert_eq!(locked_revolute(&pose, &Vector3::y(), &com), None);
        }
        // An axis across the tilt's turns away from the world's: a joint.
        let com = Vector3::zeros();
        assert_eq!(locked_revolute(&tilted(0.17), &Vector3::x(), &com), None);
        assert_eq!(
            locked_revolute(&tilted(0.0), &Vector3::x(), &com),
            Some(
                LockedAxes::TRANSLATION_LOCKED
                    | LockedAxes::ROTATION_LOCKED_Y
                    | LockedAxes::ROTATION_LOCKED_Z
            )
        );
    }

    #[test]
    fn the_shaft_keeps_the_translations_in_its_plane() {
        assert_eq!(
            locked_shaft(&Vector3::z()),
            LockedAxes::ROTATION_LOCKED
                | LockedAxes::TRANSLATION_LOCKED_X
                | LockedAxes::TRANSLATION_LOCKED_Y
        );
        let tilted_axis = tilted(0.17).rotation * Vector3::z();
        assert_eq!(
            locked_shaft(&tilted_axis),
            LockedAxes::ROTATION_LOCKED | LockedAxes::TRANSLATION_LOCKED_Y
        );
    }

    #[test]
    fn a_locked_link_s_inertia_keeps_its_axial_part_and_loses_the_products_across() {
        let i = nalgebra::Matrix3::new(
            0.004, 0.0003, 0.0001, //
            0.0003, 0.0175, -0.0002, //
            0.0001, -0.0002, 0.005,
        );
        let a = Vector3::y();
        let p = axial_principal(&i, &a);
        assert_eq!(p[(1, 1)], i[(1, 1)]);
        for k in [0, 2] {
            assert_eq!(p[(1, k)], 0.0);
            assert_eq!(p[(k, 1)], 0.0);
        }
        assert_eq!(p[(0, 2)], i[(0, 2)]);
        // (I⁻¹)_aa of the result is 1/I_aa: what a revolute joint about a turns with.
        let inv = p.try_inverse().unwrap();
        assert!((inv[(1, 1)] * i[(1, 1)] - 1.0).abs() < 1e-12);
    }
}
