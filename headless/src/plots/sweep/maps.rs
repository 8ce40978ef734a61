//! The lumped-vs-multibody maps of a sweep over gear backlash and frame tilt (as
//! assets/sweeps/backlash-tilt.toml): with both models and the axes `pto.backlash_m` and
//! `frame.tilt_deg` in results.csv,
//!
//! - `difference_map`: the relative difference of the window's generated energy,
//!   (E_mb − E_l)/E_l, over backlash (x) × tilt (y), a panel per wave case, one colour
//!   scale; each cell the mean over the replicates, its spread (max − min) written below;
//! - `difference_spread_map` (with replicates): that spread alone, where the runs are
//!   chaotic;
//! - `impact_loss_map`: the energy the multibody runs' backlash impacts dissipate over the
//!   window ([`IMPACT_LOSS`]), the same layout;
//! - `lumped_tilt`: the lumped baseline's generated energy against tilt, a curve per case,
//!   and its change from the smallest tilt.
//!
//! A multibody row is paired with the lumped row that has the same value in every axis
//! column — backlash (which the lumped model ignores), tilt, the case's keys and the
//! replicate — so each replicate's difference is of two runs of one scenario. The case is
//! every other axis column (the sweep's pairings and any further axis): a panel per
//! combination. The replicate column is the one results.csv marks with
//! [`REPLICATE_PREFIX`].

use std::collections::HashMap;

use twin::sweep::file::REPLICATE_PREFIX;
use twin::ModelKind;

use super::super::figure::{
    padded_range, value_label, ColourBar, Content, Figure, Heatmap, Legend, Mark, Panel, Series,
    COLOURS,
};
use super::super::table::Table;
use super::{axis_columns, colour_range};
use crate::error::{CliError, CliResult};

/// The backlash axis (x of the maps).
pub const BACKLASH: &str = "pto.backlash_m";
/// The tilt axis (y of the maps).
pub const TILT: &str = "frame.tilt_deg";
/// The figure the models are compared on: the window's generated energy.
pub const ENERGY: &str = "generated_energy_j";
/// The figure of the impact-loss map: the part of the multibody model's coupling loss
/// over the window that its backlash impacts dissipated (`twin::impacts`).
pub const IMPACT_LOSS: &str = "multibody.impact_loss_j";

/// A wave case: (column, value) of every axis column other than backlash, tilt and the
/// replicate.
pub type Case = Vec<(String, String)>;

/// One cell of the maps: a case at one backlash and tilt, over its replicates.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    /// The case.
    pub case: Case,
    /// Gear backlash, m.
    pub backlash_m: f64,
    /// Frame tilt, °.
    pub tilt_deg: f64,
    /// Replicates with both models' energies.
    pub replicates: usize,
    /// Lumped E_g over the window, mean over those replicates.
    pub lumped_energy_j: f64,
    /// Multibody E_g over the window, mean over those replicates.
    pub multibody_energy_j: f64,
    /// (E_mb − E_l)/E_l, mean over the replicates.
    pub relative_difference: f64,
    /// Its max − min over the replicates.
    pub relative_difference_spread: f64,
    /// The multibody runs' impact loss, mean over the replicates.
    pub impact_loss_j: f64,
    /// Its max − min over the replicates.
    pub impact_loss_spread_j: f64,
}

/// The rows of one cell: per replicate (its values), the lumped and the multibody row.
struct CellRows {
    case: Vec<String>,
    backlash_m: f64,
    tilt_deg: f64,
    replicates: Vec<(Vec<String>, [Option<usize>; 2])>,
}

/// Where the maps' columns are in results.csv.
struct Columns {
    model: usize,
    backlash: usize,
    tilt: usize,
    case: Vec<usize>,
    replicate: Vec<usize>,
    energy: usize,
    impact: usize,
}

impl Columns {
    /// `None` unless the table has both models and the backlash and tilt columns.
    fn of(table: &Table) -> CliResult<Option<Columns>> {
        let (Some(model), Some(backlash), Some(tilt)) =
            (table.find("model"), table.find(BACKLASH), table.find(TILT))
        else {
            return Ok(None);
        };
        let has = |m: ModelKind| (0..table.rows.len()).any(|r| table.text(r, model) == m.name());
        if !(has(ModelKind::Lumped) && has(ModelKind::Multibody)) {
            return Ok(None);
        }
        let axes = axis_columns(table);
        let replicate: Vec<usize> = axes
            .iter()
            .copied()
            .filter(|&c| table.header[c].starts_with(REPLICATE_PREFIX))
            .collect();
        let case = axes
            .iter()
            .copied()
            .filter(|&c| c != backlash && c != tilt && !replicate.contains(&c))
            .collect();
        Ok(Some(Columns {
            model,
            backlash,
            tilt,
            case,
            replicate,
            energy: table.column(ENERGY, "the generated energy the maps compare")?,
            impact: table.column(IMPACT_LOSS, "the impact loss of the multibody runs")?,
        }))
    }
}

/// The rows of each cell, cells in the order of their first row; two rows of one model
/// with the same axis values are bad input (a column that tells them apart is not among
/// the axis columns).
fn cells(table: &Table, cols: &Columns) -> CliResult<Vec<CellRows>> {
    let mut cells: Vec<CellRows> = Vec::new();
    let mut index: HashMap<Vec<String>, usize> = HashMap::new();
    let texts = |r: usize, cs: &[usize]| -> Vec<String> {
        cs.iter().map(|&c| table.text(r, c).to_string()).collect()
    };
    for r in 0..table.rows.len() {
        let slot = match table.text(r, cols.model) {
            m if m == ModelKind::Lumped.name() => 0,
            m if m == ModelKind::Multibody.name() => 1,
            _ => continue,
        };
        let case = texts(r, &cols.case);
        let mut key = case.clone();
        key.extend(texts(r, &[cols.backlash, cols.tilt]));
        let k = match index.get(&key) {
            Some(&k) => k,
            None => {
                cells.push(CellRows {
                    case,
                    backlash_m: table.required_number(r, cols.backlash)?,
                    tilt_deg: table.required_number(r, cols.tilt)?,
                    replicates: Vec::new(),
                });
                index.insert(key, cells.len() - 1);
                cells.len() - 1
            }
        };
        let replicate = texts(r, &cols.replicate);
        let reps = &mut cells[k].replicates;
        let j = match reps.iter().position(|(v, _)| *v == replicate) {
            Some(j) => j,
            None => {
                reps.push((replicate, [None, None]));
                reps.len() - 1
            }
        };
        if let Some(other) = reps[j].1[slot].replace(r) {
            return Err(CliError::bad(format!(
                "{}: lines {} and {} are runs of one model with the same axis values; a column \
                 that varies between them is not among the axis columns (after `model`, before \
                 the first summary figure)",
                table.path.display(),
                table.rows[other].0,
                table.rows[r].0
            )));
        }
    }
    Ok(cells)
}

/// Mean and max − min of the finite values (NaN, 0 for none).
fn mean_spread(values: &[f64]) -> (f64, f64) {
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return (f64::NAN, 0.0);
    }
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (v.iter().sum::<f64>() / v.len() as f64, hi - lo)
}

/// The cells of the maps (`None` unless results.csv has both models, a backlash and a
/// tilt column), in the order of their first row.
pub fn differences(table: &Table) -> CliResult<Option<Vec<Difference>>> {
    let Some(cols) = Columns::of(table)? else {
        return Ok(None);
    };
    let number = |r: Option<usize>, c: usize| -> CliResult<Option<f64>> {
        Ok(match r {
            Some(r) => table.number(r, c)?,
            None => None,
        })
    };
    let mut out = Vec::new();
    for cell in cells(table, &cols)? {
        let (mut lumped, mut multibody, mut relative, mut impact) =
            (vec![], vec![], vec![], vec![]);
        for (_, [l, m]) in &cell.replicates {
            impact.extend(number(*m, cols.impact)?);
            if let (Some(el), Some(em)) = (number(*l, cols.energy)?, number(*m, cols.energy)?) {
                lumped.push(el);
                multibody.push(em);
                relative.push((em - el) / el);
            }
        }
        let (relative_difference, relative_difference_spread) = mean_spread(&relative);
        let (impact_loss_j, impact_loss_spread_j) = mean_spread(&impact);
        out.push(Difference {
            case: cols
                .case
                .iter()
                .map(|&c| table.header[c].clone())
                .zip(cell.case)
                .collect(),
            backlash_m: cell.backlash_m,
            tilt_deg: cell.tilt_deg,
            replicates: relative.len(),
            lumped_energy_j: mean_spread(&lumped).0,
            multibody_energy_j: mean_spread(&multibody).0,
            relative_difference,
            relative_difference_spread,
            impact_loss_j,
            impact_loss_spread_j,
        });
    }
    Ok(Some(out))
}

/// A case's panel title: `H = 0.084 m, ω = 3.142 rad/s` for the wave keys, `key = value`
/// for others.
fn case_title(case: &[(String, String)]) -> String {
    if case.is_empty() {
        return "backlash × tilt".into();
    }
    let parts: Vec<String> = case
        .iter()
        .map(|(k, v)| match k.as_str() {
            "wave.height_m" => format!("H = {v} m"),
            "wave.frequency_rad_s" => format!("ω = {v} rad/s"),
            "wave.period_s" => format!("T = {v} s"),
            "buoy.mass_kg" => format!("M = {v} kg"),
            _ => format!("{k} = {v}"),
        })
        .collect();
    parts.join(", ")
}

/// A number written in a cell: two decimals below 10, one below 100, none above; a small
/// non-zero value (below 0.005) in scientific notation, so a spread of 3e-5 is not shown
/// as 0.00.
pub fn note_number(v: f64) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    let a = v.abs();
    if a > 0.0 && a < 0.005 {
        return format!("{v:.1e}");
    }
    let decimals = match a {
        a if a >= 100.0 => 0,
        a if a >= 10.0 => 1,
        _ => 2,
    };
    format!("{v:.decimals$}")
}

/// The cases in the order of their first cell, and the sorted backlash and tilt values.
struct Layout {
    cases: Vec<Case>,
    backlash_m: Vec<f64>,
    tilt_deg: Vec<f64>,
}

impl Layout {
    fn of(cells: &[Difference]) -> Layout {
        let mut cases: Vec<Case> = Vec::new();
        for c in cells {
            if !cases.contains(&c.case) {
                cases.push(c.case.clone());
            }
        }
        let sorted = |f: fn(&Difference) -> f64| {
            let mut v: Vec<f64> = cells.iter().map(f).collect();
            v.sort_by(f64::total_cmp);
            v.dedup();
            v
        };
        Layout {
            cases,
            backlash_m: sorted(|c| c.backlash_m),
            tilt_deg: sorted(|c| c.tilt_deg),
        }
    }

    /// The grid of panels: up to three cases a row.
    fn columns(&self) -> usize {
        self.cases.len().clamp(1, 3)
    }
}

/// What one map shows of a cell: its value (the colour) and the text written in it.
struct MapKind {
    title: String,
    bar: &'static str,
    value: fn(&Difference) -> f64,
    note: fn(&Difference, bool) -> String,
}

/// A map over backlash × tilt, a panel per case, on one colour scale.
fn map_figure(cells: &[Difference], layout: &Layout, kind: &MapKind) -> Figure {
    let (nx, ny) = (layout.backlash_m.len(), layout.tilt_deg.len());
    let replicated = cells.iter().any(|c| c.replicates > 1);
    let mut all = Vec::new();
    let panels = layout
        .cases
        .iter()
        .map(|case| {
            let mut values = vec![None; nx * ny];
            let mut notes = vec![String::new(); nx * ny];
            for c in cells.iter().filter(|c| &c.case == case) {
                let i = layout.backlash_m.iter().position(|&b| b == c.backlash_m);
                let j = layout.tilt_deg.iter().position(|&t| t == c.tilt_deg);
                if let (Some(i), Some(j)) = (i, j) {
                    let v = (kind.value)(c);
                    if v.is_finite() {
                        all.push(v);
                        values[j * nx + i] = Some(v);
                        notes[j * nx + i] = (kind.note)(c, replicated);
                    }
                }
            }
            Panel {
                title: case_title(case),
                x_label: "gear backlash (mm)".into(),
                y_label: "frame tilt (°)".into(),
                x_range: None,
                x_markers: Vec::new(),
                content: Content::Heatmap(Heatmap {
                    x_values: layout.backlash_m.iter().map(|b| b * 1e3).collect(),
                    y_values: layout.tilt_deg.clone(),
                    cells: values,
                    notes,
                }),
                legend: Legend::None,
            }
        })
        .collect();
    Figure {
        title: kind.title.clone(),
        columns: layout.columns(),
        panel_px: (460, 330),
        panels,
        colour_bar: Some(ColourBar {
            label: kind.bar.into(),
            range: colour_range(&all),
        }),
    }
}

/// The lumped model's generated energy against tilt, a curve per case (the mean of its
/// rows at each tilt: every backlash and replicate), and its change from the smallest
/// tilt.
fn lumped_tilt_figure(table: &Table, cols: &Columns) -> CliResult<Figure> {
    // Per case, per tilt, the energies of its rows.
    struct Energies {
        case: Case,
        at: Vec<(f64, Vec<f64>)>,
    }
    let mut cases: Vec<Energies> = Vec::new();
    for r in 0..table.rows.len() {
        if table.text(r, cols.model) != ModelKind::Lumped.name() {
            continue;
        }
        let case: Case = cols
            .case
            .iter()
            .map(|&c| (table.header[c].clone(), table.text(r, c).to_string()))
            .collect();
        let tilt = table.required_number(r, cols.tilt)?;
        let energy = table.number(r, cols.energy)?;
        let k = match cases.iter().position(|c| c.case == case) {
            Some(k) => k,
            None => {
                cases.push(Energies {
                    case,
                    at: Vec::new(),
                });
                cases.len() - 1
            }
        };
        let at = &mut cases[k].at;
        match at.iter_mut().find(|(t, _)| *t == tilt) {
            Some((_, e)) => e.extend(energy),
            None => at.push((tilt, energy.into_iter().collect())),
        }
    }
    let mut absolute = Vec::new();
    let mut change = Vec::new();
    let mut tilts = Vec::new();
    let mut first_tilt = f64::NAN;
    for (k, Energies { case, at }) in cases.iter_mut().enumerate() {
        at.sort_by(|a, b| a.0.total_cmp(&b.0));
        let points: Vec<(f64, f64)> = at.iter().map(|(t, e)| (*t, mean_spread(e).0)).collect();
        let base = points.first().map_or(f64::NAN, |p| p.1);
        first_tilt = points.first().map_or(f64::NAN, |p| p.0);
        tilts.extend(points.iter().map(|p| p.0));
        let colour = COLOURS[k % COLOURS.len()];
        let label = case_title(case);
        change.push(Series {
            label: label.clone(),
            points: points
                .iter()
                .map(|&(t, e)| (t, 100.0 * (e - base) / base))
                .collect(),
            colour,
            mark: Mark::LinePoints,
        });
        absolute.push(Series {
            label,
            points,
            colour,
            mark: Mark::LinePoints,
        });
    }
    let x_range = Some(padded_range(tilts.into_iter(), 0.04));
    let panel = |title: String, y_label: &str, series: Vec<Series>, legend| Panel {
        title,
        x_label: "frame tilt (°)".into(),
        y_label: y_label.into(),
        x_range,
        x_markers: Vec::new(),
        content: Content::Lines(series),
        legend,
    };
    Ok(Figure {
        title: "Lumped model: window generated energy against frame tilt, a curve per case".into(),
        columns: 2,
        panel_px: (560, 380),
        panels: vec![
            panel(
                "generated energy".into(),
                "E_g over the window (J)",
                absolute,
                Legend::None,
            ),
            panel(
                format!("change from {}°", value_label(first_tilt)),
                "change of E_g (%)",
                change,
                Legend::UpperLeft,
            ),
        ],
        colour_bar: None,
    })
}

/// `spread` written below a value when the cells have replicates.
fn with_spread(value: String, spread: f64, replicated: bool) -> String {
    if replicated {
        format!("{value}\nΔ {}", note_number(spread))
    } else {
        value
    }
}

/// The maps and the lumped tilt curves of results.csv: (file stem, figure); none unless
/// it has both models and the backlash and tilt axes.
pub fn map_figures(table: &Table) -> CliResult<Vec<(String, Figure)>> {
    let (Some(cols), Some(cells)) = (Columns::of(table)?, differences(table)?) else {
        return Ok(Vec::new());
    };
    let layout = Layout::of(&cells);
    let most = cells.iter().map(|c| c.replicates).max().unwrap_or(0);
    let of_replicates = if most > 1 {
        format!(" (cell: mean of {most} replicates, Δ their spread max − min)")
    } else {
        String::new()
    };
    let mut figures = vec![(
        "difference_map".to_string(),
        map_figure(
            &cells,
            &layout,
            &MapKind {
                title: format!(
                    "Multibody against lumped: (E_mb − E_l)/E_l of the window's generated energy{of_replicates}"
                ),
                bar: "(E_mb − E_l) / E_l (%)",
                value: |c| 100.0 * c.relative_difference,
                note: |c, r| {
                    with_spread(
                        format!("{}%", note_number(100.0 * c.relative_difference)),
                        100.0 * c.relative_difference_spread,
                        r,
                    )
                },
            },
        ),
    )];
    if most > 1 {
        figures.push((
            "difference_spread_map".to_string(),
            map_figure(
                &cells,
                &layout,
                &MapKind {
                    title: format!(
                        "Spread of (E_mb − E_l)/E_l over {most} replicates (max − min): large where the runs are chaotic"
                    ),
                    bar: "spread (percentage points)",
                    value: |c| 100.0 * c.relative_difference_spread,
                    note: |c, _| note_number(100.0 * c.relative_difference_spread),
                },
            ),
        ));
    }
    figures.push((
        "impact_loss_map".to_string(),
        map_figure(
            &cells,
            &layout,
            &MapKind {
                title: format!(
                    "Energy the multibody runs' backlash impacts dissipate over the window ({IMPACT_LOSS}){of_replicates}"
                ),
                bar: "impact loss (J)",
                value: |c| c.impact_loss_j,
                note: |c, r| with_spread(note_number(c.impact_loss_j), c.impact_loss_spread_j, r),
            },
        ),
    ));
    figures.push(("lumped_tilt".to_string(), lumped_tilt_figure(table, &cols)?));
    Ok(figures)
}
