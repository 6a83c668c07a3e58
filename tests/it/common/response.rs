//! Shared helpers for the response tests: the presets built by hand from docs/model.md's Table II
//! (zpk convention: a stage `k prod(s + 2 pi z) / prod(s + 2 pi p)`, roots at `-2 pi f_Hz`),
//! independently of the design-file code.

use armlock::lti::Lti;
use num_complex::Complex64;
use std::f64::consts::PI;

pub fn zpk_hz(k: f64, zeros_hz: &[f64], poles_hz: &[f64]) -> Lti {
    let r = |f: &f64| Complex64::new(-2.0 * PI * f, 0.0);
    Lti::Zpk {
        k,
        zeros: zeros_hz.iter().map(r).collect(),
        poles: poles_hz.iter().map(r).collect(),
    }
}

pub const G3_K: [f64; 9] = [
    99.0, 147.0, 218.0, 323.0, 480.0, 713.0, 1.06e3, 1.57e3, 2.33e3,
];
pub const G3_P: [f64; 9] = [
    50.0, 105.0, 221.0, 463.0, 972.0, 2.04e3, 4.29e3, 9.01e3, 1.89e4,
];
pub const TAU: f64 = 1.8e-3;

/// `G0 * G1^2 * (G2 + G3) * G4 * G5^2` (with G3) or the economized `G0 G1^2 G2 G4 G5^2`.
pub fn controller(stage1_pole_hz: f64, with_g3: bool) -> Lti {
    let g0 = Lti::gain(3.0);
    let g1 = zpk_hz(1.0, &[0.1, 100.0], &[stage1_pole_hz, 3.0]);
    let g2 = zpk_hz(251.0, &[], &[1.0]);
    let mut branches = vec![g2];
    if with_g3 {
        for (k, p) in G3_K.iter().zip(G3_P.iter()) {
            branches.push(zpk_hz(*k, &[], &[*p]));
        }
    }
    let g4 = zpk_hz(1.0, &[], &[3e-3, 3e-3]);
    let g5 = zpk_hz(1.0, &[0.0], &[]);
    Lti::Product(vec![
        g0,
        g1.clone(),
        g1,
        Lti::Sum(branches),
        g4,
        g5.clone(),
        g5,
    ])
}

pub fn grace_fo() -> Lti {
    controller(0.7, true)
}

pub fn table2() -> Lti {
    controller(0.07, true)
}

/// `K / s`.
pub fn integrator(k: f64) -> Lti {
    Lti::Zpk {
        k,
        zeros: vec![],
        poles: vec![Complex64::new(0.0, 0.0)],
    }
}

pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}
