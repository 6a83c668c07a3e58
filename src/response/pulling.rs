//! The Doppler pulling estimate (paper eq. 3, docs/model.md section 3): how far the locked laser is
//! pulled by the time-varying round-trip Doppler left in its error signal once the constant
//! part (held from lock acquisition) is subtracted. The laser responds to an error `e` as
//! `-G/(1+L) e`, so the pulling is the RMS of the Doppler through `G/(1+L)`.

use super::Loop;
use realfft::RealFftPlanner;

/// `sqrt( integral |G/(1+L)|^2 S(f) df )` (Hz) over a one-sided PSD `psd` (Hz^2/Hz) given on the
/// grid `f` (Hz, increasing).
///
/// Each interval is integrated exactly for an integrand that is a power law between its end
/// points (`g = g0 (f/f0)^a`), which is exact on power-law spectra and accurate on log grids
/// where a plain trapezoid overestimates steep spectra; intervals touching `f = 0` or a zero
/// of the integrand fall back to the trapezoid. Points with `f < 0` are ignored.
///
/// ```
/// use armlock::lti::Lti;
/// use armlock::response::{pulling_from_psd, Arm, Loop};
/// // G = 1, T = 1: |G/(1+L)| = 1/2 everywhere; S = 4 Hz^2/Hz over 1 Hz gives 1 Hz.
/// let lp = Loop::new(Lti::gain(1.0), Arm::Unity);
/// let p = pulling_from_psd(&lp, &[1.0, 1.5, 2.0], &[4.0, 4.0, 4.0]);
/// assert!((p - 1.0).abs() < 1e-12);
/// ```
pub fn pulling_from_psd(lp: &Loop, f: &[f64], psd: &[f64]) -> f64 {
    let n = f.len().min(psd.len());
    let g: Vec<f64> = (0..n)
        .map(|i| {
            if f[i] >= 0.0 {
                lp.controller_closed(f[i]).norm_sqr() * psd[i]
            } else {
                0.0
            }
        })
        .collect();
    let mut total = 0.0;
    for i in 0..n.saturating_sub(1) {
        let (f0, f1) = (f[i].max(0.0), f[i + 1].max(0.0));
        if f1 <= f0 {
            continue;
        }
        total += power_law_segment(f0, f1, g[i], g[i + 1]);
    }
    total.sqrt()
}

/// `sqrt( sum_k |G/(1+L)|^2(f_k) S_k df )` (Hz): the plain bin sum over a one-sided PSD `psd`
/// (Hz^2/Hz) on equally spaced bins `f` (Hz) of width `df` (Hz), each bin standing for
/// `[f_k - df/2, f_k + df/2]`.
///
/// This is the estimator to use on a Welch PSD: by Parseval, `sum_k S_k df` over all bins is
/// the series' (window-weighted) mean square, so a line between or below the bins (the
/// orbital line of a day of Doppler sits in the first few) keeps its power, which
/// [`pulling_from_psd`]'s power-law interpolation from the first bin up loses (11-14 % low on
/// the shipped day). Bins with `f < 0` or a non-finite PSD count as zero.
///
/// ```
/// use armlock::lti::Lti;
/// use armlock::response::{pulling_from_psd_bins, Arm, Loop};
/// // G = 1, T = 1: |G/(1+L)| = 1/2; S = 4 Hz^2/Hz in two bins of 0.5 Hz gives 1 Hz.
/// let lp = Loop::new(Lti::gain(1.0), Arm::Unity);
/// let p = pulling_from_psd_bins(&lp, &[1.0, 1.5], &[4.0, 4.0], 0.5);
/// assert!((p - 1.0).abs() < 1e-12);
/// ```
pub fn pulling_from_psd_bins(lp: &Loop, f: &[f64], psd: &[f64], df: f64) -> f64 {
    if !(df.is_finite() && df > 0.0) {
        return f64::NAN;
    }
    let total: f64 = f
        .iter()
        .zip(psd)
        .filter(|(fk, sk)| **fk >= 0.0 && sk.is_finite())
        .map(|(&fk, &sk)| lp.controller_closed(fk).norm_sqr() * sk)
        .filter(|v| v.is_finite())
        .sum();
    (total * df).sqrt()
}

/// Integral over `[f0, f1]` of the power law through `(f0, g0)` and `(f1, g1)`.
fn power_law_segment(f0: f64, f1: f64, g0: f64, g1: f64) -> f64 {
    if f0 > 0.0 && g0 > 0.0 && g1 > 0.0 {
        let r = f1 / f0;
        let lr = r.ln();
        let a1 = (g1 / g0).ln() / lr + 1.0; // exponent + 1
        let x = a1 * lr;
        // (r^{a+1} - 1)/(a+1) = lr * expm1(x)/x, stable near a = -1.
        let factor = if x.abs() < 1e-8 {
            lr * (1.0 + 0.5 * x)
        } else {
            lr * x.exp_m1() / x
        };
        g0 * f0 * factor
    } else {
        0.5 * (g0 + g1) * (f1 - f0)
    }
}

/// The pulling without spectral settings: the RMS (Hz) of the series `x` (Hz, sample interval
/// `dt` s) filtered through `G/(1+L)`, by Parseval over its real FFT, with the exact
/// response (delay included) at every bin `k / (N dt)`.
///
/// The mean is removed first: the constant part of the Doppler is what is subtracted from the
/// error signal at lock acquisition (docs/model.md section 4), and any constant left over only
/// drives the lock transient, since an AC-coupled controller has `G(0) = 0` (no steady
/// response to a constant); eq. 3 estimates the pulling by the *fluctuating* Doppler. The
/// DC bin is therefore excluded for every design. The FFT treats the series as periodic: a series
/// whose ends differ much leaks a step into every bin, so detrend or window it beforehand if
/// that matters.
pub fn pulling_from_series(lp: &Loop, dt: f64, x: &[f64]) -> f64 {
    match SeriesPower::of(dt, x) {
        Some(p) => p.pulling(&p.closed_power(lp)),
        None => 0.0,
    }
}

/// The parts of [`pulling_from_series`] that do not depend on both the loop and the series,
/// so that one FFT serves several loops and one set of `|G/(1+L)|^2` several series of the
/// same length (`analyze` takes three estimates from two FFTs and two sets; same operations
/// in the same order, so the same bits).
pub(crate) struct SeriesPower {
    /// `|Y_k|^2` of the de-meaned series, bins `0..=N/2`; `None` if the FFT failed.
    power: Option<Vec<f64>>,
    n: usize,
    df: f64,
}

impl SeriesPower {
    /// The series' bin powers, or `None` where [`pulling_from_series`] gives 0 (fewer than
    /// two samples, `dt` not positive).
    pub(crate) fn of(dt: f64, x: &[f64]) -> Option<SeriesPower> {
        let n = x.len();
        if n < 2 || dt.is_nan() || dt <= 0.0 {
            return None;
        }
        let mean = x.iter().sum::<f64>() / n as f64;
        let mut buf: Vec<f64> = x.iter().map(|v| v - mean).collect();
        let mut planner = RealFftPlanner::<f64>::new();
        let fft = planner.plan_fft_forward(n);
        let mut spec = fft.make_output_vec();
        let power = fft
            .process(&mut buf, &mut spec)
            .ok()
            .map(|()| spec.iter().map(|c| c.norm_sqr()).collect());
        Some(SeriesPower {
            power,
            n,
            df: 1.0 / (n as f64 * dt),
        })
    }

    /// `|G/(1+L)|^2` at the bins `k / (N dt)` (0 at DC).
    pub(crate) fn closed_power(&self, lp: &Loop) -> Vec<f64> {
        (0..=self.n / 2)
            .map(|k| {
                if k == 0 {
                    0.0
                } else {
                    lp.controller_closed(k as f64 * self.df).norm_sqr()
                }
            })
            .collect()
    }

    /// The pulling (Hz RMS) for bin gains `h` of [`SeriesPower::closed_power`]; NaN if the
    /// FFT failed.
    pub(crate) fn pulling(&self, h: &[f64]) -> f64 {
        let Some(power) = &self.power else {
            return f64::NAN;
        };
        let n = self.n;
        // Parseval: sum |y_t|^2 = (1/N) sum_k |Y_k|^2 over all N bins; the real FFT holds bins
        // 0..=N/2, the others being conjugates.
        let mut acc = 0.0;
        for (k, (&c2, &h)) in power.iter().zip(h).enumerate() {
            let w = if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
                1.0
            } else {
                2.0
            };
            acc += w * h * c2;
        }
        (acc / (n as f64 * n as f64)).sqrt()
    }
}

/// `x` less the straight line through its first and last samples (`x` itself if shorter
/// than two).
pub(crate) fn detrended(x: &[f64]) -> Vec<f64> {
    let n = x.len();
    if n < 2 {
        return x.to_vec();
    }
    let (a, b) = (x[0], x[n - 1]);
    x.iter()
        .enumerate()
        .map(|(i, v)| v - (a + (b - a) * i as f64 / (n - 1) as f64))
        .collect()
}

/// [`pulling_from_series`] after removing the straight line through the first and last
/// samples (Hz).
///
/// The FFT sees the series as periodic, so a series whose ends differ (a day of orbital
/// Doppler ends several MHz from where it started) carries a step at the wrap-around whose
/// `1/f` leakage is amplified by the large `|G/(1+L)|` near the lower UGF and dominates the
/// estimate (for `grace-fo` and the shipped day: 143 MHz with the step, 28 MHz without).
/// Removing the line joining the ends makes the periodic extension continuous. What is
/// removed is a ramp, to which a controller with a double zero at DC (as `G5^2`) responds in
/// steady state with a constant, which, like the mean, does not count as pulling; for a
/// controller with fewer zeros at DC a ramp pulls without bound and this estimate does not
/// apply.
pub fn pulling_from_series_detrended(lp: &Loop, dt: f64, x: &[f64]) -> f64 {
    if x.len() < 2 {
        return 0.0;
    }
    pulling_from_series(lp, dt, &detrended(x))
}
