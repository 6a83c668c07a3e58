//! The resolved geometry of a panel and the data-to-pixel maps.

use super::ticks::Tick;
use super::Scale;

/// The resolved geometry of one panel: plot area in pixels (y downwards), data ranges and
/// ticks of both axes.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Plot area: `left..right` x `top..bottom` pixels.
    pub left: i32,
    pub top: i32,
    pub right: i32,
    pub bottom: i32,
    /// The panel's whole cell (plot area plus labels and title).
    pub cell: (i32, i32, i32, i32),
    pub x_scale: Scale,
    pub y_scale: Scale,
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    pub x_ticks: Vec<Tick>,
    pub y_ticks: Vec<Tick>,
    /// Where the legend box is drawn (`None`: no legend).
    pub legend: Option<LegendBox>,
}

/// A placed legend: its pixel box and the position it resolved to (never `Auto`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegendBox {
    pub x0: i32,
    pub y0: i32,
    pub x1: i32,
    pub y1: i32,
    pub position: super::Legend,
}

/// Affine map from axis coordinates (value or log10 value) to pixels.
#[derive(Clone, Copy, Debug)]
pub(crate) struct AxisMap {
    log: bool,
    u0: f64,
    p0: f64,
    k: f64,
}

impl AxisMap {
    fn new(scale: Scale, r: (f64, f64), p0: f64, p1: f64) -> Self {
        let log = scale == Scale::Log10;
        let (u0, u1) = if log { (r.0.log10(), r.1.log10()) } else { r };
        AxisMap {
            log,
            u0,
            p0,
            k: (p1 - p0) / (u1 - u0),
        }
    }
    /// Pixel of `v`, `None` if not drawable (non-finite, or `<= 0` on a log axis).
    #[inline]
    pub(crate) fn px(&self, v: f64) -> Option<f64> {
        if !v.is_finite() || (self.log && v <= 0.0) {
            return None;
        }
        let u = if self.log { v.log10() } else { v };
        Some(self.p0 + (u - self.u0) * self.k)
    }
}

impl Frame {
    pub(crate) fn x_map(&self) -> AxisMap {
        AxisMap::new(
            self.x_scale,
            self.x_range,
            self.left as f64,
            self.right as f64,
        )
    }
    pub(crate) fn y_map(&self) -> AxisMap {
        AxisMap::new(
            self.y_scale,
            self.y_range,
            self.bottom as f64,
            self.top as f64,
        )
    }
    /// Pixel x of data value `x` (`None` if not drawable on this axis, e.g. `x <= 0` on log).
    /// Values outside the range map outside the plot area.
    pub fn x_px(&self, x: f64) -> Option<f64> {
        self.x_map().px(x)
    }
    /// Pixel y of data value `y` (pixels grow downwards).
    pub fn y_px(&self, y: f64) -> Option<f64> {
        self.y_map().px(y)
    }
    /// Pixel position of `(x, y)`.
    pub fn to_pixel(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        Some((self.x_px(x)?, self.y_px(y)?))
    }
    /// Data units per pixel on x and y (linear axes; for log axes decades per pixel).
    pub fn units_per_pixel(&self) -> (f64, f64) {
        let span = |s: Scale, r: (f64, f64)| match s {
            Scale::Linear => r.1 - r.0,
            Scale::Log10 => r.1.log10() - r.0.log10(),
        };
        (
            span(self.x_scale, self.x_range) / (self.right - self.left) as f64,
            span(self.y_scale, self.y_range) / (self.bottom - self.top) as f64,
        )
    }
}
