//! The overlay plot of a drifted signal: the reference and the run on top, their
//! difference below with the allowed band, the time of the largest difference marked.
//!
//! The PNG is drawn here with a small rasteriser and the renderer's built-in bitmap font
//! (`render::font`), so it needs no system font and no library beyond `png`; the SVG is
//! drawn with plotters' SVG backend as `plots` draws its figures (text left to the viewer).

use plotters::prelude::*;

use crate::plots::{y_range, COLOURS};
use crate::render::font;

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
    fn difference(&self) -> Vec<f64> {
        self.got
            .iter()
            .zip(self.expected)
            .map(|(g, e)| g - e)
            .collect()
    }

    fn time_range(&self) -> (f64, f64) {
        let lo = self.time_s.first().copied().unwrap_or(0.0);
        let hi = self.time_s.last().copied().unwrap_or(1.0);
        if hi > lo {
            (lo, hi)
        } else {
            (lo, lo + 1.0)
        }
    }

    fn note(&self) -> String {
        format!(
            "max diff {} {} at t = {} s",
            tick_label(self.max_difference, self.max_difference.abs()),
            self.unit,
            tick_label(self.time_of_max_s, 0.01)
        )
    }
}

const REFERENCE: RGBColor = COLOURS[1];
const GOT: RGBColor = COLOURS[0];
const MARKER: RGBColor = RGBColor(255, 127, 14);
const GRID: [u8; 3] = [225, 225, 225];
const INK: [u8; 3] = [30, 30, 30];

fn rgb(c: RGBColor) -> [u8; 3] {
    [c.0, c.1, c.2]
}

/// Tick positions: multiples of 1, 2 or 5 × 10^k, about `n` of them, inside [lo, hi].
fn ticks(lo: f64, hi: f64, n: usize) -> (Vec<f64>, f64) {
    let span = (hi - lo).abs().max(1e-300);
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    let list = (first..=last).map(|k| k as f64 * step).collect();
    (list, step)
}

/// A tick label with as many decimals as the step needs (exponent form for very large
/// or small numbers).
fn tick_label(v: f64, step: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs().max(step.abs());
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.2e}");
    }
    let decimals = (-(step.abs().max(1e-12)).log10().floor()).clamp(0.0, 6.0) as usize;
    format!("{v:.decimals$}")
}

/// An RGBA image to draw on.
struct Canvas {
    width: usize,
    height: usize,
    rgba: Vec<u8>,
}

/// A panel's pixel rectangle and data ranges.
#[derive(Clone, Copy)]
struct Frame {
    left: usize,
    top: usize,
    width: usize,
    height: usize,
    t: (f64, f64),
    y: (f64, f64),
}

impl Frame {
    fn px(&self, t: f64, y: f64) -> (f64, f64) {
        let x = self.left as f64 + (t - self.t.0) / (self.t.1 - self.t.0) * self.width as f64;
        let yy = self.top as f64 + (self.y.1 - y) / (self.y.1 - self.y.0) * self.height as f64;
        (x, yy)
    }
}

impl Canvas {
    fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            rgba: vec![255; width * height * 4],
        }
    }

    fn dot(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            return;
        }
        let o = (y as usize * self.width + x as usize) * 4;
        self.rgba[o..o + 3].copy_from_slice(&c);
        self.rgba[o + 3] = 255;
    }

    /// A line `thick` pixels wide (Bresenham, squares along it), clipped to `clip`.
    fn line(&mut self, a: (f64, f64), b: (f64, f64), c: [u8; 3], thick: i64, clip: &Frame) {
        if ![a.0, a.1, b.0, b.1].iter().all(|v| v.is_finite()) {
            return;
        }
        let (mut x0, mut y0) = (a.0.round() as i64, a.1.round() as i64);
        let (x1, y1) = (b.0.round() as i64, b.1.round() as i64);
        let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
        let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
        let mut err = dx + dy;
        let (l, t) = (clip.left as i64, clip.top as i64);
        let (r, btm) = (l + clip.width as i64, t + clip.height as i64);
        // Bounded: at most dx − dy + 1 points.
        for _ in 0..=(dx - dy) {
            for ox in 0..thick {
                for oy in 0..thick {
                    let (x, y) = (x0 + ox - thick / 2, y0 + oy - thick / 2);
                    if x >= l && x <= r && y >= t && y <= btm {
                        self.dot(x, y, c);
                    }
                }
            }
            if x0 == x1 && y0 == y1 {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x0 += sx;
            }
            if e2 <= dx {
                err += dx;
                y0 += sy;
            }
        }
    }

    fn hline(&mut self, x0: usize, x1: usize, y: usize, c: [u8; 3], dash: usize) {
        for x in x0..=x1 {
            if dash == 0 || ((x - x0) / dash).is_multiple_of(2) {
                self.dot(x as i64, y as i64, c);
            }
        }
    }

    fn vline(&mut self, x: usize, y0: usize, y1: usize, c: [u8; 3], dash: usize) {
        for y in y0..=y1 {
            if dash == 0 || ((y - y0) / dash).is_multiple_of(2) {
                self.dot(x as i64, y as i64, c);
            }
        }
    }

    fn text(&mut self, x: usize, y: usize, scale: usize, c: [u8; 3], s: &str) {
        font::draw_text(&mut self.rgba, self.width, self.height, x, y, scale, c, s);
    }

    /// Axes, grid and tick labels of a panel.
    fn axes(&mut self, f: &Frame, y_label: &str, x_labels: bool) {
        let (yt, ystep) = ticks(f.y.0, f.y.1, 5);
        for v in &yt {
            let (_, py) = f.px(f.t.0, *v);
            let py = py.round() as usize;
            self.hline(f.left, f.left + f.width, py, GRID, 0);
            let label = tick_label(*v, ystep);
            let w = font::text_width(&label, 1);
            self.text(
                f.left.saturating_sub(w + 6),
                py.saturating_sub(3),
                1,
                INK,
                &label,
            );
        }
        let (xt, xstep) = ticks(f.t.0, f.t.1, 8);
        for v in &xt {
            let (px, _) = f.px(*v, f.y.0);
            let px = px.round() as usize;
            self.vline(px, f.top, f.top + f.height, GRID, 0);
            if x_labels {
                let label = tick_label(*v, xstep);
                let w = font::text_width(&label, 1);
                self.text(
                    px.saturating_sub(w / 2),
                    f.top + f.height + 6,
                    1,
                    INK,
                    &label,
                );
            }
        }
        self.hline(f.left, f.left + f.width, f.top, INK, 0);
        self.hline(f.left, f.left + f.width, f.top + f.height, INK, 0);
        self.vline(f.left, f.top, f.top + f.height, INK, 0);
        self.vline(f.left + f.width, f.top, f.top + f.height, INK, 0);
        self.text(f.left + 6, f.top + 6, 1, INK, y_label);
    }

    fn series(&mut self, f: &Frame, t: &[f64], v: &[f64], c: [u8; 3], thick: i64) {
        for i in 1..t.len().min(v.len()) {
            self.line(f.px(t[i - 1], v[i - 1]), f.px(t[i], v[i]), c, thick, f);
        }
    }
}

/// Image size of the PNG overlay.
pub const PNG_SIZE: (usize, usize) = (960, 560);

/// The overlay as an RGBA image of [`PNG_SIZE`].
pub fn overlay_rgba(o: &Overlay) -> Vec<u8> {
    let (width, height) = PNG_SIZE;
    let mut c = Canvas::new(width, height);
    let t = o.time_range();
    let diff = o.difference();
    let top = Frame {
        left: 90,
        top: 64,
        width: width - 110,
        height: 270,
        t,
        y: y_range(&[o.expected.to_vec(), o.got.to_vec()]),
    };
    let mut band = vec![diff.clone()];
    if let Some(m) = o.max_tolerance {
        band.push(vec![-m, m]);
    }
    let bottom = Frame {
        top: 370,
        height: 150,
        y: y_range(&band),
        ..top
    };
    c.text(12, 10, 2, INK, o.title);
    // Legend.
    let mut x = 12;
    for (label, colour) in [("reference", rgb(REFERENCE)), ("got", rgb(GOT))] {
        c.hline(x, x + 24, 41, colour, 0);
        c.hline(x, x + 24, 42, colour, 0);
        x += 30;
        c.text(x, 38, 1, INK, label);
        x += font::text_width(label, 1) + 24;
    }
    c.vline(x, 36, 46, rgb(MARKER), 0);
    c.text(x + 8, 38, 1, INK, &o.note());

    c.axes(&top, o.unit, false);
    c.series(&top, o.time_s, o.expected, rgb(REFERENCE), 3);
    c.series(&top, o.time_s, o.got, rgb(GOT), 1);
    c.axes(&bottom, &format!("got - reference ({})", o.unit), true);
    if let Some(m) = o.max_tolerance {
        for level in [m, -m] {
            let (_, py) = bottom.px(t.0, level);
            if py >= bottom.top as f64 && py <= (bottom.top + bottom.height) as f64 {
                c.hline(
                    bottom.left,
                    bottom.left + bottom.width,
                    py.round() as usize,
                    INK,
                    6,
                );
            }
        }
    }
    c.series(&bottom, o.time_s, &diff, rgb(GOT), 1);
    for f in [&top, &bottom] {
        let (px, _) = f.px(o.time_of_max_s, f.y.0);
        if px.is_finite() {
            c.vline(px.round() as usize, f.top, f.top + f.height, rgb(MARKER), 4);
        }
    }
    let label = "time (s)";
    let w = font::text_width(label, 1);
    c.text(
        bottom.left + (bottom.width - w) / 2,
        height - 16,
        1,
        INK,
        label,
    );
    c.rgba
}

/// The overlay as an SVG document.
pub fn overlay_svg(o: &Overlay) -> Result<String, String> {
    let err = |e: &dyn std::fmt::Display| format!("cannot draw the plot: {e}");
    let (t0, t1) = o.time_range();
    let diff = o.difference();
    let mut band = vec![diff.clone()];
    if let Some(m) = o.max_tolerance {
        band.push(vec![-m, m]);
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (960, 640)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let root = root
            .titled(o.title, ("sans-serif", 20))
            .map_err(|e| err(&e))?;
        let (upper, lower) = root.split_vertically(380);
        let (lo, hi) = y_range(&[o.expected.to_vec(), o.got.to_vec()]);
        let mut chart = ChartBuilder::on(&upper)
            .caption(o.note(), ("sans-serif", 14))
            .margin(12)
            .x_label_area_size(30)
            .y_label_area_size(70)
            .build_cartesian_2d(t0..t1, lo..hi)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .y_desc(o.unit)
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| err(&e))?;
        let points = |v: &[f64]| -> Vec<(f64, f64)> {
            o.time_s.iter().copied().zip(v.iter().copied()).collect()
        };
        chart
            .draw_series(LineSeries::new(
                points(o.expected),
                REFERENCE.stroke_width(3),
            ))
            .map_err(|e| err(&e))?
            .label("reference")
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], REFERENCE.stroke_width(3))
            });
        chart
            .draw_series(LineSeries::new(points(o.got), GOT.stroke_width(1)))
            .map_err(|e| err(&e))?
            .label("got")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], GOT.stroke_width(1)));
        chart
            .draw_series(LineSeries::new(
                vec![(o.time_of_max_s, lo), (o.time_of_max_s, hi)],
                MARKER.stroke_width(1),
            ))
            .map_err(|e| err(&e))?;
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;

        let (lo, hi) = y_range(&band);
        let mut chart = ChartBuilder::on(&lower)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(t0..t1, lo..hi)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc(format!("got − reference ({})", o.unit))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| err(&e))?;
        if let Some(m) = o.max_tolerance {
            for level in [m, -m] {
                chart
                    .draw_series(LineSeries::new(
                        vec![(t0, level), (t1, level)],
                        BLACK.mix(0.5).stroke_width(1),
                    ))
                    .map_err(|e| err(&e))?;
            }
        }
        chart
            .draw_series(LineSeries::new(points(&diff), GOT.stroke_width(1)))
            .map_err(|e| err(&e))?;
        chart
            .draw_series(LineSeries::new(
                vec![(o.time_of_max_s, lo), (o.time_of_max_s, hi)],
                MARKER.stroke_width(1),
            ))
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn overlay<'a>(t: &'a [f64], e: &'a [f64], g: &'a [f64]) -> Overlay<'a> {
        Overlay {
            title: "case/multibody: rack_mesh_up_force_n",
            unit: "N",
            time_s: t,
            expected: e,
            got: g,
            time_of_max_s: 6.0,
            max_difference: 2.0,
            max_tolerance: Some(0.5),
        }
    }

    fn count(rgba: &[u8], c: RGBColor) -> usize {
        rgba.chunks(4).filter(|p| p[..3] == rgb(c)).count()
    }

    #[test]
    fn ticks_are_round_numbers_inside_the_range() {
        let (t, step) = ticks(0.0, 20.0, 8);
        assert_eq!(step, 5.0);
        assert_eq!(t, [0.0, 5.0, 10.0, 15.0, 20.0]);
        let (t, step) = ticks(-0.013, 0.021, 5);
        assert!((step - 0.01).abs() < 1e-15, "{step}");
        assert_eq!(t.len(), 4);
        assert!(t[0] >= -0.013 && t[3] <= 0.021, "{t:?}");
        assert_eq!(tick_label(0.02, 0.01), "0.02");
        assert_eq!(tick_label(12000.0, 2000.0), "12000");
        assert_eq!(tick_label(2.5e-7, 1e-7), "2.50e-7");
    }

    #[test]
    fn the_png_overlay_draws_both_series_and_marks_the_largest_difference() {
        let t: Vec<f64> = (0..=100).map(|i| i as f64 * 0.1).collect();
        let e: Vec<f64> = t.iter().map(|x| x.sin()).collect();
        let g: Vec<f64> = t
            .iter()
            .map(|x| x.sin() + if (*x - 6.0).abs() < 0.5 { 2.0 } else { 0.0 })
            .collect();
        let rgba = overlay_rgba(&overlay(&t, &e, &g));
        assert_eq!(rgba.len(), PNG_SIZE.0 * PNG_SIZE.1 * 4);
        assert!(count(&rgba, REFERENCE) > 500, "reference line drawn");
        assert!(count(&rgba, GOT) > 500, "run's line drawn");
        // The marker at t = 6 s: x = 90 + 6/10 × 850 = 600, dashed through both panels.
        let marker_rows = (64..334)
            .filter(|y| {
                let o = (y * PNG_SIZE.0 + 600) * 4;
                rgba[o..o + 3] == rgb(MARKER)
            })
            .count();
        assert!(marker_rows > 60, "{marker_rows}");
        // Without a drift the difference panel's line is flat at zero: the run's colour
        // appears only where it overlaps nothing else, so far fewer pixels.
        let flat = overlay_rgba(&overlay(&t, &e, &e));
        assert!(count(&flat, GOT) < count(&rgba, GOT));
    }

    #[test]
    fn the_svg_overlay_holds_both_series() {
        let t = [0.0, 1.0, 2.0];
        let svg = overlay_svg(&overlay(&t, &[0.0, 1.0, 0.0], &[0.0, 1.5, 0.0])).unwrap();
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains("reference") && svg.contains("got"));
        assert!(svg.matches("<polyline").count() >= 4, "{svg}");
    }
}
