"""Figures over time of a simulated :class:`armlab.Trajectory`: each joint's response against its
reference, grids of positions, velocities, efforts and errors, and the tool point's path in 3D.

Times are seconds; revolute joints are shown in degrees (deg/s, deg/s²), prismatic ones in metres
(m/s, m/s²), efforts in N m and N. Each function returns a :class:`~matplotlib.figure.Figure` and
saves it to ``path`` (PNG/SVG/PDF by suffix, or a list of paths) when given.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator
from mpl_toolkits.mplot3d.art3d import Line3DCollection

from armlab.viz.series import THIN_POINTS, TITLES, joint_scale, thin
from armlab.viz.style import PALETTE, grid_margins, new_3d_axes, place_axis_labels, save_figure

__all__ = ["THIN_POINTS", "plot_joint_responses", "plot_trajectory", "plot_tool_path", "thin"]


def _few_ticks(ax: Any, nbins: int = 5) -> None:
    """At most ``nbins + 1`` ticks on each axis of a 2D panel, at round steps, and only those inside
    the view: what a panel a few inches across labels legibly, without the tick objects
    matplotlib's automatic choice makes beyond the ends of the axis (drawing a grid of panels is
    mostly making and drawing ticks)."""
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(_in_view_locator(nbins))


class _InViewLocator(MaxNLocator):
    """A :class:`~matplotlib.ticker.MaxNLocator` (at most ``nbins + 1`` ticks at steps of 1, 2,
    2.5 or 5 times a power of ten) that returns only the ticks inside the view interval."""

    def __call__(self) -> Any:
        locs = np.asarray(super().__call__())
        lo, hi = sorted(self.axis.get_view_interval())
        eps = 1e-9 * (hi - lo)
        return locs[(locs >= lo - eps) & (locs <= hi + eps)]


def _in_view_locator(nbins: int) -> _InViewLocator:
    """An :class:`_InViewLocator` of at most ``nbins + 1`` ticks."""
    return _InViewLocator(nbins, steps=[1, 2, 2.5, 5, 10])


def plot_joint_responses(
    traj: Any, path: Any = None, *, title: str | None = None, band: float = 0.02
) -> Figure:
    """Each joint's position against its reference over time (what the design report shows in its
    Simulink scopes), one panel per joint titled by the model's joint name, with the settling band of ``band`` (fraction of the
    step) around the final reference. Revolute joints in degrees, prismatic in metres. Saved to
    ``path`` (PNG/SVG/PDF by suffix, or a list of paths) when given."""
    robot, t = traj.robot, traj.t
    n = traj.n
    cols = 2 if n > 1 else 1
    rows = math.ceil(n / cols)
    fig = Figure(figsize=(6.0 * cols, 2.8 * rows + 0.6))
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    grid_margins(fig, hspace=0.45, wspace=0.25)
    for i in range(n):
        ax = axes[i]
        s, unit = joint_scale(robot, i, "q")
        color = PALETTE[(i + 1) % len(PALETTE)]
        ax.plot(*thin(t, traj.q_ref[:, i] * s), color="0.35", ls="--", lw=1.2, label="reference")
        ax.plot(*thin(t, traj.q[:, i] * s), color=color, lw=1.8, label=robot.joint_names[i])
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
            f"{robot.joint_names[i]} ({robot.joint_types[i]} joint {i + 1})",
            fontsize=10,
            loc="left",
            y=1.0,  # nothing above the panel: no search for a place clear of it
        )
        ax.set_xlabel("t (s)")
        ax.set_ylabel(f"{robot.joint_names[i]} ({unit})")
        _few_ticks(ax, nbins=5)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best")
        place_axis_labels(ax)
    for ax in axes[n:]:
        ax.set_visible(False)
    fig.suptitle(title or f"{robot.name}: joint positions and references", fontsize=12)
    if path is not None:
        save_figure(fig, path)
    return fig


def _time_grid_only(ax: Any, at: np.ndarray) -> None:
    """A panel above the bottom of a column sharing its time axis: no x axis drawn (its ticks would
    repeat the bottom panel's unlabelled, and making tick objects is most of the drawing of a grid
    of panels), its vertical grid lines at the times ``at`` (s) as one collection, in the style of
    the axis grid (``ax.grid(True, alpha=0.3)``)."""
    import matplotlib as mpl
    from matplotlib.collections import LineCollection

    ax.xaxis.set_visible(False)
    rc = mpl.rcParams
    lines = LineCollection(
        [((x, 0.0), (x, 1.0)) for x in at],
        colors=rc["grid.color"],
        linewidths=rc["grid.linewidth"],
        linestyles=rc["grid.linestyle"],
        alpha=0.3,
        transform=ax.get_xaxis_transform(),  # x in seconds, y across the panel
        zorder=1.5,  # where the axis draws its grid (below the lines)
    )
    lines.set_snap(True)  # on whole pixels, as the grid lines of an axis
    lines.set_gid("armlab-time-grid")
    ax.add_collection(lines, autolim=False)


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
        joint_scale(robot, 0, qty)  # rejects unknown quantities before drawing
    fig = Figure(figsize=(3.4 * n, 2.3 * len(quantities) + 0.6))
    axes = fig.subplots(len(quantities), n, squeeze=False, sharex=True)
    grid_margins(fig, wspace=0.45, hspace=0.15)
    for r, qty in enumerate(quantities):
        data = traj.error if qty == "error" else getattr(traj, qty)
        ref = {"q": traj.q_ref, "qd": traj.qd_ref}.get(qty)
        for i in range(n):
            ax = axes[r, i]
            s, unit = joint_scale(robot, i, qty)
            color = PALETTE[(i + 1) % len(PALETTE)]
            if ref is not None:
                ax.plot(*thin(t, ref[:, i] * s), color="0.35", ls="--", lw=1.0)
            ax.plot(*thin(t, data[:, i] * s), color=color, lw=1.4)
            if qty == "tau" and math.isfinite(robot.effort_limits[i]):
                for sign in (-1, 1):
                    ax.axhline(sign * robot.effort_limits[i], color="0.6", lw=0.8, ls=":")
            _few_ticks(ax)
            ax.yaxis.set_major_locator(_in_view_locator(4))  # a panel 2.3 in tall: five at most
            ax.grid(True, alpha=0.3)
            if r == 0:
                ax.set_title(robot.joint_names[i], fontsize=10, y=1.0)
            if r == len(quantities) - 1:
                ax.set_xlabel("t (s)")
            ax.set_ylabel(f"{TITLES.get(qty, qty)} ({unit})", fontsize=8)
    # every panel's data in: the shared time axis is final
    at = axes[-1, 0].xaxis.get_majorticklocs()
    for ax in axes[:-1].ravel():
        _time_grid_only(ax, at)
    for ax in axes.ravel():
        place_axis_labels(ax)
    fig.suptitle(title or f"{robot.name}: simulated trajectory", fontsize=12)
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_tool_path(
    traj: Any, path: Any = None, *, every: int | None = None, title: str | None = None
) -> Figure:
    """The tool point's path in 3D (world frame, m), coloured by time, over the arm drawn at its
    first (faint) and last pose. ``every``: draw every k-th sample of the path (default: about
    1,500 points in all). Saved to ``path`` when given."""
    from armlab.viz.robot import draw_robot  # the arm's drawing (and its model) on first use

    robot = traj.robot
    fig, ax = new_3d_axes((7.0, 7.0))
    draw_robot(robot, traj.q[0], ax=ax, alpha=0.25, legend=False)
    draw_robot(robot, traj.q[-1], ax=ax, legend=False)
    for c in ax.collections:  # the arm's faces as pixels in SVG/PDF: the path stays a vector
        c.set_rasterized(True)
    p = (robot.base @ traj.tool_pose)[:, :3, 3]
    k = max(1, every or len(p) // 1500)
    pts = p[::k]
    seg = np.stack([pts[:-1], pts[1:]], axis=1)
    import matplotlib.cm as cm
    import matplotlib.colors as mcolors

    t0, t1 = float(traj.t[0]), float(traj.t[-1])
    norm = mcolors.Normalize(t0, t1 if t1 > t0 else t0 + 1.0)
    times = traj.t[::k][: len(seg)]
    lc = Line3DCollection(seg, colors=cm.viridis(norm(times)), linewidths=2.2)
    ax.add_collection3d(lc)
    # start and end markers drawn last, larger and outlined, above the arm (which hides the end
    # point: the tool sits on it)
    mark = dict(s=70, edgecolors="black", linewidths=1.2, depthshade=False, zorder=10)
    ax.scatter(*pts[0], color=cm.viridis(0.0), marker="o", label=f"start, t = {t0:.2f} s", **mark)
    ax.scatter(*pts[-1], color=cm.viridis(1.0), marker="X", label=f"end, t = {t1:.2f} s", **mark)
    for a in ax.collections[-2:]:
        a.set_zorder(10)
    ax.computed_zorder = False
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(_in_view_locator(5))
    sm = cm.ScalarMappable(norm=norm, cmap="viridis")
    bar = fig.colorbar(sm, ax=ax, shrink=0.6, pad=0.08, label="time (s)")
    bar.locator = _in_view_locator(5)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(title or f"{robot.name}: tool path", fontsize=12)
    if path is not None:
        save_figure(fig, path)
    return fig
