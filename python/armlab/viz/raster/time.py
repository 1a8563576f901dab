"""The figures over time of a trajectory as PNG files, drawn without matplotlib: each joint's
position against its reference (:func:`draw_joint_responses`) and the grid of positions,
velocities, efforts and errors (:func:`draw_trajectory`). The same figures as
:func:`armlab.viz.plot_joint_responses` and :func:`armlab.viz.plot_trajectory` (same sizes, panels,
colours, units, ticks and labels), for the files of the command line.

``traj``: an :class:`armlab.Trajectory` (or anything with its ``robot``, ``t`` (N,) s, ``q``, ``qd``,
``qdd``, ``tau``, ``q_ref``, ``qd_ref`` (N, n) SI and ``error``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from armlab.errors import ArgumentError
from armlab.viz.look import PALETTE
from armlab.viz.raster.canvas import DPI, Picture
from armlab.viz.raster.panels import (
    Panel,
    draw_frame,
    draw_grid,
    draw_items,
    draw_labels,
    draw_legend,
    grid_of_panels,
)
from armlab.viz.series import TITLES, joint_scale, thin

__all__ = ["draw_joint_responses", "draw_trajectory", "response_panels", "trajectory_panels"]


def _checked(traj: Any, names: Sequence[str]) -> None:
    """Raises ArgumentError when an array the figure shows holds NaN or infinity."""
    for name in names:
        a = np.asarray(getattr(traj, name), dtype=float)
        if not np.isfinite(a).all():
            raise ArgumentError(
                f"trajectory.{name}: expected finite values to draw, got NaN or infinity at "
                f"sample {int(np.argwhere(~np.isfinite(a))[0][0])}"
            )


def _suptitle(pic: Picture, text: str) -> None:
    """The figure's title, 12 pt, centred at the top (matplotlib's ``suptitle``: y = 0.98)."""
    pic.text(text, pic.width_px / 2, 0.02 * pic.height_px, 12.0, ha=0.5, va="top")


def _response_size(n: int) -> tuple[float, float, int, int]:
    """Width and height (in) and rows and columns of the joint responses of n joints."""
    cols = 2 if n > 1 else 1
    rows = math.ceil(n / cols)
    return 6.0 * cols, 2.8 * rows + 0.6, rows, cols


def response_panels(traj: Any, *, band: float = 0.02) -> list[Panel]:
    """The panels of :func:`draw_joint_responses`, one per joint, with their data, limits and ticks
    (pixel boxes on the figure)."""
    robot, t, n = traj.robot, np.asarray(traj.t, float), traj.n
    w, h, rows, cols = _response_size(n)
    grid = grid_of_panels(w * DPI, h * DPI, rows, cols, hspace=0.45, wspace=0.25)
    out = []
    for i in range(n):
        p = grid[i // cols][i % cols]
        s, _ = joint_scale(robot, i, "q")
        color = PALETTE[(i + 1) % len(PALETTE)]
        p.line(
            *thin(t, traj.q_ref[:, i] * s), color="0.35", width=1.2, style="--", label="reference"
        )
        p.line(*thin(t, traj.q[:, i] * s), color=color, width=1.8, label=robot.joint_names[i])
        final, start = traj.q_ref[-1, i], traj.q[0, i]
        if final != start:
            d = band * abs(final - start) * s
            p.hspan(final * s - d, final * s + d, color, 0.12, label=f"±{band:.0%} band")
        p.finish(xbins=5, ybins=5)
        out.append(p)
    return out


def draw_joint_responses(
    traj: Any, path: Path | str, *, title: str | None = None, band: float = 0.02
) -> Path:
    """Each joint's position against its reference over time, one panel per joint titled by its
    name, with the settling band of ``band`` (fraction of the step) around the final reference;
    revolute joints in degrees, prismatic in metres. Written as a PNG file at ``path``; returns it."""
    _checked(traj, ("t", "q", "q_ref"))
    robot = traj.robot
    w, h, _, _ = _response_size(traj.n)
    pic = Picture(w, h)
    for i, p in enumerate(response_panels(traj, band=band)):
        name = robot.joint_names[i]
        _, unit = joint_scale(robot, i, "q")
        draw_grid(pic, p)
        draw_items(pic, p)
        draw_frame(pic, p)
        draw_labels(pic, p, xlabel="t (s)", ylabel=f"{name} ({unit})",
                    title=f"{name} ({robot.joint_types[i]} joint {i + 1})", title_loc="left")  # fmt: skip
        draw_legend(pic, p)
    _suptitle(pic, title or f"{robot.name}: joint positions and references")
    return pic.save(path)


def trajectory_panels(
    traj: Any, quantities: Sequence[str] = ("q", "qd", "tau", "error")
) -> list[list[Panel]]:
    """The panels of :func:`draw_trajectory`, a row per quantity and a column per joint, with their
    data, limits and ticks (pixel boxes on the figure); the time axis is shared."""
    robot, n = traj.robot, traj.n
    for qty in quantities:
        joint_scale(robot, 0, qty)  # rejects unknown quantities before drawing
    t = np.asarray(traj.t, float)
    grid = grid_of_panels(3.4 * n * DPI, (2.3 * len(quantities) + 0.6) * DPI, len(quantities), n,
                          wspace=0.45, hspace=0.15)  # fmt: skip
    xlim = None
    for r, qty in enumerate(quantities):
        data = traj.error if qty == "error" else getattr(traj, qty)
        ref = {"q": traj.q_ref, "qd": traj.qd_ref}.get(qty)
        for i in range(n):
            p = grid[r][i]
            s, _ = joint_scale(robot, i, qty)
            if ref is not None:
                p.line(*thin(t, ref[:, i] * s), color="0.35", width=1.0, style="--")
            p.line(*thin(t, data[:, i] * s), color=PALETTE[(i + 1) % len(PALETTE)], width=1.4)
            if qty == "tau" and math.isfinite(robot.effort_limits[i]):
                for sign in (-1, 1):
                    p.hline(sign * robot.effort_limits[i], color="0.6", width=0.8, style=":")
            p.finish(xbins=5, ybins=4, xlim=xlim)
            xlim = p.xlim  # every panel has the same times
    return grid


def draw_trajectory(
    traj: Any,
    path: Path | str,
    *,
    quantities: Sequence[str] = ("q", "qd", "tau", "error"),
    title: str | None = None,
) -> Path:
    """A grid of time plots, one row per quantity ("q", "qd", "qdd", "tau", "error") and one column
    per joint, references dashed where they exist and the effort limits dotted. Written as a PNG
    file at ``path``; returns it."""
    shown = {"error": ("q", "q_ref"), "q": ("q", "q_ref"), "qd": ("qd", "qd_ref")}
    for qty in quantities:
        joint_scale(traj.robot, 0, qty)  # rejects unknown quantities before anything else
    _checked(traj, ["t", *(a for q in quantities for a in shown.get(q, (q,)))])
    grid = trajectory_panels(traj, quantities)
    pic = Picture(3.4 * traj.n, 2.3 * len(quantities) + 0.6)
    last = len(quantities) - 1
    for r, qty in enumerate(quantities):
        for i in range(traj.n):
            _draw_grid_panel(pic, grid[r][i], traj.robot, r, i, qty, bottom=r == last)
    _suptitle(pic, title or f"{traj.robot.name}: simulated trajectory")
    return pic.save(path)


def _draw_grid_panel(
    pic: Picture, p: Panel, robot: Any, r: int, i: int, qty: str, *, bottom: bool
) -> None:
    """One panel of the trajectory grid: its time ticks and label only in the bottom row."""
    _, unit = joint_scale(robot, i, qty)
    draw_grid(pic, p)
    draw_items(pic, p)
    draw_frame(pic, p, xlabels=bottom)
    draw_labels(pic, p, xlabel="t (s)" if bottom else None,
                ylabel=f"{TITLES.get(qty, qty)} ({unit})", ylabel_size=8.0,
                title=robot.joint_names[i] if r == 0 else None)  # fmt: skip
