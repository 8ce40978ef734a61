//! Playback of recorded samples: the sample at any instant (continuous signals
//! interpolated, discrete ones from the nearer sample, as the signal table says) and the
//! frame instants of a video.

use twin::run::Sample;
use twin::signals::{SignalKind, SIGNALS, SIGNAL_COUNT};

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
