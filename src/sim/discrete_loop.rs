//! The loop responses the simulation actually realises (discrete sections at the model's
//! rate, whole-sample delays), and their continuous counterparts, for checking the time
//! domain against the frequency domain.
//!
//! Each registered model implements [`DiscreteLoop`] in its own file (`hifi.rs`, `econ.rs`,
//! `two_arm.rs`); [`super::Simulation::discrete_loop`] hands it out as `&dyn DiscreteLoop`
//! (dynamic dispatch: these are evaluated per frequency, never per sample). With the sign
//! convention of docs/model.md section 2 (`command = -G(beat)`):
//! - repeater: open loop `L_r = A G_r`, tracking `R = L_r / (1 + L_r)` (repeater laser per
//!   incoming light), suppression `1 / (1 + L_r)` (its free-running noise);
//! - hifi master: `L = G_m A (1 - z^(-2T) R)` with `T` the one-way delay in samples;
//! - econ master: `L = G_econ T_econ`;
//! - two-arm master: `L = G [H_+(P_13 + P_12) - H_-(P_13 - P_12)] Z_D`.
//!
//! The master laser's free-running noise is suppressed by `1 / (1 + L)`.

use super::config::SimConfig;
use super::Simulation;
use crate::Result;
use num_complex::Complex64;

/// The discrete loop responses of one model as a [`Simulation`] realises it. The repeater
/// methods have the defaults of a model without a repeater loop (an ideal repeater, or none).
pub trait DiscreteLoop {
    /// The master loop's open-loop response `L` at `f` Hz.
    fn open_loop(&self, f: f64) -> Complex64;

    /// Noise suppression `1 / (1 + L)` of the master laser.
    fn closed_loop(&self, f: f64) -> Complex64 {
        1.0 / (1.0 + self.open_loop(f))
    }

    /// How each input reaches the locked master laser frequency (for the noise budget). For
    /// the two-arm model `master_shot` and `repeater_shot` are the sensing noise of arm 13
    /// and arm 12 (a master phasemeter's; a far one's enters with the opposite sign) and
    /// `doppler_one_way` arm 13's round-trip Doppler.
    fn paths(&self, f: f64) -> Paths;

    /// The repeater's open loop `A G_r` (zero without a repeater loop).
    fn repeater_open_loop(&self, _f: f64) -> Complex64 {
        Complex64::new(0.0, 0.0)
    }

    /// How the repeater laser follows its incoming light, `L_r / (1 + L_r)` (one for a model
    /// whose arm assumes an ideal repeater).
    fn repeater_tracking(&self, _f: f64) -> Complex64 {
        Complex64::new(1.0, 0.0)
    }

    /// The repeater loop's unity-gain frequency (Hz) and phase margin (deg) (`None` without
    /// a repeater loop or when it does not cross).
    fn repeater_crossing(&self) -> Option<(f64, f64)> {
        None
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

/// The continuous counterpart of [`DiscreteLoop::open_loop`] for `cfg`'s model
/// ([`super::Registered::continuous_open_loop`]): exact delay `exp(-s tau)`, continuous
/// controller, actuator and repeater loop (hifi), `G T_econ` (econ), the two-arm loop
/// through the sensor (two-arm; NaN without its spec).
pub fn continuous_open_loop(cfg: &SimConfig, f: f64) -> Complex64 {
    cfg.model.continuous_open_loop(cfg, f)
}
