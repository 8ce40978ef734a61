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
use twin::run::Sample;

use crate::error::{CliError, CliResult};
use crate::playback::{frame_times, sample_at};
use crate::progress::Progress;
use crate::render::fxaa::Fxaa;
use crate::render::overlay::{EventKind, Overlay, Overlays};
use crate::render::video::{self, Mp4Encoder};
use crate::render::{Antialias, CameraPreset, Finish, RenderError, Renderer, RunScene, View};
use crate::run_source::{
    is_follow_dir, load_follow, load_source, parse_model, scene_of, LoadedRun,
};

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
    /// Anti-aliasing.
    pub aa: Antialias,
    /// Overlays drawn over the scene.
    pub overlays: Overlays,
    /// Simulated seconds per second of video (0.25: four times slower than real time).
    pub speed: f64,
    /// Cut the video to windows around these events (none: the whole span).
    pub around: Vec<EventKind>,
    /// Half-width of the windows around events (simulated s).
    pub window_s: f64,
}

impl Default for RenderOptions {
    /// 1280×720 at 30 frames/s from the overview camera, FXAA, no HUD, into `run.mp4`.
    fn default() -> Self {
        Self {
            out: PathBuf::from("run.mp4"),
            camera: CameraPreset::Overview,
            width: 1280,
            height: 720,
            fps: 30,
            from_s: None,
            to_s: None,
            frames_dir: None,
            hud: false,
            aa: Antialias::default(),
            overlays: Overlays::default(),
            speed: 1.0,
            around: Vec::new(),
            window_s: 1.0,
        }
    }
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
    /// Time spent anti-aliasing, drawing the HUD, converting, encoding and muxing (s, on
    /// the encoder thread).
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
        if !(self.speed.is_finite() && self.speed > 0.0 && self.speed <= 100.0) {
            return Err(CliError::bad(format!(
                "--speed {}: expected simulated seconds per video second, above 0 and at most 100 (0.25 is 4× slow motion)",
                self.speed
            )));
        }
        if !(self.window_s.is_finite() && self.window_s > 0.0) {
            return Err(CliError::bad(format!(
                "--window {}: expected the seconds shown either side of an event, above 0",
                self.window_s
            )));
        }
        if !self.out.is_dir()
            && !self
                .out
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("mp4"))
        {
            return Err(CliError::bad(format!(
                "--out {}: the video is an H.264 MP4; expected a file name ending in .mp4",
                self.out.display()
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
    let mut r = Renderer::with_antialias(&mech, opts.width, opts.height, views, opts.aa)?;
    r.set_overlays(opts.overlays);
    Ok(r)
}

/// The simulated instants of the frames: from `from_s` to `to_s` at `speed` simulated
/// seconds per video second, or, when `around` names events, only in the windows of
/// ±`window_s` around each such event (overlapping windows merged), in time order.
pub fn frame_instants(
    from_s: f64,
    to_s: f64,
    fps: u32,
    speed: f64,
    around: &[(f64, EventKind)],
    kinds: &[EventKind],
    window_s: f64,
) -> Vec<f64> {
    let mut windows: Vec<(f64, f64)> = Vec::new();
    if kinds.is_empty() {
        windows.push((from_s, to_s));
    } else {
        let mut times: Vec<f64> = around
            .iter()
            .filter(|(_, k)| kinds.contains(k))
            .map(|(t, _)| *t)
            .collect();
        times.sort_by(f64::total_cmp);
        for t in times {
            let (a, b) = ((t - window_s).max(from_s), (t + window_s).min(to_s));
            if b <= a {
                continue;
            }
            match windows.last_mut() {
                Some(last) if a <= last.1 => last.1 = last.1.max(b),
                _ => windows.push((a, b)),
            }
        }
    }
    let step = speed / f64::from(fps);
    let mut out = Vec::new();
    for (a, b) in windows {
        let n = ((b - a) / step + 1e-6).floor() as usize;
        out.extend(
            (0..=n)
                .map(|k| a + k as f64 * step)
                .filter(|t| *t < b + 1e-9),
        );
    }
    out
}

/// Renders runs (one, or two side by side) to an MP4.
pub fn render_runs(runs: &[LoadedRun], opts: &RenderOptions) -> CliResult<RenderReport> {
    opts.validate()?;
    let renderer = make_renderer(opts, runs.len())?;
    render_runs_with(renderer, runs, opts)
}

/// The span `--from`–`--to` of a render (default the runs' common span), checked to lie
/// in every run.
fn render_span(runs: &[LoadedRun], opts: &RenderOptions) -> CliResult<(f64, f64)> {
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
    Ok((from, to))
}

/// The instants of the frames from `from` to `to`: at `--fps` (slowed by `--speed`,
/// denser `--around` the events of the scenes); bad input when there is none.
fn frame_times_of(
    scenes: &[RunScene],
    opts: &RenderOptions,
    from: f64,
    to: f64,
) -> CliResult<Vec<f64>> {
    let events: Vec<(f64, EventKind)> = scenes
        .iter()
        .flat_map(|s| s.overlay.events.iter().map(|e| (e.time_s, e.kind)))
        .collect();
    let times = if opts.around.is_empty() && opts.speed == 1.0 {
        frame_times(from, to, opts.fps)
    } else {
        frame_instants(
            from,
            to,
            opts.fps,
            opts.speed,
            &events,
            &opts.around,
            opts.window_s,
        )
    };
    if times.is_empty() {
        return Err(CliError::bad(if opts.around.is_empty() {
            format!(
                "--from {from} --to {to} at --fps {}: no frame in that span",
                opts.fps
            )
        } else {
            format!(
                "--around {}: the run has no such event between {from} and {to} s",
                opts.around
                    .iter()
                    .map(|k| format!("{k:?}").to_lowercase())
                    .collect::<Vec<_>>()
                    .join(",")
            )
        }));
    }
    Ok(times)
}

/// Renders runs with a renderer made for as many views.
pub fn render_runs_with(
    mut renderer: Renderer,
    runs: &[LoadedRun],
    opts: &RenderOptions,
) -> CliResult<RenderReport> {
    opts.validate()?;
    let (from, to) = render_span(runs, opts)?;
    let scenes: Vec<RunScene> = runs.iter().map(scene_of).collect::<CliResult<_>>()?;
    let times = frame_times_of(&scenes, opts, from, to)?;
    if let Some(dir) = &opts.frames_dir {
        crate::outputs::prepare_out_dir(dir)
            .map_err(|e| CliError::bad(format!("--frames: {e}")))?;
    }
    let encoder = Mp4Encoder::create(&opts.out, opts.width, opts.height, opts.fps)?;
    let adapter = renderer.adapter();
    eprintln!(
        "rendering {} frames ({:.2}–{:.2} s at {} frames/s, {}× real time, {}×{}, camera {:?}) on {adapter}",
        times.len(),
        times.first().copied().unwrap_or(from),
        times.last().copied().unwrap_or(from),
        opts.fps,
        opts.speed,
        opts.width,
        opts.height,
        opts.camera
    );
    let started = Instant::now();
    let (tx, rx) = mpsc::sync_channel::<(usize, Vec<u8>, Finish)>(2);
    let (back_tx, back_rx) = mpsc::channel::<Vec<u8>>();
    let frames_dir = opts.frames_dir.clone();
    let (w, h) = (opts.width, opts.height);
    let worker = std::thread::spawn(move || -> Result<(Mp4Encoder, u64, f64), RenderError> {
        let mut encoder = encoder;
        let mut encode_s = 0.0;
        let mut fxaa = Fxaa::default();
        for (k, mut frame, finish) in rx {
            let t0 = Instant::now();
            finish.apply(&mut frame, &mut fxaa);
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
        let finish = match renderer.render_scene(&views, opts.hud, &mut buf) {
            Ok(f) => f,
            Err(e) => {
                failure = Some(e.into());
                break;
            }
        };
        render_s += t0.elapsed().as_secs_f64();
        if tx.send((k, buf, finish)).is_err() {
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
    // A followed rig's folder: the rig as measured beside the twin as estimated.
    if source.is_dir() && is_follow_dir(source) {
        if side_by_side.is_some() || !set.is_empty() {
            return Err(CliError::bad(format!(
                "{}: a followed rig's folder renders the rig as measured beside the twin as \
                 estimated; --side-by-side and --set do not apply to it",
                source.display()
            )));
        }
        let runs = load_follow(source)?;
        let renderer = make_renderer(opts, 2)?;
        let report = render_runs_with(renderer, &runs, opts)?;
        print_report(&report, opts);
        return Ok(());
    }
    let renderer = make_renderer(opts, 1 + usize::from(side_by_side.is_some()))?;
    let mut runs = vec![load_source(source, model_a, set)?];
    if let Some(b) = side_by_side {
        runs.push(load_source(b, model_b, set_b)?);
    }
    let report = render_runs_with(renderer, &runs, opts)?;
    print_report(&report, opts);
    Ok(())
}

/// Prints what a render wrote and how fast.
fn print_report(report: &RenderReport, opts: &RenderOptions) {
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
        "  render {:.1} frames/s, finish and encode {:.1} frames/s (on two threads)",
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
}

/// Arguments of `wec render`.
#[derive(Debug, Clone, clap::Args)]
pub struct RenderArgs {
    /// A scenario file (simulated now), a run folder written by `wec run` (read back), or
    /// a folder written by `wec follow` (the rig as measured beside the twin as estimated).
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
    /// Anti-aliasing: FXAA on the frame read back (cheap on any adapter), 4× MSAA on the
    /// GPU (costly on the CPU adapter), or none.
    #[arg(long, value_enum, default_value = "fxaa")]
    pub aa: Antialias,
    /// Overlays, comma-separated: force arrows, event flashes, strip chart.
    #[arg(long, value_enum, value_delimiter = ',')]
    pub overlay: Vec<Overlay>,
    /// Simulated seconds per video second (0.25 = 4× slow motion).
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Cut the video to windows around these events (comma-separated).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub around: Vec<EventKind>,
    /// Seconds of simulation shown either side of each event of --around.
    #[arg(long = "window", default_value_t = 1.0, value_name = "SECONDS")]
    pub window_s: f64,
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
            aa: self.aa,
            overlays: Overlays::of(&self.overlay),
            speed: self.speed,
            around: self.around.clone(),
            window_s: self.window_s,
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
