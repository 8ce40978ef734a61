//! The overlay plot of a drifted signal: the reference and the run on top, their
//! difference below with the allowed band, the time of the largest difference marked.
//! A [`Figure`] of `plots`, drawn as PNG and SVG with the embedded font.

use crate::plots::figure::{Content, Figure, Legend, Mark, Panel, Series, COLOURS, WAVE_GREY};

/// What an overlay shows.
#[derive(Debug, Clone, Copy)]
pub struct Overlay<'a> {
    /// Heading (case, model, signal).
    pub title: &'a str,
    /// The signal's unit.
    pub unit: &'a str,
    /// Sample times.
    pub time_s: &'a [f64],
    /// Reference values.
    pub expected: &'a [f64],
    /// The run's values.
    pub got: &'a [f64],
    /// When the difference is largest.
    pub time_of_max_s: f64,
    /// The largest difference.
    pub max_difference: f64,
    /// The allowed largest difference, if bounded.
    pub max_tolerance: Option<f64>,
}

impl Overlay<'_> {
    fn points(&self, values: impl IntoIterator<Item = f64>) -> Vec<(f64, f64)> {
        self.time_s.iter().copied().zip(values).collect()
    }

    /// The figure: overlay above, difference (with the ± tolerance) below, both with the
    /// time of the largest difference marked.
    pub fn figure(&self) -> Figure {
        let marker = vec![(
            self.time_of_max_s,
            format!(
                "largest difference {:.4e} {} at t = {:.3} s",
                self.max_difference, self.unit, self.time_of_max_s
            ),
        )];
        let (t0, t1) = (
            self.time_s.first().copied().unwrap_or(0.0),
            self.time_s.last().copied().unwrap_or(1.0),
        );
        let x_range = Some((t0, if t1 > t0 { t1 } else { t0 + 1.0 }));
        let mut difference = vec![Series {
            label: "got − reference".into(),
            points: self.points(self.got.iter().zip(self.expected).map(|(g, e)| g - e)),
            colour: COLOURS[0],
            mark: Mark::Line(1),
        }];
        if let Some(m) = self.max_tolerance {
            for (label, level) in [("± tolerance", m), ("", -m)] {
                difference.push(Series {
                    label: label.into(),
                    points: vec![(t0, level), (t1, level)],
                    colour: WAVE_GREY,
                    mark: Mark::Dashed,
                });
            }
        }
        Figure {
            title: self.title.to_string(),
            columns: 1,
            panel_px: (960, 300),
            panels: vec![
                Panel {
                    title: "reference and run".into(),
                    x_label: "time (s)".into(),
                    y_label: self.unit.into(),
                    x_range,
                    x_markers: marker.clone(),
                    content: Content::Lines(vec![
                        Series {
                            label: "reference".into(),
                            points: self.points(self.expected.iter().copied()),
                            colour: COLOURS[1],
                            mark: Mark::Line(3),
                        },
                        Series {
                            label: "got".into(),
                            points: self.points(self.got.iter().copied()),
                            colour: COLOURS[0],
                            mark: Mark::Line(1),
                        },
                    ]),
                    legend: Legend::UpperLeft,
                },
                Panel {
                    title: "difference".into(),
                    x_label: "time (s)".into(),
                    y_label: format!("got − reference ({})", self.unit),
                    x_range,
                    x_markers: marker,
                    content: Content::Lines(difference),
                    legend: Legend::UpperLeft,
                },
            ],
            colour_bar: None,
        }
    }
}
