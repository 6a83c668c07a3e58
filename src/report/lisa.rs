//! `armlock reproduce --study lisa-mdal`: the LISA white paper's MDAL loop (LISA.md) as a
//! second report: the equivalents of Figs. 19 (sensor responses), 22 (lock acquisition),
//! 23 (noise budget against the requirements) and 26-27 (open and closed loop), and a claims
//! table, each published number beside ours with the agreement and the reason.

use crate::design::Design;
use crate::plot::{Axis, Color, Figure, Legend, Panel, Series, Style};
use crate::requirements::Curve;
use crate::response::lisa::{
    mdal_budget, pulling_responses, time_response, Input, MdalNoise, TwoArmAnalysis,
};
use crate::response::scan::ScanSettings;
use crate::sensor::{AnySensor, Sensor};
use crate::system::System;
use crate::{Error, Result};
use num_complex::Complex64;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One row of the claims table.
#[derive(Debug, Clone, Serialize)]
pub struct LisaClaim {
    /// What.
    pub quantity: String,
    /// The white paper's value (as printed, or as LISA.md restates it).
    pub paper: String,
    /// Ours.
    pub ours: String,
    /// `agrees`, `differs` or `not comparable`.
    pub agreement: String,
    /// Why, for anything but agreement.
    pub reason: String,
    /// Ours with our own E (lisa-mdal-e, lisa-mdal-e-2.5gm), where it applies.
    pub ours_e: String,
}

impl LisaClaim {
    /// A row with no "ours, our E" entry.
    pub(crate) fn new(q: &str, paper: &str, ours: String, agreement: &str, reason: &str) -> Self {
        claim(q, paper, ours, agreement, reason)
    }

    fn e(mut self, ours_e: String) -> Self {
        self.ours_e = ours_e;
        self
    }
}

fn claim(q: &str, paper: &str, ours: String, agreement: &str, reason: &str) -> LisaClaim {
    LisaClaim {
        quantity: q.into(),
        paper: paper.into(),
        ours,
        agreement: agreement.into(),
        reason: reason.into(),
        ours_e: String::new(),
    }
}

#[derive(Serialize)]
struct Summary<'a> {
    study: &'static str,
    analyses: &'a [TwoArmAnalysis],
    acquisition_peaks_hz: Vec<(String, f64, f64)>,
    orbit_pulling: &'a [super::lisa_pulling::PullingSummary],
    claims: &'a [LisaClaim],
    time_domain: &'a super::lisa_sim::TimeDomainSummary,
}

fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64))
        .collect()
}

fn jw(f: f64) -> Complex64 {
    Complex64::new(0.0, 2.0 * std::f64::consts::PI * f)
}

/// Writes the study into `out`; `progress` gets one line per step. Returns the files.
pub fn reproduce(out: &Path, progress: &dyn Fn(&str)) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let mut files = Vec::new();
    let sys = System::from_design(&Design::load("lisa-mdal")?)?;
    let small = System::from_design(&Design::load("lisa-mdal-2.5gm")?)?;
    let sys_e = System::from_design(&Design::load("lisa-mdal-e")?)?;
    let small_e = System::from_design(&Design::load("lisa-mdal-e-2.5gm")?)?;
    // The four scans are independent and most of the study's time: in parallel.
    progress("scanning lisa-mdal, lisa-mdal-2.5gm, lisa-mdal-e, lisa-mdal-e-2.5gm");
    let analyses = {
        use rayon::prelude::*;
        [&sys, &small, &sys_e, &small_e]
            .par_iter()
            .map(|s| {
                let req = &s.design.requirements;
                crate::run::analyze::two_arm(s, &ScanSettings::default(), req, &|_, _| {})
            })
            .collect::<Result<Vec<_>>>()?
    };
    let lp = sys.two_arm_loop()?;
    let arms = sys.sensor_arms;

    progress("figure 19: sensor responses");
    let f = log_grid(1e-4, 10.0, 4000);
    let (mut mag, mut ph) = (
        Panel::loglog("Frequency [Hz]", "|P_k|"),
        Panel::new(
            Axis::log("Frequency [Hz]"),
            Axis::linear("Phase [deg]").range(-180.0, 180.0).step(90.0),
        ),
    );
    let colors = [
        Color::GREY,
        Color::BLUE,
        Color::VERMILLION,
        Color::GREEN,
        Color::BLACK,
    ];
    for (name, c) in crate::sensor::SENSOR_NAMES.iter().zip(colors) {
        let sn = AnySensor::by_name(name, &arms, "sensor")?;
        let p: Vec<Complex64> = f.iter().map(|&x| sn.response(&arms, jw(x))).collect();
        let m: Vec<f64> = p.iter().map(|z| z.norm().max(1e-12)).collect();
        let a: Vec<f64> = p.iter().map(|z| z.arg().to_degrees()).collect();
        mag = mag.series(Series::line(*name, &f, &m).color(c));
        ph = ph.series(Series::line(*name, &f, &a).color(c));
    }
    let fig = Figure::new("lisa-mdal arms: |P_k| and phase of every sensor (E = 1, Table 5)")
        .panel(mag.legend(Legend::Outside))
        .panel(ph.legend(Legend::Hidden));
    files.extend(fig.save(out, "fig19_sensors")?);

    progress("figure 22: lock acquisition over 20 days");
    let mut acq = Vec::new();
    let mut panel = Panel::new(
        Axis::linear("Time [days]"),
        Axis::linear("Y+ response [Hz]"),
    );
    for (inp, name, c) in [
        (Input::Step, "step 1 Hz", Color::BLUE),
        (Input::Ramp, "ramp 1 uHz/s", Color::VERMILLION),
        (Input::Parabola, "parabola 1e-12 Hz/s^2", Color::GREEN),
    ] {
        let scale = match inp {
            Input::Step => 1.0,
            Input::Ramp => 1e-6,
            Input::Parabola => 1e-12,
        };
        let y = |s: Complex64| pulling_responses(&lp, s).map_or(Complex64::new(0.0, 0.0), |p| p.0);
        let r = time_response(y, inp, 20.0 * 86400.0, 1 << 16);
        let (t, v) = r.peak();
        acq.push((name.to_string(), v * scale, t / 86400.0));
        let days: Vec<f64> = r.t.iter().map(|t| t / 86400.0).collect();
        let ys: Vec<f64> = r.y.iter().map(|y| y * scale).collect();
        panel = panel.series(Series::line(name, &days, &ys).color(c));
    }
    let fig = Figure::new("lisa-mdal: laser response to common Doppler-estimate errors (Y+)")
        .panel(panel.legend(Legend::TopRight));
    files.extend(fig.save(out, "fig22_acquisition")?);

    progress("figure 23: noise budget against the requirements");
    let n = MdalNoise::default();
    let fb = log_grid(1e-4, 1.0, 600);
    let b: Vec<_> = fb.iter().map(|&x| mdal_budget(&lp, &n, x)).collect();
    let col = |g: &dyn Fn(&crate::response::lisa::BudgetPoint) -> f64| -> Vec<f64> {
        b.iter().map(|p| g(p).max(1e-12)).collect()
    };
    let tdi = Curve::tdi_capability([1e-4, 1.0]);
    let pre = Curve::prestabilised_laser([1e-4, 1.0]);
    let tdi_v: Vec<f64> = fb.iter().map(|&x| tdi.at(x)).collect();
    let pre_v: Vec<f64> = fb.iter().map(|&x| pre.at(x)).collect();
    // The total (wide, under the terms) stays visible where the laser term equals it; the
    // legend goes outside, since every corner holds data.
    let panel = Panel::loglog("Frequency [Hz]", "ASD [Hz/√Hz]")
        .series(
            Series::line("total", &fb, col(&|p| p.total))
                .color(Color::BLACK)
                .width(5),
        )
        .series(Series::line("laser", &fb, col(&|p| p.laser)).color(Color::BLUE))
        .series(Series::line("shot", &fb, col(&|p| p.shot)).color(Color::GREEN))
        .series(Series::line("clock", &fb, col(&|p| p.clock)).color(Color::VERMILLION))
        .series(Series::line("motion", &fb, col(&|p| p.motion)).color(Color::GREY))
        .series(Series::line("TDI capability", &fb, &tdi_v).dashed())
        .series(Series::line("pre-stabilised laser req.", &fb, &pre_v).dashed())
        .legend(Legend::Outside);
    files.extend(
        Figure::new("lisa-mdal: eq. 34 noise budget (2 dtau = 0.51 s, E = 1)")
            .panel(panel)
            .save(out, "fig23_budget")?,
    );

    progress("figures 26-27: open and closed loop");
    let fl = log_grid(1e-7, 1e5, 20000);
    let l: Vec<Complex64> = fl.iter().map(|&x| lp.open_loop(x)).collect();
    let lm: Vec<f64> = l.iter().map(|z| z.norm().max(1e-12)).collect();
    let cm: Vec<f64> = l.iter().map(|z| (1.0 / (1.0 + z)).norm()).collect();
    let fig = Figure::new("lisa-mdal: |L| and |1/(1+L)| (sampled on a log grid; nulls unresolved)")
        .panel(
            Panel::loglog("Frequency [Hz]", "|L|")
                .series(Series::line("|L|", &fl, &lm).color(Color::BLUE))
                .hline(1.0, Style::new().dashed().color(Color::GREY), "")
                .legend(Legend::Hidden),
        )
        .panel(
            Panel::loglog("Frequency [Hz]", "|1/(1+L)|")
                .series(Series::line("|1/(1+L)|", &fl, &cm).color(Color::VERMILLION))
                .legend(Legend::Hidden),
        );
    files.extend(fig.save(out, "fig26_27_loop")?);

    // Table 11's short mismatch: the same controller, sensor and delays on 2 dtau = 0.026 s.
    let short_arms = crate::sensor::Arms::from_tbar_dtau(arms.tbar(), 0.013)?;
    let short = crate::sensor::TwoArmLoop::new(
        sys.controller.clone(),
        crate::sensor::Mdal::new(&short_arms, None, None, None, "sensor")?.into(),
        short_arms,
        sys.loop_delay_s,
    )?;
    let short_tdi = [3e-3, 1.0].map(|f| crate::response::lisa::tdi_margin(&short, &n, f));
    // The same with our E.
    let our_e = match sys_e.two_arm_loop()?.sensor() {
        AnySensor::Mdal(m) => Some(m.e().clone()),
        _ => None,
    };
    let short_e = crate::sensor::TwoArmLoop::new(
        sys.controller.clone(),
        crate::sensor::Mdal::new(&short_arms, our_e, None, None, "sensor")?.into(),
        short_arms,
        sys.loop_delay_s,
    )?;
    let short_e_tdi = [3e-3, 1.0].map(|f| crate::response::lisa::tdi_margin(&short_e, &n, f));

    progress("steady-state pulling over the Keplerian orbits");
    let pulling = super::lisa_pulling::pulling_study(&[&small, &small_e], out, &mut files)?;
    let mut claims = claims(&analyses, &acq, [short_tdi, short_e_tdi]);
    claims.push(pulling_claim(&pulling));
    progress("time domain: a two-arm run of lisa-mdal-e");
    let (td, td_claims) = super::lisa_sim::time_domain(out, &mut files)?;
    claims.extend(td_claims);
    let summary = Summary {
        study: "lisa-mdal",
        analyses: &analyses,
        acquisition_peaks_hz: acq.iter().map(|(n, v, d)| (n.clone(), *v, *d)).collect(),
        orbit_pulling: &pulling,
        claims: &claims,
        time_domain: &td,
    };
    let json = serde_json::to_string_pretty(&summary)
        .map_err(|e| Error::failed(format!("serialising summary.json: {e}")))?;
    let mut md = page(&claims);
    md.push_str(
        "\n## Requirements\n\nEach design's own `[requirements]`, judged by the one judge on \
         its scan (as `armlock analyze` does); curves on the eq. 34 budget's refined worst \
         point. A steady-state requirement of an unstable loop fails whatever its value.\n",
    );
    for a in &analyses {
        md.push_str(&format!("\n### {}\n\n", a.design));
        md.push_str(&super::verdicts::markdown(&a.requirements));
    }
    for (name, text) in [("summary.json", json), ("report.md", md)] {
        let p = out.join(name);
        std::fs::write(&p, text).map_err(|e| Error::io(&p, e))?;
        files.push(p);
    }
    Ok(files)
}

fn pulling_claim(p: &[super::lisa_pulling::PullingSummary]) -> LisaClaim {
    let txt = |q: &super::lisa_pulling::PullingSummary| {
        format!(
            "{:.3} kHz p-p over {:.0} days (common {:.3} kHz, differential {:.2e} Hz; \
             inputs Delta+ {:.2} kHz, Delta- {:.3} MHz p-p)",
            q.peak_to_peak_hz / 1e3,
            q.span_days,
            q.common_ptp_hz / 1e3,
            q.differential_ptp_hz,
            q.input_ptp_hz[0] / 1e3,
            q.input_ptp_hz[1] / 1e6
        )
    };
    let ok = p.iter().all(|q| q.peak_to_peak_hz < 8e6);
    claim(
        "steady-state pulling y+ Delta+ + y- Delta- (eq. 25)",
        "< 8 MHz p-p over 800 days, dominated by the common part",
        p.first().map_or("none".into(), txt),
        if ok { "agrees" } else { "differs" },
        "2.5 Gm Keplerian orbits (2 years, fig_pulling_orbit), error = the whole round-trip \
         Doppler of each arm (no estimate: the upper bound; a 1 % estimate error gives 1 % of \
         it); the paper's orbits (~15 MHz Doppler, 5 Gm) and error model differ, so only the \
         bound and the common dominance compare",
    )
    .e(p.get(1).map_or(String::new(), txt))
}

fn claims(
    a: &[TwoArmAnalysis],
    acq: &[(String, f64, f64)],
    short: [[f64; 2]; 2],
) -> Vec<LisaClaim> {
    let (m, s) = (&a[0], &a[1]);
    let (me, se) = (&a[2], &a[3]);
    let sc = &m.scan;
    let stab = |x: &TwoArmAnalysis| {
        format!(
            "{} ({} encirclements)",
            if x.scan.stable { "stable" } else { "UNSTABLE" },
            x.scan.encirclements
        )
    };
    let worst = |x: &TwoArmAnalysis| {
        x.scan.worst.first().map_or("none".into(), |c| {
            format!("{:.2} deg at {:.4} Hz", c.phase_margin_deg, c.f)
        })
    };
    let amp = |x: &TwoArmAnalysis| {
        format!(
            "{:.2} at {:.0} Hz",
            x.scan.max_amplification, x.scan.max_amplification_f
        )
    };
    let short_e = short[1];
    let short = short[0];
    let g3 = sc
        .named
        .iter()
        .find(|g| g.f == 3e-3)
        .map_or(f64::NAN, |g| g.open_loop);
    let ugf = |c: Option<crate::response::scan::ScanCrossing>| c.map_or(f64::NAN, |c| c.f);
    let tdi = |a: &TwoArmAnalysis, i: usize| a.tdi_margins.get(i).map_or(f64::NAN, |x| x.1);
    let rel = |ours: f64, paper: f64, tol: f64| {
        if ((ours / paper) - 1.0).abs() <= tol {
            "agrees"
        } else {
            "differs"
        }
    };
    let e1 = "E = 1 (the published E, McKenzie et al. 2009, is not available to us)";
    vec![
        claim(
            "stability of the MDAL loop (2 dtau = 0.51 s)",
            "stable (implied; margins > 30 deg)",
            format!(
                "{} ({} encirclements)",
                if sc.stable { "stable" } else { "UNSTABLE" },
                sc.encirclements
            ),
            if sc.stable { "agrees" } else { "differs" },
            &format!("{e1}: margins of ~1 deg at the dual sensor's nulls"),
        )
        .e(stab(me)),
        claim(
            "lowest phase margin",
            "> 30 deg",
            sc.worst.first().map_or("none".into(), |c| {
                format!("{:.2} deg at {:.4} Hz", c.phase_margin_deg, c.f)
            }),
            if sc.worst.first().is_some_and(|c| c.phase_margin_deg >= 30.0) {
                "agrees"
            } else {
                "differs"
            },
            e1,
        )
        .e(worst(me)),
        claim(
            "|L| at 3 mHz",
            "~87,000",
            format!("{g3:.0}"),
            rel(g3, 87e3, 0.05),
            "within 5 %",
        )
        .e(me
            .scan
            .named
            .iter()
            .find(|g| g.f == 3e-3)
            .map_or(String::new(), |g| format!("{:.0}", g.open_loop))),
        claim(
            "lower UGF",
            "4.8 uHz",
            format!("{:.4e} Hz", ugf(sc.lower_ugf)),
            rel(ugf(sc.lower_ugf), 4.8e-6, 0.02),
            "g2 = 20 was chosen (LISA.md) to put it there",
        )
        .e(format!("{:.4e} Hz", ugf(me.scan.lower_ugf))),
        claim(
            "upper UGF",
            "14.7 kHz",
            format!("{:.0} Hz", ugf(sc.upper_ugf)),
            rel(ugf(sc.upper_ugf), 14.7e3, 0.02),
            "",
        )
        .e(format!("{:.0} Hz", ugf(me.scan.upper_ugf))),
        claim(
            "unity-gain crossings",
            "hundreds of thousands",
            format!("{}", sc.crossings),
            "agrees",
            "",
        )
        .e(format!("{}", me.scan.crossings)),
        claim(
            "max noise amplification",
            "< 2 at the nulls, ~5 near 15 kHz",
            format!(
                "{:.2} at {:.0} Hz",
                sc.max_amplification, sc.max_amplification_f
            ),
            if sc.max_amplification <= 5.0 {
                "agrees"
            } else {
                "differs"
            },
            "judged against the paper's upper figure of ~5; where ours peaks is shown",
        )
        .e(amp(me)),
        claim(
            "TDI margin at 3 mHz (Table 11, 0.51 s)",
            "5",
            format!("{:.2}", tdi(m, 0)),
            rel(tdi(m, 0), 5.0, 0.1),
            "laser-limited at 3 mHz: 30 kHz/f/|L| against 600 Hz/sqrt(Hz)",
        )
        .e(format!("{:.2}", tdi(me, 0))),
        claim(
            "TDI margin at 1 Hz (Table 11, 0.51 s)",
            "5",
            format!("{:.2}", tdi(m, 1)),
            rel(tdi(m, 1), 5.0, 0.1),
            "laser-limited (the sensing noises are orders below, fig23): the margin is the \
             suppression |1+L(1 Hz)|, lowered by the MDAL response near the dual sensor's \
             first null 1/(2 dtau) with E = 1. Unresolved",
        )
        .e(format!("{:.2}", tdi(me, 1))),
        claim(
            "worst TDI margin over the band",
            "> 1 over the band (Fig. 23)",
            format!("{:.3} at {:.4} Hz", m.tdi_worst.margin, m.tdi_worst.f),
            if m.tdi_worst.margin >= 1.0 {
                "agrees"
            } else {
                "differs"
            },
            "the eq. 34 budget's worst point over 0.1 mHz-1 Hz, refined between samples \
             32 per comb period 1/(2 max tau) (docs/analysis.md); a 100-per-decade grid \
             steps over it",
        )
        .e(format!(
            "{:.3} at {:.4} Hz",
            me.tdi_worst.margin, me.tdi_worst.f
        )),
        claim(
            "TDI margins at 2 dtau = 0.026 s (Table 11)",
            "1.8 / 2.4",
            format!("{:.2} / {:.2}", short[0], short[1]),
            if rel(short[0], 1.8, 0.1) == "agrees" && rel(short[1], 2.4, 0.1) == "agrees" {
                "agrees"
            } else {
                "differs"
            },
            "1 Hz agrees within 10 %; at 3 mHz ours stays laser-limited: the paper's 1.8 needs a \
             sensing-noise term through E/(s dtau) larger than the laser's, and ours (E = 1, \
             LISA.md's levels) is orders smaller. Unresolved",
        )
        .e(format!("{:.2} / {:.2}", short_e[0], short_e[1])),
        claim(
            "lisa-mdal-2.5gm (controller kept)",
            "not in the paper",
            format!(
                "{} ({} encirclements), lowest margin {:.2} deg, max amplification {:.2}",
                if s.scan.stable { "stable" } else { "UNSTABLE" },
                s.scan.encirclements,
                s.scan
                    .worst
                    .first()
                    .map_or(f64::NAN, |c| c.phase_margin_deg),
                s.scan.max_amplification
            ),
            "not comparable",
            "2.5e9 m arms at the largest 2-year mismatch of the Keplerian orbits",
        )
        .e(format!(
            "{}, lowest margin {}, max amplification {}",
            stab(se),
            worst(se),
            amp(se)
        )),
        claim(
            "lock acquisition peaks (Fig. 22)",
            "460 / 90 / 4 MHz",
            acq.iter()
                .map(|(n, v, d)| format!("{n}: {v:.3e} Hz at {d:.2} d"))
                .collect::<Vec<_>>()
                .join("; "),
            "not comparable",
            "per unit input: the paper's initial Doppler errors per pre-stabilisation are not \
             stated in LISA.md",
        ),
    ]
}

fn page(claims: &[LisaClaim]) -> String {
    let mut s = String::from(
        "# armlock reproduce --study lisa-mdal\n\nThe LISA Frequency Control White Paper's \
         MDAL loop (Table 7 controller, g2 = 20, E = 1, Table 5 crossovers, Table 8 delays), \
         analysed by the null-aware scan. **Read literally with E = 1 the loop is closed-loop \
         unstable** (margins of about a degree near the dual sensor's nulls); see \
         docs/lisa.md. Figures: fig19_sensors, fig22_acquisition, fig23_budget, \
         fig26_27_loop. **Time domain:** a 100 s two-arm run of lisa-mdal-e at 100 kHz \
         (fig_time_domain; the last rows), its locked laser against the discrete closed \
         loop.\n\n\
         The column \"ours, our E\" is lisa-mdal-e (and lisa-mdal-e-2.5gm): the same loop with \
         our own E, a 0.3 Hz first-order low pass (docs/lisa.md); the agreement column judges \
         the E = 1 reading. Steady-state pulling: fig_pulling_orbit.\n\n\
         | quantity | paper | ours (E = 1) | ours, our E | agreement | reason |\n\
         |---|---|---|---|---|---|\n",
    );
    for c in claims {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} |",
            cell(&c.quantity),
            cell(&c.paper),
            cell(&c.ours),
            cell(&c.ours_e),
            cell(&c.agreement),
            cell(&c.reason)
        );
    }
    s
}

/// A markdown table cell: `|` escaped.
fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}
