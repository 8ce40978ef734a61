//! The sweep file: reading and checking it.
//!
//! Top-level keys: `format` (must be 1), `scenario` (a path relative to the sweep file's
//! folder, an absolute path, or a `builtin:` name), `models` (default `["lumped"]`), and
//! the tables `[set]`, `[axes]`, `[pairs]`, `[replicates]`. Keys inside the tables are dotted scenario
//! keys, best quoted (`"wave.height_m" = …`); unquoted dotted keys work too and keep the
//! order they are written in.
//!
//! An axis is a list of values (numbers, booleans or strings, no two equal) or a range
//! of numbers: `{ from, to, step }` gives from, from + step, … up to `to` (included when
//! it falls on the grid within 10⁻⁹ of a step), `{ from, to, count }` gives `count`
//! evenly spaced values from `from` to `to` inclusive. Range values are rounded to 12
//! significant digits, so `0.05 + 2 × 0.05` is 0.15. An empty axis, a zero or negative
//! step or a count below 1 is an error. `[set]` gives one value per key; `[pairs]` gives
//! lists of one common length P: each grid point runs P times, the j-th time with every
//! pair key at its j-th value. `[replicates]` gives one key and a list (or range) of R
//! values: each grid point and pairing runs R times, the r-th time with the key at its
//! r-th value — a perturbation that shows how far a chaotic run's figures spread, not a
//! design axis. results.csv names its column [`REPLICATE_PREFIX`] + key.

use std::collections::BTreeSet;
use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::{Result, SweepError};
use crate::model::ModelKind;
use crate::scenario::line_of_offset;

/// The version of the sweep-file format this reader takes.
pub const FORMAT: i64 = 1;

/// The top-level keys of a sweep file.
const TOP_KEYS: [&str; 7] = [
    "format",
    "scenario",
    "models",
    "set",
    "axes",
    "pairs",
    "replicates",
];

/// How results.csv (and optima.csv) mark the column of the replicate key:
/// `replicate:buoy.initial_position_m`. The mark travels with the table (merged shards,
/// a copied CSV, pandas), so a reader tells a replicate from a design axis from the
/// table alone.
pub const REPLICATE_PREFIX: &str = "replicate:";

/// Most runs a sweep may have.
pub const MAX_RUNS: usize = 1_000_000;

/// One value of an axis, a pairing or `[set]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Value {
    /// An integer.
    Integer(i64),
    /// A number.
    Float(f64),
    /// A flag.
    Bool(bool),
    /// A word (`memory`, `auto`, …).
    Text(String),
}

impl Value {
    /// The value as a number, for numbers.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Integer(i) => Some(*i as f64),
            Value::Float(x) => Some(*x),
            _ => None,
        }
    }

    /// The value as a TOML literal (what `--set key=…` takes): floats in their shortest
    /// form that reads back exactly, strings quoted.
    pub fn toml_literal(&self) -> String {
        match self {
            Value::Integer(i) => i.to_string(),
            Value::Float(x) => format!("{x:?}"),
            Value::Bool(b) => b.to_string(),
            Value::Text(s) => toml::Value::String(s.clone()).to_string(),
        }
    }

    /// The value as a cell of results.csv: numbers in their shortest exact form
    /// (`78`, `0.05`), flags `true`/`false`, words as they are.
    pub fn cell(&self) -> String {
        match self {
            Value::Integer(i) => i.to_string(),
            Value::Float(x) => format!("{x}"),
            Value::Bool(b) => b.to_string(),
            Value::Text(s) => s.clone(),
        }
    }

    /// Whether two values are the same setting (78 and 78.0 are).
    fn same(&self, other: &Value) -> bool {
        match (self.as_f64(), other.as_f64()) {
            (Some(a), Some(b)) => a == b,
            _ => self == other,
        }
    }
}

/// An axis: a dotted scenario key and its values.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Axis {
    /// The dotted scenario key.
    pub key: String,
    /// Its values, in order.
    pub values: Vec<Value>,
    /// The line of the key in the sweep file.
    #[serde(skip)]
    pub line: Option<usize>,
}

/// Pairings: keys whose values go together, each grid point run under each pairing.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pairs {
    /// The dotted scenario keys.
    pub keys: Vec<String>,
    /// The pairings: each a value per key.
    pub pairings: Vec<Vec<Value>>,
    /// The line of each key.
    #[serde(skip)]
    pub lines: Vec<Option<usize>>,
}

/// A checked sweep file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sweep {
    /// The sweep file, as given.
    pub source: PathBuf,
    /// The base scenario, resolved against the sweep file's folder.
    pub scenario: PathBuf,
    /// The models, each run of the grid under each.
    #[serde(serialize_with = "model_names")]
    pub models: Vec<ModelKind>,
    /// Overrides of every run: (dotted key, value, line).
    #[serde(skip)]
    pub set: Vec<(String, Value, Option<usize>)>,
    /// The axes, in the order written.
    pub axes: Vec<Axis>,
    /// The pairings (none: one pairing with no keys).
    pub pairs: Option<Pairs>,
    /// The replicates: one key and its values, every grid point and pairing run under
    /// each (none: one run).
    pub replicates: Option<Axis>,
}

fn model_names<S: serde::Serializer>(
    m: &[ModelKind],
    s: S,
) -> std::result::Result<S::Ok, S::Error> {
    s.collect_seq(m.iter().map(|k| k.name()))
}

/// A parsed value with where its key is written.
struct Leaf<'a> {
    key: String,
    item: &'a toml_edit::Item,
    start: usize,
}

/// The reader's state: the text and its name for messages.
struct Reader<'t> {
    origin: String,
    text: &'t str,
}

impl Reader<'_> {
    fn err(&self, start: Option<usize>, key: &str, message: impl Into<String>) -> SweepError {
        SweepError::Invalid {
            origin: self.origin.clone(),
            line: start.map(|s| line_of_offset(self.text, s)),
            key: key.to_string(),
            message: message.into(),
        }
    }

    fn line(&self, start: usize) -> Option<usize> {
        Some(line_of_offset(self.text, start))
    }

    /// The leaves of a table of dotted keys, in the order they are written: a value that
    /// is not a table, or a range table (one with `from`), ends a key.
    fn leaves<'d>(
        &self,
        table: &'d dyn toml_edit::TableLike,
        prefix: &str,
        out: &mut Vec<Leaf<'d>>,
    ) {
        for (k, item) in table.iter() {
            let key = if prefix.is_empty() {
                k.to_string()
            } else {
                format!("{prefix}.{k}")
            };
            let start = table
                .get_key_value(k)
                .and_then(|(key, _)| key.span())
                .map(|s: Range<usize>| s.start)
                .unwrap_or(usize::MAX);
            match item.as_table_like() {
                Some(sub) if !sub.contains_key("from") => self.leaves(sub, &key, out),
                _ => out.push(Leaf { key, item, start }),
            }
        }
    }

    /// A scalar value.
    fn scalar(&self, leaf: &Leaf, v: &toml_edit::Value) -> Result<Value> {
        Ok(match v {
            toml_edit::Value::Integer(i) => Value::Integer(*i.value()),
            toml_edit::Value::Float(x) => {
                let x = *x.value();
                if !x.is_finite() {
                    return Err(self.err(
                        Some(leaf.start),
                        &leaf.key,
                        format!("expected a finite number, found {x}"),
                    ));
                }
                Value::Float(x)
            }
            toml_edit::Value::Boolean(b) => Value::Bool(*b.value()),
            toml_edit::Value::String(s) => Value::Text(s.value().clone()),
            _ => {
                return Err(self.err(
                    Some(leaf.start),
                    &leaf.key,
                    "expected a number, a boolean or a string",
                ))
            }
        })
    }

    /// A number of a range table.
    fn number(&self, leaf: &Leaf, t: &dyn toml_edit::TableLike, name: &str) -> Result<f64> {
        let Some(item) = t.get(name) else {
            return Err(self.err(
                Some(leaf.start),
                &leaf.key,
                format!("a range needs `{name}`"),
            ));
        };
        let v = item.as_value().and_then(|v| match v {
            toml_edit::Value::Integer(i) => Some(*i.value() as f64),
            toml_edit::Value::Float(x) => Some(*x.value()),
            _ => None,
        });
        match v {
            Some(x) if x.is_finite() => Ok(x),
            _ => Err(self.err(
                Some(leaf.start),
                &leaf.key,
                format!("`{name}` of a range must be a finite number"),
            )),
        }
    }

    /// The values of an axis or a pair key: a list or a range.
    fn values(&self, leaf: &Leaf) -> Result<Vec<Value>> {
        let values = if let Some(t) = leaf.item.as_table_like() {
            self.range(leaf, t)?
        } else if let Some(arr) = leaf.item.as_array() {
            arr.iter()
                .map(|v| self.scalar(leaf, v))
                .collect::<Result<Vec<_>>>()?
        } else {
            return Err(self.err(
                Some(leaf.start),
                &leaf.key,
                "expected a list of values [a, b, …] or a range { from, to, step } or { from, to, count }",
            ));
        };
        if values.is_empty() {
            return Err(self.err(
                Some(leaf.start),
                &leaf.key,
                "the axis is empty: give at least one value",
            ));
        }
        for (i, v) in values.iter().enumerate() {
            if values[..i].iter().any(|w| w.same(v)) {
                return Err(self.err(
                    Some(leaf.start),
                    &leaf.key,
                    format!("the value {} is given twice", v.cell()),
                ));
            }
        }
        Ok(values)
    }

    /// The values of a range table.
    fn range(&self, leaf: &Leaf, t: &dyn toml_edit::TableLike) -> Result<Vec<Value>> {
        for (k, _) in t.iter() {
            if !["from", "to", "step", "count"].contains(&k) {
                return Err(self.err(
                    Some(leaf.start),
                    &leaf.key,
                    format!("unknown key `{k}` in a range; a range has from, to and one of step or count"),
                ));
            }
        }
        let from = self.number(leaf, t, "from")?;
        let to = self.number(leaf, t, "to")?;
        if to < from {
            return Err(self.err(
                Some(leaf.start),
                &leaf.key,
                format!("the range goes from {from} down to {to}: `to` must not be below `from`"),
            ));
        }
        let clean = |x: f64| -> f64 { format!("{x:.11e}").parse().unwrap_or(x) };
        match (t.get("step"), t.get("count")) {
            (Some(_), Some(_)) => Err(self.err(
                Some(leaf.start),
                &leaf.key,
                "a range takes one of step and count, not both",
            )),
            (None, None) => Err(self.err(
                Some(leaf.start),
                &leaf.key,
                "a range needs a step or a count",
            )),
            (Some(_), None) => {
                let step = self.number(leaf, t, "step")?;
                if step <= 0.0 {
                    return Err(self.err(
                        Some(leaf.start),
                        &leaf.key,
                        format!("the step must be positive, found {step}"),
                    ));
                }
                let n = ((to - from) / step + 1e-9).floor();
                if n + 1.0 > MAX_RUNS as f64 {
                    return Err(self.err(
                        Some(leaf.start),
                        &leaf.key,
                        format!("the range has {n} values; at most {MAX_RUNS}"),
                    ));
                }
                Ok((0..=n as usize)
                    .map(|k| Value::Float(clean(from + k as f64 * step)))
                    .collect())
            }
            (None, Some(c)) => {
                let count = c.as_integer().unwrap_or(0);
                if count < 1 || count as usize > MAX_RUNS {
                    return Err(self.err(
                        Some(leaf.start),
                        &leaf.key,
                        format!("the count must be an integer from 1 to {MAX_RUNS}"),
                    ));
                }
                if count == 1 {
                    return Ok(vec![Value::Float(from)]);
                }
                let n = (count - 1) as f64;
                Ok((0..count)
                    .map(|k| {
                        let x = if k == count - 1 {
                            to
                        } else {
                            clean(from + (to - from) * k as f64 / n)
                        };
                        Value::Float(x)
                    })
                    .collect())
            }
        }
    }

    /// The dotted keys of a table, in order, with their items.
    fn table_leaves<'d>(&self, doc: &'d toml_edit::Table, name: &str) -> Result<Vec<Leaf<'d>>> {
        let Some(item) = doc.get(name) else {
            return Ok(Vec::new());
        };
        let start = doc
            .get_key_value(name)
            .and_then(|(k, _)| k.span())
            .map(|s| s.start);
        let Some(t) = item.as_table_like() else {
            return Err(self.err(
                start,
                name,
                format!("expected a table [{name}] of dotted scenario keys"),
            ));
        };
        let mut out = Vec::new();
        self.leaves(t, "", &mut out);
        out.sort_by_key(|l| l.start);
        Ok(out)
    }
}

/// Where key `k` of the sweep file's top table starts.
fn key_start(root: &toml_edit::Table, k: &str) -> Option<usize> {
    root.get_key_value(k)
        .and_then(|(key, _)| key.span())
        .map(|s| s.start)
}

/// Checks the top table's keys and its `format`.
fn check_head(r: &Reader, root: &toml_edit::Table) -> Result<()> {
    let start_of = |k: &str| key_start(root, k);
    for (k, _) in root.iter() {
        if !TOP_KEYS.contains(&k) {
            return Err(r.err(
                start_of(k),
                k,
                format!("unknown key; a sweep file has {}", TOP_KEYS.join(", ")),
            ));
        }
    }
    match root.get("format").and_then(|i| i.as_integer()) {
        Some(FORMAT) => {}
        Some(f) => {
            return Err(r.err(
                start_of("format"),
                "format",
                format!("this wec reads sweep format {FORMAT}, the file is format {f}"),
            ))
        }
        None => {
            return Err(r.err(
                start_of("format"),
                "format",
                format!("expected `format = {FORMAT}` (the version of the sweep-file format)"),
            ))
        }
    }
    Ok(())
}

/// The `models` list (default the lumped model alone).
fn models_of(r: &Reader, root: &toml_edit::Table) -> Result<Vec<ModelKind>> {
    let start_of = |k: &str| key_start(root, k);
    Ok(match root.get("models") {
        None => vec![ModelKind::Lumped],
        Some(item) => {
            let bad = || {
                r.err(
                    start_of("models"),
                    "models",
                    "expected a list of model names, e.g. [\"lumped\"] or [\"lumped\", \"multibody\"]",
                )
            };
            let arr = item.as_array().ok_or_else(bad)?;
            let mut models = Vec::new();
            for v in arr.iter() {
                let name = v.as_str().ok_or_else(bad)?;
                let m: ModelKind = name
                    .parse()
                    .map_err(|e: String| r.err(start_of("models"), "models", e))?;
                if models.contains(&m) {
                    return Err(r.err(start_of("models"), "models", format!("{m} is given twice")));
                }
                models.push(m);
            }
            if models.is_empty() {
                return Err(bad());
            }
            models
        }
    })
}

/// The `[pairs]` table: keys that change together, value by value (`once` refuses a key
/// given twice in the file).
fn pairs_of(
    r: &Reader,
    root: &toml_edit::Table,
    once: &mut dyn FnMut(&Leaf) -> Result<()>,
) -> Result<Option<Pairs>> {
    let pair_leaves = r.table_leaves(root, "pairs")?;
    Ok(if pair_leaves.is_empty() {
        None
    } else {
        let mut keys = Vec::new();
        let mut lines = Vec::new();
        let mut columns: Vec<Vec<Value>> = Vec::new();
        for leaf in &pair_leaves {
            once(leaf)?;
            let values = r.values(leaf)?;
            if let Some(first) = columns.first() {
                if first.len() != values.len() {
                    return Err(r.err(
                        Some(leaf.start),
                        &leaf.key,
                        format!(
                            "every key of [pairs] needs the same number of values: {} has {}, {} has {}",
                            keys[0],
                            first.len(),
                            leaf.key,
                            values.len()
                        ),
                    ));
                }
            }
            keys.push(leaf.key.clone());
            lines.push(r.line(leaf.start));
            columns.push(values);
        }
        let n = columns[0].len();
        let pairings = (0..n)
            .map(|j| columns.iter().map(|c| c[j].clone()).collect())
            .collect();
        Some(Pairs {
            keys,
            pairings,
            lines,
        })
    })
}

/// The `[replicates]` table: one key and its values (`once` refuses a key given twice in
/// the file).
fn replicates_of(
    r: &Reader,
    root: &toml_edit::Table,
    once: &mut dyn FnMut(&Leaf) -> Result<()>,
) -> Result<Option<Axis>> {
    let leaves = r.table_leaves(root, "replicates")?;
    let Some(leaf) = leaves.first() else {
        if root.contains_key("replicates") {
            return Err(r.err(
                key_start(root, "replicates"),
                "replicates",
                "the table is empty: give one dotted scenario key and its values, e.g. \
                 \"buoy.initial_position_m\" = [0.0, 1e-6, 2e-6]",
            ));
        }
        return Ok(None);
    };
    if let Some(second) = leaves.get(1) {
        return Err(r.err(
            Some(second.start),
            &second.key,
            format!(
                "[replicates] takes one key (the perturbation every run is repeated under), \
                 it already has {}; vary more keys with [axes] or [pairs]",
                leaf.key
            ),
        ));
    }
    once(leaf)?;
    if leaf.item.as_array().is_some_and(|a| a.is_empty()) {
        return Err(r.err(
            Some(leaf.start),
            &leaf.key,
            "the replicate list is empty: give at least one value",
        ));
    }
    Ok(Some(Axis {
        key: leaf.key.clone(),
        values: r.values(leaf)?,
        line: r.line(leaf.start),
    }))
}

impl Sweep {
    /// Reads and checks a sweep file (a path, or a `builtin:` name).
    pub fn load(path: &Path) -> Result<Sweep> {
        let text = crate::builtin::read_to_string(path).map_err(|source| SweepError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Checks the text of a sweep file read from `path` (relative scenario paths are
    /// resolved against its folder). The scenarios are not loaded here: see
    /// [`Sweep::check_keys`] and [`Sweep::scenario`].
    pub fn parse(text: &str, path: &Path) -> Result<Sweep> {
        let r = Reader {
            origin: path.display().to_string(),
            text,
        };
        let doc = toml_edit::ImDocument::parse(text).map_err(|e| {
            r.err(
                e.span().map(|s| s.start),
                "(syntax)",
                format!(
                    "not valid TOML: {}",
                    e.message().lines().next().unwrap_or("")
                ),
            )
        })?;
        let root = doc.as_table();
        let start_of = |k: &str| key_start(root, k);
        check_head(&r, root)?;
        let Some(scenario) = root.get("scenario").and_then(|i| i.as_str()) else {
            return Err(r.err(
                start_of("scenario"),
                "scenario",
                "expected the base scenario: a path relative to the sweep file, or a builtin: name",
            ));
        };
        let scenario = resolve_scenario(path, scenario);
        let models = models_of(&r, root)?;
        let mut seen: BTreeSet<String> = BTreeSet::new();
        let mut once = |leaf: &Leaf| -> Result<()> {
            if !seen.insert(leaf.key.clone()) {
                return Err(r.err(
                    Some(leaf.start),
                    &leaf.key,
                    "the key is given twice (in [set], [axes], [pairs] or [replicates])",
                ));
            }
            Ok(())
        };
        let mut set = Vec::new();
        for leaf in r.table_leaves(root, "set")? {
            once(&leaf)?;
            let v = leaf
                .item
                .as_value()
                .ok_or_else(|| r.err(Some(leaf.start), &leaf.key, "expected one value"))?;
            set.push((leaf.key.clone(), r.scalar(&leaf, v)?, r.line(leaf.start)));
        }
        let mut axes = Vec::new();
        for leaf in r.table_leaves(root, "axes")? {
            once(&leaf)?;
            axes.push(Axis {
                key: leaf.key.clone(),
                values: r.values(&leaf)?,
                line: r.line(leaf.start),
            });
        }
        let pairs = pairs_of(&r, root, &mut once)?;
        let replicates = replicates_of(&r, root, &mut once)?;
        let sweep = Sweep {
            source: path.to_path_buf(),
            scenario,
            models,
            set,
            axes,
            pairs,
            replicates,
        };
        let runs = sweep
            .axes
            .iter()
            .map(|a| a.values.len() as f64)
            .product::<f64>()
            * sweep.models.len() as f64
            * sweep.pairings() as f64
            * sweep.replicate_count() as f64;
        if runs > MAX_RUNS as f64 {
            return Err(r.err(
                None,
                "axes",
                format!("the sweep has {runs} runs; at most {MAX_RUNS}"),
            ));
        }
        Ok(sweep)
    }

    /// The sweep with other models (e.g. the command line's `--model`).
    pub fn with_models(mut self, models: Vec<ModelKind>) -> Sweep {
        if !models.is_empty() {
            self.models = models;
        }
        self
    }

    /// Number of pairings (1 without `[pairs]`).
    pub fn pairings(&self) -> usize {
        self.pairs.as_ref().map_or(1, |p| p.pairings.len())
    }

    /// Number of replicates (1 without `[replicates]`).
    pub fn replicate_count(&self) -> usize {
        self.replicates.as_ref().map_or(1, |r| r.values.len())
    }

    /// The scenario keys that vary, in a run's order of values: the axes, the pair keys,
    /// then the replicate key.
    pub fn keys(&self) -> Vec<&str> {
        let mut keys: Vec<&str> = self.axes.iter().map(|a| a.key.as_str()).collect();
        if let Some(p) = &self.pairs {
            keys.extend(p.keys.iter().map(String::as_str));
        }
        if let Some(r) = &self.replicates {
            keys.push(r.key.as_str());
        }
        keys
    }

    /// The columns of [`Sweep::keys`] as results.csv names them: the replicate key
    /// marked with [`REPLICATE_PREFIX`], the others as they are.
    pub fn columns(&self) -> Vec<String> {
        let replicate = self.replicates.as_ref().map(|r| r.key.as_str());
        self.keys()
            .into_iter()
            .map(|k| {
                if Some(k) == replicate {
                    format!("{REPLICATE_PREFIX}{k}")
                } else {
                    k.to_string()
                }
            })
            .collect()
    }

    /// Line of a key in the sweep file.
    pub fn line_of(&self, key: &str) -> Option<usize> {
        if let Some(a) = self.axes.iter().find(|a| a.key == key) {
            return a.line;
        }
        if let Some((_, _, l)) = self.set.iter().find(|(k, _, _)| k == key) {
            return *l;
        }
        if let Some(r) = self.replicates.as_ref().filter(|r| r.key == key) {
            return r.line;
        }
        let p = self.pairs.as_ref()?;
        let i = p.keys.iter().position(|k| k == key)?;
        p.lines[i]
    }
}

/// The base scenario's path: a `builtin:` name or an absolute path as it is, else
/// relative to the sweep file's folder.
fn resolve_scenario(sweep: &Path, scenario: &str) -> PathBuf {
    let p = Path::new(scenario);
    if scenario.starts_with(crate::builtin::PREFIX) || p.is_absolute() {
        return p.to_path_buf();
    }
    match sweep.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.join(p),
        _ => p.to_path_buf(),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn parse(text: &str) -> Result<Sweep> {
        Sweep::parse(text, Path::new("dir/s.toml"))
    }

    const BASE: &str = "format = 1\nscenario = \"../case.toml\"\n";

    #[test]
    fn lists_and_ranges_in_the_order_written() {
        let s = parse(&format!(
            "{BASE}models = [\"lumped\", \"multibody\"]\n[axes]\n\"wave.period_s\" = [1.5, 2, 3]\n\
             \"wave.height_m\" = {{ from = 0.05, to = 0.2, step = 0.05 }}\n\
             \"pto.load_coefficient\" = {{ from = 0.1, to = 1.0, count = 10 }}\n\
             \"hydro.radiation\" = [\"memory\", \"constant\"]\n"
        ))
        .unwrap();
        assert_eq!(s.scenario, Path::new("dir/../case.toml"));
        assert_eq!(s.models, [ModelKind::Lumped, ModelKind::Multibody]);
        assert_eq!(
            s.keys(),
            [
                "wave.period_s",
                "wave.height_m",
                "pto.load_coefficient",
                "hydro.radiation"
            ]
        );
        let cells =
            |i: usize| -> Vec<String> { s.axes[i].values.iter().map(Value::cell).collect() };
        assert_eq!(cells(0), ["1.5", "2", "3"]);
        assert_eq!(cells(1), ["0.05", "0.1", "0.15", "0.2"]);
        assert_eq!(
            cells(2),
            ["0.1", "0.2", "0.3", "0.4", "0.5", "0.6", "0.7", "0.8", "0.9", "1"]
        );
        assert_eq!(s.axes[3].values[1].toml_literal(), "\"constant\"");
        assert_eq!(s.axes[1].values[2].toml_literal(), "0.15");
        assert_eq!(s.axes[0].line, Some(5));
    }

    #[test]
    fn a_step_range_stops_at_or_before_its_end() {
        let s = parse(&format!(
            "{BASE}[axes]\n\"wave.height_m\" = {{ from = 0.1, to = 0.35, step = 0.1 }}\n\
             \"buoy.mass_kg\" = {{ from = 100, to = 100, count = 1 }}\n"
        ))
        .unwrap();
        let v: Vec<f64> = s.axes[0].values.iter().filter_map(Value::as_f64).collect();
        assert_eq!(v, [0.1, 0.2, 0.3]);
        assert_eq!(s.axes[1].values, [Value::Float(100.0)]);
    }

    #[test]
    fn unquoted_dotted_keys_keep_their_order() {
        let s = parse(&format!(
            "{BASE}[axes]\nwave.period_s = [2]\npto.load_coefficient = [0.1, 0.2]\nwave.height_m = [0.1]\n"
        ))
        .unwrap();
        assert_eq!(
            s.keys(),
            ["wave.period_s", "pto.load_coefficient", "wave.height_m"]
        );
    }

    #[test]
    fn pairs_zip_their_keys() {
        let s = parse(&format!(
            "{BASE}[axes]\n\"wave.period_s\" = [2, 3]\n[pairs]\n\
             \"control.inertia.enabled\" = [true, false]\n\"control.stiffness.mode\" = [\"auto\", \"off\"]\n"
        ))
        .unwrap();
        let p = s.pairs.as_ref().unwrap();
        assert_eq!(p.pairings.len(), 2);
        assert_eq!(
            p.pairings[1],
            [Value::Bool(false), Value::Text("off".into())]
        );
        assert_eq!(
            s.keys(),
            [
                "wave.period_s",
                "control.inertia.enabled",
                "control.stiffness.mode"
            ]
        );
        let e = parse(&format!("{BASE}[pairs]\n\"a.b\" = [1, 2]\n\"c.d\" = [1]\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("same number of values"), "{e}");
    }

    #[test]
    fn bad_files_name_the_line_and_key() {
        let cases: [(&str, &str, &str); 14] = [
            (
                "[axes]\n\"wave.height_m\" = []\n",
                "dir/s.toml:4: wave.height_m",
                "empty",
            ),
            (
                "[axes]\n\"wave.height_m\" = { from = 0.1, to = 0.2, step = 0 }\n",
                "dir/s.toml:4: wave.height_m",
                "step must be positive",
            ),
            (
                "[axes]\n\"wave.height_m\" = { from = 0.1, to = 0.2, step = -0.1 }\n",
                ":4:",
                "step must be positive",
            ),
            (
                "[axes]\n\"wave.height_m\" = { from = 0.3, to = 0.2, count = 3 }\n",
                ":4:",
                "must not be below",
            ),
            (
                "[axes]\n\"wave.height_m\" = [0.1, 0.1]\n",
                ":4:",
                "given twice",
            ),
            (
                "[axes]\n\"wave.height_m\" = 0.1\n",
                ":4:",
                "expected a list",
            ),
            ("models = [\"lumpy\"]\n", "models", "unknown model"),
            ("colour = 3\n", "colour", "unknown key"),
            (
                "[set]\n\"a.b\" = 1\n[axes]\n\"a.b\" = [1, 2]\n",
                ":6: a.b",
                "given twice",
            ),
            (
                "[replicates]\n\"buoy.initial_position_m\" = [0.0, 1e-6]\n\"wave.height_m\" = [0.1, 0.2]\n",
                "dir/s.toml:5: wave.height_m",
                "takes one key",
            ),
            (
                "[replicates]\n\"buoy.initial_position_m\" = []\n",
                "dir/s.toml:4: buoy.initial_position_m",
                "replicate list is empty",
            ),
            ("[replicates]\n", "dir/s.toml:3: replicates", "the table is empty"),
            ("replicates = 3\n", "dir/s.toml:3: replicates", "expected a table"),
            (
                "[axes]\n\"buoy.initial_position_m\" = [0.0]\n[replicates]\n\"buoy.initial_position_m\" = [0.0, 1e-6]\n",
                "dir/s.toml:6: buoy.initial_position_m",
                "given twice",
            ),
        ];
        for (body, at, what) in cases {
            let e = parse(&format!("{BASE}{body}")).unwrap_err().to_string();
            assert!(e.contains(at) && e.contains(what), "{body:?} → {e}");
        }
        let e = parse("scenario = \"x.toml\"\n").unwrap_err().to_string();
        assert!(e.contains("format = 1"), "{e}");
        let e = parse("format = 2\nscenario = \"x.toml\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("format 2"), "{e}");
        let e = parse("format = 1\n").unwrap_err().to_string();
        assert!(e.contains("scenario"), "{e}");
    }

    #[test]
    fn replicates_take_one_key_after_the_pairs() {
        let s = parse(&format!(
            "{BASE}[axes]\n\"frame.tilt_deg\" = [0, 5]\n[pairs]\n\"wave.height_m\" = [0.1, 0.2]\n\
             [replicates]\n\"buoy.initial_position_m\" = [0.0, 1e-6, 2e-6]\n"
        ))
        .unwrap();
        let r = s.replicates.as_ref().unwrap();
        assert_eq!(r.key, "buoy.initial_position_m");
        assert_eq!(r.values.len(), 3);
        assert_eq!(r.line, Some(8));
        assert_eq!(s.replicate_count(), 3);
        assert_eq!(
            s.keys(),
            ["frame.tilt_deg", "wave.height_m", "buoy.initial_position_m"]
        );
        assert_eq!(
            s.columns(),
            [
                "frame.tilt_deg",
                "wave.height_m",
                "replicate:buoy.initial_position_m"
            ]
        );
        assert_eq!(s.line_of("buoy.initial_position_m"), Some(8));
        // Without the table: one replicate, no column.
        let s = parse(&format!("{BASE}[axes]\n\"frame.tilt_deg\" = [0, 5]\n")).unwrap();
        assert_eq!((s.replicate_count(), s.columns().len()), (1, 1));
    }

    #[test]
    fn builtin_and_absolute_scenarios_are_kept() {
        let s =
            parse("format = 1\nscenario = \"builtin:scenarios/thesis/ch3-case2.toml\"\n").unwrap();
        assert_eq!(
            s.scenario,
            Path::new("builtin:scenarios/thesis/ch3-case2.toml")
        );
        let s = parse("format = 1\nscenario = \"/abs/x.toml\"\n").unwrap();
        assert_eq!(s.scenario, Path::new("/abs/x.toml"));
        assert_eq!(s.models, [ModelKind::Lumped]);
    }
}
