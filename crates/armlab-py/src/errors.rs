//! Core errors and panics as the exceptions of `armlab.errors`: the one mapping from Rust to Python.

use std::panic::{catch_unwind, AssertUnwindSafe};

use armlab_core::Error;
use pyo3::prelude::*;

// The classes of `armlab.errors`, as Rust types: a call site names its class, so a misspelt one
// does not compile. Each is imported from `armlab.errors` on first use and kept.
pyo3::import_exception!(armlab.errors, ArgumentError);
pyo3::import_exception!(armlab.errors, ModelError);
pyo3::import_exception!(armlab.errors, NumericalError);
pyo3::import_exception!(armlab.errors, ShapeError);

/// Maps a core error to the matching `armlab.errors` exception. The `match` has no catch-all arm
/// (and `Error` is not `#[non_exhaustive]`), so a new core variant does not compile until it is
/// given its class here.
pub(crate) fn to_py_err(err: Error) -> PyErr {
    match err {
        Error::DimensionMismatch { .. } | Error::NonFinite { .. } => {
            ShapeError::new_err(err.to_string())
        }
        Error::InvalidModel { reason } => ModelError::new_err(reason),
        Error::InvalidArgument { .. } => ArgumentError::new_err(err.to_string()),
        Error::Numerical { .. } => NumericalError::new_err(err.to_string()),
    }
}

/// Runs `f`, turning a panic into `NumericalError` and a core error into its Python class.
pub(crate) fn guard<T>(f: impl FnOnce() -> armlab_core::Result<T>) -> PyResult<T> {
    caught(f, to_py_err, "armlab core")
}

/// Runs `f`: its error becomes a Python exception by `to_py`, and a panic `NumericalError`
/// ("internal error in <part>: <the panic's message>"), so that no panic reaches Python.
pub(crate) fn caught<T, E>(
    f: impl FnOnce() -> Result<T, E>,
    to_py: impl FnOnce(E) -> PyErr,
    part: &str,
) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r.map_err(to_py),
        Err(p) => {
            let what = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".to_string());
            Err(NumericalError::new_err(format!(
                "internal error in {part}: {what}"
            )))
        }
    }
}

/// `ShapeError` for an argument `what` of shape `got` where `expected` was wanted.
pub(crate) fn shape_err(what: &str, expected: &str, got: &[usize]) -> PyErr {
    ShapeError::new_err(format!("{what}: expected shape {expected}, got {got:?}"))
}
