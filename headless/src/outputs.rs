//! The files a run leaves: summary.json, timeseries.csv, mechanism.csv, written to
//! temporary names and renamed into place when complete.

use std::io::Write;
use std::path::{Path, PathBuf};

use twin::run::RunOutput;
use twin::scenario::Scenario;
use twin::signals::{MechanismState, Sample, MECHANISM_SIGNALS, SAMPLE_COLUMNS};

use crate::error::{CliError, CliResult};

/// The default output folder of a command on `scenario`: `out/<scenario name><suffix>`.
pub fn default_out_dir(scenario: &Path, suffix: &str) -> PathBuf {
    let stem = scenario
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    PathBuf::from("out").join(format!("{stem}{suffix}"))
}

pub(crate) fn io_err(path: &Path, e: std::io::Error) -> CliError {
    CliError::BadInput(format!("{}: cannot write: {e}", path.display()))
}

/// Writes `bytes` to `path` through a temporary file in the same folder.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> CliResult<()> {
    write_through_temporary(path, bytes, true)
}

/// Writes `bytes` to `path` through a temporary file in the same folder, without
/// waiting for the disk: the file is whole or absent if the process is killed (not
/// after a power cut). For the many small files of a sweep, where a flush each would
/// cost more than the run.
pub fn write_atomic_unsynced(path: &Path, bytes: &[u8]) -> CliResult<()> {
    write_through_temporary(path, bytes, false)
}

fn write_through_temporary(path: &Path, bytes: &[u8], sync: bool) -> CliResult<()> {
    write_atomic_with(path, sync, |w| w.write_all(bytes))
}

/// Writes `path` through a temporary file in the same folder, the content streamed by
/// `write` into a buffered writer (a long run's CSV is never one string in memory);
/// with `sync`, waits for the disk before the rename. On any error the temporary is
/// removed and `path` is untouched.
pub fn write_atomic_with(
    path: &Path,
    sync: bool,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> CliResult<()> {
    let tmp = temporary_path(path);
    let written = (|| {
        let mut f = std::io::BufWriter::with_capacity(1 << 16, std::fs::File::create(&tmp)?);
        write(&mut f)?;
        let f = f.into_inner().map_err(|e| e.into_error())?;
        if sync {
            f.sync_all()?;
        }
        Ok(())
    })();
    if let Err(e) = written {
        // A full disk or a vanished folder: no half-written file is left behind.
        let _ = std::fs::remove_file(&tmp);
        return Err(io_err(path, e));
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io_err(path, e)
    })
}

/// The temporary name [`write_atomic`] writes `path` under: `path` with `.partial`
/// added (`summary.json.partial`), so that two outputs differing only in their
/// extension do not share one.
pub fn temporary_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".partial");
    path.with_file_name(name)
}

/// The multibody model's mechanism signals at each sample (mechanism.csv), columns
/// `time_s` and [`MECHANISM_SIGNALS`], written to `w` row by row.
pub fn write_mechanism_csv(out: &RunOutput, w: &mut dyn Write) -> std::io::Result<()> {
    write_mechanism_header(w)?;
    for (sample, m) in out.samples.iter().zip(&out.mechanism) {
        write_mechanism_row(w, sample.time_s, m)?;
    }
    Ok(())
}

/// mechanism.csv's header line.
pub fn write_mechanism_header(w: &mut dyn Write) -> std::io::Result<()> {
    w.write_all(b"time_s")?;
    for sig in &MECHANISM_SIGNALS {
        write!(w, ",{}", sig.name)?;
    }
    w.write_all(b"\n")
}

/// One line of mechanism.csv.
pub fn write_mechanism_row(
    w: &mut dyn Write,
    time_s: f64,
    m: &MechanismState,
) -> std::io::Result<()> {
    let values = m.values();
    let mut line = Vec::with_capacity(24 * (values.len() + 1));
    crate::shortest::push_f64(&mut line, time_s);
    for v in values {
        line.push(b',');
        crate::shortest::push_f64(&mut line, v);
    }
    line.push(b'\n');
    w.write_all(&line)
}

/// The window's impacts and engagements priced one by one (events.csv): when each began,
/// its kind, the mesh or clutch, the energy its episode dissipated in the window, and
/// whether it began before the window.
pub fn write_events_csv(out: &RunOutput, w: &mut dyn Write) -> std::io::Result<()> {
    w.write_all(b"time_s,kind,element,energy_j,continued\n")?;
    for e in &out.priced_events {
        let mut line = Vec::with_capacity(64);
        crate::shortest::push_f64(&mut line, e.time_s);
        line.extend_from_slice(format!(",{},{},", e.kind.name(), e.element).as_bytes());
        crate::shortest::push_f64(&mut line, e.energy_j);
        line.extend_from_slice(format!(",{}\n", e.continued).as_bytes());
        w.write_all(&line)?;
    }
    Ok(())
}

/// Writes events.csv into `dir` for a run that priced events (a model with a
/// mechanism).
pub fn write_events(dir: &Path, out: &RunOutput) -> CliResult<()> {
    if out.priced_events.is_empty() && out.summary.multibody.is_none() {
        return Ok(());
    }
    write_atomic_with(&dir.join("events.csv"), true, |w| write_events_csv(out, w))
}

/// The CSV text of a run's samples (timeseries.csv), written to `w` row by row.
pub fn write_timeseries_csv(out: &RunOutput, w: &mut dyn Write) -> std::io::Result<()> {
    write_timeseries_header(w)?;
    for row in &out.samples {
        write_timeseries_row(w, row)?;
    }
    Ok(())
}

/// timeseries.csv's header line.
pub fn write_timeseries_header(w: &mut dyn Write) -> std::io::Result<()> {
    w.write_all(SAMPLE_COLUMNS.join(",").as_bytes())?;
    w.write_all(b"\n")
}

/// One line of timeseries.csv: every value in the shortest form that round-trips.
pub fn write_timeseries_row(w: &mut dyn Write, row: &Sample) -> std::io::Result<()> {
    let values = row.values();
    let mut line = Vec::with_capacity(24 * values.len());
    for (i, v) in values.iter().enumerate() {
        if i > 0 {
            line.push(b',');
        }
        // The bytes of `{v}`, at a fraction of its cost (see `shortest`).
        crate::shortest::push_f64(&mut line, *v);
    }
    line.push(b'\n');
    w.write_all(&line)
}

/// The summary.json document: the summary, plus provenance.
pub fn summary_json(out: &RunOutput, scenario: &Scenario) -> serde_json::Value {
    let mut v = serde_json::to_value(&out.summary).unwrap_or(serde_json::Value::Null);
    if let Some(obj) = v.as_object_mut() {
        obj.insert(
            "scenario".into(),
            serde_json::json!(scenario.source.as_ref().map(|p| p.display().to_string())),
        );
        obj.insert("hydro_database".into(), serde_json::json!(out.hydro_source));
        obj.insert(
            "radiation".into(),
            serde_json::to_value(&out.radiation).unwrap_or(serde_json::Value::Null),
        );
        obj.insert(
            "wec_version".into(),
            serde_json::json!(env!("CARGO_PKG_VERSION")),
        );
    }
    v
}

/// Prepares an output folder: creates it, and checks it can be written.
pub fn prepare_out_dir(dir: &Path) -> CliResult<()> {
    std::fs::create_dir_all(dir).map_err(|e| {
        CliError::bad(format!(
            "{}: cannot create the output folder: {e}",
            dir.display()
        ))
    })?;
    let probe = dir.join(".wec-write-probe");
    std::fs::write(&probe, b"").map_err(|e| {
        CliError::bad(format!(
            "{}: the output folder is not writable: {e}",
            dir.display()
        ))
    })?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    #[test]
    fn a_failed_write_reports_the_file_and_leaves_neither_it_nor_its_temporary() {
        let dir = tempfile::tempdir().unwrap();
        // The rename fails: the target is a folder (as a disk that fills up fails the
        // write: the error is reported and the temporary removed).
        let target = dir.path().join("summary.json");
        std::fs::create_dir(&target).unwrap();
        let e = write_atomic(&target, b"{}").unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("summary.json"), "{e}");
        assert!(!temporary_path(&target).exists());
        assert!(target.is_dir());
        // The write fails: the folder is gone.
        let gone = dir.path().join("gone").join("timeseries.csv");
        let e = write_atomic(&gone, b"x").unwrap_err();
        assert!(e.to_string().contains("timeseries.csv"), "{e}");
        // A write that succeeds leaves only the file.
        let ok = dir.path().join("ok.csv");
        write_atomic(&ok, b"a,b\n").unwrap();
        assert_eq!(std::fs::read(&ok).unwrap(), b"a,b\n");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert!(!names.iter().any(|n| n.ends_with(".partial")), "{names:?}");
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn a_full_disk_mid_write_is_reported() {
        // /dev/full fails every write with ENOSPC: the writer's own file is created
        // elsewhere, so exercise the same path on the device through a link.
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("timeseries.csv");
        std::os::unix::fs::symlink("/dev/full", temporary_path(&target)).unwrap();
        let e = write_atomic(&target, &[0u8; 1 << 16]).unwrap_err();
        assert!(e.to_string().contains("timeseries.csv"), "{e}");
        assert!(e.to_string().to_lowercase().contains("space"), "{e}");
        assert!(!target.exists(), "no file left under the output's name");
        assert!(std::fs::symlink_metadata(temporary_path(&target)).is_err());
    }
}
