//! Exact-delay frequency-domain analysis of an arm-locking loop (docs/model.md sections 2 and 3).
//!
//! Everything here evaluates the delay exactly (`exp(-s tau)` as a complex exponential, never
//! a Pade approximation), except [`poles`], which names the growing closed-loop poles of an
//! unstable loop from a *stated* rational approximation and then polishes them on the exact
//! equation.
//!
//! - [`Loop`] / [`Arm`]: the open loop `L = G * T * exp(-s T_extra)`;
//! - [`grid`]: the log frequency grid made dense around every arm null;
//! - [`margins`]: unity-gain and phase crossings (refined by a root finder), margins, extrema
//!   ([`stability_margins`]);
//! - [`nyquist`]: the encirclement count of -1 and the stability verdict ([`nyquist()`]);
//! - [`poles`]: right-half-plane closed-loop poles of an unstable loop;
//! - [`pulling`]: the Doppler pulling estimate (paper eq. 3) from a PSD or a series;
//! - [`budget`]: the noise budget, each source through its own path;
//! - [`figures`]: Bode, Nyquist and budget figures;
//! - [`analysis`]: all of it for a design (what `armlock analyze` shows).
//!
//! Sign convention (docs/model.md section 2): a phasemeter reads `local - incoming + shot`, the
//! controller commands `-G(beat)`, so the loop is a negative-feedback loop with open loop
//! `L = G * T_arm` and `T_arm = 1 - exp(-s tau)` for an ideal repeater.
//!
//! ```
//! use armlock::lti::Lti;
//! use armlock::response::{Arm, Loop};
//! use num_complex::Complex64;
//! // L = K e^{-sT} / s, an integrator with a pure delay.
//! let k = 2.0 * std::f64::consts::PI * 10.0;
//! let g = Lti::Zpk { k, zeros: vec![], poles: vec![Complex64::new(0.0, 0.0)] };
//! let lp = Loop::new(g, Arm::Unity).with_extra_delay(1e-3);
//! assert!((lp.open_loop(10.0).norm() - 1.0).abs() < 1e-12);
//! ```

pub mod analysis;
pub mod budget;
pub mod extrema;
pub mod figures;
pub mod grid;
pub mod lisa;
pub mod lisa_figures;
pub mod margins;
pub mod nyquist;
pub mod orbit_pulling;
pub mod poles;
pub mod pulling;
mod roots;
pub mod scan;

pub use analysis::{analyze_design, analyze_loop, DesignAnalysis, LoopReport};
pub use budget::{noise_budget, BudgetInputs, NoiseBudget, PowerLaw};
pub use grid::{check_grid, frequency_grid, grid_points, GridSettings};
pub use margins::{
    stability_margins, Crossing, Extremum, MarginSettings, Margins, PhaseCrossing, Slope,
};
pub use nyquist::{nyquist, NyquistVerdict};
pub use poles::{growing_poles, poly_roots, ClosedLoopPole, PoleSearch};
pub use pulling::{
    pulling_from_psd, pulling_from_psd_bins, pulling_from_series, pulling_from_series_detrended,
};

use crate::lti::Lti;
use num_complex::Complex64;
use std::f64::consts::PI;

/// The arm (plant) between the controller's command and its error signal.
#[derive(Debug, Clone, PartialEq)]
pub enum Arm {
    /// `T_arm(s) = 1 - exp(-s tau)`, exact: an ideal repeater and a round trip of `tau` seconds.
    Delay {
        /// Round-trip light time (s).
        tau: f64,
    },
    /// A rational arm model, e.g. the economized `T_econ` (docs/model.md section 4).
    Rational(Lti),
    /// `T = 1`: for generic loops in tests (`L = G * exp(-s T_extra)`).
    Unity,
}

impl Arm {
    /// Response at the Laplace variable `s` (rad/s).
    #[inline]
    pub fn eval(&self, s: Complex64) -> Complex64 {
        match self {
            Arm::Delay { tau } => Complex64::new(1.0, 0.0) - (-s * *tau).exp(),
            Arm::Rational(t) => t.eval(s),
            Arm::Unity => Complex64::new(1.0, 0.0),
        }
    }

    /// Round-trip delay `tau` if this is an exact delay arm (its nulls are at `n / tau`).
    pub fn tau(&self) -> Option<f64> {
        match self {
            Arm::Delay { tau } => Some(*tau),
            _ => None,
        }
    }
}

/// A single-loop negative-feedback system: open loop `L(s) = G(s) * T(s) * exp(-s T_extra)`.
///
/// `controller` is `G`, `arm` is `T`; `extra_delay` is an optional pure delay in series
/// (e.g. a processing delay, or the delay of a generic test loop `K e^{-sT}/s`).
#[derive(Debug, Clone, PartialEq)]
pub struct Loop {
    /// The controller `G(s)`.
    pub controller: Lti,
    /// The arm `T(s)`.
    pub arm: Arm,
    /// An extra pure delay in series (s), 0 for none.
    pub extra_delay: f64,
}

/// One frequency point of the loop's response (all complex, dimensionless).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResponsePoint {
    /// Frequency (Hz).
    pub f: f64,
    /// Controller `G`.
    pub g: Complex64,
    /// Arm `T` (including the extra delay).
    pub t: Complex64,
    /// Open loop `L = G T`.
    pub l: Complex64,
    /// Closed loop (noise suppression) `1 / (1 + L)`.
    pub closed: Complex64,
    /// Laser response to a sensing/Doppler error `G / (1 + L)`.
    pub controller_closed: Complex64,
}

impl Loop {
    /// A loop with no extra delay.
    pub fn new(controller: Lti, arm: Arm) -> Self {
        Loop {
            controller,
            arm,
            extra_delay: 0.0,
        }
    }

    /// The arm-locking loop of docs/model.md: `L = G (1 - exp(-s tau))`.
    pub fn arm_locking(controller: Lti, tau: f64) -> Self {
        Loop::new(controller, Arm::Delay { tau })
    }

    /// The same loop with an extra pure delay `t` (s) in series.
    pub fn with_extra_delay(mut self, t: f64) -> Self {
        self.extra_delay = t;
        self
    }

    /// Arm response including the extra delay, at `s` (rad/s).
    #[inline]
    pub fn arm_at(&self, s: Complex64) -> Complex64 {
        let t = self.arm.eval(s);
        if self.extra_delay != 0.0 {
            t * (-s * self.extra_delay).exp()
        } else {
            t
        }
    }

    /// Open loop `L(s)` at the Laplace variable `s` (rad/s); used off the axis by [`poles`].
    #[inline]
    pub fn open_loop_s(&self, s: Complex64) -> Complex64 {
        self.controller.eval(s) * self.arm_at(s)
    }

    /// Open loop `L(f) = G T` at `f` Hz.
    #[inline]
    pub fn open_loop(&self, f: f64) -> Complex64 {
        self.open_loop_s(Complex64::new(0.0, 2.0 * PI * f))
    }

    /// Closed loop (noise suppression) `1 / (1 + L)` at `f` Hz.
    #[inline]
    pub fn closed_loop(&self, f: f64) -> Complex64 {
        1.0 / (1.0 + self.open_loop(f))
    }

    /// `G / (1 + L)` at `f` Hz: the laser's response to a Doppler or sensing error.
    #[inline]
    pub fn controller_closed(&self, f: f64) -> Complex64 {
        let s = Complex64::new(0.0, 2.0 * PI * f);
        let g = self.controller.eval(s);
        g / (1.0 + g * self.arm_at(s))
    }

    /// Everything at one frequency (one evaluation of `G` and `T`).
    pub fn point(&self, f: f64) -> ResponsePoint {
        let s = Complex64::new(0.0, 2.0 * PI * f);
        let g = self.controller.eval(s);
        let t = self.arm_at(s);
        let l = g * t;
        let closed = 1.0 / (1.0 + l);
        ResponsePoint {
            f,
            g,
            t,
            l,
            closed,
            controller_closed: g * closed,
        }
    }

    /// The response at every frequency of `f` (python-control's `bode`, complex).
    pub fn bode(&self, f: &[f64]) -> Vec<ResponsePoint> {
        f.iter().map(|&f| self.point(f)).collect()
    }

    /// The arm nulls `n / tau` (Hz) up to `f_max`, if the arm is an exact delay.
    pub fn nulls(&self, f_max: f64) -> Vec<f64> {
        match self.arm.tau() {
            Some(tau) if tau > 0.0 => arm_nulls(tau, f_max),
            _ => vec![],
        }
    }
}

/// The nulls of `T_arm = 1 - exp(-s tau)`: `n / tau` for `n = 1, 2, ...` up to `f_max` Hz,
/// at most [`grid::MAX_NULLS`] of them (see [`grid::check_grid`]).
pub fn arm_nulls(tau: f64, f_max: f64) -> Vec<f64> {
    let mut v = Vec::new();
    if tau.is_nan() || tau <= 0.0 || !f_max.is_finite() {
        return v;
    }
    let mut n = 1u64;
    loop {
        let f = n as f64 / tau;
        if f > f_max || n > grid::MAX_NULLS {
            break;
        }
        v.push(f);
        n += 1;
    }
    v
}

/// `|T_arm(f)| = 2 |sin(pi f tau)|` in closed form.
pub fn arm_magnitude(tau: f64, f: f64) -> f64 {
    2.0 * (PI * f * tau).sin().abs()
}

/// Convert a magnitude to dB (`20 log10`).
pub fn db(x: f64) -> f64 {
    20.0 * x.log10()
}
