"""The parts of a robot description: DH rows (:class:`DHRow`), joints with their drives
(:class:`Joint`), links with their mass properties (:class:`Link`), the checks that build them, and
small SE(3) helpers (numpy; for descriptions, not hot paths).

>>> from armlab.model.parts import DHRow
>>> DHRow(0.5, 0.0, 0.0, 0.0, 0.0, "revolute").transform("standard", 0.0)[:3, 3].tolist()
[0.5, 0.0, 0.0]
"""

from __future__ import annotations

import math
import sys
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from armlab import _arrays
from armlab.errors import ArmlabError, ModelError, ShapeError
from armlab.model import design as _design

__all__ = [
    "DRIVE_DEFAULTS",
    "INERTIA_MODES",
    "JOINT_TYPES",
    "DHRow",
    "Frame",
    "Joint",
    "Link",
    "align_z",
    "check_inertial",
    "inertia_fault",
    "nearest_physical_inertia",
    "dh_row",
    "general_joint",
    "joint_motion",
    "payload_mass_properties",
    "pose_matrix",
    "rpy_of",
    "settle_inertia",
    "warn",
    "xyz_rpy",
]

JOINT_TYPES = ("revolute", "prismatic")
#: Joint kinds of robot files that armlab refuses: it models fixed-base arms.
UNSUPPORTED_JOINTS = ("floating", "planar", "ball", "free", "spherical")


def unsupported_joint(name: str, kind: str) -> str:
    """The message for a joint of a kind armlab does not model (floating, planar, ball, free)."""
    return (
        f"armlab models fixed-base arms of revolute and prismatic joints; joint {name!r} is {kind}"
    )


# ----------------------------------------------------------------------------------------------------
# small SE(3) helpers (numpy; used for descriptions, not in hot paths)


def _rotation(a: float, rows: slice) -> np.ndarray:
    """The (4, 4) rotation by ``a`` (rad) in the plane of the coordinates ``rows``."""
    c, s = math.cos(a), math.sin(a)
    t = np.eye(4)
    t[rows, rows] = ((c, -s), (s, c))
    return t


def _rot_x(a: float) -> np.ndarray:
    return _rotation(a, slice(1, 3))


def _rot_z(a: float) -> np.ndarray:
    return _rotation(a, slice(0, 2))


def _trans(x: float, y: float, z: float) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = (x, y, z)
    return t


def pose_matrix(xyz: Sequence[float] = (0, 0, 0), rpy: Sequence[float] = (0, 0, 0)) -> np.ndarray:
    """The (4, 4) transform with translation ``xyz`` (m) and rotation ``Rz(yaw) Ry(pitch) Rx(roll)``
    from ``rpy = (roll, pitch, yaw)`` (rad), as in URDF."""
    t = np.eye(4)
    t[:3, :3] = _design.rpy_to_matrix(rpy)
    t[:3, 3] = xyz
    return t


def rpy_of(r: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw (rad) of a rotation ``R = Rz(yaw) Ry(pitch) Rx(roll)``, shape (3,).
    At pitch = +-pi/2 (gimbal lock) roll is set to 0 and yaw carries the whole rotation."""
    r = np.asarray(r, dtype=float)[:3, :3]
    sp = -r[2, 0]
    pitch = math.atan2(sp, math.hypot(r[0, 0], r[1, 0]))
    if math.hypot(r[0, 0], r[1, 0]) < 1e-12:
        roll = 0.0
        yaw = math.atan2(-r[0, 1], r[1, 1])
    else:
        roll = math.atan2(r[2, 1], r[2, 2])
        yaw = math.atan2(r[1, 0], r[0, 0])
    return np.array([roll, pitch, yaw])


def xyz_rpy(m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(xyz (3,) m, rpy (3,) rad)`` of a rigid transform (4, 4), the inverse of :func:`pose_matrix`
    (to rounding)."""
    m = np.asarray(m, dtype=float)
    return m[:3, 3].copy(), rpy_of(m)


def joint_motion(joint_type: str, value: float) -> np.ndarray:
    """``RotZ(value)`` (rad) for a revolute joint, ``TransZ(value)`` (m) for a prismatic one, (4, 4)."""
    return _rot_z(value) if joint_type == "revolute" else _trans(0.0, 0.0, value)


def unit_axis(axis: Any, what: str) -> np.ndarray:
    """The unit vector (3,) along ``axis`` (3,), any finite non-zero direction. The vector is scaled
    by its largest component before its norm is taken, so that neither ``1e200 1e200 0`` (whose norm
    overflows to inf) nor ``1e-200 0 0`` (whose square underflows to 0) loses its direction. Raises
    :class:`ModelError` naming ``what`` for a vector that is not 3 finite numbers or is zero."""
    try:
        a = np.asarray(axis, dtype=float)
    except (TypeError, ValueError):
        raise ModelError(f"{what}: expected an axis of 3 numbers, got {axis!r}") from None
    if a.shape != (3,):
        raise ModelError(f"{what}: expected an axis of 3 numbers, got shape {a.shape}")
    if not np.isfinite(a).all():
        raise ModelError(f"{what}: expected a finite axis, got {a.tolist()}")
    big = float(np.abs(a).max())
    if big == 0.0:
        raise ModelError(f"{what}: expected a non-zero axis, got {a.tolist()}")
    scaled = a / big  # largest component +-1: the norm is in [1, sqrt(3)]
    return scaled / float(np.linalg.norm(scaled))


def align_z(axis: np.ndarray) -> np.ndarray:
    """A rotation (3, 3) that maps +z onto the unit vector ``axis`` (Rodrigues' formula)."""
    z = np.array([0.0, 0.0, 1.0])
    c = float(z @ axis)
    v = np.cross(z, axis)
    if float(v @ v) == 0.0:  # along z exactly: no turn, or a half turn about x
        return np.eye(3) if c > 0.0 else np.diag([1.0, -1.0, -1.0])
    k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    # Rodrigues: R = I + K + K^2 / (1 + c), with K^2 = |v|^2 (u u^T - I) for u the unit vector along
    # v. The factor g = |v|^2 / (1 + c) = 1 - c is taken as |v|^2 / (1 + c) near +z (1 - c would
    # cancel) and as 1 - c near -z (1 + c would cancel); u is found from v scaled by its largest
    # component, so that a tiny v (whose square underflows) keeps its direction
    vs = v / float(np.abs(v).max())
    u = vs / float(np.linalg.norm(vs))
    g = float(v @ v) / (1.0 + c) if c >= 0.0 else 1.0 - c
    return np.eye(3) + k + g * (np.outer(u, u) - np.eye(3))


# ----------------------------------------------------------------------------------------------------
# the description


class DHRow(NamedTuple):
    """One DH row. Lengths in m, angles in rad. For the modified convention ``a`` and ``alpha`` are
    ``a_{i-1}`` and ``alpha_{i-1}``. The joint variable (``theta`` of a revolute joint, ``d`` of a
    prismatic one) is ``q_i + offset`` and its entry here is 0."""

    a: float
    alpha: float
    d: float
    theta: float
    offset: float
    joint_type: str

    def transform(self, convention: str, q: float) -> np.ndarray:
        """The (4, 4) transform T_{i-1,i} of this row at joint value ``q``.

        modified: ``RotX(alpha) TransX(a) RotZ(theta) TransZ(d)``;
        standard: ``RotZ(theta) TransZ(d) TransX(a) RotX(alpha)``."""
        theta, d = self.theta, self.d
        if self.joint_type == "revolute":
            theta = q + self.offset
        else:
            d = q + self.offset
        if convention == "modified":
            return _rot_x(self.alpha) @ _trans(self.a, 0, 0) @ _rot_z(theta) @ _trans(0, 0, d)
        if convention == "standard":
            return _rot_z(theta) @ _trans(0, 0, d) @ _trans(self.a, 0, 0) @ _rot_x(self.alpha)
        raise ModelError(f"convention: expected 'modified' or 'standard', got {convention!r}")

    def split(self, convention: str) -> tuple[np.ndarray, np.ndarray]:
        """``(pre, post)`` with ``T_{i-1,i}(q) = pre @ Motion_z(q + offset) @ post`` (RotZ and TransZ
        commute, so each row splits exactly)."""
        fixed_z = _trans(0, 0, self.d) if self.joint_type == "revolute" else _rot_z(self.theta)
        x_part = _rot_x(self.alpha) @ _trans(self.a, 0, 0)
        if convention == "modified":
            return x_part @ fixed_z, np.eye(4)
        return np.eye(4), fixed_z @ x_part


@dataclass(frozen=True, eq=False)
class Joint:
    """One joint. ``pre`` (4, 4) places the joint frame in the previous link frame, the joint moves about
    or along its z axis by ``q + offset``, and ``post`` (4, 4) places link frame i in the joint frame.

    Drive parameters (SI, per joint): friction ``viscous * qd + (coulomb + stribeck *
    exp(-(qd / stribeck_velocity)^2)) * tanh(qd / coulomb_velocity)`` opposing motion, and a motor of
    ``rotor_inertia`` (kg m^2 at the motor) behind ``gear_ratio``, whose reflected inertia
    :attr:`armature` ``= gear_ratio^2 * rotor_inertia`` adds to the mass matrix diagonal."""

    name: str
    type: str
    limits: np.ndarray  # (2,) m or rad
    velocity_limit: float = math.inf  # m/s or rad/s
    effort_limit: float = math.inf  # N or N m
    dh: DHRow | None = None
    offset: float = 0.0
    pre: np.ndarray = field(default_factory=lambda: np.eye(4))
    post: np.ndarray = field(default_factory=lambda: np.eye(4))
    # general convention only: the joint placement and axis as written
    xyz: tuple[float, float, float] | None = None
    rpy: tuple[float, float, float] | None = None
    axis: tuple[float, float, float] | None = None
    viscous: float = 0.0  # N s/m or N m s/rad
    coulomb: float = 0.0  # N or N m
    coulomb_velocity: float = 1e-3  # m/s or rad/s
    stribeck: float = 0.0  # N or N m, extra static friction
    stribeck_velocity: float = 1e-2  # m/s or rad/s
    rotor_inertia: float = 0.0  # kg m^2 at the motor
    gear_ratio: float = 1.0  # motor speed / joint speed
    # general convention only: the link frame in the frame moved by the joint (None: identity),
    # as (xyz, rpy); what a DH joint's fixed part after the motion becomes in a general tree
    post_xyz_rpy: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None

    @property
    def armature(self) -> float:
        """Reflected rotor inertia ``gear_ratio^2 * rotor_inertia`` (kg m^2, or kg if prismatic)."""
        return self.gear_ratio**2 * self.rotor_inertia

    def friction(self, qd: Any) -> Any:
        """Friction torque (or force) at joint velocity ``qd``, with its sign (it opposes motion)."""
        qd = np.asarray(qd, dtype=float)
        level = self.coulomb + self.stribeck * np.exp(-((qd / self.stribeck_velocity) ** 2))
        return self.viscous * qd + level * np.tanh(qd / self.coulomb_velocity)


#: The drive parameters of a :class:`Joint`, with their defaults.
DRIVE_DEFAULTS = {
    "viscous": 0.0,
    "coulomb": 0.0,
    "coulomb_velocity": 1e-3,
    "stribeck": 0.0,
    "stribeck_velocity": 1e-2,
    "rotor_inertia": 0.0,
    "gear_ratio": 1.0,
}


@dataclass(frozen=True, eq=False)
class Link:
    """A moving body: mass (kg), centre of mass ``com`` (3,) m in its link frame, ``inertia`` (3, 3)
    kg m^2 about the CoM in link axes, and its geometry ``shapes``. ``explicit`` is True when the mass
    properties were given as numbers rather than computed from the shapes."""

    name: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    shapes: tuple[_design.Shape, ...] = ()
    explicit: bool = True
    #: True when the inertia was taken as given, unchecked (``load_urdf(..., inertia="accept")``):
    #: the compiled model must then be built with the core's ``accept_inertia``.
    accepted: bool = False


@dataclass(frozen=True, eq=False)
class Frame:
    """A named frame fixed to a body: ``parent`` is the name of a link (or of the base) and ``pose``
    (4, 4) the frame's pose in that link's frame (frame 0 for the base), ``T_parent_frame``.

    >>> import numpy as np
    >>> Frame("camera", "link2", np.eye(4)).parent
    'link2'
    """

    name: str
    parent: str
    pose: np.ndarray = field(default_factory=lambda: np.eye(4))

    def __post_init__(self) -> None:
        pose = _arrays.matrix(self.pose, (4, 4), f"frame {self.name!r} pose").copy()
        pose.flags.writeable = False
        object.__setattr__(self, "pose", pose)


def general_joint(
    name: str,
    joint_type: str,
    limits: Any,
    xyz: Sequence[float],
    rpy: Sequence[float],
    axis: Sequence[float],
    *,
    velocity_limit: float = math.inf,
    effort_limit: float = math.inf,
    offset: float = 0.0,
    post_xyz_rpy: tuple[Sequence[float], Sequence[float]] | None = None,
    **drive: float,
) -> Joint:
    """A joint of the general convention: placed at ``pose_matrix(xyz, rpy)`` (m, rad) in the parent
    link frame, moving about (revolute) or along (prismatic) ``axis`` (3,) (any non-zero direction,
    normalised) by ``q + offset``; the link frame is the moved frame, or ``post_xyz_rpy = (xyz, rpy)``
    in it. ``limits`` (2,) m or rad; ``drive``: the :data:`DRIVE_DEFAULTS` keywords."""
    align = np.eye(4)
    align[:3, :3] = align_z(unit_axis(axis, f"joint {name!r}"))
    a = np.asarray(axis, dtype=float)
    post = align.T.copy()
    post_t = None
    if post_xyz_rpy is not None:
        pxyz, prpy = (tuple(float(v) for v in x) for x in post_xyz_rpy)
        post_t = (pxyz, prpy)
        post = post @ pose_matrix(pxyz, prpy)
    return Joint(
        name,
        joint_type,
        np.asarray(limits, dtype=float).copy(),
        velocity_limit,
        effort_limit,
        dh=None,
        offset=float(offset),
        pre=pose_matrix(xyz, rpy) @ align,
        post=post,
        xyz=tuple(float(v) for v in xyz),
        rpy=tuple(float(v) for v in rpy),
        axis=tuple(float(v) for v in a),
        post_xyz_rpy=post_t,
        **drive,
    )


def as_general(joint: Joint, placement: np.ndarray | None = None) -> Joint:
    """``joint`` in the general convention, placed at ``placement @ pre`` (``placement`` (4, 4): the
    old parent link frame in the new one; None: where it is). A DH joint becomes a z-axis joint with
    its fixed part after the motion kept as ``post_xyz_rpy``; the motion is unchanged."""
    x = np.eye(4) if placement is None else np.asarray(placement, dtype=float)
    drive = {k: getattr(joint, k) for k in DRIVE_DEFAULTS}
    common = dict(
        velocity_limit=joint.velocity_limit, effort_limit=joint.effort_limit, offset=joint.offset
    )
    if joint.xyz is None:  # a DH joint: pre and post as they are, axis z
        xyz, rpy = xyz_rpy(x @ joint.pre)
        post = None if np.array_equal(joint.post, np.eye(4)) else xyz_rpy(joint.post)
        return general_joint(
            joint.name, joint.type, joint.limits, xyz, rpy, (0.0, 0.0, 1.0),
            post_xyz_rpy=post, **common, **drive,
        )  # fmt: skip
    if placement is None:
        return joint
    xyz, rpy = xyz_rpy(x @ pose_matrix(joint.xyz, joint.rpy))
    return general_joint(
        joint.name, joint.type, joint.limits, xyz, rpy, joint.axis,
        post_xyz_rpy=joint.post_xyz_rpy, **common, **drive,
    )  # fmt: skip


# ----------------------------------------------------------------------------------------------------
# checks


def dh_row(r: Any, joint_type: str | None, where: str) -> DHRow:
    """A checked :class:`DHRow` from a DHRow, a dict (keys ``a, alpha, d, theta, offset, type``) or a
    sequence ``(a, alpha, d, theta[, offset])`` with ``joint_type``; ``where`` names it in errors."""
    if isinstance(r, DHRow):
        row = r
    elif isinstance(r, Mapping):
        jt = r.get("type", r.get("joint_type", joint_type))
        row = DHRow(
            float(r.get("a", 0.0)),
            float(r.get("alpha", 0.0)),
            float(r.get("d", 0.0)),
            float(r.get("theta", 0.0)),
            float(r.get("offset", 0.0)),
            str(jt),
        )
    else:
        vals = [float(v) for v in r]
        if len(vals) not in (4, 5):
            raise ShapeError(
                f"{where}: expected (a, alpha, d, theta[, offset]), got {len(vals)} values"
            )
        offset = vals[4] if len(vals) == 5 else 0.0
        row = DHRow(vals[0], vals[1], vals[2], vals[3], offset, str(joint_type))
    if row.joint_type not in JOINT_TYPES:
        raise ModelError(
            f"{where}: joint type must be 'revolute' or 'prismatic', got {row.joint_type!r}"
        )
    vals = (row.a, row.alpha, row.d, row.theta, row.offset)
    if not all(math.isfinite(v) for v in vals):
        raise ModelError(f"{where}: DH entries must be finite, got {vals}")
    var, val = ("theta", row.theta) if row.joint_type == "revolute" else ("d", row.d)
    if val != 0.0:
        raise ModelError(
            f"{where}.{var}: {var} is the variable of this {row.joint_type} joint and must be 0 in the "
            f"table, got {val}; put a constant into offset instead"
        )
    return row


def check_inertial(mass: float, com: np.ndarray, inertia: np.ndarray, where: str) -> None:
    """Raises ModelError unless the body is physical: finite, mass >= 0 kg (zero-mass bodies and
    point masses are allowed; whether the mass matrix stays positive definite is the model's
    check), inertia symmetric, positive semi-definite and meeting the triangle inequality of its
    principal moments (tolerance 1e-9 of the largest)."""
    if not math.isfinite(mass) or mass < 0:
        raise ModelError(
            f"{where}.mass: expected a mass >= 0 kg, got {mass}; give the link its mass in kg"
        )
    if not np.isfinite(com).all():
        raise ModelError(f"{where}.com: expected finite numbers, got {com.tolist()}")
    if not np.isfinite(inertia).all():
        raise ModelError(f"{where}.inertia: expected finite numbers, got {inertia.tolist()}")
    scale = max(float(np.abs(inertia).max()), 1e-300)
    if np.abs(inertia - inertia.T).max() > 1e-9 * scale:
        raise ModelError(f"{where}.inertia: expected a symmetric matrix, got {inertia.tolist()}")
    reason = inertia_fault(inertia)
    if reason:
        raise ModelError(
            f"{where}.inertia: {reason}; correct it (a URDF also loads with inertia='repair' or 'accept')"
        )


#: What to do about a non-physical inertia (the end of each such message).
INERTIA_HINT = (
    "correct it in the file, or load with inertia='repair' (the nearest physical inertia, with a "
    "warning) or inertia='accept' (as given)"
)
#: The ways of reading a non-physical inertia: an error, the nearest physical one, as given.
INERTIA_MODES = ("strict", "repair", "accept")


def inertia_fault(inertia: np.ndarray) -> str:
    """Why the symmetric (3, 3) ``inertia`` (kg m^2) is not a rigid body's, or ``""``: a principal
    moment below zero, or ``I1 + I2 < I3`` (each beyond 1e-9 of the largest moment)."""
    p = np.sort(np.linalg.eigvalsh(0.5 * (inertia + inertia.T)))
    tol = 1e-9 * max(float(np.abs(p).max()), 1e-300)
    if p[0] < -tol:
        return (
            f"expected a positive semi-definite inertia, but its principal moments are "
            f"{p.tolist()} kg m^2"
        )
    if p[0] + p[1] < p[2] - tol:
        return (
            f"principal moments {p.tolist()} kg m^2 break the triangle inequality I1 + I2 >= I3 "
            "(no rigid body has them)"
        )
    return ""


# Normals of the triangle inequalities p_j + p_k - p_i >= 0 on the principal moments p (3,); they
# imply p >= 0 (adding two of them gives 2 p_k >= 0).
_TRIANGLE = np.ones((3, 3)) - 2 * np.eye(3)


def nearest_physical_inertia(inertia: np.ndarray) -> np.ndarray:
    """The physical inertia nearest to the symmetric (3, 3) ``inertia`` in the Frobenius norm.

    The physical inertias are the symmetric matrices whose principal moments ``p`` meet the three
    triangle inequalities ``p_j + p_k >= p_i`` (which imply ``p >= 0``): a convex set that depends on
    the eigenvalues alone and is symmetric in them. For such a set the nearest point keeps the
    principal axes and moves only the moments (von Neumann's trace inequality: ``|A - B|_F >=
    |eig(A) - eig(B)|`` for sorted eigenvalues, with equality for common axes), so the answer is
    ``R diag(p*) R^T`` with ``p*`` the Euclidean projection of ``p`` onto the polyhedral cone
    ``{p : p_j + p_k >= p_i}``. That projection is found exactly by trying every set of active
    inequalities (8 sets: the projection onto each face's subspace, kept if it is feasible) and
    taking the nearest feasible one. A physical inertia comes back unchanged (to rounding)."""
    s = 0.5 * (np.asarray(inertia, dtype=float) + np.asarray(inertia, dtype=float).T)
    p, r = np.linalg.eigh(s)
    best, dist = np.zeros(3), float(p @ p)  # all three active: the origin
    for mask in range(7):
        a = _TRIANGLE[[k for k in range(3) if mask >> k & 1]]
        x = p - a.T @ np.linalg.solve(a @ a.T, a @ p) if len(a) else p
        if (_TRIANGLE @ x >= -1e-15 * max(1.0, float(np.abs(p).max()))).all():
            d = float((x - p) @ (x - p))
            if d < dist:
                best, dist = x, d
    return (r * best) @ r.T


def settle_inertia(inertia: np.ndarray, mode: str, where: str) -> np.ndarray:
    """``inertia`` (3, 3) kg m^2 as read under ``mode`` (:data:`INERTIA_MODES`): a physical one as
    it is; a non-physical one an error naming ``where`` ("strict"), the nearest physical one with a
    warning saying how far it moved ("repair", :func:`nearest_physical_inertia`), or as given
    ("accept")."""
    if mode not in INERTIA_MODES:
        raise ModelError(f"inertia: expected one of {INERTIA_MODES}, got {mode!r}")
    reason = inertia_fault(inertia)
    if not reason or mode == "accept":
        return inertia
    if mode == "strict":
        raise ModelError(f"{where}: {reason}; {INERTIA_HINT}")
    fixed = nearest_physical_inertia(inertia)
    moved = float(np.linalg.norm(fixed - inertia))
    size = max(float(np.linalg.norm(inertia)), 1e-300)
    warn(
        f"{where}: {reason}; replaced by the nearest physical inertia (principal moments "
        f"{np.linalg.eigvalsh(fixed).tolist()} kg m^2), which moved it by {moved:.3g} kg m^2 in the "
        f"Frobenius norm ({moved / size:.3g} of its size); correct the file to silence this"
    )
    return fixed


_PACKAGE = str(Path(__file__).resolve().parents[1])


def warn(msg: str) -> None:
    """A ``UserWarning`` attributed to the first caller outside armlab (the user's ``load`` call)."""
    level, f = 1, sys._getframe(0)
    while f is not None and f.f_code.co_filename.startswith(_PACKAGE):
        level, f = level + 1, f.f_back
    warnings.warn(msg, UserWarning, stacklevel=level)


def payload_mass_properties(mass: float, com: Any, inertia: Any) -> _design.MassProperties:
    """A rigid payload's mass properties, checked: ``mass`` (kg, > 0), ``com`` (3,) m and
    ``inertia`` (3, 3) kg m^2 about the CoM (None: a point mass), positive semi-definite and meeting
    the triangle inequality. Raises :class:`ModelError` naming the value that is not physical."""
    try:
        m = _arrays.positive(mass, "payload mass", unit="kg")
    except ArmlabError as e:
        raise ModelError(str(e)) from None
    c = _arrays.matrix(com, (3,), "payload com")
    inertia_p = (
        np.zeros((3, 3)) if inertia is None else _arrays.matrix(inertia, (3, 3), "payload inertia")
    )
    if np.abs(inertia_p - inertia_p.T).max() > 1e-12 * max(1.0, np.abs(inertia_p).max()):
        raise ModelError("payload inertia: expected a symmetric matrix")
    p = np.sort(np.linalg.eigvalsh(inertia_p))
    if p[0] < -1e-12 * max(1.0, p[-1]) or p[0] + p[1] < p[2] * (1 - 1e-9) - 1e-15:
        raise ModelError(
            f"payload inertia: principal moments {p.tolist()} kg m^2 are not those of a rigid body"
        )
    return _design.MassProperties(m, c, inertia_p)


def combine_parts(parts: Sequence[_design.MassProperties]) -> _design.MassProperties:
    """The mass properties of rigidly joined parts in one frame (:func:`armlab.model.design.combine`),
    zero-mass parts included: parts of zero total mass give mass 0, the CoM at the origin and the
    sum of their inertias (a massless part has no parallel-axis term)."""
    if len(parts) == 1:
        return parts[0]
    if sum(p.mass for p in parts) > 0:
        return _design.combine(parts)
    inertia = sum((np.asarray(p.inertia, dtype=float) for p in parts), np.zeros((3, 3)))
    return _design.MassProperties(0.0, np.zeros(3), inertia)


def check_moving_masses(
    links: Sequence[Link], parents: Sequence[int], coordinate: Sequence[int], names: Sequence[str]
) -> None:
    """Raises ModelError naming the first joint whose motion moves no mass and no inertia: every
    body of its subtree has zero mass and zero inertia, so the mass matrix would be singular there.
    ``coordinate[i]``: the coordinate joint ``i`` follows (a mimic joint shares its source's), so a
    coordinate is refused only when none of its joints moves anything. (The core's build checks the
    inertia about each axis as well; this check names the joint.)"""
    empty = [link.mass == 0 and not np.any(link.inertia) for link in links]
    for i in range(len(links) - 1, -1, -1):  # children after parents: fold them upwards
        if parents[i] >= 0 and not empty[i]:
            empty[parents[i]] = False
    for c in dict.fromkeys(coordinate):
        joints = [i for i, k in enumerate(coordinate) if k == c]
        if all(empty[i] for i in joints):
            i = joints[-1]
            raise ModelError(
                f"joint {names[i]!r}: the link it moves ({links[i].name!r}) and everything it "
                "carries have no mass and no inertia, so the mass matrix is singular; give that link "
                "an <inertial> (a mass, or an inertia about the joint's axis), or make the joint "
                "fixed"
            )
