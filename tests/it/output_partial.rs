//! Partial runs: stopped, failed or diverged runs leave readable output with exactly the
//! samples so far and a manifest that says so.

use armlock::sim::output::{FullRate, Manifest, RunInfo, RunWriter, WriterOptions};
use armlock::sim::sink::{Control, FrameSink, Outcome, NCHAN};
use armlock::{Error, Result};
use ndarray::Array1;
use ndarray_npy::NpzReader;
use std::fs::File;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

const FS: f64 = 1000.0;

/// A stand-in for a model's loop, honouring `Control` once per block as the models do.
/// Diverges (like the guard rail) when `diverge_at` is reached; fails when `fail_at` is.
fn synthetic_run<S: FrameSink>(
    n: u64,
    sink: &mut S,
    ctl: Control,
    diverge_at: Option<u64>,
    fail_at: Option<u64>,
) -> Result<Outcome> {
    for k in 0..n {
        if k.is_multiple_of(Control::BLOCK) {
            if ctl.stopped() {
                return Ok(Outcome::Interrupted {
                    at_s: k as f64 / FS,
                });
            }
            ctl.report(k);
        }
        if Some(k) == diverge_at {
            return Ok(Outcome::Diverged {
                at_s: k as f64 / FS,
                value_hz: 6e9,
            });
        }
        if Some(k) == fail_at {
            return Err(Error::failed("synthetic failure"));
        }
        sink.push(&[k as f64; NCHAN])?;
    }
    Ok(Outcome::Completed)
}

fn info() -> RunInfo {
    RunInfo {
        model: "synthetic".into(),
        sample_rate_hz: FS,
        duration_requested_s: 1e4,
        guard_hz: Some(5e9),
        ..Default::default()
    }
}

fn master(dir: &Path) -> Vec<f64> {
    let mut z = NpzReader::new(File::open(dir.join("run.npz")).unwrap()).unwrap();
    let a: Array1<f64> = z.by_name("master").unwrap();
    a.to_vec()
}

fn check_exact_prefix(dir: &Path, expected_len: u64) {
    let m = master(dir);
    assert_eq!(m.len() as u64, expected_len);
    for (k, v) in m.iter().enumerate() {
        assert_eq!(*v, k as f64);
    }
}

#[test]
fn stop_flag_from_progress_leaves_flagged_partial_output() {
    let dir = tempfile::tempdir().unwrap();
    let stop = AtomicBool::new(false);
    let stop_after = 3 * Control::BLOCK;
    let progress = |done: u64| {
        if done >= stop_after {
            stop.store(true, Ordering::Relaxed);
        }
    };
    let ctl = Control {
        stop: Some(&stop),
        progress: Some(&progress),
    };
    let mut w = RunWriter::create(dir.path(), info(), FullRate, WriterOptions::default()).unwrap();
    let n = 10_000_000; // far more than will run
    let result = synthetic_run(n, &mut w, ctl, None, None);
    // The flag is set at the report of `stop_after` and seen at the next block boundary.
    let expected = 4 * Control::BLOCK;
    assert_eq!(
        result.as_ref().unwrap(),
        &Outcome::Interrupted {
            at_s: expected as f64 / FS
        }
    );
    let m = w.finish(&result).unwrap();
    assert!(!m.completed);
    assert_eq!(
        m.status,
        format!("partial: interrupted at t = {} s", expected as f64 / FS)
    );
    assert_eq!(m.samples_saved, expected);
    check_exact_prefix(dir.path(), expected);
    let d = Manifest::read(&dir.path().join("manifest.json")).unwrap();
    assert_eq!(
        (d.completed, &d.status, d.samples_saved),
        (false, &m.status, expected)
    );
}

#[test]
fn failure_midway_keeps_the_samples_so_far() {
    let dir = tempfile::tempdir().unwrap();
    let mut w = RunWriter::create(dir.path(), info(), FullRate, WriterOptions::default()).unwrap();
    let result = synthetic_run(1_000_000, &mut w, Control::default(), None, Some(12_345));
    assert!(result.is_err());
    let m = w.finish(&result).unwrap();
    assert!(!m.completed);
    assert_eq!(m.status, "partial: failed: synthetic failure");
    check_exact_prefix(dir.path(), 12_345);
}

#[test]
fn divergence_is_flagged_with_time_value_and_guard() {
    let dir = tempfile::tempdir().unwrap();
    let mut w = RunWriter::create(dir.path(), info(), FullRate, WriterOptions::default()).unwrap();
    let result = synthetic_run(1_000_000, &mut w, Control::default(), Some(5_000), None);
    let m = w.finish(&result).unwrap();
    assert!(!m.completed);
    assert!(
        m.status
            .starts_with("partial: diverged at t = 5 s (|master| = 6.000000e9 Hz > guard"),
        "{}",
        m.status
    );
    check_exact_prefix(dir.path(), 5_000);
}

#[test]
fn a_killed_run_leaves_valid_columns_and_a_running_manifest() {
    // After a checkpoint, the process could die at any moment (a second Ctrl-C, kill -9):
    // the column files and the manifest as they stand must be readable.
    let dir = tempfile::tempdir().unwrap();
    let mut w = RunWriter::create(dir.path(), info(), FullRate, WriterOptions::default()).unwrap();
    let m0 = Manifest::read(&dir.path().join("manifest.json")).unwrap();
    assert_eq!(m0.status, "running");
    assert!(!m0.completed);
    for k in 0..30_000u64 {
        w.push(&[k as f64; NCHAN]).unwrap();
    }
    w.checkpoint().unwrap();
    for k in 30_000..30_100u64 {
        w.push(&[k as f64; NCHAN]).unwrap(); // after the checkpoint: may be lost
    }
    let a: Array1<f64> = ndarray_npy::read_npy(dir.path().join("parts/master.npy")).unwrap();
    assert_eq!(a.len(), 30_000);
    assert!(a.iter().enumerate().all(|(k, v)| *v == k as f64));
    let m = Manifest::read(&dir.path().join("manifest.json")).unwrap();
    assert_eq!(m.status, "running");
    assert!(!m.completed);
    assert_eq!(m.samples_saved, 30_000);
    std::mem::forget(w); // as if killed: no finish
}
