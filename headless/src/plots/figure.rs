//! A figure as data — a grid of panels, each of line series or a heat map — and the one
//! drawing of it onto any plotters backend: SVG text, or an RGB bitmap encoded as PNG.
//! Text is laid out (both formats) and rasterised (PNG) with the embedded Noto Sans.

use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

/// Series colours, in order (the validation plots' palette).
pub const COLOURS: [RGBColor; 6] = [
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];
/// The wave elevation's colour.
pub const WAVE_GREY: RGBColor = RGBColor(150, 150, 150);
/// A heat map cell without a value.
const MISSING_GREY: RGBColor = RGBColor(215, 215, 215);

/// The font family every text of a figure uses.
const FAMILY: &str = "sans-serif";

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mark {
    /// A solid line of this width.
    Line(u32),
    /// A dashed line.
    Dashed,
    /// A line with a filled circle at each point.
    LinePoints,
    /// Hollow circles only.
    Points,
}

/// One series of a line panel: points in data coordinates; a non-finite y breaks the line.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text (empty: no legend entry).
    pub label: String,
    /// (x, y) in the panel's units.
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub colour: RGBColor,
    /// Line, dashes or markers.
    pub mark: Mark,
}

/// A heat map: cell (i, j) at the i-th x value and j-th y value, evenly spaced whatever
/// the values are (the grid is a list of settings, not a continuum).
#[derive(Debug, Clone)]
pub struct Heatmap {
    /// Values along x (column labels).
    pub x_values: Vec<f64>,
    /// Values along y (row labels), bottom to top.
    pub y_values: Vec<f64>,
    /// Cell values, `cells[j * x_values.len() + i]`; `None` is drawn grey.
    pub cells: Vec<Option<f64>>,
    /// Text written in each cell, indexed as `cells` (lines split at `\n`; empty, or
    /// shorter than `cells`: no text), black or white as the cell's colour needs.
    pub notes: Vec<String>,
}

/// A waterfall: along x the steps of a ledger, per step one floating bar per series
/// (side by side), from the running total before the step to the one after it.
#[derive(Debug, Clone)]
pub struct Waterfall {
    /// The steps, left to right (the x axis's labels).
    pub steps: Vec<String>,
    /// The series (models), each with one bar per step.
    pub series: Vec<WaterfallSeries>,
    /// Per step, a text above its bars (e.g. the series' difference); may be empty.
    pub step_notes: Vec<String>,
}

/// One series of a waterfall.
#[derive(Debug, Clone)]
pub struct WaterfallSeries {
    /// Legend text.
    pub label: String,
    /// Colour.
    pub colour: RGBColor,
    /// Per step, (from, to) in the panel's units.
    pub bars: Vec<(f64, f64)>,
}

impl Waterfall {
    /// The x extent of series `k`'s bar at step `i` (cell units): the bars of a step
    /// share 0.8 of its cell, side by side.
    pub fn bar_x(&self, i: usize, k: usize) -> (f64, f64) {
        let m = self.series.len().max(1) as f64;
        let w = 0.8 / m;
        let x0 = i as f64 - 0.4 + w * k as f64;
        (x0, x0 + w)
    }
}

/// What a panel shows.
#[derive(Debug, Clone)]
pub enum Content {
    /// Line series.
    Lines(Vec<Series>),
    /// A heat map (coloured on the figure's colour bar).
    Heatmap(Heatmap),
    /// Floating bars of a ledger.
    Waterfall(Waterfall),
}

/// Where a panel's legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Legend {
    /// No legend.
    None,
    /// Upper left corner.
    UpperLeft,
    /// Upper right corner.
    UpperRight,
    /// Lower right corner.
    LowerRight,
}

/// One panel.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Caption above the panel.
    pub title: String,
    /// x axis description.
    pub x_label: String,
    /// y axis description.
    pub y_label: String,
    /// x range; `None`: the data's range with a small margin.
    pub x_range: Option<(f64, f64)>,
    /// Vertical marker lines (x, legend text), dotted, across the panel.
    pub x_markers: Vec<(f64, String)>,
    /// Series or heat map.
    pub content: Content,
    /// Legend position.
    pub legend: Legend,
}

/// The colour scale shared by a figure's heat maps, drawn as a bar at the right.
#[derive(Debug, Clone)]
pub struct ColourBar {
    /// What the colour means.
    pub label: String,
    /// The values at the bottom and top of the scale.
    pub range: (f64, f64),
}

/// A figure: a title and a grid of panels, `columns` wide, filled row by row.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Heading.
    pub title: String,
    /// Panels per row.
    pub columns: usize,
    /// Size of one panel in pixels.
    pub panel_px: (u32, u32),
    /// The panels.
    pub panels: Vec<Panel>,
    /// The heat maps' colour scale.
    pub colour_bar: Option<ColourBar>,
}

const TITLE_PX: u32 = 50;
const COLOUR_BAR_PX: u32 = 120;

impl Figure {
    /// Rows of the grid.
    pub fn rows(&self) -> usize {
        self.panels.len().div_ceil(self.columns.max(1)).max(1)
    }

    /// The figure's size in pixels.
    pub fn size_px(&self) -> (u32, u32) {
        let bar = if self.colour_bar.is_some() {
            COLOUR_BAR_PX
        } else {
            0
        };
        (
            self.panel_px.0 * self.columns.max(1) as u32 + bar,
            TITLE_PX + self.panel_px.1 * self.rows() as u32,
        )
    }

    /// The figure as an SVG document.
    pub fn svg(&self) -> Result<String, String> {
        ensure_font()?;
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, self.size_px()).into_drawing_area();
            draw(&root, self)?;
        }
        Ok(svg)
    }

    /// The figure as a PNG image (8-bit RGB).
    pub fn png(&self) -> Result<Vec<u8>, String> {
        ensure_font()?;
        let (w, h) = self.size_px();
        let mut rgb = vec![0u8; w as usize * h as usize * 3];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
            draw(&root, self)?;
        }
        let mut bytes = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut bytes, w, h);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut writer = enc.write_header().map_err(err)?;
            writer.write_image_data(&rgb).map_err(err)?;
            writer.finish().map_err(err)?;
        }
        Ok(bytes)
    }
}

fn err<E: std::fmt::Display>(e: E) -> String {
    format!("cannot draw the plot: {e}")
}

/// Registers the embedded Noto Sans (SIL Open Font Licence) as the figures' font, once:
/// plotters lays text out and rasterises it with ab_glyph, so no system font is needed.
pub fn ensure_font() -> Result<(), String> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FAMILY, FontStyle::Normal, notosans::REGULAR_TTF)
                .and_then(|()| {
                    plotters::style::register_font(FAMILY, FontStyle::Bold, notosans::BOLD_TTF)
                })
                .map_err(|_| "the embedded Noto Sans font cannot be read".to_string())
        })
        .clone()
}

/// The range of `values` with a `margin` share on each side; never empty.
pub fn padded_range(values: impl Iterator<Item = f64>, margin: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * margin).max(1e-6 * hi.abs().max(1.0));
    (lo - pad, hi + pad)
}

/// Viridis at a few stops (matplotlib's), interpolated linearly.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// The colour of `value` on a scale from `range.0` (dark blue) to `range.1` (yellow).
pub fn scale_colour(value: f64, range: (f64, f64)) -> RGBColor {
    let span = range.1 - range.0;
    let u = if span > 0.0 {
        ((value - range.0) / span).clamp(0.0, 1.0)
    } else {
        1.0
    };
    let x = u * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * f).round() as u8;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Short label of a grid value: as few digits as it needs.
pub fn value_label(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let body = root.titled(&fig.title, (FAMILY, 22)).map_err(err)?;
    let (grid, bar) = match &fig.colour_bar {
        Some(bar) => {
            let w = body.dim_in_pixel().0;
            let (g, b) = body.split_horizontally(w.saturating_sub(COLOUR_BAR_PX));
            (g, Some((b, bar)))
        }
        None => (body, None),
    };
    let range = fig.colour_bar.as_ref().map(|b| b.range);
    let areas = grid.split_evenly((fig.rows(), fig.columns.max(1)));
    for (area, panel) in areas.iter().zip(&fig.panels) {
        match &panel.content {
            Content::Lines(series) => draw_lines(area, panel, series)?,
            Content::Heatmap(map) => draw_heatmap(area, panel, map, range.unwrap_or((0.0, 1.0)))?,
            Content::Waterfall(w) => draw_waterfall(area, panel, w)?,
        }
    }
    if let Some((area, bar)) = bar {
        draw_colour_bar(&area, bar)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// The runs of consecutive finite points of a series.
fn finite_runs(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut runs = vec![Vec::new()];
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            if let Some(run) = runs.last_mut() {
                run.push((x, y));
            }
        } else if runs.last().is_some_and(|r| !r.is_empty()) {
            runs.push(Vec::new());
        }
    }
    runs.retain(|r| !r.is_empty());
    runs
}

fn draw_lines<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    series: &[Series],
) -> Result<(), String> {
    let (x_lo, x_hi) = panel.x_range.unwrap_or_else(|| {
        padded_range(
            series.iter().flat_map(|s| {
                s.points
                    .iter()
                    .filter(|p| p.1.is_finite())
                    .map(|p| p.0)
                    .collect::<Vec<_>>()
            }),
            0.04,
        )
    });
    let (y_lo, y_hi) = padded_range(
        series.iter().flat_map(|s| s.points.iter().map(|p| p.1)),
        0.05,
    );
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FAMILY, 16))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)
        .map_err(err)?;
    chart
        .configure_mesh()
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 14))
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(err)?;
    for (x, label) in &panel.x_markers {
        let style = BLACK.mix(0.6);
        let dashes = DashedLineSeries::new([(*x, y_lo), (*x, y_hi)], 4, 4, style.stroke_width(1));
        let drawn = chart.draw_series(dashes).map_err(err)?;
        if !label.is_empty() {
            drawn.label(label.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x + 9, y - 5), (x + 9, y + 5)], style)
            });
        }
    }
    for s in series {
        let colour = s.colour;
        let runs = finite_runs(&s.points);
        let mut labelled = false;
        for run in &runs {
            let pts = run.iter().copied();
            let anno = match s.mark {
                Mark::Line(width) => chart
                    .draw_series(LineSeries::new(pts, colour.stroke_width(width)))
                    .map_err(err)?,
                Mark::Dashed => chart
                    .draw_series(DashedLineSeries::new(pts, 8, 5, colour.stroke_width(2)))
                    .map_err(err)?,
                Mark::LinePoints => {
                    chart
                        .draw_series(run.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                        .map_err(err)?;
                    chart
                        .draw_series(LineSeries::new(pts, colour.stroke_width(2)))
                        .map_err(err)?
                }
                Mark::Points => chart
                    .draw_series(pts.map(|p| Circle::new(p, 5, colour.stroke_width(1))))
                    .map_err(err)?,
            };
            if !labelled && !s.label.is_empty() {
                labelled = true;
                let mark = s.mark;
                anno.label(s.label.as_str())
                    .legend(move |c| legend_mark(mark, colour, c));
            }
        }
        if runs.is_empty() && !s.label.is_empty() {
            // No value to draw: the legend still says which series it is.
            let mark = s.mark;
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(err)?
                .label(format!("{} (no values)", s.label))
                .legend(move |c| legend_mark(mark, colour, c));
        }
    }
    draw_legend(&mut chart, panel.legend)
}

/// A legend entry: a short line, dashes, a dot on a line or a ring, as the series is
/// drawn (one composition whatever the mark; the parts it does not have are transparent,
/// which neither backend draws).
fn legend_mark<'e, DB: DrawingBackend + 'e>(
    mark: Mark,
    colour: RGBColor,
    (x, y): (i32, i32),
) -> impl IntoDynElement<'e, DB, (i32, i32)> + 'e {
    let (line, dash, dot, ring) = match mark {
        Mark::Line(_) => (1.0, 0.0, 0.0, 0.0),
        Mark::Dashed => (0.0, 1.0, 0.0, 0.0),
        Mark::LinePoints => (1.0, 0.0, 1.0, 0.0),
        Mark::Points => (0.0, 0.0, 0.0, 1.0),
    };
    EmptyElement::at((x, y))
        + PathElement::new(vec![(0, 0), (20, 0)], colour.mix(line).stroke_width(2))
        + PathElement::new(vec![(0, 0), (7, 0)], colour.mix(dash).stroke_width(2))
        + PathElement::new(vec![(13, 0), (20, 0)], colour.mix(dash).stroke_width(2))
        + Circle::new((10, 0), 3, colour.mix(dot).filled())
        + Circle::new((10, 0), 5, colour.mix(ring).stroke_width(1))
}

/// A categorical axis of `n` cells: cell i is centred on i, key points at every centre.
struct Cells {
    n: usize,
    inner: plotters::coord::types::RangedCoordf64,
}

impl Cells {
    fn new(n: usize) -> Self {
        Cells {
            n,
            inner: (-0.5..n as f64 - 0.5).into(),
        }
    }

    /// The cell whose centre `v` is.
    fn index_of(&self, v: f64) -> Option<usize> {
        let i = v.round();
        ((v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < self.n).then_some(i as usize)
    }
}

impl Ranged for Cells {
    type FormatOption = plotters::coord::ranged1d::NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: plotters::coord::ranged1d::KeyPointHint>(&self, _hint: Hint) -> Vec<f64> {
        (0..self.n).map(|i| i as f64).collect()
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}

impl plotters::coord::ranged1d::ValueFormatter<f64> for Cells {
    fn format(value: &f64) -> String {
        value_label(*value)
    }
}

fn draw_heatmap<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    map: &Heatmap,
    range: (f64, f64),
) -> Result<(), String> {
    let (nx, ny) = (map.x_values.len(), map.y_values.len());
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FAMILY, 16))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(Cells::new(nx), Cells::new(ny))
        .map_err(err)?;
    let (x_cells, y_cells) = (Cells::new(nx), Cells::new(ny));
    let x_label = |v: &f64| {
        x_cells
            .index_of(*v)
            .map(|i| value_label(map.x_values[i]))
            .unwrap_or_default()
    };
    let y_label = |v: &f64| {
        y_cells
            .index_of(*v)
            .map(|i| value_label(map.y_values[i]))
            .unwrap_or_default()
    };
    chart
        .configure_mesh()
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 14))
        .disable_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .x_label_formatter(&x_label)
        .y_label_formatter(&y_label)
        .draw()
        .map_err(err)?;
    let cells = (0..ny).flat_map(|j| (0..nx).map(move |i| (i, j)));
    chart
        .draw_series(cells.map(|(i, j)| {
            let colour = match map.cells.get(j * nx + i).copied().flatten() {
                Some(v) if v.is_finite() => scale_colour(v, range),
                _ => MISSING_GREY,
            };
            let (x, y) = (i as f64, j as f64);
            Rectangle::new([(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)], colour.filled())
        }))
        .map_err(err)?;
    let cell_px = chart.plotting_area().dim_in_pixel().1 as f64 / ny.max(1) as f64;
    for (k, note) in map.notes.iter().enumerate().take(nx * ny) {
        let lines: Vec<&str> = note.lines().filter(|l| !l.is_empty()).collect();
        if lines.is_empty() {
            continue;
        }
        let (i, j) = (k % nx, k / nx);
        let ink = match map.cells.get(k).copied().flatten() {
            Some(v) if v.is_finite() && luminance(scale_colour(v, range)) < 0.45 => WHITE,
            _ => BLACK,
        };
        let style = TextStyle::from((FAMILY, NOTE_PX).into_font())
            .color(&ink)
            .pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Center,
            ));
        let step = (NOTE_PX as f64 + 3.0) / cell_px.max(1.0);
        let mid = (lines.len() as f64 - 1.0) / 2.0;
        chart
            .draw_series(lines.iter().enumerate().map(|(n, line)| {
                let y = j as f64 + (mid - n as f64) * step;
                Text::new(line.to_string(), (i as f64, y), style.clone())
            }))
            .map_err(err)?;
    }
    Ok(())
}

/// Height of a heat map cell's text, px.
const NOTE_PX: u32 = 12;

/// Relative luminance of a colour (0 black, 1 white), to pick the ink of a cell's text.
fn luminance(c: RGBColor) -> f64 {
    (0.2126 * c.0 as f64 + 0.7152 * c.1 as f64 + 0.0722 * c.2 as f64) / 255.0
}

fn draw_waterfall<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    w: &Waterfall,
) -> Result<(), String> {
    let n = w.steps.len();
    let (y_lo, y_hi) = padded_range(
        w.series
            .iter()
            .flat_map(|s| s.bars.iter().flat_map(|&(a, b)| [a, b]))
            .chain([0.0]),
        0.08,
    );
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FAMILY, 16))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(Cells::new(n), y_lo..y_hi)
        .map_err(err)?;
    let cells = Cells::new(n);
    let x_label = |v: &f64| {
        cells
            .index_of(*v)
            .and_then(|i| w.steps.get(i).cloned())
            .unwrap_or_default()
    };
    chart
        .configure_mesh()
        .label_style((FAMILY, 12))
        .axis_desc_style((FAMILY, 14))
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .x_label_formatter(&x_label)
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(err)?;
    for (k, s) in w.series.iter().enumerate() {
        let colour = s.colour;
        chart
            .draw_series(s.bars.iter().enumerate().map(|(i, &(a, b))| {
                let (x0, x1) = w.bar_x(i, k);
                Rectangle::new([(x0, a.min(b)), (x1, a.max(b))], colour.filled())
            }))
            .map_err(err)?
            .label(s.label.as_str())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], colour.filled()));
    }
    for (i, note) in w.step_notes.iter().enumerate() {
        if note.is_empty() {
            continue;
        }
        let top = w
            .series
            .iter()
            .filter_map(|s| s.bars.get(i))
            .map(|&(a, b)| a.max(b))
            .fold(f64::NEG_INFINITY, f64::max);
        if top.is_finite() {
            let style = TextStyle::from((FAMILY, 11).into_font()).color(&BLACK).pos(
                plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Bottom,
                ),
            );
            chart
                .draw_series(std::iter::once(Text::new(
                    note.clone(),
                    (i as f64, top),
                    style,
                )))
                .map_err(err)?;
        }
    }
    draw_legend(&mut chart, panel.legend)
}

/// Draws the legend of a panel's series where `legend` puts it (nowhere for none).
fn draw_legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    legend: Legend,
) -> Result<(), String> {
    if let Some(position) = legend_position(legend) {
        chart
            .configure_series_labels()
            .position(position)
            .label_font((FAMILY, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

/// Where plotters puts a panel's legend.
fn legend_position(legend: Legend) -> Option<SeriesLabelPosition> {
    match legend {
        Legend::None => None,
        Legend::UpperLeft => Some(SeriesLabelPosition::UpperLeft),
        Legend::UpperRight => Some(SeriesLabelPosition::UpperRight),
        Legend::LowerRight => Some(SeriesLabelPosition::LowerRight),
    }
}

fn draw_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    bar: &ColourBar,
) -> Result<(), String> {
    const STEPS: usize = 64;
    let (lo, hi) = if bar.range.1 > bar.range.0 {
        bar.range
    } else {
        (bar.range.0, bar.range.0 + 1.0)
    };
    let mut chart = ChartBuilder::on(area)
        .margin_top(40)
        .margin_bottom(52)
        .margin_right(8)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(err)?;
    // Plotters' own labels stop at five decimals, which repeats the labels of a tiny
    // scale (a spread of 1e-5): such a scale is labelled in scientific notation, any
    // other as plotters labels it.
    let tiny = lo.abs().max(hi.abs()) < 1e-3;
    let label = |v: &f64| {
        if tiny {
            format!("{v:.1e}")
        } else {
            plotters::data::float::FloatPrettyPrinter {
                allow_scientific: false,
                min_decimal: 1,
                max_decimal: 5,
            }
            .print(*v)
        }
    };
    chart
        .configure_mesh()
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 14))
        .disable_mesh()
        .disable_x_axis()
        .y_desc(bar.label.as_str())
        .y_label_formatter(&label)
        .draw()
        .map_err(err)?;
    let step = (hi - lo) / STEPS as f64;
    chart
        .draw_series((0..STEPS).map(|k| {
            let v0 = lo + step * k as f64;
            Rectangle::new(
                [(0.0, v0), (1.0, v0 + step)],
                scale_colour(v0 + 0.5 * step, (lo, hi)).filled(),
            )
        }))
        .map_err(err)?;
    Ok(())
}
