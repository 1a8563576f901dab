"""Random DH chains for the property tests (Hypothesis), built in one place.

:func:`chains` draws a robot: 1 to ``max_joints`` joints in either DH convention, revolute and
prismatic (``kinds`` weights them: a kind listed twice is drawn twice as often), every DH constant and
offset random (lengths in [-1, 1] m, angles in [-pi, pi]), a random tool transform, and on request
masses, centres of mass and inertias, joint limits, a base transform and a gravity vector.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import strategies as st

import armlab
from armlab.model.design import rpy_to_matrix
from armlab.model.parts import pose_matrix

BOTH_KINDS = ("revolute", "prismatic")
#: Revolute joints twice as often as prismatic ones.
MOSTLY_REVOLUTE = ("revolute", "revolute", "prismatic")
#: The limits of ``limits="fixed"``: m for prismatic, rad for revolute joints.
FIXED_LIMITS = {"prismatic": (-0.5, 0.5), "revolute": (-2.5, 2.5)}


def _zero_or_at_least(lo, hi, small=1e-3):
    """0, or a float in [lo, hi] of magnitude >= small."""
    return st.one_of(st.just(0.0), st.floats(lo, hi).filter(lambda x: abs(x) >= small))


def random_inertia(draw, mass, ang):
    """A physical inertia (3, 3) kg m^2: ``R diag(Sy + Sz, Sx + Sz, Sx + Sy) R^T`` from positive
    second moments ``S`` (mass times [0.01, 0.5] m^2), so the triangle inequality holds, in random
    principal axes ``R``."""
    s = [mass * draw(st.floats(0.01, 0.5)) for _ in range(3)]
    r = rpy_to_matrix([draw(ang) for _ in range(3)])
    return r @ np.diag([s[1] + s[2], s[0] + s[2], s[0] + s[1]]) @ r.T


def _row(draw, kind, f, ang):
    """One DH row of a joint of ``kind``: its variable (theta or d) 0, everything else random."""
    return dict(
        a=draw(f),
        alpha=draw(ang),
        d=draw(f) if kind == "revolute" else 0.0,
        theta=draw(ang) if kind == "prismatic" else 0.0,
        offset=draw(f),
        type=kind,
    )


def _limits(draw, kind, limits):
    """``[lo, hi]`` of one joint: None (unlimited), "fixed" (:data:`FIXED_LIMITS`) or "random"
    (half the joints unlimited, the others a random interval)."""
    if limits == "fixed":
        return list(FIXED_LIMITS[kind])
    if limits == "random" and draw(st.booleans()):
        lo = draw(st.floats(-3.0, 0.0))
        return [lo, lo + draw(st.floats(0.1, 3.0))]
    return [-math.inf, math.inf]


@st.composite
def chains(
    draw,
    *,
    max_joints=7,
    min_joints=1,
    kinds=BOTH_KINDS,
    inertia=False,
    limits=None,
    base=False,
    gravity=False,
    clear_of_mujoco_snapping=False,
):
    """A random :class:`armlab.Robot` from a DH table.

    ``inertia``: random masses (0.1 to 10 kg), CoMs (within 0.5 m) and inertias
    (:func:`random_inertia`); ``limits``: None, "fixed" or "random" (see :func:`_limits`);
    ``base``: a random base transform; ``gravity``: a random gravity vector (each component within
    10 m/s^2). ``clear_of_mujoco_snapping``: lengths, angles and CoM coordinates are 0 or at least
    1e-3 in magnitude: MuJoCo moves an inertial frame that lies within 1e-6 of its body frame onto
    it (see armlab.io.mjcf), which changes the dynamics by up to ~1e-6 relative; a comparison would
    then measure MuJoCo's shortcut, not the export."""
    n = draw(st.integers(min_joints, max_joints))
    convention = draw(st.sampled_from(["modified", "standard"]))
    f, ang = st.floats(-1.0, 1.0), st.floats(-math.pi, math.pi)
    com = st.floats(-0.5, 0.5)
    if clear_of_mujoco_snapping:
        f, ang = _zero_or_at_least(-1.0, 1.0), _zero_or_at_least(-math.pi, math.pi)
        com = _zero_or_at_least(-0.5, 0.5)
    rows, lims, masses, coms, inertias = [], [], [], [], []
    for _ in range(n):
        kind = draw(st.sampled_from(kinds))
        rows.append(_row(draw, kind, f, ang))
        lims.append(_limits(draw, kind, limits))
        if inertia:
            m = draw(st.floats(0.1, 10.0))
            masses.append(m)
            coms.append([draw(com) for _ in range(3)])
            inertias.append(random_inertia(draw, m, ang))
    kw = {}
    if inertia:
        kw.update(masses=masses, coms=coms, inertias=np.array(inertias))
    kw["tool"] = pose_matrix([draw(f) for _ in range(3)], [draw(ang) for _ in range(3)])
    if base:
        kw["base"] = pose_matrix([draw(f) for _ in range(3)], [draw(ang) for _ in range(3)])
    if gravity:
        kw["gravity_vector"] = [draw(st.floats(-10.0, 10.0)) for _ in range(3)]
    if limits is not None:
        kw["limits"] = np.array(lims)
    return armlab.Robot.from_dh(rows, convention, **kw)
