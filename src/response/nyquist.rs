//! The Nyquist stability verdict for the delayed loop (exact delay).
//!
//! The Nyquist contour runs up the imaginary axis, around poles at `s = 0` by a small
//! semicircle of radius `eps` into the right half plane, and closes by a large semicircle on
//! the right. With no open-loop right-half-plane poles (P = 0; checked, else refused), the
//! number of closed-loop right-half-plane poles equals the number `N` of *clockwise*
//! encirclements of 0 by `1 + L` along that contour, and the loop is stable iff `N = 0`.
//!
//! - The axis is walked from `eps` (or from 0 exactly when no pole sits at the origin) up to a
//!   frequency `f_end` above which `|L| < 1/2` is *proved* by a tail bound (below); the
//!   negative frequencies follow by conjugate symmetry (`L(-i w) = conj L(i w)`).
//! - Steps are adaptive: a step is halved (in `ln f`) while the phase of `1 + L` changes by
//!   more than 0.2 rad, or the phase of `L` by more than 0.5 rad while `|L| > 0.2`, or it is
//!   longer than `1/(16 tau)` in frequency for a loop with delay `tau` (the delay's phase
//!   turns by 2 pi per `1/tau`), so no loop of the locus fits between two points. At the arm
//!   nulls `L` passes through 0, where `1 + L = 1`: harmless for the winding of `1 + L`.
//! - **Tail bound**: for `w` above every root's magnitude a zpk leaf with at least as many
//!   poles as zeros obeys `|H(i w')| <= |k| prod(w' + |z|) / prod(w' - |p|)`, a bound that
//!   decreases with `w'`; sums add and products multiply such bounds (the zpk factors of a
//!   product are merged first). `|1 - exp(-s tau)| <= 2` and `|exp(-s T)| <= 1` on the right
//!   half plane. Once the bound is below 1/2, the rest of the contour (the axis beyond
//!   `f_end` and the large arc) stays in the disc `|1 + L - 1| < 1/2` and adds no winding.
//!   Condition: the controller (times a rational arm) is proper leaf by leaf after merging
//!   products, and the loop is strictly proper overall; otherwise the verdict is refused.
//! - **Limit**: at most [`MAX_EVALUATIONS`] evaluations of `L` (the presets need about 1e5);
//!   a loop whose walk needs more (roots near 1e300 Hz with a delay, whose tail starts where
//!   the delay's fine steps never end) is refused with an error, not walked for ever.

use super::{Arm, Loop};
use crate::lti::Lti;
use crate::{Error, Result};
use num_complex::Complex64;
use serde::Serialize;
use std::f64::consts::PI;

/// The most evaluations of `L` one Nyquist walk may make before it is refused.
pub const MAX_EVALUATIONS: usize = 20_000_000;

/// The outcome of the Nyquist test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NyquistVerdict {
    /// Clockwise encirclements of -1 by `L` (= closed-loop right-half-plane poles, as P = 0).
    pub encirclements: i64,
    /// `encirclements == 0`.
    pub stable: bool,
    /// Open-loop poles at the origin (indented around).
    pub origin_poles: usize,
    /// Radius of the indentation (rad/s), 0 if none.
    pub indentation_radius: f64,
    /// Frequency (Hz) up to which the axis was walked.
    pub f_end: f64,
    /// Proven bound on `|L|` above `f_end`.
    pub tail_bound: f64,
    /// The smallest `|1 + L|` met along the walk (how close the locus passes to -1).
    pub min_distance: f64,
    /// Frequency (Hz) of that closest approach.
    pub min_distance_f: f64,
    /// Number of evaluations of `L`.
    pub evaluations: usize,
    /// The winding before rounding (turns, counter-clockwise), for a check of integrality.
    pub winding_raw: f64,
}

/// Nyquist verdict for `lp`, walking the axis through the points of `grid` (Hz, sorted;
/// usually the analysis grid) plus adaptive refinement.
///
/// Refuses (an [`Error::Input`]) a loop whose controller or rational arm has right-half-plane
/// poles or poles on the imaginary axis other than at the origin, or whose tail cannot be
/// bounded (improper loop).
pub fn nyquist(lp: &Loop, grid: &[f64]) -> Result<NyquistVerdict> {
    nyquist_on_values(lp, grid, &super::margins::grid_values(lp, grid))
}

/// [`nyquist`] with `ls[i] = L(grid[i])` already evaluated
/// ([`super::margins::grid_values`]): the walk uses these values at the grid points instead
/// of evaluating `L` there again (the same numbers, so the same verdict; each still counts
/// as an evaluation).
///
/// # Panics
/// If `ls` and `grid` differ in length (a caller's bug, not input).
pub fn nyquist_on_values(lp: &Loop, grid: &[f64], ls: &[Complex64]) -> Result<NyquistVerdict> {
    assert_eq!(ls.len(), grid.len(), "one value of L per grid point");
    let mut all_poles = lp.controller.poles();
    if let Arm::Rational(t) = &lp.arm {
        all_poles.extend(t.poles());
    }
    if all_poles.iter().any(|p| p.re > 0.0) {
        return Err(Error::input(
            "controller",
            "has right-half-plane poles: the Nyquist verdict here assumes P = 0 and is refused",
        ));
    }
    let origin_poles = all_poles.iter().filter(|p| p.norm() == 0.0).count();
    if all_poles.iter().any(|p| p.re == 0.0 && p.im != 0.0) {
        return Err(Error::input(
            "controller",
            "has poles on the imaginary axis away from s = 0: not supported by the Nyquist walk",
        ));
    }

    // Tail bound: |L(iw)| <= bound_g(w) * bound_arm(w), decreasing in w.
    let mut roots_max = lp
        .controller
        .poles()
        .iter()
        .map(|p| p.norm())
        .fold(0.0, f64::max);
    roots_max = roots_max.max(
        zeros(&lp.controller)
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max),
    );
    if let Arm::Rational(t) = &lp.arm {
        roots_max = roots_max.max(t.poles().iter().map(|p| p.norm()).fold(0.0, f64::max));
        roots_max = roots_max.max(zeros(t).iter().map(|z| z.norm()).fold(0.0, f64::max));
    }
    let bound = |w: f64| -> Option<f64> {
        let bg = tail_bound(&lp.controller, w)?;
        let ba = match &lp.arm {
            Arm::Delay { .. } => 2.0,
            Arm::Rational(t) => tail_bound(t, w)?,
            Arm::Unity => 1.0,
        };
        Some(bg * ba)
    };
    let grid_top = grid.last().copied().unwrap_or(1.0);
    let mut f_end = (2.0 * roots_max / (2.0 * PI)).max(grid_top).max(1e-3);
    if !f_end.is_finite() {
        return Err(Error::input(
            "controller",
            "roots too large to bound |L| at high frequency (beyond f64): Nyquist refused",
        ));
    }
    let tail = loop {
        match bound(2.0 * PI * f_end) {
            None => {
                return Err(Error::input(
                    "controller",
                    "the loop is not proper leaf by leaf (more zeros than poles after merging \
                     products): |L| cannot be bounded at high frequency, Nyquist refused",
                ))
            }
            Some(b) if b < 0.5 => break b,
            Some(_) => {
                f_end *= 2.0;
                if f_end > 1e18 {
                    return Err(Error::input(
                        "controller",
                        "|L| does not fall below 1/2 at high frequency (not strictly proper): \
                         Nyquist refused",
                    ));
                }
            }
        }
    };

    let delay = lp.arm.tau().unwrap_or(0.0) + lp.extra_delay.abs();
    let max_df = if delay > 0.0 {
        1.0 / (16.0 * delay)
    } else {
        f64::INFINITY
    };

    let mut w = Walker {
        lp,
        evaluations: 0,
        min_distance: f64::INFINITY,
        min_distance_f: 0.0,
    };

    // Indentation around s = 0 (theta from -pi/2 to pi/2), then the positive axis.
    let mut total = 0.0;
    let eps;
    let f_start;
    if origin_poles > 0 {
        let mut scale = 2.0 * PI * grid.first().copied().unwrap_or(1e-5);
        for r in all_poles.iter().chain(zeros(&lp.controller).iter()) {
            if r.norm() > 0.0 {
                scale = scale.min(r.norm());
            }
        }
        if delay > 0.0 {
            scale = scale.min(1.0 / delay);
        }
        eps = 1e-6 * scale;
        let n = 64;
        let mut prev = w.at_s(Complex64::from_polar(eps, -PI / 2.0));
        let mut th0 = -PI / 2.0;
        for j in 1..=n {
            let th1 = -PI / 2.0 + PI * j as f64 / n as f64;
            let next = w.at_s(Complex64::from_polar(eps, th1));
            total += w.arc_step(eps, th0, th1, prev, next, 0);
            prev = next;
            th0 = th1;
        }
        f_start = eps / (2.0 * PI);
    } else {
        eps = 0.0;
        f_start = 0.0;
    }
    // The walk's fixed points, each with its grid value of L where it is a grid point.
    let mut pts: Vec<(f64, Option<Complex64>)> = vec![(f_start, None)];
    pts.extend(
        grid.iter()
            .zip(ls)
            .filter(|(&f, _)| f > f_start && f < f_end)
            .map(|(&f, &l)| (f, Some(l))),
    );
    // Continue above the grid, log-spaced, to f_end.
    let mut f = pts.last().map_or(f_start, |p| p.0).max(grid_top);
    while f < f_end {
        f = (f * 1.05).min(f_end);
        pts.push((f, None));
    }
    if pts.last().map_or(0.0, |p| p.0) < f_end {
        pts.push((f_end, None));
    }
    let at = |w: &mut Walker, (f, l): (f64, Option<Complex64>)| match l {
        Some(l) => w.with_l(Complex64::new(0.0, 2.0 * PI * f), l),
        None => w.at_f(f),
    };
    let mut pos = 0.0;
    let mut prev = at(&mut w, pts[0]);
    for k in 1..pts.len() {
        let next = at(&mut w, pts[k]);
        pos += w.axis_step(pts[k - 1].0, pts[k].0, prev, next, max_df, 0);
        prev = next;
    }
    if w.evaluations >= MAX_EVALUATIONS {
        return Err(Error::input(
            "controller",
            format!(
                "the Nyquist walk up to {f_end:e} Hz (where |L| < 1/2 is proved) needs more than \
                 {MAX_EVALUATIONS} evaluations of L: roots this far above the loop's band \
                 cannot be walked, Nyquist refused"
            ),
        ));
    }
    let end_arg = prev.0.arg();
    total += 2.0 * pos - 2.0 * end_arg;
    let winding_raw = total / (2.0 * PI);
    let encirclements = -(winding_raw.round() as i64);
    Ok(NyquistVerdict {
        encirclements,
        stable: encirclements == 0,
        origin_poles,
        indentation_radius: eps,
        f_end,
        tail_bound: tail,
        min_distance: w.min_distance,
        min_distance_f: w.min_distance_f,
        evaluations: w.evaluations,
        winding_raw,
    })
}

struct Walker<'a> {
    lp: &'a Loop,
    evaluations: usize,
    min_distance: f64,
    min_distance_f: f64,
}

/// `(1 + L, L, |L|)` at a point; `|L|` is kept because [`Walker::too_coarse`] reads it at
/// both ends of every step, and a point ends two steps.
type Pt = (Complex64, Complex64, f64);

impl Walker<'_> {
    fn at_s(&mut self, s: Complex64) -> Pt {
        let l = self.lp.open_loop_s(s);
        self.with_l(s, l)
    }

    /// The point `s` where `L(s) = l` (evaluated here or given): counted as an evaluation.
    fn with_l(&mut self, s: Complex64, l: Complex64) -> Pt {
        self.evaluations += 1;
        let w = 1.0 + l;
        let d = w.norm();
        if d < self.min_distance {
            self.min_distance = d;
            self.min_distance_f = s.im / (2.0 * PI);
        }
        (w, l, l.norm())
    }

    fn at_f(&mut self, f: f64) -> Pt {
        self.at_s(Complex64::new(0.0, 2.0 * PI * f))
    }

    /// Whether the step from `a` to `b`, over which `1 + L` turns by `turn` (rad, the value
    /// the step returns when it is not split), is too long. The phase of `L` is looked at
    /// only when that of `1 + L` does not already decide.
    fn too_coarse(turn: f64, a: Pt, b: Pt) -> bool {
        let dw = turn.abs();
        if dw.is_nan() || dw > 0.2 {
            return true;
        }
        // (`> 0.2` as before, not `<= 0.2` negated: both `|L|` NaN count as small.)
        let big = a.2.max(b.2) > 0.2;
        if !big {
            return false;
        }
        let dl = (b.1 / a.1).arg().abs();
        dl.is_nan() || dl > 0.5
    }

    /// Phase change of `1 + L` from `f0` to `f1` (Hz), subdividing as needed.
    fn axis_step(&mut self, f0: f64, f1: f64, a: Pt, b: Pt, max_df: f64, depth: u32) -> f64 {
        let may_split = depth < 60 && self.evaluations < MAX_EVALUATIONS && f1 - f0 > 1e-14 * f1;
        // A step longer than `max_df` is split whatever the phases do: they are not
        // computed for it.
        let turn = if may_split && f1 - f0 > max_df {
            None
        } else {
            Some((b.0 / a.0).arg())
        };
        match turn {
            Some(t) if !may_split || !Self::too_coarse(t, a, b) => t,
            _ => {
                let fm = if f0 > 0.0 && f1 / f0 < 1.5 || f0 == 0.0 {
                    0.5 * (f0 + f1)
                } else {
                    (f0 * f1).sqrt()
                };
                let m = self.at_f(fm);
                self.axis_step(f0, fm, a, m, max_df, depth + 1)
                    + self.axis_step(fm, f1, m, b, max_df, depth + 1)
            }
        }
    }

    /// Phase change of `1 + L` along the indentation from `th0` to `th1`.
    fn arc_step(&mut self, eps: f64, th0: f64, th1: f64, a: Pt, b: Pt, depth: u32) -> f64 {
        let turn = (b.0 / a.0).arg();
        if depth < 40 && self.evaluations < MAX_EVALUATIONS && Self::too_coarse(turn, a, b) {
            let tm = 0.5 * (th0 + th1);
            let m = self.at_s(Complex64::from_polar(eps, tm));
            return self.arc_step(eps, th0, tm, a, m, depth + 1)
                + self.arc_step(eps, tm, th1, m, b, depth + 1);
        }
        turn
    }
}

fn zeros(lti: &Lti) -> Vec<Complex64> {
    match lti {
        Lti::Zpk { zeros, .. } => zeros.clone(),
        Lti::Sum(v) | Lti::Product(v) => v.iter().flat_map(zeros).collect(),
    }
}

/// A bound on `|H(s)|` for every `s` in the right half plane with `|s| >= w`, decreasing in
/// `w`; `None` where no such bound follows from the tree (an improper leaf after merging the
/// zpk factors of each product, or `w` not above every root's magnitude).
pub fn tail_bound(h: &Lti, w: f64) -> Option<f64> {
    match h {
        Lti::Zpk { k, zeros, poles } => leaf_bound(*k, zeros, poles, w),
        Lti::Sum(v) => v.iter().map(|b| tail_bound(b, w)).sum(),
        Lti::Product(v) => {
            let (mut k, mut z, mut p) = (1.0, Vec::new(), Vec::new());
            let mut rest = 1.0;
            merge(v, &mut k, &mut z, &mut p, &mut rest, w)?;
            Some(leaf_bound(k, &z, &p, w)? * rest)
        }
    }
}

fn merge(
    v: &[Lti],
    k: &mut f64,
    z: &mut Vec<Complex64>,
    p: &mut Vec<Complex64>,
    rest: &mut f64,
    w: f64,
) -> Option<()> {
    for c in v {
        match c {
            Lti::Zpk {
                k: kc,
                zeros,
                poles,
            } => {
                *k *= kc;
                z.extend_from_slice(zeros);
                p.extend_from_slice(poles);
            }
            Lti::Product(inner) => merge(inner, k, z, p, rest, w)?,
            Lti::Sum(_) => *rest *= tail_bound(c, w)?,
        }
    }
    Some(())
}

fn leaf_bound(k: f64, zeros: &[Complex64], poles: &[Complex64], w: f64) -> Option<f64> {
    // Cancel roots exactly at the origin pairwise (s/s); the rest must be proper.
    let z0 = zeros.iter().filter(|z| z.norm() == 0.0).count();
    let p0 = poles.iter().filter(|p| p.norm() == 0.0).count();
    let c = z0.min(p0);
    let nz = zeros.len() - c;
    let np = poles.len() - c;
    if nz > np {
        return None;
    }
    let mut b = k.abs();
    let mut skip_z = c;
    for z in zeros {
        if z.norm() == 0.0 && skip_z > 0 {
            skip_z -= 1;
            continue;
        }
        b *= w + z.norm();
    }
    let mut skip_p = c;
    for p in poles {
        if p.norm() == 0.0 && skip_p > 0 {
            skip_p -= 1;
            continue;
        }
        let d = w - p.norm();
        if d <= 0.0 {
            return None;
        }
        b /= d;
    }
    if !b.is_finite() || (b == 0.0 && k != 0.0) {
        // Hundreds of roots overflowed (or underflowed) the running product: pair each
        // zero's factor with a pole's instead (the plain order above is kept where it works,
        // so that results stay bit-identical).
        b = paired_bound(k, zeros, poles, w, c);
    }
    Some(b)
}

/// [`leaf_bound`]'s product with each zero's factor paired with a pole's (no overflow for
/// hundreds of roots); `c` origin roots of each kind cancel.
fn paired_bound(k: f64, zeros: &[Complex64], poles: &[Complex64], w: f64, c: usize) -> f64 {
    let mut skip_z = c;
    let mut zs = zeros.iter().filter(move |z| {
        if z.norm() == 0.0 && skip_z > 0 {
            skip_z -= 1;
            false
        } else {
            true
        }
    });
    let mut b = k.abs();
    let mut skip_p = c;
    for p in poles {
        if p.norm() == 0.0 && skip_p > 0 {
            skip_p -= 1;
            continue;
        }
        b *= zs.next().map_or(1.0, |z| w + z.norm()) / (w - p.norm());
    }
    b
}
