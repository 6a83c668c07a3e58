//! Command-line interface: one file per subcommand.

mod analyze;
mod asd;
mod compare;
mod design;
mod doppler;
mod reproduce;
mod simulate;
mod sweep;
mod tune;

use clap::{Parser, Subcommand};

/// Design and simulate arm-locking loops (GRACE-FO LRI, LISA-style links).
#[derive(Parser, Debug)]
#[command(name = "armlock", version, about, long_about = None, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Reproduce Thorpe & McKenzie (2015) end to end into a report (the main job).
    Reproduce(reproduce::Args),
    /// Exact-delay frequency-domain analysis: margins, stability, figures.
    Analyze(analyze::Args),
    /// List the built-in designs or print one as a file to start from.
    Design(design::Args),
    /// Closed-loop time-domain simulation (high-fidelity or economized model).
    Simulate(simulate::Args),
    /// The Doppler input from ranging data (the paper's chain).
    Doppler(doppler::Args),
    /// Amplitude spectral densities (Welch or LPSD) of saved series.
    Asd(asd::Args),
    /// Figures of merit over a grid of design values (`--vary KEY=a:b:n[:log]`); `merge`
    /// joins shards.
    Sweep(sweep::Args),
    /// Values of `--free` keys that meet `--requirements` and maximise `--objective`.
    Tune(tune::Args),
    /// Designs side by side: figures of merit with differences, overlay figures.
    Compare(compare::Args),
}

/// `--set KEY=VALUE` as a `(key, value)` pair (the value is read later, as TOML).
pub(crate) fn set_arg(s: &str) -> Result<(String, String), String> {
    armlock::design::parse_assignment(s).map_err(|e| e.to_string())
}

/// Runs the command line and returns the process exit code
/// (0 success, 1 a run that failed, 2 bad input).
pub fn main() -> i32 {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Reproduce(a) => reproduce::run(a),
        Command::Analyze(a) => analyze::run(a),
        Command::Design(a) => design::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Doppler(a) => doppler::run(a),
        Command::Asd(a) => asd::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Tune(a) => tune::run(a),
        Command::Compare(a) => compare::run(a),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e:#}");
            exit_code(&e)
        }
    }
}

/// Exit code for an error: bad input (2) if an [`armlock::Error`] in the chain says so.
fn exit_code(e: &anyhow::Error) -> i32 {
    e.chain()
        .find_map(|c| c.downcast_ref::<armlock::Error>())
        .map(|e| e.exit_code())
        .unwrap_or(1)
}
