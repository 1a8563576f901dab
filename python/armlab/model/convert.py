"""A DH robot in the other DH convention, with identical kinematics and dynamics: the parts of
:meth:`Robot.to_convention <armlab.model.robot.Robot.to_convention>`."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from armlab.errors import ModelError, ShapeError
from armlab.model import design as _design
from armlab.model.parts import (
    DRIVE_DEFAULTS,
    DHRow,
    Joint,
    Link,
    _rot_x,
    _trans,
    check_inertial,
    dh_row,
)

if TYPE_CHECKING:
    from armlab.model.robot import Robot

__all__ = ["dh_joints_links", "dh_parts"]


def dh_joints_links(
    dh: Iterable[Any],
    convention: str,
    joint_types: Sequence[str] | None,
    names: Sequence[str] | None,
    limits: Any,
    masses: Sequence[float] | None,
    coms: Any,
    inertias: Any,
) -> tuple[list[Joint], list[Link] | None]:
    """The joints and links of :meth:`Robot.from_dh <armlab.model.robot.Robot.from_dh>`: rows, limits
    (n, 2) m / rad, masses (n,) kg, coms (n, 3) m, inertias (n, 3, 3) kg m^2, checked."""
    if convention not in ("modified", "standard"):
        raise ModelError(f"convention: expected 'modified' or 'standard', got {convention!r}")
    rows: list[DHRow] = []
    for i, r in enumerate(dh):
        jt = joint_types[i] if joint_types is not None else None
        rows.append(dh_row(r, jt, f"dh[{i}]"))
    n = len(rows)
    lim = np.full((n, 2), [-math.inf, math.inf]) if limits is None else np.asarray(limits, float)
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
    return joints, links


def dh_parts(robot: Robot, convention: str) -> tuple[list[Joint], list[Link] | None, np.ndarray]:
    """``(joints, links, tool)`` of ``robot`` (a DH robot) in the other ``convention``: the new DH
    rows, the links' CoMs (m), inertias (kg m^2) and shapes re-expressed in the new link frames
    (None for a kinematics-only robot), and the new tool transform T_n_P (4, 4)."""
    shifted, tool, to_new = _frames(robot, convention)
    new_rows = [
        DHRow(a, al, r.d, r.theta, r.offset, r.joint_type) for (a, al), r in zip(shifted, robot.dh)
    ]
    links = _moved_links(robot.links, to_new) if robot.has_inertia else None
    return _joints(robot.joints, new_rows, convention), links, tool


def _frames(
    robot: Robot, convention: str
) -> tuple[list[tuple[float, float]], np.ndarray, list[np.ndarray]]:
    """The ``(a, alpha)`` of each new row, the new tool T_n_P and the pose (4, 4) of each old link
    frame in the new one. Link frames differ by ``X_i = RotX(alpha_i) TransX(a_i)`` (standard frame
    i = modified frame i @ X_i)."""
    rows = robot.dh
    if convention == "modified":
        shifted = [(0.0, 0.0)] + [(r.a, r.alpha) for r in rows[:-1]]
        x = [_rot_x(r.alpha) @ _trans(r.a, 0, 0) for r in rows]  # std frame i in mod frame i
        tool = x[-1] @ robot.tool
        to_new = x  # pose of the old (standard) frame i in the new (modified) frame i
    else:
        if rows[0].a != 0.0 or rows[0].alpha != 0.0:
            raise ModelError(
                f"{robot.name}: no exact standard-DH form: the first modified row has "
                f"a_0 = {rows[0].a}, alpha_0 = {rows[0].alpha}, a fixed transform before joint 1 "
                "that the standard convention cannot place without moving frame 0"
            )
        shifted = [(r.a, r.alpha) for r in rows[1:]] + [(0.0, 0.0)]
        x = [_rot_x(al) @ _trans(a, 0, 0) for a, al in shifted]  # std frame i in mod frame i
        tool = robot.tool
        to_new = [np.linalg.inv(xi) for xi in x]  # pose of the old (mod) frame in the new (std)
    return shifted, tool, to_new


def _joints(joints: Sequence[Joint], rows: Sequence[DHRow], convention: str) -> list[Joint]:
    """The joints with their new DH rows and placements, limits and drives unchanged."""
    out = []
    for j, row in zip(joints, rows):
        pre, post = row.split(convention)
        out.append(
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
    return out


def _moved_links(links: Sequence[Link], to_new: Sequence[np.ndarray]) -> list[Link]:
    """The links with CoM, inertia and shapes re-expressed in the new link frames, where ``to_new[i]``
    is the pose of the old frame i in the new one: the same bodies, so the dynamics are unchanged."""
    out = []
    for link, t in zip(links, to_new):
        r = t[:3, :3]
        shapes = tuple(
            _design.Shape(s.kind, dict(s.dims), t @ s.pose, s.density, s.material, s.inertial)
            for s in link.shapes
        )
        out.append(
            Link(
                link.name, link.mass, r @ link.com + t[:3, 3], r @ link.inertia @ r.T, shapes, True
            )
        )
    return out
