//! The LISA report's steady-state pulling (LISA.md section 5, eq. 25) from the shipped
//! Keplerian orbit series: `y_+ Delta_+ + y_- Delta_-` over the two years for the 2.5 Gm
//! presets, and its figure.

use crate::plot::{Axis, Color, Figure, Legend, Panel, Series};
use crate::response::orbit_pulling::{
    orbit_pulling, shipped_orbits, ErrorModel, OrbitPulling, OrbitSeries,
};
use crate::system::System;
use crate::Result;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The Doppler-estimate error the report assumes: the whole round-trip Doppler of each arm
/// (no estimate subtracted), the upper bound; results scale linearly with the fraction.
pub const REPORT_MODEL: ErrorModel = ErrorModel { fraction: 1.0 };

/// One design's steady-state pulling over the orbit series, without the series.
#[derive(Debug, Clone, Serialize)]
pub struct PullingSummary {
    /// Design name.
    pub design: String,
    /// The error model.
    pub model: ErrorModel,
    /// Peak-to-peak of the total (Hz).
    pub peak_to_peak_hz: f64,
    /// Of the common part `y_+ Delta_+` (Hz).
    pub common_ptp_hz: f64,
    /// Of the differential part `y_- Delta_-` (Hz).
    pub differential_ptp_hz: f64,
    /// Span judged (days).
    pub span_days: f64,
    /// Peak-to-peak of `Delta_+` and `Delta_-` over the same span (Hz).
    pub input_ptp_hz: [f64; 2],
}

/// Computes the pulling for each system (MDAL loops) and draws `fig_pulling_orbit`.
pub fn pulling_study(
    systems: &[&System],
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<Vec<PullingSummary>> {
    let orbits = shipped_orbits()?;
    let mut res = Vec::new();
    let mut runs: Vec<(String, OrbitPulling)> = Vec::new();
    for s in systems {
        let lp = s.two_arm_loop()?;
        let p = orbit_pulling(&lp, &orbits, REPORT_MODEL)?;
        let (lo, hi) = (p.trim_s, orbits.t[orbits.t.len() - 1] - p.trim_s);
        let span = |y: &dyn Fn(usize) -> f64| {
            let v: Vec<f64> = (0..orbits.t.len())
                .filter(|&i| orbits.t[i] >= lo && orbits.t[i] <= hi)
                .map(y)
                .collect();
            v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                - v.iter().cloned().fold(f64::INFINITY, f64::min)
        };
        let input_ptp_hz = [
            span(&|i| orbits.doppler_13[i] + orbits.doppler_12[i]),
            span(&|i| orbits.doppler_12[i] - orbits.doppler_13[i]),
        ];
        res.push(PullingSummary {
            design: s.name().to_string(),
            model: p.model,
            peak_to_peak_hz: p.peak_to_peak_hz,
            common_ptp_hz: p.common_ptp_hz,
            differential_ptp_hz: p.differential_ptp_hz,
            span_days: p.span_days,
            input_ptp_hz,
        });
        runs.push((s.name().to_string(), p));
    }
    let fig = pulling_figure(&orbits, &runs);
    files.extend(fig.save(out, "fig_pulling_orbit")?);
    Ok(res)
}

/// The pulling figure: each design's `y_+ Delta_+ + y_- Delta_-` over time (later ones dashed:
/// E acts above 0.1 Hz, so they lie on the first), and the common Doppler error below.
pub fn pulling_figure(orbits: &OrbitSeries, runs: &[(String, OrbitPulling)]) -> Figure {
    let days: Vec<f64> = orbits.t.iter().map(|t| t / 86400.0).collect();
    let colors = [Color::BLUE, Color::VERMILLION, Color::GREEN];
    let mut top = Panel::new(
        Axis::linear("Time [days]"),
        Axis::linear("y+ Δ+ + y- Δ- [kHz]"),
    );
    for (i, ((name, p), c)) in runs.iter().zip(colors).enumerate() {
        let k: Vec<f64> = p.total.iter().map(|v| v / 1e3).collect();
        let line = Series::line(name.as_str(), &days, &k).color(c);
        top = top.series(if i == 0 { line } else { line.dashed() });
    }
    let dp: Vec<f64> = (0..orbits.t.len())
        .map(|i| (orbits.doppler_13[i] + orbits.doppler_12[i]) / 1e3)
        .collect();
    let bottom = Panel::new(
        Axis::linear("Time [days]"),
        Axis::linear("Δ+ = d13 + d12 [kHz]"),
    )
    .series(Series::line("common Doppler error Δ+", &days, &dp).color(Color::GREY))
    .legend(Legend::Hidden);
    Figure::new("Steady-state pulling on the 2.5 Gm Keplerian orbits (error = whole Doppler)")
        .size(1100, 700)
        .panel(top.legend(Legend::Outside))
        .panel(bottom)
}
