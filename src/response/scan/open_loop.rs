//! The loops the scan walks: [`OpenLoop`] and its implementations for the single-arm
//! [`Loop`] and the two-arm [`TwoArmLoop`].

use super::mag;
use crate::response::{Arm, Loop};
use crate::sensor::{cis_neg, tail_bound, Sensor, TwoArmLoop};
use num_complex::Complex64;
use std::f64::consts::PI;

/// A loop the scan can walk.
pub trait OpenLoop {
    /// `(L(f), B(f))`: the open loop at `f` Hz and a delay-free envelope `B >= |L|` that varies
    /// slowly (no delay terms).
    fn eval_env(&self, f: f64) -> (Complex64, f64);
    /// The controller `G` at `f` Hz (for the named-frequency table).
    fn controller_at(&self, f: f64) -> Complex64;
    /// The loop's longest delay (s), which sets the fine step.
    fn max_delay(&self) -> f64;
    /// A bound on `|L(i w')|` for all `w' >= w` (rad/s), or `None` if none at `w`.
    fn tail(&self, w: f64) -> Option<f64>;
    /// The largest root magnitude (rad/s) in the rational parts, where the tail search starts.
    fn roots_max(&self) -> f64;
    /// Poles of the open loop's rational parts that could make it unstable by itself (P != 0),
    /// i.e. every pole not known to be cancelled.
    fn open_loop_poles(&self) -> Vec<Complex64>;
    /// [`OpenLoop::eval_env`] for the walk's fine steps, which may carry state from the
    /// previous one in `rotor` (the two-arm loop's delay phasors). The default ignores it.
    #[inline]
    fn eval_env_walk(&self, f: f64, rotor: &mut Rotor) -> (Complex64, f64) {
        let _ = rotor;
        self.eval_env(f)
    }
}

/// The walk's delay phasors `exp(-i 2 pi f d_j)`, advanced from one fine step to the next by
/// a complex product instead of a `sin_cos` each (a fifth of a LISA scan's time).
///
/// Consecutive fine steps differ by `df` up to the rounding of `f0 + df` (`f1 - f0` is
/// exact, Sterbenz): the difference `delta` (an ulp of `f`, 1e-12 Hz at 10 kHz) turns
/// phasor `j` by `x = 2 pi d_j delta` more, applied as `1 - i x` (error `x^2/2`, below 1e-16
/// when `|x| <= 1e-8`; a larger difference re-anchors). Every [`REANCHOR`] steps the phasors
/// are recomputed exactly, so the products' rounding (~2e-16 each) stays below 1e-13. The
/// result differs from the direct `sin_cos` by about the rounding of its argument
/// `2 pi f d_j` (1e-9 rad at 10 kHz, the same for either form).
#[derive(Debug, Clone, Default)]
pub struct Rotor {
    /// Frequency of `ph` (Hz); NaN before the first call.
    f: f64,
    /// The step of `rot` (Hz).
    df: f64,
    ph: [Complex64; 3],
    rot: [Complex64; 3],
    /// Steps since the last exact anchor.
    n: u32,
}

/// Fine steps between exact recomputations of a [`Rotor`]'s phasors.
pub const REANCHOR: u32 = 256;

impl Rotor {
    /// A rotor with no phasors yet.
    pub fn new() -> Rotor {
        Rotor {
            f: f64::NAN,
            df: f64::NAN,
            ..Rotor::default()
        }
    }

    /// The phasors `exp(-i 2 pi f d_j)` at `f` (see the type's documentation).
    #[inline]
    pub fn advance(&mut self, f: f64, d: &[f64; 3]) -> [Complex64; 3] {
        let step = f - self.f;
        let dw = 2.0 * PI * (step - self.df);
        let dmax = d[0].abs().max(d[1].abs()).max(d[2].abs());
        // NaN (first call) compares false: an anchor.
        let close = (dw * dmax).abs() <= 1e-8;
        if close && self.n < REANCHOR {
            for ((ph, rot), dj) in self.ph.iter_mut().zip(&self.rot).zip(d) {
                *ph *= rot * Complex64::new(1.0, -dw * dj);
            }
            self.n += 1;
        } else {
            let w = 2.0 * PI * f;
            if !close {
                let ws = 2.0 * PI * step;
                self.rot = d.map(|dj| cis_neg(ws * dj));
                self.df = step;
            }
            self.ph = d.map(|dj| cis_neg(w * dj));
            self.n = 0;
        }
        self.f = f;
        self.ph
    }
}

fn max_norm(v: &[Complex64]) -> f64 {
    v.iter().map(|z| z.norm()).fold(0.0, f64::max)
}

fn zeros_of(h: &crate::lti::Lti) -> Vec<Complex64> {
    use crate::lti::Lti;
    match h {
        Lti::Zpk { zeros, .. } => zeros.clone(),
        Lti::Sum(v) | Lti::Product(v) => v.iter().flat_map(zeros_of).collect(),
    }
}

impl OpenLoop for Loop {
    #[inline]
    fn eval_env(&self, f: f64) -> (Complex64, f64) {
        let s = Complex64::new(0.0, 2.0 * PI * f);
        let g = self.controller.eval(s);
        let l = g * self.arm_at(s);
        let env = match self.arm {
            Arm::Delay { .. } => 2.0 * g.norm(),
            _ => l.norm(),
        };
        (l, env)
    }
    fn controller_at(&self, f: f64) -> Complex64 {
        self.controller.eval_hz(f)
    }
    fn max_delay(&self) -> f64 {
        self.arm.tau().unwrap_or(0.0) + self.extra_delay.abs()
    }
    fn tail(&self, w: f64) -> Option<f64> {
        let a = match &self.arm {
            Arm::Delay { .. } => 2.0,
            Arm::Rational(t) => tail_bound(t, w)?,
            Arm::Unity => 1.0,
        };
        Some(tail_bound(&self.controller, w)? * a)
    }
    fn roots_max(&self) -> f64 {
        let mut r = max_norm(&self.controller.poles()).max(max_norm(&zeros_of(&self.controller)));
        if let Arm::Rational(t) = &self.arm {
            r = r.max(max_norm(&t.poles())).max(max_norm(&zeros_of(t)));
        }
        r
    }
    fn open_loop_poles(&self) -> Vec<Complex64> {
        let mut p = self.controller.poles();
        if let Arm::Rational(t) = &self.arm {
            p.extend(t.poles());
        }
        p
    }
}

impl OpenLoop for TwoArmLoop {
    #[inline]
    fn eval_env(&self, f: f64) -> (Complex64, f64) {
        // |P_k| = |(a + b) - a e^{-2 s tau_13} - b e^{-2 s tau_12}| <= |a + b| + |a| + |b|.
        let (g, [a, b], _, l) = self.parts_hz(f);
        (l, mag(g) * (mag(a + b) + mag(a) + mag(b)))
    }
    #[inline]
    fn eval_env_walk(&self, f: f64, rotor: &mut Rotor) -> (Complex64, f64) {
        let (g, [a, b], _, l) = self.parts_hz_with(f, rotor.advance(f, &self.delays()));
        (l, mag(g) * (mag(a + b) + mag(a) + mag(b)))
    }
    fn controller_at(&self, f: f64) -> Complex64 {
        self.controller().eval_hz(f)
    }
    fn max_delay(&self) -> f64 {
        self.arms().max_round_trip() + self.loop_delay()
    }
    fn tail(&self, w: f64) -> Option<f64> {
        Some(tail_bound(self.controller(), w)? * self.sensor().mapping_bound(w)? * 2.0)
    }
    fn roots_max(&self) -> f64 {
        let g = self.controller();
        let mut r = max_norm(&g.poles()).max(max_norm(&zeros_of(g)));
        for h in self.sensor().filters() {
            r = r.max(max_norm(&h.poles())).max(max_norm(&zeros_of(h)));
        }
        r
    }
    fn open_loop_poles(&self) -> Vec<Complex64> {
        // A sensor filter's pole at the origin (F_C's 1/s, the dual's 1/(s dtau)) multiplies
        // P_+ or P_-, both zero at s = 0: cancelled, so not counted.
        let mut p = self.controller().poles();
        for h in self.sensor().filters() {
            p.extend(h.poles().into_iter().filter(|z| z.norm() != 0.0));
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Walks `steps` fine steps `f += df` (with their rounding) from `f0` and returns the
    /// largest distance of the rotated phasors from the direct `cis_neg(2 pi f d)` and how
    /// many calls were exact anchors (bit-equal to it).
    fn walk(f0: f64, df: f64, steps: u32) -> (f64, u32) {
        let d = [33.1014095198152, 33.6114095198152, 2.5e-6];
        let (mut r, mut f) = (Rotor::new(), f0);
        let (mut worst, mut exact) = (0.0f64, 0);
        for _ in 0..steps {
            let got = r.advance(f, &d);
            let want = d.map(|dj| cis_neg(2.0 * PI * f * dj));
            worst = (0..3).fold(worst, |w, j| w.max((got[j] - want[j]).norm()));
            exact += u32::from(got == want);
            f += df;
        }
        (worst, exact)
    }

    /// The direct phasor's argument `fl(fl(2 pi f) d)` is off by up to 1.5 ulp of itself
    /// (two roundings and `PI`'s); an anchor carries that error, so anchor and direct differ
    /// by up to 3 ulp of the argument. Near 1 Hz (~210 rad, ulp 2.8e-14: 8.5e-14) the
    /// rotation adds at most 3 roundings of 1.1e-16 per step over `REANCHOR` steps
    /// (8.5e-14): within 2e-13. Re-anchoring happens: the first two calls (the second has no
    /// step to rotate by yet) and every `REANCHOR + 1`-th after are exact.
    #[test]
    fn rotation_tracks_the_direct_phasors() {
        let steps = 3 * REANCHOR + 10;
        let (worst, exact) = walk(0.7, 1.0 / (16.0 * 33.7), steps);
        assert!(worst < 2e-13, "{worst:e}");
        assert_eq!(exact, 2 + (steps - 2) / (REANCHOR + 1), "anchors");
    }

    /// At 10 kHz `f + df` (df = 1/(16 x 33.7 s)) rounds by the same -3.1e-13 Hz every step
    /// (one binade, one ulp), which would turn a 33.6 s phasor by 6.6e-11 rad per step if not
    /// corrected (1.7e-8 over `REANCHOR` steps). With the correction: 3 ulp of the ~2.1e6 rad
    /// argument (1.4e-9, see above) plus the products' 8.5e-14: within 1.5e-9.
    #[test]
    fn rotation_follows_the_rounded_steps() {
        let (worst, _) = walk(1e4, 1.0 / (16.0 * 33.7), 3 * REANCHOR);
        assert!(worst < 1.5e-9, "{worst:e}");
    }

    /// A step other than the rotor's (a log step) re-anchors exactly.
    #[test]
    fn a_different_step_anchors() {
        let d = [33.1, 33.6, 0.0];
        let mut r = Rotor::new();
        for f in [1.0, 1.001, 1.002, 1.5, 1.501] {
            let got = r.advance(f, &d);
            if f == 1.5 {
                assert_eq!(got, d.map(|dj| cis_neg(2.0 * PI * f * dj)));
            }
        }
    }
}
