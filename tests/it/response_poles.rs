//! Growing closed-loop poles: checked on the exact transcendental equation, independently of
//! the code's own residual, and against the Nyquist count.

use crate::common::response::*;
use armlock::response::{frequency_grid, growing_poles, nyquist, Arm, GridSettings, Loop};
use num_complex::Complex64;
use std::f64::consts::PI;

#[test]
fn delayed_integrator_above_critical_gain_has_one_growing_pair() {
    let t = 2e-3;
    let kc = PI / (2.0 * t);
    for (factor, expect) in [(0.99, 0usize), (1.01, 2), (1.2, 2), (5.5, 4)] {
        let k = factor * kc;
        let lp = Loop::new(integrator(k), Arm::Unity).with_extra_delay(t);
        let ps = growing_poles(&lp, 8);
        assert_eq!(ps.count(), expect, "K = {factor} Kc: {ps:?}");
        let v = nyquist(&lp, &frequency_grid(&GridSettings::default(), &[])).unwrap();
        assert_eq!(
            v.encirclements as usize,
            ps.count(),
            "Nyquist vs roots at {factor}"
        );
        for p in &ps.poles {
            // Exact equation s e^{sT} + K = 0, evaluated here independently.
            let s = Complex64::new(p.re, p.im);
            let r = (s * (s * t).exp() + k).norm() / k;
            assert!(r < 1e-10, "residual {r}");
            assert!(p.re > 0.0 && (p.efold_s - 1.0 / p.re).abs() < 1e-12 / p.re);
        }
        if factor == 1.01 {
            // Just above the boundary: the pair sits just right of +-i pi/(2T) and grows slowly.
            let p = ps.poles[0];
            assert!(rel(p.im.abs(), PI / (2.0 * t)) < 0.02, "{p:?}");
            assert!(p.re * t < 0.02);
        }
    }
}

#[test]
fn table2_growing_pair_near_1p6_mhz() {
    let lp = Loop::arm_locking(table2(), TAU);
    let ps = growing_poles(&lp, 6);
    assert_eq!(ps.count(), 2, "{ps:?}");
    let p = ps.poles[0];
    // docs/model.md: a pair near 1.6 mHz, e-folding roughly 440 s ("several hundred").
    assert!(p.f_hz > 1.4e-3 && p.f_hz < 1.8e-3, "{p:?}");
    assert!(p.efold_s > 300.0 && p.efold_s < 600.0, "{p:?}");
    assert!(p.approx_valid);
    assert!(
        (ps.poles[1].im + p.im).abs() < 1e-9 * p.im.abs(),
        "conjugate pair"
    );
    // Exact equation 1 + G(s)(1 - e^{-s tau}) = 0 at the polished root.
    let s = Complex64::new(p.re, p.im);
    let g = table2().eval(s);
    assert!((1.0 + g * (1.0 - (-s * TAU).exp())).norm() < 1e-8);
    let v = nyquist(
        &lp,
        &frequency_grid(&GridSettings::default(), &lp.nulls(1e5)),
    )
    .unwrap();
    assert_eq!(v.encirclements, 2);
}

#[test]
fn grace_fo_has_no_growing_pole() {
    let lp = Loop::arm_locking(grace_fo(), TAU);
    let ps = growing_poles(&lp, 6);
    assert_eq!(ps.count(), 0, "{ps:?}");
}

#[test]
fn extra_delay_beyond_the_delay_margin_destabilises_grace_fo() {
    use armlock::response::{stability_margins, MarginSettings};
    let lp0 = Loop::arm_locking(grace_fo(), TAU);
    let m = stability_margins(&lp0, &MarginSettings::default());
    let dm = m.min_delay_margin.unwrap();
    let grid = frequency_grid(&GridSettings::default(), &lp0.nulls(1e5));
    // Just below the smallest delay margin: still stable.
    let below = lp0.clone().with_extra_delay(0.95 * dm.delay_margin_s);
    assert!(nyquist(&below, &grid).unwrap().stable);
    assert_eq!(growing_poles(&below, 6).count(), 0);
    // Just above: a pair grows near that crossing (2.57 kHz), where |s| tau ~ 29 and the
    // Pade seed is useless, so the roots must come from the axis seeds.
    let t = 1.05 * dm.delay_margin_s;
    let above = lp0.clone().with_extra_delay(t);
    let v = nyquist(&above, &grid).unwrap();
    assert_eq!(v.encirclements, 2);
    let ps = growing_poles(&above, 6);
    assert_eq!(ps.count(), 2, "{ps:?}");
    for p in &ps.poles {
        assert!(rel(p.f_hz, dm.f) < 0.05, "{p:?} vs crossing {}", dm.f);
        let s = Complex64::new(p.re, p.im);
        let l = grace_fo().eval(s) * (1.0 - (-s * TAU).exp()) * (-s * t).exp();
        assert!((1.0 + l).norm() < 1e-8);
    }
    // Twice the margin: more pairs, and the two methods still agree.
    let twice = lp0.with_extra_delay(2.0 * dm.delay_margin_s);
    let v = nyquist(&twice, &grid).unwrap();
    assert!(v.encirclements >= 4);
    assert_eq!(growing_poles(&twice, 6).count(), v.encirclements as usize);
}
