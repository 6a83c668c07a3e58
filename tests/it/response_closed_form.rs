//! Closed-form checks of the figures of merit and the Nyquist verdict on simple loops.

use crate::common::response::*;
use armlock::response::{
    arm_magnitude, arm_nulls, frequency_grid, nyquist, stability_margins, Arm, GridSettings, Loop,
    MarginSettings,
};
use std::f64::consts::PI;

#[test]
fn integrator_crosses_at_fc_with_90_deg() {
    let fc = 3.7;
    let lp = Loop::new(integrator(2.0 * PI * fc), Arm::Unity);
    let m = stability_margins(&lp, &MarginSettings::default());
    assert_eq!(m.crossings.len(), 1);
    let c = m.lower_ugf.unwrap();
    assert!(rel(c.f, fc) < 1e-9, "{}", c.f);
    assert!((c.phase_margin_deg - 90.0).abs() < 1e-9);
    assert!((c.arg_l_deg + 90.0).abs() < 1e-9);
    // Infinite gain margin: no phase crossing at all.
    assert!(m.phase_crossings.is_empty());
    assert!(m.gain_margin.is_none());
    let v = nyquist(&lp, &frequency_grid(&GridSettings::default(), &[])).unwrap();
    assert!(
        v.stable && v.encirclements == 0 && v.origin_poles == 1,
        "{v:?}"
    );
}

#[test]
fn integrator_with_delay_margins_are_exact() {
    let fc = 10.0;
    let wc = 2.0 * PI * fc;
    let t = 5e-3;
    let lp = Loop::new(integrator(wc), Arm::Unity).with_extra_delay(t);
    let m = stability_margins(&lp, &MarginSettings::default());
    assert_eq!(m.crossings.len(), 1);
    let c = m.lower_ugf.unwrap();
    assert!(rel(c.f, fc) < 1e-9);
    let pm = 90.0 - (wc * t).to_degrees();
    assert!(
        (c.phase_margin_deg - pm).abs() < 1e-8,
        "{} vs {pm}",
        c.phase_margin_deg
    );
    let dm = PI / (2.0 * wc) - t;
    assert!(
        rel(c.delay_margin_s, dm) < 1e-8,
        "{} vs {dm}",
        c.delay_margin_s
    );
    // First phase crossover at w180 = pi / (2T), gain margin w180 / wc.
    let w180 = PI / (2.0 * t);
    let pc = m.phase_crossings[0];
    assert!(rel(pc.f, w180 / (2.0 * PI)) < 1e-9, "{}", pc.f);
    assert!(rel(pc.gain_margin, w180 / wc) < 1e-9);
    // Later phase crossings at w = (pi/2 + 2 pi k) / T, each with a larger margin.
    for (k, p) in m.phase_crossings.iter().enumerate().take(5) {
        let w = (PI / 2.0 + 2.0 * PI * k as f64) / t;
        assert!(rel(p.f, w / (2.0 * PI)) < 1e-9, "k={k} {}", p.f);
    }
    assert_eq!(m.gain_margin.unwrap().f, pc.f);
}

fn delayed_integrator_verdict(k: f64, t: f64) -> armlock::response::NyquistVerdict {
    let lp = Loop::new(integrator(k), Arm::Unity).with_extra_delay(t);
    let grid = frequency_grid(&GridSettings::default(), &[]);
    nyquist(&lp, &grid).unwrap()
}

#[test]
fn stability_boundary_of_delayed_integrator() {
    let t = 2e-3;
    let kc = PI / (2.0 * t);
    let below = delayed_integrator_verdict(0.99 * kc, t);
    assert!(below.stable, "{below:?}");
    let above = delayed_integrator_verdict(1.01 * kc, t);
    assert!(!above.stable, "{above:?}");
    assert_eq!(above.encirclements, 2, "one complex pair");
    // Far above: K = 5 kc puts (pi/2 + 2 pi) / T ... also unstable, two pairs at K > 5 pi/(2T).
    let far = delayed_integrator_verdict(5.5 * kc, t);
    assert_eq!(far.encirclements, 4, "{far:?}");
}

#[test]
fn arm_nulls_are_at_n_over_tau_and_resolved_by_the_grid() {
    let tau = TAU;
    let nulls = arm_nulls(tau, 1e5);
    assert_eq!(nulls.len(), (1e5 * tau).floor() as usize);
    for (i, f) in nulls.iter().enumerate() {
        assert!(rel(*f, (i + 1) as f64 / tau) < 1e-15);
        // |T_arm| vanishes there (exact evaluation), and follows 2|sin(pi f tau)| around it.
        let arm = Arm::Delay { tau };
        let t = arm.eval(num_complex::Complex64::new(0.0, 2.0 * PI * f));
        assert!(t.norm() < 1e-12 * (i + 1) as f64, "{}", t.norm());
        for x in [0.3, 0.5, 0.999, 1.001, 1.2] {
            let g = f * x;
            let e = arm
                .eval(num_complex::Complex64::new(0.0, 2.0 * PI * g))
                .norm();
            assert!((e - arm_magnitude(tau, g)).abs() < 1e-12);
        }
    }
    assert!(rel(nulls[0], 555.555_555_555_555_6) < 1e-12);
    // The grid brackets every null with points within 1e-9 relative on both sides.
    let s = GridSettings::default();
    let grid = frequency_grid(&s, &nulls);
    assert!(grid.windows(2).all(|w| w[1] > w[0]));
    for f in &nulls {
        let i = grid.partition_point(|g| g < f);
        let (lo, hi) = (grid[i - 1], grid[i]);
        assert!(
            (f - lo) / f <= 1.01e-9 && (hi - f) / f <= 1.01e-9,
            "{lo} {f} {hi}"
        );
        // |T_arm| at the innermost points is tiny: nothing between them can be missed.
        assert!(arm_magnitude(tau, lo) < 1e-8 * nulls.len() as f64);
    }
}
