//! The tilting frame (`[frame]`): constant tilt or an actuator ramp, and the URDF.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::ctx::{resolve_path, Ctx};
use super::raw::RawFrame;
use super::Result;

/// The tilting frame (`[frame]`).
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Frame {
    /// Tilt β of the shaft from the vertical, degrees (0 ≤ β < 90, default 0; the rig's
    /// mechanical limit is 15°). With a profile, the tilt before the ramp.
    pub tilt_deg: f64,
    /// Tilt after a linear actuator ramp (degrees); none for a constant tilt.
    pub tilt_final_deg: Option<f64>,
    /// Start of the ramp (s).
    pub tilt_ramp_start_s: f64,
    /// End of the ramp (s).
    pub tilt_ramp_end_s: f64,
    /// Mechanism description (URDF) of the multibody model; none for `urdf/wec.urdf`.
    pub urdf: Option<PathBuf>,
    /// The frame on its tilt servo from t = 0 even at a constant tilt (multibody), so a
    /// timed or live change of `frame.tilt_deg` can move it (default false: a constant
    /// tilt holds the frame fixed).
    pub tilt_servo: bool,
}

pub(super) fn build_frame(ctx: &Ctx, raw: RawFrame, base_dir: Option<&Path>) -> Result<Frame> {
    let tilt_deg = raw.tilt_deg.unwrap_or(0.0);
    for (key, v) in [
        ("frame.tilt_deg", Some(tilt_deg)),
        ("frame.tilt_final_deg", raw.tilt_final_deg),
    ] {
        let Some(v) = v else { continue };
        if !(v.is_finite() && (0.0..90.0).contains(&v)) {
            return Err(ctx.err(
                key,
                format!(
                    "expected the frame tilt from the vertical in degrees, 0 ≤ {} < 90 \
                     (the rig's mechanical limit is 15); got {v}",
                    key.trim_start_matches("frame.")
                ),
            ));
        }
    }
    let start = raw.tilt_ramp_start_s.unwrap_or(0.0);
    let end = raw.tilt_ramp_end_s.unwrap_or(start);
    if raw.tilt_final_deg.is_some()
        && !(start.is_finite() && end.is_finite() && start >= 0.0 && end > start)
    {
        return Err(ctx.err(
            "frame.tilt_ramp_end_s",
            format!(
                "a tilt profile needs 0 ≤ frame.tilt_ramp_start_s < frame.tilt_ramp_end_s; got {start} and {end}"
            ),
        ));
    }
    let urdf = match raw.urdf {
        Some(p) if p.trim().is_empty() => {
            return Err(ctx.err(
                "frame.urdf",
                "expected the path of a URDF file; got an empty string",
            ))
        }
        Some(p) => Some(resolve_path(base_dir, &p)),
        None => None,
    };
    Ok(Frame {
        tilt_deg,
        tilt_final_deg: raw.tilt_final_deg,
        tilt_ramp_start_s: start,
        tilt_ramp_end_s: end,
        urdf,
        tilt_servo: raw.tilt_servo.unwrap_or(false),
    })
}
