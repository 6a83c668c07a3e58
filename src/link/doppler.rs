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
use crate::{Error, Result};
use realfft::RealFftPlanner;
use serde::Serialize;
use std::path::Path;
use std::sync::OnceLock;

/// The shipped GRACE day (2010-07-27, 10 s range), compiled in.
pub const SHIPPED_DAY_CSV: &str = include_str!("../../data/grace-2010-07-27-range.csv");

/// Name of the embedded day in errors and manifests.
pub const SHIPPED_DAY_NAME: &str = "embedded grace-2010-07-27-range.csv";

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
        if self.fir_taps < 3 {
            return bad(
                "fir_taps",
                format!("{}, expected at least 3", self.fir_taps),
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

/// An interpolating cubic spline through `(x_i, y_i)` (x strictly increasing, any spacing):
/// [`CubicSpline::not_a_knot`] (what the Doppler chain uses) or [`CubicSpline::natural`].
#[derive(Debug, Clone)]
pub struct CubicSpline {
    x: Vec<f64>,
    y: Vec<f64>,
    /// Second derivatives at the knots.
    m: Vec<f64>,
}

impl CubicSpline {
    fn check(x: &[f64], y: &[f64]) -> Result<()> {
        if x.len() < 2 || y.len() != x.len() {
            return Err(Error::failed(format!(
                "cubic spline needs at least 2 knots and as many values ({} knots, {} values)",
                x.len(),
                y.len()
            )));
        }
        Ok(())
    }

    /// Builds the not-a-knot spline (MATLAB's `spline`, scipy's default `CubicSpline`): the
    /// third derivative is continuous at the second and the next-to-last knots, so the end
    /// pieces are as accurate as the interior ones (error `O(h^4)` up to the ends, where a
    /// natural spline's forced zero curvature costs `O(h^2)`). Reproduces any cubic exactly.
    /// Needs at least 2 knots (2: the line, 3: the parabola through them).
    ///
    /// ```
    /// use armlock::link::doppler::CubicSpline;
    /// let x: Vec<f64> = (0..6).map(|i| i as f64 * 1.5).collect();
    /// let y: Vec<f64> = x.iter().map(|t| t * t * t - 2.0 * t).collect();
    /// let s = CubicSpline::not_a_knot(&x, &y).unwrap();
    /// assert!((s.eval(0.4) - (0.4f64.powi(3) - 0.8)).abs() < 1e-12);
    /// ```
    pub fn not_a_knot(x: &[f64], y: &[f64]) -> Result<Self> {
        Self::check(x, y)?;
        let n = x.len();
        if n == 2 {
            return Self::natural(x, y);
        }
        if n == 3 {
            // The parabola: constant second derivative, twice the second divided difference.
            let d2 = 2.0 * ((y[2] - y[1]) / (x[2] - x[1]) - (y[1] - y[0]) / (x[1] - x[0]))
                / (x[2] - x[0]);
            return Ok(CubicSpline {
                x: x.to_vec(),
                y: y.to_vec(),
                m: vec![d2; 3],
            });
        }
        // Rows for the interior second derivatives M_1..M_{n-2}:
        // a M_{i-1} + b M_i + c M_{i+1} = r, with the end conditions
        // M_0 = (1 + p) M_1 - p M_2 (p = h_0/h_1) and
        // M_{n-1} = (1 + q) M_{n-2} - q M_{n-3} (q = h_{n-2}/h_{n-3}) substituted.
        let k = n - 2;
        let h = |i: usize| x[i + 1] - x[i];
        let mut rows = interior_rows(x, y);
        let p = h(0) / h(1);
        let q = h(n - 2) / h(n - 3);
        {
            let [a, b, c, _] = &mut rows[0];
            *b += *a * (1.0 + p);
            *c -= *a * p;
            *a = 0.0;
        }
        {
            let [a, b, c, _] = &mut rows[k - 1];
            *b += *c * (1.0 + q);
            *a -= *c * q;
            *c = 0.0;
        }
        let mi = thomas(&rows);
        let mut m = vec![0.0; n];
        m[1..n - 1].copy_from_slice(&mi);
        m[0] = (1.0 + p) * m[1] - p * m[2];
        m[n - 1] = (1.0 + q) * m[n - 2] - q * m[n - 3];
        Ok(CubicSpline {
            x: x.to_vec(),
            y: y.to_vec(),
            m,
        })
    }

    /// Builds the natural spline (zero second derivative at the ends). Needs at least 2 knots.
    pub fn natural(x: &[f64], y: &[f64]) -> Result<Self> {
        Self::check(x, y)?;
        let n = x.len();
        let mut m = vec![0.0; n];
        if n > 2 {
            m[1..n - 1].copy_from_slice(&thomas(&interior_rows(x, y)));
        }
        Ok(CubicSpline {
            x: x.to_vec(),
            y: y.to_vec(),
            m,
        })
    }

    #[inline]
    fn eval_in(&self, i: usize, t: f64) -> f64 {
        let (x0, x1) = (self.x[i], self.x[i + 1]);
        let h = x1 - x0;
        let a = (x1 - t) / h;
        let b = (t - x0) / h;
        a * self.y[i]
            + b * self.y[i + 1]
            + ((a * a * a - a) * self.m[i] + (b * b * b - b) * self.m[i + 1]) * h * h / 6.0
    }

    /// Value at `t` (clamped to the end polynomials outside the knots).
    pub fn eval(&self, t: f64) -> f64 {
        let n = self.x.len();
        let i = match self.x.partition_point(|&x| x <= t) {
            0 => 0,
            p => (p - 1).min(n - 2),
        };
        self.eval_in(i, t)
    }

    /// Values on the uniform grid `start + k * dt`, `k < len` (one pass over the knots).
    pub fn eval_grid(&self, start: f64, dt: f64, len: usize) -> Vec<f64> {
        let n = self.x.len();
        let mut out = Vec::with_capacity(len);
        let mut i = 0;
        for k in 0..len {
            let t = start + k as f64 * dt;
            while i + 2 < n && self.x[i + 1] <= t {
                i += 1;
            }
            out.push(self.eval_in(i, t));
        }
        out
    }
}

/// The spline's equations for the interior second derivatives `M_1..M_{n-2}`:
/// `h0/6 M_{i-1} + (h0 + h1)/3 M_i + h1/6 M_{i+1}` = the change of slope at knot `i`, as rows
/// `[a, b, c, r]`.
fn interior_rows(x: &[f64], y: &[f64]) -> Vec<[f64; 4]> {
    (1..x.len() - 1)
        .map(|i| {
            let (h0, h1) = (x[i] - x[i - 1], x[i + 1] - x[i]);
            let r = (y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0;
            [h0 / 6.0, (h0 + h1) / 3.0, h1 / 6.0, r]
        })
        .collect()
}

/// Solves a tridiagonal system given as rows `[a, b, c, r]` (`a` of the first row and `c` of
/// the last are ignored) by the Thomas algorithm.
fn thomas(rows: &[[f64; 4]]) -> Vec<f64> {
    let k = rows.len();
    let mut c = vec![0.0; k];
    let mut d = vec![0.0; k];
    for (j, &[a, b, cc, r]) in rows.iter().enumerate() {
        if j == 0 {
            c[j] = cc / b;
            d[j] = r / b;
        } else {
            let den = b - a * c[j - 1];
            c[j] = cc / den;
            d[j] = (r - a * d[j - 1]) / den;
        }
    }
    let mut m = vec![0.0; k];
    for j in (0..k).rev() {
        let next = if j + 1 < k { m[j + 1] } else { 0.0 };
        m[j] = d[j] - c[j] * next;
    }
    m
}

/// A linear-phase FIR low-pass: a Bartlett-windowed sinc, DC gain 1.
#[derive(Debug, Clone, PartialEq)]
pub struct Fir {
    /// Coefficients (symmetric).
    pub taps: Vec<f64>,
    /// Sample rate (Hz).
    pub fs: f64,
    /// Design -6 dB frequency (Hz).
    pub cutoff_hz: f64,
}

impl Fir {
    /// The chain's low-pass: a Bartlett-windowed sinc ([`Fir::bartlett_sinc`]) whose design
    /// frequency is tuned (bisection) so that the response is exactly -6.02 dB (amplitude 1/2)
    /// at `cutoff_hz`. The plain windowed sinc designed at 0.3 Hz is -5.80 dB there (for 128
    /// taps at 10 Hz); the tuned design frequency is 0.29806 Hz.
    pub fn bartlett_lowpass(n: usize, cutoff_hz: f64, fs: f64) -> Fir {
        let at = |fd: f64| Fir::bartlett_sinc(n, fd, fs).amplitude(cutoff_hz) - 0.5;
        let (mut lo, mut hi) = (0.5 * cutoff_hz, (1.5 * cutoff_hz).min(0.5 * fs));
        if at(lo) > 0.0 || at(hi) < 0.0 {
            // Too few taps to place -6 dB anywhere near the cutoff: keep the plain design.
            let mut f = Fir::bartlett_sinc(n, cutoff_hz, fs);
            f.cutoff_hz = cutoff_hz;
            return f;
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if at(mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let mut f = Fir::bartlett_sinc(n, 0.5 * (lo + hi), fs);
        f.cutoff_hz = cutoff_hz;
        f
    }

    /// Plain windowed-sinc design, as `scipy.signal.firwin(n, fd, window="bartlett", fs=fs)`
    /// and MATLAB `fir1(n-1, 2*fd/fs, bartlett(n))`: ideal low-pass `2 fd/fs sinc(2 fd/fs (k - c))`,
    /// `c = (n-1)/2`, times the Bartlett window `1 - |2k/(n-1) - 1|` (zero end points), scaled
    /// to unit DC gain. `cutoff_hz` of the result is `fd`.
    pub fn bartlett_sinc(n: usize, fd: f64, fs: f64) -> Fir {
        let c = (n as f64 - 1.0) / 2.0;
        let wc = 2.0 * fd / fs;
        let mut taps: Vec<f64> = (0..n)
            .map(|k| {
                let x = k as f64 - c;
                let w = if n > 1 {
                    1.0 - (2.0 * k as f64 / (n as f64 - 1.0) - 1.0).abs()
                } else {
                    1.0
                };
                let arg = std::f64::consts::PI * wc * x;
                let s = if x == 0.0 { 1.0 } else { arg.sin() / arg };
                wc * s * w
            })
            .collect();
        let sum: f64 = taps.iter().sum();
        for t in &mut taps {
            *t /= sum;
        }
        Fir {
            taps,
            fs,
            cutoff_hz: fd,
        }
    }

    /// Group delay (samples): `(taps - 1) / 2`.
    pub fn delay_samples(&self) -> f64 {
        (self.taps.len() as f64 - 1.0) / 2.0
    }

    /// Complex response at `f` Hz (from the coefficients, delay included).
    pub fn response(&self, f: f64) -> num_complex::Complex64 {
        let w = -2.0 * std::f64::consts::PI * f / self.fs;
        self.taps
            .iter()
            .enumerate()
            .map(|(k, &h)| num_complex::Complex64::from_polar(h, w * k as f64))
            .sum()
    }

    /// Zero-phase amplitude at `f` Hz (the response with the group delay removed; real for a
    /// symmetric filter, may be negative in the stop band).
    pub fn amplitude(&self, f: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI * f / self.fs;
        let c = self.delay_samples();
        self.taps
            .iter()
            .enumerate()
            .map(|(k, &h)| h * (w * (k as f64 - c)).cos())
            .sum()
    }

    /// Filters `x` where the filter has full support: output `k` is centred on input
    /// `k + (taps-1)/2`; `x.len() - taps + 1` outputs (none if `x` is shorter than the taps).
    pub fn filter_valid(&self, x: &[f64]) -> Vec<f64> {
        let n = self.taps.len();
        if x.len() < n {
            return Vec::new();
        }
        let h = &self.taps[..];
        x.windows(n)
            .map(|w| w.iter().zip(h).map(|(a, b)| a * b).sum())
            .collect()
    }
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

/// The Doppler series for a run: from `path` (any supported format, default read options), or
/// the embedded day when `path` is `None` (cached when `cfg` is the default).
pub fn load_doppler(path: Option<&Path>, cfg: &ChainConfig) -> Result<DopplerSeries> {
    if path.is_none() && *cfg == ChainConfig::default() {
        return shipped_day();
    }
    Ok(process(path, &ReadOptions::default(), cfg)?.series)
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
    fn spline_reproduces_cubics_inside() {
        // A natural spline reproduces a straight line exactly.
        let x: Vec<f64> = (0..10).map(|i| i as f64 * 1.5).collect();
        let y: Vec<f64> = x.iter().map(|v| 3.0 - 2.0 * v).collect();
        let s = CubicSpline::natural(&x, &y).unwrap();
        for t in [0.0, 0.3, 7.7, 13.5] {
            assert!((s.eval(t) - (3.0 - 2.0 * t)).abs() < 1e-12);
        }
        let g = s.eval_grid(0.25, 0.5, 20);
        for (k, v) in g.iter().enumerate() {
            let t = 0.25 + 0.5 * k as f64;
            assert!((v - (3.0 - 2.0 * t)).abs() < 1e-12);
        }
    }

    #[test]
    fn not_a_knot_matches_scipy_and_reproduces_cubics() {
        // scipy's CubicSpline (not-a-knot) through 25 irregular knots, 301 points between and
        // beyond them (fixtures/doppler/make_spline.py).
        let text = include_str!("../../fixtures/doppler/spline_not_a_knot.csv");
        let (mut x, mut y, mut t, mut want) = (vec![], vec![], vec![], vec![]);
        for line in text.lines().skip(2) {
            let f: Vec<&str> = line.split(',').collect();
            let (a, b): (f64, f64) = (f[1].parse().unwrap(), f[2].parse().unwrap());
            if f[0] == "knot" {
                x.push(a);
                y.push(b);
            } else {
                t.push(a);
                want.push(b);
            }
        }
        assert_eq!((x.len(), t.len()), (25, 301));
        let s = CubicSpline::not_a_knot(&x, &y).unwrap();
        let mut worst = 0.0f64;
        for (ti, wi) in t.iter().zip(&want) {
            let v = s.eval(*ti);
            worst = worst.max((v - wi).abs());
            assert!((v - wi).abs() < 1e-10 * 1e3, "{ti}: {v} vs {wi}");
        }
        println!("not-a-knot vs scipy: worst {worst:.2e} (values up to 1e3)");
        // Any cubic exactly, on irregular knots; the natural spline cannot (its ends have zero
        // curvature), which shows the check can fail.
        let cubic = |v: f64| 0.3 * v * v * v - 2.0 * v * v + v - 4.0;
        let yc: Vec<f64> = x.iter().map(|&v| cubic(v)).collect();
        let nak = CubicSpline::not_a_knot(&x, &yc).unwrap();
        let nat = CubicSpline::natural(&x, &yc).unwrap();
        let scale = yc.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let (mut e_nak, mut e_nat) = (0.0f64, 0.0f64);
        for &ti in &t {
            e_nak = e_nak.max((nak.eval(ti) - cubic(ti)).abs());
            e_nat = e_nat.max((nat.eval(ti) - cubic(ti)).abs());
        }
        assert!(e_nak < 1e-11 * scale, "not-a-knot: {e_nak}");
        assert!(e_nat > 1e-3 * scale, "natural: {e_nat}");
        // Three knots: the parabola; two: the line.
        let p = CubicSpline::not_a_knot(&[0.0, 1.0, 3.0], &[1.0, 2.0, 10.0]).unwrap();
        assert!((p.eval(2.0) - 5.0).abs() < 1e-12); // y = 1 + x^2
        let l = CubicSpline::not_a_knot(&[0.0, 2.0], &[1.0, 5.0]).unwrap();
        assert!((l.eval(0.5) - 2.0).abs() < 1e-12);
    }

    /// The orbital Doppler (1.6 MHz one way, 5600 s period) sampled every 10 s and splined to
    /// 10 Hz: over the first 100 s the not-a-knot error stays within the textbook cubic-spline
    /// bound `5/384 h^4 max|f''''|` (3.3e-4 Hz here; measured 2.9e-4 Hz, deterministic), which
    /// the natural spline's forced zero curvature exceeds by four orders (3.9 Hz).
    #[test]
    fn not_a_knot_has_no_end_error() {
        let (a, w, h) = (1.6e6, 2.0 * std::f64::consts::PI / 5600.0, 10.0);
        let f = |t: f64| a * (w * t + 0.4).sin();
        let x: Vec<f64> = (0..200).map(|i| i as f64 * h).collect();
        let y: Vec<f64> = x.iter().map(|&t| f(t)).collect();
        let bound = 5.0 / 384.0 * h.powi(4) * a * w.powi(4);
        let end_err = |s: &CubicSpline| {
            (0..1000)
                .map(|k| {
                    let t = k as f64 * 0.1;
                    (s.eval(t) - f(t)).abs()
                })
                .fold(0.0f64, f64::max)
        };
        let nak = end_err(&CubicSpline::not_a_knot(&x, &y).unwrap());
        let nat = end_err(&CubicSpline::natural(&x, &y).unwrap());
        println!("first 100 s: not-a-knot {nak:.3e} Hz, natural {nat:.3e} Hz, bound {bound:.3e}");
        assert!(nak < bound, "{nak} vs {bound}");
        assert!(nat > 1e3 * bound, "{nat}");
    }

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
