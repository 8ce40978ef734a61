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
    Recording, RecordingEnd, TopicStats,
};
pub use session::{mechanism_for, remove_stale, RunObserver};
pub use writer::{
    write_signals, write_transforms, RecordError, Recorder, RecordingInfo, RunStatus,
};

/// The JSON Schema text of a schema the recordings use, by name (empty for another).
pub fn schema_text(name: &str) -> String {
    let v = match name {
        SIGNALS_SCHEMA => schema::signals(),
        FRAME_TRANSFORMS_SCHEMA => schema::frame_transforms(),
        SCENE_UPDATE_SCHEMA => schema::scene_update(),
        SUMMARY_SCHEMA => schema::summary(),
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
