//! One polyphase stage of the decimator: its coefficients and per-run accumulators.
//!
//! An input-driven polyphase decimator: each input frame adds `c * x[ch]` into `ceil(L/R)`
//! accumulator rows (one per pending output), so its cost is `ceil(L/R)` multiply-adds per
//! channel per input, the loop over channels innermost (it vectorises), and its memory is
//! fixed.

#[derive(Debug, Clone)]
pub(super) struct Stage {
    /// Decimation factor.
    pub(super) r: usize,
    /// Accumulator rows (`ceil(taps / r)`).
    pub(super) m: usize,
    /// `coef[p * m + j] = h[j r + r - 1 - p]` (zero past the end of `h`).
    pub(super) coef: Vec<f64>,
    /// The impulse response.
    pub(super) taps: Vec<f64>,
    /// This stage's input rate (Hz).
    pub(super) fs_in: f64,
    /// Whether this is a boxcar cascade stage (and its order).
    pub(super) boxcar: Option<usize>,
}

impl Stage {
    pub(super) fn new(taps: Vec<f64>, r: usize, fs_in: f64, boxcar: Option<usize>) -> Stage {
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

    pub(super) fn delay_s(&self) -> f64 {
        (self.taps.len() as f64 - 1.0) / 2.0 / self.fs_in
    }
}

#[derive(Debug, Clone)]
pub(super) struct StageState {
    /// `m` rows of `channels` accumulators, a ring: logical row `j` (the output `j` blocks
    /// ahead) is physical row `(head + j) % m`.
    pub(super) acc: Vec<f64>,
    /// Physical index of logical row 0.
    pub(super) head: usize,
    /// Output frame of this stage.
    pub(super) out: Vec<f64>,
    /// Input phase within the current block (0..r).
    pub(super) p: usize,
}

impl Stage {
    /// Adds one input frame; returns true when `st.out` holds a new output frame.
    ///
    /// Row `j` of the accumulators holds the output `j` blocks ahead, so an input is a rank-1
    /// update of all rows with this phase's coefficients; at the end of a block row 0 is
    /// emitted and zeroed and becomes the last row (once per `r` inputs; no copying).
    #[inline]
    pub(super) fn push(&self, st: &mut StageState, x: &[f64]) -> bool {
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
    pub(super) fn push_n<const N: usize>(&self, st: &mut StageState, x: &[f64; N]) -> bool {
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
    pub(super) fn push8_avx2(&self, st: &mut StageState, x: &[f64; 8]) -> bool {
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
    pub(super) fn end_input(&self, st: &mut StageState) -> bool {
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
