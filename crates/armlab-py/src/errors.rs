//! Core errors and panics as the exceptions of `armlab.errors`: the one mapping from Rust to Python.

use std::panic::{catch_unwind, AssertUnwindSafe};

use armlab_core::Error;
use pyo3::prelude::*;

/// Maps a core error to the matching `armlab.errors` exception. The `match` has no catch-all arm
/// (and `Error` is not `#[non_exhaustive]`), so a new core variant does not compile until it is
/// given its class here.
pub(crate) fn to_py_err(err: Error) -> PyErr {
    let (class, msg) = match &err {
        Error::DimensionMismatch { .. } | Error::NonFinite { .. } => {
            ("ShapeError", err.to_string())
        }
        Error::InvalidModel { reason } => ("ModelError", reason.clone()),
        Error::InvalidArgument { .. } => ("ArgumentError", err.to_string()),
        Error::Numerical { .. } => ("NumericalError", err.to_string()),
    };
    raise(class, msg)
}

/// An instance of the exception class `class` of `armlab.errors` with message `msg`.
pub(crate) fn raise(class: &str, msg: String) -> PyErr {
    Python::attach(|py| {
        let made = py
            .import("armlab.errors")
            .and_then(|m| m.getattr(class))
            .and_then(|c| c.call1((msg.clone(),)));
        match made {
            Ok(exc) => PyErr::from_value(exc),
            Err(e) => e,
        }
    })
}

/// Runs `f`, turning a panic into `NumericalError` and a core error into its Python class.
pub(crate) fn guard<T>(f: impl FnOnce() -> armlab_core::Result<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(to_py_err(e)),
        Err(p) => {
            let what = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".to_string());
            Err(raise(
                "NumericalError",
                format!("internal error in armlab core: {what}"),
            ))
        }
    }
}

/// `ShapeError` for an argument `what` of shape `got` where `expected` was wanted.
pub(crate) fn shape_err(what: &str, expected: &str, got: &[usize]) -> PyErr {
    raise(
        "ShapeError",
        format!("{what}: expected shape {expected}, got {got:?}"),
    )
}
