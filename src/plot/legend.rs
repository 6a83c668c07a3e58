//! The legend: its entries and size, where it goes (the corner covering no data, else
//! outside the plot area), how much drawn data a box covers, and drawing it.

use plotters::prelude::DrawingBackend;
use plotters::style::text_anchor::{HPos, VPos};
use plotters::style::{RGBAColor, ShapeStyle};

use super::frame::{Frame, LegendBox};
use super::geom::{clip_segment, Rect};
use super::pen::{shape, text_style, DResult, Pen, BAND_ALPHA};
use super::shapes::Drawn;
use super::text::{text_size, LEGEND_PX};
use super::{Color, Item, Legend, Marker, Panel, Style};

/// What a legend entry shows.
pub(crate) enum Swatch {
    Line(Style),
    LineBand(Style),
    Band,
    Points,
    Marker(Marker, u32),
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

/// Legend row height and swatch width (px).
const ROW: i32 = LEGEND_PX as i32 + 7;
const SWATCH: i32 = 34;
/// Gap between an inside legend and the frame.
const INSET: i32 = 8;
/// Gap between the plot area and an outside legend.
pub(crate) const OUTSIDE_GAP: i32 = 12;

/// Width and height of the legend box for `labels`.
pub(crate) fn legend_box(labels: &[&str]) -> (i32, i32) {
    let text_w = labels
        .iter()
        .map(|l| text_size(l, LEGEND_PX, false).0)
        .max()
        .unwrap_or(0);
    (
        10 + SWATCH + 8 + text_w + 10,
        8 + ROW * labels.len() as i32 + 2,
    )
}

/// The box of a `w x h` legend at `pos` on frame `f` (`Auto` is not a position: top right).
pub(crate) fn box_at(f: &Frame, pos: Legend, (w, h): (i32, i32)) -> LegendBox {
    let (x0, y0) = match pos {
        Legend::TopLeft => (f.left + INSET, f.top + INSET),
        Legend::BottomLeft => (f.left + INSET, f.bottom - INSET - h),
        Legend::BottomRight => (f.right - INSET - w, f.bottom - INSET - h),
        Legend::Outside => (f.right + OUTSIDE_GAP, f.top),
        _ => (f.right - INSET - w, f.top + INSET),
    };
    LegendBox {
        x0,
        y0,
        x1: x0 + w,
        y1: y0 + h,
        position: if pos == Legend::Auto {
            Legend::TopRight
        } else {
            pos
        },
    }
}

/// How much of the drawn data box `b` covers, widened by `margin` px: the length (px) of
/// every stroke inside it, counting each stroke's half width, plus the diameter of every
/// dot or marker inside. 0 means the box covers nothing.
pub(crate) fn covered(b: &LegendBox, d: &Drawn, margin: f64) -> f64 {
    let mut len = 0.0;
    for (line, half) in &d.lines {
        let r = Rect {
            x0: b.x0 as f64 - margin - half,
            y0: b.y0 as f64 - margin - half,
            x1: b.x1 as f64 + margin + half,
            y1: b.y1 as f64 + margin + half,
        };
        for w in line.windows(2) {
            if let Some((a, c)) = clip_segment(w[0], w[1], &r) {
                // A zero-length piece (a point, or a segment touching a corner) still counts.
                len += ((c.0 - a.0).hypot(c.1 - a.1)).max(1e-3);
            }
        }
    }
    for &((x, y), rad) in &d.dots {
        let m = margin + rad;
        if x >= b.x0 as f64 - m
            && x <= b.x1 as f64 + m
            && y >= b.y0 as f64 - m
            && y <= b.y1 as f64 + m
        {
            len += 2.0 * rad.max(0.5);
        }
    }
    len
}

/// Extra clearance (px) an automatic legend keeps from the data.
const CLEARANCE: f64 = 3.0;

/// Where the legend of `p` goes on frame `f` (plot area and ticks final; `d` what the panel
/// draws), `None` without entries or when hidden. An `Auto` legend that finds no corner
/// free of data goes `Outside` if `outside_ok` (the layout then makes room right of the
/// plot area), else to the corner covering the least.
pub(crate) fn place(p: &Panel, f: &Frame, d: &Drawn, outside_ok: bool) -> Option<LegendBox> {
    let labels = legend_labels(p);
    if labels.is_empty() || p.legend == Legend::Hidden {
        return None;
    }
    let size = legend_box(&labels);
    if p.legend != Legend::Auto {
        return Some(box_at(f, p.legend, size));
    }
    let fits = size.0 + 2 * INSET <= f.right - f.left && size.1 + 2 * INSET <= f.bottom - f.top;
    let mut best: Option<(f64, LegendBox)> = None;
    if fits {
        for pos in [
            Legend::TopRight,
            Legend::TopLeft,
            Legend::BottomRight,
            Legend::BottomLeft,
        ] {
            let b = box_at(f, pos, size);
            let c = covered(&b, d, CLEARANCE);
            if c == 0.0 {
                return Some(b);
            }
            if best.is_none_or(|(bc, _)| c < bc) {
                best = Some((c, b));
            }
        }
    }
    if outside_ok || best.is_none() {
        return Some(box_at(f, Legend::Outside, size));
    }
    best.map(|(_, b)| b)
}

/// Draw the legend `entries` (in item order) in box `b`.
pub(crate) fn draw_legend<DB: DrawingBackend>(
    pen: &Pen<DB>,
    b: &LegendBox,
    entries: &[(String, Color, Swatch)],
) -> DResult {
    let (x0, y0) = (b.x0, b.y0);
    let bg = ShapeStyle {
        color: RGBAColor(255, 255, 255, 0.88),
        filled: true,
        stroke_width: 0,
    };
    pen.rect((x0, y0), (b.x1, b.y1), bg)?;
    pen.rect((x0, y0), (b.x1, b.y1), shape(Color::rgb(175, 175, 175), 1))?;
    let (row_h, sample_w) = (ROW, SWATCH);
    let ts = text_style(LEGEND_PX, false, Color::BLACK, HPos::Left, VPos::Center);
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
