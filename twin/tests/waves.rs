//! Known-answer tests of `twin::waves`: dispersion, group velocity, spectra, irregular and
//! measured wave fields, particle kinematics, bad input, and (when python3 and MHKiT are
//! installed) an independent cross-check against MHKiT.
// 3.142 rad/s is the tank's case 1 as MODEL.md prints it, not an approximation of π.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::approx_constant)]

use std::f64::consts::{PI, TAU};

use twin::waves::*;

const G: f64 = GRAVITY_M_S2;
const TANK_DEPTH_M: f64 = 1.2;

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// Composite Simpson rule of f over [a, b] with `n` (even) intervals.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let h = (b - a) / n as f64;
    let mut sum = f(a) + f(b);
    for i in 1..n {
        sum += if i % 2 == 1 { 4.0 } else { 2.0 } * f(a + i as f64 * h);
    }
    sum * h / 3.0
}

fn log_space(from: f64, to: f64, n: usize) -> impl Iterator<Item = f64> {
    (0..n).map(move |i| from * (to / from).powf(i as f64 / (n - 1) as f64))
}

fn jonswap(gamma: f64) -> Spectrum {
    Spectrum::Jonswap {
        significant_height_m: 0.15,
        peak_period_s: 2.4,
        gamma,
    }
}

const PM: Spectrum = Spectrum::PiersonMoskowitz {
    significant_height_m: 0.15,
    peak_period_s: 2.4,
};

// ---------------------------------------------------------------------------------------
// Dispersion
// ---------------------------------------------------------------------------------------

#[test]
fn dispersion_deep_water_limit() {
    // Infinite depth is exactly ω²/g; at kh ≈ 250 tanh kh = 1 in f64, so the same.
    for omega in [0.5, 2.0, 5.0, 30.0] {
        assert_eq!(
            wave_number(omega, f64::INFINITY, G).unwrap(),
            omega * omega / G
        );
    }
    let k = wave_number(5.0, 100.0, G).unwrap();
    assert!(rel(k, 25.0 / G) < 1e-15, "k = {k}");
    // kh = 3 is already within 1 % of deep water (tanh 3 = 0.995).
    let k0 = 4.0 / G;
    let k = wave_number(2.0, 3.0 / k0, G).unwrap();
    assert!(rel(k, k0) < 0.01 && k > k0);
}

#[test]
fn dispersion_shallow_water_limit() {
    // kh ≈ 1e−4 (and 1e−7, the series branch): k = ω/√(gh) (1 + (kh)²/6 + …).
    for (omega, depth) in [(0.01, 0.001), (1e-5, 0.001)] {
        let k_shallow = omega / (G * depth).sqrt();
        let k = wave_number(omega, depth, G).unwrap();
        assert!(rel(k, k_shallow) < 1e-8, "ω = {omega}: {k} vs {k_shallow}");
        let kh = k * depth;
        assert!(rel(k, k_shallow * (1.0 + kh * kh / 6.0)) < 1e-14);
    }
}

#[test]
fn dispersion_model_table_at_tank_depth() {
    // MODEL.md §4 prints k = 1.1445, 0.8876, 0.7294 rad/m for ω = 3.142, 2.618, 2.244 rad/s
    // at h = 1.2 m. With g = 9.81 the dispersion relation gives 1.14432, 0.88725, 0.72920
    // (checked independently with scipy's brentq): the printed 4th decimals do NOT all hold
    // (differences 1.6e−4, 3.9e−4, 2.7e−4 relative; no g in 9.80…9.81 reproduces all three,
    // g = 9.80665 gives 1.14461, 0.88745, 0.72936). The table agrees to 5e−4 relative.
    let table = [
        (3.142, 1.1445, 1.144_323),
        (2.618, 0.8876, 0.887_247),
        (2.244, 0.7294, 0.729_203),
    ];
    for (omega, k_table, k_exact) in table {
        let k = wave_number(omega, TANK_DEPTH_M, G).unwrap();
        assert!(
            (k - k_exact).abs() < 5e-7,
            "ω = {omega}: k = {k}, expected {k_exact}"
        );
        assert!(
            rel(k, k_table) < 5e-4,
            "ω = {omega}: k = {k}, table {k_table}"
        );
        // Residual of the dispersion relation itself.
        let residual = omega * omega - G * k * (k * TANK_DEPTH_M).tanh();
        assert!(residual.abs() < 1e-14 * omega * omega);
    }
}

#[test]
fn dispersion_residual_over_a_wide_range() {
    let mut worst: f64 = 0.0;
    for omega in log_space(1e-3, 1e3, 61) {
        for depth in log_space(1e-3, 1e4, 57) {
            let k = wave_number(omega, depth, G).unwrap();
            assert!(k.is_finite() && k > 0.0);
            let residual = (omega * omega - G * k * (k * depth).tanh()) / (omega * omega);
            worst = worst.max(residual.abs());
        }
    }
    assert!(worst < 1e-12, "worst relative residual {worst:e}");
}

#[test]
fn phase_velocity_is_omega_over_k() {
    let c = phase_velocity_m_s(2.618, TANK_DEPTH_M, G).unwrap();
    assert!(rel(c, 2.618 / 0.887_247) < 1e-6);
    // Deep water: c = g/ω.
    let c = phase_velocity_m_s(3.0, f64::INFINITY, G).unwrap();
    assert!(rel(c, G / 3.0) < 1e-15);
    // Shallow water: c → √(gh).
    let c = phase_velocity_m_s(0.01, 0.001, G).unwrap();
    assert!(rel(c, (G * 0.001).sqrt()) < 1e-8);
}

// ---------------------------------------------------------------------------------------
// Group velocity and energy flux
// ---------------------------------------------------------------------------------------

#[test]
fn group_velocity_deep_limit_is_half_phase_velocity() {
    for (omega, depth) in [
        (3.0, f64::INFINITY),
        (10.0, 1e6), // kh = 1e7: sinh would overflow
        (10.0, 10.0),
        (5.0, 100.0),
    ] {
        let c = phase_velocity_m_s(omega, depth, G).unwrap();
        let c_g = group_velocity_m_s(omega, depth, G).unwrap();
        assert!(c_g.is_finite());
        assert!(
            rel(c_g, c / 2.0) < 1e-15,
            "ω = {omega}, h = {depth}: {c_g} vs {c}/2"
        );
    }
}

#[test]
fn group_velocity_shallow_limit_is_sqrt_gh() {
    for depth in [0.001, 0.01] {
        let c_g = group_velocity_m_s(0.01, depth, G).unwrap();
        assert!(rel(c_g, (G * depth).sqrt()) < 1e-6, "h = {depth}: {c_g}");
    }
}

#[test]
fn group_velocity_equals_finite_difference_of_dispersion() {
    for (omega, depth) in [
        (3.142, TANK_DEPTH_M),
        (2.618, TANK_DEPTH_M),
        (2.244, TANK_DEPTH_M),
        (0.3, TANK_DEPTH_M),
        (1.0, 50.0),
        (6.0, 0.05),
    ] {
        let d = 1e-5 * omega;
        let k_plus = wave_number(omega + d, depth, G).unwrap();
        let k_minus = wave_number(omega - d, depth, G).unwrap();
        let fd = 2.0 * d / (k_plus - k_minus);
        let c_g = group_velocity_m_s(omega, depth, G).unwrap();
        assert!(
            rel(c_g, fd) < 1e-7,
            "ω = {omega}, h = {depth}: {c_g} vs dω/dk {fd}"
        );
    }
}

#[test]
fn regular_energy_flux_known_answer() {
    // Case 2 of MODEL.md: H = 0.170 m, ω = 2.618 rad/s, h = 1.2 m, ρ = 1000 kg/m³.
    let (height, omega, rho) = (0.170, 2.618, 1000.0);
    let k = wave_number(omega, TANK_DEPTH_M, G).unwrap();
    let kh2 = 2.0 * k * TANK_DEPTH_M;
    let c_g = omega / (2.0 * k) * (1.0 + kh2 / kh2.sinh());
    let expected = rho * G * height * height / 8.0 * c_g;
    let p = regular_energy_flux_w_per_m(height, omega, TANK_DEPTH_M, rho, G).unwrap();
    assert!(rel(p, expected) < 1e-14);
    assert!((p - 79.14).abs() < 0.01, "P_w = {p}");
    // A field of the same wave carries the same flux.
    let field = WaveField::regular(height, omega, TANK_DEPTH_M, G, 0.0).unwrap();
    assert!(rel(field.energy_flux_w_per_m(rho), p) < 1e-14);
}

// ---------------------------------------------------------------------------------------
// Spectra
// ---------------------------------------------------------------------------------------

/// m0 over a band wide enough that only ~1e−5 of the energy lies outside.
fn m0_wide(spectrum: &Spectrum) -> f64 {
    let wp = spectrum.peak_omega_rad_s(G);
    simpson(|w| spectrum.density_m2_s(w, G), 0.2 * wp, 20.0 * wp, 20_000)
}

#[test]
fn spectra_integrate_to_hs_squared_over_16() {
    let hs = 0.15;
    let mut spectra = vec![PM];
    spectra.extend([1.0, 2.0, 3.3, 7.0].map(jonswap));
    for s in &spectra {
        let m0 = m0_wide(s);
        // Required: 1 %. Achieved: the tail above 20 ωp, 1 − exp(−1.25/20⁴) = 7.8e−6.
        assert!(rel(m0, hs * hs / 16.0) < 1e-4, "{s:?}: m0 = {m0}");
        assert!(rel(4.0 * m0.sqrt(), s.significant_height_m(G)) < 1e-4);
    }
    // PM by wind, V = 3 m/s: Hs = 2√(A/β) V²/g = 0.19197 m.
    let wind = Spectrum::PiersonMoskowitzWind {
        wind_speed_m_s: 3.0,
    };
    let hs_wind = wind.significant_height_m(G);
    assert!((hs_wind - 0.191_97).abs() < 1e-5, "Hs = {hs_wind}");
    assert!(rel(m0_wide(&wind), hs_wind * hs_wind / 16.0) < 1e-4);
}

/// ω of the largest density on a fine grid over [lo, hi], and the grid step.
fn argmax(spectrum: &Spectrum, lo: f64, hi: f64) -> (f64, f64) {
    let n = 200_000;
    let step = (hi - lo) / n as f64;
    let mut best = (lo, f64::MIN);
    for i in 0..=n {
        let w = lo + i as f64 * step;
        let s = spectrum.density_m2_s(w, G);
        if s > best.1 {
            best = (w, s);
        }
    }
    (best.0, step)
}

#[test]
fn pierson_moskowitz_peaks_at_omega_p() {
    let wp = TAU / 2.4;
    let (w, step) = argmax(&PM, 0.5 * wp, 2.0 * wp);
    assert!((w - wp).abs() <= step, "peak at {w}, ωp = {wp}");
    assert_eq!(PM.peak_omega_rad_s(G), wp);
    // JONSWAP peaks at ωp too.
    let (w, step) = argmax(&jonswap(3.3), 0.5 * wp, 2.0 * wp);
    assert!((w - wp).abs() <= step, "JONSWAP peak at {w}, ωp = {wp}");
}

#[test]
fn pierson_moskowitz_wind_peaks_at_0_877_g_over_v() {
    // dS/dω = 0 ⇔ ω⁴ = 4B/5 ⇒ ωp = (0.8 · 0.74)^¼ g/V = 0.87715 g/V: the 0.877 holds.
    assert!(((0.8f64 * 0.74).powf(0.25) - 0.877).abs() < 2e-4);
    for v in [3.0, 10.0, 20.0] {
        let s = Spectrum::PiersonMoskowitzWind { wind_speed_m_s: v };
        let wp = 0.877 * G / v;
        let (w, step) = argmax(&s, 0.5 * wp, 2.0 * wp);
        assert!(
            rel(w, wp) < 2e-4 + step / wp,
            "V = {v}: peak {w}, 0.877 g/V = {wp}"
        );
        assert!((w - s.peak_omega_rad_s(G)).abs() <= step);
    }
    // The study's V = 3 m/s sea peaks at 2.868 rad/s, inside its band 1.5–4.0 rad/s.
    let s = Spectrum::PiersonMoskowitzWind {
        wind_speed_m_s: 3.0,
    };
    assert!((s.peak_omega_rad_s(G) - 2.8683).abs() < 1e-4);
}

#[test]
fn jonswap_with_gamma_one_is_pierson_moskowitz() {
    let j = jonswap(1.0);
    for w in log_space(0.1, 50.0, 500) {
        assert_eq!(j.density_m2_s(w, G), PM.density_m2_s(w, G), "ω = {w}");
    }
    assert_eq!(jonswap_normalisation(1.0), 1.0);
}

#[test]
fn jonswap_peak_enhancement_and_normalisation() {
    let wp = TAU / 2.4;
    for gamma in [1.5, 3.3, 7.0] {
        let ratio = jonswap(gamma).density_m2_s(wp, G) / PM.density_m2_s(wp, G);
        assert!(rel(ratio, gamma * jonswap_normalisation(gamma)) < 1e-14);
        // Far from the peak the shape is PM times N(γ).
        let far = jonswap(gamma).density_m2_s(3.0 * wp, G) / PM.density_m2_s(3.0 * wp, G);
        assert!(rel(far, jonswap_normalisation(gamma)) < 1e-12);
    }
    // The IEC / MHKiT factor C(γ) = 1 − 0.287 ln γ is within 1 % of N(γ) up to γ = 5 and
    // 1.8 % at γ = 7 (so its Hs is within 0.9 %).
    let n33 = jonswap_normalisation(3.3);
    assert!((n33 - 0.6558).abs() < 1e-4, "N(3.3) = {n33}");
    for gamma in [1.5, 2.0, 3.3, 5.0, 7.0] {
        let c = 1.0 - 0.287 * f64::ln(gamma);
        let tol = if gamma <= 5.0 { 0.01 } else { 0.02 };
        assert!(rel(c, jonswap_normalisation(gamma)) < tol, "γ = {gamma}");
    }
}

#[test]
fn spectrum_density_is_zero_at_and_below_zero_frequency() {
    let wind = Spectrum::PiersonMoskowitzWind {
        wind_speed_m_s: 3.0,
    };
    for s in [PM, jonswap(3.3), wind] {
        for w in [0.0, -1.0, 1e-300, 1e-3] {
            assert_eq!(s.density_m2_s(w, G), 0.0, "{s:?} at ω = {w}");
        }
        assert!(s.density_m2_s(f64::NAN, G).is_nan());
    }
}

// ---------------------------------------------------------------------------------------
// Irregular seas
// ---------------------------------------------------------------------------------------

/// The study's irregular sea (MODEL.md §6): PM by wind V = 3 m/s over 1.5–4.0 rad/s.
fn study_band(components: usize) -> Band {
    Band {
        omega_min_rad_s: 1.5,
        omega_max_rad_s: 4.0,
        components,
    }
}

#[test]
fn irregular_same_seed_is_bit_identical_and_seeds_differ() {
    let s = jonswap(3.3);
    let band = study_band(150);
    let a = WaveField::from_spectrum(&s, band, TANK_DEPTH_M, G, 10.0, 42).unwrap();
    let b = WaveField::from_spectrum(&s, band, TANK_DEPTH_M, G, 10.0, 42).unwrap();
    let c = WaveField::from_spectrum(&s, band, TANK_DEPTH_M, G, 10.0, 43).unwrap();
    assert_eq!(a.components, b.components);
    let mut differ = 0;
    for i in 0..2000 {
        let t = i as f64 * 0.05;
        let (ea, eb, ec) = (
            a.elevation_m(0.3, t),
            b.elevation_m(0.3, t),
            c.elevation_m(0.3, t),
        );
        assert_eq!(ea.to_bits(), eb.to_bits(), "t = {t}");
        let (ua, ub) = (
            a.particle_velocity_m_s(0.3, -0.2, t),
            b.particle_velocity_m_s(0.3, -0.2, t),
        );
        assert_eq!(
            (ua.0.to_bits(), ua.1.to_bits()),
            (ub.0.to_bits(), ub.1.to_bits())
        );
        if ea != ec {
            differ += 1;
        }
    }
    assert!(
        differ > 1900,
        "seeds 42 and 43 agree at {} of 2000 samples",
        2000 - differ
    );
    // Same amplitudes and frequencies, different phases, all in [0, 2π).
    for (ca, cc) in a.components.iter().zip(&c.components) {
        assert_eq!(
            (ca.amplitude_m, ca.omega_rad_s),
            (cc.amplitude_m, cc.omega_rad_s)
        );
        assert_ne!(ca.phase_rad, cc.phase_rad);
        assert!((0.0..TAU).contains(&ca.phase_rad));
    }
    // Phases look uniform: mean ≈ π, mean of cos ≈ 0.
    let n = 20_000;
    let big = WaveField::from_spectrum(&s, study_band(n), TANK_DEPTH_M, G, 0.0, 7).unwrap();
    let mean: f64 = big.components.iter().map(|c| c.phase_rad).sum::<f64>() / n as f64;
    let mean_cos: f64 = big
        .components
        .iter()
        .map(|c| c.phase_rad.cos())
        .sum::<f64>()
        / n as f64;
    assert!(
        (mean - PI).abs() < 0.05 && mean_cos.abs() < 0.03,
        "{mean} {mean_cos}"
    );
}

#[test]
fn irregular_phases_of_a_seeded_sea_are_pinned() {
    // The first phases of the study's sea for three seeds, as bit patterns, computed with
    // the SplitMix64 the twin used before `rand_xoshiro` (state = seed, 53 high bits of
    // each output scaled to [0, 2π)): a seed names the same sea in every version.
    let s = Spectrum::PiersonMoskowitzWind {
        wind_speed_m_s: 3.0,
    };
    let pinned: [(u64, [u64; 4]); 3] = [
        (
            0,
            [
                0x4016_3334_a3c0_4ed8,
                0x4005_b0e2_f2eb_b7f5,
                0x3fc5_4261_84c5_8a7d,
                0x4018_66a3_0e0e_f6d9,
            ],
        ),
        (
            42,
            [
                0x4012_a337_03ac_f0aa,
                0x3ff0_1371_340d_dce0,
                0x3ffc_020e_f061_c2db,
                0x4001_4d08_98b9_9927,
            ],
        ),
        (
            u64::MAX,
            [
                0x4016_779c_c8c8_927e,
                0x4016_efa2_3de9_2169,
                0x3ff6_1092_6019_ddfc,
                0x4005_6cc4_f395_46ec,
            ],
        ),
    ];
    for (seed, bits) in pinned {
        let field =
            WaveField::from_spectrum(&s, study_band(200), TANK_DEPTH_M, G, 0.0, seed).unwrap();
        for (i, (c, &b)) in field.components.iter().zip(&bits).enumerate() {
            assert_eq!(
                c.phase_rad.to_bits(),
                b,
                "seed {seed}, component {i}: φ = {} vs {}",
                c.phase_rad,
                f64::from_bits(b)
            );
        }
    }
    // Seed 42's first phase in decimal, as a reader would check it.
    let field = WaveField::from_spectrum(&s, study_band(200), TANK_DEPTH_M, G, 0.0, 42).unwrap();
    assert_eq!(field.components[0].phase_rad, 4.659389550619531);
}

#[test]
fn irregular_record_variance_equals_sum_of_half_squared_amplitudes() {
    // Band 1.5–4.0 rad/s in 200 bins: Δω = 0.0125 rad/s and ω_min = 120 Δω, so the bin
    // centres are odd multiples of Δω/2: η is periodic with 2T, T = 2π/Δω, and η² (whose
    // frequencies are differences and sums of bin centres, multiples of Δω) with T. Sampled
    // finely enough, the mean of η over 2T is exactly 0 and the mean of η² over T exactly
    // Σ a²/2 (discrete orthogonality).
    let s = Spectrum::PiersonMoskowitzWind {
        wind_speed_m_s: 3.0,
    };
    let band = study_band(200);
    let field = WaveField::from_spectrum(&s, band, TANK_DEPTH_M, G, 0.0, 2019).unwrap();
    let period = band.repeat_period_s();
    assert!((period - 502.65).abs() < 0.01);
    let m = 8192;
    let eta: Vec<f64> = (0..2 * m)
        .map(|j| field.elevation_m(0.0, j as f64 * period / m as f64))
        .collect();
    let mean = eta.iter().sum::<f64>() / (2 * m) as f64;
    let variance = eta[..m].iter().map(|e| e * e).sum::<f64>() / m as f64;
    let m0: f64 = field
        .components
        .iter()
        .map(|c| c.amplitude_m.powi(2) / 2.0)
        .sum();
    assert!(mean.abs() < 1e-12, "mean {mean}");
    assert!(rel(variance, m0) < 1e-9, "{variance} vs {m0}");
    // After T the record comes back with a common phase shift of π (ω_min/Δω + ½ = 120.5):
    // η(t + T) = −η(t).
    for j in (0..m).step_by(97) {
        assert!((eta[j + m] + eta[j]).abs() < 1e-9, "j = {j}");
    }
    assert!(rel(field.significant_height_m(), 4.0 * m0.sqrt()) < 1e-15);
}

#[test]
fn irregular_significant_height_matches_spectrum() {
    // JONSWAP Hs = 0.15 m, Tp = 2.4 s over 0.5–4 ωp: within 2 % of Hs (0.5 % of m0 lies
    // above 4 ωp).
    let s = jonswap(3.3);
    let wp = s.peak_omega_rad_s(G);
    let band = Band {
        omega_min_rad_s: 0.5 * wp,
        omega_max_rad_s: 4.0 * wp,
        components: 300,
    };
    let field = WaveField::from_spectrum(&s, band, TANK_DEPTH_M, G, 0.0, 1).unwrap();
    let hs = field.significant_height_m();
    assert!(rel(hs, 0.15) < 0.02, "Hs = {hs}");

    // The study's sea, PM V = 3 m/s (Hs 0.192 m), cut to 1.5–4.0 rad/s: the band holds
    // exp(−B/4⁴) − exp(−B/1.5⁴) = 72 % of m0, so the discretised Hs is 0.163 m (−15 %).
    let wind = Spectrum::PiersonMoskowitzWind {
        wind_speed_m_s: 3.0,
    };
    let field = WaveField::from_spectrum(&wind, study_band(200), TANK_DEPTH_M, G, 0.0, 1).unwrap();
    let b = 0.74 * (G / 3.0f64).powi(4);
    let fraction = (-b / 4.0f64.powi(4)).exp() - (-b / 1.5f64.powi(4)).exp();
    let hs_band = wind.significant_height_m(G) * fraction.sqrt();
    assert!((fraction - 0.72).abs() < 0.01, "fraction {fraction}");
    assert!(rel(field.significant_height_m(), hs_band) < 0.005);
    assert!((field.significant_height_m() - 0.163).abs() < 0.001);
}

#[test]
fn irregular_components_sit_at_bin_centres_with_sqrt_2_s_domega() {
    let band = study_band(10);
    let field = WaveField::from_spectrum(&PM, band, TANK_DEPTH_M, G, 0.0, 5).unwrap();
    assert_eq!(field.components.len(), 10);
    for (i, c) in field.components.iter().enumerate() {
        let w = 1.5 + (i as f64 + 0.5) * 0.25;
        assert!((c.omega_rad_s - w).abs() < 1e-14);
        let a = (2.0 * PM.density_m2_s(c.omega_rad_s, G) * 0.25).sqrt();
        assert!(rel(c.amplitude_m, a) < 1e-15);
        assert_eq!(
            c.wave_number_rad_m,
            wave_number(w, TANK_DEPTH_M, G).unwrap()
        );
    }
}

#[test]
fn spectrum_energy_flux_is_the_integral_of_rho_g_s_cg() {
    let rho = 1000.0;
    let s = jonswap(3.3);
    let band = Band {
        omega_min_rad_s: 1.0,
        omega_max_rad_s: 12.0,
        components: 2000,
    };
    let field = WaveField::from_spectrum(&s, band, TANK_DEPTH_M, G, 0.0, 3).unwrap();
    let integral = simpson(
        |w| rho * G * s.density_m2_s(w, G) * group_velocity_m_s(w, TANK_DEPTH_M, G).unwrap(),
        1.0,
        12.0,
        20_000,
    );
    assert!(rel(field.energy_flux_w_per_m(rho), integral) < 1e-5);
}

// ---------------------------------------------------------------------------------------
// Regular wave, ramp
// ---------------------------------------------------------------------------------------

#[test]
fn regular_wave_is_a_cosine_travelling_along_x() {
    let (h, w) = (0.17, 2.618);
    let field = WaveField::regular(h, w, TANK_DEPTH_M, G, 0.0).unwrap();
    let k = wave_number(w, TANK_DEPTH_M, G).unwrap();
    let c = w / k;
    for i in 0..100 {
        let t = i as f64 * 0.037;
        assert!((field.elevation_m(0.0, t) - h / 2.0 * (w * t).cos()).abs() < 1e-15);
        // One wavelength further: the same; the crest moves at c.
        assert!((field.elevation_m(TAU / k, t) - field.elevation_m(0.0, t)).abs() < 1e-13);
        assert!((field.elevation_m(c * 0.5, t + 0.5) - field.elevation_m(0.0, t)).abs() < 1e-13);
    }
    assert!(
        rel(
            field.significant_height_m(),
            4.0 * (0.085f64 * 0.085 / 2.0).sqrt()
        ) < 1e-15
    );
    let still = WaveField::still(TANK_DEPTH_M, G);
    assert_eq!(still.elevation_m(1.0, 2.0), 0.0);
    assert_eq!(still.particle_velocity_m_s(1.0, -0.5, 2.0), (0.0, 0.0));
    assert_eq!(still.energy_flux_w_per_m(1000.0), 0.0);
}

#[test]
fn ramp_is_a_half_cosine_from_zero_to_one() {
    let field = WaveField::regular(0.1, 3.0, TANK_DEPTH_M, G, 8.0).unwrap();
    assert_eq!(field.ramp(-1.0), 0.0);
    assert_eq!(field.ramp(0.0), 0.0);
    assert!((field.ramp(4.0) - 0.5).abs() < 1e-15);
    assert!((field.ramp(2.0) - 0.5 * (1.0 - (PI / 4.0).cos())).abs() < 1e-15);
    assert_eq!(field.ramp(8.0), 1.0);
    assert_eq!(field.ramp(100.0), 1.0);
    let steady = WaveField::regular(0.1, 3.0, TANK_DEPTH_M, G, 0.0).unwrap();
    for t in [-5.0, 0.0, 3.0] {
        assert_eq!(steady.ramp(t), 1.0);
        let expected = field.ramp(t) * steady.elevation_m(0.2, t);
        assert!((field.elevation_m(0.2, t) - expected).abs() < 1e-16);
    }
}

// ---------------------------------------------------------------------------------------
// Measured records
// ---------------------------------------------------------------------------------------

/// A record at x = 0 from known components (a, m, φ) on the DFT grid of n samples of dt,
/// starting at t0, plus a mean offset.
fn synthesise(
    n: usize,
    dt: f64,
    t0: f64,
    mean: f64,
    parts: &[(f64, usize, f64)],
) -> (Vec<f64>, Vec<f64>) {
    let times: Vec<f64> = (0..n).map(|i| t0 + i as f64 * dt).collect();
    let eta = times
        .iter()
        .map(|&t| {
            mean + parts
                .iter()
                .map(|&(a, m, phase)| a * (TAU * m as f64 / (n as f64 * dt) * t + phase).cos())
                .sum::<f64>()
        })
        .collect();
    (times, eta)
}

fn check_three_component_decomposition(n: usize) {
    let (dt, t0, mean) = (0.02, 5.0, 0.07);
    let parts = [(0.03, 40, 0.3), (0.012, 97, 2.0), (0.005, 210, 5.5)];
    let (times, eta) = synthesise(n, dt, t0, mean, &parts);
    let field = WaveField::from_measured(&times, &eta, TANK_DEPTH_M, G, 0.0).unwrap();
    assert_eq!(field.components.len(), n / 2);
    // The record, less its mean, at the sample times.
    let worst = times
        .iter()
        .zip(&eta)
        .map(|(&t, &e)| (field.elevation_m(0.0, t) - (e - mean)).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "n = {n}: worst reproduction error {worst:e}");
    // The three components, at the right frequencies, amplitudes and phases.
    for &(a, m, phase) in &parts {
        let c = field.components[m - 1];
        let omega = TAU * m as f64 / (n as f64 * dt);
        assert!(rel(c.omega_rad_s, omega) < 1e-12, "m = {m}");
        assert!(
            (c.amplitude_m - a).abs() < 1e-12,
            "m = {m}: a = {}",
            c.amplitude_m
        );
        let d_phase = (c.phase_rad - phase + PI).rem_euclid(TAU) - PI;
        assert!(
            d_phase.abs() < 1e-9,
            "m = {m}: φ = {} vs {phase}",
            c.phase_rad
        );
        assert_eq!(
            c.wave_number_rad_m,
            wave_number(c.omega_rad_s, TANK_DEPTH_M, G).unwrap()
        );
    }
    // Nothing anywhere else.
    let others = field
        .components
        .iter()
        .enumerate()
        .filter(|(i, _)| !parts.iter().any(|p| p.1 == i + 1))
        .map(|(_, c)| c.amplitude_m)
        .fold(0.0, f64::max);
    assert!(others < 1e-12, "largest spurious amplitude {others:e}");
}

#[test]
fn measured_three_components_are_recovered_bluestein_length() {
    check_three_component_decomposition(3000);
}

#[test]
fn measured_three_components_are_recovered_power_of_two_length() {
    check_three_component_decomposition(4096);
}

#[test]
fn measured_arbitrary_record_is_reproduced_at_the_samples() {
    // Pseudo-random records (odd and even lengths: the Nyquist term matters for even N).
    for n in [1000usize, 1001, 17] {
        let mut state: u64 = 0x2545_F491_4F6C_DD1D ^ n as u64;
        let mut next = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let times: Vec<f64> = (0..n).map(|i| -3.0 + i as f64 * 0.01).collect();
        let eta: Vec<f64> = (0..n).map(|_| 0.1 * next() + 0.02).collect();
        let mean = eta.iter().sum::<f64>() / n as f64;
        let field = WaveField::from_measured(&times, &eta, TANK_DEPTH_M, G, 0.0).unwrap();
        for (&t, &e) in times.iter().zip(&eta) {
            let err = (field.elevation_m(0.0, t) - (e - mean)).abs();
            assert!(err < 1e-9, "n = {n}, t = {t}: error {err:e}");
        }
    }
}

#[test]
fn measured_record_accepts_rounded_times() {
    // Times printed to 4 decimals at 30 Hz (errors up to 0.15 % of a step) are accepted.
    let times: Vec<f64> = (0..300)
        .map(|i| (i as f64 / 30.0 * 1e4).round() / 1e4)
        .collect();
    let eta: Vec<f64> = times.iter().map(|&t| 0.05 * (2.0 * t).cos()).collect();
    assert!(WaveField::from_measured(&times, &eta, TANK_DEPTH_M, G, 0.0).is_ok());
}

// ---------------------------------------------------------------------------------------
// Particle kinematics
// ---------------------------------------------------------------------------------------

#[test]
fn deep_water_surface_speed_is_a_omega() {
    let (a, w) = (0.05, 3.0);
    for depth in [f64::INFINITY, 50.0] {
        let field = WaveField::regular(2.0 * a, w, depth, G, 0.0).unwrap();
        let k = field.components[0].wave_number_rad_m;
        for i in 0..50 {
            let t = i as f64 * 0.11;
            let (u, v) = field.particle_velocity_m_s(0.4, 0.0, t);
            assert!(rel(u.hypot(v), a * w) < 1e-14, "h = {depth}, t = {t}");
            assert!((u - a * w * (w * t - k * 0.4).cos()).abs() < 1e-15);
            // Above the still-water level (in a crest) the z = 0 values are used.
            assert_eq!(
                field.particle_velocity_m_s(0.4, 0.03, t),
                field.particle_velocity_m_s(0.4, 0.0, t)
            );
            // Below the surface the orbit shrinks as e^{kz}.
            let (u, v) = field.particle_velocity_m_s(0.4, -0.7, t);
            assert!(rel(u.hypot(v), a * w * (-0.7 * k).exp()) < 1e-13);
        }
    }
}

#[test]
fn kinematics_satisfy_continuity_and_boundary_conditions() {
    let s = jonswap(3.3);
    let band = Band {
        omega_min_rad_s: 1.0,
        omega_max_rad_s: 12.0,
        components: 60,
    };
    for depth in [TANK_DEPTH_M, 0.3, f64::INFINITY] {
        let field = WaveField::from_spectrum(&s, band, depth, G, 0.0, 11).unwrap();
        let scale: f64 = field
            .components
            .iter()
            .map(|c| c.amplitude_m * c.omega_rad_s * c.wave_number_rad_m)
            .sum();
        let d = 1e-4;
        let bed = if depth.is_finite() { -depth } else { -2.0 };
        for &(x, t) in &[(0.0, 1.0), (0.7, 3.3), (-2.0, 10.0)] {
            for frac in [0.1, 0.5, 0.9] {
                let z = bed * frac;
                let (u_xp, _) = field.particle_velocity_m_s(x + d, z, t);
                let (u_xm, _) = field.particle_velocity_m_s(x - d, z, t);
                let (_, w_zp) = field.particle_velocity_m_s(x, z + d, t);
                let (_, w_zm) = field.particle_velocity_m_s(x, z - d, t);
                let div = (u_xp - u_xm) / (2.0 * d) + (w_zp - w_zm) / (2.0 * d);
                assert!(
                    div.abs() < 1e-6 * scale,
                    "h = {depth}, z = {z}: div = {div:e}"
                );
            }
            // Kinematic surface condition of linear theory: w(z = 0) = ∂η/∂t.
            let dt = 1e-5;
            let deta = (field.elevation_m(x, t + dt) - field.elevation_m(x, t - dt)) / (2.0 * dt);
            let (_, w0) = field.particle_velocity_m_s(x, 0.0, t);
            assert!(
                (w0 - deta).abs() < 1e-7 * scale,
                "h = {depth}: {w0} vs {deta}"
            );
            // No flow through the bed.
            if depth.is_finite() {
                let (_, w_bed) = field.particle_velocity_m_s(x, -depth, t);
                assert!(w_bed.abs() < 1e-15, "w at bed {w_bed}");
            }
        }
    }
}

#[test]
fn acceleration_is_the_time_derivative_of_velocity_ramp_included() {
    let field = WaveField::regular(0.15, 2.244, TANK_DEPTH_M, G, 5.0).unwrap();
    let d = 1e-5;
    for t in [0.7, 2.5, 4.9, 6.0, 12.3] {
        let (ax, az) = field.particle_acceleration_m_s2(0.3, -0.4, t);
        let (up, wp) = field.particle_velocity_m_s(0.3, -0.4, t + d);
        let (um, wm) = field.particle_velocity_m_s(0.3, -0.4, t - d);
        let (fx, fz) = ((up - um) / (2.0 * d), (wp - wm) / (2.0 * d));
        assert!(
            (ax - fx).abs() < 1e-7 && (az - fz).abs() < 1e-7,
            "t = {t}: ({ax}, {az}) vs ({fx}, {fz})"
        );
    }
    // Steady, deep water: |a| = a ω² at the surface.
    let deep = WaveField::regular(0.1, 3.0, f64::INFINITY, G, 0.0).unwrap();
    let (ax, az) = deep.particle_acceleration_m_s2(0.0, 0.0, 0.8);
    assert!(rel(ax.hypot(az), 0.05 * 9.0) < 1e-14);
}

// ---------------------------------------------------------------------------------------
// Bad input
// ---------------------------------------------------------------------------------------

fn assert_err_names<T: std::fmt::Debug>(result: Result<T>, words: &[&str]) {
    let message = result.expect_err("expected an error").to_string();
    for word in words {
        assert!(message.contains(word), "{message:?} does not name {word:?}");
    }
}

#[test]
fn bad_dispersion_input_names_the_parameter() {
    for omega in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert_err_names(wave_number(omega, 1.2, G), &["omega_rad_s"]);
        assert_err_names(group_velocity_m_s(omega, 1.2, G), &["omega_rad_s"]);
        assert_err_names(phase_velocity_m_s(omega, 1.2, G), &["omega_rad_s"]);
    }
    for depth in [0.0, -1.2, f64::NAN, f64::NEG_INFINITY] {
        assert_err_names(wave_number(2.0, depth, G), &["depth_m"]);
    }
    for g in [0.0, -9.81, f64::NAN] {
        assert_err_names(wave_number(2.0, 1.2, g), &["gravity_m_s2"]);
    }
    assert_err_names(
        regular_energy_flux_w_per_m(-0.1, 2.0, 1.2, 1000.0, G),
        &["height_m"],
    );
    assert_err_names(
        regular_energy_flux_w_per_m(0.1, 2.0, 1.2, 0.0, G),
        &["density_kg_m3"],
    );
    assert_err_names(
        WaveField::regular(f64::NAN, 2.0, 1.2, G, 0.0),
        &["height_m"],
    );
    assert_err_names(WaveField::regular(0.1, 2.0, 1.2, G, -1.0), &["ramp_s"]);
    assert_err_names(WaveField::regular(0.1, 0.0, 1.2, G, 0.0), &["omega_rad_s"]);
}

#[test]
fn bad_band_and_spectrum_input_names_the_parameter() {
    let band = study_band(10);
    let pm = |band| WaveField::from_spectrum(&PM, band, 1.2, G, 0.0, 1);
    assert_err_names(
        pm(Band {
            omega_max_rad_s: 1.5,
            ..band
        }),
        &["empty", "omega_max_rad_s", "omega_min_rad_s"],
    );
    assert_err_names(
        pm(Band {
            omega_max_rad_s: 1.0,
            ..band
        }),
        &["empty"],
    );
    assert_err_names(
        pm(Band {
            components: 0,
            ..band
        }),
        &["band.components"],
    );
    assert_err_names(
        pm(Band {
            omega_min_rad_s: 0.0,
            ..band
        }),
        &["band.omega_min_rad_s"],
    );
    assert_err_names(
        pm(Band {
            omega_min_rad_s: f64::NAN,
            ..band
        }),
        &["band.omega_min_rad_s"],
    );
    assert_err_names(
        pm(Band {
            omega_max_rad_s: f64::INFINITY,
            ..band
        }),
        &["band.omega_max_rad_s"],
    );
    for gamma in [0.5, 0.0, -2.0, f64::NAN, f64::INFINITY] {
        assert_err_names(jonswap(gamma).validate(), &["gamma"]);
        assert_err_names(
            WaveField::from_spectrum(&jonswap(gamma), band, 1.2, G, 0.0, 1),
            &["gamma"],
        );
    }
    let bad_hs = Spectrum::PiersonMoskowitz {
        significant_height_m: -0.1,
        peak_period_s: 2.0,
    };
    assert_err_names(bad_hs.validate(), &["significant_height_m"]);
    let bad_tp = Spectrum::Jonswap {
        significant_height_m: 0.1,
        peak_period_s: f64::NAN,
        gamma: 3.3,
    };
    assert_err_names(bad_tp.validate(), &["peak_period_s"]);
    let bad_wind = Spectrum::PiersonMoskowitzWind {
        wind_speed_m_s: 0.0,
    };
    assert_err_names(bad_wind.validate(), &["wind_speed_m_s"]);
    assert_err_names(
        WaveField::from_spectrum(&PM, band, 0.0, G, 0.0, 1),
        &["depth_m"],
    );
    assert!(PM.validate().is_ok() && jonswap(1.0).validate().is_ok() && band.validate().is_ok());
}

#[test]
fn bad_measured_records_name_the_sample() {
    let times: Vec<f64> = (0..20).map(|i| i as f64 * 0.1).collect();
    let eta: Vec<f64> = times.iter().map(|t| (3.0 * t).sin()).collect();
    let measured = |t: &[f64], e: &[f64]| WaveField::from_measured(t, e, 1.2, G, 0.0);
    assert!(measured(&times, &eta).is_ok());

    let mut jitter = times.clone();
    jitter[7] += 0.01; // 10 % of a step
    assert_err_names(
        measured(&jitter, &eta),
        &["non-uniform", "sample 7", "times_s[7]"],
    );

    let mut back = times.clone();
    back[4] = back[3];
    assert_err_names(
        measured(&back, &eta),
        &["does not increase", "sample 4", "times_s[4]"],
    );
    back[4] = back[3] - 0.05;
    assert_err_names(measured(&back, &eta), &["sample 4"]);

    // A gap (a missing sample) breaks uniformity too.
    let gap: Vec<f64> = times
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != 12)
        .map(|(_, &t)| t)
        .collect();
    assert_err_names(measured(&gap, &eta[..19]), &["non-uniform"]);

    assert_err_names(
        measured(&times, &eta[..19]),
        &["times_s has 20", "elevation_m has 19"],
    );
    assert_err_names(measured(&times[..1], &eta[..1]), &["at least 2"]);
    assert_err_names(measured(&[], &[]), &["at least 2"]);

    let mut nan = eta.clone();
    nan[3] = f64::NAN;
    assert_err_names(measured(&times, &nan), &["elevation_m[3]"]);
    let mut inf = times.clone();
    inf[5] = f64::INFINITY;
    assert_err_names(measured(&inf, &eta), &["times_s[5]"]);
    assert_err_names(
        WaveField::from_measured(&times, &eta, -1.0, G, 0.0),
        &["depth_m"],
    );
}

// ---------------------------------------------------------------------------------------
// Independent cross-check against MHKiT (skipped without python3 + mhkit)
// ---------------------------------------------------------------------------------------

const MHKIT_SCRIPT: &str = r#"
import json, sys
try:
    import numpy as np
    import pandas as pd
    import mhkit.wave.resource as r
except Exception as e:
    print("mhkit import failed: %r" % (e,), file=sys.stderr)
    sys.exit(3)
inp = json.loads(sys.argv[1])
h, g, rho = inp["depth_m"], inp["gravity_m_s2"], inp["density_kg_m3"]
f = np.array(inp["omega_rad_s"]) / (2 * np.pi)
k = np.asarray(r.wave_number(f, h, g=g, to_pandas=False), dtype=float).ravel()
cg = r.wave_celerity(pd.Series(k, index=pd.Index(f, name="f")), h, g=g, depth_check=False, to_pandas=False)
fs = np.array(inp["spectrum_omega_rad_s"]) / (2 * np.pi)
first = lambda ds: list(ds.data_vars.values())[0]
pm = first(r.pierson_moskowitz_spectrum(fs.copy(), inp["tp_s"], inp["hs_m"], to_pandas=False))
js = first(r.jonswap_spectrum(fs.copy(), inp["tp_s"], inp["hs_m"], gamma=inp["gamma"], to_pandas=False))
fb = np.array(inp["bin_omega_rad_s"]) / (2 * np.pi)
pmb = first(r.pierson_moskowitz_spectrum(fb.copy(), inp["tp_s"], inp["hs_m"], to_pandas=False))
flux = r.energy_flux(pmb, h, deep=False, rho=rho, g=g, ratio=1e9, to_pandas=False)
jsb = first(r.jonswap_spectrum(fb.copy(), inp["tp_s"], inp["hs_m"], gamma=inp["gamma"], to_pandas=False))
flux_js = r.energy_flux(jsb, h, deep=False, rho=rho, g=g, ratio=1e9, to_pandas=False)
# A regular wave of height H as a one-bin spectrum: S(f0)·Δf = H²/8.
regular = []
for H, w in inp["regular"]:
    f0, df = w / (2 * np.pi), 1e-3
    S = pd.Series([H * H / 8 / df, 0.0], index=pd.Index([f0, f0 + df], name="f"))
    regular.append(float(np.asarray(r.energy_flux(S, h, deep=False, rho=rho, g=g, ratio=1e9, to_pandas=False))))
print(json.dumps({"k": k.tolist(), "cg": np.asarray(cg.values).tolist(),
                  "pm": np.asarray(pm.values).tolist(), "jonswap": np.asarray(js.values).tolist(),
                  "flux": float(np.asarray(flux)), "flux_jonswap": float(np.asarray(flux_js)),
                  "regular": regular}))
"#;

/// (H, ω) of the regular waves cross-checked: chapter 3's three cases and the mass test.
const REGULAR_WAVES: [(f64, f64); 4] = [
    (0.084, 3.142),
    (0.170, 2.618),
    (0.151, 2.244),
    (0.150, 2.618),
];

#[test]
fn cross_check_against_mhkit() {
    let omegas = [0.5, 1.0, 2.244, 2.618, 3.142, 5.0, 10.0];
    let spectrum_omegas = [1.0, 2.0, 2.5, 2.61, 2.7, 3.0, 4.0, 6.0, 10.0];
    let (hs, tp, gamma, rho) = (0.15, 2.4, 3.3, 1000.0);
    let band = Band {
        omega_min_rad_s: 1.0,
        omega_max_rad_s: 15.0,
        components: 500,
    };
    let bins: Vec<f64> = (0..band.components)
        .map(|i| band.bin_centre_rad_s(i))
        .collect();
    let input = serde_json::json!({
        "depth_m": TANK_DEPTH_M, "gravity_m_s2": G, "density_kg_m3": rho,
        "omega_rad_s": omegas, "spectrum_omega_rad_s": spectrum_omegas,
        "bin_omega_rad_s": bins, "hs_m": hs, "tp_s": tp, "gamma": gamma,
        "regular": REGULAR_WAVES,
    });
    let output = match std::process::Command::new("python3")
        .arg("-c")
        .arg(MHKIT_SCRIPT)
        .arg(input.to_string())
        .output()
    {
        Ok(output) => output,
        Err(e) => {
            eprintln!("SKIPPED cross_check_against_mhkit: cannot run python3 ({e})");
            return;
        }
    };
    if output.status.code() == Some(3) {
        eprintln!(
            "SKIPPED cross_check_against_mhkit: {} (pip install \"mhkit[wave]\" to run it)",
            String::from_utf8_lossy(&output.stderr).trim()
        );
        return;
    }
    assert!(
        output.status.success(),
        "the MHKiT script failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let list = |key: &str| -> Vec<f64> {
        v[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };

    // Wave number (MHKiT: scipy fsolve, xtol 1.5e−8; agrees to 2e−10) and group velocity (IEC 62600-101 eq. 10).
    for ((&w, k_mhkit), cg_mhkit) in omegas.iter().zip(list("k")).zip(list("cg")) {
        let k = wave_number(w, TANK_DEPTH_M, G).unwrap();
        let cg = group_velocity_m_s(w, TANK_DEPTH_M, G).unwrap();
        assert!(rel(k, k_mhkit) < 1e-8, "ω = {w}: k = {k}, MHKiT {k_mhkit}");
        assert!(
            rel(cg, cg_mhkit) < 1e-7,
            "ω = {w}: c_g = {cg}, MHKiT {cg_mhkit}"
        );
    }
    // Spectra: MHKiT gives S(f) in m²/Hz; S(ω) = S(f) / 2π.
    let pm = Spectrum::PiersonMoskowitz {
        significant_height_m: hs,
        peak_period_s: tp,
    };
    let js = Spectrum::Jonswap {
        significant_height_m: hs,
        peak_period_s: tp,
        gamma,
    };
    let iec_factor = (1.0 - 0.287 * gamma.ln()) / jonswap_normalisation(gamma);
    for ((&w, s_pm), s_js) in spectrum_omegas.iter().zip(list("pm")).zip(list("jonswap")) {
        let ours = pm.density_m2_s(w, G);
        assert!(
            rel(ours, s_pm / TAU) < 1e-12,
            "PM at ω = {w}: {ours} vs {}",
            s_pm / TAU
        );
        let ours = js.density_m2_s(w, G) * iec_factor;
        assert!(
            rel(ours, s_js / TAU) < 1e-12,
            "JONSWAP at ω = {w}: {ours} vs {}",
            s_js / TAU
        );
    }
    // Energy flux of the discretised spectrum (rectangle rule on the same bin centres).
    let field = WaveField::from_spectrum(&pm, band, TANK_DEPTH_M, G, 0.0, 9).unwrap();
    let flux_mhkit = v["flux"].as_f64().unwrap();
    let flux = field.energy_flux_w_per_m(rho);
    assert!(
        rel(flux, flux_mhkit) < 1e-6,
        "J = {flux}, MHKiT {flux_mhkit}"
    );
    // JONSWAP flux: MHKiT normalises with IEC's (1 − 0.287 ln γ), the twin exactly; the
    // densities differ by that constant factor, and so do the fluxes.
    let field = WaveField::from_spectrum(&js, band, TANK_DEPTH_M, G, 0.0, 9).unwrap();
    let flux_js = field.energy_flux_w_per_m(rho) * iec_factor;
    let flux_js_mhkit = v["flux_jonswap"].as_f64().unwrap();
    assert!(
        rel(flux_js, flux_js_mhkit) < 1e-6,
        "JONSWAP J = {flux_js}, MHKiT {flux_js_mhkit}"
    );
    // Regular waves (the tank's, MODEL.md §4, and the mass test's H = 0.150 m): the P_w
    // behind P_c and ½·P_c of the validation.
    for ((h, w), j_mhkit) in REGULAR_WAVES.iter().zip(list("regular")) {
        let j = regular_energy_flux_w_per_m(*h, *w, TANK_DEPTH_M, rho, G).unwrap();
        assert!(
            rel(j, j_mhkit) < 1e-7,
            "H = {h}, ω = {w}: P_w = {j}, MHKiT {j_mhkit}"
        );
    }
    eprintln!("cross_check_against_mhkit: agreed (J = {flux:.4} W/m, IEC/exact JONSWAP factor {iec_factor:.5})");
}
