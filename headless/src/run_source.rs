//! Where a run to render or play back comes from: a scenario simulated now, a run folder
//! read back (its MCAP recording, else its timeseries.csv), with the scene it is drawn in.

use std::path::{Path, PathBuf};

use twin::mechanism::{default_urdf, Mechanism};
use twin::run::{self, Sample, SAMPLE_COLUMNS};
use twin::scenario::{Scenario, StiffnessMode};
use twin::signals::{MechanismState, MECHANISM_SIGNALS, SIGNAL_COUNT};
use twin::ModelKind;

use crate::error::{CliError, CliResult};
use crate::render::overlay::RunOverlay;
use crate::render::{ControlVisuals, RunScene};

/// A run to render: its samples and the scenario they came from.
#[derive(Debug, Clone)]
pub struct LoadedRun {
    /// Samples in time order.
    pub samples: Vec<Sample>,
    /// The scenario (waves, buoy, tilt).
    pub scenario: Scenario,
    /// Label (HUD, side by side).
    pub label: String,
    /// The mechanism's states at each sample (models with a mechanism: mesh forces,
    /// clutch torques; from mechanism.csv of a run folder), else empty.
    pub mechanism: Vec<MechanismState>,
}

/// Parses a `--model` value: the models `wec run` knows; a clear error for others.
pub fn parse_model(flag: &str, value: &str) -> CliResult<ModelKind> {
    value
        .parse()
        .map_err(|e: String| CliError::bad(format!("{flag} {value}: {e}")))
}

/// Runs a scenario through a model (the driver `wec run` uses): its samples and
/// mechanism states.
fn simulate(scn: &Scenario, model: ModelKind) -> CliResult<(Vec<Sample>, Vec<MechanismState>)> {
    let out = run::run(model, scn, &mut run::NoObserver)?;
    Ok((out.samples, out.mechanism))
}

/// A run folder's mechanism.csv (what `wec run` writes for a model with a mechanism), one
/// state per row; empty when the folder has none.
pub fn read_mechanism_csv(dir: &Path) -> CliResult<Vec<MechanismState>> {
    let path = dir.join("mechanism.csv");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(Vec::new());
    };
    let mut lines = text.lines();
    let names: Vec<&str> = MECHANISM_SIGNALS.iter().map(|s| s.name).collect();
    let expected = format!("time_s and {}", names.join(", "));
    let index = column_index(lines.next(), &names, &path, &expected)?;
    let mut out = Vec::new();
    for (n, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let v: [f64; 10] = parse_row(line, &index, &path, n + 2, |k| MECHANISM_SIGNALS[k].name)?;
        out.push(MechanismState {
            mesh_force_n: [v[0], v[1], v[2], v[3]],
            mesh_deflection_m: [0.0; 4],
            backlash_gap_m: [v[4], v[5]],
            clutch_torque_n_m: [v[6], v[7]],
            actuator_torque_n_m: v[8],
            tilt_rad: v[9],
        });
    }
    Ok(out)
}

/// Where each of `names` is in a CSV file's `header` line (of `path`); a missing one is
/// bad input naming it and what was `expected`.
fn column_index(
    header: Option<&str>,
    names: &[&str],
    path: &Path,
    expected: &str,
) -> CliResult<Vec<usize>> {
    let header: Vec<&str> = header.unwrap_or("").split(',').map(str::trim).collect();
    names
        .iter()
        .map(|name| {
            header.iter().position(|h| h == name).ok_or_else(|| {
                CliError::bad(format!(
                    "{}: no column {name}; expected {expected}",
                    path.display()
                ))
            })
        })
        .collect()
}

/// The numbers of one CSV row (line number `line_no` of `path`) in the columns `index`
/// gives, in that order; a missing or non-numeric field is bad input naming the line and
/// the column (`name` of its position).
fn parse_row<const N: usize>(
    line: &str,
    index: &[usize],
    path: &Path,
    line_no: usize,
    name: impl Fn(usize) -> &'static str,
) -> CliResult<[f64; N]> {
    let fields: Vec<&str> = line.split(',').collect();
    let mut v = [0.0f64; N];
    for (k, &i) in index.iter().enumerate().take(N) {
        v[k] = fields
            .get(i)
            .and_then(|f| f.trim().parse::<f64>().ok())
            .ok_or_else(|| {
                CliError::bad(format!(
                    "{}: line {line_no}: column {} is not a number",
                    path.display(),
                    name(k)
                ))
            })?;
    }
    Ok(v)
}

/// Reads a run folder's samples: `DIR/run.mcap` through the recording's reader when the
/// folder has one, else `DIR/timeseries.csv` (header = `twin::run::SAMPLE_COLUMNS`). The
/// one function that knows the recording's formats.
pub fn read_run_samples(dir: &Path) -> CliResult<Vec<Sample>> {
    let mcap = dir.join("run.mcap");
    if mcap.is_file() {
        let rec = crate::record::read_run(&mcap).map_err(|e| {
            CliError::bad(format!(
                "{e}; re-run `wec run SCENARIO.toml --out {}`",
                dir.display()
            ))
        })?;
        if rec.samples.len() >= 2 {
            return Ok(rec.samples);
        }
        // Too little in the recording: the CSV, or an error that says what is wrong
        // with the recording rather than only that the CSV is missing.
        if !dir.join("timeseries.csv").is_file() {
            let why = match &rec.end {
                crate::record::RecordingEnd::Truncated { reason } => reason.clone(),
                _ => "the recording is complete".into(),
            };
            return Err(CliError::bad(format!(
                "{}: holds {} samples of /wec/signals ({why}) and the folder has no \
                 timeseries.csv; expected at least 2 samples — re-run `wec run SCENARIO.toml \
                 --out {}`",
                mcap.display(),
                rec.samples.len(),
                dir.display()
            )));
        }
    }
    read_csv_samples(dir)
}

/// Reads `DIR/timeseries.csv`.
fn read_csv_samples(dir: &Path) -> CliResult<Vec<Sample>> {
    let csv = dir.join("timeseries.csv");
    let no_poses = |why: &str| {
        CliError::bad(format!(
            "{}: {why}; the run folder's samples cannot be read (no poses to render, nothing \
             to plot) — run `wec run SCENARIO.toml --out {}` (it writes timeseries.csv with \
             every signal), or use the scenario itself",
            dir.display(),
            dir.display()
        ))
    };
    let text = std::fs::read_to_string(&csv).map_err(|_| no_poses("no readable timeseries.csv"))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(str::trim)
        .collect();
    let missing: Vec<&str> = SAMPLE_COLUMNS
        .iter()
        .copied()
        .filter(|c| !header.contains(c))
        .collect();
    if !missing.is_empty() {
        return Err(no_poses(&format!(
            "timeseries.csv lacks the columns {}",
            missing.join(", ")
        )));
    }
    let mut index = [0usize; SIGNAL_COUNT];
    for (k, col) in SAMPLE_COLUMNS.iter().enumerate() {
        index[k] = header.iter().position(|h| h == col).unwrap_or(0);
    }
    let mut samples = Vec::new();
    for (n, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let v: [f64; SIGNAL_COUNT] = parse_row(line, &index, &csv, n + 2, |k| SAMPLE_COLUMNS[k])?;
        samples.push(Sample::from_values(&v));
    }
    if samples.len() < 2 {
        return Err(no_poses("timeseries.csv has fewer than two samples"));
    }
    Ok(samples)
}

/// The scenario a run folder was made from (`summary.json`'s `scenario`, as given to
/// `wec run`, tried as is and against the folder's parents).
fn run_dir_scenario(dir: &Path) -> CliResult<Scenario> {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).map_err(|e| {
        CliError::bad(format!(
            "{}: cannot read: {e}; a run folder is what `wec run SCENARIO.toml --out DIR` writes",
            path.display()
        ))
    })?;
    let json: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| CliError::bad(format!("{}: not JSON: {e}", path.display())))?;
    let named = json
        .get("scenario")
        .and_then(|s| s.as_str())
        .ok_or_else(|| {
            CliError::bad(format!(
                "{}: no \"scenario\" path; render the scenario file instead",
                path.display()
            ))
        })?;
    let named = PathBuf::from(named);
    let mut candidates = vec![named.clone()];
    if named.is_relative() {
        let mut d = Some(dir);
        while let Some(p) = d {
            candidates.push(p.join(&named));
            d = p.parent();
        }
    }
    let found = candidates
        .into_iter()
        .find(|p| twin::builtin::is_file(p))
        .ok_or_else(|| {
            CliError::bad(format!(
            "{}: the scenario {} it names cannot be found; render from the folder it was run in",
            path.display(),
            named.display()
        ))
        })?;
    Ok(Scenario::load(&found, &[])?)
}

/// Loads what to render from a scenario file (simulated now) or a run folder (read back).
pub fn load_source(source: &Path, model: ModelKind, set: &[String]) -> CliResult<LoadedRun> {
    if source.is_dir() {
        if !set.is_empty() {
            return Err(CliError::bad(format!(
                "--set applies to a scenario, not to the run folder {}",
                source.display()
            )));
        }
        let samples = read_run_samples(source)?;
        let scenario = run_dir_scenario(source)?;
        let label = source
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "run".into());
        check_wave(&scenario, &samples, source)?;
        let mechanism = read_mechanism_csv(source)?;
        Ok(LoadedRun {
            samples,
            scenario,
            label,
            mechanism,
        })
    } else if source
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"))
    {
        let folder = source
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        Err(CliError::bad(format!(
            "{}: a recording; give the run folder that holds it as run.mcap (e.g. {}), or the \
             scenario file",
            source.display(),
            folder.display()
        )))
    } else if twin::builtin::is_file(source) {
        let scenario = Scenario::load(source, set)?;
        let (samples, mechanism) = simulate(&scenario, model)?;
        let stem = source
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "run".into());
        let label = if set.is_empty() {
            format!("{stem} {model:?}")
        } else {
            format!("{stem} {}", set.join(" "))
        };
        Ok(LoadedRun {
            samples,
            scenario,
            label,
            mechanism,
        })
    } else {
        Err(CliError::bad(format!(
            "{}: no such scenario file or run folder",
            source.display()
        )))
    }
}

/// The scenario read back must describe the recorded wave (the `--set` overrides of the
/// original run are not recorded).
fn check_wave(scn: &Scenario, samples: &[Sample], dir: &Path) -> CliResult<()> {
    let wave = run::wave_field(scn)?;
    let worst = samples
        .iter()
        .step_by(7)
        .map(|s| (wave.elevation_m(0.0, s.time_s) - s.wave_elevation_m).abs())
        .fold(0.0, f64::max);
    if worst > 1e-6 {
        return Err(CliError::bad(format!(
            "{}: the recorded wave elevation differs from its scenario's by up to {worst:.4} m \
             (was it run with --set overrides?); render the scenario with the same --set instead",
            dir.display()
        )));
    }
    Ok(())
}

/// The scene of a run: the URDF adapted to the scenario, its wave, the rest waterline.
pub fn scene_of(run: &LoadedRun) -> CliResult<RunScene> {
    let scn = &run.scenario;
    let mut mech = Mechanism::load(&default_urdf())
        .map_err(|e| CliError::Failed(format!("the mechanism description: {e}")))?;
    let draft = scn.draft_m()?;
    mech.adapt(
        scn.buoy.mass_kg,
        scn.pto.flywheel_inertia_kg_m2,
        scn.buoy.radius_m,
        draft,
        twin::setup::hfw_branch(scn).is_some(),
    );
    let wave = run::wave_field(scn)?;
    let stiffness = &scn.control.stiffness;
    let controls = ControlVisuals {
        hfw: scn.control.inertia.enabled,
        csm_force_max_n: (stiffness.mode != StiffnessMode::Off)
            .then_some(stiffness.unit.force_max_n),
    };
    Ok(
        RunScene::new(mech, wave, draft, scn.buoy.radius_m, &run.label)
            .with_controls(controls)
            .with_overlay(RunOverlay::new(&run.samples, &run.mechanism)),
    )
}

/// Whether `dir` is a folder `wec follow --out DIR` wrote (its follow.csv).
pub fn is_follow_dir(dir: &Path) -> bool {
    dir.join("follow.csv").is_file()
}

/// A followed rig's folder (`wec follow --out DIR`) as two runs to draw side by side: the
/// rig as its sensors saw it (the measured displacement, output speed, brake torque and
/// wave elevation, each held from its last reading between readings) and the twin as it
/// estimated it (the estimated displacement, velocity and output speed, the identified
/// wave, the twin's generated power; the rig's is its brake torque times its output
/// speed). Each run's flywheel angle is its output speed integrated (trapezoidal) from
/// the first row; the rest of the signal table is zero (the clutches' states are neither
/// measured nor estimated, so the HUD shows them free).
/// The scenario is the twin's (summary.json's `scenario`, found as a run folder's is).
pub fn load_follow(dir: &Path) -> CliResult<[LoadedRun; 2]> {
    let scenario = run_dir_scenario(dir)?;
    let path = dir.join("follow.csv");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| CliError::bad(format!("{}: cannot read: {e}", path.display())))?;
    let mut lines = text.lines();
    const COLUMNS: [&str; 10] = [
        "time_s",
        "buoy_position_m_measured",
        "flywheel_speed_rad_s_measured",
        "brake_torque_n_m_measured",
        "wave_elevation_m_measured",
        "buoy_position_m_estimate",
        "buoy_velocity_m_s_estimate",
        "flywheel_speed_rad_s_estimate",
        "wave_elevation_m_identified",
        "generated_power_w",
    ];
    let expected = format!("the columns `wec follow` writes ({})", COLUMNS.join(", "));
    let index = column_index(lines.next(), &COLUMNS, &path, &expected)?;
    let mut measured: Vec<Sample> = Vec::new();
    let mut twin: Vec<Sample> = Vec::new();
    // The measured channels' last readings (a channel read at a lower rate is empty in
    // the rows between its readings).
    let mut held = [f64::NAN; 4];
    for (n, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').collect();
        let value = |k: usize| -> CliResult<Option<f64>> {
            let f = fields.get(index[k]).map(|f| f.trim()).unwrap_or("");
            if f.is_empty() {
                return Ok(None);
            }
            f.parse::<f64>().map(Some).map_err(|_| {
                CliError::bad(format!(
                    "{}: line {}: column {} is not a number",
                    path.display(),
                    n + 2,
                    COLUMNS[k]
                ))
            })
        };
        let need = |k: usize| -> CliResult<f64> {
            value(k)?.ok_or_else(|| {
                CliError::bad(format!(
                    "{}: line {}: column {} is empty",
                    path.display(),
                    n + 2,
                    COLUMNS[k]
                ))
            })
        };
        let t = need(0)?;
        for (h, k) in held.iter_mut().zip(1..=4) {
            if let Some(v) = value(k)? {
                *h = v;
            }
        }
        let reading = |v: f64| if v.is_nan() { 0.0 } else { v };
        let angle = |runs: &[Sample], speed: f64| {
            runs.last().map_or(0.0, |p| {
                p.flywheel_angle_rad + 0.5 * (p.flywheel_speed_rad_s + speed) * (t - p.time_s)
            })
        };
        let speed_m = reading(held[1]);
        measured.push(Sample {
            time_s: t,
            buoy_position_m: reading(held[0]),
            flywheel_speed_rad_s: speed_m,
            flywheel_angle_rad: angle(&measured, speed_m),
            brake_torque_n_m: reading(held[2]),
            // What the brake absorbs, T_u·θ̇, from the two readings.
            generated_power_w: reading(held[2]) * speed_m,
            wave_elevation_m: reading(held[3]),
            ..Sample::default()
        });
        let speed_e = need(7)?;
        twin.push(Sample {
            time_s: t,
            buoy_position_m: need(5)?,
            buoy_velocity_m_s: need(6)?,
            flywheel_speed_rad_s: speed_e,
            flywheel_angle_rad: angle(&twin, speed_e),
            wave_elevation_m: need(8)?,
            generated_power_w: value(9)?.unwrap_or(0.0),
            ..Sample::default()
        });
    }
    if twin.len() < 2 {
        return Err(CliError::bad(format!(
            "{}: {} rows; expected at least 2 to render",
            path.display(),
            twin.len()
        )));
    }
    let run = |samples: Vec<Sample>, label: &str| LoadedRun {
        samples,
        scenario: scenario.clone(),
        label: label.to_string(),
        mechanism: Vec::new(),
    };
    Ok([
        run(measured, "rig (measured)"),
        run(twin, "twin (estimate)"),
    ])
}
