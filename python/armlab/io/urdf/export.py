"""URDF export: :func:`to_urdf` and :func:`write_urdf` (the conventions: :mod:`armlab.io.urdf`), and
the robot's bodies in joint frames that the URDF and MJCF exporters write (:func:`joint_frame_tree`).

Trees, named frames and mimic joints, beyond a chain's conventions:

- joint ``i`` names its real parent link, the link of ``robot.parents[i]`` (the base link
  ``robot.base_name`` for -1), and its ``<origin>`` is ``post_parent @ pre_i @ Motion_z(offset_i)``
  with ``post_parent`` the parent's ``post`` (the identity for the base);
- the tool is the empty link ``robot.tool_name`` on the fixed joint ``tool_joint`` at
  ``post @ robot.tool`` in the link ``robot.tool_link``; every extra named frame
  (``robot.extra_frames``) is an empty (massless) link of its name on a fixed joint
  ``<name>_joint`` at ``post @ frame.pose`` in its link (or at ``frame.pose`` in the base);
- a mimic joint (``robot.mimic``) gets ``<mimic joint=source multiplier= offset=>`` with
  ``q = multiplier * q_source + offset`` and the source an independent joint (a mimic of a mimic is
  resolved through ``robot.coupling``). The offsets of both joints are baked into their origins, so
  the URDF values are armlab's joint values.

So the URDF link of a moving joint is armlab's *joint* frame and armlab's link frame ``i`` is that
link times ``joint.post``; every other frame (base, tool, named frames) is the URDF link of its name.
"""

from __future__ import annotations

import dataclasses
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
    local_mesh,
    motion,
    rotate_inertia,
    safe_name,
    write_stl,
    xyz_rpy,
)
from armlab.model import design as _design
from armlab.model.parts import Joint
from armlab.model.robot import Robot

__all__ = ["ExportFrame", "ExportTree", "TreeBody", "joint_frame_tree", "to_urdf", "write_urdf"]

# ----------------------------------------------------------------------------------------------------
# the tree in joint frames (shared with the MJCF exporter)


@dataclasses.dataclass(frozen=True)
class TreeBody:
    """One moving body of an export, in its joint frame (see :mod:`armlab.io.urdf`).

    ``parent``: the index of the body it hangs from (-1: the base); ``origin`` (4, 4): joint frame
    ``i`` at ``q_i = 0`` in the parent's joint frame (frame 0 for the base), ``post_parent @ pre_i @
    Motion_z(offset_i)``; ``post`` (4, 4): link frame ``i`` in joint frame ``i``; ``com`` (3,) m and
    ``inertia`` (3, 3) kg m^2 (about the CoM) in joint-frame axes; ``shapes``: each shape with its
    pose in the joint frame; ``mimic``: ``(source joint name, multiplier, offset)`` with the source
    an independent joint (``q = multiplier * q_source + offset``, m or rad), or None."""

    name: str
    joint: Joint
    parent: int
    origin: np.ndarray
    post: np.ndarray
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    shapes: tuple[tuple[_design.Shape, np.ndarray], ...]
    mimic: tuple[str, float, float] | None = None


@dataclasses.dataclass(frozen=True)
class ExportFrame:
    """A named frame fixed to a body: ``body`` its index (-1: the base) and ``pose`` (4, 4) in that
    body's joint frame (frame 0 for the base)."""

    name: str
    body: int
    pose: np.ndarray


@dataclasses.dataclass(frozen=True)
class ExportTree:
    """What an exporter writes: the ``base`` name, the ``bodies`` (nb, topological order), the
    ``tool`` and the extra ``frames`` (:class:`ExportFrame` each)."""

    base: str
    bodies: list[TreeBody]
    tool: ExportFrame
    frames: list[ExportFrame]

    def body_name(self, k: int) -> str:
        """The link name of body ``k`` (the base for -1)."""
        return self.base if k < 0 else self.bodies[k].name


def export_link_names(robot: Robot, reserved: Sequence[str] = ("world",)) -> list[str]:
    """Names for the moving links in exports: the robot's link frame names (``robot.link_names``)
    unless one is ``reserved`` (the URDF ``world``), then ``link{i+1}`` (made unique)."""
    used = {*reserved, *robot.frames}
    out = []
    for i, name in enumerate(robot.link_names):
        if name in reserved:
            name, k = f"link{i + 1}", 2
            while name in used:
                name, k = f"link{i + 1}_{k}", k + 1
            used.add(name)
        out.append(name)
    return out


def _resolved_mimic(robot: Robot) -> dict[str, tuple[str, float, float]]:
    """Each mimic joint's coupling to its independent joint: ``q_j = G[j, c] q_c + b_j``."""
    g, b = robot.coupling
    out = {}
    for i, joint in enumerate(robot.joints):
        if joint.name in robot.mimic:
            c = int(np.flatnonzero(g[i])[0])
            out[joint.name] = (robot.joint_names[c], float(g[i, c]), float(b[i]))
    return out


def joint_frame_tree(robot: Robot) -> ExportTree:
    """The robot as bodies in joint frames (:class:`ExportTree`): each body placed in its parent's
    joint frame, the tool and the named frames in the joint frame of the body they are fixed to."""
    names = export_link_names(robot)
    mimic = _resolved_mimic(robot)
    bodies: list[TreeBody] = []
    for joint, link, name, parent in zip(robot.joints, robot.links, names, robot.parents):
        prev_post = np.eye(4) if parent < 0 else bodies[parent].post
        post = np.array(joint.post, dtype=float)
        r, p = post[:3, :3], post[:3, 3]
        bodies.append(
            TreeBody(
                name=name,
                joint=joint,
                parent=int(parent),
                origin=prev_post @ joint.pre @ motion(joint.type, joint.offset),
                post=post,
                mass=float(link.mass),
                com=r @ np.asarray(link.com, dtype=float) + p,
                inertia=rotate_inertia(r, np.asarray(link.inertia, dtype=float)),
                shapes=tuple((s, post @ s.pose) for s in link.shapes),
                mimic=mimic.get(joint.name),
            )
        )
    index = {name: k for k, name in enumerate(robot.link_names)}

    def placed(name: str, parent: str, pose: np.ndarray) -> ExportFrame:
        k = index.get(parent, -1)
        to_joint = np.eye(4) if k < 0 else bodies[k].post
        return ExportFrame(name, k, to_joint @ np.asarray(pose, dtype=float))

    tool = placed(robot.tool_name, robot.tool_link, robot.tool)
    frames = [placed(f.name, f.parent, f.pose) for f in robot.extra_frames]
    return ExportTree(robot.base_name, bodies, tool, frames)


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
        elif kind == "mesh":
            return self._mesh(g, shape, stem)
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

    def _mesh(self, g: ET.Element, shape: _design.Shape, stem: str) -> str:
        """A mesh shape: its triangles as an STL file in ``directory`` (so the export stands on its
        own), else the file reference it was read from; the scale either way."""
        d = shape.dims
        scale = {"scale": fmts(d["scale"])} if d["scale"] != (1.0, 1.0, 1.0) else {}
        if self.directory is not None and d["data"] is not None:
            fname = f"{self.robot}_{safe_name(stem)}.stl"
            self.directory.mkdir(parents=True, exist_ok=True)
            write_stl(self.directory / fname, d["data"].vertices, d["data"].faces, name=stem)
            ET.SubElement(g, "mesh", filename=self.prefix + fname, **scale)
            return "mesh"
        if d["file"] is not None:
            ET.SubElement(g, "mesh", filename=d["file"], **scale)
            return "mesh"
        v, _f = local_mesh(shape, self.segments)
        ET.SubElement(g, "box", size=fmts(v.max(axis=0) - v.min(axis=0)))
        return "mesh (approximated by its bounding box: give mesh_dir to keep it)"


def _shape_elements(
    link_el: ET.Element,
    shapes: Sequence[tuple[_design.Shape, np.ndarray]],
    stem: str,
    meshes: _Meshes,
) -> None:
    for k, (shape, pose) in enumerate(shapes):
        tags = ("visual", "collision") if shape.role is None else (shape.role,)
        for tag in tags:
            el = ET.SubElement(link_el, tag)
            _origin(el, pose)
            what = meshes.geometry(el, shape, f"{stem}_{k}_{shape.kind}")
            el.set("name", f"{stem}_{k}_{shape.kind}" + ("" if what == shape.kind else f": {what}"))
            # ElementTree keeps insertion order: put name first for readability.
            el.attrib = {"name": el.attrib.pop("name"), **el.attrib}


def _inertial(link_el: ET.Element, b: TreeBody) -> None:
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


def _moving_joint(root: ET.Element, b: TreeBody, parent: str) -> None:
    """The URDF joint of body ``b``: origin, parent and child links, axis z, limits, mimic."""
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
    if b.mimic is not None:
        src, mult, off = b.mimic
        ET.SubElement(j, "mimic", joint=src, multiplier=fmt(mult), offset=fmt(off))


class _JointNames:
    """Unique names for the fixed joints an export adds (``world_joint``, ``tool_joint``, one per
    named frame), beside the robot's joints."""

    def __init__(self, robot: Robot) -> None:
        self.used = {j.name for j in robot.joints}

    def __call__(self, name: str) -> str:
        out, k = name, 2
        while out in self.used:
            out, k = f"{name}_{k}", k + 1
        self.used.add(out)
        return out


def _fixed(root: ET.Element, name: str, pose: np.ndarray, parent: str, child: str) -> None:
    """A fixed joint ``name`` placing the empty link ``child`` at ``pose`` in ``parent``."""
    j = ET.SubElement(root, "joint", name=name, type="fixed")
    _origin(j, pose)
    ET.SubElement(j, "parent", link=parent)
    ET.SubElement(j, "child", link=child)
    ET.SubElement(root, "link", name=child)


def _build_urdf(robot: Robot, meshes: _Meshes, world: bool) -> str:
    tree = joint_frame_tree(robot)
    root = ET.Element("robot", name=robot.name)
    root.append(
        ET.Comment(
            f" armlab export of {robot.name!r}. Link {tree.base!r} is frame 0. Each moving link's "
            "frame is armlab's joint frame (joint offset baked into the joint origin; URDF q equals "
            f"armlab q). The tool point P is link {robot.tool_name!r}; named frames are empty links "
            f"on fixed joints. Gravity in frame 0: {fmts(robot.gravity_vector)} m/s^2 (not part of "
            "URDF). Infinite limits are written as +-1.7976931348623157e308. "
        )
    )
    joint_name = _JointNames(robot)
    if world:
        ET.SubElement(root, "link", name="world")
        j = ET.SubElement(root, "joint", name=joint_name("world_joint"), type="fixed")
        _origin(j, robot.base)
        ET.SubElement(j, "parent", link="world")
        ET.SubElement(j, "child", link=tree.base)
    base = ET.SubElement(root, "link", name=tree.base)
    _shape_elements(base, [(s, s.pose) for s in robot.base_shapes], "base", meshes)
    for b in tree.bodies:
        _moving_joint(root, b, tree.body_name(b.parent))
        link_el = ET.SubElement(root, "link", name=b.name)
        if robot.has_inertia:
            _inertial(link_el, b)
        _shape_elements(link_el, b.shapes, b.name, meshes)
    t = tree.tool
    _fixed(root, joint_name("tool_joint"), t.pose, tree.body_name(t.body), t.name)
    for f in tree.frames:
        _fixed(root, joint_name(f"{f.name}_joint"), f.pose, tree.body_name(f.body), f.name)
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
