//! The study's figure of one run (a folder `wec run` wrote): wave elevation with the buoy
//! displacement, flywheel speed, and generated energy with the ½·P_c line — the energy a
//! heave-only absorber could take at most (MODEL.md §3: the study's heave-mode efficiency
//! is P_g / (½·P_c)), so the ratio of the two slopes in the steady-state window is that
//! efficiency — and where the window's excitation work goes, the ledger's waterfall
//! ([`super::breakdown`]).

use std::path::Path;

use twin::run::Sample;

use super::figure::{Content, Figure, Legend, Mark, Panel, Series, COLOURS, WAVE_GREY};
use super::zip;
use crate::error::{CliError, CliResult};

/// What the figure takes from summary.json.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFacts {
    /// P_c, W.
    pub available_power_w: f64,
    /// Start of the steady-state window, s (absent: not marked).
    pub window_start_s: Option<f64>,
    /// The model that ran.
    pub model: Option<String>,
    /// The window's ledger, as far as the loss breakdown needs it (absent from a summary
    /// without `window_energy`: no breakdown panel).
    pub window: Option<twin::energy::Summary>,
}

/// Reads the figures the run plot needs from `DIR/summary.json`.
pub fn read_facts(dir: &Path) -> CliResult<RunFacts> {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| CliError::bad(format!("{}: cannot read: {e}", path.display())))?;
    let json: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| CliError::bad(format!("{}: not JSON: {e}", path.display())))?;
    let available_power_w = json
        .get("available_power_w")
        .and_then(|v| v.as_f64())
        .ok_or_else(|| {
            CliError::bad(format!(
                "{}: no number `available_power_w` (P_c, for the ½·P_c line); \
                 expected the summary.json of `wec run`",
                path.display()
            ))
        })?;
    Ok(RunFacts {
        available_power_w,
        window_start_s: json.get("window_start_s").and_then(|v| v.as_f64()),
        model: json
            .get("model")
            .and_then(|v| v.as_str())
            .map(str::to_string),
        window: window_ledger(&json, &path)?,
    })
}

/// The figures of summary.json the loss breakdown reads: the window's energies, its
/// bounds and the mean load power; `None` when it has no `window_energy`.
fn window_ledger(
    json: &serde_json::Value,
    path: &Path,
) -> CliResult<Option<twin::energy::Summary>> {
    let Some(w) = json.get("window_energy") else {
        return Ok(None);
    };
    // A term written as null (not finite) is left out, as one the summary lacks.
    let mut w = w.clone();
    if let Some(obj) = w.as_object_mut() {
        obj.retain(|_, v| !v.is_null());
    }
    let window_energy: twin::energy::EnergyAudit = serde_json::from_value(w).map_err(|e| {
        CliError::bad(format!(
            "{}: window_energy: {e}; expected the energies (J) of the summary.json of `wec run`",
            path.display()
        ))
    })?;
    let number = |key: &str| -> CliResult<f64> {
        json.get(key).and_then(|v| v.as_f64()).ok_or_else(|| {
            CliError::bad(format!(
                "{}: no number `{key}` (with window_energy, for the loss breakdown); \
                 expected the summary.json of `wec run`",
                path.display()
            ))
        })
    };
    Ok(Some(twin::energy::Summary {
        window_energy,
        window_start_s: number("window_start_s")?,
        window_end_s: number("window_end_s")?,
        mean_load_power_w: number("mean_load_power_w")?,
        ..Default::default()
    }))
}

/// The run figure: three panels stacked, time on x.
pub fn run_figure(label: &str, samples: &[Sample], facts: &RunFacts) -> Figure {
    let time: Vec<f64> = samples.iter().map(|s| s.time_s).collect();
    let t_end = time.last().copied().unwrap_or(0.0).max(1e-6);
    let half_pc_w = 0.5 * facts.available_power_w;
    let markers: Vec<(f64, String)> = facts
        .window_start_s
        .filter(|t| t.is_finite() && *t > 0.0)
        .map(|t| (t, "steady-state window".to_string()))
        .into_iter()
        .collect();
    let panel = |title: &str, y_label: &str, series: Vec<Series>, first: bool| Panel {
        title: title.into(),
        x_label: "time (s)".into(),
        y_label: y_label.into(),
        x_range: Some((0.0, t_end)),
        // The window marker's legend entry once, in the first panel.
        x_markers: markers
            .iter()
            .map(|(t, l)| (*t, if first { l.clone() } else { String::new() }))
            .collect(),
        content: Content::Lines(series),
        legend: Legend::UpperLeft,
    };
    let motion = panel(
        "wave elevation and buoy displacement",
        "elevation, displacement (mm)",
        vec![
            Series {
                label: "wave elevation".into(),
                points: zip(&time, samples.iter().map(|s| s.wave_elevation_m * 1e3)),
                colour: WAVE_GREY,
                mark: Mark::Line(1),
            },
            Series {
                label: "buoy displacement".into(),
                points: zip(&time, samples.iter().map(|s| s.buoy_position_m * 1e3)),
                colour: COLOURS[0],
                mark: Mark::Line(2),
            },
        ],
        true,
    );
    let flywheel = panel(
        "flywheel speed",
        "flywheel speed (rad/s)",
        vec![Series {
            label: "flywheel speed".into(),
            points: zip(&time, samples.iter().map(|s| s.flywheel_speed_rad_s)),
            colour: COLOURS[1],
            mark: Mark::Line(2),
        }],
        false,
    );
    let energy = panel(
        "generated energy",
        "energy (J)",
        vec![
            Series {
                label: "generated energy E_g".into(),
                points: zip(&time, samples.iter().map(|s| s.generated_energy_j)),
                colour: COLOURS[2],
                mark: Mark::Line(2),
            },
            Series {
                label: format!("½·P_c·t (½·P_c = {:.3} W)", half_pc_w),
                points: vec![(0.0, 0.0), (t_end, half_pc_w * t_end)],
                colour: COLOURS[4],
                mark: Mark::Dashed,
            },
        ],
        false,
    );
    let model = facts
        .model
        .as_deref()
        .map(|m| format!(" ({m})"))
        .unwrap_or_default();
    let mut panels = vec![motion, flywheel, energy];
    if let Some(w) = &facts.window {
        panels.push(super::breakdown::panel(
            "where the excitation work of the steady-state window goes",
            &[facts.model.as_deref().unwrap_or(label)],
            &[w],
        ));
    }
    let title = if facts.window.is_some() {
        "wave and buoy, flywheel, generated energy, the window's ledger"
    } else {
        "wave and buoy, flywheel, generated energy"
    };
    Figure {
        title: format!("{label}{model}: {title}"),
        columns: 1,
        panel_px: (1000, 300),
        panels,
        colour_bar: None,
    }
}
