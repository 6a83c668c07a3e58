//! What a panel draws, in pixels: line polylines (decimated per pixel column), band
//! polygons, step outlines, circles; and the whole of it as strokes and dots, for legend
//! placement and the figure check.

use super::frame::Frame;
use super::geom::{self, P};
use super::pen::REF_COLOR;
use super::{Color, Item, Panel, Scale, SeriesKind, PALETTE};

/// The colour each item is drawn in: series cycle through the palette.
pub(crate) fn item_colors(p: &Panel) -> Vec<Color> {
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
pub(crate) fn line_polylines(f: &Frame, xs: &[f64], ys: &[f64]) -> Vec<Vec<P>> {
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
pub(crate) fn band_polygons(f: &Frame, xs: &[f64], lo: &[f64], hi: &[f64]) -> Vec<Vec<P>> {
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

pub(crate) fn step_points(xs: &[f64], ys: &[f64]) -> (Vec<f64>, Vec<f64>) {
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

/// A circle of radius `r` around `(cx, cy)` in data units as pixel polylines (broken where
/// a point is not drawable, e.g. at `<= 0` on a log axis).
pub(crate) fn circle_polylines(f: &Frame, (cx, cy, r): (f64, f64, f64)) -> Vec<Vec<P>> {
    const N: usize = 720;
    let mut runs: Vec<Vec<P>> = vec![Vec::new()];
    for k in 0..=N {
        let a = std::f64::consts::TAU * k as f64 / N as f64;
        match f.to_pixel(cx + r * a.cos(), cy + r * a.sin()) {
            Some(q) => runs.last_mut().map_or((), |v| v.push(q)),
            None => runs.push(Vec::new()),
        }
    }
    runs.retain(|r| r.len() >= 2);
    runs
}

/// Everything a panel draws inside its plot area, in pixels: strokes (polylines with their
/// half width; a band contributes its outline and one vertical stroke per column, so a box
/// over its inside counts as covering it) and dots (centre and radius: point series and
/// markers). Grid lines and text are not data.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Drawn {
    pub lines: Vec<(Vec<(f64, f64)>, f64)>,
    pub dots: Vec<((f64, f64), f64)>,
}

/// What panel `p` draws on frame `f`, clipped to the plot area.
pub(crate) fn drawn(p: &Panel, f: &Frame) -> Drawn {
    let rect = geom::Rect {
        x0: f.left as f64,
        y0: f.top as f64,
        x1: f.right as f64,
        y1: f.bottom as f64,
    };
    let mut d = Drawn::default();
    let push = |d: &mut Drawn, pl: &[P], width: u32| {
        for part in geom::clip_polyline(pl, &rect) {
            if part.len() >= 2 {
                d.lines.push((part, 0.5 * width.max(1) as f64));
            }
        }
    };
    for it in &p.items {
        match it {
            Item::Series(s) => {
                if let Some((lo, hi)) = &s.band {
                    for poly in band_polygons(f, &s.xs, lo, hi) {
                        let m = poly.len() / 2;
                        for i in 0..m {
                            push(&mut d, &[poly[i], poly[poly.len() - 1 - i]], 1);
                        }
                        let mut closed = poly.clone();
                        closed.push(poly[0]);
                        push(&mut d, &closed, 1);
                    }
                }
                match s.kind {
                    SeriesKind::Line => {
                        for pl in line_polylines(f, &s.xs, &s.ys) {
                            push(&mut d, &pl, s.style.width);
                        }
                    }
                    SeriesKind::Step => {
                        let (sx, sy) = step_points(&s.xs, &s.ys);
                        for pl in line_polylines(f, &sx, &sy) {
                            push(&mut d, &pl, s.style.width);
                        }
                    }
                    SeriesKind::Points => {
                        let r = point_radius(s.style.width) as f64;
                        for (&x, &y) in s.xs.iter().zip(&s.ys) {
                            if let Some(q) = f.to_pixel(x, y) {
                                if rect.contains(q) {
                                    d.dots.push((q, r));
                                }
                            }
                        }
                    }
                    SeriesKind::Band => {}
                }
            }
            Item::HLine { y, style, .. } => {
                if let Some(py) = f.y_px(*y) {
                    push(&mut d, &[(rect.x0, py), (rect.x1, py)], style.width);
                }
            }
            Item::VLine { x, style, .. } => {
                if let Some(px) = f.x_px(*x) {
                    push(&mut d, &[(px, rect.y0), (px, rect.y1)], style.width);
                }
            }
            Item::Circle {
                cx, cy, r, style, ..
            } => {
                for pl in circle_polylines(f, (*cx, *cy, *r)) {
                    push(&mut d, &pl, style.width);
                }
            }
            Item::Marker { x, y, size, .. } => {
                if let Some(q) = f.to_pixel(*x, *y) {
                    if rect.contains(q) {
                        d.dots.push((q, *size as f64));
                    }
                }
            }
            Item::Text { .. } => {}
        }
    }
    d
}

/// Radius (px) of the dots of a point series drawn with stroke width `w`.
pub(crate) fn point_radius(w: u32) -> u32 {
    1 + w.max(1)
}
