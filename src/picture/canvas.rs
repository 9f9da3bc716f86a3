//! A metres-to-pixels transform for bird's-eye pictures (y up in the world, down in the image), and
//! the one-time registration of the embedded font.

use std::sync::Once;

use crate::map::{Map, Vec2};

/// Maps world metres onto an image.
#[derive(Debug, Clone, Copy)]
pub struct Canvas {
    /// Image width (px).
    pub width: u32,
    /// Image height (px).
    pub height: u32,
    lo: Vec2,
    scale: f32,
    margin: f32,
}

static FONT: Once = Once::new();

/// Registers the embedded DejaVu Sans as plotters' `sans-serif`, once per process.
pub fn register_font() {
    FONT.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            plotters::style::FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

impl Canvas {
    /// A canvas showing the box `lo..hi` (m) with `pad` metres around it, `size` pixels on the longer
    /// side.
    pub fn fit(lo: Vec2, hi: Vec2, size: u32, pad: f32) -> Self {
        register_font();
        let (w, h) = (
            (hi[0] - lo[0]).max(1.0) + 2.0 * pad,
            (hi[1] - lo[1]).max(1.0) + 2.0 * pad,
        );
        let scale = size as f32 / w.max(h);
        Self {
            width: (w * scale).ceil() as u32,
            height: (h * scale).ceil() as u32,
            lo: [lo[0] - pad, lo[1] - pad],
            scale,
            margin: 0.0,
        }
    }

    /// A canvas showing the whole of `map` with 20 m around it, `size` pixels on the longer side.
    pub fn of_map(map: &Map, size: u32) -> Self {
        let (lo, hi) = map.bounds();
        Self::fit(lo, hi, size, 20.0)
    }

    /// Pixel of a world point.
    pub fn px(&self, p: Vec2) -> (i32, i32) {
        let x = (p[0] - self.lo[0]) * self.scale + self.margin;
        let y = self.height as f32 - (p[1] - self.lo[1]) * self.scale - self.margin;
        (x.round() as i32, y.round() as i32)
    }

    /// Pixels spanned by `m` metres.
    pub fn metres_px(&self, m: f32) -> u32 {
        (m * self.scale).round().max(1.0) as u32
    }

    /// A font size (px) for text about `m` metres tall, kept readable.
    pub fn font_px(&self, m: f32) -> f64 {
        (m * self.scale).clamp(9.0, 22.0) as f64
    }
}
