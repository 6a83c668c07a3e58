//! # armlock
//!
//! Design and simulate arm-locking: stabilising a laser's frequency against the light-travel
//! time of an inter-spacecraft link (Thorpe & McKenzie 2015, GRACE Follow-On LRI).
//!
//! Modules by domain:
//! - [`design`]: design files (stages, controller expressions, presets);
//! - [`lti`]: continuous systems as zpk trees, the common currency;
//! - [`response`]: exact-delay frequency response, margins, Nyquist stability, noise budget;
//! - [`filter`]: discretisation, sections, decimators;
//! - [`noise`]: seeded noise sources;
//! - [`link`]: delay lines and the Doppler input from ranging data;
//! - [`sim`]: the high-fidelity and economized time-domain models;
//! - [`spectral`]: Welch and LPSD spectral densities;
//! - [`plot`]: SVG/PNG figures with an embedded font;
//! - [`system`]: one description of the physical system, built once from a design;
//! - [`requirements`]: requirement tables and verdicts (types and validation);
//! - [`verdict`]: the one judge of a design's requirements, above the analysis;
//! - [`run`]: the library-level run API (what `armlock simulate` / `analyze` do);
//! - [`study`]: design studies: figures of merit, sweeps, shards and their merge;
//! - [`report`]: the paper's reproduction.

pub mod design;
pub mod error;
pub mod filter;
pub mod io;
pub mod link;
pub mod lti;
pub mod noise;
pub mod plot;
pub mod report;
pub mod requirements;
pub mod response;
pub mod run;
pub mod sensor;
pub mod sim;
pub mod spectral;
pub mod study;
pub mod system;
pub mod verdict;

pub use error::{Error, Result};

/// The library's version (written into every manifest and summary).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
