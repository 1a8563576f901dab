"""Formulas as presentation MathML: SymPy's printer with the page's conventions (dotted joint
rates, atan2 by name, matrices without delimiters), long sums broken over lines, matrices written
entry by entry, and the display forms (s_i, c_i for sin, cos; decimals; rounded coefficients)."""

from __future__ import annotations

import html
import re
from collections.abc import Callable, Sequence
from typing import Any

from armlab.report.format import esc

__all__ = [
    "chop",
    "decimal_rationals",
    "equation",
    "formula",
    "matrix_entries",
    "mi_sub",
    "mml",
    "msub",
    "short_trig",
]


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


def mml(expr: Any) -> str:
    """Presentation MathML (no ``<math>`` wrapper) of a SymPy expression or matrix."""
    global _PRINTER
    if _PRINTER is None:
        _PRINTER = _mathml_printer()
    out = _PRINTER.doprint(expr)
    out = out.replace("<mtable>", '<mtable class="mat">').replace("<mo>-</mo>", "<mo>&#8722;</mo>")
    return _entities(out)


def formula(*parts: Any, display: bool = True, cls: str = "") -> str:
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
                inner.append(f"<mo>{esc(p)}</mo>")
            else:
                inner.append(f"<mi>{esc(p)}</mi>")
        else:
            inner.append(mml(p))
    body = "<mrow>" + "".join(inner) + "</mrow>"
    if display:
        c = f"eq {cls}".strip()
        return f'<div class="{c}"><math display="block">{body}</math></div>\n'
    return f"<math>{body}</math>"


def _text_len(mml: str) -> int:
    return len(html.unescape(re.sub(r"<[^>]+>", "", mml)))


def equation(lhs: str, expr: Any, *, width: int = 78, cls: str = "") -> str:
    """``lhs = expr`` as display math, a long sum broken over several lines (MathML has no automatic
    line breaking): the terms are packed greedily into lines of about ``width`` characters."""
    import sympy as sp

    if not isinstance(expr, sp.Add) or _text_len(mml(expr)) <= width:
        return formula(lhs, "=", expr, cls=cls)
    lines: list[list[Any]] = []
    cur: list[Any] = []
    for term in expr.as_ordered_terms():
        cur.append(term)
        if len(cur) > 1 and _text_len(mml(sp.Add(*cur, evaluate=False))) > width:
            cur.pop()
            lines.append(cur)
            cur = [term]
    lines.append(cur)
    rows = []
    for k, chunk in enumerate(lines):
        body = mml(sp.Add(*chunk, evaluate=False))
        negative = body.startswith("<mrow><mo>&#8722;</mo>")
        lead = "<mo>=</mo>" if k == 0 else ("" if negative else "<mo>+</mo>")
        left = lhs if k == 0 else ""
        rows.append(f"<mtr><mtd>{left}</mtd><mtd>{lead}{body}</mtd></mtr>")
    c = f"eq {cls}".strip()
    return (
        f'<div class="{c}"><math display="block"><mtable class="lines">{"".join(rows)}'
        "</mtable></math></div>\n"
    )


def matrix_entries(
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
                lhs = f"<msubsup><mi>{esc(name)}</mi><mn>{label}</mn><mtext>{esc(sup)}</mtext></msubsup>"
            else:
                lhs = msub(name, label)
            out.append(equation(lhs, e))
    if zeros:
        out.append(
            '<p class="eq-note">'
            + ", ".join(f"{esc(name)}<sub>{z}</sub>" for z in zeros)
            + " = 0"
            + ("; the matrix is symmetric." if symmetric else ".")
            + "</p>\n"
        )
    elif symmetric:
        out.append('<p class="eq-note">The matrix is symmetric.</p>\n')
    return "".join(out)


def mi_sub(base: str, sub: str) -> str:
    """MathML of ``base`` with the number ``sub`` as subscript."""
    return f"<msub><mi>{esc(base)}</mi><mn>{esc(sub)}</mn></msub>"


def msub(base: str, sub: str) -> str:
    """MathML of ``base`` with the identifier ``sub`` as subscript."""
    return f"<msub><mi>{esc(base)}</mi><mrow><mi>{esc(sub)}</mi></mrow></msub>"


def short_trig(expr: Any, q: Sequence[Any]) -> Any:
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


def decimal_rationals(expr: Any) -> Any:
    """Rationals with a decimal denominator (981/100) -> decimals (9.81), for display."""
    import sympy as sp

    rep = {}
    for r in expr.atoms(sp.Rational):
        if r.q > 1 and r.q % 10 == 0:
            rep[r] = sp.Float(float(r), 6)
    return expr.xreplace(rep)


def chop(expr: Any, digits: int = 5, tol: float = 1e-12) -> Any:
    """Numbers to ``digits`` significant digits; coefficients below ``tol`` become 0."""
    import sympy as sp

    e = sp.N(expr, 15)
    rep = {}
    for f in e.atoms(sp.Float):
        v = float(f)
        rep[f] = sp.Integer(0) if abs(v) < tol else sp.Float(float(f"{v:.{digits}g}"), digits)
    return e.xreplace(rep)
