//! The automated figure check: does a legend cover data, does every axis carry at least
//! three labelled ticks. It works on the figure's resolved geometry (plot areas, ticks,
//! legend boxes, and what each panel draws in pixels), so a test can run it over every
//! figure without looking at images.

use super::frame::Frame;
use super::legend::covered;
use super::shapes::Drawn;
use super::ticks::MIN_LABELS;

/// The geometry of one rendered panel: its frame (plot area, ticks, legend box) and what it
/// draws, in pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct PanelGeometry {
    pub frame: Frame,
    pub drawn: Drawn,
}

/// A defect found by [`check`].
#[derive(Clone, Debug, PartialEq)]
pub enum Problem {
    /// The legend box of panel `panel` (0-based) covers `covered_px` px of drawn strokes
    /// (or dot diameters).
    LegendCoversData { panel: usize, covered_px: f64 },
    /// An axis (`'x'` or `'y'`) of panel `panel` has only `labels` labelled ticks inside
    /// its range.
    TooFewTicks {
        panel: usize,
        axis: char,
        labels: usize,
    },
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Problem::LegendCoversData { panel, covered_px } => write!(
                f,
                "panel {}: the legend covers {covered_px:.0} px of drawn data",
                panel + 1
            ),
            Problem::TooFewTicks {
                panel,
                axis,
                labels,
            } => write!(
                f,
                "panel {}: the {axis} axis has {labels} labelled ticks, expected at least {MIN_LABELS}",
                panel + 1
            ),
        }
    }
}

/// Labelled ticks whose pixel lies on the plot area's edge (within half a pixel).
fn visible_labels(f: &Frame, y: bool) -> usize {
    let (ticks, lo, hi) = if y {
        (&f.y_ticks, f.top as f64, f.bottom as f64)
    } else {
        (&f.x_ticks, f.left as f64, f.right as f64)
    };
    ticks
        .iter()
        .filter(|t| t.label.is_some())
        .filter_map(|t| if y { f.y_px(t.value) } else { f.x_px(t.value) })
        .filter(|&p| p >= lo - 0.5 && p <= hi + 0.5)
        .count()
}

/// Every problem of the panels `g`: a legend box over any drawn stroke, dot or marker
/// (strokes counted with their half width, no clearance), and any axis with fewer than
/// three labelled ticks in view.
pub fn check(g: &[PanelGeometry]) -> Vec<Problem> {
    let mut out = Vec::new();
    for (k, pg) in g.iter().enumerate() {
        if let Some(b) = &pg.frame.legend {
            let c = covered(b, &pg.drawn, 0.0);
            if c > 0.0 {
                out.push(Problem::LegendCoversData {
                    panel: k,
                    covered_px: c,
                });
            }
        }
        for (axis, y) in [('x', false), ('y', true)] {
            let labels = visible_labels(&pg.frame, y);
            if labels < MIN_LABELS {
                out.push(Problem::TooFewTicks {
                    panel: k,
                    axis,
                    labels,
                });
            }
        }
    }
    out
}
