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
//!
//! **Limits** (docs/limits.md). The grid is materialised, so its size is bounded: at most
//! [`MAX_GRID_POINTS`] points ([`grid_points`] counts them in closed form, without
//! allocating), a frequency range within [`MIN_F_HZ`] .. [`MAX_F_HZ`], and a round trip of at
//! most [`MAX_TAU_S`]. [`check_grid`] states what is wrong; [`frequency_grid`] itself stays
//! bounded even if it was not called (it stops making nulls dense at the cap). Loops with
//! very many nulls (LISA arms) are analysed by the null-aware scan, which stores no grid.

use crate::{Error, Result};
use serde::Serialize;

/// The most points an analysis grid may have (8 MB of frequencies; every analysis pass
/// evaluates the loop at each of them).
pub const MAX_GRID_POINTS: u64 = 1_000_000;
/// The lowest analysis frequency accepted (Hz): about one cycle in 30 years.
pub const MIN_F_HZ: f64 = 1e-9;
/// The highest analysis frequency accepted (Hz): far above any phasemeter's rate.
pub const MAX_F_HZ: f64 = 1e9;
/// The longest round-trip light time accepted (s): 1000 s is a 1.5e11 m arm, beyond any
/// planned mission (LISA: 16.7 s one way).
pub const MAX_TAU_S: f64 = 1000.0;
/// The most arm nulls listed by [`super::arm_nulls`] (the grid densifies each one).
pub const MAX_NULLS: u64 = MAX_GRID_POINTS;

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

impl GridSettings {
    /// Checks the settings against the stated limits: `0 < MIN_F_HZ <= f_min < f_max <=
    /// MAX_F_HZ`, at least one point per decade, `0 < null_min_rel < 0.5`. The error names the
    /// setting (as the CLI option) and the value.
    pub fn validate(&self) -> Result<()> {
        let range = |key: &str, v: f64| -> Result<()> {
            if v.is_finite() && (MIN_F_HZ..=MAX_F_HZ).contains(&v) {
                Ok(())
            } else {
                Err(Error::input(
                    key,
                    format!(
                        "{} Hz: expected a frequency within {MIN_F_HZ:e} .. {MAX_F_HZ:e} Hz",
                        show(v)
                    ),
                ))
            }
        };
        range("--f-min", self.f_min)?;
        range("--f-max", self.f_max)?;
        if self.f_max <= self.f_min {
            return Err(Error::input(
                "--f-max",
                format!(
                    "{} Hz is not above --f-min {} Hz: expected f_min < f_max",
                    self.f_max, self.f_min
                ),
            ));
        }
        if self.points_per_decade == 0 || self.null_points_per_decade == 0 {
            return Err(Error::input(
                "grid",
                "points per decade must be at least 1 (base grid and null offsets)",
            ));
        }
        if !(self.null_min_rel > 0.0 && self.null_min_rel < 0.5) {
            return Err(Error::input(
                "grid",
                format!(
                    "smallest relative offset from a null {}: expected 0 < offset < 0.5",
                    self.null_min_rel
                ),
            ));
        }
        Ok(())
    }
}

/// `v` as an error message shows it: plain in 1e-4 .. 1e9, else in e-notation (1e300 is
/// never spelled out in 301 digits).
pub(crate) fn show(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e9).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// The number of points of `logspace(a, b, per_decade)`, saturating, without allocating.
fn logspace_len(a: f64, b: f64, per_decade: usize) -> u64 {
    let n = ((b / a).log10() * per_decade.max(1) as f64).ceil();
    if n.is_nan() || n < 1.0 {
        2
    } else if n >= u64::MAX as f64 {
        u64::MAX
    } else {
        n as u64 + 1
    }
}

/// An upper bound on the number of points [`frequency_grid`] makes for settings `s` and an arm
/// with round trip `tau` (s; `None` for a rational arm), in closed form (nothing allocated).
pub fn grid_points(s: &GridSettings, tau: Option<f64>) -> u64 {
    let base = logspace_len(s.f_min, s.f_max, s.points_per_decade);
    let nulls = match tau {
        Some(t) if t > 0.0 => (s.f_max * t).floor().clamp(0.0, u64::MAX as f64) as u64,
        _ => 0,
    };
    // Null n gets 2 * logspace_len(rmin, 0.5 / n) points; n = 1 has the most.
    let per_null = if 0.5 > s.null_min_rel {
        2 * logspace_len(s.null_min_rel, 0.5, s.null_points_per_decade)
    } else {
        0
    };
    base.saturating_add(nulls.saturating_mul(per_null))
}

/// Checks `s` ([`GridSettings::validate`]), the round trip `tau` (`0 < tau <= MAX_TAU_S`) and
/// the grid's size (`<= MAX_GRID_POINTS`) before a grid is made.
pub fn check_grid(s: &GridSettings, tau: Option<f64>) -> Result<()> {
    s.validate()?;
    if let Some(t) = tau {
        if !(t.is_finite() && t > 0.0 && t <= MAX_TAU_S) {
            return Err(Error::input(
                "tau_s",
                format!(
                    "{} s: expected a round-trip light time 0 < tau <= {MAX_TAU_S} s",
                    show(t)
                ),
            ));
        }
    }
    let n = grid_points(s, tau);
    if n > MAX_GRID_POINTS {
        let nulls = tau.map_or(0.0, |t| (s.f_max * t).floor());
        return Err(Error::input(
            "grid",
            format!(
                "{} .. {} Hz with {} points per decade{} needs about {n} points, more than the \
                 {MAX_GRID_POINTS} allowed: narrow the range (--f-min/--f-max) or use fewer \
                 points per decade",
                s.f_min,
                s.f_max,
                s.points_per_decade,
                if nulls > 0.0 {
                    format!(" and {nulls} arm nulls (tau = {} s)", tau.unwrap_or(0.0))
                } else {
                    String::new()
                }
            ),
        ));
    }
    Ok(())
}

/// Log-spaced points from `a` to `b` inclusive with `per_decade` points per decade
/// (at least two points; at most [`MAX_GRID_POINTS`] + 1, a bound, not a use).
pub fn logspace(a: f64, b: f64, per_decade: usize) -> Vec<f64> {
    let decades = (b / a).log10();
    let n = ((decades * per_decade as f64)
        .ceil()
        .min(MAX_GRID_POINTS as f64) as usize)
        .max(1);
    let (la, lb) = (a.ln(), b.ln());
    (0..=n)
        .map(|i| (la + (lb - la) * i as f64 / n as f64).exp())
        .collect()
}

/// The grid for a loop whose arm has nulls at `nulls` (Hz; empty for a rational arm):
/// sorted, strictly increasing, within `[f_min, f_max]`. Call [`check_grid`] first: beyond
/// [`MAX_GRID_POINTS`] the remaining nulls are not made dense (the grid stays bounded).
pub fn frequency_grid(s: &GridSettings, nulls: &[f64]) -> Vec<f64> {
    let mut f = logspace(s.f_min, s.f_max, s.points_per_decade.max(1));
    for (i, &fnull) in nulls.iter().enumerate() {
        if f.len() as u64 >= MAX_GRID_POINTS {
            break;
        }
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
