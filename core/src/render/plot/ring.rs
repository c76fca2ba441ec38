//! The polar ring plot: values at bearings as a closed polygon over spokes and range circles.

use super::super::draw::{self, Pen};
use super::super::text::{self, Anchor};
use super::super::{PxRect, Rgba};
use super::{format_number, nice_step, ticks_with_step, Canvas, NOTE_PX, TICK_PX};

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
