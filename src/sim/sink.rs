//! The interface between a model's sample loop and whatever consumes its output.
//!
//! A model calls [`FrameSink::push`] once per simulation sample with every saved channel's
//! value at that sample: a frame `[f64; N]` whose width and channel names the model declares
//! in its [`ChannelSet`] (the GRACE-FO models use the 8 channels of [`CHANNELS`], the default
//! width of every type here). The loop is generic over the sink (monomorphised, no dynamic
//! dispatch per sample). Decimation and writing live in [`super::output`].

use crate::Result;
use std::sync::atomic::{AtomicBool, Ordering};

/// Names of the GRACE-FO models' channels, in frame order (documented in the README).
pub const CHANNELS: [&str; 8] = [
    "master",
    "master_free",
    "error",
    "command",
    "repeater",
    "beat_master",
    "beat_repeater",
    "doppler",
];

/// Number of the GRACE-FO models' channels (the default frame width).
pub const NCHAN: usize = CHANNELS.len();

/// One sample of every channel of an `N`-channel model (by default the GRACE-FO models',
/// in [`CHANNELS`] order).
pub type Frame<const N: usize = NCHAN> = [f64; N];

/// A model's named channels: what its frames hold, in frame order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelSet<const N: usize> {
    /// Channel names (column names in `run.npz`).
    pub names: [&'static str; N],
    /// Units of each channel.
    pub units: [&'static str; N],
    /// Indices of the channels that are lasers guarded against divergence, checked in this
    /// order each sample; the first one is the channel the manifest's statistics describe.
    pub guarded: &'static [usize],
}

impl<const N: usize> ChannelSet<N> {
    /// The channel whose statistics a run's manifest reports (the first guarded laser, else
    /// channel 0).
    pub fn stats_channel(&self) -> usize {
        self.guarded.first().copied().unwrap_or(0)
    }
}

/// The GRACE-FO models' channel set with the lasers `guarded` (every channel in Hz).
pub const fn grace_channels(guarded: &'static [usize]) -> ChannelSet<NCHAN> {
    ChannelSet {
        names: CHANNELS,
        units: ["Hz"; NCHAN],
        guarded,
    }
}

/// Index of each channel in a [`Frame`].
pub mod ch {
    pub const MASTER: usize = 0;
    pub const MASTER_FREE: usize = 1;
    pub const ERROR: usize = 2;
    pub const COMMAND: usize = 3;
    pub const REPEATER: usize = 4;
    pub const BEAT_MASTER: usize = 5;
    pub const BEAT_REPEATER: usize = 6;
    pub const DOPPLER: usize = 7;
}

/// Receives the `N`-channel frames of a run, one per simulation sample, in order.
pub trait FrameSink<const N: usize = NCHAN> {
    /// Takes one frame. An error stops the run (and is returned by it).
    fn push(&mut self, frame: &Frame<N>) -> Result<()>;
}

/// Keeps every frame in memory: for tests and short runs.
#[derive(Debug, Default, Clone)]
pub struct VecSink<const N: usize = NCHAN> {
    pub frames: Vec<Frame<N>>,
}

impl<const N: usize> FrameSink<N> for VecSink<N> {
    #[inline]
    fn push(&mut self, frame: &Frame<N>) -> Result<()> {
        self.frames.push(*frame);
        Ok(())
    }
}

impl<const N: usize> VecSink<N> {
    /// One channel as a series.
    pub fn channel(&self, index: usize) -> Vec<f64> {
        self.frames.iter().map(|f| f[index]).collect()
    }
}

/// How a run is watched and stopped from outside (checked once per block of samples,
/// never per sample).
#[derive(Default, Clone, Copy)]
pub struct Control<'a> {
    /// Set to stop the run early (Ctrl-C); the run then reports [`Outcome::Interrupted`].
    pub stop: Option<&'a AtomicBool>,
    /// Called with the number of samples done so far, once per block.
    pub progress: Option<&'a (dyn Fn(u64) + Sync)>,
}

impl Control<'_> {
    /// Samples between checks of `stop` and calls of `progress`.
    pub const BLOCK: u64 = 1 << 16;

    /// Whether the run was asked to stop.
    pub fn stopped(&self) -> bool {
        self.stop.is_some_and(|s| s.load(Ordering::Relaxed))
    }

    /// Reports progress.
    pub fn report(&self, done: u64) {
        if let Some(p) = self.progress {
            p(done);
        }
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    /// Ran for the whole duration.
    Completed,
    /// Stopped from outside at time `at_s`.
    Interrupted { at_s: f64 },
    /// A laser left the guard range at `at_s` with frequency `value_hz`.
    Diverged { at_s: f64, value_hz: f64 },
}

/// Keeps chosen channels of every frame as columns (one `Vec` per channel): the in-memory
/// sink of the run API ([`crate::run::simulate_in_memory`]) and of tests.
///
/// ```
/// use armlock::sim::sink::{ch, ColumnSink, Control};
/// use armlock::sim::{Model, SimConfig, Simulation, Sources};
/// use armlock::lti::Lti;
/// let mut cfg = SimConfig::new(Model::Econ, Lti::gain(0.5));
/// cfg.duration_s = 0.01; // 40 samples at 4 kHz
/// cfg.sources = Sources::MASTER_LASER;
/// let mut cols = ColumnSink::new(&[ch::MASTER, ch::ERROR]);
/// Simulation::new(&cfg).unwrap().run(7, &mut cols, Control::default()).unwrap();
/// assert_eq!(cols.len(), 40);
/// assert_eq!(cols.column("error").unwrap().len(), 40);
/// assert!(cols.column("doppler").is_none()); // not kept
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ColumnSink {
    /// The kept channels' indices in a [`Frame`].
    pub channels: Vec<usize>,
    /// One column per kept channel, in `channels` order.
    pub columns: Vec<Vec<f64>>,
}

impl ColumnSink {
    /// Keeps the channels `channels` (indices from [`ch`]).
    pub fn new(channels: &[usize]) -> Self {
        ColumnSink {
            channels: channels.to_vec(),
            columns: vec![Vec::new(); channels.len()],
        }
    }

    /// Keeps every channel, in [`CHANNELS`] order.
    pub fn all() -> Self {
        ColumnSink::new(&(0..NCHAN).collect::<Vec<_>>())
    }

    /// Samples kept so far.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// Whether no sample was kept.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The column of the channel named `name` (see [`CHANNELS`]), if kept.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        let i = CHANNELS.iter().position(|c| *c == name)?;
        let k = self.channels.iter().position(|&c| c == i)?;
        Some(&self.columns[k])
    }
}

impl FrameSink for ColumnSink {
    #[inline]
    fn push(&mut self, frame: &Frame) -> Result<()> {
        for (col, &i) in self.columns.iter_mut().zip(&self.channels) {
            col.push(frame[i]);
        }
        Ok(())
    }
}
