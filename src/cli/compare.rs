//! `armlock compare A B [C ...]`: designs side by side.

use armlock::design::Design;
use armlock::study::compare::compare;
use armlock::study::metrics::MetricSettings;
use std::path::PathBuf;

/// Arguments of `armlock compare`.
#[derive(clap::Args, Debug)]
#[command(next_help_heading = super::OPTIONS, after_help = super::AFTER_HELP)]
pub struct Args {
    /// Designs (preset names or files); differences are to the first.
    #[arg(required = true, num_args = 2..)]
    designs: Vec<String>,
    /// Skip the Doppler pulling.
    #[arg(long)]
    no_doppler: bool,
    #[arg(long, help = super::JSON_HELP)]
    json: bool,
    /// Skip the figures.
    #[arg(long)]
    no_figures: bool,
    /// Output folder.
    #[arg(long, default_value = "armlock-compare")]
    out: PathBuf,
}

/// Runs `armlock compare ...`.
pub fn run(a: Args) -> anyhow::Result<()> {
    let designs = a
        .designs
        .iter()
        .map(|d| Design::load(d))
        .collect::<Result<Vec<_>, _>>()?;
    let s = if a.no_doppler {
        MetricSettings::without_pulling()
    } else {
        MetricSettings::with_shipped_day()?
    };
    let c = compare(&designs, &s)?;
    c.save(&a.out, !a.no_figures)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&c.to_json())?);
    } else {
        print!("{}", c.to_markdown());
        println!("wrote {}", a.out.display());
    }
    Ok(())
}
