"""Joint drives: friction (viscous, smooth Coulomb, Stribeck) and rotor inertia behind a gearbox.

Identities on random chains with random drives (tolerances as in ``test_dynamics.py``), MuJoCo on an
MJCF with ``armature`` and ``damping``, the model file keys (round trip, validation) and the MJCF export.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import armlab
from armlab.errors import ModelError, ParseError
from armlab.io import toml
from helpers.dynamics import total_energy
from oracles.dynamics_oracles import relative_error
from test_dynamics import derivative, inertial_chains, random_state

TOL = 1e-9
SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def with_drives(robot, **drive):
    """``robot`` with the drive parameters ``drive`` (each a scalar or (n,)) on every joint."""
    n = robot.n
    per = {k: np.broadcast_to(np.asarray(v, float), (n,)) for k, v in drive.items()}
    joints = [
        dataclasses.replace(j, **{k: float(v[i]) for k, v in per.items()})
        for i, j in enumerate(robot.joints)
    ]
    return armlab.Robot(
        name=robot.name,
        convention=robot.convention,
        joints=joints,
        links=robot.links,
        tool=robot.tool,
        base=robot.base,
        gravity_vector=robot.gravity_vector,
    )


@st.composite
def driven_chains(draw):
    robot, rng = draw(inertial_chains())
    n = robot.n
    drive = dict(
        viscous=rng.uniform(0, 5, n),
        coulomb=rng.uniform(0, 3, n),
        coulomb_velocity=rng.uniform(1e-3, 0.5, n),
        stribeck=rng.uniform(0, 2, n),
        stribeck_velocity=rng.uniform(1e-3, 1, n),
        rotor_inertia=rng.uniform(0, 1e-3, n),
        gear_ratio=rng.uniform(1, 100, n),
    )
    return with_drives(robot, **drive), robot, rng


def friction(robot, qd):
    return np.array([j.friction(v) for j, v in zip(robot.joints, qd)])


# ----------------------------------------------------------------------------------------------------
# identities


@SETTINGS
@given(driven_chains())
def test_rnea_adds_armature_and_friction(chain):
    robot, ideal, rng = chain
    q, qd, qdd, _ = random_state(robot, rng)
    tau = robot.rnea(q, qd, qdd)
    rigid = robot._core.rnea(q, qd, qdd, None, friction=False)
    np.testing.assert_array_equal(rigid, ideal.rnea(q, qd, qdd))
    want = rigid + robot.armature * qdd + friction(robot, qd)
    assert relative_error(tau, want) <= 1e-12
    assert np.all(friction(robot, qd) * qd >= 0)
    np.testing.assert_array_equal(robot.gravity(q), ideal.gravity(q))
    # CRBA: armature on the diagonal, and the columns of RNEA(q, 0, e_k) - g.
    m = robot.mass_matrix(q)
    assert relative_error(m, ideal.mass_matrix(q) + np.diag(robot.armature)) <= 1e-12
    z = np.zeros(robot.n)
    cols = np.array([robot.rnea(q, z, e) - robot.gravity(q) for e in np.eye(robot.n)]).T
    assert relative_error(cols, m) <= 1e-12


@SETTINGS
@given(driven_chains())
def test_forward_dynamics_inverts_rnea_with_drives(chain):
    robot, _, rng = chain
    q, qd, qdd, f = random_state(robot, rng)
    kappa = np.linalg.cond(robot.mass_matrix(q))
    for w in (None, f):
        tau = robot.rnea(q, qd, qdd, w)
        tol = 1e-10 * max(kappa, 1.0) * (1 + np.max(np.abs(qdd)))
        assert np.max(np.abs(robot.forward_dynamics(q, qd, tau, w) - qdd)) < tol
        assert np.max(np.abs(robot._core.forward_dynamics_crba(q, qd, tau, w) - qdd)) < tol
    # Batches agree with single calls.
    qs, qds, qdds = (np.array([x, 0.5 * x]) for x in (q, qd, qdd))
    np.testing.assert_allclose(
        robot.rnea(qs, qds, qdds), [robot.rnea(a, b, c) for a, b, c in zip(qs, qds, qdds)], 1e-14
    )


@SETTINGS
@given(driven_chains())
def test_energy_balance_with_drives(chain):
    """dE/dt = qd . (tau - friction) along the flow, E including 1/2 armature qd^2."""
    robot, ideal, rng = chain
    q, qd, tau, _ = random_state(robot, rng)
    t = robot.kinetic_energy(q, qd)
    assert abs(t - 0.5 * qd @ robot.mass_matrix(q) @ qd) < 1e-12 * (1 + abs(t))
    assert abs(t - ideal.kinetic_energy(q, qd) - 0.5 * robot.armature @ qd**2) < 1e-12 * (1 + t)
    qdd = robot.forward_dynamics(q, qd, tau)
    h = 1e-3 / math.sqrt(1 + np.max(np.abs(qdd)))
    de = derivative(lambda s: total_energy(robot, q + s * qd, qd + s * qdd), h)
    power = qd @ (tau - friction(robot, qd))
    scale = 1 + abs(power) + np.sum(np.abs(qd * qdd))
    floor = 4e-15 * abs(total_energy(robot, q, qd)) / h
    assert abs(de - power) < 1e-9 * scale + floor


def test_friction_law():
    j = dataclasses.replace(
        armlab.load("prrr").joints[1],
        viscous=0.5,
        coulomb=2.0,
        coulomb_velocity=0.01,
        stribeck=1.0,
        stribeck_velocity=0.1,
    )
    qd = np.array([-3.0, -0.05, 0.0, 0.05, 3.0])
    want = 0.5 * qd + (2.0 + np.exp(-((qd / 0.1) ** 2))) * np.tanh(qd / 0.01)
    np.testing.assert_allclose(j.friction(qd), want, rtol=1e-15)
    assert j.friction(0.0) == 0.0
    # Far from rest the Stribeck peak has decayed and the Coulomb term saturates.
    assert j.friction(3.0) == pytest.approx(0.5 * 3.0 + 2.0, rel=1e-12)


# ----------------------------------------------------------------------------------------------------
# MuJoCo: armature and damping


def _mjcf_with(robot, armature, damping):
    """armlab's MJCF export of ``robot`` (no drives) with ``armature`` and ``damping`` written in."""
    import xml.etree.ElementTree as ET

    from armlab.io.mjcf import to_mjcf

    root = ET.fromstring(to_mjcf(robot))
    joints = {j.get("name"): j for j in root.iter("joint")}
    for name, a, b in zip(robot.joint_names, armature, damping):
        joints[name].set("armature", repr(float(a)))
        joints[name].set("damping", repr(float(b)))
    return ET.tostring(root, encoding="unicode")


@pytest.mark.parametrize("name", ["prrr", "puma560", "scara"])
def test_mujoco_agrees_with_armature_and_damping(name, rng):
    pytest.importorskip("mujoco")
    from oracles.mujoco_oracle import MujocoOracle

    ideal = armlab.load(name)
    n = ideal.n
    rotor, gear, viscous = rng.uniform(1e-5, 1e-3, n), rng.uniform(1, 50, n), rng.uniform(0, 5, n)
    robot = with_drives(ideal, rotor_inertia=rotor, gear_ratio=gear, viscous=viscous)
    np.testing.assert_allclose(robot.armature, gear**2 * rotor, rtol=1e-15)
    # Written by hand into the MJCF, and by the export itself.
    for xml in (_mjcf_with(ideal, robot.armature, viscous), None):
        mj = MujocoOracle(robot, xml=xml)
        for _ in range(20):
            q, qd, qdd, _ = random_state(robot, rng)
            assert relative_error(robot.mass_matrix(q), mj.mass_matrix(q)) <= TOL
            # mj_inverse: M qacc + qfrc_bias - qfrc_passive, the passive force being -damping qd.
            assert relative_error(robot.rnea(q, qd, qdd), mj.rnea(q, qd, qdd)) <= TOL
            assert (
                relative_error(robot.bias(q, qd) + viscous * qd, mj.bias(q, qd) + viscous * qd)
                <= TOL
            )
            assert (
                relative_error(robot.rnea(q, qd, np.zeros(n)), mj.bias(q, qd) + viscous * qd) <= TOL
            )
            assert relative_error(robot.forward_dynamics(q, qd, qdd), mj.aba(q, qd, qdd)) <= TOL


def test_mjcf_export_writes_armature_and_damping():
    import xml.etree.ElementTree as ET

    from armlab.io.mjcf import to_mjcf

    ideal = armlab.load("prrr")
    plain = ET.fromstring(to_mjcf(ideal))
    assert all(j.get("armature") is None and j.get("damping") is None for j in plain.iter("joint"))
    robot = with_drives(ideal, rotor_inertia=2e-4, gear_ratio=30.0, viscous=[0.0, 1.5, 0.0, 0.25])
    joints = {j.get("name"): j for j in ET.fromstring(to_mjcf(robot)).iter("joint")}
    for j in robot.joints:
        e = joints[j.name]
        assert float(e.get("armature")) == j.armature
        assert (e.get("damping") is None) == (j.viscous == 0.0)


# ----------------------------------------------------------------------------------------------------
# the model file

DRIVE_TOML = """
format = 1
name = "one"
convention = "modified"

[[joint]]
name = "q1"
type = "revolute"
d = 0.5
viscous = 0.8
coulomb = 2.5
coulomb_velocity = 0.002
stribeck = 0.5
stribeck_velocity = 0.0314159
rotor_inertia = 3.3e-5
gear_ratio = 101.0

[[joint]]
name = "q2"
type = "prismatic"
{extra}

[[link]]
mass = 2.0
com = [0.1, 0.0, 0.0]
inertia = [0.01, 0.02, 0.02, 0.0, 0.0, 0.0]

[[link]]
mass = 1.0
com = [0.0, 0.0, 0.1]
inertia = [0.01, 0.01, 0.01, 0.0, 0.0, 0.0]
"""


def _load(text, tmp_path):
    p = tmp_path / "one.toml"
    p.write_text(text)
    return armlab.load(p)


def test_toml_drive_keys_and_round_trip(tmp_path):
    robot = _load(DRIVE_TOML.format(extra="viscous = 0.1\ncoulomb_velocity_deg = 0.5"), tmp_path)
    j0, j1 = robot.joints
    assert (j0.viscous, j0.coulomb, j0.coulomb_velocity) == (0.8, 2.5, 0.002)
    assert (j0.stribeck, j0.stribeck_velocity, j0.rotor_inertia, j0.gear_ratio) == (
        0.5,
        0.0314159,
        3.3e-5,
        101.0,
    )
    assert j1.viscous == 0.1 and j1.coulomb_velocity == math.radians(0.5)
    assert (j1.coulomb, j1.stribeck, j1.stribeck_velocity) == (0.0, 0.0, 1e-2)
    assert (j1.rotor_inertia, j1.gear_ratio) == (0.0, 1.0)
    np.testing.assert_array_equal(robot.viscous, [0.8, 0.1])
    np.testing.assert_array_equal(robot.gear_ratio, [101.0, 1.0])
    np.testing.assert_array_equal(robot.armature, [101.0**2 * 3.3e-5, 0.0])
    text = toml.dumps(robot)
    assert "rotor_inertia" in text and "gear_ratio" in text
    back = _load(text, tmp_path)
    for key in ("viscous", "coulomb", "coulomb_velocity", "stribeck", "stribeck_velocity"):
        np.testing.assert_array_equal(getattr(back, key), getattr(robot, key))
    np.testing.assert_array_equal(back.rotor_inertia, robot.rotor_inertia)
    np.testing.assert_array_equal(back.gear_ratio, robot.gear_ratio)
    assert toml.dumps(back) == text
    q, qd, qdd = np.array([0.3, 0.1]), np.array([0.7, -0.2]), np.array([1.0, 2.0])
    np.testing.assert_array_equal(back.rnea(q, qd, qdd), robot.rnea(q, qd, qdd))
    # Defaults are not written; a converted robot keeps its drives.
    assert "viscous" not in toml.dumps(armlab.load("prrr"))
    np.testing.assert_array_equal(robot.to_convention("standard").armature, robot.armature)


@pytest.mark.parametrize(
    ("extra", "key", "message"),
    [
        ("viscous = -0.1", "joint[1].viscous", ">= 0"),
        ("coulomb = -1", "joint[1].coulomb", ">= 0"),
        ("stribeck = -1", "joint[1].stribeck", ">= 0"),
        ("rotor_inertia = -1e-6", "joint[1].rotor_inertia", ">= 0"),
        ("coulomb_velocity = 0", "joint[1].coulomb_velocity", "> 0"),
        ("stribeck_velocity_deg = -1", "joint[1].stribeck_velocity_deg", "> 0"),
        ("gear_ratio = 0.0", "joint[1].gear_ratio", "> 0"),
        ("viscous = inf", "joint[1].viscous", "finite"),
        ("gear_ratio = nan", "joint[1].gear_ratio", "finite"),
        ('coulomb = "high"', "joint[1].coulomb", "number"),
        ("viscous_deg = 1.0", "joint[1].viscous_deg", "SI"),
    ],
)
def test_toml_drive_validation(tmp_path, extra, key, message):
    with pytest.raises((ModelError, ParseError)) as e:
        _load(DRIVE_TOML.format(extra=extra), tmp_path)
    text = str(e.value)
    assert "one.toml" in text and key in text and message in text, text


def test_core_validates_drive_arrays():
    robot = armlab.load("prrr")
    with pytest.raises(ModelError, match="joint 2: gear_ratio must be finite and > 0"):
        with_drives(robot, gear_ratio=[1.0, 1.0, -2.0, 1.0])
    with pytest.raises(ModelError, match="joint 0: viscous must be finite and >= 0"):
        with_drives(robot, viscous=[math.nan, 0.0, 0.0, 0.0])
