//! The LISA frequency-domain core (issue 11 items 1-5): sensors against LISA.md's closed
//! forms, the MDAL controller file against values computed by hand from LISA.md's roots, the
//! null-aware scan against the grid-based margins and Nyquist walk, requirements, the noise
//! budget and the pulling responses.

use armlock::design::Design;
use armlock::lti::Lti;
use armlock::requirements::{Curve, Requirements, ResolvedCurve};
use armlock::response::lisa::{
    mdal_budget, pulling_responses, tdi_margin, time_response, Input, MdalNoise,
};
use armlock::response::scan::{scan, scan_with, verdict, ScanSettings};
use armlock::response::{nyquist, stability_margins, Loop, MarginSettings};
use armlock::sensor::{
    crossover_fc, crossover_fd, AnySensor, Arms, Common, Difference, Dual, Mdal, Sensor, Single,
    TwoArmLoop,
};
use num_complex::Complex64;
use std::f64::consts::PI;

const TBAR: f64 = 33.356;

fn jw(f: f64) -> Complex64 {
    Complex64::new(0.0, 2.0 * PI * f)
}

fn lisa_design() -> Design {
    Design::from_toml_str(
        include_str!("../../designs/lisa-mdal.toml"),
        "designs/lisa-mdal.toml",
    )
    .unwrap()
}

/// Table 8's loop delays: actuator 5 us, phasemeter 2 us, transponder 1/(2 pi 30 kHz).
fn loop_delay() -> f64 {
    5e-6 + 2e-6 + 1.0 / (2.0 * PI * 30e3)
}

fn mdal_loop(two_dtau: f64) -> TwoArmLoop {
    let arms = Arms::from_tbar_dtau(TBAR, two_dtau / 2.0).unwrap();
    TwoArmLoop::new(
        lisa_design().controller_lti(),
        Mdal::new(&arms, None, None, None, "sensor").unwrap().into(),
        arms,
        loop_delay(),
    )
    .unwrap()
}

/// LISA.md section 3 by hand: G = S1^3 S2 S3^5 (S4 + S5), roots in rad/s.
fn g_hand(s: Complex64) -> Complex64 {
    let w = |f: f64| 2.0 * PI * f;
    let s1 = s / (s + w(0.8e-6));
    let s2 = 20.0 * s / (s + w(210e-6));
    let (z3, p3) = (w(36.6e-6), w(185e-6));
    let s3 = (p3 / z3) * (s + z3) / (s + p3);
    let (p41, p42) = (w(3e-3), w(238e-3));
    let s4 = p41 * p42 / ((s + p41) * (s + p42));
    let g5 = [
        1.3e-3, 3.7e-3, 4.2e-3, 16e-3, 30e-3, 69e-3, 0.11, 0.33, 0.70,
    ];
    let s5: Complex64 = g5
        .iter()
        .enumerate()
        .map(|(k, g)| g / (s + w(3e-3 * 10f64.powi(k as i32))))
        .sum();
    s1.powi(3) * s2 * s3.powi(5) * (s4 + s5)
}

/// LISA.md section 2 by hand: P_M = P_+ H_+ - P_- H_- with Table 5's filters, E = 1.
fn pm_hand(f: f64, tbar: f64, dtau: f64) -> Complex64 {
    let s = jw(f);
    let x = 2.0 * PI * f * dtau;
    let e = (-s * tbar).exp();
    let pp = 2.0 * (1.0 - x.cos() * e);
    let pm = Complex64::new(0.0, -2.0) * x.sin() * e;
    let zb = 2.0 * PI * 5.0 / (13.0 * tbar);
    let pb = 2.0 * PI * 5.0 / (2.0 * tbar);
    let fc = (1.0 / tbar) * (pb / zb) * (s + zb) / (s * (s + pb));
    let (pc, pd, pe) = (
        7.0 / (5.0 * tbar),
        11.0 / (20.0 * tbar),
        2.0 * PI / (90.0 * tbar),
    );
    let fd = s.powi(4) / ((s + pc) * (s + pd) * (s + pe).powi(2));
    pp * (fc + fd) - pm * fd / (s * dtau)
}

fn l_hand(f: f64, dtau: f64) -> Complex64 {
    l_hand_at(f, TBAR, dtau)
}

fn l_hand_at(f: f64, tbar: f64, dtau: f64) -> Complex64 {
    g_hand(jw(f)) * pm_hand(f, tbar, dtau) * (-jw(f) * loop_delay()).exp()
}

// ---------------------------------------------------------------- sensors

#[test]
fn common_and_difference_match_the_closed_forms() {
    let arms = Arms::from_tbar_dtau(TBAR, 0.255).unwrap();
    let (tbar, dtau) = (arms.tbar(), arms.dtau());
    for i in 0..2000 {
        let f = 1e-4 * 10f64.powf(8.0 * i as f64 / 2000.0);
        let s = jw(f);
        let x = 2.0 * PI * f * dtau;
        let e = (-s * tbar).exp();
        let pp = 2.0 * (1.0 - x.cos() * e);
        let pm = Complex64::new(0.0, -2.0) * x.sin() * e;
        // Rounding of phases up to 2 pi 1e4 * 33 s ~ 2e6 rad: ~1e-10 absolute.
        assert!((Common.response(&arms, s) - pp).norm() < 1e-8, "P+ at {f}");
        assert!(
            (Difference.response(&arms, s) - pm).norm() < 1e-8,
            "P- at {f}"
        );
        let p13 = 1.0 - (-s * 2.0 * arms.tau_13).exp();
        assert!((Single.response(&arms, s) - p13).norm() < 1e-12);
    }
}

#[test]
fn common_at_low_frequency_is_one_arm_of_round_trip_tbar() {
    // P_+ - 2 (1 - e^{-s tbar}) = 2 (1 - cos(w dtau)) e^{-s tbar}: at most (w dtau)^2.
    let arms = Arms::from_tbar_dtau(TBAR, 0.255).unwrap();
    for i in 0..500 {
        let f = 1e-6 * 10f64.powf(5.0 * i as f64 / 500.0); // up to 0.1 Hz << 1/(2 dtau)
        let s = jw(f);
        let single = 1.0 - (-s * arms.tbar()).exp();
        let d = (Common.response(&arms, s) - 2.0 * single).norm();
        let x = 2.0 * PI * f * arms.dtau();
        assert!(d <= x * x + 1e-12, "f {f}: {d} > {}", x * x);
    }
}

#[test]
fn dual_is_flat_two_below_its_first_null() {
    // P_D = 2 - 2 e^{-s tbar} (cos x - sin x / x), x = w dtau; |cos x - sinc x| <= x^2/3.
    for two_dtau in [0.51, 0.026] {
        let arms = Arms::from_tbar_dtau(TBAR, two_dtau / 2.0).unwrap();
        let d = Dual::new(&arms, None, "sensor.e").unwrap();
        let f_null = 1.0 / (2.0 * arms.dtau());
        for i in 1..=400 {
            let f = f_null / 4.0 * i as f64 / 400.0;
            let x = 2.0 * PI * f * arms.dtau();
            let p = d.response(&arms, jw(f));
            assert!((p - 2.0).norm() <= 2.0 * x * x / 3.0 + 1e-9, "f {f}: {p}");
        }
    }
}

#[test]
fn mdal_is_two_at_dc_and_matches_the_hand_formula() {
    let arms = Arms::from_tbar_dtau(TBAR, 0.255).unwrap();
    let m = Mdal::new(&arms, None, None, None, "sensor").unwrap();
    // F_C P_+ -> 2 s tbar / (s tbar) = 2, H_- P_- -> 0 as f -> 0.
    assert!((m.response(&arms, jw(1e-8)) - 2.0).norm() < 1e-5);
    for i in 0..1000 {
        let f = 1e-6 * 10f64.powf(10.0 * i as f64 / 1000.0);
        let (a, b) = (
            m.response(&arms, jw(f)),
            pm_hand(f, arms.tbar(), arms.dtau()),
        );
        assert!(
            (a - b).norm() < 1e-8 * (1.0 + b.norm()),
            "f {f}: {a} vs {b}"
        );
    }
    // Table 5's filters rescale with tbar: F_C and F_D are functions of s tbar.
    for tbar in [16.678, 33.356] {
        let (fc, fd) = (crossover_fc(tbar), crossover_fd(tbar));
        let s = jw(0.01 / tbar);
        let (fc1, fd1) = (crossover_fc(1.0), crossover_fd(1.0));
        assert!((fc.eval(s) - fc1.eval(s * tbar)).norm() < 1e-12 * fc1.eval(s * tbar).norm());
        assert!((fd.eval(s) - fd1.eval(s * tbar)).norm() < 1e-12);
    }
    // "About 2 below the first null": print what it is.
    let f_null = 1.0 / (2.0 * arms.dtau());
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for i in 0..4000 {
        let f = 1e-6 * (f_null / 2.0 / 1e-6).powf(i as f64 / 4000.0);
        let p = m.response(&arms, jw(f)).norm();
        (lo, hi) = (lo.min(p), hi.max(p));
    }
    eprintln!("MDAL |P_M| from 1 uHz to 1/(4 dtau): {lo:.3} .. {hi:.3}");
}

#[test]
fn bad_sensor_input_names_the_key() {
    let msg = |e: armlock::Error| e.to_string();
    for (t13, t12, key) in [
        (0.0, 16.7, "arms[0].tau_s"),
        (-1.0, 16.7, "arms[0].tau_s"),
        (16.7, f64::NAN, "arms[1].tau_s"),
        (16.7, 2e3, "arms[1].tau_s"),
    ] {
        let m = msg(Arms::new(t13, t12).unwrap_err());
        assert!(m.starts_with(key), "{m}");
    }
    let same = Arms::new(16.7, 16.7).unwrap();
    assert!(msg(Dual::new(&same, None, "sensor.e").unwrap_err()).starts_with("arms"));
    let arms = Arms::from_tbar_dtau(TBAR, 0.255).unwrap();
    let improper = Lti::Zpk {
        k: 1.0,
        zeros: vec![Complex64::new(-1.0, 0.0)],
        poles: vec![],
    };
    assert!(
        msg(Dual::new(&arms, Some(improper.clone()), "sensor.e").unwrap_err())
            .starts_with("sensor.e")
    );
    let e = Mdal::new(&arms, None, Some(improper), None, "sensor").unwrap_err();
    assert!(msg(e).starts_with("sensor.crossover_c"));
    let e = AnySensor::by_name("triple", &arms, "sensor.type").unwrap_err();
    assert!(msg(e).contains("modified-dual"));
}

// ---------------------------------------------------------------- controller file

#[test]
fn mdal_controller_file_matches_lisa_md() {
    let g = lisa_design().controller_lti();
    for i in 0..300 {
        let f = 1e-7 * 10f64.powf(12.0 * i as f64 / 300.0);
        let (a, b) = (g.eval(jw(f)), g_hand(jw(f)));
        assert!((a - b).norm() < 1e-10 * b.norm(), "f {f}: {a} vs {b}");
    }
    let lp = mdal_loop(0.51);
    let l3 = lp.open_loop(3e-3);
    assert!((l3 - l_hand(3e-3, 0.255)).norm() < 1e-9 * l3.norm());
    eprintln!(
        "|L(3 mHz)| = {:.0} (published ~87,000), |G| = {:.0}",
        l3.norm(),
        g.eval(jw(3e-3)).norm()
    );
}

// ---------------------------------------------------------------- scan

#[test]
fn scan_agrees_with_the_grid_margins_and_nyquist_on_grace_fo() {
    for name in ["grace-fo", "table2"] {
        let d = Design::preset(name).unwrap();
        let lp = Loop::arm_locking(d.controller_lti(), d.link.tau_s);
        let m = stability_margins(&lp, &MarginSettings::default());
        let mut found = Vec::new();
        let r = scan_with(&lp, &ScanSettings::default(), &|_, _| {}, &mut |c| {
            found.push(*c)
        })
        .unwrap();
        found.sort_by(|a, b| a.f.total_cmp(&b.f));
        if found.len() != m.crossings.len() {
            let a: Vec<f64> = found.iter().map(|c| c.f).collect();
            let b: Vec<f64> = m.crossings.iter().map(|c| c.f).collect();
            panic!("{name}: scan {a:?}\nmargins {b:?}");
        }
        assert_eq!(r.crossings as usize, found.len());
        for (a, b) in found.iter().zip(&m.crossings) {
            assert!((a.f - b.f).abs() < 1e-9 * b.f, "{name}: {} vs {}", a.f, b.f);
            assert!((a.phase_margin_deg - b.phase_margin_deg).abs() < 1e-6);
            assert_eq!(a.rising, b.rising);
        }
        let grid =
            armlock::response::frequency_grid(&MarginSettings::default().grid, &lp.nulls(1e5));
        let v = nyquist(&lp, &grid).unwrap();
        assert_eq!(r.encirclements, v.encirclements, "{name}");
        assert_eq!(r.stable, v.stable);
        // The raw angle misses only the ends, where |L| < 1/2 keeps arg(1 + L) within 1/12 turn.
        assert!(
            (r.winding_raw + r.encirclements as f64 / 2.0).abs() < 1.0 / 6.0,
            "{name}"
        );
        let amp = m.peak_noise_enhancement.value;
        assert!(
            (r.max_amplification - amp).abs() < 1e-6 * amp,
            "{name}: {} vs {amp}",
            r.max_amplification
        );
    }
    // Progress (what `armlock analyze`'s bar shows): ordered, within its total, ending at
    // (total, total) and reported during the walk, every 2^16 evaluations (a call lags by at
    // most one step's refinements, far fewer). The default walk of grace-fo takes ~3000
    // evaluations; 128 times the points per decade and 32 times per null take several times 2^16 (a
    // LISA scan checked this before, 6-8 s of CPU; this is well under one).
    let d = Design::preset("grace-fo").unwrap();
    let lp = Loop::arm_locking(d.controller_lti(), d.link.tau_s);
    let seen = std::cell::Cell::new((true, (0u64, 0u64), 0u64));
    let progress = |done: u64, n: u64| {
        let (ok, (last, _), calls) = seen.get();
        seen.set((ok && done >= last && done <= n, (done, n), calls + 1));
    };
    let fine = ScanSettings {
        points_per_decade: 200.0 * 128.0,
        points_per_null: 16.0 * 32.0,
        ..ScanSettings::default()
    };
    let r = scan(&lp, &fine, &progress).unwrap();
    let (ordered, last, calls) = seen.get();
    eprintln!(
        "grace-fo, fine walk: {} evaluations, {calls} progress calls",
        r.evaluations
    );
    assert!(r.evaluations >= 4 << 16, "{} evaluations", r.evaluations);
    assert!(ordered && last == (1_000_000, 1_000_000), "{last:?}");
    assert!(calls > r.evaluations / (1 << 17), "{calls} calls");
}

#[test]
fn lisa_mdal_scan() {
    // The design file's loop (its exact arms; lisa::lisa_mdal_preset_... checks it against
    // one built by hand), scanned once per test binary by the LISA study report and shared
    // with lisa::lisa_mdal_analysis_judges_its_requirements (tests/it/common/shared.rs).
    let a = crate::common::shared::analysis("lisa-mdal");
    let r = &a.scan;
    let lp = crate::common::shared::system("lisa-mdal")
        .two_arm_loop()
        .unwrap();
    let (tbar, dtau) = (a.tbar_s, a.two_dtau_s / 2.0);
    eprintln!(
        "lisa-mdal: {} evaluations, {} crossings, lower {:?}, upper {:?}, \
         encirclements {} (axis cw/ccw {:?}), max amplification {:.2} at {:.1} Hz",
        r.evaluations,
        r.crossings,
        r.lower_ugf,
        r.upper_ugf,
        r.encirclements,
        r.axis_crossings,
        r.max_amplification,
        r.max_amplification_f
    );
    for c in &r.worst[..3] {
        eprintln!("  worst: {c:?}");
    }
    for (d, b) in &r.bands {
        eprintln!(
            "  decade {d}: {} crossings, worst {:?}, max amp {:.2} at {:.3e}",
            b.crossings,
            b.worst.map(|w| (w.f, w.phase_margin_deg)),
            b.max_amplification,
            b.max_amplification_f
        );
    }
    // The raw unwrapped angle and the axis-crossing count are two counts of one winding (the
    // ends, where |L| < 1/2, can add at most 1/12 turn each).
    assert!((r.winding_raw + r.encirclements as f64 / 2.0).abs() < 1.0 / 6.0);
    // The verdict alone (simulate's pre-run check) walks the same samples: the same count.
    let v = verdict(&lp, &ScanSettings::default()).unwrap();
    assert_eq!(
        (v.encirclements, v.stable, v.axis_crossings),
        (r.encirclements, r.stable, r.axis_crossings)
    );
    assert!(v.evaluations < r.evaluations);
    // The lower UGF against a bisection of the hand formula (|L| is monotone there).
    let (mut a, mut b) = (1e-6f64, 2e-5f64);
    for _ in 0..100 {
        let m = (a * b).sqrt();
        if l_hand_at(m, tbar, dtau).norm() < 1.0 {
            a = m
        } else {
            b = m
        }
    }
    let lo = r.lower_ugf.unwrap();
    assert!((lo.f - a).abs() < 1e-9 * a, "{} vs {a}", lo.f);
    // Above the upper UGF |L| stays below 1 (dense check, 64 points per 1/tbar).
    let up = r.upper_ugf.unwrap().f;
    let n = (200.0 * tbar * 64.0) as usize;
    for i in 1..n {
        let f = up + 200.0 * i as f64 / n as f64;
        assert!(
            lp.open_loop(f).norm() < 1.0,
            "|L| >= 1 at {f} above the upper UGF {up}"
        );
    }
    // An unstable verdict must have a closed-loop pole on the right: Newton on 1 + L(s) = 0
    // from the smallest-margin crossing.
    if !r.stable {
        let w = &r.worst[0];
        let fs = |s: Complex64| 1.0 + lp.parts(s).2;
        let mut s = Complex64::new(0.0, 2.0 * PI * w.f);
        for _ in 0..60 {
            let h = 1e-7 * s.norm();
            let d = (fs(s + h) - fs(s - h)) / (2.0 * h);
            s -= fs(s) / d;
        }
        eprintln!("closed-loop pole near the worst crossing: s = {s} (f = {:.4} Hz, e-fold {:.1} s), |1+L| = {:.1e}",
            s.im / (2.0 * PI), 1.0 / s.re, fs(s).norm());
        assert!(
            fs(s).norm() < 1e-8 && s.re > 0.0,
            "no right-half-plane pole found: s = {s}"
        );
    }
}

// ---------------------------------------------------------------- requirements

#[test]
fn requirements_parse_and_name_bad_keys() {
    let text = r#"
[requirements]
min_phase_margin_deg = 30.0
max_noise_amplification = 5.0
lower_ugf_hz = { min = 1e-6, max = 1e-5 }
[[requirements.curves]]
preset = "tdi-capability"
band_hz = [1e-4, 1.0]
[[requirements.curves]]
name = "prestab-by-hand"
level = 30.0
corner_hz = 3e-3
power = 4.0
exponent = 0.5
band_hz = [1e-4, 1.0]
"#;
    let r = Requirements::from_toml_str(text, "x.toml").unwrap();
    let tdi = Curve::tdi_capability([1e-4, 1.0]);
    let pre = Curve::prestabilised_laser([1e-4, 1.0]);
    assert!(
        (tdi.at(3e-3) - 600.0).abs() < 1e-9 && (pre.at(3e-3) - 30.0 * 2f64.sqrt()).abs() < 1e-9
    );
    // Judging them on a design's loop is tests/it/verdicts.rs.
    assert_eq!(r.count(), 5);
    assert_eq!(
        r.curves[1].resolve("c").unwrap(),
        ResolvedCurve {
            name: "prestab-by-hand".into(),
            ..pre
        }
    );

    let bad = "[requirements]\nmin_phase_margin = 30.0\n";
    let e = Requirements::from_toml_str(bad, "x.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("min_phase_margin"), "{e}");
    let bad = "[requirements]\n[[requirements.curves]]\nlevel = -3.0\ncorner_hz = 1e-3\npower = 2.0\nexponent = 1.0\nband_hz = [1e-4, 1.0]\n";
    let e = Requirements::from_toml_str(bad, "x.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("requirements.curves[0].level"), "{e}");
    let bad = "[requirements]\n[[requirements.curves]]\npreset = \"tdi\"\nband_hz = [1.0, 0.1]\n";
    let e = Requirements::from_toml_str(bad, "x.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("requirements.curves[0].preset"), "{e}");
}

// ---------------------------------------------------------------- budget and pulling

#[test]
fn budget_laser_term_and_tdi_margins() {
    let laser_only = MdalNoise {
        shot_cycles: 0.0,
        clock_y_at_1hz: 0.0,
        motion_cycles: 0.0,
        ..MdalNoise::default()
    };
    for (two_dtau, f) in [(0.51, 3e-3), (0.51, 1.0), (0.026, 3e-3), (0.026, 1.0)] {
        let lp = mdal_loop(two_dtau);
        let b = mdal_budget(&lp, &MdalNoise::default(), f);
        let want = 30e3 / f / (1.0 + l_hand(f, two_dtau / 2.0)).norm();
        assert!((b.laser - want).abs() < 1e-9 * want);
        let tdi = 300.0 * (1.0 + (3e-3 / f).powi(2));
        let m0 = tdi_margin(&lp, &laser_only, f);
        assert!((m0 - tdi / want).abs() < 1e-9 * m0);
        eprintln!(
            "2dtau {two_dtau} s, f {f} Hz: TDI margin {:.2} (laser only {m0:.2}); laser {:.3e} shot {:.3e} clock {:.3e} motion {:.3e} Hz/rtHz",
            tdi_margin(&lp, &MdalNoise::default(), f), b.laser, b.shot, b.clock, b.motion
        );
    }
}

#[test]
fn time_response_matches_closed_forms() {
    // 1/(s + a) stepped: (1 - e^{-a t}) / a.
    let a = 1e-4;
    let r = time_response(|s| 1.0 / (s + a), Input::Step, 2e5, 1 << 14);
    for (t, y) in r.t.iter().zip(&r.y).step_by(97).skip(1) {
        let want = (1.0 - (-a * t).exp()) / a;
        assert!((y - want).abs() < 1e-3 * (1.0 / a), "t {t}: {y} vs {want}");
    }
    // Single arm, G = K/s: Y = -G/(1 + G P), P = 1 - e^{-s tau}. A Doppler-estimate step of
    // nu pulls the laser at nu K/(1 + K tau) Hz/s (nu/tau for high gain; the seed's eq. 2).
    let tau = TBAR;
    for k_tau in [0.5, 1.0] {
        let k = k_tau / tau;
        let y = |s: Complex64| {
            let g = k / s;
            -g / (1.0 + g * (1.0 - (-s * tau).exp()))
        };
        let r = time_response(y, Input::Step, 20.0 * 86400.0, 1 << 18);
        let at = |t: f64| {
            let i = r.t.partition_point(|&x| x < t);
            r.y[i]
        };
        let (t1, t2) = (5.0 * 86400.0, 15.0 * 86400.0);
        let rate = (at(t2) - at(t1))
            / (r.t[r.t.partition_point(|&x| x < t2)] - r.t[r.t.partition_point(|&x| x < t1)]);
        let want = -k / (1.0 + k * tau);
        assert!(
            (rate - want).abs() < 1e-3 * want.abs(),
            "K tau {k_tau}: {rate} vs {want}"
        );
    }
}

#[test]
fn mdal_lock_acquisition_over_20_days() {
    let lp = mdal_loop(0.51);
    for (inp, name) in [
        (Input::Step, "step 1 Hz"),
        (Input::Ramp, "ramp 1 Hz/s"),
        (Input::Parabola, "parabola 1 Hz/s^2"),
    ] {
        for (k, which) in [(0usize, "Y+"), (1, "Y-")] {
            let y = |s: Complex64| {
                let (p, m) = pulling_responses(&lp, s).unwrap();
                [p, m][k]
            };
            let r = time_response(y, inp, 20.0 * 86400.0, 1 << 18);
            let (t, v) = r.peak();
            let end = *r.y.last().unwrap();
            eprintln!(
                "{which} {name}: peak {v:.4e} Hz at {:.2} days, at 20 days {end:.3e} Hz",
                t / 86400.0
            );
            assert!(v.is_finite());
        }
    }
}

#[test]
fn lisa_mdal_short_mismatch_scan() {
    // 2 dtau = 0.026 s (the paper's Fig. 1 case): the same controller, printed for the record;
    // the winding is checked as above.
    let r = scan(&mdal_loop(0.026), &ScanSettings::default(), &|_, _| {}).unwrap();
    eprintln!(
        "2dtau 0.026 s: {} crossings, lower {:.3e} Hz, upper {:.1} Hz, encirclements {}, worst PM {:.1} deg at {:.2} Hz, max amplification {:.2} at {:.1} Hz",
        r.crossings, r.lower_ugf.unwrap().f, r.upper_ugf.unwrap().f, r.encirclements,
        r.worst[0].phase_margin_deg, r.worst[0].f, r.max_amplification, r.max_amplification_f
    );
    assert!((r.winding_raw + r.encirclements as f64 / 2.0).abs() < 1.0 / 6.0);
}
