//! `asd`: amplitude spectral densities (LPSD or Welch) of a numpy series.

use crate::errors::{input, IntoPy};
use armlock::spectral::{lpsd, welch, Detrend, LpsdConfig, Method, Scaling, WelchConfig, Window};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The ASD of `x` sampled at `rate` Hz: `(f, asd)` in units of `x` per sqrt(Hz), or with
/// `full=True` a dict with the estimator's details (`f`, `asd`, `psd`, `averages`,
/// `eff_averages`, `resolution_hz`, `enbw_hz`, `segment_len`). The settings are the
/// CLI's `armlock asd` options.
#[pyfunction]
#[pyo3(signature = (
    x, rate, method = "lpsd", *, window = "hann", detrend = "mean", overlap = None,
    nperseg = None, jdes = 1000, kdes = 100, bmin = 1.0, lmin = 0, full = false
))]
#[allow(clippy::too_many_arguments)]
pub fn asd<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    rate: f64,
    method: &str,
    window: &str,
    detrend: &str,
    overlap: Option<f64>,
    nperseg: Option<usize>,
    jdes: usize,
    kdes: usize,
    bmin: f64,
    lmin: usize,
    full: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let method = Method::parse(method).py_err()?;
    let window = Window::parse(window).py_err()?;
    let detrend = Detrend::parse(detrend).py_err()?;
    if let Some(o) = overlap {
        if !(0.0..1.0).contains(&o) {
            return Err(input(
                "overlap",
                format!("{o}: expected a fraction 0 <= overlap < 1"),
            ));
        }
    }
    // A contiguous view when numpy gives one (no copy), else a copy.
    let owned;
    let xs: &[f64] = match x.as_slice() {
        Ok(s) => s,
        Err(_) => {
            owned = x.as_array().to_vec();
            &owned
        }
    };
    let s = py
        .detach(|| match method {
            Method::Welch => welch(
                xs,
                rate,
                &WelchConfig {
                    nperseg,
                    overlap: overlap.unwrap_or(0.5),
                    window,
                    detrend,
                    scaling: Scaling::Density,
                },
            ),
            Method::Lpsd => lpsd(
                xs,
                rate,
                &LpsdConfig {
                    jdes,
                    kdes,
                    bmin,
                    lmin,
                    overlap,
                    window,
                    detrend,
                    scaling: Scaling::Density,
                },
            ),
        })
        .py_err()?;
    let asd = s.asd();
    if !full {
        let f: Bound<'py, PyArray1<f64>> = s.f.into_pyarray(py);
        return Ok((f, asd.into_pyarray(py)).into_pyobject(py)?.into_any());
    }
    let d = PyDict::new(py);
    d.set_item("enbw_hz", s.enbw_hz().into_pyarray(py))?;
    d.set_item("f", s.f.into_pyarray(py))?;
    d.set_item("asd", asd.into_pyarray(py))?;
    d.set_item("psd", s.psd.into_pyarray(py))?;
    let avg: Vec<u64> = s.averages.iter().map(|&a| a as u64).collect();
    d.set_item("averages", avg.into_pyarray(py))?;
    d.set_item("eff_averages", s.eff_averages.into_pyarray(py))?;
    d.set_item("resolution_hz", s.resolution_hz.into_pyarray(py))?;
    let seg: Vec<u64> = s.segment_len.iter().map(|&a| a as u64).collect();
    d.set_item("segment_len", seg.into_pyarray(py))?;
    d.set_item("method", format!("{method:?}").to_lowercase())?;
    d.set_item("window", s.window.name())?;
    d.set_item("overlap", s.overlap)?;
    Ok(d.into_any())
}
