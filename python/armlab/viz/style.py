"""The matplotlib side of the look shared by every figure: the 3D axes' style and framing (equal
scaling, the floor and the arm's shadow), fixed margins of panel grids, and saving figures. The
palette, names and shading (no plotting library needed) are in :mod:`armlab.viz.look` and
re-exported here.

Colours are matplotlib colour strings or RGB triples in [0, 1]; lengths are metres; view angles
``(elevation, azimuth)`` are degrees, as mplot3d takes them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the "3d" projection)
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from armlab.errors import ArgumentError
from armlab.viz.arm_faces import shadow_triangles
from armlab.viz.look import (
    AXIS_COLORS,
    BASE_COLOR,
    DEFAULT_VIEW,
    MATERIAL_COLORS,
    PALETTE,
    SHADOW_COLOR,
    body_names,
    default_light,
    display_name,
    face_colors,
    link_colors,
    shade,
    view_vector,
)
from armlab.viz.raster.camera import equal_limits  # the raster figures frame the same way

__all__ = [
    "PALETTE",
    "BASE_COLOR",
    "MATERIAL_COLORS",
    "AXIS_COLORS",
    "SHADOW_COLOR",
    "DEFAULT_VIEW",
    "FIGURE_SUFFIXES",
    "link_colors",
    "face_colors",
    "body_names",
    "display_name",
    "view_vector",
    "default_light",
    "shade",
    "figure_paths",
    "place_axis_labels",
    "save_figure",
    "new_3d_axes",
    "style_3d",
    "update_bounds",
    "draw_floor",
]

#: The file suffixes :func:`save_figure` writes.
FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


# ----------------------------------------------------------------------------------------------------
# files


def figure_paths(path: Any) -> list[Path]:
    """``path`` (a file name or several) as a list of paths, each checked to end in one of
    :data:`FIGURE_SUFFIXES`."""
    items = [path] if isinstance(path, (str, Path)) else list(path)
    out = []
    for p in items:
        p = Path(p)
        if p.suffix.lower() not in FIGURE_SUFFIXES:
            raise ArgumentError(
                f"path {str(p)!r}: expected a file name ending in one of {FIGURE_SUFFIXES}"
            )
        out.append(p)
    return out


#: The resolution (dots per inch) of the files :func:`save_figure` writes.
SAVE_DPI = 150.0


def grid_margins(
    fig: Any,
    *,
    left: float = 0.8,
    right: float = 0.2,
    top: float = 0.65,
    bottom: float = 0.55,
    wspace: float = 0.4,
    hspace: float = 0.3,
) -> None:
    """Fixed margins (inches) around a grid of 2D panels, and the gaps between them (fractions of a
    panel): the layout a constrained layout finds for tick labels of a few digits, without its cost
    (measuring every tick label of every panel, most of the time of a big grid)."""
    w, h = fig.get_size_inches()
    fig.set_layout_engine("none")
    fig.subplots_adjust(
        left=left / w,
        right=1 - right / w,
        bottom=bottom / h,
        top=1 - top / h,
        wspace=wspace,
        hspace=hspace,
    )


def _text_extent(texts: list[str], prop: Any, dpi: float) -> tuple[float, float]:
    """The width of the widest of ``texts`` and the height of the tallest (at least that of "lp",
    as matplotlib takes a line's height), in points, in the font ``prop``, as matplotlib's Agg
    renderer measures them drawn at ``dpi`` (hinted glyphs: the size depends a little on it)."""
    from matplotlib.backends.backend_agg import RendererAgg

    renderer = RendererAgg(1, 1, dpi)  # a pixel's canvas: measuring only
    w = h = 0.0
    for k, s in enumerate([*texts, "lp"]):
        tw, th, _ = renderer.get_text_width_height_descent(s, prop, ismath=s.count("$") >= 2)
        w = max(w, tw) if k < len(texts) else w
        h = max(h, th)
    return w * 72.0 / dpi, h * 72.0 / dpi


def place_axis_labels(ax: Any, dpi: float = SAVE_DPI) -> None:
    """Puts the x and y labels of a 2D panel where matplotlib's automatic placement puts them
    (beyond the tick marks and, when the axis has tick labels, their pad and the widest or
    tallest of them, then the label pad), measured once from the tick labels of the panel's
    current view, so that drawing the panel does not measure every tick label again for each
    label. Call when the panel's data and limits are final (the labels stay where they are if the
    limits change afterwards). The tick labels are measured as drawn at ``dpi`` (that of
    :func:`save_figure`; at another, the labels may sit a pixel or two off)."""
    import matplotlib as mpl

    x0, y0, x1, y1 = ax.get_position().extents
    fw, fh = ax.get_figure().get_size_inches() * 72.0  # points
    for axis, key in ((ax.xaxis, "xtick"), (ax.yaxis, "ytick")):
        label = axis.majorTicks[0].label1
        gap = mpl.rcParams[f"{key}.major.size"] + mpl.rcParams["axes.labelpad"]
        if label.get_visible():
            texts = [s for s in axis.major.formatter.format_ticks(axis.get_majorticklocs()) if s]
            w, h = _text_extent(texts, label.get_fontproperties(), dpi)
            gap += mpl.rcParams[f"{key}.major.pad"] + (h if axis is ax.xaxis else w)
        if axis is ax.xaxis:
            axis.set_label_coords(0.5, -gap / ((y1 - y0) * fh))
        else:
            axis.set_label_coords(-gap / ((x1 - x0) * fw), 0.5)


#: zlib level of the PNG files :func:`save_figure` writes: 3 deflates a figure in about half the time
#: of the default 6, for files about a sixth larger (the pixels are the same).
PNG_COMPRESS_LEVEL = 3


def save_figure(fig: Any, path: Any, *, dpi: float = SAVE_DPI) -> list[Path]:
    """Writes ``fig`` to ``path`` (a file name or several), the format from each suffix (.png, .svg,
    .pdf); creates missing folders. Returns the paths written."""
    out = figure_paths(path)
    engine = fig.get_layout_engine()
    try:
        for k, p in enumerate(out):
            p.parent.mkdir(parents=True, exist_ok=True)
            fmt = p.suffix.lower()[1:]
            extra = {"pil_kwargs": {"compress_level": PNG_COMPRESS_LEVEL}} if fmt == "png" else {}
            fig.savefig(p, dpi=dpi, format=fmt, facecolor="white", **extra)
            if k == 0 and len(out) > 1 and engine is not None:
                # the layout of the first file holds for the others: computing it again (most of
                # the time of a grid of panels) would change nothing
                fig.set_layout_engine("none")
    finally:
        if engine is not None and fig.get_layout_engine() is not engine:
            fig.set_layout_engine(engine)
    return out


# ----------------------------------------------------------------------------------------------------
# 3D axes


def new_3d_axes(figsize: tuple[float, float] = (7.0, 7.0)) -> tuple[Figure, Any]:
    """A new :class:`~matplotlib.figure.Figure` (no pyplot state) of ``figsize`` inches and its 3D
    axes."""
    fig = Figure(figsize=figsize)
    ax = fig.add_subplot(projection="3d")
    return fig, ax


def style_3d(ax: Any) -> None:
    """Labels in metres, light panes, a thin grid and small ticks on a 3D axes."""
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_pane_color((0.975, 0.977, 0.98, 1.0))
        axis._axinfo["grid"].update(color=(0.86, 0.87, 0.89, 1.0), linewidth=0.6)
        axis.label.set_size(9)
    ax.tick_params(labelsize=7.5, pad=1)


def update_bounds(
    ax: Any, lo: np.ndarray, hi: np.ndarray, floor_z: float | None, zoom: float = 1.0
) -> None:
    """Grows the axes' armlab bounding box by the box ``lo``..``hi`` (3,) m and sets equal scaling
    on all three axes (1 m as long on x, y and z), the z range from the floor ``floor_z`` (m) when
    given. ``ax._armlab_bounds = None`` starts the box afresh."""
    old = getattr(ax, "_armlab_bounds", None)
    if old is not None:
        lo = np.minimum(lo, old[0])
        hi = np.maximum(hi, old[1])
    ax._armlab_bounds = (lo, hi)
    limits, aspect = equal_limits(lo, hi, floor_z)
    ax.set_xlim(*limits[0])
    ax.set_ylim(*limits[1])
    ax.set_zlim(*limits[2])
    ax.set_box_aspect(tuple(aspect), zoom=zoom)


def draw_floor(ax: Any, z: float, tris: np.ndarray | None) -> None:
    """The floor: the bottom pane of the axes (at ``z`` m, its grid at the tick positions) tinted,
    and the shadow of the triangles ``tris`` (M, 3, 3) m cast straight down onto it (None: none)."""
    ax.zaxis.set_pane_color((0.925, 0.933, 0.945, 1.0))
    if tris is None or not len(tris):
        return
    flat = shadow_triangles(tris, z)
    if len(flat):
        shadow = Poly3DCollection(
            flat, facecolors=SHADOW_COLOR, edgecolors=SHADOW_COLOR, linewidths=0.3, zorder=0.6
        )
        shadow.set_gid("armlab-shadow")
        ax.add_collection3d(shadow)
