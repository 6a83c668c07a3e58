//! Font registration, validation, axis ranges, ticks and the pixel layout of panels.

use std::sync::OnceLock;

use plotters::style::{FontDesc, FontFamily, FontStyle};

use super::{Axis, Cell, Figure, Item, Legend, Panel, Scale, SeriesKind};
use crate::{Error, Result};

/// Font sizes in px (SVG font-size is these / 1.24, plotters' convention).
pub(crate) const TITLE_PX: f64 = 25.0;
pub(crate) const PANEL_TITLE_PX: f64 = 20.0;
pub(crate) const LABEL_PX: f64 = 19.0;
pub(crate) const TICK_PX: f64 = 17.0;
pub(crate) const LEGEND_PX: f64 = 17.0;
pub(crate) const TEXT_PX: f64 = 17.0;
/// Length of the tick marks outside the plot area.
pub(crate) const TICK_LEN: i32 = 5;

/// The font family name: the embedded DejaVu Sans is registered under this name, and SVG
/// text carries it as its `font-family`, so a browser uses DejaVu Sans when installed (same
/// metrics as the layout) and any sans-serif font otherwise.
pub(crate) const FAMILY: &str = "DejaVu Sans, sans-serif";

/// Register the embedded DejaVu Sans (once per process), so that nothing depends on
/// system fonts.
pub(crate) fn ensure_font() -> Result<()> {
    static FONT: OnceLock<std::result::Result<(), String>> = OnceLock::new();
    FONT.get_or_init(|| {
        use plotters::style::register_font;
        register_font(FAMILY, FontStyle::Normal, dejavu::sans::regular())
            .map_err(|_| "embedded DejaVu Sans regular font is invalid".to_string())?;
        register_font(FAMILY, FontStyle::Bold, dejavu::sans::bold())
            .map_err(|_| "embedded DejaVu Sans bold font is invalid".to_string())?;
        Ok(())
    })
    .clone()
    .map_err(Error::failed)
}

/// Width and height of `text` in px at `size` (a rough estimate if the font fails).
pub(crate) fn text_size(text: &str, size: f64, bold: bool) -> (i32, i32) {
    let style = if bold {
        FontStyle::Bold
    } else {
        FontStyle::Normal
    };
    match FontDesc::new(FontFamily::Name(FAMILY), size, style).box_size(text) {
        Ok((w, h)) => (w as i32, h as i32),
        Err(_) => (
            (0.6 * size * text.chars().count() as f64) as i32,
            size as i32,
        ),
    }
}

/// One tick on an axis: its value, its label (minor ticks have none), and whether it is a
/// major tick (drawn with a stronger grid line).
#[derive(Clone, Debug, PartialEq)]
pub struct Tick {
    pub value: f64,
    pub label: Option<String>,
    pub major: bool,
}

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
}

fn axis_coord(scale: Scale, v: f64) -> Option<f64> {
    match scale {
        Scale::Linear => v.is_finite().then_some(v),
        Scale::Log10 => (v.is_finite() && v > 0.0).then(|| v.log10()),
    }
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

/// `10^e` as the f64 nearest to the exact power (powi accumulates rounding errors).
fn pow10(e: i32) -> f64 {
    format!("1e{e}").parse().unwrap_or(f64::NAN)
}

/// The automatic range of an axis from its data values: for `Log10`, whole decades
/// `10^floor(log10 min) .. 10^ceil(log10 max)` over the positive finite values; for
/// `Linear`, `min..max` widened by 4 % of the span on each side (a constant `v` gives
/// `v ± |v|/10`, and 0 gives `-1..1`). `None` if there is no usable value.
///
/// ```
/// use armlock::plot::{auto_range, Scale};
/// let r = auto_range(Scale::Log10, [0.0, -1.0, f64::NAN, 2e-3, 50.0]).unwrap();
/// assert_eq!(r, (1e-3, 1e2));
/// ```
pub fn auto_range(scale: Scale, values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in values {
        if axis_coord(scale, v).is_some() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if lo > hi {
        return None;
    }
    match scale {
        Scale::Log10 => {
            // The slack keeps exact powers of ten (whose log10 may be off by an ulp) on their
            // own decade instead of adding an empty one.
            let e0 = (lo.log10() + 1e-9).floor() as i32;
            let mut e1 = (hi.log10() - 1e-9).ceil() as i32;
            if e1 <= e0 {
                e1 = e0 + 1;
            }
            Some((pow10(e0), pow10(e1)))
        }
        Scale::Linear => {
            let span = hi - lo;
            if span <= 1e-12 * lo.abs().max(hi.abs()) || span == 0.0 {
                let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
                Some((lo - pad, hi + pad))
            } else {
                Some((lo - 0.04 * span, hi + 0.04 * span))
            }
        }
    }
}

/// Minus sign as U+2212 in tick labels (typographically right, DejaVu has it).
fn minus(s: String) -> String {
    s.replace('-', "\u{2212}")
}

fn trim_mantissa(s: &str) -> String {
    // "2.500e-7" -> "2.5e-7", "3.000" -> "3"
    let (m, e) = match s.find('e') {
        Some(i) => (&s[..i], &s[i..]),
        None => (s, ""),
    };
    let m = if m.contains('.') {
        m.trim_end_matches('0').trim_end_matches('.')
    } else {
        m
    };
    format!("{m}{e}")
}

/// A number in the shortest sensible plain or scientific form (6 significant digits max).
pub(crate) fn fmt_g(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    let s = if (1e-3..1e6).contains(&a) {
        let dec = (5 - a.log10().floor() as i32).max(0) as usize;
        trim_mantissa(&format!("{v:.dec$}"))
    } else {
        trim_mantissa(&format!("{v:.5e}"))
    };
    minus(s)
}

fn superscript(e: i32) -> String {
    const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::from("10");
    if e < 0 {
        s.push('⁻');
    }
    for c in e.unsigned_abs().to_string().chars() {
        s.push(SUP[c as usize - '0' as usize]);
    }
    s
}

/// Ticks of a linear axis over `r` drawn `len` px long, about one per `spacing` px.
pub(crate) fn linear_ticks(r: (f64, f64), len: f64, spacing: f64) -> Vec<Tick> {
    linear_ticks_step(r, auto_step(r, len, spacing))
}

/// A 1-2-5 step giving about one tick per `spacing` px.
fn auto_step(r: (f64, f64), len: f64, spacing: f64) -> f64 {
    let (lo, hi) = r;
    // At least two intervals, except when the x labels were found too wide for the default
    // spacing (95 px) and one interval is better than overlapping labels.
    let n = (len / spacing).max(if spacing > 95.0 { 1.0 } else { 2.0 });
    let raw = (hi - lo) / n;
    let mag = pow10(raw.log10().floor() as i32);
    let nrm = raw / mag;
    mag * if nrm <= 1.0 {
        1.0
    } else if nrm <= 2.0 {
        2.0
    } else if nrm <= 5.0 {
        5.0
    } else {
        10.0
    }
}

/// Ticks at the multiples of `step` inside `r`.
fn linear_ticks_step(r: (f64, f64), step: f64) -> Vec<Tick> {
    let (lo, hi) = r;
    if !(step.is_finite() && step > 0.0) {
        return Vec::new();
    }
    let k0 = (lo / step - 1e-9).ceil() as i64;
    let k1 = (hi / step + 1e-9).floor() as i64;
    let maxabs = lo.abs().max(hi.abs());
    let plain = step >= 1e-4 && maxabs < 1e6;
    let step_exp = (step.log10() + 1e-9).floor() as i32;
    (k0..=k1)
        .map(|k| {
            let mut v = k as f64 * step;
            if v.abs() < step * 1e-9 {
                v = 0.0;
            }
            let label = if plain {
                let dec = (-step_exp).max(0) as usize;
                minus(format!("{v:.dec$}"))
            } else if v == 0.0 {
                "0".to_string()
            } else {
                let e = (v.abs().log10() + 1e-9).floor() as i32;
                let dm = (e - step_exp).max(0) as usize;
                // Same number of mantissa digits on every tick (no trimming) so they line up.
                minus(format!("{v:.dm$e}"))
            };
            Tick {
                value: v,
                label: Some(label),
                major: true,
            }
        })
        .collect()
}

/// Ticks of a log10 axis over `r` drawn `len` px long, labels about `spacing` px apart.
pub(crate) fn log_ticks(r: (f64, f64), len: f64, spacing: f64) -> Vec<Tick> {
    let (le, he) = (r.0.log10(), r.1.log10());
    let d0 = (le - 1e-9).ceil() as i32;
    let d1 = (he + 1e-9).floor() as i32;
    let ppd = len / (he - le); // pixels per decade
    let inside = |v: f64| v >= r.0 * (1.0 - 1e-9) && v <= r.1 * (1.0 + 1e-9);
    let mut ticks = Vec::new();
    if d1 > d0 {
        let k = [1, 2, 3, 4, 5, 10, 20, 50, 100]
            .into_iter()
            .find(|&k| ppd * k as f64 >= spacing)
            .unwrap_or(100);
        let labelled: Vec<i32> = (d0..=d1).filter(|d| d.rem_euclid(k) == 0).collect();
        let plain = labelled.iter().all(|&d| (-2..=3).contains(&d));
        for d in d0..=d1 {
            let lab = d.rem_euclid(k) == 0;
            ticks.push(Tick {
                value: pow10(d),
                label: lab.then(|| {
                    if plain {
                        fmt_g(pow10(d))
                    } else {
                        superscript(d)
                    }
                }),
                major: lab,
            });
        }
        if k == 1 && ppd >= 25.0 {
            for d in (d0 - 1)..=d1 {
                for m in 2..=9 {
                    let v = m as f64 * pow10(d);
                    if inside(v) {
                        ticks.push(Tick {
                            value: v,
                            label: None,
                            major: false,
                        });
                    }
                }
            }
        }
    } else {
        // Less than two decade ticks in view: label mantissas 1-2-5 (or all) as plain numbers.
        let cands: Vec<(f64, i32)> = ((le.floor() as i32 - 1)..=(he.ceil() as i32))
            .flat_map(|d| (1..=9).map(move |m| (m as f64 * pow10(d), m)))
            .filter(|&(v, _)| inside(v))
            .collect();
        let fits = |set: &[i32]| {
            let n = cands.iter().filter(|(_, m)| set.contains(m)).count();
            n as f64 * spacing <= len
        };
        let all = [1, 2, 3, 4, 5, 6, 7, 8, 9];
        let set: &[i32] = if fits(&all) {
            &all
        } else if fits(&[1, 2, 5]) {
            &[1, 2, 5]
        } else {
            &[1]
        };
        for (v, m) in cands {
            let lab = set.contains(&m);
            ticks.push(Tick {
                value: v,
                label: lab.then(|| fmt_g(v)),
                major: lab,
            });
        }
    }
    ticks
}

fn ticks_for(ax: &Axis, r: (f64, f64), len: f64, spacing: f64) -> Vec<Tick> {
    match (ax.scale, ax.step) {
        (Scale::Linear, Some(s)) if s > 0.0 && s.is_finite() && (r.1 - r.0) / s <= 200.0 => {
            linear_ticks_step(r, s)
        }
        (Scale::Linear, _) => linear_ticks(r, len, spacing),
        (Scale::Log10, _) => log_ticks(r, len, spacing),
    }
}

/// Labels of the items that appear in the legend.
pub(crate) fn legend_labels(p: &Panel) -> Vec<&str> {
    p.items
        .iter()
        .filter_map(|it| match it {
            Item::Series(s) => Some(s.label.as_str()),
            Item::HLine { label, .. }
            | Item::VLine { label, .. }
            | Item::Circle { label, .. }
            | Item::Marker { label, .. } => Some(label.as_str()),
            Item::Text { .. } => None,
        })
        .filter(|l| !l.is_empty())
        .collect()
}

/// Legend row height, swatch width, and box size for `labels`.
pub(crate) const LEGEND_ROW: i32 = LEGEND_PX as i32 + 7;
pub(crate) const LEGEND_SWATCH: i32 = 34;
pub(crate) fn legend_box(labels: &[&str]) -> (i32, i32) {
    let text_w = labels
        .iter()
        .map(|l| text_size(l, LEGEND_PX, false).0)
        .max()
        .unwrap_or(0);
    (
        10 + LEGEND_SWATCH + 8 + text_w + 10,
        8 + LEGEND_ROW * labels.len() as i32 + 2,
    )
}

/// Origin string for errors about panel `k` (1-based in messages).
pub(crate) fn panel_origin(fig: &Figure, k: usize, p: &Panel) -> String {
    match &p.title {
        Some(t) => format!("figure '{}', panel {} ('{}')", fig.title, k + 1, t),
        None => format!("figure '{}', panel {}", fig.title, k + 1),
    }
}

fn check_range(origin: &str, which: &str, scale: Scale, r: (f64, f64)) -> Result<()> {
    let ok =
        r.0.is_finite() && r.1.is_finite() && r.0 < r.1 && (scale == Scale::Linear || r.0 > 0.0);
    if ok {
        Ok(())
    } else {
        Err(Error::input(
            format!("{origin}: {which} range"),
            format!(
                "({}, {}) is not a valid range: expected finite lo < hi{}",
                r.0,
                r.1,
                if scale == Scale::Log10 {
                    " with lo > 0 on a log axis"
                } else {
                    ""
                }
            ),
        ))
    }
}

/// Check the panel's items for shape errors (lengths, emptiness, circle radius).
fn validate(origin: &str, p: &Panel) -> Result<()> {
    for (j, item) in p.items.iter().enumerate() {
        match item {
            Item::Series(s) => {
                let o = if s.label.is_empty() {
                    format!("{origin}, series {}", j + 1)
                } else {
                    format!("{origin}, series '{}'", s.label)
                };
                if s.xs.is_empty() {
                    return Err(Error::input(o, "has no points: expected at least one"));
                }
                if s.kind != SeriesKind::Band && s.ys.len() != s.xs.len() {
                    return Err(Error::input(
                        o,
                        format!(
                            "has {} x values but {} y values: expected equal lengths",
                            s.xs.len(),
                            s.ys.len()
                        ),
                    ));
                }
                if s.kind == SeriesKind::Band && s.band.is_none() {
                    return Err(Error::input(o, "is a band without lo/hi values"));
                }
                if let Some((lo, hi)) = &s.band {
                    if lo.len() != s.xs.len() || hi.len() != s.xs.len() {
                        return Err(Error::input(
                            o,
                            format!(
                                "band has {} x values but {} lo and {} hi values: expected equal lengths",
                                s.xs.len(),
                                lo.len(),
                                hi.len()
                            ),
                        ));
                    }
                }
            }
            Item::Circle { r, .. } if !(r.is_finite() && *r > 0.0) => {
                return Err(Error::input(
                    format!("{origin}, item {}", j + 1),
                    format!("circle radius {r} is not a positive finite number"),
                ));
            }
            _ => {}
        }
    }
    Ok(())
}

/// All values that should be visible on x (`false`) or y (`true`).
fn axis_values(p: &Panel, y: bool) -> Vec<f64> {
    let mut v = Vec::new();
    for item in &p.items {
        match item {
            Item::Series(s) => {
                if y {
                    v.extend_from_slice(&s.ys);
                    if let Some((lo, hi)) = &s.band {
                        v.extend_from_slice(lo);
                        v.extend_from_slice(hi);
                    }
                } else {
                    v.extend_from_slice(&s.xs);
                }
            }
            Item::HLine { y: yy, .. } if y => v.push(*yy),
            Item::VLine { x, .. } if !y => v.push(*x),
            Item::Circle { cx, cy, r, .. } => {
                let c = if y { *cy } else { *cx };
                v.push(c - r);
                v.push(c + r);
            }
            Item::Marker { x, y: yy, .. } => v.push(if y { *yy } else { *x }),
            _ => {}
        }
    }
    v
}

/// The pixel rectangles of the panels' cells.
fn cells(fig: &Figure) -> Result<Vec<(i32, i32, i32, i32)>> {
    let origin = format!("figure '{}'", fig.title);
    let n = fig.panels.len();
    let (rows, cols) = fig.grid.unwrap_or((n, 1));
    if rows == 0 || cols == 0 {
        return Err(Error::input(
            origin,
            format!("grid {rows} x {cols}: expected at least one row and one column"),
        ));
    }
    let mut used = vec![false; rows * cols];
    let mut placed = Vec::with_capacity(n);
    // Explicit cells first, then fill the rest in row-major order.
    for (k, (_, c)) in fig.panels.iter().enumerate() {
        if let Some(c) = c {
            if c.rows == 0 || c.cols == 0 || c.row + c.rows > rows || c.col + c.cols > cols {
                return Err(Error::input(
                    format!("{origin}, panel {}", k + 1),
                    format!(
                        "cell rows {}..{} x cols {}..{} does not fit the {rows} x {cols} grid",
                        c.row,
                        c.row + c.rows,
                        c.col,
                        c.col + c.cols
                    ),
                ));
            }
            for r in c.row..c.row + c.rows {
                for q in c.col..c.col + c.cols {
                    used[r * cols + q] = true;
                }
            }
        }
    }
    for (k, (_, c)) in fig.panels.iter().enumerate() {
        let c = match c {
            Some(c) => *c,
            None => {
                let i = used.iter().position(|u| !u).ok_or_else(|| {
                    Error::input(
                        format!("{origin}, panel {}", k + 1),
                        format!("no free cell left on the {rows} x {cols} grid"),
                    )
                })?;
                used[i] = true;
                Cell {
                    row: i / cols,
                    col: i % cols,
                    rows: 1,
                    cols: 1,
                }
            }
        };
        placed.push(c);
    }
    let top0 = if fig.title.is_empty() {
        4.0
    } else {
        TITLE_PX + 18.0
    };
    let (w, h) = (fig.width as f64, fig.height as f64 - top0 - 4.0);
    let weights: Vec<f64> = (0..rows)
        .map(|r| {
            fig.row_heights
                .get(r)
                .copied()
                .filter(|v| v.is_finite() && *v > 0.0)
                .unwrap_or(1.0)
        })
        .collect();
    let total: f64 = weights.iter().sum();
    let mut ys = vec![top0];
    for wt in &weights {
        ys.push(ys.last().copied().unwrap_or(top0) + h * wt / total);
    }
    Ok(placed
        .iter()
        .map(|c| {
            let x0 = w * c.col as f64 / cols as f64;
            let x1 = w * (c.col + c.cols) as f64 / cols as f64;
            (
                x0.round() as i32,
                ys[c.row].round() as i32,
                x1.round() as i32,
                ys[c.row + c.rows].round() as i32,
            )
        })
        .collect())
}

/// Same units per pixel on both axes. An explicit range is kept unless the other explicit
/// range needs more room; an automatic axis opposite an explicit one is re-centred on 0 if
/// its data range contains 0 (Nyquist plots are symmetric about the real axis), else on
/// its centre.
fn equal_aspect(
    (xr, x_fixed): ((f64, f64), bool),
    (yr, y_fixed): ((f64, f64), bool),
    wpx: f64,
    hpx: f64,
) -> ((f64, f64), (f64, f64)) {
    let (ux, uy) = ((xr.1 - xr.0) / wpx, (yr.1 - yr.0) / hpx);
    let u = match (x_fixed, y_fixed) {
        (true, false) => ux,
        (false, true) => uy,
        _ => ux.max(uy),
    };
    let centre = |r: (f64, f64), fixed_other: bool, fixed: bool| {
        if fixed_other && !fixed && r.0 <= 0.0 && r.1 >= 0.0 {
            0.0
        } else {
            0.5 * (r.0 + r.1)
        }
    };
    let cx = centre(xr, y_fixed, x_fixed);
    let cy = centre(yr, x_fixed, y_fixed);
    (
        (cx - 0.5 * u * wpx, cx + 0.5 * u * wpx),
        (cy - 0.5 * u * hpx, cy + 0.5 * u * hpx),
    )
}

/// Whether neighbouring labelled x ticks leave at least 12 px between their labels.
fn x_labels_fit(f: &Frame) -> bool {
    let map = f.x_map();
    let mut prev: Option<(f64, i32)> = None;
    for t in &f.x_ticks {
        let (Some(label), Some(x)) = (t.label.as_deref(), map.px(t.value)) else {
            continue;
        };
        let w = text_size(label, TICK_PX, false).0;
        if let Some((px, pw)) = prev {
            if (x - px).abs() < 0.5 * (w + pw) as f64 + 12.0 {
                return false;
            }
        }
        prev = Some((x, w));
    }
    true
}

/// Resolve every panel's frame. Assumes the font is registered.
pub(crate) fn frames(fig: &Figure) -> Result<Vec<Frame>> {
    let origin = format!("figure '{}'", fig.title);
    if fig.panels.is_empty() {
        return Err(Error::input(
            origin,
            "has no panels: add at least one Panel with data",
        ));
    }
    if fig.width < 200 || fig.height < 150 || fig.width > 20000 || fig.height > 20000 {
        return Err(Error::input(
            origin,
            format!(
                "size {} x {} px: expected 200..20000 x 150..20000",
                fig.width, fig.height
            ),
        ));
    }
    let cells = cells(fig)?;
    let mut out = Vec::with_capacity(fig.panels.len());
    for (k, ((p, _), cell)) in fig.panels.iter().zip(cells).enumerate() {
        let o = panel_origin(fig, k, p);
        validate(&o, p)?;
        let range = |y: bool| -> Result<(f64, f64)> {
            let (ax, name) = if y { (&p.y, "y") } else { (&p.x, "x") };
            if let Some(r) = ax.range {
                check_range(&o, name, ax.scale, r)?;
                return Ok(r);
            }
            let values = if fig.share_x && !y {
                // Values of every panel with an automatic x axis of the same scale.
                fig.panels
                    .iter()
                    .filter(|(q, _)| q.x.range.is_none() && q.x.scale == ax.scale)
                    .flat_map(|(q, _)| axis_values(q, false))
                    .collect()
            } else {
                axis_values(p, y)
            };
            auto_range(ax.scale, values).ok_or_else(|| {
                Error::input(
                    o.clone(),
                    format!(
                        "no drawable data for the {name} axis{}: add data or give the axis an explicit range",
                        if ax.scale == Scale::Log10 {
                            " (a log axis ignores values <= 0 and non-finite values)"
                        } else {
                            " (non-finite values are ignored)"
                        }
                    ),
                )
            })
        };
        let xr = range(false)?;
        let yr = range(true)?;
        let (cx0, cy0, cx1, cy1) = cell;
        let top = cy0
            + if p.title.is_some() {
                PANEL_TITLE_PX as i32 + 14
            } else {
                12
            };
        let bottom = cy1 - (TICK_LEN + 4 + TICK_PX as i32 + 8 + LABEL_PX as i32 + 10);
        // The y ticks at the final height (before any equal-aspect widening) set the width of
        // the tick labels and so the left margin.
        let yt = ticks_for(&p.y, yr, (bottom - top).max(1) as f64, 50.0);
        let ylab_w = yt
            .iter()
            .filter_map(|t| t.label.as_deref())
            .map(|l| text_size(l, TICK_PX, false).0)
            .max()
            .unwrap_or(0);
        let left = cx0 + 12 + LABEL_PX as i32 + 10 + ylab_w + TICK_LEN + 4;
        let labels = legend_labels(p);
        let outside_legend = if p.legend == Legend::Outside && !labels.is_empty() {
            legend_box(&labels).0 + 4
        } else {
            0
        };
        out.push(Frame {
            left,
            top,
            right: cx1 - 28 - outside_legend,
            bottom,
            cell,
            x_scale: p.x.scale,
            y_scale: p.y.scale,
            x_range: xr,
            y_range: yr,
            x_ticks: Vec::new(),
            y_ticks: Vec::new(),
        });
    }
    // Panels whose cells start in the same column share the left edge of the plot area, so
    // that stacked panels (Bode magnitude over phase) have aligned x axes.
    let lefts: Vec<i32> = out
        .iter()
        .map(|f| {
            out.iter()
                .filter(|g| g.cell.0 == f.cell.0)
                .map(|g| g.left)
                .max()
                .unwrap_or(f.left)
        })
        .collect();
    for (k, (f, left)) in out.iter_mut().zip(lefts).enumerate() {
        let p = &fig.panels[k].0;
        f.left = left;
        if f.right - f.left < 40 || f.bottom - f.top < 30 {
            return Err(Error::input(
                panel_origin(fig, k, p),
                format!(
                    "the plot area is only {} x {} px: make the figure larger or use fewer panels",
                    f.right - f.left,
                    f.bottom - f.top
                ),
            ));
        }
        let (wpx, hpx) = ((f.right - f.left) as f64, (f.bottom - f.top) as f64);
        if p.equal_aspect && p.x.scale == Scale::Linear && p.y.scale == Scale::Linear {
            (f.x_range, f.y_range) = equal_aspect(
                (f.x_range, p.x.range.is_some()),
                (f.y_range, p.y.range.is_some()),
                wpx,
                hpx,
            );
        }
        // Widen the x tick spacing until the labels do not collide (long labels such as
        // 1.0000002e9 need more than the default).
        let mut spacing = 95.0;
        f.x_ticks = ticks_for(&p.x, f.x_range, wpx, spacing);
        for _ in 0..8 {
            if x_labels_fit(f) {
                break;
            }
            spacing *= 1.4;
            f.x_ticks = ticks_for(&p.x, f.x_range, wpx, spacing);
        }
        f.y_ticks = ticks_for(&p.y, f.y_range, hpx, 50.0);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_range_is_whole_decades() {
        assert_eq!(
            auto_range(Scale::Log10, [1e-3, 0.5, 1e2, 0.0, -3.0, f64::NAN]),
            Some((1e-3, 1e2))
        );
        assert_eq!(auto_range(Scale::Log10, [2.0, 5.0]), Some((1.0, 10.0)));
        assert_eq!(auto_range(Scale::Log10, [0.0, -1.0]), None);
    }

    #[test]
    fn tick_labels() {
        let t = linear_ticks((-0.04, 1.04), 800.0, 95.0);
        let labels: Vec<_> = t.iter().filter_map(|t| t.label.clone()).collect();
        assert_eq!(labels[..2], ["0.0", "0.2"]);
        let t = log_ticks((1e-6, 1e2), 800.0, 95.0);
        assert!(t.iter().any(|t| t.label.as_deref() == Some("10⁻⁶")));
        let t = log_ticks((1e-2, 1e2), 800.0, 95.0);
        assert!(t.iter().any(|t| t.label.as_deref() == Some("0.01")));
        assert_eq!(fmt_g(2.5e-7), "2.5e\u{2212}7");
        assert_eq!(fmt_g(200.0), "200");
    }
}
