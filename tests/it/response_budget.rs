//! Noise budget: the paths in closed form, and docs/model.md's claim that the repeater residual
//! (about 1.1 Hz/sqrt(Hz) white, amplified by 1/|T_arm|) dominates near 1 to 3 Hz.

use crate::common::response::*;
use armlock::response::{arm_magnitude, noise_budget, BudgetInputs, Loop};

#[test]
fn repeater_residual_dominates_near_1_to_3_hz() {
    let lp = Loop::arm_locking(grace_fo(), TAU);
    let f: Vec<f64> = (0..=40)
        .map(|i| 10f64.powf(-0.1 + i as f64 * 0.015))
        .collect(); // 0.8..3.2 Hz
    let b = noise_budget(&lp, &BudgetInputs::default(), &f);
    let term = |name: &str, i: usize| b.curve(name)[i];
    for (i, &fi) in f.iter().enumerate() {
        let l = lp.open_loop(fi).norm();
        // Master laser: exactly |1/(1+L)| * 40 kHz / f.
        let ml = lp.closed_loop(fi).norm() * 40e3 / fi;
        assert!(rel(term("master_laser", i), ml) < 1e-12);
        // Repeater residual: (40e3/f) |1/(1+G_r A)| ~ 40e3/35e3 Hz/sqrt(Hz) white (to
        // (f/35 kHz)^2), through |G/(1+L)| ~ 1/|T_arm| (to 1/|L|).
        let white = 40e3 / 35e3;
        let approx = white / arm_magnitude(TAU, fi);
        assert!(
            rel(term("repeater_residual", i), approx) < 2.0 / l + 1e-6,
            "{fi}: {} vs {approx}",
            term("repeater_residual", i)
        );
        if (1.0..=3.0).contains(&fi) {
            assert_eq!(b.dominant(i).0, "repeater_residual", "at {fi} Hz: {b:?}");
        }
        // Total is the RSS of the sources.
        let rss = (ml * ml
            + term("repeater_residual", i).powi(2)
            + term("master_shot", i).powi(2)
            + term("repeater_shot", i).powi(2))
        .sqrt();
        assert!(rel(b.total[i], rss) < 1e-12);
        // Shot: 43 uHz/sqrt(Hz) * f through |G/(1+L)|.
        let ms = lp.controller_closed(fi).norm() * 43e-6 * fi;
        assert!(rel(term("master_shot", i), ms) < 1e-12);
    }
}
