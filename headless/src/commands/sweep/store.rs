//! What a sweep leaves in its folder besides the summary: `sweep.json` (the manifest:
//! the expanded sweep, every run's identity), `rows/NNNNN.json` (one finished run each,
//! written atomically, so a row is there whole or not at all), `optima/NNNNN.json` (one
//! refined optimum each), and the tables assembled from them, `results.csv` and
//! `optima.csv`. Figures are kept as the text of their CSV cells, so assembling the table
//! from rows read back gives the same bytes however the rows were made (one process,
//! several, shards merged).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use twin::sweep::figures::csv_field;

use crate::error::{CliError, CliResult};
use crate::fit_cache::sha256_hex;
use crate::outputs::{write_atomic, write_atomic_unsynced};

/// Version of the files of this module.
pub const FORMAT: u32 = 1;

/// The expanded sweep: what merging shards and resuming check rows against.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Always [`FORMAT`].
    pub format: u32,
    /// SHA-256 over the keys, the figure columns and every run's identity: two folders
    /// with the same hash hold rows of the same sweep.
    pub sweep_hash: String,
    /// The sweep file, as given.
    pub sweep: String,
    /// The base scenario.
    pub scenario: String,
    /// The models.
    pub models: Vec<String>,
    /// The keys that vary (results.csv's columns after `run,model`).
    pub keys: Vec<String>,
    /// The figure columns.
    pub figures: Vec<String>,
    /// The axes and pairings as the sweep file gave them.
    pub axes: serde_json::Value,
    /// Number of runs.
    pub runs: usize,
    /// SHA-256 of each run's identity (model and scenario as run), by run.
    pub run_hashes: Vec<String>,
}

impl Manifest {
    /// The hash of a sweep's content.
    pub fn hash_of(keys: &[String], figures: &[String], run_hashes: &[String]) -> String {
        let mut text = String::from("wec-sweep-1\n");
        text.push_str(&keys.join(","));
        text.push('\n');
        text.push_str(&figures.join(","));
        text.push('\n');
        for h in run_hashes {
            text.push_str(h);
            text.push('\n');
        }
        sha256_hex(text.as_bytes())
    }

    /// Reads `DIR/sweep.json`; `None` when there is none.
    pub fn read(dir: &Path) -> CliResult<Option<Manifest>> {
        let path = dir.join("sweep.json");
        if !path.exists() {
            return Ok(None);
        }
        let text = std::fs::read_to_string(&path)
            .map_err(|e| CliError::bad(format!("{}: cannot read: {e}", path.display())))?;
        let m: Manifest = serde_json::from_str(&text).map_err(|e| {
            CliError::bad(format!(
                "{}: not a sweep manifest of this wec ({e})",
                path.display()
            ))
        })?;
        if m.format != FORMAT || m.run_hashes.len() != m.runs {
            return Err(CliError::bad(format!(
                "{}: not a format-{FORMAT} sweep manifest",
                path.display()
            )));
        }
        Ok(Some(m))
    }

    /// Writes `DIR/sweep.json`.
    pub fn write(&self, dir: &Path) -> CliResult<()> {
        write_json(&dir.join("sweep.json"), self)
    }
}

/// What a run cost, s.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Cost {
    /// Its setup on the shared preparation (wave, force element, controllers).
    pub prepare_s: f64,
    /// The simulation.
    pub simulate_s: f64,
    /// Its figures flattened and its row written.
    pub output_s: f64,
}

/// One finished run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Always [`FORMAT`].
    pub format: u32,
    /// The run's number.
    pub run: usize,
    /// Its model.
    pub model: String,
    /// SHA-256 of its identity (as in the manifest).
    pub hash: String,
    /// Its values of the manifest's keys, as cells.
    pub values: Vec<String>,
    /// Its figures, as cells, by column.
    #[serde(default)]
    pub figures: BTreeMap<String, String>,
    /// Why the run failed, when it did (its figures are then empty).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// What it cost.
    #[serde(default)]
    pub cost: Cost,
}

/// The file of row `run`.
pub fn row_path(dir: &Path, run: usize) -> PathBuf {
    dir.join("rows").join(format!("{run:05}.json"))
}

/// The file of optimum `group`.
pub fn optimum_path(dir: &Path, group: usize) -> PathBuf {
    dir.join("optima").join(format!("{group:05}.json"))
}

/// Writes a value as pretty JSON through a temporary file (flushed to disk).
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> CliResult<()> {
    write_json_as(path, value, true)
}

/// Writes a row or an optimum: through a temporary file, not flushed (see
/// [`write_atomic_unsynced`]).
pub fn write_record<T: Serialize>(path: &Path, value: &T) -> CliResult<()> {
    write_json_as(path, value, false)
}

fn write_json_as<T: Serialize>(path: &Path, value: &T, sync: bool) -> CliResult<()> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| CliError::Failed(format!("cannot format {}: {e}", path.display())))?;
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent)
            .map_err(|e| CliError::bad(format!("{}: cannot create: {e}", parent.display())))?;
    }
    if sync {
        write_atomic(path, text.as_bytes())
    } else {
        write_atomic_unsynced(path, text.as_bytes())
    }
}

/// The numbered JSON files of a folder (`rows/`, `optima/`): (number, path), by number;
/// temporary files left by a killed process are removed.
pub fn numbered_files(dir: &Path) -> CliResult<Vec<(usize, PathBuf)>> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(Vec::new());
    };
    let mut out = Vec::new();
    for e in entries.flatten() {
        let path = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if name.ends_with(".partial") {
            let _ = std::fs::remove_file(&path);
            continue;
        }
        let Some(stem) = name.strip_suffix(".json") else {
            continue;
        };
        if let Ok(n) = stem.parse::<usize>() {
            out.push((n, path));
        }
    }
    out.sort();
    Ok(out)
}

/// Reads a row file; `Err` says why it is not a row.
pub fn read_row(path: &Path) -> Result<Row, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read: {e}"))?;
    let row: Row = serde_json::from_str(&text).map_err(|e| format!("not a sweep row: {e}"))?;
    if row.format != FORMAT {
        return Err(format!("row format {} (expected {FORMAT})", row.format));
    }
    Ok(row)
}

/// The rows of a folder that belong to the manifest's sweep, by run. A row of another
/// run (another hash for its number, or a number past the sweep) means the folder holds
/// another sweep's results: that is refused, never silently mixed or overwritten.
pub fn existing_rows(dir: &Path, manifest: &Manifest) -> CliResult<BTreeMap<usize, Row>> {
    let mut rows = BTreeMap::new();
    for (n, path) in numbered_files(&dir.join("rows"))? {
        let row = read_row(&path).map_err(|e| CliError::bad(format!("{}: {e}", path.display())))?;
        let expected = manifest.run_hashes.get(row.run);
        if row.run != n || expected != Some(&row.hash) {
            return Err(CliError::bad(format!(
                "{}: this row is of another sweep (run {} with scenario hash {}, this sweep's run {} has {}); \
                 the sweep, its base scenario or its axes changed since {} was written — \
                 use another --out, or remove {} to start again",
                path.display(),
                row.run,
                short(&row.hash),
                n,
                expected.map_or("no run", |h| short(h)),
                dir.display(),
                dir.join("rows").display()
            )));
        }
        rows.insert(n, row);
    }
    Ok(rows)
}

fn short(hash: &str) -> &str {
    &hash[..hash.len().min(12)]
}

/// results.csv: `run,model,<keys>,<figures>`, one line per row, by run.
pub fn results_csv(manifest: &Manifest, rows: &BTreeMap<usize, Row>) -> String {
    let mut s = String::from("run,model");
    for k in manifest.keys.iter().chain(&manifest.figures) {
        s.push(',');
        s.push_str(&csv_field(k));
    }
    s.push('\n');
    for row in rows.values() {
        s.push_str(&format!("{},{}", row.run, csv_field(&row.model)));
        for v in &row.values {
            s.push(',');
            s.push_str(&csv_field(v));
        }
        for f in &manifest.figures {
            s.push(',');
            if let Some(c) = row.figures.get(f) {
                s.push_str(c);
            }
        }
        s.push('\n');
    }
    s
}

/// One refined optimum, as stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StoredOptimum {
    /// Always [`FORMAT`].
    pub format: u32,
    /// The group's number.
    pub group: usize,
    /// SHA-256 over the group's runs' hashes.
    pub hash: String,
    /// The line of optima.csv.
    pub line: String,
}
