//! Reading a design file: TOML -> raw serde types -> validated [`Design`].
//!
//! Errors say where: TOML syntax and type errors keep toml's line and column and add the key
//! path toml reports; validation errors name the key path (`stages.G1.poles_hz[1]`).

use super::expr::{is_valid_name, Expr};
use super::lisa::{Delays, RawArm, RawSensor};
use super::{
    Actuator, Convention, Design, Link, NoiseLevel, Repeater, Root, SimSettings, Stage, ZpkStage,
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
    link: Option<Link>,
    arms: Option<Vec<RawArm>>,
    sensor: Option<RawSensor>,
    #[serde(default)]
    delays: Delays,
    requirements: Option<crate::requirements::Requirements>,
    doppler: Option<super::lisa::RawDoppler>,
    #[serde(default)]
    repeater: Repeater,
    #[serde(default)]
    actuator: Actuator,
    #[serde(default)]
    noise: super::Noise,
    #[serde(default)]
    sim: SimSettings,
}

/// A stage as written: one flat table (rather than an internally tagged enum) so that toml
/// keeps the line and column of every key in its errors; which keys a type takes is checked
/// after deserialisation.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStage {
    #[serde(rename = "type")]
    kind: StageKind,
    convention: Option<Convention>,
    k: Option<f64>,
    zeros_hz: Option<Vec<Root>>,
    poles_hz: Option<Vec<Root>>,
    branches: Option<Vec<RawBranch>>,
}

#[derive(Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
enum StageKind {
    Gain,
    Zpk,
    Parallel,
    Differentiator,
}

impl StageKind {
    fn name(self) -> &'static str {
        match self {
            StageKind::Gain => "gain",
            StageKind::Zpk => "zpk",
            StageKind::Parallel => "parallel",
            StageKind::Differentiator => "differentiator",
        }
    }

    /// The keys (besides `type`) a stage of this type takes.
    fn keys(self) -> &'static [&'static str] {
        match self {
            StageKind::Gain => &["k"],
            StageKind::Zpk => &["convention", "k", "zeros_hz", "poles_hz"],
            StageKind::Parallel => &["convention", "branches"],
            StageKind::Differentiator => &[],
        }
    }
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
/// The highest root frequency a stage may have (Hz): far above any phasemeter's band; roots
/// near 1e300 Hz once made the analysis walk for ever.
pub const MAX_ROOT_HZ: f64 = 1e12;
/// The range of a complex pair's quality factor `q` (q = 1e-300 once overflowed its roots).
pub const MIN_Q: f64 = 1e-6;
/// See [`MIN_Q`].
pub const MAX_Q: f64 = 1e6;

pub(super) fn parse(text: &str, origin: &str) -> Result<Design> {
    // A byte-order mark (Windows editors) is not part of the TOML.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let raw: RawDesign = toml::from_str(text).map_err(|e| toml_error(e, text, origin))?;
    let v = Validator { origin, text };

    let mut stages = BTreeMap::new();
    for (name, rs) in raw.stages {
        let path = format!("stages.{name}");
        if !is_valid_name(&name) {
            return Err(v.err(
                &path,
                format!("stage name `{name}` cannot be used in an expression: use letters, digits and `_`, starting with a letter or `_`"),
            ));
        }
        let stage = v.stage(&path, rs)?;
        stages.insert(name, stage);
    }

    let controller = v.expr("controller", &raw.controller, &stages)?;
    let economized_controller = match &raw.economized_controller {
        Some(t) => Some(v.expr("economized_controller", t, &stages)?),
        None => None,
    };

    let link_given = raw.link.is_some();
    let mut link = raw.link.unwrap_or_default();
    v.positive("link.tau_s", link.tau_s)?;
    let max_tau = crate::response::grid::MAX_TAU_S;
    if link.tau_s > max_tau {
        return Err(v.err(
            "link.tau_s",
            format!(
                "{:e} s: expected a round-trip light time of at most {max_tau} s",
                link.tau_s
            ),
        ));
    }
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
    for (key, level) in raw.noise.iter() {
        v.noise(&format!("noise.{key}"), level)?;
    }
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

    let arms = v.arms(raw.arms, link_given, &mut link)?;
    let sensor = match raw.sensor {
        Some(rs) => Some(v.sensor(rs, &arms, &stages)?),
        None => None,
    };
    v.delays(&raw.delays)?;
    let arm_doppler = v.arm_doppler(raw.doppler, &arms)?;
    let requirements = raw.requirements.unwrap_or_default();
    requirements.validate(origin)?;

    let name = raw.name.unwrap_or_else(|| {
        std::path::Path::new(origin)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| origin.to_string())
    });
    // A name goes into manifests, file listings, SVG and HTML: no control characters.
    if let Some(c) = name.chars().find(|c| c.is_control()) {
        return Err(v.err(
            "name",
            format!(
                "contains the control character U+{:04X}: expected printable text",
                c as u32
            ),
        ));
    }
    Ok(Design {
        name,
        description: raw.description.unwrap_or_default(),
        stages,
        controller,
        economized_controller,
        link,
        arms,
        sensor,
        delays: raw.delays,
        arm_doppler,
        requirements,
        repeater: raw.repeater,
        actuator: raw.actuator,
        noise: raw.noise,
        sim,
        origin: origin.to_string(),
        source_text: text.to_string(),
        overrides: Vec::new(),
    })
}

/// A toml error as an [`Error::Input`]: origin `file:line:column: key.path` (the key path
/// when toml knows it), the message followed by the offending line with a caret.
fn toml_error(mut e: toml::de::Error, text: &str, origin: &str) -> Error {
    let span = e.span();
    // Without the input, toml's Display names the key path instead of quoting the line.
    e.set_input(None);
    let keys = e
        .to_string()
        .lines()
        .find_map(|l| l.strip_prefix("in `").and_then(|l| l.strip_suffix('`')))
        .map(str::to_string);
    let mut at = match &span {
        Some(s) => {
            let (line, col) = line_col(text, s.start);
            format!("{origin}:{line}:{col}")
        }
        None => origin.to_string(),
    };
    if let Some(k) = keys {
        at = format!("{at}: {k}");
    }
    let mut message = e.message().trim_end().to_string();
    if let Some(s) = span {
        message.push_str(&snippet(text, s.start, s.end));
    }
    Error::input(at, message)
}

/// 1-based line and column (in characters) of byte offset `pos`.
fn line_col(text: &str, pos: usize) -> (usize, usize) {
    let pos = floor_char_boundary(text, pos);
    let before = &text[..pos];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

fn floor_char_boundary(text: &str, pos: usize) -> usize {
    let mut p = pos.min(text.len());
    while !text.is_char_boundary(p) {
        p -= 1;
    }
    p
}

/// The line holding byte offset `start`, with carets under `start..end` (at least one).
fn snippet(text: &str, start: usize, end: usize) -> String {
    let (line, col) = line_col(text, start);
    let content = text
        .split('\n')
        .nth(line - 1)
        .unwrap_or("")
        .trim_end_matches('\r');
    let end = floor_char_boundary(text, end.max(start));
    let start = floor_char_boundary(text, start);
    let width = text[start..end]
        .split('\n')
        .next()
        .map_or(0, |s| s.chars().count())
        .max(1);
    let gutter = " ".repeat(line.to_string().len());
    format!(
        "\n{gutter} |\n{line} | {content}\n{gutter} | {}{}",
        " ".repeat(col - 1),
        "^".repeat(width)
    )
}

/// Byte span of the value at `path` (`a.b[2].c`) in `text`.
fn locate(text: &str, path: &str) -> Option<std::ops::Range<usize>> {
    let doc = toml::de::DeTable::parse(text).ok()?;
    let mut segs: Vec<Result<&str, usize>> = Vec::new();
    for part in path.split('.') {
        let (name, rest) = part.split_once('[').map_or((part, ""), |(n, r)| (n, r));
        segs.push(Ok(name));
        for idx in rest.split('[') {
            if let Some(i) = idx.strip_suffix(']') {
                segs.push(Err(i.parse().ok()?));
            }
        }
    }
    let (first, rest) = segs.split_first()?;
    let mut v = doc.get_ref().get(*first.as_ref().ok()?)?;
    for seg in rest {
        v = match seg {
            Ok(name) => v.get_ref().as_table()?.get(*name)?,
            Err(idx) => v.get_ref().get(*idx)?,
        };
    }
    Some(v.span())
}

pub(super) struct Validator<'a> {
    origin: &'a str,
    text: &'a str,
}

impl Validator<'_> {
    /// An error at `path`, with its line and column and an excerpt when it can be found.
    pub(super) fn err(&self, path: &str, message: impl Into<String>) -> Error {
        let message = message.into();
        match locate(self.text, path) {
            Some(s) => {
                let (line, col) = line_col(self.text, s.start);
                Error::input(
                    format!("{}:{line}:{col}: {path}", self.origin),
                    format!("{message}{}", snippet(self.text, s.start, s.end)),
                )
            }
            None => Error::input(format!("{}: {path}", self.origin), message),
        }
    }

    pub(super) fn finite(&self, path: &str, x: f64) -> Result<()> {
        if x.is_finite() {
            Ok(())
        } else {
            Err(self.err(path, format!("must be a finite number, found {x}")))
        }
    }

    pub(super) fn positive(&self, path: &str, x: f64) -> Result<()> {
        self.finite(path, x)?;
        if x > 0.0 {
            Ok(())
        } else {
            Err(self.err(path, format!("must be > 0, found {x}")))
        }
    }

    fn root_range(&self, path: &str, f: f64) -> Result<()> {
        if f > MAX_ROOT_HZ {
            return Err(self.err(
                path,
                format!("{f:e} Hz: expected a root frequency of at most {MAX_ROOT_HZ:e} Hz"),
            ));
        }
        Ok(())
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
                self.root_range(path, f)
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
                self.root_range(&pf, f_hz)?;
                let pq = format!("{path}.q");
                self.finite(&pq, q)?;
                if q <= 0.0 {
                    return Err(self.err(
                        &pq,
                        format!("q must be > 0 (q <= 0 puts the pair on the imaginary axis or in the right half plane, which is not supported), found {q}"),
                    ));
                }
                if !(MIN_Q..=MAX_Q).contains(&q) {
                    return Err(self.err(
                        &pq,
                        format!("{q:e}: expected a quality factor within {MIN_Q:e} .. {MAX_Q:e}"),
                    ));
                }
                Ok(())
            }
        }
    }

    fn stage(&self, path: &str, rs: RawStage) -> Result<Stage> {
        let kind = rs.kind;
        let present = [
            ("convention", rs.convention.is_some()),
            ("k", rs.k.is_some()),
            ("zeros_hz", rs.zeros_hz.is_some()),
            ("poles_hz", rs.poles_hz.is_some()),
            ("branches", rs.branches.is_some()),
        ];
        for (key, here) in present {
            if here && !kind.keys().contains(&key) {
                let takes = if kind.keys().is_empty() {
                    "no other keys".to_string()
                } else {
                    format!("only {}", kind.keys().join(", "))
                };
                return Err(self.err(
                    &format!("{path}.{key}"),
                    format!("a `{}` stage takes {takes} (besides `type`)", kind.name()),
                ));
            }
        }
        Ok(match kind {
            StageKind::Gain => {
                let k =
                    rs.k.ok_or_else(|| self.err(path, "a `gain` stage needs `k`"))?;
                self.finite(&format!("{path}.k"), k)?;
                Stage::Gain { k }
            }
            StageKind::Zpk => Stage::Zpk(self.zpk(
                path,
                ZpkStage {
                    k: rs.k.unwrap_or(1.0),
                    convention: rs.convention.unwrap_or_default(),
                    zeros_hz: rs.zeros_hz.unwrap_or_default(),
                    poles_hz: rs.poles_hz.unwrap_or_default(),
                },
            )?),
            StageKind::Parallel => {
                let branches = rs.branches.ok_or_else(|| {
                    self.err(
                        path,
                        "a `parallel` stage needs `branches = [{ k = .., poles_hz = [..] }, ...]`",
                    )
                })?;
                if branches.is_empty() {
                    return Err(self.err(
                        &format!("{path}.branches"),
                        "a parallel stage needs at least one branch",
                    ));
                }
                let mut out = Vec::with_capacity(branches.len());
                for (i, b) in branches.into_iter().enumerate() {
                    out.push(self.zpk(
                        &format!("{path}.branches[{i}]"),
                        ZpkStage {
                            k: b.k,
                            convention: b.convention.or(rs.convention).unwrap_or_default(),
                            zeros_hz: b.zeros_hz,
                            poles_hz: b.poles_hz,
                        },
                    )?);
                }
                Stage::Parallel { branches: out }
            }
            StageKind::Differentiator => Stage::Differentiator,
        })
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

    fn noise(&self, path: &str, n: &NoiseLevel) -> Result<()> {
        let n = &n.law;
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

    /// An error in the expression at `path`, pointing at `column` (0-based, in characters)
    /// of the expression; the origin's line:column is the character's place in the file when
    /// the expression is a plain one-line string.
    fn expr_err(&self, path: &str, e: &super::ParseError) -> Error {
        let span = locate(self.text, path);
        let origin = match span {
            Some(s) => {
                let raw = &self.text[s.clone()];
                let plain = raw.len() == e.text.len() + 2 && raw[1..raw.len() - 1] == e.text;
                let (line, col) = line_col(self.text, s.start);
                let col = if plain { col + 1 + e.column } else { col };
                format!("{}:{line}:{col}: {path}", self.origin)
            }
            None => format!("{}: {path}", self.origin),
        };
        Error::input(origin, e.to_string())
    }

    pub(super) fn expr(
        &self,
        path: &str,
        text: &str,
        stages: &BTreeMap<String, Stage>,
    ) -> Result<Expr> {
        let e = Expr::parse(text).map_err(|e| self.expr_err(path, &e))?;
        let order = |n: &str| stages.get(n).map_or(0, stage_order);
        if let Err(message) = e.check_expanded_order(&order) {
            return Err(self.err(path, message));
        }
        for n in e.stage_names() {
            if !stages.contains_key(n) {
                let known: Vec<&str> = stages.keys().map(String::as_str).collect();
                let message = format!(
                    "unknown stage `{n}`; known stages: {}",
                    if known.is_empty() {
                        "none (define them under [stages.NAME])".to_string()
                    } else {
                        known.join(", ")
                    }
                );
                let column = super::expr::name_column(text, n).unwrap_or(0);
                return Err(self.expr_err(
                    path,
                    &super::ParseError {
                        message,
                        column,
                        text: text.to_string(),
                    },
                ));
            }
        }
        Ok(e)
    }
}

/// A stage's poles plus zeros (a pair counts two).
fn stage_order(s: &Stage) -> u64 {
    let zpk = |z: &ZpkStage| -> u64 {
        z.zeros_hz
            .iter()
            .chain(&z.poles_hz)
            .map(|r| r.roots().len() as u64)
            .sum()
    };
    match s {
        Stage::Gain { .. } => 0,
        Stage::Zpk(z) => zpk(z),
        Stage::Parallel { branches } => branches.iter().map(zpk).sum(),
        Stage::Differentiator => 1,
    }
}
