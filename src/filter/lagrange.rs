//! Lagrange fractional-delay interpolation and a long ring-buffer delay line using it.
//!
//! A LISA arm is 8.3 s one way, 1.67e6 samples at 100 kHz for the round trip, and not a whole
//! number of samples: the light-travel delay needs interpolation between samples. LISA's
//! simulators (LISA Instrument, LISANode, pytdi) use centred Lagrange interpolation of odd
//! order `N` (default 31), that is `N + 1 = 2h` points, `h` on each side of the wanted instant.
//!
//! # The interpolator
//! To read a signal at the fractional position `p = i0 + mu` (`i0 = floor(p)`, `0 <= mu < 1`)
//! it uses the samples `x[i0 + j]`, `j = -(h - 1) ..= h`, with the Lagrange weights
//!
//! `w_j(mu) = prod_{k != j} (mu - k) / (j - k)`,
//!
//! the values at `mu` of the degree-`N` polynomial through those points. Hence:
//! - any polynomial of degree `<= N` is reproduced exactly (to rounding);
//! - for a smooth signal the error is `f^(N+1)(xi) / (N+1)! * prod_j (mu - j)` (time in
//!   samples), so for a sinusoid of `omega` rad/sample it is at most
//!   `omega^(N+1) / (N+1)! * |prod_j (mu - j)|` ([`Lagrange::error_bound`]); for `N = 31`
//!   that is below 1e-10 for `omega < 1` (f < 0.16 fs) at the worst `mu = 1/2`, and below
//!   rounding for `f < 0.1 fs`.
//!
//! The weights cost `O(N)` without divisions: `w_j = c_j L_j R_j` with the constants
//! `c_j = 1 / prod_{k != j} (j - k)` computed once, and prefix / suffix products
//! `L_j = prod_{k < j} (mu - k)`, `R_j = prod_{k > j} (mu - k)`. [`LagrangeDelay`] caches them
//! while the delay does not change (constant arms cost one dot product per sample).

use super::kernels::dot;
use crate::{Error, Result};

/// The largest supported order (stack arrays of `MAX_POINTS` weights, no allocation per sample).
pub const MAX_ORDER: usize = 63;
const MAX_POINTS: usize = MAX_ORDER + 1;

/// A centred Lagrange interpolator of odd order `N` (`N + 1` points).
#[derive(Debug, Clone)]
pub struct Lagrange {
    order: usize,
    /// `c_j = 1 / prod_{k != j} (j - k)` for `j = -(h-1) ..= h` (index `j + h - 1`).
    c: [f64; MAX_POINTS],
}

impl Lagrange {
    /// An interpolator of odd `order` in `1 ..= 63` (31 is LISA's usual choice).
    pub fn new(order: usize) -> Result<Self> {
        if order.is_multiple_of(2) || order == 0 || order > MAX_ORDER {
            return Err(Error::input(
                "lagrange order",
                format!("expected an odd order in 1..={MAX_ORDER}, got {order}"),
            ));
        }
        let mut c = [0.0; MAX_POINTS];
        let h = (order as i64 + 1) / 2;
        for (idx, cj) in c.iter_mut().enumerate().take(order + 1) {
            let j = idx as i64 - (h - 1);
            let mut p = 1.0;
            for k in -(h - 1)..=h {
                if k != j {
                    p *= (j - k) as f64;
                }
            }
            *cj = 1.0 / p;
        }
        Ok(Lagrange { order, c })
    }

    /// The order `N`.
    #[inline]
    pub fn order(&self) -> usize {
        self.order
    }

    /// Points on each side, `h = (N + 1) / 2`: the first point is `i0 - (h - 1)`, the last
    /// `i0 + h`.
    #[inline]
    pub fn half(&self) -> usize {
        self.order.div_ceil(2)
    }

    /// Writes the `N + 1` weights for the fraction `mu` (`0 <= mu < 1`, other values
    /// extrapolate) into `w[..N + 1]`, for the points `i0 - (h - 1) ..= i0 + h`.
    #[inline]
    pub fn weights(&self, mu: f64, w: &mut [f64]) {
        let n = self.order + 1;
        let h = self.half() as f64;
        let w = &mut w[..n];
        // Prefix products L_j into w, then multiply by the suffix products on the way back.
        let mut left = 1.0;
        for (idx, wj) in w.iter_mut().enumerate() {
            *wj = left;
            left *= mu - (idx as f64 - (h - 1.0));
        }
        let mut right = 1.0;
        for idx in (0..n).rev() {
            w[idx] *= right * self.c[idx];
            right *= mu - (idx as f64 - (h - 1.0));
        }
    }

    /// The rigorous error bound `omega^(N+1) / (N+1)! * |prod_j (mu - j)|` of interpolating a
    /// sinusoid of unit amplitude and `omega` rad/sample at the fraction `mu`.
    pub fn error_bound(&self, omega: f64, mu: f64) -> f64 {
        let h = self.half() as i64;
        let mut b = 1.0;
        for (i, j) in (-(h - 1)..=h).enumerate() {
            b *= omega * (mu - j as f64).abs() / (i + 1) as f64;
        }
        b
    }
}

/// A read position of a [`LagrangeDelay`] with its cached weights ([`LagrangeDelay::tap`]).
#[derive(Debug, Clone)]
pub struct Tap {
    w: [f64; MAX_POINTS],
    int: usize,
    delay: f64,
}

impl Tap {
    /// The delay it reads (samples, after clamping).
    pub fn delay(&self) -> f64 {
        self.delay
    }
}

/// Splits a delay `d` (samples back from the newest) as `-d = -int + mu`, `0 <= mu < 1`.
fn split(d: f64) -> (usize, f64) {
    let fl = d.floor();
    if fl == d {
        (d as usize, 0.0)
    } else {
        (fl as usize + 1, 1.0 - (d - fl))
    }
}

/// A long delay line with fractional read-out: a ring buffer (power-of-two length, allocated
/// once) of the pushed samples, read at any delay in `[h, max_delay]` samples by
/// [`Lagrange`] interpolation.
///
/// Delays count from the newest sample: after pushing `x[n]`, [`LagrangeDelay::read`]`(d)`
/// estimates `x(n - d)`. Reading needs the `h` samples after `n - d`, so `d >= h` (the arm
/// delays are 1e6 times that). Until the line has filled, missing samples are zero (the link
/// starts empty).
#[derive(Debug, Clone)]
pub struct LagrangeDelay {
    lagrange: Lagrange,
    buf: Vec<f64>,
    mask: usize,
    /// Index of the next write (the newest sample is `head - 1`).
    head: usize,
    max_delay: f64,
    /// Weights for `cached_delay`.
    w: [f64; MAX_POINTS],
    cached_delay: f64,
    cached_int: usize,
    /// The CPU has AVX: the 32-point dot product runs 4 lanes wide (same sums, same bits).
    avx: bool,
}

impl LagrangeDelay {
    /// A line able to read delays up to `max_delay` samples with the given interpolator.
    pub fn new(lagrange: Lagrange, max_delay: f64) -> Result<Self> {
        let h = lagrange.half() as f64;
        if !(max_delay.is_finite() && max_delay >= h) {
            return Err(Error::input(
                "delay line",
                format!(
                    "expected a maximum delay >= {h} samples (order {}), got {max_delay}",
                    lagrange.order()
                ),
            ));
        }
        let len = (max_delay.ceil() as usize + lagrange.half() + 2).next_power_of_two();
        Ok(LagrangeDelay {
            lagrange,
            buf: vec![0.0; len + MAX_POINTS],
            mask: len - 1,
            head: 0,
            max_delay,
            w: [0.0; MAX_POINTS],
            #[cfg(target_arch = "x86_64")]
            avx: std::arch::is_x86_feature_detected!("avx"),
            #[cfg(not(target_arch = "x86_64"))]
            avx: false,
            cached_delay: f64::NAN,
            cached_int: 0,
        })
    }

    /// The interpolator.
    pub fn lagrange(&self) -> &Lagrange {
        &self.lagrange
    }

    /// Ring-buffer length in samples (8 bytes each, plus a mirrored guard of the first
    /// [`MAX_POINTS`]).
    pub fn capacity(&self) -> usize {
        self.mask + 1
    }

    /// Appends the newest sample.
    #[inline]
    pub fn push(&mut self, x: f64) {
        // The first MAX_POINTS samples are mirrored after the ring (at i + len), so a window
        // of <= MAX_POINTS points starting anywhere in the ring is one contiguous slice (the
        // dot product vectorises, no index masking per tap). Mirroring the whole ring did the
        // same with twice the memory and a second stream of writes.
        let i = self.head & self.mask;
        self.buf[i] = x;
        if i < MAX_POINTS {
            self.buf[i + self.mask + 1] = x;
        }
        self.head = self.head.wrapping_add(1);
    }

    /// Sets the delay (samples, clamped to `[h, max_delay]`) whose weights [`Self::read_cached`] uses;
    /// recomputes the weights only when it changes.
    #[inline]
    pub fn set_delay(&mut self, delay: f64) {
        let h = self.lagrange.half() as f64;
        let d = delay.clamp(h, self.max_delay);
        if d != self.cached_delay {
            let (int, mu) = split(d);
            self.lagrange.weights(mu, &mut self.w);
            self.cached_delay = d;
            self.cached_int = int;
        }
    }

    /// A fixed read position `delay` samples back (clamped to `[h, max_delay]`) with its
    /// weights, for reading one line at several delays ([`Self::read_tap`]): two arms
    /// carrying the same laser share one line.
    pub fn tap(&self, delay: f64) -> Tap {
        let h = self.lagrange.half() as f64;
        let d = delay.clamp(h, self.max_delay);
        let (int, mu) = split(d);
        let mut w = [0.0; MAX_POINTS];
        self.lagrange.weights(mu, &mut w);
        Tap { w, int, delay: d }
    }

    /// The value at `tap` (made by [`Self::tap`] of this line, or of one as long).
    #[inline]
    pub fn read_tap(&self, tap: &Tap) -> f64 {
        self.dot(&tap.w, tap.int)
    }

    /// How many of the next samples' reads at `tap` are fixed by the points already in the
    /// line (a read needs none newer than the last push): how far [`Self::read_tap_ahead`]
    /// can fill. `0` when a read needs the sample pushed just before it.
    pub fn ahead(&self, tap: &Tap) -> usize {
        (tap.int + self.lagrange.half()).saturating_sub(self.lagrange.order() + 1)
    }

    /// `out[m]` = what [`Self::read_tap`] will return after `m + 1` more pushes, for the
    /// first `min(out.len(), self.ahead(tap))` entries (the rest are left alone): the arm
    /// reads of the next samples, bit for bit, eight at a time four lanes wide (the same
    /// products summed in the same order as the one-read dot product).
    pub fn read_tap_ahead(&self, tap: &Tap, out: &mut [f64]) {
        let len = out.len().min(self.ahead(tap));
        let (h, n) = (self.lagrange.half(), self.lagrange.order() + 1);
        // After m + 1 pushes the newest sample is `head + m`, the window's first point
        // `head + m - (int + h - 1)`. Consecutive windows overlap, and those starting near
        // the ring's end run on into the mirrored guard (a group of 8 reaches 7 + 31 points
        // past its first start, inside the guard of MAX_POINTS).
        let first0 = self.head.wrapping_sub(tap.int + h - 1);
        let mut m = 0;
        #[cfg(target_arch = "x86_64")]
        if self.avx && n == 32 {
            if let Ok(w32) = <&[f64; 32]>::try_from(&tap.w[..32]) {
                while m + 8 <= len {
                    let s = first0.wrapping_add(m) & self.mask;
                    let (x, o) = (&self.buf[s..s + 39], &mut out[m..m + 8]);
                    if let (Ok(x), Ok(o)) =
                        (<&[f64; 39]>::try_from(x), <&mut [f64; 8]>::try_from(o))
                    {
                        // SAFETY: only when the CPU reports AVX.
                        unsafe { ahead8_avx(w32, x, o) };
                    }
                    m += 8;
                }
            }
        }
        for (k, o) in out[m..len].iter_mut().enumerate() {
            let s = first0.wrapping_add(m + k) & self.mask;
            *o = window_dot(&tap.w[..n], &self.buf[s..s + n]);
        }
    }

    /// The value at the delay set by [`Self::set_delay`].
    #[inline]
    pub fn read_cached(&self) -> f64 {
        self.dot(&self.w, self.cached_int)
    }

    /// The weighted sum of the `N + 1` points around `int` samples back.
    #[inline(always)]
    fn dot(&self, w: &[f64; MAX_POINTS], int: usize) -> f64 {
        let h = self.lagrange.half();
        let n = self.lagrange.order() + 1;
        // i0 = newest - int; the first point is i0 - (h - 1).
        let newest = self.head.wrapping_sub(1);
        let first = newest.wrapping_sub(int + h - 1) & self.mask;
        let x = &self.buf[first..first + n];
        // LISA's order 31 with the length known at compile time (unrolled, no per-chunk
        // bounds checks); the same sums in the same order as the general loop.
        if let (Ok(w32), Ok(x32)) = (<&[f64; 32]>::try_from(&w[..n]), <&[f64; 32]>::try_from(x)) {
            #[cfg(target_arch = "x86_64")]
            if self.avx {
                // SAFETY: only when the CPU reports AVX.
                return unsafe { dot4_avx(w32, x32) };
            }
            return dot4(w32, x32);
        }
        dot(&w[..n], x)
    }
}

/// One window's weighted sum as the read's portable path computes it.
fn window_dot(w: &[f64], x: &[f64]) -> f64 {
    if let (Ok(w32), Ok(x32)) = (<&[f64; 32]>::try_from(w), <&[f64; 32]>::try_from(x)) {
        return dot4(w32, x32);
    }
    dot(w, x)
}

/// Eight consecutive reads (windows starting at `x[0..8]`), each [`dot4_avx`] bit for bit:
/// lane `l` of accumulator `j` sums `w[4c + j] x[l + 4c + j]` over `c = 0..8` in order, as
/// lane `j` of the one-read product does, and the four are combined `(s0 + s2) + (s1 + s3)`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn ahead8_avx(w: &[f64; 32], x: &[f64; 39], out: &mut [f64; 8]) {
    use std::arch::x86_64::*;
    let xp = x.as_ptr();
    let z = _mm256_setzero_pd();
    let (mut lo, mut hi) = ([z; 4], [z; 4]);
    for c in 0..8 {
        for j in 0..4 {
            let k = 4 * c + j;
            let wv = _mm256_set1_pd(w[k]);
            // SAFETY: k + 4 + 4 <= 39, the length of `x`.
            let (a, b) = unsafe { (_mm256_loadu_pd(xp.add(k)), _mm256_loadu_pd(xp.add(k + 4))) };
            lo[j] = _mm256_add_pd(lo[j], _mm256_mul_pd(wv, a));
            hi[j] = _mm256_add_pd(hi[j], _mm256_mul_pd(wv, b));
        }
    }
    let comb = |a: [__m256d; 4]| {
        _mm256_add_pd(
            _mm256_add_pd(_mm256_add_pd(a[0], a[2]), _mm256_add_pd(a[1], a[3])),
            z,
        )
    };
    let op = out.as_mut_ptr();
    // SAFETY: `out` holds eight f64.
    unsafe {
        _mm256_storeu_pd(op, comb(lo));
        _mm256_storeu_pd(op.add(4), comb(hi));
    }
}

/// [`dot4`] of 32 points with AVX: the four partial sums are the four lanes of one register,
/// combined in the same order, with no FMA, so the result is bit for bit [`dot4`]'s.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn dot4_avx(w: &[f64; 32], x: &[f64; 32]) -> f64 {
    use std::arch::x86_64::*;
    let (wp, xp) = (w.as_ptr(), x.as_ptr());
    let mut acc = _mm256_setzero_pd();
    for c in 0..8 {
        // SAFETY: 4 c + 4 <= 32, the length of both arrays.
        let (wv, xv) = unsafe {
            (
                _mm256_loadu_pd(wp.add(4 * c)),
                _mm256_loadu_pd(xp.add(4 * c)),
            )
        };
        acc = _mm256_add_pd(acc, _mm256_mul_pd(wv, xv));
    }
    let mut a = [0.0; 4];
    // SAFETY: `a` holds four f64.
    unsafe { _mm256_storeu_pd(a.as_mut_ptr(), acc) };
    // (the remainder's sum of `dot` is 0.0 for 32 points)
    (a[0] + a[2]) + (a[1] + a[3]) + 0.0
}

/// [`dot`] (four partial sums `i mod 4`, combined `(s0 + s2) + (s1 + s3)`, then the
/// remainder) for a length known at compile time.
#[inline(always)]
fn dot4<const N: usize>(w: &[f64; N], x: &[f64; N]) -> f64 {
    dot(w, x)
}

impl LagrangeDelay {
    /// Estimates the signal `delay` samples before the newest one (clamped to `[h, max_delay]`).
    #[inline]
    pub fn read(&mut self, delay: f64) -> f64 {
        self.set_delay(delay);
        self.read_cached()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reads straddling the ring's end see the mirrored guard, not stale samples: a ramp is
    /// interpolated exactly by any Lagrange order, so every read is `newest - d` at every
    /// write position over three wraps (orders 31 and 3, integer and fractional delays).
    #[test]
    fn reads_across_the_ring_end_are_exact_on_a_ramp() {
        for order in [31, 3] {
            let mut line = LagrangeDelay::new(Lagrange::new(order).unwrap(), 40.0).unwrap();
            let len = line.capacity();
            let taps: Vec<Tap> = [16.0, 17.25, 29.5, 40.0]
                .iter()
                .map(|&d| line.tap(d))
                .collect();
            for n in 0..3 * len + 7 {
                line.push(n as f64);
                if n < 64 {
                    continue; // (the line starts empty: zeros before sample 0)
                }
                for t in &taps {
                    let want = n as f64 - t.delay;
                    let got = line.read_tap(t);
                    // Rounding bound of an (N+1)-term dot product with |x| <= n, plus the
                    // weights' own rounding: (N + 3) eps sum|w| n (a guard of one sample
                    // fails it by orders of magnitude).
                    let sum_w: f64 = t.w[..=order].iter().map(|w| w.abs()).sum();
                    let tol = (order + 3) as f64 * f64::EPSILON * sum_w * n as f64;
                    assert!(
                        (got - want).abs() <= tol,
                        "order {order}, n {n}, d {}: {got} vs {want}",
                        t.delay
                    );
                }
            }
        }
    }

    #[test]
    fn weights_sum_to_one_and_hit_nodes() {
        let l = Lagrange::new(31).unwrap();
        let mut w = [0.0; MAX_POINTS];
        for mu in [0.0, 0.1, 0.5, 0.9] {
            l.weights(mu, &mut w);
            let s: f64 = w[..32].iter().sum();
            assert!((s - 1.0).abs() < 1e-12, "mu {mu}: sum {s}");
        }
        l.weights(0.0, &mut w);
        for (i, &x) in w[..32].iter().enumerate() {
            assert_eq!(x, if i == 15 { 1.0 } else { 0.0 });
        }
    }

    /// The AVX dot product is the portable one bit for bit (same lanes, same order, no FMA),
    /// so a run reproduces on any x86-64 CPU.
    #[test]
    #[cfg(target_arch = "x86_64")]
    fn the_avx_dot_product_equals_the_portable_one_bit_for_bit() {
        if !std::arch::is_x86_feature_detected!("avx") {
            return;
        }
        let mut next = spread(0x9E37_79B9_7F4A_7C15, 12);
        for _ in 0..10_000 {
            let w: [f64; 32] = std::array::from_fn(|_| next());
            let x: [f64; 32] = std::array::from_fn(|_| next());
            // SAFETY: AVX was detected above.
            let v = unsafe { dot4_avx(&w, &x) };
            assert_eq!(v.to_bits(), dot4(&w, &x).to_bits());
        }
    }

    /// Reads filled ahead are the reads made after each push, bit for bit: orders 31 (the
    /// AVX groups of eight and the portable tail) and 7, windows across the ring's end, and a
    /// request longer than the line allows (only `ahead` entries are written).
    #[test]
    fn reads_ahead_equal_reads_after_each_push_bit_for_bit() {
        let mut next = spread(0x2545_F491_4F6C_DD1D, 9);
        // How far ahead, from the node set alone: a read at delay d after the push of
        // x[n] uses x[i0 + j], i0 = floor(n - d), j = -(h - 1) ..= h, so its newest point
        // is x[floor(n - d) + h]: 57.37 -> n - 42, 40 -> n - 24, 23.5 (h = 4) -> n - 20,
        // 16 -> n itself (nothing ahead).
        for (order, delay, ahead) in [
            (31, 57.37, 42),
            (31, 40.0, 24),
            (7, 23.5, 20),
            (31, 16.0, 0),
        ] {
            let mut line = LagrangeDelay::new(Lagrange::new(order).unwrap(), delay + 1.0).unwrap();
            let tap = line.tap(delay);
            assert_eq!(line.ahead(&tap), ahead, "order {order}, delay {delay}");
            let cap = line.capacity();
            for _ in 0..3 * cap + 5 {
                let mut out = vec![f64::NAN; ahead + 3];
                line.read_tap_ahead(&tap, &mut out);
                assert!(out[ahead..].iter().all(|x| x.is_nan()), "wrote past ahead");
                let mut probe = line.clone();
                for (m, want) in out[..ahead].iter().enumerate() {
                    probe.push(next());
                    let got = probe.read_tap(&tap);
                    assert_eq!(got.to_bits(), want.to_bits(), "order {order}, m {m}");
                }
                line.push(next());
            }
        }
    }

    /// A deterministic stream of values over `decades` decades, both signs (xorshift64):
    /// rounding differs wherever two sums are not formed in the same order.
    fn spread(mut seed: u64, decades: u64) -> impl FnMut() -> f64 {
        move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 10f64.powi((seed % decades) as i32)
        }
    }

    #[test]
    fn bad_orders_are_rejected() {
        for o in [0, 2, 30, 65] {
            assert!(Lagrange::new(o).is_err());
        }
        assert!(LagrangeDelay::new(Lagrange::new(31).unwrap(), 3.0).is_err());
    }
}
