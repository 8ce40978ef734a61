//! The study's figures of a sweep (a folder with `results.csv`, as `wec sweep` writes):
//! amplitude ratio, mean generated power and heave-mode efficiency against the load
//! coefficient R_u, a curve per wave period, a panel per buoy mass (rows) × wave height
//! (columns); a heat map of the heave-mode efficiency over period × R_u in the same grid
//! of panels (one per mass and height, on one colour scale); and, with `optima.csv`, the
//! optimum R_u against the period, a curve per mass, a panel per wave height.
//!
//! results.csv is `run,model,<axis keys…>,<summary figures…>`: the axes are the columns
//! after `model` up to the first summary figure (the serialised `twin::energy::Summary`,
//! nested objects flattened with dots). An axis other than the plotted ones with several
//! values — `model` included — gives one set of figures per combination of its values.
//!
//! A sweep with both models over `pto.backlash_m` and `frame.tilt_deg` gets the
//! lumped-vs-multibody maps of [`maps`] (besides the figures above when it also has the
//! load and period axes).

pub mod maps;

use std::collections::{BTreeSet, HashMap};
use std::path::Path;

use twin::energy::{MultibodyFigures, Summary};

use super::figure::{
    padded_range, value_label, ColourBar, Content, Figure, Heatmap, Legend, Mark, Panel, Series,
    COLOURS,
};
use super::table::Table;
use crate::error::{CliError, CliResult};

/// The load coefficient axis (x of the curves).
pub const LOAD: &str = "pto.load_coefficient";
/// The wave period axis (a curve each).
pub const PERIOD: &str = "wave.period_s";
/// The buoy mass axis (a row of panels each).
pub const MASS: &str = "buoy.mass_kg";
/// The wave height axis (a column of panels each).
pub const HEIGHT: &str = "wave.height_m";
/// The figure of the heat map.
pub const EFFICIENCY: &str = "heave_efficiency";

/// A figure of results.csv drawn against R_u.
struct Quantity {
    column: &'static str,
    file: &'static str,
    title: &'static str,
    axis: &'static str,
    scale: f64,
}

const QUANTITIES: [Quantity; 3] = [
    Quantity {
        column: "amplitude_ratio",
        file: "amplitude_ratio",
        title: "Amplitude ratio (buoy / wave amplitude) against R_u",
        axis: "amplitude ratio",
        scale: 1.0,
    },
    Quantity {
        column: "mean_generated_power_w",
        file: "mean_generated_power",
        title: "Mean generated power against R_u",
        axis: "mean generated power (W)",
        scale: 1.0,
    },
    Quantity {
        column: EFFICIENCY,
        file: "efficiency",
        title: "Heave-mode efficiency P_g / (½·P_c) against R_u",
        axis: "heave-mode efficiency (%)",
        scale: 100.0,
    },
];

const LOAD_AXIS: &str = "R_u (N·m·s/rad)";

/// The column names of every summary figure, as results.csv carries them.
pub fn summary_columns() -> BTreeSet<String> {
    fn flatten(prefix: &str, v: &serde_json::Value, out: &mut BTreeSet<String>) {
        match v {
            serde_json::Value::Object(map) => {
                for (k, v) in map {
                    let key = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    flatten(&key, v, out);
                }
            }
            _ => {
                out.insert(prefix.to_string());
            }
        }
    }
    let summary = Summary {
        multibody: Some(MultibodyFigures::default()),
        ..Summary::default()
    };
    let mut out = BTreeSet::new();
    if let Ok(v) = serde_json::to_value(&summary) {
        flatten("", &v, &mut out);
    }
    out
}

/// The axis columns of results.csv: after `model` (or `run`) up to the first summary
/// figure.
fn axis_columns(table: &Table) -> Vec<usize> {
    let figures = summary_columns();
    let start = table
        .find("model")
        .or_else(|| table.find("run"))
        .map(|i| i + 1)
        .unwrap_or(0);
    (start..table.header.len())
        .take_while(|&i| !figures.contains(&table.header[i]))
        .collect()
}

/// Rows that share the values of the axes not plotted; `key` names them (empty when
/// every such axis has one value).
#[derive(Debug, Clone)]
pub struct Group {
    /// (column, value) of each axis not plotted that has several values.
    pub key: Vec<(String, String)>,
    /// Row indices, in file order.
    pub rows: Vec<usize>,
}

impl Group {
    /// The file name suffix of the group's figures: `-key=value…` (empty for none).
    pub fn suffix(&self) -> String {
        self.key
            .iter()
            .map(|(k, v)| {
                let v: String = v
                    .chars()
                    .map(|c| {
                        if c.is_ascii_alphanumeric() || "._-".contains(c) {
                            c
                        } else {
                            '_'
                        }
                    })
                    .collect();
                format!("-{k}={v}")
            })
            .collect()
    }

    /// The title suffix: ` — key = value, …`.
    fn caption(&self) -> String {
        if self.key.is_empty() {
            return String::new();
        }
        let parts: Vec<String> = self.key.iter().map(|(k, v)| format!("{k} = {v}")).collect();
        format!(" — {}", parts.join(", "))
    }
}

/// Groups the rows by the values of the columns `others` that take several values, in
/// the order the combinations first appear.
fn groups(table: &Table, others: &[usize]) -> Vec<Group> {
    let varying: Vec<usize> = others
        .iter()
        .copied()
        .filter(|&c| {
            let first = table.text(0, c);
            (0..table.rows.len()).any(|r| table.text(r, c) != first)
        })
        .collect();
    let mut out: Vec<Group> = Vec::new();
    for r in 0..table.rows.len() {
        let key: Vec<(String, String)> = varying
            .iter()
            .map(|&c| (table.header[c].clone(), table.text(r, c).to_string()))
            .collect();
        match out.iter_mut().find(|g| g.key == key) {
            Some(g) => g.rows.push(r),
            None => out.push(Group { key, rows: vec![r] }),
        }
    }
    out
}

/// Sorted distinct values.
fn distinct(values: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = values.collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// One row of a sweep, on the plotted axes.
#[derive(Debug, Clone, Copy)]
struct Cell {
    mass_kg: Option<f64>,
    height_m: Option<f64>,
    period_s: f64,
    load: f64,
    row: usize,
}

/// The plotted axes of one group's rows, checked to name each row once.
struct Grid {
    cells: Vec<Cell>,
    masses_kg: Vec<Option<f64>>,
    heights_m: Vec<Option<f64>>,
    periods_s: Vec<f64>,
    loads: Vec<f64>,
}

fn options(v: Vec<Option<f64>>) -> Vec<Option<f64>> {
    let some = distinct(v.iter().flatten().copied());
    if some.is_empty() {
        vec![None]
    } else {
        some.into_iter().map(Some).collect()
    }
}

impl Grid {
    fn new(table: &Table, group: &Group, cols: &AxisCols) -> CliResult<Grid> {
        let mut cells = Vec::with_capacity(group.rows.len());
        let mut seen: HashMap<[u64; 4], usize> = HashMap::new();
        for &r in &group.rows {
            let opt = |c: Option<usize>| c.map(|c| table.required_number(r, c)).transpose();
            let cell = Cell {
                mass_kg: opt(cols.mass)?,
                height_m: opt(cols.height)?,
                period_s: table.required_number(r, cols.period)?,
                load: table.required_number(r, cols.load)?,
                row: r,
            };
            let bits = [
                cell.mass_kg.unwrap_or(f64::NAN).to_bits(),
                cell.height_m.unwrap_or(f64::NAN).to_bits(),
                cell.period_s.to_bits(),
                cell.load.to_bits(),
            ];
            if let Some(&other) = seen.get(&bits) {
                return Err(CliError::bad(format!(
                    "{}: lines {} and {} have the same {PERIOD}, {LOAD}, {MASS} and {HEIGHT}; \
                     a column that varies between them is not among the axis columns (after \
                     `model`, before the first summary figure)",
                    table.path.display(),
                    table.rows[other].0,
                    table.rows[r].0
                )));
            }
            seen.insert(bits, r);
            cells.push(cell);
        }
        Ok(Grid {
            masses_kg: options(cells.iter().map(|c| c.mass_kg).collect()),
            heights_m: options(cells.iter().map(|c| c.height_m).collect()),
            periods_s: distinct(cells.iter().map(|c| c.period_s)),
            loads: distinct(cells.iter().map(|c| c.load)),
            cells,
        })
    }

    /// (mass, height, title) of each panel, row by row.
    fn panels(&self) -> Vec<(Option<f64>, Option<f64>, String)> {
        let mut out = Vec::new();
        for &m in &self.masses_kg {
            for &h in &self.heights_m {
                let mut parts = Vec::new();
                if let Some(m) = m {
                    parts.push(format!("M = {} kg", value_label(m)));
                }
                if let Some(h) = h {
                    parts.push(format!("H = {} m", value_label(h)));
                }
                out.push((m, h, parts.join(", ")));
            }
        }
        out
    }

    fn in_panel(&self, m: Option<f64>, h: Option<f64>) -> impl Iterator<Item = &Cell> {
        self.cells
            .iter()
            .filter(move |c| c.mass_kg == m && c.height_m == h)
    }
}

/// Where the plotted axes are in results.csv.
struct AxisCols {
    load: usize,
    period: usize,
    mass: Option<usize>,
    height: Option<usize>,
}

/// The sweep figures of `dir`: (file stem, figure), from results.csv and, when present,
/// optima.csv: the study's figures when results.csv has the load and period axes, the
/// lumped-vs-multibody maps when it has both models over backlash and tilt (one of the
/// two is needed).
pub fn sweep_figures(dir: &Path) -> CliResult<Vec<(String, Figure)>> {
    let table = Table::read(&dir.join("results.csv"))?;
    let maps = maps::map_figures(&table)?;
    if maps.is_empty() || (table.find(LOAD).is_some() && table.find(PERIOD).is_some()) {
        let mut figures = study_figures(dir, &table)?;
        figures.extend(maps);
        return Ok(figures);
    }
    Ok(maps)
}

/// The study's figures of results.csv (and optima.csv): curves against R_u, the
/// efficiency heat map, the optimum loads.
fn study_figures(dir: &Path, table: &Table) -> CliResult<Vec<(String, Figure)>> {
    let cols = AxisCols {
        load: table.column(LOAD, "the x axis of the sweep figures")?,
        period: table.column(PERIOD, "a curve per wave period")?,
        mass: table.find(MASS),
        height: table.find(HEIGHT),
    };
    let mut values = Vec::new();
    for q in &QUANTITIES {
        values.push(table.column(q.column, "a summary figure the sweep figures plot")?);
    }
    let plotted = [Some(cols.load), Some(cols.period), cols.mass, cols.height];
    let mut others: Vec<usize> = axis_columns(table)
        .into_iter()
        .filter(|c| !plotted.contains(&Some(*c)))
        .collect();
    if let Some(m) = table.find("model") {
        others.insert(0, m);
    }
    let mut figures = Vec::new();
    for group in groups(table, &others) {
        let grid = Grid::new(table, &group, &cols)?;
        for (q, &col) in QUANTITIES.iter().zip(&values) {
            let fig = curves_figure(table, &grid, &group, q, col)?;
            figures.push((format!("{}{}", q.file, group.suffix()), fig));
        }
        let fig = heatmap_figure(table, &grid, &group, values[2])?;
        figures.push((format!("efficiency_heatmap{}", group.suffix()), fig));
    }
    let optima = dir.join("optima.csv");
    if optima.is_file() {
        figures.extend(optima_figures(&Table::read(&optima)?)?);
    }
    Ok(figures)
}

fn curves_figure(
    table: &Table,
    grid: &Grid,
    group: &Group,
    q: &Quantity,
    col: usize,
) -> CliResult<Figure> {
    let mut panels = Vec::new();
    for (k, (m, h, title)) in grid.panels().into_iter().enumerate() {
        let mut series = Vec::new();
        for (i, &t) in grid.periods_s.iter().enumerate() {
            let mut cells: Vec<&Cell> = grid.in_panel(m, h).filter(|c| c.period_s == t).collect();
            cells.sort_by(|a, b| a.load.total_cmp(&b.load));
            let mut points = Vec::with_capacity(cells.len());
            for c in cells {
                let v = table.number(c.row, col)?.unwrap_or(f64::NAN);
                points.push((c.load, v * q.scale));
            }
            series.push(Series {
                label: format!("T = {} s", value_label(t)),
                points,
                colour: COLOURS[i % COLOURS.len()],
                mark: Mark::LinePoints,
            });
        }
        panels.push(Panel {
            title,
            x_label: LOAD_AXIS.into(),
            y_label: q.axis.into(),
            x_range: Some(padded_range(grid.loads.iter().copied(), 0.04)),
            x_markers: Vec::new(),
            content: Content::Lines(series),
            legend: if k == 0 {
                Legend::UpperRight
            } else {
                Legend::None
            },
        });
    }
    Ok(Figure {
        title: format!("{}{}", q.title, group.caption()),
        columns: grid.heights_m.len(),
        panel_px: (460, 330),
        panels,
        colour_bar: None,
    })
}

fn heatmap_figure(table: &Table, grid: &Grid, group: &Group, col: usize) -> CliResult<Figure> {
    let (nx, ny) = (grid.loads.len(), grid.periods_s.len());
    let mut panels = Vec::new();
    let mut all = Vec::new();
    for (m, h, title) in grid.panels() {
        let mut cells = vec![None; nx * ny];
        for c in grid.in_panel(m, h) {
            let i = grid.loads.iter().position(|&l| l == c.load);
            let j = grid.periods_s.iter().position(|&t| t == c.period_s);
            if let (Some(i), Some(j)) = (i, j) {
                let v = table.number(c.row, col)?.map(|v| v * 100.0);
                all.extend(v);
                cells[j * nx + i] = v;
            }
        }
        panels.push(Panel {
            title,
            x_label: LOAD_AXIS.into(),
            y_label: "wave period T (s)".into(),
            x_range: None,
            x_markers: Vec::new(),
            content: Content::Heatmap(Heatmap {
                x_values: grid.loads.clone(),
                y_values: grid.periods_s.clone(),
                cells,
                notes: Vec::new(),
            }),
            legend: Legend::None,
        });
    }
    let range = colour_range(&all);
    Ok(Figure {
        title: format!(
            "Heave-mode efficiency P_g / (½·P_c) over wave period × R_u{}",
            group.caption()
        ),
        columns: grid.heights_m.len(),
        panel_px: (460, 330),
        panels,
        colour_bar: Some(ColourBar {
            label: "heave-mode efficiency (%)".into(),
            range,
        }),
    })
}

/// The colour scale of heat maps: the finite values' smallest to largest ((0, 1) for
/// none).
fn colour_range(values: &[f64]) -> (f64, f64) {
    let finite = || values.iter().copied().filter(|v| v.is_finite());
    let range = (
        finite().fold(f64::INFINITY, f64::min),
        finite().fold(f64::NEG_INFINITY, f64::max),
    );
    if range.0.is_finite() {
        range
    } else {
        (0.0, 1.0)
    }
}

/// The columns of optima.csv that are not axes.
const OPTIMA_VALUES: [&str; 5] = [
    "grid_best_load_coefficient",
    "grid_best_power_w",
    "best_load_coefficient",
    "best_power_w",
    "evaluations",
];

/// optima.csv (`model,<other axis keys…>,grid_best_load_coefficient,grid_best_power_w,
/// best_load_coefficient,best_power_w,evaluations`): the optimum R_u against the wave
/// period, a curve per mass (refined optimum as a line, the grid's best as rings), a
/// panel per wave height.
pub fn optima_figures(table: &Table) -> CliResult<Vec<(String, Figure)>> {
    let period = table.column(PERIOD, "the x axis of the optimum-load figure")?;
    let best = table.column("best_load_coefficient", "the refined optimum R_u")?;
    let grid_best = table.find("grid_best_load_coefficient");
    let mass = table.find(MASS);
    let height = table.find(HEIGHT);
    let plotted = [Some(period), mass, height];
    let others: Vec<usize> = (0..table.header.len())
        .filter(|c| !plotted.contains(&Some(*c)))
        .filter(|&c| !OPTIMA_VALUES.contains(&table.header[c].as_str()))
        .collect();
    let mut figures = Vec::new();
    for group in groups(table, &others) {
        let opt = |r: usize, c: Option<usize>| c.map(|c| table.required_number(r, c)).transpose();
        let mut rows = Vec::new();
        for &r in &group.rows {
            rows.push((opt(r, mass)?, opt(r, height)?, r));
        }
        let masses = options(rows.iter().map(|x| x.0).collect());
        let heights = options(rows.iter().map(|x| x.1).collect());
        let mut panels = Vec::new();
        for (k, &h) in heights.iter().enumerate() {
            let mut series = Vec::new();
            for (i, &m) in masses.iter().enumerate() {
                let mut these: Vec<(f64, usize)> = Vec::new();
                for &(rm, rh, r) in &rows {
                    if rm == m && rh == h {
                        these.push((table.required_number(r, period)?, r));
                    }
                }
                these.sort_by(|a, b| a.0.total_cmp(&b.0));
                let name = m
                    .map(|m| format!("M = {} kg", value_label(m)))
                    .unwrap_or_else(|| "optimum".into());
                let colour = COLOURS[i % COLOURS.len()];
                let mut refined = Vec::new();
                let mut on_grid = Vec::new();
                for &(t, r) in &these {
                    refined.push((t, table.number(r, best)?.unwrap_or(f64::NAN)));
                    if let Some(g) = grid_best {
                        on_grid.push((t, table.number(r, g)?.unwrap_or(f64::NAN)));
                    }
                }
                series.push(Series {
                    label: name.clone(),
                    points: refined,
                    colour,
                    mark: Mark::LinePoints,
                });
                if grid_best.is_some() {
                    series.push(Series {
                        label: format!("{name}, best on the grid"),
                        points: on_grid,
                        colour,
                        mark: Mark::Points,
                    });
                }
            }
            panels.push(Panel {
                title: h
                    .map(|h| format!("H = {} m", value_label(h)))
                    .unwrap_or_default(),
                x_label: "wave period T (s)".into(),
                y_label: "optimum R_u (N·m·s/rad)".into(),
                x_range: None,
                x_markers: Vec::new(),
                content: Content::Lines(series),
                legend: if k == 0 {
                    Legend::LowerRight
                } else {
                    Legend::None
                },
            });
        }
        figures.push((
            format!("optimum_load{}", group.suffix()),
            Figure {
                title: format!(
                    "Optimum load coefficient against wave period{}",
                    group.caption()
                ),
                columns: heights.len().min(4),
                panel_px: (460, 330),
                panels,
                colour_bar: None,
            },
        ));
    }
    Ok(figures)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::plots::figure::scale_colour;

    #[test]
    fn summary_columns_are_the_serialised_names_flattened() {
        let names = summary_columns();
        for n in [
            "amplitude_ratio",
            "mean_generated_power_w",
            EFFICIENCY,
            "energy_audit.residual_j",
        ] {
            assert!(names.contains(n), "{n} missing from {names:?}");
        }
        assert!(!names.contains("energy_audit"));
        assert!(!names.contains(LOAD));
    }

    #[test]
    fn axes_end_at_the_first_summary_figure_and_groups_follow_varying_axes() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("results.csv");
        std::fs::write(
            &path,
            "run,model,frame.tilt_deg,wave.period_s,pto.load_coefficient,sim_time_s,x.y\n\
             0,lumped,0,1.5,0.1,60,1\n1,lumped,10,1.5,0.1,60,2\n2,lumped,0,2,0.1,60,3\n",
        )
        .unwrap();
        let t = Table::read(&path).unwrap();
        assert_eq!(axis_columns(&t), vec![2, 3, 4]);
        let g = groups(&t, &[1, 2]);
        assert_eq!(g.len(), 2);
        assert_eq!(g[0].rows, vec![0, 2]);
        assert_eq!(g[1].suffix(), "-frame.tilt_deg=10");
    }

    /// An expected cell: (case, backlash_m, tilt_deg), the mean and spread of
    /// (E_mb − E_l)/E_l in %, the mean impact loss in J.
    #[derive(Debug, Clone, Copy)]
    struct Expected {
        at: (usize, f64, f64),
        mean: f64,
        spread: f64,
        impact: f64,
    }

    /// A cell read back from a map's SVG: (column, row from the bottom), its value
    /// through the colour scale, its text.
    #[derive(Debug)]
    struct Drawn {
        at: (usize, usize),
        value: f64,
        text: String,
    }

    /// A results.csv of both models over backlash × tilt × two cases × three replicates:
    /// the lumped energy a closed form of tilt and case (backlash ignored, the
    /// replicates within 1e-9), the multibody one losing 4 %/mm of backlash and, from
    /// 1 mm, spreading by a replicate-dependent 2 % (the chaotic runs). Returns the
    /// expected cells.
    fn backlash_tilt_results(path: &Path) -> Vec<Expected> {
        let backlash_m = [0.0, 0.0005, 0.001, 0.002];
        let tilt_deg = [0.0, 10.0];
        let cases = [("0.084", "3.142"), ("0.17", "2.618")];
        let replicates = [0.0, 1e-6, 2e-6];
        let mut text = format!(
            "run,model,pto.backlash_m,frame.tilt_deg,wave.height_m,wave.frequency_rad_s,\
             replicate:buoy.initial_position_m,sim_time_s,{},{}\n",
            maps::ENERGY,
            maps::IMPACT_LOSS
        );
        let lumped = |c: usize, t: f64, r: usize| {
            (40.0 + 160.0 * c as f64) * (1.0 + 0.002 * t) * (1.0 + 1e-9 * r as f64)
        };
        let multibody = |c: usize, b: f64, t: f64, r: usize| {
            let chaos = if b >= 0.001 {
                0.02 * (r as f64 - 1.0)
            } else {
                0.0
            };
            lumped(c, t, 0) * (1.0 - 40.0 * b) * (1.0 - 0.001 * t) * (1.0 + chaos)
        };
        let impact = |c: usize, b: f64, t: f64, r: usize| {
            1500.0 * b * (1.0 + c as f64) * (1.0 + 0.01 * t) + 0.01 * r as f64
        };
        let mut run = 0;
        for (model, mb) in [("lumped", false), ("multibody", true)] {
            for &b in &backlash_m {
                for &t in &tilt_deg {
                    for (c, (h, w)) in cases.iter().enumerate() {
                        for (r, x0) in replicates.iter().enumerate() {
                            let (e, i) = if mb {
                                (multibody(c, b, t, r), impact(c, b, t, r).to_string())
                            } else {
                                (lumped(c, t, r), String::new())
                            };
                            text.push_str(&format!(
                                "{run},{model},{b},{t},{h},{w},{x0},30,{e},{i}\n"
                            ));
                            run += 1;
                        }
                    }
                }
            }
        }
        std::fs::write(path, text).unwrap();
        let mut expected = Vec::new();
        for &b in &backlash_m {
            for &t in &tilt_deg {
                for c in 0..cases.len() {
                    let d: Vec<f64> = (0..replicates.len())
                        .map(|r| {
                            100.0 * (multibody(c, b, t, r) - lumped(c, t, r)) / lumped(c, t, r)
                        })
                        .collect();
                    let mean = d.iter().sum::<f64>() / d.len() as f64;
                    let spread = d.iter().copied().fold(f64::MIN, f64::max)
                        - d.iter().copied().fold(f64::MAX, f64::min);
                    let i = (0..replicates.len())
                        .map(|r| impact(c, b, t, r))
                        .sum::<f64>()
                        / replicates.len() as f64;
                    expected.push(Expected {
                        at: (c, b, t),
                        mean,
                        spread,
                        impact: i,
                    });
                }
            }
        }
        expected
    }

    /// The cells of a heat-map figure's SVG read back through its colour scale (the
    /// nearest colour of the scale, `range` as the figure's colour bar): per panel (left
    /// to right) the values by (column, row from the bottom), with the text drawn in each.
    fn read_cells(svg: &str, panels: usize, range: (f64, f64)) -> Vec<Vec<Drawn>> {
        use quick_xml::events::Event;
        let mut reader = quick_xml::Reader::from_str(svg);
        let mut rects: Vec<(String, f64, f64, f64, f64)> = Vec::new();
        let mut texts: Vec<(f64, f64, String)> = Vec::new();
        let mut open: Option<(f64, f64, String)> = None;
        let attr = |e: &quick_xml::events::BytesStart<'_>, k: &str| -> String {
            e.attributes()
                .flatten()
                .find(|a| a.key.as_ref() == k.as_bytes())
                .map(|a| a.unescape_value().unwrap().into_owned())
                .unwrap_or_default()
        };
        let num = |e: &quick_xml::events::BytesStart<'_>, k: &str| -> f64 {
            attr(e, k).parse().unwrap_or(f64::NAN)
        };
        loop {
            match reader.read_event().unwrap() {
                Event::Start(e) if e.name().as_ref() == b"text" => {
                    open = Some((num(&e, "x"), num(&e, "y"), String::new()));
                }
                Event::Text(t) => {
                    if let Some(o) = open.as_mut() {
                        o.2.push_str(t.decode().unwrap().trim());
                    }
                }
                Event::End(e) if e.name().as_ref() == b"text" => texts.extend(open.take()),
                Event::Empty(e) if e.name().as_ref() == b"rect" => rects.push((
                    attr(&e, "fill"),
                    num(&e, "x"),
                    num(&e, "y"),
                    num(&e, "width"),
                    num(&e, "height"),
                )),
                Event::Eof => break,
                _ => {}
            }
        }
        let scale: Vec<(f64, [i32; 3])> = (0..=20_000)
            .map(|k| {
                let v = range.0 + (range.1 - range.0) * k as f64 / 20_000.0;
                let c = scale_colour(v, range);
                (v, [c.0 as i32, c.1 as i32, c.2 as i32])
            })
            .collect();
        let value_of = |fill: &str| -> f64 {
            let hex = |i: usize| i32::from_str_radix(&fill[i..i + 2], 16).unwrap();
            let c = [hex(1), hex(3), hex(5)];
            let d = |s: &[i32; 3]| (0..3).map(|k| (s[k] - c[k]).pow(2)).sum::<i32>();
            scale
                .iter()
                .min_by_key(|(_, s)| d(s))
                .map(|(v, _)| *v)
                .unwrap()
        };
        (0..panels)
            .map(|p| {
                let (x0, x1) = (p as f64 * 460.0, (p + 1) as f64 * 460.0);
                let cells: Vec<_> = rects
                    .iter()
                    .filter(|r| r.4 > 20.0 && r.0 != "#FFFFFF" && r.0 != "none")
                    .filter(|r| r.1 + r.3 / 2.0 >= x0 && r.1 + r.3 / 2.0 < x1)
                    .collect();
                let xs: BTreeSet<i64> = cells.iter().map(|r| r.1 as i64).collect();
                let ys: BTreeSet<i64> = cells.iter().map(|r| r.2 as i64).collect();
                let xs: Vec<i64> = xs.into_iter().collect();
                let ys: Vec<i64> = ys.into_iter().rev().collect();
                cells
                    .iter()
                    .map(|r| {
                        let i = xs.iter().position(|&x| x == r.1 as i64).unwrap();
                        let j = ys.iter().position(|&y| y == r.2 as i64).unwrap();
                        let inside: Vec<&str> = texts
                            .iter()
                            .filter(|t| {
                                t.0 > r.1 && t.0 < r.1 + r.3 && t.1 > r.2 && t.1 < r.2 + r.4
                            })
                            .map(|t| t.2.as_str())
                            .collect();
                        Drawn {
                            at: (i, j),
                            value: value_of(&r.0),
                            text: inside.join("\n"),
                        }
                    })
                    .collect()
            })
            .collect()
    }

    /// Whether the drawn cells (read back) are the expected values (case → panel,
    /// backlash → column, tilt → row) within a share `tol` of the colour scale, and each
    /// cell's text starts with the value; `Err` names the first cell that is not.
    fn check_cells(
        drawn: &[Vec<Drawn>],
        expected: &[((usize, f64, f64), f64)],
        backlash_m: &[f64],
        tilt_deg: &[f64],
        range: (f64, f64),
        tol: f64,
    ) -> Result<(), String> {
        for &((c, b, t), want) in expected {
            let i = backlash_m.iter().position(|&x| x == b).unwrap();
            let j = tilt_deg.iter().position(|&x| x == t).unwrap();
            let Some(Drawn {
                value: got, text, ..
            }) = drawn[c].iter().find(|d| d.at == (i, j))
            else {
                return Err(format!("case {c}, {b} m, {t}°: no cell drawn"));
            };
            if (got - want).abs() > tol * (range.1 - range.0) {
                return Err(format!(
                    "case {c}, {b} m, {t}°: drawn {got}, results.csv gives {want}"
                ));
            }
            let first = text.lines().next().unwrap_or("").trim_end_matches('%');
            let written: f64 = first.parse().map_err(|_| format!("cell text {text:?}"))?;
            if (written - want).abs() > 0.006 * want.abs().max(1.0) {
                return Err(format!(
                    "case {c}, {b} m, {t}°: written {written}, results.csv gives {want}"
                ));
            }
        }
        Ok(())
    }

    #[test]
    fn backlash_tilt_maps_draw_the_paired_differences_of_results_csv() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("results.csv");
        let expected = backlash_tilt_results(&path);
        let table = Table::read(&path).unwrap();
        // No load axis: the maps alone.
        let figures = sweep_figures(dir.path()).unwrap();
        let stems: Vec<&str> = figures.iter().map(|(s, _)| s.as_str()).collect();
        assert_eq!(
            stems,
            [
                "difference_map",
                "difference_spread_map",
                "impact_loss_map",
                "lumped_tilt"
            ]
        );
        // The cells as data: each the mean (and spread) over the three paired replicates.
        let cells = maps::differences(&table).unwrap().unwrap();
        assert_eq!(cells.len(), expected.len());
        for (cell, e) in cells.iter().zip(&expected) {
            let ((c, b, t), mean, spread, impact) = (e.at, e.mean, e.spread, e.impact);
            assert_eq!((cell.backlash_m, cell.tilt_deg, cell.replicates), (b, t, 3));
            assert_eq!(cell.case[0].1, ["0.084", "0.17"][c]);
            assert!(
                (100.0 * cell.relative_difference - mean).abs() < 1e-9,
                "{cell:?}"
            );
            assert!((100.0 * cell.relative_difference_spread - spread).abs() < 1e-9);
            assert!((cell.impact_loss_j - impact).abs() < 1e-9);
        }
        assert!(cells.iter().any(|c| c.relative_difference_spread > 0.03));
        // The drawn map: every cell read back through the colour scale and its text.
        let (_, fig) = &figures[0];
        let range = fig.colour_bar.as_ref().unwrap().range;
        let svg = fig.svg().unwrap();
        let drawn = read_cells(&svg, 2, range);
        assert_eq!(drawn.iter().map(Vec::len).collect::<Vec<_>>(), [8, 8]);
        let backlash_m = [0.0, 0.0005, 0.001, 0.002];
        let tilt_deg = [0.0, 10.0];
        let means: Vec<((usize, f64, f64), f64)> =
            expected.iter().map(|e| (e.at, e.mean)).collect();
        check_cells(&drawn, &means, &backlash_m, &tilt_deg, range, 0.01).unwrap();
        // The spread is written below the value in the chaotic cells.
        let chaotic = drawn[1].iter().find(|d| d.at == (3, 1)).unwrap();
        let spread: f64 = chaotic.text.split("Δ ").nth(1).unwrap().parse().unwrap();
        let want = expected.iter().find(|e| e.at == (1, 0.002, 10.0)).unwrap();
        assert!(
            want.spread > 3.0 && (spread - want.spread).abs() < 0.006,
            "{chaotic:?}"
        );
        // A wrong cell fails the check.
        let mut wrong = means.clone();
        wrong[5].1 += 0.2 * (range.1 - range.0);
        let e = check_cells(&drawn, &wrong, &backlash_m, &tilt_deg, range, 0.01).unwrap_err();
        assert!(e.contains("drawn"), "{e}");
        // The impact-loss map and the spread map through their own scales.
        for (k, pick) in [(1usize, 2usize), (2, 3)] {
            let fig = &figures[k].1;
            let range = fig.colour_bar.as_ref().unwrap().range;
            let drawn = read_cells(&fig.svg().unwrap(), 2, range);
            let want: Vec<((usize, f64, f64), f64)> = expected
                .iter()
                .map(|e| (e.at, [e.mean, e.spread, e.impact][pick - 1]))
                .collect();
            check_cells(&drawn, &want, &backlash_m, &tilt_deg, range, 0.01)
                .unwrap_or_else(|e| panic!("{}: {e}", figures[k].0));
        }
    }

    #[test]
    fn the_maps_pair_runs_of_one_scenario_and_refuse_an_ambiguous_table() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("results.csv");
        // One multibody run has no lumped partner (another replicate value): its cell
        // takes the one pair; a cell with none is missing.
        std::fs::write(
            &path,
            format!(
                "run,model,pto.backlash_m,frame.tilt_deg,replicate:buoy.initial_position_m,{},{}\n\
                 0,lumped,0,0,0,100,\n1,lumped,0.001,0,0,100,\n2,multibody,0,0,0,99,0.1\n\
                 3,multibody,0,0,0.000001,50,0.3\n4,multibody,0.001,0,0.000002,90,1\n",
                maps::ENERGY,
                maps::IMPACT_LOSS
            ),
        )
        .unwrap();
        let cells = maps::differences(&Table::read(&path).unwrap())
            .unwrap()
            .unwrap();
        assert_eq!(cells.len(), 2);
        assert_eq!(cells[0].replicates, 1);
        assert!((cells[0].relative_difference + 0.01).abs() < 1e-12);
        assert!((cells[0].impact_loss_j - 0.2).abs() < 1e-12);
        assert_eq!(cells[1].replicates, 0);
        assert!(cells[1].relative_difference.is_nan());
        // Two lumped rows with the same axis values: which is the baseline is unknown.
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::write(&path, text.replace("1,lumped,0.001", "1,lumped,0")).unwrap();
        let e = maps::differences(&Table::read(&path).unwrap())
            .unwrap_err()
            .to_string();
        assert!(e.contains("results.csv: lines 2 and 3"), "{e}");
        // One model only: no maps, and no load axis is bad input as before.
        std::fs::write(&path, text.replace("multibody", "lumped")).unwrap();
        assert!(maps::differences(&Table::read(&path).unwrap())
            .unwrap()
            .is_none());
        let e = sweep_figures(dir.path()).unwrap_err().to_string();
        assert!(e.contains("no column `pto.load_coefficient`"), "{e}");
    }
}
