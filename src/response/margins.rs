//! Figures of merit of a loop (docs/model.md section 3), python-control's `stability_margins`
//! extended to loops with many crossings.
//!
//! Every crossing is bracketed on the [`grid`](super::grid) and refined with Brent's method in
//! `ln f` to 1e-12 relative (the brief asks for 1e-6); every extremum is refined with Brent's
//! minimiser on the two grid intervals around the grid's extreme point.

use super::grid::{frequency_grid, GridSettings};
use super::roots::{brent_min, brent_root};
use super::{db, Loop};
use num_complex::Complex64;
use serde::Serialize;
use std::f64::consts::PI;

/// Settings of [`stability_margins`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MarginSettings {
    /// The analysis grid.
    pub grid: GridSettings,
    /// Measurement band for the open-loop peak (Hz, low and high).
    pub band: (f64, f64),
    /// Frequencies (Hz) at which to report the controller's log-slope `d ln|G| / d ln f`.
    pub slope_at: Vec<f64>,
}

impl Default for MarginSettings {
    fn default() -> Self {
        MarginSettings {
            grid: GridSettings::default(),
            band: (0.01, 100.0),
            slope_at: vec![200.0, 500.0, 1000.0],
        }
    }
}

/// A unity-gain crossing `|L| = 1`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Crossing {
    /// Frequency (Hz), refined.
    pub f: f64,
    /// `arg L` at the crossing (deg, in (-180, 180]).
    pub arg_l_deg: f64,
    /// Phase margin `180 - |arg L|` (deg).
    pub phase_margin_deg: f64,
    /// Delay margin (s): the smallest extra delay that brings this crossing onto -1,
    /// `(arg L + 180 deg) / omega` (equal to `PM / omega` when `arg L < 0`; when `arg L > 0`
    /// a delay first rotates the crossing away from -1, and `PM / omega` is an *advance* margin).
    pub delay_margin_s: f64,
    /// Whether `|L|` rises through 1 with increasing frequency.
    pub rising: bool,
    /// The null (Hz) this crossing pairs up around, if it is one of a pair (falling, rising)
    /// that encloses a null of the arm with `|L| < 1` only there.
    pub around_null: Option<f64>,
}

/// A phase crossing `arg L = 180 deg`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PhaseCrossing {
    /// Frequency (Hz), refined.
    pub f: f64,
    /// `|L|` there.
    pub gain: f64,
    /// Gain margin `1 / |L|` (a factor; < 1 means a gain *reduction* reaches -1).
    pub gain_margin: f64,
    /// Gain margin in dB.
    pub gain_margin_db: f64,
}

/// An extremum of some response.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Extremum {
    /// Frequency (Hz), refined.
    pub f: f64,
    /// Magnitude (dimensionless).
    pub value: f64,
    /// Magnitude in dB.
    pub db: f64,
}

/// The controller's log-slope `d ln|G| / d ln f` at a frequency.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Slope {
    /// Frequency (Hz).
    pub f: f64,
    /// Log-slope (e.g. -0.5 for `f^-0.5`).
    pub slope: f64,
}

/// All frequency-domain figures of merit of a loop.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Margins {
    /// Every unity-gain crossing, by increasing frequency.
    pub crossings: Vec<Crossing>,
    /// The first crossing.
    pub lower_ugf: Option<Crossing>,
    /// The last crossing.
    pub upper_ugf: Option<Crossing>,
    /// The crossing with the smallest phase margin.
    pub min_phase_margin: Option<Crossing>,
    /// The crossing with the smallest delay margin.
    pub min_delay_margin: Option<Crossing>,
    /// Every phase crossing `arg L = 180 deg` on the grid.
    pub phase_crossings: Vec<PhaseCrossing>,
    /// The phase crossing with the gain margin closest to 1 (0 dB) from either side.
    pub gain_margin: Option<PhaseCrossing>,
    /// Modulus margin `min |1 + L|`.
    pub modulus_margin: Extremum,
    /// Largest noise enhancement `max |1/(1+L)|` (the reciprocal of the modulus margin).
    pub peak_noise_enhancement: Extremum,
    /// Closed-loop minimum `min |1/(1+L)|` (the deepest suppression).
    pub closed_loop_min: Extremum,
    /// Open-loop peak `max |L|` in the measurement band.
    pub open_loop_peak: Extremum,
    /// The measurement band used for `open_loop_peak` (Hz).
    pub band: (f64, f64),
    /// Arm nulls below the upper UGF.
    pub nulls_bridged: usize,
    /// The controller's log-slope at the requested frequencies.
    pub controller_slopes: Vec<Slope>,
    /// The grid settings used.
    pub grid: GridSettings,
    /// Number of grid points.
    pub grid_points: usize,
}

fn wrap_deg(a: f64) -> f64 {
    a.to_degrees()
}

/// Computes every figure of merit of `lp` (python-control's `stability_margins`, extended).
///
/// ```
/// use armlock::lti::Lti;
/// use armlock::response::{stability_margins, Arm, Loop, margins::MarginSettings};
/// use num_complex::Complex64;
/// let wc = 2.0 * std::f64::consts::PI * 1.0; // L = wc / s crosses at 1 Hz with PM 90 deg
/// let g = Lti::Zpk { k: wc, zeros: vec![], poles: vec![Complex64::new(0.0, 0.0)] };
/// let m = stability_margins(&Loop::new(g, Arm::Unity), &MarginSettings::default());
/// let c = m.lower_ugf.unwrap();
/// assert!((c.f - 1.0).abs() < 1e-9 && (c.phase_margin_deg - 90.0).abs() < 1e-9);
/// ```
pub fn stability_margins(lp: &Loop, settings: &MarginSettings) -> Margins {
    let nulls = lp.nulls(settings.grid.f_max);
    let grid = frequency_grid(&settings.grid, &nulls);
    margins_on_grid(lp, settings, &grid, &nulls)
}

/// [`stability_margins`] on a given grid (sorted, positive) with the arm's nulls.
pub fn margins_on_grid(
    lp: &Loop,
    settings: &MarginSettings,
    grid: &[f64],
    nulls: &[f64],
) -> Margins {
    margins_on_values(lp, settings, grid, nulls, &grid_values(lp, grid))
}

/// `L` at every point of `grid` ([`Loop::open_loop`]): what [`margins_on_values`] and
/// [`super::nyquist::nyquist_on_values`] start from, so that a caller running both on one
/// grid evaluates the loop there once.
pub fn grid_values(lp: &Loop, grid: &[f64]) -> Vec<Complex64> {
    grid.iter().map(|&f| lp.open_loop(f)).collect()
}

/// [`margins_on_grid`] with `ls[i] = L(grid[i])` already evaluated ([`grid_values`]).
///
/// # Panics
/// If `ls` and `grid` differ in length (a caller's bug, not input).
pub fn margins_on_values(
    lp: &Loop,
    settings: &MarginSettings,
    grid: &[f64],
    nulls: &[f64],
    ls: &[Complex64],
) -> Margins {
    assert_eq!(ls.len(), grid.len(), "one value of L per grid point");
    let ln_abs_l = |u: f64| lp.open_loop(u.exp()).norm().ln();
    let tol_u = 1e-12;

    // Unity-gain crossings.
    let mut crossings = Vec::new();
    for i in 0..grid.len().saturating_sub(1) {
        let (a, b) = (ls[i].norm() - 1.0, ls[i + 1].norm() - 1.0);
        if (a < 0.0) != (b < 0.0) {
            let u = brent_root(ln_abs_l, grid[i].ln(), grid[i + 1].ln(), tol_u);
            let f = u.exp();
            let l = lp.open_loop(f);
            let arg = l.arg();
            let w = 2.0 * PI * f;
            crossings.push(Crossing {
                f,
                arg_l_deg: wrap_deg(arg),
                phase_margin_deg: 180.0 - wrap_deg(arg).abs(),
                delay_margin_s: (arg + PI) / w,
                rising: b > a,
                around_null: None,
            });
        }
    }
    // Pairs (falling, rising) that enclose a null.
    let mut i = 0;
    while i + 1 < crossings.len() {
        let (c0, c1) = (crossings[i], crossings[i + 1]);
        if !c0.rising && c1.rising {
            if let Some(&n) = nulls.iter().find(|&&n| n > c0.f && n < c1.f) {
                crossings[i].around_null = Some(n);
                crossings[i + 1].around_null = Some(n);
                i += 2;
                continue;
            }
        }
        i += 1;
    }

    // Phase crossings arg L = 180 deg: Im L changes sign, Re L < 0 at the refined root,
    // not at a null (where L passes through 0 and its argument jumps by 180 deg).
    let sin_arg = |u: f64| {
        let l = lp.open_loop(u.exp());
        l.im / l.norm()
    };
    let mut phase_crossings = Vec::new();
    for i in 0..grid.len().saturating_sub(1) {
        let (a, b) = (ls[i], ls[i + 1]);
        if (a.im < 0.0) != (b.im < 0.0) && (a.re < 0.0 || b.re < 0.0) {
            let u = brent_root(sin_arg, grid[i].ln(), grid[i + 1].ln(), tol_u);
            let f = u.exp();
            if nulls.iter().any(|&n| (f - n).abs() <= 1e-7 * n) {
                continue;
            }
            let l = lp.open_loop(f);
            if l.re < 0.0 && l.norm().is_finite() {
                let g = l.norm();
                phase_crossings.push(PhaseCrossing {
                    f,
                    gain: g,
                    gain_margin: 1.0 / g,
                    gain_margin_db: -db(g),
                });
            }
        }
    }

    let one_plus = |u: f64| (1.0 + lp.open_loop(u.exp())).norm();
    let modulus = refine_extremum(
        grid,
        |i| (1.0 + ls[i]).norm(),
        one_plus,
        false,
        0,
        grid.len(),
    );
    let cl_min = refine_extremum(
        grid,
        |i| (1.0 + ls[i]).norm(),
        one_plus,
        true,
        0,
        grid.len(),
    );
    let (lo, hi) = band_indices(grid, settings.band);
    let ol_peak = refine_extremum(
        grid,
        |i| ls[i].norm(),
        |u| lp.open_loop(u.exp()).norm(),
        true,
        lo,
        hi,
    );

    let modulus_margin = Extremum {
        f: modulus.0,
        value: modulus.1,
        db: db(modulus.1),
    };
    let peak_noise_enhancement = Extremum {
        f: modulus.0,
        value: 1.0 / modulus.1,
        db: -db(modulus.1),
    };
    let closed_loop_min = Extremum {
        f: cl_min.0,
        value: 1.0 / cl_min.1,
        db: -db(cl_min.1),
    };
    let open_loop_peak = Extremum {
        f: ol_peak.0,
        value: ol_peak.1,
        db: db(ol_peak.1),
    };

    let lower_ugf = crossings.first().copied();
    let upper_ugf = crossings.last().copied();
    let min_phase_margin = crossings
        .iter()
        .copied()
        .min_by(|a, b| a.phase_margin_deg.total_cmp(&b.phase_margin_deg));
    let min_delay_margin = crossings
        .iter()
        .copied()
        .min_by(|a, b| a.delay_margin_s.total_cmp(&b.delay_margin_s));
    let gain_margin = phase_crossings
        .iter()
        .copied()
        .min_by(|a, b| a.gain_margin_db.abs().total_cmp(&b.gain_margin_db.abs()));
    let nulls_bridged = upper_ugf.map_or(0, |u| nulls.iter().filter(|&&n| n < u.f).count());
    let controller_slopes = settings
        .slope_at
        .iter()
        .map(|&f| Slope {
            f,
            slope: log_slope(|f| lp.controller.eval_hz(f).norm(), f),
        })
        .collect();

    Margins {
        crossings,
        lower_ugf,
        upper_ugf,
        min_phase_margin,
        min_delay_margin,
        phase_crossings,
        gain_margin,
        modulus_margin,
        peak_noise_enhancement,
        closed_loop_min,
        open_loop_peak,
        band: settings.band,
        nulls_bridged,
        controller_slopes,
        grid: settings.grid,
        grid_points: grid.len(),
    }
}

/// `d ln|h| / d ln f` at `f` by a central difference (step 1e-4 in `ln f`).
pub fn log_slope(h: impl Fn(f64) -> f64, f: f64) -> f64 {
    let e: f64 = 1e-4;
    ((h(f * e.exp())).ln() - (h(f * (-e).exp())).ln()) / (2.0 * e)
}

fn band_indices(grid: &[f64], band: (f64, f64)) -> (usize, usize) {
    let lo = grid.partition_point(|&f| f < band.0);
    let hi = grid.partition_point(|&f| f <= band.1);
    if hi <= lo {
        (0, grid.len())
    } else {
        (lo, hi)
    }
}

/// Grid extremum of `at(i)` over `lo..hi`, refined with Brent's minimiser of `h(ln f)` over
/// the neighbouring grid intervals (clamped to the range). Returns `(f, value)`.
fn refine_extremum(
    grid: &[f64],
    at: impl Fn(usize) -> f64,
    h: impl Fn(f64) -> f64,
    maximum: bool,
    lo: usize,
    hi: usize,
) -> (f64, f64) {
    let sign = if maximum { -1.0 } else { 1.0 };
    let mut best = lo;
    for i in lo..hi {
        if sign * at(i) < sign * at(best) {
            best = i;
        }
    }
    let a = grid[best.saturating_sub(1).max(lo)].ln();
    let b = grid[(best + 1).min(hi - 1)].ln();
    let grid_value = at(best);
    if b <= a {
        return (grid[best], grid_value);
    }
    let (u, v) = brent_min(|u| sign * h(u), a, b, 1e-13);
    let v = sign * v;
    if sign * v <= sign * grid_value {
        (u.exp(), v)
    } else {
        (grid[best], grid_value)
    }
}
