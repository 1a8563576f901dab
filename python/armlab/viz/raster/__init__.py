"""The PNG figures of the command line, drawn without matplotlib: Python lays each figure out (panels,
ticks, labels, the 3D view of the arm) and the compiled canvas of the core (``armlab._core.Canvas``)
rasterises it, anti-aliased, in a few tens of milliseconds. ``armlab simulate --plot``, ``armlab
scenario --plot`` and ``armlab demo`` write their PNG files this way; the functions of
:mod:`armlab.viz.time` draw the same figures with matplotlib (for notebooks, SVG and PDF, and for
changing them), and :mod:`armlab.viz.raster` reads the same palette and shading
(:mod:`armlab.viz.look`).

The modules: :mod:`~armlab.viz.raster.canvas` (the canvas, its font and units),
:mod:`~armlab.viz.raster.panels` (2D panels: limits, ticks, frames, legends),
:mod:`~armlab.viz.raster.time` (the joint responses and the trajectory grid) and
:mod:`~armlab.viz.raster.tool_path` (the tool path over the arm in 3D).
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any

__all__ = ["RUN_FIGURES", "draw_run_figure"]

#: The figures of a run, in the order the command line writes them: for each, the module of
#: :mod:`armlab.viz.raster` and its function drawing the PNG, and the function of
#: :mod:`armlab.viz` drawing the same figure with matplotlib (for SVG and for changing it).
RUN_FIGURES = {
    "responses": ("time", "draw_joint_responses", "plot_joint_responses"),
    "trajectory": ("time", "draw_trajectory", "plot_trajectory"),
    "tool_path": ("tool_path", "draw_tool_path", "plot_tool_path"),
}


def draw_run_figure(which: str, traj: Any, path: Path | str, **options: Any) -> Path:
    """Draws the figure ``which`` of :data:`RUN_FIGURES` of the trajectory ``traj`` as a PNG file
    at ``path`` (``options``: those of its drawing function, such as ``title``); returns the path."""
    module, function, _ = RUN_FIGURES[which]
    draw = getattr(importlib.import_module(f"armlab.viz.raster.{module}"), function)
    return draw(traj, path, **options)
