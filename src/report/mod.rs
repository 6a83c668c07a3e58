//! The paper's reproduction: `armlock reproduce` and its report.
//!
//! [`reproduce`] runs every part and writes `index.html` (self-contained), `report.md` with
//! the figures as `*.svg`/`*.png`, `summary.json` (every number) and the runs under `runs/`.
//! Each part is its own function taking the results it needs: the frequency domain
//! ([`freq`]), the runs ([`runs`]), their numbers ([`metrics`]) and figures ([`sim_figures`]),
//! and one ledger of the paper's claims ([`claims`]); a part
//! whose inputs are not available in this build (e.g. no Doppler data) is replaced by a
//! visible "not available in this build" note and the rest still works.
//!
//! Every number on the page is computed in the run; the only literal numbers are the paper's
//! claims, quoted as the paper's.

pub mod claims;
pub mod freq;
pub mod lisa;
pub mod lisa_pulling;
pub mod lisa_sim;
pub mod metrics;
pub mod page;
pub mod runs;
pub mod sim_figures;
pub mod verdicts;

use crate::design::Design;
use crate::link::doppler::{doppler_asd, summarize, ChainConfig, ChainOutput};
use crate::link::readers::ReadOptions;
use crate::plot::{Color, Panel, Series, Style};
use crate::spectral::{welch, Detrend, WelchConfig};
use crate::{Error, Result};
use page::{Claim, Page, Section, Table, Verdict};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What to reproduce and where.
#[derive(Debug, Clone)]
pub struct Options {
    /// Output folder (created).
    pub out: PathBuf,
    /// Shortened runs.
    pub quick: bool,
    /// The design under study (`grace-fo` by default): a preset name or a file.
    pub design: String,
    /// `--set KEY=VALUE` overrides of the design ([`Design::with_overrides`]).
    pub overrides: Vec<(String, String)>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            out: PathBuf::from("armlock-report"),
            quick: false,
            design: "grace-fo".into(),
            overrides: Vec::new(),
        }
    }
}

/// What [`reproduce`] produced.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The page.
    pub page: Page,
    /// `summary.json`'s content.
    pub summary: Value,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Wall-clock time (s).
    pub wall_s: f64,
}

/// A number for tables: 4 significant digits, no trailing noise.
pub fn fmt_num(x: f64) -> String {
    if !x.is_finite() {
        return "n/a".into();
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if !(1e-3..1e6).contains(&a) {
        return format!("{x:.3e}");
    }
    let digits = (3 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{x:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A page figure from a plot: its SVG text, its PNG bytes and what the figure check found.
pub fn figure(stem: &str, caption: String, fig: &crate::plot::Figure) -> Result<page::Figure> {
    Ok(page::Figure {
        stem: stem.into(),
        caption,
        svg: fig.to_svg_string()?,
        png: fig.to_png_bytes()?,
        problems: fig.check()?.iter().map(|p| p.to_string()).collect(),
    })
}

/// The note every part uses when its inputs are missing.
pub const NOT_AVAILABLE: &str = "not available in this build";

/// A claim row for a quantity whose inputs are not available in this build.
pub fn unavailable_claim(quantity: &str, paper: &str) -> Claim {
    Claim {
        quantity: quantity.into(),
        paper: paper.into(),
        ours: NOT_AVAILABLE.into(),
        verdict: Verdict::Qualitative,
        note: "needs the shipped GRACE Doppler day (link::doppler), not in this build".into(),
    }
}

/// The shipped GRACE day through the paper's chain (range, finite difference, 1064 nm, spline
/// to 10 Hz, 128-tap Bartlett low-pass), with every stage kept for Figure 3.
pub fn shipped_chain() -> Result<ChainOutput> {
    crate::link::doppler::process(None, &ReadOptions::default(), &ChainConfig::default())
}

/// The Doppler part (paper Figure 3): one-way Doppler ASD before and after the low-pass,
/// peak-to-peak and period.
fn doppler_section(
    chain: Option<&ChainOutput>,
    summary: &mut serde_json::Map<String, Value>,
) -> Result<Section> {
    let mut s = Section::new("Doppler input (paper Fig. 3)");
    let Some(c) = chain else {
        s.text(format!(
            "The Doppler chain on the shipped GRACE day: {NOT_AVAILABLE}. The simulations below run without Doppler."
        ));
        summary.insert("doppler".into(), Value::Null);
        return Ok(s);
    };
    let d = &c.series;
    let sm = summarize(d, c.data.report.median_step_s);
    let fs = 1.0 / d.dt;
    // The prewhitened estimate of `armlock doppler`: a plain Hann Welch leaks the orbital
    // line (tens of MHz at 0.2 mHz) through its sidelobes onto every bin above ~0.3 Hz,
    // which hides the low-pass under a common leakage floor.
    let nperseg = 1 << 16;
    let (fb, before) = doppler_asd(&c.doppler_raw_hz, d.dt, Some(nperseg))?;
    let (fa, after) = doppler_asd(&d.one_way_hz, d.dt, Some(nperseg))?;
    let fig = crate::plot::Figure::new("One-way Doppler from GRACE ranging (paper Fig. 3)")
        .size(900, 560)
        .panel(
            Panel::loglog("Frequency [Hz]", "One-way Doppler ASD [Hz/√Hz]")
                .series(
                    Series::line("before the low-pass", &fb, &before)
                        .color(Color::VERMILLION)
                        .dashed(),
                )
                .series(
                    Series::line(
                        format!("after the {}-tap low-pass", c.fir.taps.len()),
                        &fa,
                        &after,
                    )
                    .color(Color::BLUE),
                )
                .vline(
                    c.config.fir_cutoff_hz,
                    Style::new().dotted(),
                    format!("−6 dB point {} Hz", fmt_num(c.config.fir_cutoff_hz)),
                ),
        );
    s.text(format!(
        "{}: {} s at {} Hz; round-trip Doppler peak-to-peak {} MHz, RMS {} MHz, dominant period {} s (amplitude {} MHz).",
        d.source,
        fmt_num(sm.span_s),
        fmt_num(sm.rate_hz),
        fmt_num(sm.round_trip_p2p_hz * 1e-6),
        fmt_num(sm.round_trip_rms_hz * 1e-6),
        sm.dominant_period_s.map_or("n/a".into(), fmt_num),
        sm.dominant_amplitude_hz.map_or("n/a".into(), |a| fmt_num(a * 1e-6)),
    ));
    s.figure(figure(
        "doppler",
        format!(
            "ASD of the one-way Doppler before and after the low-pass (Welch, Hann, {} samples per segment at {} Hz, prewhitened above 1 mHz by the first difference as in `armlock doppler`, so the orbital line does not leak over the band). The shipped day is sampled every 10 s and brought to 10 Hz by a cubic spline, so above 0.05 Hz it holds little beyond the spline's own images; the low-pass acts above its -6 dB point.",
            nperseg,
            fmt_num(fs)
        ),
        &fig,
    )?);
    summary.insert("doppler".into(), to_value(&sm)?);
    Ok(s)
}

fn claims_table(claims: &[Claim]) -> Table {
    Table {
        header: vec![
            "quantity".into(),
            "claim in the paper".into(),
            "our value".into(),
            "agreement".into(),
            "note".into(),
        ],
        rows: claims
            .iter()
            .map(|c| {
                vec![
                    c.quantity.clone(),
                    c.paper.clone(),
                    c.ours.clone(),
                    c.verdict.label().into(),
                    c.note.clone(),
                ]
            })
            .collect(),
    }
}

fn to_value<T: serde::Serialize>(x: &T) -> Result<Value> {
    serde_json::to_value(x).map_err(|e| Error::failed(format!("summary: {e}")))
}

/// Runs the whole reproduction and writes the report into `opts.out`. `progress` gets one
/// line per finished step.
pub fn reproduce(opts: &Options, progress: &(dyn Fn(&str) + Sync)) -> Result<Outcome> {
    let t0 = Instant::now();
    let design = Design::load(&opts.design)?.with_overrides(&opts.overrides)?;
    let plan = runs::RunPlan::new(opts.quick);
    let chain = shipped_chain()?;
    let dop = Some(chain.series.clone());

    // The analysis and the simulations are independent: run them side by side.
    let table2 = Design::load("table2")?;
    let (fr, sr) = rayon::join(
        || {
            let r = freq::analyze(&design);
            progress("finished the frequency-domain analysis");
            r
        },
        || runs::run_all(&design, &table2, plan, &opts.out, dop.clone(), progress),
    );
    let fr = fr?;
    let sr = sr?;

    let mut summary = serde_json::Map::new();
    summary.insert("armlock_version".into(), json!(crate::VERSION));
    summary.insert("design".into(), json!(design.name));
    if !design.overrides.is_empty() {
        summary.insert("overrides".into(), json!(design.overrides));
        summary.insert("design_toml".into(), json!(design.source_text));
    }
    summary.insert("quick".into(), json!(opts.quick));
    summary.insert("with_doppler".into(), json!(dop.is_some()));
    summary.insert(
        "run_plan".into(),
        json!({
        "hifi_fast_s": plan.hifi_fast_s, "hifi_slow_s": plan.hifi_slow_s, "econ_s": plan.econ_s,
        "table2_s": plan.table2_s, "lock_times": plan.lock_times, "lock_run_s": plan.lock_run_s,
        "seed": plan.seed, "saved_rate_hz": plan.saved_rate_hz}),
    );
    summary.insert("frequency_domain".into(), freq::summary(&fr)?);

    let mut claims = claims::freq_claims(&fr);
    let mut sections = Vec::new();

    // 1. Frequency domain.
    let mut s1 = Section::new("Frequency-domain analysis (paper Figs. 1 and 2)");
    s1.text(format!(
        "Design {} ({}) and the literal table2, on the exact delay tau = {} s (no Pade approximation). Nyquist: {}; table2: {}.",
        design.name,
        design.origin,
        design.link.tau_s,
        stable_words(fr.analysis.delayed.stable()),
        stable_words(fr.table2_analysis.delayed.stable()),
    ));
    s1.figure(freq::bode_figure(&fr)?);
    s1.figure(freq::nyquist_figure(&fr)?);
    sections.push(s1);

    // 2. Doppler.
    sections.push(doppler_section(Some(&chain), &mut summary)?);
    match &dop {
        Some(d) => {
            let p = metrics::pulling_estimate(&fr, d);
            summary.insert("doppler_pulling_estimate_hz".into(), json!(p));
            claims.push(claims::pulling_claim(p));
        }
        None => claims.push(claims::pulling_unavailable()),
    }

    // 3-4. Simulations and spectra.
    let sp = metrics::spectra(&sr)?;
    let nums = metrics::numbers(&sr, &sp, &fr);
    claims.extend(claims::sim_claims(&sr, &nums));
    let mut s3 = Section::new("Simulations (paper Figs. 4 and 5)");
    s3.text(format!(
        "Runs (seed {} for all): {}. All simulations took {} s of wall-clock time.",
        plan.seed,
        [&sr.hifi_fast, &sr.hifi_slow, &sr.econ, &sr.table2]
            .iter()
            .map(|r| format!(
                "{} ({} model, {} s at {} Hz saved at {} Hz, {} in {} s)",
                r.name,
                r.model.name(),
                fmt_num(r.simulated_s()),
                fmt_num(r.sample_rate_hz),
                fmt_num(r.saved_rate_hz),
                outcome_words(&r.outcome),
                fmt_num(r.wall_s)
            ))
            .collect::<Vec<_>>()
            .join("; "),
        fmt_num(sr.wall_s)
    ));
    s3.figure(sim_figures::pulling_figure(&sr)?);
    // The round-trip Doppler's ASD for the budget's pulling curve.
    let dop_asd = {
        let rt: Vec<f64> = chain.series.one_way_hz.iter().map(|x| 2.0 * x).collect();
        let cfg = WelchConfig {
            nperseg: Some(1 << 16),
            detrend: Detrend::Linear,
            ..WelchConfig::default()
        };
        let w = welch(&rt, 1.0 / chain.series.dt, &cfg)?;
        Some((w.f[1..].to_vec(), w.asd()[1..].to_vec()))
    };
    s3.figure(sim_figures::asd_figure(&sp, &fr, dop_asd)?);
    sections.push(s3);
    let mut s4 = Section::new("The literal Table II in the time domain");
    s4.figure(sim_figures::table2_figure(&sr, &fr, &nums.table2)?);
    sections.push(s4);
    let mut s5 = Section::new("Lock transient against the time of lock");
    if sr.lock_ensemble.is_empty() {
        s5.text(format!(
            "The lock-time ensemble: {NOT_AVAILABLE} (needs the shipped Doppler day)."
        ));
    } else {
        s5.figure(sim_figures::lock_figure(&sr)?);
    }
    sections.push(s5);

    summary.insert("simulations".into(), to_value(&nums)?);
    summary.insert("model_agreement".into(), to_value(&sr.model_agreement)?);
    summary.insert(
        "spectra".into(),
        json!({"settings": sp.settings, "stitch_hz": sp.stitch_hz}),
    );
    summary.insert("claims".into(), to_value(&claims)?);

    // The paper's claims as a requirements file, judged as `analyze --requirements` does.
    let vs = verdicts::against_paper(&design, dop.is_some())?;
    summary.insert("requirements".into(), to_value(&vs)?);
    let mut sr_ = Section::new("The paper's claims as requirements");
    sr_.text(format!(
        "{} judged against {} (the claims as limits; what `armlock tune` and `armlock analyze --requirements` read) by the one judge: {} of {} met. Curves are judged on the noise budget's refined worst point; a requirement whose measurement does not exist fails with the reason.",
        design.name,
        verdicts::PAPER_PATH,
        vs.iter().filter(|v| v.pass).count(),
        vs.len()
    ));
    sr_.table(verdicts::table(&vs));
    sections.push(sr_);

    let mut sc = Section::new("Claims of the paper against our values");
    sc.text("Every value in the third column is computed in this run (the analysis on the exact delay or the simulations below); the paper's statements are quoted as the paper's. 'see note' marks qualitative or unavailable comparisons.");
    sc.table(claims_table(&claims));
    sections.insert(0, sc);

    let wall = t0.elapsed().as_secs_f64();
    summary.insert("wall_s".into(), json!(wall));
    let page = Page {
        title: "Arm-locking with the GRACE Follow-On LRI: reproduction of Thorpe & McKenzie (2015)"
            .into(),
        subtitle: if opts.quick {
            "QUICK RUN: shortened simulations (--quick); numbers from the runs are less precise than the full reproduction".into()
        } else {
            String::new()
        },
        sections,
    };
    let summary = Value::Object(summary);
    let files = write_report(&opts.out, &page, &summary)?;
    Ok(Outcome {
        page,
        summary,
        files,
        wall_s: wall,
    })
}

fn stable_words(s: Option<bool>) -> &'static str {
    match s {
        Some(true) => "stable",
        Some(false) => "UNSTABLE",
        None => "refused",
    }
}

fn outcome_words(o: &crate::sim::sink::Outcome) -> String {
    match *o {
        crate::sim::sink::Outcome::Completed => "completed".into(),
        crate::sim::sink::Outcome::Interrupted { at_s } => {
            format!("interrupted at {} s", fmt_num(at_s))
        }
        crate::sim::sink::Outcome::Diverged { at_s, value_hz } => {
            format!("diverged at {} s ({} Hz)", fmt_num(at_s), fmt_num(value_hz))
        }
    }
}

/// Writes the page, the figures, the summary and the runs.
fn write_report(dir: &Path, page: &Page, summary: &Value) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let mut files = Vec::new();
    let mut put = |name: &str, bytes: &[u8]| -> Result<()> {
        let p = dir.join(name);
        crate::io::write_bytes_atomic(&p, bytes)?;
        files.push(p);
        Ok(())
    };
    put("index.html", page.to_html().as_bytes())?;
    put("report.md", page.to_markdown().as_bytes())?;
    put(
        "summary.json",
        serde_json::to_string_pretty(summary)
            .map_err(|e| Error::failed(e.to_string()))?
            .as_bytes(),
    )?;
    for f in page.figures() {
        if crate::plot::strict() && !f.problems.is_empty() {
            return Err(Error::failed(format!(
                "figure {}.svg: {}",
                f.stem,
                f.problems.join("; ")
            )));
        }
        put(&format!("{}.svg", f.stem), f.svg.as_bytes())?;
        if !f.png.is_empty() {
            put(&format!("{}.png", f.stem), &f.png)?;
        }
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_formatted_to_four_digits() {
        assert_eq!(fmt_num(29.5412), "29.54");
        assert_eq!(fmt_num(0.029541), "0.02954");
        assert_eq!(fmt_num(2572.3), "2572");
        assert_eq!(fmt_num(-50.0), "-50");
        assert_eq!(fmt_num(5e9), "5.000e9");
        assert_eq!(fmt_num(f64::NAN), "n/a");
    }
}
