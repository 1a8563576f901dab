"""Inverse kinematics: round trips on every bundled arm, branch sets against independent closed forms
and brute-force searches, unreachable targets, joint limits, Robotics Toolbox for Python's ikine_LM,
property tests on random chains, bad input, the report's worked example and the CLI.

Tolerances: the solvers' default 1e-9 m / 1e-9 rad decides success; round trips are checked against
forward kinematics to the same tolerance (the closed form reaches ~1e-15, LM ~1e-12 or better
when it stops). Two solutions are the same when they agree to 1e-6 (m, rad)."""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

import armlab
from armlab.cli import app
from armlab.kinematics import rotation_log
from helpers.chains import FIXED_LIMITS, MOSTLY_REVOLUTE, chains

TOL = 1e-9
SAME = 1e-6
REPORT_R = np.array([[0.0, 0.0, -1.0], [0.0, -1.0, 0.0], [-1.0, 0.0, 0.0]])
REPORT_P = np.array([0.3, 0.1, 0.2])


def report_target() -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = REPORT_R
    t[:3, 3] = REPORT_P
    return t


def pose_errors(robot, q, T):
    """Position (m) and orientation (rad) error of fk(q) against T; q (n,) or (N, n)."""
    tq = robot.fk(q)
    tq, T = np.atleast_3d(tq).reshape(-1, 4, 4), np.asarray(T).reshape(-1, 4, 4)
    dp = np.linalg.norm(tq[:, :3, 3] - T[:, :3, 3], axis=1)
    dr = np.array([np.linalg.norm(rotation_log(b[:3, :3] @ a[:3, :3].T)) for a, b in zip(tq, T)])
    return dp, dr


def contains(rows, q, tol=SAME) -> bool:
    rows = np.asarray(rows).reshape(-1, len(q))
    return bool(np.any(np.all(np.abs(rows - q) <= tol, axis=1)))


def same_set(a, b, tol=SAME) -> bool:
    return all(contains(b, x, tol) for x in a) and all(contains(a, y, tol) for y in b)


@pytest.fixture(scope="module")
def prrr():
    return armlab.load("prrr")


# ----------------------------------------------------------------------------------------------------
# round trips on every bundled arm


@pytest.mark.parametrize("name", armlab.bundled_models())
def test_round_trips_on_thousands_of_targets(name):
    robot = armlab.load(name)
    qs = robot.random_q(3000, seed=7)
    T = robot.fk(qs)
    res = robot.ik(T, solutions=True) if robot.ik_family else robot.ik(T)
    assert res.q.shape == qs.shape
    assert res.success.all(), f"{(~res.success).sum()} of {len(qs)} failed"
    dp, dr = pose_errors(robot, res.q, T)
    assert dp.max() <= TOL and dr.max() <= TOL
    assert robot.within_limits(res.q).all()
    if robot.ik_family:
        # The closed form returns every branch: the configuration a target was made from is always
        # one of its solutions, and every solution reproduces the target.
        assert res.solutions.shape == (len(qs), 8, robot.n)
        for k in range(len(qs)):
            sols = res.solutions[k][~np.isnan(res.solutions[k, :, 0])]
            assert len(sols) == res.count[k]
            assert contains(sols, qs[k]), (qs[k], sols)
        flat = res.solutions.reshape(-1, robot.n)
        flat = flat[~np.isnan(flat[:, 0])]
        dp, dr = pose_errors(robot, flat, np.repeat(T, res.count, axis=0))
        assert dp.max() <= TOL and dr.max() <= TOL


def test_single_solves_equal_the_batch(prrr):
    qs = prrr.random_q(300, seed=3)
    T = prrr.fk(qs)
    T[::3, 0, 3] += 0.01  # a third are unreachable
    batch = prrr.ik(T)
    for k in range(len(qs)):
        one = prrr.ik(T[k])
        assert one.success == batch.success[k]
        np.testing.assert_array_equal(one.q, batch.q[k])
        assert one.position_error == batch.position_error[k]
        assert len(one.solutions) == batch.count[k]
        assert batch.status[k] == (0 if one.success else 1 if k % 3 == 0 else 2)


def test_numeric_batch_equals_single_solves_and_is_deterministic():
    robot = armlab.load("puma560")
    T = robot.fk(robot.random_q(50, seed=2))
    a = robot.ik_numeric(T, seed=5)
    b = robot.ik_numeric(T, seed=5)
    np.testing.assert_array_equal(a.q, b.q)
    for k in (0, 13, 49):
        one = robot.ik_numeric(T[k], seed=5 + k)
        np.testing.assert_array_equal(one.q, a.q[k])
        assert one.success == a.success[k]


# ----------------------------------------------------------------------------------------------------
# branch sets against independent solutions


def test_prrr_branches_match_a_brute_force_search(prrr):
    # Numeric LM from 300 random starts finds no solution outside the closed form's set.
    for k, q in enumerate(prrr.random_q(15, seed=11)):
        T = prrr.fk(q)
        exact = prrr.ik(T)
        brute = prrr.ik_numeric(T, all_solutions=True, attempts=300, seed=k)
        assert brute.success and exact.success
        assert same_set(brute.solutions, exact.solutions), (brute.solutions, exact.solutions)


def _prrr_without_roll(theta4: float) -> armlab.Robot:
    """The PRRR arm with theta4 frozen into the tool: a 3-joint arm solved numerically."""
    full = armlab.load("prrr")
    rows = full.dh[:3]
    row4 = full.dh[3]
    tool = row4.transform("modified", theta4) @ full.tool
    return armlab.Robot.from_dh(
        rows, "modified", limits=full.limits[:3], tool=tool, name="prrr-frozen-roll"
    )


def test_prrr_position_branches_match_a_brute_force_search(prrr):
    for k, q in enumerate(prrr.random_q(12, seed=5)):
        p = prrr.fk(q)[:3, 3]
        exact = prrr.ik_position(p, theta4=q[3])
        assert exact.success and contains(exact.solutions, q)
        assert len(exact.solutions) <= 4
        frozen = _prrr_without_roll(q[3])
        t = np.eye(4)
        t[:3, 3] = p
        brute = frozen.ik_numeric(t, task="position", all_solutions=True, attempts=400, seed=k)
        assert same_set(brute.solutions, exact.solutions[:, :3]), (brute.solutions, exact.solutions)


def test_prrr_position_with_tilt_or_theta3(prrr):
    for q in prrr.random_q(200, seed=8):
        p = prrr.fk(q)[:3, 3]
        for res in (prrr.ik_position(p, theta3=q[2]), prrr.ik_position(p, tilt=abs(q[2]))):
            assert res.success, res.reason
            assert contains(res.solutions, q)
            assert res.axes == ("x", "y", "z")
            for s in res.solutions:
                assert np.linalg.norm(prrr.fk(s)[:3, 3] - p) <= TOL
                assert prrr.within_limits(s)


def _puma_closed_form(robot, T):
    """Every PUMA 560 solution within the limits: RTB's closed form (ikine_a, 8 configurations),
    closed under the wrist flip (q4 + pi, -q5, q6 + pi) and whole turns, checked by FK."""
    import roboticstoolbox as rtb
    from spatialmath import SE3

    puma = rtb.models.DH.Puma560()
    tw = SE3(robot.base @ T, check=False)
    cands = []
    for config in ("lun", "lfn", "lfd", "run", "rfn", "rfd", "lud", "rud"):
        s = puma.ikine_a(tw, config=config)
        if s.success:
            q = np.array(s.q)
            flip = q + np.array([0, 0, 0, math.pi, -2 * q[4], math.pi])
            cands += [q, flip]
    out = []
    for q in cands:
        choices = [[]]
        for v, (lo, hi) in zip(q, robot.limits):
            vals = [v + 2 * math.pi * k for k in range(-3, 4)]
            vals = [x for x in vals if lo - 1e-9 <= x <= hi + 1e-9]
            choices = [c + [x] for c in choices for x in vals]
        for c in choices:
            c = np.clip(np.array(c), robot.limits[:, 0], robot.limits[:, 1])
            dp, dr = pose_errors(robot, c, T)
            if dp[0] <= 1e-9 and dr[0] <= 1e-9 and not contains(out, c):
                out.append(c)
    return out


def test_puma_numeric_finds_every_closed_form_branch():
    robot = armlab.load("puma560")
    total = 0
    for k, q in enumerate(robot.random_q(30, seed=3)):
        T = robot.fk(q)
        expected = _puma_closed_form(robot, T)
        assert contains(expected, q)
        found = robot.ik_numeric(T, all_solutions=True, attempts=1000, seed=k).solutions
        assert same_set(found, expected), (k, len(found), len(expected))
        total += len(expected)
    assert total > 100


def test_planar_and_scara_elbow_branches():
    # planar 2R, position task: theta2 = +-acos((x^2 + y^2 - 2) / 2) (Spong et al. 2006, eq. 3.32),
    # both elbows found (a full pose would fix theta1 + theta2 and keep one).
    arm = armlab.load("planar2r")
    for k, q in enumerate(arm.random_q(20, seed=4)):
        T = arm.fk(q)
        x, y = T[0, 3], T[1, 3]
        c2 = (x * x + y * y - 2.0) / 2.0
        expected = []
        for s in (1, -1):
            t2 = s * math.acos(np.clip(c2, -1, 1))
            t1 = math.atan2(y, x) - math.atan2(math.sin(t2), 1 + math.cos(t2))
            cand = np.array([math.remainder(t1, 2 * math.pi), t2])
            if arm.within_limits(cand) and not contains(expected, cand):
                expected.append(cand)
        found = arm.ik_numeric(T, "position", all_solutions=True, attempts=60, seed=k).solutions
        assert same_set(found, expected), (found, expected)
    # SCARA (Cobra 600): the elbow branches of the planar pair, filtered by its limits.
    scara = armlab.load("scara")
    for k, q in enumerate(scara.random_q(20, seed=4)):
        T = scara.fk(q)
        res = scara.ik_numeric(T, all_solutions=True, attempts=200, seed=k)
        assert contains(res.solutions, q)
        mirror = q.copy()
        a1, a2 = 0.325, 0.275
        x, y = T[0, 3], T[1, 3]
        mirror[1] = -q[1]
        mirror[0] = math.atan2(y, x) - math.atan2(
            a2 * math.sin(mirror[1]), a1 + a2 * math.cos(mirror[1])
        )
        # theta4 absorbs the change of theta1 + theta2 (alpha_2 = 180 deg flips its sign).
        mirror[3] = q[3] + (mirror[0] + mirror[1]) - (q[0] + q[1])
        mirror[3] = math.remainder(mirror[3], 2 * math.pi)
        expected = [q] + (
            [mirror]
            if scara.within_limits(mirror) and pose_errors(scara, mirror, T)[0][0] < 1e-9
            else []
        )
        for e in expected:
            assert contains(res.solutions, e, 1e-5)


# ----------------------------------------------------------------------------------------------------
# unreachable targets, limits


def test_unreachable_poses_never_succeed(prrr, rng):
    qs = prrr.random_q(2000, seed=9)
    T = prrr.fk(qs)
    # Moving a pose horizontally (orientation kept) leaves the arm's 4-dimensional set of poses.
    shift = rng.uniform(-0.2, 0.2, size=(len(qs), 2))
    shift[np.linalg.norm(shift, axis=1) < 1e-3] = 0.05
    T[:, :2, 3] += shift
    res = prrr.ik(T)
    assert not res.success.any()
    assert (res.status == 1).all()
    assert prrr.within_limits(res.q).all()
    # Generic 6-D poses (random rotation and position) are unreachable almost surely.
    g = np.zeros((500, 4, 4))
    for k in range(len(g)):
        a, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        g[k, :3, :3] = a * np.sign(np.linalg.det(a))
        g[k, :3, 3] = rng.uniform(-1.5, 1.5, 3)
        g[k, 3, 3] = 1.0
    assert not prrr.ik(g).success.any()
    # The numeric solver never claims them either.
    num = prrr.ik_numeric(T[:40], attempts=20)
    assert not num.success.any()
    one = prrr.ik(T[0])
    assert "unreachable" in one.reason and "4-dimensional" in one.reason


def test_unreachable_by_distance_numeric():
    robot = armlab.load("puma560")
    t = np.eye(4)
    t[:3, 3] = [3.0, 0.0, 0.0]  # 3 m away: beyond the 0.9 m reach
    res = robot.ik(t, attempts=10)
    assert not res.success and "not converged" in res.reason
    assert robot.within_limits(res.q)
    pos = robot.ik_numeric(t, task="position", attempts=10)
    assert not pos.success and pos.position_error > 2.0


def test_reachable_but_outside_the_limits(prrr):
    q = np.array([0.3, 0.5, math.radians(60), 0.2])  # theta3 above its 15 deg limit
    res = prrr.ik(prrr.fk(q))
    assert not res.success
    assert "limit" in res.reason and "theta3" in res.reason
    assert any(c.exact and not c.within_limits for c in res.candidates)
    assert prrr.within_limits(res.q)
    assert prrr.ik(prrr.fk(q[None])).status[0] == 2


def test_prismatic_values_are_never_wrapped_and_revolute_values_are_wrapped_into_limits():
    base = armlab.load("prrr")
    limits = base.limits.copy()
    limits[0] = [0.0, 10.0]  # a long column: d1 = 7 m is not an angle
    limits[1] = [0.0, 2 * math.pi]  # theta2 only in [0, 2 pi]
    robot = armlab.Robot.from_dh(base.dh, "modified", limits=limits, tool=base.tool)
    q = np.array([7.0, 5.0, -0.5, 0.3])
    for res in (robot.ik(robot.fk(q)), robot.ik_numeric(robot.fk(q), q0=[6.5, -1.0, -0.4, 0.2])):
        assert res.success, res.reason
        np.testing.assert_allclose(res.q, q, atol=1e-8)


def test_numeric_and_closed_form_agree_on_prrr(prrr):
    qs = prrr.random_q(400, seed=21)
    T = prrr.fk(qs)
    num = prrr.ik_numeric(T)
    assert num.success.all()
    exact = prrr.ik(T, solutions=True)
    for k in range(len(qs)):
        assert contains(exact.solutions[k][: exact.count[k]], num.q[k])


@pytest.mark.parametrize("damping", ["chan", "sugihara", "wampler"])
def test_damping_schemes_converge(damping):
    robot = armlab.load("puma560")
    T = robot.fk(robot.random_q(200, seed=6))
    res = robot.ik_numeric(T, damping=damping)
    assert res.success.mean() >= 0.99
    dp, dr = pose_errors(robot, res.q[res.success], T[res.success])
    assert dp.max() <= TOL and dr.max() <= TOL


def test_named_tasks(prrr):
    q = np.array([0.3, 0.5, -0.7, 0.2])
    T = prrr.fk(q)
    pos = prrr.ik_numeric(T, task="position")
    assert pos.success and pos.axes == ("x", "y", "z")
    assert np.linalg.norm(prrr.fk(pos.q)[:3, 3] - T[:3, 3]) <= TOL
    axis = prrr.ik_numeric(T, task="position+axis")
    assert axis.success and axis.axes == ("x", "y", "z", "axis_x", "axis_y", "axis_z")
    assert np.linalg.norm(prrr.fk(axis.q)[:3, 2] - T[:3, 2]) <= 1e-8
    sub = prrr.ik_numeric(T, task={"x": 1, "y": 1, "z": 1, "rz": 0.5})
    assert sub.success and sub.axes == ("x", "y", "z", "rz")
    w = prrr.ik_numeric(T, task=[1, 1, 1, 0, 0, 0], weights=[2, 2, 2, 1, 1, 1])
    assert w.success and w.axes == ("x", "y", "z")
    # An unreachable pose is met in position when the task asks for position only.
    off = T.copy()
    off[0, 3] += 0.05
    assert not prrr.ik(off).success
    assert prrr.ik_numeric(off, task="position").success


def test_all_solutions_and_q0(prrr):
    robot = armlab.load("puma560")
    q = robot.random_q(seed=12)
    T = robot.fk(q)
    res = robot.ik_numeric(T, q0=q + 0.01, all_solutions=True, attempts=200)
    assert len(res.solutions) >= 2
    np.testing.assert_allclose(res.q, q, atol=1e-7)  # the solution nearest q0 comes first
    assert res.iterations > 0


# ----------------------------------------------------------------------------------------------------
# the vertical roll axis (sin theta3 = 0)


def test_vertical_roll_axis(prrr):
    for q in ([0.3, 0.4, 0.0, -1.0], [0.1, -2.0, 0.0, 2.5], [0.2, 1.0, -1e-9, 0.3]):
        res = prrr.ik(prrr.fk(q))
        assert res.success and contains(res.solutions, np.array(q), 1e-7), res.reason
        assert "vertical" in res.reason or abs(q[2]) > 1e-12
    # With l3 = 0 the position cannot fix theta2: a representative of the family theta2 - theta4.
    rows = [dict(r._asdict()) for r in prrr.dh]
    for r in rows:
        r["type"] = r.pop("joint_type")
    rows[2]["a"] = 0.0
    arm = armlab.Robot.from_dh(rows, "modified", limits=prrr.limits, tool=prrr.tool)
    res = arm.ik(arm.fk([0.2, 0.9, 0.0, 0.4]))
    assert res.success and "representative" in res.reason
    assert math.isclose(math.remainder(res.q[1] - res.q[3], 2 * math.pi), 0.5, abs_tol=1e-12)


# ----------------------------------------------------------------------------------------------------
# family recognition


def test_family_is_recognised_in_both_conventions(prrr):
    fam = prrr.ik_family
    assert fam["family"] == "prrr"
    for key, value in (("l3", 0.5), ("d4", 0.5), ("d5", 0.5), ("l5", 0.3), ("D", 1.0)):
        assert math.isclose(fam[key], value, abs_tol=1e-15)
    std = prrr.to_convention("standard")
    assert std.ik_family is not None
    q = np.array([0.3, 0.5, -0.7, 0.2])
    res = std.ik(std.fk(q))
    assert res.success and contains(res.solutions, q)
    for name in ("puma560", "scara", "planar2r"):
        robot = armlab.load(name)
        assert robot.ik_family is None and robot.ik_family_reason
        assert robot.ik(robot.fk(robot.random_q(seed=1))).method.startswith("numeric")


@settings(max_examples=150, deadline=None)
@given(
    st.floats(-1, 1),
    st.floats(-1, 1),
    st.floats(-0.6, 0.6),
    st.floats(-1, 1),
    st.lists(st.floats(-3, 3), min_size=4, max_size=4),
    st.lists(st.floats(-3, 3), min_size=4, max_size=4),
    st.lists(st.floats(-math.pi, math.pi), min_size=3, max_size=3),
)
def test_random_prrr_family_members(l3, d4, l5, d5, offsets, q, tool_rpy):
    rows = [
        dict(a=0, alpha=0, d=0, theta=0, offset=offsets[0], type="prismatic"),
        dict(a=0, alpha=0, d=0, theta=0, offset=offsets[1], type="revolute"),
        dict(a=l3, alpha=-math.pi / 2, d=0, theta=0, offset=offsets[2], type="revolute"),
        dict(a=0, alpha=-math.pi / 2, d=d4, theta=0, offset=offsets[3], type="revolute"),
    ]
    tool = armlab.model.parts.pose_matrix([l5, 0.0, d5], tool_rpy)
    arm = armlab.Robot.from_dh(rows, "modified", tool=tool)
    assert arm.ik_family is not None
    q = np.array(q)
    T = arm.fk(q)
    res = arm.ik(T)
    assert res.success, res.reason
    dp, dr = pose_errors(arm, res.solutions, np.repeat(T[None], len(res.solutions), axis=0))
    assert dp.max() <= TOL and dr.max() <= TOL
    wrapped = q.copy()
    wrapped[1:] = np.remainder(wrapped[1:] + math.pi, 2 * math.pi) - math.pi
    # A free theta2 (l3 = 0 with the roll axis vertical) takes a representative value; within
    # 1e-6 rad of vertical the orientation fixes theta2 only to about 1e-16 / sin(theta3) rad.
    free = "representative" in res.reason or abs(math.sin(q[2] + offsets[2])) < 1e-6
    assert free or contains(
        np.column_stack(
            [
                res.solutions[:, :1],
                np.remainder(res.solutions[:, 1:] + math.pi, 2 * math.pi) - math.pi,
            ]
        ),
        wrapped,
        1e-6,
    )


# ----------------------------------------------------------------------------------------------------
# property tests of numeric IK on random chains


@st.composite
def limited_chains(draw, max_joints=7, limited=None):
    """A random kinematic chain, mostly revolute, with the fixed limits of
    :data:`helpers.chains.FIXED_LIMITS` or (``limited`` False) none, and a q (n,) inside those limits
    (a solution on a limit corner is a measure-zero case that projected LM can miss)."""
    limited = draw(st.booleans()) if limited is None else limited
    robot = draw(
        chains(max_joints=max_joints, kinds=MOSTLY_REVOLUTE, limits="fixed" if limited else None)
    )
    lo, hi = np.array([FIXED_LIMITS[t] for t in robot.joint_types]).T
    u = np.array([draw(st.floats(0.02, 0.98)) for _ in range(robot.n)])
    return robot, lo + (hi - lo) * u


def _well_conditioned(robot, q, task) -> bool:
    """The task Jacobian at q has full rank min(rows, n) with condition number below 1e3 (rows: 3
    for position, 5 for position+axis (the axis rows have rank 2), 6 for pose). Degenerate random
    chains (nearly parallel axes, tiny twists) make the problem ill-posed, not the solver wrong."""
    j = robot.jacobian(q)
    if task == "position":
        jt, rank = j[:3], 3
    elif task == "position+axis":
        z = robot.fk(q)[:3, 2]
        jt, rank = np.vstack([j[:3], (np.eye(3) - np.outer(z, z)) @ j[3:]]), 5
    else:
        jt, rank = j, 6
    s = np.linalg.svd(jt, compute_uv=False)[: min(rank, robot.n)]
    return bool(s[-1] > 1e-3 * s[0])


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    limited_chains(), st.sampled_from(["pose", "position", "position+axis"]), st.integers(0, 1000)
)
def test_numeric_ik_on_random_chains(chain, task, seed):
    robot, q = chain
    T = robot.fk(q)
    res = robot.ik_numeric(T, task=task, seed=seed)
    assert robot.within_limits(res.q)
    if _well_conditioned(robot, q, task):
        # A target made by FK is reachable: LM with its restarts must find it.
        assert res.success, res.reason
    if not res.success:
        return
    reached = robot.fk(res.q)
    assert np.linalg.norm(reached[:3, 3] - T[:3, 3]) <= TOL
    if task == "pose":
        assert np.linalg.norm(rotation_log(T[:3, :3] @ reached[:3, :3].T)) <= TOL
    if task == "position+axis":
        assert np.linalg.norm(reached[:3, 2] - T[:3, 2]) <= 1e-8
    for s in res.solutions:
        assert robot.within_limits(s)


@settings(max_examples=60, deadline=None)
@given(limited_chains(limited=True), st.floats(0.05, 0.5), st.integers(0, 3))
def test_numeric_ik_never_succeeds_when_the_target_moved_out_of_reach(chain, dist, axis):
    # Moving the target beyond the chain's total reach (every link length, offset and stroke
    # added up) makes it unreachable for certain.
    robot, q = chain
    T = robot.fk(q)
    reach = sum(
        abs(r.a) + abs(r.d) + (0.5 + abs(r.offset) if r.joint_type == "prismatic" else 0)
        for r in robot.dh
    )
    reach += np.linalg.norm(robot.tool[:3, 3])
    far = T.copy()
    far[:3, 3] = (reach + dist) * np.eye(3)[axis % 3]
    res = robot.ik_numeric(far, task="position", attempts=5)
    assert not res.success
    assert res.position_error >= dist - 1e-9


# ----------------------------------------------------------------------------------------------------
# against Robotics Toolbox for Python's ikine_LM


@pytest.mark.slow
@pytest.mark.parametrize("name", ["puma560", "prrr"])
def test_against_robotics_toolbox_ikine_lm(name):
    from oracles.rtb import rtb_robot

    robot = armlab.load(name)
    ref = rtb_robot(robot)
    qs = robot.random_q(100, seed=17)
    T = robot.fk(qs)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sols = [ref.ikine_LM(t, seed=k) for k, t in enumerate(T)]
    rtb_q = np.array([s.q for s in sols])
    rtb_own = np.array([s.success for s in sols])
    ours = robot.ik_numeric(T)

    # A common criterion: within the limits and 1e-6 m, 1e-6 rad of the target.
    def solved(q):
        dp, dr = pose_errors(robot, q, T)
        return (dp <= 1e-6) & (dr <= 1e-6) & robot.within_limits(q), dp, dr

    rtb_ok, rtb_dp, _ = solved(rtb_q)
    our_ok, our_dp, _ = solved(ours.q)
    assert ours.success.mean() >= rtb_own.mean()
    assert our_ok.mean() >= rtb_ok.mean()
    assert our_ok.all() and ours.success.all()
    assert np.median(our_dp) <= np.median(rtb_dp)


# ----------------------------------------------------------------------------------------------------
# the report's worked example


def test_report_worked_example_is_unreachable(prrr):
    res = prrr.ik(report_target())
    assert not res.success and len(res.solutions) == 0
    assert "unreachable" in res.reason and "0.806226 m horizontally" in res.reason
    exact_orientation = [c for c in res.candidates if c.orientation_error < 1e-12]
    reached = sorted(
        (tuple(np.round(prrr.fk(c.q)[:3, 3], 12)) for c in exact_orientation),
        key=lambda p: p[0],
    )
    # Meeting the orientation, the tool point can only be at (-0.5, 0, z) or (-1.5, 0, z).
    assert reached[0][:2] == (-1.5, 0.0) and reached[-1][:2] == (-0.5, 0.0)
    assert {round(c.q[0], 12) for c in exact_orientation} == {0.5}
    assert prrr.within_limits(res.q)
    # The report's printed answer does not reproduce the target at all.
    for theta2 in (-0.4636, -3.6052):
        dp, dr = pose_errors(prrr, np.array([-0.2, theta2, 1.5708, -3.1416]), report_target())
        assert dp[0] > 0.3 and dr[0] > 3.14
    # Nor is its position reachable within the joint limits, whatever the orientation.
    pos = prrr.ik_numeric(report_target(), task="position", attempts=500)
    assert not pos.success and pos.position_error > 0.5


def _report_ik(T, d4=0.5, d5=0.5, l5=0.3):
    """The report's IK formulas, literally (they read only r11, r31, r32, r33)."""
    r11, r31, r32, r33 = T[0, 0], T[2, 0], T[2, 1], T[2, 2]
    th3 = math.pi - math.acos(r33)
    th4 = math.atan2(-r32, r31)
    a, b = math.sin(th4), math.cos(th3) * math.cos(th4)
    rr, alpha = math.hypot(a, b), math.atan2(a, b)
    th2 = (alpha + math.acos(r11 / rr), alpha - math.acos(r11 / rr))
    d1 = r33 + (d4 + d5) * math.cos(th3) + l5 * math.cos(th4) * math.sin(th3)
    return th3, th4, th2, d1


def test_report_ik_errata_numbers(prrr):
    """The numbers quoted in docs/report-errata.md, section Inverse kinematics."""
    q = np.array([0.2, 0.5, -0.8, 1.2])
    T = prrr.fk(q)
    th3, th4, th2, d1 = _report_ik(T)
    assert math.isclose(th3, 0.8, abs_tol=1e-12)  # the sign of theta3 is lost
    assert math.isclose(th4, 1.2, abs_tol=1e-12)  # right for sin(theta3) < 0 only
    assert np.allclose(th2, (2.112556, 0.5), atol=1e-6)
    assert math.isclose(d1, 0.077982, abs_tol=1e-6)
    dp, dr = pose_errors(prrr, np.array([d1, th2[1], th3, th4]), T)
    assert math.isclose(dp[0], 1.461394, abs_tol=1e-6) and math.isclose(dr[0], 1.6, abs_tol=1e-9)
    # With the true theta3, theta4, the second root of theta2 is spurious.
    dp, dr = pose_errors(prrr, np.array([0.2, 2.112556260553588, -0.8, 1.2]), T)
    assert math.isclose(dp[0], 1.909630, abs_tol=1e-6) and math.isclose(
        dr[0], 1.612556, abs_tol=1e-6
    )
    # The report's theta3 and theta4 are not one branch: (0.8, 1.2) with the true d1, theta2.
    dp, dr = pose_errors(prrr, np.array([0.2, 0.5, 0.8, 1.2]), T)
    assert math.isclose(dp[0], 1.443164, abs_tol=1e-6) and math.isclose(dr[0], 1.6, abs_tol=1e-9)
    # theta3 > 0: the report's theta4 is off by pi.
    q2 = np.array([0.2, 0.5, 0.8, 1.2])
    _, th4b, _, _ = _report_ik(prrr.fk(q2))
    assert math.isclose(th4b, 1.2 - math.pi, abs_tol=1e-12)
    dp, dr = pose_errors(prrr, np.array([0.2, 0.5, 0.8, th4b]), prrr.fk(q2))
    assert math.isclose(dp[0], 0.6, abs_tol=1e-9) and math.isclose(dr[0], math.pi, abs_tol=1e-9)
    # d1 from r33 with the true angles: 0.278 m too low.
    d1_r33 = T[2, 2] + 1.0 * math.cos(-0.8) + 0.3 * math.cos(1.2) * math.sin(-0.8)
    assert math.isclose(d1_r33, -0.077982, abs_tol=1e-6)
    # The position is never read: a target moved 0.1 m along x gets the same report answer, and
    # armlab says it is unreachable, missing by exactly the shift.
    moved = T.copy()
    moved[0, 3] += 0.1
    assert _report_ik(moved) == _report_ik(T)
    res = prrr.ik(moved)
    assert not res.success and "unreachable" in res.reason
    assert math.isclose(min(c.position_error for c in res.candidates), 0.1, abs_tol=1e-12)
    # armlab: the one exact solution.
    res = prrr.ik(T)
    assert res.success and len(res.solutions) == 1
    np.testing.assert_allclose(res.solutions[0], q, atol=1e-12)
    # The worked example: theta2 comes from a vector of length 1.4e-16 (rounding noise).
    th3, th4, th2, d1 = _report_ik(report_target())
    assert math.isclose(th3, math.pi / 2, abs_tol=1e-12) and math.isclose(abs(th4), math.pi)
    assert np.allclose(th2, (-0.463648, -3.605240), atol=1e-6)
    a, b = math.sin(th4), math.cos(th3) * math.cos(th4)
    assert math.hypot(a, b) < 2e-16
    assert math.isclose(d1, -0.3, abs_tol=1e-12)  # the report prints -0.2
    for theta2, miss in ((-0.4636, 0.763948), (-3.6052, 0.369299)):
        dp, dr = pose_errors(prrr, np.array([-0.2, theta2, 1.5708, -3.1416]), report_target())
        assert math.isclose(dp[0], miss, abs_tol=1e-6) and dr[0] > 3.1415


# ----------------------------------------------------------------------------------------------------
# bad input


def _bad(kind):
    t = np.eye(4)
    if kind == "scaled":
        t[:3, :3] *= 1.01
    elif kind == "bottom":
        t[3, 0] = 0.5
    elif kind == "reflection":
        t[0, 0] = -1.0
    elif kind == "nan":
        t[1, 2] = math.nan
    return t


@pytest.mark.parametrize("name", ["prrr", "puma560"])
@pytest.mark.parametrize(
    "target, error, message",
    [
        (_bad("scaled"), armlab.ArgumentError, "not a rotation"),
        (_bad("bottom"), armlab.ArgumentError, "bottom row must be [0, 0, 0, 1]"),
        (_bad("reflection"), armlab.ArgumentError, "reflection"),
        (_bad("nan"), armlab.ShapeError, "T_target[1, 2] is NaN"),
        (np.eye(3), armlab.ShapeError, "expected shape (4, 4) or (N, 4, 4), got (3, 3)"),
        (np.zeros((2, 3, 4)), armlab.ShapeError, "expected shape (4, 4) or (N, 4, 4)"),
        ([["a"] * 4] * 4, armlab.ShapeError, "expected real numbers"),
    ],
)
def test_bad_targets_give_clear_errors(name, target, error, message):
    robot = armlab.load(name)
    for f in (robot.ik, robot.ik_numeric):
        with pytest.raises(error) as e:
            f(target)
        assert message in str(e.value)
        assert isinstance(e.value, ValueError)


def test_bad_batch_row_is_named(prrr):
    T = prrr.fk(prrr.random_q(10, seed=1))
    T[7, 3, 3] = 2.0
    with pytest.raises(armlab.ArgumentError, match=r"T_target\[7\]"):
        prrr.ik(T)
    with pytest.raises(armlab.ArgumentError, match=r"T_target\[7\]"):
        prrr.ik_numeric(T)
    T = prrr.fk(prrr.random_q(10, seed=1))
    T[4, 1, 2] = math.nan
    for f in (prrr.ik, prrr.ik_numeric):
        with pytest.raises(armlab.ShapeError, match=r"T_target\[4\]\[1\]\[2\] is NaN"):
            f(T)


def test_bad_options_give_clear_errors(prrr):
    T = prrr.fk([0.3, 0.5, -0.7, 0.2])
    cases = [
        (lambda: prrr.ik_numeric(T, task="orientation"), armlab.ArgumentError, "task"),
        (lambda: prrr.ik_numeric(T, task={"x": 1, "q": 1}), armlab.ArgumentError, "unknown axes"),
        (lambda: prrr.ik_numeric(T, task=[0] * 6), armlab.ArgumentError, "weight"),
        (lambda: prrr.ik_numeric(T, damping="newton"), armlab.ArgumentError, "damping"),
        (lambda: prrr.ik_numeric(T, q0=[0, 0]), armlab.ShapeError, "expected 4 joint values"),
        (lambda: prrr.ik_numeric(T, q0=[0, math.nan, 0, 0]), armlab.ShapeError, "q0[1] is NaN"),
        (lambda: prrr.ik_numeric(T, attempts=0), armlab.ArgumentError, "attempts"),
        (lambda: prrr.ik(T, tol=0), armlab.ArgumentError, "tol"),
        (lambda: prrr.ik(T, seed=3), armlab.ArgumentError, "numeric solver"),
        (lambda: prrr.ik_position([0, 0, 0]), armlab.ArgumentError, "exactly one more scalar"),
        (
            lambda: prrr.ik_position([0, 0, 0], theta4=0, tilt=0),
            armlab.ArgumentError,
            "exactly one more scalar",
        ),
        (lambda: prrr.ik_position([0, 0], theta4=0), armlab.ShapeError, "position"),
        (lambda: prrr.ik_position([0, 0, 0], tilt=4.0), armlab.ArgumentError, "tilt"),
        (
            lambda: armlab.load("puma560").ik_position([0.5, 0, 0], theta4=0),
            armlab.ArgumentError,
            "closed form",
        ),
    ]
    for f, error, message in cases:
        with pytest.raises(error) as e:
            f()
        assert message in str(e.value), str(e.value)


def test_inputs_are_not_mutated(prrr):
    T = prrr.fk(prrr.random_q(5, seed=2))
    before = T.copy()
    q0 = np.array([0.3, 0.0, -0.5, 0.0])
    q0_before = q0.copy()
    prrr.ik(T), prrr.ik(T[0]), prrr.ik_numeric(T[0], q0=q0), prrr.ik_numeric(T, q0=q0)
    np.testing.assert_array_equal(T, before)
    np.testing.assert_array_equal(q0, q0_before)


def test_result_fields(prrr):
    res = prrr.ik(prrr.fk([0.3, 0.5, -0.7, 0.2]))
    assert res.q.shape == (4,) and res.solutions.shape == (1, 4)
    assert res.residual.shape == (6,) and res.axes == ("x", "y", "z", "rx", "ry", "rz")
    assert res.iterations == 0 and res.task == "pose"
    d = res.to_dict()
    json.dumps(d)
    assert d["success"] is True and set(d["residual"]) == set(res.axes)
    assert "success" in repr(res)


# ----------------------------------------------------------------------------------------------------
# CLI

runner = CliRunner()


def test_cli_pose_table_and_json(prrr):
    q = [0.3, 0.5, -0.7, 0.2]
    T = prrr.fk(q)
    x, y, z = T[:3, 3]
    roll, pitch, yaw = armlab.model.parts.rpy_of(T)
    args = ["ik", "prrr", "--pose", *(str(float(v)) for v in [x, y, z, roll, pitch, yaw])]
    r = runner.invoke(app, args)
    assert r.exit_code == 0, r.output
    out = " ".join(r.output.split())
    for text in ("Candidates", "verdict: solved", "pos.", "rot.", "theta3", "exact"):
        assert text in out
    data = json.loads(runner.invoke(app, [*args, "--json"]).output)
    assert data["success"] and data["method"] == "analytic PRRR"
    np.testing.assert_allclose(data["q"], q, atol=1e-9)
    deg = runner.invoke(
        app,
        [
            "ik",
            "prrr",
            "--deg",
            "--pose",
            *(str(float(v)) for v in [x, y, z, *np.degrees([roll, pitch, yaw])]),
        ],
    )
    assert deg.exit_code == 0 and "(deg)" in deg.output


def test_cli_matrix_of_the_report_is_unreachable():
    m = report_target().reshape(-1)
    r = runner.invoke(app, ["ik", "prrr", "--matrix", *map(str, m)])
    assert r.exit_code == 1
    out = " ".join(r.output.split())
    assert "verdict: no solution" in out and "unreachable" in out
    data = json.loads(runner.invoke(app, ["ik", "prrr", "--json", "--matrix", *map(str, m)]).output)
    assert data["success"] is False and len(data["candidates"]) >= 2


def test_cli_position_with_theta4(prrr):
    q = [0.3, 0.5, -0.7, 0.2]
    p = prrr.fk(q)[:3, 3]
    r = runner.invoke(
        app, ["ik", "prrr", "--position", *(str(float(v)) for v in p), "--theta4", "0.2", "--json"]
    )
    assert r.exit_code == 0, r.output
    data = json.loads(r.output)
    assert data["success"] and contains(np.array(data["solutions"]), np.array(q))
    human = runner.invoke(
        app, ["ik", "prrr", "--position", *(str(float(v)) for v in p), "--theta4", "0.2"]
    )
    assert human.exit_code == 0 and "with theta4 = 0.2 rad" in " ".join(human.output.split())


def test_cli_numeric_and_errors():
    robot = armlab.load("puma560")
    T = robot.fk(robot.random_q(seed=1))
    r = runner.invoke(
        app, ["ik", "puma560", "--matrix", *(str(float(v)) for v in T.reshape(-1)), "--json"]
    )
    assert r.exit_code == 0
    assert json.loads(r.output)["method"].startswith("numeric LM")
    for args, message in [
        (["ik", "prrr"], "give exactly one target"),
        (["ik", "prrr", "--position", "0.5", "0", "0"], "needs one more scalar"),
        (
            ["ik", "prrr", "--pose", "0", "0", "0", "0", "0", "0", "--theta4", "0"],
            "applies to a --position",
        ),
        (
            ["ik", "prrr", "--position", "0", "0", "0", "--theta4", "0", "--tilt", "0"],
            "at most one",
        ),
        (["ik", "prrr", "--matrix", *["0"] * 16], "not a rigid transform"),
        (["ik", "puma560", "--position", "0.5", "0", "0", "--theta4", "0"], "has none"),
    ]:
        r = runner.invoke(app, args)
        assert r.exit_code == 2, (args, r.output)
        assert message in " ".join(r.output.split()), (args, r.output)


def test_numeric_ik_of_a_named_frame_moves_only_the_joints_on_its_path():
    """IK for link frame 3 ("forearm") of the PRRR arm: theta4 is not on its path, so it stays at its start
    (q0, then also in every restart), and the frame reaches the target to the tolerance."""
    robot = armlab.load("prrr")
    q_goal = np.array([0.25, 0.4, -0.6, 1.1])
    target = robot.fk(q_goal, frame="forearm")
    q0 = np.array([0.1, -0.3, -0.2, -0.7])
    res = robot.ik_numeric(target, task="position", q0=q0, frame="forearm", attempts=20)
    assert res.success
    assert res.q[3] == q0[3]
    np.testing.assert_allclose(robot.fk(res.q, "forearm")[:3, 3], target[:3, 3], atol=1e-9)
    # the same through restarts: a start far away fails, the restarts keep theta4
    far = robot.ik_numeric(target, task="position", q0=q0, frame="forearm", max_iter=1, attempts=5)
    assert far.q[3] == q0[3]
    # a batch, by frame index
    k = robot.frames.index("forearm")
    batch = robot.ik_numeric(np.stack([target, target]), task="position", q0=q0, frame=k)
    assert batch.success.all() and (batch.q[:, 3] == q0[3]).all()
    with pytest.raises(armlab.ArgumentError, match="no frame named"):
        robot.ik_numeric(target, frame="wrist")
