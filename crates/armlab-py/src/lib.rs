//! Python bindings of armlab-core: array conversion and error mapping only, no physics.
//!
//! Every entry point checks shapes, releases the GIL around batch work and converts core errors into
//! the exception classes of `armlab.errors` in one place ([`to_py_err`]). A Rust panic is caught and
//! turned into `armlab.errors.NumericalError` so it never reaches Python as a `PanicException`.

use std::cell::RefCell;
use std::panic::{catch_unwind, AssertUnwindSafe};

use armlab_core::kinematics as kin;
use armlab_core::model::Drive;
use armlab_core::spatial::{Mat3, Se3, Vec3};
use armlab_core::{
    Data, Error, Inertial, JacobianFrame, JointSpec, JointType, Model, ModelBuilder,
};
use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyReadonlyArray3, PyUntypedArrayMethods,
};
use pyo3::prelude::*;

mod dynamics;
mod ik;
mod pool;
mod simulate;

/// Maps a core error to the matching `armlab.errors` exception (the one exhaustive mapping).
pub(crate) fn to_py_err(err: Error) -> PyErr {
    let (class, msg) = match &err {
        Error::DimensionMismatch { .. } | Error::NonFinite { .. } => {
            ("ShapeError", err.to_string())
        }
        Error::InvalidModel { reason } => ("ModelError", reason.clone()),
        Error::InvalidArgument { .. } => ("ArgumentError", err.to_string()),
        Error::Numerical { .. } => ("NumericalError", err.to_string()),
        _ => ("ArmlabError", err.to_string()),
    };
    raise(class, msg)
}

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

pub(crate) fn shape_err(what: &str, expected: &str, got: &[usize]) -> PyErr {
    raise(
        "ShapeError",
        format!("{what}: expected shape {expected}, got {got:?}"),
    )
}

fn se3_from(what: &str, m: &[f64]) -> PyResult<Se3> {
    Se3::from_row_major(m, 1e-9).ok_or_else(|| {
        raise(
            "ModelError",
            format!("{what} is not a rigid transform: expected a rotation (orthonormal, det +1) and bottom row [0 0 0 1]"),
        )
    })
}

pub(crate) fn parse_frame(frame: &str) -> PyResult<JacobianFrame> {
    match frame {
        "base" | "world" | "0" => Ok(JacobianFrame::Base),
        "tool" | "body" | "end" => Ok(JacobianFrame::Tool),
        other => Err(raise(
            "ArgumentError",
            format!("frame: expected \"base\" or \"tool\", got {other:?}"),
        )),
    }
}

/// A validated serial-chain model (`armlab._core.Model`).
#[pyclass(frozen, module = "armlab._core", name = "Model")]
pub(crate) struct PyModel {
    pub(crate) model: Model,
}

thread_local! {
    /// This thread's workspaces for single-state calls, indexed by joint count. The algorithms
    /// keep nothing in a workspace from one call to the next, so one sized for n joints serves every
    /// model of n joints; per thread, no lock is needed.
    static WORKSPACES: RefCell<Vec<Option<Data>>> = const { RefCell::new(Vec::new()) };
}

impl PyModel {
    /// Runs `f` with this thread's workspace for the model (panics caught, errors mapped).
    pub(crate) fn with_data<T>(
        &self,
        f: impl FnOnce(&Model, &mut Data) -> armlab_core::Result<T>,
    ) -> PyResult<T> {
        let model = &self.model;
        let n = model.n();
        WORKSPACES.with(|cell| {
            // `f` runs core code only (it cannot re-enter here), so the borrow is never contended.
            let mut spaces = cell.borrow_mut();
            if spaces.len() <= n {
                spaces.resize_with(n + 1, || None);
            }
            let data = spaces[n].get_or_insert_with(|| Data::new(model));
            guard(|| f(model, data))
        })
    }
}

#[pymethods]
impl PyModel {
    /// Builds a model from per-joint arrays (all SI).
    ///
    /// joint_types: n strings "revolute"/"prismatic"; pre, post: (n, 4, 4) placements of each joint frame
    /// in the previous link frame and of each link frame in its joint frame; offsets: (n,); limits: (n, 2);
    /// velocity_limits, effort_limits: (n,) (inf when unset); masses: (n,) kg; coms: (n, 3) m in link
    /// frames; inertias: (n, 3, 3) kg m^2 about the CoM in link axes; tool: (4, 4) T_n_P;
    /// gravity: (3,) m/s^2 in frame 0.
    ///
    /// Drive parameters, keyword-only, each (n,) or None for the default: viscous (N s/m or N m s/rad,
    /// 0), coulomb (N or N m, 0), coulomb_velocity (m/s or rad/s, 1e-3), stribeck (N or N m, 0),
    /// stribeck_velocity (m/s or rad/s, 1e-2), rotor_inertia (kg m^2 at the motor, 0), gear_ratio (1).
    #[new]
    #[pyo3(signature = (joint_types, pre, post, offsets, limits, velocity_limits, effort_limits, masses, coms, inertias, tool, gravity, *, viscous=None, coulomb=None, coulomb_velocity=None, stribeck=None, stribeck_velocity=None, rotor_inertia=None, gear_ratio=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        joint_types: Vec<String>,
        pre: PyReadonlyArray3<f64>,
        post: PyReadonlyArray3<f64>,
        offsets: Vec<f64>,
        limits: PyReadonlyArray2<f64>,
        velocity_limits: Vec<f64>,
        effort_limits: Vec<f64>,
        masses: Vec<f64>,
        coms: PyReadonlyArray2<f64>,
        inertias: PyReadonlyArray3<f64>,
        tool: PyReadonlyArray2<f64>,
        gravity: [f64; 3],
        viscous: Option<Vec<f64>>,
        coulomb: Option<Vec<f64>>,
        coulomb_velocity: Option<Vec<f64>>,
        stribeck: Option<Vec<f64>>,
        stribeck_velocity: Option<Vec<f64>>,
        rotor_inertia: Option<Vec<f64>>,
        gear_ratio: Option<Vec<f64>>,
    ) -> PyResult<Self> {
        let n = joint_types.len();
        let d0 = Drive::default();
        let per_joint = |what: &str, v: Option<Vec<f64>>, default: f64| -> PyResult<Vec<f64>> {
            match v {
                None => Ok(vec![default; n]),
                Some(v) if v.len() == n => Ok(v),
                Some(v) => Err(shape_err(what, &format!("({n},)"), &[v.len()])),
            }
        };
        let viscous = per_joint("viscous", viscous, d0.viscous)?;
        let coulomb = per_joint("coulomb", coulomb, d0.coulomb)?;
        let coulomb_velocity =
            per_joint("coulomb_velocity", coulomb_velocity, d0.coulomb_velocity)?;
        let stribeck = per_joint("stribeck", stribeck, d0.stribeck)?;
        let stribeck_velocity =
            per_joint("stribeck_velocity", stribeck_velocity, d0.stribeck_velocity)?;
        let rotor_inertia = per_joint("rotor_inertia", rotor_inertia, d0.rotor_inertia)?;
        let gear_ratio = per_joint("gear_ratio", gear_ratio, d0.gear_ratio)?;
        let nn = format!("({n}, 4, 4)");
        let check = |what: &str, shape: &[usize], want: &[usize], text: &str| -> PyResult<()> {
            if shape != want {
                return Err(shape_err(what, text, shape));
            }
            Ok(())
        };
        check("pre", pre.shape(), &[n, 4, 4], &nn)?;
        check("post", post.shape(), &[n, 4, 4], &nn)?;
        check("limits", limits.shape(), &[n, 2], &format!("({n}, 2)"))?;
        check("coms", coms.shape(), &[n, 3], &format!("({n}, 3)"))?;
        check(
            "inertias",
            inertias.shape(),
            &[n, 3, 3],
            &format!("({n}, 3, 3)"),
        )?;
        check("tool", tool.shape(), &[4, 4], "(4, 4)")?;
        for (what, v) in [
            ("offsets", &offsets),
            ("velocity_limits", &velocity_limits),
            ("effort_limits", &effort_limits),
            ("masses", &masses),
        ] {
            if v.len() != n {
                return Err(shape_err(what, &format!("({n},)"), &[v.len()]));
            }
        }
        let pre = pre.as_array();
        let post = post.as_array();
        let limits = limits.as_array();
        let coms = coms.as_array();
        let inertias = inertias.as_array();
        let tool_m: Vec<f64> = tool.as_array().iter().copied().collect();
        let mut b = ModelBuilder::new()
            .gravity(Vec3::new(gravity[0], gravity[1], gravity[2]))
            .tool(se3_from("tool", &tool_m)?);
        for i in 0..n {
            let joint_type = match joint_types[i].as_str() {
                "revolute" => JointType::Revolute,
                "prismatic" => JointType::Prismatic,
                other => {
                    return Err(raise(
                        "ModelError",
                        format!(
                            "joint {i}: type must be \"revolute\" or \"prismatic\", got {other:?}"
                        ),
                    ))
                }
            };
            let m: Vec<f64> = pre
                .index_axis(numpy::ndarray::Axis(0), i)
                .iter()
                .copied()
                .collect();
            let pre_i = se3_from(&format!("joint {i} placement (pre)"), &m)?;
            let m: Vec<f64> = post
                .index_axis(numpy::ndarray::Axis(0), i)
                .iter()
                .copied()
                .collect();
            let post_i = se3_from(&format!("joint {i} link offset (post)"), &m)?;
            let inertia = Mat3::from_fn(|r, c| inertias[[i, r, c]]);
            b = b.joint(JointSpec {
                joint_type,
                pre: pre_i,
                post: post_i,
                offset: offsets[i],
                limits: [limits[[i, 0]], limits[[i, 1]]],
                velocity_limit: velocity_limits[i],
                effort_limit: effort_limits[i],
                body: Inertial {
                    mass: masses[i],
                    com: Vec3::new(coms[[i, 0]], coms[[i, 1]], coms[[i, 2]]),
                    inertia,
                },
                drive: Drive {
                    viscous: viscous[i],
                    coulomb: coulomb[i],
                    coulomb_velocity: coulomb_velocity[i],
                    stribeck: stribeck[i],
                    stribeck_velocity: stribeck_velocity[i],
                    rotor_inertia: rotor_inertia[i],
                    gear_ratio: gear_ratio[i],
                },
            });
        }
        let model = guard(|| b.build())?;
        Ok(PyModel { model })
    }

    /// Number of joints.
    #[getter]
    fn n(&self) -> usize {
        self.model.n()
    }

    /// Tool pose T_0_P: (4, 4) for q of shape (n,), (N, 4, 4) for (N, n); batches run in parallel
    /// with the GIL released. `out`: an optional float64 C-contiguous array of that shape to write
    /// into (and return) instead of a new one.
    #[pyo3(signature = (q, *, out = None))]
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.model.n();
        let q = joint_values_held(py, q, n, "q")?;
        let (model, qs) = (&self.model, q.slice());
        match q.rows {
            None => fill(py, &[4, 4], out, &[qs], |o| {
                self.with_data(|m, d| {
                    kin::forward(m, d, qs)?;
                    kin::tool_pose(m, d).write_row_major(o);
                    Ok(())
                })
            }),
            Some(rows) => fill(py, &[rows, 4, 4], out, &[qs], |o| {
                py.detach(|| guard(|| armlab_core::batch::fk_batch(model, qs, o)))
            }),
        }
    }

    /// Every frame: (n + 2, 4, 4) = T_0_0 .. T_0_n and the tool T_0_P, or (N, n + 2, 4, 4);
    /// `out` as in `fk`.
    #[pyo3(signature = (q, *, out = None))]
    fn fk_all<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.model.n();
        let q = joint_values_held(py, q, n, "q")?;
        let (model, qs) = (&self.model, q.slice());
        match q.rows {
            None => fill(py, &[n + 2, 4, 4], out, &[qs], |o| {
                self.with_data(|m, d| {
                    kin::forward(m, d, qs)?;
                    for (k, blk) in o.chunks_exact_mut(16).enumerate() {
                        kin::frame_pose(m, d, k).write_row_major(blk);
                    }
                    Ok(())
                })
            }),
            Some(rows) => fill(py, &[rows, n + 2, 4, 4], out, &[qs], |o| {
                py.detach(|| guard(|| armlab_core::batch::fk_all_batch(model, qs, o)))
            }),
        }
    }

    /// Geometric Jacobian (6, n) or (N, 6, n), linear rows first, in "base" or "tool" axes;
    /// `out` as in `fk`.
    #[pyo3(signature = (q, frame = "base", *, out = None))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: &str,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let frame = parse_frame(frame)?;
        let n = self.model.n();
        let q = joint_values_held(py, q, n, "q")?;
        let (model, qs) = (&self.model, q.slice());
        match q.rows {
            None => fill(py, &[6, n], out, &[qs], |o| {
                self.with_data(|m, d| {
                    kin::forward(m, d, qs)?;
                    kin::jacobian_into(m, d, frame, o);
                    Ok(())
                })
            }),
            Some(rows) => fill(py, &[rows, 6, n], out, &[qs], |o| {
                py.detach(|| guard(|| armlab_core::batch::jacobian_batch(model, qs, frame, o)))
            }),
        }
    }

    /// Jdot(q, qd) qd: (6,) for (n,) inputs, (N, 6) for (N, n); the tool twist's rate of change at
    /// qdd = 0, in "base" or "tool" axes.
    #[pyo3(signature = (q, qd, frame = "base"))]
    fn jacobian_dot_qd<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        frame: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let frame = parse_frame(frame)?;
        let n = self.model.n();
        let q = joint_values_held(py, q, n, "q")?;
        let qd = joint_values_held(py, qd, n, "qd")?;
        if q.rows != qd.rows {
            return Err(raise(
                "ShapeError",
                format!(
                    "q and qd: expected the same number of rows, got {:?} and {:?}",
                    q.rows, qd.rows
                ),
            ));
        }
        let model = &self.model;
        match q.rows {
            None => {
                let r = self
                    .with_data(|m, d| kin::jacobian_dot_qd(m, d, q.slice(), qd.slice(), frame))?;
                Ok(PyArray1::from_slice(py, &r).into_any())
            }
            Some(rows) => {
                let out = PyArray2::<f64>::zeros(py, [rows, 6], false);
                // SAFETY: `out` was just created here and is not shared.
                let o = unsafe { out.as_slice_mut()? };
                let (qs, qds) = (q.slice(), qd.slice());
                py.detach(|| {
                    guard(|| armlab_core::batch::jacobian_dot_qd_batch(model, qs, qds, frame, o))
                })?;
                Ok(out.into_any())
            }
        }
    }
}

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
            _ => {
                let f = AS_F64.get_or_try_init(py, || -> PyResult<Py<PyAny>> {
                    Ok(py.import("armlab._arrays")?.getattr("as_f64")?.unbind())
                })?;
                let converted = f.bind(py).call1((obj, what))?;
                converted
                    .cast_into::<numpy::PyArrayDyn<f64>>()
                    .map_err(|_| raise("ShapeError", format!("{what}: expected a float64 array")))?
            }
        },
    };
    let shape = arr.shape();
    let rows = match shape {
        [k] if *k == n => None,
        [k] => {
            return Err(raise(
                "ShapeError",
                format!("{what}: expected {n} joint values, got {k}"),
            ));
        }
        [r, k] if *k == n => Some(*r),
        [_, _] => {
            return Err(raise(
                "ShapeError",
                format!("{what}: expected shape (N, {n}), got {}", fmt_shape(shape)),
            ));
        }
        _ => {
            return Err(raise(
                "ShapeError",
                format!(
                    "{what}: expected shape ({n},) or (N, {n}), got {}",
                    fmt_shape(shape)
                ),
            ));
        }
    };
    let guard = if always_track || rows.is_some() {
        Some(arr.try_readonly().map_err(|_| {
            raise(
                "ShapeError",
                format!("{what}: the array is being written elsewhere"),
            )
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
        let o = rw.as_slice_mut().map_err(|_| {
            raise(
                "ShapeError",
                "out: expected a C-contiguous array".to_string(),
            )
        })?;
        f(o)?;
        drop(rw);
        return Ok(obj.clone());
    }
    // SAFETY: uninitialised (or a pooled array no one else refers to); `f` writes every element
    // before Python can see it.
    let arr = unsafe { pool::result_array(py, shape) };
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
        raise(
            "ShapeError",
            format!(
                "out: expected a float64 numpy array of shape {}",
                fmt_shape(shape)
            ),
        )
    })?;
    if arr.shape() != shape || !arr.is_c_contiguous() {
        return Err(raise(
            "ShapeError",
            format!(
                "out: expected a C-contiguous float64 array of shape {}, got shape {}{}",
                fmt_shape(shape),
                fmt_shape(arr.shape()),
                if arr.is_c_contiguous() {
                    ""
                } else {
                    " (not C-contiguous)"
                }
            ),
        ));
    }
    let rw = arr.try_readwrite().map_err(|_| {
        raise(
            "ShapeError",
            "out: the array is not writeable, or is also being read (is it one of the inputs?)"
                .to_string(),
        )
    })?;
    let o = rw.as_slice().map_err(|_| {
        raise(
            "ShapeError",
            "out: expected a C-contiguous array".to_string(),
        )
    })?;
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
            return Err(raise(
                "ShapeError",
                "out: the array shares memory with an input; pass a separate array".to_string(),
            ));
        }
    }
    Ok(rw)
}

fn fmt_shape(shape: &[usize]) -> String {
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

/// The compiled core of armlab.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyModel>()?;
    ik::register(m)?;
    simulate::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
