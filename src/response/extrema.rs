//! The one way a figure of merit's maximum or minimum over frequency is found: sample, then
//! refine **every** sampled local extremum (never only the largest sample) with Brent's
//! minimiser over its two neighbouring intervals, and keep the best refined value.
//!
//! Where a loop has nulls (an arm's comb of period `1/tau`, or a two-arm loop's `1/tbar`),
//! the samples are placed at least [`Sampling::per_period`] per comb period wherever that is
//! finer than the log spacing, so each comb period holds its own bracketed extremum: a narrow
//! peak between two samples is refined, not missed.
//!
//! **Tolerance.** Each refined extremum's location is found to [`F_TOL`] relative in `ln f`
//! (Brent's minimiser on `ln f`); the value at a smooth extremum is then exact to about
//! `F_TOL^2` relative. A sampled local extremum whose neighbours bracket a second, unsampled
//! extremum of the same comb period is the only thing this can miss; with
//! [`Sampling::per_period`] = 32 samples per period a loop would need structure finer than
//! 1/32 of its comb period (none of armlock's loops has: their rational parts vary on the
//! scale of their poles and zeros, their delays on the scale of the period).

use super::roots::brent_min;

/// Relative tolerance in `ln f` of a refined extremum's location.
pub const F_TOL: f64 = 1e-12;

/// How a band is sampled before its extrema are refined.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sampling {
    /// Log samples per decade (the floor everywhere).
    pub per_decade: f64,
    /// The loop's comb period (Hz), if it has nulls (`1/tau`); `None` for a rational loop.
    pub period_hz: Option<f64>,
    /// Samples per comb period where that is finer than `per_decade`.
    pub per_period: f64,
    /// The most samples one band may take (a stated cost bound; see [`sample_band`]).
    pub max_samples: usize,
}

impl Default for Sampling {
    fn default() -> Self {
        Sampling {
            per_decade: 200.0,
            period_hz: None,
            per_period: 32.0,
            max_samples: 4_000_000,
        }
    }
}

impl Sampling {
    /// The default sampling of a loop whose comb period is `period_hz` (if any).
    pub fn with_period(period_hz: Option<f64>) -> Self {
        Sampling {
            period_hz: period_hz.filter(|p| p.is_finite() && *p > 0.0),
            ..Sampling::default()
        }
    }
}

/// A refined extremum of a function over a band.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Refined {
    /// Where (Hz).
    pub f: f64,
    /// The function's value there.
    pub value: f64,
    /// Samples taken before refinement.
    pub samples: usize,
    /// Sampled local extrema refined.
    pub refined: usize,
}

/// The sample frequencies of `band` under `s`: log steps of `per_decade`, capped in linear
/// frequency at `period / per_period`, both band edges included. Errors (with the count it
/// would take) if more than `s.max_samples` would be needed.
pub fn sample_band(band: [f64; 2], s: &Sampling) -> Result<Vec<f64>, usize> {
    let [lo, hi] = band;
    if !(lo > 0.0 && hi >= lo && hi.is_finite()) {
        return Ok(vec![]);
    }
    let r = 10f64.powf(1.0 / s.per_decade.max(1.0));
    let df = s
        .period_hz
        .map_or(f64::INFINITY, |p| p / s.per_period.max(2.0));
    // Count first: the cost bound is checked before anything is allocated.
    let needed = estimate(lo, hi, r, df);
    if needed > s.max_samples as f64 {
        return Err(needed as usize);
    }
    let mut v = Vec::with_capacity(needed as usize + 2);
    let mut f = lo;
    v.push(lo);
    while f < hi {
        let next = (f * r).min(f + df);
        f = if next >= hi * (1.0 - 1e-15) { hi } else { next };
        v.push(f);
    }
    Ok(v)
}

/// Samples from `lo` to `hi` with log ratio `r` capped at linear step `df`.
fn estimate(lo: f64, hi: f64, r: f64, df: f64) -> f64 {
    // Log steps until the log step exceeds df (at f = df / (r - 1)), linear above.
    let f_switch = (df / (r - 1.0)).clamp(lo, hi);
    let log_part = (f_switch / lo).ln() / r.ln();
    let lin_part = if df.is_finite() {
        (hi - f_switch) / df
    } else {
        0.0
    };
    log_part.ceil() + lin_part.ceil() + 2.0
}

/// The minimum (or, with `maximize`, the maximum) of `h` over the sample points `fs`
/// (increasing), refining every sampled local extremum (band edges included) with Brent's
/// minimiser in `ln f` over its two neighbouring intervals. `ys[i] = h(fs[i])` if already
/// known. NaN samples are never extrema; an all-NaN band gives a NaN value.
pub fn refine_samples(
    fs: &[f64],
    ys: &[f64],
    mut h: impl FnMut(f64) -> f64,
    maximize: bool,
) -> Refined {
    let n = fs.len();
    let sign = if maximize { -1.0 } else { 1.0 };
    let key = |y: f64| if y.is_nan() { f64::INFINITY } else { sign * y };
    let mut best = Refined {
        f: fs.first().copied().unwrap_or(f64::NAN),
        value: f64::NAN,
        samples: n,
        refined: 0,
    };
    let mut best_key = f64::INFINITY;
    for i in 0..n {
        let k = key(ys[i]);
        if k < best_key {
            (best_key, best.f, best.value) = (k, fs[i], ys[i]);
        }
        let left = if i == 0 {
            f64::INFINITY
        } else {
            key(ys[i - 1])
        };
        let right = if i + 1 == n {
            f64::INFINITY
        } else {
            key(ys[i + 1])
        };
        if !(k.is_finite() && k <= left && k <= right) || n < 2 {
            continue;
        }
        let (a, b) = (fs[i.saturating_sub(1)].ln(), fs[(i + 1).min(n - 1)].ln());
        if b <= a {
            continue;
        }
        best.refined += 1;
        let (u, v) = brent_min(|u| key(h(u.exp())), a, b, F_TOL);
        if v < best_key {
            best_key = v;
            best.f = u.exp();
            best.value = sign * v;
        }
    }
    best
}

/// The refined minimum (or maximum) of `h` over `band`, sampled by `s` (see the module
/// documentation). Errors with the sample count if the band would exceed `s.max_samples`.
pub fn refine_band(
    band: [f64; 2],
    s: &Sampling,
    mut h: impl FnMut(f64) -> f64,
    maximize: bool,
) -> Result<Refined, usize> {
    let fs = sample_band(band, s)?;
    let ys: Vec<f64> = fs.iter().map(|&f| h(f)).collect();
    Ok(refine_samples(&fs, &ys, h, maximize))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A comb of narrow peaks of known heights, the tallest between two samples of a coarse
    /// grid: the refined maximum is the true one, to the stated tolerance.
    #[test]
    fn every_comb_period_is_refined() {
        let period = 0.03;
        // Peaks at (k + 0.37) * period with heights 1 + k/100, width 1e-3 of a period, and
        // one taller peak (height 5) at k = 17.
        let h = |f: f64| {
            let x = f / period - 0.37;
            let k = x.round();
            let d = (x - k) * 1e3;
            let top = if k == 17.0 { 5.0 } else { 1.0 + k / 100.0 };
            top / (1.0 + d * d)
        };
        let s = Sampling::with_period(Some(period));
        let r = refine_band([1e-3, 1.0], &s, h, true).unwrap();
        assert!((r.value - 5.0).abs() < 1e-9, "{r:?}");
        assert!((r.f - (17.37 * period)).abs() < 1e-9, "{r:?}");
    }

    #[test]
    fn cost_is_bounded_before_sampling() {
        let s = Sampling {
            max_samples: 1000,
            ..Sampling::with_period(Some(1e-3))
        };
        let n = sample_band([1.0, 10.0], &s).unwrap_err();
        assert!(n > 1000);
        let s = Sampling::with_period(Some(1.0));
        let fs = sample_band([1e-3, 10.0], &s).unwrap();
        let est = estimate(1e-3, 10.0, 10f64.powf(1.0 / 200.0), 1.0 / 32.0);
        assert!((fs.len() as f64) <= est && fs.len() as f64 >= est - 4.0);
        assert_eq!(*fs.last().unwrap(), 10.0);
        assert!(fs.windows(2).all(|w| w[1] > w[0]));
    }
}
