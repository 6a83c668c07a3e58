//! What a panel holds: series, reference items, markers, the legend position.

use super::{Axis, Color, Dash, Style};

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
    /// A line through angles in degrees wrapped to one turn (e.g. `arg L` in (-180, 180]),
    /// broken where consecutive values jump by more than 180 deg, so that a wrap draws no
    /// vertical stroke across the panel.
    pub fn phase(label: impl Into<String>, xs: impl AsRef<[f64]>, deg: impl AsRef<[f64]>) -> Self {
        let (x, y) = break_wraps(xs.as_ref(), deg.as_ref(), 180.0);
        Self::make(label, SeriesKind::Line, &x, &y)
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

/// Where the legend goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Legend {
    /// The inside corner whose box covers no drawn data (tried in the order top right, top
    /// left, bottom right, bottom left); if every corner covers some, outside the plot area
    /// (as [`Legend::Outside`]), or, where the plot area is too narrow for that, the corner
    /// covering the least.
    #[default]
    Auto,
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
    /// A panel with the given axes, grid on, legend placed automatically ([`Legend::Auto`]).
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

/// `(xs, ys)` with a NaN point inserted wherever `|ys[i+1] - ys[i]| > jump` (a NaN breaks a
/// line): for wrapped angles, whose wraps are not part of the curve.
///
/// ```
/// let (x, y) = armlock::plot::break_wraps(&[1.0, 2.0, 3.0], &[170.0, -175.0, -160.0], 180.0);
/// assert_eq!(x.len(), 4);
/// assert!(y[1].is_nan() && y[2] == -175.0);
/// ```
pub fn break_wraps(xs: &[f64], ys: &[f64], jump: f64) -> (Vec<f64>, Vec<f64>) {
    let n = xs.len().min(ys.len());
    let mut x = Vec::with_capacity(n + 8);
    let mut y = Vec::with_capacity(n + 8);
    for i in 0..n {
        if i > 0 && (ys[i] - ys[i - 1]).abs() > jump {
            x.push(0.5 * (xs[i] + xs[i - 1]));
            y.push(f64::NAN);
        }
        x.push(xs[i]);
        y.push(ys[i]);
    }
    (x, y)
}
