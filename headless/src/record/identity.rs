//! The identity of the hydrodynamic database a run used: its source description and a
//! SHA-256 over the files it was read from. A built-in database (`builtin:hydro/…`, the
//! default) is identified by its `builtin:` names and the bytes built into the binary.

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

/// Extensions of the database files the twin reads (WAMIT numeric files, reports, and the
/// geometry metadata).
const DATABASE_EXTENSIONS: [&str; 5] = ["1", "3", "hst", "out", "json"];

/// Which database a run used.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DatabaseIdentity {
    /// The database's source description (`HydroDatabase::source`: a file root, or a
    /// folder with the two drafts interpolated between).
    pub source: String,
    /// The files the description names, sorted.
    pub files: Vec<PathBuf>,
    /// SHA-256 over the files (name, length and content of each, in order), hex; `None`
    /// when no file could be identified or read.
    pub sha256: Option<String>,
}

impl DatabaseIdentity {
    /// The identity of the database described by `source`, found from `database_path`
    /// (the scenario's `buoy.hydro_database`: a folder, a WAMIT root or a `.out` file, or
    /// a `builtin:` one).
    pub fn of(source: &str, database_path: &Path) -> Self {
        let files = database_files(source, database_path);
        let sha256 = sha256_of_files(&files);
        Self {
            source: source.to_string(),
            files,
            sha256,
        }
    }
}

/// The database files a source description names: files in the database's folder (or
/// beside its root) whose path without extension appears in `source` as a whole word, with
/// an extension the twin reads. Sorted; empty when none is found. Built-in folders are
/// listed like folders of the file system.
pub fn database_files(source: &str, database_path: &Path) -> Vec<PathBuf> {
    let dir = if twin::builtin::is_dir(database_path) {
        database_path.to_path_buf()
    } else {
        database_path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."))
    };
    let Ok(listing) = twin::builtin::read_dir(&dir) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = listing
        .into_iter()
        .filter(|p| twin::builtin::is_file(p))
        .filter(|p| {
            p.extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| DATABASE_EXTENSIONS.contains(&e))
        })
        .filter(|p| {
            let Some(stem) = p.file_stem() else {
                return false;
            };
            let root = dir.join(stem).display().to_string();
            let whole = p.display().to_string();
            names(source, &root) || names(source, &whole)
        })
        .collect();
    files.sort();
    files
}

/// Whether `text` contains `word` followed by the end, a space, a `)` or a `,`.
fn names(text: &str, word: &str) -> bool {
    text.match_indices(word).any(|(i, m)| {
        matches!(
            text[i + m.len()..].chars().next(),
            None | Some(' ') | Some(')') | Some(',')
        )
    })
}

/// SHA-256 (hex) over the files: for each, its file name, its length and its bytes.
/// `None` when the list is empty or a file cannot be read. Built-in files are hashed
/// from the bytes built into the binary.
pub fn sha256_of_files(files: &[PathBuf]) -> Option<String> {
    if files.is_empty() {
        return None;
    }
    let mut h = Sha256::new();
    for f in files {
        let bytes = twin::builtin::read(f).ok()?;
        let name = f.file_name()?.to_string_lossy().into_owned();
        h.update((name.len() as u64).to_le_bytes());
        h.update(name.as_bytes());
        h.update((bytes.len() as u64).to_le_bytes());
        h.update(&bytes);
    }
    Some(
        h.finalize()
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect::<String>(),
    )
}

/// SHA-256 (hex) of one file's bytes (a built-in file's from the binary), as
/// `sha256sum` prints it; `None` when it cannot be read.
pub fn sha256_of_file(path: &Path) -> Option<String> {
    let bytes = twin::builtin::read(path).ok()?;
    Some(
        Sha256::digest(&bytes)
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect::<String>(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_database_is_identified_by_builtin_names() {
        let dir = Path::new(twin::builtin::HYDRO_DATABASE);
        let src = format!(
            "{} (draft 0.2 m interpolated between {}/cap_d0.1956 and {}/cap_d0.2169)",
            dir.display(),
            dir.display(),
            dir.display()
        );
        let files = database_files(&src, dir);
        let names: Vec<String> = files.iter().map(|p| p.display().to_string()).collect();
        assert_eq!(names.len(), 8, "{names:?}");
        assert!(names
            .iter()
            .all(|n| n.starts_with("builtin:hydro/buoy_r0.6_h1.2/cap_d0.")));
        let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/hydro/buoy_r0.6_h1.2");
        let on_disk: Vec<PathBuf> = files
            .iter()
            .map(|p| repo.join(p.file_name().unwrap()))
            .collect();
        assert_eq!(sha256_of_files(&files), sha256_of_files(&on_disk));
        assert_eq!(
            sha256_of_file(Path::new(twin::builtin::URDF)),
            sha256_of_file(&repo.join("../../../urdf/wec.urdf"))
        );
    }

    #[test]
    fn whole_word_match_only() {
        assert!(names("a/cap_d0.19 (x)", "a/cap_d0.19"));
        assert!(names("a/cap_d0.19", "a/cap_d0.19"));
        assert!(!names("a/cap_d0.195", "a/cap_d0.19"));
    }

    #[test]
    fn finds_and_hashes_the_named_roots() {
        let t = tempfile::tempdir().unwrap();
        for n in ["a.1", "a.3", "a.hst", "a.json", "a.nc", "b.1", "ab.1"] {
            std::fs::write(t.path().join(n), n).unwrap();
        }
        let root = t.path().join("a").display().to_string();
        let src = format!(
            "{} (draft interpolated between {root} and nothing)",
            t.path().display()
        );
        let files = database_files(&src, t.path());
        let names: Vec<String> = files
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["a.1", "a.3", "a.hst", "a.json"]);
        let h1 = sha256_of_files(&files).unwrap();
        std::fs::write(t.path().join("a.3"), "changed").unwrap();
        assert_ne!(sha256_of_files(&files).unwrap(), h1);
        assert_eq!(h1.len(), 64);
    }
}
