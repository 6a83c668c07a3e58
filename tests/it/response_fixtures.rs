//! Against an independent numpy computation (`fixtures/response/make_fixtures.py`, Table II
//! typed in there): the presets' responses to 1e-9 relative, and the figures of merit against
//! a brute-force dense grid (no root finder) to tolerances that follow from that grid's
//! spacing (stated below).

use crate::common::response::*;
use armlock::response::{stability_margins, Loop, MarginSettings};
use num_complex::Complex64;

fn fixture(name: &str) -> String {
    let p = format!("{}/fixtures/response/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{p}: {e}"))
}

fn check_responses(name: &str, lp: &Loop) {
    let text = fixture(&format!("{name}_response.csv"));
    let mut n = 0;
    let mut near_nulls = 0;
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|x| x.trim().parse().unwrap()).collect();
        assert_eq!(v.len(), 11);
        let f = v[0];
        let c = |i: usize| Complex64::new(v[i], v[i + 1]);
        let p = lp.point(f);
        for (what, ours, theirs) in [
            ("G", p.g, c(1)),
            ("T", p.t, c(3)),
            ("L", p.l, c(5)),
            ("1/(1+L)", p.closed, c(7)),
            ("G/(1+L)", p.controller_closed, c(9)),
        ] {
            let r = (ours - theirs).norm() / theirs.norm();
            assert!(r < 1e-9, "{name} {what} at {f} Hz: rel. error {r:e}");
        }
        n += 1;
        let k = (f * TAU).round();
        if k >= 1.0 && (f * TAU - k).abs() / k < 2e-6 {
            near_nulls += 1;
        }
    }
    assert!(n > 250, "{n} points");
    assert!(
        near_nulls >= 20,
        "{near_nulls} points within 1e-6 of a null"
    );
}

#[test]
fn preset_responses_match_numpy_to_1e9() {
    check_responses("grace-fo", &Loop::arm_locking(grace_fo(), TAU));
    check_responses("table2", &Loop::arm_locking(table2(), TAU));
}

fn check_margins(name: &str, lp: &Loop) {
    let j: serde_json::Value =
        serde_json::from_str(&fixture(&format!("{name}_margins.json"))).unwrap();
    let m = stability_margins(lp, &MarginSettings::default());
    // The brute-force grid's largest step in ln f is `max_log_spacing` (~1.2e-5; the patches
    // around nulls are finer). Crossings there are interpolated linearly in (ln f, ln|L|),
    // accurate to O(step^2): 1e-6 relative in f is a safe bound. Extrema are grid points:
    // their frequency is known only to one step (3e-5 relative), their value to second order
    // in the step (1e-6 dB).
    let h = j["max_log_spacing"].as_f64().unwrap();
    assert!(h < 1.5e-5);
    let cr = j["crossings"].as_array().unwrap();
    assert_eq!(m.crossings.len(), cr.len(), "{name}: number of crossings");
    for (c, b) in m.crossings.iter().zip(cr) {
        let fb = b["f"].as_f64().unwrap();
        assert!(rel(c.f, fb) < 1e-6, "{name}: crossing {} vs {fb}", c.f);
        let ab = b["arg_l_deg"].as_f64().unwrap();
        assert!(
            (c.arg_l_deg - ab).abs() < 1e-4,
            "{name}: arg L {} vs {ab}",
            c.arg_l_deg
        );
    }
    for (ours, key) in [
        (m.peak_noise_enhancement, "peak_noise_enhancement"),
        (m.closed_loop_min, "closed_loop_min"),
        (m.open_loop_peak, "open_loop_peak"),
    ] {
        let fb = j[key]["f"].as_f64().unwrap();
        let db = j[key]["db"].as_f64().unwrap();
        assert!(
            rel(ours.f, fb) < 3.0 * h,
            "{name} {key}: f {} vs {fb}",
            ours.f
        );
        // Ours is refined: it may only be more extreme than the grid's, by O(step^2).
        assert!(
            (ours.db - db).abs() < 1e-6,
            "{name} {key}: {} dB vs {db}",
            ours.db
        );
    }
}

#[test]
fn preset_margins_match_brute_force() {
    check_margins("grace-fo", &Loop::arm_locking(grace_fo(), TAU));
    check_margins("table2", &Loop::arm_locking(table2(), TAU));
}
