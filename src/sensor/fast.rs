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
    #[inline]
    pub fn eval(&self, s: Complex64) -> Complex64 {
        let mut num = Complex64::new(self.k, 0.0);
        for z in &self.zeros {
            num *= s - z;
        }
        let mut r = if self.poles.is_empty() {
            num
        } else {
            let mut den = Complex64::new(1.0, 0.0);
            for p in &self.poles {
                den *= s - p;
            }
            num / den
        };
        for sum in &self.sums {
            r *= sum.iter().map(|b| b.eval(s)).sum::<Complex64>();
        }
        r
    }
}
