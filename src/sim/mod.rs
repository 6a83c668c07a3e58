//! Time-domain models of the arm-locked laser (docs/model.md section 4).
//!
//! - [`config`]: what a run needs ([`SimConfig`], [`Model`], [`Sources`], [`DopplerInput`]);
//! - [`SimModel`]: what a model is (its channel set and per-sample step), and [`MODELS`],
//!   the registry of the models a [`Simulation`] can run;
//! - [`hifi`] / [`econ`]: the two GRACE-FO models' sample loops; [`two_arm`]: LISA's;
//! - [`discrete_loop`]: the discrete-time loop responses the simulation realises
//!   ([`DiscreteLoop`], one impl per model);
//! - [`sink`]: what a model hands each sample to (channels, frames, run control);
//! - [`output`]: streaming decimation, `.npz`/CSV writers, manifests, ensembles.
//!
//! A [`Simulation`] discretises a configuration once (immutable); each
//! [`Simulation::run`] makes fresh states, so one design drives many seeds.
//!
//! Adding a model: a new file with a type implementing [`SimModel`] (its channel set of any
//! width `N`, its state, its `tick`), [`DiscreteLoop`] (its discrete loop responses) and
//! [`Registered`] (its default rate and duration, how it fills its [`SimConfig`] from a
//! [`crate::system::System`], its checks, its continuous loop, the [`AnalysisLoop`] that
//! judges it), a `new(&SimConfig)` constructor, and one line in the `registry!` call
//! below: the CLI's `--model`, the run API, the manifests, the bindings and the studies
//! follow from the registry. Any model can also be driven directly with [`drive`],
//! whatever its width.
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
mod registered;
pub mod sink;
pub mod two_arm;
mod two_arm_input;
#[cfg(test)]
mod width_tests;

pub use config::{DopplerInput, NoiseSpec, SimConfig, Sources};
pub use discrete_loop::{continuous_open_loop, discrete_open_loop, DiscreteLoop, Paths};
pub use registered::{AnalysisLoop, Registered};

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
    /// Whether [`SimModel::tick`] reads the single-arm Doppler `d` of
    /// [`SimConfig::doppler`]: a model that takes its Doppler elsewhere (the two-arm model,
    /// per arm) says `false`, and [`drive`] then passes 0 without evaluating it.
    const SINGLE_ARM_DOPPLER: bool = true;
    /// Whether [`Simulation::run`] drives this model with its loop compiled for AVX2 and FMA
    /// (when the CPU has them; same bits either way). The two-arm model says `true` (~6 % fewer
    /// instructions per sample: 1085 -> 1018); the GRACE-FO models keep the portable loop, which an earlier
    /// AVX2 trial found ~5 % faster for them (docs/performance.md).
    const AVX2_LOOP: bool = false;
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
    /// One line on what it is (the `--model` help).
    pub summary: &'static str,
    /// Its channel names, in frame order.
    pub channels: &'static [&'static str],
    /// The units of its channels.
    pub units: &'static [&'static str],
    /// Indices of the channels it does not have ([`SimModel::ABSENT`]).
    pub absent: &'static [usize],
    /// Whether it reads the single-arm Doppler of [`SimConfig::doppler`]
    /// ([`SimModel::SINGLE_ARM_DOPPLER`]).
    pub single_arm_doppler: bool,
    /// Simulated time (s) of a run whose request states none
    /// ([`Registered::DEFAULT_DURATION_S`]).
    pub default_duration_s: f64,
    /// The frequency-domain loop it realises ([`Registered::ANALYSIS`]).
    pub analysis: AnalysisLoop,
}

/// Declares the registered models (one line each: variant of [`Model`], type, name,
/// summary): makes [`Model`] and its methods (each forwards to the type's [`Registered`]
/// impl), the discretised-loops enum with its construction, run dispatch and discrete
/// responses, and the [`MODELS`] table, so that nothing else lists the models.
macro_rules! registry {
    ($($var:ident => $ty:ty, $name:literal, $summary:literal;)*) => {
        /// Which time-domain model (docs/model.md section 4): one variant per registered
        /// model, generated by the registry below.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum Model {
            $(#[doc = $summary] $var,)*
        }

        impl Model {
            /// The model's registered name (`"hifi"`, `"econ"`, ...).
            pub fn name(self) -> &'static str {
                match self {
                    $(Model::$var => $name,)*
                }
            }

            /// Its sample rate (Hz) from a design's simulation settings.
            pub fn sample_rate_hz(self, sim: &crate::design::SimSettings) -> f64 {
                match self {
                    $(Model::$var => <$ty as Registered>::sample_rate_hz(sim),)*
                }
            }

            /// The rate a run of `duration_s` is saved at when the request leaves it to
            /// the model (`None`: every sample).
            pub fn auto_save_rate_hz(self, duration_s: f64) -> Option<f64> {
                match self {
                    $(Model::$var => <$ty as Registered>::auto_save_rate_hz(duration_s),)*
                }
            }

            /// The model `sys` runs when asked for this one, or why it cannot
            /// ([`Registered::runs_as`]).
            pub fn runs_as(self, sys: &crate::system::System) -> Result<Model> {
                match self {
                    $(Model::$var => <$ty as Registered>::runs_as(self, sys),)*
                }
            }

            /// Fills the model's own part of `cfg` from `sys` ([`Registered::configure`]).
            pub(crate) fn configure(
                self,
                sys: &crate::system::System,
                cfg: &mut SimConfig,
            ) -> Result<()> {
                match self {
                    $(Model::$var => <$ty as Registered>::configure(sys, cfg),)*
                }
            }

            /// The model's own checks of `cfg` ([`Registered::validate`]).
            pub(crate) fn validate(self, cfg: &SimConfig) -> Result<()> {
                match self {
                    $(Model::$var => <$ty as Registered>::validate(cfg),)*
                }
            }

            /// The continuous open loop of `cfg` at `f` Hz
            /// ([`Registered::continuous_open_loop`]).
            pub fn continuous_open_loop(self, cfg: &SimConfig, f: f64) -> num_complex::Complex64 {
                match self {
                    $(Model::$var => <$ty as Registered>::continuous_open_loop(cfg, f),)*
                }
            }

            /// Its registry entry.
            pub fn entry(self) -> &'static ModelEntry {
                model_entry(self)
            }
        }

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
                    $(Loops::$var(m) => drive_as_asked(m.as_ref(), cfg, seed, sink, ctl),)*
                }
            }

            fn discrete(&self) -> &dyn DiscreteLoop {
                match self {
                    $(Loops::$var(m) => m.as_ref(),)*
                }
            }

            fn any(&self) -> &dyn std::any::Any {
                match self {
                    $(Loops::$var(m) => m.as_ref(),)*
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
                single_arm_doppler: <$ty as SimModel<NCHAN>>::SINGLE_ARM_DOPPLER,
                default_duration_s: <$ty as Registered>::DEFAULT_DURATION_S,
                analysis: <$ty as Registered>::ANALYSIS,
            },)*
        ];
    };
}

registry! {
    Hifi => hifi::Hifi, "hifi",
        "High fidelity: master and repeater, two-way link with whole-sample delays, 100 kHz";
    Econ => econ::Econ, "econ",
        "Economized: one round-trip arm model, no repeater, no actuator, 4 kHz";
    TwoArm => two_arm::TwoArm, "two-arm",
        "LISA: master, two transponders, two arms (Lagrange delays), sensor from both beats \
         (a two-arm design runs it with `hifi` too)";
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
    /// Validates `cfg` and discretises every filter at `cfg.sample_rate_hz`.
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

    /// The discrete loop responses this simulation realises (its model's [`DiscreteLoop`]).
    pub fn discrete_loop(&self) -> &dyn DiscreteLoop {
        self.loops.discrete()
    }

    /// The discretised model itself if it is an `M` (`sim.model::<two_arm::TwoArm>()`), for
    /// what only that model has.
    pub fn model<M: 'static>(&self) -> Option<&M> {
        self.loops.any().downcast_ref()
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
        // (a constant: the branch is compiled away)
        let d = if M::SINGLE_ARM_DOPPLER {
            dop.next_value()
        } else {
            0.0
        };
        let f = model.tick::<CLOSED>(st, d, hold);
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

/// [`drive`], or [`drive_avx2`] for a model that asks for it ([`SimModel::AVX2_LOOP`]) on a
/// CPU with AVX2.
#[inline(always)]
fn drive_as_asked<const N: usize, M: SimModel<N>, S: FrameSink<N>>(
    model: &M,
    cfg: &SimConfig,
    seed: u64,
    sink: &mut S,
    ctl: Control,
) -> Result<Outcome> {
    #[cfg(target_arch = "x86_64")]
    if M::AVX2_LOOP
        && std::arch::is_x86_feature_detected!("avx2")
        && std::arch::is_x86_feature_detected!("fma")
    {
        // SAFETY: only on a CPU with AVX2 and FMA.
        return unsafe { drive_avx2(model, cfg, seed, sink, ctl) };
    }
    drive(model, cfg, seed, sink, ctl)
}

/// [`drive`] compiled for AVX2 and FMA: everything it inlines (the model's step, the noise
/// shaping, the filters) gets three-operand and four-lane instructions, and the explicit
/// `f64::mul_add`s a model asks for become one instruction. Rust never contracts
/// `a * b + c` on its own, so the bits are [`drive`]'s (where `mul_add` runs in software);
/// ~6 % fewer instructions per two-arm sample when it came (1085 -> 1018).
///
/// # Safety
/// Only on a CPU with AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn drive_avx2<const N: usize, M: SimModel<N>, S: FrameSink<N>>(
    model: &M,
    cfg: &SimConfig,
    seed: u64,
    sink: &mut S,
    ctl: Control,
) -> Result<Outcome> {
    drive(model, cfg, seed, sink, ctl)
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
    let fs = cfg.sample_rate_hz;
    let mut st = model.state(seed);
    // A model without single-arm Doppler gets a zero cursor (never advanced; re-anchored
    // once per block, at no cost that matters).
    let zero = DopplerInput::ZERO;
    let input = if M::SINGLE_ARM_DOPPLER {
        &cfg.doppler
    } else {
        &zero
    };
    let mut dop = DopplerCursor::new(input, fs);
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
