//! The figure of a followed rig (a folder `wec follow` wrote): the measured displacement
//! and output speed against the twin's estimate and its 2σ band over the last seconds,
//! the estimated parameters over the run (each over its prior mean, with its 95 %
//! interval), and each channel's mean NIS per test window with the alarms marked.

use std::path::Path;

use super::figure::{Content, Figure, Legend, Mark, Panel, Series, COLOURS, WAVE_GREY};
use crate::error::{CliError, CliResult};

/// Seconds of the end of the run the signal panels show (the whole run is too dense to
/// read at 50 Hz).
pub const ZOOM_S: f64 = 20.0;

/// follow.csv's columns by name.
struct Table {
    names: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    fn read(path: &Path) -> CliResult<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| CliError::bad(format!("{}: cannot read: {e}", path.display())))?;
        let mut lines = text.lines();
        let names: Vec<String> = lines
            .next()
            .ok_or_else(|| CliError::bad(format!("{}: empty", path.display())))?
            .split(',')
            .map(str::to_string)
            .collect();
        let rows = lines
            .map(|l| {
                l.split(',')
                    .map(|v| v.parse::<f64>().unwrap_or(f64::NAN))
                    .collect()
            })
            .collect();
        Ok(Table { names, rows })
    }

    fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.names.iter().position(|n| n == name)?;
        Some(
            self.rows
                .iter()
                .map(|r| r.get(i).copied().unwrap_or(f64::NAN))
                .collect(),
        )
    }
}

fn lines_panel(
    title: &str,
    y_label: &str,
    series: Vec<Series>,
    markers: Vec<(f64, String)>,
) -> Panel {
    Panel {
        title: title.into(),
        x_label: "time (s)".into(),
        y_label: y_label.into(),
        x_range: None,
        x_markers: markers,
        content: Content::Lines(series),
        legend: Legend::UpperRight,
    }
}

/// The figure of the follow folder `dir` (follow.csv and summary.json).
pub fn follow_figure(dir: &Path, label: &str) -> CliResult<Figure> {
    let csv = dir.join("follow.csv");
    let table = Table::read(&csv)?;
    let col = |name: &str| {
        table.column(name).ok_or_else(|| {
            CliError::bad(format!(
                "{}: no column {name:?}; expected the follow.csv of `wec follow`",
                csv.display()
            ))
        })
    };
    let path = dir.join("summary.json");
    let summary: serde_json::Value = std::fs::read_to_string(&path)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .ok_or_else(|| {
            CliError::bad(format!(
                "{}: cannot read it as JSON; expected the summary.json of `wec follow`",
                path.display()
            ))
        })?;
    let time = col("time_s")?;
    let t_end = time.iter().copied().fold(0.0f64, f64::max);
    let zoom: Vec<usize> = (0..time.len())
        .filter(|&i| time[i] >= t_end - ZOOM_S)
        .collect();
    let pick = |v: &[f64], scale: f64| -> Vec<(f64, f64)> {
        zoom.iter().map(|&i| (time[i], v[i] * scale)).collect()
    };
    // A measured channel against the estimate ± 2σ.
    let signal = |measured: &str, estimate: &str, sigma: &str, scale: f64, what: &str| {
        let (m, e, s) = (col(measured)?, col(estimate)?, col(sigma)?);
        let band =
            |k: f64| -> Vec<f64> { e.iter().zip(&s).map(|(e, s)| e + k * 2.0 * s).collect() };
        Ok::<_, CliError>(vec![
            Series {
                label: format!("measured {what}"),
                points: pick(&m, scale),
                colour: WAVE_GREY,
                mark: Mark::Points,
            },
            Series {
                label: "twin's estimate".into(),
                points: pick(&e, scale),
                colour: COLOURS[0],
                mark: Mark::Line(2),
            },
            Series {
                label: "±2σ".into(),
                points: pick(&band(1.0), scale),
                colour: COLOURS[1],
                mark: Mark::Dashed,
            },
            Series {
                label: String::new(),
                points: pick(&band(-1.0), scale),
                colour: COLOURS[1],
                mark: Mark::Dashed,
            },
        ])
    };
    let alarms: Vec<(f64, String)> = summary
        .get("alarms")
        .and_then(|a| a.as_array())
        .map(|a| {
            a.iter()
                .filter_map(|a| {
                    let t = a.get("window_s")?.get(1)?.as_f64()?;
                    let ch = a.get("channel")?.as_str()?;
                    Some((t, format!("alarm: {ch}")))
                })
                .collect()
        })
        .unwrap_or_default();
    let displacement = lines_panel(
        &format!("displacement, the last {ZOOM_S} s"),
        "displacement (mm)",
        signal(
            "buoy_position_m_measured",
            "buoy_position_m_estimate",
            "buoy_position_m_sigma",
            1e3,
            "displacement",
        )?,
        Vec::new(),
    );
    let speed = lines_panel(
        &format!("output speed, the last {ZOOM_S} s"),
        "output speed (rad/s)",
        signal(
            "flywheel_speed_rad_s_measured",
            "flywheel_speed_rad_s_estimate",
            "flywheel_speed_rad_s_sigma",
            1.0,
            "output speed",
        )?,
        Vec::new(),
    );
    // Parameters over their prior means, with the 95 % interval of each.
    let mut params = Vec::new();
    let priors = summary
        .pointer("/config/priors")
        .and_then(|p| p.as_array())
        .cloned()
        .unwrap_or_default();
    for (k, p) in priors.iter().enumerate() {
        let (Some(name), Some(mean)) = (
            p.get("parameter").and_then(|n| n.as_str()),
            p.get("mean").and_then(|m| m.as_f64()),
        ) else {
            continue;
        };
        let scale = if mean.abs() > 0.0 { 1.0 / mean } else { 1.0 };
        let (Some(v), Some(lo), Some(hi)) = (
            table.column(name),
            table.column(&format!("{name}_lo95")),
            table.column(&format!("{name}_hi95")),
        ) else {
            continue;
        };
        let every = (time.len() / 2000).max(1);
        let thin = |x: &[f64]| -> Vec<(f64, f64)> {
            (0..time.len())
                .step_by(every)
                .map(|i| (time[i], x[i] * scale))
                .collect()
        };
        let colour = COLOURS[k % COLOURS.len()];
        let unit = if mean.abs() > 0.0 {
            "/ prior"
        } else {
            "(prior 0)"
        };
        params.push(Series {
            label: format!("{name} {unit}"),
            points: thin(&v),
            colour,
            mark: Mark::Line(2),
        });
        for b in [lo, hi] {
            params.push(Series {
                label: String::new(),
                points: thin(&b),
                colour,
                mark: Mark::Dashed,
            });
        }
    }
    let parameters = lines_panel(
        "estimated parameters (95 % intervals dashed)",
        "value over the prior mean",
        params,
        alarms.clone(),
    );
    // Mean NIS per channel and window.
    let mut nis = Vec::new();
    let windows = summary
        .get("windows")
        .and_then(|w| w.as_array())
        .cloned()
        .unwrap_or_default();
    for (k, ch) in [
        "buoy_position_m",
        "flywheel_speed_rad_s",
        "brake_torque_n_m",
    ]
    .iter()
    .enumerate()
    {
        let points = windows
            .iter()
            .filter_map(|w| {
                let t = w.get("window_s")?.get(1)?.as_f64()?;
                let v = w.get("mean_nis")?.get(k)?.as_f64()?;
                Some((t, v))
            })
            .collect();
        nis.push(Series {
            label: (*ch).into(),
            points,
            colour: COLOURS[k],
            mark: Mark::LinePoints,
        });
    }
    let nis_panel = lines_panel(
        "mean NIS per test window (1: consistent)",
        "mean NIS",
        nis,
        alarms,
    );
    Ok(Figure {
        title: format!("{label}: the twin following the rig"),
        columns: 2,
        panel_px: (900, 420),
        panels: vec![displacement, speed, parameters, nis_panel],
        colour_bar: None,
    })
}
