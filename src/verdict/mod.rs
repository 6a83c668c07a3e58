//! The one judge: a design's measured record against a [`Requirements`] table, one
//! [`Verdict`] per requirement the table states, in the order of [`Requirements::KEYS`].
//!
//! [`judge`] is what `analyze` (one and two arms), `tune`, the reports and the Python binding
//! call. It reads what the analysis measured ([`Analysed`]: the grid analysis of a single-arm
//! loop, or the null-aware scan of a two-arm or long-arm one, as [`System::needs_scan`]
//! decides) and judges every kind:
//!
//! - a requirement whose measurement does not exist (no unity-gain crossing, the Nyquist
//!   verdict refused, the pulling not computed) **fails**, with the reason in `note`;
//! - a steady-state requirement (the curves, the bands, the amplification and enhancement,
//!   the pulling) of a loop that is not stable fails with the reason: the value is still
//!   computed (what the loop would give if it were stable) but the loop never reaches it;
//! - a requirement the analysis cannot define (the null count and the GRACE-day pulling of a
//!   scanned design) is refused with an error naming `requirements.KEY`.
//!
//! **Curves and bands** are judged on the loop itself, not on a stored grid: the worst ratio
//! `curve(f) / locked_noise(f)` (or the smallest `|1 + L(f)|`) over the band is the refined
//! extremum of [`crate::response::extrema::refine_band`], sampled at least
//! [`Sampling::per_period`] (32) points per comb period of the loop's nulls
//! ([`record::Evaluator::period_hz`]) and 200 per decade, every sampled local minimum refined
//! by Brent's method to [`crate::response::extrema::F_TOL`] in `ln f` (docs/analysis.md).

mod record;

pub use record::{Analysed, GridMeasures};

use crate::requirements::{Range, Requirements, ResolvedCurve, Verdict};
use crate::response::extrema::{refine_band, Sampling};
use crate::response::lisa::BandMargin;
use crate::system::System;
use crate::{Error, Result};
use record::{record, Evaluator, Measure};

/// Judges `req` against what `a` measured of `sys`: one verdict per requirement of `req`
/// (see the module documentation for the policy). Errors: a requirement refused for this
/// kind of design, a band too wide to sample (both name `requirements.KEY`), or an analysis
/// of the wrong kind for the design.
pub fn judge(sys: &System, req: &Requirements, a: Analysed<'_>) -> Result<Vec<Verdict>> {
    check(sys, req)?;
    let r = record(sys, a)?;
    let mut out = Vec::with_capacity(req.count());
    // Steady-state figures exist only for a stable closed loop.
    let unsteady = match &r.stable {
        Ok(true) => None,
        Ok(false) => Some(
            "the closed loop is unstable (Nyquist): it never reaches this steady state".to_string(),
        ),
        Err(e) => Some(format!(
            "stability not decided ({e}): the steady state is not known to exist"
        )),
    };
    let gate = |mut v: Verdict| {
        if let Some(n) = &unsteady {
            v.pass = false;
            v.note = Some(n.clone());
        }
        v
    };
    if let Some(want) = req.stable {
        out.push(match &r.stable {
            Ok(s) => Verdict {
                pass: *s == want,
                margin: if *s == want { 1.0 } else { 0.0 },
                ..scalar("stable", bit(*s), bit(want), None)
            },
            Err(e) => missing("stable", bit(want), e),
        });
    }
    if let Some(rg) = req.lower_ugf_hz {
        out.push(measured(
            &r.lower,
            "lower_ugf_hz",
            range_limit(rg),
            |&(f, _)| range("lower_ugf_hz", f, rg),
        ));
    }
    if let Some(rg) = req.lower_pm_deg {
        out.push(measured(
            &r.lower,
            "lower_pm_deg",
            range_limit(rg),
            |&(f, pm)| Verdict {
                f: Some(f),
                ..range("lower_pm_deg", pm, rg)
            },
        ));
    }
    if let Some(l) = req.min_phase_margin_deg {
        out.push(measured(
            &r.min_pm,
            "min_phase_margin_deg",
            l,
            |&(pm, f)| lower("min_phase_margin_deg", pm, l, Some(f)),
        ));
    }
    if let Some(rg) = req.upper_ugf_hz {
        out.push(measured(
            &r.upper_hz,
            "upper_ugf_hz",
            range_limit(rg),
            |&f| range("upper_ugf_hz", f, rg),
        ));
    }
    if let Some(n) = req.min_nulls_bridged {
        let m = r
            .nulls_bridged
            .as_ref()
            .ok_or_else(|| refused(sys, "min_nulls_bridged"))?;
        out.push(measured(m, "min_nulls_bridged", n as f64, |&x| {
            lower("min_nulls_bridged", x as f64, n as f64, None)
        }));
    }
    if let Some(l) = req.max_enhancement_db {
        out.push(gate(measured(
            &r.peak,
            "max_enhancement_db",
            l,
            |&(x, f)| {
                let db = crate::response::db(x);
                Verdict {
                    pass: db <= l,
                    // In dB the margin is a difference; as a factor it keeps ">= 1 passes".
                    margin: 10f64.powf((l - db) / 20.0),
                    ..scalar("max_enhancement_db", db, l, Some(f))
                }
            },
        )));
    }
    if let Some(l) = req.max_noise_amplification {
        out.push(gate(measured(
            &r.peak,
            "max_noise_amplification",
            l,
            |&(x, f)| upper("max_noise_amplification", x, l, Some(f)),
        )));
    }
    if let Some(l) = req.max_pulling_hz {
        let m = r
            .pulling_hz
            .as_ref()
            .ok_or_else(|| refused(sys, "max_pulling_hz"))?;
        out.push(gate(measured(m, "max_pulling_hz", l, |&x| {
            upper("max_pulling_hz", x, l, None)
        })));
    }
    let sampling = Sampling::with_period(r.eval.period_hz());
    for (i, c) in req.curves.iter().enumerate() {
        let key = format!("requirements.curves[{i}]");
        let c = c.resolve(&key)?;
        let w = curve_margin(&r.eval, &c, &sampling, &key)?;
        out.push(gate(Verdict {
            key,
            pass: w.margin >= 1.0,
            margin: w.margin,
            ..scalar(&c.name, w.measured, w.limit, Some(w.f))
        }));
    }
    for (i, b) in req.min_suppression.iter().enumerate() {
        let key = format!("requirements.min_suppression[{i}]");
        let m = refine_band(b.band_hz, &sampling, |f| r.eval.suppression(f), false)
            .map_err(|n| too_many(&key, n, &sampling))?;
        let name = format!("min_suppression[{} Hz, {} Hz]", b.band_hz[0], b.band_hz[1]);
        out.push(gate(Verdict {
            key,
            ..lower(&name, m.value, b.min_factor, Some(m.f))
        }));
    }
    Ok(out)
}

/// Refuses, before any analysis runs, a requirement `sys`'s kind of analysis cannot define
/// (the error names `requirements.KEY`); [`judge`] refuses the same.
pub fn check(sys: &System, req: &Requirements) -> Result<()> {
    if sys.needs_scan() {
        for (key, asked) in [
            ("min_nulls_bridged", req.min_nulls_bridged.is_some()),
            ("max_pulling_hz", req.max_pulling_hz.is_some()),
        ] {
            if asked {
                return Err(Error::input(
                    format!("requirements.{key}"),
                    format!("{} (design {})", record::SCAN_REFUSAL, sys.name()),
                ));
            }
        }
    }
    Ok(())
}

/// The refined worst margin `curve(f) / locked_noise(f)` of `sys`'s loop over the curve's
/// band (the same evaluation as a curve requirement's verdict; the single-arm budget without
/// the Doppler term). What the two-arm analysis reports beside its point TDI margins.
pub fn worst_curve_margin(sys: &System, c: &ResolvedCurve) -> Result<BandMargin> {
    let eval = Evaluator::of(sys, None)?;
    let s = Sampling::with_period(eval.period_hz());
    curve_margin(&eval, c, &s, &format!("curve {}", c.name))
}

fn curve_margin(
    eval: &Evaluator,
    c: &ResolvedCurve,
    s: &Sampling,
    key: &str,
) -> Result<BandMargin> {
    let m = refine_band(c.band_hz, s, |f| c.at(f) / eval.locked_noise(f), false)
        .map_err(|n| too_many(key, n, s))?;
    Ok(BandMargin {
        band_hz: c.band_hz,
        f: m.f,
        margin: m.value,
        measured: eval.locked_noise(m.f),
        limit: c.at(m.f),
        samples: m.samples,
    })
}

fn too_many(key: &str, n: usize, s: &Sampling) -> Error {
    Error::input(
        format!("{key}.band_hz"),
        format!(
            "judging the band needs {n} samples ({} per comb period of {:.4e} Hz), more than \
             {}: narrow the band",
            s.per_period,
            s.period_hz.unwrap_or(f64::NAN),
            s.max_samples
        ),
    )
}

fn refused(sys: &System, key: &str) -> Error {
    Error::input(
        format!("requirements.{key}"),
        format!("{} (design {})", record::SCAN_REFUSAL, sys.name()),
    )
}

fn bit(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

/// A verdict's common fields (`pass` false and margin 1 until set).
fn scalar(name: &str, measured: f64, limit: f64, f: Option<f64>) -> Verdict {
    Verdict {
        name: name.into(),
        key: format!("requirements.{name}"),
        pass: false,
        measured,
        limit,
        margin: 1.0,
        f,
        note: None,
    }
}

/// An upper limit: `measured <= limit`, margin `limit/measured`.
fn upper(name: &str, x: f64, l: f64, f: Option<f64>) -> Verdict {
    Verdict {
        pass: x <= l,
        margin: l / x,
        ..scalar(name, x, l, f)
    }
}

/// A lower limit: `measured >= limit`, margin `measured/limit`.
fn lower(name: &str, x: f64, l: f64, f: Option<f64>) -> Verdict {
    Verdict {
        pass: x >= l,
        margin: if l == 0.0 { f64::INFINITY } else { x / l },
        ..scalar(name, x, l, f)
    }
}

/// A range: margin `min(x/min, max/x)` (>= 1 inside); the limit shown is the nearer end.
fn range(name: &str, x: f64, rg: Range) -> Verdict {
    let lo = rg.min.map_or(f64::INFINITY, |a| x / a);
    let hi = rg.max.map_or(f64::INFINITY, |b| b / x);
    Verdict {
        pass: lo >= 1.0 && hi >= 1.0,
        margin: lo.min(hi),
        ..scalar(
            name,
            x,
            if lo < hi {
                rg.min.unwrap_or(0.0)
            } else {
                rg.max.unwrap_or(0.0)
            },
            None,
        )
    }
}

fn range_limit(rg: Range) -> f64 {
    rg.min.or(rg.max).unwrap_or(0.0)
}

/// A requirement whose measurement does not exist: fails, with why.
fn missing(name: &str, limit: f64, why: &str) -> Verdict {
    Verdict {
        measured: f64::NAN,
        margin: 0.0,
        note: Some(why.to_string()),
        ..scalar(name, f64::NAN, limit, None)
    }
}

/// `judged(x)` if measured, else [`missing`].
fn measured<T>(
    m: &Measure<T>,
    name: &str,
    limit: f64,
    judged: impl FnOnce(&T) -> Verdict,
) -> Verdict {
    match m {
        Ok(x) => judged(x),
        Err(why) => missing(name, limit, why),
    }
}
