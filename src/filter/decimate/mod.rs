//! Streaming multi-channel, multi-stage anti-alias decimator.
//!
//! Design (see [`Decimator::new`]): a cheap first stage (a cascade of `N` boxcars of length
//! `R1`, i.e. the response of a CIC filter but run as an FIR, because a recursive CIC's
//! integrators do not cancel exactly in floating point) whose nulls at multiples of
//! `fs_in/R1` only have to protect the final band `[0, fs_out/2]`, followed by
//! Kaiser-windowed-sinc FIR stages, each an input-driven polyphase decimator ([`stage`]).
//!
//! - [`plan`]: the cheapest chain of stages that meets the specification;
//! - [`stage`]: one stage's coefficients, accumulators and per-frame update;
//! - [`block`]: the paths for a frame width `N` known at compile time (per frame and per
//!   block of frames), generic so every model's channel set gets the unrolled loops;
//! - `avx2`: the same for 8 channels with explicit AVX2 vectors (x86_64).

#[cfg(target_arch = "x86_64")]
mod avx2;
mod block;
mod plan;
mod stage;

use super::fir::{fir_gain, kaiser_beta, kaiser_lowpass};
use crate::error::{Error, Result};
use plan::{boxcar_ok, boxcar_taps, divisors, plan_fir, FirPlan, ATTEN_DB, PASS};
use stage::{Stage, StageState};
use std::collections::HashMap;

/// An immutable multi-stage decimator from `fs_in` to `fs_out` (integer ratio), with passband
/// flat to `0.4 fs_out` within 0.01 dB and at least 100 dB (designed for 110 dB) rejection of
/// everything that would alias into `[0, 0.5 fs_out]`, i.e. of every input frequency in
/// `[0.5 fs_out, fs_in/2]`.
///
/// Timing: the output frame returned by the push of input frame `n` (0-based, time
/// `n / fs_in`) estimates the signal at time `n / fs_in - delay_s()`. Outputs are returned on
/// input frames `n = (k + 1) D - 1` (`D = fs_in/fs_out`). States start at zero, i.e. as if the
/// input had been zero before the first frame.
///
/// ```
/// use armlock::filter::Decimator;
/// let dec = Decimator::new(4e3, 10.0).unwrap();
/// let mut st = dec.state(2);
/// let mut outputs = 0;
/// for n in 0..40_000 {
///     if let Some(y) = dec.push(&mut st, &[1.0, n as f64]) {
///         outputs += 1;
///         assert_eq!(y.len(), 2);
///     }
/// }
/// assert_eq!(outputs, 100);
/// ```
#[derive(Debug, Clone)]
pub struct Decimator {
    stages: Vec<Stage>,
    fs_in: f64,
    fs_out: f64,
    ratio: usize,
    /// Whether the CPU has AVX2 (detected once): the 8-channel path then runs with 4-wide
    /// vectors. Same operations, no FMA, so the results are bit-identical either way.
    avx2: bool,
}

/// Per-run state of a [`Decimator`] for a fixed number of channels; its memory is fixed.
#[derive(Debug, Clone)]
pub struct DecimatorState {
    stages: Vec<StageState>,
    /// Output buffer when there are no stages (ratio 1).
    out: Vec<f64>,
}

impl DecimatorState {
    /// Bytes of sample memory held (accumulators and buffers); independent of run length.
    pub fn memory_bytes(&self) -> usize {
        let n: usize = self
            .stages
            .iter()
            .map(|s| s.acc.len() + s.out.len())
            .sum::<usize>()
            + self.out.len();
        n * std::mem::size_of::<f64>()
    }

    /// Number of channels.
    pub fn channels(&self) -> usize {
        self.out.len()
    }
}

/// Whether the CPU supports AVX2 (false off x86_64).
fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

impl Decimator {
    /// Designs a decimator from `fs_in` to `fs_out` (Hz); `fs_in / fs_out` must be an integer.
    ///
    /// The plan minimises multiply-adds per input sample: an optional boxcar-cascade first
    /// stage (order 1..=4, droop <= 0.006 dB at `0.4 fs_out`, >= 110 dB at
    /// `k fs_in/R1 +- fs_out/2`), then Kaiser stages whose stopbands start at
    /// `fs_stage_out - fs_out/2` (the final one at `fs_out/2`), each designed for 110 dB.
    /// 100 kHz -> 10 Hz: boxcar^2 by 25, then Kaiser stages (see `stages()`).
    pub fn new(fs_in: f64, fs_out: f64) -> Result<Decimator> {
        let origin = "decimator";
        if !(fs_in.is_finite() && fs_in > 0.0 && fs_out.is_finite() && fs_out > 0.0) {
            return Err(Error::input(
                origin,
                format!("rates {fs_in} Hz -> {fs_out} Hz: expected positive finite numbers"),
            ));
        }
        let d = (fs_in / fs_out).round();
        if d < 1.0 || ((fs_in / fs_out) - d).abs() > 1e-9 * d || d > 1e9 {
            return Err(Error::input(
                origin,
                format!(
                    "rates {fs_in} Hz -> {fs_out} Hz: the input rate must be an integer multiple \
                     (1..1e9) of the output rate"
                ),
            ));
        }
        let d = d as usize;
        let mut memo = HashMap::new();
        // Option without a boxcar stage.
        let (c0, p0) = plan_fir(d, fs_out, &mut memo);
        let mut best: (f64, Option<(usize, usize)>, Vec<FirPlan>) = (c0, None, p0);
        for r1 in divisors(d)
            .into_iter()
            .rev()
            .filter(|&r| r > 1 && d / r >= 2)
        {
            if let Some(n) = (1..=4).find(|&n| boxcar_ok(r1, n, fs_in, fs_out)) {
                let (c, p) = plan_fir(d / r1, fs_out, &mut memo);
                let cost = n as f64 + c / r1 as f64;
                if cost < best.0 {
                    best = (cost, Some((r1, n)), p);
                }
            }
        }
        let mut stages = Vec::new();
        let mut rate = fs_in;
        if let Some((r1, n)) = best.1 {
            stages.push(Stage::new(boxcar_taps(r1, n), r1, rate, Some(n)));
            rate /= r1 as f64;
        }
        for p in best.2 {
            let cutoff = (PASS * fs_out + p.stop) / 2.0 / rate;
            let taps = kaiser_lowpass(p.taps, cutoff, kaiser_beta(ATTEN_DB));
            stages.push(Stage::new(taps, p.r, rate, None));
            rate /= p.r as f64;
        }
        Ok(Decimator {
            stages,
            fs_in,
            fs_out,
            ratio: d,
            avx2: has_avx2(),
        })
    }

    /// A fresh (zeroed) state for `channels` channels processed together.
    pub fn state(&self, channels: usize) -> DecimatorState {
        DecimatorState {
            stages: self
                .stages
                .iter()
                .map(|s| StageState {
                    acc: vec![0.0; s.m * channels],
                    head: 0,
                    out: vec![0.0; channels],
                    p: 0,
                })
                .collect(),
            out: vec![0.0; channels],
        }
    }

    /// Pushes one input frame (one sample per channel; `frame.len()` must equal the state's
    /// channel count) and returns the output frame when one is ready. No allocation.
    ///
    /// # Panics
    /// If `frame.len()` differs from the state's channel count (a programming error).
    #[inline]
    pub fn push<'a>(&self, st: &'a mut DecimatorState, frame: &[f64]) -> Option<&'a [f64]> {
        assert_eq!(
            frame.len(),
            st.out.len(),
            "Decimator::push: frame length must equal the state's channel count"
        );
        let n = self.stages.len();
        if n == 0 {
            st.out.copy_from_slice(frame);
            return Some(&st.out);
        }
        if let Ok(f8) = <&[f64; 8]>::try_from(frame) {
            #[cfg(target_arch = "x86_64")]
            if self.avx2 {
                // SAFETY: the CPU supports AVX2 (detected at run time in `new`).
                return unsafe { self.push8_avx2(st, f8) };
            }
            return self.push_n(st, f8);
        }
        if !self.stages[0].push(&mut st.stages[0], frame) {
            return None;
        }
        for i in 1..n {
            let (a, b) = st.stages.split_at_mut(i);
            if !self.stages[i].push(&mut b[0], &a[i - 1].out) {
                return None;
            }
        }
        Some(&st.stages[n - 1].out)
    }

    /// Group delay (s): the output returned at input time `t` estimates the input at
    /// `t - delay_s()`.
    pub fn delay_s(&self) -> f64 {
        self.stages.iter().map(|s| s.delay_s()).sum()
    }

    /// Magnitude of the overall response to an input sine at `f` Hz (the product of the
    /// stages' responses; the output appears at `f` folded into `[0, fs_out/2]`).
    pub fn gain_hz(&self, f: f64) -> f64 {
        self.stages
            .iter()
            .map(|s| fir_gain(&s.taps, f / s.fs_in))
            .product()
    }

    /// The stages as `(decimation factor, taps)`, first to last.
    pub fn stages(&self) -> Vec<(usize, usize)> {
        self.stages.iter().map(|s| (s.r, s.taps.len())).collect()
    }

    /// Order of the boxcar first stage, if there is one.
    pub fn boxcar_order(&self) -> Option<usize> {
        self.stages.first().and_then(|s| s.boxcar)
    }

    /// Multiply-adds per input frame and channel, all stages included.
    pub fn macs_per_input(&self) -> f64 {
        let mut rate = 1.0;
        let mut c = 0.0;
        for s in &self.stages {
            c += s.m as f64 * rate;
            rate /= s.r as f64;
        }
        c
    }

    /// Input rate (Hz).
    pub fn fs_in(&self) -> f64 {
        self.fs_in
    }

    /// Output rate (Hz).
    pub fn fs_out(&self) -> f64 {
        self.fs_out
    }

    /// The integer ratio `fs_in / fs_out`.
    pub fn ratio(&self) -> usize {
        self.ratio
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The portable block path (what a CPU without AVX2 runs) and the AVX2 one give the same
    /// bits as frame-by-frame pushes (the integration tests cover the dispatching path only).
    #[test]
    fn portable_and_avx2_block_paths_agree_bit_for_bit() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for (fs_in, fs_out) in [(4e3, 10.0), (100e3, 10.0), (60.0, 10.0)] {
            let fast = Decimator::new(fs_in, fs_out).unwrap();
            let mut slow = fast.clone();
            slow.avx2 = false;
            let frames: Vec<[f64; 8]> = (0..3 * fast.ratio() + 777)
                .map(|_| std::array::from_fn(|_| next()))
                .collect();
            let mut outs: Vec<Vec<(usize, Vec<u64>)>> = vec![];
            for (dec, block) in [(&slow, 1), (&slow, 37), (&fast, 37), (&fast, 400)] {
                let mut st = dec.state(8);
                let mut got = vec![];
                for (b, chunk) in frames.chunks(block).enumerate() {
                    dec.push_block8(&mut st, chunk, |i, y| {
                        got.push((b * block + i, y.iter().map(|v| v.to_bits()).collect()));
                    });
                }
                outs.push(got);
            }
            let mut st = slow.state(8);
            let mut per_frame = vec![];
            for (i, f) in frames.iter().enumerate() {
                if let Some(y) = slow.push(&mut st, f) {
                    per_frame.push((i, y.iter().map(|v| v.to_bits()).collect()));
                }
            }
            assert!(!per_frame.is_empty());
            for o in &outs {
                assert_eq!(o, &per_frame, "{fs_in} -> {fs_out}");
            }
        }
    }

    /// Every width's const-generic paths (per frame, per block, AVX2 or portable) give the
    /// bits of decimating each channel alone through the slice path, which shares none of
    /// the generic code: channels never mix, so the widths 3 and 8 must agree with it.
    #[test]
    fn generic_widths_equal_channel_by_channel_bit_for_bit() {
        fn check<const N: usize>(fs_in: f64, fs_out: f64, next: &mut impl FnMut() -> f64) {
            let fast = Decimator::new(fs_in, fs_out).unwrap();
            let mut slow = fast.clone();
            slow.avx2 = false;
            let frames: Vec<[f64; N]> = (0..2 * fast.ratio() + 555)
                .map(|_| std::array::from_fn(|_| next()))
                .collect();
            let mut want: Vec<(usize, Vec<u64>)> = vec![];
            let mut singles: Vec<DecimatorState> = (0..N).map(|_| slow.state(1)).collect();
            for (i, f) in frames.iter().enumerate() {
                let mut row = vec![];
                for (k, st) in singles.iter_mut().enumerate() {
                    if let Some(y) = slow.push(st, &f[k..k + 1]) {
                        row.push(y[0].to_bits());
                    }
                }
                if !row.is_empty() {
                    assert_eq!(row.len(), N);
                    want.push((i, row));
                }
            }
            assert!(!want.is_empty());
            for dec in [&slow, &fast] {
                for block in [1, 29, 500] {
                    let mut st = dec.state(N);
                    let mut got = vec![];
                    for (b, chunk) in frames.chunks(block).enumerate() {
                        dec.push_block(&mut st, chunk, |i, y| {
                            got.push((b * block + i, y.iter().map(|v| v.to_bits()).collect()));
                        });
                    }
                    assert_eq!(got, want, "N = {N}, block {block}, {fs_in} -> {fs_out}");
                }
                let mut st = dec.state(N);
                let mut got = vec![];
                for (i, f) in frames.iter().enumerate() {
                    if let Some(y) = dec.push_n(&mut st, f) {
                        got.push((i, y.iter().map(|v| v.to_bits()).collect::<Vec<_>>()));
                    }
                }
                assert_eq!(got, want, "N = {N}, per frame");
            }
        }
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for (fs_in, fs_out) in [(4e3, 10.0), (100e3, 10.0), (60.0, 10.0)] {
            check::<3>(fs_in, fs_out, &mut next);
            check::<8>(fs_in, fs_out, &mut next);
        }
    }
}
