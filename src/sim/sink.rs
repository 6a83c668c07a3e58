//! The interface between a model's sample loop and whatever consumes its output.
//!
//! A model calls [`FrameSink::push`] once per simulation sample with every saved channel's
//! value at that sample. The loop is generic over the sink (monomorphised, no dynamic
//! dispatch per sample). Decimation and writing live in [`super::output`].

use crate::Result;
use std::sync::atomic::{AtomicBool, Ordering};

/// Names of the saved channels, in frame order (documented in the README).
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

/// Number of saved channels.
pub const NCHAN: usize = CHANNELS.len();

/// One sample of every channel, in [`CHANNELS`] order.
pub type Frame = [f64; NCHAN];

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

/// Receives the frames of a run, one per simulation sample, in order.
pub trait FrameSink {
    /// Takes one frame. An error stops the run (and is returned by it).
    fn push(&mut self, frame: &Frame) -> Result<()>;
}

/// Keeps every frame in memory: for tests and short runs.
#[derive(Debug, Default, Clone)]
pub struct VecSink {
    pub frames: Vec<Frame>,
}

impl FrameSink for VecSink {
    #[inline]
    fn push(&mut self, frame: &Frame) -> Result<()> {
        self.frames.push(*frame);
        Ok(())
    }
}

impl VecSink {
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
