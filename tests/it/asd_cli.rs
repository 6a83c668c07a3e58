//! `armlock asd` end to end: reading .npz + manifest, CSV and plain text, the outputs,
//! and bad input (exit code 2 with the problem named).

use crate::common::spectral::white;

use std::path::Path;
use std::process::Command;

fn armlock(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_armlock"))
        .arg("asd")
        .args(args)
        .output()
        .unwrap()
}

fn write_run(dir: &Path, fs: f64, n: usize) {
    std::fs::create_dir_all(dir).unwrap();
    let mut npz = ndarray_npy::NpzWriter::new(std::fs::File::create(dir.join("run.npz")).unwrap());
    let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
    npz.add_array("t", &ndarray::Array1::from(t)).unwrap();
    npz.add_array("a", &ndarray::Array1::from(white(n, 1.0, 1)))
        .unwrap();
    npz.add_array("b", &ndarray::Array1::from(white(n, 3.0, 2)))
        .unwrap();
    npz.finish().unwrap();
    std::fs::write(
        dir.join("manifest.json"),
        format!("{{\"save_rate_hz\": {fs}, \"command\": \"simulate\"}}"),
    )
    .unwrap();
}

#[test]
fn npz_with_manifest_and_plain_text_with_rate() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    write_run(&run, 50.0, 20_000);
    let txt = tmp.path().join("plain.txt");
    let x = white(8000, 0.5, 3);
    let body: String = x.iter().map(|v| format!("{v}\n")).collect();
    std::fs::write(&txt, format!("# a comment\n{body}")).unwrap();
    let out = tmp.path().join("out");
    let npz = run.join("run.npz");
    let o = armlock(&[
        npz.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--jdes",
        "200",
        "--band",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("asd.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    let npz_name = npz.display().to_string();
    assert_eq!(header, format!("frequency_hz,{npz_name}:a,{npz_name}:b"));
    // White noise: ASD sqrt(2 sigma^2 / fs); the median over frequencies within 10%.
    let mut a = vec![];
    let mut b = vec![];
    for l in lines {
        let c: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
        a.push(c[1]);
        b.push(c[2]);
    }
    let med = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (ma, mb) = (med(&mut a), med(&mut b));
    assert!((ma / (2.0f64 / 50.0).sqrt() - 1.0).abs() < 0.1, "{ma}");
    assert!((mb / (18.0f64 / 50.0).sqrt() - 1.0).abs() < 0.1, "{mb}");
    for f in ["asd.svg", "asd.png", "asd.json"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("asd.json")).unwrap()).unwrap();
    assert_eq!(json["method"], "lpsd");
    assert_eq!(json["window"], "hann");
    assert!((json["enbw_bins"].as_f64().unwrap() - 1.5).abs() < 1e-9);

    // Welch on the plain text file with --rate, and a chosen channel of the npz.
    let o = armlock(&[
        txt.to_str().unwrap(),
        npz.to_str().unwrap(),
        "--channel",
        "b",
        "--method",
        "welch",
        "--rate",
        "50",
        "--nperseg",
        "512",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("asd.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert_eq!(
        header,
        format!("frequency_hz,{},{npz_name}:b", txt.display())
    );
    assert_eq!(csv.lines().count(), 1 + 257);
}

#[test]
fn csv_columns_by_header() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("series.csv");
    let x = white(4096, 1.0, 4);
    let mut s = String::from("t,phase,freq\n");
    for (i, v) in x.iter().enumerate() {
        s += &format!("{},{},{}\n", i as f64 / 10.0, v, 2.0 * v);
    }
    std::fs::write(&p, s).unwrap();
    let out = tmp.path().join("o");
    let o = armlock(&[
        p.to_str().unwrap(),
        "--channel",
        "freq",
        "--rate",
        "10",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("asd.csv")).unwrap();
    assert_eq!(
        csv.lines().next().unwrap(),
        format!("frequency_hz,{}:freq", p.display())
    );
}

#[test]
fn bad_input_exits_2_naming_the_problem() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    write_run(&run, 50.0, 2000);
    let npz = run.join("run.npz");
    let out = tmp.path().join("o");
    let o_s = out.to_str().unwrap();
    let check = |o: std::process::Output, needle: &str| {
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(needle), "expected `{needle}` in: {err}");
    };
    // Unknown channel.
    check(
        armlock(&[npz.to_str().unwrap(), "--channel", "zz", "--out", o_s]),
        "unknown channel `zz`: available t, a, b",
    );
    // Plain text without a rate.
    let txt = tmp.path().join("x.txt");
    std::fs::write(&txt, "1\n2\n3\n").unwrap();
    check(armlock(&[txt.to_str().unwrap(), "--out", o_s]), "--rate");
    // NaN in a series.
    std::fs::write(&txt, "1\n2\nNaN\n4\n".repeat(100)).unwrap();
    check(
        armlock(&[txt.to_str().unwrap(), "--rate", "1", "--out", o_s]),
        "series[2]",
    );
    // Fewer samples than one segment; an empty file.
    std::fs::write(&txt, "1\n2\n3\n").unwrap();
    check(
        armlock(&[
            txt.to_str().unwrap(),
            "--rate",
            "1",
            "--method",
            "welch",
            "--nperseg",
            "64",
            "--out",
            o_s,
        ]),
        "fewer than one segment",
    );
    std::fs::write(&txt, "").unwrap();
    check(
        armlock(&[txt.to_str().unwrap(), "--rate", "1", "--out", o_s]),
        "empty",
    );
    // A line that is not a number names file:line.
    std::fs::write(&txt, "1\n2\nabc\n").unwrap();
    check(
        armlock(&[txt.to_str().unwrap(), "--rate", "1", "--out", o_s]),
        &format!("{}:3", txt.display()),
    );
    // Missing file, unknown window.
    check(
        armlock(&["/nonexistent/x.npy", "--rate", "1", "--out", o_s]),
        "no such file",
    );
    check(
        armlock(&[npz.to_str().unwrap(), "--window", "triangle", "--out", o_s]),
        "unknown window",
    );
}

#[test]
fn stitch_two_rates() {
    let tmp = tempfile::tempdir().unwrap();
    let (slow, fast) = (tmp.path().join("slow"), tmp.path().join("fast"));
    write_run(&slow, 10.0, 20_000);
    write_run(&fast, 1000.0, 20_000);
    let out = tmp.path().join("o");
    let o = armlock(&[
        slow.join("run.npz").to_str().unwrap(),
        fast.join("run.npz").to_str().unwrap(),
        "--channel",
        "a",
        "--jdes",
        "100",
        "--stitch",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("seam at"), "{err}");
    let csv = std::fs::read_to_string(out.join("asd.csv")).unwrap();
    assert!(csv.lines().next().unwrap().ends_with(",stitched"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("asd.json")).unwrap()).unwrap();
    let seam = json["seams"][0]["f_hz"].as_f64().unwrap();
    // Slow run valid to 0.8 * 5 Hz, fast run from 4 * 1000/20000 Hz: seam in between.
    assert!(seam > 0.2 && seam < 4.0, "{seam}");
}
