//! `armlock asd --skip SECONDS` (issue 15 item 7): the ASD of a series whose first part is
//! a huge transient, with the transient skipped, equals the ASD of the tail alone (computed
//! by a separate run on a file holding only the tail) and the closed form of white noise;
//! bad values are refused naming `--skip`.

use crate::common::spectral::white;
use std::path::Path;
use std::process::{Command, Output};

const FS: f64 = 10.0;
const HEAD: usize = 2000; // 200 s of transient
const TAIL: usize = 20_000;

fn asd(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_armlock"))
        .arg("asd")
        .args(args)
        .output()
        .unwrap()
}

fn write_csv(path: &Path, t0: usize, x: &[f64]) {
    let mut s = String::from("t,x\n");
    for (k, v) in x.iter().enumerate() {
        s.push_str(&format!("{:?},{v:?}\n", (t0 + k) as f64 / FS));
    }
    std::fs::write(path, s).unwrap();
}

/// The ASD column of `dir/asd.csv` (frequency, value).
fn column(dir: &Path) -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(dir.join("asd.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let mut c = l.split(',');
            let f = c.next().unwrap().parse().unwrap();
            (f, c.next().unwrap().parse().unwrap())
        })
        .collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn skipping_a_transient_gives_the_asd_of_the_tail() {
    let tmp = tempfile::tempdir().unwrap();
    let tail = white(TAIL, 1.0, 7);
    // A broadband transient 1000 times the tail's level.
    let mut x = white(HEAD, 1e3, 9);
    x.extend(&tail);
    let full = tmp.path().join("full.csv");
    write_csv(&full, 0, &x);
    let only = tmp.path().join("tail.csv");
    write_csv(&only, HEAD, &tail);
    let rate = FS.to_string();
    for method in ["welch", "lpsd"] {
        let run = |file: &Path, out: &str, skip: &str| {
            let dir = tmp.path().join(format!("{out}-{method}"));
            let o = asd(&[
                file.to_str().unwrap(),
                "--sample-rate",
                &rate,
                "--method",
                method,
                "--skip",
                skip,
                "--out",
                dir.to_str().unwrap(),
            ]);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            dir
        };
        let skipped = run(&full, "skipped", "200");
        let reference = run(&only, "tail", "0");
        let unskipped = run(&full, "unskipped", "0");
        let (a, b) = (column(&skipped), column(&reference));
        // The same samples through the same estimator: the same numbers.
        assert_eq!(a.len(), b.len(), "{method}");
        for ((fa, va), (fb, vb)) in a.iter().zip(&b) {
            assert_eq!(fa, fb, "{method}");
            assert!(
                (va - vb).abs() <= 1e-12 * vb,
                "{method}: {fa} Hz: {va} vs {vb}"
            );
        }
        // White noise of unit variance: ASD sqrt(2 / fs); the median within 10 % (the
        // median of a chi-square with >= 16 degrees of freedom is within a few % of its mean).
        let want = (2.0 / FS).sqrt();
        let m = median(a.iter().map(|p| p.1).collect());
        assert!(
            (m / want - 1.0).abs() < 0.1,
            "{method}: median {m} vs {want}"
        );
        // Without --skip the transient dominates: the test can tell the two apart.
        let u = median(column(&unskipped).iter().map(|p| p.1).collect());
        assert!(u > 10.0 * want, "{method}: unskipped median {u}");
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(skipped.join("asd.json")).unwrap())
                .unwrap();
        assert_eq!(j["skip_s"], 200.0);
        assert_eq!(j["traces"][0]["skipped_samples"], HEAD);
        assert_eq!(j["traces"][0]["samples"], TAIL);
    }
}

#[test]
fn bad_skips_are_refused_naming_the_option() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("x.csv");
    write_csv(&file, 0, &white(1000, 1.0, 3)); // 100 s
    for (skip, why) in [
        ("-1", ">= 0"),
        ("nan", ">= 0"),
        ("inf", ">= 0"),
        ("100", "not shorter"),
        ("1e9", "not shorter"),
    ] {
        let out = tmp.path().join("out");
        let o = asd(&[
            file.to_str().unwrap(),
            "--sample-rate",
            "10",
            "--skip",
            skip,
            "--out",
            out.to_str().unwrap(),
        ]);
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "--skip {skip}: {e}");
        assert!(
            e.contains("--skip") && e.contains(why),
            "--skip {skip}: {e}"
        );
        assert!(!out.join("asd.csv").exists(), "--skip {skip} wrote output");
    }
    // 99.9 s of 100 s leaves one sample: the estimator says it is too short, not a panic.
    let out = tmp.path().join("short");
    let o = asd(&[
        file.to_str().unwrap(),
        "--sample-rate",
        "10",
        "--skip",
        "99.9",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}
