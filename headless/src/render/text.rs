//! Text on the frames (HUD, labels, the strip chart's axes) from a real font: Noto Sans
//! (SIL OFL), embedded by the `notosans` crate and rasterised by ab_glyph — the same font
//! and rasteriser as the plots (`plots::figure`), so no system font is looked for.
//! Glyphs are blended by their coverage, so the text is anti-aliased like the frame.

use std::sync::OnceLock;

use ab_glyph::{point, Font, FontRef, PxScale, ScaleFont};

/// The font, parsed once.
fn font() -> Option<&'static FontRef<'static>> {
    static FONT: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(notosans::REGULAR_TTF).ok())
        .as_ref()
}

/// Width in pixels of `text` at `size_px` (the font's em size).
pub fn width(text: &str, size_px: f32) -> usize {
    let Some(f) = font() else { return 0 };
    let s = f.as_scaled(PxScale::from(size_px));
    let mut w = 0.0;
    let mut prev = None;
    for c in text.chars() {
        let g = s.glyph_id(c);
        if let Some(p) = prev {
            w += s.kern(p, g);
        }
        w += s.h_advance(g);
        prev = Some(g);
    }
    w.ceil() as usize
}

/// Height of a line at `size_px` (ascent − descent + line gap), pixels.
pub fn line_height(size_px: f32) -> usize {
    font().map_or(size_px as usize, |f| {
        let s = f.as_scaled(PxScale::from(size_px));
        (s.ascent() - s.descent() + s.line_gap()).ceil() as usize
    })
}

/// Draws `text` with its top-left corner at (x, y) pixels of an RGBA image `width` ×
/// `height` (top row first), blending `color` by each pixel's coverage; clipped.
#[allow(clippy::too_many_arguments)]
pub fn draw(
    rgba: &mut [u8],
    width: usize,
    height: usize,
    x: f32,
    y: f32,
    size_px: f32,
    color: [u8; 3],
    text: &str,
) {
    let Some(f) = font() else { return };
    let s = f.as_scaled(PxScale::from(size_px));
    let baseline = y + s.ascent();
    let mut pen = x;
    let mut prev = None;
    for c in text.chars() {
        let id = s.glyph_id(c);
        if let Some(p) = prev {
            pen += s.kern(p, id);
        }
        let glyph = id.with_scale_and_position(PxScale::from(size_px), point(pen, baseline));
        pen += s.h_advance(id);
        prev = Some(id);
        let Some(outline) = f.outline_glyph(glyph) else {
            continue;
        };
        let b = outline.px_bounds();
        outline.draw(|gx, gy, coverage| {
            let px = b.min.x as i64 + i64::from(gx);
            let py = b.min.y as i64 + i64::from(gy);
            if px < 0 || py < 0 || px as usize >= width || py as usize >= height {
                return;
            }
            let o = (py as usize * width + px as usize) * 4;
            let a = coverage.clamp(0.0, 1.0);
            for (k, c) in color.iter().enumerate() {
                let d = f32::from(rgba[o + k]);
                rgba[o + k] = (d + (f32::from(*c) - d) * a).round() as u8;
            }
        });
    }
}

/// Darkens a rectangle (a backdrop for text), clipped to the image.
pub fn shade_rect(rgba: &mut [u8], width: usize, height: usize, rect: [usize; 4]) {
    let [x0, y0, w, h] = rect;
    for y in y0..(y0 + h).min(height) {
        for x in x0..(x0 + w).min(width) {
            let o = (y * width + x) * 4;
            for c in &mut rgba[o..o + 3] {
                *c = (u16::from(*c) * 2 / 5) as u8;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_drawn_with_intermediate_coverage_and_its_width_grows() {
        assert!(font().is_some(), "the embedded Noto Sans does not parse");
        let (w, h) = (200, 40);
        let mut rgba = vec![0u8; w * h * 4];
        draw(&mut rgba, w, h, 2.0, 2.0, 20.0, [255, 255, 255], "P 12.5 W");
        let lit: Vec<u8> = rgba
            .chunks_exact(4)
            .map(|p| p[0])
            .filter(|&v| v > 0)
            .collect();
        assert!(lit.len() > 50, "{} pixels drawn", lit.len());
        assert!(
            lit.iter().any(|&v| v < 255),
            "no anti-aliased (partial) pixel"
        );
        assert!(width("N·m", 20.0) > width("N", 20.0));
        assert!(width("ab", 40.0) > width("ab", 20.0));
        assert!(line_height(20.0) >= 20);
    }
}
