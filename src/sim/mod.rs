//! Time-domain models of the arm-locked laser (docs/model.md section 4).
//!
//! - [`config`]: what a run needs ([`SimConfig`], [`Model`], [`Sources`], [`DopplerInput`]);
//! - [`SimModel`]: what a model is (its channel set and per-sample step), and [`MODELS`],
//!   the registry of the models a [`Simulation`] can run;
//! - [`hifi`] / [`econ`]: the two GRACE-FO models' sample loops;
//! - [`discrete_loop`]: the discrete-time loop responses the simulation realises;
//! - [`sink`]: what a model hands each sample to (channels, frames, run control);
//! - [`output`]: streaming decimation, `.npz`/CSV writers, manifests, ensembles.
//!
//! A [`Simulation`] discretises a configuration once (immutable); each
//! [`Simulation::run`] makes fresh states, so one design drives many seeds.
//!
//! Adding a model: a new file with a type implementing [`SimModel`] (its channel set of any
//! width `N`, its state, its `tick`) and a `new(&SimConfig)` constructor, and one line in the
//! `registry!` call below. Any model can also be driven directly with [`drive`], whatever
//! its width.
//!
//! ```
//! use armlock::sim::{Model, SimConfig, Simulation, Sources};
//! use armlock::sim::sink::{Control, Outcome, VecSink};
//! use armlock::lti::Lti;
//! // A toy master controller, just for the example.
//! let mut cfg = SimConfig::new(Model::Econ, Lti::gain(0.5));
//! cfg.duration_s = 0.01;
//! cfg.sources = Sources::MASTER_LASER;
//! let sim = Simulation::new(&cfg).unwrap();
//! let mut sink = VecSink::default();
//! let outcome = sim.run(7, &mut sink, Control::default()).unwrap();
//! assert_eq!(outcome, Outcome::Completed);
//! assert_eq!(sink.frames.len(), 40);
//! ```

mod block;
pub mod config;
pub mod discrete_loop;
pub mod econ;
pub mod hifi;
pub mod output;
pub mod sink;
#[cfg(test)]
mod width_tests;

pub use config::{DopplerInput, Model, NoiseSpec, SimConfig, Sources};
pub use discrete_loop::{continuous_open_loop, discrete_open_loop, DiscreteLoop, Paths};

use crate::Result;
use config::DopplerCursor;
use sink::{ChannelSet, Control, Frame, FrameSink, Outcome, NCHAN};

/// A time-domain model: its channels and its per-sample step, driven by [`drive`]
/// (monomorphised: no dynamic dispatch per sample).
///
/// The model itself is immutable (discretised filters, coefficients); everything a run
/// changes is in [`SimModel::State`], so one model drives any number of seeds.
pub trait SimModel<const N: usize> {
    /// The mutable state of one run.
    type State;
    /// The channels of the frames [`SimModel::tick`] returns, and which are guarded lasers.
    const CHANNELS: ChannelSet<N>;
    /// Indices of channels in the frame the model does not have (filled with NaN): not
    /// saved to a run's files.
    const ABSENT: &'static [usize] = &[];
    /// A fresh state for noise seed `seed`.
    fn state(&self, seed: u64) -> Self::State;
    /// The Doppler the master beat note holds at the coming sample, given the one-way
    /// Doppler `d` there (the constant subtracted from the error after lock).
    fn beat_doppler(&self, st: &Self::State, d: f64) -> f64;
    /// Advances one sample with one-way Doppler `d`, the loop open or closed (`CLOSED`);
    /// `hold` is subtracted from the error.
    fn tick<const CLOSED: bool>(&self, st: &mut Self::State, d: f64, hold: f64) -> Frame<N>;
}

/// One registered model: what the CLI's `--model`, the manifests and the bindings list.
#[derive(Debug, Clone, Copy)]
pub struct ModelEntry {
    /// The model's name (`--model` value, manifest `model`).
    pub name: &'static str,
    /// The configuration value that selects it.
    pub model: Model,
    /// One line on what it is.
    pub summary: &'static str,
    /// Its channel names, in frame order.
    pub channels: &'static [&'static str],
    /// The units of its channels.
    pub units: &'static [&'static str],
    /// Indices of the channels it does not have ([`SimModel::ABSENT`]).
    pub absent: &'static [usize],
}

/// Declares the registered models (one line each: variant of [`Model`], type, name,
/// summary): makes the discretised-loops enum, its construction and run dispatch, and the
/// [`MODELS`] table, so that nothing else lists the models.
macro_rules! registry {
    ($($var:ident => $ty:ty, $name:literal, $summary:literal;)*) => {
        /// The discretised loops of a run (filters and delays of the configured model).
        #[derive(Debug, Clone)]
        enum Loops {
            $($var(Box<$ty>),)*
        }

        impl Loops {
            fn new(cfg: &SimConfig) -> Result<Self> {
                Ok(match cfg.model {
                    $(Model::$var => Loops::$var(Box::new(<$ty>::new(cfg)?)),)*
                })
            }

            fn run<S: FrameSink>(&self, cfg: &SimConfig, seed: u64, sink: &mut S, ctl: Control)
                -> Result<Outcome> {
                match self {
                    $(Loops::$var(m) => drive(m.as_ref(), cfg, seed, sink, ctl),)*
                }
            }
        }

        /// Every model a [`Simulation`] can run, in the CLI's order.
        pub const MODELS: &[ModelEntry] = &[
            $(ModelEntry {
                name: $name,
                model: Model::$var,
                summary: $summary,
                channels: &<$ty as SimModel<NCHAN>>::CHANNELS.names,
                units: &<$ty as SimModel<NCHAN>>::CHANNELS.units,
                absent: <$ty as SimModel<NCHAN>>::ABSENT,
            },)*
        ];
    };
}

registry! {
    Hifi => hifi::Hifi, "hifi", "master and repeater, two-way link with whole-sample delays";
    Econ => econ::Econ, "econ", "one round-trip arm model, no repeater, no actuator";
}

/// The registered model called `name`, if any.
pub fn model_named(name: &str) -> Option<&'static ModelEntry> {
    MODELS.iter().find(|m| m.name == name)
}

/// The registry entry of `model`.
pub fn model_entry(model: Model) -> &'static ModelEntry {
    MODELS
        .iter()
        .find(|m| m.model == model)
        .expect("every Model variant is registered (the registry! macro matches on all)")
}

/// A configuration with its filters discretised, ready to run any number of times.
#[derive(Debug, Clone)]
pub struct Simulation {
    cfg: SimConfig,
    loops: Loops,
}

impl Simulation {
    /// Validates `cfg` and discretises every filter at `cfg.fs`.
    pub fn new(cfg: &SimConfig) -> Result<Self> {
        cfg.validate()?;
        Ok(Simulation {
            cfg: cfg.clone(),
            loops: Loops::new(cfg)?,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// The discrete loop responses this simulation realises.
    pub fn discrete_loop(&self) -> DiscreteLoop<'_> {
        match &self.loops {
            Loops::Hifi(h) => DiscreteLoop::Hifi(h),
            Loops::Econ(e) => DiscreteLoop::Econ(e),
        }
    }

    /// Runs with noise seed `seed` (the configuration's `seed` is not used here), pushing
    /// one frame per sample into `sink`. Stops early on `ctl.stop`, on divergence (the
    /// diverging frame is pushed first) or on a sink error.
    pub fn run<S: FrameSink>(&self, seed: u64, sink: &mut S, ctl: Control) -> Result<Outcome> {
        self.loops.run(&self.cfg, seed, sink, ctl)
    }
}

/// Builds a [`Simulation`] for `cfg` and runs it with `cfg.seed`.
pub fn run<S: FrameSink>(cfg: &SimConfig, sink: &mut S, ctl: Control) -> Result<Outcome> {
    Simulation::new(cfg)?.run(cfg.seed, sink, ctl)
}

/// Samples `*n..end` of one stretch of the run, the loop open or closed (`CLOSED`);
/// `Some(Diverged)` when a guarded channel leaves the guard (a NaN is outside too), after
/// the diverging frame was pushed.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn stretch<const CLOSED: bool, const N: usize, M: SimModel<N>, S: FrameSink<N>>(
    model: &M,
    st: &mut M::State,
    dop: &mut DopplerCursor,
    sink: &mut S,
    n: &mut u64,
    end: u64,
    hold: f64,
    guard: f64,
    fs: f64,
) -> Result<Option<Outcome>> {
    let inside = |x: f64| x.abs() <= guard;
    while *n < end {
        let f = model.tick::<CLOSED>(st, dop.next_value(), hold);
        sink.push(&f)?;
        // (a constant list: unrolled, the indices known at compile time)
        for &i in M::CHANNELS.guarded {
            if !inside(f[i]) {
                return Ok(Some(Outcome::Diverged {
                    at_s: *n as f64 / fs,
                    value_hz: f[i],
                }));
            }
        }
        *n += 1;
    }
    Ok(None)
}

/// Runs `model` with the timing, lock, guard and Doppler of `cfg` and noise seed `seed`:
/// blocks of [`Control::BLOCK`] samples (stop flag, progress and the Doppler recurrence's
/// re-anchoring once per block), the open stretch, the lock, the closed stretch. Any model
/// of any width runs here; [`Simulation::run`] calls it for the registered ones.
#[inline(always)]
pub fn drive<const N: usize, M: SimModel<N>, S: FrameSink<N>>(
    model: &M,
    cfg: &SimConfig,
    seed: u64,
    sink: &mut S,
    ctl: Control,
) -> Result<Outcome> {
    let total = cfg.samples();
    let lock = cfg.lock_sample();
    let guard = cfg.guard_hz;
    let fs = cfg.fs;
    let mut st = model.state(seed);
    let mut dop = DopplerCursor::new(&cfg.doppler, fs);
    let mut hold = 0.0;
    let mut n = 0u64;
    while n < total {
        if ctl.stopped() {
            return Ok(Outcome::Interrupted {
                at_s: n as f64 / fs,
            });
        }
        let end = (n + Control::BLOCK).min(total);
        dop.resync(n);
        let open_end = end.min(lock.max(n));
        if let Some(o) = stretch::<false, N, M, S>(
            model, &mut st, &mut dop, sink, &mut n, open_end, 0.0, guard, fs,
        )? {
            return Ok(o);
        }
        if n == lock && n < end {
            hold = model.beat_doppler(&st, dop.current());
        }
        if let Some(o) =
            stretch::<true, N, M, S>(model, &mut st, &mut dop, sink, &mut n, end, hold, guard, fs)?
        {
            return Ok(o);
        }
        ctl.report(n);
    }
    Ok(Outcome::Completed)
}
