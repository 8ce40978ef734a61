//! The signal table: every quantity a run emits at each output sample, with its unit,
//! its meaning and whether it is continuous or discrete. The [`Sample`] struct, the
//! timeseries.csv header, the MCAP JSON Schema, `wec inspect` and the renderer's HUD all
//! take their names from [`SIGNALS`]; adding a signal is one line of the table below.

use serde::Serialize;

use crate::pose::JointValues;

/// Whether a signal varies continuously or takes a few discrete values (flags, modes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SignalKind {
    /// A physical quantity.
    Continuous,
    /// A flag or a mode (written as an integer).
    Discrete,
}

/// One row of the signal table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Signal {
    /// Name, with its unit as a suffix (`buoy_velocity_m_s`): the CSV column and the
    /// field of [`Sample`].
    pub name: &'static str,
    /// Unit as printed (`m/s`, `N·m`, `1` for flags).
    pub unit: &'static str,
    /// Continuous or discrete.
    pub kind: SignalKind,
    /// What it is.
    pub description: &'static str,
}

/// A value a [`Sample`] field can hold, and its conversion to and from the f64 of a
/// table row.
pub trait SignalValue: Copy {
    /// As a number.
    fn to_f64(self) -> f64;
    /// From a number (flags: non-zero is 1; directions: the sign).
    fn from_f64(v: f64) -> Self;
}

impl SignalValue for f64 {
    fn to_f64(self) -> f64 {
        self
    }
    fn from_f64(v: f64) -> Self {
        v
    }
}

impl SignalValue for u8 {
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    fn from_f64(v: f64) -> Self {
        u8::from(v != 0.0)
    }
}

impl SignalValue for i8 {
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    fn from_f64(v: f64) -> Self {
        v.signum() as i8 * i8::from(v != 0.0)
    }
}

macro_rules! signal_table {
    ($( $name:ident : $ty:ty, $unit:literal, $kind:ident, $what:literal; )*) => {
        /// One output sample of a run: a row of timeseries.csv, in [`SIGNALS`] order.
        #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
        pub struct Sample {
            $(
                #[doc = $what]
                pub $name: $ty,
            )*
        }

        /// Number of signals.
        pub const SIGNAL_COUNT: usize = [$(stringify!($name)),*].len();

        /// The signal table, in column order.
        pub const SIGNALS: [Signal; SIGNAL_COUNT] = [
            $(
                Signal {
                    name: stringify!($name),
                    unit: $unit,
                    kind: SignalKind::$kind,
                    description: $what,
                },
            )*
        ];

        /// The signal names, in column order (the timeseries.csv header).
        pub const SAMPLE_COLUMNS: [&str; SIGNAL_COUNT] = [$(stringify!($name)),*];

        impl Sample {
            /// The values in [`SIGNALS`] order.
            pub fn values(&self) -> [f64; SIGNAL_COUNT] {
                [$(SignalValue::to_f64(self.$name)),*]
            }

            /// Rebuilds a sample from a row of values in [`SIGNALS`] order.
            pub fn from_values(v: &[f64; SIGNAL_COUNT]) -> Self {
                let mut it = v.iter().copied();
                Sample {
                    $($name: SignalValue::from_f64(it.next().unwrap_or(0.0)),)*
                }
            }
        }
    };
}

signal_table! {
    time_s: f64, "s", Continuous, "simulation time";
    wave_elevation_m: f64, "m", Continuous, "wave elevation at the buoy's mean position";
    buoy_position_m: f64, "m", Continuous, "buoy displacement along the shaft from static equilibrium";
    buoy_velocity_m_s: f64, "m/s", Continuous, "buoy velocity along the shaft";
    flywheel_speed_rad_s: f64, "rad/s", Continuous, "flywheel (output shaft) speed";
    input_speed_rad_s: f64, "rad/s", Continuous, "speed the input side imposes on the output shaft, k_g·|l̇|/r_p";
    clutch_engaged: u8, "1", Discrete, "1 when a clutch is engaged, else 0";
    brake_torque_n_m: f64, "N·m", Continuous, "MR brake torque";
    pto_force_n: f64, "N", Continuous, "PTO force on the shaft (load + friction)";
    excitation_force_n: f64, "N", Continuous, "wave excitation force along the shaft";
    radiation_force_n: f64, "N", Continuous, "radiation force along the shaft (without the added-mass term)";
    generated_power_w: f64, "W", Continuous, "generated power T_u·θ̇";
    clutch_direction: i8, "1", Discrete, "+1 up-stroke clutch engaged, −1 down-stroke clutch, 0 free";
    hydrostatic_force_n: f64, "N", Continuous, "hydrostatic force (buoyancy − weight) along the shaft";
    drag_force_n: f64, "N", Continuous, "viscous drag along the shaft";
    friction_force_n: f64, "N", Continuous, "shaft friction";
    clutch_torque_n_m: f64, "N·m", Continuous, "torque through the engaged clutch";
    flywheel_angle_rad: f64, "rad", Continuous, "flywheel angle";
    shaft_stuck: u8, "1", Discrete, "1 while stiction holds the shaft, else 0";
    heave_m: f64, "m", Continuous, "heave displacement";
    surge_m: f64, "m", Continuous, "surge displacement";
    generated_energy_j: f64, "J", Continuous, "generated energy since t = 0";
    frame_tilt_rad: f64, "rad", Continuous, "frame tilt β about +y (joint tilt)";
    pinion_up_angle_rad: f64, "rad", Continuous, "up-stroke pinion angle (joint pinion_up_joint)";
    pinion_down_angle_rad: f64, "rad", Continuous, "down-stroke pinion angle (joint pinion_down_joint)";
    drive_gear_up_angle_rad: f64, "rad", Continuous, "up-stroke drive gear angle (joint drive_gear_up_joint)";
    drive_gear_down_angle_rad: f64, "rad", Continuous, "down-stroke drive gear angle (joint drive_gear_down_joint)";
    output_angle_rad: f64, "rad", Continuous, "output shaft angle (joint output_joint)";
    side_load_n: f64, "N", Continuous, "force across the shaft that its linear bearings carry (in the tilt plane, + along the frame's x)";
    guide_friction_force_n: f64, "N", Continuous, "friction of the shaft's linear bearings, μ_g·(|N_lower| + |N_upper|) against the motion";
    identified_frequency_rad_s: f64, "rad/s", Continuous, "wave frequency the controller identified from the buoy's motion (0 before it has one)";
    desired_mass_kg: f64, "kg", Continuous, "supplementary mass the inertia controller asks for (reflected at the rack)";
    supplementary_mass_kg: f64, "kg", Continuous, "the HFW's inertia reflected at the rack: I_hfw·(k_h/r_h)² on its rack branch (in every phase), I_fl·(k_g/r_p)² on the output shaft (while a clutch is engaged)";
    hfw_piston_position_m: f64, "m", Continuous, "piston of the variable-inertia flywheel's chamber";
    hfw_motor_speed_rad_s: f64, "rad/s", Continuous, "speed of the EHA's servo motor";
    hfw_fill_fraction: f64, "1", Continuous, "fill of the variable-inertia flywheel's rim channel (piston position over its stroke)";
    hfw_pressure_a_pa: f64, "Pa", Continuous, "EHA chamber A pressure (absolute; A pushes the oil into the rim)";
    hfw_pressure_b_pa: f64, "Pa", Continuous, "EHA chamber B pressure (absolute)";
    hfw_locked: u8, "1", Discrete, "1 while the EHA's lock holds the piston (motor off, ports shut)";
    control_energy_j: f64, "J", Continuous, "energy the controllers drew (pump work) since t = 0";
    csm_cylinder_force_n: f64, "N", Continuous, "force along each cylinder of the control stiffness mechanism";
    csm_force_n: f64, "N", Continuous, "net vertical force of the control stiffness mechanism on the buoy";
    csm_set_point_n: f64, "N", Continuous, "cylinder force the stiffness controller asks for";
    csm_node_pressure_pa: f64, "Pa", Continuous, "pressure of the cylinders' node and HP accumulator (absolute)";
    csm_low_pressure_pa: f64, "Pa", Continuous, "pressure of the low-pressure line and accumulator (absolute)";
    csm_command_fraction: f64, "1", Continuous, "pressure loop output: > 0 pump flow fraction, < 0 drain valve opening, 0 shut";
    end_stop_force_n: f64, "N", Continuous, "force of the shaft's end-stops on the buoy along the shaft (0 inside the stroke)";
    hfw_speed_rad_s: f64, "rad/s", Continuous, "speed of the variable-inertia flywheel's chamber on its rack branch (turns both ways; 0 without the branch)";
    hfw_pinion_angle_rad: f64, "rad", Continuous, "HFW pinion angle (joint hfw_pinion_joint)";
    hfw_chamber_angle_rad: f64, "rad", Continuous, "HFW chamber angle (joint hfw_chamber_joint)";
    bushing_lower_n: f64, "N", Continuous, "reaction of the shaft guide's lower bushing on the shaft (+ along the frame's x; 0 without bushings in the URDF)";
    bushing_upper_n: f64, "N", Continuous, "reaction of the shaft guide's upper bushing on the shaft (+ along the frame's x)";
    load_coefficient_n_m_s_rad: f64, "N·m·s/rad", Continuous, "the brake's load coefficient R_u (its actuator's value; 0 without a brake)";
}

impl Sample {
    /// The mechanism's joint coordinates at this sample (link poses follow from them and
    /// the URDF).
    pub fn joints(&self) -> JointValues {
        JointValues {
            tilt_rad: self.frame_tilt_rad,
            shaft_m: self.buoy_position_m,
            pinion_up_rad: self.pinion_up_angle_rad,
            pinion_down_rad: self.pinion_down_angle_rad,
            drive_gear_up_rad: self.drive_gear_up_angle_rad,
            drive_gear_down_rad: self.drive_gear_down_angle_rad,
            output_rad: self.output_angle_rad,
            hfw_pinion_rad: self.hfw_pinion_angle_rad,
            hfw_chamber_rad: self.hfw_chamber_angle_rad,
        }
    }

    /// Sets the joint-coordinate signals (the shaft coordinate is `buoy_position_m`).
    pub fn set_joints(&mut self, j: &JointValues) {
        self.frame_tilt_rad = j.tilt_rad;
        self.pinion_up_angle_rad = j.pinion_up_rad;
        self.pinion_down_angle_rad = j.pinion_down_rad;
        self.drive_gear_up_angle_rad = j.drive_gear_up_rad;
        self.drive_gear_down_angle_rad = j.drive_gear_down_rad;
        self.output_angle_rad = j.output_rad;
        self.hfw_pinion_angle_rad = j.hfw_pinion_rad;
        self.hfw_chamber_angle_rad = j.hfw_chamber_rad;
    }

    /// A signal's value by name.
    pub fn get(&self, name: &str) -> Option<f64> {
        let k = SIGNALS.iter().position(|s| s.name == name)?;
        Some(self.values()[k])
    }
}

/// A signal of the table by name.
pub fn signal(name: &str) -> Option<&'static Signal> {
    SIGNALS.iter().find(|s| s.name == name)
}

/// What happened in the mechanism at one instant (models with a mechanism: the
/// multibody twin). Written as mechanism.csv, columns [`MECHANISM_SIGNALS`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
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

/// The columns of mechanism.csv after `time_s`, with the field each comes from.
pub const MECHANISM_SIGNALS: [Signal; 10] = {
    const fn s(name: &'static str, unit: &'static str, description: &'static str) -> Signal {
        Signal {
            name,
            unit,
            kind: SignalKind::Continuous,
            description,
        }
    }
    [
        s(
            "rack_mesh_up_force_n",
            "N",
            "up-stroke rack–pinion mesh force",
        ),
        s(
            "rack_mesh_down_force_n",
            "N",
            "down-stroke rack–pinion mesh force",
        ),
        s(
            "gear_mesh_up_force_n",
            "N",
            "up-stroke drive gear–driven gear mesh force",
        ),
        s(
            "gear_mesh_down_force_n",
            "N",
            "down-stroke drive gear–driven gear mesh force",
        ),
        s(
            "backlash_gap_up_m",
            "m",
            "position in the up-stroke rack mesh's backlash (±b/2 at contact)",
        ),
        s(
            "backlash_gap_down_m",
            "m",
            "position in the down-stroke rack mesh's backlash",
        ),
        s(
            "clutch_up_torque_n_m",
            "N·m",
            "up-stroke one-way clutch torque",
        ),
        s(
            "clutch_down_torque_n_m",
            "N·m",
            "down-stroke one-way clutch torque",
        ),
        s(
            "actuator_torque_n_m",
            "N·m",
            "tilt actuator torque about the tilt axis",
        ),
        s("frame_tilt_rad", "rad", "frame tilt"),
    ]
};

impl MechanismState {
    /// The values in [`MECHANISM_SIGNALS`] order.
    pub fn values(&self) -> [f64; 10] {
        [
            self.mesh_force_n[0],
            self.mesh_force_n[1],
            self.mesh_force_n[2],
            self.mesh_force_n[3],
            self.backlash_gap_m[0],
            self.backlash_gap_m[1],
            self.clutch_torque_n_m[0],
            self.clutch_torque_n_m[1],
            self.actuator_torque_n_m,
            self.tilt_rad,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_carry_units() {
        let mut names: Vec<&str> = SIGNALS.iter().map(|s| s.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), SIGNAL_COUNT);
        for s in &SIGNALS {
            let suffixed = [
                "_s",
                "_m",
                "_m_s",
                "_rad_s",
                "_n_m",
                "_n",
                "_w",
                "_j",
                "_rad",
                "_kg",
                "_pa",
                "_fraction",
            ]
            .iter()
            .any(|u| s.name.ends_with(u));
            assert!(
                suffixed || s.kind == SignalKind::Discrete,
                "{} has no unit suffix",
                s.name
            );
        }
    }

    #[test]
    fn values_round_trip() {
        let mut s = Sample {
            time_s: 1.5,
            clutch_engaged: 1,
            clutch_direction: -1,
            shaft_stuck: 0,
            output_angle_rad: -3.25,
            ..Sample::default()
        };
        s.buoy_position_m = 0.125;
        let back = Sample::from_values(&s.values());
        assert_eq!(back, s);
        assert_eq!(s.get("clutch_direction"), Some(-1.0));
        assert_eq!(s.joints().shaft_m, 0.125);
    }
}
