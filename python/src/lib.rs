//! `armlock._armlock`: the Rust side of the Python package `armlock`.
//!
//! The binding converts types (numpy arrays, dicts, exceptions) and calls the library;
//! the physics and the run set-up live in the `armlock` crate. The Python package
//! (`python/armlock/__init__.py`) wraps these functions in python-style classes.
//!
//! Modules: [`errors`] (exceptions), [`design`] (the `Design` class), [`analysis`]
//! (`analyze`, `judge`), [`run`] (`simulate`, `load_run`), [`spectral`] (`asd`), [`doppler`].

pub mod analysis;
pub mod design;
pub mod doppler;
pub mod errors;
pub mod run;
pub mod spectral;

use pyo3::prelude::*;

/// The extension module.
#[pymodule]
fn _armlock(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", armlock::VERSION)?;
    m.add("InputError", py.get_type::<errors::InputError>())?;
    m.add("RunError", py.get_type::<errors::RunError>())?;
    m.add_class::<design::Design>()?;
    m.add_function(wrap_pyfunction!(design::presets, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::analyze, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::judge, m)?)?;
    m.add_function(wrap_pyfunction!(run::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(run::load_run, m)?)?;
    m.add_function(wrap_pyfunction!(spectral::asd, m)?)?;
    m.add_function(wrap_pyfunction!(doppler::doppler, m)?)?;
    Ok(())
}
