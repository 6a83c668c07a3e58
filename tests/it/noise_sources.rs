//! Noise sources: streams, reproducibility, independence, and power-law ASDs.

use armlock::noise::{gaussian, stream_rng, PowerLawNoise, Xoshiro256PlusPlus};
use rand::{Rng, SeedableRng};
use realfft::RealFftPlanner;
use std::f64::consts::PI;

#[test]
fn streams_are_jumps_of_one_splitmix_seeded_generator() {
    let mut r = Xoshiro256PlusPlus::seed_from_u64(42);
    for k in 0..4u64 {
        let mut a = stream_rng(42, k);
        let mut b = r.clone();
        for _ in 0..8 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
        r.jump();
    }
}

#[test]
fn same_seed_same_bits_different_stream_different_numbers() {
    let src = PowerLawNoise::new(40e3, -1, 100e3).unwrap();
    let run = |seed, stream| {
        let mut st = src.state(stream_rng(seed, stream));
        (0..10_000)
            .map(|_| src.sample(&mut st).to_bits())
            .collect::<Vec<u64>>()
    };
    assert_eq!(run(9, 2), run(9, 2));
    assert_ne!(run(9, 2), run(9, 3));
    assert_ne!(run(9, 2), run(10, 2));
    let (a, b) = (run(9, 2), run(9, 3));
    assert!(a.iter().zip(&b).all(|(x, y)| x != y));
}

#[test]
fn streams_of_one_seed_are_uncorrelated() {
    let n = 1_000_000;
    for (s1, s2) in [(0u64, 1u64), (1, 2), (0, 7)] {
        let (mut a, mut b) = (stream_rng(5, s1), stream_rng(5, s2));
        let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let (x, y) = (gaussian(&mut a), gaussian(&mut b));
            sab += x * y;
            saa += x * x;
            sbb += y * y;
        }
        let r = sab / (saa * sbb).sqrt();
        // r ~ N(0, 1/n) for independent streams: 5 sigma
        assert!(
            r.abs() < 5.0 / (n as f64).sqrt(),
            "streams {s1},{s2}: r = {r}"
        );
        // and each is unit variance (chi-squared with n dof: sd sqrt(2/n))
        assert!((saa / n as f64 - 1.0).abs() < 5.0 * (2.0 / n as f64).sqrt());
    }
}

/// Averaged one-sided PSD by non-overlapping Hann-windowed segments, linearly detrended if
/// `detrend` (for the random walks; for blue spectra a least-squares line would pick up
/// high-frequency noise through the unwindowed ramp and leak it into the lowest bins).
fn psd(x: &[f64], nseg: usize, fs: f64, detrend: bool) -> Vec<f64> {
    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(nseg);
    let w: Vec<f64> = (0..nseg)
        .map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / nseg as f64).cos())
        .collect();
    let s2: f64 = w.iter().map(|v| v * v).sum();
    let mut acc = vec![0.0; nseg / 2 + 1];
    let mut buf = vec![0.0; nseg];
    let mut spec = fft.make_output_vec();
    let k = x.len() / nseg;
    for seg in x.chunks_exact(nseg) {
        // least-squares line through the segment
        let n = nseg as f64;
        let tm = (n - 1.0) / 2.0;
        let ym = seg.iter().sum::<f64>() / n;
        let (mut sty, mut stt) = (0.0, 0.0);
        for (i, v) in seg.iter().enumerate() {
            let t = i as f64 - tm;
            sty += t * (v - ym);
            stt += t * t;
        }
        let slope = if detrend { sty / stt } else { 0.0 };
        for (i, (b, v)) in buf.iter_mut().zip(seg).enumerate() {
            *b = (v - ym - slope * (i as f64 - tm)) * w[i];
        }
        fft.process(&mut buf, &mut spec).unwrap();
        for (a, c) in acc.iter_mut().zip(&spec) {
            *a += 2.0 * c.norm_sqr() / (fs * s2);
        }
    }
    acc.iter().map(|v| v / k as f64).collect()
}

#[test]
fn power_law_asds_match_their_specification_over_four_decades() {
    let fs = 100e3;
    let nseg = 1 << 18; // 0.38 Hz bins
    let kseg = 16;
    for (asd, e, stream) in [
        (1.0, -2, 0u64),
        (40e3, -1, 1), // free-running laser, docs/model.md section 4
        (3.0, 0, 2),
        (43e-6, 1, 3), // phasemeter shot noise
        (1e-6, 2, 4),
    ] {
        let src = PowerLawNoise::new(asd, e, fs).unwrap();
        // One draw at a time (the GRACE-FO models) and in blocks of 128 from four lanes
        // (the two-arm model): different numbers, one law.
        let mut st = src.state(stream_rng(2026, stream));
        let one: Vec<f64> = (0..nseg * kseg).map(|_| src.sample(&mut st)).collect();
        let mut bst = src.block_state(stream_rng(2026, stream));
        let mut blocks = vec![0.0; nseg * kseg];
        for b in blocks.chunks_mut(128) {
            src.fill_block(&mut bst, b);
        }
        assert_ne!(one[..8], blocks[..8]);
        for (how, x) in [("one at a time", one), ("in blocks", blocks)] {
            check_bands(&src, &x, nseg, kseg, fs, e, how);
        }
        // The discrete ASD is the power law itself within 1% per order below 0.078 fs.
        for f in [1.0, 100.0, 7.8e3] {
            let dev = src.discrete_asd_hz(f) / src.asd_hz(f) - 1.0;
            assert!(dev.abs() <= 1.0102f64.powi(e.abs()) - 1.0, "{f}: {dev}");
        }
    }
}

/// The PSD of `x` against the generator's exact discrete ASD, in octave bands from 3 Hz to
/// Nyquist, each within 5 sigma of the estimate's chi-square spread.
fn check_bands(
    src: &PowerLawNoise,
    x: &[f64],
    nseg: usize,
    kseg: usize,
    fs: f64,
    e: i32,
    how: &str,
) {
    let p = psd(x, nseg, fs, e < 0);
    let df = fs / nseg as f64;
    // octave bands from bin 8 (3 Hz) to Nyquist: 4.2 decades
    let mut lo = 8usize;
    let mut bands = 0;
    while lo < nseg / 2 {
        let hi = (2 * lo).min(nseg / 2);
        let ratio: f64 = (lo..hi)
            .map(|k| p[k] / src.discrete_asd_hz(k as f64 * df).powi(2))
            .sum::<f64>()
            / (hi - lo) as f64;
        // Each bin is chi^2 with 2 kseg dof; Hann neighbours are correlated, so count
        // half the bins as independent: sd = 1/sqrt(kseg (hi - lo) / 2). 5 sigma, plus
        // 10% for window leakage on the steepest spectra in the lowest band.
        let sd = 1.0 / ((kseg * (hi - lo)) as f64 / 2.0).sqrt();
        let tol = 5.0 * sd + if lo == 8 { 0.1 } else { 0.0 };
        assert!(
            (ratio - 1.0).abs() < tol,
            "exponent {e}, {how}: band [{:.1}, {:.1}) Hz: PSD ratio {ratio:.4} (tol {tol:.4})",
            lo as f64 * df,
            hi as f64 * df
        );
        lo = hi;
        bands += 1;
    }
    assert!(bands >= 13);
}

#[test]
fn random_walk_increments_have_the_wiener_variance() {
    // A random walk of ASD A/f has increments of variance (2 pi A)^2 / (2 fs):
    // the continuous process's, exactly.
    let (a, fs) = (40e3, 100e3);
    let src = PowerLawNoise::new(a, -1, fs).unwrap();
    let mut st = src.state(stream_rng(3, 0));
    let n = 400_000;
    let mut prev = 0.0;
    let mut s2 = 0.0;
    for _ in 0..n {
        let y = src.sample(&mut st);
        s2 += (y - prev) * (y - prev);
        prev = y;
    }
    let want = (2.0 * PI * a).powi(2) / (2.0 * fs);
    let rel = s2 / n as f64 / want - 1.0;
    assert!(rel.abs() < 5.0 * (2.0 / n as f64).sqrt(), "{rel}");
}

#[test]
fn bad_configs_are_rejected() {
    for (a, e, fs) in [(-1.0, 0, 1.0), (1.0, 3, 1.0), (1.0, -3, 1.0), (1.0, 0, 0.0)] {
        let err = PowerLawNoise::new(a, e, fs).unwrap_err();
        assert_eq!(err.exit_code(), 2);
        assert!(err.to_string().starts_with("noise:"), "{err}");
    }
}
