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


def _tree_keys(robot: Robot, i: int, d: dict[str, Any]) -> None:
    """The general-convention keys of joint ``i``: its parent link (when not the previous joint's),
    placement, axis, fixed part after the motion and mimic coupling."""
    p = robot.parents[i]
    if p != i - 1:
        d["parent"] = robot.base_name if p < 0 else robot.link_names[p]
    j = robot.joints[i]
    d["xyz"] = [float(v) for v in j.xyz]
    d["rpy"] = [float(v) for v in j.rpy]
    d["axis"] = [float(v) for v in j.axis]
    if j.post_xyz_rpy is not None:
        d["post"] = {"xyz": list(j.post_xyz_rpy[0]), "rpy": list(j.post_xyz_rpy[1])}
    if j.name in robot.mimic:
        src, mult, off = robot.mimic[j.name]
        d["mimic"] = {"joint": src, "multiplier": float(mult), "offset": float(off)}


def to_dict(robot: Robot) -> dict[str, Any]:
    """A TOML-ready dict of ``robot`` in SI keys."""
    out: dict[str, Any] = {"format": 1, "name": robot.name}
    for k in ("description", "source", "units"):
        if getattr(robot, k):
            out[k] = getattr(robot, k)
    out["convention"] = robot.convention
    out["gravity"] = _floats(robot.gravity_vector)
    out["base"] = _pose_dict(robot.base)
    if robot.base_name != "base":
        out["base"]["name"] = robot.base_name
    out["tool"] = _pose_dict(robot.tool)
    if robot.tool_name != "tool":
        out["tool"]["name"] = robot.tool_name
    if robot.tool_link != robot.link_names[-1]:
        out["tool"]["link"] = robot.tool_link
    joints = []
    for i, j in enumerate(robot.joints):
        d: dict[str, Any] = {"name": j.name, "type": j.type}
        if robot.convention == "general":
            _tree_keys(robot, i, d)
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
    if robot.extra_frames:
        out["frame"] = [
            {"name": f.name, "parent": f.parent, **_pose_dict(np.asarray(f.pose))}
            for f in robot.extra_frames
        ]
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
    elif [link.name for link in robot.links] != [f"link{i + 1}" for i in range(robot.nb)]:
        out["link_names"] = [link.name for link in robot.links]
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
