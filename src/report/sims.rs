//! Parts 3 and 4 of the reproduction: the paper's simulations, the `table2` instability run,
//! the lock-time ensemble, their spectra, figures and claims.
//!
//! Each function takes the results it needs, so a part whose inputs are missing (no Doppler
//! data in this build) is skipped with a visible note and the rest still works.

use super::freq::FreqResults;
use super::page::{Claim, Figure, Verdict};
use super::{fmt_num, unavailable_claim};
use crate::design::Design;
use crate::link::DopplerSeries;
use crate::plot::{self, Color, Legend, Panel, Series, Style};
use crate::response::pulling::pulling_from_series;
use crate::sim::output::{DesignInfo, DopplerInfo, RunInfo, RunWriter, Saver, WriterOptions};
use crate::sim::sink::{ch, Control, Outcome};
use crate::sim::{DopplerInput, Model, SimConfig, Simulation};
use crate::spectral::{welch, Detrend, Spectrum, WelchConfig};
use crate::{Error, Result};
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
    pub fs: f64,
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
    let saver = Saver::new(cfg.fs, saved_rate_hz)?;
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
        sample_rate_hz: cfg.fs,
        duration_requested_s: cfg.duration_s,
        doppler: DopplerInfo {
            source: doppler.clone(),
            start_s,
        },
        lock_time_s: cfg.lock_time_s.is_finite().then_some(cfg.lock_time_s),
        guard_hz: Some(cfg.guard_hz),
        options: vec![format!("armlock reproduce: {name}")],
    };
    let mut w = RunWriter::create(dir, info, saver, WriterOptions::default())?;
    let result = sim.run(cfg.seed, &mut w, Control::default());
    let manifest = w.finish(&result)?;
    let outcome = result?;
    let (t, data) = read_npz(dir, chans)?;
    Ok(RunResult {
        name: name.to_string(),
        model: cfg.model,
        design: cfg.design_name.clone(),
        fs: cfg.fs,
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

/// Reads `t` and the channels `chans` from `dir/run.npz`.
fn read_npz(dir: &Path, chans: &[usize]) -> Result<(Vec<f64>, Vec<Vec<f64>>)> {
    let p = dir.join("run.npz");
    let f = std::fs::File::open(&p).map_err(|e| Error::io(&p, e))?;
    let bad = |e: ndarray_npy::ReadNpzError| Error::failed(format!("{}: {e}", p.display()));
    let mut z = ndarray_npy::NpzReader::new(f).map_err(bad)?;
    let mut get = |n: &str| -> Result<Vec<f64>> {
        let a: ndarray::Array1<f64> = z.by_name(n).map_err(bad)?;
        Ok(a.to_vec())
    };
    let t = get("t")?;
    let data = chans
        .iter()
        .map(|&c| get(crate::sim::sink::CHANNELS[c]))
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

/// The lock transient of a run: the largest excursion of the master laser from its
/// free-running noise after the lock.
pub fn lock_transient(r: &RunResult) -> f64 {
    let (Some(m), Some(f)) = (r.channel("master"), r.channel("master_free")) else {
        return f64::NAN;
    };
    m.iter()
        .zip(f)
        .enumerate()
        .filter(|(i, _)| r.time(*i) >= r.lock_time_s.max(r.valid_from_s()))
        .map(|(_, (a, b))| (a - b).abs())
        .fold(0.0, f64::max)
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

fn fmt_duration(s: f64) -> String {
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

/// The mean period (s) between upward crossings of the mean by a series (after a moving
/// average over a few hundred samples to ignore noise), `None` with fewer than two.
pub fn measured_period(x: &[f64], dt: f64) -> Option<f64> {
    if x.len() < 4 {
        return None;
    }
    let w = (x.len() / 50).max(1);
    let mut sm = Vec::with_capacity(x.len() / w + 1);
    for c in x.chunks(w) {
        sm.push(c.iter().sum::<f64>() / c.len() as f64);
    }
    let mean = sm.iter().sum::<f64>() / sm.len() as f64;
    let ups: Vec<f64> = sm
        .windows(2)
        .enumerate()
        .filter(|(_, p)| p[0] < mean && p[1] >= mean)
        .map(|(i, p)| {
            let frac = (mean - p[0]) / (p[1] - p[0]);
            (i as f64 + frac + 0.5) * w as f64 * dt
        })
        .collect();
    (ups.len() >= 2).then(|| (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64)
}

/// A Welch ASD of `x` with segments of `nperseg`, pre-whitened by a second difference (and
/// corrected by `|2 sin(pi f / fs)|^-4` in PSD): the lock transient and the free-running
/// random walk put their power near DC, and without pre-whitening the window's sidelobes
/// leak it into the bins near 1 Hz.
fn asd(x: &[f64], fs: f64, nperseg: usize) -> Result<Spectrum> {
    let d2: Vec<f64> = x.windows(3).map(|w| w[2] - 2.0 * w[1] + w[0]).collect();
    let cfg = WelchConfig {
        nperseg: Some(nperseg.min(d2.len()).max(16)),
        detrend: Detrend::Linear,
        ..WelchConfig::default()
    };
    let mut sp = welch(&d2, fs, &cfg)?;
    for (p, f) in sp.psd.iter_mut().zip(&sp.f) {
        let h = 2.0 * (std::f64::consts::PI * f / fs).sin();
        *p /= h.powi(4);
    }
    Ok(sp)
}

/// The largest power of two not above `n`.
fn pow2_below(n: usize) -> usize {
    let mut p = 16usize;
    while p * 2 <= n {
        p *= 2;
    }
    p
}

/// Measured spectra: the hifi runs stitched (slow run below `stitch_hz`, fast run above),
/// the economized run.
#[derive(Debug, Clone)]
pub struct Spectra {
    /// Stitch frequency (Hz).
    pub stitch_hz: f64,
    /// Frequencies of the stitched hifi spectra (Hz).
    pub f: Vec<f64>,
    /// Locked master laser ASD (Hz/sqrt(Hz)).
    pub locked: Vec<f64>,
    /// Free-running (same seed) ASD.
    pub free: Vec<f64>,
    /// Effective number of averages per point.
    pub eff_averages: Vec<f64>,
    /// Economized run: frequencies, locked ASD.
    pub econ_f: Vec<f64>,
    /// Economized locked ASD.
    pub econ_locked: Vec<f64>,
    /// Settings in words.
    pub settings: String,
}

/// The part of a saved series after `skip_s` (and never before the decimator's start-up
/// transient has passed).
fn after(r: &RunResult, ch: &str, skip_s: f64) -> Vec<f64> {
    let x = r.channel(ch).unwrap_or(&[]);
    let from = skip_s.max(r.valid_from_s());
    let i0 = (0..x.len()).find(|&i| r.time(i) >= from).unwrap_or(x.len());
    x[i0..].to_vec()
}

/// Computes the measured spectra (part 4).
pub fn spectra(s: &SimResults) -> Result<Spectra> {
    // Skip the lock transient: a fifth of each run.
    let slow = &s.hifi_slow;
    let skip = 0.2 * slow.simulated_s();
    let ls = after(slow, "master", skip);
    let fs_ = after(slow, "master_free", skip);
    let seg_slow = pow2_below(ls.len() / 4);
    let a_l = asd(&ls, slow.saved_rate_hz, seg_slow)?;
    let a_f = asd(&fs_, slow.saved_rate_hz, seg_slow)?;
    let fast = &s.hifi_fast;
    let skip_f = 0.2 * fast.simulated_s();
    let lf = after(fast, "master", skip_f);
    let ff = after(fast, "master_free", skip_f);
    let seg_fast = pow2_below(lf.len() / 4);
    let b_l = asd(&lf, fast.saved_rate_hz, seg_fast)?;
    let b_f = asd(&ff, fast.saved_rate_hz, seg_fast)?;
    // Stitch where the fast run has at least 8 bins of resolution (its lowest bins still hold
    // the lock transient's leakage), at or above 1 Hz, and below
    // the slow run's decimator passband edge (0.4 of its saved rate, flat there within
    // 0.01 dB; above it the anti-alias filter rolls off). A short (quick) fast run may
    // then leave a gap between the two.
    let res_fast = fast.saved_rate_hz / seg_fast as f64;
    let stitch = (8.0 * res_fast).max(1.0);
    let slow_top = stitch.min(0.4 * slow.saved_rate_hz);
    let mut f = Vec::new();
    let mut locked = Vec::new();
    let mut free = Vec::new();
    let mut eff = Vec::new();
    for i in 1..a_l.f.len() {
        if a_l.f[i] < slow_top {
            f.push(a_l.f[i]);
            locked.push(a_l.psd[i].sqrt());
            free.push(a_f.psd[i].sqrt());
            eff.push(a_l.eff_averages[i]);
        }
    }
    for i in 1..b_l.f.len() {
        if b_l.f[i] >= stitch {
            f.push(b_l.f[i]);
            locked.push(b_l.psd[i].sqrt());
            free.push(b_f.psd[i].sqrt());
            eff.push(b_l.eff_averages[i]);
        }
    }
    let e = &s.econ;
    let le = after(e, "master", 0.2 * e.simulated_s());
    let seg_e = pow2_below(le.len() / 8);
    let c = asd(&le, e.saved_rate_hz, seg_e)?;
    // Only the decimator's passband (0.4 of the saved rate) is shown: above it the
    // anti-alias filter's roll-off, not the laser, shapes the spectrum.
    let econ_n = c.f.partition_point(|&f| f < 0.4 * e.saved_rate_hz).max(1);
    Ok(Spectra {
        stitch_hz: stitch,
        f,
        locked,
        free,
        eff_averages: eff,
        econ_f: c.f[1..econ_n].to_vec(),
        econ_locked: c.psd[1..econ_n].iter().map(|p| p.sqrt()).collect(),
        settings: format!(
            "Welch, Hann, 50 % overlap, second-difference pre-whitening, linear detrend; slow series decimated by the anti-alias filter of `armlock simulate` (flat to 0.4 of the saved rate), so no response is divided out; first 20 % of each run skipped (longer than the decimator start-up of {} s); {} s run at {} Hz with {}-sample segments below {} Hz, {} s run at {} Hz with {}-sample segments above; economized run: {}-sample segments at {} Hz, shown up to 0.4 of that rate",
            fmt_num(slow.valid_from_s()),
            fmt_num(slow.simulated_s()),
            fmt_num(slow.saved_rate_hz),
            seg_slow,
            fmt_num(slow_top),
            fmt_num(fast.simulated_s()),
            fmt_num(fast.saved_rate_hz),
            seg_fast,
            seg_e,
            fmt_num(e.saved_rate_hz)
        ),
    })
}

/// Suppression near a frequency: the mean of `ln(ASD_free / ASD_locked)` over the bins in
/// `[f0/1.25, f0*1.25]`, and its standard error.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct BandRatio {
    /// Centre frequency (Hz).
    pub f0: f64,
    /// `exp(mean ln(free/locked))` (a factor).
    pub measured: f64,
    /// The prediction from the noise budget, `ASD_free / total` averaged the same way.
    pub predicted: f64,
    /// Standard error of `ln measured` (treating free and locked estimates as independent
    /// chi-square variables with `k_eff` averages each and adjacent Hann bins as half
    /// independent: conservative).
    pub ln_std: f64,
    /// Bins used.
    pub bins: usize,
}

/// The measured and predicted suppression in a band around `f0`.
pub fn band_ratio(sp: &Spectra, fr: &FreqResults, f0: f64) -> BandRatio {
    let idx: Vec<usize> = (0..sp.f.len())
        .filter(|&i| sp.f[i] >= f0 / 1.25 && sp.f[i] <= f0 * 1.25)
        .collect();
    let fsel: Vec<f64> = idx.iter().map(|&i| sp.f[i]).collect();
    let b = fr.budget(&fsel, None);
    let n = idx.len().max(1) as f64;
    let meas = idx
        .iter()
        .map(|&i| (sp.free[i] / sp.locked[i]).ln())
        .sum::<f64>()
        / n;
    let pred = (0..fsel.len())
        .map(|j| (b.free_running[j] / b.total[j]).ln())
        .sum::<f64>()
        / n;
    let k = idx.iter().map(|&i| sp.eff_averages[i]).sum::<f64>() / n;
    // var ln PSD ~ 1/k per estimate; ln ASD ratio = (ln P_f - ln P_l)/2.
    let ln_std = 0.5 * (2.0 / (k * (n / 2.0).max(1.0))).sqrt();
    BandRatio {
        f0,
        measured: meas.exp(),
        predicted: pred.exp(),
        ln_std,
        bins: idx.len(),
    }
}

/// Figure 5: measured ASDs with the noise budget.
pub fn asd_figure(
    sp: &Spectra,
    fr: &FreqResults,
    dop_asd: Option<(Vec<f64>, Vec<f64>)>,
) -> Result<Figure> {
    let fmin = sp.f.first().copied().unwrap_or(1e-3);
    let fmax = sp.f.last().copied().unwrap_or(5e4);
    let fb = crate::response::grid::logspace(fmin, fmax, 60);
    let has_dop = dop_asd.is_some();
    let b = fr.budget(&fb, dop_asd);
    let shot: Vec<f64> = b
        .master_shot
        .iter()
        .zip(&b.repeater_shot)
        .map(|(a, c)| a.hypot(*c))
        .collect();
    let mut p = Panel::loglog("Frequency [Hz]", "Frequency noise ASD [Hz/√Hz]")
        .series(Series::line("free-running (sim)", &sp.f, &sp.free).color(Color::GREY))
        .series(Series::line("locked, high-fidelity (sim)", &sp.f, &sp.locked).color(Color::BLUE))
        .series(
            Series::line("locked, economized (sim)", &sp.econ_f, &sp.econ_locked)
                .color(Color::SKY_BLUE),
        )
        .series(
            Series::line("gain limit |1/(1+L)| ASD_free", &fb, &b.master_laser)
                .color(Color::BLACK)
                .dashed(),
        )
        .series(
            Series::line("repeater residual", &fb, &b.repeater_residual)
                .color(Color::VERMILLION)
                .dashed(),
        )
        .series(
            Series::line("shot noise (both)", &fb, &shot)
                .color(Color::PURPLE)
                .dotted(),
        )
        .series(
            Series::line("budget total", &fb, &b.total)
                .color(Color::GREEN)
                .dotted(),
        );
    if has_dop {
        p = p.series(
            Series::line("Doppler pulling |G/(1+L)| ASD_Dop", &fb, &b.doppler)
                .color(Color::ORANGE)
                .dashed(),
        );
    }
    p = p
        .hline(100.0, Style::new().color(Color::LIGHT_GREY), "100 Hz/√Hz")
        .legend(Legend::BottomLeft);
    let fig = plot::Figure::new("Laser frequency noise (paper Fig. 5)")
        .size(900, 650)
        .panel(p);
    super::figure(
        "asd",
        format!(
            "Measured ASDs of the locked and free-running master laser (same seed) against the noise budget. {}.{}",
            sp.settings,
            if has_dop { " Doppler pulling: the round-trip Doppler's ASD (Welch, 65536-sample segments) through |G/(1+L)|." } else { " Doppler pulling curve not available in this build (no Doppler data)." }
        ),
        &fig,
    )
}

/// Figure 4: the economized pulling time series (locked vs free-running), with the
/// round-trip Doppler below.
pub fn pulling_figure(s: &SimResults) -> Result<Figure> {
    let r = &s.econ;
    let n = r.data[0].len();
    // Without the decimator's start-up transient.
    let i0 = r.t.partition_point(|&t| t < r.valid_from_s()).min(n);
    let t: Vec<f64> = (i0..n).map(|i| r.time(i)).collect();
    let mhz = |x: &[f64]| {
        x[i0.min(x.len())..]
            .iter()
            .map(|v| v * 1e-6)
            .collect::<Vec<_>>()
    };
    let m = mhz(r.channel("master").unwrap_or(&[]));
    let f = mhz(r.channel("master_free").unwrap_or(&[]));
    let d = mhz(r.channel("doppler").unwrap_or(&[]));
    let top = Panel::linear("Time [s]", "Master laser [MHz]")
        .series(Series::line("free-running", &t, &f).color(Color::GREY))
        .series(Series::line("arm-locked", &t, &m).color(Color::BLUE))
        .legend(Legend::TopRight);
    let bottom = Panel::linear("Time [s]", "Round-trip Doppler [MHz]")
        .series(Series::line("round-trip Doppler 2D(t)", &t, &d).color(Color::ORANGE))
        .legend(Legend::TopRight);
    let fig = plot::Figure::new(format!(
        "Doppler pulling, economized model, {} s (paper Fig. 4)",
        fmt_num(r.simulated_s())
    ))
    .size(900, 650)
    .heights(&[2.0, 1.0])
    .panel(top)
    .panel(bottom);
    super::figure(
        "pulling",
        format!(
            "Master laser frequency, free-running and arm-locked (same seed), economized model at {} Hz saved at {} Hz; Doppler: {}.",
            fmt_num(r.fs),
            fmt_num(r.saved_rate_hz),
            r.doppler
        ),
        &fig,
    )
}

/// The `table2` run's growth: measured e-folding time from a log-linear fit of the running
/// envelope over its last half, and the envelope's anchor.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Growth {
    /// Measured e-folding time (s).
    pub efold_measured_s: f64,
    /// Predicted (largest growing pole of the economized `table2` loop, else the delayed one).
    pub efold_predicted_s: f64,
    /// Predicted oscillation frequency (Hz).
    pub f_predicted_hz: f64,
    /// When the run stopped (s).
    pub stopped_s: f64,
    /// Whether it hit the guard rail.
    pub diverged: bool,
}

fn envelope(r: &RunResult, window_s: f64) -> (Vec<f64>, Vec<f64>) {
    let m = r.channel("master").unwrap_or(&[]);
    let i0 = r.t.partition_point(|&t| t < r.valid_from_s());
    let w = ((window_s * r.saved_rate_hz).round() as usize).max(1);
    let mut t = Vec::new();
    let mut e = Vec::new();
    for (k, c) in m[i0.min(m.len())..].chunks(w).enumerate() {
        if c.len() < w {
            break;
        }
        t.push(r.time(i0 + k * w + w / 2));
        e.push(c.iter().fold(0.0f64, |a, v| a.max(v.abs())));
    }
    (t, e)
}

/// The measured and predicted growth of the `table2` run.
pub fn table2_growth(s: &SimResults, fr: &FreqResults) -> Growth {
    let t2 = &fr.table2_analysis;
    let pole = t2
        .econ
        .as_ref()
        .and_then(|e| e.growing_poles.poles.first())
        .or(t2.delayed.growing_poles.poles.first())
        .copied();
    let (pe, pf) = pole.map_or((f64::NAN, f64::NAN), |p| (p.efold_s, p.f_hz));
    let win = if pf.is_finite() && pf > 0.0 {
        1.0 / pf
    } else {
        600.0
    };
    let (t, e) = envelope(&s.table2, win);
    // Fit ln e = a + t/tau over the last half of the envelope.
    let h = t.len() / 2;
    let (ts, ls): (Vec<f64>, Vec<f64>) = t[h..]
        .iter()
        .zip(&e[h..])
        .filter(|(_, v)| **v > 0.0)
        .map(|(a, v)| (*a, v.ln()))
        .unzip();
    let meas = if ts.len() >= 2 {
        let n = ts.len() as f64;
        let mt = ts.iter().sum::<f64>() / n;
        let ml = ls.iter().sum::<f64>() / n;
        let sxy: f64 = ts.iter().zip(&ls).map(|(a, b)| (a - mt) * (b - ml)).sum();
        let sxx: f64 = ts.iter().map(|a| (a - mt).powi(2)).sum();
        sxx / sxy
    } else {
        f64::NAN
    };
    Growth {
        efold_measured_s: meas,
        efold_predicted_s: pe,
        f_predicted_hz: pf,
        stopped_s: s.table2.simulated_s(),
        diverged: matches!(s.table2.outcome, Outcome::Diverged { .. }),
    }
}

/// The `table2` instability figure: |master| against the predicted e-folding envelope.
pub fn table2_figure(s: &SimResults, fr: &FreqResults, g: &Growth) -> Result<Figure> {
    let r = &s.table2;
    let m = r.channel("master").unwrap_or(&[]);
    // Without the decimator's start-up transient.
    let i0 = r.t.partition_point(|&t| t < r.valid_from_s()).min(m.len());
    let m = &m[i0..];
    let t: Vec<f64> = (i0..i0 + m.len()).map(|i| r.time(i)).collect();
    let a: Vec<f64> = m.iter().map(|v| v.abs()).collect();
    let (te, e) = envelope(
        r,
        if g.f_predicted_hz > 0.0 {
            1.0 / g.f_predicted_hz
        } else {
            600.0
        },
    );
    // Anchor the predicted envelope on the last full envelope window.
    let mut p = Panel::semilogx("Time [s]", "|master laser| [Hz]")
        .x(crate::plot::Axis::linear("Time [s]"))
        .y(crate::plot::Axis::log("|master laser frequency| [Hz]"))
        .series(Series::line("|master| (table2, economized)", &t, &a).color(Color::BLUE));
    if let (Some(&t1), Some(&e1)) = (te.last(), e.last()) {
        if g.efold_predicted_s.is_finite() {
            let env: Vec<f64> = t
                .iter()
                .map(|&x| e1 * ((x - t1) / g.efold_predicted_s).exp())
                .collect();
            p = p.series(
                Series::line(
                    format!(
                        "predicted envelope, e-folding {} s",
                        fmt_num(g.efold_predicted_s)
                    ),
                    &t,
                    &env,
                )
                .color(Color::VERMILLION)
                .dashed(),
            );
        }
    }
    p = p
        .hline(
            r_guard(fr),
            Style::new().color(Color::RED).dotted(),
            "guard rail",
        )
        .legend(Legend::BottomRight);
    let fig = plot::Figure::new("The literal Table II design is unstable")
        .size(900, 520)
        .panel(p);
    super::figure(
        "table2",
        format!(
            "Economized run of table2 (stage 1 pole 70 mHz as printed; no Doppler, so the growth starts from the noise): the master frequency grows {} until {} at {} s. Measured e-folding (fit over the last half) {} s; predicted from the closed-loop poles {} s at {} mHz.",
            if g.diverged { "and hits the guard rail" } else { "without reaching the guard rail" },
            if g.diverged { "the run stops" } else { "the end of the run" },
            fmt_num(g.stopped_s),
            fmt_num(g.efold_measured_s),
            fmt_num(g.efold_predicted_s),
            fmt_num(g.f_predicted_hz * 1e3)
        ),
        &fig,
    )
}

fn r_guard(fr: &FreqResults) -> f64 {
    fr.table2.sim.guard_hz
}

/// The lock transient against the time of lock.
pub fn lock_figure(s: &SimResults) -> Result<Figure> {
    let (t, v): (Vec<f64>, Vec<f64>) = s.lock_ensemble.iter().map(|(a, b)| (*a, b * 1e-6)).unzip();
    let p = Panel::linear(
        "Lock time within the Doppler data [s]",
        "Lock transient [MHz]",
    )
    .series(Series::points("economized runs", &t, &v).color(Color::BLUE))
    .series(Series::line("", &t, &v).color(Color::BLUE))
    .legend(Legend::TopRight);
    let fig = plot::Figure::new("Lock transient against the time of lock")
        .size(900, 450)
        .panel(p);
    super::figure(
        "lock-transient",
        format!(
            "{} economized runs of {} s each, locking at different times across one orbit; transient = largest |locked - free-running| after lock.",
            s.lock_ensemble.len(),
            fmt_num(s.plan.lock_run_s)
        ),
        &fig,
    )
}

/// Numbers measured on the runs.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SimNumbers {
    /// Suppression near 1 Hz (time domain vs prediction).
    pub suppression_1hz: BandRatio,
    /// Largest locked ASD between 1 and 100 Hz (Hz/sqrt(Hz)) and where.
    pub locked_max_1_100: (f64, f64),
    /// Economized / high-fidelity locked ASD, geometric mean over the common bins in
    /// 0.1..3 Hz (a factor), and the bins used.
    pub econ_over_hifi: (f64, usize),
    /// Wall time / simulated time, high-fidelity (fast run) and economized.
    pub slowdown_hifi: f64,
    /// Economized run's wall time / simulated time.
    pub slowdown_econ: f64,
    /// Samples per second, high-fidelity.
    pub hifi_samples_per_s: f64,
    /// Samples per second, economized.
    pub econ_samples_per_s: f64,
    /// Lock transient of the economized run (Hz).
    pub econ_lock_transient_hz: f64,
    /// After the transient (the first 20 % skipped): half peak-to-peak of the locked laser (Hz).
    pub pulling_half_pp_hz: f64,
    /// Its RMS about the mean (Hz).
    pub pulling_rms_hz: f64,
    /// Its period (s), from mean crossings.
    pub pulling_period_s: Option<f64>,
    /// Master beat note after the transient: min, max (Hz).
    pub beat_range_hz: (f64, f64),
    /// Correlation of the locked laser with the round-trip Doppler after the transient.
    pub pulling_doppler_correlation: f64,
    /// The `table2` growth.
    pub table2: Growth,
    /// The lock-time ensemble: (start s, transient Hz).
    pub lock_ensemble: Vec<(f64, f64)>,
}

/// Computes [`SimNumbers`].
pub fn numbers(s: &SimResults, sp: &Spectra, fr: &FreqResults) -> SimNumbers {
    let sup = band_ratio(sp, fr, 1.0);
    let (mut lmax, mut lf) = (0.0, f64::NAN);
    for (i, &f) in sp.f.iter().enumerate() {
        if (1.0..=100.0).contains(&f) && sp.locked[i] > lmax {
            lmax = sp.locked[i];
            lf = f;
        }
    }
    // Econ vs hifi on common bins: interpolate the hifi spectrum (log-log) at the econ bins.
    let mut acc = 0.0;
    let mut nb = 0usize;
    for (i, &f) in sp.econ_f.iter().enumerate() {
        if !(0.1..=3.0).contains(&f) {
            continue;
        }
        let j = sp.f.partition_point(|&g| g < f);
        if j == 0 || j >= sp.f.len() {
            continue;
        }
        let (f0, f1) = (sp.f[j - 1].ln(), sp.f[j].ln());
        let w = (f.ln() - f0) / (f1 - f0);
        let lh = sp.locked[j - 1].ln() * (1.0 - w) + sp.locked[j].ln() * w;
        acc += sp.econ_locked[i].ln() - lh;
        nb += 1;
    }
    let e = &s.econ;
    let skip = 0.2 * e.simulated_s();
    let m = after(e, "master", skip);
    let d = after(e, "doppler", skip);
    let b = after(e, "beat_master", skip);
    let (mn, mx) = min_max(&m);
    let mean = m.iter().sum::<f64>() / m.len().max(1) as f64;
    let rms = (m.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / m.len().max(1) as f64).sqrt();
    let corr = correlation(&m, &d);
    SimNumbers {
        suppression_1hz: sup,
        locked_max_1_100: (lmax, lf),
        econ_over_hifi: ((acc / nb.max(1) as f64).exp(), nb),
        slowdown_hifi: s.hifi_fast.wall_s / s.hifi_fast.simulated_s(),
        slowdown_econ: e.wall_s / e.simulated_s(),
        hifi_samples_per_s: s.hifi_fast.simulated_s() * s.hifi_fast.fs / s.hifi_fast.wall_s,
        econ_samples_per_s: e.simulated_s() * e.fs / e.wall_s,
        econ_lock_transient_hz: lock_transient(e),
        pulling_half_pp_hz: 0.5 * (mx - mn),
        pulling_rms_hz: rms,
        pulling_period_s: measured_period(&m, 1.0 / e.saved_rate_hz),
        beat_range_hz: min_max(&b),
        pulling_doppler_correlation: corr,
        table2: table2_growth(s, fr),
        lock_ensemble: s.lock_ensemble.clone(),
    }
}

fn min_max(x: &[f64]) -> (f64, f64) {
    x.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        })
}

fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n < 2 {
        return f64::NAN;
    }
    let ma = a[..n].iter().sum::<f64>() / n as f64;
    let mb = b[..n].iter().sum::<f64>() / n as f64;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (x, y) = (a[i] - ma, b[i] - mb);
        sab += x * y;
        saa += x * x;
        sbb += y * y;
    }
    sab / (saa * sbb).sqrt()
}

/// The results' claims (paper section on simulations).
pub fn claims(s: &SimResults, n: &SimNumbers) -> Vec<Claim> {
    let mut out = Vec::new();
    let q = if s.plan.hifi_slow_s < 500.0 {
        " (quick run)"
    } else {
        ""
    };
    if s.with_doppler {
        out.push(Claim {
            quantity: "lock transient".into(),
            paper: "about 80 MHz".into(),
            ours: format!(
                "{} MHz (locking at the data's first sample)",
                fmt_num(n.econ_lock_transient_hz * 1e-6)
            ),
            verdict: Verdict::judge(80e6, n.econ_lock_transient_hz, 0.25),
            note: format!(
                "depends on the Doppler rate at lock: {} MHz across one orbit in the ensemble; {} MHz when locking {} s into the data",
                ensemble_range(&n.lock_ensemble),
                n.lock_ensemble
                    .iter()
                    .find(|x| x.0 == s.plan.paper_lock_s)
                    .map_or("n/a".into(), |x| fmt_num(x.1 * 1e-6)),
                fmt_num(s.plan.paper_lock_s)
            ),
        });
        out.push(Claim {
            quantity: "Doppler pulling oscillation".into(),
            paper: "about 35 MHz".into(),
            ours: format!(
                "{} MHz half peak-to-peak, RMS {} MHz",
                fmt_num(n.pulling_half_pp_hz * 1e-6),
                fmt_num(n.pulling_rms_hz * 1e-6)
            ),
            verdict: Verdict::judge(35e6, n.pulling_half_pp_hz, 0.25),
            note: format!(
                "economized run after the first 20 %; correlation with the round-trip Doppler {}",
                fmt_num(n.pulling_doppler_correlation)
            ),
        });
        out.push(Claim {
            quantity: "pulling period".into(),
            paper: "the orbital period, about 5.4 ks".into(),
            ours: n
                .pulling_period_s
                .map_or("fewer than two periods in the run".into(), |p| {
                    format!("{} s", fmt_num(p))
                }),
            verdict: n
                .pulling_period_s
                .map_or(Verdict::Qualitative, |p| Verdict::judge(5400.0, p, 0.1)),
            note: "mean interval between upward mean crossings".into(),
        });
        let (lo, hi) = n.beat_range_hz;
        out.push(Claim {
            quantity: "master beat note after the transient".into(),
            paper: "within +-6 MHz (about 4 MHz peak-to-peak)".into(),
            ours: format!(
                "{} to {} MHz ({} MHz peak-to-peak)",
                fmt_num(lo * 1e-6),
                fmt_num(hi * 1e-6),
                fmt_num((hi - lo) * 1e-6)
            ),
            verdict: if lo >= -6e6 && hi <= 6e6 {
                Verdict::Agrees
            } else {
                Verdict::Differs
            },
            note: "economized run after the first 20 %".into(),
        });
    } else {
        for (qn, p) in [
            ("lock transient", "about 80 MHz"),
            ("Doppler pulling oscillation", "about 35 MHz"),
            ("pulling period", "the orbital period, about 5.4 ks"),
            (
                "master beat note after the transient",
                "within +-6 MHz (about 4 MHz peak-to-peak)",
            ),
        ] {
            out.push(unavailable_claim(qn, p));
        }
    }
    let (lmax, lf) = n.locked_max_1_100;
    out.push(Claim {
        quantity: "locked noise from 1 to 100 Hz".into(),
        paper: "below 100 Hz/rtHz".into(),
        ours: format!("at most {} Hz/rtHz (at {} Hz)", fmt_num(lmax), fmt_num(lf)),
        verdict: if lmax < 100.0 {
            Verdict::Agrees
        } else {
            Verdict::Differs
        },
        note: format!("high-fidelity runs, stitched spectra{q}"),
    });
    let sr = n.suppression_1hz;
    out.push(Claim {
        quantity: "suppression near 1 Hz".into(),
        paper: "about two orders of magnitude".into(),
        ours: format!(
            "factor {} measured (prediction {}), {} bins",
            fmt_num(sr.measured),
            fmt_num(sr.predicted),
            sr.bins
        ),
        verdict: Verdict::judge(100.0, sr.measured, 0.5),
        note: format!(
            "ASD free / locked, 0.8-1.25 Hz, same seed; measured/predicted = {} (standard error {} %)",
            fmt_num(sr.measured / sr.predicted),
            fmt_num(100.0 * sr.ln_std)
        ),
    });
    let (r, nb) = n.econ_over_hifi;
    let ma = s.model_agreement;
    out.push(Claim {
        quantity: "economized vs high-fidelity model below 10 Hz".into(),
        paper: "the models agree (docs/model.md: to about 0.7 dB and 14 deg)".into(),
        ours: format!(
            "discrete closed loops |1/(1+L)| differ by at most {} dB (at {} Hz) and {} deg (at {} Hz), {}-{} Hz",
            fmt_num(ma.max_db.0),
            fmt_num(ma.max_db.1),
            fmt_num(ma.max_deg.0),
            fmt_num(ma.max_deg.1),
            fmt_num(ma.f_lo_hz),
            fmt_num(ma.f_hi_hz)
        ),
        verdict: if ma.max_db.0 <= 0.7 * 1.5 && ma.max_deg.0 <= 14.0 * 1.5 {
            Verdict::Agrees
        } else {
            Verdict::Differs
        },
        note: format!(
            "the loops as simulated (discrete sections, whole-sample delays), {} log-spaced points; docs/model.md: dropping stage 3 changes the loop by up to about 0.7 dB and 14 deg below 10 Hz (agreement: within 1.5x of that). In the time domain, with all sources on, the locked ASD ratio econ/hifi is {} ({} dB) over {} bins in 0.1-3 Hz: not the models' agreement, because the economized model has no repeater and so lacks the repeater residual that dominates the high-fidelity locked noise near 1-3 Hz (noise budget); there it sits on the gain limit, below the high-fidelity model",
            ma.points,
            fmt_num(r),
            fmt_num(20.0 * r.log10()),
            nb
        ),
    });
    out.push(Claim {
        quantity: "simulation speed".into(),
        paper: "high-fidelity model about 30x slower than real time (Simulink)".into(),
        ours: format!(
            "high-fidelity {}x real time ({} Msample/s), economized {}x real time",
            fmt_num(1.0 / n.slowdown_hifi),
            fmt_num(n.hifi_samples_per_s * 1e-6),
            fmt_num(1.0 / n.slowdown_econ)
        ),
        verdict: Verdict::Qualitative,
        note: "wall-clock time of the runs in this report, one core each".into(),
    });
    let g = n.table2;
    out.push(Claim {
        quantity: "table2 in the time domain".into(),
        paper: "(the paper's design, stable implied)".into(),
        ours: format!(
            "{} at {} s; measured e-folding {} s vs predicted {} s",
            if g.diverged {
                "diverges, stopped by the guard rail"
            } else {
                "grows"
            },
            fmt_num(g.stopped_s),
            fmt_num(g.efold_measured_s),
            fmt_num(g.efold_predicted_s)
        ),
        verdict: if g.diverged {
            Verdict::Differs
        } else {
            Verdict::Qualitative
        },
        note: "the literal Table II is unstable (docs/model.md section 2)".into(),
    });
    out
}

fn ensemble_range(e: &[(f64, f64)]) -> String {
    if e.is_empty() {
        return "n/a".into();
    }
    let (a, b) = min_max(&e.iter().map(|x| x.1).collect::<Vec<_>>());
    format!("{} to {}", fmt_num(a * 1e-6), fmt_num(b * 1e-6))
}

/// The pulling estimate from a Doppler series (Parseval, no spectral settings): the
/// round-trip Doppler `2 D` through `G/(1+L)`, RMS.
pub fn pulling_estimate(fr: &FreqResults, d: &DopplerSeries) -> f64 {
    // Remove the line through the end points, so that the FFT's periodic extension has no
    // step (a step would leak into every bin through the loop's large gain near its UGF).
    let n = d.one_way_hz.len();
    let (a, b) = (d.one_way_hz[0], d.one_way_hz[n.saturating_sub(1)]);
    let rt: Vec<f64> = d
        .one_way_hz
        .iter()
        .enumerate()
        .map(|(i, x)| 2.0 * (x - a - (b - a) * i as f64 / (n.max(2) - 1) as f64))
        .collect();
    pulling_from_series(&fr.lp, d.dt, &rt)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn period_of_a_sine() {
        let dt = 10.0;
        let x: Vec<f64> = (0..8640)
            .map(|i| (2.0 * std::f64::consts::PI * i as f64 * dt / 5400.0).sin() * 1e6)
            .collect();
        let p = measured_period(&x, dt).unwrap();
        assert!((p - 5400.0).abs() < 0.01 * 5400.0, "{p}");
    }
}
