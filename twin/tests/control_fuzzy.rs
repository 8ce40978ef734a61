//! The control layer's building blocks: the fuzzy tuner of MODEL.md §6 against
//! hand-computed cases (memberships, rule firing, centroids, sigmoid, limits), the
//! fuzzy-tuned PID on a first-order plant, and the wave identifier on a regular wave, an
//! irregular Pierson–Moskowitz sea and the buoy motion of a run.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common_paths;

use std::f64::consts::TAU;

use twin::control::fuzzy::{
    centroid, clip_levels, memberships, sigmoid, FuzzyPid, FuzzyPidConfig, FuzzySet, FuzzyTuner,
    PidGains, RULES, SETS,
};
use twin::control::identify::{IdentifierConfig, PeriodMethod, WaveIdentifier};
use twin::run::{Observer, Sample};
use twin::waves::{Band, Spectrum, WaveField, GRAVITY_M_S2};
use twin::ModelKind;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

fn assert_all_close(got: &[f64], want: &[f64], tol: f64, what: &str) {
    assert_eq!(got.len(), want.len(), "{what}");
    for (g, w) in got.iter().zip(want) {
        assert!(close(*g, *w, tol), "{what}: got {got:?}, want {want:?}");
    }
}

/// The centroid alone, without the sigmoid.
const NO_SIGMOID: FuzzyTuner = FuzzyTuner {
    sigmoid_steepness: 0.0,
};

// ---------------------------------------------------------------------------------------
// Fuzzy tuner
// ---------------------------------------------------------------------------------------

/// Memberships at hand-picked points: peaks at 0, 0.25, 0.5, 0.75, 1, half-width 0.25.
#[test]
fn memberships_at_hand_picked_points() {
    assert_all_close(&memberships(0.0), &[1.0, 0.0, 0.0, 0.0, 0.0], 0.0, "x = 0");
    assert_all_close(
        &memberships(0.1),
        &[0.6, 0.4, 0.0, 0.0, 0.0],
        1e-15,
        "x = 0.1",
    );
    assert_all_close(
        &memberships(0.3),
        &[0.0, 0.8, 0.2, 0.0, 0.0],
        1e-15,
        "x = 0.3",
    );
    assert_all_close(
        &memberships(0.375),
        &[0.0, 0.5, 0.5, 0.0, 0.0],
        1e-15,
        "x = 0.375",
    );
    assert_all_close(
        &memberships(0.5),
        &[0.0, 0.0, 1.0, 0.0, 0.0],
        0.0,
        "x = 0.5",
    );
    assert_all_close(
        &memberships(0.9),
        &[0.0, 0.0, 0.0, 0.4, 0.6],
        1e-15,
        "x = 0.9",
    );
    assert_all_close(&memberships(1.0), &[0.0, 0.0, 0.0, 0.0, 1.0], 0.0, "x = 1");
    // Shoulders beyond the range.
    assert_eq!(FuzzySet::SS.membership(-0.5), 1.0);
    assert_eq!(FuzzySet::BB.membership(1.5), 1.0);
    assert_eq!(FuzzySet::MS.membership(-0.5), 0.0);
    assert_eq!(FuzzySet::MM.membership(f64::NAN), 0.0);
    // Symmetry: μ_k(x) = μ_{4−k}(1 − x).
    for i in 0..=100 {
        let x = i as f64 / 100.0;
        let (a, mut b) = (memberships(x), memberships(1.0 - x));
        b.reverse();
        assert_all_close(&a, &b, 1e-12, "symmetry");
    }
}

/// |e| = 0.375 (MS 0.5, MM 0.5), |ė| = 0 (SS 1): two rules fire, each at min(0.5, 1) = 0.5:
/// (MS, SS) → MS/BB/MM and (MM, SS) → MM/BM/MS.
///
/// U_P: MS and MM clipped at 0.5. The aggregate rises from 0 at y = 0 to 0.5 at 0.125,
/// stays at 0.5 to 0.625 (MS falls to 0.5 at 0.375 where MM has risen to it), falls to 0
/// at 0.75: a trapezoid symmetric about 0.375, centroid 0.375.
/// U_I: BM and BB clipped at 0.5: rises from 0 at 0.5 to 0.5 at 0.625, flat to 1 (BM falls
/// to 0.5 at 0.875 where BB has risen to it). Area 0.125·0.5/2 + 0.375·0.5 = 7/32; moment
/// 1/32·(0.5 + ⅔·0.125) + 3/16·0.8125 = 7/384 + 39/256 = 131/768; centroid 131/168.
/// U_D: MM and MS clipped at 0.5, as U_P: 0.375.
#[test]
fn two_rules_fire_with_hand_computed_strengths_and_centroids() {
    let levels = clip_levels(0.375, 0.0);
    assert_all_close(&levels[0], &[0.0, 0.5, 0.5, 0.0, 0.0], 1e-15, "U_P levels");
    assert_all_close(&levels[1], &[0.0, 0.0, 0.0, 0.5, 0.5], 1e-15, "U_I levels");
    assert_all_close(&levels[2], &[0.0, 0.5, 0.5, 0.0, 0.0], 1e-15, "U_D levels");
    let u = NO_SIGMOID.gains(0.375, 0.0);
    assert_all_close(&u, &[0.375, 131.0 / 168.0, 0.375], 1e-14, "centroids");
    // With the default sigmoid a = 10: (σ(10(x − ½)) − σ(−5)) / (σ(5) − σ(−5)).
    let s = |x: f64| {
        let l = |z: f64| 1.0 / (1.0 + (-z).exp());
        (l(10.0 * (x - 0.5)) - l(-5.0)) / (l(5.0) - l(-5.0))
    };
    let u = FuzzyTuner::default().gains(0.375, 0.0);
    assert_all_close(
        &u,
        &[s(0.375), s(131.0 / 168.0), s(0.375)],
        1e-14,
        "sigmoid",
    );
    assert!(close(s(0.375), 0.2189, 1e-4), "{}", s(0.375));
}

/// |e| = 0.3 (MS 0.8, MM 0.2), |ė| = 0.1 (SS 0.6, MS 0.4): four rules fire,
/// (MS, SS) 0.6, (MS, MS) 0.4, (MM, SS) 0.2, (MM, MS) 0.2. For U_P the consequents are
/// MS, MS, MM, MM: MS clipped at max(0.6, 0.4) = 0.6, MM at 0.2.
///
/// Aggregate: ramp 0 → 0.6 on [0, 0.15] (area 0.045, moment 0.045·0.1); flat 0.6 on
/// [0.15, 0.35] (0.12, ·0.25); MS falling 0.6 → 0.2 on [0.35, 0.45] (0.04, moment
/// 0.02·0.4 + 0.02·(0.35 + 0.1/3)); flat 0.2 on [0.45, 0.7] (0.05, ·0.575); ramp 0.2 → 0
/// on [0.7, 0.75] (0.005, ·(0.7 + 0.05/3)). Area 0.26, moment 0.0825, centroid
/// 0.0825/0.26 = 0.317307…
#[test]
fn four_rules_fire_with_the_strongest_clip_per_output_set() {
    let levels = clip_levels(0.3, 0.1);
    assert_all_close(&levels[0], &[0.0, 0.6, 0.2, 0.0, 0.0], 1e-15, "U_P levels");
    // U_I: BB (0.6, 0.4 from the MS row), BM (0.2, 0.2 from the MM row).
    assert_all_close(&levels[1], &[0.0, 0.0, 0.0, 0.2, 0.6], 1e-15, "U_I levels");
    // U_D: MM 0.6, BM 0.4, MS 0.2 (both MM-row rules).
    assert_all_close(&levels[2], &[0.0, 0.2, 0.6, 0.4, 0.0], 1e-15, "U_D levels");
    let area = 0.045 + 0.12 + 0.04 + 0.05 + 0.005;
    let moment = 0.045 * 0.1
        + 0.12 * 0.25
        + (0.02 * 0.4 + 0.02 * (0.35 + 0.1 / 3.0))
        + 0.05 * 0.575
        + 0.005 * (0.7 + 0.05 / 3.0);
    assert!(close(area, 0.26, 1e-15) && close(moment, 0.0825, 1e-15));
    assert!(close(centroid(&levels[0]), moment / area, 1e-14));
    assert!(close(
        NO_SIGMOID.gains(0.3, 0.1)[0],
        0.317_307_692_307_692_3,
        1e-14
    ));
}

/// The limits: |e| = |ė| = 0 fires only rule (SS, SS) → MS/BB/BM at full strength, whose
/// centroids are 0.25 (MS), 11/12 (the BB triangle on [0.75, 1]) and 0.75 (BM);
/// |e| = |ė| = 1 fires only (BB, BB) → BM/SS/SS: 0.75, 1/12, 1/12. Inputs beyond [0, 1]
/// saturate; centroids mirror about ½ when the clip levels are mirrored.
#[test]
fn limits_and_symmetry() {
    assert_all_close(
        &NO_SIGMOID.gains(0.0, 0.0),
        &[0.25, 11.0 / 12.0, 0.75],
        1e-14,
        "0, 0",
    );
    assert_all_close(
        &NO_SIGMOID.gains(1.0, 1.0),
        &[0.75, 1.0 / 12.0, 1.0 / 12.0],
        1e-14,
        "1, 1",
    );
    assert_eq!(NO_SIGMOID.gains(3.0, 7.0), NO_SIGMOID.gains(1.0, 1.0));
    assert_eq!(NO_SIGMOID.gains(-1.0, f64::NAN), NO_SIGMOID.gains(0.0, 0.0));
    // |e| = 1 with |ė| = 0: rule (BB, SS) → BB/SS/SS.
    assert_all_close(
        &NO_SIGMOID.gains(1.0, 0.0),
        &[11.0 / 12.0, 1.0 / 12.0, 1.0 / 12.0],
        1e-14,
        "1, 0",
    );
    let tuner = FuzzyTuner::default();
    for i in 0..=20 {
        for j in 0..=20 {
            let u = tuner.gains(i as f64 / 20.0, j as f64 / 20.0);
            assert!(u.iter().all(|&g| (0.0..=1.0).contains(&g)), "{u:?}");
        }
    }
    let levels = [0.1, 0.7, 0.0, 0.3, 0.9];
    let mut mirrored = levels;
    mirrored.reverse();
    assert!(close(centroid(&levels), 1.0 - centroid(&mirrored), 1e-14));
    for x in [0.0, 0.2, 0.5, 0.8, 1.0] {
        assert!(close(sigmoid(x, 10.0) + sigmoid(1.0 - x, 10.0), 1.0, 1e-14));
    }
    // Every entry of the table is reachable: at a set's peak only that row/column fires.
    for (i, row) in RULES.iter().enumerate() {
        for (j, rule) in row.iter().enumerate() {
            let levels = clip_levels(SETS[i].peak(), SETS[j].peak());
            for (gain, set) in rule.iter().enumerate() {
                assert_eq!(levels[gain][set.index()], 1.0, "rule ({i}, {j})");
                assert_eq!(levels[gain].iter().sum::<f64>(), 1.0, "rule ({i}, {j})");
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Fuzzy-tuned PID
// ---------------------------------------------------------------------------------------

fn pid_config(min: [f64; 3], span: [f64; 3], limit_rad_s: f64) -> FuzzyPidConfig {
    FuzzyPidConfig {
        gains_min: PidGains::from_array(min),
        gains_span: PidGains::from_array(span),
        error_scale_kg: 10.0,
        error_rate_scale_kg_s: 20.0,
        speed_min_rad_s: -limit_rad_s,
        speed_max_rad_s: limit_rad_s,
        derivative_filter_s: 0.0,
        tuner: FuzzyTuner::default(),
    }
}

/// The first-order plant τ ẏ = −y + b u (explicit Euler), the controller closing the
/// loop on e = r − y; returns the outputs y.
fn closed_loop(pid: &mut FuzzyPid, set_point: f64, steps: usize, dt: f64) -> Vec<f64> {
    let (tau, b) = (0.5, 0.8);
    let mut y = 0.0;
    let mut out = Vec::with_capacity(steps);
    for _ in 0..steps {
        let u = pid.update(set_point - y, dt);
        y += dt * (-y + b * u) / tau;
        out.push(y);
    }
    out
}

/// With ΔK = 0 the tuner has no effect: the controller is the plain PID
/// u = K_P e + K_I Σe dt + K_D (e − e_prev)/dt, bit for bit, and its step response on a
/// first-order plant settles on the set-point (integral action).
#[test]
fn pid_with_constant_gains_is_a_plain_pid_and_tracks_a_step() {
    let (kp, ki, kd) = (2.0, 4.0, 0.05);
    let mut pid = FuzzyPid::new(pid_config([kp, ki, kd], [0.0; 3], 1e6)).unwrap();
    let (r, dt, steps) = (12.0, 0.01, 1000);
    let ys = closed_loop(&mut pid, r, steps, dt);
    // The same loop with a hand-written PID.
    let (tau, b) = (0.5, 0.8);
    let (mut y, mut integral, mut previous) = (0.0, 0.0, None::<f64>);
    for (k, &y_fuzzy) in ys.iter().enumerate() {
        let e = r - y;
        let rate = previous.map_or(0.0, |p| (e - p) / dt);
        previous = Some(e);
        integral += e * dt;
        let u = kp * e + ki * integral + kd * rate;
        y += dt * (-y + b * u) / tau;
        assert_eq!(y.to_bits(), y_fuzzy.to_bits(), "step {k}: {y} vs {y_fuzzy}");
    }
    let last = *ys.last().unwrap();
    assert!(close(last, r, 1e-3 * r), "y(10 s) = {last}");
    assert_eq!(pid.last_step().gains, PidGains::from_array([kp, ki, kd]));
}

/// Fuzzy-tuned gains (ΔK > 0) with a saturated motor: the response still settles on the
/// set-point, the gains move with the error (large |e| → large K_P, small K_I), and the
/// conditional integration keeps the overshoot small.
#[test]
fn fuzzy_tuned_pid_tracks_under_saturation_without_windup() {
    let cfg = pid_config([1.0, 0.5, 0.0], [3.0, 6.0, 0.1], 20.0);
    let mut pid = FuzzyPid::new(cfg).unwrap();
    let (r, dt) = (12.0, 0.01);
    let first = pid.update(r, dt);
    assert_eq!(first, 20.0, "a 12 kg error saturates the motor");
    let step = *pid.last_step();
    assert!(
        step.saturated && step.tuning[0] > 0.9 && step.tuning[1] < 0.1,
        "{step:?}"
    );
    // Conditional integration: the saturated first step did not integrate.
    assert_eq!(step.integral_kg_s, 0.0);
    pid.reset();
    let ys = closed_loop(&mut pid, r, 3000, dt);
    let peak = ys.iter().cloned().fold(f64::MIN, f64::max);
    let last = *ys.last().unwrap();
    assert!(close(last, r, 1e-3 * r), "y(30 s) = {last}");
    assert!(peak < 1.05 * r, "overshoot: peak {peak} for {r}");
    let settled = pid.last_step();
    assert!(!settled.saturated && settled.tuning[0] < 0.3, "{settled:?}");
    // A bad configuration names its field.
    let mut bad = cfg;
    bad.speed_max_rad_s = -30.0;
    let err = FuzzyPid::new(bad).unwrap_err().to_string();
    assert!(err.contains("speed_max_rad_s"), "{err}");
}

// ---------------------------------------------------------------------------------------
// Wave identifier
// ---------------------------------------------------------------------------------------

fn identifier(window_s: f64, method: PeriodMethod) -> WaveIdentifier {
    WaveIdentifier::new(IdentifierConfig {
        window_s,
        method,
        ..IdentifierConfig::default()
    })
    .unwrap()
}

/// Feeds η(0, t) every `dt` seconds up to `duration_s` into both methods.
fn feed(field: &WaveField, window_s: f64, duration_s: f64, dt: f64) -> WaveIdentifier {
    let mut id = identifier(window_s, PeriodMethod::ZeroCrossing);
    let n = (duration_s / dt).round() as usize;
    for i in 0..=n {
        let t = i as f64 * dt;
        id.push(t, field.elevation_m(0.0, t));
    }
    id
}

/// A regular wave (ch3-case2's H = 0.17 m, ω = 2.618 rad/s, and a slower one): zero
/// crossings and spectral peak within 1 % of 2π/ω from a 30 s window sampled at the run's 0.01 s.
#[test]
fn identifier_recovers_a_regular_wave_period() {
    for omega in [2.618, 1.2] {
        let field = WaveField::regular(0.17, omega, 1.2, GRAVITY_M_S2, 10.0).unwrap();
        let mut id = feed(&field, 30.0, 60.0, 0.01);
        let want = TAU / omega;
        let z = id.zero_crossing().unwrap();
        let p = id.spectral_peak().unwrap();
        let m = id.moments().unwrap();
        println!("regular ω = {omega}: T = {want:.5} s, zero crossing {z:?}, peak {p:?}, {m:?}");
        assert!(close(z.period_s, want, 0.01 * want), "{z:?} for {want}");
        assert!(close(p.period_s, want, 0.01 * want), "{p:?} for {want}");
        assert!(close(m.period_s, want, 0.03 * want), "{m:?} for {want}");
        assert!(close(z.frequency_rad_s(), omega, 0.01 * omega));
        assert!(z.periods >= (30.0 / want).floor() - 1.0, "{z:?}");
        assert_eq!(id.period_s(), Some(z.period_s));
    }
}

/// ∫ S(ω) ωⁿ dω over [a, b] by Simpson's rule.
fn moment(spectrum: &Spectrum, n: i32, a: f64, b: f64) -> f64 {
    let intervals = 2000;
    let h = (b - a) / intervals as f64;
    let f = |w: f64| spectrum.density_m2_s(w, GRAVITY_M_S2) * w.powi(n);
    let mut sum = f(a) + f(b);
    for i in 1..intervals {
        sum += if i % 2 == 1 { 4.0 } else { 2.0 } * f(a + i as f64 * h);
    }
    sum * h / 3.0
}

/// The Pierson–Moskowitz sea of MODEL.md §6 (V = 3 m/s, 1.5–4 rad/s, 400 components,
/// repeat period 1005 s), 300 s windows (about 145 waves) of eight seeds, default
/// hysteresis (0.02 standard deviations): the zero-crossing period is within 5 % of the
/// band's T_z = 2π √(m0/m2) (moments of the spectrum by Simpson's rule), the record's
/// T_m02 within 2.5 % of it. The periodogram's peak is printed against T_p = 2π/ω_p
/// but not checked: a single unsmoothed periodogram of a broad-banded sea is no estimate
/// of T_p (it scatters by about ±20 % over these seeds; see the module doc of `identify`).
#[test]
fn identifier_recovers_an_irregular_sea_period() {
    let spectrum = Spectrum::PiersonMoskowitzWind {
        wind_speed_m_s: 3.0,
    };
    let (a, b) = (1.5, 4.0);
    let band = Band {
        omega_min_rad_s: a,
        omega_max_rad_s: b,
        components: 400,
    };
    let t_z = TAU * (moment(&spectrum, 0, a, b) / moment(&spectrum, 2, a, b)).sqrt();
    let t_p = TAU / spectrum.peak_omega_rad_s(GRAVITY_M_S2);
    assert!(
        close(t_z, 2.0446, 1e-4) && close(t_p, 2.1905, 1e-4),
        "{t_z}, {t_p}"
    );
    let pct = |x: f64, of: f64| 100.0 * (x / of - 1.0);
    for seed in 1..=8 {
        let field =
            WaveField::from_spectrum(&spectrum, band, 1.2, GRAVITY_M_S2, 0.0, seed).unwrap();
        let mut id = feed(&field, 300.0, 320.0, 0.01);
        let z = id.zero_crossing().unwrap();
        let m = id.moments().unwrap();
        let p = id.spectral_peak().unwrap();
        println!(
            "seed {seed}: T_z {t_z:.4} s: zero crossing {:.4} s ({:+.2} %, {} periods), \
             moments {:.4} s ({:+.2} %); T_p {t_p:.4} s: peak {:.4} s ({:+.2} %)",
            z.period_s,
            pct(z.period_s, t_z),
            z.periods,
            m.period_s,
            pct(m.period_s, t_z),
            p.period_s,
            pct(p.period_s, t_p)
        );
        assert!(
            close(z.period_s, t_z, 0.05 * t_z),
            "seed {seed}: {z:?}, T_z {t_z}"
        );
        assert!(
            close(m.period_s, t_z, 0.025 * t_z),
            "seed {seed}: {m:?}, T_z {t_z}"
        );
        assert!(
            p.period_s > 1.0 && p.period_s < 4.0,
            "seed {seed}: {p:?} outside the band"
        );
    }
}

/// Feeds the buoy's position to the identifier as the run goes.
struct BuoyObserver(WaveIdentifier);

impl Observer for BuoyObserver {
    fn sample(&mut self, sample: &Sample) -> bool {
        self.0.push(sample.time_s, sample.buoy_position_m);
        true
    }
}

/// The buoy motion of ch3-case2 (regular, ω = 2.618 rad/s) in the lumped model: both
/// methods, over the last 30 s of the run, within 1 % of the wave period (the moments,
/// which the clutch's harmonics shorten, within 3 %).
#[test]
fn identifier_recovers_the_period_from_the_buoy_motion() {
    let scn = common_paths::scenario("thesis/ch3-case2.toml", &[]);
    let mut observer = BuoyObserver(identifier(30.0, PeriodMethod::ZeroCrossing));
    twin::run::run(ModelKind::Lumped, &scn, &mut observer).unwrap();
    let mut id = observer.0;
    let want = TAU / 2.618;
    let z = id.zero_crossing().unwrap();
    let p = id.spectral_peak().unwrap();
    let m = id.moments().unwrap();
    println!("buoy: T = {want:.5} s, zero crossing {z:?}, peak {p:?}, {m:?}");
    assert!(close(m.period_s, want, 0.03 * want), "{m:?} for {want}");
    assert!(close(z.period_s, want, 0.01 * want), "{z:?} for {want}");
    assert!(close(p.period_s, want, 0.01 * want), "{p:?} for {want}");
}
