//! Reference signals: the CSV a case stores (`time_s` and the checked signals, every
//! `every`th output sample), a run's same columns, and their comparison.

use std::path::Path;

use super::case::{SignalSet, SignalTable};
use super::{RegressError, Result};
use crate::run::RunOutput;

/// Signals on a time grid: columns by name, values per column.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Column names (without `time_s`).
    pub names: Vec<String>,
    /// Sample times.
    pub time_s: Vec<f64>,
    /// `values[k][i]`: column k at `time_s[i]`.
    pub values: Vec<Vec<f64>>,
}

impl Series {
    fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|k| self.values[k].as_slice())
    }
}

/// A run's checked signals, every `set.every`th output sample from the first, in the
/// case's order.
pub fn extract_signals(set: &SignalSet, output: &RunOutput) -> Series {
    let rows: Vec<usize> = (0..output.samples.len())
        .step_by(set.every.max(1))
        .collect();
    let time_s = rows.iter().map(|&i| output.samples[i].time_s).collect();
    let values = set
        .checks
        .iter()
        .map(|c| {
            rows.iter()
                .map(|&i| match c.table {
                    SignalTable::Timeseries => output.samples[i].values()[c.column],
                    SignalTable::Mechanism => output
                        .mechanism
                        .get(i)
                        .map(|m| m.values()[c.column])
                        .unwrap_or(f64::NAN),
                })
                .collect()
        })
        .collect();
    Series {
        names: set.checks.iter().map(|c| c.name.clone()).collect(),
        time_s,
        values,
    }
}

/// The CSV text of a series: `time_s` then its columns, shortest round-trip numbers.
pub fn reference_csv(series: &Series) -> String {
    let mut s = String::from("time_s");
    for n in &series.names {
        s.push(',');
        s.push_str(n);
    }
    s.push('\n');
    for (i, t) in series.time_s.iter().enumerate() {
        s.push_str(&format!("{t}"));
        for col in &series.values {
            s.push_str(&format!(",{}", col[i]));
        }
        s.push('\n');
    }
    s
}

/// Reads a reference CSV (`path` for messages).
pub fn parse_reference(path: &Path, text: &str) -> Result<Series> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        return Err(RegressError::new(
            path,
            None,
            "the reference is empty; expected a header time_s,<signals>",
        ));
    };
    let columns: Vec<String> = header.split(',').map(|c| c.trim().to_string()).collect();
    if columns.first().map(String::as_str) != Some("time_s") {
        return Err(RegressError::new(
            path,
            Some(1),
            format!("the header must start with time_s; got {header:?}"),
        ));
    }
    let names: Vec<String> = columns[1..].to_vec();
    for (k, n) in names.iter().enumerate() {
        if names[..k].contains(n) {
            return Err(RegressError::new(
                path,
                Some(1),
                format!("the column {n} is given twice"),
            ));
        }
    }
    let mut time_s = Vec::new();
    let mut values = vec![Vec::new(); names.len()];
    for (i, line) in lines {
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != columns.len() {
            return Err(RegressError::new(
                path,
                Some(i + 1),
                format!(
                    "{} fields where the header has {} columns",
                    fields.len(),
                    columns.len()
                ),
            ));
        }
        let mut row = Vec::with_capacity(fields.len());
        for (f, c) in fields.iter().zip(&columns) {
            row.push(f.trim().parse::<f64>().map_err(|_| {
                RegressError::new(
                    path,
                    Some(i + 1),
                    format!("{c}: expected a number; got {f:?}"),
                )
            })?);
        }
        time_s.push(row[0]);
        for (k, v) in row[1..].iter().enumerate() {
            values[k].push(*v);
        }
    }
    if time_s.is_empty() {
        return Err(RegressError::new(path, None, "the reference has no rows"));
    }
    Ok(Series {
        names,
        time_s,
        values,
    })
}

/// Checks that a reference holds exactly the signals a set checks (in any order).
pub fn check_reference(set: &SignalSet, reference: &Series) -> Result<()> {
    let missing: Vec<&str> = set
        .checks
        .iter()
        .map(|c| c.name.as_str())
        .filter(|n| !reference.names.iter().any(|r| r == n))
        .collect();
    let extra: Vec<&str> = reference
        .names
        .iter()
        .map(String::as_str)
        .filter(|r| !set.checks.iter().any(|c| c.name == *r))
        .collect();
    if missing.is_empty() && extra.is_empty() {
        return Ok(());
    }
    let mut what = Vec::new();
    if !missing.is_empty() {
        what.push(format!("it has no column {}", missing.join(", ")));
    }
    if !extra.is_empty() {
        what.push(format!(
            "it has columns the case does not check: {}",
            extra.join(", ")
        ));
    }
    Err(RegressError::new(
        &set.reference,
        Some(1),
        format!(
            "the reference does not match the case's signals ({}); re-record it with \
             `wec regress --update`",
            what.join("; ")
        ),
    ))
}

/// One signal checked.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalResult {
    /// Column name.
    pub name: String,
    /// Its unit.
    pub unit: &'static str,
    /// RMS of got − reference.
    pub rms_difference: f64,
    /// Largest |got − reference|.
    pub max_difference: f64,
    /// When it is largest (the first time).
    pub time_of_max_s: f64,
    /// RMS of the reference.
    pub reference_rms: f64,
    /// RMS of the run's signal.
    pub got_rms: f64,
    /// Bound of the RMS difference.
    pub rms_tolerance: Option<f64>,
    /// Bound of the largest difference.
    pub max_tolerance: Option<f64>,
    /// Whether both are within.
    pub pass: bool,
    /// The reference's times.
    pub time_s: Vec<f64>,
    /// The reference's values.
    pub expected: Vec<f64>,
    /// The run's values.
    pub got: Vec<f64>,
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for x in v {
        sum += x * x;
        n += 1;
    }
    (sum / n.max(1) as f64).sqrt()
}

/// Two time grids agree when each pair of times is within a nanosecond (relative to the
/// time for long runs).
fn same_time(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(1.0)
}

/// Compares a run's signals (`got`, from [`extract_signals`]) with the reference. A
/// reference of another length or time grid is an error (the case changed: re-record
/// it); a drifted signal a failed result.
pub fn compare_signals(
    set: &SignalSet,
    reference: &Series,
    got: &Series,
) -> Result<Vec<SignalResult>> {
    check_reference(set, reference)?;
    if reference.time_s.len() != got.time_s.len() {
        return Err(RegressError::new(
            &set.reference,
            None,
            format!(
                "the reference has {} rows but the run gives {} (every {} output samples): the \
                 case's duration or output interval is not the one recorded; re-record it with \
                 `wec regress --update`",
                reference.time_s.len(),
                got.time_s.len(),
                set.every
            ),
        ));
    }
    if let Some(i) = (0..got.time_s.len()).find(|&i| !same_time(reference.time_s[i], got.time_s[i]))
    {
        return Err(RegressError::new(
            &set.reference,
            Some(i + 2),
            format!(
                "the reference's row is at t = {} s but the run's sample is at t = {} s: the \
                 time grid is not the one recorded; re-record it with `wec regress --update`",
                reference.time_s[i], got.time_s[i]
            ),
        ));
    }
    let mut out = Vec::with_capacity(set.checks.len());
    for (k, check) in set.checks.iter().enumerate() {
        let expected = reference.column(&check.name).unwrap_or(&[]).to_vec();
        let values = got.values[k].clone();
        let mut max_difference = 0.0_f64;
        let mut time_of_max_s = got.time_s.first().copied().unwrap_or(0.0);
        for (i, (g, e)) in values.iter().zip(&expected).enumerate() {
            let d = (g - e).abs();
            // NaN sticks: a signal that went non-finite is the largest difference.
            if d > max_difference || (d.is_nan() && !max_difference.is_nan()) {
                max_difference = d;
                time_of_max_s = got.time_s[i];
            }
        }
        let rms_difference = rms(values.iter().zip(&expected).map(|(g, e)| g - e));
        let within = |x: f64, bound: Option<f64>| bound.is_none_or(|b| x <= b);
        let pass = within(rms_difference, check.rms) && within(max_difference, check.max);
        out.push(SignalResult {
            name: check.name.clone(),
            unit: check.unit,
            rms_difference,
            max_difference,
            time_of_max_s,
            reference_rms: rms(expected.iter().copied()),
            got_rms: rms(values.iter().copied()),
            rms_tolerance: check.rms,
            max_tolerance: check.max,
            pass,
            time_s: reference.time_s.clone(),
            expected,
            got: values,
        });
    }
    Ok(out)
}

/// What re-recording a reference changes in one signal.
#[derive(Debug, Clone, PartialEq)]
pub enum SignalChange {
    /// The old reference did not have it (or there was none).
    Added,
    /// The old reference had another time grid.
    Regridded {
        /// Rows before.
        old_rows: usize,
        /// Rows now.
        new_rows: usize,
    },
    /// Values changed: the largest change and when.
    Changed {
        /// Largest |new − old|.
        max_change: f64,
        /// When.
        time_s: f64,
    },
    /// Bit for bit the same.
    Unchanged,
}

/// What re-recording `old` as `new` changes, per signal of `new`.
pub fn signal_changes(old: Option<&Series>, new: &Series) -> Vec<(String, SignalChange)> {
    new.names
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let change = match old.and_then(|o| o.column(name).map(|c| (o, c))) {
                None => SignalChange::Added,
                Some((o, col)) => {
                    let same_grid = o.time_s.len() == new.time_s.len()
                        && o.time_s
                            .iter()
                            .zip(&new.time_s)
                            .all(|(a, b)| same_time(*a, *b));
                    if !same_grid {
                        SignalChange::Regridded {
                            old_rows: o.time_s.len(),
                            new_rows: new.time_s.len(),
                        }
                    } else {
                        let mut max_change = 0.0_f64;
                        let mut time_s = 0.0;
                        let mut changed = false;
                        for (i, (a, b)) in col.iter().zip(&new.values[k]).enumerate() {
                            if a.to_bits() != b.to_bits() {
                                changed = true;
                                let d = (a - b).abs();
                                if d > max_change || d.is_nan() {
                                    max_change = d;
                                    time_s = new.time_s[i];
                                }
                            }
                        }
                        if changed {
                            SignalChange::Changed { max_change, time_s }
                        } else {
                            SignalChange::Unchanged
                        }
                    }
                }
            };
            (name.clone(), change)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::regress::Case;

    fn set() -> SignalSet {
        let text = "format = 1\nscenario = \"s.toml\"\nmodels = [\"multibody\"]\n\
                    [multibody.signals]\nevery = 2\n\
                    buoy_position_m = { rms = 0.01, max = 0.05 }\n\
                    rack_mesh_up_force_n = { max = 1.0 }\n";
        let case = Case::parse(text, Path::new("dir/c.toml"), "c").unwrap();
        case.models[0].signals.clone().unwrap()
    }

    fn series(pos: Vec<f64>, force: Vec<f64>) -> Series {
        Series {
            names: vec!["buoy_position_m".into(), "rack_mesh_up_force_n".into()],
            time_s: (0..pos.len()).map(|i| i as f64 * 0.02).collect(),
            values: vec![pos, force],
        }
    }

    #[test]
    fn a_reference_round_trips_through_its_csv() {
        let s = series(vec![0.1, -1e-13, 3.0], vec![1.0 / 3.0, 2.0, 1e10]);
        let text = reference_csv(&s);
        assert!(text.starts_with("time_s,buoy_position_m,rack_mesh_up_force_n\n0,0.1,"));
        let back = parse_reference(Path::new("r.csv"), &text).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn drift_is_measured_and_located_in_time() {
        let reference = series(vec![0.0, 0.0, 0.0, 0.0], vec![1.0, 1.0, 1.0, 1.0]);
        let got = series(vec![0.0, 0.02, 0.0, -0.04], vec![1.0, 1.0, 1.5, 1.0]);
        let r = compare_signals(&set(), &reference, &got).unwrap();
        assert!((r[0].rms_difference - (0.002_f64 / 4.0).sqrt()).abs() < 1e-12);
        assert_eq!(r[0].max_difference, 0.04);
        assert_eq!(r[0].time_of_max_s, got.time_s[3]);
        // RMS 0.0224 > 0.01: fails although the max is within 0.05.
        assert!(!r[0].pass);
        assert_eq!(r[1].max_difference, 0.5);
        assert_eq!(r[1].time_of_max_s, got.time_s[2]);
        assert!(r[1].pass);
        let same = compare_signals(&set(), &reference, &reference).unwrap();
        assert!(same.iter().all(|s| s.pass && s.max_difference == 0.0));
    }

    #[test]
    fn a_non_finite_signal_fails() {
        let reference = series(vec![0.0, 0.0], vec![1.0, 1.0]);
        let got = series(vec![0.0, f64::NAN], vec![1.0, 1.0]);
        let r = compare_signals(&set(), &reference, &got).unwrap();
        assert!(!r[0].pass);
        assert_eq!(r[0].time_of_max_s, got.time_s[1]);
    }

    #[test]
    fn a_reference_that_does_not_match_the_case_is_bad_input() {
        let got = series(vec![0.0; 4], vec![1.0; 4]);
        let short = series(vec![0.0; 3], vec![1.0; 3]);
        let e = compare_signals(&set(), &short, &got).unwrap_err();
        assert!(e.message.contains("3 rows but the run gives 4"), "{e}");
        assert_eq!(e.path, Path::new("dir/c.multibody.csv"));
        let mut shifted = got.clone();
        shifted.time_s[2] += 0.005;
        let e = compare_signals(&set(), &shifted, &got).unwrap_err();
        assert_eq!(e.line, Some(4));
        let mut renamed = got.clone();
        renamed.names[1] = "gear_mesh_up_force_n".into();
        let e = compare_signals(&set(), &renamed, &got).unwrap_err();
        assert!(e.message.contains("no column rack_mesh_up_force_n"), "{e}");
        assert!(
            e.message.contains("does not check: gear_mesh_up_force_n"),
            "{e}"
        );
        let e = parse_reference(Path::new("r.csv"), "time_s,a\n0,1\n0.1\n").unwrap_err();
        assert_eq!(e.line, Some(3));
        let e = parse_reference(Path::new("r.csv"), "t,a\n0,1\n").unwrap_err();
        assert!(e.message.contains("start with time_s"), "{e}");
        let e = parse_reference(Path::new("r.csv"), "time_s,a\n0,x\n").unwrap_err();
        assert!(e.message.contains("a: expected a number"), "{e}");
    }

    #[test]
    fn changes_of_a_re_recorded_reference() {
        let old = series(vec![0.0, 1.0], vec![1.0, 1.0]);
        let new = series(vec![0.0, 1.5], vec![1.0, 1.0]);
        let c = signal_changes(Some(&old), &new);
        assert_eq!(
            c[0].1,
            SignalChange::Changed {
                max_change: 0.5,
                time_s: new.time_s[1]
            }
        );
        assert_eq!(c[1].1, SignalChange::Unchanged);
        assert_eq!(signal_changes(None, &new)[0].1, SignalChange::Added);
        let longer = series(vec![0.0; 3], vec![1.0; 3]);
        assert_eq!(
            signal_changes(Some(&old), &longer)[0].1,
            SignalChange::Regridded {
                old_rows: 2,
                new_rows: 3
            }
        );
    }
}
