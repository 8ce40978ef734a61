//! The wave input of the filter: the scenario's wave components (their frequencies) with
//! amplitudes and phases identified from the measured elevation.
//!
//! The elevation at the buoy is η(t) = r(t)·Σᵢ (aᵢ cos ωᵢt + bᵢ sin ωᵢt), r the
//! scenario's start-up ramp, ωᵢ the scenario's components. The 2N coefficients are the
//! state of a linear Kalman filter with a prior from the scenario's spectrum (aᵢ, bᵢ
//! independent, zero mean, variance Aᵢ²/2 with Aᵢ the component's amplitude: a random
//! phase), a random walk that lets the estimate forget data older than about
//! `memory_s` (each update adds Δt/memory_s of the prior variance), and the gauge's
//! noise. Each measured sample is one scalar update, O(N²). The excitation the twin
//! applies is the BEM excitation of these components (the model's own path), made from
//! data up to `delay_s` after the instant it is applied at: the excitation's impulse
//! response is not causal in the elevation at the buoy, so the filter runs that far
//! behind the measurements.

use nalgebra::{DMatrix, DVector};

use crate::waves::WaveField;

/// Identifies the wave's component amplitudes and phases from elevation samples.
#[derive(Debug, Clone)]
pub struct WaveIdentifier {
    omega_rad_s: Vec<f64>,
    prior_var_m2: Vec<f64>,
    ramp: WaveField,
    mean: DVector<f64>,
    cov: DMatrix<f64>,
    noise_var_m2: f64,
    memory_s: f64,
    last_time_s: Option<f64>,
    updates: u64,
}

impl WaveIdentifier {
    /// An identifier of `wave`'s components (their frequencies and, as the prior's
    /// scale, their amplitudes), with a gauge of noise `noise_m` and a memory of
    /// `memory_s`.
    pub fn new(wave: &WaveField, noise_m: f64, memory_s: f64) -> Self {
        let n = wave.components.len();
        let omega_rad_s: Vec<f64> = wave.components.iter().map(|c| c.omega_rad_s).collect();
        let prior_var_m2: Vec<f64> = wave
            .components
            .iter()
            .map(|c| 0.5 * c.amplitude_m * c.amplitude_m)
            .collect();
        let mut cov = DMatrix::zeros(2 * n, 2 * n);
        for (i, v) in prior_var_m2.iter().enumerate() {
            cov[(2 * i, 2 * i)] = *v;
            cov[(2 * i + 1, 2 * i + 1)] = *v;
        }
        let ramp = WaveField {
            components: Vec::new(),
            ..wave.clone()
        };
        Self {
            omega_rad_s,
            prior_var_m2,
            ramp,
            mean: DVector::zeros(2 * n),
            cov,
            noise_var_m2: noise_m * noise_m,
            memory_s,
            last_time_s: None,
            updates: 0,
        }
    }

    /// The regressor at `t_s`.
    fn regressor(&self, t_s: f64) -> DVector<f64> {
        let r = self.ramp.ramp(t_s);
        let mut h = DVector::zeros(2 * self.omega_rad_s.len());
        for (i, w) in self.omega_rad_s.iter().enumerate() {
            let (s, c) = (w * t_s).sin_cos();
            h[2 * i] = r * c;
            h[2 * i + 1] = r * s;
        }
        h
    }

    /// Takes one measured elevation.
    pub fn update(&mut self, t_s: f64, elevation_m: f64) {
        if let Some(t0) = self.last_time_s {
            let frac = ((t_s - t0) / self.memory_s).max(0.0);
            for (i, v) in self.prior_var_m2.iter().enumerate() {
                self.cov[(2 * i, 2 * i)] += frac * v;
                self.cov[(2 * i + 1, 2 * i + 1)] += frac * v;
            }
        }
        self.last_time_s = Some(t_s);
        let h = self.regressor(t_s);
        if h.iter().all(|x| *x == 0.0) {
            return;
        }
        let ph = &self.cov * &h;
        let s = h.dot(&ph) + self.noise_var_m2;
        let innovation = elevation_m - h.dot(&self.mean);
        self.mean.axpy(innovation / s, &ph, 1.0);
        self.cov.ger(-1.0 / s, &ph, &ph, 1.0);
        self.updates += 1;
    }

    /// The identified elevation at `t_s` (ramp included).
    pub fn elevation_m(&self, t_s: f64) -> f64 {
        self.regressor(t_s).dot(&self.mean)
    }

    /// The identified amplitudes and phases of the components, a cos(ωt + φ) =
    /// a_c cos ωt + a_s sin ωt: a = √(a_c² + a_s²), φ = atan2(−a_s, a_c).
    pub fn amplitudes_phases(&self) -> (Vec<f64>, Vec<f64>) {
        let n = self.omega_rad_s.len();
        let mut amp = Vec::with_capacity(n);
        let mut phase = Vec::with_capacity(n);
        for i in 0..n {
            let (c, s) = (self.mean[2 * i], self.mean[2 * i + 1]);
            amp.push(c.hypot(s));
            phase.push((-s).atan2(c));
        }
        (amp, phase)
    }

    /// Elevation samples taken.
    pub fn updates(&self) -> u64 {
        self.updates
    }
}
