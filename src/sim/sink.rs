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
