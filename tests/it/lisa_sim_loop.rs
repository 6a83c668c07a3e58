//! The two-arm model's discrete loop (src/sim/two_arm.rs) against the continuous
//! `TwoArmLoop`, with the discretisation predicted from the continuous pieces: the bilinear
//! map reads the continuous filters at `f_a = (fs/pi) tan(pi f/fs)`, the loop delay is a
//! whole sample and a linear interpolation, the arms are order-31 Lagrange (exact here).

use armlock::design::Design;
use armlock::sensor::Sensor;
use armlock::sim::two_arm::TwoArm;
use armlock::sim::{Model, SimConfig, Simulation};
use num_complex::Complex64;
use std::f64::consts::PI;

fn lisa(name: &str) -> SimConfig {
    let d = Design::preset(name).expect("preset");
    SimConfig::from_design(&d, Model::TwoArm, 1.0, 1).expect("config")
}

#[test]
fn discrete_loop_matches_the_continuous_one_in_band() {
    // Bilinear warping ~ (pi f/fs)^2/3 and the Lagrange error are far below 1e-6 up to
    // 1 Hz, so there the discrete loop the model realises equals TwoArmLoop.
    let sim = Simulation::new(&lisa("lisa-mdal")).unwrap();
    let Some(t) = sim.model::<TwoArm>() else {
        panic!("a two-arm design runs the two-arm model")
    };
    assert!((t.loop_delay_samples() - 1.2305164769729844).abs() < 1e-9);
    for f in [1e-5, 3e-3, 0.1, 0.77, 1.0] {
        let (ld, lc) = (t.open_loop(f), t.continuous_loop().open_loop(f));
        let r = (ld / lc - 1.0).norm();
        assert!(r < 1e-6, "f {f}: discrete {ld} continuous {lc} ({r})");
    }
}

/// The highest unity-gain crossing of `l` below `f_top` (where its envelope is 1: no
/// crossing above), scanned down in 1e-4 Hz steps (at most 20 Hz), then bisected 60 times
/// (to 1e-22 Hz), and the phase margin there (deg).
fn last_crossing(l: &dyn Fn(f64) -> Complex64, f_top: f64) -> (f64, f64) {
    let g = |f: f64| l(f).norm() - 1.0;
    let h = 1e-4;
    let mut hi = f_top;
    while g(hi - h) < 0.0 {
        hi -= h;
        assert!(
            hi > f_top - 20.0,
            "no crossing within 20 Hz below {f_top} Hz"
        );
    }
    let mut lo = hi - h;
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if g(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo, margin(l(lo)))
}

/// Phase margin (deg) of a loop value on the unit circle.
fn margin(l: Complex64) -> f64 {
    180.0 - l.arg().abs().to_degrees()
}

/// The lowest unity-gain crossing (bisected in log f between 1e-7 and 1e-4 Hz).
fn first_crossing(l: &dyn Fn(f64) -> Complex64) -> f64 {
    let (mut lo, mut hi) = (1e-7f64, 1e-4f64);
    for _ in 0..100 {
        let mid = (lo * hi).sqrt();
        if l(mid).norm() < 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// Solves `env(f) = 1` for a decreasing `env` in `[lo, hi]` (bisection).
fn solve(env: &dyn Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if env(mid) > 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

#[test]
fn discrete_loop_is_the_continuous_one_warped_and_delayed() {
    for name in ["lisa-mdal", "lisa-mdal-e"] {
        let cfg = lisa(name);
        let spec = cfg.two_arm.clone().unwrap();
        let fs = cfg.sample_rate_hz;
        let sim = Simulation::new(&cfg).unwrap();
        let Some(t) = sim.model::<TwoArm>() else {
            panic!("two-arm")
        };
        // The prediction, from the continuous pieces only: controller and sensor mapping at
        // the warped frequency, the arms' exact round trips, and the loop delay D = tau fs
        // (Table 8: 1.2305 samples) as z^-k (1 - a + a z^-1), k = floor(D), a = D - k.
        let d = spec.loop_delay_s * fs;
        let (k, a) = (d.floor(), d - d.floor());
        let warp = |f: f64| fs / PI * (PI * f / fs).tan();
        let zd = |f: f64| {
            let w = 2.0 * PI * f / fs;
            Complex64::from_polar(1.0, -w * k) * ((1.0 - a) + a * Complex64::from_polar(1.0, -w))
        };
        let [t13, t12] = [2.0 * spec.arms.tau_13, 2.0 * spec.arms.tau_12];
        let arm = |f: f64, tr: f64| 1.0 - Complex64::from_polar(1.0, -2.0 * PI * f * tr);
        let predicted = |f: f64| {
            let fa = warp(f);
            let [ma, mb] = spec.sensor.mapping(Complex64::new(0.0, 2.0 * PI * fa));
            cfg.controller.eval_hz(fa) * (ma * arm(f, t13) + mb * arm(f, t12)) * zd(f)
        };
        // Equal to rounding: the bilinear map is an exact substitution, so what differs is
        // the rounding of ~30 second-order sections (a few eps each) and the Lagrange
        // remainder, below 1e-13 at 0.5 rad/sample (8 kHz) and ~2e-14 at the last crossing
        // (docs/lisa-sim.md). 1e-9 leaves four orders for the sections' conditioning.
        for f in [1.0, 37.3, 1e3, 4.4e3, 1.25e4, 1.3e4, 1.46e4] {
            let r = (t.open_loop(f) / predicted(f) - 1.0).norm();
            assert!(r < 1e-9, "{name} f {f}: discrete/predicted - 1 = {r:e}");
        }
        // Against the continuous loop, from its parts: near 13 kHz the sensor is
        // a P_13 + b P_12 with a ~ b ~ H_+ (F_C ~ 0; H_- = E F_D/(s dtau) <= 5e-5 and in
        // quadrature), so |L| <= 2 (|a| + |b|) |G| (times the interpolator's
        // |1 - a + a z^-1| in the discrete loop), reached once per 1/tbar = 0.03 Hz where
        // the arms' phases align (every 1/(2 dtau) = 1.96 Hz), with the phase of
        // G (a + b) Z_D there. So the last crossing lies just below where that envelope is 1
        // (`last_crossing` scans down from there in 1e-4 Hz steps, 0.02 rad of a tooth:
        // it finds any tooth whose peak exceeds 1 by 1.4e-5). At the crossing the
        // envelope is >= 1 (to the 1e-9 above) and above 1 by at most its fall over one alignment period
        // (slope ~0.8/f: 1.3e-4), the misalignment psi within a tooth (psi^2/16, psi <=
        // 0.05 rad: 1.6e-4) and the scan's 1.4e-5: 1e-3 bounds it. On the tooth's flank
        // the sensor's phase is off by at most sqrt(2 x 1e-3) rad = 2.6 deg: 3 deg bounds
        // the margin.
        let c = t.continuous_loop();
        // The envelope 2 (|a| + |b|) |G| with the phase of G (a + b), at the controller's
        // and sensor's frequency `fa`.
        let env = |fa: f64| {
            let [ma, mb] = spec.sensor.mapping(Complex64::new(0.0, 2.0 * PI * fa));
            let g = cfg.controller.eval_hz(fa);
            let phase = (g * (ma + mb)).arg();
            Complex64::from_polar(2.0 * (ma.norm() + mb.norm()) * g.norm(), phase)
        };
        let env_c = |f: f64| env(f);
        let env_d = |f: f64| {
            let w = 2.0 * PI * f / fs;
            env(warp(f)) * ((1.0 - a) + a * Complex64::from_polar(1.0, -w))
        };
        let (fd, fc) = (
            solve(&|f| env_d(f).norm(), 5e3, 3e4),
            solve(&|f| env_c(f).norm(), 5e3, 3e4),
        );
        let (ud, pd) = last_crossing(&|f| t.open_loop(f), fd);
        let (up, pp) = last_crossing(&predicted, fd);
        let (uc, pc) = last_crossing(&|f| c.open_loop(f), fc);
        // The prediction's crossing: the same to what the 1e-9 above moves it, dF/F =
        // (dL/L) / |slope| with |d ln|L| / d ln f| > 0.1 (below): 1e-8.
        assert!(
            (ud / up - 1.0).abs() < 1e-8,
            "{name}: {ud} vs predicted {up}"
        );
        assert!(
            (pd - pp).abs() < 1e-6,
            "{name}: margin {pd} vs predicted {pp}"
        );
        for (what, u, p, env, delay) in [
            (
                "discrete",
                ud,
                pd,
                &env_d as &dyn Fn(f64) -> Complex64,
                k / fs,
            ),
            ("continuous", uc, pc, &env_c, spec.loop_delay_s),
        ] {
            let e = env(u);
            assert!(
                (1.0 - 1e-8..1.0 + 1e-3).contains(&e.norm()),
                "{name} {what}: envelope {} at the last crossing {u} Hz",
                e.norm()
            );
            // The phase: the envelope's, and the whole delay (k samples; the continuous
            // loop's tau) as e^{-i 2 pi f delay}.
            let want = margin(e * Complex64::from_polar(1.0, -2.0 * PI * u * delay));
            assert!(
                (p - want).abs() < 3.0,
                "{name} {what}: margin {p} vs {want}"
            );
        }
        // The shift itself: both envelopes solved for 1, their ratio is the discrete
        // crossing's over the continuous one's, to the envelope bound over the slope.
        let slope = |env: &dyn Fn(f64) -> Complex64, f: f64| {
            ((env(f * 1.001).norm() / env(f / 1.001).norm()).ln() / (2.0 * 1.001f64.ln())).abs()
        };
        let tol = 1e-3 / slope(&env_d, fd).min(slope(&env_c, fc));
        assert!(tol < 1e-2, "{name}: slope too flat for the bound ({tol})");
        assert!(
            ((ud / uc) / (fd / fc) - 1.0).abs() < 2.0 * tol,
            "{name}: crossings {ud} / {uc} Hz = {}, envelopes {fd} / {fc} Hz = {}",
            ud / uc,
            fd / fc
        );
        println!(
            "{name}: last crossing discrete {ud:.2} Hz ({pd:.2} deg), predicted {up:.2} Hz, \
             continuous {uc:.2} Hz ({pc:.2} deg); envelopes {fd:.2} / {fc:.2} Hz"
        );

        // The low end: same gain at 3 mHz, same lower UGF.
        let (gd, gc) = (t.open_loop(3e-3).norm(), c.open_loop(3e-3).norm());
        assert!((gd / gc - 1.0).abs() < 1e-9, "{gd} {gc}");
        let (ld, lc) = (
            first_crossing(&|f| t.open_loop(f)),
            first_crossing(&|f| c.open_loop(f)),
        );
        assert!((ld / lc - 1.0).abs() < 1e-9, "{ld} {lc}");
    }
}
