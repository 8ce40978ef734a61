//! The hidden `wec meshes`: regenerates the mechanism's visual meshes.

use std::io::Write;
use std::path::PathBuf;

use crate::error::{CliError, CliResult};

/// Arguments of the hidden `wec meshes`.
#[derive(Debug, Clone, clap::Args)]
pub struct MeshesArgs {
    /// Folder to write the OBJ files into.
    #[arg(long, default_value = "assets/meshes")]
    pub out: PathBuf,
}

impl MeshesArgs {
    /// Regenerates the mechanism's visual meshes.
    pub fn run(&self) -> CliResult<()> {
        let written = crate::meshes::write_all(&self.out).map_err(|e| {
            CliError::bad(format!(
                "{}: cannot write the meshes: {e}",
                self.out.display()
            ))
        })?;
        let mut w = std::io::stdout().lock();
        for p in written {
            let _ = writeln!(w, "wrote {}", p.display());
        }
        Ok(())
    }
}
