//! Spectral checks: open-loop noise sources against their specification, the closed loop
//! against the discrete loop's suppression and the noise budget, hifi against econ.
//!
//! Statistics. A Welch estimate averaged over `K` segments (Hann, 50 % overlap) and `M`
//! adjacent bins has a relative standard deviation of at most `1/sqrt(K M / 2)` (the
//! factor 2 covers the correlation of overlapping segments and of adjacent Hann bins,
//! conservatively); noise tests allow 5 such sigmas plus the discretisation's known
//! departure from the power law near Nyquist.
//!
//! Ratio tests: the locked and free series are the *same* realisation, the locked one a
//! linear filtering of the free one (from zero initial states), so the ratio of their
//! segment spectra is |1/(1+L)|^2 up to two deterministic effects that fall as
//! `f T_seg` grows: the window's smoothing of 1/(1+L) and the loop's transient from the
//! state at a segment's start. It does not scatter like a single spectrum; the 1 dB
//! tolerance is loose for `f T_seg >= 5` (we see < 0.3 dB there) and tight against any
//! structural error (a wrong sign, delay or section gives many dB). Both series are first
//! differenced (the same filter on both: it cancels in the ratio) to flatten the random
//! walk's spectrum.

use crate::common::sim::*;
use armlock::sim::sink::{ch, Control, Outcome};
use armlock::sim::{Model, Simulation, Sources};
use std::f64::consts::PI;

/// Runs `cfg` and keeps the listed channels.
fn run(cfg: &armlock::sim::SimConfig, chans: &[usize]) -> (Simulation, Vec<Vec<f64>>) {
    let sim = Simulation::new(cfg).unwrap();
    let mut k = Keep::new(chans);
    assert_eq!(
        sim.run(cfg.seed, &mut k, Control::default()).unwrap(),
        Outcome::Completed
    );
    (sim, k.data)
}

/// Checks `psd` against `want(f)` in bands between `lo` and `hi`.
#[allow(clippy::too_many_arguments)]
fn check_noise(
    name: &str,
    f: &[f64],
    psd: &[f64],
    k: usize,
    fs: f64,
    lo: f64,
    hi: f64,
    want: &dyn Fn(f64) -> f64,
) {
    for (a, b) in bands(lo, hi, 5) {
        // The lowest bins of a segment carry the mean removal's leakage: skip them.
        let idx: Vec<usize> = bins(f, a, b).into_iter().filter(|&i| i >= 3).collect();
        assert!(!idx.is_empty());
        let m = idx.len();
        let got: f64 = idx.iter().map(|&i| psd[i]).sum::<f64>() / m as f64;
        let exp: f64 = idx.iter().map(|&i| want(f[i]).powi(2)).sum::<f64>() / m as f64;
        let sigma = 1.0 / ((k * m) as f64 / 2.0).sqrt();
        let x = PI * b / fs;
        let tol = 5.0 * sigma + x * x;
        let r = got / exp;
        assert!(
            (r - 1.0).abs() < tol,
            "{name}: {a:.3}-{b:.3} Hz: PSD ratio {r:.4}, tol {tol:.4}"
        );
    }
}

#[test]
fn open_loop_sources_match_their_specification_over_four_decades() {
    // hifi, 30 s, master loop open: each channel isolates one source.
    let mut cfg = preset("grace-fo", Model::Hifi, 30.0);
    cfg.lock_time_s = f64::INFINITY;
    let (laser, shot) = (cfg.laser_noise, cfg.shot_noise);
    let fs = cfg.sample_rate_hz;
    let nseg = 3 * fs as usize; // 3 s segments, 19 averages, bins from 1 Hz
                                // The master laser's free noise (40 kHz/rtHz at 1 Hz, 1/f) and, with only the master
                                // shot noise on and the loop open, the master beat note is that shot noise alone.
    cfg.sources = Sources {
        master_laser: true,
        master_shot: true,
        ..Sources::NONE
    };
    let (_, d) = run(&cfg, &[ch::MASTER_FREE]);
    let (f, p, k) = welch(&d[0], fs, nseg, Window::Hann);
    check_noise("master laser", &f, &p, k, fs, 1.0, 1e4, &|f| laser.asd(f));
    cfg.sources = Sources {
        master_shot: true,
        ..Sources::NONE
    };
    let (_, d) = run(&cfg, &[ch::BEAT_MASTER]);
    let (f, p, k) = welch(&d[0], fs, nseg, Window::Hann);
    check_noise("master shot", &f, &p, k, fs, 1.0, 1e4, &|f| shot.asd(f));
    // The repeater's sources are seen through its own loop: laser |1/(1+L_r)|, shot
    // (beat_repeater) |1/(1+L_r)| as well.
    cfg.sources = Sources {
        repeater_laser: true,
        ..Sources::NONE
    };
    let (sim, d) = run(&cfg, &[ch::REPEATER]);
    let dl = sim.discrete_loop();
    let s = |f: f64| (1.0 / (1.0 + dl.repeater_open_loop(f))).norm();
    let (f, p, k) = welch(&d[0], fs, nseg, Window::Hann);
    check_noise("repeater laser (residual)", &f, &p, k, fs, 1.0, 1e4, &|f| {
        laser.asd(f) * s(f)
    });
    // The residual is white at about 40 kHz / 35 kHz = 1.1 Hz/rtHz (docs/model.md section 3).
    assert!((s(10.0) * laser.asd(10.0) - 40.0 / 35.0).abs() < 0.01);
    cfg.sources = Sources {
        repeater_shot: true,
        ..Sources::NONE
    };
    let (_, d) = run(&cfg, &[ch::BEAT_REPEATER]);
    let (f, p, k) = welch(&d[0], fs, nseg, Window::Hann);
    check_noise("repeater shot", &f, &p, k, fs, 1.0, 1e4, &|f| {
        shot.asd(f) * s(f)
    });
    // econ: the laser from 0.1 Hz (1000 s at 4 kHz, 30 s segments).
    let mut cfg = preset("grace-fo", Model::Econ, 1000.0);
    cfg.lock_time_s = f64::INFINITY;
    cfg.sources = Sources::MASTER_LASER;
    let (_, d) = run(&cfg, &[ch::MASTER_FREE]);
    let (f, p, k) = welch(
        &d[0],
        cfg.sample_rate_hz,
        30 * cfg.sample_rate_hz as usize,
        Window::Hann,
    );
    check_noise(
        "econ master laser",
        &f,
        &p,
        k,
        cfg.sample_rate_hz,
        0.1,
        1e3,
        &|f| laser.asd(f),
    );
}

/// Max deviation (dB) of the band-averaged locked/free PSD ratio from the discrete
/// `|1/(1+L)|^2` over `lo..hi`.
///
/// `save_hz`: analyse the series after the anti-alias decimator at that rate (the same
/// filter on both series, so it cancels in the ratio); `None`: at the model's rate.
fn ratio_deviation(
    model: Model,
    duration_s: f64,
    seg_s: f64,
    lo: f64,
    hi: f64,
    save_hz: Option<f64>,
) -> Vec<(f64, f64, f64)> {
    let mut cfg = preset("grace-fo", model, duration_s);
    cfg.sources = Sources::MASTER_LASER;
    let chans = [ch::MASTER, ch::MASTER_FREE];
    let (sim, d, fs) = match save_hz {
        None => {
            let (sim, d) = run(&cfg, &chans);
            (sim, d, cfg.sample_rate_hz)
        }
        Some(fs_out) => {
            let sim = Simulation::new(&cfg).unwrap();
            let mut k = KeepDecimated::new(&chans, cfg.sample_rate_hz, fs_out);
            assert_eq!(
                sim.run(cfg.seed, &mut k, Control::default()).unwrap(),
                Outcome::Completed
            );
            (sim, k.keep.data, fs_out)
        }
    };
    let dl = sim.discrete_loop();
    let nseg = (seg_s * fs) as usize;
    let (f, pm, _) = welch(&diff(&d[0]), fs, nseg, Window::Hann);
    let (_, pf, _) = welch(&diff(&d[1]), fs, nseg, Window::Hann);
    bands(lo, hi, 10)
        .into_iter()
        .map(|(a, b)| {
            let idx = bins(&f, a, b);
            let num: f64 = idx.iter().map(|&i| pm[i]).sum();
            let den: f64 = idx.iter().map(|&i| pf[i]).sum();
            let want: f64 = idx
                .iter()
                .map(|&i| dl.closed_loop(f[i]).norm_sqr() * pf[i])
                .sum();
            let fc = (a * b).sqrt();
            (fc, 10.0 * (num / den).log10(), 10.0 * (want / den).log10())
        })
        .collect()
}

#[test]
fn closed_loop_suppression_matches_the_discrete_loop_within_1_db() {
    // hifi 10 s: 2 s segments, from 3 Hz (f T_seg >= 6) to 10 kHz.
    for (fc, got, want) in ratio_deviation(Model::Hifi, 10.0, 2.0, 3.0, 1e4, None) {
        assert!(
            (got - want).abs() < 1.0,
            "hifi {fc:.2} Hz: {got:.2} dB vs {want:.2} dB"
        );
    }
    // hifi 400 s (4e7 samples) decimated to 100 Hz: 60 s segments, from 0.1 Hz to 3 Hz,
    // so that the hifi model is checked over the whole 0.1 Hz - 10 kHz span.
    for (fc, got, want) in ratio_deviation(Model::Hifi, 400.0, 60.0, 0.1, 3.0, Some(100.0)) {
        assert!(
            (got - want).abs() < 1.0,
            "hifi {fc:.2} Hz: {got:.2} dB vs {want:.2} dB"
        );
    }
    // econ 1000 s: 100 s segments, from 0.1 Hz to 1 kHz.
    for (fc, got, want) in ratio_deviation(Model::Econ, 1000.0, 100.0, 0.1, 1e3, None) {
        assert!(
            (got - want).abs() < 1.0,
            "econ {fc:.2} Hz: {got:.2} dB vs {want:.2} dB"
        );
    }
}

#[test]
fn the_two_models_agree_below_10_hz_to_the_stage_3_level() {
    // docs/model.md section 4: dropping stage 3 changes the loop by up to about 0.7 dB below
    // 10 Hz. Checked on the discrete loops both models realise (the simulations match
    // those to < 1 dB above), 0.1 to 10 Hz.
    let h = Simulation::new(&preset("grace-fo", Model::Hifi, 1.0)).unwrap();
    let e = Simulation::new(&preset("grace-fo", Model::Econ, 1.0)).unwrap();
    let (hl, el) = (h.discrete_loop(), e.discrete_loop());
    let mut worst: f64 = 0.0;
    for f in armlock::response::grid::logspace(0.1, 10.0, 50) {
        let d = db(hl.closed_loop(f).norm()) - db(el.closed_loop(f).norm());
        worst = worst.max(d.abs());
    }
    assert!(
        (0.4..1.0).contains(&worst),
        "max |difference| {worst:.2} dB, docs/model.md: about 0.7"
    );
}

#[test]
fn hifi_locked_noise_matches_the_budget_and_the_repeater_dominates_near_2_hz() {
    let cfg = preset("grace-fo", Model::Hifi, 10.0);
    let (laser, shot) = (cfg.laser_noise, cfg.shot_noise);
    let (sim, d) = run(&cfg, &[ch::MASTER]);
    let dl = sim.discrete_loop();
    let budget = |f: f64| {
        let p = dl.paths(f);
        let l2 = laser.asd(f).powi(2);
        let s2 = shot.asd(f).powi(2);
        (p.master_laser.norm_sqr() * l2
            + p.repeater_laser.norm_sqr() * l2
            + (p.master_shot.norm_sqr() + p.repeater_shot.norm_sqr()) * s2)
            .sqrt()
    };
    // The repeater's residual dominates near 1 to 3 Hz (docs/model.md section 3).
    for f in [1.0, 1.5, 2.0, 3.0] {
        let p = dl.paths(f);
        assert!(p.repeater_laser.norm() > p.master_laser.norm(), "{f} Hz");
    }
    // The locked master's spectrum (not differenced: the repeater's white residual
    // through the loop flattens it) against the budget, 1 s segments, 2 Hz to 10 kHz;
    // the statistical bound as for the sources, the loop's transient allowance as for
    // the ratios (the locked spectrum is steep below 10 Hz): 1 dB.
    let (f, p, k) = welch(
        &diff(&d[0]),
        cfg.sample_rate_hz,
        cfg.sample_rate_hz as usize,
        Window::Hann,
    );
    let w = |f: f64| 2.0 * (PI * f / cfg.sample_rate_hz).sin();
    for (a, b) in bands(2.0, 1e4, 5) {
        let idx = bins(&f, a, b);
        let got: f64 = idx.iter().map(|&i| p[i]).sum::<f64>();
        let want: f64 = idx
            .iter()
            .map(|&i| (budget(f[i]) * w(f[i])).powi(2))
            .sum::<f64>();
        let sigma = 1.0 / ((k * idx.len()) as f64 / 2.0).sqrt();
        let r = 10.0 * (got / want).log10();
        let tol = 10.0 * (1.0 + 5.0 * sigma).log10() + 1.0;
        assert!(
            r.abs() < tol,
            "{a:.1}-{b:.1} Hz: {r:.2} dB off the budget (tol {tol:.2})"
        );
    }
}
