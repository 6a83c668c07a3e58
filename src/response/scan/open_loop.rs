//! The loops the scan walks: [`OpenLoop`] and its implementations for the single-arm
//! [`Loop`] and the two-arm [`TwoArmLoop`].

use super::mag;
use crate::response::{Arm, Loop};
use crate::sensor::{tail_bound, Sensor, TwoArmLoop};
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
