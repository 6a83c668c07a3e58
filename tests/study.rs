//! Design studies: `--set` overrides against hand-edited files, the sweep's cheap metrics
//! against the full `analyze` computation (independent grid, Nyquist and pole search) and a
//! brute-force scan, the pulling against the exact Parseval sum, shards merged against one
//! process (same bytes), bad input, `design new`.

use armlock::design::Design;
use armlock::response::analysis::analyze_design;
use armlock::response::{pulling_from_series_detrended, MarginSettings};
use armlock::run::{AnalyzeRequest, DopplerSource};
use armlock::study::metrics::{design_metrics, MetricSettings, Status};
use armlock::study::{merge, sweep, Axis, Grid, Shard, SweepRequest};
use armlock::system::System;
use std::process::Command;

fn set(k: &str, v: &str) -> (String, String) {
    (k.to_string(), v.to_string())
}

#[test]
fn override_equals_editing_the_file() {
    let base = Design::load("grace-fo").unwrap();
    let d = base
        .with_overrides(&[
            set("stages.G0.k", "6"),
            set("stages.G4.poles_hz", "[0.001, 0.001]"),
            set("link.tau_s", "2e-3"),
            set("stages.G3.branches[2].k", "300"),
        ])
        .unwrap();
    // The same edits by hand on the preset's text.
    let (_, text) = armlock::design::PRESETS[0];
    let edited = text
        .replace("k = 3.0", "k = 6.0")
        .replace("poles_hz = [0.003, 0.003]", "poles_hz = [0.001, 0.001]")
        .replace("tau_s = 1.8e-3", "tau_s = 2e-3")
        .replace("{ k = 218.0,", "{ k = 300.0,");
    let hand = Design::from_toml_str(&edited, "designs/grace-fo.toml").unwrap();
    assert_eq!(d.stages, hand.stages);
    assert_eq!(d.link, hand.link);
    assert_eq!(d.controller, hand.controller);
    assert_eq!(d.name, "grace-fo");
    assert_eq!(d.overrides.len(), 4);
    // The recorded text reads back to the same design.
    let again = Design::from_toml_str(&d.source_text, "x").unwrap();
    assert_eq!(again.stages, d.stages);
}

#[test]
fn override_errors_name_key_and_value() {
    let d = Design::load("grace-fo").unwrap();
    let err = |k: &str, v: &str| d.with_overrides(&[set(k, v)]).unwrap_err().to_string();
    let e = err("stages.G9.k", "1");
    assert!(
        e.starts_with("--set stages.G9.k=1: no stage G9 (stages: G0, G1"),
        "{e}"
    );
    let e = err("stages.G0.k", "abc");
    assert!(
        e.contains("stages.G0.k=abc") && e.contains("stages.G0.k"),
        "{e}"
    );
    let e = err("link.tau", "1");
    assert!(e.contains("unknown field `tau`"), "{e}");
    let e = err("link.tau_s", "-1");
    assert!(e.contains("link.tau_s") && e.contains("must be > 0"), "{e}");
    let e = err("stages.G3.branches[20].k", "1");
    assert!(e.contains("index out of range"), "{e}");
    assert!(armlock::design::parse_assignment("nokey").is_err());
    // A multi-override error blames the first one that breaks the design.
    let e = d
        .with_overrides(&[set("stages.G0.k", "5"), set("repeater.ugf_hz", "0")])
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("--set repeater.ugf_hz=0"), "{e}");
}

#[test]
fn overrides_reach_the_analysis_summary() {
    let dir = tempfile::tempdir().unwrap();
    let req = AnalyzeRequest {
        overrides: vec![set("stages.G0.k", "6")],
        doppler: DopplerSource::None,
        out: Some(dir.path().to_path_buf()),
        figures: false,
        ..AnalyzeRequest::default()
    };
    let r = armlock::run::analyze(&req).unwrap();
    let v: serde_json::Value = serde_json::from_str(&r.json).unwrap();
    assert_eq!(v["overrides"][0][0], "stages.G0.k");
    assert!(v["design_toml"].as_str().unwrap().contains("k = 6"));
    // And the loop is the edited one: |G| scales with k.
    let g6 = r.system.controller.eval_hz(1.0).norm();
    let g3 = System::from_design(&Design::load("grace-fo").unwrap())
        .unwrap()
        .controller
        .eval_hz(1.0)
        .norm();
    assert!((g6 / g3 - 2.0).abs() < 1e-12);
}

/// The sweep's metrics against `analyze`'s (a 5x denser grid, dense around every null up to
/// 100 kHz), for a stable, an unstable and an edited design.
#[test]
fn metrics_match_analyze() {
    let s = MetricSettings::without_pulling();
    let g = Design::load("grace-fo").unwrap();
    let cases = [
        g.clone(),
        Design::load("table2").unwrap(),
        g.with_overrides(&[set("stages.G0.k", "6")]).unwrap(),
        g.with_overrides(&[set("stages.G0.k", "1.3")]).unwrap(),
    ];
    for d in &cases {
        let m = design_metrics(d, &s);
        let a = analyze_design(d, &MarginSettings::default());
        let am = &a.delayed.margins;
        let rel = |x: Option<f64>, y: f64| (x.unwrap() / y - 1.0).abs();
        assert!(rel(m.lower_ugf_hz, am.lower_ugf.unwrap().f) < 1e-9);
        assert!(rel(m.upper_ugf_hz, am.upper_ugf.unwrap().f) < 1e-9);
        assert!((m.lower_pm_deg.unwrap() - am.lower_ugf.unwrap().phase_margin_deg).abs() < 1e-6);
        assert!(
            (m.min_pm_deg.unwrap() - am.min_phase_margin.unwrap().phase_margin_deg).abs() < 1e-6
        );
        assert_eq!(m.crossings, Some(am.crossings.len()));
        assert_eq!(m.nulls_bridged, Some(am.nulls_bridged));
        assert!((m.max_enhancement_db.unwrap() - am.peak_noise_enhancement.db).abs() < 1e-3);
        let stable = a.delayed.stable().unwrap();
        assert_eq!(m.stable, Some(stable));
        assert_eq!(m.status == Status::Ok, stable);
        if !stable {
            let p = a.delayed.growing_poles.poles[0];
            assert!(
                rel(m.efold_s, p.efold_s) < 1e-6,
                "{:?} vs {}",
                m.efold_s,
                p.efold_s
            );
        }
    }
}

/// The minimum suppression in a band against a brute-force scan of 20000 points.
#[test]
fn min_suppression_is_the_band_minimum() {
    let d = Design::load("grace-fo")
        .unwrap()
        .with_overrides(&[set("stages.G0.k", "2")])
        .unwrap();
    let lp = System::from_design(&d).unwrap().delayed_loop();
    for band in [(1.0, 10.0), (0.01, 1.0), (200.0, 700.0)] {
        let s = MetricSettings {
            band,
            ..MetricSettings::without_pulling()
        };
        let m = design_metrics(&d, &s);
        let n = 20000;
        let brute = (0..=n)
            .map(|i| {
                let f = band.0 * (band.1 / band.0).powf(i as f64 / n as f64);
                20.0 * (1.0 + lp.open_loop(f)).norm().log10()
            })
            .fold(f64::INFINITY, f64::min);
        let got = m.min_suppression_db.unwrap();
        assert!(
            got <= brute + 1e-9 && got > brute - 1e-3,
            "{band:?}: {got} vs {brute}"
        );
        let f = m.min_suppression_hz.unwrap();
        assert!(f >= band.0 && f <= band.1);
    }
}

/// The banded periodogram against the exact Parseval sum over every FFT bin.
#[test]
fn pulling_matches_the_exact_parseval_sum() {
    let s = MetricSettings::with_shipped_day().unwrap();
    let day = armlock::link::doppler::shipped_day_ref().unwrap();
    let x: Vec<f64> = day.one_way_hz.iter().map(|v| 2.0 * v).collect();
    for k in ["1.5", "3", "8"] {
        let d = Design::load("grace-fo")
            .unwrap()
            .with_overrides(&[set("stages.G0.k", k)])
            .unwrap();
        let lp = System::from_design(&d).unwrap().delayed_loop();
        let exact = pulling_from_series_detrended(&lp, day.dt, &x);
        let m = design_metrics(&d, &s);
        assert!(
            (m.pulling_hz.unwrap() / exact - 1.0).abs() < 1e-5,
            "k = {k}"
        );
    }
}

fn small_request(shard: Option<Shard>) -> SweepRequest {
    let grid = Grid::new(vec![
        Axis::parse("stages.G0.k=0.5:8:4:log").unwrap(),
        Axis::parse("link.tau_s=-1e-3:2e-3:3").unwrap(),
    ])
    .unwrap();
    SweepRequest {
        design: "grace-fo".into(),
        overrides: vec![set("stages.G1.poles_hz", "[0.7, 3.0]")],
        grid,
        settings: MetricSettings::without_pulling(),
        time: None,
        shard,
    }
}

#[test]
fn shards_merge_to_the_one_process_bytes() {
    let one = sweep(&small_request(None), &|_| {}).unwrap();
    assert_eq!(one.rows.len(), 12);
    // tau = -1e-3 is invalid: a row with its status and message, not the end of the sweep.
    let bad: Vec<_> = one
        .rows
        .iter()
        .filter(|r| r.metrics.status == Status::Invalid)
        .collect();
    assert_eq!(bad.len(), 4);
    assert!(bad[0].metrics.message.contains("link.tau_s"));
    let tmp = tempfile::tempdir().unwrap();
    let mut dirs = Vec::new();
    for i in 0..3 {
        let s = Shard { index: i, count: 3 };
        let r = sweep(&small_request(Some(s)), &|_| {}).unwrap();
        assert_eq!(r.rows.len(), 4);
        let d = tmp.path().join(format!("shard-{i}"));
        r.write(&d, &[]).unwrap();
        dirs.push(d);
    }
    // Merge in a shuffled order.
    dirs.swap(0, 2);
    let merged = merge(&dirs).unwrap();
    assert_eq!(merged.csv().unwrap(), one.csv().unwrap());
    assert_eq!(merged.json().unwrap(), one.json().unwrap());
    // A missing shard is an error naming the missing points.
    let e = merge(&dirs[..2]).unwrap_err().to_string();
    assert!(e.contains("4 of 12 points missing"), "{e}");
}

#[test]
fn sweep_bad_input_is_named() {
    for (spec, want) in [
        ("stages.G0.k=3:1:4", "start 3 > end 1"),
        ("stages.G0.k=1:3:0", "n must be >= 1"),
        ("stages.G0.k=0:3:4:log", "log spacing"),
        ("stages.G0.k=1:3", "expected a:b:n"),
    ] {
        let e = Axis::parse(spec).unwrap_err().to_string();
        assert!(e.contains(spec) && e.contains(want), "{e}");
    }
    let big = vec![
        Axis::parse("a=1:2:1000").unwrap(),
        Axis::parse("b=1:2:101").unwrap(),
    ];
    assert!(Grid::new(big).unwrap_err().to_string().contains("limit"));
    let req = SweepRequest {
        grid: Grid::new(vec![Axis::parse("stages.G7.k=1:2:2").unwrap()]).unwrap(),
        ..small_request(None)
    };
    let e = sweep(&req, &|_| {}).unwrap_err().to_string();
    assert!(
        e.contains("--vary stages.G7.k") && e.contains("no stage G7"),
        "{e}"
    );
}

fn armlock() -> Command {
    Command::new(env!("CARGO_BIN_EXE_armlock"))
}

#[test]
fn cli_sweep_shards_and_merge() {
    let tmp = tempfile::tempdir().unwrap();
    let p = |s: &str| tmp.path().join(s);
    let run = |extra: &[&str], out: &std::path::Path| {
        let o = armlock()
            .args([
                "sweep",
                "--vary",
                "stages.G0.k=2:4:5",
                "--no-doppler",
                "--no-figures",
            ])
            .args(extra)
            .arg("--out")
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    run(&[], &p("one"));
    run(&["--shard", "0/2"], &p("s0"));
    run(&["--shard", "1/2"], &p("s1"));
    let o = armlock()
        .args(["sweep", "merge"])
        .arg(p("s1"))
        .arg(p("s0"))
        .arg("--out")
        .arg(p("merged"))
        .arg("--no-figures")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["sweep.csv", "sweep.json"] {
        assert_eq!(
            std::fs::read(p("one").join(f)).unwrap(),
            std::fs::read(p("merged").join(f)).unwrap(),
            "{f}"
        );
    }
    let o = armlock()
        .args(["sweep", "--vary", "stages.G0.k=4:2:5", "--out"])
        .arg(p("bad"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("start 4 > end 2"));
}

#[test]
fn cli_design_new_keeps_comments_and_renames() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("mine.toml");
    let o = armlock()
        .args(["design", "new", "mine", "--from", "grace-fo", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    let (_, orig) = armlock::design::PRESETS[0];
    let comments = |t: &str| {
        t.lines()
            .filter(|l| l.trim_start().starts_with('#'))
            .count()
    };
    assert_eq!(comments(&text), comments(orig));
    let d = Design::load(out.to_str().unwrap()).unwrap();
    let p = Design::load("grace-fo").unwrap();
    assert_eq!(d.name, "mine");
    assert_eq!((d.stages, d.link), (p.stages, p.link));
    // A second run refuses to overwrite.
    let o = armlock()
        .args(["design", "new", "mine", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    // A file named like a preset but different: one warning.
    let shadow = tmp.path().join("shadow.toml");
    std::fs::write(&shadow, orig.replace("k = 3.0", "k = 4.0")).unwrap();
    let o = armlock()
        .args(["analyze", "--no-doppler", "--design"])
        .arg(&shadow)
        .arg("--out")
        .arg(tmp.path().join("an"))
        .output()
        .unwrap();
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.matches("warning:").count(), 1, "{err}");
    assert!(err.contains("named `grace-fo`"));
}
