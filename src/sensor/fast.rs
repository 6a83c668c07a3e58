//! A flattened form of [`Lti`] for hot loops: a product's leaves are merged into one
//! `k prod(s - z) / prod(s - p)` (one complex division instead of one per pole), sums stay
//! as factors. Same value as [`Lti::eval`] to rounding.

use crate::lti::Lti;
use num_complex::Complex64;

/// An [`Lti`] flattened for fast evaluation (see the module documentation).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FastLti {
    k: f64,
    zeros: Vec<Complex64>,
    poles: Vec<Complex64>,
    sums: Vec<Vec<FastLti>>,
}

impl FastLti {
    /// Flattens `h`.
    pub fn new(h: &Lti) -> FastLti {
        match h {
            Lti::Zpk { k, zeros, poles } => FastLti {
                k: *k,
                zeros: zeros.clone(),
                poles: poles.clone(),
                sums: vec![],
            },
            Lti::Sum(v) => FastLti {
                k: 1.0,
                zeros: vec![],
                poles: vec![],
                sums: vec![v.iter().map(FastLti::new).collect()],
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

    /// Response at `s` (rad/s).
    ///
    /// A sum's leaf branches (the common case: `k/(s + p)` sections) are evaluated inline,
    /// not by recursion: returning through memory stalled every branch. Each quotient takes
    /// one real division (by `|den|^2`) instead of two.
    #[inline]
    pub fn eval(&self, s: Complex64) -> Complex64 {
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
        // num / den as num conj(den) / |den|^2: the same overflow range as `Complex64`'s
        // division, which also squares the denominator.
        let inv = 1.0 / den.norm_sqr();
        Complex64::new(
            (num.re * den.re + num.im * den.im) * inv,
            (num.im * den.re - num.re * den.im) * inv,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zpk(k: f64, zeros: &[f64], poles: &[f64]) -> Lti {
        let c = |v: &[f64]| v.iter().map(|&x| Complex64::new(x, 0.0)).collect();
        Lti::Zpk {
            k,
            zeros: c(zeros),
            poles: c(poles),
        }
    }

    /// The flattened form agrees with the per-leaf evaluation of [`Lti::eval`] to rounding
    /// (a few ulps per operation, ~40 operations: 1e-13 relative), also for a nested sum
    /// and for a denominator of 1e150.
    #[test]
    fn flattened_matches_the_nested_evaluation() {
        let sum = Lti::Sum(
            (0..9)
                .map(|k| zpk(1e-3 * (k + 1) as f64, &[], &[-3e-3 * 10f64.powi(k)]))
                .collect(),
        );
        let h = Lti::Product(vec![
            zpk(20.0, &[0.0, 0.0, -1e-4], &[-5e-6, -1e-3, -1e-3]),
            Lti::Sum(vec![zpk(1.0, &[], &[-0.02, -1.5]), sum]),
        ]);
        let f = FastLti::new(&h);
        for e in -9..7 {
            for m in [1.0, 2.7, 6.1] {
                let s = Complex64::new(0.0, m * 10f64.powi(e));
                let (a, b) = (f.eval(s), h.eval(s));
                assert!((a - b).norm() <= 1e-13 * b.norm(), "{s}: {a} vs {b}");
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
