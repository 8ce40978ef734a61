//! The study's figure of one run (a folder `wec run` wrote): wave elevation with the buoy
//! displacement, flywheel speed, and generated energy with the ½·P_c line — the energy a
//! heave-only absorber could take at most (MODEL.md §3: the study's heave-mode efficiency
//! is P_g / (½·P_c)), so the ratio of the two slopes in the steady-state window is that
//! efficiency.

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
    })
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
    Figure {
        title: format!("{label}{model}: wave and buoy, flywheel, generated energy"),
        columns: 1,
        panel_px: (1000, 300),
        panels: vec![motion, flywheel, energy],
        colour_bar: None,
    }
}
