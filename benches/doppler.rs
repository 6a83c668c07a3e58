//! Doppler-chain benchmarks (divan): the embedded day through the whole chain, and the
//! per-sample lookup the simulations use. Run with `cargo bench --bench doppler`.

use armlock::link::doppler::{process, shipped_day_ref, ChainConfig};
use armlock::link::readers::ReadOptions;

fn main() {
    divan::main();
}

/// Read + difference + spline to 10 Hz + 128-tap FIR of the 8640-row shipped day.
#[divan::bench(sample_count = 10)]
fn shipped_day_chain() -> usize {
    process(None, &ReadOptions::default(), &ChainConfig::default())
        .unwrap()
        .series
        .one_way_hz
        .len()
}

/// 4000 lookups `one_way_at(t)` at 4 kHz steps (one millisecond of the economized model).
#[divan::bench]
fn one_way_at_4k(b: divan::Bencher) {
    let d = shipped_day_ref().unwrap();
    b.bench(|| {
        let mut s = 0.0;
        for k in 0..4000 {
            s += d.one_way_at(1000.0 + k as f64 * 2.5e-4).unwrap_or(0.0);
        }
        divan::black_box(s)
    });
}
