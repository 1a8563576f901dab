"""URDF export: :func:`to_urdf` and :func:`write_urdf` (the conventions: :mod:`armlab.io.urdf`)."""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from armlab.io._xml import (
    fmt,
    fmt_limit,
    fmts,
    joint_frame_chain,
    local_mesh,
    safe_name,
    write_stl,
    xyz_rpy,
)
from armlab.model import design as _design
from armlab.model.robot import Robot

__all__ = ["to_urdf", "write_urdf"]

# ----------------------------------------------------------------------------------------------------
# export


def _origin(parent: ET.Element, t: np.ndarray) -> None:
    xyz, rpy = xyz_rpy(t)
    ET.SubElement(parent, "origin", xyz=fmts(xyz), rpy=fmts(rpy))


class _Meshes:
    """Where tube and hollow-box meshes go: ``directory`` (None: approximate them) and the prefix
    written before each file name in ``filename=``."""

    def __init__(self, directory: Path | None, prefix: str, robot_name: str, segments: int):
        self.directory = directory
        self.prefix = prefix
        self.robot = safe_name(robot_name)
        self.segments = segments

    def geometry(self, parent: ET.Element, shape: _design.Shape, stem: str) -> str:
        """Adds ``<geometry>`` for ``shape``; returns a description for the visual's name."""
        g = ET.SubElement(parent, "geometry")
        d = shape.dims
        kind = shape.kind
        if kind == "cylinder":
            ET.SubElement(g, "cylinder", radius=fmt(d["radius"]), length=fmt(d["length"]))
        elif kind == "box":
            ET.SubElement(g, "box", size=fmts(d["size"]))
        elif kind == "sphere":
            ET.SubElement(g, "sphere", radius=fmt(d["radius"]))
        elif self.directory is None:
            # No mesh directory: the outer envelope (documented in armlab.io.urdf).
            if kind == "tube":
                ET.SubElement(g, "cylinder", radius=fmt(d["outer_radius"]), length=fmt(d["length"]))
            else:
                ET.SubElement(g, "box", size=fmts(d["size"]))
            return f"{kind} (approximated by its outer {'cylinder' if kind == 'tube' else 'box'})"
        else:
            fname = f"{self.robot}_{safe_name(stem)}.stl"
            v, f = local_mesh(shape, self.segments)
            self.directory.mkdir(parents=True, exist_ok=True)
            write_stl(self.directory / fname, v, f, name=f"{self.robot} {stem} ({kind})")
            ET.SubElement(g, "mesh", filename=self.prefix + fname)
        return kind


def _shape_elements(
    link_el: ET.Element,
    shapes: Sequence[tuple[_design.Shape, np.ndarray]],
    stem: str,
    meshes: _Meshes,
) -> None:
    for k, (shape, pose) in enumerate(shapes):
        for tag in ("visual", "collision"):
            el = ET.SubElement(link_el, tag)
            _origin(el, pose)
            what = meshes.geometry(el, shape, f"{stem}_{k}_{shape.kind}")
            el.set("name", f"{stem}_{k}_{shape.kind}" + ("" if what == shape.kind else f": {what}"))
            # ElementTree keeps insertion order: put name first for readability.
            el.attrib = {"name": el.attrib.pop("name"), **el.attrib}


def _build_urdf(robot: Robot, meshes: _Meshes, world: bool) -> str:
    bodies, tool = joint_frame_chain(robot)
    root = ET.Element("robot", name=robot.name)
    root.append(
        ET.Comment(
            f" armlab export of {robot.name!r}. Link 'base' is frame 0. Each moving link's frame is "
            "armlab's joint frame (joint offset baked into the joint origin; URDF q equals armlab q). "
            f"The tool point P is link 'tool'. Gravity in frame 0: {fmts(robot.gravity_vector)} m/s^2 "
            "(not part of URDF). Infinite limits are written as +-1.7976931348623157e308. "
        )
    )
    if world:
        ET.SubElement(root, "link", name="world")
        j = ET.SubElement(root, "joint", name="world_joint", type="fixed")
        _origin(j, robot.base)
        ET.SubElement(j, "parent", link="world")
        ET.SubElement(j, "child", link="base")
    base = ET.SubElement(root, "link", name="base")
    _shape_elements(base, [(s, s.pose) for s in robot.base_shapes], "base", meshes)
    parent = "base"
    for b in bodies:
        jt = b.joint.type
        lo, hi = (float(v) for v in b.joint.limits)
        continuous = jt == "revolute" and math.isinf(lo) and math.isinf(hi)
        j = ET.SubElement(root, "joint", name=b.joint.name, type="continuous" if continuous else jt)
        _origin(j, b.origin)
        ET.SubElement(j, "parent", link=parent)
        ET.SubElement(j, "child", link=b.name)
        ET.SubElement(j, "axis", xyz="0 0 1")
        lim = {} if continuous else {"lower": fmt_limit(lo), "upper": fmt_limit(hi)}
        lim["effort"] = fmt_limit(b.joint.effort_limit)
        lim["velocity"] = fmt_limit(b.joint.velocity_limit)
        ET.SubElement(j, "limit", lim)
        link_el = ET.SubElement(root, "link", name=b.name)
        if robot.has_inertia:
            inertial = ET.SubElement(link_el, "inertial")
            ET.SubElement(inertial, "origin", xyz=fmts(b.com), rpy="0 0 0")
            ET.SubElement(inertial, "mass", value=fmt(b.mass))
            i = b.inertia
            ET.SubElement(
                inertial,
                "inertia",
                ixx=fmt(i[0, 0]),
                ixy=fmt(i[0, 1]),
                ixz=fmt(i[0, 2]),
                iyy=fmt(i[1, 1]),
                iyz=fmt(i[1, 2]),
                izz=fmt(i[2, 2]),
            )
        _shape_elements(link_el, b.shapes, b.name, meshes)
        parent = b.name
    j = ET.SubElement(root, "joint", name="tool_joint", type="fixed")
    _origin(j, tool)
    ET.SubElement(j, "parent", link=parent)
    ET.SubElement(j, "child", link="tool")
    ET.SubElement(root, "link", name="tool")
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def to_urdf(
    robot: Robot,
    *,
    mesh_dir: str | Path | None = None,
    mesh_prefix: str | None = None,
    world: bool = True,
    segments: int = 48,
) -> str:
    """The robot as URDF text (see :mod:`armlab.io.urdf` for the frames).

    ``mesh_dir``: a directory to write the tube and hollow-box meshes into (binary STL); they are
    referenced as ``mesh_prefix + file name``, by default the absolute path of ``mesh_dir``. Without
    ``mesh_dir`` those shapes are approximated by their outer cylinder / box. ``world``: add the root
    link ``world`` and the fixed joint ``world_joint`` at ``robot.base``. ``segments``: sides of the
    circles in meshes."""
    if mesh_dir is None:
        meshes = _Meshes(None, "", robot.name, segments)
    else:
        d = Path(mesh_dir)
        prefix = mesh_prefix if mesh_prefix is not None else d.resolve().as_posix() + "/"
        meshes = _Meshes(d, prefix, robot.name, segments)
    return _build_urdf(robot, meshes, world)


def write_urdf(
    robot: Robot,
    path: str | Path,
    *,
    mesh_dir: str | Path | None = None,
    world: bool = True,
    segments: int = 48,
) -> Path:
    """Writes the URDF to ``path`` and the meshes to ``mesh_dir`` (default ``<stem>_meshes`` next to
    it, created only if there is a mesh), referenced by paths relative to the URDF's directory.
    Missing parent directories are created. Returns ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    mdir = path.parent / f"{path.stem}_meshes" if mesh_dir is None else Path(mesh_dir)
    try:
        prefix = Path(os.path.relpath(mdir.resolve(), path.parent.resolve())).as_posix() + "/"
    except ValueError:  # another drive (Windows)
        prefix = mdir.resolve().as_posix() + "/"
    meshes = _Meshes(mdir, prefix, robot.name, segments)  # created only if a mesh is written
    path.write_text(_build_urdf(robot, meshes, world))
    return path
