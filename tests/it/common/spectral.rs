//! Shared helper of the spectral tests: seeded white Gaussian noise.

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

/// `n` samples of white Gaussian noise of standard deviation `sigma` (Xoshiro256++, `seed`).
pub fn white(n: usize, sigma: f64, seed: u64) -> Vec<f64> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let v: f64 = StandardNormal.sample(&mut rng);
            sigma * v
        })
        .collect()
}
