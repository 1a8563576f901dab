"""The HTML report of the whole workflow: the PRRR design report redone, correctly, by armlab.

:func:`build_report` writes one self-contained HTML page (``<out_dir>/<robot>-report.html``): the
pictures are embedded as base64 PNG, the equations are presentation MathML (rendered by the browser,
no network access and no scripts), and the style sheet is inline. Every number on the page is
computed when the page is built, from the model and armlab's API:

- the design: every body's shapes, material and mass properties (``robot.links``, ``armlab.design``);
- the DH table, the joint limits and a picture of the frames (``robot.dh``, ``armlab.plot``);
- the symbolic ``T_0_P`` and Jacobian (``armlab.symbolic.SymbolicChain``), with the report's undefined
  ``sigma_7``, ``sigma_8`` derived (``armlab.symbolic.report``);
- the inverse kinematics: the correct closed form, the report's procedure run literally on its
  worked example, and what ``robot.ik`` answers (candidates and residuals);
- the singularities of the tool-point Jacobian (its 3 x 3 minors, factorised) and a manipulability
  map (``armlab.workspace``);
- the dynamics: the report's reduced "2D case" (``armlab.symbolic.dynamics.SymbolicDynamics`` with
  joints 1 and 2 locked) against the report's printed ``M`` and ``G``, the full model's ``M``, ``C``
  and ``g`` with the design's numbers, and a table of agreement with Pinocchio (through armlab's URDF
  export) and MuJoCo (through its MJCF export) measured on random states when the page is built;
- the PD experiment with the report's gains (``robot.step_experiment()``, ``armlab.simulate``,
  ``armlab.step_metrics``), its figures and metrics;
- the errata (``docs/report-errata.md``, converted to HTML by :func:`markdown_to_html`).

The report covers arms of the PRRR family (``robot.ik_family`` is the PRRR closed form) with a DH
table and inertial parameters: the bundled ``prrr`` model and variants of it (another model file with
other dimensions, ``robot.with_payload(...)``). Pinocchio and MuJoCo are optional: without them the
agreement section says "not available".

>>> import armlab
>>> from armlab.report import build_report
>>> path = build_report(armlab.load("prrr"), "out", quick=True)   # doctest: +SKIP
>>> path.name                                                      # doctest: +SKIP
'prrr-report.html'
"""

from __future__ import annotations

import base64
import html
import io
import math
import platform
import re
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from armlab.errors import ArgumentError

__all__ = [
    "SECTIONS",
    "build_report",
    "markdown_to_html",
    "measure_agreement",
    "report_ik_procedure",
    "ERRATA_PATH",
]

#: The page's sections, in order: ``(id, title)``. Each is a ``<section id=...>`` of the page.
SECTIONS: tuple[tuple[str, str], ...] = (
    ("summary", "Summary"),
    ("design", "Design and mass properties"),
    ("dh", "DH table and frames"),
    ("fk", "Forward kinematics"),
    ("jacobian", "Jacobian"),
    ("ik", "Inverse kinematics"),
    ("singularities", "Singularities and manipulability"),
    ("dynamics", "Dynamics"),
    ("agreement", "Agreement with Pinocchio and MuJoCo"),
    ("control", "PD control in joint space"),
    ("errata", "Errata of the report"),
    ("build", "How this page was computed"),
)

#: The errata of the design report (Markdown), converted into the errata section when present.
ERRATA_PATH = Path(__file__).resolve().parents[3] / "docs" / "report-errata.md"

#: The configuration of the numeric examples (as in the errata): d1 (m), theta2..4 (rad).
EXAMPLE_Q = (0.2, 0.5, -0.8, 1.2)

#: The report's worked IK example: the target tool pose T_0_P (m).
REPORT_IK_TARGET = (
    (0.0, 0.0, -1.0, 0.3),
    (0.0, -1.0, 0.0, 0.1),
    (-1.0, 0.0, 0.0, 0.2),
    (0.0, 0.0, 0.0, 1.0),
)
#: The report's printed answer to its worked example: (d1, theta2, theta3, theta4), two theta2 roots.
REPORT_IK_PRINTED = ((-0.2, -0.4636, 1.5708, -3.1416), (-0.2, -3.6052, 1.5708, -3.1416))

#: The reduced model's example parameters (the errata's): lengths m, masses kg, inertias kg m^2.
REDUCED_EXAMPLE = {
    "l3": 0.5,
    "d4": 0.5,
    "m1": 2.8,
    "m2": 4.1,
    "lg1": 0.3,
    "lg2": 0.35,
    "I11": 0.06,
    "I12": 0.01,
    "I13": 0.06,
    "I21": 0.02,
    "I22": 0.07,
    "I23": 0.06,
}

_REDUCED_SYMBOLS = {
    "joint[2].a": "l3",
    "joint[3].d": "d4",
    "link[2].mass": "m1",
    "link[3].mass": "m2",
    "link[2].com": (0, "lg1", 0),
    "link[3].com": ("lg2", 0, 0),
    "link[2].inertia": ("I11", "I12", "I13"),
    "link[3].inertia": ("I21", "I22", "I23"),
}


# ----------------------------------------------------------------------------------------------------
# small HTML helpers


def _esc(text: Any) -> str:
    return html.escape(str(text), quote=True)


def _slug(text: str) -> str:
    s = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")
    return s or "x"


def _f(x: float, digits: int = 4, *, sign: bool = False) -> str:
    """A number for the page: fixed decimals, '−' as the minus sign, no negative zero."""
    x = float(x)
    if not math.isfinite(x):
        return "∞" if x > 0 else ("−∞" if x < 0 else "n/a")
    if abs(x) < 0.5 * 10.0**-digits:
        x = 0.0
    s = f"{x:+.{digits}f}" if sign else f"{x:.{digits}f}"
    return s.replace("-", "−")


def _e(x: float, digits: int = 2) -> str:
    """A small number in scientific notation, e.g. 1.2 × 10⁻¹⁵ written as 1.2e−15."""
    x = float(x)
    if x == 0.0:
        return "0"
    if not math.isfinite(x):
        return _f(x)
    return f"{x:.{digits - 1}e}".replace("-", "−")


def _g(x: float, digits: int = 6) -> str:
    x = float(x)
    if not math.isfinite(x):
        return _f(x)
    if x == 0.0:
        return "0"
    return f"{x:.{digits}g}".replace("-", "−")


def _num(x: Any) -> str:
    """The exact value for a ``data-value`` attribute."""
    x = float(x)
    return repr(x) if math.isfinite(x) else ("inf" if x > 0 else ("-inf" if x < 0 else "nan"))


def _td(x: float, text: str, key: str, cls: str = "num") -> str:
    return f'<td class="{cls}" data-key="{_esc(key)}" data-value="{_num(x)}">{text}</td>'


def _parse_number(text: str) -> float:
    """Inverse of the formatting helpers (for tests): '−1.5e−3 m' -> -0.0015."""
    t = text.replace("−", "-").replace("\u2009", "").strip()
    m = re.match(r"[-+]?(\d+\.?\d*|\.\d+)(e[-+]?\d+)?", t)
    if not m:
        raise ValueError(f"no number in {text!r}")
    return float(m.group(0))


@dataclass
class _Page:
    """What the builder accumulates: numbered figures and tables, subsections, timings."""

    quick: bool
    dpi: int
    figures: int = 0
    tables: int = 0
    subsections: dict[str, list[tuple[str, str]]] = field(default_factory=dict)
    timings: list[tuple[str, float]] = field(default_factory=list)
    current: str = ""

    def h3(self, title: str, ident: str | None = None) -> str:
        ident = ident or f"{self.current}-{_slug(title)}"
        self.subsections.setdefault(self.current, []).append((ident, title))
        return f'<h3 id="{_esc(ident)}">{_esc(title)}</h3>\n'

    def figure(
        self, fig: Any, ident: str, caption: str, *, dpi: int | None = None, alt: str = ""
    ) -> str:
        self.figures += 1
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=dpi or self.dpi, facecolor="white")
        data = base64.b64encode(buf.getvalue()).decode("ascii")
        return (
            f'<figure id="{_esc(ident)}">\n<img src="data:image/png;base64,{data}" '
            f'alt="{_esc(alt or _strip_tags(caption))}">\n'
            f"<figcaption><b>Figure {self.figures}.</b> {caption}</figcaption>\n</figure>\n"
        )

    def table(
        self,
        ident: str,
        caption: str,
        header: Sequence[str],
        rows: Sequence[str],
        *,
        cls: str = "",
        head_html: str | None = None,
    ) -> str:
        """``rows`` are ready ``<tr>...</tr>`` strings; ``header`` plain texts (or ``head_html``)."""
        self.tables += 1
        if head_html is None:
            head_html = "<tr>" + "".join(f"<th>{h}</th>" for h in header) + "</tr>"
        thead = f"<thead>{head_html}</thead>\n" if head_html else ""
        c = f' class="{cls}"' if cls else ""
        return (
            f'<div class="table-block"><p class="tcap"><b>Table {self.tables}.</b> {caption}</p>\n'
            f'<div class="table-wrap"><table id="{_esc(ident)}"{c}>\n'
            f"{thead}<tbody>\n" + "\n".join(rows) + "\n</tbody></table></div></div>\n"
        )


def _strip_tags(text: str) -> str:
    return html.unescape(re.sub(r"<[^>]+>", "", text))


# ----------------------------------------------------------------------------------------------------
# MathML


def _mathml_printer() -> Any:
    """SymPy's presentation-MathML printer with joint rates as dotted symbols, atan2 by name and
    matrices without delimiters (the style sheet draws the brackets, so no math font is needed)."""
    from sympy.printing.mathml import MathMLPresentationPrinter

    class Printer(MathMLPresentationPrinter):
        def _print_Symbol(self, sym: Any, style: str = "plain") -> Any:
            lg = re.fullmatch(r"lg(\d+)", sym.name)
            if lg is not None:  # the report's l_g1, l_g2: CoM distances
                msub = self.dom.createElement("msub")
                mi = self.dom.createElement("mi")
                mi.appendChild(self.dom.createTextNode("l"))
                sub = self.dom.createElement("mrow")
                g = self.dom.createElement("mi")
                g.appendChild(self.dom.createTextNode("g"))
                k = self.dom.createElement("mn")
                k.appendChild(self.dom.createTextNode(lg.group(1)))
                sub.appendChild(g)
                sub.appendChild(k)
                msub.appendChild(mi)
                msub.appendChild(sub)
                return msub
            m = re.fullmatch(r"d(theta|d)(\d+)", sym.name)
            if m is None:
                return super()._print_Symbol(sym, style)
            base = {"theta": "\u03b8", "d": "d"}[m.group(1)]
            mover = self.dom.createElement("mover")
            mover.setAttribute("accent", "true")
            mi = self.dom.createElement("mi")
            mi.appendChild(self.dom.createTextNode(base))
            mo = self.dom.createElement("mo")
            mo.appendChild(self.dom.createTextNode("\u02d9"))
            mover.appendChild(mi)
            mover.appendChild(mo)
            msub = self.dom.createElement("msub")
            mn = self.dom.createElement("mn")
            mn.appendChild(self.dom.createTextNode(m.group(2)))
            msub.appendChild(mover)
            msub.appendChild(mn)
            return msub

        def _print_atan2(self, e: Any) -> Any:
            mrow = self.dom.createElement("mrow")
            mi = self.dom.createElement("mi")
            mi.appendChild(self.dom.createTextNode("atan2"))
            mrow.appendChild(mi)
            args = self.dom.createElement("mrow")
            for k, text in enumerate(("(", ",", ")")):
                mo = self.dom.createElement("mo")
                if text != ",":
                    mo.setAttribute("stretchy", "false")
                mo.appendChild(self.dom.createTextNode(text))
                args.appendChild(mo)
                if k < 2:
                    args.appendChild(self._print(e.args[k]))
            mrow.appendChild(args)
            return mrow

    return Printer({"mat_delim": "", "inv_trig_style": "abbreviated"})


_PRINTER: Any = None


def _entities(text: str) -> str:
    """Named character references -> numeric ones (valid in any HTML or XML parser)."""
    from html.entities import html5

    def sub(m: re.Match[str]) -> str:
        ch = html5.get(m.group(1) + ";")
        return f"&#{ord(ch)};" if ch and len(ch) == 1 else m.group(0)

    return re.sub(r"&([A-Za-z][A-Za-z0-9]*);", sub, text)


def _mml(expr: Any) -> str:
    """Presentation MathML (no ``<math>`` wrapper) of a SymPy expression or matrix."""
    global _PRINTER
    if _PRINTER is None:
        _PRINTER = _mathml_printer()
    out = _PRINTER.doprint(expr)
    out = out.replace("<mtable>", '<mtable class="mat">').replace("<mo>-</mo>", "<mo>&#8722;</mo>")
    return _entities(out)


def _math(*parts: Any, display: bool = True, cls: str = "") -> str:
    """A ``<math>`` element of parts: SymPy objects, or strings of MathML (starting with '<') or
    plain text that becomes ``<mi>``/``<mo>``."""
    inner = []
    for p in parts:
        if isinstance(p, str):
            if p.startswith("<"):
                inner.append(p)
            elif p in ("(", ")"):
                inner.append(f'<mo stretchy="false">{p}</mo>')
            elif p in ("=", "+", "−", "-", "±", ",", "≈", "⇒", "≠", ":", ";"):
                inner.append(f"<mo>{_esc(p)}</mo>")
            else:
                inner.append(f"<mi>{_esc(p)}</mi>")
        else:
            inner.append(_mml(p))
    body = "<mrow>" + "".join(inner) + "</mrow>"
    if display:
        c = f"eq {cls}".strip()
        return f'<div class="{c}"><math display="block">{body}</math></div>\n'
    return f"<math>{body}</math>"


def _text_len(mml: str) -> int:
    return len(html.unescape(re.sub(r"<[^>]+>", "", mml)))


def _eq(lhs: str, expr: Any, *, width: int = 78, cls: str = "") -> str:
    """``lhs = expr`` as display math, a long sum broken over several lines (MathML has no automatic
    line breaking): the terms are packed greedily into lines of about ``width`` characters."""
    import sympy as sp

    if not isinstance(expr, sp.Add) or _text_len(_mml(expr)) <= width:
        return _math(lhs, "=", expr, cls=cls)
    lines: list[list[Any]] = []
    cur: list[Any] = []
    for term in expr.as_ordered_terms():
        cur.append(term)
        if len(cur) > 1 and _text_len(_mml(sp.Add(*cur, evaluate=False))) > width:
            cur.pop()
            lines.append(cur)
            cur = [term]
    lines.append(cur)
    rows = []
    for k, chunk in enumerate(lines):
        body = _mml(sp.Add(*chunk, evaluate=False))
        negative = body.startswith("<mrow><mo>&#8722;</mo>")
        lead = "<mo>=</mo>" if k == 0 else ("" if negative else "<mo>+</mo>")
        left = lhs if k == 0 else ""
        rows.append(f"<mtr><mtd>{left}</mtd><mtd>{lead}{body}</mtd></mtr>")
    c = f"eq {cls}".strip()
    return (
        f'<div class="{c}"><math display="block"><mtable class="lines">{"".join(rows)}'
        "</mtable></math></div>\n"
    )


def _entries(
    name: str, m: Any, show: Callable[[Any], Any], *, symmetric: bool = True, sup: str = ""
) -> str:
    """A matrix too wide for one line, as its nonzero entries ``name_ij = ...`` (upper triangle when
    ``symmetric``), one equation each."""
    out = []
    zeros = []
    for i in range(m.rows):
        for j in range(i if symmetric else 0, m.cols):
            e = show(m[i, j])
            label = f"{i + 1}{j + 1}"
            if e == 0:
                zeros.append(label)
                continue
            if sup:
                lhs = f"<msubsup><mi>{_esc(name)}</mi><mn>{label}</mn><mtext>{_esc(sup)}</mtext></msubsup>"
            else:
                lhs = _msub(name, label)
            out.append(_eq(lhs, e))
    if zeros:
        out.append(
            '<p class="eq-note">'
            + ", ".join(f"{_esc(name)}<sub>{z}</sub>" for z in zeros)
            + " = 0"
            + ("; the matrix is symmetric." if symmetric else ".")
            + "</p>\n"
        )
    elif symmetric:
        out.append('<p class="eq-note">The matrix is symmetric.</p>\n')
    return "".join(out)


def _mi_sub(base: str, sub: str) -> str:
    return f"<msub><mi>{_esc(base)}</mi><mn>{_esc(sub)}</mn></msub>"


def _msub(base: str, sub: str) -> str:
    return f"<msub><mi>{_esc(base)}</mi><mrow><mi>{_esc(sub)}</mi></mrow></msub>"


def _short_trig(expr: Any, q: Sequence[Any]) -> Any:
    """Writes sin(theta_i), cos(theta_i) as s_i, c_i for display."""
    import sympy as sp

    rep = {}
    for sym in q:
        m = re.search(r"(\d+)$", str(sym))
        if m is None:
            continue
        k = m.group(1)
        rep[sp.sin(sym)] = sp.Symbol(f"s{k}", real=True)
        rep[sp.cos(sym)] = sp.Symbol(f"c{k}", real=True)
    return expr.xreplace(rep)


def _decimal_rationals(expr: Any) -> Any:
    """Rationals with a decimal denominator (981/100) -> decimals (9.81), for display."""
    import sympy as sp

    rep = {}
    for r in expr.atoms(sp.Rational):
        if r.q > 1 and r.q % 10 == 0:
            rep[r] = sp.Float(float(r), 6)
    return expr.xreplace(rep)


def _chop(expr: Any, digits: int = 5, tol: float = 1e-12) -> Any:
    """Numbers to ``digits`` significant digits; coefficients below ``tol`` become 0."""
    import sympy as sp

    e = sp.N(expr, 15)
    rep = {}
    for f in e.atoms(sp.Float):
        v = float(f)
        rep[f] = sp.Integer(0) if abs(v) < tol else sp.Float(float(f"{v:.{digits}g}"), digits)
    return e.xreplace(rep)


# ----------------------------------------------------------------------------------------------------
# Markdown (the errata) to HTML


def _inline(text: str) -> str:
    """Inline Markdown: code spans, bold, italics, links (as text: the page links to nothing)."""
    codes: list[str] = []

    def keep(m: re.Match[str]) -> str:
        codes.append(f"<code>{_esc(m.group(1))}</code>")
        return f"\x00{len(codes) - 1}\x00"

    s = re.sub(r"`([^`]*)`", keep, text)
    s = _esc(s)
    s = re.sub(r"\[([^\]]+)\]\(#([A-Za-z0-9_-]+)\)", r'<a href="#\2">\1</a>', s)
    s = re.sub(r"\[([^\]]+)\]\(([^)]+)\)", r"\1 (\2)", s)
    s = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", s)
    s = re.sub(r"(?<![\w*])\*(?![\s*])(.+?)(?<![\s*])\*(?![\w*])", r"<em>\1</em>", s)
    return re.sub("\x00(\\d+)\x00", lambda m: codes[int(m.group(1))], s)


def _table_cells(line: str) -> list[str]:
    s = line.strip()
    if s.startswith("|"):
        s = s[1:]
    if s.endswith("|"):
        s = s[:-1]
    cells, cur, in_code = [], [], False
    for ch in s:
        if ch == "`":
            in_code = not in_code
        if ch == "|" and not in_code:
            cells.append("".join(cur).strip())
            cur = []
        else:
            cur.append(ch)
    cells.append("".join(cur).strip())
    return cells


def _md_cell(text: str) -> str:
    numeric = len(text) <= 16 and re.fullmatch(r"[-+]?[\d.]+(e[-+]?\d+)?( ?%)?", text.strip())
    cls = ' class="num"' if numeric else ""
    return f"<td{cls}>{_inline(text)}</td>"


_LIST_RE = re.compile(r"^(\s*)([-*+]|\d+[.)])\s+(.*)$")
_SEP_RE = re.compile(r"^\s*\|?\s*:?-{3,}:?\s*(\|\s*:?-{3,}:?\s*)*\|?\s*$")


def _blocks(lines: list[str], heading: Callable[[int, str], str], tight: bool = False) -> str:
    out: list[str] = []
    i, n = 0, len(lines)
    para: list[str] = []

    def flush() -> None:
        if para:
            text = _inline(" ".join(s.strip() for s in para))
            out.append(text if tight else f"<p>{text}</p>")
            para.clear()

    while i < n:
        line = lines[i]
        stripped = line.strip()
        if not stripped:
            flush()
            i += 1
            continue
        if stripped.startswith("```"):
            flush()
            lang = stripped[3:].strip()
            j = i + 1
            code = []
            while j < n and not lines[j].strip().startswith("```"):
                code.append(lines[j])
                j += 1
            indent = min((len(c) - len(c.lstrip()) for c in code if c.strip()), default=0)
            body = "\n".join(c[indent:] for c in code)
            cls = f' class="language-{_esc(lang)}"' if lang else ""
            out.append(f"<pre><code{cls}>{_esc(body)}</code></pre>")
            i = j + 1
            continue
        m = re.match(r"^(#{1,6})\s+(.*?)\s*#*\s*$", stripped)
        if m:
            flush()
            out.append(heading(len(m.group(1)), m.group(2)))
            i += 1
            continue
        if stripped.startswith("|") and i + 1 < n and _SEP_RE.match(lines[i + 1]):
            flush()
            head = _table_cells(lines[i])
            rows = []
            j = i + 2
            while j < n and lines[j].strip().startswith("|"):
                rows.append(_table_cells(lines[j]))
                j += 1
            th = "".join(f"<th>{_inline(c)}</th>" for c in head)
            show_head = any(c for c in head)
            body = "\n".join("<tr>" + "".join(_md_cell(c) for c in r) + "</tr>" for r in rows)
            thead = f"<thead><tr>{th}</tr></thead>" if show_head else ""
            out.append(
                f'<div class="table-wrap"><table class="md">{thead}<tbody>\n{body}\n</tbody></table></div>'
            )
            i = j
            continue
        lm = _LIST_RE.match(line)
        if lm:
            flush()
            base = len(lm.group(1))
            ordered = lm.group(2)[0].isdigit()
            items: list[list[str]] = []
            j = i
            while j < n:
                cur = lines[j]
                cm = _LIST_RE.match(cur)
                if cm and len(cm.group(1)) == base and (cm.group(2)[0].isdigit()) == ordered:
                    content_indent = len(cur) - len(cm.group(3))
                    items.append([cm.group(3)])
                    j += 1
                    while j < n:
                        nxt = lines[j]
                        if not nxt.strip():
                            # a blank line continues the item if the next text is indented under it
                            k = j + 1
                            while k < n and not lines[k].strip():
                                k += 1
                            if (
                                k < n
                                and len(lines[k]) - len(lines[k].lstrip()) > base
                                and not (
                                    _LIST_RE.match(lines[k])
                                    and len(_LIST_RE.match(lines[k]).group(1)) == base
                                )
                            ):
                                items[-1].extend([""] * (k - j))
                                j = k
                                continue
                            break
                        ind = len(nxt) - len(nxt.lstrip())
                        nm = _LIST_RE.match(nxt)
                        if nm and len(nm.group(1)) <= base:
                            break
                        if ind <= base and not nm:
                            if nxt.strip().startswith(("|", "```", "#")):
                                break
                            items[-1].append(nxt.strip())  # lazy continuation
                        else:
                            items[-1].append(nxt[min(ind, content_indent) :])
                        j += 1
                    continue
                break
            tag = "ol" if ordered else "ul"
            lis = []
            for it in items:
                has_blank = "" in it
                lis.append(f"<li>{_blocks(it, heading, tight=not has_blank)}</li>")
            out.append(f"<{tag}>" + "".join(lis) + f"</{tag}>")
            i = j
            continue
        para.append(line)
        i += 1
    flush()
    return "\n".join(out)


def markdown_to_html(
    text: str, *, id_prefix: str = "md-", shift: int = 0, skip_title: bool = False
) -> tuple[str, list[tuple[int, str, str]]]:
    """A small Markdown converter (the subset the project's docs use): ATX headings, paragraphs,
    ``**bold**``, ``*italics*``, inline code, fenced code blocks, pipe tables, nested bullet and
    numbered lists. Raw HTML in the text is escaped; links keep their text (and the target in
    parentheses): the page links to nothing outside itself.

    ``shift`` demotes headings (``#`` becomes ``h(1 + shift)``); ``id_prefix`` prefixes heading ids;
    ``skip_title`` drops a leading level-1 heading. Returns ``(html, headings)`` with ``headings`` a
    list of ``(level, id, text)`` of the headings written."""
    seen: dict[str, int] = {}
    headings: list[tuple[int, str, str]] = []
    lines = text.splitlines()
    if skip_title:
        for k, line in enumerate(lines):
            if line.strip():
                if re.match(r"^#\s", line):
                    lines = lines[k + 1 :]
                break

    def heading(level: int, title: str) -> str:
        lv = min(level + shift, 6)
        base = id_prefix + _slug(_strip_tags(_inline(title)))
        count = seen.get(base, 0)
        seen[base] = count + 1
        ident = base if count == 0 else f"{base}-{count + 1}"
        headings.append((lv, ident, _strip_tags(_inline(title))))
        return f'<h{lv} id="{_esc(ident)}">{_inline(title)}</h{lv}>'

    return _blocks(lines, heading), headings


# ----------------------------------------------------------------------------------------------------
# numeric helpers


def _rot_angle(r: np.ndarray) -> float:
    """Angle (rad) of a rotation matrix."""
    c = (float(np.trace(r)) - 1.0) / 2.0
    return math.acos(max(-1.0, min(1.0, c)))


def _pose_error(target: np.ndarray, reached: np.ndarray) -> tuple[float, float]:
    """(position error m, orientation error rad) between two poses."""
    dp = float(np.linalg.norm(target[:3, 3] - reached[:3, 3]))
    return dp, _rot_angle(target[:3, :3] @ reached[:3, :3].T)


def _rel(a: Any, b: Any) -> float:
    """``max |a - b| / max(1, max |b|)``: the error measure of the errata's peer comparisons."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def _lengths(robot: Any) -> dict[str, float]:
    """The report's lengths of a PRRR-family arm (m): l3, d4, l5, d5 from the DH table and the tool."""
    fam = robot.ik_family
    return {
        "l3": float(robot.dh[2].a),
        "d4": float(robot.dh[3].d),
        "l5": float(robot.tool[0, 3]),
        "d5": float(robot.tool[2, 3]),
        "D": float(fam["D"]) if fam else float(robot.dh[3].d + robot.tool[2, 3]),
    }


def report_ik_procedure(T: Any, l5: float, d4: float, d5: float) -> list[np.ndarray]:
    """The design report's inverse kinematics, evaluated literally in float64: ``theta3 = pi -
    acos(r33)``, ``theta4 = atan2(-r32, r31)``, ``theta2 = alpha +- acos(r11 / R)`` with
    ``R = sqrt(sin(theta4)^2 + cos(theta3)^2 cos(theta4)^2)``, ``alpha = atan2(sin theta4, cos theta3
    cos theta4)``, and ``d1 = r33 + (d4 + d5) cos theta3 + l5 cos theta4 sin theta3``. Returns its
    answers ``(d1, theta2, theta3, theta4)``: two, or none when ``|r11 / R| > 1`` (the report's "no
    solution"). See the errata for why each formula is wrong."""
    t = np.asarray(T, dtype=float)
    r11, r31, r32, r33 = t[0, 0], t[2, 0], t[2, 1], t[2, 2]
    th3 = math.pi - math.acos(max(-1.0, min(1.0, r33)))
    th4 = math.atan2(-r32, r31)
    a, b = math.sin(th4), math.cos(th3) * math.cos(th4)
    big_r = math.sqrt(a * a + b * b)
    alpha = math.atan2(a, b)
    d1 = r33 + (d4 + d5) * math.cos(th3) + l5 * math.cos(th4) * math.sin(th3)
    if big_r == 0.0 or abs(r11 / big_r) > 1.0:
        return []
    root = math.acos(r11 / big_r)
    return [np.array([d1, alpha + root, th3, th4]), np.array([d1, alpha - root, th3, th4])]


# ----------------------------------------------------------------------------------------------------
# agreement with Pinocchio and MuJoCo (through armlab's URDF and MJCF exports)


class _Pinocchio:
    """Pinocchio loading ``armlab.io.urdf.to_urdf(robot)``, in armlab's joint order and frame 0."""

    name = "Pinocchio"

    def __init__(self, robot: Any) -> None:
        import pinocchio as pin

        from armlab.io.urdf import to_urdf

        self.pin = pin
        self.version = str(getattr(pin, "__version__", "?"))
        self.model = pin.buildModelFromXML(to_urdf(robot))
        self.data = self.model.createData()
        base = self.model.getFrameId("base")
        pin.framesForwardKinematics(self.model, self.data, pin.neutral(self.model))
        r_u0 = self.data.oMf[base].homogeneous[:3, :3]
        self.model.gravity.linear = r_u0 @ np.asarray(robot.gravity_vector, dtype=float)
        self.joints = [self.model.joints[self.model.getJointId(j)] for j in robot.joint_names]
        self.cols = [j.idx_v for j in self.joints]

    def _q(self, q: np.ndarray) -> np.ndarray:
        out = self.pin.neutral(self.model)
        for qi, j in zip(q, self.joints):
            if j.nq == 2:  # a continuous joint: (cos, sin)
                out[j.idx_q : j.idx_q + 2] = math.cos(qi), math.sin(qi)
            else:
                out[j.idx_q] = qi
        return out

    def _v(self, v: np.ndarray) -> np.ndarray:
        out = np.zeros(self.model.nv)
        out[self.cols] = v
        return out

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        m = np.asarray(self.pin.crba(self.model, self.data, self._q(q)))
        m = np.triu(m) + np.triu(m, 1).T
        return m[np.ix_(self.cols, self.cols)]

    def rnea(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        tau = self.pin.rnea(self.model, self.data, self._q(q), self._v(qd), self._v(qdd))
        return np.asarray(tau)[self.cols]

    def gravity(self, q: np.ndarray) -> np.ndarray:
        g = self.pin.computeGeneralizedGravity(self.model, self.data, self._q(q))
        return np.asarray(g)[self.cols]

    def aba(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        qdd = self.pin.aba(self.model, self.data, self._q(q), self._v(qd), self._v(tau))
        return np.asarray(qdd)[self.cols]


class _Mujoco:
    """MuJoCo compiling ``armlab.io.mjcf.to_mjcf(robot)`` (its world frame is frame 0), with joint
    limits and actuators disabled: the free chain's dynamics."""

    name = "MuJoCo"

    def __init__(self, robot: Any) -> None:
        import mujoco

        from armlab.io.mjcf import to_mjcf

        self.mj = mujoco
        self.version = str(getattr(mujoco, "__version__", "?"))
        self.model = mujoco.MjModel.from_xml_string(to_mjcf(robot))
        off = mujoco.mjtDisableBit
        self.model.opt.disableflags |= int(off.mjDSBL_CONSTRAINT) | int(off.mjDSBL_ACTUATION)
        self.data = mujoco.MjData(self.model)
        ids = [
            mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in robot.joint_names
        ]
        if min(ids) < 0:
            raise KeyError(f"joints {robot.joint_names} not all in the MJCF export")
        self.qadr = [int(self.model.jnt_qposadr[j]) for j in ids]
        self.dadr = [int(self.model.jnt_dofadr[j]) for j in ids]

    def _set(self, q: np.ndarray, qd: Any = None, qdd: Any = None, tau: Any = None) -> None:
        d = self.data
        for arr in (d.qpos, d.qvel, d.qacc, d.qfrc_applied, d.ctrl):
            arr[:] = 0.0
        d.qpos[self.qadr] = q
        if qd is not None:
            d.qvel[self.dadr] = qd
        if qdd is not None:
            d.qacc[self.dadr] = qdd
        if tau is not None:
            d.qfrc_applied[self.dadr] = tau

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        mj, m, d = self.mj, self.model, self.data
        self._set(q)
        mj.mj_fwdPosition(m, d)
        full = np.zeros((m.nv, m.nv))
        try:
            mj.mj_fullM(m, d, full)  # MuJoCo >= 3.3: mj_fullM(m, d, dst)
        except TypeError:
            mj.mj_fullM(m, full, d.qM)  # older: mj_fullM(m, dst, qM)
        return full[np.ix_(self.dadr, self.dadr)]

    def rnea(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        self._set(q, qd, qdd)
        self.mj.mj_inverse(self.model, self.data)
        return self.data.qfrc_inverse[self.dadr].copy()

    def gravity(self, q: np.ndarray) -> np.ndarray:
        z = np.zeros(len(self.dadr))
        return self.rnea(q, z, z)

    def aba(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        self._set(q, qd, tau=tau)
        self.mj.mj_forward(self.model, self.data)
        return self.data.qacc[self.dadr].copy()


#: The quantities compared with the peers: name -> description.
AGREEMENT_QUANTITIES = {
    "M": "mass matrix M(q) (CRBA; MuJoCo mj_fullM)",
    "RNEA": "inverse dynamics τ = M q̈ + C q̇ + g",
    "g": "gravity torque g(q)",
    "ABA": "forward dynamics q̈ (articulated-body algorithm; MuJoCo mj_forward)",
}


def _random_states(robot: Any, count: int, seed: int) -> list[tuple[np.ndarray, ...]]:
    rng = np.random.default_rng(seed)
    qs = robot.random_q(count, seed=seed)
    out = []
    for q in qs:
        qd, qdd = rng.normal(size=robot.n), rng.normal(size=robot.n)
        tau = robot.rnea(q, np.zeros(robot.n), np.zeros(robot.n)) + rng.normal(size=robot.n) * 10.0
        out.append((q, qd, qdd, tau))
    return out


def measure_agreement(robot: Any, count: int = 100, seed: int = 0) -> dict[str, dict[str, Any]]:
    """armlab's dynamics against Pinocchio (loading armlab's URDF export) and MuJoCo (loading its
    MJCF export) on ``count`` random states (``q`` uniform within the limits, ``qd``, ``qdd`` standard
    normal, ``tau`` the gravity torque plus noise of 10 N m / N).

    Returns ``{engine: {"available": bool, "version": str, "reason": str, "M": err, "RNEA": err,
    "g": err, "ABA": err}}`` with ``err`` the largest ``max |armlab - peer| / max(1, max |peer|)`` over
    the states. An engine that is not installed (or fails to load the export) has ``available =
    False`` and the reason."""
    states = _random_states(robot, count, seed)
    out: dict[str, dict[str, Any]] = {}
    for cls in (_Pinocchio, _Mujoco):
        entry: dict[str, Any] = {"available": False, "version": "", "reason": ""}
        try:
            engine = cls(robot)
        except ImportError as e:
            entry["reason"] = f"not installed ({e.name or e})"
            out[cls.name] = entry
            continue
        except Exception as e:  # noqa: BLE001  (a peer that cannot load the export: say so)
            entry["reason"] = f"could not load armlab's export: {type(e).__name__}: {e}"
            out[cls.name] = entry
            continue
        errs = {k: 0.0 for k in AGREEMENT_QUANTITIES}
        for q, qd, qdd, tau in states:
            errs["M"] = max(errs["M"], _rel(robot.mass_matrix(q), engine.mass_matrix(q)))
            errs["RNEA"] = max(errs["RNEA"], _rel(robot.rnea(q, qd, qdd), engine.rnea(q, qd, qdd)))
            errs["g"] = max(errs["g"], _rel(robot.gravity(q), engine.gravity(q)))
            errs["ABA"] = max(
                errs["ABA"], _rel(robot.forward_dynamics(q, qd, tau), engine.aba(q, qd, tau))
            )
        entry.update(errs, available=True, version=engine.version, states=len(states))
        out[cls.name] = entry
    return out


# ----------------------------------------------------------------------------------------------------
# symbolic pieces


def _reduce_trig(expr: Any, q: Sequence[Any]) -> Any:
    """Exact simplification of a polynomial in sin/cos of ``q``: expand, then reduce modulo
    ``s_i^2 + c_i^2 - 1`` (a Groebner-basis remainder). Fast and exact for rational coefficients."""
    import sympy as sp

    s = [sp.Dummy(f"s{k}") for k in range(len(q))]
    c = [sp.Dummy(f"c{k}") for k in range(len(q))]
    fwd: dict[Any, Any] = {}
    for k, qk in enumerate(q):
        fwd[sp.sin(qk)] = s[k]
        fwd[sp.cos(qk)] = c[k]
    e = sp.expand(sp.expand_trig(expr)).xreplace(fwd)
    e = sp.expand(e)
    used = [k for k in range(len(q)) if e.has(s[k]) or e.has(c[k])]
    if used:
        ideal = [s[k] ** 2 + c[k] ** 2 - 1 for k in used]
        gens = [s[k] for k in used] + [c[k] for k in used]
        _, e = sp.reduced(e, ideal, *gens, order="grevlex")
    back = {v: k for k, v in fwd.items()}
    return e.xreplace(back)


@dataclass
class _Symbolic:
    """Everything derived with SymPy for the page."""

    chain: Any
    T0P: Any
    J: Any
    sigmas: dict[Any, list[tuple[tuple[int, int], Any]]]
    minors: list[tuple[tuple[int, int, int], Any]]
    reduced: Any  # SymbolicDynamics, report symbols
    full_M: Any
    full_C: Any
    full_g: Any
    full_q: tuple[Any, ...]
    full_qd: tuple[Any, ...]


def _derive(robot: Any) -> _Symbolic:
    import sympy as sp

    from armlab.symbolic import SymbolicChain
    from armlab.symbolic import report as rep
    from armlab.symbolic.dynamics import SymbolicDynamics

    chain = SymbolicChain.from_robot(robot, symbols=rep.SYMBOLS)
    T = chain.tool_transform()
    J = chain.jacobian("base")
    sigmas = rep.solve_undefined_sigmas(J.xreplace(dict(zip(chain.q, rep.Q))))
    jv = J[:3, :]
    minors = []
    for cols in ((1, 2, 3), (0, 1, 2), (0, 1, 3), (0, 2, 3)):
        minors.append((cols, sp.factor(sp.trigsimp(jv[:, list(cols)].det()))))
    reduced = SymbolicDynamics.from_robot(
        robot, symbols=_REDUCED_SYMBOLS, lock={"d1": 0, "theta2": 0}
    )
    reduced.mass_matrix()
    reduced.coriolis()
    reduced.gravity_torque()
    full = SymbolicDynamics.from_robot(robot, exact=True, simplify=False)
    q = full.q
    fm = full.mass_matrix().applyfunc(lambda e: _reduce_trig(e, q))
    fc = full.coriolis().applyfunc(lambda e: _reduce_trig(e, q))
    fg = full.gravity_torque().applyfunc(lambda e: _reduce_trig(e, q))
    return _Symbolic(chain, T, J, sigmas, minors, reduced, fm, fc, fg, q, full.qd)


def _report_reduced() -> tuple[Any, Any]:
    """The report's printed reduced M (2 x 2) and G (2 x 1), transcribed."""
    import sympy as sp

    t3, t4 = sp.symbols("theta3 theta4", real=True)
    s3, c3, s4, c4 = sp.sin(t3), sp.cos(t3), sp.sin(t4), sp.cos(t4)
    v = {k: sp.Symbol(k, real=True) for k in REDUCED_EXAMPLE}
    l3, d4, m1, m2, lg1, lg2 = (v[k] for k in ("l3", "d4", "m1", "m2", "lg1", "lg2"))
    i13, i21, i22, i23 = v["I13"], v["I21"], v["I22"], v["I23"]
    m11 = (
        i13
        + m2 * (d4 * c3 - l3 + lg2 * c4 * s3) ** 2
        + m1 * (l3 - lg1 * c3) ** 2
        + m2 * (d4 * s3 - lg2 * c3 * c4) ** 2
        + i22 * c4**2
        + i21 * s4**2
        + lg1**2 * m1 * s3**2
    )
    sigma1 = lg2 * m2 * s4 * (d4 - l3 * c3)
    M = sp.ImmutableMatrix([[m11, sigma1], [sigma1, m2 * lg2**2 + i23]])
    g0 = sp.Float(9.81, 3)
    G = sp.ImmutableMatrix(
        [
            [-g0 * m2 * (d4 * c3 + lg2 * c4 * s3) - g0 * lg1 * m1 * c3],
            [-g0 * lg2 * m2 * c3 * s4],
        ]
    )
    return M, G


# ----------------------------------------------------------------------------------------------------
# the sections


def _check_robot(robot: Any) -> None:
    fam = robot.ik_family
    if robot.n != 4 or robot.dh is None or fam is None or not robot.has_inertia:
        raise ArgumentError(
            f"{robot.name}: the report redoes the PRRR design report, so it needs a PRRR-family arm "
            "(4 joints: slide, turn about the slide, two revolute joints; a DH table and inertial "
            f"parameters); this robot is {robot!r}"
            + ("" if fam is not None else f" ({robot.ik_family_reason})")
        )


def _q_text(robot: Any, q: Sequence[float], digits: int = 4) -> str:
    parts = []
    for name, jt, v in zip(robot.joint_names, robot.joint_types, q):
        unit = "m" if jt == "prismatic" else "rad"
        parts.append(f"{_greek(name)} = {_f(v, digits)} {unit}")
    return ", ".join(parts)


def _greek(name: str) -> str:
    m = re.fullmatch(r"theta(\d+)", name)
    return f"θ<sub>{m.group(1)}</sub>" if m else re.sub(r"^([a-z])(\d+)$", r"\1<sub>\2</sub>", name)


def _section_summary(ctx: dict[str, Any]) -> str:
    robot = ctx["robot"]
    f = ctx["findings"]
    items = "\n".join(f"<li>{x}</li>" for x in f)
    return (
        f"<p>This page redoes, as software, the student design report <em>Designing, Modeling, "
        f"Control and Simulation of a 4 joint robot manipulator</em> (module ELE00150M, Robot "
        f"Kinematics and Dynamics): a {_esc(robot.n)}-joint PRRR arm with a vertical prismatic column "
        f"(d<sub>1</sub>), an arm turning about the column (θ<sub>2</sub>), a forearm turning about a "
        f"horizontal axis (θ<sub>3</sub>) and an L-shaped end effector rolling about the forearm "
        f"(θ<sub>4</sub>). The model is <code>{_esc(robot.name)}</code>"
        + (f" (<code>{_esc(robot.path.name)}</code>)" if robot.path else "")
        + ": the report's dimensions, DH table and PD gains, with every value the report leaves "
        "open chosen and documented in the model file. Each result below is derived again, not "
        "copied, and checked against an independent route; where the report differs, the page says "
        "so, with numbers.</p>\n"
        '<div class="findings"><h3 id="summary-findings">Key findings</h3>\n'
        f"<ul>\n{items}\n</ul></div>\n"
    )


def _shape_text(s: Any) -> str:
    d = s.dims
    mm = lambda x: f"{x * 1000:.0f}"  # noqa: E731
    if s.kind == "cylinder":
        return f"cylinder Ø{mm(2 * d['radius'])} × {mm(d['length'])}"
    if s.kind == "tube":
        return f"tube Ø{mm(2 * d['outer_radius'])}/Ø{mm(2 * d['inner_radius'])} × {mm(d['length'])}"
    if s.kind == "box":
        return "box " + " × ".join(mm(v) for v in d["size"])
    if s.kind == "hollow_box":
        return "hollow box " + " × ".join(mm(v) for v in d["size"]) + f", wall {mm(d['wall'])}"
    if s.kind == "sphere":
        return f"sphere Ø{mm(2 * d['radius'])}"
    return s.kind


def _section_design(ctx: dict[str, Any], page: _Page) -> str:
    from matplotlib.figure import Figure

    from armlab.model import design
    from armlab.viz import plot

    robot = ctx["robot"]
    out = [
        "<p>The report describes five bodies in its dimensions table: a fixed column, a sliding "
        "sleeve, an arm, a forearm and an L-shaped end effector. armlab builds each of them from "
        "geometric primitives (cylinders, tubes, boxes and hollow boxes) with a material, and "
        "computes every link's mass, centre of mass and inertia from them in closed form "
        "(<code>armlab.design</code>: the primitives' formulas, combined by the parallel-axis "
        "theorem). The report gives no masses or inertias at all; these are the design's.</p>\n"
    ]
    fig = Figure(figsize=(10.0, 5.2))
    poses = [("home", robot.pose("home") if "home" in robot.poses else np.zeros(robot.n))]
    other = np.array([0.45, 0.6, -1.1, 0.8])
    poses.append(("an arbitrary pose", other))
    for k, (label, q) in enumerate(poses):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        plot.draw_robot(
            robot, q, ax, legend=k == 0, view=(22.0, -58.0) if k == 0 else (24.0, -50.0)
        )
        ax.set_title(f"{label}: {plot.describe_q(robot, q)}", fontsize=8.5)
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.02, top=0.95, wspace=0.02)
    out.append(
        page.figure(
            fig,
            "fig-design",
            "The arm from its design geometry, placed by forward kinematics: the column and the "
            "floor plate (grey, fixed), the sleeve (link 1, moved by d<sub>1</sub>), the arm with its "
            "ring and θ<sub>3</sub> hub (link 2), the forearm with its θ<sub>4</sub> hub (link 3) and "
            "the L-shaped end effector (link 4). Left: the <code>home</code> pose; right: "
            f"{_q_text(robot, other, 2)}.",
        )
    )
    # shapes
    rows = []
    all_shapes = [("base (fixed)", "—", s) for s in robot.base_shapes]
    for i, link in enumerate(robot.links):
        for s in link.shapes:
            all_shapes.append((f"{i + 1}: {link.name}", robot.joint_names[i], s))
    for k, (where, _joint, s) in enumerate(all_shapes):
        mass = design.mass_properties(s).mass if s.inertial and s.density else float("nan")
        xyz = ", ".join(f"{v * 1000:.0f}".replace("-", "−") for v in s.xyz)
        rpy = ", ".join(f"{math.degrees(v):.0f}".replace("-", "−") for v in s.rpy)
        mat = s.material or (f"{s.density:g} kg/m³" if s.density else "—")
        mtext = _f(mass, 3) + " kg" if s.inertial else "drawn only"
        rows.append(
            f'<tr data-row="shape-{k}"><td>{_esc(where)}</td><td>{_esc(_shape_text(s))}</td>'
            f"<td>({xyz})</td><td>({rpy})</td><td>{_esc(mat)}</td>"
            + _td(s.density or float("nan"), f"{s.density:g}" if s.density else "—", "density")
            + _td(mass, mtext, "mass")
            + "</tr>"
        )
    out.append(page.h3("Bodies and shapes", "design-shapes"))
    out.append(
        page.table(
            "design-shapes-table",
            "Every shape of the design, in its link frame (modified DH): dimensions and position in "
            "mm, orientation as roll, pitch, yaw in degrees, material and density (kg/m³), mass. "
            "Each primitive is centred on its own origin with its long axis along its own z.",
            ["link", "shape (mm)", "position (mm)", "rpy (deg)", "material", "density", "mass"],
            rows,
        )
    )
    # mass properties
    rows = []
    for i, link in enumerate(robot.links):
        inertia = np.asarray(link.inertia)
        cells = [
            f'<tr data-link="{_esc(link.name)}"><td>{i + 1}</td><td>{_esc(link.name)}</td>'
            f"<td>{_greek(robot.joint_names[i])}</td>",
            _td(link.mass, _f(link.mass, 4), "mass"),
        ]
        for a, axis in enumerate("xyz"):
            cells.append(_td(link.com[a], _f(link.com[a], 4), f"com_{axis}"))
        for a, b, label in (
            (0, 0, "xx"),
            (1, 1, "yy"),
            (2, 2, "zz"),
            (0, 1, "xy"),
            (0, 2, "xz"),
            (1, 2, "yz"),
        ):
            cells.append(_td(inertia[a, b], _f(inertia[a, b], 5), f"I_{label}"))
        rows.append("".join(cells) + "</tr>")
    total = sum(link.mass for link in robot.links)
    rows.append(
        '<tr class="total" data-link="total"><td></td><td>moving links</td><td></td>'
        + _td(total, _f(total, 4), "mass")
        + '<td colspan="9"></td></tr>'
    )
    head = (
        '<tr><th rowspan="2">i</th><th rowspan="2">body</th><th rowspan="2">moved by</th>'
        '<th rowspan="2">mass (kg)</th><th colspan="3">centre of mass (m, frame i)</th>'
        '<th colspan="6">inertia about the CoM (kg m², frame-i axes)</th></tr>'
        "<tr><th>x</th><th>y</th><th>z</th><th>I<sub>xx</sub></th><th>I<sub>yy</sub></th>"
        "<th>I<sub>zz</sub></th><th>I<sub>xy</sub></th><th>I<sub>xz</sub></th><th>I<sub>yz</sub></th></tr>"
    )
    out.append(page.h3("Mass properties of the links", "design-mass"))
    out.append(
        page.table(
            "mass-properties",
            "Mass properties of each moving link (<code>robot.links[i]</code>), computed from its "
            "shapes. Link i is carried by joint i; its centre of mass and inertia are in link frame i.",
            [],
            rows,
            head_html=head,
            cls="compact",
        )
    )
    lens = _lengths(robot)
    mats = sorted({s.material for _, _, s in all_shapes if s.material})
    out.append(
        "<p>Values the report leaves open are armlab's design decisions, documented in the model "
        "file: the mapping of the dimensions table to the DH lengths "
        f"(l<sub>3</sub> = {_f(lens['l3'], 3)} m, d<sub>4</sub> = {_f(lens['d4'], 3)} m, "
        f"d<sub>5</sub> = {_f(lens['d5'], 3)} m, l<sub>5</sub> = {_f(lens['l5'], 3)} m), the base "
        f"height (frame 0 at {_f(robot.base[2, 3], 2)} m above the floor), the joint limits, the "
        f"materials ({_esc(', '.join(mats))}), the wall thicknesses of the hollow sections and the "
        "joint hubs.</p>\n"
    )
    return "".join(out)


def _angle_cell(v: float, key: str, symbolic: str | None = None) -> str:
    if symbolic is not None:
        return f'<td class="num" data-key="{key}" data-value="{_num(v)}">{symbolic}</td>'
    deg = math.degrees(v)
    text = f"{deg:.4g}°".replace("-", "−") if v != 0 else "0"
    return _td(v, text, key)


def _section_dh(ctx: dict[str, Any], page: _Page) -> str:
    from matplotlib.figure import Figure

    from armlab.viz import plot

    robot = ctx["robot"]
    rows = []
    for i, (row, name, jt) in enumerate(zip(robot.dh, robot.joint_names, robot.joint_types)):
        cells = [f'<tr data-joint="{_esc(name)}"><td>{i + 1}</td>']
        cells.append(_angle_cell(row.alpha, "alpha"))
        cells.append(_td(row.a, _f(row.a, 3) if row.a else "0", "a"))
        if jt == "prismatic":
            cells.append(_td(row.d, f"<i>{_greek(name)}</i>", "d"))
            cells.append(_angle_cell(row.theta, "theta"))
        else:
            cells.append(_td(row.d, _f(row.d, 3) if row.d else "0", "d"))
            cells.append(_angle_cell(row.theta, "theta", f"<i>{_greek(name)}</i>"))
        cells.append(_td(row.offset, _f(row.offset, 3) if row.offset else "0", "offset"))
        cells.append(f"<td>{jt}</td>")
        lo, hi = robot.limits[i]
        if jt == "prismatic":
            lim = f"{_f(lo, 2)} … {_f(hi, 2)} m"
        else:
            lim = f"{_f(math.degrees(lo), 0)}° … {_f(math.degrees(hi), 0)}°"
        cells.append(
            f'<td class="num" data-key="limits" data-value="{_num(lo)} {_num(hi)}">{lim}</td>'
        )
        cells.append(
            _td(robot.velocity_limits[i], _g(robot.velocity_limits[i], 3), "velocity_limit")
        )
        cells.append(_td(robot.effort_limits[i], _g(robot.effort_limits[i], 4), "effort_limit"))
        rows.append("".join(cells) + "</tr>")
    head = (
        "<tr><th>i</th><th>α<sub>i−1</sub></th><th>a<sub>i−1</sub> (m)</th><th>d<sub>i</sub> (m)</th>"
        "<th>θ<sub>i</sub></th><th>offset</th><th>joint</th><th>limits</th>"
        "<th>velocity limit (m/s, rad/s)</th><th>effort limit (N, N m)</th></tr>"
    )
    out = [
        f"<p>The report's DH table uses the <b>{_esc(robot.convention)}</b> (Craig) convention, "
        + _math(
            "<msub><mi>T</mi><mrow><mi>i</mi><mo>−</mo><mn>1</mn><mo>,</mo><mi>i</mi></mrow></msub>",
            "=",
            "<mi>RotX</mi>",
            "(",
            "<msub><mi>α</mi><mrow><mi>i</mi><mo>−</mo><mn>1</mn></mrow></msub>",
            ")",
            "<mi>TransX</mi>",
            "(",
            "<msub><mi>a</mi><mrow><mi>i</mi><mo>−</mo><mn>1</mn></mrow></msub>",
            ")",
            "<mi>RotZ</mi>",
            "(",
            "<msub><mi>θ</mi><mi>i</mi></msub>",
            ")",
            "<mi>TransZ</mi>",
            "(",
            "<msub><mi>d</mi><mi>i</mi></msub>",
            ")",
            display=False,
        )
        + ": "
        "joint i moves about or along z<sub>i</sub> through the origin of frame i. armlab's table is "
        "the report's, with its symbolic lengths given the design's values. The joint limits are "
        "armlab's (the report gives none).</p>\n",
        page.table(
            "dh-table",
            "The modified DH table (<code>robot.dh</code>) and the joint limits.",
            [],
            rows,
            head_html=head,
        ),
    ]
    t = robot.tool
    out.append(
        "<p>The tool point P is fixed in frame 4: "
        + _math(
            _msub("T", "4P"),
            "=",
            "<mi>Trans</mi>",
            "(",
            _mi_sub("l", "5"),
            ",",
            "<mn>0</mn>",
            ",",
            _mi_sub("d", "5"),
            ")",
            "=",
            "<mi>Trans</mi>",
            "(",
            f"<mn>{_g(t[0, 3], 4)}</mn>",
            ",",
            f"<mn>{_g(t[1, 3], 4)}</mn>",
            ",",
            f"<mn>{_g(t[2, 3], 4)}</mn>",
            ")",
            display=False,
        )
        + " m"
        + ("" if np.allclose(t[:3, :3], np.eye(3)) else " (with a rotation)")
        + ".</p>\n"
    )
    fig = Figure(figsize=(10.0, 5.4))
    for k, q in enumerate(
        (robot.pose("home") if "home" in robot.poses else np.zeros(robot.n), np.array(EXAMPLE_Q))
    ):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        plot.draw_robot(
            robot,
            q,
            ax,
            frames=True,
            frame_scale=0.2,
            alpha=0.35,
            legend=k == 0,
            view=(22.0, -58.0) if k == 0 else (20.0, -35.0),
        )
        ax.set_title(plot.describe_q(robot, q), fontsize=8.5)
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.02, top=0.95, wspace=0.02)
    out.append(
        page.figure(
            fig,
            "fig-frames",
            "The modified-DH frames 0 … 4 and the tool frame P (x red, y green, z blue; 0.2 m long) "
            "over the arm drawn translucent. Frames 1 and 2 share their origin at the top of the "
            "sleeve. Left: <code>home</code>; right: the example configuration q = "
            f"({', '.join(_f(v, 1) for v in EXAMPLE_Q)}) used throughout this page.",
        )
    )
    return "".join(out)


def _section_fk(ctx: dict[str, Any], page: _Page) -> str:
    robot, sym = ctx["robot"], ctx["sym"]
    q = sym.chain.q
    T = _short_trig(sym.T0P, q)
    out = [
        "<p>armlab derives the forward kinematics symbolically from the DH table "
        "(<code>armlab.symbolic.SymbolicChain</code>, which never calls the compiled core), with "
        "the report's symbols l<sub>3</sub>, d<sub>4</sub>, l<sub>5</sub>, d<sub>5</sub> kept. "
        "Below, s<sub>i</sub> = sin θ<sub>i</sub> and c<sub>i</sub> = cos θ<sub>i</sub>.</p>\n",
        _math(_msub("T", "0P"), "=", T, cls="small"),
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
        f'<span class="num" data-key="fk-report-error" data-value="{_num(fk_err)}">{_e(fk_err)}</span>. '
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
            + "".join(_td(Tn[r, c], _f(Tn[r, c], 6), f"T{r + 1}{c + 1}") for c in range(4))
            + "</tr>"
        )
    out.append(
        page.table(
            "fk-example",
            f"T<sub>0P</sub> = <code>robot.fk(q)</code> at the example q = ({_q_text(robot, qx, 1)}) "
            "(m).",
            ["", "", "", ""],
            rows,
            cls="matrix",
            head_html="",
        )
    )
    return "".join(out)


def _section_jacobian(ctx: dict[str, Any], page: _Page) -> str:
    import sympy as sp

    from armlab.symbolic import report as rep

    robot, sym = ctx["robot"], ctx["sym"]
    q = sym.chain.q
    J = _short_trig(sym.J, q)
    out = [
        "<p>The geometric Jacobian of the tool point P in base axes, linear rows first "
        "(<code>robot.jacobian(q)</code>, <code>SymbolicChain.jacobian()</code>): column i is "
        "[z<sub>i</sub>; 0] for the prismatic joint and [z<sub>i</sub> × (p<sub>P</sub> − "
        "o<sub>i</sub>); z<sub>i</sub>] for a revolute one, exactly the report's method.</p>\n",
        _math("<mi>J</mi>", "=", J, cls="small"),
    ]
    out.append(page.h3("The report's σ₇ and σ₈", "jacobian-sigmas"))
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
        _math(
            _msub("J", "13"),
            "=",
            _short_trig(p13, qr),
            "<mspace width='2em'/>",
            s6,
            "=",
            _short_trig(sig6, qr),
        )
    )
    out.append(_math(_msub("J", "14"), "=", _short_trig(printed[0, 3], qr)))
    out.append(
        "<p>Solving each printed entry for its unknown so that it equals the correct geometric "
        "Jacobian (<code>armlab.symbolic.report.solve_undefined_sigmas</code>, run for this page) "
        "gives one value per unknown, the same from every entry that contains it:</p>\n"
    )
    for s, name in ((rep.sigma7, "σ7"), (rep.sigma8, "σ8")):
        sols = sym.sigmas[s]
        where = ", ".join(f"J({r + 1},{c + 1})" for (r, c), _ in sols)
        unique = len({sp.srepr(v) for _, v in sols}) == 1
        out.append(_math(s, "=", _short_trig(sols[0][1], qr)))
        out.append(
            f'<p class="eq-note">{name[0]}<sub>{name[1]}</sub>: from {where}'
            + (", all equal." if unique else ", which do not agree.")
            + "</p>\n"
        )
    lens = _lengths(robot)
    qx = np.array(EXAMPLE_Q)
    subs = {rep.d1: qx[0], rep.theta2: qx[1], rep.theta3: qx[2], rep.theta4: qx[3]}
    subs.update({rep.l3: lens["l3"], rep.d4: lens["d4"], rep.l5: lens["l5"], rep.d5: lens["d5"]})
    s7 = float(rep.SIGMA7.xreplace(subs))
    s8 = float(rep.SIGMA8.xreplace(subs))
    out.append(
        "<p>Geometrically, σ<sub>7</sub> is the height of the wrist origin O<sub>4</sub> above P, and "
        "σ<sub>6</sub> = d<sub>4</sub> c<sub>3</sub> + σ<sub>7</sub> the height of O<sub>3</sub> above P. "
        f'At the example configuration σ<sub>7</sub> = <span class="num" data-key="sigma7" '
        f'data-value="{_num(s7)}">{_f(s7, 6)}</span> m and σ<sub>8</sub> = <span class="num" '
        f'data-key="sigma8" data-value="{_num(s8)}">{_f(s8, 6)}</span> m. With them the report\'s '
        "Jacobian equals armlab's (max difference over the samples: "
        f'<span class="num" data-key="jacobian-report-error" data-value="{_num(ctx["j_report_err"])}">'
        f"{_e(ctx['j_report_err'])}</span>); read with σ<sub>7</sub> = σ<sub>8</sub> = 0 it is wrong "
        f'by up to <span class="num" data-key="jacobian-sigma-zero-error" '
        f'data-value="{_num(ctx["j_zero_err"])}">{_f(ctx["j_zero_err"], 3)}</span> m/rad at the '
        "example.</p>\n"
    )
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
            + "".join(_td(Jn[r, c], _f(Jn[r, c], 6), f"J{r + 1}{c + 1}") for c in range(4))
            + "</tr>"
        )
    out.append(
        page.table(
            "jacobian-example",
            "The Jacobian <code>robot.jacobian(q)</code> at the example configuration: linear rows in "
            "m/s per unit joint rate, angular rows in rad/s.",
            [""] + [_greek(n) for n in robot.joint_names],
            rows,
        )
    )
    return "".join(out)


def _section_ik(ctx: dict[str, Any], page: _Page) -> str:
    import sympy as sp

    robot = ctx["robot"]
    lens = _lengths(robot)
    r = {k: sp.Symbol(k, real=True) for k in ("r11", "r13", "r23", "r31", "r32", "r33")}
    px, py, pz = sp.symbols("p_x p_y p_z", real=True)
    sg = sp.Symbol("sigma", real=True)
    t2, t3, t4, d1 = sp.symbols("theta2 theta3 theta4 d1", real=True)
    l3, d4, d5, l5 = sp.symbols("l3 d4 d5 l5", real=True)
    out = [
        "<p>The rotation of T<sub>0P</sub> is a product of three turns: with F = RotX(180°), "
        "R F = Rz(θ<sub>2</sub>) Ry(θ<sub>3</sub>) Rz(−θ<sub>4</sub>), Z-Y-Z Euler angles. <b>The "
        "orientation alone fixes θ<sub>2</sub>, θ<sub>3</sub> and θ<sub>4</sub></b> (two branches, "
        "the sign σ of sin θ<sub>3</sub>); the position then fixes d<sub>1</sub> and must satisfy "
        "two more equations with no unknown left. A 4-joint arm reaches a 4-dimensional set of the "
        "6-dimensional poses, so almost every pose a user types is unreachable, and an inverse "
        "kinematics must say so. The correct closed form (<code>robot.ik</code>, the Rust solver "
        "<code>armlab_core::ik::prrr</code>), with r<sub>ij</sub> the entries of T<sub>0P</sub>:</p>\n",
        _math(t3, "=", sp.atan2(sg * sp.sqrt(r["r13"] ** 2 + r["r23"] ** 2), -r["r33"])),
        _math(
            t2,
            "=",
            sp.atan2(-sg * r["r23"], -sg * r["r13"]),
            "<mspace width='2em'/>",
            t4,
            "=",
            sp.atan2(sg * r["r32"], -sg * r["r31"]),
        ),
        _math(d1, "=", pz + (d4 + d5) * sp.Symbol("c3") + l5 * sp.Symbol("s3") * sp.Symbol("c4")),
        _math(
            sp.Matrix([px, py]),
            "=",
            "<mi>Rz</mi>",
            "(",
            t2,
            ")",
            sp.Matrix(
                [
                    l3 + l5 * sp.Symbol("c3") * sp.Symbol("c4") - (d4 + d5) * sp.Symbol("s3"),
                    -l5 * sp.Symbol("s4"),
                ]
            ),
            "<mspace width='1em'/>",
            "<mtext>(the reachability check)</mtext>",
        ),
        "<p>Equivalently, the point O<sub>3</sub> = p − R (l<sub>5</sub>, 0, d<sub>4</sub> + "
        "d<sub>5</sub>), where the θ<sub>3</sub> axis meets the roll axis, must lie on the circle of "
        f"radius l<sub>3</sub> = {_f(lens['l3'], 3)} m about the column, at the azimuth θ<sub>2</sub> "
        "of one branch.</p>\n",
    ]
    out.append(page.h3("The report's formulas", "ik-report-formulas"))
    acos = sp.acos
    rows = [
        (
            "θ<sub>3</sub>",
            _math(sp.pi - acos(r["r33"]), display=False),
            _math(sp.atan2(sg * sp.sqrt(r["r13"] ** 2 + r["r23"] ** 2), -r["r33"]), display=False),
            "one branch only (sin θ<sub>3</sub> ≥ 0), and it loses the sign",
        ),
        (
            "θ<sub>4</sub>",
            _math(sp.atan2(-r["r32"], r["r31"]), display=False),
            _math(sp.atan2(sg * r["r32"], -sg * r["r31"]), display=False),
            "sin θ<sub>3</sub> does not cancel in atan2: right only when sin θ<sub>3</sub> &lt; 0",
        ),
        (
            "θ<sub>2</sub>",
            _math("<mi>α</mi>", "±", acos(r["r11"] / sp.Symbol("R")), display=False),
            _math(sp.atan2(-sg * r["r23"], -sg * r["r13"]), display=False),
            "two roots from r<sub>11</sub> alone; one reproduces r<sub>21</sub>, the other is spurious",
        ),
        (
            "d<sub>1</sub>",
            _math(
                r["r33"] + (d4 + d5) * sp.Symbol("c3") + l5 * sp.Symbol("c4") * sp.Symbol("s3"),
                display=False,
            ),
            _math(
                pz + (d4 + d5) * sp.Symbol("c3") + l5 * sp.Symbol("c4") * sp.Symbol("s3"),
                display=False,
            ),
            "uses the rotation entry r<sub>33</sub> instead of the height p<sub>z</sub>",
        ),
    ]
    trs = [
        f'<tr data-row="{_strip_tags(a)}"><td>{a}</td><td>{b}</td><td>{c}</td><td>{d}</td></tr>'
        for a, b, c, d in rows
    ]
    out.append(
        page.table(
            "ik-formulas",
            "The report's inverse kinematics against the correct closed form (σ = ±1 the branch). "
            "The report's formulas never read p<sub>x</sub> or p<sub>y</sub>, so they never check "
            "reachability: every target with the same orientation gets the same answer.",
            ["joint", "report", "correct", "what is wrong"],
            trs,
        )
    )
    # round trip on a reachable pose
    qx = np.array(EXAMPLE_Q)
    Tx = robot.fk(qx)
    res = robot.ik(Tx)
    out.append(page.h3("A reachable pose", "ik-reachable"))
    rep_x = report_ik_procedure(Tx, lens["l5"], lens["d4"], lens["d5"])
    rows = []
    for k, sol in enumerate(res.solutions):
        dp, dr = _pose_error(Tx, robot.fk(sol))
        rows.append(
            f'<tr data-row="armlab-{k}"><td>armlab <code>robot.ik</code>, solution {k + 1}</td>'
            + "".join(_td(v, _f(v, 6), robot.joint_names[j]) for j, v in enumerate(sol))
            + _td(dp, _e(dp), "position_error")
            + _td(dr, _e(dr), "orientation_error")
            + "</tr>"
        )
    for k, a in enumerate(rep_x):
        dp, dr = _pose_error(Tx, robot.fk(a))
        rows.append(
            f'<tr data-row="report-{k}"><td>report\'s procedure, root {k + 1}</td>'
            + "".join(_td(v, _f(v, 6), robot.joint_names[j]) for j, v in enumerate(a))
            + _td(dp, _f(dp, 3), "position_error")
            + _td(dr, _f(dr, 3), "orientation_error")
            + "</tr>"
        )
    out.append(
        "<p>Take the pose the arm has at the example configuration q = "
        f"({_q_text(robot, qx, 1)}), T = <code>robot.fk(q)</code>. armlab returns "
        f"<b>{len(res.solutions)}</b> solution(s) within the limits "
        f"(<code>success = {res.success}</code>); the other branch meets the orientation but misses "
        "the position. The report's procedure, evaluated literally, returns the wrong branch of "
        "θ<sub>3</sub> and a d<sub>1</sub> computed from a rotation entry:</p>\n"
    )
    out.append(
        page.table(
            "ik-reachable-table",
            "Inverse kinematics of a reachable pose: joint values (m, rad) and the error of the pose "
            "each answer reaches (position m, orientation rad).",
            ["answer"]
            + [_greek(n) for n in robot.joint_names]
            + ["position error", "orientation error"],
            rows,
        )
    )
    # the report's worked example
    out.append(page.h3("The report's worked example", "ik-worked-example"))
    Tw = np.array(REPORT_IK_TARGET)
    resw = ctx["ik_worked"]
    answers = report_ik_procedure(Tw, lens["l5"], lens["d4"], lens["d5"])
    mat_rows = "".join(
        "<tr>" + "".join(f"<td>{_f(Tw[i, j], 1)}</td>" for j in range(4)) + "</tr>"
        for i in range(4)
    )
    out.append(
        "<p>The report's target is p = (0.3, 0.1, 0.2) m with the orientation below (a proper "
        "rotation, det +1):</p>\n"
        f'<div class="table-wrap"><table class="matrix small" id="ik-target"><tbody>{mat_rows}</tbody></table></div>\n'
    )
    rows = []
    for k, printed in enumerate(REPORT_IK_PRINTED):
        dp, dr = _pose_error(Tw, robot.fk(np.array(printed)))
        rows.append(
            f'<tr data-row="printed-{k}"><td>report, as printed ({k + 1})</td>'
            + "".join(_td(v, _f(v, 4), robot.joint_names[j]) for j, v in enumerate(printed))
            + _td(dp, _f(dp, 3), "position_error")
            + _td(dr, _f(dr, 4), "orientation_error")
            + "</tr>"
        )
    for k, a in enumerate(answers):
        dp, dr = _pose_error(Tw, robot.fk(a))
        rows.append(
            f'<tr data-row="procedure-{k}"><td>report\'s procedure, run here ({k + 1})</td>'
            + "".join(_td(v, _f(v, 4), robot.joint_names[j]) for j, v in enumerate(a))
            + _td(dp, _f(dp, 3), "position_error")
            + _td(dr, _f(dr, 4), "orientation_error")
            + "</tr>"
        )
    out.append(
        page.table(
            "ik-report-answers",
            "The report's answer to its worked example and the pose it really reaches "
            "(<code>robot.fk</code>): position error (m) and orientation error (rad). Run in float64 "
            "the report's formulas reproduce its printed angles; its θ<sub>2</sub> values are rounding "
            "noise (R ≈ 1e−16 there), and its printed d<sub>1</sub> does not follow from its own "
            f"formula with l<sub>5</sub> = {_f(lens['l5'], 2)} m.",
            ["answer"]
            + [_greek(n) for n in robot.joint_names]
            + ["position error", "orientation error"],
            rows,
        )
    )
    rows = []
    for k, c in enumerate(resw.candidates):
        cells = [
            f'<tr data-row="candidate-{k}"><td title="{_esc(c.note)}">{_short_note(c.note)}</td>'
        ]
        cells += [_td(v, _f(v, 4), robot.joint_names[j]) for j, v in enumerate(c.q)]
        cells += [
            _td(v, _f(v, 4), f"residual_{a}")
            for a, v in zip(("x", "y", "z", "rx", "ry", "rz"), c.residual)
        ]
        cells.append(_td(c.position_error, _f(c.position_error, 4), "position_error"))
        cells.append(_td(c.orientation_error, _f(c.orientation_error, 4), "orientation_error"))
        cells.append(f'<td data-key="within_limits">{"yes" if c.within_limits else "no"}</td>')
        rows.append("".join(cells) + "</tr>")
    head = (
        '<tr><th rowspan="2">candidate</th>'
        + f'<th colspan="{robot.n}">q (m, rad)</th><th colspan="6">residual target − reached (m, rad)</th>'
        + '<th rowspan="2">position error (m)</th><th rowspan="2">orientation error (rad)</th>'
        + '<th rowspan="2">within limits</th></tr><tr>'
        + "".join(f"<th>{_greek(n)}</th>" for n in robot.joint_names)
        + "<th>x</th><th>y</th><th>z</th><th>r<sub>x</sub></th><th>r<sub>y</sub></th><th>r<sub>z</sub></th></tr>"
    )
    o3 = Tw[:3, 3] - Tw[:3, :3] @ np.array([lens["l5"], 0.0, lens["D"]])
    rad = float(np.hypot(o3[0], o3[1]))
    out.append(
        "<p><b>The target is unreachable.</b> Its roll axis (column 3 of R) is horizontal, so "
        "θ<sub>3</sub> = ±90°; meeting the orientation exactly, the θ<sub>3</sub> axis would have to "
        f"pass through O<sub>3</sub> = ({', '.join(_f(v, 3) for v in o3)}) m, "
        f'<span class="num" data-key="o3-radius" data-value="{_num(rad)}">{_f(rad, 4)}</span> m from '
        f"the column, but it is always l<sub>3</sub> = {_f(lens['l3'], 3)} m from it. "
        f"<code>robot.ik(T)</code> answers <code>success = {resw.success}</code> with "
        f"{len(resw.solutions)} solutions, and lists every candidate it considered with its "
        "residual:</p>\n"
    )
    out.append(
        page.table(
            "ik-candidates",
            "armlab's candidates for the report's worked example (<code>robot.ik(T).candidates</code>): "
            "both branches (and whole-turn copies) meet the orientation and miss the position; the "
            "last is the nearest candidate moved into the joint limits, which <code>res.q</code> "
            "returns.",
            [],
            rows,
            head_html=head,
            cls="compact",
        )
    )
    out.append(f'<blockquote class="reason" id="ik-reason">{_esc(resw.reason)}</blockquote>\n')
    return "".join(out)


def _short_note(note: str) -> str:
    """An IK candidate's note, briefly: the branch sign or what was done to it."""
    if "moved into the joint limits" in note:
        return "nearest, moved into the limits"
    m = re.search(r"branch sin\([^)]*\) ([<>]) 0", note)
    if m:
        return "branch σ = " + ("+1" if m.group(1) == ">" else "−1")
    return _esc(note)


def _singular_families(robot: Any) -> list[dict[str, Any]]:
    """The three singular families of the tool-point Jacobian rows of a PRRR-family arm (from the
    factorised 3 x 3 minors, with l3, l5 != 0), each with its solutions (theta3, theta4) in one turn
    and a representative configuration, checked numerically: ``sigma_min``, ``rank`` of
    ``robot.jacobian(q)[:3]``, ``within`` the joint limits."""
    lens = _lengths(robot)
    big_d, l3, l5 = lens["D"], lens["l3"], lens["l5"]
    d1 = float(np.clip(0.3, *robot.limits[0]))
    t2 = float(np.clip(0.3, *robot.limits[1]))

    def wrap(a: float) -> float:
        return (a + math.pi) % (2 * math.pi) - math.pi

    level = []  # h = D c3 + l5 s3 c4 = 0 with s4 = 0 (c4 = +1 or -1)
    for c4, t4 in ((1.0, 0.0), (-1.0, math.pi)):
        base = math.atan2(-big_d, c4 * l5)
        level += [(wrap(base), t4), (wrap(base + math.pi), t4)]
    sideways = [
        (t3, t4) for t3 in (-math.pi / 2, math.pi / 2) for t4 in (-math.pi / 2, math.pi / 2)
    ]
    radial = []
    if abs(l3 / big_d) <= 1:
        a = math.asin(l3 / big_d)
        radial = [(wrap(t3), t4) for t3 in (a, math.pi - a) for t4 in (-math.pi / 2, math.pi / 2)]
    fams = [
        dict(
            key="level",
            html="θ<sub>4</sub> = 0 or 180° and h = D c<sub>3</sub> + l<sub>5</sub> s<sub>3</sub> "
            "c<sub>4</sub> = 0",
            solutions=level,
            meaning="the L offset lies in the arm's vertical plane and P is level with the "
            "θ<sub>3</sub> axis: θ<sub>3</sub> moves P vertically, as d<sub>1</sub> does, and "
            "θ<sub>2</sub>, θ<sub>4</sub> both move it sideways; nothing moves it radially",
        ),
        dict(
            key="sideways",
            html="θ<sub>3</sub> = ±90° and θ<sub>4</sub> = ±90°",
            solutions=sideways,
            meaning="forearm horizontal, L offset sideways: d<sub>1</sub>, θ<sub>3</sub> and "
            "θ<sub>4</sub> all move P vertically",
        ),
        dict(
            key="radial",
            html="θ<sub>4</sub> = ±90° and s<sub>3</sub> = l<sub>3</sub> / D",
            solutions=radial,
            meaning="P has no radial offset in the arm's plane (it is l<sub>5</sub> from the "
            "column axis, to the side): every joint moves it within one vertical plane, "
            "θ<sub>3</sub> and θ<sub>4</sub> along the same line",
        ),
    ]
    for f in fams:
        qs = [np.array([d1, t2, t3, t4]) for t3, t4 in f["solutions"]]
        f["within_all"] = [bool(robot.within_limits(q)) for q in qs]
        inside = [q for q, ok in zip(qs, f["within_all"]) if ok]
        f["q"] = inside[0] if inside else (qs[0] if qs else np.full(robot.n, np.nan))
        f["within"] = bool(inside)
        if qs:
            sv = np.linalg.svd(robot.jacobian(f["q"])[:3], compute_uv=False)
            f["sigma_min"] = float(sv[-1])
            f["rank"] = int(np.sum(sv > 1e-9 * max(1.0, sv[0])))
        else:
            f["sigma_min"], f["rank"] = float("nan"), 3
    return fams


def _section_singularities(ctx: dict[str, Any], page: _Page) -> str:
    from armlab import workspace
    from armlab.viz import plot

    robot, sym = ctx["robot"], ctx["sym"]
    q = sym.chain.q
    out = [
        "<p>The tool point's velocity is v = J<sub>v</sub> q̇ with J<sub>v</sub> the first three "
        "rows (3 × 4). It loses rank, and the tool cannot move in some direction however the joints "
        "turn, exactly where all four of its 3 × 3 minors vanish. Derived for this page and "
        "factorised (columns named by the joints they keep; D = d<sub>4</sub> + d<sub>5</sub>):</p>\n"
    ]
    names = sym.chain.joint_names
    for cols, m in sym.minors:
        label = ", ".join(names[c].replace("theta", "θ") for c in cols)
        out.append(
            _math(
                f"<msub><mi>Δ</mi><mrow><mtext>{_esc(label)}</mtext></mrow></msub>",
                "=",
                _short_trig(m, q),
            )
        )
    fams = ctx["singular"]
    rows = []
    for f in fams:
        sols = ", ".join(
            ("<b>" if ok else "")
            + f"({_f(math.degrees(t3), 1)}°, {_f(math.degrees(t4), 0)}°)"
            + ("</b>" if ok else "")
            for (t3, t4), ok in zip(f["solutions"], f["within_all"])
        )
        rows.append(
            f'<tr data-row="{f["key"]}"><td>{f["html"]}</td><td>{sols or "none"}</td>'
            + "".join(_td(v, _f(v, 4), robot.joint_names[j]) for j, v in enumerate(f["q"]))
            + _td(f["sigma_min"], _e(f["sigma_min"]), "sigma_min")
            + _td(f["rank"], str(f["rank"]), "rank")
            + f"<td>{f['meaning']}</td></tr>"
        )
    out.append(
        "<p>With l<sub>3</sub> ≠ 0 and l<sub>5</sub> ≠ 0, Δ<sub>θ2,θ3,θ4</sub> = 0 needs "
        "θ<sub>4</sub> ∈ {0, ±90°, 180°}, and the others then leave exactly three families. Each is "
        "checked numerically at a representative configuration (smallest singular value of "
        "<code>robot.jacobian(q)[:3]</code>):</p>\n"
    )
    out.append(
        page.table(
            "singular-families",
            "The singular configurations of the tool-point Jacobian rows: every solution in one turn, "
            "and a representative configuration of each family (within the limits where one is; "
            "θ<sub>2</sub> and d<sub>1</sub> do not matter: they move the whole arm rigidly) with the "
            "smallest singular value and the rank of <code>robot.jacobian(q)[:3]</code> there.",
            ["family", "(θ<sub>3</sub>, θ<sub>4</sub>) in one turn; bold: within the limits"]
            + [_greek(n) for n in robot.joint_names]
            + ["σ<sub>min</sub>", "rank", "meaning"],
            rows,
            cls="compact",
        )
    )
    count = 30_000 if page.quick else 200_000
    mmap = workspace.manipulability_map(
        robot, "rz", count=count, seed=0, cell=0.05 if page.quick else None
    )
    ctx["mmap"] = mmap
    fig = plot.plot_manipulability_map(robot, mmap, threshold=0.02)
    near = int(np.sum(mmap.sigma_min < 0.02))
    out.append(
        page.figure(
            fig,
            "fig-manipulability",
            "Manipulability over (radius from the column axis, height): for each cell the largest "
            "Yoshikawa measure w = σ<sub>1</sub> σ<sub>2</sub> σ<sub>3</sub> of the tool-point rows among "
            f'<span data-key="manipulability-samples" data-value="{count}">{count:,}</span> configurations '
            "drawn uniformly within the joint limits; d<sub>1</sub> and θ<sub>2</sub> do not change w, so "
            "this side view is the whole story. Crosses: the "
            f'<span data-key="near-singular" data-value="{near}">{near:,}</span> samples with '
            "σ<sub>min</sub> &lt; 0.02 (m/s per unit joint rate).",
        )
    )
    out.append(
        "<p>The orientation is another matter: at θ<sub>3</sub> = 0 the roll axis is vertical, "
        "parallel to the θ<sub>2</sub> axis, and the angular rows lose a direction; this is the "
        "inverse kinematics' vertical-roll-axis case, where only θ<sub>2</sub> ∓ θ<sub>4</sub> is "
        "fixed by the orientation (and then the position of O<sub>3</sub> fixes θ<sub>2</sub>).</p>\n"
    )
    return "".join(out)


def _section_dynamics(ctx: dict[str, Any], page: _Page) -> str:
    import sympy as sp

    robot, sym = ctx["robot"], ctx["sym"]
    dyn = sym.reduced
    qr = dyn.q

    def show(e: Any) -> Any:
        return _short_trig(_decimal_rationals(e), qr)

    out = [
        "<p>Equation of motion: τ = M(q) q̈ + C(q, q̇) q̇ + g(q), with g the torque that holds the arm "
        "still and C the Christoffel-consistent Coriolis matrix (so Ṁ − 2C is skew-symmetric). "
        "armlab's core computes them by recursive algorithms (RNEA, CRBA, ABA); "
        "<code>armlab.symbolic.dynamics.SymbolicDynamics</code> derives them independently by the "
        "Euler–Lagrange route (CoM Jacobians, M = Σ m J<sub>v</sub><sup>T</sup>J<sub>v</sub> + "
        "J<sub>ω</sub><sup>T</sup> R I R<sup>T</sup> J<sub>ω</sub>, Christoffel symbols, g = ∂V/∂q).</p>\n"
    ]
    out.append(page.h3("The report's reduced model (its “2D case”)", "dynamics-reduced"))
    out.append(
        "<p>The report holds d<sub>1</sub> = θ<sub>2</sub> = 0 and lets θ<sub>3</sub>, θ<sub>4</sub> "
        "move, with its simplified bodies: the forearm (mass m<sub>1</sub>, CoM l<sub>g1</sub> along "
        "its axis y<sub>3</sub>, inertia diag(I<sub>11</sub>, I<sub>12</sub>, I<sub>13</sub>)) and the "
        "end effector (m<sub>2</sub>, CoM l<sub>g2</sub> along x<sub>4</sub>, diag(I<sub>21</sub>, "
        "I<sub>22</sub>, I<sub>23</sub>)). Derived with these symbols (gravity along the column, "
        "−z<sub>0</sub>):</p>\n"
    )
    out.append(_math("<mi>M</mi>", "=", show(dyn.mass_matrix())))
    out.append(_math("<mi>C</mi>", "=", show(dyn.coriolis())))
    out.append(_math("<mi>g</mi>", "=", show(dyn.gravity_torque())))
    out.append(
        "<p>M cannot depend on θ<sub>3</sub> (turning the first moving joint turns the whole moving "
        "system rigidly about a fixed axis) nor on l<sub>3</sub> (a velocity about an axis depends on "
        "the distance from it, not on where the axis is). The report's printed M and G, transcribed:</p>\n"
    )
    m_rep, g_rep = _report_reduced()
    rq = sp.symbols("theta3 theta4", real=True)
    out.append(_entries("M", m_rep, lambda e: _short_trig(e, rq), sup="report"))
    out.append(_math(_msub("G", "report"), "=", _short_trig(g_rep, rq)))
    ex = ctx["reduced_example"]
    p = ctx["reduced_params"]
    rows = []
    for key, label in (
        ("M11", "M<sub>11</sub>"),
        ("M12", "M<sub>12</sub>"),
        ("M22", "M<sub>22</sub>"),
        ("G1", "g<sub>1</sub> (N m)"),
        ("G2", "g<sub>2</sub> (N m)"),
    ):
        rows.append(
            f'<tr data-row="{key}"><td>{label}</td>'
            + _td(ex["report"][key], _f(ex["report"][key], 5), "report")
            + _td(ex["correct"][key], _f(ex["correct"][key], 5), "correct")
            + _td(ex["core"][key], _f(ex["core"][key], 5), "core")
            + "</tr>"
        )
    out.append(
        page.table(
            "reduced-example",
            "The reduced model at θ<sub>3</sub> = −0.8 rad, θ<sub>4</sub> = 1.2 rad with the errata's "
            f"example parameters (l<sub>3</sub> = {_g(p['l3'], 4)} m, d<sub>4</sub> = {_g(p['d4'], 4)} m, "
            f"m<sub>1</sub> = {_g(p['m1'])} kg, m<sub>2</sub> = {_g(p['m2'])} kg, l<sub>g1</sub> = "
            f"{_g(p['lg1'])} m, l<sub>g2</sub> = {_g(p['lg2'])} m, I<sub>1</sub> = diag({_g(p['I11'])}, "
            f"{_g(p['I12'])}, {_g(p['I13'])}), I<sub>2</sub> = diag({_g(p['I21'])}, {_g(p['I22'])}, "
            f"{_g(p['I23'])}) kg m²): the report's expressions, armlab's derivation, and armlab's "
            "compiled core (<code>robot.mass_matrix</code>, <code>robot.gravity</code>) on the arm "
            "with these two links. M in kg m².",
            ["", "report", "correct (symbolic)", "armlab core"],
            rows,
        )
    )
    out.append(
        "<p>The report's M is what the right formula gives from its wrong CoM Jacobians (each holds a "
        "constant l<sub>3</sub>), and its G is the correct g with θ<sub>3</sub> replaced by "
        "θ<sub>3</sub> − π/2: gravity taken along −X, as for an arm whose column lies horizontal. Its "
        "CC1 and CC2 fail the power identity q̇ᵀV = ½ q̇ᵀṀq̇. The errata below give each finding "
        f"in full. (The report's M<sub>11</sub> changes from {_f(ex['m11_theta3'][0], 5)} to "
        f"{_f(ex['m11_theta3'][1], 5)} between θ<sub>3</sub> = 0 and 0.5 rad; the correct "
        f"M<sub>11</sub> stays {_f(ex['m11_theta3'][2], 5)}.)</p>\n"
    )
    out.append(page.h3("The full model with the design's numbers", "dynamics-full"))
    qf = sym.full_q

    def showf(e: Any) -> Any:
        return _short_trig(_chop(e, 5), qf)

    out.append(
        "<p>All four joints, the links' mass properties from the design (Table of mass properties), "
        "gravity 9.81 m/s² along −z<sub>0</sub>; the trigonometric polynomials are reduced exactly "
        "(modulo s<sub>i</sub>² + c<sub>i</sub>² = 1) before the numbers are rounded to five digits. "
        "d<sub>1</sub> and θ<sub>2</sub> appear nowhere: sliding along and turning about the column "
        "change neither the inertia nor the potential energy's gradient. M<sub>11</sub> is the whole "
        "moving mass, M<sub>12</sub> = 0 (the slide and the turn about it are decoupled) and "
        "g<sub>1</sub> is the weight the slide carries.</p>\n"
    )
    out.append(_entries("M", sym.full_M, showf))
    out.append(_math("<mi>g</mi>", "=", showf(sym.full_g)))
    entries = []
    for i in range(robot.n):
        for j in range(robot.n):
            e = showf(sym.full_C[i, j])
            if e != 0:
                entries.append(_math(_msub("C", f"{i + 1}{j + 1}"), "=", e))
    out.append(
        '<details class="long"><summary>The Coriolis matrix C(q, q̇) of the full model '
        f"({len(entries)} nonzero entries; long)</summary>\n" + "".join(entries) + "</details>\n"
    )
    chk = ctx["symbolic_check"]
    out.append(
        "<p>Evaluated on "
        f'<span data-key="symbolic-states" data-value="{chk["states"]}">{chk["states"]}</span> random '
        "states, these expressions and the compiled core (<code>robot.mass_matrix</code>, "
        "<code>robot.coriolis</code>, <code>robot.gravity</code>) differ by at most "
        f'<span class="num" data-key="symbolic-M" data-value="{_num(chk["M"])}">{_e(chk["M"])}</span> (M), '
        f'<span class="num" data-key="symbolic-C" data-value="{_num(chk["C"])}">{_e(chk["C"])}</span> (C) and '
        f'<span class="num" data-key="symbolic-g" data-value="{_num(chk["g"])}">{_e(chk["g"])}</span> (g), '
        "relative to max(1, max |value|).</p>\n"
    )
    return "".join(out)


def _section_agreement(ctx: dict[str, Any], page: _Page) -> str:
    agr = ctx["agreement"]
    count = ctx["agreement_states"]
    out = [
        "<p>Two independent rigid-body engines load armlab's own exports of this model and compute "
        "the same quantities on "
        f'<span data-key="agreement-states" data-value="{count}">{count}</span> random states '
        "(q uniform within the limits, q̇ and q̈ standard normal, τ the gravity torque plus noise), "
        "measured when this page was built: Pinocchio from the URDF export "
        "(<code>armlab.io.urdf.to_urdf</code>), MuJoCo from the MJCF export "
        "(<code>armlab.io.mjcf.to_mjcf</code>, joint limits and actuators disabled). Each cell is the "
        "largest max |armlab − peer| / max(1, max |peer|) over the states.</p>\n"
    ]
    rows = []
    for name, e in agr.items():
        label = f"{name} {e['version']}".strip()
        if not e["available"]:
            rows.append(
                f'<tr data-engine="{_esc(name)}" class="unavailable"><td>{_esc(name)}</td>'
                f'<td colspan="{len(AGREEMENT_QUANTITIES)}" data-key="status">not available: '
                f"{_esc(e['reason'])}</td></tr>"
            )
            continue
        src = "URDF export" if name == "Pinocchio" else "MJCF export"
        rows.append(
            f'<tr data-engine="{_esc(name)}"><td>{_esc(label)} ({src})</td>'
            + "".join(_td(e[k], _e(e[k]), k) for k in AGREEMENT_QUANTITIES)
            + "</tr>"
        )
    chk = ctx["symbolic_check"]
    rows.append(
        '<tr data-engine="symbolic"><td>armlab.symbolic (Euler–Lagrange, SymPy)</td>'
        + _td(chk["M"], _e(chk["M"]), "M")
        + '<td class="na">—</td>'
        + _td(chk["g"], _e(chk["g"]), "g")
        + '<td class="na">—</td></tr>'
    )
    head = (
        "<tr><th>engine</th>"
        + "".join(f'<th title="{_esc(v)}">{_esc(k)}</th>' for k, v in AGREEMENT_QUANTITIES.items())
        + "</tr>"
    )
    out.append(
        page.table(
            "agreement-table",
            "Largest relative difference between armlab's compiled core and each peer: M the mass "
            "matrix, RNEA the inverse dynamics τ(q, q̇, q̈), g the gravity torque, ABA the forward "
            "dynamics q̈(q, q̇, τ).",
            [],
            rows,
            head_html=head,
        )
    )
    missing = [n for n, e in agr.items() if not e["available"]]
    if missing:
        out.append(
            f"<p class='note'>{_esc(' and '.join(missing))}: not available when this page was built "
            "(install <code>pin</code> and <code>mujoco</code> to measure the agreement).</p>\n"
        )
    return "".join(out)


def _metrics_table(page: _Page, ident: str, caption: str, traj: Any, m: Any, robot: Any) -> str:
    rows = []
    g_end = robot.gravity(traj.q[-1])
    kp = robot.gains["pd"]["kp"]
    for i, name in enumerate(m.joint_names):
        lin = m.joint_types[i] == "prismatic"
        u = "m" if lin else "rad"
        e = "N" if lin else "N m"
        over = m.overshoot_percent[i]
        cells = [
            f'<tr data-joint="{_esc(name)}"><td>{_greek(name)}</td>',
            _td(m.step[i], f"{_f(m.step[i], 4, sign=True)} {u}", "step"),
            _td(
                m.rise_time[i],
                "n/a" if np.isnan(m.rise_time[i]) else f"{_f(m.rise_time[i], 4)} s",
                "rise_time",
            ),
            _td(over, "n/a" if np.isnan(over) else f"{_f(over, 2)} %", "overshoot_percent"),
            _td(
                m.settling_time[i],
                "never" if np.isinf(m.settling_time[i]) else f"{_f(m.settling_time[i], 4)} s",
                "settling_time",
            ),
            _td(
                m.steady_state_error[i],
                f"{_e(m.steady_state_error[i], 4)} {u}",
                "steady_state_error",
            ),
            _td(g_end[i] / kp[i], f"{_e(g_end[i] / kp[i], 4)} {u}", "g_over_kp"),
            _td(m.peak_effort[i], f"{_g(m.peak_effort[i], 5)} {e}", "peak_effort"),
            _td(m.energy[i], f"{_g(m.energy[i], 5)} J", "energy"),
            _td(m.tracking_rms[i], f"{_e(m.tracking_rms[i], 4)} {u}", "tracking_rms"),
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


def _section_control(ctx: dict[str, Any], page: _Page) -> str:
    from armlab.viz import plot

    robot = ctx["robot"]
    e = ctx["experiment"]
    kp, kd = robot.gains["pd"]["kp"], robot.gains["pd"]["kd"]
    zeta = ctx["zeta"]
    rows = []
    for i, name in enumerate(robot.joint_names):
        lin = robot.joint_types[i] == "prismatic"
        rows.append(
            f'<tr data-joint="{_esc(name)}"><td>{_greek(name)}</td><td>{robot.joint_types[i]}</td>'
            + _td(kp[i], _g(kp[i], 6), "kp")
            + _td(kd[i], _g(kd[i], 6), "kd")
            + f"<td>{'N/m, N s/m' if lin else 'N m/rad, N m s/rad'}</td>"
            + _td(zeta[0][i], _f(zeta[0][i], 3), "zeta_min")
            + _td(zeta[1][i], _f(zeta[1][i], 3), "zeta_max")
            + _td(robot.effort_limits[i], _g(robot.effort_limits[i], 4), "effort_limit")
            + "</tr>"
        )
    out = [
        "<p>The report's joint-space PD law, τ<sub>i</sub> = K<sub>p,i</sub>(q<sub>d,i</sub> − "
        "q<sub>i</sub>) + K<sub>d,i</sub>(q̇<sub>d,i</sub> − q̇<sub>i</sub>), with its gains "
        "(<code>armlab.PD.from_robot</code>), without gravity compensation. armlab runs the whole "
        "closed loop in its core (<code>armlab.simulate</code>: the controller at the physics rate with "
        "a zero-order hold, the articulated-body forward dynamics, RK4).</p>\n",
        page.table(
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
        ),
    ]
    step = e["goal"] - e["q0"]
    out.append(
        "<p>The experiment (<code>robot.step_experiment()</code>; the report gives no step sizes): "
        f"from {_q_text(robot, e['q0'], 3)}, steps of "
        + ", ".join(
            f"{_f(s, 3, sign=True)} m"
            if jt == "prismatic"
            else f"{_f(math.degrees(s), 1, sign=True)}°"
            for s, jt in zip(step, robot.joint_types)
        )
        + f" at t = {_g(e['t_step'])} s, {_g(e['duration'])} s at {_g(1 / e['dt'])} Hz. It is run "
        "twice: with the design's effort limits (each actuator saturates at about twice its worst "
        "static load) and without them, as the report's Simscape model without actuator limits "
        "behaves.</p>\n"
    )
    tl, tu = ctx["traj"], ctx["traj_unlimited"]
    out.append(
        page.figure(
            plot.plot_joint_responses(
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
            plot.plot_joint_responses(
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
            plot.plot_trajectory(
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
            plot.plot_tool_path(tl, title=f"{robot.name}: tool path during the step"),
            "fig-pd-tool-path",
            "The tool point's path during the experiment (colour: time), over the arm at its first "
            "(faint) and last pose.",
            dpi=max(page.dpi - 20, 60),
        )
    )
    m = ctx["metrics_unlimited"]
    worst = [(robot.joint_names[i], m.overshoot_percent[i]) for i in range(robot.n)]
    worst = [(n, v) for n, v in worst if np.isfinite(v)]
    over = ", ".join(f"{_greek(n)} {_f(v, 1)} %" for n, v in worst)
    out.append(
        "<p>The report concludes that the controller “tracked the desired joint positions accurately "
        "with minimal overshoot and acceptable settling time”. On this design, without effort limits, "
        f"the overshoots are {over}: the light damping of d<sub>1</sub> and θ<sub>2</sub> shows, "
        "θ<sub>3</sub> (ζ ≫ 1) creeps toward its goal over seconds, and without gravity compensation "
        "every joint that carries a load keeps the steady-state error g/K<sub>p</sub>.</p>\n"
    )
    return "".join(out)


def _section_errata(ctx: dict[str, Any], page: _Page) -> str:
    texts = ctx["errata"]
    if not texts:
        return (
            "<p class='note'>The full errata (<code>docs/report-errata.md</code> of the armlab source) "
            "are not installed with this copy of armlab; the key findings, computed for this page, "
            'are in the <a href="#summary">summary</a> and in each section above.</p>\n'
        )
    out = [
        "<p>The full errata of the design report, from armlab's documentation "
        "(<code>docs/report-errata.md</code>): every place where armlab's results differ from the "
        "report and why, and what was checked and found to agree. Its numbers are those of the "
        "bundled model; the sections above recompute the key ones for the model of this page.</p>\n"
    ]
    for k, text in enumerate(texts):
        body, heads = markdown_to_html(
            text, id_prefix=f"errata-{k}-" if k else "errata-", shift=1, skip_title=True
        )
        for level, ident, title in heads:
            if level == 3:
                page.subsections.setdefault("errata", []).append((ident, title))
        out.append(f'<div class="errata">\n{body}\n</div>\n')
    return "".join(out)


def _section_build(ctx: dict[str, Any], page: _Page) -> str:
    import matplotlib
    import sympy

    from armlab._version import __version__

    rows = [
        f"<tr><td>{_esc(k)}</td><td>{_esc(v)}</td></tr>"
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
        f'<tr><td>time: {_esc(k)}</td><td class="num">{_f(v, 2)} s</td></tr>'
        for k, v in page.timings
    ]
    return (
        "<p>Every number and picture on this page was computed when it was built, by "
        "<code>armlab.report.build_report</code> (<code>armlab report ROBOT --out DIR</code>), from the "
        "model and armlab's API; the page needs no network and runs no scripts: the pictures are "
        "embedded PNG and the equations MathML.</p>\n"
        + page.table("build-table", "Software and timings.", ["", ""], rows, head_html="")
    )


# ----------------------------------------------------------------------------------------------------
# computations shared by sections


def _compute(robot: Any, quick: bool, page: _Page) -> dict[str, Any]:
    import sympy as sp

    from armlab.sim.control import PD, damping_ratios
    from armlab.sim.metrics import step_metrics
    from armlab.sim.simulate import simulate
    from armlab.sim.trajectory import Step
    from armlab.symbolic import report as rep

    ctx: dict[str, Any] = {"robot": robot}

    def timed(label: str, fn: Callable[[], Any]) -> Any:
        t0 = time.perf_counter()
        v = fn()
        page.timings.append((label, time.perf_counter() - t0))
        return v

    sym = timed("symbolic derivation", lambda: _derive(robot))
    ctx["sym"] = sym
    lens = _lengths(robot)
    rng_q = robot.random_q(50 if quick else 500, seed=1)
    ctx["fk_samples"] = len(rng_q)
    # the report's T0P and J against the core
    args = rep.Q + rep.LENGTHS
    vals = (lens["l3"], lens["d4"], lens["l5"], lens["d5"])
    f_t = sp.lambdify(args, rep.T0P, "numpy")
    f_j = sp.lambdify(args, rep.J, "numpy")
    f_j0 = sp.lambdify(args, rep.J_PRINTED.xreplace({rep.sigma7: 0, rep.sigma8: 0}), "numpy")
    ctx["fk_report_err"] = max(
        float(np.abs(np.array(f_t(*q, *vals), float) - robot.fk(q)).max()) for q in rng_q
    )
    ctx["j_report_err"] = max(
        float(np.abs(np.array(f_j(*q, *vals), float) - robot.jacobian(q)).max()) for q in rng_q
    )
    qx = np.array(EXAMPLE_Q)
    ctx["j_zero_err"] = float(np.abs(np.array(f_j0(*qx, *vals), float) - robot.jacobian(qx)).max())
    # IK
    ctx["ik_worked"] = robot.ik(np.array(REPORT_IK_TARGET))
    ctx["singular"] = _singular_families(robot)
    # reduced dynamics, numeric example
    dyn = sym.reduced
    example = _reduced_example(robot)
    ctx["reduced_params"] = example
    par = {sp.Symbol(k, real=True): v for k, v in example.items()}
    t3, t4 = dyn.q
    at = {t3: -0.8, t4: 1.2}
    m_rep, g_rep = _report_reduced()
    r3, r4 = sp.symbols("theta3 theta4", real=True)
    at_rep = {r3: -0.8, r4: 1.2}

    def ev(e: Any, point: dict[Any, float]) -> float:
        return float(e.xreplace(par).xreplace(point))

    mc, gc = dyn.mass_matrix(), dyn.gravity_torque()
    core = _reduced_core(robot)
    qc = np.array([0.0, 0.0, -0.8, 1.2])
    mcore, gcore = core.mass_matrix(qc)[2:, 2:], core.gravity(qc)[2:]
    ctx["reduced_example"] = {
        "report": {
            "M11": ev(m_rep[0, 0], at_rep),
            "M12": ev(m_rep[0, 1], at_rep),
            "M22": ev(m_rep[1, 1], at_rep),
            "G1": ev(g_rep[0], at_rep),
            "G2": ev(g_rep[1], at_rep),
        },
        "correct": {
            "M11": ev(mc[0, 0], at),
            "M12": ev(mc[0, 1], at),
            "M22": ev(mc[1, 1], at),
            "G1": ev(gc[0], at),
            "G2": ev(gc[1], at),
        },
        "core": {
            "M11": float(mcore[0, 0]),
            "M12": float(mcore[0, 1]),
            "M22": float(mcore[1, 1]),
            "G1": float(gcore[0]),
            "G2": float(gcore[1]),
        },
        "m11_theta3": (
            ev(m_rep[0, 0], {r3: 0.0, r4: 1.2}),
            ev(m_rep[0, 0], {r3: 0.5, r4: 1.2}),
            ev(mc[0, 0], {t3: 0.3, t4: 1.2}),
        ),
    }
    # the full symbolic model against the core
    qf, qdf = sym.full_q, sym.full_qd
    f_m = sp.lambdify([qf], sym.full_M, "numpy")
    f_g = sp.lambdify([qf], sym.full_g, "numpy")
    f_c = sp.lambdify([qf, qdf], sym.full_C, "numpy")
    states = _random_states(robot, 10 if quick else 50, seed=2)
    chk = {"M": 0.0, "C": 0.0, "g": 0.0, "states": len(states)}
    for q, qd, _, _ in states:
        chk["M"] = max(chk["M"], _rel(robot.mass_matrix(q), np.array(f_m(q), float)))
        chk["g"] = max(chk["g"], _rel(robot.gravity(q), np.array(f_g(q), float).reshape(-1)))
        chk["C"] = max(chk["C"], _rel(robot.coriolis(q, qd), np.array(f_c(q, qd), float)))
    ctx["symbolic_check"] = chk
    # peers
    ctx["agreement_states"] = 20 if quick else 200
    ctx["agreement"] = timed(
        "agreement with the peers",
        lambda: measure_agreement(robot, ctx["agreement_states"], seed=0),
    )
    # the PD experiment

    def run() -> None:
        e = robot.step_experiment()
        ctx["experiment"] = e
        common = dict(
            controller=PD.from_robot(robot),
            reference=Step(e["goal"], t=e["t_step"]),
            q0=e["q0"],
            duration=e["duration"],
            dt=e["dt"],
            integrator="rk4",
        )
        ctx["traj"] = simulate(robot, **common)
        ctx["traj_unlimited"] = simulate(robot, effort_limits=False, **common)
        ctx["metrics"] = step_metrics(ctx["traj"])
        ctx["metrics_unlimited"] = step_metrics(ctx["traj_unlimited"])

    timed("PD experiment", run)
    kp, kd = robot.gains["pd"]["kp"], robot.gains["pd"]["kd"]
    zq = robot.random_q(40 if quick else 400, seed=3)
    zs = np.array([damping_ratios(robot, kp, kd, q)["zeta"] for q in zq])
    ctx["zeta"] = (zs.min(axis=0), zs.max(axis=0))
    ctx["zeta_samples"] = len(zq)
    # errata text
    texts = []
    if ERRATA_PATH.exists():
        texts.append(ERRATA_PATH.read_text(encoding="utf-8"))
        extra = ERRATA_PATH.with_name("errata-dynamics.md")
        if extra.exists() and "Reduced dynamics" not in texts[0]:
            texts.append(extra.read_text(encoding="utf-8"))
    ctx["errata"] = texts
    ctx["findings"] = _findings(ctx)
    return ctx


def _reduced_example(robot: Any) -> dict[str, float]:
    """The errata's example parameters of the reduced model, with this arm's l3 and d4."""
    lens = _lengths(robot)
    return {**REDUCED_EXAMPLE, "l3": lens["l3"], "d4": lens["d4"]}


def _reduced_core(robot: Any) -> Any:
    """The arm with links 3 and 4 replaced by the reduced model's example bodies (for the core)."""
    from armlab.model.robot import Link, Robot

    p = _reduced_example(robot)
    links = list(robot.links)
    links[2] = Link(
        "forearm (example)",
        p["m1"],
        np.array([0.0, p["lg1"], 0.0]),
        np.diag([p["I11"], p["I12"], p["I13"]]),
    )
    links[3] = Link(
        "end effector (example)",
        p["m2"],
        np.array([p["lg2"], 0.0, 0.0]),
        np.diag([p["I21"], p["I22"], p["I23"]]),
    )
    joints = list(robot.joints)
    # the example's lengths
    return Robot(
        name=robot.name,
        convention=robot.convention,
        joints=joints,
        links=links,
        tool=robot.tool,
        base=robot.base,
        gravity=robot.gravity_vector,
    )


def _findings(ctx: dict[str, Any]) -> list[str]:
    robot = ctx["robot"]
    res = ctx["ik_worked"]
    lens = _lengths(robot)
    Tw = np.array(REPORT_IK_TARGET)
    printed = [_pose_error(Tw, robot.fk(np.array(p)))[0] for p in REPORT_IK_PRINTED]
    nearest = min(c.position_error for c in res.candidates) if res.candidates else float("nan")
    red = ctx["reduced_example"]
    agr = ctx["agreement"]
    worst = [max(e[k] for k in AGREEMENT_QUANTITIES) for e in agr.values() if e["available"]]
    peers = [n for n, e in agr.items() if e["available"]]
    m = ctx["metrics_unlimited"]
    out = [
        f'<a href="#fk">Forward kinematics</a>: the report\'s T<sub>0P</sub> is right (it equals '
        f"armlab's derivation identically; numerically to {_e(ctx['fk_report_err'])}).",
        f'<a href="#jacobian">Jacobian</a>: right in method, but σ<sub>7</sub> and σ<sub>8</sub> are '
        "used and never defined; derived here, the report's Jacobian then equals armlab's "
        f"(to {_e(ctx['j_report_err'])}); dropping them errs by up to {_f(ctx['j_zero_err'], 3)} m/rad.",
        '<a href="#ik">Inverse kinematics</a>: all four formulas are wrong (one θ<sub>3</sub> branch, '
        "θ<sub>4</sub> off by π on the other, a spurious θ<sub>2</sub> root, d<sub>1</sub> from a "
        "rotation entry) and reachability is never checked. The worked example is unreachable: the "
        f"report's printed answers miss it by {_f(printed[0], 3)} m and {_f(printed[1], 3)} m; "
        f"<code>robot.ik</code> says <code>success = {res.success}</code>, its nearest candidate "
        f"missing by {_f(nearest, 3)} m.",
        '<a href="#singularities">Singularities</a>: the tool-point Jacobian loses rank in three '
        "families of configurations, found from its factorised minors and checked numerically.",
        '<a href="#dynamics">Reduced dynamics</a>: the report\'s M depends on θ<sub>3</sub> and '
        f"l<sub>3</sub> (M<sub>12</sub> = {_f(red['report']['M12'], 4)} for the correct "
        f"{_f(red['correct']['M12'], 4)} kg m² at the example), its Coriolis terms fail the power "
        "identity, and its gravity acts along −X instead of down the column (g<sub>1</sub> = "
        f"{_f(red['report']['G1'], 3)} for the correct {_f(red['correct']['G1'], 3)} N m).",
    ]
    if peers:
        out.append(
            f'<a href="#agreement">Agreement</a>: armlab\'s dynamics match {" and ".join(peers)} '
            f"to {_e(max(worst))} (M, RNEA, g, ABA on {ctx['agreement_states']} random states, "
            "measured for this page)."
        )
    else:
        out.append('<a href="#agreement">Agreement</a>: Pinocchio and MuJoCo not available.')
    over = ", ".join(
        f"{_greek(n)} {_f(v, 1)} %"
        for n, v in zip(m.joint_names, m.overshoot_percent)
        if np.isfinite(v)
    )
    out.append(
        f'<a href="#control">PD control</a>: with the report\'s gains on this design the overshoots '
        f"are {over} (no effort limits), θ<sub>3</sub> is heavily overdamped (ζ ≥ "
        f"{_f(ctx['zeta'][0][2], 1)}), and without gravity compensation d<sub>1</sub> sags "
        f"{_f(abs(m.steady_state_error[0]) * 1000, 2)} mm."
    )
    del lens
    return out


# ----------------------------------------------------------------------------------------------------
# the page


_CSS = """
:root { --ink: #1d232b; --muted: #5b6573; --rule: #dde1e6; --accent: #2f5d8a; --bg-soft: #f5f7f9;
  --warn: #a3412a; }
* { box-sizing: border-box; }
html { font-size: 16px; }
body { margin: 0; color: var(--ink); background: #fff;
  font-family: "Charter", "Bitstream Charter", "Georgia", "DejaVu Serif", serif; line-height: 1.55; }
.layout { display: grid; grid-template-columns: 17rem minmax(0, 1fr); max-width: 82rem; margin: 0 auto; }
nav#contents { position: sticky; top: 0; align-self: start; max-height: 100vh; overflow-y: auto;
  padding: 1.6rem 1.2rem 2rem 1.4rem; border-right: 1px solid var(--rule);
  font-family: "Helvetica Neue", "Liberation Sans", "DejaVu Sans", Arial, sans-serif; font-size: 0.83rem; }
nav#contents h2 { font-size: 0.78rem; letter-spacing: 0.08em; text-transform: uppercase; color: var(--muted);
  margin: 0 0 0.6rem; border: 0; padding: 0; }
nav#contents ol { list-style: none; margin: 0; padding: 0; counter-reset: toc; }
nav#contents > ol > li { counter-increment: toc; margin: 0.35rem 0; }
nav#contents > ol > li > a::before { content: counter(toc) ". "; color: var(--muted); }
nav#contents ol ol { margin: 0.15rem 0 0.3rem 1.1rem; }
nav#contents ol ol li { margin: 0.1rem 0; }
nav#contents a { color: var(--ink); text-decoration: none; }
nav#contents ol ol a { color: var(--muted); }
nav#contents a:hover { color: var(--accent); text-decoration: underline; }
main { padding: 1.5rem 3rem 4rem; min-width: 0; }
header.title { border-bottom: 2px solid var(--ink); margin-bottom: 1.5rem; padding-bottom: 0.8rem; }
header.title h1 { font-family: "Helvetica Neue", "Liberation Sans", "DejaVu Sans", Arial, sans-serif;
  font-size: 1.9rem; line-height: 1.2; margin: 0.4rem 0 0.3rem; }
header.title p { margin: 0.2rem 0; color: var(--muted); }
h2, h3, h4, h5 { font-family: "Helvetica Neue", "Liberation Sans", "DejaVu Sans", Arial, sans-serif;
  line-height: 1.25; }
section > h2 { font-size: 1.45rem; margin: 2.6rem 0 0.9rem; padding-bottom: 0.3rem;
  border-bottom: 1px solid var(--rule); counter-increment: sec; }
main { counter-reset: sec; }
section > h2::before { content: counter(sec) ". "; color: var(--muted); }
h3 { font-size: 1.12rem; margin: 1.8rem 0 0.6rem; }
h4 { font-size: 1.0rem; margin: 1.4rem 0 0.5rem; }
h5 { font-size: 0.95rem; margin: 1.2rem 0 0.4rem; color: var(--muted); }
p { margin: 0.6rem 0; }
code { font-family: "DejaVu Sans Mono", "Liberation Mono", Menlo, monospace; font-size: 0.84em;
  background: var(--bg-soft); padding: 0.05em 0.3em; border-radius: 3px; }
pre { background: var(--bg-soft); border: 1px solid var(--rule); border-radius: 4px; padding: 0.7rem 0.9rem;
  overflow-x: auto; font-size: 0.84rem; line-height: 1.4; }
pre code { background: none; padding: 0; font-size: inherit; }
a { color: var(--accent); }
.findings { background: var(--bg-soft); border-left: 4px solid var(--accent); padding: 0.4rem 1.2rem 0.6rem;
  margin: 1rem 0; }
.findings h3 { margin-top: 0.6rem; }
.findings li { margin: 0.35rem 0; }
figure { margin: 1.6rem 0; text-align: center; }
figure img { max-width: 100%; height: auto; border: 1px solid var(--rule); border-radius: 3px; }
figcaption { text-align: left; font-size: 0.9rem; color: var(--muted); margin: 0.5rem auto 0; max-width: 52rem; }
.table-wrap { overflow-x: auto; margin: 1.2rem 0; }
table { border-collapse: collapse; font-size: 0.86rem; margin: 0;
  font-family: "Helvetica Neue", "Liberation Sans", "DejaVu Sans", Arial, sans-serif; }
.table-block { margin: 1.4rem 0; }
.table-block .table-wrap { margin: 0.3rem 0 0; }
p.tcap { font-size: 0.9rem; color: var(--muted); margin: 0 0 0.3rem; }
table.compact { font-size: 0.78rem; }
table.compact th, table.compact td { padding: 0.22rem 0.42rem; }
th, td { padding: 0.28rem 0.6rem; border-bottom: 1px solid var(--rule); vertical-align: top; text-align: left; }
thead th { border-bottom: 2px solid #b9c0c8; background: #fafbfc; font-weight: 600; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
tr.total td { border-top: 2px solid #b9c0c8; font-weight: 600; }
tr.unavailable td { color: var(--warn); }
td.na { color: var(--muted); text-align: center; }
table.matrix td { text-align: right; font-variant-numeric: tabular-nums; border: 0; padding: 0.15rem 0.8rem; }
table.matrix { border-left: 1.5px solid var(--ink); border-right: 1.5px solid var(--ink); border-radius: 6px;
  margin: 0.3rem 0 0 1.5rem; }
table.md { margin: 0; }
.eq { overflow-x: auto; overflow-y: hidden; margin: 0.8rem 0; padding: 0.3rem 0; }
math { font-family: "Latin Modern Math", "STIX Two Math", "Cambria Math", "DejaVu Serif", serif; }
math[display="block"] { font-size: 1.02rem; }
.eq.small math { font-size: 0.86rem; }
mtable.lines mtd { text-align: left; padding: 0.12em 0; }
mtable.lines mtd:first-child { text-align: right; padding-right: 0.3em; }
mtable.mat { border-left: 1.5px solid var(--ink); border-right: 1.5px solid var(--ink); border-radius: 7px;
  padding: 0.1em 0.15em; }
mtable.mat mtd { padding: 0.22em 0.65em; }
.eq-note { color: var(--muted); font-size: 0.9rem; margin-top: -0.3rem; }
blockquote.reason { margin: 1rem 0; padding: 0.6rem 1rem; border-left: 4px solid var(--warn);
  background: #fbf4f2; font-family: "DejaVu Sans Mono", "Liberation Mono", monospace; font-size: 0.8rem;
  line-height: 1.45; }
details.long { margin: 1rem 0; border: 1px solid var(--rule); border-radius: 4px; padding: 0.4rem 0.8rem; }
details.long summary { cursor: pointer; font-family: "Helvetica Neue", "Liberation Sans", "DejaVu Sans", sans-serif;
  font-size: 0.92rem; }
.note { color: var(--warn); }
.errata h3 { font-size: 1.15rem; border-top: 1px solid var(--rule); padding-top: 1.2rem; }
.errata h4 { font-size: 1.0rem; }
footer { margin-top: 3rem; padding-top: 1rem; border-top: 1px solid var(--rule); color: var(--muted);
  font-size: 0.85rem; }
@media (max-width: 960px) {
  .layout { display: block; }
  nav#contents { position: static; max-height: none; border-right: 0; border-bottom: 1px solid var(--rule); }
  main { padding: 1rem 1.2rem 3rem; }
}
@media print {
  .layout { display: block; }
  nav#contents { position: static; max-height: none; border: 0; }
  section { break-inside: auto; }
  figure, table { break-inside: avoid; }
  details.long { display: block; }
}
"""


def _toc(page: _Page) -> str:
    items = []
    for ident, title in SECTIONS:
        subs = page.subsections.get(ident, [])
        inner = ""
        if subs:
            inner = (
                "<ol>"
                + "".join(f'<li><a href="#{_esc(i)}">{_esc(t)}</a></li>' for i, t in subs)
                + "</ol>"
            )
        items.append(f'<li><a href="#{ident}">{_esc(title)}</a>{inner}</li>')
    return (
        '<nav id="contents" aria-label="Contents"><h2>Contents</h2><ol>'
        + "".join(items)
        + "</ol></nav>"
    )


def build_report(robot: Any, out_dir: str | Path, *, quick: bool = False) -> Path:
    """Writes the HTML report of ``robot`` to ``out_dir/<robot.name>-report.html`` and returns its path.

    ``robot``: an :class:`armlab.Robot` of the PRRR family (or a bundled model name / model path).
    ``quick``: fewer samples for the manipulability map, the agreement with the peers and the
    numeric checks (the page has the same sections and tables; it builds in a few seconds less).
    The page is self-contained: images as base64 PNG, equations as MathML, no scripts, no external
    fonts, style sheets or links. Raises :class:`armlab.ArgumentError` for an arm the report does not
    cover."""
    from armlab.io.load import load
    from armlab.model.robot import Robot

    if not isinstance(robot, Robot):
        robot = load(robot)
    _check_robot(robot)
    t_all = time.perf_counter()
    page = _Page(quick=quick, dpi=90 if quick else 110)
    ctx = _compute(robot, quick, page)
    builders = {
        "summary": lambda: _section_summary(ctx),
        "design": lambda: _section_design(ctx, page),
        "dh": lambda: _section_dh(ctx, page),
        "fk": lambda: _section_fk(ctx, page),
        "jacobian": lambda: _section_jacobian(ctx, page),
        "ik": lambda: _section_ik(ctx, page),
        "singularities": lambda: _section_singularities(ctx, page),
        "dynamics": lambda: _section_dynamics(ctx, page),
        "agreement": lambda: _section_agreement(ctx, page),
        "control": lambda: _section_control(ctx, page),
        "errata": lambda: _section_errata(ctx, page),
    }
    bodies = {}
    for ident, _title in SECTIONS:
        if ident == "build":
            continue
        page.current = ident
        t0 = time.perf_counter()
        bodies[ident] = builders[ident]()
        if ident not in ("summary", "errata"):
            page.timings.append((f"section {ident}", time.perf_counter() - t0))
    page.current = "build"
    page.timings.append(("total", time.perf_counter() - t_all))
    bodies["build"] = _section_build(ctx, page)
    sections = "\n".join(
        f'<section id="{ident}">\n<h2>{_esc(title)}</h2>\n{bodies[ident]}</section>'
        for ident, title in SECTIONS
    )
    from armlab._version import __version__

    title = f"{robot.name}: the PRRR design report, redone"
    doc = (
        "<!DOCTYPE html>\n"
        '<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>{_esc(title)}</title>\n"
        f'<meta name="generator" content="armlab {_esc(__version__)}">\n'
        f"<style>{_CSS}</style>\n</head>\n<body>\n"
        '<div class="layout">\n' + _toc(page) + "\n<main>\n"
        '<header class="title">\n'
        f"<p>armlab {_esc(__version__)} · model <code>{_esc(robot.name)}</code></p>\n"
        "<h1>Designing, modelling, control and simulation of a 4-joint PRRR manipulator, redone</h1>\n"
        "<p>Kinematics, inverse kinematics, singularities, dynamics and PD control of the design "
        "report's arm, derived again and checked, with the report's errors corrected.</p>\n"
        "</header>\n"
        + sections
        + "\n<footer>Generated by armlab "
        + _esc(__version__)
        + " (<code>armlab report</code>). Self-contained: no network access, no scripts.</footer>\n"
        "</main>\n</div>\n</body>\n</html>\n"
    )
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{robot.name}-report.html"
    path.write_text(doc, encoding="utf-8")
    return path
