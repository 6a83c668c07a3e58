//! Axis ranges and ticks: 1-2-5 linear steps, degree steps, decades and mantissas.

use super::{Axis, Scale};

fn axis_coord(scale: Scale, v: f64) -> Option<f64> {
    match scale {
        Scale::Linear => v.is_finite().then_some(v),
        Scale::Log10 => (v.is_finite() && v > 0.0).then(|| v.log10()),
    }
}

/// One tick on an axis: its value, its label (minor ticks have none), and whether it is a
/// major tick (drawn with a stronger grid line).
#[derive(Clone, Debug, PartialEq)]
pub struct Tick {
    pub value: f64,
    pub label: Option<String>,
    pub major: bool,
}

/// `10^e` as the f64 nearest to the exact power (powi accumulates rounding errors).
fn pow10(e: i32) -> f64 {
    format!("1e{e}").parse().unwrap_or(f64::NAN)
}

/// The automatic range of an axis from its data values: for `Log10`, whole decades
/// `10^floor(log10 min) .. 10^ceil(log10 max)` over the positive finite values; for
/// `Linear`, `min..max` widened by 4 % of the span on each side (a constant `v` gives
/// `v ± |v|/10`, and 0 gives `-1..1`). `None` if there is no usable value.
///
/// ```
/// use armlock::plot::{auto_range, Scale};
/// let r = auto_range(Scale::Log10, [0.0, -1.0, f64::NAN, 2e-3, 50.0]).unwrap();
/// assert_eq!(r, (1e-3, 1e2));
/// ```
pub fn auto_range(scale: Scale, values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in values {
        if axis_coord(scale, v).is_some() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if lo > hi {
        return None;
    }
    match scale {
        Scale::Log10 => {
            // The slack keeps exact powers of ten (whose log10 may be off by an ulp) on their
            // own decade instead of adding an empty one.
            let e0 = (lo.log10() + 1e-9).floor() as i32;
            let mut e1 = (hi.log10() - 1e-9).ceil() as i32;
            if e1 <= e0 {
                e1 = e0 + 1;
            }
            Some((pow10(e0), pow10(e1)))
        }
        Scale::Linear => {
            let span = hi - lo;
            if span <= 1e-12 * lo.abs().max(hi.abs()) || span == 0.0 {
                let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
                Some((lo - pad, hi + pad))
            } else {
                Some((lo - 0.04 * span, hi + 0.04 * span))
            }
        }
    }
}

/// Minus sign as U+2212 in tick labels (typographically right, DejaVu has it).
fn minus(s: String) -> String {
    s.replace('-', "\u{2212}")
}

fn trim_mantissa(s: &str) -> String {
    // "2.500e-7" -> "2.5e-7", "3.000" -> "3"
    let (m, e) = match s.find('e') {
        Some(i) => (&s[..i], &s[i..]),
        None => (s, ""),
    };
    let m = if m.contains('.') {
        m.trim_end_matches('0').trim_end_matches('.')
    } else {
        m
    };
    format!("{m}{e}")
}

/// A number in the shortest sensible plain or scientific form (6 significant digits max).
pub(crate) fn fmt_g(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    let s = if (1e-3..1e6).contains(&a) {
        let dec = (5 - a.log10().floor() as i32).max(0) as usize;
        trim_mantissa(&format!("{v:.dec$}"))
    } else {
        trim_mantissa(&format!("{v:.5e}"))
    };
    minus(s)
}

fn superscript(e: i32) -> String {
    const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::from("10");
    if e < 0 {
        s.push('⁻');
    }
    for c in e.unsigned_abs().to_string().chars() {
        s.push(SUP[c as usize - '0' as usize]);
    }
    s
}

/// The most ticks a fixed step may make (an explicit step or the degree axis's 45 deg).
const MAX_STEP_TICKS: f64 = 200.0;

/// Every axis gets at least this many labelled ticks: two intervals to read the scale from.
pub(crate) const MIN_LABELS: usize = 3;

/// Number of labelled ticks.
pub(crate) fn labelled(t: &[Tick]) -> usize {
    t.iter().filter(|t| t.label.is_some()).count()
}

/// Ticks of a linear axis over `r` drawn `len` px long, about one per `spacing` px, and at
/// least [`MIN_LABELS`] whatever the range (a finer 1-2-5 step if the first has fewer).
pub(crate) fn linear_ticks(r: (f64, f64), len: f64, spacing: f64) -> Vec<Tick> {
    linear_ticks_min(r, len, spacing, MIN_LABELS)
}

/// As [`linear_ticks`] with at least `min` labels (2 only for labels too long for three).
pub(crate) fn linear_ticks_min(r: (f64, f64), len: f64, spacing: f64, min: usize) -> Vec<Tick> {
    let mut step = auto_step(r, len, spacing, if min < MIN_LABELS { 1.0 } else { 2.0 });
    let mut t = linear_ticks_step(r, step);
    // Two intervals of the auto step can straddle fewer than three multiples (a range of
    // -0.65..0.65 with step 1 holds only 0): refine 1 -> 0.5 -> 0.2 -> 0.1 until enough.
    for _ in 0..12 {
        if labelled(&t) >= min {
            break;
        }
        step = finer_step(step);
        t = linear_ticks_step(r, step);
    }
    t
}

/// The next smaller step of the 1-2-5 series.
fn finer_step(s: f64) -> f64 {
    let mag = pow10((s.log10() + 1e-9).floor() as i32);
    let m = (s / mag).round();
    if m >= 5.0 {
        2.0 * mag
    } else if m >= 2.0 {
        mag
    } else {
        0.5 * mag
    }
}

/// A 1-2-5 step giving about one tick per `spacing` px, at least `n_min` intervals.
fn auto_step(r: (f64, f64), len: f64, spacing: f64, n_min: f64) -> f64 {
    let (lo, hi) = r;
    let n = (len / spacing).max(n_min);
    let raw = (hi - lo) / n;
    let mag = pow10(raw.log10().floor() as i32);
    let nrm = raw / mag;
    mag * if nrm <= 1.0 {
        1.0
    } else if nrm <= 2.0 {
        2.0
    } else if nrm <= 5.0 {
        5.0
    } else {
        10.0
    }
}

/// Ticks at the multiples of `step` inside `r`.
fn linear_ticks_step(r: (f64, f64), step: f64) -> Vec<Tick> {
    let (lo, hi) = r;
    if !(step.is_finite() && step > 0.0) {
        return Vec::new();
    }
    let k0 = (lo / step - 1e-9).ceil() as i64;
    let k1 = (hi / step + 1e-9).floor() as i64;
    let maxabs = lo.abs().max(hi.abs());
    let plain = step >= 1e-4 && maxabs < 1e6;
    let step_exp = (step.log10() + 1e-9).floor() as i32;
    // A step of 5e-k needs k decimals, 2.5e-k (not produced here) k + 1.
    (k0..=k1)
        .map(|k| {
            let mut v = k as f64 * step;
            if v.abs() < step * 1e-9 {
                v = 0.0;
            }
            let label = if plain {
                let dec = (-step_exp).max(0) as usize;
                minus(format!("{v:.dec$}"))
            } else if v == 0.0 {
                "0".to_string()
            } else {
                let e = (v.abs().log10() + 1e-9).floor() as i32;
                let dm = (e - step_exp).max(0) as usize;
                // Same number of mantissa digits on every tick (no trimming) so they line up.
                minus(format!("{v:.dm$e}"))
            };
            Tick {
                value: v,
                label: Some(label),
                major: true,
            }
        })
        .collect()
}

/// Ticks of an angle axis in degrees: multiples of 90 deg (180, 360, ... when 90 would put
/// labels closer than `min_px`; 45 when 90 gives fewer than [`MIN_LABELS`]); 1-2-5 steps
/// on a range too small even for 45.
pub(crate) fn degree_ticks(r: (f64, f64), len: f64, min_px: f64) -> Vec<Tick> {
    let span = r.1 - r.0;
    let mut step = 90.0;
    while len * step / span < min_px && step < 1e12 {
        step *= 2.0;
    }
    for s in [step, 45.0] {
        // 45 deg on a range of thousands of turns made millions of ticks (each formatted
        // and measured: seconds per figure); beyond 200 they cannot be read anyway.
        if span / s > MAX_STEP_TICKS {
            continue;
        }
        let t = linear_ticks_step(r, s);
        if labelled(&t) >= MIN_LABELS {
            return t;
        }
    }
    linear_ticks(r, len, 50.0)
}

/// Ticks of a log10 axis over `r` drawn `len` px long, labels about `spacing` px apart, at
/// least [`MIN_LABELS`] labelled: decades (every k-th when crowded), else mantissas
/// (1-2-5, or all of 1..9), else plain 1-2-5 steps of the value on a very narrow range.
pub(crate) fn log_ticks(r: (f64, f64), len: f64, spacing: f64) -> Vec<Tick> {
    let (le, he) = (r.0.log10(), r.1.log10());
    let d0 = (le - 1e-9).ceil() as i32;
    let d1 = (he + 1e-9).floor() as i32;
    let ppd = len / (he - le); // pixels per decade
    let inside = |v: f64| v >= r.0 * (1.0 - 1e-9) && v <= r.1 * (1.0 + 1e-9);
    const KS: [i32; 9] = [1, 2, 3, 4, 5, 10, 20, 50, 100];
    if d1 - d0 + 1 >= MIN_LABELS as i32 {
        let mut ki = KS
            .iter()
            .position(|&k| ppd * k as f64 >= spacing)
            .unwrap_or(KS.len() - 1);
        let count = |k: i32| (d0..=d1).filter(|d| d.rem_euclid(k) == 0).count();
        while ki > 0 && count(KS[ki]) < MIN_LABELS {
            ki -= 1;
        }
        let k = KS[ki];
        let mut ticks = Vec::new();
        let labelled_d: Vec<i32> = (d0..=d1).filter(|d| d.rem_euclid(k) == 0).collect();
        let plain = labelled_d.iter().all(|&d| (-2..=3).contains(&d));
        for d in d0..=d1 {
            let lab = d.rem_euclid(k) == 0;
            ticks.push(Tick {
                value: pow10(d),
                label: lab.then(|| {
                    if plain {
                        fmt_g(pow10(d))
                    } else {
                        superscript(d)
                    }
                }),
                major: lab,
            });
        }
        if k == 1 && ppd >= 25.0 {
            for d in (d0 - 1)..=d1 {
                for m in 2..=9 {
                    let v = m as f64 * pow10(d);
                    if inside(v) {
                        ticks.push(Tick {
                            value: v,
                            label: None,
                            major: false,
                        });
                    }
                }
            }
        }
        return ticks;
    }
    // Fewer than three decades in view: label mantissas as plain numbers, the sparsest set
    // that gives three labels, denser while the labels still fit.
    let cands: Vec<(f64, i32)> = ((le.floor() as i32 - 1)..=(he.ceil() as i32))
        .flat_map(|d| (1..=9).map(move |m| (m as f64 * pow10(d), m)))
        .filter(|&(v, _)| inside(v))
        .collect();
    let n_of = |set: &[i32]| cands.iter().filter(|(_, m)| set.contains(m)).count();
    const SETS: [&[i32]; 3] = [&[1], &[1, 2, 5], &[1, 2, 3, 4, 5, 6, 7, 8, 9]];
    let fits = |set: &[i32]| n_of(set) as f64 * spacing <= len;
    let set = SETS
        .iter()
        .rev()
        .find(|s| fits(s) && n_of(s) >= MIN_LABELS)
        .or_else(|| SETS.iter().find(|s| n_of(s) >= MIN_LABELS));
    let Some(set) = set else {
        // Less than a factor of about three: 1-2-5 steps of the value itself.
        return linear_ticks(r, len, spacing);
    };
    cands
        .into_iter()
        .map(|(v, m)| {
            let lab = set.contains(&m);
            Tick {
                value: v,
                label: lab.then(|| fmt_g(v)),
                major: lab,
            }
        })
        .collect()
}

/// The ticks of axis `ax` over `r`, `len` px long, about `spacing` px per label.
pub(crate) fn ticks_for(ax: &Axis, r: (f64, f64), len: f64, spacing: f64) -> Vec<Tick> {
    match (ax.scale, ax.step) {
        (Scale::Linear, Some(s))
            if s > 0.0 && s.is_finite() && (r.1 - r.0) / s <= MAX_STEP_TICKS =>
        {
            let t = linear_ticks_step(r, s);
            if labelled(&t) >= MIN_LABELS {
                t
            } else {
                linear_ticks(r, len, spacing)
            }
        }
        (Scale::Linear, _) if ax.degrees => degree_ticks(r, len, spacing.min(50.0) * 0.5),
        (Scale::Linear, _) => linear_ticks(r, len, spacing),
        (Scale::Log10, _) => log_ticks(r, len, spacing),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_range_is_whole_decades() {
        assert_eq!(
            auto_range(Scale::Log10, [1e-3, 0.5, 1e2, 0.0, -3.0, f64::NAN]),
            Some((1e-3, 1e2))
        );
        assert_eq!(auto_range(Scale::Log10, [2.0, 5.0]), Some((1.0, 10.0)));
        assert_eq!(auto_range(Scale::Log10, [0.0, -1.0]), None);
    }

    #[test]
    fn tick_labels() {
        let t = linear_ticks((-0.04, 1.04), 800.0, 95.0);
        let labels: Vec<_> = t.iter().filter_map(|t| t.label.clone()).collect();
        assert_eq!(labels[..2], ["0.0", "0.2"]);
        let t = log_ticks((1e-6, 1e2), 800.0, 95.0);
        assert!(t.iter().any(|t| t.label.as_deref() == Some("10⁻⁶")));
        let t = log_ticks((1e-2, 1e2), 800.0, 95.0);
        assert!(t.iter().any(|t| t.label.as_deref() == Some("0.01")));
        assert_eq!(fmt_g(2.5e-7), "2.5e\u{2212}7");
        assert_eq!(fmt_g(200.0), "200");
    }
}
