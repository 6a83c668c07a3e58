//! `armlock asd`: amplitude spectral densities (Welch or LPSD) of saved series.
//!
//! Reads `.npz` (one array per channel, `t` skipped), `.npy` (one series), CSV (a header
//! naming the columns) and plain one-column text; the sample rate comes from the run's
//! `manifest.json` next to the file (`save_rate_hz`) or from `--sample-rate`. Writes
//! `asd.csv`, `asd.json` and `asd.svg`/`asd.png` into `--out` (default `armlock-asd/`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::Context;
use armlock::plot::{Figure, Panel, Series, Style};
use armlock::spectral::{
    lpsd, stitch, Detrend, LpsdConfig, Method, Scaling, Spectrum, StitchConfig, WelchConfig,
    WelchPlanner, Window,
};
use armlock::{Error, Result};

mod read;

use read::read_traces;

use super::{AFTER_HELP, INPUTS, JSON_HELP, OPTIONS, OUTPUTS};

/// Estimator (`--method`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MethodArg {
    /// Log-spaced frequencies, resolution growing with frequency (Troebs & Heinzel).
    Lpsd,
    /// Welch's averaged periodogram: one resolution at every frequency.
    Welch,
}

/// Per-segment detrending (`--detrend`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum DetrendArg {
    /// Keep the segment as it is.
    #[value(alias = "off")]
    None,
    /// Remove the segment's mean.
    #[value(alias = "constant")]
    Mean,
    /// Remove the segment's least-squares line.
    Linear,
}

/// Arguments.
#[derive(clap::Args, Debug)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    /// Input files: .npz (one array per channel, `t` skipped), .npy, .csv (a header naming
    /// the columns) or plain text (one number per line).
    #[arg(required = true, value_name = "FILE", display_order = 0, help_heading = INPUTS)]
    pub files: Vec<PathBuf>,
    /// Channel (array or CSV column) to analyse; repeat for several [default: all but `t`].
    #[arg(long = "channel", value_name = "NAME", display_order = 1, help_heading = INPUTS)]
    pub channels: Vec<String>,
    /// Sample rate of the data, Hz, for files without a `manifest.json` next to them (a run's
    /// manifest gives `save_rate_hz`).
    #[arg(long, value_name = "HZ", alias = "rate", allow_hyphen_values = true, display_order = 2, help_heading = INPUTS)]
    pub sample_rate: Option<f64>,
    /// Seconds to drop from the start of every series (warm-up, lock transient): the
    /// samples at times below SECONDS.
    #[arg(long, value_name = "SECONDS", default_value_t = 0.0, allow_hyphen_values = true, display_order = 3, help_heading = INPUTS)]
    pub skip: f64,
    /// Output directory (created if missing): asd.csv, asd.json, asd.svg, asd.png.
    #[arg(long, value_name = "DIR", default_value = "armlock-asd", help_heading = OUTPUTS)]
    pub out: PathBuf,
    #[arg(long, help = JSON_HELP, help_heading = OUTPUTS)]
    pub json: bool,
    /// Unit of the series, for the figure's axis label (e.g. Hz for frequency noise).
    #[arg(long, default_value = "unit", help_heading = OUTPUTS)]
    pub unit: String,
    /// Draw the 68% uncertainty band of each trace.
    #[arg(long, help_heading = OUTPUTS)]
    pub band: bool,
    /// Estimator.
    #[arg(long, value_enum, ignore_case = true, default_value_t = MethodArg::Lpsd, help_heading = OPTIONS)]
    pub method: MethodArg,
    /// Window: hann, rect, nuttall, bh92 or kaiser:BETA.
    #[arg(long, value_name = "WINDOW", default_value = "hann", value_parser = |s: &str| Window::parse(s).map_err(|e| e.to_string()), help_heading = OPTIONS)]
    pub window: Window,
    /// Per-segment detrending.
    #[arg(long, value_enum, ignore_case = true, default_value_t = DetrendArg::Mean, help_heading = OPTIONS)]
    pub detrend: DetrendArg,
    /// Overlap fraction [default: 0.5 for Welch, the window's recommended one for LPSD].
    #[arg(long, value_name = "FRACTION", help_heading = OPTIONS)]
    pub overlap: Option<f64>,
    /// Welch: segment length in samples [default: a power of two giving >= 8 averages].
    #[arg(long, value_name = "N", help_heading = OPTIONS)]
    pub nperseg: Option<usize>,
    /// LPSD: desired number of frequencies (Jdes).
    #[arg(long, value_name = "N", default_value_t = 1000, help_heading = OPTIONS)]
    pub jdes: usize,
    /// LPSD: desired number of averages (Kdes).
    #[arg(long, value_name = "N", default_value_t = 100, help_heading = OPTIONS)]
    pub kdes: usize,
    /// Also stitch all traces (different sample rates) into one, column `stitched`; each
    /// trace is used from 4x its lowest frequency to 0.8 of its Nyquist frequency.
    #[arg(long, help_heading = OPTIONS)]
    pub stitch: bool,
}

/// One series to analyse.
struct Trace {
    name: String,
    x: Vec<f64>,
    fs: f64,
    /// Samples dropped from the start (`--skip`).
    skipped: usize,
    /// For the figure: the legend label (the channel name) and what the run's manifest says.
    fig: FigMeta,
}

/// What the figure needs to know about a trace beyond its samples.
#[derive(Clone, Debug, Default)]
struct FigMeta {
    /// Channel name (`None` for single-series files): the legend label.
    channel: Option<String>,
    /// The channel's unit from `manifest.json` (e.g. `Hz`).
    unit: Option<String>,
    /// Upper edge of the trustworthy band (Hz): `0.4 fs` for a decimated run (the
    /// decimator's passband edge; above it its stopband, not the signal, shapes the ASD).
    f_max: Option<f64>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let method = match args.method {
        MethodArg::Lpsd => Method::Lpsd,
        MethodArg::Welch => Method::Welch,
    };
    let detrend = match args.detrend {
        DetrendArg::None => Detrend::None,
        DetrendArg::Mean => Detrend::Mean,
        DetrendArg::Linear => Detrend::Linear,
    };
    let window = args.window;
    if let Some(r) = args.sample_rate {
        if !(r.is_finite() && r > 0.0) {
            return Err(Error::input(
                "--sample-rate",
                format!("{r}: expected a positive rate in Hz"),
            )
            .into());
        }
    }
    if !(args.skip.is_finite() && args.skip >= 0.0) {
        return Err(Error::input(
            "--skip",
            format!("{}: expected a duration in seconds, >= 0", args.skip),
        )
        .into());
    }
    let mut traces = Vec::new();
    for file in &args.files {
        traces.extend(read_traces(file, &args.channels, args.sample_rate)?);
    }
    for t in &mut traces {
        skip(t, args.skip)?;
    }
    // Without --channel every channel is estimated: a constant one (no Doppler in the run)
    // is left out with a note; a channel asked for by name must vary.
    if args.channels.is_empty() && traces.len() > 1 {
        traces.retain(|t| match armlock::spectral::check_varies(&t.x, &t.name) {
            Ok(()) => true,
            Err(e) => {
                eprintln!("note: skipping {e}");
                false
            }
        });
    }
    let mut planner = WelchPlanner::new();
    let mut spectra = Vec::with_capacity(traces.len());
    for t in &traces {
        armlock::spectral::check_varies(&t.x, &t.name)?;
        let s = match method {
            Method::Welch => planner.welch(
                &t.x,
                t.fs,
                &WelchConfig {
                    nperseg: args.nperseg,
                    overlap: args.overlap.unwrap_or(0.5),
                    window,
                    detrend,
                    scaling: Scaling::Density,
                },
            ),
            Method::Lpsd => lpsd(
                &t.x,
                t.fs,
                &LpsdConfig {
                    jdes: args.jdes,
                    kdes: args.kdes,
                    overlap: args.overlap,
                    window,
                    detrend,
                    ..Default::default()
                },
            ),
        }
        .map_err(|e| name_origin(e, &t.name))?;
        spectra.push(s);
    }
    let mut seams = Vec::new();
    if args.stitch {
        let st = stitch(&spectra, &StitchConfig::default())?;
        for s in &st.seams {
            seams.push(serde_json::json!({
                "f_hz": s.f_hz,
                "from": traces[s.from].name,
                "to": traces[s.to].name,
            }));
            eprintln!(
                "asd: seam at {:.4e} Hz: {} -> {}",
                s.f_hz, traces[s.from].name, traces[s.to].name
            );
        }
        let s0 = &spectra[0];
        spectra.push(Spectrum {
            f: st.f,
            psd: st.psd,
            averages: st.averages,
            eff_averages: st.eff_averages,
            resolution_hz: st.resolution_hz,
            segment_len: st.segment_len,
            enbw_bins: s0.enbw_bins,
            sample_rate_hz: spectra.iter().map(|s| s.sample_rate_hz).fold(0.0, f64::max),
            window: s0.window,
            detrend: s0.detrend,
            overlap: s0.overlap,
            scaling: s0.scaling,
            method: s0.method,
        });
        traces.push(Trace {
            name: "stitched".into(),
            x: vec![],
            skipped: 0,
            fs: spectra.last().map(|s| s.sample_rate_hz).unwrap_or(0.0),
            fig: FigMeta {
                channel: Some("stitched".into()),
                ..FigMeta::default()
            },
        });
    }
    std::fs::create_dir_all(&args.out).map_err(|e| Error::io(&args.out, e))?;
    write_csv(&args.out.join("asd.csv"), &traces, &spectra)?;
    let doc = write_json(
        &args.out.join("asd.json"),
        &traces,
        &spectra,
        method,
        args.skip,
        &seams,
    )?;
    let seam_hz: Vec<f64> = seams.iter().filter_map(|s| s["f_hz"].as_f64()).collect();
    plot(&args, &traces, &spectra, &seam_hz)?;
    if args.json {
        return super::print_json(&doc);
    }
    eprintln!(
        "asd: {} trace(s) -> {}",
        traces.len(),
        args.out.join("asd.{csv,json,svg,png}").display()
    );
    Ok(())
}

/// Drops the samples of `t` at times below `seconds` (sample `k` is at `k / fs`).
fn skip(t: &mut Trace, seconds: f64) -> Result<()> {
    // The tolerance keeps a sample exactly at `seconds` despite rounding (0.1 * 100 Hz).
    if seconds == 0.0 {
        return Ok(());
    }
    let n = (seconds * t.fs - 1e-9).ceil().max(0.0);
    if n >= t.x.len() as f64 {
        return Err(Error::input(
            "--skip",
            format!(
                "{seconds} s is not shorter than `{}`: {} samples at {} Hz are {} s",
                t.name,
                t.x.len(),
                t.fs,
                t.x.len() as f64 / t.fs
            ),
        ));
    }
    let n = n as usize;
    t.x.drain(..n);
    t.skipped = n;
    Ok(())
}

/// Puts the trace name in front of a library error's origin.
fn name_origin(e: Error, name: &str) -> Error {
    match e {
        Error::Input { origin, message } => Error::input(format!("{name}: {origin}"), message),
        other => other,
    }
}

/// `frequency_hz` then one ASD column per trace over the union of their frequencies
/// (empty where a trace has no value at that frequency).
fn write_csv(path: &Path, traces: &[Trace], spectra: &[Spectrum]) -> Result<()> {
    let mut rows: BTreeMap<u64, Vec<Option<f64>>> = BTreeMap::new();
    for (k, s) in spectra.iter().enumerate() {
        for (f, a) in s.f.iter().zip(s.asd()) {
            // Positive finite f64 order like their bit patterns.
            let e = rows
                .entry(f.to_bits())
                .or_insert_with(|| vec![None; spectra.len()]);
            e[k] = Some(a);
        }
    }
    armlock::io::write_atomic(path, |out| {
        let mut w = csv::Writer::from_writer(out);
        let io = std::io::Error::other;
        let mut header = vec!["frequency_hz".to_string()];
        header.extend(traces.iter().map(|t| t.name.clone()));
        w.write_record(&header).map_err(io)?;
        for (fb, vals) in rows {
            let mut rec = vec![format!("{:e}", f64::from_bits(fb))];
            rec.extend(
                vals.iter()
                    .map(|v| v.map(|a| format!("{a:e}")).unwrap_or_default()),
            );
            w.write_record(&rec).map_err(io)?;
        }
        w.flush()
    })
}

fn range(v: impl Iterator<Item = f64>) -> [f64; 2] {
    v.fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], x| {
        [lo.min(x), hi.max(x)]
    })
}

fn write_json(
    path: &Path,
    traces: &[Trace],
    spectra: &[Spectrum],
    method: Method,
    skip_s: f64,
    seams: &[serde_json::Value],
) -> Result<serde_json::Value> {
    let per: Vec<serde_json::Value> = traces
        .iter()
        .zip(spectra)
        .map(|(t, s)| {
            serde_json::json!({
                "name": t.name,
                "samples": t.x.len(),
                "skipped_samples": t.skipped,
                "sample_rate_hz": t.fs,
                "frequencies": s.len(),
                "frequency_range_hz": range(s.f.iter().cloned()),
                "averages_range": range(s.averages.iter().map(|&a| a as f64)),
                "eff_averages_range": range(s.eff_averages.iter().cloned()),
                "resolution_range_hz": range(s.resolution_hz.iter().cloned()),
                "enbw_range_hz": range(s.enbw_hz().into_iter()),
                "segment_len_range": range(s.segment_len.iter().map(|&l| l as f64)),
            })
        })
        .collect();
    let s0 = &spectra[0];
    let doc = serde_json::json!({
        "method": method,
        "skip_s": skip_s,
        "window": s0.window.name(),
        "enbw_bins": s0.enbw_bins,
        "overlap": s0.overlap,
        "detrend": s0.detrend,
        "scaling": "one-sided amplitude spectral density, unit/sqrt(Hz)",
        "traces": per,
        "seams": seams,
    });
    let text = serde_json::to_string_pretty(&doc).map_err(|e| Error::failed(e.to_string()))?;
    armlock::io::write_bytes_atomic(path, text)?;
    Ok(doc)
}

fn plot(args: &Args, traces: &[Trace], spectra: &[Spectrum], seams: &[f64]) -> anyhow::Result<()> {
    // The unit: `--unit` if given, else the manifest's when all traces agree.
    let units: std::collections::BTreeSet<&str> = traces
        .iter()
        .filter_map(|t| t.fig.unit.as_deref())
        .collect();
    let unit = if args.unit != "unit" || units.len() != 1 {
        args.unit.as_str()
    } else {
        units.first().copied().unwrap_or("unit")
    };
    let mut panel = Panel::loglog("Frequency [Hz]", format!("ASD [{unit}/√Hz]"));
    // Legend: channel names, with the file's name only when several files are drawn.
    let several_files = args.files.len() > 1;
    for (t, s) in traces.iter().zip(spectra) {
        // DC (Welch's first bin) cannot be drawn on a log axis, and a decimated run's
        // spectrum above its passband edge is the decimator's stopband.
        let k0 = s.f.iter().position(|&f| f > 0.0).unwrap_or(0);
        let k1 = t
            .fig
            .f_max
            .map_or(s.f.len(), |fm| s.f.partition_point(|&f| f <= fm))
            .max(k0 + 1)
            .min(s.f.len());
        let label = match (&t.fig.channel, several_files) {
            (Some(c), false) => c.clone(),
            _ => t.name.clone(),
        };
        let asd = s.asd();
        let mut ser = Series::line(label, &s.f[k0..k1], &asd[k0..k1]);
        if args.band {
            let (lo, hi) = s.asd_band(1.0);
            ser = ser.with_band(&lo[k0..k1], &hi[k0..k1]);
        }
        panel = panel.series(ser);
    }
    for (k, &f) in seams.iter().enumerate() {
        let label = if k == 0 { "seam" } else { "" };
        panel = panel.vline(f, Style::new().dashed(), label);
    }
    let title = match spectra[0].method {
        Method::Lpsd => "Amplitude spectral density (LPSD)",
        Method::Welch => "Amplitude spectral density (Welch)",
    };
    Figure::new(title)
        .panel(panel)
        .save(&args.out, "asd")
        .context("writing the ASD figure")?;
    Ok(())
}
