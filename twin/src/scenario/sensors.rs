//! The rig's sensors (`[sensors]`): what a stand-in rig's logger would measure of a run.
//!
//! ```toml
//! [sensors]
//! seed = 7                        # the noise's seed (SplitMix64), default 0
//! rate_hz = 50.0                  # readings per second, default every output sample
//! [sensors.noise]                 # σ of each measured signal, in its SI unit
//! buoy_position_m = 0.001
//! flywheel_speed_rad_s = 0.2
//! brake_torque_n_m = 0.01
//! wave_elevation_m = 0.002
//! ```
//!
//! The measured signals are continuous signals of the signal table; a σ of 0 measures a
//! signal without noise. The readings are recorded beside the true signals (`wec run`:
//! `sensors.csv` and `/wec/sensors`), never in their place; the noise is
//! [`crate::sensors::SensorNoise`]'s.

use serde::Serialize;

use super::ctx::{non_negative, positive, Ctx};
use super::keys::edit_distance;
use super::raw::RawSensors;
use super::{Result, Simulation};
use crate::signals::{SignalKind, SIGNALS};

/// The rig's sensors (`[sensors]`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sensors {
    /// Seed of the noise (SplitMix64 → Box–Muller).
    pub seed: u64,
    /// Readings per second (an output sample every 1/rate_hz s); `None`: every output
    /// sample.
    pub rate_hz: Option<f64>,
    /// The measured signals and their noise σ in the signal's unit, in signal-table order.
    pub noise: Vec<(&'static str, f64)>,
}

impl Sensors {
    /// The σ of `signal`, if it is measured.
    pub fn sigma(&self, signal: &str) -> Option<f64> {
        self.noise
            .iter()
            .find(|(n, _)| *n == signal)
            .map(|(_, s)| *s)
    }

    /// Every how many output samples a reading is taken.
    pub fn every_samples(&self, sim: &Simulation) -> u64 {
        self.rate_hz.map_or(1, |r| {
            (1.0 / (r * sim.output_interval_s)).round().max(1.0) as u64
        })
    }
}

pub(super) fn build_sensors(
    ctx: &Ctx,
    raw: Option<RawSensors>,
    sim: &Simulation,
) -> Result<Option<Sensors>> {
    let Some(raw) = raw else { return Ok(None) };
    let rate_hz = match raw.rate_hz {
        None => None,
        Some(r) => {
            let r = positive(ctx, "sensors.rate_hz", r, "readings per second")?;
            let every = 1.0 / (r * sim.output_interval_s);
            if every < 1.0 - 1e-9 || (every - every.round()).abs() > 1e-6 {
                return Err(ctx.err(
                    "sensors.rate_hz",
                    format!(
                        "{r} Hz does not take a reading every whole number of output samples \
                         (simulation.output_interval_s = {} s, {} Hz): expected the output rate \
                         divided by a whole number ≥ 1",
                        sim.output_interval_s,
                        1.0 / sim.output_interval_s
                    ),
                ));
            }
            Some(r)
        }
    };
    let table = raw.noise.unwrap_or_default();
    if table.is_empty() {
        return Err(ctx.err(
            "sensors.noise",
            "no measured signal: expected [sensors.noise] with the σ of each measured \
             signal, e.g. buoy_position_m = 0.001",
        ));
    }
    for name in table.keys() {
        if !SIGNALS.iter().any(|s| s.name == name) {
            let near = SIGNALS
                .iter()
                .filter(|s| s.kind == SignalKind::Continuous)
                .map(|s| (edit_distance(name, s.name), s.name))
                .min();
            let hint = match near {
                Some((d, n)) if d <= 4 => format!("; did you mean `{n}`?"),
                _ => String::new(),
            };
            return Err(ctx.err(
                &format!("sensors.noise.{name}"),
                format!(
                    "unknown signal `{name}`: expected a continuous signal of the signal \
                     table (a column of timeseries.csv){hint}"
                ),
            ));
        }
    }
    let mut noise = Vec::new();
    for s in SIGNALS.iter() {
        if let Some(v) = table.get(s.name) {
            let key = format!("sensors.noise.{}", s.name);
            if s.kind == SignalKind::Discrete {
                return Err(ctx.err(
                    &key,
                    format!(
                        "{} is a discrete signal (a flag or a count): expected a continuous \
                         signal of the signal table",
                        s.name
                    ),
                ));
            }
            let v = non_negative(ctx, &key, *v, &format!("the noise σ in {}", s.unit))?;
            noise.push((s.name, v));
        }
    }
    Ok(Some(Sensors {
        seed: raw.seed.unwrap_or(0),
        rate_hz,
        noise,
    }))
}
