//! Deterministic checks of the high-fidelity model's structure: the link delay, the
//! repeater's tracking response, the repeater loop's digital crossing, reproducibility,
//! the guard rail and bad input.

use crate::common::sim::*;
use armlock::link::DopplerSeries;
use armlock::sim::sink::{ch, Control, Outcome, VecSink};
use armlock::sim::{DopplerInput, Model, SimConfig, Simulation, Sources};
use num_complex::Complex64;
use std::f64::consts::PI;

/// grace-fo hifi, master loop open, noise off: the Doppler is the only input.
fn open_quiet(duration_s: f64, doppler: DopplerInput) -> SimConfig {
    let mut cfg = preset("grace-fo", Model::Hifi, duration_s);
    cfg.lock_time_s = f64::INFINITY;
    cfg.sources = Sources::NONE;
    cfg.doppler = doppler;
    cfg
}

#[test]
fn a_step_through_the_link_arrives_after_exactly_the_delay() {
    // A Doppler step at t = 0 (the link is empty before): the master's incoming light is
    // D(t) + nu_r(t - 90 samples), so its beat note is exactly -D until sample 90, and
    // the repeater's answer shows up at sample 90, not 89 or 91.
    let d0 = 1e6;
    let cfg = open_quiet(
        0.01,
        DopplerInput::Analytic {
            offset_hz: d0,
            amplitude_hz: 0.0,
            period_s: 1.0,
            phase_rad: 0.0,
        },
    );
    assert_eq!(cfg.delay_samples().unwrap(), 90);
    let mut sink = VecSink::default();
    let out = Simulation::new(&cfg)
        .unwrap()
        .run(0, &mut sink, Control::default())
        .unwrap();
    assert_eq!(out, Outcome::Completed);
    let beat = sink.channel(ch::BEAT_MASTER);
    let rep = sink.channel(ch::REPEATER);
    let dop = sink.channel(ch::DOPPLER);
    for n in 0..90 {
        assert_eq!(beat[n], -d0, "n = {n}");
        assert_eq!(dop[n], d0, "round trip before the first delay");
    }
    assert_eq!(dop[90], 2.0 * d0);
    for n in 90..400 {
        assert_eq!(beat[n], -d0 - rep[n - 90], "n = {n}");
    }
    assert!(
        rep[0] > 0.1 * d0,
        "the repeater answers at once (direct feed-through)"
    );
    // The master laser never moves (open loop, no noise).
    assert!(sink.channel(ch::MASTER).iter().all(|&x| x == 0.0));
}

#[test]
fn repeater_tracks_its_incoming_light_with_the_discrete_closed_loop() {
    for f0 in [100.0, 1e3, 5e3, 10e3, 25e3] {
        let amp = 1e6;
        let cfg = open_quiet(
            0.02,
            DopplerInput::Analytic {
                offset_hz: 0.0,
                amplitude_hz: amp,
                period_s: 1.0 / f0,
                phase_rad: 0.0,
            },
        );
        let sim = Simulation::new(&cfg).unwrap();
        let dl = sim.discrete_loop();
        let mut sink = VecSink::default();
        sim.run(0, &mut sink, Control::default()).unwrap();
        // Steady state over a whole number of periods, long after the transients.
        let range = 1000..2000;
        let fs = cfg.sample_rate_hz;
        let xd = Complex64::new(0.0, -amp); // amp sin(w n) = Re(-i amp e^{i w n})
        let rep = phasor(&sink.channel(ch::REPEATER)[range.clone()], fs, f0);
        let r = dl.repeater_tracking(f0);
        let rel = |a: Complex64, b: Complex64| (a - b).norm() / b.norm();
        assert!(rel(rep / xd, r) < 1e-9, "f0 {f0}: {} vs {r}", rep / xd);
        // The beat note at the master: -(1 + z^-90 R) D: the 90-sample delay in phase.
        let bm = phasor(&sink.channel(ch::BEAT_MASTER)[range.clone()], fs, f0);
        let z90 = Complex64::from_polar(1.0, -2.0 * PI * f0 * 90.0 / fs);
        let want = -(1.0 + z90 * r);
        assert!(rel(bm / xd, want) < 1e-9, "f0 {f0}: {} vs {want}", bm / xd);
        // beat_repeater = nu_r - D = (R - 1) D.
        let br = phasor(&sink.channel(ch::BEAT_REPEATER)[range], fs, f0);
        assert!(rel(br / xd, r - 1.0) < 1e-8, "f0 {f0}");
    }
}

#[test]
fn repeater_loop_digital_crossing_matches_the_closed_form() {
    // Plain bilinear at fs: 2 pi f_r / s -> (pi f_r / fs) cot(pi f / fs) in magnitude,
    // phase -90 deg exactly; the actuator 1/(1 + s/w_a) -> w_a (1 + q) / ((c + w_a) - (c - w_a) q)
    // with c = 2 fs, q = exp(-i 2 pi f / fs). Solve |A G| = 1 by bisection here.
    let cfg = preset("grace-fo", Model::Hifi, 1.0);
    let fs = cfg.sample_rate_hz;
    let (fr, wa, c) = (35e3, 2.0 * PI * 100e3, 2.0 * fs);
    let lr = |f: f64| {
        let q = Complex64::from_polar(1.0, -2.0 * PI * f / fs);
        let g = Complex64::new(0.0, -(PI * fr / fs) / (PI * f / fs).tan());
        let a = wa * (1.0 + q) / ((c + wa) - (c - wa) * q);
        a * g
    };
    let (mut lo, mut hi) = (1e3, 49e3);
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if lr(m).norm() > 1.0 {
            lo = m
        } else {
            hi = m
        }
    }
    let pm = 180.0 - lr(lo).arg().abs().to_degrees();
    let sim = Simulation::new(&cfg).unwrap();
    let (f, m) = sim.discrete_loop().repeater_crossing().unwrap();
    assert!((f - lo).abs() < 1e-6 * lo, "{f} vs {lo}");
    assert!((m - pm).abs() < 1e-6, "{m} vs {pm}");
    // docs/model.md: "crosses near 26 kHz with about 72 deg margin".
    assert!(
        (25e3..27e3).contains(&f) && (70.0..74.0).contains(&m),
        "{f} Hz {m} deg"
    );
    // An extra sample of delay in this loop makes it unstable (docs/model.md): z^-1 at the
    // crossing costs 360 f / fs = 92 deg > 72 deg.
    assert!(360.0 * f / fs > m);
}

fn run_frames(cfg: &SimConfig, seed: u64) -> Vec<[f64; 8]> {
    let mut sink = VecSink::default();
    Simulation::new(cfg)
        .unwrap()
        .run(seed, &mut sink, Control::default())
        .unwrap();
    sink.frames
}

#[test]
fn same_seed_same_frames_bit_for_bit_and_seeds_differ() {
    for model in [Model::Hifi, Model::Econ] {
        let mut cfg = preset("grace-fo", model, 0.2);
        cfg.doppler = DopplerInput::Analytic {
            offset_hz: 3e5,
            amplitude_hz: 1e6,
            period_s: 0.05,
            phase_rad: 0.3,
        };
        let a = run_frames(&cfg, 42);
        let b = run_frames(&cfg, 42);
        let c = run_frames(&cfg, 43);
        let bits =
            |v: &[[f64; 8]]| -> Vec<u64> { v.iter().flatten().map(|x| x.to_bits()).collect() };
        assert_eq!(bits(&a), bits(&b), "{model:?}");
        let differ = a
            .iter()
            .zip(&c)
            .filter(|(x, y)| x[ch::MASTER_FREE] != y[ch::MASTER_FREE])
            .count();
        assert!(
            differ > a.len() * 9 / 10,
            "{model:?}: seeds 42 and 43 must differ"
        );
        // Each source has its own stream: switching the shot noise off keeps the laser's.
        cfg.sources.master_shot = false;
        let d = run_frames(&cfg, 42);
        assert!(a
            .iter()
            .zip(&d)
            .all(|(x, y)| x[ch::MASTER_FREE] == y[ch::MASTER_FREE]));
        if model == Model::Econ {
            assert!(a
                .iter()
                .all(|f| f[ch::REPEATER].is_nan() && f[ch::BEAT_REPEATER].is_nan()));
        }
    }
}

#[test]
fn guard_rail_stops_at_the_crossing() {
    // A Doppler ramp through the guard (open loop): the repeater follows it and the run
    // stops at the first sample beyond 1 MHz.
    let mut cfg = open_quiet(
        1.0,
        DopplerInput::Analytic {
            offset_hz: 0.0,
            amplitude_hz: 1e9,
            period_s: 100.0,
            phase_rad: 0.0,
        },
    );
    cfg.guard_hz = 1e6;
    let mut sink = VecSink::default();
    let out = Simulation::new(&cfg)
        .unwrap()
        .run(0, &mut sink, Control::default())
        .unwrap();
    let Outcome::Diverged { at_s, value_hz } = out else {
        panic!("{out:?}")
    };
    let n = sink.frames.len();
    assert_eq!(at_s, (n - 1) as f64 / cfg.sample_rate_hz);
    assert!(value_hz.abs() > 1e6);
    assert!(sink.frames[..n - 1]
        .iter()
        .all(|f| f[ch::REPEATER].abs() <= 1e6 && f[ch::MASTER].abs() <= 1e6));
    // D(t) = 1e9 sin(2 pi t / 100) passes 1 MHz at t = 15.9 us * ... ~ 1.6e-5 s.
    let t_cross = (1e-3f64).asin() * 100.0 / (2.0 * PI);
    assert!(
        (at_s - t_cross).abs() < 5.0 / cfg.sample_rate_hz,
        "{at_s} vs {t_cross}"
    );
}

#[test]
fn interrupted_run_stops_at_a_block_boundary() {
    let stop = std::sync::atomic::AtomicBool::new(true);
    let cfg = open_quiet(1.0, DopplerInput::ZERO);
    let mut sink = VecSink::default();
    let out = Simulation::new(&cfg)
        .unwrap()
        .run(
            0,
            &mut sink,
            Control {
                stop: Some(&stop),
                progress: None,
            },
        )
        .unwrap();
    assert_eq!(out, Outcome::Interrupted { at_s: 0.0 });
    assert!(sink.frames.is_empty());
}

#[test]
fn bad_input_is_named() {
    let mut cfg = preset("grace-fo", Model::Hifi, 1.0);
    cfg.tau_s = 1.8e-3 + 3e-6; // 90.15 samples one way
    let e = Simulation::new(&cfg).unwrap_err().to_string();
    assert!(e.contains("tau_s") && e.contains("whole number"), "{e}");
    let mut cfg = preset("grace-fo", Model::Econ, 100.0);
    cfg.doppler = DopplerInput::series(DopplerSeries {
        dt: 10.0,
        one_way_hz: vec![0.0; 5],
        source: "short.csv".into(),
    });
    let e = Simulation::new(&cfg).unwrap_err().to_string();
    assert!(e.contains("short.csv") && e.contains("not a wrap"), "{e}");
    cfg.doppler = DopplerInput::ZERO;
    cfg.duration_s = -1.0;
    let e = Simulation::new(&cfg).unwrap_err().to_string();
    assert!(e.contains("duration_s"), "{e}");
}
