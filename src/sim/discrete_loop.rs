//! The loop responses the simulation actually realises (discrete sections at the model's
//! rate, whole-sample delays), and their continuous counterparts, for checking the time
//! domain against the frequency domain.
//!
//! With the sign convention of docs/model.md section 2 (`command = -G(beat)`):
//! - repeater: open loop `L_r = A G_r`, tracking `R = L_r / (1 + L_r)` (repeater laser per
//!   incoming light), suppression `1 / (1 + L_r)` (its free-running noise);
//! - hifi master: `L = G_m A (1 - z^(-2T) R)` with `T` the one-way delay in samples;
//! - econ master: `L = G_econ T_econ`.
//!
//! The master laser's free-running noise is suppressed by `1 / (1 + L)`.

use super::config::{Model, SimConfig};
use super::econ::Econ;
use super::hifi::Hifi;
use super::two_arm::TwoArm;
use super::Simulation;
use crate::Result;
use num_complex::Complex64;
use std::f64::consts::PI;

/// The discrete responses of one [`Simulation`] (borrowed from it).
#[derive(Debug, Clone, Copy)]
pub enum DiscreteLoop<'a> {
    Hifi(&'a Hifi),
    Econ(&'a Econ),
    TwoArm(&'a TwoArm),
}

impl DiscreteLoop<'_> {
    /// The master loop's open-loop response `L` at `f` Hz.
    pub fn open_loop(&self, f: f64) -> Complex64 {
        match self {
            DiscreteLoop::Hifi(h) => {
                let fs = h.fs;
                let z2t = Complex64::from_polar(1.0, -2.0 * PI * f * (2 * h.delay) as f64 / fs);
                h.gm.sys.response_hz(f)
                    * h.act.sys.response_hz(f)
                    * (1.0 - z2t * self.repeater_tracking(f))
            }
            DiscreteLoop::Econ(e) => e.gm.sys.response_hz(f) * e.arm.sys.response_hz(f),
            DiscreteLoop::TwoArm(t) => t.open_loop(f),
        }
    }

    /// Noise suppression `1 / (1 + L)` of the master laser.
    pub fn closed_loop(&self, f: f64) -> Complex64 {
        1.0 / (1.0 + self.open_loop(f))
    }

    /// How each input reaches the locked master laser frequency (for the noise budget). For
    /// the two-arm model `master_shot` and `repeater_shot` are the sensing noise of arm 13
    /// and arm 12 (a master phasemeter's; a far one's enters with the opposite sign) and
    /// `doppler_one_way` arm 13's round-trip Doppler.
    pub fn paths(&self, f: f64) -> Paths {
        let l = self.open_loop(f);
        let cl = 1.0 / (1.0 + l);
        match self {
            DiscreteLoop::Hifi(h) => {
                // nu_m (1 + L) = nfm - A G [shm - z^-T S nfr + z^-T R shr - (1 + z^-T R) D]
                let ag = h.act.sys.response_hz(f) * h.gm.sys.response_hz(f) * cl;
                let zt = Complex64::from_polar(1.0, -2.0 * PI * f * h.delay as f64 / h.fs);
                let lr = self.repeater_open_loop(f);
                let (r, s) = (lr / (1.0 + lr), 1.0 / (1.0 + lr));
                Paths {
                    master_laser: cl,
                    repeater_laser: ag * zt * s,
                    master_shot: -ag,
                    repeater_shot: -ag * zt * r,
                    doppler_one_way: ag * (1.0 + zt * r),
                }
            }
            DiscreteLoop::Econ(e) => {
                // nu (1 + L) = nfm - G (shm - 2 D)
                let g = e.gm.sys.response_hz(f) * cl;
                Paths {
                    master_laser: cl,
                    repeater_laser: Complex64::new(0.0, 0.0),
                    master_shot: -g,
                    repeater_shot: Complex64::new(0.0, 0.0),
                    doppler_one_way: 2.0 * g,
                }
            }
            DiscreteLoop::TwoArm(t) => {
                // nu (1 + L) = nf - G Z_D (a n_13 + b n_12), n_1j the sensing noise of arm
                // 1j (master phasemeter minus far one) or minus its Doppler error.
                let (g, [a, b], zd) = t.parts(f);
                let gz = g * zd * cl;
                Paths {
                    master_laser: cl,
                    repeater_laser: Complex64::new(0.0, 0.0),
                    master_shot: -gz * a,
                    repeater_shot: -gz * b,
                    doppler_one_way: gz * a,
                }
            }
        }
    }

    /// The repeater's open loop `A G_r` (hifi; zero for econ).
    pub fn repeater_open_loop(&self, f: f64) -> Complex64 {
        match self {
            DiscreteLoop::Hifi(h) => h.act.sys.response_hz(f) * h.gr.sys.response_hz(f),
            DiscreteLoop::Econ(_) | DiscreteLoop::TwoArm(_) => Complex64::new(0.0, 0.0),
        }
    }

    /// How the repeater laser follows its incoming light, `L_r / (1 + L_r)` (hifi; one for
    /// econ, whose arm model assumes an ideal repeater).
    pub fn repeater_tracking(&self, f: f64) -> Complex64 {
        match self {
            DiscreteLoop::Hifi(_) => {
                let l = self.repeater_open_loop(f);
                l / (1.0 + l)
            }
            DiscreteLoop::Econ(_) | DiscreteLoop::TwoArm(_) => Complex64::new(1.0, 0.0),
        }
    }

    /// The repeater loop's unity-gain frequency (Hz) and phase margin (deg), found by
    /// bisection of `|A G_r| = 1` between 1 Hz and Nyquist (hifi; `None` for econ or when
    /// the loop does not cross).
    pub fn repeater_crossing(&self) -> Option<(f64, f64)> {
        let DiscreteLoop::Hifi(h) = self else {
            return None;
        };
        let g = |f: f64| self.repeater_open_loop(f).norm() - 1.0;
        let (mut lo, mut hi) = (1.0, 0.4999 * h.fs);
        if g(lo) < 0.0 || g(hi) > 0.0 {
            return None;
        }
        for _ in 0..100 {
            let mid = (lo * hi).sqrt();
            if g(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let l = self.repeater_open_loop(lo);
        Some((lo, 180.0 - l.arg().abs().to_degrees()))
    }
}

/// Transfer functions from each input to the locked master laser frequency (closed loop,
/// after the lock; the held Doppler constant aside).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Paths {
    /// Master free-running noise: `1 / (1 + L)`.
    pub master_laser: Complex64,
    /// Repeater free-running noise, through the repeater's residual `1/(1 + L_r)`, the
    /// link and the master loop.
    pub repeater_laser: Complex64,
    /// Master phasemeter shot noise.
    pub master_shot: Complex64,
    /// Repeater phasemeter shot noise.
    pub repeater_shot: Complex64,
    /// The one-way Doppler `D` (entering twice along the light's path).
    pub doppler_one_way: Complex64,
}

/// The discrete master open loop `L(f)` of `cfg` (builds the filters: for sweeps, use
/// [`Simulation::discrete_loop`] once instead).
pub fn discrete_open_loop(cfg: &SimConfig, f: f64) -> Result<Complex64> {
    Ok(Simulation::new(cfg)?.discrete_loop().open_loop(f))
}

/// The continuous counterpart of [`DiscreteLoop::open_loop`]: exact delay `exp(-s tau)`,
/// continuous controller, actuator and repeater loop (hifi), or `G T_econ` (econ).
pub fn continuous_open_loop(cfg: &SimConfig, f: f64) -> Complex64 {
    match cfg.model {
        Model::Hifi => {
            let a = cfg.actuator.eval_hz(f);
            let lr = a * cfg.repeater_controller.eval_hz(f);
            let r = lr / (1.0 + lr);
            let delay = Complex64::from_polar(1.0, -2.0 * PI * f * cfg.tau_s);
            cfg.controller.eval_hz(f) * a * (1.0 - delay * r)
        }
        Model::Econ => cfg.controller.eval_hz(f) * cfg.arm.eval_hz(f),
        Model::TwoArm => match &cfg.two_arm {
            Some(t) => crate::sensor::TwoArmLoop::new(
                cfg.controller.clone(),
                t.sensor.clone(),
                t.arms,
                t.loop_delay_s,
            )
            .map(|lp| lp.open_loop(f))
            .unwrap_or(Complex64::new(f64::NAN, f64::NAN)),
            None => Complex64::new(f64::NAN, f64::NAN),
        },
    }
}
