//! `wec follow SOURCE`: the twin follows a rig from its measured channels
//! ([`twin::follow`]): an unscented Kalman filter over the lumped model estimates its
//! state and parameters, tests its innovations for faults and forecasts its power.
//!
//! SOURCE is a recording (`*.mcap`, written by `wec run` or by a rig logger using the
//! signal table's names, read through [`crate::record::read_run`]) or a CSV of measured
//! channels, its columns and units named by a column map (`--channels MAP.toml`):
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
//! Outputs in `--out DIR`: `follow.csv` (a row per filter step), `summary.json`
//! (parameter estimates with intervals, innovation RMS against the noise, alarms,
//! forecast scores, the filter's cost) and `follow.mcap` (`/wec/measured` and
//! `/wec/estimate` side by side, `/wec/alarms`, `/wec/summary`; JSON messages, zstd
//! chunks, log times the rig's clock, as `run.mcap`). Bad input (a malformed file, an
//! unknown channel, a wrong unit) exits 2 naming the file, key or line and what was
//! expected; what was estimated before it is kept as `*.incomplete.*`.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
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
    /// end of the file is the end of the data).
    pub wait_s: f64,
}

/// What the loop gathered.
struct Gathered {
    rows: Vec<Row>,
    measured: Vec<Measured>,
}

/// Runs `wec follow`.
pub fn run(args: &FollowArgs) -> CliResult<()> {
    let scn = Scenario::load(&args.scenario, &args.set)?;
    let out_dir = args
        .out
        .clone()
        .unwrap_or_else(|| crate::outputs::default_out_dir(&args.source, "-follow"));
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
    let mut gathered = Gathered {
        rows: Vec::new(),
        measured: Vec::new(),
    };
    let is_mcap = args
        .source
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"));
    let result = if is_mcap {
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
        wall_s,
        follower.dt_s(),
        complete,
        &result,
    );
    write_outputs(&out_dir, &scn, args, &gathered, &doc, complete)?;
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
    if rec.samples.is_empty() {
        return Err(CliError::bad(format!(
            "{}: no samples on /wec/signals",
            path.display()
        )));
    }
    for s in &rec.samples {
        let m = Measured {
            time_s: s.time_s,
            channels: [
                Some(s.buoy_position_m),
                Some(s.flywheel_speed_rad_s),
                Some(s.brake_torque_n_m),
            ],
            wave_elevation_m: Some(s.wave_elevation_m),
        };
        push(f, g, m).map_err(|e| match e {
            twin::follow::FollowError::Config(m) => {
                CliError::bad(format!("{}: {m}", path.display()))
            }
            e => follow_err(e),
        })?;
    }
    Ok(())
}

/// Reads the next complete line (its newline removed). At the end of the file, with
/// `wait_s` > 0, waits for the file to grow (polling every 50 ms) and returns `None`
/// once it has not grown for `wait_s` seconds; a last line without its newline is
/// taken as complete then.
fn next_line(
    reader: &mut BufReader<File>,
    pending: &mut String,
    wait_s: f64,
) -> std::io::Result<Option<String>> {
    let mut idle = std::time::Instant::now();
    loop {
        let n = reader.read_line(pending)?;
        if pending.ends_with('\n') {
            let line = pending.trim_end_matches(['\n', '\r']).to_string();
            pending.clear();
            return Ok(Some(line));
        }
        if n > 0 {
            idle = std::time::Instant::now();
        }
        if wait_s <= 0.0 || idle.elapsed().as_secs_f64() >= wait_s {
            if pending.is_empty() {
                return Ok(None);
            }
            let line = std::mem::take(pending);
            return Ok(Some(line));
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}

fn follow_csv(
    path: &Path,
    map: &ColumnMap,
    wait_s: f64,
    f: &mut Follower,
    g: &mut Gathered,
) -> CliResult<()> {
    let file = File::open(path)
        .map_err(|e| CliError::bad(format!("{}: cannot read: {e}", path.display())))?;
    let mut reader = BufReader::new(file);
    let mut pending = String::new();
    let header = match next_line(&mut reader, &mut pending, wait_s) {
        Ok(Some(h)) => h,
        Err(e) => return Err(CliError::bad(format!("{}: line 1: {e}", path.display()))),
        Ok(None) => {
            return Err(CliError::bad(format!(
                "{}: empty file: expected a header line",
                path.display()
            )))
        }
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let find = |c: &Column| -> CliResult<usize> {
        names.iter().position(|n| *n == c.name).ok_or_else(|| {
            CliError::bad(format!(
                "{}: line 1: no column {:?} (columns: {})",
                path.display(),
                c.name,
                names.join(", ")
            ))
        })
    };
    let time_col = find(&map.time)?;
    let mut cols: [Option<(usize, f64)>; 4] = [None; 4];
    for (i, c) in map.signals.iter().enumerate() {
        if let Some(c) = c {
            cols[i] = Some((find(c)?, c.factor));
        }
    }
    let mut line_no = 1;
    loop {
        line_no += 1;
        let line = match next_line(&mut reader, &mut pending, wait_s) {
            Ok(Some(l)) => l,
            Ok(None) => break,
            Err(e) => {
                return Err(CliError::bad(format!(
                    "{}: line {line_no}: {e}",
                    path.display()
                )))
            }
        };
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != names.len() {
            return Err(CliError::bad(format!(
                "{}: line {line_no}: {} fields, expected {} as the header",
                path.display(),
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
                    CliError::bad(format!(
                        "{}: line {line_no}: column {:?}: {:?} is not a finite number",
                        path.display(),
                        names[i],
                        fields[i]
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
        let m = Measured {
            time_s: t,
            channels: [vals[0], vals[1], vals[2]],
            wave_elevation_m: vals[3],
        };
        push(f, g, m).map_err(|e| match e {
            twin::follow::FollowError::Config(m) => {
                CliError::bad(format!("{}: line {line_no}: {m}", path.display()))
            }
            e => follow_err(e),
        })?;
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn summary_json(
    s: &Summary,
    config: &FollowConfig,
    args: &FollowArgs,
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
        "wait_s": args.wait_s,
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
    let measured_fields = [
        "time_s",
        MAP_SIGNALS[0],
        MAP_SIGNALS[1],
        MAP_SIGNALS[2],
        MAP_SIGNALS[3],
    ];
    let mut estimate_fields: Vec<String> = vec!["time_s".into()];
    for n in [
        "buoy_position_m",
        "buoy_velocity_m_s",
        "flywheel_speed_rad_s",
    ] {
        estimate_fields.push(n.into());
        estimate_fields.push(format!("{n}_sigma"));
    }
    for n in [
        "brake_torque_n_m",
        "generated_power_w",
        "excitation_force_n",
        "wave_elevation_m",
    ] {
        estimate_fields.push(n.into());
    }
    if let Some(r) = g.rows.first() {
        for p in &r.parameters {
            estimate_fields.push(p.parameter.name().into());
            estimate_fields.push(format!("{}_sigma", p.parameter.name()));
        }
    }
    let est_refs: Vec<&str> = estimate_fields.iter().map(String::as_str).collect();
    let mut add = |name: &str, schema: Value, topic: &str| -> CliResult<u16> {
        let data = serde_json::to_vec(&schema).map_err(|e| err(&e))?;
        let id = w
            .add_schema(name, "jsonschema", &data)
            .map_err(|e| err(&e))?;
        w.add_channel(id, topic, "json", &BTreeMap::new())
            .map_err(|e| err(&e))
    };
    let ch_measured = add(
        "wec.FollowMeasured",
        object_schema("measured", &measured_fields),
        "/wec/measured",
    )?;
    let ch_estimate = add(
        "wec.FollowEstimate",
        object_schema("estimate", &est_refs),
        "/wec/estimate",
    )?;
    let ch_alarm = add(
        "wec.FollowAlarm",
        json!({"title": "alarm", "type": "object"}),
        "/wec/alarms",
    )?;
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
            let v = json!({
                "time_s": m.time_s,
                MAP_SIGNALS[0]: m.channels[0],
                MAP_SIGNALS[1]: m.channels[1],
                MAP_SIGNALS[2]: m.channels[2],
                MAP_SIGNALS[3]: m.wave_elevation_m,
            });
            put(&mut w, 0, ch_measured, m.time_s, &v)?;
            mi += 1;
        }
        let mut v = serde_json::Map::new();
        v.insert("time_s".into(), json!(r.time_s));
        let names = [
            "buoy_position_m",
            "buoy_velocity_m_s",
            "flywheel_speed_rad_s",
        ];
        for (k, n) in names.iter().enumerate() {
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
        put(&mut w, 1, ch_estimate, r.time_s, &Value::Object(v))?;
    }
    if let Some(alarms) = doc.get("alarms").and_then(Value::as_array) {
        // Alarms at their windows' ends, after the signals (log times need not be ordered).
        for a in alarms {
            let t = a
                .get("window_s")
                .and_then(|w| w.get(1))
                .and_then(Value::as_f64)
                .unwrap_or(0.0);
            put(&mut w, 2, ch_alarm, t, a)?;
        }
    }
    let t_end = g.rows.last().map_or(0.0, |r| r.time_s);
    put(&mut w, 3, ch_summary, t_end, doc)?;
    w.finish().map_err(|e| err(&e))?;
    drop(w);
    std::fs::rename(&tmp, path).map_err(|e| io_err(path, e))
}
