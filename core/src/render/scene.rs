//! The world view: walls, regions, the robot, sonar cones, trajectories, and the paper's Fig. 7.
//!
//! A [`View`] maps the world frame (centimetres, x right, y up, headings counter-clockwise from
//! +x) to pixels (x right, y down). The drawing functions take plain geometry (`DVec2` points,
//! `(position, heading_rad)` poses, polylines as `Vec<DVec2>`) so this module does not depend on
//! the world or dataset types. They are used every frame in the browser, so each builds at most a
//! few paths and draws them in one call per colour.

use tiny_skia::{FillRule, LineCap, LineJoin, PathBuilder, Pixmap, PixmapPaint, Stroke, Transform};

use super::draw::{self, Pen};
use super::plot::{self, Canvas};
use super::text::{self, Anchor};
use super::{new_pixmap, PxRect, RenderError, Rgba};
use crate::geom::DVec2;

/// Maps world centimetres (y up) to pixels (y down) for a pixmap of a given size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// World point shown at the centre of the image.
    pub center_cm: DVec2,
    /// Scale: centimetres per pixel.
    pub cm_per_px: f64,
    /// Image width in pixels.
    pub width_px: u32,
    /// Image height in pixels.
    pub height_px: u32,
}

impl View {
    /// The view that shows the box `bounds_min..bounds_max` as large as possible inside a
    /// `width_px × height_px` image, keeping `margin_px` free on every side and the aspect ratio.
    pub fn fit(
        bounds_min: DVec2,
        bounds_max: DVec2,
        width_px: u32,
        height_px: u32,
        margin_px: f64,
    ) -> Self {
        let ok = bounds_min.is_finite() && bounds_max.is_finite();
        let (lo, hi) = if ok {
            (bounds_min.min(bounds_max), bounds_min.max(bounds_max))
        } else {
            (DVec2::splat(-100.0), DVec2::splat(100.0))
        };
        let span = (hi - lo).max(DVec2::splat(1.0));
        let margin = if margin_px.is_finite() {
            margin_px.max(0.0)
        } else {
            0.0
        };
        let avail_w = (f64::from(width_px) - 2.0 * margin).max(1.0);
        let avail_h = (f64::from(height_px) - 2.0 * margin).max(1.0);
        Self {
            center_cm: 0.5 * (lo + hi),
            cm_per_px: (span.x / avail_w).max(span.y / avail_h),
            width_px,
            height_px,
        }
    }

    /// Pixel position (x right, y down) of a world point.
    pub fn world_to_px(&self, p_in_world: DVec2) -> DVec2 {
        let s = self.scale();
        DVec2::new(
            0.5 * f64::from(self.width_px) + (p_in_world.x - self.center_cm.x) / s,
            0.5 * f64::from(self.height_px) - (p_in_world.y - self.center_cm.y) / s,
        )
    }

    /// World point under a pixel position.
    pub fn px_to_world(&self, p_px: DVec2) -> DVec2 {
        let s = self.scale();
        DVec2::new(
            self.center_cm.x + (p_px.x - 0.5 * f64::from(self.width_px)) * s,
            self.center_cm.y - (p_px.y - 0.5 * f64::from(self.height_px)) * s,
        )
    }

    /// Zooms by `factor` (> 1 zooms in; the scale stays within 0.05 to 500 cm per pixel),
    /// keeping the world point under pixel `anchor_px` in place. A factor that is not a positive
    /// number does nothing.
    pub fn zoom_at(&mut self, factor: f64, anchor_px: DVec2) {
        if !(factor.is_finite() && factor > 0.0) {
            return;
        }
        let anchor = self.px_to_world(anchor_px);
        self.cm_per_px = (self.cm_per_px / factor).clamp(0.05, 500.0);
        let moved = self.px_to_world(anchor_px);
        self.center_cm += anchor - moved;
    }

    /// Moves the picture by `(dx, dy)` pixels (a drag).
    pub fn pan_px(&mut self, dx_px: f64, dy_px: f64) {
        let s = self.cm_per_px;
        self.center_cm.x -= dx_px * s;
        self.center_cm.y += dy_px * s;
    }

    /// A world length in pixels.
    pub fn len_px(&self, length_cm: f64) -> f32 {
        (length_cm / self.scale()) as f32
    }

    /// The scale, guarded against zero or non-finite values.
    fn scale(&self) -> f64 {
        if self.cm_per_px.is_finite() && self.cm_per_px > 0.0 {
            self.cm_per_px
        } else {
            1.0
        }
    }

    /// A world point as `f32` pixels for tiny-skia.
    fn pt(&self, p_in_world: DVec2) -> (f32, f32) {
        let q = self.world_to_px(p_in_world);
        (q.x as f32, q.y as f32)
    }
}

/// A builder reused across shapes: `finish` consumes it, `Path::clear` gives it back.
fn recycle(path: Option<tiny_skia::Path>) -> PathBuilder {
    path.map(tiny_skia::Path::clear).unwrap_or_default()
}

fn add_polyline(pb: &mut PathBuilder, view: &View, points: &[DVec2], close: bool) -> usize {
    let mut n = 0;
    for p in points.iter().filter(|p| p.is_finite()) {
        let (x, y) = view.pt(*p);
        if n == 0 {
            pb.move_to(x, y);
        } else {
            pb.line_to(x, y);
        }
        n += 1;
    }
    if close && n >= 3 {
        pb.close();
    }
    n
}

/// Obstacles as grey filled polygons with a dark outline, then walls as thick dark polylines.
pub fn draw_walls(
    pixmap: &mut Pixmap,
    view: &View,
    walls: &[Vec<DVec2>],
    obstacles: &[Vec<DVec2>],
) {
    const WALL: Rgba = [45, 45, 48, 255];
    let mut pb = PathBuilder::new();
    for poly in obstacles {
        if add_polyline(&mut pb, view, poly, true) < 3 {
            pb.clear();
            continue;
        }
        let path = pb.finish();
        if let Some(p) = &path {
            draw::fill_path(pixmap, p, [168, 168, 172, 255]);
            draw::stroke_path(pixmap, p, Pen::solid([90, 90, 95, 255], 1.2));
        }
        pb = recycle(path);
    }
    for wall in walls {
        add_polyline(&mut pb, view, wall, false);
    }
    if let Some(path) = pb.finish() {
        let stroke = Stroke {
            width: view.len_px(3.0).clamp(2.0, 5.0),
            line_cap: LineCap::Square,
            line_join: LineJoin::Miter,
            ..Stroke::default()
        };
        pixmap.stroke_path(
            &path,
            &draw::paint(WALL),
            &stroke,
            Transform::identity(),
            None,
        );
    }
}

/// Area centroid of a polygon (vertex mean if it has no area).
fn centroid(points: &[DVec2]) -> Option<DVec2> {
    let pts: Vec<DVec2> = points.iter().copied().filter(|p| p.is_finite()).collect();
    if pts.is_empty() {
        return None;
    }
    let mut area2 = 0.0;
    let mut acc = DVec2::ZERO;
    for (i, a) in pts.iter().enumerate() {
        let b = pts[(i + 1) % pts.len()];
        let cross = a.perp_dot(b);
        area2 += cross;
        acc += (*a + b) * cross;
    }
    if area2.abs() > 1e-9 {
        Some(acc / (3.0 * area2))
    } else {
        Some(pts.iter().copied().sum::<DVec2>() / pts.len() as f64)
    }
}

/// Named regions as translucent fills (colours from [`state_palette`]) with their names at
/// their centroids.
pub fn draw_regions(pixmap: &mut Pixmap, view: &View, regions: &[(String, Vec<DVec2>)]) {
    let palette = state_palette(regions.len());
    let mut pb = PathBuilder::new();
    for ((name, poly), &c) in regions.iter().zip(&palette) {
        if add_polyline(&mut pb, view, poly, true) < 3 {
            pb.clear();
            continue;
        }
        let path = pb.finish();
        if let Some(p) = &path {
            draw::fill_path(pixmap, p, draw::with_alpha(c, 46));
            draw::stroke_path(pixmap, p, Pen::solid(draw::with_alpha(c, 150), 1.2));
        }
        pb = recycle(path);
        if let Some(center) = centroid(poly) {
            let (x, y) = view.pt(center);
            let dark = draw::mix(c, draw::BLACK, 0.45);
            let halo = [255, 255, 255, 170];
            text::draw_text_halo(pixmap, name, x, y, 12.0, dark, halo, Anchor::Center);
        }
    }
}

/// The coverage overlay: each square cell of `cell_cm` (`(i, j)` covers x from `i · cell_cm`,
/// y from `j · cell_cm`) filled in translucent green, with a thin outline.
pub fn draw_cells(pixmap: &mut Pixmap, view: &View, cells: &[(i64, i64)], cell_cm: f64) {
    let fill = draw::with_alpha(draw::GREEN, 60);
    let edge = Pen::solid(draw::with_alpha(draw::GREEN, 120), 0.8);
    let mut pb = PathBuilder::new();
    for &(i, j) in cells {
        let lo = DVec2::new(i as f64 * cell_cm, j as f64 * cell_cm);
        let hi = lo + DVec2::splat(cell_cm);
        let (x0, y0) = view.pt(lo);
        let (x1, y1) = view.pt(hi);
        if let Some(r) = tiny_skia::Rect::from_ltrb(x0.min(x1), y0.min(y1), x0.max(x1), y0.max(y1))
        {
            pb.push_rect(r);
        }
    }
    if let Some(path) = pb.finish() {
        draw::fill_path(pixmap, &path, fill);
        draw::stroke_path(pixmap, &path, edge);
    }
}

/// The robot as a disc with a tick from the centre to the rim along its heading.
pub fn draw_robot(pixmap: &mut Pixmap, view: &View, pose: (DVec2, f64), radius_cm: f64) {
    let (p, heading_rad) = pose;
    if !p.is_finite() || !heading_rad.is_finite() {
        return;
    }
    let r_px = view.len_px(radius_cm).max(3.0);
    let (cx, cy) = view.pt(p);
    let outline = Pen::solid([110, 62, 16, 255], (0.08 * r_px).clamp(1.0, 2.0));
    draw::circle(
        pixmap,
        cx,
        cy,
        r_px,
        Some([255, 190, 118, 255]),
        Some(outline),
    );
    let tip = (
        cx + r_px * libm::cos(heading_rad) as f32,
        cy - r_px * libm::sin(heading_rad) as f32,
    );
    let pen = Pen::solid([70, 38, 8, 255], (0.16 * r_px).clamp(1.5, 3.0));
    draw::line(pixmap, cx, cy, tip.0, tip.1, pen);
}

/// Sonar readings as translucent cones from the robot's centre: one cone of `beam_width_rad` per
/// sensor (bearing relative to the heading, counter-clockwise positive) out to its reading.
/// Readings at (or beyond) `max_range_cm`, which mean "no echo", are drawn in grey instead of
/// blue; negative or non-finite readings are skipped.
#[allow(clippy::too_many_arguments)]
pub fn draw_sonar(
    pixmap: &mut Pixmap,
    view: &View,
    pose: (DVec2, f64),
    sensor_bearings_rad: &[f64],
    readings_cm: &[f64],
    beam_width_rad: f64,
    max_range_cm: f64,
) {
    const ARC_SEGMENTS: usize = 6;
    let (p, heading_rad) = pose;
    if !p.is_finite() || !heading_rad.is_finite() {
        return;
    }
    let half = 0.5
        * if beam_width_rad.is_finite() {
            beam_width_rad.abs()
        } else {
            0.0
        };
    let (cx, cy) = view.pt(p);
    let mut hits = PathBuilder::new();
    let mut arcs = PathBuilder::new();
    let mut misses = PathBuilder::new();
    for (&bearing, &reading) in sensor_bearings_rad.iter().zip(readings_cm) {
        if !reading.is_finite() || reading < 0.0 || !bearing.is_finite() {
            continue;
        }
        let no_echo = max_range_cm.is_finite() && reading >= max_range_cm - 1e-9;
        let r = if max_range_cm.is_finite() {
            reading.min(max_range_cm)
        } else {
            reading
        };
        let axis = heading_rad + bearing;
        let pb = if no_echo { &mut misses } else { &mut hits };
        pb.move_to(cx, cy);
        for k in 0..=ARC_SEGMENTS {
            let a = axis - half + 2.0 * half * k as f64 / ARC_SEGMENTS as f64;
            let (x, y) = view.pt(p + r * DVec2::new(libm::cos(a), libm::sin(a)));
            pb.line_to(x, y);
            if !no_echo {
                if k == 0 {
                    arcs.move_to(x, y);
                } else {
                    arcs.line_to(x, y);
                }
            }
        }
        pb.close();
    }
    if let Some(path) = misses.finish() {
        pixmap.fill_path(
            &path,
            &draw::paint([150, 150, 150, 34]),
            FillRule::Winding,
            Transform::identity(),
            None,
        );
    }
    if let Some(path) = hits.finish() {
        pixmap.fill_path(
            &path,
            &draw::paint([30, 120, 220, 52]),
            FillRule::Winding,
            Transform::identity(),
            None,
        );
    }
    if let Some(path) = arcs.finish() {
        draw::stroke_path(pixmap, &path, Pen::solid([20, 90, 190, 200], 1.5));
    }
}

/// A trajectory as a polyline; `colors[i]`, if given, colours the segment from `points[i]` to
/// `points[i + 1]` (for example by state); segments without a colour use a neutral blue.
pub fn draw_trajectory(
    pixmap: &mut Pixmap,
    view: &View,
    points: &[DVec2],
    colors: Option<&[Rgba]>,
) {
    const DEFAULT: Rgba = [31, 119, 180, 220];
    let color_of = |i: usize| colors.and_then(|c| c.get(i)).copied().unwrap_or(DEFAULT);
    let width = 2.0;
    let mut pb = PathBuilder::new();
    let mut run_color: Option<Rgba> = None;
    let mut pen_at: Option<usize> = None;
    for i in 0..points.len().saturating_sub(1) {
        let (a, b) = (points[i], points[i + 1]);
        if !a.is_finite() || !b.is_finite() {
            pen_at = None;
            continue;
        }
        let c = color_of(i);
        if run_color.is_some_and(|rc| rc != c) {
            let path = pb.finish();
            if let (Some(path), Some(rc)) = (&path, run_color) {
                draw::stroke_path(pixmap, path, Pen::solid(rc, width));
            }
            pb = recycle(path);
            pen_at = None;
        }
        run_color = Some(c);
        if pen_at != Some(i) {
            let (x, y) = view.pt(a);
            pb.move_to(x, y);
        }
        let (x, y) = view.pt(b);
        pb.line_to(x, y);
        pen_at = Some(i + 1);
    }
    if let (Some(path), Some(rc)) = (pb.finish(), run_color) {
        draw::stroke_path(pixmap, &path, Pen::solid(rc, width));
    }
}

/// Fig. 7 marks: a small solid circle at each sequence start and a segment of `length_cm` along
/// its heading (the straight forward motion the sequence was recorded on).
pub fn draw_sequences(
    pixmap: &mut Pixmap,
    view: &View,
    starts: &[(DVec2, f64)],
    length_cm: f64,
    color: Rgba,
) {
    let mut segments = PathBuilder::new();
    let mut dots = PathBuilder::new();
    let dot_r = 2.4;
    for &(p, heading_rad) in starts {
        if !p.is_finite() || !heading_rad.is_finite() {
            continue;
        }
        let (x0, y0) = view.pt(p);
        if length_cm.is_finite() && length_cm > 0.0 {
            let end = p + length_cm * DVec2::new(libm::cos(heading_rad), libm::sin(heading_rad));
            let (x1, y1) = view.pt(end);
            segments.move_to(x0, y0);
            segments.line_to(x1, y1);
        }
        dots.push_circle(x0, y0, dot_r);
    }
    if let Some(path) = segments.finish() {
        let pen = Pen {
            color: draw::with_alpha(color, 170),
            width: 1.4,
            dash: draw::Dash::Solid,
        };
        draw::stroke_path(pixmap, &path, pen);
    }
    if let Some(path) = dots.finish() {
        draw::fill_path(pixmap, &path, color);
    }
}

/// A scale bar in the bottom-left corner: 1 m when that fits comfortably, otherwise the nearest
/// of 10 cm ... 50 m that does.
pub fn draw_scale_bar(pixmap: &mut Pixmap, view: &View) {
    const CANDIDATES_CM: [f64; 11] = [
        10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0, 5000.0, 10000.0, 50000.0,
    ];
    let w = pixmap.width() as f32;
    let h = pixmap.height() as f32;
    let fits = |cm: f64| {
        let px = view.len_px(cm);
        px >= 30.0 && px <= 0.35 * w
    };
    let length_cm = if fits(100.0) {
        100.0
    } else {
        match CANDIDATES_CM.iter().copied().rfind(|&c| fits(c)) {
            Some(c) => c,
            None => return,
        }
    };
    let len = view.len_px(length_cm);
    let label = if length_cm >= 100.0 {
        format!("{} m", plot::format_number(length_cm / 100.0, 1.0))
    } else {
        format!("{} cm", plot::format_number(length_cm, 1.0))
    };
    let size = 11.0;
    let x0 = 10.0f32.floor() + 0.5;
    let y = (h - 10.0).floor() + 0.5;
    // A white halo keeps the bar readable over walls and fills without hiding them.
    let halo = Pen::solid([255, 255, 255, 210], 4.0);
    draw::line(pixmap, x0 - 1.0, y, x0 + len + 1.0, y, halo);
    let pen = Pen::solid([30, 30, 30, 255], 2.0);
    draw::line(pixmap, x0, y, x0 + len, y, pen);
    let tick = Pen::solid([30, 30, 30, 255], 1.5);
    draw::line(pixmap, x0, y - 5.0, x0, y + 1.0, tick);
    draw::line(pixmap, x0 + len, y - 5.0, x0 + len, y + 1.0, tick);
    text::draw_text_halo(
        pixmap,
        &label,
        x0 + 0.5 * len,
        y - 4.0,
        size,
        [30, 30, 30, 255],
        [255, 255, 255, 200],
        Anchor::Bottom,
    );
}

/// HSV (all 0..=1) to RGBA.
fn hsv(h: f64, s: f64, v: f64) -> Rgba {
    let h6 = (h - libm::floor(h)) * 6.0;
    let i = libm::floor(h6) as i32;
    let f = h6 - f64::from(i);
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f)));
    let (r, g, b) = match i.rem_euclid(6) {
        0 => (v, t, p),
        1 => (q, v, p),
        2 => (p, v, t),
        3 => (p, q, v),
        4 => (t, p, v),
        _ => (v, p, q),
    };
    let byte = |x: f64| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    [byte(r), byte(g), byte(b), 255]
}

/// `n` distinct, deterministic colours: the ten Tableau colours first, then golden-ratio hues
/// with varying saturation and brightness.
pub fn state_palette(n: usize) -> Vec<Rgba> {
    const GOLDEN: f64 = 0.618_033_988_749_895;
    const SAT: [f64; 3] = [0.70, 0.50, 0.85];
    const VAL: [f64; 3] = [0.80, 0.62, 0.92];
    (0..n)
        .map(|i| match draw::SERIES.get(i) {
            Some(&c) => c,
            None => {
                let k = i - draw::SERIES.len();
                hsv(0.13 + k as f64 * GOLDEN, SAT[k % 3], VAL[(k / 3) % 3])
            }
        })
        .collect()
}

/// Bounding box of all finite points, if any.
fn bounds<'a>(points: impl Iterator<Item = &'a DVec2>) -> Option<(DVec2, DVec2)> {
    points
        .filter(|p| p.is_finite())
        .fold(None, |acc, &p| match acc {
            None => Some((p, p)),
            Some((lo, hi)) => Some((lo.min(p), hi.max(p))),
        })
}

/// Fig. 7: small multiples of the world, one per state, each showing that state's sequence start
/// points (small solid circles) and the straight `sequence_length_cm` trajectories from them.
///
/// `panels[i] = (title, starts)` with `starts` the `(position, heading_rad)` at which each of the
/// state's sequences began.
pub fn fig7_states(
    walls: &[Vec<DVec2>],
    obstacles: &[Vec<DVec2>],
    panels: &[(String, Vec<(DVec2, f64)>)],
    sequence_length_cm: f64,
) -> Result<Pixmap, RenderError> {
    let world = bounds(walls.iter().chain(obstacles.iter()).flatten())
        .or_else(|| bounds(panels.iter().flat_map(|(_, s)| s.iter().map(|(p, _)| p))))
        .unwrap_or((DVec2::splat(-100.0), DVec2::splat(100.0)));
    let span = (world.1 - world.0).max(DVec2::splat(1.0));
    let n = panels.len();
    let (rows, cols) = plot::grid_shape(n.max(1), if span.x >= 1.5 * span.y { 3 } else { 4 });
    let view_w = 300.0f32;
    let view_h = (view_w * (span.y / span.x) as f32).clamp(150.0, 450.0) + FOOT_PX as f32;
    let title_h = text::line_height(plot::PANEL_TITLE_PX) + 8.0;
    let legend_h = 30.0;
    let gap = 14.0;
    let margin = 10.0;
    let width = 2.0 * margin + cols as f32 * view_w + gap * (cols - 1) as f32;
    let height =
        2.0 * margin + 40.0 + rows as f32 * (view_h + title_h) + gap * (rows - 1) as f32 + legend_h;
    let mut c = Canvas::new(width.ceil() as u32, height.ceil() as u32)?;
    let area = c.title(
        c.area().shrink(margin),
        "Sequences classified into each state",
    );
    let (grid_area, legend_area) = area.split_bottom(legend_h);
    if n == 0 {
        c.note(grid_area, "no states to show");
        return Ok(c.into_pixmap());
    }
    let palette = state_palette(n);
    for (i, ((title, starts), cell)) in panels
        .iter()
        .zip(plot::grid_cells(grid_area, n, cols, gap))
        .enumerate()
    {
        let content = c.panel(cell, title);
        let color = palette.get(i).copied().unwrap_or(draw::BLUE);
        let pm = fig7_panel(
            content,
            world,
            walls,
            obstacles,
            starts,
            sequence_length_cm,
            color,
        )?;
        c.pixmap_mut().draw_pixmap(
            content.x.round() as i32,
            content.y.round() as i32,
            pm.as_ref(),
            &PixmapPaint::default(),
            Transform::identity(),
            None,
        );
    }
    fig7_legend(c.pixmap_mut(), legend_area, sequence_length_cm);
    Ok(c.into_pixmap())
}

/// Height of the strip under each panel of Fig. 7 (scale bar and count), pixels.
const FOOT_PX: u32 = 20;

/// One state's panel of Fig. 7, the size of `content`: the world on top, a strip below it for the
/// scale bar and the count of sequences.
fn fig7_panel(
    content: PxRect,
    world: (DVec2, DVec2),
    walls: &[Vec<DVec2>],
    obstacles: &[Vec<DVec2>],
    starts: &[(DVec2, f64)],
    sequence_length_cm: f64,
    color: Rgba,
) -> Result<Pixmap, RenderError> {
    let (pw, ph) = (
        content.w.floor().max(1.0) as u32,
        content.h.floor().max(1.0) as u32,
    );
    let mut pm = new_pixmap(pw, ph, draw::WHITE)?;
    let view = View::fit(world.0, world.1, pw, ph.saturating_sub(FOOT_PX).max(1), 8.0);
    draw_walls(&mut pm, &view, walls, obstacles);
    draw_sequences(&mut pm, &view, starts, sequence_length_cm, color);
    draw_scale_bar(&mut pm, &view);
    let count = format!("{} sequences", starts.len());
    text::draw_text(
        &mut pm,
        &count,
        pw as f32 - 8.0,
        ph as f32 - 5.0,
        10.5,
        draw::TEXT_MUTED,
        Anchor::BottomRight,
    );
    draw::stroke_rect(
        &mut pm,
        PxRect::new(0.5, 0.5, pw as f32 - 1.0, ph as f32 - 1.0),
        Pen::solid([200, 200, 200, 255], 1.0),
    );
    Ok(pm)
}

/// Fig. 7's legend line, centred in `legend_area`: what the marks mean.
fn fig7_legend(pm: &mut Pixmap, legend_area: PxRect, sequence_length_cm: f64) {
    let (cx, cy) = legend_area.center();
    let length_label = format!(
        "trajectory of one sequence ({} cm)",
        plot::format_number(sequence_length_cm, 1.0)
    );
    let w = 16.0
        + text::text_width("sequence start", plot::NOTE_PX)
        + 30.0
        + 30.0
        + text::text_width(&length_label, plot::NOTE_PX);
    let mut x = cx - 0.5 * w;
    draw::circle(pm, x + 4.0, cy, 2.6, Some(draw::TEXT), None);
    let b = text::draw_text(
        pm,
        "sequence start",
        x + 14.0,
        cy,
        plot::NOTE_PX,
        draw::TEXT,
        Anchor::Left,
    );
    x = b.right() + 30.0;
    draw::line(pm, x, cy, x + 24.0, cy, Pen::solid(draw::TEXT, 1.4));
    text::draw_text(
        pm,
        &length_label,
        x + 30.0,
        cy,
        plot::NOTE_PX,
        draw::TEXT,
        Anchor::Left,
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dark(pm: &Pixmap, x: u32, y: u32) -> bool {
        pm.pixel(x, y)
            .map(|p| p.red() < 128 && p.alpha() > 128)
            .unwrap_or(false)
    }

    fn non_white(pm: &Pixmap) -> usize {
        pm.pixels()
            .iter()
            .filter(|p| p.red() < 245 || p.green() < 245 || p.blue() < 245)
            .count()
    }

    #[test]
    fn zoom_keeps_the_anchor_in_place_and_pan_follows_the_drag() {
        let mut v = View::fit(DVec2::ZERO, DVec2::new(1000.0, 500.0), 400, 200, 0.0);
        let anchor = DVec2::new(100.0, 50.0);
        let under = v.px_to_world(anchor);
        v.zoom_at(2.0, anchor);
        assert_eq!(v.cm_per_px, 1.25);
        assert!((v.px_to_world(anchor) - under).length() < 1e-9);
        v.zoom_at(f64::NAN, anchor);
        v.zoom_at(-1.0, anchor);
        assert_eq!(v.cm_per_px, 1.25);
        v.zoom_at(1e-9, anchor);
        assert_eq!(v.cm_per_px, 500.0);
        let before = v.px_to_world(DVec2::new(10.0, 10.0));
        v.pan_px(4.0, -2.0);
        // The world point that was under (10, 10) is now under (14, 8).
        assert!((v.px_to_world(DVec2::new(14.0, 8.0)) - before).length() < 1e-9);
    }

    #[test]
    fn view_round_trips_and_puts_y_up() {
        let view = View::fit(
            DVec2::new(-100.0, 0.0),
            DVec2::new(300.0, 200.0),
            400,
            300,
            20.0,
        );
        for p in [
            DVec2::new(0.0, 0.0),
            DVec2::new(-100.0, 200.0),
            DVec2::new(123.4, -56.7),
        ] {
            let back = view.px_to_world(view.world_to_px(p));
            assert!((back - p).length() < 1e-9, "{p} -> {back}");
        }
        // The box fits inside the margins, and larger y is higher up (smaller pixel y).
        let lo = view.world_to_px(DVec2::new(-100.0, 0.0));
        let hi = view.world_to_px(DVec2::new(300.0, 200.0));
        assert!(lo.x >= 19.999 && hi.x <= 380.001 && hi.y >= 19.999 && lo.y <= 280.001);
        assert!(hi.y < lo.y);
        assert!(
            (view.len_px(100.0) - 90.0).abs() < 1e-3,
            "{}",
            view.len_px(100.0)
        );
        // Degenerate input still gives a usable view.
        let v = View::fit(DVec2::splat(f64::NAN), DVec2::ZERO, 0, 0, -3.0);
        assert!(v.cm_per_px.is_finite() && v.cm_per_px > 0.0);
    }

    #[test]
    fn a_wall_darkens_its_line_and_nothing_far_away() -> Result<(), RenderError> {
        let mut pm = new_pixmap(200, 200, draw::WHITE)?;
        let view = View::fit(
            DVec2::new(0.0, 0.0),
            DVec2::new(400.0, 400.0),
            200,
            200,
            0.0,
        );
        let a = DVec2::new(50.0, 100.0);
        let b = DVec2::new(350.0, 300.0);
        draw_walls(&mut pm, &view, &[vec![a, b]], &[]);
        for k in 1..10 {
            let t = k as f64 / 10.0;
            let q = view.world_to_px(a + t * (b - a));
            // The point may sit on a pixel corner: one of the four pixels around it is dark.
            let (x, y) = ((q.x - 0.5) as u32, (q.y - 0.5) as u32);
            let hit = [(x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1)]
                .iter()
                .any(|&(x, y)| dark(&pm, x, y));
            assert!(hit, "not dark at {q}");
        }
        // Points well off the line stay white.
        for p in [
            DVec2::new(50.0, 300.0),
            DVec2::new(350.0, 100.0),
            DVec2::new(200.0, 350.0),
        ] {
            let q = view.world_to_px(p);
            assert!(!dark(&pm, q.x as u32, q.y as u32), "dark at {q}");
        }
        let mut dark_far = 0;
        for y in 0..200u32 {
            for x in 0..200u32 {
                let w = view.px_to_world(DVec2::new(f64::from(x) + 0.5, f64::from(y) + 0.5));
                let t = ((w - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
                let dist_px = (w - (a + t * (b - a))).length() / view.cm_per_px;
                if dist_px > 4.0 && dark(&pm, x, y) {
                    dark_far += 1;
                }
            }
        }
        assert_eq!(dark_far, 0);
        Ok(())
    }

    #[test]
    fn coverage_cells_shade_exactly_their_squares() -> Result<(), RenderError> {
        let mut pm = new_pixmap(200, 200, draw::WHITE)?;
        // 1 cm per pixel after the 0 px margin: cell (1, 2) is x 50..100, y 100..150.
        let view = View::fit(DVec2::splat(0.0), DVec2::splat(200.0), 200, 200, 0.0);
        draw_cells(&mut pm, &view, &[(1, 2)], 50.0);
        let px = |w: DVec2| {
            let q = view.world_to_px(w);
            pm.pixel(q.x as u32, q.y as u32).expect("inside")
        };
        let inside = px(DVec2::new(75.0, 125.0));
        assert!(
            inside.green() > inside.red() && inside.red() < 255,
            "{inside:?}"
        );
        for outside in [
            DVec2::new(25.0, 125.0),
            DVec2::new(75.0, 175.0),
            DVec2::new(125.0, 60.0),
        ] {
            let p = px(outside);
            assert_eq!(
                (p.red(), p.green(), p.blue()),
                (255, 255, 255),
                "at {outside}"
            );
        }
        Ok(())
    }

    #[test]
    fn scene_layers_draw_something() -> Result<(), RenderError> {
        let mut pm = new_pixmap(300, 300, draw::WHITE)?;
        let view = View::fit(DVec2::splat(0.0), DVec2::splat(500.0), 300, 300, 10.0);
        let square = vec![
            DVec2::new(100.0, 100.0),
            DVec2::new(200.0, 100.0),
            DVec2::new(200.0, 200.0),
            DVec2::new(100.0, 200.0),
        ];
        draw_regions(&mut pm, &view, &[("room".to_string(), square.clone())]);
        let after_regions = non_white(&pm);
        assert!(after_regions > 500);
        let pose = (DVec2::new(300.0, 300.0), 0.5);
        let bearings: Vec<f64> = (0..12)
            .map(|i| f64::from(i) * std::f64::consts::PI / 6.0)
            .collect();
        let readings: Vec<f64> = (0..12)
            .map(|i| if i % 3 == 0 { 250.0 } else { 80.0 })
            .collect();
        draw_sonar(&mut pm, &view, pose, &bearings, &readings, 0.4, 250.0);
        let after_sonar = non_white(&pm);
        assert!(after_sonar > after_regions + 1000);
        draw_robot(&mut pm, &view, pose, 20.0);
        let q = view.world_to_px(pose.0 + DVec2::new(-10.0, 0.0));
        let px = pm
            .pixel(q.x as u32, q.y as u32)
            .map(|p| (p.red(), p.blue()));
        assert!(px.is_some_and(|(r, b)| r > 200 && b < 160), "{px:?}");
        let traj: Vec<DVec2> = (0..20)
            .map(|i| DVec2::new(20.0 * f64::from(i), 50.0))
            .collect();
        let colors = state_palette(19);
        draw_trajectory(&mut pm, &view, &traj, Some(&colors));
        draw_sequences(
            &mut pm,
            &view,
            &[(DVec2::new(50.0, 450.0), 0.0)],
            60.0,
            draw::RED,
        );
        draw_scale_bar(&mut pm, &view);
        assert!(non_white(&pm) > after_sonar);
        Ok(())
    }

    #[test]
    fn palette_is_distinct_and_deterministic() {
        let a = state_palette(40);
        assert_eq!(a, state_palette(40));
        for i in 0..a.len() {
            for j in 0..i {
                let d: i32 = (0..3)
                    .map(|k| (i32::from(a[i][k]) - i32::from(a[j][k])).abs())
                    .sum();
                assert!(
                    d > 12,
                    "colours {j} and {i} too close: {:?} {:?}",
                    a[j],
                    a[i]
                );
            }
        }
    }

    #[test]
    fn fig7_draws_each_state() -> Result<(), RenderError> {
        let walls = vec![vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(600.0, 0.0),
            DVec2::new(600.0, 400.0),
            DVec2::new(0.0, 400.0),
            DVec2::new(0.0, 0.0),
        ]];
        let obstacles = vec![vec![
            DVec2::new(250.0, 150.0),
            DVec2::new(350.0, 150.0),
            DVec2::new(300.0, 250.0),
        ]];
        let panels: Vec<(String, Vec<(DVec2, f64)>)> = (0..4)
            .map(|s| {
                let starts = (0..10)
                    .map(|i| {
                        (
                            DVec2::new(50.0 + 50.0 * f64::from(i), 60.0 + 70.0 * f64::from(s)),
                            0.3,
                        )
                    })
                    .collect();
                (format!("State {s}"), starts)
            })
            .collect();
        let pm = fig7_states(&walls, &obstacles, &panels, 60.0)?;
        assert!(pm.width() > 600);
        assert!(non_white(&pm) > 10_000);
        fig7_states(&[], &[], &[], 60.0)?;
        Ok(())
    }
}
