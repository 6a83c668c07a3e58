//! Validation and the pixel layout of panels: cells, margins, ranges, ticks, legends.

use super::frame::Frame;
use super::legend::{self, legend_box, legend_labels, OUTSIDE_GAP};
use super::shapes;
use super::text::{text_size, LABEL_PX, PANEL_TITLE_PX, TICK_LEN, TICK_PX, TITLE_PX};
use super::ticks::{auto_range, labelled, linear_ticks_min, ticks_for, MIN_LABELS};
use super::{Cell, Figure, Item, Legend, Panel, Scale, SeriesKind};
use crate::{Error, Result};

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

/// Space kept right of the plot area for an outside legend of panel `p` (0 without one).
fn outside_width(p: &Panel) -> i32 {
    let labels = legend_labels(p);
    if labels.is_empty() || p.legend == Legend::Hidden {
        0
    } else {
        legend_box(&labels).0 + OUTSIDE_GAP - 8
    }
}

/// Right margin of the plot area inside its cell (room for the last x tick label).
const RIGHT_PAD: i32 = 28;

/// Resolve every panel's frame. Assumes the font is registered.
///
/// Panels are first laid out without outside legends; an automatic legend that finds no
/// corner free of data then gets room right of the plot area, and every panel stacked in
/// the same column gets the same right edge, so that shared x axes stay aligned.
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
    let mut out = base_frames(fig)?;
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
    for (f, left) in out.iter_mut().zip(lefts) {
        f.left = left;
    }
    let base = out.clone();
    let mut reserve: Vec<i32> = fig
        .panels
        .iter()
        .map(|(p, _)| {
            if p.legend == Legend::Outside {
                outside_width(p)
            } else {
                0
            }
        })
        .collect();
    // At most: explicit outside legends, then automatic ones that found no free corner.
    for _ in 0..3 {
        share_column(&base, &mut reserve);
        for (k, f) in out.iter_mut().enumerate() {
            *f = finish(fig, k, &base[k], reserve[k])?;
        }
        let mut more = false;
        for (k, f) in out.iter().enumerate() {
            let p = &fig.panels[k].0;
            let outside = f.legend.is_some_and(|b| b.position == Legend::Outside);
            if outside && reserve[k] < outside_width(p) {
                reserve[k] = outside_width(p);
                more = true;
            }
        }
        if !more {
            break;
        }
    }
    Ok(out)
}

/// Every panel in a column of stacked cells (same left and right edge) keeps the largest
/// reserve of the column.
fn share_column(base: &[Frame], reserve: &mut [i32]) {
    let shared: Vec<i32> = base
        .iter()
        .map(|f| {
            base.iter()
                .zip(reserve.iter())
                .filter(|(g, _)| g.cell.0 == f.cell.0 && g.cell.2 == f.cell.2)
                .map(|(_, r)| *r)
                .max()
                .unwrap_or(0)
        })
        .collect();
    reserve.copy_from_slice(&shared);
}

/// Plot area, ranges (before equal aspect) and left margin of every panel.
fn base_frames(fig: &Figure) -> Result<Vec<Frame>> {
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
        out.push(Frame {
            left,
            top,
            right: cx1 - RIGHT_PAD,
            bottom,
            cell,
            x_scale: p.x.scale,
            y_scale: p.y.scale,
            x_range: xr,
            y_range: yr,
            x_ticks: Vec::new(),
            y_ticks: Vec::new(),
            legend: None,
        });
    }
    Ok(out)
}

/// Panel `k`'s final frame from its base with `reserve` px kept right of the plot area:
/// equal aspect, ticks, legend.
fn finish(fig: &Figure, k: usize, base: &Frame, reserve: i32) -> Result<Frame> {
    let p = &fig.panels[k].0;
    let mut f = base.clone();
    f.right = base.cell.2 - RIGHT_PAD - reserve;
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
    // 1.0000002e9 need more than the default), but never below three labels.
    let mut spacing = 95.0;
    f.x_ticks = ticks_for(&p.x, f.x_range, wpx, spacing);
    for _ in 0..8 {
        if x_labels_fit(&f) {
            break;
        }
        spacing *= 1.4;
        let t = ticks_for(&p.x, f.x_range, wpx, spacing);
        if labelled(&t) < MIN_LABELS {
            break;
        }
        f.x_ticks = t;
    }
    if !x_labels_fit(&f) && p.x.scale == Scale::Linear && p.x.step.is_none() && !p.x.degrees {
        // Labels too long for three ticks on this width (9-digit times on a narrow panel):
        // two readable labels rather than three overlapping ones (the check reports it).
        let t = linear_ticks_min(f.x_range, wpx, spacing, 2);
        let before = std::mem::replace(&mut f.x_ticks, t);
        if !x_labels_fit(&f) {
            f.x_ticks = before;
        }
    }
    f.y_ticks = ticks_for(&p.y, f.y_range, hpx, 50.0);
    let drawn = if p.legend == Legend::Auto {
        shapes::drawn(p, &f)
    } else {
        shapes::Drawn::default()
    };
    // Outside only if the plot area keeps at least half its width.
    let outside_ok = reserve > 0 || 2 * outside_width(p) <= base.right - base.left;
    f.legend = legend::place(p, &f, &drawn, outside_ok);
    Ok(f)
}
