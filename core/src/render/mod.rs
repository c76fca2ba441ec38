//! Rendering: the paper's figures 5-8 and the world view, drawn into a [`tiny_skia::Pixmap`].
//!
//! Everything here takes plain values and returns pixels (or PNG bytes); nothing touches files,
//! clocks or the browser, so the same code draws the native reports and the web page.
//!
//! - [`text`]: the bundled DejaVu Sans subset and glyph drawing (horizontal and rotated 90°).
//! - [`draw`]: pens, colours and primitive shapes on a pixmap.
//! - [`plot`]: a small charting layer: [`plot::Canvas`], panels, axes with nice ticks, lines,
//!   steps, markers, grouped bars, reference lines, heatmaps with colour bars, polar ring plots,
//!   legends and grids of small multiples.
//! - [`figures`]: the paper's figures from plain data (cumulative contribution, principal
//!   components, transition probabilities, mean sonar rings).
//! - [`editor`]: the world editor's picture of a raw world spec (grid, vertex handles).
//! - [`ring`]: the robot panel's sonar ring display (the latest scan around the robot).
//! - [`scene`]: the world view ([`scene::View`] maps world centimetres, y up, to pixels, y down):
//!   walls, regions, the robot, sonar cones, trajectories and the paper's Fig. 7.
//!
//! Pixel frame: origin at the top-left corner, x right, y down, in `f32` pixels; a pixel's centre
//! is at `(i + 0.5, j + 0.5)`. Colours are straight (not premultiplied) RGBA bytes, [`Rgba`].

pub mod draw;
pub mod editor;
pub mod figures;
pub mod plot;
pub mod ring;
pub mod scene;
pub mod text;
pub mod world_view;

pub use tiny_skia::Pixmap;

/// A straight-alpha RGBA colour: `[red, green, blue, alpha]`, each 0-255.
pub type Rgba = [u8; 4];

/// An axis-aligned rectangle in pixels (x right, y down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PxRect {
    /// Left edge.
    pub x: f32,
    /// Top edge.
    pub y: f32,
    /// Width (never negative once built through the methods here).
    pub w: f32,
    /// Height (never negative once built through the methods here).
    pub h: f32,
}

impl PxRect {
    /// A rectangle from its top-left corner and size; negative sizes become 0.
    pub fn new(x: f32, y: f32, w: f32, h: f32) -> Self {
        Self {
            x,
            y,
            w: w.max(0.0),
            h: h.max(0.0),
        }
    }

    /// The rectangle covering a whole pixmap.
    pub fn of_pixmap(pixmap: &Pixmap) -> Self {
        Self::new(0.0, 0.0, pixmap.width() as f32, pixmap.height() as f32)
    }

    /// Right edge.
    pub fn right(&self) -> f32 {
        self.x + self.w
    }

    /// Bottom edge.
    pub fn bottom(&self) -> f32 {
        self.y + self.h
    }

    /// Centre point.
    pub fn center(&self) -> (f32, f32) {
        (self.x + 0.5 * self.w, self.y + 0.5 * self.h)
    }

    /// The rectangle shrunk by the given margins (clamped so the size stays non-negative).
    pub fn inset(&self, left: f32, top: f32, right: f32, bottom: f32) -> Self {
        Self::new(
            self.x + left,
            self.y + top,
            self.w - left - right,
            self.h - top - bottom,
        )
    }

    /// The same margin on all four sides.
    pub fn shrink(&self, margin: f32) -> Self {
        self.inset(margin, margin, margin, margin)
    }

    /// Splits off a strip of height `h` at the top: `(top strip, rest)`.
    pub fn split_top(&self, h: f32) -> (Self, Self) {
        let h = h.clamp(0.0, self.h);
        (
            Self::new(self.x, self.y, self.w, h),
            Self::new(self.x, self.y + h, self.w, self.h - h),
        )
    }

    /// Splits off a strip of height `h` at the bottom: `(rest, bottom strip)`.
    pub fn split_bottom(&self, h: f32) -> (Self, Self) {
        let h = h.clamp(0.0, self.h);
        (
            Self::new(self.x, self.y, self.w, self.h - h),
            Self::new(self.x, self.bottom() - h, self.w, h),
        )
    }

    /// Splits off a strip of width `w` at the right: `(rest, right strip)`.
    pub fn split_right(&self, w: f32) -> (Self, Self) {
        let w = w.clamp(0.0, self.w);
        (
            Self::new(self.x, self.y, self.w - w, self.h),
            Self::new(self.right() - w, self.y, w, self.h),
        )
    }

    /// Whether a point lies inside (edges included).
    pub fn contains(&self, x: f32, y: f32) -> bool {
        x >= self.x && x <= self.right() && y >= self.y && y <= self.bottom()
    }
}

/// What can go wrong while rendering.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// tiny-skia refused to allocate a pixmap of this size (zero, or more than `i32::MAX` bytes).
    #[error("cannot allocate a {width}×{height} px image (sides must be non-zero and the image below 2 GiB)")]
    CanvasSize {
        /// Requested width in pixels.
        width: u32,
        /// Requested height in pixels.
        height: u32,
    },
    /// The PNG encoder failed.
    #[error("PNG encoding of a {width}×{height} px image failed: {reason}")]
    PngEncode {
        /// Image width in pixels.
        width: u32,
        /// Image height in pixels.
        height: u32,
        /// The encoder's own message.
        reason: String,
    },
}

/// A new pixmap of the given size filled with `background`.
pub fn new_pixmap(width: u32, height: u32, background: Rgba) -> Result<Pixmap, RenderError> {
    let mut pixmap = Pixmap::new(width, height).ok_or(RenderError::CanvasSize { width, height })?;
    pixmap.fill(draw::color(background));
    Ok(pixmap)
}

/// Encodes a pixmap as PNG bytes (the `png` feature, on by default).
#[cfg(feature = "png")]
pub fn encode_png(pixmap: &Pixmap) -> Result<Vec<u8>, RenderError> {
    pixmap.encode_png().map_err(|e| RenderError::PngEncode {
        width: pixmap.width(),
        height: pixmap.height(),
        reason: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rect_splits_cover_the_rect() {
        let r = PxRect::new(10.0, 20.0, 100.0, 50.0);
        let (top, rest) = r.split_top(15.0);
        assert_eq!(top, PxRect::new(10.0, 20.0, 100.0, 15.0));
        assert_eq!(rest, PxRect::new(10.0, 35.0, 100.0, 35.0));
        let (left, right) = r.split_right(30.0);
        assert_eq!(left.w + right.w, 100.0);
        assert_eq!(right.x, 80.0);
        assert_eq!(r.inset(200.0, 0.0, 0.0, 0.0).w, 0.0);
    }

    #[cfg(feature = "png")]
    #[test]
    fn zero_sized_pixmap_is_an_error_and_png_round_trips() -> Result<(), RenderError> {
        assert!(matches!(
            new_pixmap(0, 10, draw::WHITE),
            Err(RenderError::CanvasSize {
                width: 0,
                height: 10
            })
        ));
        let pixmap = new_pixmap(7, 5, [10, 20, 30, 255])?;
        let png = encode_png(&pixmap)?;
        assert_eq!(&png[1..4], b"PNG");
        Ok(())
    }
}
