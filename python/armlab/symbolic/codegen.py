"""Output of symbolic matrices: LaTeX, standalone numpy functions and their evaluation.

Shared by :class:`armlab.symbolic.kinematics.SymbolicChain` (functions of the joint variables,
``f(q, *, <parameters>)``) and :class:`armlab.symbolic.dynamics.SymbolicDynamics` (functions of the
joint variables and rates, ``f(q, qd=None, *, <parameters>)``):

- :func:`resolve`: an expression given as a matrix, a scalar or a name, as a matrix;
- :func:`cse_matrix`, :func:`latex_equation`, :func:`latex_with_cse`, :func:`display_math`: LaTeX,
  with common subexpressions ``\\sigma_k`` defined on lines of their own if asked;
- :func:`q_function_source`, :func:`q_qd_function_source`: the source of a function that needs only
  numpy, evaluating a matrix entry by entry for one configuration ``(n,)`` or a batch ``(N, n)``;
- :func:`bind_parameters`, :func:`function_from_source`, :func:`checked_q_function`: the steps of
  ``lambdify`` (give every free parameter a value, compile the source, check the input).

Generated functions print floats with all their digits (:class:`FullPrecisionPrinter`), so they
compute the same values as the expressions they come from.
"""

from __future__ import annotations

import keyword
import math
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from typing import Any

import numpy as np
import sympy as sp
from sympy.printing.numpy import NumPyPrinter

from armlab.errors import ArgumentError, ShapeError

__all__ = [
    "FullPrecisionPrinter",
    "bind_parameters",
    "check_function_name",
    "checked_q_function",
    "cse_matrix",
    "display_math",
    "fresh_symbols",
    "function_from_source",
    "is_identifier",
    "latex_equation",
    "latex_with_cse",
    "q_function_source",
    "q_qd_function_source",
    "resolve",
]

# --------------------------------------------------------------------------------------------------
# symbols and names
# --------------------------------------------------------------------------------------------------


def fresh_symbols(prefix: str, taken: Iterable[sp.Symbol], start: int = 0) -> Iterator[sp.Symbol]:
    """Symbols ``prefix0, prefix1, ...`` that do not clash with the names in ``taken``."""
    names = {str(s) for s in taken}
    i = start
    while True:
        name = f"{prefix}{i}"
        if name not in names:
            yield sp.Symbol(name, real=True)
        i += 1


def is_identifier(name: str) -> bool:
    """Whether ``name`` can name a Python variable (an identifier that is not a keyword)."""
    return name.isidentifier() and not keyword.iskeyword(name)


def check_function_name(name: str) -> None:
    """An ArgumentError unless ``name`` can name the generated function."""
    if not is_identifier(name):
        raise ArgumentError(f"name: {name!r} is not a Python identifier")


def resolve(
    expr: Any, named: Mapping[str, Callable[[], Any]], choices: Sequence[str]
) -> sp.MatrixBase:
    """``expr`` as a matrix: a Matrix as given, a scalar as a 1 x 1 matrix, a name of ``named`` as
    what its function returns (an ArgumentError listing ``choices`` for any other name)."""
    if isinstance(expr, str):
        if expr not in named:
            raise ArgumentError(f"expected a SymPy expression or one of {choices}, got {expr!r}")
        expr = named[expr]()
    if isinstance(expr, sp.MatrixBase):
        return expr
    return sp.ImmutableMatrix([[sp.sympify(expr)]])


# --------------------------------------------------------------------------------------------------
# LaTeX
# --------------------------------------------------------------------------------------------------


def cse_matrix(
    m: sp.MatrixBase, taken: Iterable[sp.Symbol], prefix: str = "sigma", start: int = 1
) -> tuple[list[tuple[sp.Symbol, sp.Expr]], sp.ImmutableMatrix]:
    """Common subexpressions of ``m``: ``(replacements, reduced)``, a list of ``(symbol,
    expression)`` to evaluate in order and the matrix in those symbols. The symbols are
    ``prefix<start>, prefix<start + 1>, ...``, none named as a symbol of ``taken``."""
    replacements, reduced = sp.cse(m, symbols=fresh_symbols(prefix, taken, start))
    return list(replacements), sp.ImmutableMatrix(reduced[0])


def latex_equation(
    m: Any, name: str | None = None, symbol_names: Mapping[sp.Symbol, str] | None = None
) -> str:
    """LaTeX of ``m``, as ``name = ...`` if named; ``symbol_names`` prints symbols as given."""
    text = sp.latex(m, symbol_names=dict(symbol_names or {}))
    return f"{name} = {text}" if name else text


def latex_with_cse(
    m: sp.MatrixBase,
    taken: Iterable[sp.Symbol],
    name: str | None = None,
    symbol_names: Mapping[sp.Symbol, str] | None = None,
) -> str:
    """LaTeX of ``m`` in the symbols ``\\sigma_1, \\sigma_2, ...`` of its common subexpressions
    (none named as a symbol of ``taken``), each ``\\sigma_k = ...`` on a line of its own after it
    (``\\\\``-separated, for an ``aligned`` environment)."""
    replacements, reduced = cse_matrix(m, taken)
    lines = [latex_equation(reduced, name, symbol_names)]
    lines += [f"{sp.latex(s)} = {latex_equation(e, None, symbol_names)}" for s, e in replacements]
    return " \\\\\n".join(lines)


def display_math(latex: str) -> str:
    """Markdown display math: ``$$``, the LaTeX and ``$$`` on lines of their own."""
    return f"$$\n{latex}\n$$\n"


# --------------------------------------------------------------------------------------------------
# generated numpy functions
# --------------------------------------------------------------------------------------------------


class FullPrecisionPrinter(NumPyPrinter):
    """numpy code; floats printed with all their digits (repr), not SymPy's 15."""

    def _print_Float(self, expr: sp.Float) -> str:
        return repr(float(expr))


def _keyword_parameters(
    m: sp.MatrixBase, variables: Iterable[sp.Symbol], reserved: Sequence[str], hint: str
) -> list[sp.Symbol]:
    """The free symbols of ``m`` other than ``variables``, sorted by name, each a valid keyword
    argument (an identifier not starting with ``_`` and not in ``reserved``), else an
    ArgumentError that ends in ``hint``."""
    params = sorted(m.free_symbols - set(variables), key=str)
    for s in params:
        if not is_identifier(str(s)) or str(s).startswith("_") or str(s) in reserved:
            raise ArgumentError(f"parameter {s} cannot be a keyword argument: {hint}")
    return params


def _keywords(params: Sequence[sp.Symbol]) -> str:
    """The keyword-only part of a signature: ``, *, a, b`` (nothing without parameters)."""
    return "" if not params else ", *, " + ", ".join(str(s) for s in params)


def _function_source(
    name: str, signature: str, doc: str, intake: Sequence[str], m: sp.MatrixBase, cse: bool
) -> str:
    """``def name(signature)``: the docstring ``doc -> shape``, the ``intake`` lines (which give
    ``_q`` and a local variable per symbol of ``m``), the common subexpressions ``_x<k>`` if
    ``cse``, then ``_out`` of shape ``_q.shape[:-1] + m.shape`` filled with the nonzero entries."""
    if cse:
        replacements, reduced = sp.cse(m, symbols=fresh_symbols("_x", m.free_symbols))
        body = reduced[0]
    else:
        replacements, body = [], m
    printer = FullPrecisionPrinter({"fully_qualified_modules": True})
    rows, cols = body.shape
    lines = [
        f"def {name}({signature}):",
        f'    """{doc} -> ({rows}, {cols}) or (N, {rows}, {cols})."""',
        *intake,
    ]
    lines += [f"    {s} = {printer.doprint(e)}" for s, e in replacements]
    lines.append(f"    _out = numpy.zeros(_q.shape[:-1] + ({rows}, {cols}))")
    for r in range(rows):
        for c in range(cols):
            if body[r, c] != 0:
                lines.append(f"    _out[..., {r}, {c}] = {printer.doprint(body[r, c])}")
    lines.append("    return _out")
    return "import numpy\n\n\n" + "\n".join(lines) + "\n"


def _q_argument_names(q: Sequence[sp.Symbol], params: Sequence[sp.Symbol]) -> dict[sp.Symbol, str]:
    """A local variable per joint variable: its own name when that is a safe identifier (not
    starting with ``_``, not a parameter's, not ``numpy``), else ``_q<i>``."""
    names = {}
    used = {str(s) for s in params}
    for i, s in enumerate(q):
        ident = str(s)
        if not is_identifier(ident) or ident.startswith("_") or ident in used or ident == "numpy":
            ident = f"_q{i}"
        used.add(ident)
        names[s] = ident
    return names


def q_function_source(
    name: str, m: sp.MatrixBase, q: Sequence[sp.Symbol], *, cse: bool = True
) -> str:
    """Source of ``name(q, *, <parameters>)`` evaluating ``m``, a matrix in the joint variables
    ``q``: ``q`` of shape ``(n,)`` or ``(N, n)`` gives ``m.shape`` or ``(N,) + m.shape``, float64
    (a ValueError for another shape). The other free symbols of ``m`` become keyword-only arguments
    named after them, which must be Python identifiers (an ArgumentError otherwise)."""
    params = _keyword_parameters(
        m,
        q,
        reserved=("q", "numpy"),
        hint="bind it with lambdify(parameters=...) or choose another symbol name",
    )
    q_names = _q_argument_names(q, params)
    m = m.xreplace({s: sp.Symbol(ident, real=True) for s, ident in q_names.items()})
    n = len(q)
    intake = [
        "    _q = numpy.asarray(q, dtype=numpy.float64)",
        f"    if _q.ndim not in (1, 2) or _q.shape[-1] != {n}:",
        f'        raise ValueError(f"q: expected shape ({n},) or (N, {n}), got {{_q.shape}}")',
    ]
    intake += [f"    {q_names[s]} = _q[..., {i}]" for i, s in enumerate(q)]
    doc = f"Generated by armlab.symbolic: q of shape ({n},) or (N, {n})"
    return _function_source(name, "q" + _keywords(params), doc, intake, m, cse)


def q_qd_function_source(
    name: str, m: sp.MatrixBase, q: Sequence[sp.Symbol], qd: Sequence[sp.Symbol]
) -> str:
    """Source of ``name(q, qd=None, *, <parameters>)`` evaluating ``m``, a matrix in the joint
    variables ``q`` and rates ``qd``: ``q`` and ``qd`` (zeros if None) of the same shape ``(k,)`` or
    ``(N, k)`` give ``m.shape`` or ``(N,) + m.shape`` (a ValueError for other shapes). The other
    free symbols of ``m`` become keyword-only arguments (an ArgumentError if one cannot)."""
    params = _keyword_parameters(
        m, (*q, *qd), reserved=("q", "qd", "numpy"), hint="bind it in lambdify"
    )
    rename = {s: sp.Symbol(f"_q{i}", real=True) for i, s in enumerate(q)}
    rename |= {s: sp.Symbol(f"_qd{i}", real=True) for i, s in enumerate(qd)}
    m = m.xreplace(rename)
    k = len(q)
    intake = [
        "    _q = numpy.asarray(q, dtype=numpy.float64)",
        "    _v = numpy.zeros_like(_q) if qd is None else numpy.asarray(qd, dtype=numpy.float64)",
        f"    if _q.shape[-1:] != ({k},) or _v.shape != _q.shape or _q.ndim not in (1, 2):",
        f'        raise ValueError(f"q, qd: expected shape ({k},) or (N, {k}), got {{_q.shape}}, '
        '{_v.shape}")',
    ]
    intake += [f"    _q{i} = _q[..., {i}]" for i in range(k)]
    intake += [f"    _qd{i} = _v[..., {i}]" for i in range(k)]
    doc = f"Generated by armlab.symbolic.dynamics: q, qd of shape ({k},) or (N, {k})"
    return _function_source(name, "q, qd=None" + _keywords(params), doc, intake, m, cse=True)


# --------------------------------------------------------------------------------------------------
# lambdify
# --------------------------------------------------------------------------------------------------


def bind_parameters(
    m: sp.MatrixBase,
    parameters: Mapping[str | sp.Symbol, float] | None,
    *,
    variables: Iterable[sp.Symbol],
    known: Iterable[sp.Symbol],
    what: str,
) -> sp.MatrixBase:
    """``m`` with its free parameters (the symbols other than ``variables``) replaced by the values
    of ``parameters`` (keyed by symbol or name). An ArgumentError for a key that names no symbol of
    ``m`` nor of ``known`` (the model's parameters; "not a parameter of this <what>"), for a value
    that is not finite, and for parameters left without a value."""
    variables = set(variables)
    candidates = m.free_symbols - variables
    known_names = {str(s) for s in known}
    bound = {}
    for key, value in (parameters or {}).items():
        matches = [s for s in candidates if str(s) == str(key)]
        if not matches and str(key) not in known_names:
            raise ArgumentError(f"parameters: {key!r} is not a parameter of this {what}")
        x = float(value)
        if not math.isfinite(x):
            raise ArgumentError(f"parameters[{key!r}]: expected a finite number, got {x!r}")
        for s in matches:
            bound[s] = sp.Float(x)
    m = m.xreplace(bound)
    missing = sorted(map(str, m.free_symbols - variables))
    if missing:
        raise ArgumentError(f"parameters: give values for {missing}")
    return m


def function_from_source(source: str, name: str, filename: str) -> Callable[..., np.ndarray]:
    """The function ``name`` that ``source`` defines, compiled as the file ``filename``."""
    namespace: dict[str, Any] = {}
    exec(compile(source, filename, "exec"), namespace)
    return namespace[name]


def checked_q_function(
    raw: Callable[[np.ndarray], np.ndarray], n: int, doc: str
) -> Callable[[Any], np.ndarray]:
    """``raw`` called with q as a float64 array, after a ShapeError for a shape other than ``(n,)``
    or ``(N, n)`` and for NaN or inf; ``doc`` is its docstring."""

    def evaluate(q: Any) -> np.ndarray:
        arr = np.asarray(q, dtype=np.float64)
        if arr.ndim not in (1, 2) or arr.shape[-1] != n:
            raise ShapeError(f"q: expected shape ({n},) or (N, {n}), got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ShapeError("q: holds NaN or inf")
        return raw(arr)

    evaluate.__doc__ = doc
    return evaluate
