//! Spectral densities: Welch averaged periodograms and LPSD (log-spaced frequencies with
//! frequency-dependent segment length, Troebs & Heinzel 2006), plus multi-rate stitching.
//!
//! Conventions (docs/model.md section 1): spectra are **one-sided**; a white sequence of variance
//! `sigma^2` at rate `fs` has PSD `2 sigma^2 / fs` and ASD `sqrt(2 sigma^2 / fs)`. The
//! density normalisation is that of `scipy.signal.welch(..., scaling='density')`, the
//! linear spectrum that of `scaling='spectrum'` (a sine of amplitude `A` peaks at
//! `A/sqrt(2)` in [`Spectrum::asd`] when it sits on a bin centre).
//!
//! ```
//! use armlock::spectral::{welch, WelchConfig};
//! let fs = 100.0;
//! let x: Vec<f64> = (0..4096).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
//! let s = welch(&x, fs, &WelchConfig { nperseg: Some(512), ..Default::default() }).unwrap();
//! assert_eq!(s.f.len(), 257);
//! let asd = s.asd();
//! assert!(asd.iter().all(|v| v.is_finite()));
//! ```

pub mod input;
mod lpsd;
mod stitch;
mod welch;
mod window;

pub use lpsd::MAX_JDES;
pub use lpsd::{lpsd, lpsd_plan, LpsdBin, LpsdConfig};
pub use stitch::{stitch, valid_band, Band, Seam, StitchConfig, Stitched};
pub use welch::{welch, WelchConfig, WelchPlanner};
pub use window::{bessel_i0, effective_averages, overlap_correlation, Window, WindowSums};

use crate::{Error, Result};

/// Segment detrending before windowing (as `scipy.signal.detrend` per segment).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Detrend {
    /// Use the segment as it is.
    None,
    /// Subtract the segment mean (scipy's default, `'constant'`).
    #[default]
    Mean,
    /// Subtract the least-squares straight line (`'linear'`).
    Linear,
}

impl Detrend {
    /// Parses `none`, `mean`/`constant`, `linear`.
    pub fn parse(s: &str) -> Result<Detrend> {
        match s.trim().to_ascii_lowercase().as_str() {
            "none" | "off" => Ok(Detrend::None),
            "mean" | "constant" => Ok(Detrend::Mean),
            "linear" => Ok(Detrend::Linear),
            _ => Err(Error::input(
                "detrend",
                format!("unknown detrend `{s}`: expected none, mean or linear"),
            )),
        }
    }
}

/// What the spectrum's values mean.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scaling {
    /// Power spectral density, unit^2/Hz (`scaling='density'`).
    #[default]
    Density,
    /// Power spectrum, unit^2 (`scaling='spectrum'`): the peak of a bin-centred sine of
    /// amplitude `A` is `A^2/2`.
    Spectrum,
}

/// The estimator that produced a spectrum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Welch averaged periodogram, constant resolution.
    Welch,
    /// LPSD, log-spaced frequencies.
    Lpsd,
}

impl Method {
    /// Parses `welch` or `lpsd`.
    pub fn parse(s: &str) -> Result<Method> {
        match s.trim().to_ascii_lowercase().as_str() {
            "welch" => Ok(Method::Welch),
            "lpsd" => Ok(Method::Lpsd),
            _ => Err(Error::input(
                "method",
                format!("unknown method `{s}`: expected welch or lpsd"),
            )),
        }
    }
}

/// A one-sided spectrum with, per frequency, what is needed to judge it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Spectrum {
    /// Frequencies, Hz.
    pub f: Vec<f64>,
    /// One-sided PSD (unit^2/Hz) or power spectrum (unit^2), see [`Spectrum::scaling`].
    pub psd: Vec<f64>,
    /// Number of segments averaged at each frequency.
    pub averages: Vec<usize>,
    /// Equivalent number of independent averages at each frequency (Welch's formula with
    /// the window's overlap correlation): the PSD estimate of Gaussian noise is distributed
    /// as `S chi^2(2 k_eff) / (2 k_eff)`, relative standard error `1/sqrt(k_eff)`.
    pub eff_averages: Vec<f64>,
    /// Frequency resolution (bin spacing `fs / L`) at each frequency, Hz.
    pub resolution_hz: Vec<f64>,
    /// Segment length `L` at each frequency, samples.
    pub segment_len: Vec<usize>,
    /// Equivalent noise bandwidth of the window in bins (`L S2 / S1^2`; Hann 1.5).
    pub enbw_bins: f64,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Window used.
    pub window: Window,
    /// Detrending used.
    pub detrend: Detrend,
    /// Overlap fraction used.
    pub overlap: f64,
    /// Density or power spectrum.
    pub scaling: Scaling,
    /// Estimator.
    pub method: Method,
}

impl Spectrum {
    /// Amplitude spectrum: `sqrt(psd)` (unit/sqrt(Hz) for a density, unit RMS for a
    /// power spectrum).
    pub fn asd(&self) -> Vec<f64> {
        self.psd.iter().map(|p| p.sqrt()).collect()
    }

    /// Equivalent noise bandwidth at each frequency, Hz (`enbw_bins * resolution_hz`).
    pub fn enbw_hz(&self) -> Vec<f64> {
        self.resolution_hz
            .iter()
            .map(|r| r * self.enbw_bins)
            .collect()
    }

    /// Relative standard error of the PSD at each frequency, `1/sqrt(k_eff)` (that of the
    /// ASD is about half of it).
    pub fn psd_rel_std_error(&self) -> Vec<f64> {
        self.eff_averages.iter().map(|k| 1.0 / k.sqrt()).collect()
    }

    /// Confidence band of the *ASD* at each frequency: `(lower, upper)` such that the true
    /// ASD lies inside with the probability of a normal `±z` interval (`z = 1`: 68.3%),
    /// from the chi-squared distribution with `2 k_eff` degrees of freedom (Wilson-Hilferty
    /// quantiles, accurate to better than 1% of the band for `k_eff >= 1`).
    pub fn asd_band(&self, z: f64) -> (Vec<f64>, Vec<f64>) {
        let mut lo = Vec::with_capacity(self.psd.len());
        let mut hi = Vec::with_capacity(self.psd.len());
        for (p, k) in self.psd.iter().zip(&self.eff_averages) {
            let nu = 2.0 * k;
            let q_hi = chi2_quantile_wh(nu, z);
            let q_lo = chi2_quantile_wh(nu, -z);
            lo.push((nu * p / q_hi).sqrt());
            hi.push(if q_lo > 0.0 {
                (nu * p / q_lo).sqrt()
            } else {
                f64::INFINITY
            });
        }
        (lo, hi)
    }

    /// Number of frequencies.
    pub fn len(&self) -> usize {
        self.f.len()
    }

    /// True if there are no frequencies.
    pub fn is_empty(&self) -> bool {
        self.f.is_empty()
    }
}

/// Wilson-Hilferty approximation of the chi-squared quantile with `nu` degrees of freedom
/// at the normal deviate `z`.
pub fn chi2_quantile_wh(nu: f64, z: f64) -> f64 {
    let a = 2.0 / (9.0 * nu);
    let c = 1.0 - a + z * a.sqrt();
    if c <= 0.0 {
        0.0
    } else {
        nu * c * c * c
    }
}

/// The lowest sample rate the estimators accept (Hz): one sample in about 30 years.
pub const MIN_SAMPLE_RATE_HZ: f64 = 1e-9;
/// The highest sample rate the estimators accept (Hz).
pub const MAX_SAMPLE_RATE_HZ: f64 = 1e12;

/// Checks a series for the estimators: a sample rate within [`MIN_SAMPLE_RATE_HZ`] ..
/// [`MAX_SAMPLE_RATE_HZ`], non-empty and finite.
pub(crate) fn check_series(x: &[f64], fs: f64) -> Result<()> {
    if !(fs.is_finite() && (MIN_SAMPLE_RATE_HZ..=MAX_SAMPLE_RATE_HZ).contains(&fs)) {
        return Err(Error::input(
            "sample rate",
            format!(
                "{} Hz: expected a sample rate within {MIN_SAMPLE_RATE_HZ:e} .. \
                 {MAX_SAMPLE_RATE_HZ:e} Hz",
                crate::response::grid::show(fs)
            ),
        ));
    }
    if x.is_empty() {
        return Err(Error::input("series", "empty series: expected samples"));
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(Error::input(
            format!("series[{i}]"),
            format!("{} is not a finite number (NaN or infinite sample)", x[i]),
        ));
    }
    Ok(())
}

/// Checks that a series varies: a constant one (after the mean is removed, nothing is left)
/// has a zero spectrum, which no log-scale figure can show. `origin` names the series (file
/// and column) in the error. Callers that plot a spectrum use this; the estimators accept
/// constant series (their spectrum is exactly zero).
pub fn check_varies(x: &[f64], origin: &str) -> Result<()> {
    match x.first() {
        Some(&v0) if x.iter().all(|&v| v == v0) => Err(Error::input(
            origin,
            format!(
                "the series is constant ({} samples, all {v0}): its spectrum is zero, there is \
                 nothing to estimate",
                x.len()
            ),
        )),
        _ => Ok(()),
    }
}
