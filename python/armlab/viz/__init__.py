"""Pictures (the ``plot`` extra: matplotlib): drawings of the robot, time and workspace figures, the
figures of studies, and animations. This package is the public face of the figures; callers use
``from armlab import viz`` and ``viz.draw_robot(...)``, not the modules inside it.

The modules, by concern: :mod:`~armlab.viz.robot` (the arm in 3D, its frames, a side view, saved
pictures), :mod:`~armlab.viz.mesh` (the robot's triangles and stick figures, numbers only),
:mod:`~armlab.viz.faces` (cutting and sorting faces for a painter's order, numbers only),
:mod:`~armlab.viz.sorted_mesh` (matplotlib's collection drawing them in that order),
:mod:`~armlab.viz.look` (palette, names and shading, no plotting library needed),
:mod:`~armlab.viz.style` (the 3D axes, panel margins, saving), :mod:`~armlab.viz.workspace`,
:mod:`~armlab.viz.time` (figures over time of a trajectory), :mod:`~armlab.viz.study` (sweeps and
tuning) and :mod:`~armlab.viz.animation`.

Each module loads on the first use of one of its names (``viz.plot_trajectory`` does not load the
animations or the studies), so that a command drawing a few figures pays only for those.

>>> import armlab
>>> from armlab import viz
>>> fig = viz.draw_robot(armlab.load("prrr"), [0.3, 0.5, -0.4, 0.2])   # doctest: +SKIP
"""

# ruff: noqa: E402  (the check of the extra comes before the imports that need it)
from __future__ import annotations

import importlib
import importlib.util
from typing import TYPE_CHECKING, Any

from armlab._extras import message
from armlab.errors import MissingExtraError


def _installed(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):
        return False


# one line naming the extra instead of a traceback; matplotlib itself is imported by the modules
# that draw with it (the raster figures of armlab.viz.raster read only its font)
if not _installed("matplotlib"):
    raise MissingExtraError(message("plotting", "plot"))

if TYPE_CHECKING:
    from armlab.viz.animation import SUFFIXES, animate, frame_times, overlay_lines
    from armlab.viz.mesh import RobotMesh, robot_mesh
    from armlab.viz.robot import (
        describe_q,
        draw_robot,
        draw_robot_side,
        plot_frames,
        save_robot_figure,
    )
    from armlab.viz.study import plot_sweep, plot_tuning
    from armlab.viz.style import BASE_COLOR, PALETTE, display_name, save_figure, shade
    from armlab.viz.time import plot_joint_responses, plot_tool_path, plot_trajectory
    from armlab.viz.workspace import plot_manipulability_map, plot_workspace

#: The module of each public name, loaded on the name's first use.
_MODULE_OF = {
    "SUFFIXES": "animation",
    "animate": "animation",
    "frame_times": "animation",
    "overlay_lines": "animation",
    "RobotMesh": "mesh",
    "robot_mesh": "mesh",
    "describe_q": "robot",
    "draw_robot": "robot",
    "draw_robot_side": "robot",
    "plot_frames": "robot",
    "save_robot_figure": "robot",
    "plot_sweep": "study",
    "plot_tuning": "study",
    "BASE_COLOR": "style",
    "PALETTE": "style",
    "display_name": "style",
    "save_figure": "style",
    "shade": "style",
    "plot_joint_responses": "time",
    "plot_tool_path": "time",
    "plot_trajectory": "time",
    "plot_manipulability_map": "workspace",
    "plot_workspace": "workspace",
}

#: The modules of the package (``viz.time`` and the like load on first use too).
_MODULES = (
    "animation",
    "faces",
    "look",
    "mesh",
    "robot",
    "sorted_mesh",
    "study",
    "style",
    "time",
    "workspace",
)

__all__ = [
    "BASE_COLOR",
    "PALETTE",
    "SUFFIXES",
    "RobotMesh",
    "animate",
    "describe_q",
    "display_name",
    "draw_robot",
    "draw_robot_side",
    "frame_times",
    "overlay_lines",
    "plot_frames",
    "plot_joint_responses",
    "plot_manipulability_map",
    "plot_sweep",
    "plot_tool_path",
    "plot_trajectory",
    "plot_tuning",
    "plot_workspace",
    "robot_mesh",
    "save_figure",
    "save_robot_figure",
    "shade",
]


def __getattr__(name: str) -> Any:
    """A public name, from its module (imported on first use, then kept in this package)."""
    if name in _MODULES:
        return importlib.import_module(f"armlab.viz.{name}")
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f"module 'armlab.viz' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"armlab.viz.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """The module's names, the public ones not loaded yet included."""
    return sorted(set(globals()) | set(_MODULE_OF) | set(_MODULES))
