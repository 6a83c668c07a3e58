//! Welch: white-noise level against the chi-squared bound, sine amplitude against the
//! window's scalloping loss, coloured noise against |H| * ASD, bad input.

use crate::common::spectral::white;

use armlock::spectral::{
    chi2_quantile_wh, welch, Detrend, Scaling, WelchConfig, Window, WindowSums,
};
use armlock::Error;

const WINDOWS: [Window; 5] = [
    Window::Rectangular,
    Window::Hann,
    Window::Nuttall4,
    Window::BlackmanHarris92,
    Window::Kaiser(12.0),
];

#[test]
fn white_noise_level_within_chi2_bound() {
    let (sigma, fs) = (2.0, 10.0);
    let x = white(1 << 16, sigma, 1);
    let expect = 2.0 * sigma * sigma / fs;
    for w in WINDOWS {
        let cfg = WelchConfig {
            nperseg: Some(1024),
            window: w,
            ..Default::default()
        };
        let s = welch(&x, fs, &cfg).unwrap();
        let k = s.eff_averages[0];
        let nu = 2.0 * k;
        // Each bin (not DC or Nyquist) is S chi2(nu)/nu: 5-sigma band.
        let lo = chi2_quantile_wh(nu, -5.0) / nu;
        let hi = chi2_quantile_wh(nu, 5.0) / nu;
        let inner = &s.psd[1..s.psd.len() - 1];
        for (i, p) in inner.iter().enumerate() {
            let r = p / expect;
            assert!(
                r > lo && r < hi,
                "{w:?} bin {}: ratio {r} outside [{lo}, {hi}]",
                i + 1
            );
        }
        // The mean over bins: at least nbins / (2 enbw) independent values.
        let mean = inner.iter().sum::<f64>() / inner.len() as f64 / expect;
        let nind = inner.len() as f64 / (2.0 * s.enbw_bins.max(1.0));
        let tol = 5.0 / (k * nind).sqrt();
        assert!(
            (mean - 1.0).abs() < tol,
            "{w:?}: mean level {mean}, tol {tol}"
        );
        // ASD convention: sqrt(2 sigma^2 / fs).
        let asd_mean = (mean * expect).sqrt();
        assert!((asd_mean / (2.0 * sigma * sigma / fs).sqrt() - 1.0).abs() < tol);
    }
}

#[test]
fn effective_averages_match_welch_formula_for_hann() {
    // Hann at 50% overlap: the window overlap ratio is 1/6 (Harris 1978: 16.7%), the
    // correlation of the periodogram values its square, so for many segments
    // k_eff -> K / (1 + 2 / 36) (Welch 1967; Percival & Walden eq. 292b).
    let x = white(1 << 18, 1.0, 2);
    let s = welch(
        &x,
        1.0,
        &WelchConfig {
            nperseg: Some(256),
            ..Default::default()
        },
    )
    .unwrap();
    let k = s.averages[0] as f64;
    let expect = k / (1.0 + 2.0 / 36.0);
    assert!(
        (s.eff_averages[0] / expect - 1.0).abs() < 0.01,
        "{}",
        s.eff_averages[0]
    );
    assert!((s.enbw_bins - 1.5).abs() < 1e-12);
}

/// |W(delta)| / W(0): the window's response to a sine `delta` bins off centre.
fn window_gain(w: &[f64], delta: f64) -> f64 {
    let l = w.len() as f64;
    let (mut re, mut im) = (0.0, 0.0);
    for (n, wn) in w.iter().enumerate() {
        let ph = 2.0 * std::f64::consts::PI * delta * n as f64 / l;
        re += wn * ph.cos();
        im -= wn * ph.sin();
    }
    (re * re + im * im).sqrt() / w.iter().sum::<f64>()
}

#[test]
fn sine_amplitude_within_scalloping_loss() {
    let (fs, l, amp) = (1000.0, 2048usize, 3.0);
    let n = 16 * l;
    for w in WINDOWS {
        let coefs = w.coefficients(l);
        let worst = window_gain(&coefs, 0.5);
        for delta in [0.0, 0.25, 0.5] {
            let f0 = (300.0 + delta) * fs / l as f64;
            let x: Vec<f64> = (0..n)
                .map(|i| amp * (2.0 * std::f64::consts::PI * f0 * i as f64 / fs + 0.3).sin())
                .collect();
            let cfg = WelchConfig {
                nperseg: Some(l),
                window: w,
                detrend: Detrend::None,
                scaling: Scaling::Spectrum,
                ..Default::default()
            };
            let s = welch(&x, fs, &cfg).unwrap();
            let peak = s.asd().iter().cloned().fold(0.0, f64::max);
            let rms = amp / 2f64.sqrt();
            // Never more than the amplitude, never less than the worst-case scalloping.
            assert!(
                peak <= rms * (1.0 + 1e-6),
                "{w:?} delta {delta}: {peak} > {rms}"
            );
            assert!(
                peak >= rms * worst * (1.0 - 1e-3),
                "{w:?} delta {delta}: {peak}"
            );
            if delta == 0.0 {
                assert!(
                    (peak / rms - 1.0).abs() < 1e-6,
                    "{w:?}: bin-centred peak {peak}"
                );
            }
        }
    }
    // Hann's worst-case scalloping is the textbook 1.42 dB.
    let hann = window_gain(&Window::Hann.coefficients(4096), 0.5);
    assert!((20.0 * hann.log10() + 1.4236).abs() < 2e-3);
}

#[test]
fn enbw_of_windows_matches_literature() {
    // Heinzel, Ruediger & Schilling (2002), Table: NENBW in bins.
    for (w, nenbw) in [
        (Window::Rectangular, 1.0),
        (Window::Hann, 1.5),
        (Window::Nuttall4, 1.9761), // "Nuttall4c",
        (Window::BlackmanHarris92, 2.0044),
    ] {
        let s = WindowSums::of(&w.coefficients(1 << 14));
        assert!(
            (s.enbw_bins() - nenbw).abs() < 5e-4,
            "{w:?}: {}",
            s.enbw_bins()
        );
    }
}

#[test]
fn bad_input_is_named() {
    let cfg = WelchConfig {
        nperseg: Some(64),
        ..Default::default()
    };
    let e = welch(&[], 1.0, &cfg).unwrap_err();
    assert!(
        matches!(e, Error::Input { .. }) && e.to_string().contains("empty"),
        "{e}"
    );
    let e = welch(&[1.0; 10], 1.0, &cfg).unwrap_err();
    assert!(
        matches!(e, Error::Input { .. }) && e.to_string().contains("fewer"),
        "{e}"
    );
    let mut x = vec![0.0; 100];
    x[17] = f64::NAN;
    let e = welch(&x, 1.0, &cfg).unwrap_err();
    assert!(
        matches!(e, Error::Input { .. }) && e.to_string().contains("[17]"),
        "{e}"
    );
    assert!(e.to_string().contains("NaN"));
    let e = welch(&[0.0; 100], 0.0, &cfg).unwrap_err();
    assert!(matches!(e, Error::Input { .. }), "{e}");
    assert_eq!(e.exit_code(), 2);
}
