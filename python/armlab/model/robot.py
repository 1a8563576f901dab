"""The robot model: a serial chain described by a DH table (standard or modified) or by general joint
placements, with links, limits, named poses and default gains.

>>> import armlab
>>> robot = armlab.load("prrr")
>>> robot.n, robot.joint_names
(4, ('d1', 'theta2', 'theta3', 'theta4'))

A :class:`Robot` is immutable. It builds its compiled core model (``armlab._core.Model``) once; the
kinematics methods (:meth:`Robot.fk`, :meth:`Robot.jacobian`, ...) take ``q`` of shape ``(n,)`` or a batch
``(N, n)`` and never mutate their inputs.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from armlab import _arrays
from armlab import ik as _ik
from armlab.errors import LimitError, ModelError, ShapeError, did_you_mean
from armlab.ik import IkBatchResult, IkResult
from armlab.model import design as _design
from armlab.model.compiled import CompiledMethod, bind_compiled

__all__ = [
    "DHRow",
    "Joint",
    "Link",
    "Robot",
    "align_z",
    "check_inertial",
    "dh_row",
    "pose_matrix",
    "rpy_of",
]

JOINT_TYPES = ("revolute", "prismatic")
CONVENTIONS = ("modified", "standard", "general")
DEFAULT_GRAVITY = (0.0, 0.0, -9.81)


# ----------------------------------------------------------------------------------------------------
# small SE(3) helpers (numpy; used for descriptions, not in hot paths)


def _rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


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


def align_z(axis: np.ndarray) -> np.ndarray:
    """A rotation (3, 3) that maps +z onto the unit vector ``axis`` (Rodrigues' formula)."""
    z = np.array([0.0, 0.0, 1.0])
    c = float(z @ axis)
    if c > 1 - 1e-15:
        return np.eye(3)
    if c < -1 + 1e-15:
        return np.diag([1.0, -1.0, -1.0])  # a half turn about x
    v = np.cross(z, axis)
    k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + k + k @ k / (1 + c)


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


# ----------------------------------------------------------------------------------------------------
# the robot


class Robot:
    """A serial robot arm. Build one with :func:`armlab.load` (a bundled name or a model file) or
    :meth:`Robot.from_dh`.

    Attributes: ``n`` joints; ``joint_names``, ``joint_types``; ``limits`` (n, 2) in SI; ``dh`` (a tuple
    of :class:`DHRow`, or None for a general chain); ``links`` (n :class:`Link`); ``tool`` (4, 4) T_n_P;
    ``base`` (4, 4) pose of frame 0 in the world; ``gravity_vector`` (3,) m/s^2 in frame 0; ``poses`` (name ->
    (n,) array); ``gains`` (controller name -> dict of arrays). Drive parameters, (n,) arrays in SI, one
    per :class:`Joint` field: ``viscous``, ``coulomb``, ``coulomb_velocity``, ``stribeck``,
    ``stribeck_velocity``, ``rotor_inertia``, ``gear_ratio``, and ``armature`` (the reflected rotor
    inertia on the mass matrix diagonal).

    Dynamics (DESIGN.md, convention 6), for a robot with inertial parameters (``has_inertia``)::

        tau = M(q) qdd + C(q, qd) qd + g(q) - J(q)^T f_tool   (+ armature qdd + friction(qd))

    ``M`` (n, n) by the composite-rigid-body algorithm (:meth:`mass_matrix`, Featherstone 2008,
    Table 6.2); ``C`` (n, n) Christoffel-consistent, so ``Mdot - 2C`` is skew-symmetric
    (:meth:`coriolis`); ``g`` (n,) the torque that holds the arm still against ``gravity_vector``
    (:meth:`gravity`), ``C qd + g`` is :meth:`bias`; ``f_tool`` (6,) a wrench ``[f; n]`` (N, N m) on
    the tool point in base axes, ``J`` the base Jacobian. Inverse dynamics is the recursive
    Newton-Euler algorithm (:meth:`rnea`, Table 5.1), forward dynamics the articulated-body algorithm
    (:meth:`forward_dynamics`, Table 7.1), which never inverts ``M``. Every method takes ``q``, ``qd``,
    ... of shape (n,) or batches (N, n); batches run on all cores. SI units; a prismatic joint's
    "torque" is a force in N.

    >>> import numpy as np, armlab
    >>> robot = armlab.load("prrr")
    >>> q = robot.pose("home")
    >>> tau = robot.gravity(q)                      # what the joints must apply to hold still
    >>> bool(np.allclose(robot.forward_dynamics(q, np.zeros(4), tau), 0.0))
    True
    """

    def __init__(
        self,
        *,
        name: str,
        convention: str,
        joints: Sequence[Joint],
        links: Sequence[Link] | None = None,
        tool: Any = None,
        base: Any = None,
        gravity_vector: Sequence[float] = DEFAULT_GRAVITY,
        description: str = "",
        source: str = "",
        units: str = "",
        poses: Mapping[str, Any] | None = None,
        gains: Mapping[str, Mapping[str, Any]] | None = None,
        base_shapes: Sequence[_design.Shape] = (),
        materials: Mapping[str, float] | None = None,
        experiments: Mapping[str, Mapping[str, Any]] | None = None,
        path: str | Path | None = None,
    ) -> None:
        if convention not in CONVENTIONS:
            raise ModelError(f"convention: expected one of {CONVENTIONS}, got {convention!r}")
        if len(joints) == 0:
            raise ModelError("a robot needs at least one joint")
        self.name = name
        self.description = description
        self.source = source
        self.units = units
        self.convention = convention
        self.path = Path(path) if path is not None else None
        self.joints: tuple[Joint, ...] = tuple(joints)
        self.n = len(self.joints)
        self.joint_names = tuple(j.name for j in self.joints)
        if len(set(self.joint_names)) != self.n:
            raise ModelError(f"joint names must be distinct, got {self.joint_names}")
        self.joint_types = tuple(j.type for j in self.joints)
        self.limits = np.array([j.limits for j in self.joints], dtype=float).reshape(self.n, 2)
        self.limits.flags.writeable = False
        self.velocity_limits = np.array([j.velocity_limit for j in self.joints], dtype=float)
        self.effort_limits = np.array([j.effort_limit for j in self.joints], dtype=float)
        drive = {
            k: np.array([getattr(j, k) for j in self.joints], dtype=float) for k in DRIVE_DEFAULTS
        }
        self.viscous = drive["viscous"]
        self.coulomb = drive["coulomb"]
        self.coulomb_velocity = drive["coulomb_velocity"]
        self.stribeck = drive["stribeck"]
        self.stribeck_velocity = drive["stribeck_velocity"]
        self.rotor_inertia = drive["rotor_inertia"]
        self.gear_ratio = drive["gear_ratio"]
        self.armature = self.gear_ratio**2 * self.rotor_inertia
        self.dh = None if convention == "general" else tuple(j.dh for j in self.joints)
        self.has_inertia = links is not None and len(links) > 0
        if links is None or len(links) == 0:
            links = [
                Link(f"link{i + 1}", 1e-9, np.zeros(3), np.eye(3) * 1e-12) for i in range(self.n)
            ]
        if len(links) != self.n:
            raise ModelError(f"expected one link per joint ({self.n}), got {len(links)} links")
        self.links: tuple[Link, ...] = tuple(links)
        self.tool = np.eye(4) if tool is None else _arrays.matrix(tool, (4, 4), "tool").copy()
        self.base = np.eye(4) if base is None else _arrays.matrix(base, (4, 4), "base").copy()
        self.gravity_vector = _arrays.matrix(gravity_vector, (3,), "gravity_vector").copy()
        self.base_shapes = tuple(base_shapes)
        self.materials = dict(materials or {})
        self.experiments = {k: dict(v) for k, v in (experiments or {}).items()}
        self.poses = {k: np.array(v, dtype=float) for k, v in (poses or {}).items()}
        for k, v in self.poses.items():
            if v.shape != (self.n,):
                raise ModelError(f"pose {k!r}: expected {self.n} joint values, got shape {v.shape}")
        self.gains = {
            c: {k: np.array(v, dtype=float) for k, v in g.items()} for c, g in (gains or {}).items()
        }
        for arr in (
            self.tool,
            self.base,
            self.gravity_vector,
            self.velocity_limits,
            self.effort_limits,
            self.armature,
            *drive.values(),
        ):
            arr.flags.writeable = False
        self._core = self._build_core()
        bind_compiled(self)

    # ------------------------------------------------------------------ construction

    def _build_core(self):
        from armlab import _core

        n = self.n
        try:
            return _core.Model(
                list(self.joint_types),
                np.array([j.pre for j in self.joints], dtype=float).reshape(n, 4, 4),
                np.array([j.post for j in self.joints], dtype=float).reshape(n, 4, 4),
                [float(j.offset) for j in self.joints],
                np.ascontiguousarray(self.limits),
                [float(v) for v in self.velocity_limits],
                [float(v) for v in self.effort_limits],
                [float(link.mass) for link in self.links],
                np.array([link.com for link in self.links], dtype=float).reshape(n, 3),
                np.array([link.inertia for link in self.links], dtype=float).reshape(n, 3, 3),
                np.ascontiguousarray(self.tool),
                [float(g) for g in self.gravity_vector],
                **{k: [float(v) for v in getattr(self, k)] for k in DRIVE_DEFAULTS},
            )
        except ModelError as e:
            where = f"{self.path}: " if self.path else ""
            raise ModelError(f"{where}{e}") from None

    @classmethod
    def from_dh(
        cls,
        dh: Iterable[Any],
        convention: str = "modified",
        *,
        joint_types: Sequence[str] | None = None,
        names: Sequence[str] | None = None,
        limits: Any = None,
        masses: Sequence[float] | None = None,
        coms: Any = None,
        inertias: Any = None,
        tool: Any = None,
        base: Any = None,
        gravity_vector: Sequence[float] = DEFAULT_GRAVITY,
        name: str = "robot",
        **kwargs: Any,
    ) -> Robot:
        """A robot from a DH table.

        ``dh``: rows as :class:`DHRow`, dicts with keys ``a, alpha, d, theta, offset, type``, or
        sequences ``(a, alpha, d, theta)`` with ``joint_types`` given separately. ``convention``:
        "modified" (``RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(theta_i) TransZ(d_i)``) or "standard"
        (``RotZ(theta_i) TransZ(d_i) TransX(a_i) RotX(alpha_i)``). ``limits``: (n, 2) in m / rad
        (default unlimited). ``masses`` (n,) kg, ``coms`` (n, 3) m and ``inertias`` (n, 3, 3) kg m^2
        about the CoM, in link frames (omit all three for a kinematics-only robot). ``tool``: (4, 4)
        T_n_P; ``base``: (4, 4) pose of frame 0 in the world; ``gravity_vector``: (3,) m/s^2 in frame
        0. Other keywords (``poses``, ``gains``, ``description``...) go to :class:`Robot`.

        >>> import math
        >>> arm = Robot.from_dh([(1.0, 0, 0, 0), (1.0, 0, 0, 0)], "standard",
        ...                     joint_types=["revolute", "revolute"])
        >>> arm.fk([0.0, math.pi / 2])[:3, 3].round(12).tolist()
        [1.0, 1.0, 0.0]
        """
        if convention not in ("modified", "standard"):
            raise ModelError(f"convention: expected 'modified' or 'standard', got {convention!r}")
        rows: list[DHRow] = []
        for i, r in enumerate(dh):
            jt = joint_types[i] if joint_types is not None else None
            rows.append(dh_row(r, jt, f"dh[{i}]"))
        n = len(rows)
        lim = (
            np.full((n, 2), [-math.inf, math.inf]) if limits is None else np.asarray(limits, float)
        )
        if lim.shape != (n, 2):
            raise ShapeError(f"limits: expected shape ({n}, 2), got {lim.shape}")
        joints = []
        for i, r in enumerate(rows):
            pre, post = r.split(convention)
            jname = names[i] if names is not None else f"q{i + 1}"
            joints.append(
                Joint(jname, r.joint_type, lim[i].copy(), dh=r, offset=r.offset, pre=pre, post=post)
            )
        links = None
        if masses is not None:
            m = np.asarray(masses, float).reshape(-1)
            c = np.zeros((n, 3)) if coms is None else np.asarray(coms, float)
            inertia = np.asarray(inertias, float) if inertias is not None else None
            if inertia is None:
                raise ModelError("inertias: required when masses are given (n, 3, 3) kg m^2")
            if m.shape != (n,) or c.shape != (n, 3) or inertia.shape != (n, 3, 3):
                raise ShapeError(
                    f"masses, coms, inertias: expected shapes ({n},), ({n}, 3), ({n}, 3, 3), "
                    f"got {m.shape}, {c.shape}, {inertia.shape}"
                )
            links = []
            for i in range(n):
                check_inertial(m[i], c[i], inertia[i], f"link[{i}]")
                links.append(Link(f"link{i + 1}", float(m[i]), c[i].copy(), inertia[i].copy()))
        return cls(
            name=name,
            convention=convention,
            joints=joints,
            links=links,
            tool=tool,
            base=base,
            gravity_vector=gravity_vector,
            **kwargs,
        )

    def to_dict(self) -> dict[str, Any]:
        """The description as plain data in SI keys: what the model file holds (``armlab.save``
        writes it as TOML)."""
        return _description(self)

    def equals(self, other: Robot, tol: float = 0.0) -> bool:
        """True when both robots have the same description (:meth:`to_dict`) to within ``tol``
        (absolute)."""
        return _same(self.to_dict(), other.to_dict(), tol)

    def with_payload(self, mass: float, com: Any = (0.0, 0.0, 0.0), inertia: Any = None) -> Robot:
        """The same robot carrying a rigid payload fixed to the tool: ``mass`` (kg, > 0) with its
        centre of mass ``com`` (3,) m in the tool frame P and ``inertia`` (3, 3) kg m^2 about that
        centre in tool axes (default: a point mass). The payload is merged into the last link by the
        parallel-axis theorem, so every dynamics method sees it. Returns a new robot."""
        m = float(mass)
        if not math.isfinite(m) or m <= 0:
            raise ModelError(f"payload mass: expected a mass > 0 kg, got {mass}")
        c = _arrays.matrix(com, (3,), "payload com")
        inertia_p = (
            np.zeros((3, 3))
            if inertia is None
            else _arrays.matrix(inertia, (3, 3), "payload inertia")
        )
        if np.abs(inertia_p - inertia_p.T).max() > 1e-12 * max(1.0, np.abs(inertia_p).max()):
            raise ModelError("payload inertia: expected a symmetric matrix")
        p = np.sort(np.linalg.eigvalsh(inertia_p))
        if p[0] < -1e-12 * max(1.0, p[-1]) or p[0] + p[1] < p[2] * (1 - 1e-9) - 1e-15:
            raise ModelError(
                f"payload inertia: principal moments {p.tolist()} kg m^2 are not those of a rigid body"
            )
        if not self.has_inertia:
            raise ModelError(f"{self.name}: a kinematics-only robot cannot carry a payload")
        r, t = self.tool[:3, :3], self.tool[:3, 3]
        last = self.links[-1]
        total = _design.combine(
            [
                _design.MassProperties(last.mass, last.com, last.inertia),
                _design.MassProperties(m, r @ c + t, r @ inertia_p @ r.T),
            ]
        )
        links = list(self.links[:-1]) + [
            Link(
                last.name,
                total.mass,
                np.array(total.com),
                np.array(total.inertia),
                last.shapes,
                True,
            )
        ]
        kw = {
            k: getattr(self, k)
            for k in ("description", "source", "units", "poses", "gains", "experiments")
        }
        return Robot(
            name=self.name,
            convention=self.convention,
            joints=self.joints,
            links=links,
            tool=self.tool,
            base=self.base,
            gravity_vector=self.gravity_vector,
            base_shapes=self.base_shapes,
            materials=self.materials,
            **kw,
        )

    def to_convention(self, convention: str) -> Robot:
        """The same robot described in the other DH convention, with identical tool kinematics.

        Standard -> modified is always exact: modified row i takes ``(alpha_{i-1}, a_{i-1})`` of the
        standard table (0 for i = 1) with ``theta_i, d_i, offset_i``, and the last standard
        ``TransX(a_n) RotX(alpha_n)`` moves into the tool. Modified -> standard is exact when the first
        row has ``alpha_0 = a_0 = 0`` (otherwise the standard frame 0 would have to move, and a
        :class:`ModelError` says so): standard row i takes ``(a_i, alpha_i)`` of modified row i + 1
        (0 for the last). In both directions the link frames differ by ``X_i = RotX(alpha_i)
        TransX(a_i)`` (standard frame i = modified frame i @ X_i), and the links' CoMs and inertias are
        re-expressed accordingly, so the dynamics are unchanged too."""
        if convention not in ("modified", "standard"):
            raise ModelError(f"convention: expected 'modified' or 'standard', got {convention!r}")
        if self.dh is None:
            raise ModelError(f"{self.name}: a general (non-DH) chain has no DH table to convert")
        if convention == self.convention:
            return self
        rows = self.dh
        if convention == "modified":
            shifted = [(0.0, 0.0)] + [(r.a, r.alpha) for r in rows[:-1]]
            x = [_rot_x(r.alpha) @ _trans(r.a, 0, 0) for r in rows]  # std frame i in mod frame i
            tool = x[-1] @ self.tool
            to_new = x  # pose of the old (standard) frame i in the new (modified) frame i
        else:
            if rows[0].a != 0.0 or rows[0].alpha != 0.0:
                raise ModelError(
                    f"{self.name}: no exact standard-DH form: the first modified row has "
                    f"a_0 = {rows[0].a}, alpha_0 = {rows[0].alpha}, a fixed transform before joint 1 "
                    "that the standard convention cannot place without moving frame 0"
                )
            shifted = [(r.a, r.alpha) for r in rows[1:]] + [(0.0, 0.0)]
            x = [_rot_x(al) @ _trans(a, 0, 0) for a, al in shifted]  # std frame i in mod frame i
            tool = self.tool
            to_new = [np.linalg.inv(xi) for xi in x]  # pose of the old (mod) frame in the new (std)
        new_rows = [
            DHRow(a, al, r.d, r.theta, r.offset, r.joint_type) for (a, al), r in zip(shifted, rows)
        ]
        joints = []
        for j, row in zip(self.joints, new_rows):
            pre, post = row.split(convention)
            joints.append(
                Joint(
                    j.name,
                    j.type,
                    j.limits.copy(),
                    j.velocity_limit,
                    j.effort_limit,
                    dh=row,
                    offset=row.offset,
                    pre=pre,
                    post=post,
                    **{k: getattr(j, k) for k in DRIVE_DEFAULTS},
                )
            )
        links = None
        if self.has_inertia:
            links = []
            for link, t in zip(self.links, to_new):
                r = t[:3, :3]
                shapes = tuple(
                    _design.Shape(
                        s.kind, dict(s.dims), t @ s.pose, s.density, s.material, s.inertial
                    )
                    for s in link.shapes
                )
                links.append(
                    Link(
                        link.name,
                        link.mass,
                        r @ link.com + t[:3, 3],
                        r @ link.inertia @ r.T,
                        shapes,
                        explicit=True,
                    )
                )
        return Robot(
            name=self.name,
            convention=convention,
            joints=joints,
            links=links,
            tool=tool,
            base=self.base,
            gravity_vector=self.gravity_vector,
            description=self.description,
            source=self.source,
            units=self.units,
            poses=self.poses,
            gains=self.gains,
            base_shapes=self.base_shapes,
            materials=self.materials,
            experiments=self.experiments,
        )

    def step_experiment(self, name: str = "step") -> dict[str, Any]:
        """The model's named step experiment (``[experiment.NAME]`` in its file), resolved: ``q0`` (n,)
        the start, ``goal`` (n,) = q0 + step, ``t_step`` (s), ``duration`` (s), ``dt`` (s)."""
        if name not in self.experiments:
            hint = did_you_mean(name, self.experiments)
            raise ModelError(
                f"{self.name}: no experiment named {name!r}{hint}; experiments: {sorted(self.experiments)}"
            )
        e = self.experiments[name]
        q0 = (
            self.pose(e["start"])
            if isinstance(e["start"], str)
            else np.array(e["start"], dtype=float)
        )
        return dict(
            q0=q0,
            goal=q0 + np.asarray(e["step"], dtype=float),
            t_step=e["t_step"],
            duration=e["duration"],
            dt=e["dt"],
        )

    def __repr__(self) -> str:
        kinds = "".join("P" if t == "prismatic" else "R" for t in self.joint_types)
        return f"<Robot {self.name!r}: {self.n} joints ({kinds}), {self.convention} DH>"

    # ------------------------------------------------------------------ kinematics

    # The compiled core's methods (armlab.model.compiled): bound on each robot, documented by the
    # core. Each takes q of shape (n,) or a batch (N, n) and runs batches in parallel.
    fk = CompiledMethod()
    fk_all = CompiledMethod()
    jacobian = CompiledMethod()
    jacobian_dot_qd = CompiledMethod()

    def link_poses(self, q: Any) -> np.ndarray:
        """Poses ``T_0_i`` of the link frames i = 1..n: (n, 4, 4), or (N, n, 4, 4) for a batch."""
        return self.fk_all(q)[..., 1:-1, :, :]

    def world_pose(self, q: Any) -> np.ndarray:
        """Tool pose in the world frame, ``base @ T_0_P``: (4, 4) or (N, 4, 4)."""
        return self.base @ self.fk(q)

    def manipulability(self, q: Any, axes: str = "all") -> np.ndarray | float:
        """Yoshikawa's manipulability: the product of the singular values of the Jacobian rows chosen by
        ``axes`` ("all", "trans" or "rot"); equals ``sqrt(det(J J^T))`` when the rows are at most n and
        ``sqrt(det(J^T J))`` otherwise. A float, or (N,) for a batch."""
        from armlab import kinematics

        return kinematics.manipulability(self, q, axes)

    def check_limits(self, q: Any, *, tol: float = 0.0) -> list[str]:
        """The joints of ``q`` (n,) outside their limits, as messages naming the joint, the value and by
        how much; an empty list when all are within. Batches (N, n) report the row too."""
        q = _arrays.joint_array(q, self.n)
        _arrays.check_finite(q, "q")
        rows = q.reshape(-1, self.n)
        out = []
        for r, row in enumerate(rows):
            for i, v in enumerate(row):
                lo, hi = self.limits[i]
                unit = "m" if self.joint_types[i] == "prismatic" else "rad"
                where = f"row {r}: " if q.ndim == 2 else ""
                if v < lo - tol:
                    out.append(
                        f"{where}joint {i + 1} ({self.joint_names[i]}) = {v:.6g} {unit} is below its "
                        f"lower limit {lo:.6g} by {lo - v:.3g} {unit}"
                    )
                elif v > hi + tol:
                    out.append(
                        f"{where}joint {i + 1} ({self.joint_names[i]}) = {v:.6g} {unit} is above its "
                        f"upper limit {hi:.6g} by {v - hi:.3g} {unit}"
                    )
        return out

    def require_within_limits(self, q: Any, *, tol: float = 0.0) -> None:
        """Raises :class:`LimitError` listing every joint of ``q`` outside its limits."""
        problems = self.check_limits(q, tol=tol)
        if problems:
            raise LimitError("; ".join(problems))

    def within_limits(self, q: Any, *, tol: float = 0.0) -> np.ndarray | bool:
        """True where ``q`` respects every limit: a bool for (n,), a (N,) bool array for a batch."""
        q = _arrays.joint_array(q, self.n)
        ok = (q >= self.limits[:, 0] - tol) & (q <= self.limits[:, 1] + tol)
        return bool(ok.all()) if q.ndim == 1 else ok.all(axis=1)

    def random_q(self, count: int | None = None, *, seed: int | None = None) -> np.ndarray:
        """Uniform random joint values within the limits (infinite limits sample +-pi rad or +-1 m):
        (n,) or (count, n)."""
        rng = np.random.default_rng(seed)
        lo, hi = self.limits[:, 0].copy(), self.limits[:, 1].copy()
        span = np.where(np.array(self.joint_types) == "prismatic", 1.0, math.pi)
        lo = np.where(np.isfinite(lo), lo, -span)
        hi = np.where(np.isfinite(hi), hi, span)
        shape = (self.n,) if count is None else (count, self.n)
        return rng.uniform(lo, hi, size=shape)

    def pose(self, name: str) -> np.ndarray:
        """A named configuration (n,) in SI, e.g. ``robot.pose("home")``; :class:`ModelError` naming
        the poses the model has when it has none of that name."""
        if name not in self.poses:
            hint = did_you_mean(name, self.poses)
            raise ModelError(
                f"{self.name}: no pose named {name!r}{hint}; poses: {sorted(self.poses)}"
            )
        return self.poses[name].copy()

    # ------------------------------------------------------------------ dynamics
    # The compiled core's methods (see the class docstring for the equation of motion), bound only
    # on robots with inertial parameters; on others they raise ModelError.
    rnea = CompiledMethod(needs_inertia=True)
    mass_matrix = CompiledMethod(needs_inertia=True)
    coriolis = CompiledMethod(needs_inertia=True)
    gravity = CompiledMethod(needs_inertia=True)
    bias = CompiledMethod(needs_inertia=True)
    forward_dynamics = CompiledMethod(needs_inertia=True)
    inverse_mass_matrix = CompiledMethod(needs_inertia=True)
    kinetic_energy = CompiledMethod(needs_inertia=True)
    potential_energy = CompiledMethod(needs_inertia=True)

    # ------------------------------------------------------------------ inverse kinematics
    # (methods that call the core's IK through armlab.ik: ik, ik_numeric, ik_position)

    def _core_ik_family(self) -> tuple[dict[str, Any] | None, str]:
        """The core's closed-form family of this arm, computed once: ``(params or None, why not)``."""
        cached = self.__dict__.get("_ik_family")
        if cached is None:
            from armlab import _core

            cached = _core.ik_family(self._core)
            self.__dict__["_ik_family"] = cached
        return cached

    @property
    def ik_family(self) -> dict[str, Any] | None:
        """The closed-form IK family of this arm, or None when only numeric IK applies
        (:attr:`ik_family_reason` says why). For a PRRR-family arm: a dict with ``family`` ("prrr"),
        the canonical parameters ``h`` (height of the theta3 axis at d1 = 0), ``l3``, ``d4``, ``d5``,
        ``l5``, ``D = d4 + d5`` (m), ``offsets`` (4,) (``theta_i = q_i + offset_i``, rad) and
        ``tool_rotation`` (3, 3), and ``why`` (empty)."""
        return self._core_ik_family()[0]

    @property
    def ik_family_reason(self) -> str:
        """Why this arm has no closed-form IK (:attr:`ik_family` is None), in words; empty when it
        has one."""
        return self._core_ik_family()[1]

    def ik(
        self,
        T_target: Any,
        *,
        tol: float = 1e-9,
        tol_orientation: float | None = None,
        solutions: bool = False,
        **numeric: Any,
    ) -> IkResult | IkBatchResult:
        """Inverse kinematics of a full tool pose ``T_0_P``: (4, 4), or (N, 4, 4) for a batch.

        Uses the closed form where the arm has one (the PRRR family: every branch, checked against
        forward kinematics), else :meth:`ik_numeric` (``numeric`` keywords go there). ``tol``: position
        tolerance (m); ``tol_orientation``: orientation tolerance (rad, default ``tol``). Returns an
        :class:`armlab.ik.IkResult` (``q`` (n,), ``solutions`` (k, n), ``success``, ``residual`` per task
        axis, ``reason``, ...), or an :class:`armlab.ik.IkBatchResult` for a batch (``solutions=True``
        adds each target's solutions, (N, K, n)). ``success`` is never True for an unreachable pose;
        ``q`` always respects the joint limits.

        >>> import armlab
        >>> robot = armlab.load("prrr")
        >>> robot.ik(robot.fk([0.3, 0.5, -0.7, 0.2])).success
        True
        """
        return _ik._solve(
            self, T_target, tol=tol, tol_orientation=tol_orientation, solutions=solutions, **numeric
        )

    def ik_numeric(
        self, T_target: Any, task: Any = "pose", q0: Any = None, seed: int = 0, **options: Any
    ) -> IkResult | IkBatchResult:
        """Numeric inverse kinematics (damped least squares / Levenberg-Marquardt) for any chain.

        - ``T_target``: (4, 4) tool pose ``T_0_P`` or a batch (N, 4, 4); for position tasks only its
          translation matters, for ``"position+axis"`` its translation and third column (the tool z
          axis).
        - ``task``: ``"pose"`` (6 axes), ``"position"`` (x, y, z), ``"position+axis"`` (position and
          tool z direction), axes joined by ``+`` (``"x+y+z+rz"``), a dict of axis weights
          (``{"x": 1, "rz": 0.5}``) or 6 weights in the order x, y, z, rx, ry, rz (base axes).
        - ``q0`` (n,) first start (default: the middle of the limits), or (N, n) one per target of a
          batch; then ``attempts - 1`` random restarts within the limits, seeded by ``seed`` (target i
          of a batch uses ``seed + i``).

        Options: ``weights`` (6,) multiplies the task's weights; ``attempts`` (100); ``max_iter``
        (100) iterations per attempt; ``tol`` (1e-9 m) and ``tol_orientation`` (rad, default
        ``tol``) on the norms of the linear and angular task residuals; ``damping``: ``"chan"``
        (``W_n = lam E I``, default lam 1), ``"sugihara"`` (``E I + lam I``, default lam 1e-4) or
        ``"wampler"`` (``lam I``, default lam 1e-4), see ``armlab_core::ik::numeric``; ``lam``;
        ``all_solutions`` (False): use every attempt and collect all distinct solutions (else stop at
        the first); ``joint_limits`` (True): enforce the limits (revolute values moved by whole turns
        into them, else clamped; prismatic values clamped, never wrapped).

        Returns an :class:`armlab.ik.IkResult` (an :class:`armlab.ik.IkBatchResult` for a batch).

        >>> import armlab
        >>> robot = armlab.load("prrr")
        >>> T = robot.fk([0.3, 0.5, -0.7, 0.2])
        >>> robot.ik_numeric(T, task="position").position_error < 1e-9
        True
        """
        return _ik._solve_numeric(self, T_target, task, q0, seed, **options)

    def ik_position(
        self,
        position: Any,
        *,
        theta4: float | None = None,
        theta3: float | None = None,
        tilt: float | None = None,
        tol: float = 1e-9,
    ) -> IkResult:
        """Closed-form IK of a tool-point position (3,) m for a PRRR-family arm, with exactly one more
        scalar fixed: ``theta4`` (the roll joint value, rad), ``theta3`` (rad) or ``tilt`` (the angle
        in [0, pi] rad between the roll axis and straight down, both signs of theta3). Up to four
        solutions (eight for ``tilt``), filtered by the joint limits; ``tol`` (m); the result's
        ``residual`` has the axes x, y, z (m). Returns an :class:`armlab.ik.IkResult`."""
        return _ik._solve_position(self, position, theta4=theta4, theta3=theta3, tilt=tilt, tol=tol)


# ----------------------------------------------------------------------------------------------------
# helpers


def dh_row(r: Any, joint_type: str | None, where: str) -> DHRow:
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
    """Raises ModelError unless the body is physical (mass > 0, inertia SPD, triangle inequality)."""
    if not math.isfinite(mass) or mass <= 0:
        raise ModelError(f"{where}.mass: expected a mass > 0 kg, got {mass}")
    if not np.isfinite(com).all():
        raise ModelError(f"{where}.com: expected finite numbers, got {com.tolist()}")
    if not np.isfinite(inertia).all():
        raise ModelError(f"{where}.inertia: expected finite numbers, got {inertia.tolist()}")
    scale = max(float(np.abs(inertia).max()), 1e-300)
    if np.abs(inertia - inertia.T).max() > 1e-9 * scale:
        raise ModelError(f"{where}.inertia: expected a symmetric matrix, got {inertia.tolist()}")
    p = np.sort(np.linalg.eigvalsh(inertia))
    if p[0] <= 0:
        raise ModelError(
            f"{where}.inertia: expected positive definite, but the principal moments are "
            f"{p.tolist()} kg m^2"
        )
    if p[0] + p[1] < p[2] * (1 - 1e-9):
        raise ModelError(
            f"{where}.inertia: principal moments {p.tolist()} kg m^2 break the triangle inequality "
            "I1 + I2 >= I3 (no rigid body has them)"
        )


def _pose_dict(m: np.ndarray) -> dict[str, Any]:
    xyz = [float(v) for v in m[:3, 3]]
    rpy = [float(v) for v in rpy_of(m)]
    if np.array_equal(pose_matrix(xyz, rpy), m):
        return {"xyz": xyz, "rpy": rpy}
    return {"matrix": [[float(v) for v in row] for row in m]}


def _floats(a: Any) -> list:
    return np.asarray(a, dtype=float).tolist()


def _description(robot: Robot) -> dict[str, Any]:
    """A TOML-ready dict of ``robot`` in SI keys."""
    out: dict[str, Any] = {"format": 1, "name": robot.name}
    for k in ("description", "source", "units"):
        if getattr(robot, k):
            out[k] = getattr(robot, k)
    out["convention"] = robot.convention
    out["gravity"] = _floats(robot.gravity_vector)
    out["base"] = _pose_dict(robot.base)
    out["tool"] = _pose_dict(robot.tool)
    joints = []
    for j in robot.joints:
        d: dict[str, Any] = {"name": j.name, "type": j.type}
        if robot.convention == "general":
            d["xyz"] = [float(v) for v in j.xyz]
            d["rpy"] = [float(v) for v in j.rpy]
            d["axis"] = [float(v) for v in j.axis]
        else:
            d.update(a=j.dh.a, alpha=j.dh.alpha, d=j.dh.d, theta=j.dh.theta)
        d["offset"] = float(j.offset)
        d["limits"] = _floats(j.limits)
        if math.isfinite(j.velocity_limit):
            d["velocity_limit"] = float(j.velocity_limit)
        if math.isfinite(j.effort_limit):
            d["effort_limit"] = float(j.effort_limit)
        for key, default in DRIVE_DEFAULTS.items():
            if getattr(j, key) != default:
                d[key] = float(getattr(j, key))
        joints.append(d)
    out["joint"] = joints
    if robot.has_inertia:
        links = []
        for link in robot.links:
            d = {"name": link.name}
            if link.explicit:
                d["mass"] = float(link.mass)
                d["com"] = _floats(link.com)
                d["inertia"] = _floats(link.inertia)
            if link.shapes:
                d["shape"] = [s.to_spec() for s in link.shapes]
            links.append(d)
        out["link"] = links
    if robot.base_shapes:
        out["base_shape"] = [s.to_spec() for s in robot.base_shapes]
    if robot.poses:
        out["poses"] = {k: _floats(v) for k, v in robot.poses.items()}
    if robot.gains:
        out["controller"] = {
            c: {k: _floats(v) for k, v in g.items()} for c, g in robot.gains.items()
        }
    if robot.materials:
        out["materials"] = {k: float(v) for k, v in robot.materials.items()}
    if robot.experiments:
        out["experiment"] = {
            k: {
                "start": e["start"] if isinstance(e["start"], str) else _floats(e["start"]),
                "step": _floats(e["step"]),
                "t_step": float(e["t_step"]),
                "duration": float(e["duration"]),
                "dt": float(e["dt"]),
            }
            for k, e in robot.experiments.items()
        }
    return out


def _same(a: Any, b: Any, tol: float) -> bool:
    """True when two descriptions of :func:`to_dict` agree: the same keys and strings, numbers within
    ``tol`` (absolute)."""
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return a.keys() == b.keys() and all(_same(a[k], b[k], tol) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y, tol) for x, y in zip(a, b))
    if isinstance(a, float) or isinstance(b, float):
        try:
            return abs(float(a) - float(b)) <= tol or float(a) == float(b)
        except (TypeError, ValueError):
            return False
    return a == b
