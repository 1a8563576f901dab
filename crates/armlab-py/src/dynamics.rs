//! Python entry points of the core's dynamics, as methods of `armlab._core.Model` (bound onto
//! `armlab.Robot`), each written by [`model_method!`]. Their docstrings are the user
//! documentation: the equation, units and shapes, `out=`, the source and a worked example.
//!
//! The equation of motion throughout is
//! `tau = M(q) qdd + C(q, qd) qd + g(q) + tau_f(qd) - J(q)^T f_tool` (see `armlab_core::dynamics`).

use armlab_core::batch;
use armlab_core::dynamics as dy;

use crate::arrays::Per;
use crate::method::model_method;

model_method! {
    /// Inverse dynamics by the recursive Newton-Euler algorithm: the joint torques for a motion.
    ///
    /// tau = M(q) q̈ + C(q, q̇) q̇ + g(q) - J(q)^T f_tool + armature q̈ + friction(q̇), the last two
    /// the drives' reflected rotor inertia and joint friction (zero unless the model sets them);
    /// friction=False gives the rigid-body torque alone.
    /// Source: Featherstone, Rigid Body Dynamics Algorithms (2008), Table 5.1.
    ///
    /// Arguments:
    ///   q: joint values (m, rad), shape (n,), or (N, n) for a batch of N states (run in parallel
    ///     with the GIL released).
    ///   qd: joint rates (m/s, rad/s), the same shape.
    ///   qdd: joint accelerations (m/s^2, rad/s^2), the same shape.
    ///   f_tool: optionally, the wrench [f; n] (N, N m) that the environment applies to the tool
    ///     point P, in base axes with the moment about P, shape (6,) (every state) or (N, 6); J is
    ///     the base Jacobian of P (jacobian, linear rows first).
    ///   friction: include the drives' friction and rotor armature (default True).
    ///   out: optionally, a float64 C-contiguous array of the result's shape to write into and
    ///     return instead of a new one (for example one buffer reused across the calls of a loop);
    ///     it must not share memory with an input.
    ///
    /// Returns: tau (N m for revolute, N for prismatic joints), shape (n,), or (N, n).
    ///
    /// Example (at rest the torque is the gravity torque):
    ///
    /// >>> import armlab, numpy as np
    /// >>> robot = armlab.load("prrr")
    /// >>> q = robot.pose("home")
    /// >>> tau = robot.rnea(q, np.zeros(4), np.zeros(4))
    /// >>> bool(np.allclose(tau, robot.gravity(q)))
    /// True
    /// >>> robot.rnea(np.zeros((3, 4)), np.zeros((3, 4)), np.ones((3, 4))).shape
    /// (3, 4)
    #[pyo3(signature = (q, qd, qdd, f_tool = None, *, friction = true, out = None))]
    fn rnea(q, qd, qdd) wrench f_tool options(friction: bool) -> |n| Per::vector(n);
    one |m, d, o| dy::rnea_with(m, d, q, qd, qdd, f_tool, o, friction);
    many |m, o| batch::rnea_batch_with(m, q, qd, qdd, f_tool, o, friction)
}

model_method! {
    /// Forward dynamics by the articulated-body algorithm: the joint accelerations under torques.
    ///
    /// q̈ = M(q)^-1 (tau - C(q, q̇) q̇ - g(q) - friction(q̇) + J(q)^T f_tool), with the rotors'
    /// armature in M, in O(n) without forming or inverting M, so that
    /// rnea(q, qd, forward_dynamics(q, qd, tau)) = tau.
    /// Source: Featherstone, Rigid Body Dynamics Algorithms (2008), Table 7.1 (drives: sec. 7.3).
    ///
    /// Arguments:
    ///   q: joint values (m, rad), shape (n,), or (N, n) for a batch.
    ///   qd: joint rates (m/s, rad/s), the same shape.
    ///   tau: joint torques and forces (N m, N), the same shape.
    ///   f_tool: optionally, the tool wrench [f; n] (N, N m), shape (6,) or (N, 6), as in rnea.
    ///   out: optionally, a float64 C-contiguous array of the result's shape to write into and
    ///     return instead of a new one; it must not share memory with an input.
    ///
    /// Returns: q̈ (m/s^2, rad/s^2), shape (n,), or (N, n).
    ///
    /// Example (the inverse of rnea):
    ///
    /// >>> import armlab, numpy as np
    /// >>> robot = armlab.load("prrr")
    /// >>> q, qd = robot.pose("home"), np.array([0.1, 0.2, -0.3, 0.4])
    /// >>> tau = np.array([5.0, 1.0, -0.5, 0.2])
    /// >>> qdd = robot.forward_dynamics(q, qd, tau)
    /// >>> bool(np.allclose(robot.rnea(q, qd, qdd), tau))
    /// True
    #[pyo3(signature = (q, qd, tau, f_tool = None, *, out = None))]
    fn forward_dynamics(q, qd, tau) wrench f_tool -> |n| Per::vector(n);
    one |m, d, o| dy::aba(m, d, q, qd, tau, f_tool, o);
    many |m, o| batch::aba_batch(m, q, qd, tau, f_tool, o)
}

model_method! {
    /// Forward dynamics through the mass matrix: q̈ solved from M(q) q̈ = tau - b (one state).
    ///
    /// b = C(q, q̇) q̇ + g(q) + friction(q̇) - J(q)^T f_tool from the RNEA (Featherstone 2008,
    /// Table 5.1), M from the CRBA (Table 6.2), solved with its Cholesky factor (Golub and Van Loan
    /// 2013, sec. 4.2), never M^-1 itself: an independent route to forward_dynamics' result.
    ///
    /// Arguments:
    ///   q: joint values (m, rad), shape (n,) (one state only).
    ///   qd: joint rates (m/s, rad/s), shape (n,).
    ///   tau: joint torques and forces (N m, N), shape (n,).
    ///   f_tool: optionally, the tool wrench [f; n] (N, N m), shape (6,), as in rnea.
    ///   out: optionally, a float64 C-contiguous array of shape (n,) to write into and return
    ///     instead of a new one; it must not share memory with an input.
    ///
    /// Returns: q̈ (m/s^2, rad/s^2), shape (n,).
    ///
    /// Example (the same as the articulated-body algorithm):
    ///
    /// >>> import armlab, numpy as np
    /// >>> robot = armlab.load("prrr")
    /// >>> q, qd = robot.pose("home"), np.array([0.1, 0.2, -0.3, 0.4])
    /// >>> tau = np.array([5.0, 1.0, -0.5, 0.2])
    /// >>> qdd = robot._core.forward_dynamics_crba(q, qd, tau)
    /// >>> bool(np.allclose(qdd, robot.forward_dynamics(q, qd, tau)))
    /// True
    #[pyo3(signature = (q, qd, tau, f_tool = None, *, out = None))]
    fn forward_dynamics_crba(q, qd, tau) wrench f_tool -> |n| Per::vector(n);
    one |m, d, o| dy::forward_dynamics_crba(m, d, q, qd, tau, f_tool, o);
    many none
}

model_method! {
    /// Joint-space mass matrix M(q) by the composite-rigid-body algorithm.
    ///
    /// M(q) = sum_k J_k^T I_k J_k over the bodies (J_k the body Jacobian, I_k the spatial inertia),
    /// plus the rotors' reflected inertia (armature) on the diagonal: symmetric positive definite,
    /// with (1/2) q̇^T M q̇ the kinetic energy.
    /// Source: Featherstone, Rigid Body Dynamics Algorithms (2008), Table 6.2 (there called H).
    ///
    /// Arguments:
    ///   q: joint values (m, rad), shape (n,), or (N, n) for a batch.
    ///   out: optionally, a float64 C-contiguous array of the result's shape to write into and
    ///     return instead of a new one; it must not share memory with q.
    ///
    /// Returns: M, shape (n, n), or (N, n, n); kg, kg m or kg m^2 by joint pair.
    ///
    /// Example (column j is the torque of a unit acceleration of joint j, gravity removed):
    ///
    /// >>> import armlab, numpy as np
    /// >>> robot = armlab.load("prrr")
    /// >>> q, e1 = robot.pose("home"), np.array([0.0, 1.0, 0.0, 0.0])
    /// >>> M = robot.mass_matrix(q)
    /// >>> bool(np.allclose(M, M.T)), bool(np.all(np.linalg.eigvalsh(M) > 0))
    /// (True, True)
    /// >>> bool(np.allclose(M[:, 1], robot.rnea(q, np.zeros(4), e1) - robot.gravity(q)))
    /// True
    #[pyo3(signature = (q, *, out = None))]
    fn mass_matrix(q) -> |n| Per::matrix(n, n);
    one |m, d, o| dy::mass_matrix(m, d, q, o);
    many |m, o| batch::mass_matrix_batch(m, q, o)
}

model_method! {
    /// The inverse mass matrix M(q)^-1, by a Cholesky factorisation M = L L^T.
    ///
    /// M from the CRBA (Featherstone 2008, Table 6.2), then L and M^-1 = L^-T L^-1 (Golub and Van
    /// Loan, Matrix Computations, 2013, sec. 4.2). For accelerations use forward_dynamics instead.
    ///
    /// Arguments:
    ///   q: joint values (m, rad), shape (n,), or (N, n) for a batch.
    ///   out: optionally, a float64 C-contiguous array of the result's shape to write into and
    ///     return instead of a new one; it must not share memory with q.
    ///
    /// Returns: M^-1, shape (n, n), or (N, n, n); the inverse units of mass_matrix.
    ///
    /// Example:
    ///
    /// >>> import armlab, numpy as np
    /// >>> robot = armlab.load("prrr")
    /// >>> q = robot.pose("home")
    /// >>> bool(np.allclose(robot.inverse_mass_matrix(q) @ robot.mass_matrix(q), np.eye(4)))
    /// True
    #[pyo3(signature = (q, *, out = None))]
    fn inverse_mass_matrix(q) -> |n| Per::matrix(n, n);
    one |m, d, o| dy::inverse_mass_matrix(m, d, q, o);
    many |m, o| batch::inverse_mass_matrix_batch(m, q, o)
}

model_method! {
    /// The Coriolis matrix C(q, q̇), consistent with the Christoffel symbols of M.
    ///
    /// C_ij = sum_k Γ_ijk q̇_k with Γ_ijk = (1/2)(∂M_ij/∂q_k + ∂M_ik/∂q_j - ∂M_jk/∂q_i), so that
    /// C q̇ is the Coriolis and centrifugal torque and Ṁ - 2C is skew-symmetric; computed in O(n^2)
    /// from the bodies' Coriolis factors. Source: Echeandia and Wensing, J. Comput. Nonlinear
    /// Dynam. 16(9), 2021 (arXiv:2010.01033).
    ///
    /// Arguments:
    ///   q: joint values (m, rad), shape (n,), or (N, n) for a batch.
    ///   qd: joint rates (m/s, rad/s), the same shape.
    ///   out: optionally, a float64 C-contiguous array of the result's shape to write into and
    ///     return instead of a new one; it must not share memory with an input.
    ///
    /// Returns: C, shape (n, n), or (N, n, n); N m s or N s per unit rate.
    ///
    /// Example (C q̇ is the bias less gravity):
    ///
    /// >>> import armlab, numpy as np
    /// >>> robot = armlab.load("prrr")
    /// >>> q, qd = robot.pose("home"), np.array([0.1, 0.2, -0.3, 0.4])
    /// >>> C = robot.coriolis(q, qd)
    /// >>> bool(np.allclose(C @ qd, robot.bias(q, qd) - robot.gravity(q)))
    /// True
    #[pyo3(signature = (q, qd, *, out = None))]
    fn coriolis(q, qd) -> |n| Per::matrix(n, n);
    one |m, d, o| dy::coriolis_matrix(m, d, q, qd, o);
    many |m, o| batch::coriolis_batch(m, q, qd, o)
}

model_method! {
    /// The gravity torque g(q): what the joints must apply to hold the arm still.
    ///
    /// g(q) = rnea(q, 0, 0) = ∂V/∂q, V the potential energy in the model's gravity field (frame 0,
    /// default [0, 0, -9.81] m/s^2). Source: Featherstone, Rigid Body Dynamics Algorithms (2008),
    /// Table 5.1 with q̇ = q̈ = 0 (gravity as the base acceleration a_0 = -a_g).
    ///
    /// Arguments:
    ///   q: joint values (m, rad), shape (n,), or (N, n) for a batch.
    ///   out: optionally, a float64 C-contiguous array of the result's shape to write into and
    ///     return instead of a new one; it must not share memory with q.
    ///
    /// Returns: g (N m for revolute, N for prismatic joints), shape (n,), or (N, n).
    ///
    /// Example (the slope of the potential energy):
    ///
    /// >>> import armlab, numpy as np
    /// >>> robot = armlab.load("prrr")
    /// >>> q, h = robot.pose("home"), 1e-6
    /// >>> dV = [(robot.potential_energy(q + h * e) - robot.potential_energy(q - h * e)) / (2 * h)
    /// ...       for e in np.eye(4)]
    /// >>> bool(np.allclose(robot.gravity(q), dV, atol=1e-6))
    /// True
    #[pyo3(signature = (q, *, out = None))]
    fn gravity(q) -> |n| Per::vector(n);
    one |m, d, o| dy::gravity(m, d, q, o);
    many |m, o| batch::gravity_batch(m, q, o)
}

model_method! {
    /// The bias torque C(q, q̇) q̇ + g(q): the torque at zero acceleration, without friction.
    ///
    /// bias(q, q̇) = rnea(q, q̇, 0, friction=False). Source: Featherstone, Rigid Body Dynamics
    /// Algorithms (2008), Table 5.1 with q̈ = 0.
    ///
    /// Arguments:
    ///   q: joint values (m, rad), shape (n,), or (N, n) for a batch.
    ///   qd: joint rates (m/s, rad/s), the same shape.
    ///   out: optionally, a float64 C-contiguous array of the result's shape to write into and
    ///     return instead of a new one; it must not share memory with an input.
    ///
    /// Returns: the bias (N m, N), shape (n,), or (N, n).
    ///
    /// Example:
    ///
    /// >>> import armlab, numpy as np
    /// >>> robot = armlab.load("prrr")
    /// >>> q, qd = robot.pose("home"), np.array([0.1, 0.2, -0.3, 0.4])
    /// >>> b = robot.bias(q, qd)
    /// >>> bool(np.allclose(b, robot.rnea(q, qd, np.zeros(4), friction=False)))
    /// True
    #[pyo3(signature = (q, qd, *, out = None))]
    fn bias(q, qd) -> |n| Per::vector(n);
    one |m, d, o| dy::bias(m, d, q, qd, o);
    many |m, o| batch::bias_batch(m, q, qd, o)
}

model_method! {
    /// Kinetic energy T = (1/2) q̇^T M(q) q̇ (the rotors' (1/2) armature q̇^2 included).
    ///
    /// Summed body by body as (1/2) v_i · I_i v_i, v_i the spatial velocity and I_i the spatial
    /// inertia of body i. Source: Featherstone, Rigid Body Dynamics Algorithms (2008), sec. 2.13.
    ///
    /// Arguments:
    ///   q: joint values (m, rad), shape (n,), or (N, n) for a batch.
    ///   qd: joint rates (m/s, rad/s), the same shape.
    ///   out: for a batch, optionally a float64 array of shape (N,) to write into and return; not
    ///     accepted for a single state (its result is a float).
    ///
    /// Returns: T in J, a float, or shape (N,) for a batch.
    ///
    /// Example:
    ///
    /// >>> import armlab, numpy as np
    /// >>> robot = armlab.load("prrr")
    /// >>> q, qd = robot.pose("home"), np.array([0.1, 0.2, -0.3, 0.4])
    /// >>> T = robot.kinetic_energy(q, qd)
    /// >>> isinstance(T, float), bool(np.isclose(T, 0.5 * qd @ robot.mass_matrix(q) @ qd))
    /// (True, True)
    #[pyo3(signature = (q, qd, *, out = None))]
    fn kinetic_energy(q, qd) -> |_n| Per::scalar();
    one |m, d, o| {
        o[0] = dy::kinetic_energy(m, d, q, qd)?;
        Ok(())
    };
    many |m, o| batch::kinetic_energy_batch(m, q, qd, o)
}

model_method! {
    /// Gravitational potential energy V(q) = -sum_i m_i g · c_i(q).
    ///
    /// g the model's gravity (frame 0), m_i and c_i(q) the mass and centre of mass (in frame 0) of
    /// link i, so V is zero for masses at the frame-0 origin and gravity(q) = ∂V/∂q.
    /// Source: Spong, Hutchinson and Vidyasagar, Robot Modeling and Control (2006), ch. 7.
    ///
    /// Arguments:
    ///   q: joint values (m, rad), shape (n,), or (N, n) for a batch.
    ///   out: for a batch, optionally a float64 array of shape (N,) to write into and return; not
    ///     accepted for a single state (its result is a float).
    ///
    /// Returns: V in J, a float, or shape (N,) for a batch.
    ///
    /// Example (raising the prismatic first joint by 0.1 m raises the whole arm):
    ///
    /// >>> import armlab, numpy as np
    /// >>> robot = armlab.load("prrr")
    /// >>> q = robot.pose("home")
    /// >>> dV = robot.potential_energy(q + [0.1, 0, 0, 0]) - robot.potential_energy(q)
    /// >>> bool(np.isclose(dV, 0.1 * robot.gravity(q)[0]))
    /// True
    /// >>> robot.potential_energy(np.zeros((2, 4))).shape
    /// (2,)
    #[pyo3(signature = (q, *, out = None))]
    fn potential_energy(q) -> |_n| Per::scalar();
    one |m, d, o| {
        o[0] = dy::potential_energy(m, d, q)?;
        Ok(())
    };
    many |m, o| batch::potential_energy_batch(m, q, o)
}
