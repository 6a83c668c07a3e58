//! Time-domain metrics of a design through the run API ([`crate::run::simulate_in_memory`]):
//! econ or hifi runs with the shipped Doppler, one per seed, averaged over the seeds.
//!
//! - lock transient peak: the largest `|master - master_free|` after the lock (as the
//!   report's `lock_transient`), the decimator's start-up skipped;
//! - pulling half peak-to-peak: half the range of the locked master laser after the first
//!   20 % of the run (the transient);
//! - locked ASD in the band: the mean over the band's bins of the master laser's ASD after
//!   the first 20 % ([`locked_spectrum`]: first differences, Welch with a linear detrend,
//!   divided by the difference's response, seeds averaged), its largest bin, and the
//!   prediction (the noise budget on the model's loop) averaged over the same bins.
//!
//! Why the differences: the locked laser follows the pulled Doppler (tens of MHz at orbital
//! frequencies). Welch with a mean detrend leaks that ramp through the window's sidelobes
//! into the band: at 1-10 Hz it gave 61 Hz/sqrt(Hz) for a 300 s run, 1.25 kHz for 60 s and
//! 17 kHz for 20 s (the prediction is about 40). A difference turns the segment's curvature
//! into a ramp the linear detrend removes, so the leakage falls below the noise.

use crate::design::Design;
use crate::run::{simulate_in_memory, DopplerSource, SaveRate, Seeds, SimulateRequest};
use crate::sim::sink::{Control, Outcome};
use crate::sim::{AnalysisLoop, Model};
use crate::spectral::{chi2_quantile_wh, welch, Detrend, WelchConfig};
use crate::system::System;
use crate::{Error, Result};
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
    /// The registered model of that name; econ for any other (the sweep accepts econ and
    /// hifi only).
    fn model(&self) -> Model {
        crate::sim::model_named(&self.model).map_or(Model::Econ, |e| e.model)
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
    /// The noise budget's prediction averaged over the same bins (Hz/sqrt(Hz)).
    pub predicted_asd_hz: Option<f64>,
    /// The largest bin of the locked ASD in the band (Hz/sqrt(Hz)).
    pub locked_asd_max_hz: Option<f64>,
    /// Why the runs gave no metrics (diverged, failed), if they did not.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub failure: Option<String>,
    /// Whether a run diverged.
    #[serde(default)]
    pub diverged: bool,
}

impl TimeMetrics {
    /// Number of numeric columns.
    pub const COUNT: usize = 5;
    /// Their names in `sweep.csv`.
    pub const NAMES: [&'static str; 5] = [
        "lock_peak_hz",
        "pulling_half_pp_hz",
        "locked_asd_hz",
        "predicted_asd_hz",
        "locked_asd_max_hz",
    ];

    /// No metrics.
    pub fn none() -> TimeMetrics {
        TimeMetrics {
            lock_peak_hz: None,
            pulling_half_pp_hz: None,
            locked_asd_hz: None,
            predicted_asd_hz: None,
            locked_asd_max_hz: None,
            failure: None,
            diverged: false,
        }
    }

    /// The numeric columns.
    pub fn values(&self) -> [Option<f64>; 5] {
        [
            self.lock_peak_hz,
            self.pulling_half_pp_hz,
            self.locked_asd_hz,
            self.predicted_asd_hz,
            self.locked_asd_max_hz,
        ]
    }

    /// From [`TimeMetrics::values`] (the failure text lives in the row's message).
    pub fn from_values(v: &[Option<f64>; 5]) -> TimeMetrics {
        TimeMetrics {
            lock_peak_hz: v[0],
            pulling_half_pp_hz: v[1],
            locked_asd_hz: v[2],
            predicted_asd_hz: v[3],
            locked_asd_max_hz: v[4],
            ..TimeMetrics::none()
        }
    }
}

/// Runs `design` per `t` and measures it.
pub fn time_metrics(design: &Design, t: &TimeSettings) -> TimeMetrics {
    let fs = t.model().sample_rate_hz(&design.sim);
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
    let (mut peak, mut pp, mut tails) = (Vec::new(), Vec::new(), Vec::new());
    let mut rate = fs;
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
        rate = r.sample_rate_hz;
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
            tails.push(tail);
        }
    }
    let spec = System::from_design(design)
        .ok()
        .and_then(|sys| locked_spectrum(&tails, rate, t.band, &sys, t.model()).ok());
    let band_mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    let (asd, pred, max) = match &spec {
        Some(s) => (
            band_mean(&s.asd),
            band_mean(&s.predicted),
            s.asd.iter().copied().reduce(f64::max),
        ),
        None => (None, None, None),
    };
    let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    TimeMetrics {
        lock_peak_hz: mean(&peak),
        pulling_half_pp_hz: mean(&pp),
        locked_asd_hz: asd,
        predicted_asd_hz: pred,
        locked_asd_max_hz: max,
        failure: None,
        diverged: false,
    }
}

/// A locked laser's ASD in a band from one or more runs, with chi-squared bounds and the
/// noise budget's prediction at the same frequencies.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LockedSpectrum {
    /// Bin frequencies in the band (Hz).
    pub f: Vec<f64>,
    /// Measured ASD, PSD averaged over the runs (Hz/sqrt(Hz)).
    pub asd: Vec<f64>,
    /// Degrees of freedom of each bin (`2 k_eff` per run, summed).
    pub dof: Vec<f64>,
    /// The prediction (Hz/sqrt(Hz)): hifi, the budget's total on the delayed loop;
    /// econ, the master laser and shot-noise terms on the economized loop (it has no
    /// repeater).
    pub predicted: Vec<f64>,
    /// Segment length (samples) of the Welch estimate.
    pub nperseg: usize,
}

impl LockedSpectrum {
    /// Bounds `(lo, hi)` of each bin's *ASD* at the normal deviate `z` (chi-squared,
    /// Wilson-Hilferty): the true ASD lies inside with the probability of `+-z`.
    pub fn bounds(&self, z: f64) -> (Vec<f64>, Vec<f64>) {
        self.asd
            .iter()
            .zip(&self.dof)
            .map(|(a, &nu)| {
                let p = a * a;
                let hi_q = chi2_quantile_wh(nu, -z);
                let lo = (nu * p / chi2_quantile_wh(nu, z)).sqrt();
                let hi = if hi_q > 0.0 {
                    (nu * p / hi_q).sqrt()
                } else {
                    f64::INFINITY
                };
                (lo, hi)
            })
            .unzip()
    }
}

/// The locked ASD of `runs` (series at `fs`, the transient already cut) in `band`: first
/// differences, Welch (Hann, linear detrend, segments of `8 fs / band.0` samples if that is
/// a whole number, else the next power of two, and at most the power of two giving 8
/// averages), the PSD divided by the
/// difference's `|2 sin(pi f / fs)|^2`, averaged over the runs; the prediction of `sys`'s
/// budget on `model`'s loop.
pub fn locked_spectrum(
    runs: &[&[f64]],
    fs: f64,
    band: (f64, f64),
    sys: &System,
    model: Model,
) -> Result<LockedSpectrum> {
    let n = runs.iter().map(|r| r.len()).min().unwrap_or(0);
    if n < 64 {
        return Err(Error::input(
            "locked spectrum",
            format!("expected runs of at least 64 samples, found {n}"),
        ));
    }
    // Eight bins below the band's edge; when `fs / band.0` is a whole number, a multiple
    // of it, so that a bin falls exactly on the edge (a 1-100 Hz claim is judged at 1 Hz).
    let per = fs / band.0;
    let want = if (per - per.round()).abs() < 1e-9 && per >= 8.0 {
        (8.0 * per.round()) as usize
    } else {
        ((8.0 * per).ceil() as usize).next_power_of_two().max(64)
    };
    let cfg = WelchConfig {
        detrend: Detrend::Linear,
        ..WelchConfig::default()
    };
    let nperseg = want.min(cfg.segment_len(n - 1));
    let cfg = WelchConfig {
        nperseg: Some(nperseg),
        ..cfg
    };
    let mut f = Vec::new();
    let mut psd: Vec<f64> = Vec::new();
    let mut dof: Vec<f64> = Vec::new();
    for r in runs {
        let d: Vec<f64> = r.windows(2).map(|w| w[1] - w[0]).collect();
        let sp = welch(&d, fs, &cfg)?;
        let keep: Vec<usize> = (0..sp.f.len())
            .filter(|&i| sp.f[i] >= band.0 && sp.f[i] <= band.1 && sp.f[i] > 0.0)
            .collect();
        if psd.is_empty() {
            f = keep.iter().map(|&i| sp.f[i]).collect();
            psd = vec![0.0; keep.len()];
            dof = vec![0.0; keep.len()];
        }
        for (j, &i) in keep.iter().enumerate().take(psd.len()) {
            let h = 2.0 * (std::f64::consts::PI * sp.f[i] / fs).sin();
            psd[j] += sp.psd[i] / (h * h);
            dof[j] += 2.0 * sp.eff_averages[i];
        }
    }
    if f.is_empty() {
        return Err(Error::input(
            "locked spectrum",
            format!("no bin in the band {}-{} Hz", band.0, band.1),
        ));
    }
    let k = runs.len() as f64;
    let asd = psd.iter().map(|p| (p / k).sqrt()).collect();
    Ok(LockedSpectrum {
        predicted: predicted_asd(sys, model, &f),
        f,
        asd,
        dof,
        nperseg,
    })
}

/// The predicted locked ASD of the master laser (Hz/sqrt(Hz)) at `f` for `model` (see
/// [`LockedSpectrum::predicted`]): the noise budget on the frequency-domain loop the model
/// realises ([`crate::sim::Registered::ANALYSIS`]).
pub fn predicted_asd(sys: &System, model: Model, f: &[f64]) -> Vec<f64> {
    let inputs = sys.budget_inputs();
    match model.entry().analysis {
        AnalysisLoop::Delayed => {
            crate::response::budget::noise_budget(&sys.delayed_loop(), &inputs, f).total
        }
        AnalysisLoop::Economized => match sys.econ_loop() {
            Some(lp) => {
                let b = crate::response::budget::noise_budget(&lp, &inputs, f);
                b.curve("master_laser")
                    .iter()
                    .zip(b.curve("master_shot"))
                    .map(|(a, s)| a.hypot(*s))
                    .collect()
            }
            None => vec![f64::NAN; f.len()],
        },
        // (the two-arm prediction is the model's own, `sim::two_arm::TwoArm::predicted_asd`)
        AnalysisLoop::TwoArm => vec![f64::NAN; f.len()],
    }
}
