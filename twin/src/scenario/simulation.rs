//! The time grid of a run (`[simulation]`).

use serde::Serialize;

use super::ctx::{non_negative, positive, required, Ctx};
use super::raw::RawSimulation;
use super::{Result, MAX_DT_S};

/// Time grid of a run (`[simulation]`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Simulation {
    /// Length of the run, s (> 0, required).
    pub duration_s: f64,
    /// Integration time step, s (0 < dt ≤ [`MAX_DT_S`], ≤ duration, required).
    pub dt_s: f64,
    /// Steady-state window at the end of the run over which figures are taken, s
    /// (0 < window ≤ duration, required).
    pub window_s: f64,
    /// Length of the wave start-up ramp, s (≥ 0, default 10).
    pub ramp_s: f64,
    /// Sampling interval of the output time series, s (default 0.01). Shorter than the
    /// step, the lumped model samples inside its steps (dense output) and the multibody
    /// model steps at it.
    pub output_interval_s: f64,
}

pub(super) fn build_simulation(ctx: &Ctx, raw: RawSimulation) -> Result<Simulation> {
    const D: &str = "simulation.duration_s";
    const DT: &str = "simulation.dt_s";
    const W: &str = "simulation.window_s";
    let duration_s = required(ctx, D, raw.duration_s, "the run length in s, a number > 0")?;
    let duration_s = positive(ctx, D, duration_s, "the run length in s")?;
    let dt_s = required(ctx, DT, raw.dt_s, "the time step in s, a number > 0")?;
    let dt_s = positive(ctx, DT, dt_s, "the time step in s")?;
    if dt_s > MAX_DT_S {
        return Err(ctx.err(
            DT,
            format!(
                "{dt_s} s is too large for stability: the explicit parts of the model need \
                 dt_s ≤ {MAX_DT_S} s"
            ),
        ));
    }
    if dt_s > duration_s {
        return Err(ctx.err(
            DT,
            format!("the time step {dt_s} s is longer than the run (duration_s = {duration_s} s); expected dt_s ≤ duration_s"),
        ));
    }
    let window_s = required(
        ctx,
        W,
        raw.window_s,
        "the steady-state window in s, 0 < window_s ≤ duration_s",
    )?;
    let window_s = positive(ctx, W, window_s, "the steady-state window in s")?;
    if window_s > duration_s {
        return Err(ctx.err(
            W,
            format!(
                "the window of {window_s} s is longer than the run (duration_s = {duration_s} s); \
                 expected 0 < window_s ≤ duration_s"
            ),
        ));
    }
    let ramp_s = non_negative(
        ctx,
        "simulation.ramp_s",
        raw.ramp_s.unwrap_or(10.0),
        "the wave ramp length in s",
    )?;
    const OUT: &str = "simulation.output_interval_s";
    let output_interval_s = positive(
        ctx,
        OUT,
        raw.output_interval_s.unwrap_or(0.01),
        "the output sampling interval in s",
    )?;
    Ok(Simulation {
        duration_s,
        dt_s,
        window_s,
        ramp_s,
        output_interval_s,
    })
}
