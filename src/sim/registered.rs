//! What the registry needs of a model beyond its per-sample step ([`super::SimModel`]):
//! its defaults, how it is configured from a [`System`], what it checks, its continuous
//! loop and the frequency-domain loop that judges it. Each model implements [`Registered`]
//! in its own file; the `registry!` call in `src/sim/mod.rs` turns the implementations into
//! [`super::Model`]'s methods, so nothing outside a model's file matches on the models.

use super::config::SimConfig;
use super::discrete_loop::DiscreteLoop;
use super::sink::NCHAN;
use super::{Model, SimModel};
use crate::design::SimSettings;
use crate::system::System;
use crate::Result;
use num_complex::Complex64;

/// The frequency-domain loop a model realises: the one the Nyquist verdict before a run
/// judges ([`System::stability_warning`]) and the noise budget that predicts the locked
/// spectrum is computed on (`study::time::predicted_asd`). A kind of loop, not a model:
/// a new model names the loop it realises.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AnalysisLoop {
    /// `G_m (1 - exp(-s tau))` with the loop delay ([`System::delayed_loop`]; the
    /// null-aware scan of the two-arm loop when [`System::needs_scan`]); the budget's total.
    Delayed,
    /// `G_econ T_econ` ([`System::econ_loop`]); the budget's master laser and master shot
    /// terms (the loop has no repeater).
    Economized,
    /// The two-arm loop through the sensor ([`System::two_arm_loop`], always scanned); no
    /// single-arm budget prediction (the model predicts its own spectrum).
    TwoArm,
}

/// A model the registry can run: implemented in the model's file next to its
/// [`SimModel`] and [`DiscreteLoop`] impls (and its `new(&SimConfig)` constructor).
pub trait Registered: SimModel<NCHAN> + DiscreteLoop + Sized + 'static {
    /// Simulated time (s) of a run whose request states none.
    const DEFAULT_DURATION_S: f64;
    /// The frequency-domain loop it realises.
    const ANALYSIS: AnalysisLoop;

    /// Its sample rate (Hz) from a design's simulation settings.
    fn sample_rate_hz(sim: &SimSettings) -> f64;

    /// The rate its samples are saved at when the request leaves it to the model (`None`:
    /// every sample): 10 Hz unless the model says otherwise.
    fn auto_save_rate_hz(_duration_s: f64) -> Option<f64> {
        Some(10.0)
    }

    /// The model a system runs when asked for this one, `asked` (its own variant): itself
    /// unless the model says otherwise (hifi on a two-arm design runs the two-arm model), or
    /// an error naming the design key when the design cannot run it.
    fn runs_as(asked: Model, _sys: &System) -> Result<Model> {
        Ok(asked)
    }

    /// Fills what the model takes from `sys` beyond the common part
    /// [`System::sim_config`] has already set (rates, timing, noise, `sys.controller` as
    /// the controller, no two-arm part): its controller, its own sections.
    fn configure(_sys: &System, _cfg: &mut SimConfig) -> Result<()> {
        Ok(())
    }

    /// Checks what the model needs of `cfg` beyond [`SimConfig::validate`]'s common checks
    /// (errors name the key).
    fn validate(_cfg: &SimConfig) -> Result<()> {
        Ok(())
    }

    /// The continuous counterpart of its [`DiscreteLoop::open_loop`] for `cfg` (exact
    /// delays, continuous filters).
    fn continuous_open_loop(cfg: &SimConfig, f: f64) -> Complex64;
}
