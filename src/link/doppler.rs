//! The paper's Doppler chain (docs/model.md section 5): ranging data to a 10 Hz one-way Doppler.
//!
//! 1. range → range rate by finite difference, each difference assigned to the **midpoint** of
//!    its interval (so no half-sample lag); range-rate data skip this step;
//! 2. range rate → one-way Doppler `-rate / lambda` (an opening range lowers the received
//!    frequency; default lambda = 1064 nm);
//! 3. a not-a-knot cubic spline brings slower data (the shipped day is 10 s) to the chain rate
//!    (10 Hz); data already at 10 Hz pass unchanged, since a spline is exact at its knots;
//! 4. a Bartlett-windowed sinc FIR low-pass (128 taps, -6.02 dB at 0.3 Hz, DC gain 1), applied
//!    only where it has full support: the first and last `taps - 1` samples are trimmed, not
//!    padded. Its group delay `(taps - 1)/2` samples is compensated exactly: the spline grid is
//!    offset by half a sample for an even tap count, so the filtered samples fall on whole
//!    multiples of `1/rate` from the first record. (Data already at the chain rate keep their
//!    own knots instead, so no interpolation happens; `t0_s` then carries the half sample.)
//!
//! The result is a [`DopplerSeries`] whose `t = 0` is [`ChainOutput::t0_s`] seconds after the
//! data's first record. Simulations interpolate it linearly ([`DopplerSeries::one_way_at`]).
//! The round-trip Doppler is twice the one-way.
//!
//! ```
//! let d = armlock::link::doppler::shipped_day_ref().unwrap();
//! assert_eq!(d.dt, 0.1);
//! let round_trip = 2.0 * d.one_way_at(1000.0).unwrap();
//! assert!(round_trip.abs() < 5e6);
//! ```

use super::readers::{self, Kind, RangingData, ReadOptions};
use super::DopplerSeries;
/// The chain's interpolator and low-pass live in [`crate::filter`]; re-exported here so the
/// chain's building blocks are found in one place.
pub use crate::filter::{CubicSpline, Fir};
use crate::{Error, Result};
use realfft::RealFftPlanner;
use serde::Serialize;
use std::path::Path;
use std::sync::OnceLock;

/// The shipped GRACE day (2010-07-27, 10 s range), compiled in.
pub const SHIPPED_DAY_CSV: &str = include_str!("../../data/grace-2010-07-27-range.csv");

/// Name of the embedded day in errors and manifests.
pub const SHIPPED_DAY_NAME: &str = "embedded grace-2010-07-27-range.csv";

/// The most samples the chain makes (span x rate): 20 days at 10 Hz; each sample costs about
/// 40 bytes across the chain's stages.
pub const MAX_CHAIN_SAMPLES: u64 = 20_000_000;
/// The longest FIR the chain accepts (its cost per sample grows with the taps).
pub const MAX_FIR_TAPS: usize = 8193;

/// Settings of the chain (immutable; one config drives any number of runs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainConfig {
    /// Laser wavelength (m).
    pub wavelength_m: f64,
    /// Rate of the interpolated and filtered series (Hz).
    pub rate_hz: f64,
    /// FIR length.
    pub fir_taps: usize,
    /// FIR -6 dB frequency (Hz).
    pub fir_cutoff_hz: f64,
}

impl Default for ChainConfig {
    /// The paper's chain: 1064 nm, 10 Hz, 128 taps, 0.3 Hz.
    fn default() -> Self {
        ChainConfig {
            wavelength_m: 1064e-9,
            rate_hz: 10.0,
            fir_taps: 128,
            fir_cutoff_hz: 0.3,
        }
    }
}

impl ChainConfig {
    fn check(&self) -> Result<()> {
        let bad = |k: &str, m: String| Err(Error::input(format!("doppler chain: {k}"), m));
        if !(self.wavelength_m > 0.0 && self.wavelength_m.is_finite()) {
            return bad(
                "wavelength",
                format!("{} m, expected > 0", self.wavelength_m),
            );
        }
        if !(self.rate_hz > 0.0 && self.rate_hz.is_finite()) {
            return bad("rate", format!("{} Hz, expected > 0", self.rate_hz));
        }
        if !(3..=MAX_FIR_TAPS).contains(&self.fir_taps) {
            return bad(
                "fir_taps",
                format!("{}, expected 3 ..= {MAX_FIR_TAPS}", self.fir_taps),
            );
        }
        if !(self.fir_cutoff_hz > 0.0 && self.fir_cutoff_hz < 0.5 * self.rate_hz) {
            return bad(
                "fir_cutoff_hz",
                format!(
                    "{} Hz, expected between 0 and the Nyquist frequency {} Hz",
                    self.fir_cutoff_hz,
                    0.5 * self.rate_hz
                ),
            );
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Stages

/// Finite difference of `y(t)`, each value assigned to its interval's midpoint.
/// Returns (midpoint times, differences per unit time).
///
/// ```
/// let (t, d) = armlock::link::doppler::midpoint_difference(&[0.0, 1.0, 3.0], &[0.0, 2.0, 6.0]);
/// assert_eq!(t, vec![0.5, 2.0]);
/// assert_eq!(d, vec![2.0, 2.0]);
/// ```
pub fn midpoint_difference(t: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = t.len().min(y.len());
    let mut tm = Vec::with_capacity(n.saturating_sub(1));
    let mut d = Vec::with_capacity(n.saturating_sub(1));
    for i in 1..n {
        tm.push(0.5 * (t[i] + t[i - 1]));
        d.push((y[i] - y[i - 1]) / (t[i] - t[i - 1]));
    }
    (tm, d)
}

/// One-way Doppler (Hz) of a range rate (m/s): `-rate / lambda`.
pub fn doppler_from_rate(rate_m_s: &[f64], wavelength_m: f64) -> Vec<f64> {
    rate_m_s.iter().map(|r| -r / wavelength_m).collect()
}

// ---------------------------------------------------------------------------------------------
// The chain

/// Every stage of a chain run, for saving and inspection. Times are seconds from the data's
/// first record.
#[derive(Debug, Clone)]
pub struct ChainOutput {
    /// The input as read.
    pub data: RangingData,
    /// Range-rate times (interval midpoints for range input, the data's times otherwise).
    pub rate_t_s: Vec<f64>,
    /// Range rate (m/s).
    pub range_rate_m_s: Vec<f64>,
    /// Time of the first raw 10 Hz sample.
    pub raw_t0_s: f64,
    /// One-way Doppler at the chain rate before the low-pass (Hz).
    pub doppler_raw_hz: Vec<f64>,
    /// Time of the final series' sample 0 (its `t = 0`).
    pub t0_s: f64,
    /// The final one-way series (low-passed, edges trimmed).
    pub series: DopplerSeries,
    /// The low-pass used.
    pub fir: Fir,
    /// The configuration used.
    pub config: ChainConfig,
}

/// Runs the chain on ranging data.
pub fn run_chain(data: RangingData, cfg: &ChainConfig) -> Result<ChainOutput> {
    cfg.check()?;
    let dt = 1.0 / cfg.rate_hz;
    let last_line = data
        .lines
        .last()
        .map(|l| format!("{}:{l}", data.source))
        .unwrap_or_else(|| data.source.clone());
    let step = data.report.median_step_s;
    if step.is_finite() && step < dt * (1.0 - 1e-6) {
        return Err(Error::input(
            data.source.clone(),
            format!(
                "data sampled every {step} s, faster than the chain rate {} Hz; decimation is not \
                 implemented (resample the data to {} Hz or slower first)",
                cfg.rate_hz, cfg.rate_hz
            ),
        ));
    }
    let (rate_t, rate) = match data.kind {
        Kind::Range => midpoint_difference(&data.t_s, &data.values),
        Kind::RangeRate => (data.t_s.clone(), data.values.clone()),
    };
    if let Some(i) = rate
        .iter()
        .position(|v| v.is_nan() || v.abs() >= readers::LIGHT_SPEED_M_S)
    {
        // Range input: rate i is the difference of records i and i + 1.
        let (l0, l1) = match data.kind {
            Kind::Range => (data.lines[i], data.lines[i + 1]),
            Kind::RangeRate => (data.lines[i], data.lines[i]),
        };
        return Err(Error::input(
            format!("{}:{l1}", data.source),
            format!(
                "range rate {:e} m/s between lines {l0} and {l1} is not physical: expected \
                 |rate| < light speed {} m/s",
                rate[i],
                readers::LIGHT_SPEED_M_S
            ),
        ));
    }
    let doppler_knots = doppler_from_rate(&rate, cfg.wavelength_m);
    let fir = Fir::bartlett_lowpass(cfg.fir_taps, cfg.fir_cutoff_hz, cfg.rate_hz);
    // Grid: start + delay must be a whole number of samples, so the filtered output lands on
    // multiples of dt from the first record.
    let delay = fir.delay_samples();
    let frac = delay - delay.floor();
    let (first, last) = (rate_t[0], rate_t[rate_t.len() - 1]);
    // Data already at the chain rate keep their own knots (the spline is then the identity);
    // the output times are then knot times + delay, possibly half a sample off the 0.1 s grid.
    let knots_on_grid = rate_t.len() > 1
        && rate_t
            .windows(2)
            .all(|w| ((w[1] - w[0]) - dt).abs() < 1e-9 * dt);
    let start = if knots_on_grid {
        first
    } else {
        dt * ((first / dt - frac - 1e-9).ceil() + frac)
    };
    // Counted in floating point first: a span of 5e8 s at 10 Hz must be refused before a
    // single sample is allocated.
    let n_span = ((last - start) / dt + 1e-9).floor() + 1.0;
    if n_span > MAX_CHAIN_SAMPLES as f64 {
        return Err(Error::input(
            last_line,
            format!(
                "the data span {:.6e} s, which at {} Hz is {n_span:.3e} samples, more than the \
                 {MAX_CHAIN_SAMPLES} the Doppler chain makes: use a shorter span or a lower \
                 --rate-hz",
                data.t_s[data.t_s.len() - 1],
                cfg.rate_hz
            ),
        ));
    }
    let n_grid = if last >= start {
        ((last - start) / dt + 1e-9).floor() as usize + 1
    } else {
        0
    };
    if n_grid < cfg.fir_taps + 1 {
        return Err(Error::input(
            last_line,
            format!(
                "too short: the data span {:.3} s, the chain needs more than {:.3} s ({} FIR taps \
                 at {} Hz) to give any valid filtered sample",
                data.t_s[data.t_s.len() - 1],
                cfg.fir_taps as f64 * dt + step,
                cfg.fir_taps,
                cfg.rate_hz
            ),
        ));
    }
    let spline = CubicSpline::not_a_knot(&rate_t, &doppler_knots)?;
    let raw = spline.eval_grid(start, dt, n_grid);
    let filtered = fir.filter_valid(&raw);
    let t0 = if knots_on_grid {
        start + delay * dt
    } else {
        ((start + delay * dt) / dt).round() * dt
    };
    let source = match &data.start_time {
        Some(s) => format!("{} (t = 0 at {s} + {t0:.1} s)", data.source),
        None => format!("{} (t = 0 at its first record + {t0:.1} s)", data.source),
    };
    Ok(ChainOutput {
        rate_t_s: rate_t,
        range_rate_m_s: rate,
        raw_t0_s: start,
        doppler_raw_hz: raw,
        t0_s: t0,
        series: DopplerSeries {
            dt,
            one_way_hz: filtered,
            source,
        },
        fir,
        config: cfg.clone(),
        data,
    })
}

/// Reads a file and runs the chain; `None` uses the embedded day.
pub fn process(path: Option<&Path>, opts: &ReadOptions, cfg: &ChainConfig) -> Result<ChainOutput> {
    let data = match path {
        Some(p) => readers::read_file(p, opts)?,
        None => readers::read_shipped_csv(SHIPPED_DAY_CSV, SHIPPED_DAY_NAME, opts)?,
    };
    run_chain(data, cfg)
}

/// The Doppler series for a run from the ranging file `path` (any supported format, default
/// read options) through the chain `cfg`.
pub fn load_doppler(path: &Path, cfg: &ChainConfig) -> Result<DopplerSeries> {
    Ok(process(Some(path), &ReadOptions::default(), cfg)?.series)
}

/// The embedded day through the chain `cfg` (the cached [`shipped_day`] when `cfg` is the
/// default).
pub fn shipped_doppler(cfg: &ChainConfig) -> Result<DopplerSeries> {
    if *cfg == ChainConfig::default() {
        return shipped_day();
    }
    Ok(process(None, &ReadOptions::default(), cfg)?.series)
}

static SHIPPED: OnceLock<std::result::Result<DopplerSeries, String>> = OnceLock::new();

/// The embedded day processed with the default chain: 10 Hz one-way Doppler, 86 373 s long.
/// Computed once per process, then shared.
pub fn shipped_day_ref() -> Result<&'static DopplerSeries> {
    SHIPPED
        .get_or_init(|| {
            process(None, &ReadOptions::default(), &ChainConfig::default())
                .map(|o| o.series)
                .map_err(|e| e.to_string())
        })
        .as_ref()
        .map_err(|e| Error::failed(format!("embedded Doppler day: {e}")))
}

/// A copy of [`shipped_day_ref`].
pub fn shipped_day() -> Result<DopplerSeries> {
    shipped_day_ref().cloned()
}

// ---------------------------------------------------------------------------------------------
// Summary

/// Figures of a Doppler series (all computed).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DopplerSummary {
    /// Series length (s).
    pub span_s: f64,
    /// Series sample rate (Hz).
    pub rate_hz: f64,
    /// Median input step (s).
    pub input_step_s: f64,
    /// Round-trip Doppler peak to peak (Hz).
    pub round_trip_p2p_hz: f64,
    /// Round-trip Doppler RMS (about zero) (Hz).
    pub round_trip_rms_hz: f64,
    /// Round-trip Doppler mean (Hz).
    pub round_trip_mean_hz: f64,
    /// Dominant period (s): spectral peak refined by a least-squares sinusoid fit.
    pub dominant_period_s: Option<f64>,
    /// Amplitude of that fitted sinusoid, round trip (Hz).
    pub dominant_amplitude_hz: Option<f64>,
}

/// Summary figures of a series (`input_step_s` as given).
pub fn summarize(series: &DopplerSeries, input_step_s: f64) -> DopplerSummary {
    let x = &series.one_way_hz;
    let n = x.len().max(1) as f64;
    let (mut lo, mut hi, mut s, mut s2) = (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0.0);
    for &v in x {
        let r = 2.0 * v;
        lo = lo.min(r);
        hi = hi.max(r);
        s += r;
        s2 += r * r;
    }
    let dom = dominant_sinusoid(x, series.dt);
    DopplerSummary {
        span_s: series.duration(),
        rate_hz: 1.0 / series.dt,
        input_step_s,
        round_trip_p2p_hz: hi - lo,
        round_trip_rms_hz: (s2 / n).sqrt(),
        round_trip_mean_hz: s / n,
        dominant_period_s: dom.map(|d| d.0),
        dominant_amplitude_hz: dom.map(|d| 2.0 * d.1),
    }
}

/// Least-squares fit of `c + a cos(wt) + b sin(wt)`; returns (explained sum of squares, a, b).
#[allow(clippy::needless_range_loop)] // 3x3 elimination reads clearer with indices
fn sine_fit(t: &[f64], x: &[f64], f: f64) -> (f64, f64, f64) {
    // Normal equations of the 3-parameter model.
    let w = 2.0 * std::f64::consts::PI * f;
    let mut m = [[0.0f64; 3]; 3];
    let mut r = [0.0f64; 3];
    let mut r0 = [0.0f64; 3];
    for (&ti, &xi) in t.iter().zip(x) {
        let (s, c) = (w * ti).sin_cos();
        let b = [1.0, c, s];
        for i in 0..3 {
            r[i] += b[i] * xi;
            for j in 0..3 {
                m[i][j] += b[i] * b[j];
            }
        }
    }
    r0.copy_from_slice(&r);
    // Gaussian elimination (3x3, symmetric positive definite when n >= 3 and f > 0).
    for i in 0..3 {
        let p = m[i][i];
        if p.abs() < 1e-300 {
            return (0.0, 0.0, 0.0);
        }
        for k in i + 1..3 {
            let q = m[k][i] / p;
            for j in i..3 {
                m[k][j] -= q * m[i][j];
            }
            r[k] -= q * r[i];
        }
    }
    let mut sol = [0.0; 3];
    for i in (0..3).rev() {
        let mut v = r[i];
        for j in i + 1..3 {
            v -= m[i][j] * sol[j];
        }
        sol[i] = v / m[i][i];
    }
    // Explained sum of squares |A sol|^2 = sol . A^T x: maximal where the residual is minimal.
    let ess = sol[0] * r0[0] + sol[1] * r0[1] + sol[2] * r0[2];
    (ess, sol[1], sol[2])
}

/// The strongest sinusoid of `x` (sampled every `dt`): the periodogram's peak (DC excluded),
/// refined by maximising a least-squares sinusoid fit's amplitude over frequency (golden
/// section within ±1 bin). Returns (period s, amplitude). Long series are decimated by block
/// averaging to at most ~20 000 points first (the dominant line is far below their Nyquist).
pub fn dominant_sinusoid(x: &[f64], dt: f64) -> Option<(f64, f64)> {
    let dec = x.len().div_ceil(20_000).max(1);
    let y: Vec<f64> = x
        .chunks(dec)
        .filter(|c| c.len() == dec)
        .map(|c| c.iter().sum::<f64>() / dec as f64)
        .collect();
    let n = y.len();
    if n < 8 {
        return None;
    }
    let ddt = dt * dec as f64;
    let t: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5) * ddt).collect();
    let mean = y.iter().sum::<f64>() / n as f64;
    let mut buf: Vec<f64> = y.iter().map(|v| v - mean).collect();
    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(n);
    let mut spec = fft.make_output_vec();
    fft.process(&mut buf, &mut spec).ok()?;
    let k = (1..spec.len()).max_by(|&a, &b| spec[a].norm_sqr().total_cmp(&spec[b].norm_sqr()))?;
    let df = 1.0 / (n as f64 * ddt);
    let (mut a, mut b) = (((k as f64) - 1.0).max(0.5) * df, (k as f64 + 1.0) * df);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let score = |f: f64| sine_fit(&t, &y, f).0;
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (score(c), score(d));
    for _ in 0..60 {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = score(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = score(d);
        }
    }
    let f = 0.5 * (a + b);
    let (_, ca, sa) = sine_fit(&t, &y, f);
    let p = ca * ca + sa * sa;
    // Block averaging attenuates a sinusoid by sinc(f * block); undo it.
    let x = std::f64::consts::PI * f * ddt;
    let gain = if dec > 1 { x.sin() / x } else { 1.0 };
    Some((1.0 / f, p.sqrt() / gain))
}

/// One-sided ASD (Hz/sqrt(Hz)) of a Doppler series sampled at `dt`, as `(f, asd)` without DC.
///
/// Welch (Hann, 50 % overlap, mean removed) with `nperseg`-sample segments (default: 2^17
/// when the series holds at least six of them, 13 107 s at 10 Hz, else the spectral
/// module's default of at least 8 averages). Above 1 mHz the estimate is prewhitened: the
/// Doppler spans ~14 decades between the orbital line and 1 Hz, more than any window's
/// leakage allows (the orbital line's skirt would fill the band above 0.3 Hz), so there the
/// Welch estimate is of the first difference `x[k] - x[k-1]`, divided by the difference's
/// exact power response `(2 sin(pi f / fs))^2`. Below 1 mHz that division would amplify the
/// orbital line's main-lobe leakage into the lowest bins, so the direct estimate is used.
pub fn doppler_asd(x: &[f64], dt: f64, nperseg: Option<usize>) -> Result<(Vec<f64>, Vec<f64>)> {
    use crate::spectral::{WelchConfig, WelchPlanner};
    const SWITCH_HZ: f64 = 1e-3;
    let n = x.len().saturating_sub(1);
    let base = WelchConfig::default();
    let nperseg = nperseg.unwrap_or(if n >= 6 << 17 {
        1 << 17
    } else {
        base.segment_len(n)
    });
    let cfg = WelchConfig {
        nperseg: Some(nperseg),
        ..base
    };
    let fs = 1.0 / dt;
    let mut planner = WelchPlanner::new();
    let d: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let direct = planner.welch(&x[1..], fs, &cfg)?;
    let white = planner.welch(&d, fs, &cfg)?;
    let asd = direct
        .f
        .iter()
        .zip(direct.psd.iter().zip(&white.psd))
        .skip(1)
        .map(|(f, (pd, pw))| {
            if *f < SWITCH_HZ {
                pd.sqrt()
            } else {
                pw.sqrt() / (2.0 * (std::f64::consts::PI * f / fs).sin()).abs()
            }
        })
        .collect();
    Ok((direct.f[1..].to_vec(), asd))
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn sine_fit_finds_period() {
        let dt = 1.0;
        let x: Vec<f64> = (0..20_000)
            .map(|i| 3.0 + 2.0 * (2.0 * std::f64::consts::PI * i as f64 / 5670.0 + 0.3).sin())
            .collect();
        let (p, a) = dominant_sinusoid(&x, dt).unwrap();
        assert!((p - 5670.0).abs() < 0.5, "{p}");
        assert!((a - 2.0).abs() < 1e-3, "{a}");
    }
}
