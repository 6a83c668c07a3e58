//! Time-domain metrics of a design through the run API ([`crate::run::simulate_in_memory`]):
//! econ or hifi runs with the shipped Doppler, one per seed, averaged over the seeds.
//!
//! - lock transient peak: the largest `|master - master_free|` after the lock (as the
//!   report's `lock_transient`), the decimator's start-up skipped;
//! - pulling half peak-to-peak: half the range of the locked master laser after the first
//!   20 % of the run (the transient);
//! - locked ASD in the band: the mean of the master laser's Welch ASD over the band's bins,
//!   after the first 20 %.

use crate::design::Design;
use crate::run::{simulate_in_memory, DopplerSource, SaveRate, Seeds, SimulateRequest};
use crate::sim::sink::{Control, Outcome};
use crate::sim::Model;
use crate::spectral::{welch, WelchConfig};
use serde::{Deserialize, Serialize};

/// What time-domain runs a sweep point gets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimeSettings {
    /// `econ` or `hifi`.
    pub model: String,
    /// Simulated time per run (s).
    pub duration_s: f64,
    /// The seeds.
    pub seeds: Vec<u64>,
    /// The ASD band (Hz).
    pub band: (f64, f64),
}

impl TimeSettings {
    fn model(&self) -> Model {
        if self.model == "hifi" {
            Model::Hifi
        } else {
            Model::Econ
        }
    }
}

/// The time-domain metrics of one point (means over the seeds; `None` if not computed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimeMetrics {
    /// Lock transient peak (Hz).
    pub lock_peak_hz: Option<f64>,
    /// Half peak-to-peak of the locked laser after the transient (Hz).
    pub pulling_half_pp_hz: Option<f64>,
    /// Mean locked ASD in the band (Hz/sqrt(Hz)).
    pub locked_asd_hz: Option<f64>,
    /// Why the runs gave no metrics (diverged, failed), if they did not.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub failure: Option<String>,
    /// Whether a run diverged.
    #[serde(default)]
    pub diverged: bool,
}

impl TimeMetrics {
    /// Number of numeric columns.
    pub const COUNT: usize = 3;
    /// Their names in `sweep.csv`.
    pub const NAMES: [&'static str; 3] = ["lock_peak_hz", "pulling_half_pp_hz", "locked_asd_hz"];

    /// No metrics.
    pub fn none() -> TimeMetrics {
        TimeMetrics {
            lock_peak_hz: None,
            pulling_half_pp_hz: None,
            locked_asd_hz: None,
            failure: None,
            diverged: false,
        }
    }

    /// The numeric columns.
    pub fn values(&self) -> [Option<f64>; 3] {
        [
            self.lock_peak_hz,
            self.pulling_half_pp_hz,
            self.locked_asd_hz,
        ]
    }

    /// From [`TimeMetrics::values`] (the failure text lives in the row's message).
    pub fn from_values(v: &[Option<f64>; 3]) -> TimeMetrics {
        TimeMetrics {
            lock_peak_hz: v[0],
            pulling_half_pp_hz: v[1],
            locked_asd_hz: v[2],
            ..TimeMetrics::none()
        }
    }
}

/// Runs `design` per `t` and measures it.
pub fn time_metrics(design: &Design, t: &TimeSettings) -> TimeMetrics {
    let fs = match t.model() {
        Model::Hifi | Model::TwoArm => design.sim.hifi_rate_hz,
        Model::Econ => design.sim.econ_rate_hz,
    };
    // Enough rate for the band (the decimator's passband is 0.4 of its output rate).
    let rate = (t.band.1 / 0.4 * 1.25).max(10.0);
    let req = SimulateRequest {
        design: design.clone().into(),
        model: t.model(),
        duration_s: Some(t.duration_s),
        seeds: Seeds::Ensemble(t.seeds.clone()),
        doppler: DopplerSource::Shipped,
        save_rate: if rate >= fs {
            SaveRate::Full
        } else {
            SaveRate::Hz(rate)
        },
        ..SimulateRequest::default()
    };
    let runs = match simulate_in_memory(&req, Control::default()) {
        Ok(r) => r,
        Err(e) => {
            return TimeMetrics {
                failure: Some(format!("time domain: {e}")),
                ..TimeMetrics::none()
            }
        }
    };
    let (mut peak, mut pp, mut asd) = (Vec::new(), Vec::new(), Vec::new());
    for r in &runs {
        if let Outcome::Diverged { at_s, value_hz } = r.outcome {
            return TimeMetrics {
                failure: Some(format!(
                    "time domain: seed {} diverged at t = {at_s} s ({value_hz:.3e} Hz)",
                    r.seed
                )),
                diverged: true,
                ..TimeMetrics::none()
            };
        }
        let (Some(m), Some(f)) = (r.columns.column("master"), r.columns.column("master_free"))
        else {
            continue;
        };
        let rate = r.sample_rate_hz;
        let from = ((design.sim.lock_time_s.max(2.0 * r.delay_s)) * rate).ceil() as usize;
        let p = m
            .iter()
            .zip(f)
            .skip(from)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        peak.push(p);
        let tail = &m[(m.len() / 5).max(from.min(m.len()))..];
        if tail.len() >= 32 {
            let (lo, hi) = tail
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
                    (l.min(v), h.max(v))
                });
            pp.push(0.5 * (hi - lo));
            if let Ok(sp) = welch(tail, rate, &WelchConfig::default()) {
                let v: Vec<f64> =
                    sp.f.iter()
                        .zip(&sp.psd)
                        .filter(|(f, _)| **f >= t.band.0 && **f <= t.band.1)
                        .map(|(_, p)| p.sqrt())
                        .collect();
                if !v.is_empty() {
                    asd.push(v.iter().sum::<f64>() / v.len() as f64);
                }
            }
        }
    }
    let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    TimeMetrics {
        lock_peak_hz: mean(&peak),
        pulling_half_pp_hz: mean(&pp),
        locked_asd_hz: mean(&asd),
        failure: None,
        diverged: false,
    }
}
