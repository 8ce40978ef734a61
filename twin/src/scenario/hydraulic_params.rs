//! The hydraulic plants' parameters (`[control.inertia.chamber]`,
//! `[control.inertia.eha]`, `[control.stiffness.unit]`): plain values with their
//! reasoning and defaults; every key may be given or left to its default. Their checks
//! and the plants are in `control::hydraulics`.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

/// Geometry of the variable-inertia flywheel (module docs: rim channel filled from a
/// plunger on the axis). Defaults give I = 0.0175 → 0.177 kg·m² over the stroke, the
/// study's two flywheel values (MODEL.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HfwChamberParams {
    /// I_empty (kg·m²): carrier disc, channel walls, plunger bore, with all the inertia oil
    /// on the axis. 0.0175, the study's chapter-3 flywheel, so the empty HFW is that
    /// flywheel; a real aluminium carrier of this size would be nearer 0.05 kg·m².
    pub inertia_empty_kg_m2: f64,
    /// ρ (kg/m³): 870, a mineral hydraulic oil (ISO VG 32–46) at 20–40 °C.
    pub oil_density_kg_m3: f64,
    /// r_o (m): 0.30, the outer wall of the rim channel, a 0.6 m wheel like the buoy's
    /// diameter; the oil mass needed for 0.16 kg·m² falls as 1/r_o².
    pub ring_outer_radius_m: f64,
    /// r_i (m): 0.26, the inner wall; the channel (π·w·(r_o² − r_i²) = 2.8 L) holds the
    /// plunger's full displacement (2.26 L) with margin.
    pub ring_inner_radius_m: f64,
    /// w (m): 0.04, the channel's axial width.
    pub ring_width_m: f64,
    /// Plunger bore (m): 0.12; with the stroke it displaces the 2.26 L (1.97 kg) of oil that
    /// adds 0.16 kg·m² at the rim.
    pub plunger_bore_m: f64,
    /// Stroke (m): 0.20, an axial cylinder along the output shaft.
    pub stroke_m: f64,
}

impl Default for HfwChamberParams {
    fn default() -> Self {
        Self {
            inertia_empty_kg_m2: 0.0175,
            oil_density_kg_m3: 870.0,
            ring_outer_radius_m: 0.30,
            ring_inner_radius_m: 0.26,
            ring_width_m: 0.04,
            plunger_bore_m: 0.12,
            stroke_m: 0.20,
        }
    }
}

/// Parameters of the electro-hydrostatic actuator (values typical of a lab EHA).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EhaParams {
    /// D_p (m³/rad): 1 cm³/rev, the smallest common external-gear pump; 3 L/min at 3000 rpm.
    pub pump_displacement_m3_rad: f64,
    /// ω_m,max (rad/s): 3000 rpm, a servo motor's rated speed; commands are clamped to ±this.
    pub motor_speed_max_rad_s: f64,
    /// η_pump: 0.85, overall (volumetric × mechanical) of a small gear pump and its drive.
    pub pump_efficiency: f64,
    /// β_e (Pa): 1.2 GPa, oil (≈ 1.6 GPa) softened by hoses and a little entrained air.
    pub bulk_modulus_pa: f64,
    /// C_l (m³/(s·Pa)): 1e-12, internal leakage across the piston seal (0.3 L/min at 50 bar).
    pub leakage_m3_s_pa: f64,
    /// Piston bore (m): 0.040; with the 20 mm rod an annulus of 9.4 cm², so the full pump
    /// flow moves the piston at 53 mm/s (the stroke in ≈ 4 s) and 50 bar holds the
    /// centrifugal load up to a flywheel speed of ≈ 100 rad/s.
    pub piston_bore_m: f64,
    /// Rod diameter (m): 0.020, on both sides (a symmetric cylinder, so the fixed pump's
    /// flows balance).
    pub rod_diameter_m: f64,
    /// V_0 (m³): 0.1 L per chamber at the end of its stroke: ports, hoses, rotary union.
    pub dead_volume_m3: f64,
    /// m_p (kg): 3, piston, rods and plunger (≈ 1.5 kg) plus the inertia oil that moves with
    /// the plunger in its bore.
    pub piston_mass_kg: f64,
    /// c_p (N·s/m): 1500, seal friction and the passages' flow loss, linearised (≈ 80 N at
    /// full speed).
    pub piston_damping_n_s_m: f64,
    /// p_res (Pa, absolute): 2 bar, a boosted reservoir keeping the suction side above
    /// cavitation.
    pub reservoir_pressure_pa: f64,
    /// p_relief (Pa, absolute): 50 bar, a cross-port relief for the small pump.
    pub relief_pressure_pa: f64,
}

impl Default for EhaParams {
    fn default() -> Self {
        Self {
            pump_displacement_m3_rad: 1.0e-6 / (2.0 * PI),
            motor_speed_max_rad_s: 3000.0 * 2.0 * PI / 60.0,
            pump_efficiency: 0.85,
            bulk_modulus_pa: 1.2e9,
            leakage_m3_s_pa: 1.0e-12,
            piston_bore_m: 0.040,
            rod_diameter_m: 0.020,
            dead_volume_m3: 1.0e-4,
            piston_mass_kg: 3.0,
            piston_damping_n_s_m: 1500.0,
            reservoir_pressure_pa: 2.0e5,
            relief_pressure_pa: 50.0e5,
        }
    }
}

/// Parameters of the control stiffness mechanism and its pressure unit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CsmParams {
    /// n: 4 cylinders, two opposed pairs (MODEL.md §7).
    pub cylinder_count: u32,
    /// R (m): 0.6, the horizontal span of each cylinder's axis at z = 0, the buoy's radius
    /// as in the study's force law.
    pub lever_radius_m: f64,
    /// Cylinder bore (m): 0.05 (MODEL.md §7); A_c = 19.6 cm².
    pub bore_m: f64,
    /// F_max (N): 4000, the largest cylinder-force set-point (20 bar over the low-pressure
    /// line), the study quotes up to 1000 N; K_add = −26.7 kN/m at this force, more than any
    /// S_b of the hemisphere, so the bound never limits a feasible target.
    pub force_max_n: f64,
    /// HP accumulator gas volume at precharge (m³): 1.5 L; it holds 1.1–1.2 L of oil at
    /// 12–23 bar, and the cylinders' breathing (≈ 16 mL at ±0.05 m of heave) moves the
    /// node's pressure by a few per cent.
    pub hp_gas_volume_m3: f64,
    /// HP precharge (Pa, absolute): 2 bar, below the LP precharge, so the node (never below
    /// the LP line) always keeps oil in its accumulator.
    pub hp_precharge_pa: f64,
    /// LP accumulator gas volume at precharge (m³): 4 L, the closed circuit's reservoir
    /// inside the buoy (0.45 m³), large enough to give the HP side its oil.
    pub lp_gas_volume_m3: f64,
    /// LP precharge (Pa, absolute): 2.1 bar.
    pub lp_precharge_pa: f64,
    /// Oil in the LP accumulator at the start (m³): 1.5 L (4.1 bar; ≈ 3 bar once the node
    /// is at the largest force).
    pub lp_initial_oil_m3: f64,
    /// κ: 1.4, nitrogen compressed faster than it exchanges heat (wave periods of seconds).
    pub polytropic_index: f64,
    /// Pump flow at full command (m³/s): 4 cm³/rev at 3000 rpm = 12 L/min.
    pub pump_flow_max_m3_s: f64,
    /// η_pump: 0.85.
    pub pump_efficiency: f64,
    /// K_v (m³/(s·√Pa)): 3e-7, the drain valve fully open: 18 L/min at 10 bar (a size-6
    /// proportional valve), enough to take the cylinders' breathing at 5 bar.
    pub valve_flow_coefficient_m3_s_sqrt_pa: f64,
    /// Pressure drop below which the drain orifice flow is laminar (Pa): 0.1 bar (keeps the
    /// flow law's slope finite at zero drop).
    pub valve_laminar_pa: f64,
    /// Leakage of the cylinders' seals to the LP line (m³/(s·Pa)): 1e-12.
    pub leakage_m3_s_pa: f64,
    /// Relief on the node (Pa, absolute): 50 bar.
    pub relief_pressure_pa: f64,
    /// K_P (1/N): 0.001, a closed-loop bandwidth ≈ 1 rad/s at 9 bar (higher at higher
    /// pressure, the gas being stiffer): the loop holds the force's mean over the waves
    /// and leaves the breathing at twice the wave frequency (5–8 rad/s) to the
    /// accumulator; its phase lag with the measurement filter is ≈ 30°.
    pub kp_per_n: f64,
    /// K_I (1/(N·s)): 2e-4, removes the steady error of the leakage (zero at 0.2 rad/s).
    pub ki_per_n_s: f64,
    /// K_D (s/N): 0, the loop is first-order (an integrating accumulator).
    pub kd_s_per_n: f64,
    /// Longest hydraulic sub-step (s): 2 ms, the pressure loop's sampling (500 Hz, far above
    /// its ≈ 1 rad/s bandwidth); the node's fastest time constant, the HP gas through the
    /// open drain valve, is ≈ 0.3 s, so the explicit sub-step is stable with a wide margin.
    pub substep_max_s: f64,
    /// Dead band of the pressure loop (N of cylinder force): 60. Inside it pump and drain
    /// valve stay shut and the HP accumulator holds the force; the loop acts again when the
    /// error leaves the band and stops when it is back within a quarter of it. The
    /// cylinders' breathing at twice the wave frequency swings the force by a few per cent
    /// (±20–40 N at 500–1000 N); a loop that chases it pumps oil up and drains it again
    /// every half period, spending more than the softening gains. 0 is a plain PID.
    pub force_dead_band_n: f64,
    /// Time constant of the first-order filter on the measured cylinder force (s): 0.5,
    /// which takes the breathing (5–8 rad/s) down to a quarter before the loop sees it.
    /// 0 measures the force as it is.
    pub force_filter_time_s: f64,
}

impl Default for CsmParams {
    fn default() -> Self {
        Self {
            cylinder_count: 4,
            lever_radius_m: 0.6,
            bore_m: 0.05,
            force_max_n: 4000.0,
            hp_gas_volume_m3: 1.5e-3,
            hp_precharge_pa: 2.0e5,
            lp_gas_volume_m3: 4.0e-3,
            lp_precharge_pa: 2.1e5,
            lp_initial_oil_m3: 1.5e-3,
            polytropic_index: 1.4,
            pump_flow_max_m3_s: 12.0e-3 / 60.0,
            pump_efficiency: 0.85,
            valve_flow_coefficient_m3_s_sqrt_pa: 3.0e-7,
            valve_laminar_pa: 1.0e4,
            leakage_m3_s_pa: 1.0e-12,
            relief_pressure_pa: 50.0e5,
            kp_per_n: 0.001,
            ki_per_n_s: 2.0e-4,
            kd_s_per_n: 0.0,
            substep_max_s: 2.0e-3,
            force_dead_band_n: 60.0,
            force_filter_time_s: 0.5,
        }
    }
}
