//! Guarding an output folder: one run at a time ([`DirLock`]) and no silent mix with a
//! previous run ([`clear_previous`]).

use super::ensemble::EnsembleManifest;
use super::manifest::Manifest;
use crate::sim::sink::CHANNELS;
use crate::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Name of the lock file in a locked output folder.
pub const LOCK_FILE: &str = ".armlock.lock";

/// An output folder held by this process: made with `create_new` (so two processes cannot
/// both hold it) and removed on drop. It holds `pid start_unix_s`.
#[derive(Debug)]
pub struct DirLock {
    path: PathBuf,
}

impl DirLock {
    /// Creates `dir` if needed and locks it. A lock left by a process that no longer runs
    /// is taken over; a live one is an error naming the folder and the other pid.
    pub fn acquire(dir: &Path) -> Result<DirLock> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let path = dir.join(LOCK_FILE);
        crate::io::refuse_symlink(&path)?;
        for _ in 0..3 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    let now = std::time::SystemTime::now()
                        .duration_since(std::time::UNIX_EPOCH)
                        .map_or(0, |d| d.as_secs());
                    writeln!(f, "{} {now}", std::process::id()).map_err(|e| Error::io(&path, e))?;
                    return Ok(DirLock { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let text = std::fs::read_to_string(&path).unwrap_or_default();
                    let pid = text.split_whitespace().next().and_then(|p| p.parse().ok());
                    match pid {
                        Some(pid) if pid_alive(pid) => {
                            return Err(Error::input(
                                dir.display().to_string(),
                                format!(
                                    "another armlock process (pid {pid}) is writing a run in \
                                     this folder (lock file {LOCK_FILE}); wait for it or use \
                                     another --out"
                                ),
                            ))
                        }
                        // A dead process's lock (or one still being written: retry).
                        _ => {
                            if pid.is_some() || text.is_empty() {
                                let _ = std::fs::remove_file(&path);
                            }
                            std::thread::sleep(std::time::Duration::from_millis(20));
                        }
                    }
                }
                Err(e) => return Err(Error::io(&path, e)),
            }
        }
        Err(Error::input(
            dir.display().to_string(),
            format!("could not take the lock file {LOCK_FILE} (unreadable or contended)"),
        ))
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Whether process `pid` runs (Linux: `/proc/PID`; elsewhere every pid counts as alive,
/// so a stale lock there must be removed by hand).
fn pid_alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    if Path::new("/proc/self").exists() {
        Path::new(&format!("/proc/{pid}")).exists()
    } else {
        true
    }
}

/// The files of the previous run in `dir` that armlock wrote (relative paths), empty if
/// there is none: a single run (its manifest's files, its channels' columns in `parts/`)
/// or an ensemble (`ensemble.json` and each seed folder's run).
pub fn previous_run_files(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    single_run_files(dir, Path::new(""), &mut files);
    // Seed folders of an ensemble, listed or not (an ensemble killed before it wrote
    // ensemble.json).
    let mut seeds: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| n.starts_with("seed-") && plain_name(n))
        .collect();
    seeds.sort();
    for s in &seeds {
        if dir.join(s).join("manifest.json").exists() {
            single_run_files(&dir.join(s), Path::new(s), &mut files);
        }
    }
    let ens = dir.join("ensemble.json");
    if ens.exists() {
        if let Ok(text) = std::fs::read_to_string(&ens) {
            if let Ok(m) = serde_json::from_str::<EnsembleManifest>(&text) {
                for r in &m.runs {
                    // Only seed folders armlock names (never `..` or absolute paths).
                    if r.dir.starts_with("seed-") && plain_name(&r.dir) && !seeds.contains(&r.dir) {
                        single_run_files(&dir.join(&r.dir), Path::new(&r.dir), &mut files);
                    }
                }
            }
        }
        files.push("ensemble.json".into());
    }
    files
}

/// A single run's files in `dir` (named relative to the parent as `rel/...`).
fn single_run_files(dir: &Path, rel: &Path, files: &mut Vec<PathBuf>) {
    let mut names: Vec<String> = ["run.npz", "run.csv", "manifest.json"]
        .map(String::from)
        .to_vec();
    let mut cols: Vec<String> = std::iter::once("t")
        .chain(CHANNELS)
        .map(String::from)
        .collect();
    // Never look through links: a linked seed folder or `parts` leads outside the run.
    if is_link(dir) {
        return;
    }
    if let Ok(m) = Manifest::read(&dir.join("manifest.json")) {
        names.extend(m.files.iter().filter(|f| plain_name(f)).cloned());
        cols.extend(
            m.channels
                .iter()
                .map(|c| c.name.clone())
                .filter(|c| plain_name(c)),
        );
    }
    if !is_link(&dir.join("parts")) {
        for c in cols {
            names.push(format!("parts/{c}.npy"));
        }
    }
    // Temporaries of a killed run (`run.csv.PID.tmp`, ...).
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        if let Ok(n) = e.file_name().into_string() {
            let ours = ["run.npz.", "run.csv.", "manifest.json."]
                .iter()
                .any(|p| n.starts_with(p));
            if ours && n.ends_with(".tmp") {
                names.push(n);
            }
        }
    }
    names.sort();
    names.dedup();
    for n in names {
        if std::fs::symlink_metadata(dir.join(&n)).is_ok() {
            files.push(rel.join(n));
        }
    }
}

/// Whether `p` is a symbolic link.
fn is_link(p: &Path) -> bool {
    std::fs::symlink_metadata(p).is_ok_and(|m| m.file_type().is_symlink())
}

/// A name without directories (`run.npz`, not `../x`).
fn plain_name(s: &str) -> bool {
    !s.is_empty() && !s.contains(['/', '\\']) && s != ".." && s != "."
}

/// Before a run into `dir`: an error naming the folder and what is there if a previous run
/// is found and `force` is off; with `force`, removes the previous run's files (only those
/// armlock wrote, see [`previous_run_files`]) and then its empty `parts/` and seed folders,
/// so the folder never holds a mix of two runs.
pub fn clear_previous(dir: &Path, force: bool) -> Result<()> {
    let files = previous_run_files(dir);
    if files.is_empty() {
        return Ok(());
    }
    if !force {
        let shown: Vec<String> = files
            .iter()
            .take(4)
            .map(|f| f.display().to_string())
            .collect();
        return Err(Error::input(
            dir.display().to_string(),
            format!(
                "holds a previous run ({}{}); use --force to replace it, or another --out",
                shown.join(", "),
                if files.len() > 4 { ", ..." } else { "" }
            ),
        ));
    }
    let mut dirs = Vec::new();
    for f in &files {
        let p = dir.join(f);
        std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
        let mut parent = f.parent();
        while let Some(d) = parent.filter(|d| !d.as_os_str().is_empty()) {
            dirs.push(d.to_path_buf());
            parent = d.parent();
        }
    }
    // Deepest first; a folder with files armlock did not write stays.
    dirs.sort_by_key(|d| std::cmp::Reverse(d.components().count()));
    dirs.dedup();
    for d in dirs {
        let _ = std::fs::remove_dir(dir.join(d));
    }
    Ok(())
}
