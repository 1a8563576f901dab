"""The figures' names at their former place, for callers not yet on ``from armlab import viz``: the
figures live in :mod:`armlab.viz.robot`, :mod:`armlab.viz.time`, :mod:`armlab.viz.workspace`,
:mod:`armlab.viz.mesh` and :mod:`armlab.viz.style`. This module goes once nothing imports it."""

from armlab.viz.mesh import RobotMesh, robot_mesh
from armlab.viz.robot import describe_q, draw_robot, draw_robot_side, plot_frames, save_robot_figure
from armlab.viz.style import BASE_COLOR, PALETTE, save_figure, shade
from armlab.viz.time import plot_joint_responses, plot_tool_path, plot_trajectory
from armlab.viz.workspace import plot_manipulability_map, plot_workspace

__all__ = [
    "BASE_COLOR",
    "PALETTE",
    "RobotMesh",
    "describe_q",
    "draw_robot",
    "draw_robot_side",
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
