//! Linear (Airy) waves in water of finite depth: the dispersion relation, phase and group
//! velocity, energy flux, wave spectra (Pierson–Moskowitz, JONSWAP) and a wave field made
//! of linear components — regular, irregular from a spectrum, or decomposed from a
//! measured elevation record (MODEL.md §3 and §6).
//!
//! Conventions, used everywhere in this module:
//! - SI units; angles in radians; `omega` is the angular frequency (rad/s).
//! - x is horizontal, positive in the direction of wave travel; z is vertical, positive up,
//!   zero at the still-water level; the bed is at z = −h. `depth_m = f64::INFINITY` means
//!   deep water.
//! - One component is η(x, t) = a cos(ωt − kx + φ).
//! - Spectra are one-sided in angular frequency: S(ω) in m²·s, m0 = ∫₀^∞ S(ω) dω and the
//!   spectral significant height is Hs = 4 √m0.
//!
//! Determinism: the random phases of an irregular sea come from a SplitMix64 generator
//! (`rand_xoshiro`, integer arithmetic only), so the same seed gives bit-identical phases on
//! every machine. Measured records are decomposed by `rustfft`'s scalar code (no run-time
//! choice of SIMD paths). Amplitudes and elevations also go through `exp`, `cos`, … of the
//! platform's maths library: bit-identical for one target and libm (e.g. x86_64 glibc), and
//! equal to the last bit or so elsewhere.

use nalgebra::Complex;
use rand_xoshiro::rand_core::{Rng, SeedableRng};
use rand_xoshiro::SplitMix64;
use rustfft::FftPlannerScalar;
use std::f64::consts::{PI, TAU};

/// Standard gravity used by the twin (m/s²). (MHKiT and IEC use 9.80665.)
pub const GRAVITY_M_S2: f64 = 9.81;

/// Largest deviation of a measured sample time from the uniform grid that
/// [`WaveField::from_measured`] accepts, as a fraction of the time step.
pub const TIME_STEP_TOLERANCE: f64 = 0.01;

/// Pierson–Moskowitz (1964) constant α of the wind form, `A` in MODEL.md §6.
pub const PM_ALPHA: f64 = 8.1e-3;

/// Pierson–Moskowitz (1964) constant β of the wind form: B = β (g/V)⁴.
pub const PM_BETA: f64 = 0.74;

/// Result of the waves module.
pub type Result<T> = std::result::Result<T, WaveError>;

/// Anything that can be wrong with the input of the waves module. Every message names the
/// parameter (or the sample) at fault and what was expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WaveError {
    /// A scalar parameter is outside its domain (NaN, infinite, zero or negative…).
    #[error("{name} = {value} is invalid: expected {expected}")]
    Parameter {
        /// The parameter, as named in the API (e.g. `omega_rad_s`, `band.components`).
        name: String,
        /// The value given.
        value: f64,
        /// What the parameter must be.
        expected: &'static str,
    },
    /// A frequency band whose upper bound is not above its lower bound.
    #[error(
        "empty frequency band: band.omega_max_rad_s = {omega_max_rad_s} must be greater than \
         band.omega_min_rad_s = {omega_min_rad_s}"
    )]
    EmptyBand {
        /// Lower bound given (rad/s).
        omega_min_rad_s: f64,
        /// Upper bound given (rad/s).
        omega_max_rad_s: f64,
    },
    /// A measured record whose time and elevation arrays differ in length.
    #[error("measured record: times_s has {times} samples but elevation_m has {elevations}")]
    LengthMismatch {
        /// Length of `times_s`.
        times: usize,
        /// Length of `elevation_m`.
        elevations: usize,
    },
    /// A measured record too short to hold a wave.
    #[error("measured record: {samples} sample(s) given, at least 2 are needed")]
    TooShort {
        /// Number of samples given.
        samples: usize,
    },
    /// A measured record whose time does not increase at a sample.
    #[error(
        "measured record: time does not increase at sample {index}: times_s[{index}] = \
         {time_s} s is not after the previous sample ({previous_s} s)"
    )]
    NotIncreasing {
        /// 0-based index of the offending sample.
        index: usize,
        /// Its time (s).
        time_s: f64,
        /// The time of the sample before it (s).
        previous_s: f64,
    },
    /// A measured record whose samples are not uniformly spaced in time.
    #[error(
        "measured record: non-uniform time step at sample {index}: times_s[{index}] = {time_s} s, \
         but the uniform grid of step {step_s} s puts it at {expected_s} s (tolerance: \
         {TIME_STEP_TOLERANCE} of a step)"
    )]
    NonUniform {
        /// 0-based index of the first sample off the grid.
        index: usize,
        /// Its time (s).
        time_s: f64,
        /// Where the uniform grid puts it (s).
        expected_s: f64,
        /// Mean time step of the record (s).
        step_s: f64,
    },
    /// The dispersion relation could not be solved (not expected for valid input).
    #[error(
        "dispersion relation did not converge for omega_rad_s = {omega_rad_s}, depth_m = {depth_m}"
    )]
    NoConvergence {
        /// Angular frequency given (rad/s).
        omega_rad_s: f64,
        /// Depth given (m).
        depth_m: f64,
    },
}

fn parameter_error(name: &str, value: f64, expected: &'static str) -> WaveError {
    WaveError::Parameter {
        name: name.to_string(),
        value,
        expected,
    }
}

/// `value` must be finite and > 0.
fn check_positive(name: &str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(parameter_error(name, value, "a finite number > 0"))
    }
}

/// `value` must be finite and ≥ 0.
fn check_non_negative(name: &str, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(parameter_error(name, value, "a finite number >= 0"))
    }
}

/// A depth must be > 0; `f64::INFINITY` (deep water) is allowed.
fn check_depth(depth_m: f64) -> Result<()> {
    if depth_m > 0.0 {
        Ok(())
    } else {
        Err(parameter_error(
            "depth_m",
            depth_m,
            "a number > 0 (f64::INFINITY for deep water)",
        ))
    }
}

// ---------------------------------------------------------------------------------------
// Dispersion, phase and group velocity, energy flux
// ---------------------------------------------------------------------------------------

/// Wave number k (rad/m) of the finite-depth dispersion relation ω² = g k tanh(k h).
///
/// Solved for x = kh from x tanh x = ω²h/g by Newton's method started from Eckart's
/// approximation x₀ = y / √tanh y (y = ω²h/g, within 5 % everywhere); it converges to
/// machine precision in a few steps. Very shallow water (y < 1e−12) uses the series
/// x = √y (1 + y/6); `depth_m = f64::INFINITY` gives the deep-water k = ω²/g.
///
/// With g = 9.81 m/s² and h = 1.2 m the tank cases of MODEL.md §4 give
/// k(3.142) = 1.14432, k(2.618) = 0.88725, k(2.244) = 0.72920 rad/m. The table prints
/// 1.1445, 0.8876, 0.7294: its 4th decimals do not hold with g = 9.81 (relative
/// differences 1.6e−4, 3.9e−4, 2.7e−4), nor with 9.80665 (1.14461, 0.88745, 0.72936) or
/// with ω = 2π/T for T = 2, 2.4, 2.8 s; the study's values were presumably rounded or
/// solved loosely. The difference is immaterial for the model (< 0.04 % in k).
///
/// # Errors
/// [`WaveError::Parameter`] when `omega_rad_s` or `gravity_m_s2` is not finite and > 0, or
/// `depth_m` is not > 0 (NaN included).
pub fn wave_number(omega_rad_s: f64, depth_m: f64, gravity_m_s2: f64) -> Result<f64> {
    check_positive("omega_rad_s", omega_rad_s)?;
    check_depth(depth_m)?;
    check_positive("gravity_m_s2", gravity_m_s2)?;
    let k_deep = omega_rad_s * omega_rad_s / gravity_m_s2;
    if depth_m.is_infinite() {
        return Ok(k_deep);
    }
    let y = k_deep * depth_m;
    if y < 1e-12 {
        // x tanh x = x² (1 − x²/3 + …) = y  ⇒  x = √y (1 + y/6 + O(y²)).
        let x = omega_rad_s * (depth_m / gravity_m_s2).sqrt() * (1.0 + y / 6.0);
        return Ok(x / depth_m);
    }
    let mut x = y / y.tanh().sqrt();
    for _ in 0..100 {
        let t = x.tanh();
        let f = x * t - y;
        if f == 0.0 {
            return Ok(x / depth_m);
        }
        let df = t + x * (1.0 - t * t);
        let dx = f / df;
        x -= dx;
        if dx.abs() <= 4.0 * f64::EPSILON * x {
            return Ok(x / depth_m);
        }
    }
    Err(WaveError::NoConvergence {
        omega_rad_s,
        depth_m,
    })
}

/// Phase velocity c = ω / k (m/s).
///
/// # Errors
/// As [`wave_number`].
pub fn phase_velocity_m_s(omega_rad_s: f64, depth_m: f64, gravity_m_s2: f64) -> Result<f64> {
    Ok(omega_rad_s / wave_number(omega_rad_s, depth_m, gravity_m_s2)?)
}

/// 2x / sinh 2x written as s / sinh s (s = 2kh), without overflow for large s.
fn s_over_sinh(s: f64) -> f64 {
    if s > 40.0 {
        // s / sinh s = 2 s e^{−s} / (1 − e^{−2s}); the denominator is 1 to machine precision.
        2.0 * s * (-s).exp()
    } else if s > 0.0 {
        s / s.sinh()
    } else {
        1.0
    }
}

/// Group velocity from ω, k (already solved) and h.
fn group_velocity_from_k(omega_rad_s: f64, k_rad_m: f64, depth_m: f64) -> f64 {
    let n = if depth_m.is_infinite() {
        0.5
    } else {
        0.5 * (1.0 + s_over_sinh(2.0 * k_rad_m * depth_m))
    };
    n * omega_rad_s / k_rad_m
}

/// Group velocity c_g = (ω/2k)(1 + 2kh / sinh 2kh) (m/s). Large kh (and infinite depth)
/// give the deep-water limit ω/2k without overflow; small kh tends to √(gh).
///
/// # Errors
/// As [`wave_number`].
pub fn group_velocity_m_s(omega_rad_s: f64, depth_m: f64, gravity_m_s2: f64) -> Result<f64> {
    let k = wave_number(omega_rad_s, depth_m, gravity_m_s2)?;
    Ok(group_velocity_from_k(omega_rad_s, k, depth_m))
}

/// Mean energy flux (power) of a regular wave per metre of crest (W/m):
/// P_w = ρ g H²/8 · c_g (MODEL.md (3.20)–(3.22)).
///
/// # Errors
/// [`WaveError::Parameter`] when `height_m` is not finite and ≥ 0, `density_kg_m3` is not
/// finite and > 0, or as [`wave_number`].
pub fn regular_energy_flux_w_per_m(
    height_m: f64,
    omega_rad_s: f64,
    depth_m: f64,
    density_kg_m3: f64,
    gravity_m_s2: f64,
) -> Result<f64> {
    check_non_negative("height_m", height_m)?;
    check_positive("density_kg_m3", density_kg_m3)?;
    let c_g = group_velocity_m_s(omega_rad_s, depth_m, gravity_m_s2)?;
    Ok(density_kg_m3 * gravity_m_s2 * height_m * height_m / 8.0 * c_g)
}

// ---------------------------------------------------------------------------------------
// Deterministic random numbers
// ---------------------------------------------------------------------------------------

/// The generator of the random phases: SplitMix64 (Steele, Lea & Flood 2014) as
/// `rand_xoshiro` implements it (Vigna's reference `splitmix64.c`), 64-bit state and
/// integer-only, so the sequence for a seed is the same on every machine. It is seeded
/// with [`SeedableRng::seed_from_u64`], which takes the seed as the state itself.
fn phase_rng(seed: u64) -> SplitMix64 {
    SplitMix64::seed_from_u64(seed)
}

/// Uniform in [0, 1) from the 53 high bits of the generator's next output.
fn next_unit(rng: &mut SplitMix64) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Uniform in [0, 2π).
fn next_phase_rad(rng: &mut SplitMix64) -> f64 {
    let phase = next_unit(rng) * TAU;
    if phase < TAU {
        phase
    } else {
        0.0
    }
}

// ---------------------------------------------------------------------------------------
// Spectra
// ---------------------------------------------------------------------------------------

/// Frequency band and discretisation for a spectrum: `components` equal-width bins over
/// [`omega_min_rad_s`, `omega_max_rad_s`].
///
/// [`omega_min_rad_s`]: Band::omega_min_rad_s
/// [`omega_max_rad_s`]: Band::omega_max_rad_s
#[derive(Debug, Clone, Copy)]
pub struct Band {
    /// Lower edge of the band (rad/s), > 0.
    pub omega_min_rad_s: f64,
    /// Upper edge of the band (rad/s), > `omega_min_rad_s`.
    pub omega_max_rad_s: f64,
    /// Number of bins (= wave components), ≥ 1.
    pub components: usize,
}

impl Band {
    /// Checks the band: finite edges, 0 < min < max, at least one component.
    ///
    /// # Errors
    /// [`WaveError::Parameter`] naming `band.omega_min_rad_s`, `band.omega_max_rad_s` or
    /// `band.components`; [`WaveError::EmptyBand`] when max ≤ min.
    pub fn validate(&self) -> Result<()> {
        check_positive("band.omega_min_rad_s", self.omega_min_rad_s)?;
        check_positive("band.omega_max_rad_s", self.omega_max_rad_s)?;
        if self.omega_max_rad_s <= self.omega_min_rad_s {
            return Err(WaveError::EmptyBand {
                omega_min_rad_s: self.omega_min_rad_s,
                omega_max_rad_s: self.omega_max_rad_s,
            });
        }
        if self.components == 0 {
            return Err(parameter_error("band.components", 0.0, "at least 1"));
        }
        Ok(())
    }

    /// Bin width Δω = (max − min) / components (rad/s).
    pub fn omega_step_rad_s(&self) -> f64 {
        (self.omega_max_rad_s - self.omega_min_rad_s) / self.components as f64
    }

    /// Centre of bin `i` (0-based): min + (i + ½) Δω (rad/s).
    pub fn bin_centre_rad_s(&self, i: usize) -> f64 {
        self.omega_min_rad_s + (i as f64 + 0.5) * self.omega_step_rad_s()
    }

    /// Repeat period of a sea discretised on this band, T = 2π/Δω (s). After T every bin
    /// centre ω_min + (i + ½)Δω has advanced by the same phase 2π(ω_min/Δω + ½), so the
    /// wave groups (the envelope) repeat exactly and the record repeats up to that common
    /// phase shift; it is exactly T-periodic only when ω_min/Δω + ½ is an integer (2T-
    /// periodic when ω_min/Δω is an integer).
    pub fn repeat_period_s(&self) -> f64 {
        TAU / self.omega_step_rad_s()
    }
}

/// A wave spectrum S(ω) (m²·s), one-sided in angular frequency.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Spectrum {
    /// Fully developed sea of Pierson & Moskowitz (1964) given by the wind:
    /// S(ω) = A g² ω⁻⁵ exp(−B ω⁻⁴), A = 8.1·10⁻³, B = 0.74 (g/V)⁴, V the wind speed at
    /// 19.5 m above the sea (MODEL.md §6 writes V₁₉.₄; the formula is the same). Its peak is
    /// at ωp = (4B/5)^¼ = 0.8771 g/V (so "0.877 g/V" holds) and its
    /// Hs = 4√(A g²/4B) = 2√(A/β) V²/g = 0.2093 V²/g (0.192 m for V = 3 m/s).
    PiersonMoskowitzWind {
        /// Wind speed V at 19.5 m (m/s), > 0.
        wind_speed_m_s: f64,
    },
    /// Pierson–Moskowitz (Bretschneider) by Hs and Tp:
    /// S(ω) = (5/16) Hs² ωp⁴ ω⁻⁵ exp(−5/4 (ωp/ω)⁴), ωp = 2π/Tp; m0 = Hs²/16 exactly.
    PiersonMoskowitz {
        /// Significant height Hs = 4√m0 (m), > 0.
        significant_height_m: f64,
        /// Peak period Tp (s), > 0.
        peak_period_s: f64,
    },
    /// JONSWAP: S(ω) = N(γ) · S_PM(ω; Hs, Tp) · γ^r, r = exp(−(ω − ωp)² / (2σ²ωp²)),
    /// σ = 0.07 for ω ≤ ωp and 0.09 above.
    ///
    /// Normalisation: N(γ) = 1 / I(γ) with I(γ) = (16/Hs²) ∫ S_PM γ^r dω, computed by
    /// quadrature ([`jonswap_normalisation`]), so that 4√m0 = Hs exactly (to ~1e−10) for
    /// every γ ≥ 1; γ = 1 gives S_PM bit for bit. MHKiT's `jonswap_spectrum` (IEC TS
    /// 62600-2 Annex C.2) uses the same shape with the approximation C(γ) = 1 − 0.287 ln γ
    /// instead of N(γ), which makes its 4√m0 differ from Hs by up to about 1 % for
    /// 1 ≤ γ ≤ 7 (C(3.3) = 0.6573 against N(3.3) = 0.6558); the two spectra are otherwise
    /// identical (S_here · C(γ)/N(γ) = S_MHKiT).
    Jonswap {
        /// Significant height Hs = 4√m0 (m), > 0.
        significant_height_m: f64,
        /// Peak period Tp (s), > 0.
        peak_period_s: f64,
        /// Peak enhancement factor γ ≥ 1 (3.3 for the mean JONSWAP sea).
        gamma: f64,
    },
}

/// Pierson–Moskowitz by Hs and ωp, written with x = ωp/ω so that ω → 0 gives 0, not NaN.
fn pm_density(significant_height_m: f64, peak_omega_rad_s: f64, omega_rad_s: f64) -> f64 {
    let x = peak_omega_rad_s / omega_rad_s;
    let x4 = x * x * x * x;
    let exponent = 1.25 * x4;
    if exponent > 745.0 {
        return 0.0;
    }
    5.0 / 16.0 * significant_height_m * significant_height_m / peak_omega_rad_s
        * (x4 * x)
        * (-exponent).exp()
}

/// JONSWAP peak-shape exponent r(ω/ωp).
fn jonswap_r(ratio: f64) -> f64 {
    let sigma = if ratio <= 1.0 { 0.07 } else { 0.09 };
    let d = ratio - 1.0;
    (-(d * d) / (2.0 * sigma * sigma)).exp()
}

/// Composite Simpson rule of (5 s⁻⁵ exp(−5/4 s⁻⁴)) (γ^r(s) − 1) over [a, b].
fn jonswap_excess(gamma: f64, a: f64, b: f64, intervals: usize) -> f64 {
    let ln_gamma = gamma.ln();
    let f = |s: f64| {
        let x = 1.0 / s;
        let x4 = x * x * x * x;
        5.0 * x4 * x * (-1.25 * x4).exp() * (jonswap_r(s) * ln_gamma).exp_m1()
    };
    let h = (b - a) / intervals as f64;
    let mut sum = f(a) + f(b);
    for i in 1..intervals {
        let weight = if i % 2 == 1 { 4.0 } else { 2.0 };
        sum += weight * f(a + i as f64 * h);
    }
    sum * h / 3.0
}

/// JONSWAP normalisation N(γ) = 1 / I(γ), I(γ) = (16/Hs²) ∫₀^∞ S_PM(ω) γ^r(ω) dω: the
/// factor that makes 4√m0 = Hs. Dimensionless, a function of γ only (the shape scales with
/// ωp). I(γ) = 1 + ∫ 5 s⁻⁵ e^(−5/4 s⁻⁴) (γ^r − 1) ds with s = ω/ωp; the excess is confined
/// to |s − 1| < 10σ and is integrated by Simpson's rule on each side of the peak (where σ
/// jumps), to a relative accuracy of ~1e−10. N(1) = 1 exactly. Compare the IEC/MHKiT
/// approximation C(γ) = 1 − 0.287 ln γ: N(2) = 0.8028 (C = 0.8011), N(3.3) = 0.6558
/// (C = 0.6573), N(5) = 0.5381 (C = 0.5381), N(7) = 0.4494 (C = 0.4415), N(10) = 0.3644
/// (C = 0.3392). Returns NaN for γ < 1 or NaN. The last γ is cached per thread (the
/// value is the same either way).
pub fn jonswap_normalisation(gamma: f64) -> f64 {
    if gamma.is_nan() || gamma < 1.0 {
        return f64::NAN;
    }
    if gamma == 1.0 {
        return 1.0;
    }
    thread_local! {
        // Last γ and its N(γ): a spectrum is usually evaluated many times with one γ.
        static LAST: std::cell::Cell<(u64, f64)> = const { std::cell::Cell::new((0, f64::NAN)) };
    }
    let (bits, cached) = LAST.with(|last| last.get());
    if bits == gamma.to_bits() {
        return cached;
    }
    let n = jonswap_normalisation_uncached(gamma);
    LAST.with(|last| last.set((gamma.to_bits(), n)));
    n
}

/// [`jonswap_normalisation`] without the cache, for γ > 1.
fn jonswap_normalisation_uncached(gamma: f64) -> f64 {
    let below = jonswap_excess(gamma, 1.0 - 10.0 * 0.07, 1.0, 400);
    let above = jonswap_excess(gamma, 1.0, 1.0 + 10.0 * 0.09, 400);
    1.0 / (1.0 + below + above)
}

impl Spectrum {
    /// Spectral density S(ω) (m²·s) at `omega_rad_s`; `gravity_m_s2` is used by the wind form
    /// only. 0 for ω ≤ 0; NaN for NaN ω. Parameters are not checked here: call
    /// [`Spectrum::validate`] first (invalid parameters give meaningless values).
    pub fn density_m2_s(&self, omega_rad_s: f64, gravity_m_s2: f64) -> f64 {
        if omega_rad_s.is_nan() {
            return f64::NAN;
        }
        if omega_rad_s <= 0.0 {
            return 0.0;
        }
        match *self {
            Spectrum::PiersonMoskowitzWind { wind_speed_m_s } => {
                let g_over_v = gravity_m_s2 / wind_speed_m_s;
                let b = PM_BETA * g_over_v * g_over_v * g_over_v * g_over_v;
                let w2 = omega_rad_s * omega_rad_s;
                let exponent = b / (w2 * w2);
                if exponent > 745.0 {
                    return 0.0;
                }
                PM_ALPHA * gravity_m_s2 * gravity_m_s2 / (w2 * w2 * omega_rad_s) * (-exponent).exp()
            }
            Spectrum::PiersonMoskowitz {
                significant_height_m,
                peak_period_s,
            } => pm_density(significant_height_m, TAU / peak_period_s, omega_rad_s),
            Spectrum::Jonswap {
                significant_height_m,
                peak_period_s,
                gamma,
            } => {
                let peak_omega_rad_s = TAU / peak_period_s;
                let pm = pm_density(significant_height_m, peak_omega_rad_s, omega_rad_s);
                if gamma == 1.0 {
                    return pm;
                }
                let r = jonswap_r(omega_rad_s / peak_omega_rad_s);
                pm * gamma.powf(r) * jonswap_normalisation(gamma)
            }
        }
    }

    /// Angular frequency of the spectral peak ωp (rad/s): 2π/Tp, or (4B/5)^¼ = 0.8771 g/V
    /// for the wind form.
    pub fn peak_omega_rad_s(&self, gravity_m_s2: f64) -> f64 {
        match *self {
            Spectrum::PiersonMoskowitzWind { wind_speed_m_s } => {
                (0.8 * PM_BETA).powf(0.25) * gravity_m_s2 / wind_speed_m_s
            }
            Spectrum::PiersonMoskowitz { peak_period_s, .. }
            | Spectrum::Jonswap { peak_period_s, .. } => TAU / peak_period_s,
        }
    }

    /// Significant height 4√m0 of the whole spectrum (m): Hs as given, or for the wind form
    /// 2 √(A/β) V²/g = 0.2093 V²/g (m0 = A g² / 4B).
    pub fn significant_height_m(&self, gravity_m_s2: f64) -> f64 {
        match *self {
            Spectrum::PiersonMoskowitzWind { wind_speed_m_s } => {
                2.0 * (PM_ALPHA / PM_BETA).sqrt() * wind_speed_m_s * wind_speed_m_s / gravity_m_s2
            }
            Spectrum::PiersonMoskowitz {
                significant_height_m,
                ..
            }
            | Spectrum::Jonswap {
                significant_height_m,
                ..
            } => significant_height_m,
        }
    }

    /// Checks the parameters.
    ///
    /// # Errors
    /// [`WaveError::Parameter`] naming `wind_speed_m_s`, `significant_height_m` or
    /// `peak_period_s` when not finite and > 0, or `gamma` when not finite and ≥ 1.
    pub fn validate(&self) -> Result<()> {
        match *self {
            Spectrum::PiersonMoskowitzWind { wind_speed_m_s } => {
                check_positive("wind_speed_m_s", wind_speed_m_s)
            }
            Spectrum::PiersonMoskowitz {
                significant_height_m,
                peak_period_s,
            } => {
                check_positive("significant_height_m", significant_height_m)?;
                check_positive("peak_period_s", peak_period_s)
            }
            Spectrum::Jonswap {
                significant_height_m,
                peak_period_s,
                gamma,
            } => {
                check_positive("significant_height_m", significant_height_m)?;
                check_positive("peak_period_s", peak_period_s)?;
                if gamma.is_finite() && gamma >= 1.0 {
                    Ok(())
                } else {
                    Err(parameter_error("gamma", gamma, "a finite number >= 1"))
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Wave field
// ---------------------------------------------------------------------------------------

/// One linear wave component: η(x, t) = a cos(ωt − kx + φ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Component {
    /// Amplitude a (m), half the crest-to-trough height.
    pub amplitude_m: f64,
    /// Angular frequency ω (rad/s).
    pub omega_rad_s: f64,
    /// Wave number k (rad/m), from the dispersion relation at the field's depth.
    pub wave_number_rad_m: f64,
    /// Phase φ (rad) at x = 0, t = 0.
    pub phase_rad: f64,
}

/// A sea state as a sum of linear components travelling along +x, with an optional
/// start-up ramp applied to everything the field returns (elevation, kinematics).
#[derive(Debug, Clone, PartialEq)]
pub struct WaveField {
    /// The components.
    pub components: Vec<Component>,
    /// Water depth h (m); `f64::INFINITY` for deep water.
    pub depth_m: f64,
    /// Gravity (m/s²) used to compute the wave numbers.
    pub gravity_m_s2: f64,
    /// Duration of the half-cosine start-up ramp (s) from t = 0; 0 for none.
    pub ramp_s: f64,
}

/// z clamped to the water column [−h, 0]; min/max rather than clamp: no panic for a NaN
/// or negative depth set by hand (a NaN z stays NaN).
fn clamp_to_water(z_m: f64, depth_m: f64) -> f64 {
    if z_m.is_nan() {
        z_m
    } else {
        z_m.min(0.0).max(-depth_m)
    }
}

/// Vertical profiles (cosh k(z+h) / sinh kh, sinh k(z+h) / sinh kh), z clamped to [−h, 0];
/// written with exponentials for kh ≥ 20 (and infinite depth), where they are e^{kz}.
pub(crate) fn depth_profiles(k_rad_m: f64, z_m: f64, depth_m: f64) -> (f64, f64) {
    let z = clamp_to_water(z_m, depth_m);
    let kh = k_rad_m * depth_m;
    if kh < 20.0 {
        let s = kh.sinh();
        let kzh = k_rad_m * (z + depth_m);
        (kzh.cosh() / s, kzh.sinh() / s)
    } else {
        let e_up = (k_rad_m * z).exp();
        let e_down = (-k_rad_m * (z + 2.0 * depth_m)).exp();
        let d = 1.0 - (-2.0 * kh).exp();
        ((e_up + e_down) / d, (e_up - e_down) / d)
    }
}

/// The dynamic pressure profile of linear theory, cosh k(z+h) / cosh kh (e^{kz} in deep
/// water and for kh ≥ 20), z clamped to [−h, 0]: p_d = ρ g a · profile · cos θ.
pub fn pressure_profile(k_rad_m: f64, z_m: f64, depth_m: f64) -> f64 {
    let z = clamp_to_water(z_m, depth_m);
    let kh = k_rad_m * depth_m;
    if kh < 20.0 {
        (k_rad_m * (z + depth_m)).cosh() / kh.cosh()
    } else {
        let e_up = (k_rad_m * z).exp();
        let e_down = (-k_rad_m * (z + 2.0 * depth_m)).exp();
        (e_up + e_down) / (1.0 + (-2.0 * kh).exp())
    }
}

impl WaveField {
    /// Calm water: no components.
    pub fn still(depth_m: f64, gravity_m_s2: f64) -> Self {
        Self {
            components: Vec::new(),
            depth_m,
            gravity_m_s2,
            ramp_s: 0.0,
        }
    }

    /// A regular wave of height H: one component of amplitude H/2 and phase 0, so that
    /// η(0, t) = (H/2) cos ωt (times the ramp).
    ///
    /// # Errors
    /// [`WaveError::Parameter`] for `height_m` or `ramp_s` not finite and ≥ 0, and as
    /// [`wave_number`].
    pub fn regular(
        height_m: f64,
        omega_rad_s: f64,
        depth_m: f64,
        gravity_m_s2: f64,
        ramp_s: f64,
    ) -> Result<Self> {
        check_non_negative("height_m", height_m)?;
        check_non_negative("ramp_s", ramp_s)?;
        let k = wave_number(omega_rad_s, depth_m, gravity_m_s2)?;
        Ok(Self {
            components: vec![Component {
                amplitude_m: height_m / 2.0,
                omega_rad_s,
                wave_number_rad_m: k,
                phase_rad: 0.0,
            }],
            depth_m,
            gravity_m_s2,
            ramp_s,
        })
    }

    /// An irregular sea from a spectrum: one component at the centre of each of the
    /// `band.components` equal bins, amplitude √(2 S(ω) Δω), phase uniform in [0, 2π) from
    /// a SplitMix64 generator seeded with `seed` (one draw per component, in order of
    /// increasing frequency).
    ///
    /// The frequencies are the bin centres, without random offsets: the discretised sea has
    /// exactly the spectrum's energy per bin and its components are orthogonal over
    /// 2π/Δω, but the record repeats (up to a common phase shift) after
    /// [`Band::repeat_period_s`] = 2π/Δω: choose `band.components` so that this exceeds the
    /// simulated duration (e.g. 200 components over 1.5–4.0 rad/s repeat after 503 s).
    /// Energy outside the band is dropped: see [`Spectrum::significant_height_m`] against
    /// [`WaveField::significant_height_m`].
    ///
    /// # Errors
    /// Those of [`Spectrum::validate`], [`Band::validate`], [`wave_number`], and
    /// [`WaveError::Parameter`] for `ramp_s`.
    pub fn from_spectrum(
        spectrum: &Spectrum,
        band: Band,
        depth_m: f64,
        gravity_m_s2: f64,
        ramp_s: f64,
        seed: u64,
    ) -> Result<Self> {
        spectrum.validate()?;
        band.validate()?;
        check_depth(depth_m)?;
        check_positive("gravity_m_s2", gravity_m_s2)?;
        check_non_negative("ramp_s", ramp_s)?;
        let d_omega = band.omega_step_rad_s();
        let mut rng = phase_rng(seed);
        let mut components = Vec::with_capacity(band.components);
        for i in 0..band.components {
            let omega = band.bin_centre_rad_s(i);
            let s = spectrum.density_m2_s(omega, gravity_m_s2);
            components.push(Component {
                amplitude_m: (2.0 * s * d_omega).sqrt(),
                omega_rad_s: omega,
                wave_number_rad_m: wave_number(omega, depth_m, gravity_m_s2)?,
                phase_rad: next_phase_rad(&mut rng),
            });
        }
        Ok(Self {
            components,
            depth_m,
            gravity_m_s2,
            ramp_s,
        })
    }

    /// Decomposes a record of elevation measured at x = 0 into linear components by a
    /// discrete Fourier transform (`rustfft`, any length in O(N log N)).
    ///
    /// With N samples of step Δt (the record's mean step), component m = 1 … ⌊N/2⌋ has
    /// ω_m = 2π m / (N Δt), amplitude 2|X_m|/N (|X_m|/N for the Nyquist term of an even N)
    /// and a phase referred to t = 0 (not to the first sample), so the field reproduces
    /// the record, less its mean, at the sample times (to rounding); between samples it is
    /// the trigonometric interpolant, periodic with the record length N Δt. The mean (the
    /// gauge's offset) is dropped; components of zero amplitude are kept. The ramp, if any,
    /// starts at t = 0.
    ///
    /// # Errors
    /// [`WaveError::LengthMismatch`], [`WaveError::TooShort`] (fewer than 2 samples),
    /// [`WaveError::Parameter`] naming `times_s[i]` or `elevation_m[i]` for a non-finite
    /// value, [`WaveError::NotIncreasing`] and [`WaveError::NonUniform`] (a sample further
    /// than [`TIME_STEP_TOLERANCE`] of a step from the uniform grid), each naming the
    /// sample; and as [`wave_number`].
    pub fn from_measured(
        times_s: &[f64],
        elevation_m: &[f64],
        depth_m: f64,
        gravity_m_s2: f64,
        ramp_s: f64,
    ) -> Result<Self> {
        check_depth(depth_m)?;
        check_positive("gravity_m_s2", gravity_m_s2)?;
        check_non_negative("ramp_s", ramp_s)?;
        if times_s.len() != elevation_m.len() {
            return Err(WaveError::LengthMismatch {
                times: times_s.len(),
                elevations: elevation_m.len(),
            });
        }
        let n = times_s.len();
        if n < 2 {
            return Err(WaveError::TooShort { samples: n });
        }
        for (i, (&t, &eta)) in times_s.iter().zip(elevation_m).enumerate() {
            if !t.is_finite() {
                return Err(parameter_error(
                    &format!("times_s[{i}]"),
                    t,
                    "a finite time",
                ));
            }
            if !eta.is_finite() {
                return Err(parameter_error(
                    &format!("elevation_m[{i}]"),
                    eta,
                    "a finite elevation",
                ));
            }
            if i > 0 && t <= times_s[i - 1] {
                return Err(WaveError::NotIncreasing {
                    index: i,
                    time_s: t,
                    previous_s: times_s[i - 1],
                });
            }
        }
        let t0 = times_s[0];
        let dt = (times_s[n - 1] - t0) / (n - 1) as f64;
        for (i, &t) in times_s.iter().enumerate() {
            let expected_s = t0 + i as f64 * dt;
            if (t - expected_s).abs() > TIME_STEP_TOLERANCE * dt {
                return Err(WaveError::NonUniform {
                    index: i,
                    time_s: t,
                    expected_s,
                    step_s: dt,
                });
            }
        }

        let mean = elevation_m.iter().sum::<f64>() / n as f64;
        let detrended: Vec<f64> = elevation_m.iter().map(|&eta| eta - mean).collect();
        let spectrum = dft(&detrended);
        let d_omega = TAU / (n as f64 * dt);
        let mut components = Vec::with_capacity(n / 2);
        for (m, x) in spectrum.iter().enumerate().take(n / 2 + 1).skip(1) {
            let scale = if 2 * m == n { 1.0 } else { 2.0 };
            let omega = m as f64 * d_omega;
            components.push(Component {
                amplitude_m: scale * x.norm() / n as f64,
                omega_rad_s: omega,
                wave_number_rad_m: wave_number(omega, depth_m, gravity_m_s2)?,
                phase_rad: (x.arg() - omega * t0).rem_euclid(TAU),
            });
        }
        Ok(Self {
            components,
            depth_m,
            gravity_m_s2,
            ramp_s,
        })
    }

    /// Start-up ramp factor: ½(1 − cos(π t / ramp_s)) for 0 < t < ramp_s, 0 before, 1
    /// after; always 1 when `ramp_s` ≤ 0.
    pub fn ramp(&self, t_s: f64) -> f64 {
        if self.ramp_s <= 0.0 || t_s >= self.ramp_s {
            1.0
        } else if t_s <= 0.0 {
            0.0
        } else {
            0.5 * (1.0 - (PI * t_s / self.ramp_s).cos())
        }
    }

    /// Time derivative of [`WaveField::ramp`] (1/s).
    fn ramp_rate_per_s(&self, t_s: f64) -> f64 {
        if self.ramp_s > 0.0 && t_s > 0.0 && t_s < self.ramp_s {
            0.5 * PI / self.ramp_s * (PI * t_s / self.ramp_s).sin()
        } else {
            0.0
        }
    }

    /// Free-surface elevation η(x, t) (m), ramp included.
    pub fn elevation_m(&self, x_m: f64, t_s: f64) -> f64 {
        let eta: f64 = self
            .components
            .iter()
            .map(|c| {
                c.amplitude_m
                    * (c.omega_rad_s * t_s - c.wave_number_rad_m * x_m + c.phase_rad).cos()
            })
            .sum();
        self.ramp(t_s) * eta
    }

    /// Steady (un-ramped) velocity and its time derivative at (x, z, t):
    /// ((u, w), (∂u/∂t, ∂w/∂t)).
    fn kinematics(&self, x_m: f64, z_m: f64, t_s: f64) -> ((f64, f64), (f64, f64)) {
        let (mut u, mut w, mut du, mut dw) = (0.0, 0.0, 0.0, 0.0);
        for c in &self.components {
            let theta = c.omega_rad_s * t_s - c.wave_number_rad_m * x_m + c.phase_rad;
            let (sin, cos) = theta.sin_cos();
            let (ch, sh) = depth_profiles(c.wave_number_rad_m, z_m, self.depth_m);
            let a_omega = c.amplitude_m * c.omega_rad_s;
            u += a_omega * ch * cos;
            w -= a_omega * sh * sin;
            du -= a_omega * c.omega_rad_s * ch * sin;
            dw -= a_omega * c.omega_rad_s * sh * cos;
        }
        ((u, w), (du, dw))
    }

    /// Horizontal and vertical water-particle velocity (u, w) (m/s) of linear theory in
    /// finite depth at (x, z), ramp included:
    /// u = Σ aω cosh k(z+h)/sinh kh · cos θ, w = −Σ aω sinh k(z+h)/sinh kh · sin θ,
    /// θ = ωt − kx + φ (e^{kz} profiles in deep water). Linear theory holds for
    /// −h ≤ z ≤ 0: z above the still-water level is evaluated at z = 0 (constant
    /// extrapolation into the crest), z below the bed at z = −h.
    pub fn particle_velocity_m_s(&self, x_m: f64, z_m: f64, t_s: f64) -> (f64, f64) {
        let ((u, w), _) = self.kinematics(x_m, z_m, t_s);
        let r = self.ramp(t_s);
        (r * u, r * w)
    }

    /// Local water-particle acceleration (∂u/∂t, ∂w/∂t) (m/s²) at (x, z): the exact time
    /// derivative of [`WaveField::particle_velocity_m_s`], so during the ramp it includes
    /// the ramp's rate (linear theory: no convective term). Same clamping of z.
    pub fn particle_acceleration_m_s2(&self, x_m: f64, z_m: f64, t_s: f64) -> (f64, f64) {
        let ((u, w), (du, dw)) = self.kinematics(x_m, z_m, t_s);
        let r = self.ramp(t_s);
        let dr = self.ramp_rate_per_s(t_s);
        (dr * u + r * du, dr * w + r * dw)
    }

    /// Mean energy flux per metre of crest (W/m), Σ ρ g a²/2 · c_g(ω), with c_g from each
    /// component's ω and k at the field's depth (after the ramp).
    pub fn energy_flux_w_per_m(&self, density_kg_m3: f64) -> f64 {
        self.components
            .iter()
            .map(|c| {
                density_kg_m3 * self.gravity_m_s2 * c.amplitude_m * c.amplitude_m / 2.0
                    * group_velocity_from_k(c.omega_rad_s, c.wave_number_rad_m, self.depth_m)
            })
            // From +0 (an empty `sum` of floats is −0: still water has no flux, not −0).
            .fold(0.0, |acc, p| acc + p)
    }

    /// Significant height of the components, 4 √(Σ a²/2) (m) (after the ramp).
    pub fn significant_height_m(&self) -> f64 {
        let m0: f64 = self
            .components
            .iter()
            .map(|c| c.amplitude_m * c.amplitude_m / 2.0)
            .sum();
        4.0 * m0.sqrt()
    }
}

// ---------------------------------------------------------------------------------------
// A change of the wave during a run
// ---------------------------------------------------------------------------------------

/// A change of the incident wave while a run goes (a new height or period from a wave
/// maker): the new field, its phases turned so that each component continues the one it
/// replaces at the instant of the change (φ' = φ + (ω − ω')·t₀, so θ'(t₀) = θ(t₀)), faded
/// in over one period of the new wave.
///
/// Over the fade, from `at_s` to `at_s + fade_s`, everything the wave gives (elevation,
/// kinematics, the excitation, which is linear in the wave) is (1 − w)·old + w·new with
/// w = ½(1 − cos(π(t − t₀)/fade_s)): a wave maker's new setting reaches the buoy within a
/// period, not at once. The elevation and its rate are continuous at t₀ (w and ẇ are 0
/// there) and at the fade's end; with the phases continued, the two fields are in phase at
/// t₀, so the fade does not pass through a beat's node. The new field's start-up ramp
/// (`ramp_s`) is the old one's.
#[derive(Debug, Clone, PartialEq)]
pub struct WaveChange {
    /// The field from the change on, its phases continued.
    pub field: WaveField,
    /// When the change begins, s.
    pub at_s: f64,
    /// How long the new field takes to fade in (one period of its strongest component),
    /// s.
    pub fade_s: f64,
}

impl WaveChange {
    /// The change at `at_s` from `previous` (the field in force, its phases as they are)
    /// to `next` (the field as a scenario describes it from t = 0). Components are
    /// continued in order (the same count: a height or period change keeps them); a
    /// component of the same frequency keeps its phase.
    ///
    /// # Errors
    /// [`WaveError::Parameter`] when the two fields have different numbers of components
    /// or depths, or `at_s` is not finite and ≥ 0.
    pub fn new(previous: &WaveField, mut next: WaveField, at_s: f64) -> Result<Self> {
        check_non_negative("at_s", at_s)?;
        if previous.components.len() != next.components.len() {
            return Err(parameter_error(
                "components",
                next.components.len() as f64,
                "the number of components of the wave in force (a change keeps them)",
            ));
        }
        if previous.depth_m != next.depth_m {
            return Err(parameter_error(
                "depth_m",
                next.depth_m,
                "the depth of the wave in force",
            ));
        }
        for (c, p) in next.components.iter_mut().zip(&previous.components) {
            if c.omega_rad_s == p.omega_rad_s {
                c.phase_rad = p.phase_rad;
            } else {
                c.phase_rad =
                    (p.phase_rad + (p.omega_rad_s - c.omega_rad_s) * at_s).rem_euclid(TAU);
            }
        }
        next.ramp_s = previous.ramp_s;
        let fade_s = next
            .components
            .iter()
            .max_by(|a, b| a.amplitude_m.total_cmp(&b.amplitude_m))
            .filter(|c| c.omega_rad_s > 0.0)
            .map_or(0.0, |c| TAU / c.omega_rad_s);
        Ok(Self {
            field: next,
            at_s,
            fade_s,
        })
    }

    /// The new field's weight at `t_s`: 0 until the change, ½(1 − cos(π(t − t₀)/fade))
    /// over the fade, 1 after.
    pub fn weight(&self, t_s: f64) -> f64 {
        if t_s <= self.at_s {
            0.0
        } else if self.fade_s <= 0.0 || t_s >= self.at_s + self.fade_s {
            1.0
        } else {
            0.5 * (1.0 - (PI * (t_s - self.at_s) / self.fade_s).cos())
        }
    }

    /// When the fade is over, s.
    pub fn end_s(&self) -> f64 {
        self.at_s + self.fade_s
    }
}

/// The wave of a run whose wave may change: the field the run started with and the
/// changes since, in order (each one's fade over before the next begins, or cut short by
/// it: a change that comes during a fade starts from the field being faded in).
#[derive(Debug, Clone, PartialEq)]
pub struct WaveHistory {
    /// The field before the last change (the one fading out during its fade).
    previous: WaveField,
    /// The last change (`None`: the field the run started with, in `previous`).
    last: Option<WaveChange>,
}

impl WaveHistory {
    /// A run's wave, `field` from t = 0.
    pub fn new(field: WaveField) -> Self {
        Self {
            previous: field,
            last: None,
        }
    }

    /// The field in force (the newest).
    pub fn current(&self) -> &WaveField {
        self.last.as_ref().map_or(&self.previous, |c| &c.field)
    }

    /// The field fading out and the change fading in, while a fade goes at `t_s`.
    pub fn fading(&self, t_s: f64) -> Option<(&WaveField, &WaveChange)> {
        self.last
            .as_ref()
            .filter(|c| t_s < c.end_s())
            .map(|c| (&self.previous, c))
    }

    /// The change to `next` (the field as a scenario describes it) at `at_s`, from the
    /// field in force ([`WaveChange::new`]), taken in.
    ///
    /// # Errors
    /// As [`WaveChange::new`].
    pub fn change(&mut self, next: WaveField, at_s: f64) -> Result<WaveChange> {
        let change = WaveChange::new(self.current(), next, at_s)?;
        self.push(change.clone());
        Ok(change)
    }

    /// Takes in a change made elsewhere (the same as [`WaveHistory::change`] made).
    pub fn push(&mut self, change: WaveChange) {
        if let Some(old) = self.last.take() {
            self.previous = old.field;
        }
        self.last = Some(change);
    }

    /// Free-surface elevation at (x, t), the fade included.
    pub fn elevation_m(&self, x_m: f64, t_s: f64) -> f64 {
        match self.fading(t_s) {
            Some((old, c)) => {
                let w = c.weight(t_s);
                (1.0 - w) * old.elevation_m(x_m, t_s) + w * c.field.elevation_m(x_m, t_s)
            }
            None => self.current().elevation_m(x_m, t_s),
        }
    }

    /// Mean energy flux per metre of crest at `t_s` (W/m): the field in force's, and over
    /// a fade the faded wave's, per pair of components ρ g |A|²/2 · c_g with A = (1 − w)·a
    /// e^{iθ} + w·a' e^{iθ'} (the pair as one slowly modulated wave: its phases, continued
    /// at the change, drift apart by (ω' − ω)(t − t₀), a fraction of a turn over the fade)
    /// and c_g = (1 − w)·c_g + w·c_g'. For one frequency (an amplitude change) it is the
    /// flux of amplitude (1 − w)·a + w·a', exactly.
    pub fn energy_flux_w_per_m(&self, density_kg_m3: f64, t_s: f64) -> f64 {
        let Some((old, c)) = self.fading(t_s) else {
            return self.current().energy_flux_w_per_m(density_kg_m3);
        };
        let w = c.weight(t_s);
        let g = c.field.gravity_m_s2;
        let h = c.field.depth_m;
        let c_g =
            |comp: &Component| group_velocity_from_k(comp.omega_rad_s, comp.wave_number_rad_m, h);
        old.components
            .iter()
            .zip(&c.field.components)
            .map(|(o, n)| {
                let (a0, a1) = ((1.0 - w) * o.amplitude_m, w * n.amplitude_m);
                let (cg, amplitude2) = if o.omega_rad_s == n.omega_rad_s {
                    (c_g(n), (a0 + a1) * (a0 + a1))
                } else {
                    let drift = (n.omega_rad_s - o.omega_rad_s) * t_s + n.phase_rad - o.phase_rad;
                    (
                        (1.0 - w) * c_g(o) + w * c_g(n),
                        a0 * a0 + a1 * a1 + 2.0 * a0 * a1 * drift.cos(),
                    )
                };
                density_kg_m3 * g * amplitude2 / 2.0 * cg
            })
            .fold(0.0, |acc, p| acc + p)
    }
}

// ---------------------------------------------------------------------------------------
// Discrete Fourier transform
// ---------------------------------------------------------------------------------------

/// Forward DFT of a real sequence of any length, X_m = Σ x_n e^{−2πi mn/N} (no scaling),
/// by `rustfft`'s scalar planner (mixed radix, Rader or Bluestein as the length needs:
/// O(N log N) for every N).
fn dft(x: &[f64]) -> Vec<Complex<f64>> {
    let mut a: Vec<Complex<f64>> = x.iter().map(|&v| Complex::new(v, 0.0)).collect();
    if a.len() > 1 {
        FftPlannerScalar::<f64>::new()
            .plan_fft_forward(a.len())
            .process(&mut a);
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive_dft(x: &[f64]) -> Vec<Complex<f64>> {
        let n = x.len();
        (0..n)
            .map(|m| {
                x.iter()
                    .enumerate()
                    .map(|(j, &v)| {
                        let (s, c) = (-TAU * ((m * j) % n) as f64 / n as f64).sin_cos();
                        Complex::new(c, s) * v
                    })
                    .sum()
            })
            .collect()
    }

    #[test]
    fn fft_matches_naive_dft_for_several_lengths() {
        for n in [1usize, 2, 3, 5, 8, 12, 64, 100, 127, 256, 1000] {
            let mut rng = phase_rng(n as u64);
            let x: Vec<f64> = (0..n).map(|_| next_unit(&mut rng) - 0.5).collect();
            let fast = dft(&x);
            let slow = naive_dft(&x);
            for (f, s) in fast.iter().zip(&slow) {
                assert!((f - s).norm() < 1e-11, "n = {n}: {f} vs {s}");
            }
        }
    }

    #[test]
    fn splitmix64_reference_values() {
        // First outputs for seed 1234567 of the reference implementation (Vigna's splitmix64.c).
        let mut rng = phase_rng(1_234_567);
        assert_eq!(rng.next_u64(), 6_457_827_717_110_365_317);
        assert_eq!(rng.next_u64(), 3_203_168_211_198_807_973);
    }

    #[test]
    fn jonswap_normalisation_converges() {
        for gamma in [1.5, 3.3, 7.0, 20.0] {
            let fine = 1.0
                / (1.0
                    + jonswap_excess(gamma, 0.1, 1.0, 4000)
                    + jonswap_excess(gamma, 1.0, 3.0, 4000));
            let n = jonswap_normalisation(gamma);
            assert!(
                ((n - fine) / fine).abs() < 1e-10,
                "γ = {gamma}: {n} vs {fine}"
            );
        }
    }
}
