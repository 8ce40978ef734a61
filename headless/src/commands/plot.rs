//! `wec plot DIR`: the study's figures of a run folder (what `wec run` writes), of a
//! sweep folder (one with `results.csv`, what `wec sweep` writes) or of a follow folder
//! (follow.csv, what `wec follow` writes: measured against the twin), as PNG and/or SVG.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{CliError, CliResult};
use crate::plots::figure::Figure;

/// Image formats of `wec plot`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// PNG only.
    Png,
    /// SVG only.
    Svg,
    /// Both.
    Both,
}

/// Arguments of `wec plot`.
#[derive(Debug, Clone, clap::Args)]
pub struct PlotArgs {
    /// A run folder (summary.json with timeseries.csv or run.mcap) or a sweep folder
    /// (results.csv, and optima.csv when there is one).
    pub dir: PathBuf,
    /// Output folder (default DIR/plots).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Image format.
    #[arg(long, value_enum, default_value = "both")]
    pub format: Format,
}

/// What a folder holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FolderKind {
    /// `wec run`'s outputs.
    Run,
    /// `wec sweep`'s outputs.
    Sweep,
    /// `wec follow`'s outputs.
    Follow,
}

/// Tells a sweep folder (results.csv) from a run folder (summary.json and the samples).
pub fn folder_kind(dir: &Path) -> CliResult<FolderKind> {
    if !dir.is_dir() {
        return Err(CliError::bad(format!("{}: no such folder", dir.display())));
    }
    if dir.join("results.csv").is_file() {
        return Ok(FolderKind::Sweep);
    }
    if dir.join("follow.csv").is_file() && dir.join("summary.json").is_file() {
        return Ok(FolderKind::Follow);
    }
    let samples = dir.join("timeseries.csv").is_file() || dir.join("run.mcap").is_file();
    if dir.join("summary.json").is_file() && samples {
        return Ok(FolderKind::Run);
    }
    Err(CliError::bad(format!(
        "{}: neither a sweep folder (results.csv, as `wec sweep` writes), a follow folder \
         (follow.csv and summary.json, as `wec follow` writes) nor a run folder \
         (summary.json with timeseries.csv or run.mcap, as `wec run` writes)",
        dir.display()
    )))
}

/// The figures of `dir`: (file stem, figure).
pub fn figures(dir: &Path) -> CliResult<Vec<(String, Figure)>> {
    let label = dir
        .canonicalize()
        .ok()
        .and_then(|p| p.file_name().map(|s| s.to_string_lossy().into_owned()))
        .unwrap_or_else(|| "run".into());
    match folder_kind(dir)? {
        FolderKind::Sweep => crate::plots::sweep::sweep_figures(dir),
        FolderKind::Follow => Ok(vec![(
            "follow".into(),
            crate::plots::follow::follow_figure(dir, &label)?,
        )]),
        FolderKind::Run => {
            let facts = crate::plots::run::read_facts(dir)?;
            let samples = crate::run_source::read_run_samples(dir)?;
            Ok(vec![(
                "run".into(),
                crate::plots::run::run_figure(&label, &samples, &facts),
            )])
        }
    }
}

impl PlotArgs {
    /// Runs `wec plot`: every figure is drawn before any file is written, so a failure
    /// leaves the output folder as it was.
    pub fn run(&self) -> CliResult<()> {
        let figures = figures(&self.dir)?;
        let out = self.out.clone().unwrap_or_else(|| self.dir.join("plots"));
        let mut files: Vec<(PathBuf, Vec<u8>)> = Vec::new();
        for (stem, fig) in &figures {
            let failed = |e: String| CliError::Failed(format!("{stem}: {e}"));
            if matches!(self.format, Format::Svg | Format::Both) {
                files.push((
                    out.join(format!("{stem}.svg")),
                    fig.svg().map_err(failed)?.into_bytes(),
                ));
            }
            if matches!(self.format, Format::Png | Format::Both) {
                files.push((out.join(format!("{stem}.png")), fig.png().map_err(failed)?));
            }
        }
        crate::outputs::prepare_out_dir(&out)?;
        for (path, bytes) in &files {
            crate::outputs::write_atomic(path, bytes)?;
        }
        let mut w = std::io::stdout().lock();
        let _ = writeln!(w, "{} figures in {}:", files.len(), out.display());
        for (path, _) in &files {
            let _ = writeln!(w, "  {}", path.display());
        }
        Ok(())
    }
}
