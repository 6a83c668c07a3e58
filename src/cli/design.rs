//! `armlock design`: list the built-in designs, or print one as a file to start from.

use armlock::design::overrides::renamed_text;
use armlock::design::{Design, PRESETS};
use armlock::Error;
use clap::Subcommand;
use std::path::PathBuf;

/// Arguments.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Names and one-line descriptions of the built-in designs.
    List,
    /// Print a preset's TOML text (a file to start from: `armlock design show grace-fo > my.toml`),
    /// or check a design file and print its parsed stages and expressions.
    Show {
        /// A preset name or a design file.
        design: String,
        /// Print the parsed design (stages, expressions, settings) even for a preset.
        #[arg(long)]
        parsed: bool,
    },
    /// Write a renamed copy of a preset or design file (comments kept), to edit as your own.
    New {
        /// The new design's name (letters, digits, `-`, `_`).
        name: String,
        /// The preset (or design file) to copy.
        #[arg(long, default_value = "grace-fo")]
        from: String,
        /// The new design's one-line description [default: "NAME, from PRESET"].
        #[arg(long)]
        description: Option<String>,
        /// Where to write it [default: NAME.toml]; `-` prints it.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Overwrite an existing file.
        #[arg(long)]
        force: bool,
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
        Cmd::New {
            name,
            from,
            description,
            out,
            force,
        } => new_design(&name, &from, description, out, force)?,
    }
    Ok(())
}

/// `design new`: the source's text with `name` and `description` replaced, checked to parse.
fn new_design(
    name: &str,
    from: &str,
    description: Option<String>,
    out: Option<PathBuf>,
    force: bool,
) -> anyhow::Result<()> {
    let ok = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if !ok {
        return Err(Error::input(
            format!("design new {name}"),
            "a design name uses letters, digits, `-` and `_` only",
        )
        .into());
    }
    if Design::preset(name).is_some() {
        return Err(Error::input(
            format!("design new {name}"),
            "that is a preset's name; choose another so outputs can tell them apart",
        )
        .into());
    }
    let src = Design::load(from)?;
    let description = description.unwrap_or_else(|| format!("{name}, from {}", src.name));
    let text = renamed_text(&src.source_text, name, &description);
    let out = out.unwrap_or_else(|| PathBuf::from(format!("{name}.toml")));
    // The copy must read back as the same system under its new name.
    let copy = Design::from_toml_str(&text, &out.display().to_string())?;
    debug_assert_eq!(copy.stages, src.stages);
    if out.as_os_str() == "-" {
        print!("{text}");
        return Ok(());
    }
    if out.exists() && !force {
        return Err(Error::input(
            out.display().to_string(),
            "exists; pass --force to overwrite it",
        )
        .into());
    }
    std::fs::write(&out, &text).map_err(|e| Error::io(&out, e))?;
    eprintln!(
        "wrote {} (design `{name}`, from {})",
        out.display(),
        src.origin
    );
    Ok(())
}
