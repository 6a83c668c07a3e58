//! The command line's conventions (docs/cli.md): one help layout, old option spellings still
//! accepted, `--json` documents equal to the summary files, analyze's brief summary, and the
//! generated completions and man page.

use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

fn armlock(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_armlock"))
        .args(args)
        .output()
        .unwrap()
}

/// `armlock ARGS` in `dir`, which must succeed: stdout.
fn ok_in(dir: &Path, args: &[&str]) -> String {
    let o = crate::common::cli::succeed(
        crate::common::cli::armlock().current_dir(dir).args(args),
        args,
    );
    String::from_utf8(o.stdout).unwrap()
}

fn stdout(args: &[&str]) -> String {
    ok_in(Path::new("."), args)
}

fn json_file(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// The top level's command names, from its help (so a new command is checked too).
fn commands() -> Vec<String> {
    let help = stdout(&["--help"]);
    help.lines()
        .skip_while(|l| *l != "Commands:")
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .filter(|n| n != "help")
        .collect()
}

/// Section headings of a help page (`Inputs:`, ...), in order.
fn headings(help: &str) -> Vec<String> {
    help.lines()
        .filter(|l| {
            l.ends_with(':')
                && !l.starts_with(' ')
                && !l.starts_with("Usage")
                && l.chars().next().is_some_and(|c| c.is_ascii_uppercase())
        })
        .map(|l| l.trim_end_matches(':').to_string())
        .collect()
}

/// Every command (and `design`'s subcommands) has its sections in the one order, options
/// last; commands that write files have all three, and those that make a summary `--json`.
#[test]
fn every_help_has_the_same_sections() {
    let cmds = commands();
    for c in [
        "reproduce",
        "analyze",
        "design",
        "simulate",
        "doppler",
        "asd",
        "man",
    ] {
        assert!(cmds.iter().any(|n| n == c), "{c} missing from {cmds:?}");
    }
    let mut pages: Vec<Vec<String>> = cmds.iter().map(|c| vec![c.clone()]).collect();
    pages.push(vec!["design".into(), "list".into()]);
    pages.push(vec!["design".into(), "show".into()]);
    let order = ["Commands", "Inputs", "Outputs", "Options"];
    for page in &pages {
        for flag in ["-h", "--help"] {
            let mut args: Vec<&str> = page.iter().map(String::as_str).collect();
            args.push(flag);
            let help = stdout(&args);
            let h = headings(&help);
            let pos: Vec<usize> = h
                .iter()
                .map(|x| {
                    order
                        .iter()
                        .position(|o| o == x)
                        .unwrap_or_else(|| panic!("{args:?}: unexpected section {x}:\n{help}"))
                })
                .collect();
            assert!(
                pos.windows(2).all(|w| w[0] < w[1]),
                "{args:?}: sections {h:?} out of order or repeated"
            );
            assert_eq!(h.last().map(String::as_str), Some("Options"), "{args:?}");
            assert!(help.contains("-h, --help"), "{args:?}");
            if help.contains("--out <DIR>") {
                assert_eq!(h, ["Inputs", "Outputs", "Options"], "{args:?}");
                assert!(help.contains("--json"), "{args:?}: writes files, no --json");
                // One default-output convention: armlock-<command>/, never the current
                // directory; `reproduce` writes its product, the report.
                let want = match page[0].as_str() {
                    "reproduce" => "[default: armlock-report]".to_string(),
                    c => format!("[default: armlock-{c}]"),
                };
                let flat = help.split_whitespace().collect::<Vec<_>>().join(" ");
                assert!(flat.contains(&want), "{args:?}: expected {want}:\n{help}");
            }
            // The long form puts the description on the next line.
            let lines: Vec<&str> = help.lines().collect();
            if let Some(i) = lines
                .iter()
                .position(|l| l.contains("--design <FILE|NAME>"))
            {
                let l = format!("{} {}", lines[i], lines.get(i + 1).unwrap_or(&""));
                assert!(
                    l.contains("Design file or preset name; see `armlock design list`"),
                    "{args:?}: {l}"
                );
            }
            assert!(help.contains("Exit codes: 0 success"), "{args:?}");
        }
    }
}

/// The spellings the options had before (hidden now) still work and mean the same.
#[test]
fn old_option_names_still_work() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // asd --rate == --sample-rate; plain text without a manifest needs one of them.
    let x: String = (0..4096)
        .map(|i| format!("{}\n", ((i * 7919) % 101) as f64 - 50.0))
        .collect();
    std::fs::write(d.join("x.txt"), x).unwrap();
    ok_in(d, &["asd", "x.txt", "--rate", "20", "--out", "old"]);
    ok_in(d, &["asd", "x.txt", "--sample-rate", "20", "--out", "new"]);
    let csv = |p: &str| std::fs::read_to_string(d.join(p).join("asd.csv")).unwrap();
    assert_eq!(csv("old"), csv("new"));
    // doppler --rate-hz/--wavelength-nm/--fir-cutoff-hz == the new names: same summary.
    let a = ok_in(
        d,
        &[
            "doppler",
            "--rate-hz",
            "5",
            "--wavelength-nm",
            "1000",
            "--fir-cutoff-hz",
            "0.2",
            "--json",
            "--out",
            "d_old",
        ],
    );
    let b = ok_in(
        d,
        &[
            "doppler",
            "--sample-rate",
            "5",
            "--wavelength",
            "1000",
            "--fir-cutoff",
            "0.2",
            "--json",
            "--out",
            "d_new",
        ],
    );
    let (a, b): (Value, Value) = (
        serde_json::from_str(&a).unwrap(),
        serde_json::from_str(&b).unwrap(),
    );
    assert_eq!(a, b);
    // The settings took effect (not the defaults 10 Hz, 1064 nm, 0.3 Hz).
    assert_eq!(a["config"]["rate_hz"], 5.0);
    assert_eq!(a["fir"]["cutoff_hz"], 0.2);
    assert!((a["config"]["wavelength_m"].as_f64().unwrap() - 1e-6).abs() < 1e-15);
    // asd --method is case-insensitive as before the value enum.
    ok_in(
        d,
        &[
            "asd", "x.txt", "--rate", "20", "--method", "Welch", "--out", "w",
        ],
    );
    // Hidden: the help shows one name per option.
    let help = stdout(&["doppler", "--help"]) + &stdout(&["asd", "--help"]);
    for old in ["--rate ", "--rate-hz", "--wavelength-nm", "--fir-cutoff-hz"] {
        assert!(!help.contains(old), "{old} shown in help");
    }
    // asd's default output directory is armlock-asd/ (it was the current directory).
    ok_in(d, &["asd", "x.txt", "--rate", "20"]);
    assert!(d.join("armlock-asd/asd.csv").is_file());
    assert!(!d.join("asd.csv").exists());
}

/// `--json` prints one JSON document: the summary file's content, nothing else on stdout.
#[test]
fn json_on_stdout_equals_the_summary_file() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let parse = |s: &str| -> Value {
        serde_json::from_str(s).unwrap_or_else(|e| panic!("not one JSON document ({e}):\n{s}"))
    };
    let an = parse(&ok_in(
        d,
        &["analyze", "--no-doppler", "--json", "--out", "an"],
    ));
    assert_eq!(an, json_file(&d.join("an/summary.json")));
    let sim = parse(&ok_in(
        d,
        &[
            "simulate",
            "--model",
            "econ",
            "--duration",
            "4",
            "--no-doppler",
            "--json",
            "--out",
            "sim",
        ],
    ));
    assert_eq!(sim, json_file(&d.join("sim/manifest.json")));
    // 4 s at the default 10 Hz save rate.
    assert_eq!(sim["samples_saved"].as_u64(), Some(40));
    let ens = parse(&ok_in(
        d,
        &[
            "simulate",
            "--model",
            "econ",
            "--duration",
            "2",
            "--no-doppler",
            "--seeds",
            "1..2",
            "--json",
            "--out",
            "ens",
        ],
    ));
    assert_eq!(ens, json_file(&d.join("ens/ensemble.json")));
    assert_eq!(ens["seeds"], serde_json::json!([1, 2]));
    let x: String = (0..2048)
        .map(|i| format!("{}\n", (i % 17) as f64))
        .collect();
    std::fs::write(d.join("x.txt"), x).unwrap();
    let asd = parse(&ok_in(
        d,
        &[
            "asd",
            "x.txt",
            "--sample-rate",
            "4",
            "--json",
            "--out",
            "asd",
        ],
    ));
    assert_eq!(asd, json_file(&d.join("asd/asd.json")));
    assert_eq!(asd["traces"][0]["samples"], 2048);
    let dop = parse(&ok_in(d, &["doppler", "--json", "--out", "dop"]));
    assert_eq!(dop, json_file(&d.join("dop/summary.json")));
    // `reproduce --quick --json`, shared with other tests (common/shared.rs).
    let rep_run = crate::common::shared::reproduced();
    let rep = parse(&rep_run.stdout);
    assert_eq!(rep, json_file(&rep_run.dir.join("summary.json")));
}

/// A frequency as printed (`29.54 mHz`) in Hz.
fn parse_hz(s: &str) -> f64 {
    let mut it = s.split_whitespace();
    let v: f64 = it.next().unwrap().parse().unwrap();
    let scale = match it.next().unwrap().trim_end_matches(',') {
        "uHz" => 1e-6,
        "mHz" => 1e-3,
        "Hz" => 1.0,
        "kHz" => 1e3,
        u => panic!("unit {u}"),
    };
    v * scale
}

/// The printed value after `key` on its line, as a frequency.
fn printed_hz(text: &str, key: &str) -> f64 {
    let l = text
        .lines()
        .find(|l| l.trim_start().starts_with(key))
        .unwrap();
    parse_hz(l.trim_start()[key.len()..].trim())
}

/// analyze leads with the verdict, is short, uses words rather than field names, and its
/// numbers are summary.json's; --verbose lists every crossing.
#[test]
fn analyze_brief_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    for (design, stable) in [("grace-fo", true), ("table2", false)] {
        // The shared run (common/shared.rs): `analyze` for grace-fo, `--design table2`.
        let run = crate::common::shared::analyzed(design);
        let (text, json) = (&run.stdout, crate::common::shared::summary(run));
        let lines: Vec<&str> = text.lines().collect();
        assert!(
            lines.len() <= 25,
            "{design}: {} lines:\n{text}",
            lines.len()
        );
        let verdict = lines[..3]
            .iter()
            .find(|l| l.starts_with("verdict: "))
            .unwrap_or_else(|| panic!("{design}: no verdict in the first lines:\n{text}"));
        assert_eq!(json["delayed"]["nyquist"]["stable"], stable);
        let n = json["delayed"]["nyquist"]["encirclements"]
            .as_i64()
            .unwrap();
        let want = if stable {
            "verdict: STABLE"
        } else {
            "verdict: UNSTABLE"
        };
        assert!(verdict.starts_with(want), "{verdict}");
        assert!(
            verdict.contains(&format!("Nyquist: {n} encirclements")),
            "{verdict}"
        );
        for internal in [
            "repeater_residual",
            "wrap-around",
            "[delayed]",
            "master_shot",
        ] {
            assert!(
                !text.contains(internal),
                "{design}: `{internal}` in:\n{text}"
            );
        }
        // The margins agree with summary.json to the 4 printed digits.
        let m = &json["delayed"]["margins"];
        for (key, field) in [
            ("lower unity-gain frequency", "lower_ugf"),
            ("upper unity-gain frequency", "upper_ugf"),
        ] {
            let got = printed_hz(text, key);
            let want = m[field]["f"].as_f64().unwrap();
            assert!((got / want - 1.0).abs() < 1e-3, "{key}: {got} vs {want}");
        }
        let crossings = m["crossings"].as_array().unwrap().len();
        assert!(crossings > 2, "{design}: {crossings} crossings");
        // The crossings, margins and budget do not depend on the Doppler (only the pulling
        // estimates and the budget's Doppler term do, which are not checked here), so the
        // verbose run skips it: a third of the CPU.
        let v = ok_in(
            d,
            &[
                "analyze",
                "--design",
                design,
                "--verbose",
                "--no-doppler",
                "--out",
                "v",
            ],
        );
        let listed = v
            .lines()
            .filter(|l| {
                let w = l.trim_start();
                w.starts_with("rising ") || w.starts_with("falling ")
            })
            .count();
        let econ = json["econ"]["margins"]["crossings"]
            .as_array()
            .map_or(0, |a| a.len());
        assert_eq!(listed, crossings + econ, "{design}:\n{v}");
        assert!(v.contains("repeater residual noise"), "{v}");
        assert!(!v.contains("repeater_residual"), "{v}");
    }
}

/// `armlock completions SHELL` and `armlock man` print what a shell and man need.
#[test]
fn completions_and_man_page() {
    let bash = stdout(&["completions", "bash"]);
    assert!(
        bash.contains("simulate") && bash.contains("--save-rate"),
        "{bash}"
    );
    assert!(bash.contains("complete") && bash.contains("armlock"));
    for shell in ["zsh", "fish", "elvish", "powershell"] {
        let s = stdout(&["completions", shell]);
        // fish spells long options `-l sample-rate`.
        assert!(
            s.contains("simulate") && s.contains("sample-rate"),
            "{shell}"
        );
    }
    let bad = armlock(&["completions", "tcsh"]);
    assert_eq!(bad.status.code(), Some(2));
    let man = stdout(&["man"]);
    assert!(man.starts_with(".ie") || man.starts_with(".TH"), "not roff");
    assert!(man.contains(".TH armlock"));
    for c in commands() {
        let section = format!(".SH \"ARMLOCK {}\"", c.to_uppercase());
        assert!(man.contains(&section), "man page lacks {section}");
    }
    for opt in ["\\-\\-sample\\-rate", "\\-\\-save\\-rate", "\\-\\-verbose"] {
        assert!(man.contains(opt), "man page lacks {opt}");
    }
}

/// `analyze --requirements FILE`: the verdicts follow from the measured values, are listed
/// in the text after the margins and appended to summary.json, whose other bytes stay as
/// they are without requirements; a file without a table is bad input.
#[test]
fn analyze_judges_requirements() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    ok_in(d, &["analyze", "--no-doppler", "--out", "plain"]);
    let plain_text = std::fs::read_to_string(d.join("plain/summary.json")).unwrap();
    let plain: Value = serde_json::from_str(&plain_text).unwrap();
    let m = &plain["delayed"]["margins"];
    let pm = m["min_phase_margin"]["phase_margin_deg"].as_f64().unwrap();
    let amp = m["peak_noise_enhancement"]["value"].as_f64().unwrap();
    // 1 % past each measured value: the phase margin fails, the amplification passes.
    std::fs::write(
        d.join("req.toml"),
        format!(
            "[requirements]\nmin_phase_margin_deg = {}\nmax_noise_amplification = {}\n",
            pm * 1.01,
            amp * 1.01
        ),
    )
    .unwrap();
    // A requirement fails: everything is printed and written, and the exit code is 3.
    let failing = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_armlock"))
            .current_dir(d)
            .args(args)
            .output()
            .unwrap();
        assert_eq!(
            o.status.code(),
            Some(3),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let e = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(
            e.contains("1 of 2 requirements failed: min_phase_margin_deg"),
            "{e}"
        );
        String::from_utf8(o.stdout).unwrap()
    };
    let text = failing(&[
        "analyze",
        "--no-doppler",
        "--requirements",
        "req.toml",
        "--out",
        "req",
    ]);
    let with_text = std::fs::read_to_string(d.join("req/summary.json")).unwrap();
    let body = plain_text.trim_end().strip_suffix('}').unwrap().trim_end();
    assert!(
        with_text.starts_with(body),
        "summary.json changed beyond the new member"
    );
    let with: Value = serde_json::from_str(&with_text).unwrap();
    let v = with["requirements"].as_array().unwrap();
    assert_eq!(v.len(), 2);
    let find = |n: &str| v.iter().find(|x| x["name"] == n).unwrap();
    let p = find("min_phase_margin_deg");
    assert_eq!(p["pass"], false);
    assert!((p["margin"].as_f64().unwrap() - 1.0 / 1.01).abs() < 1e-9);
    let a = find("max_noise_amplification");
    assert_eq!(a["pass"], true);
    assert!((a["margin"].as_f64().unwrap() - 1.01).abs() < 1e-9);
    assert!(text.contains("requirements: 1 of 2 met"), "{text}");
    let req_line = text.lines().position(|l| l.starts_with("requirements:"));
    let margins_line = text.lines().position(|l| l.starts_with("margins of"));
    assert!(margins_line < req_line, "{text}");
    assert!(text
        .lines()
        .any(|l| l.trim_start().starts_with("FAIL smallest phase margin")));
    // --json prints the same document.
    let j = failing(&[
        "analyze",
        "--no-doppler",
        "--requirements",
        "req.toml",
        "--json",
        "--out",
        "req2",
    ]);
    assert_eq!(serde_json::from_str::<Value>(&j).unwrap(), with);
    std::fs::write(d.join("none.toml"), "[other]\nx = 1\n").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_armlock"))
        .current_dir(d)
        .args(["analyze", "--requirements", "none.toml", "--out", "x"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("none.toml") && e.contains("[requirements]"),
        "{e}"
    );
}
