//! Pulling (issue 11 item 5): the single-arm rate `nu_DE / tau` against its closed form, and
//! the MDAL steady-state pulling from a Doppler series (`response::orbit_pulling`) against
//! closed forms (a cosine, a cubic) and against the low-frequency law `-(c/tbar) Delta_+'''`.

use armlock::design::Design;
use armlock::response::lisa::{pulling_responses, time_response, Input};
use armlock::response::orbit_pulling::{
    orbit_pulling, parse_orbits, shipped_orbits, steady_response, ErrorModel, TRIM_S,
};
use armlock::sensor::TwoArmLoop;
use armlock::system::System;
use num_complex::Complex64;
use std::f64::consts::PI;

fn lp(name: &str) -> TwoArmLoop {
    System::from_design(&Design::load(name).unwrap())
        .unwrap()
        .two_arm_loop()
        .unwrap()
}

/// `lim G/s^4` of the Table 7 controller from LISA.md's numbers (rad/s): the three S1 and S2
/// give `s^4 / (p1^3 p2) * g2`, S3 and S4 are unity at DC, S5(0) = sum g5k/p5k.
fn c_hand() -> f64 {
    let w = |f: f64| 2.0 * PI * f;
    let g5 = [
        1.3e-3, 3.7e-3, 4.2e-3, 16e-3, 30e-3, 69e-3, 0.11, 0.33, 0.70,
    ];
    let s5: f64 = g5
        .iter()
        .enumerate()
        .map(|(k, g)| g / w(3e-3 * 10f64.powi(k as i32)))
        .sum();
    20.0 / (w(0.8e-6).powi(3) * w(210e-6)) * (1.0 + s5)
}

#[test]
fn single_arm_pulling_rate_is_nu_de_over_tau() {
    // L = G (1 - e^{-s tau}), G = k/s: a Doppler-estimate step nu_DE reaches the laser through
    // -G/(1+L); the final-value theorem gives the ramp rate -k nu/(1 + k tau), which is
    // -nu/tau in the high-gain limit (the seed's eq. 2). |L| <= k tau < 1 keeps it stable.
    let tau = 2.0 * 5e9 / 299_792_458.0;
    let nu = 100e3;
    for ktau in [0.2, 0.5] {
        let k = ktau / tau;
        let y = |s: Complex64| -k / (s + k * (1.0 - (-s * tau).exp()));
        let t_max = 40.0 * tau;
        let r = time_response(y, Input::Step, t_max, 1 << 14);
        let at = |t: f64| {
            let i = r.t.iter().position(|&x| x >= t).unwrap();
            r.y[i] * nu
        };
        let (t1, t2) = (20.0 * tau, 35.0 * tau);
        let t1 = r.t[r.t.iter().position(|&x| x >= t1).unwrap()];
        let t2 = r.t[r.t.iter().position(|&x| x >= t2).unwrap()];
        let rate = (at(t2) - at(t1)) / (t2 - t1);
        let expect = -k * nu / (1.0 + k * tau);
        assert!(
            (rate / expect - 1.0).abs() < 1e-3,
            "k tau = {ktau}: rate {rate} vs {expect}"
        );
        // The high-gain limit of the same closed form: (1 + k tau)/(k tau) * rate = -nu/tau.
        let limit = rate * (1.0 + ktau) / ktau;
        assert!((limit * tau / nu + 1.0).abs() < 1e-3, "{limit}");
    }
    // LISA.md: 100 kHz of error pulls about 1 GHz in 4 days on a 33 s arm.
    let four_days = nu / tau * 4.0 * 86400.0;
    assert!((0.95e9..1.1e9).contains(&four_days), "{four_days}");
}

#[test]
fn mdal_steady_state_of_a_cubic_is_minus_c_beta_over_tbar() {
    // Y_+ = -G H_+/(1+L) -> -c s^3/tbar at DC, so a common Doppler error beta t^3/6 gives a
    // constant -c beta/tbar in the steady state.
    let l = lp("lisa-mdal-2.5gm");
    let tbar = l.arms().tbar();
    let yp = |s: Complex64| pulling_responses(&l, s).unwrap().0;
    let dt = 21600.0;
    let n = 2922;
    let beta = 1e-18;
    let x: Vec<f64> = (0..n)
        .map(|i| beta * (i as f64 * dt).powi(3) / 6.0)
        .collect();
    let y = steady_response(yp, dt, &x);
    let expect = -c_hand() * beta / tbar;
    let mid = y[n / 2];
    assert!((mid / expect - 1.0).abs() < 1e-4, "{mid} vs {expect}");
    // The ends ring down within TRIM_S: 1 % of the value over the trimmed span.
    let k = (TRIM_S / dt).ceil() as usize;
    for (i, v) in y.iter().enumerate().take(n - k).skip(k) {
        assert!(
            (v / expect - 1.0).abs() < 1e-2,
            "at {} d: {v} vs {expect}",
            i as f64 * dt / 86400.0
        );
    }
}

#[test]
fn mdal_steady_state_of_a_cosine_is_y_at_its_frequency_and_ignores_a_quadratic() {
    let l = lp("lisa-mdal-2.5gm");
    let yp = |s: Complex64| pulling_responses(&l, s).unwrap().0;
    let dt = 21600.0;
    let n = 2922;
    let big_t = (n - 1) as f64 * dt;
    let f0 = 3.0 / (2.0 * big_t);
    let a = 1e6;
    let x: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 * dt;
            a * (2.0 * PI * f0 * t).cos() + 3e5 - 2e-3 * t + 4e-10 * t * t
        })
        .collect();
    let y = steady_response(yp, dt, &x);
    let h = yp(Complex64::new(0.0, 2.0 * PI * f0));
    let mut worst = 0.0f64;
    for (i, v) in y.iter().enumerate() {
        let t = i as f64 * dt;
        let e = a * h.norm() * (2.0 * PI * f0 * t + h.arg()).cos();
        worst = worst.max((v - e).abs());
    }
    assert!(
        worst < 1e-6 * a * h.norm(),
        "worst {worst}, amplitude {}",
        a * h.norm()
    );
}

#[test]
fn shipped_orbit_pulling_follows_the_low_frequency_law_and_is_common_dominated() {
    let o = shipped_orbits().unwrap();
    assert_eq!(o.t.len(), 2922);
    let l = lp("lisa-mdal-2.5gm");
    let p = orbit_pulling(&l, &o, ErrorModel { fraction: 1.0 }).unwrap();
    eprintln!(
        "lisa-mdal-2.5gm: {:.1} Hz p-p (common {:.1}, differential {:.3e}) over {:.0} days",
        p.peak_to_peak_hz, p.common_ptp_hz, p.differential_ptp_hz, p.span_days
    );
    assert!(p.differential_ptp_hz < 1e-3 * p.common_ptp_hz);
    // Linear in the error fraction.
    let q = orbit_pulling(&l, &o, ErrorModel { fraction: 0.01 }).unwrap();
    assert!((q.peak_to_peak_hz / p.peak_to_peak_hz - 0.01).abs() < 1e-9);
    // The time-domain law: at these sub-uHz frequencies Y_+ = -(c/tbar) s^3 / (1 + s/p1)^3 to
    // about 1 % (the three S1 poles at p1 = 2 pi 0.8 uHz are the only roots near; S3's leads
    // shift the phase by ~0.01 rad at a 122-day period). Computed in time: a central third
    // difference of Delta_+ over 1-day steps, then three first-order low passes (trapezoid
    // recursion), against the FFT's steady state, as RMS over the trimmed span.
    let tbar = l.arms().tbar();
    let dp: Vec<f64> = (0..o.t.len())
        .map(|i| o.doppler_13[i] + o.doppler_12[i])
        .collect();
    let dt = o.t[1] - o.t[0];
    let m = (86400.0 / dt).round() as usize;
    let h = m as f64 * dt;
    let n = o.t.len();
    let mut law: Vec<f64> = (2 * m..n - 2 * m)
        .map(|i| {
            let d3 = (dp[i + 2 * m] - 2.0 * dp[i + m] + 2.0 * dp[i - m] - dp[i - 2 * m])
                / (2.0 * h * h * h);
            -c_hand() / tbar * d3
        })
        .collect();
    let tau = 1.0 / (2.0 * PI * 0.8e-6);
    for _ in 0..3 {
        let mut y = law[0];
        let mut u0 = law[0];
        for v in law.iter_mut() {
            let u1 = *v;
            y = ((2.0 * tau - dt) * y + dt * (u0 + u1)) / (2.0 * tau + dt);
            u0 = u1;
            *v = y;
        }
    }
    let k0 = (TRIM_S / dt).ceil() as usize;
    let (mut se, mut sy) = (0.0, 0.0);
    for (j, v) in law.iter().enumerate() {
        let i = j + 2 * m;
        // The recursion's start-up and the FFT's end effects are both trimmed.
        if i < 2 * k0 || i + k0 >= n {
            continue;
        }
        se += (p.common[i] - v).powi(2);
        sy += v.powi(2);
    }
    let rel = (se / sy).sqrt();
    eprintln!("orbit pulling vs the time-domain law: relative RMS difference {rel:.4}");
    assert!(rel < 0.05, "{rel}");
}

#[test]
fn bad_orbit_files_name_the_column_and_line() {
    let hdr = "# c\ntime_s,ltt_12_s,ltt_21_s,ltt_13_s,ltt_31_s,doppler_round_trip_12_hz,doppler_round_trip_13_hz\n";
    let row = |t: f64| format!("{t},8.3,8.3,8.3,8.3,1.0,2.0\n");
    let good: String = (0..20).map(|i| row(i as f64 * 10.0)).collect();
    assert!(parse_orbits(&format!("{hdr}{good}"), "o.csv").is_ok());
    let e = parse_orbits("time_s,ltt_12_s\n0,1\n", "o.csv")
        .unwrap_err()
        .to_string();
    assert!(e.contains("o.csv") && e.contains("ltt_21_s"), "{e}");
    let bad = good.replacen("8.3,1.0", "8.3,nan", 1);
    let e = parse_orbits(&format!("{hdr}{bad}"), "o.csv")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("o.csv:3") && e.contains("doppler_round_trip_12_hz"),
        "{e}"
    );
    let uneven = good.replacen("30,", "31,", 1);
    let e = parse_orbits(&format!("{hdr}{uneven}"), "o.csv")
        .unwrap_err()
        .to_string();
    assert!(e.contains("time_s") && e.contains("uniformly"), "{e}");
    let e = parse_orbits(&format!("{hdr}{}", row(0.0)), "o.csv")
        .unwrap_err()
        .to_string();
    assert!(e.contains("at least 16"), "{e}");
}

#[test]
fn lisa_figures_pass_the_plot_check() {
    let o = shipped_orbits().unwrap();
    let l = lp("lisa-mdal-2.5gm");
    let p = orbit_pulling(&l, &o, ErrorModel { fraction: 1.0 }).unwrap();
    let runs = [
        ("lisa-mdal-2.5gm".to_string(), p.clone()),
        ("lisa-mdal-e-2.5gm".to_string(), p),
    ];
    let fig = armlock::report::lisa_pulling::pulling_figure(&o, &runs);
    let pr = fig.check().unwrap();
    assert!(pr.is_empty(), "pulling figure: {pr:?}");
    let s = System::from_design(&Design::load("lisa-mdal-e").unwrap()).unwrap();
    let figs = armlock::response::lisa_figures::two_arm_figures(
        &s.two_arm_loop().unwrap(),
        &s.design.requirements,
        s.name(),
    )
    .unwrap();
    assert_eq!(figs.len(), 2);
    for (stem, f) in figs {
        let pr = f.check().unwrap();
        assert!(pr.is_empty(), "{stem}: {pr:?}");
    }
}
