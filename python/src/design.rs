//! The `Design` class: a parsed, validated design file.

use crate::errors::{input, IntoPy};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::PathBuf;

/// A design: controller stages and expressions, link, repeater, actuator, noise sources and
/// simulation settings, parsed and validated by the library (the same code as the CLI's
/// `--design`). Immutable: `set` returns a new design.
#[pyclass(module = "armlock", frozen, name = "Design")]
#[derive(Clone)]
pub struct Design {
    pub(crate) inner: armlock::design::Design,
}

#[pymethods]
impl Design {
    /// A built-in design by name (`armlock.presets()` lists them).
    #[staticmethod]
    fn preset(name: &str) -> PyResult<Design> {
        match armlock::design::Design::preset(name) {
            Some(d) => Ok(Design { inner: d }),
            None => Err(input(
                name,
                format!(
                    "not a preset name (presets: {})",
                    armlock::design::preset_names().join(", ")
                ),
            )),
        }
    }

    /// A design read from a TOML file.
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Design> {
        let text = std::fs::read_to_string(&path)
            .map_err(|e| crate::errors::to_py(armlock::Error::io(&path, e)))?;
        let origin = path.display().to_string();
        armlock::design::Design::from_toml_str(&text, &origin)
            .py_err()
            .map(|d| Design { inner: d })
    }

    /// A design from TOML text; `origin` names it in error messages.
    #[staticmethod]
    #[pyo3(signature = (text, origin = "<string>"))]
    fn from_toml(text: &str, origin: &str) -> PyResult<Design> {
        armlock::design::Design::from_toml_str(text, origin)
            .py_err()
            .map(|d| Design { inner: d })
    }

    /// A preset name or a design file path (as the CLI's `--design`).
    #[staticmethod]
    fn load(spec: &str) -> PyResult<Design> {
        armlock::design::Design::load(spec)
            .py_err()
            .map(|d| Design { inner: d })
    }

    /// A new design with one design-file key set, e.g. `set("link.tau_s", 0.05)` or
    /// `set("stages.G0.k", 2.5)`; the result is parsed and validated again, so an unknown
    /// key or a bad value raises `InputError` naming it.
    fn set(&self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<Design> {
        let v = to_toml(value, key)?;
        let text = with_key(&self.inner.source_text, key, v)?;
        let origin = format!("{} (with {key} set)", self.inner.origin);
        armlock::design::Design::from_toml_str(&text, &origin)
            .py_err()
            .map(|d| Design { inner: d })
    }

    /// The design as TOML text (a file `Design.from_toml` reads back).
    fn to_toml(&self) -> String {
        self.inner.source_text.clone()
    }

    /// A readable account of the parsed design (as `armlock design show FILE`).
    fn summary(&self) -> String {
        self.inner.summary()
    }

    /// The design's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// Its one-line description.
    #[getter]
    fn description(&self) -> String {
        self.inner.description.clone()
    }

    /// Where it came from (a preset's path or a file name).
    #[getter]
    fn origin(&self) -> String {
        self.inner.origin.clone()
    }

    /// The round-trip light-travel time of the arm, s.
    #[getter]
    fn tau_s(&self) -> f64 {
        self.inner.link.tau_s
    }

    /// The master controller's expression over the stages.
    #[getter]
    fn controller(&self) -> String {
        self.inner.controller.to_string()
    }

    /// The stage names.
    #[getter]
    fn stages(&self) -> Vec<String> {
        self.inner.stages.keys().cloned().collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "Design(name={:?}, origin={:?})",
            self.inner.name, self.inner.origin
        )
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        match other.cast::<Design>() {
            Ok(o) => o.get().inner.source_text == self.inner.source_text,
            Err(_) => false,
        }
    }

    /// Pickling: rebuilt from its TOML text.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let ctor = py.get_type::<Design>().getattr("from_toml")?;
        let me = slf.get();
        let args = (me.inner.source_text.clone(), me.inner.origin.clone());
        PyTuple::new(py, [ctor.into_any(), args.into_pyobject(py)?.into_any()])
    }
}

/// The names of the built-in designs, default first.
#[pyfunction]
pub fn presets() -> Vec<&'static str> {
    armlock::design::preset_names()
}

/// A design argument: a `Design`, or a preset name / file path.
pub fn design_arg(d: &Bound<'_, PyAny>) -> PyResult<armlock::design::Design> {
    if let Ok(x) = d.cast::<Design>() {
        return Ok(x.get().inner.clone());
    }
    if let Ok(s) = d.extract::<PathBuf>() {
        return armlock::design::Design::load(&s.to_string_lossy()).py_err();
    }
    Err(PyTypeError::new_err(format!(
        "design: expected an armlock.Design, a preset name or a file path, got {}",
        d.get_type().name()?
    )))
}

/// A Python value as a TOML value (bool, int, float, str, lists and dicts of them).
fn to_toml(v: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            let k: String = k.extract()?;
            t.insert(k, to_toml(&x, key)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() || v.hasattr("tolist")? {
        // numpy arrays and scalars come through `tolist()`.
        let v = if v.hasattr("tolist")? {
            v.call_method0("tolist")?
        } else {
            v.clone()
        };
        if !(v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>()) {
            return to_toml(&v, key);
        }
        let items = v
            .try_iter()?
            .map(|x| to_toml(&x?, key))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(toml::Value::Array(items));
    }
    Err(input(
        key,
        format!(
            "cannot set a design key to a {}: expected a number, string, bool, list or dict",
            v.get_type().name()?
        ),
    ))
}

/// `text` (a design file) with the dotted `key` set to `value`; the tables on the way are
/// created if missing (the design's parser then says whether the key exists).
fn with_key(text: &str, key: &str, value: toml::Value) -> PyResult<String> {
    let mut root: toml::Table =
        toml::from_str(text).map_err(|e| input(key, format!("the design's text: {e}")))?;
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(input(
            key,
            "expected a dotted design-file key such as `link.tau_s` or `stages.G0.k`",
        ));
    }
    let (last, path) = parts.split_last().expect("split gives one part at least");
    let mut table = &mut root;
    for (i, p) in path.iter().enumerate() {
        let entry = table
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        table = match entry {
            toml::Value::Table(t) => t,
            _ => {
                return Err(input(
                    key,
                    format!("`{}` is not a table", parts[..=i].join(".")),
                ))
            }
        };
    }
    table.insert(last.to_string(), value);
    toml::to_string(&root).map_err(|e| input(key, e.to_string()))
}
