//! Benchmarks (divan). Run with `cargo bench --bench sim`.
//!
//! Throughput of the two models on the `grace-fo` design with every noise source on,
//! one core: the model alone (frames consumed by `black_box`) and with the 8-channel
//! anti-alias decimation to 10 Hz and the `.npy`/`.npz` writer of `armlock simulate`
//! (`RunWriter<Decimate>` into a temporary directory: the path of the paper's long runs).

use armlock::design::Design;
use armlock::sim::output::{Decimate, RunInfo, RunWriter, WriterOptions};
use armlock::sim::sink::{Control, Frame, FrameSink, Outcome};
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

fn sim(model: Model, duration_s: f64) -> Simulation {
    let d = Design::preset("grace-fo").unwrap();
    Simulation::new(&SimConfig::from_design(&d, model, duration_s, 1).unwrap()).unwrap()
}

/// The paper's shortest hifi run (10 s): long enough that the writer's fixed costs (files
/// created, `run.npz` packed) do not dominate, as they did with 2 s.
const HIFI_S: f64 = 10.0;
/// The paper's economized run (10 ks, 4e7 samples); with 500 s the writer's fixed costs
/// took about 4 % off the rate.
const ECON_S: f64 = 10_000.0;

#[divan::bench(sample_count = 10)]
fn hifi_model(b: Bencher) {
    model_alone(b, Model::Hifi, HIFI_S);
}

#[divan::bench(sample_count = 10)]
fn hifi_written_10hz(b: Bencher) {
    written_10hz(b, Model::Hifi, HIFI_S);
}

#[divan::bench(sample_count = 10)]
fn econ_model(b: Bencher) {
    model_alone(b, Model::Econ, ECON_S);
}

#[divan::bench(sample_count = 10)]
fn econ_written_10hz(b: Bencher) {
    written_10hz(b, Model::Econ, ECON_S);
}

/// The model alone: frames go to `black_box`.
fn model_alone(b: Bencher, model: Model, duration_s: f64) {
    let s = sim(model, duration_s);
    b.counter(ItemsCount::new(s.config().samples()))
        .bench(|| s.run(1, &mut Discard, Control::default()).unwrap());
}

/// What `armlock simulate --save-rate 10` runs: the model into a `RunWriter<Decimate>`.
fn written_10hz(b: Bencher, model: Model, duration_s: f64) {
    let s = sim(model, duration_s);
    let fs = s.config().sample_rate_hz;
    let dir = tempfile::tempdir().unwrap();
    b.counter(ItemsCount::new(s.config().samples())).bench(|| {
        let info = RunInfo {
            model: "bench".into(),
            sample_rate_hz: fs,
            duration_requested_s: s.config().duration_s,
            ..Default::default()
        };
        let down = Decimate::new(fs, 10.0).unwrap();
        let mut w = RunWriter::create(dir.path(), info, down, WriterOptions::default()).unwrap();
        let r = s.run(1, &mut w, Control::default());
        assert_eq!(r.as_ref().ok(), Some(&Outcome::Completed));
        w.finish(&r).unwrap()
    });
}
