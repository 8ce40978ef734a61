//! Reading recordings back: what a file holds ([`inspect`]) and a run's samples, metadata
//! and summary ([`read_run`]), for `wec inspect`, the renderer and `wec compare`.
//!
//! Both read the file from start to end record by record, so a file that a killed run
//! left (no summary section, a last chunk cut short) yields everything up to its last
//! complete chunk and says where it ends ([`RecordingEnd::Truncated`]).

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use mcap::read::LinearReader;
use mcap::records::Record;
use mcap::McapError;
use twin::run::{Sample, SAMPLE_COLUMNS};
use twin::signals::SIGNAL_COUNT;

use super::{SENSORS_TOPIC, SIGNALS_SCHEMA, SIGNALS_TOPIC, SUMMARY_TOPIC};

/// Why a file cannot be read as a recording.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReadError {
    /// The file.
    pub path: PathBuf,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.message)
    }
}

impl std::error::Error for ReadError {}

/// How the file ends.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RecordingEnd {
    /// The file is complete: data, summary section, footer and closing magic.
    Finished,
    /// The file stops (or is damaged) before its end; everything before was read.
    Truncated {
        /// What the reader found, e.g. "MCAP file ended in the middle of a record".
        reason: String,
    },
}

/// Messages of one channel.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicStats {
    /// Topic.
    pub topic: String,
    /// Schema name (empty without a schema).
    pub schema_name: String,
    /// Schema encoding, e.g. `jsonschema`.
    pub schema_encoding: String,
    /// Message encoding, e.g. `json`.
    pub message_encoding: String,
    /// Messages read.
    pub messages: u64,
    /// Log time of the first message (ns).
    pub first_ns: Option<u64>,
    /// Log time of the last message (ns).
    pub last_ns: Option<u64>,
}

/// What a recording holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Inspection {
    /// The file.
    pub path: PathBuf,
    /// Its size (bytes).
    pub bytes: u64,
    /// The header's library string.
    pub library: String,
    /// The header's profile.
    pub profile: String,
    /// Channels in the order they were defined.
    pub topics: Vec<TopicStats>,
    /// Metadata records (name, key → value) in file order.
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    /// Complete chunks read.
    pub chunks: u64,
    /// Compression formats of the chunks.
    pub compression: Vec<String>,
    /// Whether the file is complete.
    pub end: RecordingEnd,
}

impl Inspection {
    /// Earliest and latest message log time (ns).
    pub fn time_range_ns(&self) -> Option<(u64, u64)> {
        let first = self.topics.iter().filter_map(|t| t.first_ns).min()?;
        let last = self.topics.iter().filter_map(|t| t.last_ns).max()?;
        Some((first, last))
    }
}

/// A run read back from its recording.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// The samples of `/wec/signals`, exactly as the run made them.
    pub samples: Vec<Sample>,
    /// Metadata records by name (`scenario`, `wec`, `hydro_database`, `recording`,
    /// `run_status`).
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// The `/wec/summary` document (absent when the run was killed).
    pub summary: Option<serde_json::Value>,
    /// The readings of `/wec/sensors` (a run of a scenario with `[sensors]`), in order.
    pub sensors: Vec<SensorReading>,
    /// Whether the file is complete.
    pub end: RecordingEnd,
}

/// One `/wec/sensors` message: its time and the measured signals by name.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorReading {
    /// Time of the reading, s.
    pub time_s: f64,
    /// The measured signals and their values, in the message's order.
    pub values: Vec<(String, f64)>,
}

impl SensorReading {
    /// The value of `signal`, if it was measured.
    pub fn get(&self, signal: &str) -> Option<f64> {
        self.values
            .iter()
            .find(|(n, _)| n == signal)
            .map(|(_, v)| *v)
    }
}

/// Decodes one `/wec/sensors` message: a flat JSON object of numbers with `time_s`,
/// read with the correctly rounded parser of [`parse_signals`] (the same `f64` the
/// run wrote).
fn parse_reading(data: &[u8]) -> Result<SensorReading, String> {
    let text = std::str::from_utf8(data).map_err(|e| format!("not UTF-8: {e}"))?;
    let mut p = Parser { s: text, i: 0 };
    let mut time_s = None;
    let mut values = Vec::new();
    p.expect('{')?;
    if !p.eat('}') {
        loop {
            let key = p.string()?;
            p.expect(':')?;
            let value = p.number()?;
            if key == "time_s" {
                time_s = Some(value);
            } else {
                values.push((key.to_string(), value));
            }
            if p.eat(',') {
                continue;
            }
            p.expect('}')?;
            break;
        }
    }
    Ok(SensorReading {
        time_s: time_s.ok_or("no time_s")?,
        values,
    })
}

impl Recording {
    /// The scenario text the run was made from.
    pub fn scenario_text(&self) -> Option<&str> {
        self.metadata
            .get("scenario")
            .and_then(|m| m.get("text"))
            .map(String::as_str)
    }

    /// The model that ran (`lumped`, `multibody`).
    pub fn model(&self) -> Option<&str> {
        self.metadata
            .get("wec")
            .and_then(|m| m.get("model"))
            .map(String::as_str)
    }

    /// Whether the run finished (its summary says `complete: true`).
    pub fn complete(&self) -> bool {
        self.summary
            .as_ref()
            .and_then(|s| s.get("complete"))
            .and_then(serde_json::Value::as_bool)
            .unwrap_or(false)
    }
}

/// Receives each message: topic, log time (ns), data; an error stops the scan.
type OnMessage<'f> = dyn FnMut(&str, u64, &[u8]) -> Result<(), String> + 'f;

/// Why a scan stops early.
enum Stop {
    /// The file's records are damaged: what was read before stands.
    Damaged(String),
    /// A message does not decode: an error.
    Decode(ReadError),
}

#[derive(Debug, Clone)]
struct ChannelInfo {
    topic: String,
    stats: usize,
}

/// Visits the messages of a file in file order.
struct Scan<'a> {
    path: &'a Path,
    inspection: Inspection,
    schemas: BTreeMap<u16, (String, String)>,
    channels: BTreeMap<u16, ChannelInfo>,
}

impl<'a> Scan<'a> {
    fn new(path: &'a Path, bytes: u64) -> Self {
        Self {
            path,
            inspection: Inspection {
                path: path.to_path_buf(),
                bytes,
                library: String::new(),
                profile: String::new(),
                topics: Vec::new(),
                metadata: Vec::new(),
                chunks: 0,
                compression: Vec::new(),
                end: RecordingEnd::Finished,
            },
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
        }
    }

    fn error(&self, message: String) -> ReadError {
        ReadError {
            path: self.path.to_path_buf(),
            message,
        }
    }

    /// Handles one record outside or inside a chunk; messages go to `on_message`.
    fn record(&mut self, record: Record<'_>, on_message: &mut OnMessage<'_>) -> Result<(), Stop> {
        match record {
            Record::Header(h) => {
                self.inspection.library = h.library;
                self.inspection.profile = h.profile;
            }
            Record::Schema { header, .. } => {
                self.schemas
                    .insert(header.id, (header.name, header.encoding));
            }
            Record::Channel(c) if !self.channels.contains_key(&c.id) => {
                let (name, encoding) = self.schemas.get(&c.schema_id).cloned().unwrap_or_default();
                self.inspection.topics.push(TopicStats {
                    topic: c.topic.clone(),
                    schema_name: name,
                    schema_encoding: encoding,
                    message_encoding: c.message_encoding.clone(),
                    messages: 0,
                    first_ns: None,
                    last_ns: None,
                });
                let stats = self.inspection.topics.len() - 1;
                self.channels.insert(
                    c.id,
                    ChannelInfo {
                        topic: c.topic,
                        stats,
                    },
                );
            }
            Record::Message { header, data } => {
                let Some(ch) = self.channels.get(&header.channel_id) else {
                    return Err(Stop::Damaged(format!(
                        "message {} names channel {}, which the file has not defined",
                        header.sequence, header.channel_id
                    )));
                };
                let topic = ch.topic.clone();
                let t = &mut self.inspection.topics[ch.stats];
                t.messages += 1;
                t.first_ns = Some(
                    t.first_ns
                        .map_or(header.log_time, |f| f.min(header.log_time)),
                );
                t.last_ns = Some(
                    t.last_ns
                        .map_or(header.log_time, |l| l.max(header.log_time)),
                );
                on_message(&topic, header.log_time, &data).map_err(|m| {
                    Stop::Decode(self.error(format!("{topic} message {}: {m}", header.sequence)))
                })?;
            }
            Record::Chunk { header, data } => {
                let compression = header.compression.clone();
                let chunk = self.inspection.chunks + 1;
                let records = chunk_records(&header, &data)
                    .map_err(|m| Stop::Damaged(format!("chunk {chunk}: {m}")))?;
                let mut rest = records.as_slice();
                while !rest.is_empty() {
                    let (opcode, body, after) = split_record(rest)
                        .map_err(|m| Stop::Damaged(format!("chunk {chunk}: {m}")))?;
                    if opcode == mcap::records::op::CHUNK {
                        return Err(Stop::Damaged(format!("chunk {chunk}: a chunk inside it")));
                    }
                    let r = mcap::parse_record(opcode, body)
                        .map_err(|e| Stop::Damaged(format!("chunk {chunk}: {e}")))?;
                    self.record(r, on_message)?;
                    rest = after;
                }
                self.inspection.chunks += 1;
                if !self.inspection.compression.contains(&compression) {
                    self.inspection.compression.push(compression);
                }
            }
            Record::Metadata(m) => self.inspection.metadata.push((m.name, m.metadata)),
            _ => {}
        }
        Ok(())
    }
}

/// The records of a chunk, decompressed. The size its header claims is checked before
/// anything is allocated for it (a damaged size would abort the process on the
/// allocation), and the decompressed bytes must have that size.
fn chunk_records(header: &mcap::records::ChunkHeader, data: &[u8]) -> Result<Vec<u8>, String> {
    let claimed = header.uncompressed_size;
    let packed = data.len() as u64;
    let compression = header.compression.as_str();
    let limit = MAX_CHUNK_BYTES.min((1 << 20) + MAX_CHUNK_RATIO.saturating_mul(packed));
    let records = match compression {
        "" if claimed == packed => data.to_vec(),
        "zstd" if claimed <= limit => zstd::bulk::decompress(data, claimed as usize)
            .map_err(|e| format!("its zstd data does not decompress ({e})"))?,
        "" | "zstd" => {
            return Err(format!(
                "its header says {claimed} bytes uncompressed from {packed} {} bytes, which \
                 cannot be",
                if compression.is_empty() {
                    "uncompressed"
                } else {
                    compression
                }
            ))
        }
        other => return Err(format!("compression {other:?} (expected zstd or none)")),
    };
    if records.len() as u64 != claimed {
        return Err(format!(
            "{} bytes decompressed, its header says {claimed}",
            records.len()
        ));
    }
    // A CRC of 0 means none was written.
    let crc = crc32fast::hash(&records);
    if header.uncompressed_crc != 0 && crc != header.uncompressed_crc {
        return Err(format!(
            "its CRC is {crc:08x}, its header says {:08x}",
            header.uncompressed_crc
        ));
    }
    Ok(records)
}

/// The first record of `bytes`: (opcode, body, the bytes after it).
fn split_record(bytes: &[u8]) -> Result<(u8, &[u8], &[u8]), String> {
    let (Some(&opcode), Some(len)) = (bytes.first(), bytes.get(1..9)) else {
        return Err("a record cut short".into());
    };
    let mut len_bytes = [0u8; 8];
    len_bytes.copy_from_slice(len);
    let len = u64::from_le_bytes(len_bytes);
    let rest = &bytes[9..];
    if len > rest.len() as u64 {
        return Err(format!(
            "a record of {len} bytes where {} remain",
            rest.len()
        ));
    }
    let (body, after) = rest.split_at(len as usize);
    Ok((opcode, body, after))
}

/// The largest chunk the reader accepts (uncompressed; the writer's are ≤ 4 MiB).
const MAX_CHUNK_BYTES: u64 = 1 << 30;
/// The largest compression ratio a chunk may claim beyond its first MiB (JSON samples
/// compress about 10:1 with zstd).
const MAX_CHUNK_RATIO: u64 = 1024;

fn is_truncation(e: &McapError) -> bool {
    matches!(
        e,
        McapError::UnexpectedEof | McapError::BadFooter | McapError::Parse(_) | McapError::Io(_)
    )
}

/// Reads a file from start to end; messages go to `on_message(topic, log_time_ns, data)`.
/// A file that stops early is read up to its last complete record.
fn scan(path: &Path, on_message: &mut OnMessage<'_>) -> Result<Inspection, ReadError> {
    let bytes = std::fs::read(path).map_err(|e| ReadError {
        path: path.to_path_buf(),
        message: format!("cannot read: {e}"),
    })?;
    scan_bytes(path, &bytes, on_message)
}

/// [`scan`] of a file's contents; `path` names it in messages.
fn scan_bytes(
    path: &Path,
    bytes: &[u8],
    on_message: &mut OnMessage<'_>,
) -> Result<Inspection, ReadError> {
    let mut scan = Scan::new(path, bytes.len() as u64);
    if bytes.len() < mcap::MAGIC.len() || &bytes[..mcap::MAGIC.len()] != mcap::MAGIC {
        return Err(
            scan.error("not an MCAP file (it does not start with the MCAP magic bytes)".into())
        );
    }
    let reader = LinearReader::new(bytes).map_err(|e| scan.error(e.to_string()))?;
    for r in reader {
        match r {
            Ok(record) => match scan.record(record, on_message) {
                Ok(()) => {}
                Err(Stop::Decode(e)) => return Err(e),
                Err(Stop::Damaged(m)) => {
                    scan.inspection.end = RecordingEnd::Truncated {
                        reason: format!(
                            "the file is damaged ({m}); read {} complete chunks",
                            scan.inspection.chunks
                        ),
                    };
                    break;
                }
            },
            Err(e) => {
                let what = if is_truncation(&e) {
                    "the file stops before its end"
                } else {
                    "the file is damaged"
                };
                scan.inspection.end = RecordingEnd::Truncated {
                    reason: format!(
                        "{what} ({e}); read {} complete chunks",
                        scan.inspection.chunks
                    ),
                };
                break;
            }
        }
    }
    Ok(scan.inspection)
}

/// What a file holds: channels, schemas, message counts, time range, metadata. A file cut
/// short is read up to its last complete chunk ([`Inspection::end`] says so); a file that
/// is not MCAP is an error.
pub fn inspect(path: &Path) -> Result<Inspection, ReadError> {
    scan(path, &mut |_, _, _| Ok(()))
}

/// Reads a run back: the samples of `/wec/signals` (bit-identical to the run's), the
/// metadata and the summary. A file cut short gives what it holds, with
/// [`Recording::end`] saying so; a file that is not MCAP, or a signals message that does
/// not decode, is an error.
pub fn read_run(path: &Path) -> Result<Recording, ReadError> {
    let bytes = std::fs::read(path).map_err(|e| ReadError {
        path: path.to_path_buf(),
        message: format!("cannot read: {e}"),
    })?;
    read_run_bytes(path, &bytes)
}

/// [`inspect`] of a file's contents; `path` names it in messages. No file is read.
pub fn inspect_bytes(path: &Path, bytes: &[u8]) -> Result<Inspection, ReadError> {
    scan_bytes(path, bytes, &mut |_, _, _| Ok(()))
}

/// [`read_run`] of a file's contents; `path` names it in messages. No file is read.
pub fn read_run_bytes(path: &Path, bytes: &[u8]) -> Result<Recording, ReadError> {
    let mut samples = Vec::new();
    let mut summary = None;
    let mut sensors = Vec::new();
    let scanned = scan_bytes(path, bytes, &mut |topic, _, data| {
        if topic == SIGNALS_TOPIC {
            samples.push(parse_signals(data)?);
        } else if topic == SENSORS_TOPIC {
            sensors.push(parse_reading(data)?);
        } else if topic == SUMMARY_TOPIC {
            summary = Some(serde_json::from_slice(data).map_err(|e| format!("not JSON: {e}"))?);
        }
        Ok(())
    });
    let inspection = match scanned {
        Ok(i) => i,
        // A message that does not decode: a channel of another schema says why better.
        Err(e) => {
            return Err(inspect_bytes(path, bytes)
                .ok()
                .and_then(|i| wrong_schema(path, &i))
                .unwrap_or(e))
        }
    };
    if let Some(e) = wrong_schema(path, &inspection) {
        return Err(e);
    }
    if !inspection.topics.iter().any(|t| t.topic == SIGNALS_TOPIC) {
        let message = match &inspection.end {
            RecordingEnd::Truncated { reason } => {
                format!("not a complete recording: {reason}, before any {SIGNALS_TOPIC} message")
            }
            RecordingEnd::Finished => {
                format!("not a wec recording: the file has no {SIGNALS_TOPIC} channel")
            }
        };
        return Err(ReadError {
            path: path.to_path_buf(),
            message,
        });
    }
    Ok(Recording {
        samples,
        metadata: inspection.metadata.into_iter().collect(),
        summary,
        sensors,
        end: inspection.end,
    })
}

/// The error of a recording whose `/wec/signals` channel is not of the schema and
/// encoding `wec run` writes, if it is not.
fn wrong_schema(path: &Path, inspection: &Inspection) -> Option<ReadError> {
    let t = inspection
        .topics
        .iter()
        .find(|t| t.topic == SIGNALS_TOPIC)
        .filter(|t| t.schema_name != SIGNALS_SCHEMA || t.message_encoding != "json")?;
    Some(ReadError {
        path: path.to_path_buf(),
        message: format!(
            "not a wec recording: its {SIGNALS_TOPIC} channel has schema `{}` with {} messages; \
             expected {SIGNALS_SCHEMA} with json messages, as `wec run` writes",
            t.schema_name, t.message_encoding
        ),
    })
}

/// Decodes one `/wec/signals` message: a flat JSON object of the timeseries columns.
/// Numbers are parsed with the standard library's correctly rounded parser, so the
/// shortest round-trip form the writer uses gives back the very same `f64`; `null` (a
/// non-finite value) gives NaN.
pub fn parse_signals(data: &[u8]) -> Result<Sample, String> {
    let text = std::str::from_utf8(data).map_err(|e| format!("not UTF-8: {e}"))?;
    let mut values = [f64::NAN; SIGNAL_COUNT];
    let mut seen = [false; SIGNAL_COUNT];
    let mut p = Parser { s: text, i: 0 };
    p.expect('{')?;
    if !p.eat('}') {
        loop {
            let key = p.string()?;
            p.expect(':')?;
            let value = p.number()?;
            if let Some(k) = SAMPLE_COLUMNS.iter().position(|c| *c == key) {
                values[k] = value;
                seen[k] = true;
            }
            if p.eat(',') {
                continue;
            }
            p.expect('}')?;
            break;
        }
    }
    p.ws();
    if p.i != p.s.len() {
        return Err(format!("unexpected text after the object at byte {}", p.i));
    }
    if let Some(k) = seen.iter().position(|s| !s) {
        return Err(format!("the column {} is missing", SAMPLE_COLUMNS[k]));
    }
    Ok(Sample::from_values(&values))
}

struct Parser<'a> {
    s: &'a str,
    i: usize,
}

impl<'a> Parser<'a> {
    fn ws(&mut self) {
        while self.s[self.i..].starts_with([' ', '\t', '\n', '\r']) {
            self.i += 1;
        }
    }

    fn eat(&mut self, c: char) -> bool {
        self.ws();
        if self.s[self.i..].starts_with(c) {
            self.i += c.len_utf8();
            true
        } else {
            false
        }
    }

    fn expect(&mut self, c: char) -> Result<(), String> {
        if self.eat(c) {
            Ok(())
        } else {
            Err(format!("expected `{c}` at byte {}", self.i))
        }
    }

    fn string(&mut self) -> Result<&'a str, String> {
        self.expect('"')?;
        let all: &'a str = self.s;
        let rest = &all[self.i..];
        let end = rest
            .find(['"', '\\'])
            .ok_or_else(|| format!("unterminated string at byte {}", self.i))?;
        if rest[end..].starts_with('\\') {
            return Err(format!(
                "escaped key at byte {} (not a signal name)",
                self.i
            ));
        }
        let key = &rest[..end];
        self.i += end + 1;
        Ok(key)
    }

    fn number(&mut self) -> Result<f64, String> {
        self.ws();
        let rest = &self.s[self.i..];
        if rest.starts_with("null") {
            self.i += 4;
            return Ok(f64::NAN);
        }
        let len = rest
            .find(|c: char| !(c.is_ascii_digit() || matches!(c, '-' | '+' | '.' | 'e' | 'E')))
            .unwrap_or(rest.len());
        let token = &rest[..len];
        let v = token
            .parse::<f64>()
            .map_err(|_| format!("expected a number at byte {}, found {token:?}", self.i))?;
        self.i += len;
        Ok(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signals_round_trip_bit_for_bit() {
        let mut s = Sample {
            time_s: 0.1 + 0.2,
            buoy_position_m: -1.234_567_890_123_456_7e-7,
            flywheel_speed_rad_s: 1e300,
            generated_energy_j: 5e-324,
            clutch_engaged: 1,
            clutch_direction: -1,
            shaft_stuck: 1,
            ..Sample::default()
        };
        s.frame_tilt_rad = 0.261_799_387_799_149_4;
        let mut buf = Vec::new();
        crate::record::writer::write_signals(&mut buf, &s).unwrap();
        let back = parse_signals(&buf).unwrap();
        assert_eq!(
            back.values().map(f64::to_bits),
            s.values().map(f64::to_bits)
        );
        assert_eq!(back, s);
        let text = String::from_utf8(buf).unwrap();
        assert!(text.contains("\"clutch_direction\":-1,"), "{text}");
    }

    #[test]
    fn bad_signals_are_errors_not_panics() {
        for bad in [
            "",
            "{",
            "{\"time_s\":}",
            "{\"time_s\":1",
            "[1]",
            "{\"time_s\":1}",
            "{\"a\\\"\":1}",
        ] {
            assert!(parse_signals(bad.as_bytes()).is_err(), "{bad}");
        }
    }
}
