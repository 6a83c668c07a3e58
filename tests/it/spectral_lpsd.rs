//! LPSD and Welch on noise of known spectrum: white noise, random walk (1/f ASD) and
//! double integration (f^-2 ASD) over four decades; the rectangular window's leakage.

use crate::common::spectral::white;

use armlock::spectral::{
    chi2_quantile_wh, lpsd, welch, Detrend, LpsdConfig, Spectrum, WelchConfig, Window,
};

fn integrate(x: &[f64]) -> Vec<f64> {
    let mut s = 0.0;
    x.iter()
        .map(|v| {
            s += v;
            s
        })
        .collect()
}

/// |H|^2 of `order` discrete integrations y[n] = y[n-1] + x[n]: 1 / (2 sin(pi f/fs))^(2 order).
fn integrator_gain2(f: f64, fs: f64, order: i32) -> f64 {
    (2.0 * (std::f64::consts::PI * f / fs).sin()).powi(-2 * order)
}

/// Checks every selected bin against `truth` within a 5-sigma chi-squared band of its
/// equivalent averages, widened by `bias` for the window's smoothing of a steep spectrum.
/// Returns the number of bins outside and the largest ratio estimate/truth.
fn check(
    s: &Spectrum,
    truth: impl Fn(f64) -> f64,
    sel: impl Fn(usize) -> bool,
    bias: impl Fn(usize) -> f64,
) -> (usize, usize, f64) {
    let (mut bad, mut n, mut worst) = (0, 0, 0.0f64);
    for i in 0..s.len() {
        if !sel(i) {
            continue;
        }
        n += 1;
        let nu = 2.0 * s.eff_averages[i];
        let bias = bias(i);
        let lo = chi2_quantile_wh(nu, -5.0) / nu * (1.0 - bias);
        let hi = chi2_quantile_wh(nu, 5.0) / nu * (1.0 + bias);
        let r = s.psd[i] / truth(s.f[i]);
        worst = worst.max(r);
        if !(r > lo && r < hi) {
            if std::env::var("SPECTRAL_DEBUG").is_ok() {
                eprintln!("bin {i} f {} ratio {r} band [{lo}, {hi}]", s.f[i]);
            }
            bad += 1;
        }
    }
    (bad, n, worst)
}

#[test]
fn lpsd_white_noise_level_and_per_bin_uncertainty() {
    let (sigma, fs) = (0.3, 200.0);
    let x = white(1 << 17, sigma, 11);
    let s = lpsd(
        &x,
        fs,
        &LpsdConfig {
            jdes: 300,
            kdes: 50,
            ..Default::default()
        },
    )
    .unwrap();
    let level = 2.0 * sigma * sigma / fs;
    let (bad, n, _) = check(&s, |_| level, |i| s.averages[i] >= 2, |_| 0.0);
    assert!(n > 100, "{n} bins");
    assert_eq!(
        bad, 0,
        "{bad} of {n} bins outside the 5-sigma chi-squared band"
    );
    // Per-bin averages grow with frequency and reach Kdes above the knee.
    assert!(s.averages.windows(2).filter(|w| w[1] + 1 < w[0]).count() == 0);
    assert!(*s.averages.last().unwrap() > 1000);
    let (lo, hi) = s.asd_band(1.0);
    let asd = s.asd();
    for i in 0..s.len() {
        assert!(lo[i] < asd[i] && asd[i] < hi[i]);
    }
}

#[test]
fn lpsd_follows_random_walk_and_double_integration_over_four_decades() {
    let fs = 1.0;
    let e = white(1 << 19, 1.0, 5);
    let s_e = 2.0 / fs;
    for order in [1, 2] {
        let mut y = e.clone();
        for _ in 0..order {
            y = integrate(&y);
        }
        // Linear detrending: a random walk's trend within a segment would leak.
        let cfg = LpsdConfig {
            jdes: 400,
            kdes: 30,
            detrend: Detrend::Linear,
            ..Default::default()
        };
        let s = lpsd(&y, fs, &cfg).unwrap();
        // The window smooths a power law f^-a over its kernel |W|^2 (second moment 1/3
        // bin^2 for Hann): relative bias a(a+1)/2 * (1/3) / m^2 at bin number m; allow
        // twice that. Bins at least 6 resolutions up and below 0.4 fs.
        let m = |i: usize| s.f[i] / s.resolution_hz[i];
        let a = 2.0 * order as f64;
        let bias = |i: usize| 2.0 * a * (a + 1.0) / 6.0 / (m(i) * m(i));
        let sel = |i: usize| m(i) >= 6.0 && s.f[i] < 0.4 * fs;
        let fsel: Vec<f64> = (0..s.len()).filter(|&i| sel(i)).map(|i| s.f[i]).collect();
        let decades = (fsel.last().unwrap() / fsel[0]).log10();
        assert!(decades >= 4.0, "only {decades} decades");
        let truth = |f: f64| s_e * integrator_gain2(f, fs, order);
        let (bad, n, _) = check(&s, truth, sel, bias);
        assert_eq!(bad, 0, "order {order}: {bad} of {n} bins outside");
    }
}

#[test]
fn rectangular_window_leaks_above_a_steep_spectrum_hann_does_not() {
    // Double integration: ASD ~ f^-2 (PSD f^-4). The rectangular window's side lobes fall
    // as f^-2 in power, so at high frequency the estimate is leakage from the low
    // frequencies, far above the truth; Hann's fall as f^-6 and stay below.
    let fs = 10.0;
    let y = integrate(&integrate(&white(1 << 18, 1.0, 9)));
    let truth = |f: f64| 2.0 / fs * integrator_gain2(f, fs, 2);
    let sel = |i: usize| (16..1900).contains(&i);
    let run = |w: Window| {
        let cfg = WelchConfig {
            nperseg: Some(4096),
            window: w,
            // The record's random-walk trends would leak through any window: remove them.
            detrend: Detrend::Linear,
            ..Default::default()
        };
        welch(&y, fs, &cfg).unwrap()
    };
    let hann = run(Window::Hann);
    // Bias of Hann's smoothing of f^-4 at bin m: 2 * 20/6 / m^2 (see above).
    let bias = |i: usize| 2.0 * 20.0 / 6.0 / (i * i) as f64;
    let (bad, n, _) = check(&hann, truth, sel, bias);
    assert_eq!(bad, 0, "Hann: {bad} of {n} bins outside");
    let rect = run(Window::Rectangular);
    let (bad, n, worst) = check(&rect, truth, sel, bias);
    assert!(bad > n / 2, "rectangular: only {bad} of {n} bins outside");
    assert!(worst > 100.0, "rectangular leakage only {worst}x the truth");
}

#[test]
fn lpsd_bad_input() {
    let cfg = LpsdConfig::default();
    let e = lpsd(&[], 1.0, &cfg).unwrap_err();
    assert!(e.to_string().contains("empty"), "{e}");
    let e = lpsd(&[1.0; 8], 1.0, &cfg).unwrap_err();
    assert!(e.to_string().contains("fewer"), "{e}");
    let mut x = vec![1.0; 1000];
    x[999] = f64::INFINITY;
    let e = lpsd(&x, 1.0, &cfg).unwrap_err();
    assert!(e.to_string().contains("[999]"), "{e}");
    assert_eq!(e.exit_code(), 2);
}
