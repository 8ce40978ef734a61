//! `wec demo`: the thesis's chapter-3 case 2 run, its plots and a 20 s video.

use std::io::Write;
use std::path::{Path, PathBuf};

use twin::run::Sample;
use twin::scenario::Scenario;
use twin::ModelKind;

use crate::error::{CliError, CliResult};
use crate::render::CameraPreset;
use crate::run_source::LoadedRun;

use super::render::{render_runs, RenderOptions};
use crate::run_source::read_run_samples;

/// The demo's scenario: the built-in `builtin:scenarios/thesis/ch3-case2.toml`.
pub fn demo_scenario() -> PathBuf {
    twin::builtin::path("scenarios/thesis/ch3-case2.toml")
}

/// SVG plots of a run with the validation engineer's plotting (displacement with the
/// wave, and generated energy).
fn demo_plots(dir: &Path, samples: &[Sample], label: &str) -> CliResult<Vec<PathBuf>> {
    use twin::validation::TraceGroup;
    let group = TraceGroup {
        title: "ch3-case2".into(),
        traces: vec![crate::plots::trace_of(label, samples)],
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
    crate::outputs::write_atomic(&path, svg.as_bytes())?;
    Ok(vec![path])
}

/// `wec demo`: the thesis's chapter-3 case 2 run, its plots and a 20 s video into `out`.
pub fn demo(out: &Path, width: u32, height: u32, seconds: f64) -> CliResult<()> {
    let scenario = demo_scenario();
    let run_dir = out.to_path_buf();
    // The video's options are checked before the run, not after it.
    if !(seconds.is_finite() && seconds > 0.0) {
        return Err(CliError::bad(format!(
            "--seconds {seconds}: expected the video's length in simulated seconds, above 0"
        )));
    }
    RenderOptions {
        out: out.join("ch3-case2.mp4"),
        width,
        height,
        ..RenderOptions::default()
    }
    .validate()?;
    // 1. The run (summary.json, timeseries.csv, and run.mcap once `wec run` records it).
    //    Hook: the multibody run and the comparison go here once `wec run --model
    //    multibody` and `wec compare` exist (the second run then renders side by side).
    crate::commands::run::run(&scenario, ModelKind::Lumped, &[], Some(run_dir.clone()))?;
    // 2. Read back from the run folder, as `wec render RUN_DIR` does.
    let samples = read_run_samples(&run_dir)?;
    let scn = Scenario::load(&scenario, &[])?;
    let run = LoadedRun {
        samples,
        scenario: scn,
        label: "lumped".into(),
        mechanism: Vec::new(),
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
        hud: true,
        ..RenderOptions::default()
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
        crate::outputs::prepare_out_dir(&self.out)?;
        demo(&self.out, self.width, self.height, self.seconds)
    }
}
