//! `armlock doppler`: ranging data through the paper's Doppler chain, with every stage saved.

use super::{AFTER_HELP, INPUTS, JSON_HELP, OPTIONS, OUTPUTS};
use armlock::link::doppler::{self, ChainConfig, ChainOutput, DopplerSummary};
use armlock::link::readers::{FlagPolicy, Format, Kind, L1bQuantity, ReadOptions};
use armlock::Error;
use ndarray::Array1;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Ranging-file format (`--format`).
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum FormatArg {
    /// From the first line: `header:` L1B, `D/M/YYYY,...` shipped CSV, else CSV.
    Auto,
    /// The shipped day's CSV layout.
    Shipped,
    /// A CSV with a header naming the columns.
    Csv,
    /// GRACE-FO Level-1B RL04 ASCII (KBR1B or LRI1B).
    L1b,
}

/// What to do with flagged L1B records (`--flagged`).
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum FlaggedArg {
    /// Keep them (they are still reported).
    Use,
    /// Drop them; a dropped record inside the data leaves a gap, which is an error.
    Reject,
}

/// Which L1B quantity (`--l1b-quantity`).
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum QuantityArg {
    /// `biased_range` (m), finite-differenced by the chain like the paper's.
    Range,
    /// `range_rate` (m/s), used directly.
    RangeRate,
}

/// Arguments of `armlock doppler`.
#[derive(clap::Args, Debug)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    /// Ranging file: the shipped CSV layout, a CSV with a header, or a GRACE-FO L1B product
    /// (KBR1B/LRI1B) [default: the embedded GRACE day 2010-07-27].
    #[arg(long = "in", value_name = "FILE", help_heading = INPUTS)]
    input: Option<PathBuf>,
    /// Input format.
    #[arg(long, value_enum, default_value = "auto", help_heading = INPUTS)]
    format: FormatArg,
    /// CSV: time column name.
    #[arg(long, value_name = "NAME", help_heading = INPUTS)]
    time_col: Option<String>,
    /// CSV: range column name.
    #[arg(long, value_name = "NAME", help_heading = INPUTS)]
    range_col: Option<String>,
    /// CSV: range-rate column name.
    #[arg(long, value_name = "NAME", help_heading = INPUTS)]
    range_rate_col: Option<String>,
    /// CSV: units for columns whose names carry none, e.g. `km` or `time=s,range=km`.
    #[arg(long, value_name = "UNITS", help_heading = INPUTS)]
    units: Option<String>,
    /// L1B: keep or reject records flagged as interpolated or phase breaks.
    #[arg(long, value_enum, value_name = "POLICY", default_value = "use", help_heading = INPUTS)]
    flagged: FlaggedArg,
    /// L1B: which quantity to use.
    #[arg(long, value_enum, value_name = "QUANTITY", default_value = "range", help_heading = INPUTS)]
    l1b_quantity: QuantityArg,
    /// Output directory (created if missing): doppler.npz, doppler.csv, doppler_asd.csv,
    /// summary.json, figures.
    #[arg(long, value_name = "DIR", default_value = "armlock-doppler", help_heading = OUTPUTS)]
    out: PathBuf,
    #[arg(long, help = JSON_HELP, help_heading = OUTPUTS)]
    json: bool,
    /// Laser wavelength, nm.
    #[arg(long, value_name = "NM", alias = "wavelength-nm", default_value_t = 1064.0, help_heading = OPTIONS)]
    wavelength: f64,
    /// Sample rate of the chain and of the Doppler series it writes, Hz.
    #[arg(long, value_name = "HZ", alias = "rate-hz", default_value_t = 10.0, help_heading = OPTIONS)]
    sample_rate: f64,
    /// Low-pass FIR length (taps).
    #[arg(long, value_name = "N", default_value_t = 128, help_heading = OPTIONS)]
    fir_taps: usize,
    /// Low-pass FIR -6 dB frequency, Hz.
    #[arg(long, value_name = "HZ", alias = "fir-cutoff-hz", default_value_t = 0.3, help_heading = OPTIONS)]
    fir_cutoff: f64,
}

/// Runs `armlock doppler`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let opts = ReadOptions {
        format: match args.format {
            FormatArg::Auto => Format::Auto,
            FormatArg::Shipped => Format::Shipped,
            FormatArg::Csv => Format::Csv,
            FormatArg::L1b => Format::L1b,
        },
        time_col: args.time_col.clone(),
        range_col: args.range_col.clone(),
        range_rate_col: args.range_rate_col.clone(),
        units: args.units.clone(),
        flagged: match args.flagged {
            FlaggedArg::Use => FlagPolicy::Use,
            FlaggedArg::Reject => FlagPolicy::Reject,
        },
        l1b_quantity: match args.l1b_quantity {
            QuantityArg::Range => L1bQuantity::Range,
            QuantityArg::RangeRate => L1bQuantity::RangeRate,
        },
        ..ReadOptions::default()
    };
    let cfg = ChainConfig {
        wavelength_m: args.wavelength * 1e-9,
        rate_hz: args.sample_rate,
        fir_taps: args.fir_taps,
        fir_cutoff_hz: args.fir_cutoff,
    };
    let out = doppler::process(args.input.as_deref(), &opts, &cfg)?;
    let summary = doppler::summarize(&out.series, out.data.report.median_step_s);
    std::fs::create_dir_all(&args.out).map_err(|e| Error::io(&args.out, e))?;
    write_npz(&args.out.join("doppler.npz"), &out)?;
    write_csv(&args.out.join("doppler.csv"), &out)?;
    let mut files = vec!["doppler.npz", "doppler.csv", "summary.json"];
    let mut notes = Vec::new();
    match spectra(&out) {
        Ok(sp) => {
            write_asd_csv(&args.out.join("doppler_asd.csv"), &sp)?;
            files.push("doppler_asd.csv");
            asd_figure(&sp, &out).save(&args.out, "doppler_asd")?;
            files.extend(["doppler_asd.svg", "doppler_asd.png"]);
        }
        Err(e) => notes.push(format!("no spectra: {e}")),
    }
    series_figure(&out).save(&args.out, "doppler_series")?;
    files.extend(["doppler_series.svg", "doppler_series.png"]);
    let doc = write_json(
        &args.out.join("summary.json"),
        &out,
        &summary,
        &files,
        &notes,
    )?;
    if args.json {
        return super::print_json(&doc);
    }
    print_summary(&out, &summary, &args.out);
    for n in &notes {
        println!("  note: {n}");
    }
    Ok(())
}

/// One-way Doppler ASDs before and after the low-pass, on one frequency grid.
struct Spectra {
    f: Vec<f64>,
    raw: Vec<f64>,
    filtered: Vec<f64>,
    nperseg: usize,
}

/// The spectra before and after the low-pass, by [`armlock::link::doppler::doppler_asd`]
/// (Welch, prewhitened above 1 mHz; its doc says why).
fn spectra(o: &ChainOutput) -> armlock::Result<Spectra> {
    use armlock::link::doppler::doppler_asd;
    let n = o.series.one_way_hz.len().saturating_sub(1);
    let nperseg = if n >= 6 << 17 {
        1 << 17
    } else {
        armlock::spectral::WelchConfig::default().segment_len(n)
    };
    let (f, raw) = doppler_asd(&o.doppler_raw_hz, o.series.dt, Some(nperseg))?;
    let (_, filtered) = doppler_asd(&o.series.one_way_hz, o.series.dt, Some(nperseg))?;
    Ok(Spectra {
        f,
        raw,
        filtered,
        nperseg,
    })
}

fn write_asd_csv(path: &Path, s: &Spectra) -> anyhow::Result<()> {
    armlock::io::write_atomic(path, |w| {
        writeln!(
            w,
            "f_hz,asd_one_way_raw_hz_rthz,asd_one_way_lowpassed_hz_rthz"
        )?;
        for i in 0..s.f.len() {
            writeln!(w, "{:.9e},{:.9e},{:.9e}", s.f[i], s.raw[i], s.filtered[i])?;
        }
        Ok(())
    })?;
    Ok(())
}

fn asd_figure(s: &Spectra, o: &ChainOutput) -> armlock::plot::Figure {
    use armlock::plot::{Figure, Panel, Series, Style};
    let f = &s.f[..];
    Figure::new(format!(
        "One-way Doppler ASD, {:.0} nm (Welch, {} s segments)",
        o.config.wavelength_m * 1e9,
        (s.nperseg as f64 * o.series.dt).round()
    ))
    .panel(
        Panel::loglog("Frequency [Hz]", "Doppler ASD [Hz/√Hz]")
            .series(Series::line("before the low-pass", f, &s.raw))
            .series(Series::line(
                format!("after the {}-tap FIR", o.fir.taps.len()),
                f,
                &s.filtered,
            ))
            .vline(
                o.fir.cutoff_hz,
                Style::new().dashed(),
                format!("-6 dB at {} Hz", o.fir.cutoff_hz),
            ),
    )
}

fn series_figure(o: &ChainOutput) -> armlock::plot::Figure {
    use armlock::plot::{Figure, Panel, Series};
    let hours: Vec<f64> = (0..o.series.one_way_hz.len())
        .map(|k| (o.t0_s + k as f64 * o.series.dt) / 3600.0)
        .collect();
    let rt: Vec<f64> = o.series.one_way_hz.iter().map(|v| 2e-6 * v).collect();
    let name = Path::new(&o.data.source)
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| o.data.source.clone());
    Figure::new(format!("Round-trip Doppler, {name}")).panel(
        Panel::linear("Time from first record [h]", "Round-trip Doppler [MHz]")
            .series(Series::line("", &hours, &rt)),
    )
}

fn write_npz(path: &Path, o: &ChainOutput) -> anyhow::Result<()> {
    let grid =
        |t0: f64, n: usize| -> Vec<f64> { (0..n).map(|k| t0 + k as f64 * o.series.dt).collect() };
    let ow = &o.series.one_way_hz;
    let rt: Vec<f64> = ow.iter().map(|v| 2.0 * v).collect();
    let t_series = grid(o.t0_s, ow.len());
    let t_raw = grid(o.raw_t0_s, o.doppler_raw_hz.len());
    armlock::io::write_atomic(path, |w| {
        // The zip writer's `Drop` retries a failed write and prints the failure raw; behind
        // the latch it sees success and the first error is reported once, with the file.
        let mut latched = None;
        let result = write_arrays(
            std::io::BufWriter::new(armlock::io::Latch::new(w.get_mut(), &mut latched)),
            o,
            &[
                ("t", &t_series[..]),
                ("doppler_one_way", &ow[..]),
                ("doppler_round_trip", &rt[..]),
                ("t_raw", &t_raw[..]),
                ("doppler_raw", &o.doppler_raw_hz[..]),
                ("t_input", &o.data.t_s[..]),
            ],
        );
        match latched {
            Some(e) => Err(e),
            None => result,
        }
    })?;
    Ok(())
}

/// The arrays of `doppler.npz` into `w`: `first`, then the input's own.
fn write_arrays<W: std::io::Write + std::io::Seek>(
    w: W,
    o: &ChainOutput,
    first: &[(&str, &[f64])],
) -> std::io::Result<()> {
    let a = |v: &[f64]| Array1::from_vec(v.to_vec());
    {
        let mut npz = ndarray_npy::NpzWriter::new(w);
        let mut add = |name: &str, v: &[f64]| {
            npz.add_array(name, &a(v))
                .map_err(|e| std::io::Error::other(format!("writing array {name}: {e}")))
        };
        for (name, v) in first {
            add(name, v)?;
        }
        match o.data.kind {
            Kind::Range => {
                add("range", &o.data.values)?;
                add("t_range_rate", &o.rate_t_s)?;
                add("range_rate", &o.range_rate_m_s)?;
            }
            Kind::RangeRate => {
                add("range_rate", &o.data.values)?;
            }
        }
        npz.finish()
            .map(|_| ())
            .map_err(|e| std::io::Error::other(format!("finishing the npz: {e}")))
    }
}

fn write_csv(path: &Path, o: &ChainOutput) -> anyhow::Result<()> {
    armlock::io::write_atomic(path, |w| {
        writeln!(w, "t_s,doppler_one_way_hz,doppler_round_trip_hz")?;
        for (k, v) in o.series.one_way_hz.iter().enumerate() {
            let t = o.t0_s + k as f64 * o.series.dt;
            writeln!(w, "{t:.3},{v:.6},{:.6}", 2.0 * v)?;
        }
        Ok(())
    })?;
    Ok(())
}

fn write_json(
    path: &Path,
    o: &ChainOutput,
    s: &DopplerSummary,
    files: &[&str],
    notes: &[String],
) -> anyhow::Result<serde_json::Value> {
    let v = serde_json::json!({
        "source": o.series.source,
        "input": o.data.source,
        "start_time": o.data.start_time,
        "t0_s": o.t0_s,
        "config": o.config,
        "fir": {
            "taps": o.fir.taps.len(),
            "cutoff_hz": o.fir.cutoff_hz,
            "group_delay_samples": o.fir.delay_samples(),
            "trimmed": "the first and last taps-1 samples at the chain rate (no zero padding)",
        },
        "summary": s,
        "reader": o.data.report,
        "files": files,
        "notes": notes,
        "spectra": "doppler_asd.csv: one-way Doppler ASD (one-sided, Hz/sqrt(Hz)) before and after the low-pass, Welch Hann 50 % overlap; above 1 mHz prewhitened (Welch of the first difference divided by (2 sin(pi f/fs))^2); DC dropped",
    });
    let text = serde_json::to_string_pretty(&v)?;
    armlock::io::write_bytes_atomic(path, text + "\n")?;
    Ok(v)
}

fn print_summary(o: &ChainOutput, s: &DopplerSummary, dir: &Path) {
    let r = &o.data.report;
    println!("Doppler chain: {}", o.series.source);
    println!(
        "  reader: {} — {} records ({} used, {} rejected), median step {} s",
        r.format, r.records, r.used, r.rejected, r.median_step_s
    );
    for f in &r.flags {
        println!(
            "  flag bit {} ({:?}, {}): {} records{}",
            f.bit,
            f.class,
            f.meaning,
            f.count,
            f.first_line
                .map(|l| format!(", first at line {l}"))
                .unwrap_or_default()
        );
    }
    for n in &r.notes {
        println!("  note: {n}");
    }
    println!(
        "  series: {:.1} s at {} Hz (t = 0 is {:.1} s after the first record; FIR {} taps, -6 dB at {} Hz, edges trimmed)",
        s.span_s, s.rate_hz, o.t0_s, o.fir.taps.len(), o.fir.cutoff_hz
    );
    println!(
        "  round-trip Doppler: peak to peak {:.4} MHz, RMS {:.4} MHz, mean {:.4} MHz",
        s.round_trip_p2p_hz / 1e6,
        s.round_trip_rms_hz / 1e6,
        s.round_trip_mean_hz / 1e6
    );
    match (s.dominant_period_s, s.dominant_amplitude_hz) {
        (Some(p), Some(a)) => println!(
            "  dominant period {:.1} s ({:.2} min), amplitude {:.4} MHz (round trip)",
            p,
            p / 60.0,
            a / 1e6
        ),
        _ => println!("  dominant period: series too short"),
    }
    println!("  wrote {}", dir.display());
}
