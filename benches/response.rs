//! Benchmarks (divan). Run with `cargo bench --bench response`.

use armlock::design::Design;
use armlock::response::analysis::{analyze_design, analyze_loop, delayed_loop};
use armlock::response::grid::logspace;
use armlock::response::{frequency_grid, nyquist, stability_margins, MarginSettings};
use divan::{black_box, Bencher};

fn main() {
    divan::main();
}

/// All figures of merit of grace-fo's delayed loop: margins, Nyquist, growing-pole search.
#[divan::bench]
fn figures_of_merit_grace_fo(b: Bencher) {
    let lp = delayed_loop(&Design::load("grace-fo").unwrap());
    let s = MarginSettings::default();
    b.bench(|| analyze_loop("delayed", "", black_box(&lp), &s));
}

/// `stability_margins` alone (grid, crossings, extrema).
#[divan::bench]
fn stability_margins_grace_fo(b: Bencher) {
    let lp = delayed_loop(&Design::load("grace-fo").unwrap());
    let s = MarginSettings::default();
    b.bench(|| stability_margins(black_box(&lp), &s));
}

/// The Nyquist walk alone.
#[divan::bench]
fn nyquist_grace_fo(b: Bencher) {
    let lp = delayed_loop(&Design::load("grace-fo").unwrap());
    let s = MarginSettings::default();
    let grid = frequency_grid(&s.grid, &lp.nulls(s.grid.f_max));
    b.bench(|| nyquist(black_box(&lp), &grid));
}

/// Everything `armlock analyze` computes for grace-fo (both loops and the budget), no I/O.
#[divan::bench]
fn analyze_design_grace_fo(b: Bencher) {
    let d = Design::load("grace-fo").unwrap();
    let s = MarginSettings::default();
    b.bench(|| analyze_design(black_box(&d), &s));
}

/// 10k-point response evaluation (G, T, L, 1/(1+L), G/(1+L)).
#[divan::bench]
fn response_10k_points(b: Bencher) {
    let lp = delayed_loop(&Design::load("grace-fo").unwrap());
    let f = logspace(1e-5, 1e5, 1000);
    assert!(f.len() >= 10_000);
    let f = &f[..10_000];
    b.bench(|| lp.bode(black_box(f)));
}
