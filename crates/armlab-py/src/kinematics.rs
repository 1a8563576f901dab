//! Python entry points of the core's kinematics: FK of the tool and of every frame, the geometric
//! Jacobian and `J̇ q̇`, as methods of `armlab._core.Model` (bound onto `armlab.Robot`). Their
//! docstrings are the user documentation; the sources are cited in `armlab_core::kinematics`.

use armlab_core::batch;
use armlab_core::kinematics as kin;
use pyo3::prelude::*;

use crate::arrays::{joint_values_held, run, Per};
use crate::method::model_method;
use crate::{parse_frame, PyModel, ShapeError};

model_method! {
    /// Tool pose T_0_P, the pose of the tool point's frame P in the base frame 0.
    ///
    /// T_0_P = T_0_1(q_1) T_1_2(q_2) ... T_(n-1)_n(q_n) T_n_P, each link transform from the model's
    /// DH row (Craig 2005, ch. 3, eq. 3.6 for modified DH; standard DH as Spong et al. 2006, sec.
    /// 3.2). Joint limits are not enforced here (see Robot.check_limits).
    ///
    /// Arguments:
    ///   q: joint values (m for prismatic, rad for revolute joints), shape (n,), or (N, n) for a
    ///     batch of N states (run in parallel with the GIL released).
    ///   out: optionally, a float64 C-contiguous array of the result's shape to write into and
    ///     return instead of a new one (for example one buffer reused across the calls of a loop);
    ///     it must not share memory with q.
    ///
    /// Returns: the homogeneous transform, shape (4, 4), or (N, 4, 4); translation in m.
    ///
    /// Example:
    ///
    /// >>> import armlab, numpy as np
    /// >>> robot = armlab.load("prrr")
    /// >>> T = robot.fk(robot.pose("home"))
    /// >>> T.shape
    /// (4, 4)
    /// >>> bool(np.allclose(T[3], [0, 0, 0, 1]))
    /// True
    /// >>> robot.fk(np.zeros((5, 4))).shape
    /// (5, 4, 4)
    #[pyo3(signature = (q, *, out = None))]
    fn fk(q) -> |_n| Per::matrix(4, 4);
    one |m, d, o| {
        kin::forward(m, d, q)?;
        kin::tool_pose(m, d).write_row_major(o);
        Ok(())
    };
    many |m, o| batch::fk_batch(m, q, o)
}

model_method! {
    /// Every frame's pose in the base frame: T_0_0 (the identity), T_0_1 .. T_0_n (the link frames
    /// of the model's DH convention) and the tool T_0_P.
    ///
    /// T_0_i = T_0_1(q_1) ... T_(i-1)_i(q_i) (Craig 2005, ch. 3); the last entry equals fk(q).
    ///
    /// Arguments:
    ///   q: joint values (m, rad), shape (n,), or (N, n) for a batch.
    ///   out: optionally, a float64 C-contiguous array of the result's shape to write into and
    ///     return instead of a new one; it must not share memory with q.
    ///
    /// Returns: shape (n + 2, 4, 4), or (N, n + 2, 4, 4); translations in m.
    ///
    /// Example:
    ///
    /// >>> import armlab, numpy as np
    /// >>> robot = armlab.load("prrr")
    /// >>> q = robot.pose("home")
    /// >>> Ts = robot.fk_all(q)
    /// >>> Ts.shape
    /// (6, 4, 4)
    /// >>> bool(np.allclose(Ts[0], np.eye(4))), bool(np.allclose(Ts[-1], robot.fk(q)))
    /// (True, True)
    #[pyo3(signature = (q, *, out = None))]
    fn fk_all(q) -> |n| Per::frames(n + 2);
    one |m, d, o| {
        kin::forward(m, d, q)?;
        for (k, blk) in o.chunks_exact_mut(16).enumerate() {
            kin::frame_pose(m, d, k).write_row_major(blk);
        }
        Ok(())
    };
    many |m, o| batch::fk_all_batch(m, q, o)
}

model_method! {
    /// Geometric Jacobian J(q) of the tool point P, linear rows first: [v_P; ω] = J(q) q̇.
    ///
    /// Column i is [z_i × (p_P - p_i); z_i] for a revolute joint and [z_i; 0] for a prismatic one,
    /// z_i and p_i the axis and origin of joint i (Spong, Hutchinson and Vidyasagar 2006, sec. 4.6).
    /// frame="base" expresses it in the axes of frame 0 (Corke's jacob0); frame="tool" in the
    /// tool frame's axes, blockdiag(R_0P^T, R_0P^T) J (Corke 2017, eq. 8.4, jacobe).
    ///
    /// Arguments:
    ///   q: joint values (m, rad), shape (n,), or (N, n) for a batch.
    ///   frame: "base" or "tool" (a world-frame Jacobian is blockdiag(R_W0, R_W0) J with R_W0 the
    ///   rotation of robot.base).
    ///   out: optionally, a float64 C-contiguous array of the result's shape to write into and
    ///     return instead of a new one; it must not share memory with q.
    ///
    /// Returns: shape (6, n), or (N, 6, n). Units: m/rad (revolute, linear rows), 1 (prismatic
    /// linear rows and revolute angular rows), 0 (prismatic angular rows).
    ///
    /// Example (the linear rows against a finite difference of fk):
    ///
    /// >>> import armlab, numpy as np
    /// >>> robot = armlab.load("prrr")
    /// >>> q, qd = robot.pose("home"), np.array([0.1, 0.2, -0.3, 0.4])
    /// >>> J = robot.jacobian(q)
    /// >>> J.shape
    /// (6, 4)
    /// >>> h = 1e-7
    /// >>> v = (robot.fk(q + h * qd)[:3, 3] - robot.fk(q)[:3, 3]) / h
    /// >>> bool(np.allclose(J[:3] @ qd, v, atol=1e-6))
    /// True
    #[pyo3(signature = (q, frame = "base", *, out = None))]
    fn jacobian(q) options(frame: &str) -> |n| Per::matrix(6, n);
    before {
        let frame = parse_frame(frame)?;
    }
    one |m, d, o| {
        kin::forward(m, d, q)?;
        kin::jacobian_into(m, d, frame, o);
        Ok(())
    };
    many |m, o| batch::jacobian_batch(m, q, frame, o)
}

#[pymethods]
impl PyModel {
    /// J̇·q̇: the rate of change of the Jacobian times the joint rates, the tool's acceleration at
    /// q̈ = 0, so that [a_P; α] = J(q) q̈ + J̇(q, q̇) q̇.
    ///
    /// In base axes: the classical linear acceleration a_P of the tool point and the angular
    /// acceleration α, by the outward recursion of Craig (2005), eqs. 6.32-6.34, with q̈ = 0. In tool
    /// axes: the derivative of the body Jacobian, [R^T (a_P - ω × v_P); R^T α].
    ///
    /// Arguments:
    ///   q: joint values (m, rad), shape (n,), or (N, n) for a batch.
    ///   qd: joint rates (m/s, rad/s), the same shape as q.
    ///   frame: "base" or "tool", as in jacobian.
    ///
    /// Returns: J̇·q̇ = [a_P; α] (m/s^2 and rad/s^2), shape (6,), or (N, 6).
    ///
    /// Example (against a finite difference of the Jacobian along q̇):
    ///
    /// >>> import armlab, numpy as np
    /// >>> robot = armlab.load("prrr")
    /// >>> q, qd = robot.pose("home"), np.array([0.1, 0.2, -0.3, 0.4])
    /// >>> h = 1e-7
    /// >>> Jdot = (robot.jacobian(q + h * qd) - robot.jacobian(q)) / h
    /// >>> bool(np.allclose(robot.jacobian_dot_qd(q, qd), Jdot @ qd, atol=1e-5))
    /// True
    /// >>> robot.jacobian_dot_qd(np.zeros((3, 4)), np.zeros((3, 4))).shape
    /// (3, 6)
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
            return Err(ShapeError::new_err(format!(
                "q and qd: expected the same number of rows, got {:?} and {:?}",
                q.rows, qd.rows
            )));
        }
        let (qs, qds) = (q.slice(), qd.slice());
        run(
            py,
            self,
            q.rows,
            Per::vector(6),
            None,
            &[qs, qds],
            |m, d, o| {
                o.copy_from_slice(&kin::jacobian_dot_qd(m, d, qs, qds, frame)?);
                Ok(())
            },
            |m, o| batch::jacobian_dot_qd_batch(m, qs, qds, frame, o),
        )
    }
}
