//! The follower: the unscented Kalman filter over the lumped model, its fault test and
//! its forecasts (see the module's page, [`crate::follow`]).

use std::collections::VecDeque;

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::ukf::{chi_square_one_upper, chi_square_upper, cross, moments, sigma_points};
use super::wave::WaveIdentifier;
use super::{
    Alarm, Channel, FollowConfig, FollowError, ForecastScore, ForecastScores, InnovationStats,
    Measured, ParameterEstimate, Prior, Result, Summary, WindowRecord,
};
use crate::hydro::force::{HEAVE, SURGE};
use crate::lumped::{idx, Lumped};
use crate::model::Model;
use crate::pto::{BrakeLaw, PtoModel};
use crate::setup::Setup;

/// Dynamic states before the radiation states: position, velocity, flywheel speed.
const DYN: usize = 3;

/// A flywheel speed below which the output counts as at rest for the brake torque's
/// prediction, rad/s (the Stribeck law's decay c_vt = 10 s/rad halves its excess torque
/// over 0.07 rad/s).
const REST_BAND_RAD_S: f64 = 0.05;

/// One filter step's output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// Time, s.
    pub time_s: f64,
    /// Measured channels used in this step (by [`Channel::ALL`]'s order).
    pub measured: [Option<f64>; 3],
    /// The predicted measurement (before the update) of every channel.
    pub predicted: [f64; 3],
    /// Its σ with the sensor noise (√S).
    pub predicted_sigma: [f64; 3],
    /// Innovations of the channels used.
    pub innovation: [Option<f64>; 3],
    /// Their normalized innovations squared.
    pub nis: [Option<f64>; 3],
    /// Estimated position m, velocity m/s, flywheel speed rad/s.
    pub state: [f64; 3],
    /// Their σ.
    pub state_sigma: [f64; 3],
    /// Estimated parameters.
    pub parameters: Vec<ParameterEstimate>,
    /// The identified elevation at the buoy, m.
    pub wave_elevation_m: f64,
    /// The measured one (when a sample fell on this step).
    pub measured_wave_elevation_m: Option<f64>,
    /// The excitation force along the shaft from the identified wave, N.
    pub excitation_force_n: f64,
    /// The estimated generated power T_u(θ̇)·θ̇, W.
    pub generated_power_w: f64,
    /// The estimated unmodelled force on the buoy and its σ, N.
    pub unmodelled_force_n: [f64; 2],
}

#[derive(Debug, Clone)]
struct ParamMap {
    prior: Prior,
    lo: f64,
    hi: f64,
    /// The prior σ of the logit coordinate.
    sigma_u: f64,
    /// The prior mean of the logit coordinate.
    mean_u: f64,
}

impl ParamMap {
    fn value(&self, u: f64) -> f64 {
        self.lo + (self.hi - self.lo) / (1.0 + (-u).exp())
    }
    fn slope(&self, u: f64) -> f64 {
        let p = self.value(u);
        (p - self.lo) * (self.hi - p) / (self.hi - self.lo)
    }
    fn coordinate(&self, p: f64) -> f64 {
        ((p - self.lo) / (self.hi - p)).ln()
    }
}

#[derive(Debug, Clone)]
struct Forecast {
    start_s: f64,
    /// (position m, generated power W) per step after the start.
    points: Vec<(f64, f64)>,
}

#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    n: usize,
    sq: f64,
    nis: f64,
}

#[derive(Debug, Clone, Copy, Default)]
struct ScoreSums {
    n: usize,
    err2: f64,
    meas2: f64,
}

impl ScoreSums {
    fn add(&mut self, forecast: f64, measured: f64) {
        self.n += 1;
        self.err2 += (forecast - measured).powi(2);
        self.meas2 += measured * measured;
    }
    fn score(&self) -> ForecastScore {
        let n = self.n.max(1) as f64;
        ForecastScore {
            rms_error: (self.err2 / n).sqrt(),
            rms_measured: (self.meas2 / n).sqrt(),
            points: self.n,
        }
    }
}

/// The alarm window's accumulators.
#[derive(Debug, Clone)]
struct Window {
    index: i64,
    start_s: f64,
    nis: [Sums; 3],
    /// Per parameter and channel: Σ Hν/S and Σ H²/S.
    attribution: Vec<[(f64, f64); 3]>,
}

/// Follows a rig from its measured samples.
#[derive(Debug)]
pub struct Follower {
    config: FollowConfig,
    dt_s: f64,
    n_rad: usize,
    nx: usize,
    params: Vec<ParamMap>,
    models: Vec<Lumped>,
    brake: BrakeLaw,
    mean: DVector<f64>,
    cov: DMatrix<f64>,
    /// Per step.
    q_diag: DVector<f64>,
    force_decay: f64,
    wave: WaveIdentifier,
    next_refit_s: f64,
    wave_started: bool,
    pending: VecDeque<Measured>,
    latest_s: f64,
    steps: u64,
    last_used_s: [f64; 3],
    last_elevation_s: f64,
    stats: [Sums; 3],
    wave_fit: Sums,
    window: Option<Window>,
    alarms: Vec<Alarm>,
    windows: Vec<WindowRecord>,
    forecasts: VecDeque<Forecast>,
    next_forecast_s: f64,
    forecasts_made: usize,
    score_position: ScoreSums,
    score_power: ScoreSums,
    initialized: bool,
    threads: usize,
}

/// Sets a model's parameters (the logit coordinates after the unmodelled force) and
/// dynamic state from a state vector.
fn load_model(params: &[ParamMap], n_rad: usize, m: &mut Lumped, x: &[f64]) -> Result<()> {
    let p0 = DYN + n_rad + 1;
    for (j, p) in params.iter().enumerate() {
        m.set_parameter(p.prior.parameter, p.value(x[p0 + j]))?;
    }
    m.set_continuous_state(x[0], x[1], x[2], &x[DYN..DYN + n_rad])?;
    let mut a = m.actuators();
    a.buoy_force_n = x[DYN + n_rad];
    m.set_actuators(&a)?;
    Ok(())
}

/// Steps every sigma point (a column of `pts`) through its own model, in `threads`
/// contiguous chunks: each column's result depends on that column alone, so the bits
/// are the same whatever the threads.
fn propagate(
    models: &mut [Lumped],
    pts: &mut DMatrix<f64>,
    params: &[ParamMap],
    n_rad: usize,
    force_decay: f64,
    threads: usize,
) -> Result<()> {
    let nx = pts.nrows();
    let one = |m: &mut Lumped, col: &mut [f64]| -> Result<()> {
        load_model(params, n_rad, m, col)?;
        m.step()?;
        let y = &m.state.y;
        col[0] = y[idx::POSITION];
        col[1] = y[idx::VELOCITY];
        col[2] = y[idx::FLYWHEEL_SPEED];
        col[DYN..DYN + n_rad].copy_from_slice(&y[idx::RADIATION..idx::RADIATION + n_rad]);
        col[DYN + n_rad] *= force_decay;
        Ok(())
    };
    // Column-major storage: column i is data[i·nx .. (i+1)·nx].
    let data = pts.as_mut_slice();
    let n = models.len();
    let chunk = n.div_ceil(threads.max(1));
    if threads <= 1 || n < 2 {
        for (m, col) in models.iter_mut().zip(data.chunks_mut(nx)) {
            one(m, col)?;
        }
        return Ok(());
    }
    std::thread::scope(|s| {
        let handles: Vec<_> = models
            .chunks_mut(chunk)
            .zip(data.chunks_mut(chunk * nx))
            .map(|(ms, cols)| {
                s.spawn(move || -> Result<()> {
                    for (m, col) in ms.iter_mut().zip(cols.chunks_mut(nx)) {
                        one(m, col)?;
                    }
                    Ok(())
                })
            })
            .collect();
        let mut out = Ok(());
        for h in handles {
            let r = h.join().unwrap_or_else(|_| {
                Err(FollowError::Config(
                    "a sigma point's thread panicked".into(),
                ))
            });
            if out.is_ok() {
                out = r;
            }
        }
        out
    })
}

impl Follower {
    /// A follower of a rig described by `setup` (its scenario is the twin's: geometry,
    /// wave components, the prior means of the parameters), told `config`.
    ///
    /// # Errors
    /// [`FollowError::Config`] for a bad configuration or a scenario without the BRMC;
    /// [`FollowError::Model`] when the lumped model cannot be built.
    pub fn new(setup: &Setup, config: FollowConfig) -> Result<Self> {
        config.validate()?;
        let template = Lumped::new(setup)?;
        let PtoModel::Brmc(b) = &template.equations.pto else {
            return Err(FollowError::Config(
                "following needs the BRMC power take-off (pto.enabled = true)".into(),
            ));
        };
        let brake = b.brake;
        let n_rad = template.radiation_state_len();
        let mut params = Vec::new();
        for p in &config.priors {
            if params
                .iter()
                .any(|q: &ParamMap| q.prior.parameter == p.parameter)
            {
                return Err(FollowError::Config(format!(
                    "{} is estimated twice",
                    p.parameter.name()
                )));
            }
            let [lo, hi] = p.bounds;
            params.push(ParamMap {
                prior: *p,
                lo,
                hi,
                sigma_u: 1.0,
                mean_u: 0.0,
            });
        }
        let nx = DYN + n_rad + 1 + params.len();
        let mut mean = DVector::zeros(nx);
        let mut cov = DMatrix::zeros(nx, nx);
        let mut q_diag = DVector::zeros(nx);
        let [sp, sv, sw] = config.initial_sigma;
        mean[0] = template.state.position_m();
        mean[1] = template.state.velocity_m_s();
        mean[2] = template.state.flywheel_speed_rad_s();
        for (i, s) in [sp, sv, sw].iter().enumerate() {
            cov[(i, i)] = s * s;
        }
        let dt_s = template.dt_s();
        q_diag[0] = config.process.position_m.powi(2) * dt_s;
        q_diag[1] = config.process.velocity_m_s.powi(2) * dt_s;
        q_diag[2] = config.process.flywheel_rad_s.powi(2) * dt_s;
        let force_decay = (-dt_s / config.process.force_time_s).exp();
        let sf = config.process.force_n;
        cov[(DYN + n_rad, DYN + n_rad)] = sf * sf;
        q_diag[DYN + n_rad] = sf * sf * (1.0 - force_decay * force_decay);
        let sr = config.initial_radiation_sigma;
        for i in 0..n_rad {
            mean[DYN + i] = template.state.y[idx::RADIATION + i];
            cov[(DYN + i, DYN + i)] = sr * sr;
            q_diag[DYN + i] = (config.process.radiation_rel * sr).powi(2) * dt_s;
        }
        let mut models = Vec::with_capacity(2 * nx);
        for (j, p) in params.iter_mut().enumerate() {
            let w = p.hi - p.lo;
            let p0 = p.prior.mean.clamp(p.lo + 0.01 * w, p.hi - 0.01 * w);
            let u0 = p.coordinate(p0);
            // A prior σ wider than the logit's unit spans the bounds: capped there.
            let su = (p.prior.sigma / p.slope(u0)).min(1.0);
            p.sigma_u = su;
            p.mean_u = u0;
            let k = DYN + n_rad + 1 + j;
            mean[k] = u0;
            cov[(k, k)] = su * su;
            q_diag[k] = (p.prior.drift_per_sqrt_s * su).powi(2) * dt_s;
        }
        for _ in 0..2 * nx {
            models.push(template.clone());
        }
        for m in &mut models {
            // The twin's own wave is what the measurements identify: calm until then.
            let n = m.equations.hydro.wave().components.len();
            m.set_wave_amplitudes_phases(&vec![0.0; n], &vec![0.0; n])?;
        }
        let wave = WaveIdentifier::new(&setup.wave, config.wave.noise_m, config.wave.memory_s);
        Ok(Self {
            force_decay,
            next_forecast_s: config.forecast.start_s,
            config,
            dt_s,
            n_rad,
            nx,
            params,
            models,
            brake,
            mean,
            cov,
            q_diag,
            wave,
            next_refit_s: 0.0,
            wave_started: false,
            pending: VecDeque::new(),
            latest_s: f64::NEG_INFINITY,
            steps: 0,
            last_used_s: [f64::NEG_INFINITY; 3],
            last_elevation_s: f64::NEG_INFINITY,
            stats: [Sums::default(); 3],
            wave_fit: Sums::default(),
            window: None,
            alarms: Vec::new(),
            windows: Vec::new(),
            forecasts: VecDeque::new(),
            forecasts_made: 0,
            score_position: ScoreSums::default(),
            score_power: ScoreSums::default(),
            initialized: false,
            threads: std::thread::available_parallelism()
                .map_or(1, |n| n.get())
                .min(8),
        })
    }

    /// Sets the threads the sigma points are stepped on (the results are the same bits
    /// whatever the number; default: the machine's parallelism, at most 8).
    pub fn set_threads(&mut self, threads: usize) {
        self.threads = threads.max(1);
    }

    /// The filter's step, s (the model's).
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// The filter's time, s.
    pub fn time_s(&self) -> f64 {
        self.steps as f64 * self.dt_s
    }

    /// The sigma points (models stepped per filter step).
    pub fn sigma_points(&self) -> usize {
        2 * self.nx
    }

    /// The state's dimension.
    pub fn state_len(&self) -> usize {
        self.nx
    }

    /// Takes one measured sample (times increasing) and runs the filter as far as the
    /// wave's delay allows; returns the rows of the steps taken.
    ///
    /// # Errors
    /// [`FollowError::Config`] for a time not after the previous sample's or not finite;
    /// [`FollowError::Model`] when a sigma point's model fails.
    pub fn push(&mut self, m: Measured) -> Result<Vec<Row>> {
        if !m.time_s.is_finite() || m.time_s <= self.latest_s {
            return Err(FollowError::Config(format!(
                "sample at t = {} s: times must be finite and increasing (previous {} s)",
                m.time_s, self.latest_s
            )));
        }
        self.latest_s = m.time_s;
        if !self.initialized {
            self.initialized = true;
            if m.time_s <= 0.5 * self.dt_s {
                if let Some(p) = m.channels[0] {
                    self.mean[0] = p;
                }
                if let Some(w) = m.channels[1] {
                    self.mean[2] = w.max(0.0);
                }
            }
        }
        if let Some(eta) = m.wave_elevation_m {
            let every = 1.0 / self.config.wave.rate_hz;
            if m.time_s - self.last_elevation_s >= every - 0.5 * self.dt_s {
                if self.wave.updates() > 0 && m.time_s > self.config.alarm.warmup_s {
                    let e = self.wave.elevation_m(m.time_s) - eta;
                    self.wave_fit.n += 1;
                    self.wave_fit.sq += e * e;
                }
                self.wave.update(m.time_s, eta);
                self.last_elevation_s = m.time_s;
            }
        }
        self.pending.push_back(m);
        let mut rows = Vec::new();
        while (self.steps + 1) as f64 * self.dt_s <= self.latest_s - self.config.wave.delay_s {
            rows.push(self.advance()?);
        }
        Ok(rows)
    }

    /// Runs the filter to the last sample's time (the wave's last `delay_s` made from
    /// what was measured) and returns the rows of the steps taken.
    ///
    /// # Errors
    /// As [`Follower::push`].
    pub fn finish(&mut self) -> Result<Vec<Row>> {
        let mut rows = Vec::new();
        while (self.steps + 1) as f64 * self.dt_s <= self.latest_s + 0.5 * self.dt_s {
            rows.push(self.advance()?);
        }
        self.close_window();
        Ok(rows)
    }

    /// Index of the unmodelled force in the state.
    fn force_index(&self) -> usize {
        DYN + self.n_rad
    }

    /// Index of the first parameter in the state.
    fn p0(&self) -> usize {
        DYN + self.n_rad + 1
    }

    fn param_value(&self, x: &DVector<f64>, j: usize) -> f64 {
        self.params[j].value(x[self.p0() + j])
    }

    /// The estimates of the parameters now.
    pub fn parameters(&self) -> Vec<ParameterEstimate> {
        (0..self.params.len())
            .map(|j| {
                let k = self.p0() + j;
                let (u, su) = (self.mean[k], self.cov[(k, k)].max(0.0).sqrt());
                let p = &self.params[j];
                let interval_95 = [p.value(u - 1.96 * su), p.value(u + 1.96 * su)];
                let prior_interval_95 = [
                    p.value(p.mean_u - 1.96 * p.sigma_u),
                    p.value(p.mean_u + 1.96 * p.sigma_u),
                ];
                ParameterEstimate {
                    parameter: p.prior.parameter,
                    value: p.value(u),
                    interval_95,
                    sigma: p.slope(u) * su,
                    prior_interval_95,
                    interval_over_prior: (interval_95[1] - interval_95[0])
                        / (prior_interval_95[1] - prior_interval_95[0]),
                }
            })
            .collect()
    }

    /// The predicted measurement of channel `c` from a state vector.
    fn measure(&self, x: &DVector<f64>, c: Channel) -> f64 {
        let w = x[2].max(0.0);
        match c {
            Channel::BuoyPosition => x[0],
            Channel::FlywheelSpeed => w,
            Channel::BrakeTorque => {
                let mut b = self.brake;
                if let Some(j) = self.param_index(crate::lumped::Parameter::LoadCoefficient) {
                    b.load_coefficient_n_m_s_rad = self.param_value(x, j);
                }
                if w > 0.0 {
                    b.torque_n_m(w)
                } else {
                    0.0
                }
            }
        }
    }

    fn param_index(&self, p: crate::lumped::Parameter) -> Option<usize> {
        self.params.iter().position(|q| q.prior.parameter == p)
    }

    /// Sets a model's parameters and dynamic state from a state vector.
    fn load(&self, m: &mut Lumped, x: &[f64]) -> Result<()> {
        load_model(&self.params, self.n_rad, m, x)
    }

    fn refit_wave(&mut self) -> Result<()> {
        let (a, p) = self.wave.amplitudes_phases();
        for m in &mut self.models {
            m.set_wave_amplitudes_phases(&a, &p)?;
        }
        Ok(())
    }

    /// The measured sample on the grid time `t_s` (within half a step), the earlier
    /// ones dropped.
    fn take_sample(&mut self, t_s: f64) -> Option<Measured> {
        let half = 0.5 * self.dt_s;
        while let Some(m) = self.pending.front() {
            if m.time_s < t_s - half {
                self.pending.pop_front();
            } else {
                break;
            }
        }
        match self.pending.front() {
            Some(m) if m.time_s <= t_s + half => self.pending.pop_front(),
            _ => None,
        }
    }

    fn advance(&mut self) -> Result<Row> {
        let t0 = self.time_s();
        if t0 >= self.next_refit_s && self.wave.updates() > 0 {
            self.refit_wave()?;
            self.wave_started = true;
            self.next_refit_s = t0 + self.config.wave.refit_s;
        }
        // Prediction: every sigma point through its own model.
        let mut pts = sigma_points(&self.mean, &self.cov);
        let mut models = std::mem::take(&mut self.models);
        let result = propagate(
            &mut models,
            &mut pts,
            &self.params,
            self.n_rad,
            self.force_decay,
            self.threads,
        );
        self.models = models;
        result?;
        self.steps += 1;
        let t = self.time_s();
        let (mut mean, mut cov) = moments(&pts);
        for k in 0..self.nx {
            cov[(k, k)] += self.q_diag[k];
        }
        // Update with the channels measured at t.
        let sample = self.take_sample(t);
        let mut used = Vec::new();
        if let Some(s) = &sample {
            for c in &self.config.channels {
                let k = Channel::ALL
                    .iter()
                    .position(|x| *x == c.channel)
                    .unwrap_or(0);
                if let Some(v) = s.channels[k] {
                    if v.is_finite() && t - self.last_used_s[k] >= 1.0 / c.rate_hz - 0.5 * self.dt_s
                    {
                        used.push((k, *c, v));
                        self.last_used_s[k] = t;
                    }
                }
            }
        }
        let mut row_measured = [None; 3];
        let mut row_innovation = [None; 3];
        let mut row_nis = [None; 3];
        let mut predicted = [0.0; 3];
        let mut predicted_sigma = [0.0; 3];
        let spts = sigma_points(&mean, &cov);
        // Every channel's prediction (for the rows), the used ones' update.
        let all: Vec<Channel> = Channel::ALL.to_vec();
        let mut z_all = DMatrix::zeros(all.len(), spts.ncols());
        for (i, col) in spts.column_iter().enumerate() {
            let x = col.into_owned();
            for (r, c) in all.iter().enumerate() {
                z_all[(r, i)] = self.measure(&x, *c);
            }
        }
        let (z_mean, mut z_cov) = moments(&z_all);
        // At rest the brake's torque is whatever holds the output (up to its break-away
        // torque, engaged or not): the share of sigma points at rest adds that
        // uncertainty, T_br²/3, to the torque's prediction.
        let k_torque = 2;
        let at_rest = spts
            .column_iter()
            .filter(|c| c[2] <= REST_BAND_RAD_S)
            .count() as f64
            / spts.ncols() as f64;
        z_cov[(k_torque, k_torque)] += at_rest * self.brake.breakaway_torque_n_m.powi(2) / 3.0;
        for k in 0..3 {
            let noise = self
                .config
                .channels
                .iter()
                .find(|c| c.channel == all[k])
                .map_or(0.0, |c| c.noise);
            predicted[k] = z_mean[k];
            predicted_sigma[k] = (z_cov[(k, k)] + noise * noise).sqrt();
        }
        if !used.is_empty() {
            let m = used.len();
            let rows: Vec<usize> = used.iter().map(|u| u.0).collect();
            let zm = DVector::from_iterator(m, rows.iter().map(|&k| z_mean[k]));
            let mut s_mat = DMatrix::from_fn(m, m, |a, b| z_cov[(rows[a], rows[b])]);
            for (a, u) in used.iter().enumerate() {
                s_mat[(a, a)] += u.1.noise * u.1.noise;
            }
            let zs = DMatrix::from_fn(m, spts.ncols(), |a, i| z_all[(rows[a], i)]);
            let pxz = cross(&spts, &mean, &zs, &zm);
            let nu = DVector::from_iterator(m, used.iter().map(|u| u.2)) - &zm;
            let s_inv = s_mat
                .clone()
                .cholesky()
                .map(|c| c.inverse())
                .or_else(|| s_mat.clone().try_inverse())
                .ok_or_else(|| {
                    FollowError::Config(format!(
                        "the innovation covariance at t = {t} s is singular: a sensor noise of 0?"
                    ))
                })?;
            let gain = &pxz * &s_inv;
            // Attribution sums (before the update): H = cov(z, u_j)/var(u_j).
            let p0 = self.p0();
            let mut attrib = vec![[(0.0, 0.0); 3]; self.params.len()];
            for (a, u) in used.iter().enumerate() {
                let s_aa = s_mat[(a, a)];
                let nis = nu[a] * nu[a] / s_aa;
                row_measured[u.0] = Some(u.2);
                row_innovation[u.0] = Some(nu[a]);
                row_nis[u.0] = Some(nis);
                let st = &mut self.stats[u.0];
                st.n += 1;
                st.sq += nu[a] * nu[a];
                st.nis += nis;
                for (j, at) in attrib.iter_mut().enumerate() {
                    let var = cov[(p0 + j, p0 + j)];
                    if var > 0.0 {
                        let h = pxz[(p0 + j, a)] / var;
                        at[u.0].0 += h * nu[a] / s_aa;
                        at[u.0].1 += h * h / s_aa;
                    }
                }
            }
            self.accumulate_window(t, &row_nis, &attrib);
            mean += &gain * &nu;
            cov -= &gain * &s_mat * gain.transpose();
            cov = (&cov + cov.transpose()) * 0.5;
        }
        mean[2] = mean[2].max(0.0);
        self.mean = mean;
        self.cov = cov;
        let sd: Vec<f64> = (0..3).map(|k| self.cov[(k, k)].max(0.0).sqrt()).collect();
        let w = self.mean[2];
        let torque = self.measure(&self.mean, Channel::BrakeTorque);
        let exc = {
            let m = &self.models[0];
            let e = m.equations.hydro.excitation_n(t);
            let (s, c) = m.equations.tilt_rad.sin_cos();
            e[SURGE] * s + e[HEAVE] * c
        };
        if let Some(s) = &sample {
            self.score_forecasts(t, s);
        }
        if self.config.forecast.horizon_s > 0.0 && t >= self.next_forecast_s {
            self.forecast(t)?;
            self.next_forecast_s = t + self.config.forecast.every_s;
        }
        Ok(Row {
            time_s: t,
            measured: row_measured,
            predicted,
            predicted_sigma,
            innovation: row_innovation,
            nis: row_nis,
            state: [self.mean[0], self.mean[1], w],
            state_sigma: [sd[0], sd[1], sd[2]],
            parameters: self.parameters(),
            wave_elevation_m: self.wave.elevation_m(t),
            measured_wave_elevation_m: sample.and_then(|s| s.wave_elevation_m),
            excitation_force_n: if self.wave_started { exc } else { 0.0 },
            generated_power_w: torque * w,
            unmodelled_force_n: [
                self.mean[self.force_index()],
                self.cov[(self.force_index(), self.force_index())]
                    .max(0.0)
                    .sqrt(),
            ],
        })
    }

    /// Adds a step's NIS to the alarm window of `t`, closing the previous window.
    fn accumulate_window(&mut self, t: f64, nis: &[Option<f64>; 3], attrib: &[[(f64, f64); 3]]) {
        let a = self.config.alarm;
        if t < a.warmup_s {
            return;
        }
        let index = ((t - a.warmup_s) / a.window_s).floor() as i64;
        if self.window.as_ref().is_some_and(|w| w.index != index) {
            self.close_window();
        }
        let w = self.window.get_or_insert_with(|| Window {
            index,
            start_s: t,
            nis: [Sums::default(); 3],
            attribution: vec![[(0.0, 0.0); 3]; attrib.len()],
        });
        for (k, v) in nis.iter().enumerate() {
            if let Some(v) = v {
                w.nis[k].n += 1;
                w.nis[k].nis += v;
            }
        }
        for (acc, x) in w.attribution.iter_mut().zip(attrib) {
            for (a, b) in acc.iter_mut().zip(x) {
                a.0 += b.0;
                a.1 += b.1;
            }
        }
    }

    /// Tests the window in progress (if any) and forgets it: per channel Σ NIS against
    /// χ²(n)'s upper α quantile (the omnibus test), and, for the parameter whose
    /// one-parameter re-estimation most reduces the NIS, that reduction (a_j²/b_j, χ²(1)
    /// for white innovations) against χ²(1)'s upper α/p quantile (p parameters:
    /// Bonferroni), the directed test of a parameter change.
    fn close_window(&mut self) {
        let Some(w) = self.window.take() else {
            return;
        };
        let end = self.time_s();
        if end - w.start_s < 0.5 * self.config.alarm.window_s {
            // The run's last scrap of a window: too short to test.
            return;
        }
        let alpha = self.config.alarm.false_alarm_probability;
        let total: f64 = w.nis.iter().map(|s| s.nis).sum();
        let sums: Vec<(f64, f64)> = w
            .attribution
            .iter()
            .map(|ch| {
                ch.iter()
                    .fold((0.0, 0.0), |acc, x| (acc.0 + x.0, acc.1 + x.1))
            })
            .collect();
        // The parameter whose one-parameter re-estimation most reduces the NIS.
        let best = sums
            .iter()
            .enumerate()
            .filter(|(_, (_, b))| *b > 0.0)
            .map(|(j, (a, b))| (j, a * a / b, a / b))
            .fold(None, |acc: Option<(usize, f64, f64)>, x| match acc {
                Some(y) if y.1 >= x.1 => Some(y),
                _ => Some(x),
            });
        let (parameter, change, reduction) = match best {
            Some((j, red, du)) => {
                let p = &self.params[j];
                let u = self.mean[self.p0() + j];
                (
                    Some(p.prior.parameter.name()),
                    p.value(u + du) - p.value(u),
                    red,
                )
            }
            None => (None, 0.0, 0.0),
        };
        let n_params = self.params.len().max(1) as f64;
        let directed_threshold = chi_square_one_upper(alpha / n_params);
        self.windows.push(WindowRecord {
            window_s: [w.start_s, end],
            mean_nis: w
                .nis
                .map(|s| if s.n > 0 { s.nis / s.n as f64 } else { 0.0 }),
            parameter,
            nis_reduction: reduction,
            directed_threshold,
        });
        let mut alarmed = false;
        for (k, s) in w.nis.iter().enumerate() {
            if s.n < 10 {
                continue;
            }
            let threshold = chi_square_upper(s.n as f64, alpha);
            if s.nis > threshold {
                alarmed = true;
                self.alarms.push(Alarm {
                    test: "nis",
                    channel: Channel::ALL[k].signal(),
                    window_s: [w.start_s, end],
                    statistic: s.nis,
                    dof: s.n,
                    threshold,
                    parameter,
                    parameter_change: change,
                    nis_reduction_fraction: if total > 0.0 { reduction / total } else { 0.0 },
                });
            }
        }
        if let Some((j, red, _)) = best {
            if !alarmed && red > directed_threshold {
                // The channel that pushes the estimate most toward that change.
                let a = sums[j].0;
                let k = (0..3)
                    .max_by(|&x, &y| {
                        (w.attribution[j][x].0 * a).total_cmp(&(w.attribution[j][y].0 * a))
                    })
                    .unwrap_or(0);
                alarmed = true;
                self.alarms.push(Alarm {
                    test: "parameter",
                    channel: Channel::ALL[k].signal(),
                    window_s: [w.start_s, end],
                    statistic: red,
                    dof: 1,
                    threshold: directed_threshold,
                    parameter,
                    parameter_change: change,
                    nis_reduction_fraction: if total > 0.0 { red / total } else { 0.0 },
                });
            }
        }
        // The parameter that best explains an alarm is re-estimated: its σ back to its
        // prior's (a diagonal increase: the covariance stays positive definite).
        if let (true, Some((j, _, _))) = (alarmed, best) {
            let k = self.p0() + j;
            let prior = self.params[j].sigma_u.powi(2);
            if self.cov[(k, k)] < prior {
                self.cov[(k, k)] = prior;
            }
        }
    }

    /// A forecast from the estimate at `t_s`.
    fn forecast(&mut self, t_s: f64) -> Result<()> {
        let mut m = self.models[0].clone();
        let mut x = self.mean.clone();
        // The unmodelled force is forgotten beyond its correlation time: none ahead.
        x[self.force_index()] = 0.0;
        self.load(&mut m, x.as_slice())?;
        let n = (self.config.forecast.horizon_s / self.dt_s).round() as usize;
        let mut points = Vec::with_capacity(n);
        for _ in 0..n {
            m.step()?;
            let s = m.sample();
            points.push((s.buoy_position_m, s.generated_power_w));
        }
        self.forecasts.push_back(Forecast {
            start_s: t_s,
            points,
        });
        self.forecasts_made += 1;
        Ok(())
    }

    /// Scores the forecasts that reach `t_s` against the sample measured then.
    fn score_forecasts(&mut self, t_s: f64, s: &Measured) {
        let power = match (s.channels[1], s.channels[2]) {
            (Some(w), Some(tq)) => Some(w * tq),
            _ => None,
        };
        for f in &self.forecasts {
            let i = ((t_s - f.start_s) / self.dt_s).round() as i64 - 1;
            if i < 0 || i as usize >= f.points.len() {
                continue;
            }
            let (p, w) = f.points[i as usize];
            if let Some(x) = s.channels[0] {
                self.score_position.add(p, x);
            }
            if let Some(pw) = power {
                self.score_power.add(w, pw);
            }
        }
        let h = self.config.forecast.horizon_s;
        while self
            .forecasts
            .front()
            .is_some_and(|f| f.start_s + h < t_s - 0.5 * self.dt_s)
        {
            self.forecasts.pop_front();
        }
    }

    /// What was found so far.
    pub fn summary(&self) -> Summary {
        let innovations = Channel::ALL
            .iter()
            .enumerate()
            .filter_map(|(k, c)| {
                let cfg = self.config.channels.iter().find(|x| x.channel == *c)?;
                let s = self.stats[k];
                let n = s.n.max(1) as f64;
                let rms = (s.sq / n).sqrt();
                Some((
                    c.signal().to_string(),
                    InnovationStats {
                        samples: s.n,
                        rms,
                        noise: cfg.noise,
                        rms_over_noise: rms / cfg.noise,
                        mean_nis: s.nis / n,
                    },
                ))
            })
            .collect();
        Summary {
            steps: self.steps,
            end_time_s: self.time_s(),
            sigma_points: self.sigma_points(),
            parameters: self.parameters(),
            innovations,
            alarms: self.alarms.clone(),
            windows: self.windows.clone(),
            forecast: ForecastScores {
                horizon_s: self.config.forecast.horizon_s,
                forecasts: self.forecasts_made,
                buoy_position_m: self.score_position.score(),
                generated_power_w: self.score_power.score(),
            },
            wave_fit_rms_m: (self.wave_fit.sq / self.wave_fit.n.max(1) as f64).sqrt(),
        }
    }

    /// The alarms so far.
    pub fn alarms(&self) -> &[Alarm] {
        &self.alarms
    }
}
