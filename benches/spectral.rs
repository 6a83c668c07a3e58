//! Spectral benchmarks (divan): Welch and LPSD of 10 million samples.
//! Run with `cargo bench --bench spectral`; `ARMLOCK_BENCH_N` overrides the length.

use armlock::spectral::{lpsd, welch, LpsdConfig, WelchConfig};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::sync::OnceLock;

fn main() {
    divan::main();
}

fn series() -> &'static [f64] {
    static X: OnceLock<Vec<f64>> = OnceLock::new();
    X.get_or_init(|| {
        let n = std::env::var("ARMLOCK_BENCH_N")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(10_000_000usize);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        (0..n)
            .map(|_| {
                let v: f64 = StandardNormal.sample(&mut rng);
                v
            })
            .collect()
    })
}

/// Welch, Hann, 50% overlap, segments of 2^16 samples.
#[divan::bench(sample_count = 5, sample_size = 1)]
fn welch_1e7() -> usize {
    let x = series();
    let cfg = WelchConfig {
        nperseg: Some(1 << 16),
        ..Default::default()
    };
    welch(divan::black_box(x), 10.0, &cfg)
        .map(|s| s.len())
        .unwrap_or(0)
}

/// LPSD, Hann, 1000 frequencies, Kdes 100.
#[divan::bench(sample_count = 3, sample_size = 1)]
fn lpsd_1e7_1000f() -> usize {
    let x = series();
    let cfg = LpsdConfig::default();
    lpsd(divan::black_box(x), 10.0, &cfg)
        .map(|s| s.len())
        .unwrap_or(0)
}
