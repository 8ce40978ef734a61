//! The recorder: an [`Observer`] that streams a run into an MCAP file as its samples come.

use std::collections::BTreeMap;
use std::fmt;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions, Writer};
use twin::changes::Applied;
use twin::mechanism::Mechanism;
use twin::run::{Observer, Sample};
use twin::scenario::Scenario;
use twin::sensors::Reading;
use twin::signals::{SignalKind, SIGNALS};
use twin::waves::WaveField;

use super::identity::DatabaseIdentity;
use super::json;
use super::scene::{self, Stamp, Water};
use super::schema;
use super::worker::{Stopped, Worker};
use super::{
    time_ns, CHANGE_SCHEMA, CHUNK_DURATION_S, EVENTS_TOPIC, FILE_NAME, FRAME_TRANSFORMS_SCHEMA,
    INCOMPLETE_FILE_NAME, PARTIAL_FILE_NAME, SCENE_RATE_HZ, SCENE_TOPIC, SCENE_UPDATE_SCHEMA,
    SENSORS_SCHEMA, SENSORS_TOPIC, SIGNALS_SCHEMA, SIGNALS_TOPIC, SUMMARY_SCHEMA, SUMMARY_TOPIC,
    TF_RATE_HZ, TF_TOPIC, WATER_TOPIC,
};

/// Uncompressed size at which a chunk is closed even within its second (bytes).
const CHUNK_SIZE_CAP: u64 = 4 << 20;

/// A recording that cannot be written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordError {
    /// The file.
    pub path: PathBuf,
    /// What went wrong.
    pub message: String,
}

impl fmt::Display for RecordError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: cannot write the recording: {}",
            self.path.display(),
            self.message
        )
    }
}

impl std::error::Error for RecordError {}

/// What a recording describes, besides its samples.
#[derive(Debug, Clone, Copy)]
pub struct RecordingInfo<'a> {
    /// The scenario as run.
    pub scenario: &'a Scenario,
    /// `lumped` or `multibody`.
    pub model: &'a str,
    /// The hydrodynamic database.
    pub database: &'a DatabaseIdentity,
    /// The wave field (drawn as the water surface).
    pub wave: &'a WaveField,
    /// The mechanism, adapted to the scenario (`Mechanism::adapt`).
    pub mechanism: &'a Mechanism,
}

/// How a recorded run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum RunStatus {
    /// The run finished.
    Complete,
    /// The run was stopped (Ctrl-C, SIGTERM) at a simulation time.
    Interrupted {
        /// Simulation time of the last sample.
        at_s: f64,
        /// Why.
        reason: String,
    },
    /// The run failed.
    Failed {
        /// The error.
        message: String,
    },
}

/// Channels of a recording.
#[derive(Debug, Clone)]
struct Channels {
    signals: u16,
    tf: u16,
    scene: u16,
    water: u16,
    summary: u16,
    events: u16,
    /// `/wec/sensors` and the measured signals' names, with `[sensors]`.
    sensors: Option<(u16, Vec<&'static str>)>,
}

/// What the writer thread is given, in order. (Samples are nearly every job: boxing them
/// to shrink the rare change's would cost an allocation per sample.)
#[allow(clippy::large_enum_variant)]
enum Job {
    Sample(Sample),
    Change(Applied),
    Reading(Reading),
}

/// Streams a run into `run.partial.mcap`; [`Recorder::finish`] completes the file and
/// renames it `run.mcap`. As an [`Observer`] it records every sample it is given and stops
/// the run (returns `false`) when the file cannot be written; the error is kept for
/// [`Recorder::error`].
///
/// The encoding (JSON, the water surface, the transforms) and the writing (MCAP, zstd)
/// are done on a writer thread ([`Worker`]) the samples are queued to, in order, so the
/// file's bytes do not depend on the timing; the simulation waits only when the thread
/// has fallen [`super::worker::BATCHES_QUEUED`] batches behind.
pub struct Recorder {
    worker: Option<Worker<Job, Encoder, RecordError>>,
    partial_path: PathBuf,
    error: Option<RecordError>,
    samples: u64,
}

/// What the writer thread owns: the file and everything a sample is encoded with.
struct Encoder {
    writer: Writer<BufWriter<File>>,
    partial_path: PathBuf,
    final_path: PathBuf,
    mechanism: Mechanism,
    water: Water,
    channels: Channels,
    sequence: [u32; 7],
    chunk_slot: Option<i64>,
    tf_slot: Option<i64>,
    water_slot: Option<i64>,
    last_ns: u64,
    buf: Vec<u8>,
    samples: u64,
    scene_written: bool,
    scenario: Scenario,
}

impl fmt::Debug for Recorder {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Recorder")
            .field("path", &self.partial_path)
            .field("samples", &self.samples)
            .field("worker", &self.worker)
            .finish_non_exhaustive()
    }
}

fn metadata(name: &str, pairs: &[(&str, String)]) -> Metadata {
    Metadata {
        name: name.into(),
        metadata: pairs
            .iter()
            .map(|(k, v)| ((*k).to_string(), v.clone()))
            .collect(),
    }
}

use super::rate_slot as slot;

impl Recorder {
    /// Starts a recording in folder `dir` (as `run.partial.mcap`): the header, schemas,
    /// channels and the metadata records are written at once.
    /// With `sensors` (the measured signals' names of a scenario with `[sensors]`), the
    /// recording has a `/wec/sensors` channel for [`Recorder::record_reading`].
    pub fn create(
        dir: &Path,
        info: &RecordingInfo<'_>,
        sensors: Option<Vec<&'static str>>,
    ) -> Result<Self, RecordError> {
        let partial_path = dir.join(PARTIAL_FILE_NAME);
        let final_path = dir.join(FILE_NAME);
        let err = |e: &dyn fmt::Display| RecordError {
            path: partial_path.clone(),
            message: e.to_string(),
        };
        let file = File::create(&partial_path).map_err(|e| err(&e))?;
        let options = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            .compression_level(1)
            .compression_threads(0)
            .chunk_size(Some(CHUNK_SIZE_CAP))
            .disable_seeking(true)
            .library(format!(
                "wec-twin {} (mcap-rs {})",
                env!("CARGO_PKG_VERSION"),
                mcap::VERSION
            ));
        let mut writer = options
            .create(BufWriter::with_capacity(1 << 16, file))
            .map_err(|e| err(&e))?;
        let mut add =
            |name: &str, value: serde_json::Value, topic: &str| -> Result<u16, RecordError> {
                let data = serde_json::to_vec(&value).map_err(|e| err(&e))?;
                let schema = writer
                    .add_schema(name, "jsonschema", &data)
                    .map_err(|e| err(&e))?;
                writer
                    .add_channel(schema, topic, "json", &BTreeMap::new())
                    .map_err(|e| err(&e))
            };
        let transforms = schema::frame_transforms();
        let scene_update = schema::scene_update();
        let channels = Channels {
            signals: add(SIGNALS_SCHEMA, schema::signals(), SIGNALS_TOPIC)?,
            tf: add(FRAME_TRANSFORMS_SCHEMA, transforms, TF_TOPIC)?,
            scene: add(SCENE_UPDATE_SCHEMA, scene_update.clone(), SCENE_TOPIC)?,
            water: add(SCENE_UPDATE_SCHEMA, scene_update, WATER_TOPIC)?,
            summary: add(SUMMARY_SCHEMA, schema::summary(), SUMMARY_TOPIC)?,
            events: add(CHANGE_SCHEMA, schema::change(), EVENTS_TOPIC)?,
            sensors: match sensors {
                Some(names) => Some((
                    add(SENSORS_SCHEMA, schema::sensors(&names), SENSORS_TOPIC)?,
                    names,
                )),
                None => None,
            },
        };
        let scn = info.scenario;
        let source = scn
            .source
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_default();
        let db = info.database;
        let records = [
            metadata(
                "scenario",
                &[("source", source), ("text", scn.text.clone())],
            ),
            metadata(
                "wec",
                &[
                    ("version", env!("CARGO_PKG_VERSION").to_string()),
                    ("model", info.model.to_string()),
                    ("mechanism", info.mechanism.source.display().to_string()),
                    (
                        "mechanism_sha256",
                        super::identity::sha256_of_file(&info.mechanism.source)
                            .unwrap_or_else(|| "unknown".into()),
                    ),
                ],
            ),
            metadata(
                "hydro_database",
                &[
                    ("source", db.source.clone()),
                    (
                        "files",
                        db.files
                            .iter()
                            .map(|p| p.display().to_string())
                            .collect::<Vec<_>>()
                            .join("\n"),
                    ),
                    (
                        "sha256",
                        db.sha256.clone().unwrap_or_else(|| "unknown".into()),
                    ),
                ],
            ),
            metadata(
                "recording",
                &[
                    (
                        "signals",
                        format!(
                            "{SIGNALS_TOPIC}: every output sample ({} s)",
                            scn.simulation.output_interval_s
                        ),
                    ),
                    (
                        "output_interval_s",
                        format!("{}", scn.simulation.output_interval_s),
                    ),
                    (
                        "tf_rate_hz",
                        format!("{TF_RATE_HZ} (at most; every sample below)"),
                    ),
                    ("scene_rate_hz", format!("{SCENE_RATE_HZ} ({WATER_TOPIC})")),
                    ("chunk_duration_s", format!("{CHUNK_DURATION_S}")),
                    (
                        "time",
                        "simulation time from t = 0 (log and publish time)".into(),
                    ),
                ],
            ),
        ];
        for m in &records {
            writer.write_metadata(m).map_err(|e| err(&e))?;
        }
        writer.flush().map_err(|e| err(&e))?;
        let encoder = Encoder {
            writer,
            partial_path: partial_path.clone(),
            final_path,
            mechanism: info.mechanism.clone(),
            water: Water::new(info.wave, scn.buoy.radius_m),
            channels,
            sequence: [0; 7],
            chunk_slot: None,
            tf_slot: None,
            water_slot: None,
            last_ns: 0,
            buf: Vec::with_capacity(1 << 16),
            samples: 0,
            scene_written: false,
            scenario: scn.clone(),
        };
        let worker = Worker::spawn(
            "wec-recorder",
            encoder,
            |e: &mut Encoder, job: Job| match job {
                Job::Sample(s) => e.record(&s),
                Job::Change(c) => e.record_change(&c),
                Job::Reading(r) => e.record_reading(&r),
            },
        );
        let worker = match worker {
            Ok(w) => w,
            Err(e) => {
                let e = err(&e);
                let _ = std::fs::remove_file(&partial_path);
                return Err(e);
            }
        };
        Ok(Self {
            worker: Some(worker),
            partial_path,
            error: None,
            samples: 0,
        })
    }

    /// The path being written (until [`Recorder::finish`] renames it).
    pub fn partial_path(&self) -> &Path {
        &self.partial_path
    }

    /// The error that stopped the recording, if any.
    pub fn error(&self) -> Option<&RecordError> {
        self.error.as_ref()
    }

    /// Gives the recording up after a write error: removes the partial file, so that
    /// nothing half-written is left (the error says what failed).
    pub fn discard(mut self) {
        if let Some(w) = self.worker.take() {
            let _ = w.finish();
        }
        let _ = std::fs::remove_file(&self.partial_path);
    }

    /// Samples recorded (queued to the writer thread).
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// The writer thread's error, once it has stopped (it is joined).
    fn stopped(&mut self) -> RecordError {
        let e = match self.worker.take().map(Worker::finish) {
            Some(Err(Stopped::Failed(e))) => e,
            Some(Err(Stopped::Panicked(m))) => RecordError {
                path: self.partial_path.clone(),
                message: m,
            },
            Some(Ok(_)) | None => RecordError {
                path: self.partial_path.clone(),
                message: "the writer thread stopped".into(),
            },
        };
        self.error = Some(e.clone());
        e
    }

    /// Records one sample: its signals, and (at their rates) the transforms and the water.
    /// The sample is queued; an error the writer thread met with an earlier one is
    /// returned now.
    pub fn record(&mut self, sample: &Sample) -> Result<(), RecordError> {
        if let Some(e) = &self.error {
            return Err(e.clone());
        }
        if self
            .worker
            .as_mut()
            .is_some_and(|w| w.push(Job::Sample(*sample)))
        {
            self.samples += 1;
            return Ok(());
        }
        Err(self.stopped())
    }

    /// Records a change of the running scenario on `/wec/events` (queued as the samples).
    pub fn record_change(&mut self, change: &Applied) -> Result<(), RecordError> {
        if let Some(e) = &self.error {
            return Err(e.clone());
        }
        if self
            .worker
            .as_mut()
            .is_some_and(|w| w.push(Job::Change(change.clone())))
        {
            return Ok(());
        }
        Err(self.stopped())
    }

    /// Records a reading of the rig's sensors on `/wec/sensors` (queued as the samples).
    pub fn record_reading(&mut self, reading: &Reading) -> Result<(), RecordError> {
        if let Some(e) = &self.error {
            return Err(e.clone());
        }
        if self
            .worker
            .as_mut()
            .is_some_and(|w| w.push(Job::Reading(reading.clone())))
        {
            return Ok(());
        }
        Err(self.stopped())
    }

    /// Waits until every sample queued so far is written (to the file's buffers; chunks
    /// are flushed as they close); the error, if the writer thread stopped.
    pub fn catch_up(&mut self) -> Result<(), RecordError> {
        if let Some(e) = &self.error {
            return Err(e.clone());
        }
        if self.worker.as_mut().is_some_and(Worker::sync) {
            return Ok(());
        }
        Err(self.stopped())
    }

    /// Finishes the file: the summary message (when given), the `run_status` metadata, the
    /// summary section; then renames it `run.mcap`. Returns the final path.
    pub fn finish(
        mut self,
        summary: Option<&serde_json::Value>,
        status: &RunStatus,
    ) -> Result<PathBuf, RecordError> {
        let partial = self.partial_path.clone();
        let finished = match (self.error.take(), self.worker.take().map(Worker::finish)) {
            (Some(e), _) => Err(e),
            (None, Some(Ok(encoder))) => encoder.finish(summary, status),
            (None, Some(Err(Stopped::Failed(e)))) => Err(e),
            (None, Some(Err(Stopped::Panicked(m)))) => Err(RecordError {
                path: partial.clone(),
                message: m,
            }),
            (None, None) => Err(RecordError {
                path: partial.clone(),
                message: "the writer thread stopped".into(),
            }),
        };
        if finished.is_err() {
            // A full disk: no half-written recording is left (the error says so).
            let _ = std::fs::remove_file(partial);
        }
        finished
    }
}

impl Encoder {
    fn err(&self, e: &dyn fmt::Display) -> RecordError {
        RecordError {
            path: self.partial_path.clone(),
            message: e.to_string(),
        }
    }

    fn put(&mut self, which: usize, channel: u16, ns: u64) -> Result<(), RecordError> {
        let header = MessageHeader {
            channel_id: channel,
            sequence: self.sequence[which],
            log_time: ns,
            publish_time: ns,
        };
        self.sequence[which] = self.sequence[which].wrapping_add(1);
        let r = self.writer.write_to_known_channel(&header, &self.buf);
        r.map_err(|e| self.err(&e))
    }

    /// Encodes and writes one sample: its signals, and (at their rates) the transforms
    /// and the water.
    fn record(&mut self, sample: &Sample) -> Result<(), RecordError> {
        let t = sample.time_s;
        let ns = time_ns(t).max(self.last_ns);
        self.last_ns = ns;
        // Close the chunk at each whole CHUNK_DURATION_S, and flush it to the file.
        let chunk = slot(t, 1.0 / CHUNK_DURATION_S);
        if self.chunk_slot.is_some_and(|c| chunk > c) {
            let r = self.writer.flush();
            r.map_err(|e| self.err(&e))?;
        }
        self.chunk_slot = Some(chunk);
        let stamp = Stamp::from_ns(ns);
        if !self.scene_written {
            self.scene_written = true;
            self.buf = super::scene_message(&self.mechanism, &self.scenario, ns)
                .map_err(|e| self.err(&e))?;
            self.put(2, self.channels.scene, ns)?;
        }

        self.buf.clear();
        write_signals(&mut self.buf, sample).map_err(|e| self.err(&e))?;
        self.put(0, self.channels.signals, ns)?;

        let tf = slot(t, TF_RATE_HZ);
        if self.tf_slot.is_none_or(|s| tf > s) {
            self.tf_slot = Some(tf);
            self.buf.clear();
            write_transforms(&mut self.buf, &self.mechanism, sample).map_err(|e| self.err(&e))?;
            self.put(1, self.channels.tf, ns)?;
        }

        let w = slot(t, SCENE_RATE_HZ);
        if self.water_slot.is_none_or(|s| w > s) {
            self.water_slot = Some(w);
            self.buf.clear();
            self.water.write_update(&mut self.buf, t, stamp);
            self.put(3, self.channels.water, ns)?;
        }
        self.samples += 1;
        Ok(())
    }

    /// Writes a change on `/wec/events` at the time of its step.
    fn record_change(&mut self, change: &Applied) -> Result<(), RecordError> {
        if let Some(w) = &change.wave {
            self.water.change(w);
        }
        let ns = time_ns(change.change.at_s).max(self.last_ns);
        self.last_ns = ns;
        self.buf.clear();
        write_change(&mut self.buf, change).map_err(|e| self.err(&e))?;
        self.put(5, self.channels.events, ns)
    }

    /// Writes a sensor reading on `/wec/sensors` at its time.
    fn record_reading(&mut self, reading: &Reading) -> Result<(), RecordError> {
        let Some((channel, names)) = &self.channels.sensors else {
            return Ok(());
        };
        let channel = *channel;
        let ns = time_ns(reading.time_s).max(self.last_ns);
        self.last_ns = ns;
        self.buf.clear();
        write_reading(&mut self.buf, names, reading).map_err(|e| self.err(&e))?;
        self.put(6, channel, ns)
    }

    /// Finishes the file: the summary message (when given), the `run_status` metadata, the
    /// summary section; then renames it `run.mcap`. Returns the final path.
    fn finish(
        mut self,
        summary: Option<&serde_json::Value>,
        status: &RunStatus,
    ) -> Result<PathBuf, RecordError> {
        if let Some(s) = summary {
            self.buf = super::summary_message(s).map_err(|e| self.err(&e))?;
            let ns = self.last_ns;
            self.put(4, self.channels.summary, ns)?;
        }
        let pairs = match status {
            RunStatus::Complete => vec![("complete", "true".to_string())],
            RunStatus::Interrupted { at_s, reason } => vec![
                ("complete", "false".to_string()),
                ("interrupted_at_s", format!("{at_s}")),
                ("reason", reason.clone()),
            ],
            RunStatus::Failed { message } => vec![
                ("complete", "false".to_string()),
                ("failed", message.clone()),
            ],
        };
        let mut pairs = pairs;
        pairs.push(("samples", self.samples.to_string()));
        let r = self.writer.write_metadata(&metadata("run_status", &pairs));
        r.map_err(|e| self.err(&e))?;
        let r = self.writer.finish();
        r.map_err(|e| self.err(&e))?;
        let partial = self.partial_path.clone();
        let final_path = match status {
            RunStatus::Failed { .. } => self.final_path.with_file_name(INCOMPLETE_FILE_NAME),
            _ => self.final_path.clone(),
        };
        let file = self.writer.into_inner();
        let file = file.into_inner().map_err(|e| RecordError {
            path: partial.clone(),
            message: e.error().to_string(),
        })?;
        file.sync_all().map_err(|e| RecordError {
            path: partial.clone(),
            message: e.to_string(),
        })?;
        drop(file);
        std::fs::rename(&partial, &final_path).map_err(|e| RecordError {
            path: final_path.clone(),
            message: e.to_string(),
        })?;
        Ok(final_path)
    }
}

impl Observer for Recorder {
    fn sample(&mut self, sample: &Sample) -> bool {
        self.record(sample).is_ok()
    }
}

/// The `foxglove.FrameTransforms` JSON of a sample's link poses (what `/tf` carries):
/// the bytes serde_json writes for [`scene::FrameTransforms`], written field by field.
pub fn write_transforms(
    out: &mut Vec<u8>,
    mechanism: &Mechanism,
    sample: &Sample,
) -> serde_json::Result<()> {
    let stamp = Stamp::from_ns(time_ns(sample.time_s));
    let frame = sample
        .joints()
        .frame(mechanism, sample.time_s, sample.clutch_direction);
    out.extend_from_slice(b"{\"transforms\":[");
    for (i, l) in frame.links.iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        let p = scene::Pose::of_transform(&l.parent_from_link);
        out.extend_from_slice(b"{\"timestamp\":");
        json::stamp(out, stamp);
        out.extend_from_slice(b",\"parent_frame_id\":");
        json::string(out, &l.parent)?;
        out.extend_from_slice(b",\"child_frame_id\":");
        json::string(out, &l.name)?;
        out.extend_from_slice(b",\"translation\":");
        json::v3(out, p.position);
        out.extend_from_slice(b",\"rotation\":");
        json::quat(out, p.orientation);
        out.push(b'}');
    }
    out.extend_from_slice(b"]}");
    Ok(())
}

/// The `wec.Sensors` JSON of a reading: `time_s` and each measured signal by its name
/// (`names`, the reading's order).
pub fn write_reading(
    out: &mut Vec<u8>,
    names: &[&str],
    reading: &Reading,
) -> serde_json::Result<()> {
    let mut m = serde_json::Map::new();
    m.insert("time_s".into(), serde_json::json!(reading.time_s));
    for (n, v) in names.iter().zip(&reading.values) {
        m.insert((*n).to_string(), serde_json::json!(v));
    }
    serde_json::to_writer(out, &serde_json::Value::Object(m))
}

/// The `wec.Change` JSON of a change as applied (what `/wec/events` carries).
pub fn write_change(out: &mut Vec<u8>, change: &Applied) -> serde_json::Result<()> {
    let ns = time_ns(change.change.at_s);
    let set: serde_json::Map<String, serde_json::Value> = change
        .change
        .set
        .iter()
        .map(|(k, v)| Ok((k.clone(), serde_json::to_value(v)?)))
        .collect::<serde_json::Result<_>>()?;
    let v = serde_json::json!({
        "timestamp": { "sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000 },
        "at_s": change.change.at_s,
        "origin": change.origin.name(),
        "set": set,
    });
    serde_json::to_writer(out, &v)
}

/// The changes of a run as summary.json lists them: `[{ "at_s", "set" }]` in the order
/// they acted (where they came from is left out, so a live session and its replay from a
/// scenario's `[[changes]]` have the same summary).
pub fn changes_json(changes: &[Applied]) -> serde_json::Value {
    changes
        .iter()
        .map(|a| {
            let set: serde_json::Map<String, serde_json::Value> = a
                .change
                .set
                .iter()
                .map(|(k, v)| (k.clone(), serde_json::to_value(v).unwrap_or_default()))
                .collect();
            serde_json::json!({ "at_s": a.change.at_s, "set": set })
        })
        .collect()
}

/// Writes a sample as the `/wec/signals` JSON object: the columns of timeseries.csv in
/// order, floats in their shortest round-trip form (`null` for a NaN or an infinity),
/// flags as integers: the bytes of a serde_json map of them, written value by value.
pub fn write_signals(out: &mut Vec<u8>, sample: &Sample) -> serde_json::Result<()> {
    let values = sample.values();
    out.reserve(32 * values.len());
    out.push(b'{');
    for (k, (sig, v)) in SIGNALS.iter().zip(values.iter()).enumerate() {
        if k > 0 {
            out.push(b',');
        }
        // The names are Rust identifiers: nothing to escape.
        out.push(b'"');
        out.extend_from_slice(sig.name.as_bytes());
        out.extend_from_slice(b"\":");
        if sig.kind == SignalKind::Discrete && v.fract() == 0.0 && v.abs() < 1e15 {
            json::i64(out, *v as i64);
        } else {
            json::f64(out, *v);
        }
    }
    out.push(b'}');
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use serde::ser::{SerializeMap, Serializer};

    use super::*;

    /// The signals as serde_json writes a map of them (what the recordings held before
    /// the hand-written encoder).
    fn serde_signals(sample: &Sample) -> Vec<u8> {
        let mut out = Vec::new();
        let values = sample.values();
        let mut ser = serde_json::Serializer::new(&mut out);
        let mut map = ser.serialize_map(Some(values.len())).unwrap();
        for (sig, v) in SIGNALS.iter().zip(values.iter()) {
            if sig.kind == SignalKind::Discrete && v.fract() == 0.0 && v.abs() < 1e15 {
                map.serialize_entry(sig.name, &(*v as i64)).unwrap();
            } else {
                map.serialize_entry(sig.name, v).unwrap();
            }
        }
        map.end().unwrap();
        out
    }

    #[test]
    fn the_signals_are_serde_jsons_bytes() {
        let mut values = [0.0; twin::signals::SIGNAL_COUNT];
        let mut x = 0x9e37_79b9_7f4a_7c15_u64;
        for round in 0..200 {
            for v in values.iter_mut() {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                *v = match round % 4 {
                    0 => f64::from_bits(x),
                    1 => (x % 2001) as f64 / 1000.0 - 1.0,
                    2 => [0.0, -0.0, 1.0, -1.0, f64::NAN, f64::INFINITY, 1e300, 5e-324]
                        [(x % 8) as usize],
                    _ => (x as f64) * 1e-12,
                };
            }
            let s = Sample::from_values(&values);
            let mut ours = Vec::new();
            write_signals(&mut ours, &s).unwrap();
            assert_eq!(
                String::from_utf8(ours).unwrap(),
                String::from_utf8(serde_signals(&s)).unwrap()
            );
        }
    }

    #[test]
    fn the_transforms_are_serde_jsons_bytes() {
        let scn = twin::scenario::Scenario::load(
            &std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("../assets/scenarios/thesis/ch3-case2.toml"),
            &[],
        )
        .unwrap();
        let mech = crate::record::mechanism_for(&scn).unwrap();
        for k in 0..50 {
            let t = 0.37 * f64::from(k);
            let s = Sample {
                time_s: t,
                buoy_position_m: 0.1 * t.sin(),
                frame_tilt_rad: 0.01 * f64::from(k % 7),
                pinion_up_angle_rad: 3.0 * t,
                pinion_down_angle_rad: -3.0 * t,
                drive_gear_up_angle_rad: 1.1 * t,
                drive_gear_down_angle_rad: -1.1 * t,
                output_angle_rad: 40.0 * t,
                hfw_pinion_angle_rad: 0.5 * t,
                hfw_chamber_angle_rad: 0.25 * t,
                clutch_direction: (k % 3) as i8 - 1,
                ..Sample::default()
            };
            let stamp = Stamp::from_ns(time_ns(t));
            let frame = s.joints().frame(&mech, t, s.clutch_direction);
            let reference = scene::FrameTransforms {
                transforms: frame
                    .links
                    .iter()
                    .map(|l| {
                        let p = scene::Pose::of_transform(&l.parent_from_link);
                        scene::FrameTransform {
                            timestamp: stamp,
                            parent_frame_id: &l.parent,
                            child_frame_id: &l.name,
                            translation: p.position,
                            rotation: p.orientation,
                        }
                    })
                    .collect(),
            };
            let mut ours = Vec::new();
            write_transforms(&mut ours, &mech, &s).unwrap();
            assert_eq!(
                String::from_utf8(ours).unwrap(),
                serde_json::to_string(&reference).unwrap()
            );
        }
    }
}
