//! SVG/PNG figures with an embedded font: a small declarative layer over `plotters`.
//!
//! A [`Figure`] holds [`Panel`]s (stacked vertically by default, or on a grid with spans);
//! a panel has two [`Axis`]es (linear or log10, automatic or explicit range) and a list of
//! items: [`Series`] (lines, points, steps, filled bands), reference lines, circles,
//! markers and text annotations. The figure is rendered to an SVG string (for inlining in
//! HTML), an SVG file, a PNG file, or both.
//!
//! - The DejaVu Sans font is compiled in and registered once, so figures render on a
//!   machine without system fonts.
//! - Log axes ignore non-positive and non-finite values; non-finite values break lines.
//! - Line series longer than 4x the plot width are min/max-decimated per pixel column
//!   ([`decimate_minmax`]), which keeps the drawn envelope and keeps SVGs small.
//! - Colours come from the Okabe-Ito colour-blind-safe [`PALETTE`] unless given.
//! - Legends go where they cover no drawn data ([`Legend::Auto`], the default): the first
//!   free inside corner, else outside right of the plot area.
//! - Every axis gets at least three labelled ticks; [`Axis::degrees`] ticks at multiples
//!   of 90 deg (45 on small ranges) and [`Series::phase`] breaks wrapped phase at its wraps.
//! - [`Figure::check`] (or [`check`] on [`Figure::geometry`]) reports a legend over data
//!   and axes with fewer than three labelled ticks, for tests over every figure.
//!
//! # Example
//! ```
//! use armlock::plot::{Axis, Figure, Panel, Series, Style};
//! let f: Vec<f64> = (1..=1000).map(|i| i as f64 * 0.01).collect();
//! let asd: Vec<f64> = f.iter().map(|f| 1e-3 / f).collect();
//! let fig = Figure::new("Laser frequency noise")
//!     .panel(
//!         Panel::loglog("Frequency [Hz]", "ASD [Hz/√Hz]")
//!             .series(Series::line("free-running", &f, &asd))
//!             .hline(1e-2, Style::new().dashed(), "requirement"),
//!     )
//!     .panel(
//!         Panel::new(Axis::linear("Re"), Axis::linear("Im"))
//!             .equal_aspect()
//!             .circle(-1.0, 0.0, 1.0, Style::new(), "|1+L| = 1"),
//!     );
//! let svg = fig.to_svg_string()?;
//! assert!(svg.contains("free-running"));
//! let dir = tempfile::tempdir().unwrap();
//! let files = fig.save(dir.path(), "noise")?; // noise.svg and noise.png
//! assert_eq!(files.len(), 2);
//! # Ok::<(), armlock::Error>(())
//! ```

mod check;
mod figure;
mod frame;
mod geom;
mod layout;
mod legend;
mod panel;
mod pen;
mod render;
mod shapes;
mod text;
mod ticks;

pub use check::{check, PanelGeometry, Problem};
pub use figure::{strict, Cell, Figure, STRICT_ENV};
pub use frame::{Frame, LegendBox};
pub use geom::decimate_minmax;
pub use panel::{break_wraps, Item, Legend, Marker, Panel, Series, SeriesKind};
pub use shapes::Drawn;
pub use ticks::{auto_range, Tick};

/// An sRGB colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Color {
    pub r: u8,
    pub g: u8,
    pub b: u8,
}

impl Color {
    /// A colour from its red, green and blue components.
    pub const fn rgb(r: u8, g: u8, b: u8) -> Self {
        Color { r, g, b }
    }
    pub const BLACK: Color = Color::rgb(0, 0, 0);
    pub const GREY: Color = Color::rgb(110, 110, 110);
    pub const LIGHT_GREY: Color = Color::rgb(190, 190, 190);
    pub const RED: Color = Color::rgb(200, 0, 0);
    /// Okabe-Ito blue.
    pub const BLUE: Color = PALETTE[0];
    /// Okabe-Ito vermillion.
    pub const VERMILLION: Color = PALETTE[1];
    /// Okabe-Ito bluish green.
    pub const GREEN: Color = PALETTE[2];
    /// Okabe-Ito orange.
    pub const ORANGE: Color = PALETTE[3];
    /// Okabe-Ito sky blue.
    pub const SKY_BLUE: Color = PALETTE[4];
    /// Okabe-Ito reddish purple.
    pub const PURPLE: Color = PALETTE[5];
    /// Okabe-Ito yellow (weak on white: last in the palette).
    pub const YELLOW: Color = PALETTE[7];
}

/// The default series colours, in order (Okabe-Ito, colour-blind safe; yellow last because
/// it is weak on white). Series without an explicit colour cycle through it.
pub const PALETTE: [Color; 8] = [
    Color::rgb(0, 114, 178),
    Color::rgb(213, 94, 0),
    Color::rgb(0, 158, 115),
    Color::rgb(230, 159, 0),
    Color::rgb(86, 180, 233),
    Color::rgb(204, 121, 167),
    Color::rgb(0, 0, 0),
    Color::rgb(240, 228, 66),
];

/// Line pattern.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Dash {
    #[default]
    Solid,
    Dashed,
    Dotted,
    DashDot,
}

/// How a line, outline or marker is drawn. `color: None` means automatic: the next palette
/// colour for a [`Series`], dark grey for reference lines, circles, markers and text.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Style {
    pub color: Option<Color>,
    /// Stroke width in pixels.
    pub width: u32,
    pub dash: Dash,
}

impl Default for Style {
    fn default() -> Self {
        Style {
            color: None,
            width: 2,
            dash: Dash::Solid,
        }
    }
}

impl Style {
    /// Solid, 2 px, automatic colour.
    pub fn new() -> Self {
        Self::default()
    }
    /// Set the colour.
    pub fn color(mut self, c: Color) -> Self {
        self.color = Some(c);
        self
    }
    /// Set the stroke width in pixels.
    pub fn width(mut self, w: u32) -> Self {
        self.width = w;
        self
    }
    /// Dashed line.
    pub fn dashed(mut self) -> Self {
        self.dash = Dash::Dashed;
        self
    }
    /// Dotted line.
    pub fn dotted(mut self) -> Self {
        self.dash = Dash::Dotted;
        self
    }
    /// Dash-dotted line.
    pub fn dash_dot(mut self) -> Self {
        self.dash = Dash::DashDot;
        self
    }
}

/// Axis scale.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Scale {
    #[default]
    Linear,
    /// Base-10 logarithmic; non-positive values are not drawn and do not set the range.
    Log10,
}

/// One axis of a panel: label (with units), scale, optional explicit range.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub label: String,
    pub scale: Scale,
    /// Explicit `(lo, hi)`; `None` = automatic from the data (log axes: whole decades
    /// covering the positive finite values; linear: min..max padded by 4 %).
    pub range: Option<(f64, f64)>,
    /// Explicit spacing of labelled ticks on a linear axis (e.g. 90 for phase in degrees);
    /// `None` = automatic 1-2-5 steps. Ignored on log axes.
    pub step: Option<f64>,
    /// An angle in degrees: automatic ticks at multiples of 90 (45 on a small range, 180,
    /// 360, ... on a wide one) instead of 1-2-5 steps. Linear axes only.
    pub degrees: bool,
}

impl Axis {
    /// A linear axis with an automatic range.
    pub fn linear(label: impl Into<String>) -> Self {
        Axis {
            label: label.into(),
            scale: Scale::Linear,
            range: None,
            step: None,
            degrees: false,
        }
    }
    /// A linear axis for an angle in degrees (phase): ticks at multiples of 90 deg, or 45
    /// where the range is small.
    pub fn degrees(label: impl Into<String>) -> Self {
        Axis {
            degrees: true,
            ..Axis::linear(label)
        }
    }
    /// A log10 axis with an automatic range.
    pub fn log(label: impl Into<String>) -> Self {
        Axis {
            label: label.into(),
            scale: Scale::Log10,
            range: None,
            step: None,
            degrees: false,
        }
    }
    /// Fix the range to `lo..hi` (must be finite, `lo < hi`, and positive on a log axis).
    pub fn range(mut self, lo: f64, hi: f64) -> Self {
        self.range = Some((lo, hi));
        self
    }
    /// Labelled ticks every `step` data units (linear axes; must be positive and give at
    /// most 200 ticks over the range, else ignored).
    pub fn step(mut self, step: f64) -> Self {
        self.step = Some(step);
        self
    }
}
