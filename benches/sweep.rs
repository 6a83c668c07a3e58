//! Sweep throughput: one grace-fo point's frequency-domain metrics (the sweep's unit of work)
//! with and without the Doppler pulling, and a point with its override applied.
//! `cargo bench --bench sweep`; the issue asks for >= 200 points per second per core, i.e. a
//! median below 5 ms for `point_with_override`.

use armlock::design::Design;
use armlock::study::metrics::{design_metrics, MetricSettings};

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 30)]
fn metrics_no_pulling(b: divan::Bencher) {
    let d = Design::load("grace-fo").unwrap();
    let s = MetricSettings::without_pulling();
    b.bench(|| design_metrics(divan::black_box(&d), &s));
}

#[divan::bench(sample_count = 30)]
fn point_with_override(b: divan::Bencher) {
    let d = Design::load("grace-fo").unwrap();
    let s = MetricSettings::with_shipped_day().unwrap();
    let o = vec![("stages.G0.k".to_string(), "4.5".to_string())];
    b.bench(|| {
        let p = d.with_overrides(divan::black_box(&o)).unwrap();
        design_metrics(&p, &s)
    });
}

#[divan::bench(sample_count = 10)]
fn unstable_point_table2(b: divan::Bencher) {
    let d = Design::load("table2").unwrap();
    let s = MetricSettings::with_shipped_day().unwrap();
    b.bench(|| design_metrics(divan::black_box(&d), &s));
}
