//! A small charting layer over a white pixmap, enough for the paper's figures.
//!
//! - [`Canvas`]: the white image, figure titles, panels (a [`PxRect`] with a title) and notes.
//! - [`Axes`]: a panel's plot area with two [`Axis`] (nice ticks, labels, grid); draws lines,
//!   steps, scatter markers, grouped bars, reference lines, annotations and a legend.
//! - [`heatmap`] with a [`ColorScale`] (diverging blue-white-red, or sequential white-blue) and
//!   [`colorbar`].
//! - [`RingAxes`]: a polar "ring" plot of values at bearings (0 = up, counter-clockwise positive),
//!   as a closed polygon over spokes and range circles.
//! - [`grid_shape`] / [`grid_cells`] for small multiples.
//!
//! Data coordinates are `f64`, pixels `f32`. Nothing here fails: degenerate ranges are widened,
//! non-finite values are skipped and empty data draws empty axes.

use tiny_skia::Pixmap;

use super::draw::{self, Marker, Pen};
use super::text::{self, Anchor};
use super::{new_pixmap, PxRect, RenderError, Rgba};

pub use heatmaps::{colorbar, colorbar_width, heatmap, ColorScale, Heatmap, HeatmapLayout};
pub use ring::RingAxes;

/// Figure title size in pixels.
pub const TITLE_PX: f32 = 18.0;
/// Panel title size in pixels.
pub const PANEL_TITLE_PX: f32 = 14.5;
/// Axis label size in pixels.
pub const LABEL_PX: f32 = 13.0;
/// Tick label size in pixels.
pub const TICK_PX: f32 = 11.5;
/// Small annotation size in pixels.
pub const NOTE_PX: f32 = 11.0;

/// Length of tick marks outside the plot frame, in pixels.
const TICK_LEN: f32 = 4.0;
/// Gap between a tick mark and its label.
const TICK_GAP: f32 = 3.0;

/// A white image to draw a figure on.
#[derive(Debug, Clone)]
pub struct Canvas {
    pixmap: Pixmap,
}

impl Canvas {
    /// A white canvas of the given size.
    pub fn new(width_px: u32, height_px: u32) -> Result<Self, RenderError> {
        Ok(Self {
            pixmap: new_pixmap(width_px, height_px, draw::WHITE)?,
        })
    }

    /// Wraps an existing pixmap (drawn on as it is).
    pub fn from_pixmap(pixmap: Pixmap) -> Self {
        Self { pixmap }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.pixmap.width()
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.pixmap.height()
    }

    /// The whole canvas as a rectangle.
    pub fn area(&self) -> PxRect {
        PxRect::of_pixmap(&self.pixmap)
    }

    /// The pixmap drawn so far.
    pub fn pixmap(&self) -> &Pixmap {
        &self.pixmap
    }

    /// The pixmap, for drawing with [`draw`] or [`super::scene`] functions.
    pub fn pixmap_mut(&mut self) -> &mut Pixmap {
        &mut self.pixmap
    }

    /// The finished image.
    pub fn into_pixmap(self) -> Pixmap {
        self.pixmap
    }

    /// Draws a line of text (see [`text::draw_text`]).
    pub fn text(
        &mut self,
        s: &str,
        x: f32,
        y: f32,
        size_px: f32,
        color: Rgba,
        anchor: Anchor,
    ) -> PxRect {
        text::draw_text(&mut self.pixmap, s, x, y, size_px, color, anchor)
    }

    /// Draws a line of text rotated 90° counter-clockwise (see [`text::draw_text_rotated`]).
    pub fn text_rotated(
        &mut self,
        s: &str,
        x: f32,
        y: f32,
        size_px: f32,
        color: Rgba,
        anchor: Anchor,
    ) -> PxRect {
        text::draw_text_rotated(&mut self.pixmap, s, x, y, size_px, color, anchor)
    }

    /// Draws a figure title centred at the top of `area` and returns the area below it.
    pub fn title(&mut self, area: PxRect, title: &str) -> PxRect {
        if title.is_empty() {
            return area;
        }
        let size = text::fit_size(title, TITLE_PX, area.w - 8.0, 9.0);
        let h = text::line_height(size) + 14.0;
        let (top, rest) = area.split_top(h);
        let (cx, cy) = top.center();
        self.text(title, cx, cy + 1.0, size, draw::TEXT, Anchor::Center);
        rest
    }

    /// Draws a panel title centred at the top of `rect` and returns the content area below it.
    pub fn panel(&mut self, rect: PxRect, title: &str) -> PxRect {
        if title.is_empty() {
            return rect;
        }
        let size = text::fit_size(title, PANEL_TITLE_PX, rect.w - 4.0, 8.0);
        let h = text::line_height(size) + 8.0;
        let (top, rest) = rect.split_top(h);
        let (cx, cy) = top.center();
        self.text(title, cx, cy, size, draw::TEXT, Anchor::Center);
        rest
    }

    /// Height of the title strip [`Canvas::panel`] reserves.
    pub fn panel_title_height() -> f32 {
        text::line_height(PANEL_TITLE_PX) + 8.0
    }

    /// Draws a panel title in the strip `head`, centred horizontally over `over` (for example a
    /// heatmap's cells, so the title sits over the data rather than over the labels).
    pub fn panel_title_over(&mut self, head: PxRect, over: PxRect, title: &str) -> PxRect {
        let size = text::fit_size(title, PANEL_TITLE_PX, head.w - 4.0, 8.0);
        let w = text::text_width(title, size);
        let cx = (over.x + 0.5 * over.w).clamp(
            head.x + 0.5 * w,
            (head.right() - 0.5 * w).max(head.x + 0.5 * w),
        );
        let cy = head.y + 0.5 * head.h;
        self.text(title, cx, cy, size, draw::TEXT, Anchor::Center)
    }

    /// A muted note centred in `area` (for example "no data").
    pub fn note(&mut self, area: PxRect, s: &str) -> PxRect {
        let (cx, cy) = area.center();
        let size = text::fit_size(s, LABEL_PX, area.w - 4.0, 7.0);
        self.text(s, cx, cy, size, draw::TEXT_MUTED, Anchor::Center)
    }
}

// ---------------------------------------------------------------------------------------------
// Ticks

/// A "nice" step (1, 2, 2.5 or 5 times a power of ten) giving about `target` intervals over
/// `span`.
pub fn nice_step(span: f64, target: usize) -> f64 {
    if !span.is_finite() || span <= 0.0 {
        return 1.0;
    }
    let raw = span / target.max(1) as f64;
    let mag = libm::pow(10.0, libm::floor(libm::log10(raw)));
    let norm = raw / mag;
    let nice = if norm <= 1.0 {
        1.0
    } else if norm <= 2.0 {
        2.0
    } else if norm <= 2.5 {
        2.5
    } else if norm <= 5.0 {
        5.0
    } else {
        10.0
    };
    nice * mag
}

/// The multiples of `step` inside `[min, max]` (a small tolerance keeps the end points).
pub fn ticks_with_step(min: f64, max: f64, step: f64) -> Vec<f64> {
    if !(step.is_finite() && step > 0.0 && min.is_finite() && max.is_finite()) || max < min {
        return Vec::new();
    }
    let eps = step * 1e-9;
    let first = libm::ceil((min - eps) / step);
    let last = libm::floor((max + eps) / step);
    if last - first > 1000.0 {
        return Vec::new();
    }
    let mut ticks = Vec::new();
    let mut k = first;
    while k <= last {
        let t = k * step;
        ticks.push(if t.abs() < eps { 0.0 } else { t });
        k += 1.0;
    }
    ticks
}

/// Nice tick positions inside `[min, max]`, about `target` intervals.
pub fn nice_ticks(min: f64, max: f64, target: usize) -> Vec<f64> {
    ticks_with_step(min, max, nice_step(max - min, target))
}

/// Formats a tick value with just enough decimals for the tick step, and a real minus sign.
pub fn format_number(v: f64, step: f64) -> String {
    let mut decimals = 0usize;
    if step.is_finite() && step > 0.0 {
        while decimals < 6 {
            let scaled = step * libm::pow(10.0, decimals as f64);
            if (scaled - libm::round(scaled)).abs() < 1e-6 * scaled.max(1.0) {
                break;
            }
            decimals += 1;
        }
    }
    let s = format!("{v:.decimals$}");
    let s = if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    };
    s.replacen('-', "\u{2212}", 1)
}

/// Where the ticks of an axis go and how they are labelled.
#[derive(Debug, Clone, PartialEq)]
pub enum Ticks {
    /// Nice numbers, about this many intervals.
    Auto(usize),
    /// Nice whole numbers only (step at least 1), about this many intervals.
    Integer(usize),
    /// Every multiple of this step.
    Step(f64),
    /// Exactly these positions and labels.
    Custom(Vec<(f64, String)>),
    /// No ticks or tick labels.
    Hidden,
}

impl Ticks {
    /// The tick positions and labels for a range.
    pub fn resolve(&self, min: f64, max: f64) -> Vec<(f64, String)> {
        let with_step = |step: f64| {
            ticks_with_step(min, max, step)
                .into_iter()
                .map(|t| (t, format_number(t, step)))
                .collect()
        };
        match self {
            Ticks::Auto(n) => with_step(nice_step(max - min, *n)),
            Ticks::Integer(n) => with_step(libm::ceil(nice_step(max - min, *n)).max(1.0)),
            Ticks::Step(step) => with_step(*step),
            Ticks::Custom(list) => list
                .iter()
                .filter(|(t, _)| *t >= min - 1e-9 * (max - min) && *t <= max + 1e-9 * (max - min))
                .cloned()
                .collect(),
            Ticks::Hidden => Vec::new(),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Axes

/// A usable, increasing range (non-finite becomes 0..1, an empty range is widened).
fn sane_range(min: f64, max: f64) -> (f64, f64) {
    if !min.is_finite() || !max.is_finite() {
        return (0.0, 1.0);
    }
    let (lo, hi) = if min <= max { (min, max) } else { (max, min) };
    if hi - lo > 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
        (lo, hi)
    } else {
        let pad = (0.1 * lo.abs()).max(0.5);
        (lo - pad, hi + pad)
    }
}

/// One axis: its data range, label, ticks and whether grid lines are drawn at the ticks.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Data value at the left (x) or bottom (y) edge.
    pub min: f64,
    /// Data value at the right (x) or top (y) edge.
    pub max: f64,
    /// Axis label (empty for none).
    pub label: String,
    /// Tick placement.
    pub ticks: Ticks,
    /// Light grid lines across the plot at each tick.
    pub grid: bool,
}

impl Axis {
    /// An axis over `[min, max]` exactly, with automatic ticks and grid lines.
    pub fn new(min: f64, max: f64, label: &str) -> Self {
        let (min, max) = sane_range(min, max);
        Self {
            min,
            max,
            label: label.to_string(),
            ticks: Ticks::Auto(5),
            grid: true,
        }
    }

    /// An axis covering the data range, extended outwards to the nearest nice ticks.
    pub fn nice(data_min: f64, data_max: f64, label: &str) -> Self {
        let (lo, hi) = sane_range(data_min, data_max);
        let step = nice_step(hi - lo, 5);
        Self::new(
            libm::floor(lo / step + 1e-9) * step,
            libm::ceil(hi / step - 1e-9) * step,
            label,
        )
    }

    /// The same axis with other ticks.
    pub fn with_ticks(mut self, ticks: Ticks) -> Self {
        self.ticks = ticks;
        self
    }

    /// The same axis with or without grid lines.
    pub fn with_grid(mut self, grid: bool) -> Self {
        self.grid = grid;
        self
    }

    /// Position of a value as a fraction of the axis (0 at `min`, 1 at `max`).
    pub fn fraction(&self, v: f64) -> f64 {
        (v - self.min) / (self.max - self.min)
    }
}

/// Corner of a rectangle, for legends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Corner {
    /// Top-left.
    TopLeft,
    /// Top-right.
    TopRight,
    /// Bottom-left.
    BottomLeft,
    /// Bottom-right.
    BottomRight,
}

/// The symbol drawn beside a legend label.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LegendSymbol {
    /// A line sample.
    Line(Pen),
    /// A marker.
    Marker(Marker),
    /// A line sample with a marker on it.
    LineMarker(Pen, Marker),
    /// A filled square.
    Swatch(Rgba),
}

/// One legend row.
#[derive(Debug, Clone, PartialEq)]
pub struct LegendEntry {
    /// Label text.
    pub label: String,
    /// Symbol beside it.
    pub symbol: LegendSymbol,
}

impl LegendEntry {
    /// A legend row.
    pub fn new(label: &str, symbol: LegendSymbol) -> Self {
        Self {
            label: label.to_string(),
            symbol,
        }
    }
}

/// A panel's plot area with its two axes, after the frame, ticks and labels have been drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct Axes {
    /// The plot area inside the frame, in pixels.
    pub plot: PxRect,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
}

impl Axes {
    /// Lays out axes inside `area` (leaving room for tick labels and axis labels), draws the grid,
    /// frame, ticks and labels, and returns the axes for plotting data.
    pub fn new(canvas: &mut Canvas, area: PxRect, x: Axis, y: Axis) -> Self {
        let xt = x.ticks.resolve(x.min, x.max);
        let yt = y.ticks.resolve(y.min, y.max);
        let tick_h = text::line_height(TICK_PX);
        let label_h = text::line_height(LABEL_PX);
        let yt_w = yt
            .iter()
            .map(|(_, s)| text::text_width(s, TICK_PX))
            .fold(0.0f32, f32::max);
        let left =
            4.0 + if y.label.is_empty() {
                0.0
            } else {
                label_h + 6.0
            } + yt_w
                + if yt.is_empty() {
                    0.0
                } else {
                    TICK_LEN + TICK_GAP
                };
        let bottom =
            4.0 + if xt.is_empty() {
                0.0
            } else {
                TICK_LEN + TICK_GAP + tick_h
            } + if x.label.is_empty() {
                0.0
            } else {
                label_h + 4.0
            };
        let top = if yt.is_empty() {
            4.0
        } else {
            0.5 * tick_h + 2.0
        };
        let last_x_w = xt
            .last()
            .map(|(_, s)| 0.5 * text::text_width(s, TICK_PX))
            .unwrap_or(0.0);
        let right = last_x_w.max(8.0) + 2.0;
        let plot = snap(area.inset(left, top, right, bottom));
        let axes = Self { plot, x, y };
        axes.draw_frame(canvas, area, &xt, &yt);
        axes
    }

    fn draw_frame(
        &self,
        canvas: &mut Canvas,
        area: PxRect,
        xt: &[(f64, String)],
        yt: &[(f64, String)],
    ) {
        let p = self.plot;
        let pm = canvas.pixmap_mut();
        let grid = Pen::solid(draw::GRID, 1.0);
        let axis = Pen::solid(draw::AXIS, 1.0);
        if self.x.grid {
            for (t, _) in xt {
                let px = crisp(self.px_x(*t));
                draw::line(pm, px, p.y, px, p.bottom(), grid);
            }
        }
        if self.y.grid {
            for (t, _) in yt {
                let py = crisp(self.px_y(*t));
                draw::line(pm, p.x, py, p.right(), py, grid);
            }
        }
        draw::stroke_rect(pm, p, axis);
        for (t, s) in xt {
            let px = crisp(self.px_x(*t));
            draw::line(pm, px, p.bottom(), px, p.bottom() + TICK_LEN, axis);
            let y = p.bottom() + TICK_LEN + TICK_GAP;
            text::draw_text(pm, s, px, y, TICK_PX, draw::TEXT_MUTED, Anchor::Top);
        }
        for (t, s) in yt {
            let py = crisp(self.px_y(*t));
            draw::line(pm, p.x - TICK_LEN, py, p.x, py, axis);
            let x = p.x - TICK_LEN - TICK_GAP;
            text::draw_text(pm, s, x, py, TICK_PX, draw::TEXT_MUTED, Anchor::Right);
        }
        if !self.x.label.is_empty() {
            let cx = p.x + 0.5 * p.w;
            let y = area.bottom() - 3.0;
            let size = text::fit_size(&self.x.label, LABEL_PX, area.w, 8.0);
            text::draw_text(pm, &self.x.label, cx, y, size, draw::TEXT, Anchor::Bottom);
        }
        if !self.y.label.is_empty() {
            let x = area.x + 3.0 + 0.5 * text::line_height(LABEL_PX);
            let cy = p.y + 0.5 * p.h;
            let size = text::fit_size(&self.y.label, LABEL_PX, area.h, 8.0);
            text::draw_text_rotated(pm, &self.y.label, x, cy, size, draw::TEXT, Anchor::Center);
        }
    }

    /// Pixel x of a data x.
    pub fn px_x(&self, x: f64) -> f32 {
        self.plot.x + (self.x.fraction(x) * f64::from(self.plot.w)) as f32
    }

    /// Pixel y of a data y.
    pub fn px_y(&self, y: f64) -> f32 {
        self.plot.bottom() - (self.y.fraction(y) * f64::from(self.plot.h)) as f32
    }

    /// Pixel position of a data point.
    pub fn px(&self, x: f64, y: f64) -> (f32, f32) {
        (self.px_x(x), self.px_y(y))
    }

    fn to_px(&self, points: &[(f64, f64)]) -> Vec<(f32, f32)> {
        points.iter().map(|&(x, y)| self.px(x, y)).collect()
    }

    /// A line through the data points (non-finite points break it).
    pub fn line(&self, canvas: &mut Canvas, points: &[(f64, f64)], pen: Pen) {
        draw::polyline(canvas.pixmap_mut(), &self.to_px(points), pen);
    }

    /// A step line: each value holds until the next point's x ("post" steps).
    pub fn step(&self, canvas: &mut Canvas, points: &[(f64, f64)], pen: Pen) {
        let mut pts = Vec::with_capacity(2 * points.len());
        for (i, &(x, y)) in points.iter().enumerate() {
            if i > 0 {
                pts.push(self.px(x, points[i - 1].1));
            }
            pts.push(self.px(x, y));
        }
        draw::polyline(canvas.pixmap_mut(), &pts, pen);
    }

    /// A marker at each data point.
    pub fn scatter(&self, canvas: &mut Canvas, points: &[(f64, f64)], marker: Marker) {
        let pm = canvas.pixmap_mut();
        for &(x, y) in points {
            let (px, py) = self.px(x, y);
            draw::marker(pm, px, py, marker);
        }
    }

    /// Grouped bars: group `g` is centred at `centers[g]` and holds one bar per series
    /// (`values[g][s]`, coloured `colors[s % colors.len()]`), side by side within `group_width`
    /// data units. Bars start at 0 (clamped into the y range).
    pub fn bars(
        &self,
        canvas: &mut Canvas,
        centers: &[f64],
        values: &[Vec<f64>],
        group_width: f64,
        colors: &[Rgba],
    ) {
        let base = 0.0f64.clamp(self.y.min, self.y.max);
        let pm = canvas.pixmap_mut();
        for (&cx, group) in centers.iter().zip(values) {
            let n = group.len().max(1) as f64;
            let bar_w = group_width / n;
            for (s, &v) in group.iter().enumerate() {
                if !v.is_finite() {
                    continue;
                }
                let x0 = cx - 0.5 * group_width + s as f64 * bar_w;
                let v = v.clamp(self.y.min, self.y.max);
                let (l, r) = (self.px_x(x0 + 0.06 * bar_w), self.px_x(x0 + 0.94 * bar_w));
                let (t, b) = (self.px_y(v.max(base)), self.px_y(v.min(base)));
                let color = colors
                    .get(s % colors.len().max(1))
                    .copied()
                    .unwrap_or(draw::BLUE);
                draw::fill_rect(pm, PxRect::new(l, t, r - l, b - t), color);
            }
        }
    }

    /// A horizontal reference line at data `y` across the plot, with a label above its right end.
    pub fn hline(&self, canvas: &mut Canvas, y: f64, pen: Pen, label: &str) {
        let py = crisp(self.px_y(y));
        let p = self.plot;
        let pm = canvas.pixmap_mut();
        draw::line(pm, p.x, py, p.right(), py, pen);
        if !label.is_empty() {
            let c = draw::mix(pen.color, draw::BLACK, 0.2);
            text::draw_text(
                pm,
                label,
                p.right() - 4.0,
                py - 2.0,
                NOTE_PX,
                c,
                Anchor::BottomRight,
            );
        }
    }

    /// A vertical reference line at data `x` across the plot, with a label beside its top end.
    pub fn vline(&self, canvas: &mut Canvas, x: f64, pen: Pen, label: &str) {
        let px = crisp(self.px_x(x));
        let p = self.plot;
        let pm = canvas.pixmap_mut();
        draw::line(pm, px, p.y, px, p.bottom(), pen);
        if !label.is_empty() {
            let c = draw::mix(pen.color, draw::BLACK, 0.2);
            text::draw_text(pm, label, px + 4.0, p.y + 4.0, NOTE_PX, c, Anchor::TopLeft);
        }
    }

    /// Text at a data point, offset by `(dx, dy)` pixels.
    #[allow(clippy::too_many_arguments)]
    pub fn annotate(
        &self,
        canvas: &mut Canvas,
        x: f64,
        y: f64,
        dx: f32,
        dy: f32,
        s: &str,
        color: Rgba,
        anchor: Anchor,
    ) -> PxRect {
        let (px, py) = self.px(x, y);
        canvas.text(s, px + dx, py + dy, NOTE_PX, color, anchor)
    }

    /// A legend in a corner of the plot area.
    pub fn legend(&self, canvas: &mut Canvas, corner: Corner, entries: &[LegendEntry]) -> PxRect {
        legend(canvas, self.plot.shrink(6.0), corner, entries)
    }
}

/// Moves a coordinate onto a pixel centre so 1 px lines are crisp.
fn crisp(v: f32) -> f32 {
    v.floor() + 0.5
}

/// Snaps a rectangle's edges onto pixel centres (so a 1 px outline is crisp).
pub fn snap(r: PxRect) -> PxRect {
    let x0 = crisp(r.x);
    let y0 = crisp(r.y);
    let x1 = crisp(r.right());
    let y1 = crisp(r.bottom());
    PxRect::new(x0, y0, x1 - x0, y1 - y0)
}

/// A boxed legend placed in a corner of `within`; returns the legend's box.
pub fn legend(
    canvas: &mut Canvas,
    within: PxRect,
    corner: Corner,
    entries: &[LegendEntry],
) -> PxRect {
    if entries.is_empty() {
        return PxRect::new(within.x, within.y, 0.0, 0.0);
    }
    const SYMBOL_W: f32 = 24.0;
    const PAD: f32 = 6.0;
    let row_h = text::line_height(NOTE_PX) + 4.0;
    let label_w = entries
        .iter()
        .map(|e| text::text_width(&e.label, NOTE_PX))
        .fold(0.0f32, f32::max);
    let w = PAD + SYMBOL_W + 6.0 + label_w + PAD;
    let h = 2.0 * PAD - 4.0 + row_h * entries.len() as f32;
    let x = match corner {
        Corner::TopLeft | Corner::BottomLeft => within.x,
        Corner::TopRight | Corner::BottomRight => within.right() - w,
    };
    let y = match corner {
        Corner::TopLeft | Corner::TopRight => within.y,
        Corner::BottomLeft | Corner::BottomRight => within.bottom() - h,
    };
    let boxr = snap(PxRect::new(x, y, w, h));
    let pm = canvas.pixmap_mut();
    draw::fill_rect(pm, boxr, [255, 255, 255, 235]);
    draw::stroke_rect(pm, boxr, Pen::solid([200, 200, 200, 255], 1.0));
    for (i, e) in entries.iter().enumerate() {
        let cy = boxr.y + PAD - 2.0 + row_h * (i as f32 + 0.5);
        let sx = boxr.x + PAD;
        match e.symbol {
            LegendSymbol::Line(pen) => draw::line(pm, sx, cy, sx + SYMBOL_W, cy, pen),
            LegendSymbol::Marker(m) => draw::marker(pm, sx + 0.5 * SYMBOL_W, cy, m),
            LegendSymbol::LineMarker(pen, m) => {
                draw::line(pm, sx, cy, sx + SYMBOL_W, cy, pen);
                draw::marker(pm, sx + 0.5 * SYMBOL_W, cy, m);
            }
            LegendSymbol::Swatch(c) => {
                let s = row_h - 6.0;
                let r = PxRect::new(sx + 0.5 * (SYMBOL_W - s), cy - 0.5 * s, s, s);
                draw::fill_rect(pm, r, c);
            }
        }
        let tx = sx + SYMBOL_W + 6.0;
        text::draw_text(pm, &e.label, tx, cy, NOTE_PX, draw::TEXT, Anchor::Left);
    }
    boxr
}

// ---------------------------------------------------------------------------------------------
// Small multiples

/// Rows and columns for `n` panels with at most `max_cols` columns: as few rows as possible, and
/// the panels spread evenly over them (4 panels with at most 3 columns give 2 × 2, not 3 + 1).
pub fn grid_shape(n: usize, max_cols: usize) -> (usize, usize) {
    if n == 0 {
        return (0, 0);
    }
    let rows = n.div_ceil(max_cols.max(1));
    (rows, n.div_ceil(rows))
}

/// `n` equal cells filling `area` in row-major order with `cols` columns and `gap_px` between
/// cells.
pub fn grid_cells(area: PxRect, n: usize, cols: usize, gap_px: f32) -> Vec<PxRect> {
    if n == 0 {
        return Vec::new();
    }
    let cols = cols.clamp(1, n);
    let rows = n.div_ceil(cols);
    let w = (area.w - gap_px * (cols - 1) as f32) / cols as f32;
    let h = (area.h - gap_px * (rows - 1) as f32) / rows as f32;
    (0..n)
        .map(|i| {
            let (r, c) = (i / cols, i % cols);
            PxRect::new(
                area.x + c as f32 * (w + gap_px),
                area.y + r as f32 * (h + gap_px),
                w,
                h,
            )
        })
        .collect()
}

mod heatmaps;
mod ring;
#[cfg(test)]
mod tests;
