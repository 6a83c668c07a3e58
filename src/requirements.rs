//! Requirements a loop is judged against: ASD curves and scalar limits, read from a
//! `[requirements]` TOML table and checked, and the [`Verdict`] a judge gives each. The judge
//! itself (what is measured, how curves are refined) is [`crate::verdict`], above the
//! analysis; this module is types and validation only and imports nothing of the analysis.
//! Independent of any mission (LISA.md's two curves are ready-made as
//! [`Curve::tdi_capability`] and [`Curve::prestabilised_laser`]).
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
    /// Every key of the `[requirements]` table, in the order the judge gives its verdicts
    /// (`curves` and `min_suppression` are lists: one verdict per entry).
    pub const KEYS: [&'static str; 11] = [
        "stable",
        "lower_ugf_hz",
        "lower_pm_deg",
        "min_phase_margin_deg",
        "upper_ugf_hz",
        "min_nulls_bridged",
        "max_enhancement_db",
        "max_noise_amplification",
        "max_pulling_hz",
        "curves",
        "min_suppression",
    ];

    /// How many verdicts the table asks for: one per scalar key given, one per curve and band.
    pub fn count(&self) -> usize {
        let scalars = [
            self.stable.is_some(),
            self.lower_ugf_hz.is_some(),
            self.lower_pm_deg.is_some(),
            self.min_phase_margin_deg.is_some(),
            self.upper_ugf_hz.is_some(),
            self.min_nulls_bridged.is_some(),
            self.max_enhancement_db.is_some(),
            self.max_noise_amplification.is_some(),
            self.max_pulling_hz.is_some(),
        ];
        scalars.iter().filter(|&&b| b).count() + self.curves.len() + self.min_suppression.len()
    }

    /// Whether the table asks for nothing.
    pub fn is_empty(&self) -> bool {
        self.count() == 0
    }

    /// The `[requirements]` table of a TOML file (`analyze --requirements FILE`, the Python
    /// `requirements=`): an error naming the file if it has none or an empty one.
    pub fn load(path: &std::path::Path) -> Result<Requirements> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let origin = path.display().to_string();
        let r = Requirements::from_toml_str(&text, &origin)?;
        if r.is_empty() {
            return Err(Error::input(
                origin,
                "no [requirements] table (or an empty one): expected e.g. `[requirements]` \
                 with `min_phase_margin_deg = 30.0`",
            ));
        }
        Ok(r)
    }

    /// Reads the `[requirements]` table of a TOML document (`origin` names it in errors;
    /// an absent table is no requirements). Syntax and type errors give `origin:line:column`
    /// and toml's message with the key; values are then checked by key.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Requirements> {
        // Other tables of the document belong to other readers: only `requirements` is ours.
        let value: toml::Table = toml::from_str(text).map_err(|e| toml_err(&e, text, origin))?;
        let Some(req) = value.get("requirements") else {
            return Ok(Requirements::default());
        };
        // An unknown key is named as the key it is, with the kinds the judge knows.
        if let Some(t) = req.as_table() {
            if let Some(k) = t.keys().find(|k| !Requirements::KEYS.contains(&k.as_str())) {
                return Err(Error::input(
                    format!("{origin}: requirements.{k}"),
                    format!(
                        "unknown requirement; the judge knows {}",
                        Requirements::KEYS.join(", ")
                    ),
                ));
            }
        }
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

/// One requirement's verdict (it reads back from a `summary.json`: a measurement that does
/// not exist is written as `null` and read back as NaN).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
pub struct Verdict {
    /// Which requirement: its key (`min_phase_margin_deg`), a curve's name, or
    /// `min_suppression[f_lo Hz, f_hi Hz]`.
    pub name: String,
    /// Its place in the table: `requirements.KEY`, `requirements.curves[i]`,
    /// `requirements.min_suppression[i]`.
    pub key: String,
    /// Passed.
    pub pass: bool,
    /// The measured value (for a curve: the ASD where the ratio is worst); NaN (`null`) if
    /// the measurement does not exist (see `note`).
    #[serde(deserialize_with = "nan_if_null")]
    pub measured: f64,
    /// The limit (for a curve: its value there).
    #[serde(deserialize_with = "nan_if_null")]
    pub limit: f64,
    /// Margin: `limit/measured` for upper limits, `measured/limit` for lower ones (>= 1
    /// passes; a range gives the smaller of the two; a limit in dB gives
    /// `10^((limit - measured)/20)`); 0 when the measurement does not exist.
    #[serde(deserialize_with = "nan_if_null")]
    pub margin: f64,
    /// Where (Hz), for a curve, a band or a peak.
    pub f: Option<f64>,
    /// Why a requirement failed without a measurement (no crossing, loop unstable, not
    /// computed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// `null` (serde_json's NaN) as NaN.
fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

impl Verdict {
    /// The requirement in words, with the sense of its limit (by its key: a curve's name is
    /// free text).
    pub fn describe(&self) -> String {
        let k = self.key.trim_start_matches("requirements.");
        match k {
            "stable" => "closed loop stable (Nyquist; 1 = stable)".into(),
            "lower_ugf_hz" => "lower unity-gain frequency within range (Hz)".into(),
            "lower_pm_deg" => "phase margin at the lower UGF within range (deg)".into(),
            "min_phase_margin_deg" => "smallest phase margin >= limit (deg)".into(),
            "upper_ugf_hz" => "upper unity-gain frequency within range (Hz)".into(),
            "min_nulls_bridged" => "arm nulls below the upper UGF >= limit".into(),
            "max_enhancement_db" => "max noise enhancement 20 log10 |1/(1+L)| <= limit (dB)".into(),
            "max_noise_amplification" => "max noise amplification |1/(1+L)| <= limit".into(),
            "max_pulling_hz" => "Doppler pulling (RMS) <= limit (Hz)".into(),
            k if k.starts_with("curves") => {
                format!("locked noise below curve `{}` (Hz/√Hz)", self.name)
            }
            k if k.starts_with("min_suppression") => format!(
                "suppression |1+L| >= limit in {}",
                self.name.trim_start_matches("min_suppression")
            ),
            _ => self.name.clone(),
        }
    }

    /// One line: `PASS|FAIL what: measured vs limit [at f Hz] (margin xM)[: note]`.
    pub fn line(&self) -> String {
        format!(
            "{} {}: {} vs limit {}{} (margin x{}){}",
            if self.pass { "PASS" } else { "FAIL" },
            self.describe(),
            num(self.measured),
            num(self.limit),
            self.f
                .map_or(String::new(), |f| format!(" at {} Hz", num(f))),
            num(self.margin),
            self.note
                .as_ref()
                .map_or(String::new(), |n| format!(": {n}"))
        )
    }
}

/// The verdicts as text: `requirements: N of M met`, then one indented [`Verdict::line`]
/// each (what `analyze` prints for one- and two-arm designs).
pub fn verdict_lines(vs: &[Verdict]) -> String {
    let met = vs.iter().filter(|v| v.pass).count();
    let mut out = format!("requirements: {met} of {} met\n", vs.len());
    for v in vs {
        out.push_str("  ");
        out.push_str(&v.line());
        out.push('\n');
    }
    out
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
