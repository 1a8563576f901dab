"""How the commands print for people: numbers, matrices and tables (``rich``), shared by the
command groups. SI units throughout; each helper says what it prints.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np
from rich.table import Table

from armlab.cli._common import console
from armlab.model.parts import rpy_of

__all__ = ["fmt", "matrix_table", "print_pose_line", "table"]


def fmt(v: float, digits: int = 6) -> str:
    """``v`` with ``digits`` significant digits; ``inf`` and ``-inf`` for infinite limits."""
    if not math.isfinite(v):
        return "inf" if v > 0 else "-inf"
    return f"{v:.{digits}g}"


def table(
    title: str,
    columns: Sequence[str],
    left: Sequence[str],
    rows: Iterable[Sequence[str]] = (),
) -> Table:
    """A titled table whose columns are right-aligned numbers, except the text columns ``left``;
    ``rows`` of cells (one string a column, rich markup allowed) added in order."""
    t = Table(title=title, title_justify="left")
    for c in columns:
        t.add_column(c, justify="left" if c in left else "right")
    for row in rows:
        t.add_row(*row)
    return t


def matrix_table(
    title: str, m: np.ndarray, cols: list[str] | None = None, rows: list[str] | None = None
) -> Table:
    """A matrix, six decimals an entry, with optional column and row labels."""
    t = Table(title=title, show_header=cols is not None, title_justify="left")
    if rows is not None:
        t.add_column("")
    for c in cols or [""] * m.shape[1]:
        t.add_column(c, justify="right")
    for i, r in enumerate(m):
        cells = [f"{v: .6f}" for v in r]
        t.add_row(*(([rows[i]] if rows is not None else []) + cells))
    return t


def print_pose_line(t: np.ndarray) -> None:
    """The position (m) and the roll, pitch, yaw (deg) of a pose ``t`` (4, 4), on one line."""
    p, rpy = t[:3, 3], np.degrees(rpy_of(t))
    console.print(
        f"position = ({', '.join(f'{v:.6f}' for v in p)}) m;  roll, pitch, yaw = "
        f"({', '.join(f'{v:.3f}' for v in rpy)}) deg",
        highlight=False,
    )
