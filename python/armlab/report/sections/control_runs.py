"""The runs of the PD experiment: the step responses with and without effort limits, their
metrics, the velocities, efforts and errors, and the tool path."""

from __future__ import annotations

from typing import Any

import numpy as np

from armlab.report.format import esc, fixed, greek, sci, sig, td
from armlab.report.html import Page

__all__ = ["write"]


def _metrics_table(page: Page, ident: str, caption: str, traj: Any, m: Any, robot: Any) -> str:
    """The step metrics of one run, per joint, with the spring error g(q_end)/Kp (m, rad)."""
    rows = []
    g_end = robot.gravity(traj.q[-1])
    kp = robot.gains["pd"]["kp"]
    for i, name in enumerate(m.joint_names):
        lin = m.joint_types[i] == "prismatic"
        u = "m" if lin else "rad"
        e = "N" if lin else "N m"
        over = m.overshoot_percent[i]
        cells = [
            f'<tr data-joint="{esc(name)}"><td>{greek(name)}</td>',
            td(m.step[i], f"{fixed(m.step[i], 4, sign=True)} {u}", "step"),
            td(
                m.rise_time[i],
                "n/a" if np.isnan(m.rise_time[i]) else f"{fixed(m.rise_time[i], 4)} s",
                "rise_time",
            ),
            td(over, "n/a" if np.isnan(over) else f"{fixed(over, 2)} %", "overshoot_percent"),
            td(
                m.settling_time[i],
                "never" if np.isinf(m.settling_time[i]) else f"{fixed(m.settling_time[i], 4)} s",
                "settling_time",
            ),
            td(
                m.steady_state_error[i],
                f"{sci(m.steady_state_error[i], 4)} {u}",
                "steady_state_error",
            ),
            td(g_end[i] / kp[i], f"{sci(g_end[i] / kp[i], 4)} {u}", "g_over_kp"),
            td(m.peak_effort[i], f"{sig(m.peak_effort[i], 5)} {e}", "peak_effort"),
            td(m.energy[i], f"{sig(m.energy[i], 5)} J", "energy"),
            td(m.tracking_rms[i], f"{sci(m.tracking_rms[i], 4)} {u}", "tracking_rms"),
        ]
        rows.append("".join(cells) + "</tr>")
    header = [
        "joint",
        "step",
        "rise 10–90 %",
        "overshoot",
        "settling 2 %",
        "steady-state error",
        "g(q<sub>end</sub>)/K<sub>p</sub>",
        "peak effort",
        "energy",
        "tracking RMS",
    ]
    return page.table(ident, caption, header, rows, cls="compact")


def write(ctx: dict[str, Any], page: Page) -> str:
    """The figures and metrics tables of both runs (effort limits on, then off)."""
    from armlab import viz

    robot = ctx["robot"]
    tl, tu = ctx["traj"], ctx["traj_unlimited"]
    out = []
    out.append(
        page.figure(
            viz.plot_joint_responses(
                tl, title=f"{robot.name}: PD step responses with the design's effort limits"
            ),
            "fig-pd-responses",
            "Joint positions against their step references (the report's Scope0 … Scope3) with the "
            "design's effort limits, and the ±2 % settling band.",
        )
    )
    out.append(
        _metrics_table(
            page,
            "metrics",
            "Step-response metrics with the design's effort limits "
            "(<code>armlab.step_metrics</code>). The steady-state error of a PD without gravity "
            "compensation is the error whose spring force balances gravity, g(q<sub>end</sub>)/K<sub>p</sub>, "
            "where the joint has settled.",
            tl,
            ctx["metrics"],
            robot,
        )
    )
    out.append(
        page.figure(
            viz.plot_joint_responses(
                tu, title=f"{robot.name}: PD step responses without effort limits"
            ),
            "fig-pd-responses-unlimited",
            "The same experiment without effort limits.",
        )
    )
    out.append(
        _metrics_table(
            page,
            "metrics-unlimited",
            "Step-response metrics without effort limits.",
            tu,
            ctx["metrics_unlimited"],
            robot,
        )
    )
    out.append(
        page.figure(
            viz.plot_trajectory(
                tl,
                quantities=("qd", "tau", "error"),
                title=f"{robot.name}: velocities, efforts and errors (effort limits on)",
            ),
            "fig-pd-trajectory",
            "Joint velocities, efforts (dotted: the effort limits) and tracking errors over time, "
            "with the design's effort limits.",
        )
    )
    out.append(
        page.figure(
            viz.plot_tool_path(tl, title=f"{robot.name}: tool path during the step"),
            "fig-pd-tool-path",
            "The tool point's path during the experiment (colour: time), over the arm at its first "
            "(faint) and last pose.",
            dpi=max(page.dpi - 20, 60),
        )
    )
    return "".join(out)
