//! Issue 14, library side: each test reproduces an input that once crashed, hung or allocated
//! without bound, and checks the clear error (or bounded result) that replaces it.

use armlock::design::{Design, Expr};
use armlock::lti::Lti;
use armlock::response::grid::{MAX_GRID_POINTS, MAX_NULLS, MAX_TAU_S};
use armlock::response::poles::MAX_POLY_DEGREE;
use armlock::response::{
    analyze_design, arm_nulls, check_grid, frequency_grid, grid_points, growing_poles, nyquist,
    poly_roots, pulling_from_psd, pulling_from_psd_bins, Arm, GridSettings, Loop, MarginSettings,
};
use armlock::spectral::{check_varies, lpsd, welch, LpsdConfig, WelchConfig, MAX_JDES};
use num_complex::Complex64 as C;
use std::time::Instant;

const PRESET_TAIL: &str = r#"
[stages.G5]
type = "zpk"
zeros_hz = [0.0]
poles_hz = [0.001]
"#;

/// A design with `controller` over stage `G1 = [stage]` and an AC-coupling stage `G5`.
fn design(controller: &str, stage: &str) -> armlock::Result<Design> {
    let text = format!("controller = \"{controller}\"\n[stages.G1]\n{stage}\n{PRESET_TAIL}");
    Design::from_toml_str(&text, "adversarial.toml")
}

fn int_loop(k: f64) -> Lti {
    Lti::Zpk {
        k,
        zeros: vec![],
        poles: vec![C::new(0.0, 0.0)],
    }
}

// ---- item 1: polynomial coefficients that overflow --------------------------------------

#[test]
fn poles_of_overflowing_designs_are_a_diagnostic_not_a_panic() {
    // Each of these once panicked (index out of bounds) in the pole search. The design now
    // refuses roots above 1e12 Hz and q outside 1e-6..1e6 (see the test below), so those
    // loops are built directly; a gain of 1e300 is still a legal design.
    let hz = |f: f64| C::new(-2.0 * std::f64::consts::PI * f, 0.0);
    let ac = || Lti::Zpk {
        k: 1.0,
        zeros: vec![C::new(0.0, 0.0)],
        poles: vec![hz(1e-3)],
    };
    let loops = [
        Lti::Product(vec![Lti::gain(1e300), ac()]),
        Lti::Product(vec![
            Lti::Zpk {
                k: 1.0,
                zeros: vec![],
                poles: vec![hz(1e300), hz(1e300)],
            },
            ac(),
        ]),
        // q = 1e-300: the pair's roots at -w0/(2q) overflow to -inf and 0.
        Lti::Product(vec![
            Lti::Zpk {
                k: 1e6,
                zeros: vec![],
                poles: vec![C::new(f64::NEG_INFINITY, 0.0), C::new(-0.0, 0.0)],
            },
            ac(),
        ]),
        Lti::Product(vec![
            Lti::Zpk {
                k: 1e300,
                zeros: vec![hz(1e300), hz(1e300)],
                poles: vec![hz(1e-300)],
            },
            ac(),
        ]),
    ];
    for (i, g) in loops.into_iter().enumerate() {
        let lp = Loop::arm_locking(g, 1.5e-3);
        let t = Instant::now();
        let ps = growing_poles(&lp, 6);
        let _ = nyquist(
            &lp,
            &frequency_grid(&GridSettings::default(), &lp.nulls(1e5)),
        );
        assert!(
            t.elapsed().as_secs_f64() < 60.0,
            "case {i}: {:?}",
            t.elapsed()
        );
        // Whatever was found is a root of the exact equation with Re s > 0.
        for p in &ps.poles {
            assert!(p.re > 0.0 && p.residual < 1e-6, "case {i}: {p:?}");
        }
        if let Some(msg) = &ps.diagnostic {
            assert!(msg.starts_with("cannot name poles"), "{msg}");
        }
    }
    // Through the design and the whole analysis.
    let d = design("G1 * G5", "type = \"gain\"\nk = 1e300").unwrap();
    let a = analyze_design(&d, &MarginSettings::default());
    assert!(a.delayed.growing_poles.poles.iter().all(|p| p.re > 0.0));
}

#[test]
fn non_finite_characteristic_polynomial_names_the_overflow() {
    // Stages whose product has coefficients beyond f64: 400 copies of a pole at 1e150 Hz
    // (w0 scaling cannot save a product whose constant term is k alone at 1e300 times more).
    let g = Lti::Product(
        (0..400)
            .map(|_| Lti::Zpk {
                k: 1e300,
                zeros: vec![C::new(-1e-3, 0.0)],
                poles: vec![C::new(-1e3, 0.0)],
            })
            .collect(),
    );
    let lp = Loop::arm_locking(g, 1.5e-3);
    let t = Instant::now();
    let ps = growing_poles(&lp, 6);
    assert!(t.elapsed().as_secs_f64() < 20.0);
    let msg = ps.diagnostic.expect("a diagnostic");
    assert!(msg.contains("coefficients overflow"), "{msg}");
}

#[test]
fn degree_above_the_limit_is_refused_in_bounded_time() {
    // 2000 stages in series: a polynomial of degree > MAX_POLY_DEGREE is not iterated on.
    let g = Lti::Product(
        (0..2000)
            .map(|i| Lti::Zpk {
                k: 1.0,
                zeros: vec![],
                poles: vec![C::new(-1.0 - i as f64 * 1e-3, 0.0)],
            })
            .collect(),
    );
    let lp = Loop::arm_locking(g, 1e-3);
    let t = Instant::now();
    let ps = growing_poles(&lp, 6);
    assert!(t.elapsed().as_secs_f64() < 30.0, "{:?}", t.elapsed());
    assert!(ps.degree > MAX_POLY_DEGREE);
    assert!(ps
        .diagnostic
        .expect("diagnostic")
        .contains("cannot name poles"));
}

#[test]
fn poly_roots_of_non_finite_coefficients_is_empty() {
    for bad in [f64::NAN, f64::INFINITY] {
        let p = [C::new(1.0, 0.0), C::new(bad, 0.0), C::new(1.0, 0.0)];
        assert!(poly_roots(&p).is_empty());
        let q = [C::new(1.0, 0.0), C::new(2.0, 0.0), C::new(bad, 0.0)];
        assert!(poly_roots(&q).is_empty());
    }
    // A finite one still works: (x - 2)(x + 3) = x^2 + x - 6.
    let r = poly_roots(&[C::new(-6.0, 0.0), C::new(1.0, 0.0), C::new(1.0, 0.0)]);
    assert_eq!(r.len(), 2);
    assert!(r.iter().any(|z| (z - C::new(2.0, 0.0)).norm() < 1e-12));
    assert!(r.iter().any(|z| (z + C::new(3.0, 0.0)).norm() < 1e-12));
}

#[test]
fn verdict_stands_when_poles_cannot_be_named() {
    // K e^{-sT}/s with K T = 2 > pi/2 is unstable (closed form); drown the polynomial with
    // 600 all-pass-like unity stages (degree > the limit) and the Nyquist verdict still holds.
    let tau = 1e-3;
    let k = 2.0 / tau;
    let mut f = vec![int_loop(k)];
    for _ in 0..600 {
        f.push(Lti::Zpk {
            k: 1.0,
            zeros: vec![C::new(-1.0, 0.0)],
            poles: vec![C::new(-1.0, 0.0)],
        });
    }
    let lp = Loop::new(Lti::Product(f), Arm::Unity).with_extra_delay(tau);
    let v = nyquist(&lp, &frequency_grid(&GridSettings::default(), &[])).unwrap();
    assert!(!v.stable);
    let ps = growing_poles(&lp, 6);
    assert!(ps.diagnostic.is_some());
    // The axis seeds still find the growing pair (closed form: s = a + i w with
    // K e^{-sT} = -s; its w lies between the crossover K and pi / (2T)... only check Re > 0).
    assert!(ps.poles.iter().all(|p| p.re > 0.0));
}

// ---- item 3: nested powers ---------------------------------------------------------------

#[test]
fn nested_powers_are_limited_by_their_expansion() {
    for text in [
        "(G1^64)^64",
        "((G4^64)^64)^64",
        "((((G4^64)^64)^64)^64)^64",
        "(A^40)^50 * A",
        "(A + B^2)^64 * (C^40)^50",
    ] {
        let t = Instant::now();
        let e = Expr::parse(text).unwrap_err();
        assert!(t.elapsed().as_secs_f64() < 0.1);
        assert!(e.message.contains("expands to"), "{text}: {e}");
        assert!(e.message.contains("2000"), "{text}: {e}");
    }
    // Exactly at the limit: 40 * 50 = 2000 copies.
    let e = Expr::parse("(A^40)^50").unwrap();
    assert_eq!(e.expanded_stages(), 2000);
    // Counting by hand: 1 + 2 + 2 + 1 + 2.
    let p = Expr::parse("G0 * G1^2 * (G2 + G3) * G4 * G5^2").unwrap();
    assert_eq!(p.expanded_stages(), 8);
    // Orders: G1 has 4 roots, the others 1 each: 1 + 8 + 2 + 1 + 2 = 14.
    let ord = |n: &str| if n == "G1" { 4 } else { 1 };
    assert_eq!(p.expanded_order(&ord), 14);
}

#[test]
fn nested_powers_in_a_design_name_the_controller_key() {
    let err = design("((G1^64)^64)^64 * G5", "type = \"gain\"\nk = 1.0")
        .unwrap_err()
        .to_string();
    assert!(err.contains("controller"), "{err}");
    assert!(err.contains("expands to"), "{err}");
}

// ---- item 4: grid sizes, tau and the frequency range --------------------------------------

#[test]
fn grid_point_count_bounds_the_grid() {
    // The closed-form count is an upper bound of the grid made, and close to it.
    for (tau, fmax, ppd) in [
        (1.5e-3, 1e5, 200),
        (0.05, 1e4, 50),
        (1.0, 1e3, 10),
        (0.0, 1e5, 200),
    ] {
        let s = GridSettings {
            f_max: fmax,
            points_per_decade: ppd,
            ..Default::default()
        };
        let tau = (tau > 0.0).then_some(tau);
        let nulls = tau.map_or(vec![], |t| arm_nulls(t, fmax));
        let n = frequency_grid(&s, &nulls).len() as u64;
        let est = grid_points(&s, tau);
        assert!(n <= est, "{tau:?}: {n} > {est}");
        assert!(n as f64 >= 0.3 * est as f64, "{tau:?}: {n} << {est}");
    }
}

#[test]
fn huge_tau_or_frequency_range_is_refused_before_allocating() {
    let s = GridSettings::default();
    let e = check_grid(&s, Some(1e6)).unwrap_err().to_string();
    assert!(
        e.contains("tau_s") && e.contains(&MAX_TAU_S.to_string()),
        "{e}"
    );
    let wide = GridSettings {
        f_min: 1e-300,
        f_max: 1e300,
        ..Default::default()
    };
    let e = check_grid(&wide, None).unwrap_err().to_string();
    assert!(e.contains("--f-min") && e.contains("1e-300"), "{e}");
    // A legal tau with a grid that is too dense: the count is named.
    let e = check_grid(&s, Some(MAX_TAU_S)).unwrap_err().to_string();
    assert!(
        e.contains("points") && e.contains(&MAX_GRID_POINTS.to_string()),
        "{e}"
    );
    // The default analysis of the presets is within the limits.
    for name in armlock::design::preset_names() {
        let d = Design::preset(name).unwrap();
        // LISA's 33 s arms are analysed by the null-aware scan, not on a grid.
        if armlock::system::System::from_design(&d)
            .unwrap()
            .needs_scan()
        {
            continue;
        }
        check_grid(&s, Some(d.link.tau_s)).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

#[test]
fn grid_stays_bounded_even_without_the_check() {
    let t = Instant::now();
    let nulls = arm_nulls(1e6, 1e5);
    assert!(nulls.len() as u64 <= MAX_NULLS + 1);
    let g = frequency_grid(&GridSettings::default(), &nulls);
    // The base grid, then at most one null's points past the cap.
    assert!((g.len() as u64) < MAX_GRID_POINTS + 1000, "{}", g.len());
    assert!(g.windows(2).all(|w| w[1] > w[0]));
    let wide = GridSettings {
        f_min: 1e-300,
        f_max: 1e300,
        ..Default::default()
    };
    assert!((frequency_grid(&wide, &[]).len() as u64) <= MAX_GRID_POINTS + 1);
    assert!(t.elapsed().as_secs_f64() < 20.0);
}

// ---- the PSD-based pulling estimate --------------------------------------------------------

/// Deterministic white noise (xorshift + Box-Muller), unit variance.
fn white(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut u = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        ((s >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| (-2.0 * u().ln()).sqrt() * (2.0 * std::f64::consts::PI * u()).cos())
        .collect()
}

#[test]
fn psd_bin_sum_recovers_the_variance_and_the_interpolation_does_not() {
    // A line 3.3 cycles per segment (between the first bins) on white noise: Parseval says the
    // bin sum of a density PSD is the window-weighted mean square, A^2/2 + sigma^2.
    let (n, l, fs) = (1usize << 18, 4096usize, 10.0);
    let (a, sigma) = (30.0, 1.0);
    let f0 = 3.3 * fs / l as f64;
    let w = white(n, 7);
    let x: Vec<f64> = (0..n)
        .map(|i| a * (2.0 * std::f64::consts::PI * f0 * i as f64 / fs + 0.3).sin() + sigma * w[i])
        .collect();
    let sp = welch(
        &x,
        fs,
        &WelchConfig {
            nperseg: Some(l),
            ..Default::default()
        },
    )
    .unwrap();
    // |G/(1+L)| = 1: G = 1 and an arm of zero.
    let unity = Loop::new(Lti::gain(1.0), Arm::Rational(Lti::gain(0.0)));
    let df = fs / l as f64;
    let want = (a * a / 2.0 + sigma * sigma).sqrt();
    let got = pulling_from_psd_bins(&unity, &sp.f, &sp.psd, df);
    // Tolerance: the line's windowed mean square varies by < 1e-3 between segments of 3.3
    // cycles, the noise's estimate by sqrt(2 / 127 segments) * sigma^2 / (A^2/2) ~ 3e-4.
    assert!((got / want - 1.0).abs() < 0.01, "bin sum {got} vs {want}");
    // The power-law interpolation from the first non-DC bin up (the old estimator) misses
    // the power below and between the first bins.
    let old = pulling_from_psd(&unity, &sp.f[1..], &sp.psd[1..]);
    assert!(old < 0.97 * want, "interpolated {old} vs {want}");
}

#[test]
fn psd_bin_sum_rejects_bad_bins() {
    let lp = Loop::new(Lti::gain(1.0), Arm::Unity);
    assert!(pulling_from_psd_bins(&lp, &[1.0], &[1.0], 0.0).is_nan());
    // Non-finite PSD values and negative frequencies count as nothing.
    let p = pulling_from_psd_bins(&lp, &[-1.0, 1.0, 2.0], &[4.0, 4.0, f64::NAN], 1.0);
    assert!((p - 1.0).abs() < 1e-12);
}

// ---- spectral input checks ---------------------------------------------------------------

#[test]
fn spectral_inputs_outside_the_limits_are_named() {
    let x = white(4096, 3);
    let e = welch(&x, 1e300, &WelchConfig::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("sample rate") && e.contains("1e300"), "{e}");
    let e = lpsd(
        &x,
        1.0,
        &LpsdConfig {
            jdes: MAX_JDES + 1,
            ..Default::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("Jdes") && e.contains(&MAX_JDES.to_string()),
        "{e}"
    );
    let c = vec![2.5; 1000];
    let e = check_varies(&c, "flat.csv: column 2")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("flat.csv: column 2") && e.contains("constant"),
        "{e}"
    );
    check_varies(&x, "x").unwrap();
}

// ---- item 2: the Doppler chain's allocations ----------------------------------------------

use armlock::link::doppler::{
    run_chain, ChainConfig, MAX_CHAIN_SAMPLES, MAX_FIR_TAPS, SHIPPED_DAY_CSV,
};
use armlock::link::readers::{read_file, read_str, Format, ReadOptions, MAX_FILE_BYTES};

fn csv_opts() -> ReadOptions {
    ReadOptions {
        format: Format::Csv,
        ..Default::default()
    }
}

#[test]
fn long_spans_and_high_rates_are_refused_before_allocating() {
    // Six records 1e8 s apart: 5e9 samples at 10 Hz (40 GB) were once asked for.
    let text = "time_s,range_m\n0,1e5\n1e8,1e5\n2e8,1e5\n3e8,1e5\n4e8,1e5\n5e8,1e5\n";
    let data = read_str(text, "six.csv", &csv_opts()).unwrap();
    let t = Instant::now();
    let e = run_chain(data, &ChainConfig::default())
        .unwrap_err()
        .to_string();
    assert!(t.elapsed().as_secs_f64() < 1.0);
    assert!(e.starts_with("six.csv:7"), "{e}");
    assert!(e.contains(&MAX_CHAIN_SAMPLES.to_string()), "{e}");
    // The shipped day at 1 MHz: 8.6e10 samples.
    let day = read_str(SHIPPED_DAY_CSV, "day.csv", &ReadOptions::default()).unwrap();
    let cfg = ChainConfig {
        rate_hz: 1e6,
        ..Default::default()
    };
    let e = run_chain(day.clone(), &cfg).unwrap_err().to_string();
    assert!(e.contains("1000000 Hz") && e.contains("--rate-hz"), "{e}");
    // FIR taps beyond the limit.
    let cfg = ChainConfig {
        fir_taps: 100_000_000,
        ..Default::default()
    };
    let e = run_chain(day, &cfg).unwrap_err().to_string();
    assert!(
        e.contains("fir_taps") && e.contains(&MAX_FIR_TAPS.to_string()),
        "{e}"
    );
}

#[test]
fn oversized_ranging_files_are_refused_by_size() {
    // A sparse file above the limit: refused from its size, never read.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("huge.csv");
    let f = std::fs::File::create(&p).unwrap();
    f.set_len(MAX_FILE_BYTES + 1).unwrap();
    let e = read_file(&p, &ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("huge.csv") && e.contains(&MAX_FILE_BYTES.to_string()),
        "{e}"
    );
}

// ---- item 7: run lengths -----------------------------------------------------------------

#[test]
fn absurd_durations_are_refused() {
    use armlock::sim::config::MAX_RUN_SAMPLES;
    let d = Design::preset("grace-fo").unwrap();
    let c = armlock::sim::SimConfig::from_design(&d, armlock::sim::Model::Econ, 1e30, 1).unwrap();
    let e = c.validate().unwrap_err().to_string();
    assert!(
        e.contains("duration_s") && e.contains(&format!("{MAX_RUN_SAMPLES:e}")),
        "{e}"
    );
    // A legal one still validates.
    let c = armlock::sim::SimConfig::from_design(&d, armlock::sim::Model::Econ, 100.0, 1).unwrap();
    c.validate().unwrap();
}

// ---- item 15: a truncated last record ----------------------------------------------------

#[test]
fn a_truncated_last_record_is_dropped_with_a_note() {
    let full = SHIPPED_DAY_CSV.trim_end();
    let n_lines = full.lines().count();
    // Cut the last record in the middle of its range value, as a copy cut short would.
    let last = full.lines().last().unwrap();
    let cut = full.len() - last.len() + last.rfind(',').unwrap() + 4;
    let truncated = &full[..cut];
    let without = &full[..full.len() - last.len()];
    let o = ReadOptions::default();
    let a = read_str(truncated, "cut.csv", &o).unwrap();
    let b = read_str(without, "cut.csv", &o).unwrap();
    assert_eq!(a.values, b.values);
    assert_eq!(a.t_s, b.t_s);
    let note = a
        .report
        .notes
        .iter()
        .find(|n| n.contains("truncated"))
        .unwrap();
    assert!(note.starts_with(&format!("line {n_lines}:")), "{note}");
    // The complete file without a final newline keeps its last record.
    let c = read_str(full, "full.csv", &o).unwrap();
    assert_eq!(c.values.len(), b.values.len() + 1);
    assert!(c.report.notes.iter().all(|n| !n.contains("truncated")));
    // A generic CSV whose last record lost a field: rejected, naming the line.
    let text = "time_s,range_m\n0,100.5\n1,100.6\n2,100.7\n3,100.8\n4,100.9\n5";
    let e = read_str(text, "g.csv", &csv_opts())
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("g.csv:7") && e.contains("fields"), "{e}");
}

// ---- item 16: byte-order marks -----------------------------------------------------------

#[test]
fn a_byte_order_mark_is_skipped_by_every_reader() {
    let kbr = include_str!("../../fixtures/doppler/KBR1B_2023-06-01_Y_04.txt");
    let csv = "time_s,range_m\n0,100.5\n1,100.6\n2,100.7\n3,100.8\n4,100.9\n";
    for (text, name) in [(SHIPPED_DAY_CSV, "day"), (csv, "csv"), (kbr, "kbr")] {
        let plain = read_str(text, name, &ReadOptions::default()).unwrap();
        let bom = read_str(&format!("\u{feff}{text}"), name, &ReadOptions::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(plain.values, bom.values, "{name}");
        assert_eq!(plain.report.format, bom.report.format, "{name}");
    }
    let d = Design::preset("grace-fo").unwrap();
    let b = Design::from_toml_str(&format!("\u{feff}{}", d.source_text), "bom.toml").unwrap();
    assert_eq!(b.controller, d.controller);
}

// ---- item 17: finite but absurd values ---------------------------------------------------

#[test]
fn unphysical_ranges_and_rates_name_the_line_and_value() {
    let text = "time_s,range_m\n0,1e5\n1,1e5\n2,1e300\n3,1e5\n4,1e5\n";
    let e = read_str(text, "r.csv", &csv_opts())
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("r.csv:4") && e.contains("1e300"), "{e}");
    let text = "time_s,range_rate_m_s\n0,1\n1,1\n2,3e8\n3,1\n4,1\n";
    let e = read_str(text, "v.csv", &csv_opts())
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("v.csv:4") && e.contains("range rate"), "{e}");
    // Ranges each legal, but a jump of 1e9 m in 1 s is faster than light.
    let text = "time_s,range_m\n0,1e5\n1,1e5\n2,1e9\n3,1e9\n4,1e9\n5,1e9\n";
    let data = read_str(text, "j.csv", &csv_opts()).unwrap();
    let e = run_chain(data, &ChainConfig::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("j.csv:4") && e.contains("light speed"), "{e}");
}

#[test]
fn unphysical_design_values_name_the_key() {
    let e = design("G1 * G5", "type = \"zpk\"\npoles_hz = [1e300]")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("stages.G1.poles_hz[0]") && e.contains("1e300"),
        "{e}"
    );
    let e = design(
        "G1 * G5",
        "type = \"zpk\"\npoles_hz = [{ f_hz = 1.0, q = 1e-300 }]",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains(".q") && e.contains("1e-300"), "{e}");
    let text = format!(
        "controller = \"G1 * G5\"\n[link]\ntau_s = 1e6\n[stages.G1]\ntype = \"gain\"\nk = 1.0\n{PRESET_TAIL}"
    );
    let e = Design::from_toml_str(&text, "t.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("link.tau_s") && e.contains("1000"), "{e}");
    // 2001 poles once expanded: G1 has 23 poles, 87 copies.
    let poles = vec!["1.0"; 23].join(", ");
    let e = design(
        "(G1^29)^3 * G5",
        &format!("type = \"zpk\"\npoles_hz = [{poles}]"),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("controller") && e.contains("2003 poles and zeros"),
        "{e}"
    );
}
