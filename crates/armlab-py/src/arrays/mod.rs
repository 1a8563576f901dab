//! Arrays between Python and the core, in one place: joint values in (`(n,)` or `(N, n)`, any
//! array-like, used in place when already float64 and C-contiguous), tool wrenches in, results out
//! (the caller's `out=` array, checked, or a new one, small ones from the per-thread [`pool`]), and
//! [`run`], the one helper behind every method of the compiled model that maps joint values to an
//! array (see [`crate::model_method`]).

use armlab_core::{Data, Model};
use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::errors::{guard, ShapeError};
use crate::PyModel;

pub(crate) mod pool;

/// Joint values from Python: a read-only view of a C-contiguous float64 array of shape (n,) or (N, n).
pub(crate) struct JointValues<'py> {
    raw: Bound<'py, numpy::PyArrayDyn<f64>>,
    /// A tracked read-only borrow: taken for every array whose slice may be read with the GIL
    /// released (batches, long solves); single states read while the GIL is held skip it.
    guard: Option<numpy::PyReadonlyArrayDyn<'py, f64>>,
    pub(crate) rows: Option<usize>,
}

impl JointValues<'_> {
    pub(crate) fn slice(&self) -> &[f64] {
        // Checked C-contiguous in `joint_values`.
        match &self.guard {
            Some(g) => g.as_slice().unwrap_or(&[]),
            // SAFETY: only for values read while this thread holds the GIL and runs no Python code,
            // so nothing can write the buffer meanwhile (see `joint_values_held`).
            None => unsafe { self.raw.as_slice().unwrap_or(&[]) },
        }
    }
}

static AS_F64: pyo3::sync::PyOnceLock<Py<PyAny>> = pyo3::sync::PyOnceLock::new();

/// `obj` converted by `armlab._arrays.as_f64` (ints and non-contiguous arrays become float64
/// C-contiguous copies; anything else is refused there, naming `what`).
fn as_f64<'py>(
    py: Python<'py>,
    obj: &Bound<'py, PyAny>,
    what: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let f = AS_F64.get_or_try_init(py, || -> PyResult<Py<PyAny>> {
        Ok(py.import("armlab._arrays")?.getattr("as_f64")?.unbind())
    })?;
    f.bind(py)
        .call1((obj, what))?
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| ShapeError::new_err(format!("{what}: expected a float64 array")))
}

/// Joint values for callers that read a single state (n,) only while holding the GIL and release it
/// only for batches (N, n): single states then skip numpy's borrow tracking (~100 ns); batches get
/// a tracked read-only borrow. Accepts any array-like: float64 C-contiguous arrays are used in
/// place; anything else goes through `armlab._arrays.as_f64` (which converts ints and non-contiguous
/// arrays and rejects the rest).
pub(crate) fn joint_values_held<'py>(
    py: Python<'py>,
    obj: &Bound<'py, PyAny>,
    n: usize,
    what: &str,
) -> PyResult<JointValues<'py>> {
    joint_values_impl(py, obj, n, what, false)
}

/// `obj` as a float64 array when it is a numpy array of native-order float64, C-contiguous and
/// aligned (the common case, checked on the object's fields without numpy's general dtype
/// comparison); `None` otherwise (the caller then takes the general route).
#[inline]
pub(crate) fn fast_f64_array<'py>(
    py: Python<'py>,
    obj: &Bound<'py, PyAny>,
) -> Option<Bound<'py, numpy::PyArrayDyn<f64>>> {
    use numpy::npyffi::{self, flags};
    let ptr = obj.as_ptr();
    // SAFETY: `PyArray_Check` accepts any object; the fields are read only for numpy arrays,
    // whose layout `npyffi::PyArrayObject` and `PyArray_Descr` describe (numpy 1.x and 2.x alike for
    // these fields).
    unsafe {
        if npyffi::PyArray_Check(py, ptr) == 0 {
            return None;
        }
        let arr = ptr as *mut npyffi::PyArrayObject;
        let want = flags::NPY_ARRAY_C_CONTIGUOUS | flags::NPY_ARRAY_ALIGNED;
        let descr = (*arr).descr;
        let native = matches!((*descr).byteorder as u8, b'=' | b'|')
            || ((*descr).byteorder as u8 == b'<') == cfg!(target_endian = "little");
        if (*arr).flags & want != want
            || (*descr).type_num != npyffi::NPY_TYPES::NPY_DOUBLE as std::os::raw::c_int
            || !native
        {
            return None;
        }
        Some(obj.cast_unchecked::<numpy::PyArrayDyn<f64>>().clone())
    }
}

fn joint_values_impl<'py>(
    py: Python<'py>,
    obj: &Bound<'py, PyAny>,
    n: usize,
    what: &str,
    always_track: bool,
) -> PyResult<JointValues<'py>> {
    let arr = match fast_f64_array(py, obj) {
        Some(a) => a,
        None => match obj.cast::<numpy::PyArrayDyn<f64>>() {
            Ok(a) if a.is_c_contiguous() => a.clone(),
            _ => as_f64(py, obj, what)?,
        },
    };
    let shape = arr.shape();
    let rows = match shape {
        [k] if *k == n => None,
        [k] => {
            return Err(ShapeError::new_err(format!(
                "{what}: expected {n} joint values, got {k}"
            )));
        }
        [r, k] if *k == n => Some(*r),
        [_, _] => {
            return Err(ShapeError::new_err(format!(
                "{what}: expected shape (N, {n}), got {}",
                fmt_shape(shape)
            )));
        }
        _ => {
            return Err(ShapeError::new_err(format!(
                "{what}: expected shape ({n},) or (N, {n}), got {}",
                fmt_shape(shape)
            )));
        }
    };
    let guard = if always_track || rows.is_some() {
        Some(arr.try_readonly().map_err(|_| {
            ShapeError::new_err(format!("{what}: the array is being written elsewhere"))
        })?)
    } else {
        None
    };
    Ok(JointValues {
        raw: arr,
        guard,
        rows,
    })
}

/// Runs `f` on the result's buffer: the caller's `out` array (checked by [`out_array`]) or an
/// uninitialised C-contiguous float64 array of `shape` (new, or for small results one from the
/// per-thread [`pool`] that nothing else refers to), which `f` must fill completely on success (on an
/// error the array is dropped unseen). Returns the array.
pub(crate) fn fill<'py>(
    py: Python<'py>,
    shape: &[usize],
    out: Option<&Bound<'py, PyAny>>,
    inputs: &[&[f64]],
    f: impl FnOnce(&mut [f64]) -> PyResult<()>,
) -> PyResult<Bound<'py, PyAny>> {
    if let Some(obj) = out.filter(|o| !o.is_none()) {
        let mut rw = out_array(obj, shape, inputs)?;
        let o = rw
            .as_slice_mut()
            .map_err(|_| ShapeError::new_err("out: expected a C-contiguous array".to_string()))?;
        f(o)?;
        drop(rw);
        return Ok(obj.clone());
    }
    // SAFETY: uninitialised (or a pooled array no one else refers to); `f` writes every element
    // before Python can see it.
    let arr = unsafe { pool::result_array(py, shape) }?;
    // SAFETY: a C-contiguous float64 array from `result_array`, referenced by no one else.
    let view = unsafe { arr.cast_unchecked::<numpy::PyArrayDyn<f64>>() };
    f(unsafe { view.as_slice_mut()? })?;
    Ok(arr)
}

/// A caller's `out=` array, checked: float64, C-contiguous, writeable, of shape `shape`, and sharing
/// no memory with the `inputs` (read while it is written). Returns a tracked writeable borrow.
pub(crate) fn out_array<'py>(
    obj: &Bound<'py, PyAny>,
    shape: &[usize],
    inputs: &[&[f64]],
) -> PyResult<numpy::PyReadwriteArrayDyn<'py, f64>> {
    let arr = obj.cast::<numpy::PyArrayDyn<f64>>().map_err(|_| {
        ShapeError::new_err(format!(
            "out: expected a float64 numpy array of shape {}",
            fmt_shape(shape)
        ))
    })?;
    if arr.shape() != shape || !arr.is_c_contiguous() {
        return Err(ShapeError::new_err(format!(
            "out: expected a C-contiguous float64 array of shape {}, got shape {}{}",
            fmt_shape(shape),
            fmt_shape(arr.shape()),
            if arr.is_c_contiguous() {
                ""
            } else {
                " (not C-contiguous)"
            }
        )));
    }
    let rw = arr.try_readwrite().map_err(|_| {
        ShapeError::new_err(
            "out: the array is not writeable, or is also being read (is it one of the inputs?)"
                .to_string(),
        )
    })?;
    let o = rw
        .as_slice()
        .map_err(|_| ShapeError::new_err("out: expected a C-contiguous array".to_string()))?;
    let (lo, hi) = (
        o.as_ptr() as usize,
        o.as_ptr() as usize + std::mem::size_of_val(o),
    );
    for x in inputs {
        let (a, b) = (
            x.as_ptr() as usize,
            x.as_ptr() as usize + std::mem::size_of_val(*x),
        );
        if a < hi && lo < b {
            return Err(ShapeError::new_err(
                "out: the array shares memory with an input; pass a separate array".to_string(),
            ));
        }
    }
    Ok(rw)
}

pub(crate) fn fmt_shape(shape: &[usize]) -> String {
    match shape {
        [a] => format!("({a},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// The common number of rows of joint-value inputs (`None` for single states).
pub(crate) fn rows_of(inputs: &[(&str, &JointValues<'_>)]) -> PyResult<Option<usize>> {
    let first = inputs[0].1.rows;
    for (what, x) in &inputs[1..] {
        if x.rows != first {
            let show = |r: Option<usize>| match r {
                None => "a single state".to_string(),
                Some(r) => format!("{r} rows"),
            };
            return Err(ShapeError::new_err(format!(
                "{} and {what}: expected the same number of rows, got {} and {}",
                inputs[0].0,
                show(first),
                show(x.rows)
            )));
        }
    }
    Ok(first)
}

/// An optional tool wrench `[f; n]`: shape (6,), or (N, 6) for a batch of N states.
pub(crate) fn wrench<'py>(
    py: Python<'py>,
    obj: Option<&Bound<'py, PyAny>>,
    rows: Option<usize>,
) -> PyResult<Option<numpy::PyReadonlyArrayDyn<'py, f64>>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let arr = as_f64(py, obj, "f_tool")?;
    let shape = arr.shape().to_vec();
    let ok = match (shape.as_slice(), rows) {
        ([6], _) => true,
        ([r, 6], Some(rows)) => *r == rows,
        _ => false,
    };
    if !ok {
        let want = match rows {
            None => "(6,)".to_string(),
            Some(r) => format!("(6,) or ({r}, 6)"),
        };
        return Err(ShapeError::new_err(format!(
            "f_tool: expected shape {want} ([f; n] in N and N m), got {shape:?}"
        )));
    }
    let ro = arr
        .try_readonly()
        .map_err(|_| ShapeError::new_err("f_tool: the array is being written elsewhere"))?;
    Ok(Some(ro))
}

/// What one state's result is: a float (no dimensions) or an array of up to three dimensions,
/// `(n,)`, `(n, n)`, `(6, n)`, `(k, 4, 4)`, ...; a batch of N states prepends N.
#[derive(Clone, Copy)]
pub(crate) struct Per {
    dims: [usize; 3],
    nd: usize,
}

impl Per {
    /// A float a state.
    pub(crate) fn scalar() -> Per {
        Per {
            dims: [0; 3],
            nd: 0,
        }
    }
    /// `(a,)` a state.
    pub(crate) fn vector(a: usize) -> Per {
        Per {
            dims: [a, 0, 0],
            nd: 1,
        }
    }
    /// `(a, b)` a state.
    pub(crate) fn matrix(a: usize, b: usize) -> Per {
        Per {
            dims: [a, b, 0],
            nd: 2,
        }
    }
    /// `(k, 4, 4)` a state: `k` homogeneous transforms.
    pub(crate) fn frames(k: usize) -> Per {
        Per {
            dims: [k, 4, 4],
            nd: 3,
        }
    }
}

/// Allocates the result (or takes the caller's `out` array, checked against the expected shape and
/// the `inputs`; see [`fill`]), then runs `single` with this thread's workspace for one state
/// (`rows` None) or `batch` without the GIL. The core's algorithms fill their whole output on
/// success. A single state's scalar result is returned as a float (`out` is then refused).
#[allow(clippy::too_many_arguments)]
pub(crate) fn run<'py>(
    py: Python<'py>,
    model: &PyModel,
    rows: Option<usize>,
    per: Per,
    out: Option<&Bound<'py, PyAny>>,
    inputs: &[&[f64]],
    single: impl FnOnce(&Model, &mut Data, &mut [f64]) -> armlab_core::Result<()>,
    batch: impl FnOnce(&Model, &mut [f64]) -> armlab_core::Result<()> + Send,
) -> PyResult<Bound<'py, PyAny>> {
    let mut shape = [0usize; 4];
    let nd = match rows {
        None if per.nd == 0 => {
            if out.is_some_and(|o| !o.is_none()) {
                return Err(ShapeError::new_err(
                    "out: not supported for a single state's scalar result".to_string(),
                ));
            }
            let mut o = [0.0];
            model.with_data(|m, d| single(m, d, &mut o))?;
            return Ok(o[0].into_pyobject(py)?.into_any());
        }
        None => {
            shape[..per.nd].copy_from_slice(&per.dims[..per.nd]);
            per.nd
        }
        Some(r) => {
            shape[0] = r;
            shape[1..=per.nd].copy_from_slice(&per.dims[..per.nd]);
            per.nd + 1
        }
    };
    fill(py, &shape[..nd], out, inputs, |o| match rows {
        None => model.with_data(|m, d| single(m, d, o)),
        Some(_) => {
            let m = &model.model;
            py.detach(|| guard(|| batch(m, o)))
        }
    })
}
