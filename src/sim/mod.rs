//! Time-domain models of the arm-locked laser (docs/model.md section 4).
//!
//! - [`config`]: what a run needs ([`SimConfig`], [`Model`], [`Sources`], [`DopplerInput`]);
//! - [`hifi`] / [`econ`]: the two models' sample loops;
//! - [`discrete_loop`]: the discrete-time loop responses the simulation realises;
//! - [`sink`]: what a model hands each sample to (channels, frames, run control);
//! - [`output`]: streaming decimation, `.npz`/CSV writers, manifests, ensembles.
//!
//! A [`Simulation`] discretises a configuration once (immutable); each
//! [`Simulation::run`] makes fresh states, so one design drives many seeds.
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

pub use config::{DopplerInput, Model, NoiseSpec, SimConfig, Sources};
pub use discrete_loop::{continuous_open_loop, discrete_open_loop, DiscreteLoop, Paths};

use crate::Result;
use config::DopplerCursor;
use sink::{ch, Control, Frame, FrameSink, Outcome};

/// A configuration with its filters discretised, ready to run any number of times.
#[derive(Debug, Clone)]
pub struct Simulation {
    cfg: SimConfig,
    plant: Plant,
}

#[derive(Debug, Clone)]
enum Plant {
    Hifi(Box<hifi::Hifi>),
    Econ(Box<econ::Econ>),
}

impl Simulation {
    /// Validates `cfg` and discretises every filter at `cfg.fs`.
    pub fn new(cfg: &SimConfig) -> Result<Self> {
        cfg.validate()?;
        let plant = match cfg.model {
            Model::Hifi => Plant::Hifi(Box::new(hifi::Hifi::new(cfg)?)),
            Model::Econ => Plant::Econ(Box::new(econ::Econ::new(cfg)?)),
        };
        Ok(Simulation {
            cfg: cfg.clone(),
            plant,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// The discrete loop responses this simulation realises.
    pub fn discrete_loop(&self) -> DiscreteLoop<'_> {
        match &self.plant {
            Plant::Hifi(h) => DiscreteLoop::Hifi(h),
            Plant::Econ(e) => DiscreteLoop::Econ(e),
        }
    }

    /// Runs with noise seed `seed` (the configuration's `seed` is not used here), pushing
    /// one frame per sample into `sink`. Stops early on `ctl.stop`, on divergence (the
    /// diverging frame is pushed first) or on a sink error.
    pub fn run<S: FrameSink>(&self, seed: u64, sink: &mut S, ctl: Control) -> Result<Outcome> {
        match &self.plant {
            Plant::Hifi(h) => drive(h.as_ref(), &self.cfg, seed, sink, ctl),
            Plant::Econ(e) => drive(e.as_ref(), &self.cfg, seed, sink, ctl),
        }
    }
}

/// Samples `*n..end` with the loop open or closed (`CLOSED`); `Some(Diverged)` when the guard
/// trips (a NaN is outside too), after the diverging frame was pushed.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn phase<const CLOSED: bool, C: Core, S: FrameSink>(
    core: &C,
    st: &mut C::State,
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
        let f = core.tick::<CLOSED>(st, dop.next_value(), hold);
        sink.push(&f)?;
        let bad = if !inside(f[ch::MASTER]) {
            Some(f[ch::MASTER])
        } else if C::HAS_REPEATER && !inside(f[ch::REPEATER]) {
            Some(f[ch::REPEATER])
        } else {
            None
        };
        if let Some(v) = bad {
            return Ok(Some(Outcome::Diverged {
                at_s: *n as f64 / fs,
                value_hz: v,
            }));
        }
        *n += 1;
    }
    Ok(None)
}

/// Builds a [`Simulation`] for `cfg` and runs it with `cfg.seed`.
pub fn run<S: FrameSink>(cfg: &SimConfig, sink: &mut S, ctl: Control) -> Result<Outcome> {
    Simulation::new(cfg)?.run(cfg.seed, sink, ctl)
}

/// One model's per-sample step, driven by [`drive`].
pub(crate) trait Core {
    type State;
    /// Whether the `repeater` channel is a laser to guard (hifi).
    const HAS_REPEATER: bool;
    fn state(&self, seed: u64) -> Self::State;
    /// The Doppler the master beat note holds at the coming sample, given the one-way
    /// Doppler `d` there (the constant subtracted from the error after lock).
    fn beat_doppler(&self, st: &Self::State, d: f64) -> f64;
    /// Advances one sample with one-way Doppler `d`; `hold` is subtracted from the error.
    fn tick<const CLOSED: bool>(&self, st: &mut Self::State, d: f64, hold: f64) -> Frame;
}

/// The sample loop shared by both models: blocks of [`Control::BLOCK`] samples (stop flag,
/// progress and the Doppler recurrence's re-anchoring once per block), the open phase, the
/// lock, the closed phase.
#[inline(always)]
fn drive<C: Core, S: FrameSink>(
    core: &C,
    cfg: &SimConfig,
    seed: u64,
    sink: &mut S,
    ctl: Control,
) -> Result<Outcome> {
    let total = cfg.samples();
    let lock = cfg.lock_sample();
    let guard = cfg.guard_hz;
    let fs = cfg.fs;
    let mut st = core.state(seed);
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
        if let Some(o) = phase::<false, C, S>(
            core, &mut st, &mut dop, sink, &mut n, open_end, 0.0, guard, fs,
        )? {
            return Ok(o);
        }
        if n == lock && n < end {
            hold = core.beat_doppler(&st, dop.current());
        }
        if let Some(o) =
            phase::<true, C, S>(core, &mut st, &mut dop, sink, &mut n, end, hold, guard, fs)?
        {
            return Ok(o);
        }
        ctl.report(n);
    }
    Ok(Outcome::Completed)
}
