//! `armlock simulate`: run the high-fidelity or economized model and save its channels.
//!
//! Defaults follow the paper's runs: `hifi` 10 s saved at the full 100 kHz, `econ` 10 ks
//! saved at 10 Hz; any run longer than 10 s (or `econ`) is saved at 10 Hz unless
//! `--save-rate` says otherwise. Exit codes: 0 complete, 1 diverged or failed (what was
//! saved is kept), 2 bad input, 130 interrupted by Ctrl-C (what was saved is kept).

use anyhow::Context;
use armlock::design::Design;
use armlock::link::doppler::{load_doppler, shipped_doppler, ChainConfig};
use armlock::sim::output::{
    parse_seeds, run_ensemble, DesignInfo, DopplerInfo, Manifest, RunInfo, RunWriter, Saver,
    WriterOptions,
};
use armlock::sim::sink::Control;
use armlock::sim::{DopplerInput, Model, SimConfig, Simulation, Sources};
use armlock::Error;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Which model.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelArg {
    /// High fidelity: both spacecraft, two-way link, 100 kHz.
    Hifi,
    /// Economized: one round-trip arm model, 4 kHz.
    Econ,
}

/// A seed list (`--seeds`).
#[derive(Clone, Debug)]
pub struct SeedList(Vec<u64>);

/// Save rate: every sample or a rate in Hz.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SaveRate {
    Full,
    Hz(f64),
}

/// Arguments of `armlock simulate`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Exit codes: 0 complete, 1 diverged or failed (partial output kept), \
                        2 bad input, 130 interrupted (partial output kept)."
)]
pub struct Args {
    /// The model.
    #[arg(long, value_enum, default_value_t = ModelArg::Hifi)]
    pub model: ModelArg,
    /// Simulated time, s [default: 10 for hifi, 10000 for econ].
    #[arg(long, value_name = "S", value_parser = positive, allow_hyphen_values = true)]
    pub duration: Option<f64>,
    /// Noise seed.
    #[arg(long, default_value_t = 1, conflicts_with = "seeds")]
    pub seed: u64,
    /// An ensemble of seeds run in parallel: `A..B` (inclusive) or `A,B,C`, into
    /// OUT/seed-NNNN/ with OUT/ensemble.json.
    #[arg(long, value_name = "LIST", value_parser = seeds_arg)]
    pub seeds: Option<SeedList>,
    /// Rate of the saved samples, Hz, or `full` [default: full for hifi <= 10 s, else 10].
    #[arg(long, value_name = "HZ|full", value_parser = save_rate_arg, allow_hyphen_values = true)]
    pub save_rate: Option<SaveRate>,
    /// Also write run.csv.
    #[arg(long)]
    pub csv: bool,
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "armlock-sim")]
    pub out: PathBuf,
    /// Design file or preset name.
    #[arg(long, value_name = "FILE|NAME", default_value = "grace-fo")]
    pub design: String,
    /// Ranging data for the Doppler input (any format `armlock doppler` reads)
    /// [default: the shipped day].
    #[arg(long, value_name = "FILE", conflicts_with = "no_doppler")]
    pub doppler: Option<PathBuf>,
    /// Start time within the Doppler data, s.
    #[arg(long, value_name = "S", default_value_t = 0.0, value_parser = non_negative, allow_hyphen_values = true)]
    pub doppler_start: f64,
    /// No Doppler at all.
    #[arg(long)]
    pub no_doppler: bool,
    /// Switch off both lasers' free-running noise.
    #[arg(long)]
    pub no_laser_noise: bool,
    /// Switch off both phasemeters' shot noise.
    #[arg(long)]
    pub no_shot_noise: bool,
    /// Only the master laser's free-running noise.
    #[arg(long, conflicts_with_all = ["no_laser_noise", "no_shot_noise"])]
    pub master_noise_only: bool,
    /// Keep the master loop open for the whole run (controller off).
    #[arg(long)]
    pub open_loop: bool,
    /// Guard range on the lasers' frequency, Hz [default: the design's, 5 GHz].
    #[arg(long, value_name = "HZ", value_parser = positive, allow_hyphen_values = true)]
    pub guard: Option<f64>,
}

fn positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        _ => Err(format!("expected a positive number, got '{s}'")),
    }
}

fn non_negative(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        _ => Err(format!("expected a number >= 0, got '{s}'")),
    }
}

fn seeds_arg(s: &str) -> Result<SeedList, String> {
    parse_seeds(s).map(SeedList)
}

fn save_rate_arg(s: &str) -> Result<SaveRate, String> {
    if s.eq_ignore_ascii_case("full") {
        return Ok(SaveRate::Full);
    }
    positive(s)
        .map(SaveRate::Hz)
        .map_err(|_| format!("expected a rate in Hz or 'full', got '{s}'"))
}

/// Set by the first Ctrl-C; the models check it once per block.
static STOP: AtomicBool = AtomicBool::new(false);

fn install_ctrlc() {
    // A second Ctrl-C aborts hard (the column files in parts/ stay valid up to the last
    // checkpoint, the manifest says `running`).
    let _ = ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            eprintln!("\nsecond interrupt: aborting now");
            std::process::exit(130);
        }
        eprintln!("\ninterrupt: stopping and saving what was simulated (Ctrl-C again aborts)");
    });
}

/// Everything shared by the seeds of one invocation.
struct Plan {
    sim: Simulation,
    info: RunInfo,
    save_rate: Option<f64>,
    csv: bool,
}

/// Runs `armlock simulate`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let design = Design::load(&args.design)?;
    let model = match args.model {
        ModelArg::Hifi => Model::Hifi,
        ModelArg::Econ => Model::Econ,
    };
    let duration = args.duration.unwrap_or(match model {
        Model::Hifi => 10.0,
        Model::Econ => 10_000.0,
    });
    let mut cfg = SimConfig::from_design(&design, model, duration, args.seed)?;
    let mut options = Vec::new();
    if args.no_laser_noise {
        cfg.sources.master_laser = false;
        cfg.sources.repeater_laser = false;
        options.push("no_laser_noise".to_string());
    }
    if args.no_shot_noise {
        cfg.sources.master_shot = false;
        cfg.sources.repeater_shot = false;
        options.push("no_shot_noise".into());
    }
    if args.master_noise_only {
        cfg.sources = Sources::MASTER_LASER;
        options.push("master_noise_only".into());
    }
    if args.open_loop {
        cfg.lock_time_s = f64::INFINITY;
        options.push("open_loop".into());
    }
    if let Some(g) = args.guard {
        cfg.guard_hz = g;
    }
    let doppler_source = if args.no_doppler {
        cfg.doppler = DopplerInput::ZERO;
        "none".to_string()
    } else {
        let series = match args.doppler.as_deref() {
            Some(p) => load_doppler(p, &ChainConfig::default())?,
            None => shipped_doppler(&ChainConfig::default())?,
        };
        let source = series.source.clone();
        cfg.doppler = DopplerInput::Series {
            series: Arc::new(series),
            start_s: args.doppler_start,
        };
        source
    };
    let save_rate = match args.save_rate {
        Some(SaveRate::Full) => None,
        Some(SaveRate::Hz(r)) => Some(r),
        None if model == Model::Hifi && duration <= 10.0 => None,
        None => Some(10.0),
    };
    // Bad rates fail here, before anything runs or is written.
    Saver::new(cfg.fs, save_rate)?;
    let sim = Simulation::new(&cfg)?;
    match cfg.stability_warning() {
        Ok(Some(w)) => eprintln!("{w}"),
        Ok(None) => {}
        Err(e) => eprintln!("warning: could not judge the loop's stability: {e}"),
    }
    let info = RunInfo {
        command_line: std::env::args().collect(),
        design: DesignInfo::of(&design),
        model: model.name().to_string(),
        seed: args.seed,
        sample_rate_hz: cfg.fs,
        duration_requested_s: duration,
        doppler: DopplerInfo {
            source: doppler_source,
            start_s: if args.no_doppler {
                0.0
            } else {
                args.doppler_start
            },
        },
        lock_time_s: cfg.lock_time_s.is_finite().then_some(cfg.lock_time_s),
        guard_hz: Some(cfg.guard_hz),
        options,
    };
    let plan = Plan {
        sim,
        info,
        save_rate,
        csv: args.csv,
    };
    install_ctrlc();
    match &args.seeds {
        None => single(&plan, args.seed, &args.out),
        Some(SeedList(seeds)) => ensemble(&plan, seeds, &args.out),
    }
}

fn progress_bar(total: u64) -> Option<ProgressBar> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = ProgressBar::new(total);
    let style = ProgressStyle::with_template(
        "{bar:30} {percent:>3}% {human_pos}/{human_len} samples, {msg}, ETA {eta}",
    )
    .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style);
    bar.set_message("starting");
    Some(bar)
}

/// `12.3 s simulated, 4.56 M samples/s` (summed over an ensemble's seeds).
fn progress_message(done: u64, fs: f64, bar: &ProgressBar) -> String {
    let wall = bar.elapsed().as_secs_f64().max(1e-9);
    format!(
        "{:.1} s simulated, {:.2} M samples/s",
        done as f64 / fs,
        done as f64 / wall / 1e6
    )
}

/// Runs one seed into `dir` (the writer is created here, so each seed's output depends only
/// on its seed and the plan).
fn run_seed(plan: &Plan, seed: u64, dir: &Path, ctl: Control) -> armlock::Result<Manifest> {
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

fn single(plan: &Plan, seed: u64, out: &Path) -> anyhow::Result<()> {
    let fs = plan.info.sample_rate_hz;
    let bar = progress_bar(plan.sim.config().samples());
    let report = |done: u64| {
        if let Some(b) = &bar {
            b.set_position(done);
            b.set_message(progress_message(done, fs, b));
        }
    };
    let ctl = Control {
        stop: Some(&STOP),
        progress: Some(&report),
    };
    let m = run_seed(plan, seed, out, ctl)
        .with_context(|| format!("writing the run to {}", out.display()))?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    print_summary(&m, out);
    finish_status(&[(&m, out)])
}

fn ensemble(plan: &Plan, seeds: &[u64], out: &Path) -> anyhow::Result<()> {
    let per_seed = plan.sim.config().samples();
    let bar = progress_bar(per_seed * seeds.len() as u64);
    let total = AtomicU64::new(0);
    let fs = plan.info.sample_rate_hz;
    let started = Instant::now();
    let ens = run_ensemble(out, seeds, |seed, dir| {
        let last = AtomicU64::new(0);
        let report = |done: u64| {
            let prev = last.swap(done, Ordering::Relaxed);
            let t = total.fetch_add(done - prev, Ordering::Relaxed) + done - prev;
            if let Some(b) = &bar {
                b.set_position(t);
                b.set_message(progress_message(t, fs, b));
            }
        };
        let ctl = Control {
            stop: Some(&STOP),
            progress: Some(&report),
        };
        run_seed(plan, seed, dir, ctl)
    })?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let mut manifests = Vec::new();
    for r in &ens.runs {
        let dir = out.join(&r.dir);
        match Manifest::read(&dir.join("manifest.json")) {
            Ok(m) => manifests.push((m, dir)),
            Err(e) => eprintln!("seed {}: {} ({e})", r.seed, r.status),
        }
    }
    println!(
        "ensemble of {} seeds in {} ({:.2} s wall), listed in {}",
        seeds.len(),
        out.display(),
        started.elapsed().as_secs_f64(),
        out.join("ensemble.json").display()
    );
    for (m, dir) in &manifests {
        print_summary(m, dir);
    }
    let refs: Vec<(&Manifest, &Path)> = manifests.iter().map(|(m, d)| (m, d.as_path())).collect();
    if refs.len() < seeds.len() {
        anyhow::bail!(Error::failed(format!(
            "{} of {} seeds left no manifest",
            seeds.len() - refs.len(),
            seeds.len()
        )));
    }
    finish_status(&refs)
}

fn print_summary(m: &Manifest, dir: &Path) {
    let mut files = vec![format!(
        "run.npz ({} arrays x {} samples at {} Hz)",
        m.channels.len(),
        m.samples_saved,
        m.save_rate_hz
    )];
    if m.files.iter().any(|f| f == "run.csv") {
        files.push("run.csv".into());
    }
    files.push("manifest.json".into());
    println!(
        "{} model, design {}, seed {}: {} in {}",
        m.info.model,
        m.info.design.name,
        m.info.seed,
        files.join(", "),
        dir.display()
    );
    println!(
        "  simulated {} s ({} samples) in {:.3} s wall: {:.2} M samples/s, {:.0}x real time",
        m.duration_simulated_s,
        m.samples_simulated,
        m.wall_time_s,
        m.samples_per_second / 1e6,
        m.speed_vs_real_time
    );
    println!(
        "  master laser (saved samples): peak-to-peak {:.4} MHz, RMS {:.4} MHz",
        m.master.peak_to_peak_hz / 1e6,
        m.master.rms_hz / 1e6
    );
    println!("  status: {}", m.status);
}

/// Exit status of the runs: interrupted -> 130, diverged/failed -> error (exit 1).
fn finish_status(runs: &[(&Manifest, &Path)]) -> anyhow::Result<()> {
    if runs.iter().all(|(m, _)| m.completed) {
        return Ok(());
    }
    if STOP.load(Ordering::SeqCst) {
        eprintln!("interrupted: the output is partial (flagged in manifest.json)");
        std::process::exit(130);
    }
    let msgs: Vec<String> = runs
        .iter()
        .filter(|(m, _)| !m.completed)
        .map(|(m, dir)| {
            let what = m.status.strip_prefix("partial: ").unwrap_or(&m.status);
            let what = match what.strip_prefix("diverged") {
                Some(rest) => format!("loop diverged{rest}"),
                None => what.to_string(),
            };
            format!(
                "seed {}: {what}; kept the {} samples saved up to then in {}",
                m.info.seed,
                m.samples_saved,
                dir.display()
            )
        })
        .collect();
    Err(Error::failed(msgs.join("\n")).into())
}
