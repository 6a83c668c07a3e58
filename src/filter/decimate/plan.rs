//! Planning a decimator: the boxcar first stage and the Kaiser chain that minimise the
//! multiply-adds per input sample.

use super::super::fir::kaiser_order;
use std::collections::HashMap;

/// Designed stopband attenuation (dB): 10 dB above the 100 dB requirement.
pub(super) const ATTEN_DB: f64 = 110.0;
/// Passband edge as a fraction of the output rate.
pub(super) const PASS: f64 = 0.4;
/// Largest passband droop allowed for the boxcar stage (dB). The Kaiser stages' ripple at
/// 110 dB is about 3e-5 dB each, so 0.006 dB keeps the total well inside the 0.01 dB
/// specification while letting 4 kHz -> 10 Hz start with boxcar^3 by 10 (4.5 multiply-adds
/// per input instead of 5.45 with boxcar^3 by 5).
const BOXCAR_DROOP_DB: f64 = 0.006;

/// A planned FIR stage: (decimation, taps, stop edge in Hz).
#[derive(Debug, Clone, Copy)]
pub(super) struct FirPlan {
    pub(super) r: usize,
    pub(super) taps: usize,
    pub(super) stop: f64,
}

/// Divisors of `n`, ascending.
pub(super) fn divisors(n: usize) -> Vec<usize> {
    let mut lo = Vec::new();
    let mut hi = Vec::new();
    let mut i = 1;
    while i * i <= n {
        if n.is_multiple_of(i) {
            lo.push(i);
            if i * i != n {
                hi.push(n / i);
            }
        }
        i += 1;
    }
    lo.extend(hi.into_iter().rev());
    lo
}

/// Best chain of Kaiser stages from `q * fs_out` down to `fs_out`: (cost in multiply-adds per
/// input sample of the chain, stages).
pub(super) fn plan_fir(
    q: usize,
    fs_out: f64,
    memo: &mut HashMap<usize, (f64, Vec<FirPlan>)>,
) -> (f64, Vec<FirPlan>) {
    if q == 1 {
        return (0.0, vec![]);
    }
    if let Some(v) = memo.get(&q) {
        return v.clone();
    }
    let f_in = q as f64 * fs_out;
    let pass = PASS * fs_out;
    let mut best: Option<(f64, Vec<FirPlan>)> = None;
    for r in divisors(q).into_iter().filter(|&r| r > 1) {
        let rest = q / r;
        let f_out = rest as f64 * fs_out;
        // Protect only what would alias into the final band; the final stage protects
        // everything above fs_out/2.
        let stop = if rest == 1 {
            0.5 * fs_out
        } else {
            f_out - 0.5 * fs_out
        };
        let taps = kaiser_order(ATTEN_DB, (stop - pass) / f_in);
        let m = taps.div_ceil(r);
        let (rc, mut rs) = plan_fir(rest, fs_out, memo);
        let cost = m as f64 + rc / r as f64;
        if best.as_ref().is_none_or(|b| cost < b.0) {
            let mut v = vec![FirPlan { r, taps, stop }];
            v.append(&mut rs);
            best = Some((cost, v));
        }
    }
    let b = best.unwrap_or((0.0, vec![]));
    memo.insert(q, b.clone());
    b
}

/// Gain of a cascade of `n` boxcars of length `r` at `f` (fraction of the input rate).
pub(super) fn boxcar_gain(r: usize, n: usize, f: f64) -> f64 {
    let x = std::f64::consts::PI * f;
    let s = x.sin();
    if s.abs() < 1e-300 {
        return 1.0;
    }
    ((r as f64 * x).sin() / (r as f64 * s)).abs().powi(n as i32)
}

/// Whether a boxcar^n stage decimating by `r` from `fs_in` meets its job: droop at the
/// passband edge and rejection of the bands `k fs_in/r +- fs_out/2`.
pub(super) fn boxcar_ok(r: usize, n: usize, fs_in: f64, fs_out: f64) -> bool {
    let lim = 10f64.powf(-ATTEN_DB / 20.0);
    let droop = -20.0 * boxcar_gain(r, n, PASS * fs_out / fs_in).log10();
    if droop > BOXCAR_DROOP_DB {
        return false;
    }
    let fs1 = fs_in / r as f64;
    for k in 1..=r / 2 {
        for f in [k as f64 * fs1 - 0.5 * fs_out, k as f64 * fs1 + 0.5 * fs_out] {
            if f <= fs_in / 2.0 && boxcar_gain(r, n, f / fs_in) > lim {
                return false;
            }
        }
    }
    true
}

/// Taps of `n` boxcars of length `r` convolved, normalised to unit DC gain.
pub(super) fn boxcar_taps(r: usize, n: usize) -> Vec<f64> {
    let mut h = vec![1.0];
    for _ in 0..n {
        let mut g = vec![0.0; h.len() + r - 1];
        for (i, &v) in h.iter().enumerate() {
            for x in &mut g[i..i + r] {
                *x += v;
            }
        }
        h = g;
    }
    let s: f64 = h.iter().sum();
    h.iter().map(|v| v / s).collect()
}
