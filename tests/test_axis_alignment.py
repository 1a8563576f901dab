"""The rotation that takes +z onto a joint's axis (``armlab.model.parts.align_z``) stays a rotation
to rounding for every axis, including axes a hair away from -z, where Rodrigues' ``1 / (1 + c)``
cancels: it agrees with the same rotation in exact arithmetic (SymPy, rational axes) to 1e-15, and
a URDF joint whose axis is 4e-4 off -z loads and has Pinocchio's forward kinematics."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from hypothesis import example, given, settings
from hypothesis import strategies as st

import armlab
from armlab.model.parts import align_z
from armlab.symbolic.tree import align_z as align_z_exact

_tilt = st.one_of(st.just(0.0), st.floats(1e-300, 1.0), st.floats(-1.0, -1e-300))


@settings(max_examples=300, deadline=None)
@given(x=_tilt, y=_tilt, sign=st.sampled_from([1.0, -1.0]), scale=st.floats(1e-3, 1e3))
# a tilt whose square underflows to a subnormal number: |v|^2 nonzero, 2 / |v|^2 infinite
@example(x=0.0, y=8.379026244105224e-159, sign=-1.0, scale=1.0)
@example(x=0.0, y=8.379026244105224e-159, sign=1.0, scale=1.0)
def test_align_z_is_a_rotation_onto_the_axis(x, y, sign, scale):
    axis = np.array([x, y, sign])
    axis = axis / np.linalg.norm(axis)
    r = align_z(axis)
    assert np.abs(r.T @ r - np.eye(3)).max() < 4e-15
    assert abs(np.linalg.det(r) - 1.0) < 4e-15
    assert np.abs(r[:, 2] - axis).max() < 4e-16 * 4


@settings(max_examples=60, deadline=None)
@given(
    k=st.integers(1, 15),
    a=st.integers(-9, 9),
    b=st.integers(-9, 9),
    sign=st.sampled_from([1, -1]),
)
def test_align_z_matches_exact_arithmetic(k, a, b, sign):
    """Axes (a 10^-k, b 10^-k, sign): the float rotation against SymPy's exact one."""
    exact_axis = [sp.Rational(a, 10**k), sp.Rational(b, 10**k), sp.Integer(sign)]
    exact = np.array(align_z_exact(exact_axis).evalf(30), dtype=float)
    axis = np.array([float(v) for v in exact_axis])
    axis /= np.linalg.norm(axis)
    assert np.abs(align_z(axis) - exact).max() < 1e-15


@pytest.mark.peers
def test_a_urdf_axis_near_minus_z_loads_with_pinocchios_kinematics(tmp_path):
    pin = pytest.importorskip("pinocchio")
    urdf = """<robot name="near">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>
    <inertia ixx="0.01" iyy="0.02" izz="0.03" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0 0.2 0"/><mass value="2"/>
    <inertia ixx="0.02" iyy="0.01" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.3"/><axis xyz="0.0 -0.00039420872635600025 -0.9999999222997371"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.4 0 0" rpy="0.3 -0.2 0.1"/><axis xyz="1e-9 0 -1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
</robot>"""
    path = tmp_path / "near.urdf"
    path.write_text(urdf, encoding="utf-8")
    robot = armlab.load(path)
    model = pin.buildModelFromXML(urdf)
    data = model.createData()
    for q in np.random.default_rng(3).uniform(-3, 3, (20, 2)):
        pin.framesForwardKinematics(model, data, q)
        want = data.oMf[model.getFrameId("l2")].homogeneous
        np.testing.assert_allclose(robot.fk(q, frame="l2"), want, atol=1e-12)
        tau = pin.rnea(model, data, q, np.ones(2), np.ones(2))
        np.testing.assert_allclose(robot.rnea(q, np.ones(2), np.ones(2)), tau, atol=1e-11)
