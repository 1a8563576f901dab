"""A robot's description as plain data (what its model file holds) and the comparison of two.

>>> import armlab
>>> from armlab.model.description import to_dict
>>> to_dict(armlab.load("prrr"))["convention"]
'modified'
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from armlab.model.parts import DRIVE_DEFAULTS, pose_matrix, rpy_of

if TYPE_CHECKING:
    from armlab.model.robot import Robot

__all__ = ["same", "to_dict"]


def _pose_dict(m: np.ndarray) -> dict[str, Any]:
    xyz = [float(v) for v in m[:3, 3]]
    rpy = [float(v) for v in rpy_of(m)]
    if np.array_equal(pose_matrix(xyz, rpy), m):
        return {"xyz": xyz, "rpy": rpy}
    return {"matrix": [[float(v) for v in row] for row in m]}


def _floats(a: Any) -> list:
    return np.asarray(a, dtype=float).tolist()


def to_dict(robot: Robot) -> dict[str, Any]:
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


def same(a: Any, b: Any, tol: float) -> bool:
    """True when two descriptions of :func:`to_dict` agree: the same keys and strings, numbers within
    ``tol`` (absolute)."""
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return a.keys() == b.keys() and all(same(a[k], b[k], tol) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(same(x, y, tol) for x, y in zip(a, b))
    if isinstance(a, float) or isinstance(b, float):
        try:
            return abs(float(a) - float(b)) <= tol or float(a) == float(b)
        except (TypeError, ValueError):
            return False
    return a == b
