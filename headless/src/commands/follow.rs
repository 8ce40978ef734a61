//! `wec follow SOURCE`: the twin follows a rig from its measured channels
//! ([`twin::follow`]): an unscented Kalman filter over the lumped model estimates its
//! state and parameters, tests its innovations for faults and forecasts its power.
//!
//! SOURCE is a recording (`*.mcap`, written by `wec run` or by a rig logger using the
//! signal table's names, read through [`crate::record::read_run`]: a stand-in rig's run
//! with `[sensors]` is followed from its sensors' readings on `/wec/sensors`, any other
//! from `/wec/signals`), a CSV of measured channels, or a rig logger's line stream on a
//! TCP port (`tcp://HOST:PORT`), their columns and units named by a column map
//! (`--channels MAP.toml`; without one, columns named as the signal table in SI units,
//! as `wec run`'s sensors.csv has them):
//!
//! ```toml
//! [time]                      # CSV only; default column "time_s", unit "s"
//! column = "t"
//! unit = "ms"
//! [channels.buoy_position_m]  # any of buoy_position_m, flywheel_speed_rad_s,
//! column = "x"                # brake_torque_n_m, wave_elevation_m (required)
//! unit = "mm"                 # converted to the signal's SI unit
//! noise = 0.001               # sensor σ in the signal's SI unit
//! rate_hz = 50.0              # samples per second used
//! ```
//!
//! A CSV still being written is followed as it grows with `--wait-s T`: at its end the
//! command waits for new lines, and takes the data as ended once the file has not grown
//! for T seconds (the timeout, stated in the summary's `wait_s`).
//!
//! A TCP source is the usual rig-logger pattern: the logger serves its lines on a port
//! to whoever connects (as `nc -l PORT < data.csv` or a DAQ's data server does) and
//! `wec follow` connects, trying again every 100 ms for `--wait-s` seconds. The lines
//! are a CSV with its header line first, or JSON lines (`{"t_ms": 20, "x_mm": 1.5, …}`,
//! one object a line, keys the column map's columns, no header); a malformed line exits
//! 2 naming the line (and for JSON the column of the fault), what was estimated kept as
//! `*.incomplete.*`. The stream ends when the logger closes it (`"end": "closed by the
//! rig logger"` in the summary) or when nothing has come for `--wait-s` seconds (default
//! 10 s for a stream; `"end": "stalled: …"`, a warning, the outputs written as for a file
//! that stopped growing).
//!
//! `--live` serves the measurements, the estimate and the alarms to Foxglove as they
//! come (`wec run --live`'s server, [`crate::live::LiveServer::bind_channels`];
//! docs/live.md).
//!
//! Outputs in `--out DIR`: `follow.csv` (a row per filter step), `summary.json`
//! (parameter estimates with intervals, innovation RMS against the noise, alarms,
//! forecast scores, the filter's cost) and `follow.mcap` (`/wec/measured` and
//! `/wec/estimate` side by side, `/wec/alarms`, `/wec/summary`; JSON messages, zstd
//! chunks, log times the rig's clock, as `run.mcap`). Bad input (a malformed file, an
//! unknown channel, a wrong unit) exits 2 naming the file, key or line and what was
//! expected; what was estimated before it is kept as `*.incomplete.*`.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions};
use serde_json::{json, Value};
use twin::follow::{Channel, FollowConfig, Follower, Measured, Row, Summary, ELEVATION_SIGNAL};
use twin::scenario::Scenario;

use crate::error::{CliError, CliResult};
use crate::outputs::{io_err, prepare_out_dir, write_atomic};

/// The files `wec follow` writes, finished and incomplete.
pub const FOLLOW_FILES: [&str; 6] = [
    "follow.csv",
    "summary.json",
    "follow.mcap",
    "follow.incomplete.csv",
    "summary.incomplete.json",
    "follow.incomplete.mcap",
];

/// The signals a column map may name: the filter's channels and the elevation.
const MAP_SIGNALS: [&str; 4] = [
    "buoy_position_m",
    "flywheel_speed_rad_s",
    "brake_torque_n_m",
    ELEVATION_SIGNAL,
];

/// The units a column may be in, as factors to the signal's SI unit.
fn unit_factor(si: &str, unit: &str) -> Option<f64> {
    let u = unit.trim();
    match si {
        "m" => match u {
            "m" => Some(1.0),
            "cm" => Some(1e-2),
            "mm" => Some(1e-3),
            _ => None,
        },
        "rad/s" => match u {
            "rad/s" => Some(1.0),
            "rpm" => Some(std::f64::consts::TAU / 60.0),
            _ => None,
        },
        "N·m" => match u {
            "N·m" | "N*m" | "Nm" | "N m" => Some(1.0),
            _ => None,
        },
        "s" => match u {
            "s" => Some(1.0),
            "ms" => Some(1e-3),
            _ => None,
        },
        _ => None,
    }
}

fn accepted_units(si: &str) -> &'static str {
    match si {
        "m" => "m, cm or mm",
        "rad/s" => "rad/s or rpm",
        "N·m" => "N·m (or N*m, Nm)",
        _ => "s or ms",
    }
}

fn si_unit(signal: &str) -> &'static str {
    match signal {
        ELEVATION_SIGNAL => "m",
        s => Channel::from_signal(s).map_or("s", Channel::unit),
    }
}

/// One mapped column: where it is in a CSV and its factor to SI.
#[derive(Debug, Clone)]
struct Column {
    name: String,
    factor: f64,
}

/// The column map: the time column, the measured signals' columns (by
/// [`MAP_SIGNALS`]'s order; `None` for one not measured).
#[derive(Debug, Clone)]
struct ColumnMap {
    time: Column,
    signals: [Option<Column>; 4],
}

/// The line of the first occurrence of `needle` in `text` (1-based), for messages.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .map_or(1, |i| i + 1)
}

/// Reads a column map and applies its noises and rates to `config`.
fn read_map(path: &Path, config: &mut FollowConfig) -> CliResult<ColumnMap> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        CliError::bad(format!(
            "{}: cannot read the column map: {e}",
            path.display()
        ))
    })?;
    let table: toml::Table =
        toml::from_str(&text).map_err(|e| CliError::bad(format!("{}: {e}", path.display())))?;
    let bad = |key: &str, what: String| {
        CliError::bad(format!(
            "{}: line {}: {key}: {what}",
            path.display(),
            line_of(&text, key.rsplit('.').next().unwrap_or(key))
        ))
    };
    for k in table.keys() {
        if k != "time" && k != "channels" {
            return Err(bad(
                k,
                "unknown key: expected [time] or [channels.<signal>]".into(),
            ));
        }
    }
    let field_str = |t: &toml::Table, key: &str, field: &str| -> CliResult<Option<String>> {
        match t.get(field) {
            None => Ok(None),
            Some(toml::Value::String(s)) => Ok(Some(s.clone())),
            Some(v) => Err(bad(
                &format!("{key}.{field}"),
                format!("expected a string, got {v}"),
            )),
        }
    };
    let field_num = |t: &toml::Table, key: &str, field: &str| -> CliResult<Option<f64>> {
        match t.get(field) {
            None => Ok(None),
            Some(toml::Value::Float(x)) => Ok(Some(*x)),
            Some(toml::Value::Integer(x)) => Ok(Some(*x as f64)),
            Some(v) => Err(bad(
                &format!("{key}.{field}"),
                format!("expected a number, got {v}"),
            )),
        }
    };
    let column = |t: &toml::Table, key: &str, signal: &str| -> CliResult<Column> {
        for f in t.keys() {
            if !["column", "unit", "noise", "rate_hz"].contains(&f.as_str()) {
                return Err(bad(
                    &format!("{key}.{f}"),
                    "unknown field: expected column, unit, noise or rate_hz".into(),
                ));
            }
        }
        let si = si_unit(signal);
        let unit = field_str(t, key, "unit")?.unwrap_or_else(|| si.to_string());
        let factor = unit_factor(si, &unit).ok_or_else(|| {
            bad(
                &format!("{key}.unit"),
                format!(
                    "unit {unit:?} does not measure {signal} ({si}): expected {}",
                    accepted_units(si)
                ),
            )
        })?;
        Ok(Column {
            name: field_str(t, key, "column")?.unwrap_or_else(|| signal.to_string()),
            factor,
        })
    };
    let time = match table.get("time") {
        Some(toml::Value::Table(t)) => column(t, "time", "time_s")?,
        Some(_) => return Err(bad("time", "expected a table".into())),
        None => Column {
            name: "time_s".into(),
            factor: 1.0,
        },
    };
    let mut signals: [Option<Column>; 4] = Default::default();
    let channels = match table.get("channels") {
        Some(toml::Value::Table(t)) => t.clone(),
        Some(_) => {
            return Err(bad(
                "channels",
                "expected tables [channels.<signal>]".into(),
            ))
        }
        None => toml::Table::new(),
    };
    let mut measured = Vec::new();
    for (name, v) in &channels {
        let key = format!("channels.{name}");
        let Some(i) = MAP_SIGNALS.iter().position(|s| s == name) else {
            return Err(bad(
                &key,
                format!(
                    "unknown channel: expected one of {}",
                    MAP_SIGNALS.join(", ")
                ),
            ));
        };
        let toml::Value::Table(t) = v else {
            return Err(bad(&key, "expected a table".into()));
        };
        signals[i] = Some(column(t, &key, name)?);
        let noise = field_num(t, &key, "noise")?;
        let rate = field_num(t, &key, "rate_hz")?;
        if name == ELEVATION_SIGNAL {
            if let Some(n) = noise {
                config.wave.noise_m = n;
            }
            if let Some(r) = rate {
                config.wave.rate_hz = r;
            }
        } else if let Some(c) = Channel::from_signal(name) {
            let mut cfg = config
                .channels
                .iter()
                .find(|x| x.channel == c)
                .copied()
                .unwrap_or(twin::follow::ChannelConfig {
                    channel: c,
                    noise: 1.0,
                    rate_hz: 50.0,
                });
            if let Some(n) = noise {
                cfg.noise = n;
            }
            if let Some(r) = rate {
                cfg.rate_hz = r;
            }
            measured.push(cfg);
        }
    }
    if !channels.is_empty() {
        if signals[3].is_none() {
            return Err(bad(
                "channels",
                format!("the wave input needs [channels.{ELEVATION_SIGNAL}]"),
            ));
        }
        if measured.is_empty() {
            return Err(bad(
                "channels",
                "no channel to follow: expected buoy_position_m, flywheel_speed_rad_s or brake_torque_n_m".into(),
            ));
        }
        config.channels = measured;
    }
    if channels.is_empty() {
        for (i, s) in MAP_SIGNALS.iter().enumerate() {
            signals[i] = Some(Column {
                name: (*s).to_string(),
                factor: 1.0,
            });
        }
    }
    Ok(ColumnMap { time, signals })
}

/// The default map: every signal in its SI unit, named as the signal table.
fn default_map() -> ColumnMap {
    let col = |s: &str| {
        Some(Column {
            name: s.to_string(),
            factor: 1.0,
        })
    };
    ColumnMap {
        time: Column {
            name: "time_s".into(),
            factor: 1.0,
        },
        signals: [
            col(MAP_SIGNALS[0]),
            col(MAP_SIGNALS[1]),
            col(MAP_SIGNALS[2]),
            col(MAP_SIGNALS[3]),
        ],
    }
}

/// Arguments of `wec follow`.
#[derive(Debug, Clone)]
pub struct FollowArgs {
    /// The recording or CSV.
    pub source: PathBuf,
    /// The twin's scenario.
    pub scenario: PathBuf,
    /// Scenario overrides.
    pub set: Vec<String>,
    /// The column map.
    pub channels: Option<PathBuf>,
    /// Forecast horizon, s.
    pub forecast_s: f64,
    /// Output folder.
    pub out: Option<PathBuf>,
    /// A CSV still being written: how long to wait for it to grow at its end, s (0: the
    /// end of the file is the end of the data); a TCP stream's timeout (0: 10 s).
    pub wait_s: f64,
    /// `--live`: the measurements and the estimate served to Foxglove as they come.
    pub live: Option<crate::live::LiveArgs>,
}

/// What the loop gathered, and the live view it is shown on.
struct Gathered {
    rows: Vec<Row>,
    measured: Vec<Measured>,
    /// The estimated parameters' names.
    parameters: Vec<&'static str>,
    /// `--live`: the server, and how many alarms it has been sent.
    live: Option<(crate::live::LiveServer, usize)>,
}

impl Gathered {
    /// Shows a measurement, the filter steps it completed and any new alarm live.
    fn show(&mut self, m: &Measured, rows: &[Row], alarms: &[twin::follow::Alarm]) {
        let Some((server, sent)) = &mut self.live else {
            return;
        };
        server.log_json(MEASURED_TOPIC, &measured_message(m), m.time_s);
        for r in rows {
            server.log_json(ESTIMATE_TOPIC, &estimate_message(r), r.time_s);
        }
        for a in &alarms[*sent..] {
            let v = json!(a);
            server.log_json(ALARMS_TOPIC, &v, alarm_time_s(&v));
        }
        *sent = alarms.len();
    }
}

/// Runs `wec follow`.
pub fn run(args: &FollowArgs) -> CliResult<()> {
    let scn = Scenario::load(&args.scenario, &args.set)?;
    let tcp = tcp_address(&args.source);
    let out_dir = args.out.clone().unwrap_or_else(|| match tcp {
        Some(a) => PathBuf::from("out").join(format!("tcp-{}-follow", a.replace(':', "-"))),
        None => crate::outputs::default_out_dir(&args.source, "-follow"),
    });
    let mut config = FollowConfig::defaults(&scn);
    if !(args.forecast_s.is_finite() && args.forecast_s >= 0.0) {
        return Err(CliError::bad(format!(
            "--forecast-s {}: expected a finite horizon ≥ 0 s",
            args.forecast_s
        )));
    }
    config.forecast.horizon_s = args.forecast_s;
    if !(args.wait_s.is_finite() && args.wait_s >= 0.0) {
        return Err(CliError::bad(format!(
            "--wait-s {}: expected a finite time ≥ 0 s",
            args.wait_s
        )));
    }
    // A stream always has a timeout: its default when --wait-s is 0.
    let wait_s = if tcp.is_some() && args.wait_s == 0.0 {
        TCP_DEFAULT_WAIT_S
    } else {
        args.wait_s
    };
    let map = match &args.channels {
        Some(p) => read_map(p, &mut config)?,
        None => default_map(),
    };
    prepare_out_dir(&out_dir)?;
    let cache = crate::fit_cache::DiskFitCache::from_env();
    let preparations = twin::run::Preparations::new(&cache);
    let setup = preparations.setup(&scn)?;
    let mut follower = Follower::new(&setup, config.clone()).map_err(follow_err)?;
    for name in FOLLOW_FILES {
        let p = out_dir.join(name);
        if p.exists() {
            std::fs::remove_file(&p).map_err(|e| io_err(&p, e))?;
        }
    }
    let wall = std::time::Instant::now();
    let parameters: Vec<&'static str> = follower
        .parameters()
        .iter()
        .map(|p| p.parameter.name())
        .collect();
    let live = match args.live.as_ref().filter(|l| l.live) {
        Some(l) => Some((
            crate::live::LiveServer::bind_channels(
                l,
                &follow_channels(&parameters),
                crate::interrupt::Interrupt::never(),
            )?,
            0,
        )),
        None => None,
    };
    let mut gathered = Gathered {
        rows: Vec::new(),
        measured: Vec::new(),
        parameters,
        live,
    };
    let is_mcap = args
        .source
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"));
    let mut end = "end of the data";
    let result = if let Some(address) = tcp_address(&args.source) {
        let (r, how) = follow_tcp(address, &map, wait_s, &mut follower, &mut gathered);
        end = match how {
            StreamEnd::Closed => "closed by the rig logger",
            StreamEnd::Stalled => {
                eprintln!(
                    "warning: {}: no data for {wait_s} s (--wait-s): the stream stalled; \
                     writing what was estimated",
                    args.source.display()
                );
                "stalled: no data for --wait-s"
            }
            StreamEnd::Open => "error",
        };
        r
    } else if is_mcap {
        follow_mcap(&args.source, &mut follower, &mut gathered)
    } else {
        follow_csv(
            &args.source,
            &map,
            args.wait_s,
            &mut follower,
            &mut gathered,
        )
    };
    let result = result.and_then(|()| {
        let rows = follower.finish().map_err(follow_err)?;
        if let Some(m) = gathered.measured.last().copied() {
            gathered.show(&m, &rows, follower.alarms());
        }
        gathered.rows.extend(rows);
        Ok(())
    });
    let wall_s = wall.elapsed().as_secs_f64();
    let summary = follower.summary();
    let complete = result.is_ok();
    let doc = summary_json(
        &summary,
        &config,
        args,
        (wait_s, end),
        wall_s,
        follower.dt_s(),
        complete,
        &result,
    );
    write_outputs(&out_dir, &scn, args, &gathered, &doc, complete)?;
    if let Some((server, _)) = gathered.live.take() {
        server.finish(&doc);
    }
    result?;
    let mut w = std::io::stdout().lock();
    let _ = writeln!(
        w,
        "followed {} s of {} in {:.1} s ({:.1}× real time, {:.2} ms per step, {} sigma points)",
        summary.end_time_s,
        args.source.display(),
        wall_s,
        summary.end_time_s / wall_s.max(1e-9),
        1e3 * wall_s / summary.steps.max(1) as f64,
        summary.sigma_points
    );
    for p in &summary.parameters {
        let _ = writeln!(
            w,
            "  {} = {:.4} [{:.4}, {:.4}]",
            p.parameter.name(),
            p.value,
            p.interval_95[0],
            p.interval_95[1]
        );
    }
    for a in &summary.alarms {
        let _ = writeln!(
            w,
            "  alarm {:.1}–{:.1} s on {} ({} test): {}",
            a.window_s[0],
            a.window_s[1],
            a.channel,
            a.test,
            a.parameter.unwrap_or("no parameter")
        );
    }
    let _ = writeln!(w, "  wrote {}", out_dir.display());
    Ok(())
}

fn follow_err(e: twin::follow::FollowError) -> CliError {
    match e {
        twin::follow::FollowError::Config(m) => CliError::bad(m),
        twin::follow::FollowError::Model(m) if m.is_bad_input() => CliError::bad(m.to_string()),
        twin::follow::FollowError::Model(m) => CliError::Failed(m.to_string()),
    }
}

fn push(f: &mut Follower, g: &mut Gathered, m: Measured) -> Result<(), twin::follow::FollowError> {
    g.measured.push(m);
    let rows = f.push(m)?;
    g.show(&m, &rows, f.alarms());
    g.rows.extend(rows);
    Ok(())
}

fn follow_mcap(path: &Path, f: &mut Follower, g: &mut Gathered) -> CliResult<()> {
    let rec = crate::record::read_run(path).map_err(|e| CliError::bad(e.to_string()))?;
    if let crate::record::RecordingEnd::Truncated { reason } = &rec.end {
        eprintln!(
            "warning: {}: the recording stops early ({reason}); following what it holds",
            path.display()
        );
    }
    // A stand-in rig's run (`[sensors]`) carries its sensors' readings beside the true
    // signals: those are what the rig measured. A rig logger's recording has only
    // `/wec/signals`, its measurements under the signal table's names.
    let measured: Vec<Measured> = if rec.sensors.is_empty() {
        rec.samples
            .iter()
            .map(|s| Measured {
                time_s: s.time_s,
                channels: [
                    Some(s.buoy_position_m),
                    Some(s.flywheel_speed_rad_s),
                    Some(s.brake_torque_n_m),
                ],
                wave_elevation_m: Some(s.wave_elevation_m),
            })
            .collect()
    } else {
        rec.sensors
            .iter()
            .map(|r| Measured {
                time_s: r.time_s,
                channels: [
                    r.get(MAP_SIGNALS[0]),
                    r.get(MAP_SIGNALS[1]),
                    r.get(MAP_SIGNALS[2]),
                ],
                wave_elevation_m: r.get(MAP_SIGNALS[3]),
            })
            .collect()
    };
    if measured.is_empty() {
        return Err(CliError::bad(format!(
            "{}: no samples on /wec/signals",
            path.display()
        )));
    }
    for m in measured {
        push(f, g, m).map_err(|e| match e {
            twin::follow::FollowError::Config(m) => {
                CliError::bad(format!("{}: {m}", path.display()))
            }
            e => follow_err(e),
        })?;
    }
    Ok(())
}

/// Where the measured lines come from: a file (followed as it grows) or a TCP stream.
trait Lines {
    /// The next complete line (its newline removed), `None` at the end of the data.
    fn next_line(&mut self) -> Result<Option<String>, LineError>;
}

/// Why a line could not be read.
enum LineError {
    /// Reading failed.
    Io(std::io::Error),
    /// Bytes that are not UTF-8.
    NotText,
}

impl std::fmt::Display for LineError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LineError::Io(e) => write!(f, "{e}"),
            LineError::NotText => write!(f, "not UTF-8 text"),
        }
    }
}

/// Takes the complete line at the start of `pending` (through its newline), if any.
fn take_line(pending: &mut Vec<u8>) -> Result<Option<String>, LineError> {
    let Some(i) = pending.iter().position(|b| *b == b'\n') else {
        return Ok(None);
    };
    let rest = pending.split_off(i + 1);
    let line = std::mem::replace(pending, rest);
    let text = String::from_utf8(line).map_err(|_| LineError::NotText)?;
    Ok(Some(text.trim_end_matches(['\n', '\r']).to_string()))
}

/// A file, followed as it grows: at its end, with `wait_s` > 0, waits for it to grow
/// (polling every 50 ms) and ends once it has not grown for `wait_s` seconds; a last
/// line without its newline is taken as complete then.
struct FileLines {
    reader: BufReader<File>,
    pending: Vec<u8>,
    wait_s: f64,
}

impl Lines for FileLines {
    fn next_line(&mut self) -> Result<Option<String>, LineError> {
        let mut idle = std::time::Instant::now();
        loop {
            if let Some(l) = take_line(&mut self.pending)? {
                return Ok(Some(l));
            }
            let n = std::io::BufRead::read_until(&mut self.reader, b'\n', &mut self.pending)
                .map_err(LineError::Io)?;
            if n > 0 {
                idle = std::time::Instant::now();
                continue;
            }
            if self.wait_s <= 0.0 || idle.elapsed().as_secs_f64() >= self.wait_s {
                if self.pending.is_empty() {
                    return Ok(None);
                }
                let line = String::from_utf8(std::mem::take(&mut self.pending))
                    .map_err(|_| LineError::NotText)?;
                return Ok(Some(line.trim_end_matches('\r').to_string()));
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
    }
}

/// The scheme of a TCP source.
const TCP_SCHEME: &str = "tcp://";

/// The timeout of a TCP source when `--wait-s` is 0, s.
pub const TCP_DEFAULT_WAIT_S: f64 = 10.0;

/// How a TCP stream ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum StreamEnd {
    /// Still going (or not a stream).
    Open,
    /// The rig logger closed the connection.
    Closed,
    /// No byte came for the timeout.
    Stalled,
}

/// A line stream from a rig logger on a TCP port: `wec follow` connects to it (the
/// logger serves its lines to whoever connects, as `nc -l PORT` does), trying again every
/// 100 ms until `wait_s` has passed; then a stream that sends nothing for `wait_s` is
/// taken as stalled and ended (what was estimated is kept and written), and one the
/// logger closes as ended.
struct TcpLines {
    stream: std::net::TcpStream,
    pending: Vec<u8>,
    wait_s: f64,
    end: StreamEnd,
}

impl TcpLines {
    fn connect(address: &str, wait_s: f64) -> CliResult<Self> {
        use std::net::ToSocketAddrs;
        let addrs: Vec<std::net::SocketAddr> = address
            .to_socket_addrs()
            .map_err(|e| {
                CliError::bad(format!(
                    "{TCP_SCHEME}{address}: not an address HOST:PORT: {e}"
                ))
            })?
            .collect();
        let start = std::time::Instant::now();
        let stream = loop {
            let mut failed = None;
            let mut connected = None;
            for a in &addrs {
                match std::net::TcpStream::connect_timeout(a, std::time::Duration::from_secs(1)) {
                    Ok(s) => {
                        connected = Some(s);
                        break;
                    }
                    Err(e) => failed = Some(e),
                }
            }
            if let Some(s) = connected {
                break s;
            }
            if start.elapsed().as_secs_f64() >= wait_s {
                let why = failed.map_or("no address".to_string(), |e| e.to_string());
                return Err(CliError::Failed(format!(
                    "{TCP_SCHEME}{address}: cannot connect within {wait_s} s (--wait-s): {why}"
                )));
            }
            std::thread::sleep(std::time::Duration::from_millis(100));
        };
        stream
            .set_read_timeout(Some(std::time::Duration::from_secs_f64(wait_s.max(1e-3))))
            .map_err(|e| CliError::Failed(format!("{TCP_SCHEME}{address}: {e}")))?;
        Ok(TcpLines {
            stream,
            pending: Vec::new(),
            wait_s,
            end: StreamEnd::Open,
        })
    }
}

impl Lines for TcpLines {
    fn next_line(&mut self) -> Result<Option<String>, LineError> {
        use std::io::Read;
        let mut buf = [0u8; 1 << 14];
        let mut idle = std::time::Instant::now();
        loop {
            if let Some(l) = take_line(&mut self.pending)? {
                return Ok(Some(l));
            }
            if self.end != StreamEnd::Open {
                return Ok(None);
            }
            match self.stream.read(&mut buf) {
                Ok(0) => {
                    self.end = StreamEnd::Closed;
                    if !self.pending.is_empty() {
                        let line = String::from_utf8(std::mem::take(&mut self.pending))
                            .map_err(|_| LineError::NotText)?;
                        return Ok(Some(line.trim_end_matches('\r').to_string()));
                    }
                }
                Ok(n) => {
                    self.pending.extend_from_slice(&buf[..n]);
                    idle = std::time::Instant::now();
                }
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) =>
                {
                    if idle.elapsed().as_secs_f64() >= self.wait_s {
                        // A partial line is dropped: it never ended.
                        self.end = StreamEnd::Stalled;
                    }
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(LineError::Io(e)),
            }
        }
    }
}

/// The columns a line source's first line names: a CSV header, or JSON lines (objects
/// whose keys are the column names; the first line is then data).
enum Format {
    Csv(Vec<String>),
    Json,
}

/// Follows the lines of `lines` (named `name` in messages): a CSV with its header line
/// first, or JSON lines (`{"t_ms": 20, "x_mm": 1.5, …}` a line), the columns through
/// `map`.
fn follow_lines(
    name: &str,
    lines: &mut dyn Lines,
    map: &ColumnMap,
    f: &mut Follower,
    g: &mut Gathered,
) -> CliResult<()> {
    let read = |lines: &mut dyn Lines, line_no: usize| -> CliResult<Option<String>> {
        lines
            .next_line()
            .map_err(|e| CliError::bad(format!("{name}: line {line_no}: {e}")))
    };
    let mut line_no = 1;
    let first = loop {
        match read(lines, line_no)? {
            Some(l) if l.trim().is_empty() => line_no += 1,
            Some(l) => break l,
            None => {
                return Err(CliError::bad(format!(
                    "{name}: empty: expected a header line (CSV) or JSON lines"
                )))
            }
        }
    };
    let format = if first.trim_start().starts_with('{') {
        Format::Json
    } else {
        Format::Csv(first.split(',').map(|c| c.trim().to_string()).collect())
    };
    let header_line = line_no;
    // The CSV's column indices of time and each mapped signal.
    let index = |names: &[String], c: &Column| -> CliResult<usize> {
        names.iter().position(|n| *n == c.name).ok_or_else(|| {
            CliError::bad(format!(
                "{name}: line {header_line}: no column {:?} (columns: {})",
                c.name,
                names.join(", ")
            ))
        })
    };
    let mut cols: [Option<(usize, f64)>; 4] = [None; 4];
    let mut time_col = 0;
    if let Format::Csv(names) = &format {
        time_col = index(names, &map.time)?;
        for (i, c) in map.signals.iter().enumerate() {
            if let Some(c) = c {
                cols[i] = Some((index(names, c)?, c.factor));
            }
        }
    }
    let mut pending_json = match format {
        Format::Json => Some(first),
        Format::Csv(_) => None,
    };
    loop {
        let line = match pending_json.take() {
            Some(l) => l,
            None => {
                line_no += 1;
                match read(lines, line_no)? {
                    Some(l) => l,
                    None => break,
                }
            }
        };
        if line.trim().is_empty() {
            continue;
        }
        let bad = |what: String| CliError::bad(format!("{name}: line {line_no}: {what}"));
        let (t, vals) = match &format {
            Format::Csv(names) => {
                let fields: Vec<&str> = line.split(',').map(str::trim).collect();
                if fields.len() != names.len() {
                    return Err(bad(format!(
                        "{} fields, expected {} as the header",
                        fields.len(),
                        names.len()
                    )));
                }
                let num = |i: usize| -> CliResult<f64> {
                    fields[i]
                        .parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| {
                            bad(format!(
                                "column {:?}: {:?} is not a finite number",
                                names[i], fields[i]
                            ))
                        })
                };
                let t = num(time_col)? * map.time.factor;
                let mut vals = [None; 4];
                for (k, c) in cols.iter().enumerate() {
                    if let Some((i, factor)) = c {
                        vals[k] = Some(num(*i)? * factor);
                    }
                }
                (t, vals)
            }
            Format::Json => {
                let obj: serde_json::Map<String, Value> =
                    serde_json::from_str(&line).map_err(|e| {
                        let what = e.to_string();
                        let what = what.split(" at line ").next().unwrap_or_default();
                        bad(format!(
                            "column {}: not a JSON object of numbers: {what}",
                            e.column()
                        ))
                    })?;
                let num = |c: &Column, required: bool| -> CliResult<Option<f64>> {
                    match obj.get(&c.name) {
                        None | Some(Value::Null) if !required => Ok(None),
                        None => Err(bad(format!("no key {:?}", c.name))),
                        Some(v) => v
                            .as_f64()
                            .filter(|x| x.is_finite())
                            .map(|x| Some(x * c.factor))
                            .ok_or_else(|| {
                                bad(format!("column {:?}: {v} is not a finite number", c.name))
                            }),
                    }
                };
                let t = num(&map.time, true)?.unwrap_or(0.0);
                let mut vals = [None; 4];
                for (k, c) in map.signals.iter().enumerate() {
                    if let Some(c) = c {
                        vals[k] = num(c, false)?;
                    }
                }
                (t, vals)
            }
        };
        let m = Measured {
            time_s: t,
            channels: [vals[0], vals[1], vals[2]],
            wave_elevation_m: vals[3],
        };
        push(f, g, m).map_err(|e| match e {
            twin::follow::FollowError::Config(m) => bad(m),
            e => follow_err(e),
        })?;
    }
    Ok(())
}

/// Follows a CSV file (growing while `wait_s` > 0).
fn follow_csv(
    path: &Path,
    map: &ColumnMap,
    wait_s: f64,
    f: &mut Follower,
    g: &mut Gathered,
) -> CliResult<()> {
    let file = File::open(path)
        .map_err(|e| CliError::bad(format!("{}: cannot read: {e}", path.display())))?;
    let mut lines = FileLines {
        reader: BufReader::new(file),
        pending: Vec::new(),
        wait_s,
    };
    follow_lines(&path.display().to_string(), &mut lines, map, f, g)
}

/// The HOST:PORT of a `tcp://HOST:PORT` source.
fn tcp_address(source: &Path) -> Option<&str> {
    source.to_str().and_then(|s| s.strip_prefix(TCP_SCHEME))
}

/// Follows a TCP line stream; returns how it ended.
fn follow_tcp(
    address: &str,
    map: &ColumnMap,
    wait_s: f64,
    f: &mut Follower,
    g: &mut Gathered,
) -> (CliResult<()>, StreamEnd) {
    let mut lines = match TcpLines::connect(address, wait_s) {
        Ok(l) => l,
        Err(e) => return (Err(e), StreamEnd::Open),
    };
    let r = follow_lines(&format!("{TCP_SCHEME}{address}"), &mut lines, map, f, g);
    (r, lines.end)
}

#[allow(clippy::too_many_arguments)]
fn summary_json(
    s: &Summary,
    config: &FollowConfig,
    args: &FollowArgs,
    (wait_s, end): (f64, &str),
    wall_s: f64,
    dt_s: f64,
    complete: bool,
    result: &CliResult<()>,
) -> Value {
    let steps = s.steps.max(1) as f64;
    json!({
        "complete": complete,
        "error": result.as_ref().err().map(ToString::to_string),
        "source": args.source.display().to_string(),
        "scenario": args.scenario.display().to_string(),
        "wait_s": wait_s,
        "end": end,
        "model": "lumped",
        "filter": "unscented Kalman filter (2n sigma points at ±√n σ, equal weights)",
        "dt_s": dt_s,
        "steps": s.steps,
        "end_time_s": s.end_time_s,
        "sigma_points": s.sigma_points,
        "wall_time_s": wall_s,
        "cost_per_step_ms": 1e3 * wall_s / steps,
        "real_time_factor": s.end_time_s / wall_s.max(1e-9),
        "parameters": s.parameters,
        "innovations": s.innovations.iter().map(|(k, v)| (k.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
        "alarms": s.alarms,
        "windows": s.windows,
        "forecast": s.forecast,
        "wave_fit_rms_m": s.wave_fit_rms_m,
        "config": config,
    })
}

fn f(x: f64) -> String {
    let mut b = Vec::new();
    crate::shortest::push_f64(&mut b, x);
    String::from_utf8_lossy(&b).into_owned()
}

fn opt(x: Option<f64>) -> String {
    x.map(f).unwrap_or_default()
}

fn csv_header(row: Option<&Row>) -> String {
    let mut h = vec!["time_s".to_string()];
    for c in Channel::ALL {
        let n = c.signal();
        for suffix in [
            "measured",
            "predicted",
            "predicted_sigma",
            "innovation",
            "nis",
        ] {
            h.push(format!("{n}_{suffix}"));
        }
    }
    for n in [
        "buoy_position_m",
        "buoy_velocity_m_s",
        "flywheel_speed_rad_s",
    ] {
        h.push(format!("{n}_estimate"));
        h.push(format!("{n}_sigma"));
    }
    if let Some(r) = row {
        for p in &r.parameters {
            let n = p.parameter.name();
            h.push(n.to_string());
            h.push(format!("{n}_lo95"));
            h.push(format!("{n}_hi95"));
        }
    }
    for n in [
        "wave_elevation_m_identified",
        "wave_elevation_m_measured",
        "excitation_force_n",
        "generated_power_w",
        "unmodelled_force_n",
        "unmodelled_force_n_sigma",
    ] {
        h.push(n.to_string());
    }
    h.join(",")
}

fn csv_row(r: &Row) -> String {
    let mut v = vec![f(r.time_s)];
    for k in 0..3 {
        v.push(opt(r.measured[k]));
        v.push(f(r.predicted[k]));
        v.push(f(r.predicted_sigma[k]));
        v.push(opt(r.innovation[k]));
        v.push(opt(r.nis[k]));
    }
    for k in 0..3 {
        v.push(f(r.state[k]));
        v.push(f(r.state_sigma[k]));
    }
    for p in &r.parameters {
        v.push(f(p.value));
        v.push(f(p.interval_95[0]));
        v.push(f(p.interval_95[1]));
    }
    v.push(f(r.wave_elevation_m));
    v.push(opt(r.measured_wave_elevation_m));
    v.push(f(r.excitation_force_n));
    v.push(f(r.generated_power_w));
    v.push(f(r.unmodelled_force_n[0]));
    v.push(f(r.unmodelled_force_n[1]));
    v.join(",")
}

fn write_outputs(
    dir: &Path,
    scn: &Scenario,
    args: &FollowArgs,
    g: &Gathered,
    doc: &Value,
    complete: bool,
) -> CliResult<()> {
    let (csv, summary, mcap) = if complete {
        ("follow.csv", "summary.json", "follow.mcap")
    } else {
        (
            "follow.incomplete.csv",
            "summary.incomplete.json",
            "follow.incomplete.mcap",
        )
    };
    let mut text = csv_header(g.rows.first());
    text.push('\n');
    for r in &g.rows {
        text.push_str(&csv_row(r));
        text.push('\n');
    }
    write_atomic(&dir.join(csv), text.as_bytes())?;
    write_mcap(&dir.join(mcap), scn, args, g, doc)?;
    let json = serde_json::to_string_pretty(doc)
        .map_err(|e| CliError::Failed(format!("cannot format the summary: {e}")))?;
    write_atomic(&dir.join(summary), json.as_bytes())
}

/// A JSON Schema of an object of numbers (and the alarm's strings).
fn object_schema(title: &str, fields: &[&str]) -> Value {
    let props: serde_json::Map<String, Value> = fields
        .iter()
        .map(|f| ((*f).to_string(), json!({"type": ["number", "null"]})))
        .collect();
    json!({"title": title, "type": "object", "properties": props})
}

/// The topics of a followed rig (follow.mcap and `--live`): the measurements, the twin's
/// estimate, the alarms, the summary.
pub const MEASURED_TOPIC: &str = "/wec/measured";
/// The twin's estimate, a message per filter step.
pub const ESTIMATE_TOPIC: &str = "/wec/estimate";
/// The alarms, each at its window's end.
pub const ALARMS_TOPIC: &str = "/wec/alarms";

/// The names of the estimate's fields: time, the states with their σ, the predicted brake
/// torque, the power, the wave input and each parameter with its σ.
fn estimate_fields(parameters: &[&str]) -> Vec<String> {
    let mut fields: Vec<String> = vec!["time_s".into()];
    for n in STATE_NAMES {
        fields.push(n.into());
        fields.push(format!("{n}_sigma"));
    }
    for n in [
        "brake_torque_n_m",
        "generated_power_w",
        "excitation_force_n",
        "wave_elevation_m",
    ] {
        fields.push(n.into());
    }
    for p in parameters {
        fields.push((*p).into());
        fields.push(format!("{p}_sigma"));
    }
    fields
}

/// The estimated states' names (as the signal table).
const STATE_NAMES: [&str; 3] = [
    "buoy_position_m",
    "buoy_velocity_m_s",
    "flywheel_speed_rad_s",
];

/// The channels of a followed rig: (topic, schema name, JSON Schema), for follow.mcap
/// and the live server.
fn follow_channels(parameters: &[&str]) -> Vec<(&'static str, &'static str, Value)> {
    let measured_fields = [
        "time_s",
        MAP_SIGNALS[0],
        MAP_SIGNALS[1],
        MAP_SIGNALS[2],
        MAP_SIGNALS[3],
    ];
    let est = estimate_fields(parameters);
    let est_refs: Vec<&str> = est.iter().map(String::as_str).collect();
    vec![
        (
            MEASURED_TOPIC,
            "wec.FollowMeasured",
            object_schema("measured", &measured_fields),
        ),
        (
            ESTIMATE_TOPIC,
            "wec.FollowEstimate",
            object_schema("estimate", &est_refs),
        ),
        (
            ALARMS_TOPIC,
            "wec.FollowAlarm",
            json!({"title": "alarm", "type": "object"}),
        ),
    ]
}

/// The `/wec/measured` message of a measurement.
fn measured_message(m: &Measured) -> Value {
    json!({
        "time_s": m.time_s,
        MAP_SIGNALS[0]: m.channels[0],
        MAP_SIGNALS[1]: m.channels[1],
        MAP_SIGNALS[2]: m.channels[2],
        MAP_SIGNALS[3]: m.wave_elevation_m,
    })
}

/// The `/wec/estimate` message of a filter step.
fn estimate_message(r: &Row) -> Value {
    let mut v = serde_json::Map::new();
    v.insert("time_s".into(), json!(r.time_s));
    for (k, n) in STATE_NAMES.iter().enumerate() {
        v.insert((*n).into(), json!(r.state[k]));
        v.insert(format!("{n}_sigma"), json!(r.state_sigma[k]));
    }
    v.insert("brake_torque_n_m".into(), json!(r.predicted[2]));
    v.insert("generated_power_w".into(), json!(r.generated_power_w));
    v.insert("excitation_force_n".into(), json!(r.excitation_force_n));
    v.insert("wave_elevation_m".into(), json!(r.wave_elevation_m));
    for p in &r.parameters {
        v.insert(p.parameter.name().into(), json!(p.value));
        v.insert(format!("{}_sigma", p.parameter.name()), json!(p.sigma));
    }
    Value::Object(v)
}

/// The time an alarm is logged at: its window's end.
fn alarm_time_s(a: &Value) -> f64 {
    a.get("window_s")
        .and_then(|w| w.get(1))
        .and_then(Value::as_f64)
        .unwrap_or(0.0)
}

fn write_mcap(
    path: &Path,
    scn: &Scenario,
    args: &FollowArgs,
    g: &Gathered,
    doc: &Value,
) -> CliResult<()> {
    let err = |e: &dyn std::fmt::Display| CliError::Failed(format!("{}: {e}", path.display()));
    let tmp = path.with_extension("partial");
    let file = File::create(&tmp).map_err(|e| io_err(&tmp, e))?;
    let mut w = WriteOptions::new()
        .compression(Some(Compression::Zstd))
        .compression_level(1)
        .compression_threads(0)
        .library(format!(
            "wec-twin {} (mcap-rs {})",
            env!("CARGO_PKG_VERSION"),
            mcap::VERSION
        ))
        .create(BufWriter::with_capacity(1 << 16, file))
        .map_err(|e| err(&e))?;
    let mut add = |name: &str, schema: Value, topic: &str| -> CliResult<u16> {
        let data = serde_json::to_vec(&schema).map_err(|e| err(&e))?;
        let id = w
            .add_schema(name, "jsonschema", &data)
            .map_err(|e| err(&e))?;
        w.add_channel(id, topic, "json", &BTreeMap::new())
            .map_err(|e| err(&e))
    };
    let mut ids = Vec::new();
    for (topic, name, schema) in follow_channels(&g.parameters) {
        ids.push(add(name, schema, topic)?);
    }
    let (ch_measured, ch_estimate, ch_alarm) = (ids[0], ids[1], ids[2]);
    let ch_summary = add(
        "wec.FollowSummary",
        json!({"title": "follow summary", "type": "object"}),
        "/wec/summary",
    )?;
    let meta = |name: &str, pairs: Vec<(&str, String)>| Metadata {
        name: name.into(),
        metadata: pairs.into_iter().map(|(k, v)| (k.to_string(), v)).collect(),
    };
    let source = scn
        .source
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_default();
    for m in [
        meta(
            "scenario",
            vec![("source", source), ("text", scn.text.clone())],
        ),
        meta(
            "wec",
            vec![
                ("version", env!("CARGO_PKG_VERSION").to_string()),
                ("model", "lumped".into()),
                ("command", "follow".into()),
            ],
        ),
        meta(
            "follow",
            vec![("source", args.source.display().to_string())],
        ),
    ] {
        w.write_metadata(&m).map_err(|e| err(&e))?;
    }
    let mut seq = [0u32; 4];
    let mut put = |w: &mut mcap::Writer<BufWriter<File>>,
                   which: usize,
                   ch: u16,
                   t: f64,
                   v: &Value|
     -> CliResult<()> {
        let ns = crate::record::time_ns(t);
        let data = serde_json::to_vec(v).map_err(|e| err(&e))?;
        seq[which] += 1;
        w.write_to_known_channel(
            &MessageHeader {
                channel_id: ch,
                sequence: seq[which],
                log_time: ns,
                publish_time: ns,
            },
            &data,
        )
        .map_err(|e| err(&e))
    };
    let mut mi = 0;
    for r in &g.rows {
        // The measured samples up to this step, then its estimate.
        while mi < g.measured.len() && g.measured[mi].time_s <= r.time_s + 1e-9 {
            let m = &g.measured[mi];
            put(&mut w, 0, ch_measured, m.time_s, &measured_message(m))?;
            mi += 1;
        }
        put(&mut w, 1, ch_estimate, r.time_s, &estimate_message(r))?;
    }
    if let Some(alarms) = doc.get("alarms").and_then(Value::as_array) {
        // Alarms at their windows' ends, after the signals (log times need not be ordered).
        for a in alarms {
            put(&mut w, 2, ch_alarm, alarm_time_s(a), a)?;
        }
    }
    let t_end = g.rows.last().map_or(0.0, |r| r.time_s);
    put(&mut w, 3, ch_summary, t_end, doc)?;
    w.finish().map_err(|e| err(&e))?;
    drop(w);
    std::fs::rename(&tmp, path).map_err(|e| io_err(path, e))
}
