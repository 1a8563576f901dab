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
mod derivatives;
mod dynamics;
mod errors;
mod ik;
mod kinematics;
mod method;
mod ocp;
mod raster;
mod simulate;
mod topp;

pub(crate) use arrays::{fast_f64_array, pool};
pub(crate) use errors::{guard, shape_err, to_py_err, ArgumentError, ModelError, ShapeError};

fn se3_from(what: &str, m: &[f64]) -> PyResult<Se3> {
    Se3::from_row_major(m, 1e-9).ok_or_else(|| {
        ModelError::new_err(format!("{what} is not a rigid transform: expected a rotation (orthonormal, det +1) and bottom row [0 0 0 1]"),
        )
    })
}

/// The `axes=` of a Jacobian: "base" (frame 0) or "local" (the frame's own axes).
pub(crate) fn parse_axes(axes: &str) -> PyResult<JacobianFrame> {
    match axes {
        "base" => Ok(JacobianFrame::Base),
        "local" => Ok(JacobianFrame::Local),
        // "world" would have to include robot.base, which the compiled model does not hold
        other => Err(ArgumentError::new_err(format!(
            "axes: expected \"base\" (the axes of frame 0) or \"local\" (the frame's own axes), \
             got {other:?}"
        ))),
    }
}

/// The `frame=` of a kinematics method: None (the tool), a frame name or an index into
/// `frame_names`.
pub(crate) fn frame_arg(model: &Model, frame: Option<&Bound<'_, PyAny>>) -> PyResult<usize> {
    let Some(f) = frame else {
        return Ok(model.tool_frame());
    };
    if f.is_none() {
        return Ok(model.tool_frame());
    }
    if let Ok(name) = f.extract::<String>() {
        return guard(|| model.frame_index(&name));
    }
    let count = model.frames().len();
    if !f.is_instance_of::<pyo3::types::PyBool>() {
        if let Ok(k) = f.extract::<i64>() {
            if k >= 0 && (k as usize) < count {
                return Ok(k as usize);
            }
            return Err(ArgumentError::new_err(format!(
                "frame: index {k} is out of range: the model has frames 0..{} (frame_names)",
                count - 1
            )));
        }
    }
    Err(ArgumentError::new_err(format!(
        "frame: expected a frame name (str), an index 0..{} or None (the tool), got {}",
        count - 1,
        f.get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_default()
    )))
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
    ///
    /// A tree, keyword-only: parents (nb,) the index of each joint's parent joint, -1 for the base,
    /// parents before children (None: a chain), pre[i] then placing joint frame i in its parent's link
    /// frame; frame_names (base name, nb link frame names, tool name); frames, extra named frames
    /// (name, joint index or -1 for the base, (4, 4) pose in that link frame); mimic, couplings
    /// (joint, source, multiplier, offset): q_joint = multiplier q_source + offset; tool_joint, the
    /// joint whose link frame tool is given in (default the last); accept_inertia, take the links'
    /// inertias as given (no physical-inertia or positive-definite mass matrix check).
    #[pyo3(signature = (joint_types, pre, post, offsets, limits, velocity_limits, effort_limits, masses, coms, inertias, tool, gravity, *, viscous=None, coulomb=None, coulomb_velocity=None, stribeck=None, stribeck_velocity=None, rotor_inertia=None, gear_ratio=None, parents=None, frame_names=None, frames=None, mimic=None, tool_joint=None, accept_inertia=false))]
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
        parents: Option<Vec<i64>>,
        frame_names: Option<(String, Vec<String>, String)>,
        frames: Option<Vec<(String, i64, PyReadonlyArray2<f64>)>>,
        mimic: Option<Vec<(i64, i64, f64, f64)>>,
        tool_joint: Option<i64>,
        accept_inertia: bool,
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
        let index = |what: &str, v: i64, base_ok: bool| -> PyResult<Option<usize>> {
            match v {
                -1 if base_ok => Ok(None),
                v if v >= 0 && (v as usize) < n => Ok(Some(v as usize)),
                v => Err(ModelError::new_err(format!(
                    "{what}: expected a joint index 0..{}{}, got {v}",
                    n.saturating_sub(1),
                    if base_ok { " or -1 (the base)" } else { "" }
                ))),
            }
        };
        if let Some(p) = &parents {
            if p.len() != n {
                return Err(shape_err("parents", &format!("({n},)"), &[p.len()]));
            }
        }
        if let Some(t) = tool_joint {
            if let Some(j) = index("tool_joint", t, false)? {
                b = b.tool_on(j);
            }
        }
        if let Some((base, links, tool_name)) = frame_names {
            b = b.frame_names(base, links, tool_name);
        }
        for (name, joint, pose) in frames.unwrap_or_default() {
            check("frames", pose.shape(), &[4, 4], "(4, 4)")?;
            let m: Vec<f64> = pose.as_array().iter().copied().collect();
            let joint = index(&format!("frame {name:?}"), joint, true)?;
            let t = se3_from(&format!("frame {name:?} pose"), &m)?;
            b = b.frame(name, joint, t);
        }
        for (j, src, mult, off) in mimic.unwrap_or_default() {
            let jj = index("mimic joint", j, false)?.unwrap_or(0);
            let ss = index("mimic source", src, false)?.unwrap_or(0);
            b = b.mimic(jj, ss, mult, off);
        }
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
            let spec = JointSpec {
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
            };
            b = match &parents {
                None => b.joint(spec),
                Some(p) => b.joint_on(spec, index(&format!("parents[{i}]"), p[i], true)?),
            };
        }
        b = b.accept_inertia(accept_inertia);
        let model = guard(|| b.build())?;
        Ok(PyModel { model })
    }

    /// Number of independent coordinates (the length of q): the moving joints that are not mimics.
    #[getter]
    fn n(&self) -> usize {
        self.model.n()
    }

    /// Number of moving joints (bodies), mimic joints included.
    #[getter]
    fn nb(&self) -> usize {
        self.model.nb()
    }

    /// Whether the model is a plain serial chain (parent of joint i is joint i - 1, no mimic, the
    /// tool on the last body): the chain fast paths apply.
    #[getter]
    fn is_chain(&self) -> bool {
        self.model.is_chain()
    }

    /// The name of every frame, in the order of fk_all: the base, the link frame of each moving
    /// joint, the tool, then the extra frames.
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model.frames().iter().map(|f| f.name.clone()).collect()
    }

    /// The joint carrying each frame of frame_names (-1: the base).
    #[getter]
    fn frame_joints(&self) -> Vec<i64> {
        self.model
            .frames()
            .iter()
            .map(|f| f.joint.map_or(-1, |j| j as i64))
            .collect()
    }

    /// The parent joint of each moving joint (-1: the base).
    #[getter]
    fn parents(&self) -> Vec<i64> {
        self.model
            .joints()
            .iter()
            .map(|j| j.parent.map_or(-1, |p| p as i64))
            .collect()
    }

    /// The coupling (G, b) of every joint to the independent coordinates, q_full = G q + b:
    /// G (nb, n), b (nb,).
    #[getter]
    fn coupling<'py>(
        &self,
        py: Python<'py>,
    ) -> (
        Bound<'py, numpy::PyArray2<f64>>,
        Bound<'py, numpy::PyArray1<f64>>,
    ) {
        let (nb, n) = (self.model.nb(), self.model.n());
        let mut g = numpy::ndarray::Array2::<f64>::zeros((nb, n));
        let mut b = numpy::ndarray::Array1::<f64>::zeros(nb);
        for (j, c) in self.model.couplings().iter().enumerate() {
            g[[j, c.index]] = c.multiplier;
            b[j] = c.offset;
        }
        (
            numpy::PyArray2::from_owned_array(py, g),
            numpy::PyArray1::from_owned_array(py, b),
        )
    }
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyModel>()?;
    ik::register(m)?;
    ocp::register(m)?;
    raster::register(m)?;
    simulate::register(m)?;
    topp::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
