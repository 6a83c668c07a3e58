//! The analysis frequency grid: log-spaced, made dense around every arm null.
//!
//! **Rule.** A log-spaced base grid from `f_min` to `f_max` with `points_per_decade`, plus,
//! for every null `f_n = n / tau` below `f_max`, points at `f_n (1 - r)` and `f_n (1 + r)` for
//! relative offsets `r` log-spaced (`null_points_per_decade`) from `null_min_rel` up to
//! `0.5 / n` (half-way to the neighbouring null). Near a null `|T_arm| ~ 2 pi n r`, so the
//! smallest offset (1e-9 by default) takes `|T_arm|` below `1e-8 n`: any controller with
//! `|G| < 1e8` there has `|L| < 1` at the innermost points, so every crossing and extremum
//! that a null creates lies between grid points of one sign and is bracketed, never skipped.
//! The null itself is not a grid point (`L = 0` there).

use serde::Serialize;

/// Settings of the analysis grid (see the module doc for the rule).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GridSettings {
    /// Lowest frequency (Hz).
    pub f_min: f64,
    /// Highest frequency (Hz).
    pub f_max: f64,
    /// Points per decade of the base log grid.
    pub points_per_decade: usize,
    /// Points per decade of relative offset on each side of a null.
    pub null_points_per_decade: usize,
    /// Smallest relative offset from a null.
    pub null_min_rel: f64,
}

impl Default for GridSettings {
    fn default() -> Self {
        GridSettings {
            f_min: 1e-5,
            f_max: 1e5,
            points_per_decade: 200,
            null_points_per_decade: 8,
            null_min_rel: 1e-9,
        }
    }
}

/// Log-spaced points from `a` to `b` inclusive with `per_decade` points per decade
/// (at least two points).
pub fn logspace(a: f64, b: f64, per_decade: usize) -> Vec<f64> {
    let decades = (b / a).log10();
    let n = ((decades * per_decade as f64).ceil() as usize).max(1);
    let (la, lb) = (a.ln(), b.ln());
    (0..=n)
        .map(|i| (la + (lb - la) * i as f64 / n as f64).exp())
        .collect()
}

/// The grid for a loop whose arm has nulls at `nulls` (Hz; empty for a rational arm):
/// sorted, strictly increasing, within `[f_min, f_max]`.
pub fn frequency_grid(s: &GridSettings, nulls: &[f64]) -> Vec<f64> {
    let mut f = logspace(s.f_min, s.f_max, s.points_per_decade.max(1));
    for (i, &fnull) in nulls.iter().enumerate() {
        let n = (i + 1) as f64;
        let r_max = 0.5 / n;
        if r_max <= s.null_min_rel {
            continue;
        }
        for r in logspace(s.null_min_rel, r_max, s.null_points_per_decade.max(1)) {
            for x in [fnull * (1.0 - r), fnull * (1.0 + r)] {
                if x >= s.f_min && x <= s.f_max {
                    f.push(x);
                }
            }
        }
    }
    f.sort_by(f64::total_cmp);
    f.dedup_by(|b, a| (*b - *a).abs() <= 1e-13 * a.abs());
    f
}
