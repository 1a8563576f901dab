"""Pictures of arms and their workspaces (matplotlib).

This module imports matplotlib, so ``import armlab`` does not import it; import ``armlab.plot`` when
you want a picture. The figures are built on :class:`matplotlib.figure.Figure` objects when this module
creates them for saving (no pyplot state, nothing left open); pass your own ``ax`` to draw into a
pyplot figure or a notebook.

- :func:`draw_robot`: the arm in 3D from its design geometry (every link's shapes placed by forward
  kinematics, shaded, a colour per link), or as sticks for links without shapes; DH frames on request.
- :func:`plot_frames`: the frames 0..n and the tool frame P as x/y/z triads (red, green, blue).
- :func:`draw_robot_side`: a flat side view of the same geometry on a 2D axes (used as context in the
  workspace pictures).
- :func:`plot_workspace`: the sampled workspace as a point cloud and plane sections with outlines.
- :func:`plot_manipulability_map`: the per-cell maximum manipulability over a plane, with the
  near-singular samples marked.
- :func:`save_robot_figure`, :func:`save_figure`: PNG, SVG or PDF by the file's suffix.

Coordinates are metres; the world frame is the floor frame of the model (``robot.base`` places frame 0
in it). Angles shown in titles are in degrees (a display boundary), the API takes radians.

>>> import matplotlib
>>> matplotlib.use("Agg")
>>> import armlab
>>> from armlab import plot
>>> robot = armlab.load("prrr")
>>> ax = plot.draw_robot(robot, robot.pose("home"))
>>> ax.name
'3d'
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import matplotlib
import numpy as np
from matplotlib import colors as mcolors
from matplotlib import patheffects
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from mpl_toolkits.mplot3d import (
    Axes3D,  # noqa: F401  (registers the "3d" projection)
    proj3d,
)
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

from armlab import _arrays
from armlab import workspace as _ws
from armlab.errors import ArgumentError
from armlab.model import design as _design

__all__ = [
    "PALETTE",
    "BASE_COLOR",
    "RobotMesh",
    "robot_mesh",
    "shade",
    "draw_robot",
    "plot_frames",
    "draw_robot_side",
    "save_robot_figure",
    "save_figure",
    "plot_workspace",
    "plot_manipulability_map",
    "describe_q",
]

#: Link colours, link 1 first (muted, distinguishable, and readable in greyscale by lightness).
PALETTE = (
    "#4a7bb7",  # blue
    "#e8903c",  # orange
    "#53a06d",  # green
    "#c9505f",  # red
    "#8a6cbf",  # purple
    "#3aa6b4",  # teal
    "#b58a3f",  # ochre
    "#d67fb6",  # pink
)
#: Colour of the fixed base (frame 0) geometry.
BASE_COLOR = "#a9afb7"
_MATERIAL_COLORS = {"steel": "#6e757e", "stainless_304": "#8b9299"}
_AXIS_COLORS = ("#d62728", "#2ca02c", "#1f77b4")  # x red, y green, z blue
_FLOOR_COLOR = "#f3f4f6"
_GRID_COLOR = "#c9cdd3"
_SHADOW_COLOR = "#d5d8dd"
_DEFAULT_VIEW = (22.0, -58.0)  # (elevation, azimuth) in degrees
_SUFFIXES = (".png", ".svg", ".pdf")


# ----------------------------------------------------------------------------------------------------
# geometry


class RobotMesh(NamedTuple):
    """Triangles of a robot at one configuration.

    Attributes:
        triangles: (M, 3, 3) m, vertex positions (world frame, or frame 0), counter-clockwise seen
            from outside (outward normals).
        link: (M,) int, the body each triangle belongs to: 0 the base (frame 0), i = 1..n link i.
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


def _transform(t: np.ndarray, v: np.ndarray) -> np.ndarray:
    return v @ t[:3, :3].T + t[:3, 3]


def _robot_scale(robot: Any) -> float:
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


def _frame_along(p0: np.ndarray, p1: np.ndarray) -> tuple[np.ndarray, float]:
    """A (4, 4) pose centred between p0 and p1 with z along p1 - p0, and the distance (m)."""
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


def _shape(kind: str, dims: dict[str, Any], pose: np.ndarray) -> _design.Shape:
    return _design.Shape(kind, dims, pose, inertial=False)


def _stick_shapes(robot: Any, q: np.ndarray, frames: np.ndarray) -> dict[int, list]:
    """Cylinders (and joint markers) for the bodies without shapes, in frame 0: body -> shapes."""
    n = robot.n
    o = frames[:, :3, 3]
    z = frames[:, :3, 2]
    scale = _robot_scale(robot)
    radius = 0.02 * scale

    def d_now(j: int) -> float:  # d_j of row j (1-based) at this q
        row = robot.joints[j - 1].dh
        if robot.joint_types[j - 1] == "prismatic":
            return float(q[j - 1] + row.offset)
        return float(row.d)

    # polyline pieces of each body through the DH "elbows", so the sticks follow the common normals;
    # the stroke of a prismatic joint (along its axis) belongs to the link it moves
    pieces: dict[int, list[list[np.ndarray]]] = {i: [] for i in range(n + 1)}
    prismatic = [None] + [t == "prismatic" for t in robot.joint_types]
    if robot.convention == "modified":
        elbow = {j: o[j] - d_now(j) * z[j] for j in range(1, n + 1)}  # o_{j-1} + a_{j-1} x_{j-1}
        for j in range(1, n + 1):
            if prismatic[j]:
                pieces[j - 1].append([o[j - 1], elbow[j]])
                pieces[j].append([elbow[j], o[j]])
            else:
                pieces[j - 1].append([o[j - 1], elbow[j], o[j]])
        pieces[n].append([o[n], o[n + 1]])
    elif robot.convention == "standard":
        elbow = {j: o[j - 1] + d_now(j) * z[j - 1] for j in range(1, n + 1)}
        for j in range(1, n + 1):
            pieces[j].append([o[j - 1], elbow[j], o[j]])
        pieces[n].append([o[n], o[n + 1]])
    else:  # general chain: through each joint frame's origin (fixed in the parent link)
        jo = {j: (frames[j - 1] @ robot.joints[j - 1].pre)[:3, 3] for j in range(1, n + 1)}
        for j in range(1, n + 1):
            pieces[j - 1].append([o[j - 1], jo[j]])
            pieces[j].append([jo[j], o[j]])
        pieces[n].append([o[n], o[n + 1]])

    out: dict[int, list] = {i: [] for i in range(n + 1)}
    for body, plist in pieces.items():
        r = radius * (1.25 if body == 0 else 1.0)
        for pts in plist:
            for a, b in zip(pts[:-1], pts[1:]):
                pose, length = _frame_along(a, b)
                if length > 1e-6 * scale:
                    out[body].append(_shape("cylinder", {"radius": r, "length": length}, pose))
            for k in range(1, len(pts) - 1):  # round the bends
                if (
                    min(np.linalg.norm(pts[k] - pts[k - 1]), np.linalg.norm(pts[k + 1] - pts[k]))
                    > 1e-6 * scale
                ):
                    out[body].append(_shape("sphere", {"radius": r}, _pose_at(pts[k])))
    # joint markers at each joint frame (frames[j-1] @ pre_j: the joint moves about or along its z
    # axis): a drum on a revolute axis (the moving link's colour), a guide block on a prismatic one
    # (fixed to the parent link; the stroke slides through it)
    for j in range(1, n + 1):
        joint = robot.joints[j - 1]
        jt = _rigid(frames[j - 1] @ joint.pre)
        if joint.type == "revolute":
            drum = {"radius": 1.7 * radius, "length": 4.5 * radius}
            out[j].append(_shape("cylinder", drum, jt))
        else:
            guide = {"size": (3.4 * radius, 3.4 * radius, 3.0 * radius)}
            out[j - 1].append(_shape("box", guide, jt))
    out[n].append(_shape("sphere", {"radius": 1.2 * radius}, _pose_at(o[n + 1])))  # the tool point
    return out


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


def robot_mesh(
    robot: Any,
    q: Any,
    *,
    world: bool = True,
    segments: int = 32,
    sticks: bool | None = None,
) -> RobotMesh:
    """The triangles of the robot's geometry at ``q``.

    Every shape of link i (``robot.links[i - 1].shapes``, posed in link frame i) is meshed with
    :func:`armlab.model.design.shape_mesh` and placed by ``robot.fk_all(q)[i]``; the base shapes
    (``robot.base_shapes``) are in frame 0. Links without shapes (and the base, if it has none) are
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

    Returns:
        :class:`RobotMesh`.
    """
    q = _arrays.joint_array(q, robot.n)
    if q.ndim != 1:
        raise ArgumentError(f"q: expected one configuration ({robot.n},), got shape {q.shape}")
    _arrays.check_finite(q, "q")
    frames = np.asarray(robot.fk_all(q))  # (n + 2, 4, 4): 0..n and P, in frame 0
    to_out = robot.base if world else np.eye(4)
    tris, link, stick, material, part, axes, bore = [], [], [], [], [], [], []

    def add(shape: _design.Shape, t: np.ndarray, body: int, is_stick: bool) -> None:
        v, f = _design.shape_mesh(shape, segments)
        bore.append(_bore(shape, v, f))
        placed = to_out @ t
        part.append(np.full(len(f), len(tris)))
        axes.append(placed[:3, :3] @ shape.pose[:3, 2])
        tris.append(_transform(placed, v)[f])
        link.append(np.full(len(f), body))
        stick.append(np.full(len(f), is_stick))
        material.append(np.full(len(f), None if is_stick else shape.material, dtype=object))

    stick_shapes = None
    for body in range(robot.n + 1):
        shapes = robot.base_shapes if body == 0 else robot.links[body - 1].shapes
        want_stick = (not shapes) if sticks is None else sticks
        if want_stick:
            if stick_shapes is None:
                stick_shapes = _stick_shapes(robot, q, frames)
            for s in stick_shapes[body]:
                add(s, np.eye(4), body, True)
        if shapes and sticks is not True:
            for s in shapes:
                add(s, frames[body], body, False)
    base_as_stick = (not robot.base_shapes) if sticks is None else sticks
    if world and base_as_stick:
        # a pedestal from the floor (world z = 0) to frame 0 when frame 0 stands above the floor
        o0 = robot.base[:3, 3]
        if o0[2] > 1e-9:
            r = 0.05 * _robot_scale(robot)
            pose, length = _frame_along(np.array([o0[0], o0[1], 0.0]), o0)
            ped = _shape("cylinder", {"radius": r, "length": length}, pose)
            add(ped, np.linalg.inv(to_out), 0, True)
    if not tris:
        none = np.zeros(0, int)
        return RobotMesh(
            np.zeros((0, 3, 3)),
            none,
            np.zeros(0, bool),
            np.zeros(0, object),
            none,
            np.zeros((0, 3)),
        )
    return RobotMesh(
        np.concatenate(tris),
        np.concatenate(link).astype(int),
        np.concatenate(stick).astype(bool),
        np.concatenate(material),
        np.concatenate(part).astype(int),
        np.array(axes),
        np.concatenate(bore),
    )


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


def _over(tris: np.ndarray, box: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """Whether each triangle's centroid lies over the (x, y) box ``(lo, hi)``."""
    c = tris[:, :, :2].mean(axis=1)
    return np.all((c >= box[0]) & (c <= box[1]), axis=1)


def _split(tris: np.ndarray, keep: list[np.ndarray], d: np.ndarray, sel: np.ndarray):
    """Splits the triangles selected by ``sel`` where the signed distances ``d`` (M, 3) of their
    vertices to a plane change sign (each into a triangle and a quad, two triangles), keeping the
    winding; triangles not selected, or not crossing, are unchanged."""
    up = d > 0.0
    nup = up.sum(axis=1)
    cross = sel & (nup > 0) & (nup < 3)
    out_t, out_k = [tris[~cross]], [[x[~cross] for x in keep]]
    if cross.any():
        t, u, dd = tris[cross], up[cross], d[cross]
        # the lone vertex (alone on its side) first, rotating cyclically so the winding stays
        lone = np.where(u.sum(axis=1) == 1, np.argmax(u, axis=1), np.argmax(~u, axis=1))
        i = np.arange(len(t))
        a, b, c = t[i, lone], t[i, (lone + 1) % 3], t[i, (lone + 2) % 3]
        da, db, dc = dd[i, lone], dd[i, (lone + 1) % 3], dd[i, (lone + 2) % 3]
        ab = a + (da / (da - db))[:, None] * (b - a)
        ac = a + (da / (da - dc))[:, None] * (c - a)
        for piece in (np.stack([a, ab, ac], 1), np.stack([ab, b, c], 1), np.stack([ab, c, ac], 1)):
            out_t.append(piece)
            out_k.append([x[cross] for x in keep])
    return np.concatenate(out_t), [np.concatenate([k[j] for k in out_k]) for j in range(len(keep))]


def _slice(tris: np.ndarray, keep: list[np.ndarray], axis: np.ndarray, spacing: float):
    """Cuts triangles by the planes ``p . axis = k * spacing`` (k integer). Shapes with parallel axes
    (a sleeve on its column) are cut at the same places, so their faces pair up in depth and the
    painter's sort orders them right."""
    for _ in range(200):
        s = tris @ axis  # (M, 3)
        k = np.floor(s.min(axis=1) / spacing + 1.0 + 1e-9)  # first plane above the lowest vertex
        h = k * spacing
        crossing = h < s.max(axis=1) - 1e-9 * spacing
        if not crossing.any():
            break
        tris, keep = _split(tris, keep, s - h[:, None], crossing)
    return tris, keep


def _subdivide(tris: np.ndarray, keep: Sequence[np.ndarray], max_edge: float):
    """Split triangles at the midpoint of their longest edge until no edge exceeds ``max_edge``, so
    that the painter's sort of mplot3d (by mean depth) sees small faces. Winding is kept; the arrays
    in ``keep`` (one value per triangle) follow their triangle."""
    keep = list(keep)
    for _ in range(24):
        e = np.linalg.norm(tris[:, [1, 2, 0]] - tris, axis=2)  # edge k: vertex k -> k+1
        k = np.argmax(e, axis=1)
        big = e[np.arange(len(tris)), k] > max_edge
        if not big.any():
            break
        t = tris[big]
        kk = k[big]
        idx = np.arange(len(t))
        a = t[idx, kk]
        b = t[idx, (kk + 1) % 3]
        c = t[idx, (kk + 2) % 3]
        m = (a + b) / 2.0
        new = np.concatenate([np.stack([a, m, c], 1), np.stack([m, b, c], 1)])
        tris = np.concatenate([tris[~big], new])
        keep = [np.concatenate([x[~big], x[big], x[big]]) for x in keep]
    return tris, keep


def _normals(tris: np.ndarray) -> np.ndarray:
    n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return n / np.where(length > 0, length, 1.0)


def _view_vector(elev: float, azim: float) -> np.ndarray:
    """Unit vector from the scene towards a camera at (elev, azim) degrees (mplot3d's convention)."""
    e, a = math.radians(elev), math.radians(azim)
    return np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])


def _default_light(elev: float, azim: float) -> np.ndarray:
    """A key light above the camera and to its left."""
    return _view_vector(min(elev + 35.0, 80.0), azim - 40.0)


def shade(
    normals: np.ndarray,
    rgb: np.ndarray,
    light: Any,
    view: Any,
    *,
    ambient: float = 0.38,
    diffuse: float = 0.62,
    specular: float = 0.22,
    shininess: float = 28.0,
) -> np.ndarray:
    """Blinn-Phong shading of flat faces: ``rgb (ambient + diffuse max(n.l, 0)) + specular
    max(n.h, 0)^shininess`` with ``h`` the half vector of the light ``l`` and the view ``v``, plus a
    weak fill light from the opposite side so no face is black.

    Args:
        normals: (M, 3) unit outward normals.
        rgb: (M, 3) base colours in [0, 1].
        light: (3,) direction towards the light. view: (3,) direction towards the camera.

    Returns:
        (M, 3) shaded colours in [0, 1].
    """
    lv = np.asarray(light, float)
    lv = lv / np.linalg.norm(lv)
    vv = np.asarray(view, float)
    vv = vv / np.linalg.norm(vv)
    h = lv + vv
    h = h / np.linalg.norm(h)
    fill = np.array([-lv[0], -lv[1], 0.3])
    fill /= np.linalg.norm(fill)
    lam = np.clip(normals @ lv, 0.0, 1.0)
    lam_fill = np.clip(normals @ fill, 0.0, 1.0)
    spec = np.clip(normals @ h, 0.0, 1.0) ** shininess
    intensity = ambient + diffuse * lam + 0.15 * lam_fill
    out = rgb * intensity[:, None] + specular * spec[:, None]
    return np.clip(out, 0.0, 1.0)


def _resolve_colors(robot: Any, colors: Any) -> list[np.ndarray]:
    """RGB of the base (index 0) and links 1..n from ``colors``: None, a sequence of n colours (links
    1..n), or a mapping with keys "base", a link index 1..n or a link name."""
    out = [np.array(mcolors.to_rgb(BASE_COLOR))]
    out += [np.array(mcolors.to_rgb(PALETTE[i % len(PALETTE)])) for i in range(robot.n)]
    if colors is None:
        return out
    if isinstance(colors, Mapping):
        names = {link.name: i + 1 for i, link in enumerate(robot.links)}
        for key, c in colors.items():
            if key == "base":
                idx = 0
            elif isinstance(key, (int, np.integer)) and 0 <= key <= robot.n:
                idx = int(key)
            elif key in names:
                idx = names[key]
            else:
                raise ArgumentError(
                    f"colors: unknown key {key!r}; expected 'base', 1..{robot.n} or a link name "
                    f"{sorted(names)}"
                )
            out[idx] = np.array(mcolors.to_rgb(c))
        return out
    seq = list(colors) if not isinstance(colors, str) else [colors]
    if len(seq) != robot.n:
        raise ArgumentError(
            f"colors: expected {robot.n} colours (links 1..{robot.n}) or a mapping, got {len(seq)}"
        )
    for i, c in enumerate(seq):
        out[i + 1] = np.array(mcolors.to_rgb(c))
    return out


def _body_names(robot: Any) -> list[str]:
    names = ["base"]
    for i, link in enumerate(robot.links):
        names.append(link.name or f"link {i + 1}")
    return names


# ----------------------------------------------------------------------------------------------------
# 3D drawing


class _Mesh3D(Poly3DCollection):
    """Closed, outward-wound triangles drawn with their own painter's sort and back-face culling.

    At every draw the triangles are projected with the axes' projection; faces wound clockwise on
    the screen (turned away from the camera) are hidden, and the rest are drawn far to near by the
    depth of the centre of their bounding box, each pushed back by its ``bias`` (m) along the view
    direction first:
    the inner walls of tubes and hollow sections get their bore width, so that they are always drawn
    before the outer walls that hide them."""

    def __init__(self, triangles: np.ndarray, rgba: np.ndarray, bias: np.ndarray, **kw: Any):
        self._triangles = np.asarray(triangles, float)
        self._rgba = np.asarray(rgba, float)
        self._bias = np.asarray(bias, float)
        self._edges = kw.pop("edges", True)
        super().__init__(self._triangles, facecolors=self._rgba, **kw)

    def do_3d_projection(self):
        ax = self.axes
        t = self._triangles
        if not len(t):
            return np.nan
        flat = t.reshape(-1, 3)
        xs, ys, _ = proj3d.proj_transform(flat[:, 0], flat[:, 1], flat[:, 2], ax.M)
        v = np.column_stack([xs, ys]).reshape(-1, 3, 2)
        a = v[:, 1] - v[:, 0]
        b = v[:, 2] - v[:, 0]
        front = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0] > 0.0  # counter-clockwise on the screen
        eye = _view_vector(ax.elev, ax.azim)
        # the centre of each face's bounding box: the two halves of a quad get the same depth, so
        # parallel walls cut at the same places (a sleeve on its column) sort by distance alone
        c = (t.min(axis=1) + t.max(axis=1)) / 2.0 - self._bias[:, None] * eye
        _, _, cz = proj3d.proj_transform(c[:, 0], c[:, 1], c[:, 2], ax.M)
        order = np.argsort(cz, kind="stable")[::-1]  # larger projected z is farther
        order = order[front[order]]
        PolyCollection.set_verts(self, v[order], True)
        self._facecolors2d = self._rgba[order]
        self._edgecolors2d = self._rgba[order] if self._edges else np.zeros((0, 4))
        return float(np.min(cz)) if len(cz) else np.nan


def _new_3d_axes(figsize: tuple[float, float] = (7.0, 7.0)):
    fig = Figure(figsize=figsize)
    ax = fig.add_subplot(projection="3d")
    return fig, ax


def _style_3d(ax: Any) -> None:
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_pane_color((0.975, 0.977, 0.98, 1.0))
        axis._axinfo["grid"].update(color=(0.86, 0.87, 0.89, 1.0), linewidth=0.6)
        axis.label.set_size(9)
    ax.tick_params(labelsize=7.5, pad=1)


def _update_bounds(
    ax: Any, lo: np.ndarray, hi: np.ndarray, floor_z: float | None, zoom: float = 1.0
) -> None:
    """Grow the axes' armlab bounding box and set equal scaling on all three axes."""
    old = getattr(ax, "_armlab_bounds", None)
    if old is not None:
        lo = np.minimum(lo, old[0])
        hi = np.maximum(hi, old[1])
    ax._armlab_bounds = (lo, hi)
    lo, hi = lo.copy(), hi.copy()
    if floor_z is not None:
        lo[2] = min(lo[2], floor_z)
    span = hi - lo
    size = max(float(span.max()), 1e-6)
    pad = 0.06 * size
    # xy square (turning the view then keeps the frame), z its own height; equal scaling throughout
    centre = (lo + hi) / 2.0
    half_xy = max(span[0], span[1]) / 2.0 + pad
    zlo = lo[2] if floor_z is not None and abs(lo[2] - floor_z) < 1e-12 else lo[2] - pad
    zhi = hi[2] + pad
    ax.set_xlim(centre[0] - half_xy, centre[0] + half_xy)
    ax.set_ylim(centre[1] - half_xy, centre[1] + half_xy)
    ax.set_zlim(zlo, zhi)
    ax.set_box_aspect((2 * half_xy, 2 * half_xy, zhi - zlo), zoom=zoom)


def _draw_floor(ax: Any, z: float, tris: np.ndarray | None) -> None:
    """The floor: the bottom pane of the axes (at z, its grid at the tick positions) tinted, and the
    robot's shadow cast straight down onto it."""
    ax.zaxis.set_pane_color((0.925, 0.933, 0.945, 1.0))
    if tris is None or not len(tris):
        return
    above = tris[:, :, 2].max(axis=1) > z + 1e-6
    flat = tris[above].copy()
    flat[:, :, 2] = z
    area = np.cross(flat[:, 1] - flat[:, 0], flat[:, 2] - flat[:, 0])[:, 2]
    flat = flat[np.abs(area) > 1e-12]  # only faces with an area seen from above
    if len(flat):
        shadow = Poly3DCollection(
            flat, facecolors=_SHADOW_COLOR, edgecolors=_SHADOW_COLOR, linewidths=0.3, zorder=0.6
        )
        shadow.set_gid("armlab-shadow")
        ax.add_collection3d(shadow)


def draw_robot(
    robot: Any,
    q: Any,
    ax: Any = None,
    *,
    frames: bool = False,
    frame_scale: float = 0.1,
    alpha: float = 1.0,
    colors: Any = None,
    world: bool = True,
    view: tuple[float, float] | None = _DEFAULT_VIEW,
    light: Any = None,
    floor: bool = True,
    shadow: bool = True,
    legend: bool = True,
    segments: int = 32,
    sticks: bool | None = None,
    max_edge: float | None = None,
) -> Any:
    """Draws the arm at ``q`` in 3D from its design geometry and returns the Axes.

    Every link's shapes are meshed (:func:`robot_mesh`), placed by ``robot.fk_all(q)`` (link frame i
    is ``fk_all(q)[i]``; the base shapes are in frame 0) and drawn as flat faces shaded by a light
    (Blinn-Phong, :func:`shade`), one colour per link. Links without shapes are drawn as sticks, so
    every DH robot draws. Axes are scaled equally (1 m is as long on x, y and z), labelled in metres.

    Args:
        robot: an :class:`armlab.Robot`.
        q: (n,) joint values, SI (m for prismatic joints, rad for revolute ones).
        ax: a 3D Axes to draw into; None creates a new figure with pyplot (so it shows in notebooks).
        frames: overlay the frames 0..n and P (:func:`plot_frames`), the convention named in the legend.
        frame_scale: length of the frame axes, m.
        alpha: opacity of the arm's faces (e.g. 0.35 to see the frames through it).
        colors: None (the default palette), n colours for links 1..n, or a mapping with keys
            ``"base"``, a link index 1..n or a link name.
        world: world coordinates (``robot.base`` places frame 0; the floor is z = 0) or frame 0.
        view: ``(elevation, azimuth)`` in degrees of the camera; None keeps the Axes' view.
        light: (3,) direction towards the light in the plot's coordinates; default above and to the
            left of the camera.
        floor: draw the floor (the bottom pane, with its grid) at z = 0 (world) or below the arm
            (frame 0).
        shadow: draw the arm's shadow (cast straight down) on the floor.
        legend: a legend of the links (and the frames' colours).
        segments: sides of each circle in the meshes.
        sticks: True draws every link as a stick figure, False never, None only links without shapes.
        max_edge: m, the spacing at which each primitive is cut across its long axis (larger faces
            are then split to at most 1.5 times it); default 1/8 of the arm's size. Small faces
            keep the painter's depth sort right.

    Returns:
        The 3D Axes. The arm's faces are one ``Poly3DCollection`` with gid ``"armlab-robot"``.
    """
    if not (0.0 <= alpha <= 1.0):
        raise ArgumentError(f"alpha: expected a number in [0, 1], got {alpha!r}")
    if ax is None:
        import matplotlib.pyplot as plt

        fig = plt.figure(figsize=(7.0, 7.0))
        ax = fig.add_subplot(projection="3d")
    if ax.name != "3d":
        raise ArgumentError("ax: expected a 3D Axes (projection='3d')")
    q = np.array(_arrays.joint_array(q, robot.n), dtype=float)
    mesh = robot_mesh(robot, q, world=world, segments=segments, sticks=sticks)
    _style_3d(ax)
    # the arm is drawn over the floor and the frames over the arm (the painter's sort within the
    # arm's faces stays), so ordering does not depend on mplot3d's per-artist depth guess
    ax.computed_zorder = False
    if view is not None:
        ax.view_init(elev=view[0], azim=view[1])
    elev, azim = ax.elev, ax.azim
    rgb_of = _resolve_colors(robot, colors)

    tris = mesh.triangles
    lo = tris.reshape(-1, 3).min(axis=0) if len(tris) else np.zeros(3)
    hi = tris.reshape(-1, 3).max(axis=0) if len(tris) else np.zeros(3)
    frames_all = np.asarray(robot.fk_all(q))
    if world:
        frames_all = robot.base @ frames_all
    if frames:
        origins = frames_all[:, :3, 3]
        lo = np.minimum(lo, origins.min(axis=0) - frame_scale)
        hi = np.maximum(hi, origins.max(axis=0) + frame_scale)
    floor_z = None
    if floor:
        floor_z = min(0.0 if world else float(lo[2]), float(lo[2]))
        _draw_floor(ax, floor_z, tris if shadow else None)

    if len(tris):
        size = float(np.max(hi - lo))
        edge = max_edge if max_edge is not None else size / 8.0
        base_rgb = np.array([rgb_of[b] for b in mesh.link])
        for k in np.flatnonzero(mesh.link == 0):
            m = mesh.material[k]
            if m in _MATERIAL_COLORS and not (isinstance(colors, Mapping) and "base" in colors):
                base_rgb[k] = mcolors.to_rgb(_MATERIAL_COLORS[m])
        normals = _normals(tris)
        lv = _default_light(elev, azim) if light is None else np.asarray(light, float)
        eye = _view_vector(elev, azim)
        # Base parts lying flat on the floor (a plate) are a layer of their own under the rest, and
        # the rest is cut off at the plate's top inside its footprint: the painter's sort cannot
        # order faces that pass through each other (the column standing in the plate).
        flat = np.zeros(len(tris), bool)
        if floor_z is not None:
            for k in np.unique(mesh.part[mesh.link == 0]):
                sel = mesh.part == k
                z = tris[sel][:, :, 2]
                if z.min() >= floor_z - 1e-9 and z.max() <= floor_z + 0.03 * size:
                    flat |= sel
        layers = [(flat, 1.8), (~flat, 2.0)] if flat.any() else [(~flat, 2.0)]
        for sel, zorder in layers:
            t, keep = tris[sel], [normals[sel], base_rgb[sel], mesh.part[sel], mesh.bore[sel]]
            if zorder == 2.0 and flat.any():
                fl = tris[flat].reshape(-1, 3)
                top = float(fl[:, 2].max())
                box = (fl[:, :2].min(axis=0), fl[:, :2].max(axis=0))
                t, keep = _split(t, keep, t[:, :, 2] - top, _over(t, box))
                hidden = _over(t, box) & (t[:, :, 2].max(axis=1) <= top + 1e-9)
                t, keep = t[~hidden], [x[~hidden] for x in keep]
            # cut each primitive across its long axis at a common spacing, then split what is
            # still large: small faces, aligned between parallel parts, sort well by depth
            pieces_t, pieces_k = [], []
            for k in np.unique(keep[2]):
                mine = keep[2] == k
                tk, kk = _slice(t[mine], [x[mine] for x in keep], mesh.axis[k], edge)
                pieces_t.append(tk)
                pieces_k.append(kk)
            t = np.concatenate(pieces_t)
            keep = [np.concatenate([kk[j] for kk in pieces_k]) for j in range(len(keep))]
            t, (nrm, rgb, _, bias) = _subdivide(t, keep, 1.5 * edge)
            face = shade(nrm, rgb, lv, eye)
            rgba = np.column_stack([face, np.full(len(face), alpha)])
            poly = _Mesh3D(
                t,
                rgba,
                bias,
                edges=alpha >= 1.0,  # face-coloured edges hide the seams; not when translucent
                linewidths=0.35 if alpha >= 1.0 else 0.0,
                zorder=zorder,
            )
            poly.set_gid("armlab-robot")
            ax.add_collection3d(poly)

    handles = []
    if legend:
        names = _body_names(robot)
        present = sorted(set(mesh.link.tolist()))
        for b in present:
            handles.append(Patch(facecolor=rgb_of[b], edgecolor="none", label=names[b]))
    if frames:
        plot_frames(robot, q, ax, scale=frame_scale, world=world, legend=legend)
    if handles:
        leg = ax.legend(
            handles=handles,
            loc="upper left",
            fontsize=8,
            title="links",
            title_fontsize=8,
            frameon=True,
            framealpha=0.9,
        )
        ax.add_artist(leg)
    _update_bounds(ax, lo, hi, floor_z)
    return ax


def plot_frames(
    robot: Any,
    q: Any,
    ax: Any = None,
    *,
    scale: float = 0.1,
    world: bool = True,
    labels: bool = True,
    legend: bool = True,
    linewidth: float = 2.2,
) -> Any:
    """Draws the frames 0..n and the tool frame P of ``robot.fk_all(q)`` as triads (x red, y green,
    z blue, each ``scale`` m long), labelled 0..n and P (frames at one origin share a label, e.g.
    "1, 2"), with the DH convention (``robot.convention``) named in the legend. Returns the Axes.

    Args:
        robot: an :class:`armlab.Robot`; q: (n,) joint values (m, rad).
        ax: a 3D Axes (None: a new pyplot figure).
        scale: m, length of each axis.
        world: world coordinates (``robot.base @ T_0_i``) or frame 0.
        labels: write the frame numbers.
        legend: add a legend "DH frames (modified): x, y, z".
        linewidth: points.
    """
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.figure(figsize=(7.0, 7.0)).add_subplot(projection="3d")
        _style_3d(ax)
    q = np.array(_arrays.joint_array(q, robot.n), dtype=float)
    ts = np.asarray(robot.fk_all(q))
    if world:
        ts = robot.base @ ts
    o = ts[:, :3, 3]
    segs, cols = [], []
    for t in ts:
        for k in range(3):
            segs.append([t[:3, 3], t[:3, 3] + scale * t[:3, k]])
            cols.append(_AXIS_COLORS[k])
    lines = Line3DCollection(segs, colors=cols, linewidths=linewidth, zorder=5.0)
    lines.set_gid("armlab-frames")
    lines.set_capstyle("round")
    ax.add_collection3d(lines)
    dots = ax.scatter(*o.T, s=10, c="#222222", depthshade=False, zorder=5.1)
    dots.set_gid("armlab-frames")
    if labels:
        names = [str(i) for i in range(robot.n + 1)] + ["P"]
        tol = 1e-6 * max(_robot_scale(robot), 1.0)
        groups: list[list[int]] = []
        for i in range(len(o)):
            for g in groups:
                if np.linalg.norm(o[g[0]] - o[i]) < tol:
                    g.append(i)
                    break
            else:
                groups.append([i])
        for g in groups:
            t = ts[g[0]]
            away = -(t[:3, 0] + t[:3, 1]) - 0.3 * t[:3, 2]
            away /= max(np.linalg.norm(away), 1e-12)
            p = o[g[0]] + 0.45 * scale * away
            txt = ax.text(
                *p,
                ", ".join(names[i] for i in g),
                fontsize=9,
                fontweight="bold",
                color="#111111",
                ha="center",
                va="center",
                zorder=6.0,
            )
            txt.set_path_effects([patheffects.withStroke(linewidth=3, foreground="white")])
            txt.set_gid("armlab-frames")
    if legend:
        conv = robot.convention
        title = f"DH frames ({conv} convention)" if conv != "general" else "joint frames (general)"
        handles = [
            Line2D([], [], color=c, linewidth=2.2, label=f"{a} axis")
            for a, c in zip("xyz", _AXIS_COLORS)
        ]
        leg = ax.legend(
            handles=handles,
            loc="upper right",
            fontsize=8,
            title=title,
            title_fontsize=8,
            frameon=True,
            framealpha=0.9,
        )
        ax.add_artist(leg)
    return ax


def describe_q(robot: Any, q: Any) -> str:
    """The joint values as text for a title: metres for prismatic joints, degrees for revolute ones
    (e.g. ``"d1 = 0.300 m, θ2 = 0.0°, ..."``)."""
    q = np.array(_arrays.joint_array(q, robot.n), dtype=float).reshape(-1)
    parts = []
    for name, jt, v in zip(robot.joint_names, robot.joint_types, q):
        label = name.replace("theta", "θ") if name.startswith("theta") else name
        if jt == "prismatic":
            parts.append(f"{label} = {v:.3f} m")
        else:
            parts.append(f"{label} = {math.degrees(v):.1f}°")
    return ", ".join(parts)


def _paths(path: Any) -> list[Path]:
    items = [path] if isinstance(path, (str, Path)) else list(path)
    out = []
    for p in items:
        p = Path(p)
        if p.suffix.lower() not in _SUFFIXES:
            raise ArgumentError(
                f"path {str(p)!r}: expected a file name ending in one of {_SUFFIXES}"
            )
        out.append(p)
    return out


def save_figure(fig: Any, path: Any, *, dpi: float = 150) -> list[Path]:
    """Writes ``fig`` to ``path`` (a file name or several), the format from each suffix (.png, .svg,
    .pdf); creates missing folders. Returns the paths written."""
    out = _paths(path)
    for p in out:
        p.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(p, dpi=dpi, format=p.suffix.lower()[1:], facecolor="white")
    return out


def save_robot_figure(
    robot: Any,
    q: Any,
    path: Any,
    *,
    title: str | bool | None = None,
    figsize: tuple[float, float] = (7.0, 7.0),
    dpi: float = 150,
    **kw: Any,
) -> list[Path]:
    """Draws the arm (:func:`draw_robot`, keywords ``**kw``) in a new figure and writes it to ``path``
    (one file name or several; PNG, SVG or PDF by suffix). ``title``: None for the robot's name and
    joint values, False for none, or the text. Returns the paths written."""
    paths = _paths(path)
    fig, ax = _new_3d_axes(figsize)
    draw_robot(robot, q, ax, **kw)
    if title is None:
        title = f"{robot.name}: {describe_q(robot, q)}"
    if title:
        ax.set_title(title, fontsize=10, pad=0)
    fig.subplots_adjust(left=0.0, right=0.95, bottom=0.03, top=0.97)
    return save_figure(fig, paths, dpi=dpi)


# ----------------------------------------------------------------------------------------------------
# 2D side view


class _GroupAlpha:
    """An agg filter that multiplies the alpha of an artist's rendered image by ``alpha``."""

    def __init__(self, alpha: float) -> None:
        self.alpha = float(alpha)

    def __call__(self, image: np.ndarray, dpi: float) -> tuple[np.ndarray, int, int]:
        out = np.array(image, copy=True)
        out[..., 3] *= self.alpha  # straight (not premultiplied) RGBA
        return out, 0, 0


def draw_robot_side(
    robot: Any,
    q: Any,
    ax: Any,
    *,
    plane: str = "xz",
    alpha: float = 0.9,
    colors: Any = None,
    world: bool = True,
    segments: int = 24,
    zorder: float = 3.0,
) -> Any:
    """Draws the arm's geometry at ``q`` flattened onto a plane of a 2D Axes (a side or top view),
    faces sorted far to near and shaded. ``plane``: ``"xz"`` (seen from -y), ``"yz"`` (from +x),
    ``"xy"`` (from above), or ``"rz"``: the arm turned about frame 0's z axis until its tool point
    lies in the x-z half-plane x >= 0, then seen from -y (for the (radius, height) maps). Returns
    the Axes; the faces are a ``PolyCollection`` with gid ``"armlab-robot"``."""
    q = np.array(_arrays.joint_array(q, robot.n), dtype=float)
    mesh = robot_mesh(robot, q, world=world, segments=segments)
    tris = mesh.triangles
    if plane == "rz":
        t0 = robot.base if world else np.eye(4)
        local = _transform(np.linalg.inv(t0), tris.reshape(-1, 3))
        p_tool = robot.fk(q)[:3, 3]
        ang = -math.atan2(p_tool[1], p_tool[0])
        c, s = math.cos(ang), math.sin(ang)
        rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
        tris = _transform(t0, local @ rz.T).reshape(-1, 3, 3)
        plane = "xz"
    axes = {"xz": (0, 2, 1, 1.0), "yz": (1, 2, 0, -1.0), "xy": (0, 1, 2, -1.0)}
    if plane not in axes:
        raise ArgumentError(f"plane: expected 'xz', 'yz', 'xy' or 'rz', got {plane!r}")
    iu, iv, idepth, sign = axes[plane]
    view = np.zeros(3)
    view[idepth] = -sign  # towards the camera
    normals = _normals(tris)
    rgb_of = _resolve_colors(robot, colors)
    rgb = np.array([rgb_of[b] for b in mesh.link])
    for k in np.flatnonzero(mesh.link == 0):
        if mesh.material[k] in _MATERIAL_COLORS:
            rgb[k] = mcolors.to_rgb(_MATERIAL_COLORS[mesh.material[k]])
    light = view * 0.8 + np.array([-0.3, 0.0, 0.6]) if plane != "xy" else np.array([-0.4, -0.3, 1])
    face = shade(normals, rgb, light, view)
    front = normals @ view > 1e-9  # faces turned away are hidden behind the front ones
    depth = tris[:, :, idepth].mean(axis=1) * sign  # larger is farther
    order = np.argsort(-depth[front], kind="stable")
    polys = tris[front][order][:, :, [iu, iv]]
    rgba = np.column_stack([face[front][order], np.ones(len(order))])
    pc = PolyCollection(
        polys, facecolors=rgba, edgecolors=rgba, linewidths=0.2, zorder=zorder, antialiased=True
    )
    if alpha < 1.0:
        # opacity of the drawing as a whole (faces drawn opaque, then faded together), so that
        # overlapping faces do not add up to dark patches; vector output rasterizes this artist
        pc.set_agg_filter(_GroupAlpha(alpha))
    pc.set_gid("armlab-robot")
    ax.add_collection(pc)
    ax.autoscale_view()
    return ax


# ----------------------------------------------------------------------------------------------------
# workspace pictures


def _outline(ax: Any, section: _ws.Section, **kw: Any) -> None:
    """The section's reachable region as the 0.5 contour of its (smoothed) occupancy grid."""
    from scipy import ndimage

    occ = ndimage.gaussian_filter(section.occupied.astype(float), 0.6)
    uc = (section.u_edges[:-1] + section.u_edges[1:]) / 2.0
    vc = (section.v_edges[:-1] + section.v_edges[1:]) / 2.0
    if occ.max() > 0.5 and occ.min() < 0.5:
        style = {"colors": "#222222", "linewidths": 1.2}
        style.update(kw)
        ax.contour(uc, vc, occ.T, levels=[0.5], **style)


def _context_q(robot: Any, q: Any) -> np.ndarray | None:
    if q is False:
        return None
    if q is None:
        return robot.pose("home") if "home" in robot.poses else np.zeros(robot.n)
    if isinstance(q, str):
        return robot.pose(q)
    return np.array(_arrays.joint_array(q, robot.n), dtype=float)


def _section_panel(
    ax: Any,
    robot: Any,
    section: _ws.Section,
    values: np.ndarray,
    norm: Any,
    cmap: str,
    q_context: np.ndarray | None,
    title: str,
    max_points: int,
    rng: np.random.Generator,
) -> Any:
    pts = section.uv
    idx = np.arange(len(pts))
    if len(idx) > max_points:
        idx = rng.choice(idx, max_points, replace=False)
    sc = ax.scatter(
        pts[idx, 0],
        pts[idx, 1],
        c=values[idx],
        cmap=cmap,
        norm=norm,
        s=2.0,
        alpha=0.55,
        linewidths=0,
        rasterized=True,
        zorder=1,
    )
    _outline(ax, section)
    if q_context is not None:
        draw_robot_side(robot, q_context, ax, plane=section.plane, alpha=0.92, zorder=3)
    if section.plane in ("xz", "yz", "rz"):
        ax.axhline(0.0, color="#888888", linewidth=1.0, zorder=0.5)  # the floor
    ax.set_aspect("equal")
    u0, u1, v0, v1 = section.extent
    ax.set_xlim(u0, u1)
    ax.set_ylim(min(v0, 0.0) if section.plane != "xy" else v0, v1)
    ax.set_xlabel(section.labels[0])
    ax.set_ylabel(section.labels[1])
    ax.set_title(title, fontsize=10)
    ax.grid(True, color="#e3e5e8", linewidth=0.6, zorder=0)
    ax.set_axisbelow(True)
    return sc


def _widest_height(p: np.ndarray, thickness: float, cell: float) -> float:
    """The height of the horizontal slab (of ``thickness``) whose points cover the most (x, y)
    cells of size ``cell``: the most telling horizontal section. Rounded to 5 cm."""
    z = p[:, 2]
    best, best_z = -1, float(np.median(z))
    for zc in np.arange(math.floor(z.min() / 0.05) * 0.05, z.max() + 1e-9, 0.05):
        sel = np.abs(z - zc) <= thickness / 2.0
        if sel.sum() == 0:
            continue
        cells = np.unique(np.floor(p[sel, :2] / cell).astype(np.int64), axis=0)
        if len(cells) > best:
            best, best_z = len(cells), float(zc)
    return round(best_z / 0.05) * 0.05


def plot_workspace(
    robot: Any,
    samples: _ws.Workspace | None = None,
    *,
    count: int = 100_000,
    seed: int | None = 0,
    color_by: str = "height",
    sections: Sequence[tuple[str, float]] | None = None,
    thickness: float = 0.05,
    section_count: int = 20_000,
    q: Any = None,
    cutaway: bool = True,
    max_points: int = 40_000,
    cmap: str = "viridis",
    path: Any = None,
    dpi: float = 150,
) -> Figure:
    """The sampled reachable workspace: a 3D point cloud and plane sections with their outlines.

    Left: the tool points of ``count`` joint vectors drawn uniformly within the limits (a random
    subset of at most ``max_points`` drawn), coloured by height or by manipulability, with the arm
    at ``q`` for scale; with ``cutaway`` only the half behind the x-z plane through frame 0 is shown,
    so the cloud's cut face is the first section. Right: one panel per section, the points within
    ``thickness / 2`` of the plane (:func:`armlab.workspace.workspace_section`, ``section_count``
    points each), the outline of the reachable region in it, and the arm at ``q`` seen square onto
    the plane. The point density is that of uniform joint samples, not a property of the workspace.

    Args:
        robot: an :class:`armlab.Robot`.
        samples: a :class:`armlab.workspace.Workspace` (default: sampled here, world frame).
        count, seed: the samples when ``samples`` is None (``seed`` also seeds the sections).
        color_by: ``"height"`` (z, m) or ``"manipulability"`` (Yoshikawa's w of the tool point's
            velocity rows, ``axes="trans"``).
        sections: ``(plane, offset)`` pairs (planes ``"xz"``, ``"yz"``, ``"xy"``, ``"rz"``); default
            the x-z plane through frame 0 and the horizontal plane whose section is widest.
        thickness: m, slab thickness of the sections.
        section_count: points in each section.
        q: the arm's pose drawn for context: a name, (n,) values, None ("home" if the robot has it,
            else zeros) or False for none.
        cutaway: show only the far half of the cloud (y above frame 0's y).
        max_points: cap on the points drawn per panel (a random subset).
        cmap: matplotlib colormap name.
        path: if given, the figure is saved there (a name or several; PNG/SVG/PDF by suffix).
        dpi: resolution of raster output.

    Returns:
        The Figure.
    """
    if color_by not in ("height", "manipulability"):
        raise ArgumentError(f"color_by: expected 'height' or 'manipulability', got {color_by!r}")
    if samples is None:
        samples = _ws.sample_workspace(robot, count, seed)
    world = samples.frame == "world"
    q_context = _context_q(robot, q)
    rng = np.random.default_rng(0 if seed is None else seed)
    p = samples.positions
    o0 = robot.base[:3, 3] if world else np.zeros(3)
    if sections is None:
        span = float(np.max(p.max(axis=0) - p.min(axis=0))) if len(p) else 1.0
        sections = [("xz", float(o0[1])), ("xy", _widest_height(p, thickness, span / 40.0))]
    secs = [
        _ws.workspace_section(
            robot,
            plane,
            offset=off,
            thickness=thickness,
            count=section_count,
            seed=None if seed is None else seed + 1 + k,
            world=world,
        )
        for k, (plane, off) in enumerate(sections)
    ]

    def colour_values(ws_p: np.ndarray, ws_q: np.ndarray) -> np.ndarray:
        if color_by == "height":
            return ws_p[:, 2]
        return _ws._manipulability(robot, ws_q, "trans")

    shown = np.flatnonzero(p[:, 1] >= o0[1]) if cutaway else np.arange(len(p))
    if len(shown) > max_points:
        shown = rng.choice(shown, max_points, replace=False)
    cloud_vals = colour_values(p[shown], samples.q[shown])
    sec_vals = [colour_values(s.positions, s.q) for s in secs]
    allv = np.concatenate([cloud_vals, *sec_vals])
    norm = mcolors.Normalize(float(allv.min()), float(allv.max())) if len(allv) else None
    clabel = "height z (m)" if color_by == "height" else "manipulability w (tool-point rows)"

    rows = max(len(secs), 1)
    fig = Figure(figsize=(12.0, 4.3 * rows + 0.5))
    gs = fig.add_gridspec(
        rows,
        3,
        width_ratios=[1.6, 1.0, 0.04],
        wspace=0.22,
        hspace=0.3,
        left=0.0,
        right=0.93,
        top=0.94,
        bottom=0.06,
    )
    ax3 = fig.add_subplot(gs[:, 0], projection="3d")
    if q_context is not None:
        draw_robot(robot, q_context, ax3, world=world, legend=False, shadow=False, segments=24)
    ax3.computed_zorder = False
    ax3.scatter(
        p[shown, 0],
        p[shown, 1],
        p[shown, 2],
        c=cloud_vals,
        cmap=cmap,
        norm=norm,
        s=1.2,
        alpha=0.35,
        linewidths=0,
        depthshade=False,
        rasterized=True,
        zorder=1.5,
    )
    if len(p):
        _update_bounds(ax3, p.min(axis=0), p.max(axis=0), 0.0 if world else None, zoom=1.12)
    _style_3d(ax3)
    ax3.view_init(elev=20, azim=-62)
    cut = f", far half (y ≥ {o0[1]:.2f} m)" if cutaway else ""
    ax3.set_title(
        f"{robot.name}: reachable tool points{cut}\n"
        f"{len(p):,} joint samples uniform within the limits, {len(shown):,} drawn",
        fontsize=10,
        y=0.97,
    )
    panels = []
    for k, s in enumerate(secs):
        ax = fig.add_subplot(gs[k, 1])
        ax.set_anchor("E")
        panels.append(ax)
        what = {
            "xz": f"section y = {s.offset:.2f} m",
            "yz": f"section x = {s.offset:.2f} m",
            "xy": f"section z = {s.offset:.2f} m",
            "rz": "all samples over (radius, height)",
        }[s.plane]
        if s.plane != "rz":
            what += f" (±{s.thickness / 2 * 1000:.0f} mm)"
        _section_panel(
            ax,
            robot,
            s,
            sec_vals[k],
            norm,
            cmap,
            q_context,
            f"{what}: {len(s.uv):,} points and outline",
            max_points,
            rng,
        )
    cax = fig.add_subplot(gs[:, 2])
    cb = fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap), cax=cax)
    cb.set_label(clabel)
    if path is not None:
        save_figure(fig, path, dpi=dpi)
    return fig


def plot_manipulability_map(
    robot: Any,
    mmap: _ws.ManipulabilityMap | None = None,
    *,
    plane: str = "rz",
    offset: float = 0.0,
    thickness: float = 0.05,
    count: int = 200_000,
    seed: int | None = 0,
    cell: float | None = None,
    axes: str = "trans",
    singular: Any = True,
    threshold: float = 0.02,
    q: Any = None,
    cmap: str = "magma",
    path: Any = None,
    dpi: float = 150,
) -> Figure:
    """The manipulability map over a plane (:func:`armlab.workspace.manipulability_map`): for each
    cell the largest w among the samples that fall in it, with the near-singular samples marked.

    Args:
        robot: an :class:`armlab.Robot`.
        mmap: a map already computed; else one is computed from ``plane``, ``offset``,
            ``thickness``, ``count``, ``seed``, ``cell`` and ``axes``.
        singular: True marks the samples of the map with sigma_min < ``threshold``; a
            :class:`armlab.workspace.SingularSamples` marks those; False marks none.
        threshold: sigma_min bound for ``singular=True``.
        q: the arm's pose drawn faintly for context (a name, values, None for "home", False for none).
        cmap: colormap of w.
        path, dpi: save the figure (PNG/SVG/PDF by suffix).

    Returns:
        The Figure.
    """
    if mmap is None:
        mmap = _ws.manipulability_map(
            robot,
            plane,
            offset=offset,
            thickness=thickness,
            count=count,
            seed=seed,
            cell=cell,
            axes=axes,
        )
    s = mmap.section
    world = s.frame == "world"
    u0, u1, v0, v1 = s.extent
    if s.plane != "xy":
        v0 = min(v0, 0.0)
    aspect = (u1 - u0) / max(v1 - v0, 1e-9)
    fig = Figure(figsize=(min(max(2.4 + 6.2 * aspect, 6.0), 14.0), 8.0))
    ax = fig.add_subplot()
    fig.subplots_adjust(bottom=0.16, top=0.9)
    vals = np.ma.masked_invalid(mmap.values.T)
    mesh = ax.pcolormesh(s.u_edges, s.v_edges, vals, cmap=cmap, shading="flat", zorder=1)
    mesh.set_rasterized(True)
    _outline(ax, s, colors="#333333", linewidths=1.0)
    q_context = _context_q(robot, q)
    if q_context is not None:
        draw_robot_side(robot, q_context, ax, plane=s.plane, alpha=0.55, world=world, zorder=3)
    handles = []
    if singular is not False:
        if singular is True:
            pick = mmap.sigma_min < threshold
            uv = s.uv[pick]
            thr = threshold
        else:
            uv, dist = _ws.plane_coordinates(
                singular.positions, s.plane, offset=s.offset, robot=robot, world=world
            )
            keep = np.abs(dist) <= s.thickness / 2.0 if s.plane != "rz" else np.ones(len(uv), bool)
            uv = uv[keep]
            thr = singular.threshold
        shown = uv
        if len(shown) > 1500:  # enough to show where they are, not a solid smear
            shown = shown[np.random.default_rng(0).choice(len(shown), 1500, replace=False)]
        if len(shown):
            ax.scatter(
                shown[:, 0],
                shown[:, 1],
                marker="x",
                s=9,
                c="#19d3f3",
                linewidths=0.7,
                zorder=4,
                rasterized=True,
            )
        handles.append(
            Line2D(
                [],
                [],
                marker="x",
                linestyle="none",
                color="#19d3f3",
                markersize=6,
                label=f"near-singular samples, σ_min < {thr:g}: {len(uv):,}"
                + (f" ({len(shown):,} drawn)" if len(shown) < len(uv) else ""),
            )
        )
    handles.append(Line2D([], [], color="#333333", linewidth=1.0, label="reachable region"))
    if q_context is not None:
        handles.append(
            Patch(facecolor="#9aa0a8", alpha=0.5, label=f"arm at {_pose_name(robot, q_context)}")
        )
    if s.plane != "xy":
        ax.axhline(0.0, color="#888888", linewidth=1.0, zorder=0.5)
    ax.set_aspect("equal")
    ax.set_xlim(u0, u1)
    ax.set_ylim(v0, v1)
    ax.set_xlabel(s.labels[0])
    ax.set_ylabel(s.labels[1])
    ax.set_facecolor("#f4f5f7")
    cell_mm = (s.u_edges[1] - s.u_edges[0]) * 1000.0
    rows = {"trans": "tool-point velocity rows", "rot": "angular rows", "all": "all six rows"}
    where = (
        "over (radius, height)"
        if s.plane == "rz"
        else f"in the {s.plane} slab at {s.offset:.2f} m (±{s.thickness / 2 * 1000:.0f} mm)"
    )
    ax.set_title(
        f"{robot.name}: manipulability {where}\n"
        f"per {cell_mm:.0f} mm cell: the max of w over its samples ({len(s.q):,} in all)",
        fontsize=10,
    )
    cb = fig.colorbar(mesh, ax=ax, shrink=0.85, pad=0.03)
    cb.set_label(f"max w = Π σ_i(J), {rows.get(mmap.axes, mmap.axes)}")
    fig.legend(handles=handles, loc="lower center", ncol=1, fontsize=8.5, frameon=False)
    ax.grid(True, color="#e3e5e8", linewidth=0.6, zorder=0)
    ax.set_axisbelow(True)
    if path is not None:
        save_figure(fig, path, dpi=dpi)
    return fig


def _pose_name(robot: Any, q: np.ndarray) -> str:
    for name, v in robot.poses.items():
        if np.array_equal(v, q):
            return f"pose {name!r}"
    return "q = [" + ", ".join(f"{x:.3g}" for x in q) + "]"


# ----------------------------------------------------------------------------------------------------
# trajectories


def _joint_scale(robot: Any, i: int, quantity: str) -> tuple[float, str]:
    """Display factor and unit of joint i for a quantity: revolute angles in degrees."""
    prismatic = robot.joint_types[i] == "prismatic"
    if quantity in ("q", "q_ref", "error"):
        return (1.0, "m") if prismatic else (180.0 / math.pi, "deg")
    if quantity in ("qd", "qd_ref"):
        return (1.0, "m/s") if prismatic else (180.0 / math.pi, "deg/s")
    if quantity == "qdd":
        return (1.0, "m/s²") if prismatic else (180.0 / math.pi, "deg/s²")
    if quantity == "tau":
        return (1.0, "N") if prismatic else (1.0, "N m")
    raise ArgumentError(f"quantity: expected q, qd, qdd, tau or error, got {quantity!r}")


_TITLES = {
    "q": "position",
    "qd": "velocity",
    "qdd": "acceleration",
    "tau": "effort",
    "error": "error q_ref - q",
}


def plot_joint_responses(
    traj: Any, path: Any = None, *, title: str | None = None, band: float = 0.02
) -> Figure:
    """Each joint's position against its reference over time (what the report shows as its Simulink
    scopes Scope0..Scope3), one panel per joint, with the settling band of ``band`` (fraction of the
    step) around the final reference. Revolute joints in degrees, prismatic in metres. Saved to
    ``path`` (PNG/SVG/PDF by suffix, or a list of paths) when given."""
    robot, t = traj.robot, traj.t
    n = traj.n
    cols = 2 if n > 1 else 1
    rows = math.ceil(n / cols)
    fig = Figure(figsize=(6.0 * cols, 2.8 * rows + 0.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    for i in range(n):
        ax = axes[i]
        s, unit = _joint_scale(robot, i, "q")
        color = PALETTE[(i + 1) % len(PALETTE)]
        ax.plot(t, traj.q_ref[:, i] * s, color="0.35", ls="--", lw=1.2, label="reference")
        ax.plot(t, traj.q[:, i] * s, color=color, lw=1.8, label=robot.joint_names[i])
        final, start = traj.q_ref[-1, i], traj.q[0, i]
        if final != start:
            w = band * abs(final - start) * s
            ax.axhspan(
                final * s - w,
                final * s + w,
                color=color,
                alpha=0.12,
                lw=0,
                label=f"±{band:.0%} band",
            )
        ax.set_title(
            f"Scope{i}: {robot.joint_names[i]} ({robot.joint_types[i]})", fontsize=10, loc="left"
        )
        ax.set_xlabel("t (s)")
        ax.set_ylabel(f"{robot.joint_names[i]} ({unit})")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    for ax in axes[n:]:
        ax.set_visible(False)
    fig.suptitle(title or f"{robot.name}: joint positions and references", fontsize=12)
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_trajectory(
    traj: Any,
    path: Any = None,
    *,
    quantities: Sequence[str] = ("q", "qd", "tau", "error"),
    title: str | None = None,
) -> Figure:
    """A grid of time plots: one row per quantity ("q", "qd", "qdd", "tau", "error"), one column per
    joint, references dashed where they exist. Saved to ``path`` when given."""
    robot, t, n = traj.robot, traj.t, traj.n
    for qty in quantities:
        _joint_scale(robot, 0, qty)  # rejects unknown quantities before drawing
    fig = Figure(figsize=(3.4 * n, 2.3 * len(quantities) + 0.6), layout="constrained")
    axes = fig.subplots(len(quantities), n, squeeze=False, sharex=True)
    for r, qty in enumerate(quantities):
        data = traj.error if qty == "error" else getattr(traj, qty)
        ref = {"q": traj.q_ref, "qd": traj.qd_ref}.get(qty)
        for i in range(n):
            ax = axes[r, i]
            s, unit = _joint_scale(robot, i, qty)
            color = PALETTE[(i + 1) % len(PALETTE)]
            if ref is not None:
                ax.plot(t, ref[:, i] * s, color="0.35", ls="--", lw=1.0)
            ax.plot(t, data[:, i] * s, color=color, lw=1.4)
            if qty == "tau" and math.isfinite(robot.effort_limits[i]):
                for sign in (-1, 1):
                    ax.axhline(sign * robot.effort_limits[i], color="0.6", lw=0.8, ls=":")
            ax.grid(True, alpha=0.3)
            if r == 0:
                ax.set_title(robot.joint_names[i], fontsize=10)
            if r == len(quantities) - 1:
                ax.set_xlabel("t (s)")
            ax.set_ylabel(f"{_TITLES.get(qty, qty)} ({unit})", fontsize=8)
    fig.suptitle(title or f"{robot.name}: simulated trajectory", fontsize=12)
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_tool_path(
    traj: Any, path: Any = None, *, every: int | None = None, title: str | None = None
) -> Figure:
    """The tool point's path in 3D (world frame), coloured by time, over the arm drawn at its first
    (faint) and last pose. Saved to ``path`` when given."""
    robot = traj.robot
    fig, ax = _new_3d_axes((7.0, 7.0))
    draw_robot(robot, traj.q[0], ax=ax, alpha=0.25, legend=False)
    draw_robot(robot, traj.q[-1], ax=ax, legend=False)
    p = (robot.base @ traj.tool_pose)[:, :3, 3]
    k = max(1, every or len(p) // 1500)
    pts = p[::k]
    seg = np.stack([pts[:-1], pts[1:]], axis=1)
    import matplotlib.cm as cm

    lc = Line3DCollection(seg, colors=cm.viridis(np.linspace(0, 1, len(seg))), linewidths=2.2)
    ax.add_collection3d(lc)
    ax.scatter(*pts[0], color=cm.viridis(0.0), s=30, label=f"start t = {traj.t[0]:.2f} s")
    ax.scatter(*pts[-1], color=cm.viridis(1.0), s=30, label=f"end t = {traj.t[-1]:.2f} s")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(title or f"{robot.name}: tool path", fontsize=12)
    if path is not None:
        save_figure(fig, path)
    return fig
