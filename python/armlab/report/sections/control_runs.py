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


def _figure(page: Page, which: str, traj: Any, ident: str, caption: str, dpi: int | None = None,
            **kw: Any) -> str:  # fmt: skip
    """One figure of a run: drawn by the raster figures for a PNG page (shown as large as the
    page's ``dpi`` makes a matplotlib figure; drawn at 150 dpi, sharper), by matplotlib for an SVG
    page."""
    import tempfile
    from pathlib import Path

    from armlab.viz.raster import RUN_FIGURES, draw_run_figure

    if page.svg:
        from armlab import viz

        plot = getattr(viz, RUN_FIGURES[which][2])
        return page.figure(plot(traj, **kw), ident, caption, dpi=dpi)
    from armlab.viz.raster.canvas import DPI

    with tempfile.TemporaryDirectory(prefix="armlab-report-") as folder:
        png = draw_run_figure(which, traj, Path(folder) / f"{ident}.png", **kw).read_bytes()
    width = int.from_bytes(png[16:20], "big")  # the IHDR chunk's width
    return page.image(png, ident, caption, width=round(width * (dpi or page.dpi) / DPI))


def write(ctx: dict[str, Any], page: Page) -> str:
    """The figures and metrics tables of both runs (effort limits on, then off)."""
    robot = ctx["robot"]
    tl, tu = ctx["traj"], ctx["traj_unlimited"]
    out = []
    out.append(
        _figure(
            page,
            "responses",
            tl,
            "fig-pd-responses",
            "Joint positions against their step references (the report's Scope0 … Scope3) with the "
            "design's effort limits, and the ±2 % settling band.",
            title=f"{robot.name}: PD step responses with the design's effort limits",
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
        _figure(
            page,
            "responses",
            tu,
            "fig-pd-responses-unlimited",
            "The same experiment without effort limits.",
            title=f"{robot.name}: PD step responses without effort limits",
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
        _figure(
            page,
            "trajectory",
            tl,
            "fig-pd-trajectory",
            "Joint velocities, efforts (dotted: the effort limits) and tracking errors over time, "
            "with the design's effort limits.",
            quantities=("qd", "tau", "error"),
            title=f"{robot.name}: velocities, efforts and errors (effort limits on)",
        )
    )
    out.append(
        _figure(
            page,
            "tool_path",
            tl,
            "fig-pd-tool-path",
            "The tool point's path during the experiment (colour: time), over the arm at its first "
            "(faint) and last pose.",
            dpi=max(page.dpi - 20, 60),
            title=f"{robot.name}: tool path during the step",
        )
    )
    return "".join(out)
