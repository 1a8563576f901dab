"""Numbers and small pieces of HTML for the page: fixed and scientific notation with U+2212 as the
minus sign, the exact value of a number for a ``data-value`` attribute, table cells that carry both,
and joint names written with subscripts."""

from __future__ import annotations

import html
import math
import re
from collections.abc import Sequence
from typing import Any

__all__ = [
    "esc",
    "exact",
    "fixed",
    "greek",
    "parse_number",
    "q_text",
    "sci",
    "sig",
    "slug",
    "strip_tags",
    "td",
]


def esc(text: Any) -> str:
    """``text`` escaped for HTML text and attribute values."""
    return html.escape(str(text), quote=True)


def slug(text: str) -> str:
    """An id made of ``text``: lower case, runs of other characters as ``-`` (``x`` when empty)."""
    s = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")
    return s or "x"


def fixed(x: float, digits: int = 4, *, sign: bool = False) -> str:
    """A number for the page: fixed decimals, '−' as the minus sign, no negative zero."""
    x = float(x)
    if not math.isfinite(x):
        return "∞" if x > 0 else ("−∞" if x < 0 else "n/a")
    if abs(x) < 0.5 * 10.0**-digits:
        x = 0.0
    s = f"{x:+.{digits}f}" if sign else f"{x:.{digits}f}"
    return s.replace("-", "−")


def sci(x: float, digits: int = 2) -> str:
    """A small number in scientific notation, e.g. 1.2 × 10⁻¹⁵ written as 1.2e−15."""
    x = float(x)
    if x == 0.0:
        return "0"
    if not math.isfinite(x):
        return fixed(x)
    return f"{x:.{digits - 1}e}".replace("-", "−")


def sig(x: float, digits: int = 6) -> str:
    """A number to ``digits`` significant digits, '−' as the minus sign."""
    x = float(x)
    if not math.isfinite(x):
        return fixed(x)
    if x == 0.0:
        return "0"
    return f"{x:.{digits}g}".replace("-", "−")


def exact(x: Any) -> str:
    """The exact value for a ``data-value`` attribute."""
    x = float(x)
    return repr(x) if math.isfinite(x) else ("inf" if x > 0 else ("-inf" if x < 0 else "nan"))


def td(x: float, text: str, key: str, cls: str = "num") -> str:
    """A table cell showing ``text`` with the exact value of ``x`` in ``data-value`` and its
    name in ``data-key``."""
    return f'<td class="{cls}" data-key="{esc(key)}" data-value="{exact(x)}">{text}</td>'


def parse_number(text: str) -> float:
    """Inverse of the formatting helpers (for tests): '−1.5e−3 m' -> -0.0015."""
    t = text.replace("−", "-").replace("\u2009", "").strip()
    m = re.match(r"[-+]?(\d+\.?\d*|\.\d+)(e[-+]?\d+)?", t)
    if not m:
        raise ValueError(f"no number in {text!r}")
    return float(m.group(0))


def strip_tags(text: str) -> str:
    """The text of an HTML fragment: tags removed, character references resolved."""
    return html.unescape(re.sub(r"<[^>]+>", "", text))


def greek(name: str) -> str:
    """A joint name for the page: ``theta3`` as θ<sub>3</sub>, ``d1`` as d<sub>1</sub>."""
    m = re.fullmatch(r"theta(\d+)", name)
    return f"θ<sub>{m.group(1)}</sub>" if m else re.sub(r"^([a-z])(\d+)$", r"\1<sub>\2</sub>", name)


def q_text(robot: Any, q: Sequence[float], digits: int = 4) -> str:
    """A configuration ``q`` (n,) in words: each joint's name, value and unit (m or rad)."""
    parts = []
    for name, jt, v in zip(robot.joint_names, robot.joint_types, q):
        unit = "m" if jt == "prismatic" else "rad"
        parts.append(f"{greek(name)} = {fixed(v, digits)} {unit}")
    return ", ".join(parts)
