//! Energy bookkeeping: the figures of MODEL.md §3 over the steady-state window, and the
//! energy audit of a whole run.

use serde::{Deserialize, Serialize};

use crate::scenario;
use crate::setup::Setup;
use crate::signals::MechanismState;

/// Work and energy terms of a run (J), all integrated with the motion. Read back from a
/// summary.json, a term it lacks is 0.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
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
    /// Energy lost to tooth friction in the rack–pinion and gear meshes (efficiency).
    pub mesh_friction_j: f64,
    /// Energy lost to the drag of the one-way clutches while they over-run.
    pub clutch_drag_j: f64,
    /// Energy lost in the output shaft's bearings.
    pub bearing_drag_j: f64,
    /// Energy lost to friction of the shaft's linear bearings under side load.
    pub guide_friction_j: f64,
    /// Energy lost in the shaft's end-stops (their damping, and the spring energy of a
    /// bumper that lets go while compressed).
    pub end_stop_j: f64,
    /// Change of stored energy: kinetic (buoy with added mass, flywheel) + hydrostatic.
    pub stored_change_j: f64,
    /// Work by control actuators (0 for the passive rig).
    pub control_work_j: f64,
    /// excitation + control − (brake + friction + radiated + drag + coupling + mesh
    /// friction + clutch drag + bearing drag + guide friction + end-stops + stored
    /// change).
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
                + self.mechanism_losses_j()
                + self.end_stop_j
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

impl EnergyAudit {
    /// The mechanism's losses besides (3.16)–(3.17): mesh friction, clutch drag, bearing
    /// drag and guide friction.
    pub fn mechanism_losses_j(&self) -> f64 {
        self.mesh_friction_j + self.clutch_drag_j + self.bearing_drag_j + self.guide_friction_j
    }
}

/// The residual fraction above which the audit's report calls the run suspect.
pub const AUDIT_WARN_FRACTION: f64 = 0.005;
/// The residual fraction above which a run is an error (the integration went wrong).
pub const AUDIT_FAIL_FRACTION: f64 = 0.05;

/// Ratio that is `None` (JSON null) unless the denominator is positive: every ratio of
/// the summary is a share of a power or an amplitude that physics makes positive when
/// it is there at all (P_a, P_c, the wave's amplitude), and an efficiency of a run that
/// absorbed nothing, or gave its stored energy to the water (a free decay, P_a < 0), is
/// undefined, not −0.
pub fn ratio(num: f64, den: f64) -> Option<f64> {
    (den > 0.0 && den.is_finite() && num.is_finite()).then(|| num / den)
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
    /// Energy the controllers drew from outside the mechanism over the window (pump
    /// work; 0 for the passive rig).
    pub control_energy_j: f64,
    /// E_g minus the controllers' drawn energy over the window: the gain net of control.
    pub net_generated_energy_j: f64,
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
    /// The window's clutch engagements that follow at least
    /// [`crate::model::ENGAGEMENT_CHATTER_S`] of free running (a compliant sprag's
    /// ring-down chatter is not counted): what converges as the step shrinks.
    pub clutch_engagement_episodes: u64,
    /// Times the shaft stuck in the window.
    pub stiction_events: u64,
    /// Times the buoy hit an end-stop of the shaft in the window.
    pub end_stop_hits: u64,
    /// The energy audit of the whole run.
    pub energy_audit: EnergyAudit,
    /// Where the energy went in the steady-state window: the same terms over the window
    /// (excitation work in, each loss and the generated energy out, the change of stored
    /// energy), so the loss breakdown of a test reads directly.
    pub window_energy: EnergyAudit,
    /// Whether the wave changed inside the window (a timed or live change of its height or
    /// period): the wave power, the available power and the ratios on it are then the
    /// window's mean incident flux, the wave as it was at each step, and the wave
    /// amplitude is the wave's at the window's end. Written only when true.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub wave_changed_in_window: bool,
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
    /// Its part the backlash impacts dissipated, each impact's episode until its
    /// branch's next event ([`crate::impacts`]).
    pub impact_loss_j: f64,
    /// Its part the clutch engagements dissipated.
    pub engagement_loss_j: f64,
    /// Its part in branches before their first event (teeth that never part).
    pub continuous_coupling_loss_j: f64,
    /// Step of the multibody integration.
    pub dt_s: f64,
}

/// The energy ledger of a model at one instant: the cumulative work of every force
/// element and every loss since t = 0, and the stored energy. Differences of two ledgers
/// give a window's figures ([`Summary::from_window`]) and the run's audit
/// ([`Ledger::audit`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Ledger {
    /// The model's time.
    pub time_s: f64,
    /// Work of wave excitation on the buoy.
    pub excitation_j: f64,
    /// Energy taken by the brake (generated).
    pub brake_j: f64,
    /// Its R_u·θ̇² part (the controlled load).
    pub load_j: f64,
    /// Shaft friction.
    pub friction_j: f64,
    /// Radiated (memory or damping part of the radiation force).
    pub radiated_j: f64,
    /// Viscous drag.
    pub drag_j: f64,
    /// Damping of gear meshes and clutches (multibody).
    pub coupling_j: f64,
    /// Tooth friction of the meshes.
    pub mesh_j: f64,
    /// Drag of the over-running clutches.
    pub clutch_drag_j: f64,
    /// Output shaft bearings.
    pub bearing_j: f64,
    /// Friction of the shaft's linear bearings under side load.
    pub guide_j: f64,
    /// The shaft's end-stops.
    pub end_stop_j: f64,
    /// Work of actuators on the mechanism (tilt servo, control inputs).
    pub control_j: f64,
    /// Stored energy: kinetic, hydrostatic, weights, springs of the couplings.
    pub stored_j: f64,
    /// Flywheel angle (for the window's mean speed).
    pub flywheel_angle_rad: f64,
}

impl Ledger {
    /// The ledger a fraction `frac` of the way from this one to `next` (each entry and
    /// the time linearly).
    pub fn lerp(&self, next: &Ledger, frac: f64) -> Ledger {
        let f = |a: f64, b: f64| a + (b - a) * frac;
        Ledger {
            time_s: f(self.time_s, next.time_s),
            excitation_j: f(self.excitation_j, next.excitation_j),
            brake_j: f(self.brake_j, next.brake_j),
            load_j: f(self.load_j, next.load_j),
            friction_j: f(self.friction_j, next.friction_j),
            radiated_j: f(self.radiated_j, next.radiated_j),
            drag_j: f(self.drag_j, next.drag_j),
            coupling_j: f(self.coupling_j, next.coupling_j),
            mesh_j: f(self.mesh_j, next.mesh_j),
            clutch_drag_j: f(self.clutch_drag_j, next.clutch_drag_j),
            bearing_j: f(self.bearing_j, next.bearing_j),
            guide_j: f(self.guide_j, next.guide_j),
            end_stop_j: f(self.end_stop_j, next.end_stop_j),
            control_j: f(self.control_j, next.control_j),
            stored_j: f(self.stored_j, next.stored_j),
            flywheel_angle_rad: f(self.flywheel_angle_rad, next.flywheel_angle_rad),
        }
    }

    /// The energy audit from `initial` (the ledger at t = 0) to this one.
    pub fn audit(&self, initial: &Ledger) -> EnergyAudit {
        EnergyAudit {
            excitation_work_j: self.excitation_j - initial.excitation_j,
            brake_j: self.brake_j - initial.brake_j,
            friction_j: self.friction_j - initial.friction_j,
            radiated_j: self.radiated_j - initial.radiated_j,
            drag_j: self.drag_j - initial.drag_j,
            coupling_j: self.coupling_j - initial.coupling_j,
            mesh_friction_j: self.mesh_j - initial.mesh_j,
            clutch_drag_j: self.clutch_drag_j - initial.clutch_drag_j,
            bearing_drag_j: self.bearing_j - initial.bearing_j,
            guide_friction_j: self.guide_j - initial.guide_j,
            end_stop_j: self.end_stop_j - initial.end_stop_j,
            stored_change_j: self.stored_j - initial.stored_j,
            control_work_j: self.control_j - initial.control_j,
            residual_j: 0.0,
            residual_fraction: 0.0,
        }
        .close(initial.stored_j)
    }
}

/// What the driver accumulates over a window besides the ledger: extremes of the shaft
/// coordinate, engaged steps, counts, and the mechanism's peaks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowStats {
    /// Lowest shaft displacement.
    pub min_position_m: f64,
    /// Highest shaft displacement.
    pub max_position_m: f64,
    /// Time a clutch was engaged (the model's own account within its steps).
    pub engaged_time_s: f64,
    /// The model's step.
    pub dt_s: f64,
    /// Clutch engagements in the window.
    pub engagements: u64,
    /// Of them, the engagement episodes ([`crate::model::Counters::engagement_episodes`]).
    pub engagement_episodes: u64,
    /// Stiction onsets in the window.
    pub sticks: u64,
    /// Mesh impacts in the window.
    pub impacts: u64,
    /// End-stop contacts in the window.
    pub end_stop_hits: u64,
    /// Peaks of the mechanism's forces (models with a mechanism).
    pub mechanism: Option<MultibodyFigures>,
}

impl WindowStats {
    /// A window that starts at shaft position `position_m`.
    pub fn start(position_m: f64, dt_s: f64, has_mechanism: bool) -> Self {
        Self {
            min_position_m: position_m,
            max_position_m: position_m,
            engaged_time_s: 0.0,
            dt_s,
            engagements: 0,
            engagement_episodes: 0,
            sticks: 0,
            impacts: 0,
            end_stop_hits: 0,
            mechanism: has_mechanism.then(|| MultibodyFigures {
                dt_s,
                ..Default::default()
            }),
        }
    }

    /// Takes in a step: the lowest and highest shaft position within it, the time a
    /// clutch was engaged in it, and the mechanism's state at its end.
    pub fn after_step(
        &mut self,
        (low_m, high_m): (f64, f64),
        engaged_s: f64,
        mech: Option<&MechanismState>,
    ) {
        self.min_position_m = self.min_position_m.min(low_m);
        self.max_position_m = self.max_position_m.max(high_m);
        self.engaged_time_s += engaged_s;
        if let (Some(f), Some(st)) = (self.mechanism.as_mut(), mech) {
            f.peak_rack_mesh_force_n = f
                .peak_rack_mesh_force_n
                .max(st.mesh_force_n[0].abs())
                .max(st.mesh_force_n[1].abs());
            f.peak_gear_mesh_force_n = f
                .peak_gear_mesh_force_n
                .max(st.mesh_force_n[2].abs())
                .max(st.mesh_force_n[3].abs());
            f.peak_clutch_torque_n_m = f
                .peak_clutch_torque_n_m
                .max(st.clutch_torque_n_m[0])
                .max(st.clutch_torque_n_m[1]);
            f.peak_actuator_torque_n_m =
                f.peak_actuator_torque_n_m.max(st.actuator_torque_n_m.abs());
        }
    }
}

/// The wave amplitude the figures refer to: H/2 of a regular wave, Hs/2 of a sea.
pub fn wave_amplitude_m(setup: &Setup) -> f64 {
    match &setup.scenario.wave {
        scenario::Wave::Regular { height_m, .. } => height_m / 2.0,
        scenario::Wave::Still => 0.0,
        _ => setup.wave.significant_height_m() / 2.0,
    }
}

impl Summary {
    /// The figures of MODEL.md §3 over the window from ledger `start` to ledger `end`.
    /// The energy audit is left empty (the driver closes it over the whole run), and
    /// `steps`/`events`/`wall_time_s` are the caller's.
    pub fn from_window(start: &Ledger, end: &Ledger, stats: &WindowStats, setup: &Setup) -> Self {
        let scn = &setup.scenario;
        let t_w = (end.time_s - start.time_s).max(f64::MIN_POSITIVE);
        let generated = end.brake_j - start.brake_j;
        let p_g = generated / t_w;
        let p_a =
            ((end.excitation_j - start.excitation_j) - (end.radiated_j - start.radiated_j)) / t_w;
        let p_w = setup.wave.energy_flux_w_per_m(scn.water.density_kg_m3);
        let p_c = p_w * 2.0 * scn.buoy.radius_m;
        let wave_amp = wave_amplitude_m(setup);
        let buoy_amp = 0.5 * (stats.max_position_m - stats.min_position_m).max(0.0);
        let mechanism = stats.mechanism.map(|mut f| {
            f.mesh_impacts = stats.impacts;
            f.coupling_loss_j = end.coupling_j - start.coupling_j;
            f
        });
        Summary {
            model: String::new(),
            sim_time_s: end.time_s,
            wall_time_s: 0.0,
            steps: 0,
            events: 0,
            window_start_s: start.time_s,
            window_end_s: end.time_s,
            generated_energy_j: generated,
            mean_generated_power_w: p_g,
            control_energy_j: 0.0,
            net_generated_energy_j: generated,
            mean_load_power_w: (end.load_j - start.load_j) / t_w,
            mean_absorbed_power_w: p_a,
            wave_power_w_per_m: p_w,
            available_power_w: p_c,
            capture_width_ratio: ratio(p_a, p_c),
            pto_efficiency: ratio(p_g, p_a),
            overall_efficiency: ratio(p_g, p_c),
            heave_efficiency: ratio(p_g, 0.5 * p_c),
            wave_amplitude_m: wave_amp,
            buoy_amplitude_m: buoy_amp,
            amplitude_ratio: ratio(buoy_amp, wave_amp),
            flywheel_mean_speed_rad_s: (end.flywheel_angle_rad - start.flywheel_angle_rad) / t_w,
            clutch_engaged_fraction: stats.engaged_time_s / t_w,
            clutch_engagements: stats.engagements,
            clutch_engagement_episodes: stats.engagement_episodes,
            stiction_events: stats.sticks,
            end_stop_hits: stats.end_stop_hits,
            energy_audit: EnergyAudit::default(),
            window_energy: end.audit(start),
            wave_changed_in_window: false,
            multibody: mechanism,
            complete: true,
        }
    }
}
