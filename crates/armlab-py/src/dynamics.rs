//! Python entry points of the core's dynamics module (conversions and error mapping only).
//!
//! Each is a method of the compiled model (`armlab._core.Model`) taking joint values of shape
//! `(n,)` or `(N, n)` (any array-like; see [`crate::joint_values_held`]). A single state is computed
//! with the model's own workspace; a batch runs in parallel with the GIL released. The result has
//! shape `(n,)`, `(n, n)` or a float for one state and `(N, n)`, `(N, n, n)` or `(N,)` for a batch.

use armlab_core::batch;
use armlab_core::dynamics as dy;
use armlab_core::{Data, Model};
use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::{fill, guard, joint_values_held, raise, JointValues, PyModel};

static AS_F64: pyo3::sync::PyOnceLock<Py<PyAny>> = pyo3::sync::PyOnceLock::new();

/// The common number of rows of joint-value inputs (`None` for single states).
fn rows_of(inputs: &[(&str, &JointValues<'_>)]) -> PyResult<Option<usize>> {
    let first = inputs[0].1.rows;
    for (what, x) in &inputs[1..] {
        if x.rows != first {
            let show = |r: Option<usize>| match r {
                None => "a single state".to_string(),
                Some(r) => format!("{r} rows"),
            };
            return Err(raise(
                "ShapeError",
                format!(
                    "{} and {what}: expected the same number of rows, got {} and {}",
                    inputs[0].0,
                    show(first),
                    show(x.rows)
                ),
            ));
        }
    }
    Ok(first)
}

/// An optional tool wrench `[f; n]`: shape (6,), or (N, 6) for a batch of N states.
fn wrench<'py>(
    py: Python<'py>,
    obj: Option<&Bound<'py, PyAny>>,
    rows: Option<usize>,
) -> PyResult<Option<numpy::PyReadonlyArrayDyn<'py, f64>>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let f = AS_F64.get_or_try_init(py, || -> PyResult<Py<PyAny>> {
        Ok(py.import("armlab._arrays")?.getattr("as_f64")?.unbind())
    })?;
    let arr = f
        .bind(py)
        .call1((obj, "f_tool"))?
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| raise("ShapeError", "f_tool: expected a float64 array".to_string()))?;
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
        return Err(raise(
            "ShapeError",
            format!("f_tool: expected shape {want} ([f; n] in N and N m), got {shape:?}"),
        ));
    }
    let ro = arr.try_readonly().map_err(|_| {
        raise(
            "ShapeError",
            "f_tool: the array is being written elsewhere".into(),
        )
    })?;
    Ok(Some(ro))
}

/// What one state's result is: a float, `(n,)` or `(n, n)`.
#[derive(Clone, Copy)]
enum Per {
    Scalar,
    Vector(usize),
    Matrix(usize),
}

/// Allocates the result (or takes the caller's `out` array, checked against the expected shape and
/// the `inputs`; see [`fill`]), then runs `single` with the model's workspace or `batch` without the
/// GIL. The core's algorithms fill their whole output on success.
#[allow(clippy::too_many_arguments)]
fn run<'py>(
    py: Python<'py>,
    model: &PyModel,
    rows: Option<usize>,
    per: Per,
    out: Option<&Bound<'py, PyAny>>,
    inputs: &[&[f64]],
    single: impl FnOnce(&Model, &mut Data, &mut [f64]) -> armlab_core::Result<()>,
    batch: impl FnOnce(&Model, &mut [f64]) -> armlab_core::Result<()> + Send,
) -> PyResult<Bound<'py, PyAny>> {
    let (buf, shape): ([usize; 3], usize) = match (rows, per) {
        (None, Per::Scalar) => {
            if out.is_some_and(|o| !o.is_none()) {
                return Err(raise(
                    "ShapeError",
                    "out: not supported for a single state's scalar result".to_string(),
                ));
            }
            let mut o = [0.0];
            model.with_data(|m, d| single(m, d, &mut o))?;
            return Ok(o[0].into_pyobject(py)?.into_any());
        }
        (None, Per::Vector(n)) => ([n, 0, 0], 1),
        (None, Per::Matrix(n)) => ([n, n, 0], 2),
        (Some(r), Per::Scalar) => ([r, 0, 0], 1),
        (Some(r), Per::Vector(n)) => ([r, n, 0], 2),
        (Some(r), Per::Matrix(n)) => ([r, n, n], 3),
    };
    fill(py, &buf[..shape], out, inputs, |o| match rows {
        None => model.with_data(|m, d| single(m, d, o)),
        Some(_) => {
            let m = &model.model;
            py.detach(|| guard(|| batch(m, o)))
        }
    })
}

#[pymethods]
impl PyModel {
    /// Inverse dynamics (RNEA): tau (n,) or (N, n) for q, qd, qdd of shape (n,) or (N, n); f_tool
    /// (6,) or (N, 6) is the wrench [f; n] the environment applies to the tool point, base axes.
    /// With `friction` (the default) tau includes the joints' friction and rotor armature; without, it
    /// is the rigid-body torque alone.
    #[pyo3(signature = (q, qd, qdd, f_tool = None, *, friction = true, out = None))]
    #[allow(clippy::too_many_arguments)]
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        f_tool: Option<&Bound<'py, PyAny>>,
        friction: bool,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let pm = self;
        let n = pm.model.n();
        let (q, qd, qdd) = (
            joint_values_held(py, q, n, "q")?,
            joint_values_held(py, qd, n, "qd")?,
            joint_values_held(py, qdd, n, "qdd")?,
        );
        let rows = rows_of(&[("q", &q), ("qd", &qd), ("qdd", &qdd)])?;
        let w = wrench(py, f_tool, rows)?;
        let (qs, qds, qdds) = (q.slice(), qd.slice(), qdd.slice());
        let ws = w.as_ref().map(|a| a.as_slice()).transpose()?;
        run(
            py,
            pm,
            rows,
            Per::Vector(n),
            out,
            &[qs, qds, qdds],
            |m, d, o| {
                if friction {
                    dy::rnea(m, d, qs, qds, qdds, ws, o)
                } else {
                    dy::rnea_rigid(m, d, qs, qds, qdds, ws, o)
                }
            },
            |m, o| batch::rnea_batch_with(m, qs, qds, qdds, ws, o, friction),
        )
    }

    /// Forward dynamics (ABA): qdd (n,) or (N, n) for q, qd, tau; f_tool as in `rnea`.
    #[pyo3(signature = (q, qd, tau, f_tool = None, *, out = None))]
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        f_tool: Option<&Bound<'py, PyAny>>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let pm = self;
        let n = pm.model.n();
        let (q, qd, tau) = (
            joint_values_held(py, q, n, "q")?,
            joint_values_held(py, qd, n, "qd")?,
            joint_values_held(py, tau, n, "tau")?,
        );
        let rows = rows_of(&[("q", &q), ("qd", &qd), ("tau", &tau)])?;
        let w = wrench(py, f_tool, rows)?;
        let (qs, qds, taus) = (q.slice(), qd.slice(), tau.slice());
        let ws = w.as_ref().map(|a| a.as_slice()).transpose()?;
        run(
            py,
            pm,
            rows,
            Per::Vector(n),
            out,
            &[qs, qds, taus],
            |m, d, o| dy::aba(m, d, qs, qds, taus, ws, o),
            |m, o| batch::aba_batch(m, qs, qds, taus, ws, o),
        )
    }

    /// Forward dynamics by the CRBA and a Cholesky solve (one state only): qdd (n,). An independent
    /// route to the same result as `forward_dynamics`.
    #[pyo3(signature = (q, qd, tau, f_tool = None, *, out = None))]
    fn forward_dynamics_crba<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        f_tool: Option<&Bound<'py, PyAny>>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let pm = self;
        let n = pm.model.n();
        let (q, qd, tau) = (
            joint_values_held(py, q, n, "q")?,
            joint_values_held(py, qd, n, "qd")?,
            joint_values_held(py, tau, n, "tau")?,
        );
        let rows = rows_of(&[("q", &q), ("qd", &qd), ("tau", &tau)])?;
        if rows.is_some() {
            return Err(raise(
                "ShapeError",
                format!("forward_dynamics_crba: expected one state of shape ({n},)"),
            ));
        }
        let w = wrench(py, f_tool, rows)?;
        let (qs, qds, taus) = (q.slice(), qd.slice(), tau.slice());
        let ws = w.as_ref().map(|a| a.as_slice()).transpose()?;
        run(
            py,
            pm,
            rows,
            Per::Vector(n),
            out,
            &[qs, qds, taus],
            |m, d, o| dy::forward_dynamics_crba(m, d, qs, qds, taus, ws, o),
            |_, _| Ok(()),
        )
    }

    /// Mass matrix M(q) (CRBA): (n, n) or (N, n, n).
    #[pyo3(signature = (q, *, out = None))]
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let pm = self;
        let n = pm.model.n();
        let q = joint_values_held(py, q, n, "q")?;
        let qs = q.slice();
        run(
            py,
            pm,
            q.rows,
            Per::Matrix(n),
            out,
            &[qs],
            |m, d, o| dy::mass_matrix(m, d, qs, o),
            |m, o| batch::mass_matrix_batch(m, qs, o),
        )
    }

    /// Inverse mass matrix M(q)^-1 (Cholesky): (n, n) or (N, n, n).
    #[pyo3(signature = (q, *, out = None))]
    fn inverse_mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let pm = self;
        let n = pm.model.n();
        let q = joint_values_held(py, q, n, "q")?;
        let qs = q.slice();
        run(
            py,
            pm,
            q.rows,
            Per::Matrix(n),
            out,
            &[qs],
            |m, d, o| dy::inverse_mass_matrix(m, d, qs, o),
            |m, o| batch::inverse_mass_matrix_batch(m, qs, o),
        )
    }

    /// Christoffel-consistent Coriolis matrix C(q, qd): (n, n) or (N, n, n).
    #[pyo3(signature = (q, qd, *, out = None))]
    fn coriolis<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let pm = self;
        let n = pm.model.n();
        let (q, qd) = (
            joint_values_held(py, q, n, "q")?,
            joint_values_held(py, qd, n, "qd")?,
        );
        let rows = rows_of(&[("q", &q), ("qd", &qd)])?;
        let (qs, qds) = (q.slice(), qd.slice());
        run(
            py,
            pm,
            rows,
            Per::Matrix(n),
            out,
            &[qs, qds],
            |m, d, o| dy::coriolis_matrix(m, d, qs, qds, o),
            |m, o| batch::coriolis_batch(m, qs, qds, o),
        )
    }

    /// Gravity torque g(q): (n,) or (N, n).
    #[pyo3(signature = (q, *, out = None))]
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let pm = self;
        let n = pm.model.n();
        let q = joint_values_held(py, q, n, "q")?;
        let qs = q.slice();
        run(
            py,
            pm,
            q.rows,
            Per::Vector(n),
            out,
            &[qs],
            |m, d, o| dy::gravity(m, d, qs, o),
            |m, o| batch::gravity_batch(m, qs, o),
        )
    }

    /// Bias C(q, qd) qd + g(q): (n,) or (N, n).
    #[pyo3(signature = (q, qd, *, out = None))]
    fn bias<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let pm = self;
        let n = pm.model.n();
        let (q, qd) = (
            joint_values_held(py, q, n, "q")?,
            joint_values_held(py, qd, n, "qd")?,
        );
        let rows = rows_of(&[("q", &q), ("qd", &qd)])?;
        let (qs, qds) = (q.slice(), qd.slice());
        run(
            py,
            pm,
            rows,
            Per::Vector(n),
            out,
            &[qs, qds],
            |m, d, o| dy::bias(m, d, qs, qds, o),
            |m, o| batch::bias_batch(m, qs, qds, o),
        )
    }

    /// Kinetic energy 1/2 qd' M qd (J): a float, or (N,) for a batch.
    #[pyo3(signature = (q, qd, *, out = None))]
    fn kinetic_energy<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let pm = self;
        let n = pm.model.n();
        let (q, qd) = (
            joint_values_held(py, q, n, "q")?,
            joint_values_held(py, qd, n, "qd")?,
        );
        let rows = rows_of(&[("q", &q), ("qd", &qd)])?;
        let (qs, qds) = (q.slice(), qd.slice());
        run(
            py,
            pm,
            rows,
            Per::Scalar,
            out,
            &[qs, qds],
            |m, d, o| {
                o[0] = dy::kinetic_energy(m, d, qs, qds)?;
                Ok(())
            },
            |m, o| batch::kinetic_energy_batch(m, qs, qds, o),
        )
    }

    /// Potential energy -sum m_i g . c_i (J): a float, or (N,) for a batch.
    #[pyo3(signature = (q, *, out = None))]
    fn potential_energy<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let pm = self;
        let n = pm.model.n();
        let q = joint_values_held(py, q, n, "q")?;
        let qs = q.slice();
        run(
            py,
            pm,
            q.rows,
            Per::Scalar,
            out,
            &[qs],
            |m, d, o| {
                o[0] = dy::potential_energy(m, d, qs)?;
                Ok(())
            },
            |m, o| batch::potential_energy_batch(m, qs, o),
        )
    }
}
