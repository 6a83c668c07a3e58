//! Time-domain models of the arm-locked laser (MODEL.md section 4).
//!
//! - [`sink`]: what a model hands each sample to (channels, frames, run control);
//! - [`output`]: streaming decimation, `.npz`/CSV writers, manifests, ensembles.

pub mod output;
pub mod sink;
