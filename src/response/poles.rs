//! Growing closed-loop poles of an unstable loop: roots of `1 + G(s) T(s) = 0` with `Re s > 0`.
//!
//! The exact characteristic equation is transcendental (the delay). To *find* its roots we
//! use a stated rational approximation: each pure delay `exp(-s tau)` is replaced by its
//! Pade approximant of order `[m/m]` (default m = 6; relative error below 1e-9 for
//! `|s tau| < 1` and about 1e-4 at `|s tau| = 3`), so that
//! `D(s) Q(s) + N(s) (Q(s) - Q(-s)) = 0` is a polynomial equation, with `G = N/D` built
//! from the zpk tree and `Q` the Pade denominator. Its roots come from an Aberth-Ehrlich
//! iteration (all roots at once, started on circles from the Newton polygon of the
//! coefficients, in a scaled variable `x = s / w0`). Every root with `Re s > 0` is then
//! polished by Newton's method on the **exact** equation `1 + L(s) = 0` and kept only if it
//! converges there with `Re s > 0`: the reported poles are roots of the exact equation, the
//! approximation only seeds them. Where the approximation is poor (`|s| tau` large, e.g. a
//! loop made unstable near its upper UGF by an extra delay) Newton is also started just right
//! of every local minimum of `|1 + L|` below 1 on the axis. [`PoleSearch::approximation`] says
//! how the roots were seeded; [`ClosedLoopPole::approx_valid`] whether a root came from the
//! approximation where it is accurate.
//!
//! **Limits.** A characteristic polynomial above [`MAX_POLY_DEGREE`], or one whose
//! coefficients overflow (a gain of 1e300, roots near 1e300 rad/s, hundreds of stages), is not
//! solved: [`PoleSearch::diagnostic`] says so and only the axis seeds are polished. The
//! Nyquist verdict, which needs no polynomial, stands either way.

use super::grid::{check_grid, frequency_grid, GridSettings};
use super::{Arm, Loop};
use crate::lti::Lti;
use num_complex::Complex64;
use serde::Serialize;
use std::f64::consts::PI;

type C = Complex64;

/// The largest characteristic-polynomial degree solved by Aberth's iteration (each
/// iteration costs `degree^2`; the presets need about 30).
pub const MAX_POLY_DEGREE: usize = 512;

/// A closed-loop pole of the exact delayed loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ClosedLoopPole {
    /// Real part of `s` (1/s); > 0 for a growing pole.
    pub re: f64,
    /// Imaginary part of `s` (rad/s).
    pub im: f64,
    /// Oscillation frequency `|Im s| / 2 pi` (Hz).
    pub f_hz: f64,
    /// e-folding (growth) time `1 / Re s` (s).
    pub efold_s: f64,
    /// `|1 + L(s)|` at the polished root.
    pub residual: f64,
    /// Whether the root was seeded by the rational approximation where it is accurate
    /// (`|s| tau <= 3`); `false` for roots seeded elsewhere or from a minimum of `|1 + L|`.
    pub approx_valid: bool,
}

/// The result of [`growing_poles`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoleSearch {
    /// The rational approximation that seeded the roots, in words.
    pub approximation: String,
    /// Degree of the characteristic polynomial.
    pub degree: usize,
    /// Right-half-plane poles of the exact equation (conjugates listed separately), by
    /// decreasing growth rate.
    pub poles: Vec<ClosedLoopPole>,
    /// Why the poles could not all be named (e.g. "cannot name poles: coefficients
    /// overflow"), if so; `poles` then holds only those found from the axis seeds.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub diagnostic: Option<String>,
}

impl PoleSearch {
    /// Number of right-half-plane poles found (to compare with the Nyquist count).
    pub fn count(&self) -> usize {
        self.poles.len()
    }
}

/// Finds the closed-loop poles with `Re s > 0` of `lp` (see the module doc), seeding with
/// Pade `[m/m]` approximants of the delays (`pade_order = m`, 1..=10).
pub fn growing_poles(lp: &Loop, pade_order: usize) -> PoleSearch {
    let m = pade_order.clamp(1, 10);
    let w0 = scale(lp);
    let (n, d) = num_den(&lp.controller, w0);
    let pade = |tau: f64| -> (Vec<C>, Vec<C>) {
        // Q(s tau) and Q(-s tau), as polynomials in x = s / w0.
        let c = pade_coeffs(m);
        let a = w0 * tau;
        let q: Vec<C> = c
            .iter()
            .enumerate()
            .map(|(k, ck)| C::new(ck * a.powi(k as i32), 0.0))
            .collect();
        let qm: Vec<C> = q
            .iter()
            .enumerate()
            .map(|(k, v)| if k % 2 == 1 { -v } else { *v })
            .collect();
        (q, qm)
    };
    let one = vec![C::new(1.0, 0.0)];
    // Extra delay: exp(-s T) ~ Q(-sT)/Q(sT).
    let (qe, qem) = if lp.extra_delay != 0.0 {
        pade(lp.extra_delay)
    } else {
        (one.clone(), one.clone())
    };
    // Arm T = Na / Da.
    let (na, da) = match &lp.arm {
        Arm::Delay { tau } => {
            let (q, qm) = pade(*tau);
            (sub(&q, &qm), q)
        }
        Arm::Rational(t) => num_den(t, w0),
        Arm::Unity => (one.clone(), one.clone()),
    };
    let chi = add(&mul(&mul(&d, &da), &qe), &mul(&mul(&n, &na), &qem));
    let delay = lp.arm.tau().unwrap_or(0.0) + lp.extra_delay.abs();
    let degree = chi.len().saturating_sub(1);
    let mut diagnostic = None;
    let roots = if !w0.is_finite() || chi.iter().any(|c| !(c.re.is_finite() && c.im.is_finite())) {
        diagnostic = Some(format!(
            "cannot name poles: coefficients overflow (characteristic polynomial of degree \
             {degree} has non-finite coefficients: gains, roots or stage counts too large)"
        ));
        Vec::new()
    } else if degree > MAX_POLY_DEGREE {
        diagnostic = Some(format!(
            "cannot name poles: characteristic polynomial of degree {degree} is above the \
             {MAX_POLY_DEGREE} solved"
        ));
        Vec::new()
    } else {
        aberth(&chi)
    };
    let mut seeds: Vec<(C, bool)> = roots
        .into_iter()
        .map(|x| x * w0)
        .filter(|s0| s0.re > 0.0 && s0.re.is_finite() && s0.im.is_finite())
        .map(|s0| (s0, s0.norm() * delay <= 3.0))
        .collect();
    // Extra seeds where the approximation is poor: just right of every local minimum of
    // |1 + L| on the axis below 1 (a growing pole close to the axis makes one). Skipped for
    // an arm whose grid would be too large (the grid's own limit).
    let gs = GridSettings::default();
    let grid = if check_grid(&gs, lp.arm.tau()).is_ok() {
        frequency_grid(&gs, &lp.nulls(gs.f_max))
    } else {
        Vec::new()
    };
    let d: Vec<f64> = grid
        .iter()
        .map(|&f| (1.0 + lp.open_loop(f)).norm())
        .collect();
    for i in 1..d.len().saturating_sub(1) {
        if d[i] < 1.0 && d[i] <= d[i - 1] && d[i] <= d[i + 1] {
            let w = 2.0 * PI * grid[i];
            seeds.push((C::new(0.01 * w, w), false));
        }
    }
    // The system is real: every complex root's conjugate is a root too (axis seeds find only
    // the upper one).
    let conj: Vec<(C, bool)> = seeds.iter().map(|(s0, v)| (s0.conj(), *v)).collect();
    seeds.extend(conj);
    let mut poles: Vec<ClosedLoopPole> = Vec::new();
    for (s0, valid) in seeds {
        if let Some(s) = newton_exact(lp, s0) {
            if s.re > 0.0 {
                let dup = poles
                    .iter()
                    .any(|p| (C::new(p.re, p.im) - s).norm() <= 1e-7 * s.norm().max(1e-300));
                if !dup {
                    poles.push(ClosedLoopPole {
                        re: s.re,
                        im: s.im,
                        f_hz: s.im.abs() / (2.0 * PI),
                        efold_s: 1.0 / s.re,
                        residual: (1.0 + lp.open_loop_s(s)).norm(),
                        approx_valid: valid,
                    });
                }
            }
        }
    }
    poles.sort_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));
    let approximation = if delay > 0.0 {
        format!(
            "each delay exp(-s tau) replaced by its [{m}/{m}] Pade approximant (accurate for |s| tau < 1), \
             plus seeds at the minima of |1+L| on the axis; roots polished by Newton on the exact \
             equation 1 + L(s) = 0"
        )
    } else {
        "none (rational loop; roots polished on 1 + L(s) = 0)".to_string()
    };
    PoleSearch {
        approximation,
        degree,
        poles,
        diagnostic,
    }
}

/// Newton's method on the exact `F(s) = 1 + L(s)` (derivative by a central difference).
fn newton_exact(lp: &Loop, s0: C) -> Option<C> {
    let f = |s: C| 1.0 + lp.open_loop_s(s);
    let mut s = s0;
    for _ in 0..100 {
        let h = 1e-7 * s.norm().max(1e-30);
        let fs = f(s);
        let df = (f(s + h) - f(s - h)) / (2.0 * h);
        if df.norm().is_nan() || df.norm() == 0.0 || !fs.norm().is_finite() {
            return None;
        }
        let step = fs / df;
        s -= step;
        if !(s.re.is_finite() && s.im.is_finite()) {
            return None;
        }
        if step.norm() <= 1e-13 * s.norm() {
            return Some(s);
        }
    }
    // Accept a root whose residual is tiny even if the step did not settle to 1e-13.
    if f(s).norm() < 1e-9 {
        Some(s)
    } else {
        None
    }
}

/// Scale `w0` (rad/s): geometric mean of the nonzero root magnitudes and `1/tau`.
fn scale(lp: &Loop) -> f64 {
    let mut logs = Vec::new();
    let mut push = |h: &Lti| {
        for r in h.poles().into_iter().chain(zeros(h)) {
            if r.norm() > 0.0 {
                logs.push(r.norm().ln());
            }
        }
    };
    push(&lp.controller);
    if let Arm::Rational(t) = &lp.arm {
        push(t);
    }
    for d in [lp.arm.tau().unwrap_or(0.0), lp.extra_delay.abs()] {
        if d > 0.0 {
            logs.push((1.0 / d).ln());
        }
    }
    if logs.is_empty() {
        1.0
    } else {
        (logs.iter().sum::<f64>() / logs.len() as f64).exp()
    }
}

fn zeros(lti: &Lti) -> Vec<C> {
    match lti {
        Lti::Zpk { zeros, .. } => zeros.clone(),
        Lti::Sum(v) | Lti::Product(v) => v.iter().flat_map(zeros).collect(),
    }
}

/// Pade `[m/m]` denominator coefficients of `exp(-x) ~ Q(-x) / Q(x)`:
/// `c_k = (2m - k)! m! / ((2m)! k! (m - k)!)`.
fn pade_coeffs(m: usize) -> Vec<f64> {
    let mut c = vec![1.0; m + 1];
    for k in 1..=m {
        // c_k / c_{k-1} = (m - k + 1) / (k (2m - k + 1))
        c[k] = c[k - 1] * (m - k + 1) as f64 / (k as f64 * (2 * m - k + 1) as f64);
    }
    c
}

/// Numerator and denominator polynomials (ascending, in `x = s / w0`) of a zpk tree.
fn num_den(h: &Lti, w0: f64) -> (Vec<C>, Vec<C>) {
    match h {
        Lti::Zpk { k, zeros, poles } => {
            let mut n = vec![C::new(*k, 0.0)];
            for z in zeros {
                n = mul(&n, &[-z, C::new(w0, 0.0)]);
            }
            let mut d = vec![C::new(1.0, 0.0)];
            for p in poles {
                d = mul(&d, &[-p, C::new(w0, 0.0)]);
            }
            (n, d)
        }
        Lti::Product(v) => v.iter().fold(
            (vec![C::new(1.0, 0.0)], vec![C::new(1.0, 0.0)]),
            |(n, d), c| {
                let (nc, dc) = num_den(c, w0);
                (mul(&n, &nc), mul(&d, &dc))
            },
        ),
        Lti::Sum(v) => {
            let parts: Vec<_> = v.iter().map(|c| num_den(c, w0)).collect();
            let mut n = vec![C::new(0.0, 0.0)];
            let mut d = vec![C::new(1.0, 0.0)];
            for (i, (ni, _)) in parts.iter().enumerate() {
                let mut term = ni.clone();
                for (j, (_, dj)) in parts.iter().enumerate() {
                    if j != i {
                        term = mul(&term, dj);
                    }
                }
                n = add(&n, &term);
            }
            for (_, dj) in &parts {
                d = mul(&d, dj);
            }
            (n, d)
        }
    }
}

fn mul(a: &[C], b: &[C]) -> Vec<C> {
    let mut r = vec![C::new(0.0, 0.0); a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            r[i + j] += x * y;
        }
    }
    r
}

fn add(a: &[C], b: &[C]) -> Vec<C> {
    let mut r = vec![C::new(0.0, 0.0); a.len().max(b.len())];
    for (i, x) in a.iter().enumerate() {
        r[i] += x;
    }
    for (i, x) in b.iter().enumerate() {
        r[i] += x;
    }
    r
}

fn sub(a: &[C], b: &[C]) -> Vec<C> {
    let nb: Vec<C> = b.iter().map(|x| -x).collect();
    add(a, &nb)
}

/// All roots of the polynomial `sum a_k x^k` (ascending coefficients) by the Aberth-Ehrlich
/// method, started on circles from the upper convex hull (Newton polygon) of `ln |a_k|`.
/// Roots at 0 (leading low-order zero coefficients) are returned exactly. A polynomial with a
/// non-finite coefficient has no roots returned (empty).
pub fn poly_roots(a: &[C]) -> Vec<C> {
    aberth(a)
}

fn aberth(a: &[C]) -> Vec<C> {
    if a.iter().any(|c| !(c.re.is_finite() && c.im.is_finite())) {
        return Vec::new();
    }
    // Trim negligible top coefficients (exact zeros) and count roots at 0.
    let mut hi = a.len();
    while hi > 0 && a[hi - 1].norm() == 0.0 {
        hi -= 1;
    }
    let mut lo = 0;
    while lo < hi && a[lo].norm() == 0.0 {
        lo += 1;
    }
    let mut roots = vec![C::new(0.0, 0.0); lo];
    if hi <= lo + 1 {
        return roots;
    }
    let p: Vec<C> = a[lo..hi].to_vec();
    let n = p.len() - 1;
    let mut z = initial_guesses(&p);
    // The hull spans 0..=n when every coefficient is finite, so this only guards the
    // iteration's indexing: pad on the unit circle, never index past the guesses.
    while z.len() < n {
        z.push(C::from_polar(1.0, 0.4 + z.len() as f64));
    }
    z.truncate(n);
    let mut done = vec![false; n];
    for _ in 0..2000 {
        let mut all = true;
        for i in 0..n {
            if done[i] {
                continue;
            }
            let ratio = newton_ratio(&p, z[i]);
            let mut sum = C::new(0.0, 0.0);
            for j in 0..n {
                if j != i {
                    sum += 1.0 / (z[i] - z[j]);
                }
            }
            let w = ratio / (1.0 - ratio * sum);
            if !(w.re.is_finite() && w.im.is_finite()) {
                done[i] = true;
                continue;
            }
            z[i] -= w;
            if w.norm() <= 1e-15 * z[i].norm() {
                done[i] = true;
            } else {
                all = false;
            }
        }
        if all {
            break;
        }
    }
    roots.extend(z);
    roots
}

/// `p(z) / p'(z)`, evaluated on the reversed polynomial for `|z| > 1` to avoid overflow.
fn newton_ratio(p: &[C], z: C) -> C {
    let n = p.len() - 1;
    if z.norm() <= 1.0 {
        let (mut v, mut dv) = (p[n], C::new(0.0, 0.0));
        for k in (0..n).rev() {
            dv = dv * z + v;
            v = v * z + p[k];
        }
        v / dv
    } else {
        let y = 1.0 / z;
        // r(y) = sum_k p[n-k] y^k ; p(z) = z^n r(y); p'(z) = z^{n-1} (n r(y) - y r'(y)).
        let (mut v, mut dv) = (p[0], C::new(0.0, 0.0));
        for pk in &p[1..=n] {
            dv = dv * y + v;
            v = v * y + pk;
        }
        z * v / (n as f64 * v - y * dv)
    }
}

fn initial_guesses(p: &[C]) -> Vec<C> {
    let n = p.len() - 1;
    let pts: Vec<(usize, f64)> = p
        .iter()
        .enumerate()
        .filter(|(_, c)| c.norm() > 0.0)
        .map(|(k, c)| (k, c.norm().ln()))
        .collect();
    // Upper convex hull (monotone chain).
    let mut hull: Vec<(usize, f64)> = Vec::new();
    for &q in &pts {
        while hull.len() >= 2 {
            let (a, b) = (hull[hull.len() - 2], hull[hull.len() - 1]);
            let cross =
                (b.0 as f64 - a.0 as f64) * (q.1 - a.1) - (b.1 - a.1) * (q.0 as f64 - a.0 as f64);
            if cross >= 0.0 {
                hull.pop();
            } else {
                break;
            }
        }
        hull.push(q);
    }
    let mut z = Vec::with_capacity(n);
    for (e, w) in hull.windows(2).enumerate() {
        let (i, li) = w[0];
        let (j, lj) = w[1];
        let cnt = j - i;
        let r = ((li - lj) / cnt as f64).exp();
        for l in 0..cnt {
            let th =
                2.0 * PI * l as f64 / cnt as f64 + PI / (2.0 * n as f64) + 0.4 + 0.7 * e as f64;
            z.push(C::from_polar(r, th));
        }
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pade_order_2() {
        // [2/2]: Q(x) = 1 + x/2 + x^2/12
        let c = pade_coeffs(2);
        assert!((c[1] - 0.5).abs() < 1e-15 && (c[2] - 1.0 / 12.0).abs() < 1e-15);
    }

    #[test]
    fn aberth_widely_spread_roots() {
        // Roots spread over 10 decades, plus a complex pair and a root at 0.
        let rts = [
            C::new(-1e-5, 0.0),
            C::new(-3e-2, 0.0),
            C::new(0.5, 2.0),
            C::new(0.5, -2.0),
            C::new(-7.0, 0.0),
            C::new(-1e3, 0.0),
            C::new(-2e5, 0.0),
            C::new(0.0, 0.0),
        ];
        let mut p = vec![C::new(1.0, 0.0)];
        for r in &rts {
            p = mul(&p, &[-r, C::new(1.0, 0.0)]);
        }
        let found = poly_roots(&p);
        assert_eq!(found.len(), rts.len());
        for r in &rts {
            let best = found
                .iter()
                .map(|f| (f - r).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(best <= 1e-9 * r.norm().max(1e-12), "{r} -> {best}");
        }
    }
}
