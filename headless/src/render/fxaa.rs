//! Fast approximate anti-aliasing (FXAA, after T. Lottes' FXAA 3.11 "quality" pass) on
//! the CPU, over a frame read back from the GPU: the anti-aliasing the CPU adapter can
//! afford (4× MSAA costs llvmpipe about 2.5× per frame; this pass costs a few
//! milliseconds at 1080p: the luma and the edge test are branch-free byte loops over rows
//! that the compiler vectorises, and only pixels on a luma edge do any further work).
//!
//! For every pixel: the luma contrast of its four neighbours; below the threshold it is
//! kept. Otherwise the edge is horizontal or vertical (from the 3×3 second differences),
//! its two ends are searched along it (steps 1,1,1,1,1,2,2,2,2,4,8 px) until the mean luma
//! of the pixel pair astride the edge leaves the local mean by a quarter of the gradient,
//! and the pixel is blended with its neighbour across the edge by 0.5 − distance to the
//! nearer end / edge length (only on the end whose luma is on the other side of the local
//! mean), or by the sub-pixel term (3×3 low-pass contrast), whichever is larger. Blends
//! are written after every pixel is read, so the result does not depend on pixel order,
//! and nothing is sampled across the rectangle's border (side-by-side views stay apart).
//! Integer RGBA in, integer RGBA out: deterministic.

/// Relative contrast below which a pixel is not an edge (FXAA's `edgeThreshold`).
const EDGE_THRESHOLD: f32 = 0.125;
/// Absolute contrast below which a pixel is not an edge (`edgeThresholdMin`).
const EDGE_THRESHOLD_MIN: f32 = 0.0312;
/// Strength of the sub-pixel blend (`subpix`).
const SUBPIX: f32 = 0.75;
/// Step lengths of the edge-end search (px).
const STEPS: [i32; 11] = [1, 1, 1, 1, 1, 2, 2, 2, 2, 4, 8];

/// Reused buffers of the pass.
#[derive(Debug, Default, Clone)]
pub struct Fxaa {
    luma: Vec<u8>,
    edges: Vec<(i32, i32)>,
    writes: Vec<(usize, [u8; 4])>,
    mask: Vec<u8>,
}

/// Perceptual luma of an sRGB-encoded pixel, 0..255 (FXAA works on gamma-encoded luma):
/// 0.299 R + 0.587 G + 0.114 B in eighths of a 256th.
fn luma_of(p: &[u8]) -> u8 {
    ((77 * u32::from(p[0]) + 150 * u32::from(p[1]) + 29 * u32::from(p[2])) >> 8) as u8
}

/// The luma of a row of RGBA pixels ([`luma_of`] of each): read as 32-bit words when the
/// row is 4-byte aligned (it is in the frames of `wec render`), a loop the compiler
/// vectorises; byte by byte otherwise.
fn luma_row(rgba: &[u8], out: &mut [u8]) {
    match bytemuck::try_cast_slice::<u8, u32>(rgba) {
        Ok(words) => {
            for (l, &w) in out.iter_mut().zip(words) {
                let w = u32::from_le(w);
                let (r, g, b) = (w & 0xff, (w >> 8) & 0xff, (w >> 16) & 0xff);
                *l = ((77 * r + 150 * g + 29 * b) >> 8) as u8;
            }
        }
        Err(_) => {
            for (l, p) in out.iter_mut().zip(rgba.chunks_exact(4)) {
                *l = luma_of(p);
            }
        }
    }
}

/// The edge test of the pixels 1..n−1 of a row (`here`) between the rows above and
/// below: `mask[x − 1]` is non-zero where the contrast of the pixel and its four
/// neighbours, hi − lo, reaches both the absolute threshold and the relative one
/// (range ≥ hi × [`EDGE_THRESHOLD`] = hi / 8, i.e. range ≥ ⌈hi / 8⌉). Bytes only, no
/// branches: the compiler vectorises it.
fn edge_row(up: &[u8], here: &[u8], down: &[u8], mask: &mut [u8]) {
    const _: () = assert!(EDGE_THRESHOLD == 0.125);
    let min_range = (EDGE_THRESHOLD_MIN * 255.0).round() as u8;
    let n = here.len();
    let (up, down) = (&up[1..n - 1], &down[1..n - 1]);
    let (west, m, east) = (&here[..n - 2], &here[1..n - 1], &here[2..]);
    for (k, out) in mask[..n - 2].iter_mut().enumerate() {
        let (c, a, b, w, e) = (m[k], up[k], down[k], west[k], east[k]);
        let hi = c.max(a).max(b).max(w).max(e);
        let lo = c.min(a).min(b).min(w).min(e);
        let range = hi - lo;
        let relative = (hi >> 3) + u8::from(hi & 7 != 0);
        *out = u8::from(range >= min_range.max(relative));
    }
}

impl Fxaa {
    /// Anti-aliases the rectangle `[x, y, w, h]` of an RGBA frame `width` pixels wide
    /// (top row first) in place. Returns how many pixels were blended.
    pub fn apply(&mut self, rgba: &mut [u8], width: usize, rect: [usize; 4]) -> usize {
        let [rx, ry, rw, rh] = rect;
        if rw < 3 || rh < 3 || rgba.len() < (ry + rh) * width * 4 || rx + rw > width {
            return 0;
        }
        self.luma.clear();
        self.luma.resize(rw * rh, 0);
        for (row, dst) in (ry..ry + rh).zip(self.luma.chunks_exact_mut(rw)) {
            let start = (row * width + rx) * 4;
            luma_row(&rgba[start..start + rw * 4], dst);
        }
        self.writes.clear();
        self.edges.clear();
        self.mask.clear();
        // Padded to whole 16-byte chunks (the padding stays zero).
        self.mask.resize((rw - 2).div_ceil(16) * 16, 0);
        let luma = &self.luma;
        // The edge test in integers on the interior (the border row and column are kept),
        // a row at a time without branches: most pixels of a frame stop here.
        for y in 1..rh - 1 {
            edge_row(
                &luma[(y - 1) * rw..y * rw],
                &luma[y * rw..(y + 1) * rw],
                &luma[(y + 1) * rw..(y + 2) * rw],
                &mut self.mask,
            );
            for (c, chunk) in self.mask.chunks_exact(16).enumerate() {
                match <[u8; 16]>::try_from(chunk) {
                    Ok(bytes) if u128::from_ne_bytes(bytes) == 0 => continue,
                    _ => {}
                }
                for (i, &b) in chunk.iter().enumerate() {
                    if b != 0 {
                        self.edges.push(((1 + 16 * c + i) as i32, y as i32));
                    }
                }
            }
        }
        // Luma at (x, y) of the rectangle, clamped to it, 0..1.
        let at = |x: i32, y: i32| -> f32 {
            let xc = x.clamp(0, rw as i32 - 1) as usize;
            let yc = y.clamp(0, rh as i32 - 1) as usize;
            f32::from(luma[yc * rw + xc]) / 255.0
        };
        for &(x, y) in &self.edges {
            {
                let m = at(x, y);
                let (n, s) = (at(x, y - 1), at(x, y + 1));
                let (w, e) = (at(x - 1, y), at(x + 1, y));
                let hi = m.max(n).max(s).max(w).max(e);
                let lo = m.min(n).min(s).min(w).min(e);
                let range = hi - lo;
                let (nw, ne) = (at(x - 1, y - 1), at(x + 1, y - 1));
                let (sw, se) = (at(x - 1, y + 1), at(x + 1, y + 1));
                // Edge orientation from second differences.
                let horizontal = (-2.0 * w + nw + sw).abs()
                    + 2.0 * (-2.0 * m + n + s).abs()
                    + (-2.0 * e + ne + se).abs();
                let vertical = (-2.0 * n + nw + ne).abs()
                    + 2.0 * (-2.0 * m + w + e).abs()
                    + (-2.0 * s + sw + se).abs();
                let is_horizontal = horizontal >= vertical;
                // The two neighbours across the edge; pick the steeper side.
                let (l_neg, l_pos) = if is_horizontal { (n, s) } else { (w, e) };
                let (g_neg, g_pos) = ((l_neg - m).abs(), (l_pos - m).abs());
                let towards_pos = g_pos >= g_neg;
                let (l_across, gradient) = if towards_pos {
                    (l_pos, g_pos)
                } else {
                    (l_neg, g_neg)
                };
                let local_mean = 0.5 * (m + l_across);
                let scaled = 0.25 * gradient;
                // Across (ax, ay) and along (dx, dy) the edge, in pixels.
                let sign = if towards_pos { 1 } else { -1 };
                let (ax, ay, dx, dy) = if is_horizontal {
                    (0, sign, 1, 0)
                } else {
                    (sign, 0, 0, 1)
                };
                let pair = |k: i32| {
                    let (px, py) = (x + k * dx, y + k * dy);
                    0.5 * (at(px, py) + at(px + ax, py + ay))
                };
                let search = |dir: i32| -> (i32, f32) {
                    let mut k = 0;
                    let mut end = local_mean;
                    for step in STEPS {
                        k += dir * step;
                        end = pair(k) - local_mean;
                        if end.abs() >= scaled {
                            break;
                        }
                    }
                    (k.abs(), end)
                };
                let (dist_neg, end_neg) = search(-1);
                let (dist_pos, end_pos) = search(1);
                let (dist, end) = if dist_neg < dist_pos {
                    (dist_neg, end_neg)
                } else {
                    (dist_pos, end_pos)
                };
                let length = (dist_neg + dist_pos) as f32;
                // The end must lie on the other side of the local mean from the pixel.
                let good_end = (end < 0.0) != (m - local_mean < 0.0);
                let edge_blend = if good_end && length > 0.0 {
                    0.5 - dist as f32 / length
                } else {
                    0.0
                };
                // Sub-pixel aliasing: the pixel against its 3×3 low-pass.
                let lowpass = (2.0 * (n + s + w + e) + nw + ne + sw + se) / 12.0;
                let sub = ((lowpass - m).abs() / range).clamp(0.0, 1.0);
                let sub = (-2.0 * sub + 3.0) * sub * sub;
                let sub_blend = sub * sub * SUBPIX;
                let blend = edge_blend.max(sub_blend);
                if blend <= 0.0 {
                    continue;
                }
                let here = ((ry + y as usize) * width + rx + x as usize) * 4;
                let (ox, oy) = (
                    (x + ax).clamp(0, rw as i32 - 1) as usize,
                    (y + ay).clamp(0, rh as i32 - 1) as usize,
                );
                let there = ((ry + oy) * width + rx + ox) * 4;
                let mut px = [0u8; 4];
                for (c, out) in px.iter_mut().enumerate() {
                    let a = f32::from(rgba[here + c]);
                    let b = f32::from(rgba[there + c]);
                    *out = (a + (b - a) * blend).round().clamp(0.0, 255.0) as u8;
                }
                self.writes.push((here, px));
            }
        }
        for (i, px) in &self.writes {
            rgba[*i..*i + 4].copy_from_slice(px);
        }
        self.writes.len()
    }
}

#[cfg(test)]
mod tests {
    use super::{edge_row, Fxaa, EDGE_THRESHOLD, EDGE_THRESHOLD_MIN};

    #[test]
    fn the_byte_edge_test_is_the_thresholds_of_fxaa() {
        // Every (hi, lo) of a pixel and its neighbours: the pixel at hi, one neighbour at
        // lo, the others between.
        let min_range = (EDGE_THRESHOLD_MIN * 255.0).round() as u8;
        let mut mask = [0u8; 1];
        let mut edges = 0;
        for hi in 0..=255u8 {
            for lo in 0..=hi {
                edge_row(&[0, lo, 0], &[lo, hi, lo], &[0, lo, 0], &mut mask);
                let range = hi - lo;
                let want = range >= min_range && f32::from(range) >= f32::from(hi) * EDGE_THRESHOLD;
                assert_eq!(mask[0] != 0, want, "hi {hi} lo {lo}");
                edges += usize::from(want);
            }
        }
        assert!(edges > 0 && edges < 256 * 257 / 2);
    }

    /// A staircase edge (a line of slope 1/4, black below, white above) in a w×h frame.
    fn staircase(w: usize, h: usize) -> Vec<u8> {
        let mut rgba = vec![0u8; w * h * 4];
        for y in 0..h {
            for x in 0..w {
                let white = (y as f64) < 0.25 * x as f64 + 2.0;
                let v = if white { 255 } else { 0 };
                rgba[(y * w + x) * 4..(y * w + x) * 4 + 4].copy_from_slice(&[v, v, v, 255]);
            }
        }
        rgba
    }

    #[test]
    fn flat_regions_are_untouched_and_a_staircase_is_smoothed() {
        let (w, h) = (64, 24);
        let before = staircase(w, h);
        let mut after = before.clone();
        let blended = Fxaa::default().apply(&mut after, w, [0, 0, w, h]);
        assert!(blended > 0, "no pixel of the staircase was blended");
        // Intermediate grey levels appear only next to the edge.
        let mut grey = 0;
        for y in 0..h {
            for x in 0..w {
                let v = after[(y * w + x) * 4];
                let edge_y = 0.25 * x as f64 + 2.0;
                if v != 0 && v != 255 {
                    grey += 1;
                    assert!(
                        (y as f64 - edge_y).abs() <= 2.0,
                        "grey pixel ({x}, {y}) far from the edge at y = {edge_y}"
                    );
                }
            }
        }
        assert!(
            grey >= w / 2,
            "only {grey} intermediate pixels along the edge"
        );
        // Alpha is kept and the pass is deterministic.
        assert!(after.chunks_exact(4).all(|p| p[3] == 255));
        let mut again = before.clone();
        Fxaa::default().apply(&mut again, w, [0, 0, w, h]);
        assert_eq!(after, again);
        // A flat frame is left alone.
        let mut flat = vec![90u8; w * h * 4];
        assert_eq!(Fxaa::default().apply(&mut flat, w, [0, 0, w, h]), 0);
    }

    #[test]
    fn nothing_outside_the_rectangle_changes() {
        let (w, h) = (64, 24);
        let before = staircase(w, h);
        let mut after = before.clone();
        Fxaa::default().apply(&mut after, w, [16, 4, 32, 16]);
        for y in 0..h {
            for x in 0..w {
                let inside = (16..48).contains(&x) && (4..20).contains(&y);
                let i = (y * w + x) * 4;
                if !inside {
                    assert_eq!(before[i..i + 4], after[i..i + 4], "({x}, {y}) changed");
                }
            }
        }
        assert_ne!(before, after);
    }
}
