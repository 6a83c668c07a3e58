//! One call that analyses a design: the delayed loop (and the economized loop if the design
//! states one) with every figure of merit, the Nyquist verdict, the growing poles of an
//! unstable loop and the noise budget. This is what `armlock analyze` prints and writes.

use super::budget::{noise_budget, BudgetInputs, NoiseBudget};
use super::grid::frequency_grid;
use super::margins::{grid_values, margins_on_values, MarginSettings, Margins};
use super::nyquist::{nyquist_on_values, NyquistVerdict};
use super::poles::{growing_poles, PoleSearch};
use super::pulling::{detrended, pulling_from_psd, pulling_from_psd_bins, SeriesPower};
use super::Loop;
use crate::design::Design;
use crate::link::DopplerSeries;
use crate::system::System;
use serde::Serialize;

/// Pade order used to seed the growing-pole search.
pub const PADE_ORDER: usize = 6;

/// The analysis of one loop.
#[derive(Debug, Clone, Serialize)]
pub struct LoopReport {
    /// Which loop (`"delayed"` or `"econ"`).
    pub name: String,
    /// The open loop in words.
    pub description: String,
    /// Figures of merit.
    pub margins: Margins,
    /// The Nyquist verdict (`None` if refused, see `nyquist_refused`).
    pub nyquist: Option<NyquistVerdict>,
    /// Why the Nyquist verdict was refused (open-loop RHP poles, improper loop), if it was.
    pub nyquist_refused: Option<String>,
    /// Right-half-plane closed-loop poles (searched always; non-empty only if unstable).
    pub growing_poles: PoleSearch,
    /// Whether the Nyquist count equals the number of right-half-plane poles found.
    pub nyquist_matches_poles: Option<bool>,
}

impl LoopReport {
    /// `Some(true)` if stable by Nyquist, `Some(false)` if not, `None` if refused.
    pub fn stable(&self) -> Option<bool> {
        self.nyquist.as_ref().map(|v| v.stable)
    }
}

/// Analyses `lp` on the grid of `settings` (figures of merit, Nyquist, growing poles).
pub fn analyze_loop(
    name: &str,
    description: &str,
    lp: &Loop,
    settings: &MarginSettings,
) -> LoopReport {
    let nulls = lp.nulls(settings.grid.f_max);
    let grid = frequency_grid(&settings.grid, &nulls);
    // The grid's values of L serve both the margins and the Nyquist walk.
    let ls = grid_values(lp, &grid);
    let margins = margins_on_values(lp, settings, &grid, &nulls, &ls);
    let (nyq, refused) = match nyquist_on_values(lp, &grid, &ls) {
        Ok(v) => (Some(v), None),
        Err(e) => (None, Some(e.to_string())),
    };
    let poles = growing_poles(lp, PADE_ORDER);
    let matches = nyq
        .as_ref()
        .map(|v| v.encirclements >= 0 && v.encirclements as usize == poles.count());
    LoopReport {
        name: name.to_string(),
        description: description.to_string(),
        margins,
        nyquist: nyq,
        nyquist_refused: refused,
        growing_poles: poles,
        nyquist_matches_poles: matches,
    }
}

/// The full analysis of a design.
#[derive(Debug, Clone, Serialize)]
pub struct DesignAnalysis {
    /// The design's name.
    pub design: String,
    /// Where it came from (preset path or file).
    pub origin: String,
    /// The `--set` overrides applied to the design file (absent when none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub overrides: Vec<(String, String)>,
    /// The design's TOML text after the overrides (absent when there are none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub design_toml: Option<String>,
    /// Round-trip delay (s).
    pub tau_s: f64,
    /// The delayed (high-fidelity) loop `G_m (1 - exp(-s tau))`.
    pub delayed: LoopReport,
    /// The economized loop `G_econ T_econ`, if the design states an economized controller.
    pub econ: Option<LoopReport>,
    /// The noise budget of the delayed loop on the analysis grid.
    #[serde(skip)]
    pub budget: NoiseBudget,
    /// The budget's dominant source near 1, 2 and 3 Hz: (f, source, ASD).
    pub budget_dominant: Vec<(f64, String, f64)>,
    /// Doppler pulling estimates, filled by [`add_doppler`] (`analyze` does by default).
    pub doppler_pulling: Option<PullingReport>,
    /// The round-trip Doppler ASD the budget's Doppler term used `(f, ASD)`, if any: the
    /// judge evaluates the same budget between grid points.
    #[serde(skip)]
    pub doppler_asd: Option<(Vec<f64>, Vec<f64>)>,
    /// Settings used.
    pub settings: MarginSettings,
    /// armlock version.
    pub version: String,
}

/// Doppler pulling estimates (paper eq. 3) from a Doppler series.
#[derive(Debug, Clone, Serialize)]
pub struct PullingReport {
    /// Where the Doppler came from.
    pub source: String,
    /// Its duration (s).
    pub duration_s: f64,
    /// Its sample interval (s).
    pub dt_s: f64,
    /// Pulling of the delayed loop (Hz RMS), see [`super::pulling_from_series_detrended`].
    pub delayed_hz: f64,
    /// The same without removing the end-to-end line (shows the wrap-around artefact).
    pub delayed_with_wraparound_hz: f64,
    /// Pulling of the economized loop (Hz RMS).
    pub econ_hz: Option<f64>,
    /// The method, in words.
    pub method: String,
    /// Paper eq. 3 on PSD estimates of the round-trip Doppler, one per Welch segment length:
    /// the orbital line dominates, so the estimate depends on the resolution.
    pub psd: Vec<PsdPulling>,
}

/// A PSD-based pulling estimate (paper eq. 3) and the spectral settings behind it.
#[derive(Debug, Clone, Serialize)]
pub struct PsdPulling {
    /// Welch segment length (samples).
    pub nperseg: usize,
    /// Frequency resolution (Hz).
    pub resolution_hz: f64,
    /// Settings in words.
    pub settings: String,
    /// Pulling of the delayed loop (Hz RMS) by power-law interpolation between the bins from
    /// the first non-DC bin up ([`super::pulling_from_psd`]): kept for comparison; it loses the
    /// orbital line's power below and between the first bins (11-14 % low on the shipped day).
    pub delayed_hz: f64,
    /// Pulling of the delayed loop (Hz RMS) by the plain bin sum
    /// ([`super::pulling_from_psd_bins`]), which keeps every bin's power (Parseval): the PSD
    /// estimate to quote. The headline stays [`PullingReport::delayed_hz`] (no spectral
    /// settings).
    pub delayed_bin_sum_hz: f64,
}

/// Doppler pulling estimates (paper eq. 3) of a design from a one-way Doppler series
/// (round trip = twice one-way): by Parseval on the series (no spectral settings) for both
/// loops, and from Welch PSDs of the round-trip Doppler with segments of 2^16 to 2^19
/// samples (those that fit at least twice), by [`crate::link::doppler::doppler_asd`].
pub fn pulling_report(d: &Design, day: &DopplerSeries) -> crate::Result<PullingReport> {
    pulling_report_of(&system(d), day)
}

/// [`pulling_report`] of a built [`System`].
pub fn pulling_report_of(sys: &System, day: &DopplerSeries) -> crate::Result<PullingReport> {
    use rayon::prelude::*;
    let x: Vec<f64> = day.one_way_hz.iter().map(|v| 2.0 * v).collect();
    let lp = sys.delayed_loop();
    let econ = sys.econ_loop();
    // Each estimate is independent (a day-long FFT or a Welch PSD): run them side by side.
    let psd = (16..=19)
        .map(|k| 1usize << k)
        .filter(|n| 2 * n <= x.len())
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|nperseg| -> crate::Result<PsdPulling> {
            let (f, asd) = crate::link::doppler::doppler_asd(&x, day.dt, Some(nperseg))?;
            let p: Vec<f64> = asd.iter().map(|a| a * a).collect();
            Ok(PsdPulling {
                nperseg,
                resolution_hz: 1.0 / (nperseg as f64 * day.dt),
                settings: format!(
                    "Welch, Hann, 50 % overlap, mean removed, {nperseg} samples per segment, \
                     prewhitened above 1 mHz"
                ),
                delayed_hz: pulling_from_psd(&lp, &f, &p),
                delayed_bin_sum_hz: pulling_from_psd_bins(
                    &lp,
                    &f,
                    &p,
                    1.0 / (nperseg as f64 * day.dt),
                ),
            })
        })
        .collect::<crate::Result<Vec<_>>>()?;
    // Three estimates from two FFTs (the detrended series serves both loops) and two sets of
    // bin gains (the delayed loop's serves both series): the values of
    // `pulling_from_series(_detrended)`, bit for bit, for 3/5 of the work.
    let (raw, flat) = rayon::join(
        || SeriesPower::of(day.dt, &x),
        || SeriesPower::of(day.dt, &detrended(&x)),
    );
    let ((delayed_hz, delayed_with_wraparound_hz), econ_hz) = match (raw, flat) {
        (Some(raw), Some(flat)) => {
            let (h, he) = rayon::join(
                || raw.closed_power(&lp),
                || econ.as_ref().map(|le| raw.closed_power(le)),
            );
            (
                (flat.pulling(&h), raw.pulling(&h)),
                he.map(|he| flat.pulling(&he)),
            )
        }
        // Fewer than two samples or no positive dt: no pulling.
        _ => ((0.0, 0.0), econ.as_ref().map(|_| 0.0)),
    };
    Ok(PullingReport {
        source: day.source.clone(),
        duration_s: day.duration(),
        dt_s: day.dt,
        delayed_hz,
        delayed_with_wraparound_hz,
        econ_hz,
        method: "Parseval over the real FFT of the round-trip Doppler (2 x one-way), exact \
                 G/(1+L) per bin, mean and the line through the end samples removed \
                 (delayed_with_wraparound_hz keeps the line: the periodic extension's step)"
            .to_string(),
        psd,
    })
}

/// Adds the Doppler to an analysis: the pulling estimates and the Doppler term of the noise
/// budget (the round-trip Doppler's ASD through `G/(1+L)`).
pub fn add_doppler(
    a: &mut DesignAnalysis,
    d: &Design,
    day: &DopplerSeries,
    settings: &MarginSettings,
) -> crate::Result<()> {
    add_doppler_of(a, &system(d), day, settings)
}

/// [`add_doppler`] for a built [`System`].
pub fn add_doppler_of(
    a: &mut DesignAnalysis,
    sys: &System,
    day: &DopplerSeries,
    settings: &MarginSettings,
) -> crate::Result<()> {
    let x: Vec<f64> = day.one_way_hz.iter().map(|v| 2.0 * v).collect();
    let (report, asd) = rayon::join(
        || pulling_report_of(sys, day),
        || crate::link::doppler::doppler_asd(&x, day.dt, None),
    );
    a.doppler_pulling = Some(report?);
    let mut inputs = sys.budget_inputs();
    inputs.doppler = Some(asd?);
    let lp = sys.delayed_loop();
    let grid = frequency_grid(&settings.grid, &lp.nulls(settings.grid.f_max));
    a.budget = noise_budget(&lp, &inputs, &grid);
    a.doppler_asd = inputs.doppler;
    a.budget_dominant = dominant_sources(&a.budget);
    Ok(())
}

/// The largest budget term near 1, 2 and 3 Hz: `(f, source, ASD)`.
fn dominant_sources(budget: &NoiseBudget) -> Vec<(f64, String, f64)> {
    [1.0, 2.0, 3.0]
        .iter()
        .map(|&f| {
            let i = budget.f.partition_point(|&g| g < f).min(budget.f.len() - 1);
            let (name, v) = budget.dominant(i);
            (budget.f[i], name.to_string(), v)
        })
        .collect()
}

/// The delayed loop of a design ([`System::delayed_loop`]).
///
/// # Panics
/// As [`Design::controller_lti`] (a design whose expressions name a missing stage).
pub fn delayed_loop(d: &Design) -> Loop {
    system(d).delayed_loop()
}

/// The economized loop of a design, if it has an economized controller
/// ([`System::econ_loop`]).
pub fn econ_loop(d: &Design) -> Option<Loop> {
    system(d).econ_loop()
}

/// The budget inputs of a design, no Doppler ASD ([`System::budget_inputs`]).
pub fn budget_inputs(d: &Design) -> BudgetInputs {
    system(d).budget_inputs()
}

/// The system of a parsed design; [`Design::from_toml_str`] checked what could fail.
fn system(d: &Design) -> System {
    System::from_design(d).unwrap_or_else(|e| panic!("{e}"))
}

/// Analyses a design: both loops, the budget, with `settings`.
pub fn analyze_design(d: &Design, settings: &MarginSettings) -> DesignAnalysis {
    analyze_system(&system(d), settings)
}

/// [`analyze_design`] of a built [`System`].
pub fn analyze_system(sys: &System, settings: &MarginSettings) -> DesignAnalysis {
    let d = &sys.design;
    let lp = sys.delayed_loop();
    let delayed = analyze_loop(
        "delayed",
        &format!(
            "L = G_m * (1 - exp(-s tau)), tau = {} s, exact delay",
            sys.arm().round_trip_s
        ),
        &lp,
        settings,
    );
    let econ = sys.econ_loop().map(|le| {
        analyze_loop(
            "econ",
            "L = G_econ * T_econ (rational economized arm)",
            &le,
            settings,
        )
    });
    let grid = frequency_grid(&settings.grid, &lp.nulls(settings.grid.f_max));
    let budget = noise_budget(&lp, &sys.budget_inputs(), &grid);
    let budget_dominant = dominant_sources(&budget);
    DesignAnalysis {
        design: d.name.clone(),
        origin: d.origin.clone(),
        overrides: d.overrides.clone(),
        design_toml: (!d.overrides.is_empty()).then(|| d.source_text.clone()),
        tau_s: sys.arm().round_trip_s,
        delayed,
        econ,
        budget,
        budget_dominant,
        doppler_pulling: None,
        doppler_asd: None,
        settings: settings.clone(),
        version: crate::VERSION.to_string(),
    }
}
