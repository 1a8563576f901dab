"""Quantities derived from a robot's dynamics by the tests themselves (not part of armlab's API)."""

from __future__ import annotations

import numpy as np


def total_energy(robot, q, qd):
    """Kinetic plus potential energy (J): a float, or (N,) for a batch. Constant along a motion with
    ``tau = 0`` and no tool wrench."""
    return robot.kinetic_energy(q, qd) + robot.potential_energy(q)


def power(robot, q, qd, tau, f_tool=None):
    """Mechanical power into the arm (W): ``qd . tau + v_P . f + w . n`` with ``[v_P; w] = J qd`` the
    tool twist and ``f_tool = [f; n]``; equal to ``d(total_energy)/dt`` along the motion that
    ``robot.forward_dynamics`` gives. A float."""
    qd = np.asarray(qd, dtype=float)
    p = float(qd @ np.asarray(tau, dtype=float))
    if f_tool is not None:
        p += float((robot.jacobian(q) @ qd) @ np.asarray(f_tool, dtype=float))
    return p
