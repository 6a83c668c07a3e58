//! The LISA two-arm time-domain model (issue 11 item 6): the Lagrange fractional delay
//! against the exact delay of sinusoids (closed-form Lagrange error) and of polynomials.

use armlock::filter::lagrange::{Lagrange, LagrangeDelay, MAX_ORDER};

/// Pushes `f(n)` for `n in 0..=last` and reads the line at `delay`.
fn delayed(order: usize, delay: f64, last: usize, f: impl Fn(f64) -> f64) -> f64 {
    let mut d = LagrangeDelay::new(Lagrange::new(order).unwrap(), delay + 1.0).unwrap();
    for n in 0..=last {
        d.push(f(n as f64));
    }
    d.read(delay)
}

/// Fraction `mu` in [0, 1) of the read position for a delay `d` (samples).
fn mu_of(d: f64) -> f64 {
    d.ceil() - d
}

#[test]
fn sinusoid_error_is_within_the_lagrange_bound() {
    // Error of a cosine <= omega^(N+1)/(N+1)! |prod (mu - j)| (mean-value remainder), plus
    // rounding of the N+1-term dot product: <= 4 (N+1) eps sum |w_j| (|x_j| <= 1).
    for order in [1usize, 3, 5, 7, 15, 31] {
        for omega in [0.05, 0.2, 0.5, 1.0, 1.5] {
            for delay in [40.0, 40.1, 40.5, 40.77, 41.93] {
                let last = 300;
                let phase = 0.3;
                let got = delayed(order, delay, last, |n| (omega * n + phase).cos());
                let exact = (omega * (last as f64 - delay) + phase).cos();
                let bound = Lagrange::new(order)
                    .unwrap()
                    .error_bound(omega, mu_of(delay));
                let err = (got - exact).abs();
                let mut w = [0.0; MAX_ORDER + 1];
                Lagrange::new(order).unwrap().weights(mu_of(delay), &mut w);
                let lebesgue: f64 = w[..=order].iter().map(|x| x.abs()).sum();
                let slack = 4.0 * (order + 1) as f64 * f64::EPSILON * lebesgue;
                assert!(
                    err <= bound * (1.0 + 1e-9) + slack,
                    "order {order} omega {omega} delay {delay}: err {err:e} > bound {bound:e}"
                );
            }
        }
    }
}

#[test]
fn complex_exponential_error_approaches_the_bound_at_low_frequency() {
    // For e^{i omega t} the remainder is (i omega)^(N+1) prod(mu - j) times a B-spline average
    // of e^{i omega xi}, whose modulus is 1 - O(omega^2 N / 24): at omega N <= 0.7 the ratio
    // error / bound lies in [0.97, 1].
    for (order, omega) in [(1usize, 0.01), (3, 0.02), (5, 0.05), (7, 0.1)] {
        for delay in [30.25, 30.5, 30.8] {
            let last = 200;
            let re = delayed(order, delay, last, |n| (omega * n).cos());
            let im = delayed(order, delay, last, |n| (omega * n).sin());
            let x = omega * (last as f64 - delay);
            let err = ((re - x.cos()).powi(2) + (im - x.sin()).powi(2)).sqrt();
            let bound = Lagrange::new(order)
                .unwrap()
                .error_bound(omega, mu_of(delay));
            let r = err / bound;
            assert!(
                (0.97..=1.0 + 1e-6).contains(&r),
                "order {order} omega {omega} delay {delay}: err/bound {r}"
            );
        }
    }
}

#[test]
fn polynomials_of_degree_up_to_the_order_are_delayed_exactly() {
    for order in [1usize, 3, 7, 15, 31] {
        let l = Lagrange::new(order).unwrap();
        let h = l.half() as f64;
        for degree in [0usize, 1, order / 2, order] {
            // A fixed polynomial in t = (n - 100) / 40 with coefficients of both signs.
            let p = |n: f64| {
                let t = (n - 100.0) / 40.0;
                (0..=degree).fold(0.0, |acc, k| {
                    acc * t + (1.0 + 0.37 * k as f64) * if k % 2 == 0 { 1.0 } else { -1.0 }
                })
            };
            for delay in [h, 20.3, 20.5, 21.0, 33.71] {
                let last = 140usize;
                let got = delayed(order, delay, last, p);
                let exact = p(last as f64 - delay);
                // Rounding scale: sum |w_j p_j| over the points used.
                let mu = mu_of(delay);
                let mut w = [0.0; MAX_ORDER + 1];
                l.weights(mu, &mut w);
                let i0 = last as f64 - delay.ceil();
                let scale: f64 = (0..=order)
                    .map(|k| (w[k] * p(i0 - (h - 1.0) + k as f64)).abs())
                    .sum();
                assert!(
                    (got - exact).abs() <= 64.0 * f64::EPSILON * scale.max(1.0) * order as f64,
                    "order {order} degree {degree} delay {delay}: {got} vs {exact}"
                );
            }
        }
    }
}

#[test]
fn long_arm_delay_line_is_allocated_once_and_delays_a_tone() {
    // LISA round trip 16.7 s at 100 kHz with a non-integer delay; a tone at 1 kHz
    // (omega = 0.063 rad/sample) is far below the order-31 error floor.
    let delay = 16.7 * 1e5 + 0.37;
    let mut d = LagrangeDelay::new(Lagrange::new(31).unwrap(), 1.7e6).unwrap();
    assert_eq!(d.capacity(), 1 << 21);
    let omega = 2.0 * std::f64::consts::PI * 1e3 / 1e5;
    let total = 1_700_000usize;
    let mut worst: f64 = 0.0;
    d.set_delay(delay);
    for n in 0..total {
        d.push((omega * n as f64).sin());
        if n as f64 > delay + 20.0 && n % 997 == 0 {
            let exact = (omega * (n as f64 - delay)).sin();
            worst = worst.max((d.read_cached() - exact).abs());
        }
    }
    assert!(worst < 1e-12, "worst error {worst:e}");
}

// ---- The two-arm time-domain model (src/sim/two_arm.rs) ----

mod two_arm {
    use armlock::design::Design;
    use armlock::report::lisa_sim::{band_rel_sigma, Startup};
    use armlock::sim::sink::{Control, Frame, FrameSink, Outcome, VecSink};
    use armlock::sim::two_arm::{ch2, read_csv, ArmDopplerInput, TwoArm};
    use armlock::sim::{Model, SimConfig, Simulation, Sources};
    use armlock::spectral::{chi2_quantile_wh, welch, Detrend, WelchConfig};
    use std::time::Instant;

    fn lisa(duration_s: f64) -> SimConfig {
        let d = Design::preset("lisa-mdal").expect("preset");
        SimConfig::from_design(&d, Model::Hifi, duration_s, 1).expect("config")
    }

    /// Lagrange weights of order `n` (odd) for fraction `mu`, straight from the product
    /// formula (independent of the library's prefix/suffix form).
    fn weights(n: usize, mu: f64) -> Vec<f64> {
        let h = (n as i64 + 1) / 2;
        let nodes: Vec<f64> = (-(h - 1)..=h).map(|j| j as f64).collect();
        nodes
            .iter()
            .map(|&xj| {
                nodes
                    .iter()
                    .filter(|&&xk| xk != xj)
                    .map(|&xk| (mu - xk) / (xj - xk))
                    .product()
            })
            .collect()
    }

    /// `x(n - d)` by Lagrange interpolation of order 31 over `x` (zero before the start).
    fn delayed(x: &[f64], n: usize, d: f64) -> (f64, f64) {
        let p = n as f64 - d;
        let i0 = p.floor();
        let mu = p - i0;
        let w = weights(31, mu);
        let (mut acc, mut mag) = (0.0, 0.0);
        for (k, wk) in w.iter().enumerate() {
            let i = i0 as i64 - 15 + k as i64;
            let v = if i >= 0 { x[i as usize] } else { 0.0 };
            acc += wk * v;
            mag += (wk * v).abs();
        }
        (acc, mag)
    }

    #[test]
    fn open_loop_beats_equal_the_closed_form() {
        // The preset's arms, then arms whose round trips are 16 samples (the read needs
        // the sample just pushed: read in the loop), 20.5 (reads made 5 ahead: blocks of
        // 5, none of the eight-wide groups) and 60.3 (45 ahead: groups and a tail).
        for short in [None, Some([8e-3, 10.25e-3]), Some([30.15e-3, 8e-3])] {
            open_loop_beats(short);
        }
    }

    fn open_loop_beats(short: Option<[f64; 2]>) {
        // Laser noise only, open loop, a Doppler polynomial per arm, 1 kHz so the light
        // returns many times within the run: each beat is laser - (Lagrange-delayed laser)
        // - D_1j(t), to rounding.
        let mut cfg = lisa(80.0);
        cfg.sample_rate_hz = 1e3;
        cfg.lock_time_s = f64::INFINITY;
        cfg.sources = Sources::MASTER_LASER;
        let spec = cfg.two_arm.as_mut().unwrap();
        if let Some([tau_13, tau_12]) = short {
            spec.arms = armlock::sensor::Arms { tau_13, tau_12 };
        }
        spec.doppler = [
            ArmDopplerInput::Poly(vec![1.5e7, 2e3, -3.0]),
            ArmDopplerInput::Poly(vec![-1.4e7]),
        ];
        let arms = spec.arms;
        let dop = spec.doppler.clone();
        let mut sink = VecSink::default();
        let sim = Simulation::new(&cfg).unwrap();
        assert_eq!(
            sim.run(3, &mut sink, Control::default()).unwrap(),
            Outcome::Completed
        );
        let laser = sink.channel(ch2::LASER);
        assert_eq!(laser, sink.channel(ch2::LASER_FREE));
        let eps = f64::EPSILON;
        for (j, (tau, chan, dchan)) in [
            (arms.tau_13, ch2::BEAT_13, ch2::DOPPLER_13),
            (arms.tau_12, ch2::BEAT_12, ch2::DOPPLER_12),
        ]
        .into_iter()
        .enumerate()
        {
            let rt = 2.0 * tau * cfg.sample_rate_hz;
            let beat = sink.channel(chan);
            for n in (0..laser.len()).step_by(7) {
                let t = n as f64 / cfg.sample_rate_hz;
                let d = dop[j].at(t);
                assert!((sink.frames[n][dchan] - d).abs() <= 4.0 * eps * d.abs());
                let (del, mag) = delayed(&laser, n, rt);
                let want = laser[n] - del - d;
                let tol = 200.0 * eps * (laser[n].abs() + mag + d.abs());
                let err = (beat[n] - want).abs();
                assert!(
                    err <= tol,
                    "arm {j} n {n}: {} vs {want} (tol {tol})",
                    beat[n]
                );
            }
        }
        // Noise off entirely: the beats are exactly minus the Doppler.
        cfg.sources = Sources::NONE;
        let mut sink = VecSink::default();
        Simulation::new(&cfg)
            .unwrap()
            .run(3, &mut sink, Control::default())
            .unwrap();
        for (n, f) in sink.frames.iter().enumerate().step_by(13) {
            let t = n as f64 / cfg.sample_rate_hz;
            assert_eq!(f[ch2::BEAT_13], -dop[0].at(t));
            assert_eq!(f[ch2::BEAT_12], -dop[1].at(t));
        }
    }

    #[test]
    #[ignore = "headline run: 1000 s of lisa-mdal at 100 kHz (1e8 samples)"]
    fn headline_1000_s_run() {
        let cfg = lisa(1000.0);
        let sim = Simulation::new(&cfg).unwrap();
        let Some(t) = sim.model::<TwoArm>() else {
            panic!("two-arm")
        };
        let skip = (700.0 * cfg.sample_rate_hz) as u64;
        let mut sink = Laser(Vec::with_capacity((cfg.samples() - skip) as usize), skip);
        let t0 = Instant::now();
        let out = sim.run(1, &mut sink, Control::default()).unwrap();
        let wall = t0.elapsed().as_secs_f64();
        let peak = sink.0.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        println!("1000 s: {out:?} in {wall:.1} s, max |laser| over 700-1000 s {peak:.3e} Hz");
        for (band, seg) in [
            ((0.3, 1.0), 1_000_000),
            ((100.0, 200.0), 100_000),
            ((500.0, 600.0), 100_000),
            ((1000.0, 1100.0), 100_000),
            ((4000.0, 4100.0), 100_000),
            ((10e3, 10.1e3), 100_000),
        ] {
            println!(
                "  band {band:?}: {:?}",
                check_band(t, &sink.0, cfg.sample_rate_hz, seg, band, None)
            );
        }
        assert_eq!(out, Outcome::Completed);
    }

    /// Keeps the laser channel after `skip` samples.
    struct Laser(Vec<f64>, u64);
    impl FrameSink for Laser {
        fn push(&mut self, f: &Frame) -> armlock::Result<()> {
            if self.1 == 0 {
                self.0.push(f[ch2::LASER]);
            } else {
                self.1 -= 1;
            }
            Ok(())
        }
    }

    /// Band power of the Welch estimate vs the integral of the predicted PSD, and the
    /// chi-square bounds (z = 4.5) of the estimate. With `startup`, the bounds are about the
    /// ratio the start-up residual leaves (the band average of `Startup::factor`, weighted
    /// by the comb-averaged PSD on a 0.1 Hz grid), returned too, with the comb-averaged
    /// PSD's band power over the fine-grid integral's.
    fn check_band(
        t: &armlock::sim::two_arm::TwoArm,
        x: &[f64],
        fs: f64,
        nperseg: usize,
        band: (f64, f64),
        startup: Option<&Startup>,
    ) -> (f64, f64, f64, f64, f64) {
        let cfg = WelchConfig {
            nperseg: Some(nperseg),
            detrend: Detrend::Linear,
            ..WelchConfig::default()
        };
        let s = welch(x, fs, &cfg).unwrap();
        let idx: Vec<usize> = (0..s.f.len())
            .filter(|&i| s.f[i] >= band.0 && s.f[i] < band.1)
            .collect();
        let df = s.resolution_hz[idx[0]];
        let est: f64 = idx.iter().map(|&i| s.psd[i]).sum::<f64>() * df;
        // The prediction integrated over the same bins (midpoint rule, 20 points per null:
        // they are 1/tbar = 0.03 Hz apart).
        let (lo, hi) = (s.f[idx[0]] - df / 2.0, s.f[*idx.last().unwrap()] + df / 2.0);
        let m = ((hi - lo) / 1.5e-3).ceil() as usize;
        let h = (hi - lo) / m as f64;
        let pred: f64 = (0..m)
            .map(|k| t.predicted_asd(lo + (k as f64 + 0.5) * h).powi(2) * h)
            .sum();
        // Independent chi-square variables: k_eff averages per bin, Hann bins correlated
        // with their neighbours (count every other one).
        // (The band's power is uneven where the loop's 2 Hz structure is sharp: the
        // degrees of freedom from the bins' spread, `2 / rel_sigma^2`.)
        let p: Vec<f64> = idx.iter().map(|&i| s.psd[i]).collect();
        let nu = (2.0 * s.eff_averages[idx[0]] * idx.len() as f64 / 2.0)
            .min(2.0 / band_rel_sigma(&p, s.eff_averages[idx[0]]).powi(2));
        let (lo_b, hi_b) = (
            chi2_quantile_wh(nu, -4.5) / nu,
            chi2_quantile_wh(nu, 4.5) / nu,
        );
        let r = est / pred;
        let (mut expected, mut comb) = (1.0, f64::NAN);
        if let Some(su) = startup {
            let (c, e) = su.band_prediction(t, lo, hi);
            expected = e;
            comb = c / pred;
            // The reference is the comb average in closed form: the 1.5 mHz grid does not
            // resolve the teeth where the gain is high (0.1 mHz wide at 150 Hz), and samples
            // them with an error of ~2 % over a 100 Hz band there.
            return (est / c, lo_b * expected, hi_b * expected, expected, comb);
        }
        (r, lo_b, hi_b, expected, comb)
    }

    #[test]
    fn locked_laser_follows_the_discrete_closed_loop() {
        // 250 s of lisa-mdal-e (stable; lisa-mdal's slow mode is invisible here, but its
        // |b| > 1 strips beside the nulls make the start-up series below grow) at 100 kHz,
        // every source on, the loop closed from the first sample; the laser after 100 s.
        // The light returned before a round trip is the laser's zero history, so where the
        // loop gain is high the estimate is below the stationary prediction by the start-up
        // residual, which report::lisa_sim::Startup computes (the truncated series of
        // round trips): each band must be within the chi-square bounds of that expectation.
        let d = Design::preset("lisa-mdal-e").expect("preset");
        let mut cfg = SimConfig::from_design(&d, Model::TwoArm, 250.0, 1).expect("config");
        cfg.lock_time_s = 0.0;
        let sim = Simulation::new(&cfg).unwrap();
        let Some(t) = sim.model::<TwoArm>() else {
            panic!("two-arm")
        };
        let skip_s = 100.0;
        let skip = (skip_s * cfg.sample_rate_hz) as u64;
        let mut sink = Laser(Vec::with_capacity((cfg.samples() - skip) as usize), skip);
        let t0 = Instant::now();
        let out = sim.run(5, &mut sink, Control::default()).unwrap();
        let wall = t0.elapsed().as_secs_f64();
        assert_eq!(out, Outcome::Completed);
        let x = &sink.0[..];
        let arms = cfg.two_arm.as_ref().unwrap().arms;
        let su = Startup::new(
            [2.0 * arms.tau_13, 2.0 * arms.tau_12],
            skip_s,
            cfg.duration_s,
            1.0,
        );
        let mut ratios = Vec::new();
        for band in [
            (100.0, 200.0),
            (500.0, 600.0),
            (1000.0, 1100.0),
            (2000.0, 2100.0),
            (4000.0, 4100.0),
            (10e3, 10.1e3),
        ] {
            let r = check_band(t, x, cfg.sample_rate_hz, 100_000, band, Some(&su));
            ratios.push((band, r));
        }
        // The low band with 10 s segments (0.1 Hz bins): suppressed by |L| ~ 1e3, where the
        // start-up's words are all but equal to one another; compared with the stationary
        // prediction (the comb average does not hold there either).
        ratios.push((
            (0.3, 1.0),
            check_band(t, x, cfg.sample_rate_hz, 1_000_000, (0.3, 1.0), None),
        ));
        println!("two-arm locked ASD, 250 s at 100 kHz in {wall:.1} s: {ratios:?}");
        for &(band, (r, lo, hi, expected, comb)) in &ratios {
            assert!(
                r > lo && r < hi,
                "band {band:?}: ratio {r} outside [{lo}, {hi}] (start-up {expected})"
            );
            // (`comb`, the closed-form comb average over the 1.5 mHz grid's integral, is
            // printed: that grid does not resolve the teeth where the gain is high; on a
            // 1e-6 Hz grid over 150-152 Hz the two agree to 1e-4.)
            let _ = comb;
        }
        // The start-up matters where the gain is high, and is resolved there: the
        // 100-200 Hz band is expected well below 1 (and measured so, above).
        assert!(ratios[0].1 .3 < 0.9, "{:?}", ratios[0]);
    }

    #[test]
    fn same_seed_same_frames() {
        let cfg = lisa(0.3);
        let sim = Simulation::new(&cfg).unwrap();
        let run = |seed| {
            let mut s = VecSink::default();
            sim.run(seed, &mut s, Control::default()).unwrap();
            s.frames
        };
        let (a, b, c) = (run(9), run(9), run(10));
        assert!(a
            .iter()
            .zip(&b)
            .all(|(x, y)| x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits())));
        assert_ne!(a, c);
    }

    fn err_of(cfg: &SimConfig) -> String {
        Simulation::new(cfg).unwrap_err().to_string()
    }

    #[test]
    fn bad_input_names_the_key() {
        for bad in [0.0, -1.0, f64::NAN, 1e9] {
            let mut c = lisa(1.0);
            c.two_arm.as_mut().unwrap().arms.tau_12 = bad;
            let e = err_of(&c);
            assert!(e.contains("two_arm.arms.tau_12"), "{bad}: {e}");
        }
        let mut c = lisa(1e30);
        c.duration_s = 1e30;
        assert!(err_of(&c).contains("duration_s"));
        let mut c = lisa(1.0);
        c.two_arm.as_mut().unwrap().loop_delay_s = f64::NAN;
        assert!(err_of(&c).contains("two_arm.loop_delay_s"));
        // A series shorter than the run.
        let mut c = lisa(10.0);
        c.two_arm.as_mut().unwrap().doppler[1] = ArmDopplerInput::Series {
            t0: 0.0,
            dt: 1.0,
            values: std::sync::Arc::new(vec![0.0; 5]),
            source: "x.csv".into(),
        };
        assert!(err_of(&c).contains("doppler.arm_12"));
        // The CSV reader: a missing column, a bad number, uneven times.
        let cols = ["a13".to_string(), "a12".to_string()];
        let key = |k: &str| format!("d.toml: doppler.{k}");
        let e = read_csv("time_s,a13\n0,1\n1,2\n", "x.csv", &cols, &key).unwrap_err();
        assert!(e.to_string().contains("doppler.column_12"), "{e}");
        assert!(e.to_string().contains("a12"), "{e}");
        let e = read_csv("time_s,a13,a12\n0,1,2\n1,x,2\n", "x.csv", &cols, &key).unwrap_err();
        assert!(e.to_string().contains("line 3"), "{e}");
        let e = read_csv(
            "time_s,a13,a12\n0,1,2\n1,1,2\n3,1,2\n",
            "x.csv",
            &cols,
            &key,
        );
        assert!(e.unwrap_err().to_string().contains("uniformly"));
        let ok = read_csv("# c\ntime_s,a13,a12\n0,1,2\n2,3,4\n", "x.csv", &cols, &key).unwrap();
        assert_eq!(ok[0].at(1.0), 2.0);
        assert_eq!(ok[1].at(1.5), 3.5);
        // The design's [doppler] section.
        let base = include_str!("../../designs/lisa-mdal.toml");
        for (extra, k) in [
            ("[doppler]\npoly_13_hz = [nan]\n", "doppler.poly_13_hz"),
            (
                "[doppler]\npoly_12_hz = [1, 2, 3, 4, 5]\n",
                "doppler.poly_12_hz",
            ),
            (
                "[doppler]\ncsv = \"a.csv\"\npoly_13_hz = [1]\n",
                "doppler.csv",
            ),
            ("[doppler]\nfoo = 1\n", "foo"),
        ] {
            let e = Design::from_toml_str(&format!("{base}\n{extra}"), "d.toml").unwrap_err();
            assert!(e.to_string().contains(k), "{extra}: {e}");
        }
        let d = Design::from_toml_str(
            &format!("{base}\n[doppler]\ncsv = \"/nonexistent/o.csv\"\n"),
            "d.toml",
        )
        .unwrap();
        let e = SimConfig::from_design(&d, Model::Hifi, 1.0, 1).unwrap_err();
        assert!(e.to_string().contains("doppler.csv"), "{e}");
    }
}
