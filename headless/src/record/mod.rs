//! MCAP recordings of runs: one self-describing file per run that Foxglove opens with
//! nothing custom, and that the renderer and `wec compare` read back.
//!
//! A recording holds, with simulation time as log and publish time (no wall clock, so the
//! same run gives a bit-identical file):
//!
//! | topic | schema (encoding) | rate |
//! | --- | --- | --- |
//! | `/wec/signals` | `wec.Signals` (jsonschema) | every output sample |
//! | `/tf` | `foxglove.FrameTransforms` (jsonschema) | every sample, at most [`TF_RATE_HZ`] |
//! | `/scene` | `foxglove.SceneUpdate` (jsonschema) | once at the start: the mechanism, frame-locked to its links |
//! | `/scene/water` | `foxglove.SceneUpdate` (jsonschema) | [`SCENE_RATE_HZ`]: the water surface around the buoy |
//! | `/wec/summary` | `wec.Summary` (jsonschema) | once, at the end of the run |
//! | `/wec/events` | `wec.Change` (jsonschema) | each change of the running scenario (`[[changes]]`, a live parameter) at its step |
//! | `/wec/sensors` | `wec.Sensors` (jsonschema) | only with `[sensors]`: each reading of the rig's sensors, the measured signals (noisy) by their signal names, beside the true `/wec/signals` |
//!
//! `/scene` carries the URDF's meshes, the ones the video draws, as triangle lists on
//! their links. `wec compare` writes `compare.mcap` (`compare.rs`): both runs' signals and
//! scenes under `/<label>/…` and one `/tf` with every frame under `<label>/…`.
//!
//! and the metadata records `scenario` (the scenario text as run), `wec` (version, model),
//! `hydro_database` (source and SHA-256 of its files), `recording` (rates) and, at the
//! end, `run_status` (complete or interrupted).
//!
//! Messages are JSON. Chunks are zstd-compressed and closed every [`CHUNK_DURATION_S`] of
//! simulated time and flushed to the file as they close, so a killed process leaves a
//! file that readers read up to its last complete chunk. The file is written as
//! `run.partial.mcap` and renamed to `run.mcap` once finished.
//!
//! The recorder encodes and writes on its own thread (`worker.rs`), the samples queued to
//! it in order, so the simulation does not wait for the file and the bytes do not depend
//! on the timing; see docs/recording.md for what a recording costs.

mod compare;
mod identity;
mod json;
mod reader;
mod scene;
mod schema;
mod session;
mod worker;
mod writer;

pub use compare::{write_compare, ComparedRun, SIDE_BY_SIDE_M};
pub use identity::{database_files, sha256_of_files, DatabaseIdentity};
pub use reader::{
    inspect, inspect_bytes, parse_signals, read_run, read_run_bytes, Inspection, ReadError,
    Recording, RecordingEnd, SensorReading, TopicStats,
};
pub use session::{mechanism_for, remove_stale, RunObserver};
pub use writer::{
    changes_json, write_change, write_reading, write_signals, write_transforms, RecordError,
    Recorder, RecordingInfo, RunStatus,
};

/// The `/scene` message of a recording (the mechanism, frame-locked to its links) at
/// simulation time `ns`.
pub fn scene_message(
    mech: &twin::mechanism::Mechanism,
    scn: &twin::scenario::Scenario,
    ns: u64,
) -> serde_json::Result<Vec<u8>> {
    serde_json::to_vec(&scene::mechanism(mech, scn, scene::Stamp::from_ns(ns)))
}

/// The `/scene/water` messages of a recording: the water surface around the buoy.
#[derive(Debug)]
pub struct WaterMessages(scene::Water);

impl WaterMessages {
    /// For a wave field and a buoy of `radius_m`.
    pub fn new(wave: &twin::waves::WaveField, radius_m: f64) -> Self {
        Self(scene::Water::new(wave, radius_m))
    }

    /// Follows a change of the wave during the run.
    pub fn change(&mut self, change: &twin::waves::WaveChange) {
        self.0.change(change);
    }

    /// The message at simulation time `t_s`, into `out`.
    pub fn write(&mut self, out: &mut Vec<u8>, t_s: f64) {
        self.0
            .write_update(out, t_s, scene::Stamp::from_ns(time_ns(t_s)));
    }
}

/// The `/wec/summary` message of summary.json's document: without `wall_time_s`, which
/// would make identical runs differ.
pub fn summary_message(summary: &serde_json::Value) -> serde_json::Result<Vec<u8>> {
    let mut s = summary.clone();
    if let Some(obj) = s.as_object_mut() {
        obj.remove("wall_time_s");
    }
    serde_json::to_vec(&s)
}

/// The slot of `t_s` on a grid of `rate_hz` (a tolerance keeps grid times in their slot):
/// a message at that rate is due when the slot moves on.
pub fn rate_slot(t_s: f64, rate_hz: f64) -> i64 {
    (t_s * rate_hz + 1e-6).floor() as i64
}

/// The JSON Schema text of a schema the recordings use, by name (empty for another).
pub fn schema_text(name: &str) -> String {
    let v = match name {
        SIGNALS_SCHEMA => schema::signals(),
        FRAME_TRANSFORMS_SCHEMA => schema::frame_transforms(),
        SCENE_UPDATE_SCHEMA => schema::scene_update(),
        SUMMARY_SCHEMA => schema::summary(),
        CHANGE_SCHEMA => schema::change(),
        SENSORS_SCHEMA => schema::sensors(&[]),
        _ => return String::new(),
    };
    v.to_string()
}

/// Topic of the time-series signals, one message per output sample.
pub const SIGNALS_TOPIC: &str = "/wec/signals";
/// Topic of the link transforms.
pub const TF_TOPIC: &str = "/tf";
/// Topic of the mechanism's scene entities.
pub const SCENE_TOPIC: &str = "/scene";
/// Topic of the water surface.
pub const WATER_TOPIC: &str = "/scene/water";
/// Topic of the final summary.
pub const SUMMARY_TOPIC: &str = "/wec/summary";
/// Topic of the changes of the running scenario.
pub const EVENTS_TOPIC: &str = "/wec/events";
/// Schema of a change.
pub const CHANGE_SCHEMA: &str = "wec.Change";
/// Topic of the rig's sensor readings (a scenario with `[sensors]`).
pub const SENSORS_TOPIC: &str = "/wec/sensors";
/// Schema of a sensor reading.
pub const SENSORS_SCHEMA: &str = "wec.Sensors";

/// Schema name of the signals.
pub const SIGNALS_SCHEMA: &str = "wec.Signals";
/// Schema name of the summary.
pub const SUMMARY_SCHEMA: &str = "wec.Summary";
/// Foxglove's well-known transforms schema.
pub const FRAME_TRANSFORMS_SCHEMA: &str = "foxglove.FrameTransforms";
/// Foxglove's well-known scene schema.
pub const SCENE_UPDATE_SCHEMA: &str = "foxglove.SceneUpdate";

/// Highest rate of `/tf` (Hz); transforms go with every sample up to this rate.
pub const TF_RATE_HZ: f64 = 100.0;
/// Rate of `/scene/water` (Hz).
pub const SCENE_RATE_HZ: f64 = 25.0;
/// Simulated time a chunk covers at most (s).
pub const CHUNK_DURATION_S: f64 = 1.0;

/// The file name of a finished recording in a run's folder.
pub const FILE_NAME: &str = "run.mcap";
/// The file name while it is being written (and what a killed run leaves).
pub const PARTIAL_FILE_NAME: &str = "run.partial.mcap";
/// The file name of the recording of a run that failed (blew up, or its audit did not
/// close): finished and readable, with `run_status.complete` false, under a name that
/// cannot pass for a complete run's.
pub const INCOMPLETE_FILE_NAME: &str = "run.incomplete.mcap";

/// Simulation time (s) as MCAP nanoseconds (times before 0 are clamped to 0).
pub fn time_ns(t_s: f64) -> u64 {
    if t_s.is_nan() || t_s <= 0.0 {
        0
    } else {
        (t_s * 1e9).round() as u64
    }
}
