//! Named link poses that both models emit, so a recorder or renderer never cares which
//! model ran.

use nalgebra::Isometry3;
use serde::Serialize;

use crate::mechanism::Mechanism;

/// Pose of one link.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkPose {
    /// Link name (as in the URDF).
    pub name: String,
    /// Parent link name (`world` for the root's children).
    pub parent: String,
    /// The link in its parent's frame.
    pub parent_from_link: Isometry3<f64>,
    /// The link in the world frame.
    pub world_from_link: Isometry3<f64>,
}

/// The mechanism's state at one instant, for recording and rendering.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseFrame {
    /// Time.
    pub time_s: f64,
    /// Every link but `world`, parents before children.
    pub links: Vec<LinkPose>,
    /// Whether the up-stroke clutch is engaged.
    pub clutch_up_engaged: bool,
    /// Whether the down-stroke clutch is engaged.
    pub clutch_down_engaged: bool,
}

impl PoseFrame {
    /// A link's pose by name.
    pub fn link(&self, name: &str) -> Option<&LinkPose> {
        self.links.iter().find(|l| l.name == name)
    }
}

/// Joint coordinates of the mechanism, from which every pose follows.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct JointValues {
    /// Frame tilt β (rad, about +y).
    pub tilt_rad: f64,
    /// Buoy displacement along the shaft from rest.
    pub shaft_m: f64,
    /// Pinion angles (rad, about +y).
    pub pinion_up_rad: f64,
    /// Down-stroke pinion angle.
    pub pinion_down_rad: f64,
    /// Drive gear angles (rad, about +y).
    pub drive_gear_up_rad: f64,
    /// Down-stroke drive gear angle.
    pub drive_gear_down_rad: f64,
    /// Output shaft (flywheel) angle, about the output axis.
    pub output_rad: f64,
    /// The HFW's pinion angle (rad, about +y), when the mechanism has the branch.
    pub hfw_pinion_rad: f64,
    /// The HFW chamber's angle, about its axis (as the output shaft's).
    pub hfw_chamber_rad: f64,
}

impl JointValues {
    /// The rigid kinematics of the lumped model: pinions roll on the rack (±l/r_p), both
    /// drive gears turn with the output shaft divided by the gear ratio.
    pub fn rigid(
        tilt_rad: f64,
        shaft_m: f64,
        flywheel_angle_rad: f64,
        pinion_radius_m: f64,
        gear_ratio: f64,
    ) -> Self {
        Self {
            tilt_rad,
            shaft_m,
            pinion_up_rad: shaft_m / pinion_radius_m,
            pinion_down_rad: -shaft_m / pinion_radius_m,
            drive_gear_up_rad: flywheel_angle_rad / gear_ratio,
            drive_gear_down_rad: flywheel_angle_rad / gear_ratio,
            output_rad: flywheel_angle_rad,
            hfw_pinion_rad: 0.0,
            hfw_chamber_rad: 0.0,
        }
    }

    /// With the HFW branch turning rigidly with the rack: its pinion at l/r_h (on the
    /// rack's +x side, as pinion_up), its chamber k_h times faster.
    pub fn with_hfw(mut self, pinion_radius_m: f64, gear_ratio: f64) -> Self {
        self.hfw_pinion_rad = self.shaft_m / pinion_radius_m;
        self.hfw_chamber_rad = gear_ratio * self.hfw_pinion_rad;
        self
    }

    /// The value of a URDF joint.
    pub fn of(&self, joint: &str) -> f64 {
        match joint {
            "tilt" => self.tilt_rad,
            "shaft" => self.shaft_m,
            "pinion_up_joint" => self.pinion_up_rad,
            "pinion_down_joint" => self.pinion_down_rad,
            "drive_gear_up_joint" => self.drive_gear_up_rad,
            "drive_gear_down_joint" => self.drive_gear_down_rad,
            "output_joint" => self.output_rad,
            "hfw_pinion_joint" => self.hfw_pinion_rad,
            "hfw_chamber_joint" => self.hfw_chamber_rad,
            _ => 0.0,
        }
    }

    /// All link poses for these joint values.
    pub fn frame(&self, mechanism: &Mechanism, time_s: f64, clutch: i8) -> PoseFrame {
        let links = mechanism
            .forward_kinematics(|j| self.of(j))
            .into_iter()
            .map(
                |(name, parent, parent_from_link, world_from_link)| LinkPose {
                    name,
                    parent,
                    parent_from_link,
                    world_from_link,
                },
            )
            .collect();
        PoseFrame {
            time_s,
            links,
            clutch_up_engaged: clutch > 0,
            clutch_down_engaged: clutch < 0,
        }
    }
}
