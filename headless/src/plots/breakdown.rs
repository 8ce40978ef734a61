//! Where the energy goes: the steady-state window's ledger of one or two runs as a
//! waterfall, from the excitation work down through every sink (the validation's loss
//! breakdown, [`twin::validation::loss_breakdown`]) to the generated load R_u·θ̇², the
//! runs side by side.

use twin::energy::Summary;
use twin::validation::LossBreakdown;

use super::figure::{Content, Legend, Panel, Waterfall, WaterfallSeries, COLOURS};

/// The name of the breakdown's last step, the generated load.
const GENERATED: &str = "generated load R_u·θ̇²";

/// Short names of the ledger's lines for the x axis.
fn short(name: &str) -> &str {
    match name {
        "viscous drag" => "drag",
        "shaft friction (3.17)" => "shaft friction",
        "guide friction" => "guide",
        "mesh friction" => "mesh",
        "coupling damping" => "coupling",
        "brake Coulomb part (brake − load)" => "brake Coulomb",
        "stored change" => "stored",
        "control work (in)" => "control (in)",
        GENERATED => "generated",
        other => other,
    }
}

/// The steps of the waterfall of the runs' summaries ([`steps_of`] their loss
/// breakdowns).
pub fn steps(runs: &[&Summary]) -> Vec<(String, Vec<f64>)> {
    let ledgers: Vec<_> = runs
        .iter()
        .map(|s| twin::validation::loss_breakdown("", s))
        .collect();
    steps_of(&ledgers)
}

/// The steps of the waterfall: (name, energy per run, J). The first is the excitation
/// work, the last the generated load; between them every sink a run has (lines zero in
/// every run are left out).
pub fn steps_of(ledgers: &[LossBreakdown]) -> Vec<(String, Vec<f64>)> {
    let mut out = vec![(
        "excitation".to_string(),
        ledgers.iter().map(|l| l.excitation_j).collect::<Vec<_>>(),
    )];
    let Some(first) = ledgers.first() else {
        return out;
    };
    let mut generated = None;
    for (k, item) in first.items.iter().enumerate() {
        let values: Vec<f64> = ledgers
            .iter()
            .map(|l| l.items.get(k).map_or(0.0, |i| i.energy_j))
            .collect();
        if item.name == GENERATED {
            generated = Some(values);
            continue;
        }
        let scale = ledgers
            .iter()
            .map(|l| l.excitation_j.abs())
            .fold(0.0, f64::max);
        if values.iter().all(|v| v.abs() <= 1e-9 * scale.max(1.0)) {
            continue;
        }
        out.push((item.name.clone(), values));
    }
    if let Some(g) = generated {
        out.push((GENERATED.to_string(), g));
    }
    out
}

/// The waterfall of `steps` for the runs `labels`: the excitation bar from 0 up, each
/// sink from the running total down by its energy, the generated load from 0 up (where
/// the sinks leave the running total when the ledger closes). Notes: one run, each step's
/// joules and share of the excitation; two, the second's difference from the first.
pub fn waterfall(labels: &[&str], steps: &[(String, Vec<f64>)]) -> Waterfall {
    let n_runs = labels.len();
    let mut series: Vec<WaterfallSeries> = labels
        .iter()
        .enumerate()
        .map(|(k, l)| WaterfallSeries {
            label: (*l).to_string(),
            colour: COLOURS[k % COLOURS.len()],
            bars: Vec::with_capacity(steps.len()),
        })
        .collect();
    let mut running = vec![0.0; n_runs];
    let last = steps.len().saturating_sub(1);
    let mut notes = Vec::with_capacity(steps.len());
    let excitation: Vec<f64> = steps.first().map(|s| s.1.clone()).unwrap_or_default();
    for (i, (_, values)) in steps.iter().enumerate() {
        for (k, s) in series.iter_mut().enumerate() {
            let e = values.get(k).copied().unwrap_or(0.0);
            let bar = if i == 0 || i == last {
                (0.0, e)
            } else {
                let from = running[k];
                (from, from - e)
            };
            running[k] = bar.1;
            s.bars.push(bar);
        }
        notes.push(match values.as_slice() {
            [a] => {
                let ex = excitation.first().copied().unwrap_or(0.0);
                if ex != 0.0 {
                    format!("{a:.1} J, {:.1} %", 100.0 * a / ex)
                } else {
                    format!("{a:.1} J")
                }
            }
            [a, b] => format!("Δ {:+.2} J", b - a),
            _ => String::new(),
        });
    }
    Waterfall {
        steps: steps.iter().map(|(n, _)| short(n).to_string()).collect(),
        series,
        step_notes: notes,
    }
}

/// The breakdown panel of the runs (`labels`, their summaries).
pub fn panel(title: &str, labels: &[&str], runs: &[&Summary]) -> Panel {
    steps_panel(title, labels, &steps(runs))
}

/// The breakdown panel of loss breakdowns (`labels`, e.g. the validation's models).
pub fn panel_of(title: &str, labels: &[&str], ledgers: &[LossBreakdown]) -> Panel {
    steps_panel(title, labels, &steps_of(ledgers))
}

fn steps_panel(title: &str, labels: &[&str], steps: &[(String, Vec<f64>)]) -> Panel {
    Panel {
        title: title.to_string(),
        x_label: String::new(),
        y_label: "energy over the window (J)".into(),
        x_range: None,
        x_markers: Vec::new(),
        content: Content::Waterfall(waterfall(labels, steps)),
        legend: Legend::UpperRight,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plots::figure::Figure;

    /// The bars of series `colour` in an SVG: (x, top, bottom) in pixels, left to right.
    fn bars(svg: &str, colour: plotters::style::RGBColor) -> Vec<(f64, f64, f64)> {
        let fill = format!("fill=\"#{:02X}{:02X}{:02X}\"", colour.0, colour.1, colour.2);
        let attr = |tag: &str, name: &str| -> Option<f64> {
            let at = tag.find(&format!(" {name}=\""))? + name.len() + 3;
            tag[at..].split('"').next()?.parse().ok()
        };
        let mut out: Vec<(f64, f64, f64)> = svg
            .split("<rect")
            .skip(1)
            .filter_map(|r| {
                let tag = r.split('>').next()?;
                if !tag.contains(&fill) || tag.contains("opacity=\"0") {
                    return None;
                }
                let (x, y, h) = (attr(tag, "x")?, attr(tag, "y")?, attr(tag, "height")?);
                Some((x, y, y + h))
            })
            .collect();
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        out
    }

    /// Checks every drawn bar against the running totals of `steps`, through the axis
    /// the excitation bar gives (0 and the excitation work): within a pixel.
    fn check(svg: &str, w: &Waterfall, steps: &[(String, Vec<f64>)]) -> Result<(), String> {
        for (k, s) in w.series.iter().enumerate() {
            // Left to right: the excitation bar first (the legend's swatch, upper right,
            // is one more rectangle of the colour, matched by no step).
            let drawn = bars(svg, s.colour);
            let ex = steps[0].1[k];
            let first = drawn.first().ok_or("no bars")?;
            let (y0, y_ex) = (first.2, first.1);
            let px = |v: f64| y0 + (y_ex - y0) * v / ex;
            let mut running = 0.0;
            let last = steps.len() - 1;
            let mut matched = 0;
            for (i, (name, values)) in steps.iter().enumerate() {
                let e = values[k];
                let (a, b) = if i == 0 || i == last {
                    (0.0, e)
                } else {
                    (running, running - e)
                };
                running = b;
                let (top, bottom) = (px(a.max(b)), px(a.min(b)));
                let found = drawn
                    .iter()
                    .any(|d| (d.1 - top).abs() <= 1.0 && (d.2 - bottom).abs() <= 1.0);
                if !found {
                    return Err(format!(
                        "{}: {name} ({e} J) not drawn at {top}–{bottom} px",
                        s.label
                    ));
                }
                matched += 1;
            }
            if matched != steps.len() {
                return Err("steps missing".into());
            }
        }
        Ok(())
    }

    fn ledger() -> Vec<(String, Vec<f64>)> {
        let s = |n: &str, a: f64, b: f64| (n.to_string(), vec![a, b]);
        vec![
            s("excitation", 700.0, 690.0),
            s("radiated", 150.0, 148.0),
            s("viscous drag", 20.0, 19.0),
            s("shaft friction (3.17)", 80.0, 82.0),
            s("mesh friction", 60.0, 58.0),
            s("coupling damping", 0.0, 5.0),
            s("stored change", -3.0, -2.0),
            s(GENERATED, 393.0, 380.0),
        ]
    }

    #[test]
    fn the_drawn_bars_are_the_ledger_within_a_pixel_and_a_wrong_one_is_caught() {
        let steps = ledger();
        let w = waterfall(&["lumped", "multibody"], &steps);
        let figure = Figure {
            title: "breakdown".into(),
            columns: 1,
            panel_px: (1280, 360),
            panels: vec![Panel {
                title: "window".into(),
                x_label: String::new(),
                y_label: "J".into(),
                x_range: None,
                x_markers: Vec::new(),
                content: Content::Waterfall(w.clone()),
                legend: Legend::UpperRight,
            }],
            colour_bar: None,
        };
        let svg = figure.svg().unwrap();
        check(&svg, &w, &steps).unwrap();
        // The generated load is where the sinks leave the running total.
        let sinks: f64 = steps[1..steps.len() - 1].iter().map(|s| s.1[0]).sum();
        assert!((700.0 - sinks - 393.0).abs() < 1e-9);
        let mut wrong = steps.clone();
        wrong[3].1[1] += 6.0;
        assert!(check(&svg, &w, &wrong).is_err());
        assert_eq!(w.step_notes[1], "Δ -2.00 J");
        assert_eq!(w.steps[3], "shaft friction");
    }
}
