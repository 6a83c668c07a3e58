//! An analysis request: the design's loops, margins, Nyquist verdict, budget and Doppler
//! pulling (`summary.json`'s content), and optionally its tables and figures.

use super::{resolve_design, DesignSource, DopplerSource};
use crate::requirements::{Requirements, Verdict};
use crate::response::analysis::{add_doppler_of, analyze_system};
use crate::response::figures::{bode_figure, budget_figure, nyquist_figure};
use crate::response::scan::ScanSettings;
use crate::response::{db, frequency_grid, DesignAnalysis, Loop, MarginSettings, NoiseBudget};
use crate::system::System;
use crate::verdict::{judge, Analysed};
use crate::{Error, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What `armlock analyze` is asked to do.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalyzeRequest {
    /// The design.
    pub design: DesignSource,
    /// `key = value` edits of the design (`--set`, [`crate::design::Design::with_overrides`]).
    pub overrides: Vec<(String, String)>,
    /// The Doppler for the pulling estimates and the budget's Doppler term
    /// ([`DopplerSource::None`] skips both).
    pub doppler: DopplerSource,
    /// Grid and margin settings (single-arm designs).
    pub settings: MarginSettings,
    /// Scan settings (designs [`System::needs_scan`] picks: two arms, a sensor, a long arm).
    pub scan: ScanSettings,
    /// The requirements to judge; `None`: the design's own `[requirements]` (if any).
    pub requirements: Option<Requirements>,
    /// Where to write `summary.json`, `response*.csv`, `budget.csv` (and the figures);
    /// `None` writes nothing.
    pub out: Option<PathBuf>,
    /// Also draw the Bode, Nyquist and budget figures (SVG and PNG) into `out`.
    pub figures: bool,
}

impl Default for AnalyzeRequest {
    /// The command line's defaults: the default preset, the shipped day, figures on.
    fn default() -> Self {
        AnalyzeRequest {
            design: DesignSource::default(),
            overrides: Vec::new(),
            doppler: DopplerSource::Shipped,
            settings: MarginSettings::default(),
            scan: ScanSettings::default(),
            requirements: None,
            out: Some(PathBuf::from("armlock-analyze")),
            figures: true,
        }
    }
}

/// The analysis and what was written.
#[derive(Debug, Clone)]
pub struct AnalyzeResult {
    /// The design's system.
    pub system: System,
    /// The analysis (serialised as `summary.json`).
    pub analysis: DesignAnalysis,
    /// `summary.json`'s text (with a `requirements` member when any were judged).
    pub json: String,
    /// Every requirement judged ([`crate::verdict::judge`]); empty if there were none.
    pub verdicts: Vec<Verdict>,
    /// The files written (empty without `out`).
    pub files: Vec<PathBuf>,
}

/// The requirements `req` asks to judge: its own, else the design's.
fn requirements_of<'a>(req: &'a AnalyzeRequest, system: &'a System) -> &'a Requirements {
    req.requirements
        .as_ref()
        .unwrap_or(&system.design.requirements)
}

/// Analyses a request's design, judges its requirements and writes its outputs.
pub fn analyze(req: &AnalyzeRequest) -> Result<AnalyzeResult> {
    let g = &req.settings.grid;
    let ok = |x: f64| x.is_finite() && x > 0.0;
    if !ok(g.f_min) || !ok(g.f_max) || g.f_min >= g.f_max || g.points_per_decade == 0 {
        return Err(Error::input(
            "analyze: settings.grid",
            format!(
                "need finite 0 < f_min < f_max and at least one point per decade, got \
                 f_min = {}, f_max = {}, {} per decade",
                g.f_min, g.f_max, g.points_per_decade
            ),
        ));
    }
    let (_, system) = resolve_design(&req.design, &req.overrides)?;
    // The grid's size, the range and tau against their limits, before any grid is made.
    crate::response::check_grid(g, Some(system.arm().round_trip_s))?;
    let settings = &req.settings;
    let mut a = analyze_system(&system, settings);
    match &req.doppler {
        DopplerSource::None => {}
        // The shipped day is processed once per process and shared.
        DopplerSource::Shipped => {
            let day = crate::link::doppler::shipped_day_ref()?;
            add_doppler_of(&mut a, &system, day, settings)?;
        }
        other => {
            if let Some(day) = other.load()? {
                add_doppler_of(&mut a, &system, &day, settings)?;
            }
        }
    }
    let mut json = serde_json::to_string_pretty(&a)
        .map_err(|e| Error::failed(format!("serialising summary.json: {e}")))?;
    let reqs = requirements_of(req, &system);
    let verdicts = if reqs.is_empty() {
        Vec::new()
    } else {
        let v = judge(&system, reqs, Analysed::of_design(&a))?;
        json = with_requirements(&json, &v)?;
        v
    };
    let files = match &req.out {
        Some(out) => write_outputs(&system, &a, &json, settings, out, req.figures)?,
        None => Vec::new(),
    };
    Ok(AnalyzeResult {
        system,
        analysis: a,
        json,
        verdicts,
        files,
    })
}

/// summary.json's text with a `requirements` member (the verdicts) appended, the rest of the
/// text unchanged byte for byte (a design analysed without requirements keeps its bytes).
fn with_requirements(json: &str, v: &[Verdict]) -> Result<String> {
    let body = json
        .trim_end()
        .strip_suffix('}')
        .ok_or_else(|| Error::failed("summary.json does not end with an object"))?
        .trim_end();
    let list = serde_json::to_string_pretty(v)
        .map_err(|e| Error::failed(format!("serialising the verdicts: {e}")))?
        .replace('\n', "\n  ");
    Ok(format!("{body},\n  \"requirements\": {list}\n}}"))
}

fn write_outputs(
    system: &System,
    a: &DesignAnalysis,
    json: &str,
    settings: &MarginSettings,
    out: &Path,
    figures: bool,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let mut files = Vec::new();
    let mut write = |name: &str, text: &str| -> Result<()> {
        let path = out.join(name);
        crate::io::write_bytes_atomic(&path, text)?;
        files.push(path);
        Ok(())
    };
    let lp = system.delayed_loop();
    let grid = frequency_grid(&settings.grid, &lp.nulls(settings.grid.f_max));
    write("response.csv", &response_csv(&lp, &grid))?;
    let econ = system.econ_loop();
    let econ_grid = frequency_grid(&settings.grid, &[]);
    if let Some(le) = &econ {
        write("response_econ.csv", &response_csv(le, &econ_grid))?;
    }
    let mut fig_files = Vec::new();
    if figures {
        let name = system.name();
        let mut figs = Vec::new();
        figs.extend(
            bode_figure(
                &lp,
                &grid,
                econ.as_ref().map(|le| (le, econ_grid.as_slice())),
                &format!("{name}: open and closed loop (exact delay)"),
            )
            .save(out, "bode")?,
        );
        figs.extend(
            nyquist_figure(&lp, &grid, &format!("{name}: Nyquist locus of L = G T_arm"))
                .save(out, "nyquist")?,
        );
        figs.extend(
            budget_figure(
                &a.budget,
                &format!("{name}: noise budget of the locked master laser"),
            )
            .save(out, "budget")?,
        );
        fig_files = figs;
    }
    write("budget.csv", &budget_csv(&a.budget))?;
    write("summary.json", json)?;
    files.extend(fig_files);
    Ok(files)
}

/// The loop's response on `grid` as CSV: controller, open loop, closed loop and `G/(1+L)`,
/// magnitudes in dB and phases in degrees.
pub fn response_csv(lp: &Loop, grid: &[f64]) -> String {
    let mut s = String::with_capacity(grid.len() * 200);
    s.push_str(
        "f_Hz,G_dB,G_deg,L_dB,L_deg,CL_dB,CL_deg,GCL_dB,GCL_deg\n\
         # G controller; L = G*T open loop; CL = 1/(1+L) noise suppression; GCL = G/(1+L) \
         response to a Doppler/sensing error; magnitudes in dB (20 log10), phases in degrees\n",
    );
    for p in lp.bode(grid) {
        let _ = writeln!(
            s,
            "{:.12e},{:.9},{:.6},{:.9},{:.6},{:.9},{:.6},{:.9},{:.6}",
            p.f,
            db(p.g.norm()),
            p.g.arg().to_degrees(),
            db(p.l.norm()),
            p.l.arg().to_degrees(),
            db(p.closed.norm()),
            p.closed.arg().to_degrees(),
            db(p.controller_closed.norm()),
            p.controller_closed.arg().to_degrees(),
        );
    }
    s
}

/// The budget's non-empty curves as CSV, one row per frequency.
pub fn budget_csv(b: &NoiseBudget) -> String {
    let mut s = String::from("f_Hz");
    let cols = b.columns();
    for (n, c) in &cols {
        if !c.is_empty() {
            let _ = write!(s, ",{n}_Hz_per_rtHz");
        }
    }
    s.push('\n');
    for i in 0..b.f.len() {
        let _ = write!(s, "{:.12e}", b.f[i]);
        for (_, c) in &cols {
            if !c.is_empty() {
                let _ = write!(s, ",{:.6e}", c[i]);
            }
        }
        s.push('\n');
    }
    s
}

/// The scan analysis of a two-arm (or long-arm) design and what was written.
#[derive(Debug, Clone)]
pub struct TwoArmResult {
    /// The design's system.
    pub system: System,
    /// The analysis (serialised as `summary.json`).
    pub analysis: crate::response::lisa::TwoArmAnalysis,
    /// `summary.json`'s text.
    pub json: String,
    /// The files written (empty without `out`).
    pub files: Vec<PathBuf>,
}

/// Scans `sys`'s loop (every crossing, the exact Nyquist count, the largest amplification),
/// judges `req` on the scan ([`crate::verdict::judge`]) and refines the worst TDI margin over
/// the band of the design's `tdi-capability` requirement (LISA.md's 0.1 mHz - 1 Hz without
/// one). `progress(done, total)` is called as the scan walks.
pub fn two_arm(
    sys: &System,
    settings: &ScanSettings,
    req: &Requirements,
    progress: &dyn Fn(u64, u64),
) -> Result<crate::response::lisa::TwoArmAnalysis> {
    crate::verdict::check(sys, req)?;
    let lp = sys.two_arm_loop()?;
    let scan = crate::response::scan::scan(&lp, settings, progress)?;
    let verdicts = judge(sys, req, Analysed::Scan(&scan))?;
    let tdi = req
        .curves
        .iter()
        .find(|c| c.preset.as_deref() == Some("tdi-capability"))
        .map_or([1e-4, 1.0], |c| c.band_hz);
    let worst =
        crate::verdict::worst_curve_margin(sys, &crate::requirements::Curve::tdi_capability(tdi))?;
    Ok(crate::response::lisa::TwoArmAnalysis::new(
        sys, &lp, scan, settings, verdicts, worst,
    ))
}

/// The null-aware scan analysis of `req`'s design if it needs one
/// ([`System::needs_scan`]: two arms, a sensor, a long arm), else `None` (use [`analyze`]):
/// [`two_arm`] with `req.scan` and `req.requirements` (else the design's own). The Doppler
/// and grid settings of `req` do not apply; `summary.json` (with each requirement's
/// verdict) is written to `req.out`, and with `req.figures` the `loop` and `budget` figures
/// (SVG and PNG).
pub fn analyze_two_arm(
    req: &AnalyzeRequest,
    progress: &dyn Fn(u64, u64),
) -> Result<Option<TwoArmResult>> {
    let (_, system) = resolve_design(&req.design, &req.overrides)?;
    if !system.needs_scan() {
        return Ok(None);
    }
    let a = two_arm(&system, &req.scan, requirements_of(req, &system), progress)?;
    let json = serde_json::to_string_pretty(&a)
        .map_err(|e| Error::failed(format!("serialising summary.json: {e}")))?;
    let mut files = Vec::new();
    if let Some(out) = &req.out {
        std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
        if req.figures {
            // |L|, |1/(1+L)| and the eq. 34 budget against the requirements judged.
            let lp = system.two_arm_loop()?;
            let figs = crate::response::lisa_figures::two_arm_figures(
                &lp,
                requirements_of(req, &system),
                system.name(),
            )?;
            for (stem, fig) in figs {
                files.extend(fig.save(out, stem)?);
            }
        }
        let path = out.join("summary.json");
        crate::io::write_bytes_atomic(&path, &json)?;
        files.push(path);
    }
    Ok(Some(TwoArmResult {
        system,
        analysis: a,
        json,
        files,
    }))
}
