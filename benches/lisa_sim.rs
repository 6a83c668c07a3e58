//! LISA time-domain benchmarks (divan). Run with `cargo bench --bench lisa_sim`.
//! The budget of the two-arm model is >= 10 M samples/s on one core; these measure its arm
//! delays alone (two order-31 Lagrange reads per sample over a 16.7 s ring at 100 kHz) and
//! the whole model (`lisa_mdal_two_arm_model`).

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

/// A sink keeping a running sum of the laser (so the frames are not optimised away).
struct Sum(f64);
impl armlock::sim::sink::FrameSink for Sum {
    #[inline]
    fn push(&mut self, f: &armlock::sim::sink::Frame) -> armlock::Result<()> {
        self.0 += f[0];
        Ok(())
    }
}

/// `design` run for `duration_s` by the two-arm model at 100 kHz, every source on, locked,
/// frames into a running sum; the state (and its delay line) made in the timing, as in a
/// run.
fn run_two_arm(b: Bencher, design: &str, duration_s: f64) {
    use armlock::design::Design;
    use armlock::sim::{sink::Control, Model, SimConfig, Simulation};
    let d = Design::preset(design).expect("preset");
    let cfg = SimConfig::from_design(&d, Model::TwoArm, duration_s, 1).expect("config");
    let sim = Simulation::new(&cfg).expect("sim");
    b.counter(ItemsCount::new(cfg.samples() as usize))
        .bench_local(|| {
            let mut s = Sum(0.0);
            let out = sim.run(1, &mut s, Control::default()).expect("run");
            assert_eq!(out, armlock::sim::sink::Outcome::Completed);
            black_box(s.0)
        });
}

/// The whole two-arm model of lisa-mdal-e (the stable MDAL design: a diverging run would stop
/// early and overstate the rate): 30 s (3e6 samples) per iteration. The state's 33 MB delay
/// line is made in every iteration (its page faults took ~37 ms of a ~300 ms iteration on
/// 2026-12-20), and within 30 s the arms read only the line's never-written part.
#[divan::bench(sample_count = 5)]
fn lisa_mdal_two_arm_model(b: Bencher) {
    run_two_arm(b, "lisa-mdal-e", 30.0);
}

/// The run issue 11's target names: lisa-mdal, 1000 s (1e8 samples). Three samples of ~10 s
/// each; the line's page faults are 0.3 % of it, and after 33 s the arms read written memory.
#[divan::bench(sample_count = 3, sample_size = 1)]
fn lisa_mdal_1000_s_run(b: Bencher) {
    run_two_arm(b, "lisa-mdal", 1000.0);
}
