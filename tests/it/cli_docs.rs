//! Issue 15 item 4: the options the docs and the README mention exist. Every
//! `armlock <command> ... --option` in docs/*.md and README.md (code blocks, with their
//! continuation lines, and inline code) must be an option of that command as its `--help`
//! lists it (hidden aliases, the old spellings, do not count), and every other `--option` in
//! them an option of some command or of a named other tool.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::Command;

fn help(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_armlock"))
        .args(args)
        .arg("--help")
        .output()
        .unwrap();
    assert!(o.status.success(), "{args:?} --help");
    String::from_utf8(o.stdout).unwrap()
}

/// The long options a help page defines (at the start of an option line, not in the prose).
fn defined(help: &str) -> BTreeSet<String> {
    help.lines()
        .filter_map(|l| {
            let l = l.trim_start();
            let l = l
                .strip_prefix('-')
                .filter(|r| !r.starts_with('-'))
                .map_or(l, |r| {
                    // `-h, --help`
                    r.get(1..).unwrap_or("").trim_start_matches(", ")
                });
            let name: String = l
                .strip_prefix("--")?
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '-')
                .collect();
            (!name.is_empty()).then(|| format!("--{name}"))
        })
        .collect()
}

/// Subcommand names listed under "Commands:" (without `help`).
fn subcommands(help: &str) -> Vec<String> {
    help.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        // A name at two spaces; wrapped descriptions are indented further.
        .filter(|l| !l[2..].starts_with(' '))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|n| *n != "help")
        .map(str::to_string)
        .collect()
}

/// Options per command path (`"asd"`, `"design show"`); `""` is the top level.
fn options() -> BTreeMap<String, BTreeSet<String>> {
    let top = help(&[]);
    let mut m = BTreeMap::new();
    m.insert(String::new(), defined(&top));
    for c in subcommands(&top) {
        let h = help(&[&c]);
        for s in subcommands(&h) {
            m.insert(format!("{c} {s}"), defined(&help(&[&c, &s])));
        }
        m.insert(c, defined(&h));
    }
    m
}

/// `--option` tokens in `s` (not part of a longer word such as `a--b`).
fn tokens(s: &str) -> Vec<String> {
    let b = s.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i + 2 < b.len() {
        let starts = b[i] == b'-'
            && b[i + 1] == b'-'
            && b[i + 2].is_ascii_lowercase()
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'-'));
        if starts {
            let mut j = i + 2;
            while j < b.len() && (b[j].is_ascii_alphanumeric() || b[j] == b'-') {
                j += 1;
            }
            out.push(s[i..j].to_string());
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

/// The command invocations in a Markdown text: `(command path, what follows it)`. Code
/// blocks join indented continuation lines and `\` line ends; inline code spans count too.
fn invocations(text: &str, cmds: &BTreeMap<String, BTreeSet<String>>) -> Vec<(String, String)> {
    let mut lines: Vec<String> = Vec::new();
    let mut in_code = false;
    for l in text.lines() {
        if l.trim_start().starts_with("```") {
            in_code = !in_code;
            lines.push(String::new());
            continue;
        }
        let cont = lines.last().is_some_and(|p| p.ends_with('\\'));
        if in_code && (cont || (l.starts_with(' ') && !l.trim().is_empty())) {
            if let Some(p) = lines.last_mut() {
                *p = format!("{} {}", p.trim_end_matches('\\'), l.trim());
                continue;
            }
        }
        if in_code {
            lines.push(l.to_string());
        } else {
            // Inline code spans: the odd pieces between backticks.
            lines.extend(l.split('`').skip(1).step_by(2).map(str::to_string));
        }
    }
    let mut out = Vec::new();
    for l in &lines {
        for (k, _) in l.match_indices("armlock ").chain(l.match_indices("-- ")) {
            let is_cargo = l[k..].starts_with("-- ");
            if is_cargo && !l[..k].contains("cargo run") {
                continue;
            }
            let rest = &l[k + if is_cargo { 3 } else { 8 }..];
            let mut words = rest.split_whitespace();
            let Some(c) = words.next() else { continue };
            if c.is_empty() || !cmds.contains_key(c) {
                continue;
            }
            let path = match words.next() {
                Some(s) if cmds.contains_key(&format!("{c} {s}")) => format!("{c} {s}"),
                _ => c.to_string(),
            };
            // The invocation ends at a pipe to another program, a redirection, a comment
            // or the next command.
            let end = [" | ", " && ", "; ", " # ", " > "]
                .iter()
                .filter_map(|e| rest.find(e))
                .min()
                .unwrap_or(rest.len());
            out.push((path, rest[..end].to_string()));
        }
    }
    out
}

/// Options of other programs the docs show (cargo, hyperfine, snakemake, pip).
const OTHER_TOOLS: &[&str] = &[
    "--release",
    "--bench",
    "--locked",
    "--path",
    "--example",
    "--all-targets",
    "--test",
    "--check",
    "--lib",
    "--runs",
    "--warmup",
    "--config",
    "--cores",
    "--workflow-profile",
    "--features",
    "--target",
    // the test harness's own (`cargo test ... -- --ignored --nocapture`)
    "--profile",
    "--ignored",
    "--nocapture",
    "--exact",
    "--test-threads",
    "--report-time",
    "--tests",
    "--no-run",
    "--timings",
    // divan's (`cargo bench ... -- --sample-count N`)
    "--sample-count",
    "--sample-size",
];

fn docs() -> Vec<(String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<_> = std::fs::read_dir(root.join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    files.push(root.join("README.md"));
    files.sort();
    files
        .iter()
        .map(|p| {
            let name = p.strip_prefix(root).unwrap().display().to_string();
            (name, std::fs::read_to_string(p).unwrap())
        })
        .collect()
}

/// docs/cli.md's table of old spellings (hidden aliases) is the one place they may appear.
fn without_alias_table(text: &str) -> String {
    let mut out = String::new();
    let mut skipping = false;
    for l in text.lines() {
        if l.contains("hidden aliases") {
            skipping = true;
        } else if skipping
            && !l.starts_with('|')
            && !l.trim().is_empty()
            && !l.starts_with("the help")
        {
            skipping = false;
        }
        if !(skipping && l.starts_with('|')) {
            out.push_str(l);
            out.push('\n');
        }
    }
    out
}

#[test]
fn every_option_the_docs_show_exists() {
    let cmds = options();
    assert!(cmds["asd"].contains("--skip") && cmds["asd"].contains("--sample-rate"));
    assert!(
        !cmds["asd"].contains("--rate"),
        "aliases are not in the help"
    );
    let all: BTreeSet<&String> = cmds.values().flatten().collect();
    let mut bad = Vec::new();
    let mut checked = 0;
    for (name, text) in docs() {
        let text = without_alias_table(&text);
        for (path, rest) in invocations(&text, &cmds) {
            for t in tokens(&rest) {
                checked += 1;
                if !cmds[&path].contains(&t) {
                    bad.push(format!(
                        "{name}: `armlock {path}` has no {t} (in `{}`)",
                        rest.trim()
                    ));
                }
            }
        }
        for t in tokens(&text) {
            if !all.contains(&t) && !OTHER_TOOLS.contains(&t.as_str()) {
                bad.push(format!("{name}: {t} is no option of any command"));
            }
        }
    }
    bad.sort();
    bad.dedup();
    assert!(bad.is_empty(), "{}", bad.join("\n"));
    assert!(
        checked > 50,
        "only {checked} options in invocations: is the parser broken?"
    );
}

#[test]
fn the_parser_finds_invocations_in_code_and_inline() {
    let mut cmds = BTreeMap::new();
    cmds.insert("asd".to_string(), BTreeSet::new());
    cmds.insert("design".to_string(), BTreeSet::new());
    cmds.insert("design show".to_string(), BTreeSet::new());
    let text = "Run `armlock asd x.npz --skip 5` or\n```\narmlock asd FILE [--rate HZ]\n    [--old]\narmlock design show --x | head --lines\ncargo run --release -- asd --y\n```\n";
    let inv = invocations(text, &cmds);
    let flat: Vec<(String, Vec<String>)> =
        inv.iter().map(|(p, r)| (p.clone(), tokens(r))).collect();
    assert_eq!(
        flat,
        [
            ("asd".to_string(), vec!["--skip".to_string()]),
            ("asd".to_string(), vec!["--rate".into(), "--old".into()]),
            ("design show".to_string(), vec!["--x".to_string()]),
            ("asd".to_string(), vec!["--y".to_string()]),
        ]
    );
    assert_eq!(tokens("a--b --c-d x"), ["--c-d"]);
}
