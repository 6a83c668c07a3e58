//! Noise: seeded random streams, the power-law generator, and the registered noise sources of
//! the frequency-domain budget.
//!
//! - [`stream`]: independent random streams of one seed ([`stream_rng`], [`gaussian`]);
//! - [`gauss4`]: standard normals four lanes at a time, AVX2 when present ([`Gauss4`]);
//! - [`power_law`]: the power-law spec ([`PowerLaw`]) and its generator ([`PowerLawNoise`]);
//! - one file per physical source ([`laser`], [`shot`]), each a type implementing
//!   [`NoiseSource`]: its design key under `[noise]`, its default level, its ASD and the
//!   budget terms through which it reaches the locked master laser;
//! - the `registry!` call below: the one list of sources ([`SOURCES`]) that the design
//!   schema reads (`[noise.KEY]`; an unknown key is an error listing [`KEYS`]),
//!   [`crate::system::System`] holds ([`crate::design::Noise`]) and the budget sums
//!   ([`crate::response::budget`]), each term named in budget.csv, the figure and the
//!   bindings by its registered name.
//!
//! LISA's clock and spacecraft-motion noises ([`clock`], [`motion`]) are sensing noises of the
//! two-arm budget ([`crate::response::lisa::mdal_budget`]), whose levels are the white paper's
//! (not a design's `[noise]`): their files hold their physics, but they are not registered.
//!
//! Adding a source: a new file with a unit type implementing [`NoiseSource`], a `pub mod`
//! line and its type in the `registry!` call below. The time-domain models choose where a
//! source is injected (docs/architecture.md, "Noise sources").
//!
//! ```
//! use armlock::noise::{NoiseSource, laser::Laser, KEYS};
//! assert_eq!(KEYS, ["laser", "shot"]);
//! assert_eq!(Laser::DEFAULT.asd(10.0), 4e3);
//! ```

pub mod clock;
pub mod gauss4;
pub mod laser;
pub mod motion;
pub mod power_law;
pub mod shot;
pub mod stream;

pub use gauss4::Gauss4;
pub use power_law::{PowerLaw, PowerLawBlockState, PowerLawNoise, PowerLawNoiseState};
pub use stream::{gaussian, stream_rng, Xoshiro256PlusPlus};

/// The loop's magnitudes at one frequency, out of which a term's path to the locked master
/// laser is made (docs/model.md section 3; the derivation is in [`crate::response::budget`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Paths {
    /// Frequency (Hz).
    pub f: f64,
    /// `|1/(1+L)|`: what the loop leaves of the master laser's own noise.
    pub closed: f64,
    /// `|G/(1+L)|`: how a sensing error (beat note, Doppler) reaches the master laser.
    pub controller_closed: f64,
    /// `|1/(1+G_r A)|`: what the repeater's loop leaves of its laser's noise.
    pub repeater_closed: f64,
    /// `|G_r A/(1+G_r A)|`: how a sensing error of the repeater reaches its laser.
    pub repeater_complementary: f64,
}

/// One curve of the budget a source contributes: the source's ASD times `transfer`.
#[derive(Debug, Clone, Copy)]
pub struct Term {
    /// Its name in budget.csv, the bindings and the dominant-source list (`master_laser`).
    pub name: &'static str,
    /// Its legend in the budget figure.
    pub label: &'static str,
    /// A reference curve (drawn and written, not part of the total), e.g. the free-running
    /// laser.
    pub reference: bool,
    /// Drawn dashed (to tell apart curves that overlap).
    pub dashed: bool,
    /// The magnitude with which the source reaches the locked master laser.
    pub transfer: fn(&Paths) -> f64,
}

/// A physical noise source of the frequency-domain budget (one file in `src/noise/`).
pub trait NoiseSource {
    /// Its design key: the table `[noise.KEY]` of a design file.
    const KEY: &'static str;
    /// One line on what it is (its unit and default).
    const SUMMARY: &'static str;
    /// Its level when the design does not state one (the only place it is written).
    const DEFAULT: PowerLaw;
    /// The budget curves it contributes, in budget order.
    const TERMS: &'static [Term];

    /// Its ASD at `f` Hz at the design's `level` (unit/sqrt(Hz)); the power law by default.
    fn asd(level: &PowerLaw, f: f64) -> f64 {
        level.asd(f)
    }
}

/// A registered source as data (what the budget and the schema iterate over).
#[derive(Debug, Clone, Copy)]
pub struct SourceEntry {
    /// [`NoiseSource::KEY`].
    pub key: &'static str,
    /// [`NoiseSource::SUMMARY`].
    pub summary: &'static str,
    /// [`NoiseSource::DEFAULT`].
    pub default: PowerLaw,
    /// [`NoiseSource::TERMS`].
    pub terms: &'static [Term],
    /// [`NoiseSource::asd`].
    pub asd: fn(&PowerLaw, f64) -> f64,
}

impl SourceEntry {
    /// The entry of source `S` (registered or not: a test can make one of a toy source).
    pub const fn of<S: NoiseSource>() -> SourceEntry {
        SourceEntry {
            key: S::KEY,
            summary: S::SUMMARY,
            default: S::DEFAULT,
            terms: S::TERMS,
            asd: S::asd,
        }
    }
}

/// Entries are equal when they describe the same source: key, default and term names (the
/// functions are not compared: function pointers have no reliable identity).
impl PartialEq for SourceEntry {
    fn eq(&self, o: &Self) -> bool {
        self.key == o.key
            && self.summary == o.summary
            && self.default == o.default
            && self.terms.len() == o.terms.len()
            && self
                .terms
                .iter()
                .zip(o.terms)
                .all(|(a, b)| a.name == b.name)
    }
}

/// Declares the registered sources (one type each, in budget order): makes [`SOURCES`] and
/// [`KEYS`], so that nothing else lists them.
macro_rules! registry {
    ($($ty:ty),* $(,)?) => {
        /// The registered noise sources, in budget order.
        pub const SOURCES: &[SourceEntry] = &[$(SourceEntry::of::<$ty>()),*];
        /// Their design keys, in the same order.
        pub const KEYS: &[&str] = &[$(<$ty as NoiseSource>::KEY),*];
    };
}

registry!(laser::Laser, shot::Shot);

/// The registered source with design key `key`.
pub fn entry(key: &str) -> Option<&'static SourceEntry> {
    SOURCES.iter().find(|e| e.key == key)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn registry_keys_are_unique_and_match_the_entries() {
        assert_eq!(KEYS.len(), SOURCES.len());
        for (i, (k, e)) in KEYS.iter().zip(SOURCES).enumerate() {
            assert_eq!(*k, e.key);
            assert!(!KEYS[..i].contains(k), "duplicate key {k}");
            assert_eq!(entry(k).map(|e| e.key), Some(*k));
        }
        assert!(entry("no-such-source").is_none());
        // Term names are unique across sources (they are column names).
        let names: Vec<_> = SOURCES
            .iter()
            .flat_map(|e| e.terms)
            .map(|t| t.name)
            .collect();
        for (i, n) in names.iter().enumerate() {
            assert!(!names[..i].contains(n), "duplicate term {n}");
        }
    }
}
