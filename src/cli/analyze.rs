//! `armlock analyze`: the exact-delay frequency-domain analysis of a design.

use armlock::response::{DesignAnalysis, LoopReport, MarginSettings};
use armlock::run::{AnalyzeRequest, DopplerSource};
use armlock::Error;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Design: a preset name (`grace-fo`, `table2`) or a design file (TOML).
    #[arg(long, default_value = "grace-fo")]
    pub design: String,
    /// Override a design key, validated like the file (repeatable): `--set stages.G0.k=6`.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = super::set_arg)]
    pub set: Vec<(String, String)>,
    /// Output directory (created if missing).
    #[arg(long, default_value = "armlock-analyze")]
    pub out: PathBuf,
    /// Print summary.json to stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Skip the Doppler: by default the pulling estimate (paper eq. 3) and the budget's
    /// Doppler term use the shipped GRACE day (round-trip Doppler = twice one-way), by
    /// Parseval on the series and from Welch PSDs at several resolutions.
    #[arg(long)]
    pub no_doppler: bool,
    /// Lowest frequency of the analysis grid (Hz).
    #[arg(long, default_value_t = 1e-5)]
    pub f_min: f64,
    /// Highest frequency of the analysis grid (Hz).
    #[arg(long, default_value_t = 1e5)]
    pub f_max: f64,
    /// Points per decade of the base log grid.
    #[arg(long, default_value_t = 200)]
    pub per_decade: usize,
}

/// The analysis settings from the command line, validated.
fn settings(args: &Args) -> Result<MarginSettings, Error> {
    let mut s = MarginSettings::default();
    let ok = |x: f64| x.is_finite() && x > 0.0;
    if !ok(args.f_min) || !ok(args.f_max) || args.f_min >= args.f_max {
        return Err(Error::input(
            "--f-min/--f-max",
            format!(
                "need finite 0 < f_min < f_max, got f_min = {}, f_max = {}",
                args.f_min, args.f_max
            ),
        ));
    }
    if !(1..=10_000).contains(&args.per_decade) {
        return Err(Error::input(
            "--per-decade",
            format!("need 1..=10000 points per decade, got {}", args.per_decade),
        ));
    }
    s.grid.f_min = args.f_min;
    s.grid.f_max = args.f_max;
    s.grid.points_per_decade = args.per_decade;
    Ok(s)
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let req = AnalyzeRequest {
        design: args.design.as_str().into(),
        overrides: args.set.clone(),
        doppler: if args.no_doppler {
            DopplerSource::None
        } else {
            DopplerSource::Shipped
        },
        settings: settings(&args)?,
        out: Some(args.out.clone()),
        figures: true,
    };
    let r = armlock::run::analyze(&req)?;
    if args.json {
        println!("{}", r.json);
    } else {
        print!("{}", summary_text(&r.analysis));
        println!("wrote {}", args.out.display());
    }
    Ok(())
}

/// Frequency with a sensible unit.
fn hz(f: f64) -> String {
    if f < 1.0 {
        format!("{:.4} mHz", f * 1e3)
    } else if f < 1e3 {
        format!("{:.4} Hz", f)
    } else {
        format!("{:.4} kHz", f * 1e-3)
    }
}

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
                "UNSTABLE ({} encirclements; growing poles: {})",
                v.encirclements,
                if poles.is_empty() {
                    "none found".to_string()
                } else {
                    poles.join("; ")
                }
            )
        }
    }
}

fn loop_section(out: &mut String, r: &LoopReport) {
    let m = &r.margins;
    let _ = writeln!(out, "\n[{}] {}", r.name, r.description);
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
        format!("{} ({} in pairs around nulls)", m.crossings.len(), paired),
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
            c.around_null
                .map_or(String::new(), |n| format!("  (pair around null {})", hz(n)))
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
                    .map_or(String::new(), |n| format!(" (around null {})", hz(n)))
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

fn summary_text(a: &DesignAnalysis) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "armlock analyze: design {} ({})", a.design, a.origin);
    let _ = writeln!(
        out,
        "grid {} .. {} Hz, {} points/decade, dense around every null (offsets down to {:e} relative)",
        a.settings.grid.f_min, a.settings.grid.f_max, a.settings.grid.points_per_decade, a.settings.grid.null_min_rel
    );
    loop_section(&mut out, &a.delayed);
    if let Some(e) = &a.econ {
        loop_section(&mut out, e);
    }
    if let Some(p) = &a.doppler_pulling {
        let _ = writeln!(
            out,
            "\nDoppler pulling (eq. 3, {:.1} s of {} at {} s, Parseval, mean and end-to-end line removed):",
            p.duration_s, p.source, p.dt_s
        );
        let _ = writeln!(
            out,
            "  delayed loop {:.2} MHz RMS (with the FFT's wrap-around step: {:.2} MHz)",
            p.delayed_hz / 1e6,
            p.delayed_with_wraparound_hz / 1e6
        );
        if let Some(e) = p.econ_hz {
            let _ = writeln!(out, "  econ loop    {:.2} MHz RMS", e / 1e6);
        }
        for q in &p.psd {
            let _ = writeln!(
                out,
                "  from a PSD, {:>6} samples/segment ({:.2e} Hz bins): delayed loop {:.2} MHz",
                q.nperseg,
                q.resolution_hz,
                q.delayed_hz / 1e6
            );
        }
    }
    let _ = writeln!(out, "\nnoise budget (delayed loop) dominant source:");
    for (f, name, v) in &a.budget_dominant {
        let _ = writeln!(out, "  {:<10} {name} ({v:.3e} Hz/sqrt(Hz))", hz(*f));
    }
    out
}
