//! The runs of a sweep in their one order, their scenarios, their identities, and shards.
//!
//! Run `i` is found by mixed radix: the model is the slowest digit, then each axis in the
//! order written, then the pairing, then the replicate (the fastest: a grid point's
//! replicates are neighbours). So the order depends only on the sweep file, never on how
//! many threads or machines run it; a sweep without `[replicates]` numbers its runs as
//! before replicates existed.

use std::str::FromStr;

use super::file::{Sweep, Value};
use super::{Result, SweepError};
use crate::model::ModelKind;
use crate::scenario::Scenario;

/// One run of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Its number, from 0, in the sweep's order.
    pub index: usize,
    /// The model.
    pub model: ModelKind,
    /// The value of every key of [`Sweep::keys`], in that order.
    pub values: Vec<Value>,
    /// The position of each value in its axis (pair keys: the pairing's number; the
    /// replicate key: the replicate's number).
    pub digits: Vec<usize>,
}

impl Sweep {
    /// Number of runs.
    pub fn len(&self) -> usize {
        self.models.len()
            * self.axes.iter().map(|a| a.values.len()).product::<usize>()
            * self.pairings()
            * self.replicate_count()
    }

    /// Whether the sweep has no run (never, once checked; for completeness).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Run `index` (< [`Sweep::len`]).
    pub fn run(&self, index: usize) -> Run {
        let pairings = self.pairings();
        let mut rest = index;
        let replicate = rest % self.replicate_count();
        rest /= self.replicate_count();
        let pairing = rest % pairings;
        rest /= pairings;
        let mut axis_digits = vec![0; self.axes.len()];
        for (d, axis) in axis_digits.iter_mut().zip(&self.axes).rev() {
            let n = axis.values.len();
            *d = rest % n;
            rest /= n;
        }
        let model = self.models[rest.min(self.models.len().saturating_sub(1))];
        let mut values: Vec<Value> = self
            .axes
            .iter()
            .zip(&axis_digits)
            .map(|(a, &d)| a.values[d].clone())
            .collect();
        let mut digits = axis_digits;
        if let Some(p) = &self.pairs {
            values.extend(p.pairings[pairing].iter().cloned());
            digits.extend(std::iter::repeat_n(pairing, p.keys.len()));
        }
        if let Some(r) = &self.replicates {
            values.push(r.values[replicate].clone());
            digits.push(replicate);
        }
        Run {
            index,
            model,
            values,
            digits,
        }
    }

    /// Every run, in order.
    pub fn runs(&self) -> impl Iterator<Item = Run> + '_ {
        (0..self.len()).map(|i| self.run(i))
    }

    /// The `--set` overrides of a run: `[set]`, then its axis and pair values; a key in
    /// `replace` takes the value given there instead.
    pub fn overrides(&self, run: &Run, replace: Option<(&str, &Value)>) -> Vec<String> {
        let value_of = |key: &str, v: &Value| -> String {
            let v = match replace {
                Some((k, r)) if k == key => r,
                _ => v,
            };
            format!("{key}={}", v.toml_literal())
        };
        let mut out: Vec<String> = self.set.iter().map(|(k, v, _)| value_of(k, v)).collect();
        out.extend(
            self.keys()
                .into_iter()
                .zip(&run.values)
                .map(|(k, v)| value_of(k, v)),
        );
        out
    }

    /// A run's scenario (the base scenario with the run's overrides), `replace` as in
    /// [`Sweep::overrides`]. An error names the sweep file and the run's values.
    pub fn scenario(&self, run: &Run, replace: Option<(&str, &Value)>) -> Result<Scenario> {
        let set = self.overrides(run, replace);
        Scenario::load(&self.scenario, &set).map_err(|source| {
            let key = source.key().map(str::to_string);
            let line = key.as_deref().and_then(|k| self.line_of(k));
            SweepError::Scenario {
                origin: self.source.display().to_string(),
                line,
                what: format!("run {} ({})", run.index, self.describe(run)),
                source: Box::new(source),
            }
        })
    }

    /// `key = value, …` of a run, for messages.
    pub fn describe(&self, run: &Run) -> String {
        let mut parts = vec![format!("model {}", run.model)];
        parts.extend(
            self.keys()
                .into_iter()
                .zip(&run.values)
                .map(|(k, v)| format!("{k} = {}", v.cell())),
        );
        parts.join(", ")
    }

    /// Checks every key of `[set]`, `[axes]`, `[pairs]` and `[replicates]` against the
    /// base scenario: each key alone, at each of its values, over `[set]`, must make a
    /// valid scenario. So a key the scenario does not have, or a value out of its range, is reported
    /// with the key's line before any run is made.
    pub fn check_keys(&self) -> Result<()> {
        let origin = self.source.display().to_string();
        let fixed: Vec<String> = self
            .set
            .iter()
            .map(|(k, v, _)| format!("{k}={}", v.toml_literal()))
            .collect();
        let fail = |key: &str, value: &Value, source| SweepError::Scenario {
            origin: origin.clone(),
            line: self.line_of(key),
            what: format!("{key} = {}", value.cell()),
            source: Box::new(source),
        };
        Scenario::load(&self.scenario, &[]).map_err(|source| SweepError::Scenario {
            origin: origin.clone(),
            line: None,
            what: format!("scenario {}", self.scenario.display()),
            source: Box::new(source),
        })?;
        if let Err(e) = Scenario::load(&self.scenario, &fixed) {
            // The key the scenario complains of, else the first of [set].
            let (k, v, _) = e
                .key()
                .and_then(|key| self.set.iter().find(|(k, _, _)| k == key))
                .or(self.set.first())
                .map_or(("set", &Value::Bool(true), None), |(k, v, l)| {
                    (k.as_str(), v, *l)
                });
            return Err(fail(k, v, e));
        }
        let mut columns: Vec<(&str, Vec<&Value>)> = self
            .axes
            .iter()
            .map(|a| (a.key.as_str(), a.values.iter().collect()))
            .collect();
        if let Some(p) = &self.pairs {
            for (i, k) in p.keys.iter().enumerate() {
                columns.push((k.as_str(), p.pairings.iter().map(|row| &row[i]).collect()));
            }
        }
        if let Some(r) = &self.replicates {
            columns.push((r.key.as_str(), r.values.iter().collect()));
        }
        for (key, values) in columns {
            for v in values {
                let mut set = fixed.clone();
                set.push(format!("{key}={}", v.toml_literal()));
                Scenario::load(&self.scenario, &set).map_err(|e| fail(key, v, e))?;
            }
        }
        Ok(())
    }
}

/// What a run's result depends on, as text to hash: the model and the scenario as run
/// (the canonical TOML after the overrides, without the header that names where it came
/// from). A stored result whose identity differs is of another run.
pub fn run_identity(model: ModelKind, scn: &Scenario) -> String {
    let body = scn
        .text
        .split_once("\n\n")
        .map_or(scn.text.as_str(), |(_, b)| b);
    format!("wec-sweep-run-1\nmodel = {}\n{body}", model.name())
}

/// A deterministic part of a sweep: the runs whose index i has i mod N = K − 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 1-based shard number K.
    pub k: usize,
    /// Number of shards N.
    pub n: usize,
}

impl Shard {
    /// The whole sweep.
    pub const ALL: Shard = Shard { k: 1, n: 1 };

    /// Whether run `index` is in this shard.
    pub fn contains(&self, index: usize) -> bool {
        index % self.n == self.k - 1
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl FromStr for Shard {
    type Err = SweepError;
    fn from_str(s: &str) -> Result<Shard> {
        let bad = |message: &str| SweepError::Shard {
            given: s.to_string(),
            message: message.to_string(),
        };
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| bad("expected K/N, e.g. 2/3 (shard K of N, 1 ≤ K ≤ N)"))?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| bad("K must be a whole number (shard K of N, 1 ≤ K ≤ N)"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| bad("N must be a whole number (shard K of N, 1 ≤ K ≤ N)"))?;
        if n == 0 {
            return Err(bad("N must be at least 1"));
        }
        if k == 0 || k > n {
            return Err(bad(&format!(
                "K must be from 1 to N = {n} (shards are numbered from 1)"
            )));
        }
        Ok(Shard { k, n })
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use std::path::Path;

    use super::*;

    const CASE2: &str = "builtin:scenarios/thesis/ch3-case2.toml";

    fn sweep(body: &str) -> Sweep {
        Sweep::parse(
            &format!("format = 1\nscenario = \"{CASE2}\"\n{body}"),
            Path::new("s.toml"),
        )
        .unwrap()
    }

    #[test]
    fn runs_in_mixed_radix_order() {
        let s = sweep(
            "models = [\"lumped\", \"multibody\"]\n[axes]\n\"buoy.mass_kg\" = [78, 178]\n\
             \"pto.load_coefficient\" = [0.1, 0.2, 0.3]\n[pairs]\n\"control.inertia.enabled\" = [true, false]\n",
        );
        assert_eq!(s.len(), 2 * 2 * 3 * 2);
        let cells = |i: usize| -> Vec<String> {
            let r = s.run(i);
            let mut v = vec![r.model.name().to_string()];
            v.extend(r.values.iter().map(Value::cell));
            v
        };
        assert_eq!(cells(0), ["lumped", "78", "0.1", "true"]);
        assert_eq!(cells(1), ["lumped", "78", "0.1", "false"]);
        assert_eq!(cells(2), ["lumped", "78", "0.2", "true"]);
        assert_eq!(cells(6), ["lumped", "178", "0.1", "true"]);
        assert_eq!(cells(12), ["multibody", "78", "0.1", "true"]);
        assert_eq!(cells(23), ["multibody", "178", "0.3", "false"]);
        let all: Vec<usize> = s.runs().map(|r| r.index).collect();
        assert_eq!(all, (0..24).collect::<Vec<_>>());
        assert_eq!(s.run(23).digits, [1, 2, 1]);
    }

    #[test]
    fn replicates_are_the_fastest_digit_and_each_is_its_own_run() {
        let s = sweep(
            "models = [\"lumped\", \"multibody\"]\n[axes]\n\"frame.tilt_deg\" = [0, 5]\n\
             [pairs]\n\"wave.height_m\" = [0.1, 0.2]\n\
             [replicates]\n\"buoy.initial_position_m\" = [0.0, 1e-6, 2e-6]\n",
        );
        assert_eq!(s.len(), 2 * 2 * 2 * 3);
        let cells = |i: usize| -> Vec<String> {
            let r = s.run(i);
            let mut v = vec![r.model.name().to_string()];
            v.extend(r.values.iter().map(Value::cell));
            v
        };
        assert_eq!(cells(0), ["lumped", "0", "0.1", "0"]);
        assert_eq!(cells(1), ["lumped", "0", "0.1", "0.000001"]);
        assert_eq!(cells(3), ["lumped", "0", "0.2", "0"]);
        assert_eq!(cells(6), ["lumped", "5", "0.1", "0"]);
        assert_eq!(cells(23), ["multibody", "5", "0.2", "0.000002"]);
        assert_eq!(s.run(23).digits, [1, 1, 2]);
        // Each replicate is a run of its own: its scenario and identity carry the value.
        let scn = |i: usize| s.scenario(&s.run(i), None).unwrap();
        assert_eq!(scn(1).buoy.initial_position_m, 1e-6);
        let ids: std::collections::BTreeSet<String> = (0..3)
            .map(|i| run_identity(ModelKind::Lumped, &scn(i)))
            .collect();
        assert_eq!(ids.len(), 3);
        assert!(s
            .describe(&s.run(2))
            .ends_with("buoy.initial_position_m = 0.000002"));
        // An unknown replicate key, or a value the scenario refuses, names its line.
        let bad = sweep("[replicates]\n\"buoy.initial_positon_m\" = [0.0, 1e-6]\n");
        let e = bad.check_keys().unwrap_err().to_string();
        assert!(
            e.starts_with("s.toml:4: buoy.initial_positon_m = 0: "),
            "{e}"
        );
        let bad = sweep("[replicates]\n\"buoy.initial_position_m\" = [0.0, 5.0]\n");
        let e = bad.check_keys().unwrap_err().to_string();
        assert!(
            e.starts_with("s.toml:4: buoy.initial_position_m = 5: "),
            "{e}"
        );
    }

    #[test]
    fn a_run_scenario_carries_its_values() {
        let s = sweep(
            "[set]\n\"simulation.duration_s\" = 30.0\n[axes]\n\"wave.period_s\" = [2, 3]\n\
             \"pto.load_coefficient\" = [0.1, 0.2]\n",
        );
        let r = s.run(3);
        let scn = s.scenario(&r, None).unwrap();
        assert_eq!(scn.simulation.duration_s, 30.0);
        assert_eq!(scn.pto.load_coefficient, 0.2);
        match scn.wave {
            crate::scenario::Wave::Regular {
                frequency_rad_s, ..
            } => assert!((frequency_rad_s - 2.0 * std::f64::consts::PI / 3.0).abs() < 1e-12),
            _ => panic!("regular wave expected"),
        }
        let other = Value::Float(0.25);
        let replaced = s
            .scenario(&r, Some(("pto.load_coefficient", &other)))
            .unwrap();
        assert_eq!(replaced.pto.load_coefficient, 0.25);
        // The identity follows the scenario as run and the model, not the text's origin.
        let id = run_identity(ModelKind::Lumped, &scn);
        assert_ne!(id, run_identity(ModelKind::Lumped, &replaced));
        assert_ne!(id, run_identity(ModelKind::Multibody, &scn));
        assert_eq!(
            id,
            run_identity(ModelKind::Lumped, &s.scenario(&r, None).unwrap())
        );
        assert!(!id.contains("scenario as run, from"));
    }

    #[test]
    fn check_keys_names_an_unknown_key_and_its_line() {
        let s = sweep("[axes]\n\"pto.load_coefficient\" = [0.1]\n\"buoy.mas_kg\" = [78]\n");
        let e = s.check_keys().unwrap_err().to_string();
        assert!(e.starts_with("s.toml:5: buoy.mas_kg = 78: "), "{e}");
        assert!(e.contains("mass_kg"), "{e}");
        let s = sweep("[axes]\n\"buoy.mass_kg\" = [78, -3]\n");
        let e = s.check_keys().unwrap_err().to_string();
        assert!(e.starts_with("s.toml:4: buoy.mass_kg = -3: "), "{e}");
        assert!(sweep("[axes]\n\"buoy.mass_kg\" = [78, 178]\n")
            .check_keys()
            .is_ok());
    }

    #[test]
    fn shards_partition_the_runs() {
        let s: Shard = "2/3".parse().unwrap();
        let mine: Vec<usize> = (0..10).filter(|&i| s.contains(i)).collect();
        assert_eq!(mine, [1, 4, 7]);
        let mut seen = [0; 10];
        for k in 1..=3 {
            let sh = Shard { k, n: 3 };
            for (i, c) in seen.iter_mut().enumerate() {
                *c += usize::from(sh.contains(i));
            }
        }
        assert_eq!(seen, [1; 10]);
        for bad in ["3/2", "0/2", "1/0", "a/2", "2", "-1/2"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        assert_eq!("1/1".parse::<Shard>().unwrap(), Shard::ALL);
        assert_eq!(s.to_string(), "2/3");
    }
}
