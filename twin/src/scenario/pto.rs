//! The mechanical power take-off (`[pto]`, `[pto.brake]`, `[pto.friction]`).

use serde::Serialize;

use super::ctx::{non_negative, positive, Ctx};
use super::raw::{RawLosses, RawPto};
use super::Result;

/// The mechanical power take-off (`[pto]`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pto {
    /// Whether the PTO is connected (default true).
    pub enabled: bool,
    /// Pinion pitch radius r_p, m (> 0, default 0.05).
    pub pinion_radius_m: f64,
    /// Gear ratio k_g of the BRMC (> 0, default 4).
    pub gear_ratio: f64,
    /// Flywheel inertia I_fl, kg·m² (> 0, default 0.0175).
    pub flywheel_inertia_kg_m2: f64,
    /// Speed θ̇ of the flywheel (output shaft) at the start, rad/s (≥ 0, default 0): a
    /// spin-down starts from it with the clutches over-running a buoy at rest.
    pub initial_flywheel_speed_rad_s: f64,
    /// Resistive load coefficient R_u of the brake, N·m·s/rad (≥ 0, default 0.1).
    pub load_coefficient: f64,
    /// Gear backlash along the rack, m (≥ 0, default 0; used by the multibody model).
    pub backlash_m: f64,
    /// When given, an ideal linear damper F = −c·l̇ with this c, N·s/m (≥ 0), replaces
    /// the BRMC and its brake (for benchmarks); default none.
    pub linear_damping_n_s_m: Option<f64>,
    /// MR brake friction law (3.16).
    pub brake: Brake,
    /// Shaft friction law (3.17).
    pub friction: Friction,
    /// The mechanism's losses besides (3.16)–(3.17) (`[pto.losses]`; none by default).
    pub losses: Losses,
}

impl Default for Pto {
    fn default() -> Self {
        Self {
            enabled: true,
            pinion_radius_m: 0.05,
            gear_ratio: 4.0,
            flywheel_inertia_kg_m2: 0.0175,
            initial_flywheel_speed_rad_s: 0.0,
            load_coefficient: 0.1,
            backlash_m: 0.0,
            linear_damping_n_s_m: None,
            brake: Brake::default(),
            friction: Friction::default(),
            losses: Losses::default(),
        }
    }
}

/// Losses of the mechanism that the study's lumped laws (3.16)–(3.17) leave out
/// (`[pto.losses]`). Every one defaults to "no loss", so a scenario without the table
/// runs the study's model. Plausible ranges are in ARCHITECTURE.md ("Losses").
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Losses {
    /// Efficiency of a rack–pinion mesh while it transmits power, in (0, 1] (default 1).
    pub rack_mesh_efficiency: f64,
    /// Efficiency of a drive gear–driven gear mesh, in (0, 1] (default 1).
    pub gear_mesh_efficiency: f64,
    /// Drag torque of a one-way clutch while it over-runs, N·m (≥ 0, default 0).
    pub clutch_drag_torque_n_m: f64,
    /// Constant drag torque of the output shaft's bearings while it turns, N·m (≥ 0).
    pub bearing_drag_torque_n_m: f64,
    /// Viscous drag of the output shaft's bearings and seals, N·m·s/rad (≥ 0).
    pub bearing_viscous_n_m_s_rad: f64,
    /// Coulomb coefficient of the shaft's linear bearings on the side load, in [0, 1]
    /// (default 0).
    pub guide_friction_coefficient: f64,
    /// Pressure angle of the rack's teeth, degrees in [0, 45) (default 20): the rack's
    /// separating force is tan(α) times its mesh force.
    pub pressure_angle_deg: f64,
}

impl Default for Losses {
    fn default() -> Self {
        Self {
            rack_mesh_efficiency: 1.0,
            gear_mesh_efficiency: 1.0,
            clutch_drag_torque_n_m: 0.0,
            bearing_drag_torque_n_m: 0.0,
            bearing_viscous_n_m_s_rad: 0.0,
            guide_friction_coefficient: 0.0,
            pressure_angle_deg: 20.0,
        }
    }
}

/// A value in [lo, hi] (`hi_open`: [lo, hi)), or an error naming the key and the range.
fn in_range(
    ctx: &Ctx,
    key: &str,
    v: f64,
    [lo, hi]: [f64; 2],
    lo_open: bool,
    hi_open: bool,
    what: &str,
) -> Result<f64> {
    let above = if lo_open { v > lo } else { v >= lo };
    let below = if hi_open { v < hi } else { v <= hi };
    if v.is_finite() && above && below {
        return Ok(v);
    }
    let (l, r) = (
        if lo_open { "(" } else { "[" },
        if hi_open { ")" } else { "]" },
    );
    Err(ctx.err(key, format!("expected {what} in {l}{lo}, {hi}{r}; got {v}")))
}

fn build_losses(ctx: &Ctx, raw: RawLosses) -> Result<Losses> {
    let d = Losses::default();
    let efficiency = |key: &str, v: Option<f64>, dv: f64| {
        in_range(
            ctx,
            key,
            v.unwrap_or(dv),
            [0.0, 1.0],
            true,
            false,
            "an efficiency",
        )
    };
    Ok(Losses {
        rack_mesh_efficiency: efficiency(
            "pto.losses.rack_mesh_efficiency",
            raw.rack_mesh_efficiency,
            d.rack_mesh_efficiency,
        )?,
        gear_mesh_efficiency: efficiency(
            "pto.losses.gear_mesh_efficiency",
            raw.gear_mesh_efficiency,
            d.gear_mesh_efficiency,
        )?,
        clutch_drag_torque_n_m: non_negative(
            ctx,
            "pto.losses.clutch_drag_torque_n_m",
            raw.clutch_drag_torque_n_m
                .unwrap_or(d.clutch_drag_torque_n_m),
            "the over-running drag torque of a clutch in N·m",
        )?,
        bearing_drag_torque_n_m: non_negative(
            ctx,
            "pto.losses.bearing_drag_torque_n_m",
            raw.bearing_drag_torque_n_m
                .unwrap_or(d.bearing_drag_torque_n_m),
            "the output shaft's bearing drag torque in N·m",
        )?,
        bearing_viscous_n_m_s_rad: non_negative(
            ctx,
            "pto.losses.bearing_viscous_n_m_s_rad",
            raw.bearing_viscous_n_m_s_rad
                .unwrap_or(d.bearing_viscous_n_m_s_rad),
            "the output shaft's viscous bearing drag in N·m·s/rad",
        )?,
        guide_friction_coefficient: in_range(
            ctx,
            "pto.losses.guide_friction_coefficient",
            raw.guide_friction_coefficient
                .unwrap_or(d.guide_friction_coefficient),
            [0.0, 1.0],
            false,
            false,
            "a friction coefficient",
        )?,
        pressure_angle_deg: in_range(
            ctx,
            "pto.losses.pressure_angle_deg",
            raw.pressure_angle_deg.unwrap_or(d.pressure_angle_deg),
            [0.0, 45.0],
            false,
            true,
            "a pressure angle in degrees",
        )?,
    })
}

/// MR brake law (3.16) (`[pto.brake]`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Brake {
    /// Break-away torque T_br, N·m (≥ 0, default 0.15).
    pub breakaway_torque_n_m: f64,
    /// Coulomb torque T_c, N·m (≥ 0, default 0.11).
    pub coulomb_torque_n_m: f64,
    /// Velocity coefficient c_vt, s/rad (≥ 0, default 10).
    pub velocity_coefficient_s_rad: f64,
}

impl Default for Brake {
    fn default() -> Self {
        Self {
            breakaway_torque_n_m: 0.15,
            coulomb_torque_n_m: 0.11,
            velocity_coefficient_s_rad: 10.0,
        }
    }
}

/// Shaft friction law (3.17) (`[pto.friction]`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Friction {
    /// Break-away force F_br, N (≥ 0, default 30.55).
    pub breakaway_force_n: f64,
    /// Coulomb force F_c, N (≥ 0, default 22.51).
    pub coulomb_force_n: f64,
    /// Velocity coefficient c_vf, s/m (≥ 0, default 10).
    pub velocity_coefficient_s_m: f64,
    /// Viscous coefficient f_v, N·s/m (≥ 0, default 0.01).
    pub viscous_coefficient_n_s_m: f64,
}

impl Default for Friction {
    fn default() -> Self {
        Self {
            breakaway_force_n: 30.55,
            coulomb_force_n: 22.51,
            velocity_coefficient_s_m: 10.0,
            viscous_coefficient_n_s_m: 0.01,
        }
    }
}

pub(super) fn build_pto(ctx: &Ctx, raw: RawPto) -> Result<Pto> {
    let d = Pto::default();
    let brake = raw.brake.unwrap_or_default();
    let friction = raw.friction.unwrap_or_default();
    let losses = build_losses(ctx, raw.losses.unwrap_or_default())?;
    Ok(Pto {
        enabled: raw.enabled.unwrap_or(d.enabled),
        pinion_radius_m: positive(
            ctx,
            "pto.pinion_radius_m",
            raw.pinion_radius_m.unwrap_or(d.pinion_radius_m),
            "the pinion pitch radius in m",
        )?,
        gear_ratio: positive(
            ctx,
            "pto.gear_ratio",
            raw.gear_ratio.unwrap_or(d.gear_ratio),
            "the gear ratio",
        )?,
        flywheel_inertia_kg_m2: positive(
            ctx,
            "pto.flywheel_inertia_kg_m2",
            raw.flywheel_inertia_kg_m2
                .unwrap_or(d.flywheel_inertia_kg_m2),
            "the flywheel inertia in kg·m²",
        )?,
        initial_flywheel_speed_rad_s: non_negative(
            ctx,
            "pto.initial_flywheel_speed_rad_s",
            raw.initial_flywheel_speed_rad_s
                .unwrap_or(d.initial_flywheel_speed_rad_s),
            "the flywheel's initial speed in rad/s (the output shaft turns one way only)",
        )?,
        load_coefficient: non_negative(
            ctx,
            "pto.load_coefficient",
            raw.load_coefficient.unwrap_or(d.load_coefficient),
            "the load coefficient R_u in N·m·s/rad",
        )?,
        backlash_m: non_negative(
            ctx,
            "pto.backlash_m",
            raw.backlash_m.unwrap_or(d.backlash_m),
            "the gear backlash in m",
        )?,
        linear_damping_n_s_m: raw
            .linear_damping_n_s_m
            .map(|c| {
                non_negative(
                    ctx,
                    "pto.linear_damping_n_s_m",
                    c,
                    "the linear damper coefficient in N·s/m",
                )
            })
            .transpose()?,
        brake: Brake {
            breakaway_torque_n_m: non_negative(
                ctx,
                "pto.brake.breakaway_torque_n_m",
                brake
                    .breakaway_torque_n_m
                    .unwrap_or(d.brake.breakaway_torque_n_m),
                "the brake break-away torque in N·m",
            )?,
            coulomb_torque_n_m: non_negative(
                ctx,
                "pto.brake.coulomb_torque_n_m",
                brake
                    .coulomb_torque_n_m
                    .unwrap_or(d.brake.coulomb_torque_n_m),
                "the brake Coulomb torque in N·m",
            )?,
            velocity_coefficient_s_rad: non_negative(
                ctx,
                "pto.brake.velocity_coefficient_s_rad",
                brake
                    .velocity_coefficient_s_rad
                    .unwrap_or(d.brake.velocity_coefficient_s_rad),
                "the brake velocity coefficient in s/rad",
            )?,
        },
        friction: Friction {
            breakaway_force_n: non_negative(
                ctx,
                "pto.friction.breakaway_force_n",
                friction
                    .breakaway_force_n
                    .unwrap_or(d.friction.breakaway_force_n),
                "the shaft break-away force in N",
            )?,
            coulomb_force_n: non_negative(
                ctx,
                "pto.friction.coulomb_force_n",
                friction
                    .coulomb_force_n
                    .unwrap_or(d.friction.coulomb_force_n),
                "the shaft Coulomb force in N",
            )?,
            velocity_coefficient_s_m: non_negative(
                ctx,
                "pto.friction.velocity_coefficient_s_m",
                friction
                    .velocity_coefficient_s_m
                    .unwrap_or(d.friction.velocity_coefficient_s_m),
                "the shaft friction velocity coefficient in s/m",
            )?,
            viscous_coefficient_n_s_m: non_negative(
                ctx,
                "pto.friction.viscous_coefficient_n_s_m",
                friction
                    .viscous_coefficient_n_s_m
                    .unwrap_or(d.friction.viscous_coefficient_n_s_m),
                "the shaft viscous coefficient in N·s/m",
            )?,
        },
        losses,
    })
}
