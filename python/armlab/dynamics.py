"""Rigid-body dynamics of a serial arm, computed by the compiled core.

The equation of motion (DESIGN.md, convention 6) is::

    tau = M(q) qdd + C(q, qd) qd + g(q) - J(q)^T f_tool

- ``M`` (n, n): the joint-space mass matrix, symmetric positive definite (:meth:`Robot.mass_matrix`,
  composite-rigid-body algorithm, Featherstone 2008, Table 6.2).
- ``C`` (n, n): the Coriolis matrix built from the Christoffel symbols of ``M``, so ``C qd`` is the
  Coriolis and centrifugal torque and ``Mdot - 2C`` is skew-symmetric (:meth:`Robot.coriolis`,
  Echeandia and Wensing 2021).
- ``g`` (n,): the torque that holds the arm still against ``robot.gravity_vector`` (m/s^2, frame 0),
  :meth:`Robot.gravity`; ``C qd + g`` is :meth:`Robot.bias`.
- ``f_tool`` (6,): an optional wrench ``[f; n]`` (N, N m) that the environment applies to the tool
  point P, in base axes with the moment about P; ``J`` is :meth:`Robot.jacobian` (base axes, linear
  rows first). The weight of a held object of mass ``m`` is ``f_tool = [m * gravity_vector; 0]``;
  for a payload fixed to the tool (with its inertia) use :meth:`Robot.with_payload`.

Inverse dynamics is the recursive Newton-Euler algorithm (:meth:`Robot.rnea`, Table 5.1), forward
dynamics the articulated-body algorithm (:meth:`Robot.forward_dynamics`, Table 7.1), which never
inverts ``M``. Every function takes ``q``, ``qd``, ... of shape (n,) or batches (N, n) and returns
(n,), (n, n) or a float for one state, (N, n), (N, n, n) or (N,) for a batch; batches run on all cores.
Units: SI (m, rad, kg, N, N m, J); a prismatic joint's "torque" is a force in N.

Example (the PRRR arm holding its home pose)::

    >>> import numpy as np, armlab
    >>> robot = armlab.load("prrr")
    >>> q = robot.pose("home")
    >>> tau = robot.gravity(q)                      # what the joints must apply
    >>> np.allclose(robot.forward_dynamics(q, np.zeros(4), tau), 0.0)
    True

The functions below are the same operations as free functions of a robot, and a few derived ones
(:func:`mass_matrix_dot`, :func:`total_energy`, :func:`power`, :func:`forward_dynamics_crba`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = [
    "rnea",
    "mass_matrix",
    "coriolis",
    "gravity",
    "bias",
    "forward_dynamics",
    "forward_dynamics_crba",
    "inverse_mass_matrix",
    "kinetic_energy",
    "potential_energy",
    "total_energy",
    "mass_matrix_dot",
    "power",
]


def rnea(robot: Any, q: Any, qd: Any, qdd: Any, f_tool: Any = None) -> np.ndarray:
    """Inverse dynamics ``tau`` (n,) or (N, n): :meth:`armlab.Robot.rnea`."""
    return robot.rnea(q, qd, qdd, f_tool)


def mass_matrix(robot: Any, q: Any) -> np.ndarray:
    """``M(q)`` (n, n) or (N, n, n): :meth:`armlab.Robot.mass_matrix`."""
    return robot.mass_matrix(q)


def coriolis(robot: Any, q: Any, qd: Any) -> np.ndarray:
    """``C(q, qd)`` (n, n) or (N, n, n): :meth:`armlab.Robot.coriolis`."""
    return robot.coriolis(q, qd)


def gravity(robot: Any, q: Any) -> np.ndarray:
    """``g(q)`` (n,) or (N, n): :meth:`armlab.Robot.gravity`."""
    return robot.gravity(q)


def bias(robot: Any, q: Any, qd: Any) -> np.ndarray:
    """``C(q, qd) qd + g(q)`` (n,) or (N, n): :meth:`armlab.Robot.bias`."""
    return robot.bias(q, qd)


def forward_dynamics(robot: Any, q: Any, qd: Any, tau: Any, f_tool: Any = None) -> np.ndarray:
    """``qdd`` (n,) or (N, n) by the articulated-body algorithm: :meth:`armlab.Robot.forward_dynamics`."""
    return robot.forward_dynamics(q, qd, tau, f_tool)


def forward_dynamics_crba(robot: Any, q: Any, qd: Any, tau: Any, f_tool: Any = None) -> np.ndarray:
    """``qdd`` (n,) for one state by the other route: ``M`` from the CRBA, ``b = C qd + g - J^T
    f_tool`` from the RNEA, then ``M qdd = tau - b`` solved with the Cholesky factor of ``M``. Agrees
    with :func:`forward_dynamics` to rounding; it exists as an independent check."""
    if not robot.has_inertia:
        raise robot._no_inertia()
    return robot._core.forward_dynamics_crba(q, qd, tau, f_tool)


def inverse_mass_matrix(robot: Any, q: Any) -> np.ndarray:
    """``M(q)^-1`` (n, n) or (N, n, n): :meth:`armlab.Robot.inverse_mass_matrix`."""
    return robot.inverse_mass_matrix(q)


def kinetic_energy(robot: Any, q: Any, qd: Any) -> float | np.ndarray:
    """``1/2 qd^T M qd`` (J): :meth:`armlab.Robot.kinetic_energy`."""
    return robot.kinetic_energy(q, qd)


def potential_energy(robot: Any, q: Any) -> float | np.ndarray:
    """Gravitational potential energy (J): :meth:`armlab.Robot.potential_energy`."""
    return robot.potential_energy(q)


def total_energy(robot: Any, q: Any, qd: Any) -> float | np.ndarray:
    """Kinetic plus potential energy (J): a float, or (N,) for a batch. Constant along a motion with
    ``tau = 0`` and no tool wrench."""
    return robot.kinetic_energy(q, qd) + robot.potential_energy(q)


def mass_matrix_dot(robot: Any, q: Any, qd: Any) -> np.ndarray:
    """``dM/dt`` along the motion ``qd`` at ``q``: (n, n) or (N, n, n). Exact, because the Coriolis
    matrix is Christoffel-consistent: ``Mdot = C + C^T``."""
    c = robot.coriolis(q, qd)
    return c + np.swapaxes(c, -1, -2)


def power(robot: Any, q: Any, qd: Any, tau: Any, f_tool: Any = None) -> float | np.ndarray:
    """Mechanical power into the arm (W): ``qd . tau + v_P . f + w . n`` with ``[v_P; w] = J qd`` the
    tool twist and ``f_tool = [f; n]``; equal to ``d(total_energy)/dt`` along the motion that
    :func:`forward_dynamics` gives. A float, or (N,) for a batch."""
    qd_a = np.asarray(qd, dtype=float)
    p = np.einsum("...i,...i->...", qd_a, np.asarray(tau, dtype=float))
    if f_tool is not None:
        twist = np.einsum("...ij,...j->...i", robot.jacobian(q), qd_a)
        p = p + np.einsum("...i,...i->...", twist, np.asarray(f_tool, dtype=float))
    return float(p) if np.ndim(p) == 0 else p
