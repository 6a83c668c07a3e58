//! `doppler`: ranging data through the paper's Doppler chain (as `armlock doppler`).

use crate::errors::{input, to_pyobj, IntoPy};
use armlock::link::doppler::{process, summarize, ChainConfig};
use armlock::link::readers::{FlagPolicy, Format, L1bQuantity, ReadOptions};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// Runs the chain on `path` (the embedded GRACE day 2010-07-27 when `None`) and returns a
/// dict: `t` (s), `one_way_hz` (the final one-way Doppler), `dt`, `source`, the stages
/// (`rate_t_s`, `range_rate_m_s`, `raw_t0_s`, `doppler_raw_hz`, `t0_s`), the FIR taps and
/// the `summary` (as the CLI's summary.json).
#[pyfunction]
#[pyo3(signature = (
    path = None, *, format = "auto", time_col = None, range_col = None, range_rate_col = None,
    units = None, flagged = "use", l1b_quantity = "range", wavelength_nm = 1064.0,
    rate_hz = 10.0, fir_taps = 128, fir_cutoff_hz = 0.3
))]
#[allow(clippy::too_many_arguments)]
pub fn doppler<'py>(
    py: Python<'py>,
    path: Option<PathBuf>,
    format: &str,
    time_col: Option<String>,
    range_col: Option<String>,
    range_rate_col: Option<String>,
    units: Option<String>,
    flagged: &str,
    l1b_quantity: &str,
    wavelength_nm: f64,
    rate_hz: f64,
    fir_taps: usize,
    fir_cutoff_hz: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let format = match format.to_ascii_lowercase().as_str() {
        "auto" => Format::Auto,
        "shipped" => Format::Shipped,
        "csv" => Format::Csv,
        "l1b" => Format::L1b,
        _ => {
            return Err(input(
                "format",
                format!("unknown format `{format}`: expected auto, shipped, csv or l1b"),
            ))
        }
    };
    let flagged = match flagged {
        "use" => FlagPolicy::Use,
        "reject" => FlagPolicy::Reject,
        _ => {
            return Err(input(
                "flagged",
                format!("`{flagged}`: expected use or reject"),
            ))
        }
    };
    let l1b_quantity = match l1b_quantity.replace('_', "-").as_str() {
        "range" => L1bQuantity::Range,
        "range-rate" => L1bQuantity::RangeRate,
        _ => {
            return Err(input(
                "l1b_quantity",
                format!("`{l1b_quantity}`: expected range or range_rate"),
            ))
        }
    };
    let opts = ReadOptions {
        format,
        time_col,
        range_col,
        range_rate_col,
        units,
        flagged,
        l1b_quantity,
        ..ReadOptions::default()
    };
    let cfg = ChainConfig {
        wavelength_m: wavelength_nm * 1e-9,
        rate_hz,
        fir_taps,
        fir_cutoff_hz,
    };
    let (out, summary) = py
        .detach(|| {
            process(path.as_deref(), &opts, &cfg).map(|o| {
                let s = summarize(&o.series, o.data.report.median_step_s);
                (o, s)
            })
        })
        .py_err()?;
    let d = PyDict::new(py);
    let s = &out.series;
    let t: Vec<f64> = (0..s.one_way_hz.len()).map(|i| i as f64 * s.dt).collect();
    d.set_item("t", t.into_pyarray(py))?;
    d.set_item("one_way_hz", s.one_way_hz.clone().into_pyarray(py))?;
    d.set_item("dt", s.dt)?;
    d.set_item("source", s.source.clone())?;
    d.set_item("rate_t_s", out.rate_t_s.into_pyarray(py))?;
    d.set_item("range_rate_m_s", out.range_rate_m_s.into_pyarray(py))?;
    d.set_item("raw_t0_s", out.raw_t0_s)?;
    d.set_item("doppler_raw_hz", out.doppler_raw_hz.into_pyarray(py))?;
    d.set_item("t0_s", out.t0_s)?;
    d.set_item("fir_taps", out.fir.taps.into_pyarray(py))?;
    d.set_item("summary", to_pyobj(py, &summary)?)?;
    Ok(d)
}
