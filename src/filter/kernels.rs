//! The per-sample arithmetic of [`super::DigitalFilter`]'s nodes: plain loops over arrays
//! (no dispatch inside a node), shared by every node that runs them.

use super::section::Section;

/// A cascade of first-order sections `y = u + x`, `x' = x + (k u - e x)`, as arrays of `k`
/// and `e` (separate arrays: paired, the compiler packs `k y` and `e x` into one multiply and
/// pays two shuffles for it), with gain `g` in front: the same arithmetic as
/// [`cascade_step`] on the same sections, bit for bit, without the per-section dispatch (the
/// simulation's controllers are all first order).
#[derive(Debug, Clone)]
pub(super) struct FirstOrderChain {
    pub(super) g: f64,
    k: Vec<f64>,
    e: Vec<f64>,
}

impl FirstOrderChain {
    /// The chain of `secs` with gain `g`, if every section is first order.
    pub(super) fn of(g: f64, secs: &[Section]) -> Option<Self> {
        let (mut kv, mut ev) = (
            Vec::with_capacity(secs.len()),
            Vec::with_capacity(secs.len()),
        );
        for s in secs {
            let Section::First { k, e } = *s else {
                return None;
            };
            kv.push(k);
            ev.push(e);
        }
        Some(FirstOrderChain { g, k: kv, e: ev })
    }

    /// Number of sections (= state variables).
    pub(super) fn len(&self) -> usize {
        self.k.len()
    }

    /// Section `i`'s `(k, e)`.
    pub(super) fn coefficients(&self, i: usize) -> [f64; 2] {
        [self.k[i], self.e[i]]
    }

    /// Its sections again (for responses computed exactly as the cascade's).
    pub(super) fn sections(&self) -> impl Iterator<Item = Section> + '_ {
        self.k
            .iter()
            .zip(&self.e)
            .map(|(&k, &e)| Section::First { k, e })
    }

    #[inline(always)]
    pub(super) fn step(&self, x: &mut [f64], u: f64) -> f64 {
        self.step_with::<false>(x, u)
    }

    /// [`Self::step`], with fused multiply-adds when `FMA` ([`chain_any`]).
    #[inline(always)]
    pub(super) fn step_with<const FMA: bool>(&self, x: &mut [f64], u: f64) -> f64 {
        // Unrolled for the lengths designs use (one dispatch per chain, no per-section
        // bounds checks), the general loop otherwise: the same arithmetic either way.
        macro_rules! fixed {
            ($($n:literal)*) => {
                match self.k.len() {
                    $($n => {
                        if let (Ok(k), Ok(e), Ok(x)) = (
                            <&[f64; $n]>::try_from(&self.k[..]),
                            <&[f64; $n]>::try_from(&self.e[..]),
                            <&mut [f64; $n]>::try_from(&mut x[..]),
                        ) {
                            return chain::<$n, FMA>(self.g, k, e, x, u);
                        }
                    })*
                    _ => {}
                }
            };
        }
        fixed!(1 2 3 4 5 6 7 8 9 10 11 12);
        chain_any::<FMA>(self.g, &self.k, &self.e, x, u)
    }
}

/// `y = g u`, then per section `out = y + x`, `x' = (x + k y) - e x`, `y = out`, for a
/// chain of known length (unrolled). Forming all section inputs first and then updating four
/// lanes wide counted fewer instructions but ran the hifi model 7-43 % slower (paired bench:
/// the inputs go through a stack array), so the sections run one after the other.
#[inline(always)]
pub(super) fn chain<const N: usize, const FMA: bool>(
    g: f64,
    k: &[f64; N],
    e: &[f64; N],
    x: &mut [f64; N],
    u: f64,
) -> f64 {
    chain_any::<FMA>(g, k, e, x, u)
}

/// [`chain`] for any length (the same arithmetic, one section at a time). With `FMA` the
/// update is `x' = fnmadd(e, x, fma(k, y, x))`: two roundings instead of four, and two
/// instructions fewer where the CPU fuses (`f64::mul_add` is exact everywhere, so the bits
/// do not depend on the CPU, only its speed does). The output `y + x` is the same. (Summing
/// the outputs as `g u + (x_1 + ... + x_i)`, so that they wait less for `u`, cost 33
/// instructions a two-arm sample and gained no measurable time: not kept.)
#[inline(always)]
fn chain_any<const FMA: bool>(g: f64, k: &[f64], e: &[f64], x: &mut [f64], u: f64) -> f64 {
    let mut y = g * u;
    for ((xi, &k), &e) in x.iter_mut().zip(k).zip(e) {
        let x0 = *xi;
        let out = y + x0;
        *xi = update::<FMA>(x0, k, e, y);
        y = out;
    }
    y
}

/// A first-order state's update `x' = (x + k v) - e x`, fused when `FMA`.
#[inline(always)]
fn update<const FMA: bool>(x: f64, k: f64, e: f64, v: f64) -> f64 {
    if FMA {
        (-e).mul_add(x, k.mul_add(v, x))
    } else {
        (x + k * v) - e * x
    }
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
/// bit for bit) and the update in one pass over independent states, four branches at a time
/// as arrays (a plain loop is vectorised 16 wide and leaves a bank of 9 to its scalar tail).
#[cfg(test)]
#[inline(always)]
pub(super) fn bank_step(d_sum: f64, k: &[f64], e: &[f64], x: &mut [f64], u: f64) -> f64 {
    bank_step_with::<false>(d_sum, k, e, x, u)
}

/// [`bank_step`], its updates fused when `FMA` (as [`chain_any`]'s).
#[inline(always)]
pub(super) fn bank_step_with<const FMA: bool>(
    d_sum: f64,
    k: &[f64],
    e: &[f64],
    x: &mut [f64],
    u: f64,
) -> f64 {
    let n = k.len().min(e.len()).min(x.len());
    let full = n / 4 * 4;
    let mut acc = [0.0; 4];
    let mut i = 0;
    while i < full {
        if let (Ok(k4), Ok(e4), Ok(x4)) = (
            <&[f64; 4]>::try_from(&k[i..i + 4]),
            <&[f64; 4]>::try_from(&e[i..i + 4]),
            <&mut [f64; 4]>::try_from(&mut x[i..i + 4]),
        ) {
            let x0 = *x4;
            for j in 0..4 {
                acc[j] += x0[j];
                x4[j] = update::<FMA>(x0[j], k4[j], e4[j], u);
            }
        }
        i += 4;
    }
    // (std's f64 sum starts from -0.0: the same here, so an all-zero state sums alike)
    let mut tail = -0.0;
    for ((xi, &ki), &ei) in x[full..n].iter_mut().zip(&k[full..n]).zip(&e[full..n]) {
        let x0 = *xi;
        tail += x0;
        *xi = update::<FMA>(x0, ki, ei, u);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic values spread over many decades, both signs (splitmix64).
    fn values(seed: u64, n: usize) -> Vec<f64> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
                let mut z = s;
                z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
                z ^= z >> 31;
                let m = (z >> 11) as f64 / (1u64 << 53) as f64;
                let sign = if z & 1 == 0 { 1.0 } else { -1.0 };
                sign * (0.5 + m) * 10f64.powi((z % 13) as i32 - 8)
            })
            .collect()
    }

    /// The unrolled chain is the section by section loop bit for bit, at every unrolled
    /// length and past it.
    #[test]
    fn the_unrolled_chain_is_the_plain_loop_bit_for_bit() {
        for n in 1..=14 {
            let (k, e) = (values(n as u64, n), values(100 + n as u64, n));
            let c = FirstOrderChain {
                g: 1.7,
                k: k.clone(),
                e: e.clone(),
            };
            let (mut xa, mut xb) = (values(7, n), values(7, n));
            for (i, u) in values(9, 200).into_iter().enumerate() {
                let a = c.step(&mut xa, u);
                let b = chain_any::<false>(1.7, &k, &e, &mut xb, u);
                assert_eq!(a.to_bits(), b.to_bits(), "length {n}, sample {i}");
                assert!(xa.iter().zip(&xb).all(|(p, q)| p.to_bits() == q.to_bits()));
            }
        }
    }

    /// The bank in four-lane arrays is the chunked loop bit for bit (tails of 0-3).
    #[test]
    fn the_bank_in_arrays_is_the_chunked_loop_bit_for_bit() {
        for n in 1..=13 {
            let (k, e) = (values(n as u64, n), values(200 + n as u64, n));
            let (mut xa, mut xb) = (values(3, n), values(3, n));
            for u in values(11, 200) {
                let a = bank_step(0.3, &k, &e, &mut xa, u);
                let b = bank_any(0.3, &k, &e, &mut xb, u);
                assert_eq!(a.to_bits(), b.to_bits(), "length {n}");
                assert!(xa.iter().zip(&xb).all(|(p, q)| p.to_bits() == q.to_bits()));
            }
        }
    }

    /// Reference for the bank: the chunked loop it replaced.
    fn bank_any(d_sum: f64, k: &[f64], e: &[f64], x: &mut [f64], u: f64) -> f64 {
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
}
