//! `armlock simulate` end to end: bad input exits 2 with a clear message, runs write
//! readable output, ensembles match single runs, diverged and interrupted runs keep a
//! flagged partial output and exit non-zero.

use armlock::sim::output::{Manifest, NPY_HEADER_LEN};
use ndarray::Array1;
use ndarray_npy::NpzReader;
use std::fs::File;
use std::io::Read;
use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn armlock(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_armlock"))
        .arg("simulate")
        .args(args)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn arrays(dir: &Path) -> Vec<(String, Vec<u64>)> {
    let mut z = NpzReader::new(File::open(dir.join("run.npz")).unwrap()).unwrap();
    let mut names = z.names().unwrap();
    names.sort();
    names
        .into_iter()
        .map(|n| {
            let a: Array1<f64> = z.by_name(&n).unwrap();
            (n, a.iter().map(|x| x.to_bits()).collect())
        })
        .collect()
}

#[test]
fn bad_input_exits_2_with_a_clear_message() {
    let out = tempfile::tempdir().unwrap();
    let o = out.path().to_str().unwrap();
    for (args, needle) in [
        (vec!["--model", "foo"], "invalid value 'foo' for '--model"),
        (vec!["--seeds", "5..1"], "seed range 5..1 is reversed"),
        (
            vec!["--duration", "-3"],
            "expected a positive number, got '-3'",
        ),
        (
            vec!["--duration", "abc"],
            "expected a positive number, got 'abc'",
        ),
        (
            vec!["--design", "no-such-design"],
            "no-such-design: no such design file",
        ),
        (vec!["--save-rate", "7", "--no-doppler"], "integer multiple"),
        (
            vec!["--seed", "3", "--seeds", "1..2"],
            "cannot be used with",
        ),
    ] {
        let mut a = args.clone();
        a.extend(["--out", o]);
        let r = armlock(&a);
        let e = stderr(&r);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {e}");
        assert!(e.contains(needle), "{args:?}: {e}");
        assert!(!e.contains("panicked"), "{args:?}: {e}");
    }
    // Nothing was run, so nothing was written.
    assert!(!out.path().join("manifest.json").exists());
}

#[test]
fn a_short_run_writes_npz_csv_and_a_complete_manifest() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().join("run");
    let d = dir.to_str().unwrap();
    let r = armlock(&[
        "--model",
        "econ",
        "--duration",
        "2",
        "--no-doppler",
        "--save-rate",
        "full",
        "--csv",
        "--seed",
        "5",
        "--out",
        d,
    ]);
    assert_eq!(r.status.code(), Some(0), "{}", stderr(&r));
    let text = String::from_utf8_lossy(&r.stdout);
    assert!(text.contains("status: complete"), "{text}");
    assert!(text.contains("peak-to-peak"), "{text}");
    let m = Manifest::read(&dir.join("manifest.json")).unwrap();
    assert!(m.completed);
    assert_eq!(m.status, "complete");
    assert_eq!((m.info.model.as_str(), m.info.seed), ("econ", 5));
    assert_eq!(m.info.design.name, "grace-fo");
    assert!(m.info.design.toml.contains("name = \"grace-fo\""));
    assert_eq!(m.samples_saved, 8000); // 2 s at 4 kHz
    assert_eq!(m.info.lock_time_s, Some(5e-3));
    let a = arrays(&dir);
    assert_eq!(a.len(), 7); // t and econ's 6 channels (no repeater)
    assert!(a.iter().all(|(_, v)| v.len() == 8000));
    let rows = csv::Reader::from_path(dir.join("run.csv"))
        .unwrap()
        .records()
        .count();
    assert_eq!(rows, 8000);
    // Readers that seek straight to a column's data rely on the layout: every member is
    // stored uncompressed, a .npy header of exactly NPY_HEADER_LEN bytes (read from the
    // header's own length field), then the samples as little-endian f64.
    let mut zip = zip::ZipArchive::new(File::open(dir.join("run.npz")).unwrap()).unwrap();
    assert_eq!(zip.len(), a.len());
    for (name, bits) in &a {
        let member = format!("{}.npy", name.trim_end_matches(".npy"));
        let mut f = zip.by_name(&member).unwrap();
        assert_eq!(f.compression(), zip::CompressionMethod::Stored, "{member}");
        let mut raw = Vec::new();
        f.read_to_end(&mut raw).unwrap();
        assert_eq!(&raw[..8], b"\x93NUMPY\x01\x00", "{member}");
        let header = 10 + u16::from_le_bytes([raw[8], raw[9]]) as usize;
        assert_eq!(header, NPY_HEADER_LEN, "{member}");
        let dict = std::str::from_utf8(&raw[10..header]).unwrap();
        assert!(
            dict.contains("'descr': '<f8'") && dict.contains("(8000,)"),
            "{dict}"
        );
        assert_eq!(raw.len(), NPY_HEADER_LEN + 8 * 8000, "{member}");
        let data: Vec<u64> = raw[NPY_HEADER_LEN..]
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()).to_bits())
            .collect();
        assert_eq!(&data, bits, "{member}");
    }
}

#[test]
fn ensemble_seeds_match_their_single_runs() {
    let out = tempfile::tempdir().unwrap();
    let ens = out.path().join("ens");
    let one = out.path().join("one");
    let common = ["--model", "econ", "--duration", "3", "--no-doppler"];
    let mut a: Vec<&str> = common.to_vec();
    a.extend(["--seeds", "1..3", "--out", ens.to_str().unwrap()]);
    let r = armlock(&a);
    assert_eq!(r.status.code(), Some(0), "{}", stderr(&r));
    let mut b: Vec<&str> = common.to_vec();
    b.extend(["--seed", "2", "--out", one.to_str().unwrap()]);
    let r = armlock(&b);
    assert_eq!(r.status.code(), Some(0), "{}", stderr(&r));
    assert_eq!(arrays(&ens.join("seed-0002")), arrays(&one));
    assert_ne!(arrays(&ens.join("seed-0001")), arrays(&one));
    let list: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(ens.join("ensemble.json")).unwrap()).unwrap();
    assert_eq!(list["seeds"], serde_json::json!([1, 2, 3]));
    assert_eq!(list["completed"], serde_json::json!(true));
}

#[test]
fn a_diverging_run_keeps_its_samples_warns_and_exits_1() {
    let out = tempfile::tempdir().unwrap();
    let d = out.path().join("div");
    // table2 is unstable (a warning first); a 10 Hz guard trips on the laser noise at once.
    let r = armlock(&[
        "--design",
        "table2",
        "--model",
        "econ",
        "--duration",
        "50",
        "--guard",
        "10",
        "--no-doppler",
        "--save-rate",
        "full",
        "--out",
        d.to_str().unwrap(),
    ]);
    let e = stderr(&r);
    assert_eq!(r.status.code(), Some(1), "{e}");
    assert!(e.contains("unstable"), "{e}");
    assert!(e.contains("loop diverged at t = "), "{e}");
    assert!(e.contains("> guard 1.000e1 Hz"), "{e}");
    let m = Manifest::read(&d.join("manifest.json")).unwrap();
    assert!(!m.completed);
    assert!(
        m.status.starts_with("partial: diverged at t = "),
        "{}",
        m.status
    );
    assert!(m.samples_saved < 200_000);
    let a = arrays(&d);
    assert!(a.iter().all(|(_, v)| v.len() as u64 == m.samples_saved));
    // The diverging frame is saved: its master is beyond the guard.
    let mut z = NpzReader::new(File::open(d.join("run.npz")).unwrap()).unwrap();
    let master: Array1<f64> = z.by_name("master").unwrap();
    assert!(master[master.len() - 1].abs() > 10.0);
}

#[test]
fn ctrl_c_leaves_a_flagged_partial_run_and_exits_130() {
    let out = tempfile::tempdir().unwrap();
    let d = out.path().join("int");
    let child = Command::new(env!("CARGO_BIN_EXE_armlock"))
        .args([
            "simulate",
            "--model",
            "econ",
            "--duration",
            "1e6",
            "--no-doppler",
        ])
        .args(["--out", d.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The manifest appears when the writer starts (after the Ctrl-C handler is installed).
    let t0 = Instant::now();
    while !d.join("manifest.json").exists() {
        assert!(t0.elapsed() < Duration::from_secs(60), "run never started");
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(200));
    let k = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    let o = child.wait_with_output().unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(130), "{e}");
    assert!(e.contains("interrupted"), "{e}");
    let m = Manifest::read(&d.join("manifest.json")).unwrap();
    assert!(!m.completed);
    assert!(
        m.status.starts_with("partial: interrupted at t = "),
        "{}",
        m.status
    );
    assert!(m.duration_simulated_s < 1e6);
    let a = arrays(&d);
    assert!(a.iter().all(|(_, v)| v.len() as u64 == m.samples_saved));
}
