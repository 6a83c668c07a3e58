//! Discretisation: closed forms, structure, consistency, and the docs/model.md stages.

use armlock::filter::{warping_bound, Method, Process, System};
use armlock::lti::Lti;
use num_complex::Complex64;
use proptest::prelude::*;
use std::f64::consts::PI;

/// A stage in the docs/model.md (Simulink) convention: `k prod(s + 2 pi z) / prod(s + 2 pi p)`, Hz.
fn zpk_hz(k: f64, zeros: &[f64], poles: &[f64]) -> Lti {
    let r = |v: &[f64]| {
        v.iter()
            .map(|f| Complex64::new(-2.0 * PI * f, 0.0))
            .collect()
    };
    Lti::Zpk {
        k,
        zeros: r(zeros),
        poles: r(poles),
    }
}

/// `w/(s + w)`: unity DC gain single pole at `f` Hz.
fn pole(f: f64) -> Lti {
    zpk_hz(2.0 * PI * f, &[], &[f])
}

const STAGE3_K: [f64; 9] = [
    99.0, 147.0, 218.0, 323.0, 480.0, 713.0, 1.06e3, 1.57e3, 2.33e3,
];
const STAGE3_P: [f64; 9] = [
    50.0, 105.0, 221.0, 463.0, 972.0, 2.04e3, 4.29e3, 9.01e3, 1.89e4,
];

/// The master controller of docs/model.md Table II with stage 1's first pole at `p1` Hz (0.7 for
/// `grace-fo`); `with_stage3 = false` gives the economized controller.
fn master(p1: f64, with_stage3: bool) -> Lti {
    let g1 = zpk_hz(1.0, &[0.1, 100.0], &[p1, 3.0]);
    let mut par = vec![zpk_hz(251.0, &[], &[1.0])];
    if with_stage3 {
        par.push(Lti::Sum(
            STAGE3_K
                .iter()
                .zip(STAGE3_P)
                .map(|(k, p)| zpk_hz(*k, &[], &[p]))
                .collect(),
        ));
    }
    let g23 = if with_stage3 {
        Lti::Sum(par)
    } else {
        par.remove(0)
    };
    let g5 = zpk_hz(1.0, &[0.0], &[]);
    Lti::Product(vec![
        Lti::gain(3.0),
        g1.clone(),
        g1,
        g23,
        zpk_hz(1.0, &[], &[3e-3, 3e-3]),
        g5.clone(),
        g5,
    ])
}

/// `T_econ(s) = s tau (1 + s/(2 pi 1 kHz)) / (1 + s/(2 pi 300 Hz))^2`, tau = 1.8 ms.
fn t_econ() -> Lti {
    let tau = 1.8e-3;
    let (w1, w3) = (2.0 * PI * 1e3, 2.0 * PI * 300.0);
    zpk_hz(tau * w3 * w3 / w1, &[0.0, 1e3], &[300.0, 300.0])
}

fn logspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| 10f64.powf(a + (b - a) * i as f64 / (n - 1) as f64))
        .collect()
}

fn impulse(sys: &System, n: usize) -> Vec<f64> {
    let mut st = sys.state();
    (0..n)
        .map(|i| sys.step(&mut st, if i == 0 { 1.0 } else { 0.0 }))
        .collect()
}

/// The DTFT of `h` at `f` Hz (sample rate `fs`).
fn dtft(h: &[f64], f: f64, fs: f64) -> Complex64 {
    let th = 2.0 * PI * f / fs;
    h.iter()
        .enumerate()
        .map(|(n, v)| v * Complex64::from_polar(1.0, -th * n as f64))
        .sum()
}

#[test]
fn single_pole_matches_closed_forms() {
    let (fs, fa) = (1e3, 50.0);
    let w = 2.0 * PI * fa;
    let sys = System::from_lti(&pole(fa), fs, Method::Bilinear).unwrap();
    // Tustin: H = g (1 + z^-1)/(1 - p z^-1), g = w/(c + w), p = (c - w)/(c + w), c = 2 fs.
    let c = 2.0 * fs;
    let (g, p) = (w / (c + w), (c - w) / (c + w));
    let h = impulse(&sys, 200);
    assert!((h[0] - g).abs() < 1e-15);
    for (n, v) in h.iter().enumerate().skip(1) {
        let want = g * (1.0 + p) * p.powi(n as i32 - 1);
        assert!((v - want).abs() < 1e-14, "h[{n}] = {v}, want {want}");
    }
    // DC gain exactly 1, by the response and by the step response.
    assert!((sys.response_hz(0.0).re - 1.0).abs() < 1e-15);
    let mut st = sys.state();
    let y = (0..2000).map(|_| sys.step(&mut st, 1.0)).last().unwrap();
    assert!((y - 1.0).abs() < 1e-14);
    // The warped corner: |H_d| = 1/sqrt(2) at f_d = (fs/pi) atan(pi fa / fs).
    let fd = fs / PI * (PI * fa / fs).atan();
    let hd = sys.response_hz(fd);
    assert!((hd.norm() - 0.5f64.sqrt()).abs() < 1e-13);
    assert!((hd.arg() + PI / 4.0).abs() < 1e-13);
    assert!(fd < fa - 0.4); // it did warp (by 0.41 Hz here)
                            // Prewarped: the corner lands exactly, phase -45 deg.
    let pw = System::from_lti(&pole(fa), fs, Method::BilinearPrewarp).unwrap();
    let h = pw.response_hz(fa);
    assert!((h.norm() - 0.5f64.sqrt()).abs() < 1e-13);
    assert!((h.arg() + PI / 4.0).abs() < 1e-13);
    assert!((pw.response_hz(0.0).re - 1.0).abs() < 1e-15);
    // One prewarp frequency for everything: exact at that frequency.
    let at = System::from_lti(&pole(fa), fs, Method::PrewarpAt(200.0)).unwrap();
    let (hd, hc) = (at.response_hz(200.0), pole(fa).eval_hz(200.0));
    assert!((hd - hc).norm() < 1e-13 * hc.norm());
}

#[test]
fn integrator_matches_closed_forms() {
    let (fs, k) = (100e3, 2.0 * PI * 35e3);
    let integ = Lti::Zpk {
        k,
        zeros: vec![],
        poles: vec![Complex64::new(0.0, 0.0)],
    };
    for m in [Method::Bilinear, Method::BilinearPrewarp] {
        let sys = System::from_lti(&integ, fs, m).unwrap();
        // Tustin integrator: h[0] = k T/2, h[n] = k T.
        let h = impulse(&sys, 50);
        let t = 1.0 / fs;
        assert!((h[0] - k * t / 2.0).abs() < 1e-15 * k);
        assert!(h[1..].iter().all(|v| (v - k * t).abs() < 1e-15 * k));
        // Response: k / (i 2 fs tan(pi f/fs)) exactly; in-band gain equals the continuous one
        // to (pi f/fs)^2/3.
        for f in [1e-3, 1.0, 100.0, 1e3, 10e3, 40e3] {
            let want = k / Complex64::new(0.0, 2.0 * fs * (PI * f / fs).tan());
            let got = sys.response_hz(f);
            assert!((got - want).norm() < 1e-12 * want.norm(), "f = {f}");
            let rel = (got.norm() / integ.eval_hz(f).norm() - 1.0).abs();
            let x = PI * f / fs;
            // exactly 1 - x/tan(x) = x^2/3 + x^4/45 + ...
            assert!((rel - (1.0 - x / x.tan())).abs() < 1e-12, "f = {f}: {rel}");
            assert!(rel <= x * x / 3.0 * (1.0 + x * x) + 1e-15, "f = {f}: {rel}");
        }
    }
}

#[test]
fn pole_above_nyquist_uses_plain_bilinear_and_keeps_dc() {
    // The 100 kHz actuator at 100 kHz sampling.
    let fs = 100e3;
    let act = pole(100e3);
    let a = System::from_lti(&act, fs, Method::BilinearPrewarp).unwrap();
    let b = System::from_lti(&act, fs, Method::Bilinear).unwrap();
    for f in [0.0, 1.0, 1e3, 26e3, 49e3] {
        assert_eq!(a.response_hz(f), b.response_hz(f));
    }
    assert!((a.response_hz(0.0).re - 1.0).abs() < 1e-15);
    // The discrete pole sits at z = (c - w)/(c + w) = -0.5171 (c = 2 fs): the impulse
    // response alternates in sign after the first sample.
    let w = 2.0 * PI * 100e3;
    let p = (2.0 * fs - w) / (2.0 * fs + w);
    let h = impulse(&a, 10);
    for n in 2..10 {
        assert!((h[n] / h[n - 1] - p).abs() < 1e-12);
    }
    // Its discrete -3 dB point is the warped one, 40.19 kHz.
    let fd = fs / PI * (PI * 100e3 / fs).atan();
    assert!((a.response_hz(fd).norm() - 0.5f64.sqrt()).abs() < 1e-12);
}

#[test]
fn dc_gain_of_each_leaf_is_exact() {
    for fs in [100e3, 4e3] {
        for m in [Method::Bilinear, Method::BilinearPrewarp] {
            for leaf in [
                zpk_hz(1.0, &[0.1, 100.0], &[0.7, 3.0]),
                zpk_hz(1.0, &[0.1, 100.0], &[0.07, 3.0]),
                zpk_hz(251.0, &[], &[1.0]),
                zpk_hz(1.0, &[], &[3e-3, 3e-3]),
                zpk_hz(2.33e3, &[], &[1.89e4]),
            ] {
                let sys = System::from_lti(&leaf, fs, m).unwrap();
                let (d, c) = (sys.response_hz(0.0), leaf.eval_hz(0.0));
                assert!(
                    (d - c).norm() < 1e-12 * c.norm(),
                    "fs {fs} {m:?}: {d} vs {c}"
                );
            }
        }
    }
}

/// Max over `freqs` of (actual relative error) / (bound); also asserts the error is within it.
fn check_within_bound(lti: &Lti, fs: f64, m: Method, freqs: &[f64]) -> (f64, f64) {
    let sys = System::from_lti(lti, fs, m).unwrap();
    let (mut worst, mut max_err) = (0.0f64, 0.0f64);
    for &f in freqs {
        let (hd, hc) = (sys.response_hz(f), lti.eval_hz(f));
        let err = (hd / hc - 1.0).norm();
        let bound = warping_bound(lti, fs, m, f) + 1e-10;
        assert!(
            err <= bound,
            "fs {fs} {m:?} f {f}: error {err:.3e} > bound {bound:.3e}"
        );
        worst = worst.max(err / bound);
        max_err = max_err.max(err);
    }
    (worst, max_err)
}

#[test]
fn model_stages_match_continuous_within_warping_bounds() {
    // hifi master controller (grace-fo) at 100 kHz up to the upper UGF (~2.6 kHz) and
    // beyond, both methods.
    let freqs = logspace(-4.0, 4.0, 400);
    for m in [Method::Bilinear, Method::BilinearPrewarp] {
        for p1 in [0.7, 0.07] {
            check_within_bound(&master(p1, true), 100e3, m, &freqs);
        }
        // economized controller and T_econ at 4 kHz up to 1 kHz (above the 240 Hz UGF)
        let f4 = logspace(-4.0, 3.0, 300);
        check_within_bound(&master(0.7, false), 4e3, m, &f4);
        check_within_bound(&t_econ(), 4e3, m, &f4);
    }
    // At low frequency, plain bilinear's bound is the textbook (pi f/fs)^2/3 per root.
    let g = master(0.7, true);
    for f in [10.0, 100.0, 1e3, 3e3] {
        let x = PI * f / 100e3;
        let b = warping_bound(&g, 100e3, Method::Bilinear, f);
        // 6 + 6 roots in the series part, plus one pole per parallel branch
        assert!(b <= 13.0 * x * x / 3.0 * 1.01, "f {f}: {b:e}");
    }
}

#[test]
fn report_discretisation_errors_up_to_the_upper_ugf() {
    // Printed for notes/readme-filter.md (run with --nocapture); asserts only the bound.
    // Upper UGFs: hifi about 2.6 kHz, econ about 240 Hz (docs/model.md sections 2 and 4).
    let econ_loop = Lti::Product(vec![master(0.7, false), t_econ()]);
    for (name, lti, fs, top) in [
        ("master grace-fo @100k", master(0.7, true), 100e3, 2.6e3f64),
        ("econ controller @4k", master(0.7, false), 4e3, 240.0),
        ("T_econ @4k", t_econ(), 4e3, 240.0),
        ("econ loop G*T_econ @4k", econ_loop.clone(), 4e3, 240.0),
        ("econ loop G*T_econ @4k", econ_loop, 4e3, 1e3),
    ] {
        let freqs = logspace(-4.0, top.log10(), 300);
        for m in [Method::Bilinear, Method::BilinearPrewarp] {
            let (_, e) = check_within_bound(&lti, fs, m, &freqs);
            println!(
                "{name:24} {:16} max |H_d/H - 1| = {e:.2e} ({:.4} dB) up to {top:.0} Hz",
                format!("{m:?}"),
                20.0 * (1.0 + e).log10(),
            );
        }
    }
}

#[test]
fn repeater_loop_crossing() {
    // G_r = 2 pi 35 kHz / s (plain bilinear), actuator 1/(1 + s/(2 pi 100 kHz)), at 100 kHz.
    let fs = 100e3;
    let wr = 2.0 * PI * 35e3;
    let g = Lti::Zpk {
        k: wr,
        zeros: vec![],
        poles: vec![Complex64::new(0.0, 0.0)],
    };
    let a = pole(100e3);
    let gs = System::from_lti(&g, fs, Method::Bilinear).unwrap();
    let asys = System::from_lti(&a, fs, Method::Bilinear).unwrap();
    let wa = 2.0 * PI * 100e3;
    let l = |f: f64| gs.response_hz(f) * asys.response_hz(f);
    // Independent closed form: s_d = i 2 fs tan(pi f/fs); L = (wr/s_d) wa/(s_d + wa).
    for f in [1.0, 1e3, 2e4, 3e4] {
        let sd = Complex64::new(0.0, 2.0 * fs * (PI * f / fs).tan());
        let want = wr / sd * wa / (sd + wa);
        assert!((l(f) - want).norm() < 1e-12 * want.norm());
    }
    // In-band gain equals the continuous one at low f.
    let f = 10.0;
    let rel = (l(f).norm() / (g.eval_hz(f) * a.eval_hz(f)).norm() - 1.0).abs();
    assert!(rel < 1e-7, "{rel}");
    // Bisect |L| = 1.
    let (mut lo, mut hi) = (1e3, 49e3);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if l(mid).norm() > 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let fc = 0.5 * (lo + hi);
    let margin = 180.0 - l(fc).arg().to_degrees().abs();
    println!("repeater digital loop: |L| = 1 at {fc:.1} Hz, phase margin {margin:.2} deg");
    // docs/model.md section 4: "crosses near 26 kHz with about 72 deg margin".
    assert!((fc - 26e3).abs() < 1e3, "{fc}");
    assert!((margin - 72.0).abs() < 1.5, "{margin}");
}

#[test]
fn impulse_response_matches_response_hz() {
    // A tree with a cascade, a complex pair, and a non-trivial parallel bank, fast enough to
    // decay in 8192 samples at 1 kHz.
    let cplx = Lti::Zpk {
        k: 4e4,
        zeros: vec![Complex64::new(-30.0, 0.0)],
        poles: vec![Complex64::new(-40.0, 200.0), Complex64::new(-40.0, -200.0)],
    };
    let lti = Lti::Product(vec![
        cplx,
        Lti::Sum(vec![
            pole(20.0),
            Lti::Product(vec![pole(50.0), pole(80.0)]),
            Lti::gain(0.5),
        ]),
        zpk_hz(1.0, &[5.0], &[10.0]),
    ]);
    let fs = 1e3;
    for m in [Method::Bilinear, Method::BilinearPrewarp] {
        let sys = System::from_lti(&lti, fs, m).unwrap();
        let h = impulse(&sys, 8192);
        assert!(h[8000..].iter().all(|v| v.abs() < 1e-12));
        for f in [0.0, 3.0, 31.0, 200.0, 499.0] {
            let dft = dtft(&h, f, fs);
            let r = sys.response_hz(f);
            assert!((dft - r).norm() < 1e-10 * r.norm().max(1.0), "{m:?} f {f}");
        }
    }
}

/// `Process` (what the models call) against the closed-form bilinear recursion of
/// `w / (s + w)`: `y[n] = a y[n-1] + b (u[n] + u[n-1])`, `a = (c - w)/(c + w)`,
/// `b = w/(c + w)`, `c = 2 fs`; two states of one configuration stay independent.
#[test]
fn process_trait_is_the_bilinear_recursion() {
    let (f, fs) = (10.0, 1e3);
    let sys = System::from_lti(&pole(f), fs, Method::Bilinear).unwrap();
    let (w, c) = (2.0 * PI * f, 2.0 * fs);
    let (a, b) = ((c - w) / (c + w), w / (c + w));
    let (mut st, mut other) = (Process::state(&sys), Process::state(&sys));
    let (mut y_prev, mut u_prev) = (0.0, 0.0);
    for i in 0..2000 {
        let u = (i as f64 * 0.37).sin() + 0.5;
        let want = a * y_prev + b * (u + u_prev);
        let got = sys.process(&mut st, u);
        assert!(
            (got - want).abs() <= 1e-12 * (1.0 + want.abs()),
            "{i}: {got} {want}"
        );
        assert_eq!(sys.process(&mut other, 0.0), 0.0);
        (y_prev, u_prev) = (want, u);
    }
}

#[test]
fn bad_input_gives_clear_errors() {
    let improper = zpk_hz(1.0, &[0.0, 1.0], &[3.0]);
    let e = System::from_lti(&improper, 1e3, Method::Bilinear).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("1 more zeros than poles"), "{e}");
    let e = System::from_lti(&pole(1.0), 0.0, Method::Bilinear).unwrap_err();
    assert!(e.to_string().contains("sample rate"), "{e}");
    let e = System::from_lti(&pole(1.0), 1e3, Method::PrewarpAt(600.0)).unwrap_err();
    assert!(e.to_string().contains("prewarp"), "{e}");
    let unpaired = Lti::Zpk {
        k: 1.0,
        zeros: vec![],
        poles: vec![Complex64::new(-1.0, 2.0)],
    };
    let e = System::from_lti(&unpaired, 1e3, Method::Bilinear).unwrap_err();
    assert!(e.to_string().contains("conjugate"), "{e}");
    // the series part of G_m with the differentiators but without stage 4: improper
    let g5 = zpk_hz(1.0, &[0.0], &[]);
    let e = System::from_lti(
        &Lti::Product(vec![g5.clone(), g5.clone()]),
        1e3,
        Method::Bilinear,
    )
    .unwrap_err();
    assert!(e.to_string().contains("proper"), "{e}");
    // a parallel bank with a biproper branch cannot supply the pole a differentiator needs
    let e = System::from_lti(
        &Lti::Product(vec![g5.clone(), Lti::Sum(vec![pole(3.0), Lti::gain(1.0)])]),
        1e3,
        Method::Bilinear,
    )
    .unwrap_err();
    assert!(e.to_string().contains("proper"), "{e}");
    // an improper branch of a sum
    let e = System::from_lti(
        &Lti::Product(vec![
            zpk_hz(1.0, &[], &[1.0, 2.0]),
            Lti::Sum(vec![pole(3.0), g5]),
        ]),
        1e3,
        Method::Bilinear,
    )
    .unwrap_err();
    assert!(e.to_string().contains("branch 1"), "{e}");
}

fn structures() -> Vec<(&'static str, System)> {
    let cplx = Lti::Zpk {
        k: 1e4,
        zeros: vec![],
        poles: vec![
            Complex64::new(-300.0, 900.0),
            Complex64::new(-300.0, -900.0),
        ],
    };
    vec![
        (
            "master",
            System::from_lti(&master(0.7, true), 100e3, Method::BilinearPrewarp).unwrap(),
        ),
        (
            "econ",
            System::from_lti(&master(0.7, false), 4e3, Method::BilinearPrewarp).unwrap(),
        ),
        (
            "parallel",
            System::from_lti(
                &Lti::Sum(vec![
                    Lti::Product(vec![pole(5.0), cplx.clone()]),
                    pole(30.0),
                    Lti::gain(-0.3),
                ]),
                1e3,
                Method::Bilinear,
            )
            .unwrap(),
        ),
        (
            "differentiator into bank",
            System::from_lti(
                &Lti::Product(vec![
                    zpk_hz(1.0, &[0.0], &[]),
                    Lti::Sum(vec![pole(30.0), pole(70.0)]),
                ]),
                1e3,
                Method::Bilinear,
            )
            .unwrap(),
        ),
        (
            "cascade",
            System::from_lti(
                &Lti::Product(vec![cplx, t_econ(), Lti::Sum(vec![pole(3.0), pole(9.0)])]),
                4e3,
                Method::Bilinear,
            )
            .unwrap(),
        ),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn step_is_feedthrough_times_u_plus_free_output(
        seed in prop::collection::vec(-1e3f64..1e3, 64),
        u in -1e3f64..1e3,
    ) {
        for (name, sys) in structures() {
            let mut st = sys.state();
            for (i, x) in st.as_mut_slice().iter_mut().enumerate() {
                *x = seed[i % seed.len()] * (1.0 + i as f64).sqrt();
            }
            let before = st.clone();
            let f = sys.free_output(&st);
            prop_assert_eq!(&st, &before, "free_output changed the state");
            let d = sys.feedthrough();
            let y = sys.step(&mut st, u);
            let scale = f.abs() + (d * u).abs() + 1.0;
            prop_assert!((y - (d * u + f)).abs() <= 1e-12 * scale,
                "{}: y {} vs d u + f {}", name, y, d * u + f);
            // feedthrough is also the response's limit: h[0] of the impulse response
            let mut z = sys.state();
            prop_assert!((sys.step(&mut z, 1.0) - d).abs() <= 1e-12 * d.abs().max(1.0));
        }
    }
}

#[test]
fn master_controller_structure() {
    let sys = System::from_lti(&master(0.7, true), 100e3, Method::BilinearPrewarp).unwrap();
    // 6 first-order sections in series with a bank of 10 first-order branches
    assert_eq!(sys.order(), 16);
    assert_eq!(sys.sections(), 16);
    assert_eq!(sys.fs(), 100e3);
}

/// `(f, H)` rows of a fixture made by `fixtures/filter/make_fixtures.py` (scipy).
fn fixture(name: &str) -> Vec<(f64, Complex64)> {
    let path = format!("{}/fixtures/filter/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.trim().parse().unwrap()).collect();
            (v[0], Complex64::new(v[1], v[2]))
        })
        .collect()
}

#[test]
fn plain_bilinear_matches_scipy() {
    // scipy evaluates prod(z - p) with poles 1.9e-7 from z = 1 at 100 kHz, so it is itself
    // good to only ~1e-9 relative at the lowest frequencies.
    for (name, lti, fs) in [
        ("master_bilinear_100k.csv", master(0.7, true), 100e3),
        ("econ_controller_bilinear_4k.csv", master(0.7, false), 4e3),
        ("t_econ_bilinear_4k.csv", t_econ(), 4e3),
    ] {
        let sys = System::from_lti(&lti, fs, Method::Bilinear).unwrap();
        let rows = fixture(name);
        assert_eq!(rows.len(), 200);
        for (f, h) in rows {
            let ours = sys.response_hz(f);
            let rel = (ours - h).norm() / h.norm();
            assert!(rel < 1e-8, "{name} f {f}: {ours} vs scipy {h} ({rel:e})");
        }
    }
}

#[test]
fn time_domain_dc_gain_through_poles_near_z_one_is_exact() {
    // Stage 1 at 100 kHz: poles 0.7 and 3 Hz (1 - z = 4.4e-5 and 1.9e-4), zeros 0.1 and
    // 100 Hz. DC gain (0.1 * 100) / (0.7 * 3) in the Hz convention with k = 1... times
    // 2 pi factors: k prod(-z)/prod(-p) = (2 pi)^2 (0.1 * 100) / ((2 pi)^2 (0.7 * 3)).
    let g1 = zpk_hz(1.0, &[0.1, 100.0], &[0.7, 3.0]);
    let want = 0.1 * 100.0 / (0.7 * 3.0);
    for m in [Method::Bilinear, Method::BilinearPrewarp] {
        let sys = System::from_lti(&g1, 100e3, m).unwrap();
        let mut st = sys.state();
        let mut y = 0.0;
        // 8 s = 35 time constants of the 0.7 Hz pole
        for _ in 0..800_000 {
            y = sys.step(&mut st, 1.0);
        }
        assert!((y / want - 1.0).abs() < 1e-11, "{m:?}: {y} vs {want}");
    }
}

#[test]
fn a_differentiator_may_take_its_pole_from_a_parallel_bank() {
    // s * (w1/(s + w1) + w2/(s + w2)): the series part (s) is improper, the bank strictly
    // proper; the (1 + z^-1) factors cancel exactly and the result is causal and proper.
    let s = zpk_hz(1.0, &[0.0], &[]);
    let lti = Lti::Product(vec![s, Lti::Sum(vec![pole(30.0), pole(70.0)])]);
    let fs = 1e3;
    let freqs = logspace(-2.0, 2.6, 100);
    check_within_bound(&lti, fs, Method::Bilinear, &freqs);
    check_within_bound(&lti, fs, Method::BilinearPrewarp, &freqs);
    let sys = System::from_lti(&lti, fs, Method::Bilinear).unwrap();
    // impulse response decays (no pole left at z = -1) and matches response_hz
    let h = impulse(&sys, 4000);
    assert!(h[3000..].iter().all(|v| v.abs() < 1e-12));
    for f in [1.0, 50.0, 300.0] {
        let dft = dtft(&h, f, fs);
        assert!((dft - sys.response_hz(f)).norm() < 1e-9 * dft.norm());
    }
    // and the feedthrough identity holds
    let mut st = sys.state();
    for (i, x) in st.as_mut_slice().iter_mut().enumerate() {
        *x = (i as f64 + 0.5).sin();
    }
    let f = sys.free_output(&st);
    let y = sys.step(&mut st, 0.7);
    assert!((y - (sys.feedthrough() * 0.7 + f)).abs() < 1e-12 * (y.abs() + 1.0));
}
