//! Ensembles: every seed's arrays are identical to its single run, and seeds run in parallel.

use armlock::sim::output::{
    parse_seeds, run_ensemble, seed_dir, FullRate, Manifest, RunInfo, RunWriter, WriterOptions,
};
use armlock::sim::sink::{FrameSink, Outcome, CHANNELS, NCHAN};
use ndarray::Array1;
use ndarray_npy::NpzReader;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::fs::File;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// A seeded synthetic run: random-walk channels, written through a `RunWriter`.
fn run_seed(seed: u64, dir: &Path) -> armlock::Result<Manifest> {
    let info = RunInfo {
        model: "synthetic".into(),
        seed,
        sample_rate_hz: 1000.0,
        duration_requested_s: 20.0,
        ..Default::default()
    };
    let mut w = RunWriter::create(dir, info, FullRate, WriterOptions::default())?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut f = [0.0; NCHAN];
    for _ in 0..20_000 {
        for x in f.iter_mut() {
            *x += rng.random::<f64>() - 0.5;
        }
        w.push(&f)?;
    }
    w.finish(&Ok(Outcome::Completed))
}

fn arrays(dir: &Path) -> Vec<Vec<u64>> {
    let mut z = NpzReader::new(File::open(dir.join("run.npz")).unwrap()).unwrap();
    std::iter::once("t")
        .chain(CHANNELS)
        .map(|n| {
            let a: Array1<f64> = z.by_name(n).unwrap();
            a.iter().map(|x| x.to_bits()).collect()
        })
        .collect()
}

#[test]
fn each_seed_matches_its_single_run_and_seeds_run_in_parallel() {
    let ens = tempfile::tempdir().unwrap();
    let single = tempfile::tempdir().unwrap();
    let seeds = parse_seeds("1..4").unwrap();
    let running = AtomicUsize::new(0);
    let most = AtomicUsize::new(0);
    let threads = rayon::current_num_threads();
    let m = run_ensemble(ens.path(), &seeds, |s, d| {
        // Wait (bounded) until another seed is running too: only possible in parallel.
        let now = running.fetch_add(1, Ordering::SeqCst) + 1;
        most.fetch_max(now, Ordering::SeqCst);
        let t0 = Instant::now();
        while threads > 1
            && most.load(Ordering::SeqCst) < 2
            && t0.elapsed() < Duration::from_secs(10)
        {
            std::thread::sleep(Duration::from_millis(1));
        }
        let r = run_seed(s, d);
        running.fetch_sub(1, Ordering::SeqCst);
        r
    })
    .unwrap();
    assert!(m.completed);
    assert_eq!(m.seeds, vec![1, 2, 3, 4]);
    assert_eq!(m.runs.len(), 4);
    assert_eq!(m.runs[2].dir, "seed-0003");
    if threads > 1 {
        assert!(most.load(Ordering::SeqCst) >= 2, "seeds never overlapped");
    }
    let on_disk: armlock::sim::output::EnsembleManifest =
        serde_json::from_str(&std::fs::read_to_string(ens.path().join("ensemble.json")).unwrap())
            .unwrap();
    assert_eq!(on_disk, m);

    for s in [1u64, 3] {
        run_seed(s, &single.path().join(format!("one-{s}"))).unwrap();
        let a = arrays(&seed_dir(ens.path(), s));
        let b = arrays(&single.path().join(format!("one-{s}")));
        assert_eq!(a, b, "seed {s}");
    }
    // And seeds differ from each other.
    assert_ne!(
        arrays(&seed_dir(ens.path(), 1)),
        arrays(&seed_dir(ens.path(), 2))
    );
}

#[test]
fn seed_lists_parse_or_say_why_not() {
    assert_eq!(parse_seeds("1..16").unwrap().len(), 16);
    assert_eq!(parse_seeds("7").unwrap(), vec![7]);
    assert_eq!(parse_seeds(" 3, 5,9 ").unwrap(), vec![3, 5, 9]);
    assert!(parse_seeds("5..1").unwrap_err().contains("reversed"));
    assert!(parse_seeds("1,1").unwrap_err().contains("twice"));
    assert!(parse_seeds("a..3").unwrap_err().contains("'a'"));
    assert!(parse_seeds("-1").is_err());
    assert!(parse_seeds("").is_err());
}
