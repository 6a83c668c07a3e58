//! `armlock completions SHELL` and `armlock man`: generated from the command tree, so they
//! never drift from the options.

use super::{AFTER_HELP, INPUTS};
use clap_complete::Shell;
use std::io::Write;

/// Arguments of `armlock completions`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = AFTER_HELP,
    after_long_help = "Install where the shell looks for completions, e.g.\n  \
        bash: armlock completions bash > ~/.local/share/bash-completion/completions/armlock\n  \
        zsh:  armlock completions zsh > ~/.zfunc/_armlock (with fpath+=~/.zfunc)\n  \
        fish: armlock completions fish > ~/.config/fish/completions/armlock.fish\n\n\
        Exit codes: 0 success, 2 bad input."
)]
pub struct Args {
    /// The shell to complete for.
    #[arg(value_enum, help_heading = INPUTS)]
    shell: Shell,
}

/// Writes the completion script for `args.shell` to stdout.
pub fn completions(args: Args) -> anyhow::Result<()> {
    let mut cmd = super::command();
    let mut out = std::io::stdout().lock();
    clap_complete::generate(args.shell, &mut cmd, "armlock", &mut out);
    out.flush()?;
    Ok(())
}

/// Writes the man page (roff): the top-level page with one section per subcommand.
pub fn man() -> anyhow::Result<()> {
    let cmd = super::command();
    let mut buf = Vec::new();
    clap_mangen::Man::new(cmd.clone()).render(&mut buf)?;
    // The top-level page lists the subcommands; append each one's options so that
    // `man armlock` documents every command in one page.
    for sub in cmd.get_subcommands().filter(|s| s.get_name() != "help") {
        render_sub(&mut buf, sub, "armlock")?;
    }
    let mut out = std::io::stdout().lock();
    out.write_all(&buf)?;
    out.flush()?;
    Ok(())
}

/// One subcommand (and its own subcommands) as a section of the page.
fn render_sub(buf: &mut Vec<u8>, sub: &clap::Command, parent: &str) -> std::io::Result<()> {
    let name = format!("{parent} {}", sub.get_name());
    let mut sub = sub.clone().bin_name(name.clone());
    sub.build();
    writeln!(buf, ".SH \"{}\"", name.to_uppercase())?;
    if let Some(a) = sub.get_about() {
        writeln!(buf, "{}", roff_text(&a.to_string()))?;
    }
    writeln!(buf, ".PP\n\\fB{name}\\fR [OPTIONS]")?;
    let man = clap_mangen::Man::new(sub.clone());
    let mut section = Vec::new();
    man.render_options_section(&mut section)?;
    // Demote the option headings (Inputs, Outputs, Options) under the command's section.
    let text = String::from_utf8_lossy(&section).replace("\n.SH ", "\n.SS ");
    let text = text
        .strip_prefix(".SH ")
        .map_or(text.to_string(), |t| format!(".SS {t}"));
    buf.extend_from_slice(text.as_bytes());
    for s in sub.get_subcommands().filter(|s| s.get_name() != "help") {
        render_sub(buf, s, &name)?;
    }
    Ok(())
}

/// Text safe as a roff line (no leading control characters).
fn roff_text(s: &str) -> String {
    let s = s.replace('\\', "\\\\");
    if s.starts_with('.') || s.starts_with('\'') {
        format!("\\&{s}")
    } else {
        s
    }
}
