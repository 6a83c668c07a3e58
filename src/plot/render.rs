//! Drawing a resolved figure on a plotters backend, in absolute pixel coordinates.
//!
//! We do our own mapping, clipping, decimation and dashes (rather than plotters' chart
//! builder) so that log axes, equal aspect, per-pixel decimation and clipping behave the
//! same on the SVG and the bitmap backend.

use std::collections::HashSet;

use plotters::prelude::{BitMapBackend, DrawingBackend, IntoDrawingArea, SVGBackend};
use plotters::style::text_anchor::{HPos, VPos};
use plotters::style::{FontTransform, RGBAColor};

use super::frame::Frame;
use super::geom::Rect;
use super::layout;
use super::legend::{draw_legend, Swatch};
use super::pen::{shape, text_style, Area, DResult, Pen, BAND_ALPHA};
use super::shapes::{
    band_polygons, circle_polylines, item_colors, line_polylines, point_radius, step_points,
};
use super::text::{self as tx, ensure_font};
use super::{Color, Dash, Figure, Item, Panel, Scale, SeriesKind, Style};
use crate::{Error, Result};

/// Render into an SVG string.
pub(crate) fn svg_string(fig: &Figure) -> Result<String> {
    ensure_font()?;
    let frames = layout::frames(fig)?;
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, (fig.width, fig.height)).into_drawing_area();
        draw(fig, &frames, &root, 1)?;
        root.present().map_err(|e| failed(fig, e))?;
    }
    Ok(s)
}

/// Supersampling factor of the bitmap: 4 keeps the rounding of stroke outlines to the
/// supersampled grid below 1/8 px of a 2 px line.
const SS: i32 = 4;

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
    ensure_font()?;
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
        let st = text_style(tx::TITLE_PX, true, Color::BLACK, HPos::Center, VPos::Top);
        pen.text(&fig.title, (fig.width as i32 / 2, 10), &st)?;
    }
    for ((p, _), f) in fig.panels.iter().zip(frames) {
        draw_panel(&pen, p, f)?;
    }
    Ok(())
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
                        let r = point_radius(s.style.width);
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
                    let st = text_style(tx::TEXT_PX, false, *color, HPos::Left, VPos::Bottom);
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
    let xl = text_style(tx::TICK_PX, false, Color::BLACK, HPos::Center, VPos::Top);
    for t in &f.x_ticks {
        let Some(x) = f.x_px(t.value) else { continue };
        if x < rect.x0 - 0.5 || x > rect.x1 + 0.5 {
            continue;
        }
        let xi = x.round() as i32;
        let len = if t.major { tx::TICK_LEN } else { 3 };
        pen.path(&[(x, rect.y1), (x, rect.y1 + len as f64)], tick_st)?;
        if let Some(l) = &t.label {
            pen.text(l, (xi, f.bottom + tx::TICK_LEN + 4), &xl)?;
        }
    }
    let yl = text_style(tx::TICK_PX, false, Color::BLACK, HPos::Right, VPos::Center);
    for t in &f.y_ticks {
        let Some(y) = f.y_px(t.value) else { continue };
        if y < rect.y0 - 0.5 || y > rect.y1 + 0.5 {
            continue;
        }
        let yi = y.round() as i32;
        let len = if t.major { tx::TICK_LEN } else { 3 };
        pen.path(&[(rect.x0 - len as f64, y), (rect.x0, y)], tick_st)?;
        if let Some(l) = &t.label {
            pen.text(l, (f.left - tx::TICK_LEN - 4, yi), &yl)?;
        }
    }

    // Axis labels and panel title.
    let (cx0, cy0, _, cy1) = f.cell;
    if !p.x.label.is_empty() {
        let st = text_style(
            tx::LABEL_PX,
            false,
            Color::BLACK,
            HPos::Center,
            VPos::Bottom,
        );
        pen.text(&p.x.label, ((f.left + f.right) / 2, cy1 - 8), &st)?;
    }
    if !p.y.label.is_empty() {
        let st = text_style(tx::LABEL_PX, false, Color::BLACK, HPos::Center, VPos::Top)
            .transform(FontTransform::Rotate270);
        pen.text(&p.y.label, (cx0 + 10, (f.top + f.bottom) / 2), &st)?;
    }
    if let Some(t) = &p.title {
        let st = text_style(
            tx::PANEL_TITLE_PX,
            true,
            Color::BLACK,
            HPos::Center,
            VPos::Top,
        );
        pen.text(t, ((f.left + f.right) / 2, cy0 + 6), &st)?;
    }

    if let (Some(b), false) = (&f.legend, legend.is_empty()) {
        draw_legend(&pen, b, &legend)?;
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
    for run in circle_polylines(f, (cx, cy, r)) {
        pen.stroke(&run, c, style)?;
    }
    Ok(())
}
