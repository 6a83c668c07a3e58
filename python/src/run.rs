//! `simulate` and `load_run`: time-domain runs with their channels as numpy arrays.
//!
//! A run is set up by the library's run API ([`armlock::run::plan`], what `armlock
//! simulate` calls) and runs in a worker thread with the GIL released; the calling thread
//! wakes every 100 ms to check for Ctrl-C, and on one sets the run's stop flag, so the
//! models stop at their next block and what was simulated is kept.

use crate::design::design_arg;
use crate::errors::{input, to_pyobj, IntoPy, RunError};
use armlock::link::DopplerSeries;
use armlock::run::{DesignSource, DopplerSource, SaveRate, Seeds, SimulatePlan, SimulateRequest};
use armlock::sim::output::{
    status_of, ChannelInfo, Downsample, Manifest, MasterStats, RunInfo, Saver, UNITS,
};
use armlock::sim::sink::{ch, ColumnSink, Control, Frame, FrameSink, CHANNELS};
use armlock::sim::Model;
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

/// The Doppler argument as a library source: the shipped day, none, a file, or samples from
/// Python.
fn doppler_source(d: Option<&Bound<'_, PyAny>>, dt: f64) -> PyResult<DopplerSource> {
    let Some(d) = d else {
        return Ok(DopplerSource::Shipped);
    };
    if d.is_none() {
        return Ok(DopplerSource::Shipped);
    }
    if let Ok(b) = d.extract::<bool>() {
        return Ok(if b {
            DopplerSource::Shipped
        } else {
            DopplerSource::None
        });
    }
    if let Ok(s) = d.extract::<String>() {
        return Ok(match s.as_str() {
            "shipped" => DopplerSource::Shipped,
            "none" => DopplerSource::None,
            _ => DopplerSource::File(PathBuf::from(s)),
        });
    }
    if let Ok(p) = d.extract::<PathBuf>() {
        return Ok(DopplerSource::File(p));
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
    Ok(DopplerSource::Series(Arc::new(DopplerSeries {
        dt,
        one_way_hz: x,
        source: "numpy array".to_string(),
    })))
}

fn positive(name: &str, x: f64) -> PyResult<f64> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(input(name, format!("expected a positive number, got {x}")))
    }
}

/// A model by its registered name (`armlock::sim::MODELS`: a new model needs no change here).
fn model_arg(model: &str) -> PyResult<Model> {
    match armlock::sim::model_named(&model.to_ascii_lowercase()) {
        Some(m) => Ok(m.model),
        None => {
            let names: Vec<&str> = armlock::sim::MODELS.iter().map(|m| m.name).collect();
            Err(input(
                "model",
                format!("unknown model `{model}`: expected {}", names.join(" or ")),
            ))
        }
    }
}

fn save_rate_arg(v: Option<&Bound<'_, PyAny>>) -> PyResult<SaveRate> {
    let Some(v) = v else {
        return Ok(SaveRate::Auto);
    };
    if v.is_none() {
        return Ok(SaveRate::Auto);
    }
    match v.extract::<String>() {
        Ok(s) if s.eq_ignore_ascii_case("full") => Ok(SaveRate::Full),
        Ok(s) => Err(input(
            "save_rate",
            format!("expected a rate in Hz or 'full', got '{s}'"),
        )),
        Err(_) => Ok(SaveRate::Hz(positive("save_rate", v.extract::<f64>()?)?)),
    }
}

/// The library's in-memory run ([`SimulatePlan::run_in_memory`]'s saver and
/// [`ColumnSink`]) plus the two things a Python run needs that `MemoryRun` does not carry:
/// the time stamps `t` (the run writer's, so arrays match run.npz bit for bit) and the
/// number of samples simulated (for the manifest of a partial run).
// TODO(lead): with `t` and `samples_simulated` in `armlock::run::MemoryRun`, this sink
// goes and `plan.run_in_memory` is called directly.
struct Memory {
    saver: Saver,
    fs_in: f64,
    delay_s: f64,
    n_in: u64,
    t: Vec<f64>,
    columns: ColumnSink,
}

impl FrameSink for Memory {
    #[inline(always)]
    fn push(&mut self, frame: &Frame) -> armlock::Result<()> {
        let n = self.n_in;
        self.n_in = n + 1;
        match self.saver.push(frame) {
            Some(y) => {
                // The output after input sample n stands for the signal at n / fs - delay.
                self.t.push(n as f64 / self.fs_in - self.delay_s);
                self.columns.push(y)
            }
            None => Ok(()),
        }
    }
}

/// A finished run: its arrays and manifest.
struct RunArrays {
    t: Vec<f64>,
    cols: Vec<(String, Vec<f64>)>,
    manifest: Manifest,
}

/// The manifest's statistics of the saved master frequency.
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

/// Runs one seed of `plan` into memory, with a manifest as the writer's (no files).
fn run_memory(plan: &SimulatePlan, seed: u64, ctl: Control) -> armlock::Result<RunArrays> {
    let fs = plan.sample_rate_hz();
    let saver = Saver::new(fs, plan.save_rate_hz)?;
    let rate_out = saver.rate_out(fs);
    let delay_s = saver.delay_s();
    let expected = (plan.samples_per_seed() as f64 * rate_out / fs).ceil() as usize + 1;
    let mut sink = Memory {
        saver,
        fs_in: fs,
        delay_s,
        n_in: 0,
        t: Vec::with_capacity(expected),
        columns: ColumnSink::all(),
    };
    let started = Instant::now();
    let result = plan.sim.run(seed, &mut sink, ctl);
    let wall = started.elapsed().as_secs_f64();
    let (completed, status) = status_of(&result, plan.info.guard_hz);
    result?;
    let simulated = sink.n_in as f64 / fs;
    let per_wall = |x: f64| if wall > 0.0 { x / wall } else { 0.0 };
    // Only the channels the model has, as the CLI's run.npz (`plan.absent` lists the rest).
    let has = |i: &usize| !plan.absent.contains(i);
    let names = std::iter::once("t").chain((0..CHANNELS.len()).filter(has).map(|i| CHANNELS[i]));
    let units = std::iter::once("s").chain((0..UNITS.len()).filter(has).map(|i| UNITS[i]));
    let cols: Vec<(String, Vec<f64>)> = CHANNELS
        .iter()
        .map(|c| c.to_string())
        .zip(sink.columns.columns)
        .enumerate()
        .filter(|(i, _)| has(i))
        .map(|(_, c)| c)
        .collect();
    let manifest = Manifest {
        armlock_version: armlock_version(),
        samples_after_divergence: None,
        info: RunInfo {
            seed,
            ..plan.info.clone()
        },
        save_rate_hz: rate_out,
        decimator_delay_s: delay_s,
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
        master: master_stats(&cols[ch::MASTER].1),
        wall_time_s: wall,
        samples_per_second: per_wall(sink.n_in as f64),
        speed_vs_real_time: per_wall(simulated),
        completed,
        status,
    };
    Ok(RunArrays {
        t: sink.t,
        cols,
        manifest,
    })
}

/// The version the manifests carry: the library's (the binding is built and versioned with
/// the library it wraps, from the same workspace).
fn armlock_version() -> String {
    armlock::VERSION.to_string()
}

/// Where a call's runs go.
enum Work {
    /// Into memory.
    Memory,
    /// Into this folder, as the CLI writes them, then read back.
    Dir(PathBuf),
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

    /// Calls `f` with a control whose progress is already the sum over the seeds (the
    /// library's ensemble sums them).
    fn summed<R>(&self, f: impl FnOnce(Control) -> R) -> R {
        let report = |n: u64| self.done.store(n, Ordering::Relaxed);
        f(Control {
            stop: Some(&self.stop),
            progress: Some(&report),
        })
    }
}

/// Runs the plan's seeds (in parallel for an ensemble).
fn run_all(plan: &SimulatePlan, work: &Work, watch: &Watch) -> Vec<armlock::Result<RunArrays>> {
    match (work, &plan.seeds) {
        (Work::Memory, Seeds::One(seed)) => vec![watch.seed(|c| run_memory(plan, *seed, c))],
        (Work::Memory, Seeds::Ensemble(seeds)) => seeds
            .par_iter()
            .map(|&seed| watch.seed(|c| run_memory(plan, seed, c)))
            .collect(),
        (Work::Dir(out), Seeds::One(seed)) => {
            vec![watch
                .seed(|c| plan.run_seed(*seed, out, c))
                .and_then(|_| read_run(out))]
        }
        (Work::Dir(out), Seeds::Ensemble(seeds)) => {
            match watch.summed(|c| plan.run_ensemble(seeds, out, c)) {
                Ok(ens) => ens
                    .runs
                    .iter()
                    .map(|r| read_run(&out.join(&r.dir)))
                    .collect(),
                Err(e) => vec![Err(e)],
            }
        }
    }
}

/// Runs `work` in a worker thread with the GIL released, checking for Ctrl-C (and calling
/// `progress(done, total)`, if given) every [`SIGNAL_POLL`]; returns the results and the
/// interrupt, if there was one.
fn run_watched(
    py: Python<'_>,
    plan: &SimulatePlan,
    work: &Work,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<(Vec<armlock::Result<RunArrays>>, Option<PyErr>)> {
    let watch = Watch::default();
    let total = plan.samples_per_seed() * plan.seeds.list().len() as u64;
    let mut interrupt = None;
    let mut callback_error = None;
    let results = std::thread::scope(|s| {
        let (tx, rx) = std::sync::mpsc::channel::<()>();
        let watch = &watch;
        let worker = s.spawn(move || {
            let out = run_all(plan, work, watch);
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

fn run_dict<'py>(py: Python<'py>, r: RunArrays) -> PyResult<Bound<'py, PyDict>> {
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

/// Simulates `design` as `armlock simulate` does (the library's [`SimulateRequest`] and
/// [`plan`](armlock::run::plan)); returns a dict per seed (`t`, `channels`, `manifest`), a
/// list of them when `seeds` is given (run in parallel). With `out`, the runs are written
/// there exactly as the CLI writes them (run.npz, manifest.json) and read back. The Python
/// `armlock.simulate` wraps this.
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
    // Argument checks with the CLI's wording (clap checks these on the command line).
    if let Some(d) = duration {
        positive("duration", d)?;
    }
    if let Some(g) = guard {
        positive("guard", g)?;
    }
    if master_noise_only && !(laser_noise && shot_noise) {
        return Err(input(
            "master_noise_only",
            "cannot be combined with laser_noise=False or shot_noise=False",
        ));
    }
    let ensemble = seeds.is_some();
    let req = SimulateRequest {
        force: false,
        design: DesignSource::Given(Box::new(design_arg(design)?)),
        overrides: Vec::new(),
        model: model_arg(model)?,
        duration_s: duration,
        seeds: match seeds {
            Some(v) => Seeds::Ensemble(v),
            None => Seeds::One(seed),
        },
        doppler: doppler_source(doppler, doppler_dt)?,
        doppler_start_s: doppler_start,
        no_laser_noise: !laser_noise,
        no_shot_noise: !shot_noise,
        master_noise_only,
        open_loop,
        guard_hz: guard,
        save_rate: save_rate_arg(save_rate)?,
        csv,
        out: out.clone().unwrap_or_default(),
        command_line: vec!["python".into(), "armlock.simulate".into()],
    };
    let plan = py.detach(|| armlock::run::plan(&req)).py_err()?;
    let warning = match plan.stability_warning() {
        Ok(w) => w,
        Err(e) => Some(format!("could not judge the loop's stability: {e}")),
    };
    if let Some(w) = warning {
        let warnings = py.import("warnings")?;
        let category = py.get_type::<pyo3::exceptions::PyRuntimeWarning>();
        warnings.call_method1("warn", (w, category, 2))?;
    }
    let work = match out {
        Some(dir) => Work::Dir(dir),
        None => Work::Memory,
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
        let err = PyKeyboardInterrupt::new_err(
            "interrupted: the run stopped early; what was simulated is in this exception's `run`",
        );
        drop(e);
        err.value(py).setattr("run", value)?;
        return Err(err);
    }
    Ok(value)
}

/// Reads a run directory written by the CLI (or `simulate(out=...)`) with the library's
/// reader: every array the manifest lists, `t` first.
fn read_run(dir: &Path) -> armlock::Result<RunArrays> {
    let mut r = armlock::sim::output::RunData::load(dir)?;
    let t = r.channel("t")?;
    let names: Vec<String> = r
        .manifest
        .channels
        .iter()
        .filter(|c| c.name != "t")
        .map(|c| c.name.clone())
        .collect();
    let mut cols = Vec::with_capacity(names.len());
    for n in names {
        let x = r.channel(&n)?;
        cols.push((n, x));
    }
    Ok(RunArrays {
        t,
        cols,
        manifest: r.manifest,
    })
}

/// Reads a run directory written by `armlock simulate` (`run.npz`, `manifest.json`) as a
/// dict (`t`, `channels`, `manifest`); the Python `armlock.Run.load` wraps it.
#[pyfunction]
pub fn load_run<'py>(py: Python<'py>, dir: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let r = py.detach(|| read_run(&dir)).py_err()?;
    run_dict(py, r)
}
