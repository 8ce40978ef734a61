//! `wec sweep merge DIR… --out DIR`: the shards of one sweep joined into one folder with
//! its rows, its manifest and results.csv — byte for byte the results.csv of the sweep
//! run unsharded, since both are assembled from the same rows. Refused (bad input,
//! nothing written): a folder that is not a sweep's, shards of different sweeps, a run
//! found in two shards, runs found in none. The optimum loads need simulations: run
//! `wec sweep SWEEP.toml --out DIR` on the merged folder, which finds every row done and
//! writes optima.csv.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde_json::json;

use super::store::{self, Manifest, Row};
use crate::error::{CliError, CliResult};
use crate::outputs::{prepare_out_dir, write_atomic};

fn same_folder(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

/// Joins shard folders into `out`.
pub fn merge(dirs: &[PathBuf], out: &Path) -> CliResult<()> {
    let mut manifest: Option<(Manifest, &PathBuf)> = None;
    let mut rows: BTreeMap<usize, (Row, &PathBuf)> = BTreeMap::new();
    for dir in dirs {
        if same_folder(dir, out) {
            return Err(CliError::bad(format!(
                "{}: the merged folder must not be one of the shards",
                out.display()
            )));
        }
        let Some(m) = Manifest::read(dir)? else {
            return Err(CliError::bad(format!(
                "{}: not a sweep's folder (no sweep.json)",
                dir.display()
            )));
        };
        if let Some((first, first_dir)) = &manifest {
            if first.sweep_hash != m.sweep_hash {
                return Err(CliError::bad(format!(
                    "shards of different sweeps: {} holds sweep {} ({} runs of {}), {} holds sweep {} ({} runs of {})",
                    first_dir.display(),
                    &first.sweep_hash[..12],
                    first.runs,
                    first.sweep,
                    dir.display(),
                    &m.sweep_hash[..12],
                    m.runs,
                    m.sweep
                )));
            }
        }
        for (n, row) in store::existing_rows(dir, &m)? {
            if let Some((_, other)) = rows.get(&n) {
                return Err(CliError::bad(format!(
                    "run {n} is in both {} and {}: the shards overlap",
                    other.display(),
                    dir.display()
                )));
            }
            rows.insert(n, (row, dir));
        }
        if manifest.is_none() {
            manifest = Some((m, dir));
        }
    }
    let Some((manifest, _)) = manifest else {
        return Err(CliError::bad("wec sweep merge: give the shards' folders"));
    };
    let missing: Vec<usize> = (0..manifest.runs)
        .filter(|n| !rows.contains_key(n))
        .collect();
    if !missing.is_empty() {
        let first: Vec<String> = missing.iter().take(8).map(|n| n.to_string()).collect();
        return Err(CliError::bad(format!(
            "{} of {} runs are in none of the shards (runs {}{}): a shard is missing or unfinished",
            missing.len(),
            manifest.runs,
            first.join(", "),
            if missing.len() > first.len() {
                ", …"
            } else {
                ""
            }
        )));
    }
    if let Some(existing) = Manifest::read(out)? {
        if existing.sweep_hash != manifest.sweep_hash {
            return Err(CliError::bad(format!(
                "{}: holds another sweep ({}); merge into another folder",
                out.display(),
                &existing.sweep_hash[..12]
            )));
        }
    }
    prepare_out_dir(out)?;
    store::existing_rows(out, &manifest)?;
    for name in ["results.csv", "optima.csv", "summary.json"] {
        let p = out.join(name);
        if p.exists() {
            std::fs::remove_file(&p)
                .map_err(|e| CliError::bad(format!("{}: cannot remove: {e}", p.display())))?;
        }
    }
    manifest.write(out)?;
    for (n, (row, _)) in &rows {
        store::write_record(&store::row_path(out, *n), row)?;
    }
    let rows: BTreeMap<usize, Row> = rows.into_iter().map(|(n, (r, _))| (n, r)).collect();
    write_atomic(
        &out.join("results.csv"),
        store::results_csv(&manifest, &rows).as_bytes(),
    )?;
    let failed = rows.values().filter(|r| r.error.is_some()).count();
    store::write_json(
        &out.join("summary.json"),
        &json!({
            "sweep": manifest.sweep,
            "sweep_hash": manifest.sweep_hash,
            "merged_from": dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>(),
            "counts": { "runs": manifest.runs, "finished": rows.len(), "failed": failed },
            "complete": true,
        }),
    )?;
    let _ = writeln!(
        std::io::stdout().lock(),
        "merged {} runs from {} folders into {}/results.csv; for optima.csv run `wec sweep {} --out {}`",
        rows.len(),
        dirs.len(),
        out.display(),
        manifest.sweep,
        out.display()
    );
    Ok(())
}
