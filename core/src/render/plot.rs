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
// Heatmaps

/// Blue - white - red, after ColorBrewer RdBu (7 classes), low to high.
const DIVERGING_STOPS: [Rgba; 7] = [
    [33, 102, 172, 255],
    [103, 169, 207, 255],
    [209, 229, 240, 255],
    [247, 247, 247, 255],
    [253, 219, 199, 255],
    [239, 138, 98, 255],
    [178, 24, 43, 255],
];

/// White - blue, after ColorBrewer Blues, low to high.
const SEQUENTIAL_STOPS: [Rgba; 6] = [
    [247, 251, 255, 255],
    [208, 225, 242, 255],
    [148, 196, 223, 255],
    [74, 152, 201, 255],
    [23, 100, 171, 255],
    [8, 48, 107, 255],
];

/// Piecewise-linear colour ramp, `t` in 0..=1.
fn ramp(stops: &[Rgba], t: f64) -> Rgba {
    let n = stops.len();
    if n == 0 {
        return draw::GREY;
    }
    let t = t.clamp(0.0, 1.0) * (n - 1) as f64;
    let i = (libm::floor(t) as usize).min(n.saturating_sub(2));
    match (stops.get(i), stops.get(i + 1)) {
        (Some(&a), Some(&b)) => draw::mix(a, b, t - i as f64),
        (Some(&a), None) => a,
        _ => draw::GREY,
    }
}

/// Maps values to colours.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ColorScale {
    /// Blue (−limit) - white (0) - red (+limit); values beyond the limit saturate.
    Diverging {
        /// Magnitude mapped to the saturated ends (taken as 1 if not positive).
        limit: f64,
    },
    /// White (0) to dark blue (`max`).
    Sequential {
        /// Value mapped to the darkest colour (taken as 1 if not positive).
        max: f64,
    },
}

impl ColorScale {
    /// The value range the scale covers.
    pub fn range(&self) -> (f64, f64) {
        match *self {
            ColorScale::Diverging { limit } => {
                let l = if limit.is_finite() && limit > 0.0 {
                    limit
                } else {
                    1.0
                };
                (-l, l)
            }
            ColorScale::Sequential { max } => (
                0.0,
                if max.is_finite() && max > 0.0 {
                    max
                } else {
                    1.0
                },
            ),
        }
    }

    /// The colour of a value (grey for NaN).
    pub fn color(&self, v: f64) -> Rgba {
        if v.is_nan() {
            return draw::GREY;
        }
        let (lo, hi) = self.range();
        let t = (v - lo) / (hi - lo);
        match self {
            ColorScale::Diverging { .. } => ramp(&DIVERGING_STOPS, t),
            ColorScale::Sequential { .. } => ramp(&SEQUENTIAL_STOPS, t),
        }
    }
}

/// What a heatmap shows: a matrix of optional values (`None` cells are drawn grey) with row and
/// column labels.
#[derive(Debug, Clone, PartialEq)]
pub struct Heatmap<'a> {
    /// Values by `[row][column]`; rows may have different lengths (missing cells are `None`).
    pub values: &'a [Vec<Option<f64>>],
    /// Colour scale.
    pub scale: ColorScale,
    /// One label per row (shown left of the rows; thinned out if they do not fit).
    pub row_labels: &'a [String],
    /// One label per column (shown below the columns; thinned out if they do not fit).
    pub col_labels: &'a [String],
    /// Label under the column labels.
    pub x_label: &'a str,
    /// Label left of the row labels (rotated).
    pub y_label: &'a str,
    /// Print each value in its cell with this many decimals.
    pub annotate: Option<usize>,
    /// Largest cell size `(width, height)` in pixels; a smaller grid is centred horizontally and
    /// kept at the top of the area, with its labels next to it.
    pub max_cell_px: Option<(f32, f32)>,
}

/// Where a heatmap's cells ended up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeatmapLayout {
    /// The rectangle covered by the cells.
    pub cells: PxRect,
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
}

impl HeatmapLayout {
    /// The rectangle of one cell.
    pub fn cell(&self, row: usize, col: usize) -> PxRect {
        let cw = self.cells.w / self.cols.max(1) as f32;
        let ch = self.cells.h / self.rows.max(1) as f32;
        PxRect::new(
            self.cells.x + cw * col as f32,
            self.cells.y + ch * row as f32,
            cw,
            ch,
        )
    }

    /// The rectangle of a whole row.
    pub fn row(&self, row: usize) -> PxRect {
        let c = self.cell(row, 0);
        PxRect::new(self.cells.x, c.y, self.cells.w, c.h)
    }
}

/// Shows every `k`-th label so that labels of this extent fit cells of `cell` pixels.
fn label_stride(max_label: f32, cell: f32) -> usize {
    if cell <= 0.0 {
        return usize::MAX;
    }
    let mut k = 1usize;
    while max_label + 3.0 > cell * k as f32 && k < 10_000 {
        k = match k {
            1 => 2,
            2 => 5,
            _ => k * 2,
        };
    }
    k
}

/// Draws a heatmap inside `area` (labels included) and returns where the cells are.
pub fn heatmap(canvas: &mut Canvas, area: PxRect, h: &Heatmap) -> HeatmapLayout {
    let rows = h.values.len();
    let cols = h.values.iter().map(Vec::len).max().unwrap_or(0);
    let tick_h = text::line_height(TICK_PX);
    let label_h = text::line_height(LABEL_PX);
    let row_w = h
        .row_labels
        .iter()
        .map(|s| text::text_width(s, TICK_PX))
        .fold(0.0f32, f32::max);
    let left =
        2.0 + if h.y_label.is_empty() {
            0.0
        } else {
            label_h + 6.0
        } + row_w
            + 5.0;
    let bottom =
        4.0 + if h.col_labels.is_empty() {
            0.0
        } else {
            tick_h + 4.0
        } + if h.x_label.is_empty() {
            0.0
        } else {
            label_h + 4.0
        };
    let inner = area.inset(left, 2.0, 2.0, bottom);
    let (mut cw, mut ch) = (inner.w / cols.max(1) as f32, inner.h / rows.max(1) as f32);
    if let Some((mw, mh)) = h.max_cell_px {
        cw = cw.min(mw);
        ch = ch.min(mh);
    }
    let gw = cw * cols as f32;
    let gh = ch * rows as f32;
    let cells = PxRect::new(
        (inner.x + 0.5 * (inner.w - gw)).round(),
        inner.y.round(),
        gw,
        gh,
    );
    let layout = HeatmapLayout { cells, rows, cols };
    let pm = canvas.pixmap_mut();
    // Cells.
    for r in 0..rows {
        for c in 0..cols {
            let v = h
                .values
                .get(r)
                .and_then(|row| row.get(c))
                .copied()
                .flatten();
            let fill = match v {
                Some(v) => h.scale.color(v),
                None => draw::LIGHT_GREY,
            };
            let rect = layout.cell(r, c);
            draw::fill_rect_crisp(pm, rect, fill);
            if let (Some(v), Some(decimals)) = (v, h.annotate) {
                if v.abs() < 0.5 * libm::pow(10.0, -(decimals as f64)) {
                    continue;
                }
                let s = format_number(v, libm::pow(10.0, -(decimals as f64)));
                let size = text::fit_size(&s, TICK_PX.min(0.62 * rect.h), rect.w - 3.0, 6.0);
                let color = if draw::luma(fill) < 0.55 {
                    draw::WHITE
                } else {
                    draw::TEXT
                };
                let (cx, cy) = rect.center();
                text::draw_text(pm, &s, cx, cy, size, color, Anchor::Center);
            }
        }
    }
    // Thin white separators between cells when there is room.
    if cw >= 8.0 && ch >= 8.0 {
        let sep = Pen::solid(draw::WHITE, 1.0);
        for c in 1..cols {
            let x = layout.cell(0, c).x.round();
            draw::line(pm, x, cells.y, x, cells.bottom(), sep);
        }
        for r in 1..rows {
            let y = layout.cell(r, 0).y.round();
            draw::line(pm, cells.x, y, cells.right(), y, sep);
        }
    }
    draw::stroke_rect(pm, snap(cells), Pen::solid([150, 150, 150, 255], 1.0));
    // Row labels.
    let stride = label_stride(tick_h, ch);
    for (r, s) in h.row_labels.iter().enumerate().take(rows) {
        if r % stride != 0 {
            continue;
        }
        let cy = layout.cell(r, 0).center().1;
        text::draw_text(
            pm,
            s,
            cells.x - 5.0,
            cy,
            TICK_PX,
            draw::TEXT_MUTED,
            Anchor::Right,
        );
    }
    // Column labels.
    let col_w = h
        .col_labels
        .iter()
        .map(|s| text::text_width(s, TICK_PX))
        .fold(0.0f32, f32::max);
    let stride = label_stride(col_w, cw);
    for (c, s) in h.col_labels.iter().enumerate().take(cols) {
        if c % stride != 0 {
            continue;
        }
        let cx = layout.cell(0, c).center().0;
        let y = cells.bottom() + 4.0;
        text::draw_text(pm, s, cx, y, TICK_PX, draw::TEXT_MUTED, Anchor::Top);
    }
    if !h.x_label.is_empty() {
        let cx = cells.x + 0.5 * cells.w;
        let size = text::fit_size(h.x_label, LABEL_PX, area.w, 8.0);
        let y = cells.bottom()
            + 4.0
            + if h.col_labels.is_empty() {
                0.0
            } else {
                tick_h + 4.0
            };
        text::draw_text(pm, h.x_label, cx, y, size, draw::TEXT, Anchor::Top);
    }
    if !h.y_label.is_empty() {
        let x = cells.x - 5.0 - row_w - 6.0 - 0.5 * label_h;
        let cy = cells.y + 0.5 * cells.h;
        let size = text::fit_size(h.y_label, LABEL_PX, cells.h.max(area.h * 0.8), 8.0);
        text::draw_text_rotated(pm, h.y_label, x, cy, size, draw::TEXT, Anchor::Center);
    }
    layout
}

/// Width a vertical [`colorbar`] needs for this scale and label.
pub fn colorbar_width(scale: ColorScale, label: &str) -> f32 {
    let (lo, hi) = scale.range();
    let step = nice_step(hi - lo, 4);
    let tick_w = ticks_with_step(lo, hi, step)
        .iter()
        .map(|t| text::text_width(&format_number(*t, step), TICK_PX))
        .fold(0.0f32, f32::max);
    let label_w = if label.is_empty() {
        0.0
    } else {
        text::line_height(LABEL_PX) + 6.0
    };
    4.0 + 14.0 + TICK_LEN + TICK_GAP + tick_w + label_w + 4.0
}

/// Draws a vertical colour bar (high values at the top) with ticks and a rotated label inside
/// `area`; returns the bar's rectangle.
pub fn colorbar(canvas: &mut Canvas, area: PxRect, scale: ColorScale, label: &str) -> PxRect {
    let (lo, hi) = scale.range();
    let tick_h = text::line_height(TICK_PX);
    let bar = PxRect::new(area.x + 4.0, area.y + tick_h, 14.0, area.h - 2.0 * tick_h);
    let pm = canvas.pixmap_mut();
    let rows = bar.h.max(0.0).floor() as usize;
    for j in 0..rows {
        let t = 1.0 - (j as f64 + 0.5) / rows.max(1) as f64;
        let v = lo + t * (hi - lo);
        let r = PxRect::new(bar.x, bar.y + j as f32, bar.w, 1.0);
        draw::fill_rect_crisp(pm, r, scale.color(v));
    }
    let bar = PxRect::new(bar.x, bar.y, bar.w, rows as f32);
    draw::stroke_rect(pm, snap(bar), Pen::solid([150, 150, 150, 255], 1.0));
    let step = nice_step(hi - lo, 4);
    let axis = Pen::solid(draw::AXIS, 1.0);
    let mut tick_right = bar.right();
    for t in ticks_with_step(lo, hi, step) {
        let y = crisp(bar.bottom() - ((t - lo) / (hi - lo)) as f32 * bar.h);
        draw::line(pm, bar.right(), y, bar.right() + TICK_LEN, y, axis);
        let s = format_number(t, step);
        let x = bar.right() + TICK_LEN + TICK_GAP;
        let b = text::draw_text(pm, &s, x, y, TICK_PX, draw::TEXT_MUTED, Anchor::Left);
        tick_right = tick_right.max(b.right());
    }
    if !label.is_empty() {
        let x = tick_right + 6.0 + 0.5 * text::line_height(LABEL_PX);
        let cy = bar.y + 0.5 * bar.h;
        let size = text::fit_size(label, LABEL_PX, bar.h, 8.0);
        text::draw_text_rotated(pm, label, x, cy, size, draw::TEXT, Anchor::Center);
    }
    bar
}

// ---------------------------------------------------------------------------------------------
// Polar ring plot

/// A polar plot of values at bearings: bearing 0 points up, positive bearings turn
/// counter-clockwise (to the left), the value is the distance from the centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RingAxes {
    /// Centre in pixels.
    pub center: (f32, f32),
    /// Radius of the outer circle (`max_value`) in pixels.
    pub radius_px: f32,
    /// Value at the outer circle.
    pub max_value: f64,
    /// Spacing of the range circles.
    pub circle_step: f64,
}

impl RingAxes {
    /// Lays out a ring plot inside `area` and draws its grid: spokes at `bearings_rad`, circles
    /// every `circle_step` (a nice step if not positive) and the bearing labels 0°, 90°, 180°,
    /// −90° outside. Draw the data next, then call [`RingAxes::finish`] for the range labels and
    /// the heading arrow on top.
    pub fn new(
        canvas: &mut Canvas,
        area: PxRect,
        max_value: f64,
        bearings_rad: &[f64],
        circle_step: f64,
    ) -> Self {
        let max_value = if max_value.is_finite() && max_value > 0.0 {
            max_value
        } else {
            1.0
        };
        let circle_step = if circle_step.is_finite() && circle_step > 0.0 {
            circle_step
        } else {
            nice_step(max_value, 4)
        };
        let margin_x = text::text_width("\u{2212}90°", TICK_PX) + 6.0;
        let margin_y = text::line_height(TICK_PX) + 4.0;
        let radius_px = (0.5 * area.w - margin_x)
            .min(0.5 * area.h - margin_y)
            .max(4.0);
        let ring = Self {
            center: area.center(),
            radius_px,
            max_value,
            circle_step,
        };
        let pm = canvas.pixmap_mut();
        let (cx, cy) = ring.center;
        let grid = Pen::solid(draw::GRID, 1.0);
        for &b in bearings_rad {
            let (x, y) = ring.px(b, max_value);
            draw::line(pm, cx, cy, x, y, grid);
        }
        for v in ring.circles() {
            let r = ring.radius_px * (v / max_value) as f32;
            draw::circle(
                pm,
                cx,
                cy,
                r,
                None,
                Some(Pen::solid([215, 215, 215, 255], 1.0)),
            );
        }
        let outer = Pen::solid([160, 160, 160, 255], 1.0);
        draw::circle(pm, cx, cy, ring.radius_px, None, Some(outer));
        let r = ring.radius_px + 3.0;
        let labels = [
            ("0°", cx, cy - r, Anchor::Bottom),
            ("90°", cx - r, cy, Anchor::Right),
            ("180°", cx, cy + r, Anchor::Top),
            ("\u{2212}90°", cx + r, cy, Anchor::Left),
        ];
        for (s, x, y, a) in labels {
            text::draw_text(pm, s, x, y, TICK_PX, draw::TEXT_MUTED, a);
        }
        ring
    }

    /// The values of the range circles (multiples of the step up to the maximum).
    fn circles(&self) -> Vec<f64> {
        ticks_with_step(self.circle_step, self.max_value, self.circle_step)
    }

    /// Draws what goes over the data: the range circle labels (on small white boxes, along the
    /// bearing −15°) and the heading arrow at the centre.
    pub fn finish(&self, canvas: &mut Canvas) {
        let pm = canvas.pixmap_mut();
        let label_bearing = -std::f64::consts::PI / 12.0;
        let size = NOTE_PX - 1.5;
        for v in self.circles() {
            let (lx, ly) = self.px(label_bearing, v);
            let s = format_number(v, self.circle_step);
            let b = text::text_box(&s, lx + 2.0, ly, size, Anchor::Left);
            draw::fill_rect(pm, b.inset(-1.5, 0.0, -1.5, 0.0), [255, 255, 255, 200]);
            text::draw_text(
                pm,
                &s,
                lx + 2.0,
                ly,
                size,
                [110, 110, 110, 255],
                Anchor::Left,
            );
        }
        let (cx, cy) = self.center;
        let s = (self.radius_px * 0.07).clamp(3.0, 7.0);
        let arrow = [
            (cx, cy - 1.3 * s),
            (cx + s, cy + s),
            (cx, cy + 0.4 * s),
            (cx - s, cy + s),
        ];
        draw::polygon(
            pm,
            &arrow,
            Some(draw::AXIS),
            Some(Pen::solid(draw::WHITE, 1.0)),
        );
    }

    /// Pixel position of a value at a bearing (values clamped to `0..=max_value`).
    pub fn px(&self, bearing_rad: f64, value: f64) -> (f32, f32) {
        let v = if value.is_finite() {
            value.clamp(0.0, self.max_value)
        } else {
            0.0
        };
        let r = f64::from(self.radius_px) * v / self.max_value;
        (
            self.center.0 - (r * libm::sin(bearing_rad)) as f32,
            self.center.1 - (r * libm::cos(bearing_rad)) as f32,
        )
    }

    /// The closed polygon through `values[i]` at `bearings_rad[i]`, optionally filled, with a dot
    /// at each vertex.
    pub fn ring(
        &self,
        canvas: &mut Canvas,
        bearings_rad: &[f64],
        values: &[f64],
        pen: Pen,
        fill: Option<Rgba>,
    ) {
        let pts: Vec<(f32, f32)> = bearings_rad
            .iter()
            .zip(values)
            .map(|(&b, &v)| self.px(b, v))
            .collect();
        let pm = canvas.pixmap_mut();
        draw::polygon(pm, &pts, fill, Some(pen));
        let dot = (pen.width + 1.5).max(2.5);
        for &(x, y) in &pts {
            draw::circle(pm, x, y, 0.5 * dot + 0.5, Some(pen.color), None);
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    fn non_white(pm: &Pixmap) -> usize {
        pm.pixels()
            .iter()
            .filter(|p| p.red() < 245 || p.green() < 245 || p.blue() < 245)
            .count()
    }

    #[test]
    fn nice_steps_and_ticks() {
        assert_eq!(nice_step(100.0, 5), 20.0);
        assert_eq!(nice_step(1.0, 4), 0.25);
        assert_eq!(nice_step(48.0, 5), 10.0);
        assert_eq!(
            nice_ticks(0.0, 100.0, 5),
            vec![0.0, 20.0, 40.0, 60.0, 80.0, 100.0]
        );
        assert_eq!(nice_ticks(-0.3, 0.3, 3), vec![-0.2, 0.0, 0.2]);
        assert!(ticks_with_step(0.0, 1.0, 0.0).is_empty());
        assert_eq!(format_number(0.25, 0.25), "0.25");
        assert_eq!(format_number(40.0, 20.0), "40");
        assert_eq!(format_number(-0.2, 0.1), "\u{2212}0.2");
        assert_eq!(format_number(-0.0001, 0.1), "0.0");
        assert_eq!(
            Ticks::Integer(5)
                .resolve(0.0, 3.0)
                .iter()
                .map(|t| t.0)
                .collect::<Vec<_>>(),
            vec![0.0, 1.0, 2.0, 3.0]
        );
    }

    #[test]
    fn degenerate_axes_are_widened() {
        let a = Axis::new(5.0, 5.0, "");
        assert!(a.max > a.min);
        let b = Axis::new(f64::NAN, 1.0, "");
        assert_eq!((b.min, b.max), (0.0, 1.0));
        let c = Axis::nice(0.13, 0.91, "");
        assert_eq!((c.min, c.max), (0.0, 1.0));
    }

    #[test]
    fn heat_colours_are_blue_white_red() {
        let s = ColorScale::Diverging { limit: 2.0 };
        let hot = s.color(2.0);
        let cold = s.color(-2.0);
        let mid = s.color(0.0);
        assert!(hot[0] > 150 && hot[2] < 80, "{hot:?}");
        assert!(cold[2] > 150 && cold[0] < 80, "{cold:?}");
        assert!(mid.iter().take(3).all(|&c| c > 240), "{mid:?}");
        assert_eq!(s.color(50.0), hot);
        let q = ColorScale::Sequential { max: 1.0 };
        assert!(draw::luma(q.color(1.0)) < 0.3 && draw::luma(q.color(0.0)) > 0.95);
    }

    #[test]
    fn axes_map_data_to_the_plot_rect() -> Result<(), RenderError> {
        let mut c = Canvas::new(300, 200)?;
        let area = c.area();
        let ax = Axes::new(
            &mut c,
            area,
            Axis::new(0.0, 10.0, "x"),
            Axis::new(-1.0, 1.0, "y"),
        );
        let (x0, y0) = ax.px(0.0, -1.0);
        let (x1, y1) = ax.px(10.0, 1.0);
        assert!((x0 - ax.plot.x).abs() < 1e-3 && (y0 - ax.plot.bottom()).abs() < 1e-3);
        assert!((x1 - ax.plot.right()).abs() < 1e-3 && (y1 - ax.plot.y).abs() < 1e-3);
        assert!(ax.plot.x > 20.0 && ax.plot.bottom() < 180.0);
        let before = non_white(c.pixmap());
        ax.line(
            &mut c,
            &[(0.0, 0.0), (10.0, 0.5)],
            Pen::solid(draw::BLUE, 2.0),
        );
        assert!(non_white(c.pixmap()) > before + 100);
        Ok(())
    }

    #[test]
    fn heatmap_cells_take_scale_colours() -> Result<(), RenderError> {
        let mut c = Canvas::new(200, 150)?;
        let values = vec![vec![Some(1.0), Some(-1.0)], vec![None, Some(0.0)]];
        let labels = vec!["a".to_string(), "b".to_string()];
        let area = c.area();
        let layout = heatmap(
            &mut c,
            area,
            &Heatmap {
                values: &values,
                scale: ColorScale::Diverging { limit: 1.0 },
                row_labels: &labels,
                col_labels: &labels,
                x_label: "col",
                y_label: "row",
                annotate: None,
                max_cell_px: None,
            },
        );
        let at = |r: usize, col: usize| {
            let (x, y) = layout.cell(r, col).center();
            c.pixmap()
                .pixel(x as u32, y as u32)
                .map(|p| [p.red(), p.green(), p.blue()])
        };
        let red = at(0, 0).unwrap_or_default();
        let blue = at(0, 1).unwrap_or_default();
        let grey = at(1, 0).unwrap_or_default();
        assert!(red[0] > 150 && red[2] < 80, "{red:?}");
        assert!(blue[2] > 150 && blue[0] < 80, "{blue:?}");
        assert!(grey[0] == grey[2] && grey[0] < 240, "{grey:?}");
        Ok(())
    }

    #[test]
    fn ring_axes_put_bearing_zero_up_and_positive_left() -> Result<(), RenderError> {
        let mut c = Canvas::new(200, 200)?;
        let area = c.area();
        let ring = RingAxes::new(&mut c, area, 100.0, &[0.0, 1.0], 50.0);
        let (cx, cy) = ring.center;
        let (ux, uy) = ring.px(0.0, 100.0);
        assert!((ux - cx).abs() < 1e-3 && (cy - uy - ring.radius_px).abs() < 1e-3);
        let (lx, _) = ring.px(std::f64::consts::FRAC_PI_2, 100.0);
        assert!(lx < cx - 0.9 * ring.radius_px);
        assert_eq!(ring.px(0.0, 1e9), ring.px(0.0, 100.0));
        Ok(())
    }

    #[test]
    fn grids_cover_the_area() {
        assert_eq!(grid_shape(0, 4), (0, 0));
        assert_eq!(grid_shape(3, 4), (1, 3));
        assert_eq!(grid_shape(4, 3), (2, 2));
        assert_eq!(grid_shape(10, 4), (3, 4));
        assert_eq!(grid_shape(7, 3), (3, 3));
        assert_eq!(grid_shape(5, 1), (5, 1));
        let cells = grid_cells(PxRect::new(0.0, 0.0, 100.0, 50.0), 4, 2, 10.0);
        assert_eq!(cells.len(), 4);
        assert_eq!(cells[3], PxRect::new(55.0, 30.0, 45.0, 20.0));
    }
}
