//! `wec render` and `wec demo`: a run (simulated from a scenario, or read back from a run
//! folder) rendered offscreen to an H.264 MP4, optionally with PNG frames, one view or two
//! side by side.
//!
//! The frame loop renders on this thread while a second thread converts, encodes and
//! muxes (and writes PNGs), so the CPU rasteriser and the encoder overlap.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Instant;

use twin::mechanism::{default_urdf, Mechanism};
use twin::run::{self, Sample, SAMPLE_COLUMNS};
use twin::scenario::Scenario;
use twin::signals::{SignalKind, SIGNALS, SIGNAL_COUNT};

use crate::error::{CliError, CliResult};
use crate::progress::Progress;
use crate::render::video::{self, Mp4Encoder};
use crate::render::{CameraPreset, RenderError, Renderer, RunScene, View};
use twin::ModelKind;

/// A run to render: its samples and the scenario they came from.
#[derive(Debug, Clone)]
pub struct LoadedRun {
    /// Samples in time order.
    pub samples: Vec<Sample>,
    /// The scenario (waves, buoy, tilt).
    pub scenario: Scenario,
    /// Label (HUD, side by side).
    pub label: String,
}

/// Options of `wec render`.
#[derive(Debug, Clone)]
pub struct RenderOptions {
    /// Output MP4.
    pub out: PathBuf,
    /// Camera preset.
    pub camera: CameraPreset,
    /// Frame width (px).
    pub width: u32,
    /// Frame height (px).
    pub height: u32,
    /// Frames per second.
    pub fps: u32,
    /// First instant (s); default the run's start.
    pub from_s: Option<f64>,
    /// Last instant (s); default the run's end.
    pub to_s: Option<f64>,
    /// Also write PNG frames here.
    pub frames_dir: Option<PathBuf>,
    /// Draw the HUD.
    pub hud: bool,
}

/// Parses a `--model` value: the models `wec run` knows; a clear error for others.
pub fn parse_model(flag: &str, value: &str) -> CliResult<ModelKind> {
    value
        .parse()
        .map_err(|e: String| CliError::bad(format!("{flag} {value}: {e}")))
}

/// Runs a scenario through a model (the driver `wec run` uses).
fn simulate(scn: &Scenario, model: ModelKind) -> CliResult<Vec<Sample>> {
    Ok(run::run(model, scn, &mut run::NoObserver)?.samples)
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
    }
    read_csv_samples(dir)
}

/// Reads `DIR/timeseries.csv`.
fn read_csv_samples(dir: &Path) -> CliResult<Vec<Sample>> {
    let csv = dir.join("timeseries.csv");
    let no_poses = |why: &str| {
        CliError::bad(format!(
            "{}: {why}; the run folder has no poses to render — run `wec run SCENARIO.toml --out {}` \
             (it writes timeseries.csv with the joint coordinates), or render the scenario itself",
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
    let mut index = [0usize; 28];
    for (k, col) in SAMPLE_COLUMNS.iter().enumerate() {
        index[k] = header.iter().position(|h| h == col).unwrap_or(0);
    }
    let mut samples = Vec::new();
    for (n, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').collect();
        let mut v = [0.0f64; 28];
        for (k, &i) in index.iter().enumerate() {
            v[k] = fields
                .get(i)
                .and_then(|s| s.trim().parse::<f64>().ok())
                .ok_or_else(|| {
                    CliError::bad(format!(
                        "{}: line {}: column {} is not a number",
                        csv.display(),
                        n + 2,
                        SAMPLE_COLUMNS[k]
                    ))
                })?;
        }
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
        Ok(LoadedRun {
            samples,
            scenario,
            label,
        })
    } else if source.is_file() {
        let scenario = Scenario::load(source, set)?;
        let samples = simulate(&scenario, model)?;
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
    );
    let wave = run::wave_field(scn)?;
    Ok(RunScene::new(
        mech,
        wave,
        draft,
        scn.buoy.radius_m,
        &run.label,
    ))
}

/// The sample at `t_s`: joints and signals interpolated linearly between the two
/// neighbouring samples, discrete states (clutch, stiction) from the nearer one.
pub fn sample_at(samples: &[Sample], t_s: f64) -> Sample {
    let Some(first) = samples.first() else {
        return Sample::default();
    };
    let k = samples.partition_point(|s| s.time_s <= t_s);
    if k == 0 {
        return *first;
    }
    if k >= samples.len() {
        return samples[samples.len() - 1];
    }
    let (a, b) = (&samples[k - 1], &samples[k]);
    let span = b.time_s - a.time_s;
    let w = if span > 0.0 {
        (t_s - a.time_s) / span
    } else {
        0.0
    };
    let (va, vb) = (a.values(), b.values());
    let near = if w < 0.5 { &va } else { &vb };
    let mut v = [0.0; SIGNAL_COUNT];
    for (i, sig) in SIGNALS.iter().enumerate() {
        v[i] = match sig.kind {
            SignalKind::Discrete => near[i],
            SignalKind::Continuous => va[i] + w * (vb[i] - va[i]),
        };
    }
    v[0] = t_s;
    Sample::from_values(&v)
}

/// The frame instants: from `from` at 1/fps steps while ≤ `to`.
pub fn frame_times(from_s: f64, to_s: f64, fps: u32) -> Vec<f64> {
    let n = ((to_s - from_s) * f64::from(fps) + 1e-6).floor() as usize;
    (0..n).map(|k| from_s + k as f64 / f64::from(fps)).collect()
}

/// What a finished render reports.
#[derive(Debug, Clone)]
pub struct RenderReport {
    /// The MP4 written.
    pub video: PathBuf,
    /// Frames encoded.
    pub frames: usize,
    /// Wall time (s).
    pub wall_s: f64,
    /// Time spent rendering and reading back (s).
    pub render_s: f64,
    /// Time spent converting, encoding and muxing (s, on the encoder thread).
    pub encode_s: f64,
    /// The adapter used.
    pub adapter: String,
}

impl RenderOptions {
    /// Checks what can be checked before any work: rate, size, output folders.
    pub fn validate(&self) -> CliResult<()> {
        if self.fps == 0 || self.fps > 240 {
            return Err(CliError::bad(format!(
                "--fps {}: expected 1 to 240",
                self.fps
            )));
        }
        if self.width < 2
            || self.height < 2
            || !self.width.is_multiple_of(2)
            || !self.height.is_multiple_of(2)
        {
            return Err(CliError::bad(format!(
                "--width/--height {}×{}: the frame size must be even (H.264 4:2:0) and at least 2×2 pixels",
                self.width, self.height
            )));
        }
        if self.out.is_dir() {
            return Err(CliError::bad(format!(
                "--out {}: is a folder; name the video file, e.g. {}/run.mp4",
                self.out.display(),
                self.out.display()
            )));
        }
        if let Some(parent) = self.out.parent().filter(|p| !p.as_os_str().is_empty()) {
            if !parent.is_dir() {
                return Err(CliError::bad(format!(
                    "--out {}: the folder {} does not exist (or is not a folder); create it first",
                    self.out.display(),
                    parent.display()
                )));
            }
        }
        Ok(())
    }
}

/// A renderer for `views` views with the repository's mechanism (the meshes do not
/// depend on the scenario), made before any simulation so adapter and size errors come
/// first.
pub fn make_renderer(opts: &RenderOptions, views: usize) -> CliResult<Renderer> {
    let mech = Mechanism::load(&default_urdf())
        .map_err(|e| CliError::Failed(format!("the mechanism description: {e}")))?;
    Ok(Renderer::new(&mech, opts.width, opts.height, views)?)
}

/// Renders runs (one, or two side by side) to an MP4.
pub fn render_runs(runs: &[LoadedRun], opts: &RenderOptions) -> CliResult<RenderReport> {
    opts.validate()?;
    let renderer = make_renderer(opts, runs.len())?;
    render_runs_with(renderer, runs, opts)
}

/// Renders runs with a renderer made for as many views.
pub fn render_runs_with(
    mut renderer: Renderer,
    runs: &[LoadedRun],
    opts: &RenderOptions,
) -> CliResult<RenderReport> {
    opts.validate()?;
    // The common time span of the runs.
    let start = runs
        .iter()
        .filter_map(|r| r.samples.first().map(|s| s.time_s))
        .fold(f64::MIN, f64::max);
    let end = runs
        .iter()
        .filter_map(|r| r.samples.last().map(|s| s.time_s))
        .fold(f64::MAX, f64::min);
    let from = opts.from_s.unwrap_or(start);
    let to = opts.to_s.unwrap_or(end);
    if !(from.is_finite() && from >= start - 1e-9 && from < end) {
        return Err(CliError::bad(format!(
            "--from {from}: expected a time in the run, {start} to {end} s"
        )));
    }
    if !(to.is_finite() && to > from && to <= end + 1e-9) {
        return Err(CliError::bad(format!(
            "--to {to}: expected a time after --from ({from} s) and at most the run's end ({end} s)"
        )));
    }
    let times = frame_times(from, to, opts.fps);
    if times.is_empty() {
        return Err(CliError::bad(format!(
            "--from {from} --to {to} at --fps {}: no frame in that span",
            opts.fps
        )));
    }
    if let Some(dir) = &opts.frames_dir {
        crate::run_cmd::prepare_out_dir(dir)
            .map_err(|e| CliError::bad(format!("--frames: {e}")))?;
    }
    let scenes: Vec<RunScene> = runs.iter().map(scene_of).collect::<CliResult<_>>()?;
    let encoder = Mp4Encoder::create(&opts.out, opts.width, opts.height, opts.fps)?;
    let adapter = renderer.adapter();
    eprintln!(
        "rendering {} frames ({:.2}–{:.2} s at {} frames/s, {}×{}, camera {:?}) on {adapter}",
        times.len(),
        from,
        times.last().copied().unwrap_or(from),
        opts.fps,
        opts.width,
        opts.height,
        opts.camera
    );
    let started = Instant::now();
    let (tx, rx) = mpsc::sync_channel::<(usize, Vec<u8>)>(2);
    let (back_tx, back_rx) = mpsc::channel::<Vec<u8>>();
    let frames_dir = opts.frames_dir.clone();
    let (w, h) = (opts.width, opts.height);
    let worker = std::thread::spawn(move || -> Result<(Mp4Encoder, u64, f64), RenderError> {
        let mut encoder = encoder;
        let mut encode_s = 0.0;
        for (k, frame) in rx {
            let t0 = Instant::now();
            encoder.push(&frame)?;
            encode_s += t0.elapsed().as_secs_f64();
            if let Some(dir) = &frames_dir {
                video::write_png(&dir.join(format!("frame_{k:05}.png")), w, h, &frame)?;
            }
            let _ = back_tx.send(frame);
        }
        let n = encoder.frames();
        Ok((encoder, n, encode_s))
    });
    let mut render_s = 0.0;
    let mut progress = Progress::new(times.len(), "rendering").with_unit("frames");
    let mut spare: Vec<Vec<u8>> = Vec::new();
    let mut failure: Option<CliError> = None;
    for (k, &t) in times.iter().enumerate() {
        while let Ok(b) = back_rx.try_recv() {
            spare.push(b);
        }
        let mut buf = spare.pop().unwrap_or_default();
        let samples: Vec<Sample> = runs.iter().map(|r| sample_at(&r.samples, t)).collect();
        let views: Vec<View<'_>> = scenes
            .iter()
            .zip(&samples)
            .map(|(scene, sample)| View {
                scene,
                sample,
                camera: opts.camera,
            })
            .collect();
        let t0 = Instant::now();
        if let Err(e) = renderer.render(&views, opts.hud, &mut buf) {
            failure = Some(e.into());
            break;
        }
        render_s += t0.elapsed().as_secs_f64();
        if tx.send((k, buf)).is_err() {
            break;
        }
        progress.set_position(k + 1);
    }
    progress.finish();
    drop(tx);
    let outcome = worker
        .join()
        .map_err(|_| CliError::Failed("the encoder thread panicked".into()))?;
    if let Some(e) = failure {
        return Err(e);
    }
    let (encoder, n, encode_s) = outcome?;
    let video = encoder.finish()?;
    Ok(RenderReport {
        video,
        frames: n as usize,
        wall_s: started.elapsed().as_secs_f64(),
        render_s,
        encode_s,
        adapter,
    })
}

/// `wec render`.
#[allow(clippy::too_many_arguments)]
pub fn run(
    source: &Path,
    model: &str,
    set: &[String],
    side_by_side: Option<&Path>,
    model_b: Option<&str>,
    set_b: &[String],
    opts: &RenderOptions,
) -> CliResult<()> {
    let model_a = parse_model("--model", model)?;
    let model_b = parse_model("--model-b", model_b.unwrap_or(model))?;
    if side_by_side.is_none() && (!set_b.is_empty() || model_b != model_a) {
        return Err(CliError::bad(
            "--set-b and --model-b describe the second run of --side-by-side SOURCE",
        ));
    }
    opts.validate()?;
    let renderer = make_renderer(opts, 1 + usize::from(side_by_side.is_some()))?;
    let mut runs = vec![load_source(source, model_a, set)?];
    if let Some(b) = side_by_side {
        runs.push(load_source(b, model_b, set_b)?);
    }
    let report = render_runs_with(renderer, &runs, opts)?;
    let mut out = std::io::stdout().lock();
    let _ = writeln!(
        out,
        "wrote {} ({} frames, {}×{} at {} frames/s) in {:.1} s ({:.1} frames/s) on {}",
        report.video.display(),
        report.frames,
        opts.width,
        opts.height,
        opts.fps,
        report.wall_s,
        report.frames as f64 / report.wall_s.max(1e-9),
        report.adapter
    );
    let _ = writeln!(
        out,
        "  render {:.1} frames/s, encode {:.1} frames/s (on two threads)",
        report.frames as f64 / report.render_s.max(1e-9),
        report.frames as f64 / report.encode_s.max(1e-9)
    );
    if let Some(d) = &opts.frames_dir {
        let _ = writeln!(
            out,
            "wrote {} PNG frames into {}",
            report.frames,
            d.display()
        );
    }
    Ok(())
}

/// The demo's scenario: the built-in `builtin:scenarios/thesis/ch3-case2.toml`.
pub fn demo_scenario() -> PathBuf {
    twin::builtin::path("scenarios/thesis/ch3-case2.toml")
}

/// SVG plots of a run with the validation engineer's plotting (displacement with the
/// wave, and generated energy).
fn demo_plots(dir: &Path, samples: &[Sample], label: &str) -> CliResult<Vec<PathBuf>> {
    use twin::validation::{Trace, TraceGroup};
    let t0 = samples.first().map(|s| s.time_s).unwrap_or(0.0);
    let trace = Trace {
        label: label.to_string(),
        time_s: samples.iter().map(|s| s.time_s - t0).collect(),
        wave_elevation_m: samples.iter().map(|s| s.wave_elevation_m).collect(),
        displacement_m: samples.iter().map(|s| s.buoy_position_m).collect(),
        generated_energy_j: samples.iter().map(|s| s.generated_energy_j).collect(),
    };
    let group = TraceGroup {
        title: "ch3-case2".into(),
        traces: vec![trace],
    };
    let svg = crate::plots::render_svg(
        "ch3-case2: buoy displacement and generated energy",
        &[
            (&group, crate::plots::Quantity::Displacement),
            (&group, crate::plots::Quantity::Energy),
        ],
    )
    .map_err(|e| CliError::Failed(format!("cannot draw the plots: {e}")))?;
    let path = dir.join("ch3-case2.svg");
    crate::run_cmd::write_atomic(&path, svg.as_bytes())?;
    Ok(vec![path])
}

/// `wec demo`: the thesis's chapter-3 case 2 run, its plots and a 20 s video into `out`.
pub fn demo(out: &Path, width: u32, height: u32, seconds: f64) -> CliResult<()> {
    let scenario = demo_scenario();
    let run_dir = out.to_path_buf();
    // 1. The run (summary.json, timeseries.csv, and run.mcap once `wec run` records it).
    //    Hook: the multibody run and the comparison go here once `wec run --model
    //    multibody` and `wec compare` exist (the second run then renders side by side).
    crate::run_cmd::run(&scenario, ModelKind::Lumped, &[], Some(run_dir.clone()))?;
    // 2. Read back from the run folder, as `wec render RUN_DIR` does.
    let samples = read_run_samples(&run_dir)?;
    let scn = Scenario::load(&scenario, &[])?;
    let run = LoadedRun {
        samples,
        scenario: scn,
        label: "lumped".into(),
    };
    let plots = demo_plots(out, &run.samples, "lumped")?;
    // 3. The video: the last `seconds` of the run (steady state).
    let end = run.samples.last().map(|s| s.time_s).unwrap_or(0.0);
    let opts = RenderOptions {
        out: out.join("ch3-case2.mp4"),
        camera: CameraPreset::Overview,
        width,
        height,
        fps: 30,
        from_s: Some((end - seconds).max(0.0)),
        to_s: Some(end),
        frames_dir: None,
        hud: true,
    };
    let report = render_runs(std::slice::from_ref(&run), &opts)?;
    let mut w = std::io::stdout().lock();
    let _ = writeln!(w, "demo outputs in {}:", out.display());
    for name in ["summary.json", "timeseries.csv", "run.mcap"] {
        let p = out.join(name);
        if p.exists() {
            let _ = writeln!(w, "  {}", p.display());
        }
    }
    for p in &plots {
        let _ = writeln!(w, "  {} (plot)", p.display());
    }
    let _ = writeln!(
        w,
        "  {} (video: {} frames, {:.1} s rendered in {:.1} s on {})",
        report.video.display(),
        report.frames,
        report.frames as f64 / 30.0,
        report.wall_s,
        report.adapter
    );
    Ok(())
}

/// Arguments of `wec render`.
#[derive(Debug, Clone, clap::Args)]
pub struct RenderArgs {
    /// A scenario file (simulated now) or a run folder written by `wec run` (read back).
    pub source: PathBuf,
    /// Output video (H.264 in MP4).
    #[arg(long)]
    pub out: PathBuf,
    /// Camera preset.
    #[arg(long, value_enum, default_value = "overview")]
    pub camera: CameraPreset,
    /// Frame width in pixels (even).
    #[arg(long, default_value_t = 1280)]
    pub width: u32,
    /// Frame height in pixels (even).
    #[arg(long, default_value_t = 720)]
    pub height: u32,
    /// Frames per second.
    #[arg(long, default_value_t = 30)]
    pub fps: u32,
    /// First instant, s (default: the run's start).
    #[arg(long = "from", value_name = "SECONDS")]
    pub from_s: Option<f64>,
    /// Last instant, s (default: the run's end).
    #[arg(long = "to", value_name = "SECONDS")]
    pub to_s: Option<f64>,
    /// Which model simulates a scenario (lumped; multibody once it exists).
    #[arg(long, default_value = "lumped")]
    pub model: String,
    /// Override a scenario key (repeatable), as for `wec run`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Also write every frame as PNG into this folder.
    #[arg(long = "frames", value_name = "DIR")]
    pub frames: Option<PathBuf>,
    /// Overlay time, wave elevation, buoy position, generated power and clutch states.
    #[arg(long)]
    pub hud: bool,
    /// A second run (scenario or run folder) shown on the right, over the common time span.
    #[arg(long = "side-by-side", value_name = "SOURCE")]
    pub side_by_side: Option<PathBuf>,
    /// Model of the second run (default: --model).
    #[arg(long = "model-b")]
    pub model_b: Option<String>,
    /// Override a key of the second run's scenario (repeatable).
    #[arg(long = "set-b", value_name = "KEY=VALUE")]
    pub set_b: Vec<String>,
}

impl RenderArgs {
    /// Runs `wec render`.
    pub fn run(&self) -> CliResult<()> {
        let opts = RenderOptions {
            out: self.out.clone(),
            camera: self.camera,
            width: self.width,
            height: self.height,
            fps: self.fps,
            from_s: self.from_s,
            to_s: self.to_s,
            frames_dir: self.frames.clone(),
            hud: self.hud,
        };
        run(
            &self.source,
            &self.model,
            &self.set,
            self.side_by_side.as_deref(),
            self.model_b.as_deref(),
            &self.set_b,
            &opts,
        )
    }
}

/// Arguments of `wec demo`.
#[derive(Debug, Clone, clap::Args)]
pub struct DemoArgs {
    /// Output folder.
    #[arg(long, default_value = "demo-output")]
    pub out: PathBuf,
    /// Video width in pixels.
    #[arg(long, default_value_t = 1280)]
    pub width: u32,
    /// Video height in pixels.
    #[arg(long, default_value_t = 720)]
    pub height: u32,
    /// Video length, s (the end of the run).
    #[arg(long = "seconds", default_value_t = 20.0)]
    pub seconds: f64,
}

impl DemoArgs {
    /// Runs `wec demo`.
    pub fn run(&self) -> CliResult<()> {
        crate::run_cmd::prepare_out_dir(&self.out)?;
        demo(&self.out, self.width, self.height, self.seconds)
    }
}

/// Arguments of the hidden `wec meshes`.
#[derive(Debug, Clone, clap::Args)]
pub struct MeshesArgs {
    /// Folder to write the OBJ files into.
    #[arg(long, default_value = "assets/meshes")]
    pub out: PathBuf,
}

impl MeshesArgs {
    /// Regenerates the mechanism's visual meshes.
    pub fn run(&self) -> CliResult<()> {
        let written = crate::meshes::write_all(&self.out).map_err(|e| {
            CliError::bad(format!(
                "{}: cannot write the meshes: {e}",
                self.out.display()
            ))
        })?;
        let mut w = std::io::stdout().lock();
        for p in written {
            let _ = writeln!(w, "wrote {}", p.display());
        }
        Ok(())
    }
}
