//! Benchmarks (divan). Run with `cargo bench --bench sim`.
//!
//! Throughput of the two models on the `grace-fo` design with every noise source on,
//! one core: the model alone (frames consumed by `black_box`) and with the 8-channel
//! anti-alias decimation to 10 Hz and in-memory output (the path of the paper's long runs).

use armlock::design::Design;
use armlock::filter::{Decimator, DecimatorState};
use armlock::sim::sink::{Control, Frame, FrameSink, NCHAN};
use armlock::sim::{Model, SimConfig, Simulation};
use divan::counter::ItemsCount;
use divan::{black_box, Bencher};

fn main() {
    divan::main();
}

/// Frames go nowhere (measures the model).
struct Discard;
impl FrameSink for Discard {
    #[inline]
    fn push(&mut self, f: &Frame) -> armlock::Result<()> {
        black_box(f);
        Ok(())
    }
}

/// Decimates every channel to 10 Hz and keeps the output in memory.
struct Decimate<'a> {
    dec: &'a Decimator,
    st: DecimatorState,
    out: Vec<f64>,
}
impl FrameSink for Decimate<'_> {
    #[inline]
    fn push(&mut self, f: &Frame) -> armlock::Result<()> {
        if let Some(y) = self.dec.push(&mut self.st, f) {
            self.out.extend_from_slice(y);
        }
        Ok(())
    }
}

fn sim(model: Model, duration_s: f64) -> Simulation {
    let d = Design::preset("grace-fo").unwrap();
    Simulation::new(&SimConfig::from_design(&d, model, duration_s, 1).unwrap()).unwrap()
}

const HIFI_S: f64 = 2.0;
const ECON_S: f64 = 500.0;

#[divan::bench(sample_count = 10)]
fn hifi_model(b: Bencher) {
    let s = sim(Model::Hifi, HIFI_S);
    b.counter(ItemsCount::new(s.config().samples()))
        .bench(|| s.run(1, &mut Discard, Control::default()).unwrap());
}

#[divan::bench(sample_count = 10)]
fn hifi_decimated_10hz(b: Bencher) {
    let s = sim(Model::Hifi, HIFI_S);
    let dec = Decimator::new(s.config().fs, 10.0).unwrap();
    b.counter(ItemsCount::new(s.config().samples())).bench(|| {
        let mut k = Decimate {
            dec: &dec,
            st: dec.state(NCHAN),
            out: Vec::new(),
        };
        s.run(1, &mut k, Control::default()).unwrap();
        k.out
    });
}

#[divan::bench(sample_count = 10)]
fn econ_model(b: Bencher) {
    let s = sim(Model::Econ, ECON_S);
    b.counter(ItemsCount::new(s.config().samples()))
        .bench(|| s.run(1, &mut Discard, Control::default()).unwrap());
}

#[divan::bench(sample_count = 10)]
fn econ_decimated_10hz(b: Bencher) {
    let s = sim(Model::Econ, ECON_S);
    let dec = Decimator::new(s.config().fs, 10.0).unwrap();
    b.counter(ItemsCount::new(s.config().samples())).bench(|| {
        let mut k = Decimate {
            dec: &dec,
            st: dec.state(NCHAN),
            out: Vec::new(),
        };
        s.run(1, &mut k, Control::default()).unwrap();
        k.out
    });
}
