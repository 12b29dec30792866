//! The one place where core errors become Python exceptions.
//!
//! The exception classes live in Python (`multiskill.errors`), because two of them need two
//! bases (`FileError` is also an `OSError`, `ParseError` also a `ValueError`), which
//! `create_exception!` cannot express. They are imported once and cached.
//!
//! | core                          | Python                                           |
//! |-------------------------------|--------------------------------------------------|
//! | `Error::Io`                   | `FileError(MultiskillError, OSError)`, `.path`   |
//! | `Error::Parse`                | `ParseError(MultiskillError, ValueError)`, `.path`, `.field` |
//! | `Error::Model`                | `ModelError(MultiskillError, ValueError)`, `.model` |
//! | `Error::InvalidArgument`      | `InvalidArgumentError(MultiskillError, ValueError)` |
//! | a Rust panic (a bug)          | `InternalError(MultiskillError, RuntimeError)`   |

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyType;

const ERRORS_MODULE: &str = "multiskill.errors";

static FILE_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static PARSE_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static MODEL_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static INVALID_ARGUMENT_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static INTERNAL_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// Builds an instance of `multiskill.errors.<name>` with `message` and the given attributes.
/// If the errors module cannot be imported (a broken install), falls back to RuntimeError so
/// that the original message is never lost.
fn make(py: Python<'_>, cell: &PyOnceLock<Py<PyType>>, name: &str, message: String, attrs: &[(&str, Option<String>)]) -> PyErr {
    let build = || -> PyResult<PyErr> {
        let cls = cell.import(py, ERRORS_MODULE, name)?;
        let exc = cls.call1((message.clone(),))?;
        for (k, v) in attrs {
            exc.setattr(*k, v.clone())?;
        }
        Ok(PyErr::from_value(exc))
    };
    match build() {
        Ok(e) => e,
        Err(import_err) => PyRuntimeError::new_err(format!("{message} (and multiskill.errors.{name} is unavailable: {import_err})")),
    }
}

/// `InvalidArgumentError(message)`: a Python-side argument of the wrong shape, type or value.
pub fn invalid_argument(py: Python<'_>, message: impl Into<String>) -> PyErr {
    make(py, &INVALID_ARGUMENT_ERROR, "InvalidArgumentError", message.into(), &[])
}

/// The exception for a core error.
pub fn to_py(py: Python<'_>, err: multiskill::Error) -> PyErr {
    use multiskill::Error as E;
    let message = err.to_string();
    match err {
        E::Io { path, .. } => {
            let p = Some(path.display().to_string());
            make(py, &FILE_ERROR, "FileError", message, &[("path", p.clone()), ("filename", p)])
        }
        E::Parse { path, field, .. } => make(
            py,
            &PARSE_ERROR,
            "ParseError",
            message,
            &[("path", Some(path.display().to_string())), ("field", Some(field))],
        ),
        E::Model { model, .. } => make(py, &MODEL_ERROR, "ModelError", message, &[("model", Some(model))]),
        E::InvalidArgument(_) => make(py, &INVALID_ARGUMENT_ERROR, "InvalidArgumentError", message, &[]),
    }
}

/// `Result<T, multiskill::Error>` → `PyResult<T>`.
pub trait IntoPyResult<T> {
    fn py_err(self, py: Python<'_>) -> PyResult<T>;
}

impl<T> IntoPyResult<T> for multiskill::Result<T> {
    fn py_err(self, py: Python<'_>) -> PyResult<T> {
        self.map_err(|e| to_py(py, e))
    }
}

/// Runs a binding's body so that a Rust panic surfaces as `multiskill.errors.InternalError`
/// instead of pyo3's `PanicException` (a `BaseException` that `except Exception` misses).
/// Every `#[pymethods]` entry point that calls into the core goes through this.
pub fn guard<T>(py: Python<'_>, f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let what = if let Some(s) = payload.downcast_ref::<&str>() {
                (*s).to_string()
            } else if let Some(s) = payload.downcast_ref::<String>() {
                s.clone()
            } else {
                "unknown panic".to_string()
            };
            Err(make(
                py,
                &INTERNAL_ERROR,
                "InternalError",
                format!("internal error in the multiskill core (a bug; please report it): {what}"),
                &[],
            ))
        }
    }
}

/// Test hook: panics inside [`guard`], to check that a Rust panic reaches Python as
/// `multiskill.errors.InternalError` (and never as pyo3's `PanicException`).
#[pyfunction]
pub fn _panic_for_tests(py: Python<'_>, message: &str) -> PyResult<()> {
    guard(py, || -> PyResult<()> { panic!("{message}") })
}
