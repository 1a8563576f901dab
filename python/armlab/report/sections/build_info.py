"""How the page was computed: the software and the timings."""

from __future__ import annotations

import platform
import time
from typing import Any

import numpy as np

from armlab.report.format import esc, fixed
from armlab.report.html import Page

__all__ = ["write"]


def write(ctx: dict[str, Any], page: Page) -> str:
    """The build section: versions of the software, the mode, the time and the timings."""
    import matplotlib
    import sympy

    from armlab._version import __version__

    rows = [
        f"<tr><td>{esc(k)}</td><td>{esc(v)}</td></tr>"
        for k, v in (
            ("armlab", __version__),
            ("Python", platform.python_version()),
            ("NumPy", np.__version__),
            ("SymPy", sympy.__version__),
            ("Matplotlib", matplotlib.__version__),
            *((f"{n}", e["version"] or "not available") for n, e in ctx["agreement"].items()),
            ("mode", "quick (fewer samples)" if page.quick else "full"),
            ("built", time.strftime("%Y-%m-%d %H:%M:%S %Z")),
        )
    ]
    rows += [
        f'<tr><td>time: {esc(k)}</td><td class="num">{fixed(v, 2)} s</td></tr>'
        for k, v in page.timings
    ]
    return (
        "<p>Every number and picture on this page was computed when it was built, by "
        "<code>armlab.report.build_report</code> (<code>armlab report ROBOT --out DIR</code>), from the "
        "model and armlab's API; the page needs no network and runs no scripts: the pictures are "
        "embedded PNG and the equations MathML.</p>\n"
        + page.table("build-table", "Software and timings.", ["", ""], rows, head_html="")
    )
