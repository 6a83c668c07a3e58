//! The two-arm part of a [`super::SimConfig`]: sensor, arms, loop delay and the Doppler of
//! each arm (constants, polynomials in time, or a CSV series), with their checks; and the
//! model's registration ([`Registered`]: how a [`System`] configures it).

use super::config::SimConfig;
use super::registered::{AnalysisLoop, Registered};
use super::two_arm::TwoArm;
use crate::design::{ArmDopplerSpec, SimSettings};
use crate::sensor::{AnySensor, Arms, TwoArmLoop};
use crate::system::System;
use crate::{Error, Result};
use num_complex::Complex64;
use std::sync::Arc;

/// The longest round trip the model accepts, in samples: 2^25 (336 s at 100 kHz), so each
/// arm's delay line (a power-of-two ring, 8 bytes a sample) stays under 540 MB.
pub const MAX_ROUND_TRIP_SAMPLES: f64 = (1u64 << 25) as f64;

/// The round-trip Doppler (Hz) one arm adds to the light back at the master.
#[derive(Debug, Clone, PartialEq)]
pub enum ArmDopplerInput {
    /// `c0 + c1 t + c2 t^2 + ...` (t in s from the run's start; empty: zero).
    Poly(Vec<f64>),
    /// Samples every `dt` s from `t0` (s, run time), linearly interpolated.
    Series {
        t0: f64,
        dt: f64,
        values: Arc<Vec<f64>>,
        /// Where it came from (file and column), for errors.
        source: String,
    },
}

impl ArmDopplerInput {
    /// No Doppler.
    pub const ZERO: ArmDopplerInput = ArmDopplerInput::Poly(Vec::new());

    /// The value at run time `t` (s). A series is held at its ends outside its span
    /// ([`TwoArmSpec::validate`] requires it to cover the run).
    #[inline(always)]
    pub fn at(&self, t: f64) -> f64 {
        match self {
            ArmDopplerInput::Poly(c) => c.iter().rev().fold(0.0, |acc, &x| acc * t + x),
            ArmDopplerInput::Series { t0, dt, values, .. } => {
                let x = ((t - t0) / dt).max(0.0);
                let last = values.len().saturating_sub(2);
                let i = (x as usize).min(last);
                let a = (x - i as f64).min(1.0);
                values[i] + a * (values[i + 1] - values[i])
            }
        }
    }
}

/// What the two-arm model needs beyond the single-arm configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct TwoArmSpec {
    /// The sensor (its filters are discretised by the model).
    pub sensor: AnySensor,
    /// One-way light times of arm 13 and arm 12 (s).
    pub arms: Arms,
    /// The pure loop delay (s): actuator + phasemeter + transponder.
    pub loop_delay_s: f64,
    /// Round-trip Doppler of arm 13 and arm 12.
    pub doppler: [ArmDopplerInput; 2],
}

impl TwoArmSpec {
    /// The loop delay the model realises, in samples: `max(loop_delay_s fs, 1)` (at least
    /// one whole sample, so the loop has no algebraic feed-through).
    pub fn loop_delay_samples(&self, fs: f64) -> f64 {
        (self.loop_delay_s * fs).max(1.0)
    }

    /// Checks the arms, delay and Doppler for a run of `duration_s` at `fs` (errors name
    /// the key).
    pub fn validate(&self, fs: f64, duration_s: f64) -> Result<()> {
        let a = Arms::with_keys(
            self.arms.tau_13,
            self.arms.tau_12,
            "two_arm.arms.tau_13",
            "two_arm.arms.tau_12",
        )?;
        let h = (super::two_arm::ARM_LAGRANGE_ORDER / 2 + 1) as f64;
        for (k, t) in [("tau_13", a.tau_13), ("tau_12", a.tau_12)] {
            let rt = 2.0 * t * fs;
            if rt < h || rt > MAX_ROUND_TRIP_SAMPLES {
                return Err(Error::input(
                    format!("two_arm.arms.{k}"),
                    format!(
                        "the round trip 2 x {t} s is {rt} samples at {fs} Hz; the two-arm model \
                         needs {h} to {MAX_ROUND_TRIP_SAMPLES:e} samples"
                    ),
                ));
            }
        }
        if !(self.loop_delay_s.is_finite() && (0.0..=3.0).contains(&self.loop_delay_s)) {
            return Err(Error::input(
                "two_arm.loop_delay_s",
                format!("expected a delay in [0, 3] s, got {}", self.loop_delay_s),
            ));
        }
        for (k, d) in ["13", "12"].iter().zip(&self.doppler) {
            let key = format!("doppler.arm_{k}");
            match d {
                ArmDopplerInput::Poly(c) => {
                    if c.iter().any(|x| !x.is_finite()) {
                        return Err(Error::input(
                            key,
                            format!("non-finite coefficient in {c:?}"),
                        ));
                    }
                }
                ArmDopplerInput::Series {
                    t0,
                    dt,
                    values,
                    source,
                } => {
                    let end = t0 + dt * (values.len() as f64 - 1.0);
                    if !(dt.is_finite() && *dt > 0.0) || values.len() < 2 {
                        return Err(Error::input(
                            key,
                            format!("{source}: need two samples or more at a positive step"),
                        ));
                    }
                    if *t0 > 0.0 || end < duration_s {
                        return Err(Error::input(
                            key,
                            format!(
                                "{source} covers {t0} s to {end} s; the run needs 0 to \
                                 {duration_s} s"
                            ),
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

/// The per-arm Doppler of a design's `[doppler]` section (`None`: zero). A CSV is read here:
/// `#` lines skipped, a header naming the columns, a first column of times (s) at uniform
/// steps; the run starts at its first time. Errors name `origin: doppler.<key>`.
pub fn arm_doppler(spec: Option<&ArmDopplerSpec>, origin: &str) -> Result<[ArmDopplerInput; 2]> {
    match spec {
        None => Ok([ArmDopplerInput::ZERO, ArmDopplerInput::ZERO]),
        Some(ArmDopplerSpec::Poly([a, b])) => Ok([
            ArmDopplerInput::Poly(a.clone()),
            ArmDopplerInput::Poly(b.clone()),
        ]),
        Some(ArmDopplerSpec::Csv { path, columns }) => {
            let key = |k: &str| format!("{origin}: doppler.{k}");
            let text = std::fs::read_to_string(path)
                .map_err(|e| Error::input(key("csv"), format!("cannot read {path}: {e}")))?;
            read_csv(&text, path, columns, &key)
        }
    }
}

/// Parses the per-arm Doppler CSV `text` (see [`arm_doppler`]).
pub fn read_csv(
    text: &str,
    path: &str,
    columns: &[String; 2],
    key: &dyn Fn(&str) -> String,
) -> Result<[ArmDopplerInput; 2]> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let (_, header) = lines
        .next()
        .ok_or_else(|| Error::input(key("csv"), format!("{path}: no header line")))?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let mut idx = [0usize; 2];
    for (j, (c, k)) in columns.iter().zip(["column_13", "column_12"]).enumerate() {
        idx[j] = names.iter().position(|n| n == c).ok_or_else(|| {
            Error::input(
                key(k),
                format!(
                    "{path} has no column {c:?} (its columns: {})",
                    names.join(", ")
                ),
            )
        })?;
    }
    let (mut t, mut v) = (Vec::new(), [Vec::new(), Vec::new()]);
    for (ln, l) in lines {
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        let num = |i: usize| -> Result<f64> {
            let s = f.get(i).copied().unwrap_or("");
            s.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    Error::input(
                        key("csv"),
                        format!(
                            "{path} line {}: expected a number in column {}, found {s:?}",
                            ln + 1,
                            i + 1
                        ),
                    )
                })
        };
        t.push(num(0)?);
        v[0].push(num(idx[0])?);
        v[1].push(num(idx[1])?);
    }
    if t.len() < 2 {
        return Err(Error::input(
            key("csv"),
            format!("{path}: need at least two data rows, found {}", t.len()),
        ));
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if let Some(i) = (1..t.len()).find(|&i| dt <= 0.0 || ((t[i] - t[i - 1]) - dt).abs() > 1e-6 * dt)
    {
        return Err(Error::input(
            key("csv"),
            format!(
                "{path}: times must be uniformly spaced and increasing (row {})",
                i + 1
            ),
        ));
    }
    let [a, b] = v;
    let series = |values: Vec<f64>, c: &String| ArmDopplerInput::Series {
        t0: 0.0,
        dt,
        values: Arc::new(values),
        source: format!("{path} column {c}"),
    };
    Ok([series(a, &columns[0]), series(b, &columns[1])])
}

/// The two-arm model's registration: its configuration from a [`System`] is the sensor,
/// arms, loop delays and `[doppler]` per arm of the system (here, with the rest of its
/// configuration, so that its per-sample file holds the loop only).
impl Registered for TwoArm {
    const DEFAULT_DURATION_S: f64 = 10.0;
    const ANALYSIS: AnalysisLoop = AnalysisLoop::TwoArm;

    fn sample_rate_hz(sim: &SimSettings) -> f64 {
        sim.hifi_rate_hz
    }

    /// The system's sensor on its arms (a one-arm design: the single sensor on both halves
    /// of its arm), its loop delays and the design's `[doppler]` per arm.
    fn configure(sys: &System, cfg: &mut SimConfig) -> Result<()> {
        cfg.two_arm = Some(TwoArmSpec {
            sensor: sys.sensor.clone(),
            arms: sys.sensor_arms,
            loop_delay_s: sys.loop_delay_s,
            doppler: arm_doppler(sys.design.arm_doppler.as_ref(), &sys.design.origin)?,
        });
        Ok(())
    }

    fn validate(cfg: &SimConfig) -> Result<()> {
        match &cfg.two_arm {
            Some(t) => t.validate(cfg.sample_rate_hz, cfg.duration_s),
            None => Err(Error::input(
                "simulation: two_arm",
                "the two-arm model needs its sensor, arms and delays (SimConfig::two_arm)",
            )),
        }
    }

    /// The continuous two-arm loop `G P_k exp(-s tau_loop)` (NaN without the two-arm part
    /// or when it cannot be built).
    fn continuous_open_loop(cfg: &SimConfig, f: f64) -> Complex64 {
        match &cfg.two_arm {
            Some(t) => TwoArmLoop::new(
                cfg.controller.clone(),
                t.sensor.clone(),
                t.arms,
                t.loop_delay_s,
            )
            .map(|lp| lp.open_loop(f))
            .unwrap_or(Complex64::new(f64::NAN, f64::NAN)),
            None => Complex64::new(f64::NAN, f64::NAN),
        }
    }
}
