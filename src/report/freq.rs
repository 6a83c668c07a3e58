//! Part 1 of the reproduction: the frequency-domain analysis of the default design and of the
//! literal `table2`, the Bode and Nyquist figures (the paper's Figures 1 and 2) and the
//! figure-of-merit claims (docs/model.md section 2).

use super::page::{Claim, Figure, Verdict};
use super::{fmt_num, unavailable_claim};
use crate::design::Design;
use crate::plot::{self, Axis, Color, Legend, Marker, Panel, Series, Style};
use crate::response::analysis::{analyze_design, delayed_loop, econ_loop, DesignAnalysis};
use crate::response::budget::{noise_budget, BudgetInputs, NoiseBudget};
use crate::response::grid::frequency_grid;
use crate::response::margins::MarginSettings;
use crate::response::{db, Loop};
use crate::Result;
use serde_json::{json, Value};

/// The frequency-domain results: both designs analysed on the exact delay.
#[derive(Debug, Clone)]
pub struct FreqResults {
    /// The design under study (default `grace-fo`).
    pub design: Design,
    /// Its delayed loop `G_m (1 - exp(-s tau))`.
    pub lp: Loop,
    /// Its full analysis.
    pub analysis: DesignAnalysis,
    /// The literal Table II design.
    pub table2: Design,
    /// Its analysis.
    pub table2_analysis: DesignAnalysis,
    /// The settings used for both.
    pub settings: MarginSettings,
}

/// Analyses `design` and the `table2` preset (in parallel).
pub fn analyze(design: &Design) -> Result<FreqResults> {
    let table2 = Design::load("table2")?;
    let settings = MarginSettings::default();
    let (a, b) = rayon::join(
        || analyze_design(design, &settings),
        || analyze_design(&table2, &settings),
    );
    Ok(FreqResults {
        lp: delayed_loop(design),
        design: design.clone(),
        analysis: a,
        table2,
        table2_analysis: b,
        settings,
    })
}

impl FreqResults {
    /// The noise-budget prediction (Hz/sqrt(Hz)) of the design on `f`, with an optional
    /// round-trip Doppler ASD `(f, asd)`.
    pub fn budget(&self, f: &[f64], doppler: Option<(Vec<f64>, Vec<f64>)>) -> NoiseBudget {
        let mut inputs: BudgetInputs = crate::response::analysis::budget_inputs(&self.design);
        inputs.doppler = doppler;
        noise_budget(&self.lp, &inputs, f)
    }
}

/// The plotting grid for response figures: the analysis grid restricted to `[lo, hi]`.
fn plot_grid(fr: &FreqResults, lo: f64, hi: f64) -> Vec<f64> {
    let mut g = fr.settings.grid;
    g.f_min = lo;
    g.f_max = hi;
    g.points_per_decade = 100;
    g.null_points_per_decade = 4;
    g.null_min_rel = 1e-4;
    frequency_grid(&g, &fr.lp.nulls(hi))
}

/// Figure 1: Bode plot of the open loop `L` and the closed loop `1/(1+L)` of the design (and
/// the economized loop's open loop, dashed).
pub fn bode_figure(fr: &FreqResults) -> Result<Figure> {
    let f = plot_grid(fr, 1e-4, 1e4);
    let pts = fr.lp.bode(&f);
    let l_db: Vec<f64> = pts.iter().map(|p| db(p.l.norm())).collect();
    let cl_db: Vec<f64> = pts.iter().map(|p| db(p.closed.norm())).collect();
    let ph: Vec<f64> = pts.iter().map(|p| p.l.arg().to_degrees()).collect();
    let m = &fr.analysis.delayed.margins;
    let mut top = Panel::semilogx("Frequency [Hz]", "Magnitude [dB]")
        .title(format!(
            "{}: exact delay tau = {} s",
            fr.design.name, fr.design.link.tau_s
        ))
        .series(Series::line("open loop |L|", &f, &l_db).color(Color::BLUE))
        .series(Series::line("closed loop |1/(1+L)|", &f, &cl_db).color(Color::VERMILLION))
        .hline(0.0, Style::new().dotted(), "")
        .y_range(-80.0, 80.0)
        .legend(Legend::TopLeft);
    if let Some(le) = econ_loop(&fr.design) {
        let fe = crate::response::grid::logspace(1e-4, 1e4, 100);
        let e_db: Vec<f64> = fe.iter().map(|&x| db(le.open_loop(x).norm())).collect();
        top = top.series(
            Series::line("economized open loop", &fe, &e_db)
                .color(Color::GREEN)
                .dashed(),
        );
    }
    if let Some(c) = m.lower_ugf {
        top = top.marker(c.f, 0.0, Marker::Circle, Style::new(), "lower UGF");
    }
    if let Some(c) = m.upper_ugf {
        top = top.marker(c.f, 0.0, Marker::Square, Style::new(), "upper UGF");
    }
    let bottom = Panel::semilogx("Frequency [Hz]", "Phase of L [deg]")
        .series(Series::line("arg L", &f, &ph).color(Color::BLUE))
        .hline(180.0, Style::new().dotted(), "")
        .hline(-180.0, Style::new().dotted(), "")
        .y_range(-200.0, 200.0)
        .legend(Legend::Hidden);
    let fig = plot::Figure::new("Open- and closed-loop response (paper Fig. 1)")
        .size(900, 700)
        .heights(&[2.0, 1.0])
        .panel(top)
        .panel(bottom);
    super::figure(
        "bode",
        format!(
            "Bode plot of {} on the exact delay (paper Figure 1). Lower UGF {} Hz, upper UGF {} Hz, {} arm nulls bridged.",
            fr.design.name,
            fmt_num(m.lower_ugf.map(|c| c.f).unwrap_or(f64::NAN)),
            fmt_num(m.upper_ugf.map(|c| c.f).unwrap_or(f64::NAN)),
            m.nulls_bridged
        ),
        &fig,
    )
}

/// Nyquist locus points inside `|L| <= r_max` (outside: NaN, which breaks the line).
fn locus(lp: &Loop, f: &[f64], r_max: f64) -> (Vec<f64>, Vec<f64>) {
    f.iter()
        .map(|&x| {
            let l = lp.open_loop(x);
            if l.norm() <= r_max {
                (l.re, l.im)
            } else {
                (f64::NAN, f64::NAN)
            }
        })
        .unzip()
}

/// Figure 2: Nyquist plot with the unit circle around -1 (inside it the loop enhances
/// noise), the modulus-margin circle, and a zoom near -1; the `table2` locus for comparison.
pub fn nyquist_figure(fr: &FreqResults) -> Result<Figure> {
    let f = plot_grid(fr, 1e-5, 1e5);
    let m = &fr.analysis.delayed.margins;
    let mm = m.modulus_margin.value;
    let lp2 = delayed_loop(&fr.table2);
    let (x, y) = locus(&fr.lp, &f, 20.0);
    let (x2, y2) = locus(&lp2, &f, 20.0);
    let build = |range: f64, cx: f64, title: &str| {
        Panel::new(
            Axis::linear("Re L").range(cx - range, cx + range),
            Axis::linear("Im L").range(-range, range),
        )
        .equal_aspect()
        .title(title)
        .series(Series::line(format!("L ({})", fr.design.name), &x, &y).color(Color::BLUE))
        .series(
            Series::line("L (table2, literal)", &x2, &y2)
                .color(Color::ORANGE)
                .dashed(),
        )
        .circle(
            -1.0,
            0.0,
            1.0,
            Style::new().color(Color::GREY).dashed(),
            "|1+L| = 1 (noise enhancement inside)",
        )
        .circle(
            -1.0,
            0.0,
            mm,
            Style::new().color(Color::RED),
            format!("modulus margin |1+L| = {}", fmt_num(mm)),
        )
        .marker(-1.0, 0.0, Marker::Cross, Style::new(), "-1")
        .legend(Legend::TopRight)
    };
    let fig = plot::Figure::new("Nyquist plot (paper Fig. 2)")
        .size(1000, 520)
        .grid(1, 2)
        .panel(build(10.0, 0.0, "locus for |L| < 20"))
        .panel(build(1.3, -0.6, "zoom: the circles around -1").legend(Legend::Hidden));
    super::figure(
        "nyquist",
        format!(
            "Nyquist locus of {} (exact delay) and of the literal table2. Nyquist verdict for {}: {}; for table2: {}. Largest noise enhancement {} dB at {} Hz.",
            fr.design.name,
            fr.design.name,
            verdict_words(&fr.analysis.delayed),
            verdict_words(&fr.table2_analysis.delayed),
            fmt_num(m.peak_noise_enhancement.db),
            fmt_num(m.peak_noise_enhancement.f)
        ),
        &fig,
    )
}

fn verdict_words(r: &crate::response::analysis::LoopReport) -> String {
    match (&r.nyquist, &r.nyquist_refused) {
        (Some(v), _) if v.stable => "stable (no encirclement of -1)".into(),
        (Some(v), _) => format!("UNSTABLE ({} encirclement(s) of -1)", v.encirclements),
        (None, Some(e)) => format!("refused: {e}"),
        (None, None) => "refused".into(),
    }
}

/// Machine-readable numbers of this part.
pub fn summary(fr: &FreqResults) -> Result<Value> {
    let slope = |a: &DesignAnalysis, f0: f64| {
        a.delayed
            .margins
            .controller_slopes
            .iter()
            .find(|s| (s.f - f0).abs() < 1e-9)
            .map(|s| s.slope)
    };
    let one = |a: &DesignAnalysis| -> Result<Value> {
        let m = &a.delayed.margins;
        Ok(json!({
            "lower_ugf_hz": m.lower_ugf.map(|c| c.f),
            "lower_ugf_phase_margin_deg": m.lower_ugf.map(|c| c.phase_margin_deg),
            "upper_ugf_hz": m.upper_ugf.map(|c| c.f),
            "min_phase_margin_deg": m.min_phase_margin.map(|c| c.phase_margin_deg),
            "min_phase_margin_hz": m.min_phase_margin.map(|c| c.f),
            "open_loop_peak_db": m.open_loop_peak.db,
            "open_loop_peak_hz": m.open_loop_peak.f,
            "closed_loop_min_db": m.closed_loop_min.db,
            "closed_loop_min_hz": m.closed_loop_min.f,
            "noise_enhancement_db": m.peak_noise_enhancement.db,
            "noise_enhancement_hz": m.peak_noise_enhancement.f,
            "modulus_margin": m.modulus_margin.value,
            "nulls_bridged": m.nulls_bridged,
            "controller_slope_200hz": slope(a, 200.0),
            "controller_slope_500hz": slope(a, 500.0),
            "stable": a.delayed.stable(),
            "growing_poles": a.delayed.growing_poles.poles,
            "econ_crossings_hz": a.econ.as_ref().map(|e| e.margins.crossings.iter().map(|c| c.f).collect::<Vec<_>>()),
            "budget_dominant": a.budget_dominant,
            "analysis": serde_json::to_value(a).map_err(|e| crate::Error::failed(e.to_string()))?,
        }))
    };
    Ok(json!({
        "design": one(&fr.analysis)?,
        "table2": one(&fr.table2_analysis)?,
    }))
}

/// The figures of merit of docs/model.md section 2, against the paper's claims.
pub fn claims(fr: &FreqResults) -> Vec<Claim> {
    let m = &fr.analysis.delayed.margins;
    let name = &fr.design.name;
    let mut out = Vec::new();
    let nan = f64::NAN;
    let lo = m.lower_ugf;
    out.push(Claim {
        quantity: "lower unity-gain frequency".into(),
        paper: "about 35 mHz".into(),
        ours: format!("{} mHz", fmt_num(lo.map(|c| c.f * 1e3).unwrap_or(nan))),
        verdict: Verdict::judge(35e-3, lo.map(|c| c.f).unwrap_or(nan), 0.2),
        note: format!("{name}, exact delay; tolerance 20 %"),
    });
    out.push(Claim {
        quantity: "phase margin at the lower UGF".into(),
        paper: "54 deg".into(),
        ours: format!(
            "{} deg",
            fmt_num(lo.map(|c| c.phase_margin_deg).unwrap_or(nan))
        ),
        verdict: Verdict::judge(54.0, lo.map(|c| c.phase_margin_deg).unwrap_or(nan), 0.1),
        note: "180 deg - |arg L| at the crossing; tolerance 10 %".into(),
    });
    let pk = m.open_loop_peak;
    out.push(Claim {
        quantity: "open-loop gain peak".into(),
        paper: "about 50 dB near 2 Hz".into(),
        ours: format!("{} dB at {} Hz", fmt_num(pk.db), fmt_num(pk.f)),
        verdict: Verdict::judge(50.0, pk.db, 0.1),
        note: format!(
            "max |L| in {}-{} Hz; {} dB above the paper's number (docs/model.md: the paper's text and Table II disagree)",
            m.band.0,
            m.band.1,
            fmt_num(pk.db - 50.0)
        ),
    });
    let s200 = m
        .controller_slopes
        .iter()
        .find(|s| (s.f - 200.0).abs() < 1e-9)
        .map(|s| s.slope)
        .unwrap_or(nan);
    let s500 = m
        .controller_slopes
        .iter()
        .find(|s| (s.f - 500.0).abs() < 1e-9)
        .map(|s| s.slope)
        .unwrap_or(nan);
    out.push(Claim {
        quantity: "controller slope near 200 Hz".into(),
        paper: "f^-0.5".into(),
        ours: format!("f^{} at 200 Hz, f^{} at 500 Hz", fmt_num(s200), fmt_num(s500)),
        verdict: Verdict::judge(-0.5, s200, 0.2),
        note: "d ln|G| / d ln f of the master controller; the f^-0.5 slope is reached only above about 500 Hz".into(),
    });
    let first_null = fr.lp.nulls(1e4).first().copied().unwrap_or(nan);
    out.push(Claim {
        quantity: "first arm null".into(),
        paper: "555 Hz".into(),
        ours: format!("{} Hz", fmt_num(first_null)),
        verdict: Verdict::judge(555.0, first_null, 0.01),
        note: "1/tau".into(),
    });
    let up = m.upper_ugf.map(|c| c.f).unwrap_or(nan);
    out.push(Claim {
        quantity: "nulls bridged below the upper UGF".into(),
        paper: "first null and about four more (five) below about 3 kHz".into(),
        ours: format!("{} nulls below an upper UGF of {} Hz", m.nulls_bridged, fmt_num(up)),
        verdict: if m.nulls_bridged == 5 && Verdict::judge(3e3, up, 0.15) == Verdict::Agrees {
            Verdict::Agrees
        } else {
            Verdict::Differs
        },
        note: format!(
            "upper UGF = the last crossing |L| = 1; the paper's figure differs by {} null(s) and {} Hz",
            5i64 - m.nulls_bridged as i64,
            fmt_num(up - 3e3)
        ),
    });
    let cm = m.closed_loop_min;
    out.push(Claim {
        quantity: "closed-loop minimum (deepest suppression)".into(),
        paper: "about -50 dB near 2 Hz".into(),
        ours: format!("{} dB at {} Hz", fmt_num(cm.db), fmt_num(cm.f)),
        verdict: Verdict::judge(-50.0, cm.db, 0.1),
        note: "min |1/(1+L)|".into(),
    });
    let ne = m.peak_noise_enhancement;
    out.push(Claim {
        quantity: "noise enhancement at the nulls".into(),
        paper: "< 3 dB".into(),
        ours: format!("{} dB at {} Hz", fmt_num(ne.db), fmt_num(ne.f)),
        verdict: if ne.db < 3.0 {
            Verdict::Agrees
        } else {
            Verdict::Differs
        },
        note: format!(
            "max |1/(1+L)|; exceeds the paper's bound by {} dB",
            fmt_num(ne.db - 3.0)
        ),
    });
    let mp = m.min_phase_margin;
    out.push(Claim {
        quantity: "minimum phase margin (at the first null)".into(),
        paper: "20 deg".into(),
        ours: format!(
            "{} deg at {} Hz",
            fmt_num(mp.map(|c| c.phase_margin_deg).unwrap_or(nan)),
            fmt_num(mp.map(|c| c.f).unwrap_or(nan))
        ),
        verdict: Verdict::judge(20.0, mp.map(|c| c.phase_margin_deg).unwrap_or(nan), 0.25),
        note: "smallest margin over all crossings; tolerance 25 %".into(),
    });
    let st = fr.analysis.delayed.stable();
    out.push(Claim {
        quantity: format!("closed-loop stability of {name}"),
        paper: "stable (implied)".into(),
        ours: match st {
            Some(true) => "stable (Nyquist, exact delay)".into(),
            Some(false) => "UNSTABLE (Nyquist, exact delay)".into(),
            None => "Nyquist test refused".into(),
        },
        verdict: if st == Some(true) {
            Verdict::Agrees
        } else {
            Verdict::Differs
        },
        note: "encirclements of -1 over all frequencies".into(),
    });
    let t2 = &fr.table2_analysis;
    let pole = t2.delayed.growing_poles.poles.first();
    out.push(Claim {
        quantity: "Table II read literally (stage 1 pole 70 mHz)".into(),
        paper: "the paper's design (stable, implied)".into(),
        ours: match (t2.delayed.stable(), pole) {
            (Some(false), Some(p)) => format!(
                "UNSTABLE: growing pole pair at {} mHz, e-folding {} s",
                fmt_num(p.f_hz * 1e3),
                fmt_num(p.efold_s)
            ),
            (Some(true), _) => "stable".into(),
            _ => "see analysis".into(),
        },
        verdict: if t2.delayed.stable() == Some(true) { Verdict::Agrees } else { Verdict::Differs },
        note: format!(
            "Found while preparing this project: the literal Table II is closed-loop unstable; reading the pole as 700 mHz ({name}) gives a stable loop with a lower UGF of {} mHz and {} deg margin, matching the paper's 35 mHz and 54 deg. table2's own lower UGF: {} mHz.",
            fmt_num(lo.map(|c| c.f * 1e3).unwrap_or(nan)),
            fmt_num(lo.map(|c| c.phase_margin_deg).unwrap_or(nan)),
            fmt_num(t2.delayed.margins.lower_ugf.map(|c| c.f * 1e3).unwrap_or(nan)),
        ),
    });
    if let Some(e) = &fr.analysis.econ {
        let cs: Vec<String> = e.margins.crossings.iter().map(|c| fmt_num(c.f)).collect();
        out.push(Claim {
            quantity: "economized loop crossings".into(),
            paper: "stage 2 alone carries the loop through unity gain near 200 Hz".into(),
            ours: format!("{} Hz", cs.join(", ")),
            verdict: Verdict::judge(200.0, e.margins.upper_ugf.map(|c| c.f).unwrap_or(nan), 0.3),
            note: "G_econ * T_econ, rational arm".into(),
        });
    }
    let dom = fr
        .analysis
        .budget_dominant
        .iter()
        .map(|(f, n, v)| format!("{} at {} Hz ({} Hz/rtHz)", n, fmt_num(*f), fmt_num(*v)))
        .collect::<Vec<_>>()
        .join("; ");
    let gain_limited = fr
        .analysis
        .budget_dominant
        .iter()
        .all(|(_, n, _)| n == "master_laser");
    out.push(Claim {
        quantity: "locked noise gain-limited everywhere".into(),
        paper: "gain-limited everywhere".into(),
        ours: format!("dominant source: {dom}"),
        verdict: if gain_limited { Verdict::Agrees } else { Verdict::Differs },
        note: "noise budget of the high-fidelity loop (docs/model.md section 3): where the loop gain is highest, the repeater's residual noise through G/(1+L) exceeds the gain limit".into(),
    });
    out
}

/// The Doppler pulling estimate claim, when no Doppler is available.
pub fn pulling_unavailable() -> Claim {
    unavailable_claim("Doppler pulling estimate (eq. 3)", "about 74 MHz")
}
