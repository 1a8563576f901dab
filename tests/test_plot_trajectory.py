"""Time plots of simulated trajectories: produced, saved, not blank, and showing the data."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

import armlab
from armlab import viz


@pytest.fixture(scope="module")
def traj():
    robot = armlab.load("prrr")
    e = robot.step_experiment()
    return armlab.simulate(
        robot,
        armlab.PD.from_robot(robot),
        armlab.Step(e["goal"], t=e["t_step"]),
        q0=e["q0"],
        duration=1.0,
    )


def pixels(fig) -> np.ndarray:
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3]


@pytest.mark.parametrize("fn", [viz.plot_joint_responses, viz.plot_trajectory, viz.plot_tool_path])
def test_trajectory_figures_are_saved_and_not_blank(fn, traj, tmp_path):
    paths = [tmp_path / "fig.png", tmp_path / "fig.svg"]
    fig = fn(traj, paths)
    for p in paths:
        assert p.exists() and p.stat().st_size > 5000
    img = pixels(fig)
    assert img.std() > 10  # far from a uniform canvas
    assert (img.reshape(-1, 3) != img.reshape(-1, 3)[0]).any(axis=1).mean() > 0.05


def test_joint_responses_plot_the_data_in_display_units(traj):
    fig = viz.plot_joint_responses(traj)
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert len(axes) == 4
    for i, ax in enumerate(axes):
        line = [ln for ln in ax.get_lines() if ln.get_label() == traj.robot.joint_names[i]][0]
        scale = 1.0 if traj.robot.joint_types[i] == "prismatic" else 180 / np.pi
        np.testing.assert_allclose(line.get_ydata(), traj.q[:, i] * scale)
        assert ("(m)" in ax.get_ylabel()) == (i == 0) and ("deg" in ax.get_ylabel()) == (i > 0)


def test_effort_panels_mark_the_limits(traj):
    fig = viz.plot_trajectory(traj, quantities=("tau",))
    ax = fig.axes[3]
    levels = sorted(ln.get_ydata()[0] for ln in ax.get_lines()[1:])
    assert levels == [-traj.robot.effort_limits[3], traj.robot.effort_limits[3]]
    with pytest.raises(armlab.ArgumentError, match="quantity"):
        viz.plot_trajectory(traj, quantities=("jerk",))
