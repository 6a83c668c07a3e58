//! The 8-channel paths with explicit AVX2 vectors (x86_64, detected at run time by
//! [`Decimator::new`]). The compiler's own vectorisation of the generic paths shuffles or
//! keeps the rows on the stack; these do the same operations in the same order (multiply,
//! then add; no FMA), so the same bits.

use super::block::by_rows;
use super::stage::StageState;
use super::{Decimator, DecimatorState};

impl Decimator {
    /// `Decimator::push_rest` with `Stage::push8_avx2`.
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

    /// `Decimator::block_n` compiled for AVX2, the first stage's rows in `ymm` registers.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    pub(super) fn block8_avx2(
        &self,
        st: &mut DecimatorState,
        frames: &[[f64; 8]],
        emit: &mut impl FnMut(usize, &[f64]),
    ) {
        if !by_rows!(self, block8_m_avx2, [], st, frames, emit) {
            self.block_n(st, frames, emit)
        }
    }

    /// `Decimator::block_m` with explicit AVX2 vectors (two per row): the compiler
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
            return self.block_m::<M, 8>(st, frames, emit);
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

    /// `Decimator::push_n` for 8 channels compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    pub(super) fn push8_avx2<'a>(
        &self,
        st: &'a mut DecimatorState,
        frame: &[f64; 8],
    ) -> Option<&'a [f64]> {
        self.push_n(st, frame)
    }
}
