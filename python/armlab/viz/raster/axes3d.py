"""The frame of a raster 3D figure, laid out as mplot3d lays out a 3D axes in armlab's style
(:func:`armlab.viz.style.style_3d` and the floor of :func:`armlab.viz.style.draw_floor`): the
three panes at the far sides of the box (the floor tinted), their grid lines at the ticks, each
axis's line along the edge of the box mplot3d picks, its ticks, tick labels and label.

The layout (mplot3d's, written here from its description): of the two faces of the box across each
axis, the farther from the eye is the pane; each axis is drawn along the edge of its panes nearest
the eye; tick marks run across it, and tick labels and the axis label are pushed away from the
box's centre by a number of points turned into box fractions (48 per the axes' width plus height in
points, times 8 % of each axis's range). Lengths are metres, text sizes and widths points, screen
positions pixels (x right, y down).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from armlab.viz.raster.camera import Camera
from armlab.viz.raster.canvas import DPI, Picture, px, rgba
from armlab.viz.raster.panels import nice_ticks, tick_labels

__all__ = [
    "Frame3D",
    "draw_frame_3d",
    "tick_marks",
    "tick_label_points",
    "label_point",
    "mpl_text",
    "PANE_COLOR",
    "FLOOR_COLOR",
    "GRID_COLOR",
]

#: The colours of the walls and of the floor (:func:`armlab.viz.style.style_3d`, ``draw_floor``).
PANE_COLOR, FLOOR_COLOR = (0.975, 0.977, 0.98), (0.925, 0.933, 0.945)
#: The grid lines' colour and width (pt); the pane outlines', the axis lines' and the ticks' widths.
GRID_COLOR, GRID_WIDTH, PANE_EDGE, LINE_WIDTH = (0.86, 0.87, 0.89), 0.6, 1.0, 0.8
#: Text sizes (pt): tick labels and axis labels; the tick labels' pad (pt, ``tick_params(pad=1)``).
TICK_SIZE, LABEL_SIZE, TICK_PAD = 7.5, 9.0, 1.0
#: mplot3d's offsets (pt) of tick labels (beyond their pad) and of axis labels (beyond the 4 pt
#: label pad), and the fraction of each axis's range a point of offset counts for, per
#: 48 / (the axes' width + height in points).
TICK_OFFSET, LABEL_OFFSET, LABEL_PAD, DELTA = 8.0, 21.0, 4.0, 0.08
#: For each axis, the two other axes in the order its edge is found: the edge leaves the far corner
#: along the first (to the near side), then runs along the axis itself (x, y) or up (z).
_EDGE_STEPS = {0: (1, 0), 1: (0, 1), 2: (0, 2)}
#: The direction (axis index) of each axis's tick marks.
_TICK_DIR = (1, 0, 0)


class Frame3D:
    """The box of a 3D axes as :class:`~armlab.viz.raster.camera.Camera` ``cam`` sees it.

    Attributes:
        far, near: (3,) m, for each axis the limit on the far and on the near side of the box.
        delta: (3,) m, 8 % of each axis's range; per_point: (3,) m, what a point of offset moves.
        ticks: three (T_i,) arrays of tick positions, m (:func:`nice_ticks` of a 3D axis, 5 bins).
    """

    def __init__(self, cam: Camera, nbins: int = 5) -> None:
        self.cam = cam
        lim = cam.limits
        self.centre = lim.mean(axis=1)
        self.far = np.zeros(3)
        self.near = np.zeros(3)
        for i in range(3):
            d = [cam.depth(self.face(i, lim[i, k])).mean() for k in (0, 1)]
            k_far = 1 if d[1] > d[0] else 0
            self.far[i], self.near[i] = lim[i, k_far], lim[i, 1 - k_far]
        self.ticks = [nice_ticks(lim[i, 0], lim[i, 1], nbins, three_d=True) for i in range(3)]
        side_pt = cam.square[2] * 72.0 / DPI
        self.delta = DELTA * (lim[:, 1] - lim[:, 0])  # (3,) m
        self.per_point = 48.0 / (2.0 * side_pt) * self.delta  # (3,) m per point of offset

    def face(self, i: int, at: float) -> np.ndarray:
        """(4, 3) m: the corners, in order around it, of the box's face across axis ``i`` at
        ``at`` m."""
        lim = self.cam.limits
        a, b = (i + 1) % 3, (i + 2) % 3
        out = np.zeros((4, 3))
        out[:, i] = at
        out[:, a] = lim[a, [0, 1, 1, 0]]
        out[:, b] = lim[b, [0, 0, 1, 1]]
        return out

    def edge(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """The two ends (3,), (3,) m of the edge along which axis ``i`` is drawn."""
        first, second = _EDGE_STEPS[i]
        p0 = self.far.copy()
        p0[first] = self.near[first]
        p1 = p0.copy()
        p1[second] = self.near[second]
        return p0, p1

    def pushed(self, p: np.ndarray, i: int, points: float) -> np.ndarray:
        """(3,) m: ``p`` moved away from the box's centre by ``points`` pt along each axis but
        ``i``."""
        out = np.array(p, dtype=float)
        for k in range(3):
            if k != i:
                out[k] += np.sign(out[k] - self.centre[k]) * points * self.per_point[k]
        return out


def _draw_panes(pic: Picture, fr: Frame3D) -> None:
    """The three far faces of the box, the floor (across z) tinted, outlined in their colour."""
    for i in range(3):
        color = rgba(FLOOR_COLOR if i == 2 else PANE_COLOR)
        xy = fr.cam.to_px(fr.face(i, fr.far[i]))
        pic.canvas.polygons(xy[None], color, edge_width=px(PANE_EDGE))


def _draw_grid(pic: Picture, fr: Frame3D) -> None:
    """Across the panes, at each tick of each axis: a line from the near edge of one pane to the
    corner where the panes meet, and on to the near edge of the other."""
    segs = []
    for i in range(3):
        a, b = (i + 1) % 3, (i + 2) % 3
        for t in fr.ticks[i]:
            corner = fr.far.copy()
            corner[i] = t
            pa, pb = corner.copy(), corner.copy()
            pa[a], pb[b] = fr.near[a], fr.near[b]
            segs += [(pa, corner), (corner, pb)]
    if segs:
        xy = fr.cam.to_px(np.array(segs))
        pic.canvas.segments(xy, rgba(GRID_COLOR), px(GRID_WIDTH))


#: matplotlib's box of a line of text in DejaVu Sans (em): from the bottom of "p" below the baseline
#: to the top of "l" above it, whatever the text (its vertical alignment is to this box).
TEXT_DESCENT, TEXT_TOP = 0.208, 0.760
_VA_SHIFT = {
    "top": TEXT_TOP,
    "center": (TEXT_TOP - TEXT_DESCENT) / 2.0,
    "center_baseline": TEXT_TOP / 2.0,  # the baseline half the box's top height below the anchor
    "bottom": -TEXT_DESCENT,
}


def mpl_text(
    pic: Picture,
    s: str,
    x: float,
    y: float,
    size: float,
    *,
    ha: float = 0.0,
    va: str = "baseline",
    rotation: float = 0.0,
) -> None:
    """Draws ``s`` at ``size`` pt anchored at (x, y) px as matplotlib aligns it: ``va`` "top",
    "center", "center_baseline", "bottom" or "baseline" of matplotlib's text box (:data:`TEXT_TOP`,
    :data:`TEXT_DESCENT`), ``ha`` the fraction of the width left of the anchor, ``rotation`` degrees
    counter-clockwise about the anchor."""
    shift = _VA_SHIFT.get(va, 0.0) * px(size)  # baseline this far below the anchor, unrotated
    a = math.radians(rotation)
    bx, by = x + shift * math.sin(a), y + shift * math.cos(a)
    pic.text(s, bx, by, size, ha=ha, va="baseline", rotation=rotation)


def _text_angle(d: np.ndarray) -> float:
    """The angle (degrees, counter-clockwise on the screen, in (-90, 90]) of text written along the
    screen direction ``d`` (2,) px (x right, y down)."""
    a = math.degrees(math.atan2(-d[1], d[0]))
    a = (a + 180.0) % 180.0
    return a - 180.0 if a > 90.0 else a


def tick_marks(fr: Frame3D, i: int) -> np.ndarray:
    """(T, 2, 3) m: the tick marks of axis ``i``, across its edge (a tenth of 8 % of the range
    inwards, two tenths outwards, along the axis mplot3d ticks it across)."""
    td = _TICK_DIR[i]
    sign = 1.0 if fr.far[td] > fr.near[td] else -1.0
    step = sign * fr.delta[td]  # towards the far side
    base = np.tile(fr.edge(i)[0], (len(fr.ticks[i]), 1))
    base[:, i] = fr.ticks[i]
    inner, outer = base.copy(), base.copy()
    inner[:, td] += 0.1 * step
    outer[:, td] -= 0.2 * step
    return np.stack([inner, outer], axis=1)


def tick_label_points(fr: Frame3D, i: int) -> np.ndarray:
    """(T, 3) m: the anchors of axis ``i``'s tick labels (their top centres)."""
    base = np.tile(fr.edge(i)[0], (len(fr.ticks[i]), 1))
    base[:, i] = fr.ticks[i]
    return np.array([fr.pushed(b, i, TICK_PAD + TICK_OFFSET) for b in base]).reshape(-1, 3)


def label_point(fr: Frame3D, i: int) -> np.ndarray:
    """(3,) m: the anchor of axis ``i``'s label (its centre)."""
    p0, p1 = fr.edge(i)
    return fr.pushed((p0 + p1) / 2.0, i, LABEL_PAD + LABEL_OFFSET)


def _draw_axis(pic: Picture, fr: Frame3D, i: int, label: str) -> None:
    """Axis ``i``'s line, ticks, tick labels and ``label``."""
    cam, black = fr.cam, rgba("#000000")
    ends = cam.to_px(np.array(fr.edge(i)))
    pic.canvas.polyline(ends, black, px(LINE_WIDTH))
    if len(fr.ticks[i]):
        pic.canvas.segments(cam.to_px(tick_marks(fr, i)), black, px(LINE_WIDTH))
        at = cam.to_px(tick_label_points(fr, i))
        for (x, y), s in zip(at, tick_labels(fr.ticks[i].tolist())):
            mpl_text(pic, s, x, y, TICK_SIZE, ha=0.5, va="top")
    if label:
        x, y = cam.to_px(label_point(fr, i))
        angle = _text_angle(ends[1] - ends[0]) if len(label) > 4 else 0.0
        mpl_text(pic, label, x, y, LABEL_SIZE, ha=0.5, va="center", rotation=angle)


def draw_frame_3d(
    pic: Picture, cam: Camera, labels: Sequence[str] = ("x (m)", "y (m)", "z (m)")
) -> Frame3D:
    """Draws the panes, their grid and the three axes (lines, ticks, tick labels, ``labels``) of
    the 3D box that ``cam`` sees onto ``pic``, in mplot3d's order (panes, grids, axes), and returns
    the :class:`Frame3D`. Everything drawn inside the box comes after."""
    fr = Frame3D(cam)
    _draw_panes(pic, fr)
    _draw_grid(pic, fr)
    for i in range(3):
        _draw_axis(pic, fr, i, labels[i])
    return fr
