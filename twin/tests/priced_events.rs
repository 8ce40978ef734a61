//! Impacts and engagements priced one by one (`twin::impacts`) in the multibody model:
//! the window's events divide its coupling loss without losing or doubling a joule, they
//! are the impacts and engagements the summary counts, and per wave period they add up
//! to the same. The price of one isolated impact against the Kelvin–Voigt closed form is
//! the unit test `multibody::pricing::tests`.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common_paths;

use common_paths::scenario;
use twin::impacts::{per_period, wave_period_s, EventKind, EventTotals};
use twin::model::{ModelKind, NoHooks};
use twin::run::{self, NoObserver};

#[test]
fn the_windows_impacts_and_engagements_are_its_coupling_loss() {
    for backlash in ["0.0", "0.001", "0.002"] {
        let scn = scenario(
            "thesis/ch3-case2.toml",
            &[
                "simulation.duration_s=20.0",
                "simulation.window_s=8.0",
                &format!("pto.backlash_m={backlash}"),
            ],
        );
        let setup = run::setup(&scn).unwrap();
        let out =
            run::run_setup(ModelKind::Multibody, &setup, &mut NoHooks, &mut NoObserver).unwrap();
        let s = &out.summary;
        let f = s.multibody.unwrap();
        let t = EventTotals::of(&out.priced_events);
        let ledger = s.window_energy.coupling_j;
        assert_eq!(f.coupling_loss_j, ledger);
        assert!(
            (t.total_j() - ledger).abs() <= 0.01 * ledger.abs().max(1e-3),
            "{backlash}: events {} J vs coupling loss {ledger} J",
            t.total_j()
        );
        assert_eq!(f.impact_loss_j, t.impact_j);
        assert_eq!(f.engagement_loss_j, t.engagement_j);
        assert_eq!(f.continuous_coupling_loss_j, t.continuous_j);
        // The events that began in the window are the summary's counts.
        assert_eq!(t.impacts, f.mesh_impacts, "{backlash}");
        assert_eq!(t.engagements, s.clutch_engagements, "{backlash}");
        // Every event in the window (a continued one began before it).
        for e in &out.priced_events {
            assert!(e.time_s <= s.window_end_s + 1e-9);
            assert_eq!(e.continued, e.time_s < s.window_start_s - 1e-9, "{e:?}");
        }
        let period = wave_period_s(&scn).unwrap();
        assert!((period - 2.0 * std::f64::consts::PI / 2.618).abs() < 1e-12);
        let bins = per_period(&out.priced_events, s.window_start_s, s.window_end_s, period);
        // The window is cut to whole periods: 8 s holds three of 2.4 s.
        assert_eq!(bins.len(), 3, "{bins:?}");
        let summed: f64 = bins.iter().map(|b| b.totals.total_j()).sum();
        assert!((summed - t.total_j()).abs() <= 1e-9 * t.total_j().abs().max(1.0));
        if backlash == "0.0" {
            // Teeth that never part: no impacts, the engagements take it all.
            assert_eq!(t.impacts, 0);
            assert!(t.engagements > 0);
        } else {
            // Backlash: the impacts take nearly all of it, every period has some.
            assert!(t.impact_j > 0.9 * ledger, "{backlash}: {t:?}");
            assert!(bins.iter().all(|b| b.totals.impacts > 0), "{bins:?}");
            assert!(out
                .priced_events
                .iter()
                .any(|e| e.kind == EventKind::Impact && e.element.contains("rack")));
        }
    }
}

/// The lumped model has no mechanism: no events, no multibody figures.
#[test]
fn the_lumped_model_prices_nothing() {
    let scn = scenario(
        "thesis/ch3-case2.toml",
        &["simulation.duration_s=12.0", "simulation.window_s=2.0"],
    );
    let setup = run::setup(&scn).unwrap();
    let out = run::run_setup(ModelKind::Lumped, &setup, &mut NoHooks, &mut NoObserver).unwrap();
    assert!(out.priced_events.is_empty());
    assert!(out.summary.multibody.is_none());
}
