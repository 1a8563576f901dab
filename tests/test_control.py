"""Controllers and gain design (armlab.sim.control): the gains each design gives against their
defining formulas, what the closed loop does with them, and the laws written in Python.

Tolerances: gain formulas 1e-12 relative; simulated steady states as stated at each assertion.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import armlab


@pytest.fixture(scope="module")
def prrr():
    return armlab.load("prrr")


def test_computed_torque_gains_from_bandwidth():
    c = armlab.ComputedTorque.from_bandwidth([10.0, 20.0], [1.0, 0.5])
    np.testing.assert_allclose(c.kp, [100.0, 400.0], rtol=1e-15)
    np.testing.assert_allclose(c.kd, [20.0, 20.0], rtol=1e-15)


@settings(max_examples=20, deadline=None)
@given(wn=st.floats(1.0, 50.0), zeta=st.floats(0.2, 2.0), seed=st.integers(0, 2**16))
def test_designed_pd_gains_meet_the_spec_at_every_sampled_pose(prrr, wn, zeta, seed):
    """kp = m_max wn^2 and kd = 2 zeta wn m_max with m_max the largest M_ii over the samples, so at
    any sampled pose (smaller M_ii) the decoupled joint has at least wn and at least zeta."""
    design = armlab.design_pd_gains(prrr, wn, zeta, samples=200, seed=seed)
    qs = prrr.random_q(200, seed=seed)
    diag = np.diagonal(prrr.mass_matrix(qs), axis1=1, axis2=2)
    np.testing.assert_allclose(design["m_max"], diag.max(axis=0), rtol=1e-12)
    np.testing.assert_allclose(design["m_min"], diag.min(axis=0), rtol=1e-12)
    np.testing.assert_allclose(design["kp"], diag.max(axis=0) * wn**2, rtol=1e-12)
    np.testing.assert_allclose(design["kd"], 2 * zeta * wn * diag.max(axis=0), rtol=1e-12)
    for q in qs[:20]:
        r = armlab.damping_ratios(prrr, design["kp"], design["kd"], q)
        assert (r["wn"] >= wn * (1 - 1e-12)).all() and (r["zeta"] >= zeta * (1 - 1e-12)).all()
        m = np.diag(prrr.mass_matrix(q))
        np.testing.assert_allclose(r["inertia"], m, rtol=1e-15)
        np.testing.assert_allclose(r["zeta"], design["kd"] / (2 * np.sqrt(design["kp"] * m)))


def test_pd_leaves_the_gravity_offset_and_pid_removes_it(prrr):
    """At rest under PD alone, kp e = g(q): the error is g(q) / kp (the d1 sag of the report's
    experiment); an integral term drives it to zero."""
    q0 = prrr.pose("home")
    kp, kd = prrr.gains["pd"]["kp"], prrr.gains["pd"]["kd"]
    goal = q0 + np.array([0.05, 0.0, 0.0, 0.0])
    pd = armlab.simulate(
        prrr, armlab.PD(kp, kd), armlab.Step(goal), q0=q0, duration=20.0, effort_limits=False
    )
    offset = prrr.gravity(pd.q[-1]) / kp  # independent of the simulation: the static balance
    np.testing.assert_allclose(goal - pd.q[-1], offset, rtol=1e-3, atol=1e-7)
    assert offset[0] > 1e-3  # the column sags by millimetres
    pid = armlab.simulate(
        prrr,
        armlab.PID(kp, kp * 2.0, kd),
        armlab.Step(goal),
        q0=q0,
        duration=20.0,
        effort_limits=False,
    )
    assert abs(goal[0] - pid.q[-1, 0]) < 1e-2 * offset[0]


def test_gravity_compensation_and_computed_torque_track_without_offset(prrr):
    q0 = prrr.pose("home")
    goal = q0 + np.array([0.05, 0.3, -0.4, 0.3])
    ref = armlab.Quintic(q0, goal, t0=0.0, t1=1.5)
    # The report's gains: theta3 is overdamped (time constant kd/kp = 0.85 s), theta2 lightly damped;
    # after 15 s both have settled, and with gravity compensated nothing is left.
    pdg = armlab.simulate(
        prrr,
        armlab.PDGravity(prrr.gains["pd"]["kp"], prrr.gains["pd"]["kd"]),
        ref,
        q0=q0,
        duration=15.0,
        effort_limits=False,
    )
    assert np.abs(pdg.q[-1] - goal).max() < 1e-6
    ct = armlab.simulate(
        prrr,
        armlab.ComputedTorque.from_bandwidth(30.0, 1.0),
        ref,
        q0=q0,
        duration=2.0,
        effort_limits=False,
    )
    # With an exact model the error obeys e'' + kd e' + kp e = 0 from e(0) = 0: it stays ~0.
    # (the efforts are held over each 1 ms step while the reference moves: an error of order dt^2 times
    # the reference jerk remains)
    assert np.abs(ct.q - ct.q_ref).max() < 2e-5


def test_python_controller_matches_the_builtin_pd(prrr):
    kp, kd = prrr.gains["pd"]["kp"], prrr.gains["pd"]["kd"]
    q0 = prrr.pose("home")
    goal = q0 + 0.05

    def law(t, q, qd, q_ref, qd_ref):
        return kp * (q_ref - q) + kd * (qd_ref - qd)

    a = armlab.simulate(prrr, armlab.PythonController(law), armlab.Step(goal), q0=q0, duration=0.2)
    b = armlab.simulate(prrr, armlab.PD(kp, kd), armlab.Step(goal), q0=q0, duration=0.2)
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-12)
    with pytest.raises(armlab.ArgumentError, match="python controller"):
        armlab.simulate(
            prrr,
            armlab.PythonController(lambda *a: [0.0]),
            armlab.Step(goal),
            q0=q0,
            duration=0.01,
        )


def _run_law(robot, law, q0, duration=0.01):
    return armlab.simulate(
        robot, armlab.PythonController(law), armlab.Step(q0), q0=q0, duration=duration
    )


def test_python_controller_arguments_and_results(prrr):
    """The state arrays a controller gets stay its own when it keeps them (they come from a reused
    pool otherwise), and its efforts may be any sequence of n numbers, nothing else."""
    q0 = prrr.pose("home")
    kept = []

    def law(t, q, qd, q_ref, qd_ref):
        kept.append((q, q.copy()))
        return [0.5] * prrr.n  # a list, not an array

    traj = _run_law(prrr, law, q0, duration=0.05)
    assert len(kept) == 50 and len({id(q) for q, _ in kept}) == 50
    for q, copy in kept:
        np.testing.assert_array_equal(q, copy)
    np.testing.assert_array_equal(kept[10][1], traj.q[10])
    for bad in (np.zeros(prrr.n + 1), np.zeros((1, prrr.n)), "tau"):
        with pytest.raises(armlab.ArgumentError, match="expected 4 efforts"):
            _run_law(prrr, lambda *a, bad=bad: bad, q0)
    ints = _run_law(prrr, lambda *a: np.zeros(prrr.n, dtype=np.int64), q0)
    floats = _run_law(prrr, lambda *a: np.zeros(prrr.n), q0)
    np.testing.assert_array_equal(ints.q, floats.q)


@pytest.mark.parametrize(
    "controller, message",
    [
        (armlab.PD([1.0, 2.0], [1.0, 1.0, 1.0, 1.0]), "kp: expected 4 gains"),
        (armlab.PD(-1.0, 1.0), "kp: expected finite gains >= 0"),
        (armlab.PD(1.0, 1.0, derivative="forward"), "derivative: expected one of"),
        (armlab.PID(1.0, 1.0, 1.0, integral_limit=0.0), "integral_limit"),
        (armlab.TaskSpacePD([1.0, 1.0], 1.0), "kp: expected 3 gains"),
        (armlab.PythonController("not callable"), "law: expected a callable"),
    ],
)
def test_bad_gains_name_the_argument(prrr, controller, message):
    with pytest.raises(armlab.ArmlabError, match=message):
        controller.spec(prrr)
