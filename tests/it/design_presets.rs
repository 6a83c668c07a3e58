//! The presets against an independent numpy evaluation of Table II
//! (`fixtures/design/make_fixtures.py`), and closed-form checks of the stage conventions.

use armlock::design::{preset_names, Convention, Design, Root, Stage, ZpkStage, PRESETS};
use armlock::lti::Lti;
use num_complex::Complex64;
use std::f64::consts::PI;

/// Reads a fixture CSV `f_hz,re,im`.
fn fixture(name: &str) -> Vec<(f64, Complex64)> {
    let path = format!("{}/fixtures/design/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    text.lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[0], Complex64::new(v[1], v[2]))
        })
        .collect()
}

/// Relative error bound: 1e-9, far above f64 rounding over ~30 factors and far below any
/// misread root (a 1 ppm change in one root already shows).
fn check(lti: &Lti, name: &str) {
    let rows = fixture(name);
    assert_eq!(rows.len(), 200);
    for (f, want) in rows {
        let got = lti.eval_hz(f);
        let rel = (got - want).norm() / want.norm();
        assert!(
            rel < 1e-9,
            "{name} at {f} Hz: got {got}, want {want} (rel {rel:e})"
        );
    }
}

#[test]
fn presets_match_independent_table2_evaluation() {
    for name in ["grace-fo", "table2"] {
        let d = Design::load(name).unwrap();
        check(&d.controller_lti(), &format!("{name}.csv"));
        check(
            &d.economized_controller_lti().expect("presets state it"),
            &format!("{name}-econ.csv"),
        );
    }
}

#[test]
fn preset_table_and_names_agree() {
    assert_eq!(
        preset_names(),
        vec![
            "grace-fo",
            "table2",
            "grace-fo-tuned",
            "lisa-mdal",
            "lisa-mdal-2.5gm",
            "lisa-mdal-e",
            "lisa-mdal-e-2.5gm"
        ]
    );
    // The GRACE-FO presets state every single-arm section (the LISA ones: tests/it/lisa.rs).
    for (n, text) in PRESETS.iter().filter(|(n, _)| !n.starts_with("lisa")) {
        let d = Design::from_toml_str(text, "x.toml").unwrap();
        assert_eq!(&d.name, n);
        assert!(!d.description.is_empty());
        // A preset states every section explicitly: the file mentions each.
        for key in [
            "[link]",
            "[link.economized]",
            "[repeater]",
            "[actuator]",
            "[noise.laser]",
            "[noise.shot]",
            "[sim]",
            "economized_controller",
        ] {
            assert!(text.contains(key), "{n} lacks {key}");
        }
    }
    // The two presets differ only in stage 1's first pole.
    let a = Design::preset("grace-fo").unwrap();
    let b = Design::preset("table2").unwrap();
    for (n, s) in &a.stages {
        if n != "G1" {
            assert_eq!(Some(s), b.stages.get(n), "{n}");
        }
    }
    let pole = |d: &Design| match &d.stages["G1"] {
        Stage::Zpk(z) => z.poles_hz[0],
        s => panic!("{s:?}"),
    };
    assert_eq!(pole(&a), Root::Real(0.7));
    assert_eq!(pole(&b), Root::Real(0.07));
}

fn zpk(k: f64, convention: Convention, zeros: &[Root], poles: &[Root]) -> Lti {
    ZpkStage {
        k,
        convention,
        zeros_hz: zeros.to_vec(),
        poles_hz: poles.to_vec(),
    }
    .lti()
}

#[test]
fn dc_normalized_equals_zpk_with_rescaled_gain() {
    // zpk: k * (s + wz1)(s + wz2) / ((s + wp1)(s^2 + wp2/q s + wp2^2));
    // dc-normalized with gain k * wz1 wz2 / (wp1 wp2^2) is the same function.
    let (z1, z2, p1, p2, q) = (0.1, 100.0, 0.7, 30.0, 0.8);
    let w = |f: f64| 2.0 * PI * f;
    let zeros = [Root::Real(z1), Root::Real(z2)];
    let poles = [Root::Real(p1), Root::Pair { f_hz: p2, q }];
    let k = 2.5;
    let a = zpk(k, Convention::Zpk, &zeros, &poles);
    let b = zpk(
        k * w(z1) * w(z2) / (w(p1) * w(p2) * w(p2)),
        Convention::DcNormalized,
        &zeros,
        &poles,
    );
    for f in [1e-4, 0.01, 0.7, 3.0, 30.0, 1e3, 1e5] {
        let s = Complex64::new(0.0, w(f));
        let closed =
            k * (s + w(z1)) * (s + w(z2)) / ((s + w(p1)) * (s * s + s * w(p2) / q + w(p2) * w(p2)));
        for h in [&a, &b] {
            let got = h.eval(s);
            assert!(
                (got - closed).norm() < 1e-12 * closed.norm(),
                "f={f}: {got} vs {closed}"
            );
        }
    }
    // dc-normalized means H(0) = k (no root at the origin).
    let c = zpk(k, Convention::DcNormalized, &zeros, &poles);
    assert!((c.eval(Complex64::new(0.0, 0.0)).re - k).abs() < 1e-12 * k);
}

#[test]
fn dc_normalized_root_at_origin_is_pure_s() {
    // dc-normalized k (s) (1 + s/wz) / (1 + s/wp) with a zero at 0 Hz.
    let w = |f: f64| 2.0 * PI * f;
    let h = zpk(
        3.0,
        Convention::DcNormalized,
        &[Root::Real(0.0), Root::Real(5.0)],
        &[Root::Real(50.0), Root::Real(0.0)],
    );
    for f in [0.01, 5.0, 500.0] {
        let s = Complex64::new(0.0, w(f));
        let want = 3.0 * s * (1.0 + s / w(5.0)) / ((1.0 + s / w(50.0)) * s);
        assert!((h.eval(s) - want).norm() < 1e-12 * want.norm());
    }
}

#[test]
fn auxiliary_systems_closed_form() {
    let d = Design::default();
    let w = |f: f64| 2.0 * PI * f;
    for f in [0.1, 300.0, 1e3, 35e3, 1e5] {
        let s = Complex64::new(0.0, w(f));
        let t = s * 1.8e-3 * (1.0 + s / w(1000.0)) / ((1.0 + s / w(300.0)) * (1.0 + s / w(300.0)));
        assert!((d.econ_arm_lti().eval(s) - t).norm() < 1e-12 * t.norm());
        let r = w(35e3) / s;
        assert!((d.repeater_controller_lti().eval(s) - r).norm() < 1e-12 * r.norm());
        let a = 1.0 / (1.0 + s / w(100e3));
        assert!((d.actuator_lti().eval(s) - a).norm() < 1e-12);
    }
    assert!((d.repeater_controller_lti().eval_hz(35e3).norm() - 1.0).abs() < 1e-12);
    assert_eq!(
        d.stage_lti("G5"),
        Some(Lti::Zpk {
            k: 1.0,
            zeros: vec![Complex64::new(0.0, 0.0)],
            poles: vec![]
        })
    );
    assert_eq!(d.stage_lti("G9"), None);
}

#[test]
fn grace_fo_written_dc_normalized_gives_the_same_controller() {
    // Gains converted by make_fixtures.py (numpy), compared against the numpy zpk evaluation.
    let path = format!(
        "{}/fixtures/design/grace-fo-dc-normalized.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let d = Design::load(&path).unwrap();
    assert!(d.stages.values().all(|s| match s {
        Stage::Zpk(z) => z.convention == Convention::DcNormalized,
        Stage::Parallel { branches } => branches
            .iter()
            .all(|b| b.convention == Convention::DcNormalized),
        _ => true,
    }));
    check(&d.controller_lti(), "grace-fo.csv");
    check(&d.economized_controller_lti().unwrap(), "grace-fo-econ.csv");
}
