"""What the URDF and MJCF formats share: exact numbers, link names, small transforms and shapes as
meshes (:func:`local_mesh`, :func:`write_stl`).
"""

from __future__ import annotations

import dataclasses
import math
import re
import sys
from pathlib import Path
from typing import Any

import numpy as np

from armlab.model import design as _design
from armlab.model.robot import Robot

__all__ = ["link_names"]

#: What an infinite limit is written as (urdfdom cannot parse "inf"): the largest double.
BIG = sys.float_info.max
#: Gravity of a z-up world (ROS REP 103), m/s^2.
WORLD_GRAVITY = (0.0, 0.0, -9.81)
#: Names the exporters use for their own links (world, frame 0, tool point).
RESERVED = ("world", "base", "tool")
#: Kinds with a URDF (and MJCF) primitive; the others are meshes.
PRIMITIVES = ("cylinder", "box", "sphere")


# ----------------------------------------------------------------------------------------------------
# numbers and small transforms


def fmt(x: float) -> str:
    """A float as the shortest decimal that reads back exactly (``repr``: at most 17 significant
    digits); ``-0.0`` is written ``0.0``."""
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"cannot write the non-finite number {x} here")
    return repr(x + 0.0)


def fmts(values: Any) -> str:
    """Numbers separated by single spaces, each with :func:`fmt`."""
    return " ".join(fmt(v) for v in np.asarray(values, dtype=float).reshape(-1))


def fmt_limit(x: float) -> str:
    """A limit, with +-inf written as +-BIG (see armlab.io.urdf)."""
    if math.isinf(x):
        return fmt(math.copysign(BIG, x))
    return fmt(x)


def motion(joint_type: str, value: float) -> np.ndarray:
    """``RotZ(value)`` for a revolute joint, ``TransZ(value)`` for a prismatic one, (4, 4)."""
    t = np.eye(4)
    if joint_type == "revolute":
        c, s = math.cos(value), math.sin(value)
        t[:2, :2] = [[c, -s], [s, c]]
    else:
        t[2, 3] = value
    return t


def xyz_rpy(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Translation (3,) and roll-pitch-yaw (3,) of a (4, 4) transform (URDF convention)."""
    return np.array(t[:3, 3], dtype=float), _design.matrix_to_rpy(t[:3, :3])


def rotate_inertia(r: np.ndarray, inertia: np.ndarray) -> np.ndarray:
    """``R I R^T``, symmetrised."""
    out = r @ inertia @ r.T
    return 0.5 * (out + out.T)


# ----------------------------------------------------------------------------------------------------
# link names (shared with the MJCF exporter)


def link_names(robot: Robot) -> list[str]:
    """Names for the moving links in exports: ``robot.links[i].name`` unless it is empty, reserved
    (``world``, ``base``, ``tool``) or taken by an earlier link, then ``link{i+1}`` (made unique)."""
    used = set(RESERVED)
    out = []
    for i, link in enumerate(robot.links):
        name = link.name
        if not name or name in used:
            name = f"link{i + 1}"
            k = 2
            while name in used:
                name = f"link{i + 1}_{k}"
                k += 1
        used.add(name)
        out.append(name)
    return out


def local_mesh(shape: _design.Shape, segments: int = 48) -> tuple[np.ndarray, np.ndarray]:
    """The closed mesh ``(V, F)`` of a shape in its own frame (its pose not applied)."""
    return _design.shape_mesh(dataclasses.replace(shape, pose=np.eye(4)), segments)


def safe_name(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name) or "_"


def write_stl(
    path: str | Path, vertices: np.ndarray, faces: np.ndarray, name: str = "armlab"
) -> None:
    """Writes a binary STL file (little-endian float32; normals from the counter-clockwise winding)."""
    tri = np.asarray(vertices, dtype=float)[np.asarray(faces)]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(normal, axis=1, keepdims=True)
    normal = np.divide(normal, length, out=np.zeros_like(normal), where=length > 0)
    rec = np.zeros(len(tri), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    rec["n"] = normal
    rec["v"] = tri
    header = f"binary STL: {name}".encode("ascii", "replace")[:80].ljust(80, b" ")
    with open(path, "wb") as f:
        f.write(header)
        f.write(np.uint32(len(tri)).astype("<u4").tobytes())
        f.write(rec.tobytes())
