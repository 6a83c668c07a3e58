//! Library errors as Python exceptions, with the CLI's messages.
//!
//! [`armlock::Error::Input`] (bad input: a file, key or argument) is [`InputError`], a
//! `ValueError`; a file that cannot be read or written is an `OSError`; a run or computation
//! that started and failed is [`RunError`], a `RuntimeError`.

use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(
    armlock,
    InputError,
    PyValueError,
    "Bad input (a design file, key, argument or data file): the message names where and what was expected."
);
pyo3::create_exception!(
    armlock,
    RunError,
    PyRuntimeError,
    "A run or computation that started and could not finish (e.g. a loop that diverged)."
);

/// The Python exception for a library error.
pub fn to_py(e: armlock::Error) -> PyErr {
    match &e {
        armlock::Error::Input { .. } => InputError::new_err(e.to_string()),
        armlock::Error::Io { err, .. } => {
            // errno first, as OSError(errno, strerror) does, so `FileNotFoundError` etc. apply.
            match err.raw_os_error() {
                Some(code) => PyOSError::new_err((code, e.to_string())),
                None => PyOSError::new_err(e.to_string()),
            }
        }
        armlock::Error::Failed(_) => RunError::new_err(e.to_string()),
    }
}

/// `Result<T, armlock::Error>` to `PyResult<T>`.
pub trait IntoPy<T> {
    /// Maps the error with [`to_py`].
    fn py_err(self) -> PyResult<T>;
}

impl<T> IntoPy<T> for armlock::Result<T> {
    fn py_err(self) -> PyResult<T> {
        self.map_err(to_py)
    }
}

/// A bad argument, in the library's `origin: message` form.
pub fn input(origin: &str, message: impl Into<String>) -> PyErr {
    to_py(armlock::Error::input(origin, message))
}

/// JSON text (a serialised library report) as Python objects, via the `json` module.
pub fn json_to_py<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// A serialisable library value as Python objects (dicts, lists, floats).
pub fn to_pyobj<'py, T: serde::Serialize>(py: Python<'py>, v: &T) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    json_to_py(py, &text)
}
