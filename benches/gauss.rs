//! Gaussian draws (divan): `Gauss4::fill` into a 256 buffer (AVX2 when present, and the
//! scalar path) against `gaussian` (rand_distr's `StandardNormal`) 256 times. Run with
//! `cargo bench --profile quick --bench gauss`; the `items` line is draws per second (2000
//! samples of 64 calls: a call is only ~1 us, too short for divan's default of 100).

use armlock::noise::{gaussian, stream_rng, Gauss4};
use divan::counter::ItemsCount;
use divan::{black_box, Bencher};

const BLOCK: usize = 256;

fn main() {
    divan::main();
}

/// 256 normals by `Gauss4::fill` (AVX2 on a CPU that has it).
#[divan::bench(sample_count = 2000, sample_size = 64)]
fn gauss4_fill(b: Bencher) {
    let mut g = Gauss4::new(&mut stream_rng(1, 0));
    let mut out = [0.0; BLOCK];
    b.counter(ItemsCount::new(BLOCK)).bench_local(|| {
        g.fill(black_box(&mut out));
        black_box(out[BLOCK - 1])
    });
}

/// 256 normals by `Gauss4::fill` on the portable scalar path.
#[divan::bench(sample_count = 2000, sample_size = 64)]
fn gauss4_fill_scalar(b: Bencher) {
    let mut g = Gauss4::new(&mut stream_rng(1, 0)).scalar();
    let mut out = [0.0; BLOCK];
    b.counter(ItemsCount::new(BLOCK)).bench_local(|| {
        g.fill(black_box(&mut out));
        black_box(out[BLOCK - 1])
    });
}

/// 256 normals by `gaussian` (what the two-arm model calls today), into the same buffer.
#[divan::bench(sample_count = 2000, sample_size = 64)]
fn gaussian_loop(b: Bencher) {
    let mut rng = stream_rng(1, 0);
    let mut out = [0.0; BLOCK];
    b.counter(ItemsCount::new(BLOCK)).bench_local(|| {
        for o in black_box(&mut out).iter_mut() {
            *o = gaussian(&mut rng);
        }
        black_box(out[BLOCK - 1])
    });
}
