//! First- and second-order sections, and the split of a discrete zpk into them.

use super::bilinear::{DRoot, DZpk};
use num_complex::Complex64;

/// One digital section with unit leading coefficient (the cascade's gain is applied once, at
/// its input, so the chain of section outputs is a chain of additions).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Section {
    /// `H = 1 + k z^-1 / (1 - (1 - e) z^-1)`, run as `y = u + x`, `x' = x + (k u - e x)`.
    /// With pole `1 - e` and zero `1 - delta`: `k = delta - e`.
    First { k: f64, e: f64 },
    /// `(1 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)`, transposed direct form II:
    /// `y = u + s1`, `s1' = b1 u - a1 y + s2`, `s2' = b2 u - a2 y`.
    Second { b1: f64, b2: f64, a1: f64, a2: f64 },
}

impl Section {
    pub fn order(&self) -> usize {
        match self {
            Section::First { .. } => 1,
            Section::Second { .. } => 2,
        }
    }

    /// Response given `zm1 = z - 1` (accurate) and `w = z^-1`.
    pub fn response(&self, zm1: Complex64, w: Complex64) -> Complex64 {
        match *self {
            // (z - 1 + (e + k)) / (z - 1 + e): no cancellation for zeros near z = 1.
            Section::First { k, e } => (zm1 + (e + k)) / (zm1 + e),
            Section::Second { b1, b2, a1, a2 } => {
                (1.0 + w * (b1 + w * b2)) / (1.0 + w * (a1 + w * a2))
            }
        }
    }
}

/// Index of the root in `v` nearest to `r`.
fn nearest(v: &[DRoot], r: &DRoot) -> Option<usize> {
    v.iter()
        .enumerate()
        .min_by(|a, b| {
            (a.1.eps - r.eps)
                .norm()
                .total_cmp(&(b.1.eps - r.eps).norm())
        })
        .map(|(i, _)| i)
}

/// `[1, c1, c2]` of `(1 - r z^-1)(1 - conj(r) z^-1)`.
fn quad_pair(r: &DRoot) -> (f64, f64) {
    let e = r.eps;
    (-2.0 + 2.0 * e.re, 1.0 - 2.0 * e.re + e.norm_sqr())
}

/// `[1, c1, c2]` of `(1 - r1 z^-1)(1 - r2 z^-1)` for two real roots.
fn quad_two(r1: &DRoot, r2: &DRoot) -> (f64, f64) {
    let (e1, e2) = (r1.eps.re, r2.eps.re);
    (-2.0 + e1 + e2, 1.0 - e1 - e2 + e1 * e2)
}

fn biquad(num: (f64, f64), den: (f64, f64)) -> Section {
    Section::Second {
        b1: num.0,
        b2: num.1,
        a1: den.0,
        a2: den.1,
    }
}

/// Splits a discrete zpk into sections: poles closest to the unit circle are paired first with
/// their nearest zeros, and the sections are ordered with those poles last. Returns the
/// sections (unit leading coefficients) and the zpk's gain.
pub(crate) fn split(dz: DZpk) -> (Vec<Section>, f64) {
    let DZpk {
        gain,
        mut zeros_real,
        mut zeros_cplx,
        mut poles_real,
        mut poles_cplx,
    } = dz;
    let mut out: Vec<(f64, Section)> = Vec::new();
    poles_cplx.sort_by(|a, b| a.closeness().total_cmp(&b.closeness()));
    for p in &poles_cplx {
        let num = if let Some(i) = nearest(&zeros_cplx, p) {
            quad_pair(&zeros_cplx.swap_remove(i))
        } else {
            // Equal degrees guarantee two real zeros here.
            let i = nearest(&zeros_real, p).unwrap_or(0);
            let z1 = zeros_real.swap_remove(i);
            let j = nearest(&zeros_real, p).unwrap_or(0);
            let z2 = zeros_real.swap_remove(j);
            quad_two(&z1, &z2)
        };
        out.push((p.closeness(), biquad(num, quad_pair(p))));
    }
    // Complex zeros left over go with the two nearest real poles.
    while let Some(z) = zeros_cplx.pop() {
        let i = nearest(&poles_real, &z).unwrap_or(0);
        let p1 = poles_real.swap_remove(i);
        let j = nearest(&poles_real, &z).unwrap_or(0);
        let p2 = poles_real.swap_remove(j);
        let cl = p1.closeness().min(p2.closeness());
        out.push((cl, biquad(quad_pair(&z), quad_two(&p1, &p2))));
    }
    poles_real.sort_by(|a, b| a.closeness().total_cmp(&b.closeness()));
    for p in &poles_real {
        let i = nearest(&zeros_real, p).unwrap_or(0);
        let z = zeros_real.swap_remove(i);
        let (e, delta) = (p.eps.re, z.eps.re);
        out.push((p.closeness(), Section::First { k: delta - e, e }));
    }
    // Far from the unit circle first, closest last.
    out.sort_by(|a, b| b.0.total_cmp(&a.0));
    (out.into_iter().map(|(_, s)| s).collect(), gain)
}
