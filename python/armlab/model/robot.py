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
from pathlib import Path
from typing import Any

import numpy as np

from armlab import _arrays
from armlab import ik as _ik
from armlab import kinematics as _kinematics
from armlab.errors import LimitError, ModelError, ShapeError, did_you_mean
from armlab.ik import IkBatchResult, IkResult
from armlab.model import convert as _convert
from armlab.model import description as _description
from armlab.model import design as _design
from armlab.model.compiled import CompiledMethod, bind_compiled
from armlab.model.parts import (
    DRIVE_DEFAULTS,
    DHRow,
    Joint,
    Link,
    check_inertial,
    dh_row,
    payload_mass_properties,
)

__all__ = ["CONVENTIONS", "DEFAULT_GRAVITY", "Robot"]

CONVENTIONS = ("modified", "standard", "general")
DEFAULT_GRAVITY = (0.0, 0.0, -9.81)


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
        self._set_joints(joints)
        self._set_links(links)
        self.tool = np.eye(4) if tool is None else _arrays.matrix(tool, (4, 4), "tool").copy()
        self.base = np.eye(4) if base is None else _arrays.matrix(base, (4, 4), "base").copy()
        self.gravity_vector = _arrays.matrix(gravity_vector, (3,), "gravity_vector").copy()
        for arr in (self.tool, self.base, self.gravity_vector):
            arr.flags.writeable = False
        self.base_shapes = tuple(base_shapes)
        self.materials = dict(materials or {})
        self._set_named(poses, gains, experiments)
        self._core = self._build_core()
        bind_compiled(self)

    # ------------------------------------------------------------------ construction

    def _set_joints(self, joints: Sequence[Joint]) -> None:
        """The joints and what follows from them: names, types, limits, drives, the DH table."""
        self.joints: tuple[Joint, ...] = tuple(joints)
        self.n = len(self.joints)
        self.joint_names = tuple(j.name for j in self.joints)
        if len(set(self.joint_names)) != self.n:
            raise ModelError(f"joint names must be distinct, got {self.joint_names}")
        self.joint_types = tuple(j.type for j in self.joints)
        self.limits = np.array([j.limits for j in self.joints], dtype=float).reshape(self.n, 2)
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
        for arr in (self.limits, self.velocity_limits, self.effort_limits, self.armature):
            arr.flags.writeable = False
        for arr in drive.values():
            arr.flags.writeable = False
        self.dh = None if self.convention == "general" else tuple(j.dh for j in self.joints)

    def _set_links(self, links: Sequence[Link] | None) -> None:
        """One link per joint; without links, a kinematics-only robot (``has_inertia`` False) whose
        core gets negligible placeholder masses."""
        self.has_inertia = links is not None and len(links) > 0
        if links is None or len(links) == 0:
            links = [
                Link(f"link{i + 1}", 1e-9, np.zeros(3), np.eye(3) * 1e-12) for i in range(self.n)
            ]
        if len(links) != self.n:
            raise ModelError(f"expected one link per joint ({self.n}), got {len(links)} links")
        self.links: tuple[Link, ...] = tuple(links)

    def _set_named(
        self,
        poses: Mapping[str, Any] | None,
        gains: Mapping[str, Mapping[str, Any]] | None,
        experiments: Mapping[str, Mapping[str, Any]] | None,
    ) -> None:
        """The named poses ((n,) each), controller gains and step experiments."""
        self.experiments = {k: dict(v) for k, v in (experiments or {}).items()}
        self.poses = {k: np.array(v, dtype=float) for k, v in (poses or {}).items()}
        for k, v in self.poses.items():
            if v.shape != (self.n,):
                raise ModelError(f"pose {k!r}: expected {self.n} joint values, got shape {v.shape}")
        self.gains = {
            c: {k: np.array(v, dtype=float) for k, v in g.items()} for c, g in (gains or {}).items()
        }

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
        return _description.to_dict(self)

    def equals(self, other: Robot, tol: float = 0.0) -> bool:
        """True when both robots have the same description (:meth:`to_dict`) to within ``tol``
        (absolute)."""
        return _description.same(self.to_dict(), other.to_dict(), tol)

    def with_payload(self, mass: float, com: Any = (0.0, 0.0, 0.0), inertia: Any = None) -> Robot:
        """The same robot carrying a rigid payload fixed to the tool: ``mass`` (kg, > 0) with its
        centre of mass ``com`` (3,) m in the tool frame P and ``inertia`` (3, 3) kg m^2 about that
        centre in tool axes (default: a point mass). The payload is merged into the last link by the
        parallel-axis theorem, so every dynamics method sees it. Returns a new robot."""
        payload = payload_mass_properties(mass, com, inertia)
        if not self.has_inertia:
            raise ModelError(f"{self.name}: a kinematics-only robot cannot carry a payload")
        r, t = self.tool[:3, :3], self.tool[:3, 3]
        last = self.links[-1]
        total = _design.combine(
            [
                _design.MassProperties(last.mass, last.com, last.inertia),
                _design.MassProperties(
                    payload.mass, r @ payload.com + t, r @ payload.inertia @ r.T
                ),
            ]
        )
        merged = Link(
            last.name, total.mass, np.array(total.com), np.array(total.inertia), last.shapes, True
        )
        links = [*self.links[:-1], merged]
        return self._replaced(links=links)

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
        joints, links, tool = _convert.dh_parts(self, convention)
        return self._replaced(convention=convention, joints=joints, links=links, tool=tool)

    def _replaced(self, **changes: Any) -> Robot:
        """A new robot with the same description but for ``changes`` (keywords of :class:`Robot`)."""
        kw: dict[str, Any] = {
            k: getattr(self, k)
            for k in (
                "name", "convention", "joints", "tool", "base", "gravity_vector", "description",
                "source", "units", "poses", "gains", "base_shapes", "materials", "experiments",
            )
        }  # fmt: skip
        kw["links"] = self.links if self.has_inertia else None
        kw.update(changes)
        return Robot(**kw)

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
        """Yoshikawa's manipulability measure (Yoshikawa 1985): the product of the singular values of
        the base Jacobian's rows chosen by ``axes`` ("all", "trans" or "rot"), i.e.
        ``sqrt(det(J J^T))`` when the rows are no more than n and ``sqrt(det(J^T J))`` otherwise (a
        4-joint arm with ``axes="all"``: the volume of the 4-D velocity ellipsoid). Zero exactly at a
        singularity. ``q`` (n,) gives a float, a batch (N, n) an (N,) array."""
        w = np.prod(_kinematics.singular_values(self, q, axes), axis=-1)
        return float(w) if np.ndim(w) == 0 else w

    def check_limits(self, q: Any, *, tol: float = 0.0) -> list[str]:
        """The joints of ``q`` (n,) outside their limits, as messages naming the joint, the value and by
        how much; an empty list when all are within. Batches (N, n) report the row too."""
        q = _arrays.joint_array(q, self.n)
        _arrays.check_finite(q, "q")
        tol = _arrays.real(tol, "tol", low=0.0, unit="m or rad")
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
        tol = _arrays.real(tol, "tol", low=0.0, unit="m or rad")
        ok = (q >= self.limits[:, 0] - tol) & (q <= self.limits[:, 1] + tol)
        return bool(ok.all()) if q.ndim == 1 else ok.all(axis=1)

    def random_q(
        self, count: int | None = None, *, seed: int | np.random.Generator | None = None
    ) -> np.ndarray:
        """Uniform random joint values within the limits (infinite limits sample +-pi rad or +-1 m):
        (n,) or (count, n). ``seed``: an integer >= 0, a numpy Generator (drawn from) or None."""
        if not isinstance(seed, (type(None), np.random.Generator, np.random.SeedSequence)):
            seed = _arrays.count(seed, "seed")
        rng = np.random.default_rng(seed)
        lo, hi = self.limits[:, 0].copy(), self.limits[:, 1].copy()
        span = np.where(np.array(self.joint_types) == "prismatic", 1.0, math.pi)
        lo = np.where(np.isfinite(lo), lo, -span)
        hi = np.where(np.isfinite(hi), hi, span)
        shape = (self.n,) if count is None else (_arrays.count(count, "count"), self.n)
        # uniform on [lo, hi] as lo + (hi - lo) u overflows for limits near +-1e308: halves first
        u = rng.random(shape)
        return 2.0 * (0.5 * lo + u * (0.5 * hi - 0.5 * lo))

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
