//! Pixel-space drawing on a plotters backend: strokes (clipped, dashed), polygons, text,
//! markers, with supersampling for the bitmap.

use plotters::coord::Shift;
use plotters::prelude::{Circle, DrawingArea, DrawingBackend, PathElement, Polygon, Rectangle};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontDesc, FontFamily, FontStyle, RGBAColor, ShapeStyle, TextStyle};

use super::geom::{self, Rect, P};
use super::text::FAMILY;
use super::{Color, Dash, Marker, Style};

pub(crate) type Area<DB> = DrawingArea<DB, Shift>;

/// Colour of items without a colour that are not series (reference lines, circles, ...).
pub(crate) const REF_COLOR: Color = Color::rgb(70, 70, 70);
pub(crate) const BAND_ALPHA: f64 = 0.22;

pub(crate) fn rgba(c: Color, a: f64) -> RGBAColor {
    RGBAColor(c.r, c.g, c.b, a)
}

pub(crate) fn shape(c: Color, width: u32) -> ShapeStyle {
    ShapeStyle {
        color: rgba(c, 1.0),
        filled: false,
        stroke_width: width.max(1),
    }
}

fn font(size: f64, bold: bool) -> FontDesc<'static> {
    let st = if bold {
        FontStyle::Bold
    } else {
        FontStyle::Normal
    };
    FontDesc::new(FontFamily::Name(FAMILY), size, st)
}

pub(crate) fn text_style(size: f64, bold: bool, c: Color, h: HPos, v: VPos) -> TextStyle<'static> {
    font(size, bold).color(&rgba(c, 1.0)).pos(Pos::new(h, v))
}

fn dash_pattern(d: Dash, w: u32) -> Vec<f64> {
    let w = w.max(1) as f64;
    match d {
        Dash::Solid => Vec::new(),
        Dash::Dashed => vec![4.0 * w + 4.0, 3.0 * w + 2.0],
        Dash::Dotted => vec![w, 2.0 * w + 2.0],
        Dash::DashDot => vec![4.0 * w + 4.0, 2.0 * w + 2.0, w, 2.0 * w + 2.0],
    }
}

/// Drawing errors carry the backend's error type; we only need their message.
pub(crate) type DResult = std::result::Result<(), String>;

/// Pixel-space drawing helpers bound to one panel. All drawing goes through here so that
/// the bitmap can be rendered supersampled: coordinates, widths and font sizes are in
/// figure pixels and multiplied by `k` on the way out.
pub(crate) struct Pen<'a, DB: DrawingBackend> {
    pub root: &'a Area<DB>,
    pub rect: Rect,
    /// Supersampling factor (1 for SVG). With `k > 1` (bitmap) wide strokes are drawn as
    /// our own quads with round joins (see [`Pen::path`]).
    pub k: i32,
}

impl<DB: DrawingBackend> Pen<'_, DB> {
    fn err(e: plotters::drawing::DrawingAreaErrorKind<DB::ErrorType>) -> String {
        e.to_string()
    }

    pub(crate) fn with_rect(&self, rect: Rect) -> Pen<'_, DB> {
        Pen {
            root: self.root,
            rect,
            k: self.k,
        }
    }

    fn px(&self, p: P) -> (i32, i32) {
        let k = self.k as f64;
        ((p.0 * k).round() as i32, (p.1 * k).round() as i32)
    }

    fn ipx(&self, p: (i32, i32)) -> (i32, i32) {
        (p.0 * self.k, p.1 * self.k)
    }

    fn st(&self, st: ShapeStyle) -> ShapeStyle {
        ShapeStyle {
            stroke_width: st.stroke_width * self.k as u32,
            ..st
        }
    }

    /// Draw an already clipped polyline.
    pub(crate) fn path(&self, pts: &[P], st: ShapeStyle) -> DResult {
        if self.k > 1 {
            return self.wide_path(pts, st);
        }
        let mut ip: Vec<(i32, i32)> = Vec::with_capacity(pts.len());
        for &p in pts {
            let q = self.px(p);
            if ip.last() != Some(&q) {
                ip.push(q);
            }
        }
        if ip.len() == 1 {
            ip.push(ip[0]);
        }
        if ip.is_empty() {
            return Ok(());
        }
        self.root
            .draw(&PathElement::new(ip, self.st(st)))
            .map_err(Self::err)
    }

    /// A wide stroke on the bitmap: one quad per segment from the unrounded end points and
    /// a disc at each inner vertex (round join), filled by sampling pixel centres. Plotters'
    /// own wide line truncates the quad's corner offsets towards zero (`as i32`), so a
    /// segment near 45 deg came out about 1/sqrt(2) as wide as a horizontal one (the thin
    /// segment of the lock-transient figure), and its polygon fill adds or drops a row
    /// depending on the slope; its polyline also joins wide segments with unlimited miters,
    /// which spike far out at the sharp corners of noisy data.
    fn wide_path(&self, pts: &[P], st: ShapeStyle) -> DResult {
        let k = self.k as f64;
        let half = 0.5 * st.stroke_width.max(1) as f64 * k;
        let q: Vec<P> = pts.iter().map(|p| (p.0 * k, p.1 * k)).collect();
        let px = ShapeStyle {
            stroke_width: 1,
            ..st
        };
        for w in q.windows(2) {
            let (a, b) = (w[0], w[1]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let l = dx.hypot(dy);
            if l < 1e-9 {
                continue;
            }
            let (nx, ny) = (-dy / l * half, dx / l * half);
            let quad = [
                (a.0 + nx, a.1 + ny),
                (b.0 + nx, b.1 + ny),
                (b.0 - nx, b.1 - ny),
                (a.0 - nx, a.1 - ny),
            ];
            self.fill_convex(&quad, px)?;
        }
        if q.len() > 2 {
            for &c in &q[1..q.len() - 1] {
                self.fill_disc(c, half, px)?;
            }
        }
        Ok(())
    }

    /// Fill the pixels (backend coordinates) whose centres lie in the convex polygon `poly`,
    /// one horizontal run per row: exact coverage to a pixel, the same at every slope.
    fn fill_convex(&self, poly: &[P], px: ShapeStyle) -> DResult {
        let (y_lo, y_hi) = poly
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.1), b.max(p.1))
            });
        let n = poly.len();
        for yi in (y_lo - 0.5).ceil() as i32..=(y_hi - 0.5).floor() as i32 {
            let yc = yi as f64 + 0.5;
            let (mut xl, mut xr) = (f64::INFINITY, f64::NEG_INFINITY);
            for i in 0..n {
                let (a, b) = (poly[i], poly[(i + 1) % n]);
                if (a.1 - yc) * (b.1 - yc) > 0.0 {
                    continue;
                }
                let x = if a.1 == b.1 {
                    xl = xl.min(a.0.min(b.0));
                    a.0.max(b.0)
                } else {
                    a.0 + (yc - a.1) / (b.1 - a.1) * (b.0 - a.0)
                };
                xl = xl.min(x);
                xr = xr.max(x);
            }
            self.run(xl, xr, yi, px)?;
        }
        Ok(())
    }

    /// Fill the pixels whose centres lie within `r` of `c` (backend coordinates).
    fn fill_disc(&self, c: P, r: f64, px: ShapeStyle) -> DResult {
        for yi in (c.1 - r - 0.5).ceil() as i32..=(c.1 + r - 0.5).floor() as i32 {
            let dy = yi as f64 + 0.5 - c.1;
            let h = (r * r - dy * dy).max(0.0).sqrt();
            self.run(c.0 - h, c.0 + h, yi, px)?;
        }
        Ok(())
    }

    /// The pixels of row `y` whose centres lie in `[xl, xr]`.
    fn run(&self, xl: f64, xr: f64, y: i32, px: ShapeStyle) -> DResult {
        let (x0, x1) = ((xl - 0.5).ceil() as i32, (xr - 0.5).floor() as i32);
        if x1 < x0 {
            return Ok(());
        }
        self.root
            .draw(&PathElement::new(vec![(x0, y), (x1, y)], px))
            .map_err(Self::err)
    }

    /// Clip a polyline to the plot area, dash it, draw it.
    pub(crate) fn stroke(&self, pts: &[P], c: Color, style: &Style) -> DResult {
        let st = shape(c, style.width);
        let pat = dash_pattern(style.dash, style.width);
        // An isolated point of a line is not drawn (as in matplotlib); use points for that.
        for part in geom::clip_polyline(pts, &self.rect)
            .into_iter()
            .filter(|p| p.len() >= 2)
        {
            if pat.is_empty() {
                self.path(&part, st)?;
            } else {
                for d in geom::dash_polyline(&part, &pat) {
                    self.path(&d, st)?;
                }
            }
        }
        Ok(())
    }

    pub(crate) fn polygon(&self, pts: &[P], c: Color, alpha: f64) -> DResult {
        let clipped = geom::clip_polygon(pts, &self.rect);
        if clipped.len() < 3 {
            return Ok(());
        }
        let ip: Vec<(i32, i32)> = clipped.iter().map(|&p| self.px(p)).collect();
        let st = ShapeStyle {
            color: rgba(c, alpha),
            filled: true,
            stroke_width: 0,
        };
        self.root.draw(&Polygon::new(ip, st)).map_err(Self::err)
    }

    pub(crate) fn text(&self, s: &str, at: (i32, i32), st: &TextStyle) -> DResult {
        let mut st = st.clone();
        st.font = st.font.resize(st.font.get_size() * self.k as f64);
        let s = super::text::clean(s);
        self.root
            .draw_text(&s, &st, self.ipx(at))
            .map_err(Self::err)
    }

    pub(crate) fn circle(&self, at: (i32, i32), r: u32, st: ShapeStyle) -> DResult {
        self.root
            .draw(&Circle::new(self.ipx(at), r * self.k as u32, self.st(st)))
            .map_err(Self::err)
    }

    pub(crate) fn rect(&self, a: (i32, i32), b: (i32, i32), st: ShapeStyle) -> DResult {
        self.root
            .draw(&Rectangle::new([self.ipx(a), self.ipx(b)], self.st(st)))
            .map_err(Self::err)
    }

    pub(crate) fn segment(&self, a: (i32, i32), b: (i32, i32), st: ShapeStyle) -> DResult {
        self.path(&[(a.0 as f64, a.1 as f64), (b.0 as f64, b.1 as f64)], st)
    }

    pub(crate) fn marker(&self, at: P, shape_: Marker, size: u32, c: Color, width: u32) -> DResult {
        let (x, y) = (at.0.round() as i32, at.1.round() as i32);
        let s = size as i32;
        let st = shape(c, width);
        match shape_ {
            Marker::Plus => {
                self.segment((x - s, y), (x + s, y), st)?;
                self.segment((x, y - s), (x, y + s), st)
            }
            Marker::Cross => {
                self.segment((x - s, y - s), (x + s, y + s), st)?;
                self.segment((x - s, y + s), (x + s, y - s), st)
            }
            Marker::Circle => self.circle((x, y), size, st),
            Marker::Dot => self.circle((x, y), size, st.filled()),
            Marker::Square => self.rect((x - s, y - s), (x + s, y + s), st),
        }
    }
}
