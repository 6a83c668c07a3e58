//! `armlock asd`'s inputs: the series of each file and what the run's `manifest.json`
//! next to it says (sample rate, channel units, the decimator's passband edge).

use std::path::Path;

use armlock::sim::output::{read_npy, Npz};
use armlock::spectral::input;
use armlock::{Error, Result};

use super::{FigMeta, Trace};

/// The sample rate for `file`: `save_rate_hz` from `manifest.json` next to it, or
/// `--sample-rate`.
pub(super) fn sample_rate(file: &Path, rate: Option<f64>) -> Result<f64> {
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
                    "--sample-rate",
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
            "no sample rate: no manifest.json next to the file; give --sample-rate HZ",
        )
    })
}

pub(super) fn read_traces(
    file: &Path,
    channels: &[String],
    rate: Option<f64>,
) -> Result<Vec<Trace>> {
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
        "csv" => input::parse_csv(&input::read_text_file(file)?, &fname, channels)?
            .into_iter()
            .map(|(c, x)| (Some(c), x))
            .collect(),
        _ => vec![(
            None,
            input::parse_lines(&input::read_text_file(file)?, &fname)?,
        )],
    };
    let fs = sample_rate(file, rate)?;
    let meta = manifest_meta(file);
    Ok(series
        .into_iter()
        .map(|(c, x)| Trace {
            name: match &c {
                Some(c) => format!("{fname}:{c}"),
                None => fname.clone(),
            },
            x,
            fs,
            skipped: 0,
            fig: FigMeta {
                unit: c.as_ref().and_then(|c| meta.0.get(c).cloned()),
                channel: c,
                f_max: meta.1,
            },
        })
        .collect())
}

fn read_npz(file: &Path, channels: &[String]) -> Result<Vec<(String, Vec<f64>)>> {
    let fname = file.display().to_string();
    let mut npz = Npz::open(file)?;
    let names = npz.names().to_vec();
    input::pick(&fname, &names, channels)?
        .into_iter()
        .map(|c| Ok((c.clone(), npz.array(&c)?)))
        .collect()
}

/// Channel units and the decimator's passband edge from the `manifest.json` next to `file`
/// (empty if there is none or it says nothing; the rate itself is read by [`sample_rate`]).
pub(super) fn manifest_meta(
    file: &Path,
) -> (std::collections::HashMap<String, String>, Option<f64>) {
    let path = file
        .parent()
        .unwrap_or_else(|| Path::new("."))
        .join("manifest.json");
    let Some(v) = std::fs::read_to_string(&path)
        .ok()
        .and_then(|s| serde_json::from_str::<serde_json::Value>(&s).ok())
    else {
        return Default::default();
    };
    let units = v["channels"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|c| Some((c["name"].as_str()?.into(), c["unit"].as_str()?.into())))
                .collect()
        })
        .unwrap_or_default();
    // Decimated (saved below the simulation rate): flat to 0.4 of the saved rate.
    let f_max = match (v["sample_rate_hz"].as_f64(), v["save_rate_hz"].as_f64()) {
        (Some(sim), Some(save)) if save < sim => Some(0.4 * save),
        _ => None,
    };
    (units, f_max)
}
