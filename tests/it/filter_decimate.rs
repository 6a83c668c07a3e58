//! The streaming anti-alias decimator: design response, measured response, delay, memory.

use armlock::filter::Decimator;
use std::f64::consts::PI;

const PASS_DB: f64 = 0.01;
const STOP_DB: f64 = 100.0;

/// `f` folded into `[0, fs/2]`.
fn fold(f: f64, fs: f64) -> f64 {
    let r = f.rem_euclid(fs);
    if r > fs / 2.0 {
        fs - r
    } else {
        r
    }
}

fn db(g: f64) -> f64 {
    20.0 * g.log10()
}

/// Span of the decimator's memory (s): after this the output no longer depends on the zero
/// initial state.
fn span_s(dec: &Decimator) -> f64 {
    2.0 * dec.delay_s() + 2.0 / dec.fs_out()
}

#[test]
fn plans_are_cheap_and_documented() {
    for (fi, fo) in [(100e3, 10.0), (4e3, 10.0), (100e3, 1e3), (1e3, 250.0)] {
        let d = Decimator::new(fi, fo).unwrap();
        println!(
            "{fi} -> {fo}: stages (ratio, taps) {:?}, boxcar order {:?}, {:.3} MACs per input \
             per channel, delay {:.6} s",
            d.stages(),
            d.boxcar_order(),
            d.macs_per_input(),
            d.delay_s()
        );
        assert_eq!(
            d.stages().iter().map(|s| s.0).product::<usize>(),
            (fi / fo) as usize
        );
    }
    // 8 channels at 100 kHz -> 10 Hz must be cheap: a few multiply-adds per input sample.
    assert!(Decimator::new(100e3, 10.0).unwrap().macs_per_input() < 4.0);
}

#[test]
fn design_response_meets_the_specification() {
    for (fi, fo) in [(100e3, 10.0), (4e3, 10.0), (100e3, 1e3)] {
        let dec = Decimator::new(fi, fo).unwrap();
        // Passband: within 0.01 dB up to 0.4 fs_out.
        let mut worst_pass = 0.0f64;
        for i in 0..=400 {
            let f = 0.4 * fo * i as f64 / 400.0;
            worst_pass = worst_pass.max(db(dec.gain_hz(f)).abs());
        }
        assert!(
            worst_pass <= PASS_DB,
            "{fi}->{fo}: passband {worst_pass} dB"
        );
        // Stopband: every input frequency that aliases into [0, fs_out/2], i.e. all of
        // [fs_out/2, fs_in/2]. Dense near the output band and around every multiple of the
        // first stage's output rate (where a boxcar stage has its nulls), coarser elsewhere.
        let fs1 = fi / dec.stages()[0].0 as f64;
        let mut grid: Vec<f64> = Vec::new();
        let fine = fo / 500.0;
        let mut f = 0.5 * fo;
        while f <= (2.0 * fs1).min(fi / 2.0) {
            grid.push(f);
            f += fine;
        }
        let mut k = 2.0;
        while k * fs1 - 0.5 * fo <= fi / 2.0 {
            for i in -250..=250 {
                let f = k * fs1 + fo * i as f64 / 500.0;
                if f <= fi / 2.0 {
                    grid.push(f);
                }
            }
            k += 1.0;
        }
        let coarse = fo / 20.0;
        let mut f = 2.0 * fs1;
        while f <= fi / 2.0 {
            grid.push(f);
            f += coarse;
        }
        let (mut worst, mut at) = (f64::NEG_INFINITY, 0.0);
        for &f in &grid {
            let g = db(dec.gain_hz(f));
            if g > worst {
                worst = g;
                at = f;
            }
        }
        println!(
            "{fi}->{fo}: passband ripple {worst_pass:.2e} dB, worst alias rejection {:.1} dB at \
             {at:.2} Hz ({} points)",
            -worst,
            grid.len()
        );
        assert!(worst <= -STOP_DB, "{fi}->{fo}: {worst} dB at {at} Hz");
    }
}

/// Amplitude of a sine at `f` (Hz) in `y` sampled at `fs`, by least squares on cos/sin.
fn sine_amplitude(y: &[f64], f: f64, fs: f64) -> f64 {
    let (mut cc, mut ss, mut cs, mut yc, mut ys) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (m, v) in y.iter().enumerate() {
        let ph = 2.0 * PI * f * m as f64 / fs;
        let (s, c) = ph.sin_cos();
        cc += c * c;
        ss += s * s;
        cs += c * s;
        yc += v * c;
        ys += v * s;
    }
    let det = cc * ss - cs * cs;
    let a = (yc * ss - ys * cs) / det;
    let b = (ys * cc - yc * cs) / det;
    a.hypot(b)
}

/// Pushes one unit sine per channel through the streaming decimator and measures each
/// output amplitude at the folded frequency, after the warm-up.
fn measure(dec: &Decimator, freqs: &[f64], outputs: usize) -> Vec<f64> {
    let c = freqs.len();
    let (fi, fo) = (dec.fs_in(), dec.fs_out());
    let warm = (span_s(dec) * fo).ceil() as usize;
    let total = (warm + outputs) * dec.ratio();
    let mut st = dec.state(c);
    // Phasor recurrences (renormalised every 4096 steps) instead of a sin per sample.
    let rot: Vec<(f64, f64)> = freqs
        .iter()
        .map(|f| (2.0 * PI * f / fi).sin_cos())
        .collect();
    let mut ph: Vec<(f64, f64)> = vec![(0.0, 1.0); c];
    let mut frame = vec![0.0; c];
    let mut out: Vec<Vec<f64>> = vec![Vec::new(); c];
    let mut m = 0usize;
    for n in 0..total {
        if n % 4096 == 0 {
            for (p, f) in ph.iter_mut().zip(freqs) {
                *p = (2.0 * PI * f * n as f64 / fi).sin_cos();
            }
        }
        for ch in 0..c {
            frame[ch] = ph[ch].0;
            let (s, co) = ph[ch];
            let (rs, rc) = rot[ch];
            ph[ch] = (s * rc + co * rs, co * rc - s * rs);
        }
        if let Some(y) = dec.push(&mut st, &frame) {
            if m >= warm {
                for ch in 0..c {
                    out[ch].push(y[ch]);
                }
            }
            m += 1;
        }
    }
    freqs
        .iter()
        .zip(&out)
        .map(|(f, y)| sine_amplitude(y, fold(*f, fo), fo))
        .collect()
}

#[test]
fn measured_response_matches_design_and_specification() {
    for (fi, fo) in [(100e3, 10.0), (4e3, 10.0)] {
        let dec = Decimator::new(fi, fo).unwrap();
        let fs1 = fi / dec.stages()[0].0 as f64;
        let mut freqs = vec![0.37, 1.7, 3.3, 3.99];
        let n_pass = freqs.len();
        // alias bands: just above the output band, around multiples of the first stage's
        // output rate, and near the input Nyquist
        freqs.extend_from_slice(&[
            5.13,
            6.7,
            9.9,
            17.3,
            fs1 - 4.9,
            fs1 + 3.7,
            2.0 * fs1 - 1.3,
            0.5 * fs1 + 2.2,
            fi / 2.0 - 1.7,
            fi / 3.0 + 0.3,
        ]);
        let amp = measure(&dec, &freqs, 300);
        for (i, (f, a)) in freqs.iter().zip(&amp).enumerate() {
            let g = dec.gain_hz(*f);
            if i < n_pass {
                assert!(db(*a).abs() <= PASS_DB, "{fi}->{fo} {f} Hz: {} dB", db(*a));
                assert!((a - g).abs() < 1e-9, "{f}: measured {a}, designed {g}");
            } else {
                assert!(db(*a) <= -STOP_DB, "{fi}->{fo} {f} Hz: {} dB", db(*a));
                assert!((a - g).abs() < 1e-9, "{f}: measured {a:e}, designed {g:e}");
            }
        }
    }
}

#[test]
fn dc_is_exact_and_a_slow_sine_comes_out_aligned() {
    let dec = Decimator::new(100e3, 10.0).unwrap();
    let (fi, d) = (dec.fs_in(), dec.delay_s());
    let f = 0.3;
    let g = dec.gain_hz(f);
    let mut st = dec.state(2);
    let warm = span_s(&dec);
    let mut checked = 0;
    for n in 0..(40.0 * fi) as usize {
        let t = n as f64 / fi;
        let x = [1.0, (2.0 * PI * f * t).sin()];
        if let Some(y) = dec.push(&mut st, &x) {
            if t > warm {
                assert!((y[0] - 1.0).abs() < 1e-12, "DC {}", y[0]);
                let want = g * (2.0 * PI * f * (t - d)).sin();
                assert!((y[1] - want).abs() < 1e-9, "t {t}: {} vs {want}", y[1]);
                checked += 1;
            }
        }
    }
    assert!(checked > 200);
    // A wrong delay by one input sample would show: 2 pi f / fs_in = 1.9e-5 > 1e-9.
}

#[test]
fn memory_is_bounded_and_outputs_come_every_ratio_inputs() {
    let dec = Decimator::new(4e3, 10.0).unwrap();
    let mut st = dec.state(8);
    let before = st.memory_bytes();
    let mut outs = vec![];
    for n in 0..400_000usize {
        let v = n as f64;
        if dec.push(&mut st, &[v; 8]).is_some() {
            outs.push(n);
        }
    }
    assert_eq!(st.memory_bytes(), before);
    assert!(before < 100_000, "{before} bytes");
    assert_eq!(st.channels(), 8);
    assert_eq!(outs.len(), 1000);
    assert!(outs
        .iter()
        .enumerate()
        .all(|(k, n)| *n == (k + 1) * 400 - 1));
}

#[test]
fn ratio_one_passes_through_and_bad_rates_are_rejected() {
    let dec = Decimator::new(10.0, 10.0).unwrap();
    let mut st = dec.state(3);
    assert_eq!(
        dec.push(&mut st, &[1.0, 2.0, 3.0]),
        Some(&[1.0, 2.0, 3.0][..])
    );
    assert_eq!(dec.delay_s(), 0.0);
    for (a, b) in [(100e3, 3.0), (10.0, 100.0), (-1.0, 1.0), (1.0, f64::NAN)] {
        let e = Decimator::new(a, b).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("decimator"), "{e}");
    }
}

/// The block path (`push_block8`, first stage held in registers, AVX2/AVX-512 where the CPU
/// has them) gives the same outputs, bit for bit and at the same inputs, as pushing each
/// channel alone through the generic one-channel path.
#[test]
fn block_path_equals_channel_by_channel_pushes_bit_for_bit() {
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    for (fs_in, fs_out) in [
        (4e3, 10.0),
        (100e3, 10.0),
        (4e3, 1e3),
        (1e3, 10.0),
        (60.0, 10.0),
    ] {
        let dec = Decimator::new(fs_in, fs_out).unwrap();
        let n = 3 * dec.ratio() + 4321;
        let frames: Vec<[f64; 8]> = (0..n)
            .map(|_| std::array::from_fn(|_| (next() >> 11) as f64 / (1u64 << 53) as f64 - 0.5))
            .collect();
        // Reference: each channel alone (generic path, 1 channel).
        let mut want: Vec<(usize, [f64; 8])> = vec![];
        let mut sts: Vec<_> = (0..8).map(|_| dec.state(1)).collect();
        for (i, f) in frames.iter().enumerate() {
            let mut y = [0.0; 8];
            let mut got = 0;
            for c in 0..8 {
                if let Some(v) = dec.push(&mut sts[c], &[f[c]]) {
                    y[c] = v[0];
                    got += 1;
                }
            }
            assert!(got == 0 || got == 8);
            if got == 8 {
                want.push((i, y));
            }
        }
        // Blocks of irregular lengths.
        let mut st = dec.state(8);
        let mut have: Vec<(usize, [f64; 8])> = vec![];
        let mut i0 = 0;
        while i0 < n {
            let len = (1 + (next() % 700) as usize).min(n - i0);
            dec.push_block8(&mut st, &frames[i0..i0 + len], |i, y| {
                have.push((i0 + i, y.try_into().unwrap()));
            });
            i0 += len;
        }
        assert_eq!(have.len(), want.len(), "{fs_in} -> {fs_out}");
        for (h, w) in have.iter().zip(&want) {
            assert_eq!(h.0, w.0, "{fs_in} -> {fs_out}");
            for c in 0..8 {
                assert_eq!(
                    h.1[c].to_bits(),
                    w.1[c].to_bits(),
                    "{fs_in} -> {fs_out} ch {c}"
                );
            }
        }
    }
}
