//! The radiation fits kept on disk between invocations of `wec`, so that a run does not
//! refit the state space of a database it has seen (the fit is most of a lumped run's
//! cost).
//!
//! Where: `$WEC_CACHE_DIR` when set (`WEC_CACHE_DIR=off` disables the cache), else
//! `$XDG_CACHE_HOME/wec-twin`, else `~/.cache/wec-twin`; fits live in `fits/` there, one
//! JSON file per fit named by the SHA-256 of its [`FitKey`] (the fitting code's version,
//! the mode, the tolerance and the mode's table, bit for bit). Every f64 is stored as its
//! bits, so a fit read back is the fit that was made: outputs are the same with and
//! without the cache. A file is trusted only when its format, its key and its checksum
//! (SHA-256 of key and fit) match and its shapes agree; anything else is ignored and
//! rewritten by the next fit. Files are written to a temporary name and renamed, so a
//! reader never sees half a file. Failing to write the cache never fails a run.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use twin::hydro::fitted::{FitKey, FitStore, FittedMode};
use twin::hydro::memory::{FitError, StateSpace};

/// The environment variable that moves (or, `off`, disables) the cache.
pub const CACHE_ENV: &str = "WEC_CACHE_DIR";

/// Format tag of a cache file.
const FORMAT: &str = "wec-twin-fit-cache-1";

/// The disk cache of radiation fits (or none, when disabled).
#[derive(Debug)]
pub struct DiskFitCache {
    dir: Option<PathBuf>,
    hits: AtomicUsize,
    misses: AtomicUsize,
}

/// A fit as stored: every f64 as 16 hex digits of its bits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct StoredFit {
    order: usize,
    /// A, row-major.
    a: Vec<String>,
    b: Vec<String>,
    c: Vec<String>,
    d: String,
    error_damping: String,
    error_added_mass: String,
    added_mass_inf_time_domain: String,
    added_mass_inf_bem: String,
}

/// A cache file.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct CacheFile {
    format: String,
    /// SHA-256 of the key's bytes (also the file's name).
    key: String,
    dof: String,
    /// The tolerance's bits.
    tolerance: String,
    fit: StoredFit,
    /// SHA-256 of the key and the fit's JSON.
    checksum: String,
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// SHA-256 of bytes, hex.
pub(crate) fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

fn bits(x: f64) -> String {
    format!("{:016x}", x.to_bits())
}

fn from_bits(s: &str) -> Option<f64> {
    (s.len() == 16)
        .then(|| u64::from_str_radix(s, 16).ok())
        .flatten()
        .map(f64::from_bits)
}

fn checksum(key: &str, fit: &StoredFit) -> String {
    let json = serde_json::to_string(fit).unwrap_or_default();
    let mut h = Sha256::new();
    h.update(key.as_bytes());
    h.update(b"\n");
    h.update(json.as_bytes());
    hex(&h.finalize())
}

impl StoredFit {
    fn of(f: &FittedMode) -> Self {
        let ss = &f.state_space;
        let n = ss.order();
        Self {
            order: n,
            a: (0..n * n).map(|k| bits(ss.a[(k / n, k % n)])).collect(),
            b: ss.b.iter().map(|x| bits(*x)).collect(),
            c: ss.c.iter().map(|x| bits(*x)).collect(),
            d: bits(ss.d),
            error_damping: bits(f.error.damping),
            error_added_mass: bits(f.error.added_mass),
            added_mass_inf_time_domain: bits(f.added_mass_inf_time_domain),
            added_mass_inf_bem: bits(f.added_mass_inf_bem),
        }
    }

    fn fitted(&self) -> Option<FittedMode> {
        let n = self.order;
        if n == 0 || self.a.len() != n * n || self.b.len() != n || self.c.len() != n {
            return None;
        }
        let all = |v: &[String]| v.iter().map(|s| from_bits(s)).collect::<Option<Vec<f64>>>();
        let a = all(&self.a)?;
        let b = all(&self.b)?;
        let c = all(&self.c)?;
        Some(FittedMode {
            state_space: StateSpace {
                a: DMatrix::from_row_slice(n, n, &a),
                b: DVector::from_vec(b),
                c: DVector::from_vec(c),
                d: from_bits(&self.d)?,
            },
            error: FitError {
                damping: from_bits(&self.error_damping)?,
                added_mass: from_bits(&self.error_added_mass)?,
            },
            added_mass_inf_time_domain: from_bits(&self.added_mass_inf_time_domain)?,
            added_mass_inf_bem: from_bits(&self.added_mass_inf_bem)?,
        })
    }
}

/// The cache folder the environment asks for (`None`: disabled or no home).
pub fn cache_dir() -> Option<PathBuf> {
    match std::env::var_os(CACHE_ENV) {
        Some(v) if v == "off" => None,
        Some(v) if !v.is_empty() => Some(PathBuf::from(v)),
        _ => {
            if let Some(x) = std::env::var_os("XDG_CACHE_HOME").filter(|v| !v.is_empty()) {
                Some(PathBuf::from(x).join("wec-twin"))
            } else {
                std::env::var_os("HOME")
                    .filter(|v| !v.is_empty())
                    .map(|h| PathBuf::from(h).join(".cache").join("wec-twin"))
            }
        }
    }
}

static TEMP_COUNTER: AtomicUsize = AtomicUsize::new(0);

impl DiskFitCache {
    /// The cache where the environment says ([`cache_dir`]).
    pub fn from_env() -> Self {
        Self::at(cache_dir())
    }

    /// The cache in `dir` (`None`: disabled).
    pub fn at(dir: Option<PathBuf>) -> Self {
        Self {
            dir: dir.map(|d| d.join("fits")),
            hits: AtomicUsize::new(0),
            misses: AtomicUsize::new(0),
        }
    }

    /// The folder of the fits, when enabled.
    pub fn dir(&self) -> Option<&Path> {
        self.dir.as_deref()
    }

    /// Fits found and fits not found so far.
    pub fn counts(&self) -> (usize, usize) {
        (
            self.hits.load(Ordering::Relaxed),
            self.misses.load(Ordering::Relaxed),
        )
    }

    /// The file of a key.
    pub fn file_of(&self, key: &FitKey) -> Option<PathBuf> {
        let name = sha256_hex(&key.bytes);
        self.dir.as_ref().map(|d| d.join(format!("{name}.json")))
    }

    fn read(&self, key: &FitKey) -> Option<FittedMode> {
        let path = self.file_of(key)?;
        let text = std::fs::read_to_string(&path).ok()?;
        let file: CacheFile = serde_json::from_str(&text).ok()?;
        let digest = sha256_hex(&key.bytes);
        let trusted = file.format == FORMAT
            && file.key == digest
            && file.dof == key.dof.name()
            && file.tolerance == bits(key.tolerance)
            && file.checksum == checksum(&file.key, &file.fit);
        if !trusted {
            return None;
        }
        file.fit.fitted()
    }
}

impl FitStore for DiskFitCache {
    fn load(&self, key: &FitKey) -> Option<FittedMode> {
        let found = self.read(key);
        let counter = if found.is_some() {
            &self.hits
        } else {
            &self.misses
        };
        counter.fetch_add(1, Ordering::Relaxed);
        found
    }

    fn store(&self, key: &FitKey, fit: &FittedMode) {
        let (Some(dir), Some(path)) = (self.dir.as_ref(), self.file_of(key)) else {
            return;
        };
        let digest = sha256_hex(&key.bytes);
        let stored = StoredFit::of(fit);
        let file = CacheFile {
            format: FORMAT.to_string(),
            checksum: checksum(&digest, &stored),
            key: digest,
            dof: key.dof.name().to_string(),
            tolerance: bits(key.tolerance),
            fit: stored,
        };
        let Ok(text) = serde_json::to_string_pretty(&file) else {
            return;
        };
        if std::fs::create_dir_all(dir).is_err() {
            return;
        }
        let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(".{}.{}.{n}.partial", file.key, std::process::id()));
        if std::fs::write(&tmp, text).is_ok() && std::fs::rename(&tmp, &path).is_ok() {
            return;
        }
        let _ = std::fs::remove_file(&tmp);
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use twin::hydro::fitted::{fit_mode_stored, FitOrigin};
    use twin::hydro::Dof;

    fn database() -> twin::hydro::HydroDatabase {
        let q = twin::hydro::BuoyQuery {
            radius_m: 0.6,
            draft_m: 0.2169,
            depth_m: 1.2,
            density_kg_m3: 1000.0,
        };
        twin::hydro::resolve(Path::new(twin::builtin::HYDRO_DATABASE), &q).unwrap()
    }

    #[test]
    fn a_fit_read_back_is_the_fit_made_and_a_damaged_file_is_refitted() {
        let t = tempfile::tempdir().unwrap();
        let cache = DiskFitCache::at(Some(t.path().to_path_buf()));
        let db = database();
        let (made, o1) = fit_mode_stored(&db, Dof::Heave, 0.02, &cache);
        assert_eq!(o1, FitOrigin::Fitted);
        let (read, o2) = fit_mode_stored(&db, Dof::Heave, 0.02, &cache);
        assert_eq!(o2, FitOrigin::Stored);
        assert_eq!(made, read);
        assert_eq!(cache.counts(), (1, 1));
        let key = FitKey::new(&db, Dof::Heave, 0.02);
        let file = cache.file_of(&key).unwrap();
        assert!(file.starts_with(t.path().join("fits")));
        // One changed digit of a stored number: the checksum no longer matches.
        let text = std::fs::read_to_string(&file).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let d = v["fit"]["d"].as_str().unwrap().to_string();
        let flipped = format!("{}{}", &d[..15], if d.ends_with('0') { '1' } else { '0' });
        std::fs::write(&file, text.replace(&d, &flipped)).unwrap();
        assert!(cache.load(&key).is_none());
        // Garbage, or a file of another key under this name, is not trusted either.
        std::fs::write(&file, "{ not json").unwrap();
        assert!(cache.load(&key).is_none());
        let other = FitKey::new(&db, Dof::Surge, 0.02);
        let (surge, _) = fit_mode_stored(&db, Dof::Surge, 0.02, &cache);
        std::fs::copy(cache.file_of(&other).unwrap(), &file).unwrap();
        assert!(cache.load(&key).is_none());
        // The next fit rewrites the file, and it is trusted again.
        let (again, o3) = fit_mode_stored(&db, Dof::Heave, 0.02, &cache);
        assert_eq!((o3, &again), (FitOrigin::Fitted, &made));
        assert_eq!(cache.load(&key).unwrap(), made);
        assert_ne!(surge, made);
    }

    #[test]
    fn a_disabled_cache_keeps_nothing() {
        let cache = DiskFitCache::at(None);
        let db = database();
        let (_, o) = fit_mode_stored(&db, Dof::Heave, 0.02, &cache);
        assert_eq!(o, FitOrigin::Fitted);
        assert_eq!(
            fit_mode_stored(&db, Dof::Heave, 0.02, &cache).1,
            FitOrigin::Fitted
        );
        assert!(cache.dir().is_none());
    }

    #[test]
    fn bits_round_trip_every_f64() {
        for x in [
            0.0,
            -0.0,
            1.0 / 3.0,
            f64::INFINITY,
            f64::MIN_POSITIVE,
            -1e300,
        ] {
            assert_eq!(from_bits(&bits(x)).unwrap().to_bits(), x.to_bits());
        }
        assert!(from_bits("xyz").is_none());
    }
}
