//! The dimensional hydrodynamic database of one buoy: frequency-dependent added mass,
//! radiation damping and wave excitation, infinite-frequency added mass and hydrostatics,
//! with the geometry it was computed for.

use std::path::{Path, PathBuf};

use nalgebra::{Complex, Matrix3, Vector3};
use serde::Deserialize;

use super::error::{is_dir, is_file, list_dir, read_text, HydroError, Result};
use super::wamit::{
    self, excitation_exponent, hydrostatic_exponent, radiation_exponent, WamitData,
};

/// The rigid-body modes the twin uses, in the order of every matrix and vector here.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dof {
    /// Translation along +x, the direction the waves travel.
    Surge = 0,
    /// Translation along +z, up.
    Heave = 1,
    /// Rotation about +y through the origin (on the axis, at the still-water level).
    Pitch = 2,
}

impl Dof {
    /// All modes, in storage order.
    pub const ALL: [Dof; 3] = [Dof::Surge, Dof::Heave, Dof::Pitch];

    /// WAMIT's mode number (1 surge, 3 heave, 5 pitch).
    pub fn wamit_index(self) -> usize {
        match self {
            Dof::Surge => 1,
            Dof::Heave => 3,
            Dof::Pitch => 5,
        }
    }

    /// The mode of a WAMIT mode number, if the twin keeps it.
    pub fn from_wamit(i: usize) -> Option<Dof> {
        match i {
            1 => Some(Dof::Surge),
            3 => Some(Dof::Heave),
            5 => Some(Dof::Pitch),
            _ => None,
        }
    }

    /// Whether the mode is a rotation.
    pub fn is_rotation(self) -> bool {
        self == Dof::Pitch
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Dof::Surge => "surge",
            Dof::Heave => "heave",
            Dof::Pitch => "pitch",
        }
    }
}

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

/// Water density and gravity to give the non-dimensional files their dimensions.
#[derive(Debug, Clone, Copy)]
pub struct Dimensions {
    /// ρ.
    pub density_kg_m3: f64,
    /// g; `None` takes the file's own (`.out`, metadata) or 9.81.
    pub gravity_m_s2: Option<f64>,
}

impl Default for Dimensions {
    fn default() -> Self {
        Self {
            density_kg_m3: 1000.0,
            gravity_m_s2: None,
        }
    }
}

/// Dimensional hydrodynamic coefficients of one body, DOF order [surge, heave, pitch].
/// Units follow the DOFs: kg, kg·m, kg·m² for added mass; N·s/m … for damping; N/m and
/// N·m/m (per metre of wave amplitude) for excitation; N/m, N, N·m for hydrostatics.
#[derive(Debug, Clone)]
pub struct HydroDatabase {
    /// Where it came from (file path, or how it was made).
    pub source: String,
    /// Buoy radius, when known.
    pub radius_m: Option<f64>,
    /// Draft, when known.
    pub draft_m: Option<f64>,
    /// Water depth (`f64::INFINITY` for deep water), when known.
    pub depth_m: Option<f64>,
    /// ρ the coefficients are dimensioned with.
    pub density_kg_m3: f64,
    /// g the coefficients are dimensioned with.
    pub gravity_m_s2: f64,
    /// Displaced volume, when known.
    pub displaced_volume_m3: Option<f64>,
    /// Wave frequencies, strictly increasing.
    pub omega_rad_s: Vec<f64>,
    /// A(ω).
    pub added_mass: Vec<Matrix3<f64>>,
    /// B(ω).
    pub damping: Vec<Matrix3<f64>>,
    /// X(ω) per metre of wave amplitude, heading 0°, force = Re(X·A·e^{iωt}).
    pub excitation: Vec<Vector3<Complex<f64>>>,
    /// A(∞).
    pub added_mass_inf: Matrix3<f64>,
    /// Whether A(∞) was estimated (Ogilvie's relation) because the file had none.
    pub added_mass_inf_estimated: bool,
    /// Hydrostatic restoring matrix C.
    pub hydrostatic_stiffness: Matrix3<f64>,
}

/// Coefficients of one mode interpolated at one frequency.
#[derive(Debug, Clone, Copy)]
pub struct ModeCoefficients {
    /// A_ii(ω).
    pub added_mass: f64,
    /// B_ii(ω).
    pub damping: f64,
    /// X_i(ω) per metre of amplitude (WAMIT convention).
    pub excitation: Complex<f64>,
}

impl HydroDatabase {
    /// Gives WAMIT non-dimensional data its dimensions.
    pub fn from_wamit(data: WamitData, dims: Dimensions, source: String) -> Result<Self> {
        let rho = dims.density_kg_m3;
        let g = dims.gravity_m_s2.or(data.gravity_m_s2).unwrap_or(9.81);
        if !(rho > 0.0 && rho.is_finite()) {
            return Err(HydroError::Parameter(format!(
                "water density must be positive, got {rho} kg/m³"
            )));
        }
        let l = data.ulen_m;
        let path = data.files.first().cloned().unwrap_or_default();
        let n = data.omega_rad_s.len();
        if n < 2 {
            return Err(HydroError::invalid(
                &path,
                format!("needs at least two finite frequencies, found {n}"),
            ));
        }
        let scale_rad = |m: &Matrix3<f64>, omega: f64| {
            Matrix3::from_fn(|i, j| {
                m[(i, j)] * rho * omega * l.powi(radiation_exponent(Dof::ALL[i], Dof::ALL[j]))
            })
        };
        let added_mass: Vec<Matrix3<f64>> = data
            .added_mass_bar
            .iter()
            .map(|a| scale_rad(a, 1.0))
            .collect();
        let damping: Vec<Matrix3<f64>> = data
            .damping_bar
            .iter()
            .zip(&data.omega_rad_s)
            .map(|(b, &w)| scale_rad(b, w))
            .collect();
        let excitation = data
            .excitation_bar
            .iter()
            .map(|x| {
                Vector3::from_fn(|i, _| x[i] * (rho * g * l.powi(excitation_exponent(Dof::ALL[i]))))
            })
            .collect();
        let hydrostatic_stiffness = match data.hydrostatic_bar {
            Some(c) => Matrix3::from_fn(|i, j| {
                c[(i, j)] * rho * g * l.powi(hydrostatic_exponent(Dof::ALL[i], Dof::ALL[j]))
            }),
            None => {
                return Err(HydroError::invalid(
                    &path,
                    "no hydrostatic stiffness (a ROOT.hst file, or the C(3,3) line of a .out)",
                ))
            }
        };
        let (added_mass_inf, estimated) = match data.added_mass_inf_bar {
            Some(a) => (scale_rad(&a, 1.0), false),
            None => (Matrix3::zeros(), true),
        };
        let mut db = HydroDatabase {
            source,
            radius_m: None,
            draft_m: None,
            depth_m: data.depth_m,
            density_kg_m3: rho,
            gravity_m_s2: g,
            displaced_volume_m3: data.volume_bar.map(|v| v * l.powi(3)),
            omega_rad_s: data.omega_rad_s,
            added_mass,
            damping,
            excitation,
            added_mass_inf,
            added_mass_inf_estimated: estimated,
            hydrostatic_stiffness,
        };
        if estimated {
            for d in Dof::ALL {
                let a_inf = super::memory::estimate_added_mass_inf(&db, d);
                db.added_mass_inf[(d as usize, d as usize)] = a_inf;
            }
        }
        db.check_finite(&path)?;
        Ok(db)
    }

    fn check_finite(&self, path: &Path) -> Result<()> {
        let bad = self
            .added_mass
            .iter()
            .any(|m| m.iter().any(|v| !v.is_finite()))
            || self
                .damping
                .iter()
                .any(|m| m.iter().any(|v| !v.is_finite()))
            || self
                .excitation
                .iter()
                .any(|x| x.iter().any(|v| !(v.re.is_finite() && v.im.is_finite())));
        if bad {
            return Err(HydroError::invalid(path, "non-finite coefficient"));
        }
        Ok(())
    }

    /// Lowest frequency of the table.
    pub fn omega_min(&self) -> f64 {
        self.omega_rad_s.first().copied().unwrap_or(0.0)
    }

    /// Highest frequency of the table.
    pub fn omega_max(&self) -> f64 {
        self.omega_rad_s.last().copied().unwrap_or(0.0)
    }

    /// Index and weight for linear interpolation at ω, or an error outside the table.
    fn bracket(&self, omega_rad_s: f64) -> Result<(usize, f64)> {
        let w = &self.omega_rad_s;
        let (lo, hi) = (self.omega_min(), self.omega_max());
        if !(omega_rad_s >= lo * (1.0 - 1e-9) && omega_rad_s <= hi * (1.0 + 1e-9)) {
            return Err(HydroError::Parameter(format!(
                "ω = {omega_rad_s} rad/s is outside the database {} ({lo:.4} to {hi:.4} rad/s)",
                self.source
            )));
        }
        let k = w
            .partition_point(|&x| x <= omega_rad_s)
            .clamp(1, w.len() - 1);
        let t = ((omega_rad_s - w[k - 1]) / (w[k] - w[k - 1])).clamp(0.0, 1.0);
        Ok((k - 1, t))
    }

    /// Diagonal coefficients of one mode at ω, interpolated linearly (the excitation in
    /// real and imaginary parts).
    pub fn mode_at(&self, dof: Dof, omega_rad_s: f64) -> Result<ModeCoefficients> {
        let (k, t) = self.bracket(omega_rad_s)?;
        let i = dof as usize;
        let lerp = |a: f64, b: f64| a + (b - a) * t;
        let x0 = self.excitation[k][i];
        let x1 = self.excitation[k + 1][i];
        Ok(ModeCoefficients {
            added_mass: lerp(self.added_mass[k][(i, i)], self.added_mass[k + 1][(i, i)]),
            damping: lerp(self.damping[k][(i, i)], self.damping[k + 1][(i, i)]),
            excitation: Complex::new(lerp(x0.re, x1.re), lerp(x0.im, x1.im)),
        })
    }

    /// The damping of one mode over the whole table.
    pub fn damping_of(&self, dof: Dof) -> Vec<f64> {
        let i = dof as usize;
        self.damping.iter().map(|m| m[(i, i)]).collect()
    }

    /// The added mass of one mode over the whole table.
    pub fn added_mass_of(&self, dof: Dof) -> Vec<f64> {
        let i = dof as usize;
        self.added_mass.iter().map(|m| m[(i, i)]).collect()
    }

    /// Linear blend `(1 − t)·self + t·other` at `self`'s frequencies (`other` is
    /// interpolated onto them). Both must share depth and radius.
    pub fn blend(&self, other: &HydroDatabase, t: f64, source: String) -> Result<HydroDatabase> {
        let mut out = self.clone();
        out.source = source;
        let mix = |a: f64, b: f64| a + (b - a) * t;
        let mut omega = Vec::new();
        let (mut am, mut bm, mut xm) = (Vec::new(), Vec::new(), Vec::new());
        for (k, &w) in self.omega_rad_s.iter().enumerate() {
            let Ok((j, s)) = other.bracket(w) else {
                continue;
            };
            let om = |m: &[Matrix3<f64>]| m[j] + (m[j + 1] - m[j]) * s;
            let oa = om(&other.added_mass);
            let ob = om(&other.damping);
            let ox = other.excitation[j]
                + (other.excitation[j + 1] - other.excitation[j]) * Complex::new(s, 0.0);
            omega.push(w);
            am.push(self.added_mass[k].zip_map(&oa, mix));
            bm.push(self.damping[k].zip_map(&ob, mix));
            xm.push(self.excitation[k].zip_map(&ox, |a, b| a + (b - a) * Complex::new(t, 0.0)));
        }
        if omega.len() < 2 {
            return Err(HydroError::Resolve(format!(
                "{} and {} share no frequency band to interpolate over",
                self.source, other.source
            )));
        }
        out.omega_rad_s = omega;
        out.added_mass = am;
        out.damping = bm;
        out.excitation = xm;
        out.added_mass_inf = self.added_mass_inf.zip_map(&other.added_mass_inf, mix);
        out.hydrostatic_stiffness = self
            .hydrostatic_stiffness
            .zip_map(&other.hydrostatic_stiffness, mix);
        out.draft_m = match (self.draft_m, other.draft_m) {
            (Some(a), Some(b)) => Some(mix(a, b)),
            _ => None,
        };
        out.displaced_volume_m3 = match (self.displaced_volume_m3, other.displaced_volume_m3) {
            (Some(a), Some(b)) => Some(mix(a, b)),
            _ => None,
        };
        Ok(out)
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
    let meta = if is_file(&meta_path) {
        Some(read_metadata(&meta_path)?)
    } else {
        None
    };
    if !is_file(&wamit::with_ext(root, "1")) {
        return Err(HydroError::Resolve(format!(
            "{}: no WAMIT database there (expected {} and {}, or a .out file, or a folder of databases)",
            root.display(),
            wamit::with_ext(root, "1").display(),
            wamit::with_ext(root, "3").display()
        )));
    }
    let mut data = wamit::read_numeric(root)?;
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
    let text = read_text(path)?;
    let meta: Metadata = serde_json::from_str(&text).map_err(|e| {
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
    if !is_dir(path) {
        let db = load(path, dims)?;
        check_geometry(&db, query)?;
        return Ok(db);
    }
    let mut entries: Vec<(f64, PathBuf)> = Vec::new();
    let mut rejected: Vec<String> = Vec::new();
    for p in list_dir(path)? {
        if p.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let m = read_metadata(&p)?;
        let same_radius = (m.radius_m - query.radius_m).abs() <= 1e-6 * query.radius_m.max(1.0);
        let same_depth = same_depth(m.depth_m.metres(), query.depth_m);
        if same_radius && same_depth {
            entries.push((m.draft_m, path.join(&m.wamit_root)));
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
            path.display(),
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
