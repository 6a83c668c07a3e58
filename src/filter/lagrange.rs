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
    pub fn order(&self) -> usize {
        self.order
    }

    /// Points on each side, `h = (N + 1) / 2`: the first point is `i0 - (h - 1)`, the last
    /// `i0 + h`.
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
            buf: vec![0.0; 2 * len],
            mask: len - 1,
            head: 0,
            max_delay,
            w: [0.0; MAX_POINTS],
            cached_delay: f64::NAN,
            cached_int: 0,
        })
    }

    /// The interpolator.
    pub fn lagrange(&self) -> &Lagrange {
        &self.lagrange
    }

    /// Ring-buffer length in samples (stored twice, mirrored: the memory is 16 bytes each).
    pub fn capacity(&self) -> usize {
        self.mask + 1
    }

    /// Appends the newest sample.
    #[inline]
    pub fn push(&mut self, x: f64) {
        // Mirrored: every sample is stored at i and i + len, so any window of <= len samples
        // is one contiguous slice (the dot product vectorises, no index masking per tap).
        let i = self.head & self.mask;
        self.buf[i] = x;
        self.buf[i + self.mask + 1] = x;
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
        // Four partial sums (n = N + 1 is even; order 31 gives 8 chunks of 4).
        let mut acc = [0.0; 4];
        let (wc, xc) = (w[..n].chunks_exact(4), x.chunks_exact(4));
        let (wr, xr) = (wc.remainder(), xc.remainder());
        for (w4, x4) in wc.zip(xc) {
            for k in 0..4 {
                acc[k] += w4[k] * x4[k];
            }
        }
        let mut tail = 0.0;
        for (w1, x1) in wr.iter().zip(xr) {
            tail += w1 * x1;
        }
        (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
    }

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

    #[test]
    fn bad_orders_are_rejected() {
        for o in [0, 2, 30, 65] {
            assert!(Lagrange::new(o).is_err());
        }
        assert!(LagrangeDelay::new(Lagrange::new(31).unwrap(), 3.0).is_err());
    }
}
