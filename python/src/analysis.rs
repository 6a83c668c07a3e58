//! `analyze`: the exact-delay frequency-domain analysis of a design, as `armlock analyze`.

use crate::design::design_arg;
use crate::errors::{input, json_to_py, IntoPy};
use armlock::requirements::Requirements;
use armlock::response::{frequency_grid, Loop, MarginSettings, NoiseBudget};
use armlock::run::{AnalyzeRequest, AnalyzeResult, DesignSource, DopplerSource};
use num_complex::Complex64;
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// The analysis settings, validated with the CLI's rules (cli/analyze.rs `settings`).
fn settings(f_min: f64, f_max: f64, per_decade: usize) -> PyResult<MarginSettings> {
    let ok = |x: f64| x.is_finite() && x > 0.0;
    if !ok(f_min) || !ok(f_max) || f_min >= f_max {
        return Err(input(
            "f_min/f_max",
            format!("need finite 0 < f_min < f_max, got f_min = {f_min}, f_max = {f_max}"),
        ));
    }
    if !(1..=10_000).contains(&per_decade) {
        return Err(input(
            "per_decade",
            format!("need 1..=10000 points per decade, got {per_decade}"),
        ));
    }
    let mut s = MarginSettings::default();
    s.grid.f_min = f_min;
    s.grid.f_max = f_max;
    s.grid.points_per_decade = per_decade;
    Ok(s)
}

/// The loop's responses on `f`: controller `G`, arm `T`, open loop `L = G T`,
/// `sensitivity = 1/(1+L)` and `G/(1+L)`.
struct Responses {
    g: Vec<Complex64>,
    t: Vec<Complex64>,
    l: Vec<Complex64>,
    s: Vec<Complex64>,
    gs: Vec<Complex64>,
}

fn responses(lp: &Loop, f: &[f64]) -> Responses {
    let pts = lp.bode(f);
    Responses {
        g: pts.iter().map(|p| p.g).collect(),
        t: pts.iter().map(|p| p.t).collect(),
        l: pts.iter().map(|p| p.l).collect(),
        s: pts.iter().map(|p| p.closed).collect(),
        gs: pts.iter().map(|p| p.controller_closed).collect(),
    }
}

fn responses_dict<'py>(py: Python<'py>, f: Vec<f64>, r: Responses) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("f", f.into_pyarray(py))?;
    d.set_item("G", r.g.into_pyarray(py))?;
    d.set_item("T", r.t.into_pyarray(py))?;
    d.set_item("L", r.l.into_pyarray(py))?;
    d.set_item("sensitivity", r.s.into_pyarray(py))?;
    d.set_item("G_closed", r.gs.into_pyarray(py))?;
    Ok(d)
}

fn budget_dict<'py>(py: Python<'py>, b: &NoiseBudget) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("f", b.f.clone().into_pyarray(py))?;
    for (name, col) in b.columns() {
        if !col.is_empty() {
            d.set_item(name, col.to_vec().into_pyarray(py))?;
        }
    }
    Ok(d)
}

/// Analyses `design` as `armlock analyze` does and returns its parts as a dict (the Python
/// `Analysis` class wraps it): `summary` (the content of the CLI's summary.json), the
/// responses of the delayed loop on `f` (default: the analysis grid, dense around the
/// arm's nulls), those of the economized loop (if any) and the noise budget.
#[pyfunction]
#[pyo3(signature = (design, f = None, *, doppler = true, f_min = 1e-5, f_max = 1e5, per_decade = 200, requirements = None))]
#[allow(clippy::too_many_arguments)]
pub fn analyze<'py>(
    py: Python<'py>,
    design: &Bound<'py, PyAny>,
    f: Option<PyReadonlyArray1<'py, f64>>,
    doppler: bool,
    f_min: f64,
    f_max: f64,
    per_decade: usize,
    requirements: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let design = design_arg(design)?;
    let requirements = requirements
        .map(|p| Requirements::load(&p))
        .transpose()
        .py_err()?;
    let settings = settings(f_min, f_max, per_decade)?;
    let f_user: Option<Vec<f64>> = match &f {
        Some(a) => {
            let v = a.as_array().to_vec();
            if let Some(i) = v.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
                return Err(input(
                    &format!("f[{i}]"),
                    format!("{}: expected positive finite frequencies (Hz)", v[i]),
                ));
            }
            Some(v)
        }
        None => None,
    };
    let req = AnalyzeRequest {
        design: DesignSource::Given(Box::new(design)),
        overrides: Vec::new(),
        doppler: if doppler {
            DopplerSource::Shipped
        } else {
            DopplerSource::None
        },
        settings,
        requirements,
        out: None,
        figures: false,
        ..AnalyzeRequest::default()
    };
    type Out = (
        AnalyzeResult,
        Vec<f64>,
        Responses,
        Option<(Vec<f64>, Responses)>,
    );
    let (r, f, delayed, econ) = py
        .detach(|| -> armlock::Result<Out> {
            let r = armlock::run::analyze(&req)?;
            let g = &req.settings.grid;
            // The CLI's response.csv grids: dense around the nulls for the delayed loop.
            let lp = r.system.delayed_loop();
            let f = f_user
                .clone()
                .unwrap_or_else(|| frequency_grid(g, &lp.nulls(g.f_max)));
            let resp = responses(&lp, &f);
            let econ = r.system.econ_loop().map(|le| {
                let fe = f_user.clone().unwrap_or_else(|| frequency_grid(g, &[]));
                let re = responses(&le, &fe);
                (fe, re)
            });
            Ok((r, f, resp, econ))
        })
        .py_err()?;
    let out = PyDict::new(py);
    // summary.json's own text, so `to_dict()` is what the CLI writes.
    out.set_item("summary", json_to_py(py, &r.json)?)?;
    out.set_item("delayed", responses_dict(py, f, delayed)?)?;
    match econ {
        Some((fe, re)) => out.set_item("econ", responses_dict(py, fe, re)?)?,
        None => out.set_item("econ", py.None())?,
    }
    out.set_item("budget", budget_dict(py, &r.analysis.budget)?)?;
    Ok(out)
}

/// The verdicts of `design`'s requirements (those of the file `requirements`, else the
/// design's own `[requirements]`), judged by the library's one judge on the analysis
/// `armlock analyze` makes (the grid for one arm, the null-aware scan for two arms, default
/// settings): the list `analyze --json` writes as its `requirements` member.
#[pyfunction]
#[pyo3(signature = (design, requirements = None, *, doppler = true))]
pub fn judge<'py>(
    py: Python<'py>,
    design: &Bound<'py, PyAny>,
    requirements: Option<PathBuf>,
    doppler: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let design = design_arg(design)?;
    let requirements = requirements
        .map(|p| Requirements::load(&p))
        .transpose()
        .py_err()?;
    let req = AnalyzeRequest {
        design: DesignSource::Given(Box::new(design)),
        doppler: if doppler {
            DopplerSource::Shipped
        } else {
            DopplerSource::None
        },
        requirements,
        out: None,
        figures: false,
        ..AnalyzeRequest::default()
    };
    let json = py
        .detach(|| -> armlock::Result<String> {
            let v = match armlock::run::analyze::analyze_two_arm(&req, &|_, _| {})? {
                Some(t) => t.analysis.requirements,
                None => armlock::run::analyze(&req)?.verdicts,
            };
            serde_json::to_string(&v)
                .map_err(|e| armlock::Error::failed(format!("serialising the verdicts: {e}")))
        })
        .py_err()?;
    json_to_py(py, &json)
}
