//! `armlock reproduce`: the paper end to end into a report folder.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Output folder (created): index.html, report.md, figures, summary.json, runs/.
    #[arg(long, default_value = "armlock-report")]
    pub out: PathBuf,
    /// Shortened runs (hifi 1 s and 50 s, econ 2 ks, fewer lock times) for a first look.
    #[arg(long)]
    pub quick: bool,
    /// The design under study: a preset name or a design file.
    #[arg(long, default_value = "grace-fo")]
    pub design: String,
    /// Override a design key, validated like the file (repeatable): `--set stages.G0.k=6`.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = super::set_arg)]
    pub set: Vec<(String, String)>,
}

/// Runs the reproduction.
pub fn run(args: Args) -> anyhow::Result<()> {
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
    println!(
        "wrote {} ({} files) in {:.1} s",
        opts.out.join("index.html").display(),
        out.files.len(),
        out.wall_s
    );
    Ok(())
}
