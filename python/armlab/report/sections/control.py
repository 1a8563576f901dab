"""PD control in joint space: the gains, the step experiment, its figures and metrics."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from armlab.report.format import esc, fixed, greek, q_text, sig, td
from armlab.report.html import Page
from armlab.report.sections import control_runs

__all__ = ["overshoots", "write"]


def _gains_table(ctx: dict[str, Any], page: Page) -> str:
    """The report's PD gains, the damping ratios they give and the effort limits."""
    robot = ctx["robot"]
    kp, kd = robot.gains["pd"]["kp"], robot.gains["pd"]["kd"]
    zeta = ctx["zeta"]
    rows = []
    for i, name in enumerate(robot.joint_names):
        lin = robot.joint_types[i] == "prismatic"
        rows.append(
            f'<tr data-joint="{esc(name)}"><td>{greek(name)}</td><td>{robot.joint_types[i]}</td>'
            + td(kp[i], sig(kp[i], 6), "kp")
            + td(kd[i], sig(kd[i], 6), "kd")
            + f"<td>{'N/m, N s/m' if lin else 'N m/rad, N m s/rad'}</td>"
            + td(zeta[0][i], fixed(zeta[0][i], 3), "zeta_min")
            + td(zeta[1][i], fixed(zeta[1][i], 3), "zeta_max")
            + td(robot.effort_limits[i], sig(robot.effort_limits[i], 4), "effort_limit")
            + "</tr>"
        )
    return (
        "<p>The report's joint-space PD law, τ<sub>i</sub> = K<sub>p,i</sub>(q<sub>d,i</sub> − "
        "q<sub>i</sub>) + K<sub>d,i</sub>(q̇<sub>d,i</sub> − q̇<sub>i</sub>), with its gains "
        "(<code>armlab.PD.from_robot</code>), without gravity compensation. armlab runs the whole "
        "closed loop in its core (<code>armlab.simulate</code>: the controller at the physics rate with "
        "a zero-order hold, the articulated-body forward dynamics, RK4).</p>\n"
        + page.table(
            "gains",
            "The report's PD gains, the damping ratio each gives (ζ = K<sub>d</sub> / (2 √(K<sub>p</sub> "
            "M<sub>ii</sub>)), decoupled estimate, <code>armlab.damping_ratios</code>) over "
            f"{ctx['zeta_samples']} configurations within the limits, and the design's effort limits.",
            [
                "joint",
                "type",
                "K<sub>p</sub>",
                "K<sub>d</sub>",
                "units",
                "ζ min",
                "ζ max",
                "effort limit",
            ],
            rows,
        )
    )


def _experiment(robot: Any, e: dict[str, Any]) -> str:
    """The step experiment: start, steps (m, deg), timing, and the two runs."""
    step = e["goal"] - e["q0"]
    return (
        "<p>The experiment (<code>robot.step_experiment()</code>; the report gives no step sizes): "
        f"from {q_text(robot, e['q0'], 3)}, steps of "
        + ", ".join(
            f"{fixed(s, 3, sign=True)} m"
            if jt == "prismatic"
            else f"{fixed(math.degrees(s), 1, sign=True)}°"
            for s, jt in zip(step, robot.joint_types)
        )
        + f" at t = {sig(e['t_step'])} s, {sig(e['duration'])} s at {sig(1 / e['dt'])} Hz. It is run "
        "twice: with the design's effort limits (each actuator saturates at about twice its worst "
        "static load) and without them, as the report's Simscape model without actuator limits "
        "behaves.</p>\n"
    )


def overshoots(m: Any) -> str:
    """The finite overshoots (%) of step metrics ``m``, joint by joint."""
    return ", ".join(
        f"{greek(n)} {fixed(v, 1)} %"
        for n, v in zip(m.joint_names, m.overshoot_percent)
        if np.isfinite(v)
    )


def _conclusion(ctx: dict[str, Any]) -> str:
    """The report's conclusion about the controller against what the runs show."""
    over = overshoots(ctx["metrics_unlimited"])
    return (
        "<p>The report concludes that the controller “tracked the desired joint positions accurately "
        "with minimal overshoot and acceptable settling time”. On this design, without effort limits, "
        f"the overshoots are {over}: the light damping of d<sub>1</sub> and θ<sub>2</sub> shows, "
        "θ<sub>3</sub> (ζ ≫ 1) creeps toward its goal over seconds, and without gravity compensation "
        "every joint that carries a load keeps the steady-state error g/K<sub>p</sub>.</p>\n"
    )


def write(ctx: dict[str, Any], page: Page) -> str:
    """The control section: gains, the experiment, its runs and what they show."""
    robot = ctx["robot"]
    return (
        _gains_table(ctx, page)
        + _experiment(robot, ctx["experiment"])
        + control_runs.write(ctx, page)
        + _conclusion(ctx)
    )
