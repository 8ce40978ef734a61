//! Energy bookkeeping: the figures of MODEL.md §3 over the steady-state window, and the
//! energy audit of a whole run.

use serde::Serialize;

/// Work and energy terms of a run (J), all integrated with the motion.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct EnergyAudit {
    /// Work done on the buoy by wave excitation.
    pub excitation_work_j: f64,
    /// Energy taken by the brake (the generated energy).
    pub brake_j: f64,
    /// Energy lost to shaft friction.
    pub friction_j: f64,
    /// Energy radiated away (memory or damping part of the radiation force).
    pub radiated_j: f64,
    /// Energy lost to viscous drag.
    pub drag_j: f64,
    /// Energy lost in the damping of gear meshes and clutches (multibody model).
    pub coupling_j: f64,
    /// Change of stored energy: kinetic (buoy with added mass, flywheel) + hydrostatic.
    pub stored_change_j: f64,
    /// Work by control actuators (0 for the passive rig).
    pub control_work_j: f64,
    /// excitation + control − (brake + friction + radiated + drag + stored change).
    pub residual_j: f64,
    /// |residual| / (|excitation work| + |control work| + initial stored energy).
    pub residual_fraction: f64,
}

impl EnergyAudit {
    /// Closes the audit: computes the residual and its fraction.
    pub fn close(mut self, initial_stored_j: f64) -> Self {
        self.residual_j = self.excitation_work_j + self.control_work_j
            - (self.brake_j
                + self.friction_j
                + self.radiated_j
                + self.drag_j
                + self.coupling_j
                + self.stored_change_j);
        let scale =
            self.excitation_work_j.abs() + self.control_work_j.abs() + initial_stored_j.abs();
        self.residual_fraction = if scale > 0.0 {
            self.residual_j.abs() / scale
        } else {
            0.0
        };
        self
    }
}

/// The residual fraction above which the audit's report calls the run suspect.
pub const AUDIT_WARN_FRACTION: f64 = 0.005;
/// The residual fraction above which a run is an error (the integration went wrong).
pub const AUDIT_FAIL_FRACTION: f64 = 0.05;

/// Ratio that is `None` when the denominator is zero (JSON null).
pub fn ratio(num: f64, den: f64) -> Option<f64> {
    (den != 0.0 && den.is_finite() && num.is_finite()).then(|| num / den)
}

/// The figures of a run over its steady-state window (MODEL.md 3.20–3.29).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Summary {
    /// `lumped` or `multibody`.
    pub model: String,
    /// Simulated time.
    pub sim_time_s: f64,
    /// Wall-clock time of the simulation.
    pub wall_time_s: f64,
    /// Fixed steps taken.
    pub steps: u64,
    /// Located mode-switch events.
    pub events: u64,
    /// Start and end of the window the figures are taken over.
    pub window_start_s: f64,
    /// Window end (= sim_time_s).
    pub window_end_s: f64,
    /// E_g over the window (3.26).
    pub generated_energy_j: f64,
    /// Mean P_g = T_u θ̇ over the window (3.25).
    pub mean_generated_power_w: f64,
    /// Mean R_u θ̇² over the window: the part of P_g that is the controlled load.
    pub mean_load_power_w: f64,
    /// Mean absorbed power: excitation work minus radiated energy, per second.
    pub mean_absorbed_power_w: f64,
    /// P_w, mean wave energy flux per metre of crest (3.20).
    pub wave_power_w_per_m: f64,
    /// P_c = P_w × buoy diameter (3.23).
    pub available_power_w: f64,
    /// η_a = P_a / P_c (3.27).
    pub capture_width_ratio: Option<f64>,
    /// η_pto = P_g / P_a (3.28).
    pub pto_efficiency: Option<f64>,
    /// η_o = P_g / P_c (3.29).
    pub overall_efficiency: Option<f64>,
    /// P_g / (½ P_c), the study's "heave-mode efficiency".
    pub heave_efficiency: Option<f64>,
    /// Wave amplitude (H/2 for a regular wave, Hs/2 for a sea state).
    pub wave_amplitude_m: f64,
    /// Half the peak-to-peak buoy displacement along the shaft in the window.
    pub buoy_amplitude_m: f64,
    /// buoy amplitude / wave amplitude.
    pub amplitude_ratio: Option<f64>,
    /// Mean flywheel speed over the window.
    pub flywheel_mean_speed_rad_s: f64,
    /// Share of the window with a clutch engaged.
    pub clutch_engaged_fraction: f64,
    /// Clutch engagements in the window.
    pub clutch_engagements: u64,
    /// Times the shaft stuck in the window.
    pub stiction_events: u64,
    /// The energy audit of the whole run.
    pub energy_audit: EnergyAudit,
    /// Figures only the multibody model has.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub multibody: Option<MultibodyFigures>,
    /// Whether the run finished (false when it was interrupted).
    pub complete: bool,
}

/// Figures of the multibody model over the window.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct MultibodyFigures {
    /// Largest rack–pinion mesh force.
    pub peak_rack_mesh_force_n: f64,
    /// Largest drive gear–driven gear mesh force.
    pub peak_gear_mesh_force_n: f64,
    /// Mesh contacts that closed after being open (backlash impacts).
    pub mesh_impacts: u64,
    /// Largest clutch torque.
    pub peak_clutch_torque_n_m: f64,
    /// Largest tilt actuator torque.
    pub peak_actuator_torque_n_m: f64,
    /// Energy lost in mesh and clutch damping over the window.
    pub coupling_loss_j: f64,
    /// Step of the multibody integration.
    pub dt_s: f64,
}
