//! Windowed-sinc FIR design: the Kaiser low-pass of the decimators and the Bartlett low-pass
//! of the Doppler chain ([`Fir`]).

use std::f64::consts::PI;

/// Kaiser's `beta` for a stopband attenuation of `a_db` dB.
pub fn kaiser_beta(a_db: f64) -> f64 {
    if a_db > 50.0 {
        0.1102 * (a_db - 8.7)
    } else if a_db >= 21.0 {
        0.5842 * (a_db - 21.0).powf(0.4) + 0.07886 * (a_db - 21.0)
    } else {
        0.0
    }
}

/// Kaiser's estimate of the number of taps for attenuation `a_db` and a transition of
/// `transition` (as a fraction of the sample rate), rounded up to an odd number so the filter
/// has an integer delay.
pub fn kaiser_order(a_db: f64, transition: f64) -> usize {
    let n = ((a_db - 7.95) / (2.285 * 2.0 * PI * transition))
        .ceil()
        .max(0.0) as usize
        + 1;
    n | 1
}

/// Above this argument `I0` switches from its power series to the asymptotic expansion: the
/// series' terms grow to `e^x` before they shrink (and overflow past x = 713, where the loop
/// used to run forever), while the expansion's smallest term here is below `e^-100`.
const I0_SERIES_MAX: f64 = 50.0;

/// Modified Bessel function of the first kind, order 0, for any `x` (even; `inf` beyond
/// about 713, where `I0` overflows). Power series up to |x| = 50, asymptotic expansion above.
///
/// ```
/// use armlock::filter::bessel_i0;
/// assert_eq!(bessel_i0(0.0), 1.0);
/// assert!((bessel_i0(1.0) / 1.2660658777520082 - 1.0).abs() < 1e-15);
/// ```
pub fn bessel_i0(x: f64) -> f64 {
    let x = x.abs();
    if x.is_nan() || x == f64::INFINITY {
        return x;
    }
    if x <= I0_SERIES_MAX {
        i0_series(x)
    } else {
        i0e_asymptotic(x) * x.exp()
    }
}

/// The exponentially scaled `I0`: `exp(-|x|) I0(x)`, finite for every finite `x` (0 at
/// infinity), so ratios of `I0` at huge arguments need no overflow.
pub fn bessel_i0e(x: f64) -> f64 {
    let x = x.abs();
    if x.is_nan() {
        return x;
    }
    if x == f64::INFINITY {
        return 0.0;
    }
    if x <= I0_SERIES_MAX {
        i0_series(x) * (-x).exp()
    } else {
        i0e_asymptotic(x)
    }
}

/// `sum (x^2/4)^k / k!^2`, all terms positive (no cancellation), stopped at 1e-17 relative.
fn i0_series(x: f64) -> f64 {
    let q = 0.25 * x * x;
    let mut term = 1.0;
    let mut sum = 1.0;
    let mut k = 1.0;
    loop {
        term *= q / (k * k);
        sum += term;
        if term < sum * 1e-17 {
            break;
        }
        k += 1.0;
    }
    sum
}

/// `exp(-x) I0(x) ~ (2 pi x)^-1/2 sum_k ((2k-1)!!)^2 / (k! (8x)^k)` (Abramowitz & Stegun
/// 9.7.1), for `x > I0_SERIES_MAX`: stopped at 1e-17 relative, long before the terms of this
/// divergent series turn (near k = 2x).
fn i0e_asymptotic(x: f64) -> f64 {
    let mut term = 1.0;
    let mut sum = 1.0;
    let mut k = 1.0;
    while term > sum * 1e-17 && k < 2.0 * x {
        let odd = 2.0 * k - 1.0;
        term *= odd * odd / (8.0 * x * k);
        sum += term;
        k += 1.0;
    }
    sum / (2.0 * std::f64::consts::PI * x).sqrt()
}

/// The Kaiser taper `I0(beta sqrt(1 - r^2)) / I0(beta)` for `r` in [-1, 1], with `I0(beta)`
/// computed once. Up to beta = 50 it is the plain ratio; above, the ratio of exp-scaled values
/// times `exp(a - beta)`, so any finite beta gives a finite window (no `inf / inf`).
#[derive(Debug, Clone, Copy)]
pub struct KaiserTaper {
    beta: f64,
    den: f64,
    scaled: bool,
}

impl KaiserTaper {
    /// The taper of shape `beta` (>= 0).
    pub fn new(beta: f64) -> Self {
        let scaled = beta > I0_SERIES_MAX;
        let den = if scaled {
            bessel_i0e(beta)
        } else {
            bessel_i0(beta)
        };
        KaiserTaper { beta, den, scaled }
    }

    /// The taper at `r` (the position from the centre, -1 and 1 the end points).
    #[inline]
    pub fn at(&self, r: f64) -> f64 {
        let a = self.beta * (1.0 - r * r).max(0.0).sqrt();
        if self.scaled {
            bessel_i0e(a) / self.den * (a - self.beta).exp()
        } else {
            bessel_i0(a) / self.den
        }
    }
}

/// A linear-phase low-pass with `taps` coefficients, cutoff `cutoff` (fraction of the sample
/// rate, the -6 dB point) and Kaiser window `beta`, normalised to unit DC gain.
pub fn kaiser_lowpass(taps: usize, cutoff: f64, beta: f64) -> Vec<f64> {
    if taps == 0 {
        return vec![];
    }
    let c = (taps - 1) as f64 / 2.0;
    let taper = KaiserTaper::new(beta);
    let mut h: Vec<f64> = (0..taps)
        .map(|n| {
            let t = n as f64 - c;
            let sinc = if t == 0.0 {
                2.0 * cutoff
            } else {
                (2.0 * PI * cutoff * t).sin() / (PI * t)
            };
            let r = if c > 0.0 { t / c } else { 0.0 };
            let w = taper.at(r);
            sinc * w
        })
        .collect();
    let s: f64 = h.iter().sum();
    for v in &mut h {
        *v /= s;
    }
    h
}

/// `|sum h[n] exp(-i 2 pi f n)|` for `f` a fraction of the sample rate.
pub(crate) fn fir_gain(h: &[f64], f: f64) -> f64 {
    let th = 2.0 * PI * f;
    let step = num_complex::Complex64::new(th.cos(), -th.sin());
    let mut z = num_complex::Complex64::new(1.0, 0.0);
    let mut acc = num_complex::Complex64::new(0.0, 0.0);
    for (n, &v) in h.iter().enumerate() {
        // Renormalise the phasor now and then so rounding cannot build up.
        if n % 64 == 63 {
            let a = th * n as f64;
            z = num_complex::Complex64::new(a.cos(), -a.sin());
        }
        acc += v * z;
        z *= step;
    }
    acc.norm()
}

/// A linear-phase FIR low-pass: a Bartlett-windowed sinc, DC gain 1.
#[derive(Debug, Clone, PartialEq)]
pub struct Fir {
    /// Coefficients (symmetric).
    pub taps: Vec<f64>,
    /// Sample rate (Hz).
    pub sample_rate_hz: f64,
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
            sample_rate_hz: fs,
            cutoff_hz: fd,
        }
    }

    /// Group delay (samples): `(taps - 1) / 2`.
    pub fn delay_samples(&self) -> f64 {
        (self.taps.len() as f64 - 1.0) / 2.0
    }

    /// Complex response at `f` Hz (from the coefficients, delay included).
    pub fn response(&self, f: f64) -> num_complex::Complex64 {
        let w = -2.0 * std::f64::consts::PI * f / self.sample_rate_hz;
        self.taps
            .iter()
            .enumerate()
            .map(|(k, &h)| num_complex::Complex64::from_polar(h, w * k as f64))
            .sum()
    }

    /// Zero-phase amplitude at `f` Hz (the response with the group delay removed; real for a
    /// symmetric filter, may be negative in the stop band).
    pub fn amplitude(&self, f: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI * f / self.sample_rate_hz;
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
