//! Whole-sample delay lines for the light-travel time.
//!
//! A [`DelayLine`] of `n` samples returns, at each [`DelayLine::shift`], the value pushed
//! `n` calls earlier (zero until then: the link starts empty). It is a ring buffer whose
//! length is a power of two, so the index wraps with a mask (no division, no branch).
//!
//! ```
//! use armlock::link::delay::DelayLine;
//! let mut d = DelayLine::new(2);
//! assert_eq!(d.shift(1.0), 0.0);
//! assert_eq!(d.shift(2.0), 0.0);
//! assert_eq!(d.shift(3.0), 1.0);
//! ```

/// A delay of a fixed whole number of samples (a ring buffer, power-of-two length).
#[derive(Debug, Clone)]
pub struct DelayLine {
    buf: Vec<f64>,
    mask: usize,
    /// Where the next value is written.
    head: usize,
    delay: usize,
}

impl DelayLine {
    /// A delay of `delay` samples, initially holding zeros. `delay = 0` passes values through.
    pub fn new(delay: usize) -> Self {
        let len = (delay + 1).next_power_of_two();
        DelayLine {
            buf: vec![0.0; len],
            mask: len - 1,
            head: 0,
            delay,
        }
    }

    /// The delay in samples.
    pub fn delay(&self) -> usize {
        self.delay
    }

    /// The value that [`shift`](Self::shift) will return next (pushed `delay` calls ago),
    /// without changing the line. Lets a loop read the delayed input before it knows the
    /// value to push.
    #[inline]
    pub fn peek(&self) -> f64 {
        self.buf[self.head.wrapping_sub(self.delay) & self.mask]
    }

    /// Pushes `x` and returns the value pushed `delay` calls ago.
    #[inline]
    pub fn shift(&mut self, x: f64) -> f64 {
        self.buf[self.head & self.mask] = x;
        let out = self.buf[self.head.wrapping_sub(self.delay) & self.mask];
        self.head = self.head.wrapping_add(1);
        out
    }

    /// Pushes `x` (use after [`peek`](Self::peek)).
    #[inline]
    pub fn push(&mut self, x: f64) {
        self.buf[self.head & self.mask] = x;
        self.head = self.head.wrapping_add(1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn impulse_arrives_after_exactly_the_delay() {
        for delay in [0usize, 1, 7, 8, 90, 127, 128] {
            let mut d = DelayLine::new(delay);
            let out: Vec<f64> = (0..400)
                .map(|i| d.shift(if i == 3 { 1.0 } else { 0.0 }))
                .collect();
            for (i, &y) in out.iter().enumerate() {
                assert_eq!(
                    y,
                    if i == 3 + delay { 1.0 } else { 0.0 },
                    "delay {delay}, i {i}"
                );
            }
        }
    }

    #[test]
    fn peek_then_push_equals_shift() {
        let mut a = DelayLine::new(5);
        let mut b = DelayLine::new(5);
        for i in 0..50 {
            let x = (i as f64).sin();
            let p = b.peek();
            b.push(x);
            assert_eq!(a.shift(x), p);
        }
    }
}
