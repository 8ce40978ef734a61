//! The file-shaped structures serde reads a scenario table into: every key optional, no
//! unknown key allowed. Their field lists are the allowed keys (see `keys`), and the
//! `Raw` prefix of their names is relied on when deserialisation messages are reworded.

use serde::Deserialize;

use super::hydro::{DragArea, DragVelocity, FroudeKrylov, Hydrostatics, Radiation};
use super::water::Depth;

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScenario {
    pub(super) simulation: Option<RawSimulation>,
    pub(super) water: Option<RawWater>,
    pub(super) wave: Option<RawWave>,
    pub(super) buoy: Option<RawBuoy>,
    pub(super) hydro: Option<RawHydro>,
    pub(super) pto: Option<RawPto>,
    pub(super) frame: Option<RawFrame>,
    pub(super) control: Option<RawControl>,
    pub(super) sensors: Option<RawSensors>,
    /// Read by `changes.rs` (here for the list of allowed keys).
    #[allow(dead_code)]
    pub(super) changes: Option<serde::de::IgnoredAny>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawControl {
    pub(super) inertia: Option<RawInertiaControl>,
    pub(super) stiffness: Option<RawStiffnessControl>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawStiffnessControl {
    pub(super) mode: Option<super::control::StiffnessMode>,
    pub(super) cylinder_force_n: Option<f64>,
    pub(super) unit: Option<super::hydraulic_params::CsmParams>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawInertiaControl {
    pub(super) enabled: Option<bool>,
    pub(super) mode: Option<super::control::InertiaMode>,
    pub(super) update_interval_s: Option<f64>,
    pub(super) sample_interval_s: Option<f64>,
    pub(super) stroke_margin: Option<f64>,
    pub(super) branch: Option<super::control::HfwBranchPlace>,
    pub(super) pinion_radius_m: Option<f64>,
    pub(super) gear_ratio: Option<f64>,
    pub(super) chamber: Option<super::hydraulic_params::HfwChamberParams>,
    pub(super) eha: Option<super::hydraulic_params::EhaParams>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSimulation {
    pub(super) duration_s: Option<f64>,
    pub(super) dt_s: Option<f64>,
    pub(super) window_s: Option<f64>,
    pub(super) ramp_s: Option<f64>,
    pub(super) output_interval_s: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawWater {
    pub(super) depth_m: Option<Depth>,
    pub(super) density_kg_m3: Option<f64>,
    pub(super) gravity_m_s2: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(super) enum WaveKind {
    Still,
    Regular,
    Irregular,
    Measured,
}

impl WaveKind {
    /// The value as written in a file.
    pub(super) fn name(self) -> &'static str {
        match self {
            WaveKind::Still => "still",
            WaveKind::Regular => "regular",
            WaveKind::Irregular => "irregular",
            WaveKind::Measured => "measured",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(super) enum SpectrumKind {
    PiersonMoskowitz,
    Jonswap,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawWave {
    pub(super) kind: Option<WaveKind>,
    pub(super) height_m: Option<f64>,
    pub(super) period_s: Option<f64>,
    pub(super) frequency_rad_s: Option<f64>,
    pub(super) spectrum: Option<SpectrumKind>,
    pub(super) wind_speed_m_s: Option<f64>,
    pub(super) significant_height_m: Option<f64>,
    pub(super) peak_period_s: Option<f64>,
    pub(super) gamma: Option<f64>,
    pub(super) omega_min_rad_s: Option<f64>,
    pub(super) omega_max_rad_s: Option<f64>,
    pub(super) components: Option<usize>,
    pub(super) seed: Option<u64>,
    pub(super) elevation_csv: Option<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawBuoy {
    pub(super) radius_m: Option<f64>,
    pub(super) mass_kg: Option<f64>,
    pub(super) initial_position_m: Option<f64>,
    pub(super) initial_velocity_m_s: Option<f64>,
    pub(super) drag_coefficient: Option<f64>,
    pub(super) hydro_database: Option<String>,
    pub(super) stroke_m: Option<f64>,
    pub(super) end_stop_stiffness_n_m: Option<f64>,
    pub(super) end_stop_damping_n_s_m: Option<f64>,
    pub(super) mesh: Option<String>,
    pub(super) hull: Option<crate::hydro::hydrostatics::HullShape>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawHydro {
    pub(super) radiation: Option<Radiation>,
    pub(super) hydrostatics: Option<Hydrostatics>,
    pub(super) froude_krylov: Option<FroudeKrylov>,
    pub(super) mesh_dt_s: Option<f64>,
    pub(super) drag_velocity: Option<DragVelocity>,
    pub(super) drag_area: Option<DragArea>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPto {
    pub(super) enabled: Option<bool>,
    pub(super) pinion_radius_m: Option<f64>,
    pub(super) gear_ratio: Option<f64>,
    pub(super) flywheel_inertia_kg_m2: Option<f64>,
    pub(super) initial_flywheel_speed_rad_s: Option<f64>,
    pub(super) load_coefficient: Option<f64>,
    pub(super) backlash_m: Option<f64>,
    pub(super) linear_damping_n_s_m: Option<f64>,
    pub(super) brake: Option<RawBrake>,
    pub(super) friction: Option<RawFriction>,
    pub(super) losses: Option<RawLosses>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLosses {
    pub(super) rack_mesh_efficiency: Option<f64>,
    pub(super) gear_mesh_efficiency: Option<f64>,
    pub(super) clutch_drag_torque_n_m: Option<f64>,
    pub(super) bearing_drag_torque_n_m: Option<f64>,
    pub(super) bearing_viscous_n_m_s_rad: Option<f64>,
    pub(super) guide_friction_coefficient: Option<f64>,
    pub(super) pressure_angle_deg: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawBrake {
    pub(super) breakaway_torque_n_m: Option<f64>,
    pub(super) coulomb_torque_n_m: Option<f64>,
    pub(super) velocity_coefficient_s_rad: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawFriction {
    pub(super) breakaway_force_n: Option<f64>,
    pub(super) coulomb_force_n: Option<f64>,
    pub(super) velocity_coefficient_s_m: Option<f64>,
    pub(super) viscous_coefficient_n_s_m: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawFrame {
    pub(super) tilt_deg: Option<f64>,
    pub(super) tilt_final_deg: Option<f64>,
    pub(super) tilt_ramp_start_s: Option<f64>,
    pub(super) tilt_ramp_end_s: Option<f64>,
    pub(super) urdf: Option<String>,
    pub(super) tilt_servo: Option<bool>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSensors {
    pub(super) seed: Option<u64>,
    pub(super) rate_hz: Option<f64>,
    pub(super) noise: Option<std::collections::BTreeMap<String, f64>>,
}
