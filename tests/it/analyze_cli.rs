//! `armlock analyze` end to end: outputs, verdict line, bad input.

use std::process::Command;

fn armlock() -> Command {
    Command::new(env!("CARGO_BIN_EXE_armlock"))
}

#[test]
fn grace_fo_writes_outputs_and_says_stable() {
    // `armlock analyze` (the default design), shared with other tests (common/shared.rs).
    let run = crate::common::shared::analyzed("grace-fo");
    let (dir, text) = (&run.dir, &run.stdout);
    assert!(text.contains("STABLE (Nyquist: 0 encirclements"), "{text}");
    for f in [
        "response.csv",
        "summary.json",
        "budget.csv",
        "response_econ.csv",
        "bode.svg",
        "bode.png",
        "nyquist.svg",
        "nyquist.png",
        "budget.svg",
        "budget.png",
    ] {
        assert!(dir.join(f).exists(), "{f}");
    }
    let csv = std::fs::read_to_string(dir.join("response.csv")).unwrap();
    assert!(csv.starts_with("f_Hz,G_dB,G_deg,L_dB,L_deg,CL_dB,CL_deg"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["design"], "grace-fo");
    assert_eq!(json["delayed"]["nyquist"]["stable"], true);
    assert!(json["econ"]["margins"]["lower_ugf"]["f"].as_f64().unwrap() > 0.0);
    assert!(json["version"].is_string());
}

#[test]
fn table2_json_says_unstable_with_a_growing_pair() {
    let json = crate::common::shared::summary(crate::common::shared::analyzed("table2"));
    assert_eq!(json["delayed"]["nyquist"]["stable"], false);
    assert_eq!(json["delayed"]["nyquist"]["encirclements"], 2);
    assert_eq!(
        json["delayed"]["growing_poles"]["poles"]
            .as_array()
            .unwrap()
            .len(),
        2
    );
    assert_eq!(json["delayed"]["nyquist_matches_poles"], true);
}

#[test]
fn bad_input_exits_2_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let out = armlock()
        .args(["analyze", "--design", "no-such-design", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no-such-design") && err.contains("grace-fo"),
        "{err}"
    );

    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "controller = \"G0 * \"\n").unwrap();
    let out = armlock()
        .args(["analyze", "--design"])
        .arg(&bad)
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.toml"), "{err}");
    assert!(!err.contains("panicked"));

    for bad_grid in [["--f-min", "0"], ["--f-max", "nan"], ["--per-decade", "0"]] {
        let out = armlock()
            .arg("analyze")
            .args(bad_grid)
            .arg("--out")
            .arg(dir.path())
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{bad_grid:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(bad_grid[0]), "{err}");
    }
}

#[test]
fn pulling_from_the_shipped_day() {
    // The shared run's summary.json (what --json prints: cli::json_on_stdout_...).
    let run = crate::common::shared::analyzed("grace-fo");
    let (dir, json) = (&run.dir, crate::common::shared::summary(run));
    let p = &json["doppler_pulling"];
    let d = p["delayed_hz"].as_f64().unwrap();
    // docs/model.md: the locked laser follows the orbital Doppler with an RMS of about 29 MHz
    // (time-domain), and PSD estimates give 28 to 42 MHz: an independent computation.
    assert!(d > 20e6 && d < 45e6, "{d}");
    // The wrap-around step of the undetrended FFT inflates it.
    assert!(p["delayed_with_wraparound_hz"].as_f64().unwrap() > 2.0 * d);
    // The PSD-based estimates (paper eq. 3 as written) depend on the resolution, but stay in
    // the same tens of MHz (docs/model.md: 28 to 42 MHz for 2^19 down to 2^16 samples).
    let psd = p["psd"].as_array().unwrap();
    assert!(psd.len() >= 3, "{psd:?}");
    for q in psd {
        let v = q["delayed_hz"].as_f64().unwrap();
        assert!(v > 20e6 && v < 50e6, "{q}");
    }
    // The budget now carries the Doppler term.
    let csv = std::fs::read_to_string(dir.join("budget.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| h.starts_with("doppler"))
        .unwrap();
    let dop: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
        .collect();
    assert!(dop.iter().all(|v| *v >= 0.0) && dop.iter().any(|v| *v > 0.0));
}

#[test]
fn table2_pulls_by_gigahertz() {
    // Issue 4: with the literal Table II (70 mHz pole, lower UGF ~1.5 mHz) the gain at the
    // orbital frequency is about a hundred times higher, so the same Doppler pulls by GHz.
    let json = crate::common::shared::summary(crate::common::shared::analyzed("table2"));
    let d = json["doppler_pulling"]["delayed_hz"].as_f64().unwrap();
    assert!(d > 1e9, "{d}");
}
