//! Text in figures: the bundled DejaVu Sans subset (`core/assets/`), rasterised with fontdue and
//! alpha-blended into a pixmap, horizontally or rotated 90° for y-axis labels.
//!
//! The font covers printable ASCII plus `° ± · × θ λ σ − – ≤ ≥`; other characters are drawn as
//! the font's empty box. A text position is an anchor point (see [`Anchor`]) in pixels; the
//! vertical extent of a line is the font's ascent to descent, so labels of different text line
//! up. All functions are infallible: if the font could not be parsed (it is compiled in, so this
//! does not happen) text is simply not drawn.

use std::sync::OnceLock;

use fontdue::{Font, FontSettings};
use tiny_skia::{Pixmap, PixmapPaint, Transform};

use super::{PxRect, Rgba};

/// The bundled font file (DejaVu Sans subset; licence in `core/assets/LICENSE-DejaVu.txt`).
pub static FONT_TTF: &[u8] = include_bytes!("../../assets/DejaVuSans-subset.ttf");

/// The parsed bundled font, built on first use.
pub fn font() -> Option<&'static Font> {
    static FONT: OnceLock<Option<Font>> = OnceLock::new();
    FONT.get_or_init(|| Font::from_bytes(FONT_TTF, FontSettings::default()).ok())
        .as_ref()
}

/// Which point of the text's box `(x, y)` refers to.
///
/// The box spans the advance width horizontally and the font's ascent to descent vertically;
/// the `Baseline*` anchors put `y` on the baseline instead.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Anchor {
    /// Top-left corner.
    TopLeft,
    /// Middle of the top edge.
    Top,
    /// Top-right corner.
    TopRight,
    /// Middle of the left edge.
    Left,
    /// Centre.
    Center,
    /// Middle of the right edge.
    Right,
    /// Bottom-left corner.
    BottomLeft,
    /// Middle of the bottom edge.
    Bottom,
    /// Bottom-right corner.
    BottomRight,
    /// Left end of the baseline.
    BaselineLeft,
    /// Middle of the baseline.
    Baseline,
    /// Right end of the baseline.
    BaselineRight,
}

impl Anchor {
    /// Horizontal position of the anchor as a fraction of the width (0 left, 1 right).
    fn h_fraction(self) -> f32 {
        match self {
            Anchor::TopLeft | Anchor::Left | Anchor::BottomLeft | Anchor::BaselineLeft => 0.0,
            Anchor::Top | Anchor::Center | Anchor::Bottom | Anchor::Baseline => 0.5,
            Anchor::TopRight | Anchor::Right | Anchor::BottomRight | Anchor::BaselineRight => 1.0,
        }
    }

    /// Distance from the top of the line box down to the anchor.
    fn v_offset(self, ascent: f32, descent: f32) -> f32 {
        match self {
            Anchor::TopLeft | Anchor::Top | Anchor::TopRight => 0.0,
            Anchor::Left | Anchor::Center | Anchor::Right => 0.5 * (ascent + descent),
            Anchor::BottomLeft | Anchor::Bottom | Anchor::BottomRight => ascent + descent,
            Anchor::BaselineLeft | Anchor::Baseline | Anchor::BaselineRight => ascent,
        }
    }
}

/// Whether a font size can be rasterised.
fn usable_size(size_px: f32) -> bool {
    size_px > 0.0 && size_px.is_finite()
}

/// Ascent and descent (both positive, in pixels) at a size.
fn vertical_metrics(size_px: f32) -> (f32, f32) {
    match font().and_then(|f| f.horizontal_line_metrics(size_px)) {
        Some(m) => (m.ascent, -m.descent),
        None => (0.93 * size_px, 0.24 * size_px),
    }
}

/// Height of a line box (ascent + descent) at a size.
pub fn line_height(size_px: f32) -> f32 {
    let (a, d) = vertical_metrics(size_px);
    a + d
}

/// Advance width of a single line of text at a size, kerning included.
pub fn text_width(text: &str, size_px: f32) -> f32 {
    let Some(font) = font() else {
        return 0.0;
    };
    if !usable_size(size_px) {
        return 0.0;
    }
    let mut width = 0.0;
    let mut prev: Option<u16> = None;
    for ch in text.chars() {
        let idx = font.lookup_glyph_index(ch);
        if let Some(p) = prev {
            width += font.horizontal_kern_indexed(p, idx, size_px).unwrap_or(0.0);
        }
        width += font.metrics_indexed(idx, size_px).advance_width;
        prev = Some(idx);
    }
    width
}

/// The largest size not above `size_px` (and not below `min_px`) at which `text` fits in
/// `max_width_px`.
pub fn fit_size(text: &str, size_px: f32, max_width_px: f32, min_px: f32) -> f32 {
    let w = text_width(text, size_px);
    if w <= max_width_px || w <= 0.0 {
        return size_px;
    }
    (size_px * max_width_px / w).max(min_px).min(size_px)
}

/// The box a line of text would occupy if drawn with [`draw_text`].
pub fn text_box(text: &str, x: f32, y: f32, size_px: f32, anchor: Anchor) -> PxRect {
    let (ascent, descent) = vertical_metrics(size_px);
    let w = text_width(text, size_px);
    PxRect::new(
        x - anchor.h_fraction() * w,
        y - anchor.v_offset(ascent, descent),
        w,
        ascent + descent,
    )
}

/// Draws one line of text with its `anchor` at `(x, y)` and returns the box it occupies.
///
/// Glyph coverage is alpha-blended (source-over) with `color`, including its alpha.
pub fn draw_text(
    pixmap: &mut Pixmap,
    text: &str,
    x: f32,
    y: f32,
    size_px: f32,
    color: Rgba,
    anchor: Anchor,
) -> PxRect {
    let bbox = text_box(text, x, y, size_px, anchor);
    let Some(font) = font() else {
        return bbox;
    };
    if !usable_size(size_px) || !x.is_finite() || !y.is_finite() || color[3] == 0 {
        return bbox;
    }
    let (ascent, _) = vertical_metrics(size_px);
    let baseline = (bbox.y + ascent).round() as i32;
    let mut pen = bbox.x;
    let mut prev: Option<u16> = None;
    for ch in text.chars() {
        let idx = font.lookup_glyph_index(ch);
        if let Some(p) = prev {
            pen += font.horizontal_kern_indexed(p, idx, size_px).unwrap_or(0.0);
        }
        let (m, coverage) = font.rasterize_indexed(idx, size_px);
        let gx = pen.round() as i32 + m.xmin;
        let gy = baseline - m.height as i32 - m.ymin;
        blend_coverage(pixmap, gx, gy, m.width, m.height, &coverage, color);
        pen += m.advance_width;
        prev = Some(idx);
    }
    bbox
}

/// Draws text with a 1 px halo of `halo` around the glyphs, so it stays readable over lines and
/// fills (scale bar and region labels on the world view).
#[allow(clippy::too_many_arguments)]
pub fn draw_text_halo(
    pixmap: &mut Pixmap,
    text: &str,
    x: f32,
    y: f32,
    size_px: f32,
    color: Rgba,
    halo: Rgba,
    anchor: Anchor,
) -> PxRect {
    const OFFSETS: [(f32, f32); 8] = [
        (-1.0, -1.0),
        (0.0, -1.0),
        (1.0, -1.0),
        (-1.0, 0.0),
        (1.0, 0.0),
        (-1.0, 1.0),
        (0.0, 1.0),
        (1.0, 1.0),
    ];
    for (dx, dy) in OFFSETS {
        draw_text(pixmap, text, x + dx, y + dy, size_px, halo, anchor);
    }
    draw_text(pixmap, text, x, y, size_px, color, anchor)
}

/// Draws one line of text rotated 90° counter-clockwise (reading bottom to top, as on a y-axis
/// label) and returns the box it occupies on the pixmap.
///
/// `anchor` refers to the text's own (unrotated) box, so `Anchor::Center` centres the label on
/// `(x, y)` and `Anchor::Bottom` puts the middle of the text's baseline side at `(x, y)`.
pub fn draw_text_rotated(
    pixmap: &mut Pixmap,
    text: &str,
    x: f32,
    y: f32,
    size_px: f32,
    color: Rgba,
    anchor: Anchor,
) -> PxRect {
    const PAD: f32 = 2.0;
    let (ascent, descent) = vertical_metrics(size_px);
    let w = text_width(text, size_px);
    let lh = ascent + descent;
    let ax = (PAD + anchor.h_fraction() * w).round();
    let ay = (PAD + anchor.v_offset(ascent, descent)).round();
    // Rotation by -90° in y-down pixels maps a text-frame offset (u, v) to (v, -u).
    let (u0, u1) = (PAD - ax, PAD + w - ax);
    let (v0, v1) = (PAD - ay, PAD + lh - ay);
    let (xr, yr) = (x.round(), y.round());
    let bbox = PxRect::new(xr + v0, yr - u1, v1 - v0, u1 - u0);
    if !usable_size(size_px) || !x.is_finite() || !y.is_finite() || text.is_empty() {
        return bbox;
    }
    let tw = (w + 2.0 * PAD).ceil().max(1.0) as u32;
    let th = (lh + 2.0 * PAD).ceil().max(1.0) as u32;
    let Some(mut tmp) = Pixmap::new(tw, th) else {
        return bbox;
    };
    draw_text(&mut tmp, text, PAD, PAD, size_px, color, Anchor::TopLeft);
    let transform = Transform::from_translate(xr, yr)
        .pre_rotate(-90.0)
        .pre_translate(-ax, -ay);
    pixmap.draw_pixmap(0, 0, tmp.as_ref(), &PixmapPaint::default(), transform, None);
    bbox
}

/// Source-over blend of a glyph coverage bitmap (row-major, top-left first) at `(gx, gy)`.
fn blend_coverage(
    pixmap: &mut Pixmap,
    gx: i32,
    gy: i32,
    w: usize,
    h: usize,
    coverage: &[u8],
    color: Rgba,
) {
    let pw = pixmap.width() as i64;
    let ph = pixmap.height() as i64;
    let data = pixmap.data_mut();
    for row in 0..h {
        let py = i64::from(gy) + row as i64;
        if py < 0 || py >= ph {
            continue;
        }
        for col in 0..w {
            let px = i64::from(gx) + col as i64;
            if px < 0 || px >= pw {
                continue;
            }
            let c = u32::from(coverage.get(row * w + col).copied().unwrap_or(0));
            let a = (c * u32::from(color[3]) + 127) / 255;
            if a == 0 {
                continue;
            }
            let inv = 255 - a;
            let i = ((py * pw + px) * 4) as usize;
            let Some(dst) = data.get_mut(i..i + 4) else {
                continue;
            };
            // Premultiplied source-over; each colour channel stays <= alpha.
            for k in 0..3 {
                let s = (u32::from(color[k]) * a + 127) / 255;
                dst[k] = (s + (u32::from(dst[k]) * inv + 127) / 255) as u8;
            }
            dst[3] = (a + (u32::from(dst[3]) * inv + 127) / 255) as u8;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::draw::{BLACK, WHITE};
    use crate::render::{new_pixmap, RenderError};

    /// Pixels darker than this (on a white background) count as ink.
    fn is_ink(pm: &Pixmap, x: u32, y: u32) -> bool {
        pm.pixel(x, y).map(|p| p.red() < 160).unwrap_or(false)
    }

    fn ink_count_in(pm: &Pixmap, r: PxRect) -> usize {
        let mut n = 0;
        for y in 0..pm.height() {
            for x in 0..pm.width() {
                if r.contains(x as f32 + 0.5, y as f32 + 0.5) && is_ink(pm, x, y) {
                    n += 1;
                }
            }
        }
        n
    }

    #[test]
    fn font_parses_and_has_the_extra_glyphs() {
        let f = font();
        assert!(f.is_some());
        if let Some(f) = f {
            for ch in "°±λ≥≤·×θσ−AZaz09%".chars() {
                assert!(f.has_glyph(ch), "missing glyph {ch:?}");
            }
        }
    }

    #[test]
    fn width_grows_with_text_and_size() {
        let a = text_width("PC", 12.0);
        let b = text_width("PC 10", 12.0);
        let c = text_width("PC 10", 24.0);
        assert!(a > 5.0 && b > a);
        assert!((c - 2.0 * b).abs() < 1.5, "{c} vs {b}");
        assert_eq!(text_width("", 12.0), 0.0);
        assert!(fit_size("a long label here", 14.0, 40.0, 6.0) < 14.0);
    }

    #[test]
    fn text_inks_inside_its_box_and_nowhere_else() -> Result<(), RenderError> {
        let mut pm = new_pixmap(200, 60, WHITE)?;
        let bbox = draw_text(
            &mut pm,
            "Hg 80% θ",
            100.0,
            30.0,
            20.0,
            BLACK,
            Anchor::Center,
        );
        assert!((bbox.center().0 - 100.0).abs() < 0.5 && (bbox.center().1 - 30.0).abs() < 0.5);
        let inside = ink_count_in(&pm, bbox.inset(-1.0, -1.0, -1.0, -1.0));
        let total = ink_count_in(&pm, PxRect::of_pixmap(&pm));
        assert!(inside > 80, "only {inside} ink pixels");
        assert_eq!(inside, total, "ink outside the text box");
        Ok(())
    }

    #[test]
    fn rotated_text_is_tall_and_inside_its_box() -> Result<(), RenderError> {
        let mut pm = new_pixmap(60, 200, WHITE)?;
        let bbox = draw_text_rotated(
            &mut pm,
            "range (cm)",
            30.0,
            100.0,
            16.0,
            BLACK,
            Anchor::Center,
        );
        assert!(bbox.h > 2.0 * bbox.w, "{bbox:?}");
        let inside = ink_count_in(&pm, bbox.inset(-1.0, -1.0, -1.0, -1.0));
        let total = ink_count_in(&pm, PxRect::of_pixmap(&pm));
        assert!(inside > 60, "only {inside} ink pixels");
        assert_eq!(inside, total);
        // The ink really is spread vertically.
        let top_half = ink_count_in(&pm, PxRect::new(0.0, 0.0, 60.0, 100.0));
        assert!(top_half > 20 && total - top_half > 20);
        Ok(())
    }

    #[test]
    fn anchors_move_the_box() {
        let tl = text_box("abc", 50.0, 50.0, 12.0, Anchor::TopLeft);
        let br = text_box("abc", 50.0, 50.0, 12.0, Anchor::BottomRight);
        let bl = text_box("abc", 50.0, 50.0, 12.0, Anchor::BaselineLeft);
        assert_eq!((tl.x, tl.y), (50.0, 50.0));
        assert!((br.right() - 50.0).abs() < 1e-4 && (br.bottom() - 50.0).abs() < 1e-4);
        assert!(bl.y < 50.0 && bl.bottom() > 50.0);
    }
}
