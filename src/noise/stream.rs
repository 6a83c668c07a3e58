//! Independent random streams of one seed.
//!
//! [`stream_rng`]`(seed, stream)` seeds a Xoshiro256++ generator from `seed` with SplitMix64
//! (`rand_xoshiro`'s `seed_from_u64`) and then jumps it ahead by `stream * 2^128` outputs
//! (`jump_ce(stream, 128)`, equivalent to calling `jump()` `stream` times), so every source
//! has its own non-overlapping subsequence of one seed. The generator's integer output is
//! portable bit for bit; Gaussians come from `rand_distr`'s `StandardNormal` (Ziggurat), whose
//! rare tail/wedge branches call `exp`/`ln` of the platform's libm: the same seed gives the
//! same numbers bit for bit on one platform (and, in practice, on every IEEE platform whose
//! libm rounds those the same way).

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
pub use rand_xoshiro::Xoshiro256PlusPlus;

/// The generator of stream `stream` of `seed`: SplitMix64-seeded Xoshiro256++, jumped ahead by
/// `stream * 2^128` outputs. Streams of one seed never overlap (for fewer than `2^128` draws
/// each).
///
/// ```
/// use armlock::noise::stream_rng;
/// use rand::Rng;
/// let mut a = stream_rng(7, 0);
/// let mut b = stream_rng(7, 1);
/// assert_ne!(a.next_u64(), b.next_u64());
/// assert_eq!(stream_rng(7, 3).next_u64(), stream_rng(7, 3).next_u64());
/// ```
pub fn stream_rng(seed: u64, stream: u64) -> Xoshiro256PlusPlus {
    let mut r = Xoshiro256PlusPlus::seed_from_u64(seed);
    if stream > 0 {
        r.jump_ce(stream, 128);
    }
    r
}

/// A standard normal draw (Ziggurat, `rand_distr::StandardNormal`).
#[inline(always)]
pub fn gaussian(rng: &mut Xoshiro256PlusPlus) -> f64 {
    StandardNormal.sample(rng)
}
