//! The one judge (`armlock::verdict::judge`): every requirement a file states is judged, each
//! measured value against a computation of its own here (dense root brackets, dense maxima,
//! an argument-principle count, a Parseval sum, a dense comb walk), the same verdicts in the
//! terminal, the JSON, the LISA study and the tuner, failures exit 3, bad keys are named.

use crate::common::cli::armlock;
use armlock::requirements::{Requirements, Verdict};
use armlock::response::noise_budget;
use armlock::run::AnalyzeRequest;
use armlock::study::metrics::{metrics_judged, MetricSettings};
use num_complex::Complex64;
use std::f64::consts::PI;
use std::path::PathBuf;
use std::process::Output;

fn paper_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("designs/requirements/grace-fo-paper.toml")
}

/// The number of requirements a `[requirements]` table states, read with `toml` alone:
/// one per scalar key, one per entry of the `curves` and `min_suppression` lists.
fn stated(text: &str) -> usize {
    let t: toml::Table = toml::from_str(text).unwrap();
    t["requirements"]
        .as_table()
        .unwrap()
        .values()
        .map(|v| v.as_array().map_or(1, |a| a.len()))
        .sum()
}

fn find<'a>(v: &'a [Verdict], name: &str) -> &'a Verdict {
    v.iter()
        .find(|x| x.name == name)
        .unwrap_or_else(|| panic!("no verdict {name}: {v:#?}"))
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// `armlock ARGS` (any exit code).
fn run(args: &[&str]) -> Output {
    armlock().args(args).output().unwrap()
}

/// A log grid of `per_decade` points per decade from `lo` to `hi`.
fn logspace(lo: f64, hi: f64, per_decade: f64) -> Vec<f64> {
    let n = ((hi / lo).log10() * per_decade).ceil() as usize;
    (0..=n)
        .map(|i| lo * (hi / lo).powf(i as f64 / n as f64))
        .collect()
}

/// The extremum of `h` (smallest of `sign * h`) over the increasing samples `fs`: the best
/// sample, then golden-section search in `ln f` between its neighbours to 1e-13.
fn dense_extremum(fs: &[f64], h: impl Fn(f64) -> f64, sign: f64) -> (f64, f64) {
    let k = |f: f64| sign * h(f);
    let i = (0..fs.len())
        .min_by(|&a, &b| k(fs[a]).total_cmp(&k(fs[b])))
        .unwrap();
    let (mut a, mut b) = (
        fs[i.saturating_sub(1)].ln(),
        fs[(i + 1).min(fs.len() - 1)].ln(),
    );
    let g = 0.5 * (5f64.sqrt() - 1.0);
    while b - a > 1e-13 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        if k(c.exp()) < k(d.exp()) {
            b = d;
        } else {
            a = c;
        }
    }
    let f = (0.5 * (a + b)).exp();
    if k(f) < k(fs[i]) {
        (f, h(f))
    } else {
        (fs[i], h(fs[i]))
    }
}

/// Every unity-gain crossing of `l` on `fs`: `(f, phase margin deg)`, each sign change of
/// `ln |L|` bisected to 1e-14 relative.
fn crossings(fs: &[f64], l: impl Fn(f64) -> Complex64) -> Vec<(f64, f64)> {
    let g = |f: f64| l(f).norm().ln();
    let mut out = Vec::new();
    for w in fs.windows(2) {
        let (mut a, mut b) = (w[0], w[1]);
        if g(a).signum() == g(b).signum() {
            continue;
        }
        while (b - a) > 1e-14 * b {
            let m = 0.5 * (a + b);
            if g(m).signum() == g(a).signum() {
                a = m;
            } else {
                b = m;
            }
        }
        let f = 0.5 * (a + b);
        out.push((f, 180.0 - l(f).arg().to_degrees().abs()));
    }
    out
}

/// Closed-loop zeros of `1 + L(s)` in the box `eps < Re s < sigma`, `|Im s| < omega`, by the
/// argument principle (`L` has no right-half-plane poles): by conjugate symmetry only the
/// upper half of the left edge is walked, with `|L| < 1/2` checked on the other three edges
/// (so `1 + L` turns by less than 30 deg along them).
fn rhp_zeros(l: impl Fn(Complex64) -> Complex64, eps: f64, sigma: f64, omega: f64) -> f64 {
    let w = |s: Complex64| 1.0 + l(s);
    for i in 0..=2000 {
        let t = i as f64 / 2000.0;
        let top = Complex64::new(eps + (sigma - eps) * t, omega);
        let right = Complex64::new(sigma, omega * t);
        for s in [top, right] {
            assert!(
                l(s).norm() < 0.5,
                "|L({s})| = {}: box too small",
                l(s).norm()
            );
        }
    }
    let mut ws: Vec<f64> = vec![0.0];
    ws.extend(logspace(1e-12, omega, 4000.0));
    let mut a = w(Complex64::new(eps, 0.0)).arg();
    let a0 = a;
    let mut prev = w(Complex64::new(eps, 0.0));
    for &x in &ws[1..] {
        let z = w(Complex64::new(eps, x));
        let d = (z * prev.conj()).arg();
        assert!(d.abs() < 1.0, "arg step {d} at {x} rad/s: walk too coarse");
        a += d;
        prev = z;
    }
    // The upper half of the counter-clockwise contour: up the right edge and left along the
    // top, from arg(1+L(sigma)) = 0 to the principal arg(1+L(eps + i omega)) (no wrap, as
    // |L| < 1/2 there), then down the left edge (minus the walked change). The lower half
    // is its mirror image and turns by as much: N = 2 (upper) / (2 pi).
    (prev.arg() - (a - a0)) / PI
}

/// designs/requirements/grace-fo-paper.toml on grace-fo: every requirement of the file is
/// judged, each measured value as computed independently here, the failures are the ones
/// these values give (two of them among the five `analyze` once skipped), and `analyze`
/// exits 3.
#[test]
fn grace_fo_against_the_paper_every_requirement_independently() {
    let text = std::fs::read_to_string(paper_path()).unwrap();
    let req = Requirements::from_toml_str(&text, "paper").unwrap();
    let r = armlock::run::analyze(&AnalyzeRequest {
        requirements: Some(req.clone()),
        out: None,
        figures: false,
        ..AnalyzeRequest::default()
    })
    .unwrap();
    let v = &r.verdicts;
    assert_eq!(v.len(), stated(&text), "{v:#?}");
    assert_eq!(v.len(), req.count());
    let sys = &r.system;
    let lp = sys.delayed_loop();
    let tau = sys.arm().round_trip_s;

    // Crossings: every sign change of ln|L| on a dense log grid (at 500 Hz, 0.06 Hz apart,
    // a thousandth of the pairs' distance from their nulls), bisected.
    let fs = logspace(1e-5, 1e5, 20_000.0);
    let c = crossings(&fs, |f| lp.open_loop(f));
    assert!(c.len() >= 2, "{c:?}");
    let (lo, up) = (c[0], c[c.len() - 1]);
    let min_pm = c.iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
    let check = |name: &str, want: f64, tol: f64, pass: bool| {
        let x = find(v, name);
        assert!(
            rel(x.measured, want) <= tol,
            "{name}: judged {} vs {want} here",
            x.measured
        );
        assert_eq!(x.pass, pass, "{name}: {x:?}");
        assert!(x.note.is_none(), "{name}: {x:?}");
    };
    let inside = |x: f64, a: f64, b: f64| a <= x && x <= b;
    check("lower_ugf_hz", lo.0, 1e-9, inside(lo.0, 0.030, 0.040));
    check("lower_pm_deg", lo.1, 1e-7, inside(lo.1, 50.0, 60.0));
    check("min_phase_margin_deg", min_pm, 1e-7, min_pm >= 20.0);
    check("upper_ugf_hz", up.0, 1e-9, inside(up.0, 2.5e3, 3.5e3));
    // Arm nulls k / tau (k >= 1) below the upper UGF.
    let nulls = (up.0 * tau).floor();
    check("min_nulls_bridged", nulls, 0.0, nulls >= 5.0);
    // The largest |1/(1+L)|: a dense walk, then golden section.
    let (fp, amp) = dense_extremum(&fs, |f| 1.0 / (1.0 + lp.open_loop(f)).norm(), -1.0);
    let e = find(v, "max_enhancement_db");
    assert!(
        (e.measured - 20.0 * amp.log10()).abs() < 1e-6,
        "{e:?} vs {amp} at {fp}"
    );
    assert!(rel(e.f.unwrap(), fp) < 1e-5, "{e:?} vs {fp}");
    assert_eq!(e.pass, 20.0 * amp.log10() <= 3.0);
    // Stability: no zero of 1 + L in the right half plane (argument principle), and the
    // controller has no right-half-plane pole.
    assert!(lp.controller.poles().iter().all(|p| p.re <= 0.0));
    let n = rhp_zeros(|s| lp.open_loop_s(s), 1e-9, 2.0 * PI * 1e6, 2.0 * PI * 1e5);
    assert!((n - n.round()).abs() < 1e-6, "{n}");
    let s = find(v, "stable");
    assert_eq!(s.measured, if n.round() == 0.0 { 1.0 } else { 0.0 });
    assert_eq!(s.pass, n.round() == 0.0);
    // Pulling: eq. 3 by Parseval on the shipped day (round trip = 2 x one way, the line
    // through the ends and the mean removed), written here.
    let day = armlock::link::doppler::shipped_day_ref().unwrap();
    let pull = parseval_pulling(&day.one_way_hz, day.dt, |f| lp.controller_closed(f));
    check("max_pulling_hz", pull, 1e-6, pull <= 74e6);
    // The locked-noise curve: budget total against 100 Hz/rtHz, 1-100 Hz, dense.
    let inputs = sys.budget_inputs();
    let band = logspace(1.0, 100.0, 50_000.0);
    let (fw, ratio) = dense_extremum(
        &band,
        |f| 100.0 / noise_budget(&lp, &inputs, &[f]).total[0],
        1.0,
    );
    let cv = find(v, "locked-noise-100");
    assert!(rel(cv.margin, ratio) < 1e-7, "{cv:?} vs {ratio} at {fw}");
    assert_eq!(cv.pass, ratio >= 1.0);
    // Of the five requirements `analyze` once skipped, these two fail.
    let once_skipped = [
        "stable",
        "lower_pm_deg",
        "max_enhancement_db",
        "min_nulls_bridged",
        "upper_ugf_hz",
    ];
    let failed: Vec<&str> = once_skipped
        .iter()
        .copied()
        .filter(|n| !find(v, n).pass)
        .collect();
    assert_eq!(failed, ["max_enhancement_db", "min_nulls_bridged"]);

    // The command exits 3 and says which failed.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("a");
    let p = paper_path();
    let o = run(&[
        "analyze",
        "--requirements",
        p.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(3));
    let err = String::from_utf8_lossy(&o.stderr);
    for x in v.iter().filter(|x| !x.pass) {
        assert!(err.contains(&x.name), "{err}");
    }
}

/// `sqrt(sum_k |H(f_k)|^2 P_k)` over the one-sided periodogram of `2 x` with its end-to-end
/// line and mean removed (`P_k` sums to the variance).
fn parseval_pulling(one_way: &[f64], dt: f64, h: impl Fn(f64) -> Complex64) -> f64 {
    let n = one_way.len();
    let (a, b) = (2.0 * one_way[0], 2.0 * one_way[n - 1]);
    let mut y: Vec<f64> = (0..n)
        .map(|i| 2.0 * one_way[i] - a - (b - a) * i as f64 / (n - 1) as f64)
        .collect();
    let mean = y.iter().sum::<f64>() / n as f64;
    y.iter_mut().for_each(|x| *x -= mean);
    let fft = realfft::RealFftPlanner::<f64>::new().plan_fft_forward(n);
    let mut spec = fft.make_output_vec();
    fft.process(&mut y, &mut spec).unwrap();
    let mut sum = 0.0;
    for (k, c) in spec.iter().enumerate().skip(1) {
        let w = if n.is_multiple_of(2) && k == n / 2 {
            1.0
        } else {
            2.0
        };
        let p = w * c.norm_sqr() / (n as f64 * n as f64);
        sum += h(k as f64 / (n as f64 * dt)).norm_sqr() * p;
    }
    sum.sqrt()
}

/// The argument-principle count above finds table2's growing pair (it can fail).
#[test]
fn the_independent_stability_count_sees_an_unstable_loop() {
    let sys = crate::common::shared::system("table2");
    let lp = sys.delayed_loop();
    let n = rhp_zeros(|s| lp.open_loop_s(s), 1e-9, 2.0 * PI * 1e6, 2.0 * PI * 1e5);
    assert!((n - n.round()).abs() < 1e-6 && n.round() >= 2.0, "{n}");
}

/// The verdicts of an `analyze --json` document.
fn json_verdicts(o: &Output) -> (serde_json::Value, Vec<Verdict>) {
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&o.stderr)));
    let v = serde_json::from_value(doc["requirements"].clone()).unwrap();
    (doc, v)
}

/// Verdict lists equal, a missing measurement (NaN) equal to itself.
fn same(a: &[Verdict], b: &[Verdict]) {
    let key = |v: &Verdict| serde_json::to_string(v).unwrap();
    assert_eq!(
        a.iter().map(key).collect::<Vec<_>>(),
        b.iter().map(key).collect::<Vec<_>>()
    );
}

/// The text lists exactly the JSON's verdicts, one line each, after the count.
fn text_lists(text: &str, v: &[Verdict]) {
    let met = v.iter().filter(|x| x.pass).count();
    assert!(
        text.contains(&format!("requirements: {met} of {} met", v.len())),
        "{text}"
    );
    let lines: Vec<&str> = text
        .lines()
        .map(str::trim_start)
        .filter(|l| l.starts_with("PASS ") || l.starts_with("FAIL "))
        .collect();
    assert_eq!(lines.len(), v.len(), "{text}");
    for (l, x) in lines.iter().zip(v) {
        assert_eq!(*l, x.line());
    }
}

/// lisa-mdal with its own requirements: the TDI capability FAILS near 0.97 Hz, where the
/// locked noise rises above it between two points of a 100-per-decade grid; the verdict's
/// margin and place are those of a dense walk of 4000 points per comb period over 0.9-1.0 Hz
/// (refined by golden section) to 1e-9 and 1e-7 Hz. The terminal, the JSON and the LISA
/// study report list the same verdicts.
#[test]
fn lisa_mdal_tdi_fails_near_0_97_hz() {
    use armlock::requirements::Curve;
    use armlock::response::lisa::{mdal_budget, MdalNoise};
    let tmp = tempfile::tempdir().unwrap();
    let dir = |n: &str| tmp.path().join(n).to_str().unwrap().to_string();
    let j = run(&[
        "analyze",
        "--design",
        "lisa-mdal",
        "--json",
        "--out",
        &dir("j"),
    ]);
    assert_eq!(j.status.code(), Some(3));
    let (doc, v) = json_verdicts(&j);
    let sys = crate::common::shared::system("lisa-mdal");
    assert_eq!(v.len(), sys.design.requirements.count());
    let t = find(&v, "tdi-capability");
    assert!(!t.pass && t.margin < 1.0, "{t:?}");

    let lp = sys.two_arm_loop().unwrap();
    let noise = MdalNoise::default();
    let tdi = Curve::tdi_capability([1e-4, 1.0]);
    let ratio = |f: f64| tdi.at(f) / mdal_budget(&lp, &noise, f).total;
    let a = lp.arms();
    let period = 1.0 / (2.0 * a.tau_13.max(a.tau_12));
    let n = (0.1 / period * 4000.0).ceil() as usize;
    let fs: Vec<f64> = (0..=n).map(|i| 0.9 + 0.1 * i as f64 / n as f64).collect();
    let (fw, worst) = dense_extremum(&fs, ratio, 1.0);
    assert!(worst < 1.0 && (0.95..1.0).contains(&fw), "{worst} at {fw}");
    assert!(rel(t.margin, worst) < 1e-9, "{t:?} vs {worst} at {fw}");
    assert!((t.f.unwrap() - fw).abs() < 1e-7, "{t:?} vs {fw}");
    assert!(rel(t.measured, mdal_budget(&lp, &noise, fw).total) < 1e-9);
    // What a 100-per-decade grid (the judge's old sampling) makes of the band: a pass.
    let coarse = logspace(1e-4, 1.0, 100.0)
        .into_iter()
        .map(ratio)
        .fold(f64::INFINITY, f64::min);
    assert!(coarse > 1.0, "{coarse}");
    // The analysis reports the same refined worst TDI margin beside its point values.
    let w = &doc["tdi_worst"];
    assert_eq!(w["margin"].as_f64(), Some(t.margin));
    assert_eq!(w["f"].as_f64(), t.f);

    let txt = run(&["analyze", "--design", "lisa-mdal", "--out", &dir("t")]);
    assert_eq!(txt.status.code(), Some(3));
    let text = String::from_utf8_lossy(&txt.stdout);
    assert!(
        text.lines()
            .nth(1)
            .unwrap()
            .starts_with("verdict: UNSTABLE"),
        "{text}"
    );
    text_lists(&text, &v);
    // The LISA study report judged the same design with the same judge.
    same(
        &crate::common::shared::analysis("lisa-mdal").requirements,
        &v,
    );
}

/// grace-fo against the paper: the terminal lists the JSON's verdicts, so does the
/// reproduction report's `summary.json`, and the tuner's
/// judge (the same judge on its cheaper metrics grid and banded pulling sum) gives the same
/// names, passes and measured values: crossings and extrema to 1e-7, the pulling's banded
/// periodogram to 1e-3 (docs/tuning.md).
#[test]
fn grace_fo_text_json_and_tuner_agree() {
    let tmp = tempfile::tempdir().unwrap();
    let p = paper_path();
    let p = p.to_str().unwrap();
    let dir = |n: &str| tmp.path().join(n).to_str().unwrap().to_string();
    let j = run(&["analyze", "--requirements", p, "--json", "--out", &dir("j")]);
    assert_eq!(j.status.code(), Some(3));
    let (_, v) = json_verdicts(&j);
    let t = run(&["analyze", "--requirements", p, "--out", &dir("t")]);
    assert_eq!(t.status.code(), Some(3));
    text_lists(&String::from_utf8_lossy(&t.stdout), &v);

    // The report judged the same design against the same file with the same judge.
    let rep = crate::common::shared::summary(crate::common::shared::reproduced());
    let rv: Vec<Verdict> = serde_json::from_value(rep["requirements"].clone()).unwrap();
    same(&rv, &v);

    let sys = crate::common::shared::system("grace-fo");
    let req = Requirements::load(std::path::Path::new(p)).unwrap();
    let (_, tv) = metrics_judged(&sys, &MetricSettings::with_shipped_day().unwrap(), &req);
    let tv = tv.unwrap();
    assert_eq!(
        tv.iter().map(|x| &x.name).collect::<Vec<_>>(),
        v.iter().map(|x| &x.name).collect::<Vec<_>>()
    );
    for (a, b) in tv.iter().zip(&v) {
        let tol = if a.name == "max_pulling_hz" {
            1e-3
        } else {
            1e-7
        };
        assert!(rel(a.measured, b.measured) <= tol, "{a:?} vs {b:?}");
        assert_eq!((a.pass, &a.key), (b.pass, &b.key), "{a:?} vs {b:?}");
    }
}

/// An unknown key is refused naming `requirements.KEY` (a file, a design's table, the
/// command), and so is a requirement the scan cannot define, before the scan runs.
#[test]
fn unknown_and_unsupported_keys_are_named() {
    let e = Requirements::from_toml_str("[requirements]\nmax_wobble = 1.0\n", "r.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("r.toml: requirements.max_wobble"), "{e}");
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let out = d.join("x").to_str().unwrap().to_string();
    std::fs::write(d.join("bad.toml"), "[requirements]\nmax_wobble = 1.0\n").unwrap();
    let o = run(&[
        "analyze",
        "--requirements",
        d.join("bad.toml").to_str().unwrap(),
        "--out",
        &out,
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("requirements.max_wobble"));
    let design = format!(
        "{}\n[requirements]\nmax_wobble = 1.0\n",
        armlock::design::Design::load("grace-fo")
            .unwrap()
            .source_text
    );
    std::fs::write(d.join("g.toml"), design).unwrap();
    let o = run(&[
        "analyze",
        "--design",
        d.join("g.toml").to_str().unwrap(),
        "--out",
        &out,
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("max_wobble"));
    for key in ["min_nulls_bridged = 5", "max_pulling_hz = 1e6"] {
        std::fs::write(d.join("s.toml"), format!("[requirements]\n{key}\n")).unwrap();
        let o = run(&[
            "analyze",
            "--design",
            "lisa-mdal",
            "--requirements",
            d.join("s.toml").to_str().unwrap(),
            "--out",
            &out,
        ]);
        assert_eq!(o.status.code(), Some(2));
        let e = String::from_utf8_lossy(&o.stderr);
        let name = key.split(' ').next().unwrap();
        assert!(e.contains(&format!("requirements.{name}")), "{e}");
    }
}

/// Two-arm `analyze` honours `--f-min` and `--per-decade` (the scan starts and steps as
/// told; the count of crossings and encirclements, a property of the loop, is unchanged),
/// refuses `--f-max` and an `--f-min` where |L| >= 1/2 naming the option, and `-v` lists
/// every crossing the scan kept (its `worst_k`), 5 without.
#[test]
fn two_arm_analyze_options_and_verbose() {
    let tmp = tempfile::tempdir().unwrap();
    let out = |n: &str| tmp.path().join(n).to_str().unwrap().to_string();
    let short = [
        "analyze",
        "--design",
        "lisa-mdal-e",
        "--set",
        "arms.0.tau_s=0.5",
        "--set",
        "arms.1.tau_s=0.53",
    ];
    let with = |extra: &[&str], dir: &str| {
        let mut a: Vec<String> = short.iter().map(|s| s.to_string()).collect();
        a.extend(extra.iter().map(|s| s.to_string()));
        a.extend(["--out".to_string(), out(dir)]);
        armlock().args(&a).output().unwrap()
    };
    let doc = |o: &Output| -> serde_json::Value {
        // 0, or 3 when one of the design's own requirements fails.
        assert!(
            matches!(o.status.code(), Some(0 | 3)),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let base = doc(&with(&["--json"], "a"));
    let told = doc(&with(
        &["--json", "--f-min", "1e-7", "--per-decade", "120"],
        "b",
    ));
    assert_eq!(base["settings"]["f_min"].as_f64(), Some(1e-8));
    assert_eq!(told["settings"]["f_min"].as_f64(), Some(1e-7));
    assert_eq!(told["settings"]["points_per_decade"].as_f64(), Some(120.0));
    for k in ["crossings", "encirclements"] {
        assert_eq!(base["scan"][k], told["scan"][k], "{k}");
    }
    let lo = |d: &serde_json::Value| d["scan"]["lower_ugf"]["f"].as_f64().unwrap();
    assert!(rel(lo(&told), lo(&base)) < 1e-9);
    let o = with(&["--f-max", "10"], "c");
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--f-max"));
    let o = with(&["--f-min", "1"], "d");
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--f-min"));

    let worst = base["scan"]["worst"].as_array().unwrap();
    assert!(worst.len() > 5);
    let listed = |o: &Output| {
        let t = String::from_utf8_lossy(&o.stdout).into_owned();
        let n = worst
            .iter()
            .filter(|c| {
                let f = c["f"].as_f64().unwrap();
                t.contains(&format!("deg at {f:.6e} Hz"))
            })
            .count();
        (n, t)
    };
    let (n, t) = listed(&with(&["-v"], "e"));
    assert_eq!(n, worst.len(), "{t}");
    assert!(t.lines().nth(1).unwrap().starts_with("verdict: "), "{t}");
    let (n, t) = listed(&with(&[], "f"));
    assert_eq!(n, 5, "{t}");
}
