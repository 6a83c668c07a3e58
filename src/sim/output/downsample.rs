//! Rate reducers in front of a run's files: every sample ([`FullRate`]), the anti-alias
//! decimator ([`Decimate`]), or either chosen at run time ([`Saver`]).

use crate::sim::sink::{Frame, NCHAN};
use crate::Result;

/// A streaming rate reducer for `N`-channel frames: the writer's anti-alias stage.
///
/// Implementations keep their state inside (one per run); the hot loop is monomorphised.
pub trait Downsample<const N: usize = NCHAN> {
    /// Takes the next input frame; returns an output frame when one is due.
    fn push<'a>(&'a mut self, frame: &'a Frame<N>) -> Option<&'a Frame<N>>;
    /// Output rate, given the input rate `fs_in`, Hz.
    fn rate_out(&self, fs_in: f64) -> f64;
    /// Delay of the outputs, s: the output produced right after input sample `n` (at time
    /// `n / fs_in`) represents the signal at `n / fs_in - delay_s()`.
    fn delay_s(&self) -> f64;
    /// At the end of a run that stops early (a divergence), pushes out what is still held:
    /// the frames not yet run through, then `pad` copies of the last frame (to bring out
    /// the filter's delay). `emit(offset, y)` gets each output with the offset of the input
    /// that completed it from the next input index (-1: the last real frame; 0, 1, ...:
    /// the padding). By default nothing is held.
    fn flush(&mut self, pad: u64, emit: &mut dyn FnMut(i64, &Frame<N>)) {
        let _ = (pad, emit);
    }
}

/// Keeps every sample (no decimation, no delay).
#[derive(Debug, Clone, Copy, Default)]
pub struct FullRate;

impl<const N: usize> Downsample<N> for FullRate {
    #[inline(always)]
    fn push<'a>(&'a mut self, frame: &'a Frame<N>) -> Option<&'a Frame<N>> {
        Some(frame)
    }
    fn rate_out(&self, fs_in: f64) -> f64 {
        fs_in
    }
    fn delay_s(&self) -> f64 {
        0.0
    }
}

/// The filter crate's anti-alias [`Decimator`](crate::filter::Decimator) on all `N`
/// channels (passband flat to 0.4 of the output rate within 0.01 dB, stopband >= 100 dB).
///
/// Frames are collected into blocks whose length divides the decimation ratio and run
/// through the decimator a block at a time: an output is due only on the last frame of a
/// block, so nothing is held back, and the block loop is 2.6 times as fast as pushing each
/// frame as the model writes it (4.9 against 12.9 ns per frame, 4 kHz -> 10 Hz).
#[derive(Debug, Clone)]
pub struct Decimate<const N: usize = NCHAN> {
    dec: crate::filter::Decimator,
    st: crate::filter::DecimatorState,
    buf: Vec<Frame<N>>,
    len: usize,
    out: Frame<N>,
}

/// Longest block of frames collected before a decimator run.
const MAX_BLOCK: usize = 512;

impl Decimate {
    /// From `fs_in` to `fs_out` Hz for the 8 GRACE-FO channels (an error unless the filter
    /// module can make that ratio).
    pub fn new(fs_in: f64, fs_out: f64) -> Result<Self> {
        Self::with_width(fs_in, fs_out)
    }
}

impl<const N: usize> Decimate<N> {
    /// From `fs_in` to `fs_out` Hz for `N` channels.
    pub fn with_width(fs_in: f64, fs_out: f64) -> Result<Self> {
        let dec = crate::filter::Decimator::new(fs_in, fs_out)?;
        let st = dec.state(N);
        let d = dec.ratio();
        let block = (1..=MAX_BLOCK.min(d))
            .rev()
            .find(|b| d.is_multiple_of(*b))
            .unwrap_or(1);
        Ok(Decimate {
            dec,
            st,
            buf: vec![[0.0; N]; block],
            len: 0,
            out: [0.0; N],
        })
    }

    /// The decimator (its response, delay, stages).
    pub fn decimator(&self) -> &crate::filter::Decimator {
        &self.dec
    }
}

impl<const N: usize> Downsample<N> for Decimate<N> {
    #[inline(always)]
    fn push<'a>(&'a mut self, frame: &'a Frame<N>) -> Option<&'a Frame<N>> {
        self.buf[self.len] = *frame;
        self.len += 1;
        if self.len < self.buf.len() {
            return None;
        }
        self.len = 0;
        // The block length divides the ratio, so only the block's last frame completes an
        // output.
        let mut got = false;
        let out = &mut self.out;
        self.dec.push_block(&mut self.st, &self.buf, |_, y| {
            out.copy_from_slice(y);
            got = true;
        });
        got.then_some(&self.out)
    }
    fn rate_out(&self, _fs_in: f64) -> f64 {
        self.dec.fs_out()
    }
    fn delay_s(&self) -> f64 {
        self.dec.delay_s()
    }
    fn flush(&mut self, pad: u64, emit: &mut dyn FnMut(i64, &Frame<N>)) {
        let block = self.buf.len();
        // The last real frame: the pending block's last, or the last block's (still there).
        let last = self.buf[(self.len + block - 1) % block];
        let held = self.len as i64;
        let mut todo = pad;
        // Frames of the chunk being run, from the first pending one.
        let mut base = -held;
        loop {
            let fill = ((block - self.len) as u64).min(todo) as usize;
            for f in &mut self.buf[self.len..self.len + fill] {
                *f = last;
            }
            todo -= fill as u64;
            let k = self.len + fill;
            let out = &mut self.out;
            self.dec.push_block(&mut self.st, &self.buf[..k], |i, y| {
                out.copy_from_slice(y);
                emit(base + i as i64, out);
            });
            base += k as i64;
            self.len = 0;
            if todo == 0 {
                break;
            }
        }
    }
}

/// What the CLI saves with: every sample, or decimated (one type, chosen at run time; the
/// `match` per sample is perfectly predicted).
#[derive(Debug, Clone)]
pub enum Saver<const N: usize = NCHAN> {
    Full(FullRate),
    Decimated(Box<Decimate<N>>),
}

impl Saver {
    /// `save_rate_hz` `None` or equal to `fs_in`: full rate; otherwise a [`Decimate`]
    /// (8 channels).
    pub fn new(fs_in: f64, save_rate_hz: Option<f64>) -> Result<Self> {
        Self::with_width(fs_in, save_rate_hz)
    }
}

impl<const N: usize> Saver<N> {
    /// [`Saver::new`] for `N` channels.
    pub fn with_width(fs_in: f64, save_rate_hz: Option<f64>) -> Result<Self> {
        match save_rate_hz {
            None => Ok(Saver::Full(FullRate)),
            Some(r) if r == fs_in => Ok(Saver::Full(FullRate)),
            Some(r) => Ok(Saver::Decimated(Box::new(Decimate::with_width(fs_in, r)?))),
        }
    }
}

impl<const N: usize> Downsample<N> for Saver<N> {
    #[inline(always)]
    fn push<'a>(&'a mut self, frame: &'a Frame<N>) -> Option<&'a Frame<N>> {
        match self {
            Saver::Full(f) => f.push(frame),
            Saver::Decimated(d) => d.push(frame),
        }
    }
    fn rate_out(&self, fs_in: f64) -> f64 {
        match self {
            Saver::Full(f) => Downsample::<N>::rate_out(f, fs_in),
            Saver::Decimated(d) => d.rate_out(fs_in),
        }
    }
    fn delay_s(&self) -> f64 {
        match self {
            Saver::Full(f) => Downsample::<N>::delay_s(f),
            Saver::Decimated(d) => d.delay_s(),
        }
    }
    fn flush(&mut self, pad: u64, emit: &mut dyn FnMut(i64, &Frame<N>)) {
        if let Saver::Decimated(d) = self {
            d.flush(pad, emit)
        }
    }
}
