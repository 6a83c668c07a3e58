//! `armlock simulate`: run the high-fidelity or economized model and save its channels.
//!
//! Defaults follow the paper's runs: `hifi` 10 s saved at the full 100 kHz, `econ` 10 ks
//! saved at 10 Hz; any run longer than 10 s (or `econ`) is saved at 10 Hz unless
//! `--save-rate` says otherwise. Exit codes: 0 complete, 1 diverged or failed (what was
//! saved is kept), 2 bad input, 130 interrupted by Ctrl-C (what was saved is kept).

use super::{AFTER_HELP, DESIGN_HELP, INPUTS, OPTIONS, OUTPUTS};
use anyhow::Context;
use armlock::run::{self, DopplerSource, SimulatePlan, SimulateRequest};
use armlock::sim::output::{parse_seeds, Manifest};
use armlock::sim::sink::Control;
use armlock::sim::Model;
use armlock::Error;
use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// `--model`: the registered models (`armlock::sim::MODELS`), each with its summary as its
/// help, so that a new model needs no change here.
fn model_arg() -> impl TypedValueParser<Value = Model> {
    PossibleValuesParser::new(
        armlock::sim::MODELS
            .iter()
            .map(|m| PossibleValue::new(m.name).help(m.summary)),
    )
    .try_map(|s| {
        armlock::sim::model_named(&s)
            .map(|e| e.model)
            .ok_or_else(|| format!("no model named '{s}'"))
    })
}

/// `--duration`'s help, with each registered model's default.
fn duration_help() -> String {
    let d: Vec<String> = armlock::sim::MODELS
        .iter()
        .map(|m| format!("{} {}", m.name, m.default_duration_s))
        .collect();
    format!("Simulated time, s [default: the model's: {}]", d.join(", "))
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
#[command(after_help = AFTER_HELP)]
pub struct Args {
    #[arg(long, value_name = "FILE|NAME", default_value = "grace-fo", help = DESIGN_HELP, help_heading = INPUTS)]
    pub design: String,
    /// Override a design key, validated like the file (repeatable): `--set stages.G0.k=6`.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = super::set_arg, help_heading = super::INPUTS)]
    pub set: Vec<(String, String)>,
    /// Ranging data for the Doppler input (any format `armlock doppler` reads)
    /// [default: the shipped day].
    #[arg(long, value_name = "FILE", conflicts_with = "no_doppler", help_heading = INPUTS)]
    pub doppler: Option<PathBuf>,
    /// Start time within the Doppler data, s.
    #[arg(long, value_name = "S", default_value_t = 0.0, value_parser = non_negative, allow_hyphen_values = true, help_heading = INPUTS)]
    pub doppler_start: f64,
    /// No Doppler at all.
    #[arg(long, help_heading = INPUTS)]
    pub no_doppler: bool,
    /// Output directory (created if missing): run.npz, manifest.json (with --seeds:
    /// OUT/seed-NNNN/ and OUT/ensemble.json).
    #[arg(long, value_name = "DIR", default_value = "armlock-simulate", help_heading = OUTPUTS)]
    pub out: PathBuf,
    /// Rate of the saved samples, Hz, or `full` [default: full for hifi <= 10 s, else 10].
    #[arg(long, value_name = "HZ|full", value_parser = save_rate_arg, allow_hyphen_values = true, help_heading = OUTPUTS)]
    pub save_rate: Option<SaveRate>,
    /// Also write run.csv.
    #[arg(long, help_heading = OUTPUTS)]
    pub csv: bool,
    /// Print the summary as one JSON document on stdout (manifest.json's content; with
    /// --seeds, ensemble.json's) instead of the text summary.
    #[arg(long, help_heading = OUTPUTS)]
    pub json: bool,
    /// The model.
    #[arg(long, value_parser = model_arg(), default_value = "hifi", help_heading = OPTIONS)]
    pub model: Model,
    // (its help lists each registered model's default)
    #[arg(long, value_name = "S", value_parser = positive, allow_hyphen_values = true, help = duration_help(), help_heading = OPTIONS)]
    pub duration: Option<f64>,
    /// Noise seed.
    #[arg(long, default_value_t = 1, conflicts_with = "seeds", help_heading = OPTIONS)]
    pub seed: u64,
    /// An ensemble of seeds run in parallel: `A..B` (inclusive) or `A,B,C`, into
    /// OUT/seed-NNNN/ with OUT/ensemble.json.
    #[arg(long, value_name = "LIST", value_parser = seeds_arg, help_heading = OPTIONS)]
    pub seeds: Option<SeedList>,
    /// Switch off both lasers' free-running noise.
    #[arg(long, help_heading = OPTIONS)]
    pub no_laser_noise: bool,
    /// Switch off both phasemeters' shot noise.
    #[arg(long, help_heading = OPTIONS)]
    pub no_shot_noise: bool,
    /// Only the master laser's free-running noise.
    #[arg(long, conflicts_with_all = ["no_laser_noise", "no_shot_noise"], help_heading = OPTIONS)]
    pub master_noise_only: bool,
    /// Keep the master loop open for the whole run (controller off).
    #[arg(long, help_heading = OPTIONS)]
    pub open_loop: bool,
    /// Guard range on the lasers' frequency, Hz [default: the design's, 5 GHz].
    #[arg(long, value_name = "HZ", value_parser = positive, allow_hyphen_values = true, help_heading = OPTIONS)]
    pub guard: Option<f64>,
    /// Replace a previous run in --out (only the files it lists) and allow outputs over
    /// the size limit.
    #[arg(long, help_heading = OUTPUTS)]
    pub force: bool,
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

/// Set by the first Ctrl-C, SIGTERM or SIGHUP; the models check it once per block.
static STOP: AtomicBool = AtomicBool::new(false);

fn install_ctrlc() {
    // The `termination` feature routes SIGTERM and SIGHUP here too, so `kill` or a closed
    // terminal also ends with a readable partial run flagged `interrupted`. A second
    // signal aborts hard (the column files in parts/ stay valid up to the last checkpoint,
    // the manifest says `running`).
    let _ = ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            eprintln!("\nsecond interrupt: aborting now");
            std::process::exit(130);
        }
        eprintln!("\ninterrupt: stopping and saving what was simulated (a second signal aborts)");
    });
}

/// The typed request of these arguments.
fn request(args: &Args) -> SimulateRequest {
    SimulateRequest {
        design: args.design.as_str().into(),
        overrides: args.set.clone(),
        model: args.model,
        duration_s: args.duration,
        seeds: match &args.seeds {
            None => run::Seeds::One(args.seed),
            Some(SeedList(v)) => run::Seeds::Ensemble(v.clone()),
        },
        doppler: match (&args.doppler, args.no_doppler) {
            (_, true) => DopplerSource::None,
            (Some(p), false) => DopplerSource::File(p.clone()),
            (None, false) => DopplerSource::Shipped,
        },
        doppler_start_s: args.doppler_start,
        no_laser_noise: args.no_laser_noise,
        no_shot_noise: args.no_shot_noise,
        master_noise_only: args.master_noise_only,
        open_loop: args.open_loop,
        guard_hz: args.guard,
        save_rate: match args.save_rate {
            None => run::SaveRate::Auto,
            Some(SaveRate::Full) => run::SaveRate::Full,
            Some(SaveRate::Hz(r)) => run::SaveRate::Hz(r),
        },
        csv: args.csv,
        out: args.out.clone(),
        force: args.force,
        command_line: std::env::args().collect(),
    }
}

/// Runs `armlock simulate`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let plan = run::plan(&request(&args))?;
    match plan.stability_warning() {
        Ok(Some(w)) => eprintln!("{w}"),
        Ok(None) => {}
        Err(e) => eprintln!("warning: could not judge the loop's stability: {e}"),
    }
    if matches!(args.save_rate, Some(SaveRate::Full)) {
        let gb = plan.estimated_bytes() / 1e9;
        eprintln!("--save-rate full: the output will be about {gb:.2} GB");
        if plan.estimated_bytes() > run::SIZE_WARN_BYTES {
            eprintln!("warning: more than 1 GB of output; a lower --save-rate keeps it small");
        }
    }
    install_ctrlc();
    match &args.seeds {
        None => single(&plan, args.seed, &args.out, args.json),
        Some(SeedList(seeds)) => ensemble(&plan, seeds, &args.out, args.json),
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

fn single(plan: &SimulatePlan, seed: u64, out: &Path, json: bool) -> anyhow::Result<()> {
    let fs = plan.sample_rate_hz();
    let bar = progress_bar(plan.samples_per_seed());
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
    let m = plan
        .run_seed(seed, out, ctl)
        .with_context(|| format!("writing the run to {}", out.display()))?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if json {
        super::print_json(&m)?;
    } else {
        print_summary(&m, out);
    }
    finish_status(&[(&m, out)])
}

fn ensemble(plan: &SimulatePlan, seeds: &[u64], out: &Path, json: bool) -> anyhow::Result<()> {
    let bar = progress_bar(plan.samples_per_seed() * seeds.len() as u64);
    let fs = plan.sample_rate_hz();
    let started = Instant::now();
    let report = |t: u64| {
        if let Some(b) = &bar {
            b.set_position(t);
            b.set_message(progress_message(t, fs, b));
        }
    };
    let ctl = Control {
        stop: Some(&STOP),
        progress: Some(&report),
    };
    let summary = plan.run(out, ctl)?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if json {
        if let Some(e) = &summary.ensemble {
            super::print_json(e)?;
        }
    }
    let mut manifests = Vec::new();
    for r in summary.runs {
        match r.manifest {
            Ok(m) => manifests.push((m, r.dir)),
            Err(e) => eprintln!("seed {}: {e}", r.seed),
        }
    }
    if !json {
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
