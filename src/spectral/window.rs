//! Spectral windows (periodic, as `scipy.signal.get_window(name, n)` with `fftbins=True`)
//! and their figures of merit.

pub use crate::filter::bessel_i0;
use crate::filter::KaiserTaper;
use crate::{Error, Result};

/// A data window for spectral estimation.
///
/// All windows are *periodic* (DFT-even): the `n`-point window is the first `n` points of
/// the symmetric `n+1`-point window, exactly as scipy's `get_window` returns by default.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Window {
    /// No window (boxcar). Strong leakage: only for periodic or very flat signals.
    Rectangular,
    /// Hann (raised cosine), scipy `'hann'`. The default.
    #[default]
    Hann,
    /// Nuttall 4-term, continuous first derivative (scipy `'nuttall'`).
    Nuttall4,
    /// Blackman-Harris 4-term, 92 dB side lobes (scipy `'blackmanharris'`).
    BlackmanHarris92,
    /// Kaiser window with shape parameter `beta` (scipy `('kaiser', beta)`).
    Kaiser(f64),
}

impl Window {
    /// The largest Kaiser beta [`Window::parse`] accepts (`--window kaiser:BETA`). The taper is
    /// computed for any finite beta (exp-scaled, no overflow), but near the centre it is
    /// `exp(-beta r^2 / 2)`: at beta = 1000 only about `n / 20` of a segment's `n` samples carry
    /// weight (`r < sqrt(2 / beta)`), and beyond that a window is more likely a typo than a design.
    pub const MAX_KAISER_BETA: f64 = 1000.0;

    /// Parses `hann`, `rect`/`rectangular`/`boxcar`, `nuttall`/`nuttall4`,
    /// `bh92`/`blackmanharris`/`blackman-harris-92`, `kaiser:BETA` (or `kaiser` = beta 9).
    pub fn parse(s: &str) -> Result<Window> {
        let l = s.trim().to_ascii_lowercase();
        let w = match l.as_str() {
            "hann" | "hanning" => Window::Hann,
            "rect" | "rectangular" | "boxcar" | "none" => Window::Rectangular,
            "nuttall" | "nuttall4" => Window::Nuttall4,
            "bh92" | "blackmanharris" | "blackman-harris" | "blackman-harris-92"
            | "blackmanharris92" => Window::BlackmanHarris92,
            "kaiser" => Window::Kaiser(9.0),
            _ => {
                if let Some(b) = l
                    .strip_prefix("kaiser:")
                    .or_else(|| l.strip_prefix("kaiser="))
                {
                    match b.parse::<f64>() {
                        Ok(beta) if beta.is_finite() && beta > Window::MAX_KAISER_BETA => {
                            return Err(Error::input(
                                "--window",
                                format!(
                                    "`{s}`: Kaiser beta {beta} is above the limit \
                                     {} (its weight would sit in a few \
                                     per cent of the segment), e.g. kaiser:9",
                                    Window::MAX_KAISER_BETA
                                ),
                            ))
                        }
                        Ok(beta) if beta.is_finite() && beta >= 0.0 => Window::Kaiser(beta),
                        _ => {
                            return Err(Error::input(
                                "--window",
                                format!(
                                "`{s}`: Kaiser beta must be a number from 0 to {}, e.g. kaiser:9",
                                Window::MAX_KAISER_BETA
                            ),
                            ))
                        }
                    }
                } else {
                    return Err(Error::input(
                        "--window",
                        format!(
                            "unknown window `{s}`: expected hann, rect, nuttall, bh92 or kaiser:BETA"
                        ),
                    ));
                }
            }
        };
        Ok(w)
    }

    /// Short name, as accepted by [`Window::parse`].
    pub fn name(&self) -> String {
        match self {
            Window::Rectangular => "rect".into(),
            Window::Hann => "hann".into(),
            Window::Nuttall4 => "nuttall".into(),
            Window::BlackmanHarris92 => "bh92".into(),
            Window::Kaiser(b) => format!("kaiser:{b}"),
        }
    }

    /// Recommended overlap fraction (Heinzel, Ruediger & Schilling 2002, Table 1; for
    /// Kaiser an interpolation in beta). Used as the LPSD default.
    pub fn recommended_overlap(&self) -> f64 {
        match self {
            Window::Rectangular => 0.0,
            Window::Hann => 0.5,
            Window::Nuttall4 => 0.656, // HRS "Nuttall4c"
            Window::BlackmanHarris92 => 0.661,
            // HRS: Kaiser alpha=3 (beta~9.4) -> 0.619; beta 0 is rectangular.
            Window::Kaiser(b) => (0.619 * b / 9.42).clamp(0.0, 0.75),
        }
    }

    /// Cosine-sum coefficients, if this is a cosine-sum window.
    fn cosine_coefs(&self) -> Option<&'static [f64]> {
        match self {
            Window::Rectangular => Some(&[1.0]),
            Window::Hann => Some(&[0.5, 0.5]),
            Window::Nuttall4 => Some(&[0.3635819, 0.4891775, 0.1365995, 0.0106411]),
            Window::BlackmanHarris92 => Some(&[0.35875, 0.48829, 0.14128, 0.01168]),
            Window::Kaiser(_) => None,
        }
    }

    /// The periodic `n`-point window.
    pub fn coefficients(&self, n: usize) -> Vec<f64> {
        let mut w = vec![0.0; n];
        self.fill(&mut w);
        w
    }

    /// Writes the periodic window into `w` fast: the cosines come from [`phasors`] and
    /// Chebyshev recurrences (`cos 2x = 2c^2 - 1`, ...), a few ulp from [`Window::fill`].
    /// `tmp` is scratch of the same length.
    pub fn fill_fast(&self, w: &mut [f64], tmp: &mut [f64]) {
        let Some(a) = self.cosine_coefs() else {
            return self.fill(w);
        };
        let n = w.len();
        phasors(2.0 * std::f64::consts::PI / n as f64, w, &mut tmp[..n]);
        for wi in w.iter_mut() {
            let c = *wi;
            *wi = match a.len() {
                1 => a[0],
                2 => a[0] - a[1] * c,
                _ => {
                    let c2 = 2.0 * c * c - 1.0;
                    let c3 = c * (2.0 * c2 - 1.0);
                    a[0] - a[1] * c + a[2] * c2 - a[3] * c3
                }
            };
        }
    }

    /// Writes the periodic window of length `w.len()` into `w`.
    pub fn fill(&self, w: &mut [f64]) {
        let n = w.len();
        if n == 0 {
            return;
        }
        if let Some(a) = self.cosine_coefs() {
            let step = 2.0 * std::f64::consts::PI / n as f64;
            for (i, wi) in w.iter_mut().enumerate() {
                let x = step * i as f64;
                let mut s = 0.0;
                let mut sign = 1.0;
                for (k, ak) in a.iter().enumerate() {
                    s += sign * ak * (k as f64 * x).cos();
                    sign = -sign;
                }
                *wi = s;
            }
        } else if let Window::Kaiser(beta) = *self {
            // Periodic: first n points of the symmetric (n+1)-point window.
            let m = n + 1;
            let alpha = (m as f64 - 1.0) / 2.0;
            let taper = KaiserTaper::new(beta);
            for (i, wi) in w.iter_mut().enumerate() {
                *wi = taper.at((i as f64 - alpha) / alpha);
            }
        }
    }
}

/// `re[k] = cos(theta k)`, `im[k] = sin(theta k)` for `k < re.len()`: exact sin/cos every
/// 64 samples, a product with an exact 64-entry table in between (error a few ulp, no
/// drift however long the array).
pub fn phasors(theta: f64, re: &mut [f64], im: &mut [f64]) {
    const B: usize = 64;
    let mut tr = [0.0; B];
    let mut ti = [0.0; B];
    for k in 0..B {
        let (s, c) = (theta * k as f64).sin_cos();
        tr[k] = c;
        ti[k] = s;
    }
    for (blk, (r, i)) in re.chunks_mut(B).zip(im.chunks_mut(B)).enumerate() {
        let (s0, c0) = (theta * (blk * B) as f64).sin_cos();
        for k in 0..r.len() {
            r[k] = c0 * tr[k] - s0 * ti[k];
            i[k] = s0 * tr[k] + c0 * ti[k];
        }
    }
}

/// Sums of a window, the numbers every normalisation needs.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct WindowSums {
    /// Length.
    pub n: usize,
    /// `S1 = sum w`.
    pub s1: f64,
    /// `S2 = sum w^2`.
    pub s2: f64,
}

impl WindowSums {
    /// Sums of `w`.
    pub fn of(w: &[f64]) -> Self {
        WindowSums {
            n: w.len(),
            s1: w.iter().sum(),
            s2: w.iter().map(|v| v * v).sum(),
        }
    }

    /// Normalised equivalent noise bandwidth in bins, `N S2 / S1^2` (Hann: 1.5).
    pub fn enbw_bins(&self) -> f64 {
        self.n as f64 * self.s2 / (self.s1 * self.s1)
    }

    /// Equivalent noise bandwidth in Hz at sample rate `fs`, `fs S2 / S1^2`.
    pub fn enbw_hz(&self, fs: f64) -> f64 {
        fs * self.s2 / (self.s1 * self.s1)
    }
}

/// Welch's overlap correlation `rho(shift)` of a window with itself shifted by `shift`
/// samples: `(sum w[i] w[i+shift])^2 / S2^2`. Used for the equivalent number of averages.
pub fn overlap_correlation(w: &[f64], shift: usize) -> f64 {
    if shift >= w.len() {
        return 0.0;
    }
    let s2: f64 = w.iter().map(|v| v * v).sum();
    let c: f64 = w[..w.len() - shift]
        .iter()
        .zip(&w[shift..])
        .map(|(a, b)| a * b)
        .sum();
    (c / s2).powi(2)
}

/// Equivalent number of independent averages of `k` segments of window `w` advanced by
/// `step` samples (Welch 1967; Percival & Walden eq. 292b): the variance of the averaged
/// PSD of Gaussian noise is `S^2 / k_eff`, and `2 k_eff` is the chi-squared degrees of freedom.
pub fn effective_averages(w: &[f64], step: usize, k: usize) -> f64 {
    if k == 0 {
        return 0.0;
    }
    let mut denom = 1.0;
    let kf = k as f64;
    for j in 1..k {
        let rho = overlap_correlation(w, j * step);
        if rho < 1e-12 {
            break;
        }
        denom += 2.0 * (1.0 - j as f64 / kf) * rho;
    }
    kf / denom
}
