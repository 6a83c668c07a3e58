//! The noise-source seam: a toy source (a type implementing `NoiseSource`, defined here)
//! flows into the budget's sum, CSV and figure; the design's `[noise]` reads the registry.

use armlock::design::Design;
use armlock::noise::{NoiseSource, Paths, PowerLaw, SourceEntry, Term, KEYS};
use armlock::response::budget::BudgetSource;
use armlock::response::{noise_budget, BudgetInputs, Loop};
use armlock::system::System;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// A white 7 Hz/sqrt(Hz) sensing noise through `|G/(1+L)|`, with a reference curve.
struct Toy;

impl NoiseSource for Toy {
    const KEY: &'static str = "toy";
    const SUMMARY: &'static str = "a test source";
    const DEFAULT: PowerLaw = PowerLaw {
        asd_at_1hz: 7.0,
        exponent: 0,
    };
    const TERMS: &'static [Term] = &[
        Term {
            name: "toy_reference",
            label: "toy (free)",
            reference: true,
            dashed: false,
            transfer: |_| 1.0,
        },
        Term {
            name: "toy",
            label: "toy sensing |G/(1+L)|",
            reference: false,
            dashed: true,
            transfer: |p: &Paths| p.controller_closed,
        },
    ];
}

fn grace_fo() -> System {
    System::from_design(&Design::load("grace-fo").unwrap()).unwrap()
}

fn grid() -> Vec<f64> {
    (0..=60)
        .map(|i| 10f64.powf(-3.0 + i as f64 * 0.1))
        .collect() // 1 mHz..1 kHz
}

#[test]
fn a_toy_source_flows_into_the_budget_sum() {
    let sys = grace_fo();
    let lp: Loop = sys.delayed_loop();
    let f = grid();
    let base_in = sys.budget_inputs();
    let mut with = base_in.clone();
    with.sources.push(BudgetSource {
        entry: SourceEntry::of::<Toy>(),
        level: Some(Toy::DEFAULT),
    });
    let base = noise_budget(&lp, &base_in, &f);
    let b = noise_budget(&lp, &with, &f);
    // The registered terms come first, unchanged bit for bit; the toy's two follow.
    assert_eq!(b.curves[..base.curves.len()], base.curves[..]);
    let names: Vec<_> = b.curves.iter().map(|c| c.name).collect();
    assert_eq!(&names[names.len() - 2..], ["toy_reference", "toy"]);
    for (i, &fi) in f.iter().enumerate() {
        // The term in closed form: 7 Hz/sqrt(Hz) through |G/(1+L)|, computed from the loop.
        let want = 7.0 * lp.controller_closed(fi).norm();
        assert!(rel(b.curve("toy")[i], want) < 1e-12, "{fi} Hz");
        assert_eq!(b.curve("toy_reference")[i], 7.0);
        // The total is the root-sum-square of every non-reference term: the old total
        // with the toy added in quadrature.
        let rss: f64 = b
            .curves
            .iter()
            .filter(|c| !c.reference)
            .map(|c| c.asd[i].powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(rel(b.total[i], rss) < 1e-14, "{fi} Hz");
        let quad = base.total[i].hypot(want);
        assert!(rel(b.total[i], quad) < 1e-12, "{fi} Hz");
        // Its reference curve (7, larger than some terms) is not in the total.
        assert!(b.total[i] < (rss * rss + 49.0).sqrt() || rss > 1e9);
    }
    // A loud toy dominates, by its registered name.
    with.sources.last_mut().unwrap().level = Some(PowerLaw {
        asd_at_1hz: 1e12,
        exponent: 0,
    });
    let loud = noise_budget(&lp, &with, &f);
    assert_eq!(loud.dominant(30).0, "toy");
    // It is named in the CSV and in the figure.
    let csv = armlock::run::analyze::budget_csv(&b);
    let header = csv.lines().next().unwrap();
    assert!(
        header.contains(",toy_reference_Hz_per_rtHz,toy_Hz_per_rtHz,"),
        "{header}"
    );
    assert!(header.ends_with(",total_Hz_per_rtHz"), "{header}");
    assert_eq!(
        csv.lines().nth(1).unwrap().split(',').count(),
        1 + names.len() + 1
    );
    let svg = armlock::response::figures::budget_figure(&b, "toy")
        .to_svg_string()
        .unwrap();
    assert!(svg.contains("toy sensing |G/(1+L)|"));
}

#[test]
fn a_disabled_source_has_zero_terms_and_leaves_the_total() {
    let d = Design::load("grace-fo").unwrap();
    let off = d
        .with_overrides(&[("noise.shot.enabled".into(), "false".into())])
        .unwrap();
    let (on, off) = (
        System::from_design(&d).unwrap(),
        System::from_design(&off).unwrap(),
    );
    assert!(off.budget_inputs().level("shot").is_none());
    assert_eq!(
        off.budget_inputs().level("laser"),
        on.budget_inputs().level("laser")
    );
    let f = grid();
    let lp = on.delayed_loop();
    let (b_on, b_off) = (
        noise_budget(&lp, &on.budget_inputs(), &f),
        noise_budget(&lp, &off.budget_inputs(), &f),
    );
    for (i, &fi) in f.iter().enumerate() {
        assert_eq!(b_off.curve("master_shot")[i], 0.0);
        assert_eq!(b_off.curve("repeater_shot")[i], 0.0);
        let shot2 = b_on.curve("master_shot")[i].powi(2) + b_on.curve("repeater_shot")[i].powi(2);
        let want = (b_on.total[i].powi(2) - shot2).max(0.0).sqrt();
        assert!(rel(b_off.total[i], want) < 1e-9, "{fi} Hz");
    }
    // The simulators read the same switch.
    let cfg = off.sim_config(armlock::sim::Model::Econ, 1.0, 1).unwrap();
    assert!(!cfg.sources.master_shot && !cfg.sources.repeater_shot);
    assert!(cfg.sources.master_laser && cfg.sources.repeater_laser);
}

#[test]
fn an_unknown_noise_key_lists_the_registered_ones() {
    let d = Design::load("grace-fo").unwrap();
    let text = format!(
        "{}\n[noise.clock]\nasd_at_1hz = 1\nexponent = 0\n",
        d.source_text
    );
    let e = Design::from_toml_str(&text, "x.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("x.toml") && e.contains("unknown noise source `clock`"),
        "{e}"
    );
    for k in KEYS {
        assert!(e.contains(&format!("`{k}`")), "{e}");
    }
    // A registered key is read (an override goes through the same schema).
    let e = d
        .with_overrides(&[("noise.laser.asd_at_1hz".into(), "2e3".into())])
        .unwrap();
    assert_eq!(e.noise.get("laser").unwrap().law.asd_at_1hz, 2e3);
    assert_eq!(e.noise.get("shot"), d.noise.get("shot"));
    assert_eq!(
        System::from_design(&e)
            .unwrap()
            .budget_inputs()
            .level("laser")
            .unwrap()
            .asd(1.0),
        2e3
    );
    // BudgetInputs::default() is the default design's sources, in registry order.
    let b = BudgetInputs::default();
    let keys: Vec<_> = b.sources.iter().map(|s| s.entry.key).collect();
    assert_eq!(keys, KEYS);
}
