//! `armlock reproduce`: the paper end to end into a report folder.

use super::{AFTER_HELP, DESIGN_HELP, INPUTS, JSON_HELP, OPTIONS, OUTPUTS};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments.
#[derive(clap::Args, Debug)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    #[arg(long, value_name = "FILE|NAME", default_value = "grace-fo", help = DESIGN_HELP, help_heading = INPUTS)]
    pub design: String,
    /// Override a design key, validated like the file (repeatable): `--set stages.G0.k=6`.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = super::set_arg, help_heading = INPUTS)]
    pub set: Vec<(String, String)>,
    /// Output directory (created if missing): index.html, report.md, figures, summary.json,
    /// runs/.
    #[arg(long, value_name = "DIR", default_value = "armlock-report", help_heading = OUTPUTS)]
    pub out: PathBuf,
    #[arg(long, help = JSON_HELP, help_heading = OUTPUTS)]
    pub json: bool,
    /// Shortened runs (hifi 1 s and 50 s, econ 2 ks, fewer lock times) for a first look.
    #[arg(long, help_heading = OPTIONS)]
    pub quick: bool,
    /// A second report instead of the GRACE-FO paper's: `lisa-mdal` (the LISA white paper's
    /// MDAL loop; docs/lisa.md).
    #[arg(long, value_name = "NAME", help_heading = OPTIONS)]
    pub study: Option<String>,
}

/// Runs the reproduction.
pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(study) = &args.study {
        if study != "lisa-mdal" {
            return Err(armlock::Error::input(
                "--study",
                format!("unknown study {study:?}; expected lisa-mdal"),
            )
            .into());
        }
        let t0 = Instant::now();
        let tty = std::io::stderr().is_terminal();
        let progress = move |msg: &str| {
            if tty {
                eprintln!("[{:6.1} s] {msg}", t0.elapsed().as_secs_f64());
            }
        };
        let files = armlock::report::lisa::reproduce(&args.out, &progress)?;
        println!(
            "wrote {} ({} files) in {:.1} s",
            args.out.join("report.md").display(),
            files.len(),
            t0.elapsed().as_secs_f64()
        );
        return Ok(());
    }
    let opts = armlock::report::Options {
        out: args.out,
        quick: args.quick,
        design: args.design,
        overrides: args.set,
    };
    let t0 = Instant::now();
    let tty = std::io::stderr().is_terminal();
    let progress = move |msg: &str| {
        if tty {
            eprintln!("[{:6.1} s] {msg}", t0.elapsed().as_secs_f64());
        }
    };
    if tty {
        eprintln!(
            "reproducing Thorpe & McKenzie (2015){} into {} ...",
            if opts.quick { " (quick)" } else { "" },
            opts.out.display()
        );
    }
    let out = armlock::report::reproduce(&opts, &progress)?;
    if args.json {
        return super::print_json(&out.summary);
    }
    println!(
        "wrote {} ({} files) in {:.1} s",
        opts.out.join("index.html").display(),
        out.files.len(),
        out.wall_s
    );
    Ok(())
}
