//! Requirements a loop is judged against: ASD curves and scalar limits, read from a
//! `[requirements]` TOML table, and [`judge`], which returns pass/fail per requirement with
//! the measured value and the margin. Independent of any mission (LISA.md's two curves are
//! ready-made as [`Curve::tdi_capability`] and [`Curve::prestabilised_laser`]).
//!
//! ```toml
//! [requirements]
//! min_phase_margin_deg = 30.0
//! max_noise_amplification = 5.0
//! lower_ugf_hz = { min = 1e-6, max = 1e-5 }
//! [[requirements.curves]]
//! preset = "tdi-capability"          # 300 (1 + (3 mHz/f)^2) Hz/sqrt(Hz)
//! band_hz = [1e-4, 1.0]
//! [[requirements.curves]]
//! name = "mine"                      # level * (1 + (corner_hz/f)^power)^exponent
//! level = 30.0
//! corner_hz = 3e-3
//! power = 4.0
//! exponent = 0.5
//! band_hz = [1e-4, 1.0]
//! ```

use crate::response::budget::{noise_budget, BudgetInputs};
use crate::response::Loop;
use crate::study::metrics::Metrics;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// An ASD curve `level * (1 + (corner_hz/f)^power)^exponent` over a band, judged as an
/// upper limit on a measured ASD.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Curve {
    /// A ready-made curve (`tdi-capability`, `prestabilised-laser`); its values are used for
    /// any of `level`, `corner_hz`, `power`, `exponent` not given.
    #[serde(default)]
    pub preset: Option<String>,
    /// Name shown in reports (defaults to the preset's).
    #[serde(default)]
    pub name: Option<String>,
    /// ASD level at high frequency (units of the measured ASD, e.g. Hz/sqrt(Hz)).
    #[serde(default)]
    pub level: Option<f64>,
    /// Corner frequency (Hz).
    #[serde(default)]
    pub corner_hz: Option<f64>,
    /// Power of `corner_hz/f`.
    #[serde(default)]
    pub power: Option<f64>,
    /// Exponent of the bracket.
    #[serde(default)]
    pub exponent: Option<f64>,
    /// Band (Hz) over which the measured ASD must stay below the curve.
    pub band_hz: [f64; 2],
}

/// A `[min, max]` range (either end optional).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Range {
    /// Lower end.
    #[serde(default)]
    pub min: Option<f64>,
    /// Upper end.
    #[serde(default)]
    pub max: Option<f64>,
}

/// A minimum suppression `|1/(1+L)|^-1` over a band.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BandSuppression {
    /// Band (Hz).
    pub band_hz: [f64; 2],
    /// Minimum of `1/|1/(1+L)|` = `|1 + L|` over the band (a factor).
    pub min_factor: f64,
}

/// The `[requirements]` table.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Requirements {
    /// ASD upper limits.
    #[serde(default)]
    pub curves: Vec<Curve>,
    /// Minimum phase margin at every unity-gain crossing (deg).
    #[serde(default)]
    pub min_phase_margin_deg: Option<f64>,
    /// Maximum noise amplification `max |1/(1+L)|`.
    #[serde(default)]
    pub max_noise_amplification: Option<f64>,
    /// Allowed range of the lower unity-gain frequency (Hz).
    #[serde(default)]
    pub lower_ugf_hz: Option<Range>,
    /// Maximum laser pulling (Hz, peak).
    #[serde(default)]
    pub max_pulling_hz: Option<f64>,
    /// Minimum suppression in bands.
    #[serde(default)]
    pub min_suppression: Vec<BandSuppression>,
    /// The closed loop must be stable (Nyquist) when `true`.
    #[serde(default)]
    pub stable: Option<bool>,
    /// Allowed range of the phase margin at the lower UGF (deg).
    #[serde(default)]
    pub lower_pm_deg: Option<Range>,
    /// Allowed range of the upper (highest) unity-gain frequency (Hz).
    #[serde(default)]
    pub upper_ugf_hz: Option<Range>,
    /// Minimum number of arm nulls below the upper UGF.
    #[serde(default)]
    pub min_nulls_bridged: Option<usize>,
    /// Maximum noise enhancement `max 20 log10 |1/(1+L)|` (dB).
    #[serde(default)]
    pub max_enhancement_db: Option<f64>,
}

/// A resolved curve: `level * (1 + (corner/f)^power)^exponent`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResolvedCurve {
    /// Name.
    pub name: String,
    /// Level.
    pub level: f64,
    /// Corner (Hz).
    pub corner_hz: f64,
    /// Power.
    pub power: f64,
    /// Exponent.
    pub exponent: f64,
    /// Band (Hz).
    pub band_hz: [f64; 2],
}

impl ResolvedCurve {
    /// The curve at `f` Hz.
    pub fn at(&self, f: f64) -> f64 {
        self.level * (1.0 + (self.corner_hz / f).powf(self.power)).powf(self.exponent)
    }
}

impl Curve {
    /// LISA's TDI capability `300 (1 + (3 mHz/f)^2)` Hz/sqrt(Hz) (LISA.md section 4).
    pub fn tdi_capability(band_hz: [f64; 2]) -> ResolvedCurve {
        ResolvedCurve {
            name: "tdi-capability".into(),
            level: 300.0,
            corner_hz: 3e-3,
            power: 2.0,
            exponent: 1.0,
            band_hz,
        }
    }

    /// LISA's pre-stabilised laser requirement `30 sqrt(1 + (3 mHz/f)^4)` Hz/sqrt(Hz).
    pub fn prestabilised_laser(band_hz: [f64; 2]) -> ResolvedCurve {
        ResolvedCurve {
            name: "prestabilised-laser".into(),
            level: 30.0,
            corner_hz: 3e-3,
            power: 4.0,
            exponent: 0.5,
            band_hz,
        }
    }

    /// Fills in the preset and checks the values; errors name `key` (e.g.
    /// `requirements.curves[1].level`).
    pub fn resolve(&self, key: &str) -> Result<ResolvedCurve> {
        let base = match self.preset.as_deref() {
            None => None,
            Some("tdi-capability") => Some(Curve::tdi_capability(self.band_hz)),
            Some("prestabilised-laser") => Some(Curve::prestabilised_laser(self.band_hz)),
            Some(p) => {
                return Err(Error::input(
                    format!("{key}.preset"),
                    format!(
                    "unknown curve preset {p:?}; expected tdi-capability or prestabilised-laser"
                ),
                ))
            }
        };
        let get = |v: Option<f64>, b: Option<f64>, k: &str| -> Result<f64> {
            v.or(b)
                .ok_or_else(|| Error::input(format!("{key}.{k}"), "missing (give it, or a preset)"))
        };
        let b = base.as_ref();
        let c = ResolvedCurve {
            name: self
                .name
                .clone()
                .or_else(|| b.map(|b| b.name.clone()))
                .unwrap_or_else(|| key.to_string()),
            level: get(self.level, b.map(|b| b.level), "level")?,
            corner_hz: get(self.corner_hz, b.map(|b| b.corner_hz), "corner_hz")?,
            power: get(self.power, b.map(|b| b.power), "power")?,
            exponent: get(self.exponent, b.map(|b| b.exponent), "exponent")?,
            band_hz: self.band_hz,
        };
        for (k, v, ok) in [
            ("level", c.level, c.level > 0.0),
            ("corner_hz", c.corner_hz, c.corner_hz >= 0.0),
            ("power", c.power, true),
            ("exponent", c.exponent, true),
        ] {
            if !v.is_finite() || !ok {
                return Err(Error::input(
                    format!("{key}.{k}"),
                    format!(
                        "expected a finite{} number, got {v}",
                        if k == "level" {
                            " positive"
                        } else if k == "corner_hz" {
                            " non-negative"
                        } else {
                            ""
                        }
                    ),
                ));
            }
        }
        check_band(c.band_hz, &format!("{key}.band_hz"))?;
        Ok(c)
    }
}

fn check_band(b: [f64; 2], key: &str) -> Result<()> {
    if !(b[0] > 0.0 && b[1] > b[0] && b[1].is_finite()) {
        return Err(Error::input(
            key,
            format!(
                "expected [f_lo, f_hi] with 0 < f_lo < f_hi (Hz), got [{}, {}]",
                b[0], b[1]
            ),
        ));
    }
    Ok(())
}

impl Requirements {
    /// Reads the `[requirements]` table of a TOML document (`origin` names it in errors;
    /// an absent table is no requirements). Syntax and type errors give `origin:line:column`
    /// and toml's message with the key; values are then checked by key.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Requirements> {
        // Other tables of the document belong to other readers: only `requirements` is ours.
        let value: toml::Table = toml::from_str(text).map_err(|e| toml_err(&e, text, origin))?;
        let Some(req) = value.get("requirements") else {
            return Ok(Requirements::default());
        };
        let r: Requirements = req.clone().try_into().map_err(|e: toml::de::Error| {
            Error::input(format!("{origin}: requirements"), e.message().to_string())
        })?;
        r.validate(origin)?;
        Ok(r)
    }

    /// Checks every value; errors name `origin: requirements.KEY`.
    pub fn validate(&self, origin: &str) -> Result<()> {
        let k = |s: &str| format!("{origin}: requirements.{s}");
        for (i, c) in self.curves.iter().enumerate() {
            c.resolve(&k(&format!("curves[{i}]")))?;
        }
        for (name, v) in [
            ("min_phase_margin_deg", self.min_phase_margin_deg),
            ("max_noise_amplification", self.max_noise_amplification),
            ("max_pulling_hz", self.max_pulling_hz),
        ] {
            if let Some(v) = v {
                if !v.is_finite() || v < 0.0 {
                    return Err(Error::input(
                        k(name),
                        format!("expected a finite number >= 0, got {v}"),
                    ));
                }
            }
        }
        for (name, r) in [
            ("lower_ugf_hz", self.lower_ugf_hz),
            ("upper_ugf_hz", self.upper_ugf_hz),
            ("lower_pm_deg", self.lower_pm_deg),
        ] {
            let Some(r) = r else { continue };
            if r.min.is_some_and(|v| v.is_nan() || v <= 0.0)
                || r.max.is_some_and(|v| v.is_nan() || v <= 0.0)
                || matches!((r.min, r.max), (Some(a), Some(b)) if a > b)
            {
                let unit = if name.ends_with("deg") { "deg" } else { "Hz" };
                return Err(Error::input(
                    k(name),
                    format!("expected 0 < min <= max ({unit})"),
                ));
            }
        }
        if let Some(v) = self.max_enhancement_db {
            if !v.is_finite() {
                return Err(Error::input(
                    k("max_enhancement_db"),
                    format!("expected a finite number (dB), got {v}"),
                ));
            }
        }
        for (i, b) in self.min_suppression.iter().enumerate() {
            check_band(b.band_hz, &k(&format!("min_suppression[{i}].band_hz")))?;
            if !(b.min_factor > 0.0 && b.min_factor.is_finite()) {
                return Err(Error::input(
                    k(&format!("min_suppression[{i}].min_factor")),
                    "expected a finite factor > 0",
                ));
            }
        }
        Ok(())
    }
}

fn toml_err(e: &toml::de::Error, text: &str, origin: &str) -> Error {
    let at = match e.span() {
        Some(s) => {
            let before = &text[..s.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            format!("{origin}:{line}:{col}")
        }
        None => origin.to_string(),
    };
    Error::input(at, e.message().to_string())
}

/// What a loop measured, for [`judge`]. `None` fields are not judged.
pub struct Measured<'a> {
    /// The smallest phase margin over all crossings (deg).
    pub min_phase_margin_deg: Option<f64>,
    /// `max |1/(1+L)|`.
    pub max_noise_amplification: Option<f64>,
    /// The lower UGF (Hz).
    pub lower_ugf_hz: Option<f64>,
    /// Peak pulling (Hz).
    pub pulling_hz: Option<f64>,
    /// The ASD judged against the curves, at `f` Hz.
    pub asd: Option<&'a dyn Fn(f64) -> f64>,
    /// `|1 + L(f)|` for the suppression requirements.
    pub suppression: Option<&'a dyn Fn(f64) -> f64>,
}

/// One requirement's verdict (it reads back from a `summary.json`).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
pub struct Verdict {
    /// Which requirement.
    pub name: String,
    /// Passed.
    pub pass: bool,
    /// The measured value (for a curve: the ASD where the ratio is worst).
    pub measured: f64,
    /// The limit (for a curve: its value there).
    pub limit: f64,
    /// Margin: `limit/measured` for upper limits, `measured/limit` for lower ones (> 1 passes;
    /// a range gives the smaller of the two).
    pub margin: f64,
    /// Where (Hz), for a curve or band requirement.
    pub f: Option<f64>,
}

/// Worst ratio `g(f)/h(f)` (smallest) over a log grid of `n` points per decade in `band`.
fn worst_ratio(
    band: [f64; 2],
    g: impl Fn(f64) -> f64,
    h: impl Fn(f64) -> f64,
) -> (f64, f64, f64, f64) {
    let per_decade = 100.0;
    let n = (((band[1] / band[0]).log10() * per_decade).ceil() as usize).max(1);
    let mut best = (f64::INFINITY, band[0], 0.0, 0.0);
    for i in 0..=n {
        let f = band[0] * (band[1] / band[0]).powf(i as f64 / n as f64);
        let (a, b) = (g(f), h(f));
        if a / b < best.0 {
            best = (a / b, f, a, b);
        }
    }
    best
}

/// Judges `m` against `r` (requirements whose measurement is missing are skipped).
/// Curves and bands are judged on a log grid of 100 points per decade.
pub fn judge(r: &Requirements, m: &Measured) -> Result<Vec<Verdict>> {
    let mut v = Vec::new();
    let upper = |name: &str, meas: f64, lim: f64| Verdict {
        name: name.into(),
        pass: meas <= lim,
        measured: meas,
        limit: lim,
        margin: lim / meas,
        f: None,
    };
    let lower = |name: &str, meas: f64, lim: f64| Verdict {
        name: name.into(),
        pass: meas >= lim,
        measured: meas,
        limit: lim,
        margin: meas / lim,
        f: None,
    };
    if let (Some(l), Some(x)) = (r.min_phase_margin_deg, m.min_phase_margin_deg) {
        v.push(lower("min_phase_margin_deg", x, l));
    }
    if let (Some(l), Some(x)) = (r.max_noise_amplification, m.max_noise_amplification) {
        v.push(upper("max_noise_amplification", x, l));
    }
    if let (Some(l), Some(x)) = (r.max_pulling_hz, m.pulling_hz) {
        v.push(upper("max_pulling_hz", x, l));
    }
    if let (Some(rg), Some(x)) = (r.lower_ugf_hz, m.lower_ugf_hz) {
        let lo = rg.min.map_or(f64::INFINITY, |a| x / a);
        let hi = rg.max.map_or(f64::INFINITY, |b| b / x);
        v.push(Verdict {
            name: "lower_ugf_hz".into(),
            pass: lo >= 1.0 && hi >= 1.0,
            measured: x,
            limit: if lo < hi {
                rg.min.unwrap_or(0.0)
            } else {
                rg.max.unwrap_or(0.0)
            },
            margin: lo.min(hi),
            f: None,
        });
    }
    if let Some(asd) = m.asd {
        for (i, c) in r.curves.iter().enumerate() {
            let c = c.resolve(&format!("requirements.curves[{i}]"))?;
            let (ratio, f, lim, meas) = worst_ratio(c.band_hz, |f| c.at(f), asd);
            v.push(Verdict {
                name: c.name.clone(),
                pass: ratio >= 1.0,
                measured: meas,
                limit: lim,
                margin: ratio,
                f: Some(f),
            });
        }
    }
    if let Some(sup) = m.suppression {
        for b in &r.min_suppression {
            let (ratio, f, meas, lim) = worst_ratio(b.band_hz, sup, |_| b.min_factor);
            v.push(Verdict {
                name: format!("min_suppression[{} Hz, {} Hz]", b.band_hz[0], b.band_hz[1]),
                pass: ratio >= 1.0,
                measured: meas,
                limit: lim,
                margin: ratio,
                f: Some(f),
            });
        }
    }
    Ok(v)
}

/// A range verdict: margin `min(x/min, max/x)` (> 1 inside).
fn range_verdict(name: &str, x: f64, rg: Range) -> Verdict {
    let lo = rg.min.map_or(f64::INFINITY, |a| x / a);
    let hi = rg.max.map_or(f64::INFINITY, |b| b / x);
    Verdict {
        name: name.into(),
        pass: lo >= 1.0 && hi >= 1.0,
        measured: x,
        limit: if lo < hi {
            rg.min.unwrap_or(0.0)
        } else {
            rg.max.unwrap_or(0.0)
        },
        margin: lo.min(hi),
        f: None,
    }
}

/// A requirement whose measurement does not exist (no crossing, unstable loop): fails.
fn missing(name: &str, limit: f64) -> Verdict {
    Verdict {
        name: name.into(),
        pass: false,
        measured: f64::NAN,
        limit,
        margin: 0.0,
        f: None,
    }
}

/// Judges a design's [`Metrics`] (and its delayed loop `lp`, for the band suppressions and,
/// with `budget`, the curves against the predicted locked noise: the budget's total) against
/// every requirement of `r`. Unlike [`judge`], a requirement whose measurement is missing
/// (e.g. no lower UGF) fails instead of being skipped.
pub fn judge_metrics(
    r: &Requirements,
    m: &Metrics,
    lp: &Loop,
    budget: Option<&BudgetInputs>,
) -> Result<Vec<Verdict>> {
    let enh = m.max_enhancement_db.map(|d| 10f64.powf(d / 20.0));
    let sup = |f: f64| 1.0 / lp.closed_loop(f).norm();
    let asd = |f: f64| match budget {
        Some(b) => noise_budget(lp, b, &[f]).total[0],
        None => f64::NAN,
    };
    let measured = Measured {
        min_phase_margin_deg: m.min_pm_deg,
        max_noise_amplification: enh,
        lower_ugf_hz: m.lower_ugf_hz,
        pulling_hz: m.pulling_hz,
        asd: budget.map(|_| &asd as &dyn Fn(f64) -> f64),
        suppression: Some(&sup),
    };
    let mut v = judge(r, &measured)?;
    let pairs: [(&str, Option<f64>, bool); 4] = [
        (
            "min_phase_margin_deg",
            r.min_phase_margin_deg,
            m.min_pm_deg.is_none(),
        ),
        (
            "max_noise_amplification",
            r.max_noise_amplification,
            enh.is_none(),
        ),
        ("max_pulling_hz", r.max_pulling_hz, m.pulling_hz.is_none()),
        (
            "lower_ugf_hz",
            r.lower_ugf_hz.map(|g| g.min.or(g.max).unwrap_or(0.0)),
            m.lower_ugf_hz.is_none(),
        ),
    ];
    for (name, lim, absent) in pairs {
        if let (Some(l), true) = (lim, absent) {
            v.push(missing(name, l));
        }
    }
    if let Some(want) = r.stable {
        let ok = m.stable == Some(want);
        v.push(Verdict {
            name: "stable".into(),
            pass: ok,
            measured: m.stable.map_or(f64::NAN, |s| if s { 1.0 } else { 0.0 }),
            limit: if want { 1.0 } else { 0.0 },
            margin: if ok { 1.0 } else { 0.0 },
            f: None,
        });
    }
    for (name, rg, x) in [
        ("lower_pm_deg", r.lower_pm_deg, m.lower_pm_deg),
        ("upper_ugf_hz", r.upper_ugf_hz, m.upper_ugf_hz),
    ] {
        match (rg, x) {
            (Some(rg), Some(x)) => v.push(range_verdict(name, x, rg)),
            (Some(rg), None) => v.push(missing(name, rg.min.or(rg.max).unwrap_or(0.0))),
            _ => {}
        }
    }
    if let Some(n) = r.min_nulls_bridged {
        let x = m.nulls_bridged.unwrap_or(0) as f64;
        v.push(Verdict {
            name: "min_nulls_bridged".into(),
            pass: x >= n as f64,
            measured: x,
            limit: n as f64,
            margin: if n == 0 { f64::INFINITY } else { x / n as f64 },
            f: None,
        });
    }
    if let Some(l) = r.max_enhancement_db {
        match m.max_enhancement_db {
            // In dB the margin is a difference: 1 + (limit - measured)/20 dB keeps "> 1 passes".
            Some(x) => v.push(Verdict {
                name: "max_enhancement_db".into(),
                pass: x <= l,
                measured: x,
                limit: l,
                margin: 10f64.powf((l - x) / 20.0),
                f: m.max_enhancement_hz,
            }),
            None => v.push(missing("max_enhancement_db", l)),
        }
    }
    Ok(v)
}
