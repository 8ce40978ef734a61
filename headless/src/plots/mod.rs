//! The plots: the validation's and comparison's time series in the study's layout (time on
//! x, one panel per wave case stacked top to bottom, one line per load or mass), the run
//! figure and the sweep figures of `wec plot`. Every figure is a [`figure::Figure`] drawn
//! by one function onto plotters' SVG or bitmap backend (PNG); text uses the embedded
//! Noto Sans, so no system font is needed.

pub mod breakdown;
pub mod control;
pub mod events;
pub mod figure;
pub mod follow;
pub mod run;
pub mod sweep;
pub mod table;

use twin::validation::{Trace, TraceGroup};

use figure::{Content, Figure, Legend, Mark, Panel, Series, COLOURS};

/// What a plot shows on y.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// Buoy displacement along the shaft (mm), with the wave elevation (mm) in grey.
    Displacement,
    /// Generated energy since the start of the record (J).
    Energy,
}

impl Quantity {
    fn axis(self) -> &'static str {
        match self {
            Quantity::Displacement => "displacement (mm)",
            Quantity::Energy => "generated energy (J)",
        }
    }

    fn values(self, trace: &Trace) -> Vec<f64> {
        match self {
            Quantity::Displacement => trace.displacement_m.iter().map(|x| x * 1e3).collect(),
            Quantity::Energy => trace.generated_energy_j.clone(),
        }
    }
}

/// A run's samples as a plot trace, time from the first sample.
pub fn trace_of(label: &str, samples: &[twin::run::Sample]) -> Trace {
    let t0 = samples.first().map(|s| s.time_s).unwrap_or(0.0);
    Trace {
        label: label.to_string(),
        time_s: samples.iter().map(|s| s.time_s - t0).collect(),
        wave_elevation_m: samples.iter().map(|s| s.wave_elevation_m).collect(),
        displacement_m: samples.iter().map(|s| s.buoy_position_m).collect(),
        generated_energy_j: samples.iter().map(|s| s.generated_energy_j).collect(),
    }
}

/// Renders `panels` (a group of traces and what to show of them, one panel each, top to
/// bottom) as an SVG document.
pub fn render_svg(heading: &str, panels: &[(&TraceGroup, Quantity)]) -> Result<String, String> {
    traces_figure(heading, panels).svg()
}

/// The figure of [`render_svg`]: per panel the wave elevation (grey, displacement panels)
/// and one line per trace.
pub fn traces_figure(heading: &str, panels: &[(&TraceGroup, Quantity)]) -> Figure {
    let panels = panels
        .iter()
        .map(|&(group, quantity)| {
            let mut series = Vec::new();
            if let (Quantity::Displacement, Some(t)) = (quantity, group.traces.first()) {
                series.push(Series {
                    label: "wave elevation".into(),
                    points: zip(&t.time_s, t.wave_elevation_m.iter().map(|x| x * 1e3)),
                    colour: figure::WAVE_GREY,
                    mark: Mark::Line(1),
                });
            }
            for (i, trace) in group.traces.iter().enumerate() {
                series.push(Series {
                    label: trace.label.clone(),
                    points: zip(&trace.time_s, quantity.values(trace)),
                    colour: COLOURS[i % COLOURS.len()],
                    mark: Mark::Line(2),
                });
            }
            let x_hi = group
                .traces
                .iter()
                .filter_map(|t| t.time_s.last().copied())
                .fold(0.0_f64, f64::max)
                .max(1e-6);
            Panel {
                title: group.title.clone(),
                x_label: "time in the record (s)".into(),
                y_label: quantity.axis().into(),
                x_range: Some((0.0, x_hi)),
                x_markers: Vec::new(),
                content: Content::Lines(series),
                legend: Legend::UpperLeft,
            }
        })
        .collect();
    Figure {
        title: heading.to_string(),
        columns: 1,
        panel_px: (960, 280),
        panels,
        colour_bar: None,
    }
}

/// (x, y) pairs of a time base and values.
pub(crate) fn zip(x: &[f64], y: impl IntoIterator<Item = f64>) -> Vec<(f64, f64)> {
    x.iter().copied().zip(y).collect()
}
