//! A null-aware scan of loops with very many unity-gain crossings (LISA: 33 s arms, hundreds
//! of thousands of crossings between 2 Hz and 15 kHz), in bounded memory.
//!
//! **The walk.** Frequencies from `f_min` up: log steps (`points_per_decade`), capped in
//! linear frequency at `1 / (points_per_null * T)` where `T` is the loop's longest delay, so
//! that the delay's phase turns by at most `2 pi / points_per_null` per step and every null
//! interval (between consecutive arm or sensor nulls, about `1/T` apart) holds that many
//! points. Where the loop's *delay-free envelope* `B(f) >= |L|` (e.g. `2 |G| (|a| + |b|)`,
//! as `|P_1j| <= 2`) is below 0.8, nothing can cross unity or wind around -1, and the walk
//! takes plain log steps (a step that lands on `B >= 0.8` is retaken at the fine step).
//! Nothing is stored per sample or per crossing: counts, per-decade summaries and the `k`
//! worst crossings are kept.
//!
//! **Crossings.** A sign change of `|L| - 1` between samples is refined by Brent's method.
//! A notch (an arm null, or a sensor's own null, which for the dual and MDAL sensors is not
//! at an arm null) can dip below 1 between two samples that are both above 1: every local
//! minimum of the sampled `|L|` whose depth `d = max(neighbours) - min` is at least
//! `|L| - 1` is refined by Brent's minimiser over its two intervals (a linear notch has its
//! sampled minimum within `d` of 0; a resolved oscillation has its true minimum within `d/2`
//! of the sampled one), and a minimum below 1 gives the two crossings around it; likewise for
//! maxima below 1.
//!
//! **Nyquist.** With no open-loop right-half-plane poles (checked) and `L` finite at DC, the
//! clockwise encirclements of -1 along the whole contour are `2 (n_cw - n_ccw)`, counted from
//! the crossings of the negative real axis left of -1 on `f > 0` with their sense: `L`'s
//! imaginary part going from `-` to `+` there is clockwise. The ends add nothing: `|L| < 1/2`
//! at `f_min` (checked) and above `f_end`, where a tail bound on the rational parts proves
//! it (as in [`super::nyquist`]). Between two samples the angle of `1 + L` may change by at
//! most `max_angle_step` rad, else the step is bisected, so no crossing of the negative axis
//! goes unseen; the unwrapped angle is kept as a check (`winding_raw`).
//!
//! **Amplification.** `max |1/(1+L)|` is refined by Brent over the two intervals around each
//! of the 16 largest sampled local maxima (per-decade values are sampled, not refined).

mod open_loop;

pub use open_loop::{OpenLoop, Rotor, REANCHOR};

use super::roots::{brent_min, brent_root_from};
use crate::{Error, Result};
use num_complex::Complex64;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::f64::consts::PI;

/// Below this envelope the walk takes log steps: `|L| <= B < 1` keeps `1 + L` in the right
/// half plane (no crossing, no winding); 0.8 leaves room for `B` to grow between two log
/// steps (a rise from 0.8 to 1 within 1.2 % in frequency needs a log-slope near 20).
const ENVELOPE_SKIP: f64 = 0.8;

/// Settings of [`scan`].
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
pub struct ScanSettings {
    /// Lowest frequency (Hz); `|L|` must be below 1/2 there.
    pub f_min: f64,
    /// Log steps per decade.
    pub points_per_decade: f64,
    /// Points per null interval (`1/T`) of the fine walk.
    pub points_per_null: f64,
    /// How many of the lowest-phase-margin crossings to keep.
    pub worst_k: usize,
    /// Frequencies (Hz) at which to report the gains.
    pub named_hz: Vec<f64>,
    /// Largest change of `arg(1 + L)` between samples before bisection (rad).
    pub max_angle_step: f64,
}

impl Default for ScanSettings {
    fn default() -> Self {
        ScanSettings {
            f_min: 1e-8,
            points_per_decade: 200.0,
            points_per_null: 16.0,
            worst_k: 10,
            named_hz: vec![3e-3],
            max_angle_step: 0.5,
        }
    }
}

/// One refined unity-gain crossing.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
pub struct ScanCrossing {
    /// Frequency (Hz).
    pub f: f64,
    /// `arg L` (deg, in (-180, 180]).
    pub arg_l_deg: f64,
    /// Phase margin `180 - |arg L|` (deg).
    pub phase_margin_deg: f64,
    /// Whether `|L|` rises through 1 with frequency.
    pub rising: bool,
}

/// One decade's summary.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
pub struct BandSummary {
    /// The decade's lower edge (Hz).
    pub f_lo: f64,
    /// Crossings in the decade.
    pub crossings: u64,
    /// The crossing with the smallest phase margin in it.
    pub worst: Option<ScanCrossing>,
    /// The largest sampled noise amplification `|1/(1+L)|` in the decade, and where.
    pub max_amplification: f64,
    /// Where (Hz).
    pub max_amplification_f: f64,
}

/// The gains at a named frequency.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
pub struct NamedGain {
    /// Frequency (Hz).
    pub f: f64,
    /// `|L|`.
    pub open_loop: f64,
    /// `|G|`.
    pub controller: f64,
    /// `|1/(1+L)|`.
    pub suppression: f64,
}

/// What [`scan`] found.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
pub struct ScanReport {
    /// Number of unity-gain crossings.
    pub crossings: u64,
    /// The lowest crossing (the lower UGF).
    pub lower_ugf: Option<ScanCrossing>,
    /// The highest crossing (the upper UGF).
    pub upper_ugf: Option<ScanCrossing>,
    /// The `worst_k` crossings with the smallest phase margins, smallest first.
    pub worst: Vec<ScanCrossing>,
    /// Per decade (keyed by `floor(log10 f)`).
    pub bands: BTreeMap<i32, BandSummary>,
    /// `max |1/(1+L)|`, refined, and where (Hz).
    pub max_amplification: f64,
    /// Where (Hz).
    pub max_amplification_f: f64,
    /// The named frequencies' gains.
    pub named: Vec<NamedGain>,
    /// Clockwise encirclements of -1 (= closed-loop RHP poles, P = 0).
    pub encirclements: i64,
    /// `encirclements == 0`.
    pub stable: bool,
    /// Negative-real-axis crossings left of -1 on `f > 0`: clockwise, counter-clockwise.
    pub axis_crossings: (u64, u64),
    /// The unwrapped winding of `1 + L` on `f_min..f_end` (turns, counter-clockwise): a check.
    pub winding_raw: f64,
    /// Where the walk ended (Hz) and the proven bound on `|L|` above it.
    pub f_end: f64,
    /// The tail bound above `f_end`.
    pub tail_bound: f64,
    /// Evaluations of `L`.
    pub evaluations: u64,
}

struct Acc<'a> {
    s: &'a ScanSettings,
    count: u64,
    lower: Option<ScanCrossing>,
    upper: Option<ScanCrossing>,
    worst: Vec<ScanCrossing>,
    bands: BTreeMap<i32, BandSummary>,
    on_crossing: &'a mut dyn FnMut(&ScanCrossing),
}

fn decade(f: f64) -> i32 {
    f.log10().floor() as i32
}

impl Acc<'_> {
    fn band(&mut self, f: f64) -> &mut BandSummary {
        let d = decade(f);
        self.bands.entry(d).or_insert_with(|| BandSummary {
            f_lo: 10f64.powi(d),
            crossings: 0,
            worst: None,
            max_amplification: 0.0,
            max_amplification_f: f,
        })
    }

    fn push(&mut self, c: ScanCrossing) {
        (self.on_crossing)(&c);
        self.count += 1;
        if self.lower.is_none_or(|l| c.f < l.f) {
            self.lower = Some(c);
        }
        if self.upper.is_none_or(|u| c.f > u.f) {
            self.upper = Some(c);
        }
        let b = self.band(c.f);
        b.crossings += 1;
        if b.worst
            .is_none_or(|w| c.phase_margin_deg < w.phase_margin_deg)
        {
            b.worst = Some(c);
        }
        let k = self.s.worst_k;
        if k > 0
            && (self.worst.len() < k || c.phase_margin_deg < self.worst[k - 1].phase_margin_deg)
        {
            let at = self
                .worst
                .partition_point(|w| w.phase_margin_deg <= c.phase_margin_deg);
            self.worst.insert(at, c);
            self.worst.truncate(k);
        }
    }
}

/// `|z|` as `sqrt(re^2 + im^2)`: `hypot` (what `Complex64::norm` calls) was 13 % of a LISA
/// scan; it is only needed where the square would overflow or underflow.
#[inline]
pub(crate) fn mag(z: Complex64) -> f64 {
    let q = z.norm_sqr();
    if q.is_normal() {
        q.sqrt()
    } else {
        z.norm()
    }
}

/// Scans `lp` (see the module documentation). `progress(done, total)` is called every few
/// thousand samples; `on_crossing` sees every refined crossing (in walk order, which is
/// increasing frequency except that the two crossings around a refined notch come together).
///
/// Errors ([`Error::Input`]) for a loop with open-loop right-half-plane or imaginary-axis
/// poles, `|L(f_min)| >= 1/2`, or no provable tail.
pub fn scan_with(
    lp: &impl OpenLoop,
    s: &ScanSettings,
    progress: &dyn Fn(u64, u64),
    on_crossing: &mut dyn FnMut(&ScanCrossing),
) -> Result<ScanReport> {
    walk(lp, s, progress, on_crossing, true)
}

/// The Nyquist verdict of [`scan`] alone (what a pre-run stability warning needs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ScanVerdict {
    /// Clockwise encirclements of -1.
    pub encirclements: i64,
    /// `encirclements == 0`.
    pub stable: bool,
    /// Negative-real-axis crossings left of -1: clockwise, counter-clockwise.
    pub axis_crossings: (u64, u64),
    /// Evaluations of `L`.
    pub evaluations: u64,
}

/// The encirclement count of [`scan`] without refining crossings, notches or the
/// amplification: the same walk (the same samples and angle bisections, so the same count
/// and verdict) in about half the evaluations. Errors as [`scan`].
pub fn verdict(lp: &impl OpenLoop, s: &ScanSettings) -> Result<ScanVerdict> {
    let r = walk(lp, s, &|_, _| {}, &mut |_| {}, false)?;
    Ok(ScanVerdict {
        encirclements: r.encirclements,
        stable: r.stable,
        axis_crossings: r.axis_crossings,
        evaluations: r.evaluations,
    })
}

/// The walk of [`scan_with`]; with `refine == false` only the samples and the angle are
/// computed (no crossings, notches, amplification: those fields stay empty).
fn walk(
    lp: &impl OpenLoop,
    s: &ScanSettings,
    progress: &dyn Fn(u64, u64),
    on_crossing: &mut dyn FnMut(&ScanCrossing),
    refine_all: bool,
) -> Result<ScanReport> {
    if lp.open_loop_poles().iter().any(|p| p.re >= 0.0) {
        return Err(Error::input(
            "controller",
            "has poles in the right half plane or on the imaginary axis (incl. s = 0): the scan's \
             Nyquist count assumes P = 0 and L finite at DC",
        ));
    }
    if !(s.f_min > 0.0 && s.f_min.is_finite()) {
        return Err(Error::input(
            "scan.f_min",
            format!("must be finite and > 0 Hz, got {}", s.f_min),
        ));
    }
    // The end of the walk: the tail bound proves |L| < 1/2 beyond it.
    let mut f_end = (2.0 * lp.roots_max() / (2.0 * PI))
        .max(1.0)
        .max(2.0 * s.f_min);
    let tail = loop {
        match lp.tail(2.0 * PI * f_end) {
            Some(b) if b < 0.5 => break b,
            Some(_) if f_end < 1e15 => f_end *= 2.0,
            _ => return Err(Error::input(
                "controller",
                "|L| cannot be bounded below 1/2 at high frequency (improper loop): scan refused",
            )),
        }
    };

    let evals = std::cell::Cell::new(0u64);
    // The last evaluation: a refined crossing's `L` is usually the root finder's last point.
    let last = std::cell::Cell::new((f64::NAN, Complex64::new(0.0, 0.0)));
    let ev = |f: f64| {
        evals.set(evals.get() + 1);
        let r = lp.eval_env(f);
        last.set((f, r.0));
        r
    };
    // The walk's fine samples: the delay phasors advanced by rotation (`Rotor`).
    let mut rotor = Rotor::new();
    let mut ev_walk = |f: f64| {
        evals.set(evals.get() + 1);
        let r = lp.eval_env_walk(f, &mut rotor);
        last.set((f, r.0));
        r
    };
    let ln_abs = |f: f64| mag(ev(f).0).ln();
    let mut acc = Acc {
        s,
        count: 0,
        lower: None,
        upper: None,
        worst: Vec::with_capacity(s.worst_k + 1),
        bands: BTreeMap::new(),
        on_crossing,
    };
    let crossing_at = |f: f64, rising: bool| {
        let (fl, l) = last.get();
        let l = if fl == f { l } else { ev(f).0 };
        let a = l.arg().to_degrees();
        ScanCrossing {
            f,
            arg_l_deg: a,
            phase_margin_deg: 180.0 - a.abs(),
            rising,
        }
    };
    // Between two points whose `ln |L|` is known (the walk's samples, a refined extremum).
    let refine = |a: (f64, f64), b: (f64, f64)| brent_root_from(ln_abs, a, b, 1e-12 * b.0);

    let r_log = 10f64.powf(1.0 / s.points_per_decade.max(1.0));
    let delay = lp.max_delay();
    let df_fine = if delay > 0.0 {
        1.0 / (s.points_per_null.max(2.0) * delay)
    } else {
        f64::INFINITY
    };

    let (mut f0, (mut l0, mut b0)) = (s.f_min, ev(s.f_min));
    let mut m0 = mag(l0);
    if m0 >= 0.5 {
        return Err(Error::input(
            "scan.f_min",
            format!(
                "|L| = {m0:.3e} at f_min = {} Hz; the scan needs |L| < 1/2 there (lower f_min)",
                s.f_min
            ),
        ));
    }
    // The previous sample (for local extrema) and the angle bookkeeping.
    let mut prev: Option<(f64, f64)> = None; // (f, |L|) of the sample before f0
    let (mut cw, mut ccw) = (0u64, 0u64);
    let mut wind = 0.0f64;
    // Noise amplification: the 16 largest sampled local maxima, refined at the end.
    const AMP_CANDIDATES: usize = 16;
    let mut amp_cands: Vec<(f64, f64, f64)> = Vec::with_capacity(AMP_CANDIDATES + 1);
    let mut amp_prev = (s.f_min, 0.0f64);
    let mut amp0 = 1.0 / mag(1.0 + l0);
    let mut best_sample = (amp0, s.f_min);
    // The decade of the last sample (edges, Hz) and its sampled maximum amplification.
    let (mut band_edges, mut band_max) = ((f64::INFINITY, 0.0), 0.0f64);
    let mut last_report = 0u64;
    // `tan(max_step)` for the quadrant test of `walk_angle`, where it applies (0 < step < pi/2).
    let angle_step = (
        s.max_angle_step,
        if s.max_angle_step > 0.0 && s.max_angle_step < 1.5 {
            s.max_angle_step.tan()
        } else {
            f64::NAN
        },
    );
    let total = 1_000_000u64;

    while f0 < f_end {
        // Next sample: a log step where the envelope is small, else the fine step. Where
        // the envelope at f0 already asks for the fine step the log step is not evaluated
        // (it would be retaken whatever its envelope).
        let mut f1 = (f0 * r_log).min(f_end);
        let fine = f1 - f0 > df_fine;
        let e1 = if fine && b0 >= ENVELOPE_SKIP {
            f1 = f0 + df_fine;
            ev_walk(f1)
        } else {
            let e = ev(f1);
            if fine && e.1 >= ENVELOPE_SKIP {
                f1 = f0 + df_fine;
                ev_walk(f1)
            } else {
                e
            }
        };
        let (l1, b1) = e1;
        let m1 = mag(l1);

        if refine_all {
            // Unity crossings between samples.
            if (m0 < 1.0) != (m1 < 1.0) {
                let f = refine((f0, m0.ln()), (f1, m1.ln()));
                acc.push(crossing_at(f, m1 > m0));
            }
            // A hidden notch (or bump) at the previous sample f0.
            if let Some((fp, mp)) = prev {
                let same_side = (mp < 1.0) == (m0 < 1.0) && (m0 < 1.0) == (m1 < 1.0);
                if same_side {
                    let above = m0 >= 1.0;
                    let is_ext = if above {
                        m0 < mp && m0 <= m1
                    } else {
                        m0 > mp && m0 >= m1
                    };
                    let depth = if above {
                        mp.max(m1) - m0
                    } else {
                        m0 - mp.min(m1)
                    };
                    if is_ext && depth >= (m0 - 1.0).abs() {
                        let sign = if above { 1.0 } else { -1.0 };
                        let (fx, vx) = brent_min(|f| sign * ln_abs(f), fp, f1, 1e-12 * f1);
                        if (sign * vx < 0.0) == above {
                            // sign * vx is ln |L(fx)| exactly (sign is +-1).
                            let fa = refine((fp, mp.ln()), (fx, sign * vx));
                            let fb = refine((fx, sign * vx), (f1, m1.ln()));
                            acc.push(crossing_at(fa, !above));
                            acc.push(crossing_at(fb, above));
                        }
                    }
                }
            }
        }
        // Winding: negative-real-axis crossings left of -1, with bisection.
        walk_angle(
            &ev, f0, l0, f1, l1, angle_step, 40, &mut cw, &mut ccw, &mut wind,
        );

        if refine_all {
            let amp = 1.0 / mag(1.0 + l1);
            if amp > best_sample.0 {
                best_sample = (amp, f1);
            }
            // The decade's map entry only when the decade changes or its maximum grows
            // (`log10` and a map lookup per sample were 3 % of a scan); strictly inside
            // the cached decade's edges (1e-12, far above `log10`'s rounding).
            let in_band = f1 >= band_edges.0 && f1 < band_edges.1;
            if !in_band || amp > band_max {
                let band = acc.band(f1);
                if amp > band.max_amplification {
                    band.max_amplification = amp;
                    band.max_amplification_f = f1;
                }
                band_max = band.max_amplification;
                if !in_band {
                    let d = decade(f1);
                    band_edges = (
                        10f64.powi(d) * (1.0 + 1e-12),
                        10f64.powi(d + 1) * (1.0 - 1e-12),
                    );
                }
            }
            if amp0 > amp_prev.1
                && amp0 >= amp
                && (amp_cands.len() < AMP_CANDIDATES || amp0 > amp_cands[AMP_CANDIDATES - 1].0)
            {
                let at = amp_cands.partition_point(|c| c.0 >= amp0);
                amp_cands.insert(at, (amp0, amp_prev.0, f1));
                amp_cands.truncate(AMP_CANDIDATES);
            }
            amp_prev = (f0, amp0);
            amp0 = amp;
        }

        prev = Some((f0, m0));
        (f0, l0, b0, m0) = (f1, l1, b1, m1);
        let done = ((f0 / f_end) * total as f64) as u64;
        if evals.get() - last_report >= 1 << 16 {
            last_report = evals.get();
            progress(done.min(total), total);
        }
    }
    progress(total, total);

    // Refine the largest sampled maxima of the amplification over their two intervals.
    let (mut amp, mut amp_f) = best_sample;
    for &(_, a, b) in &amp_cands {
        let (fx, v) = brent_min(|f| mag(1.0 + ev(f).0), a, b, 1e-13 * b);
        if 1.0 / v > amp {
            (amp, amp_f) = (1.0 / v, fx);
        }
    }
    let named = if refine_all { &s.named_hz[..] } else { &[] };
    let named = named
        .iter()
        .map(|&f| {
            let l = ev(f).0;
            NamedGain {
                f,
                open_loop: l.norm(),
                controller: lp.controller_at(f).norm(),
                suppression: 1.0 / (1.0 + l).norm(),
            }
        })
        .collect();
    let encirclements = 2 * (cw as i64 - ccw as i64);
    Ok(ScanReport {
        crossings: acc.count,
        lower_ugf: acc.lower,
        upper_ugf: acc.upper,
        worst: acc.worst,
        bands: acc.bands,
        max_amplification: amp,
        max_amplification_f: amp_f,
        named,
        encirclements,
        stable: encirclements == 0,
        axis_crossings: (cw, ccw),
        winding_raw: wind / (2.0 * PI),
        f_end,
        tail_bound: tail,
        evaluations: evals.get(),
    })
}

/// [`scan_with`] without a crossing callback.
pub fn scan(
    lp: &impl OpenLoop,
    s: &ScanSettings,
    progress: &dyn Fn(u64, u64),
) -> Result<ScanReport> {
    scan_with(lp, s, progress, &mut |_| {})
}

/// Accumulates the angle of `1 + L` from `f0` to `f1`, bisecting while it turns by more than
/// `max_step`, and counts the negative-real-axis crossings left of -1 by sense.
#[allow(clippy::too_many_arguments)]
fn walk_angle(
    ev: &impl Fn(f64) -> (Complex64, f64),
    f0: f64,
    l0: Complex64,
    f1: f64,
    l1: Complex64,
    (max_step, tan_step): (f64, f64),
    depth: u32,
    cw: &mut u64,
    ccw: &mut u64,
    wind: &mut f64,
) {
    let (w0, w1) = (1.0 + l0, 1.0 + l1);
    // arg(w1 / w0) without the division. Whether it exceeds max_step by a quadrant test
    // (Re > 0 and |Im| <= tan(max_step) Re), then `atan` of the ratio where |arg| <= pi/4:
    // `atan2` was 6 % of a scan. NaN tan_step (a step outside (0, 1.5)): `arg` for both.
    let z = w1 * w0.conj();
    let too_big = if tan_step.is_nan() {
        z.arg().abs() > max_step
    } else {
        !(z.re > 0.0 && z.im.abs() <= tan_step * z.re)
    };
    if too_big && depth > 0 {
        let fm = 0.5 * (f0 + f1);
        let lm = ev(fm).0;
        let st = (max_step, tan_step);
        walk_angle(ev, f0, l0, fm, lm, st, depth - 1, cw, ccw, wind);
        walk_angle(ev, fm, lm, f1, l1, st, depth - 1, cw, ccw, wind);
        return;
    }
    let d = if z.re > 0.0 && z.im.abs() <= z.re {
        (z.im / z.re).atan()
    } else {
        z.arg()
    };
    *wind += d;
    // With |d| <= max_step < pi/2 a crossing of the negative axis has both ends with Re < 0.
    if w0.re < 0.0 && w1.re < 0.0 && (w0.im >= 0.0) != (w1.im >= 0.0) {
        if w0.im >= 0.0 {
            *ccw += 1; // Im L from + to -: arg(1 + L) increases through pi.
        } else {
            *cw += 1;
        }
    }
}
