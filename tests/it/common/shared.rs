//! Expensive results several tests read, computed once per test binary (libtest runs the
//! tests as threads of one process): each is a `OnceLock` filled by whichever test asks
//! first, so no test depends on another's order, and a test run alone computes what it
//! needs itself.

use armlock::design::Design;
use armlock::plot::STRICT_ENV;
use armlock::response::lisa::{analyze_two_arm, TwoArmAnalysis};
use armlock::response::scan::ScanSettings;
use armlock::system::System;
use std::path::PathBuf;
use std::sync::OnceLock;

/// The system of a shipped design.
pub fn system(name: &str) -> System {
    System::from_design(&Design::load(name).unwrap()).unwrap()
}

/// A design's scan analysis with the default settings, and what its progress callback saw.
pub struct Analysed {
    /// The analysis.
    pub analysis: TwoArmAnalysis,
    /// Whether every progress call had `done` non-decreasing and `done <= total`.
    pub progress_ordered: bool,
    /// The last progress call's `(done, total)`.
    pub progress_last: (u64, u64),
    /// Number of progress calls.
    pub progress_calls: u64,
}

const DESIGNS: [&str; 2] = ["lisa-mdal", "lisa-mdal-e"];

/// [`Analysed`] for `name` (one of the designs several tests analyse).
pub fn analysis(name: &str) -> &'static Analysed {
    static CELLS: [OnceLock<Analysed>; DESIGNS.len()] = [OnceLock::new(), OnceLock::new()];
    let i = DESIGNS
        .iter()
        .position(|d| *d == name)
        .unwrap_or_else(|| panic!("{name} is not shared: add it to DESIGNS"));
    CELLS[i].get_or_init(|| {
        let seen = std::cell::Cell::new((true, (0u64, 0u64), 0u64));
        let analysis = analyze_two_arm(&system(name), &ScanSettings::default(), &|d, n| {
            let (ok, (last, _), calls) = seen.get();
            seen.set((ok && d >= last && d <= n, (d, n), calls + 1));
        })
        .unwrap();
        let (progress_ordered, progress_last, progress_calls) = seen.get();
        Analysed {
            analysis,
            progress_ordered,
            progress_last,
            progress_calls,
        }
    })
}

/// What `armlock reproduce --study lisa-mdal --quick` wrote, run once with
/// [`STRICT_ENV`] set (a figure failing the figure check is an error): the output directory
/// and the command's stdout.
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
        let tmp = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
        remove_stale(&tmp, "lisa-study-");
        let dir = tmp.join(format!("lisa-study-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let args = ["reproduce", "--study", "lisa-mdal", "--quick"];
        let o = super::cli::succeed(
            super::cli::armlock()
                .args(args)
                .arg("--out")
                .arg(&dir)
                .env(STRICT_ENV, "1"),
            &args,
        );
        Study {
            dir,
            stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
        }
    })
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
