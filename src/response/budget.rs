//! The noise budget (docs/model.md section 3): the locked master laser's frequency noise as the
//! sum of each source through its own path, for the high-fidelity loop with its repeater.
//!
//! **Paths**, derived from the sign convention (phasemeter = local - incoming + shot,
//! controller commands `-G(beat)`, actuator `A`, repeater controller `G_r`):
//! the repeater's laser is `nu_r = nu_r,free / (1 + G_r A) + C (nu_m(t - tau/2) - n_r)` with
//! `C = G_r A / (1 + G_r A)`; the master beat note is
//! `e_m = nu_m - nu_r(t - tau/2) + n_m + Doppler`, so with `C ~ 1` (the ideal repeater of
//! `T_arm`) `nu_m (1 + G T_arm) = nu_m,free + G e^{-s tau/2} nu_r,free/(1 + G_r A)
//! - G e^{-s tau/2} C n_r - G n_m - G D`. In magnitudes (delays drop out):
//!
//! | source | path |
//! |---|---|
//! | master laser | `|1/(1+L)| ASD_free` |
//! | repeater residual | `|G/(1+L)| |1/(1+G_r A)| ASD_free,r` |
//! | master shot | `|G/(1+L)| ASD_shot` |
//! | repeater shot | `|G/(1+L)| |G_r A/(1+G_r A)| ASD_shot` |
//! | Doppler pulling | `|G/(1+L)| ASD_Dop` |
//!
//! The sources are independent, so the total is their root-sum-square.

use super::Loop;
use num_complex::Complex64;
use serde::Serialize;
use std::f64::consts::PI;

pub use crate::noise::PowerLaw;

/// What the budget needs besides the loop.
#[derive(Debug, Clone, PartialEq)]
pub struct BudgetInputs {
    /// Free-running laser noise (each laser, Hz/sqrt(Hz)); docs/model.md: 40 kHz/sqrt(Hz) / f.
    pub laser: Option<PowerLaw>,
    /// Shot noise of each phasemeter (Hz/sqrt(Hz)); docs/model.md: 43 uHz/sqrt(Hz) * f.
    pub shot: Option<PowerLaw>,
    /// Repeater loop unity-gain frequency (Hz) of `G_r = 2 pi f_ugf / s`.
    pub repeater_ugf_hz: f64,
    /// Actuator pole (Hz) of `A = 1/(1 + s/(2 pi f_a))`.
    pub actuator_pole_hz: f64,
    /// A round-trip Doppler ASD on a grid (Hz, Hz/sqrt(Hz)), interpolated log-log.
    pub doppler: Option<(Vec<f64>, Vec<f64>)>,
}

impl Default for BudgetInputs {
    /// The design sections' defaults (docs/model.md's numbers).
    fn default() -> Self {
        let noise = crate::design::Noise::default();
        BudgetInputs {
            laser: noise.laser.active(),
            shot: noise.shot.active(),
            repeater_ugf_hz: crate::design::Repeater::default().ugf_hz,
            actuator_pole_hz: crate::design::Actuator::default().pole_hz,
            doppler: None,
        }
    }
}

/// The budget's curves (Hz/sqrt(Hz)) on the frequency grid `f`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NoiseBudget {
    /// Frequencies (Hz).
    pub f: Vec<f64>,
    /// The master laser's free-running ASD (reference).
    pub free_running: Vec<f64>,
    /// Master laser noise through `1/(1+L)` (the paper's "gain limit").
    pub master_laser: Vec<f64>,
    /// Repeater residual laser noise through `G/(1+L)`.
    pub repeater_residual: Vec<f64>,
    /// Master phasemeter shot noise through `G/(1+L)`.
    pub master_shot: Vec<f64>,
    /// Repeater phasemeter shot noise through its loop and `G/(1+L)`.
    pub repeater_shot: Vec<f64>,
    /// Doppler pulling through `G/(1+L)` (empty if no Doppler ASD was given).
    pub doppler: Vec<f64>,
    /// Root-sum-square of all sources.
    pub total: Vec<f64>,
}

impl NoiseBudget {
    /// The names of the curves, in the order of [`NoiseBudget::columns`].
    pub const NAMES: [&'static str; 7] = [
        "free_running",
        "master_laser",
        "repeater_residual",
        "master_shot",
        "repeater_shot",
        "doppler",
        "total",
    ];

    /// The curves in the order of [`NoiseBudget::NAMES`].
    pub fn columns(&self) -> [&Vec<f64>; 7] {
        [
            &self.free_running,
            &self.master_laser,
            &self.repeater_residual,
            &self.master_shot,
            &self.repeater_shot,
            &self.doppler,
            &self.total,
        ]
    }

    /// The largest source other than `total`/`free_running` at index `i`, with its name.
    pub fn dominant(&self, i: usize) -> (&'static str, f64) {
        let cols = self.columns();
        let mut best = ("none", 0.0);
        for (name, col) in Self::NAMES.iter().zip(cols.iter()).take(6).skip(1) {
            if let Some(&v) = col.get(i) {
                if v > best.1 {
                    best = (*name, v);
                }
            }
        }
        best
    }
}

/// Log-log interpolation of `(x, y)` at `f` (0 outside the grid).
fn interp_loglog(x: &[f64], y: &[f64], f: f64) -> f64 {
    let i = x.partition_point(|&v| v < f);
    if i == 0 || i >= x.len() {
        return if i < x.len() && x[i] == f { y[i] } else { 0.0 };
    }
    let (x0, x1, y0, y1) = (x[i - 1], x[i], y[i - 1], y[i]);
    if x0 > 0.0 && y0 > 0.0 && y1 > 0.0 {
        let t = (f / x0).ln() / (x1 / x0).ln();
        (y0.ln() + t * (y1 / y0).ln()).exp()
    } else {
        y0 + (y1 - y0) * (f - x0) / (x1 - x0)
    }
}

/// The noise budget of `lp` on the grid `f` (Hz, positive). See the module doc for the paths.
pub fn noise_budget(lp: &Loop, inputs: &BudgetInputs, f: &[f64]) -> NoiseBudget {
    let n = f.len();
    let mut b = NoiseBudget {
        f: f.to_vec(),
        free_running: Vec::with_capacity(n),
        master_laser: Vec::with_capacity(n),
        repeater_residual: Vec::with_capacity(n),
        master_shot: Vec::with_capacity(n),
        repeater_shot: Vec::with_capacity(n),
        doppler: Vec::new(),
        total: Vec::with_capacity(n),
    };
    for &fi in f {
        let p = lp.point(fi);
        let s = Complex64::new(0.0, 2.0 * PI * fi);
        let gr = 2.0 * PI * inputs.repeater_ugf_hz / s;
        let a = 1.0 / (1.0 + s / (2.0 * PI * inputs.actuator_pole_hz));
        let rep_cl = (1.0 / (1.0 + gr * a)).norm();
        let rep_c = (gr * a / (1.0 + gr * a)).norm();
        let laser = inputs.laser.map_or(0.0, |l| l.asd(fi));
        let shot = inputs.shot.map_or(0.0, |l| l.asd(fi));
        let gcl = p.controller_closed.norm();
        let ml = p.closed.norm() * laser;
        let rr = gcl * rep_cl * laser;
        let ms = gcl * shot;
        let rs = gcl * rep_c * shot;
        let mut tot = ml * ml + rr * rr + ms * ms + rs * rs;
        if let Some((df, da)) = &inputs.doppler {
            let d = gcl * interp_loglog(df, da, fi);
            tot += d * d;
            b.doppler.push(d);
        }
        b.free_running.push(laser);
        b.master_laser.push(ml);
        b.repeater_residual.push(rr);
        b.master_shot.push(ms);
        b.repeater_shot.push(rs);
        b.total.push(tot.sqrt());
    }
    b
}
