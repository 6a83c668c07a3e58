//! Design files: named controller stages, the controller as an expression over them, the
//! link, the repeater, the actuator, the noise sources and the simulation settings.
//!
//! A design is a TOML file (see `designs/grace-fo.toml` for a complete, commented example).
//! The built-in presets ([`PRESETS`]) are the same files compiled in, read by the same code as
//! a user's file:
//!
//! ```
//! use armlock::design::Design;
//! let d = Design::load("grace-fo").unwrap();
//! assert_eq!(d.controller.to_string(), "G0 * G1^2 * (G2 + G3) * G4 * G5^2");
//! let g = d.controller_lti().eval_hz(1.0); // the master controller at 1 Hz
//! assert!(g.norm() > 1e2);
//! ```
//!
//! # Stage conventions (frequencies in Hz, `w = 2 pi f`)
//! - `type = "gain"`: `H(s) = k`.
//! - `type = "zpk"`, `convention = "zpk"` (the default, docs/model.md's reading of Table II):
//!   `H(s) = k * prod(s + w_z) / prod(s + w_p)`: roots at `-w_z`, `-w_p`, leaf gain `k`.
//! - `type = "zpk"`, `convention = "dc-normalized"`:
//!   `H(s) = k * prod(1 + s/w_z) / prod(1 + s/w_p)`, so `H(0) = k`: the same roots with leaf
//!   gain `k * prod(w_p) / prod(w_z)` over the nonzero roots. A root at exactly 0 Hz has no
//!   normalised form; it means a pure factor: a zero at 0 Hz is `s`, a pole at 0 Hz is `1/s`
//!   (the same factor as in the `zpk` convention).
//! - Complex pairs `{ f_hz = f0, q = Q }` (in `zeros_hz` / `poles_hz`) stand for the quadratic
//!   `s^2 + (w0/Q) s + w0^2` (`zpk`) or `1 + s/(w0 Q) + s^2/w0^2` (`dc-normalized`), `Q > 0`.
//! - `type = "parallel"`: the sum of `branches`, each a zpk stage (same keys; a branch without
//!   `convention` inherits the stage's, which defaults to `zpk`).
//! - `type = "differentiator"`: `H(s) = s`.
//!
//! Right-half-plane roots (negative frequencies) are not supported.

mod expr;
pub mod lisa;
mod noise;
pub mod overrides;
mod schema;

pub use expr::{
    is_valid_name, Expr, ParseError, MAX_DEPTH, MAX_EXPANDED_ORDER, MAX_EXPANDED_STAGES, MAX_POWER,
};
pub use lisa::{ArmDopplerSpec, ArmSpec, Delays, SensorSpec};
pub use noise::{Noise, NoiseLevel};
pub use overrides::{parse_assignment, Override};
pub use schema::{MAX_Q, MAX_ROOT_HZ, MIN_Q};

use crate::lti::Lti;
pub use crate::noise::PowerLaw;
use crate::{Error, Result};
use num_complex::Complex64;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::f64::consts::PI;

/// The built-in designs, `(name, TOML text)`, compiled in from `designs/NAME.toml`.
/// The first is the default.
pub const PRESETS: &[(&str, &str)] = &[
    ("grace-fo", include_str!("../../designs/grace-fo.toml")),
    ("table2", include_str!("../../designs/table2.toml")),
    (
        "grace-fo-tuned",
        include_str!("../../designs/grace-fo-tuned.toml"),
    ),
    ("lisa-mdal", include_str!("../../designs/lisa-mdal.toml")),
    (
        "lisa-mdal-2.5gm",
        include_str!("../../designs/lisa-mdal-2.5gm.toml"),
    ),
    (
        "lisa-mdal-e",
        include_str!("../../designs/lisa-mdal-e.toml"),
    ),
    (
        "lisa-mdal-e-2.5gm",
        include_str!("../../designs/lisa-mdal-e-2.5gm.toml"),
    ),
];

/// The default design's name (`grace-fo`).
pub const DEFAULT_DESIGN: &str = "grace-fo";

/// The names of the built-in designs, default first.
pub fn preset_names() -> Vec<&'static str> {
    PRESETS.iter().map(|(n, _)| *n).collect()
}

/// How a zpk stage's gain and roots are read (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Convention {
    /// `k * prod(s + w_z) / prod(s + w_p)` (Simulink/MATLAB `zpk` with roots given in Hz).
    #[default]
    Zpk,
    /// `k * prod(1 + s/w_z) / prod(1 + s/w_p)` (unity DC gain per root).
    DcNormalized,
}

impl Convention {
    /// The name used in design files.
    pub fn as_str(self) -> &'static str {
        match self {
            Convention::Zpk => "zpk",
            Convention::DcNormalized => "dc-normalized",
        }
    }
}

/// A zero or pole given in Hz: a real root at `-2 pi f`, or a complex pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Root {
    /// A real root at `s = -2 pi f` (`f >= 0`, `f = 0` is the origin).
    Real(f64),
    /// The pair of roots of `s^2 + (w0/q) s + w0^2`, `w0 = 2 pi f_hz` (`f_hz > 0`, `q > 0`).
    Pair {
        /// Natural frequency in Hz.
        f_hz: f64,
        /// Quality factor (`q > 0.5`: a complex pair; `q <= 0.5`: two real roots).
        q: f64,
    },
}

impl Root {
    /// The root(s) in rad/s, in the `Lti` root convention.
    pub fn roots(&self) -> Vec<Complex64> {
        match *self {
            Root::Real(f) => vec![Complex64::new(-2.0 * PI * f, 0.0)],
            Root::Pair { f_hz, q } => {
                let w0 = 2.0 * PI * f_hz;
                let disc = 1.0 / (4.0 * q * q) - 1.0;
                if disc < 0.0 {
                    let re = -w0 / (2.0 * q);
                    let im = w0 * (-disc).sqrt();
                    vec![Complex64::new(re, im), Complex64::new(re, -im)]
                } else {
                    // Real pair: take the larger root directly and the other from the product
                    // w0^2, which avoids cancellation for small q.
                    let r1 = -w0 / (2.0 * q) - w0 * disc.sqrt();
                    vec![Complex64::new(r1, 0.0), Complex64::new(w0 * w0 / r1, 0.0)]
                }
            }
        }
    }

    /// The factor by which this root's normalised form `(1 + s/w)` (or the quadratic's)
    /// differs from the root form `(s + w)`: `w` for a real root (`1` at the origin, where the
    /// factor is a pure `s`), `w0^2` for a pair.
    fn dc_scale(&self) -> f64 {
        match *self {
            Root::Real(0.0) => 1.0,
            Root::Real(f) => 2.0 * PI * f,
            Root::Pair { f_hz, .. } => (2.0 * PI * f_hz).powi(2),
        }
    }
}

/// A zero-pole-gain stage (or a branch of a parallel stage).
#[derive(Debug, Clone, PartialEq)]
pub struct ZpkStage {
    /// Gain, read according to `convention`.
    pub k: f64,
    /// How `k` and the roots are read.
    pub convention: Convention,
    /// Zeros in Hz.
    pub zeros_hz: Vec<Root>,
    /// Poles in Hz.
    pub poles_hz: Vec<Root>,
}

impl ZpkStage {
    /// The stage as an [`Lti::Zpk`] leaf (roots in rad/s).
    pub fn lti(&self) -> Lti {
        let zeros: Vec<Complex64> = self.zeros_hz.iter().flat_map(Root::roots).collect();
        let poles: Vec<Complex64> = self.poles_hz.iter().flat_map(Root::roots).collect();
        let k = match self.convention {
            Convention::Zpk => self.k,
            Convention::DcNormalized => {
                let num: f64 = self.poles_hz.iter().map(Root::dc_scale).product();
                let den: f64 = self.zeros_hz.iter().map(Root::dc_scale).product();
                self.k * num / den
            }
        };
        Lti::Zpk { k, zeros, poles }
    }
}

fn roots_summary(r: &[Root]) -> String {
    let v: Vec<String> = r
        .iter()
        .map(|r| match r {
            Root::Real(f) => format!("{f}"),
            Root::Pair { f_hz, q } => format!("{f_hz} (pair, q {q})"),
        })
        .collect();
    v.join(", ")
}

fn zpk_summary(z: &ZpkStage) -> String {
    let mut s = format!("[{}] k = {}", z.convention.as_str(), z.k);
    if !z.zeros_hz.is_empty() {
        s += &format!("; zeros {} Hz", roots_summary(&z.zeros_hz));
    }
    if !z.poles_hz.is_empty() {
        s += &format!("; poles {} Hz", roots_summary(&z.poles_hz));
    }
    s
}

/// One named stage of a design.
#[derive(Debug, Clone, PartialEq)]
pub enum Stage {
    /// `H(s) = k`.
    Gain {
        /// The gain.
        k: f64,
    },
    /// A zero-pole-gain stage.
    Zpk(ZpkStage),
    /// The sum of its branches.
    Parallel {
        /// The branches (at least one).
        branches: Vec<ZpkStage>,
    },
    /// `H(s) = s`.
    Differentiator,
}

impl Stage {
    /// The stage as an [`Lti`]: a leaf, or a [`Lti::Sum`] of leaves for a parallel stage.
    pub fn lti(&self) -> Lti {
        match self {
            Stage::Gain { k } => Lti::gain(*k),
            Stage::Zpk(z) => z.lti(),
            Stage::Parallel { branches } => Lti::Sum(branches.iter().map(ZpkStage::lti).collect()),
            Stage::Differentiator => Lti::Zpk {
                k: 1.0,
                zeros: vec![Complex64::new(0.0, 0.0)],
                poles: vec![],
            },
        }
    }

    /// The design-file name of the stage's type.
    pub fn type_name(&self) -> &'static str {
        match self {
            Stage::Gain { .. } => "gain",
            Stage::Zpk(_) => "zpk",
            Stage::Parallel { .. } => "parallel",
            Stage::Differentiator => "differentiator",
        }
    }
}

/// The economized model's round-trip arm (docs/model.md section 4):
/// `T_econ(s) = s tau (1 + s/w_z) / prod(1 + s/w_p)`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EconArm {
    /// The zero in Hz (> 0).
    pub zero_hz: f64,
    /// The poles in Hz (each > 0).
    pub poles_hz: Vec<f64>,
}

impl Default for EconArm {
    fn default() -> Self {
        EconArm {
            zero_hz: 1000.0,
            poles_hz: vec![300.0, 300.0],
        }
    }
}

/// The inter-spacecraft link.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Link {
    /// Round-trip light time in s (> 0); one way is half of it.
    pub tau_s: f64,
    /// The economized model's arm.
    pub economized: EconArm,
}

impl Default for Link {
    fn default() -> Self {
        Link {
            tau_s: 1.8e-3,
            economized: EconArm::default(),
        }
    }
}

/// The repeater spacecraft's controller `2 pi ugf / s`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Repeater {
    /// Unity-gain frequency in Hz (> 0).
    pub ugf_hz: f64,
}

impl Default for Repeater {
    fn default() -> Self {
        Repeater { ugf_hz: 35e3 }
    }
}

/// The laser's frequency actuator (piezo) `1/(1 + s/w_p)`, unity DC gain.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Actuator {
    /// The pole in Hz (> 0).
    pub pole_hz: f64,
}

impl Default for Actuator {
    fn default() -> Self {
        Actuator { pole_hz: 100e3 }
    }
}

/// Time-domain simulation settings.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimSettings {
    /// High-fidelity model's sample rate in Hz (> 0).
    pub hifi_rate_hz: f64,
    /// Economized model's sample rate in Hz (> 0).
    pub econ_rate_hz: f64,
    /// When the master controller closes (s, >= 0), subtracting the then-current Doppler.
    pub lock_time_s: f64,
    /// A run whose laser frequency leaves `+-guard_hz` stops as diverged (> 0).
    pub guard_hz: f64,
}

impl Default for SimSettings {
    fn default() -> Self {
        SimSettings {
            hifi_rate_hz: 100e3,
            econ_rate_hz: 4e3,
            lock_time_s: 5e-3,
            guard_hz: 5e9,
        }
    }
}

/// A complete arm-locking design (one design file).
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    /// Short name (the preset name, or the file's `name`, else its file stem).
    pub name: String,
    /// One-line description.
    pub description: String,
    /// The stages by name.
    pub stages: BTreeMap<String, Stage>,
    /// The master controller (high-fidelity model).
    pub controller: Expr,
    /// The economized model's controller, if the design states one.
    pub economized_controller: Option<Expr>,
    /// The link (with `[[arms]]`, `tau_s` is the first arm's round trip).
    pub link: Link,
    /// The arms from `[[arms]]` (one-way times); empty: one arm of round trip `link.tau_s`.
    pub arms: Vec<ArmSpec>,
    /// The `[sensor]` section (`None`: the single arm).
    pub sensor: Option<SensorSpec>,
    /// Pure loop delays (`[delays]`, default 0).
    pub delays: Delays,
    /// The `[doppler]` per arm (two-arm time-domain model; `None`: zero).
    pub arm_doppler: Option<ArmDopplerSpec>,
    /// The `[requirements]` the analysis judges (default none).
    pub requirements: crate::requirements::Requirements,
    /// The repeater's controller.
    pub repeater: Repeater,
    /// The actuator.
    pub actuator: Actuator,
    /// Noise sources.
    pub noise: Noise,
    /// Simulation settings.
    pub sim: SimSettings,
    /// Where the design came from (file path, or `designs/NAME.toml` for a preset).
    pub origin: String,
    /// The TOML text it was read from (after [`Design::with_overrides`]: the edited text).
    pub source_text: String,
    /// The `--set KEY=VALUE` overrides applied to the file, in order (empty for a file as
    /// written).
    pub overrides: Vec<Override>,
}

impl Default for Design {
    /// The default preset (`grace-fo`).
    fn default() -> Self {
        Design::preset(DEFAULT_DESIGN).expect("the default preset exists")
    }
}

impl Design {
    /// Parses and validates a design from TOML text. `origin` names it in errors
    /// (e.g. the file path). Every problem is an [`Error::Input`] whose origin is
    /// `origin: key.path` (or `origin:line:column` for TOML syntax errors).
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Design> {
        schema::parse(text, origin)
    }

    /// A built-in design by name, or `None`.
    pub fn preset(name: &str) -> Option<Design> {
        let (n, text) = PRESETS.iter().find(|(n, _)| *n == name)?;
        let origin = format!("designs/{n}.toml");
        // The presets are tested to parse; a failure here is a bug in the shipped file.
        Some(Design::from_toml_str(text, &origin).unwrap_or_else(|e| panic!("preset {n}: {e}")))
    }

    /// A preset by name, else a design file by path. A name that is neither gives an
    /// [`Error::Input`] naming the path and listing the presets.
    pub fn load(spec: &str) -> Result<Design> {
        if let Some(d) = Design::preset(spec) {
            return Ok(d);
        }
        match std::fs::read_to_string(spec) {
            Ok(text) => {
                let d = Design::from_toml_str(&text, spec)?;
                overrides::warn_if_shadowing_preset(&d);
                Ok(d)
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(Error::input(
                spec,
                format!(
                    "no such design file, and not a preset name (presets: {})",
                    preset_names().join(", ")
                ),
            )),
            Err(e) => Err(Error::io(spec, e)),
        }
    }

    /// A readable account of the parsed design: stages (type, convention, gain, roots in Hz),
    /// the controller expressions and the other settings. Printed by `armlock design show FILE`.
    pub fn summary(&self) -> String {
        use std::fmt::Write;
        let mut o = String::new();
        let _ = writeln!(o, "design {} ({})", self.name, self.origin);
        if !self.description.is_empty() {
            let _ = writeln!(o, "  {}", self.description);
        }
        let _ = writeln!(o, "controller            = {}", self.controller);
        match &self.economized_controller {
            Some(e) => {
                let _ = writeln!(o, "economized_controller = {e}");
            }
            None => {
                let _ = writeln!(o, "economized_controller: none stated");
            }
        }
        let _ = writeln!(o, "stages:");
        for (name, st) in &self.stages {
            match st {
                Stage::Gain { k } => {
                    let _ = writeln!(o, "  {name}: gain k = {k}");
                }
                Stage::Differentiator => {
                    let _ = writeln!(o, "  {name}: differentiator H(s) = s");
                }
                Stage::Zpk(z) => {
                    let _ = writeln!(o, "  {name}: zpk {}", zpk_summary(z));
                }
                Stage::Parallel { branches } => {
                    let _ = writeln!(o, "  {name}: parallel, {} branches", branches.len());
                    for (i, b) in branches.iter().enumerate() {
                        let _ = writeln!(o, "    [{i}] {}", zpk_summary(b));
                    }
                }
            }
        }
        let l = &self.link;
        let _ = writeln!(o, "link: tau = {} s (one way {} s)", l.tau_s, l.tau_s / 2.0);
        let _ = writeln!(
            o,
            "link.economized: zero {} Hz, poles {:?} Hz",
            l.economized.zero_hz, l.economized.poles_hz
        );
        for (i, a) in self.arms.iter().enumerate() {
            let _ = writeln!(o, "arms[{i}] ({}): one way {} s", a.name, a.tau_s);
        }
        if let Some(sn) = &self.sensor {
            let f = |e: &Option<Expr>| e.as_ref().map_or("default".to_string(), Expr::to_string);
            let _ = writeln!(
                o,
                "sensor: {} (e: {}, crossover_c: {}, crossover_d: {})",
                sn.kind,
                f(&sn.e),
                f(&sn.crossover_c),
                f(&sn.crossover_d)
            );
        }
        if self.delays != Delays::default() {
            let d = &self.delays;
            let _ = writeln!(
                o,
                "delays: actuator {} s, phasemeter {} s, transponder {} s",
                d.actuator_s, d.phasemeter_s, d.transponder_s
            );
        }
        let _ = writeln!(o, "repeater: ugf {} Hz", self.repeater.ugf_hz);
        let _ = writeln!(o, "actuator: pole {} Hz", self.actuator.pole_hz);
        for (n, src) in self.noise.iter() {
            let _ = writeln!(
                o,
                "noise.{n}: {} /sqrt(Hz) at 1 Hz, ~ f^{}{}",
                src.law.asd_at_1hz,
                src.law.exponent,
                if src.enabled { "" } else { " (disabled)" }
            );
        }
        let s = &self.sim;
        let _ = writeln!(
            o,
            "sim: hifi {} Hz, econ {} Hz, lock at {} s, guard +-{} Hz",
            s.hifi_rate_hz, s.econ_rate_hz, s.lock_time_s, s.guard_hz
        );
        o
    }

    /// The stage names, sorted.
    pub fn stage_names(&self) -> Vec<&str> {
        self.stages.keys().map(String::as_str).collect()
    }

    /// One stage as an [`Lti`], or `None` if there is no such stage.
    pub fn stage_lti(&self, name: &str) -> Option<Lti> {
        self.stages.get(name).map(Stage::lti)
    }

    /// The master controller `G_m` as an [`Lti`] tree: a flattened [`Lti::Product`] of the
    /// stages (`G1^2` is two copies of `G1`), sums for `+` and parallel stages.
    ///
    /// # Panics
    /// If `controller` names a stage not in `stages`, which [`Design::from_toml_str`] rules
    /// out (only possible after editing the public fields by hand).
    pub fn controller_lti(&self) -> Lti {
        self.controller
            .to_lti(self)
            .unwrap_or_else(|e| panic!("{e}"))
    }

    /// The economized model's controller as an [`Lti`], if the design states one.
    ///
    /// # Panics
    /// As [`Design::controller_lti`].
    pub fn economized_controller_lti(&self) -> Option<Lti> {
        self.economized_controller
            .as_ref()
            .map(|e| e.to_lti(self).unwrap_or_else(|e| panic!("{e}")))
    }

    /// The economized arm `T_econ(s)` ([`crate::system::economized_arm`]).
    pub fn econ_arm_lti(&self) -> Lti {
        crate::system::economized_arm(&self.link.economized, self.link.tau_s)
    }

    /// The repeater's controller `2 pi ugf / s` ([`crate::system::repeater_controller`]).
    pub fn repeater_controller_lti(&self) -> Lti {
        crate::system::repeater_controller(self.repeater.ugf_hz)
    }

    /// The actuator `1/(1 + s/w_p)` ([`crate::system::actuator`]).
    pub fn actuator_lti(&self) -> Lti {
        crate::system::actuator(self.actuator.pole_hz)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_parse() {
        for n in preset_names() {
            let d = Design::preset(n).unwrap();
            assert_eq!(d.name, n);
            // The GRACE-FO presets have an economized model; the LISA ones two arms.
            assert!(d.economized_controller.is_some() || d.arms.len() == 2);
        }
    }

    #[test]
    fn complex_pair_roots_multiply_back() {
        for q in [0.3, 0.5, 0.7, 5.0] {
            let r = Root::Pair { f_hz: 10.0, q }.roots();
            let w0 = 2.0 * PI * 10.0;
            let s = Complex64::new(0.3, 40.0);
            let got = (s - r[0]) * (s - r[1]);
            let want = s * s + s * (w0 / q) + w0 * w0;
            assert!((got - want).norm() < 1e-12 * want.norm(), "q={q}");
        }
    }
}
