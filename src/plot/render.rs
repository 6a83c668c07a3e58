//! Drawing a resolved figure on a plotters backend, in absolute pixel coordinates.
//!
//! We do our own mapping, clipping, decimation and dashes (rather than plotters' chart
//! builder) so that log axes, equal aspect, per-pixel decimation and clipping behave the
//! same on the SVG and the bitmap backend.

use std::collections::HashSet;

use plotters::coord::Shift;
use plotters::prelude::{
    BitMapBackend, Circle, DrawingArea, DrawingBackend, IntoDrawingArea, PathElement, Polygon,
    Rectangle, SVGBackend,
};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{
    FontDesc, FontFamily, FontStyle, FontTransform, RGBAColor, ShapeStyle, TextStyle,
};

use super::geom::{self, Rect, P};
use super::layout::{self, Frame};
use super::{Color, Dash, Figure, Item, Legend, Marker, Panel, Scale, SeriesKind, Style, PALETTE};
use crate::{Error, Result};

type Area<DB> = DrawingArea<DB, Shift>;

/// Colour of items without a colour that are not series (reference lines, circles, ...).
const REF_COLOR: Color = Color::rgb(70, 70, 70);
const BAND_ALPHA: f64 = 0.22;

fn rgba(c: Color, a: f64) -> RGBAColor {
    RGBAColor(c.r, c.g, c.b, a)
}

fn shape(c: Color, width: u32) -> ShapeStyle {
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
    FontDesc::new(FontFamily::Name(layout::FAMILY), size, st)
}

fn text_style(size: f64, bold: bool, c: Color, h: HPos, v: VPos) -> TextStyle<'static> {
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

/// Render into an SVG string.
pub(crate) fn svg_string(fig: &Figure) -> Result<String> {
    layout::ensure_font()?;
    let frames = layout::frames(fig)?;
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, (fig.width, fig.height)).into_drawing_area();
        draw(fig, &frames, &root, 1)?;
        root.present().map_err(|e| failed(fig, e))?;
    }
    Ok(s)
}

/// Supersampling factor of the bitmap.
const SS: i32 = 2;

/// Average `k x k` blocks of an RGB image of `(w k) x (h k)` pixels into `w x h`.
fn downsample(big: &[u8], w: usize, h: usize, k: usize) -> Vec<u8> {
    let bw = w * k;
    let mut out = vec![0u8; w * h * 3];
    let n = (k * k) as u32;
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                let mut sum = 0u32;
                for dy in 0..k {
                    let row = (y * k + dy) * bw;
                    for dx in 0..k {
                        sum += big[(row + x * k + dx) * 3 + c] as u32;
                    }
                }
                out[(y * w + x) * 3 + c] = ((sum + n / 2) / n) as u8;
            }
        }
    }
    out
}

/// Render into PNG bytes.
pub(crate) fn png_bytes(fig: &Figure) -> Result<Vec<u8>> {
    layout::ensure_font()?;
    let frames = layout::frames(fig)?;
    let (w, h) = (fig.width, fig.height);
    // Draw at SS x the size and average SS x SS blocks: the bitmap backend does not
    // anti-alias, this does.
    let (sw, sh) = (w * SS as u32, h * SS as u32);
    let mut big = vec![255u8; sw as usize * sh as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut big, (sw, sh)).into_drawing_area();
        draw(fig, &frames, &root, SS)?;
        root.present().map_err(|e| failed(fig, e))?;
    }
    let buf = downsample(&big, w as usize, h as usize, SS as usize);
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc.write_header().map_err(|e| failed(fig, e))?;
        wr.write_image_data(&buf).map_err(|e| failed(fig, e))?;
        wr.finish().map_err(|e| failed(fig, e))?;
    }
    Ok(out)
}

fn failed(fig: &Figure, e: impl std::fmt::Display) -> Error {
    Error::failed(format!("drawing figure '{}': {e}", fig.title))
}

/// Drawing errors carry the backend's error type; we only need their message.
type DResult = std::result::Result<(), String>;

fn draw<DB: DrawingBackend>(fig: &Figure, frames: &[Frame], root: &Area<DB>, k: i32) -> Result<()> {
    draw_all(fig, frames, root, k).map_err(|e| failed(fig, e))
}

fn draw_all<DB: DrawingBackend>(
    fig: &Figure,
    frames: &[Frame],
    root: &Area<DB>,
    k: i32,
) -> DResult {
    let e = |e: plotters::drawing::DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&RGBAColor(255, 255, 255, 1.0)).map_err(e)?;
    let pen = Pen {
        root,
        rect: Rect {
            x0: 0.0,
            y0: 0.0,
            x1: fig.width as f64,
            y1: fig.height as f64,
        },
        k,
    };
    if !fig.title.is_empty() {
        let st = text_style(
            layout::TITLE_PX,
            true,
            Color::BLACK,
            HPos::Center,
            VPos::Top,
        );
        pen.text(&fig.title, (fig.width as i32 / 2, 10), &st)?;
    }
    for ((p, _), f) in fig.panels.iter().zip(frames) {
        draw_panel(&pen, p, f)?;
    }
    Ok(())
}

/// Pixel-space drawing helpers bound to one panel. All drawing goes through here so that
/// the bitmap can be rendered supersampled: coordinates, widths and font sizes are in
/// figure pixels and multiplied by `k` on the way out.
struct Pen<'a, DB: DrawingBackend> {
    root: &'a Area<DB>,
    rect: Rect,
    /// Supersampling factor (1 for SVG). With `k > 1` (bitmap) wide polylines are also drawn
    /// segment by segment: the bitmap backend joins wide segments with unlimited miters,
    /// which spike far out at sharp corners (noisy data).
    k: i32,
}

impl<DB: DrawingBackend> Pen<'_, DB> {
    fn err(e: plotters::drawing::DrawingAreaErrorKind<DB::ErrorType>) -> String {
        e.to_string()
    }

    fn with_rect(&self, rect: Rect) -> Pen<'_, DB> {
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
    fn path(&self, pts: &[P], st: ShapeStyle) -> DResult {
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
        let st = self.st(st);
        if self.k > 1 && st.stroke_width > 1 && ip.len() > 2 {
            for w in ip.windows(2) {
                self.root
                    .draw(&PathElement::new(vec![w[0], w[1]], st))
                    .map_err(Self::err)?;
            }
            return Ok(());
        }
        self.root.draw(&PathElement::new(ip, st)).map_err(Self::err)
    }

    /// Clip a polyline to the plot area, dash it, draw it.
    fn stroke(&self, pts: &[P], c: Color, style: &Style) -> DResult {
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

    fn polygon(&self, pts: &[P], c: Color, alpha: f64) -> DResult {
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

    fn text(&self, s: &str, at: (i32, i32), st: &TextStyle) -> DResult {
        let mut st = st.clone();
        st.font = st.font.resize(st.font.get_size() * self.k as f64);
        self.root.draw_text(s, &st, self.ipx(at)).map_err(Self::err)
    }

    fn circle(&self, at: (i32, i32), r: u32, st: ShapeStyle) -> DResult {
        self.root
            .draw(&Circle::new(self.ipx(at), r * self.k as u32, self.st(st)))
            .map_err(Self::err)
    }

    fn rect(&self, a: (i32, i32), b: (i32, i32), st: ShapeStyle) -> DResult {
        self.root
            .draw(&Rectangle::new([self.ipx(a), self.ipx(b)], self.st(st)))
            .map_err(Self::err)
    }

    fn segment(&self, a: (i32, i32), b: (i32, i32), st: ShapeStyle) -> DResult {
        self.root
            .draw(&PathElement::new(
                vec![self.ipx(a), self.ipx(b)],
                self.st(st),
            ))
            .map_err(Self::err)
    }

    fn marker(&self, at: P, shape_: Marker, size: u32, c: Color, width: u32) -> DResult {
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

/// The colour each item is drawn in: series cycle through the palette.
fn item_colors(p: &Panel) -> Vec<Color> {
    let mut k = 0;
    p.items
        .iter()
        .map(|it| match it {
            Item::Series(s) => s.style.color.unwrap_or_else(|| {
                let c = PALETTE[k % PALETTE.len()];
                k += 1;
                c
            }),
            Item::HLine { style, .. }
            | Item::VLine { style, .. }
            | Item::Circle { style, .. }
            | Item::Marker { style, .. } => style.color.unwrap_or(REF_COLOR),
            Item::Text { color, .. } => *color,
        })
        .collect()
}

/// Map a series' points to pixels and, for lines longer than 4x the plot width, keep per
/// run of points in one pixel column the first, min, max and last (streaming M4, the same
/// rule as [`geom::decimate_minmax`]). Non-drawable points break the line.
fn line_polylines(f: &Frame, xs: &[f64], ys: &[f64]) -> Vec<Vec<P>> {
    let n = xs.len().min(ys.len());
    let (mx, my) = (f.x_map(), f.y_map());
    let decimate = n > 4 * (f.right - f.left) as usize;
    let mut out = Vec::new();
    let mut cur: Vec<P> = Vec::new();
    // Current run: column, and (index, point) of first, min y, max y, last.
    let mut run: Option<(f64, [(usize, P); 4])> = None;
    let flush = |run: &mut Option<(f64, [(usize, P); 4])>, cur: &mut Vec<P>| {
        if let Some((_, mut k)) = run.take() {
            k.sort_unstable_by_key(|e| e.0);
            for (j, e) in k.iter().enumerate() {
                if j == 0 || k[j - 1].0 != e.0 {
                    cur.push(e.1);
                }
            }
        }
    };
    for i in 0..n {
        let p = match (mx.px(xs[i]), my.px(ys[i])) {
            (Some(x), Some(y)) => (x, y),
            _ => {
                flush(&mut run, &mut cur);
                if !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
                continue;
            }
        };
        if !decimate {
            cur.push(p);
            continue;
        }
        let col = p.0.floor();
        match run.as_mut() {
            Some((c, k)) if *c == col => {
                // k = [first, min y, max y, last]; pixel y is inverted, min/max symmetric.
                if p.1 < k[1].1 .1 {
                    k[1] = (i, p);
                }
                if p.1 > k[2].1 .1 {
                    k[2] = (i, p);
                }
                k[3] = (i, p);
            }
            _ => {
                flush(&mut run, &mut cur);
                run = Some((col, [(i, p); 4]));
            }
        }
    }
    flush(&mut run, &mut cur);
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// The band polygons (one per run of drawable points), reduced per pixel column when long.
fn band_polygons(f: &Frame, xs: &[f64], lo: &[f64], hi: &[f64]) -> Vec<Vec<P>> {
    // On a log axis a non-positive lower bound means "down to the bottom": map it below.
    let below = f.bottom as f64 + 4.0;
    let (mx, my) = (f.x_map(), f.y_map());
    let ypx = |v: f64| match my.px(v) {
        Some(y) => Some(y),
        None if f.y_scale == Scale::Log10 && v.is_finite() && v <= 0.0 => Some(below),
        None => None,
    };
    let width = (f.right - f.left) as usize;
    let reduce = xs.len() > 4 * width;
    let mut out = Vec::new();
    // Per run: (x, top, bottom) in pixels.
    let mut run: Vec<(f64, f64, f64)> = Vec::new();
    let flush = |run: &mut Vec<(f64, f64, f64)>, out: &mut Vec<Vec<P>>| {
        if run.len() >= 2 {
            let mut poly: Vec<P> = run.iter().map(|&(x, t, _)| (x, t)).collect();
            poly.extend(run.iter().rev().map(|&(x, _, b)| (x, b)));
            out.push(poly);
        }
        run.clear();
    };
    for i in 0..xs.len() {
        let p = match (mx.px(xs[i]), ypx(hi[i]), ypx(lo[i])) {
            (Some(x), Some(t), Some(b)) => Some((x, t.min(b), t.max(b))),
            _ => None,
        };
        match p {
            None => flush(&mut run, &mut out),
            Some((x, t, b)) => match run.last_mut() {
                Some(last) if reduce && last.0.floor() == x.floor() => {
                    last.1 = last.1.min(t);
                    last.2 = last.2.max(b);
                }
                _ => run.push((x, t, b)),
            },
        }
    }
    flush(&mut run, &mut out);
    out
}

fn step_points(xs: &[f64], ys: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = xs.len().min(ys.len());
    let mut sx = Vec::with_capacity(2 * n);
    let mut sy = Vec::with_capacity(2 * n);
    for i in 0..n {
        sx.push(xs[i]);
        sy.push(ys[i]);
        if i + 1 < n {
            sx.push(xs[i + 1]);
            sy.push(ys[i]);
        }
    }
    (sx, sy)
}

/// What a legend entry shows.
enum Swatch {
    Line(Style),
    LineBand(Style),
    Band,
    Points,
    Marker(Marker, u32),
}

fn draw_panel<DB: DrawingBackend>(fig_pen: &Pen<DB>, p: &Panel, f: &Frame) -> DResult {
    let rect = Rect {
        x0: f.left as f64,
        y0: f.top as f64,
        x1: f.right as f64,
        y1: f.bottom as f64,
    };
    let pen = fig_pen.with_rect(rect);
    let colors = item_colors(p);

    // Grid: minor first so major lines sit on top.
    if p.grid {
        for major in [false, true] {
            let c = if major {
                Color::rgb(208, 208, 208)
            } else {
                Color::rgb(236, 236, 236)
            };
            for t in f.x_ticks.iter().filter(|t| t.major == major) {
                if let Some(x) = f.x_px(t.value) {
                    pen.stroke(&[(x, rect.y0), (x, rect.y1)], c, &Style::new().width(1))?;
                }
            }
            for t in f.y_ticks.iter().filter(|t| t.major == major) {
                if let Some(y) = f.y_px(t.value) {
                    pen.stroke(&[(rect.x0, y), (rect.x1, y)], c, &Style::new().width(1))?;
                }
            }
        }
    }

    // Bands under everything else.
    for (it, &c) in p.items.iter().zip(&colors) {
        if let Item::Series(s) = it {
            if let Some((lo, hi)) = &s.band {
                for poly in band_polygons(f, &s.xs, lo, hi) {
                    pen.polygon(&poly, c, BAND_ALPHA)?;
                }
            }
        }
    }

    let mut legend: Vec<(String, Color, Swatch)> = Vec::new();
    for (it, &c) in p.items.iter().zip(&colors) {
        match it {
            Item::Series(s) => {
                match s.kind {
                    SeriesKind::Line => {
                        for pl in line_polylines(f, &s.xs, &s.ys) {
                            pen.stroke(&pl, c, &s.style)?;
                        }
                    }
                    SeriesKind::Step => {
                        let (sx, sy) = step_points(&s.xs, &s.ys);
                        for pl in line_polylines(f, &sx, &sy) {
                            pen.stroke(&pl, c, &s.style)?;
                        }
                    }
                    SeriesKind::Points => {
                        let r = 1 + s.style.width.max(1);
                        let st = shape(c, 1).filled();
                        let mut seen = HashSet::new();
                        let (mx, my) = (f.x_map(), f.y_map());
                        for (&x, &y) in s.xs.iter().zip(&s.ys) {
                            if let (Some(qx), Some(qy)) = (mx.px(x), my.px(y)) {
                                let q = (qx, qy);
                                if rect.contains(q) {
                                    let ip = (q.0.round() as i32, q.1.round() as i32);
                                    if seen.insert(ip) {
                                        pen.circle(ip, r, st)?;
                                    }
                                }
                            }
                        }
                    }
                    SeriesKind::Band => {}
                }
                if !s.label.is_empty() {
                    let sw = match (s.kind, s.band.is_some()) {
                        (SeriesKind::Band, _) => Swatch::Band,
                        (SeriesKind::Points, _) => Swatch::Points,
                        (_, true) => Swatch::LineBand(s.style),
                        (_, false) => Swatch::Line(s.style),
                    };
                    legend.push((s.label.clone(), c, sw));
                }
            }
            Item::HLine { y, style, label } => {
                if let Some(py) = f.y_px(*y) {
                    pen.stroke(&[(rect.x0, py), (rect.x1, py)], c, style)?;
                }
                if !label.is_empty() {
                    legend.push((label.clone(), c, Swatch::Line(*style)));
                }
            }
            Item::VLine { x, style, label } => {
                if let Some(px) = f.x_px(*x) {
                    pen.stroke(&[(px, rect.y0), (px, rect.y1)], c, style)?;
                }
                if !label.is_empty() {
                    legend.push((label.clone(), c, Swatch::Line(*style)));
                }
            }
            Item::Circle {
                cx,
                cy,
                r,
                style,
                label,
            } => {
                draw_circle(&pen, f, (*cx, *cy, *r), c, style)?;
                if !label.is_empty() {
                    legend.push((label.clone(), c, Swatch::Line(*style)));
                }
            }
            Item::Marker {
                x,
                y,
                shape: m,
                size,
                style,
                label,
            } => {
                if let Some(q) = f.to_pixel(*x, *y) {
                    if rect.contains(q) {
                        pen.marker(q, *m, *size, c, style.width)?;
                    }
                }
                if !label.is_empty() {
                    legend.push((label.clone(), c, Swatch::Marker(*m, style.width)));
                }
            }
            Item::Text { .. } => {}
        }
    }
    // Text last among the data items so it stays readable.
    for it in &p.items {
        if let Item::Text { x, y, text, color } = it {
            if let Some(q) = f.to_pixel(*x, *y) {
                if rect.contains(q) {
                    let st = text_style(layout::TEXT_PX, false, *color, HPos::Left, VPos::Bottom);
                    pen.text(text, (q.0.round() as i32 + 5, q.1.round() as i32 - 4), &st)?;
                }
            }
        }
    }

    // Frame, ticks, tick labels.
    pen.rect(
        (f.left, f.top),
        (f.right, f.bottom),
        shape(Color::rgb(60, 60, 60), 1),
    )?;
    let tick_st = shape(Color::rgb(60, 60, 60), 1);
    let xl = text_style(
        layout::TICK_PX,
        false,
        Color::BLACK,
        HPos::Center,
        VPos::Top,
    );
    for t in &f.x_ticks {
        let Some(x) = f.x_px(t.value) else { continue };
        if x < rect.x0 - 0.5 || x > rect.x1 + 0.5 {
            continue;
        }
        let xi = x.round() as i32;
        let len = if t.major { layout::TICK_LEN } else { 3 };
        pen.path(&[(x, rect.y1), (x, rect.y1 + len as f64)], tick_st)?;
        if let Some(l) = &t.label {
            pen.text(l, (xi, f.bottom + layout::TICK_LEN + 4), &xl)?;
        }
    }
    let yl = text_style(
        layout::TICK_PX,
        false,
        Color::BLACK,
        HPos::Right,
        VPos::Center,
    );
    for t in &f.y_ticks {
        let Some(y) = f.y_px(t.value) else { continue };
        if y < rect.y0 - 0.5 || y > rect.y1 + 0.5 {
            continue;
        }
        let yi = y.round() as i32;
        let len = if t.major { layout::TICK_LEN } else { 3 };
        pen.path(&[(rect.x0 - len as f64, y), (rect.x0, y)], tick_st)?;
        if let Some(l) = &t.label {
            pen.text(l, (f.left - layout::TICK_LEN - 4, yi), &yl)?;
        }
    }

    // Axis labels and panel title.
    let (cx0, cy0, _, cy1) = f.cell;
    if !p.x.label.is_empty() {
        let st = text_style(
            layout::LABEL_PX,
            false,
            Color::BLACK,
            HPos::Center,
            VPos::Bottom,
        );
        pen.text(&p.x.label, ((f.left + f.right) / 2, cy1 - 8), &st)?;
    }
    if !p.y.label.is_empty() {
        let st = text_style(
            layout::LABEL_PX,
            false,
            Color::BLACK,
            HPos::Center,
            VPos::Top,
        )
        .transform(FontTransform::Rotate270);
        pen.text(&p.y.label, (cx0 + 10, (f.top + f.bottom) / 2), &st)?;
    }
    if let Some(t) = &p.title {
        let st = text_style(
            layout::PANEL_TITLE_PX,
            true,
            Color::BLACK,
            HPos::Center,
            VPos::Top,
        );
        pen.text(t, ((f.left + f.right) / 2, cy0 + 6), &st)?;
    }

    if p.legend != Legend::Hidden && !legend.is_empty() {
        draw_legend(&pen, f, p.legend, &legend)?;
    }
    Ok(())
}

fn draw_circle<DB: DrawingBackend>(
    pen: &Pen<DB>,
    f: &Frame,
    (cx, cy, r): (f64, f64, f64),
    c: Color,
    style: &Style,
) -> DResult {
    if f.x_scale == Scale::Linear && f.y_scale == Scale::Linear && style.dash == Dash::Solid {
        let (ux, uy) = f.units_per_pixel();
        let (rx, ry) = (r / ux, r / uy);
        if let Some((px, py)) = f.to_pixel(cx, cy) {
            let rect = pen.rect;
            let inside = px - rx >= rect.x0
                && px + rx <= rect.x1
                && py - ry >= rect.y0
                && py + ry <= rect.y1;
            if (rx - ry).abs() <= 0.5 && inside {
                // A true circle: one <circle> element in SVG.
                return pen.circle(
                    (px.round() as i32, py.round() as i32),
                    rx.round() as u32,
                    shape(c, style.width),
                );
            }
        }
    }
    // Otherwise an ellipse in pixels, or clipped: a polyline in data space.
    const N: usize = 720;
    let mut runs: Vec<Vec<P>> = vec![Vec::new()];
    for k in 0..=N {
        let a = std::f64::consts::TAU * k as f64 / N as f64;
        match f.to_pixel(cx + r * a.cos(), cy + r * a.sin()) {
            Some(q) => runs.last_mut().map_or((), |v| v.push(q)),
            None => runs.push(Vec::new()),
        }
    }
    for run in runs.iter().filter(|r| r.len() >= 2) {
        pen.stroke(run, c, style)?;
    }
    Ok(())
}

fn draw_legend<DB: DrawingBackend>(
    pen: &Pen<DB>,
    f: &Frame,
    pos: Legend,
    entries: &[(String, Color, Swatch)],
) -> DResult {
    let row_h = layout::LEGEND_ROW;
    let sample_w = layout::LEGEND_SWATCH;
    let labels: Vec<&str> = entries.iter().map(|(l, _, _)| l.as_str()).collect();
    let (w, h) = layout::legend_box(&labels);
    let inset = 8;
    let (x0, y0) = match pos {
        Legend::TopLeft => (f.left + inset, f.top + inset),
        Legend::BottomLeft => (f.left + inset, f.bottom - inset - h),
        Legend::BottomRight => (f.right - inset - w, f.bottom - inset - h),
        Legend::Outside => (f.right + 12, f.top),
        _ => (f.right - inset - w, f.top + inset),
    };
    let bg = ShapeStyle {
        color: RGBAColor(255, 255, 255, 0.88),
        filled: true,
        stroke_width: 0,
    };
    pen.rect((x0, y0), (x0 + w, y0 + h), bg)?;
    pen.rect(
        (x0, y0),
        (x0 + w, y0 + h),
        shape(Color::rgb(175, 175, 175), 1),
    )?;
    let ts = text_style(
        layout::LEGEND_PX,
        false,
        Color::BLACK,
        HPos::Left,
        VPos::Center,
    );
    // The legend may stick out of a small plot area: draw it unclipped.
    let free = pen.with_rect(Rect {
        x0: f64::MIN,
        y0: f64::MIN,
        x1: f64::MAX,
        y1: f64::MAX,
    });
    for (k, (label, c, sw)) in entries.iter().enumerate() {
        let yc = y0 + 8 + row_h * k as i32 + row_h / 2 - 2;
        let (sx0, sx1) = ((x0 + 10) as f64, (x0 + 10 + sample_w) as f64);
        let band_rect = |pen: &Pen<DB>, alpha: f64| {
            pen.polygon(
                &[
                    (sx0, yc as f64 - 6.0),
                    (sx1, yc as f64 - 6.0),
                    (sx1, yc as f64 + 6.0),
                    (sx0, yc as f64 + 6.0),
                ],
                *c,
                alpha,
            )
        };
        match sw {
            Swatch::Line(st) => free.stroke(&[(sx0, yc as f64), (sx1, yc as f64)], *c, st)?,
            Swatch::LineBand(st) => {
                band_rect(&free, BAND_ALPHA)?;
                free.stroke(&[(sx0, yc as f64), (sx1, yc as f64)], *c, st)?;
            }
            Swatch::Band => band_rect(&free, BAND_ALPHA)?,
            Swatch::Points => {
                pen.circle((x0 + 10 + sample_w / 2, yc), 4, shape(*c, 1).filled())?;
            }
            Swatch::Marker(m, wd) => {
                free.marker(((x0 + 10 + sample_w / 2) as f64, yc as f64), *m, 6, *c, *wd)?;
            }
        }
        free.text(label, (x0 + 10 + sample_w + 8, yc), &ts)?;
    }
    Ok(())
}
