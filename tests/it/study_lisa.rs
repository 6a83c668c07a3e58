//! Design studies of two-arm designs (issue 11): a sweep row is `analyze`'s scan of the same
//! loop (it once was the single-arm loop's grid margins: 173 034 crossings and "undecided"
//! where `analyze` counts 312 526 and says stable), and `--vary arms.N.tau_s` reaches the
//! arms.

use armlock::design::Design;
use armlock::response::db;
use armlock::response::scan::ScanSettings;
use armlock::study::metrics::{design_metrics, MetricSettings, Status};
use armlock::system::System;

/// lisa-mdal-e's controller and sensor on 0.5 s arms (the crossover filters follow tbar):
/// ~10^4 crossings, a fast scan.
fn short_arms(tau_12: f64) -> Design {
    Design::preset("lisa-mdal-e")
        .unwrap()
        .with_overrides(&[
            ("arms.0.tau_s".into(), "0.5".into()),
            ("arms.1.tau_s".into(), tau_12.to_string()),
        ])
        .unwrap()
}

#[test]
fn a_sweep_row_of_a_two_arm_design_is_the_scan_of_analyze() {
    let d = short_arms(0.53);
    let m = design_metrics(&d, &MetricSettings::without_pulling());
    let sys = System::from_design(&d).unwrap();
    let a = armlock::run::analyze::two_arm(
        &sys,
        &ScanSettings::default(),
        &sys.design.requirements,
        &|_, _| {},
    )
    .unwrap();
    let s = &a.scan;
    assert!(
        s.crossings > 1000,
        "a loop with many nulls: {}",
        s.crossings
    );
    assert_eq!(m.crossings, Some(s.crossings as usize));
    assert_eq!(m.stable, Some(s.stable));
    assert_eq!(
        m.status,
        if s.stable {
            Status::Ok
        } else {
            Status::Unstable
        }
    );
    assert_eq!(m.lower_ugf_hz, s.lower_ugf.map(|c| c.f));
    assert_eq!(m.upper_ugf_hz, s.upper_ugf.map(|c| c.f));
    assert_eq!(m.min_pm_deg, s.worst.first().map(|c| c.phase_margin_deg));
    assert_eq!(m.max_enhancement_db, Some(db(s.max_amplification)));
    // The single-arm fields that do not apply are empty, not made up.
    assert_eq!(
        (m.pulling_hz, m.nulls_bridged, m.efold_s),
        (None, None, None)
    );
}

#[test]
fn varying_an_arm_changes_the_loop_it_scans() {
    // Arm 12's round trip sets where its nulls lie: moving it moves the crossings around
    // them, so the scanned row must change (it did not when the row came from the single
    // arm's loop).
    let settings = MetricSettings::without_pulling();
    let (a, b) = (
        design_metrics(&short_arms(0.53), &settings),
        design_metrics(&short_arms(0.56), &settings),
    );
    let sys = System::from_design(&short_arms(0.56)).unwrap();
    assert_eq!(sys.two_arm_loop().unwrap().arms().tau_12, 0.56);
    assert_ne!(a.crossings, b.crossings);
    assert_ne!(a.min_pm_hz, b.min_pm_hz);
}
