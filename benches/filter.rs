//! Filter and noise benchmarks (divan). Run with `cargo bench --bench filter`.
//! Each benchmark processes a block; divide the reported time by the block length (the
//! `items` throughput line shows it directly).

use armlock::design::Design;
use armlock::filter::{Decimator, DigitalFilter, Method};
use armlock::lti::Lti;
use armlock::noise::{gaussian, stream_rng, PowerLawNoise};
use divan::counter::ItemsCount;
use divan::{black_box, Bencher};

const BLOCK: usize = 100_000;

/// A stage of the `grace-fo` preset (the same file `armlock` reads).
fn stage(name: &str) -> Lti {
    Design::preset("grace-fo")
        .and_then(|d| d.stage_lti(name))
        .expect("grace-fo stage")
}

/// The grace-fo master controller `G0 G1^2 (G2 + G3) G4 G5^2`.
fn master() -> Lti {
    Design::preset("grace-fo").expect("preset").controller_lti()
}

/// `BLOCK` steps of `sys` driven by a sine.
fn step_bench(b: Bencher, sys: DigitalFilter) {
    let input: Vec<f64> = (0..BLOCK).map(|i| (i as f64 * 0.01).sin()).collect();
    let mut st = sys.state();
    b.counter(ItemsCount::new(BLOCK)).bench_local(|| {
        let mut acc = 0.0;
        for &u in &input {
            acc += sys.step(&mut st, u);
        }
        black_box(acc)
    });
}

fn main() {
    divan::main();
}

/// grace-fo master controller, one `step` per sample at 100 kHz.
#[divan::bench]
fn master_controller_step(b: Bencher) {
    step_bench(
        b,
        DigitalFilter::from_lti(&master(), 100e3, Method::Bilinear).unwrap(),
    );
}

/// The economized controller (no stage 3: seven first-order sections), one `step` per
/// sample at 4 kHz, as the economized model steps it.
#[divan::bench]
fn econ_controller_step(b: Bencher) {
    let lti = Design::preset("grace-fo")
        .and_then(|d| d.economized_controller_lti())
        .expect("economized controller");
    step_bench(
        b,
        DigitalFilter::from_lti(&lti, 4e3, Method::Bilinear).unwrap(),
    );
}

/// `free_output` then `step` (what a model solving an algebraic loop does).
#[divan::bench]
fn master_controller_free_output_and_step(b: Bencher) {
    let sys = DigitalFilter::from_lti(&master(), 100e3, Method::Bilinear).unwrap();
    let input: Vec<f64> = (0..BLOCK).map(|i| (i as f64 * 0.01).sin()).collect();
    let mut st = sys.state();
    let d = sys.feedthrough();
    b.counter(ItemsCount::new(BLOCK)).bench_local(|| {
        let mut acc = 0.0;
        for &u in &input {
            let f = sys.free_output(&st);
            acc += d * u + f;
            acc += sys.step(&mut st, u);
        }
        black_box(acc)
    });
}

/// 8 channels 100 kHz -> 10 Hz, one `push` per input frame.
#[divan::bench]
fn decimator_8ch_100k_to_10(b: Bencher) {
    per_frame_bench(b, 100e3);
}

/// 8 channels 4 kHz -> 10 Hz (the economized model's saving path), one `push` per input frame.
#[divan::bench]
fn decimator_8ch_4k_to_10(b: Bencher) {
    per_frame_bench(b, 4e3);
}

fn per_frame_bench(b: Bencher, fs_in: f64) {
    let dec = Decimator::new(fs_in, 10.0).unwrap();
    let mut st = dec.state(8);
    let frames = frames();
    b.counter(ItemsCount::new(BLOCK)).bench_local(|| {
        let mut acc = 0.0;
        for f in &frames {
            if let Some(y) = dec.push(&mut st, f) {
                acc += y[0];
            }
        }
        black_box(acc)
    });
}

/// 8 channels 4 kHz -> 10 Hz through `push_block8` in blocks of 400 frames (what the
/// simulation's writer does).
#[divan::bench]
fn decimator_8ch_4k_to_10_blocks(b: Bencher) {
    block_bench(b, 4e3, 400);
}

/// 8 channels 100 kHz -> 10 Hz through `push_block8` in blocks of 500 frames.
#[divan::bench]
fn decimator_8ch_100k_to_10_blocks(b: Bencher) {
    block_bench(b, 100e3, 500);
}

/// `BLOCK` frames of eight different channels.
fn frames() -> Vec<[f64; 8]> {
    (0..BLOCK)
        .map(|i| {
            let x = i as f64;
            [x, x.sin(), x.cos(), 1.0, -x, 0.5 * x, (0.1 * x).sin(), 2.0]
        })
        .collect()
}

fn block_bench(b: Bencher, fs_in: f64, block: usize) {
    let dec = Decimator::new(fs_in, 10.0).unwrap();
    let mut st = dec.state(8);
    let frames = frames();
    b.counter(ItemsCount::new(BLOCK)).bench_local(|| {
        let mut acc = 0.0;
        for c in frames.chunks(block) {
            dec.push_block8(&mut st, c, |_, y| acc += y[0]);
        }
        black_box(acc)
    });
}

/// One sample of the free-running laser noise (random walk of frequency) at 100 kHz.
#[divan::bench]
fn power_law_noise_sample(b: Bencher) {
    let src = PowerLawNoise::new(40e3, -1, 100e3).unwrap();
    let mut st = src.state(stream_rng(1, 0));
    b.counter(ItemsCount::new(BLOCK)).bench_local(|| {
        let mut acc = 0.0;
        for _ in 0..BLOCK {
            acc += src.sample(&mut st);
        }
        black_box(acc)
    });
}

/// One standard normal draw (Xoshiro256++ + Ziggurat).
#[divan::bench]
fn gaussian_draw(b: Bencher) {
    let mut rng = stream_rng(1, 0);
    b.counter(ItemsCount::new(BLOCK)).bench_local(|| {
        let mut acc = 0.0;
        for _ in 0..BLOCK {
            acc += gaussian(&mut rng);
        }
        black_box(acc)
    });
}

/// Diagnostics: the master controller's series part alone (6 first-order sections).
#[divan::bench]
fn master_series_part_step(b: Bencher) {
    let g1 = stage("G1");
    let g5 = stage("G5");
    let lti = Lti::Product(vec![
        stage("G0"),
        g1.clone(),
        g1,
        stage("G4"),
        g5.clone(),
        g5,
    ]);
    step_bench(
        b,
        DigitalFilter::from_lti(&lti, 100e3, Method::Bilinear).unwrap(),
    );
}

/// Diagnostics: the master controller's parallel bank alone (stages 2 + 3, 10 branches).
#[divan::bench]
fn master_bank_step(b: Bencher) {
    let lti = Lti::Sum(vec![stage("G2"), stage("G3")]);
    step_bench(
        b,
        DigitalFilter::from_lti(&lti, 100e3, Method::Bilinear).unwrap(),
    );
}

/// Diagnostics: `free_output` alone (a dot product with the 16 states).
#[divan::bench]
fn master_controller_free_output(b: Bencher) {
    let sys = DigitalFilter::from_lti(&master(), 100e3, Method::Bilinear).unwrap();
    let mut st = sys.state();
    for i in 0..1000 {
        sys.step(&mut st, (i as f64).sin());
    }
    b.counter(ItemsCount::new(BLOCK)).bench_local(|| {
        let mut acc = 0.0;
        for _ in 0..BLOCK {
            acc += sys.free_output(black_box(&st));
        }
        black_box(acc)
    });
}
