//! SVG plots of the validation in the study's layout: time on x, one panel per wave
//! case stacked top to bottom, one line per load (or mass). Only plotters' SVG backend is
//! used (no system libraries, no fonts: text is left to the SVG viewer).

use plotters::prelude::*;
use twin::validation::{Trace, TraceGroup};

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

pub(crate) const COLOURS: [RGBColor; 6] = [
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];
const WAVE_GREY: RGBColor = RGBColor(150, 150, 150);

fn err<E: std::fmt::Display>(e: E) -> String {
    format!("cannot draw the plot: {e}")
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

/// The y range of a panel with a 5 % margin; never empty.
pub(crate) fn y_range(series: &[Vec<f64>]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in series.iter().flatten().filter(|v| v.is_finite()) {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-6);
    (lo - pad, hi + pad)
}

/// Renders `panels` (a group of traces and what to show of them, one panel each, top to
/// bottom) as an SVG document.
pub fn render_svg(heading: &str, panels: &[(&TraceGroup, Quantity)]) -> Result<String, String> {
    let mut svg = String::new();
    {
        let n = panels.len().max(1);
        let height = 50 + 280 * n as u32;
        let root = SVGBackend::with_string(&mut svg, (960, height)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(heading, ("sans-serif", 22)).map_err(err)?;
        let areas = root.split_evenly((n, 1));
        for (panel, &(group, quantity)) in areas.iter().zip(panels) {
            let mut series: Vec<Vec<f64>> =
                group.traces.iter().map(|t| quantity.values(t)).collect();
            let wave: Option<Vec<f64>> = match (quantity, group.traces.first()) {
                (Quantity::Displacement, Some(t)) => {
                    Some(t.wave_elevation_m.iter().map(|x| x * 1e3).collect())
                }
                _ => None,
            };
            if let Some(w) = &wave {
                series.push(w.clone());
            }
            let (y_lo, y_hi) = y_range(&series);
            let x_hi = group
                .traces
                .iter()
                .filter_map(|t| t.time_s.last().copied())
                .fold(0.0_f64, f64::max)
                .max(1e-6);
            let mut chart = ChartBuilder::on(panel)
                .caption(&group.title, ("sans-serif", 16))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(64)
                .build_cartesian_2d(0.0..x_hi, y_lo..y_hi)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("time in the record (s)")
                .y_desc(quantity.axis())
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .map_err(err)?;
            if let (Some(w), Some(t)) = (&wave, group.traces.first()) {
                chart
                    .draw_series(LineSeries::new(
                        t.time_s.iter().copied().zip(w.iter().copied()),
                        WAVE_GREY.stroke_width(1),
                    ))
                    .map_err(err)?
                    .label("wave elevation")
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], WAVE_GREY));
            }
            for (i, (trace, ys)) in group.traces.iter().zip(&series).enumerate() {
                let colour = COLOURS[i % COLOURS.len()];
                chart
                    .draw_series(LineSeries::new(
                        trace.time_s.iter().copied().zip(ys.iter().copied()),
                        colour.stroke_width(2),
                    ))
                    .map_err(err)?
                    .label(trace.label.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}
