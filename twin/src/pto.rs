//! The mechanical power take-off: shaft friction (3.17), MR brake law (3.16), and the
//! bidirectional rotary motion converter (rack, pinions, one-way clutches, gear, flywheel).
//! The laws are written once here; the lumped and the multibody models both use them.

use crate::mechanism::GuideGeometry;

/// Friction of the PTO mechanism on the thrust shaft (MODEL.md 3.17): Armstrong-type
/// Coulomb + Stribeck + viscous, with true stiction at zero speed (see [`Self::breakaway_n`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShaftFriction {
    /// F_br, the force the shaft needs to start moving.
    pub breakaway_force_n: f64,
    /// F_c, the sliding (Coulomb) force.
    pub coulomb_force_n: f64,
    /// c_vf, how fast the Stribeck term decays with speed.
    pub velocity_coefficient_s_m: f64,
    /// f_v, viscous coefficient.
    pub viscous_coefficient_n_s_m: f64,
}

impl ShaftFriction {
    /// No friction at all.
    pub const NONE: ShaftFriction = ShaftFriction {
        breakaway_force_n: 0.0,
        coulomb_force_n: 0.0,
        velocity_coefficient_s_m: 0.0,
        viscous_coefficient_n_s_m: 0.0,
    };

    /// The sliding branch's magnitude F_c + (F_br − F_c)·e^(−c_vf·s) + f_v·s at speed
    /// `s` along the sliding direction, and its slope d|F|/ds: the one place the law is
    /// written. For s < 0 (an integration stage beyond the velocity's zero) it is the
    /// branch continued analytically.
    fn branch_n(&self, s: f64) -> (f64, f64) {
        let stribeck = (self.breakaway_force_n - self.coulomb_force_n)
            * (-self.velocity_coefficient_s_m * s).exp();
        (
            self.coulomb_force_n + stribeck + self.viscous_coefficient_n_s_m * s,
            -self.velocity_coefficient_s_m * stribeck + self.viscous_coefficient_n_s_m,
        )
    }

    /// Friction force on the shaft while it slides at `velocity_m_s` (opposes the motion):
    /// −[(F_c + (F_br − F_c)·e^(−c_vf|v|))·sign(v) + f_v·v]. Zero at v = 0: the static
    /// case is handled by the caller's stick/slip logic.
    pub fn sliding_force_n(&self, velocity_m_s: f64) -> f64 {
        if velocity_m_s == 0.0 {
            return 0.0;
        }
        self.sliding_force_toward_n(velocity_m_s, velocity_m_s.signum())
    }

    /// The sliding force at `velocity_m_s` on a shaft moving (or, at v = 0, leaving rest)
    /// in direction `direction` (±1): the law's limit from that side, so that a shaft
    /// leaving rest meets the break-away force at once, not zero (the law itself is
    /// discontinuous at rest, and a step that starts there must see the side it goes to).
    /// A velocity of the other sign (an integration stage beyond the zero) gets this
    /// branch continued analytically, so that the stage sees one smooth law.
    pub fn sliding_force_toward_n(&self, velocity_m_s: f64, direction: f64) -> f64 {
        if direction == 0.0 {
            return self.sliding_force_n(velocity_m_s);
        }
        let d = direction.signum();
        -d * self.branch_n(d * velocity_m_s).0
    }

    /// The sliding force's magnitude at speed |v| and its slope d|F|/d|v| (for an
    /// implicit step that evaluates the law at the step's end speed).
    pub fn sliding_magnitude_and_slope(&self, speed_m_s: f64) -> (f64, f64) {
        self.branch_n(speed_m_s.abs())
    }

    /// The force the net load must exceed for the shaft to leave rest.
    pub fn breakaway_n(&self) -> f64 {
        self.breakaway_force_n
    }
}

/// T_c + (T_br − T_c)·e^(−x), the Stribeck part of a friction law (the brake's, in
/// [`BrakeLaw`]'s one form), to the bit, without the exp where a cheap bound shows its term below a quarter of T_c's spacing: the sum then
/// rounds to T_c whatever the term. The bound takes q = ulp(T_c)/(4·|T_br − T_c|) ≥ 2^e
/// (e its binary exponent) and needs x·log₂e ≥ 1 − e, so e^(−x) ≤ 2^(e−1) < q with a
/// factor 2 to spare for the rounding of x·log₂e and of exp. (The brake at the engaged
/// speeds, c_vt·θ̇ of 40–1000, is the case; the shaft friction's decay rarely is.)
#[cfg(test)]
pub(crate) fn stribeck(coulomb: f64, breakaway: f64, x: f64) -> f64 {
    match stribeck_term(coulomb, breakaway, x) {
        0.0 => coulomb,
        term => coulomb + term,
    }
}

/// The Stribeck term (T_br − T_c)·e^(−x) of [`stribeck`], zero where its bound shows it
/// cannot move T_c.
fn stribeck_term(coulomb: f64, breakaway: f64, x: f64) -> f64 {
    if stribeck_term_negligible(coulomb, breakaway, x) {
        return 0.0;
    }
    (breakaway - coulomb) * (-x).exp()
}

/// The bound of [`stribeck`]: true when (T_br − T_c)·e^(−x) cannot move T_c.
fn stribeck_term_negligible(coulomb: f64, breakaway: f64, x: f64) -> bool {
    let delta = breakaway - coulomb;
    if !(coulomb > 0.0 && coulomb.is_finite() && delta != 0.0) {
        return false;
    }
    let ulp = f64::from_bits(coulomb.to_bits() + 1) - coulomb;
    let q = ulp / (4.0 * delta.abs());
    if !q.is_normal() {
        return false;
    }
    let e = ((q.to_bits() >> 52) & 0x7ff) as i64 - 1023;
    x * std::f64::consts::LOG2_E >= (1 - e) as f64
}

/// The MR brake (MODEL.md 3.16) on the output shaft, which always turns one way
/// (θ̇ ≥ 0): T_u = T_c + (T_br − T_c)·e^(−c_vt·θ̇) + R_u·θ̇ while turning.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrakeLaw {
    /// T_br, break-away torque.
    pub breakaway_torque_n_m: f64,
    /// T_c, Coulomb torque.
    pub coulomb_torque_n_m: f64,
    /// c_vt, Stribeck decay.
    pub velocity_coefficient_s_rad: f64,
    /// R_u, the resistive load coefficient the brake is controlled to follow.
    pub load_coefficient_n_m_s_rad: f64,
}

impl BrakeLaw {
    /// A lossless brake (no torque).
    pub const NONE: BrakeLaw = BrakeLaw {
        breakaway_torque_n_m: 0.0,
        coulomb_torque_n_m: 0.0,
        velocity_coefficient_s_rad: 0.0,
        load_coefficient_n_m_s_rad: 0.0,
    };

    /// The turning branch's torque T_c + (T_br − T_c)·e^(−c_vt·θ̇) + R_u·θ̇ at any
    /// `omega_rad_s` and its slope dT/dθ̇: the one place the law is written (below zero,
    /// the branch continued analytically). The Stribeck term goes through [`stribeck`]'s
    /// bound, so the torque is the plain law's to the bit.
    fn branch_n_m(&self, omega_rad_s: f64) -> (f64, f64) {
        let (t_c, t_b, c) = (
            self.coulomb_torque_n_m,
            self.breakaway_torque_n_m,
            self.velocity_coefficient_s_rad,
        );
        let term = stribeck_term(t_c, t_b, c * omega_rad_s);
        let r = self.load_coefficient_n_m_s_rad;
        let torque = if term == 0.0 { t_c } else { t_c + term };
        (torque + r * omega_rad_s, -c * term + r)
    }

    /// Resisting torque at output speed `omega_rad_s` > 0 (zero at rest: the shaft at rest
    /// is held by the caller's stick logic up to [`Self::breakaway_n_m`]).
    pub fn torque_n_m(&self, omega_rad_s: f64) -> f64 {
        if omega_rad_s <= 0.0 {
            return 0.0;
        }
        self.branch_n_m(omega_rad_s).0
    }

    /// The torque at `omega_rad_s` > 0 and its slope dT/dθ̇ (zero and zero at rest).
    pub fn torque_and_slope(&self, omega_rad_s: f64) -> (f64, f64) {
        if omega_rad_s <= 0.0 {
            return (0.0, 0.0);
        }
        self.branch_n_m(omega_rad_s)
    }

    /// The torque of the turning branch at any `omega_rad_s`: the law for θ̇ > 0, its
    /// limit T_br at θ̇ = 0 (a shaft starting to turn), and the law continued
    /// analytically below (an integration stage beyond the speed's zero, so that the
    /// stage sees one smooth law).
    pub fn torque_continued_n_m(&self, omega_rad_s: f64) -> f64 {
        self.branch_n_m(omega_rad_s).0
    }

    /// The part of the torque that is the generator load R_u·θ̇ (the useful output).
    pub fn load_torque_n_m(&self, omega_rad_s: f64) -> f64 {
        if omega_rad_s <= 0.0 {
            0.0
        } else {
            self.load_coefficient_n_m_s_rad * omega_rad_s
        }
    }

    /// Torque the driving side must exceed to start the output shaft from rest.
    pub fn breakaway_n_m(&self) -> f64 {
        self.breakaway_torque_n_m
    }
}

/// The mechanism's losses besides the brake and shaft friction laws: meshes, clutches
/// while over-running, output-shaft bearings, and the shaft's linear bearings loaded
/// from the side. [`Self::NONE`] is the study's lossless mechanism.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MechanismLosses {
    /// η_r, power out / power in of a rack–pinion mesh that transmits.
    pub rack_mesh_efficiency: f64,
    /// η_g, the same for a drive gear–driven gear mesh.
    pub gear_mesh_efficiency: f64,
    /// T_sd, drag torque of a one-way clutch while its outer race over-runs the inner.
    pub clutch_drag_torque_n_m: f64,
    /// T_b0, constant drag of the output shaft's bearings while it turns.
    pub bearing_drag_torque_n_m: f64,
    /// c_b, viscous drag of the output shaft's bearings and seals.
    pub bearing_viscous_n_m_s_rad: f64,
    /// μ_g, Coulomb coefficient of the shaft's linear bearings on the side load.
    pub guide_friction_coefficient: f64,
    /// tan α of the rack teeth: the separating force per unit mesh force.
    pub separating_ratio: f64,
}

impl MechanismLosses {
    /// No losses (the study's mechanism).
    pub const NONE: MechanismLosses = MechanismLosses {
        rack_mesh_efficiency: 1.0,
        gear_mesh_efficiency: 1.0,
        clutch_drag_torque_n_m: 0.0,
        bearing_drag_torque_n_m: 0.0,
        bearing_viscous_n_m_s_rad: 0.0,
        guide_friction_coefficient: 0.0,
        separating_ratio: 0.0,
    };

    /// η = η_r·η_g: the efficiency of the path rack → engaged clutch → output shaft.
    pub fn transmission_efficiency(&self) -> f64 {
        self.rack_mesh_efficiency * self.gear_mesh_efficiency
    }

    /// Bearing drag torque resisting the output speed `omega_rad_s` ≥ 0 (zero at rest).
    pub fn bearing_torque_n_m(&self, omega_rad_s: f64) -> f64 {
        if omega_rad_s <= 0.0 {
            0.0
        } else {
            self.bearing_drag_torque_n_m + self.bearing_viscous_n_m_s_rad * omega_rad_s
        }
    }

    /// The bearing drag of the turning branch at any `omega_rad_s` (its limit at rest,
    /// continued below; see [`BrakeLaw::torque_continued_n_m`]).
    pub fn bearing_torque_continued_n_m(&self, omega_rad_s: f64) -> f64 {
        if omega_rad_s > 0.0 {
            return self.bearing_torque_n_m(omega_rad_s);
        }
        self.bearing_drag_torque_n_m + self.bearing_viscous_n_m_s_rad * omega_rad_s
    }

    /// Magnitude of the linear bearings' friction for a side load `normal_n` (either sign).
    pub fn guide_friction_n(&self, normal_n: f64) -> f64 {
        self.guide_friction_coefficient * normal_n.abs()
    }

    /// Whether any loss is on (a lossless mechanism skips their bookkeeping).
    pub fn any(&self) -> bool {
        *self != Self::NONE
    }
}

/// The shaft's guide: two linear bushings on the frame that carry every load across the
/// shaft in the tilt plane, at their positions along it ([`GuideGeometry`], from the
/// URDF). The shaft cannot turn or move across in them, so the two reactions N₁, N₂
/// balance the across loads and their moment exactly (the shaft's inertia acts along
/// it); their friction is μ_g·(|N₁| + |N₂|).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Guide {
    /// Where the loads act and the bushings are.
    pub geometry: GuideGeometry,
    /// μ_g.
    pub friction_coefficient: f64,
}

/// The loads across the shaft (+ along the frame's x axis, normal to the shaft in the
/// tilt plane) at their points of action, N.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AcrossLoads {
    /// At the buoy's sphere centre (moving with the shaft): the pressure forces, which
    /// on a sphere all pass through its centre (hydrostatic, excitation, radiation), and
    /// the drag.
    pub at_centre_n: f64,
    /// At the moving link's centre of mass: its weight's component, M·g·sin β.
    pub at_mass_n: f64,
    /// At the pinions' contact (fixed on the frame): the rack meshes' separating forces.
    pub at_pinions_n: f64,
}

impl Guide {
    /// The bushings' reactions on the shaft (lower, upper; + along the frame's x) when
    /// the sphere centre is at `position_m` along the shaft: N₁ + N₂ = −F and
    /// u₁·N₁ + u₂·N₂ = −M, F the across loads' sum and M their moment Σ uᵢ·Fᵢ.
    pub fn reactions_n(&self, position_m: f64, loads: &AcrossLoads) -> [f64; 2] {
        let g = &self.geometry;
        let [u1, u2] = g.bushings_m;
        let force = loads.at_centre_n + loads.at_mass_n + loads.at_pinions_n;
        let moment = position_m * loads.at_centre_n
            + (position_m + g.centre_of_mass_m) * loads.at_mass_n
            + g.pinion_contact_m * loads.at_pinions_n;
        let d = u2 - u1;
        [(moment - u2 * force) / d, (u1 * force - moment) / d]
    }

    /// μ_g·(|N₁| + |N₂|).
    pub fn friction_n(&self, reactions_n: [f64; 2]) -> f64 {
        self.friction_coefficient * (reactions_n[0].abs() + reactions_n[1].abs())
    }
}

/// The variable-inertia flywheel's branch (HFW, MODEL.md §6): its own pinion, always
/// meshed with the rack, and a gear stage to the chamber, so the chamber turns both ways
/// with the buoy and is mass in every phase of the motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HfwBranch {
    /// r_h, the HFW pinion's pitch radius.
    pub pinion_radius_m: f64,
    /// k_h, chamber speed over pinion speed.
    pub gear_ratio: f64,
    /// The chamber's inertia now (empty chamber and oil), I_hfw.
    pub inertia_kg_m2: f64,
    /// η_h = η_r·η_g of the branch's two meshes: the power that reaches the chamber from
    /// the rack, and the rack from the chamber, is η_h of what leaves.
    pub efficiency: f64,
}

impl HfwBranch {
    /// Chamber speed per unit rack speed, k_h/r_h (rad/m).
    pub fn ratio_rad_per_m(&self) -> f64 {
        self.gear_ratio / self.pinion_radius_m
    }

    /// m_s = I_hfw·(k_h/r_h)², the chamber's inertia reflected at the rack.
    pub fn reflected_mass_kg(&self) -> f64 {
        self.inertia_kg_m2 * self.ratio_rad_per_m().powi(2)
    }

    /// The mass the rack feels from the branch when it accelerates at a rate whose sign
    /// times the velocity's is `power_sign`: m_s/η_h while the chamber takes power
    /// (speeding up), m_s·η_h while it gives power back.
    pub fn effective_mass_kg(&self, power_sign: f64) -> f64 {
        let m = self.reflected_mass_kg();
        if self.efficiency == 1.0 {
            m
        } else if power_sign > 0.0 {
            m / self.efficiency
        } else {
            m * self.efficiency
        }
    }
}

/// The bidirectional rotary motion converter with its flywheel and brake.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Brmc {
    /// Pinion pitch radius r_p.
    pub pinion_radius_m: f64,
    /// Gear ratio k_g (output speed = k_g × input-shaft speed).
    pub gear_ratio: f64,
    /// Flywheel (plus output shaft and brake rotor) inertia I_fl.
    pub flywheel_inertia_kg_m2: f64,
    /// Brake law.
    pub brake: BrakeLaw,
    /// Shaft friction.
    pub friction: ShaftFriction,
    /// Losses of the meshes, clutches and bearings.
    pub losses: MechanismLosses,
}

impl Brmc {
    /// Output-shaft speed per unit rack speed: k_g / r_p (rad/m).
    pub fn ratio_rad_per_m(&self) -> f64 {
        self.gear_ratio / self.pinion_radius_m
    }

    /// Speed the input side imposes on the output shaft: n = k_g·|l̇|/r_p.
    pub fn imposed_speed_rad_s(&self, rack_velocity_m_s: f64) -> f64 {
        self.ratio_rad_per_m() * rack_velocity_m_s.abs()
    }

    /// The flywheel inertia reflected to the rack when a clutch is engaged:
    /// I_fl·(k_g/r_p)².
    pub fn reflected_inertia_kg(&self) -> f64 {
        self.flywheel_inertia_kg_m2 * self.ratio_rad_per_m().powi(2)
    }

    /// The force the rack must push with, per unit torque demanded at the output shaft,
    /// through the engaged path: (k_g/r_p)/η.
    pub fn engaged_force_per_torque_per_m(&self) -> f64 {
        let eta = self.losses.transmission_efficiency();
        if eta == 1.0 {
            self.ratio_rad_per_m()
        } else {
            self.ratio_rad_per_m() / eta
        }
    }

    /// How far below zero the torque through an engaged clutch (at the output shaft) may
    /// go before it releases: its races stay together while the drag holds them, up to
    /// T_sd at the clutch, T_sd/k_g at the output. Zero without drag (the study's
    /// release at a change of sign).
    pub fn clutch_hold_torque_n_m(&self) -> f64 {
        self.losses.clutch_drag_torque_n_m / self.gear_ratio
    }

    /// The force a resting shaft must exceed to move: the break-away friction, plus,
    /// when the flywheel rests too (starting the shaft then starts the output through
    /// the engaged path), everything the engaged equations resist with at zero speed:
    /// the brake's break-away torque, the output bearings' drag and the other clutch's
    /// outer race, reflected to the rack, and that clutch's inner race on the rack. The
    /// threshold is then the engaged motion's own resistance as it starts, so a shaft let
    /// go accelerates the way the net force pushes it (a smaller threshold would free a
    /// shaft that the equations then stop at once, step after step).
    pub fn holding_force_n(&self, flywheel_at_rest: bool) -> f64 {
        let l = &self.losses;
        self.friction.breakaway_n()
            + if flywheel_at_rest {
                self.engaged_force_per_torque_per_m()
                    * (self.brake.breakaway_n_m()
                        + l.bearing_torque_continued_n_m(0.0)
                        + l.clutch_drag_torque_n_m / self.gear_ratio)
                    + l.clutch_drag_torque_n_m / self.pinion_radius_m
            } else {
                0.0
            }
    }
}

/// The shaft's end-stops (`buoy.stroke_m`, `buoy.end_stop_stiffness_n_m`,
/// `buoy.end_stop_damping_n_s_m`): an elastomer bumper at each end of the stroke, a
/// massless Kelvin–Voigt element that only pushes. Beyond the stroke on side σ = ±1
/// (δ = σ·l − s > 0) it pushes the buoy back with F = −σ·(k·δ + c·σ·l̇) while that is a
/// push (k·δ + c·σ·l̇ > 0); when the push falls to zero while still compressed the
/// bumper lets go and relaxes on its own, so its remaining spring energy ½k·δ² is lost
/// with its damping. Both models use this law: the lumped model with the contact and its
/// release located as events, the multibody model as an implicit spring–damper on the
/// shaft coordinate in the coupling solve, like the gear meshes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndStops {
    /// s, the stroke either side of equilibrium.
    pub stroke_m: f64,
    /// k.
    pub stiffness_n_m: f64,
    /// c.
    pub damping_n_s_m: f64,
}

impl EndStops {
    /// The end-stops a scenario's buoy describes.
    pub fn of_buoy(b: &crate::scenario::Buoy) -> Self {
        Self {
            stroke_m: b.stroke_m,
            stiffness_n_m: b.end_stop_stiffness_n_m,
            damping_n_s_m: b.end_stop_damping_n_s_m,
        }
    }

    /// The side (±1) whose bumper position `position_m` compresses, and by how much
    /// (δ > 0); side 0 inside the stroke.
    pub fn penetration_m(&self, position_m: f64) -> (i8, f64) {
        if position_m > self.stroke_m {
            (1, position_m - self.stroke_m)
        } else if position_m < -self.stroke_m {
            (-1, -position_m - self.stroke_m)
        } else {
            (0, 0.0)
        }
    }

    /// The push k·δ + c·σ·l̇ of side `side`'s bumper (positive while it pushes).
    pub fn push_n(&self, side: i8, position_m: f64, velocity_m_s: f64) -> f64 {
        let s = f64::from(side);
        let delta = s * position_m - self.stroke_m;
        self.stiffness_n_m * delta + self.damping_n_s_m * s * velocity_m_s
    }

    /// The force along the shaft of side `side`'s bumper in contact (−σ × its push).
    pub fn contact_force_n(&self, side: i8, position_m: f64, velocity_m_s: f64) -> f64 {
        -f64::from(side) * self.push_n(side, position_m, velocity_m_s)
    }

    /// The force of the law at a state, contact judged from the state alone: a bumper
    /// compressed and pushing.
    pub fn force_n(&self, position_m: f64, velocity_m_s: f64) -> f64 {
        let (side, _) = self.penetration_m(position_m);
        if side == 0 {
            return 0.0;
        }
        let push = self.push_n(side, position_m, velocity_m_s);
        if push > 0.0 {
            -f64::from(side) * push
        } else {
            0.0
        }
    }

    /// ½k·δ², the energy in a bumper compressed by δ.
    pub fn spring_energy_j(&self, penetration_m: f64) -> f64 {
        0.5 * self.stiffness_n_m * penetration_m * penetration_m
    }

    /// √(k/m): the contact's angular frequency for a moving mass `mass_kg`.
    pub fn contact_frequency_rad_s(&self, mass_kg: f64) -> f64 {
        (self.stiffness_n_m / mass_kg).sqrt()
    }
}

/// The power take-off a scenario describes.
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The Stribeck term's cheap bound gives the plain law's bits at every speed (T_c a
    /// power of two, where the spacing below it halves, and T_br below T_c included),
    /// and does skip the exp at the high decays it is for.
    #[test]
    fn stribeck_bound_gives_the_plain_law_to_the_bit() {
        let laws = [
            (0.11, 0.15),
            (0.125, 0.5),
            (0.25, 0.1),
            (22.51, 30.55),
            (1e-3, 7.0),
        ];
        for (c, br) in laws {
            let mut first_skip = None;
            for i in 0..20_000 {
                // x from 1e-6 to 1e4, log-spaced.
                let x = 10f64.powf(-6.0 + 10.0 * f64::from(i) / 20_000.0);
                let plain = c + (br - c) * (-x).exp();
                let fast = stribeck(c, br, x);
                assert_eq!(fast.to_bits(), plain.to_bits(), "c {c}, br {br}, x {x}");
                if stribeck_term_negligible(c, br, x) {
                    first_skip.get_or_insert(x);
                } else {
                    assert!(first_skip.is_none(), "the bound is not monotone in x");
                }
            }
            // The bound is near the real one: e^(−x)·|T_br − T_c| = ulp(T_c)/4 at
            // x* = ln(4·|T_br − T_c| / ulp(T_c)); it may lose at most a factor 4 (ln 4),
            // plus the grid's spacing (0.12 % of x).
            let ulp = f64::from_bits(c.to_bits() + 1) - c;
            let x_star = (4.0 * (br - c).abs() / ulp).ln();
            let x0 = first_skip.unwrap();
            assert!(
                x0 >= x_star && x0 <= x_star + 4f64.ln() + 2e-3 * x0,
                "{c} {br}: {x0} vs {x_star}"
            );
        }
        // Without a Coulomb part every term counts.
        assert!(!stribeck_term_negligible(0.0, 0.2, 500.0));
        assert_eq!(stribeck(0.0, 0.2, 50.0), 0.2 * (-50.0f64).exp());
    }

    fn thesis_friction() -> ShaftFriction {
        ShaftFriction {
            breakaway_force_n: 30.55,
            coulomb_force_n: 22.51,
            velocity_coefficient_s_m: 10.0,
            viscous_coefficient_n_s_m: 0.01,
        }
    }

    #[test]
    fn friction_opposes_motion_and_tends_to_breakaway_at_rest() {
        let f = thesis_friction();
        assert!(f.sliding_force_n(0.1) < 0.0);
        assert!(f.sliding_force_n(-0.1) > 0.0);
        assert!((f.sliding_force_n(1e-12).abs() - 30.55).abs() < 1e-6);
        // Fast: Coulomb + viscous.
        let fast = f.sliding_force_n(10.0).abs();
        assert!((fast - (22.51 + 0.1)).abs() < 1e-3);
        assert_eq!(f.sliding_force_n(0.0), 0.0);
    }

    #[test]
    fn brake_law_matches_3_16() {
        let b = BrakeLaw {
            breakaway_torque_n_m: 0.15,
            coulomb_torque_n_m: 0.11,
            velocity_coefficient_s_rad: 10.0,
            load_coefficient_n_m_s_rad: 0.2,
        };
        let w = 0.1;
        let expect = 0.11 + 0.04 * (-1.0f64).exp() + 0.02;
        assert!((b.torque_n_m(w) - expect).abs() < 1e-12);
        assert_eq!(b.load_torque_n_m(w), 0.2 * w);
        assert_eq!(b.torque_n_m(0.0), 0.0);
    }

    #[test]
    fn end_stop_law_pushes_back_and_never_pulls() {
        let e = EndStops {
            stroke_m: 0.25,
            stiffness_n_m: 1e6,
            damping_n_s_m: 5000.0,
        };
        assert_eq!(e.force_n(0.2, 1.0), 0.0);
        // 1 cm beyond the top, still moving up at 0.1 m/s: k·δ + c·v.
        assert!((e.force_n(0.26, 0.1) + (1e4 + 500.0)).abs() < 1e-6);
        // At the bottom the push is upwards.
        assert!((e.force_n(-0.26, -0.1) - (1e4 + 500.0)).abs() < 1e-6);
        // Leaving fast: the damper would pull, so the bumper lets go.
        assert_eq!(e.force_n(0.26, -3.0), 0.0);
        assert_eq!(e.penetration_m(-0.3).0, -1);
        assert!((e.spring_energy_j(0.01) - 50.0).abs() < 1e-9);
    }

    #[test]
    fn thesis_reflected_inertia() {
        let m = Brmc {
            pinion_radius_m: 0.05,
            gear_ratio: 4.0,
            flywheel_inertia_kg_m2: 0.0175,
            brake: BrakeLaw::NONE,
            friction: ShaftFriction::NONE,
            losses: MechanismLosses::NONE,
        };
        // 0.0175 · 80² = 112 kg: more than the 78 kg buoy.
        assert!((m.reflected_inertia_kg() - 112.0).abs() < 1e-9);
    }
}
