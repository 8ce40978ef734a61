//! Two views of a model beside the observations: the tilt trend (MODEL.md §5, test 4:
//! the frame tilted 0–15° in wave cases 2 and 3) and the loss breakdown of the mass
//! test's heaviest buoy (where the excitation work of its steady-state window goes).

use serde::Serialize;

use crate::energy::Summary;
use crate::model::ModelKind;
use crate::scenario::Scenario;

use super::calibration::with_load;
use super::fit::Applied;
use super::{run_model, Protocol, Result};

/// One run of the tilt trend.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TiltPoint {
    /// Wave case.
    pub case: String,
    /// Frame tilt β, degrees.
    pub tilt_deg: f64,
    /// Mean generated power over the steady-state window, W.
    pub mean_generated_power_w: f64,
    /// Energy of a record (mean generated power × record length), J.
    pub record_energy_j: f64,
    /// Buoy amplitude along the shaft, m.
    pub buoy_amplitude_m: f64,
}

/// Runs the tilt trend: each of the protocol's tilt cases (M1, the protocol's load) at
/// each tilt, with the values `applied`.
pub(super) fn tilt_trend(
    protocol: &Protocol,
    model: ModelKind,
    overrides: &[String],
    applied: &Applied,
) -> Result<Vec<TiltPoint>> {
    let mut points = Vec::new();
    for &ci in &protocol.tilt_cases {
        let Some(case) = protocol.cases.get(ci) else {
            continue;
        };
        for &tilt in &protocol.tilts_deg {
            let mut sets = overrides.to_vec();
            sets.push(format!("frame.tilt_deg={tilt:?}"));
            let scn = Scenario::load(&case.scenario, &sets)?;
            let setup = applied.apply(&with_load(
                &crate::run::setup(&scn)?,
                protocol.amplitude_load_n_m_s_rad,
            ));
            let out = run_model(model, &setup)?;
            let s = &out.summary;
            points.push(TiltPoint {
                case: case.name.clone(),
                tilt_deg: tilt,
                mean_generated_power_w: s.mean_generated_power_w,
                record_energy_j: s.mean_generated_power_w * protocol.record_s,
                buoy_amplitude_m: s.buoy_amplitude_m,
            });
        }
    }
    Ok(points)
}

/// One line of a loss breakdown.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LossItem {
    /// What takes the energy.
    pub name: String,
    /// Energy over the window, J.
    pub energy_j: f64,
    /// Share of the excitation work, %.
    pub share_pct: f64,
}

/// Where the excitation work of a run's steady-state window goes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LossBreakdown {
    /// Which run.
    pub run: String,
    /// Window length, s.
    pub window_s: f64,
    /// Excitation work over the window, J.
    pub excitation_j: f64,
    /// The sinks, with the stored change, control work (as a negative sink) and the
    /// audit's residual.
    pub items: Vec<LossItem>,
    /// The whole run's audit residual, fraction of its scale.
    pub run_audit_residual_fraction: f64,
}

/// The loss breakdown of a run from its summary (`Summary::window_energy`, the load
/// part from the mean load power, the audit from `energy_audit`).
pub fn loss_breakdown(run: &str, s: &Summary) -> LossBreakdown {
    let w = &s.window_energy;
    let window_s = s.window_end_s - s.window_start_s;
    let load_j = s.mean_load_power_w * window_s;
    let ex = w.excitation_work_j;
    let share = |e: f64| if ex != 0.0 { 100.0 * e / ex } else { f64::NAN };
    let items = [
        ("radiated", w.radiated_j),
        ("viscous drag", w.drag_j),
        ("shaft friction (3.17)", w.friction_j),
        ("guide friction", w.guide_friction_j),
        ("mesh friction", w.mesh_friction_j),
        ("clutch drag", w.clutch_drag_j),
        ("bearings", w.bearing_drag_j),
        ("coupling damping", w.coupling_j),
        ("end-stops", w.end_stop_j),
        ("brake Coulomb part (brake − load)", w.brake_j - load_j),
        ("generated load R_u·θ̇²", load_j),
        ("stored change", w.stored_change_j),
        ("control work (in)", -w.control_work_j),
        ("residual", w.residual_j),
    ];
    LossBreakdown {
        run: run.into(),
        window_s,
        excitation_j: ex,
        items: items
            .iter()
            .map(|(n, e)| LossItem {
                name: (*n).into(),
                energy_j: *e,
                share_pct: share(*e),
            })
            .collect(),
        run_audit_residual_fraction: s.energy_audit.residual_fraction,
    }
}
