//! The measured record a verdict rests on: every figure a requirement can ask for, each either
//! measured or missing with the reason, and the loop itself for the curves and bands, which
//! are judged on the loop (refined between samples) rather than on any stored grid.

use crate::response::budget::{noise_budget, BudgetInputs};
use crate::response::lisa::{mdal_budget, MdalNoise};
use crate::response::margins::Margins;
use crate::response::scan::{OpenLoop, ScanReport};
use crate::response::Loop;
use crate::sensor::TwoArmLoop;
use crate::system::System;
use crate::{Error, Result};

/// A measurement, or why there is none.
pub(super) type Measure<T> = std::result::Result<T, String>;

/// What an analysis measured, as the judge reads it. Which variant a design gives is
/// [`System::needs_scan`]'s answer; [`super::judge`] refuses the other.
#[derive(Debug, Clone, Copy)]
pub enum Analysed<'a> {
    /// A single-arm loop analysed on its grid (`analyze`, the tuner's and sweep's metrics).
    Grid(GridMeasures<'a>),
    /// A loop walked by the null-aware scan (two arms, a sensor, a long arm).
    Scan(&'a ScanReport),
}

/// The grid analysis of a single-arm loop.
#[derive(Debug, Clone, Copy)]
pub struct GridMeasures<'a> {
    /// The delayed loop's figures of merit.
    pub margins: &'a Margins,
    /// The Nyquist verdict (`true`: stable), or why it was refused.
    pub nyquist: std::result::Result<bool, &'a str>,
    /// The Doppler pulling (Hz RMS), if computed.
    pub pulling_hz: Option<f64>,
    /// The round-trip Doppler ASD of the budget's Doppler term, if the analysis had one.
    pub doppler_asd: Option<&'a (Vec<f64>, Vec<f64>)>,
}

impl<'a> Analysed<'a> {
    /// The grid analysis `analyze` made of a single-arm design (its delayed loop).
    pub fn of_design(a: &'a crate::response::DesignAnalysis) -> Analysed<'a> {
        let d = &a.delayed;
        Analysed::Grid(GridMeasures {
            margins: &d.margins,
            nyquist: match &d.nyquist {
                Some(v) => Ok(v.stable),
                None => Err(d.nyquist_refused.as_deref().unwrap_or("Nyquist refused")),
            },
            pulling_hz: a.doppler_pulling.as_ref().map(|p| p.delayed_hz),
            doppler_asd: a.doppler_asd.as_ref(),
        })
    }
}

/// The loop a curve or band requirement is evaluated on, at any frequency.
pub(super) enum Evaluator {
    /// The single-arm loop and its noise budget (src/response/budget.rs).
    Single { lp: Loop, budget: BudgetInputs },
    /// The two-arm loop and its eq. 34 budget (src/response/lisa.rs).
    TwoArm {
        lp: Box<TwoArmLoop>,
        noise: MdalNoise,
    },
}

impl Evaluator {
    /// The design's loop: two-arm (scanned) or single-arm, with `doppler` as the single-arm
    /// budget's Doppler term.
    pub(super) fn of(sys: &System, doppler: Option<&(Vec<f64>, Vec<f64>)>) -> Result<Evaluator> {
        Ok(if sys.needs_scan() {
            Evaluator::TwoArm {
                lp: Box::new(sys.two_arm_loop()?),
                noise: MdalNoise::default(),
            }
        } else {
            let mut budget = sys.budget_inputs();
            budget.doppler = doppler.cloned();
            Evaluator::Single {
                lp: sys.delayed_loop(),
                budget,
            }
        })
    }

    /// The predicted locked laser noise at `f` (Hz/sqrt(Hz)): the budget's total.
    pub(super) fn locked_noise(&self, f: f64) -> f64 {
        match self {
            Evaluator::Single { lp, budget } => noise_budget(lp, budget, &[f]).total[0],
            Evaluator::TwoArm { lp, noise } => mdal_budget(lp, noise, f).total,
        }
    }

    /// The suppression `|1 + L(f)|`.
    pub(super) fn suppression(&self, f: f64) -> f64 {
        match self {
            Evaluator::Single { lp, .. } => (1.0 + lp.open_loop(f)).norm(),
            Evaluator::TwoArm { lp, .. } => (1.0 + lp.open_loop(f)).norm(),
        }
    }

    /// The comb period (Hz) of the loop's nulls: `1/T` for the loop's longest delay `T`.
    ///
    /// Every term of `L` is a rational function times `exp(-s T_i)` with `T_i <= T` (one arm:
    /// `T = tau`; two arms: `T = 2 max(tau_12, tau_13) + tau_loop`, the scan's own fine step
    /// scale). A term's phase turns by `2 pi` over `1/T_i >= 1/T`, so no feature of `L` (an
    /// arm null, a sensor's own null where its two arm terms cancel, which recurs at the same
    /// spacing, or the `1/(2 dtau)` beat, far coarser) is narrower than `1/T`. That is
    /// slightly finer than `1/tbar` (the mean round trip), which it bounds from below.
    pub(super) fn period_hz(&self) -> Option<f64> {
        let t = match self {
            Evaluator::Single { lp, .. } => OpenLoop::max_delay(lp),
            Evaluator::TwoArm { lp, .. } => OpenLoop::max_delay(lp.as_ref()),
        };
        (t > 0.0 && t.is_finite()).then(|| 1.0 / t)
    }
}

/// Everything a requirement can be judged on.
pub(super) struct Record {
    /// The Nyquist verdict, or why there is none.
    pub stable: Measure<bool>,
    /// `(smallest phase margin over all crossings (deg), where (Hz))`.
    pub min_pm: Measure<(f64, f64)>,
    /// `(lower UGF (Hz), its phase margin (deg))`.
    pub lower: Measure<(f64, f64)>,
    /// The upper UGF (Hz).
    pub upper_hz: Measure<f64>,
    /// Arm nulls below the upper UGF; `None`: not defined for this loop (a refusal).
    pub nulls_bridged: Option<Measure<usize>>,
    /// `(max |1/(1+L)|, where (Hz))`.
    pub peak: Measure<(f64, f64)>,
    /// Doppler pulling (Hz RMS); `None`: not defined for this loop (a refusal).
    pub pulling_hz: Option<Measure<f64>>,
    /// The loop, for the curves and bands.
    pub eval: Evaluator,
}

const NO_CROSSING: &str = "no unity-gain crossing";

/// Why a scanned design has no null count or pulling to judge.
pub(super) const SCAN_REFUSAL: &str = "not defined for a scanned (two-arm or long-arm) \
     design: the null count is a single short arm's, the pulling the shipped GRACE day's";

/// The record of `sys` from what its analysis measured (the one place an analysis becomes
/// the judge's record).
pub(super) fn record(sys: &System, a: Analysed<'_>) -> Result<Record> {
    match (a, sys.needs_scan()) {
        (Analysed::Grid(g), false) => {
            let m = g.margins;
            Ok(Record {
                stable: g.nyquist.map_err(|e| format!("Nyquist refused: {e}")),
                min_pm: m
                    .min_phase_margin
                    .map(|c| (c.phase_margin_deg, c.f))
                    .ok_or_else(|| NO_CROSSING.to_string()),
                lower: m
                    .lower_ugf
                    .map(|c| (c.f, c.phase_margin_deg))
                    .ok_or_else(|| NO_CROSSING.to_string()),
                upper_hz: m
                    .upper_ugf
                    .map(|c| c.f)
                    .ok_or_else(|| NO_CROSSING.to_string()),
                nulls_bridged: Some(Ok(m.nulls_bridged)),
                peak: Ok((m.peak_noise_enhancement.value, m.peak_noise_enhancement.f)),
                pulling_hz: Some(g.pulling_hz.ok_or_else(|| {
                    "not computed (the analysis ran without the Doppler)".to_string()
                })),
                eval: Evaluator::of(sys, g.doppler_asd)?,
            })
        }
        (Analysed::Scan(s), true) => Ok(Record {
            stable: Ok(s.stable),
            min_pm: s
                .worst
                .first()
                .map(|c| (c.phase_margin_deg, c.f))
                .ok_or_else(|| NO_CROSSING.to_string()),
            lower: s
                .lower_ugf
                .map(|c| (c.f, c.phase_margin_deg))
                .ok_or_else(|| NO_CROSSING.to_string()),
            upper_hz: s
                .upper_ugf
                .map(|c| c.f)
                .ok_or_else(|| NO_CROSSING.to_string()),
            nulls_bridged: None,
            peak: Ok((s.max_amplification, s.max_amplification_f)),
            pulling_hz: None,
            eval: Evaluator::of(sys, None)?,
        }),
        (Analysed::Grid(_), true) => Err(Error::failed(format!(
            "design {}: judged on a grid analysis, but it is analysed by the scan",
            sys.name()
        ))),
        (Analysed::Scan(_), false) => Err(Error::failed(format!(
            "design {}: judged on a scan, but it is analysed on the grid",
            sys.name()
        ))),
    }
}
