//! `armlock analyze`'s requirements: a `[requirements]` table (src/requirements.rs) judged
//! against the analysis, and the verdicts in words.

use armlock::requirements::{judge, Measured, Requirements, Verdict};
use armlock::response::DesignAnalysis;
use armlock::system::System;
use armlock::{Error, Result};
use std::fmt::Write as _;
use std::path::Path;

/// The `[requirements]` table of a TOML file; an error if it has none.
pub fn load_file(p: &Path) -> Result<Requirements> {
    let text = std::fs::read_to_string(p).map_err(|e| Error::io(p, e))?;
    let origin = p.display().to_string();
    let r = Requirements::from_toml_str(&text, &origin)?;
    if is_empty(&r) {
        return Err(Error::input(
            origin,
            "no [requirements] table (or an empty one): expected e.g. `[requirements]` \
             with `min_phase_margin_deg = 30.0`",
        ));
    }
    Ok(r)
}

/// The design's own `[requirements]` table (none if its text has no such table).
pub fn of_design(system: &System) -> Result<Requirements> {
    let d = &system.design;
    Requirements::from_toml_str(&d.source_text, &d.origin)
}

/// Whether `r` asks for nothing.
pub fn is_empty(r: &Requirements) -> bool {
    r.curves.is_empty()
        && r.min_phase_margin_deg.is_none()
        && r.max_noise_amplification.is_none()
        && r.lower_ugf_hz.is_none()
        && r.max_pulling_hz.is_none()
        && r.min_suppression.is_empty()
}

/// Judges the delayed loop's analysis: its smallest phase margin, `max |1/(1+L)|`, lower
/// UGF, Doppler pulling (RMS, paper eq. 3, if computed), the noise budget's total ASD
/// (log-log between grid points) and `|1 + L(f)|`.
pub fn verdicts(a: &DesignAnalysis, system: &System, r: &Requirements) -> Result<Vec<Verdict>> {
    let m = &a.delayed.margins;
    let lp = system.delayed_loop();
    let (f, total) = (&a.budget.f, &a.budget.total);
    let asd = |x: f64| loglog(f, total, x);
    let suppression = |x: f64| (lp.open_loop(x) + 1.0).norm();
    let measured = Measured {
        min_phase_margin_deg: m.min_phase_margin.map(|c| c.phase_margin_deg),
        max_noise_amplification: Some(m.peak_noise_enhancement.value),
        lower_ugf_hz: m.lower_ugf.map(|c| c.f),
        pulling_hz: a.doppler_pulling.as_ref().map(|p| p.delayed_hz),
        asd: (!f.is_empty()).then_some(&asd as &dyn Fn(f64) -> f64),
        suppression: Some(&suppression),
    };
    judge(r, &measured)
}

/// `y(x)` interpolated log-log on the increasing grid `xs` (clamped at its ends).
fn loglog(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let i = xs.partition_point(|&v| v < x);
    if i == 0 {
        return ys[0];
    }
    if i >= xs.len() {
        return ys[xs.len() - 1];
    }
    let (x0, x1, y0, y1) = (xs[i - 1], xs[i], ys[i - 1], ys[i]);
    if x0 > 0.0 && y0 > 0.0 && y1 > 0.0 {
        let t = (x / x0).ln() / (x1 / x0).ln();
        (y0.ln() + t * (y1 / y0).ln()).exp()
    } else {
        y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    }
}

/// A requirement's name in words, with the sense of its limit.
fn describe(v: &Verdict) -> String {
    match v.name.as_str() {
        "min_phase_margin_deg" => "smallest phase margin >= limit (deg)".into(),
        "max_noise_amplification" => "max noise amplification |1/(1+L)| <= limit".into(),
        "max_pulling_hz" => "Doppler pulling (RMS) <= limit (Hz)".into(),
        "lower_ugf_hz" => "lower unity-gain frequency within range (Hz)".into(),
        n if n.starts_with("min_suppression") => format!(
            "suppression |1+L| >= limit in {}",
            n.trim_start_matches("min_suppression")
        ),
        n => format!("noise (budget total) below curve `{n}` (Hz/√Hz)"),
    }
}

/// 4 significant digits, in exponent form outside 1e-3..1e5.
fn num(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || !x.is_finite() {
        format!("{x}")
    } else if !(1e-3..1e5).contains(&a) {
        format!("{x:.3e}")
    } else {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    }
}

/// The verdicts as lines of the brief summary.
pub fn text(vs: &[Verdict]) -> String {
    let mut out = String::new();
    let met = vs.iter().filter(|v| v.pass).count();
    let _ = writeln!(out, "requirements: {met} of {} met", vs.len());
    for v in vs {
        let _ = writeln!(
            out,
            "  {} {}: {} vs limit {}{} (margin x{})",
            if v.pass { "PASS" } else { "FAIL" },
            describe(v),
            num(v.measured),
            num(v.limit),
            v.f.map_or(String::new(), |f| format!(" at {} Hz", num(f))),
            num(v.margin)
        );
    }
    out
}
