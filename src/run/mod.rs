//! The library-level run API: everything `armlock simulate` and `armlock analyze` do before
//! and around the sample loop, over typed requests, so that a Python binding, a sweep or a
//! test runs exactly what the command line runs.
//!
//! - [`simulate`]: a [`SimulateRequest`] (design, Doppler input, switches, seeds, outputs)
//!   -> [`plan`] -> the runs written to a folder ([`simulate()`]) or kept in memory
//!   ([`simulate_in_memory`]);
//! - [`analyze`]: an [`AnalyzeRequest`] -> the analysis (`summary.json`'s content) and,
//!   optionally, its files and figures ([`analyze()`]).
//!
//! The callers print: a plan's [`SimulatePlan::stability_warning`], progress and Ctrl-C go
//! through [`Control`](crate::sim::sink::Control).

pub mod analyze;
pub mod simulate;

pub use analyze::{analyze, AnalyzeRequest, AnalyzeResult};
pub use simulate::{
    plan, simulate, simulate_in_memory, MemoryRun, RunSummary, SaveRate, SeedRun, Seeds,
    SimulatePlan, SimulateRequest,
};

use crate::design::Design;
use crate::link::DopplerSeries;
use crate::system::System;
use crate::Result;
use std::path::PathBuf;
use std::sync::Arc;

/// Where a request's design comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum DesignSource {
    /// A preset name or a design file's path ([`Design::load`]).
    Spec(String),
    /// A design already in memory.
    Given(Box<Design>),
}

impl Default for DesignSource {
    fn default() -> Self {
        DesignSource::Spec(crate::design::DEFAULT_DESIGN.to_string())
    }
}

impl From<&str> for DesignSource {
    fn from(s: &str) -> Self {
        DesignSource::Spec(s.to_string())
    }
}

impl From<Design> for DesignSource {
    fn from(d: Design) -> Self {
        DesignSource::Given(Box::new(d))
    }
}

/// Where a request's Doppler input comes from.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum DopplerSource {
    /// The shipped GRACE-FO day (compiled in).
    #[default]
    Shipped,
    /// Ranging data in any format `armlock doppler` reads, through the paper's chain.
    File(PathBuf),
    /// A one-way Doppler series in memory.
    Series(Arc<DopplerSeries>),
    /// No Doppler at all.
    None,
}

impl DopplerSource {
    /// The series, or `None` for [`DopplerSource::None`].
    pub fn load(&self) -> Result<Option<Arc<DopplerSeries>>> {
        use crate::link::doppler::{load_doppler, shipped_doppler, ChainConfig};
        Ok(match self {
            DopplerSource::Shipped => Some(Arc::new(shipped_doppler(&ChainConfig::default())?)),
            DopplerSource::File(p) => Some(Arc::new(load_doppler(p, &ChainConfig::default())?)),
            DopplerSource::Series(s) => Some(s.clone()),
            DopplerSource::None => None,
        })
    }
}

/// The design of `source` with `overrides` applied ([`Design::with_overrides`]: validated
/// like a file; errors name the key and value), and its system.
pub fn resolve_design(
    source: &DesignSource,
    overrides: &[(String, String)],
) -> Result<(Design, System)> {
    let design = match source {
        DesignSource::Spec(s) => Design::load(s)?,
        DesignSource::Given(d) => (**d).clone(),
    };
    let design = design.with_overrides(overrides)?;
    let system = System::from_design(&design)?;
    Ok((design, system))
}
