//! A per-thread pool of small result arrays, so that a loop of single-state calls from Python does
//! not allocate and free a numpy array every call (about 900 of the ~4000 machine instructions of
//! one PUMA `mass_matrix` call went to numpy's array creation and deallocation).
//!
//! An array is handed out again only when nothing but the pool refers to it: its reference count is
//! 1 and it has no weak references, so no Python code can observe the reuse (it is then as
//! unreachable as a freed object, whose `id` Python may also reuse). It must also be exactly as it
//! was made: same data pointer, flags (a caller may have set `writeable = False`), dtype object,
//! shape and strides (`a.shape = ...` and `a.resize` change them in place), no base. Anything else
//! and the slot gets a new array. Each shape has four slots, so `x = f(x)` style loops (the previous
//! result still alive while the next is made) and the four arrays a Python controller gets each
//! simulation step reuse too. Only arrays of at most
//! [`MAX_ELEMENTS`] values are pooled (single-state results); batches allocate as before.

use std::cell::RefCell;
use std::os::raw::{c_char, c_int};

use numpy::npyffi::{self, npy_intp};
use numpy::{PyArray1, PyArray2, PyArray3, PyArray4, PyArrayDyn, PyArrayMethods};
use pyo3::ffi;
use pyo3::prelude::*;

/// The largest array (in values) the pool keeps: a (16, 16) matrix, a (6, 16) Jacobian,
/// (n + 2, 4, 4) frames for n <= 14.
pub(crate) const MAX_ELEMENTS: usize = 256;
/// Distinct shapes kept per thread (a program uses a handful; more are allocated as usual).
const MAX_SHAPES: usize = 24;
const MAX_DIMS: usize = 4;
/// Arrays kept per shape: enough for a result and the previous one still alive, or the four state
/// arrays a Python controller is passed each step.
const SLOTS: usize = 4;

/// One pooled array and the fields it had when made.
struct Slot {
    obj: Py<PyAny>,
    data: *mut c_char,
    flags: c_int,
    descr: *mut npyffi::PyArray_Descr,
    ty: *mut ffi::PyTypeObject,
}

struct Entry {
    nd: usize,
    shape: [usize; MAX_DIMS],
    slots: [Option<Slot>; SLOTS],
}

thread_local! {
    static POOL: RefCell<Vec<Entry>> = const { RefCell::new(Vec::new()) };
}

impl Slot {
    /// Whether the array is referenced by the pool alone and unchanged since it was made.
    fn reusable(&self, shape: &[usize]) -> bool {
        let p = self.obj.as_ptr();
        // SAFETY: `obj` is a live numpy array (made by `new_array`, kept alive by the pool); the
        // caller holds the GIL, so no other thread touches its fields while they are read.
        unsafe {
            if ffi::Py_REFCNT(p) != 1 || ffi::Py_TYPE(p) != self.ty {
                return false;
            }
            let a = p as *mut npyffi::PyArrayObject;
            if !(*a).weakreflist.is_null()
                || !(*a).base.is_null()
                || (*a).data != self.data
                || (*a).flags != self.flags
                || (*a).descr != self.descr
                || (*a).nd as usize != shape.len()
            {
                return false;
            }
            let mut stride = std::mem::size_of::<f64>() as npy_intp;
            for k in (0..shape.len()).rev() {
                if *(*a).dimensions.add(k) != shape[k] as npy_intp
                    || (shape[k] > 1 && *(*a).strides.add(k) != stride)
                {
                    return false;
                }
                stride *= shape[k] as npy_intp;
            }
            true
        }
    }
}

/// Results of more values than this (8 MB) are allocated through `numpy.empty`, whose failure is a
/// `MemoryError` that can be reported, where numpy's C constructor would fail into a panic.
const FALLIBLE_ABOVE: usize = 1 << 20;

/// A new C-contiguous float64 array of `shape` from `numpy.empty`: a `MemoryError` saying how much
/// was asked for when it cannot be had.
pub(crate) fn large_array<'py>(py: Python<'py>, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    let dims = pyo3::types::PyTuple::new(py, shape)?;
    let np = py.import("numpy")?;
    np.getattr("empty")?.call1((dims,)).map_err(|e| {
        if !e.is_instance_of::<pyo3::exceptions::PyMemoryError>(py) {
            return e;
        }
        let values = shape.iter().fold(1.0f64, |a, &b| a * b as f64);
        pyo3::exceptions::PyMemoryError::new_err(format!(
            "could not allocate {:.2} GB for a result of shape {shape:?}: pass a smaller batch \
             (or out= an array you have)",
            values * 8.0 / 1e9
        ))
    })
}

/// A new uninitialised C-contiguous float64 array of `shape`.
///
/// # Safety
/// The caller must write every element before Python code can read the array.
unsafe fn new_array<'py>(py: Python<'py>, shape: &[usize]) -> Bound<'py, PyAny> {
    // SAFETY (each `new`): passed on to the caller.
    match *shape {
        [a] => unsafe { PyArray1::<f64>::new(py, [a], false) }.into_any(),
        [a, b] => unsafe { PyArray2::<f64>::new(py, [a, b], false) }.into_any(),
        [a, b, c] => unsafe { PyArray3::<f64>::new(py, [a, b, c], false) }.into_any(),
        [a, b, c, d] => unsafe { PyArray4::<f64>::new(py, [a, b, c, d], false) }.into_any(),
        _ => unsafe { PyArrayDyn::<f64>::new(py, shape, false) }.into_any(),
    }
}

fn slot_of(arr: &Bound<'_, PyAny>) -> Slot {
    let p = arr.as_ptr();
    let a = p as *mut npyffi::PyArrayObject;
    // SAFETY: `arr` was just made by `new_array` (a numpy array); the GIL is held.
    unsafe {
        Slot {
            obj: arr.clone().unbind(),
            data: (*a).data,
            flags: (*a).flags,
            descr: (*a).descr,
            ty: ffi::Py_TYPE(p),
        }
    }
}

/// An uninitialised C-contiguous float64 array of `shape`: a pooled one nothing else refers to, or a
/// new one (then pooled when small enough).
///
/// # Safety
/// The caller must write every element before Python code can read the array (on an error the
/// array may be dropped unwritten: it returns to the pool, unseen).
pub(crate) unsafe fn result_array<'py>(
    py: Python<'py>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    let size = shape.iter().try_fold(1usize, |a, &b| a.checked_mul(b));
    let Some(size) = size.filter(|&s| s <= FALLIBLE_ABOVE) else {
        return large_array(py, shape);
    };
    if cfg!(any(Py_GIL_DISABLED, PyPy, GraalPy))
        || shape.len() > MAX_DIMS
        || size > MAX_ELEMENTS
        || size == 0
    {
        return Ok(unsafe { new_array(py, shape) });
    }
    let (arr, evicted) = POOL.with(|cell| {
        // Nothing in here runs Python code (only numpy's allocator; an evicted array is dropped
        // after the borrow ends, as its weak-reference callbacks could run anything), so the borrow
        // is never contended; `try_borrow_mut` keeps that from ever panicking all the same.
        let Ok(mut pool) = cell.try_borrow_mut() else {
            return (unsafe { new_array(py, shape) }, None);
        };
        let mut key = [0; MAX_DIMS];
        key[..shape.len()].copy_from_slice(shape);
        let found = pool
            .iter_mut()
            .position(|e| e.shape == key && e.nd == shape.len());
        let entry = match found {
            Some(i) => &mut pool[i],
            None if pool.len() < MAX_SHAPES => {
                let i = pool.len();
                pool.push(Entry {
                    nd: shape.len(),
                    shape: key,
                    slots: [const { None }; SLOTS],
                });
                &mut pool[i]
            }
            None => return (unsafe { new_array(py, shape) }, None),
        };
        for slot in entry.slots.iter().flatten() {
            if slot.reusable(shape) {
                return (slot.obj.bind(py).clone(), None);
            }
        }
        // No slot is free: a new array takes the first slot, the others move down and the oldest
        // is let go (its array lives on with whoever holds it).
        let arr = unsafe { new_array(py, shape) };
        entry.slots.rotate_right(1);
        let evicted = entry.slots[0].replace(slot_of(&arr));
        (arr, evicted)
    });
    drop(evicted);
    Ok(arr)
}

/// A float64 array of shape `(len,)` holding a copy of `values` (pooled as [`result_array`]).
pub(crate) fn array_from_slice<'py>(
    py: Python<'py>,
    values: &[f64],
) -> PyResult<Bound<'py, PyAny>> {
    // SAFETY: every element is written below before the array is returned.
    let arr = unsafe { result_array(py, &[values.len()]) }?;
    // SAFETY: a C-contiguous float64 array of `values.len()` elements no one else refers to.
    unsafe {
        let view = arr.cast_unchecked::<PyArrayDyn<f64>>();
        std::ptr::copy_nonoverlapping(values.as_ptr(), view.data(), values.len());
    }
    Ok(arr)
}
