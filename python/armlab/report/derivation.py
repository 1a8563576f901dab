"""What the page derives with SymPy: the symbolic chain (``T_0_P``, the Jacobian, the report's
undefined sigmas, the factorised minors), the report's reduced model and the full model with the
design's numbers, and the report's printed reduced ``M`` and ``G`` transcribed."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from armlab.report.examples import REDUCED_EXAMPLE, REDUCED_SYMBOLS

__all__ = ["Symbolic", "derive", "reduce_trig", "report_reduced"]


def reduce_trig(expr: Any, q: Sequence[Any]) -> Any:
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
class Symbolic:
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


def derive(robot: Any) -> Symbolic:
    """Everything the page derives with SymPy for ``robot`` (see :class:`Symbolic`)."""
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
        robot, symbols=REDUCED_SYMBOLS, lock={"d1": 0, "theta2": 0}
    )
    reduced.mass_matrix()
    reduced.coriolis()
    reduced.gravity_torque()
    full = SymbolicDynamics.from_robot(robot, exact=True, simplify=False)
    q = full.q
    fm = full.mass_matrix().applyfunc(lambda e: reduce_trig(e, q))
    fc = full.coriolis().applyfunc(lambda e: reduce_trig(e, q))
    fg = full.gravity_torque().applyfunc(lambda e: reduce_trig(e, q))
    return Symbolic(chain, T, J, sigmas, minors, reduced, fm, fc, fg, q, full.qd)


def report_reduced() -> tuple[Any, Any]:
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
    g0 = sp.Rational(981, 100)  # 9.81 m/s^2 exactly (a 3-digit Float is 9.8105)
    G = sp.ImmutableMatrix(
        [
            [-g0 * m2 * (d4 * c3 + lg2 * c4 * s3) - g0 * lg1 * m1 * c3],
            [-g0 * lg2 * m2 * c3 * s4],
        ]
    )
    return M, G
