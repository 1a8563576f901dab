"""URDF export and import of serial chains.

>>> import armlab
>>> from armlab.io.urdf import to_urdf, load_urdf
>>> robot = armlab.load("prrr")
>>> again = load_urdf(to_urdf(robot))
>>> bool(abs(again.fk([0.1, 0.2, -0.3, 0.4]) - robot.fk([0.1, 0.2, -0.3, 0.4])).max() < 1e-12)
True

Export (:func:`to_urdf`, :func:`write_urdf`)
============================================

armlab writes joint ``i`` as ``T_{i-1,i}(q) = pre_i Motion_z(q_i + offset_i) post_i``. A URDF joint
rotates (or slides) its child link frame about (along) an axis through that frame's origin, so the
URDF child link of joint ``i`` is armlab's *joint frame* ``i`` (after the motion), and ``post_i`` is
absorbed on both sides:

- joint ``i``: ``<origin>`` = ``post_{i-1} @ pre_i @ Motion_z(offset_i)`` (``post_0`` = identity, the
  offset baked in, so the URDF joint value equals armlab's ``q_i`` and the limits carry over
  unchanged), ``<axis xyz="0 0 1"/>``;
- link ``i``: the inertial (CoM ``post_i @ com``, inertia ``R I R^T`` with ``R`` the rotation of
  ``post_i``, written with ``rpy="0 0 0"``) and the shapes (``post_i @ shape.pose``) are expressed in
  the joint frame;
- a fixed joint ``tool_joint`` to an empty link ``tool`` at ``post_n @ robot.tool``: the tool point.

For the modified DH convention ``post`` is the identity and the URDF link frames are armlab's link
frames. The link ``base`` is frame 0; it carries ``robot.base_shapes``. With ``world=True`` (default)
an empty root link ``world`` and a fixed joint ``world_joint`` with ``<origin>`` = ``robot.base`` place
frame 0 in the world (this is how :func:`load_urdf` reads ``robot.base`` back); with ``world=False``
the root is ``base`` and ``robot.base`` is not written. URDF has no gravity; ``robot.gravity_vector`` is only
noted in a comment.

Limits: revolute joints with both limits infinite become ``continuous``. urdfdom (and so Pinocchio
and ROS) cannot read ``inf``, so an infinite limit, velocity or effort is written as
``+-1.7976931348623157e308`` (the largest double) and read back as infinite.

Geometry: each shape becomes a ``<visual>`` and an identical ``<collision>``. Cylinders, boxes and
spheres are URDF primitives (same conventions: centred, cylinder along z). Tubes and hollow boxes
have no URDF primitive: with ``mesh_dir`` they are written there as binary STL files of
:func:`armlab.model.design.shape_mesh` (in the shape's own frame; the visual's ``<origin>`` places it); without
``mesh_dir`` :func:`to_urdf` approximates them by their outer cylinder / box, and says so in the
visual's ``name``. :func:`write_urdf` always writes meshes, into ``<stem>_meshes/`` next to the file,
referenced by relative paths.

Numbers are written exactly: the shortest decimal that reads back as the same double (at most 17
significant digits).

Import (:func:`load_urdf`)
==========================

A serial chain (every link has at most one child joint) of ``revolute``, ``continuous``,
``prismatic`` and ``fixed`` joints becomes a ``general`` robot: armlab link frame ``i`` is the URDF
frame of the link moved by the ``i``-th moving joint, the joint's placement and axis (any direction
and sign, normalised; URDF's default is ``1 0 0``) go to ``Joint.xyz``, ``rpy`` and ``axis``, and the
offset is 0. Fixed joints are merged:

- inside the chain, the fixed child's transform goes into the next joint's placement, its inertial
  into the moving link before it (masses add, CoMs average, inertias combine by the parallel-axis
  theorem) and its visuals into that link's shapes;
- after the last moving joint the fixed transforms make ``robot.tool`` (the frame of the last link);
- before the first moving joint they go into the first joint's placement; their visuals become
  ``robot.base_shapes`` and their inertials are dropped (the base does not move).

An empty root link named ``world`` joined to the next link by a fixed joint is read as the world
placement ``robot.base``; gravity is then ``R_base^T (0, 0, -9.81)`` in frame 0 (ROS's z-up world),
else ``(0, 0, -9.81)``. Inertials are read from their ``<origin>`` as ``com = xyz`` and
``inertia = R I R^T``. Box, cylinder and sphere visuals become visual-only shapes; meshes,
``<collision>``, ``<dynamics>``, ``<transmission>`` and other extensions are ignored. If no link has an
inertial, the robot is kinematic only (``robot.has_inertia`` is False). A ``velocity`` or ``effort`` of
0, which some exporters write for "unspecified", is read as no limit.

Rejected, with a :class:`~armlab.ParseError` naming the file and the element: malformed XML, a root
that is not ``<robot>``, missing or non-numeric attributes, ``floating`` and ``planar`` joints,
``<mimic>``, branching trees, several roots, cycles, unknown links, a revolute or prismatic joint
without ``<limit>``. Non-physical values (a negative mass, an inertia that is not positive
definite or breaks the triangle inequality, a moving link without mass in a robot with masses,
``lower >= upper``, a zero axis) raise :class:`~armlab.ModelError`, also naming file and element.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import sys
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from armlab.errors import ArmlabError, ModelError, ParseError
from armlab.model import design as _design
from armlab.model.parts import Joint, Link, align_z, check_inertial, pose_matrix
from armlab.model.robot import Robot

__all__ = ["to_urdf", "write_urdf", "load_urdf", "ChainBody", "joint_frame_chain", "link_names"]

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


def _fmt_limit(x: float) -> str:
    """A limit, with +-inf written as +-BIG (see the module docstring)."""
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
# the chain in joint frames (shared with the MJCF exporter)


@dataclasses.dataclass(frozen=True)
class ChainBody:
    """One moving body of an export, in its joint frame (see the module docstring).

    ``origin`` (4, 4): joint frame ``i`` at ``q_i = 0`` in joint frame ``i-1`` (frame 0 for ``i = 1``),
    offset included; ``post`` (4, 4): link frame ``i`` in joint frame ``i``; ``com`` (3,) m and
    ``inertia`` (3, 3) kg m^2 (about the CoM) in joint-frame axes; ``shapes``: each shape with its pose
    in the joint frame."""

    name: str
    joint: Joint
    origin: np.ndarray
    post: np.ndarray
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    shapes: tuple[tuple[_design.Shape, np.ndarray], ...]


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


def joint_frame_chain(robot: Robot) -> tuple[list[ChainBody], np.ndarray]:
    """The robot as bodies in joint frames, and the tool pose ``post_n @ tool`` in joint frame n."""
    bodies = []
    prev_post = np.eye(4)
    for joint, link, name in zip(robot.joints, robot.links, link_names(robot)):
        origin = prev_post @ joint.pre @ motion(joint.type, joint.offset)
        post = np.array(joint.post, dtype=float)
        r, p = post[:3, :3], post[:3, 3]
        shapes = tuple((s, post @ s.pose) for s in link.shapes)
        bodies.append(
            ChainBody(
                name=name,
                joint=joint,
                origin=origin,
                post=post,
                mass=float(link.mass),
                com=r @ np.asarray(link.com, dtype=float) + p,
                inertia=rotate_inertia(r, np.asarray(link.inertia, dtype=float)),
                shapes=shapes,
            )
        )
        prev_post = post
    return bodies, prev_post @ robot.tool


def local_mesh(shape: _design.Shape, segments: int = 48) -> tuple[np.ndarray, np.ndarray]:
    """The closed mesh ``(V, F)`` of a shape in its own frame (its pose not applied)."""
    return _design.shape_mesh(dataclasses.replace(shape, pose=np.eye(4)), segments)


def _safe(name: str) -> str:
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
        self.robot = _safe(robot_name)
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
            # No mesh directory: the outer envelope (documented in the module docstring).
            if kind == "tube":
                ET.SubElement(g, "cylinder", radius=fmt(d["outer_radius"]), length=fmt(d["length"]))
            else:
                ET.SubElement(g, "box", size=fmts(d["size"]))
            return f"{kind} (approximated by its outer {'cylinder' if kind == 'tube' else 'box'})"
        else:
            fname = f"{self.robot}_{_safe(stem)}.stl"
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
        lim = {} if continuous else {"lower": _fmt_limit(lo), "upper": _fmt_limit(hi)}
        lim["effort"] = _fmt_limit(b.joint.effort_limit)
        lim["velocity"] = _fmt_limit(b.joint.velocity_limit)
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
    """The robot as URDF text (see the module docstring for the frames).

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


# ----------------------------------------------------------------------------------------------------
# import


class _Src:
    """The file (or "<string>") being read, for messages."""

    def __init__(self, name: str) -> None:
        self.name = name

    def parse(self, where: str, msg: str) -> ParseError:
        return ParseError(f"{self.name}: {where}: {msg}")

    def model(self, where: str, msg: str) -> ModelError:
        return ModelError(f"{self.name}: {where}: {msg}")


def _elem(tag: str, el: ET.Element, index: int | None = None) -> str:
    """``joint[@name='j2']`` (or ``joint[3]`` when unnamed: 1-based position among its kind)."""
    name = el.get("name")
    if name is not None:
        return f"{tag}[@name={name!r}]"
    return f"{tag}[{index}]" if index is not None else tag


def _attr(src: _Src, el: ET.Element, key: str, where: str) -> str:
    v = el.get(key)
    if v is None:
        raise src.parse(where, f"<{el.tag}> is missing the required attribute {key!r}")
    return v


def _numbers(src: _Src, text: str, n: int, where: str, *, allow_inf: bool = False) -> np.ndarray:
    parts = text.split()
    if len(parts) != n:
        raise src.parse(where, f"expected {n} number{'s' if n > 1 else ''}, got {text!r}")
    out = []
    for p in parts:
        try:
            v = float(p)
        except ValueError:
            raise src.parse(
                where, f"expected {n} number{'s' if n > 1 else ''}, got {text!r}"
            ) from None
        if math.isnan(v) or (math.isinf(v) and not allow_inf):
            raise src.parse(where, f"expected finite numbers, got {text!r}")
        out.append(v)
    return np.array(out)


def _number(
    src: _Src,
    el: ET.Element,
    key: str,
    where: str,
    default: float | None = None,
    *,
    allow_inf: bool = False,
) -> float:
    v = el.get(key)
    if v is None:
        if default is None:
            raise src.parse(where, f"<{el.tag}> is missing the required attribute {key!r}")
        return default
    return float(_numbers(src, v, 1, f"{where}/@{key}", allow_inf=allow_inf)[0])


def _read_origin(src: _Src, parent: ET.Element, where: str) -> tuple[np.ndarray, np.ndarray]:
    o = parent.find("origin")
    if o is None:
        return np.zeros(3), np.zeros(3)
    xyz = _numbers(src, o.get("xyz", "0 0 0"), 3, f"{where}/origin/@xyz")
    rpy = _numbers(src, o.get("rpy", "0 0 0"), 3, f"{where}/origin/@rpy")
    return xyz, rpy


@dataclasses.dataclass
class _ULink:
    name: str
    where: str
    inertial: _design.MassProperties | None  # in the URDF link frame; None: no (or zero) mass
    visuals: list[tuple[str, dict[str, Any], np.ndarray, str]]  # kind, dims, pose, where
    empty: bool


@dataclasses.dataclass
class _UJoint:
    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray
    xyz: np.ndarray
    rpy: np.ndarray
    axis: np.ndarray
    limits: np.ndarray
    velocity: float
    effort: float
    where: str


def _read_inertial(src: _Src, el: ET.Element, where: str) -> _design.MassProperties | None:
    w = f"{where}/inertial"
    m_el = el.find("mass")
    if m_el is None:
        raise src.parse(w, "<inertial> has no <mass>")
    mass = _number(src, m_el, "value", f"{w}/mass")
    i_el = el.find("inertia")
    if i_el is None:
        raise src.parse(w, "<inertial> has no <inertia>")
    vals = {
        k: _number(src, i_el, k, f"{w}/inertia") for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    }
    xyz, rpy = _read_origin(src, el, w)
    if mass < 0:
        raise src.model(f"{w}/mass/@value", f"expected a mass >= 0 kg, got {mass}")
    inertia = np.array(
        [
            [vals["ixx"], vals["ixy"], vals["ixz"]],
            [vals["ixy"], vals["iyy"], vals["iyz"]],
            [vals["ixz"], vals["iyz"], vals["izz"]],
        ]
    )
    p = np.linalg.eigvalsh(inertia)
    scale = max(float(np.abs(p).max()), 1e-300)
    if p[0] < -1e-12 * scale:
        raise src.model(
            f"{w}/inertia",
            f"expected a positive semi-definite inertia, but its principal moments are {p.tolist()} "
            "kg m^2",
        )
    if p[0] + p[1] < p[2] * (1 - 1e-9) - 1e-300:
        raise src.model(
            f"{w}/inertia",
            f"principal moments {p.tolist()} kg m^2 break the triangle inequality I1 + I2 >= I3 "
            "(no rigid body has them)",
        )
    if mass == 0:
        return None
    r = _design.rpy_to_matrix(rpy)
    return _design.MassProperties(mass=mass, com=xyz, inertia=rotate_inertia(r, inertia))


_GEOMETRY = {"box": ("size",), "cylinder": ("radius", "length"), "sphere": ("radius",)}


def _read_link(src: _Src, el: ET.Element, index: int) -> _ULink:
    where = _elem("link", el, index)
    name = _attr(src, el, "name", where)
    inertials = el.findall("inertial")
    if len(inertials) > 1:
        raise src.parse(where, "a link has at most one <inertial>")
    inertial = _read_inertial(src, inertials[0], where) if inertials else None
    visuals = []
    for k, v in enumerate(el.findall("visual"), start=1):
        w = f"{where}/visual[{k}]"
        xyz, rpy = _read_origin(src, v, w)
        g = v.find("geometry")
        if g is None or len(g) == 0:
            raise src.parse(w, "<visual> has no <geometry>")
        shape = g[0]
        gw = f"{w}/geometry/{shape.tag}"
        if shape.tag == "mesh":
            continue  # not an armlab shape: skipped (module docstring)
        if shape.tag not in _GEOMETRY:
            raise src.parse(
                gw, f"unknown geometry <{shape.tag}>; expected box, cylinder, sphere or mesh"
            )
        dims: dict[str, Any] = {}
        for key in _GEOMETRY[shape.tag]:
            text = _attr(src, shape, key, gw)
            values = _numbers(src, text, 3 if key == "size" else 1, f"{gw}/@{key}")
            if (values <= 0).any():
                raise src.model(f"{gw}/@{key}", f"expected positive dimensions (m), got {text!r}")
            dims[key] = tuple(values) if key == "size" else float(values[0])
        visuals.append((shape.tag, dims, pose_matrix(xyz, rpy), gw))
    empty = not inertials and el.find("visual") is None and el.find("collision") is None
    return _ULink(name, where, inertial, visuals, empty)


_SUPPORTED = ("revolute", "continuous", "prismatic", "fixed")


def _read_joint(src: _Src, el: ET.Element, index: int) -> _UJoint:
    where = _elem("joint", el, index)
    name = _attr(src, el, "name", where)
    jt = _attr(src, el, "type", where)
    if jt in ("floating", "planar"):
        raise src.parse(
            f"{where}/@type",
            f"{jt} joints are not supported: armlab reads serial chains of revolute, continuous, "
            "prismatic and fixed joints",
        )
    if jt not in _SUPPORTED:
        raise src.parse(
            f"{where}/@type", f"unknown joint type {jt!r}; expected one of {_SUPPORTED}"
        )
    if el.find("mimic") is not None:
        raise src.parse(
            f"{where}/mimic",
            "mimic joints are not supported: every armlab joint has its own variable",
        )
    parents = [p for p in (el.find("parent"),) if p is not None]
    children = [c for c in (el.find("child"),) if c is not None]
    if not parents:
        raise src.parse(where, "<joint> has no <parent>")
    if not children:
        raise src.parse(where, "<joint> has no <child>")
    parent = _attr(src, parents[0], "link", f"{where}/parent")
    child = _attr(src, children[0], "link", f"{where}/child")
    xyz, rpy = _read_origin(src, el, where)
    axis = np.array([1.0, 0.0, 0.0])
    a_el = el.find("axis")
    if a_el is not None:
        axis = _numbers(src, a_el.get("xyz", "1 0 0"), 3, f"{where}/axis/@xyz")
    limits = np.array([-math.inf, math.inf])
    velocity = effort = math.inf
    l_el = el.find("limit")
    if jt in ("revolute", "prismatic") and l_el is None:
        raise src.parse(where, f"a {jt} joint needs a <limit> (lower, upper, effort, velocity)")
    if jt != "fixed" and l_el is not None:
        lw = f"{where}/limit"
        effort = _big(_number(src, l_el, "effort", lw, allow_inf=True))
        velocity = _big(_number(src, l_el, "velocity", lw, allow_inf=True))
        for key, v in (("effort", effort), ("velocity", velocity)):
            if v < 0:
                raise src.model(f"{lw}/@{key}", f"expected a value >= 0, got {v}")
        effort = math.inf if effort == 0 else effort
        velocity = math.inf if velocity == 0 else velocity
        if jt != "continuous":
            lo = _big(_number(src, l_el, "lower", lw, 0.0, allow_inf=True))
            hi = _big(_number(src, l_el, "upper", lw, 0.0, allow_inf=True))
            if not lo < hi:
                raise src.model(lw, f"expected lower < upper, got lower = {lo}, upper = {hi}")
            limits = np.array([lo, hi])
    if jt != "fixed":
        norm = float(np.linalg.norm(axis))
        if norm < 1e-12:
            raise src.model(f"{where}/axis/@xyz", f"expected a non-zero axis, got {axis.tolist()}")
    origin = pose_matrix(xyz, rpy)
    return _UJoint(name, jt, parent, child, origin, xyz, rpy, axis, limits, velocity, effort, where)


def _big(v: float) -> float:
    """+-BIG (what exporters write for an infinite value) as +-inf."""
    return math.copysign(math.inf, v) if abs(v) >= BIG else v


def _chain(src: _Src, links: dict[str, _ULink], joints: list[_UJoint]) -> list[str | _UJoint]:
    """Checks that links and joints form one serial chain; returns it from the root:
    [root, joint, link, joint, link, ...]."""
    child_of: dict[str, _UJoint] = {}
    children: dict[str, list[_UJoint]] = {name: [] for name in links}
    for j in joints:
        for role, ref in (("parent", j.parent), ("child", j.child)):
            if ref not in links:
                raise src.parse(f"{j.where}/{role}", f"no <link> named {ref!r}")
        if j.child in child_of:
            raise src.parse(
                f"{j.where}/child",
                f"link {j.child!r} is already the child of joint {child_of[j.child].name!r} "
                "(a link has one parent joint)",
            )
        child_of[j.child] = j
        children[j.parent].append(j)
    for name, cj in children.items():
        if len(cj) > 1:
            raise src.parse(
                links[name].where,
                f"link {name!r} has {len(cj)} child joints ({', '.join(repr(j.name) for j in cj)}): "
                "a branching tree is not a serial chain",
            )
    roots = [name for name in links if name not in child_of]
    if len(roots) != 1:
        if not roots:
            raise src.parse("robot", "no root link (every link is the child of a joint: a cycle)")
        raise src.parse(
            "robot", f"{len(roots)} root links ({', '.join(map(repr, roots))}): expected one chain"
        )
    out: list[str | _UJoint] = [roots[0]]
    seen = {roots[0]}
    name = roots[0]
    while children[name]:
        j = children[name][0]
        name = j.child
        if name in seen:  # pragma: no cover - impossible with one parent per link and one root
            raise src.parse(j.where, "the chain has a cycle")
        seen.add(name)
        out += [j, name]
    missing = [n for n in links if n not in seen]
    if missing:
        raise src.parse(
            _elem("link", ET.Element("link", name=missing[0])),
            f"links {missing} are not connected to the root link {roots[0]!r} (a cycle?)",
        )
    return out


def _parse_xml(source: str | Path) -> tuple[_Src, ET.Element, Path | None]:
    path: Path | None = None
    if isinstance(source, bytes):
        source = source.decode("utf-8")
    if isinstance(source, str) and source.lstrip().startswith("<"):
        src, text = _Src("<string>"), source
    else:
        path = Path(source)
        src = _Src(str(path))
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise ParseError(f"{path}: no such file") from None
        except (OSError, UnicodeDecodeError) as e:
            raise ParseError(f"{path}: cannot read: {e}") from None
    try:
        root = ET.fromstring(text)
    except ET.ParseError as e:
        raise ParseError(f"{src.name}: not well-formed XML: {e}") from None
    if root.tag != "robot":
        raise src.parse(f"<{root.tag}>", "expected the root element <robot>")
    return src, root, path


def load_urdf(source: str | Path) -> Robot:
    """A :class:`~armlab.Robot` (convention "general") from a URDF file path or URDF text (a string
    starting with ``<``). See the module docstring for what is read and what is rejected."""
    src, root, path = _parse_xml(source)
    name = _attr(src, root, "name", "robot")
    links: dict[str, _ULink] = {}
    for k, el in enumerate(root.findall("link"), start=1):
        link = _read_link(src, el, k)
        if link.name in links:
            raise src.parse(link.where, f"a second <link> named {link.name!r}")
        links[link.name] = link
    joints: list[_UJoint] = []
    seen_joints: set[str] = set()
    for k, el in enumerate(root.findall("joint"), start=1):
        j = _read_joint(src, el, k)
        if j.name in seen_joints:
            raise src.parse(j.where, f"a second <joint> named {j.name!r}")
        seen_joints.add(j.name)
        joints.append(j)
    if not links:
        raise src.parse("robot", "no <link> elements")
    chain = _chain(src, links, joints)

    base = None
    gravity = np.array(WORLD_GRAVITY)
    first = links[str(chain[0])]
    mount = chain[1] if len(chain) > 1 else None
    if (
        first.name == "world"
        and first.empty
        and isinstance(mount, _UJoint)
        and mount.type == "fixed"
    ):
        # An empty "world" root fixed to the next link: the world placement of frame 0.
        base = mount.origin
        gravity = base[:3, :3].T @ gravity
        chain = chain[2:]

    # Walk the chain: k counts the moving joints so far (0: the base), f is the current URDF link
    # frame in armlab link frame k.
    f = np.eye(4)
    merged = True  # f is the identity, so a joint's xyz/rpy can be kept as written
    body_parts: list[list[tuple[_design.MassProperties, str]]] = [[]]
    body_shapes: list[list[_design.Shape]] = [[]]
    body_names: list[str] = [str(chain[0])]
    armlab_joints: list[Joint] = []
    for item in chain:
        if isinstance(item, str):
            link = links[item]
            k = len(body_parts) - 1
            if link.inertial is not None and k > 0:
                r, p = f[:3, :3], f[:3, 3]
                body_parts[k].append(
                    (
                        _design.MassProperties(
                            mass=link.inertial.mass,
                            com=r @ link.inertial.com + p,
                            inertia=rotate_inertia(r, link.inertial.inertia),
                        ),
                        link.name,
                    )
                )
            for kind, dims, pose, w in link.visuals:
                try:
                    body_shapes[k].append(_design.Shape(kind, dims, f @ pose, inertial=False))
                except ArmlabError as e:
                    raise src.model(w, str(e)) from None
            continue
        j = item
        if j.type == "fixed":
            f = f @ j.origin
            merged = False
            continue
        placement = f @ j.origin
        if merged:
            xyz, rpy = j.xyz, j.rpy
        else:
            xyz, rpy = xyz_rpy(placement)
        axis = j.axis
        align = np.eye(4)
        align[:3, :3] = align_z(axis / float(np.linalg.norm(axis)))
        armlab_joints.append(
            Joint(
                j.name,
                "prismatic" if j.type == "prismatic" else "revolute",
                j.limits,
                j.velocity,
                j.effort,
                dh=None,
                offset=0.0,
                pre=pose_matrix(xyz, rpy) @ align,
                post=align.T.copy(),
                xyz=tuple(float(v) for v in xyz),
                rpy=tuple(float(v) for v in rpy),
                axis=tuple(float(v) for v in axis),
            )
        )
        body_parts.append([])
        body_shapes.append([])
        body_names.append(j.child)
        f = np.eye(4)
        merged = True
    if not armlab_joints:
        raise src.parse("robot", "no moving joint (revolute, continuous or prismatic)")
    tool = f

    n = len(armlab_joints)
    any_mass = any(body_parts[1:])
    out_links: list[Link] | None = None
    if any_mass:
        out_links = []
        for k in range(1, n + 1):
            w = f"link[@name={body_names[k]!r}]"
            if not body_parts[k]:
                raise src.model(
                    w,
                    f"the link moved by joint {armlab_joints[k - 1].name!r} has no mass (no "
                    "<inertial>, or mass 0, on it or its fixed children); armlab needs a mass > 0 "
                    "on every moving link, or no <inertial> anywhere for a kinematic model",
                )
            parts = [p for p, _ in body_parts[k]]
            props = _design.combine(parts) if len(parts) > 1 else parts[0]
            where = (
                w if len(parts) == 1 else f"{w} (merged with {[s for _, s in body_parts[k][1:]]})"
            )
            try:
                check_inertial(props.mass, np.asarray(props.com), np.asarray(props.inertia), where)
            except ModelError as e:
                raise ModelError(f"{src.name}: {e}") from None
            out_links.append(
                Link(
                    body_names[k],
                    props.mass,
                    np.array(props.com),
                    np.array(props.inertia),
                    tuple(body_shapes[k]),
                    explicit=True,
                )
            )
    try:
        return Robot(
            name=name,
            convention="general",
            joints=armlab_joints,
            links=out_links,
            tool=tool,
            base=base,
            gravity_vector=gravity,
            base_shapes=body_shapes[0],
            description=f"Imported from URDF ({src.name}).",
            path=path,
        )
    except ModelError as e:
        msg = str(e)
        raise ModelError(msg if msg.startswith(src.name) else f"{src.name}: {msg}") from None
