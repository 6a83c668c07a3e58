//! Reading a design file: TOML -> raw serde types -> validated [`Design`].
//!
//! Errors say where: TOML syntax and type errors keep toml's line and column and add the key
//! path toml reports; validation errors name the key path (`stages.G1.poles_hz[1]`).

use super::expr::{is_valid_name, Expr};
use super::{
    Actuator, Convention, Design, Link, Noise, NoiseSource, Repeater, Root, SimSettings, Stage,
    ZpkStage,
};
use crate::{Error, Result};
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDesign {
    name: Option<String>,
    description: Option<String>,
    controller: String,
    economized_controller: Option<String>,
    stages: BTreeMap<String, RawStage>,
    #[serde(default)]
    link: Link,
    #[serde(default)]
    repeater: Repeater,
    #[serde(default)]
    actuator: Actuator,
    #[serde(default)]
    noise: Noise,
    #[serde(default)]
    sim: SimSettings,
}

#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
enum RawStage {
    Gain {
        k: f64,
    },
    Zpk {
        convention: Option<Convention>,
        #[serde(default = "one")]
        k: f64,
        #[serde(default)]
        zeros_hz: Vec<Root>,
        #[serde(default)]
        poles_hz: Vec<Root>,
    },
    Parallel {
        convention: Option<Convention>,
        branches: Vec<RawBranch>,
    },
    Differentiator {},
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBranch {
    convention: Option<Convention>,
    #[serde(default = "one")]
    k: f64,
    #[serde(default)]
    zeros_hz: Vec<Root>,
    #[serde(default)]
    poles_hz: Vec<Root>,
}

fn one() -> f64 {
    1.0
}

/// A root is a plain number (real root, Hz) or an inline table `{ f_hz = .., q = .. }`.
impl<'de> Deserialize<'de> for Root {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Root;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "a frequency in Hz (a number) or a complex pair `{ f_hz = 10.0, q = 0.7 }`",
                )
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> std::result::Result<Root, E> {
                Ok(Root::Real(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<Root, E> {
                Ok(Root::Real(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<Root, E> {
                Ok(Root::Real(v as f64))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut m: A) -> std::result::Result<Root, A::Error> {
                let (mut f_hz, mut q) = (None, None);
                while let Some(key) = m.next_key::<String>()? {
                    match key.as_str() {
                        "f_hz" => f_hz = Some(m.next_value::<f64>()?),
                        "q" => q = Some(m.next_value::<f64>()?),
                        other => return Err(de::Error::unknown_field(other, &["f_hz", "q"])),
                    }
                }
                Ok(Root::Pair {
                    f_hz: f_hz.ok_or_else(|| de::Error::missing_field("f_hz"))?,
                    q: q.ok_or_else(|| de::Error::missing_field("q"))?,
                })
            }
        }
        d.deserialize_any(V)
    }
}

/// Parses and validates `text`; `origin` prefixes every error.
pub(super) fn parse(text: &str, origin: &str) -> Result<Design> {
    let raw: RawDesign = toml::from_str(text).map_err(|e| toml_error(e, text, origin))?;
    let v = Validator { origin };

    let mut stages = BTreeMap::new();
    for (name, rs) in raw.stages {
        let path = format!("stages.{name}");
        if !is_valid_name(&name) {
            return Err(v.err(
                &path,
                format!("stage name `{name}` cannot be used in an expression: use letters, digits and `_`, starting with a letter or `_`"),
            ));
        }
        let stage = match rs {
            RawStage::Gain { k } => {
                v.finite(&format!("{path}.k"), k)?;
                Stage::Gain { k }
            }
            RawStage::Zpk {
                convention,
                k,
                zeros_hz,
                poles_hz,
            } => Stage::Zpk(v.zpk(
                &path,
                ZpkStage {
                    k,
                    convention: convention.unwrap_or_default(),
                    zeros_hz,
                    poles_hz,
                },
            )?),
            RawStage::Parallel {
                convention,
                branches,
            } => {
                if branches.is_empty() {
                    return Err(v.err(
                        &format!("{path}.branches"),
                        "a parallel stage needs at least one branch",
                    ));
                }
                let mut out = Vec::with_capacity(branches.len());
                for (i, b) in branches.into_iter().enumerate() {
                    out.push(v.zpk(
                        &format!("{path}.branches[{i}]"),
                        ZpkStage {
                            k: b.k,
                            convention: b.convention.or(convention).unwrap_or_default(),
                            zeros_hz: b.zeros_hz,
                            poles_hz: b.poles_hz,
                        },
                    )?);
                }
                Stage::Parallel { branches: out }
            }
            RawStage::Differentiator {} => Stage::Differentiator,
        };
        stages.insert(name, stage);
    }

    let controller = v.expr("controller", &raw.controller, &stages)?;
    let economized_controller = match &raw.economized_controller {
        Some(t) => Some(v.expr("economized_controller", t, &stages)?),
        None => None,
    };

    let link = raw.link;
    v.positive("link.tau_s", link.tau_s)?;
    v.positive("link.economized.zero_hz", link.economized.zero_hz)?;
    if link.economized.poles_hz.is_empty() {
        return Err(v.err(
            "link.economized.poles_hz",
            "needs at least one pole (T_econ must roll off)",
        ));
    }
    for (i, p) in link.economized.poles_hz.iter().enumerate() {
        v.positive(&format!("link.economized.poles_hz[{i}]"), *p)?;
    }
    v.positive("repeater.ugf_hz", raw.repeater.ugf_hz)?;
    v.positive("actuator.pole_hz", raw.actuator.pole_hz)?;
    v.noise("noise.laser", &raw.noise.laser)?;
    v.noise("noise.shot", &raw.noise.shot)?;
    let sim = raw.sim;
    v.positive("sim.hifi_rate_hz", sim.hifi_rate_hz)?;
    v.positive("sim.econ_rate_hz", sim.econ_rate_hz)?;
    v.finite("sim.lock_time_s", sim.lock_time_s)?;
    if sim.lock_time_s < 0.0 {
        return Err(v.err(
            "sim.lock_time_s",
            format!("must be >= 0 s, found {}", sim.lock_time_s),
        ));
    }
    v.positive("sim.guard_hz", sim.guard_hz)?;

    let name = raw.name.unwrap_or_else(|| {
        std::path::Path::new(origin)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| origin.to_string())
    });
    Ok(Design {
        name,
        description: raw.description.unwrap_or_default(),
        stages,
        controller,
        economized_controller,
        link,
        repeater: raw.repeater,
        actuator: raw.actuator,
        noise: raw.noise,
        sim,
        origin: origin.to_string(),
        source_text: text.to_string(),
    })
}

/// A toml error as an [`Error::Input`]: origin `file:line:column`, the message with toml's
/// excerpt of the line, and the key path when toml knows it.
fn toml_error(mut e: toml::de::Error, text: &str, origin: &str) -> Error {
    let span = e.span();
    let shown = e.to_string();
    // Without the input, toml's Display names the key path instead of quoting the line.
    e.set_input(None);
    let keys = e
        .to_string()
        .lines()
        .find_map(|l| l.strip_prefix("in `").and_then(|l| l.strip_suffix('`')))
        .map(str::to_string);
    let at = match span {
        Some(s) => {
            let (line, col) = line_col(text, s.start);
            format!("{origin}:{line}:{col}")
        }
        None => origin.to_string(),
    };
    let at = match keys {
        Some(k) => format!("{at}: {k}"),
        None => at,
    };
    Error::input(at, shown.trim_end().to_string())
}

/// 1-based line and column (in characters) of byte offset `pos`.
fn line_col(text: &str, pos: usize) -> (usize, usize) {
    let before = &text[..pos.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

struct Validator<'a> {
    origin: &'a str,
}

impl Validator<'_> {
    fn err(&self, path: &str, message: impl Into<String>) -> Error {
        Error::input(format!("{}: {path}", self.origin), message)
    }

    fn finite(&self, path: &str, x: f64) -> Result<()> {
        if x.is_finite() {
            Ok(())
        } else {
            Err(self.err(path, format!("must be a finite number, found {x}")))
        }
    }

    fn positive(&self, path: &str, x: f64) -> Result<()> {
        self.finite(path, x)?;
        if x > 0.0 {
            Ok(())
        } else {
            Err(self.err(path, format!("must be > 0, found {x}")))
        }
    }

    fn root(&self, path: &str, r: &Root) -> Result<()> {
        match *r {
            Root::Real(f) => {
                self.finite(path, f)?;
                if f < 0.0 {
                    return Err(self.err(
                        path,
                        format!("negative frequency {f} Hz: it would put the root at s = +2 pi * {} rad/s, in the right half plane, which is not supported (use f >= 0; 0 Hz is the origin)", -f),
                    ));
                }
                Ok(())
            }
            Root::Pair { f_hz, q } => {
                let pf = format!("{path}.f_hz");
                self.finite(&pf, f_hz)?;
                if f_hz <= 0.0 {
                    return Err(self.err(
                        &pf,
                        format!("a complex pair needs f_hz > 0 (right-half-plane roots are not supported), found {f_hz}"),
                    ));
                }
                let pq = format!("{path}.q");
                self.finite(&pq, q)?;
                if q <= 0.0 {
                    return Err(self.err(
                        &pq,
                        format!("q must be > 0 (q <= 0 puts the pair on the imaginary axis or in the right half plane, which is not supported), found {q}"),
                    ));
                }
                Ok(())
            }
        }
    }

    fn zpk(&self, path: &str, z: ZpkStage) -> Result<ZpkStage> {
        self.finite(&format!("{path}.k"), z.k)?;
        for (key, roots) in [("zeros_hz", &z.zeros_hz), ("poles_hz", &z.poles_hz)] {
            for (i, r) in roots.iter().enumerate() {
                self.root(&format!("{path}.{key}[{i}]"), r)?;
            }
        }
        Ok(z)
    }

    fn noise(&self, path: &str, n: &NoiseSource) -> Result<()> {
        self.positive(&format!("{path}.asd_at_1hz"), n.asd_at_1hz)?;
        if !(-2..=2).contains(&n.exponent) {
            return Err(self.err(
                &format!("{path}.exponent"),
                format!(
                    "unsupported exponent {}: the ASD ~ f^exponent must use -2, -1, 0, 1 or 2",
                    n.exponent
                ),
            ));
        }
        Ok(())
    }

    fn expr(&self, path: &str, text: &str, stages: &BTreeMap<String, Stage>) -> Result<Expr> {
        let e = Expr::parse(text).map_err(|e| self.err(path, e.to_string()))?;
        for n in e.stage_names() {
            if !stages.contains_key(n) {
                let known: Vec<&str> = stages.keys().map(String::as_str).collect();
                return Err(self.err(
                    path,
                    format!(
                        "unknown stage `{n}` in `{text}`; known stages: {}",
                        if known.is_empty() {
                            "none (define them under [stages.NAME])".to_string()
                        } else {
                            known.join(", ")
                        }
                    ),
                ));
            }
        }
        Ok(e)
    }
}
