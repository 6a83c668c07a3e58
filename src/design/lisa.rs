//! The two-arm parts of a design file (LISA.md sections 1-3): `[[arms]]`, `[sensor]`,
//! `[delays]`; `[requirements]` is [`crate::requirements::Requirements`].
//!
//! ```toml
//! [[arms]]                 # arm 13 (the first mapping component)
//! length_m = 4.96e9        # or tau_s = one-way light time (s)
//! [[arms]]                 # arm 12
//! tau_s = 16.8055
//! [sensor]
//! kind = "modified-dual"   # single | common | difference | dual | modified-dual
//! e = "E"                  # optional: an expression over [stages] (default E = 1)
//! crossover_c = "FC"       # optional (modified-dual): default Table 5's F_C(tbar)
//! crossover_d = "FD"       # optional (modified-dual): default Table 5's F_D(tbar)
//! [delays]                 # pure delays in series with the loop (s), default 0
//! actuator_s = 5e-6
//! phasemeter_s = 2e-6
//! transponder_s = 5.305e-6
//! [doppler]                # optional, two arms: round-trip Doppler per arm (Hz), default 0
//! poly_13_hz = [15e6, 0.1] # c0 + c1 t + c2 t^2 + c3 t^3 (t in s from the run's start)
//! poly_12_hz = [-14e6]     # (a constant is one coefficient)
//! # or: csv = "orbit.csv"  # a time_s column then named columns (uniform time steps)
//! # column_13 = "doppler_round_trip_13_hz", column_12 = "doppler_round_trip_12_hz"
//! ```
//! A design without `[[arms]]` has one arm of round trip `link.tau_s` (GRACE-FO); without
//! `[sensor]` the sensor is the single arm.

use super::Expr;
use serde::Deserialize;

/// The speed of light (m/s), for arms given as lengths.
pub const C_M_PER_S: f64 = 299_792_458.0;

/// One arm: its one-way light time.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmSpec {
    /// A short name (`"13"`, `"12"` by default for two arms).
    pub name: String,
    /// One-way light time (s); a length `length_m` in the file is `length_m / c`.
    pub tau_s: f64,
}

/// The `[sensor]` section.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorSpec {
    /// The sensor's name (one of [`crate::sensor::SENSOR_NAMES`]).
    pub kind: String,
    /// The dual sensor's combining filter `E` (default 1).
    pub e: Option<Expr>,
    /// MDAL's common crossover `F_C` (default Table 5's for `tbar`).
    pub crossover_c: Option<Expr>,
    /// MDAL's dual crossover `F_D` (default Table 5's for `tbar`).
    pub crossover_d: Option<Expr>,
}

/// Pure delays in series with the loop (Table 8), each `>= 0` s.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Delays {
    /// Laser actuator (s).
    pub actuator_s: f64,
    /// Phasemeter (s).
    pub phasemeter_s: f64,
    /// Far spacecraft's transponder (s).
    pub transponder_s: f64,
}

impl Delays {
    /// The loop's total pure delay (s).
    pub fn total(&self) -> f64 {
        self.actuator_s + self.phasemeter_s + self.transponder_s
    }
}

/// The round-trip Doppler of each arm (arm 13, arm 12) as the master's beat notes see it
/// (`[doppler]`, two-arm designs; the two-arm time-domain model reads it).
#[derive(Debug, Clone, PartialEq)]
pub enum ArmDopplerSpec {
    /// Polynomials in time (Hz, Hz/s, ...), lowest order first.
    Poly([Vec<f64>; 2]),
    /// A CSV file: a `time_s` column (uniform steps) and the two named columns.
    Csv {
        /// The file as written (relative to the working directory).
        path: String,
        /// Column names of arm 13 and arm 12.
        columns: [String; 2],
    },
}

/// The most polynomial coefficients per arm (cubic).
pub const MAX_DOPPLER_COEFFS: usize = 4;

/// `[doppler]` as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDoppler {
    pub(super) poly_13_hz: Option<Vec<f64>>,
    pub(super) poly_12_hz: Option<Vec<f64>>,
    pub(super) csv: Option<String>,
    pub(super) column_13: Option<String>,
    pub(super) column_12: Option<String>,
}

/// An arm as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawArm {
    pub(super) name: Option<String>,
    pub(super) tau_s: Option<f64>,
    pub(super) length_m: Option<f64>,
}

/// The sensor as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSensor {
    pub(super) kind: String,
    pub(super) e: Option<String>,
    pub(super) crossover_c: Option<String>,
    pub(super) crossover_d: Option<String>,
}

use super::schema::Validator;
use super::{Link, Stage};
use crate::sensor::{check_proper, MAX_ARM_TIME_S, SENSOR_NAMES};
use crate::Result;
use std::collections::BTreeMap;

impl Validator<'_> {
    /// The arms (empty: one arm of round trip `link.tau_s`). With `[[arms]]`, `link.tau_s`
    /// becomes the first arm's round trip, and must not be given too.
    pub(super) fn arms(
        &self,
        raw: Option<Vec<RawArm>>,
        link_given: bool,
        link: &mut Link,
    ) -> Result<Vec<ArmSpec>> {
        let Some(raw) = raw else {
            return Ok(Vec::new());
        };
        if raw.is_empty() || raw.len() > 2 {
            return Err(self.err(
                "arms",
                format!("expected one or two [[arms]], found {}", raw.len()),
            ));
        }
        let mut out = Vec::new();
        for (i, a) in raw.into_iter().enumerate() {
            let tau = match (a.tau_s, a.length_m) {
                (Some(t), None) => {
                    self.arm_time(&format!("arms[{i}].tau_s"), t, t)?;
                    t
                }
                (None, Some(l)) => {
                    self.arm_time(&format!("arms[{i}].length_m"), l / C_M_PER_S, l)?;
                    l / C_M_PER_S
                }
                _ => {
                    return Err(self.err(
                        &format!("arms[{i}]"),
                        "give exactly one of `tau_s` (one-way light time, s) or `length_m` (m)",
                    ))
                }
            };
            let default = if i == 0 { "13" } else { "12" };
            out.push(ArmSpec {
                name: a.name.unwrap_or_else(|| default.to_string()),
                tau_s: tau,
            });
        }
        if link_given && link.tau_s != Link::default().tau_s {
            return Err(self.err(
                "link.tau_s",
                "a design with [[arms]] takes its round trip from the arms; remove `link.tau_s`",
            ));
        }
        link.tau_s = 2.0 * out[0].tau_s;
        Ok(out)
    }

    fn arm_time(&self, key: &str, tau: f64, written: f64) -> Result<()> {
        if !tau.is_finite() || tau <= 0.0 {
            return Err(self.err(key, format!("must be finite and > 0, found {written}")));
        }
        if tau > MAX_ARM_TIME_S {
            return Err(self.err(
                key,
                format!(
                    "{written} gives a one-way light time of {tau} s, above the limit of \
                     {MAX_ARM_TIME_S} s (a unit error?)"
                ),
            ));
        }
        Ok(())
    }

    /// The `[sensor]` section: a known kind, two arms for a two-arm sensor (of different
    /// lengths for the dual ones), filters only where the kind takes them, each proper.
    pub(super) fn sensor(
        &self,
        rs: RawSensor,
        arms: &[ArmSpec],
        stages: &BTreeMap<String, Stage>,
    ) -> Result<SensorSpec> {
        let kind = if rs.kind == "mdal" {
            "modified-dual".to_string()
        } else {
            rs.kind
        };
        if !SENSOR_NAMES.contains(&kind.as_str()) {
            return Err(self.err(
                "sensor.kind",
                format!(
                    "unknown sensor {kind:?}; expected one of {}",
                    SENSOR_NAMES.join(", ")
                ),
            ));
        }
        if kind != "single" && arms.len() != 2 {
            return Err(self.err(
                "sensor.kind",
                format!(
                    "the {kind} sensor combines two arms, but the design has {} (add two \
                     [[arms]] or use kind = \"single\")",
                    arms.len().max(1)
                ),
            ));
        }
        if (kind == "dual" || kind == "modified-dual") && arms[0].tau_s == arms[1].tau_s {
            return Err(self.err(
                "sensor.kind",
                format!("the {kind} sensor needs arms of different lengths (dtau = 0)"),
            ));
        }
        let takes_e = kind == "dual" || kind == "modified-dual";
        let takes_x = kind == "modified-dual";
        let filter = |key: &str, text: Option<String>, takes: bool| -> Result<Option<Expr>> {
            let Some(t) = text else { return Ok(None) };
            let path = format!("sensor.{key}");
            if !takes {
                return Err(self.err(&path, format!("the {kind} sensor takes no `{key}` filter")));
            }
            let e = self.expr(&path, &t, stages)?;
            let lti = e
                .to_lti_with(&|n| stages.get(n).map(Stage::lti))
                .map_err(|m| self.err(&path, m))?;
            check_proper(&lti, &path).map_err(|err| match err {
                crate::Error::Input { message, .. } => self.err(&path, message),
                other => other,
            })?;
            Ok(Some(e))
        };
        Ok(SensorSpec {
            e: filter("e", rs.e, takes_e)?,
            crossover_c: filter("crossover_c", rs.crossover_c, takes_x)?,
            crossover_d: filter("crossover_d", rs.crossover_d, takes_x)?,
            kind,
        })
    }

    /// The `[doppler]` section: two arms, either polynomials (each coefficient finite, at
    /// most [`MAX_DOPPLER_COEFFS`]) or a CSV file with its column names, not both.
    pub(super) fn arm_doppler(
        &self,
        raw: Option<RawDoppler>,
        arms: &[ArmSpec],
    ) -> Result<Option<ArmDopplerSpec>> {
        let Some(r) = raw else { return Ok(None) };
        if arms.len() != 2 {
            return Err(self.err(
                "doppler",
                "[doppler] gives the Doppler of two arms; this design has one (add two [[arms]])",
            ));
        }
        let poly = r.poly_13_hz.is_some() || r.poly_12_hz.is_some();
        if let Some(path) = r.csv {
            if poly {
                return Err(self.err(
                    "doppler.csv",
                    "give either `csv` or `poly_13_hz`/`poly_12_hz`, not both",
                ));
            }
            let col = |c: Option<String>, d: &str| c.unwrap_or_else(|| d.to_string());
            return Ok(Some(ArmDopplerSpec::Csv {
                path,
                columns: [
                    col(r.column_13, "doppler_round_trip_13_hz"),
                    col(r.column_12, "doppler_round_trip_12_hz"),
                ],
            }));
        }
        if r.column_13.is_some() || r.column_12.is_some() {
            return Err(self.err("doppler.column_13", "column names need `csv = \"FILE\"`"));
        }
        let mut out = [Vec::new(), Vec::new()];
        for (i, (k, c)) in [("poly_13_hz", r.poly_13_hz), ("poly_12_hz", r.poly_12_hz)]
            .into_iter()
            .enumerate()
        {
            let c = c.unwrap_or_default();
            if c.len() > MAX_DOPPLER_COEFFS || c.iter().any(|x| !x.is_finite()) {
                return Err(self.err(
                    &format!("doppler.{k}"),
                    format!(
                        "expected at most {MAX_DOPPLER_COEFFS} finite coefficients (Hz, Hz/s, \
                         ...), found {c:?}"
                    ),
                ));
            }
            out[i] = c;
        }
        Ok(Some(ArmDopplerSpec::Poly(out)))
    }

    /// Each delay finite and `>= 0`, at most a second (a unit error above that).
    pub(super) fn delays(&self, d: &Delays) -> Result<()> {
        for (k, x) in [
            ("delays.actuator_s", d.actuator_s),
            ("delays.phasemeter_s", d.phasemeter_s),
            ("delays.transponder_s", d.transponder_s),
        ] {
            if !x.is_finite() || !(0.0..=1.0).contains(&x) {
                return Err(self.err(k, format!("expected a delay in [0, 1] s, found {x}")));
            }
        }
        Ok(())
    }
}
