//! Numbers from the runs: spectra, the table2 growth rate, the lock transient, the pulling
//! estimate and the other figures the claims compare with the paper.

use super::fmt_num;
use super::freq::FreqResults;
use super::runs::*;
use crate::link::DopplerSeries;
use crate::response::pulling::pulling_from_series;
use crate::sim::sink::Outcome;
use crate::spectral::{welch, Detrend, Spectrum, WelchConfig, Window};
use crate::Result;

/// The lock transient of a run: the largest excursion of the master laser from its
/// free-running noise after the lock.
pub fn lock_transient(r: &RunResult) -> f64 {
    let (Some(m), Some(f)) = (r.channel("master"), r.channel("master_free")) else {
        return f64::NAN;
    };
    m.iter()
        .zip(f)
        .enumerate()
        .filter(|(i, _)| r.time(*i) >= r.lock_time_s.max(r.valid_from_s()))
        .map(|(_, (a, b))| (a - b).abs())
        .fold(0.0, f64::max)
}

/// The mean period (s) between upward crossings of the mean by a series (after a moving
/// average over a few hundred samples to ignore noise), `None` with fewer than two.
pub fn measured_period(x: &[f64], dt: f64) -> Option<f64> {
    if x.len() < 4 {
        return None;
    }
    let w = (x.len() / 50).max(1);
    let mut sm = Vec::with_capacity(x.len() / w + 1);
    for c in x.chunks(w) {
        sm.push(c.iter().sum::<f64>() / c.len() as f64);
    }
    let mean = sm.iter().sum::<f64>() / sm.len() as f64;
    let ups: Vec<f64> = sm
        .windows(2)
        .enumerate()
        .filter(|(_, p)| p[0] < mean && p[1] >= mean)
        .map(|(i, p)| {
            let frac = (mean - p[0]) / (p[1] - p[0]);
            (i as f64 + frac + 0.5) * w as f64 * dt
        })
        .collect();
    (ups.len() >= 2).then(|| (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64)
}

/// A Welch ASD of `x` with segments of `nperseg`, pre-whitened by a second difference (and
/// corrected by `|2 sin(pi f / fs)|^-4` in PSD): the lock transient and the free-running
/// random walk put their power near DC, and without pre-whitening the window's sidelobes
/// leak it into the bins near 1 Hz.
pub(super) fn asd(x: &[f64], fs: f64, nperseg: usize) -> Result<Spectrum> {
    asd_window(x, fs, nperseg, Window::Hann)
}

/// [`asd`] with another window.
pub(super) fn asd_window(x: &[f64], fs: f64, nperseg: usize, window: Window) -> Result<Spectrum> {
    let d2: Vec<f64> = x.windows(3).map(|w| w[2] - 2.0 * w[1] + w[0]).collect();
    let cfg = WelchConfig {
        nperseg: Some(nperseg.min(d2.len()).max(16)),
        detrend: Detrend::Linear,
        window,
        ..WelchConfig::default()
    };
    let mut sp = welch(&d2, fs, &cfg)?;
    for (p, f) in sp.psd.iter_mut().zip(&sp.f) {
        let h = 2.0 * (std::f64::consts::PI * f / fs).sin();
        *p /= h.powi(4);
    }
    Ok(sp)
}

/// The largest power of two not above `n`.
pub(super) fn pow2_below(n: usize) -> usize {
    let mut p = 16usize;
    while p * 2 <= n {
        p *= 2;
    }
    p
}

/// Measured spectra: the hifi runs stitched (slow run below `stitch_hz`, fast run above),
/// the economized run.
#[derive(Debug, Clone)]
pub struct Spectra {
    /// Stitch frequency (Hz).
    pub stitch_hz: f64,
    /// Frequencies of the stitched hifi spectra (Hz).
    pub f: Vec<f64>,
    /// Locked master laser ASD (Hz/sqrt(Hz)).
    pub locked: Vec<f64>,
    /// Free-running (same seed) ASD.
    pub free: Vec<f64>,
    /// Effective number of averages per point.
    pub eff_averages: Vec<f64>,
    /// Economized run: frequencies, locked ASD.
    pub econ_f: Vec<f64>,
    /// Economized locked ASD.
    pub econ_locked: Vec<f64>,
    /// Settings in words.
    pub settings: String,
}

/// The part of a saved series after `skip_s` (and never before the decimator's start-up
/// transient has passed).
pub(super) fn after(r: &RunResult, ch: &str, skip_s: f64) -> Vec<f64> {
    let x = r.channel(ch).unwrap_or(&[]);
    let from = skip_s.max(r.valid_from_s());
    let i0 = (0..x.len()).find(|&i| r.time(i) >= from).unwrap_or(x.len());
    x[i0..].to_vec()
}

/// Computes the measured spectra (part 4).
pub fn spectra(s: &SimResults) -> Result<Spectra> {
    // Skip the lock transient: a fifth of each run.
    let slow = &s.hifi_slow;
    let skip = 0.2 * slow.simulated_s();
    let ls = after(slow, "master", skip);
    let fs_ = after(slow, "master_free", skip);
    let seg_slow = pow2_below(ls.len() / 4);
    let a_l = asd(&ls, slow.saved_rate_hz, seg_slow)?;
    let a_f = asd(&fs_, slow.saved_rate_hz, seg_slow)?;
    let fast = &s.hifi_fast;
    let skip_f = 0.2 * fast.simulated_s();
    let lf = after(fast, "master", skip_f);
    let ff = after(fast, "master_free", skip_f);
    let seg_fast = pow2_below(lf.len() / 4);
    // The fast run is 10 s long and still holds the tail of its lock transient (tens of MHz
    // decaying over seconds): its lowest bins carry ~1e5 times the power of the bins near
    // 5 Hz, so a window needs sidelobes below about -110 dB six bins out for a bias under
    // 10 %. Hann (-31 dB, falling 18 dB/octave: about -67 dB there) biased the fast run up
    // to 2.2x at 6.1 Hz (bin 8) and 7x at 4.6 Hz, which made the spike at the old seam
    // (6.1 Hz, after a straight line across the gap from the slow run's 4 Hz). A Kaiser
    // window with beta = 16 (sidelobe floor beta / 0.1102 + 8.7 = 154 dB, main lobe +-5.2
    // bins) puts bins 6 on (4.6 Hz up) on the slow run's level: 34, 34, 32, 31 against
    // 30-37 Hz/rtHz at 3-4 Hz.
    const FAST_WINDOW: Window = Window::Kaiser(16.0);
    let b_l = asd_window(&lf, fast.saved_rate_hz, seg_fast, FAST_WINDOW)?;
    let b_f = asd_window(&ff, fast.saved_rate_hz, seg_fast, FAST_WINDOW)?;
    // Stitch where the fast run is 6 bins above DC (past the Kaiser main lobe), at or above
    // 1 Hz, and below the slow run's decimator passband edge (0.4 of its saved rate, flat
    // there within 0.01 dB; above it the anti-alias filter rolls off). A short (quick) fast
    // run may then leave a gap between the two (the figure breaks its lines there).
    let res_fast = fast.saved_rate_hz / seg_fast as f64;
    let stitch = (6.0 * res_fast).max(1.0);
    let slow_top = stitch.min(0.4 * slow.saved_rate_hz);
    let mut f = Vec::new();
    let mut locked = Vec::new();
    let mut free = Vec::new();
    let mut eff = Vec::new();
    for i in 1..a_l.f.len() {
        if a_l.f[i] < slow_top {
            f.push(a_l.f[i]);
            locked.push(a_l.psd[i].sqrt());
            free.push(a_f.psd[i].sqrt());
            eff.push(a_l.eff_averages[i]);
        }
    }
    for i in 1..b_l.f.len() {
        if b_l.f[i] >= stitch {
            f.push(b_l.f[i]);
            locked.push(b_l.psd[i].sqrt());
            free.push(b_f.psd[i].sqrt());
            eff.push(b_l.eff_averages[i]);
        }
    }
    let e = &s.econ;
    let le = after(e, "master", 0.2 * e.simulated_s());
    let seg_e = pow2_below(le.len() / 8);
    let c = asd(&le, e.saved_rate_hz, seg_e)?;
    // Only the decimator's passband (0.4 of the saved rate) is shown: above it the
    // anti-alias filter's roll-off, not the laser, shapes the spectrum.
    let econ_n = c.f.partition_point(|&f| f < 0.4 * e.saved_rate_hz).max(1);
    Ok(Spectra {
        stitch_hz: stitch,
        f,
        locked,
        free,
        eff_averages: eff,
        econ_f: c.f[1..econ_n].to_vec(),
        econ_locked: c.psd[1..econ_n].iter().map(|p| p.sqrt()).collect(),
        settings: format!(
            "Welch, 50 % overlap, second-difference pre-whitening, linear detrend, Hann window (Kaiser, beta 16, for the short fast run, whose lock-transient tail leaks through Hann's sidelobes into its lowest bins); slow series decimated by the anti-alias filter of `armlock simulate` (flat to 0.4 of the saved rate), so no response is divided out; first 20 % of each run skipped (longer than the decimator start-up of {} s); {} s run at {} Hz with {}-sample segments below {} Hz, {} s run at {} Hz with {}-sample segments above; economized run: {}-sample segments at {} Hz, shown up to 0.4 of that rate",
            fmt_num(slow.valid_from_s()),
            fmt_num(slow.simulated_s()),
            fmt_num(slow.saved_rate_hz),
            seg_slow,
            fmt_num(slow_top),
            fmt_num(fast.simulated_s()),
            fmt_num(fast.saved_rate_hz),
            seg_fast,
            seg_e,
            fmt_num(e.saved_rate_hz)
        ),
    })
}

/// Suppression near a frequency: the mean of `ln(ASD_free / ASD_locked)` over the bins in
/// `[f0/1.25, f0*1.25]`, and its standard error.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct BandRatio {
    /// Centre frequency (Hz).
    pub f0: f64,
    /// `exp(mean ln(free/locked))` (a factor).
    pub measured: f64,
    /// The prediction from the noise budget, `ASD_free / total` averaged the same way.
    pub predicted: f64,
    /// Standard error of `ln measured` (treating free and locked estimates as independent
    /// chi-square variables with `k_eff` averages each and adjacent Hann bins as half
    /// independent: conservative).
    pub ln_std: f64,
    /// Bins used.
    pub bins: usize,
}

/// The measured and predicted suppression in a band around `f0`.
pub fn band_ratio(sp: &Spectra, fr: &FreqResults, f0: f64) -> BandRatio {
    let idx: Vec<usize> = (0..sp.f.len())
        .filter(|&i| sp.f[i] >= f0 / 1.25 && sp.f[i] <= f0 * 1.25)
        .collect();
    let fsel: Vec<f64> = idx.iter().map(|&i| sp.f[i]).collect();
    let b = fr.budget(&fsel, None);
    let n = idx.len().max(1) as f64;
    let meas = idx
        .iter()
        .map(|&i| (sp.free[i] / sp.locked[i]).ln())
        .sum::<f64>()
        / n;
    let pred = (0..fsel.len())
        .map(|j| (b.curve("free_running")[j] / b.total[j]).ln())
        .sum::<f64>()
        / n;
    let k = idx.iter().map(|&i| sp.eff_averages[i]).sum::<f64>() / n;
    // var ln PSD ~ 1/k per estimate; ln ASD ratio = (ln P_f - ln P_l)/2.
    let ln_std = 0.5 * (2.0 / (k * (n / 2.0).max(1.0))).sqrt();
    BandRatio {
        f0,
        measured: meas.exp(),
        predicted: pred.exp(),
        ln_std,
        bins: idx.len(),
    }
}

/// The `table2` run's growth: measured e-folding time from a log-linear fit of the running
/// envelope over its last half, and the envelope's anchor.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Growth {
    /// Measured e-folding time (s).
    pub efold_measured_s: f64,
    /// Predicted (largest growing pole of the economized `table2` loop, else the delayed one).
    pub efold_predicted_s: f64,
    /// Predicted oscillation frequency (Hz).
    pub f_predicted_hz: f64,
    /// When the run stopped (s).
    pub stopped_s: f64,
    /// Whether it hit the guard rail.
    pub diverged: bool,
}

pub(super) fn envelope(r: &RunResult, window_s: f64) -> (Vec<f64>, Vec<f64>) {
    let m = r.channel("master").unwrap_or(&[]);
    let i0 = r.t.partition_point(|&t| t < r.valid_from_s());
    let w = ((window_s * r.saved_rate_hz).round() as usize).max(1);
    let mut t = Vec::new();
    let mut e = Vec::new();
    for (k, c) in m[i0.min(m.len())..].chunks(w).enumerate() {
        if c.len() < w {
            break;
        }
        t.push(r.time(i0 + k * w + w / 2));
        e.push(c.iter().fold(0.0f64, |a, v| a.max(v.abs())));
    }
    (t, e)
}

/// The measured and predicted growth of the `table2` run.
pub fn table2_growth(s: &SimResults, fr: &FreqResults) -> Growth {
    let t2 = &fr.table2_analysis;
    let pole = t2
        .econ
        .as_ref()
        .and_then(|e| e.growing_poles.poles.first())
        .or(t2.delayed.growing_poles.poles.first())
        .copied();
    let (pe, pf) = pole.map_or((f64::NAN, f64::NAN), |p| (p.efold_s, p.f_hz));
    let win = if pf.is_finite() && pf > 0.0 {
        1.0 / pf
    } else {
        600.0
    };
    let (t, e) = envelope(&s.table2, win);
    // Fit ln e = a + t/tau over the last half of the envelope.
    let h = t.len() / 2;
    let (ts, ls): (Vec<f64>, Vec<f64>) = t[h..]
        .iter()
        .zip(&e[h..])
        .filter(|(_, v)| **v > 0.0)
        .map(|(a, v)| (*a, v.ln()))
        .unzip();
    let meas = if ts.len() >= 2 {
        let n = ts.len() as f64;
        let mt = ts.iter().sum::<f64>() / n;
        let ml = ls.iter().sum::<f64>() / n;
        let sxy: f64 = ts.iter().zip(&ls).map(|(a, b)| (a - mt) * (b - ml)).sum();
        let sxx: f64 = ts.iter().map(|a| (a - mt).powi(2)).sum();
        sxx / sxy
    } else {
        f64::NAN
    };
    Growth {
        efold_measured_s: meas,
        efold_predicted_s: pe,
        f_predicted_hz: pf,
        stopped_s: s.table2.simulated_s(),
        diverged: matches!(s.table2.outcome, Outcome::Diverged { .. }),
    }
}

/// Numbers measured on the runs.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SimNumbers {
    /// Suppression near 1 Hz (time domain vs prediction).
    pub suppression_1hz: BandRatio,
    /// Largest locked ASD between 1 and 100 Hz (Hz/sqrt(Hz)) and where.
    pub locked_max_1_100: (f64, f64),
    /// Economized / high-fidelity locked ASD, geometric mean over the common bins in
    /// 0.1..3 Hz (a factor), and the bins used.
    pub econ_over_hifi: (f64, usize),
    /// Wall time / simulated time, high-fidelity (fast run) and economized.
    pub slowdown_hifi: f64,
    /// Economized run's wall time / simulated time.
    pub slowdown_econ: f64,
    /// Samples per second, high-fidelity.
    pub hifi_samples_per_s: f64,
    /// Samples per second, economized.
    pub econ_samples_per_s: f64,
    /// Lock transient of the economized run (Hz).
    pub econ_lock_transient_hz: f64,
    /// After the transient (the first 20 % skipped): half peak-to-peak of the locked laser (Hz).
    pub pulling_half_pp_hz: f64,
    /// Its RMS about the mean (Hz).
    pub pulling_rms_hz: f64,
    /// Its period (s), from mean crossings.
    pub pulling_period_s: Option<f64>,
    /// Master beat note after the transient: min, max (Hz).
    pub beat_range_hz: (f64, f64),
    /// Correlation of the locked laser with the round-trip Doppler after the transient.
    pub pulling_doppler_correlation: f64,
    /// The `table2` growth.
    pub table2: Growth,
    /// The lock-time ensemble: (start s, transient Hz).
    pub lock_ensemble: Vec<(f64, f64)>,
}

/// Computes [`SimNumbers`].
pub fn numbers(s: &SimResults, sp: &Spectra, fr: &FreqResults) -> SimNumbers {
    let sup = band_ratio(sp, fr, 1.0);
    let (mut lmax, mut lf) = (0.0, f64::NAN);
    for (i, &f) in sp.f.iter().enumerate() {
        if (1.0..=100.0).contains(&f) && sp.locked[i] > lmax {
            lmax = sp.locked[i];
            lf = f;
        }
    }
    // Econ vs hifi on common bins: interpolate the hifi spectrum (log-log) at the econ bins.
    let mut acc = 0.0;
    let mut nb = 0usize;
    for (i, &f) in sp.econ_f.iter().enumerate() {
        if !(0.1..=3.0).contains(&f) {
            continue;
        }
        let j = sp.f.partition_point(|&g| g < f);
        if j == 0 || j >= sp.f.len() {
            continue;
        }
        let (f0, f1) = (sp.f[j - 1].ln(), sp.f[j].ln());
        let w = (f.ln() - f0) / (f1 - f0);
        let lh = sp.locked[j - 1].ln() * (1.0 - w) + sp.locked[j].ln() * w;
        acc += sp.econ_locked[i].ln() - lh;
        nb += 1;
    }
    let e = &s.econ;
    let skip = 0.2 * e.simulated_s();
    let m = after(e, "master", skip);
    let d = after(e, "doppler", skip);
    let b = after(e, "beat_master", skip);
    let (mn, mx) = min_max(&m);
    let mean = m.iter().sum::<f64>() / m.len().max(1) as f64;
    let rms = (m.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / m.len().max(1) as f64).sqrt();
    let corr = correlation(&m, &d);
    SimNumbers {
        suppression_1hz: sup,
        locked_max_1_100: (lmax, lf),
        econ_over_hifi: ((acc / nb.max(1) as f64).exp(), nb),
        slowdown_hifi: s.hifi_fast.wall_s / s.hifi_fast.simulated_s(),
        slowdown_econ: e.wall_s / e.simulated_s(),
        hifi_samples_per_s: s.hifi_fast.simulated_s() * s.hifi_fast.sample_rate_hz
            / s.hifi_fast.wall_s,
        econ_samples_per_s: e.simulated_s() * e.sample_rate_hz / e.wall_s,
        econ_lock_transient_hz: lock_transient(e),
        pulling_half_pp_hz: 0.5 * (mx - mn),
        pulling_rms_hz: rms,
        pulling_period_s: measured_period(&m, 1.0 / e.saved_rate_hz),
        beat_range_hz: min_max(&b),
        pulling_doppler_correlation: corr,
        table2: table2_growth(s, fr),
        lock_ensemble: s.lock_ensemble.clone(),
    }
}

pub(super) fn min_max(x: &[f64]) -> (f64, f64) {
    x.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        })
}

pub(super) fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n < 2 {
        return f64::NAN;
    }
    let ma = a[..n].iter().sum::<f64>() / n as f64;
    let mb = b[..n].iter().sum::<f64>() / n as f64;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (x, y) = (a[i] - ma, b[i] - mb);
        sab += x * y;
        saa += x * x;
        sbb += y * y;
    }
    sab / (saa * sbb).sqrt()
}

/// The pulling estimate from a Doppler series (Parseval, no spectral settings): the
/// round-trip Doppler `2 D` through `G/(1+L)`, RMS.
pub fn pulling_estimate(fr: &FreqResults, d: &DopplerSeries) -> f64 {
    // Remove the line through the end points, so that the FFT's periodic extension has no
    // step (a step would leak into every bin through the loop's large gain near its UGF).
    let n = d.one_way_hz.len();
    let (a, b) = (d.one_way_hz[0], d.one_way_hz[n.saturating_sub(1)]);
    let rt: Vec<f64> = d
        .one_way_hz
        .iter()
        .enumerate()
        .map(|(i, x)| 2.0 * (x - a - (b - a) * i as f64 / (n.max(2) - 1) as f64))
        .collect();
    pulling_from_series(&fr.lp, d.dt, &rt)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn period_of_a_sine() {
        let dt = 10.0;
        let x: Vec<f64> = (0..8640)
            .map(|i| (2.0 * std::f64::consts::PI * i as f64 * dt / 5400.0).sin() * 1e6)
            .collect();
        let p = measured_period(&x, dt).unwrap();
        assert!((p - 5400.0).abs() < 0.01 * 5400.0, "{p}");
    }
}
