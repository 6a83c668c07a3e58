//! Cost of the output path per frame (8 channels): `RunWriter` at full rate and decimated
//! to 10 Hz, including the final packing into `run.npz`. `cargo bench --bench output`.

use armlock::sim::output::{Decimate, Downsample, FullRate, RunInfo, RunWriter, WriterOptions};
use armlock::sim::sink::{FrameSink, Outcome, NCHAN};
use divan::counter::ItemsCount;
use divan::{black_box, Bencher};

const N: u64 = 1_000_000;

fn main() {
    divan::main();
}

fn info(fs: f64) -> RunInfo {
    RunInfo {
        model: "bench".into(),
        sample_rate_hz: fs,
        duration_requested_s: N as f64 / fs,
        ..Default::default()
    }
}

/// Pushes `N` frames into a fresh writer and finishes it (packing `run.npz`).
fn write_run<D: Downsample>(fs: f64, down: D) {
    let dir = tempfile::tempdir().unwrap();
    let mut w = RunWriter::create(dir.path(), info(fs), down, WriterOptions::default()).unwrap();
    let mut f = [0.0; NCHAN];
    for k in 0..N {
        let x = black_box(k as f64);
        for (i, v) in f.iter_mut().enumerate() {
            *v = x + i as f64;
        }
        w.push(&f).unwrap();
    }
    black_box(w.finish(&Ok(Outcome::Completed)).unwrap());
}

/// Baseline: the frame generation alone.
#[divan::bench(sample_count = 5, sample_size = 1)]
fn frames_only(b: Bencher) {
    b.counter(ItemsCount::new(N)).bench(|| {
        let mut f = [0.0; NCHAN];
        let mut acc = 0.0;
        for k in 0..N {
            let x = black_box(k as f64);
            for (i, v) in f.iter_mut().enumerate() {
                *v = x + i as f64;
            }
            acc += black_box(&f)[3];
        }
        acc
    });
}

/// Every sample saved (72 MB of columns, then copied into run.npz).
#[divan::bench(sample_count = 5, sample_size = 1)]
fn full_rate_4khz(b: Bencher) {
    b.counter(ItemsCount::new(N))
        .bench(|| write_run(4e3, FullRate));
}

/// Econ: 4 kHz decimated to 10 Hz.
#[divan::bench(sample_count = 5, sample_size = 1)]
fn decimated_4khz_to_10hz(b: Bencher) {
    b.counter(ItemsCount::new(N))
        .bench(|| write_run(4e3, Decimate::new(4e3, 10.0).unwrap()));
}

/// Hifi: 100 kHz decimated to 10 Hz.
#[divan::bench(sample_count = 5, sample_size = 1)]
fn decimated_100khz_to_10hz(b: Bencher) {
    b.counter(ItemsCount::new(N))
        .bench(|| write_run(1e5, Decimate::new(1e5, 10.0).unwrap()));
}

/// Full rate without the final packing (columns only): the packing's share is the rest.
#[divan::bench(sample_count = 5, sample_size = 1)]
fn full_rate_columns_only(b: Bencher) {
    b.counter(ItemsCount::new(N)).bench(|| {
        let dir = tempfile::tempdir().unwrap();
        let mut w =
            RunWriter::create(dir.path(), info(4e3), FullRate, WriterOptions::default()).unwrap();
        let mut f = [0.0; NCHAN];
        for k in 0..N {
            let x = black_box(k as f64);
            for (i, v) in f.iter_mut().enumerate() {
                *v = x + i as f64;
            }
            w.push(&f).unwrap();
        }
        w.checkpoint().unwrap();
    });
}
/// The 4 kHz -> 10 Hz decimator alone (the filter's cost within `decimated_4khz_to_10hz`).
#[divan::bench(sample_count = 5, sample_size = 1)]
fn decimator_alone_4khz_to_10hz(b: Bencher) {
    b.counter(ItemsCount::new(N)).bench(|| {
        let mut d = Decimate::new(4e3, 10.0).unwrap();
        let mut f = [0.0; NCHAN];
        let mut acc = 0.0;
        for k in 0..N {
            let x = black_box(k as f64);
            for (i, v) in f.iter_mut().enumerate() {
                *v = x + i as f64;
            }
            if let Some(y) = d.push(&f) {
                acc += y[0];
            }
        }
        acc
    });
}
