//! Expensive results several tests read, computed once per test binary (libtest runs the
//! tests as threads of one process): each is a `OnceLock` filled by whichever test asks
//! first, so no test depends on another's order, and a test run alone computes what it
//! needs itself. The LISA scan analyses come from the study's run (a test reading them alone
//! runs the whole study).

use armlock::design::Design;
use armlock::plot::STRICT_ENV;
use armlock::response::lisa::TwoArmAnalysis;
use armlock::response::scan::ScanSettings;
use armlock::system::System;
use std::path::PathBuf;
use std::sync::OnceLock;

/// The system of a shipped design.
pub fn system(name: &str) -> System {
    System::from_design(&Design::load(name).unwrap()).unwrap()
}

/// A design's scan analysis with the default settings: the one the LISA study report
/// (`reproduce --study lisa-mdal`, [`lisa_study`]) wrote into its `summary.json` and which
/// reads back bit for bit. The study scans lisa-mdal and lisa-mdal-e with
/// `ScanSettings::default()` through the same `run::analyze::two_arm` anyway, so
/// the tests that read these analyses add no scan of their own (each is 6-8 s of CPU).
pub fn analysis(name: &str) -> &'static TwoArmAnalysis {
    static CELL: OnceLock<Vec<TwoArmAnalysis>> = OnceLock::new();
    let all = CELL.get_or_init(|| {
        let path = lisa_study().dir.join("summary.json");
        let text = std::fs::read_to_string(&path).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        serde_json::from_value(v["analyses"].clone())
            .unwrap_or_else(|e| panic!("{}: analyses do not read back: {e}", path.display()))
    });
    let a = all
        .iter()
        .find(|a| a.design == name)
        .unwrap_or_else(|| panic!("{name} is not among the LISA study's analyses"));
    assert_eq!(a.settings, ScanSettings::default(), "{name}");
    a
}

/// What `armlock reproduce --study lisa-mdal --quick` (or another command, see [`analyzed`])
/// wrote, run once with [`STRICT_ENV`] set (a figure failing the figure check is an error):
/// the output directory and the command's stdout.
pub struct Study {
    /// The output directory.
    pub dir: PathBuf,
    /// The command's stdout.
    pub stdout: String,
}

/// The LISA study report (see [`Study`]); in `CARGO_TARGET_TMPDIR`, one directory per
/// process (a static is never dropped, so a temporary directory would not be removed); the
/// directories of earlier runs are removed once their process has ended.
pub fn lisa_study() -> &'static Study {
    static CELL: OnceLock<Study> = OnceLock::new();
    CELL.get_or_init(|| {
        strict_run(
            "lisa-study-",
            &["reproduce", "--study", "lisa-mdal", "--quick"],
        )
    })
}

/// What `armlock analyze` wrote for `design` (`grace-fo`: no `--design`, the default;
/// `table2`: `--design table2`), with the Doppler pulling and the figures, run once per test
/// binary with [`STRICT_ENV`] set: several tests read one run (each run is ~2.3 s of CPU).
pub fn analyzed(design: &str) -> &'static Study {
    static CELLS: [OnceLock<Study>; 2] = [OnceLock::new(), OnceLock::new()];
    match design {
        "grace-fo" => &CELLS[0],
        "table2" => &CELLS[1],
        _ => panic!("{design}: no shared analyze run"),
    }
    .get_or_init(|| match design {
        "grace-fo" => strict_run("analyze-grace-fo-", &["analyze"]),
        _ => strict_run("analyze-table2-", &["analyze", "--design", "table2"]),
    })
}

/// What `armlock reproduce --quick --json` wrote (the GRACE-FO reproduction: its page,
/// figures, runs and `summary.json`, the JSON on stdout), run once per test binary with
/// [`STRICT_ENV`] set. Four tests read it (the page and its consistency, the figure check
/// and the runs' channels, every page figure's check, stdout against `summary.json`), which
/// ran it four times (each run is ~4 s of CPU). `--json` changes only stdout and the strict check only turns a
/// figure failing the check into an error, so every file is what a plain run writes.
pub fn reproduced() -> &'static Study {
    static CELL: OnceLock<Study> = OnceLock::new();
    CELL.get_or_init(|| strict_run("reproduce-quick-", &["reproduce", "--quick", "--json"]))
}

/// [`Study`]'s fields parsed: the `summary.json` in its directory.
pub fn summary(run: &Study) -> serde_json::Value {
    let p = run.dir.join("summary.json");
    serde_json::from_str(&std::fs::read_to_string(&p).unwrap())
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Runs `armlock ARGS --out DIR` with [`STRICT_ENV`] set, which must succeed; `DIR` is
/// `CARGO_TARGET_TMPDIR/{prefix}{pid}` (see [`lisa_study`]).
fn strict_run(prefix: &str, args: &[&str]) -> Study {
    let tmp = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    remove_stale(&tmp, prefix);
    let dir = tmp.join(format!("{prefix}{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let o = super::cli::succeed(
        super::cli::armlock()
            .args(args)
            .arg("--out")
            .arg(&dir)
            .env(STRICT_ENV, "1"),
        args,
    );
    Study {
        dir,
        stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
    }
}

/// Removes `tmp/{prefix}{pid}` for every pid that is no longer running (where `/proc` tells;
/// elsewhere nothing is removed).
fn remove_stale(tmp: &std::path::Path, prefix: &str) {
    let proc = std::path::Path::new("/proc");
    if !proc.join("self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(tmp) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(pid) = name.to_str().and_then(|n| n.strip_prefix(prefix)) else {
            continue;
        };
        if pid.parse::<u32>().is_ok() && !proc.join(pid).exists() {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}
