"""Cartesian straight lines through IK, and the pick-and-place scenario of the PRRR arm."""

from __future__ import annotations

import numpy as np
import pytest

import armlab
from armlab.sim import scenarios


def test_cartesian_line_keeps_the_tool_on_the_segment():
    robot = armlab.load("prrr")
    q0 = robot.pose("home")
    a = robot.fk(q0)[:3, 3]
    b = a + np.array([0.1, 0.2, 0.1])
    ref = scenarios.cartesian_line(robot, a, b, q0, duration=1.0, samples=50)
    p = robot.fk(ref.q)[:, :3, 3]
    # every sample lies on the segment (distance to the line) and the ends are the segment's ends
    d = b - a
    along = (p - a) @ d / (d @ d)
    off = np.linalg.norm((p - a) - np.outer(along, d), axis=1)
    assert off.max() < 1e-8
    np.testing.assert_allclose(p[[0, -1]], [a, b], atol=1e-8)
    assert np.all(np.diff(along) >= -1e-12)  # monotone along the segment
    assert np.all(np.abs(np.diff(ref.q, axis=0)).max(axis=0) < 0.1)  # a continuous joint path
    with pytest.raises(armlab.NumericalError, match="out of reach"):
        scenarios.cartesian_line(robot, a, a + np.array([5.0, 0, 0]), q0, samples=5)


def test_pick_and_place_reaches_each_point_and_carries_the_payload():
    robot = armlab.load("prrr")
    pick, place = np.array([0.75, 0.25, -0.85]), np.array([-0.15, 0.75, -0.85])
    run = scenarios.pick_and_place(robot, pick, place, payload_mass=2.0)
    names = [p.name for p in run.phases]
    assert names == [
        "approach",
        "descend",
        "grasp",
        "lift",
        "transfer",
        "place",
        "release",
        "retreat",
    ]
    tr = run.trajectory
    assert np.all(np.diff(tr.t) > 0) and np.isfinite(tr.q).all()
    by = {p.name: p for p in run.phases}
    at = lambda t: tr.tool_position[np.searchsorted(tr.t, t) - 1]  # noqa: E731
    np.testing.assert_allclose(at(by["grasp"].t1), pick, atol=1e-3)
    np.testing.assert_allclose(at(by["release"].t1), place, atol=1e-3)
    assert run.tool_error.max() < 1e-4  # measured 9e-6 m
    assert [p.carrying for p in run.phases] == [False, False, False, True, True, True, True, False]
    # within the design's effort limits, and carrying 2 kg costs d1 about 2 kg * g more while holding
    assert np.all(np.abs(tr.tau) <= robot.effort_limits + 1e-9)
    hold_empty = tr.tau[np.searchsorted(tr.t, by["grasp"].t1) - 1, 0]
    hold_full = tr.tau[np.searchsorted(tr.t, by["release"].t1) - 1, 0]
    assert hold_full - hold_empty == pytest.approx(2.0 * 9.81, rel=0.05)


@pytest.mark.slow
def test_scenario_command(tmp_path):
    from typer.testing import CliRunner

    from armlab.cli import app

    r = CliRunner().invoke(
        app, ["scenario", "pick-and-place", "prrr", "--plot", "--out", str(tmp_path)]
    )
    assert r.exit_code == 0, r.output
    assert "transfer" in r.output and "held" in r.output
    assert (tmp_path / "prrr_pick_and_place_tool_path.png").exists()
    assert CliRunner().invoke(app, ["scenario", "juggle"]).exit_code == 2
