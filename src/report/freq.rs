//! Part 1 of the reproduction: the frequency-domain analysis of the default design and of the
//! literal `table2`, the Bode and Nyquist figures (the paper's Figures 1 and 2) and the
//! figures of merit of docs/model.md section 2 (compared with the paper in [`super::claims`]).

use super::fmt_num;
use super::page::Figure;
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
