//! The Doppler chain against closed forms: finite difference, spline, FIR, shipped day.

use armlock::link::doppler::{
    dominant_sinusoid, load_doppler, run_chain, shipped_day, shipped_day_ref, shipped_doppler,
    ChainConfig, CubicSpline, Fir, SHIPPED_DAY_CSV,
};
use armlock::link::readers::{Kind, RangingData, ReaderReport};
use realfft::RealFftPlanner;
use std::f64::consts::PI;

const LAMBDA: f64 = 1064e-9;

fn sinc(x: f64) -> f64 {
    if x == 0.0 {
        1.0
    } else {
        (PI * x).sin() / (PI * x)
    }
}

/// Frequency response of cardinal cubic-spline interpolation at `x = f * h` (h = knot spacing):
/// the B-spline's transform over the prefilter, `sinc^4(x) / ((2 + cos 2 pi x0) / 3)` where x0
/// is the signal frequency (images at `x = x0 + m` share x0's prefilter).
fn spline_gain(x: f64, x0: f64) -> f64 {
    sinc(x).powi(4) / ((2.0 + (2.0 * PI * x0).cos()) / 3.0)
}

fn range_data(t: Vec<f64>, r: Vec<f64>) -> RangingData {
    let n = t.len();
    RangingData {
        lines: (1..=n).collect(),
        report: ReaderReport {
            median_step_s: t[1] - t[0],
            ..Default::default()
        },
        t_s: t,
        kind: Kind::Range,
        values: r,
        source: "synthetic".into(),
        start_time: None,
    }
}

/// Least-squares cos/sin amplitudes at frequency f over samples (t, x).
fn project(t: &[f64], x: &[f64], f: f64) -> (f64, f64) {
    // Over whole periods of a uniform grid the basis is orthogonal: plain projections suffice.
    let n = t.len() as f64;
    let (mut c, mut s) = (0.0, 0.0);
    for (&ti, &xi) in t.iter().zip(x) {
        c += xi * (2.0 * PI * f * ti).cos();
        s += xi * (2.0 * PI * f * ti).sin();
    }
    (2.0 * c / n, 2.0 * s / n)
}

#[test]
fn opening_range_lowers_frequency() {
    // r = r0 + v t with v = +1 m/s: one-way Doppler is exactly -v / lambda everywhere
    // (the spline of a constant is constant and the FIR's DC gain is 1).
    let t: Vec<f64> = (0..400).map(|i| i as f64 * 10.0).collect();
    let r: Vec<f64> = t.iter().map(|t| 2.2e5 + 1.0 * t).collect();
    let out = run_chain(range_data(t, r), &ChainConfig::default()).unwrap();
    let want = -1.0 / LAMBDA;
    for v in &out.series.one_way_hz {
        assert!((v - want).abs() < 1e-9 * want.abs(), "{v} vs {want}");
    }
    assert!(want < 0.0);
}

/// Sinusoidal motion at the orbital frequency: amplitude 2 pi f a / lambda, sign and phase.
/// Expected one-way Doppler: -(2 pi f a / lambda) G cos(2 pi f t + phi), with the chain's
/// gain G = sinc(f h) (midpoint difference) x spline gain x FIR amplitude, all closed forms.
/// At f = 1/5600 Hz the spline's images are below 1e-12 relative, so the comparison is sample
/// by sample; a half-sample lag anywhere (5 s at the difference, 0.05 s at the FIR) would give
/// a relative error of at least 2 pi f 0.05 = 5.6e-5.
#[test]
fn sinusoidal_range_orbit_frequency() {
    let (a, f, phi, h) = (1500.0, 1.0 / 5600.0, 0.7, 10.0);
    let t: Vec<f64> = (0..4000).map(|i| i as f64 * h).collect();
    let r: Vec<f64> = t
        .iter()
        .map(|t| 2.2e5 + a * (2.0 * PI * f * t + phi).sin())
        .collect();
    let out = run_chain(range_data(t, r), &ChainConfig::default()).unwrap();
    let g = sinc(f * h) * spline_gain(f * h, f * h) * out.fir.amplitude(f);
    let amp = 2.0 * PI * f * a / LAMBDA * g;
    // Every sample, ends included: the not-a-knot spline has no end effect at this level
    // (a natural spline's is 5 Hz at the first sample, above the 1.6 Hz tolerance).
    let s = &out.series;
    let mut worst: f64 = 0.0;
    for k in 0..s.one_way_hz.len() {
        let tk = out.t0_s + k as f64 * s.dt;
        let want = -amp * (2.0 * PI * f * tk + phi).cos();
        worst = worst.max((s.one_way_hz[k] - want).abs());
    }
    assert!(worst < 1e-6 * amp, "worst {worst} Hz of amplitude {amp} Hz");
    // The amplitude itself is the textbook one to within the (tiny) chain gain.
    assert!((amp / (2.0 * PI * f * a / LAMBDA) - 1.0).abs() < 1e-5);
}

/// A faster sine (0.02 Hz, 0.4 of the 10 s data's Nyquist): the chain gain is well below 1
/// and every factor shows. The spline's images (at 0.08, 0.12, ... Hz) are orthogonal to the
/// signal over whole 50 s periods, so the projection at f measures the m = 0 gain alone.
#[test]
fn sinusoidal_range_fast() {
    let (a, f, phi, h) = (0.5, 0.02, -1.1, 10.0);
    let t: Vec<f64> = (0..3000).map(|i| i as f64 * h).collect();
    let r: Vec<f64> = t
        .iter()
        .map(|t| 2.2e5 + a * (2.0 * PI * f * t + phi).sin())
        .collect();
    let out = run_chain(range_data(t, r), &ChainConfig::default()).unwrap();
    let g = sinc(f * h) * spline_gain(f * h, f * h) * out.fir.amplitude(f);
    assert!(g < 0.95, "the test must see the gain: {g}");
    let s = &out.series;
    let skip = (400.0 / s.dt) as usize;
    let n = ((s.one_way_hz.len() - 2 * skip) as f64 * s.dt / 50.0).floor() as usize * 500;
    let tt: Vec<f64> = (skip..skip + n)
        .map(|k| out.t0_s + k as f64 * s.dt)
        .collect();
    let (c, sn) = project(&tt, &s.one_way_hz[skip..skip + n], f);
    // want = -A cos(wt + phi) = -A cos(phi) cos(wt) + A sin(phi) sin(wt)
    let amp = 2.0 * PI * f * a / LAMBDA * g;
    let (wc, ws) = (-amp * phi.cos(), amp * phi.sin());
    let err = ((c - wc).powi(2) + (sn - ws).powi(2)).sqrt();
    assert!(err < 1e-6 * amp, "error {err} of {amp}");
}

fn measured_response(fir: &Fir, n_fft: usize) -> Vec<f64> {
    // Impulse through the filter implementation; the valid output is the impulse response.
    let nt = fir.taps.len();
    let mut x = vec![0.0; 2 * nt - 1];
    x[nt - 1] = 1.0;
    let ir = fir.filter_valid(&x);
    assert_eq!(ir.len(), nt);
    let mut buf = vec![0.0; n_fft];
    buf[..nt].copy_from_slice(&ir);
    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(n_fft);
    let mut spec = fft.make_output_vec();
    fft.process(&mut buf, &mut spec).unwrap();
    spec.iter().map(|c| c.norm()).collect()
}

#[test]
fn fir_matches_scipy_firwin() {
    let text = include_str!("../../fixtures/doppler/fir_bartlett_128_0p3_10hz.csv");
    let want: Vec<f64> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.trim().parse().unwrap())
        .collect();
    let got = Fir::bartlett_sinc(128, 0.3, 10.0);
    assert_eq!(want.len(), 128);
    for (g, w) in got.taps.iter().zip(&want) {
        assert!((g - w).abs() < 1e-16 + 1e-13 * w.abs(), "{g} vs {w}");
    }
}

/// The chain's FIR measured by its DFT: DC gain 1, exactly -6.02 dB at 0.3 Hz, the
/// Bartlett-windowed sinc's stop band (peak sidelobe -25 to -30 dB: Oppenheim & Schafer give
/// -25 dB peak approximation error for the Bartlett window; a rectangular window would give
/// -21 dB, a Hann -44 dB), and agreement with the design's closed-form amplitude at every bin.
#[test]
fn fir_response_matches_design() {
    let fir = Fir::bartlett_lowpass(128, 0.3, 10.0);
    let n_fft = 100_000; // 1e-4 Hz bins: 0.3 Hz is bin 3000
    let h = measured_response(&fir, n_fft);
    let df = 10.0 / n_fft as f64;
    assert!((h[0] - 1.0).abs() < 1e-12, "DC gain {}", h[0]);
    let k_c = (0.3 / df).round() as usize;
    assert!((h[k_c] - 0.5).abs() < 1e-9, "|H(0.3 Hz)| = {}", h[k_c]);
    for (k, hk) in h.iter().enumerate().step_by(37) {
        assert!((hk - fir.amplitude(k as f64 * df).abs()).abs() < 1e-12);
    }
    // First null above the cutoff, then the peak sidelobe.
    let null = (k_c..h.len() - 1).find(|&k| h[k + 1] > h[k]).unwrap();
    let side = h[null..].iter().cloned().fold(0.0, f64::max);
    let db = 20.0 * side.log10();
    assert!((-30.0..=-25.0).contains(&db), "peak sidelobe {db} dB");
    // Pass band: within 0.05 % up to 10 mHz (the orbital Doppler band).
    assert!((h[(0.01 / df) as usize] - 1.0).abs() < 5e-4);
}

/// Group delay compensation: a slow sine through the FIR, read at the compensated times
/// (output k at input k + 63.5), has zero phase lag: the only difference is the FIR's real
/// gain. Linear phase makes this exact, so the bound is rounding (1e-12).
#[test]
fn fir_group_delay_compensated() {
    let fir = Fir::bartlett_lowpass(128, 0.3, 10.0);
    let (f, dt) = (0.01, 0.1);
    let x: Vec<f64> = (0..5000)
        .map(|k| (2.0 * PI * f * k as f64 * dt).sin())
        .collect();
    let y = fir.filter_valid(&x);
    let g = fir.amplitude(f);
    for (k, yk) in y.iter().enumerate() {
        let t = (k as f64 + fir.delay_samples()) * dt;
        assert!((yk - g * (2.0 * PI * f * t).sin()).abs() < 1e-12);
    }
}

/// Content above the data's band (0.05 Hz for 10 s data) added by interpolating a sine at
/// 0.01 Hz from 10 s to 10 Hz: the cubic spline's images are predicted in closed form
/// (`spline_gain` at f0 h + m, m = +-1, +-2, ...): about 1.6e-4 of the signal in amplitude;
/// linear interpolation's images `sinc^2(f0 h + m)` are about 1.5e-2, ~90 times more. The
/// measurement is a DFT of an interior stretch of whole 100 s periods (no leakage).
#[test]
fn spline_adds_little_above_band() {
    let (f0, h) = (0.01, 10.0);
    let xk: Vec<f64> = (0..3000).map(|i| i as f64 * h).collect();
    let yk: Vec<f64> = xk.iter().map(|t| (2.0 * PI * f0 * t).sin()).collect();
    let s = CubicSpline::natural(&xk, &yk).unwrap();
    let dt = 0.1;
    // Interior: from 1000 s, 200 periods of 100 s.
    let (start, n) = (1000.0, 200_000);
    let spline = s.eval_grid(start, dt, n);
    let linear: Vec<f64> = (0..n)
        .map(|k| {
            let t = start + k as f64 * dt;
            let i = (t / h).floor() as usize;
            let a = t / h - i as f64;
            yk[i] + a * (yk[i + 1] - yk[i])
        })
        .collect();
    let above = |v: &[f64]| -> (f64, f64) {
        let mut buf = v.to_vec();
        let mut planner = RealFftPlanner::<f64>::new();
        let fft = planner.plan_fft_forward(n);
        let mut spec = fft.make_output_vec();
        fft.process(&mut buf, &mut spec).unwrap();
        let df = 1.0 / (n as f64 * dt);
        let k0 = (f0 / df).round() as usize;
        let sig = spec[k0].norm();
        let hi: f64 = spec
            .iter()
            .enumerate()
            .filter(|(k, _)| *k as f64 * df > 0.05)
            .map(|(_, c)| c.norm_sqr())
            .sum();
        (hi.sqrt() / sig, sig)
    };
    let x0 = f0 * h;
    let mut sp_pred = 0.0;
    let mut lin_pred = 0.0;
    for m in 1..200 {
        for x in [m as f64 - x0, m as f64 + x0] {
            sp_pred += spline_gain(x, x0).powi(2);
            lin_pred += sinc(x).powi(4);
        }
    }
    let sp_pred = sp_pred.sqrt() / spline_gain(x0, x0);
    let lin_pred = lin_pred.sqrt() / sinc(x0).powi(2);
    let (sp, _) = above(&spline);
    let (lin, _) = above(&linear);
    assert!(sp < 2e-4, "spline: {sp}");
    assert!(
        (sp / sp_pred - 1.0).abs() < 0.02,
        "spline {sp} vs {sp_pred}"
    );
    assert!(
        (lin / lin_pred - 1.0).abs() < 0.02,
        "linear {lin} vs {lin_pred}"
    );
    assert!(lin > 50.0 * sp);
}

/// The shipped day: round-trip peak to peak about 7.3 MHz, period about 94 min, both compared
/// with an independent computation straight from the CSV text (midpoint differences of the
/// range, upward zero crossings of the range rate).
#[test]
fn shipped_day_figures() {
    let d = shipped_day_ref().unwrap();
    assert_eq!(d.dt, 0.1);
    assert!(d.duration() > 86_300.0 && d.duration() < 86_400.0);
    // Independent raw numbers.
    let mut t = Vec::new();
    let mut r = Vec::new();
    for line in SHIPPED_DAY_CSV.lines() {
        let f: Vec<&str> = line.split(',').collect();
        let hms: Vec<f64> = f[1].split(':').map(|x| x.parse().unwrap()).collect();
        t.push(hms[0] * 3600.0 + hms[1] * 60.0 + hms[2]);
        r.push(f[2].parse::<f64>().unwrap());
    }
    let rate: Vec<f64> = (1..t.len())
        .map(|i| (r[i] - r[i - 1]) / (t[i] - t[i - 1]))
        .collect();
    let rt_raw: Vec<f64> = rate.iter().map(|v| -2.0 * v / LAMBDA).collect();
    let p2p_raw = rt_raw.iter().cloned().fold(f64::MIN, f64::max)
        - rt_raw.iter().cloned().fold(f64::MAX, f64::min);
    let rt: Vec<f64> = d.one_way_hz.iter().map(|v| 2.0 * v).collect();
    let p2p =
        rt.iter().cloned().fold(f64::MIN, f64::max) - rt.iter().cloned().fold(f64::MAX, f64::min);
    assert!((7.1e6..7.5e6).contains(&p2p), "round-trip p2p {p2p}");
    assert!((p2p / p2p_raw - 1.0).abs() < 0.01, "{p2p} vs raw {p2p_raw}");
    let ups: Vec<f64> = (1..rate.len())
        .filter(|&i| rate[i - 1] <= 0.0 && rate[i] > 0.0)
        .map(|i| 0.5 * (t[i] + t[i + 1]))
        .collect();
    let zc_period = (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64;
    let (period, amp) = dominant_sinusoid(&d.one_way_hz, d.dt).unwrap();
    // The brief expects 94-96 min; the data say 93.8 min (zero crossings and fit agree).
    assert!(
        (93.5 * 60.0..96.0 * 60.0).contains(&period),
        "period {period} s"
    );
    assert!(
        (period / zc_period - 1.0).abs() < 0.003,
        "{period} vs {zc_period}"
    );
    assert!(2.0 * amp > 0.4 * p2p && 2.0 * amp < 0.55 * p2p);
}

/// The data file on disk, read and chained by `load_doppler`, equals the compiled-in day
/// (`shipped_day`, the embedded copy of the same file through the cached chain); a changed
/// data file, a reader that drops or misparses a record, or a cache built with other settings
/// would differ. The embedded text is checked to be the file's bytes first.
#[test]
fn load_doppler_from_disk_equals_the_shipped_day() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/grace-2010-07-27-range.csv");
    assert_eq!(std::fs::read_to_string(&path).unwrap(), SHIPPED_DAY_CSV);
    let a = load_doppler(&path, &ChainConfig::default()).unwrap();
    let b = shipped_day().unwrap();
    assert_eq!(a.dt, b.dt);
    assert_eq!(a.one_way_hz, b.one_way_hz);
    assert_eq!(
        shipped_doppler(&ChainConfig::default()).unwrap().one_way_hz,
        b.one_way_hz
    );
    // Another chain setting is honoured, not answered from the cache.
    let slow = ChainConfig {
        rate_hz: 5.0,
        ..ChainConfig::default()
    };
    let c = shipped_doppler(&slow).unwrap();
    assert_eq!(c.dt, 0.2);
    assert!((c.duration() - b.duration()).abs() < 60.0);
    assert!(a.one_way_at(a.duration() / 2.0).is_some());
    assert!(a.check_covers(0.0, 10_000.0).is_ok());
    assert!(a.check_covers(0.0, 90_000.0).is_err());
}

/// Real data, two routes: the KBR1B `biased_range` through the finite difference, and the
/// product's own `range_rate` column, give the same Doppler at common times. The midpoint
/// difference's truncation error is `h^2 r''' / 24`; over this cut `r'''` is about 2.4e-7
/// m/s^3 (range_accl goes from 8.6e-4 to 9.8e-4 m/s^2 in 500 s), so 2.5e-7 m/s (0.23 Hz one
/// way) with h = 5 s. The bound, 5e-6 m/s (4.7 Hz, 1e-5 of the 0.43 MHz swing), allows for
/// r''' varying inside the cut and for the CRN-filtered product's own derivative not being
/// exactly the difference of its printed range; measured: 0.9 Hz.
#[test]
fn kbr_range_and_range_rate_agree() {
    use armlock::link::readers::{read_str, L1bQuantity, ReadOptions};
    let kbr = include_str!("../../fixtures/doppler/KBR1B_2023-06-01_Y_04.txt");
    let cfg = ChainConfig::default();
    let a = run_chain(read_str(kbr, "kbr", &ReadOptions::default()).unwrap(), &cfg).unwrap();
    let opts = ReadOptions {
        l1b_quantity: L1bQuantity::RangeRate,
        ..Default::default()
    };
    let b = run_chain(read_str(kbr, "kbr", &opts).unwrap(), &cfg).unwrap();
    let mut worst: f64 = 0.0;
    let mut count = 0;
    for k in 0..a.series.one_way_hz.len() {
        let t = a.t0_s + k as f64 * a.series.dt; // data time
        if let Some(vb) = b.series.one_way_at(t - b.t0_s) {
            worst = worst.max((a.series.one_way_hz[k] - vb).abs());
            count += 1;
        }
    }
    assert!(count > 4000, "{count}");
    assert!(worst < 5e-6 / LAMBDA, "worst {worst} Hz");
}

/// Range-rate data already at 10 Hz pass the interpolation unchanged (the grid is the knots),
/// so the raw Doppler is exactly -rate / lambda sample by sample, and the series' t = 0 is
/// the FIR delay (6.35 s) after the first record.
#[test]
fn ten_hz_range_rate_is_not_reinterpolated() {
    let t: Vec<f64> = (0..2000).map(|i| i as f64 * 0.1).collect();
    let v: Vec<f64> = t
        .iter()
        .map(|t| (0.37 * t).sin() + 0.1 * (3.1 * t).cos())
        .collect();
    let mut d = range_data(t, v.clone());
    d.kind = Kind::RangeRate;
    let out = run_chain(d, &ChainConfig::default()).unwrap();
    assert_eq!(out.doppler_raw_hz.len(), v.len());
    for (r, x) in out.doppler_raw_hz.iter().zip(&v) {
        assert!((r + x / LAMBDA).abs() < 1e-9 * (1.0 / LAMBDA));
    }
    assert!((out.t0_s - 6.35).abs() < 1e-9);
}
