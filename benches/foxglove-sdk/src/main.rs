//! Re-writes a `wec run` recording (run.mcap) two ways and compares them: our JSON channels
//! (serde_json + the `mcap` crate, as headless/src/record/writer.rs does) and the Foxglove
//! SDK's typed protobuf messages. Same chunking both ways: zstd level 1, a chunk closed at
//! each whole simulated second (or at 4 MiB uncompressed).
//!
//! Usage: `foxglove-sdk-bench RUN.mcap [RUN.mcap ...]`

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::Cursor;
use std::time::Instant;

use anyhow::{anyhow, bail, Context as _, Result};
use foxglove::schemas::{FrameTransforms, SceneUpdate};
use foxglove::{
    ChannelBuilder, Context, McapCompression, McapWriteOptions, McapWriter, PartialMetadata, Schema,
};
use mcap::records::MessageHeader;
use serde_json::Value;

/// As headless/src/record/writer.rs.
const CHUNK_SIZE_CAP: u64 = 4 << 20;
const TOPICS: [&str; 5] = [
    "/wec/signals",
    "/tf",
    "/scene",
    "/scene/water",
    "/wec/summary",
];
const REPEATS: usize = 5;

/// The signals as protobuf: one packed repeated double in the recording's column order
/// (the names would go in the schema's description; a message with one named field per
/// signal needs a struct written out per signal set).
#[derive(foxglove::Encode)]
struct SignalsPacked {
    values: Vec<f64>,
}

/// One recorded message, decoded.
struct Msg {
    topic: usize,
    ns: u64,
    /// The JSON as recorded.
    raw: Vec<u8>,
    json: Value,
}

/// A message as the SDK would log it.
enum Typed {
    Signals(SignalsPacked),
    Tf(FrameTransforms),
    Scene(SceneUpdate),
    Json(Vec<u8>),
}

struct Recording {
    msgs: Vec<Msg>,
    schemas: BTreeMap<usize, (String, Vec<u8>)>,
    duration_s: f64,
}

fn read(path: &str) -> Result<Recording> {
    let bytes = std::fs::read(path).with_context(|| format!("{path}: cannot read"))?;
    let mut msgs = Vec::new();
    let mut schemas = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).with_context(|| format!("{path}: not MCAP"))? {
        let m = m.with_context(|| format!("{path}: bad record"))?;
        let Some(topic) = TOPICS.iter().position(|t| *t == m.channel.topic) else {
            bail!("{path}: unexpected topic {}", m.channel.topic);
        };
        if let Some(s) = &m.channel.schema {
            schemas
                .entry(topic)
                .or_insert_with(|| (s.name.clone(), s.data.to_vec()));
        }
        let json: Value = serde_json::from_slice(&m.data)
            .with_context(|| format!("{path}: {} message is not JSON", m.channel.topic))?;
        msgs.push(Msg {
            topic,
            ns: m.log_time,
            raw: m.data.to_vec(),
            json,
        });
    }
    let duration_s = msgs.iter().map(|m| m.ns).max().unwrap_or(0) as f64 * 1e-9;
    Ok(Recording {
        msgs,
        schemas,
        duration_s,
    })
}

/// Our line `type` is the enum's number; the SDK's serde form wants its name.
fn line_types_as_names(v: &mut Value) {
    match v {
        Value::Object(map) => {
            if map.contains_key("thickness") {
                if let Some(t) = map.get("type").and_then(Value::as_u64) {
                    let name = ["LINE_STRIP", "LINE_LOOP", "LINE_LIST"]
                        .get(t as usize)
                        .copied()
                        .unwrap_or("LINE_STRIP");
                    map.insert("type".into(), Value::String(name.into()));
                }
            }
            map.values_mut().for_each(line_types_as_names);
        }
        Value::Array(a) => a.iter_mut().for_each(line_types_as_names),
        _ => {}
    }
}

fn typed(m: &Msg) -> Result<Typed> {
    Ok(match m.topic {
        0 => {
            let obj = m
                .json
                .as_object()
                .ok_or_else(|| anyhow!("signals not an object"))?;
            Typed::Signals(SignalsPacked {
                values: obj
                    .values()
                    .map(|v| v.as_f64().unwrap_or(f64::NAN))
                    .collect(),
            })
        }
        1 => Typed::Tf(serde_json::from_value(m.json.clone()).context("/tf as FrameTransforms")?),
        2 | 3 => {
            let mut v = m.json.clone();
            line_types_as_names(&mut v);
            Typed::Scene(serde_json::from_value(v).context("scene as SceneUpdate")?)
        }
        _ => Typed::Json(m.raw.clone()),
    })
}

fn options() -> McapWriteOptions {
    McapWriteOptions::new()
        .compression(Some(McapCompression::Zstd))
        .compression_level(1)
        .compression_threads(0)
        .chunk_size(Some(CHUNK_SIZE_CAP))
}

/// Our way: serde_json encoding of the values + the mcap writer. Returns the file size.
/// With `typed`, /tf and the scene are serialised from the SDK's structs instead of the
/// decoded JSON values (closer to our writer, which serialises structs).
fn write_ours(rec: &Recording, typed: Option<&[Typed]>, only: Option<usize>) -> Result<Vec<u8>> {
    let mut w = options()
        .disable_seeking(true)
        .create(Cursor::new(Vec::new()))?;
    let mut ids = BTreeMap::new();
    for (t, (name, data)) in &rec.schemas {
        if only.is_some_and(|o| o != *t) {
            continue;
        }
        let s = w.add_schema(name, "jsonschema", data)?;
        ids.insert(*t, w.add_channel(s, TOPICS[*t], "json", &BTreeMap::new())?);
    }
    let mut seq = [0u32; 5];
    let mut buf = Vec::with_capacity(1 << 14);
    let mut second = None;
    for (i, m) in rec.msgs.iter().enumerate() {
        if only.is_some_and(|o| o != m.topic) {
            continue;
        }
        let s = m.ns / 1_000_000_000;
        if second.is_some_and(|c| s > c) {
            w.flush()?;
        }
        second = Some(s);
        buf.clear();
        match typed.map(|t| &t[i]) {
            Some(Typed::Tf(v)) => serde_json::to_writer(&mut buf, v)?,
            Some(Typed::Scene(v)) => serde_json::to_writer(&mut buf, v)?,
            _ => serde_json::to_writer(&mut buf, &m.json)?,
        }
        let header = MessageHeader {
            channel_id: ids[&m.topic],
            sequence: seq[m.topic],
            log_time: m.ns,
            publish_time: m.ns,
        };
        seq[m.topic] += 1;
        w.write_to_known_channel(&header, &buf)?;
    }
    w.finish()?;
    Ok(w.into_inner().into_inner())
}

/// The SDK's way: typed messages logged on typed channels into its MCAP sink.
fn write_sdk(rec: &Recording, typed: &[Typed], only: Option<usize>) -> Result<Vec<u8>> {
    let ctx = Context::new();
    let handle = McapWriter::with_options(options())
        .context(&ctx)
        .create(Cursor::new(Vec::new()))?;
    let signals = ChannelBuilder::new(TOPICS[0])
        .context(&ctx)
        .build::<SignalsPacked>();
    let tf = ChannelBuilder::new(TOPICS[1])
        .context(&ctx)
        .build::<FrameTransforms>();
    let scene = ChannelBuilder::new(TOPICS[2])
        .context(&ctx)
        .build::<SceneUpdate>();
    let water = ChannelBuilder::new(TOPICS[3])
        .context(&ctx)
        .build::<SceneUpdate>();
    let (sname, sdata) = rec
        .schemas
        .get(&4)
        .cloned()
        .unwrap_or_else(|| ("wec.Summary".into(), b"{}".to_vec()));
    let summary = ChannelBuilder::new(TOPICS[4])
        .context(&ctx)
        .message_encoding("json")
        .schema(Schema::new(sname, "jsonschema", Cow::Owned(sdata)))
        .build_raw()?;
    let mut second = None;
    for (m, t) in rec.msgs.iter().zip(typed) {
        if only.is_some_and(|o| o != m.topic) {
            continue;
        }
        let s = m.ns / 1_000_000_000;
        if second.is_some_and(|c| s > c) {
            handle.flush()?;
        }
        second = Some(s);
        match t {
            Typed::Signals(v) => signals.log_with_time(v, m.ns),
            Typed::Tf(v) => tf.log_with_time(v, m.ns),
            Typed::Scene(v) if m.topic == 2 => scene.log_with_time(v, m.ns),
            Typed::Scene(v) => water.log_with_time(v, m.ns),
            Typed::Json(v) => summary.log_with_meta(
                v,
                PartialMetadata {
                    log_time: Some(m.ns),
                },
            ),
        }
    }
    Ok(handle.close()?.into_inner())
}

/// Best of REPEATS wall times of `f` (s), and its last result.
fn best<F: FnMut() -> Result<Vec<u8>>>(mut f: F) -> Result<(f64, u64)> {
    let mut best = f64::INFINITY;
    let mut out = 0;
    for _ in 0..REPEATS {
        let t = Instant::now();
        out = f()?.len() as u64;
        best = best.min(t.elapsed().as_secs_f64());
    }
    Ok((best, out))
}

fn main() -> Result<()> {
    let paths: Vec<String> = std::env::args().skip(1).collect();
    if paths.is_empty() {
        bail!("usage: foxglove-sdk-bench RUN.mcap [RUN.mcap ...]");
    }
    for path in &paths {
        let rec = read(path)?;
        let file_bytes = std::fs::metadata(path)?.len();
        // Our re-encoding must give the recorded bytes back, or the comparison is off.
        let same = rec
            .msgs
            .iter()
            .filter(|m| serde_json::to_vec(&m.json).is_ok_and(|b| b == m.raw))
            .count();
        let typed: Vec<Typed> = rec.msgs.iter().map(typed).collect::<Result<_>>()?;
        let d = rec.duration_s;
        println!(
            "\n{path}: {:.1} simulated s, {} messages ({same} re-encoded byte-identical), file {file_bytes} B",
            d,
            rec.msgs.len()
        );
        println!("(ms: best of {REPEATS}, encode + write to memory; ours* = /tf and scene JSON from structs)");
        println!(
            "{:<14} {:>6} {:>10} {:>10} {:>8} {:>9} {:>11} {:>8}",
            "topic", "msgs", "ours B/s", "SDK B/s", "SDK/ours", "ours ms", "ours* ms", "SDK ms"
        );
        let rows: Vec<Option<usize>> = (0..TOPICS.len()).map(Some).chain([None]).collect();
        for only in rows {
            let n = rec
                .msgs
                .iter()
                .filter(|m| only.is_none_or(|o| o == m.topic))
                .count();
            let (t_ours, ours) = best(|| write_ours(&rec, None, only))?;
            let (t_structs, _) = best(|| write_ours(&rec, Some(&typed), only))?;
            let (t_sdk, sdk) = best(|| write_sdk(&rec, &typed, only))?;
            println!(
                "{:<14} {:>6} {:>10.0} {:>10.0} {:>8.3} {:>9.1} {:>11.1} {:>8.1}",
                only.map_or("total", |o| TOPICS[o]),
                n,
                ours as f64 / d,
                sdk as f64 / d,
                sdk as f64 / ours as f64,
                t_ours * 1e3,
                t_structs * 1e3,
                t_sdk * 1e3
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn msg(topic: usize, ns: u64, json: Value) -> Msg {
        let raw = serde_json::to_vec(&json).unwrap_or_default();
        Msg {
            topic,
            ns,
            raw,
            json,
        }
    }

    /// Three seconds of a signal, a transform and a scene with a line, as the recorder
    /// writes them.
    fn recording() -> Recording {
        let stamp =
            |ns: u64| serde_json::json!({ "sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000 });
        let mut msgs = Vec::new();
        for i in 0..30u64 {
            let ns = i * 100_000_000;
            msgs.push(msg(
                0,
                ns,
                serde_json::json!({ "time_s": ns as f64 * 1e-9, "clutch": 1 }),
            ));
            msgs.push(msg(
                1,
                ns,
                serde_json::json!({ "transforms": [{
                "timestamp": stamp(ns), "parent_frame_id": "world", "child_frame_id": "buoy",
                "translation": { "x": 0.0, "y": 0.0, "z": 0.1 * i as f64 },
                "rotation": { "x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0 } }] }),
            ));
        }
        let pose = serde_json::json!({ "position": { "x": 0.0, "y": 0.0, "z": 0.0 },
            "orientation": { "x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0 } });
        let color = serde_json::json!({ "r": 1.0, "g": 0.0, "b": 0.0, "a": 1.0 });
        msgs.push(msg(
            3,
            2_900_000_000,
            serde_json::json!({ "deletions": [], "entities": [{
            "timestamp": stamp(0), "frame_id": "world", "id": "water",
            "lifetime": { "sec": 0, "nsec": 0 }, "frame_locked": true, "metadata": [],
            "arrows": [], "cubes": [], "spheres": [], "cylinders": [], "triangles": [],
            "texts": [], "models": [],
            "lines": [{ "type": 2, "pose": pose, "thickness": 0.01, "scale_invariant": false,
                "points": [], "color": color, "colors": [], "indices": [] }] }] }),
        ));
        let schemas = (0..4)
            .map(|t| (t, (format!("s{t}"), b"{}".to_vec())))
            .collect();
        Recording {
            msgs,
            schemas,
            duration_s: 2.9,
        }
    }

    fn topic_counts(bytes: &[u8]) -> BTreeMap<String, usize> {
        let mut counts = BTreeMap::new();
        for m in mcap::MessageStream::new(bytes)
            .into_iter()
            .flatten()
            .flatten()
        {
            *counts.entry(m.channel.topic.clone()).or_insert(0) += 1;
        }
        counts
    }

    #[test]
    fn both_writers_keep_every_message_and_the_sdk_decodes_the_values() {
        let rec = recording();
        let typed: Vec<Typed> = rec.msgs.iter().map(typed).collect::<Result<_>>().unwrap();
        let Typed::Scene(scene) = &typed[60] else {
            panic!("the water is not a SceneUpdate");
        };
        assert_eq!(scene.entities[0].lines[0].r#type, 2, "LINE_LIST kept");
        let Typed::Tf(tf) = &typed[3] else {
            panic!("/tf is not FrameTransforms");
        };
        let z = tf.transforms[0].translation.as_ref().map(|t| t.z);
        assert_eq!(z, Some(0.1));
        for bytes in [
            write_ours(&rec, None, None).unwrap(),
            write_ours(&rec, Some(&typed), None).unwrap(),
            write_sdk(&rec, &typed, None).unwrap(),
        ] {
            let counts = topic_counts(&bytes);
            assert_eq!(counts.get("/wec/signals"), Some(&30));
            assert_eq!(counts.get("/tf"), Some(&30));
            assert_eq!(counts.get("/scene/water"), Some(&1));
        }
        let tf_only = topic_counts(&write_sdk(&rec, &typed, Some(1)).unwrap());
        assert_eq!(tf_only.len(), 1, "only /tf written: {tf_only:?}");
        // Our re-encoding gives the recorded bytes back.
        let ours = write_ours(&rec, None, Some(1)).unwrap();
        let first = mcap::MessageStream::new(&ours)
            .unwrap()
            .next()
            .unwrap()
            .unwrap();
        assert_eq!(first.data.as_ref(), rec.msgs[1].raw.as_slice());
    }
}
