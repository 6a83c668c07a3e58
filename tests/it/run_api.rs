//! The system model and the library-level run API: the loops against closed forms written
//! from the preset's numbers, the request API against the command line (same bytes), the
//! in-memory run against the written one, and the public column sink.

use armlock::design::Design;
use armlock::run::{
    self, AnalyzeRequest, DesignSource, DopplerSource, SaveRate, Seeds, SimulateRequest,
};
use armlock::sim::sink::{ch, ColumnSink, Control, Outcome, VecSink};
use armlock::sim::{Model, Simulation};
use armlock::system::System;
use armlock::Error;
use num_complex::Complex64;
use std::f64::consts::PI;
use std::path::Path;

fn grace() -> System {
    System::from_design(&Design::preset("grace-fo").unwrap()).unwrap()
}

/// `prod (s + 2 pi f)` over `f` (Hz): the zpk convention of the design files.
fn roots(s: Complex64, hz: &[f64]) -> Complex64 {
    hz.iter().map(|f| s + 2.0 * PI * f).product()
}

/// designs/grace-fo.toml's controller written out by hand:
/// `G0 G1^2 (G2 + G3) G4 G5^2`, or without the parallel G3 for the economized one.
fn grace_controller(f: f64, with_g3: bool) -> Complex64 {
    let s = Complex64::new(0.0, 2.0 * PI * f);
    let g1 = roots(s, &[0.1, 100.0]) / roots(s, &[0.7, 3.0]);
    let g2 = 251.0 / roots(s, &[1.0]);
    let branches = [
        (99.0, 50.0),
        (147.0, 105.0),
        (218.0, 221.0),
        (323.0, 463.0),
        (480.0, 972.0),
        (713.0, 2.04e3),
        (1.06e3, 4.29e3),
        (1.57e3, 9.01e3),
        (2.33e3, 1.89e4),
    ];
    let g3: Complex64 = branches.iter().map(|&(k, p)| k / roots(s, &[p])).sum();
    let g4 = 1.0 / roots(s, &[0.003, 0.003]);
    let g5 = s;
    let mid = if with_g3 { g2 + g3 } else { g2 };
    3.0 * g1 * g1 * mid * g4 * g5 * g5
}

fn close(a: Complex64, b: Complex64, rel: f64, what: &str) {
    assert!((a - b).norm() <= rel * b.norm(), "{what}: {a} vs {b}");
}

#[test]
fn system_loops_equal_the_closed_forms_of_the_preset() {
    let sys = grace();
    let tau = 1.8e-3;
    assert_eq!(sys.arms.len(), 1);
    assert_eq!(sys.arm().round_trip_s, tau);
    let lp = sys.delayed_loop();
    let le = sys
        .econ_loop()
        .expect("the preset states an economized controller");
    for f in [3e-3, 0.1, 1.0, 17.0, 300.0, 1e3 / 1.8 + 1.0, 2e4] {
        let s = Complex64::new(0.0, 2.0 * PI * f);
        let arm = 1.0 - (-s * tau).exp();
        close(
            lp.open_loop(f),
            grace_controller(f, true) * arm,
            1e-12,
            "delayed",
        );
        // T_econ = s tau (1 + s/w_z) / (1 + s/w_p)^2 with 1 kHz and 300 Hz.
        let (wz, wp) = (2.0 * PI * 1e3, 2.0 * PI * 300.0);
        let t_econ = s * tau * (1.0 + s / wz) / ((1.0 + s / wp) * (1.0 + s / wp));
        close(
            le.open_loop(f),
            grace_controller(f, false) * t_econ,
            1e-12,
            "econ",
        );
        close(
            sys.repeater_controller.eval_hz(f),
            2.0 * PI * 35e3 / s,
            1e-14,
            "repeater",
        );
        close(
            sys.actuator.eval_hz(f),
            1.0 / (1.0 + s / (2.0 * PI * 100e3)),
            1e-14,
            "actuator",
        );
    }
    let b = sys.budget_inputs();
    let laser = b.level("laser").unwrap();
    assert_eq!((laser.asd_at_1hz, laser.exponent), (40e3, -1));
    assert_eq!(laser.asd(10.0), 4e3);
    assert_eq!((b.repeater_ugf_hz, b.actuator_pole_hz), (35e3, 100e3));
    assert!(b.doppler.is_none());
}

#[test]
fn the_sim_config_is_the_system_and_a_missing_econ_controller_is_named() {
    let sys = grace();
    let cfg = sys.sim_config(Model::Econ, 3.0, 9).unwrap();
    assert_eq!(
        (cfg.sample_rate_hz, cfg.duration_s, cfg.seed),
        (4e3, 3.0, 9)
    );
    assert_eq!(cfg.tau_s, 1.8e-3);
    for f in [0.1, 10.0, 1e3] {
        close(
            cfg.controller.eval_hz(f),
            grace_controller(f, false),
            1e-12,
            "econ controller",
        );
    }
    assert_eq!(
        sys.sim_config(Model::Hifi, 1.0, 0).unwrap().sample_rate_hz,
        100e3
    );

    let text = Design::preset("grace-fo").unwrap().source_text;
    let text = text.replace("economized_controller = \"G0 * G1^2 * G2 * G4 * G5^2\"", "");
    let d = Design::from_toml_str(&text, "no-econ.toml").unwrap();
    let sys = System::from_design(&d).unwrap();
    assert!(sys.econ_loop().is_none());
    let e = sys.sim_config(Model::Econ, 1.0, 0).unwrap_err();
    assert!(matches!(e, Error::Input { .. }), "{e}");
    assert!(
        e.to_string()
            .contains("no-econ.toml: economized_controller"),
        "{e}"
    );
}

#[test]
fn stability_warnings_follow_nyquist() {
    // Table II as printed is unstable in the economized loop; the default is stable.
    let t2 = System::from_design(&Design::preset("table2").unwrap()).unwrap();
    let w = t2
        .stability_warning(Model::Econ)
        .unwrap()
        .expect("unstable");
    assert!(w.contains("table2") && w.contains("econ"), "{w}");
    assert!(grace().stability_warning(Model::Econ).unwrap().is_none());
    assert!(grace().stability_warning(Model::Hifi).unwrap().is_none());
}

fn econ_request(out: &Path) -> SimulateRequest {
    SimulateRequest {
        model: Model::Econ,
        duration_s: Some(60.0),
        seeds: Seeds::One(4),
        doppler_start_s: 100.0,
        out: out.to_path_buf(),
        ..Default::default()
    }
}

#[test]
fn the_request_api_writes_the_bytes_the_command_line_writes() {
    let dir = tempfile::tempdir().unwrap();
    let (lib, cli) = (dir.path().join("lib"), dir.path().join("cli"));
    let s = run::simulate(&econ_request(&lib), Control::default()).unwrap();
    assert!(s.completed());
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_armlock"))
        .args([
            "simulate",
            "--model",
            "econ",
            "--duration",
            "60",
            "--seed",
            "4",
            "--doppler-start",
            "100",
            "--out",
        ])
        .arg(&cli)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let a = std::fs::read(lib.join("run.npz")).unwrap();
    let b = std::fs::read(cli.join("run.npz")).unwrap();
    assert!(a.len() > 1000);
    assert!(a == b, "run.npz differs between the run API and the CLI");
}

#[test]
fn in_memory_runs_match_the_written_run_and_a_hand_built_simulation() {
    let dir = tempfile::tempdir().unwrap();
    let req = SimulateRequest {
        save_rate: SaveRate::Full,
        duration_s: Some(20.0),
        ..econ_request(dir.path())
    };
    let mem = run::simulate_in_memory(&req, Control::default()).unwrap();
    assert_eq!(mem.len(), 1);
    let m = &mem[0];
    assert_eq!(m.outcome, Outcome::Completed);
    assert_eq!((m.sample_rate_hz, m.delay_s), (4e3, 0.0));
    assert_eq!(m.columns.len(), 80_000);

    // The same run set up by hand from the system.
    let mut cfg = grace().sim_config(Model::Econ, 20.0, 4).unwrap();
    cfg.doppler = armlock::sim::DopplerInput::Series {
        series: std::sync::Arc::new(armlock::link::doppler::shipped_day().unwrap()),
        start_s: 100.0,
    };
    let mut v = VecSink::default();
    Simulation::new(&cfg)
        .unwrap()
        .run(4, &mut v, Control::default())
        .unwrap();
    assert_eq!(m.columns.column("master").unwrap(), v.channel(ch::MASTER));
    assert_eq!(m.columns.column("doppler").unwrap(), v.channel(ch::DOPPLER));

    // The written run's manifest statistics are over the same saved samples.
    let s = run::simulate(&req, Control::default()).unwrap();
    let man = s.runs[0].manifest.as_ref().unwrap();
    let x = m.columns.column("master").unwrap();
    assert_eq!(man.samples_saved, x.len() as u64);
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    assert_eq!(man.master.peak_to_peak_hz, hi - lo);
    let rms = (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
    assert!((man.master.rms_hz - rms).abs() < 1e-9 * rms);
}

#[test]
fn in_memory_decimation_and_ensembles() {
    let req = SimulateRequest {
        model: Model::Econ,
        duration_s: Some(100.0),
        seeds: Seeds::Ensemble(vec![2, 3]),
        doppler: DopplerSource::None,
        ..Default::default()
    };
    let runs = run::simulate_in_memory(&req, Control::default()).unwrap();
    assert_eq!(runs.iter().map(|r| r.seed).collect::<Vec<_>>(), [2, 3]);
    for r in &runs {
        assert_eq!(r.sample_rate_hz, 10.0); // the automatic save rate of an econ run
        assert!(r.delay_s > 0.0);
        // 400 000 samples decimated by 400: one output per 400 inputs.
        assert_eq!(r.columns.len(), 1000);
        assert!(r
            .columns
            .column("doppler")
            .unwrap()
            .iter()
            .all(|&d| d == 0.0));
    }
    assert_ne!(
        runs[0].columns.column("master_free").unwrap(),
        runs[1].columns.column("master_free").unwrap()
    );
}

#[test]
fn column_sink_keeps_n_samples_of_the_chosen_channels() {
    let mut cfg = grace().sim_config(Model::Econ, 0.5, 1).unwrap();
    cfg.lock_time_s = 0.1;
    let sim = Simulation::new(&cfg).unwrap();
    let mut cols = ColumnSink::new(&[ch::ERROR, ch::MASTER]);
    let mut all = VecSink::default();
    sim.run(1, &mut cols, Control::default()).unwrap();
    sim.run(1, &mut all, Control::default()).unwrap();
    assert_eq!(cols.len(), 2000);
    assert_eq!(cols.columns.len(), 2);
    assert_eq!(cols.column("error").unwrap(), all.channel(ch::ERROR));
    assert_eq!(cols.column("master").unwrap(), all.channel(ch::MASTER));
    assert!(cols.column("command").is_none());
    assert!(ColumnSink::all().is_empty());
}

#[test]
fn bad_requests_are_input_errors() {
    let mut req = SimulateRequest {
        overrides: vec![("link.tau_s".into(), "-2e-3".into())],
        ..Default::default()
    };
    let e = run::plan(&req).unwrap_err();
    assert!(matches!(e, Error::Input { .. }));
    assert!(e.to_string().contains("link.tau_s"), "{e}");
    req.overrides.clear();
    req.design = DesignSource::Spec("/nonexistent/x.toml".into());
    assert!(run::plan(&req).unwrap_err().to_string().contains("x.toml"));
    req.design = DesignSource::default();
    req.save_rate = SaveRate::Hz(7.0);
    req.doppler = DopplerSource::None;
    assert!(matches!(run::plan(&req), Err(Error::Input { .. })));

    let mut a = AnalyzeRequest {
        out: None,
        doppler: DopplerSource::None,
        ..Default::default()
    };
    a.settings.grid.f_min = 0.0;
    assert!(matches!(run::analyze(&a), Err(Error::Input { .. })));
}

#[test]
fn analyze_in_memory_matches_the_system() {
    let a = AnalyzeRequest {
        out: None,
        doppler: DopplerSource::None,
        design: Design::preset("grace-fo").unwrap().into(),
        ..Default::default()
    };
    let r = run::analyze(&a).unwrap();
    assert!(r.files.is_empty());
    assert_eq!(r.analysis.delayed.stable(), Some(true));
    assert_eq!(r.analysis.tau_s, 1.8e-3);
    let v: serde_json::Value = serde_json::from_str(&r.json).unwrap();
    assert_eq!(v["design"], "grace-fo");
    // The budget's master-laser term is |1/(1+L)| times the free-running 40 kHz/f.
    let b = &r.analysis.budget;
    let lp = r.system.delayed_loop();
    let i = b.f.partition_point(|&f| f < 1.0);
    let want = (1.0 / (1.0 + lp.open_loop(b.f[i]))).norm() * 40e3 / b.f[i];
    assert!((b.curve("master_laser")[i] - want).abs() < 1e-12 * want);
}
