//! Continuous-time linear systems as a tree of zero-pole-gain leaves, sums and products.
//!
//! This is the common currency between the design files ([`crate::design`]), the exact
//! frequency-domain analysis ([`crate::response`]) and discretisation ([`crate::filter`]).
//! Roots are in rad/s in the *root* convention: a leaf is
//! `H(s) = k * prod(s - z_j) / prod(s - p_j)`.
//! (The design files' Hz-based `zpk` convention `k * prod(s + 2 pi z)/prod(s + 2 pi p)` maps to
//! roots at `-2 pi z`; the mapping lives in `design`.)
//!
//! Complex roots must come in conjugate pairs so that the system is real.

use num_complex::Complex64;
use std::f64::consts::PI;

/// A continuous-time LTI system.
#[derive(Debug, Clone, PartialEq)]
pub enum Lti {
    /// `k * prod(s - zeros) / prod(s - poles)`, roots in rad/s.
    Zpk {
        k: f64,
        zeros: Vec<Complex64>,
        poles: Vec<Complex64>,
    },
    /// Parallel branches: the sum of their responses.
    Sum(Vec<Lti>),
    /// Series stages: the product of their responses.
    Product(Vec<Lti>),
}

impl Lti {
    /// A pure gain.
    pub fn gain(k: f64) -> Self {
        Lti::Zpk {
            k,
            zeros: vec![],
            poles: vec![],
        }
    }

    /// Response at the Laplace variable `s` (rad/s).
    pub fn eval(&self, s: Complex64) -> Complex64 {
        match self {
            Lti::Zpk { k, zeros, poles } => {
                let mut h = Complex64::new(*k, 0.0);
                for z in zeros {
                    h *= s - z;
                }
                for p in poles {
                    h /= s - p;
                }
                h
            }
            Lti::Sum(branches) => branches.iter().map(|b| b.eval(s)).sum(),
            Lti::Product(stages) => stages.iter().map(|b| b.eval(s)).product(),
        }
    }

    /// Response at frequency `f` in Hz (`s = 2 pi i f`).
    pub fn eval_hz(&self, f: f64) -> Complex64 {
        self.eval(Complex64::new(0.0, 2.0 * PI * f))
    }

    /// All poles of the system (with multiplicity). Sums and products of leaves have the union
    /// of their leaves' poles (a sum's poles can only cancel, never appear).
    pub fn poles(&self) -> Vec<Complex64> {
        match self {
            Lti::Zpk { poles, .. } => poles.clone(),
            Lti::Sum(v) | Lti::Product(v) => v.iter().flat_map(|b| b.poles()).collect(),
        }
    }

    /// Whether any pole lies strictly in the right half plane (`Re p > 0`): `true` means the
    /// system is unstable by itself. Poles on the imaginary axis (integrators) do not count.
    /// The Nyquist criterion as used here assumes `false` (P = 0).
    pub fn has_rhp_poles(&self) -> bool {
        self.poles().iter().any(|p| p.re > 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_pole_has_minus_3db_at_corner() {
        let w = 2.0 * PI * 10.0;
        let h = Lti::Zpk {
            k: w,
            zeros: vec![],
            poles: vec![Complex64::new(-w, 0.0)],
        };
        let g = h.eval_hz(10.0);
        assert!((g.norm() - 0.5f64.sqrt()).abs() < 1e-12);
        assert!((g.arg() + PI / 4.0).abs() < 1e-12);
    }

    #[test]
    fn sum_and_product_compose() {
        let a = Lti::gain(2.0);
        let b = Lti::Zpk {
            k: 1.0,
            zeros: vec![Complex64::new(0.0, 0.0)],
            poles: vec![],
        };
        let s = Complex64::new(0.0, 3.0);
        assert_eq!(Lti::Sum(vec![a.clone(), b.clone()]).eval(s), 2.0 + s);
        assert_eq!(Lti::Product(vec![a, b]).eval(s), 2.0 * s);
    }

    #[test]
    fn rhp_poles_are_those_with_positive_real_part() {
        // H(s) = 1/(s - p): a pole at p = +1 rad/s grows as e^t, p = -1 decays, p = 0 is an
        // integrator (marginal, not in the open RHP).
        let one_pole = |p: f64| Lti::Zpk {
            k: 1.0,
            zeros: vec![],
            poles: vec![Complex64::new(p, 0.0)],
        };
        assert!(one_pole(1.0).has_rhp_poles());
        assert!(!one_pole(-1.0).has_rhp_poles());
        assert!(!one_pole(0.0).has_rhp_poles());
        // A complex pair at +0.1 +- 2i rad/s, found inside a product and a sum.
        let pair = Lti::Zpk {
            k: 1.0,
            zeros: vec![],
            poles: vec![Complex64::new(0.1, 2.0), Complex64::new(0.1, -2.0)],
        };
        assert!(Lti::Product(vec![one_pole(-1.0), pair.clone()]).has_rhp_poles());
        assert!(Lti::Sum(vec![Lti::gain(1.0), pair]).has_rhp_poles());
        assert!(!Lti::Sum(vec![one_pole(-1.0), one_pole(-2.0)]).has_rhp_poles());
    }
}
