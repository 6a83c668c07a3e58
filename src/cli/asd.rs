//! `armlock asd`: amplitude spectral densities (Welch or LPSD) of saved series.
//!
//! Reads `.npz` (one array per channel, `t` skipped), `.npy` (one series), CSV (a header
//! naming the columns) and plain one-column text; the sample rate comes from the run's
//! `manifest.json` next to the file (`save_rate_hz`) or from `--rate`. Writes `asd.csv`,
//! `asd.json` and `asd.svg`/`asd.png` into `--out`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::Context;
use armlock::plot::{Figure, Legend, Panel, Series, Style};
use armlock::sim::output::{read_npy, Npz};
use armlock::spectral::{
    lpsd, stitch, Detrend, LpsdConfig, Method, Scaling, Spectrum, StitchConfig, WelchConfig,
    WelchPlanner, Window,
};
use armlock::{Error, Result};

/// Arguments.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Input files: .npz, .npy, .csv or plain text (one number per line).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Channel (array or CSV column) to analyse; repeat for several (default: all but `t`).
    #[arg(long = "channel")]
    pub channels: Vec<String>,
    /// Estimator.
    #[arg(long, default_value = "lpsd", value_parser = |s: &str| Method::parse(s).map_err(|e| e.to_string()))]
    pub method: Method,
    /// Sample rate in Hz for files without a `manifest.json` next to them.
    #[arg(long)]
    pub rate: Option<f64>,
    /// Window: hann, rect, nuttall, bh92, kaiser:BETA.
    #[arg(long, default_value = "hann", value_parser = |s: &str| Window::parse(s).map_err(|e| e.to_string()))]
    pub window: Window,
    /// Per-segment detrending: none, mean, linear.
    #[arg(long, default_value = "mean", value_parser = |s: &str| Detrend::parse(s).map_err(|e| e.to_string()))]
    pub detrend: Detrend,
    /// Overlap fraction (default: 0.5 for Welch, the window's recommended one for LPSD).
    #[arg(long)]
    pub overlap: Option<f64>,
    /// Welch segment length in samples (default: a power of two giving >= 8 averages).
    #[arg(long)]
    pub nperseg: Option<usize>,
    /// LPSD: desired number of frequencies (Jdes).
    #[arg(long, default_value_t = 1000)]
    pub jdes: usize,
    /// LPSD: desired number of averages (Kdes).
    #[arg(long, default_value_t = 100)]
    pub kdes: usize,
    /// Unit of the series, for the plot's axis label (e.g. Hz for frequency noise).
    #[arg(long, default_value = "unit")]
    pub unit: String,
    /// Draw the 68% uncertainty band of each trace.
    #[arg(long)]
    pub band: bool,
    /// Also stitch all traces (different sample rates) into one, column `stitched`; each
    /// trace is used from 4x its lowest frequency to 0.8 of its Nyquist frequency.
    #[arg(long)]
    pub stitch: bool,
    /// Output directory.
    #[arg(long, default_value = ".")]
    pub out: PathBuf,
}

/// One series to analyse.
struct Trace {
    name: String,
    x: Vec<f64>,
    fs: f64,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let (method, window, detrend) = (args.method, args.window, args.detrend);
    if let Some(r) = args.rate {
        if !(r.is_finite() && r > 0.0) {
            return Err(
                Error::input("--rate", format!("{r}: expected a positive rate in Hz")).into(),
            );
        }
    }
    let mut traces = Vec::new();
    for file in &args.files {
        traces.extend(read_traces(file, &args.channels, args.rate)?);
    }
    let mut planner = WelchPlanner::new();
    let mut spectra = Vec::with_capacity(traces.len());
    for t in &traces {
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
            fs: spectra.iter().map(|s| s.fs).fold(0.0, f64::max),
            window: s0.window,
            detrend: s0.detrend,
            overlap: s0.overlap,
            scaling: s0.scaling,
            method: s0.method,
        });
        traces.push(Trace {
            name: "stitched".into(),
            x: vec![],
            fs: spectra.last().map(|s| s.fs).unwrap_or(0.0),
        });
    }
    std::fs::create_dir_all(&args.out).map_err(|e| Error::io(&args.out, e))?;
    write_csv(&args.out.join("asd.csv"), &traces, &spectra)?;
    write_json(
        &args.out.join("asd.json"),
        &traces,
        &spectra,
        method,
        &seams,
    )?;
    let seam_hz: Vec<f64> = seams.iter().filter_map(|s| s["f_hz"].as_f64()).collect();
    plot(&args, &traces, &spectra, &seam_hz)?;
    eprintln!(
        "asd: {} trace(s) -> {}",
        traces.len(),
        args.out.join("asd.{csv,json,svg,png}").display()
    );
    Ok(())
}

/// Puts the trace name in front of a library error's origin.
fn name_origin(e: Error, name: &str) -> Error {
    match e {
        Error::Input { origin, message } => Error::input(format!("{name}: {origin}"), message),
        other => other,
    }
}

/// The sample rate for `file`: `save_rate_hz` from `manifest.json` next to it, or `--rate`.
fn sample_rate(file: &Path, rate: Option<f64>) -> Result<f64> {
    let manifest = file
        .parent()
        .unwrap_or_else(|| Path::new("."))
        .join("manifest.json");
    if manifest.is_file() {
        let text = std::fs::read_to_string(&manifest).map_err(|e| Error::io(&manifest, e))?;
        let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
            Error::input(
                manifest.display().to_string(),
                format!("not valid JSON: {e}"),
            )
        })?;
        let fs = v
            .get("save_rate_hz")
            .and_then(|r| r.as_f64())
            .ok_or_else(|| {
                Error::input(
                    format!("{}: save_rate_hz", manifest.display()),
                    "missing or not a number: expected the saved series' rate in Hz",
                )
            })?;
        if !(fs.is_finite() && fs > 0.0) {
            return Err(Error::input(
                format!("{}: save_rate_hz", manifest.display()),
                format!("{fs}: expected a positive rate in Hz"),
            ));
        }
        if let Some(r) = rate {
            if (r - fs).abs() > 1e-9 * fs {
                return Err(Error::input(
                    "--rate",
                    format!(
                        "{r} Hz contradicts {} (save_rate_hz = {fs})",
                        manifest.display()
                    ),
                ));
            }
        }
        return Ok(fs);
    }
    rate.ok_or_else(|| {
        Error::input(
            file.display().to_string(),
            "no sample rate: no manifest.json next to the file; give --rate HZ",
        )
    })
}

fn read_traces(file: &Path, channels: &[String], rate: Option<f64>) -> Result<Vec<Trace>> {
    let fname = file.display().to_string();
    if !file.is_file() {
        return Err(Error::io(
            file,
            std::io::Error::new(std::io::ErrorKind::NotFound, "no such file (or not a file)"),
        ));
    }
    let ext = file
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let series: Vec<(Option<String>, Vec<f64>)> = match ext.as_str() {
        "npz" => read_npz(file, channels)?
            .into_iter()
            .map(|(c, x)| (Some(c), x))
            .collect(),
        // A single series: `--channel` selects within multi-channel files only.
        "npy" => vec![(None, read_npy(file)?)],
        "csv" => read_csv(file, channels)?
            .into_iter()
            .map(|(c, x)| (Some(c), x))
            .collect(),
        _ => vec![(None, read_text(file)?)],
    };
    let fs = sample_rate(file, rate)?;
    Ok(series
        .into_iter()
        .map(|(c, x)| Trace {
            name: match c {
                Some(c) => format!("{fname}:{c}"),
                None => fname.clone(),
            },
            x,
            fs,
        })
        .collect())
}

fn is_time(name: &str) -> bool {
    matches!(name, "t" | "time" | "t_s" | "time_s")
}

/// Picks the requested channels from `available` (all but time if none requested).
fn pick(fname: &str, available: &[String], channels: &[String]) -> Result<Vec<String>> {
    if channels.is_empty() {
        let v: Vec<String> = available.iter().filter(|c| !is_time(c)).cloned().collect();
        if v.is_empty() {
            return Err(Error::input(fname, "no data channels (only a time column)"));
        }
        return Ok(v);
    }
    for c in channels {
        if !available.contains(c) {
            return Err(Error::input(
                fname,
                format!("unknown channel `{c}`: available {}", available.join(", ")),
            ));
        }
    }
    Ok(channels.to_vec())
}

fn read_npz(file: &Path, channels: &[String]) -> Result<Vec<(String, Vec<f64>)>> {
    let fname = file.display().to_string();
    let mut npz = Npz::open(file)?;
    let names = npz.names().to_vec();
    pick(&fname, &names, channels)?
        .into_iter()
        .map(|c| Ok((c.clone(), npz.array(&c)?)))
        .collect()
}

fn read_csv(file: &Path, channels: &[String]) -> Result<Vec<(String, Vec<f64>)>> {
    let fname = file.display().to_string();
    let mut rd = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_path(file)
        .map_err(|e| Error::input(&fname, format!("cannot read CSV: {e}")))?;
    let header: Vec<String> = rd
        .headers()
        .map_err(|e| Error::input(format!("{fname}:1"), format!("bad header: {e}")))?
        .iter()
        .map(|s| s.to_string())
        .collect();
    let chosen = pick(&fname, &header, channels)?;
    let idx: Vec<usize> = chosen
        .iter()
        .map(|c| header.iter().position(|h| h == c).unwrap_or(0))
        .collect();
    let mut cols = vec![Vec::new(); idx.len()];
    for (r, rec) in rd.records().enumerate() {
        let line = r + 2;
        let rec = rec.map_err(|e| Error::input(format!("{fname}:{line}"), format!("{e}")))?;
        for (k, &i) in idx.iter().enumerate() {
            let cell = rec.get(i).unwrap_or("");
            let v: f64 = cell.parse().map_err(|_| {
                Error::input(
                    format!("{fname}:{line}"),
                    format!("column `{}`: `{cell}` is not a number", chosen[k]),
                )
            })?;
            cols[k].push(v);
        }
    }
    Ok(chosen.into_iter().zip(cols).collect())
}

fn read_text(file: &Path) -> Result<Vec<f64>> {
    let fname = file.display().to_string();
    let text = std::fs::read_to_string(file).map_err(|e| Error::io(file, e))?;
    let mut x = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let v: f64 = l.parse().map_err(|_| {
            Error::input(
                format!("{fname}:{}", i + 1),
                format!("`{l}` is not a number: expected one value per line"),
            )
        })?;
        x.push(v);
    }
    Ok(x)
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
    seams: &[serde_json::Value],
) -> Result<()> {
    let per: Vec<serde_json::Value> = traces
        .iter()
        .zip(spectra)
        .map(|(t, s)| {
            serde_json::json!({
                "name": t.name,
                "samples": t.x.len(),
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
        "window": s0.window.name(),
        "enbw_bins": s0.enbw_bins,
        "overlap": s0.overlap,
        "detrend": s0.detrend,
        "scaling": "one-sided amplitude spectral density, unit/sqrt(Hz)",
        "traces": per,
        "seams": seams,
    });
    let text = serde_json::to_string_pretty(&doc).map_err(|e| Error::failed(e.to_string()))?;
    armlock::io::write_bytes_atomic(path, text)
}

fn plot(args: &Args, traces: &[Trace], spectra: &[Spectrum], seams: &[f64]) -> anyhow::Result<()> {
    let mut panel = Panel::loglog("Frequency [Hz]", format!("ASD [{}/√Hz]", args.unit));
    if traces.len() > 4 {
        panel = panel.legend(Legend::Outside);
    }
    for (t, s) in traces.iter().zip(spectra) {
        // DC (Welch's first bin) cannot be drawn on a log axis.
        let k0 = s.f.iter().position(|&f| f > 0.0).unwrap_or(0);
        let mut ser = Series::line(&t.name, &s.f[k0..], &s.asd()[k0..]);
        if args.band {
            let (lo, hi) = s.asd_band(1.0);
            ser = ser.with_band(&lo[k0..], &hi[k0..]);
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
