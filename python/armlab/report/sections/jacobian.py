"""The Jacobian: symbolic, the report's undefined sigma7 and sigma8 derived, and the example."""

from __future__ import annotations

from typing import Any

import numpy as np

from armlab.report.examples import EXAMPLE_Q
from armlab.report.format import exact, fixed, greek, sci, td
from armlab.report.html import Page
from armlab.report.mathml import formula, msub, short_trig
from armlab.report.numeric import lengths

__all__ = ["write"]


def write(ctx: dict[str, Any], page: Page) -> str:
    """The Jacobian section: symbolic, the report's sigma7 and sigma8, the example."""
    robot, sym = ctx["robot"], ctx["sym"]
    return "".join(
        [
            "<p>The geometric Jacobian of the tool point P in base axes, linear rows first "
            "(<code>robot.jacobian(q)</code>, <code>SymbolicChain.jacobian()</code>): column i is "
            "[z<sub>i</sub>; 0] for the prismatic joint and [z<sub>i</sub> × (p<sub>P</sub> − "
            "o<sub>i</sub>); z<sub>i</sub>] for a revolute one, exactly the report's method.</p>\n",
            formula("<mi>J</mi>", "=", short_trig(sym.J, sym.chain.q), cls="small"),
            page.h3("The report's σ₇ and σ₈", "jacobian-sigmas"),
            *_printed_sigmas(sym),
            _sigma_values(robot, ctx),
            _example_table(robot, page),
        ]
    )


def _printed_sigmas(sym: Any) -> list[str]:
    """The report's entries that use sigma7 and sigma8, and their values solved for this page."""
    import sympy as sp

    from armlab.symbolic import report as rep

    out = []
    s6 = sp.Symbol("sigma6")
    printed = rep.J_PRINTED
    out.append(
        "<p>The report's printed Jacobian uses σ<sub>7</sub> (column 4) and σ<sub>8</sub> (inside "
        "σ<sub>6</sub>, column 3), but its list of definitions stops at σ<sub>6</sub>: as printed "
        "it cannot be evaluated. Its entries that contain them are</p>\n"
    )
    p13 = -sp.cos(rep.theta2) * s6
    sig6 = rep.d4 * sp.cos(rep.theta3) + rep.d5 * sp.cos(rep.theta3) + rep.sigma8
    qr = rep.Q
    out.append(
        formula(
            msub("J", "13"),
            "=",
            short_trig(p13, qr),
            "<mspace width='2em'/>",
            s6,
            "=",
            short_trig(sig6, qr),
        )
    )
    out.append(formula(msub("J", "14"), "=", short_trig(printed[0, 3], qr)))
    out.append(
        "<p>Solving each printed entry for its unknown so that it equals the correct geometric "
        "Jacobian (<code>armlab.symbolic.report.solve_undefined_sigmas</code>, run for this page) "
        "gives one value per unknown, the same from every entry that contains it:</p>\n"
    )
    for s, name in ((rep.sigma7, "σ7"), (rep.sigma8, "σ8")):
        sols = sym.sigmas[s]
        where = ", ".join(f"J({r + 1},{c + 1})" for (r, c), _ in sols)
        unique = len({sp.srepr(v) for _, v in sols}) == 1
        out.append(formula(s, "=", short_trig(sols[0][1], qr)))
        out.append(
            f'<p class="eq-note">{name[0]}<sub>{name[1]}</sub>: from {where}'
            + (", all equal." if unique else ", which do not agree.")
            + "</p>\n"
        )
    return out


def _sigma_values(robot: Any, ctx: dict[str, Any]) -> str:
    """sigma7 and sigma8 at the example (m) and the report's Jacobian's errors with and without."""
    from armlab.symbolic import report as rep

    lens = lengths(robot)
    qx = np.array(EXAMPLE_Q)
    subs = {rep.d1: qx[0], rep.theta2: qx[1], rep.theta3: qx[2], rep.theta4: qx[3]}
    subs.update({rep.l3: lens["l3"], rep.d4: lens["d4"], rep.l5: lens["l5"], rep.d5: lens["d5"]})
    s7 = float(rep.SIGMA7.xreplace(subs))
    s8 = float(rep.SIGMA8.xreplace(subs))
    return (
        "<p>Geometrically, σ<sub>7</sub> is the height of the wrist origin O<sub>4</sub> above P, and "
        "σ<sub>6</sub> = d<sub>4</sub> c<sub>3</sub> + σ<sub>7</sub> the height of O<sub>3</sub> above P. "
        f'At the example configuration σ<sub>7</sub> = <span class="num" data-key="sigma7" '
        f'data-value="{exact(s7)}">{fixed(s7, 6)}</span> m and σ<sub>8</sub> = <span class="num" '
        f'data-key="sigma8" data-value="{exact(s8)}">{fixed(s8, 6)}</span> m. With them the report\'s '
        "Jacobian equals armlab's (max difference over the samples: "
        f'<span class="num" data-key="jacobian-report-error" data-value="{exact(ctx["j_report_err"])}">'
        f"{sci(ctx['j_report_err'])}</span>); read with σ<sub>7</sub> = σ<sub>8</sub> = 0 it is wrong "
        f'by up to <span class="num" data-key="jacobian-sigma-zero-error" '
        f'data-value="{exact(ctx["j_zero_err"])}">{fixed(ctx["j_zero_err"], 3)}</span> m/rad at the '
        "example.</p>\n"
    )


def _example_table(robot: Any, page: Page) -> str:
    """The Jacobian at the example configuration (m/s and rad/s per unit joint rate)."""
    qx = np.array(EXAMPLE_Q)
    Jn = robot.jacobian(qx)
    names = [
        "v<sub>x</sub>",
        "v<sub>y</sub>",
        "v<sub>z</sub>",
        "ω<sub>x</sub>",
        "ω<sub>y</sub>",
        "ω<sub>z</sub>",
    ]
    rows = []
    for r in range(6):
        rows.append(
            f'<tr data-row="{r + 1}"><th>{names[r]}</th>'
            + "".join(td(Jn[r, c], fixed(Jn[r, c], 6), f"J{r + 1}{c + 1}") for c in range(4))
            + "</tr>"
        )
    return page.table(
        "jacobian-example",
        "The Jacobian <code>robot.jacobian(q)</code> at the example configuration: linear rows in "
        "m/s per unit joint rate, angular rows in rad/s.",
        [""] + [greek(n) for n in robot.joint_names],
        rows,
    )
