//! A discrete system stepped in two halves, for solving a loop through direct feed-through.
//!
//! Every [`System`] is linear: one step maps state and input as `x' = A x + B u`,
//! `y = C x + d u`. Stepping with `u = 0` gives the free response `f = C x` and the state
//! `A x`; once the loop equation has given `u`, adding `B u` completes the step. This costs
//! one traversal of the filter instead of two (`free_output` then `step`); `B` is the state
//! after one step from zero with `u = 1`. The result equals `step(u)` up to rounding (and is
//! itself deterministic, so runs stay bit-for-bit reproducible).

use crate::filter::{Process, System, SystemState};

#[derive(Debug, Clone)]
pub(crate) struct Block {
    pub(crate) sys: System,
    /// State increment per unit input (`B`).
    b: Vec<f64>,
    /// Direct feed-through `d`.
    pub(crate) d: f64,
}

impl Block {
    pub(crate) fn new(sys: System) -> Self {
        let mut st = sys.state();
        sys.step(&mut st, 1.0);
        Block {
            b: st.as_slice().to_vec(),
            d: sys.feedthrough(),
            sys,
        }
    }

    pub(crate) fn state(&self) -> SystemState {
        self.sys.state()
    }

    /// First half: advances with zero input and returns the free response `f`.
    #[inline(always)]
    pub(crate) fn free_step(&self, st: &mut SystemState) -> f64 {
        self.sys.process(st, 0.0)
    }

    /// Second half: adds the input `u` of the same sample (output was `d u + f`).
    #[inline(always)]
    pub(crate) fn apply(&self, st: &mut SystemState, u: f64) {
        for (x, b) in st.as_mut_slice().iter_mut().zip(&self.b) {
            *x += b * u;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::Method;
    use crate::lti::Lti;
    use num_complex::Complex64;

    #[test]
    fn two_halves_equal_one_step() {
        let r = |v: &[f64]| v.iter().map(|&x| Complex64::new(x, 0.0)).collect();
        let lti = Lti::Product(vec![
            Lti::Zpk {
                k: 3.0,
                zeros: r(&[-1.0, 0.0]),
                poles: r(&[-20.0, -300.0]),
            },
            Lti::Sum(vec![
                Lti::Zpk {
                    k: 5.0,
                    zeros: vec![],
                    poles: r(&[-7.0]),
                },
                Lti::Zpk {
                    k: 50.0,
                    zeros: vec![],
                    poles: r(&[-70.0]),
                },
            ]),
        ]);
        let sys = System::from_lti(&lti, 1e3, Method::BilinearPrewarp).unwrap();
        let blk = Block::new(sys.clone());
        let (mut a, mut b) = (sys.state(), sys.state());
        for n in 0..500 {
            let u = ((n * n) as f64 * 0.37).sin();
            let y1 = sys.step(&mut a, u);
            let f = blk.free_step(&mut b);
            blk.apply(&mut b, u);
            let y2 = blk.d * u + f;
            assert!(
                (y1 - y2).abs() <= 1e-12 * (1.0 + y1.abs()),
                "{n}: {y1} {y2}"
            );
            for (p, q) in a.as_slice().iter().zip(b.as_slice()) {
                assert!((p - q).abs() <= 1e-12 * (1.0 + p.abs()));
            }
        }
    }
}
