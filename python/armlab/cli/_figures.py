"""The figures of a run (``armlab simulate --plot``, ``armlab scenario --plot``, ``armlab demo``): the
joint responses, the trajectory grid and the tool path, as PNG files drawn by armlab's raster
figures (:mod:`armlab.viz.raster`, no matplotlib import: a few tenths of a second for the three)
and, with ``--svg``, SVG copies drawn by matplotlib (:mod:`armlab.viz.time`).

This module imports neither matplotlib nor numpy: ``armlab --help`` stays quick.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Any

from armlab._extras import message
from armlab.cli._common import fail
from armlab.errors import ArmlabError, MissingExtraError

__all__ = ["check_plotting", "write_figures"]


def check_plotting() -> None:
    """Ends the command with the one line naming the ``plot`` extra when matplotlib (whose font the
    figures use, and which draws the SVG copies) is not installed: called before the run is
    simulated, so that nothing is computed for figures that cannot be drawn."""
    try:
        found = importlib.util.find_spec("matplotlib") is not None
    except (ImportError, ValueError):
        found = False
    if not found:
        raise MissingExtraError(message("plotting", "plot"))


def _make_folder(out: Path) -> None:
    """Makes the folder ``out`` (and its parents), or ends the command saying why it cannot."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        fail(f"--out {out}: the folder cannot be made: {err.strerror or err}")


def write_figures(traj: Any, out: Path, stem: str, *, svg: bool = False) -> list[Path]:
    """The joint responses, the trajectory and the tool path of ``traj`` as PNG files
    ``out/<stem>_<figure>.png`` and, with ``svg``, SVG files beside them (drawn by matplotlib: an
    SVG of a long run costs several times its PNG); returns the paths written. A figure that
    cannot be drawn or written ends the command with one ``error:`` line naming it."""
    from armlab.viz.raster import RUN_FIGURES, draw_run_figure

    check_plotting()
    _make_folder(out)
    written: list[Path] = []
    for name in RUN_FIGURES:
        path = out / f"{stem}_{name}.png"
        written.append(
            _drawn(name, lambda t, p, name=name: draw_run_figure(name, t, p), traj, path)
        )
    if svg:
        from armlab import viz

        for name, (_, _, plot) in RUN_FIGURES.items():
            path = out / f"{stem}_{name}.svg"
            _drawn(name, getattr(viz, plot), traj, path)
            written.append(path)
    return written


def _drawn(name: str, draw: Any, traj: Any, path: Path) -> Path:
    """``draw(traj, path)`` for the figure ``name``; ends the command with one line when it
    fails."""
    try:
        draw(traj, path)
    except OSError as err:
        fail(f"figure {name}: {path} cannot be written: {err.strerror or err}")
    except ArmlabError as err:
        fail(f"figure {name}: {err}")
    return path
