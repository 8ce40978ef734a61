//! The multibody runs' impacts and engagements priced one by one ([`twin::impacts`]):
//! what each wave period's impacts and engagements dissipated, and how the energy of one
//! impact (one engagement) is distributed, for the comparison's figure and compare.json.

use serde_json::json;
use twin::impacts::{self, EventKind, EventTotals};
use twin::run::RunOutput;
use twin::scenario::Scenario;

use super::figure::{Content, Legend, Mark, Panel, Series, Waterfall, WaterfallSeries, COLOURS};

/// Bins of the histograms.
pub const BINS: usize = 12;

/// compare.json's record of a run's priced events: the totals (with the ledger's coupling
/// loss they divide), the wave period and the totals per period, and the histograms of
/// the energy per impact and per engagement.
pub fn priced_json(out: &RunOutput, scn: &Scenario) -> serde_json::Value {
    let s = &out.summary;
    let events = &out.priced_events;
    let period = impacts::wave_period_s(scn);
    let per_period = impacts::per_period(
        events,
        s.window_start_s,
        s.window_end_s,
        period.unwrap_or(f64::NAN),
    );
    let histogram = |kind: EventKind| {
        impacts::histogram(events, kind, impacts::largest_j(events, kind), BINS)
            .iter()
            .map(|(lo, hi, n)| json!({"from_j": lo, "to_j": hi, "count": n}))
            .collect::<Vec<_>>()
    };
    json!({
        "coupling_loss_j": s.window_energy.coupling_j,
        "totals": EventTotals::of(events),
        "period_s": period,
        "per_period": per_period,
        "histogram": {
            "impact": histogram(EventKind::Impact),
            "engagement": histogram(EventKind::Engagement),
        },
    })
}

/// The figure's panels of the runs that priced events (none without): the impacts' and
/// engagements' energy per wave period (`period_s`; the window as one bin without one),
/// then per kind that occurred a histogram of the energy per event, the runs side by side
/// on common bins.
pub fn panels(runs: &[(&str, &RunOutput)], period_s: Option<f64>) -> Vec<Panel> {
    let priced: Vec<&(&str, &RunOutput)> = runs
        .iter()
        .filter(|(_, o)| o.summary.multibody.is_some())
        .collect();
    if priced.is_empty() {
        return Vec::new();
    }
    let mut series = Vec::new();
    for (n, (label, out)) in priced.iter().enumerate() {
        let s = &out.summary;
        let bins = impacts::per_period(
            &out.priced_events,
            s.window_start_s,
            s.window_end_s,
            period_s.unwrap_or(f64::NAN),
        );
        for (k, (kind, value)) in [
            (
                "impacts",
                (|t: &EventTotals| t.impact_j) as fn(&EventTotals) -> f64,
            ),
            ("engagements", |t: &EventTotals| t.engagement_j),
        ]
        .into_iter()
        .enumerate()
        {
            series.push(Series {
                label: format!("{label}: {kind}"),
                points: bins.iter().map(|b| (b.start_s, value(&b.totals))).collect(),
                colour: COLOURS[(2 * n + k) % COLOURS.len()],
                mark: if k == 0 {
                    Mark::LinePoints
                } else {
                    Mark::Points
                },
            });
        }
    }
    let per = match period_s {
        Some(t) => format!("per wave period ({t:.2} s)"),
        None => "over the window".to_string(),
    };
    let mut out = vec![Panel {
        title: format!("what the impacts and engagements dissipate, {per}"),
        x_label: "start of the period (s)".into(),
        y_label: "energy per period (J)".into(),
        x_range: None,
        x_markers: Vec::new(),
        content: Content::Lines(series),
        legend: Legend::UpperRight,
    }];
    for kind in [EventKind::Impact, EventKind::Engagement] {
        let top = priced
            .iter()
            .map(|(_, o)| impacts::largest_j(&o.priced_events, kind))
            .fold(0.0, f64::max);
        if top <= 0.0 {
            continue;
        }
        let mut steps = Vec::new();
        let mut bars = Vec::new();
        for (label, o) in &priced {
            let h = impacts::histogram(&o.priced_events, kind, top, BINS);
            if steps.is_empty() {
                steps = h
                    .iter()
                    .map(|(lo, hi, _)| format!("{}–{}", mj(*lo), mj(*hi)))
                    .collect();
            }
            bars.push(((*label).to_string(), h));
        }
        let series = bars
            .iter()
            .enumerate()
            .map(|(n, (label, h))| WaterfallSeries {
                label: label.clone(),
                colour: COLOURS[(2 * n) % COLOURS.len()],
                bars: h.iter().map(|(_, _, c)| (0.0, *c as f64)).collect(),
            })
            .collect();
        out.push(Panel {
            title: format!("energy of one {} (mJ), {} bins", kind.name(), BINS),
            x_label: String::new(),
            y_label: format!("{}s", kind.name()),
            x_range: None,
            x_markers: Vec::new(),
            content: Content::Waterfall(Waterfall {
                steps,
                series,
                step_notes: Vec::new(),
            }),
            legend: Legend::UpperRight,
        });
    }
    out
}

/// Joules as millijoules, to a few digits.
fn mj(j: f64) -> String {
    let m = j * 1e3;
    if m >= 100.0 {
        format!("{m:.0}")
    } else if m >= 1.0 {
        format!("{m:.1}")
    } else {
        format!("{m:.2}")
    }
}
