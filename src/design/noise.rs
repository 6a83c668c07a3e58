//! The `[noise]` section of a design: one table per registered noise source
//! ([`crate::noise::SOURCES`]), read against the registry so that a new source needs no edit
//! here.

use crate::noise::{NoiseSource, PowerLaw, KEYS, SOURCES};
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::Deserialize;
use std::fmt;

/// The level of one noise source of a design: a power law ([`PowerLaw`]) and whether the
/// models include it. In a design file it is one flat table
/// `[noise.KEY] { asd_at_1hz, exponent, enabled = true }`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(from = "RawNoiseLevel")]
pub struct NoiseLevel {
    /// The ASD (`asd_at_1hz > 0`, in Hz/sqrt(Hz) for frequency noise; exponent in -2..=2).
    pub law: PowerLaw,
    /// Whether the models include it.
    pub enabled: bool,
}

impl NoiseLevel {
    /// The power law if the source is enabled.
    pub fn active(&self) -> Option<PowerLaw> {
        self.enabled.then_some(self.law)
    }

    /// The ASD at `f` Hz (whether or not the source is enabled).
    pub fn asd(&self, f: f64) -> f64 {
        self.law.asd(f)
    }
}

/// The `[noise]` section: one level per registered source ([`SOURCES`]), in
/// registry order, each at its [`NoiseSource::DEFAULT`] (enabled) unless the
/// file states it. A key the registry lacks is an error listing the registered keys.
///
/// ```
/// use armlock::design::Noise;
/// use armlock::noise::{laser::Laser, NoiseSource};
/// let n = Noise::default();
/// assert_eq!(n.of::<Laser>().law, Laser::DEFAULT);
/// assert_eq!(n.get("shot").unwrap().law.exponent, 1);
/// assert!(n.get("clock").is_none());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Noise {
    levels: Vec<(&'static str, NoiseLevel)>,
}

impl Noise {
    /// The level of source `key` (`None` for a key the registry lacks).
    pub fn get(&self, key: &str) -> Option<&NoiseLevel> {
        self.levels.iter().find(|(k, _)| *k == key).map(|(_, l)| l)
    }

    /// The level of source `key`, to change it.
    pub fn get_mut(&mut self, key: &str) -> Option<&mut NoiseLevel> {
        self.levels
            .iter_mut()
            .find(|(k, _)| *k == key)
            .map(|(_, l)| l)
    }

    /// The level of source `S`; for a source the registry lacks, its default (enabled).
    pub fn of<S: NoiseSource>(&self) -> NoiseLevel {
        self.get(S::KEY).copied().unwrap_or(NoiseLevel {
            law: S::DEFAULT,
            enabled: true,
        })
    }

    /// Every source's key and level, in registry order.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, &NoiseLevel)> + '_ {
        self.levels.iter().map(|(k, l)| (*k, l))
    }
}

impl Default for Noise {
    /// Every registered source at its default level, enabled.
    fn default() -> Self {
        Noise {
            levels: SOURCES
                .iter()
                .map(|e| {
                    let level = NoiseLevel {
                        law: e.default,
                        enabled: true,
                    };
                    (e.key, level)
                })
                .collect(),
        }
    }
}

/// A noise level as written (one flat table); validated by the schema's `Validator::noise`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNoiseLevel {
    asd_at_1hz: f64,
    exponent: i32,
    #[serde(default = "yes")]
    enabled: bool,
}

fn yes() -> bool {
    true
}

impl From<RawNoiseLevel> for NoiseLevel {
    fn from(r: RawNoiseLevel) -> Self {
        NoiseLevel {
            law: PowerLaw {
                asd_at_1hz: r.asd_at_1hz,
                exponent: r.exponent,
            },
            enabled: r.enabled,
        }
    }
}

/// A key under `[noise]`, read against the registry: an unknown one fails while the key is
/// read, so toml's error points at it.
struct Key(&'static str);

impl<'de> Deserialize<'de> for Key {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let key = String::deserialize(d)?;
        match KEYS.iter().find(|k| **k == key) {
            Some(k) => Ok(Key(k)),
            None => Err(de::Error::custom(format!(
                "unknown noise source `{key}`: expected one of the registered sources {} \
                 (src/noise/)",
                KEYS.iter()
                    .map(|k| format!("`{k}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ))),
        }
    }
}

/// `[noise]`: a table of registered keys; the ones not stated keep their defaults.
impl<'de> Deserialize<'de> for Noise {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Noise;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(f, "a table of noise sources ({})", KEYS.join(", "))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut m: A) -> Result<Noise, A::Error> {
                let mut noise = Noise::default();
                while let Some(Key(key)) = m.next_key()? {
                    if let Some(slot) = noise.get_mut(key) {
                        *slot = m.next_value()?;
                    }
                }
                Ok(noise)
            }
        }
        d.deserialize_map(V)
    }
}
