//! `table2` (Table II read literally) is closed-loop unstable: a complex pair of poles near
//! 1.6 mHz grows with an e-folding time of roughly 440 s (docs/model.md section 2). A 10 ks
//! economized run must grow at that rate and be stopped by the guard rail; `grace-fo`
//! stays bounded.

use crate::common::sim::*;
use armlock::sim::sink::{ch, Control, Frame, FrameSink, Outcome};
use armlock::sim::{Model, SimConfig, Simulation};
use num_complex::Complex64;

/// The system's stability warning for the preset's economized model.
fn warning(name: &str) -> Option<String> {
    let d = armlock::design::Design::preset(name).unwrap();
    let sys = armlock::system::System::from_design(&d).unwrap();
    sys.stability_warning(Model::Econ).unwrap()
}

/// Averages `master` over blocks of `n` samples (a 1 Hz series at 4 kHz), and the largest
/// |master| seen.
struct Boxcar {
    n: usize,
    acc: f64,
    k: usize,
    out: Vec<f64>,
    peak: f64,
}

impl FrameSink for Boxcar {
    fn push(&mut self, f: &Frame) -> armlock::Result<()> {
        self.acc += f[ch::MASTER];
        self.peak = self.peak.max(f[ch::MASTER].abs());
        self.k += 1;
        if self.k == self.n {
            self.out.push(self.acc / self.n as f64);
            self.acc = 0.0;
            self.k = 0;
        }
        Ok(())
    }
}

fn run(cfg: &SimConfig) -> (Outcome, Boxcar) {
    let mut b = Boxcar {
        n: cfg.sample_rate_hz as usize,
        acc: 0.0,
        k: 0,
        out: vec![],
        peak: 0.0,
    };
    let o = Simulation::new(cfg)
        .unwrap()
        .run(cfg.seed, &mut b, Control::default())
        .unwrap();
    (o, b)
}

/// The closed-loop pole of the continuous economized loop `1 + G T_econ = 0` nearest to
/// `s0`, by Newton's method (complex step derivative by central difference).
fn closed_loop_pole(cfg: &SimConfig, s0: Complex64) -> Complex64 {
    let h = |s: Complex64| 1.0 + cfg.controller.eval(s) * cfg.arm.eval(s);
    let mut s = s0;
    for _ in 0..50 {
        let e = 1e-7 * s.norm();
        let d = (h(s + e) - h(s - e)) / (2.0 * e);
        s -= h(s) / d;
    }
    assert!(h(s).norm() < 1e-9, "Newton did not converge: {s}");
    s
}

#[test]
fn table2_grows_as_its_unstable_pole_predicts_and_the_guard_stops_it() {
    let cfg = preset("table2", Model::Econ, 10_000.0);
    assert!(warning("table2").is_some());
    // The seed is docs/model.md's rounded figure; Newton finds the exact root.
    let p = closed_loop_pole(
        &cfg,
        Complex64::new(1.0 / 440.0, 2.0 * std::f64::consts::PI * 1.6e-3),
    );
    assert!(p.re > 0.0);
    let (out, b) = run(&cfg);
    let Outcome::Diverged { at_s, value_hz } = out else {
        panic!("table2 must diverge within 10 ks: {out:?}")
    };
    assert!(value_hz.abs() > cfg.guard_hz && at_s < 10_000.0);
    // Half-period peaks of the 1 Hz series once the mode dominates (> 100 MHz): their
    // log grows at Re(p), their spacing is pi / Im(p).
    let x = &b.out;
    let mut peaks = vec![]; // (t, |x|)
    let mut start = 0;
    for i in 1..x.len() {
        if x[i].signum() != x[i - 1].signum() || i == x.len() - 1 {
            let (j, v) =
                (start..i)
                    .map(|j| (j, x[j].abs()))
                    .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
            if v > 1e8 && i != x.len() - 1 {
                peaks.push((j as f64 + 0.5, v));
            }
            start = i;
        }
    }
    assert!(peaks.len() >= 4, "{peaks:?}");
    let n = peaks.len() as f64;
    let (mt, ml) = (
        peaks.iter().map(|p| p.0).sum::<f64>() / n,
        peaks.iter().map(|p| p.1.ln()).sum::<f64>() / n,
    );
    let slope = peaks
        .iter()
        .map(|p| (p.0 - mt) * (p.1.ln() - ml))
        .sum::<f64>()
        / peaks.iter().map(|p| (p.0 - mt).powi(2)).sum::<f64>();
    let half = (peaks.last().unwrap().0 - peaks[0].0) / (n - 1.0);
    println!(
        "pole {p}: e-folding {:.1} s, period {:.1} s; measured {:.1} s, {:.1} s; diverged at {at_s:.1} s",
        1.0 / p.re,
        2.0 * std::f64::consts::PI / p.im,
        1.0 / slope,
        2.0 * half
    );
    assert!(
        (slope / p.re - 1.0).abs() < 0.05,
        "growth rate {slope} vs {}",
        p.re
    );
    assert!((half * p.im / std::f64::consts::PI - 1.0).abs() < 0.05);
}

#[test]
fn grace_fo_stays_bounded_for_10_ks() {
    let cfg = preset("grace-fo", Model::Econ, 10_000.0);
    assert!(warning("grace-fo").is_none());
    let (out, b) = run(&cfg);
    assert_eq!(out, Outcome::Completed);
    // The locked laser keeps its unsuppressed drift below the 3 mHz AC coupling: the
    // free random walk's standard deviation after 10 ks is 2 pi 40 kHz sqrt(5000 s) = 18 MHz.
    assert!(b.peak < 2e8, "peak {} Hz", b.peak);
}
