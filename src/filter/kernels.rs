//! The per-sample arithmetic of [`super::DigitalFilter`]'s nodes: plain loops over arrays
//! (no dispatch inside a node), shared by every node that runs them.

use super::section::Section;

/// A cascade of first-order sections `y = u + x`, `x' = x + (k u - e x)`, as an array of
/// `(k, e)` pairs, with gain `g` in front: the same arithmetic as [`cascade_step`] on the
/// same sections, bit for bit, without the per-section dispatch (the simulation's
/// controllers are all first order).
#[derive(Debug, Clone)]
pub(super) struct FirstOrderChain {
    pub(super) g: f64,
    ke: Vec<[f64; 2]>,
}

impl FirstOrderChain {
    /// The chain of `secs` with gain `g`, if every section is first order.
    pub(super) fn of(g: f64, secs: &[Section]) -> Option<Self> {
        let mut ke = Vec::with_capacity(secs.len());
        for s in secs {
            let Section::First { k, e } = *s else {
                return None;
            };
            ke.push([k, e]);
        }
        Some(FirstOrderChain { g, ke })
    }

    /// Number of sections (= state variables).
    pub(super) fn len(&self) -> usize {
        self.ke.len()
    }

    /// Section `i`'s `(k, e)`.
    pub(super) fn coefficients(&self, i: usize) -> [f64; 2] {
        self.ke[i]
    }

    /// Its sections again (for responses computed exactly as the cascade's).
    pub(super) fn sections(&self) -> impl Iterator<Item = Section> + '_ {
        self.ke.iter().map(|&[k, e]| Section::First { k, e })
    }

    #[inline(always)]
    pub(super) fn step(&self, x: &mut [f64], u: f64) -> f64 {
        // Unrolled for the lengths designs use (one dispatch per chain, no per-section
        // bounds checks), the general loop otherwise: the same arithmetic either way.
        macro_rules! fixed {
            ($($n:literal)*) => {
                match self.ke.len() {
                    $($n => {
                        if let (Ok(ke), Ok(x)) = (
                            <&[[f64; 2]; $n]>::try_from(&self.ke[..]),
                            <&mut [f64; $n]>::try_from(&mut x[..]),
                        ) {
                            return chain(self.g, ke, x, u);
                        }
                    })*
                    _ => {}
                }
            };
        }
        fixed!(1 2 3 4 5 6 7 8 9 10 11 12);
        chain(self.g, &self.ke, x, u)
    }
}

/// `y = g u`, then per section `out = y + x`, `x' = (x + k y) - e x`, `y = out`.
#[inline(always)]
fn chain<K: AsRef<[[f64; 2]]> + ?Sized, X: AsMut<[f64]> + ?Sized>(
    g: f64,
    ke: &K,
    x: &mut X,
    u: f64,
) -> f64 {
    let mut y = g * u;
    for (xi, &[k, e]) in x.as_mut().iter_mut().zip(ke.as_ref()) {
        let x0 = *xi;
        let out = y + x0;
        *xi = (x0 + k * y) - e * x0;
        y = out;
    }
    y
}

/// One sample of `g` times `secs` in series (first- and second-order sections).
#[inline(always)]
pub(super) fn cascade_step(g: f64, secs: &[Section], x: &mut [f64], u: f64) -> f64 {
    let mut y = g * u;
    let mut i = 0;
    for s in secs {
        match *s {
            Section::First { k, e } => {
                let xi = x[i];
                let out = y + xi;
                x[i] = (xi + k * y) - e * xi;
                y = out;
                i += 1;
            }
            Section::Second { b1, b2, a1, a2 } => {
                let out = y + x[i];
                x[i] = b1 * y - a1 * out + x[i + 1];
                x[i + 1] = b2 * y - a2 * out;
                y = out;
                i += 2;
            }
        }
    }
    y
}

/// One sample of a bank of parallel first-order branches `k_i z^-1/(1 - (1 - e_i) z^-1)`
/// plus the feed-through `d_sum`: the output `d_sum u + sum x_i` (summed as [`sum4`] does,
/// bit for bit) and the update in one pass over independent states.
#[inline(always)]
pub(super) fn bank_step(d_sum: f64, k: &[f64], e: &[f64], x: &mut [f64], u: f64) -> f64 {
    let n = k.len().min(e.len()).min(x.len());
    let (x, k, e) = (&mut x[..n], &k[..n], &e[..n]);
    let mut acc = [0.0; 4];
    let mut xc = x.chunks_exact_mut(4);
    let (mut kc, mut ec) = (k.chunks_exact(4), e.chunks_exact(4));
    for ((x4, k4), e4) in (&mut xc).zip(&mut kc).zip(&mut ec) {
        for j in 0..4 {
            let xi = x4[j];
            acc[j] += xi;
            x4[j] = (xi + k4[j] * u) - e4[j] * xi;
        }
    }
    // (std's f64 sum starts from -0.0: the same here, so an all-zero state sums alike)
    let mut tail = -0.0;
    for ((xi, &ki), &ei) in xc
        .into_remainder()
        .iter_mut()
        .zip(kc.remainder())
        .zip(ec.remainder())
    {
        let x0 = *xi;
        tail += x0;
        *xi = (x0 + ki * u) - ei * x0;
    }
    d_sum * u + ((acc[0] + acc[2]) + (acc[1] + acc[3]) + tail)
}

/// Dot product with four independent accumulators (short latency chains, vectorises),
/// combined `(s0 + s2) + (s1 + s3)` so the pairs stay in vector registers without shuffles.
#[inline(always)]
pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for j in 0..4 {
            acc[j] += x[j] * y[j];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ra.iter().zip(rb) {
        tail += x * y;
    }
    (acc[0] + acc[2]) + (acc[1] + acc[3]) + tail
}

/// Sum with four independent accumulators.
#[inline]
pub(super) fn sum4(a: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let c = a.chunks_exact(4);
    let tail: f64 = c.remainder().iter().sum();
    for x in c {
        for j in 0..4 {
            acc[j] += x[j];
        }
    }
    (acc[0] + acc[2]) + (acc[1] + acc[3]) + tail
}
