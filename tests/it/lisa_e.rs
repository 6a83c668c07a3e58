//! Our own E (issue 11 item 2's follow-up, designs/lisa-mdal-e.toml): the MDAL loop with a
//! 0.3 Hz low-pass E is stable by the scan's exact Nyquist count, and independently by the
//! argument principle (no zero of 1 + L(s) in right-half-plane rectangles around the first
//! and third dual-sensor nulls, where E = 1 has its growing pole).

use armlock::design::Design;
use armlock::sensor::{AnySensor, TwoArmLoop};
use armlock::system::System;
use num_complex::Complex64;
use std::f64::consts::PI;

fn sys(name: &str) -> System {
    System::from_design(&Design::load(name).unwrap()).unwrap()
}

/// Change of arg(1 + L) along the segment a -> b, subdivided until each piece turns less
/// than 0.3 rad (so the unwrapping cannot skip a turn).
fn arg_change(lp: &TwoArmLoop, a: Complex64, b: Complex64, fa: Complex64, depth: u32) -> f64 {
    let fb = 1.0 + lp.parts(b).2;
    let d = (fb / fa).arg();
    if d.abs() < 0.3 || depth > 40 {
        return d;
    }
    let m = 0.5 * (a + b);
    let fm = 1.0 + lp.parts(m).2;
    arg_change(lp, a, m, fa, depth + 1) + arg_change(lp, m, b, fm, depth + 1)
}

/// Zeros of 1 + L inside the rectangle `re` x `2 pi f` (counter-clockwise contour).
fn zeros_in(lp: &TwoArmLoop, re: [f64; 2], f: [f64; 2]) -> f64 {
    let c = [
        Complex64::new(re[0], 2.0 * PI * f[0]),
        Complex64::new(re[1], 2.0 * PI * f[0]),
        Complex64::new(re[1], 2.0 * PI * f[1]),
        Complex64::new(re[0], 2.0 * PI * f[1]),
    ];
    let mut total = 0.0;
    for k in 0..4 {
        let (a, b) = (c[k], c[(k + 1) % 4]);
        let n = 4000;
        for i in 0..n {
            let s0 = a + (b - a) * (i as f64 / n as f64);
            let s1 = a + (b - a) * ((i + 1) as f64 / n as f64);
            total += arg_change(lp, s0, s1, 1.0 + lp.parts(s0).2, 0);
        }
    }
    total / (2.0 * PI)
}

#[test]
fn our_e_preset_keeps_the_loop_and_adds_a_low_pass_e() {
    let (e, one) = (sys("lisa-mdal-e"), sys("lisa-mdal"));
    assert_eq!(e.controller, one.controller);
    assert_eq!(e.sensor_arms, one.sensor_arms);
    assert_eq!(e.loop_delay_s, one.loop_delay_s);
    let lp = e.two_arm_loop().unwrap();
    let AnySensor::Mdal(m) = lp.sensor() else {
        panic!("not MDAL")
    };
    // E = 1/(1 + s/(2 pi 0.3)): unity at DC, 1/sqrt(2) at 0.3 Hz.
    let at = |f: f64| m.e().eval(Complex64::new(0.0, 2.0 * PI * f));
    assert!((at(1e-6) - 1.0).norm() < 1e-5);
    assert!((at(0.3).norm() - 0.5f64.sqrt()).abs() < 1e-12);
}

#[test]
fn our_e_makes_the_mdal_loop_stable_by_two_counts() {
    let s = sys("lisa-mdal-e");
    let a = crate::common::shared::analysis("lisa-mdal-e");
    eprint!("{}", a.text(false));
    assert!(
        a.scan.stable && a.scan.encirclements == 0,
        "{}",
        a.text(false)
    );
    let worst = a.scan.worst[0];
    assert!(worst.phase_margin_deg > 30.0, "{worst:?}");
    assert!(a
        .requirements
        .iter()
        .any(|v| v.name == "min_phase_margin_deg" && v.pass));
    // The argument principle around the first and third nulls, 1/(2 dtau) and 3/(2 dtau),
    // where E = 1 has its lowest margins and its growing pole (5.6e-6 + 36.64i rad/s).
    let re = [1e-7, 2.0];
    let bands = [[1.75, 2.2], [5.6, 6.1]];
    let lp = s.two_arm_loop().unwrap();
    for f in bands {
        let z = zeros_in(&lp, re, f);
        eprintln!("our E: zeros of 1+L in Re {re:?} x {f:?} Hz: {z:.3}");
        assert!(z.abs() < 0.01, "{z} zeros at {f:?} Hz");
    }
    // The same count finds E = 1's pole (so it can fail).
    let one = sys("lisa-mdal").two_arm_loop().unwrap();
    let z = zeros_in(&one, re, bands[1]);
    eprintln!(
        "E = 1: zeros of 1+L in Re {re:?} x {:?} Hz: {z:.3}",
        bands[1]
    );
    assert!(z.round() >= 1.0 && (z - z.round()).abs() < 0.01, "{z}");
}
