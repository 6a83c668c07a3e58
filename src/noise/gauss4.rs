//! Standard normals four at a time: four xoshiro256++ lanes and a 256-layer Ziggurat, with an
//! AVX2 fast path (issue 11: the two-arm model's ~40 instructions per `StandardNormal` draw).
//!
//! Each lane is exactly `rand_distr::StandardNormal` over its own `Xoshiro256PlusPlus`: the
//! same tables (copied from rand_distr 0.6 into `gauss4/tables.rs`), the same uniform (the top 52 bits of
//! the draw as a float in [2, 4), minus 3: `u` in [-1, 1)), the same layer index (the low 8
//! bits), the same fast test (`|u * X[i]| < X[i+1]`, rand_distr's exact form of
//! `|u| < X[i+1]/X[i]`, so no ratio table is needed), and the same wedge (`exp`) and tail
//! (`ln`) steps, which consume the lane's own next outputs. The tests check a lane's output
//! against `rand_distr` bit for bit. The four lanes' fast tests run together in AVX2 when the
//! CPU has it; a lane that fails finishes in scalar code on its own state, so which path ran
//! never changes a bit (both use the same IEEE operations, no FMA: tested).
//!
//! Output order: the stream is lane 0, 1, 2, 3 of draw 0, then of draw 1, and so on; a call to
//! [`Gauss4::fill`] hands out the next `out.len()` values of that stream, so how the stream is
//! cut into calls does not change it (a length that is not a multiple of 4 keeps the rest of
//! its last group for the next call).

use rand::Rng;
use rand_xoshiro::Xoshiro256PlusPlus;

mod tables;
#[cfg(test)]
mod tests;

use tables::{ZIG_NORM_F as F, ZIG_NORM_R as R, ZIG_NORM_X as X};

/// Four independent xoshiro256++ lanes and a Ziggurat normal sampler, four lanes wide.
///
/// ```
/// use armlock::noise::{stream_rng, Gauss4};
/// let mut g = Gauss4::new(&mut stream_rng(7, 0));
/// let mut block = [0.0; 256];
/// g.fill(&mut block);
/// assert!(block.iter().all(|x| x.is_finite()) && block[0] != block[1]);
/// ```
#[derive(Debug, Clone)]
pub struct Gauss4 {
    /// `s[word][lane]`: word `w` of every lane side by side, as the AVX2 path loads it.
    s: [[u64; 4]; 4],
    /// Whether `fill` takes the AVX2 path (detected once in `new`).
    avx2: bool,
    /// The last group made for a call whose length was not a multiple of 4 ...
    pending: [f64; 4],
    /// ... and how much of it has been handed out (4: nothing pending).
    pos: usize,
}

/// SplitMix64's increment (the golden ratio), as `rand_xoshiro` seeds.
const PHI: u64 = 0x9e37_79b9_7f4a_7c15;

impl Gauss4 {
    /// Lane `j` is xoshiro256++ seeded from the `j`-th `next_u64()` of `rng` exactly as
    /// `Xoshiro256PlusPlus::seed_from_u64` seeds (its four state words are the first four
    /// SplitMix64 outputs of that value). `rng` advances by four outputs.
    pub fn new(rng: &mut Xoshiro256PlusPlus) -> Self {
        let mut s = [[0u64; 4]; 4];
        for j in 0..4 {
            let mut x = rng.next_u64();
            for word in &mut s {
                x = x.wrapping_add(PHI);
                let mut z = x;
                z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
                z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
                word[j] = z ^ (z >> 31);
            }
            // rand_xoshiro swaps in a fixed seed for an all-zero state; four consecutive
            // SplitMix64 outputs are never all zero (its output map is a bijection of
            // distinct counters), so that case cannot arise here.
        }
        Gauss4 {
            s,
            avx2: detect_avx2(),
            pending: [0.0; 4],
            pos: 4,
        }
    }

    /// The same generator restricted to the portable scalar path (for comparison: it gives
    /// the same bits as the AVX2 path, only slower).
    pub fn scalar(mut self) -> Self {
        self.avx2 = false;
        self
    }

    /// Whether `fill` takes the AVX2 path (the CPU has AVX2 and [`Gauss4::scalar`] was not
    /// called); either way the numbers are the same.
    pub fn uses_avx2(&self) -> bool {
        self.avx2
    }

    /// Fills `out` with the next `out.len()` standard normals of the stream (any length; for
    /// lengths that are multiples of 4 from a fresh generator, `out[4i + j]` is lane `j`'s
    /// `i`-th normal).
    pub fn fill(&mut self, out: &mut [f64]) {
        let n = out.len().min(4 - self.pos);
        let (head, rest) = out.split_at_mut(n);
        head.copy_from_slice(&self.pending[self.pos..self.pos + n]);
        self.pos += n;
        let (body, tail) = rest.split_at_mut(rest.len() / 4 * 4);
        self.groups(body);
        if !tail.is_empty() {
            let mut g = [0.0; 4];
            self.groups(&mut g);
            tail.copy_from_slice(&g[..tail.len()]);
            self.pending = g;
            self.pos = tail.len();
        }
    }

    /// Whole groups of four (`out.len()` a multiple of 4).
    fn groups(&mut self, out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is true only when `new` detected AVX2 on this CPU.
            unsafe { avx2::fill(&mut self.s, out) };
            return;
        }
        for group in out.chunks_exact_mut(4) {
            for (j, o) in group.iter_mut().enumerate() {
                let bits = next(&mut self.s, j);
                *o = draw(&mut self.s, j, bits);
            }
        }
    }
}

fn detect_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Lane `j`'s next xoshiro256++ output (rand_xoshiro's `next_u64`, on `s[..][j]`).
#[inline(always)]
fn next(s: &mut [[u64; 4]; 4], j: usize) -> u64 {
    let out = s[0][j]
        .wrapping_add(s[3][j])
        .rotate_left(23)
        .wrapping_add(s[0][j]);
    let t = s[1][j] << 17;
    s[2][j] ^= s[0][j];
    s[3][j] ^= s[1][j];
    s[1][j] ^= s[2][j];
    s[0][j] ^= s[3][j];
    s[2][j] ^= t;
    s[3][j] = s[3][j].rotate_left(45);
    out
}

/// The top 52 bits of `bits` as a float in [2, 4) (exponent 1), minus 3: in [-1, 1).
#[inline(always)]
fn signed_uniform(bits: u64) -> f64 {
    f64::from_bits((bits >> 12) | (1024 << 52)) - 3.0
}

/// One normal of lane `j` whose first output `bits` is already drawn: rand_distr's Ziggurat
/// loop (`utils::ziggurat` with `StandardNormal`'s pdf and tail), step for step.
fn draw(s: &mut [[u64; 4]; 4], j: usize, mut bits: u64) -> f64 {
    loop {
        let i = (bits & 0xff) as usize;
        let u = signed_uniform(bits);
        let x = u * X[i];
        if x.abs() < X[i + 1] {
            return x;
        }
        if i == 0 {
            return tail(s, j, u);
        }
        // rand's `random::<f64>()`: the top 53 bits times 2^-53, in [0, 1).
        let v = (next(s, j) >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        if F[i + 1] + (F[i] - F[i + 1]) * v < (-x * x / 2.0).exp() {
            return x;
        }
        bits = next(s, j);
    }
}

/// rand_distr's `zero_case`: a normal beyond `R` (Marsaglia's tail method), sign of `u`.
#[cold]
fn tail(s: &mut [[u64; 4]; 4], j: usize, u: f64) -> f64 {
    // rand's `Open01`: the top 52 bits as a float in [1, 2), minus (1 - eps/2): in (0, 1).
    let open01 = |b: u64| f64::from_bits((b >> 12) | (1023 << 52)) - (1.0 - f64::EPSILON / 2.0);
    let (mut x, mut y) = (1.0f64, 0.0f64);
    while -2.0 * y < x * x {
        let x_ = open01(next(s, j));
        let y_ = open01(next(s, j));
        x = x_.ln() / R;
        y = y_.ln();
    }
    if u < 0.0 {
        x - R
    } else {
        R - x
    }
}

/// How the AVX2 path reads `X[i]` and `X[i + 1]`: two `vgatherqpd` (`true`), or one 16-byte
/// load of each lane's adjacent pair (`false`). Measured 2026-12-20 (docs/performance.md,
/// "Gaussian draws"): the gathers take fewer instructions but ~45 % more CPU time on this
/// machine's AMD EPYC, so the loads are kept; the gathers stay one switch away for other
/// CPUs.
#[cfg(target_arch = "x86_64")]
const GATHER: bool = false;

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{draw, GATHER, X};
    use core::arch::x86_64::*;

    /// `x` rotated left by `L` bits in each 64-bit lane (`L + RR = 64`).
    #[inline]
    #[target_feature(enable = "avx2")]
    fn rotl<const L: i32, const RR: i32>(x: __m256i) -> __m256i {
        _mm256_or_si256(_mm256_slli_epi64::<L>(x), _mm256_srli_epi64::<RR>(x))
    }

    #[inline]
    #[target_feature(enable = "avx2")]
    fn load(w: &[u64; 4]) -> __m256i {
        // SAFETY: `w` is 32 readable bytes; `loadu` has no alignment requirement.
        unsafe { _mm256_loadu_si256(w.as_ptr().cast()) }
    }

    #[inline]
    #[target_feature(enable = "avx2")]
    fn store(w: &mut [u64; 4], v: __m256i) {
        // SAFETY: `w` is 32 writable bytes; `storeu` has no alignment requirement.
        unsafe { _mm256_storeu_si256(w.as_mut_ptr().cast(), v) }
    }

    /// `X[i]` and `X[i + 1]` for the layer indices `i` of the four outputs `r` (their low
    /// bytes).
    #[inline]
    #[target_feature(enable = "avx2")]
    fn table(r: __m256i) -> (__m256d, __m256d) {
        if GATHER {
            let idx = _mm256_and_si256(r, _mm256_set1_epi64x(0xff));
            // SAFETY: every index is at most 255 (masked just above) and `X` has 257
            // entries, so both `X[i]` and `X[i + 1]` are in bounds.
            unsafe {
                (
                    _mm256_i64gather_pd::<8>(X.as_ptr(), idx),
                    _mm256_i64gather_pd::<8>(X.as_ptr().add(1), idx),
                )
            }
        } else {
            // Each lane's pair (X[i], X[i + 1]) in one 16-byte load; two inserts and two
            // unpacks make the vector of X[i] and that of X[i + 1].
            let mut w = [0u64; 4];
            store(&mut w, r);
            // The low byte of each output is its layer index (`as u8`: at most 255).
            let [a, b, c, d] = w.map(|k| X[k as u8 as usize..].as_ptr());
            // SAFETY: each pointer is `&X[i]` with `i <= 255`, and `X` has 257 entries, so
            // the two f64 read from it (`X[i]`, `X[i + 1]`) are in bounds; `loadu` needs no
            // alignment.
            let (ac, bd) = unsafe {
                (
                    _mm256_insertf128_pd::<1>(
                        _mm256_castpd128_pd256(_mm_loadu_pd(a)),
                        _mm_loadu_pd(c),
                    ),
                    _mm256_insertf128_pd::<1>(
                        _mm256_castpd128_pd256(_mm_loadu_pd(b)),
                        _mm_loadu_pd(d),
                    ),
                )
            };
            (_mm256_unpacklo_pd(ac, bd), _mm256_unpackhi_pd(ac, bd))
        }
    }

    /// The four lanes' state, one `__m256i` per state word.
    type State = [__m256i; 4];

    /// One xoshiro256++ step of the four lanes: the new state and the four outputs.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn step([s0, s1, s2, s3]: State) -> (State, __m256i) {
        let r = _mm256_add_epi64(rotl::<23, 41>(_mm256_add_epi64(s0, s3)), s0);
        let t = _mm256_slli_epi64::<17>(s1);
        let s2 = _mm256_xor_si256(s2, s0);
        let s3 = _mm256_xor_si256(s3, s1);
        let s1 = _mm256_xor_si256(s1, s2);
        let s0 = _mm256_xor_si256(s0, s3);
        let s2 = _mm256_xor_si256(s2, t);
        let s3 = rotl::<45, 19>(s3);
        ([s0, s1, s2, s3], r)
    }

    /// The Ziggurat fast path of four outputs `r`: `x = u X[i]` and the mask of the lanes
    /// that pass `|x| < X[i + 1]` (bit `j` for lane `j`).
    #[inline]
    #[target_feature(enable = "avx2")]
    fn fast(r: __m256i) -> (__m256d, i32) {
        let (xi, xnext) = table(r);
        let bits = _mm256_or_si256(_mm256_srli_epi64::<12>(r), _mm256_set1_epi64x(1024 << 52));
        let u = _mm256_sub_pd(_mm256_castsi256_pd(bits), _mm256_set1_pd(3.0));
        let x = _mm256_mul_pd(u, xi);
        let no_sign = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX));
        let pass = _mm256_cmp_pd::<_CMP_LT_OQ>(_mm256_and_pd(x, no_sign), xnext);
        (x, _mm256_movemask_pd(pass))
    }

    /// Fast groups into `out` (a multiple of 4 long) until one has a lane that fails the
    /// fast test: returns that group's index (`out.len() / 4` if none did), its outputs and
    /// its mask, with `s` left after that group's step. No calls inside the loop, so the
    /// state and constants stay in registers.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn run(s: &mut [[u64; 4]; 4], out: &mut [f64]) -> (usize, __m256i, i32) {
        let mut st = [load(&s[0]), load(&s[1]), load(&s[2]), load(&s[3])];
        let n = out.len() / 4;
        let mut stop = (n, _mm256_setzero_si256(), 0b1111);
        let base = out.as_mut_ptr();
        let mut k = 0;
        while k < n {
            let r;
            (st, r) = step(st);
            let (x, mask) = fast(r);
            // SAFETY: `k < n = out.len() / 4`, so `out[4k..4k + 4]` is in bounds (one index
            // and no slicing in the loop: the loop keeps a single counter).
            unsafe { _mm256_storeu_pd(base.add(4 * k), x) };
            if mask != 0b1111 {
                stop = (k, r, mask);
                break;
            }
            k += 1;
        }
        for (w, v) in s.iter_mut().zip(st) {
            store(w, v);
        }
        stop
    }

    /// Whole groups of four normals into `out` (`out.len()` a multiple of 4): the four lanes'
    /// xoshiro256++ step and Ziggurat fast test side by side; a lane that fails the test
    /// finishes in [`draw`] on its own state.
    #[target_feature(enable = "avx2")]
    pub(super) fn fill(s: &mut [[u64; 4]; 4], out: &mut [f64]) {
        let mut rest = out;
        while !rest.is_empty() {
            let (k, r, mask) = run(s, rest);
            if k == rest.len() / 4 {
                break;
            }
            let mut rb = [0u64; 4];
            store(&mut rb, r);
            for (j, o) in rest[4 * k..4 * k + 4].iter_mut().enumerate() {
                if (mask >> j) & 1 == 0 {
                    *o = draw(s, j, rb[j]);
                }
            }
            rest = &mut rest[4 * k + 4..];
        }
    }
}
