//! Ensembles: many seeds of one run, in parallel, each in its own directory.

use super::manifest::{write_json_atomic, Manifest};
use crate::{Error, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Parses a seed list: `N`, `A..B` (inclusive: `1..16` is sixteen seeds) or `A,B,C`.
/// Seeds must be distinct; a range must not be empty or reversed.
///
/// ```
/// use armlock::sim::output::parse_seeds;
/// assert_eq!(parse_seeds("1..4").unwrap(), vec![1, 2, 3, 4]);
/// assert_eq!(parse_seeds("3,5,9").unwrap(), vec![3, 5, 9]);
/// assert!(parse_seeds("5..1").is_err());
/// ```
pub fn parse_seeds(text: &str) -> std::result::Result<Vec<u64>, String> {
    let num = |s: &str| {
        s.trim()
            .parse::<u64>()
            .map_err(|_| format!("'{s}' is not a seed (expected a non-negative integer)"))
    };
    let text = text.trim();
    let seeds: Vec<u64> = if let Some((a, b)) = text.split_once("..") {
        let b = b.strip_prefix('=').unwrap_or(b);
        let (a, b) = (num(a)?, num(b)?);
        if b < a {
            return Err(format!(
                "seed range {a}..{b} is reversed (expected A..B with A <= B, inclusive)"
            ));
        }
        if b - a >= 1_000_000 {
            return Err(format!("seed range {a}..{b} has more than a million seeds"));
        }
        (a..=b).collect()
    } else {
        text.split(',')
            .map(num)
            .collect::<std::result::Result<_, _>>()?
    };
    let mut sorted = seeds.clone();
    sorted.sort_unstable();
    if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
        return Err(format!("seed {} is listed twice", w[0]));
    }
    Ok(seeds)
}

/// Directory of one seed's run inside an ensemble directory: `OUT/seed-0007`.
pub fn seed_dir(out: &Path, seed: u64) -> PathBuf {
    out.join(format!("seed-{seed:04}"))
}

/// One seed's line in `ensemble.json`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct EnsembleEntry {
    pub seed: u64,
    /// Relative to the ensemble directory.
    pub dir: String,
    pub completed: bool,
    pub status: String,
}

/// `ensemble.json`: the seeds of an ensemble and how each ended.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct EnsembleManifest {
    pub armlock_version: String,
    pub seeds: Vec<u64>,
    pub runs: Vec<EnsembleEntry>,
    /// Whether every seed completed.
    pub completed: bool,
    pub wall_time_s: f64,
}

/// Runs `run_one(seed, dir)` for every seed in parallel (rayon, all cores) into
/// [`seed_dir`]`(out, seed)`, then writes `out/ensemble.json`. `run_one` writes one seed's
/// run (normally through a [`super::RunWriter`]) and returns its final manifest; since each
/// seed's run depends only on its seed, its output is identical to the same seed run alone.
/// Returns the ensemble manifest; a seed that failed is listed with its error as status.
pub fn run_ensemble<F>(out: &Path, seeds: &[u64], run_one: F) -> Result<EnsembleManifest>
where
    F: Fn(u64, &Path) -> Result<Manifest> + Sync,
{
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let started = std::time::Instant::now();
    let results: Vec<(u64, Result<Manifest>)> = seeds
        .par_iter()
        .map(|&s| (s, run_one(s, &seed_dir(out, s))))
        .collect();
    let runs: Vec<EnsembleEntry> = results
        .iter()
        .map(|(seed, r)| EnsembleEntry {
            seed: *seed,
            dir: format!("seed-{seed:04}"),
            completed: r.as_ref().is_ok_and(|m| m.completed),
            status: match r {
                Ok(m) => m.status.clone(),
                Err(e) => format!("partial: failed: {e}"),
            },
        })
        .collect();
    let manifest = EnsembleManifest {
        armlock_version: crate::VERSION.to_string(),
        seeds: seeds.to_vec(),
        completed: runs.iter().all(|r| r.completed),
        runs,
        wall_time_s: started.elapsed().as_secs_f64(),
    };
    write_json_atomic(&out.join("ensemble.json"), &manifest)?;
    Ok(manifest)
}
