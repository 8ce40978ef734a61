//! Reading a database from files: a WAMIT file root or `.out` report with its metadata
//! JSON, or a folder of generated databases over drafts, resolved for a buoy by linear
//! interpolation between the two nearest drafts.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::database::{Dimensions, HydroDatabase};
use super::error::{HydroError, Result};
use super::files::{list_dir, read_text, read_text_if_present};
use super::wamit;

/// The sidecar metadata (`ROOT.json`) that the generator writes next to the WAMIT files.
#[derive(Debug, Clone, Deserialize)]
pub struct Metadata {
    /// Always `wec-twin-hydro-1`.
    pub format: String,
    /// File root of the WAMIT files, relative to the metadata file's folder.
    pub wamit_root: String,
    /// Buoy radius.
    pub radius_m: f64,
    /// Draft (depth of the lowest point below the still-water level).
    pub draft_m: f64,
    /// Water depth: a number, or the string `inf`.
    pub depth_m: Depth,
    /// Density used for the solve (the files are non-dimensional; any ρ applies).
    pub density_kg_m3: f64,
    /// Gravity used for the solve.
    pub gravity_m_s2: f64,
    /// WAMIT length scale.
    pub ulen_m: f64,
    /// Any further keys (solver, panels, command…) are provenance, kept as JSON.
    #[serde(flatten)]
    pub provenance: serde_json::Map<String, serde_json::Value>,
}

/// A water depth in a metadata file: a number or `"inf"`.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(untagged)]
pub enum Depth {
    /// Finite depth in metres.
    Finite(f64),
    /// The word `inf` (deep water).
    Word(DepthWord),
}

/// The only word a depth may be.
#[derive(Debug, Clone, Copy, Deserialize)]
pub enum DepthWord {
    /// Deep water.
    #[serde(rename = "inf")]
    Inf,
}

impl Depth {
    /// Depth in metres, `f64::INFINITY` for deep water.
    pub fn metres(self) -> f64 {
        match self {
            Depth::Finite(v) => v,
            Depth::Word(DepthWord::Inf) => f64::INFINITY,
        }
    }
}

/// Reads a database from a WAMIT file root (`ROOT.1`, `ROOT.3`, `ROOT.hst`, and the
/// metadata `ROOT.json` when present), from any one of those files, or from a `.out`.
pub fn load(path: &Path, dims: Dimensions) -> Result<HydroDatabase> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    match ext {
        "out" | "OUT" => {
            let data = wamit::read_out(path)?;
            HydroDatabase::from_wamit(data, dims, path.display().to_string())
        }
        "1" | "3" | "hst" | "json" => load_root(&path.with_extension(""), dims),
        _ => load_root(path, dims),
    }
}

fn load_root(root: &Path, dims: Dimensions) -> Result<HydroDatabase> {
    let meta_path = wamit::with_ext(root, "json");
    let meta = match read_text_if_present(&meta_path)? {
        Some(text) => Some(parse_metadata(&meta_path, &text)?),
        None => None,
    };
    let p1 = wamit::with_ext(root, "1");
    let mut data = match wamit::read_numeric(root) {
        Err(HydroError::Io { path, source })
            if path == p1 && source.kind() == std::io::ErrorKind::NotFound =>
        {
            return Err(HydroError::Resolve(format!(
                "{}: no WAMIT database there (expected {} and {}, or a .out file, or a folder of databases)",
                root.display(),
                p1.display(),
                wamit::with_ext(root, "3").display()
            )));
        }
        other => other?,
    };
    let mut dims = dims;
    if let Some(m) = &meta {
        data.ulen_m = m.ulen_m;
        data.depth_m = Some(m.depth_m.metres());
        dims.gravity_m_s2 = dims.gravity_m_s2.or(Some(m.gravity_m_s2));
    }
    let mut db = HydroDatabase::from_wamit(data, dims, root.display().to_string())?;
    if let Some(m) = meta {
        db.radius_m = Some(m.radius_m);
        db.draft_m = Some(m.draft_m);
        db.depth_m = Some(m.depth_m.metres());
        if let Some(v) = m
            .provenance
            .get("displaced_volume_m3")
            .and_then(|v| v.as_f64())
        {
            db.displaced_volume_m3 = Some(v);
        }
    }
    Ok(db)
}

/// Reads and checks a metadata file.
pub fn read_metadata(path: &Path) -> Result<Metadata> {
    parse_metadata(path, &read_text(path)?)
}

/// Parses and checks the text of a metadata file read from `path`.
fn parse_metadata(path: &Path, text: &str) -> Result<Metadata> {
    let meta: Metadata = serde_json::from_str(text).map_err(|e| {
        HydroError::parse(
            path,
            e.line(),
            "a wec-twin-hydro-1 metadata object (radius_m, draft_m, depth_m, density_kg_m3, gravity_m_s2, ulen_m, wamit_root)",
            e.to_string(),
        )
    })?;
    if meta.format != "wec-twin-hydro-1" {
        return Err(HydroError::invalid(
            path,
            format!("format is {:?}, expected \"wec-twin-hydro-1\"", meta.format),
        ));
    }
    for (key, v) in [
        ("radius_m", meta.radius_m),
        ("draft_m", meta.draft_m),
        ("depth_m", meta.depth_m.metres()),
        ("density_kg_m3", meta.density_kg_m3),
        ("gravity_m_s2", meta.gravity_m_s2),
        ("ulen_m", meta.ulen_m),
    ] {
        if v.is_nan() || v <= 0.0 {
            return Err(HydroError::invalid(
                path,
                format!("key {key} must be positive, found {v}"),
            ));
        }
    }
    Ok(meta)
}

/// What a scenario asks of the database: the buoy's geometry and the water.
#[derive(Debug, Clone, Copy)]
pub struct BuoyQuery {
    /// Buoy radius.
    pub radius_m: f64,
    /// Draft the buoy floats at (from its mass and ρ).
    pub draft_m: f64,
    /// Water depth (`f64::INFINITY` for deep water).
    pub depth_m: f64,
    /// ρ to dimension the coefficients with.
    pub density_kg_m3: f64,
}

/// How far (m) outside the drafts of a folder a query may fall and still be served by the
/// nearest database.
pub const DRAFT_TOLERANCE_M: f64 = 0.002;

/// Resolves a database for a buoy: `path` is a WAMIT root, a `.out`, or a folder of
/// generated databases (then the query's draft is interpolated linearly between the two
/// nearest drafts; a draft outside the folder's range by more than
/// [`DRAFT_TOLERANCE_M`] is an error). The geometry must match the query.
pub fn resolve(path: &Path, query: &BuoyQuery) -> Result<HydroDatabase> {
    let dims = Dimensions {
        density_kg_m3: query.density_kg_m3,
        gravity_m_s2: None,
    };
    let Some(listing) = list_dir(path)? else {
        let db = load(path, dims)?;
        check_geometry(&db, query)?;
        return Ok(db);
    };
    let entries = folder_drafts(path, &listing, query)?;
    let d = query.draft_m;
    let (lo, hi) = (entries[0].0, entries[entries.len() - 1].0);
    if d < lo - DRAFT_TOLERANCE_M || d > hi + DRAFT_TOLERANCE_M {
        return Err(HydroError::Resolve(format!(
            "{}: no database close enough to draft {d:.4} m: the folder covers drafts {lo:.4} to {hi:.4} m \
             (radius {} m, depth {} m); generate one with assets/hydro/generate.py",
            path.display(),
            query.radius_m,
            query.depth_m
        )));
    }
    let k = entries.partition_point(|e| e.0 <= d);
    let exact = entries.iter().position(|e| (e.0 - d).abs() < 1e-6);
    if k == 0 || k == entries.len() || exact.is_some() {
        let i = exact.unwrap_or(if k == 0 { 0 } else { k - 1 });
        let mut db = load(&entries[i].1, dims)?;
        db.source = entries[i].1.display().to_string();
        return Ok(db);
    }
    let (d0, p0) = &entries[k - 1];
    let (d1, p1) = &entries[k];
    let a = load(p0, dims)?;
    let b = load(p1, dims)?;
    let t = (d - d0) / (d1 - d0);
    a.blend(
        &b,
        t,
        format!(
            "{} (draft {d:.4} m interpolated between {} and {})",
            path.display(),
            p0.display(),
            p1.display()
        ),
    )
}

/// The databases of a folder (`listing` its entries) that match the query's radius and
/// depth, as (draft, WAMIT root) sorted by draft; an error when there is none.
fn folder_drafts(
    folder: &Path,
    listing: &[PathBuf],
    query: &BuoyQuery,
) -> Result<Vec<(f64, PathBuf)>> {
    let mut entries: Vec<(f64, PathBuf)> = Vec::new();
    let mut rejected: Vec<String> = Vec::new();
    for p in listing {
        if p.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let m = read_metadata(p)?;
        let same_radius = (m.radius_m - query.radius_m).abs() <= 1e-6 * query.radius_m.max(1.0);
        let same_depth = same_depth(m.depth_m.metres(), query.depth_m);
        if same_radius && same_depth {
            entries.push((m.draft_m, folder.join(&m.wamit_root)));
        } else {
            rejected.push(format!(
                "{} (radius {} m, depth {} m)",
                p.display(),
                m.radius_m,
                m.depth_m.metres()
            ));
        }
    }
    if entries.is_empty() {
        return Err(HydroError::Resolve(format!(
            "{}: no database for radius {} m in depth {} m{}",
            folder.display(),
            query.radius_m,
            query.depth_m,
            if rejected.is_empty() {
                " (the folder has no ROOT.json metadata files)".to_string()
            } else {
                format!("; found only {}", rejected.join(", "))
            }
        )));
    }
    entries.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(entries)
}

fn same_depth(a: f64, b: f64) -> bool {
    if a.is_infinite() || b.is_infinite() {
        a.is_infinite() && b.is_infinite()
    } else {
        (a - b).abs() <= 1e-6 * b.max(1.0)
    }
}

fn check_geometry(db: &HydroDatabase, q: &BuoyQuery) -> Result<()> {
    if let Some(r) = db.radius_m {
        if (r - q.radius_m).abs() > 1e-6 * q.radius_m.max(1.0) {
            return Err(HydroError::Resolve(format!(
                "{} is for radius {r} m, the buoy has radius {} m",
                db.source, q.radius_m
            )));
        }
    }
    if let Some(h) = db.depth_m {
        if !same_depth(h, q.depth_m) {
            return Err(HydroError::Resolve(format!(
                "{} is for water depth {h} m, the scenario has {} m",
                db.source, q.depth_m
            )));
        }
    }
    if let Some(dr) = db.draft_m {
        if (dr - q.draft_m).abs() > DRAFT_TOLERANCE_M.max(0.01 * q.draft_m) {
            return Err(HydroError::Resolve(format!(
                "{} is for draft {dr:.4} m, the buoy floats at {:.4} m (give a folder of drafts to interpolate)",
                db.source, q.draft_m
            )));
        }
    }
    Ok(())
}
