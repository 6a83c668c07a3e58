//! Benchmarks of the LISA frequency-domain analysis (divan). Run with `cargo bench --bench lisa`.
//! Issue 11's target: `armlock analyze --design lisa-mdal` under 10 s and 500 MB.

use armlock::design::Design;
use armlock::response::lisa::{mdal_budget, pulling_responses, MdalNoise};
use armlock::response::orbit_pulling::{orbit_pulling, shipped_orbits, ErrorModel};
use armlock::response::scan::ScanSettings;
use armlock::run::analyze::two_arm;
use armlock::system::System;
use divan::{black_box, Bencher};
use num_complex::Complex64;

fn main() {
    divan::main();
}

fn sys(name: &str) -> System {
    System::from_design(&Design::load(name).unwrap()).unwrap()
}

/// The whole scan analysis of lisa-mdal (every crossing, the exact Nyquist count, gains,
/// budget margins, requirements): what `armlock analyze --design lisa-mdal` computes.
#[divan::bench(sample_count = 3, sample_size = 1)]
fn analyze_lisa_mdal(b: Bencher) {
    let s = sys("lisa-mdal");
    let set = ScanSettings::default();
    b.bench(|| two_arm(black_box(&s), &set, &s.design.requirements, &|_, _| {}).unwrap());
}

/// The eq. 34 budget at one frequency.
#[divan::bench]
fn budget_at_1hz(b: Bencher) {
    let lp = sys("lisa-mdal").two_arm_loop().unwrap();
    let n = MdalNoise::default();
    b.bench(|| mdal_budget(black_box(&lp), &n, black_box(1.0)));
}

/// The pulling responses `(Y_+, Y_-)` at one frequency.
#[divan::bench]
fn pulling_responses_at_1mhz(b: Bencher) {
    let lp = sys("lisa-mdal").two_arm_loop().unwrap();
    let s = Complex64::new(0.0, 2.0 * std::f64::consts::PI * 1e-3);
    b.bench(|| pulling_responses(black_box(&lp), black_box(s)));
}

/// Steady-state pulling over the shipped two-year orbit series (two FFTs of 5842 points).
#[divan::bench]
fn orbit_pulling_2_5gm(b: Bencher) {
    let lp = sys("lisa-mdal-2.5gm").two_arm_loop().unwrap();
    let o = shipped_orbits().unwrap();
    b.bench(|| orbit_pulling(black_box(&lp), &o, ErrorModel { fraction: 1.0 }).unwrap());
}
