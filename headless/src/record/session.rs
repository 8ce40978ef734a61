//! A run's observer in `wec run`: streams the samples into the recording, and
//! stops the run on Ctrl-C; then finishes the outputs however the run ended.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use twin::hydro::{self, BuoyQuery};
use twin::mechanism::{self, Mechanism};
use twin::run::{self, Observer, RunError, RunOutput, Sample};
use twin::scenario::Scenario;
use twin::sensors::{Reading, SensorNoise};
use twin::signals::MechanismState;

use crate::error::CliError;
use crate::interrupt::Interrupt;

use super::identity::DatabaseIdentity;
use super::worker::{Stopped, Worker};
use super::writer::{Recorder, RecordingInfo, RunStatus};
use super::{FILE_NAME, INCOMPLETE_FILE_NAME, PARTIAL_FILE_NAME};

/// Observer of a `wec run`: the recorder (unless `--no-record`), the interrupt flag.
#[derive(Debug)]
pub struct RunObserver {
    recorder: Option<Recorder>,
    /// Whether the run is recorded.
    recorded: bool,
    interrupt: Interrupt,
    started: Instant,
    scenario: Scenario,
    /// timeseries.csv and mechanism.csv, streamed as the samples come.
    csv: CsvStreams,
    /// The run's changes, and how many of them are recorded.
    journal: Option<(twin::changes::Journal, usize)>,
    /// The rig's sensors (`[sensors]`): their readings go to sensors.csv and
    /// `/wec/sensors`.
    sensors: Option<SensorNoise>,
}

/// The run's CSVs written while it goes on, under temporary names
/// ([`crate::outputs::temporary_path`]), so that the run keeps no sample in memory. The
/// rows are formatted and written on a writer thread ([`Worker`]), in order.
#[derive(Debug)]
struct CsvStreams {
    dir: PathBuf,
    worker: Option<Worker<CsvRow, CsvFiles, CliError>>,
    error: Option<CliError>,
}

/// A sample's rows: timeseries.csv's, for a model with a mechanism mechanism.csv's, and
/// the sensors' reading at it when they read (sensors.csv).
type CsvRow = (Sample, Option<MechanismState>, Option<Reading>);

/// The files streamed on the CSV writer thread (their final names).
const STREAMED: [&str; 3] = ["timeseries.csv", "mechanism.csv", "sensors.csv"];

/// The streamed CSVs, on the writer thread; each opened at its first row.
struct CsvFiles {
    /// The temporary names of timeseries.csv and mechanism.csv.
    timeseries_path: PathBuf,
    mechanism_path: PathBuf,
    timeseries: Option<std::io::BufWriter<std::fs::File>>,
    mechanism: Option<std::io::BufWriter<std::fs::File>>,
    /// sensors.csv (temporary name, measured signals' names), opened at the first reading.
    sensors_path: PathBuf,
    sensor_names: Vec<&'static str>,
    sensors: Option<std::io::BufWriter<std::fs::File>>,
}

impl CsvFiles {
    fn open(
        path: &Path,
        header: fn(&mut dyn Write) -> std::io::Result<()>,
    ) -> std::io::Result<std::io::BufWriter<std::fs::File>> {
        let mut w = std::io::BufWriter::with_capacity(1 << 16, std::fs::File::create(path)?);
        header(&mut w)?;
        Ok(w)
    }

    /// Writes one sample's rows; the error names the file.
    fn write(&mut self, (sample, mech, reading): CsvRow) -> Result<(), CliError> {
        if let Some(r) = reading {
            self.write_reading(&r)?;
        }
        let path = &self.timeseries_path;
        let written = match &mut self.timeseries {
            Some(w) => crate::outputs::write_timeseries_row(w, &sample),
            None => Self::open(path, crate::outputs::write_timeseries_header).and_then(|mut w| {
                crate::outputs::write_timeseries_row(&mut w, &sample)?;
                self.timeseries = Some(w);
                Ok(())
            }),
        };
        written.map_err(|e| crate::outputs::io_err(path, e))?;
        let Some(m) = mech else { return Ok(()) };
        let path = &self.mechanism_path;
        let written = match &mut self.mechanism {
            Some(w) => crate::outputs::write_mechanism_row(w, sample.time_s, &m),
            None => Self::open(path, crate::outputs::write_mechanism_header).and_then(|mut w| {
                crate::outputs::write_mechanism_row(&mut w, sample.time_s, &m)?;
                self.mechanism = Some(w);
                Ok(())
            }),
        };
        written.map_err(|e| crate::outputs::io_err(path, e))
    }

    /// One line of sensors.csv (`time_s` and the measured signals, by their names).
    fn write_reading(&mut self, r: &Reading) -> Result<(), CliError> {
        let path = &self.sensors_path;
        let mut line = Vec::with_capacity(24 * (1 + r.values.len()));
        crate::shortest::push_f64(&mut line, r.time_s);
        for v in &r.values {
            line.push(b',');
            crate::shortest::push_f64(&mut line, *v);
        }
        line.push(b'\n');
        let written = match &mut self.sensors {
            Some(w) => w.write_all(&line),
            None => std::fs::File::create(path).and_then(|f| {
                let mut w = std::io::BufWriter::with_capacity(1 << 16, f);
                w.write_all(b"time_s")?;
                for n in &self.sensor_names {
                    w.write_all(b",")?;
                    w.write_all(n.as_bytes())?;
                }
                w.write_all(b"\n")?;
                w.write_all(&line)?;
                self.sensors = Some(w);
                Ok(())
            }),
        };
        written.map_err(|e| crate::outputs::io_err(path, e))
    }
}

/// The temporary name `name` is streamed under in `dir`.
fn temporary(dir: &Path, name: &str) -> PathBuf {
    crate::outputs::temporary_path(&dir.join(name))
}

impl CsvStreams {
    fn start(dir: &Path, sensor_names: Vec<&'static str>) -> Result<Self, CliError> {
        let files = CsvFiles {
            timeseries_path: temporary(dir, "timeseries.csv"),
            mechanism_path: temporary(dir, "mechanism.csv"),
            timeseries: None,
            mechanism: None,
            sensors_path: temporary(dir, "sensors.csv"),
            sensor_names,
            sensors: None,
        };
        let worker = Worker::spawn("wec-csv", files, |f: &mut CsvFiles, row: CsvRow| {
            f.write(row)
        })
        .map_err(|e| CliError::Failed(format!("cannot start the CSV writer thread: {e}")))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            worker: Some(worker),
            error: None,
        })
    }

    /// The writer thread's error, once it has stopped (it is joined and kept).
    fn stopped(&mut self) {
        let e = match self.worker.take().map(Worker::finish) {
            Some(Err(Stopped::Failed(e))) => e,
            Some(Err(Stopped::Panicked(m))) => CliError::Failed(format!(
                "{}: {m}",
                temporary(&self.dir, "timeseries.csv").display()
            )),
            Some(Ok(_)) | None => CliError::Failed(format!(
                "{}: the CSV writer thread stopped",
                temporary(&self.dir, "timeseries.csv").display()
            )),
        };
        self.error = Some(e);
    }

    /// Queues one sample's rows; false (and the error kept) when the writer thread has
    /// stopped on an error.
    fn write(
        &mut self,
        sample: &Sample,
        mech: Option<&MechanismState>,
        reading: Option<Reading>,
    ) -> bool {
        if self.error.is_some() {
            return false;
        }
        let row = (*sample, mech.copied(), reading);
        if self.worker.as_mut().is_some_and(|w| w.push(row)) {
            return true;
        }
        self.stopped();
        false
    }

    /// Waits until every row queued so far is written; false (and the error kept) when
    /// the writer thread has stopped.
    fn catch_up(&mut self) -> bool {
        if self.error.is_some() {
            return false;
        }
        if self.worker.as_mut().is_some_and(Worker::sync) {
            return true;
        }
        self.stopped();
        false
    }

    /// Flushes the streams and renames them to `timeseries<suffix>.csv`,
    /// `mechanism<suffix>.csv` and `sensors<suffix>.csv` (suffix "" or ".incomplete").
    fn finish(&mut self, suffix: &str) -> Result<(), CliError> {
        if self.error.is_none() {
            match self.worker.take().map(Worker::finish) {
                Some(Ok(files)) => return self.rename(files, suffix),
                Some(Err(Stopped::Failed(e))) => self.error = Some(e),
                Some(Err(Stopped::Panicked(m))) => {
                    self.error = Some(CliError::Failed(format!(
                        "{}: {m}",
                        temporary(&self.dir, "timeseries.csv").display()
                    )));
                }
                // Finished already.
                None => return Ok(()),
            }
        }
        let e = self.error.take();
        self.discard();
        e.map_or(Ok(()), Err)
    }

    fn rename(&mut self, files: CsvFiles, suffix: &str) -> Result<(), CliError> {
        for (name, stream) in [
            ("timeseries", files.timeseries),
            ("mechanism", files.mechanism),
            ("sensors", files.sensors),
        ] {
            let Some(w) = stream else { continue };
            let tmp = temporary(&self.dir, &format!("{name}.csv"));
            let path = self.dir.join(format!("{name}{suffix}.csv"));
            let done = w
                .into_inner()
                .map_err(|e| e.into_error())
                .and_then(|f| f.sync_all())
                .and_then(|()| std::fs::rename(&tmp, &path));
            if let Err(e) = done {
                let _ = std::fs::remove_file(&tmp);
                self.discard();
                return Err(crate::outputs::io_err(&path, e));
            }
        }
        Ok(())
    }

    /// Removes what was streamed (the writer thread ended first).
    fn discard(&mut self) {
        if let Some(w) = self.worker.take() {
            let _ = w.finish();
        }
        for name in STREAMED {
            let _ = std::fs::remove_file(temporary(&self.dir, name));
        }
    }
}

/// The mechanism adapted to a scenario.
pub fn mechanism_for(scn: &Scenario) -> Result<Mechanism, CliError> {
    let mut mech =
        Mechanism::load(&mechanism::default_urdf()).map_err(|e| CliError::Failed(e.to_string()))?;
    let draft = scn
        .draft_m()
        .map_err(|e| CliError::BadInput(e.to_string()))?;
    mech.adapt(
        scn.buoy.mass_kg,
        scn.pto.flywheel_inertia_kg_m2,
        scn.buoy.radius_m,
        draft,
        twin::setup::hfw_branch(scn).is_some(),
    );
    Ok(mech)
}

/// Removes a previous run's recording from `dir`, so that it cannot pass for this run's.
pub fn remove_stale(dir: &Path) -> Result<(), CliError> {
    for name in [FILE_NAME, PARTIAL_FILE_NAME, INCOMPLETE_FILE_NAME] {
        let p = dir.join(name);
        if p.exists() {
            std::fs::remove_file(&p)
                .map_err(|e| CliError::BadInput(format!("{}: cannot remove: {e}", p.display())))?;
        }
    }
    Ok(())
}

impl RunObserver {
    /// Starts observing a run of `model` on `scn`, recording into `dir` when `record`.
    /// Builds the scenario's wave field and resolves its database (for the recording's
    /// water and metadata); their errors are the scenario's, as the run would report.
    pub fn start(
        scn: &Scenario,
        model: &str,
        dir: &Path,
        record: bool,
        interrupt: Interrupt,
    ) -> Result<Self, CliError> {
        let wave = run::wave_field(scn)?;
        let db_path = scn
            .buoy
            .hydro_database
            .clone()
            .unwrap_or_else(run::default_database);
        let query = BuoyQuery {
            radius_m: scn.buoy.radius_m,
            draft_m: scn.draft_m()?,
            depth_m: scn.water.depth_m.metres(),
            density_kg_m3: scn.water.density_kg_m3,
        };
        let hydro_source = hydro::resolve(&db_path, &query)?.source;
        let sensors = SensorNoise::of(scn);
        let csv = CsvStreams::start(
            dir,
            sensors.as_ref().map(SensorNoise::names).unwrap_or_default(),
        )?;
        let recorder = if record {
            let mech = mechanism_for(scn)?;
            let database = DatabaseIdentity::of(&hydro_source, &db_path);
            let info = RecordingInfo {
                scenario: scn,
                model,
                database: &database,
                wave: &wave,
                mechanism: &mech,
            };
            Some(
                Recorder::create(dir, &info, sensors.as_ref().map(SensorNoise::names))
                    .map_err(|e| CliError::BadInput(e.to_string()))?,
            )
        } else {
            None
        };
        Ok(Self {
            recorded: recorder.is_some(),
            recorder,
            interrupt,
            started: Instant::now(),
            scenario: scn.clone(),
            csv,
            journal: None,
            sensors,
        })
    }

    /// Records the changes of the running scenario `journal` gets (on `/wec/events`,
    /// each before the first sample after it acted).
    pub fn follow(&mut self, journal: twin::changes::Journal) {
        self.journal = Some((journal, 0));
    }

    /// What went wrong writing the recording, if anything did.
    pub fn recording_error(&self) -> Option<CliError> {
        if let Some(e) = &self.csv.error {
            return Some(CliError::BadInput(e.to_string()));
        }
        self.recorder
            .as_ref()
            .and_then(|r| r.error())
            .map(|e| CliError::BadInput(e.to_string()))
    }

    /// Waits until the writer threads have written every sample given so far (so that
    /// the run's wall time covers its outputs); an error they met is kept for
    /// [`RunObserver::recording_error`] and the finishing calls.
    pub fn catch_up(&mut self) {
        self.csv.catch_up();
        if let Some(r) = &mut self.recorder {
            let _ = r.catch_up();
        }
    }

    /// Finishes the streamed timeseries.csv and mechanism.csv of a complete run.
    pub fn finish_csv(&mut self) -> Result<(), CliError> {
        self.finish_csv_as("")
    }

    /// Finishes the CSVs as `timeseries<suffix>.csv` …; when they fail (a write error
    /// the writer thread met, a rename), the recording is given up too, so that no
    /// recording is left of a run whose outputs are not whole.
    fn finish_csv_as(&mut self, suffix: &str) -> Result<(), CliError> {
        let finished = self.csv.finish(suffix);
        if finished.is_err() {
            if let Some(r) = self.recorder.take() {
                r.discard();
            }
        }
        finished
    }

    /// Finishes the recording of a complete run (`summary` is the summary.json document);
    /// returns the recording's path.
    pub fn finish(&mut self, summary: &serde_json::Value) -> Result<Option<PathBuf>, CliError> {
        match self.recorder.take() {
            Some(r) => r
                .finish(Some(summary), &RunStatus::Complete)
                .map(Some)
                .map_err(|e| CliError::BadInput(e.to_string())),
            None => Ok(None),
        }
    }

    /// Ends a run that returned an error. An interruption (Ctrl-C, SIGTERM) keeps its
    /// data: timeseries.csv of the samples so far, the recording finished with the
    /// partial summary, and summary.json with `"complete": false`; the returned error
    /// carries exit code 130 (143 for SIGTERM). A recording that failed to write is
    /// reported as such; any other error finishes the recording with its message.
    pub fn abandon(mut self, dir: &Path, error: RunError) -> CliError {
        if let Some(e) = self.recording_error() {
            if let Some(r) = self.recorder.take() {
                r.discard();
            }
            self.csv.discard();
            return e;
        }
        let (at_s, output, code) = match (error, self.interrupt.received()) {
            (RunError::Interrupted { time_s, output }, Some(code)) => (time_s, output, code),
            (RunError::Diverged { error, output }, _) => {
                return match self.write_incomplete(dir, &error, *output) {
                    Ok(()) => CliError::Failed(format!(
                        "{error}\n  wrote what the run had made in {}: \
                         timeseries.incomplete.csv, summary.incomplete.json (\"complete\": \
                         false){}",
                        dir.display(),
                        if self.recorded {
                            format!(", {INCOMPLETE_FILE_NAME}")
                        } else {
                            String::new()
                        }
                    )),
                    Err(e) => e,
                };
            }
            (error, _) => {
                self.csv.discard();
                if let Some(r) = self.recorder.take() {
                    let status = RunStatus::Failed {
                        message: error.to_string(),
                    };
                    let _ = r.finish(None, &status);
                }
                return error.into();
            }
        };
        let reason = self.interrupt.name().to_string();
        match self.write_partial(dir, at_s, *output, &reason) {
            Ok(()) => CliError::Interrupted {
                message: format!(
                    "interrupted by {reason} at t = {at_s:.3} s; wrote the samples so far to {} \
                     (timeseries.csv, {FILE_NAME}, summary.json with \"complete\": false)",
                    dir.display()
                ),
                code,
            },
            Err(e) => e,
        }
    }

    /// Writes a run that blew up under names that cannot pass for a complete run's:
    /// `timeseries.incomplete.csv` (and `mechanism.incomplete.csv`), the recording
    /// finished as [`INCOMPLETE_FILE_NAME`], `summary.incomplete.json` last, with
    /// `"complete": false` and the error.
    fn write_incomplete(
        &mut self,
        dir: &Path,
        error: &twin::model::ModelError,
        mut output: RunOutput,
    ) -> Result<(), CliError> {
        output.summary.wall_time_s = self.started.elapsed().as_secs_f64();
        self.finish_csv_as(".incomplete")?;
        let mut json = crate::outputs::summary_json(&output, &self.scenario);
        if let Some(obj) = json.as_object_mut() {
            obj.insert("error".into(), serde_json::json!(error.to_string()));
            obj.insert(
                "note".into(),
                serde_json::json!(
                    "the run failed: figures over the steady-state window up to the failure \
                     (over the whole run when the window had not begun); not a result"
                ),
            );
        }
        let status = RunStatus::Failed {
            message: error.to_string(),
        };
        self.close(&json, &status, &dir.join("summary.incomplete.json"))
    }

    /// Finishes the recording with `json` and `status`, then writes `json` to
    /// `summary_path` (last, so that a summary means the rest is whole).
    fn close(
        &mut self,
        json: &serde_json::Value,
        status: &RunStatus,
        summary_path: &Path,
    ) -> Result<(), CliError> {
        if let Some(r) = self.recorder.take() {
            r.finish(Some(json), status)
                .map_err(|e| CliError::BadInput(e.to_string()))?;
        }
        let text = serde_json::to_string_pretty(json)
            .map_err(|e| CliError::Failed(format!("cannot format the summary: {e}")))?;
        crate::outputs::write_atomic(summary_path, text.as_bytes())
    }

    fn write_partial(
        &mut self,
        dir: &Path,
        at_s: f64,
        mut output: RunOutput,
        reason: &str,
    ) -> Result<(), CliError> {
        output.summary.wall_time_s = self.started.elapsed().as_secs_f64();
        self.finish_csv_as("")?;
        let mut json = crate::outputs::summary_json(&output, &self.scenario);
        if let Some(obj) = json.as_object_mut() {
            obj.insert("interrupted_at_s".into(), serde_json::json!(at_s));
            obj.insert(
                "note".into(),
                serde_json::json!(format!(
                    "interrupted by {reason}: figures over the steady-state window up to the \
                     interruption (over the whole run when the window had not begun); the \
                     energy audit is closed up to the interruption"
                )),
            );
        }
        let status = RunStatus::Interrupted {
            at_s,
            reason: reason.into(),
        };
        self.close(&json, &status, &dir.join("summary.json"))
    }
}

impl Observer for RunObserver {
    /// The CSVs are streamed: the driver keeps no sample.
    fn keeps_samples(&self) -> bool {
        false
    }

    fn sample(&mut self, sample: &Sample) -> bool {
        self.sample_with_mechanism(sample, None)
    }

    fn sample_with_mechanism(&mut self, sample: &Sample, mech: Option<&MechanismState>) -> bool {
        let reading = self.sensors.as_mut().and_then(|s| s.read(sample));
        if !self.csv.write(sample, mech, reading.clone()) {
            return false;
        }
        if let Some(r) = &mut self.recorder {
            if let Some((journal, seen)) = &mut self.journal {
                for c in journal.since(*seen) {
                    *seen += 1;
                    if r.record_change(&c).is_err() {
                        return false;
                    }
                }
            }
            if !r.sample(sample) {
                return false;
            }
            if let Some(reading) = &reading {
                if r.record_reading(reading).is_err() {
                    return false;
                }
            }
        }
        self.interrupt.received().is_none()
    }
}
