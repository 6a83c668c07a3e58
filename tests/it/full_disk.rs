//! Issue 14 items 9 and 11 on a real "full disk", without root: the binary runs under a
//! file-size limit (`RLIMIT_FSIZE`, with SIGXFSZ ignored so that a write past it fails with
//! EFBIG instead of killing the process). A write then fails part-way, as on a full disk:
//! the error must be clear and name the file, the manifest must say the run failed, no
//! `.tmp` file may remain and the output already there must be unchanged.

use std::collections::BTreeMap;
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Command, Output};

/// Runs `armlock args` with every file it writes limited to `limit` bytes.
fn limited(args: &[&str], limit: u64) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_armlock"));
    c.args(args);
    // SAFETY: only async-signal-safe calls (signal, getrlimit, setrlimit) between fork and
    // exec; an ignored signal stays ignored across exec.
    unsafe {
        c.pre_exec(move || {
            libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
            let mut r = libc::rlimit {
                rlim_cur: 0,
                rlim_max: 0,
            };
            if libc::getrlimit(libc::RLIMIT_FSIZE, &mut r) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            r.rlim_cur = limit as libc::rlim_t;
            if libc::setrlimit(libc::RLIMIT_FSIZE, &r) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    c.output().unwrap()
}

fn unlimited(args: &[&str]) -> Output {
    crate::common::cli::succeed(crate::common::cli::armlock().args(args), args)
}

/// Every file under `dir` with its bytes.
fn contents(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut m = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let name = p.strip_prefix(dir).unwrap().display().to_string();
                m.insert(name, std::fs::read(&p).unwrap());
            }
        }
    }
    m
}

fn assert_clean_failure(o: &Output, what: &str) -> String {
    let e = String::from_utf8_lossy(&o.stderr).into_owned();
    // An error exit, not a panic (101) or a signal (no code).
    assert!(
        matches!(o.status.code(), Some(1) | Some(2)),
        "{what}: {:?}\n{e}",
        o.status
    );
    assert!(e.contains("error:"), "{what}: {e}");
    assert!(
        e.contains("File too large") || e.contains("os error 27"),
        "{what}: the cause is not named: {e}"
    );
    for raw in ["panicked", "ZipWriter", "Io(", "Os {"] {
        assert!(!e.contains(raw), "{what}: raw `{raw}` in {e}");
    }
    e
}

#[test]
fn doppler_on_a_full_disk_keeps_the_previous_output() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("doppler");
    let o = out.to_str().unwrap();
    unlimited(&["doppler", "--out", o]);
    let before = contents(&out);
    assert!(
        before["doppler.npz"].len() > 1 << 20,
        "the npz is the large file"
    );
    // Room for the small files, not for doppler.npz.
    let r = limited(&["doppler", "--out", o, "--wavelength", "1550"], 256 << 10);
    let e = assert_clean_failure(&r, "doppler");
    assert!(e.contains("doppler.npz"), "the file is not named: {e}");
    // Every file is as the good run left it: nothing truncated, no temporary left.
    let after = contents(&out);
    assert_eq!(
        before.keys().collect::<Vec<_>>(),
        after.keys().collect::<Vec<_>>(),
        "files added or removed"
    );
    for (k, v) in &before {
        assert!(after[k] == *v, "{k} changed");
    }
}

#[test]
fn simulate_on_a_full_disk_says_failed_and_leaves_no_temporaries() {
    let tmp = tempfile::tempdir().unwrap();
    let good = tmp.path().join("good");
    let g = good.to_str().unwrap();
    let args = [
        "simulate",
        "--model",
        "econ",
        "--duration",
        "3000",
        "--no-doppler",
    ];
    let mut a = args.to_vec();
    a.extend(["--out", g]);
    unlimited(&a);
    let before = contents(&good);
    let npz_len = before["run.npz"].len() as u64;
    // The column files outgrow the limit part-way through the run.
    let limit = npz_len / 8;
    assert!(limit > 4096, "run too short for the test: {npz_len} bytes");
    let bad = tmp.path().join("bad");
    let mut a = args.to_vec();
    a.extend(["--out", bad.to_str().unwrap()]);
    let r = limited(&a, limit);
    assert_clean_failure(&r, "simulate");
    let after = contents(&bad);
    let tmp_left: Vec<&String> = after.keys().filter(|k| k.contains(".tmp")).collect();
    assert!(tmp_left.is_empty(), "temporaries left: {tmp_left:?}");
    let m: serde_json::Value = serde_json::from_slice(&after["manifest.json"]).unwrap();
    let status = m["status"].as_str().unwrap();
    assert!(
        status.starts_with("failed") || status.starts_with("partial"),
        "status {status}"
    );
    assert!(!status.starts_with("running") && status != "complete");
    // What is there is readable and agrees with the manifest.
    if after.contains_key("run.npz") {
        let mut run = armlock::sim::output::RunData::load(&bad).unwrap();
        let n = run.channel("master").unwrap().len() as u64;
        assert_eq!(n, m["samples_saved"].as_u64().unwrap());
    }
    // Over the same folder with --force: the good run is replaced only by a flagged one,
    // never left half-overwritten under its old manifest.
    let mut a = args.to_vec();
    a.extend(["--out", g, "--force"]);
    let r = limited(&a, limit);
    assert_clean_failure(&r, "simulate --force");
    let after = contents(&good);
    let m: serde_json::Value = serde_json::from_slice(&after["manifest.json"]).unwrap();
    assert_ne!(m["status"], "complete");
    assert!(
        !after.keys().any(|k| k.contains(".tmp")),
        "{:?}",
        after.keys()
    );
    // A second, unlimited run over it recovers.
    let mut a = args.to_vec();
    a.extend(["--out", g, "--force"]);
    unlimited(&a);
    let master = |d: &Path| {
        let mut r = armlock::sim::output::RunData::load(d).unwrap();
        r.channel("master").unwrap()
    };
    let again = master(&good);
    let first = tmp.path().join("first");
    std::fs::create_dir(&first).unwrap();
    for (k, v) in &before {
        if !k.contains('/') {
            std::fs::write(first.join(k), v).unwrap();
        }
    }
    assert_eq!(again, master(&first), "same seed, same run");
}
