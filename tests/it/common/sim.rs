//! Shared helpers of the sim tests: a sink keeping chosen channels, a Welch estimator
//! (independent of the spectral module), band averages, a sine fit.

use armlock::design::Design;
use armlock::sim::sink::{Frame, FrameSink};
use armlock::sim::{Model, SimConfig};
use num_complex::Complex64;
use std::f64::consts::PI;

/// The preset's configuration for `model`, `duration_s` seconds, seed 1.
pub fn preset(name: &str, model: Model, duration_s: f64) -> SimConfig {
    let d = Design::preset(name).expect("preset");
    SimConfig::from_design(&d, model, duration_s, 1).expect("config")
}

/// Keeps only the listed channels.
pub struct Keep {
    pub idx: Vec<usize>,
    pub data: Vec<Vec<f64>>,
}

impl Keep {
    pub fn new(idx: &[usize]) -> Self {
        Keep {
            idx: idx.to_vec(),
            data: vec![Vec::new(); idx.len()],
        }
    }
}

impl FrameSink for Keep {
    fn push(&mut self, f: &Frame) -> armlock::Result<()> {
        for (d, &i) in self.data.iter_mut().zip(&self.idx) {
            d.push(f[i]);
        }
        Ok(())
    }
}

/// Keeps the listed channels after the anti-alias decimator (for long high-rate runs whose
/// full-rate series would not fit in memory).
pub struct KeepDecimated {
    pub dec: armlock::filter::Decimator,
    st: armlock::filter::DecimatorState,
    pub keep: Keep,
}

impl KeepDecimated {
    pub fn new(idx: &[usize], fs_in: f64, fs_out: f64) -> Self {
        let dec = armlock::filter::Decimator::new(fs_in, fs_out).expect("decimator");
        let st = dec.state(8);
        KeepDecimated {
            dec,
            st,
            keep: Keep::new(idx),
        }
    }
}

impl FrameSink for KeepDecimated {
    fn push(&mut self, f: &Frame) -> armlock::Result<()> {
        if let Some(y) = self.dec.push(&mut self.st, f) {
            let y: Frame = y.try_into().expect("8 channels");
            self.keep.push(&y)?;
        }
        Ok(())
    }
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Window {
    Hann,
    /// 4-term Blackman-Harris (sidelobes below -92 dB): for steep spectra.
    BlackmanHarris,
}

/// One-sided PSD by Welch (50 % overlap, mean removed per segment): returns
/// `(frequencies, psd, number of averages)`.
pub fn welch(x: &[f64], fs: f64, nseg: usize, win: Window) -> (Vec<f64>, Vec<f64>, usize) {
    use realfft::RealFftPlanner;
    let fft = RealFftPlanner::<f64>::new().plan_fft_forward(nseg);
    let w: Vec<f64> = (0..nseg)
        .map(|i| {
            let t = 2.0 * PI * i as f64 / nseg as f64;
            match win {
                Window::Hann => 0.5 - 0.5 * t.cos(),
                Window::BlackmanHarris => {
                    0.35875 - 0.48829 * t.cos() + 0.14128 * (2.0 * t).cos()
                        - 0.01168 * (3.0 * t).cos()
                }
            }
        })
        .collect();
    let s2: f64 = w.iter().map(|v| v * v).sum();
    let mut psd = vec![0.0; nseg / 2 + 1];
    let mut buf = vec![0.0; nseg];
    let mut spec = fft.make_output_vec();
    let mut count = 0;
    let mut start = 0;
    while start + nseg <= x.len() {
        let seg = &x[start..start + nseg];
        let mean = seg.iter().sum::<f64>() / nseg as f64;
        for i in 0..nseg {
            buf[i] = (seg[i] - mean) * w[i];
        }
        fft.process(&mut buf, &mut spec).unwrap();
        for (p, c) in psd.iter_mut().zip(&spec) {
            *p += c.norm_sqr();
        }
        count += 1;
        start += nseg / 2;
    }
    let scale = 2.0 / (fs * s2 * count as f64);
    psd.iter_mut().for_each(|p| *p *= scale);
    let f = (0..=nseg / 2)
        .map(|i| i as f64 * fs / nseg as f64)
        .collect();
    (f, psd, count)
}

/// First difference (a pre-whitening filter; applied to both series of a ratio it cancels).
pub fn diff(x: &[f64]) -> Vec<f64> {
    x.windows(2).map(|w| w[1] - w[0]).collect()
}

/// Indices of the bins with `lo <= f < hi`.
pub fn bins(f: &[f64], lo: f64, hi: f64) -> Vec<usize> {
    (0..f.len()).filter(|&i| f[i] >= lo && f[i] < hi).collect()
}

/// Log-spaced band edges from `lo` to `hi`, `per_decade` bands per decade.
pub fn bands(lo: f64, hi: f64, per_decade: usize) -> Vec<(f64, f64)> {
    let n = ((hi / lo).log10() * per_decade as f64).round() as usize;
    let r = (hi / lo).powf(1.0 / n as f64);
    (0..n)
        .map(|i| (lo * r.powi(i as i32), lo * r.powi(i as i32 + 1)))
        .collect()
}

/// Complex amplitude `X` of `x[n] ~ Re(X exp(i 2 pi f n / fs))` over `x` (an integer
/// number of periods).
pub fn phasor(x: &[f64], fs: f64, f: f64) -> Complex64 {
    let w = 2.0 * PI * f / fs;
    let s: Complex64 = x
        .iter()
        .enumerate()
        .map(|(n, &v)| v * Complex64::from_polar(1.0, -w * n as f64))
        .sum();
    2.0 * s / x.len() as f64
}

pub fn db(x: f64) -> f64 {
    20.0 * x.log10()
}
