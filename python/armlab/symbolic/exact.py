"""Exact SymPy numbers from the floats of a model description.

A model file holds floats: 0.3 m, -1.5707963267948966 rad, rotation entries such as 0.7071067811865476.
The derivation reads them as the exact numbers they stand for, so that its expressions are the ones a
person writes by hand (``3/10``, ``-pi/2``, ``sqrt(2)/2``) and simplify exactly:

- a length becomes the rational that ``repr`` prints (0.3 -> 3/10), equal to the float it came from;
- an angle within 1e-12 of ``k pi / n`` (n <= 360: every half degree) becomes that multiple of pi;
- a rotation entry within 1e-12 of 0, +-1, +-1/2, +-sqrt(2)/2 or +-sqrt(3)/2 becomes that number;

any other value stays a SymPy Float. :func:`number` is the entry point; SymPy input is kept as given.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import sympy as sp

from armlab.errors import ModelError

__all__ = ["exact_angle", "exact_length", "exact_unit", "finite", "number"]

# Largest denominator n of an angle k*pi/n recognised as exact (360: every half degree).
_PI_DENOMINATOR = 360
# Values within this distance of an exact candidate are replaced by it.
_EXACT_TOL = 1e-12


def finite(value: Any, what: str) -> float:
    """``value`` as a finite float; a ModelError naming ``what`` if it is not a number or not finite."""
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"{what}: expected a number or a SymPy expression, got {value!r}") from exc
    if not math.isfinite(x):
        raise ModelError(f"{what}: expected a finite number, got {x!r}")
    return x


def exact_length(x: float) -> sp.Expr:
    """The rational that ``repr(x)`` prints (0.3 -> 3/10): exact, and equal to x as a float."""
    if x == 0.0:
        return sp.Integer(0)
    return sp.Rational(repr(x))


def exact_angle(x: float) -> sp.Expr:
    """``k pi / n`` (n <= 360) if x is that to 1e-12 (-1.5707963... -> -pi/2), else x as a float."""
    if x == 0.0:
        return sp.Integer(0)
    frac = Fraction(x / math.pi).limit_denominator(_PI_DENOMINATOR)
    if abs(float(frac) * math.pi - x) <= _EXACT_TOL:
        return sp.Rational(frac.numerator, frac.denominator) * sp.pi
    return sp.Float(x)


_UNIT_CANDIDATES = tuple(
    (sign * float(value), sign * value)
    for value in (
        sp.Integer(0),
        sp.Integer(1),
        sp.Rational(1, 2),
        sp.sqrt(2) / 2,
        sp.sqrt(3) / 2,
    )
    for sign in (1, -1)
)


def exact_unit(x: float) -> sp.Expr:
    """Rotation entries: 0, +-1, +-1/2, +-sqrt(2)/2, +-sqrt(3)/2 if x is one to 1e-12, else x."""
    for approx, exact in _UNIT_CANDIDATES:
        if abs(x - approx) <= _EXACT_TOL:
            return exact
    return sp.Float(x)


def number(value: Any, kind: str, exact: bool, what: str) -> sp.Expr:
    """A model value as SymPy: SymPy input is kept, numbers are made exact if asked.

    ``kind`` is ``"length"``, ``"angle"`` or ``"unit"`` (``"length"`` also serves masses, inertias and gravity: any
    value whose exact form is the rational it prints as); ``what`` names the value in errors.
    """
    if isinstance(value, sp.Basic):
        return value
    x = finite(value, what)
    if not exact:
        return sp.Integer(0) if x == 0.0 else sp.Float(x)
    if kind == "angle":
        return exact_angle(x)
    if kind == "unit":
        return exact_unit(x)
    return exact_length(x)
