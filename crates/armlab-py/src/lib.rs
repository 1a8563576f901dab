//! Python bindings of armlab-core (`armlab._core`): conversions and error mapping only, no physics.
//!
//! - [`arrays`]: joint values in, results out (`out=` arrays, the per-thread result pool) and
//!   [`arrays::run`], the one helper behind the model's array methods;
//! - [`method`]: [`model_method!`], which writes each such method of `armlab._core.Model` from its
//!   docstring, signature and the core calls for one state and for a batch;
//! - [`errors`]: core errors to the exceptions of `armlab.errors`, in one exhaustive `match`; a Rust
//!   panic becomes `armlab.errors.NumericalError`, never a `PanicException`;
//! - [`kinematics`], [`dynamics`], [`ik`], [`simulate`]: the entry points, by core module.
//!
//! Batches release the GIL; single states use this thread's workspace ([`PyModel::with_data`]).
//! The docstrings of the model's methods are the user documentation of `armlab.Robot`'s methods
//! (the Python package binds these methods onto each robot), so each states the equation, units,
//! shapes, source and a worked example that runs as a doctest.

use std::cell::RefCell;

use armlab_core::model::Drive;
use armlab_core::spatial::{Mat3, Se3, Vec3};
use armlab_core::{Data, Inertial, JacobianFrame, JointSpec, JointType, Model, ModelBuilder};
use numpy::{PyReadonlyArray2, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::prelude::*;

mod arrays;
mod dynamics;
mod errors;
mod ik;
mod kinematics;
mod method;
mod simulate;

pub(crate) use arrays::{fast_f64_array, pool};
pub(crate) use errors::{guard, shape_err, to_py_err, ArgumentError, ModelError, ShapeError};

fn se3_from(what: &str, m: &[f64]) -> PyResult<Se3> {
    Se3::from_row_major(m, 1e-9).ok_or_else(|| {
        ModelError::new_err(format!("{what} is not a rigid transform: expected a rotation (orthonormal, det +1) and bottom row [0 0 0 1]"),
        )
    })
}

pub(crate) fn parse_frame(frame: &str) -> PyResult<JacobianFrame> {
    match frame {
        "base" => Ok(JacobianFrame::Base),
        "tool" => Ok(JacobianFrame::Local),
        // "world" would have to include robot.base, which the compiled model does not hold
        other => Err(ArgumentError::new_err(format!(
            "frame: expected \"base\" (frame 0) or \"tool\" (the tool frame P), got {other:?}"
        ))),
    }
}

/// A validated serial-chain model (`armlab._core.Model`).
#[pyclass(frozen, module = "armlab._core", name = "Model")]
pub(crate) struct PyModel {
    pub(crate) model: Model,
}

thread_local! {
    /// This thread's workspaces for single-state calls, indexed by moving-joint count. The
    /// algorithms keep nothing in a workspace from one call to the next, so one sized for nb joints
    /// serves every model of nb moving joints; per thread, no lock is needed.
    static WORKSPACES: RefCell<Vec<Option<Data>>> = const { RefCell::new(Vec::new()) };
}

impl PyModel {
    /// Runs `f` with this thread's workspace for the model (panics caught, errors mapped).
    pub(crate) fn with_data<T>(
        &self,
        f: impl FnOnce(&Model, &mut Data) -> armlab_core::Result<T>,
    ) -> PyResult<T> {
        let model = &self.model;
        let n = model.nb();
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
                    return Err(ModelError::new_err(format!(
                        "joint {i}: type must be \"revolute\" or \"prismatic\", got {other:?}"
                    )))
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
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyModel>()?;
    ik::register(m)?;
    simulate::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
