//! Hydraulics of the two control devices of the study (MODEL.md §6, §7), as plant models a
//! controller drives: the variable-inertia flywheel (HFW) with its electro-hydrostatic
//! actuator (EHA), and the control stiffness mechanism (CSM) with its pressure unit.
//! The study did not print its hydraulic parameters; every value chosen here sits in one
//! documented `struct` with its reasoning (`Default`).
//!
//! # HFW chamber geometry ([`HfwChamber`])
//! The flywheel on the output shaft is a carrier disc with an annular channel at its rim
//! (inner wall r_i, outer wall r_o, axial width w) and, on the axis, a plunger bore of area
//! A_f connected to the channel by radial passages. The plunger is on the rod of the EHA
//! piston, so it moves with the piston position x ∈ [0, stroke]: at x = 0 all the inertia
//! oil is in the plunger bore on the axis (negligible inertia), and the plunger pushes the
//! volume V = A_f·x into the channel. The rotation holds that oil against the outer wall as
//! a layer from r_o down to its free surface r_f, π·w·(r_o² − r_f²) = V (the channel's air
//! breathes to the hub). So
//!
//! I(x) = I_empty + ρ·π·w·(r_o⁴ − r_f⁴)/2,   dI/dx = ρ·A_f·r_f²
//!
//! (the marginal oil goes to the free surface). The full annulus keeps the wheel balanced;
//! what is asymmetric is the chamber pair: the oil moves between the axis and the rim. The
//! free-surface picture needs the centrifugal field to dominate gravity (ω²·r_f ≫ g, i.e.
//! ω above ≈ 6 rad/s), which holds while the flywheel turns at working speed.
//!
//! **Centrifugal load.** In the rotating oil the pressure rises outward, dp/dr = ρω²r, and
//! is atmospheric at the free surface, so at the plunger (on the axis) it is ½ρω²r_f²
//! below atmosphere: the oil pulls the plunger outward with F_cf = ½ρω²r_f²·A_f =
//! ½ω²·dI/dx, toward larger inertia. This is the energy balance of an inertia change at
//! constant angular momentum: d(L²/2I) = −½ω²·dI, the kinetic energy the flywheel loses
//! when its inertia grows is the work F_cf does on the piston. [`Eha`] books it
//! (`centrifugal_work_j`); a model that changes the flywheel's inertia at constant angular
//! momentum books the same energy on the flywheel's side.
//!
//! # EHA ([`Eha`])
//! A servo motor (speed ω_m, the controller's input) turns a fixed bidirectional pump of
//! displacement D_p that moves Q = D_p·ω_m from chamber b to chamber a of a symmetric
//! (double-rod) cylinder of annulus area A, through the rotary union. Chamber volumes
//! V_a = V_0 + A·x, V_b = V_0 + A·(stroke − x); continuity with internal leakage across
//! the piston Q_l = C_l·(P_a − P_b):
//!
//! dP_a/dt = β_e/V_a·(Q − A·ẋ − Q_l),   dP_b/dt = β_e/V_b·(−Q + A·ẋ + Q_l)
//!
//! Check valves make up from the low-pressure reservoir (pressure p_res) into a chamber
//! that would fall below it; relief valves cap each chamber at p_relief, discharging to the
//! reservoir. Piston m_p·ẍ = A·(P_a − P_b) − c_p·ẋ + F_cf(ω_flywheel, x), with inelastic
//! end stops at 0 and the stroke. Pressures are absolute.
//!
//! **Lock.** Spring-applied rod clamp plus pilot-operated check valves at the ports: with
//! the lock set the motor is off, the piston is held (ẋ = 0) whatever the centrifugal
//! load, and no power is drawn; the trapped chambers still equalise through the piston's
//! leakage.
//!
//! **Stepping.** The oil column is a stiff spring on the piston, k_h = β_e·A²·(1/V_a +
//! 1/V_b) (≈ 1.4·10⁷ N/m with the defaults, ω_h ≈ 2200 rad/s, a period of 3 ms), so a
//! step of 2–5 ms is split into sub-steps with ω_h,max·h ≤ 0.4 (16 per period of the oil
//! column; semi-implicit Euler is stable to 2), ω_h,max at the stiffest (end-of-stroke)
//! position. Each sub-step is semi-implicit: the piston's velocity from the
//! pressure and centrifugal forces with the damping implicit, then its position, then the
//! pressures with the new velocity (symplectic Euler on the oil spring), then the valves.
//! The sub-step bounds only the control energy: in the thesis's controlled runs the
//! judged figures move by less than 1e-7 from 0.05 to 0.4, the control energy by about
//! 5e-5 of itself per doubling. With the lock set the step is exact and whole: the
//! chambers at fixed volumes equalise through the leakage as ΔP₀·e^(−λt).
//!
//! **Energy.** The pump's hydraulic power is Q·(P_a − P_b); the electrical power drawn is
//! that / η_pump when pumping and that × η_pump when the pressures drive the pump as a motor
//! (a four-quadrant servo drive returning energy to its DC bus). `pump_work_j` is the net
//! electrical energy. The motor's losses at zero speed (holding torque) are not modelled.
//!
//! # CSM ([`Csm`])
//! Four cylinders in two opposed pairs act between the buoy and the shaft. Each pushes
//! along its axis with F_cyl; at displacement z its axis spans R horizontally and z
//! vertically (length ℓ = √(z² + R²)), so the horizontal components cancel and the net
//! vertical force is F = n·F_cyl·z/√(z² + R²), along z: a negative spring that opposes the
//! hydrostatic restoring force −S_b·z, of small-z stiffness K_add = −n·F_cyl/R. The work
//! the cylinders do on the buoy is n·F_cyl·dℓ.
//!
//! The pressure unit: the cylinders' cap sides and a high-pressure gas accumulator form one
//! node (pressure P, gas law P·V_gas^κ = const). The node is filled by a variable-speed pump
//! drawing from the low-pressure accumulator (the controller's output u > 0 sets the pump's
//! speed, a check valve at its outlet) and drained to the low-pressure accumulator by a
//! proportional valve (u < 0, orifice flow); a relief valve caps the node. The rod sides
//! are connected to the low-pressure line and the rods' area is neglected, so F_cyl =
//! (P − P_lp)·A_c. The cylinders breathe n·A_c·ℓ̇ as the buoy moves; the accumulator absorbs
//! that, and a PID on the force error realises the cylinder-force set-point.

pub use crate::scenario::{CsmParams, EhaParams, HfwChamberParams};
use std::f64::consts::PI;

/// A parameter or an input of the hydraulics is out of its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HydraulicsError {
    /// A parameter is out of range.
    #[error("hydraulics parameter `{name}` = {value}: expected {expected}")]
    Parameter {
        /// The parameter's field name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it should be.
        expected: &'static str,
    },
    /// The time step is not a finite positive number.
    #[error("hydraulics time step {dt_s} s: expected a finite step > 0")]
    TimeStep {
        /// The step given.
        dt_s: f64,
    },
    /// An input of a step is not finite.
    #[error("hydraulics input `{name}` = {value}: expected a finite number")]
    Input {
        /// Which input.
        name: &'static str,
        /// Its value.
        value: f64,
    },
}

fn positive(name: &'static str, value: f64) -> Result<(), HydraulicsError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(HydraulicsError::Parameter {
            name,
            value,
            expected: "a finite value > 0",
        })
    }
}

fn non_negative(name: &'static str, value: f64) -> Result<(), HydraulicsError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(HydraulicsError::Parameter {
            name,
            value,
            expected: "a finite value >= 0",
        })
    }
}

fn fraction(name: &'static str, value: f64) -> Result<(), HydraulicsError> {
    if value.is_finite() && value > 0.0 && value <= 1.0 {
        Ok(())
    } else {
        Err(HydraulicsError::Parameter {
            name,
            value,
            expected: "an efficiency in (0, 1]",
        })
    }
}

fn finite_input(name: &'static str, value: f64) -> Result<(), HydraulicsError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(HydraulicsError::Input { name, value })
    }
}

fn time_step(dt_s: f64) -> Result<(), HydraulicsError> {
    if dt_s.is_finite() && dt_s > 0.0 {
        Ok(())
    } else {
        Err(HydraulicsError::TimeStep { dt_s })
    }
}

fn circle_area_m2(diameter_m: f64) -> f64 {
    PI * diameter_m * diameter_m / 4.0
}

/// Electrical power of a pump whose hydraulic power is `hydraulic_w`: / η when it pumps,
/// × η when the pressures drive it as a motor.
fn electrical_power_w(hydraulic_w: f64, efficiency: f64) -> f64 {
    if hydraulic_w >= 0.0 {
        hydraulic_w / efficiency
    } else {
        hydraulic_w * efficiency
    }
}

// ---------------------------------------------------------------------------------------
// HFW chamber
// ---------------------------------------------------------------------------------------

/// The variable-inertia flywheel's geometry: inertia and its slope as functions of the
/// piston position, the oil's centrifugal load on the piston.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HfwChamber {
    params: HfwChamberParams,
}

impl HfwChamber {
    /// Checks the geometry: positive sizes, r_i < r_o, the channel holds the plunger's
    /// displacement.
    pub fn new(params: HfwChamberParams) -> Result<Self, HydraulicsError> {
        non_negative("inertia_empty_kg_m2", params.inertia_empty_kg_m2)?;
        positive("oil_density_kg_m3", params.oil_density_kg_m3)?;
        positive("ring_outer_radius_m", params.ring_outer_radius_m)?;
        positive("ring_inner_radius_m", params.ring_inner_radius_m)?;
        positive("ring_width_m", params.ring_width_m)?;
        positive("plunger_bore_m", params.plunger_bore_m)?;
        positive("stroke_m", params.stroke_m)?;
        if params.ring_inner_radius_m >= params.ring_outer_radius_m {
            return Err(HydraulicsError::Parameter {
                name: "ring_inner_radius_m",
                value: params.ring_inner_radius_m,
                expected: "less than ring_outer_radius_m",
            });
        }
        let chamber = Self { params };
        let capacity_m3 = PI
            * params.ring_width_m
            * (params.ring_outer_radius_m.powi(2) - params.ring_inner_radius_m.powi(2));
        if chamber.oil_volume_m3(params.stroke_m) > capacity_m3 {
            return Err(HydraulicsError::Parameter {
                name: "plunger_bore_m",
                value: params.plunger_bore_m,
                expected: "a plunger whose displacement over the stroke fits in the rim channel",
            });
        }
        Ok(chamber)
    }

    /// The geometry.
    pub fn params(&self) -> &HfwChamberParams {
        &self.params
    }

    /// Plunger area A_f (m²).
    pub fn plunger_area_m2(&self) -> f64 {
        circle_area_m2(self.params.plunger_bore_m)
    }

    fn clamp_position(&self, position_m: f64) -> f64 {
        position_m.clamp(0.0, self.params.stroke_m)
    }

    /// Oil volume in the rim channel at piston position x (m³): A_f·x, x clamped to the stroke.
    pub fn oil_volume_m3(&self, position_m: f64) -> f64 {
        self.plunger_area_m2() * self.clamp_position(position_m)
    }

    /// Radius of the oil's free surface in the channel (m): √(r_o² − V/(π·w)).
    pub fn free_surface_radius_m(&self, position_m: f64) -> f64 {
        let p = &self.params;
        let r2 =
            p.ring_outer_radius_m.powi(2) - self.oil_volume_m3(position_m) / (PI * p.ring_width_m);
        r2.max(0.0).sqrt()
    }

    /// Rotational inertia I(x) = I_empty + ρ·π·w·(r_o⁴ − r_f⁴)/2 (kg·m²).
    pub fn inertia_kg_m2(&self, position_m: f64) -> f64 {
        let p = &self.params;
        let r_f = self.free_surface_radius_m(position_m);
        p.inertia_empty_kg_m2
            + p.oil_density_kg_m3
                * PI
                * p.ring_width_m
                * (p.ring_outer_radius_m.powi(4) - r_f.powi(4))
                / 2.0
    }

    /// dI/dx = ρ·A_f·r_f² (kg·m²/m), > 0 over the stroke.
    pub fn d_inertia_dx_kg_m(&self, position_m: f64) -> f64 {
        let r_f = self.free_surface_radius_m(position_m);
        self.params.oil_density_kg_m3 * self.plunger_area_m2() * r_f * r_f
    }

    /// Inertia at the ends of the stroke (kg·m²): (I(0), I(stroke)).
    pub fn inertia_span_kg_m2(&self) -> (f64, f64) {
        (
            self.inertia_kg_m2(0.0),
            self.inertia_kg_m2(self.params.stroke_m),
        )
    }

    /// The piston position that gives `inertia_kg_m2` (m), clamped to the stroke: the
    /// inverse of [`Self::inertia_kg_m2`].
    pub fn position_for_inertia_m(&self, inertia_kg_m2: f64) -> f64 {
        let p = &self.params;
        let oil = (inertia_kg_m2 - p.inertia_empty_kg_m2).max(0.0);
        let r_f4 =
            p.ring_outer_radius_m.powi(4) - 2.0 * oil / (p.oil_density_kg_m3 * PI * p.ring_width_m);
        let r_f2 = r_f4.max(0.0).sqrt();
        let volume_m3 = PI * p.ring_width_m * (p.ring_outer_radius_m.powi(2) - r_f2);
        self.clamp_position(volume_m3 / self.plunger_area_m2())
    }

    /// The oil's centrifugal load on the piston (N), toward larger x (larger inertia):
    /// F_cf = ½·ω²·dI/dx = ½·ρ·ω²·r_f²·A_f, ω the flywheel's speed.
    pub fn centrifugal_force_n(&self, flywheel_omega_rad_s: f64, position_m: f64) -> f64 {
        0.5 * flywheel_omega_rad_s * flywheel_omega_rad_s * self.d_inertia_dx_kg_m(position_m)
    }

    /// The inertia I(x) seen at the buoy through rack, pinion and gear while a clutch drives:
    /// I·(k_g/r_p)² (kg), the supplementary mass.
    pub fn reflected_mass_kg(&self, position_m: f64, gear_ratio: f64, pinion_radius_m: f64) -> f64 {
        let ratio = gear_ratio / pinion_radius_m;
        self.inertia_kg_m2(position_m) * ratio * ratio
    }
}

// ---------------------------------------------------------------------------------------
// EHA
// ---------------------------------------------------------------------------------------

impl EhaParams {
    /// The piston's annulus area A (m²).
    pub fn piston_area_m2(&self) -> f64 {
        circle_area_m2(self.piston_bore_m) - circle_area_m2(self.rod_diameter_m)
    }

    fn check(&self) -> Result<(), HydraulicsError> {
        positive("pump_displacement_m3_rad", self.pump_displacement_m3_rad)?;
        positive("motor_speed_max_rad_s", self.motor_speed_max_rad_s)?;
        fraction("pump_efficiency", self.pump_efficiency)?;
        positive("bulk_modulus_pa", self.bulk_modulus_pa)?;
        non_negative("leakage_m3_s_pa", self.leakage_m3_s_pa)?;
        positive("piston_bore_m", self.piston_bore_m)?;
        non_negative("rod_diameter_m", self.rod_diameter_m)?;
        if self.rod_diameter_m >= self.piston_bore_m {
            return Err(HydraulicsError::Parameter {
                name: "rod_diameter_m",
                value: self.rod_diameter_m,
                expected: "less than piston_bore_m",
            });
        }
        positive("dead_volume_m3", self.dead_volume_m3)?;
        positive("piston_mass_kg", self.piston_mass_kg)?;
        non_negative("piston_damping_n_s_m", self.piston_damping_n_s_m)?;
        positive("reservoir_pressure_pa", self.reservoir_pressure_pa)?;
        if !(self.relief_pressure_pa.is_finite()
            && self.relief_pressure_pa > self.reservoir_pressure_pa)
        {
            return Err(HydraulicsError::Parameter {
                name: "relief_pressure_pa",
                value: self.relief_pressure_pa,
                expected: "a finite pressure above reservoir_pressure_pa",
            });
        }
        Ok(())
    }
}

/// Cumulative energies of the EHA (J), from its construction.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EhaEnergy {
    /// Net electrical energy drawn by the servo motor (J): the control's consumption.
    pub pump_work_j: f64,
    /// ∫ Q·(P_a − P_b) dt, the pump's hydraulic work on the oil (J).
    pub pump_hydraulic_work_j: f64,
    /// ∫ A·(P_a − P_b)·ẋ dt, the oil's work on the piston (J).
    pub piston_work_j: f64,
    /// ∫ F_cf·ẋ dt, the rotating oil's work on the piston (J): the flywheel's kinetic
    /// energy released (> 0) or stored (< 0) by the inertia change.
    pub centrifugal_work_j: f64,
    /// ∫ c_p·ẋ² dt (J).
    pub damping_loss_j: f64,
    /// ∫ C_l·(P_a − P_b)² dt (J).
    pub leakage_loss_j: f64,
    /// (p_relief − p_res) × the relieved volume (J).
    pub relief_loss_j: f64,
    /// Kinetic energy of the piston lost at the end stops (J).
    pub end_stop_loss_j: f64,
    /// Oil drawn from the reservoir through the check valves (m³).
    pub makeup_volume_m3: f64,
}

/// The EHA that positions the HFW's piston (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Eha {
    params: EhaParams,
    chamber: HfwChamber,
    position_m: f64,
    velocity_m_s: f64,
    pressure_a_pa: f64,
    pressure_b_pa: f64,
    motor_speed_rad_s: f64,
    locked: bool,
    energy: EhaEnergy,
}

/// Step of the semi-implicit piston-and-oil sub-step: ω_h,max·h ≤ this.
const EHA_SUBSTEP_PHASE: f64 = 0.4;

impl Eha {
    /// An EHA at rest at `position_m` (clamped to the stroke), both chambers at the
    /// reservoir pressure, unlocked.
    pub fn new(
        params: EhaParams,
        chamber: HfwChamber,
        position_m: f64,
    ) -> Result<Self, HydraulicsError> {
        params.check()?;
        finite_input("position_m", position_m)?;
        Ok(Self {
            params,
            chamber,
            position_m: position_m.clamp(0.0, chamber.params().stroke_m),
            velocity_m_s: 0.0,
            pressure_a_pa: params.reservoir_pressure_pa,
            pressure_b_pa: params.reservoir_pressure_pa,
            motor_speed_rad_s: 0.0,
            locked: false,
            energy: EhaEnergy::default(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &EhaParams {
        &self.params
    }

    /// The flywheel chamber it moves.
    pub fn chamber(&self) -> &HfwChamber {
        &self.chamber
    }

    /// Sets or releases the lock (motor off, ports closed, rod clamped).
    pub fn set_lock(&mut self, locked: bool) {
        self.locked = locked;
        if locked {
            self.velocity_m_s = 0.0;
            self.motor_speed_rad_s = 0.0;
        }
    }

    /// Whether the lock holds the piston.
    pub fn locked(&self) -> bool {
        self.locked
    }

    /// Piston position x (m).
    pub fn position_m(&self) -> f64 {
        self.position_m
    }

    /// Piston velocity ẋ (m/s).
    pub fn velocity_m_s(&self) -> f64 {
        self.velocity_m_s
    }

    /// Chamber pressures (P_a, P_b), absolute (Pa).
    pub fn pressures_pa(&self) -> (f64, f64) {
        (self.pressure_a_pa, self.pressure_b_pa)
    }

    /// The motor speed applied in the last step, after clamping and the lock (rad/s).
    pub fn motor_speed_rad_s(&self) -> f64 {
        self.motor_speed_rad_s
    }

    /// The flywheel's inertia at the piston's position (kg·m²).
    pub fn inertia_kg_m2(&self) -> f64 {
        self.chamber.inertia_kg_m2(self.position_m)
    }

    /// Cumulative energies.
    pub fn energy(&self) -> EhaEnergy {
        self.energy
    }

    /// Elastic energy of the compressed oil above the reservoir pressure (J):
    /// Σ V·(P − p_res)²/(2β_e).
    pub fn compression_energy_j(&self) -> f64 {
        let (v_a, v_b) = self.volumes_m3(self.position_m);
        let p0 = self.params.reservoir_pressure_pa;
        let beta = self.params.bulk_modulus_pa;
        (v_a * (self.pressure_a_pa - p0).powi(2) + v_b * (self.pressure_b_pa - p0).powi(2))
            / (2.0 * beta)
    }

    fn volumes_m3(&self, position_m: f64) -> (f64, f64) {
        let a = self.params.piston_area_m2();
        let stroke = self.chamber.params().stroke_m;
        (
            self.params.dead_volume_m3 + a * position_m,
            self.params.dead_volume_m3 + a * (stroke - position_m),
        )
    }

    /// The oil column's highest angular frequency on the piston (rad/s), at the end of
    /// the stroke: √(β_e·A²·(1/V_0 + 1/(V_0 + A·stroke))/m_p).
    pub fn hydraulic_frequency_max_rad_s(&self) -> f64 {
        let p = &self.params;
        let a = p.piston_area_m2();
        let (v_min, v_max) = self.volumes_m3(0.0);
        (p.bulk_modulus_pa * a * a * (1.0 / v_min + 1.0 / v_max) / p.piston_mass_kg).sqrt()
    }

    /// Advances by `dt_s` with the motor commanded at `motor_speed_rad_s` (clamped to ±the
    /// motor's maximum, 0 while locked) and the flywheel turning at
    /// `flywheel_omega_rad_s`; sub-stepped (module docs).
    pub fn step(
        &mut self,
        dt_s: f64,
        motor_speed_rad_s: f64,
        flywheel_omega_rad_s: f64,
    ) -> Result<(), HydraulicsError> {
        time_step(dt_s)?;
        finite_input("motor_speed_rad_s", motor_speed_rad_s)?;
        finite_input("flywheel_omega_rad_s", flywheel_omega_rad_s)?;
        let max = self.params.motor_speed_max_rad_s;
        self.motor_speed_rad_s = if self.locked {
            0.0
        } else {
            motor_speed_rad_s.clamp(-max, max)
        };
        if self.locked {
            self.hold(dt_s);
            return Ok(());
        }
        let n = (dt_s * self.hydraulic_frequency_max_rad_s() / EHA_SUBSTEP_PHASE)
            .ceil()
            .max(1.0);
        self.substeps(n as usize, dt_s / n, flywheel_omega_rad_s);
        Ok(())
    }

    /// The lock's step, exact: the piston is held and the motor off, so with the volumes
    /// fixed V_a·P_a + V_b·P_b is conserved and ΔP = P_a − P_b decays as e^(−λt),
    /// λ = β_e·C_l·(1/V_a + 1/V_b); the leakage dissipates C_l·ΔP₀²·(1 − e^(−2λt))/(2λ),
    /// the compression energy lost. The pressures stay between their values at the start,
    /// so no valve opens.
    fn hold(&mut self, dt_s: f64) {
        self.velocity_m_s = 0.0;
        let p = &self.params;
        let (v_a, v_b) = self.volumes_m3(self.position_m);
        let rate_1_s = p.bulk_modulus_pa * p.leakage_m3_s_pa * (1.0 / v_a + 1.0 / v_b);
        if rate_1_s <= 0.0 {
            return;
        }
        let dp0 = self.pressure_a_pa - self.pressure_b_pa;
        let change = dp0 * (-rate_1_s * dt_s).exp_m1();
        self.pressure_a_pa += change * v_b / (v_a + v_b);
        self.pressure_b_pa -= change * v_a / (v_a + v_b);
        self.energy.leakage_loss_j +=
            -p.leakage_m3_s_pa * dp0 * dp0 * (-2.0 * rate_1_s * dt_s).exp_m1() / (2.0 * rate_1_s);
    }

    /// `n` semi-implicit sub-steps of `h` with the piston free (module docs): the piston's
    /// velocity from the pressure and centrifugal forces with the damping implicit, then
    /// its position (inelastic stops), then the pressures with the new velocity, then the
    /// valves; the energies booked on the way.
    fn substeps(&mut self, n: usize, h: f64, flywheel_omega_rad_s: f64) {
        let p = self.params;
        let a = p.piston_area_m2();
        let m = p.piston_mass_kg;
        let stroke = self.chamber.params().stroke_m;
        let h_over_m = h / m;
        let damping_factor = 1.0 / (1.0 + h * p.piston_damping_n_s_m / m);
        let h_beta = h * p.bulk_modulus_pa;
        let q_pump = p.pump_displacement_m3_rad * self.motor_speed_rad_s;
        let (mut x, mut v) = (self.position_m, self.velocity_m_s);
        let (mut p_a, mut p_b) = (self.pressure_a_pa, self.pressure_b_pa);
        let mut e = self.energy;
        for _ in 0..n {
            let dp = p_a - p_b;
            let pressure_force_n = a * dp;
            let f_cf = self.chamber.centrifugal_force_n(flywheel_omega_rad_s, x);
            v = (v + h_over_m * (pressure_force_n + f_cf)) * damping_factor;
            let x_free = x + h * v;
            let x_stop = x_free.clamp(0.0, stroke);
            if x_stop != x_free {
                // The stop takes the part of the sub-step beyond it: the piston arrives
                // with v and stops, its kinetic energy lost.
                e.end_stop_loss_j += 0.5 * m * v * v;
                v = (x_stop - x) / h;
            }
            e.piston_work_j += pressure_force_n * v * h;
            e.centrifugal_work_j += f_cf * v * h;
            e.damping_loss_j += p.piston_damping_n_s_m * v * v * h;
            x = x_stop;
            let q_leak = p.leakage_m3_s_pa * dp;
            let pump_hydraulic_w = q_pump * dp;
            e.pump_hydraulic_work_j += pump_hydraulic_w * h;
            e.pump_work_j += electrical_power_w(pump_hydraulic_w, p.pump_efficiency) * h;
            e.leakage_loss_j += q_leak * dp * h;
            let (v_a, v_b) = self.volumes_m3(x);
            let q_net = q_pump - a * v - q_leak;
            p_a = valve(&p, &mut e, p_a + h_beta / v_a * q_net, v_a);
            p_b = valve(&p, &mut e, p_b - h_beta / v_b * q_net, v_b);
            if x_stop != x_free {
                v = 0.0;
            }
        }
        self.position_m = x;
        self.velocity_m_s = v;
        self.pressure_a_pa = p_a;
        self.pressure_b_pa = p_b;
        self.energy = e;
    }
}

/// Check valve from the reservoir and relief valve to it, on a chamber of volume
/// `volume_m3` at `pressure_pa`; returns the pressure after them and books their flows.
fn valve(p: &EhaParams, e: &mut EhaEnergy, pressure_pa: f64, volume_m3: f64) -> f64 {
    if pressure_pa < p.reservoir_pressure_pa {
        e.makeup_volume_m3 +=
            (p.reservoir_pressure_pa - pressure_pa) * volume_m3 / p.bulk_modulus_pa;
        p.reservoir_pressure_pa
    } else if pressure_pa > p.relief_pressure_pa {
        let relieved_m3 = (pressure_pa - p.relief_pressure_pa) * volume_m3 / p.bulk_modulus_pa;
        e.relief_loss_j += (p.relief_pressure_pa - p.reservoir_pressure_pa) * relieved_m3;
        p.relief_pressure_pa
    } else {
        pressure_pa
    }
}

// ---------------------------------------------------------------------------------------
// CSM
// ---------------------------------------------------------------------------------------

impl CsmParams {
    /// A_c, one cylinder's bore area (m²).
    pub fn cylinder_area_m2(&self) -> f64 {
        circle_area_m2(self.bore_m)
    }

    /// The net vertical force of the cylinders at displacement z with each pushing
    /// `cylinder_force_n` (N): n·F_cyl·z/√(z² + R²), along z (a negative spring).
    pub fn static_force_n(&self, cylinder_force_n: f64, z_m: f64) -> f64 {
        let r = self.lever_radius_m;
        f64::from(self.cylinder_count) * cylinder_force_n * z_m / (z_m * z_m + r * r).sqrt()
    }

    /// K_add = −n·F_cyl/R (N/m), the small-z stiffness the cylinders add.
    pub fn added_stiffness_n_m(&self, cylinder_force_n: f64) -> f64 {
        -f64::from(self.cylinder_count) * cylinder_force_n / self.lever_radius_m
    }

    /// The cylinder force (N) whose K_add brings ω_n = √((S_b + K_add)/m) to
    /// `omega_target_rad_s`, bounded to [0, F_max]: 0 when the target is at or above the
    /// natural frequency without the CSM (it can only soften).
    pub fn stiffness_for(
        &self,
        omega_target_rad_s: f64,
        mass_total_kg: f64,
        hydrostatic_stiffness_n_m: f64,
    ) -> f64 {
        let k_add =
            omega_target_rad_s * omega_target_rad_s * mass_total_kg - hydrostatic_stiffness_n_m;
        let force = -k_add * self.lever_radius_m / f64::from(self.cylinder_count);
        if force.is_finite() {
            force.clamp(0.0, self.force_max_n)
        } else {
            0.0
        }
    }

    fn check(&self) -> Result<(), HydraulicsError> {
        if self.cylinder_count == 0 {
            return Err(HydraulicsError::Parameter {
                name: "cylinder_count",
                value: 0.0,
                expected: "at least one cylinder",
            });
        }
        positive("lever_radius_m", self.lever_radius_m)?;
        positive("bore_m", self.bore_m)?;
        non_negative("force_max_n", self.force_max_n)?;
        positive("hp_gas_volume_m3", self.hp_gas_volume_m3)?;
        positive("hp_precharge_pa", self.hp_precharge_pa)?;
        positive("lp_gas_volume_m3", self.lp_gas_volume_m3)?;
        positive("lp_precharge_pa", self.lp_precharge_pa)?;
        non_negative("lp_initial_oil_m3", self.lp_initial_oil_m3)?;
        if self.lp_initial_oil_m3 >= self.lp_gas_volume_m3 {
            return Err(HydraulicsError::Parameter {
                name: "lp_initial_oil_m3",
                value: self.lp_initial_oil_m3,
                expected: "less than lp_gas_volume_m3",
            });
        }
        positive("polytropic_index", self.polytropic_index)?;
        positive("pump_flow_max_m3_s", self.pump_flow_max_m3_s)?;
        fraction("pump_efficiency", self.pump_efficiency)?;
        positive(
            "valve_flow_coefficient_m3_s_sqrt_pa",
            self.valve_flow_coefficient_m3_s_sqrt_pa,
        )?;
        positive("valve_laminar_pa", self.valve_laminar_pa)?;
        non_negative("leakage_m3_s_pa", self.leakage_m3_s_pa)?;
        positive("relief_pressure_pa", self.relief_pressure_pa)?;
        non_negative("kp_per_n", self.kp_per_n)?;
        non_negative("ki_per_n_s", self.ki_per_n_s)?;
        non_negative("kd_s_per_n", self.kd_s_per_n)?;
        positive("substep_max_s", self.substep_max_s)?;
        non_negative("force_dead_band_n", self.force_dead_band_n)?;
        non_negative("force_filter_time_s", self.force_filter_time_s)?;
        Ok(())
    }
}

/// A gas accumulator: precharge p_0 at gas volume V_0, oil volume v, P·V_gas^κ = const.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Accumulator {
    gas_volume_m3: f64,
    precharge_pa: f64,
    index: f64,
}

impl Accumulator {
    /// Pressure at oil volume `oil_m3` (Pa). Below zero oil (empty, outside normal use) the
    /// tangent at the precharge continues it, so the state stays bounded.
    fn pressure_pa(&self, oil_m3: f64) -> f64 {
        if oil_m3 >= 0.0 {
            let gas = (self.gas_volume_m3 - oil_m3).max(1e-6 * self.gas_volume_m3);
            self.precharge_pa * (self.gas_volume_m3 / gas).powf(self.index)
        } else {
            self.precharge_pa * (1.0 + self.index * oil_m3 / self.gas_volume_m3).max(0.0)
        }
    }

    /// Oil volume at `pressure_pa` ≥ precharge (m³).
    fn oil_for_pa(&self, pressure_pa: f64) -> f64 {
        if pressure_pa <= self.precharge_pa {
            return 0.0;
        }
        self.gas_volume_m3 * (1.0 - (self.precharge_pa / pressure_pa).powf(1.0 / self.index))
    }
}

/// Cumulative energies of the CSM (J), from its construction.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CsmEnergy {
    /// Electrical energy of the pump (J): the control's consumption.
    pub pump_work_j: f64,
    /// Work of the cylinders on the buoy, ∫ F·ż dt (J).
    pub buoy_work_j: f64,
    /// Throttling loss in the drain valve (J).
    pub valve_loss_j: f64,
    /// Leakage loss of the cylinders' seals (J).
    pub leakage_loss_j: f64,
    /// Relief valve loss (J).
    pub relief_loss_j: f64,
}

/// The control stiffness mechanism (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Csm {
    params: CsmParams,
    hp: Accumulator,
    lp: Accumulator,
    hp_oil_m3: f64,
    lp_oil_m3: f64,
    z_m: f64,
    z_dot_m_s: f64,
    integral_n_s: f64,
    previous_force_n: f64,
    command: f64,
    /// Whether the loop is acting (outside the dead band, until back within a quarter).
    acting: bool,
    /// The measured cylinder force after the loop's first-order filter (N).
    filtered_force_n: f64,
    energy: CsmEnergy,
}

impl Csm {
    /// A CSM at z = 0 whose node is charged so the cylinders push with `initial_force_n`
    /// (clamped to [0, F_max]; the study's initial pressures, MODEL.md §7).
    pub fn new(params: CsmParams, initial_force_n: f64) -> Result<Self, HydraulicsError> {
        params.check()?;
        finite_input("initial_force_n", initial_force_n)?;
        let hp = Accumulator {
            gas_volume_m3: params.hp_gas_volume_m3,
            precharge_pa: params.hp_precharge_pa,
            index: params.polytropic_index,
        };
        let lp = Accumulator {
            gas_volume_m3: params.lp_gas_volume_m3,
            precharge_pa: params.lp_precharge_pa,
            index: params.polytropic_index,
        };
        let lp_pa = lp.pressure_pa(params.lp_initial_oil_m3);
        let force = initial_force_n.clamp(0.0, params.force_max_n);
        let node_pa = lp_pa + force / params.cylinder_area_m2();
        Ok(Self {
            params,
            hp,
            lp,
            hp_oil_m3: hp.oil_for_pa(node_pa),
            lp_oil_m3: params.lp_initial_oil_m3,
            z_m: 0.0,
            z_dot_m_s: 0.0,
            integral_n_s: 0.0,
            previous_force_n: force,
            command: 0.0,
            acting: false,
            filtered_force_n: force,
            energy: CsmEnergy::default(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &CsmParams {
        &self.params
    }

    /// The buoy's displacement and velocity at the start of the next step (the step moves
    /// z at that velocity).
    pub fn set_motion(&mut self, z_m: f64, z_dot_m_s: f64) -> Result<(), HydraulicsError> {
        finite_input("z_m", z_m)?;
        finite_input("z_dot_m_s", z_dot_m_s)?;
        self.z_m = z_m;
        self.z_dot_m_s = z_dot_m_s;
        Ok(())
    }

    /// Displacement z (m).
    pub fn z_m(&self) -> f64 {
        self.z_m
    }

    /// Pressure of the cylinders' node (Pa, absolute).
    pub fn node_pressure_pa(&self) -> f64 {
        self.hp.pressure_pa(self.hp_oil_m3)
    }

    /// Pressure of the low-pressure line (Pa, absolute).
    pub fn low_pressure_pa(&self) -> f64 {
        self.lp.pressure_pa(self.lp_oil_m3)
    }

    /// F_cyl = (P − P_lp)·A_c, each cylinder's force (N).
    pub fn cylinder_force_n(&self) -> f64 {
        (self.node_pressure_pa() - self.low_pressure_pa()) * self.params.cylinder_area_m2()
    }

    /// The net vertical force on the buoy at displacement `z_m` with the present cylinder
    /// force (N), along z.
    pub fn force_n(&self, z_m: f64) -> f64 {
        self.params.static_force_n(self.cylinder_force_n(), z_m)
    }

    /// [`CsmParams::stiffness_for`] with this CSM's parameters.
    pub fn stiffness_for(
        &self,
        omega_target_rad_s: f64,
        mass_total_kg: f64,
        hydrostatic_stiffness_n_m: f64,
    ) -> f64 {
        self.params
            .stiffness_for(omega_target_rad_s, mass_total_kg, hydrostatic_stiffness_n_m)
    }

    /// The controller's last output u ∈ [−1, 1] (> 0 pump, < 0 drain valve).
    pub fn command(&self) -> f64 {
        self.command
    }

    /// Cumulative energies.
    pub fn energy(&self) -> CsmEnergy {
        self.energy
    }

    /// Advances by `dt_s` with the PID realising the cylinder-force `set_point_n`
    /// (clamped to [0, F_max]), in sub-steps of at most `substep_max_s`.
    pub fn step(&mut self, dt_s: f64, set_point_n: f64) -> Result<(), HydraulicsError> {
        time_step(dt_s)?;
        finite_input("set_point_n", set_point_n)?;
        let set_point = set_point_n.clamp(0.0, self.params.force_max_n);
        let n = (dt_s / self.params.substep_max_s).ceil().max(1.0);
        let h = dt_s / n;
        for _ in 0..(n as usize) {
            let (node_pa, low_pa) = (self.node_pressure_pa(), self.low_pressure_pa());
            self.control(
                h,
                set_point,
                (node_pa - low_pa) * self.params.cylinder_area_m2(),
            );
            self.substep(h, node_pa, low_pa);
        }
        Ok(())
    }

    /// Whether the pressure loop is acting (the error left the dead band and has not yet
    /// come back within a quarter of it); pump and drain valve are shut otherwise.
    pub fn acting(&self) -> bool {
        self.acting
    }

    /// PID on the error of the filtered force, derivative on the measurement, integral
    /// frozen while the output saturates in the error's direction; inside the dead band (with hysteresis)
    /// pump and valve are shut and the integral is held. A set-point of zero opens the
    /// drain valve fully (the bypass).
    fn control(&mut self, h: f64, set_point_n: f64, measured_n: f64) {
        let p = &self.params;
        let measured = measured_n;
        self.filtered_force_n = if p.force_filter_time_s > 0.0 {
            self.filtered_force_n
                + (measured - self.filtered_force_n) * (h / (p.force_filter_time_s + h))
        } else {
            measured
        };
        let force = self.filtered_force_n;
        if set_point_n <= 0.0 {
            // No force asked: the drain valve stays open as a bypass and the cylinders
            // float on the LP line (their breathing would otherwise pump the node up
            // through the anti-cavitation valve).
            self.previous_force_n = force;
            self.integral_n_s = 0.0;
            self.acting = false;
            self.command = -1.0;
            return;
        }
        let error = set_point_n - force;
        let derivative = -(force - self.previous_force_n) / h;
        self.previous_force_n = force;
        let band = p.force_dead_band_n;
        if error.abs() > band {
            self.acting = true;
        } else if error.abs() <= 0.25 * band {
            self.acting = band == 0.0;
        }
        if !self.acting {
            self.command = 0.0;
            return;
        }
        let unclamped = p.kp_per_n * error
            + p.ki_per_n_s * (self.integral_n_s + error * h)
            + p.kd_s_per_n * derivative;
        let saturated = (unclamped > 1.0 && error > 0.0) || (unclamped < -1.0 && error < 0.0);
        if !saturated {
            self.integral_n_s += error * h;
        }
        self.command = unclamped.clamp(-1.0, 1.0);
    }

    fn orifice_flow_m3_s(&self, drop_pa: f64) -> f64 {
        let p = &self.params;
        let k = p.valve_flow_coefficient_m3_s_sqrt_pa;
        if drop_pa.abs() < p.valve_laminar_pa {
            k * drop_pa / p.valve_laminar_pa.sqrt()
        } else {
            k * drop_pa.signum() * drop_pa.abs().sqrt()
        }
    }

    fn substep(&mut self, h: f64, node_pa: f64, low_pa: f64) {
        let p = self.params;
        let n = f64::from(p.cylinder_count);
        let a_c = p.cylinder_area_m2();
        let node = node_pa;
        let low = low_pa;
        let r = p.lever_radius_m;
        let length = (self.z_m * self.z_m + r * r).sqrt();
        let length_rate = self.z_m * self.z_dot_m_s / length;
        let q_pump = self.command.max(0.0) * p.pump_flow_max_m3_s;
        let q_drain = if self.command < 0.0 {
            (-self.command) * self.orifice_flow_m3_s(node - low)
        } else {
            0.0
        };
        let q_leak = p.leakage_m3_s_pa * (node - low);
        let q_motion = n * a_c * length_rate;
        self.energy.pump_work_j += q_pump * (node - low) / p.pump_efficiency * h;
        self.energy.valve_loss_j += q_drain * (node - low) * h;
        self.energy.leakage_loss_j += q_leak * (node - low) * h;
        self.energy.buoy_work_j += n * (node - low) * a_c * length_rate * h;
        let to_low = q_drain + q_leak - q_pump;
        self.hp_oil_m3 += h * (q_pump - q_drain - q_leak - q_motion);
        self.lp_oil_m3 += h * to_low;
        self.z_m += h * self.z_dot_m_s;
        self.node_valves();
    }

    /// Anti-cavitation check valve from the LP line into the node, and the node's relief
    /// valve to it.
    fn node_valves(&mut self) {
        let low = self.low_pressure_pa();
        let node = self.node_pressure_pa();
        if node < low {
            let oil = self.hp.oil_for_pa(low);
            self.lp_oil_m3 -= oil - self.hp_oil_m3;
            self.hp_oil_m3 = oil;
        } else if node > self.params.relief_pressure_pa {
            let oil = self.hp.oil_for_pa(self.params.relief_pressure_pa);
            let relieved = self.hp_oil_m3 - oil;
            self.energy.relief_loss_j += (self.params.relief_pressure_pa - low) * relieved;
            self.lp_oil_m3 += relieved;
            self.hp_oil_m3 = oil;
        }
    }
}
