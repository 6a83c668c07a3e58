//! Shared helpers of the sim tests: the MODEL.md section 2 controllers written out
//! independently of the design module, and a small Welch estimator.
#![allow(dead_code)]

use armlock::lti::Lti;
use num_complex::Complex64;
use std::f64::consts::PI;

/// Hz-convention zpk stage `k prod(s + 2 pi z) / prod(s + 2 pi p)`.
pub fn stage(k: f64, zeros_hz: &[f64], poles_hz: &[f64]) -> Lti {
    let r = |v: &[f64]| {
        v.iter()
            .map(|&x| Complex64::new(-2.0 * PI * x, 0.0))
            .collect()
    };
    Lti::Zpk {
        k,
        zeros: r(zeros_hz),
        poles: r(poles_hz),
    }
}

/// `G_m` of MODEL.md section 2 with stage 1's first pole at `g1_pole_hz` (0.7 for
/// `grace-fo`, 0.07 for `table2`), with or without stage 3.
pub fn controller(g1_pole_hz: f64, with_stage3: bool) -> Lti {
    let g1 = stage(1.0, &[0.1, 100.0], &[g1_pole_hz, 3.0]);
    let g2 = stage(251.0, &[], &[1.0]);
    let ks = [
        99.0, 147.0, 218.0, 323.0, 480.0, 713.0, 1.06e3, 1.57e3, 2.33e3,
    ];
    let ps = [
        50.0, 105.0, 221.0, 463.0, 972.0, 2.04e3, 4.29e3, 9.01e3, 1.89e4,
    ];
    let mut branches = vec![g2];
    if with_stage3 {
        branches.extend(ks.iter().zip(ps).map(|(&k, p)| stage(k, &[], &[p])));
    }
    let g23 = if branches.len() == 1 {
        branches.pop().unwrap()
    } else {
        Lti::Sum(branches)
    };
    Lti::Product(vec![
        Lti::gain(3.0),
        g1.clone(),
        g1,
        g23,
        stage(1.0, &[], &[3e-3, 3e-3]),
        stage(1.0, &[0.0], &[]),
        stage(1.0, &[0.0], &[]),
    ])
}

pub fn grace_fo() -> Lti {
    controller(0.7, true)
}
pub fn grace_fo_econ() -> Lti {
    controller(0.7, false)
}

/// One-sided PSD by Welch (Hann, 50 % overlap, mean removed per segment): returns
/// `(frequencies, psd, number of averages)`.
pub fn welch(x: &[f64], fs: f64, nseg: usize) -> (Vec<f64>, Vec<f64>, usize) {
    use realfft::RealFftPlanner;
    let fft = RealFftPlanner::<f64>::new().plan_fft_forward(nseg);
    let w: Vec<f64> = (0..nseg)
        .map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / nseg as f64).cos())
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

/// Mean of `psd` over the bins with `lo <= f < hi` (with the bin count).
pub fn band(f: &[f64], psd: &[f64], lo: f64, hi: f64) -> (f64, usize) {
    let v: Vec<f64> = f
        .iter()
        .zip(psd)
        .filter(|(&ff, _)| ff >= lo && ff < hi)
        .map(|(_, &p)| p)
        .collect();
    (v.iter().sum::<f64>() / v.len() as f64, v.len())
}
