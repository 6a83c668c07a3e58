//! Configuration of a run (immutable) and the Doppler input.

use crate::design::Design;
use crate::link::DopplerSeries;
use crate::lti::Lti;
use crate::noise::PowerLaw;
use crate::{Error, Result};
use num_complex::Complex64;
use std::f64::consts::PI;
use std::sync::Arc;

pub use super::Model;

/// Which noise sources are on. Each has its own random stream (see [`stream`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sources {
    pub master_laser: bool,
    pub repeater_laser: bool,
    pub master_shot: bool,
    pub repeater_shot: bool,
}

impl Sources {
    /// Every source on.
    pub const ALL: Sources = Sources {
        master_laser: true,
        repeater_laser: true,
        master_shot: true,
        repeater_shot: true,
    };
    /// Every source off (a deterministic run: Doppler only).
    pub const NONE: Sources = Sources {
        master_laser: false,
        repeater_laser: false,
        master_shot: false,
        repeater_shot: false,
    };
    /// Only the master laser's free-running noise.
    pub const MASTER_LASER: Sources = Sources {
        master_laser: true,
        ..Sources::NONE
    };
}

/// Stream numbers of the noise sources: each source draws from
/// `stream_rng(seed, k)` with its own `k`, so switching one source off leaves the others'
/// realisations unchanged.
pub mod stream {
    pub const MASTER_LASER: u64 = 0;
    pub const REPEATER_LASER: u64 = 1;
    pub const MASTER_SHOT: u64 = 2;
    pub const REPEATER_SHOT: u64 = 3;
}

/// The former name of [`PowerLaw`], kept for the `sim` re-export.
pub type NoiseSpec = PowerLaw;

/// The **one-way** Doppler shift `D(t)` added to the light in each direction.
#[derive(Debug, Clone, PartialEq)]
pub enum DopplerInput {
    /// `offset_hz + amplitude_hz * sin(2 pi t / period_s + phase_rad)`, t from 0.
    Analytic {
        offset_hz: f64,
        amplitude_hz: f64,
        period_s: f64,
        phase_rad: f64,
    },
    /// A sampled series, read from `start_s` on (linear interpolation to the sim rate).
    /// A run longer than the data is an error, not a wrap.
    Series {
        series: Arc<DopplerSeries>,
        start_s: f64,
    },
}

impl DopplerInput {
    /// No Doppler at all.
    pub const ZERO: DopplerInput = DopplerInput::Analytic {
        offset_hz: 0.0,
        amplitude_hz: 0.0,
        period_s: 1.0,
        phase_rad: 0.0,
    };

    /// A series read from its first sample.
    pub fn series(series: DopplerSeries) -> Self {
        DopplerInput::Series {
            series: Arc::new(series),
            start_s: 0.0,
        }
    }
}

/// Everything a run needs. Build it from a design's [`crate::system::System`]
/// ([`crate::system::System::sim_config`], or [`SimConfig::from_design`]) or with
/// [`SimConfig::new`] (the design sections' defaults), then adjust fields. All transfer
/// functions are continuous ([`Lti`]); they are discretised once per [`super::Simulation`].
#[derive(Debug, Clone)]
pub struct SimConfig {
    pub model: Model,
    /// Design name, for manifests.
    pub design_name: String,
    /// Sample rate (Hz): the model's ([`super::Registered::sample_rate_hz`]; 100 kHz for
    /// hifi and two-arm, 4 kHz for econ by default).
    pub sample_rate_hz: f64,
    /// Simulated time (s).
    pub duration_s: f64,
    pub seed: u64,
    /// When the master loop closes (s); `f64::INFINITY` keeps it open for the whole run
    /// (controller off).
    pub lock_time_s: f64,
    /// A run stops with `Outcome::Diverged` when |master| or |repeater| exceeds this (Hz).
    pub guard_hz: f64,
    pub sources: Sources,
    /// Free-running noise of each laser.
    pub laser_noise: PowerLaw,
    /// Shot noise of each phasemeter.
    pub shot_noise: PowerLaw,
    pub doppler: DopplerInput,
    /// Master controller `G` (all stages for hifi; without stage 3 for econ). The command
    /// is `-G(error)`.
    pub controller: Lti,
    /// Repeater controller (hifi): `2 pi 35e3 / s`.
    pub repeater_controller: Lti,
    /// Laser actuator (hifi): `1/(1 + s/(2 pi 100 kHz))`.
    pub actuator: Lti,
    /// Round-trip arm model (econ): `T_econ(s)`.
    pub arm: Lti,
    /// Round-trip light time (s); hifi delays each way by `tau_s / 2` (whole samples).
    pub tau_s: f64,
    /// The two-arm model's sensor, arms, loop delay and per-arm Doppler (`None` for the
    /// single-arm models; [`Model::TwoArm`] needs it).
    pub two_arm: Option<super::two_arm::TwoArmSpec>,
}

/// The most samples a run may have (duration x rate): 1e11 samples is 11.6 days of the
/// high-fidelity model at 100 kHz, beyond which a run is more likely a typo
/// (`--duration 1e30`) than a plan.
pub const MAX_RUN_SAMPLES: f64 = 1e11;

impl SimConfig {
    /// `model` with master controller `controller` and everything else at the design
    /// sections' defaults (docs/model.md: 100 kHz / 4 kHz, lock at 5 ms, guard 5 GHz,
    /// tau 1.8 ms, every source on), 10 s, seed 0, no Doppler.
    pub fn new(model: Model, controller: Lti) -> Self {
        use crate::design::{Actuator, Link, Noise, Repeater, SimSettings};
        use crate::noise::{laser::Laser, shot::Shot};
        let (link, sim, noise) = (Link::default(), SimSettings::default(), Noise::default());
        SimConfig {
            model,
            design_name: String::new(),
            sample_rate_hz: model.sample_rate_hz(&sim),
            duration_s: 10.0,
            seed: 0,
            lock_time_s: sim.lock_time_s,
            guard_hz: sim.guard_hz,
            sources: Sources::ALL,
            laser_noise: noise.of::<Laser>().law,
            shot_noise: noise.of::<Shot>().law,
            doppler: DopplerInput::ZERO,
            controller,
            repeater_controller: crate::system::repeater_controller(Repeater::default().ugf_hz),
            actuator: crate::system::actuator(Actuator::default().pole_hz),
            arm: crate::system::economized_arm(&link.economized, link.tau_s),
            tau_s: link.tau_s,
            two_arm: None,
        }
    }

    /// The configuration of `design` for `model`: [`crate::system::System::sim_config`] of
    /// its system. An error if `model` is [`Model::Econ`] and the design states no
    /// `economized_controller`.
    pub fn from_design(design: &Design, model: Model, duration_s: f64, seed: u64) -> Result<Self> {
        crate::system::System::from_design(design)?.sim_config(model, duration_s, seed)
    }

    /// Number of samples in the run.
    pub fn samples(&self) -> u64 {
        (self.duration_s * self.sample_rate_hz).round() as u64
    }

    /// One-way delay in whole samples; an error unless `tau_s / 2 * fs` is a whole number.
    pub fn delay_samples(&self) -> Result<usize> {
        let x = 0.5 * self.tau_s * self.sample_rate_hz;
        let n = x.round();
        if !(n >= 1.0 && (x - n).abs() < 1e-6 * n.max(1.0)) {
            return Err(Error::input(
                "simulation: link.tau_s",
                format!(
                    "the one-way delay tau/2 = {} s is {x} samples at {} Hz; the high-fidelity \
                     model needs a whole number of at least one",
                    0.5 * self.tau_s,
                    self.sample_rate_hz
                ),
            ));
        }
        Ok(n as usize)
    }

    /// First sample of the closed loop (`ceil(lock_time_s * fs)`, or the run's length).
    pub fn lock_sample(&self) -> u64 {
        let n = self.samples();
        if self.lock_time_s.is_finite() {
            ((self.lock_time_s * self.sample_rate_hz - 1e-9)
                .ceil()
                .max(0.0) as u64)
                .min(n)
        } else {
            n
        }
    }

    /// Checks the numbers a run depends on (names the offending field), including the run's
    /// length (at most [`MAX_RUN_SAMPLES`] samples), then the model's own
    /// ([`super::Registered::validate`]).
    pub fn validate(&self) -> Result<()> {
        let bad = |k: &str, m: String| Err(Error::input(format!("simulation: {k}"), m));
        if !(self.sample_rate_hz.is_finite() && self.sample_rate_hz > 0.0) {
            return bad(
                "fs",
                format!(
                    "expected a positive sample rate, got {}",
                    self.sample_rate_hz
                ),
            );
        }
        if !(self.duration_s.is_finite() && self.duration_s >= 0.0) {
            return bad(
                "duration_s",
                format!("expected a duration >= 0 s, got {}", self.duration_s),
            );
        }
        if self.duration_s * self.sample_rate_hz > MAX_RUN_SAMPLES {
            return bad(
                "duration_s",
                format!(
                    "{:e} s at {} Hz is {:e} samples, more than the {MAX_RUN_SAMPLES:e} a run may \
                     have: use a shorter --duration",
                    self.duration_s,
                    self.sample_rate_hz,
                    self.duration_s * self.sample_rate_hz
                ),
            );
        }
        if self.lock_time_s.is_nan() || self.lock_time_s < 0.0 {
            return bad(
                "lock_time_s",
                format!("expected a time >= 0 s, got {}", self.lock_time_s),
            );
        }
        if self.guard_hz.is_nan() || self.guard_hz <= 0.0 {
            return bad(
                "guard_hz",
                format!("expected a positive frequency, got {}", self.guard_hz),
            );
        }
        for (k, n) in [("laser", self.laser_noise), ("shot", self.shot_noise)] {
            if !(n.asd_at_1hz.is_finite() && n.asd_at_1hz >= 0.0) {
                return bad(
                    &format!("noise.{k}.asd_at_1hz"),
                    format!("expected a level >= 0, got {}", n.asd_at_1hz),
                );
            }
        }
        match &self.doppler {
            DopplerInput::Analytic { period_s, .. } => {
                if !(period_s.is_finite() && *period_s > 0.0) {
                    return bad(
                        "doppler.period_s",
                        format!("expected a positive period, got {period_s}"),
                    );
                }
            }
            DopplerInput::Series { series, start_s } => {
                if series.dt.is_nan() || series.dt <= 0.0 || series.one_way_hz.len() < 2 {
                    return bad(
                        "doppler",
                        format!(
                            "{}: need at least two samples with a positive interval",
                            series.source
                        ),
                    );
                }
                series.check_covers(*start_s, self.duration_s)?;
            }
        }
        // What the model itself needs (hifi: whole-sample delays; two-arm: its part).
        self.model.validate(self)
    }
}

/// Produces the one-way Doppler sample by sample without a division or a `sin` per
/// sample: a rotating phasor (re-anchored at every [`resync`](Self::resync)) for the
/// analytic input, an incremental linear interpolation for a series.
#[derive(Debug, Clone)]
pub(crate) struct DopplerCursor<'a> {
    kind: CursorKind<'a>,
    fs: f64,
    n: u64,
    value: f64,
}

#[derive(Debug, Clone)]
enum CursorKind<'a> {
    Analytic {
        offset: f64,
        amp: f64,
        w: f64,
        phase: f64,
        /// `exp(i theta_n)` and the per-sample rotation.
        z: Complex64,
        rot: Complex64,
    },
    Series {
        y: &'a [f64],
        dt: f64,
        start: f64,
        /// Segment index of the current sample, the next sample that starts a new
        /// segment, and the increment per sample within the segment.
        seg: usize,
        next_boundary: u64,
        slope: f64,
    },
}

impl<'a> DopplerCursor<'a> {
    pub(crate) fn new(input: &'a DopplerInput, fs: f64) -> Self {
        let kind = match input {
            DopplerInput::Analytic {
                offset_hz,
                amplitude_hz,
                period_s,
                phase_rad,
            } => {
                let w = 2.0 * PI / period_s / fs;
                CursorKind::Analytic {
                    offset: *offset_hz,
                    amp: *amplitude_hz,
                    w,
                    phase: *phase_rad,
                    z: Complex64::new(1.0, 0.0),
                    rot: Complex64::from_polar(1.0, w),
                }
            }
            DopplerInput::Series { series, start_s } => CursorKind::Series {
                y: &series.one_way_hz,
                dt: series.dt,
                start: *start_s,
                seg: 0,
                next_boundary: 0,
                slope: 0.0,
            },
        };
        let mut c = DopplerCursor {
            kind,
            fs,
            n: 0,
            value: 0.0,
        };
        c.resync(0);
        c
    }

    /// Computes the value at sample `n` exactly and restarts the recurrence there.
    pub(crate) fn resync(&mut self, n: u64) {
        self.n = n;
        let fs = self.fs;
        match &mut self.kind {
            CursorKind::Analytic {
                offset,
                amp,
                w,
                phase,
                z,
                ..
            } => {
                *z = Complex64::from_polar(1.0, *w * n as f64 + *phase);
                self.value = *offset + *amp * z.im;
            }
            CursorKind::Series {
                y,
                dt,
                start,
                seg,
                next_boundary,
                slope,
            } => {
                let t = *start + n as f64 / fs;
                let last = y.len() - 1;
                let x = (t / *dt).max(0.0);
                let i = (x.floor() as usize).min(last - 1);
                let a = (x - i as f64).min(1.0);
                *seg = i;
                self.value = y[i] + a * (y[i + 1] - y[i]);
                *slope = (y[i + 1] - y[i]) / (*dt * fs);
                // First sample at or after the start of segment i + 1.
                let tb = (i + 1) as f64 * *dt;
                let nb = ((tb - *start) * fs).ceil().max(n as f64 + 1.0);
                *next_boundary = if i + 1 >= last { u64::MAX } else { nb as u64 };
            }
        }
    }

    /// The value at the current sample (what [`next_value`](Self::next_value) returns next).
    #[inline]
    pub(crate) fn current(&self) -> f64 {
        self.value
    }

    /// The value at the current sample, then advances one sample.
    #[inline(always)]
    pub(crate) fn next_value(&mut self) -> f64 {
        let v = self.value;
        self.n += 1;
        match &mut self.kind {
            CursorKind::Analytic {
                offset,
                amp,
                z,
                rot,
                ..
            } => {
                *z *= *rot;
                self.value = *offset + *amp * z.im;
            }
            CursorKind::Series {
                next_boundary,
                slope,
                ..
            } => {
                if self.n >= *next_boundary {
                    let n = self.n;
                    self.resync(n);
                } else {
                    self.value += *slope;
                }
            }
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cursor_matches_direct_evaluation() {
        let series = DopplerSeries {
            dt: 0.1,
            one_way_hz: (0..50).map(|i| ((i * i) as f64).sin() * 1e6).collect(),
            source: "test".into(),
        };
        let input = DopplerInput::Series {
            series: Arc::new(series.clone()),
            start_s: 0.73,
        };
        let fs = 4000.0;
        let mut c = DopplerCursor::new(&input, fs);
        for n in 0..16000u64 {
            if n % 5000 == 0 {
                c.resync(n);
            }
            let want = series.one_way_at(0.73 + n as f64 / fs).unwrap();
            let got = c.next_value();
            assert!((got - want).abs() < 1e-6, "n {n}: {got} vs {want}");
        }
        let a = DopplerInput::Analytic {
            offset_hz: 3.0,
            amplitude_hz: 1e8,
            period_s: 0.37,
            phase_rad: 0.4,
        };
        let mut c = DopplerCursor::new(&a, fs);
        for n in 0..70000u64 {
            if n % 65536 == 0 {
                c.resync(n);
            }
            let want = 3.0 + 1e8 * (2.0 * PI * n as f64 / fs / 0.37 + 0.4).sin();
            assert!((c.next_value() - want).abs() < 1e-3);
        }
    }
}
