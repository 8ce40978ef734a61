//! The validation protocol (`twin::validation`): the report's JSON shape and pass rule,
//! the calibration objective's minimum, the mass test's wave-height arithmetic, the
//! effect of C_d, and overrides that are refused as bad input.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::approx_constant)]

use std::sync::OnceLock;

use twin::validation::{
    default_scenario_dir, validate, AmplitudeObjective, Protocol, Report, ValidationError,
};
use twin::ModelKind;

fn protocol() -> Protocol {
    Protocol::thesis(&default_scenario_dir())
}

/// One full validation shared by the tests of this file.
fn report() -> &'static Report {
    static REPORT: OnceLock<Report> = OnceLock::new();
    REPORT.get_or_init(|| validate(&protocol(), ModelKind::Lumped, &[]).unwrap())
}

/// The observations MODEL.md §5 lists, by a word each of their names.
const EXPECTED: [&str; 16] = [
    "M1 amplitude ratio, case 1",
    "M1 amplitude ratio, case 2",
    "M1 amplitude ratio, case 3",
    "buoy amplitude vs R_u, case 1",
    "buoy amplitude vs R_u, case 2",
    "buoy amplitude vs R_u, case 3",
    "case 2 gives the most energy at every R_u",
    "best R_u among those tried, case 1",
    "best R_u among those tried, case 2",
    "best R_u among those tried, case 3",
    "energy with mass",
    "generated power, M3",
    "absorbed power, M3",
    "available power ½·P_c",
    "PTO efficiency P_g/P_a, M3",
    "capture width ratio P_a/P_c, M3",
];

#[test]
fn json_has_the_documented_shape_and_every_observation() {
    let v = report().to_json();
    let c_d = v["drag_coefficient"]
        .as_f64()
        .expect("drag_coefficient is a number");
    let [lo, hi] = protocol().drag_range;
    assert!(lo < c_d && c_d < hi, "C_d = {c_d}");
    let obs = v["observations"]
        .as_array()
        .expect("observations is an array");
    assert_eq!(obs.len(), EXPECTED.len());
    for (o, want) in obs.iter().zip(EXPECTED) {
        let name = o["name"].as_str().unwrap();
        assert!(
            name.starts_with(want),
            "{name:?} should start with {want:?}"
        );
        for key in ["measured", "twin", "tolerance"] {
            assert!(!o[key].is_null(), "{name}: {key} is missing");
        }
        let pass = o["pass"].as_bool().expect("pass is a bool");
        // Numbers: |twin − measured| ≤ tolerance; qualitative: equal.
        match (
            o["measured"].as_f64(),
            o["twin"].as_f64(),
            o["tolerance"].as_f64(),
        ) {
            (Some(m), Some(t), Some(tol)) => {
                assert!(tol >= 0.0);
                assert_eq!(pass, (t - m).abs() <= tol * (1.0 + 1e-12), "{name}");
                let d = o["difference"].as_f64().unwrap();
                assert!((d - (t - m)).abs() < 1e-12, "{name}: difference");
                assert!(!o["unit"].as_str().unwrap().is_empty(), "{name}: unit");
            }
            _ => {
                assert!(o["tolerance"].is_string(), "{name}: criterion");
                assert_eq!(pass, o["measured"] == o["twin"], "{name}");
            }
        }
        // A disagreement carries its physical reason; an agreement none.
        assert_eq!(o.get("cause").is_some(), !pass, "{name}: cause");
    }
    // The measured values are the study's (MODEL.md §5).
    let measured: Vec<f64> = obs[..3]
        .iter()
        .map(|o| o["measured"].as_f64().unwrap())
        .collect();
    assert_eq!(measured, [60.0, 100.0, 80.0]);
    assert_eq!(obs[8]["measured"].as_f64(), Some(0.2));
    assert_eq!(obs[10]["measured"].as_str(), Some("M3 > M2 > M1"));
    assert_eq!(obs[11]["measured"].as_f64(), Some(25.0));
    assert_eq!(obs[12]["measured"].as_f64(), Some(31.1));
    assert_eq!(obs[13]["measured"].as_f64(), Some(37.5));
    assert_eq!(obs[14]["measured"].as_f64(), Some(80.4));
    assert_eq!(obs[15]["measured"].as_f64(), Some(41.6));
    // The calibration is reported with its residual.
    let cal = &v["calibration"];
    assert_eq!(cal["drag_coefficient"].as_f64(), Some(c_d));
    assert!(cal["residual_sum_of_squares"].as_f64().unwrap() >= 0.0);
    assert_eq!(cal["fitted"].as_bool(), Some(true));
}

#[test]
fn report_runs_cover_the_protocol_and_plots_have_records() {
    let r = report();
    // 3 cases × 5 distinct loads (0.05, 0.1, 0.125, 0.15, 0.2), then 3 masses.
    assert_eq!(r.runs.iter().filter(|x| x.test == "load").count(), 15);
    let mass: Vec<f64> = r
        .runs
        .iter()
        .filter(|x| x.test == "mass")
        .map(|x| x.mass_kg)
        .collect();
    assert_eq!(mass, [78.0, 178.0, 278.0]);
    for x in r.runs.iter().filter(|x| x.test == "mass") {
        assert_eq!(x.height_m, 0.150);
        assert_eq!(x.load_n_m_s_rad, 0.15);
        assert_eq!(x.frequency_rad_s, 2.618);
    }
    assert_eq!(r.case_traces.len(), 3);
    for g in &r.case_traces {
        assert_eq!(g.traces.len(), 3, "{}: one trace per load tried", g.title);
        for t in &g.traces {
            // 10 s at the 0.01 s output interval, starting at 0 with zero energy.
            assert!(
                (t.time_s.len() as i64 - 1001).abs() <= 1,
                "{}",
                t.time_s.len()
            );
            assert_eq!(t.time_s[0], 0.0);
            assert_eq!(t.generated_energy_j[0], 0.0);
            assert!((t.time_s.last().unwrap() - 10.0).abs() < 1e-6);
            assert!(t.generated_energy_j.windows(2).all(|w| w[1] >= w[0] - 1e-9));
        }
    }
    assert_eq!(r.mass_traces.traces.len(), 3);
    // The diagnostic runs: M3 without drag, with chapter 5's flywheel, with both.
    assert_eq!(r.sensitivity.len(), 3);
    let m3 = r.runs.last().unwrap();
    let no_drag = &r.sensitivity[0].run;
    assert_eq!(no_drag.mass_kg, 278.0);
    // Drag takes power between absorption and the PTO: without it η_pto is higher, and the
    // buoy moves more.
    assert!(no_drag.pto_efficiency_pct.unwrap() > m3.pto_efficiency_pct.unwrap());
    assert!(no_drag.amplitude_ratio_pct > m3.amplitude_ratio_pct);
    assert!(r.sensitivity[1].changed.contains("0.175"));
}

#[test]
fn energies_of_a_record_are_mean_power_times_ten_seconds() {
    for x in &report().runs {
        assert!((x.record_energy_j - 10.0 * x.mean_generated_power_w).abs() < 1e-9);
        assert!(x.mean_generated_power_w > 0.0);
    }
}

#[test]
fn mass_test_height_arithmetic() {
    // P_w = ρ g H²/8 · c_g with c_g = 2.23335 m/s at ω = 2.618 rad/s, h = 1.2 m
    // (k = 0.887247 rad/m); ½·P_c = ½ · P_w · 1.2 m.
    let m = &report().mass_test;
    let c_g =
        0.5 * 2.618 / 0.887_247 * (1.0 + 2.0 * 1.2 * 0.887_247 / (2.0 * 1.2 * 0.887_247f64).sinh());
    let half = |h: f64| 0.5 * 1000.0 * 9.81 * h * h / 8.0 * c_g * 1.2;
    assert!((half(0.17) - 47.49).abs() < 0.01, "{}", half(0.17));
    for c in &m.height_check {
        assert!(
            (c.half_available_power_w - half(c.height_m)).abs() < 1e-4 * half(c.height_m),
            "H = {}",
            c.height_m
        );
    }
    // 37.5 W needs H = 0.1511 m; 31.1 W / 41.6 % = 74.76 W = P_c needs 0.1508 m.
    assert!((m.height_for_measured_half_available_m - 0.15106).abs() < 5e-5);
    assert!((m.height_for_measured_capture_width_m - 0.15084).abs() < 5e-5);
    assert_eq!(m.height_m, 0.150);
}

#[test]
fn calibration_objective_is_minimised_at_the_fit() {
    let p = protocol();
    let cal = &report().calibration;
    assert!(cal.fitted && !cal.at_bound);
    let c = cal.drag_coefficient;
    assert!(
        c > p.drag_range[0] && c < p.drag_range[1],
        "C_d* = {c} should be inside the interval"
    );
    let objective = AmplitudeObjective::new(&p, ModelKind::Lumped, &[]).unwrap();
    let s = objective.residual(c).unwrap();
    assert_eq!(s, cal.residual_sum_of_squares, "runs are deterministic");
    for f in [0.9, 1.1] {
        let s_near = objective.residual(c * f).unwrap();
        assert!(s <= s_near, "S({c}) = {s} > S({}) = {s_near}", c * f);
    }
    // No point of the scan is better, and S is the sum of the squared ratio errors.
    assert_eq!(cal.scan.len(), p.drag_scan_points);
    for q in &cal.scan {
        assert!(
            s <= q.residual_sum_of_squares,
            "scan point C_d = {}",
            q.drag_coefficient
        );
    }
    let by_hand: f64 = cal
        .cases
        .iter()
        .map(|k| ((k.twin_amplitude_ratio_pct - k.measured_amplitude_ratio_pct) / 100.0).powi(2))
        .sum();
    assert!((by_hand - s).abs() < 1e-12, "{by_hand} vs {s}");
    assert!((cal.residual_rms_percentage_points - 100.0 * (s / 3.0).sqrt()).abs() < 1e-9);
}

#[test]
fn drag_lowers_every_amplitude_ratio() {
    let p = protocol();
    let objective = AmplitudeObjective::new(&p, ModelKind::Lumped, &[]).unwrap();
    let free = objective.ratios(0.0).unwrap();
    let damped = objective.ratios(2.0).unwrap();
    for (i, (a, b)) in free.iter().zip(&damped).enumerate() {
        assert!(b < a, "case {}: {b} !< {a}", i + 1);
    }
    // Without drag the light buoy in case 2 follows the wave (MODEL.md §5: ≈ 100 %).
    assert!((free[1] - 1.0).abs() < 0.05, "{}", free[1]);
}

#[test]
fn protocol_keys_and_unknown_keys_are_bad_input() {
    let p = protocol();
    for key in [
        "pto.load_coefficient=0.3",
        "buoy.mass_kg=100",
        "wave.height_m=0.1",
    ] {
        let e = validate(&p, ModelKind::Lumped, &[key.to_string()]).unwrap_err();
        assert!(
            matches!(e, ValidationError::ReservedKey { .. }),
            "{key}: {e}"
        );
        assert!(e.is_bad_input());
        assert!(
            e.to_string().contains(key.split('=').next().unwrap()),
            "{e}"
        );
    }
    let e = validate(&p, ModelKind::Lumped, &["buoy.colour_m=1".into()]).unwrap_err();
    assert!(e.is_bad_input(), "{e}");
    assert!(e.to_string().contains("buoy.colour_m"), "{e}");
}
