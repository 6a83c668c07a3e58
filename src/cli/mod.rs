//! Command-line interface: one file per subcommand. The conventions every command keeps
//! (help sections, option names, default outputs, `--json`, exit codes) are in docs/cli.md.

mod analyze;
mod analyze_options;
mod asd;
mod compare;
mod completions;
mod design;
mod doppler;
mod judge;
mod reproduce;
mod simulate;
mod sweep;
mod tune;

use clap::{Arg, ArgAction, CommandFactory, FromArgMatches, Parser, Subcommand};

/// Help headings: every command groups its options under these, in this order.
pub(crate) const INPUTS: &str = "Inputs";
pub(crate) const OUTPUTS: &str = "Outputs";
pub(crate) const OPTIONS: &str = "Options";

/// The one wording of `--design` (every command that reads a design uses it).
pub(crate) const DESIGN_HELP: &str = "Design file or preset name; see `armlock design list`";

/// The one wording of `--json`.
pub(crate) const JSON_HELP: &str =
    "Print the summary as one JSON document on stdout (the summary file's content) instead of \
     the text summary";

/// Exit codes and where to read more, under every command's help.
pub(crate) const AFTER_HELP: &str = "Exit codes: 0 success, 1 a run that failed or diverged \
     (partial output kept), 2 bad input, 3 a requirement failed (analyze), 130 interrupted. \
     Conventions: docs/cli.md.";

/// Design and simulate arm-locking loops (GRACE-FO LRI, LISA-style links).
#[derive(Parser, Debug)]
#[command(
    name = "armlock",
    version,
    about,
    long_about = None,
    after_help = AFTER_HELP
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Reproduce Thorpe & McKenzie (2015) end to end into a report (the main job).
    Reproduce(reproduce::Args),
    /// Exact-delay frequency-domain analysis: stability verdict, margins, figures.
    Analyze(analyze::Args),
    /// List the built-in designs or print one as a file to start from.
    Design(design::Args),
    /// Closed-loop time-domain simulation (high-fidelity or economized model).
    Simulate(simulate::Args),
    /// The Doppler input from ranging data (the paper's chain).
    Doppler(doppler::Args),
    /// Amplitude spectral densities (Welch or LPSD) of saved series.
    Asd(asd::Args),
    /// Figures of merit over a grid of design values (and `sweep merge` for shards).
    Sweep(sweep::Args),
    /// Values of `--free` keys that meet `--requirements` and maximise `--objective`.
    Tune(tune::Args),
    /// Designs side by side: figures of merit with differences, overlay figures.
    Compare(compare::Args),
    /// Print a shell completion script to stdout.
    Completions(completions::Args),
    /// Print the man page (roff) to stdout.
    #[command(after_help = AFTER_HELP)]
    Man,
}

/// The command tree with the one help layout (what is parsed, completed and in the man page).
pub(crate) fn command() -> clap::Command {
    layout(Cli::command(), true)
}

/// Puts `-h/--help` of every subcommand under the last heading, "Options", after Inputs
/// and Outputs: clap's own help flag has no heading and would open the page with a second
/// "Options" section. (`-V/--version` is the top level's only.)
fn layout(cmd: clap::Command, top: bool) -> clap::Command {
    let mut cmd = if top {
        cmd
    } else {
        cmd.disable_help_flag(true).arg(
            Arg::new("help")
                .short('h')
                .long("help")
                .action(ArgAction::Help)
                .help("Print help")
                .help_heading(OPTIONS),
        )
    };
    let names: Vec<String> = cmd
        .get_subcommands()
        .map(|s| s.get_name().to_string())
        .collect();
    for n in names {
        cmd = cmd.mut_subcommand(n, |s| layout(s, false));
    }
    cmd
}

/// `--set KEY=VALUE` as a `(key, value)` pair (the value is read later, as TOML).
pub(crate) fn set_arg(s: &str) -> Result<(String, String), String> {
    armlock::design::parse_assignment(s).map_err(|e| e.to_string())
}

/// Runs the command line and returns the process exit code
/// (0 success, 1 a run that failed, 2 bad input, 3 a requirement failed; 130 after Ctrl-C is
/// exited directly).
pub fn main() -> i32 {
    restore_sigpipe();
    let cli = match Cli::from_arg_matches(&command().get_matches()) {
        Ok(c) => c,
        Err(e) => e.exit(),
    };
    let result = match cli.command {
        Command::Reproduce(a) => reproduce::run(a),
        Command::Analyze(a) => analyze::run(a),
        Command::Design(a) => design::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Doppler(a) => doppler::run(a),
        Command::Asd(a) => asd::run(a),
        Command::Completions(a) => completions::completions(a),
        Command::Man => completions::man(),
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

/// Rust ignores SIGPIPE, so printing into a closed pipe (`armlock analyze -v | head`) would
/// panic in `println!`; the default action ends the process quietly like other Unix tools.
fn restore_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called once at start-up, before any other thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// Exit code for an error: a failed requirement (3), bad input (2) if an [`armlock::Error`]
/// in the chain says so, else 1.
fn exit_code(e: &anyhow::Error) -> i32 {
    if e.downcast_ref::<judge::RequirementsFailed>().is_some() {
        return judge::REQUIREMENT_FAILED;
    }
    e.chain()
        .find_map(|c| c.downcast_ref::<armlock::Error>())
        .map(|e| e.exit_code())
        .unwrap_or(1)
}

/// Prints a JSON document on stdout (the `--json` convention: one document, pretty, newline).
pub(crate) fn print_json(v: &impl serde::Serialize) -> anyhow::Result<()> {
    println!("{}", serde_json::to_string_pretty(v)?);
    Ok(())
}
