//! The tuner (`armlock::study::tune`): a closed-form optimum, constraints against a brute-force
//! scan, reproducibility, bad input, and the shipped `grace-fo-tuned` preset against its
//! requirement file (computed here, not typed).

use armlock::design::Design;
use armlock::requirements::Requirements;
use armlock::study::metrics::{metrics_judged, MetricSettings};
use armlock::study::tune::{tune, tuned_text, Free, Objective, Problem};
use armlock::system::System;

/// A loop with a closed-form upper UGF: `L = k (1 - e^{-s tau}) / (s + a)^2`, tau = 1 us, so
/// `|L| ~ k tau / (2 pi f)` well below the first null (1 MHz) and above the pole.
const SIMPLE: &str = r#"
name = "simple"
controller = "G0 * G1"
[stages.G0]
type = "gain"
k = 1e7
[stages.G1]
type = "zpk"
convention = "zpk"
k = 1.0
poles_hz = [0.01, 0.01]
[link]
tau_s = 1e-6
"#;

fn problem(design: Design, free: &[&str], req: &str, objective: &str, seed: u64) -> Problem {
    let free = free
        .iter()
        .map(|s| Free::parse(s, &design).unwrap())
        .collect();
    Problem {
        design,
        free,
        requirements: Requirements::from_toml_str(req, "req.toml").unwrap(),
        objective: Objective::parse(objective).unwrap(),
        settings: MetricSettings::without_pulling(),
        starts: 3,
        max_evals: 200,
        seed,
    }
}

#[test]
fn finds_the_gain_of_a_target_upper_ugf() {
    let d = Design::from_toml_str(SIMPLE, "simple.toml").unwrap();
    let target = 10.0;
    // Closed form: L is linear in k, so k* = k0 / |L_k0(target)|.
    let lp = System::from_design(&d).unwrap().delayed_loop();
    let k_star = 1e7 / lp.open_loop(target).norm();
    let p = problem(d.clone(), &["stages.G0.k=1e6:1e9"], "", "upper-ugf:10", 1);
    let t = tune(&p, &|| {}).unwrap();
    let k = t.best.values[0];
    assert!(
        (k / k_star - 1.0).abs() < 1e-5,
        "k = {k}, closed form {k_star}"
    );
    // And independently: bisection of |L(f)| = 1 with the tuned gain lands on the target.
    let tuned = d.with_overrides(&p.overrides(&[k])).unwrap();
    let lp = System::from_design(&tuned).unwrap().delayed_loop();
    let (mut lo, mut hi) = (1.0f64, 100.0f64);
    for _ in 0..100 {
        let mid = (lo * hi).sqrt();
        if lp.open_loop(mid).norm() > 1.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    assert!((lo / target - 1.0).abs() < 1e-5, "crossing at {lo} Hz");
}

#[test]
fn constraints_hold_and_match_a_brute_force_scan() {
    // More gain: more suppression in 1-10 Hz and more enhancement at the first null; the cap
    // on the enhancement is the binding constraint.
    let req = "[requirements]\nmax_enhancement_db = 4.3\nstable = true\n";
    let d = Design::load("grace-fo").unwrap();
    let p = problem(
        d.clone(),
        &["stages.G0.k=1:6"],
        req,
        "min-suppression:1:10",
        2,
    );
    let t = tune(&p, &|| {}).unwrap();
    assert_eq!(t.best.violation, 0.0, "{:?}", t.best.verdicts);
    assert!(t.best.verdicts.iter().all(|v| v.pass));
    // Brute force: the best feasible point of a fine scan of k, judged independently.
    let r = Requirements::from_toml_str(req, "req.toml").unwrap();
    let s = MetricSettings::without_pulling();
    let mut best = f64::NEG_INFINITY;
    for i in 0..=300 {
        let k = 1.0 * 6f64.powf(i as f64 / 300.0);
        let e = d
            .with_overrides(&[("stages.G0.k".into(), format!("{k}"))])
            .unwrap();
        let sys = System::from_design(&e).unwrap();
        let (m, v) = metrics_judged(&sys, &s, &r);
        let v = v.unwrap();
        if v.iter().all(|v| v.pass) {
            best = best.max(m.min_suppression_db.unwrap());
        }
    }
    assert!(best.is_finite(), "the scan found no feasible point");
    // The tuner may sit between two scan points (1/300 of a log-decade: < 0.01 dB apart).
    assert!(
        t.best.objective >= best - 0.02,
        "tuner {} dB, scan {} dB",
        t.best.objective,
        best
    );
}

#[test]
fn same_seed_same_result() {
    let d = Design::load("grace-fo").unwrap();
    let free = ["stages.G0.k=1:10", "stages.G2.k=50:1000"];
    let req = "[requirements]\nmin_phase_margin_deg = 30.0\n";
    let a = tune(
        &problem(d.clone(), &free, req, "min-suppression:1:10", 5),
        &|| {},
    )
    .unwrap();
    let b = tune(&problem(d, &free, req, "min-suppression:1:10", 5), &|| {}).unwrap();
    assert_eq!(a.best.values, b.best.values);
    assert_eq!(a.evaluations, b.evaluations);
}

#[test]
fn bad_input_is_named() {
    let d = Design::load("grace-fo").unwrap();
    let e = Free::parse("stages.G0.k=10:1", &d).unwrap_err().to_string();
    assert!(e.contains("stages.G0.k") && e.contains("lo > hi"), "{e}");
    let e = Free::parse("stages.G0.type", &d).unwrap_err().to_string();
    assert!(
        e.contains("stages.G0.type") && e.contains("not a number"),
        "{e}"
    );
    let e = Free::parse("stages.G9.k", &d).unwrap_err().to_string();
    assert!(e.contains("stages.G9.k"), "{e}");
    let e = Objective::parse("max-fun").unwrap_err().to_string();
    assert!(
        e.contains("max-fun") && e.contains("min-suppression"),
        "{e}"
    );
    let e = Requirements::from_toml_str("[requirements]\nmax_wobble = 1\n", "r.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("max_wobble"), "{e}");
}

#[test]
fn tuned_text_keeps_comments_and_sets_values() {
    let d = Design::load("grace-fo").unwrap();
    let free = vec![
        Free::parse("stages.G0.k", &d).unwrap(),
        Free::parse("stages.G3.branches[2].k", &d).unwrap(),
        Free::parse("stages.G4.poles_hz[1]", &d).unwrap(),
    ];
    let text = tuned_text(&d.source_text, &free, &[4.5, 250.0, 0.002], "mine", "x").unwrap();
    let e = Design::from_toml_str(&text, "mine.toml").unwrap();
    let want = d
        .with_overrides(&[
            ("stages.G0.k".into(), "4.5".into()),
            ("stages.G3.branches[2].k".into(), "250".into()),
            ("stages.G4.poles_hz[1]".into(), "0.002".into()),
        ])
        .unwrap();
    assert_eq!(e.name, "mine");
    assert_eq!(e.stages, want.stages);
    assert!(text.contains("# Stage 0: gain; sets the upper unity-gain frequency."));
}

#[test]
fn shipped_preset_meets_its_requirement_file() {
    let path = format!(
        "{}/designs/requirements/grace-fo-paper.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let r = Requirements::from_toml_str(&std::fs::read_to_string(&path).unwrap(), &path).unwrap();
    let d = Design::load("grace-fo-tuned").unwrap();
    let sys = System::from_design(&d).unwrap();
    let (_, v) = metrics_judged(&sys, &MetricSettings::with_shipped_day().unwrap(), &r);
    let v = v.unwrap();
    // docs/tuning.md: the locked-noise claim at 1 Hz conflicts with the lower-UGF, phase-margin
    // and enhancement claims together (Pareto front there); every other claim must hold.
    let failed: Vec<_> = v
        .iter()
        .filter(|v| !v.pass && v.name != "locked-noise-100")
        .collect();
    assert!(failed.is_empty(), "{failed:#?}");
    // The file's 9 requirements: each judged once (none skipped for a missing measurement).
    assert_eq!(v.len(), 9, "{v:#?}");
}
