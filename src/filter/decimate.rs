//! Streaming multi-channel, multi-stage anti-alias decimator.
//!
//! Design (see [`Decimator::new`]): a cheap first stage (a cascade of `N` boxcars of length
//! `R1`, i.e. the response of a CIC filter but run as an FIR, because a recursive CIC's
//! integrators do not cancel exactly in floating point) whose nulls at multiples of
//! `fs_in/R1` only have to protect the final band `[0, fs_out/2]`, followed by
//! Kaiser-windowed-sinc FIR stages. Every stage is an input-driven polyphase decimator: each
//! input frame adds `c * x[ch]` into `ceil(L/R)` accumulator rows (one per pending output), so
//! its cost is `ceil(L/R)` multiply-adds per channel per input, the loop over channels
//! innermost (it vectorises), and its memory is fixed.

use super::fir::{fir_gain, kaiser_beta, kaiser_lowpass, kaiser_order};
use crate::error::{Error, Result};
use std::collections::HashMap;

/// Designed stopband attenuation (dB): 10 dB above the 100 dB requirement.
const ATTEN_DB: f64 = 110.0;
/// Passband edge as a fraction of the output rate.
const PASS: f64 = 0.4;
/// Largest passband droop allowed for the boxcar stage (dB). The Kaiser stages' ripple at
/// 110 dB is about 3e-5 dB each, so 0.006 dB keeps the total well inside the 0.01 dB
/// specification while letting 4 kHz -> 10 Hz start with boxcar^3 by 10 (4.5 multiply-adds
/// per input instead of 5.45 with boxcar^3 by 5).
const BOXCAR_DROOP_DB: f64 = 0.006;

#[derive(Debug, Clone)]
struct Stage {
    /// Decimation factor.
    r: usize,
    /// Accumulator rows (`ceil(taps / r)`).
    m: usize,
    /// `coef[p * m + j] = h[j r + r - 1 - p]` (zero past the end of `h`).
    coef: Vec<f64>,
    /// The impulse response.
    taps: Vec<f64>,
    /// This stage's input rate (Hz).
    fs_in: f64,
    /// Whether this is a boxcar cascade stage (and its order).
    boxcar: Option<usize>,
}

impl Stage {
    fn new(taps: Vec<f64>, r: usize, fs_in: f64, boxcar: Option<usize>) -> Stage {
        let m = taps.len().div_ceil(r);
        let mut coef = vec![0.0; r * m];
        for p in 0..r {
            for j in 0..m {
                let i = j * r + r - 1 - p;
                coef[p * m + j] = taps.get(i).copied().unwrap_or(0.0);
            }
        }
        Stage {
            r,
            m,
            coef,
            taps,
            fs_in,
            boxcar,
        }
    }

    fn delay_s(&self) -> f64 {
        (self.taps.len() as f64 - 1.0) / 2.0 / self.fs_in
    }
}

#[derive(Debug, Clone)]
struct StageState {
    /// `m` rows of `channels` accumulators, a ring: logical row `j` (the output `j` blocks
    /// ahead) is physical row `(head + j) % m`.
    acc: Vec<f64>,
    /// Physical index of logical row 0.
    head: usize,
    /// Output frame of this stage.
    out: Vec<f64>,
    /// Input phase within the current block (0..r).
    p: usize,
}

impl Stage {
    /// Adds one input frame; returns true when `st.out` holds a new output frame.
    ///
    /// Row `j` of the accumulators holds the output `j` blocks ahead, so an input is a rank-1
    /// update of all rows with this phase's coefficients; at the end of a block row 0 is
    /// emitted and zeroed and becomes the last row (once per `r` inputs; no copying).
    #[inline]
    fn push(&self, st: &mut StageState, x: &[f64]) -> bool {
        let c = st.out.len();
        let m = self.m;
        let coef = &self.coef[st.p * m..st.p * m + m];
        // Logical rows 0..m-head live at physical head..m, the rest at 0..head.
        let (lo, hi) = st.acc.split_at_mut(st.head * c);
        let (ca, cb) = coef.split_at(m - st.head);
        for (acc, &h) in hi
            .chunks_exact_mut(c)
            .zip(ca)
            .chain(lo.chunks_exact_mut(c).zip(cb))
        {
            for (a, &v) in acc.iter_mut().zip(x) {
                *a += h * v;
            }
        }
        self.end_input(st)
    }

    /// [`Stage::push`] for a channel count known at compile time: the rows are fixed-size
    /// arrays, so the channel loop is unrolled and vectorised without bounds checks (the
    /// simulation's 8-channel frames take this path).
    #[inline(always)]
    fn push_n<const N: usize>(&self, st: &mut StageState, x: &[f64; N]) -> bool {
        let m = self.m;
        let coef = &self.coef[st.p * m..st.p * m + m];
        let (rows, _) = st.acc.as_chunks_mut::<N>();
        let (lo, hi) = rows.split_at_mut(st.head);
        let (ca, cb) = coef.split_at(m - st.head);
        for (row, &h) in hi.iter_mut().zip(ca).chain(lo.iter_mut().zip(cb)) {
            for k in 0..N {
                row[k] += h * x[k];
            }
        }
        self.end_input(st)
    }

    /// [`Stage::push_n`] for 8 channels with explicit AVX2 vectors (the compiler's own
    /// vectorisation of it shuffles); same operations in the same order, same bits.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn push8_avx2(&self, st: &mut StageState, x: &[f64; 8]) -> bool {
        use std::arch::x86_64::*;
        let m = self.m;
        let coef = &self.coef[st.p * m..st.p * m + m];
        let (rows, _) = st.acc.as_chunks_mut::<8>();
        let (lo, hi) = rows.split_at_mut(st.head);
        let (ca, cb) = coef.split_at(m - st.head);
        // SAFETY: every pointer below addresses 8 elements of an `[f64; 8]`.
        unsafe {
            let x0 = _mm256_loadu_pd(x.as_ptr());
            let x1 = _mm256_loadu_pd(x.as_ptr().add(4));
            for (row, &h) in hi.iter_mut().zip(ca).chain(lo.iter_mut().zip(cb)) {
                let h = _mm256_set1_pd(h);
                let r = row.as_mut_ptr();
                let a0 = _mm256_add_pd(_mm256_loadu_pd(r), _mm256_mul_pd(h, x0));
                let a1 = _mm256_add_pd(_mm256_loadu_pd(r.add(4)), _mm256_mul_pd(h, x1));
                _mm256_storeu_pd(r, a0);
                _mm256_storeu_pd(r.add(4), a1);
            }
        }
        self.end_input(st)
    }

    /// Advances the phase; at the end of a block emits logical row 0, zeroes it and makes
    /// it the last row.
    #[inline(always)]
    fn end_input(&self, st: &mut StageState) -> bool {
        st.p += 1;
        if st.p < self.r {
            return false;
        }
        let c = st.out.len();
        st.p = 0;
        let row = &mut st.acc[st.head * c..st.head * c + c];
        st.out.copy_from_slice(row);
        row.fill(0.0);
        st.head += 1;
        if st.head == self.m {
            st.head = 0;
        }
        true
    }
}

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

/// A planned FIR stage: (decimation, taps, stop edge in Hz).
#[derive(Debug, Clone, Copy)]
struct FirPlan {
    r: usize,
    taps: usize,
    stop: f64,
}

/// Divisors of `n`, ascending.
fn divisors(n: usize) -> Vec<usize> {
    let mut lo = Vec::new();
    let mut hi = Vec::new();
    let mut i = 1;
    while i * i <= n {
        if n.is_multiple_of(i) {
            lo.push(i);
            if i * i != n {
                hi.push(n / i);
            }
        }
        i += 1;
    }
    lo.extend(hi.into_iter().rev());
    lo
}

/// Best chain of Kaiser stages from `q * fs_out` down to `fs_out`: (cost in multiply-adds per
/// input sample of the chain, stages).
fn plan_fir(
    q: usize,
    fs_out: f64,
    memo: &mut HashMap<usize, (f64, Vec<FirPlan>)>,
) -> (f64, Vec<FirPlan>) {
    if q == 1 {
        return (0.0, vec![]);
    }
    if let Some(v) = memo.get(&q) {
        return v.clone();
    }
    let f_in = q as f64 * fs_out;
    let pass = PASS * fs_out;
    let mut best: Option<(f64, Vec<FirPlan>)> = None;
    for r in divisors(q).into_iter().filter(|&r| r > 1) {
        let rest = q / r;
        let f_out = rest as f64 * fs_out;
        // Protect only what would alias into the final band; the final stage protects
        // everything above fs_out/2.
        let stop = if rest == 1 {
            0.5 * fs_out
        } else {
            f_out - 0.5 * fs_out
        };
        let taps = kaiser_order(ATTEN_DB, (stop - pass) / f_in);
        let m = taps.div_ceil(r);
        let (rc, mut rs) = plan_fir(rest, fs_out, memo);
        let cost = m as f64 + rc / r as f64;
        if best.as_ref().is_none_or(|b| cost < b.0) {
            let mut v = vec![FirPlan { r, taps, stop }];
            v.append(&mut rs);
            best = Some((cost, v));
        }
    }
    let b = best.unwrap_or((0.0, vec![]));
    memo.insert(q, b.clone());
    b
}

/// Gain of a cascade of `n` boxcars of length `r` at `f` (fraction of the input rate).
fn boxcar_gain(r: usize, n: usize, f: f64) -> f64 {
    let x = std::f64::consts::PI * f;
    let s = x.sin();
    if s.abs() < 1e-300 {
        return 1.0;
    }
    ((r as f64 * x).sin() / (r as f64 * s)).abs().powi(n as i32)
}

/// Whether a boxcar^n stage decimating by `r` from `fs_in` meets its job: droop at the
/// passband edge and rejection of the bands `k fs_in/r +- fs_out/2`.
fn boxcar_ok(r: usize, n: usize, fs_in: f64, fs_out: f64) -> bool {
    let lim = 10f64.powf(-ATTEN_DB / 20.0);
    let droop = -20.0 * boxcar_gain(r, n, PASS * fs_out / fs_in).log10();
    if droop > BOXCAR_DROOP_DB {
        return false;
    }
    let fs1 = fs_in / r as f64;
    for k in 1..=r / 2 {
        for f in [k as f64 * fs1 - 0.5 * fs_out, k as f64 * fs1 + 0.5 * fs_out] {
            if f <= fs_in / 2.0 && boxcar_gain(r, n, f / fs_in) > lim {
                return false;
            }
        }
    }
    true
}

/// Taps of `n` boxcars of length `r` convolved, normalised to unit DC gain.
fn boxcar_taps(r: usize, n: usize) -> Vec<f64> {
    let mut h = vec![1.0];
    for _ in 0..n {
        let mut g = vec![0.0; h.len() + r - 1];
        for (i, &v) in h.iter().enumerate() {
            for x in &mut g[i..i + r] {
                *x += v;
            }
        }
        h = g;
    }
    let s: f64 = h.iter().sum();
    h.iter().map(|v| v / s).collect()
}

/// Calls `self.$f::<M>(args)` for the first stage's row count `M` in 1..=4 (the block paths
/// hold that many rows in registers); false for any other count.
macro_rules! by_rows {
    ($self:ident, $f:ident, $($a:expr),*) => {
        match $self.stages[0].m {
            1 => { $self.$f::<1>($($a),*); true }
            2 => { $self.$f::<2>($($a),*); true }
            3 => { $self.$f::<3>($($a),*); true }
            4 => { $self.$f::<4>($($a),*); true }
            _ => false,
        }
    };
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
            return self.push8(st, f8);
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

    /// [`Decimator::push`] for 8-channel frames (the simulation's): every stage's rows are
    /// `[f64; 8]` arrays, so the channel loops unroll and vectorise.
    #[inline(always)]
    fn push8<'a>(&self, st: &'a mut DecimatorState, frame: &[f64; 8]) -> Option<&'a [f64]> {
        let n = self.stages.len();
        if !self.stages[0].push_n::<8>(&mut st.stages[0], frame) {
            return None;
        }
        for i in 1..n {
            let (a, b) = st.stages.split_at_mut(i);
            let x: &[f64; 8] = a[i - 1].out.as_slice().try_into().ok()?;
            if !self.stages[i].push_n::<8>(&mut b[0], x) {
                return None;
            }
        }
        Some(&st.stages[n - 1].out)
    }

    /// Pushes a block of 8-channel frames, calling `emit(i, y)` for every output frame `y`,
    /// where `i` is the index in `frames` of the input that completed it. The same
    /// results, bit for bit, as [`Decimator::push`] frame by frame, but faster: the frames
    /// were written well before they are read (no store-to-load forwarding stall between
    /// the producer's scalar stores and the vector loads here) and the per-frame dispatch
    /// is hoisted out of the loop.
    ///
    /// # Panics
    /// If the state's channel count is not 8 (a programming error).
    pub fn push_block8(
        &self,
        st: &mut DecimatorState,
        frames: &[[f64; 8]],
        mut emit: impl FnMut(usize, &[f64]),
    ) {
        assert_eq!(
            st.out.len(),
            8,
            "Decimator::push_block8: the state must have 8 channels"
        );
        if self.stages.is_empty() {
            for (i, f) in frames.iter().enumerate() {
                emit(i, f);
            }
            return;
        }
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: the CPU supports AVX2 (detected at run time in `new`).
            return unsafe { self.block8_avx2(st, frames, &mut emit) };
        }
        self.block8(st, frames, &mut emit)
    }

    #[inline(always)]
    fn block8(
        &self,
        st: &mut DecimatorState,
        frames: &[[f64; 8]],
        emit: &mut impl FnMut(usize, &[f64]),
    ) {
        if !by_rows!(self, block8_m, st, frames, emit) {
            for (i, f) in frames.iter().enumerate() {
                if let Some(y) = self.push8(st, f) {
                    emit(i, y);
                }
            }
        }
    }

    /// The block loop with the first stage's `M` accumulator rows held in registers for the
    /// whole block (loaded and stored once): the same operations in the same order as
    /// [`Stage::push_n`], so the same bits.
    #[inline(always)]
    fn block8_m<const M: usize>(
        &self,
        st: &mut DecimatorState,
        frames: &[[f64; 8]],
        emit: &mut impl FnMut(usize, &[f64]),
    ) {
        let s0 = &self.stages[0];
        let Some((first, rest)) = st.stages.split_first_mut() else {
            return;
        };
        let (coefs, _) = s0.coef.as_chunks::<M>();
        let mut rows = [[0.0f64; 8]; M];
        let (acc, _) = first.acc.as_chunks::<8>();
        for (j, row) in rows.iter_mut().enumerate() {
            *row = acc[(first.head + j) % M];
        }
        let mut p = first.p;
        let mut i0 = 0;
        while i0 < frames.len() {
            // One run up to the end of the output period: no call inside, so the rows can
            // stay in registers (a call clobbers every vector register).
            let run = (s0.r - p).min(frames.len() - i0);
            for (x, c) in frames[i0..i0 + run].iter().zip(&coefs[p..p + run]) {
                for j in 0..M {
                    for k in 0..8 {
                        rows[j][k] += c[j] * x[k];
                    }
                }
            }
            p += run;
            i0 += run;
            if p == s0.r {
                p = 0;
                first.out.copy_from_slice(&rows[0]);
                for j in 0..M - 1 {
                    rows[j] = rows[j + 1];
                }
                rows[M - 1] = [0.0; 8];
                if rest.is_empty() {
                    emit(i0 - 1, &first.out);
                } else {
                    let Ok(o) = <&[f64; 8]>::try_from(first.out.as_slice()) else {
                        return;
                    };
                    if let Some(y) = self.push_rest8(rest, o) {
                        emit(i0 - 1, y);
                    }
                }
            }
        }
        let (acc, _) = first.acc.as_chunks_mut::<8>();
        for (a, row) in acc.iter_mut().zip(&rows) {
            *a = *row;
        }
        first.head = 0;
        first.p = p;
    }

    /// [`Decimator::push_rest8`] with [`Stage::push8_avx2`].
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn push_rest8_avx2<'a>(&self, states: &'a mut [StageState], x: &[f64; 8]) -> Option<&'a [f64]> {
        let n = states.len();
        if n == 0 || !self.stages[1].push8_avx2(&mut states[0], x) {
            return None;
        }
        for i in 1..n {
            let (a, b) = states.split_at_mut(i);
            let x: &[f64; 8] = a[i - 1].out.as_slice().try_into().ok()?;
            if !self.stages[i + 1].push8_avx2(&mut b[0], x) {
                return None;
            }
        }
        Some(&states[n - 1].out)
    }

    /// Stages `1..` of [`Decimator::push8`] for the first stage's output `x`; `states` are
    /// those stages' states.
    #[inline(always)]
    fn push_rest8<'a>(&self, states: &'a mut [StageState], x: &[f64; 8]) -> Option<&'a [f64]> {
        let n = states.len();
        if n == 0 || !self.stages[1].push_n::<8>(&mut states[0], x) {
            return None;
        }
        for i in 1..n {
            let (a, b) = states.split_at_mut(i);
            let x: &[f64; 8] = a[i - 1].out.as_slice().try_into().ok()?;
            if !self.stages[i + 1].push_n::<8>(&mut b[0], x) {
                return None;
            }
        }
        Some(&states[n - 1].out)
    }

    /// [`Decimator::block8`] compiled for AVX2, the first stage's rows in `ymm` registers.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn block8_avx2(
        &self,
        st: &mut DecimatorState,
        frames: &[[f64; 8]],
        emit: &mut impl FnMut(usize, &[f64]),
    ) {
        if !by_rows!(self, block8_m_avx2, st, frames, emit) {
            self.block8(st, frames, emit)
        }
    }

    /// [`Decimator::block8_m`] with explicit AVX2 vectors (two per row): the compiler
    /// otherwise keeps the rows on the stack. Same operations (multiply, then add; no FMA)
    /// in the same order, so the same bits.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn block8_m_avx2<const M: usize>(
        &self,
        st: &mut DecimatorState,
        frames: &[[f64; 8]],
        emit: &mut impl FnMut(usize, &[f64]),
    ) {
        use std::arch::x86_64::*;
        let s0 = &self.stages[0];
        let Some((first, rest)) = st.stages.split_first_mut() else {
            return;
        };
        let (coefs, _) = s0.coef.as_chunks::<M>();
        let (acc, _) = first.acc.as_chunks::<8>();
        if coefs.len() < s0.r || acc.len() < M || first.out.len() != 8 {
            return self.block8_m::<M>(st, frames, emit);
        }
        let load = |a: &[f64; 8]| {
            // SAFETY: `a` has 8 elements; unaligned loads.
            unsafe {
                [
                    _mm256_loadu_pd(a.as_ptr()),
                    _mm256_loadu_pd(a.as_ptr().add(4)),
                ]
            }
        };
        let mut rows = [[_mm256_setzero_pd(); 2]; M];
        for (j, row) in rows.iter_mut().enumerate() {
            *row = load(&acc[(first.head + j) % M]);
        }
        let mut p = first.p;
        let mut i0 = 0;
        while i0 < frames.len() {
            // One run up to the end of the output period: no call inside, so the rows stay
            // in registers (a call would clobber every ymm register).
            let run = (s0.r - p).min(frames.len() - i0);
            for (x, c) in frames[i0..i0 + run].iter().zip(&coefs[p..p + run]) {
                let [x0, x1] = load(x);
                for j in 0..M {
                    let h = _mm256_set1_pd(c[j]);
                    rows[j][0] = _mm256_add_pd(rows[j][0], _mm256_mul_pd(h, x0));
                    rows[j][1] = _mm256_add_pd(rows[j][1], _mm256_mul_pd(h, x1));
                }
            }
            p += run;
            i0 += run;
            let i = i0 - 1;
            if p == s0.r {
                p = 0;
                let out = rows[0];
                for j in 0..M - 1 {
                    rows[j] = rows[j + 1];
                }
                rows[M - 1] = [_mm256_setzero_pd(); 2];
                // SAFETY: `first.out` has 8 elements (checked above).
                unsafe {
                    _mm256_storeu_pd(first.out.as_mut_ptr(), out[0]);
                    _mm256_storeu_pd(first.out.as_mut_ptr().add(4), out[1]);
                }
                if rest.is_empty() {
                    emit(i, &first.out);
                } else {
                    let o: &[f64; 8] = match first.out.as_slice().try_into() {
                        Ok(o) => o,
                        Err(_) => return,
                    };
                    if let Some(y) = self.push_rest8_avx2(rest, o) {
                        emit(i, y);
                    }
                }
            }
        }
        let (acc, _) = first.acc.as_chunks_mut::<8>();
        for (a, row) in acc.iter_mut().zip(&rows) {
            // SAFETY: `a` has 8 elements.
            unsafe {
                _mm256_storeu_pd(a.as_mut_ptr(), row[0]);
                _mm256_storeu_pd(a.as_mut_ptr().add(4), row[1]);
            }
        }
        first.head = 0;
        first.p = p;
    }

    /// [`Decimator::push8`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn push8_avx2<'a>(&self, st: &'a mut DecimatorState, frame: &[f64; 8]) -> Option<&'a [f64]> {
        self.push8(st, frame)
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
}
