//! SVG plots of any signals against time, panel by panel: the controlled and uncontrolled
//! responses as the study shows them (MODEL.md §6–§7: buoy displacement and generated
//! energy with and without control, then the controller's own trajectories — mass and
//! motor speed of the HFW-EHA, cylinder force, pressures and valve of the CSM). Only
//! plotters' SVG backend is used (text is left to the SVG viewer).

use plotters::prelude::*;
use twin::run::{RunOutput, Sample};
use twin::scenario::{Scenario, StiffnessMode};

/// One line of a panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// (time s, value) points.
    pub points: Vec<(f64, f64)>,
    /// Drawn dashed (a set-point or a derived line).
    pub dashed: bool,
}

/// One panel: a title, the y axis and its lines.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Caption.
    pub title: String,
    /// The y axis's description, with its unit.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

fn err<E: std::fmt::Display>(e: E) -> String {
    format!("cannot draw the plot: {e}")
}

fn range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    (lo.is_finite() && hi.is_finite()).then_some((lo, hi))
}

/// Renders the panels top to bottom, time on x, as an SVG document.
pub fn render_svg(heading: &str, panels: &[Panel]) -> Result<String, String> {
    let mut svg = String::new();
    {
        let n = panels.len().max(1);
        let height = 50 + 240 * n as u32;
        let root = SVGBackend::with_string(&mut svg, (960, height)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(heading, ("sans-serif", 22)).map_err(err)?;
        let areas = root.split_evenly((n, 1));
        for (area, panel) in areas.iter().zip(panels) {
            let all = || panel.series.iter().flat_map(|s| s.points.iter());
            let (x_lo, x_hi) = range(all().map(|p| p.0)).unwrap_or((0.0, 1.0));
            let (y_lo, y_hi) = range(all().map(|p| p.1)).unwrap_or((-1.0, 1.0));
            let pad = ((y_hi - y_lo) * 0.05).max(1e-6 * (1.0 + y_hi.abs()));
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.title, ("sans-serif", 16))
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(64)
                .build_cartesian_2d(x_lo..x_hi.max(x_lo + 1e-6), (y_lo - pad)..(y_hi + pad))
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("time (s)")
                .y_desc(panel.y_label.as_str())
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .map_err(err)?;
            for (i, series) in panel.series.iter().enumerate() {
                let colour = COLOURS[i % COLOURS.len()];
                let style = colour.stroke_width(if series.dashed { 1 } else { 2 });
                let points = series.points.iter().copied();
                let drawn = if series.dashed {
                    chart
                        .draw_series(DashedLineSeries::new(points, 6, 4, style))
                        .map_err(err)?
                } else {
                    chart
                        .draw_series(LineSeries::new(points, style))
                        .map_err(err)?
                };
                drawn
                    .label(series.label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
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

/// A signal of a run's samples as a line, scaled.
fn line(label: String, samples: &[Sample], scale: f64, value: fn(&Sample) -> f64) -> Series {
    Series {
        label,
        points: samples
            .iter()
            .map(|s| (s.time_s, scale * value(s)))
            .collect(),
        dashed: false,
    }
}

fn dashed(mut s: Series) -> Series {
    s.dashed = true;
    s
}

/// A run to plot: its label, its scenario, its output.
pub type LabelledRun<'a> = (&'a str, &'a Scenario, &'a RunOutput);

/// The panels of a controlled vs uncontrolled comparison: displacement (with the wave),
/// generated energy (and net of the control's energy for a controlled run), then for each
/// controller a run has, its trajectories. Empty when neither run has a controller.
pub fn control_panels(runs: &[LabelledRun<'_>]) -> Vec<Panel> {
    let hfw = |scn: &Scenario| scn.control.inertia.enabled;
    let csm = |scn: &Scenario| scn.control.stiffness.mode != StiffnessMode::Off;
    if !runs.iter().any(|(_, scn, _)| hfw(scn) || csm(scn)) {
        return Vec::new();
    }
    let mut panels = Vec::new();
    let mut displacement = Vec::new();
    if let Some((_, _, first)) = runs.first() {
        displacement.push(dashed(line(
            "wave elevation".into(),
            &first.samples,
            1e3,
            |s| s.wave_elevation_m,
        )));
    }
    let mut energy = Vec::new();
    for (label, scn, out) in runs {
        displacement.push(line(label.to_string(), &out.samples, 1e3, |s| {
            s.buoy_position_m
        }));
        energy.push(line(format!("{label} generated"), &out.samples, 1.0, |s| {
            s.generated_energy_j
        }));
        if hfw(scn) || csm(scn) {
            energy.push(dashed(line(
                format!("{label} net of the control's energy"),
                &out.samples,
                1.0,
                |s| s.generated_energy_j - s.control_energy_j,
            )));
        }
    }
    panels.push(Panel {
        title: "buoy displacement".into(),
        y_label: "displacement (mm)".into(),
        series: displacement,
    });
    panels.push(Panel {
        title: "generated energy".into(),
        y_label: "energy (J)".into(),
        series: energy,
    });
    for (label, _, out) in runs.iter().filter(|(_, scn, _)| hfw(scn)) {
        let s = &out.samples;
        panels.push(Panel {
            title: format!("{label}: supplementary mass (HFW-EHA)"),
            y_label: "mass at the rack (kg)".into(),
            series: vec![
                line("supplementary mass".into(), s, 1.0, |x| {
                    x.supplementary_mass_kg
                }),
                dashed(line("desired mass".into(), s, 1.0, |x| x.desired_mass_kg)),
            ],
        });
        panels.push(Panel {
            title: format!("{label}: EHA motor and chamber fill"),
            y_label: "motor speed (rad/s), fill (%)".into(),
            series: vec![
                line("motor speed".into(), s, 1.0, |x| x.hfw_motor_speed_rad_s),
                line("chamber fill".into(), s, 100.0, |x| x.hfw_fill_fraction),
            ],
        });
        panels.push(Panel {
            title: format!("{label}: EHA chamber pressures"),
            y_label: "pressure (bar)".into(),
            series: vec![
                line("chamber A".into(), s, 1e-5, |x| x.hfw_pressure_a_pa),
                line("chamber B".into(), s, 1e-5, |x| x.hfw_pressure_b_pa),
            ],
        });
    }
    for (label, _, out) in runs.iter().filter(|(_, scn, _)| csm(scn)) {
        let s = &out.samples;
        panels.push(Panel {
            title: format!("{label}: CSM cylinder force"),
            y_label: "force (N)".into(),
            series: vec![
                line("cylinder force".into(), s, 1.0, |x| x.csm_cylinder_force_n),
                dashed(line("set-point".into(), s, 1.0, |x| x.csm_set_point_n)),
                line("net vertical force on the buoy".into(), s, 1.0, |x| {
                    x.csm_force_n
                }),
            ],
        });
        panels.push(Panel {
            title: format!("{label}: CSM pressures"),
            y_label: "pressure (bar)".into(),
            series: vec![
                line("node (HP accumulator)".into(), s, 1e-5, |x| {
                    x.csm_node_pressure_pa
                }),
                line("LP line".into(), s, 1e-5, |x| x.csm_low_pressure_pa),
            ],
        });
        panels.push(Panel {
            title: format!("{label}: CSM pump and drain valve"),
            y_label: "command (+ pump, − valve)".into(),
            series: vec![line("command".into(), s, 1.0, |x| x.csm_valve_command)],
        });
    }
    panels
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_series_is_drawn_with_its_label() {
        let panel = Panel {
            title: "p".into(),
            y_label: "y".into(),
            series: vec![
                Series {
                    label: "alpha".into(),
                    points: vec![(0.0, 1.0), (1.0, 2.0), (2.0, 0.5)],
                    dashed: false,
                },
                Series {
                    label: "beta".into(),
                    points: vec![(0.0, 0.0), (2.0, 3.0)],
                    dashed: true,
                },
            ],
        };
        let svg = render_svg("heading", &[panel.clone(), panel]).unwrap_or_default();
        assert_eq!(svg.matches("alpha").count(), 2, "{svg}");
        assert_eq!(svg.matches("beta").count(), 2);
        assert!(svg.contains("heading"));
        // A solid line is one polyline; the dashed one is drawn in pieces.
        assert!(svg.matches("<polyline").count() >= 4);
    }
}
