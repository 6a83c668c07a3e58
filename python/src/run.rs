//! `simulate` and `load_run`: time-domain runs with their channels as numpy arrays.
//!
//! A run is set up as `armlock simulate` sets it up (design, model, options, Doppler, save
//! rate) and runs in a worker thread with the GIL released; the calling thread wakes every
//! 100 ms to check for Ctrl-C, and on one sets the run's stop flag, so the models stop at
//! their next block and what was simulated is kept.

use crate::design::design_arg;
use crate::errors::{input, to_pyobj, IntoPy, RunError};
use armlock::design::Design;
use armlock::link::doppler::{load_doppler, ChainConfig};
use armlock::link::DopplerSeries;
use armlock::sim::output::{
    run_ensemble, status_of, ChannelInfo, DesignInfo, DopplerInfo, Downsample, Manifest,
    MasterStats, RunInfo, RunWriter, Saver, WriterOptions, UNITS,
};
use armlock::sim::sink::{Control, Frame, FrameSink, CHANNELS, NCHAN};
use armlock::sim::{DopplerInput, Model, SimConfig, Simulation, Sources};
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How often the calling thread looks for Ctrl-C while a run is going.
const SIGNAL_POLL: Duration = Duration::from_millis(100);

/// Everything shared by the seeds of one call (as the CLI's plan).
// TODO(round 1): build this with the library's SimulateRequest instead.
struct Plan {
    sim: Simulation,
    info: RunInfo,
    save_rate: Option<f64>,
    csv: bool,
}

/// The Doppler argument: the shipped day, none, a file, or samples from Python.
enum DopplerArg {
    Shipped,
    None,
    File(PathBuf),
    Samples(Vec<f64>, f64),
}

fn positive(name: &str, x: f64) -> PyResult<f64> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(input(name, format!("expected a positive number, got {x}")))
    }
}

/// Builds the plan as `armlock simulate` does (cli/simulate.rs `run`).
#[allow(clippy::too_many_arguments)]
fn plan(
    design: &Design,
    model: &str,
    duration: Option<f64>,
    seed: u64,
    save_rate: Option<f64>,
    full_rate: bool,
    doppler: DopplerArg,
    doppler_start: f64,
    laser_noise: bool,
    shot_noise: bool,
    master_noise_only: bool,
    open_loop: bool,
    guard: Option<f64>,
    csv: bool,
) -> PyResult<(Plan, Option<String>)> {
    let model = match model.to_ascii_lowercase().as_str() {
        "hifi" => Model::Hifi,
        "econ" => Model::Econ,
        _ => {
            return Err(input(
                "model",
                format!("unknown model `{model}`: expected hifi or econ"),
            ))
        }
    };
    let duration = match duration {
        Some(d) => positive("duration", d)?,
        None => match model {
            Model::Hifi => 10.0,
            Model::Econ => 10_000.0,
        },
    };
    if !(doppler_start.is_finite() && doppler_start >= 0.0) {
        return Err(input(
            "doppler_start",
            format!("expected a number >= 0, got {doppler_start}"),
        ));
    }
    let mut cfg = SimConfig::from_design(design, model, duration, seed).py_err()?;
    let mut options = Vec::new();
    if !laser_noise {
        cfg.sources.master_laser = false;
        cfg.sources.repeater_laser = false;
        options.push("no_laser_noise".to_string());
    }
    if !shot_noise {
        cfg.sources.master_shot = false;
        cfg.sources.repeater_shot = false;
        options.push("no_shot_noise".into());
    }
    if master_noise_only {
        if !laser_noise || !shot_noise {
            return Err(input(
                "master_noise_only",
                "cannot be combined with laser_noise=False or shot_noise=False",
            ));
        }
        cfg.sources = Sources::MASTER_LASER;
        options.push("master_noise_only".into());
    }
    if open_loop {
        cfg.lock_time_s = f64::INFINITY;
        options.push("open_loop".into());
    }
    if let Some(g) = guard {
        cfg.guard_hz = positive("guard", g)?;
    }
    let source = match doppler {
        DopplerArg::None => {
            cfg.doppler = DopplerInput::ZERO;
            "none".to_string()
        }
        other => {
            let series = match other {
                DopplerArg::Shipped => load_doppler(None, &ChainConfig::default()).py_err()?,
                DopplerArg::File(p) => load_doppler(Some(&p), &ChainConfig::default()).py_err()?,
                DopplerArg::Samples(x, dt) => DopplerSeries {
                    dt,
                    one_way_hz: x,
                    source: "numpy array".to_string(),
                },
                DopplerArg::None => unreachable!("handled above"),
            };
            let source = series.source.clone();
            cfg.doppler = DopplerInput::Series {
                series: Arc::new(series),
                start_s: doppler_start,
            };
            source
        }
    };
    let save_rate = match (full_rate, save_rate) {
        (true, _) => None,
        (false, Some(r)) => Some(positive("save_rate", r)?),
        (false, None) if model == Model::Hifi && duration <= 10.0 => None,
        (false, None) => Some(10.0),
    };
    // Bad rates fail here, before anything runs.
    Saver::new(cfg.fs, save_rate).py_err()?;
    let sim = Simulation::new(&cfg).py_err()?;
    let warning = match cfg.stability_warning() {
        Ok(w) => w,
        Err(e) => Some(format!("could not judge the loop's stability: {e}")),
    };
    let info = RunInfo {
        command_line: vec!["python".into(), "armlock.simulate".into()],
        design: DesignInfo::of(design),
        model: model.name().to_string(),
        seed,
        sample_rate_hz: cfg.fs,
        duration_requested_s: duration,
        doppler: DopplerInfo {
            start_s: if source == "none" { 0.0 } else { doppler_start },
            source,
        },
        lock_time_s: cfg.lock_time_s.is_finite().then_some(cfg.lock_time_s),
        guard_hz: Some(cfg.guard_hz),
        options,
    };
    let plan = Plan {
        sim,
        info,
        save_rate,
        csv,
    };
    Ok((plan, warning))
}

/// Keeps a run's saved samples in memory: the writer's decimation and time stamps without
/// the files.
// TODO(round 1): the library's public ColumnSink replaces this.
struct Memory {
    down: Saver,
    fs_in: f64,
    delay_s: f64,
    n_in: u64,
    t: Vec<f64>,
    cols: Vec<Vec<f64>>,
}

impl Memory {
    fn new(down: Saver, fs_in: f64, expected_out: usize) -> Self {
        let delay_s = down.delay_s();
        Memory {
            down,
            fs_in,
            delay_s,
            n_in: 0,
            t: Vec::with_capacity(expected_out),
            cols: (0..NCHAN)
                .map(|_| Vec::with_capacity(expected_out))
                .collect(),
        }
    }
}

impl FrameSink for Memory {
    #[inline(always)]
    fn push(&mut self, frame: &Frame) -> armlock::Result<()> {
        let n = self.n_in;
        self.n_in = n + 1;
        if let Some(y) = self.down.push(frame) {
            // The same stamp as the run writer's, so arrays match run.npz bit for bit.
            self.t.push(n as f64 / self.fs_in - self.delay_s);
            for (c, &x) in self.cols.iter_mut().zip(y.iter()) {
                c.push(x);
            }
        }
        Ok(())
    }
}

/// A finished run: its arrays and manifest.
struct RunData {
    t: Vec<f64>,
    cols: Vec<(String, Vec<f64>)>,
    manifest: Manifest,
}

fn master_stats(x: &[f64]) -> MasterStats {
    if x.is_empty() {
        return MasterStats::default();
    }
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let ms = x.iter().map(|v| v * v).sum::<f64>() / n;
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    MasterStats {
        peak_to_peak_hz: hi - lo,
        rms_hz: ms.sqrt(),
        mean_hz: mean,
        min_hz: lo,
        max_hz: hi,
    }
}

/// Runs one seed into memory.
fn run_memory(plan: &Plan, seed: u64, ctl: Control) -> armlock::Result<RunData> {
    let fs = plan.info.sample_rate_hz;
    let saver = Saver::new(fs, plan.save_rate)?;
    let rate_out = saver.rate_out(fs);
    let expected = (plan.sim.config().samples() as f64 * rate_out / fs).ceil() as usize + 1;
    let mut sink = Memory::new(saver, fs, expected);
    let started = Instant::now();
    let result = plan.sim.run(seed, &mut sink, ctl);
    let wall = started.elapsed().as_secs_f64();
    if let Err(e) = result {
        return Err(e);
    }
    let (completed, status) = status_of(&result, plan.info.guard_hz);
    let names = std::iter::once("t").chain(CHANNELS);
    let units = std::iter::once("s").chain(UNITS);
    let simulated = sink.n_in as f64 / fs;
    let manifest = Manifest {
        armlock_version: armlock_version(),
        info: RunInfo {
            seed,
            ..plan.info.clone()
        },
        save_rate_hz: rate_out,
        decimator_delay_s: sink.delay_s,
        duration_simulated_s: simulated,
        samples_simulated: sink.n_in,
        samples_saved: sink.t.len() as u64,
        channels: names
            .zip(units)
            .map(|(n, u)| ChannelInfo {
                name: n.to_string(),
                unit: u.to_string(),
            })
            .collect(),
        files: Vec::new(),
        master: master_stats(&sink.cols[0]),
        wall_time_s: wall,
        samples_per_second: if wall > 0.0 {
            sink.n_in as f64 / wall
        } else {
            0.0
        },
        speed_vs_real_time: if wall > 0.0 { simulated / wall } else { 0.0 },
        completed,
        status,
    };
    let cols = CHANNELS
        .iter()
        .map(|c| c.to_string())
        .zip(sink.cols)
        .collect();
    Ok(RunData {
        t: sink.t,
        cols,
        manifest,
    })
}

/// The library's version (the manifests carry it).
fn armlock_version() -> String {
    // The binding is versioned with the library it is built from.
    env!("CARGO_PKG_VERSION").to_string()
}

/// Runs one seed into `dir` exactly as the CLI does (cli/simulate.rs `run_seed`).
fn run_dir(plan: &Plan, seed: u64, dir: &Path, ctl: Control) -> armlock::Result<Manifest> {
    let saver = Saver::new(plan.info.sample_rate_hz, plan.save_rate)?;
    let info = RunInfo {
        seed,
        ..plan.info.clone()
    };
    let opts = WriterOptions {
        csv: plan.csv,
        ..Default::default()
    };
    let mut w = RunWriter::create(dir, info, saver, opts)?;
    let result = plan.sim.run(seed, &mut w, ctl);
    w.finish(&result)
}

/// Where a call's runs go and what comes back.
enum Work {
    Memory(Vec<u64>),
    Dir(PathBuf, Vec<u64>, bool),
}

/// What the calling thread and the runs share: the stop flag and the samples done, summed
/// over the seeds (updated once per block by the models' progress reports).
#[derive(Default)]
struct Watch {
    stop: AtomicBool,
    done: AtomicU64,
}

impl Watch {
    /// Calls `f` with one seed's control: its progress adds the seed's new samples to the
    /// sum.
    fn seed<R>(&self, f: impl FnOnce(Control) -> R) -> R {
        let last = AtomicU64::new(0);
        let report = |n: u64| {
            let prev = last.swap(n, Ordering::Relaxed);
            self.done.fetch_add(n - prev, Ordering::Relaxed);
        };
        f(Control {
            stop: Some(&self.stop),
            progress: Some(&report),
        })
    }
}

/// Runs `work` in a worker thread with the GIL released, checking for Ctrl-C (and calling
/// `progress(done, total)`, if given) every [`SIGNAL_POLL`]; returns the results and the
/// interrupt, if there was one.
fn run_watched(
    py: Python<'_>,
    plan: &Plan,
    work: &Work,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<(Vec<armlock::Result<RunData>>, Option<PyErr>)> {
    let watch = Watch::default();
    let seeds = match work {
        Work::Memory(s) | Work::Dir(_, s, _) => s.len() as u64,
    };
    let total = plan.sim.config().samples() * seeds;
    let mut interrupt = None;
    let mut callback_error = None;
    let results = std::thread::scope(|s| {
        let (tx, rx) = std::sync::mpsc::channel::<()>();
        let watch = &watch;
        let worker = s.spawn(move || {
            let out = match work {
                Work::Memory(seeds) if seeds.len() == 1 => {
                    vec![watch.seed(|c| run_memory(plan, seeds[0], c))]
                }
                Work::Memory(seeds) => seeds
                    .par_iter()
                    .map(|&seed| watch.seed(|c| run_memory(plan, seed, c)))
                    .collect(),
                Work::Dir(out, seeds, false) => {
                    vec![watch
                        .seed(|c| run_dir(plan, seeds[0], out, c))
                        .and_then(|_| read_run(out))]
                }
                Work::Dir(out, seeds, true) => {
                    match run_ensemble(out, seeds, |seed, dir| {
                        watch.seed(|c| run_dir(plan, seed, dir, c))
                    }) {
                        Ok(ens) => ens
                            .runs
                            .iter()
                            .map(|r| read_run(&out.join(&r.dir)))
                            .collect(),
                        Err(e) => vec![Err(e)],
                    }
                }
            };
            drop(tx);
            out
        });
        let mut rx = rx;
        loop {
            // The receiver is moved in and out: it is Send but not Sync.
            let (done, back) = py.detach(move || {
                let r = rx.recv_timeout(SIGNAL_POLL);
                let timed_out = matches!(r, Err(std::sync::mpsc::RecvTimeoutError::Timeout));
                (!timed_out, rx)
            });
            rx = back;
            if done {
                break;
            }
            if interrupt.is_none() && callback_error.is_none() {
                let mut checked = py.check_signals();
                if let (Ok(()), Some(cb)) = (&checked, progress) {
                    let n = watch.done.load(Ordering::Relaxed);
                    checked = cb.call1((n, total)).map(|_| ());
                }
                if let Err(e) = checked {
                    watch.stop.store(true, Ordering::SeqCst);
                    if e.is_instance_of::<PyKeyboardInterrupt>(py) {
                        interrupt = Some(e);
                    } else {
                        callback_error = Some(e);
                    }
                }
            }
        }
        // The worker's own panics are caught here and become an exception.
        py.detach(|| worker.join())
    });
    if let Some(e) = callback_error {
        return Err(e);
    }
    if let (Some(cb), None) = (progress, &interrupt) {
        cb.call1((watch.done.load(Ordering::Relaxed), total))?;
    }
    match results {
        Ok(r) => Ok((r, interrupt)),
        Err(_) => Err(RunError::new_err(
            "the simulation thread panicked (a bug in armlock: please report it)",
        )),
    }
}

fn run_dict<'py>(py: Python<'py>, r: RunData) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("manifest", to_pyobj(py, &r.manifest)?)?;
    d.set_item("t", r.t.into_pyarray(py))?;
    let ch = PyDict::new(py);
    for (name, x) in r.cols {
        ch.set_item(name, x.into_pyarray(py))?;
    }
    d.set_item("channels", ch)?;
    Ok(d)
}

/// Simulates `design` as `armlock simulate` does; returns a dict per seed (`t`, `channels`,
/// `manifest`), a list of them when `seeds` is given (run in parallel). With `out`, the
/// runs are written there exactly as the CLI writes them (run.npz, manifest.json) and read
/// back. The Python `armlock.simulate` wraps this.
#[pyfunction]
#[pyo3(signature = (
    design, model = "econ", duration = None, seed = 1, *, seeds = None, save_rate = None,
    doppler = None, doppler_dt = 0.1, doppler_start = 0.0, laser_noise = true,
    shot_noise = true, master_noise_only = false, open_loop = false, guard = None,
    out = None, csv = false, progress = None
))]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    design: &Bound<'py, PyAny>,
    model: &str,
    duration: Option<f64>,
    seed: u64,
    seeds: Option<Vec<u64>>,
    save_rate: Option<&Bound<'py, PyAny>>,
    doppler: Option<&Bound<'py, PyAny>>,
    doppler_dt: f64,
    doppler_start: f64,
    laser_noise: bool,
    shot_noise: bool,
    master_noise_only: bool,
    open_loop: bool,
    guard: Option<f64>,
    out: Option<PathBuf>,
    csv: bool,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let design = design_arg(design)?;
    let (rate, full) = match save_rate {
        None => (None, false),
        Some(v) => match v.extract::<String>() {
            Ok(s) if s.eq_ignore_ascii_case("full") => (None, true),
            Ok(s) => {
                return Err(input(
                    "save_rate",
                    format!("expected a rate in Hz or 'full', got '{s}'"),
                ))
            }
            Err(_) => (Some(v.extract::<f64>()?), false),
        },
    };
    let dop = doppler_arg(doppler, doppler_dt)?;
    let (plan, warning) = plan(
        &design,
        model,
        duration,
        seed,
        rate,
        full,
        dop,
        doppler_start,
        laser_noise,
        shot_noise,
        master_noise_only,
        open_loop,
        guard,
        csv,
    )?;
    if let Some(w) = warning {
        let warnings = py.import("warnings")?;
        let category = py.get_type::<pyo3::exceptions::PyRuntimeWarning>();
        warnings.call_method1("warn", (w, category, 2))?;
    }
    if let Some(s) = &seeds {
        if s.is_empty() {
            return Err(input("seeds", "expected at least one seed"));
        }
    }
    let ensemble = seeds.is_some();
    let seed_list = seeds.unwrap_or_else(|| vec![seed]);
    let work = match out {
        Some(dir) => Work::Dir(dir, seed_list, ensemble),
        None => Work::Memory(seed_list),
    };
    let (results, interrupt) = run_watched(py, &plan, &work, progress.as_ref())?;
    let runs = PyList::empty(py);
    for r in results {
        runs.append(run_dict(py, r.py_err()?)?)?;
    }
    let value = if ensemble {
        runs.into_any()
    } else {
        runs.get_item(0)?
    };
    if let Some(e) = interrupt {
        // Ctrl-C: raise it, with what was simulated attached as `.run`.
        let err = if e.is_instance_of::<PyKeyboardInterrupt>(py) {
            PyKeyboardInterrupt::new_err(
                "interrupted: the run stopped early; what was simulated is in this exception's `run`",
            )
        } else {
            e
        };
        err.value(py).setattr("run", value)?;
        return Err(err);
    }
    Ok(value)
}

fn doppler_arg(d: Option<&Bound<'_, PyAny>>, dt: f64) -> PyResult<DopplerArg> {
    let Some(d) = d else {
        return Ok(DopplerArg::Shipped);
    };
    if d.is_none() {
        return Ok(DopplerArg::Shipped);
    }
    if let Ok(b) = d.extract::<bool>() {
        return Ok(if b {
            DopplerArg::Shipped
        } else {
            DopplerArg::None
        });
    }
    if let Ok(s) = d.extract::<String>() {
        return Ok(match s.as_str() {
            "shipped" => DopplerArg::Shipped,
            "none" => DopplerArg::None,
            _ => DopplerArg::File(PathBuf::from(s)),
        });
    }
    if let Ok(p) = d.extract::<PathBuf>() {
        return Ok(DopplerArg::File(p));
    }
    let x: PyReadonlyArray1<'_, f64> = d.extract().map_err(|_| {
        input(
            "doppler",
            "expected 'shipped', 'none', False, a file path or a 1-D float array (one-way Hz)",
        )
    })?;
    let x = x.as_array().to_vec();
    positive("doppler_dt", dt)?;
    if x.len() < 2 {
        return Err(input("doppler", "expected at least 2 samples"));
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(input(
            &format!("doppler[{i}]"),
            format!("{} is not a finite number", x[i]),
        ));
    }
    Ok(DopplerArg::Samples(x, dt))
}

/// Reads a run directory written by the CLI (or `simulate(out=...)`).
// TODO(round 1): the library's reader (sim/output/read.rs, RunData::load) replaces this.
fn read_run(dir: &Path) -> armlock::Result<RunData> {
    let manifest = Manifest::read(&dir.join("manifest.json"))?;
    let file = dir.join("run.npz");
    let fname = file.display().to_string();
    let f = std::fs::File::open(&file).map_err(|e| armlock::Error::io(&file, e))?;
    let bad = |e: ndarray_npy::ReadNpzError| {
        armlock::Error::input(&fname, format!("not a readable .npz: {e}"))
    };
    let mut npz = ndarray_npy::NpzReader::new(f).map_err(bad)?;
    let mut get = |name: &str| -> armlock::Result<Vec<f64>> {
        let a: ndarray::Array1<f64> = npz.by_name(&format!("{name}.npy")).map_err(|e| {
            armlock::Error::input(
                format!("{fname}: {name}"),
                format!("expected a 1-D float64 array: {e}"),
            )
        })?;
        Ok(a.to_vec())
    };
    let t = get("t")?;
    let mut cols = Vec::new();
    for c in &manifest.channels {
        if c.name != "t" {
            cols.push((c.name.clone(), get(&c.name)?));
        }
    }
    Ok(RunData { t, cols, manifest })
}

/// Reads a run directory written by `armlock simulate` (`run.npz`, `manifest.json`) as a
/// dict (`t`, `channels`, `manifest`); the Python `armlock.Run.load` wraps it.
#[pyfunction]
pub fn load_run<'py>(py: Python<'py>, dir: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let r = py.detach(|| read_run(&dir)).py_err()?;
    run_dict(py, r)
}
