//! Pens, colours and primitive shapes on a pixmap (pixel coordinates, y down).
//!
//! Thin wrappers over tiny-skia that skip silently what cannot be drawn (empty or non-finite
//! paths), so callers never have to handle an error for a shape that is simply not visible.

use tiny_skia::{
    Color, FillRule, LineCap, LineJoin, Paint, Path, PathBuilder, Pixmap, Rect, Shader, Stroke,
    StrokeDash, Transform,
};

use super::{PxRect, Rgba};

/// Opaque white.
pub const WHITE: Rgba = [255, 255, 255, 255];
/// Opaque black.
pub const BLACK: Rgba = [0, 0, 0, 255];
/// Body text.
pub const TEXT: Rgba = [34, 34, 34, 255];
/// Secondary text (tick labels, notes).
pub const TEXT_MUTED: Rgba = [90, 90, 90, 255];
/// Axis lines and tick marks.
pub const AXIS: Rgba = [70, 70, 70, 255];
/// Grid lines behind data.
pub const GRID: Rgba = [228, 228, 228, 255];
/// Neutral grey fill (unknown cells, obstacles).
pub const GREY: Rgba = [190, 190, 190, 255];
/// Light grey fill.
pub const LIGHT_GREY: Rgba = [232, 232, 232, 255];
/// Accent blue (main data series).
pub const BLUE: Rgba = [31, 119, 180, 255];
/// Accent red (thresholds, highlights).
pub const RED: Rgba = [214, 39, 40, 255];
/// Accent orange.
pub const ORANGE: Rgba = [255, 127, 14, 255];
/// Accent green.
pub const GREEN: Rgba = [44, 160, 44, 255];

/// Ten distinct series colours (Tableau 10), in order.
pub const SERIES: [Rgba; 10] = [
    [31, 119, 180, 255],
    [255, 127, 14, 255],
    [44, 160, 44, 255],
    [214, 39, 40, 255],
    [148, 103, 189, 255],
    [140, 86, 75, 255],
    [227, 119, 194, 255],
    [127, 127, 127, 255],
    [188, 189, 34, 255],
    [23, 190, 207, 255],
];

/// The tiny-skia colour for straight RGBA bytes.
pub fn color(c: Rgba) -> Color {
    Color::from_rgba8(c[0], c[1], c[2], c[3])
}

/// The same colour with another alpha.
pub fn with_alpha(c: Rgba, alpha: u8) -> Rgba {
    [c[0], c[1], c[2], alpha]
}

/// Linear interpolation between two colours (`t` clamped to 0..=1).
pub fn mix(a: Rgba, b: Rgba, t: f64) -> Rgba {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let ch = |i: usize| (f64::from(a[i]) + (f64::from(b[i]) - f64::from(a[i])) * t).round() as u8;
    [ch(0), ch(1), ch(2), ch(3)]
}

/// Perceived brightness 0..=1 (Rec. 601 luma), used to pick dark or light text on a fill.
pub fn luma(c: Rgba) -> f64 {
    (0.299 * f64::from(c[0]) + 0.587 * f64::from(c[1]) + 0.114 * f64::from(c[2])) / 255.0
}

/// A solid paint, anti-aliased.
pub fn paint(c: Rgba) -> Paint<'static> {
    Paint {
        shader: Shader::SolidColor(color(c)),
        anti_alias: true,
        ..Paint::default()
    }
}

/// Line dash pattern.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dash {
    /// Continuous line.
    Solid,
    /// Long dashes.
    Dashed,
    /// Dots.
    Dotted,
}

/// How to stroke a line: colour, width in pixels and dash pattern.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pen {
    /// Stroke colour.
    pub color: Rgba,
    /// Stroke width in pixels.
    pub width: f32,
    /// Dash pattern.
    pub dash: Dash,
}

impl Pen {
    /// A solid pen.
    pub const fn solid(color: Rgba, width: f32) -> Self {
        Self {
            color,
            width,
            dash: Dash::Solid,
        }
    }

    /// A dashed pen.
    pub const fn dashed(color: Rgba, width: f32) -> Self {
        Self {
            color,
            width,
            dash: Dash::Dashed,
        }
    }

    /// A dotted pen.
    pub const fn dotted(color: Rgba, width: f32) -> Self {
        Self {
            color,
            width,
            dash: Dash::Dotted,
        }
    }

    /// The tiny-skia stroke for this pen.
    pub fn stroke(&self) -> Stroke {
        let w = self.width.max(0.1);
        let (dash, cap) = match self.dash {
            Dash::Solid => (None, LineCap::Butt),
            Dash::Dashed => (
                StrokeDash::new(vec![(3.5 * w).max(5.0), (2.5 * w).max(4.0)], 0.0),
                LineCap::Butt,
            ),
            Dash::Dotted => (
                StrokeDash::new(vec![0.01, 2.2 * w + 1.0], 0.0),
                LineCap::Round,
            ),
        };
        Stroke {
            width: w,
            line_cap: cap,
            line_join: LineJoin::Round,
            dash,
            ..Stroke::default()
        }
    }
}

/// Marker shapes for scatter points and series markers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarkerShape {
    /// Filled disc.
    Circle,
    /// Filled square.
    Square,
    /// Filled diamond.
    Diamond,
    /// Filled triangle pointing up.
    Triangle,
}

/// A marker: shape, size (diameter in pixels), fill and outline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Marker {
    /// Shape.
    pub shape: MarkerShape,
    /// Diameter (or side) in pixels.
    pub size_px: f32,
    /// Fill colour.
    pub fill: Rgba,
    /// Outline colour (drawn 1 px wide; use alpha 0 for none).
    pub outline: Rgba,
}

impl Marker {
    /// A filled circle of the given diameter with a white outline.
    pub const fn circle(fill: Rgba, size_px: f32) -> Self {
        Self {
            shape: MarkerShape::Circle,
            size_px,
            fill,
            outline: WHITE,
        }
    }
}

fn finite(x: f32, y: f32) -> bool {
    x.is_finite() && y.is_finite()
}

/// Fills a rectangle.
pub fn fill_rect(pixmap: &mut Pixmap, r: PxRect, c: Rgba) {
    if let Some(rect) = Rect::from_xywh(r.x, r.y, r.w, r.h) {
        pixmap.fill_rect(rect, &paint(c), Transform::identity(), None);
    }
}

/// Fills a rectangle without anti-aliasing, snapped to whole pixels (crisp heatmap cells).
pub fn fill_rect_crisp(pixmap: &mut Pixmap, r: PxRect, c: Rgba) {
    let (x0, y0) = (r.x.round(), r.y.round());
    let (x1, y1) = (r.right().round(), r.bottom().round());
    if let Some(rect) = Rect::from_ltrb(x0, y0, x1, y1) {
        let mut p = paint(c);
        p.anti_alias = false;
        pixmap.fill_rect(rect, &p, Transform::identity(), None);
    }
}

/// Strokes a rectangle's outline (the stroke is centred on the edges).
pub fn stroke_rect(pixmap: &mut Pixmap, r: PxRect, pen: Pen) {
    if let Some(rect) = Rect::from_xywh(r.x, r.y, r.w, r.h) {
        let path = PathBuilder::from_rect(rect);
        pixmap.stroke_path(
            &path,
            &paint(pen.color),
            &pen.stroke(),
            Transform::identity(),
            None,
        );
    }
}

/// A straight line segment.
pub fn line(pixmap: &mut Pixmap, x0: f32, y0: f32, x1: f32, y1: f32, pen: Pen) {
    if !finite(x0, y0) || !finite(x1, y1) {
        return;
    }
    let mut pb = PathBuilder::new();
    pb.move_to(x0, y0);
    pb.line_to(x1, y1);
    stroke_builder(pixmap, pb, pen);
}

/// A polyline through the points; non-finite points break the line into separate runs.
pub fn polyline(pixmap: &mut Pixmap, points: &[(f32, f32)], pen: Pen) {
    let mut pb = PathBuilder::with_capacity(points.len(), points.len());
    let mut pen_down = false;
    for &(x, y) in points {
        if !finite(x, y) {
            pen_down = false;
            continue;
        }
        if pen_down {
            pb.line_to(x, y);
        } else {
            pb.move_to(x, y);
            pen_down = true;
        }
    }
    stroke_builder(pixmap, pb, pen);
}

/// Strokes whatever a path builder holds (nothing happens for an empty builder).
pub fn stroke_builder(pixmap: &mut Pixmap, pb: PathBuilder, pen: Pen) {
    if let Some(path) = pb.finish() {
        stroke_path(pixmap, &path, pen);
    }
}

/// Strokes a path.
pub fn stroke_path(pixmap: &mut Pixmap, path: &Path, pen: Pen) {
    pixmap.stroke_path(
        path,
        &paint(pen.color),
        &pen.stroke(),
        Transform::identity(),
        None,
    );
}

/// Fills a path (non-zero winding).
pub fn fill_path(pixmap: &mut Pixmap, path: &Path, c: Rgba) {
    pixmap.fill_path(
        path,
        &paint(c),
        FillRule::Winding,
        Transform::identity(),
        None,
    );
}

/// The closed polygon path through the points (`None` if fewer than 3 finite points).
pub fn polygon_path(points: &[(f32, f32)]) -> Option<Path> {
    let mut pb = PathBuilder::with_capacity(points.len() + 1, points.len());
    let mut n = 0;
    for &(x, y) in points.iter().filter(|p| finite(p.0, p.1)) {
        if n == 0 {
            pb.move_to(x, y);
        } else {
            pb.line_to(x, y);
        }
        n += 1;
    }
    if n < 3 {
        return None;
    }
    pb.close();
    pb.finish()
}

/// A polygon with an optional fill and an optional outline.
pub fn polygon(
    pixmap: &mut Pixmap,
    points: &[(f32, f32)],
    fill: Option<Rgba>,
    outline: Option<Pen>,
) {
    if let Some(path) = polygon_path(points) {
        if let Some(c) = fill {
            fill_path(pixmap, &path, c);
        }
        if let Some(pen) = outline {
            stroke_path(pixmap, &path, pen);
        }
    }
}

/// A circle with an optional fill and an optional outline.
pub fn circle(
    pixmap: &mut Pixmap,
    cx: f32,
    cy: f32,
    r: f32,
    fill: Option<Rgba>,
    outline: Option<Pen>,
) {
    if !finite(cx, cy) || r.is_nan() || r <= 0.0 {
        return;
    }
    if let Some(path) = PathBuilder::from_circle(cx, cy, r) {
        if let Some(c) = fill {
            fill_path(pixmap, &path, c);
        }
        if let Some(pen) = outline {
            stroke_path(pixmap, &path, pen);
        }
    }
}

/// Draws a marker centred on a point.
pub fn marker(pixmap: &mut Pixmap, cx: f32, cy: f32, m: Marker) {
    if !finite(cx, cy) {
        return;
    }
    let r = 0.5 * m.size_px.max(1.0);
    let outline = (m.outline[3] > 0).then_some(Pen::solid(m.outline, 1.0));
    match m.shape {
        MarkerShape::Circle => circle(pixmap, cx, cy, r, Some(m.fill), outline),
        MarkerShape::Square => {
            let s = r * 0.9;
            let pts = [
                (cx - s, cy - s),
                (cx + s, cy - s),
                (cx + s, cy + s),
                (cx - s, cy + s),
            ];
            polygon(pixmap, &pts, Some(m.fill), outline);
        }
        MarkerShape::Diamond => {
            let s = r * 1.2;
            let pts = [(cx, cy - s), (cx + s, cy), (cx, cy + s), (cx - s, cy)];
            polygon(pixmap, &pts, Some(m.fill), outline);
        }
        MarkerShape::Triangle => {
            let s = r * 1.15;
            let pts = [
                (cx, cy - s),
                (cx + s * 0.95, cy + s * 0.7),
                (cx - s * 0.95, cy + s * 0.7),
            ];
            polygon(pixmap, &pts, Some(m.fill), outline);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{new_pixmap, RenderError};

    #[test]
    fn mix_and_alpha() {
        assert_eq!(mix(BLACK, WHITE, 0.5), [128, 128, 128, 255]);
        assert_eq!(mix(BLACK, WHITE, 7.0), WHITE);
        assert_eq!(mix(BLACK, WHITE, f64::NAN), BLACK);
        assert_eq!(with_alpha(RED, 9)[3], 9);
        assert!(luma(WHITE) > 0.99 && luma(BLACK) < 0.01);
    }

    #[test]
    fn shapes_with_bad_coordinates_draw_nothing() -> Result<(), RenderError> {
        let mut pm = new_pixmap(20, 20, WHITE)?;
        let before = pm.clone();
        line(&mut pm, f32::NAN, 0.0, 5.0, 5.0, Pen::solid(BLACK, 2.0));
        polyline(&mut pm, &[(1.0, 1.0)], Pen::solid(BLACK, 2.0));
        polygon(&mut pm, &[(1.0, 1.0), (5.0, 5.0)], Some(BLACK), None);
        circle(&mut pm, 5.0, 5.0, 0.0, Some(BLACK), None);
        assert_eq!(pm, before);
        circle(&mut pm, 10.0, 10.0, 4.0, Some(BLACK), None);
        assert_ne!(pm, before);
        Ok(())
    }
}
