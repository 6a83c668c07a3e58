//! The shipped Doppler day through the economized model: the series input is read exactly,
//! a run longer than the data is refused, and the lock transient at 1400 s into the day is
//! of the size docs/model.md section 4 reports (about 80 MHz).

use crate::common::sim::*;
use armlock::link::doppler::shipped_day;
use armlock::sim::sink::{ch, Control, Frame, FrameSink, Outcome};
use armlock::sim::{DopplerInput, Model, Simulation, Sources};
use std::sync::Arc;

struct Watch {
    fs: f64,
    n: u64,
    peak: f64,
    peak_t: f64,
    dop: Vec<(f64, f64)>,
}

impl Watch {
    fn new(fs: f64) -> Self {
        Watch {
            fs,
            n: 0,
            peak: 0.0,
            peak_t: 0.0,
            dop: vec![],
        }
    }
}

impl FrameSink for Watch {
    fn push(&mut self, f: &Frame) -> armlock::Result<()> {
        if f[ch::MASTER].abs() > self.peak {
            self.peak = f[ch::MASTER].abs();
            self.peak_t = self.n as f64 / self.fs;
        }
        if self.n.is_multiple_of(400_037) {
            self.dop.push((self.n as f64 / self.fs, f[ch::DOPPLER]));
        }
        self.n += 1;
        Ok(())
    }
}

#[test]
fn shipped_day_lock_transient_and_series_input() {
    let series = Arc::new(shipped_day().unwrap());
    let start = 1400.0;
    let mut cfg = preset("grace-fo", Model::Econ, 600.0);
    cfg.sources = Sources::NONE;
    cfg.doppler = DopplerInput::Series {
        series: series.clone(),
        start_s: start,
    };
    let mut w = Watch::new(cfg.sample_rate_hz);
    let out = Simulation::new(&cfg)
        .unwrap()
        .run(1, &mut w, Control::default())
        .unwrap();
    assert_eq!(out, Outcome::Completed);
    for &(t, d) in &w.dop {
        let want = 2.0 * series.one_way_at(start + t).unwrap();
        assert!(
            (d - want).abs() < 1e-6 * want.abs().max(1.0),
            "t {t}: {d} vs {want}"
        );
    }
    println!(
        "lock transient: peak |master| {:.1} MHz at t = {:.1} s",
        w.peak / 1e6,
        w.peak_t
    );
    // docs/model.md: "about 80 MHz, the paper's figure, when locking about 1400 s into the day".
    assert!((60e6..100e6).contains(&w.peak), "peak {} MHz", w.peak / 1e6);
    // The transient depends on the Doppler rate at the lock: docs/model.md saw 40 to 270 MHz
    // across one orbit (about 5650 s).
    let mut peaks = vec![];
    for k in 0..6 {
        let s0 = 950.0 * k as f64;
        cfg.doppler = DopplerInput::Series {
            series: series.clone(),
            start_s: s0,
        };
        let mut w = Watch::new(cfg.sample_rate_hz);
        Simulation::new(&cfg)
            .unwrap()
            .run(1, &mut w, Control::default())
            .unwrap();
        peaks.push((s0, w.peak / 1e6));
    }
    println!("lock transient vs start time (s, MHz): {peaks:.1?}");
    assert!(
        peaks.iter().all(|p| (30.0..300.0).contains(&p.1)),
        "{peaks:?}"
    );
    let (lo, hi) = peaks
        .iter()
        .fold((f64::MAX, 0.0f64), |a, p| (a.0.min(p.1), a.1.max(p.1)));
    assert!(
        hi > 2.0 * lo,
        "the transient should depend strongly on the start: {peaks:?}"
    );
    // Longer than the data: refused, not wrapped.
    cfg.duration_s = series.duration();
    assert!(Simulation::new(&cfg).is_err());
}
