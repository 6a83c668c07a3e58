//! LISA time-domain benchmarks (divan). Run with `cargo bench --bench lisa_sim`.
//! The budget of the two-arm model is >= 10 M samples/s on one core; these measure its arm
//! delays alone (two order-31 Lagrange reads per sample over a 16.7 s ring at 100 kHz).

use armlock::filter::{Lagrange, LagrangeDelay};
use divan::counter::ItemsCount;
use divan::{black_box, Bencher};

const BLOCK: usize = 100_000;

fn main() {
    divan::main();
}

fn line(delay: f64) -> LagrangeDelay {
    let mut d = LagrangeDelay::new(Lagrange::new(31).expect("order"), delay + 10.0).expect("line");
    for i in 0..(delay as usize + 64) {
        d.push((i as f64 * 1e-3).sin());
    }
    d
}

/// Two constant arms (cached weights: one 32-term dot product per arm and sample).
#[divan::bench]
fn two_arms_constant_delay(b: Bencher) {
    let (d12, d13) = (16.7e5 + 0.37, 16.5e5 + 0.81);
    let mut a = line(d12);
    let mut c = line(d13);
    a.set_delay(d12);
    c.set_delay(d13);
    b.counter(ItemsCount::new(BLOCK)).bench_local(|| {
        let mut acc = 0.0;
        for i in 0..BLOCK {
            let x = black_box(i as f64 * 1e-3);
            a.push(x);
            c.push(x);
            acc += a.read_cached() + c.read_cached();
        }
        acc
    });
}

/// Two arms whose delays change every sample (Doppler): weights recomputed per read.
#[divan::bench]
fn two_arms_varying_delay(b: Bencher) {
    let (d12, d13) = (16.7e5 + 0.37, 16.5e5 + 0.81);
    let mut a = line(d12 + 1.0);
    let mut c = line(d13 + 1.0);
    b.counter(ItemsCount::new(BLOCK)).bench_local(|| {
        let mut acc = 0.0;
        for i in 0..BLOCK {
            let x = black_box(i as f64 * 1e-3);
            let drift = i as f64 * 1e-7;
            a.push(x);
            c.push(x);
            acc += a.read(d12 + drift) + c.read(d13 - drift);
        }
        acc
    });
}
