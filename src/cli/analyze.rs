//! `armlock analyze`: the exact-delay frequency-domain analysis of a design.

use armlock::requirements::Verdict;
use armlock::response::scan::ScanSettings;
use armlock::response::{DesignAnalysis, LoopReport, MarginSettings};
use armlock::run::{AnalyzeRequest, DopplerSource};
use armlock::Error;
use std::fmt::Write as _;

use super::analyze_options::{scan_settings, settings};
use super::{AFTER_HELP, DESIGN_HELP, INPUTS, JSON_HELP, OPTIONS, OUTPUTS};
use std::path::PathBuf;

/// Arguments.
#[derive(clap::Args, Debug)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    #[arg(long, value_name = "FILE|NAME", default_value = "grace-fo", help = DESIGN_HELP, help_heading = INPUTS)]
    pub design: String,
    /// Override a design key, validated like the file (repeatable): `--set stages.G0.k=6`.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = super::set_arg, help_heading = INPUTS)]
    pub set: Vec<(String, String)>,
    /// Skip the Doppler: by default the pulling estimate (paper eq. 3) and the budget's
    /// Doppler term use the shipped GRACE day (round-trip Doppler = twice one-way).
    #[arg(long, help_heading = INPUTS)]
    pub no_doppler: bool,
    /// Requirements to judge the design against: the `[requirements]` table of a TOML file
    /// (see docs/cli.md) [default: the design's own table, if it has one].
    #[arg(long, value_name = "FILE", help_heading = INPUTS)]
    pub requirements: Option<PathBuf>,
    /// Output directory (created if missing): summary.json, response.csv, budget.csv and the
    /// Bode, Nyquist and budget figures.
    #[arg(long, value_name = "DIR", default_value = "armlock-analyze", help_heading = OUTPUTS)]
    pub out: PathBuf,
    #[arg(long, help = JSON_HELP, help_heading = OUTPUTS)]
    pub json: bool,
    /// Also print every unity-gain crossing, the other figures of merit, the noise budget
    /// and the Doppler estimates with their settings (all of it is in summary.json). For a
    /// two-arm design: the lowest-margin crossings the scan keeps (its 10 worst of all,
    /// instead of 5), not each of its hundreds of thousands.
    #[arg(short, long, help_heading = OUTPUTS)]
    pub verbose: bool,
    /// Lowest frequency of the analysis grid, Hz [default: 1e-5]. For a two-arm design:
    /// where the scan starts [default: 1e-8] (|L| must be below 1/2 there).
    #[arg(long, value_name = "HZ", allow_hyphen_values = true, help_heading = OPTIONS)]
    pub f_min: Option<f64>,
    /// Highest frequency of the analysis grid, Hz [default: 1e5]. Refused for a two-arm
    /// design: its scan runs until a bound proves |L| < 1/2 for good, as the Nyquist count
    /// needs.
    #[arg(long, value_name = "HZ", allow_hyphen_values = true, help_heading = OPTIONS)]
    pub f_max: Option<f64>,
    /// Points per decade of the base log grid (the grid is dense around every arm null)
    /// [default: 200]. For a two-arm design: the scan's log steps per decade [default: 200].
    #[arg(long, value_name = "N", help_heading = OPTIONS)]
    pub per_decade: Option<usize>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    // A requirements file is read before the analysis so that its errors come at once.
    let requirements = args
        .requirements
        .as_deref()
        .map(super::judge::load_file)
        .transpose()?;
    let design: armlock::run::DesignSource = args.design.as_str().into();
    let (_, system) = armlock::run::resolve_design(&design, &args.set)?;
    let scanned = system.needs_scan();
    let req = AnalyzeRequest {
        design,
        overrides: args.set.clone(),
        doppler: if args.no_doppler {
            DopplerSource::None
        } else {
            DopplerSource::Shipped
        },
        settings: if scanned {
            MarginSettings::default()
        } else {
            settings(&args)?
        },
        scan: if scanned {
            scan_settings(&args)?
        } else {
            ScanSettings::default()
        },
        requirements,
        out: Some(args.out.clone()),
        figures: true,
    };
    // Two-arm and long-arm designs go through the null-aware scan, with a progress bar on a
    // terminal.
    let tty = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let bar = |done: u64, total: u64| {
        // The scan reports every 65,536 evaluations: cheap enough to print each time.
        if tty && total > 0 {
            eprint!("\rscanning: {:3}%", 100 * done / total);
        }
    };
    // The scan's own start is the user's --f-min.
    let two_arm = armlock::run::analyze::analyze_two_arm(&req, &bar).map_err(|e| match e {
        Error::Input { origin, message } if origin == "scan.f_min" => {
            Error::input("--f-min", message)
        }
        e => e,
    })?;
    if let Some(t) = two_arm {
        if tty {
            eprintln!();
        }
        if args.json {
            println!("{}", t.json);
        } else {
            print!("{}", t.analysis.text(args.verbose));
            println!("wrote {}", args.out.display());
        }
        return super::judge::outcome(&t.analysis.requirements);
    }
    let r = armlock::run::analyze(&req)?;
    if args.json {
        println!("{}", r.json);
        return super::judge::outcome(&r.verdicts);
    }
    print!("{}", brief_text(&r.analysis, &r.verdicts));
    if args.verbose {
        print!("{}", detail_text(&r.analysis));
    }
    println!(
        "\nwrote {}/: summary.json (every number), response.csv, budget.csv, figures",
        args.out.display()
    );
    if !args.verbose {
        println!("--verbose prints every crossing, the budget and the Doppler settings");
    }
    super::judge::outcome(&r.verdicts)
}

/// Frequency with a sensible unit (4 decimals: the detail tables).
fn hz(f: f64) -> String {
    if f < 1.0 {
        format!("{:.4} mHz", f * 1e3)
    } else if f < 1e3 {
        format!("{:.4} Hz", f)
    } else {
        format!("{:.4} kHz", f * 1e-3)
    }
}

/// Frequency with a sensible unit and 4 significant digits (the brief summary).
fn hz4(f: f64) -> String {
    let (v, unit) = if f < 1e-3 {
        (f * 1e6, "uHz")
    } else if f < 1.0 {
        (f * 1e3, "mHz")
    } else if f < 1e3 {
        (f, "Hz")
    } else {
        (f * 1e-3, "kHz")
    };
    let decimals = match v.abs() {
        x if x >= 100.0 => 1,
        x if x >= 10.0 => 2,
        _ => 3,
    };
    format!("{v:.decimals$} {unit}")
}

/// A budget curve's name in words (summary.json keeps the field names).
fn source_name(key: &str) -> &str {
    match key {
        "free_running" => "free-running laser noise",
        "master_laser" => "master laser noise",
        "repeater_residual" => "repeater residual noise",
        "master_shot" => "master shot noise",
        "repeater_shot" => "repeater shot noise",
        "doppler" => "Doppler pulling",
        "total" => "total",
        other => other,
    }
}

/// A loop's name in words.
fn loop_name(r: &LoopReport) -> &str {
    match r.name.as_str() {
        "delayed" => "delayed loop",
        "econ" => "economized loop",
        other => other,
    }
}

/// The Nyquist verdict of a loop in one line (with the growing poles if unstable).
fn verdict_line(r: &LoopReport) -> String {
    match &r.nyquist {
        None => format!(
            "STABILITY NOT DECIDED ({})",
            r.nyquist_refused.as_deref().unwrap_or("Nyquist refused")
        ),
        Some(v) if v.stable => "STABLE (Nyquist: 0 encirclements of -1)".to_string(),
        Some(v) => {
            let mut poles = Vec::new();
            for p in r.growing_poles.poles.iter().filter(|p| p.im >= 0.0) {
                poles.push(format!(
                    "{} with e-folding time {:.1} s{}",
                    if p.im > 0.0 {
                        format!("pair at {}", hz(p.f_hz))
                    } else {
                        "real pole".to_string()
                    },
                    p.efold_s,
                    if p.approx_valid {
                        ""
                    } else {
                        " (seed outside the approximation's range)"
                    }
                ));
            }
            format!(
                "UNSTABLE (Nyquist: {} encirclements of -1; growing poles: {})",
                v.encirclements,
                if poles.is_empty() {
                    r.growing_poles
                        .diagnostic
                        .clone()
                        .unwrap_or_else(|| "none found".to_string())
                } else {
                    poles.join("; ")
                }
            )
        }
    }
}

fn loop_section(out: &mut String, r: &LoopReport) {
    let m = &r.margins;
    let _ = writeln!(out, "\n{}: {}", loop_name(r), r.description);
    let _ = writeln!(out, "{}", verdict_line(r));
    if !r.growing_poles.poles.is_empty() {
        let _ = writeln!(out, "  poles seeded by: {}", r.growing_poles.approximation);
    }
    if r.nyquist_matches_poles == Some(false) {
        let _ = writeln!(
            out,
            "  WARNING: the Nyquist count and the number of right-half-plane roots found differ"
        );
    }
    let row = |out: &mut String, k: &str, v: String| {
        let _ = writeln!(out, "  {k:<34} {v}");
    };
    if let Some(c) = m.lower_ugf {
        row(
            out,
            "lower UGF",
            format!(
                "{}  PM {:.2} deg (arg L {:+.2} deg), delay margin {:.4e} s",
                hz(c.f),
                c.phase_margin_deg,
                c.arg_l_deg,
                c.delay_margin_s
            ),
        );
    }
    if let Some(c) = m.upper_ugf {
        row(
            out,
            "upper UGF",
            format!(
                "{}  PM {:.2} deg (arg L {:+.2} deg), delay margin {:.4e} s",
                hz(c.f),
                c.phase_margin_deg,
                c.arg_l_deg,
                c.delay_margin_s
            ),
        );
    }
    let paired = m
        .crossings
        .iter()
        .filter(|c| c.around_null.is_some())
        .count();
    row(
        out,
        "unity-gain crossings",
        format!(
            "{} ({} in pairs around arm nulls)",
            m.crossings.len(),
            paired
        ),
    );
    for c in &m.crossings {
        let _ = writeln!(
            out,
            "    {:>8} {:<12} arg L {:+8.2} deg  PM {:6.2} deg  delay margin {:.3e} s{}",
            if c.rising { "rising" } else { "falling" },
            hz(c.f),
            c.arg_l_deg,
            c.phase_margin_deg,
            c.delay_margin_s,
            c.around_null.map_or(String::new(), |n| format!(
                "  (pair around arm null {})",
                hz(n)
            ))
        );
    }
    if let Some(c) = m.min_phase_margin {
        row(
            out,
            "smallest phase margin",
            format!(
                "{:.2} deg at {}{}",
                c.phase_margin_deg,
                hz(c.f),
                c.around_null
                    .map_or(String::new(), |n| format!(" (around arm null {})", hz(n)))
            ),
        );
    }
    if let Some(c) = m.min_delay_margin {
        row(
            out,
            "smallest delay margin",
            format!("{:.4e} s at {}", c.delay_margin_s, hz(c.f)),
        );
    }
    if let Some(g) = m.gain_margin {
        row(
            out,
            "gain margin (closest to 0 dB)",
            format!(
                "{:+.2} dB at {} ({} phase crossings)",
                g.gain_margin_db,
                hz(g.f),
                m.phase_crossings.len()
            ),
        );
    } else {
        row(
            out,
            "gain margin",
            "infinite (no phase crossing)".to_string(),
        );
    }
    row(
        out,
        "modulus margin min|1+L|",
        format!(
            "{:.4} at {}",
            m.modulus_margin.value,
            hz(m.modulus_margin.f)
        ),
    );
    row(
        out,
        "peak noise enhancement",
        format!(
            "{:.2} dB at {}",
            m.peak_noise_enhancement.db,
            hz(m.peak_noise_enhancement.f)
        ),
    );
    row(
        out,
        "closed-loop minimum",
        format!(
            "{:.2} dB at {}",
            m.closed_loop_min.db,
            hz(m.closed_loop_min.f)
        ),
    );
    row(
        out,
        &format!("open-loop peak ({}..{})", hz(m.band.0), hz(m.band.1)),
        format!(
            "{:.2} dB at {}",
            m.open_loop_peak.db,
            hz(m.open_loop_peak.f)
        ),
    );
    if r.name == "delayed" {
        row(
            out,
            "nulls bridged (below upper UGF)",
            m.nulls_bridged.to_string(),
        );
    }
    let slopes: Vec<String> = m
        .controller_slopes
        .iter()
        .map(|s| format!("{:.3} at {}", s.slope, hz(s.f)))
        .collect();
    row(out, "controller log-slope", slopes.join(", "));
}

/// The brief summary: the verdict first, then the margins, the requirements and the pulling.
fn brief_text(a: &DesignAnalysis, verdicts: &[Verdict]) -> String {
    let mut out = String::new();
    let d = &a.delayed;
    let _ = writeln!(out, "design {} ({})", a.design, a.origin);
    let _ = writeln!(out, "verdict: {}", verdict_line(d));
    if let Some(e) = &a.econ {
        let _ = writeln!(out, "  economized loop: {}", verdict_line(e));
    }
    for r in std::iter::once(d).chain(&a.econ) {
        if r.nyquist_matches_poles == Some(false) {
            let _ = writeln!(
                out,
                "  WARNING ({}): the Nyquist count and the number of right-half-plane roots \
                 found differ",
                loop_name(r)
            );
        }
    }
    let m = &d.margins;
    let _ = writeln!(out, "\nmargins of the delayed loop ({})", d.description);
    let row = |out: &mut String, k: &str, v: String| {
        let _ = writeln!(out, "  {k:<28} {v}");
    };
    let ugf = |c: &armlock::response::Crossing| {
        format!("{}, phase margin {:.1} deg", hz4(c.f), c.phase_margin_deg)
    };
    match m.lower_ugf {
        Some(c) => row(&mut out, "lower unity-gain frequency", ugf(&c)),
        None => row(&mut out, "lower unity-gain frequency", "none".into()),
    }
    match m.upper_ugf {
        Some(c) => row(&mut out, "upper unity-gain frequency", ugf(&c)),
        None => row(&mut out, "upper unity-gain frequency", "none".into()),
    }
    if let Some(c) = m.min_phase_margin {
        row(
            &mut out,
            "smallest phase margin",
            format!(
                "{:.1} deg at {}{}",
                c.phase_margin_deg,
                hz4(c.f),
                c.around_null.map_or(String::new(), |n| format!(
                    " (a crossing next to the arm null at {})",
                    hz4(n)
                ))
            ),
        );
    }
    row(
        &mut out,
        "gain margin",
        match m.gain_margin {
            Some(g) => format!("{:+.1} dB at {}", g.gain_margin_db, hz4(g.f)),
            None => "infinite (the phase never crosses -180 deg)".into(),
        },
    );
    row(
        &mut out,
        "modulus margin",
        format!(
            "min |1 + L| = {:.3} at {}",
            m.modulus_margin.value,
            hz4(m.modulus_margin.f)
        ),
    );
    row(
        &mut out,
        "max noise enhancement",
        format!(
            "{:.2} dB at {}",
            m.peak_noise_enhancement.db,
            hz4(m.peak_noise_enhancement.f)
        ),
    );
    let paired = m
        .crossings
        .iter()
        .filter(|c| c.around_null.is_some())
        .count();
    row(
        &mut out,
        "unity-gain crossings",
        format!("{} ({paired} in pairs around arm nulls)", m.crossings.len()),
    );
    if let Some(p) = &a.doppler_pulling {
        row(
            &mut out,
            "Doppler pulling",
            format!(
                "{:.2} MHz RMS (paper eq. 3, {:.1} h of {})",
                p.delayed_hz / 1e6,
                p.duration_s / 3600.0,
                if p.source.starts_with("embedded") {
                    "the shipped GRACE day"
                } else {
                    "ranging data"
                }
            ),
        );
    }
    if !verdicts.is_empty() {
        out.push_str(&armlock::requirements::verdict_lines(verdicts));
    }
    if let Some(e) = &a.econ {
        let em = &e.margins;
        let f = |c: Option<armlock::response::Crossing>| {
            c.map_or("none".to_string(), |c| {
                format!("{} (PM {:.1} deg)", hz4(c.f), c.phase_margin_deg)
            })
        };
        let _ = writeln!(
            out,
            "economized loop: lower UGF {}, upper UGF {}",
            f(em.lower_ugf),
            f(em.upper_ugf)
        );
    }
    out
}

/// The details behind `--verbose`: every figure of merit of each loop, the Doppler
/// estimates with their settings and the noise budget.
fn detail_text(a: &DesignAnalysis) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "\ngrid {} .. {} Hz, {} points/decade, dense around every arm null (offsets down to \
         {:e} relative)",
        a.settings.grid.f_min,
        a.settings.grid.f_max,
        a.settings.grid.points_per_decade,
        a.settings.grid.null_min_rel
    );
    loop_section(&mut out, &a.delayed);
    if let Some(e) = &a.econ {
        loop_section(&mut out, e);
    }
    if let Some(p) = &a.doppler_pulling {
        let _ = writeln!(
            out,
            "\nDoppler pulling (paper eq. 3) from {:.1} s of {} at {} s:",
            p.duration_s, p.source, p.dt_s
        );
        let _ = writeln!(
            out,
            "  delayed loop     {:.2} MHz RMS (Parseval over the whole series, mean and \
             end-to-end line removed)",
            p.delayed_hz / 1e6
        );
        if let Some(e) = p.econ_hz {
            let _ = writeln!(out, "  economized loop  {:.2} MHz RMS (the same)", e / 1e6);
        }
        let _ = writeln!(
            out,
            "  delayed loop     {:.2} MHz RMS keeping the end-to-end line (an artefact: the \
             FFT sees a jump from the last sample back to the first)",
            p.delayed_with_wraparound_hz / 1e6
        );
        for q in &p.psd {
            let _ = writeln!(
                out,
                "  from a PSD, {:>6} samples/segment ({:.2e} Hz bins): delayed loop {:.2} MHz \
                 (bin sum), {:.2} MHz (power-law interpolation)",
                q.nperseg,
                q.resolution_hz,
                q.delayed_bin_sum_hz / 1e6,
                q.delayed_hz / 1e6
            );
        }
    }
    let _ = writeln!(out, "\nnoise budget of the delayed loop, largest source:");
    for (f, name, v) in &a.budget_dominant {
        let _ = writeln!(
            out,
            "  at {:<10} {} ({v:.3e} Hz/√Hz)",
            hz(*f),
            source_name(name)
        );
    }
    out
}
