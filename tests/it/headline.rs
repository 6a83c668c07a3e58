//! The headline's conflict and the sweep's time-domain locked ASD:
//! - the locked-noise floor against its closed form and against the budget of several
//!   master controllers (it must lie below every one of them, and its controller-free part
//!   must be the same for all);
//! - the sweep's time-domain locked ASD against the noise budget's prediction, within the
//!   Welch estimate's chi-squared statistics (econ and hifi), including a 60 s run whose
//!   old estimate leaked the pulled Doppler into the band (1.25 kHz/rtHz instead of 25);
//! - `--json` of sweep, tune and compare.

use armlock::design::Design;
use armlock::requirements::Requirements;
use armlock::response::noise_budget;
use armlock::run::DesignSource;
use armlock::sim::Model;
use armlock::study::floor::{conflict, locked_noise_floor};
use armlock::study::metrics::MetricSettings;
use armlock::study::time::{locked_spectrum, TimeSettings};
use armlock::study::{sweep, Axis, Grid, SweepRequest};
use armlock::system::System;
use std::f64::consts::PI;

fn logf(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..=n)
        .map(|i| lo * (hi / lo).powf(i as f64 / n as f64))
        .collect()
}

#[test]
fn floor_is_the_closed_form_and_below_every_controller() {
    let base = Design::load("grace-fo").unwrap();
    let f = logf(0.5, 200.0, 300);
    let sys0 = System::from_design(&base).unwrap();
    let fl = locked_noise_floor(&sys0, &f);
    // Closed form at 1 Hz, by hand: laser 40 kHz/rtHz, repeater residual s/(s + 2 pi 35 kHz)
    // (actuator and shot noise below 1e-4 of it), over |1 - e^{-s tau}| = 2 sin(pi f tau).
    let i1 = f.iter().position(|&x| (x - 1.0).abs() < 0.02).unwrap();
    let x = f[i1];
    let hand = 40e3 / x * (x / (x * x + 35e3f64.powi(2)).sqrt()) / (2.0 * (PI * x * 1.8e-3).sin());
    assert!(
        (fl.over_arm[i1] / hand - 1.0).abs() < 1e-4,
        "{} vs {hand}",
        fl.over_arm[i1]
    );
    // At 1 Hz exactly the floor is above 100 Hz/rtHz: the claim cannot hold.
    let one = locked_noise_floor(&sys0, &[1.0]);
    assert!(
        one.bound[0] > 100.0 && one.bound[0] < 102.0,
        "{}",
        one.bound[0]
    );
    for (key, vals) in [
        ("stages.G0.k", ["0.3", "1", "3", "10", "30"]),
        ("stages.G2.k", ["25", "100", "251", "800", "2500"]),
    ] {
        for v in vals {
            let d = base.with_overrides(&[(key.into(), v.into())]).unwrap();
            let sys = System::from_design(&d).unwrap();
            let lp = sys.delayed_loop();
            let b = noise_budget(&lp, &sys.budget_inputs(), &f);
            for (i, &fi) in f.iter().enumerate() {
                let p = lp.point(fi);
                // C from this controller's budget: the non-master-laser terms over |G/(1+L)|,
                // times |G|/|L| = 1/|T|.
                let rest = (b.total[i].powi(2) - b.curve("master_laser")[i].powi(2))
                    .max(0.0)
                    .sqrt();
                let c = rest / (p.controller_closed.norm() * (2.0 * (PI * fi * 1.8e-3).sin()));
                assert!(
                    (c / fl.over_arm[i] - 1.0).abs() < 1e-6,
                    "{key}={v} at {fi} Hz: {c} vs {}",
                    fl.over_arm[i]
                );
                assert!(
                    b.total[i] >= fl.bound[i] * (1.0 - 1e-9),
                    "{key}={v} at {fi} Hz: total {} below the floor {}",
                    b.total[i],
                    fl.bound[i]
                );
            }
        }
    }
}

#[test]
fn paper_curve_conflicts_with_the_floor_near_1_hz() {
    let text = std::fs::read_to_string("designs/requirements/grace-fo-paper.toml").unwrap();
    let r = Requirements::from_toml_str(&text, "grace-fo-paper.toml").unwrap();
    let c = r.curves[0].resolve("curves[0]").unwrap();
    for name in ["grace-fo", "grace-fo-tuned"] {
        let sys = System::from_design(&Design::load(name).unwrap()).unwrap();
        let k = conflict(&sys, &c);
        assert!(k.worst_ratio > 1.0, "{name}: {k:?}");
        assert!((k.worst_hz - 1.0).abs() < 1e-9, "{name}: {k:?}");
        let (lo, hi) = k.above.unwrap();
        // Where the floor crosses 100: bisection on the closed form C(f) = 100 (the bound
        // is C to 1e-5 here).
        let cf = |x: f64| {
            40e3 / x * (x / (x * x + 35e3f64.powi(2)).sqrt()) / (2.0 * (PI * x * 1.8e-3).sin())
        };
        let (mut a, mut b) = (1.0, 2.0);
        for _ in 0..60 {
            let m = 0.5 * (a + b);
            if cf(m) > 100.0 {
                a = m;
            } else {
                b = m;
            }
        }
        assert!((lo - 1.0).abs() < 1e-9, "{name}: from {lo}");
        assert!(
            (hi / a - 1.0).abs() < 2e-3,
            "{name}: to {hi}, closed form {a}"
        );
    }
}

fn time_request(
    design: &str,
    model: &str,
    duration: f64,
    seeds: Vec<u64>,
    band: (f64, f64),
) -> SweepRequest {
    let d = Design::load(design).unwrap();
    let k = armlock::study::tune::value_of(&d.source_text, "stages.G0.k").unwrap();
    SweepRequest {
        design: DesignSource::Spec(design.into()),
        overrides: Vec::new(),
        grid: Grid::new(vec![Axis::parse(&format!("stages.G0.k={k}:{k}:1")).unwrap()]).unwrap(),
        settings: MetricSettings::without_pulling(),
        time: Some(TimeSettings {
            model: model.into(),
            duration_s: duration,
            seeds,
            band,
        }),
        shard: None,
    }
}

/// The sweep's locked ASD (mean over the band's bins) against the prediction's mean over
/// the same bins: each bin's ASD has a relative standard deviation of about
/// `1/sqrt(2 nu)` (`nu` its degrees of freedom); Hann with 50 % overlap correlates
/// neighbours, so count half the bins as independent. 5 sigma.
fn check_time(design: &str, model: &str, duration: f64, seeds: Vec<u64>, band: (f64, f64)) {
    let req = time_request(design, model, duration, seeds.clone(), band);
    let r = sweep(&req, &|_| {}).unwrap();
    let t = r.rows[0].time.clone().unwrap();
    let (m, p) = (t.locked_asd_hz.unwrap(), t.predicted_asd_hz.unwrap());
    // The prediction, independently: the same bins' budget.
    let d = Design::load(design).unwrap();
    let sys = System::from_design(&d).unwrap();
    let run = armlock::run::simulate_in_memory(
        &armlock::run::SimulateRequest {
            design: d.clone().into(),
            model: if model == "hifi" {
                Model::Hifi
            } else {
                Model::Econ
            },
            duration_s: Some(duration),
            seeds: armlock::run::Seeds::Ensemble(seeds),
            doppler: armlock::run::DopplerSource::Shipped,
            save_rate: armlock::run::SaveRate::Hz((band.1 / 0.4 * 1.25).max(10.0)),
            ..Default::default()
        },
        Default::default(),
    )
    .unwrap();
    let tails: Vec<&[f64]> = run
        .iter()
        .map(|x| {
            let c = x.columns.column("master").unwrap();
            &c[c.len() / 5..]
        })
        .collect();
    let mdl = if model == "hifi" {
        Model::Hifi
    } else {
        Model::Econ
    };
    let s = locked_spectrum(&tails, run[0].sample_rate_hz, band, &sys, mdl).unwrap();
    let pred: f64 = s.predicted.iter().sum::<f64>() / s.f.len() as f64;
    assert!((pred / p - 1.0).abs() < 1e-12, "prediction {pred} vs {p}");
    let nu = s.dof.iter().sum::<f64>() / s.dof.len() as f64;
    let sigma = 1.0 / (2.0 * nu).sqrt() / ((s.f.len() as f64 / 2.0).max(1.0)).sqrt();
    assert!(
        (m / p - 1.0).abs() < 5.0 * sigma + 0.01,
        "{design} {model} {duration} s: measured {m} vs predicted {p} (sigma {sigma})"
    );
    // Per bin: the prediction inside the 99.7 % bounds at nearly every bin.
    let (lo, hi) = s.bounds(3.0);
    let inside = s
        .predicted
        .iter()
        .zip(lo.iter().zip(&hi))
        .filter(|(q, (l, h))| *q >= l && *q <= h)
        .count();
    assert!(
        inside as f64 >= 0.95 * s.f.len() as f64,
        "{design} {model}: {inside} of {} bins inside",
        s.f.len()
    );
}

#[test]
fn sweep_locked_asd_matches_the_prediction_econ() {
    check_time("grace-fo", "econ", 300.0, vec![1, 2], (1.0, 10.0));
    // 60 s used to give 1.25 kHz/rtHz (the pulled Doppler leaking through the window). At
    // 20 s the lock transient still rings after the first 20 % (measured 25 % high).
    check_time("grace-fo", "econ", 60.0, vec![3], (1.0, 10.0));
}

#[test]
fn sweep_locked_asd_matches_the_prediction_hifi() {
    check_time("grace-fo-tuned", "hifi", 60.0, vec![1], (2.0, 100.0));
}

fn armlock(args: &[&str]) -> String {
    let o = crate::common::cli::succeed(crate::common::cli::armlock().args(args), args);
    String::from_utf8(o.stdout).unwrap()
}

#[test]
fn json_on_stdout_for_sweep_tune_compare() {
    let dir = tempfile::tempdir().unwrap();
    let out = |s: &str| dir.path().join(s).display().to_string();
    let s = armlock(&[
        "sweep",
        "--vary",
        "stages.G0.k=2:4:3",
        "--no-doppler",
        "--no-figures",
        "--json",
        "--out",
        &out("s"),
    ]);
    let j: serde_json::Value = serde_json::from_str(&s).unwrap();
    assert_eq!(j["rows"].as_array().unwrap().len(), 3);
    assert_eq!(
        j,
        serde_json::from_str::<serde_json::Value>(
            &std::fs::read_to_string(out("s") + "/sweep.json").unwrap()
        )
        .unwrap()
    );
    let req = dir.path().join("req.toml");
    std::fs::write(&req, "[requirements]\nstable = true\n").unwrap();
    let s = armlock(&[
        "tune",
        "--free",
        "stages.G0.k=2:4",
        "--requirements",
        &req.display().to_string(),
        "--objective",
        "min-pm",
        "--starts",
        "2",
        "--evals",
        "20",
        "--no-doppler",
        "--json",
        "--out",
        &out("t"),
    ]);
    let j: serde_json::Value = serde_json::from_str(&s).unwrap();
    assert_eq!(j["free"][0]["key"], "stages.G0.k");
    assert!(
        j["after"]["objective"].as_f64().unwrap() >= j["before"]["objective"].as_f64().unwrap()
    );
    let s = armlock(&[
        "compare",
        "grace-fo",
        "table2",
        "--no-doppler",
        "--no-figures",
        "--json",
        "--out",
        &out("c"),
    ]);
    let _: serde_json::Value = serde_json::from_str(&s).unwrap();
}

/// The headline in the high-fidelity simulation (long: `--ignored`): grace-fo-tuned, three
/// seeds of 600 s with the shipped Doppler, saved at 250 Hz (segments of 2000 samples: bins at multiples of
/// 0.125 Hz, one exactly at 1 Hz). The measured ASD must agree with the budget's prediction within
/// the chi-squared bounds at nearly every bin of 1-100 Hz, and at 1 Hz, where the floor of
/// any master controller is above 100 Hz/rtHz, the measurement's 95 % interval must lie
/// above 100 too. Prints the table docs/tuning.md quotes.
#[test]
#[ignore]
fn hifi_600_s_locked_noise_against_the_prediction() {
    let d = Design::load("grace-fo-tuned").unwrap();
    let sys = System::from_design(&d).unwrap();
    let runs = armlock::run::simulate_in_memory(
        &armlock::run::SimulateRequest {
            design: d.clone().into(),
            model: Model::Hifi,
            duration_s: Some(600.0),
            seeds: armlock::run::Seeds::Ensemble(vec![1, 2, 3]),
            doppler: armlock::run::DopplerSource::Shipped,
            save_rate: armlock::run::SaveRate::Hz(250.0),
            ..Default::default()
        },
        Default::default(),
    )
    .unwrap();
    let tails: Vec<&[f64]> = runs
        .iter()
        .map(|x| {
            let c = x.columns.column("master").unwrap();
            &c[c.len() / 5..]
        })
        .collect();
    let s = locked_spectrum(
        &tails,
        runs[0].sample_rate_hz,
        (1.0, 100.0),
        &sys,
        Model::Hifi,
    )
    .unwrap();
    let (lo2, hi2) = s.bounds(2.0);
    let (lo3, hi3) = s.bounds(3.0);
    println!("f_hz,measured,lo95,hi95,predicted,floor");
    let floor = locked_noise_floor(&sys, &s.f);
    for (i, &f) in s.f.iter().enumerate() {
        if [
            1.0, 1.5, 2.0, 3.0, 5.0, 10.0, 20.0, 30.0, 50.0, 57.0, 70.0, 100.0,
        ]
        .iter()
        .any(|&x| (f - x).abs() < 0.06)
        {
            println!(
                "{f},{:.2},{:.2},{:.2},{:.2},{:.2}",
                s.asd[i], lo2[i], hi2[i], s.predicted[i], floor.bound[i]
            );
        }
    }
    let inside = (0..s.f.len())
        .filter(|&i| s.predicted[i] >= lo3[i] && s.predicted[i] <= hi3[i])
        .count();
    let worst = (0..s.f.len())
        .max_by(|&a, &b| s.asd[a].total_cmp(&s.asd[b]))
        .unwrap();
    println!(
        "{inside} of {} bins with the prediction inside the 99.7 % bounds; dof {:.0}; largest bin {:.2} at {} Hz",
        s.f.len(),
        s.dof[0],
        s.asd[worst],
        s.f[worst]
    );
    assert!(inside as f64 >= 0.95 * s.f.len() as f64);
    assert_eq!(s.f[0], 1.0);
    assert!(
        lo2[0] > 100.0,
        "1 Hz: {} [{}, {}]",
        s.asd[0],
        lo2[0],
        hi2[0]
    );
}

/// `tune --pareto`'s front (library): every point's worst locked noise at or above the floor
/// (the closed-form bound for any controller), a relaxed limit never worse than a tighter
/// one (continuation), the limit respected, the figure clean, bad limits named.
#[test]
fn pareto_front_respects_the_floor_and_its_limits() {
    use armlock::study::pareto::{front, Sweep};
    use armlock::study::tune::{Free, Objective, Problem};
    let design = Design::load("grace-fo").unwrap();
    let text = "[requirements]\nstable = true\nmax_enhancement_db = 6.0\n\
                [[requirements.curves]]\nname = \"n100\"\nlevel = 100.0\ncorner_hz = 0.0\npower = 1.0\nexponent = 1.0\nband_hz = [1.0, 100.0]\n";
    let p = Problem {
        free: vec![Free::parse("stages.G0.k=1:10", &design).unwrap()],
        design,
        requirements: Requirements::from_toml_str(text, "req.toml").unwrap(),
        objective: Objective::parse("locked-noise:1:100").unwrap(),
        settings: MetricSettings::without_pulling(),
        starts: 2,
        max_evals: 30,
        seed: 1,
    };
    let sweep = Sweep::parse("max_enhancement_db=4,6,9").unwrap();
    let f = front(&p, &sweep, &|| {}).unwrap();
    let floor = f.conflicts[0].floor;
    assert!(floor > 100.0, "{floor}");
    let mut last = f64::INFINITY;
    for q in &f.points {
        assert!(q.worst_noise.0 >= floor * (1.0 - 1e-9), "{q:?}");
        if q.feasible {
            assert!(q.point.metrics.max_enhancement_db.unwrap() <= q.limit + 1e-9);
            assert!(
                q.worst_noise.0 <= last * (1.0 + 1e-12),
                "{} after {last}",
                q.worst_noise.0
            );
            last = q.worst_noise.0;
        }
        assert!(!q.meets_all);
    }
    assert!(f.figure("locked-noise:1:100").check().unwrap().is_empty());
    let e = Sweep::parse("max_gain=1,2").unwrap_err().to_string();
    assert!(
        e.contains("max_gain") && e.contains("max_enhancement_db"),
        "{e}"
    );
    assert!(Sweep::parse("max_pulling_hz=1,x")
        .unwrap_err()
        .to_string()
        .contains("`x`"));
}
