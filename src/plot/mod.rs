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

mod geom;
mod layout;
mod render;

use std::path::{Path, PathBuf};

use crate::{Error, Result};

pub use geom::decimate_minmax;
pub use layout::{auto_range, Frame, Tick};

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
}

impl Axis {
    /// A linear axis with an automatic range.
    pub fn linear(label: impl Into<String>) -> Self {
        Axis {
            label: label.into(),
            scale: Scale::Linear,
            range: None,
            step: None,
        }
    }
    /// A log10 axis with an automatic range.
    pub fn log(label: impl Into<String>) -> Self {
        Axis {
            label: label.into(),
            scale: Scale::Log10,
            range: None,
            step: None,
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

/// What a [`Series`] draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SeriesKind {
    /// Straight segments between consecutive points.
    Line,
    /// A dot at each point.
    Points,
    /// Piecewise constant: each value holds until the next x (post step).
    Step,
    /// Only the filled band between `lo` and `hi`.
    Band,
}

/// A data series: line, points, step, or filled band, with an optional legend label
/// (empty label = not in the legend).
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub label: String,
    pub kind: SeriesKind,
    pub xs: Vec<f64>,
    /// The values (for a pure band: the midpoint is not used; `ys` is empty).
    pub ys: Vec<f64>,
    /// Filled band `(lo, hi)` drawn semi-transparently under the line, same colour.
    pub band: Option<(Vec<f64>, Vec<f64>)>,
    pub style: Style,
}

impl Series {
    fn make(label: impl Into<String>, kind: SeriesKind, xs: &[f64], ys: &[f64]) -> Self {
        Series {
            label: label.into(),
            kind,
            xs: xs.to_vec(),
            ys: ys.to_vec(),
            band: None,
            style: Style::default(),
        }
    }
    /// A line through `(xs[i], ys[i])`.
    pub fn line(label: impl Into<String>, xs: impl AsRef<[f64]>, ys: impl AsRef<[f64]>) -> Self {
        Self::make(label, SeriesKind::Line, xs.as_ref(), ys.as_ref())
    }
    /// A dot at each `(xs[i], ys[i])` (radius grows with the style width).
    pub fn points(label: impl Into<String>, xs: impl AsRef<[f64]>, ys: impl AsRef<[f64]>) -> Self {
        Self::make(label, SeriesKind::Points, xs.as_ref(), ys.as_ref())
    }
    /// A post step: `ys[i]` holds from `xs[i]` to `xs[i+1]`.
    pub fn step(label: impl Into<String>, xs: impl AsRef<[f64]>, ys: impl AsRef<[f64]>) -> Self {
        Self::make(label, SeriesKind::Step, xs.as_ref(), ys.as_ref())
    }
    /// A semi-transparent band filled between `lo[i]` and `hi[i]` (e.g. an uncertainty band).
    pub fn band(
        label: impl Into<String>,
        xs: impl AsRef<[f64]>,
        lo: impl AsRef<[f64]>,
        hi: impl AsRef<[f64]>,
    ) -> Self {
        let mut s = Self::make(label, SeriesKind::Band, xs.as_ref(), &[]);
        s.band = Some((lo.as_ref().to_vec(), hi.as_ref().to_vec()));
        s
    }
    /// Add a band `lo..hi` under this line, in the line's colour.
    pub fn with_band(mut self, lo: impl AsRef<[f64]>, hi: impl AsRef<[f64]>) -> Self {
        self.band = Some((lo.as_ref().to_vec(), hi.as_ref().to_vec()));
        self
    }
    /// Set the whole style.
    pub fn style(mut self, style: Style) -> Self {
        self.style = style;
        self
    }
    /// Set the colour.
    pub fn color(mut self, c: Color) -> Self {
        self.style.color = Some(c);
        self
    }
    /// Set the stroke width in pixels.
    pub fn width(mut self, w: u32) -> Self {
        self.style.width = w;
        self
    }
    /// Dashed line.
    pub fn dashed(mut self) -> Self {
        self.style.dash = Dash::Dashed;
        self
    }
    /// Dotted line.
    pub fn dotted(mut self) -> Self {
        self.style.dash = Dash::Dotted;
        self
    }
}

/// Marker shapes for [`Panel::marker`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    /// `+`
    Plus,
    /// `×` (e.g. the critical point -1 of a Nyquist plot)
    Cross,
    /// Open circle.
    Circle,
    /// Filled circle.
    Dot,
    /// Open square.
    Square,
}

/// Where the legend goes (inside the plot area).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Legend {
    #[default]
    TopRight,
    TopLeft,
    BottomRight,
    BottomLeft,
    /// Outside the plot area, to its right (the plot area shrinks to make room): for
    /// noise budgets with many traces.
    Outside,
    /// No legend.
    Hidden,
}

/// One thing drawn in a panel.
#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    Series(Series),
    /// Horizontal reference line at `y`.
    HLine {
        y: f64,
        style: Style,
        label: String,
    },
    /// Vertical reference line at `x`.
    VLine {
        x: f64,
        style: Style,
        label: String,
    },
    /// Circle of radius `r` around `(cx, cy)` in data units (a circle in pixels on an
    /// equal-aspect panel).
    Circle {
        cx: f64,
        cy: f64,
        r: f64,
        style: Style,
        label: String,
    },
    /// A marker at `(x, y)`; `style.width` sets the line width, size is `size` px half-width.
    Marker {
        x: f64,
        y: f64,
        shape: Marker,
        size: u32,
        style: Style,
        label: String,
    },
    /// Text whose lower-left corner sits just above-right of `(x, y)`.
    Text {
        x: f64,
        y: f64,
        text: String,
        color: Color,
    },
}

/// One set of axes with its items.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    pub title: Option<String>,
    pub x: Axis,
    pub y: Axis,
    /// Same data units per pixel on x and y (Nyquist plots). Only for two linear axes;
    /// the range of the shorter direction is widened about its centre.
    pub equal_aspect: bool,
    pub legend: Legend,
    pub grid: bool,
    pub items: Vec<Item>,
}

impl Panel {
    /// A panel with the given axes, grid on, legend top right.
    pub fn new(x: Axis, y: Axis) -> Self {
        Panel {
            title: None,
            x,
            y,
            equal_aspect: false,
            legend: Legend::default(),
            grid: true,
            items: Vec::new(),
        }
    }
    /// Two linear axes.
    pub fn linear(xlabel: impl Into<String>, ylabel: impl Into<String>) -> Self {
        Self::new(Axis::linear(xlabel), Axis::linear(ylabel))
    }
    /// Two log10 axes (amplitude spectral densities).
    pub fn loglog(xlabel: impl Into<String>, ylabel: impl Into<String>) -> Self {
        Self::new(Axis::log(xlabel), Axis::log(ylabel))
    }
    /// Log10 x, linear y (Bode phase, dB magnitude).
    pub fn semilogx(xlabel: impl Into<String>, ylabel: impl Into<String>) -> Self {
        Self::new(Axis::log(xlabel), Axis::linear(ylabel))
    }
    /// Set the panel title.
    pub fn title(mut self, t: impl Into<String>) -> Self {
        self.title = Some(t.into());
        self
    }
    /// Replace the x axis.
    pub fn x(mut self, a: Axis) -> Self {
        self.x = a;
        self
    }
    /// Replace the y axis.
    pub fn y(mut self, a: Axis) -> Self {
        self.y = a;
        self
    }
    /// Fix the x range.
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x.range = Some((lo, hi));
        self
    }
    /// Fix the y range.
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y.range = Some((lo, hi));
        self
    }
    /// Equal data units per pixel on both axes (see [`Panel::equal_aspect`] field).
    pub fn equal_aspect(mut self) -> Self {
        self.equal_aspect = true;
        self
    }
    /// Legend position.
    pub fn legend(mut self, l: Legend) -> Self {
        self.legend = l;
        self
    }
    /// Grid lines on or off.
    pub fn grid(mut self, on: bool) -> Self {
        self.grid = on;
        self
    }
    /// Add a series.
    pub fn series(mut self, s: Series) -> Self {
        self.items.push(Item::Series(s));
        self
    }
    /// Add any item.
    pub fn item(mut self, i: Item) -> Self {
        self.items.push(i);
        self
    }
    /// Horizontal reference line (label empty = not in the legend).
    pub fn hline(mut self, y: f64, style: Style, label: impl Into<String>) -> Self {
        self.items.push(Item::HLine {
            y,
            style,
            label: label.into(),
        });
        self
    }
    /// Vertical reference line.
    pub fn vline(mut self, x: f64, style: Style, label: impl Into<String>) -> Self {
        self.items.push(Item::VLine {
            x,
            style,
            label: label.into(),
        });
        self
    }
    /// Circle in data coordinates (e.g. `circle(-1.0, 0.0, 1.0, ..)` on a Nyquist plot).
    pub fn circle(
        mut self,
        cx: f64,
        cy: f64,
        r: f64,
        style: Style,
        label: impl Into<String>,
    ) -> Self {
        self.items.push(Item::Circle {
            cx,
            cy,
            r,
            style,
            label: label.into(),
        });
        self
    }
    /// A marker of 7 px half-size at `(x, y)`.
    pub fn marker(
        mut self,
        x: f64,
        y: f64,
        shape: Marker,
        style: Style,
        label: impl Into<String>,
    ) -> Self {
        self.items.push(Item::Marker {
            x,
            y,
            shape,
            size: 7,
            style,
            label: label.into(),
        });
        self
    }
    /// Text annotation at data coordinates, dark grey.
    pub fn text(mut self, x: f64, y: f64, text: impl Into<String>) -> Self {
        self.items.push(Item::Text {
            x,
            y,
            text: text.into(),
            color: Color::rgb(40, 40, 40),
        });
        self
    }
}

/// Where a panel sits on a grid: top-left cell and span (in cells).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Cell {
    pub row: usize,
    pub col: usize,
    pub rows: usize,
    pub cols: usize,
}

/// A figure: title, pixel size, panels and their layout.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    pub title: String,
    pub width: u32,
    pub height: u32,
    /// `None` = vertical stack (one column, one row per panel); `Some((rows, cols))` = grid.
    pub grid: Option<(usize, usize)>,
    /// Relative row heights (missing rows weigh 1).
    pub row_heights: Vec<f64>,
    /// Panels with an explicit cell, or `None` = next free cell in row-major order.
    pub panels: Vec<(Panel, Option<Cell>)>,
    /// All panels without an explicit x range get the automatic x range of all of them
    /// together (per scale): stacked time series or Bode panels with one time/frequency axis.
    pub share_x: bool,
}

impl Figure {
    /// An empty 900x600 figure stacking panels vertically.
    pub fn new(title: impl Into<String>) -> Self {
        Figure {
            title: title.into(),
            width: 900,
            height: 600,
            grid: None,
            row_heights: Vec::new(),
            panels: Vec::new(),
            share_x: false,
        }
    }
    /// Size in pixels.
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.width = width;
        self.height = height;
        self
    }
    /// Lay the panels out on a `rows x cols` grid instead of a vertical stack.
    pub fn grid(mut self, rows: usize, cols: usize) -> Self {
        self.grid = Some((rows, cols));
        self
    }
    /// Relative row heights, e.g. `[3.0, 1.0]` for a main panel over a small residual panel.
    pub fn heights(mut self, weights: &[f64]) -> Self {
        self.row_heights = weights.to_vec();
        self
    }
    /// Give all panels without an explicit x range one common automatic x range.
    pub fn share_x(mut self) -> Self {
        self.share_x = true;
        self
    }
    /// Append a panel (next free cell).
    pub fn panel(mut self, p: Panel) -> Self {
        self.panels.push((p, None));
        self
    }
    /// Place a panel at grid cell `(row, col)` spanning `rows x cols` cells.
    pub fn panel_at(mut self, p: Panel, row: usize, col: usize, rows: usize, cols: usize) -> Self {
        self.panels.push((
            p,
            Some(Cell {
                row,
                col,
                rows,
                cols,
            }),
        ));
        self
    }

    /// The resolved axes of every panel (pixel rectangle of the plot area, data ranges,
    /// ticks), in panel order. Errors as for rendering.
    pub fn frames(&self) -> Result<Vec<Frame>> {
        layout::ensure_font()?;
        layout::frames(self)
    }

    /// Render to an SVG document.
    pub fn to_svg_string(&self) -> Result<String> {
        render::svg_string(self)
    }

    /// Render to PNG bytes (RGB, `width x height`).
    pub fn to_png_bytes(&self) -> Result<Vec<u8>> {
        render::png_bytes(self)
    }

    /// Write an SVG file.
    pub fn write_svg(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let s = self.to_svg_string()?;
        crate::io::write_bytes_atomic(path, s)
    }

    /// Write a PNG file.
    pub fn write_png(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let b = self.to_png_bytes()?;
        crate::io::write_bytes_atomic(path, b)
    }

    /// Write `dir/stem.svg` and `dir/stem.png` (creating `dir`), returning both paths.
    pub fn save(&self, dir: impl AsRef<Path>, stem: &str) -> Result<Vec<PathBuf>> {
        let dir = dir.as_ref();
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let svg = dir.join(format!("{stem}.svg"));
        let png = dir.join(format!("{stem}.png"));
        self.write_svg(&svg)?;
        self.write_png(&png)?;
        Ok(vec![svg, png])
    }
}
