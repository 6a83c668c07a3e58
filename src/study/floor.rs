//! The locked-noise floor no master controller can go below (docs/tuning.md, "The
//! conflict").
//!
//! In the noise budget (docs/model.md section 3) every source but the master laser reaches
//! the locked laser through `G/(1+L)`, `L = G T e^{-s d}` (`T = 1 - e^{-s tau}`, `d` a loop
//! delay, if any), so `|G| = |L|/|T|` and
//!
//! ```text
//! total^2 = (A^2 + C^2 |L|^2) / |1 + L|^2,   A = free-running laser ASD,
//! C^2 = (R^2 + S^2 + S_r^2) / |T|^2,
//! ```
//!
//! `R` the repeater laser's residual after its own loop, `|1/(1 + G_r A_r)| A`, `S` and
//! `S_r` the two phasemeters' shot noise (the repeater's through `G_r A_r/(1 + G_r A_r)`).
//! None of `A`, `C` depends on the master controller. With `|1 + L| <= 1 + |L|`, the total
//! is at least `min_x (A^2 + C^2 x^2)/(1 + x)^2 = A^2 C^2/(A^2 + C^2)` for *any* complex
//! `L`, i.e. any master controller: [`Floor::bound`].

use crate::requirements::ResolvedCurve;
use crate::system::System;
use num_complex::Complex64;
use serde::Serialize;
use std::f64::consts::PI;

/// The floor on a frequency grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Floor {
    /// Frequencies (Hz).
    pub f: Vec<f64>,
    /// `A`: the free-running laser ASD (Hz/sqrt(Hz)).
    pub laser: Vec<f64>,
    /// `C`: the controller-independent sources over the arm, `sqrt(R^2+S^2+S_r^2)/|T|`.
    pub over_arm: Vec<f64>,
    /// `A C / sqrt(A^2 + C^2)`: no master controller's locked noise is below it.
    pub bound: Vec<f64>,
}

/// The floor of `sys` (its repeater, arm, laser and shot noise) at `f` (Hz, > 0).
pub fn locked_noise_floor(sys: &System, f: &[f64]) -> Floor {
    let inputs = sys.budget_inputs();
    let tau = sys.arm().round_trip_s;
    let mut out = Floor {
        f: f.to_vec(),
        laser: Vec::with_capacity(f.len()),
        over_arm: Vec::with_capacity(f.len()),
        bound: Vec::with_capacity(f.len()),
    };
    for &fi in f {
        let s = Complex64::new(0.0, 2.0 * PI * fi);
        let gr = 2.0 * PI * inputs.repeater_ugf_hz / s;
        let act = 1.0 / (1.0 + s / (2.0 * PI * inputs.actuator_pole_hz));
        let a = inputs.level("laser").map_or(0.0, |l| l.asd(fi));
        let shot = inputs.level("shot").map_or(0.0, |l| l.asd(fi));
        let r = (1.0 / (1.0 + gr * act)).norm() * a;
        let sr = (gr * act / (1.0 + gr * act)).norm() * shot;
        let t = 2.0 * (PI * fi * tau).sin().abs();
        let c = (r * r + shot * shot + sr * sr).sqrt() / t;
        out.laser.push(a);
        out.over_arm.push(c);
        out.bound.push(if a > 0.0 && c.is_finite() {
            a * c / a.hypot(c)
        } else {
            c.min(a)
        });
    }
    out
}

/// Where a curve requirement conflicts with the floor.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Conflict {
    /// The curve's name.
    pub name: String,
    /// The largest `bound / curve` over the band (> 1: no master controller meets it).
    pub worst_ratio: f64,
    /// Where (Hz).
    pub worst_hz: f64,
    /// The floor there (Hz/sqrt(Hz)).
    pub floor: f64,
    /// The curve there.
    pub limit: f64,
    /// The sub-band (Hz) where the floor is above the curve, if any (grid resolution).
    pub above: Option<(f64, f64)>,
}

/// The floor against `curve` on a 2000-per-decade grid of its band.
pub fn conflict(sys: &System, curve: &ResolvedCurve) -> Conflict {
    let [lo, hi] = curve.band_hz;
    let n = ((hi / lo).log10() * 2000.0).ceil().max(2.0) as usize;
    let f: Vec<f64> = (0..=n)
        .map(|i| lo * (hi / lo).powf(i as f64 / n as f64))
        .collect();
    let fl = locked_noise_floor(sys, &f);
    let (mut worst, mut at) = (f64::NEG_INFINITY, 0);
    let mut above: Option<(f64, f64)> = None;
    for (i, (&fi, &b)) in f.iter().zip(&fl.bound).enumerate() {
        let r = b / curve.at(fi);
        if r > worst {
            (worst, at) = (r, i);
        }
        if r > 1.0 {
            above = Some(above.map_or((fi, fi), |(a, _)| (a, fi)));
        }
    }
    Conflict {
        name: curve.name.clone(),
        worst_ratio: worst,
        worst_hz: f[at],
        floor: fl.bound[at],
        limit: curve.at(f[at]),
        above,
    }
}
