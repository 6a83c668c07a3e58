//! `manifest.json`: what a run was asked to do, what it did, and whether it completed.
//!
//! Written when the run starts (`status: "running"`), rewritten at every checkpoint and at
//! the end, always atomically (temporary file + rename), so an interrupted or killed run
//! still leaves a readable manifest that says it is partial.

use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The design a run used.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct DesignInfo {
    /// The design's name (e.g. `grace-fo`).
    pub name: String,
    /// Where it came from: `built-in` or the file's path.
    pub origin: String,
    /// The full TOML text of the design, so the run can be repeated from the manifest alone.
    pub toml: String,
    /// The `--set KEY=VALUE` overrides applied to the file (`toml` is the result).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub overrides: Vec<(String, String)>,
}

impl DesignInfo {
    /// The manifest's record of `design` (name, origin, full TOML text).
    pub fn of(design: &crate::design::Design) -> Self {
        DesignInfo {
            name: design.name.clone(),
            origin: design.origin.clone(),
            toml: design.source_text.clone(),
            overrides: design.overrides.clone(),
        }
    }
}

/// The Doppler input of a run.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct DopplerInfo {
    /// Where the series came from (file, `shipped day`, `constant + sinusoid`, ...).
    pub source: String,
    /// Start time within the series, s.
    pub start_s: f64,
}

/// One saved channel: its name in the `.npz`/CSV and its unit.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct ChannelInfo {
    pub name: String,
    pub unit: String,
}

/// What the caller knows before the run starts (filled by the CLI or a test).
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct RunInfo {
    /// The command line that started the run.
    pub command_line: Vec<String>,
    pub design: DesignInfo,
    /// `hifi`, `econ`, or a test source's name.
    pub model: String,
    pub seed: u64,
    /// Simulation sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Requested duration, s.
    pub duration_requested_s: f64,
    pub doppler: DopplerInfo,
    /// When the master loop closes, s (docs/model.md section 4: 5 ms).
    pub lock_time_s: Option<f64>,
    /// The guard range on the lasers' frequency, Hz (a run leaving +-guard diverged).
    pub guard_hz: Option<f64>,
    /// Free-form switches (`no_laser_noise`, ...), as given.
    pub options: Vec<String>,
}

/// Statistics of the saved master laser frequency (all saved samples).
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq)]
pub struct MasterStats {
    pub peak_to_peak_hz: f64,
    /// Root mean square (about zero, not about the mean).
    pub rms_hz: f64,
    pub mean_hz: f64,
    pub min_hz: f64,
    pub max_hz: f64,
}

/// The whole `manifest.json`.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct Manifest {
    pub armlock_version: String,
    #[serde(flatten)]
    pub info: RunInfo,
    /// Rate of the saved samples, Hz.
    pub save_rate_hz: f64,
    /// Delay of the anti-alias decimator, s (already removed from the time stamps `t`).
    pub decimator_delay_s: f64,
    /// Simulated so far, s.
    pub duration_simulated_s: f64,
    pub samples_simulated: u64,
    pub samples_saved: u64,
    /// Saved arrays: `t` (s) and the channels, in file order.
    pub channels: Vec<ChannelInfo>,
    /// Files of the run, relative to its directory.
    pub files: Vec<String>,
    pub master: MasterStats,
    pub wall_time_s: f64,
    pub samples_per_second: f64,
    /// Simulated seconds per wall-clock second.
    pub speed_vs_real_time: f64,
    /// Whether the run simulated the whole requested duration and its output is complete.
    pub completed: bool,
    /// `running`, `complete`, `partial: interrupted at t = ... s`,
    /// `partial: diverged at t = ... s (...)` or `partial: failed: ...`.
    pub status: String,
}

impl Manifest {
    /// Reads a manifest back (for tests and tools).
    pub fn read(path: &Path) -> Result<Manifest> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        serde_json::from_str(&text).map_err(|e| {
            Error::input(
                format!("{}:{}", path.display(), e.line()),
                format!("not a manifest: {e}"),
            )
        })
    }

    /// Writes the manifest atomically (temporary file, then rename).
    pub fn write_atomic(&self, path: &Path) -> Result<()> {
        write_json_atomic(path, self)
    }
}

/// Writes any serialisable value as pretty JSON to `path` atomically.
pub fn write_json_atomic<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let tmp = path.with_extension("json.tmp");
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| Error::failed(format!("serialising {}: {e}", path.display())))?;
    std::fs::write(&tmp, text + "\n").map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}
