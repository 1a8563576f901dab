"""The tool path figure of the command line drawn without matplotlib: the tool point's path in 3D
(world frame, m) coloured by time, over the arm at its first pose (faint) and its last, on the floor
with the arm's shadow, in the frame, view and layout of :func:`armlab.viz.time.plot_tool_path`
(7 x 7 in at 150 dpi; the 3D axes in matplotlib's default subplot box beside a colour bar).

The arm's faces come from :mod:`armlab.viz.arm_faces` (the faces matplotlib draws), projected by
:class:`~armlab.viz.raster.camera.Camera` and drawn far to near (:func:`armlab.viz.faces.
painter_order`), each layer in the order matplotlib draws its collections: the shadows, the plates,
the first pose, the last, the path, then the start and end markers over everything.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from armlab.errors import ArgumentError
from armlab.viz.arm_faces import ArmLayer, arm_layers, drawing_box, shadow_triangles
from armlab.viz.faces import painter_order, sort_points
from armlab.viz.look import (
    DEFAULT_VIEW,
    SHADOW_COLOR,
    default_light,
    face_colors,
    link_colors,
    view_vector,
)
from armlab.viz.mesh import robot_mesh
from armlab.viz.raster.axes3d import TEXT_DESCENT, TEXT_TOP, draw_frame_3d, mpl_text
from armlab.viz.raster.camera import Camera, equal_limits
from armlab.viz.raster.canvas import DPI, Picture, px, rgba
from armlab.viz.raster.colormap import viridis
from armlab.viz.raster.panels import nice_ticks, tick_labels

__all__ = ["draw_tool_path", "figure_layout", "marker_polygon", "tool_path_camera"]

#: The figure's size (in) and matplotlib's default subplot box (fractions: left, bottom, right,
#: top, y up) that the 3D axes and the colour bar share.
SIZE_IN, SUBPLOT = 7.0, (0.125, 0.11, 0.9, 0.88)
#: The colour bar as ``fig.colorbar(..., shrink=0.6, pad=0.08)`` makes it: the fraction of the box's
#: width it takes, the gap, its height as a fraction of the box's and its height : width.
BAR_FRACTION, BAR_PAD, BAR_SHRINK, BAR_ASPECT = 0.15, 0.08, 0.6, 20.0
#: Widths (pt): the path, the faces' seam-hiding outlines, the shadow's, the markers' outline.
PATH_WIDTH, FACE_EDGE, SHADOW_EDGE, MARKER_EDGE = 2.2, 0.35, 0.3, 1.2
#: The markers' area (pt², as scatter's ``s``), the faint pose's opacity, the samples drawn.
MARKER_AREA, FIRST_ALPHA, PATH_POINTS = 70.0, 0.25, 1500
#: Text sizes (pt): title, legend, colour bar; rc lengths (pt): ticks, pads, frame lines.
TITLE_SIZE, LEGEND_SIZE, BAR_SIZE = 12.0, 8.0, 10.0
TICK_LENGTH, TICK_PAD, LABEL_PAD, TITLE_PAD = 3.5, 3.5, 4.0, 6.0
FRAME_WIDTH, LEGEND_FRAME = 0.8, 1.0
#: The colours of the path's colour map (matplotlib's viridis has 256).
_LEVELS = 256


def figure_layout(
    width: float, height: float
) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    """The 3D axes' square ``(x0, y0, side)`` px and the colour bar's box ``(x0, y0, x1, y1)`` px
    (x right, y down) on a picture ``width`` x ``height`` px, as matplotlib lays them out: the
    subplot box split into the axes' part and the bar's, the axes' part shrunk to a centred square,
    the bar shrunk about its middle to its aspect, against its part's left side."""
    left, bottom, right, top = SUBPLOT
    bw, bh = (right - left) * width, (top - bottom) * height
    part = bw * (1.0 - BAR_FRACTION - BAR_PAD)
    side = min(part, bh)
    mid_y = height * (1.0 - bottom) - bh / 2.0  # the box's middle, px from the top
    square = (left * width + (part - side) / 2.0, mid_y - side / 2.0, side)
    bar_h = BAR_SHRINK * bh
    bx = left * width + bw * (1.0 - BAR_FRACTION)
    bar = (bx, mid_y - bar_h / 2.0, bx + bar_h / BAR_ASPECT, mid_y + bar_h / 2.0)
    return square, bar


def marker_polygon(kind: str, centre: np.ndarray, size: float) -> np.ndarray:
    """(K, 2) px: the outline of a marker ``size`` px across at ``centre`` (2,) px: ``"o"`` a circle,
    ``"X"`` a filled cross (two bars a third as wide as long, at 45 degrees)."""
    if kind == "o":
        a = np.linspace(0.0, 2.0 * math.pi, 48, endpoint=False)
        unit = 0.5 * np.column_stack([np.cos(a), np.sin(a)])
    elif kind == "X":
        arm = 0.5 * math.sqrt(2.0) * 0.75  # the arms' tips at the box's sides: (l + w) / √2 = 1/2
        w = arm / 3.0
        plus = np.array([(arm, -w), (arm, w), (w, w), (w, arm), (-w, arm), (-w, w), (-arm, w),
                         (-arm, -w), (-w, -w), (-w, -arm), (w, -arm), (w, -w)])  # fmt: skip
        c = math.sqrt(0.5)
        unit = plus @ np.array([[c, -c], [c, c]]).T  # turned by 45 degrees
    else:
        raise ArgumentError(f"kind: expected 'o' or 'X', got {kind!r}")
    return np.asarray(centre, float) + size * unit


def _checked(traj: Any, every: int | None) -> np.ndarray:
    """The tool points (N, 3) m in the world frame, after checking ``traj`` and ``every``."""
    poses = np.asarray(traj.tool_pose, dtype=float)
    t = np.asarray(traj.t, dtype=float)
    if poses.ndim != 3 or poses.shape[1:] != (4, 4) or len(poses) != len(t) or not len(t):
        raise ArgumentError(
            f"traj.tool_pose: expected ({len(t)}, 4, 4) poses, one per time, got {poses.shape}"
        )
    bad = ~np.isfinite(poses).all(axis=(1, 2))
    if bad.any():
        raise ArgumentError(
            f"traj.tool_pose: expected finite poses, got {int(bad.sum())} with NaN or infinite "
            f"entries (the first at t = {t[np.argmax(bad)]:g} s)"
        )
    if not np.isfinite(t).all():
        raise ArgumentError("traj.t: expected finite times, got NaN or infinite values")
    q_shape = np.shape(traj.q)
    if q_shape != (len(t), traj.robot.n):
        raise ArgumentError(
            f"traj.q: expected ({len(t)}, {traj.robot.n}) joint values, one row per time, "
            f"got {q_shape}"
        )
    if every is not None and (isinstance(every, bool) or not isinstance(every, (int, np.integer))
                              or every < 1):  # fmt: skip
        raise ArgumentError(f"every: expected a positive whole number of samples, got {every!r}")
    return (np.asarray(traj.robot.base, float) @ poses)[:, :3, 3]


def _pose(robot: Any, q: np.ndarray, alpha: float, elev: float, azim: float) -> dict[str, Any]:
    """The arm at ``q`` (n,) m, rad as matplotlib's ``draw_robot(..., alpha)`` draws it on the world
    floor: its layers, shadow, box (m) and floor height (m)."""
    mesh = robot_mesh(robot, q, world=True, segments=32)
    lo, hi = drawing_box(robot, q, mesh)
    floor_z = min(0.0, float(lo[2]))
    rgb = face_colors(mesh, link_colors(robot, None))
    light, eye = default_light(elev, azim), view_vector(elev, azim)
    size = float(np.max(hi - lo))
    layers = arm_layers(mesh, rgb, light, eye, alpha=alpha, floor_z=floor_z, size=size)
    return {
        "layers": layers,
        "shadow": shadow_triangles(mesh.triangles, floor_z),
        "lo": lo,
        "hi": hi,
        "floor_z": floor_z,
    }


def _draw_layer(pic: Picture, cam: Camera, layer: ArmLayer, eye: np.ndarray, clip: Any) -> None:
    """One layer of faces, far to near, faces turned away left out."""
    t = layer.triangles
    if not len(t):
        return
    screen = cam.to_px(t)
    depth = cam.depth(sort_points(t, layer.bias, eye))
    order = painter_order(screen * np.array([1.0, -1.0]), depth)  # y up for the winding
    width = px(FACE_EDGE) if layer.edges else 0.0
    pic.canvas.polygons(screen[order], layer.rgba[order], edge_width=width, clip=clip)


def _draw_marker(pic: Picture, kind: str, at: np.ndarray, color: np.ndarray, clip: Any) -> None:
    """A start or end marker at ``at`` (2,) px, filled in ``color`` and outlined in black."""
    poly = marker_polygon(kind, at, px(math.sqrt(MARKER_AREA)))
    pic.canvas.polygons(poly[None], tuple(color), edge_width=px(MARKER_EDGE),
                        edge_rgba=rgba("#000000"), clip=clip)  # fmt: skip


def _rounded_box(x0: float, y0: float, x1: float, y1: float, r: float) -> np.ndarray:
    """(K, 2) px: a rectangle with corners rounded to radius ``r`` px."""
    a = np.linspace(0.0, 0.5 * math.pi, 8)
    arc = np.column_stack([np.cos(a), -np.sin(a)]) * r  # a quarter from +x turning up (y down)
    corners = [(x1 - r, y1 - r, 3), (x1 - r, y0 + r, 0), (x0 + r, y0 + r, 1), (x0 + r, y1 - r, 2)]
    quarter = np.array([[0.0, 1.0], [-1.0, 0.0]])  # a quarter turn on the screen (y down)
    pts = []
    for cx, cy, k in corners:
        pts.append(arc @ np.linalg.matrix_power(quarter, k).T + (cx, cy))
    return np.concatenate(pts)


def _draw_legend(pic: Picture, square: tuple[float, float, float], t0: float, t1: float) -> None:
    """The legend of the start and end markers at the axes' upper left, framed."""
    fs = px(LEGEND_SIZE)
    pad, spacing, handle, gap, border = 0.4 * fs, 0.5 * fs, 2.0 * fs, 0.8 * fs, 0.5 * fs
    row = (TEXT_TOP + TEXT_DESCENT) * fs
    entries = [("o", 0.0, f"start, t = {t0:.2f} s"), ("X", 1.0, f"end, t = {t1:.2f} s")]
    text_w = max(pic.text_width(s, LEGEND_SIZE) for *_, s in entries)
    x0, y0 = square[0] + border, square[1] + border
    x1, y1 = x0 + 2 * pad + handle + gap + text_w, y0 + 2 * pad + 2 * row + spacing
    box = _rounded_box(x0, y0, x1, y1, 0.2 * fs)
    pic.canvas.polygons(box[None], rgba("#ffffff", 0.8), edge_width=px(LEGEND_FRAME),
                        edge_rgba=rgba("0.8", 0.8))  # fmt: skip
    for k, (kind, v, label) in enumerate(entries):
        yc = y0 + pad + k * (row + spacing) + row / 2.0
        _draw_marker(pic, kind, np.array([x0 + pad + handle / 2.0, yc]), viridis(v), None)
        mpl_text(pic, label, x0 + pad + handle + gap, yc, LEGEND_SIZE, va="center")


def _draw_colorbar(pic: Picture, bar: tuple[float, float, float, float], t0: float, t1: float):
    """The colour bar of the times ``t0``..``t1`` s: 256 bands of viridis bottom to top, framed,
    ticks and labels on the right, the label "time (s)" beyond them."""
    x0, y0, x1, y1 = bar
    n = 256
    edges = y1 - (y1 - y0) * np.arange(n + 1) / n  # band k from edges[k] (bottom) to edges[k + 1]
    top = edges[1:] - 1.0  # each band reaches a pixel into the next (no seams)...
    top[-1] = edges[-1]  # ... but the last, which stops at the bar's top
    quads = np.zeros((n, 4, 2))
    quads[:, :, 0] = [x0, x1, x1, x0]
    quads[:, 0, 1] = quads[:, 1, 1] = edges[:-1]
    quads[:, 2, 1] = quads[:, 3, 1] = top
    pic.canvas.polygons(quads, viridis(np.arange(n) / (n - 1)))
    black = rgba("#000000")
    frame = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]])
    pic.canvas.polyline(frame, black, px(FRAME_WIDTH), cap="square")
    ticks = nice_ticks(t0, t1, 5)
    ys = y1 - (ticks - t0) / (t1 - t0) * (y1 - y0)
    segs = np.stack([np.column_stack([np.full(len(ys), x1), ys]),
                     np.column_stack([np.full(len(ys), x1 + px(TICK_LENGTH)), ys])], axis=1)  # fmt: skip
    if len(segs):
        pic.canvas.segments(segs, black, px(FRAME_WIDTH))
    labels = tick_labels(ticks.tolist())
    lx = x1 + px(TICK_LENGTH + TICK_PAD)
    for s, y in zip(labels, ys):
        mpl_text(pic, s, lx, y, BAR_SIZE, va="center_baseline")
    widest = max((pic.text_width(s, BAR_SIZE) for s in labels), default=0.0)
    mpl_text(pic, "time (s)", lx + widest + px(LABEL_PAD), (y0 + y1) / 2.0, BAR_SIZE, ha=0.5,
             va="top", rotation=90.0)  # fmt: skip


def _draw_path(pic: Picture, xy: np.ndarray, frac: np.ndarray, clip: Any) -> None:
    """The path through ``xy`` (P, 2) px, segment k in viridis at ``frac[k]`` (P - 1,) in [0, 1],
    with the map's 256 colours (as matplotlib's colour map has them): each run of segments of one
    colour one stroke, reaching a segment into the next run (drawn over it), so the line is as
    opaque as its colour (thousands of sub-pixel segments each blended on its own would fade it)
    and without seams."""
    level = np.clip((frac * _LEVELS).astype(int), 0, _LEVELS - 1)
    starts = np.flatnonzero(np.r_[True, level[1:] != level[:-1]])
    ends = np.r_[starts[1:], len(level)]  # run r: segments starts[r] .. ends[r] - 1
    colors = viridis(level[starts] / (_LEVELS - 1.0))
    width = px(PATH_WIDTH)
    for a, b, c in zip(starts, ends, colors):
        pic.canvas.polyline(xy[a : min(b + 2, len(xy))], tuple(c), width, clip=clip)


def _arm_and_path(
    pic: Picture, cam: Camera, poses: list[dict], pts: np.ndarray, times: np.ndarray, span: float
) -> None:
    """The shadows, the arm's layers (matplotlib's order), the path through ``pts`` (P, 3) m
    coloured by its ``times`` (P,) s (over their ``span`` s from the first) and its end markers."""
    eye = view_vector(cam.elev, cam.azim)
    x0, y0, side = cam.square
    clip = (x0, y0, x0 + side, y0 + side)
    for p in poses:
        if len(p["shadow"]):
            pic.canvas.polygons(cam.to_px(p["shadow"]), rgba(SHADOW_COLOR),
                                edge_width=px(SHADOW_EDGE), clip=clip)  # fmt: skip
    layers = [layer for p in poses for layer in p["layers"]]
    for layer in sorted(layers, key=lambda layer: layer.zorder):  # stable: first pose first
        _draw_layer(pic, cam, layer, eye, clip)
    xy = cam.to_px(pts)
    if len(xy) > 1:
        _draw_path(pic, xy, (times[: len(xy) - 1] - times[0]) / span, clip)
    _draw_marker(pic, "o", xy[0], viridis(0.0), clip)
    _draw_marker(pic, "X", xy[-1], viridis(1.0), clip)


def _poses(traj: Any) -> list[dict[str, Any]]:
    """The arm at the first (faint) and the last pose of ``traj`` (:func:`_pose`)."""
    q = np.asarray(traj.q, float)
    elev, azim = DEFAULT_VIEW
    first = _pose(traj.robot, q[0], FIRST_ALPHA, elev, azim)
    return [first, _pose(traj.robot, q[-1], 1.0, elev, azim)]


def _camera(poses: list[dict[str, Any]], width: int, height: int) -> Camera:
    """The camera framing both poses (their boxes' union on the last one's floor, equal scaling)
    on a picture ``width`` x ``height`` px laid out as :func:`figure_layout`."""
    lo = np.minimum(poses[0]["lo"], poses[1]["lo"])
    hi = np.maximum(poses[0]["hi"], poses[1]["hi"])
    limits, aspect = equal_limits(lo, hi, poses[1]["floor_z"])
    return Camera(limits, aspect, *DEFAULT_VIEW, figure_layout(width, height)[0])


def tool_path_camera(traj: Any) -> Camera:
    """The :class:`~armlab.viz.raster.camera.Camera` of :func:`draw_tool_path`'s figure of
    ``traj`` (its axis limits, m, and its projection onto the 1050 x 1050 px picture)."""
    side = round(SIZE_IN * DPI)
    return _camera(_poses(traj), side, side)


def draw_tool_path(
    traj: Any, path: Any, *, every: int | None = None, title: str | None = None
) -> Path:
    """Draws the tool path figure of ``traj`` (:func:`armlab.viz.time.plot_tool_path`'s, 1050 x 1050
    px) and writes it as a PNG file to ``path`` (its folder made when missing); returns the path.

    Args:
        traj: a :class:`armlab.Trajectory`: its ``robot`` (and ``robot.base``), ``t`` (N,) s,
            ``q`` (N, n) m, rad and ``tool_pose`` (N, 4, 4) (frame 0).
        path: the PNG file to write (a ``.png`` name).
        every: draw every k-th sample of the path (default: about 1,500 points in all).
        title: the title (default ``"<robot name>: tool path"``).

    Raises:
        ArgumentError: non-finite tool poses or times, a bad ``every``, or a path not ending in
            ``.png``.
    """
    path = Path(path)
    if path.suffix.lower() != ".png":
        raise ArgumentError(f"path {str(path)!r}: expected a file name ending in .png")
    p = _checked(traj, every)
    robot, t = traj.robot, np.asarray(traj.t, float)
    poses = _poses(traj)
    pic = Picture(SIZE_IN, SIZE_IN)
    square, bar = figure_layout(pic.width_px, pic.height_px)
    cam = _camera(poses, pic.width_px, pic.height_px)
    draw_frame_3d(pic, cam)
    k = max(1, every or len(p) // PATH_POINTS)
    t0, t1 = float(t[0]), float(t[-1])
    span = t1 - t0 if t1 > t0 else 1.0
    _arm_and_path(pic, cam, poses, p[::k], t[::k], span)
    _draw_legend(pic, square, t0, t1)
    pic.text(title or f"{robot.name}: tool path", square[0] + square[2] / 2.0,
             square[1] - px(TITLE_PAD), TITLE_SIZE, ha=0.5)  # fmt: skip
    _draw_colorbar(pic, bar, t0, t0 + span)
    return pic.save(path)
