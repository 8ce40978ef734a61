//! The twin follows a running rig: an unscented Kalman filter over the lumped model
//! estimates the rig's state and slowly varying parameters from its measured channels,
//! tests its innovations for faults and forecasts its motion and power.
//!
//! - **State**: the lumped model's dynamic states (shaft position and velocity, flywheel
//!   speed, radiation states), an unmodelled force on the buoy (first-order
//!   Gauss–Markov, applied through the model's buoy-force input: the wave input's error
//!   is mostly this) and the estimated [`Parameter`]s as random walks, each in a
//!   logit coordinate of its physical bounds u = ln((p − lo)/(hi − p)), so that every
//!   sigma point is an admissible parameter.
//! - **Prediction**: each sigma point steps its own [`Lumped`](crate::lumped::Lumped)
//!   with the model's hybrid integrator, its clutch mode settled from its state
//!   ([`Lumped::set_continuous_state`](crate::lumped::Lumped::set_continuous_state)).
//! - **Wave input**: the measured elevation identifies the scenario's components'
//!   amplitudes and phases ([`WaveIdentifier`]); the filter runs `delay_s` behind the
//!   measurements so the excitation at an instant is made from the elevation around it.
//! - **Update**: the measured channels ([`Channel`]) at their own rates and noise.
//! - **Faults**: per channel, the sum of normalized innovations squared over
//!   non-overlapping windows against χ²'s upper quantile at the stated false-alarm
//!   probability per window; an alarm names the parameter whose one-parameter
//!   re-estimation over the window most reduces the NIS (linearized through the
//!   filter's covariance of the measurement with that parameter).
//! - **Forecast**: from the estimate, the twin's motion and power over the next
//!   `horizon_s`, scored against the measurements that then arrive.

mod filter;
mod ukf;
mod wave;

pub use filter::{Follower, Row};
pub use ukf::{chi_square_one_upper, chi_square_upper, normal_quantile};
pub use wave::WaveIdentifier;

use serde::Serialize;

pub use crate::lumped::Parameter;
use crate::model::ModelError;

/// Why following failed.
#[derive(Debug, thiserror::Error)]
pub enum FollowError {
    /// The model could not be built or stepped.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The configuration is wrong (names the setting).
    #[error("{0}")]
    Config(String),
}

/// Result of the follow module.
pub type Result<T> = std::result::Result<T, FollowError>;

/// A measured channel the filter updates with (named as the signal table).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum Channel {
    /// Buoy displacement along the shaft, m (`buoy_position_m`).
    BuoyPosition,
    /// Output (flywheel) shaft speed, rad/s (`flywheel_speed_rad_s`).
    FlywheelSpeed,
    /// Brake torque, N·m (`brake_torque_n_m`).
    BrakeTorque,
}

impl Channel {
    /// Every channel, in a stable order.
    pub const ALL: [Channel; 3] = [
        Channel::BuoyPosition,
        Channel::FlywheelSpeed,
        Channel::BrakeTorque,
    ];

    /// Its signal's name.
    pub fn signal(self) -> &'static str {
        match self {
            Channel::BuoyPosition => "buoy_position_m",
            Channel::FlywheelSpeed => "flywheel_speed_rad_s",
            Channel::BrakeTorque => "brake_torque_n_m",
        }
    }

    /// Its signal's unit.
    pub fn unit(self) -> &'static str {
        match self {
            Channel::BuoyPosition => "m",
            Channel::FlywheelSpeed => "rad/s",
            Channel::BrakeTorque => "N·m",
        }
    }

    /// The channel of a signal name.
    pub fn from_signal(name: &str) -> Option<Channel> {
        Channel::ALL.into_iter().find(|c| c.signal() == name)
    }
}

/// The wave elevation's signal name.
pub const ELEVATION_SIGNAL: &str = "wave_elevation_m";

/// A measured channel: its noise (standard deviation, in the channel's unit) and rate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ChannelConfig {
    /// Which channel.
    pub channel: Channel,
    /// Sensor noise σ in the channel's unit.
    pub noise: f64,
    /// Samples per second used (at most the filter's step rate).
    pub rate_hz: f64,
}

/// The wave input from the measured elevation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WaveConfig {
    /// Gauge noise σ, m.
    pub noise_m: f64,
    /// Elevation samples per second used for the identification.
    pub rate_hz: f64,
    /// How far the filter runs behind the measurements, s.
    pub delay_s: f64,
    /// The identification's memory, s.
    pub memory_s: f64,
    /// How often the identified components are given to the twin, s.
    pub refit_s: f64,
}

/// A parameter's prior: mean, σ and physical bounds, and how fast it may drift.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Prior {
    /// Which parameter.
    pub parameter: Parameter,
    /// Prior mean (moved inside the bounds by 1 % of their width if on or beyond them).
    pub mean: f64,
    /// Prior σ at the mean, in the parameter's unit.
    pub sigma: f64,
    /// Physical bounds [lo, hi].
    pub bounds: [f64; 2],
    /// Random walk: the σ of the logit coordinate grows by this fraction of its prior σ
    /// per √s.
    pub drift_per_sqrt_s: f64,
}

/// The normalized-innovation test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AlarmConfig {
    /// Window length, s (non-overlapping windows; each is one test).
    pub window_s: f64,
    /// False-alarm probability per window and channel.
    pub false_alarm_probability: f64,
    /// No test before this time, s (the filter converging).
    pub warmup_s: f64,
}

/// Forecasts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ForecastConfig {
    /// Horizon, s (0: no forecasts).
    pub horizon_s: f64,
    /// A forecast every this many seconds.
    pub every_s: f64,
    /// The first forecast, s (after the wave input has seen some periods).
    pub start_s: f64,
}

/// Process noise of the dynamic states (model error), white, per √s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ProcessNoise {
    /// On the shaft velocity, m/s per √s.
    pub velocity_m_s: f64,
    /// On the shaft position, m per √s.
    pub position_m: f64,
    /// On the flywheel speed, rad/s per √s.
    pub flywheel_rad_s: f64,
    /// On each radiation state, relative to its prior σ, per √s.
    pub radiation_rel: f64,
    /// σ of the force on the buoy the twin does not model (the wave input's error
    /// above all), N: a first-order Gauss–Markov state applied through the model's
    /// buoy-force input.
    pub force_n: f64,
    /// Its correlation time, s.
    pub force_time_s: f64,
}

/// Everything the filter is told besides the scenario.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FollowConfig {
    /// The measured channels.
    pub channels: Vec<ChannelConfig>,
    /// The wave input.
    pub wave: WaveConfig,
    /// The estimated parameters.
    pub priors: Vec<Prior>,
    /// Process noise.
    pub process: ProcessNoise,
    /// Fault test.
    pub alarm: AlarmConfig,
    /// Forecasts.
    pub forecast: ForecastConfig,
    /// Initial σ of the dynamic states: position m, velocity m/s, flywheel speed rad/s.
    pub initial_sigma: [f64; 3],
    /// Initial σ of each radiation state.
    pub initial_radiation_sigma: f64,
}

impl FollowConfig {
    /// The defaults for the study's rig with `scenario`'s values as the prior means:
    /// the four calibrated parameters with `wec validate --calibrate`'s bounds (the
    /// clutch drag's widened to 0.2 N·m: a failing clutch drags beyond the catalogue) and
    /// the brake's load coefficient in [0.01, 1] N·m·s/rad (the study's range), each
    /// with a σ of a quarter of its range.
    pub fn defaults(scenario: &crate::scenario::Scenario) -> Self {
        let l = &scenario.pto.losses;
        let prior = |parameter, mean, bounds: [f64; 2]| Prior {
            parameter,
            mean,
            sigma: 0.25 * (bounds[1] - bounds[0]),
            bounds,
            drift_per_sqrt_s: 0.02,
        };
        FollowConfig {
            channels: vec![
                ChannelConfig {
                    channel: Channel::BuoyPosition,
                    noise: 1e-3,
                    rate_hz: 100.0,
                },
                ChannelConfig {
                    channel: Channel::FlywheelSpeed,
                    noise: 0.2,
                    rate_hz: 100.0,
                },
                ChannelConfig {
                    channel: Channel::BrakeTorque,
                    noise: 0.01,
                    rate_hz: 100.0,
                },
            ],
            wave: WaveConfig {
                noise_m: 2e-3,
                rate_hz: 10.0,
                delay_s: 2.0,
                memory_s: 200.0,
                refit_s: 1.0,
            },
            priors: vec![
                prior(
                    Parameter::DragCoefficient,
                    scenario.buoy.drag_coefficient,
                    [0.2, 3.0],
                ),
                prior(
                    Parameter::LoadCoefficient,
                    scenario.pto.load_coefficient,
                    [0.01, 1.0],
                ),
                prior(Parameter::ClutchDrag, l.clutch_drag_torque_n_m, [0.0, 0.2]),
                prior(
                    Parameter::MeshEfficiency,
                    l.rack_mesh_efficiency,
                    [0.90, 0.99],
                ),
                prior(
                    Parameter::GuideFriction,
                    l.guide_friction_coefficient,
                    [0.0, 0.3],
                ),
            ],
            process: ProcessNoise {
                velocity_m_s: 2e-3,
                position_m: 1e-5,
                flywheel_rad_s: 0.05,
                radiation_rel: 0.1,
                force_n: 10.0,
                force_time_s: 0.5,
            },
            alarm: AlarmConfig {
                window_s: 10.0,
                false_alarm_probability: 1e-4,
                warmup_s: 60.0,
            },
            forecast: ForecastConfig {
                horizon_s: 0.0,
                every_s: 10.0,
                start_s: 30.0,
            },
            initial_sigma: [0.02, 0.05, 1.0],
            initial_radiation_sigma: 1e-6,
        }
    }

    /// Checks every value: noises, rates and durations finite and > 0 (a delay and a
    /// horizon ≥ 0), bounds ordered, σ > 0, the false-alarm probability in (0, 0.5).
    pub fn validate(&self) -> Result<()> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(FollowError::Config(format!(
                    "{name} must be finite and > 0, got {v}"
                )))
            }
        };
        let non_neg = |name: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(FollowError::Config(format!(
                    "{name} must be finite and ≥ 0, got {v}"
                )))
            }
        };
        if self.channels.is_empty() {
            return Err(FollowError::Config(
                "at least one measured channel is needed".into(),
            ));
        }
        for c in &self.channels {
            pos(&format!("{}: noise", c.channel.signal()), c.noise)?;
            pos(&format!("{}: rate_hz", c.channel.signal()), c.rate_hz)?;
        }
        pos("wave elevation noise_m", self.wave.noise_m)?;
        pos("wave elevation rate_hz", self.wave.rate_hz)?;
        non_neg("wave delay_s", self.wave.delay_s)?;
        pos("wave memory_s", self.wave.memory_s)?;
        pos("wave refit_s", self.wave.refit_s)?;
        for p in &self.priors {
            let [lo, hi] = p.bounds;
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(FollowError::Config(format!(
                    "{}: bounds [{lo}, {hi}] must be finite with lo < hi",
                    p.parameter.name()
                )));
            }
            pos(&format!("{}: sigma", p.parameter.name()), p.sigma)?;
            non_neg(
                &format!("{}: drift", p.parameter.name()),
                p.drift_per_sqrt_s,
            )?;
            if !p.mean.is_finite() {
                return Err(FollowError::Config(format!(
                    "{}: the prior mean must be finite",
                    p.parameter.name()
                )));
            }
        }
        non_neg("process velocity noise", self.process.velocity_m_s)?;
        non_neg("process position noise", self.process.position_m)?;
        non_neg("process flywheel noise", self.process.flywheel_rad_s)?;
        non_neg("process radiation noise", self.process.radiation_rel)?;
        pos("unmodelled force σ", self.process.force_n)?;
        pos(
            "unmodelled force correlation time",
            self.process.force_time_s,
        )?;
        pos("alarm window_s", self.alarm.window_s)?;
        non_neg("alarm warmup_s", self.alarm.warmup_s)?;
        let a = self.alarm.false_alarm_probability;
        if !(a > 0.0 && a < 0.5) {
            return Err(FollowError::Config(format!(
                "the false-alarm probability must be in (0, 0.5), got {a}"
            )));
        }
        non_neg("forecast horizon_s", self.forecast.horizon_s)?;
        pos("forecast every_s", self.forecast.every_s)?;
        non_neg("forecast start_s", self.forecast.start_s)?;
        for (i, s) in self.initial_sigma.iter().enumerate() {
            pos(&format!("initial sigma {i}"), *s)?;
        }
        pos("initial radiation sigma", self.initial_radiation_sigma)?;
        Ok(())
    }
}

/// One measured sample (any channel may be missing).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Measured {
    /// Time, s (the rig's clock, 0 at the start of its run).
    pub time_s: f64,
    /// Measured channels, by [`Channel::ALL`]'s order.
    pub channels: [Option<f64>; 3],
    /// Measured wave elevation at the buoy, m.
    pub wave_elevation_m: Option<f64>,
}

/// A parameter's estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ParameterEstimate {
    /// Which parameter.
    pub parameter: Parameter,
    /// Estimate (the logit coordinate's mean mapped back).
    pub value: f64,
    /// The 95 % interval (the logit coordinate's mean ± 1.96 σ mapped back).
    pub interval_95: [f64; 2],
    /// σ at the estimate (linearized), in the parameter's unit.
    pub sigma: f64,
    /// The prior's 95 % interval (in the logit coordinate, mapped back).
    pub prior_interval_95: [f64; 2],
    /// The interval's width over the prior's: near 1 for a parameter the measurements
    /// do not see.
    pub interval_over_prior: f64,
}

/// A fault alarm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Alarm {
    /// Which test: `"nis"` (a channel's Σ NIS against χ²(n)) or `"parameter"` (the NIS
    /// reduction of the best parameter's re-estimation against χ²(1)).
    pub test: &'static str,
    /// The channel whose window failed the test (for the directed test: the channel
    /// that pushes the estimate most toward the change).
    pub channel: &'static str,
    /// The window's start and end, s.
    pub window_s: [f64; 2],
    /// The test's statistic.
    pub statistic: f64,
    /// Its degrees of freedom (the window's samples of the channel, or 1).
    pub dof: usize,
    /// χ² threshold at the stated false-alarm probability.
    pub threshold: f64,
    /// The parameter whose re-estimation over the window most reduces the NIS of all
    /// channels, and the change it asks for, in its unit.
    pub parameter: Option<&'static str>,
    /// That parameter's change.
    pub parameter_change: f64,
    /// The fraction of the window's total NIS that this re-estimation removes.
    pub nis_reduction_fraction: f64,
}

/// One test window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WindowRecord {
    /// Start and end, s.
    pub window_s: [f64; 2],
    /// Mean NIS per channel ([`Channel::ALL`]'s order; 0 where none was measured).
    pub mean_nis: [f64; 3],
    /// The parameter whose re-estimation most reduces the NIS.
    pub parameter: Option<&'static str>,
    /// That reduction.
    pub nis_reduction: f64,
    /// The directed test's threshold.
    pub directed_threshold: f64,
}

/// A forecast channel's score.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct ForecastScore {
    /// RMS of forecast − measured.
    pub rms_error: f64,
    /// RMS of the measured signal over the same instants (the error's scale).
    pub rms_measured: f64,
    /// Compared points.
    pub points: usize,
}

/// The forecasts' scores.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct ForecastScores {
    /// Horizon, s.
    pub horizon_s: f64,
    /// Forecasts made.
    pub forecasts: usize,
    /// Buoy displacement, m.
    pub buoy_position_m: ForecastScore,
    /// Generated power T_u·θ̇ (measured: brake torque × output speed), W.
    pub generated_power_w: ForecastScore,
}

/// A channel's innovation statistics.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct InnovationStats {
    /// Updates.
    pub samples: usize,
    /// RMS of the innovations, in the channel's unit.
    pub rms: f64,
    /// The stated sensor noise σ.
    pub noise: f64,
    /// rms / noise.
    pub rms_over_noise: f64,
    /// Mean NIS (1 for a consistent filter).
    pub mean_nis: f64,
}

/// What following found, at the end (or so far).
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Filter steps taken.
    pub steps: u64,
    /// The filter's time at the end, s.
    pub end_time_s: f64,
    /// The sigma points per step (each a model stepped).
    pub sigma_points: usize,
    /// The estimated parameters at the end.
    pub parameters: Vec<ParameterEstimate>,
    /// Per channel (by signal name).
    pub innovations: Vec<(String, InnovationStats)>,
    /// Alarms.
    pub alarms: Vec<Alarm>,
    /// Every test window.
    pub windows: Vec<WindowRecord>,
    /// Forecast scores.
    pub forecast: ForecastScores,
    /// RMS of identified (before the sample) − measured elevation at the
    /// identification's samples after the warm-up, m: the wave input's one-sample-ahead
    /// fit, gauge noise included.
    pub wave_fit_rms_m: f64,
}
