//! The only file access of the hydro readers: one function reads a text file, one lists
//! a directory, each serving files of the file system and the databases built into the
//! binary (`builtin:` names, [`crate::builtin`]).

use std::path::{Path, PathBuf};

use super::error::{HydroError, Result};

/// Reads a whole text file, mapping the error to [`HydroError::Io`]. A missing file must
/// be reported with [`std::io::ErrorKind::NotFound`]: optional files
/// ([`read_text_if_present`]) rely on it.
pub(crate) fn read_text(path: &Path) -> Result<String> {
    crate::builtin::read_to_string(path).map_err(|source| HydroError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The entries of a directory (their full paths, in the order the system lists them), or
/// `None` when `path` is not a directory.
pub(crate) fn list_dir(path: &Path) -> Result<Option<Vec<PathBuf>>> {
    if !crate::builtin::is_dir(path) {
        return Ok(None);
    }
    let listing = crate::builtin::read_dir(path).map_err(|source| HydroError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(Some(listing))
}

/// Reads an optional text file through [`read_text`]: `None` when it does not exist.
pub(crate) fn read_text_if_present(path: &Path) -> Result<Option<String>> {
    match read_text(path) {
        Ok(text) => Ok(Some(text)),
        Err(e) if e.is_not_found() => Ok(None),
        Err(e) => Err(e),
    }
}
