//! No lost or corrupted output (issue 14 items 8-14, 18-20): signals, atomic writes, the
//! folder lock, full disks, previous runs, symlinks, diverged runs' last seconds, econ's
//! channels, tiny durations and size estimates, escaping and sanitised messages.

use armlock::sim::output::{Decimate, Manifest, RunData, RunInfo, RunWriter, WriterOptions};
use armlock::sim::sink::{FrameSink, Outcome, NCHAN};
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn armlock() -> Command {
    Command::new(env!("CARGO_BIN_EXE_armlock"))
}

fn run(args: &[&str], out: &Path) -> Output {
    armlock().args(args).arg("--out").arg(out).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A short econ run (60 s saved at the default 10 Hz: 600 samples).
const ECON: &[&str] = &[
    "simulate",
    "--model",
    "econ",
    "--duration",
    "60",
    "--no-doppler",
];

/// Every file under `dir` (recursively), relative names.
fn files(dir: &Path) -> Vec<String> {
    let mut v = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let p = e.path();
            if e.file_type().unwrap().is_dir() {
                stack.push(p);
            } else {
                v.push(p.strip_prefix(dir).unwrap().display().to_string());
            }
        }
    }
    v.sort();
    v
}

#[test]
fn sigterm_leaves_a_readable_run_flagged_interrupted() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let child = armlock()
        .args([
            "simulate",
            "--model",
            "econ",
            "--duration",
            "1e7",
            "--no-doppler",
        ])
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the run is under way (its first manifest says `running`), then some more.
    let t0 = Instant::now();
    while !out.join("manifest.json").exists() {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the run never started"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(1500));
    let kill = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let m = Manifest::read(&out.join("manifest.json")).unwrap();
    assert!(!m.completed);
    assert!(
        m.status.starts_with("partial: interrupted at t = "),
        "{}",
        m.status
    );
    assert!(m.samples_saved > 0);
    let mut run = RunData::load(&out).unwrap();
    assert_eq!(run.channel("master").unwrap().len() as u64, m.samples_saved);
    assert!(!out.join("parts").exists() && !out.join(".armlock.lock").exists());
}

#[test]
fn write_atomic_keeps_the_old_file_on_failure_and_leaves_no_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("doppler.npz");
    armlock::io::write_bytes_atomic(&p, b"good").unwrap();
    let e = armlock::io::write_atomic(&p, |w| {
        std::io::Write::write_all(w, b"half of a new fi")?;
        Err(std::io::Error::other("disk full"))
    })
    .unwrap_err();
    assert!(e.to_string().contains("doppler.npz"), "{e}");
    assert_eq!(std::fs::read(&p).unwrap(), b"good");
    assert_eq!(files(dir.path()), ["doppler.npz"]);
}

#[test]
fn a_second_run_into_a_locked_folder_is_refused_and_a_dead_lock_taken_over() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    std::fs::create_dir(&out).unwrap();
    // A live holder: this test process.
    let me = std::process::id();
    std::fs::write(out.join(".armlock.lock"), format!("{me} 0\n")).unwrap();
    let o = run(ECON, &out);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains(&format!("pid {me}")) && e.contains(&*out.to_string_lossy()),
        "{e}"
    );
    assert!(!out.join("manifest.json").exists());
    // A dead holder: a process that has exited.
    let mut c = Command::new("true").spawn().unwrap();
    let dead = c.id();
    c.wait().unwrap();
    std::fs::write(out.join(".armlock.lock"), format!("{dead} 0\n")).unwrap();
    let o = run(ECON, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!out.join(".armlock.lock").exists());
}

/// A 1 MiB tmpfs at `dir` (root only); `None` where it cannot be mounted.
fn small_tmpfs(dir: &Path) -> Option<Unmount> {
    let ok = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=1m", "tmpfs"])
        .arg(dir)
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    ok.then(|| Unmount(dir.to_path_buf()))
}

struct Unmount(std::path::PathBuf);
impl Drop for Unmount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let Some(_m) = small_tmpfs(dir.path()) else {
        eprintln!("skipped: cannot mount a tmpfs here");
        return;
    };
    let out = dir.path().join("run");
    // 60 s of econ at the full 4 kHz: 7 columns x 240 000 samples = 13 MB > 1 MiB.
    let o = armlock()
        .args(ECON)
        .args(["--save-rate", "full", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(!e.contains("ZipWriter") && !e.contains("Io("), "{e}");
    assert!(e.contains("No space left"), "{e}");
    let errors: Vec<&str> = e.lines().filter(|l| l.contains("error")).collect();
    assert_eq!(errors.len(), 1, "{e}");
    let left = files(dir.path());
    assert!(!left.iter().any(|f| f.ends_with(".tmp")), "{left:?}");
    assert!(!left.iter().any(|f| f.ends_with(".lock")), "{left:?}");
    let m = Manifest::read(&out.join("manifest.json")).unwrap();
    assert!(!m.completed && m.status.contains("failed"), "{}", m.status);
    assert!(m.status.contains("No space left"), "{}", m.status);
}

#[test]
fn a_previous_run_is_kept_unless_forced_and_then_fully_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let ens = run(&[ECON, &["--seeds", "1..2"]].concat(), &out);
    assert!(ens.status.success(), "{}", stderr(&ens));
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let before = files(&out);
    assert!(before.contains(&"ensemble.json".to_string()));
    let o = run(ECON, &out);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));
    assert_eq!(files(&out), before, "a refused run must not touch anything");
    let o = run(&[ECON, &["--force"]].concat(), &out);
    assert!(o.status.success(), "{}", stderr(&o));
    // Only the new run and the user's own file: no ensemble.json, no seed folders.
    assert_eq!(files(&out), ["manifest.json", "notes.txt", "run.npz"]);
    assert!(!out.join("seed-0001").exists());
}

#[test]
fn a_planted_parts_symlink_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (out, elsewhere) = (dir.path().join("run"), dir.path().join("elsewhere"));
    std::fs::create_dir_all(&out).unwrap();
    std::fs::create_dir_all(&elsewhere).unwrap();
    std::fs::write(elsewhere.join("master.npy"), "precious").unwrap();
    std::os::unix::fs::symlink(&elsewhere, out.join("parts")).unwrap();
    let o = run(ECON, &out);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("symbolic link"), "{}", stderr(&o));
    assert_eq!(files(&elsewhere), ["master.npy"]);
    assert_eq!(
        std::fs::read(elsewhere.join("master.npy")).unwrap(),
        b"precious"
    );
}

#[test]
fn a_diverged_run_keeps_the_samples_held_in_the_decimator() {
    let dir = tempfile::tempdir().unwrap();
    let (fs, fs_out) = (4000.0, 10.0);
    let info = RunInfo {
        model: "synthetic".into(),
        sample_rate_hz: fs,
        duration_requested_s: 100.0,
        guard_hz: Some(5e9),
        ..Default::default()
    };
    let dec = Decimate::new(fs, fs_out).unwrap();
    let delay = dec.decimator().delay_s();
    assert!(delay > 0.1, "{delay}");
    let mut w = RunWriter::create(dir.path(), info, dec, WriterOptions::default()).unwrap();
    // A constant 1 Hz on every channel until the "divergence" at sample n - 1.
    let n = 200_123u64;
    for _ in 0..n {
        w.push(&[1.0; NCHAN]).unwrap();
    }
    let at_s = (n - 1) as f64 / fs;
    let m = w
        .finish(&Ok(Outcome::Diverged {
            at_s,
            value_hz: 6e9,
        }))
        .unwrap();
    let mut r = RunData::load(dir.path()).unwrap();
    let t = r.channel("t").unwrap();
    let x = r.channel("master").unwrap();
    assert_eq!(t.len() as u64, m.samples_saved);
    // Without the flush the last saved time would be about at_s - delay.
    let last = *t.last().unwrap();
    assert!(
        last > at_s - 1.0 / fs_out && last <= at_s + 1.0 / fs,
        "{last} vs {at_s}"
    );
    // One output every 1/fs_out from the first: nothing skipped.
    let expected = ((at_s + delay) * fs_out).floor() as u64;
    assert!(
        m.samples_saved.abs_diff(expected) <= 1,
        "{} vs {expected}",
        m.samples_saved
    );
    // Holding the last frame: the flushed outputs are the same constant (DC gain 1 within
    // the passband ripple, 0.01 dB).
    for &v in &x[x.len() - (delay * fs_out) as usize..] {
        assert!((v - 1.0).abs() < 2e-3, "{v}");
    }
    let after = m.samples_after_divergence.unwrap();
    assert_eq!(after, t.iter().filter(|&&ti| ti > at_s).count() as u64);
}

#[test]
fn econ_runs_store_only_their_channels_and_asd_reads_them_by_default() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = run(ECON, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    let m = Manifest::read(&out.join("manifest.json")).unwrap();
    let names: Vec<&str> = m.channels.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "t",
            "master",
            "master_free",
            "error",
            "command",
            "beat_master",
            "doppler"
        ]
    );
    let mut r = RunData::load(&out).unwrap();
    assert_eq!(r.names().len(), names.len());
    for n in &names {
        assert!(r.channel(n).unwrap().iter().all(|v| v.is_finite()), "{n}");
    }
    let a = armlock()
        .arg("asd")
        .arg(out.join("run.npz"))
        .arg("--out")
        .arg(dir.path().join("asd"))
        .output()
        .unwrap();
    assert!(a.status.success(), "{}", stderr(&a));
}

#[test]
fn tiny_durations_are_errors_naming_the_minimum_and_full_rate_gives_a_size() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = run(
        &[
            "simulate",
            "--model",
            "econ",
            "--duration",
            "0.05",
            "--no-doppler",
        ],
        &out,
    );
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("--duration") && e.contains("minimum"), "{e}");
    assert!(!out.join("manifest.json").exists());
    // Shorter than the 5 ms lock at full rate.
    let o = run(
        &[
            "simulate",
            "--model",
            "hifi",
            "--duration",
            "0.004",
            "--no-doppler",
        ],
        &out,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("locks"), "{}", stderr(&o));
    // 1 s of hifi at 100 kHz, 9 columns of 8 bytes: 7.2 MB.
    let o = run(
        &[
            "simulate",
            "--model",
            "hifi",
            "--duration",
            "1",
            "--no-doppler",
            "--save-rate",
            "full",
        ],
        &out,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("about 0.01 GB"), "{}", stderr(&o));
    // 1e5 s of it: 7.2 TB, refused before anything runs.
    let o = run(
        &[
            "simulate",
            "--model",
            "hifi",
            "--duration",
            "1e5",
            "--no-doppler",
            "--save-rate",
            "full",
        ],
        &dir.path().join("big"),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));
    assert!(!dir.path().join("big").join("manifest.json").exists());
}

#[test]
fn names_are_escaped_and_control_bytes_never_echoed_raw() {
    use armlock::report::page::{Page, Section};
    let evil = "<script>alert(1)</script> & \u{1b}[31m";
    let mut s = Section::new(evil);
    s.text(format!("design {evil}"));
    let page = Page {
        title: evil.into(),
        subtitle: String::new(),
        sections: vec![s],
    };
    for doc in [page.to_markdown(), page.to_html()] {
        assert!(
            !doc.contains("<script>") && !doc.contains('\u{1b}'),
            "{doc}"
        );
        assert!(doc.contains("&lt;script&gt;"));
    }
    // Control characters in a design's name are a schema error naming the key.
    let preset = include_str!("../../designs/grace-fo.toml");
    let line = preset.lines().find(|l| l.starts_with("name")).unwrap();
    let toml = preset.replace(line, "name = \"a\\u0000b\"");
    let e = armlock::design::Design::from_toml_str(&toml, "evil.toml").unwrap_err();
    assert!(e.to_string().contains("name"), "{e}");
    // An error quoting a file's bytes shows escapes, not the bytes.
    let e = armlock::Error::input("x.csv:3", "found 'a\u{0}b\u{1b}[2J'");
    let text = e.to_string();
    assert!(
        !text.contains('\u{0}') && !text.contains('\u{1b}'),
        "{text:?}"
    );
    assert!(
        text.contains("\\u{0}") && text.contains("\\u{1b}"),
        "{text}"
    );
    // And through the binary: a design file with an ESC in a bad value.
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("evil.toml");
    std::fs::write(&f, "name = \"ok\"\n[link]\ntau_s = \"\u{1b}[2J\"\n").unwrap();
    let o = armlock()
        .args(["analyze", "--design"])
        .arg(&f)
        .arg("--out")
        .arg(dir.path().join("an"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(!o.stderr.contains(&0x1b), "{}", stderr(&o));
}
