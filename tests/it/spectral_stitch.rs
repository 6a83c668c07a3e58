//! Multi-rate stitching of two runs of the same white process at 10 Hz and 1 kHz.

use crate::common::spectral::white;

use armlock::spectral::{chi2_quantile_wh, lpsd, stitch, LpsdConfig, StitchConfig};

#[test]
fn two_rates_join_at_a_seam_inside_both_bands() {
    let asd = 1e-3; // unit/sqrt(Hz), the same process seen at two rates
    let (fs_slow, fs_fast) = (10.0, 1000.0);
    let slow = white(50_000, asd * (fs_slow / 2.0f64).sqrt(), 1); // 5000 s
    let fast = white(50_000, asd * (fs_fast / 2.0f64).sqrt(), 2); // 50 s
    let cfg = LpsdConfig {
        jdes: 200,
        kdes: 20,
        ..Default::default()
    };
    let a = lpsd(&fast, fs_fast, &cfg).unwrap();
    let b = lpsd(&slow, fs_slow, &cfg).unwrap();
    let st = StitchConfig::default();
    let s = stitch(&[a, b], &st).unwrap();
    assert_eq!(s.seams.len(), 1);
    let seam = s.seams[0];
    assert_eq!((seam.from, seam.to), (1, 0));
    // Inside both valid bands.
    assert!(seam.f_hz >= s.bands[0].lo_hz && seam.f_hz <= s.bands[1].hi_hz);
    assert!(s.f.windows(2).all(|w| w[1] > w[0]));
    for i in 0..s.f.len() {
        assert_eq!(s.source[i], if s.f[i] < seam.f_hz { 1 } else { 0 });
        let nu = 2.0 * s.eff_averages[i];
        let r = s.psd[i] / (asd * asd);
        assert!(
            r > chi2_quantile_wh(nu, -5.0) / nu && r < chi2_quantile_wh(nu, 5.0) / nu,
            "f {}: ratio {r}",
            s.f[i]
        );
    }
    // Covers from 4x the slow run's lowest frequency to 0.8 of the fast run's Nyquist.
    assert!((s.f[0] / (4.0 * fs_slow / 50_000.0)) < 1.2);
    assert!(*s.f.last().unwrap() > 0.75 * fs_fast / 2.0);
}

#[test]
fn a_gap_between_bands_is_an_error() {
    let cfg = LpsdConfig {
        jdes: 50,
        kdes: 10,
        ..Default::default()
    };
    let a = lpsd(&white(2000, 1.0, 3), 1e4, &cfg).unwrap(); // valid from 20 Hz
    let b = lpsd(&white(2000, 1.0, 4), 1.0, &cfg).unwrap(); // valid to 0.4 Hz
    let e = stitch(&[a, b], &StitchConfig::default()).unwrap_err();
    assert!(e.to_string().contains("gap"), "{e}");
    assert!(stitch(&[], &StitchConfig::default()).is_err());
}
