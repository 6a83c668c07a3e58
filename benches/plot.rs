//! Rendering cost of typical figures: `cargo bench --bench plot`.

use armlock::plot::{Figure, Panel, Series};

fn main() {
    divan::main();
}

fn long_series(n: usize) -> Figure {
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
    let y: Vec<f64> = t
        .iter()
        .enumerate()
        .map(|(i, t)| (t * 0.05).sin() + ((i * 7919) % 1000) as f64 * 1e-4)
        .collect();
    Figure::new("long").panel(Panel::linear("t [s]", "y").series(Series::line("y", &t, &y)))
}

fn asd(traces: usize) -> Figure {
    let f: Vec<f64> = (1..=2000).map(|i| i as f64 * 5e-3).collect();
    let mut p = Panel::loglog("Frequency [Hz]", "ASD [Hz/√Hz]");
    for k in 0..traces {
        let a: Vec<f64> = f.iter().map(|f| (k + 1) as f64 / f).collect();
        let lo: Vec<f64> = a.iter().map(|a| 0.8 * a).collect();
        let hi: Vec<f64> = a.iter().map(|a| 1.25 * a).collect();
        p = p.series(Series::line(format!("trace {k}"), &f, &a).with_band(&lo, &hi));
    }
    Figure::new("ASD").panel(p)
}

/// SVG of a 10^6-point line (min/max decimated).
#[divan::bench(sample_count = 10)]
fn svg_1e6_points(b: divan::Bencher) {
    let fig = long_series(1_000_000);
    b.bench(|| fig.to_svg_string().unwrap().len());
}

/// PNG of a 10^6-point line.
#[divan::bench(sample_count = 10)]
fn png_1e6_points(b: divan::Bencher) {
    let fig = long_series(1_000_000);
    b.bench(|| fig.to_png_bytes().unwrap().len());
}

/// SVG of an ASD with 6 traces of 2000 points and bands.
#[divan::bench(sample_count = 10)]
fn svg_asd_6_traces(b: divan::Bencher) {
    let fig = asd(6);
    b.bench(|| fig.to_svg_string().unwrap().len());
}

/// PNG of the same ASD.
#[divan::bench(sample_count = 10)]
fn png_asd_6_traces(b: divan::Bencher) {
    let fig = asd(6);
    b.bench(|| fig.to_png_bytes().unwrap().len());
}
