//! `armlock sweep`: figures of merit over a grid of design values; `armlock sweep merge`:
//! shards back into one sweep.

use armlock::run::DesignSource;
use armlock::study::metrics::MetricSettings;
use armlock::study::time::TimeSettings;
use armlock::study::{Axis, Grid, Shard, SweepRequest};
use armlock::Error;
use clap::Subcommand;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;

/// Arguments of `armlock sweep`.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true, after_help = super::AFTER_HELP)]
pub struct Args {
    #[command(subcommand)]
    command: Option<Cmd>,
    #[command(flatten)]
    run: RunArgs,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Merge shard folders (`--shard I/N` runs) into one sweep: the same sweep.csv and
    /// sweep.json as one process would write.
    Merge {
        /// The shard folders.
        #[arg(required = true, help_heading = super::INPUTS)]
        dirs: Vec<PathBuf>,
        /// Output folder.
        #[arg(long, help_heading = super::OUTPUTS)]
        out: PathBuf,
        /// Skip the figures.
        #[arg(long, help_heading = super::OUTPUTS)]
        no_figures: bool,
        /// Print sweep.json (the merged rows) on stdout instead of the text summary.
        #[arg(long, help_heading = super::OUTPUTS)]
        json: bool,
    },
}

/// The sweep itself.
#[derive(clap::Args, Debug)]
struct RunArgs {
    #[arg(long, value_name = "FILE|NAME", default_value = "grace-fo", help = super::DESIGN_HELP, help_heading = super::INPUTS)]
    design: String,
    /// Override a design key before the sweep (repeatable): `--set stages.G0.k=6`.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = super::set_arg, help_heading = super::INPUTS)]
    set: Vec<(String, String)>,
    /// A varied key: `KEY=a:b:n` (linear) or `KEY=a:b:n:log` (repeatable; cartesian
    /// product, at most 100000 points in all).
    #[arg(long, value_name = "KEY=a:b:n[:log]", help_heading = super::INPUTS)]
    vary: Vec<String>,
    /// Skip the Doppler pulling (shipped day, Parseval).
    #[arg(long, help_heading = super::INPUTS)]
    no_doppler: bool,
    /// Output folder.
    #[arg(long, default_value = "armlock-sweep", help_heading = super::OUTPUTS)]
    out: PathBuf,
    /// Skip the figures (shards never draw them).
    #[arg(long, help_heading = super::OUTPUTS)]
    no_figures: bool,
    /// Print sweep.json (the design, the axes and every row) on stdout instead of the text
    /// summary.
    #[arg(long, help_heading = super::OUTPUTS)]
    json: bool,
    /// Band of the minimum suppression (and the locked ASD), Hz: `lo:hi`.
    #[arg(long, default_value = "1:10", help_heading = super::OPTIONS)]
    band: String,
    /// Also run every point in the time domain with this model.
    #[arg(long, value_name = "econ|hifi", value_parser = ["econ", "hifi"], help_heading = super::OPTIONS)]
    time_domain: Option<String>,
    /// Simulated time per time-domain run (s).
    #[arg(long, default_value_t = 300.0, requires = "time_domain", help_heading = super::OPTIONS)]
    duration: f64,
    /// Seeds of the time-domain runs: `A..B` or `A,B,C`.
    #[arg(long, default_value = "1", requires = "time_domain", help_heading = super::OPTIONS)]
    seeds: String,
    /// Compute only shard I of N (every N-th point from I, 0-based) into OUT.
    #[arg(long, value_name = "I/N", help_heading = super::OPTIONS)]
    shard: Option<String>,
}

fn band(s: &str) -> Result<(f64, f64), Error> {
    let bad = || {
        Error::input(
            format!("--band {s}"),
            "expected lo:hi in Hz with 0 < lo < hi",
        )
    };
    let (a, b) = s.split_once(':').ok_or_else(bad)?;
    let (a, b): (f64, f64) = (
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    );
    if !(a.is_finite() && b.is_finite() && a > 0.0 && a < b) {
        return Err(bad());
    }
    Ok((a, b))
}

fn bar(total: u64) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(total);
    if let Ok(st) =
        ProgressStyle::with_template("{bar:40} {pos}/{len} points [{elapsed_precise} < {eta}]")
    {
        b.set_style(st);
    }
    b
}

/// Runs `armlock sweep ...`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let command_line: Vec<String> = std::env::args().collect();
    if let Some(Cmd::Merge {
        dirs,
        out,
        no_figures,
        json,
    }) = args.command
    {
        let r = armlock::study::merge(&dirs)?;
        r.write(&out, &command_line)?;
        if !no_figures {
            armlock::study::figures::save(&r, &out)?;
        }
        if json {
            println!("{}", r.json()?);
            return Ok(());
        }
        println!(
            "merged {} shards ({} points) into {}",
            dirs.len(),
            r.rows.len(),
            out.display()
        );
        return Ok(());
    }
    let a = args.run;
    let axes = a
        .vary
        .iter()
        .map(|s| Axis::parse(s))
        .collect::<Result<Vec<_>, _>>()?;
    let grid = Grid::new(axes)?;
    let band = band(&a.band)?;
    let mut settings = if a.no_doppler {
        MetricSettings::without_pulling()
    } else {
        MetricSettings::with_shipped_day()?
    };
    settings.band = band;
    let time = match &a.time_domain {
        None => None,
        Some(m) => {
            if !(a.duration.is_finite() && a.duration > 0.0) {
                return Err(Error::input("--duration", "expected a time > 0 s").into());
            }
            let seeds = armlock::sim::output::parse_seeds(&a.seeds)
                .map_err(|e| Error::input(format!("--seeds {}", a.seeds), e))?;
            Some(TimeSettings {
                model: m.clone(),
                duration_s: a.duration,
                seeds,
                band,
            })
        }
    };
    let shard = a.shard.as_deref().map(Shard::parse).transpose()?;
    let req = SweepRequest {
        design: DesignSource::Spec(a.design.clone()),
        overrides: a.set.clone(),
        grid,
        settings,
        time,
        shard,
    };
    let n = shard.map_or(req.grid.len(), |s| s.points(req.grid.len()).len());
    let pb = bar(n as u64);
    let r = armlock::study::sweep(&req, &|done| pb.set_position(done))?;
    pb.finish_and_clear();
    r.write(&a.out, &command_line)?;
    if !a.no_figures && shard.is_none() {
        armlock::study::figures::save(&r, &a.out)?;
    }
    if a.json {
        println!("{}", r.json()?);
        return Ok(());
    }
    println!("{}", r.summary_text());
    println!("wrote {}", a.out.display());
    Ok(())
}
