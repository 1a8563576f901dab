"""Identities of the dynamics on random trees, from Python (Hypothesis draws the trees).

Random fixed-base trees (``tests/helpers/trees.py``: branching at several depths, fixed joints
mid-tree, axes off z and negative, prismatic branches, mimic couplings) are written as URDF and
loaded by armlab; on each, the algorithms are checked against each other:

- CRBA against RNEA columns: ``M e_k = rnea(q, 0, e_k) - rnea(q, 0, 0)`` (1e-10 relative);
- ABA inverts RNEA: ``forward_dynamics(q, qd, rnea(q, qd, qdd)) = qdd`` (1e-9 relative);
- ``C qd + g = bias = rnea(q, qd, 0)`` (1e-10);
- ``Mdot - 2C`` skew, ``Mdot`` by a central difference along ``qd`` (step 1e-6; 1e-6 relative);
- the energy rate equals the joint power, ``dE/dt = qd . tau`` along the forward dynamics (central
  difference in time, step 1e-6; 1e-6 relative);
- the Jacobian of every frame against central differences of its FK (1e-6).

The comparisons with Pinocchio and MuJoCo on the same trees are in ``test_tree_oracles.py``.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import armlab
from armlab.kinematics import rotation_log
from helpers.dynamics import total_energy
from helpers.trees import random_state, random_tree, to_urdf

TREES = settings(max_examples=25, deadline=None)


def _robot(seed: int, mimic: int) -> tuple[armlab.Robot, object]:
    tree = random_tree(seed, moving=(3, 7), mimic=mimic)
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "tree.urdf"
        path.write_text(to_urdf(tree), encoding="utf-8")
        robot = armlab.load(path)
    return robot, tree


def _close(a, b, rel):
    a, b = np.asarray(a), np.asarray(b)
    scale = max(1.0, float(np.abs(b).max(initial=0.0)))
    np.testing.assert_allclose(a, b, rtol=0, atol=rel * scale)


@TREES
@given(st.integers(0, 2**31 - 1), st.integers(0, 2))
def test_crba_aba_bias_and_rnea_agree(seed, mimic):
    robot, tree = _robot(seed, mimic)
    q, qd, qdd, _ = random_state(tree, np.random.default_rng(seed))
    n, z = robot.n, np.zeros(robot.n)
    m = robot.mass_matrix(q)
    g0 = robot.rnea(q, z, z)
    cols = np.array([robot.rnea(q, z, e) - g0 for e in np.eye(n)]).T
    _close(m, cols, 1e-10)
    _close(m, m.T, 1e-14)
    tau = robot.rnea(q, qd, qdd)
    _close(robot.forward_dynamics(q, qd, tau), qdd, 1e-9)
    _close(robot.coriolis(q, qd) @ qd + robot.gravity(q), robot.bias(q, qd), 1e-10)
    _close(robot.bias(q, qd), robot.rnea(q, qd, z), 1e-10)


@TREES
@given(st.integers(0, 2**31 - 1), st.integers(0, 2))
def test_mdot_minus_2c_is_skew_and_power_balances(seed, mimic):
    robot, tree = _robot(seed, mimic)
    q, qd, _, tau = random_state(tree, np.random.default_rng(seed))
    h = 1e-6
    mdot = (robot.mass_matrix(q + h * qd) - robot.mass_matrix(q - h * qd)) / (2 * h)
    s = mdot - 2 * robot.coriolis(q, qd)
    _close(s + s.T, np.zeros_like(s), 1e-6 * max(1.0, float(np.abs(mdot).max())))
    # dE/dt along the forward dynamics (a central difference of a second-order Taylor step)
    qdd = robot.forward_dynamics(q, qd, tau)

    def state(t):
        return q + qd * t + 0.5 * qdd * t * t, qd + qdd * t

    e_rate = (total_energy(robot, *state(h)) - total_energy(robot, *state(-h))) / (2 * h)
    power = float(qd @ tau)
    np.testing.assert_allclose(e_rate, power, rtol=1e-6, atol=1e-6)


@TREES
@given(st.integers(0, 2**31 - 1), st.integers(0, 2))
def test_jacobian_of_every_frame_matches_finite_differences(seed, mimic):
    robot, tree = _robot(seed, mimic)
    q = random_state(tree, np.random.default_rng(seed))[0]
    h = 1e-6
    for frame in robot.frames:
        j = robot.jacobian(q, frame)
        fd = np.zeros_like(j)
        for k in range(robot.n):
            dq = np.zeros(robot.n)
            dq[k] = h
            tp, tm = robot.fk(q + dq, frame), robot.fk(q - dq, frame)
            fd[:3, k] = (tp[:3, 3] - tm[:3, 3]) / (2 * h)
            fd[3:, k] = rotation_log(tp[:3, :3] @ tm[:3, :3].T) / (2 * h)
        np.testing.assert_allclose(j, fd, rtol=0, atol=1e-6, err_msg=frame)
