//! A flattened form of [`Lti`] for hot loops: a product's leaves are merged into one
//! `k prod(s - z) / prod(s - p)` (one complex division instead of one per pole), sums stay
//! as factors. Same value as [`Lti::eval`] to rounding.
//!
//! On the imaginary axis (every sample of a scan) repeated roots are raised to their power
//! (`S3^5`: three products instead of five) and a sum's first-order real-pole branches
//! `k/(s - p)` (LISA's `S5`: nine of them) take the real form
//! `k (-p - i w) / (p^2 + w^2)`: one real division each and no complex product.

use crate::lti::Lti;
use num_complex::Complex64;

/// An [`Lti`] flattened for fast evaluation (see the module documentation).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FastLti {
    k: f64,
    zeros: Vec<Complex64>,
    poles: Vec<Complex64>,
    sums: Vec<Vec<FastLti>>,
    /// The same on the imaginary axis: roots with their multiplicities, those at the origin
    /// apart (`(i w)^m` is `w^m` and a quarter turn per power).
    zeros_m: Vec<(Complex64, u32)>,
    poles_m: Vec<(Complex64, u32)>,
    origin: (u32, u32),
    /// Per sum: its first-order real-pole branches as `(k p, k, p^2)`, and the others.
    axis_sums: Vec<AxisSum>,
}

/// A sum's branches split for the imaginary axis.
#[derive(Debug, Clone, PartialEq, Default)]
struct AxisSum {
    first_order: Vec<[f64; 3]>,
    other: Vec<FastLti>,
}

/// Distinct roots with their multiplicities (exact equality: repeated stages give
/// bit-identical roots).
fn grouped(roots: &[Complex64]) -> Vec<(Complex64, u32)> {
    let mut out: Vec<(Complex64, u32)> = Vec::new();
    for &r in roots {
        match out.iter_mut().find(|(x, _)| *x == r) {
            Some((_, m)) => *m += 1,
            None => out.push((r, 1)),
        }
    }
    out
}

/// `z^m` by squaring (`m >= 1`).
#[inline(always)]
fn pow(z: Complex64, m: u32) -> Complex64 {
    match m {
        1 => z,
        2 => z * z,
        3 => z * z * z,
        4 => {
            let z2 = z * z;
            z2 * z2
        }
        5 => {
            let z2 = z * z;
            z2 * z2 * z
        }
        _ => {
            let (mut acc, mut base, mut e) = (Complex64::new(1.0, 0.0), z, m);
            while e > 0 {
                if e & 1 == 1 {
                    acc *= base;
                }
                base = base * base;
                e >>= 1;
            }
            acc
        }
    }
}

/// `w^m` (`m >= 1`) by the square-and-multiply of `f64::powi`'s runtime routine
/// (`__powidf2`: the same products in the same order, so the same bits), inlined: the call
/// was 2 % of a LISA scan.
#[inline(always)]
fn powi(mut w: f64, mut m: u32) -> f64 {
    let mut r = 1.0;
    loop {
        if m & 1 == 1 {
            r *= w;
        }
        m >>= 1;
        if m == 0 {
            return r;
        }
        w *= w;
    }
}

/// `x (i w)^m`: `w^m` and `m` quarter turns.
#[inline(always)]
fn origin_power(x: Complex64, w: f64, m: u32) -> Complex64 {
    if m == 0 {
        return x;
    }
    let x = x * powi(w, m);
    match m % 4 {
        0 => x,
        1 => Complex64::new(-x.im, x.re),
        2 => -x,
        _ => Complex64::new(x.im, -x.re),
    }
}

/// `num / den` as `num conj(den) / |den|^2`: one real division, the same overflow range as
/// `Complex64`'s division, which also squares the denominator.
#[inline(always)]
fn quotient(num: Complex64, den: Complex64) -> Complex64 {
    let inv = 1.0 / den.norm_sqr();
    Complex64::new(
        (num.re * den.re + num.im * den.im) * inv,
        (num.im * den.re - num.re * den.im) * inv,
    )
}

impl FastLti {
    /// Flattens `h`.
    pub fn new(h: &Lti) -> FastLti {
        let mut out = Self::flat(h);
        out.finish();
        out
    }

    fn flat(h: &Lti) -> FastLti {
        match h {
            Lti::Zpk { k, zeros, poles } => FastLti {
                k: *k,
                zeros: zeros.clone(),
                poles: poles.clone(),
                ..FastLti::default()
            },
            Lti::Sum(v) => FastLti {
                k: 1.0,
                sums: vec![v.iter().map(FastLti::new).collect()],
                ..FastLti::default()
            },
            Lti::Product(v) => {
                let mut out = FastLti {
                    k: 1.0,
                    ..FastLti::default()
                };
                for c in v.iter().map(FastLti::new) {
                    out.k *= c.k;
                    out.zeros.extend(c.zeros);
                    out.poles.extend(c.poles);
                    out.sums.extend(c.sums);
                }
                out
            }
        }
    }

    /// Fills the imaginary-axis form from the flattened one.
    fn finish(&mut self) {
        let zero = Complex64::new(0.0, 0.0);
        let split = |roots: &[Complex64]| {
            let mut g = grouped(roots);
            let m = g.iter().find(|(r, _)| *r == zero).map_or(0, |(_, m)| *m);
            g.retain(|(r, _)| *r != zero);
            (g, m)
        };
        let (zm, z0) = split(&self.zeros);
        let (pm, p0) = split(&self.poles);
        (self.zeros_m, self.poles_m, self.origin) = (zm, pm, (z0, p0));
        self.axis_sums = self
            .sums
            .iter()
            .map(|sum| {
                let mut a = AxisSum::default();
                for b in sum {
                    match (&b.zeros[..], &b.poles[..], b.sums.is_empty()) {
                        ([], [p], true) if p.im == 0.0 => {
                            a.first_order.push([b.k * p.re, b.k, p.re * p.re])
                        }
                        _ => a.other.push(b.clone()),
                    }
                }
                a
            })
            .collect();
    }

    /// Response at `s` (rad/s); on the imaginary axis by [`FastLti::eval_jw`].
    ///
    /// A sum's leaf branches (the common case: `k/(s + p)` sections) are evaluated inline,
    /// not by recursion: returning through memory stalled every branch. Each quotient takes
    /// one real division (by `|den|^2`) instead of two.
    #[inline]
    pub fn eval(&self, s: Complex64) -> Complex64 {
        if s.re == 0.0 {
            return self.eval_jw(s.im);
        }
        let mut r = self.leaf(s);
        for sum in &self.sums {
            let mut acc = Complex64::new(0.0, 0.0);
            for b in sum {
                acc += if b.sums.is_empty() {
                    b.leaf(s)
                } else {
                    b.eval(s)
                };
            }
            r *= acc;
        }
        r
    }

    /// Response at `s = i w` (see the module documentation).
    #[inline]
    pub fn eval_jw(&self, w: f64) -> Complex64 {
        let s = Complex64::new(0.0, w);
        let mut num = origin_power(Complex64::new(self.k, 0.0), w, self.origin.0);
        for &(z, m) in &self.zeros_m {
            num *= pow(s - z, m);
        }
        let mut r = if self.poles_m.is_empty() && self.origin.1 == 0 {
            num
        } else {
            let mut den = origin_power(Complex64::new(1.0, 0.0), w, self.origin.1);
            for &(p, m) in &self.poles_m {
                den *= pow(s - p, m);
            }
            quotient(num, den)
        };
        let w2 = w * w;
        for sum in &self.axis_sums {
            // k/(i w - p) = -(k p + i k w)/(p^2 + w^2).
            let (mut re, mut im) = (0.0, 0.0);
            for &[kp, k, p2] in &sum.first_order {
                let inv = 1.0 / (p2 + w2);
                re -= kp * inv;
                im -= k * inv;
            }
            let mut acc = Complex64::new(re, im * w);
            for b in &sum.other {
                acc += b.eval_jw(w);
            }
            r *= acc;
        }
        r
    }

    /// The zpk part `k prod(s - z) / prod(s - p)` (the sums left out).
    #[inline(always)]
    fn leaf(&self, s: Complex64) -> Complex64 {
        let mut num = Complex64::new(self.k, 0.0);
        for z in &self.zeros {
            num *= s - z;
        }
        if self.poles.is_empty() {
            return num;
        }
        let mut den = Complex64::new(1.0, 0.0);
        for p in &self.poles {
            den *= s - p;
        }
        quotient(num, den)
    }
}
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inlined_powi_has_the_bits_of_f64_powi() {
        // Frequencies over the scans' range (and past f64's square root, where products
        // overflow), odd mantissas so that every product rounds; exponents past the largest
        // multiplicity a design has.
        let mut w = 1.234_567_891_234_5e-7;
        while w < 1e200 {
            for m in 1..=12u32 {
                // A runtime exponent, as in `origin_power`: the call to the runtime routine.
                let e = std::hint::black_box(m as i32);
                assert_eq!(powi(w, m).to_bits(), w.powi(e).to_bits(), "{w}^{m}");
            }
            w *= 2.718_281_9;
        }
    }

    fn zpk(k: f64, zeros: &[f64], poles: &[f64]) -> Lti {
        let c = |v: &[f64]| v.iter().map(|&x| Complex64::new(x, 0.0)).collect();
        Lti::Zpk {
            k,
            zeros: c(zeros),
            poles: c(poles),
        }
    }

    /// The flattened form agrees with the per-leaf evaluation of [`Lti::eval`] to rounding
    /// (a few ulps per operation, ~40 operations: 1e-13 relative), on the imaginary axis and
    /// off it, also for a nested sum, repeated roots (a power) and a denominator of 1e150.
    #[test]
    fn flattened_matches_the_nested_evaluation() {
        let sum = Lti::Sum(
            (0..9)
                .map(|k| zpk(1e-3 * (k + 1) as f64, &[], &[-3e-3 * 10f64.powi(k)]))
                .collect(),
        );
        let h = Lti::Product(vec![
            zpk(
                20.0,
                &[0.0, 0.0, -1e-4, -1e-4, -1e-4, -1e-4, -1e-4],
                &[-5e-6, -1e-3, -1e-3, -2e-3, -2e-3, -2e-3, -2e-3, -2e-3],
            ),
            Lti::Sum(vec![zpk(1.0, &[], &[-0.02, -1.5]), sum]),
        ]);
        let f = FastLti::new(&h);
        for e in -9..7 {
            for m in [1.0, 2.7, 6.1] {
                let s = Complex64::new(0.0, m * 10f64.powi(e));
                // On the axis (the grouped, real-form path) and off it (the general one).
                for s in [s, Complex64::new(-0.3 * s.im, s.im)] {
                    let (a, b) = (f.eval(s), h.eval(s));
                    assert!((a - b).norm() <= 1e-13 * b.norm(), "{s}: {a} vs {b}");
                }
            }
        }
        // 30 poles at 1e4 rad/s: a denominator of 1e150 at 1e5 rad/s; a nested sum.
        let big = zpk(1.0, &[], &[-1e4; 30]);
        let fb = FastLti::new(&Lti::Product(vec![
            big.clone(),
            Lti::Sum(vec![big.clone(), zpk(1.0, &[], &[])]),
        ]));
        let s = Complex64::new(0.0, 1e5);
        let want = big.eval(s) * (big.eval(s) + 1.0);
        let got = fb.eval(s);
        assert!(
            got.is_finite() && (got - want).norm() <= 1e-12 * want.norm(),
            "{got} vs {want}"
        );
    }
}
