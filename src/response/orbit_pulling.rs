//! Steady-state pulling of the MDAL loop by per-arm Doppler-estimate errors (LISA.md section 5,
//! eq. 25): `nu(t) = y_+ * Delta_+ + y_- * Delta_-`, the time series of
//! `Y_pm = -G H_pm / (1 + L)` acting on `Delta_+ = d_13 + d_12` and `Delta_- = d_12 - d_13`
//! (the MDAL mapping `[H_+ - H_-, H_+ + H_-]` applied to the arm errors `[d_13, d_12]`).
//!
//! **Method.** "Steady state" is the response once the acquisition transient (Fig. 22) has
//! rung down, i.e. to the input as if it had always been applied. On a finite, uniformly
//! sampled series it is computed by one FFT of the even extension of the input (period
//! `2 T`, continuous, so no wrap-around jump): first a quadratic with the series' end slopes
//! is removed, so that the extension is also continuous in slope. That quadratic has no steady
//! response because `Y_pm` has a zero of order three or more at DC (`G ~ s^4` from the
//! controller's high passes, `H_+ ~ 1/(s tbar)`): checked numerically before use. What is left
//! is the jump in the third derivative at the two ends, whose response rings down over about
//! 20 days; the peak-to-peak is taken over the series less [`TRIM_S`] at each end.

use super::lisa::pulling_responses;
use crate::sensor::TwoArmLoop;
use crate::{Error, Result};
use num_complex::Complex64;
use realfft::RealFftPlanner;
use serde::Serialize;
use std::f64::consts::PI;

/// The shipped orbit series: 6-hourly, two years (data/README.md).
pub const SHIPPED_ORBITS_CSV: &str = include_str!("../../data/lisa-keplerian-2yr-6h.csv");
/// Its name in errors and reports.
pub const SHIPPED_ORBITS_NAME: &str = "embedded data/lisa-keplerian-2yr-6h.csv";
/// Excluded at each end of the steady-state series (s): the end effects' ring-down.
pub const TRIM_S: f64 = 30.0 * 86400.0;

/// Two arms over time: `time_s` uniform; per-arm one-way times (mean of both directions) and
/// round-trip Doppler (Hz).
#[derive(Debug, Clone, PartialEq)]
pub struct OrbitSeries {
    /// Times (s), uniformly spaced.
    pub t: Vec<f64>,
    /// Arm 13's one-way time `(ltt_13 + ltt_31)/2` (s).
    pub tau_13: Vec<f64>,
    /// Arm 12's one-way time `(ltt_12 + ltt_21)/2` (s).
    pub tau_12: Vec<f64>,
    /// Arm 13's round-trip Doppler (Hz).
    pub doppler_13: Vec<f64>,
    /// Arm 12's round-trip Doppler (Hz).
    pub doppler_12: Vec<f64>,
}

const COLUMNS: [&str; 7] = [
    "time_s",
    "ltt_12_s",
    "ltt_21_s",
    "ltt_13_s",
    "ltt_31_s",
    "doppler_round_trip_12_hz",
    "doppler_round_trip_13_hz",
];

/// Reads the orbit CSV (data/README.md's layout: `#` comment lines, a header naming at least
/// [`COLUMNS`] in any order, then rows). Errors name `origin`, the line and the column.
pub fn parse_orbits(text: &str, origin: &str) -> Result<OrbitSeries> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    let (_, header) = lines
        .next()
        .ok_or_else(|| Error::input(origin, "no header line (expected time_s,ltt_12_s,...)"))?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let mut idx = [0usize; 7];
    for (k, c) in COLUMNS.iter().enumerate() {
        idx[k] = names.iter().position(|n| n == c).ok_or_else(|| {
            Error::input(
                origin,
                format!("header has no column `{c}` (expected {COLUMNS:?})"),
            )
        })?;
    }
    let mut s = OrbitSeries {
        t: Vec::new(),
        tau_13: Vec::new(),
        tau_12: Vec::new(),
        doppler_13: Vec::new(),
        doppler_12: Vec::new(),
    };
    for (i, line) in lines {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let mut v = [0.0f64; 7];
        for (k, &j) in idx.iter().enumerate() {
            let cell = cells.get(j).copied().unwrap_or("");
            v[k] = cell
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    Error::input(
                        format!("{origin}:{}", i + 1),
                        format!(
                            "column `{}`: expected a finite number, got `{cell}`",
                            COLUMNS[k]
                        ),
                    )
                })?;
        }
        s.t.push(v[0]);
        s.tau_12.push(0.5 * (v[1] + v[2]));
        s.tau_13.push(0.5 * (v[3] + v[4]));
        s.doppler_12.push(v[5]);
        s.doppler_13.push(v[6]);
    }
    if s.t.len() < 16 {
        return Err(Error::input(
            origin,
            format!("{} rows; at least 16 are needed", s.t.len()),
        ));
    }
    uniform_step(&s.t).map_err(|m| Error::input(origin, format!("column `time_s`: {m}")))?;
    Ok(s)
}

/// The shipped series ([`SHIPPED_ORBITS_CSV`]).
pub fn shipped_orbits() -> Result<OrbitSeries> {
    parse_orbits(SHIPPED_ORBITS_CSV, SHIPPED_ORBITS_NAME)
}

/// The step of uniformly spaced, increasing times (relative tolerance 1e-6).
fn uniform_step(t: &[f64]) -> std::result::Result<f64, String> {
    if t.len() < 2 {
        return Err("fewer than two times".into());
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if !(dt > 0.0 && dt.is_finite()) {
        return Err("times must increase".into());
    }
    for (i, w) in t.windows(2).enumerate() {
        if ((w[1] - w[0]) - dt).abs() > 1e-6 * dt {
            return Err(format!(
                "not uniformly spaced at row {} (step {dt} s)",
                i + 2
            ));
        }
    }
    Ok(dt)
}

/// The steady-state response of `y` (a transfer function of `s`, rad/s) to the series `x`
/// sampled every `dt` s (module documentation). Requires `y(s) = O(s^3)` at DC: the removed
/// quadratic is assumed to have no response. Output has `x`'s length.
pub fn steady_response(y: impl Fn(Complex64) -> Complex64, dt: f64, x: &[f64]) -> Vec<f64> {
    let n = x.len();
    if n < 6 {
        return vec![f64::NAN; n];
    }
    let big_t = (n - 1) as f64 * dt;
    // Fourth-order one-sided end slopes: their error leaves a quadratic in the extension,
    // whose kinks do respond (a second-order stencil costs 6e-6 of a yearly line's response).
    let slope = |v: [f64; 5]| {
        (-25.0 * v[0] + 48.0 * v[1] - 36.0 * v[2] + 16.0 * v[3] - 3.0 * v[4]) / (12.0 * dt)
    };
    let d0 = slope([x[0], x[1], x[2], x[3], x[4]]);
    let d1 = -slope([x[n - 1], x[n - 2], x[n - 3], x[n - 4], x[n - 5]]);
    let a2 = (d1 - d0) / (2.0 * big_t);
    let m = 2 * (n - 1);
    let mut e = vec![0.0; m];
    for (j, v) in e.iter_mut().enumerate() {
        let i = if j < n { j } else { m - j };
        let t = i as f64 * dt;
        *v = x[i] - (d0 * t + a2 * t * t);
    }
    let mut planner = RealFftPlanner::<f64>::new();
    let r2c = planner.plan_fft_forward(m);
    let c2r = planner.plan_fft_inverse(m);
    let mut spec = r2c.make_output_vec();
    r2c.process(&mut e, &mut spec).expect("FFT sizes match");
    let df = 1.0 / (m as f64 * dt);
    let last = spec.len() - 1;
    spec[0] = Complex64::new(0.0, 0.0); // y(0) = 0
    for (k, z) in spec.iter_mut().enumerate().skip(1) {
        let h = y(Complex64::new(0.0, 2.0 * PI * k as f64 * df));
        *z *= h;
        if k == last {
            // Bin m/2 must be real for the inverse real FFT.
            *z = Complex64::new(z.re, 0.0);
        }
    }
    let mut out = c2r.make_output_vec();
    c2r.process(&mut spec, &mut out).expect("FFT sizes match");
    out.truncate(n);
    out.iter_mut().for_each(|v| *v /= m as f64);
    out
}

/// How the Doppler-estimate error of each arm is modelled: the error is `fraction` times that
/// arm's round-trip Doppler (1 = no estimate subtracted at all; linear, so any other fraction
/// scales every result).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorModel {
    /// The estimate's fractional error.
    pub fraction: f64,
}

/// Steady-state pulling over an orbit series.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OrbitPulling {
    /// The error model.
    pub model: ErrorModel,
    /// Times (s).
    pub t: Vec<f64>,
    /// `y_+ * Delta_+` (Hz).
    pub common: Vec<f64>,
    /// `y_- * Delta_-` (Hz).
    pub differential: Vec<f64>,
    /// Their sum (Hz).
    pub total: Vec<f64>,
    /// Excluded at each end for the peak-to-peak values (s).
    pub trim_s: f64,
    /// Peak-to-peak of `total` over the trimmed span (Hz).
    pub peak_to_peak_hz: f64,
    /// Peak-to-peak of `common` (Hz).
    pub common_ptp_hz: f64,
    /// Peak-to-peak of `differential` (Hz).
    pub differential_ptp_hz: f64,
    /// The trimmed span's length (days).
    pub span_days: f64,
}

fn ptp(t: &[f64], y: &[f64], lo: f64, hi: f64) -> f64 {
    let (mut a, mut b) = (f64::INFINITY, f64::NEG_INFINITY);
    for (&ti, &yi) in t.iter().zip(y) {
        if ti >= lo && ti <= hi {
            a = a.min(yi);
            b = b.max(yi);
        }
    }
    b - a
}

/// `y_+ Delta_+ + y_- Delta_-` for `lp` (an MDAL loop) over `orbits` with `model`.
pub fn orbit_pulling(
    lp: &TwoArmLoop,
    orbits: &OrbitSeries,
    model: ErrorModel,
) -> Result<OrbitPulling> {
    let dt = uniform_step(&orbits.t).map_err(|m| Error::input("orbit series", m))?;
    let yp = |s: Complex64| pulling_responses(lp, s).map_or(Complex64::new(f64::NAN, 0.0), |p| p.0);
    let ym = |s: Complex64| pulling_responses(lp, s).map_or(Complex64::new(f64::NAN, 0.0), |p| p.1);
    // The method needs Y = O(s^3) at DC: halving f must divide |Y| by 8 or more.
    let f1 = 1.0 / (orbits.t.len() as f64 * dt) / 100.0;
    let jw = |f: f64| Complex64::new(0.0, 2.0 * PI * f);
    for (name, y) in [("Y+", &yp as &dyn Fn(Complex64) -> Complex64), ("Y-", &ym)] {
        let (a, b) = (y(jw(f1)).norm(), y(jw(f1 / 2.0)).norm());
        if !(a.is_finite() && b.is_finite()) || b * 7.9 > a && a > 0.0 {
            return Err(Error::failed(format!(
                "steady-state pulling needs an MDAL loop whose {name} has a triple zero at DC \
                 (|{name}| at {f1:.3e} Hz: {a:.3e}, at half: {b:.3e})"
            )));
        }
    }
    let f = model.fraction;
    let dp: Vec<f64> = (orbits.doppler_13.iter().zip(&orbits.doppler_12))
        .map(|(a, b)| f * (a + b))
        .collect();
    let dm: Vec<f64> = (orbits.doppler_13.iter().zip(&orbits.doppler_12))
        .map(|(a, b)| f * (b - a))
        .collect();
    let common = steady_response(yp, dt, &dp);
    let differential = steady_response(ym, dt, &dm);
    let total: Vec<f64> = common
        .iter()
        .zip(&differential)
        .map(|(a, b)| a + b)
        .collect();
    let (lo, hi) = (orbits.t[0] + TRIM_S, orbits.t[orbits.t.len() - 1] - TRIM_S);
    Ok(OrbitPulling {
        model,
        peak_to_peak_hz: ptp(&orbits.t, &total, lo, hi),
        common_ptp_hz: ptp(&orbits.t, &common, lo, hi),
        differential_ptp_hz: ptp(&orbits.t, &differential, lo, hi),
        span_days: (hi - lo) / 86400.0,
        t: orbits.t.clone(),
        common,
        differential,
        total,
        trim_s: TRIM_S,
    })
}
