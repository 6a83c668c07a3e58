//! LISA designs wired in (issue 11 items 1-4): the `[[arms]]`, `[sensor]`, `[delays]` and
//! `[requirements]` sections, the presets against LISA.md's numbers, the system's loop against
//! one built by hand from the sensor API, the GRACE-FO presets unchanged, and bad input.

use armlock::design::Design;
use armlock::response::lisa::{tdi_margin, MdalNoise};
use armlock::sensor::{crossover_fc, crossover_fd, AnySensor, Arms, Mdal, Sensor, TwoArmLoop};
use armlock::system::System;
use num_complex::Complex64;
use std::f64::consts::PI;

const C: f64 = 299_792_458.0;

fn table8_delay() -> f64 {
    5e-6 + 2e-6 + 1.0 / (2.0 * PI * 30e3)
}

fn sys(name: &str) -> System {
    System::from_design(&Design::load(name).unwrap()).unwrap()
}

/// A minimal two-arm design with `extra` appended (stages E, LP, D available).
fn two_arm(extra: &str) -> String {
    format!(
        r#"controller = "K"
[stages.K]
type = "zpk"
k = 1.0
poles_hz = [1e-3]
[stages.LP]
type = "zpk"
convention = "dc-normalized"
poles_hz = [0.5]
[stages.D]
type = "differentiator"
{extra}"#
    )
}

const ARMS: &str = "[[arms]]\ntau_s = 16.55\n[[arms]]\ntau_s = 16.805\n";

fn err(text: &str) -> String {
    Design::from_toml_str(text, "mine.toml")
        .unwrap_err()
        .to_string()
}

#[test]
fn lisa_mdal_preset_has_the_white_paper_arms_sensor_and_delays() {
    let s = sys("lisa-mdal");
    let a = s.sensor_arms;
    assert!((a.tbar() - 2.0 * 5e9 / C).abs() < 1e-9, "tbar {}", a.tbar());
    assert!(
        (2.0 * a.dtau() - 0.51).abs() < 1e-9,
        "2 dtau {}",
        2.0 * a.dtau()
    );
    assert!((s.loop_delay_s - table8_delay()).abs() < 1e-15);
    assert_eq!(s.sensor.name(), "modified-dual");
    assert!(s.needs_scan());
    // The system's loop is the one built by hand from the sensor API.
    let hand = TwoArmLoop::new(
        s.controller.clone(),
        Mdal::new(&a, None, None, None, "sensor").unwrap().into(),
        a,
        table8_delay(),
    )
    .unwrap();
    let lp = s.two_arm_loop().unwrap();
    for f in [1e-5, 3e-3, 0.7, 5.83, 123.4, 1.2e4] {
        let (x, y) = (lp.open_loop(f), hand.open_loop(f));
        assert!((x - y).norm() <= 1e-12 * y.norm(), "f = {f}: {x} vs {y}");
    }
    // The requirements LISA.md names.
    let r = &s.design.requirements;
    assert_eq!(r.min_phase_margin_deg, Some(30.0));
    assert_eq!(r.curves.len(), 2);
}

#[test]
fn the_2_5gm_crossovers_follow_tbar_and_the_controller_is_kept() {
    let (big, small) = (sys("lisa-mdal"), sys("lisa-mdal-2.5gm"));
    assert_eq!(big.controller, small.controller);
    let tbar = small.sensor_arms.tbar();
    assert!((tbar - 2.0 * 2.5e9 / C).abs() < 0.01 * tbar, "tbar {tbar}");
    let AnySensor::Mdal(m) = &small.sensor else {
        panic!("not MDAL")
    };
    assert_eq!(m.fc(), &crossover_fc(tbar));
    assert_eq!(m.fd(), &crossover_fd(tbar));
}

#[test]
fn the_2_5gm_arms_are_the_csv_hour_of_largest_mismatch() {
    // The orbit file is outside the repository; check against it where it is present.
    let path = "/work/shared/data/lisa-keplerian-2yr.csv";
    let Ok(text) = std::fs::read_to_string(path) else {
        eprintln!("skipped: {path} absent");
        return;
    };
    let mut best = (0.0f64, 0.0, 0.0);
    for line in text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("time"))
    {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let (t12, t13) = ((v[1] + v[2]) / 2.0, (v[3] + v[4]) / 2.0);
        if (t12 - t13).abs() > best.0.abs() {
            best = (t12 - t13, t13, t12);
        }
    }
    let a = sys("lisa-mdal-2.5gm").sensor_arms;
    assert!((a.tau_13 - best.1).abs() < 1e-9 && (a.tau_12 - best.2).abs() < 1e-9);
    assert!(
        (2.0 * best.0).abs() < 0.066,
        "README: 2 dtau within +-65 ms"
    );
}

#[test]
fn grace_fo_systems_are_unchanged_single_arm_loops() {
    for name in ["grace-fo", "table2"] {
        let s = sys(name);
        assert_eq!(s.loop_delay_s, 0.0);
        assert_eq!(s.sensor.name(), "single");
        assert!(!s.needs_scan());
        assert!(s.design.arms.is_empty() && s.design.sensor.is_none());
        // Single sensor on the halves of the round trip: P = 1 - exp(-s tau), the delayed loop.
        let (a, b) = (s.two_arm_loop().unwrap(), s.delayed_loop());
        for f in [1e-3, 0.03, 1.0, 277.7, 555.0, 3e4] {
            let (x, y) = (a.open_loop(f), b.open_loop(f));
            assert!((x - y).norm() <= 1e-9 * y.norm().max(1e-30), "{name} f={f}");
        }
    }
}

#[test]
fn a_design_file_e_filter_and_lengths_are_used() {
    let text = two_arm(
        "[[arms]]\nlength_m = 4.96e9\n[[arms]]\nlength_m = 5.04e9\n\
         [sensor]\nkind = \"modified-dual\"\ne = \"LP\"\n[delays]\nphasemeter_s = 2e-6\n",
    );
    let d = Design::from_toml_str(&text, "mine.toml").unwrap();
    let s = System::from_design(&d).unwrap();
    let arms = Arms::new(4.96e9 / C, 5.04e9 / C).unwrap();
    assert_eq!(s.sensor_arms, arms);
    assert_eq!(s.loop_delay_s, 2e-6);
    // E = 1/(1 + s/(2 pi 0.5 Hz)), written here independently of the stage reader.
    let wp = 2.0 * PI * 0.5;
    let e = armlock::lti::Lti::Zpk {
        k: wp,
        zeros: vec![],
        poles: vec![Complex64::new(-wp, 0.0)],
    };
    let hand = Mdal::new(&arms, Some(e), None, None, "sensor").unwrap();
    for f in [1e-3, 0.5, 2.0, 40.0] {
        let sv = Complex64::new(0.0, 2.0 * PI * f);
        let (x, y) = (s.sensor.mapping(sv), hand.mapping(sv));
        for i in 0..2 {
            assert!((x[i] - y[i]).norm() <= 1e-12 * y[i].norm(), "f={f}");
        }
    }
}

#[test]
fn bad_two_arm_input_names_the_key() {
    let cases: Vec<(String, &str)> = vec![
        (two_arm("[[arms]]\ntau_s = 0.0\n"), "arms[0].tau_s"),
        (two_arm("[[arms]]\ntau_s = -16.0\n"), "arms[0].tau_s"),
        (
            two_arm("[[arms]]\ntau_s = 16.0\n[[arms]]\ntau_s = nan\n"),
            "arms[1].tau_s",
        ),
        (two_arm("[[arms]]\ntau_s = 2e3\n"), "arms[0].tau_s"),
        (two_arm("[[arms]]\nlength_m = 1e12\n"), "arms[0].length_m"),
        (
            two_arm("[[arms]]\ntau_s = 1.0\nlength_m = 3e8\n"),
            "arms[0]",
        ),
        (two_arm("[[arms]]\n[[arms]]\n[[arms]]\n"), "arms"),
        (two_arm("[sensor]\nkind = \"dual\"\n"), "sensor.kind"),
        (
            two_arm("[[arms]]\ntau_s = 16.7\n[sensor]\nkind = \"modified-dual\"\n"),
            "sensor.kind",
        ),
        (
            two_arm(&format!("{ARMS}[sensor]\nkind = \"triple\"\n")),
            "sensor.kind",
        ),
        (
            two_arm(&format!("{ARMS}[sensor]\nkind = \"dual\"\ne = \"D\"\n")),
            "sensor.e",
        ),
        (
            two_arm(&format!(
                "{ARMS}[sensor]\nkind = \"modified-dual\"\ncrossover_c = \"D * D\"\n"
            )),
            "sensor.crossover_c",
        ),
        (
            two_arm(&format!(
                "{ARMS}[sensor]\nkind = \"modified-dual\"\ncrossover_d = \"NOPE\"\n"
            )),
            "sensor.crossover_d",
        ),
        (
            two_arm(&format!("{ARMS}[sensor]\nkind = \"common\"\ne = \"LP\"\n")),
            "sensor.e",
        ),
        (
            two_arm("[[arms]]\ntau_s = 8.0\n[[arms]]\ntau_s = 8.0\n[sensor]\nkind = \"dual\"\n"),
            "sensor.kind",
        ),
        (
            two_arm(&format!("{ARMS}[link]\ntau_s = 33.0\n")),
            "link.tau_s",
        ),
        (
            two_arm(&format!("{ARMS}[delays]\nactuator_s = -1e-6\n")),
            "delays.actuator_s",
        ),
        (
            two_arm(&format!(
                "{ARMS}[requirements]\nmin_phase_margin_deg = -3.0\n"
            )),
            "requirements.min_phase_margin_deg",
        ),
    ];
    for (text, key) in cases {
        let m = err(&text);
        assert!(m.starts_with("mine.toml"), "{m}");
        assert!(m.contains(key), "expected {key} in: {m}");
    }
}

#[test]
fn two_arm_designs_are_refused_by_the_single_arm_models() {
    // The econ model is refused; hifi runs the two-arm model (issue 11 item 6).
    let s = sys("lisa-mdal");
    let e = s
        .sim_config(armlock::sim::Model::Econ, 1.0, 1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("sensor"), "{e}");
    let c = s.sim_config(armlock::sim::Model::Hifi, 1.0, 1).unwrap();
    assert_eq!(c.model, armlock::sim::Model::TwoArm);
}

#[test]
fn lisa_mdal_analysis_judges_its_requirements() {
    // The LISA study's scan (tests/it/common/shared.rs), shared with lisa_core::lisa_mdal_scan.
    let a = crate::common::shared::analysis("lisa-mdal");
    let lp = sys("lisa-mdal").two_arm_loop().unwrap();
    // The white paper's open-loop gain at 3 mHz is about 87,000 (LISA.md section 3).
    let g3 = a.scan.named.iter().find(|g| g.f == 3e-3).unwrap();
    assert!((g3.open_loop / 87e3 - 1.0).abs() < 0.05, "{}", g3.open_loop);
    assert!((g3.open_loop - lp.open_loop(3e-3).norm()).abs() < 1e-9 * g3.open_loop);
    // UGFs near the published 4.8 uHz and 14.7 kHz.
    let (lo, hi) = (a.scan.lower_ugf.unwrap().f, a.scan.upper_ugf.unwrap().f);
    assert!((lo / 4.8e-6 - 1.0).abs() < 0.02 && (hi / 14.7e3 - 1.0).abs() < 0.02);
    // Hundreds of thousands of crossings: at least two per null interval 1/tbar from a few Hz
    // to the upper UGF for most of the band.
    assert!(
        a.scan.crossings as f64 > hi * a.tbar_s,
        "{}",
        a.scan.crossings
    );
    // Each verdict follows from the measured value and the file's limit.
    let pm = a
        .requirements
        .iter()
        .find(|v| v.name == "min_phase_margin_deg")
        .unwrap();
    assert_eq!(pm.measured, a.scan.worst[0].phase_margin_deg);
    assert_eq!(pm.pass, pm.measured >= 30.0);
    let amp = a
        .requirements
        .iter()
        .find(|v| v.name == "max_noise_amplification")
        .unwrap();
    // A steady-state requirement of a loop that is not stable fails, saying why.
    assert_eq!(amp.pass, a.scan.stable && a.scan.max_amplification <= 5.0);
    assert_eq!(amp.note.is_some(), !a.scan.stable);
    for (f, m) in &a.tdi_margins {
        assert_eq!(*m, tdi_margin(&lp, &MdalNoise::default(), *f));
    }
    // A loop with a worst phase margin of a degree or two and encirclements is the finding
    // round 1 confirmed by a closed-loop pole (tests/it/lisa_core.rs): the verdict agrees.
    assert_eq!(a.scan.stable, a.scan.encirclements == 0);
    assert!(a.text(false).contains("UNSTABLE") != a.scan.stable);
}

#[test]
fn the_lisa_study_report_writes_its_figures_and_claims() {
    // The CLI's run, shared with figures_cli::lisa_study_figures_pass_the_check (its
    // figures also pass the figure check: the run is strict).
    let study = crate::common::shared::lisa_study();
    let dir = &study.dir;
    for stem in [
        "fig19_sensors",
        "fig22_acquisition",
        "fig23_budget",
        "fig26_27_loop",
        "fig_time_domain",
    ] {
        assert!(dir.join(format!("{stem}.svg")).exists(), "{stem}");
    }
    // The files it says it wrote are the directory's, report.md among them.
    let n: usize = study
        .stdout
        .split(" (")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no file count in {:?}", study.stdout));
    assert_eq!(
        n,
        std::fs::read_dir(dir).unwrap().count(),
        "{}",
        study.stdout
    );
    assert!(study
        .stdout
        .starts_with(&format!("wrote {}", dir.join("report.md").display())));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let claims = v["claims"].as_array().unwrap();
    // Every claim carries the paper's value, ours and an agreement; a difference has a reason.
    for c in claims {
        let ag = c["agreement"].as_str().unwrap();
        assert!(["agrees", "differs", "not comparable"].contains(&ag), "{c}");
        if ag != "agrees" {
            assert!(!c["reason"].as_str().unwrap().is_empty(), "{c}");
        }
    }
    // The stability claim follows the scan's verdict.
    let stab = v["analyses"][0]["scan"]["stable"].as_bool().unwrap();
    let row = &claims[0];
    assert_eq!(row["agreement"] == "agrees", stab);
    // The time domain: a completed run of the stable design, and each band's measured ratio
    // within 4 sigma of what the start-up residual leaves of the prediction (sigma from the
    // Welch averages: sqrt(1.94 / (100 K)) for 100 flat Hann bins), the claims row saying so.
    let td = &v["time_domain"];
    assert_eq!(td["design"], "lisa-mdal-e");
    assert_eq!(td["outcome"], "completed");
    assert!(td["simulated_s_per_wall_s"].as_f64().unwrap() > 0.0);
    let k = td["welch_averages"].as_f64().unwrap();
    // 32.5 s in 1 s Hann segments half overlapped: 64 segments, ~0.95 of them independent.
    assert!((50.0..64.0).contains(&k), "{k}");
    let bands = td["bands"].as_array().unwrap();
    assert!(bands.len() >= 4);
    for b in bands {
        let (r, e, sig) = (
            b["measured_over_predicted"].as_f64().unwrap(),
            b["expected_ratio"].as_f64().unwrap(),
            b["rel_sigma"].as_f64().unwrap(),
        );
        // About the flat band's scatter (more where the band's power is uneven).
        let flat = (1.94 / (100.0 * k)).sqrt();
        assert!((0.9 * flat..3.0 * flat).contains(&sig), "{b}");
        assert!(e > 0.0 && e <= 1.0 + 1e-9, "{b}");
        assert!((r / e - 1.0).abs() < 4.0 * sig, "{b}");
    }
    let td_row = claims
        .iter()
        .find(|c| c["quantity"].as_str().unwrap().contains("by band"))
        .unwrap();
    assert_eq!(td_row["agreement"], "agrees");
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("fig_time_domain"));
    let (claims_md, req_md) = md.split_once("\n## Requirements").unwrap();
    assert_eq!(
        claims_md.matches("\n| ").count(),
        claims.len() + 1,
        "one row per claim + header"
    );
    // Each design's verdicts: a header and one row each, as summary.json has them.
    let verdicts: usize = v["analyses"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["requirements"].as_array().unwrap().len() + 1)
        .sum();
    assert_eq!(req_md.matches("\n| ").count(), verdicts);
}
