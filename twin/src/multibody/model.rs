//! The multibody model's step: explicit force elements, implicit couplings, Rapier's
//! step, the energy integrals and the mechanism's state; and the [`Model`] contract.

use nalgebra::{Isometry3, Vector3};
use rapier3d_f64::math::Vector;
use rapier3d_f64::prelude::JointAxis;

use super::coupling::{self, END_STOP};
use super::pricing;
use super::{
    iso_of, n3, v, CoordinateFriction, CouplingParams, FrictionShares, MultibodyError,
    MultibodyModel, Result, Solution, TiltProfile, GEAR_LINKS, HC, HP, L, NQ, TH,
};
use crate::energy::Ledger;
use crate::hydro::force::{BuoyHydro, HEAVE, SURGE};
use crate::hydro::mesh::{HullPose, Wrench};
use crate::mechanism::HFW_LINKS;
use crate::model::{
    ActuatorSet, Actuators, Counters, Model, ModelChange, ModelError, ModelKind, StepReport,
};
use crate::signals::{MechanismState, Sample};

/// Tooth overlap beyond the backlash past which a gear mesh's teeth have passed through
/// each other rather than deflected: 5 mm, more than the whole tooth height of the rig's
/// gears (2.25 × a module of about 2 mm) and, at the default mesh stiffness of 5e6 N/m,
/// 25 kN — 150 times the largest mesh force of the study's cases, and five times that of
/// a buoy slammed into its end-stops by a breaking-limit wave.
pub const MESH_PENETRATION_LIMIT_M: f64 = 5e-3;

impl MultibodyModel {
    /// Changes the flywheel's inertia about the output axis to `inertia_kg_m2` (the
    /// output body's total, as `pto.flywheel_inertia_kg_m2`), keeping the output body's
    /// angular momentum about its axis relative to the frame: its speed scales by
    /// I_old / I_new, the clutches and meshes then carry the change to the rest of the
    /// mechanism. Returns the change of stored energy (the actuator's work).
    fn change_flywheel_inertia(&mut self, inertia_kg_m2: f64) -> f64 {
        self.coordinates_current = false;
        let e0 = self.stored_energy_j();
        let delta = inertia_kg_m2 - self.brmc.flywheel_inertia_kg_m2;
        let old_axial = self.inertia[TH];
        let new_axial = old_axial + delta;
        let (link, axis) = &mut self.output_body;
        link.inertia_kg_m2 += *axis * axis.transpose() * delta;
        let props = super::build::mass_props(link);
        self.set_axial_inertia(TH, props, new_axial);
        self.brmc.flywheel_inertia_kg_m2 = inertia_kg_m2;
        self.end_state = self.peek_coordinates();
        self.stored_energy_j() - e0
    }
}

impl MultibodyModel {
    /// Gives the turning body of coordinate `coord` the mass properties `props`, whose
    /// inertia about its axis is `new_axial`, at constant angular momentum about that
    /// axis relative to the frame (its spin scales by I_old / I_new).
    fn set_axial_inertia(
        &mut self,
        coord: usize,
        props: rapier3d_f64::prelude::MassProperties,
        new_axial: f64,
    ) {
        let old_axial = self.inertia[coord];
        let frame = &self.world.bodies[self.frame];
        let fw = n3(frame.angvel());
        let y = iso_of(frame.position()).rotation * Vector3::y();
        if let Some(b) = self.world.bodies.get_mut(self.gears[coord - 1]) {
            b.set_additional_mass_properties(props, true);
            b.recompute_mass_properties_from_colliders(&self.world.colliders);
            let w = n3(b.angvel());
            let spin = (w - fw).dot(&y);
            let w_new = w + y * (spin * old_axial / new_axial - spin);
            b.set_angvel(v(&w_new), true);
        }
        self.inertia[coord] = new_axial;
    }

    /// Changes the HFW chamber's inertia about its axis to `inertia_kg_m2`, keeping the
    /// chamber's angular momentum about its axis relative to the frame (its speed scales
    /// by I_old / I_new; its meshes then share the change with pinion and buoy). Returns
    /// the change of stored energy (the actuator's work).
    fn change_hfw_inertia(&mut self, inertia_kg_m2: f64) -> f64 {
        let Some((h, link, axis)) = self.hfw.as_mut() else {
            return 0.0;
        };
        self.coordinates_current = false;
        let delta = inertia_kg_m2 - h.inertia_kg_m2;
        h.inertia_kg_m2 = inertia_kg_m2;
        link.inertia_kg_m2 += *axis * axis.transpose() * delta;
        let props = super::build::mass_props(link);
        let e0 = self.stored_energy_j();
        let old_axial = self.inertia[HC];
        let new_axial = old_axial + delta;
        self.set_axial_inertia(HC, props, new_axial);
        self.end_state = self.peek_coordinates();
        self.stored_energy_j() - e0
    }
}

/// The sign of turning body k's coordinate about the frame's y: the output shaft and the
/// HFW chamber turn about −y.
fn about_y(k: usize) -> f64 {
    if k + 1 == TH || k + 1 == HC {
        -1.0
    } else {
        1.0
    }
}

/// The velocity-dependent forces of the force element on the buoy at one instant.
struct BuoyForces {
    /// The hull mesh's Froude–Krylov wrench (moment about the buoy's origin).
    froude_krylov: Wrench,
    excitation_n: [f64; 2],
    radiation_n: [f64; 2],
    drag_n: [f64; 2],
}

/// The buoy's velocity, angular velocity and its origin's velocity (world frame; the
/// origin is the Froude–Krylov moment's reference point).
#[derive(Debug, Clone, Copy)]
struct BuoyMotion {
    velocity: Vector3<f64>,
    angular_velocity: Vector3<f64>,
    origin_velocity: Vector3<f64>,
}

impl BuoyMotion {
    /// The mean of two instants' motions.
    fn mean(&self, other: &BuoyMotion) -> BuoyMotion {
        BuoyMotion {
            velocity: 0.5 * (self.velocity + other.velocity),
            angular_velocity: 0.5 * (self.angular_velocity + other.angular_velocity),
            origin_velocity: 0.5 * (self.origin_velocity + other.origin_velocity),
        }
    }
}

/// The explicit loads of one step (world frame) and the buoy's motion at its start:
/// what the step's energy integrals need.
pub(super) struct StepLoads {
    /// Their generalized force along the shaft, control included.
    along_n: f64,
    excitation_n: Vector3<f64>,
    froude_krylov: Wrench,
    radiation_n: Vector3<f64>,
    drag_n: Vector3<f64>,
    control_n: f64,
    start: BuoyMotion,
}

impl StepLoads {
    /// The power of the wave's excitation and Froude–Krylov loads at motion `m`.
    fn excitation_power_w(&self, m: &BuoyMotion) -> f64 {
        self.excitation_n.dot(&m.velocity)
            + self.froude_krylov.force_n.dot(&m.origin_velocity)
            + self.froude_krylov.moment_n_m.dot(&m.angular_velocity)
    }
}

impl MultibodyModel {
    /// Joint coordinates and their rates from the bodies (angles unwrapped).
    pub(super) fn coordinates(&mut self) -> ([f64; NQ], [f64; NQ]) {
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
        for k in 0..self.gears.len() {
            let delta = self.rotations_prev[k].inverse() * rots[k];
            // Angle of the incremental rotation about the body's axis (local y; the output
            // shaft's and the HFW chamber's coordinates are about −y).
            let sa = delta.scaled_axis();
            let inc = sa.y;
            let sign = about_y(k);
            q[k + 1] += sign * inc;
            let w = n3(self.world.bodies[self.gears[k]].angvel());
            u[k + 1] = sign * (w - fw).dot(&y);
        }
        self.rotations_prev = rots;
        self.q = q;
        (q, u)
    }

    /// Applies the explicit loads of the step (at its start: the position-dependent
    /// ones at the positions the step starts from, as the symplectic step wants) and
    /// returns them with the buoy's motion. Shaft friction, brake and bearings are
    /// implicit (the solve).
    pub(super) fn apply_explicit(&mut self) -> StepLoads {
        let t = self.t_s;
        let fb = &self.world.bodies[self.frame];
        let f = iso_of(fb.position());
        let e = f.rotation * Vector3::z();
        let x_f = f.rotation * Vector3::x();
        let p = n3(self.world.bodies[self.buoy].translation());
        let heave = p.z - self.sphere_rest_z_m;
        let BuoyForces {
            froude_krylov: fk,
            excitation_n: exc,
            radiation_n: rad,
            drag_n: drag,
        } = self.buoy_forces(t, n3(self.world.bodies[self.buoy].linvel()));
        let start = self.buoy_motion();
        let hs = if self.hydro.mesh.is_some() {
            self.hydro.hydrostatic_wrench(&self.hull_pose())
        } else {
            Wrench {
                force_n: Vector3::new(0.0, 0.0, self.hydro.buoyancy_net_n(heave)),
                moment_n_m: Vector3::zeros(),
            }
        };
        let f_hydro = Vector3::new(
            exc[SURGE] + rad[SURGE] + drag[SURGE],
            0.0,
            exc[HEAVE] + rad[HEAVE] + drag[HEAVE],
        ) + hs.force_n
            + fk.force_n;
        // Every hydrodynamic force acts at the buoy's origin, its sphere centre (through
        // which a sphere's pressure forces pass; the mesh's pressure moments about it are
        // added), the buoy's weight (which the net buoyancy carries) at its centre of
        // mass: moved there, the buoyancy and the rest make a moment the shaft joint takes.
        let pressure = hs + fk;
        let com = n3(self.world.bodies[self.buoy].center_of_mass());
        let weight = Vector3::new(0.0, 0.0, -self.mass_kg * self.hydro.config().gravity_m_s2);
        let torque = pressure.moment_n_m + (p - com).cross(&(f_hydro - weight));
        // Apply.
        for h in std::iter::once(self.buoy)
            .chain(std::iter::once(self.frame))
            .chain(self.gears.iter().copied())
        {
            if let Some(b) = self.world.bodies.get_mut(h) {
                b.reset_forces(true);
                b.reset_torques(true);
            }
        }
        let p_contact = p;
        self.buoy_across = (f_hydro.dot(&x_f), torque.dot(&(f.rotation * Vector3::y())));
        // On locked axes the shaft takes only the loads along itself: the bushings take
        // the rest (`buoy_across`), and the velocity stays along it.
        let locked = self.shaft_locked();
        if let Some(b) = self.world.bodies.get_mut(self.buoy) {
            if locked {
                b.add_force(v(&(e * f_hydro.dot(&e))), true);
            } else {
                b.add_force(v(&f_hydro), true);
                if torque != Vector3::zeros() {
                    b.add_torque(v(&torque), true);
                }
            }
        }
        let control = self.control_force_n;
        if control != 0.0 {
            // An actuator between frame and shaft: the reaction is on the frame.
            let f_ctrl = e * control;
            if let Some(b) = self.world.bodies.get_mut(self.buoy) {
                b.add_force(v(&f_ctrl), true);
            }
            if let Some(b) = self.world.bodies.get_mut(self.frame) {
                b.add_force_at_point(v(&(-f_ctrl)), v(&p_contact), true);
            }
        }
        for (h, m) in &self.weights {
            if let Some(b) = self.world.bodies.get_mut(*h) {
                b.add_force(
                    Vector::new(0.0, 0.0, -m * self.hydro.config().gravity_m_s2),
                    true,
                );
            }
        }
        let along_n = f_hydro.dot(&e) + control;
        self.net_shaft_force_n = along_n;
        self.explicit_side_n = f_hydro.dot(&x_f);
        if let Some(g) = &self.guide {
            // The first step's estimate of the bushings' reactions.
            let local = f.inverse_transform_point(&nalgebra::Point3::from(p));
            let l = local.z - (self.sphere_rest_z_m - self.frame_pivot_z_m);
            self.explicit_bushing_n = g.reactions_n(
                l,
                &crate::pto::AcrossLoads {
                    at_centre_n: (f_hydro - weight).dot(&x_f),
                    at_mass_n: weight.dot(&x_f),
                    at_pinions_n: 0.0,
                },
            );
        }
        let world = |a: [f64; 2]| Vector3::new(a[SURGE], 0.0, a[HEAVE]);
        StepLoads {
            along_n,
            excitation_n: world(exc),
            froude_krylov: fk,
            radiation_n: world(rad),
            drag_n: world(drag),
            control_n: control,
            start,
        }
    }

    /// The implicit frictions of a step of `h` from rates `u`, with the guide friction
    /// `guide` (μ_g·(|N₁| + |N₂|), or μ_g·|N| without bushings): the shaft's (3.17)
    /// plus it, and the output's brake (3.16)
    /// plus bearings. Each holds its coordinate up to its break-away and slides with the
    /// law at the step's end speed, linearised about its start speed (the law's limit at
    /// rest when it starts from rest).
    fn frictions(&mut self, u: &[f64; NQ], guide: f64, h: f64) -> [CoordinateFriction; 2] {
        let fr = &self.brmc.friction;
        let losses = &self.brmc.losses;
        let (law, law_slope) = if u[L] == 0.0 {
            (fr.breakaway_force_n, 0.0)
        } else {
            fr.sliding_magnitude_and_slope(u[L])
        };
        let b = &self.brmc.brake;
        let w = u[TH].abs();
        let (brake, brake_slope, bearing, bearing_slope) = if w == 0.0 {
            (
                b.breakaway_torque_n_m,
                0.0,
                losses.bearing_drag_torque_n_m,
                0.0,
            )
        } else {
            let (t, dt) = b.torque_and_slope(w);
            (
                t,
                dt,
                losses.bearing_torque_n_m(w),
                losses.bearing_viscous_n_m_s_rad,
            )
        };
        let share = |part: f64, total: f64| if total > 0.0 { part / total } else { 0.0 };
        self.friction_shares = FrictionShares {
            guide_sliding: share(guide, law + guide),
            guide_held: share(guide, fr.breakaway_force_n + guide),
            brake: share(brake, brake + bearing),
            load: share(b.load_coefficient_n_m_s_rad * w, brake + bearing),
        };
        [
            CoordinateFriction {
                coord: L,
                hold: h * (fr.breakaway_force_n + guide),
                slide: h * (law + guide),
                slope: h * law_slope,
                rate: u[L],
            },
            CoordinateFriction {
                coord: TH,
                hold: h * (b.breakaway_torque_n_m + losses.bearing_drag_torque_n_m),
                slide: h * (brake + bearing),
                slope: h * (brake_slope + bearing_slope),
                rate: u[TH],
            },
        ]
    }

    /// Applies the couplings' and frictions' impulses to the bodies: each coordinate's
    /// impulse acts along that coordinate's axis, with the linear reaction of the
    /// rack–pinion contact on the pinion body (its bearing passes it to the frame), the
    /// frictions' reactions on the frame, and (with guide friction) the racks' separating
    /// impulses across the shaft, reacting on the pinions.
    fn apply_coupling_impulses(&mut self, sol: &Solution) {
        let gen = coupling::generalized(&self.couplings, &self.frictions, sol);
        let f = iso_of(self.world.bodies[self.frame].position());
        let e = f.rotation * Vector3::z();
        let y = f.rotation * Vector3::y();
        let x_f = f.rotation * Vector3::x();
        let lambda = &sol.lambda;
        let losses = &self.brmc.losses;
        // pinion_up (+x of the rack) pushes it toward −x, pinion_down toward +x.
        let separating = if losses.guide_friction_coefficient > 0.0 || self.guide.is_some() {
            let t = losses.separating_ratio;
            [-t * lambda[0].abs(), t * lambda[1].abs()]
        } else {
            [0.0; 2]
        };
        let p_buoy = n3(self.world.bodies[self.buoy].translation());
        // The separating impulses act where the pinions meet the rack (on the shaft
        // axis at the pinions' height; at the centre of mass for a guide of unknown
        // geometry, which only needs their sum).
        let p_contact = self.guide.map(|g| {
            let rest = self.sphere_rest_z_m - self.frame_pivot_z_m;
            f * nalgebra::Point3::new(0.0, 0.0, rest + g.geometry.pinion_contact_m)
        });
        let sep = x_f * (separating[0] + separating[1]);
        if sep != Vector3::zeros() {
            let h = self.params.dt_s;
            let com = n3(self.world.bodies[self.buoy].center_of_mass());
            let arm = p_contact.map_or(Vector3::zeros(), |pc| pc.coords - com);
            self.buoy_across.0 += sep.dot(&x_f) / h;
            self.buoy_across.1 += arm.cross(&sep).dot(&y) / h;
        }
        let locked = self.shaft_locked();
        if let Some(b) = self.world.bodies.get_mut(self.buoy) {
            match p_contact {
                // On locked axes the bushings take the separating impulses.
                _ if locked => b.apply_impulse(v(&(e * gen[L])), true),
                Some(pc) if sep != Vector3::zeros() => {
                    b.apply_impulse(v(&(e * gen[L])), true);
                    b.apply_impulse_at_point(v(&sep), v(&pc.coords), true);
                }
                _ => b.apply_impulse(v(&(e * gen[L] + sep)), true),
            }
        }
        for k in 0..self.gears.len() {
            let sign = about_y(k);
            if let Some(b) = self.world.bodies.get_mut(self.gears[k]) {
                b.apply_torque_impulse(v(&(y * (sign * gen[k + 1]))), true);
                // The rack meshes' linear reaction on their pinions (the bearings pass it
                // to the frame).
                if k < 2 {
                    b.apply_impulse(v(&(-e * lambda[k] - x_f * separating[k])), true);
                } else if k + 1 == HP {
                    b.apply_impulse(v(&(-e * lambda[coupling::HFW_RACK])), true);
                }
            }
        }
        let (p_shaft, p_out) = (sol.friction[0], sol.friction[1]);
        // The end-stops sit on the frame: it takes their reaction where the buoy is.
        let p_shaft = p_shaft + sol.lambda[END_STOP];
        if p_shaft != 0.0 || p_out != 0.0 {
            if let Some(b) = self.world.bodies.get_mut(self.frame) {
                b.apply_impulse_at_point(v(&(-e * p_shaft)), v(&p_buoy), true);
                b.apply_torque_impulse(v(&(y * p_out)), true);
            }
        }
    }

    /// Whether the shaft rides locked axes (no prismatic joint: a fixed frame).
    fn shaft_locked(&self) -> bool {
        self.shaft_joint.is_none()
    }

    /// The shaft joint `j`'s reaction on the frame (at pose `fr`) over a step of `h`: its
    /// force along the frame's x and its torque about the frame's y.
    fn joint_reaction(
        j: &rapier3d_f64::prelude::ImpulseJoint,
        fr: &Isometry3<f64>,
        h: f64,
    ) -> (f64, f64) {
        let frame1 = fr * iso_of(&j.data.local_frame1);
        let x_f = fr.rotation * Vector3::x();
        let y_f = fr.rotation * Vector3::y();
        let r = frame1.rotation.to_rotation_matrix();
        let axes = r.matrix();
        let force = (0..3)
            .map(|i| j.impulses[i] * axes.column(i).dot(&x_f))
            .sum::<f64>()
            / h;
        // The angular rows' Jacobian is half the joint frame's axes (the derivative of
        // the relative rotation's quaternion).
        let torque = 0.5
            * (0..3)
                .map(|i| j.impulses[3 + i] * axes.column(i).dot(&y_f))
                .sum::<f64>()
            / h;
        (force, torque)
    }

    /// The guide friction's magnitude on the bushings' reactions `bushing_n`, or on the
    /// side load `side_n` for a guide without bushings.
    fn guide_friction_n(&self, side_n: f64, bushing_n: [f64; 2]) -> f64 {
        match &self.guide {
            Some(g) => g.friction_n(bushing_n),
            None => self.brmc.losses.guide_friction_n(side_n),
        }
    }

    /// The side load the shaft's linear bearings carried over the last step, from the
    /// prismatic joint's reaction (+ along the frame's x; the load on the bearings, as
    /// the lumped model's), and the two bushings' reactions on the shaft that make up
    /// the joint's force F across the shaft and its moment M about the sphere centre:
    /// N₁ + N₂ = F, (u₁ − l)·N₁ + (u₂ − l)·N₂ = M.
    fn measured_reactions_n(&self) -> (f64, [f64; 2]) {
        let h = self.params.dt_s;
        let fr = iso_of(self.world.bodies[self.frame].position());
        let (force, torque) = match self.shaft_joint {
            Some(handle) => match self.world.impulse_joints.get(handle) {
                Some(j) => Self::joint_reaction(j, &fr, h),
                None => return (0.0, [0.0; 2]),
            },
            // On locked axes the shaft moves only along itself: the bushings take every
            // load across it, and the frame their opposite, the loads themselves.
            None => self.buoy_across,
        };
        let Some(g) = &self.guide else {
            return (force, [0.0; 2]);
        };
        let p = nalgebra::Point3::from(n3(self.world.bodies[self.buoy].translation()));
        let l = fr.inverse_transform_point(&p).z - (self.sphere_rest_z_m - self.frame_pivot_z_m);
        let [u1, u2] = g.geometry.bushings_m.map(|u| u - l);
        // The impulses are the joint's on the frame: the bushings' on the shaft are their
        // opposite. The solver applies the linear rows at the buoy's centre of mass (the
        // torque rows carry the rest: T = (c − p)·F for a force through the sphere
        // centre p, to the last digit), so their moment about the sphere centre adds the
        // force's about it.
        let (f_shaft, t_shaft) = (-force, -torque);
        let com = n3(self.world.bodies[self.buoy].center_of_mass());
        let c = (com - p.coords).dot(&(fr.rotation * Vector3::z()));
        let moment = t_shaft + c * f_shaft;
        let n2 = (moment - u1 * f_shaft) / (u2 - u1);
        (force, [f_shaft - n2, n2])
    }

    /// Keeps the buoy body's added mass along the shaft that of the frame's current tilt,
    /// at constant momentum along the shaft; the change of stored energy is the tilt
    /// actuator's work.
    fn follow_added_mass(&mut self) {
        let beta = self.tilt_angle();
        let (link0, base) = &self.buoy_body;
        let m_new = base + super::build::added_mass_along_kg(&self.hydro, beta);
        let m_old = self.inertia[L];
        if m_new == m_old {
            return;
        }
        self.coordinates_current = false;
        let mut link = link0.clone();
        link.inertia_kg_m2 *= m_new / link0.mass_kg;
        link.mass_kg = m_new;
        let props = super::build::mass_props(&link);
        let e0 = self.stored_energy_j();
        let (_, u) = self.peek_coordinates();
        let e = iso_of(self.world.bodies[self.frame].position()).rotation * Vector3::z();
        if let Some(b) = self.world.bodies.get_mut(self.buoy) {
            b.set_additional_mass_properties(props, true);
            b.recompute_mass_properties_from_colliders(&self.world.colliders);
            let vel = n3(b.linvel()) + e * (u[L] * m_old / m_new - u[L]);
            b.set_linvel(v(&vel), true);
        }
        self.inertia[L] = m_new;
        self.end_state = self.peek_coordinates();
        self.energies.control_j += self.stored_energy_j() - e0;
    }

    /// Advances one step of `params.dt_s`; returns the events of the step.
    pub fn step(&mut self) -> Result<u64> {
        let h = self.params.dt_s;
        self.sums.settle(self.t_s);
        let impacts_before = self.impacts;
        if self.tilt_joint.is_some() {
            self.follow_added_mass();
        }
        if let Some(mut clock) = self.fk_clock {
            if clock.due(self.steps) {
                let w = self.hydro.froude_krylov_wrench(self.t_s, &self.hull_pose());
                clock.update(self.t_s, w);
                self.fk_clock = Some(clock);
            }
        }
        let (q, u) = if self.coordinates_current {
            (self.q, self.end_state.1)
        } else {
            self.coordinates()
        };
        let loads = self.apply_explicit();
        let mut u_star = u;
        u_star[L] += h * loads.along_n / self.inertia[L];
        // The side load: the joint's reaction over the last step (before the first step,
        // the explicit forces across the shaft).
        let (side_n, bushing_n) = if self.steps == 0 {
            (self.explicit_side_n, self.explicit_bushing_n)
        } else {
            (self.side_load_n, self.bushing_n)
        };
        let guide = self.guide_friction_n(side_n, bushing_n);
        self.frictions = self.frictions(&u, guide, h);
        let sol = coupling::solve(
            &mut self.couplings,
            &self.frictions,
            &self.inertia,
            &q,
            &u_star,
            h,
            (self.steps > 0).then_some(&self.last_solution),
        );
        self.apply_coupling_impulses(&sol);
        self.last_solution = sol;
        // Tilt servo target.
        let target = self.tilt.at(self.t_s + h);
        if let Some(j) = self
            .tilt_joint
            .and_then(|h| self.world.impulse_joints.get_mut(h, true))
        {
            let (ks, cs) = self.params.tilt_servo;
            j.data.set_motor_position(JointAxis::AngX, target, ks, cs);
        }
        self.world.step();
        self.t_s += h;
        (self.side_load_n, self.bushing_n) = self.measured_reactions_n();
        // Radiation memory: over the step the buoy moves with the velocity Rapier ends it
        // with (the positions advance by h × that velocity).
        let vel_after = n3(self.world.bodies[self.buoy].linvel());
        if let Some(m) = &mut self.memory {
            m[0].advance(vel_after.x);
            m[1].advance(vel_after.z);
        }
        // Energy integrals: every impulse of the step times the mean of the velocities
        // before and after it, ΔE_kin = ū·ΣP exactly.
        // The next step starts from these coordinates (`coordinates_current`).
        let (q1, u1) = self.coordinates();
        let mean = self.buoy_motion().mean(&loads.start);
        let en = &mut self.energies;
        en.excitation_j += h * loads.excitation_power_w(&mean);
        en.radiated_j -= h * loads.radiation_n.dot(&mean.velocity);
        en.drag_j -= h * loads.drag_n.dot(&mean.velocity);
        if loads.control_n != 0.0 {
            en.control_j += h * loads.control_n * 0.5 * (u[L] + u1[L]);
        }
        let damping = self.book_implicit_losses(&sol, &q, &u, &q1, &u1);
        // Actuator: motor impulse × frame angular velocity.
        let motor_impulse = self
            .tilt_joint
            .and_then(|h| self.world.impulse_joints.get(h))
            .map(|j| j.data.motors[3].impulse)
            .unwrap_or(0.0);
        self.energies.control_j += motor_impulse * self.frame_rate_rad_s();
        let st = self.end_of_step_state(&sol, &q1, motor_impulse, h);
        let closed = self.count_impacts(&q1);
        self.last = st;
        let bad = !q1.iter().chain(u1.iter()).all(|x| x.is_finite()) || q1[L].abs() > 10.0;
        if bad {
            return Err(MultibodyError::Unstable {
                time_s: self.t_s,
                what: format!("shaft displacement {} m", q1[L]),
                dt_s: h,
                limit_s: f64::INFINITY,
            });
        }
        if let Some((name, overlap_m, k)) = self.mesh_penetration(&q1) {
            return Err(MultibodyError::Unstable {
                time_s: self.t_s,
                what: format!(
                    "mesh penetration: the {name} teeth overlap by {:.1} mm, far beyond the \
                     mesh's backlash and compliance (limit {:.1} mm; at its stiffness \
                     {k:.3e} N/m that is {:.0} N): the coupling solve let the teeth pass \
                     through each other",
                    overlap_m * 1e3,
                    MESH_PENETRATION_LIMIT_M * 1e3,
                    k * overlap_m
                ),
                dt_s: h,
                limit_s: f64::INFINITY,
            });
        }
        let (events, engaged) = self.count_events(impacts_before);
        self.pricer.step(
            self.t_s,
            &pricing::Pricer::starts(closed, engaged),
            &damping,
        );
        self.end_state = (q1, u1);
        self.coordinates_current = true;
        self.steps += 1;
        // Keep the clock on the grid.
        self.t_s = self.steps as f64 * h;
        Ok(events)
    }

    /// The mechanism's state at the end of a step: the tilt and its actuator's torque,
    /// each coupling's force, backlash gap and deflection, from the coupling solve `sol`
    /// and the end coordinates `q1`.
    fn end_of_step_state(
        &self,
        sol: &coupling::Solution,
        q1: &[f64; NQ],
        motor_impulse: f64,
        h: f64,
    ) -> MechanismState {
        let mut st = MechanismState {
            tilt_rad: self.tilt_angle(),
            actuator_torque_n_m: motor_impulse / h,
            ..Default::default()
        };
        for (i, c) in self.couplings.iter().enumerate() {
            let delta = c.terms[0].1 * q1[c.terms[0].0] + c.terms[1].1 * q1[c.terms[1].0] - c.rest;
            let force = -sol.lambda[i] / h;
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
                2 | 3 => st.clutch_torque_n_m[i - 2] = force - self.last_solution.drag[i] / h,
                4 | 5 => {
                    st.mesh_force_n[i - 2] = force;
                    st.mesh_deflection_m[i - 2] = delta;
                }
                _ => {}
            }
        }
        st
    }

    /// Counts the mesh impacts of the step that ended at `q1`; returns which meshes
    /// closed ([`pricing::impact`]).
    fn count_impacts(&mut self, q1: &[f64; NQ]) -> [bool; coupling::MESHES.len()] {
        let mut closed = [false; coupling::MESHES.len()];
        for (m, &(i, _)) in coupling::MESHES.iter().enumerate() {
            let c = &self.couplings[i];
            if pricing::impact(c, self.last_solution.lambda[i], q1, &mut self.open[m]) {
                self.impacts += 1;
                closed[m] = true;
            }
        }
        closed
    }

    /// Books the implicit elements' work over the step. A coupling's impulse P changes
    /// its members' kinetic energy by P·Σ b_k·ū_k, ū the mean of the rates before
    /// (`u_star`, with the explicit forces) and after (`u1`) the step and b the
    /// coefficients it was applied with (J, with η on a receiving mesh member): of that
    /// work, P·Σ (J_k − b_k)·ū_k is the mesh's tooth friction, the drag impulse's part
    /// the clutch drag, and what the spring does not store (its energy at `q` and `q1`)
    /// the coupling's damping ([`pricing::step_losses`]). This stays consistent through
    /// impacts and gear rattle, where the rates change most inside a step (booking
    /// h·c·(J u1)² there lost a tenth of the energy in a rattling 2 mm backlash). Then
    /// the frictions (shaft and guide, brake with its load part, bearings) with the
    /// end-of-step rates. Returns each coupling's damping loss (the end-stops' is theirs).
    fn book_implicit_losses(
        &mut self,
        sol: &Solution,
        q: &[f64; NQ],
        u0: &[f64; NQ],
        q1: &[f64; NQ],
        u1: &[f64; NQ],
    ) -> [f64; coupling::COUPLINGS] {
        let en = &mut self.energies;
        let mut damping = [0.0; coupling::COUPLINGS];
        for (i, c) in self.couplings.iter().enumerate() {
            let lambda = sol.lambda[i];
            let l = pricing::step_losses(c, lambda, q, u0, q1, u1);
            if i == END_STOP {
                en.end_stop_j += l.damping_j;
            } else if lambda != 0.0 || c.spring_energy_j(q1) != c.spring_energy_j(q) {
                en.coupling_j += l.damping_j;
                damping[i] = l.damping_j;
                if l.tooth_j != 0.0 {
                    en.mesh_j += l.tooth_j;
                }
            }
            if sol.drag[i] != 0.0 {
                en.clutch_drag_j -= sol.drag[i] * l.applied_rate;
            }
        }
        let sh = self.friction_shares;
        let shaft = -sol.friction[0] * 0.5 * (u0[L] + u1[L]);
        if shaft != 0.0 {
            en.friction_j += shaft * (1.0 - sh.guide_sliding);
            en.guide_j += shaft * sh.guide_sliding;
        }
        let out = -sol.friction[1] * 0.5 * (u0[TH] + u1[TH]);
        if out != 0.0 {
            en.brake_j += out * sh.brake;
            en.load_j += out * sh.load;
            en.bearing_j += out * (1.0 - sh.brake);
        }
        damping
    }

    /// Clutch engagements and releases (a sprag that starts or stops carrying torque),
    /// mesh impacts and stiction onsets of the step just taken. The shaft counts as held
    /// when its friction's impulse stopped it within the holding force and the forces on
    /// it alone would not break it away.
    /// The worst gear mesh (rack–pinion or drive–driven gear) whose teeth overlap by
    /// more than [`MESH_PENETRATION_LIMIT_M`] beyond the backlash at coordinates `q`:
    /// its name, the overlap and the mesh stiffness.
    fn mesh_penetration(&self, q: &[f64; NQ]) -> Option<(&'static str, f64, f64)> {
        coupling::MESHES
            .iter()
            .map(|&(i, name)| {
                let c = &self.couplings[i];
                let overlap = c.deflection(q).abs() - c.half_gap;
                (name, overlap, c.stiffness)
            })
            .filter(|(_, overlap, k)| *k > 0.0 && *overlap > MESH_PENETRATION_LIMIT_M)
            .max_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// Returns the step's events and which sprags began to carry torque.
    fn count_events(&mut self, impacts_before: u64) -> (u64, [bool; 2]) {
        let mut events = self.impacts - impacts_before;
        self.counters.impacts = self.impacts;
        let mut began = [false; 2];
        for (k, engaged) in self.sprag_engaged.iter_mut().enumerate() {
            let now = self.last.clutch_torque_n_m[k] > 0.0;
            if now != *engaged {
                events += 1;
                if now {
                    self.counters.engagements += 1;
                    if self.t_s - self.sprag_released_s[k] >= crate::model::ENGAGEMENT_CHATTER_S {
                        self.counters.engagement_episodes += 1;
                    }
                    began[k] = true;
                } else {
                    self.sprag_released_s[k] = self.t_s;
                }
            }
            *engaged = now;
        }
        let contact = self.last_solution.lambda[END_STOP] != 0.0;
        if contact && !self.end_stop_contact {
            self.counters.end_stop_hits += 1;
            events += 1;
        }
        self.end_stop_contact = contact;
        let stuck = self.last_solution.sticks[0];
        if stuck && !self.stuck {
            self.counters.sticks += 1;
            events += 1;
        }
        self.stuck = stuck;
        self.counters.events += events;
        self.counters.steps += 1;
        (events, began)
    }

    /// Coordinates without advancing the unwrapping state.
    pub(super) fn peek_coordinates(&mut self) -> ([f64; NQ], [f64; NQ]) {
        if self.coordinates_current {
            return (self.q, self.end_state.1);
        }
        let save_q = self.q;
        let save_r = self.rotations_prev;
        let out = self.coordinates();
        self.q = save_q;
        self.rotations_prev = save_r;
        out
    }

    /// The buoy's velocity and the wave, radiation and drag forces on it at time `t_s`
    /// (surge, heave).
    fn buoy_forces(&self, t_s: f64, vel: Vector3<f64>) -> BuoyForces {
        let body = &self.world.bodies[self.buoy];
        let heave = body.translation().z - self.sphere_rest_z_m;
        let vel2 = [vel.x, vel.z];
        // The FK wrench's power is F·v_origin + M_origin·ω (a wrench about the origin).
        let froude_krylov = match (&self.fk_clock, &self.hydro.mesh) {
            (Some(c), _) => c.at(t_s),
            (None, Some(_)) => self.hydro.froude_krylov_wrench(t_s, &self.hull_pose()),
            (None, None) => Wrench::default(),
        };
        BuoyForces {
            froude_krylov,
            excitation_n: self.sums.excitation_n(&self.hydro, t_s),
            radiation_n: match &self.memory {
                Some(m) => [-m[0].output(vel2[0]), -m[1].output(vel2[1])],
                None => self.hydro.radiation_n(&[], vel2),
            },
            drag_n: self.hydro.drag_with_water_n(heave, vel2, |z_mid| {
                self.sums.water_velocity_m_s(&self.hydro, t_s, z_mid)
            }),
        }
    }

    /// The buoy's motion now.
    fn buoy_motion(&self) -> BuoyMotion {
        let body = &self.world.bodies[self.buoy];
        let velocity = n3(body.linvel());
        // The angular velocity of the buoy's origin frame (linvel is the centre of mass's:
        // the origin moves at v + ω × (p − c)).
        let angular_velocity = n3(body.angvel());
        let origin_velocity = velocity
            + angular_velocity.cross(&(n3(body.translation()) - n3(body.center_of_mass())));
        BuoyMotion {
            velocity,
            angular_velocity,
            origin_velocity,
        }
    }

    /// Sets the output shaft turning at `omega_rad_s` (θ̇) relative to the frame, with both
    /// drive gears following it through their meshes (their clutches then over-run a
    /// slower pinion).
    pub fn set_output_speed(&mut self, omega_rad_s: f64) {
        self.coordinates_current = false;
        let frame = &self.world.bodies[self.frame];
        let fw = n3(frame.angvel());
        let y = iso_of(frame.position()).rotation * Vector3::y();
        let k_g = self.brmc.gear_ratio;
        for (k, rate) in [
            (2usize, omega_rad_s / k_g),
            (3, omega_rad_s / k_g),
            (4, -omega_rad_s),
        ] {
            if let Some(b) = self.world.bodies.get_mut(self.gears[k]) {
                b.set_angvel(v(&(fw + y * rate)), true);
            }
        }
        self.end_state = self.peek_coordinates();
    }

    /// The frame's rate about its tilt axis (the frame's y).
    fn frame_rate_rad_s(&self) -> f64 {
        let frame = &self.world.bodies[self.frame];
        let fw = n3(frame.angvel());
        fw.dot(&(iso_of(frame.position()).rotation * Vector3::y()))
    }

    /// How many of Rapier's impulse joints the solver assembles each step: on a frame
    /// that moves (the tilt servo) the tilt joint, the shaft's prismatic joint and a
    /// revolute joint per turning link; on a fixed frame none, the links and the shaft
    /// on locked axes instead.
    pub fn solver_joints(&self) -> usize {
        self.world.impulse_joints.len()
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
            .chain(self.gears.iter().copied())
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
        e += if self.hydro.mesh.is_some() {
            self.hydro.potential_energy_at_j(&self.hull_pose())
        } else {
            self.hydro.potential_energy_j(heave)
        };
        let g = self.hydro.config().gravity_m_s2;
        for (h, m) in &self.weights {
            e += m * g * n3(self.world.bodies[*h].center_of_mass()).z;
        }
        let (q, _) = self.peek_coordinates();
        for c in &self.couplings {
            e += c.spring_energy_j(&q);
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
        let hfw_links = self.hfw.iter().flat_map(|_| HFW_LINKS);
        for (k, n) in GEAR_LINKS.iter().copied().chain(hfw_links).enumerate() {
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

    /// The hull's pose: the buoy's displacement from its rest point and its orientation.
    pub fn hull_pose(&self) -> HullPose {
        HullPose {
            displacement_m: self.buoy_displacement(),
            rotation: iso_of(self.world.bodies[self.buoy].position()).rotation,
        }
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
    pub fn fill_forces(&mut self, s: &mut Sample) {
        let (_, u) = self.peek_coordinates();
        let f = iso_of(self.world.bodies[self.frame].position());
        let e = f.rotation * Vector3::z();
        let p = n3(self.world.bodies[self.buoy].translation());
        let BuoyForces {
            froude_krylov: fk,
            excitation_n: exc,
            radiation_n: rad,
            drag_n: drag,
            ..
        } = self.buoy_forces(self.t_s, n3(self.world.bodies[self.buoy].linvel()));
        let along = |a: [f64; 2]| a[SURGE] * e.x + a[HEAVE] * e.z;
        s.excitation_force_n = along(exc) + fk.force_n.dot(&e);
        s.radiation_force_n = along(rad);
        s.drag_force_n = along(drag);
        s.hydrostatic_force_n = if self.hydro.mesh.is_some() {
            self.hydro
                .hydrostatic_wrench(&self.hull_pose())
                .force_n
                .dot(&e)
        } else {
            self.hydro.buoyancy_net_n(p.z - self.sphere_rest_z_m) * e.z
        };
        // The frictions: held, the last step's holding impulses; sliding, the laws at
        // the current rates.
        let h = self.params.dt_s;
        let sol = &self.last_solution;
        let sh = self.friction_shares;
        s.side_load_n = self.side_load_n;
        s.bushing_lower_n = self.bushing_n[0];
        s.bushing_upper_n = self.bushing_n[1];
        if sol.held[0] {
            let shaft_n = sol.friction[0] / h;
            s.friction_force_n = shaft_n * (1.0 - sh.guide_held);
            s.guide_friction_force_n = shaft_n * sh.guide_held;
        } else {
            s.friction_force_n = self.brmc.friction.sliding_force_n(u[L]);
            s.guide_friction_force_n = if u[L] == 0.0 {
                0.0
            } else {
                -u[L].signum() * self.guide_friction_n(self.side_load_n, self.bushing_n)
            };
        }
        let w = u[TH];
        s.brake_torque_n_m = if sol.held[1] {
            -sol.friction[1] / h * sh.brake
        } else {
            w.signum() * self.brmc.brake.torque_n_m(w.abs())
        };
        s.generated_power_w = s.brake_torque_n_m * w;
        s.pto_force_n += s.friction_force_n + s.guide_friction_force_n;
        s.end_stop_force_n = sol.lambda[END_STOP] / h;
    }
}

impl Model for MultibodyModel {
    fn kind(&self) -> ModelKind {
        ModelKind::Multibody
    }

    fn dt_s(&self) -> f64 {
        self.params.dt_s
    }

    fn time_s(&self) -> f64 {
        self.t_s
    }

    fn step(&mut self) -> std::result::Result<StepReport, ModelError> {
        let events = MultibodyModel::step(self)?;
        Ok(StepReport { events })
    }

    fn sample(&mut self) -> Sample {
        let (q, u) = self.joint_state();
        let st = self.last;
        let ratio = self.brmc.ratio_rad_per_m();
        let disp = self.buoy_displacement();
        let clutch = if st.clutch_torque_n_m[0] > 0.0 {
            1
        } else if st.clutch_torque_n_m[1] > 0.0 {
            -1
        } else {
            0
        };
        let mut s = Sample {
            time_s: self.t_s,
            wave_elevation_m: self.sums.elevation_m(&self.hydro, self.t_s),
            buoy_position_m: q[L],
            buoy_velocity_m_s: u[L],
            flywheel_speed_rad_s: u[TH],
            input_speed_rad_s: ratio * u[L].abs(),
            clutch_engaged: u8::from(clutch != 0),
            pto_force_n: -(st.mesh_force_n[0] + st.mesh_force_n[1]),
            clutch_direction: clutch,
            clutch_torque_n_m: st.clutch_torque_n_m[0] + st.clutch_torque_n_m[1],
            flywheel_angle_rad: q[TH],
            shaft_stuck: u8::from(self.stuck),
            heave_m: disp.z,
            surge_m: disp.x,
            generated_energy_j: self.energies.brake_j,
            frame_tilt_rad: st.tilt_rad,
            pinion_up_angle_rad: q[1],
            pinion_down_angle_rad: q[2],
            drive_gear_up_angle_rad: q[3],
            drive_gear_down_angle_rad: q[4],
            output_angle_rad: q[TH],
            load_coefficient_n_m_s_rad: self.brmc.brake.load_coefficient_n_m_s_rad,
            ..Sample::default()
        };
        if self.hfw.is_some() {
            s.hfw_speed_rad_s = u[HC];
            s.hfw_pinion_angle_rad = q[HP];
            s.hfw_chamber_angle_rad = q[HC];
        }
        self.fill_forces(&mut s);
        s
    }

    fn ledger(&mut self) -> Ledger {
        Ledger {
            time_s: self.t_s,
            stored_j: self.stored_energy_j(),
            flywheel_angle_rad: self.end_state.0[TH],
            ..self.energies
        }
    }

    fn take_priced_events(&mut self) -> Vec<crate::impacts::PricedEvent> {
        self.pricer.take()
    }

    fn counters(&self) -> Counters {
        self.counters
    }

    fn shaft_position_m(&self) -> f64 {
        self.end_state.0[L]
    }

    fn clutch_engaged(&self) -> bool {
        self.last.clutch_torque_n_m.iter().any(|t| *t > 0.0)
    }

    fn mechanism_state(&self) -> Option<MechanismState> {
        Some(self.last)
    }

    fn declared_actuators(&self) -> ActuatorSet {
        ActuatorSet {
            load_coefficient: true,
            flywheel_inertia: true,
            buoy_force: true,
            hfw_inertia: self.hfw.is_some(),
            frame_tilt: self.tilt_joint.is_some(),
        }
    }

    fn actuators(&self) -> Actuators {
        Actuators {
            load_coefficient_n_m_s_rad: self.brmc.brake.load_coefficient_n_m_s_rad,
            flywheel_inertia_kg_m2: self.brmc.flywheel_inertia_kg_m2,
            buoy_force_n: self.control_force_n,
            hfw_inertia_kg_m2: self.hfw.as_ref().map_or(0.0, |h| h.0.inertia_kg_m2),
            frame_tilt_rad: self.tilt.end_rad,
        }
    }

    fn set_actuators(&mut self, next: &Actuators) -> std::result::Result<(), ModelError> {
        let now = self.actuators();
        now.check_change(next)?;
        self.brmc.brake.load_coefficient_n_m_s_rad = next.load_coefficient_n_m_s_rad;
        self.control_force_n = next.buoy_force_n;
        if next.frame_tilt_rad != now.frame_tilt_rad {
            // The servo's target moves from where it is to the new tilt at a set rate.
            let from = self.tilt.at(self.t_s);
            let rate = crate::scenario::TILT_CHANGE_RATE_RAD_S;
            self.tilt = TiltProfile {
                start_rad: from,
                end_rad: next.frame_tilt_rad,
                ramp_start_s: self.t_s,
                ramp_end_s: self.t_s
                    + ((next.frame_tilt_rad - from).abs() / rate).max(self.params.dt_s),
                servo: true,
            };
        }
        if next.flywheel_inertia_kg_m2 != now.flywheel_inertia_kg_m2 {
            let work = self.change_flywheel_inertia(next.flywheel_inertia_kg_m2);
            self.energies.control_j += work;
        }
        if next.hfw_inertia_kg_m2 != now.hfw_inertia_kg_m2 {
            let work = self.change_hfw_inertia(next.hfw_inertia_kg_m2);
            self.energies.control_j += work;
        }
        Ok(())
    }

    fn apply_change(&mut self, change: &ModelChange) -> std::result::Result<(), ModelError> {
        match change {
            ModelChange::Wave(w) => {
                let old = self.hydro.wave().clone();
                self.hydro
                    .set_wave(&w.field)
                    .map_err(|e| ModelError::Mechanism(e.to_string()))?;
                self.sums.change(&self.hydro, old, (**w).clone());
                Ok(())
            }
            ModelChange::Losses(l) => {
                self.brmc.losses = *l;
                coupling::set_losses(&mut self.couplings, l);
                Ok(())
            }
        }
    }
}
