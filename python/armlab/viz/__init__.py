"""Pictures (the ``plot`` extra: matplotlib): drawings of the robot, time and workspace figures, and
animations. This package is the public face of the figures; callers use ``from armlab import viz``
and ``viz.draw_robot(...)``, not the modules inside it.

>>> import armlab
>>> from armlab import viz
>>> fig = viz.draw_robot(armlab.load("prrr"), [0.3, 0.5, -0.4, 0.2])   # doctest: +SKIP
"""

from armlab.viz.animation import SUFFIXES, animate, frame_times, overlay_lines
from armlab.viz.mesh import RobotMesh, robot_mesh
from armlab.viz.robot import describe_q, draw_robot, draw_robot_side, plot_frames, save_robot_figure
from armlab.viz.style import BASE_COLOR, PALETTE, save_figure, shade
from armlab.viz.time import plot_joint_responses, plot_tool_path, plot_trajectory
from armlab.viz.workspace import plot_manipulability_map, plot_workspace

__all__ = [
    "BASE_COLOR",
    "PALETTE",
    "SUFFIXES",
    "RobotMesh",
    "animate",
    "describe_q",
    "draw_robot",
    "draw_robot_side",
    "frame_times",
    "overlay_lines",
    "plot_frames",
    "plot_joint_responses",
    "plot_manipulability_map",
    "plot_tool_path",
    "plot_trajectory",
    "plot_workspace",
    "robot_mesh",
    "save_figure",
    "save_robot_figure",
    "shade",
]
