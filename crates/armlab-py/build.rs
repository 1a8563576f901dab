//! Exposes PyO3's interpreter cfgs (`Py_GIL_DISABLED`, `PyPy`, ...) to this crate: the result-array
//! pool (`src/pool.rs`) relies on CPython's GIL and reference counts and is off elsewhere.
fn main() {
    pyo3_build_config::use_pyo3_cfgs();
}
