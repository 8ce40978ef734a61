//! Radiation memory: the impulse-response function K(t), its direct convolution, and a
//! state-space approximation for time-domain models.
//!
//! Cummins: F_r(t) = −A(∞)·ẍ − ∫₀^t K(τ)·ẋ(t−τ) dτ with
//! K(t) = (2/π)∫₀^∞ B(ω) cos(ωt) dω, and in the frequency domain
//! K̂(ω) = ∫₀^∞ K(t) e^{−iωt} dt = B(ω) + iω(A(ω) − A(∞)).
//!
//! **Tail treatment.** B(ω) is taken as the piecewise-linear interpolant of the table, with
//! B(0) = 0 below the first frequency (radiation damping vanishes at zero frequency in
//! deep and in finite water) and, above the last frequency ω_N, the power-law tail
//! B(ω) = B(ω_N)·(ω_N/ω)^p, p the log-log slope of the last tenth of the table clamped to
//! [1.2, 12] (4 when it cannot be measured), tapered by a half cosine from 5·ω_N to zero at
//! 10·ω_N. Each linear segment is integrated against cos(ωt) exactly, so K has no aliasing
//! from the frequency spacing. `RadiationFit::tail_fraction` is the share of ∫B dω that
//! the tail carries. Surface-piercing bodies with a shallow draft (the tank buoy) radiate
//! heave waves well above any affordable BEM band, so that share can be large; it only
//! changes K at times shorter than ~1/ω_N, and its effect on the band, a slowly varying
//! added mass, is absorbed by fitting the time-domain A(∞) (below).
//!
//! **State space.** K is sampled at Δt, the samples realised as a discrete system by
//! Kung's SVD of their Hankel matrix (eigensystem realisation), and mapped to continuous
//! time with the bilinear transform. For each candidate order the time-domain
//! infinite-frequency added mass A_td(∞) is the least-squares constant that makes
//! A_td(∞) + Im K̂_ss(ω)/ω match the table's A(ω) over the band (the BEM A(∞) is kept and
//! reported beside it). The order is the smallest that brings the relative RMS misfit of
//! both B(ω) and A(ω) over the band below the tolerance (misfits are normalised by the
//! RMS of B and of A(ω) − A_BEM(∞)), among stable realisations with no pole faster than
//! 10·ω_N.
//!
//! **Inputs.** Everything here works on plain tables: frequencies and one mode's
//! coefficients ([`ModeTable`]). The database hands them out through [`RadiationTable`],
//! so that `fit_mode(&db, dof, …)` reads naturally without this module knowing the
//! database.
//!
//! **Time stepping.** [`StateSpace`] is the one model both time-domain models use: the
//! lumped model integrates its derivative ([`StateSpace::derivative_slice`]) with its own
//! states, the multibody model steps its exact zero-order-hold discretisation
//! ([`DiscreteStateSpace`]).

use nalgebra::{Complex, DMatrix, DVector};

use super::dof::Dof;

/// One mode's radiation coefficients over a table of frequencies.
#[derive(Debug, Clone)]
pub struct ModeTable<'a> {
    /// Wave frequencies, strictly increasing.
    pub omega_rad_s: &'a [f64],
    /// B_ii(ω) at those frequencies.
    pub damping: Vec<f64>,
    /// A_ii(ω) at those frequencies.
    pub added_mass: Vec<f64>,
    /// A_ii(∞).
    pub added_mass_inf: f64,
}

/// Anything that gives the radiation table of a mode (the hydrodynamic database does).
pub trait RadiationTable {
    /// The table of one mode.
    fn mode_table(&self, dof: Dof) -> ModeTable<'_>;
}

/// Exponent of the high-frequency tail B ∝ ω^(−p) when the table does not give one.
pub const DEFAULT_TAIL_EXPONENT: f64 = 4.0;
/// How far (in multiples of the last frequency) the tail is integrated.
pub const TAIL_EXTENT: f64 = 10.0;
/// Where (in multiples of the last frequency) the tail's taper starts.
pub const TAIL_TAPER_START: f64 = 5.0;
/// Points of the tail's geometric grid.
const TAIL_POINTS: usize = 120;

/// The tail exponent p of B ∝ ω^(−p), from the log-log slope of the last tenth of the table.
pub fn tail_exponent(omega: &[f64], b: &[f64]) -> f64 {
    let n = omega.len();
    if n < 4 {
        return DEFAULT_TAIL_EXPONENT;
    }
    let k0 = n - (n / 10).max(2) - 1;
    let (w0, w1, b0, b1) = (omega[k0], omega[n - 1], b[k0], b[n - 1]);
    if !(b0 > 0.0 && b1 > 0.0 && w1 > w0 && w0 > 0.0) {
        return DEFAULT_TAIL_EXPONENT;
    }
    let p = -(b1 / b0).ln() / (w1 / w0).ln();
    if p.is_finite() {
        p.clamp(1.2, 12.0)
    } else {
        DEFAULT_TAIL_EXPONENT
    }
}

/// B(ω) on the extended grid the kernel integrates: 0 at ω = 0, the table, the tail.
fn extended_damping(omega: &[f64], b: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut w = Vec::with_capacity(omega.len() + 64);
    let mut v = Vec::with_capacity(omega.len() + 64);
    if omega.first().is_some_and(|&w0| w0 > 0.0) {
        w.push(0.0);
        v.push(0.0);
    }
    w.extend_from_slice(omega);
    v.extend_from_slice(b);
    if let (Some(&wn), Some(&bn)) = (omega.last(), b.last()) {
        let p = tail_exponent(omega, b);
        let ratio = TAIL_EXTENT.powf(1.0 / TAIL_POINTS as f64);
        let mut x = wn;
        for _ in 0..TAIL_POINTS {
            x *= ratio;
            w.push(x);
            let taper = if x <= TAIL_TAPER_START * wn {
                1.0
            } else {
                let u = (x / wn - TAIL_TAPER_START) / (TAIL_EXTENT - TAIL_TAPER_START);
                0.5 * (1.0 + (std::f64::consts::PI * u.min(1.0)).cos())
            };
            v.push(bn * (wn / x).powf(p) * taper);
        }
    }
    (w, v)
}

/// ∫ over one segment [w0, w1] of the linear interpolant (b0 → b1) times cos(ωt).
fn segment_cos_integral(w0: f64, w1: f64, b0: f64, b1: f64, t: f64) -> f64 {
    let h = w1 - w0;
    if h <= 0.0 {
        return 0.0;
    }
    if t * h < 1e-4 {
        // Short segment or small t: Simpson on the product (exact to O((th)^4)).
        let wm = 0.5 * (w0 + w1);
        let bm = 0.5 * (b0 + b1);
        return h / 6.0 * (b0 * (w0 * t).cos() + 4.0 * bm * (wm * t).cos() + b1 * (w1 * t).cos());
    }
    let s = (b1 - b0) / h;
    // ∫ b cos = b sin(ωt)/t + s cos(ωt)/t²
    (b1 * (w1 * t).sin() - b0 * (w0 * t).sin()) / t
        + s * ((w1 * t).cos() - (w0 * t).cos()) / (t * t)
}

/// K(t) at the given times from the damping table of one mode.
pub fn impulse_response(omega_rad_s: &[f64], damping: &[f64], times_s: &[f64]) -> Vec<f64> {
    let (w, b) = extended_damping(omega_rad_s, damping);
    times_s
        .iter()
        .map(|&t| {
            let mut acc = 0.0;
            for k in 0..w.len() - 1 {
                acc += segment_cos_integral(w[k], w[k + 1], b[k], b[k + 1], t);
            }
            acc * 2.0 / std::f64::consts::PI
        })
        .collect()
}

/// Share of ∫B dω carried by the high-frequency tail.
pub fn tail_fraction(omega_rad_s: &[f64], damping: &[f64]) -> f64 {
    let (w, b) = extended_damping(omega_rad_s, damping);
    let n_table = w.len() - TAIL_POINTS;
    let mut total = 0.0;
    let mut tail = 0.0;
    for k in 0..w.len() - 1 {
        let seg = 0.5 * (b[k] + b[k + 1]) * (w[k + 1] - w[k]);
        total += seg.abs();
        if k + 1 >= n_table {
            tail += seg.abs();
        }
    }
    if total > 0.0 {
        tail / total
    } else {
        0.0
    }
}

/// A sampled radiation kernel of one mode.
#[derive(Debug, Clone)]
pub struct Kernel {
    /// Sample spacing.
    pub dt_s: f64,
    /// K(k·dt), k = 0…
    pub values: Vec<f64>,
}

/// Chooses how long K must be sampled: up to where its envelope has fallen below 10⁻⁴ of
/// its peak (with margin), at most π/Δω_min (the resolution the table supports).
pub fn kernel_for(omega_rad_s: &[f64], damping: &[f64], dt_s: f64) -> Kernel {
    let dw_min = omega_rad_s
        .windows(2)
        .map(|p| p[1] - p[0])
        .fold(f64::INFINITY, f64::min)
        .max(1e-6);
    let t_cap = (std::f64::consts::PI / dw_min).min(200.0);
    let n_cap = ((t_cap / dt_s).ceil() as usize).max(16);
    let times: Vec<f64> = (0..=n_cap).map(|k| k as f64 * dt_s).collect();
    let values = impulse_response(omega_rad_s, damping, &times);
    let peak = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // Last sample whose magnitude exceeds 1e-4 of the peak.
    let last = values
        .iter()
        .rposition(|v| v.abs() > 1e-4 * peak)
        .unwrap_or(0);
    let keep = ((last as f64 * 1.2) as usize + 8).min(values.len());
    Kernel {
        dt_s,
        values: values[..keep].to_vec(),
    }
}

/// A continuous-time state-space model of the radiation convolution of one mode:
/// ż = A z + B ẋ, μ = C z + D ẋ, with μ ≈ ∫₀^t K(τ) ẋ(t−τ) dτ. D ≥ 0 stands for the part of
/// K narrower than the sampling (the high-frequency tail: K_fast ≈ 2D·δ(t)), fitted
/// with A_td(∞) over the band.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// A (order × order).
    pub a: DMatrix<f64>,
    /// B (order).
    pub b: DVector<f64>,
    /// C (order).
    pub c: DVector<f64>,
    /// D, instantaneous damping (N·s/m), ≥ 0.
    pub d: f64,
}

/// Where RK4's stability region ends along the ray at angle `phi_rad` from the positive
/// real axis: the first r with |R(r·e^{iφ})| > 1, R RK4's amplification, by a scan in
/// steps of 1e-2 refined by bisection to 1e-9 (0 for rays into the right half-plane).
pub fn rk4_stability_radius(phi_rad: f64) -> f64 {
    let amplification = |r: f64| {
        let z = Complex::from_polar(r, phi_rad);
        (Complex::new(1.0, 0.0) + z + z * z / 2.0 + z * z * z / 6.0 + z * z * z * z / 24.0).norm()
    };
    let mut lo = 0.0;
    let mut hi = f64::NAN;
    let mut r = 1e-2;
    while r <= 4.0 {
        if amplification(r) > 1.0 {
            hi = r;
            break;
        }
        lo = r;
        r += 1e-2;
    }
    if hi.is_nan() {
        return lo;
    }
    if lo == 0.0 && amplification(1e-9) > 1.0 {
        return 0.0;
    }
    while hi - lo > 1e-9 {
        let mid = 0.5 * (lo + hi);
        if amplification(mid) > 1.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    lo
}

impl StateSpace {
    /// Model order.
    pub fn order(&self) -> usize {
        self.b.len()
    }

    /// K̂(ω) = C (iωI − A)⁻¹ B + D.
    pub fn frequency_response(&self, omega_rad_s: f64) -> Complex<f64> {
        self.dynamic_response(omega_rad_s) + Complex::new(self.d, 0.0)
    }

    /// C (iωI − A)⁻¹ B, without D.
    pub fn dynamic_response(&self, omega_rad_s: f64) -> Complex<f64> {
        let n = self.order();
        let m = DMatrix::<Complex<f64>>::from_fn(n, n, |i, j| {
            let diag = if i == j {
                Complex::new(0.0, omega_rad_s)
            } else {
                Complex::new(0.0, 0.0)
            };
            diag - Complex::new(self.a[(i, j)], 0.0)
        });
        let rhs = DVector::<Complex<f64>>::from_fn(n, |i, _| Complex::new(self.b[i], 0.0));
        match m.lu().solve(&rhs) {
            Some(x) => x.iter().zip(self.c.iter()).map(|(xi, ci)| xi * *ci).sum(),
            None => Complex::new(f64::NAN, f64::NAN),
        }
    }

    /// dz/dt for the state z and the body velocity.
    pub fn derivative(&self, z: &DVector<f64>, velocity: f64) -> DVector<f64> {
        let mut dz = DVector::zeros(self.order());
        self.derivative_slice(z.as_slice(), velocity, dz.as_mut_slice());
        dz
    }

    /// The radiation memory force μ = C z + D ẋ (the force on the body is −μ).
    pub fn output(&self, z: &DVector<f64>, velocity: f64) -> f64 {
        self.output_slice(z.as_slice(), velocity)
    }

    /// ż = A z + B v written into `dz`, allocation-free, for a model that keeps the
    /// states in its own vector. Row i is summed as B_i v + Σ_j A_ij z_j, j ascending.
    pub fn derivative_slice(&self, z: &[f64], velocity_m_s: f64, dz: &mut [f64]) {
        for (i, out) in dz.iter_mut().enumerate().take(self.order()) {
            let mut acc = self.b[i] * velocity_m_s;
            for (aij, zj) in self.a.row(i).iter().zip(z) {
                acc += aij * zj;
            }
            *out = acc;
        }
    }

    /// μ = C z + D v from a slice of states, allocation-free, summed as
    /// D v + Σ_i C_i z_i, i ascending.
    pub fn output_slice(&self, z: &[f64], velocity_m_s: f64) -> f64 {
        let mut acc = self.d * velocity_m_s;
        for (ci, zi) in self.c.iter().zip(z) {
            acc += ci * zi;
        }
        acc
    }

    /// Poles (eigenvalues of A).
    pub fn poles(&self) -> Vec<Complex<f64>> {
        self.a.complex_eigenvalues().iter().copied().collect()
    }

    /// The modulus of the fastest pole (rad/s), which bounds an explicit integrator's step.
    pub fn fastest_pole_rad_s(&self) -> f64 {
        self.poles().iter().map(|p| p.norm()).fold(0.0, f64::max)
    }

    /// The largest step at which classical RK4 keeps every pole p inside a `margin` (< 1)
    /// of its stability region along p's ray: `margin`·r(arg p)/|p|, where r(φ) is where
    /// |R(r·e^{iφ})| first exceeds 1, R(z) = 1 + z + z²/2 + z³/6 + z⁴/24 (r = 2.785 on the
    /// negative real axis, 2.73 at 137°). Infinite without poles.
    pub fn rk4_stable_dt_s(&self, margin: f64) -> f64 {
        self.poles()
            .iter()
            .filter(|p| p.norm() > 0.0)
            .map(|p| margin * rk4_stability_radius(p.arg()) / p.norm())
            .fold(f64::INFINITY, f64::min)
    }

    /// The same model in real modal form: A block-diagonal, a 1×1 block [p] per real pole
    /// and a 2×2 block [[σ, ω], [−ω, σ]] per pair σ ± iω, by the change of state z = T z_m
    /// whose columns are the eigenvectors (real and imaginary parts of one of each pair).
    /// Its derivative costs O(n) instead of O(n²). `None` when the poles are not distinct
    /// enough for a well-conditioned T (cond > 1e8) or the response moved by more than
    /// 1e-9 of its largest value over 0.01–100 rad/s: the caller keeps this one.
    pub fn to_modal(&self) -> Option<StateSpace> {
        let n = self.order();
        if n == 0 || self.is_block_diagonal() {
            return None;
        }
        let scale = self.a.amax();
        let tol = 1e-9 * scale.max(f64::MIN_POSITIVE);
        let mut poles = self.poles();
        // Pairs first by descending imaginary part, then real poles; one of each pair.
        poles.sort_by(|x, y| y.im.total_cmp(&x.im).then(y.re.total_cmp(&x.re)));
        let pairs: Vec<Complex<f64>> = poles.iter().copied().filter(|p| p.im > tol).collect();
        let reals: Vec<f64> = poles
            .iter()
            .filter(|p| p.im.abs() <= tol)
            .map(|p| p.re)
            .collect();
        if 2 * pairs.len() + reals.len() != n {
            return None;
        }
        let ac = self.a.map(|x| Complex::new(x, 0.0));
        let null_vector = |p: Complex<f64>| -> Option<DVector<Complex<f64>>> {
            let m = &ac - DMatrix::<Complex<f64>>::identity(n, n) * p;
            let svd = m.svd(false, true);
            let v_t = svd.v_t?;
            let k = svd.singular_values.imin();
            Some(v_t.row(k).adjoint())
        };
        let mut t = DMatrix::<f64>::zeros(n, n);
        let mut col = 0;
        for p in &pairs {
            let v = null_vector(*p)?;
            for i in 0..n {
                t[(i, col)] = v[i].re;
                t[(i, col + 1)] = v[i].im;
            }
            col += 2;
        }
        for p in &reals {
            let v = null_vector(Complex::new(*p, 0.0))?;
            // A real eigenvector up to a complex factor: turn its largest entry real.
            let big = v.iter().copied().fold(Complex::new(0.0, 0.0), |a, x| {
                if x.norm() > a.norm() {
                    x
                } else {
                    a
                }
            });
            let phase = big.conj() / big.norm();
            for i in 0..n {
                t[(i, col)] = (v[i] * phase).re;
            }
            col += 1;
        }
        let sv = t.clone().svd(false, false).singular_values;
        if !(sv.min() > 0.0 && sv.max() / sv.min() < 1e8) {
            return None;
        }
        let t_inv = t.clone().try_inverse()?;
        let mut a = &t_inv * &self.a * &t;
        let modal = StateSpace {
            a: DMatrix::zeros(n, n),
            b: &t_inv * &self.b,
            c: t.transpose() * &self.c,
            d: self.d,
        };
        let mut i = 0;
        let mut off_block = 0.0_f64;
        let mut blocks = DMatrix::<f64>::zeros(n, n);
        for _ in &pairs {
            blocks[(i, i)] = 0.5 * (a[(i, i)] + a[(i + 1, i + 1)]);
            blocks[(i + 1, i + 1)] = blocks[(i, i)];
            blocks[(i, i + 1)] = 0.5 * (a[(i, i + 1)] - a[(i + 1, i)]);
            blocks[(i + 1, i)] = -blocks[(i, i + 1)];
            for (r, c) in [(i, i), (i, i + 1), (i + 1, i), (i + 1, i + 1)] {
                off_block = off_block.max((a[(r, c)] - blocks[(r, c)]).abs());
                a[(r, c)] = 0.0;
            }
            i += 2;
        }
        for _ in &reals {
            blocks[(i, i)] = a[(i, i)];
            a[(i, i)] = 0.0;
            i += 1;
        }
        off_block = off_block.max(a.amax());
        if off_block.is_nan() || off_block > 1e-8 * scale {
            return None;
        }
        let modal = StateSpace { a: blocks, ..modal };
        if !modal.is_block_diagonal() {
            return None;
        }
        let mut worst = 0.0_f64;
        let mut largest = 0.0_f64;
        for k in 0..=80 {
            let w = 10f64.powf(-2.0 + 4.0 * f64::from(k) / 80.0);
            let (x, y) = (self.dynamic_response(w), modal.dynamic_response(w));
            worst = worst.max((x - y).norm());
            largest = largest.max(x.norm());
        }
        (worst <= 1e-9 * largest && worst.is_finite()).then_some(modal)
    }

    /// The 1×1 and 2×2 diagonal blocks of A when it is block-diagonal in the real modal
    /// form of [`StateSpace::to_modal`] (a 2×2 block [[σ, ω], [−ω, σ]] with ω ≠ 0), else
    /// `None`: (first state of the block, σ, ω) with ω = 0 for a 1×1 block.
    pub fn modal_blocks(&self) -> Option<Vec<(usize, f64, f64)>> {
        let n = self.order();
        let mut blocks = Vec::new();
        let mut i = 0;
        while i < n {
            let pair = i + 1 < n && self.a[(i, i + 1)] != 0.0;
            let width = if pair { 2 } else { 1 };
            if pair
                && (self.a[(i + 1, i)] != -self.a[(i, i + 1)]
                    || self.a[(i + 1, i + 1)] != self.a[(i, i)])
            {
                return None;
            }
            for r in 0..n {
                for c in i..i + width {
                    if (r < i || r >= i + width) && self.a[(r, c)] != 0.0 {
                        return None;
                    }
                }
            }
            if !pair && i + 1 < n && self.a[(i + 1, i)] != 0.0 {
                return None;
            }
            blocks.push((
                i,
                self.a[(i, i)],
                if pair { self.a[(i, i + 1)] } else { 0.0 },
            ));
            i += width;
        }
        Some(blocks)
    }

    fn is_block_diagonal(&self) -> bool {
        self.modal_blocks().is_some()
    }
}

/// A [`StateSpace`] discretised exactly for a fixed step with the velocity held constant
/// over the step (zero-order hold): z ← Φ z + Γ v, μ = C z + D v, where Φ and Γ come
/// together from the augmented matrix exponential exp([[A, B], [0, 0]]·Δt). It carries
/// its state, which starts at rest.
#[derive(Debug, Clone)]
pub struct DiscreteStateSpace {
    phi: DMatrix<f64>,
    gamma: DVector<f64>,
    c: DVector<f64>,
    d: f64,
    dt_s: f64,
    z: DVector<f64>,
    /// The state before the step being taken (scratch of [`Self::advance`]).
    scratch: DVector<f64>,
}

impl DiscreteStateSpace {
    /// Discretises `ss` for the step `dt_s`, with the state at rest.
    pub fn new(ss: &StateSpace, dt_s: f64) -> Self {
        let n = ss.order();
        // Augmented exponential [[A, B], [0, 0]]·dt gives Φ and Γ together.
        let mut m = DMatrix::<f64>::zeros(n + 1, n + 1);
        m.view_mut((0, 0), (n, n)).copy_from(&(&ss.a * dt_s));
        m.view_mut((0, n), (n, 1)).copy_from(&(&ss.b * dt_s));
        let e = m.exp();
        Self {
            phi: e.view((0, 0), (n, n)).into_owned(),
            gamma: e.view((0, n), (n, 1)).column(0).into_owned(),
            c: ss.c.clone(),
            d: ss.d,
            dt_s,
            z: DVector::zeros(n),
            scratch: DVector::zeros(n),
        }
    }

    /// The radiation memory force μ = C z + D v at the current state (the force on the
    /// body is −μ).
    pub fn output(&self, velocity: f64) -> f64 {
        self.c.dot(&self.z) + self.d * velocity
    }

    /// Advances the state by one step with the velocity held at `velocity`.
    pub fn advance(&mut self, velocity: f64) {
        // In place (no allocation): z ← Φ z, then z_i += Γ_i v, the same operations.
        std::mem::swap(&mut self.z, &mut self.scratch);
        if self.z.len() != self.scratch.len() {
            self.z = DVector::zeros(self.scratch.len());
        }
        self.z.gemv(1.0, &self.phi, &self.scratch, 0.0);
        for (zi, gi) in self.z.iter_mut().zip(self.gamma.iter()) {
            *zi += gi * velocity;
        }
    }

    /// The state z.
    pub fn state(&self) -> &DVector<f64> {
        &self.z
    }

    /// Sets the state z (its length must be the order).
    pub fn set_state(&mut self, z: DVector<f64>) {
        self.z = z;
    }

    /// The step the model was discretised for.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// Model order.
    pub fn order(&self) -> usize {
        self.z.len()
    }
}

/// Relative RMS misfits of a state-space model against the table over its band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitError {
    /// ‖B̂ − B‖₂ / ‖B‖₂.
    pub damping: f64,
    /// ‖Â − (A − A∞)‖₂ / ‖A − A∞‖₂.
    pub added_mass: f64,
}

impl FitError {
    /// The larger of the two.
    pub fn worst(&self) -> f64 {
        self.damping.max(self.added_mass)
    }
}

/// The result of fitting one mode.
#[derive(Debug, Clone)]
pub struct RadiationFit {
    /// The chosen model.
    pub state_space: StateSpace,
    /// Its misfit.
    pub error: FitError,
    /// Whether it meets the tolerance asked for.
    pub meets_tolerance: bool,
    /// The sampled kernel the model was realised from.
    pub kernel: Kernel,
    /// Share of ∫B dω in the extrapolated tail.
    pub tail_fraction: f64,
    /// A(∞) the time-domain model uses with this state space (fitted over the band).
    pub added_mass_inf_time_domain: f64,
    /// A(∞) of the database.
    pub added_mass_inf_bem: f64,
}

/// Fits the instantaneous damping D (≥ 0) and the time-domain A(∞) of a model to the
/// band by least squares, and returns the model's misfit and that A(∞).
pub fn fit_error(
    ss: &mut StateSpace,
    omega_rad_s: &[f64],
    damping: &[f64],
    added_mass: &[f64],
    added_mass_inf: f64,
) -> (FitError, f64) {
    let responses: Vec<Option<Complex<f64>>> = omega_rad_s
        .iter()
        .map(|&w| (w > 0.0).then(|| ss.dynamic_response(w)))
        .collect();
    let (mut sum_a, mut sum_d, mut count) = (0.0, 0.0, 0.0);
    for (((k, &w), &a), &b) in responses
        .iter()
        .zip(omega_rad_s)
        .zip(added_mass)
        .zip(damping)
    {
        if let Some(k) = k {
            sum_a += a - k.im / w;
            sum_d += b - k.re;
            count += 1.0;
        }
    }
    let a_inf_td = if count > 0.0 {
        sum_a / count
    } else {
        added_mass_inf
    };
    ss.d = if count > 0.0 {
        (sum_d / count).max(0.0)
    } else {
        0.0
    };
    let (mut eb, mut nb, mut ea, mut na) = (0.0, 0.0, 0.0, 0.0);
    for (((k, &w), &b), &a) in responses
        .iter()
        .zip(omega_rad_s)
        .zip(damping)
        .zip(added_mass)
    {
        let Some(k) = k else {
            continue;
        };
        let a_fit = a_inf_td + k.im / w;
        eb += (k.re + ss.d - b).powi(2);
        nb += b * b;
        ea += (a_fit - a).powi(2);
        na += (a - added_mass_inf).powi(2);
    }
    let rel = |e: f64, n: f64| {
        if n > 0.0 {
            (e / n).sqrt()
        } else if e > 0.0 {
            f64::INFINITY
        } else {
            0.0
        }
    };
    let out = FitError {
        damping: rel(eb, nb),
        added_mass: rel(ea, na),
    };
    if out.damping.is_nan() || out.added_mass.is_nan() || !a_inf_td.is_finite() {
        (
            FitError {
                damping: f64::INFINITY,
                added_mass: f64::INFINITY,
            },
            added_mass_inf,
        )
    } else {
        (out, a_inf_td)
    }
}

/// Largest order tried.
pub const MAX_ORDER: usize = 24;
/// No pole of a state-space model may be faster than this multiple of the last frequency.
pub const MAX_POLE_FACTOR: f64 = 20.0;
/// Default tolerance on the relative RMS misfit.
pub const DEFAULT_TOLERANCE: f64 = 0.02;
/// Largest Hankel dimension (the kernel is resampled to fit).
const MAX_HANKEL: usize = 300;

/// Fits a state-space model to one mode of a database (or any other table).
pub fn fit_mode<T: RadiationTable + ?Sized>(table: &T, dof: Dof, tolerance: f64) -> RadiationFit {
    table.mode_table(dof).fit(tolerance)
}

impl ModeTable<'_> {
    /// Fits a state-space model to the table (see [`fit`]).
    pub fn fit(&self, tolerance: f64) -> RadiationFit {
        fit(
            self.omega_rad_s,
            &self.damping,
            &self.added_mass,
            self.added_mass_inf,
            tolerance,
        )
    }

    /// Estimates A(∞) from Ogilvie's relation (see [`estimate_added_mass_inf`]); the
    /// table's own `added_mass_inf` is not used.
    pub fn estimate_added_mass_inf(&self) -> f64 {
        let b = &self.damping;
        let a = &self.added_mass;
        let w = self.omega_rad_s;
        let dt = 0.2 / w.last().copied().unwrap_or(0.0).max(1e-3);
        let kernel = kernel_for(w, b, dt);
        let start = w.len() / 2;
        let mut acc = 0.0;
        let mut count = 0.0;
        for k in start..w.len() {
            let om = w[k];
            let s: f64 = kernel
                .values
                .iter()
                .enumerate()
                .map(|(j, kv)| {
                    let t = j as f64 * dt;
                    let wt = if j == 0 || j + 1 == kernel.values.len() {
                        0.5
                    } else {
                        1.0
                    };
                    wt * kv * (om * t).sin()
                })
                .sum::<f64>()
                * dt;
            acc += a[k] + s / om;
            count += 1.0;
        }
        if count > 0.0 {
            acc / count
        } else {
            a.last().copied().unwrap_or(0.0)
        }
    }

    /// How well A(ω) agrees with B(ω) through a sampled kernel (see
    /// [`kernel_consistency`]).
    pub fn kernel_consistency(&self, kernel: &Kernel) -> f64 {
        let a = &self.added_mass;
        let implied: Vec<f64> = self
            .omega_rad_s
            .iter()
            .map(|&w| kernel_added_mass(kernel, w))
            .collect();
        let c = a.iter().zip(&implied).map(|(x, y)| x - y).sum::<f64>() / a.len().max(1) as f64;
        let (mut e, mut n) = (0.0, 0.0);
        for (ak, im) in a.iter().zip(&implied) {
            e += (c + im - ak).powi(2);
            n += (ak - self.added_mass_inf).powi(2);
        }
        if n > 0.0 {
            (e / n).sqrt()
        } else {
            0.0
        }
    }
}

/// Fits a state-space model to a damping / added-mass table.
pub fn fit(
    omega_rad_s: &[f64],
    damping: &[f64],
    added_mass: &[f64],
    added_mass_inf: f64,
    tolerance: f64,
) -> RadiationFit {
    let w_max = omega_rad_s.last().copied().unwrap_or(1.0);
    let tail = tail_fraction(omega_rad_s, damping);
    // Sampling: fine enough that the bilinear warp is < 1 % at the top of the band…
    let mut dt = 0.2 / w_max;
    let mut kernel = kernel_for(omega_rad_s, damping, dt);
    // …but coarse enough that the Hankel matrix stays small.
    if kernel.values.len() > 2 * MAX_HANKEL + 2 {
        let factor = (kernel.values.len() as f64 / (2 * MAX_HANKEL + 2) as f64).ceil();
        dt *= factor;
        kernel = kernel_for(omega_rad_s, damping, dt);
    }
    let h: Vec<f64> = kernel.values.iter().map(|k| k * dt).collect();
    let n = ((h.len() - 2) / 2).clamp(1, MAX_HANKEL);
    let hankel = DMatrix::<f64>::from_fn(n, n, |r, c| h.get(r + c + 1).copied().unwrap_or(0.0));
    let shifted = DMatrix::<f64>::from_fn(n, n, |r, c| h.get(r + c + 2).copied().unwrap_or(0.0));
    let svd = hankel.svd(true, true);
    let finish = |ss: StateSpace, meets: bool, kernel: Kernel| {
        // The chosen model in modal form, whose derivative costs O(n): the same response
        // to 1e-9 (checked), so the same fit error.
        let mut ss = ss.to_modal().unwrap_or(ss);
        let (error, a_td) = fit_error(&mut ss, omega_rad_s, damping, added_mass, added_mass_inf);
        RadiationFit {
            state_space: ss,
            error,
            meets_tolerance: meets && error.worst() <= tolerance,
            kernel,
            tail_fraction: tail,
            added_mass_inf_time_domain: a_td,
            added_mass_inf_bem: added_mass_inf,
        }
    };
    let empty = StateSpace {
        a: DMatrix::from_element(1, 1, -1.0),
        b: DVector::zeros(1),
        c: DVector::zeros(1),
        d: 0.0,
    };
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return finish(empty, false, kernel);
    };
    let sigma = svd.singular_values;
    let mut best: Option<(StateSpace, f64)> = None;
    let max_order = MAX_ORDER.min(n);
    for order in 1..=max_order {
        if sigma[order - 1] <= sigma[0] * 1e-13 {
            break;
        }
        let Some(mut ss) = realise(&u, &v_t, &sigma, &shifted, order, dt) else {
            continue;
        };
        let poles = ss.poles();
        let stable = poles
            .iter()
            .all(|p| p.re < 0.0 && p.norm() < MAX_POLE_FACTOR * w_max && p.re.is_finite());
        if !stable {
            continue;
        }
        let (err, _) = fit_error(&mut ss, omega_rad_s, damping, added_mass, added_mass_inf);
        if err.worst() <= tolerance {
            return finish(ss, true, kernel);
        }
        if best.as_ref().is_none_or(|(_, e)| err.worst() < *e) {
            best = Some((ss, err.worst()));
        }
    }
    match best {
        Some((ss, _)) => finish(ss, false, kernel),
        None => finish(empty, false, kernel),
    }
}

/// Kung's realisation of order `r` and its bilinear map to continuous time.
fn realise(
    u: &DMatrix<f64>,
    v_t: &DMatrix<f64>,
    sigma: &DVector<f64>,
    shifted: &DMatrix<f64>,
    r: usize,
    dt: f64,
) -> Option<StateSpace> {
    let s_inv_sqrt =
        DMatrix::<f64>::from_diagonal(&DVector::from_fn(r, |i, _| 1.0 / sigma[i].sqrt()));
    let s_sqrt = DMatrix::<f64>::from_diagonal(&DVector::from_fn(r, |i, _| sigma[i].sqrt()));
    let u_r = u.columns(0, r);
    let v_r = v_t.rows(0, r).transpose();
    let ad = &s_inv_sqrt * u_r.transpose() * shifted * &v_r * &s_inv_sqrt;
    let ob = u_r * &s_sqrt; // n × r
    let ct = &s_sqrt * v_r.transpose(); // r × n
    let bd = ct.column(0).into_owned();
    let cd = ob.row(0).transpose().into_owned();
    // Bilinear (Tustin) map: A = (2/T)(Ad+I)⁻¹(Ad−I), B = (2/T)(Ad+I)⁻¹Bd, C = 2(Ad+I)⁻ᵀCd.
    let eye = DMatrix::<f64>::identity(r, r);
    let m_inv = (&ad + &eye).try_inverse()?;
    let a = (&m_inv * (&ad - &eye)) * (2.0 / dt);
    let b = (&m_inv * bd) * (2.0 / dt);
    let c = (m_inv.transpose() * cd) * 2.0;
    if a.iter()
        .chain(b.iter())
        .chain(c.iter())
        .any(|x| !x.is_finite())
    {
        return None;
    }
    Some(StateSpace { a, b, c, d: 0.0 })
}

/// Estimates A(∞) of one mode from Ogilvie's relation
/// A(∞) = A(ω) + (1/ω)∫₀^∞ K(t) sin(ωt) dt, averaged over the upper half of the table.
pub fn estimate_added_mass_inf<T: RadiationTable + ?Sized>(table: &T, dof: Dof) -> f64 {
    table.mode_table(dof).estimate_added_mass_inf()
}

/// The radiation memory integral by direct convolution of the sampled kernel with the
/// velocity history (trapezoid rule), the reference the state-space model is checked
/// against. Velocities must be pushed at the kernel's spacing.
#[derive(Debug, Clone)]
pub struct Convolution {
    kernel: Kernel,
    history: std::collections::VecDeque<f64>,
}

impl Convolution {
    /// A convolution with no history (the body was at rest).
    pub fn new(kernel: Kernel) -> Self {
        let cap = kernel.values.len();
        Self {
            kernel,
            history: std::collections::VecDeque::with_capacity(cap),
        }
    }

    /// Pushes the velocity at the next sample time and returns μ = ∫₀^t K(τ) ẋ(t−τ) dτ.
    pub fn push(&mut self, velocity: f64) -> f64 {
        if self.history.len() == self.kernel.values.len() {
            self.history.pop_back();
        }
        self.history.push_front(velocity);
        let n = self.history.len();
        let mut acc = 0.0;
        for (j, v) in self.history.iter().enumerate() {
            let w = if j == 0 || j + 1 == n { 0.5 } else { 1.0 };
            acc += w * self.kernel.values[j] * v;
        }
        acc * self.kernel.dt_s
    }
}

/// A(ω) − A(∞) implied by a sampled kernel: −(1/ω)∫₀^∞ K(t) sin(ωt) dt (trapezoid).
pub fn kernel_added_mass(kernel: &Kernel, omega_rad_s: f64) -> f64 {
    let n = kernel.values.len();
    let s: f64 = kernel
        .values
        .iter()
        .enumerate()
        .map(|(j, kv)| {
            let w = if j == 0 || j + 1 == n { 0.5 } else { 1.0 };
            w * kv * (omega_rad_s * j as f64 * kernel.dt_s).sin()
        })
        .sum::<f64>()
        * kernel.dt_s;
    -s / omega_rad_s
}

/// How well the table's A(ω) agrees with its own B(ω) through the sampled kernel
/// (Kramers–Kronig): the relative RMS difference over the band between A(ω) and
/// c + [A(ω) − A(∞) implied by K], with the constant c fitted, normalised like
/// [`FitError::added_mass`]. A state-space model of this kernel cannot fit A much better.
pub fn kernel_consistency<T: RadiationTable + ?Sized>(table: &T, dof: Dof, kernel: &Kernel) -> f64 {
    table.mode_table(dof).kernel_consistency(kernel)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A damped oscillator (ω₀ = 3 rad/s, ζ = 0.2) beside a real pole at −1.5 rad/s, with a
    /// direct term.
    fn test_system() -> StateSpace {
        let (w0, zeta) = (3.0, 0.2);
        StateSpace {
            a: DMatrix::from_row_slice(
                3,
                3,
                &[
                    0.0,
                    1.0,
                    0.0,
                    -w0 * w0,
                    -2.0 * zeta * w0,
                    0.0,
                    0.0,
                    0.0,
                    -1.5,
                ],
            ),
            b: DVector::from_vec(vec![0.0, 1.0, 2.0]),
            c: DVector::from_vec(vec![4.0, 0.5, -1.0]),
            d: 0.3,
        }
    }

    /// One RK4 step of ż = A z + B v with v constant.
    fn rk4_step(ss: &StateSpace, z: &DVector<f64>, v: f64, h: f64) -> DVector<f64> {
        let k1 = ss.derivative(z, v);
        let k2 = ss.derivative(&(z + &k1 * (h / 2.0)), v);
        let k3 = ss.derivative(&(z + &k2 * (h / 2.0)), v);
        let k4 = ss.derivative(&(z + &k3 * h), v);
        z + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
    }

    #[test]
    fn the_modal_form_has_block_diagonal_a_and_the_same_response() {
        let ss = test_system();
        assert!(
            ss.modal_blocks().is_none(),
            "the companion form is not modal"
        );
        let m = ss.to_modal().unwrap();
        let blocks = m.modal_blocks().unwrap();
        // One pair −0.6 ± i·2.939 and the real pole −1.5.
        assert_eq!(blocks.len(), 2);
        let (w0, zeta) = (3.0_f64, 0.2_f64);
        let (i, sigma, omega) = blocks[0];
        assert_eq!(i, 0);
        assert!((sigma + zeta * w0).abs() < 1e-12, "{sigma}");
        assert!(
            (omega.abs() - w0 * (1.0 - zeta * zeta).sqrt()).abs() < 1e-12,
            "{omega}"
        );
        assert_eq!(blocks[1].0, 2);
        assert!((blocks[1].1 + 1.5).abs() < 1e-12 && blocks[1].2 == 0.0);
        for w in [0.01, 0.3, 1.0, 2.9, 10.0, 300.0] {
            let (x, y) = (ss.frequency_response(w), m.frequency_response(w));
            assert!(
                (x - y).norm() <= 1e-12 * x.norm().max(1.0),
                "{w}: {x} vs {y}"
            );
        }
        // The same step response in time.
        let (mut z, mut zm) = (DVector::zeros(3), DVector::zeros(3));
        for _ in 0..400 {
            z = rk4_step(&ss, &z, 1.0, 0.01);
            zm = rk4_step(&m, &zm, 1.0, 0.01);
            let (x, y) = (ss.output(&z, 1.0), m.output(&zm, 1.0));
            assert!((x - y).abs() < 1e-10 * x.abs().max(1.0), "{x} vs {y}");
        }
        // Already modal: nothing to do.
        assert!(m.to_modal().is_none());
    }

    #[test]
    fn a_defective_matrix_stays_as_it_is() {
        // A double pole with one eigenvector (a Jordan block) has no modal form.
        let ss = StateSpace {
            a: DMatrix::from_row_slice(2, 2, &[-1.0, 1.0, 0.0, -1.0]),
            b: DVector::from_vec(vec![0.0, 1.0]),
            c: DVector::from_vec(vec![1.0, 0.0]),
            d: 0.0,
        };
        assert!(ss.to_modal().is_none());
    }

    #[test]
    fn discrete_step_response_matches_fine_rk4_of_the_continuous_model() {
        let ss = test_system();
        let dt = 0.05;
        let substeps = 200;
        let mut discrete = DiscreteStateSpace::new(&ss, dt);
        assert_eq!(discrete.order(), 3);
        assert_eq!(discrete.dt_s(), dt);
        let mut z = DVector::zeros(3);
        let velocity = 1.0;
        let mut worst: f64 = 0.0;
        let mut peak: f64 = 0.0;
        for _ in 0..200 {
            // The hold is exact for a step input: both must agree at every sample.
            let mu_discrete = discrete.output(velocity);
            let mu_continuous = ss.output(&z, velocity);
            worst = worst.max((mu_discrete - mu_continuous).abs());
            peak = peak.max(mu_continuous.abs());
            discrete.advance(velocity);
            for _ in 0..substeps {
                z = rk4_step(&ss, &z, velocity, dt / substeps as f64);
            }
            let dz = (discrete.state() - &z).norm();
            assert!(dz <= 1e-10 * z.norm().max(1.0), "state off by {dz}");
        }
        assert!(worst <= 1e-10 * peak, "output off by {worst} (peak {peak})");
        // After 10 s the step response has settled to the DC gain D − C A⁻¹ B.
        let a_inv = ss.a.clone().try_inverse().unwrap();
        let dc = ss.d - ss.c.dot(&(a_inv * &ss.b));
        assert!((discrete.output(velocity) - dc).abs() < 1e-3 * dc.abs());
    }

    /// RK4's stability region where it is known in closed form: 2.785 29 on the negative
    /// real axis (the real root of 1 − r + r²/2 − r³/6 + r⁴/24 = 1), 2√2 on the
    /// imaginary axis (|R(iy)|² = 1 − y⁶/72 + y⁸/576); and a step just inside the bound
    /// keeps a pole's amplification ≤ 1, just outside it does not.
    #[test]
    fn rk4_stability_radius_is_the_regions_edge() {
        let real = rk4_stability_radius(std::f64::consts::PI);
        assert!((real - 2.785_293_563_405_282).abs() < 1e-8, "{real}");
        let imag = rk4_stability_radius(std::f64::consts::FRAC_PI_2);
        assert!((imag - 8f64.sqrt()).abs() < 1e-8, "{imag}");
        // A right-half-plane ray is never stable.
        assert_eq!(rk4_stability_radius(0.3), 0.0);
        let amplification = |z: Complex<f64>| {
            (Complex::new(1.0, 0.0) + z + z * z / 2.0 + z * z * z / 6.0 + z * z * z * z / 24.0)
                .norm()
        };
        let p = Complex::new(-93.138_945_818_420_13, 85.494_425_549_308_72);
        let h = rk4_stability_radius(p.arg()) / p.norm();
        assert!(amplification(p * (h * (1.0 - 1e-6))) <= 1.0);
        assert!(amplification(p * (h * (1.0 + 1e-6))) > 1.0);
    }

    #[test]
    fn discrete_state_can_be_reset() {
        let ss = test_system();
        let mut discrete = DiscreteStateSpace::new(&ss, 0.01);
        discrete.advance(2.0);
        assert!(discrete.state().norm() > 0.0);
        discrete.set_state(DVector::zeros(3));
        assert_eq!(discrete.output(1.0), ss.d);
    }

    #[test]
    fn slice_forms_agree_with_the_matrix_forms() {
        let ss = test_system();
        let z = DVector::from_vec(vec![0.3, -1.2, 0.7]);
        let v = 0.8;
        let mut dz = [0.0; 3];
        ss.derivative_slice(z.as_slice(), v, &mut dz);
        let reference = &ss.a * &z + &ss.b * v;
        for (x, y) in dz.iter().zip(reference.iter()) {
            assert!((x - y).abs() < 1e-12, "{x} vs {y}");
        }
        let mu = ss.output_slice(z.as_slice(), v);
        assert!((mu - (ss.c.dot(&z) + ss.d * v)).abs() < 1e-12);
        assert!((ss.fastest_pole_rad_s() - 3.0).abs() < 1e-9);
    }

    #[test]
    fn mode_table_fit_matches_the_free_function() {
        let omega: Vec<f64> = (1..=40).map(|k| 0.25 * k as f64).collect();
        let damping: Vec<f64> = omega
            .iter()
            .map(|w| 50.0 * w * w * (-0.5 * w * w).exp())
            .collect();
        let added_mass: Vec<f64> = omega.iter().map(|w| 100.0 + 20.0 / (1.0 + w * w)).collect();
        let table = ModeTable {
            omega_rad_s: &omega,
            damping: damping.clone(),
            added_mass: added_mass.clone(),
            added_mass_inf: 100.0,
        };
        let a = table.fit(0.05);
        let b = fit(&omega, &damping, &added_mass, 100.0, 0.05);
        assert_eq!(a.state_space.order(), b.state_space.order());
        assert_eq!(a.error.worst(), b.error.worst());
    }
}
