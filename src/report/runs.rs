//! Part 3 and 4's runs: the paper's simulations, the `table2` instability run and the
//! lock-time ensemble, written through the same writer as `armlock simulate` and read back.

use super::metrics::*;
use crate::design::Design;
use crate::link::DopplerSeries;
use crate::sim::output::{
    DesignInfo, DopplerInfo, RunData, RunInfo, RunWriter, Saver, WriterOptions,
};
use crate::sim::sink::{ch, Control, Outcome};
use crate::sim::{DopplerInput, Model, SimConfig, Simulation};
use crate::Result;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// Run lengths: the paper's, or shortened for `--quick`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunPlan {
    /// High-fidelity run saved at the full rate (s); paper: 10 s.
    pub hifi_fast_s: f64,
    /// High-fidelity run saved at 10 Hz (s); paper: 500 s.
    pub hifi_slow_s: f64,
    /// Economized run saved at 10 Hz (s); paper: 10 ks.
    pub econ_s: f64,
    /// The `table2` economized run's maximum length (s; it stops at the guard rail).
    pub table2_s: f64,
    /// Number of lock times across one orbit in the ensemble.
    pub lock_times: usize,
    /// Length of each ensemble run (s).
    pub lock_run_s: f64,
    /// The seed of every run (the paper uses the same seed for all).
    pub seed: u64,
    /// Rate of the slow saved series (Hz).
    pub saved_rate_hz: f64,
    /// An extra lock time in the ensemble (s into the data): where docs/model.md reports the
    /// paper's ~80 MHz transient.
    pub paper_lock_s: f64,
}

impl RunPlan {
    /// The paper's runs (`quick = false`) or a shortened set.
    pub fn new(quick: bool) -> Self {
        if quick {
            RunPlan {
                hifi_fast_s: 1.0,
                hifi_slow_s: 50.0,
                econ_s: 2000.0,
                table2_s: 4000.0,
                lock_times: 4,
                lock_run_s: 100.0,
                seed: 1,
                saved_rate_hz: 10.0,
                paper_lock_s: 1400.0,
            }
        } else {
            RunPlan {
                hifi_fast_s: 10.0,
                hifi_slow_s: 500.0,
                econ_s: 10_000.0,
                table2_s: 20_000.0,
                lock_times: 12,
                lock_run_s: 200.0,
                seed: 1,
                saved_rate_hz: 10.0,
                paper_lock_s: 1400.0,
            }
        }
    }
}

/// One finished run: saved series and how it went.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// Short name (`hifi-10s`, ...), also its folder under `runs/`.
    pub name: String,
    /// Model.
    pub model: Model,
    /// Design name.
    pub design: String,
    /// Simulation rate (Hz).
    pub sample_rate_hz: f64,
    /// Rate of the saved series (Hz).
    pub saved_rate_hz: f64,
    /// Requested duration (s).
    pub duration_s: f64,
    /// Seed.
    pub seed: u64,
    /// How it ended.
    pub outcome: Outcome,
    /// Wall-clock time of the run (s).
    pub wall_s: f64,
    /// Lock time (s).
    pub lock_time_s: f64,
    /// Where the Doppler came from.
    pub doppler: String,
    /// The anti-alias decimator's delay (s; 0 at the full rate): the saved samples with
    /// `t` below it hold its start-up transient.
    pub decimator_delay_s: f64,
    /// The run's directory (`run.npz` + `manifest.json`).
    pub dir: PathBuf,
    /// Time stamps of the saved samples (s), read back from `run.npz` (corrected for the
    /// decimator's delay, so the first ones are negative).
    pub t: Vec<f64>,
    /// Channel names read back.
    pub channels: Vec<&'static str>,
    /// Saved series read back from `run.npz`, one per channel.
    pub data: Vec<Vec<f64>>,
}

impl RunResult {
    /// A saved channel by name.
    pub fn channel(&self, name: &str) -> Option<&[f64]> {
        self.channels
            .iter()
            .position(|c| *c == name)
            .map(|i| self.data[i].as_slice())
    }

    /// Time of saved sample `i` (s), from `run.npz`.
    pub fn time(&self, i: usize) -> f64 {
        self.t[i]
    }

    /// First time (s) free of the decimator's start-up transient: its delay past the
    /// first input sample (the filter then sees only simulated samples).
    pub fn valid_from_s(&self) -> f64 {
        self.decimator_delay_s
    }

    /// Simulated time actually run (s).
    pub fn simulated_s(&self) -> f64 {
        match self.outcome {
            Outcome::Completed => self.duration_s,
            Outcome::Interrupted { at_s } | Outcome::Diverged { at_s, .. } => at_s,
        }
    }
}

/// A simulation configuration for `d` (its controller, rates, noise, lock time, guard).
pub fn sim_config(d: &Design, model: Model, duration_s: f64, seed: u64) -> Result<SimConfig> {
    SimConfig::from_design(d, model, duration_s, seed)
}

/// Runs `cfg` into `dir` through the same writer as `armlock simulate` ([`RunWriter`] with
/// a [`Saver`]: every sample, or the filter module's anti-alias decimator to
/// `saved_rate_hz`), so `dir` holds `run.npz` and `manifest.json`; then reads `t` and
/// `chans` back from `run.npz` for the figures and numbers.
pub fn run_recorded(
    name: &str,
    design: &Design,
    cfg: &SimConfig,
    dir: &Path,
    chans: &[usize],
    saved_rate_hz: Option<f64>,
) -> Result<RunResult> {
    let t0 = Instant::now();
    let sim = Simulation::new(cfg)?;
    let saver = Saver::new(cfg.sample_rate_hz, saved_rate_hz)?;
    let (doppler, start_s) = match &cfg.doppler {
        DopplerInput::Series { series, start_s } => {
            (format!("{} from {} s", series.source, start_s), *start_s)
        }
        DopplerInput::Analytic { amplitude_hz, .. } if *amplitude_hz == 0.0 => {
            ("none (zero)".into(), 0.0)
        }
        DopplerInput::Analytic { .. } => ("analytic sine".into(), 0.0),
    };
    let info = RunInfo {
        command_line: std::env::args().collect(),
        design: DesignInfo::of(design),
        model: cfg.model.name().to_string(),
        seed: cfg.seed,
        sample_rate_hz: cfg.sample_rate_hz,
        duration_requested_s: cfg.duration_s,
        doppler: DopplerInfo {
            source: doppler.clone(),
            start_s,
        },
        lock_time_s: cfg.lock_time_s.is_finite().then_some(cfg.lock_time_s),
        guard_hz: Some(cfg.guard_hz),
        options: vec![format!("armlock reproduce: {name}")],
    };
    // Only the channels the model has (econ has no repeater), as `armlock simulate` writes.
    const GRACE: crate::sim::sink::ChannelSet<{ crate::sim::sink::NCHAN }> =
        crate::sim::sink::grace_channels(&[0]);
    let absent = crate::sim::model_entry(cfg.model).absent;
    let opts = WriterOptions::default();
    let mut w = RunWriter::create_without(dir, info, saver, opts, &GRACE, absent)?;
    let result = sim.run(cfg.seed, &mut w, Control::default());
    let manifest = w.finish(&result)?;
    let outcome = result?;
    let (t, data) = read_run(dir, chans)?;
    Ok(RunResult {
        name: name.to_string(),
        model: cfg.model,
        design: cfg.design_name.clone(),
        sample_rate_hz: cfg.sample_rate_hz,
        saved_rate_hz: manifest.save_rate_hz,
        duration_s: cfg.duration_s,
        seed: cfg.seed,
        outcome,
        wall_s: t0.elapsed().as_secs_f64(),
        lock_time_s: cfg.lock_time_s,
        doppler,
        decimator_delay_s: manifest.decimator_delay_s,
        dir: dir.to_path_buf(),
        t,
        channels: chans
            .iter()
            .map(|&c| crate::sim::sink::CHANNELS[c])
            .collect(),
        data,
    })
}

/// Reads `t` and the channels `chans` back from the run in `dir`.
fn read_run(dir: &Path, chans: &[usize]) -> Result<(Vec<f64>, Vec<Vec<f64>>)> {
    let mut run = RunData::load(dir)?;
    let t = run.channel("t")?;
    let data = chans
        .iter()
        .map(|&c| run.channel(crate::sim::sink::CHANNELS[c]))
        .collect::<Result<Vec<_>>>()?;
    Ok((t, data))
}

/// Every simulation of the reproduction.
#[derive(Debug, Clone)]
pub struct SimResults {
    /// The plan used.
    pub plan: RunPlan,
    /// High-fidelity, saved at the full rate.
    pub hifi_fast: RunResult,
    /// High-fidelity, saved at 10 Hz.
    pub hifi_slow: RunResult,
    /// Economized, saved at 10 Hz.
    pub econ: RunResult,
    /// Economized run of `table2` (stops at the guard rail).
    pub table2: RunResult,
    /// The lock-time ensemble: (Doppler start time within the data (s), lock transient (Hz)),
    /// empty without Doppler data.
    pub lock_ensemble: Vec<(f64, f64)>,
    /// Whether the runs had the shipped Doppler.
    pub with_doppler: bool,
    /// The two models' discrete closed loops compared below 10 Hz.
    pub model_agreement: ModelAgreement,
    /// Wall-clock time of all simulations (s).
    pub wall_s: f64,
}

const SAVED: [usize; 4] = [ch::MASTER, ch::MASTER_FREE, ch::BEAT_MASTER, ch::DOPPLER];

fn with_doppler(mut c: SimConfig, dop: Option<&Arc<DopplerSeries>>, start_s: f64) -> SimConfig {
    if let Some(s) = dop {
        c.doppler = DopplerInput::Series {
            series: Arc::clone(s),
            start_s,
        };
    }
    c
}

/// Runs every simulation (in parallel with rayon), each into `out/runs/<name>/`. `doppler`: the shipped day's one-way
/// Doppler after the paper's chain, or `None` (runs without Doppler; Doppler-dependent
/// results are then not available).
pub fn run_all(
    design: &Design,
    table2: &Design,
    plan: RunPlan,
    out: &Path,
    doppler: Option<DopplerSeries>,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<SimResults> {
    let t0 = Instant::now();
    let dop = doppler.map(Arc::new);
    let d = dop.as_ref();
    let hf = with_doppler(
        sim_config(design, Model::Hifi, plan.hifi_fast_s, plan.seed)?,
        d,
        0.0,
    );
    let hs = with_doppler(
        sim_config(design, Model::Hifi, plan.hifi_slow_s, plan.seed)?,
        d,
        0.0,
    );
    let ec = with_doppler(
        sim_config(design, Model::Econ, plan.econ_s, plan.seed)?,
        d,
        0.0,
    );
    // Without Doppler: the instability then grows from the loop's own noise, not from a
    // lock transient, so its growth rate can be compared with the poles.
    let t2 = sim_config(table2, Model::Econ, plan.table2_s, plan.seed)?;
    let name = |base: &str, s: f64| format!("{base}-{}", fmt_duration(s));
    let runs = out.join("runs");
    let job = |n: String, d: &Design, c: &SimConfig, rate: Option<f64>| {
        let r = run_recorded(&n, d, c, &runs.join(&n), &SAVED, rate);
        progress(&format!("finished {n}"));
        r
    };
    let rate = Some(plan.saved_rate_hz);
    let ((a, b), (c, (e, ens))) = rayon::join(
        || {
            rayon::join(
                || job(name("hifi", plan.hifi_fast_s), design, &hf, None),
                || job(name("hifi", plan.hifi_slow_s), design, &hs, rate),
            )
        },
        || {
            rayon::join(
                || job(name("econ", plan.econ_s), design, &ec, rate),
                || {
                    rayon::join(
                        || job("table2-econ".into(), table2, &t2, rate),
                        || lock_ensemble(design, d, &plan, &runs.join("lock-ensemble")),
                    )
                },
            )
        },
    );
    let ens = ens?;
    if !ens.is_empty() {
        progress("finished the lock-time ensemble");
    }
    Ok(SimResults {
        plan,
        hifi_fast: a?,
        hifi_slow: b?,
        econ: c?,
        table2: e?,
        lock_ensemble: ens,
        with_doppler: dop.is_some(),
        model_agreement: model_agreement(design, plan.seed)?,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// How far apart the economized and high-fidelity models' master loops are: their
/// discrete closed loops `1/(1+L)` (as the simulations realise them) on a log grid from
/// `f_lo_hz` to `f_hi_hz`.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct ModelAgreement {
    /// Lowest frequency compared (Hz).
    pub f_lo_hz: f64,
    /// Highest frequency compared (Hz).
    pub f_hi_hz: f64,
    /// Frequencies on the grid.
    pub points: usize,
    /// Largest `|20 log10(|S_econ| / |S_hifi|)|` (dB) and where (Hz).
    pub max_db: (f64, f64),
    /// Largest `|arg(S_econ / S_hifi)|` (degrees) and where (Hz).
    pub max_deg: (f64, f64),
}

/// Compares the two models' discrete closed loops of `design` from 1 mHz to 10 Hz.
pub fn model_agreement(design: &Design, seed: u64) -> Result<ModelAgreement> {
    let (f_lo_hz, f_hi_hz) = (1e-3, 10.0);
    let grid = crate::response::grid::logspace(f_lo_hz, f_hi_hz, 100);
    let points = grid.len();
    let hifi = Simulation::new(&sim_config(design, Model::Hifi, 1.0, seed)?)?;
    let econ = Simulation::new(&sim_config(design, Model::Econ, 1.0, seed)?)?;
    let (lh, le) = (hifi.discrete_loop(), econ.discrete_loop());
    let mut max_db = (0.0f64, f64::NAN);
    let mut max_deg = (0.0f64, f64::NAN);
    for f in grid {
        let r = le.closed_loop(f) / lh.closed_loop(f);
        let db = 20.0 * r.norm().log10();
        let deg = r.arg().to_degrees();
        if db.abs() > max_db.0 {
            max_db = (db.abs(), f);
        }
        if deg.abs() > max_deg.0 {
            max_deg = (deg.abs(), f);
        }
    }
    Ok(ModelAgreement {
        f_lo_hz,
        f_hi_hz,
        points,
        max_db,
        max_deg,
    })
}

pub(super) fn fmt_duration(s: f64) -> String {
    if s >= 1000.0 && (s / 1000.0).fract() == 0.0 {
        format!("{}ks", s / 1000.0)
    } else {
        format!("{s}s")
    }
}

/// The orbital period assumed for spreading lock times (s) when the Doppler's own period
/// cannot be measured: the GRACE orbit's.
fn orbit_period(d: &DopplerSeries) -> f64 {
    measured_period(&d.one_way_hz, d.dt).unwrap_or(5400.0)
}

/// Short economized runs locking at different times across one orbit.
fn lock_ensemble(
    design: &Design,
    dop: Option<&Arc<DopplerSeries>>,
    plan: &RunPlan,
    dir: &Path,
) -> Result<Vec<(f64, f64)>> {
    use rayon::prelude::*;
    let Some(series) = dop else {
        return Ok(Vec::new());
    };
    let period = orbit_period(series).min(series.duration() - plan.lock_run_s - 1.0);
    let n = plan.lock_times.max(1);
    let mut starts: Vec<f64> = (0..n).map(|i| period * i as f64 / n as f64).collect();
    starts.push(plan.paper_lock_s);
    starts.sort_by(f64::total_cmp);
    starts
        .into_par_iter()
        .map(|start| {
            let c = with_doppler(
                sim_config(design, Model::Econ, plan.lock_run_s, plan.seed)?,
                Some(series),
                start,
            );
            let name = format!("lock-at-{start:.0}s");
            let r = run_recorded(
                &name,
                design,
                &c,
                &dir.join(&name),
                &[ch::MASTER, ch::MASTER_FREE],
                Some(100.0),
            )?;
            Ok((start, lock_transient(&r)))
        })
        .collect()
}
