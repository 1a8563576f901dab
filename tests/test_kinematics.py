"""Forward kinematics and Jacobians: identities, property tests on random chains, and comparison with
Robotics Toolbox for Python (an independent DH implementation).

Tolerances: 1e-12 absolute against RTB and against plain numpy DH products (both double precision,
different operation order); 1e-7 for central finite differences with step 1e-6 (truncation O(h^2)
~1e-12 times the third derivative plus rounding ~1e-10/h)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import armlab
from armlab.kinematics import pose_error, rotation_log
from helpers.chains import chains

DH_MODELS = [m for m in armlab.bundled_models() if armlab.load(m).dh is not None]


def numpy_fk(robot, q):
    """Independent FK: the plain product of the DH matrices of the table, then the tool."""
    t = np.eye(4)
    for row, qi in zip(robot.dh, q):
        t = t @ row.transform(robot.convention, qi)
    return t @ robot.tool


def fd_jacobian(robot, q, h=1e-6):
    n = robot.n
    j = np.zeros((6, n))
    for i in range(n):
        dq = np.zeros(n)
        dq[i] = h
        tp, tm = robot.fk(q + dq), robot.fk(q - dq)
        j[:3, i] = (tp[:3, 3] - tm[:3, 3]) / (2 * h)
        j[3:, i] = rotation_log(tp[:3, :3] @ tm[:3, :3].T) / (2 * h)
    return j


@st.composite
def dh_chains(draw, max_joints=7):
    """A random kinematic chain (:func:`helpers.chains.chains`) and a configuration q (n,)."""
    robot = draw(chains(max_joints=max_joints))
    return robot, np.array([draw(st.floats(-3.0, 3.0)) for _ in range(robot.n)])


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(dh_chains())
def test_fk_equals_dh_product_on_random_chains(chain):
    robot, q = chain
    np.testing.assert_allclose(robot.fk(q), numpy_fk(robot, q), rtol=0, atol=1e-12)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(dh_chains())
def test_jacobian_equals_finite_differences_on_random_chains(chain):
    robot, q = chain
    np.testing.assert_allclose(robot.jacobian(q), fd_jacobian(robot, q), rtol=0, atol=1e-7)


@settings(max_examples=100, deadline=None)
@given(dh_chains())
def test_tool_jacobian_is_base_jacobian_in_tool_axes(chain):
    robot, q = chain
    r = robot.fk(q)[:3, :3]
    jb = robot.jacobian(q, axes="base")
    jt = robot.jacobian(q, axes="local")
    np.testing.assert_allclose(jt[:3], r.T @ jb[:3], atol=1e-13)
    np.testing.assert_allclose(jt[3:], r.T @ jb[3:], atol=1e-13)


@settings(max_examples=100, deadline=None)
@given(dh_chains(), st.integers(0, 2**32 - 1))
def test_jacobian_dot_equals_finite_difference(chain, seed):
    robot, q = chain
    qd = np.random.default_rng(seed).uniform(-2, 2, robot.n)
    h = 1e-6
    for axes in ("base", "local"):
        jp, jm = robot.jacobian(q + h * qd, axes=axes), robot.jacobian(q - h * qd, axes=axes)
        fd = (jp @ qd - jm @ qd) / (2 * h)
        got = robot.jacobian_dot_qd(q, qd, axes=axes)
        np.testing.assert_allclose(got, fd, rtol=1e-6, atol=1e-6)


@settings(max_examples=50, deadline=None)
@given(dh_chains())
def test_fk_all_is_consistent_with_the_table(chain):
    robot, q = chain
    frames = robot.fk_all(q)
    assert frames.shape == (robot.n + 2, 4, 4)
    np.testing.assert_array_equal(frames[0], np.eye(4))
    t = np.eye(4)
    for i, (row, qi) in enumerate(zip(robot.dh, q)):
        t = t @ row.transform(robot.convention, qi)
        np.testing.assert_allclose(frames[i + 1], t, atol=1e-12)
    np.testing.assert_allclose(frames[-1], robot.fk(q), atol=0)


@pytest.mark.parametrize("name", DH_MODELS)
def test_batches_equal_single_calls(name, rng):
    robot = armlab.load(name)
    for count in (1, 7, 5000):  # 5000 takes the parallel path
        qs = robot.random_q(count, seed=count)
        t = robot.fk(qs)
        j = robot.jacobian(qs)
        a = robot.fk_all(qs)
        assert t.shape == (count, 4, 4) and j.shape == (count, 6, robot.n)
        assert a.shape == (count, robot.n + 2, 4, 4)
        for k in rng.choice(count, size=min(count, 5), replace=False):
            np.testing.assert_array_equal(t[k], robot.fk(qs[k]))
            np.testing.assert_array_equal(j[k], robot.jacobian(qs[k]))
            np.testing.assert_array_equal(a[k], robot.fk_all(qs[k]))
    empty = robot.fk(np.zeros((0, robot.n)))
    assert empty.shape == (0, 4, 4)


def test_inputs_are_not_mutated():
    robot = armlab.load("prrr")
    q = np.array([0.1, 0.2, -0.3, 0.4])
    before = q.copy()
    robot.fk(q), robot.jacobian(q), robot.fk_all(q), robot.jacobian_dot_qd(q, q)
    np.testing.assert_array_equal(q, before)


# ----------------------------------------------------------------------------------------------------
# against Robotics Toolbox for Python


@pytest.mark.parametrize("name", DH_MODELS)
def test_fk_and_jacobian_match_robotics_toolbox(name):
    from oracles.rtb import rtb_robot

    robot = armlab.load(name)
    ref = rtb_robot(robot)
    for q in robot.random_q(200, seed=1):
        np.testing.assert_allclose(robot.fk(q), ref.fkine(q).A, rtol=0, atol=1e-12)
        np.testing.assert_allclose(robot.jacobian(q), ref.jacob0(q), rtol=0, atol=1e-12)
        np.testing.assert_allclose(
            robot.jacobian(q, axes="local"), ref.jacobe(q), rtol=0, atol=1e-12
        )


@settings(max_examples=100, deadline=None)
@given(dh_chains())
def test_random_chains_match_robotics_toolbox(chain):
    from oracles.rtb import rtb_robot

    robot, q = chain
    ref = rtb_robot(robot)
    np.testing.assert_allclose(robot.fk(q), ref.fkine(q).A, rtol=0, atol=1e-12)
    np.testing.assert_allclose(robot.jacobian(q), ref.jacob0(q), rtol=0, atol=1e-12)


# ----------------------------------------------------------------------------------------------------
# the PRRR arm


def test_prrr_frames_match_the_design_description():
    robot = armlab.load("prrr")
    frames = robot.fk_all([0.0, 0.0, 0.0, 0.0])
    # At theta3 = 0 the forearm hangs straight down from the theta3 axis (l3 = 0.5 m out).
    np.testing.assert_allclose(frames[3][:3, 3], [0.5, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(frames[4][:3, 3], [0.5, 0.0, -0.5], atol=1e-15)
    np.testing.assert_allclose(frames[4][:3, 2], [0.0, 0.0, -1.0], atol=1e-15)
    np.testing.assert_allclose(frames[5][:3, 3], [0.8, 0.0, -1.0], atol=1e-15)
    # The tool hangs 1.0 m below frame 1, at floor level when d1 = 0 (frame 0 is 1.0 m above floor).
    np.testing.assert_allclose(robot.world_pose([0, 0, 0, 0])[2, 3], 0.0, atol=1e-15)


def test_prrr_manipulability_and_singularity():
    robot = armlab.load("prrr")
    q = np.array([0.3, 0.2, -0.8, 0.5])
    s = armlab.kinematics.singular_values(robot, q)
    j = robot.jacobian(q)
    assert math.isclose(robot.manipulability(q), math.sqrt(np.linalg.det(j.T @ j)), rel_tol=1e-12)
    assert s.shape == (4,)
    # theta3 = 0 with theta4 = 0: the forearm and tool offset lie in the arm plane; the four columns
    # stay independent (no singularity), but the position-only Jacobian loses rank when the
    # tool point sits on the theta2 axis, which this design cannot reach; check the measure is positive.
    assert robot.manipulability(q, axes="trans") > 0
    batch = robot.manipulability(robot.random_q(10, seed=2))
    assert batch.shape == (10,)


def test_pose_error_of_identical_poses_is_zero():
    robot = armlab.load("prrr")
    t = robot.fk([0.1, 0.2, -0.3, 0.4])
    np.testing.assert_allclose(pose_error(t, t), np.zeros(6), atol=1e-15)


# ----------------------------------------------------------------------------------------------------
# bad input


@pytest.mark.parametrize(
    "q, message",
    [
        ([0.0, 0.0, 0.0], "expected 4 joint values, got 3"),
        (np.zeros((2, 3)), "expected shape (N, 4)"),
        (np.zeros((2, 2, 4)), "expected shape (4,) or (N, 4)"),
        ([0.0, math.nan, 0.0, 0.0], "q[1] is NaN"),
        ([0.0, 0.0, math.inf, 0.0], "q[2] is inf"),
        (["a", "b", "c", "d"], "expected real numbers"),
        ([1 + 2j, 0, 0, 0], "expected real numbers"),
        ([[0, 1], [2]], "expected an array of real numbers"),
    ],
)
def test_bad_q_gives_a_clear_shape_error(q, message):
    robot = armlab.load("prrr")
    for f in (robot.fk, robot.jacobian, robot.fk_all):
        with pytest.raises(armlab.ShapeError) as e:
            f(q)
        assert message in str(e.value)
        assert isinstance(e.value, ValueError)


def test_batch_nan_names_row_and_column():
    robot = armlab.load("prrr")
    q = np.zeros((5, 4))
    q[3, 2] = math.nan
    with pytest.raises(armlab.ShapeError, match=r"q\[3\]\[2\] is NaN"):
        robot.fk(q)


def test_ints_and_non_contiguous_arrays_are_accepted():
    robot = armlab.load("prrr")
    qf = np.array([0.0, 1.0, -1.0, 2.0])
    np.testing.assert_array_equal(robot.fk([0, 1, -1, 2]), robot.fk(qf))
    wide = np.zeros((4, 2))
    wide[:, 0] = qf
    np.testing.assert_array_equal(robot.fk(wide[:, 0]), robot.fk(qf))
    batch = np.tile(qf, (3, 2))[:, ::2]  # non-contiguous rows
    np.testing.assert_array_equal(robot.fk(batch)[1], robot.fk(batch[1]))
    np.testing.assert_array_equal(
        robot.fk(qf.astype(np.float32)), robot.fk(qf.astype(np.float32).astype(float))
    )


def test_singular_values_of_any_frame_in_either_axes_are_the_same():
    """The singular values of a frame's Jacobian do not depend on the axes it is written in (a
    rotation of its linear and of its angular rows): one value for "base" and "local"."""
    robot = armlab.load("prrr")
    q = robot.pose("home")
    for frame in (None, "tool", "forearm"):
        s = armlab.kinematics.singular_values(robot, q, frame=frame)
        for axes in ("base", "local"):
            want = np.linalg.svd(robot.jacobian(q, frame, axes), compute_uv=False)
            np.testing.assert_allclose(s, want, rtol=0, atol=1e-12)
    with pytest.raises(armlab.ArgumentError, match='no frame named "world"'):
        armlab.kinematics.singular_values(robot, q, frame="world")


def test_jacobian_frames_and_axes_are_checked():
    """frame: a name of robot.frames, its index or None; axes: "base" or "local" only (a "world"
    Jacobian would have to include robot.base, which the compiled model does not hold)."""
    robot = armlab.load("prrr")
    z = [0, 0, 0, 0]
    for frame in ("world", "0", "body", "end", "wrist"):
        with pytest.raises(armlab.ArgumentError, match="no frame named .*; the model's frames are"):
            robot.jacobian(z, frame=frame)
        with pytest.raises(armlab.ArgumentError, match="no frame named"):
            robot.jacobian_dot_qd(z, z, frame=frame)
        with pytest.raises(armlab.ArgumentError, match="no frame named"):
            robot.fk(z, frame=frame)
    for axes in ("world", "tool", "body"):
        with pytest.raises(armlab.ArgumentError, match='axes: expected "base" .* or "local"'):
            robot.jacobian(z, axes=axes)
        with pytest.raises(armlab.ArgumentError, match='axes: expected "base" .* or "local"'):
            robot.jacobian_dot_qd(z, z, axes=axes)
    for bad in (99, -1, True, 1.5):
        with pytest.raises(armlab.ArgumentError, match="frame"):
            robot.fk(z, frame=bad)
    # the base frame does not move; the tool frame is the default; every frame by name or index
    np.testing.assert_array_equal(robot.jacobian(z, "base"), np.zeros((6, 4)))
    np.testing.assert_array_equal(robot.jacobian(z, "tool"), robot.jacobian(z))
    for k, name in enumerate(robot.frames):
        np.testing.assert_array_equal(robot.fk(z, name), robot.fk_all(z)[k])
        np.testing.assert_array_equal(robot.fk(z, k), robot.fk_all(z)[k])


def test_check_limits_reports_joint_and_amount():
    robot = armlab.load("prrr")
    assert robot.check_limits(robot.pose("home")) == []
    msgs = robot.check_limits([0.7, 0.0, 0.0, 0.0])
    assert len(msgs) == 1 and "joint 1 (d1)" in msgs[0] and "by 0.1 m" in msgs[0]
    msgs = robot.check_limits([0.3, 0.0, math.radians(20), 0.0])
    assert "theta3" in msgs[0] and "above its upper limit" in msgs[0]
    with pytest.raises(armlab.LimitError):
        robot.require_within_limits([-0.1, 0.0, 0.0, 0.0])
    # FK still computes outside the limits
    assert robot.fk([0.7, 0.0, 0.0, 0.0]).shape == (4, 4)
    assert list(robot.within_limits(np.array([[0.3, 0, 0, 0], [0.7, 0, 0, 0]]))) == [True, False]


@pytest.mark.parametrize("tol", [float("nan"), -1e-3, "a", None, float("inf")])
def test_a_limit_tolerance_that_is_not_a_number_above_zero_is_refused(tol):
    """A NaN tolerance would make every comparison False and switch the checks off."""
    robot = armlab.load("prrr")
    for check in (robot.check_limits, robot.within_limits, robot.require_within_limits):
        with pytest.raises(armlab.ArgumentError, match="tol: expected a"):
            check([0.7, 0.0, 0.0, 0.0], tol=tol)


def test_random_q_counts_and_extreme_limits():
    robot = armlab.Robot.from_dh(
        [dict(type="prismatic"), dict(type="revolute")],
        limits=[[-1e308, 1e308], [-0.5, 0.5]],
    )
    qs = robot.random_q(1000, seed=1)
    assert np.isfinite(qs).all() and (np.abs(qs[:, 1]) <= 0.5).all()
    assert qs[:, 0].min() < -1e306 and qs[:, 0].max() > 1e306  # spread over the whole range
    assert robot.random_q(np.int64(3), seed=np.int64(2)).shape == (3, 2)
    for bad in ("a", -1, 2.5, True):
        with pytest.raises(armlab.ArgumentError, match="count: expected an integer >= 0"):
            robot.random_q(bad)
    with pytest.raises(armlab.ArgumentError, match="seed: expected an integer >= 0"):
        robot.random_q(2, seed="a")
