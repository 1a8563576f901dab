"""Rigid-body dynamics: identities from Python, property tests on random chains (Hypothesis), and
comparisons with Pinocchio, MuJoCo and Robotics Toolbox for Python.

Error measure of every cross-check: ``max |armlab - ref| / max(1, max |ref|)`` (``relative_error``
in ``oracles/dynamics_oracles.py``); tolerance 1e-9 against every engine (observed: below 1e-12).
Identities between armlab's own algorithms: 1e-12 for exact ones (CRBA = RNEA columns, g = RNEA(q, 0,
0), C qd + g = bias), 1e-10 times cond(M) through a solve (ABA o RNEA, M^-1 M), 1e-9 for 6th-order
central differences at h = 1e-3 (Mdot, dE/dt, dV/dq; truncation ~1e-18, rounding ~1e-13 of the
scale; for dE/dt plus the rounding floor 4e-15 |E| / h of evaluating E).

Engines: Pinocchio and MuJoCo each get two models of the robot, one built directly from armlab's
description (``oracles/dynamics_oracles.py``) and one through armlab's URDF / MJCF export
(``oracles/pin_oracle.py``, ``oracles/mujoco_oracle.py``). RTB's modified-DH RNEA in C is wrong for a
first prismatic joint (see ``docs/report-errata.md``, "Peers"); that is asserted here too, so the
test notices when RTB changes.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import armlab
from helpers.chains import MOSTLY_REVOLUTE, chains
from helpers.dynamics import power, total_energy
from oracles.dynamics_oracles import (
    MujocoDynamics,
    PinDynamics,
    relative_error,
    rtb_dynamics,
)

MODELS = armlab.bundled_models()
TOL = 1e-9


def random_state(robot, rng):
    q = robot.random_q(seed=int(rng.integers(2**31)))
    return q, rng.uniform(-2, 2, robot.n), rng.uniform(-3, 3, robot.n), rng.uniform(-5, 5, 6)


def derivative(f, h=1e-3):
    """Sixth-order central difference of ``f(t)`` at 0."""
    return (45 * (f(h) - f(-h)) - 9 * (f(2 * h) - f(-2 * h)) + (f(3 * h) - f(-3 * h))) / (60 * h)


@st.composite
def inertial_chains(draw, max_joints=7, min_joints=1):
    """A random chain with masses, CoMs, inertias and gravity (:func:`helpers.chains.chains`, mostly
    revolute joints) and a random generator for its states."""
    robot = draw(
        chains(
            max_joints=max_joints,
            min_joints=min_joints,
            kinds=MOSTLY_REVOLUTE,
            inertia=True,
            gravity=True,
        )
    )
    return robot, np.random.default_rng(draw(st.integers(0, 2**32 - 1)))


CHAIN_SETTINGS = settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)


# ----------------------------------------------------------------------------------------------------
# identities


def check_identities(robot, q, qd, qdd, f):
    n = robot.n
    z = np.zeros(n)
    m = robot.mass_matrix(q)
    g = robot.gravity(q)
    scale = max(1.0, np.abs(m).max())
    cond = np.linalg.cond(m)
    # CRBA = RNEA columns.
    cols = np.column_stack([robot.rnea(q, z, e) - g for e in np.eye(n)])
    assert np.abs(m - cols).max() <= 1e-12 * scale
    # M symmetric positive definite.
    np.testing.assert_array_equal(m, m.T)
    assert np.linalg.eigvalsh(m).min() > 0
    # g = RNEA(q, 0, 0); C qd + g = RNEA(q, qd, 0) = bias.
    assert relative_error(g, robot.rnea(q, z, z)) <= 1e-12
    b = robot.bias(q, qd)
    assert relative_error(b, robot.rnea(q, qd, z)) <= 1e-12
    c = robot.coriolis(q, qd)
    assert relative_error(c @ qd + g, b) <= 1e-12 * max(1.0, np.abs(c).max() * np.abs(qd).max())
    # ABA(q, qd, RNEA(q, qd, qdd)) = qdd, with and without a tool wrench; the CRBA route agrees.
    for w in (None, f):
        tau = robot.rnea(q, qd, qdd, w)
        qdd2 = robot.forward_dynamics(q, qd, tau, w)
        assert relative_error(qdd2, qdd) <= 1e-10 * max(1.0, cond)
        qdd3 = robot._core.forward_dynamics_crba(q, qd, tau, w)
        assert relative_error(qdd3, qdd2) <= 1e-10 * max(1.0, cond)
    # The tool wrench is -J^T f.
    jtf = robot.jacobian(q).T @ f
    assert relative_error(robot.rnea(q, qd, qdd, f), robot.rnea(q, qd, qdd) - jtf) <= 1e-12 * (
        1 + np.abs(jtf).max()
    )
    # Mdot - 2C skew-symmetric, Mdot = C + C^T (central differences of M along qd).
    mdot = derivative(lambda t: robot.mass_matrix(q + t * qd))
    s = mdot - 2 * c
    assert np.abs(s + s.T).max() <= TOL * max(1.0, np.abs(mdot).max(), np.abs(c).max())
    assert np.abs(c + c.T - mdot).max() <= TOL * max(1.0, np.abs(mdot).max())
    # g = dV/dq.
    dv = np.array([derivative(lambda t, e=e: robot.potential_energy(q + t * e)) for e in np.eye(n)])
    assert relative_error(dv, g) <= TOL
    # Kinetic energy 1/2 qd' M qd.
    assert abs(robot.kinetic_energy(q, qd) - 0.5 * qd @ m @ qd) <= 1e-12 * (1 + qd @ m @ qd)
    # dE/dt = qd . tau + v_P . f along the ABA flow with constant tau and tool wrench.
    tau = qdd  # any torque
    for w in (None, f):
        acc = robot.forward_dynamics(q, qd, tau, w)
        h = 1e-3 / math.sqrt(1 + np.abs(acc).max())
        de = derivative(lambda t, acc=acc: total_energy(robot, q + t * qd, qd + t * acc), h)
        p = power(robot, q, qd, tau, w)
        floor = 4e-15 * abs(total_energy(robot, q, qd)) / h
        assert abs(de - p) <= TOL * (1 + abs(p) + np.abs(qd * acc).sum()) + floor
    # M^-1 M = I.
    mi = robot.inverse_mass_matrix(q)
    assert np.abs(mi @ m - np.eye(n)).max() <= 1e-10 * max(1.0, cond)


@pytest.mark.parametrize("name", MODELS)
def test_identities_on_bundled_models(name, rng):
    robot = armlab.load(name)
    for _ in range(20):
        check_identities(robot, *random_state(robot, rng))


@CHAIN_SETTINGS
@given(inertial_chains())
def test_identities_on_random_chains(chain):
    robot, rng = chain
    check_identities(robot, *random_state(robot, rng))


# ----------------------------------------------------------------------------------------------------
# Pinocchio and MuJoCo


def check_against_engines(robot, engines, states):
    pin_, mj_ = engines
    for q, qd, qdd, f in states:
        tau = robot.rnea(q, qd, qdd)
        m = robot.mass_matrix(q)
        for e in (pin_, mj_):
            assert relative_error(m, e.mass_matrix(q)) <= TOL
            assert relative_error(tau, e.rnea(q, qd, qdd)) <= TOL
            assert relative_error(robot.rnea(q, qd, qdd, f), e.rnea(q, qd, qdd, f)) <= TOL
            assert relative_error(robot.gravity(q), e.gravity(q)) <= TOL
            assert relative_error(robot.forward_dynamics(q, qd, qdd), e.aba(q, qd, qdd)) <= TOL
            qdd_f = robot.forward_dynamics(q, qd, qdd, f)
            assert relative_error(qdd_f, e.aba(q, qd, qdd, f)) <= TOL
        assert relative_error(robot.coriolis(q, qd), pin_.coriolis(q, qd)) <= TOL
        assert relative_error(robot.bias(q, qd), mj_.bias(q, qd)) <= TOL
        assert relative_error(robot.inverse_mass_matrix(q), pin_.inverse_mass_matrix(q)) <= TOL
        assert relative_error(robot.kinetic_energy(q, qd), pin_.kinetic_energy(q, qd)) <= TOL
        assert relative_error(robot.potential_energy(q), pin_.potential_energy(q)) <= TOL


@pytest.mark.parametrize("name", MODELS)
def test_bundled_models_match_pinocchio_and_mujoco(name, rng):
    robot = armlab.load(name)
    engines = (PinDynamics(robot), MujocoDynamics(robot))
    check_against_engines(robot, engines, [random_state(robot, rng) for _ in range(50)])


@CHAIN_SETTINGS
@given(inertial_chains())
def test_random_chains_match_pinocchio_and_mujoco(chain):
    robot, rng = chain
    engines = (PinDynamics(robot), MujocoDynamics(robot))
    check_against_engines(robot, engines, [random_state(robot, rng) for _ in range(3)])


@pytest.mark.parametrize("name", MODELS)
def test_dynamics_through_the_urdf_and_mjcf_exports(name, rng):
    """Pinocchio loads armlab's URDF export and MuJoCo its MJCF export: same dynamics."""
    from oracles.mujoco_oracle import MujocoOracle
    from oracles.pin_oracle import PinOracle

    robot = armlab.load(name)
    pin_, mj_ = PinOracle(robot), MujocoOracle(robot)
    for _ in range(30):
        q, qd, qdd, _ = random_state(robot, rng)
        for e in (pin_, mj_):
            assert relative_error(robot.mass_matrix(q), e.mass_matrix(q)) <= TOL
            assert relative_error(robot.rnea(q, qd, qdd), e.rnea(q, qd, qdd)) <= TOL
            assert relative_error(robot.gravity(q), e.gravity_torque(q)) <= TOL
            assert relative_error(robot.forward_dynamics(q, qd, qdd), e.aba(q, qd, qdd)) <= TOL
        assert relative_error(robot.coriolis(q, qd), pin_.coriolis(q, qd)) <= TOL
        assert relative_error(robot.bias(q, qd), mj_.bias(q, qd)) <= TOL


# ----------------------------------------------------------------------------------------------------
# Robotics Toolbox for Python


def rtb_c_path_is_broken(robot) -> bool:
    """RTB's C RNEA (``ne.c``) mishandles a first prismatic joint: always in a modified-DH chain, and
    in a standard-DH chain when gravity has a component across z0."""
    if robot.joint_types[0] != "prismatic":
        return False
    g = np.asarray(robot.gravity_vector)
    return robot.convention == "modified" or np.abs(g[:2]).max() > 0


def check_against_rtb(robot, states):
    ref = rtb_dynamics(robot)
    c_ok = not rtb_c_path_is_broken(robot)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for q, qd, qdd, _ in states:
            tau = robot.rnea(q, qd, qdd)
            assert relative_error(tau, ref.rne_python(q, qd, qdd)) <= TOL
            assert relative_error(robot.gravity(q), ref.gravload(q)) <= TOL or not c_ok
            if c_ok:
                assert relative_error(tau, ref.rne(q, qd, qdd)) <= TOL
                assert relative_error(robot.mass_matrix(q), ref.inertia(q)) <= TOL
                assert relative_error(robot.coriolis(q, qd), ref.coriolis(q, qd)) <= TOL
                assert (
                    relative_error(robot.forward_dynamics(q, qd, qdd), ref.accel(q, qd, qdd)) <= TOL
                )


@pytest.mark.parametrize("name", MODELS)
def test_bundled_models_match_robotics_toolbox(name, rng):
    robot = armlab.load(name)
    check_against_rtb(robot, [random_state(robot, rng) for _ in range(30)])


@CHAIN_SETTINGS
@given(inertial_chains(max_joints=5, min_joints=2))
def test_random_chains_match_robotics_toolbox(chain):
    """(From 2 joints: RTB's ``accel`` fails for a one-joint robot, its ``inertia`` being (1,).)"""
    robot, rng = chain
    check_against_rtb(robot, [random_state(robot, rng) for _ in range(2)])


def test_rtb_c_rnea_treats_a_first_prismatic_joint_as_revolute():
    """The finding of docs/report-errata.md ("Peers"): for the PRRR arm (modified DH, d1
    prismatic) RTB's ``rne`` in C gives joint 1 the angular velocity qd1 z and acceleration qdd1 z of
    a revolute joint and no linear acceleration; ``rne_python`` is right. Row 1 of RTB's inertia
    matrix (its torques for qdd = e1) is then that of a rotation about the column axis, i.e. equal to
    column 2 (theta2 turns about the same axis), and M[0, 0] is 0 instead of the moving mass."""
    robot = armlab.load("prrr")
    ref = rtb_dynamics(robot)
    q = np.array([0.2, 0.5, -0.8, 1.2])
    z = np.zeros(4)
    m = robot.mass_matrix(q)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m_rtb = ref.inertia(q)
        e1 = np.eye(4)[0]
        c_col = ref.rne(q, z, e1, gravity=[0, 0, 0])
        py_col = ref.rne_python(q, z, e1, gravity=[0, 0, 0])
        spin = ref.rne(q, [1.0, 0, 0, 0], z, gravity=[0, 0, 0])
        spin_py = ref.rne_python(q, [1.0, 0, 0, 0], z, gravity=[0, 0, 0])
    assert m[0, 0] == pytest.approx(sum(link.mass for link in robot.links), rel=1e-12)
    np.testing.assert_allclose(py_col, m[:, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(c_col, m[:, 1], rtol=0, atol=1e-12)  # the theta2 column
    np.testing.assert_allclose(m_rtb[0], m[:, 1], rtol=0, atol=1e-12)  # RTB fills M by rows
    # A constant d1 rate needs no force; RTB's C path sees a spin about the column.
    np.testing.assert_allclose(spin_py, 0.0, atol=1e-12)
    assert np.abs(spin).max() > 1.0


def test_rtb_c_rnea_leaves_gravity_unrotated_for_a_first_prismatic_joint():
    """The second half of the finding: with alpha_0 != 0 the C path also takes gravity in frame 0
    axes as if it were in frame 1."""
    inertia = np.array([np.diag([0.1, 0.12, 0.15])] * 2)
    robot = armlab.Robot.from_dh(
        [
            dict(a=0.2, alpha=0.7, d=0.0, theta=0.0, type="prismatic"),
            dict(a=0.5, alpha=-1.0, d=0.1, theta=0.0, type="revolute"),
        ],
        "modified",
        masses=[2.0, 1.5],
        coms=[[0.1, 0.05, -0.2], [0.2, 0.0, 0.1]],
        inertias=inertia,
    )
    ref = rtb_dynamics(robot)
    q = np.array([0.3, 0.4])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        g_c = ref.gravload(q)
        g_py = ref.rne_python(q, np.zeros(2), np.zeros(2))
    np.testing.assert_allclose(g_py, robot.gravity(q), atol=1e-12)
    assert abs(g_c[0] - robot.gravity(q)[0]) > 1.0
    # RTB's value is m g for the vertical slide it wrongly assumes.
    assert g_c[0] == pytest.approx(3.5 * 9.81, rel=1e-12)


def test_rtb_c_rnea_leaks_gravity_in_standard_dh_with_a_first_prismatic_joint():
    """The third part: in the standard-DH branch of ``ne.c`` the first prismatic joint adds gravity
    into the joint-acceleration vector that the later joints reuse (only its z is reset per joint),
    so gravity across z0 turns into angular acceleration of the next links. Gravity along z0 is
    fine."""
    rows = [
        dict(a=0.2, alpha=0.7, d=0.0, theta=0.3, type="prismatic"),
        dict(a=0.5, alpha=-1.0, d=0.1, theta=0.0, type="revolute"),
    ]
    kw = dict(
        masses=[2.0, 1.5],
        coms=[[0.1, 0.05, -0.2], [0.2, 0.0, 0.1]],
        inertias=np.array([np.diag([0.1, 0.12, 0.15])] * 2),
    )
    q, z = np.array([0.3, 0.4]), np.zeros(2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for gravity, broken in (
            ([0, 0, -9.81], False),
            ([0, -9.81, 0], True),
            ([-9.81, 0, 0], True),
        ):
            robot = armlab.Robot.from_dh(rows, "standard", gravity_vector=gravity, **kw)
            ref = rtb_dynamics(robot)
            assert relative_error(ref.rne_python(q, z, z), robot.gravity(q)) <= 1e-12
            err = relative_error(ref.rne(q, z, z), robot.gravity(q))
            assert (err > 0.1) if broken else (err <= 1e-12), (gravity, err)


# ----------------------------------------------------------------------------------------------------
# the PRRR arm


def test_prrr_gravity_is_physical():
    """d1 lifts every moving link; theta2 turns about the vertical column (no gravity load); with
    the forearm hanging straight down (theta3 = 0) and the end effector's L offset aligned with
    the forearm plane the gravity torque on theta3 comes from the offset only."""
    robot = armlab.load("prrr")
    total = sum(link.mass for link in robot.links)
    for q in robot.random_q(20, seed=3):
        g = robot.gravity(q)
        assert g[0] == pytest.approx(total * 9.81, rel=1e-12)
        assert abs(g[1]) < 1e-12
    # Frame 0 is fixed: the potential energy changes with d1 as the total weight.
    q = robot.pose("home")
    dv = robot.potential_energy(q + [0.1, 0, 0, 0]) - robot.potential_energy(q)
    assert dv == pytest.approx(total * 9.81 * 0.1, rel=1e-12)
    # Held still by exactly g: no acceleration.
    np.testing.assert_allclose(
        robot.forward_dynamics(q, np.zeros(4), robot.gravity(q)), 0, atol=1e-12
    )


def test_prrr_payload_weight_as_a_tool_wrench():
    """A 2 kg object held at the tool point: f_tool = [m g; 0] adds J^T [0, 0, m 9.81] to the torque,
    2 * 9.81 N on d1."""
    robot = armlab.load("prrr")
    q = np.array([0.2, 0.5, -0.8, 1.2])
    z = np.zeros(4)
    f = np.concatenate([2.0 * robot.gravity_vector, np.zeros(3)])
    extra = robot.rnea(q, z, z, f) - robot.gravity(q)
    assert extra[0] == pytest.approx(2 * 9.81, rel=1e-12)
    np.testing.assert_allclose(extra, -robot.jacobian(q).T @ f, atol=1e-12)


# ----------------------------------------------------------------------------------------------------
# shapes, batches, errors


@pytest.mark.parametrize("name", MODELS)
def test_batches_equal_single_calls(name):
    robot = armlab.load(name)
    n = robot.n
    for count in (1, 9, 700):  # 700 takes the parallel path
        rng = np.random.default_rng(count)
        q = robot.random_q(count, seed=count)
        qd, qdd = rng.uniform(-2, 2, (count, n)), rng.uniform(-2, 2, (count, n))
        f = rng.uniform(-5, 5, (count, 6))
        out = {
            "rnea": robot.rnea(q, qd, qdd),
            "rnea_f": robot.rnea(q, qd, qdd, f),
            "rnea_f1": robot.rnea(q, qd, qdd, f[0]),
            "M": robot.mass_matrix(q),
            "C": robot.coriolis(q, qd),
            "g": robot.gravity(q),
            "b": robot.bias(q, qd),
            "aba": robot.forward_dynamics(q, qd, qdd, f),
            "minv": robot.inverse_mass_matrix(q),
            "T": robot.kinetic_energy(q, qd),
            "V": robot.potential_energy(q),
        }
        shapes = {"M": (count, n, n), "C": (count, n, n), "minv": (count, n, n)}
        for key, value in out.items():
            want = shapes.get(key, (count,) if key in ("T", "V") else (count, n))
            assert value.shape == want, key
        for k in {0, count // 2, count - 1}:
            a, b, c = q[k], qd[k], qdd[k]
            np.testing.assert_array_equal(out["rnea"][k], robot.rnea(a, b, c))
            np.testing.assert_array_equal(out["rnea_f"][k], robot.rnea(a, b, c, f[k]))
            np.testing.assert_array_equal(out["rnea_f1"][k], robot.rnea(a, b, c, f[0]))
            np.testing.assert_array_equal(out["M"][k], robot.mass_matrix(a))
            np.testing.assert_array_equal(out["C"][k], robot.coriolis(a, b))
            np.testing.assert_array_equal(out["g"][k], robot.gravity(a))
            np.testing.assert_array_equal(out["b"][k], robot.bias(a, b))
            np.testing.assert_array_equal(out["aba"][k], robot.forward_dynamics(a, b, c, f[k]))
            np.testing.assert_array_equal(out["minv"][k], robot.inverse_mass_matrix(a))
            assert out["T"][k] == robot.kinetic_energy(a, b)
            assert out["V"][k] == robot.potential_energy(a)
    assert robot.rnea(np.zeros((0, n)), np.zeros((0, n)), np.zeros((0, n))).shape == (0, n)


def test_single_state_shapes_and_types():
    robot = armlab.load("prrr")
    q = [0.1, 0.2, 0.3, 0.4]  # a list works too
    assert robot.rnea(q, q, q).shape == (4,)
    assert robot.mass_matrix(q).shape == (4, 4)
    assert robot.coriolis(q, q).shape == (4, 4)
    assert robot.inverse_mass_matrix(q).shape == (4, 4)
    assert isinstance(robot.kinetic_energy(q, q), float)
    assert isinstance(robot.potential_energy(q), float)
    assert robot.forward_dynamics(q, q, q).dtype == np.float64
    np.testing.assert_array_equal(
        robot.rnea([0, 1, 0, 1], q, q), robot.rnea([0.0, 1.0, 0.0, 1.0], q, q)
    )


def test_inputs_are_not_mutated():
    robot = armlab.load("prrr")
    q = np.array([0.1, 0.2, -0.3, 0.4])
    f = np.array([1.0, 2, 3, 4, 5, 6])
    before, fb = q.copy(), f.copy()
    robot.rnea(q, q, q, f), robot.forward_dynamics(q, q, q, f), robot.mass_matrix(q)
    robot.coriolis(q, q), robot.inverse_mass_matrix(q), robot.kinetic_energy(q, q)
    np.testing.assert_array_equal(q, before)
    np.testing.assert_array_equal(f, fb)


def test_kinematics_only_robot_has_no_dynamics():
    robot = armlab.Robot.from_dh([(1.0, 0, 0, 0)], "standard", joint_types=["revolute"])
    assert not robot.has_inertia
    for call in (
        lambda: robot.rnea([0], [0], [0]),
        lambda: robot.mass_matrix([0]),
        lambda: robot.coriolis([0], [0]),
        lambda: robot.gravity([0]),
        lambda: robot.bias([0], [0]),
        lambda: robot.forward_dynamics([0], [0], [0]),
        lambda: robot.inverse_mass_matrix([0]),
        lambda: robot.kinetic_energy([0], [0]),
        lambda: robot.potential_energy([0]),
    ):
        with pytest.raises(armlab.ModelError, match="no inertial parameters"):
            call()


@pytest.mark.parametrize(
    "args, message",
    [
        (([0.0] * 3, [0.0] * 4, [0.0] * 4), "expected 4 joint values, got 3"),
        (([0.0] * 4, np.zeros((2, 4)), [0.0] * 4), "expected the same number of rows"),
        (
            (np.zeros((2, 4)), np.zeros((3, 4)), np.zeros((2, 4))),
            "expected the same number of rows",
        ),
        (([0.0, math.nan, 0, 0], [0.0] * 4, [0.0] * 4), "q[1] is NaN"),
        (([0.0] * 4, [0.0] * 4, [0, 0, math.inf, 0]), "qdd[2] is inf"),
        ((["a"] * 4, [0.0] * 4, [0.0] * 4), "expected real numbers"),
    ],
)
def test_bad_input_gives_a_shape_error(args, message):
    robot = armlab.load("prrr")
    with pytest.raises(armlab.ShapeError) as e:
        robot.rnea(*args)
    assert message in str(e.value)
    with pytest.raises(armlab.ShapeError):
        robot.forward_dynamics(*args)


@pytest.mark.parametrize(
    "f, message",
    [
        ([1.0] * 5, "f_tool: expected shape (6,)"),
        (np.zeros((3, 6)), "f_tool: expected shape (6,)"),
        ([0, 0, math.nan, 0, 0, 0], "f_tool[2] is NaN"),
    ],
)
def test_bad_tool_wrench(f, message):
    robot = armlab.load("prrr")
    q = np.zeros(4)
    with pytest.raises(armlab.ShapeError) as e:
        robot.rnea(q, q, q, f)
    assert message in str(e.value)
    qs = np.zeros((2, 4))
    with pytest.raises(armlab.ShapeError):
        robot.forward_dynamics(qs, qs, qs, np.zeros((3, 6)))


def test_overflow_is_a_numerical_error():
    robot = armlab.load("prrr")
    q = np.zeros(4)
    with pytest.raises(armlab.NumericalError):
        robot.rnea(q, np.full(4, 1e200), q)
    with pytest.raises(armlab.NumericalError):
        robot.bias(np.zeros((300, 4)), np.full((300, 4), 1e200))
