//! The case file: parsing and checking (format 1).

use std::collections::BTreeSet;
use std::ops::Range;
use std::path::{Path, PathBuf};

use toml_edit::{ImDocument, Item, TableLike, Value};

use super::{RegressError, Result};
use crate::model::ModelKind;
use crate::scenario::{edit_distance, line_of_offset, PATH_KEYS};
use crate::signals::{MECHANISM_SIGNALS, SIGNALS};

/// The case format this version reads and writes.
pub const FORMAT: i64 = 1;

/// Output samples kept in a reference signal file when the case does not say: every 10th
/// (every 0.1 s at the default output interval), so the files stay small.
pub const DEFAULT_EVERY: usize = 10;

const TOP_KEYS: &[&str] = &[
    "format",
    "description",
    "scenario",
    "models",
    "set",
    "tolerance",
    "lumped",
    "multibody",
];
const MODEL_KEYS: &[&str] = &["figures", "signals"];
const TOLERANCE_KEYS: &[&str] = &["abs", "rel"];
const SPEC_KEYS: &[&str] = &["value", "abs", "rel"];
const SIGNAL_SET_KEYS: &[&str] = &["reference", "every"];
const SIGNAL_TOLERANCE_KEYS: &[&str] = &["rms", "max"];

/// Numbers of summary.json that are not results of the physics.
const NOT_FIGURES: &[(&str, &str)] = &[(
    "wall_time_s",
    "it is the wall-clock time of the run, which differs from run to run",
)];

/// How far a figure may be from its expected value: |got − expected| ≤ max(abs,
/// rel × |expected|), of the bounds that are given.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Tolerance {
    /// Absolute bound, in the figure's unit.
    pub abs: Option<f64>,
    /// Relative bound, a fraction of |expected|.
    pub rel: Option<f64>,
}

impl Tolerance {
    /// Whether a bound is given.
    pub fn is_given(&self) -> bool {
        self.abs.is_some() || self.rel.is_some()
    }

    /// The largest allowed |got − expected| for `expected`.
    pub fn allowed(&self, expected: f64) -> f64 {
        let abs = self.abs.unwrap_or(0.0);
        let rel = self.rel.map(|r| r * expected.abs()).unwrap_or(0.0);
        abs.max(rel)
    }

    /// As the table prints it: `abs 1e-4`, `rel 1e-6`, `abs 1e-4 | rel 1e-6`.
    pub fn describe(&self) -> String {
        let e = |x: f64| {
            if x == 0.0 {
                "0".to_string()
            } else {
                format!("{x:e}")
            }
        };
        match (self.abs, self.rel) {
            (Some(a), Some(r)) => format!("abs {} | rel {}", e(a), e(r)),
            (Some(a), None) => format!("abs {}", e(a)),
            (None, Some(r)) => format!("rel {}", e(r)),
            (None, None) => "none".into(),
        }
    }
}

/// A figure of summary.json to check.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Its dotted name in summary.json (`energy_audit.residual_j`).
    pub name: String,
    /// The TOML keys from the document's root to its item (for `--update`).
    pub key_path: Vec<String>,
    /// The line of its key.
    pub line: Option<usize>,
    /// The expected value (`None`: not recorded yet; `--update` records it).
    pub expected: Option<f64>,
    /// Its own tolerance, or the case's `[tolerance]`.
    pub tolerance: Tolerance,
}

/// Which file of a run a signal is a column of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SignalTable {
    /// timeseries.csv (`twin::signals::SIGNALS`), both models.
    Timeseries,
    /// mechanism.csv (`MECHANISM_SIGNALS`), the multibody model.
    Mechanism,
}

/// A signal compared with the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalCheck {
    /// Column name (with its unit suffix).
    pub name: String,
    /// Its unit as printed.
    pub unit: &'static str,
    /// The file it is a column of.
    pub table: SignalTable,
    /// Its index in that table's values (`Sample::values`, `MechanismState::values`).
    pub column: usize,
    /// Bound of the RMS difference, in the signal's unit.
    pub rms: Option<f64>,
    /// Bound of the largest absolute difference.
    pub max: Option<f64>,
    /// The line of its key.
    pub line: Option<usize>,
}

/// A model's signal checks against one reference file.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalSet {
    /// The reference CSV (`time_s` and the checked signals, every `every`th sample).
    pub reference: PathBuf,
    /// Output samples per reference row.
    pub every: usize,
    /// The signals, in the case's order (also the reference's column order).
    pub checks: Vec<SignalCheck>,
}

/// What a case checks of one model.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelCase {
    /// The model.
    pub model: ModelKind,
    /// The figures, in the file's order.
    pub figures: Vec<Figure>,
    /// The signal checks, if any.
    pub signals: Option<SignalSet>,
}

/// A regression case.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// The case file.
    pub path: PathBuf,
    /// Its name in reports (its path below the folder given, without `.toml`).
    pub name: String,
    /// The file's text (rewritten by `--update`).
    pub text: String,
    /// What it guards, if said.
    pub description: Option<String>,
    /// The scenario: a `builtin:` name, or a path resolved against the case file.
    pub scenario: PathBuf,
    /// The `[set]` table as `--set` overrides (`dotted.key=value`), path keys resolved
    /// against the case file.
    pub overrides: Vec<String>,
    /// The models, in the order of `models`.
    pub models: Vec<ModelCase>,
}

impl Case {
    /// Reads and checks a case file; `name` is what reports call it.
    pub fn load(path: &Path, name: &str) -> Result<Case> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| RegressError::new(path, None, format!("cannot read the case: {e}")))?;
        Self::parse(&text, path, name)
    }

    /// Checks a case's text; `path` is the file it came from (messages, relative paths).
    pub fn parse(text: &str, path: &Path, name: &str) -> Result<Case> {
        let doc = ImDocument::parse(text).map_err(|e| {
            let line = e.span().map(|s| line_of_offset(text, s.start));
            RegressError::new(
                path,
                line,
                format!("not valid TOML: {}", e.message().trim()),
            )
        })?;
        let p = Parser {
            path,
            text,
            dir: path.parent().unwrap_or_else(|| Path::new("")),
        };
        let root = doc.as_table();
        p.allowed_keys(root, "", TOP_KEYS)?;

        let format = match root.get("format") {
            None => {
                return Err(p.err(
                    None,
                    format!("no `format`: a case file starts with `format = {FORMAT}`"),
                ))
            }
            Some(item) => {
                let line = p.key_line(root, "format");
                match item.as_value().and_then(Value::as_integer) {
                    Some(f) => (f, line),
                    None => {
                        return Err(p.err_at(line, format!("`format` must be the integer {FORMAT}")))
                    }
                }
            }
        };
        if format.0 != FORMAT {
            return Err(p.err_at(
                format.1,
                format!(
                    "format = {} is not a case format this wec reads: it reads format = {FORMAT}",
                    format.0
                ),
            ));
        }

        let description = match root.get("description") {
            None => None,
            Some(item) => Some(
                item.as_str()
                    .ok_or_else(|| {
                        p.err_at(
                            p.key_line(root, "description"),
                            "`description` must be a string",
                        )
                    })?
                    .to_string(),
            ),
        };

        let scenario_line = p.key_line(root, "scenario");
        let scenario =
            match root.get("scenario").map(Item::as_str) {
                None => return Err(p.err(
                    None,
                    "no `scenario`: expected the scenario file, relative to the case file, or a \
                     builtin: name (e.g. scenario = \"builtin:scenarios/thesis/ch3-case2.toml\")",
                )),
                Some(None) => {
                    return Err(p.err_at(scenario_line, "`scenario` must be a string (a path)"))
                }
                Some(Some(s)) if s.trim().is_empty() => {
                    return Err(p.err_at(scenario_line, "`scenario` is empty; expected a path"))
                }
                Some(Some(s)) => p.resolve(s),
            };

        let kinds = p.models(root)?;

        let mut overrides = Vec::new();
        if let Some(item) = root.get("set") {
            let table = item
                .as_table_like()
                .ok_or_else(|| p.err_at(p.key_line(root, "set"), "`set` must be a table"))?;
            p.flatten_set(table, "", &mut overrides)?;
        }

        let default_tolerance = match root.get("tolerance") {
            None => Tolerance::default(),
            Some(item) => {
                let line = p.key_line(root, "tolerance");
                let table = item.as_table_like().ok_or_else(|| {
                    p.err_at(line, "`tolerance` must be a table of abs and/or rel")
                })?;
                p.allowed_keys(table, "tolerance", TOLERANCE_KEYS)?;
                p.tolerance(table, "tolerance")?
            }
        };

        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "case".into());
        for kind in ModelKind::ALL {
            if root.contains_key(kind.name()) && !kinds.iter().any(|(k, _)| *k == kind) {
                return Err(p.err_at(
                    p.key_line(root, kind.name()),
                    format!(
                        "[{kind}] is given but `models` does not name {kind}; add it to `models` or \
                         remove the table"
                    ),
                ));
            }
        }
        let mut models = Vec::new();
        for (kind, _) in &kinds {
            models.push(p.model_case(root, *kind, &default_tolerance, &stem)?);
        }

        Ok(Case {
            path: path.to_path_buf(),
            name: name.to_string(),
            text: text.to_string(),
            description,
            scenario,
            overrides,
            models,
        })
    }
}

struct Parser<'a> {
    path: &'a Path,
    text: &'a str,
    dir: &'a Path,
}

fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

fn number(item: &Item) -> Option<f64> {
    match item.as_value()? {
        Value::Integer(i) => Some(*i.value() as f64),
        Value::Float(f) => Some(*f.value()),
        _ => None,
    }
}

/// Whether a table is a figure's `{ value, abs, rel }` rather than a group of figures.
fn is_spec(table: &dyn TableLike) -> bool {
    table.iter().all(|(k, _)| SPEC_KEYS.contains(&k))
}

/// The known signal of that name: its table, column and unit.
fn signal_named(name: &str) -> Option<(SignalTable, usize, &'static str)> {
    if name == "time_s" {
        return None;
    }
    if let Some(i) = SIGNALS.iter().position(|s| s.name == name) {
        return Some((SignalTable::Timeseries, i, SIGNALS[i].unit));
    }
    MECHANISM_SIGNALS
        .iter()
        .position(|s| s.name == name)
        .map(|i| (SignalTable::Mechanism, i, MECHANISM_SIGNALS[i].unit))
}

fn closest<'n>(name: &str, names: impl Iterator<Item = &'n str>) -> Option<&'n str> {
    names
        .map(|n| (edit_distance(n, name), n))
        .filter(|(d, _)| *d <= 3)
        .min()
        .map(|(_, n)| n)
}

impl Parser<'_> {
    fn err(&self, span: Option<Range<usize>>, message: impl Into<String>) -> RegressError {
        let line = span.map(|s| line_of_offset(self.text, s.start));
        RegressError::new(self.path, line, message)
    }

    fn err_at(&self, line: Option<usize>, message: impl Into<String>) -> RegressError {
        RegressError::new(self.path, line, message)
    }

    fn key_line(&self, table: &dyn TableLike, key: &str) -> Option<usize> {
        let (k, item) = table.get_key_value(key)?;
        k.span()
            .or_else(|| item.span())
            .map(|s| line_of_offset(self.text, s.start))
    }

    /// A path as written in the case: `builtin:` names as they are, relative paths
    /// against the case file's folder.
    fn resolve(&self, s: &str) -> PathBuf {
        if s.starts_with(crate::builtin::PREFIX) {
            PathBuf::from(s)
        } else {
            self.dir.join(s)
        }
    }

    fn allowed_keys(&self, table: &dyn TableLike, name: &str, allowed: &[&str]) -> Result<()> {
        for (k, _) in table.iter() {
            if !allowed.contains(&k) {
                let hint = closest(k, allowed.iter().copied())
                    .map(|c| format!(" (did you mean {c}?)"))
                    .unwrap_or_default();
                let place = if name.is_empty() {
                    "at the top of a case file".to_string()
                } else {
                    format!("in [{name}]")
                };
                return Err(self.err_at(
                    self.key_line(table, k),
                    format!(
                        "unknown key `{k}` {place}; the keys allowed there are {}{hint}",
                        allowed.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    fn models(&self, root: &dyn TableLike) -> Result<Vec<(ModelKind, Option<usize>)>> {
        let line = self.key_line(root, "models");
        let known = ModelKind::ALL.map(|k| format!("\"{k}\"")).join(", ");
        let expected = format!("expected models = [...] with one or more of {known}");
        let Some(item) = root.get("models") else {
            return Err(self.err(None, format!("no `models`: {expected}")));
        };
        let array = item
            .as_array()
            .ok_or_else(|| self.err_at(line, format!("`models` must be an array; {expected}")))?;
        let mut kinds: Vec<(ModelKind, Option<usize>)> = Vec::new();
        for v in array.iter() {
            let s = v.as_str().ok_or_else(|| {
                self.err_at(line, format!("`models` holds a non-string; {expected}"))
            })?;
            let kind: ModelKind = s
                .parse()
                .map_err(|e: String| self.err_at(line, format!("in `models`: {e}")))?;
            if kinds.iter().any(|(k, _)| *k == kind) {
                return Err(self.err_at(line, format!("`models` names {kind} twice")));
            }
            kinds.push((kind, line));
        }
        if kinds.is_empty() {
            return Err(self.err_at(line, format!("`models` is empty; {expected}")));
        }
        Ok(kinds)
    }

    /// `[set]` as `dotted.key=value` overrides, in the file's order.
    fn flatten_set(
        &self,
        table: &dyn TableLike,
        prefix: &str,
        out: &mut Vec<String>,
    ) -> Result<()> {
        for (k, item) in table.iter() {
            let key = join(prefix, k);
            if let Some(sub) = item.as_table_like() {
                self.flatten_set(sub, &key, out)?;
                continue;
            }
            let Some(value) = item.as_value() else {
                return Err(self.err_at(
                    self.key_line(table, k),
                    format!("[set] {key}: expected a value (a number, a bool, a string)"),
                ));
            };
            let repr = match value.as_str() {
                Some(s) if PATH_KEYS.contains(&key.as_str()) => {
                    Value::from(self.resolve(s).display().to_string()).to_string()
                }
                _ => {
                    let mut bare = value.clone();
                    bare.decor_mut().clear();
                    bare.to_string()
                }
            };
            out.push(format!("{key}={}", repr.trim()));
        }
        Ok(())
    }

    fn non_negative(&self, table: &dyn TableLike, key: &str, place: &str) -> Result<Option<f64>> {
        let Some(item) = table.get(key) else {
            return Ok(None);
        };
        let line = self.key_line(table, key);
        let v = number(item)
            .ok_or_else(|| self.err_at(line, format!("{place}: `{key}` must be a number ≥ 0")))?;
        if !(v.is_finite() && v >= 0.0) {
            return Err(self.err_at(
                line,
                format!("{place}: the tolerance {key} = {v} is not allowed; expected a finite number ≥ 0"),
            ));
        }
        Ok(Some(v))
    }

    fn tolerance(&self, table: &dyn TableLike, place: &str) -> Result<Tolerance> {
        Ok(Tolerance {
            abs: self.non_negative(table, "abs", place)?,
            rel: self.non_negative(table, "rel", place)?,
        })
    }

    fn model_case(
        &self,
        root: &dyn TableLike,
        kind: ModelKind,
        default_tolerance: &Tolerance,
        stem: &str,
    ) -> Result<ModelCase> {
        let mut case = ModelCase {
            model: kind,
            figures: Vec::new(),
            signals: None,
        };
        let Some(item) = root.get(kind.name()) else {
            return Ok(case);
        };
        let table = item.as_table_like().ok_or_else(|| {
            self.err_at(
                self.key_line(root, kind.name()),
                format!("`{kind}` must be a table ([{kind}.figures], [{kind}.signals])"),
            )
        })?;
        self.allowed_keys(table, kind.name(), MODEL_KEYS)?;
        if let Some(item) = table.get("figures") {
            let figures = item.as_table_like().ok_or_else(|| {
                self.err_at(
                    self.key_line(table, "figures"),
                    format!("`{kind}.figures` must be a table of figures"),
                )
            })?;
            let path = vec![kind.name().to_string(), "figures".to_string()];
            self.figures(figures, &path, "", default_tolerance, &mut case.figures)?;
        }
        if let Some(item) = table.get("signals") {
            let signals = item.as_table_like().ok_or_else(|| {
                self.err_at(
                    self.key_line(table, "signals"),
                    format!("`{kind}.signals` must be a table"),
                )
            })?;
            case.signals = Some(self.signals(signals, kind, stem)?);
        }
        Ok(case)
    }

    fn figures(
        &self,
        table: &dyn TableLike,
        key_path: &[String],
        prefix: &str,
        default_tolerance: &Tolerance,
        out: &mut Vec<Figure>,
    ) -> Result<()> {
        for (k, item) in table.iter() {
            let name = join(prefix, k);
            let line = self.key_line(table, k);
            let mut path = key_path.to_vec();
            path.push(k.to_string());
            let (expected, own) = if let Some(v) = number(item) {
                (Some(v), Tolerance::default())
            } else if let Some(sub) = item.as_table_like() {
                if !is_spec(sub) {
                    self.figures(sub, &path, &name, default_tolerance, out)?;
                    continue;
                }
                let value = match sub.get("value") {
                    None => None,
                    Some(v) => Some(number(v).ok_or_else(|| {
                        self.err_at(line, format!("{name}: `value` must be a number"))
                    })?),
                };
                (value, self.tolerance(sub, &name)?)
            } else {
                return Err(self.err_at(
                    line,
                    format!("{name}: expected a number or {{ value = …, abs = …, rel = … }}"),
                ));
            };
            if let Some((_, why)) = NOT_FIGURES.iter().find(|(n, _)| *n == name) {
                return Err(
                    self.err_at(line, format!("{name} cannot be a regression figure: {why}"))
                );
            }
            if out.iter().any(|f| f.name == name) {
                return Err(self.err_at(line, format!("the figure {name} is given twice")));
            }
            let tolerance = if own.is_given() {
                own
            } else {
                *default_tolerance
            };
            if !tolerance.is_given() {
                return Err(self.err_at(
                    line,
                    format!(
                        "{name} has no tolerance: give abs and/or rel with it \
                         ({name} = {{ value = …, rel = 1e-6 }}) or in [tolerance]"
                    ),
                ));
            }
            out.push(Figure {
                name,
                key_path: path,
                line,
                expected,
                tolerance,
            });
        }
        Ok(())
    }

    fn signals(&self, table: &dyn TableLike, kind: ModelKind, stem: &str) -> Result<SignalSet> {
        let place = format!("[{kind}.signals]");
        let reference = match table.get("reference") {
            None => self.dir.join(format!("{stem}.{kind}.csv")),
            Some(item) => match item.as_str() {
                Some(s) if !s.trim().is_empty() => self.dir.join(s),
                _ => {
                    return Err(self.err_at(
                        self.key_line(table, "reference"),
                        format!("{place}: `reference` must be the path of a CSV file"),
                    ))
                }
            },
        };
        let every = match table.get("every") {
            None => DEFAULT_EVERY,
            Some(item) => {
                let line = self.key_line(table, "every");
                match item.as_value().and_then(Value::as_integer) {
                    Some(n) if n >= 1 => usize::try_from(n).unwrap_or(usize::MAX),
                    _ => {
                        return Err(self.err_at(
                            line,
                            format!("{place}: `every` must be an integer ≥ 1 (output samples per reference row)"),
                        ))
                    }
                }
            }
        };
        let mut checks = Vec::new();
        let mut seen = BTreeSet::new();
        for (k, item) in table.iter() {
            if SIGNAL_SET_KEYS.contains(&k) {
                continue;
            }
            let line = self.key_line(table, k);
            let Some((source, column, unit)) = signal_named(k) else {
                let names = SIGNALS
                    .iter()
                    .chain(MECHANISM_SIGNALS.iter())
                    .map(|s| s.name)
                    .filter(|n| *n != "time_s");
                let hint = closest(k, names)
                    .map(|c| format!(" (did you mean {c}?)"))
                    .unwrap_or_default();
                return Err(self.err_at(
                    line,
                    format!(
                        "{place}: no signal `{k}`: expected a column of timeseries.csv or \
                         mechanism.csv{hint}, or reference/every"
                    ),
                ));
            };
            if source == SignalTable::Mechanism && kind != ModelKind::Multibody {
                return Err(self.err_at(
                    line,
                    format!("{place}: {k} is a mechanism.csv signal, which only the multibody model has"),
                ));
            }
            if !seen.insert(k.to_string()) {
                return Err(self.err_at(line, format!("{place}: {k} is given twice")));
            }
            let spec = item
                .as_table_like()
                .filter(|t| {
                    t.iter()
                        .all(|(key, _)| SIGNAL_TOLERANCE_KEYS.contains(&key))
                })
                .ok_or_else(|| {
                    self.err_at(
                        line,
                        format!("{place}: {k}: expected {{ rms = …, max = … }} (bounds in {unit})"),
                    )
                })?;
            let rms = self.non_negative(spec, "rms", k)?;
            let max = self.non_negative(spec, "max", k)?;
            if rms.is_none() && max.is_none() {
                return Err(self.err_at(
                    line,
                    format!("{place}: {k} has no tolerance: give rms and/or max (in {unit})"),
                ));
            }
            checks.push(SignalCheck {
                name: k.to_string(),
                unit,
                table: source,
                column,
                rms,
                max,
                line,
            });
        }
        if checks.is_empty() {
            return Err(self.err(
                None,
                format!("{place} names no signal to check; e.g. buoy_position_m = {{ rms = 1e-6, max = 1e-5 }}"),
            ));
        }
        Ok(SignalSet {
            reference,
            every,
            checks,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CASE: &str = r#"
# A case.
format = 1
description = "chapter 3 case 2, backlash"
scenario = "../../assets/scenarios/thesis/ch3-case2.toml"
models = ["lumped", "multibody"]

[set]
simulation.duration_s = 20.0
"simulation.window_s" = 8
frame.urdf = "heavy.urdf"
wave.kind = "regular"

[tolerance]
rel = 1e-6

[lumped.figures]
generated_energy_j = 80.9    # J

[multibody.figures]
generated_energy_j = { value = 81.0, rel = 1e-5 }
energy_audit.residual_j = { value = -1.08, abs = 1e-4 }
"window_energy.brake_j" = 3.5
clutch_engagements = { abs = 0 }

[multibody.signals]
every = 5
rack_mesh_up_force_n = { rms = 0.01, max = 0.1 }
buoy_position_m = { max = 1e-5 }
"#;

    fn parse(text: &str) -> Result<Case> {
        Case::parse(text, Path::new("tests/regression/x.toml"), "x")
    }

    #[test]
    fn a_case_reads_with_its_figures_signals_and_overrides() {
        let c = parse(CASE).unwrap();
        assert_eq!(
            c.scenario,
            Path::new("tests/regression/../../assets/scenarios/thesis/ch3-case2.toml")
        );
        assert_eq!(
            c.overrides,
            [
                "simulation.duration_s=20.0",
                "simulation.window_s=8",
                "frame.urdf=\"tests/regression/heavy.urdf\"",
                "wave.kind=\"regular\"",
            ]
        );
        assert_eq!(c.models.len(), 2);
        let l = &c.models[0];
        assert_eq!(l.model, ModelKind::Lumped);
        assert_eq!(l.figures[0].expected, Some(80.9));
        assert_eq!(l.figures[0].tolerance.rel, Some(1e-6));
        assert_eq!(l.figures[0].line, Some(18));
        assert!(l.signals.is_none());
        let m = &c.models[1];
        let names: Vec<&str> = m.figures.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "generated_energy_j",
                "energy_audit.residual_j",
                "window_energy.brake_j",
                "clutch_engagements"
            ]
        );
        assert_eq!(
            m.figures[0].tolerance,
            Tolerance {
                abs: None,
                rel: Some(1e-5)
            }
        );
        assert_eq!(
            m.figures[1].tolerance,
            Tolerance {
                abs: Some(1e-4),
                rel: None
            }
        );
        assert_eq!(
            m.figures[1].key_path,
            ["multibody", "figures", "energy_audit", "residual_j"]
        );
        assert_eq!(
            m.figures[2].key_path,
            ["multibody", "figures", "window_energy.brake_j"]
        );
        assert_eq!(m.figures[2].tolerance.rel, Some(1e-6));
        assert_eq!(m.figures[3].expected, None);
        let s = m.signals.as_ref().unwrap();
        assert_eq!(s.every, 5);
        assert_eq!(s.reference, Path::new("tests/regression/x.multibody.csv"));
        assert_eq!(s.checks[0].table, SignalTable::Mechanism);
        assert_eq!(s.checks[0].column, 0);
        assert_eq!(s.checks[1].table, SignalTable::Timeseries);
        assert_eq!(SIGNALS[s.checks[1].column].name, "buoy_position_m");
        assert_eq!(s.checks[1].rms, None);
    }

    #[test]
    fn tolerances_allow_the_larger_bound() {
        let t = Tolerance {
            abs: Some(1e-3),
            rel: Some(1e-2),
        };
        assert_eq!(t.allowed(1.0), 1e-2);
        assert_eq!(t.allowed(0.01), 1e-3);
        assert_eq!(
            Tolerance {
                abs: None,
                rel: Some(0.1)
            }
            .allowed(-20.0),
            2.0
        );
        assert_eq!(t.describe(), "abs 1e-3 | rel 1e-2");
        assert_eq!(
            Tolerance {
                abs: Some(0.0),
                rel: None
            }
            .describe(),
            "abs 0"
        );
    }

    fn error_of(text: &str) -> String {
        parse(text).unwrap_err().to_string()
    }

    #[test]
    fn bad_cases_name_the_file_line_and_what_was_expected() {
        let head = "format = 1\nscenario = \"s.toml\"\nmodels = [\"multibody\"]\n";
        let e = error_of("format = 2\nscenario = \"s.toml\"\nmodels = [\"lumped\"]\n");
        assert!(
            e.starts_with("tests/regression/x.toml:1: format = 2"),
            "{e}"
        );
        assert!(e.contains("reads format = 1"), "{e}");
        let e = error_of("scenario = \"s.toml\"\nmodels = [\"lumped\"]\n");
        assert!(e.contains("no `format`"), "{e}");
        let e = error_of(&format!(
            "{head}[multibody.figures]\ngenerated_energy_j = {{ value = 1, rel = -1e-6 }}\n"
        ));
        assert!(e.starts_with("tests/regression/x.toml:5:"), "{e}");
        assert!(
            e.contains("rel = -0.000001 is not allowed") || e.contains("rel = -1e-6"),
            "{e}"
        );
        assert!(e.contains("≥ 0"), "{e}");
        let e = error_of(&format!(
            "{head}[multibody.figures]\ngenerated_energy_j = 1\n"
        ));
        assert!(e.contains("has no tolerance"), "{e}");
        let e = error_of(&format!(
            "{head}[multibody.figures]\nwall_time_s = {{ value = 1, rel = 1 }}\n"
        ));
        assert!(e.contains("wall-clock"), "{e}");
        let e = error_of(&format!(
            "{head}[multibody.signals]\nrack_mesh_up_forse_n = {{ rms = 1 }}\n"
        ));
        assert!(e.contains("tests/regression/x.toml:5:"), "{e}");
        assert!(e.contains("did you mean rack_mesh_up_force_n?"), "{e}");
        let e = error_of(&format!(
            "{head}[multibody.signals]\nbuoy_position_m = {{ rms = -1 }}\n"
        ));
        assert!(e.contains("not allowed"), "{e}");
        let e = error_of(&format!(
            "{head}[multibody.signals]\nbuoy_position_m = {{}}\n"
        ));
        assert!(e.contains("has no tolerance"), "{e}");
        let e = error_of("format = 1\nscenario = \"s.toml\"\nmodels = [\"lumped\"]\n[lumped.signals]\nrack_mesh_up_force_n = { rms = 1 }\n");
        assert!(e.contains("only the multibody model"), "{e}");
        let e = error_of(
            "format = 1\nscenario = \"s.toml\"\nmodels = [\"lumped\"]\n[multibody.figures]\n",
        );
        assert!(e.contains("[multibody] is given"), "{e}");
        let e = error_of("format = 1\nscenario = \"s.toml\"\nmodels = [\"rigid\"]\n");
        assert!(e.contains("unknown model"), "{e}");
        let e = error_of("format = 1\nscenario = \"s.toml\"\nmodel = [\"lumped\"]\n");
        assert!(
            e.contains("unknown key `model`") && e.contains("did you mean models?"),
            "{e}"
        );
        let e = error_of("format = 1\nscenario = \"s.toml\nmodels = []\n");
        assert!(e.contains("not valid TOML"), "{e}");
    }

    #[test]
    fn builtin_scenarios_are_not_resolved() {
        let c = parse("format = 1\nscenario = \"builtin:scenarios/thesis/ch3-case1.toml\"\nmodels = [\"lumped\"]\n").unwrap();
        assert_eq!(
            c.scenario,
            Path::new("builtin:scenarios/thesis/ch3-case1.toml")
        );
        assert_eq!(c.models[0].figures, []);
    }
}
