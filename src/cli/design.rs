//! `armlock design`: list the built-in designs, or print one as a file to start from.

use super::{AFTER_HELP, DESIGN_HELP, INPUTS, OPTIONS};
use armlock::design::{Design, PRESETS};
use clap::Subcommand;

/// Arguments.
#[derive(clap::Args, Debug)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Names and one-line descriptions of the built-in designs.
    #[command(after_help = AFTER_HELP)]
    List,
    /// Print a preset's TOML text (a file to start from: `armlock design show grace-fo > my.toml`),
    /// or check a design file and print its parsed stages and expressions.
    #[command(after_help = AFTER_HELP)]
    Show {
        #[arg(value_name = "FILE|NAME", help = DESIGN_HELP, help_heading = INPUTS)]
        design: String,
        /// Print the parsed design (stages, expressions, settings) even for a preset.
        #[arg(long, help_heading = OPTIONS)]
        parsed: bool,
    },
}

/// Runs `armlock design ...`.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        Cmd::List => {
            let width = PRESETS.iter().map(|(n, _)| n.len()).max().unwrap_or(0);
            for (name, _) in PRESETS {
                let d = Design::preset(name).expect("presets parse");
                println!("{name:width$}  {}", d.description);
            }
        }
        Cmd::Show { design, parsed } => {
            if !parsed {
                if let Some((_, text)) = PRESETS.iter().find(|(n, _)| *n == design) {
                    print!("{text}");
                    return Ok(());
                }
            }
            let d = Design::load(&design)?;
            print!("{}", d.summary());
        }
    }
    Ok(())
}
