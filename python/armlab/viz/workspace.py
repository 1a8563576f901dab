"""Workspace figures: the sampled reachable workspace as a 3D point cloud beside plane sections
with their outlines, and the manipulability map over a plane with the near-singular samples marked.

The samples, sections and maps come from :mod:`armlab.workspace`; this module draws them. Lengths are
metres (the world frame unless the samples are in frame 0); the manipulability w is Yoshikawa's
measure of the chosen Jacobian rows.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import matplotlib
import numpy as np
from matplotlib import colors as mcolors
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from armlab import _arrays
from armlab import workspace as _ws
from armlab.errors import ArgumentError
from armlab.viz.robot import draw_robot, draw_robot_side
from armlab.viz.style import save_figure, style_3d, update_bounds

__all__ = ["plot_workspace", "plot_manipulability_map"]


# ----------------------------------------------------------------------------------------------------
# shared pieces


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


def _pose_name(robot: Any, q: np.ndarray) -> str:
    for name, v in robot.poses.items():
        if np.array_equal(v, q):
            return f"pose {name!r}"
    return "q = [" + ", ".join(f"{x:.3g}" for x in q) + "]"


# ----------------------------------------------------------------------------------------------------
# the workspace


def _manipulability(robot: Any, q: np.ndarray) -> np.ndarray:
    """(N,) Yoshikawa's w of the tool point's velocity rows at the configurations q (N, n)."""
    if not len(q):
        return np.zeros(0)
    return np.atleast_1d(robot.manipulability(q, "trans"))


def _colour_values(robot: Any, color_by: str) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """The values that colour the points, from their positions (N, 3) m and joints (N, n)."""
    if color_by == "height":
        return lambda p, q: p[:, 2]
    return lambda p, q: _manipulability(robot, q)


def _sections(
    robot: Any,
    p: np.ndarray,
    o0: np.ndarray,
    sections: Sequence[tuple[str, float]] | None,
    thickness: float,
    count: int,
    seed: int | None,
    world: bool,
) -> list[_ws.Section]:
    """The sections to show: the ``(plane, offset)`` pairs, by default the x-z plane through frame 0
    (origin ``o0`` (3,) m) and the widest horizontal section of the tool points ``p`` (N, 3) m."""
    if sections is None:
        span = float(np.max(p.max(axis=0) - p.min(axis=0))) if len(p) else 1.0
        sections = [("xz", float(o0[1])), ("xy", _widest_height(p, thickness, span / 40.0))]
    return [
        _ws.workspace_section(
            robot,
            plane,
            offset=off,
            thickness=thickness,
            count=count,
            seed=None if seed is None else seed + 1 + k,
            world=world,
        )
        for k, (plane, off) in enumerate(sections)
    ]


def _cloud_subset(
    p: np.ndarray, cut_y: float | None, max_points: int, rng: np.random.Generator
) -> np.ndarray:
    """Indices of the tool points ``p`` (N, 3) m to draw: those with y at least ``cut_y`` (m; None
    for all), a random subset of at most ``max_points``."""
    shown = np.flatnonzero(p[:, 1] >= cut_y) if cut_y is not None else np.arange(len(p))
    if len(shown) > max_points:
        shown = rng.choice(shown, max_points, replace=False)
    return shown


def _common_norm(values: list[np.ndarray]) -> mcolors.Normalize | None:
    """One colour scale over every panel's values (None when there are none)."""
    allv = np.concatenate(values)
    return mcolors.Normalize(float(allv.min()), float(allv.max())) if len(allv) else None


def _workspace_figure(rows: int) -> tuple[Figure, Any]:
    """The figure and its grid: the 3D cloud on the left, a section a row, the colour bar."""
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
    return fig, gs


def _cloud_panel(
    ax3: Any,
    robot: Any,
    p: np.ndarray,
    shown: np.ndarray,
    values: np.ndarray,
    norm: Any,
    cmap: str,
    q_context: np.ndarray | None,
    world: bool,
    cut_y: float | None,
) -> None:
    """The tool points ``p[shown]`` in 3D, coloured by ``values``, over the arm at ``q_context``;
    ``cut_y`` (m): the cloud shows only its far half, y at least that."""
    if q_context is not None:
        draw_robot(robot, q_context, ax3, world=world, legend=False, shadow=False, segments=24)
    ax3.computed_zorder = False
    ax3.scatter(
        p[shown, 0],
        p[shown, 1],
        p[shown, 2],
        c=values,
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
        update_bounds(ax3, p.min(axis=0), p.max(axis=0), 0.0 if world else None, zoom=1.12)
    style_3d(ax3)
    ax3.view_init(elev=20, azim=-62)
    cut = f", far half (y ≥ {cut_y:.2f} m)" if cut_y is not None else ""
    ax3.set_title(
        f"{robot.name}: reachable tool points{cut}\n"
        f"{len(p):,} joint samples uniform within the limits, {len(shown):,} drawn",
        fontsize=10,
        y=0.97,
    )


def _section_title(s: _ws.Section) -> str:
    """What a section panel shows, e.g. "section y = 0.00 m (±25 mm): 1,500 points and outline"."""
    what = {
        "xz": f"section y = {s.offset:.2f} m",
        "yz": f"section x = {s.offset:.2f} m",
        "xy": f"section z = {s.offset:.2f} m",
        "rz": "all samples over (radius, height)",
    }[s.plane]
    if s.plane != "rz":
        what += f" (±{s.thickness / 2 * 1000:.0f} mm)"
    return f"{what}: {len(s.uv):,} points and outline"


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
    secs = _sections(robot, p, o0, sections, thickness, section_count, seed, world)
    colour_values = _colour_values(robot, color_by)
    shown = _cloud_subset(p, float(o0[1]) if cutaway else None, max_points, rng)
    cloud_vals = colour_values(p[shown], samples.q[shown])
    sec_vals = [colour_values(s.positions, s.q) for s in secs]
    norm = _common_norm([cloud_vals, *sec_vals])

    fig, gs = _workspace_figure(max(len(secs), 1))
    ax3 = fig.add_subplot(gs[:, 0], projection="3d")
    cut_y = float(o0[1]) if cutaway else None
    _cloud_panel(ax3, robot, p, shown, cloud_vals, norm, cmap, q_context, world, cut_y)
    for k, s in enumerate(secs):
        ax = fig.add_subplot(gs[k, 1])
        ax.set_anchor("E")
        title = _section_title(s)
        _section_panel(ax, robot, s, sec_vals[k], norm, cmap, q_context, title, max_points, rng)
    cb = fig.colorbar(
        matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap), cax=fig.add_subplot(gs[:, 2])
    )
    cb.set_label("height z (m)" if color_by == "height" else "manipulability w (tool-point rows)")
    if path is not None:
        save_figure(fig, path, dpi=dpi)
    return fig


# ----------------------------------------------------------------------------------------------------
# the manipulability map


def _map_figure(s: _ws.Section) -> tuple[Figure, Any, tuple[float, float, float, float]]:
    """The map's figure, sized to the section's extent, its axes and the extent (u0, u1, v0, v1) m
    (from the floor up for a vertical plane)."""
    u0, u1, v0, v1 = s.extent
    if s.plane != "xy":
        v0 = min(v0, 0.0)
    aspect = (u1 - u0) / max(v1 - v0, 1e-9)
    fig = Figure(figsize=(min(max(2.4 + 6.2 * aspect, 6.0), 14.0), 8.0))
    ax = fig.add_subplot()
    fig.subplots_adjust(bottom=0.16, top=0.9)
    return fig, ax, (u0, u1, v0, v1)


def _singular_uv(
    robot: Any, mmap: _ws.ManipulabilityMap, singular: Any, threshold: float, world: bool
) -> tuple[np.ndarray, float]:
    """The plane coordinates (K, 2) m of the near-singular samples to mark, and their bound on
    sigma_min: the map's own samples under ``threshold`` (``singular=True``), or those of a
    :class:`armlab.workspace.SingularSamples` within the section's slab."""
    s = mmap.section
    if singular is True:
        return s.uv[mmap.sigma_min < threshold], threshold
    uv, dist = _ws.plane_coordinates(
        singular.positions, s.plane, offset=s.offset, robot=robot, world=world
    )
    keep = np.abs(dist) <= s.thickness / 2.0 if s.plane != "rz" else np.ones(len(uv), bool)
    return uv[keep], singular.threshold


def _mark_singular(ax: Any, uv: np.ndarray, threshold: float) -> Line2D:
    """Crosses at (a subset of at most 1,500 of) the near-singular samples ``uv`` (K, 2) m; returns
    their legend entry."""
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
    return Line2D(
        [],
        [],
        marker="x",
        linestyle="none",
        color="#19d3f3",
        markersize=6,
        label=f"near-singular samples, σ_min < {threshold:g}: {len(uv):,}"
        + (f" ({len(shown):,} drawn)" if len(shown) < len(uv) else ""),
    )


def _map_title(robot: Any, s: _ws.Section) -> str:
    """The title: where the map lies and what a cell shows."""
    cell_mm = (s.u_edges[1] - s.u_edges[0]) * 1000.0
    where = (
        "over (radius, height)"
        if s.plane == "rz"
        else f"in the {s.plane} slab at {s.offset:.2f} m (±{s.thickness / 2 * 1000:.0f} mm)"
    )
    return (
        f"{robot.name}: manipulability {where}\n"
        f"per {cell_mm:.0f} mm cell: the max of w over its samples ({len(s.q):,} in all)"
    )


def _style_map_axes(ax: Any, s: _ws.Section, extent: tuple[float, float, float, float]) -> None:
    """The floor line, equal scaling over the extent (m), the axis labels and a light grid."""
    u0, u1, v0, v1 = extent
    if s.plane != "xy":
        ax.axhline(0.0, color="#888888", linewidth=1.0, zorder=0.5)
    ax.set_aspect("equal")
    ax.set_xlim(u0, u1)
    ax.set_ylim(v0, v1)
    ax.set_xlabel(s.labels[0])
    ax.set_ylabel(s.labels[1])
    ax.set_facecolor("#f4f5f7")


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
        map_options = {"offset": offset, "thickness": thickness, "cell": cell, "axes": axes}
        mmap = _ws.manipulability_map(robot, plane, count=count, seed=seed, **map_options)
    s = mmap.section
    world = s.frame == "world"
    fig, ax, extent = _map_figure(s)
    vals = np.ma.masked_invalid(mmap.values.T)
    mesh = ax.pcolormesh(s.u_edges, s.v_edges, vals, cmap=cmap, shading="flat", zorder=1)
    mesh.set_rasterized(True)
    _outline(ax, s, colors="#333333", linewidths=1.0)
    q_context = _context_q(robot, q)
    if q_context is not None:
        draw_robot_side(robot, q_context, ax, plane=s.plane, alpha=0.55, world=world, zorder=3)
    handles = []
    if singular is not False:
        handles.append(_mark_singular(ax, *_singular_uv(robot, mmap, singular, threshold, world)))
    handles.append(Line2D([], [], color="#333333", linewidth=1.0, label="reachable region"))
    if q_context is not None:
        handles.append(
            Patch(facecolor="#9aa0a8", alpha=0.5, label=f"arm at {_pose_name(robot, q_context)}")
        )
    _style_map_axes(ax, s, extent)
    ax.set_title(_map_title(robot, s), fontsize=10)
    rows = {"trans": "tool-point velocity rows", "rot": "angular rows", "all": "all six rows"}
    cb = fig.colorbar(mesh, ax=ax, shrink=0.85, pad=0.03)
    cb.set_label(f"max w = Π σ_i(J), {rows.get(mmap.axes, mmap.axes)}")
    fig.legend(handles=handles, loc="lower center", ncol=1, fontsize=8.5, frameon=False)
    ax.grid(True, color="#e3e5e8", linewidth=0.6, zorder=0)
    ax.set_axisbelow(True)
    if path is not None:
        save_figure(fig, path, dpi=dpi)
    return fig
