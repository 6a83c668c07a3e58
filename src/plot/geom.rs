//! Pixel-space geometry: min/max decimation, clipping to the plot rectangle, dashes.

/// A point in pixel coordinates (y downwards), before rounding.
pub(crate) type P = (f64, f64);

/// Indices of the points to keep so that a line through them looks the same as the full
/// line at `buckets` pixel columns over `x_range`: for every run of consecutive points in
/// one column, the first, the last, the minimum and the maximum `y` (M4 decimation).
///
/// Points whose `x` or `y` is not finite are always kept (they break the line) and end the
/// current run. Points outside `x_range` fall into one bucket on either side. Indices are
/// ascending. With `buckets == 0` or an empty/invalid range every index is kept.
///
/// ```
/// let xs: Vec<f64> = (0..1000).map(|i| i as f64).collect();
/// let ys: Vec<f64> = xs.iter().map(|x| (x * 0.1).sin()).collect();
/// let keep = armlock::plot::decimate_minmax(&xs, &ys, (0.0, 1000.0), 10);
/// assert!(keep.len() <= 40);
/// ```
pub fn decimate_minmax(xs: &[f64], ys: &[f64], x_range: (f64, f64), buckets: usize) -> Vec<usize> {
    let n = xs.len().min(ys.len());
    let (x0, x1) = x_range;
    let span = x1 - x0;
    if buckets == 0 || !(span.is_finite() && span > 0.0) {
        return (0..n).collect();
    }
    let scale = buckets as f64 / span;
    decimate_by(
        n,
        |i| {
            let (x, y) = (xs[i], ys[i]);
            if !(x.is_finite() && y.is_finite()) {
                return None;
            }
            let b = ((x - x0) * scale).floor();
            Some(b.clamp(-1.0, buckets as f64) as i64)
        },
        |i| ys[i],
    )
}

/// M4 decimation with a bucket function (`None` = break point, always kept).
pub(crate) fn decimate_by(
    n: usize,
    bucket: impl Fn(usize) -> Option<i64>,
    value: impl Fn(usize) -> f64,
) -> Vec<usize> {
    let mut out = Vec::new();
    // Current run: bucket, first, last, argmin, argmax.
    let mut run: Option<(i64, usize, usize, usize, usize)> = None;
    let flush = |out: &mut Vec<usize>, r: (i64, usize, usize, usize, usize)| {
        let (_, first, last, imin, imax) = r;
        let mut k = [first, imin, imax, last];
        k.sort_unstable();
        for (j, &i) in k.iter().enumerate() {
            if j == 0 || k[j - 1] != i {
                out.push(i);
            }
        }
    };
    for i in 0..n {
        match bucket(i) {
            None => {
                if let Some(r) = run.take() {
                    flush(&mut out, r);
                }
                out.push(i);
            }
            Some(b) => match run.as_mut() {
                Some(r) if r.0 == b => {
                    r.2 = i;
                    let v = value(i);
                    if v < value(r.3) {
                        r.3 = i;
                    }
                    if v > value(r.4) {
                        r.4 = i;
                    }
                }
                _ => {
                    if let Some(r) = run.take() {
                        flush(&mut out, r);
                    }
                    run = Some((b, i, i, i, i));
                }
            },
        }
    }
    if let Some(r) = run {
        flush(&mut out, r);
    }
    out
}

/// An axis-aligned pixel rectangle `[x0, x1] x [y0, y1]`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Rect {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

impl Rect {
    pub fn contains(&self, p: P) -> bool {
        p.0 >= self.x0 && p.0 <= self.x1 && p.1 >= self.y0 && p.1 <= self.y1
    }
}

/// Liang-Barsky: the part of segment `a-b` inside `r`, if any.
pub(crate) fn clip_segment(a: P, b: P, r: &Rect) -> Option<(P, P)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0 = 0.0_f64;
    let mut t1 = 1.0_f64;
    for (p, q) in [
        (-dx, a.0 - r.x0),
        (dx, r.x1 - a.0),
        (-dy, a.1 - r.y0),
        (dy, r.y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                if t > t1 {
                    return None;
                }
                t0 = t0.max(t);
            } else {
                if t < t0 {
                    return None;
                }
                t1 = t1.min(t);
            }
        }
    }
    if !(t0.is_finite() && t1.is_finite()) {
        return None;
    }
    Some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

/// Clip a polyline to `r`; the visible parts as separate polylines.
pub(crate) fn clip_polyline(pts: &[P], r: &Rect) -> Vec<Vec<P>> {
    let mut out: Vec<Vec<P>> = Vec::new();
    if pts.len() == 1 {
        if r.contains(pts[0]) {
            out.push(vec![pts[0]]);
        }
        return out;
    }
    let mut cur: Vec<P> = Vec::new();
    for w in pts.windows(2) {
        match clip_segment(w[0], w[1], r) {
            Some((a, b)) => {
                let joined = cur.last().is_some_and(|&l| l == a);
                if !joined {
                    if cur.len() > 1 {
                        out.push(std::mem::take(&mut cur));
                    }
                    cur.clear();
                    cur.push(a);
                }
                cur.push(b);
            }
            None => {
                if cur.len() > 1 {
                    out.push(std::mem::take(&mut cur));
                }
                cur.clear();
            }
        }
    }
    if cur.len() > 1 {
        out.push(cur);
    }
    out
}

/// Sutherland-Hodgman: clip a (closed) polygon to `r`.
pub(crate) fn clip_polygon(poly: &[P], r: &Rect) -> Vec<P> {
    let mut pts: Vec<P> = poly.to_vec();
    // Each edge: inside test and intersection with the boundary line.
    for edge in 0..4 {
        if pts.is_empty() {
            break;
        }
        let inside = |p: P| match edge {
            0 => p.0 >= r.x0,
            1 => p.0 <= r.x1,
            2 => p.1 >= r.y0,
            _ => p.1 <= r.y1,
        };
        let cross = |a: P, b: P| -> P {
            match edge {
                0 | 1 => {
                    let x = if edge == 0 { r.x0 } else { r.x1 };
                    let t = (x - a.0) / (b.0 - a.0);
                    (x, a.1 + t * (b.1 - a.1))
                }
                _ => {
                    let y = if edge == 2 { r.y0 } else { r.y1 };
                    let t = (y - a.1) / (b.1 - a.1);
                    (a.0 + t * (b.0 - a.0), y)
                }
            }
        };
        let input = std::mem::take(&mut pts);
        let n = input.len();
        for i in 0..n {
            let cur = input[i];
            let prev = input[(i + n - 1) % n];
            match (inside(prev), inside(cur)) {
                (true, true) => pts.push(cur),
                (true, false) => pts.push(cross(prev, cur)),
                (false, true) => {
                    pts.push(cross(prev, cur));
                    pts.push(cur);
                }
                (false, false) => {}
            }
        }
    }
    pts
}

/// Split a polyline into dashes following `pattern` (on, off, on, off, ... lengths in px).
pub(crate) fn dash_polyline(pts: &[P], pattern: &[f64]) -> Vec<Vec<P>> {
    let mut out = Vec::new();
    if pattern.is_empty() || pts.len() < 2 || pattern.iter().any(|&l| l <= 0.0) {
        if pts.len() >= 2 {
            out.push(pts.to_vec());
        }
        return out;
    }
    let mut k = 0; // pattern index; even = drawn
    let mut left = pattern[0];
    let mut cur: Vec<P> = vec![pts[0]];
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        let mut t = 0.0;
        while len - t > left {
            t += left;
            let p = (a.0 + (b.0 - a.0) * t / len, a.1 + (b.1 - a.1) * t / len);
            if k % 2 == 0 {
                cur.push(p);
                out.push(std::mem::take(&mut cur));
            } else {
                cur = vec![p];
            }
            k = (k + 1) % pattern.len();
            left = pattern[k];
        }
        left -= len - t;
        if k % 2 == 0 {
            cur.push(b);
        }
    }
    if k % 2 == 0 && cur.len() >= 2 {
        out.push(cur);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clip_inside_and_crossing() {
        let r = Rect {
            x0: 0.0,
            y0: 0.0,
            x1: 10.0,
            y1: 10.0,
        };
        let (a, b) = clip_segment((-5.0, 5.0), (15.0, 5.0), &r).unwrap();
        assert_eq!(a, (0.0, 5.0));
        assert_eq!(b, (10.0, 5.0));
        assert!(clip_segment((-5.0, -5.0), (-1.0, 20.0), &r).is_none());
        let lines = clip_polyline(&[(1.0, 1.0), (5.0, 20.0), (9.0, 1.0)], &r);
        assert_eq!(lines.len(), 2);
        let poly = clip_polygon(
            &[(-5.0, -5.0), (15.0, -5.0), (15.0, 15.0), (-5.0, 15.0)],
            &r,
        );
        assert_eq!(poly.len(), 4);
        for p in poly {
            assert!(r.contains(p));
        }
    }

    #[test]
    fn dashes_cover_the_on_fraction() {
        let d = dash_polyline(&[(0.0, 0.0), (100.0, 0.0)], &[6.0, 4.0]);
        let on: f64 = d.iter().map(|s| s.last().unwrap().0 - s[0].0).sum();
        assert!((on - 60.0).abs() < 1e-9, "{on}");
    }
}
