//! Doppler pulling: closed forms on synthetic inputs.

use crate::common::response::*;
use armlock::lti::Lti;
use armlock::response::{
    pulling_from_psd, pulling_from_series, pulling_from_series_detrended, Arm, Loop,
};
use std::f64::consts::PI;

#[test]
fn sine_series_gives_gain_times_amplitude_over_sqrt2() {
    let lp = Loop::arm_locking(grace_fo(), TAU);
    let dt = 0.1;
    let n = 1 << 16;
    // An integer number of cycles so that the FFT sees one bin (no leakage), plus an offset
    // that must be ignored.
    for cycles in [3usize, 40, 700, 20000] {
        let f0 = cycles as f64 / (n as f64 * dt);
        let a = 2.5e6;
        let x: Vec<f64> = (0..n)
            .map(|i| 1e8 + a * (2.0 * PI * f0 * i as f64 * dt + 0.3).sin())
            .collect();
        let got = pulling_from_series(&lp, dt, &x);
        let want = lp.controller_closed(f0).norm() * a / 2f64.sqrt();
        assert!(rel(got, want) < 1e-9, "f0 {f0}: {got} vs {want}");
    }
}

#[test]
fn two_sines_add_in_quadrature() {
    let lp = Loop::arm_locking(grace_fo(), TAU);
    let (dt, n) = (0.5, 4096);
    let (f1, f2) = (10.0 / (n as f64 * dt), 33.0 / (n as f64 * dt));
    let x: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 * dt;
            3.0 * (2.0 * PI * f1 * t).cos() + 7.0 * (2.0 * PI * f2 * t).sin()
        })
        .collect();
    let h1 = lp.controller_closed(f1).norm() * 3.0;
    let h2 = lp.controller_closed(f2).norm() * 7.0;
    let want = ((h1 * h1 + h2 * h2) / 2.0).sqrt();
    assert!(rel(pulling_from_series(&lp, dt, &x), want) < 1e-9);
}

#[test]
fn psd_integral_exact_on_power_laws() {
    // G = 1, T = 1: |G/(1+L)|^2 = 1/4. S = f^-2 on [1, 100]: integral 0.99, pulling sqrt(0.99/4).
    let lp = Loop::new(Lti::gain(1.0), Arm::Unity);
    let f: Vec<f64> = (0..=20).map(|i| 10f64.powf(i as f64 / 10.0)).collect();
    let s: Vec<f64> = f.iter().map(|f| f.powi(-2)).collect();
    let got = pulling_from_psd(&lp, &f, &s);
    assert!(rel(got, (0.99f64 / 4.0).sqrt()) < 1e-12, "{got}");
    // f^-1 (the a = -1 special case): integral ln 100.
    let s: Vec<f64> = f.iter().map(|f| 1.0 / f).collect();
    let got = pulling_from_psd(&lp, &f, &s);
    assert!(rel(got, (100f64.ln() / 4.0).sqrt()) < 1e-12, "{got}");
}

#[test]
fn psd_and_series_agree_on_white_noise() {
    // A white sequence with variance sigma^2 at rate fs has one-sided PSD 2 sigma^2 / fs.
    // Through G/(1+L) the series' pulling must match the PSD integral to within the
    // statistics of the (seeded) sample.
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    // A broad response (first-order low-pass to 110 Hz) so that many bins contribute.
    let lp = Loop::new(zpk_hz(2.0 * PI * 100.0, &[], &[10.0]), Arm::Unity);
    let (dt, n) = (1e-3, 1 << 16);
    let sigma = 1.0;
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
    let nd = Normal::new(0.0, sigma).unwrap();
    let x: Vec<f64> = (0..n).map(|_| nd.sample(&mut rng)).collect();
    let fs = 1.0 / dt;
    let f: Vec<f64> = (1..=(n / 2)).map(|k| k as f64 / (n as f64 * dt)).collect();
    let psd = vec![2.0 * sigma * sigma / fs; f.len()];
    let a = pulling_from_psd(&lp, &f, &psd);
    let b = pulling_from_series(&lp, dt, &x);
    // The series' power is sum_k |H_k|^2 |X_k|^2 with |X_k|^2 independent exponentials:
    // its relative standard deviation is 1/sqrt(n_eff), n_eff = (sum h)^2 / sum h^2 with
    // h_k = |H(f_k)|^2 . 4 sigma on the
    // power is 2 sigma on its square root; the PSD integral sees the same bins.
    let h: Vec<f64> = f
        .iter()
        .map(|&f| lp.controller_closed(f).norm_sqr())
        .collect();
    let n_eff = h.iter().sum::<f64>().powi(2) / h.iter().map(|v| v * v).sum::<f64>();
    let tol = 2.0 / n_eff.sqrt();
    assert!(n_eff > 1000.0, "{n_eff}");
    assert!(rel(b, a) < tol, "{a} vs {b}, n_eff {n_eff}");
}

#[test]
fn detrended_series_ignores_a_ramp() {
    // A cosine symmetric about the midpoint has equal end samples, so the line through the
    // ends of cosine + ramp is exactly the ramp (plus a constant): the detrended estimate
    // must equal the cosine's closed form, while the plain one sees the wrap-around step.
    let lp = Loop::arm_locking(grace_fo(), TAU);
    let (dt, n) = (0.1, 1usize << 15);
    let f0 = 1000.0 / (n as f64 * dt); // 0.3 Hz
    let a = 1e6;
    let mid = (n - 1) as f64 / 2.0;
    let x: Vec<f64> = (0..n)
        .map(|i| a * (2.0 * PI * f0 * (i as f64 - mid) * dt).cos() + 3e6 * i as f64 / n as f64)
        .collect();
    let want = lp.controller_closed(f0).norm() * a / 2f64.sqrt();
    assert!(rel(pulling_from_series_detrended(&lp, dt, &x), want) < 1e-9);
    assert!(pulling_from_series(&lp, dt, &x) > 2.0 * want);
}
