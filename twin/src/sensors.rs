//! The rig's sensors: seeded Gaussian noise on the signals a scenario's `[sensors]`
//! measures ([`crate::scenario::Sensors`]), so a run of either model can stand in for the
//! tank rig's logger.
//!
//! The noise is SplitMix64 (integer arithmetic, the same bits on every platform) turned
//! into standard normals by Box–Muller (two uniforms per normal, its cosine branch). One
//! stream serves every signal: at each reading, one normal per measured signal in
//! signal-table order. The same scenario gives the same readings.

use crate::scenario::{Scenario, Sensors};
use crate::signals::{Sample, SAMPLE_COLUMNS};

/// One reading of the sensors: a time and a value per measured signal.
#[derive(Debug, Clone, PartialEq)]
pub struct Reading {
    /// The sample's time, s.
    pub time_s: f64,
    /// Measured values, by [`SensorNoise::names`]' order, in the signals' units.
    pub values: Vec<f64>,
}

/// SplitMix64 → standard normal (Box–Muller), seeded.
#[derive(Debug, Clone)]
pub struct Normal(u64);

impl Normal {
    /// A stream from `seed`.
    pub fn new(seed: u64) -> Self {
        Normal(seed)
    }

    /// A uniform in (0, 1): 53 bits of the next SplitMix64 output, centred in its cell.
    pub fn next_u01(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// A standard normal.
    pub fn normal(&mut self) -> f64 {
        let (a, b) = (self.next_u01(), self.next_u01());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
}

/// The sensors of a run: which signals, their σ, every how many output samples.
#[derive(Debug, Clone)]
pub struct SensorNoise {
    /// (column of the signal table, name, σ).
    columns: Vec<(usize, &'static str, f64)>,
    every: u64,
    seen: u64,
    rng: Normal,
}

impl SensorNoise {
    /// The sensors of `scenario`, if it has `[sensors]`.
    pub fn of(scenario: &Scenario) -> Option<Self> {
        scenario
            .sensors
            .as_ref()
            .map(|s| Self::new(s, s.every_samples(&scenario.simulation)))
    }

    /// Sensors reading every `every` output samples (the first sample read).
    pub fn new(sensors: &Sensors, every: u64) -> Self {
        let columns = sensors
            .noise
            .iter()
            .filter_map(|(n, s)| {
                SAMPLE_COLUMNS
                    .iter()
                    .position(|c| c == n)
                    .map(|i| (i, *n, *s))
            })
            .collect();
        SensorNoise {
            columns,
            every: every.max(1),
            seen: 0,
            rng: Normal::new(sensors.seed),
        }
    }

    /// The measured signals' names, in the readings' order.
    pub fn names(&self) -> Vec<&'static str> {
        self.columns.iter().map(|(_, n, _)| *n).collect()
    }

    /// The next output sample: its reading when the sensors read at it.
    pub fn read(&mut self, sample: &Sample) -> Option<Reading> {
        let take = self.seen.is_multiple_of(self.every);
        self.seen += 1;
        if !take {
            return None;
        }
        let v = sample.values();
        let values = self
            .columns
            .iter()
            .map(|(i, _, sigma)| v[*i] + sigma * self.rng.normal())
            .collect();
        Some(Reading {
            time_s: sample.time_s,
            values,
        })
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    fn scenario(extra: &str) -> Scenario {
        let text = format!(
            "[simulation]\nduration_s = 1.0\ndt_s = 0.01\nwindow_s = 1.0\noutput_interval_s = 0.01\n\
             [wave]\nkind = \"regular\"\nheight_m = 0.1\nperiod_s = 2.0\n[buoy]\nmass_kg = 78.0\n{extra}"
        );
        Scenario::from_str(&text, None, &[]).expect("scenario")
    }

    #[test]
    fn readings_are_seeded_noise_at_the_rate() {
        let scn = scenario(
            "[sensors]\nseed = 3\nrate_hz = 50\n[sensors.noise]\nwave_elevation_m = 0.0\nbuoy_position_m = 0.5\n",
        );
        let mut a = SensorNoise::of(&scn).unwrap();
        let mut b = SensorNoise::of(&scn).unwrap();
        assert_eq!(
            a.names(),
            ["wave_elevation_m", "buoy_position_m"],
            "table order"
        );
        let mut s = Sample::default();
        let mut sum2 = 0.0;
        let mut n = 0;
        for k in 0..20_000 {
            s.time_s = k as f64 * 0.01;
            s.wave_elevation_m = 0.25;
            let (ra, rb) = (a.read(&s), b.read(&s));
            assert_eq!(ra, rb, "the same bits");
            assert_eq!(ra.is_some(), k % 2 == 0, "every second sample at 50 Hz");
            if let Some(r) = ra {
                assert_eq!(r.values[0], 0.25, "σ 0: the signal itself");
                sum2 += r.values[1] * r.values[1];
                n += 1;
            }
        }
        let sd = (sum2 / n as f64).sqrt();
        assert!((sd / 0.5 - 1.0).abs() < 0.03, "σ {sd}");
        assert!(scenario("").sensors.is_none());
    }

    #[test]
    fn bad_sensors_are_named() {
        let cases = [
            (
                "[sensors]\nseed = 1\n",
                "sensors.noise",
                "no measured signal",
            ),
            (
                "[sensors.noise]\nbuoy_positon_m = 0.001\n",
                "sensors.noise.buoy_positon_m",
                "did you mean `buoy_position_m`",
            ),
            (
                "[sensors.noise]\nbuoy_position_m = -1.0\n",
                "sensors.noise.buoy_position_m",
                "a number ≥ 0",
            ),
            (
                "[sensors]\nrate_hz = 30\n[sensors.noise]\nbuoy_position_m = 0.001\n",
                "sensors.rate_hz",
                "whole number",
            ),
            (
                "[sensors]\nseed = -2\n[sensors.noise]\nbuoy_position_m = 0.001\n",
                "sensors.seed",
                "whole number ≥ 0",
            ),
            ("[sensors]\nnoise_m = 1\n", "sensors.noise_m", "unknown key"),
        ];
        for (extra, key, phrase) in cases {
            let text = format!(
                "[simulation]\nduration_s = 1.0\ndt_s = 0.01\nwindow_s = 1.0\n\
                 [wave]\nkind = \"regular\"\nheight_m = 0.1\nperiod_s = 2.0\n[buoy]\nmass_kg = 78.0\n{extra}"
            );
            let e = Scenario::from_str(&text, None, &[])
                .expect_err(extra)
                .to_string();
            assert!(e.contains(key) && e.contains(phrase), "{extra}: {e}");
            let at = e.find("<scenario>:").map(|i| i + "<scenario>:".len());
            let line = at.and_then(|i| e[i..].chars().next());
            assert!(line.is_some_and(|c| c.is_ascii_digit()), "a line: {e}");
        }
    }
}
