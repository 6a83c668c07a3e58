//! A simulation request, its plan (the configured [`Simulation`] and the manifest's run
//! info), and running it into a folder or into memory.

use super::{resolve_design, DesignSource, DopplerSource};
use crate::sim::output::{
    clear_previous, run_ensemble, DesignInfo, DirLock, DopplerInfo, Downsample, EnsembleManifest,
    Manifest, RunInfo, RunWriter, Saver, WriterOptions,
};
use crate::sim::sink::{ColumnSink, Control, Frame, FrameSink, Outcome};
use crate::sim::{DopplerInput, Model, Simulation, Sources};
use crate::system::System;
use crate::{Error, Result};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Rate of the saved samples.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum SaveRate {
    /// The paper's choice: every sample for a hifi run of at most 10 s, else 10 Hz.
    #[default]
    Auto,
    /// Every simulation sample.
    Full,
    /// Decimated to this rate (Hz) by the anti-alias decimator.
    Hz(f64),
}

/// Which noise seeds.
#[derive(Debug, Clone, PartialEq)]
pub enum Seeds {
    /// One run, into the output folder itself.
    One(u64),
    /// An ensemble run in parallel, into `OUT/seed-NNNN/` with `OUT/ensemble.json`.
    Ensemble(Vec<u64>),
}

impl Default for Seeds {
    fn default() -> Self {
        Seeds::One(1)
    }
}

impl Seeds {
    /// The seeds in order.
    pub fn list(&self) -> Vec<u64> {
        match self {
            Seeds::One(s) => vec![*s],
            Seeds::Ensemble(v) => v.clone(),
        }
    }
}

/// What `armlock simulate` is asked to do (every command-line option, typed).
#[derive(Debug, Clone, PartialEq)]
pub struct SimulateRequest {
    /// The design.
    pub design: DesignSource,
    /// `key = value` edits of the design (`--set`, [`crate::design::Design::with_overrides`]).
    pub overrides: Vec<(String, String)>,
    /// The model.
    pub model: Model,
    /// Simulated time (s); `None`: 10 s for hifi, 10 ks for econ.
    pub duration_s: Option<f64>,
    /// Noise seed(s).
    pub seeds: Seeds,
    /// The Doppler input.
    pub doppler: DopplerSource,
    /// Start time within the Doppler series (s).
    pub doppler_start_s: f64,
    /// Switch off both lasers' free-running noise.
    pub no_laser_noise: bool,
    /// Switch off both phasemeters' shot noise.
    pub no_shot_noise: bool,
    /// Only the master laser's free-running noise (overrides the two above).
    pub master_noise_only: bool,
    /// Keep the master loop open for the whole run.
    pub open_loop: bool,
    /// Guard range (Hz); `None`: the design's.
    pub guard_hz: Option<f64>,
    /// Rate of the saved samples.
    pub save_rate: SaveRate,
    /// Also write `run.csv`.
    pub csv: bool,
    /// Output folder ([`simulate()`] only).
    pub out: PathBuf,
    /// Replace a previous run in the output folder (its files only), and allow outputs
    /// larger than [`SIZE_LIMIT_BYTES`].
    pub force: bool,
    /// The command line recorded in the manifest (empty for a library call).
    pub command_line: Vec<String>,
}

impl Default for SimulateRequest {
    /// The command line's defaults: the default preset, hifi, seed 1, the shipped day.
    fn default() -> Self {
        SimulateRequest {
            design: DesignSource::default(),
            overrides: Vec::new(),
            model: Model::Hifi,
            duration_s: None,
            seeds: Seeds::default(),
            doppler: DopplerSource::default(),
            doppler_start_s: 0.0,
            no_laser_noise: false,
            no_shot_noise: false,
            master_noise_only: false,
            open_loop: false,
            guard_hz: None,
            save_rate: SaveRate::Auto,
            csv: false,
            out: PathBuf::from("armlock-simulate"),
            force: false,
            command_line: Vec::new(),
        }
    }
}

/// Largest estimated output of a request (all seeds, bytes) run without `force`.
pub const SIZE_LIMIT_BYTES: f64 = 20e9;

/// Estimated outputs above this size (bytes) deserve a warning.
pub const SIZE_WARN_BYTES: f64 = 1e9;

/// A request made runnable: the system, the discretised simulation, the manifest's run
/// info. Running it any number of times gives the same output for the same seed.
#[derive(Debug, Clone)]
pub struct SimulatePlan {
    /// The design's system.
    pub system: System,
    /// The configured simulation.
    pub sim: Simulation,
    /// What the manifests record (the seed is set per run).
    pub info: RunInfo,
    /// Saved-sample rate, `None` for every sample.
    pub save_rate_hz: Option<f64>,
    /// Also write `run.csv`.
    pub csv: bool,
    /// The seeds of the request.
    pub seeds: Seeds,
    /// Replace a previous run in the output folder.
    pub force: bool,
    /// Frame indices of the channels the model does not have (not saved).
    pub absent: &'static [usize],
}

/// Resolves a request: design, switches, Doppler, save rate (checked before anything runs
/// or is written) and the simulation.
pub fn plan(req: &SimulateRequest) -> Result<SimulatePlan> {
    let (design, system) = resolve_design(&req.design, &req.overrides)?;
    let model = req.model;
    let duration = req.duration_s.unwrap_or(model.entry().default_duration_s);
    let first_seed = req.seeds.list().first().copied().unwrap_or(0);
    if let Seeds::Ensemble(v) = &req.seeds {
        if v.is_empty() {
            return Err(Error::input("seeds", "an ensemble needs at least one seed"));
        }
    }
    let mut cfg = system.sim_config(model, duration, first_seed)?;
    // A two-arm design runs the two-arm model whatever `model` said (System::sim_config).
    let model = cfg.model;
    let mut options = Vec::new();
    if req.no_laser_noise {
        cfg.sources.master_laser = false;
        cfg.sources.repeater_laser = false;
        options.push("no_laser_noise".to_string());
    }
    if req.no_shot_noise {
        cfg.sources.master_shot = false;
        cfg.sources.repeater_shot = false;
        options.push("no_shot_noise".into());
    }
    if req.master_noise_only {
        cfg.sources = Sources::MASTER_LASER;
        options.push("master_noise_only".into());
    }
    if req.open_loop {
        cfg.lock_time_s = f64::INFINITY;
        options.push("open_loop".into());
    }
    if let Some(g) = req.guard_hz {
        cfg.guard_hz = g;
    }
    if !(req.doppler_start_s.is_finite() && req.doppler_start_s >= 0.0) {
        return Err(Error::input(
            "doppler_start_s",
            format!("expected a time >= 0 s, got {}", req.doppler_start_s),
        ));
    }
    // A model without single-arm Doppler (two-arm: per arm) takes it from the design's
    // [doppler] section, never from a ranging series.
    let own_doppler = match (&req.doppler, model.entry().single_arm_doppler) {
        (_, true) => None,
        (super::DopplerSource::File(_) | super::DopplerSource::Series(_), false) => {
            return Err(Error::input(
                "--doppler",
                format!(
                    "the {} model takes each arm's Doppler from the design's [doppler] section \
                     (docs/lisa-sim.md), not from one ranging series",
                    model.name()
                ),
            ))
        }
        (_, false) => Some(if system.design.arm_doppler.is_some() {
            "design [doppler]"
        } else {
            "none"
        }),
    };
    let loaded = match own_doppler {
        Some(_) => None,
        None => req.doppler.load()?,
    };
    let (doppler_source, start_s) = match loaded {
        None => {
            cfg.doppler = DopplerInput::ZERO;
            (own_doppler.unwrap_or("none").to_string(), 0.0)
        }
        Some(series) => {
            let source = series.source.clone();
            cfg.doppler = DopplerInput::Series {
                series,
                start_s: req.doppler_start_s,
            };
            (source, req.doppler_start_s)
        }
    };
    let save_rate_hz = match req.save_rate {
        SaveRate::Full => None,
        SaveRate::Hz(r) => Some(r),
        SaveRate::Auto => model.auto_save_rate_hz(duration),
    };
    let saver = Saver::new(cfg.sample_rate_hz, save_rate_hz)?;
    check_duration(duration, &saver, cfg.sample_rate_hz, cfg.lock_time_s)?;
    let absent = model.entry().absent;
    let saved_cols = crate::sim::sink::NCHAN - absent.len() + 1;
    let bytes = estimate_bytes(
        duration,
        saver.rate_out(cfg.sample_rate_hz),
        saved_cols,
        req.csv,
    ) * req.seeds.list().len() as f64;
    if bytes > SIZE_LIMIT_BYTES && !req.force {
        return Err(Error::input(
            "--save-rate",
            format!(
                "the run would write about {:.1} GB (limit {:.0} GB without --force): \
                 save at a lower rate, shorten --duration, or add --force",
                bytes / 1e9,
                SIZE_LIMIT_BYTES / 1e9
            ),
        ));
    }
    let sim = Simulation::new(&cfg)?;
    let info = RunInfo {
        command_line: req.command_line.clone(),
        design: DesignInfo::of(&design),
        model: model.name().to_string(),
        seed: first_seed,
        sample_rate_hz: cfg.sample_rate_hz,
        duration_requested_s: duration,
        doppler: DopplerInfo {
            source: doppler_source,
            start_s,
        },
        lock_time_s: cfg.lock_time_s.is_finite().then_some(cfg.lock_time_s),
        guard_hz: Some(cfg.guard_hz),
        options,
    };
    Ok(SimulatePlan {
        system,
        sim,
        info,
        save_rate_hz,
        csv: req.csv,
        seeds: req.seeds.clone(),
        force: req.force,
        absent,
    })
}

/// An error naming `--duration` unless a run of `duration` s saves at least one sample
/// and gets past the lock time.
fn check_duration(duration: f64, saver: &Saver, fs: f64, lock_s: f64) -> Result<()> {
    let rate = saver.rate_out(fs);
    let min = 1.0 / rate;
    if duration < min {
        return Err(Error::input(
            "--duration",
            format!(
                "{duration} s is shorter than one saved sample at {rate} Hz: the minimum is \
                 {min} s"
            ),
        ));
    }
    if lock_s.is_finite() && duration <= lock_s {
        return Err(Error::input(
            "--duration",
            format!(
                "{duration} s ends before the loop locks at {lock_s} s: the minimum is more \
                 than {lock_s} s"
            ),
        ));
    }
    Ok(())
}

/// Bytes one seed's run writes: `cols` float64 columns at `rate` Hz for `duration` s (and
/// about 24 bytes per value of `run.csv`).
fn estimate_bytes(duration: f64, rate: f64, cols: usize, csv: bool) -> f64 {
    let per_sample = cols as f64 * if csv { 8.0 + 24.0 } else { 8.0 };
    duration * rate * per_sample
}

/// One seed's run in a [`RunSummary`].
#[derive(Debug, Clone)]
pub struct SeedRun {
    /// The seed.
    pub seed: u64,
    /// Its folder.
    pub dir: PathBuf,
    /// Its final manifest, or why there is none.
    pub manifest: std::result::Result<Manifest, String>,
}

/// What [`simulate()`] wrote.
#[derive(Debug, Clone)]
pub struct RunSummary {
    /// The output folder.
    pub out: PathBuf,
    /// One entry per seed, in the request's order.
    pub runs: Vec<SeedRun>,
    /// The ensemble manifest (`ensemble.json`), for an ensemble.
    pub ensemble: Option<EnsembleManifest>,
}

impl RunSummary {
    /// Whether every seed ran to the end.
    pub fn completed(&self) -> bool {
        self.runs
            .iter()
            .all(|r| r.manifest.as_ref().is_ok_and(|m| m.completed))
    }
}

impl SimulatePlan {
    /// The warning to show before running a loop that the Nyquist criterion calls unstable
    /// (`None` if stable). The caller decides whether and how to show it.
    pub fn stability_warning(&self) -> Result<Option<String>> {
        self.system.stability_warning(self.sim.config().model)
    }

    /// The estimated size of the request's output (all seeds), bytes.
    pub fn estimated_bytes(&self) -> f64 {
        let cols = crate::sim::sink::NCHAN - self.absent.len() + 1;
        let rate = self.save_rate_hz.unwrap_or(self.info.sample_rate_hz);
        estimate_bytes(self.info.duration_requested_s, rate, cols, self.csv)
            * self.seeds.list().len() as f64
    }

    /// Simulation samples per seed.
    pub fn samples_per_seed(&self) -> u64 {
        self.sim.config().samples()
    }

    /// The simulation's sample rate (Hz).
    pub fn sample_rate_hz(&self) -> f64 {
        self.info.sample_rate_hz
    }

    /// Runs one seed into `dir` (a `run.npz`, `manifest.json`, maybe `run.csv`). The
    /// output depends only on the seed and the plan. `dir` is locked for the run (another
    /// process writing there is an error) and must not hold a previous run unless the
    /// plan's `force` is set (then the previous run's files are removed first).
    pub fn run_seed(&self, seed: u64, dir: &Path, ctl: Control) -> Result<Manifest> {
        let _lock = DirLock::acquire(dir)?;
        clear_previous(dir, self.force)?;
        let saver = Saver::new(self.info.sample_rate_hz, self.save_rate_hz)?;
        let info = RunInfo {
            seed,
            ..self.info.clone()
        };
        let opts = WriterOptions {
            csv: self.csv,
            ..Default::default()
        };
        const CHANNELS: crate::sim::sink::ChannelSet<{ crate::sim::sink::NCHAN }> =
            crate::sim::sink::grace_channels(&[0]);
        let mut w = RunWriter::create_without(dir, info, saver, opts, &CHANNELS, self.absent)?;
        let result = self.sim.run(seed, &mut w, ctl);
        w.finish(&result)
    }

    /// Runs `seeds` in parallel into `out/seed-NNNN/` and writes `out/ensemble.json`.
    /// `ctl.progress` gets the samples done summed over the seeds.
    pub fn run_ensemble(
        &self,
        seeds: &[u64],
        out: &Path,
        ctl: Control,
    ) -> Result<EnsembleManifest> {
        let total = AtomicU64::new(0);
        run_ensemble(out, seeds, |seed, dir| {
            summed(ctl, &total, |c| self.run_seed(seed, dir, c))
        })
    }

    /// Runs the plan's seeds into `out`: one seed into `out` itself, an ensemble into
    /// seed folders.
    pub fn run(&self, out: &Path, ctl: Control) -> Result<RunSummary> {
        match &self.seeds {
            Seeds::One(seed) => {
                let m = self.run_seed(*seed, out, ctl)?;
                Ok(RunSummary {
                    out: out.to_path_buf(),
                    runs: vec![SeedRun {
                        seed: *seed,
                        dir: out.to_path_buf(),
                        manifest: Ok(m),
                    }],
                    ensemble: None,
                })
            }
            Seeds::Ensemble(seeds) => {
                let _lock = DirLock::acquire(out)?;
                clear_previous(out, self.force)?;
                let ens = self.run_ensemble(seeds, out, ctl)?;
                let runs = ens
                    .runs
                    .iter()
                    .map(|r| {
                        let dir = out.join(&r.dir);
                        let manifest = Manifest::read(&dir.join("manifest.json"))
                            .map_err(|e| format!("{} ({e})", r.status));
                        SeedRun {
                            seed: r.seed,
                            dir,
                            manifest,
                        }
                    })
                    .collect();
                Ok(RunSummary {
                    out: out.to_path_buf(),
                    runs,
                    ensemble: Some(ens),
                })
            }
        }
    }

    /// Runs one seed into memory: the saved channels (at the plan's save rate) and how the
    /// run ended.
    pub fn run_in_memory(&self, seed: u64, ctl: Control) -> Result<MemoryRun> {
        let mut sink = Saved {
            saver: Saver::new(self.info.sample_rate_hz, self.save_rate_hz)?,
            columns: ColumnSink::all(),
        };
        let outcome = self.sim.run(seed, &mut sink, ctl)?;
        Ok(MemoryRun {
            seed,
            outcome,
            sample_rate_hz: sink.saver.rate_out(self.info.sample_rate_hz),
            delay_s: sink.saver.delay_s(),
            columns: sink.columns,
        })
    }
}

/// A run kept in memory ([`simulate_in_memory`]).
#[derive(Debug, Clone)]
pub struct MemoryRun {
    /// The seed.
    pub seed: u64,
    /// How the run ended.
    pub outcome: Outcome,
    /// Rate of the kept samples (Hz).
    pub sample_rate_hz: f64,
    /// Delay of the kept samples behind the simulation (s, the decimator's; 0 at full rate).
    pub delay_s: f64,
    /// Every channel, one column each.
    pub columns: ColumnSink,
}

/// The saver in front of the columns (what the file writer does, without the files).
struct Saved {
    saver: Saver,
    columns: ColumnSink,
}

impl FrameSink for Saved {
    #[inline]
    fn push(&mut self, frame: &Frame) -> Result<()> {
        match self.saver.push(frame) {
            Some(y) => self.columns.push(y),
            None => Ok(()),
        }
    }
}

/// Runs a request into its output folder ([`plan`] then [`SimulatePlan::run`]). The
/// stability warning is not printed: call [`plan`] and
/// [`SimulatePlan::stability_warning`] to show it.
pub fn simulate(req: &SimulateRequest, ctl: Control) -> Result<RunSummary> {
    plan(req)?.run(&req.out, ctl)
}

/// Runs a request's seeds in memory (in parallel; `req.out`, `req.csv` unused).
/// `ctl.progress` gets the samples done summed over the seeds.
pub fn simulate_in_memory(req: &SimulateRequest, ctl: Control) -> Result<Vec<MemoryRun>> {
    let p = plan(req)?;
    let total = AtomicU64::new(0);
    p.seeds
        .list()
        .par_iter()
        .map(|&seed| summed(ctl, &total, |c| p.run_in_memory(seed, c)))
        .collect()
}

/// Calls `f` with one seed's control: its progress adds the seed's new samples to `total`
/// and reports the sum to `ctl` (one call per block, not per sample).
fn summed<R>(ctl: Control, total: &AtomicU64, f: impl FnOnce(Control) -> R) -> R {
    let last = AtomicU64::new(0);
    let report = |done: u64| {
        let prev = last.swap(done, Ordering::Relaxed);
        ctl.report(total.fetch_add(done - prev, Ordering::Relaxed) + done - prev);
    };
    f(Control {
        stop: ctl.stop,
        progress: Some(&report),
    })
}
