//! The presets from first principles (Table II typed in by hand, zpk convention), against
//! the rounded numbers docs/model.md reports from an independent computation ("about ..."): the
//! bands below are docs/model.md's roundings, not our output. Tight checks against an independent
//! numpy computation are in `response_fixtures.rs`.

use crate::common::response::*;
use armlock::response::{frequency_grid, nyquist, stability_margins, Loop, MarginSettings};

fn within(x: f64, lo: f64, hi: f64, what: &str) {
    assert!(x >= lo && x <= hi, "{what} = {x}, expected in [{lo}, {hi}]");
}

#[test]
fn grace_fo_figures_of_merit() {
    let lp = Loop::arm_locking(grace_fo(), TAU);
    let s = MarginSettings::default();
    let m = stability_margins(&lp, &s);
    let v = nyquist(&lp, &frequency_grid(&s.grid, &lp.nulls(s.grid.f_max))).unwrap();
    assert!(v.stable && v.encirclements == 0, "{v:?}");
    assert!(v.winding_raw.abs() < 1e-6);
    let lo = m.lower_ugf.unwrap();
    within(lo.f, 0.025, 0.035, "lower UGF (Hz), about 30 mHz");
    within(
        lo.phase_margin_deg,
        52.0,
        54.0,
        "PM at lower UGF, about 53 deg",
    );
    within(lo.arg_l_deg, 126.0, 128.0, "arg L at lower UGF, +127 deg");
    within(
        m.open_loop_peak.db,
        58.0,
        60.0,
        "open-loop peak (dB), about 59",
    );
    within(
        m.open_loop_peak.f,
        1.6,
        2.0,
        "open-loop peak f, near 1.8 Hz",
    );
    within(m.upper_ugf.unwrap().f, 2500.0, 3000.0, "upper UGF");
    within(
        m.peak_noise_enhancement.db,
        4.0,
        5.0,
        "noise enhancement, about 4.5 dB",
    );
    within(m.peak_noise_enhancement.f, 490.0, 530.0, "near 510 Hz");
    assert_eq!(m.nulls_bridged, 4, "four nulls below the upper UGF");
    // The controller's slope: about -0.9 at 200 Hz (docs/model.md), near -0.5 above 500 Hz.
    within(
        m.controller_slopes[0].slope,
        -0.95,
        -0.85,
        "slope at 200 Hz",
    );
    // Interior crossings pair up around nulls 1..4; the lower and upper UGF do not.
    assert!(lo.around_null.is_none() && m.upper_ugf.unwrap().around_null.is_none());
    let paired: Vec<f64> = m.crossings.iter().filter_map(|c| c.around_null).collect();
    assert_eq!(paired.len(), 8, "{:?}", m.crossings);
    for (i, n) in paired.chunks(2).enumerate() {
        assert!(rel(n[0], (i + 1) as f64 / TAU) < 1e-12);
    }
}

#[test]
fn table2_is_unstable_with_lower_ugf_near_1p5_mhz() {
    let lp = Loop::arm_locking(table2(), TAU);
    let s = MarginSettings::default();
    let m = stability_margins(&lp, &s);
    within(
        m.lower_ugf.unwrap().f,
        1.3e-3,
        1.7e-3,
        "table2 lower UGF, about 1.5 mHz",
    );
    let v = nyquist(&lp, &frequency_grid(&s.grid, &lp.nulls(s.grid.f_max))).unwrap();
    assert!(!v.stable);
    assert_eq!(v.encirclements, 2, "one complex pair of growing poles");
    assert!((v.winding_raw + 2.0).abs() < 1e-6);
}

#[test]
fn design_presets_match_table2_typed_in_by_hand() {
    use armlock::design::Design;
    for (name, by_hand) in [("grace-fo", grace_fo()), ("table2", table2())] {
        let d = Design::load(name).unwrap();
        let g = d.controller_lti();
        let e = d.economized_controller_lti().unwrap();
        let by_hand_econ = controller(if name == "grace-fo" { 0.7 } else { 0.07 }, false);
        for i in 0..200 {
            let f = 10f64.powf(-5.0 + i as f64 * 0.05);
            let (a, b) = (g.eval_hz(f), by_hand.eval_hz(f));
            assert!((a - b).norm() / b.norm() < 1e-12, "{name} at {f}");
            let (a, b) = (e.eval_hz(f), by_hand_econ.eval_hz(f));
            assert!((a - b).norm() / b.norm() < 1e-12, "{name} econ at {f}");
        }
        assert_eq!(d.link.tau_s, TAU);
    }
}

#[test]
fn economized_loop_crossings_and_stage3_effect() {
    use armlock::response::{analysis::econ_loop, Arm};
    let d = armlock::design::Design::load("grace-fo").unwrap();
    let le = econ_loop(&d).unwrap();
    assert!(matches!(le.arm, Arm::Rational(_)));
    let m = stability_margins(&le, &MarginSettings::default());
    assert_eq!(m.crossings.len(), 2);
    // docs/model.md: the economized loop's crossings are near 30 mHz and 240 Hz.
    within(m.crossings[0].f, 0.027, 0.033, "econ lower UGF");
    within(m.crossings[1].f, 220.0, 260.0, "econ upper UGF");
    let v = nyquist(&le, &frequency_grid(&MarginSettings::default().grid, &[])).unwrap();
    assert!(v.stable);
    // Dropping stage 3 changes the controller by up to about 0.7 dB and 14 deg below 10 Hz.
    let (g, e) = (grace_fo(), controller(0.7, false));
    let (mut max_db, mut max_deg) = (0.0f64, 0.0f64);
    for i in 0..=700 {
        let f = 10f64.powf(-6.0 + i as f64 * 0.01);
        let r = e.eval_hz(f) / g.eval_hz(f);
        max_db = max_db.max((20.0 * r.norm().log10()).abs());
        max_deg = max_deg.max(r.arg().to_degrees().abs());
    }
    within(max_db, 0.6, 0.8, "max |dB| change below 10 Hz");
    within(max_deg, 12.0, 16.0, "max phase change below 10 Hz");
}
