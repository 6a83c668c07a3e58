//! Design studies: one flat record of a design's figures of merit ([`metrics`]), parameter
//! sweeps over `--vary` axes ([`grid`], [`sweep`]), in parallel, sharded for clusters and
//! merged back ([`sweep::merge`]), time-domain metrics through the run API ([`time`]) and
//! figures of the trade ([`figures`]), the
//! locked-noise floor no master controller beats ([`floor`]) and the tuner's Pareto fronts
//! ([`pareto`]). docs/studies.md describes the commands.
//!
//! ```
//! use armlock::design::Design;
//! use armlock::study::metrics::{design_metrics, MetricSettings, Status};
//! let m = design_metrics(&Design::load("grace-fo").unwrap(), &MetricSettings::without_pulling());
//! assert_eq!(m.status, Status::Ok);
//! assert!(m.lower_ugf_hz.unwrap() < 0.1 && m.upper_ugf_hz.unwrap() > 1e3);
//! ```

pub mod compare;
pub mod figures;
pub mod floor;
pub mod grid;
pub mod metrics;
pub mod pareto;
pub mod sweep;
pub mod time;
pub mod tune;

pub use grid::{Axis, Grid, MAX_POINTS};
pub use metrics::{design_metrics, metrics, MetricSettings, Metrics, PullingSpectrum, Status};
pub use sweep::{merge, read_sweep, sweep, Shard, SweepRequest, SweepResult};
