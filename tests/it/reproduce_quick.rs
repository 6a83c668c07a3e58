//! `armlock reproduce --quick` end to end: the page, its figures and the consistency of
//! `summary.json` with an independent analysis and with itself.

use armlock::design::Design;
use armlock::response::analysis::{delayed_loop, econ_loop};
use armlock::response::margins::{stability_margins, MarginSettings};
use armlock::response::{arm_nulls, growing_poles};
use serde_json::Value;

fn num(v: &Value, path: &[&str]) -> f64 {
    let mut x = v;
    for p in path {
        x = &x[*p];
    }
    x.as_f64()
        .unwrap_or_else(|| panic!("summary.json: {} is not a number", path.join(".")))
}

#[test]
fn quick_reproduction_is_complete_and_consistent() {
    // The shared run (common/shared.rs), which must have succeeded.
    let out = &crate::common::shared::reproduced().dir;

    // The page: self-contained, every figure with axes and legends, the claims table.
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(!html.contains("<script src") && !html.contains("<link "));
    let stripped = html
        .replace("http://www.w3.org/2000/svg", "")
        .replace("http://www.w3.org/1999/xlink", "");
    assert!(
        !stripped.contains("http://") && !stripped.contains("https://"),
        "external link in the page"
    );
    for (id, labels) in [
        (
            "bode",
            &[
                "Frequency [Hz]",
                "Magnitude [dB]",
                "open loop |L|",
                "closed loop",
            ][..],
        ),
        (
            "nyquist",
            &["Re L", "Im L", "|1+L| = 1", "modulus margin"][..],
        ),
        (
            "pulling",
            &[
                "Time [s]",
                "Master laser [MHz]",
                "arm-locked",
                "free-running",
            ][..],
        ),
        (
            "asd",
            &[
                "Frequency noise ASD",
                "gain limit",
                "repeater residual",
                "shot noise",
            ][..],
        ),
        (
            "table2",
            &["Time [s]", "predicted envelope", "guard rail"][..],
        ),
        (
            "doppler",
            &[
                "Frequency [Hz]",
                "One-way Doppler ASD",
                "before the low-pass",
                "after the",
            ][..],
        ),
        (
            "lock-transient",
            &[
                "Lock time within the Doppler data [s]",
                "Lock transient [MHz]",
                "economized runs",
            ][..],
        ),
    ] {
        let start = html
            .find(&format!("<figure id=\"fig-{id}\">"))
            .unwrap_or_else(|| panic!("figure {id} missing"));
        let end = start + html[start..].find("</figure>").unwrap();
        let fig = &html[start..end];
        assert!(fig.contains("<svg"), "{id} not inlined");
        for l in labels {
            let esc = l
                .replace('&', "&amp;")
                .replace('<', "&lt;")
                .replace('>', "&gt;");
            assert!(
                fig.contains(l) || fig.contains(&esc),
                "figure {id}: no `{l}`"
            );
        }
        assert!(out.join(format!("{id}.svg")).exists() && out.join(format!("{id}.png")).exists());
    }
    assert!(html.contains("claim in the paper") && html.contains("our value"));
    assert!(html.contains("QUICK RUN"));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("![bode](bode.svg)") && md.contains("| quantity | claim in the paper |"));
    for r in ["hifi-1s", "hifi-50s", "econ-2ks", "table2-econ"] {
        assert!(
            out.join("runs").join(r).join("manifest.json").exists(),
            "{r}"
        );
        // The runs are written by `armlock simulate`'s writer: run.npz + its manifest.
        let rd = out.join("runs").join(r);
        assert!(
            rd.join("run.npz").exists() && !rd.join("data.csv").exists(),
            "{r}"
        );
        let m = armlock::sim::output::Manifest::read(&rd.join("manifest.json")).unwrap();
        // One output per decimation factor of inputs (give or take the last one).
        // A diverged run also flushes the decimator: up to its delay's worth of samples
        // after the divergence.
        let flushed = if m.samples_after_divergence.is_some() || m.status.contains("diverged") {
            (m.decimator_delay_s * m.save_rate_hz).ceil()
        } else {
            0.0
        };
        let expect = m.samples_simulated as f64 * m.save_rate_hz / m.info.sample_rate_hz;
        assert!(
            m.samples_saved as f64 >= expect - 1.0
                && m.samples_saved as f64 <= expect + flushed + 1.0,
            "{r}: {} saved",
            m.samples_saved
        );
        if r != "hifi-1s" {
            assert_eq!(m.save_rate_hz, 10.0, "{r}");
            assert!(m.decimator_delay_s > 0.0, "{r}");
        }
        if r != "table2-econ" {
            assert!(m.completed, "{r}: {}", m.status);
        }
    }

    // summary.json against an independent analysis of the same designs.
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let d = Design::load("grace-fo").unwrap();
    let m = stability_margins(&delayed_loop(&d), &MarginSettings::default());
    let lo = m.lower_ugf.unwrap();
    let up = m.upper_ugf.unwrap();
    let fd = &s["frequency_domain"]["design"];
    assert!((num(fd, &["lower_ugf_hz"]) / lo.f - 1.0).abs() < 1e-9);
    assert!((num(fd, &["lower_ugf_phase_margin_deg"]) - lo.phase_margin_deg).abs() < 1e-6);
    assert!((num(fd, &["upper_ugf_hz"]) / up.f - 1.0).abs() < 1e-9);
    // The nulls bridged are the arm's nulls n/tau below the upper UGF.
    let nulls = arm_nulls(d.link.tau_s, up.f).len() as f64;
    assert_eq!(num(fd, &["nulls_bridged"]), nulls);
    assert_eq!(fd["stable"], Value::Bool(true));
    assert_eq!(
        s["frequency_domain"]["table2"]["stable"],
        Value::Bool(false)
    );

    // The time-domain suppression at 1 Hz against the noise budget: within 4 standard errors
    // of the estimate (the error follows from the averages and bins used, and is checked to
    // be small enough for the comparison to mean something).
    let sup = &s["simulations"]["suppression_1hz"];
    let (meas, pred, sd) = (
        num(sup, &["measured"]),
        num(sup, &["predicted"]),
        num(sup, &["ln_std"]),
    );
    assert!(sd > 0.0 && sd < 0.3, "standard error {sd}");
    assert!(
        (meas / pred).ln().abs() < 4.0 * sd,
        "measured {meas}, predicted {pred}, sd {sd}"
    );
    // The prediction itself: budget free/total near 1 Hz, recomputed here.
    let b = armlock::response::noise_budget(
        &delayed_loop(&d),
        &armlock::response::analysis::budget_inputs(&d),
        &[1.0],
    );
    let p1 = b.curve("free_running")[0] / b.total[0];
    assert!(
        (pred / p1 - 1.0).abs() < 0.15,
        "band prediction {pred} vs {p1} at 1 Hz"
    );

    // table2's run grows at the rate of its economized loop's growing pole.
    let t2 = Design::load("table2").unwrap();
    let poles = growing_poles(&econ_loop(&t2).unwrap(), 6);
    let efold = poles.poles[0].efold_s;
    let g = &s["simulations"]["table2"];
    assert!((num(g, &["efold_predicted_s"]) / efold - 1.0).abs() < 1e-9);
    let measured = num(g, &["efold_measured_s"]);
    assert!(
        (measured / efold - 1.0).abs() < 0.1,
        "e-folding {measured} vs {efold}"
    );

    // The lock transient depends on the Doppler rate at lock: it varies across the orbit.
    let ens = s["simulations"]["lock_ensemble"].as_array().unwrap();
    let plan_n = s["run_plan"]["lock_times"].as_f64().unwrap() as usize;
    assert_eq!(ens.len(), plan_n + 1);
    let tr: Vec<f64> = ens.iter().map(|e| e[1].as_f64().unwrap()).collect();
    let (mn, mx) = tr
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
    assert!(mn > 0.0 && mx > 2.0 * mn, "transients {tr:?}");

    // The models' agreement below 10 Hz (discrete loops, as simulated) against the
    // continuous loops computed here: discretisation at 4 and 100 kHz moves 1/(1+L) by far
    // less than the tolerance below 10 Hz.
    let ma = &s["model_agreement"];
    let (mut db, mut deg) = (0.0f64, 0.0f64);
    let ch = armlock::sim::SimConfig::from_design(&d, armlock::sim::Model::Hifi, 1.0, 1).unwrap();
    let ce = armlock::sim::SimConfig::from_design(&d, armlock::sim::Model::Econ, 1.0, 1).unwrap();
    for k in 0..=400 {
        let f = 1e-3 * 10f64.powf(4.0 * k as f64 / 400.0);
        let sh = 1.0 / (1.0 + armlock::sim::continuous_open_loop(&ch, f));
        let se = 1.0 / (1.0 + armlock::sim::continuous_open_loop(&ce, f));
        let r = se / sh;
        db = db.max((20.0 * r.norm().log10()).abs());
        deg = deg.max(r.arg().to_degrees().abs());
    }
    let (mdb, mdeg) = (
        ma["max_db"][0].as_f64().unwrap(),
        ma["max_deg"][0].as_f64().unwrap(),
    );
    assert!(
        (mdb - db).abs() < 0.1,
        "discrete {mdb} dB vs continuous {db} dB"
    );
    assert!(
        (mdeg - deg).abs() < 1.0,
        "discrete {mdeg} deg vs continuous {deg} deg"
    );

    // Every claim has a value.
    let claims = s["claims"].as_array().unwrap();
    assert!(claims.len() >= 20);
    for c in claims {
        assert!(!c["ours"].as_str().unwrap().is_empty());
    }
}
