//! Discretisation of continuous [`Lti`] trees, digital sections, and the streaming
//! anti-alias [`Decimator`].
//!
//! Configuration is separate from state (quartiq idsp style): a [`DigitalFilter`] or [`Decimator`] is
//! immutable and can drive any number of [`DigitalFilterState`]s / [`DecimatorState`]s.
//!
//! # Discretisation
//! [`DigitalFilter::from_lti`] maps an [`Lti`] tree to digital sections at a sample rate:
//! - a `Product` gathers all its zpk leaves (recursively through nested products) into one zpk,
//!   so that improper factors such as the differentiator `s^2` pair with poles of other
//!   stages. `Sum`s inside the product stay separate parallel banks in series with it. If the
//!   combined zpk alone is improper, its bilinear factors `1/(1 + z^-1)` cancel exactly against
//!   the `(1 + z^-1)` factors of the banks' excess poles and both are dropped; the total must be
//!   proper (else an [`crate::Error::Input`]).
//! - a `Sum` keeps its branches parallel, each discretised on its own.
//! - each root `a` (rad/s) is mapped with the bilinear substitution
//!   `s -> c (z - 1)/(z + 1)`, where `c` depends on the [`Method`] and possibly on the root:
//!   the factor `(s - a)` becomes `(c - a) (1 - z_d z^-1) / (1 + z^-1)`,
//!   `z_d = (c + a)/(c - a)`. Its value at DC (`z = 1`) is `-a` whatever `c` is, so the DC gain
//!   of every leaf with a finite DC gain is preserved exactly.
//! - the response of the discrete system at `z = exp(i w T)` equals the continuous one with
//!   each factor's `s = i w` replaced by `s_j = i c_j tan(w T / 2)`: that is the whole
//!   frequency warping, and [`warping_bound`] turns it into a rigorous bound on the relative
//!   error `|H_d / H - 1|` (about `n (pi f / fs)^2 / 3` for `n` plainly-mapped roots at low f).
//!
//! # Sections
//! Real poles become first-order sections in a "delta" state form
//! `y = u + x`, `x' = (x + k u) - e x` with `e = 1 - pole` and `k = delta - e` (`delta = 1 - zero`):
//! `e` and `delta` are computed directly from the continuous roots (`e = -2a/(c - a)`), so poles
//! very close to `z = 1` (the 3 mHz AC-coupling poles at 100 kHz have `e = 1.9e-7`) keep their
//! full relative precision and the DC gain `delta / e` is exact to rounding. Each cascade's gain
//! multiplies its input once, so all sections have unit leading coefficient and the chain of
//! section outputs is a chain of additions. A direct-form biquad would lose about half the
//! digits of a repeated real pole there (root sensitivity `sqrt(eps)`). Complex pole pairs use
//! transposed direct form II biquads. Zeros are paired with the nearest poles (poles closest to
//! the unit circle first), and sections are ordered with the poles closest to the unit circle
//! last (scipy's `zpk2sos` convention). A parallel bank of single first-order branches (stage
//! 2 + 3 of the master controller) is stored as arrays so that its loop vectorises.

mod bilinear;
mod decimate;
mod digital;
mod fir;
mod kernels;
pub mod lagrange;
mod plan;
mod section;
mod spline;
mod tree;

pub use decimate::{Decimator, DecimatorState};
pub use digital::{DigitalFilter, DigitalFilterState};
pub use fir::{bessel_i0, bessel_i0e, kaiser_beta, kaiser_lowpass, kaiser_order, Fir, KaiserTaper};
pub use lagrange::{Lagrange, LagrangeDelay, Tap};
pub use spline::CubicSpline;

use crate::lti::Lti;
use num_complex::Complex64;
use std::f64::consts::PI;

/// How continuous roots are mapped to the z plane (all variants are bilinear transforms).
///
/// Recommended uses (see the crate README section "filter"):
/// - [`Method::Bilinear`] for integrators whose in-band gain matters (the repeater's
///   `2 pi 35 kHz / s` at 100 kHz, docs/model.md section 4) and for poles above Nyquist
///   (the 100 kHz actuator pole at 100 kHz sampling);
/// - [`Method::BilinearPrewarp`] for controllers with corner frequencies (the master
///   controller): every corner below Nyquist lands exactly; roots at the origin and roots
///   at or above Nyquist fall back to the plain mapping (so for the repeater and the actuator
///   both methods give the same filter).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Plain bilinear (Tustin): `c = 2 fs` for every root. Integrators keep their exact gain at
    /// low frequency; a corner at `f_a` moves to `f_d = (fs/pi) atan(pi f_a / fs)`.
    Bilinear,
    /// Per-root prewarping: each root `a` with `|a| / (2 pi) < fs / 2` uses
    /// `c = |a| / tan(|a| / (2 fs))`, so its corner frequency `|a|/(2 pi)` lands exactly. Roots at
    /// the origin and at or above Nyquist use `c = 2 fs` (prewarping is impossible there:
    /// `tan` changes sign and the pole would leave the unit circle).
    BilinearPrewarp,
    /// One prewarp frequency (Hz, in `(0, fs/2)`) for all roots: the whole response is exact at
    /// that frequency.
    PrewarpAt(f64),
}

impl Method {
    /// The bilinear constant `c` used for a root `a` (rad/s) at sample rate `fs`.
    pub(crate) fn c_for(&self, a: Complex64, fs: f64) -> f64 {
        let plain = 2.0 * fs;
        match *self {
            Method::Bilinear => plain,
            Method::BilinearPrewarp => {
                let w0 = a.norm();
                let x = w0 / (2.0 * fs);
                if w0 > 0.0 && x < PI / 2.0 {
                    w0 / x.tan()
                } else {
                    plain
                }
            }
            Method::PrewarpAt(f) => {
                let w = 2.0 * PI * f;
                w / (w / (2.0 * fs)).tan()
            }
        }
    }
}

/// One-in-one-out processing (quartiq idsp style): the configuration `self` is immutable and
/// shared, the mutable state is separate, so one configuration drives any number of runs.
///
/// [`DigitalFilter`] implements it; the models step their filters through it (the econ model's
/// open-loop arm, and the free half of every two-half block of the closed loops).
pub trait Process {
    /// The per-run mutable state.
    type State;
    /// A fresh state (as if the input had been zero forever).
    fn state(&self) -> Self::State;
    /// Feeds one input sample `x`, advances `state` and returns the output sample.
    fn process(&self, state: &mut Self::State, x: f64) -> f64;
}

/// A rigorous bound on the relative warping error `|H_d(f) / H(f) - 1|` of the discretisation
/// of `lti` at `fs` with `method`, at frequency `f` (Hz, `0 <= f < fs/2`), from the factor
/// form of the bilinear transform (ignores floating-point rounding, ~1e-12).
///
/// Each factor `(s - a)` of a leaf is evaluated at `s_j = i c_j tan(w T/2)` instead of
/// `s = i w`; with `e_j = c_j tan(w T/2) / w - 1` its relative deviation is exactly
/// `|e_j| |s| / |s - a|`. Leaves multiply their factors' deviations (a pole's `r` counts as
/// `r / (1 - r)`), products multiply their stages', and a sum's bound is
/// `sum |H_i| b_i / |sum H_i|`. For plain bilinear `e_j = tan(x)/x - 1 ~ x^2/3` with
/// `x = pi f / fs`; for a prewarped root with corner `f_j`, `e_j ~ (x^2 - x_j^2)/3`.
///
/// Returns `f64::INFINITY` where the bound does not exist (a pole's deviation reaches 1, or a
/// sum cancels to zero).
pub fn warping_bound(lti: &Lti, fs: f64, method: Method, f: f64) -> f64 {
    let w = 2.0 * PI * f;
    let s = Complex64::new(0.0, w);
    let t = (PI * f / fs).tan();
    let dev = |a: &Complex64| -> f64 {
        if w == 0.0 {
            return 0.0;
        }
        let e = method.c_for(*a, fs) * t / w - 1.0;
        let r = (s - a).norm();
        if r == 0.0 {
            return f64::INFINITY;
        }
        e.abs() * w / r
    };
    match lti {
        Lti::Zpk { zeros, poles, .. } => {
            let mut b = 1.0;
            for z in zeros {
                b *= 1.0 + dev(z);
            }
            for p in poles {
                let r = dev(p);
                if r >= 1.0 {
                    return f64::INFINITY;
                }
                b *= 1.0 + r / (1.0 - r);
            }
            b - 1.0
        }
        Lti::Product(v) => {
            v.iter()
                .map(|x| 1.0 + warping_bound(x, fs, method, f))
                .product::<f64>()
                - 1.0
        }
        Lti::Sum(v) => {
            let total = lti.eval_hz(f).norm();
            if total == 0.0 {
                return f64::INFINITY;
            }
            v.iter()
                .map(|x| x.eval_hz(f).norm() * warping_bound(x, fs, method, f))
                .sum::<f64>()
                / total
        }
    }
}
