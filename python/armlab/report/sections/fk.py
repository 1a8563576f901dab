"""Forward kinematics: the symbolic T_0_P against the report's and the core's."""

from __future__ import annotations

from typing import Any

import numpy as np

from armlab.report.examples import EXAMPLE_Q
from armlab.report.format import exact, fixed, q_text, sci, td
from armlab.report.html import Page
from armlab.report.mathml import formula, msub, short_trig

__all__ = ["write"]


def write(ctx: dict[str, Any], page: Page) -> str:
    """The forward-kinematics section."""
    robot, sym = ctx["robot"], ctx["sym"]
    T = short_trig(sym.T0P, sym.chain.q)
    out = [
        "<p>armlab derives the forward kinematics symbolically from the DH table "
        "(<code>armlab.symbolic.SymbolicChain</code>, which never calls the compiled core), with "
        "the report's symbols l<sub>3</sub>, d<sub>4</sub>, l<sub>5</sub>, d<sub>5</sub> kept. "
        "Below, s<sub>i</sub> = sin θ<sub>i</sub> and c<sub>i</sub> = cos θ<sub>i</sub>.</p>\n",
        formula(msub("T", "0P"), "=", T, cls="small"),
    ]
    fk_err = ctx["fk_report_err"]
    out.append(
        "<p><b>The report's forward kinematics is right.</b> Its T<sub>01</sub> … T<sub>34</sub>, "
        "T<sub>02</sub>, T<sub>03</sub>, T<sub>04</sub> and T<sub>0P</sub>, transcribed symbol for "
        "symbol (<code>armlab.symbolic.report</code>), equal armlab's derivation identically; "
        "evaluated on "
        f'<span data-key="fk-samples" data-value="{ctx["fk_samples"]}">{ctx["fk_samples"]}</span> '
        "random configurations the report's T<sub>0P</sub> and the compiled core's "
        "<code>robot.fk(q)</code> differ by at most "
        f'<span class="num" data-key="fk-report-error" data-value="{exact(fk_err)}">{sci(fk_err)}</span>. '
        "Its σ abbreviations are local to each matrix (σ<sub>1</sub> under T<sub>04</sub> is "
        "σ<sub>4</sub> under T<sub>0P</sub> and σ<sub>5</sub> under the Jacobian): consistent, but "
        "never to be carried from one matrix to the next.</p>\n"
    )
    qx = np.array(EXAMPLE_Q)
    Tn = robot.fk(qx)
    rows = []
    for r in range(4):
        rows.append(
            f'<tr data-row="{r + 1}">'
            + "".join(td(Tn[r, c], fixed(Tn[r, c], 6), f"T{r + 1}{c + 1}") for c in range(4))
            + "</tr>"
        )
    out.append(
        page.table(
            "fk-example",
            f"T<sub>0P</sub> = <code>robot.fk(q)</code> at the example q = ({q_text(robot, qx, 1)}) "
            "(m).",
            ["", "", "", ""],
            rows,
            cls="matrix",
            head_html="",
        )
    )
    return "".join(out)
