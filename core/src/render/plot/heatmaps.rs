//! Heatmaps: colour scales, the cell matrix with its labels, and the colour bar.

use super::super::draw::{self, Pen};
use super::super::text::{self, Anchor};
use super::super::{Pixmap, PxRect, Rgba};
use super::{
    crisp, format_number, nice_step, snap, ticks_with_step, Canvas, LABEL_PX, TICK_GAP, TICK_LEN,
    TICK_PX,
};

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
    let grid = HeatmapGrid::fit(area, h);
    let pm = canvas.pixmap_mut();
    draw_heatmap_cells(pm, &grid, h);
    draw_heatmap_labels(pm, area, &grid, h);
    grid.layout
}

/// A heatmap's cells fitted into its area: where they are, the size of one cell, and the width
/// of the widest row label.
struct HeatmapGrid {
    layout: HeatmapLayout,
    cw: f32,
    ch: f32,
    row_w: f32,
}

impl HeatmapGrid {
    /// The cells in `area` minus room for the labels, each at most `max_cell_px`.
    fn fit(area: PxRect, h: &Heatmap) -> HeatmapGrid {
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
        HeatmapGrid {
            layout: HeatmapLayout { cells, rows, cols },
            cw,
            ch,
            row_w,
        }
    }
}

/// The cells of a heatmap (with their values when annotated), thin white separators when there
/// is room, and the frame.
fn draw_heatmap_cells(pm: &mut Pixmap, grid: &HeatmapGrid, h: &Heatmap) {
    let layout = &grid.layout;
    let (rows, cols, cells) = (layout.rows, layout.cols, layout.cells);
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
    if grid.cw >= 8.0 && grid.ch >= 8.0 {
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
}

/// The row and column labels of a heatmap (thinned out to fit) and its axis labels.
fn draw_heatmap_labels(pm: &mut Pixmap, area: PxRect, grid: &HeatmapGrid, h: &Heatmap) {
    let layout = &grid.layout;
    let (rows, cols, cells) = (layout.rows, layout.cols, layout.cells);
    let tick_h = text::line_height(TICK_PX);
    let label_h = text::line_height(LABEL_PX);
    // Row labels.
    let stride = label_stride(tick_h, grid.ch);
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
    let stride = label_stride(col_w, grid.cw);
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
        let x = cells.x - 5.0 - grid.row_w - 6.0 - 0.5 * label_h;
        let cy = cells.y + 0.5 * cells.h;
        let size = text::fit_size(h.y_label, LABEL_PX, cells.h.max(area.h * 0.8), 8.0);
        text::draw_text_rotated(pm, h.y_label, x, cy, size, draw::TEXT, Anchor::Center);
    }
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
