"""The triangles of a robot at a configuration: its design shapes placed by forward kinematics, and
stick figures (cylinders through the frames, joint markers) for the bodies without shapes.

Numbers only (numpy): the pictures (:mod:`armlab.viz.robot`) and the web viewer draw from these.
Lengths are metres; poses are (4, 4) transforms; the output frame is the world (``robot.base`` places
frame 0 in it) or frame 0.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from armlab import _arrays
from armlab.errors import ArgumentError
from armlab.model import design as _design

__all__ = [
    "MESH_FACES",
    "RobotMesh",
    "robot_mesh",
    "robot_scale",
    "frame_along",
    "drawn_shape",
    "stick_shapes",
    "coincident_groups",
    "parent_frames",
    "frame_labels",
    "frame_bodies",
]


#: Triangles of each mesh shape in the pictures (a mesh above it is simplified to it).
MESH_FACES = 1500


class RobotMesh(NamedTuple):
    """Triangles of a robot at one configuration.

    Attributes:
        triangles: (M, 3, 3) m, vertex positions (world frame, or frame 0), counter-clockwise seen
            from outside (outward normals).
        link: (M,) int, the body each triangle belongs to: 0 the base (frame 0), i = 1..nb link i
            (``robot.links[i - 1]``, one per moving joint).
        stick: (M,) bool, True for triangles of the stick figure drawn for links without shapes.
        material: (M,) object, the material name of the shape (None for sticks and unnamed
            materials).
        part: (M,) int, which primitive (shape or stick piece) the triangle belongs to, numbered in
            the order they were meshed.
        axis: (P, 3), the long axis (local z) of each primitive in the output frame, unit vectors.
        bore: (M,) m, for a face of the inner wall of a tube or hollow box the bore's width (the
            tube's inner diameter, the smaller inner side of the box); 0 for every other face.
    """

    triangles: np.ndarray
    link: np.ndarray
    stick: np.ndarray
    material: np.ndarray
    part: np.ndarray
    axis: np.ndarray
    bore: np.ndarray


def transform_points(t: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Points ``v`` (..., 3) mapped by the (4, 4) transform ``t``."""
    return v @ t[:3, :3].T + t[:3, 3]


def robot_scale(robot: Any) -> float:
    """A pose-independent length (m): the sum of the DH lengths, the prismatic strokes and the tool
    offset, or the frames' spread at q = 0 for a general chain."""
    total = float(np.linalg.norm(robot.tool[:3, 3]))
    for j in robot.joints:
        if j.dh is not None:
            total += abs(j.dh.a) + abs(j.dh.d)
        else:
            total += float(np.linalg.norm(j.pre[:3, 3]) + np.linalg.norm(j.post[:3, 3]))
        if j.type == "prismatic":
            lo, hi = j.limits
            stroke = hi - lo if math.isfinite(hi - lo) else 1.0
            total += abs(stroke)
    return total if total > 1e-9 else 1.0


def frame_along(p0: np.ndarray, p1: np.ndarray) -> tuple[np.ndarray, float]:
    """A (4, 4) pose centred between the points p0 and p1 (3,) m with z along p1 - p0, and their
    distance (m)."""
    d = p1 - p0
    length = float(np.linalg.norm(d))
    z = d / length if length > 0 else np.array([0.0, 0.0, 1.0])
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    t = np.eye(4)
    t[:3, :3] = np.column_stack([x, y, z])
    t[:3, 3] = (p0 + p1) / 2.0
    return t, length


def drawn_shape(kind: str, dims: dict[str, Any], pose: np.ndarray) -> _design.Shape:
    """A shape that is drawn only (no mass): ``kind`` and ``dims`` (m) as in
    :class:`armlab.model.design.Shape`, placed by ``pose`` (4, 4)."""
    return _design.Shape(kind, dims, pose, inertial=False)


def coincident_groups(points: list[np.ndarray], tol: float) -> list[list[int]]:
    """Indices of points that coincide, grouped in order of first appearance: i joins the group of
    the first j before it whose point lies within ``tol`` (m) of its own in every array of
    ``points`` (each (N, 3), e.g. the frame origins at several configurations)."""
    groups: list[list[int]] = []
    for i in range(len(points[0])):
        for g in groups:
            if all(np.linalg.norm(p[g[0]] - p[i]) < tol for p in points):
                g.append(i)
                break
        else:
            groups.append([i])
    return groups


def _pose_at(p: np.ndarray) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = p
    return t


def _rigid(t: np.ndarray) -> np.ndarray:
    """Re-orthonormalise a computed pose (it passed through products of float transforms)."""
    u, _, vt = np.linalg.svd(t[:3, :3])
    out = np.eye(4)
    out[:3, :3] = u @ vt
    out[:3, 3] = t[:3, 3]
    return out


# ----------------------------------------------------------------------------------------------------
# stick figures


def parent_frames(robot: Any) -> list[int]:
    """(nb,) the frame index (in ``robot.fk_all`` order: 0 the base, i link i) of the body each
    moving joint hangs from: ``robot.parents[i] + 1``."""
    return [int(p) + 1 for p in robot.parents]


def frame_bodies(robot: Any) -> list[int]:
    """(F,) the body (0 the base, i link i) each frame of ``robot.frames`` is fixed to: the base,
    each link its own, the tool its ``tool_link``, the extra frames their parent link."""
    body = {name: i for i, name in enumerate((robot.base_name, *robot.link_names))}
    out = list(range(robot.nb + 1)) + [body[robot.tool_link]]
    return out + [body[f.parent] for f in robot.extra_frames]


def frame_labels(robot: Any) -> list[str]:
    """The label of each frame of ``robot.frames``: for a DH chain the numbers 0..n and "P" (the
    tool), else the frame names; extra named frames (``robot.extra_frames``) by their names."""
    if robot.dh is not None:
        head = [str(i) for i in range(robot.nb + 1)] + ["P"]
    else:
        head = list(robot.frames[: robot.nb + 2])
    return head + [f.name for f in robot.extra_frames]


def _body_polylines(robot: Any, q: np.ndarray, frames: np.ndarray) -> dict[int, list[list]]:
    """Polylines of each body (0..nb) through the frame origins and the DH "elbows", so that the
    sticks follow the common normals; the stroke of a prismatic joint (along its axis) belongs to
    the link it moves. In a tree (or a general chain) each link is drawn from its parent's frame
    through its joint frame to its own frame, and from its frame to the tool and to each named frame
    fixed to it."""
    n = robot.nb
    o = frames[:, :3, 3]
    z = frames[:, :3, 2]

    def d_now(j: int) -> float:  # d_j of row j (1-based) at this q
        row = robot.joints[j - 1].dh
        if robot.joints[j - 1].type == "prismatic":
            return float(q[j - 1] + row.offset)
        return float(row.d)

    pieces: dict[int, list[list[np.ndarray]]] = {i: [] for i in range(n + 1)}
    prismatic = [None] + [j.type == "prismatic" for j in robot.joints]
    if robot.dh is not None and robot.convention == "modified":  # a DH chain
        elbow = {j: o[j] - d_now(j) * z[j] for j in range(1, n + 1)}  # o_{j-1} + a_{j-1} x_{j-1}
        for j in range(1, n + 1):
            if prismatic[j]:
                pieces[j - 1].append([o[j - 1], elbow[j]])
                pieces[j].append([elbow[j], o[j]])
            else:
                pieces[j - 1].append([o[j - 1], elbow[j], o[j]])
    elif robot.dh is not None:  # standard DH
        elbow = {j: o[j - 1] + d_now(j) * z[j - 1] for j in range(1, n + 1)}
        for j in range(1, n + 1):
            pieces[j].append([o[j - 1], elbow[j], o[j]])
    else:  # general: through each joint frame's origin (fixed in the parent link)
        for j, p in enumerate(parent_frames(robot), start=1):
            jo = (frames[p] @ robot.joints[j - 1].pre)[:3, 3]
            pieces[p].append([o[p], jo])
            pieces[j].append([jo, o[j]])
    for k, body in enumerate(frame_bodies(robot)[n + 1 :], start=n + 1):  # tool, named frames
        pieces[body].append([o[body], o[k]])
    return pieces


def _polyline_shapes(pts: list[np.ndarray], r: float, scale: float) -> list[_design.Shape]:
    """Cylinders of radius ``r`` along a polyline, and spheres that round its bends."""
    out = []
    for a, b in zip(pts[:-1], pts[1:]):
        pose, length = frame_along(a, b)
        if length > 1e-6 * scale:
            out.append(drawn_shape("cylinder", {"radius": r, "length": length}, pose))
    for k in range(1, len(pts) - 1):  # round the bends
        if min(np.linalg.norm(pts[k] - pts[k - 1]), np.linalg.norm(pts[k + 1] - pts[k])) > (
            1e-6 * scale
        ):
            out.append(drawn_shape("sphere", {"radius": r}, _pose_at(pts[k])))
    return out


def stick_shapes(robot: Any, q: np.ndarray, frames: np.ndarray) -> dict[int, list]:
    """Cylinders (and joint markers) for the bodies without shapes, in frame 0: body (0 the base,
    i = 1..nb link i) -> shapes.

    Args:
        robot: an :class:`armlab.Robot`; q: (n,) joint values (m, rad).
        frames: (F, 4, 4) ``robot.fk_all(q)`` (every frame of ``robot.frames``), frame 0.
    """
    n = robot.nb
    scale = robot_scale(robot)
    radius = 0.02 * scale
    out: dict[int, list] = {i: [] for i in range(n + 1)}
    for body, plist in _body_polylines(robot, q, frames).items():
        r = radius * (1.25 if body == 0 else 1.0)
        for pts in plist:
            out[body] += _polyline_shapes(pts, r, scale)
    # joint markers at each joint frame (frames[parent] @ pre_j: the joint moves about or along its
    # z axis): a drum on a revolute axis (the moving link's colour), a guide block on a prismatic
    # one (fixed to the parent link; the stroke slides through it)
    for j, p in enumerate(parent_frames(robot), start=1):
        joint = robot.joints[j - 1]
        jt = _rigid(frames[p] @ joint.pre)
        if joint.type == "revolute":
            drum = {"radius": 1.7 * radius, "length": 4.5 * radius}
            out[j].append(drawn_shape("cylinder", drum, jt))
        else:
            guide = {"size": (3.4 * radius, 3.4 * radius, 3.0 * radius)}
            out[p].append(drawn_shape("box", guide, jt))
    tool_point = drawn_shape("sphere", {"radius": 1.2 * radius}, _pose_at(frames[n + 1, :3, 3]))
    out[frame_bodies(robot)[n + 1]].append(tool_point)
    return out


# ----------------------------------------------------------------------------------------------------
# the mesh


def _bore(shape: _design.Shape, v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """(m,) m: the bore width for the faces of a hollow shape's inner wall (their normal points
    towards the shape's axis), 0 for the others; v, f as from ``shape_mesh`` (in the link frame)."""
    out = np.zeros(len(f))
    if shape.kind == "tube":
        width = 2.0 * shape.dims["inner_radius"]
    elif shape.kind == "hollow_box":
        width = min(shape.dims["size"][:2]) - 2.0 * shape.dims["wall"]
    else:
        return out
    local = (v - shape.pose[:3, 3]) @ shape.pose[:3, :3]  # back to the shape's own axes
    tri = local[f]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    c = tri.mean(axis=1)
    inner = np.einsum("ij,ij->i", n[:, :2], c[:, :2]) < -1e-12
    out[inner] = width
    return out


class _Parts:
    """The meshed primitives of a robot, gathered in order, and the :class:`RobotMesh` of them."""

    def __init__(self, to_out: np.ndarray, segments: int, mesh_faces: int | None = None) -> None:
        self.to_out, self.segments, self.mesh_faces = to_out, segments, mesh_faces
        self.tris, self.link, self.stick, self.material = [], [], [], []
        self.part, self.axes, self.bore = [], [], []

    def add(self, shape: _design.Shape, t: np.ndarray, body: int, is_stick: bool) -> None:
        """Meshes ``shape`` (posed in the frame that ``t`` places in frame 0) as part of ``body``."""
        v, f = _design.shape_mesh(shape, self.segments)
        if shape.kind == "mesh" and self.mesh_faces is not None:
            v, f = _design.simplify_mesh(v, f, self.mesh_faces)
        self.bore.append(_bore(shape, v, f))
        placed = self.to_out @ t
        self.part.append(np.full(len(f), len(self.tris)))
        self.axes.append(placed[:3, :3] @ shape.pose[:3, 2])
        self.tris.append(transform_points(placed, v)[f])
        self.link.append(np.full(len(f), body))
        self.stick.append(np.full(len(f), is_stick))
        self.material.append(np.full(len(f), None if is_stick else shape.material, dtype=object))

    def mesh(self) -> RobotMesh:
        if not self.tris:
            none = np.zeros(0, int)
            empty = (np.zeros((0, 3, 3)), none, np.zeros(0, bool), np.zeros(0, object), none)
            return RobotMesh(*empty, np.zeros((0, 3)), np.zeros(0))
        return RobotMesh(
            np.concatenate(self.tris),
            np.concatenate(self.link).astype(int),
            np.concatenate(self.stick).astype(bool),
            np.concatenate(self.material),
            np.concatenate(self.part).astype(int),
            np.array(self.axes),
            np.concatenate(self.bore),
        )


def _pedestal(robot: Any) -> _design.Shape | None:
    """A cylinder from the floor (world z = 0) up to frame 0 (world frame), or None when frame 0
    does not stand above the floor."""
    o0 = robot.base[:3, 3]
    if o0[2] <= 1e-9:
        return None
    r = 0.05 * robot_scale(robot)
    pose, length = frame_along(np.array([o0[0], o0[1], 0.0]), o0)
    return drawn_shape("cylinder", {"radius": r, "length": length}, pose)


def robot_mesh(
    robot: Any,
    q: Any,
    *,
    world: bool = True,
    segments: int = 32,
    sticks: bool | None = None,
    mesh_faces: int | None = MESH_FACES,
) -> RobotMesh:
    """The triangles of the robot's geometry at ``q``.

    Every shape of link i = 1..nb (``robot.links[i - 1].shapes``, posed in link frame i; every moving
    joint of a tree has one, mimic joints included) is meshed with
    :func:`armlab.model.design.shape_mesh` and placed by ``robot.fk_all(q)[i]``; the base shapes
    (``robot.base_shapes``) are in frame 0. Collision-only shapes (``role="collision"``) are not
    drawn. A mesh shape of more than ``mesh_faces`` triangles is drawn simplified to that budget
    (:func:`armlab.model.design.simplify_mesh`): matplotlib sorts and draws every triangle
    itself, so a full arm of visual meshes (the Panda's: 150 000 triangles) would take minutes.
    Links without drawn shapes (and the base, if it has none) are
    drawn as sticks: cylinders through the frame origins and the DH elbows, a drum on each revolute
    axis and a carriage on each prismatic one, and a pedestal from the floor up to frame 0 when
    ``world`` and frame 0 is above the floor.

    Args:
        robot: an :class:`armlab.Robot`.
        q: (n,) joint values (m, rad).
        world: True for world coordinates (``robot.base @ T_0_X``), False for frame 0.
        segments: sides of each circle in the meshes.
        sticks: True draws every link as a stick, False never; None (default) for the links without
            shapes.
        mesh_faces: the face budget of each mesh shape (None: full meshes).

    Returns:
        :class:`RobotMesh`.
    """
    q = _arrays.joint_array(q, robot.n)
    if q.ndim != 1:
        raise ArgumentError(f"q: expected one configuration ({robot.n},), got shape {q.shape}")
    _arrays.check_finite(q, "q")
    frames = np.asarray(robot.fk_all(q))  # (F, 4, 4): every frame, in frame 0
    to_out = robot.base if world else np.eye(4)
    parts = _Parts(to_out, segments, mesh_faces)
    sticks_of = None
    for body in range(robot.nb + 1):
        shapes = robot.base_shapes if body == 0 else robot.links[body - 1].shapes
        shapes = [s for s in shapes if s.drawn]
        if (not shapes) if sticks is None else sticks:
            if sticks_of is None:
                sticks_of = stick_shapes(robot, q, frames)
            for s in sticks_of[body]:
                parts.add(s, np.eye(4), body, True)
        if shapes and sticks is not True:
            for s in shapes:
                parts.add(s, frames[body], body, False)
    base_as_stick = (not [s for s in robot.base_shapes if s.drawn]) if sticks is None else sticks
    pedestal = _pedestal(robot) if world and base_as_stick else None
    if pedestal is not None:
        parts.add(pedestal, np.linalg.inv(to_out), 0, True)
    return parts.mesh()
