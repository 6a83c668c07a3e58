//! The frame paths for a channel count known at compile time (const generic `N`): per frame
//! and per block (the first stage's rows held in registers). With `N = 8` on a CPU with AVX2
//! the block path hands over to [`super::avx2`]; every path does the same operations in the
//! same order, so all give the same bits.

use super::stage::StageState;
use super::{Decimator, DecimatorState};

/// Calls `self.$f::<M, N>(args)` (`N` optional) for the first stage's row count `M` in 1..=4 (the block paths
/// hold that many rows in registers); false for any other count.
macro_rules! by_rows {
    ($self:ident, $f:ident, [$($n:ident)?], $($a:expr),*) => {
        match $self.stages[0].m {
            1 => { $self.$f::<1, $($n)?>($($a),*); true }
            2 => { $self.$f::<2, $($n)?>($($a),*); true }
            3 => { $self.$f::<3, $($n)?>($($a),*); true }
            4 => { $self.$f::<4, $($n)?>($($a),*); true }
            _ => false,
        }
    };
}
pub(super) use by_rows;

impl Decimator {
    /// [`Decimator::push`] for `N`-channel frames: every stage's rows are `[f64; N]`
    /// arrays, so the channel loops unroll and vectorise.
    #[inline(always)]
    pub(super) fn push_n<'a, const N: usize>(
        &self,
        st: &'a mut DecimatorState,
        frame: &[f64; N],
    ) -> Option<&'a [f64]> {
        let n = self.stages.len();
        if !self.stages[0].push_n::<N>(&mut st.stages[0], frame) {
            return None;
        }
        for i in 1..n {
            let (a, b) = st.stages.split_at_mut(i);
            let x: &[f64; N] = a[i - 1].out.as_slice().try_into().ok()?;
            if !self.stages[i].push_n::<N>(&mut b[0], x) {
                return None;
            }
        }
        Some(&st.stages[n - 1].out)
    }

    /// Pushes a block of `N`-channel frames, calling `emit(i, y)` for every output frame `y`,
    /// where `i` is the index in `frames` of the input that completed it. The same
    /// results, bit for bit, as [`Decimator::push`] frame by frame, but faster: the frames
    /// were written well before they are read (no store-to-load forwarding stall between
    /// the producer's scalar stores and the vector loads here) and the per-frame dispatch
    /// is hoisted out of the loop.
    ///
    /// # Panics
    /// If the state's channel count is not `N` (a programming error).
    pub fn push_block<const N: usize>(
        &self,
        st: &mut DecimatorState,
        frames: &[[f64; N]],
        mut emit: impl FnMut(usize, &[f64]),
    ) {
        assert_eq!(
            st.out.len(),
            N,
            "Decimator::push_block: the state's channel count must equal the frame width"
        );
        if self.stages.is_empty() {
            for (i, f) in frames.iter().enumerate() {
                emit(i, f);
            }
            return;
        }
        #[cfg(target_arch = "x86_64")]
        if N == 8 && self.avx2 {
            // The same frames seen as 8 wide (N == 8: a no-op view).
            let (f8, _) = frames.as_flattened().as_chunks::<8>();
            // SAFETY: the CPU supports AVX2 (detected at run time in `new`).
            return unsafe { self.block8_avx2(st, f8, &mut emit) };
        }
        self.block_n(st, frames, &mut emit)
    }

    /// [`Decimator::push_block`] for 8 channels (the simulation's frames).
    ///
    /// # Panics
    /// If the state's channel count is not 8 (a programming error).
    pub fn push_block8(
        &self,
        st: &mut DecimatorState,
        frames: &[[f64; 8]],
        emit: impl FnMut(usize, &[f64]),
    ) {
        self.push_block::<8>(st, frames, emit)
    }

    /// The portable block path (also the AVX2 one's fallback).
    #[inline(always)]
    pub(super) fn block_n<const N: usize>(
        &self,
        st: &mut DecimatorState,
        frames: &[[f64; N]],
        emit: &mut impl FnMut(usize, &[f64]),
    ) {
        if !by_rows!(self, block_m, [N], st, frames, emit) {
            for (i, f) in frames.iter().enumerate() {
                if let Some(y) = self.push_n(st, f) {
                    emit(i, y);
                }
            }
        }
    }

    /// The block loop with the first stage's `M` accumulator rows held in registers for the
    /// whole block (loaded and stored once): the same operations in the same order as
    /// [`Stage::push_n`], so the same bits.
    #[inline(always)]
    pub(super) fn block_m<const M: usize, const N: usize>(
        &self,
        st: &mut DecimatorState,
        frames: &[[f64; N]],
        emit: &mut impl FnMut(usize, &[f64]),
    ) {
        let s0 = &self.stages[0];
        let Some((first, rest)) = st.stages.split_first_mut() else {
            return;
        };
        let (coefs, _) = s0.coef.as_chunks::<M>();
        let mut rows = [[0.0f64; N]; M];
        let (acc, _) = first.acc.as_chunks::<N>();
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
                    for k in 0..N {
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
                rows[M - 1] = [0.0; N];
                if rest.is_empty() {
                    emit(i0 - 1, &first.out);
                } else {
                    let Ok(o) = <&[f64; N]>::try_from(first.out.as_slice()) else {
                        return;
                    };
                    if let Some(y) = self.push_rest(rest, o) {
                        emit(i0 - 1, y);
                    }
                }
            }
        }
        let (acc, _) = first.acc.as_chunks_mut::<N>();
        for (a, row) in acc.iter_mut().zip(&rows) {
            *a = *row;
        }
        first.head = 0;
        first.p = p;
    }

    /// Stages `1..` of [`Decimator::push_n`] for the first stage's output `x`; `states` are
    /// those stages' states.
    #[inline(always)]
    fn push_rest<'a, const N: usize>(
        &self,
        states: &'a mut [StageState],
        x: &[f64; N],
    ) -> Option<&'a [f64]> {
        let n = states.len();
        if n == 0 || !self.stages[1].push_n::<N>(&mut states[0], x) {
            return None;
        }
        for i in 1..n {
            let (a, b) = states.split_at_mut(i);
            let x: &[f64; N] = a[i - 1].out.as_slice().try_into().ok()?;
            if !self.stages[i + 1].push_n::<N>(&mut b[0], x) {
                return None;
            }
        }
        Some(&states[n - 1].out)
    }
}
