"""Drawings of the arm: in 3D from its design geometry (shaded faces, a colour per link, the floor and
the arm's shadow), its frames as x/y/z triads, a flat side view on a 2D axes, and saved pictures.

Coordinates are metres; the world frame is the floor frame of the model (``robot.base`` places frame 0
in it). Angles shown in titles are in degrees (a display boundary), the API takes radians.

>>> import matplotlib
>>> matplotlib.use("Agg")
>>> import armlab
>>> from armlab import viz
>>> robot = armlab.load("prrr")
>>> ax = viz.draw_robot(robot, robot.pose("home"))
>>> ax.name
'3d'
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import patheffects
from matplotlib.collections import PolyCollection
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from mpl_toolkits.mplot3d.art3d import Line3DCollection

from armlab import _arrays
from armlab.errors import ArgumentError
from armlab.viz.arm_faces import arm_layers, drawing_box
from armlab.viz.faces import face_normals
from armlab.viz.mesh import (
    RobotMesh,
    coincident_groups,
    frame_labels,
    robot_mesh,
    robot_scale,
    transform_points,
)
from armlab.viz.sorted_mesh import SortedMesh3D
from armlab.viz.style import (
    AXIS_COLORS,
    DEFAULT_VIEW,
    body_names,
    default_light,
    display_name,
    draw_floor,
    face_colors,
    figure_paths,
    link_colors,
    new_3d_axes,
    save_figure,
    shade,
    style_3d,
    update_bounds,
    view_vector,
)

__all__ = [
    "draw_robot",
    "plot_frames",
    "draw_robot_side",
    "save_robot_figure",
    "describe_q",
    "frame_labels",
    "frame_indices",
]


# ----------------------------------------------------------------------------------------------------
# 3D drawing


def _pyplot_3d_axes() -> Any:
    """A 3D axes in a new pyplot figure (so that it shows in notebooks)."""
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(7.0, 7.0))
    return fig.add_subplot(projection="3d")


def _axes_3d(ax: Any) -> Any:
    """``ax``, checked to be a 3D axes, or a new one in a pyplot figure for None."""
    if ax is None:
        ax = _pyplot_3d_axes()
    if ax.name != "3d":
        raise ArgumentError("ax: expected a 3D Axes (projection='3d')")
    return ax


def _floor(ax: Any, mesh: RobotMesh, z_low: float, world: bool, shadow: bool) -> float:
    """Draws the floor (with the arm's shadow when ``shadow``) and returns its height (m): z = 0 in
    the world frame, or under the arm's lowest point ``z_low`` (m) in frame 0."""
    floor_z = min(0.0 if world else z_low, z_low)
    draw_floor(ax, floor_z, mesh.triangles if shadow else None)
    return floor_z


def _add_arm_faces(
    ax: Any,
    mesh: RobotMesh,
    rgb: np.ndarray,
    light: np.ndarray,
    alpha: float,
    max_edge: float | None,
    floor_z: float | None,
    size: float,
) -> None:
    """The arm's faces (:func:`armlab.viz.arm_faces.arm_layers`) as
    :class:`~armlab.viz.sorted_mesh.SortedMesh3D` collections (gid ``"armlab-robot"``): base parts
    lying flat on the floor a layer of their own under the rest, every primitive cut across its
    long axis every ``max_edge`` m (default 1/8 of the arm's ``size``, m) and split to at most 1.5
    times that, shaded by ``light``. Small faces, aligned between parallel parts, sort well by
    depth."""
    eye = view_vector(ax.elev, ax.azim)
    layers = arm_layers(
        mesh, rgb, light, eye, alpha=alpha, max_edge=max_edge, floor_z=floor_z, size=size
    )
    for layer in layers:
        poly = SortedMesh3D(
            layer.triangles,
            layer.rgba,
            layer.bias,
            edges=layer.edges,  # face-coloured edges hide the seams; not when translucent
            linewidths=0.35 if layer.edges else 0.0,
            zorder=layer.zorder,
        )
        poly.set_gid("armlab-robot")
        ax.add_collection3d(poly)


def _add_legend(ax: Any, handles: list[Any], loc: str, title: str) -> None:
    """A framed legend that stays when another legend is added to the axes."""
    leg = ax.legend(
        handles=handles,
        loc=loc,
        fontsize=8,
        title=title,
        title_fontsize=8,
        frameon=True,
        framealpha=0.9,
    )
    ax.add_artist(leg)


def _link_legend(ax: Any, robot: Any, mesh: RobotMesh, rgb_of: list[np.ndarray]) -> None:
    """A legend of the bodies drawn, in their colours (upper left)."""
    names = body_names(robot)
    handles = [
        Patch(facecolor=rgb_of[b], edgecolor="none", label=names[b])
        for b in sorted(set(mesh.link.tolist()))
    ]
    if handles:
        _add_legend(ax, handles, "upper left", "links")


def draw_robot(
    robot: Any,
    q: Any,
    ax: Any = None,
    *,
    frames: Any = False,
    frame_scale: float = 0.1,
    alpha: float = 1.0,
    colors: Any = None,
    world: bool = True,
    view: tuple[float, float] | None = DEFAULT_VIEW,
    light: Any = None,
    floor: bool = True,
    shadow: bool = True,
    legend: bool = True,
    segments: int = 32,
    sticks: bool | None = None,
    max_edge: float | None = None,
) -> Any:
    """Draws the arm at ``q`` in 3D from its design geometry and returns the Axes.

    Every link's shapes are meshed (:func:`~armlab.viz.mesh.robot_mesh`), placed by
    ``robot.fk_all(q)`` (link frame i is ``fk_all(q)[i]``, i = 1..nb, one per moving joint of a tree,
    mimic joints included; the base shapes are in frame 0) and drawn
    as flat faces shaded by a light (Blinn-Phong, :func:`~armlab.viz.style.shade`), one colour per
    link. Links without shapes are drawn as sticks, so every DH robot draws. Axes are scaled equally
    (1 m is as long on x, y and z), labelled in metres.

    Args:
        robot: an :class:`armlab.Robot`.
        q: (n,) joint values, SI (m for prismatic joints, rad for revolute ones).
        ax: a 3D Axes to draw into; None creates a new figure with pyplot (so it shows in notebooks).
        frames: overlay frames (:func:`plot_frames`): True for all ``robot.frames``, or names.
        frame_scale: length of the frame axes, m.
        alpha: opacity of the arm's faces (e.g. 0.35 to see the frames through it).
        colors: None (the default palette), nb colours for links 1..nb, or a mapping with keys
            ``"base"``, a link index 1..nb or a link name.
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
    ax = _axes_3d(ax)
    q = np.array(_arrays.joint_array(q, robot.n), dtype=float)
    mesh = robot_mesh(robot, q, world=world, segments=segments, sticks=sticks)
    style_3d(ax)
    # the arm is drawn over the floor and the frames over the arm (the painter's sort within the
    # arm's faces stays), so ordering does not depend on mplot3d's per-artist depth guess
    ax.computed_zorder = False
    if view is not None:
        ax.view_init(elev=view[0], azim=view[1])
    rgb_of = link_colors(robot, colors)
    lo, hi = drawing_box(robot, q, mesh, world, bool(frames), frame_scale)
    floor_z = _floor(ax, mesh, float(lo[2]), world, shadow) if floor else None
    if len(mesh.triangles):
        materials = not (isinstance(colors, Mapping) and "base" in colors)
        rgb = face_colors(mesh, rgb_of, materials)
        lv = default_light(ax.elev, ax.azim) if light is None else np.asarray(light, float)
        _add_arm_faces(ax, mesh, rgb, lv, alpha, max_edge, floor_z, float(np.max(hi - lo)))
    if frames is not False and frames is not None:
        which = None if frames is True else frames  # True: every frame
        plot_frames(robot, q, ax, scale=frame_scale, world=world, legend=legend, which=which)
    if legend:
        _link_legend(ax, robot, mesh, rgb_of)
    update_bounds(ax, lo, hi, floor_z)
    return ax


# ----------------------------------------------------------------------------------------------------
# frames


def _draw_triads(ax: Any, ts: np.ndarray, scale: float, linewidth: float) -> None:
    """Each frame of ``ts`` (F, 4, 4) as x/y/z axes ``scale`` m long and a dot at its origin."""
    segs, cols = [], []
    for t in ts:
        for k in range(3):
            segs.append([t[:3, 3], t[:3, 3] + scale * t[:3, k]])
            cols.append(AXIS_COLORS[k])
    lines = Line3DCollection(segs, colors=cols, linewidths=linewidth, zorder=5.0)
    lines.set_gid("armlab-frames")
    lines.set_capstyle("round")
    ax.add_collection3d(lines)
    dots = ax.scatter(*ts[:, :3, 3].T, s=10, c="#222222", depthshade=False, zorder=5.1)
    dots.set_gid("armlab-frames")


def frame_indices(robot: Any, which: Any) -> list[int]:
    """The indices into ``robot.frames`` (``fk_all`` order) of ``which``: None (every frame), or
    frame names and indices; :class:`ArgumentError` naming an unknown one."""
    if which is None:
        return list(range(len(robot.frames)))
    items = [which] if isinstance(which, (str, int, np.integer)) else list(which)
    out = []
    for w in items:
        if isinstance(w, (int, np.integer)) and -len(robot.frames) <= w < len(robot.frames):
            out.append(int(w) % len(robot.frames))
        elif isinstance(w, str) and w in robot.frames:
            out.append(robot.frames.index(w))
        else:
            raise ArgumentError(
                f"which: unknown frame {w!r}; expected an index or one of {list(robot.frames)}"
            )
    return out


def _label_frames(
    ax: Any, robot: Any, ts: np.ndarray, scale: float, shown: list[int] | None = None
) -> None:
    """The labels of the frames ``shown`` (indices, default all) beside their origins (0..n and P
    for a DH chain, names otherwise), frames at one origin sharing a label."""
    shown = list(range(len(ts))) if shown is None else shown
    names = [display_name(s) for s in frame_labels(robot)]
    o = ts[shown, :3, 3]
    tol = 1e-6 * max(robot_scale(robot), 1.0)
    for g in coincident_groups([o], tol):
        t = ts[shown[g[0]]]
        away = -(t[:3, 0] + t[:3, 1]) - 0.3 * t[:3, 2]
        away /= max(np.linalg.norm(away), 1e-12)
        p = o[g[0]] + 0.45 * scale * away
        txt = ax.text(
            *p,
            ", ".join(names[shown[i]] for i in g),
            fontsize=9,
            fontweight="bold",
            color="#111111",
            ha="center",
            va="center",
            zorder=6.0,
        )
        txt.set_path_effects([patheffects.withStroke(linewidth=3, foreground="white")])
        txt.set_gid("armlab-frames")


def _frames_legend(ax: Any, robot: Any) -> None:
    """A legend of the axis colours, titled with the DH convention (upper right)."""
    conv = robot.convention
    if robot.dh is not None:
        title = f"DH frames ({conv} convention)"
    else:
        title = "frames (tree)" if robot.is_tree else "joint frames (general)"
    handles = [
        Line2D([], [], color=c, linewidth=2.2, label=f"{a} axis")
        for a, c in zip("xyz", AXIS_COLORS)
    ]
    _add_legend(ax, handles, "upper right", title)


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
    which: Any = None,
) -> Any:
    """Draws the frames of ``robot.fk_all(q)`` (every frame of ``robot.frames``: the base, the link
    frames, the tool frame P and the extra named frames) as triads (x red, y green, z blue, each
    ``scale`` m long), labelled (0..n and P for a DH chain, the frame names otherwise; frames at one
    origin share a label, e.g. "1, 2"), with the DH convention (``robot.convention``) named in the
    legend. Returns the Axes.

    Args:
        robot: an :class:`armlab.Robot`; q: (n,) joint values (m, rad).
        ax: a 3D Axes (None: a new pyplot figure).
        scale: m, length of each axis.
        world: world coordinates (``robot.base @ T_0_i``) or frame 0.
        labels: write the frame labels.
        legend: add a legend "DH frames (modified): x, y, z".
        linewidth: points.
        which: the frames to draw: None (all), or frame names and indices into ``robot.frames``.
    """
    if ax is None:
        ax = _pyplot_3d_axes()
        style_3d(ax)
    q = np.array(_arrays.joint_array(q, robot.n), dtype=float)
    shown = frame_indices(robot, which)
    ts = np.asarray(robot.fk_all(q))
    if world:
        ts = robot.base @ ts
    _draw_triads(ax, ts[shown], scale, linewidth)
    if labels:
        _label_frames(ax, robot, ts, scale, shown)
    if legend:
        _frames_legend(ax, robot)
    return ax


# ----------------------------------------------------------------------------------------------------
# saved pictures


def describe_q(robot: Any, q: Any) -> str:
    """The joint values as text for a title: metres for prismatic joints, degrees for revolute ones
    (e.g. ``"d1 = 0.300 m, theta2 = 0.0°, ..."``), by the joint names of the model file as the
    command line prints them."""
    q = np.array(_arrays.joint_array(q, robot.n), dtype=float).reshape(-1)
    parts = []
    for name, jt, v in zip(robot.joint_names, robot.joint_types, q):
        label = name
        if jt == "prismatic":
            parts.append(f"{label} = {v:.3f} m")
        else:
            parts.append(f"{label} = {math.degrees(v):.1f}°")
    return ", ".join(parts)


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
    joint values, False for none, or the text. ``figsize`` in inches. Returns the paths written."""
    paths = figure_paths(path)
    fig, ax = new_3d_axes(figsize)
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


#: The plane of a side view: (u axis, v axis, depth axis, sign of depth away from the camera).
_PLANES = {"xz": (0, 2, 1, 1.0), "yz": (1, 2, 0, -1.0), "xy": (0, 1, 2, -1.0)}


def _turned_to_tool(robot: Any, q: np.ndarray, tris: np.ndarray, world: bool) -> np.ndarray:
    """The triangles turned about frame 0's z axis until the tool point lies in the x-z half-plane
    x >= 0 (of frame 0)."""
    t0 = robot.base if world else np.eye(4)
    local = transform_points(np.linalg.inv(t0), tris.reshape(-1, 3))
    p_tool = robot.fk(q)[:3, 3]
    ang = -math.atan2(p_tool[1], p_tool[0])
    c, s = math.cos(ang), math.sin(ang)
    rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    return transform_points(t0, local @ rz.T).reshape(-1, 3, 3)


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
    """Draws the arm's geometry at ``q`` (n,) (m, rad) flattened onto a plane of a 2D Axes (a side
    or top view, in metres), faces sorted far to near and shaded. ``plane``: ``"xz"`` (seen from
    -y), ``"yz"`` (from +x), ``"xy"`` (from above), or ``"rz"``: the arm turned about frame 0's z
    axis until its tool point lies in the x-z half-plane x >= 0, then seen from -y (for the
    (radius, height) maps). Returns the Axes; the faces are a ``PolyCollection`` with gid
    ``"armlab-robot"``."""
    q = np.array(_arrays.joint_array(q, robot.n), dtype=float)
    mesh = robot_mesh(robot, q, world=world, segments=segments)
    tris = mesh.triangles
    if plane == "rz":
        tris = _turned_to_tool(robot, q, tris, world)
        plane = "xz"
    if plane not in _PLANES:
        raise ArgumentError(f"plane: expected 'xz', 'yz', 'xy' or 'rz', got {plane!r}")
    iu, iv, idepth, sign = _PLANES[plane]
    view = np.zeros(3)
    view[idepth] = -sign  # towards the camera
    normals = face_normals(tris)
    rgb = face_colors(mesh, link_colors(robot, colors))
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
