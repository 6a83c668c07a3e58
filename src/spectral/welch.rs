//! Welch averaged periodogram, normalised exactly as `scipy.signal.welch`.

use std::collections::HashMap;
use std::sync::Arc;

use rayon::prelude::*;
use realfft::{RealFftPlanner, RealToComplex};

use super::{
    check_series, effective_averages, Detrend, Method, Scaling, Spectrum, Window, WindowSums,
};
use crate::{Error, Result};

/// Settings of a Welch estimate (immutable; one config drives many series).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WelchConfig {
    /// Segment length in samples; `None`: the largest power of two that still gives at
    /// least 8 averages (at least 16 samples).
    pub nperseg: Option<usize>,
    /// Overlap as a fraction of the segment, `0 <= overlap < 1`; the overlap in samples is
    /// `floor(overlap * nperseg)` (0.5 gives scipy's default `nperseg // 2`).
    pub overlap: f64,
    /// Window (default Hann, periodic).
    pub window: Window,
    /// Per-segment detrending (default: mean, as scipy).
    pub detrend: Detrend,
    /// Density (default) or power spectrum.
    pub scaling: Scaling,
}

impl Default for WelchConfig {
    fn default() -> Self {
        WelchConfig {
            nperseg: None,
            overlap: 0.5,
            window: Window::Hann,
            detrend: Detrend::Mean,
            scaling: Scaling::Density,
        }
    }
}

impl WelchConfig {
    /// The segment length used for a series of `n` samples.
    pub fn segment_len(&self, n: usize) -> usize {
        match self.nperseg {
            Some(l) => l,
            None => {
                let step_frac = 1.0 - self.overlap.clamp(0.0, 0.95);
                // n >= L + 7 * step  <=>  L <= n / (1 + 7 step_frac)
                let lmax = (n as f64 / (1.0 + 7.0 * step_frac)).floor() as usize;
                let mut l = 16usize;
                while l * 2 <= lmax {
                    l *= 2;
                }
                l
            }
        }
    }
}

/// One segment length's FFT plan and window, built once and reused.
struct Plan {
    fft: Arc<dyn RealToComplex<f64>>,
    window: Vec<f64>,
}

/// Keeps FFT plans and windows per (segment length, window) so that many spectra of the
/// same length pay the setup once.
///
/// ```
/// use armlock::spectral::{WelchConfig, WelchPlanner};
/// let mut planner = WelchPlanner::new();
/// let cfg = WelchConfig { nperseg: Some(256), ..Default::default() };
/// let x = vec![1.0, -1.0].repeat(1024);
/// let a = planner.welch(&x, 10.0, &cfg).unwrap();
/// let b = planner.welch(&x, 10.0, &cfg).unwrap(); // plan reused
/// assert_eq!(a, b);
/// ```
#[derive(Default)]
pub struct WelchPlanner {
    planner: RealFftPlanner<f64>,
    plans: HashMap<(usize, String), Arc<Plan>>,
}

impl std::fmt::Debug for WelchPlanner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WelchPlanner")
            .field("plans", &self.plans.len())
            .finish()
    }
}

impl WelchPlanner {
    /// An empty planner.
    pub fn new() -> Self {
        Self::default()
    }

    fn plan(&mut self, l: usize, window: &Window) -> Arc<Plan> {
        let key = (l, window.name());
        if let Some(p) = self.plans.get(&key) {
            return p.clone();
        }
        let p = Arc::new(Plan {
            fft: self.planner.plan_fft_forward(l),
            window: window.coefficients(l),
        });
        self.plans.insert(key, p.clone());
        p
    }

    /// Welch estimate of `x` sampled at `fs` Hz; see [`welch`].
    pub fn welch(&mut self, x: &[f64], fs: f64, cfg: &WelchConfig) -> Result<Spectrum> {
        check_series(x, fs)?;
        if !(0.0..1.0).contains(&cfg.overlap) {
            return Err(Error::input(
                "overlap",
                format!("{}: expected a fraction 0 <= overlap < 1", cfg.overlap),
            ));
        }
        let l = cfg.segment_len(x.len());
        if l < 2 {
            return Err(Error::input(
                "nperseg",
                format!("{l}: expected a segment length of at least 2 samples"),
            ));
        }
        if x.len() < l {
            return Err(Error::input(
                "series",
                format!(
                    "{} samples are fewer than one segment of {l} samples: use a shorter segment",
                    x.len()
                ),
            ));
        }
        let noverlap = ((cfg.overlap * l as f64).floor() as usize).min(l - 1);
        let step = l - noverlap;
        let nseg = (x.len() - l) / step + 1;
        let plan = self.plan(l, &cfg.window);
        let nf = l / 2 + 1;

        // Fixed blocks of segments (independent of the thread count) summed in order:
        // the result is bit-for-bit reproducible.
        let block = (nseg / 64).max(8);
        let nblocks = nseg.div_ceil(block);
        let partial: Vec<Vec<f64>> = (0..nblocks)
            .into_par_iter()
            .map(|b| {
                let fft = &plan.fft;
                let w = &plan.window;
                let mut buf = fft.make_input_vec();
                let mut out = fft.make_output_vec();
                let mut scratch = fft.make_scratch_vec();
                let mut acc = vec![0.0; nf];
                for s in b * block..((b + 1) * block).min(nseg) {
                    let seg = &x[s * step..s * step + l];
                    buf.copy_from_slice(seg);
                    detrend_in_place(&mut buf, cfg.detrend);
                    for (v, wi) in buf.iter_mut().zip(w) {
                        *v *= wi;
                    }
                    // Lengths match by construction: the plan made the buffers.
                    if fft
                        .process_with_scratch(&mut buf, &mut out, &mut scratch)
                        .is_err()
                    {
                        continue;
                    }
                    for (a, c) in acc.iter_mut().zip(&out) {
                        *a += c.norm_sqr();
                    }
                }
                acc
            })
            .collect();
        let mut psd = vec![0.0; nf];
        for p in &partial {
            for (a, v) in psd.iter_mut().zip(p) {
                *a += v;
            }
        }
        let sums = WindowSums::of(&plan.window);
        let scale = match cfg.scaling {
            Scaling::Density => 1.0 / (fs * sums.s2),
            Scaling::Spectrum => 1.0 / (sums.s1 * sums.s1),
        } / nseg as f64;
        for (i, p) in psd.iter_mut().enumerate() {
            let one_sided = if i == 0 || (l.is_multiple_of(2) && i == nf - 1) {
                1.0
            } else {
                2.0
            };
            *p *= scale * one_sided;
        }
        let keff = effective_averages(&plan.window, step, nseg);
        let df = fs / l as f64;
        Ok(Spectrum {
            f: (0..nf).map(|i| i as f64 * df).collect(),
            psd,
            averages: vec![nseg; nf],
            eff_averages: vec![keff; nf],
            resolution_hz: vec![df; nf],
            segment_len: vec![l; nf],
            enbw_bins: sums.enbw_bins(),
            sample_rate_hz: fs,
            window: cfg.window,
            detrend: cfg.detrend,
            overlap: noverlap as f64 / l as f64,
            scaling: cfg.scaling,
            method: Method::Welch,
        })
    }
}

/// Welch averaged-periodogram estimate of the one-sided PSD of `x` sampled at `fs` Hz.
///
/// Identical to `scipy.signal.welch(x, fs, window, nperseg, noverlap, detrend,
/// scaling=...)` (periodic windows, mean averaging, no padding: trailing samples that do
/// not fill a segment are dropped). Frequencies run from 0 to `fs/2` in steps of
/// `fs/nperseg`. Errors ([`Error::Input`]) for an empty series, NaN or infinite samples,
/// fewer samples than one segment or a bad overlap.
pub fn welch(x: &[f64], fs: f64, cfg: &WelchConfig) -> Result<Spectrum> {
    WelchPlanner::new().welch(x, fs, cfg)
}

/// Removes the mean or the least-squares line from `v`.
pub(crate) fn detrend_in_place(v: &mut [f64], d: Detrend) {
    let n = v.len() as f64;
    match d {
        Detrend::None => {}
        Detrend::Mean => {
            let m = v.iter().sum::<f64>() / n;
            for x in v.iter_mut() {
                *x -= m;
            }
        }
        Detrend::Linear => {
            let c = (n - 1.0) / 2.0;
            let mut sx = 0.0;
            let mut stx = 0.0;
            let mut stt = 0.0;
            for (i, x) in v.iter().enumerate() {
                let t = i as f64 - c;
                sx += x;
                stx += t * x;
                stt += t * t;
            }
            let a = sx / n;
            let b = if stt > 0.0 { stx / stt } else { 0.0 };
            for (i, x) in v.iter_mut().enumerate() {
                *x -= a + b * (i as f64 - c);
            }
        }
    }
}
