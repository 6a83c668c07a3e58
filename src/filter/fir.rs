//! Kaiser-windowed-sinc FIR design.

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

/// Modified Bessel function of the first kind, order 0 (power series; converges for all x).
fn bessel_i0(x: f64) -> f64 {
    let q = x * x / 4.0;
    let mut term = 1.0;
    let mut sum = 1.0;
    let mut k = 1.0;
    while term > 1e-17 * sum {
        term *= q / (k * k);
        sum += term;
        k += 1.0;
    }
    sum
}

/// A linear-phase low-pass with `taps` coefficients, cutoff `cutoff` (fraction of the sample
/// rate, the -6 dB point) and Kaiser window `beta`, normalised to unit DC gain.
pub fn kaiser_lowpass(taps: usize, cutoff: f64, beta: f64) -> Vec<f64> {
    if taps == 0 {
        return vec![];
    }
    let c = (taps - 1) as f64 / 2.0;
    let i0b = bessel_i0(beta);
    let mut h: Vec<f64> = (0..taps)
        .map(|n| {
            let t = n as f64 - c;
            let sinc = if t == 0.0 {
                2.0 * cutoff
            } else {
                (2.0 * PI * cutoff * t).sin() / (PI * t)
            };
            let r = if c > 0.0 { t / c } else { 0.0 };
            let w = bessel_i0(beta * (1.0 - r * r).max(0.0).sqrt()) / i0b;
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
