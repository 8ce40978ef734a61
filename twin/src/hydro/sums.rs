//! The wave's sums at the buoy, made once per instant of the integration's grid.
//!
//! Every force evaluation needs the excitation Σᵢ Re(Xᵢ·aᵢ·e^{iθᵢ}) and, for the relative
//! velocity drag, the water's velocity at the buoy's mid-draft, Σᵢ aᵢωᵢ·P(kᵢ, z)·(cos θᵢ,
//! −sin θᵢ) with θᵢ = ωᵢt + φᵢ and P the depth profiles, over every component of the sea
//! (200 in the study's irregular runs). Three things make them cheap, each exact to
//! rounding:
//!
//! - **Phases by rotation.** The fixed-step integrator evaluates the forces on a grid of
//!   half steps δ (the RK4 stages at t, t + h/2, t + h). On that grid θᵢ advances by ωᵢδ
//!   each time, so (sin θ, cos θ) at grid point m is the one at m − 1 turned by the
//!   constant rotation (sin ωᵢδ, cos ωᵢδ): four products per component instead of a sine
//!   and a cosine. Every [`ANCHOR_EVERY`] grid points the phases are taken afresh, so a
//!   grid point's phases are a function of its index alone (the same bits whichever
//!   points were asked before), within a few ulps of the direct sine and cosine.
//! - **The depth profile as a Taylor series.** P(k, z) for z near the rest mid-draft z₀
//!   is Σₙ kⁿ·P⁽ⁿ⁾(k, z₀)·(z − z₀)ⁿ/n!, where P⁽ⁿ⁾ alternates between the cosh and sinh
//!   profiles (in finite and infinite depth alike). The moments Uₙ(t) = Σᵢ aᵢωᵢkᵢⁿ·P⁽ⁿ⁾·cos θᵢ
//!   depend on time only: made once per instant, to the order the displacement needs
//!   (the remainder below 1e-12 of the velocity's scale), they give the velocity at any
//!   draft by Horner's rule, without an exponential per component.
//!   The moments are made eight orders at a time, each block in one pass over the
//!   components (independent sums, so the pass is bound by throughput, not by the
//!   latency of one running sum).
//! - **Once per instant.** The two stages at t + h/2, and a step's end and the next
//!   step's start, share one instant's sums; the sample's wave elevation at the buoy
//!   (Σᵢ aᵢ·cos θᵢ) takes the same instant's phases.
//! - **Half steps interpolated** (the lumped model's RK4, [`WaveSums::with_half_steps`]):
//!   only the step ends' sums are made, their phases turned by 2ωᵢδ, and a half step's
//!   are the cubic through the four step ends around it, fourth order like the steps
//!   (not exact: within 0.375·(ωδ)⁴ of each component).
//!
//! Instants off the grid (inside a step, where an event is located) take their phases
//! from the nearest grid point (with half steps, the nearest step end) when it is at
//! hand, turned by the short angle ωᵢτ (|τ| ≤ δ/2, or δ; sin and cos of it from a few
//! terms of their series, to 1e-17), else directly.

use std::cell::RefCell;

use super::force::BuoyHydro;
use crate::waves::WaveField;

/// Grid points between fresh phases: the rotation's rounding grows by about an ulp per
/// point, so the phases stay within ~64 ulp of the direct ones.
pub const ANCHOR_EVERY: i64 = 64;

/// Highest order of the depth profile's series (a displacement that would need more
/// takes the profiles directly).
const MAX_ORDER: usize = 47;

const _: () = assert!(
    (MAX_ORDER + 1).is_multiple_of(BLOCK),
    "whole blocks of orders"
);

/// The fewest components the depth series is used for (see [`WaveSums::new`]).
const SERIES_MIN_COMPONENTS: usize = 8;

/// The remainder of the depth series allowed, relative to the velocity's scale: 1e-12
/// (about 1e-13 m/s in the study's seas), so that the first block of orders reaches a
/// mid-draft about 6 cm from its rest.
const SERIES_TOLERANCE: f64 = 1e-12;

/// The constant tables of a wave field's sums at the buoy, for a grid of `grid_s`.
#[derive(Debug, Clone)]
pub struct WaveSums {
    /// The instants' spacing δ (half the model's step).
    grid_s: f64,
    omega_rad_s: Vec<f64>,
    phase_rad: Vec<f64>,
    /// (sin ωδ, cos ωδ) per component.
    rotation: Vec<(f64, f64)>,
    /// Whether the half steps' instants (odd grid points) are interpolated from the
    /// step ends' ([`WaveSums::with_half_steps`]).
    half_steps: bool,
    /// (sin 2ωδ, cos 2ωδ) per component: the step ends' rotation, with `half_steps`.
    rotation2: Vec<(f64, f64)>,
    /// The excitation's coefficients per component: surge (Re, Im), heave (Re, Im) of
    /// X·a, F = Re·cos θ − Im·sin θ.
    excitation: [Vec<f64>; 4],
    /// The depth series, when the drag takes the water's velocity: the coefficients of
    /// the moments per order, up to [`MAX_ORDER`].
    depth: Option<DepthSeries>,
    /// sinh kh per component (0 for kh ≥ 20, where the deep-water form is used).
    sinh_kh: Vec<f64>,
    /// The amplitude per component (the elevation at x = 0 is Σ a·cos θ).
    amplitude_m: Vec<f64>,
    /// The terms of the sine's and cosine's series that turn a phase by ωτ within 1e-17
    /// for |τ| up to the spacing and every ω (`None` when the spacing turns a phase by
    /// more than [`SHORT_TURN_MAX_RAD`]: the phases are then taken directly).
    short_turn_terms: Option<usize>,
}

/// The largest angle turned by a series ([`WaveSums::short_turn_terms`]).
const SHORT_TURN_MAX_RAD: f64 = 0.5;

/// The most terms of the short turn's series after the first.
const SHORT_TURN_MAX_TERMS: usize = 12;

/// (−1)ᵏ/(2k+1)! and (−1)ᵏ/(2k)!, k = 0..=[`SHORT_TURN_MAX_TERMS`].
const SIN_SERIES: [f64; SHORT_TURN_MAX_TERMS + 1] = series_coefficients(1);
const COS_SERIES: [f64; SHORT_TURN_MAX_TERMS + 1] = series_coefficients(0);

const fn series_coefficients(odd: u64) -> [f64; SHORT_TURN_MAX_TERMS + 1] {
    let mut c = [0.0; SHORT_TURN_MAX_TERMS + 1];
    let mut k = 0;
    while k <= SHORT_TURN_MAX_TERMS {
        // (2k + odd)! as a float (exact up to 22!, within an ulp beyond).
        let mut factorial = 1.0;
        let mut j = 2;
        while j <= 2 * k as u64 + odd {
            factorial *= j as f64;
            j += 1;
        }
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        c[k] = sign / factorial;
        k += 1;
    }
    c
}

#[derive(Debug, Clone)]
struct DepthSeries {
    /// z₀, the rest mid-draft the series is about.
    z0_m: f64,
    /// The largest wave number (the series' ratio is k_max·|z − z₀|).
    k_max_rad_m: f64,
    /// aᵢωᵢkᵢⁿ·(cosh or sinh profile at z₀) for u (cos θ), in blocks of [`BLOCK`] orders:
    /// order n = b·BLOCK + j of component i at ((b·N + i)·BLOCK + j), so one block's pass
    /// over the components reads its coefficients in order.
    u: Vec<f64>,
    /// The same for w (−sin θ), the profiles swapped.
    w: Vec<f64>,
}

/// The orders of one component in [`DepthSeries`]'s tables.
const ORDERS: usize = MAX_ORDER + 1;

/// The moments made together (one pass over the components per block).
const BLOCK: usize = 8;

impl WaveSums {
    /// The instants' spacing δ (half the model's step).
    pub fn grid_s(&self) -> f64 {
        self.grid_s
    }

    /// The tables of `hydro`'s wave and excitation for instants `grid_s` apart.
    pub fn new(hydro: &BuoyHydro, grid_s: f64) -> Self {
        Self::make(hydro, grid_s, false)
    }

    /// The same for a fixed-step RK4 integrator's grid of half steps δ = `grid_s`, whose
    /// instants at the half steps (the odd grid points, its second and third stages) are
    /// interpolated from the four step ends around them, and made only at those:
    /// F(t + δ) = (9·(F(t) + F(t + 2δ)) − F(t − 2δ) − F(t + 4δ))/16 for every sum (the
    /// excitation, the elevation, the depth moments: each linear in the phases). For a
    /// component of frequency ω it is exact but for a factor 1 − 0.375·(ωδ)⁴ (3.8e-9 at
    /// 4 rad/s and a 5 ms step, 9.6e-7 at 20 ms): fourth order, as the steps. For a sea of
    /// [`SERIES_MIN_COMPONENTS`] components or more (where the sums are the cost); fewer
    /// take every instant's sums.
    pub fn with_half_steps(hydro: &BuoyHydro, grid_s: f64) -> Self {
        let many = hydro.wave().components.len() >= SERIES_MIN_COMPONENTS;
        Self::make(hydro, grid_s, many && grid_s > 0.0)
    }

    fn make(hydro: &BuoyHydro, grid_s: f64, half_steps: bool) -> Self {
        let wave = hydro.wave();
        let n = wave.components.len();
        let mut excitation: [Vec<f64>; 4] = std::array::from_fn(|_| vec![0.0; n]);
        for (i, x) in hydro.excitation_per_component() {
            excitation[0][i] += x[0].re;
            excitation[1][i] += x[0].im;
            excitation[2][i] += x[1].re;
            excitation[3][i] += x[1].im;
        }
        // The series pays for itself from a few components on: for fewer, the profiles'
        // exponentials per evaluation cost less than its moments per instant.
        let depth = if n >= SERIES_MIN_COMPONENTS {
            hydro
                .drag_water_depth_m()
                .and_then(|(z0, z_low)| DepthSeries::new(wave, z0, z_low))
        } else {
            None
        };
        // Instants off the grid are turned from the nearest step end with half steps
        // (up to a spacing away), else from the nearest grid point (half a spacing).
        let turn_reach_s = if half_steps { 2.0 * grid_s } else { grid_s };
        Self {
            grid_s,
            half_steps,
            rotation2: if half_steps {
                wave.components
                    .iter()
                    .map(|c| (c.omega_rad_s * 2.0 * grid_s).sin_cos())
                    .collect()
            } else {
                Vec::new()
            },
            omega_rad_s: wave.components.iter().map(|c| c.omega_rad_s).collect(),
            phase_rad: wave.components.iter().map(|c| c.phase_rad).collect(),
            rotation: wave
                .components
                .iter()
                .map(|c| (c.omega_rad_s * grid_s).sin_cos())
                .collect(),
            excitation,
            depth,
            sinh_kh: wave
                .components
                .iter()
                .map(|c| {
                    let kh = c.wave_number_rad_m * wave.depth_m;
                    if kh < 20.0 {
                        kh.sinh()
                    } else {
                        0.0
                    }
                })
                .collect(),
            amplitude_m: wave.components.iter().map(|c| c.amplitude_m).collect(),
            short_turn_terms: short_turn_terms(
                wave.components
                    .iter()
                    .map(|c| c.omega_rad_s.abs())
                    .fold(0.0, f64::max)
                    * turn_reach_s,
            ),
        }
    }

    /// The grid point nearest `t_s` (off the grid) and the time from it, when there is a
    /// grid.
    fn near_grid_index(&self, t_s: f64) -> Option<(i64, f64)> {
        if self.grid_s.is_nan() || self.grid_s <= 0.0 || !t_s.is_finite() {
            return None;
        }
        let x = t_s / self.grid_s;
        if !(0.0..1e15).contains(&x) {
            return None;
        }
        // Rounded by truncation of x + ½ (x ≥ 0): one instruction, where `round` is a
        // library call on the baseline x86-64.
        let m = (x + 0.5) as i64;
        Some((m, t_s - m as f64 * self.grid_s))
    }

    /// The grid index of `t_s` when it is a grid point (within 1e-9 of the spacing).
    fn grid_index(&self, t_s: f64) -> Option<i64> {
        let (m, tau_s) = self.near_grid_index(t_s)?;
        (tau_s.abs() <= 1e-9 * self.grid_s).then_some(m)
    }
}

/// The terms of sin x's and cos x's series (Horner, [`Instant::turned`]) that keep the
/// remainder below 1e-17 for |x| ≤ `x_max_rad`; `None` beyond [`SHORT_TURN_MAX_RAD`].
fn short_turn_terms(x_max_rad: f64) -> Option<usize> {
    if !(x_max_rad.is_finite() && x_max_rad <= SHORT_TURN_MAX_RAD) {
        return None;
    }
    // With k terms the last one kept is x^(2k+1)/(2k+1)! (the sine's; the cosine's,
    // x^(2k)/(2k)!, and the terms left out are smaller still for |x| < 1).
    let mut term = x_max_rad;
    for k in 1..=SHORT_TURN_MAX_TERMS {
        term *= x_max_rad * x_max_rad / ((2 * k) * (2 * k + 1)) as f64;
        if term <= 1e-17 {
            return Some(k);
        }
    }
    None
}

impl DepthSeries {
    /// The series about mid-draft `z0_m` for mid-drafts down to `z_low_m`; `None` when
    /// the water column would clamp them (the profiles are then not entire in z).
    fn new(wave: &WaveField, z0_m: f64, z_low_m: f64) -> Option<Self> {
        if z_low_m <= -wave.depth_m || z0_m > 0.0 || z_low_m.is_nan() || z0_m.is_nan() {
            return None;
        }
        let k_max_rad_m = wave
            .components
            .iter()
            .map(|c| c.wave_number_rad_m)
            .fold(0.0, f64::max);
        let n = wave.components.len();
        let mut u = vec![0.0; n * ORDERS];
        let mut w = vec![0.0; n * ORDERS];
        for (i, c) in wave.components.iter().enumerate() {
            let (ch, sh) = crate::waves::depth_profiles(c.wave_number_rad_m, z0_m, wave.depth_m);
            let mut scale = c.amplitude_m * c.omega_rad_s;
            for order in 0..ORDERS {
                let even = order % 2 == 0;
                let at = ((order / BLOCK) * n + i) * BLOCK + order % BLOCK;
                u[at] = scale * if even { ch } else { sh };
                w[at] = scale * if even { sh } else { ch };
                scale *= c.wave_number_rad_m;
            }
        }
        Some(Self {
            z0_m,
            k_max_rad_m,
            u,
            w,
        })
    }

    /// The order that keeps the remainder at `dz_m` from z₀ below the tolerance, or
    /// `None` beyond [`MAX_ORDER`].
    fn order_for(&self, dz_m: f64) -> Option<usize> {
        let r = self.k_max_rad_m * dz_m.abs();
        // The remainder Σ_{n>K} rⁿ/n! ≤ r^{K+1}/(K+1)!·e^r.
        let bound = SERIES_TOLERANCE * (-r).exp();
        let mut term = 1.0;
        for order in 0..=MAX_ORDER {
            term *= r / (order + 1) as f64;
            if term <= bound {
                return Some(order);
            }
        }
        None
    }
}

/// One instant's phases and sums.
#[derive(Debug, Clone, Default)]
struct Instant {
    /// t's bits, or the grid index for a grid point.
    key: Key,
    ramp: f64,
    sin: Vec<f64>,
    cos: Vec<f64>,
    /// The excitation without the ramp.
    excitation: Option<[f64; 2]>,
    /// The elevation Σ a·cos θ without the ramp, once made.
    elevation: Option<f64>,
    /// Interpolated from the step ends (a half step's instant): no phases, its sums made
    /// by [`SumsCache::half_step`].
    interpolated: bool,
    /// The depth moments (U₀.., W₀..) made so far.
    u: Vec<f64>,
    w: Vec<f64>,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
enum Key {
    #[default]
    Empty,
    Grid(i64),
    Time(u64),
}

impl Instant {
    fn reset(&mut self, key: Key, ramp: f64) {
        self.key = key;
        self.ramp = ramp;
        self.excitation = None;
        self.elevation = None;
        self.interpolated = false;
        self.u.clear();
        self.w.clear();
    }

    /// The phases at time `t_s`, directly.
    fn direct(&mut self, sums: &WaveSums, t_s: f64) {
        self.sin.clear();
        self.cos.clear();
        for (w, p) in sums.omega_rad_s.iter().zip(&sums.phase_rad) {
            let (s, c) = (w * t_s + p).sin_cos();
            self.sin.push(s);
            self.cos.push(c);
        }
    }

    /// The phases a time `tau_s` (|τ| ≤ the grid's spacing) after `base`'s: each turned by
    /// x = ωτ, with sin x and cos x from their Taylor series to the terms
    /// [`WaveSums::short_turn_terms`] found enough.
    fn turned(&mut self, sums: &WaveSums, base_sin: &[f64], base_cos: &[f64], tau_s: f64) {
        let n = base_sin
            .len()
            .min(base_cos.len())
            .min(sums.omega_rad_s.len());
        let terms = sums.short_turn_terms.unwrap_or(0).min(SHORT_TURN_MAX_TERMS);
        let (cs, cc) = (&SIN_SERIES[..=terms], &COS_SERIES[..=terms]);
        self.sin.resize(n, 0.0);
        self.cos.resize(n, 0.0);
        let (omega, sin, cos) = (
            &sums.omega_rad_s[..n],
            &mut self.sin[..n],
            &mut self.cos[..n],
        );
        for i in 0..n {
            let x = omega[i] * tau_s;
            let x2 = x * x;
            // Horner in x² on sin x = x·Σ (−1)ᵏx²ᵏ/(2k+1)!, cos x = Σ (−1)ᵏx²ᵏ/(2k)!.
            let (mut ps, mut pc) = (0.0, 0.0);
            for (a, b) in cs.iter().rev().zip(cc.iter().rev()) {
                ps = a + x2 * ps;
                pc = b + x2 * pc;
            }
            let (rs, rc) = (x * ps, pc);
            let (s, c) = (base_sin[i], base_cos[i]);
            sin[i] = s * rc + c * rs;
            cos[i] = c * rc - s * rs;
        }
    }

    /// The phases one turn `rotation` (per component) after `prev`'s.
    fn rotated(&mut self, rotation: &[(f64, f64)], prev_sin: &[f64], prev_cos: &[f64]) {
        let n = prev_sin.len().min(rotation.len());
        self.sin.resize(n, 0.0);
        self.cos.resize(n, 0.0);
        let rot = &rotation[..n];
        let (prev_cos, sin, cos) = (&prev_cos[..n], &mut self.sin[..n], &mut self.cos[..n]);
        for i in 0..n {
            let (s, c) = (prev_sin[i], prev_cos[i]);
            let (rs, rc) = rot[i];
            sin[i] = s * rc + c * rs;
            cos[i] = c * rc - s * rs;
        }
    }

    fn excitation_n(&mut self, sums: &WaveSums) -> [f64; 2] {
        let [fs, fh] = self.raw_excitation_n(sums);
        [fs * self.ramp, fh * self.ramp]
    }

    /// The excitation without the ramp (made once).
    fn raw_excitation_n(&mut self, sums: &WaveSums) -> [f64; 2] {
        if let Some(f) = self.excitation {
            return f;
        }
        let n = self
            .sin
            .len()
            .min(self.cos.len())
            .min(sums.excitation[0].len());
        let [sr, si, hr, hi] = &sums.excitation;
        let (sr, si, hr, hi) = (&sr[..n], &si[..n], &hr[..n], &hi[..n]);
        let (sin, cos) = (&self.sin[..n], &self.cos[..n]);
        let (mut fs, mut fh) = (0.0, 0.0);
        match sums
            .depth
            .as_ref()
            .filter(|d| self.u.is_empty() && d.u.len() >= n * BLOCK)
        {
            // With the drag's first block of moments in the same pass: the excitation's two
            // running sums then wait on the additions of the moments' sixteen, not on
            // their own (each sum keeps its terms and order, so its bits).
            Some(series) => {
                let (cu, cw) = (&series.u[..n * BLOCK], &series.w[..n * BLOCK]);
                let (mut u, mut w) = ([0.0; BLOCK], [0.0; BLOCK]);
                let coefficients = cu.chunks_exact(BLOCK).zip(cw.chunks_exact(BLOCK));
                for (i, (cu, cw)) in coefficients.enumerate() {
                    let (s, c) = (sin[i], cos[i]);
                    fs += sr[i] * c - si[i] * s;
                    fh += hr[i] * c - hi[i] * s;
                    for j in 0..BLOCK {
                        u[j] += cu[j] * c;
                        w[j] -= cw[j] * s;
                    }
                }
                self.u.extend_from_slice(&u);
                self.w.extend_from_slice(&w);
            }
            None => {
                for i in 0..n {
                    let (s, c) = (sin[i], cos[i]);
                    fs += sr[i] * c - si[i] * s;
                    fh += hr[i] * c - hi[i] * s;
                }
            }
        }
        let f = [fs, fh];
        self.excitation = Some(f);
        f
    }

    /// The elevation at x = 0, ramp included.
    fn elevation_m(&mut self, sums: &WaveSums) -> f64 {
        self.ramp * self.raw_elevation_m(sums)
    }

    /// The elevation at x = 0 without the ramp (made once).
    fn raw_elevation_m(&mut self, sums: &WaveSums) -> f64 {
        if let Some(eta) = self.elevation {
            return eta;
        }
        let n = self.cos.len().min(sums.amplitude_m.len());
        let (a, cos) = (&sums.amplitude_m[..n], &self.cos[..n]);
        let mut eta = 0.0;
        for i in 0..n {
            eta += a[i] * cos[i];
        }
        self.elevation = Some(eta);
        eta
    }

    /// The moments up to `order` (≤ [`MAX_ORDER`]), the missing ones made [`BLOCK`] orders
    /// at a time, each block in one pass over the components. Each moment is its own sum
    /// over the components in their order, so it has the same bits whichever orders were
    /// made before it or beside it.
    fn moments(&mut self, series: &DepthSeries, order: usize) {
        if self.interpolated {
            // Made with the instant, to the order asked ([`SumsCache::half_step`]).
            debug_assert!(self.u.len() > order.min(MAX_ORDER));
            return;
        }
        let n = series.u.len() / ORDERS;
        let (sin, cos) = (
            &self.sin[..n.min(self.sin.len())],
            &self.cos[..n.min(self.cos.len())],
        );
        while self.u.len() <= order.min(MAX_ORDER) {
            let block = self.u.len() / BLOCK;
            let range = block * n * BLOCK..(block + 1) * n * BLOCK;
            let (cu, cw) = (&series.u[range.clone()], &series.w[range]);
            let (mut u, mut w) = ([0.0; BLOCK], [0.0; BLOCK]);
            let coefficients = cu.chunks_exact(BLOCK).zip(cw.chunks_exact(BLOCK));
            for ((cu, cw), (s, c)) in coefficients.zip(sin.iter().zip(cos)) {
                for j in 0..BLOCK {
                    u[j] += cu[j] * c;
                    w[j] -= cw[j] * s;
                }
            }
            self.u.extend_from_slice(&u);
            self.w.extend_from_slice(&w);
        }
    }
}

/// A model's instants: the last two grid points and the last two instants off the grid
/// (interior state: one per model, never shared).
#[derive(Debug, Clone, Default)]
pub struct SumsCache {
    slots: RefCell<Slots>,
}

#[derive(Debug, Clone, Default)]
struct Slots {
    grid: [Instant; 2],
    off: [Instant; 2],
    next_off: usize,
    /// With half steps ([`WaveSums::with_half_steps`]): the step ends at hand (the four
    /// around the half step being made), the half steps made, and the order of the depth
    /// moments last asked (a half step is made to it, at least the first block).
    ends: [Instant; 4],
    halves: [Instant; 2],
    next_half: usize,
    order: usize,
}

impl SumsCache {
    /// Calls `f` with the instant `t_s` of `wave` (made when it is not kept).
    fn with<R>(
        &self,
        sums: &WaveSums,
        wave: &WaveField,
        t_s: f64,
        f: impl FnOnce(&mut Instant) -> R,
    ) -> R {
        let mut slots = self.slots.borrow_mut();
        if sums.half_steps {
            return Self::with_half_steps(&mut slots, sums, wave, t_s, f);
        }
        let Slots {
            grid,
            off,
            next_off,
            ..
        } = &mut *slots;
        match sums.grid_index(t_s) {
            Some(m) => {
                let key = Key::Grid(m);
                if let Some(i) = grid.iter().position(|s| s.key == key) {
                    return f(&mut grid[i]);
                }
                let prev = grid.iter().position(|s| s.key == Key::Grid(m - 1));
                // The slot not holding m − 1 takes m.
                let i = match prev {
                    Some(p) => 1 - p,
                    None => 0,
                };
                let ramp = wave.ramp(m as f64 * sums.grid_s);
                let [a, b] = grid;
                let (slot, other) = if i == 0 { (a, b) } else { (b, a) };
                match prev {
                    Some(_) if m.rem_euclid(ANCHOR_EVERY) != 0 => {
                        slot.rotated(&sums.rotation, &other.sin, &other.cos);
                    }
                    _ => {
                        // From the anchor at or before m, rotated up to m: the same bits
                        // as the chain of rotations through every point.
                        let anchor = m - m.rem_euclid(ANCHOR_EVERY);
                        slot.direct(sums, anchor as f64 * sums.grid_s);
                        let mut scratch = Instant::default();
                        for _ in anchor..m {
                            scratch.rotated(&sums.rotation, &slot.sin, &slot.cos);
                            std::mem::swap(&mut slot.sin, &mut scratch.sin);
                            std::mem::swap(&mut slot.cos, &mut scratch.cos);
                        }
                    }
                }
                slot.reset(key, ramp);
                f(slot)
            }
            None => {
                let key = Key::Time(t_s.to_bits());
                if let Some(i) = off.iter().position(|s| s.key == key) {
                    return f(&mut off[i]);
                }
                let i = *next_off;
                *next_off = 1 - i;
                let slot = &mut off[i];
                // From a grid point at hand within a spacing, turned by the short angle
                // ω·τ (a few terms of its series); else directly.
                let near = sums.near_grid_index(t_s).and_then(|(m, tau_s)| {
                    let g = grid.iter().position(|s| s.key == Key::Grid(m))?;
                    Some((g, tau_s))
                });
                match near {
                    Some((g, tau_s)) if sums.short_turn_terms.is_some() => {
                        slot.turned(sums, &grid[g].sin, &grid[g].cos, tau_s);
                    }
                    _ => slot.direct(sums, t_s),
                }
                slot.reset(key, wave.ramp(t_s));
                f(slot)
            }
        }
    }

    /// [`Self::with`] for sums with half steps: a step end (even grid point) is made as a
    /// grid point is, its phases turned by 2δ from the one before; a half step (odd) is
    /// interpolated from the four step ends around it; an instant off the grid is turned
    /// from the nearest step end at hand.
    fn with_half_steps<R>(
        slots: &mut Slots,
        sums: &WaveSums,
        wave: &WaveField,
        t_s: f64,
        f: impl FnOnce(&mut Instant) -> R,
    ) -> R {
        match sums.grid_index(t_s) {
            Some(m) if m.rem_euclid(2) == 1 => {
                let i = Self::half_step(slots, sums, wave, m);
                f(&mut slots.halves[i])
            }
            Some(m) => {
                let i = Self::step_end(&mut slots.ends, sums, wave, m, (m, m));
                f(&mut slots.ends[i])
            }
            None => {
                let key = Key::Time(t_s.to_bits());
                let Slots {
                    ends,
                    off,
                    next_off,
                    ..
                } = slots;
                if let Some(i) = off.iter().position(|s| s.key == key) {
                    return f(&mut off[i]);
                }
                let i = *next_off;
                *next_off = 1 - i;
                let slot = &mut off[i];
                // The nearest step end (|τ| ≤ 2δ·½ + rounding: within the series' reach).
                let near = sums.near_grid_index(0.5 * t_s).and_then(|(k, _)| {
                    let m = 2 * k;
                    let g = ends.iter().position(|s| s.key == Key::Grid(m))?;
                    Some((g, t_s - m as f64 * sums.grid_s))
                });
                match near {
                    Some((g, tau_s)) if sums.short_turn_terms.is_some() => {
                        slot.turned(sums, &ends[g].sin, &ends[g].cos, tau_s);
                    }
                    _ => slot.direct(sums, t_s),
                }
                slot.reset(key, wave.ramp(t_s));
                f(slot)
            }
        }
    }

    /// The slot of step end `m` (an even grid point; before t = 0 for the first half
    /// step's), made when it is not at hand. It takes the slot of an empty one, else of
    /// the earliest end before `keep` (the ends still wanted), else of the latest after.
    fn step_end(
        ends: &mut [Instant; 4],
        sums: &WaveSums,
        wave: &WaveField,
        m: i64,
        keep: (i64, i64),
    ) -> usize {
        let key = Key::Grid(m);
        if let Some(i) = ends.iter().position(|s| s.key == key) {
            return i;
        }
        // Lower is evicted first; the ends wanted never are.
        let rank = |s: &Instant| match s.key {
            Key::Grid(k) if k < keep.0 => (1, k),
            Key::Grid(k) if k > keep.1 => (2, -k),
            Key::Grid(_) => (3, 0),
            _ => (0, 0),
        };
        let mut i = 0;
        for (j, s) in ends.iter().enumerate() {
            if rank(s) < rank(&ends[i]) {
                i = j;
            }
        }
        let t = m as f64 * sums.grid_s;
        let prev = ends.iter().position(|s| s.key == Key::Grid(m - 2));
        let mut slot = std::mem::take(&mut ends[i]);
        match prev {
            Some(p) if m > 0 && m.rem_euclid(ANCHOR_EVERY) != 0 && p != i => {
                slot.rotated(&sums.rotation2, &ends[p].sin, &ends[p].cos);
            }
            _ if m <= 0 => slot.direct(sums, t),
            _ => {
                // From the anchor at or before m, turned by 2δ up to m: the same bits as
                // the chain through every step end (anchors are even).
                let anchor = m - m.rem_euclid(ANCHOR_EVERY);
                slot.direct(sums, anchor as f64 * sums.grid_s);
                let mut scratch = Instant::default();
                for _ in (anchor..m).step_by(2) {
                    scratch.rotated(&sums.rotation2, &slot.sin, &slot.cos);
                    std::mem::swap(&mut slot.sin, &mut scratch.sin);
                    std::mem::swap(&mut slot.cos, &mut scratch.cos);
                }
            }
        }
        slot.reset(key, wave.ramp(t));
        ends[i] = slot;
        i
    }

    /// The slot of half step `m` (an odd grid point) with its sums to the order asked so
    /// far: each the cubic through the four step ends m − 3, m − 1, m + 1, m + 3 at m.
    fn half_step(slots: &mut Slots, sums: &WaveSums, wave: &WaveField, m: i64) -> usize {
        let key = Key::Grid(m);
        let orders = sums
            .depth
            .as_ref()
            .map_or(0, |_| slots.order.max(BLOCK - 1) + 1);
        let made = slots.halves.iter().position(|s| s.key == key);
        if let Some(i) = made {
            if slots.halves[i].u.len() >= orders {
                return i;
            }
        }
        let Slots {
            ends,
            halves,
            next_half,
            ..
        } = slots;
        let mut at = [0usize; 4];
        for (k, e) in [m - 3, m - 1, m + 1, m + 3].into_iter().enumerate() {
            at[k] = Self::step_end(ends, sums, wave, e, (m - 3, m + 3));
        }
        let mut raw = [[0.0; 2]; 4];
        let mut eta = [0.0; 4];
        for k in 0..4 {
            let end = &mut ends[at[k]];
            raw[k] = end.raw_excitation_n(sums);
            eta[k] = end.raw_elevation_m(sums);
            if let Some(series) = sums.depth.as_ref() {
                end.moments(series, orders - 1);
            }
        }
        let cubic = |v: [f64; 4]| (9.0 * (v[1] + v[2]) - (v[0] + v[3])) / 16.0;
        let i = made.unwrap_or_else(|| {
            let i = *next_half;
            *next_half = 1 - i;
            i
        });
        let slot = &mut halves[i];
        slot.sin.clear();
        slot.cos.clear();
        slot.reset(key, wave.ramp(m as f64 * sums.grid_s));
        slot.interpolated = true;
        slot.excitation = Some([cubic(raw.map(|r| r[0])), cubic(raw.map(|r| r[1]))]);
        slot.elevation = Some(cubic(eta));
        for n in 0..orders {
            let e = |k: usize| &ends[at[k]];
            slot.u
                .push(cubic([e(0).u[n], e(1).u[n], e(2).u[n], e(3).u[n]]));
            slot.w
                .push(cubic([e(0).w[n], e(1).w[n], e(2).w[n], e(3).w[n]]));
        }
        i
    }

    /// With half steps, notes the order a water velocity's `plan` asks the moments to.
    fn ask_plan(&self, sums: &WaveSums, plan: Option<WaterPlan>) {
        if let (true, Some(WaterPlan::Series(order))) = (sums.half_steps, plan) {
            self.ask_order(order);
        }
    }

    /// Notes that the depth moments are asked to `order`: the half steps made from now
    /// on are made to it (the excitation and the water's velocity at one instant ask in
    /// turn, so the excitation's half step has the order the velocity then asks).
    fn ask_order(&self, order: usize) {
        self.slots.borrow_mut().order = order.min(MAX_ORDER);
    }

    /// The excitation (surge, heave) at `t_s`, ramp included.
    pub fn excitation_n(&self, sums: &WaveSums, wave: &WaveField, t_s: f64) -> [f64; 2] {
        self.with(sums, wave, t_s, |i| i.excitation_n(sums))
    }

    /// The free-surface elevation at x = 0 (the buoy's mean position) at `t_s`, ramp
    /// included: [`WaveField::elevation_m`] from the instant's phases.
    pub fn elevation_m(&self, sums: &WaveSums, wave: &WaveField, t_s: f64) -> f64 {
        self.with(sums, wave, t_s, |i| i.elevation_m(sums))
    }

    /// The water's velocity (u, w) at x = 0 and depth `z_m` at `t_s`, ramp included, from
    /// the depth series (or, for a few components, each one's profiles); `None` outside
    /// the water column or where the series does not reach (the caller takes the
    /// profiles directly).
    pub fn water_velocity_m_s(
        &self,
        sums: &WaveSums,
        wave: &WaveField,
        t_s: f64,
        z_m: f64,
    ) -> Option<(f64, f64)> {
        let plan = water_plan(sums, wave, z_m)?;
        self.ask_plan(sums, Some(plan));
        Some(self.with(sums, wave, t_s, |inst| {
            inst.water_velocity_m_s(sums, wave, z_m, plan)
        }))
    }

    /// The excitation (surge, heave) at `t_s` and, when `z_m` is given, the water's
    /// velocity at that depth, from one look-up of the instant: the same bits as
    /// [`Self::excitation_n`] and [`Self::water_velocity_m_s`] (the profiles of
    /// [`WaveField::particle_velocity_m_s`] where the sums do not reach).
    pub fn excitation_and_water(
        &self,
        sums: &WaveSums,
        wave: &WaveField,
        t_s: f64,
        z_m: Option<f64>,
    ) -> ([f64; 2], Option<(f64, f64)>) {
        let plan = z_m.map(|z| (z, water_plan(sums, wave, z)));
        self.ask_plan(sums, plan.and_then(|(_, p)| p));
        self.with(sums, wave, t_s, |inst| {
            let excitation = inst.excitation_n(sums);
            let water = plan.map(|(z, plan)| match plan {
                Some(plan) => inst.water_velocity_m_s(sums, wave, z, plan),
                None => wave.particle_velocity_m_s(0.0, z, t_s),
            });
            (excitation, water)
        })
    }
}

/// How the water's velocity at a depth is made from an instant's phases.
#[derive(Debug, Clone, Copy)]
enum WaterPlan {
    /// Each component's profiles (few components).
    Profiles,
    /// The depth series to this order.
    Series(usize),
}

/// The plan for the water's velocity at `z_m`, or `None` outside the water column or
/// where the series does not reach.
fn water_plan(sums: &WaveSums, wave: &WaveField, z_m: f64) -> Option<WaterPlan> {
    if z_m <= -wave.depth_m || z_m > 0.0 || z_m.is_nan() {
        return None;
    }
    match sums.depth.as_ref() {
        None => Some(WaterPlan::Profiles),
        Some(series) => series.order_for(z_m - series.z0_m).map(WaterPlan::Series),
    }
}

impl Instant {
    /// The water's velocity (u, w) at depth `z_m`, ramp included, by `plan`.
    fn water_velocity_m_s(
        &mut self,
        sums: &WaveSums,
        wave: &WaveField,
        z_m: f64,
        plan: WaterPlan,
    ) -> (f64, f64) {
        match (plan, sums.depth.as_ref()) {
            (WaterPlan::Series(order), Some(series)) => {
                let dz = z_m - series.z0_m;
                self.moments(series, order);
                // Horner on Σ Mₙ·dzⁿ/n!.
                let (mut u, mut w) = (0.0, 0.0);
                for n in (0..=order).rev() {
                    let c = dz / (n + 1) as f64;
                    u = self.u[n] + c * u;
                    w = self.w[n] + c * w;
                }
                (self.ramp * u, self.ramp * w)
            }
            _ => {
                // Few components: each one's profiles (one exponential over the stored
                // sinh kh), with the instant's phases.
                let (mut u, mut w) = (0.0, 0.0);
                let comps = wave.components.iter().zip(&sums.sinh_kh);
                for ((c, sinh_kh), (s, co)) in comps.zip(self.sin.iter().zip(&self.cos)) {
                    let (ch, sh) = if *sinh_kh > 0.0 {
                        let e = (c.wave_number_rad_m * (z_m + wave.depth_m)).exp();
                        let inv = 1.0 / e;
                        (0.5 * (e + inv) / sinh_kh, 0.5 * (e - inv) / sinh_kh)
                    } else {
                        crate::waves::depth_profiles(c.wave_number_rad_m, z_m, wave.depth_m)
                    };
                    let a_omega = c.amplitude_m * c.omega_rad_s;
                    u += a_omega * ch * co;
                    w -= a_omega * sh * s;
                }
                (self.ramp * u, self.ramp * w)
            }
        }
    }
}

/// The wave's sums at the buoy of a model whose wave may change during the run: the
/// [`WaveSums`] of the field in force and, over the fade of a change
/// ([`crate::waves::WaveChange`]), those of the field fading out, the two weighted
/// (everything summed here is linear in the wave). Without a change it is the field's
/// sums alone, evaluated as before (the same bits).
#[derive(Debug, Clone)]
pub struct BuoyWaveSums {
    sums: WaveSums,
    cache: SumsCache,
    fading: Option<Box<Fading>>,
}

/// The field fading out of a change and its sums.
#[derive(Debug, Clone)]
struct Fading {
    wave: WaveField,
    sums: WaveSums,
    cache: SumsCache,
    change: crate::waves::WaveChange,
}

impl BuoyWaveSums {
    /// The sums of `hydro`'s wave for instants `grid_s` apart.
    pub fn new(hydro: &BuoyHydro, grid_s: f64) -> Self {
        Self::of(WaveSums::new(hydro, grid_s))
    }

    /// The sums of `hydro`'s wave for a fixed-step RK4 integrator's half steps δ =
    /// `grid_s`, the half steps' instants interpolated ([`WaveSums::with_half_steps`]).
    pub fn with_half_steps(hydro: &BuoyHydro, grid_s: f64) -> Self {
        Self::of(WaveSums::with_half_steps(hydro, grid_s))
    }

    fn of(sums: WaveSums) -> Self {
        Self {
            sums,
            cache: SumsCache::default(),
            fading: None,
        }
    }

    /// The instants' spacing δ.
    pub fn grid_s(&self) -> f64 {
        self.sums.grid_s
    }

    /// Takes in a change of the wave: `hydro` has the new field
    /// ([`BuoyHydro::set_wave`]), `old_wave` is the field it replaced. A change during
    /// another's fade fades out the field that was fading in (the older one is dropped).
    pub fn change(
        &mut self,
        hydro: &BuoyHydro,
        old_wave: WaveField,
        change: crate::waves::WaveChange,
    ) {
        let grid_s = self.sums.grid_s;
        let next = if self.sums.half_steps {
            Self::with_half_steps(hydro, grid_s)
        } else {
            Self::new(hydro, grid_s)
        };
        let old = std::mem::replace(self, next);
        self.fading = Some(Box::new(Fading {
            wave: old_wave,
            sums: old.sums,
            cache: old.cache,
            change,
        }));
    }

    /// Drops the field faded out once the fade is over at `t_s`.
    pub fn settle(&mut self, t_s: f64) {
        if self
            .fading
            .as_ref()
            .is_some_and(|f| t_s >= f.change.end_s())
        {
            self.fading = None;
        }
    }

    /// Whether a fade goes at `t_s`: the old field's sums, its weight (1 − w) and the
    /// new one's w.
    fn fade_at(&self, t_s: f64) -> Option<(&Fading, f64)> {
        self.fading
            .as_deref()
            .filter(|f| t_s < f.change.end_s())
            .map(|f| (f, f.change.weight(t_s)))
    }

    /// The excitation (surge, heave) at `t_s`, ramp and fade included.
    pub fn excitation_n(&self, hydro: &BuoyHydro, t_s: f64) -> [f64; 2] {
        let now = self.cache.excitation_n(&self.sums, hydro.wave(), t_s);
        match self.fade_at(t_s) {
            None => now,
            Some((f, w)) => {
                let old = f.cache.excitation_n(&f.sums, &f.wave, t_s);
                [
                    (1.0 - w) * old[0] + w * now[0],
                    (1.0 - w) * old[1] + w * now[1],
                ]
            }
        }
    }

    /// The free-surface elevation at x = 0 at `t_s`, ramp and fade included.
    pub fn elevation_m(&self, hydro: &BuoyHydro, t_s: f64) -> f64 {
        let now = self.cache.elevation_m(&self.sums, hydro.wave(), t_s);
        match self.fade_at(t_s) {
            None => now,
            Some((f, w)) => (1.0 - w) * f.cache.elevation_m(&f.sums, &f.wave, t_s) + w * now,
        }
    }

    /// The excitation (surge, heave) at `t_s` and, when `z_m` is given, the water's
    /// velocity at that depth, ramp and fade included, from one look-up of the instant:
    /// the same bits as [`Self::excitation_n`] and [`Self::water_velocity_m_s`].
    pub fn excitation_and_water(
        &self,
        hydro: &BuoyHydro,
        t_s: f64,
        z_m: Option<f64>,
    ) -> ([f64; 2], Option<(f64, f64)>) {
        let now = self
            .cache
            .excitation_and_water(&self.sums, hydro.wave(), t_s, z_m);
        match self.fade_at(t_s) {
            None => now,
            Some((f, w)) => {
                let old = f.cache.excitation_and_water(&f.sums, &f.wave, t_s, z_m);
                let excitation = [
                    (1.0 - w) * old.0[0] + w * now.0[0],
                    (1.0 - w) * old.0[1] + w * now.0[1],
                ];
                let water = match (old.1, now.1) {
                    (Some(o), Some(n)) => {
                        Some(((1.0 - w) * o.0 + w * n.0, (1.0 - w) * o.1 + w * n.1))
                    }
                    _ => None,
                };
                (excitation, water)
            }
        }
    }

    /// The water's velocity (u, w) at x = 0 and depth `z_m` at `t_s`, ramp and fade
    /// included: from the sums, or the field's profiles where they do not reach.
    pub fn water_velocity_m_s(&self, hydro: &BuoyHydro, t_s: f64, z_m: f64) -> (f64, f64) {
        let velocity = |cache: &SumsCache, sums: &WaveSums, wave: &WaveField| {
            cache
                .water_velocity_m_s(sums, wave, t_s, z_m)
                .unwrap_or_else(|| wave.particle_velocity_m_s(0.0, z_m, t_s))
        };
        let now = velocity(&self.cache, &self.sums, hydro.wave());
        match self.fade_at(t_s) {
            None => now,
            Some((f, w)) => {
                let old = velocity(&f.cache, &f.sums, &f.wave);
                ((1.0 - w) * old.0 + w * now.0, (1.0 - w) * old.1 + w * now.1)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::*;

    fn irregular() -> (BuoyHydro, f64) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../assets/scenarios/thesis/ch4-irregular-pm.toml");
        let scn = crate::scenario::Scenario::load(&path, &[]).unwrap();
        let setup = crate::run::setup(&scn).unwrap();
        (setup.hydro, scn.simulation.dt_s)
    }

    /// The excitation and the water's velocity from the rotated phases and the depth
    /// series equal the direct sums (a sine and cosine and an exponential per component)
    /// to rounding, on the grid, between anchors, off the grid (turned from a grid point
    /// at hand, and far from one), and over the whole reach of the mid-draft; the
    /// elevation at the buoy equals [`WaveField::elevation_m`].
    #[test]
    fn the_sums_by_rotation_and_series_are_the_direct_sums() {
        let (hydro, dt) = irregular();
        let wave = hydro.wave();
        assert_eq!(wave.components.len(), 200);
        let sums = WaveSums::new(&hydro, 0.5 * dt);
        let cache = SumsCache::default();
        let scale_f = hydro.excitation_n(200.0)[1].abs().max(1.0);
        let (z0, z_low) = hydro.drag_water_depth_m().expect("relative drag");
        let mut worst = (0.0f64, 0.0f64, 0.0f64);
        // A long run of grid points (several anchors), then points off the grid.
        for m in 0..(3 * ANCHOR_EVERY as usize + 7) {
            let t = 40.0 + m as f64 * 0.5 * dt;
            let f = cache.excitation_n(&sums, wave, t);
            let d = hydro.excitation_n(t);
            worst.0 = worst
                .0
                .max((f[0] - d[0]).abs().max((f[1] - d[1]).abs()) / scale_f);
            for z in [z0, 0.5 * (z0 + z_low), z_low, 0.0] {
                let (u, w) = cache.water_velocity_m_s(&sums, wave, t, z).unwrap();
                let (ud, wd) = wave.particle_velocity_m_s(0.0, z, t);
                worst.1 = worst.1.max((u - ud).abs().max((w - wd).abs()));
            }
            // Off the grid, within half a spacing of the point just made (turned from it).
            for frac in [0.37, -0.49, 0.5] {
                let t_off = t + frac * 0.5 * dt;
                let f = cache.excitation_n(&sums, wave, t_off);
                let d = hydro.excitation_n(t_off);
                worst.0 = worst
                    .0
                    .max((f[0] - d[0]).abs().max((f[1] - d[1]).abs()) / scale_f);
                let (u, w) = cache.water_velocity_m_s(&sums, wave, t_off, z0).unwrap();
                let (ud, wd) = wave.particle_velocity_m_s(0.0, z0, t_off);
                worst.1 = worst.1.max((u - ud).abs().max((w - wd).abs()));
                let e = cache.elevation_m(&sums, wave, t_off);
                worst.2 = worst.2.max((e - wave.elevation_m(0.0, t_off)).abs());
            }
            let e = cache.elevation_m(&sums, wave, t);
            worst.2 = worst.2.max((e - wave.elevation_m(0.0, t)).abs());
        }
        for t in [12.345_678, 99.000_1, 250.5e0 + 1e-4] {
            let f = cache.excitation_n(&sums, wave, t);
            let d = hydro.excitation_n(t);
            worst.0 = worst.0.max((f[1] - d[1]).abs() / scale_f);
        }
        assert!(
            worst.0 < 1e-12,
            "excitation off by {:e} of its scale",
            worst.0
        );
        assert!(worst.1 < 1e-12, "water velocity off by {:e} m/s", worst.1);
        assert!(worst.2 < 1e-13, "elevation off by {:e} m", worst.2);
    }

    /// A grid point's sums are a function of its index alone: asked in any order (as
    /// after an event's sub-steps), they are the same bits.
    #[test]
    fn a_grid_points_sums_do_not_depend_on_the_order_asked() {
        let (hydro, dt) = irregular();
        let wave = hydro.wave();
        let sums = WaveSums::new(&hydro, 0.5 * dt);
        let (z0, _) = hydro.drag_water_depth_m().unwrap();
        let at = |cache: &SumsCache, m: i64| {
            let t = m as f64 * 0.5 * dt;
            let f = cache.excitation_n(&sums, wave, t);
            let u = cache.water_velocity_m_s(&sums, wave, t, z0 - 0.01).unwrap();
            [f[0].to_bits(), f[1].to_bits(), u.0.to_bits(), u.1.to_bits()]
        };
        let chain = SumsCache::default();
        let mut in_order = Vec::new();
        for m in 1000..1200 {
            in_order.push(at(&chain, m));
        }
        let jumps = SumsCache::default();
        for (k, m) in [1199, 1000, 1063, 1064, 1130, 1001].into_iter().enumerate() {
            assert_eq!(
                at(&jumps, m),
                in_order[(m - 1000) as usize],
                "point {m} (ask {k})"
            );
        }
    }

    /// With half steps: the step ends' sums equal the direct ones to rounding, the half
    /// steps' are the direct ones but for the interpolation's 0.375·(ωδ)⁴ of each
    /// component (bounded here by that of the fastest, 4 rad/s), an instant off the grid
    /// is turned from its nearest step end to rounding, and the half steps' sums, asked in
    /// any order, are the same bits.
    #[test]
    fn half_steps_are_interpolated_from_the_step_ends_within_their_fourth_order() {
        let (hydro, dt) = irregular();
        let wave = hydro.wave();
        let delta = 0.5 * dt;
        let sums = WaveSums::with_half_steps(&hydro, delta);
        assert!(sums.half_steps);
        let cache = SumsCache::default();
        let scale_f = hydro.excitation_n(200.0)[1].abs().max(1.0);
        let scale_eta = wave.components.iter().map(|c| c.amplitude_m).sum::<f64>();
        let (z0, z_low) = hydro.drag_water_depth_m().expect("relative drag");
        let omega_max = wave
            .components
            .iter()
            .map(|c| c.omega_rad_s)
            .fold(0.0, f64::max);
        let bound = 0.375 * (omega_max * delta).powi(4);
        let (mut ends, mut halves, mut off) = ([0.0f64; 3], [0.0f64; 3], [0.0f64; 3]);
        let keep = |w: &mut [f64; 3], t: f64| {
            let f = cache.excitation_n(&sums, wave, t);
            let d = hydro.excitation_n(t);
            w[0] = w[0].max((f[0] - d[0]).abs().max((f[1] - d[1]).abs()) / scale_f);
            let e = cache.elevation_m(&sums, wave, t);
            w[1] = w[1].max((e - wave.elevation_m(0.0, t)).abs() / scale_eta);
            for z in [z0, 0.5 * (z0 + z_low), z_low] {
                let (u, v) = cache.water_velocity_m_s(&sums, wave, t, z).unwrap();
                let (ud, vd) = wave.particle_velocity_m_s(0.0, z, t);
                let scale = (ud.abs() + vd.abs()).max(0.05);
                w[2] = w[2].max((u - ud).abs().max((v - vd).abs()) / scale);
            }
        };
        for m in 0..(3 * ANCHOR_EVERY + 9) {
            let t = 40.0 + m as f64 * delta;
            let t = (t / delta).round() * delta;
            if (t / delta).round() as i64 % 2 == 0 {
                keep(&mut ends, t);
            } else {
                keep(&mut halves, t);
            }
            keep(&mut off, t + 0.37 * delta);
        }
        eprintln!("step ends {ends:?}, half steps {halves:?} (bound {bound:.1e}), off {off:?}");
        assert!(
            ends.iter().chain(&off).all(|w| *w < 1e-12),
            "{ends:?} {off:?}"
        );
        assert!(
            halves.iter().all(|w| *w < bound),
            "{halves:?} against {bound:e}"
        );
        assert!(halves[0] > 1e-3 * bound, "the half steps are interpolated");
        // The same bits whichever order they are asked in.
        let at = |cache: &SumsCache, m: i64| {
            let t = m as f64 * delta;
            let f = cache.excitation_n(&sums, wave, t);
            let u = cache.water_velocity_m_s(&sums, wave, t, z0 - 0.01).unwrap();
            let e = cache.elevation_m(&sums, wave, t);
            [f[0], f[1], u.0, u.1, e].map(f64::to_bits)
        };
        let chain = SumsCache::default();
        let in_order: Vec<_> = (1000..1200).map(|m| at(&chain, m)).collect();
        let jumps = SumsCache::default();
        for m in [1199, 1000, 1063, 1064, 1131, 1001, 1002, 1065] {
            assert_eq!(at(&jumps, m), in_order[(m - 1000) as usize], "point {m}");
        }
    }
}
