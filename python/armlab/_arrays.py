"""Input checks shared by the public API: shapes, dtypes and finiteness, with clear messages."""

from __future__ import annotations

import numbers
import operator
from typing import Any

import numpy as np

from armlab.errors import ArgumentError, ShapeError

_F64 = np.dtype(np.float64)


def as_f64(x: Any, what: str) -> np.ndarray:
    """``x`` as a C-contiguous float64 array (a view when it already is one, never the caller's buffer
    mutated); raises :class:`ShapeError` for non-numeric input."""
    if type(x) is np.ndarray and x.dtype is _F64 and x.flags.c_contiguous:
        return x
    try:
        a = np.asarray(x)
    except (ValueError, TypeError) as e:  # ragged lists and the like
        raise ShapeError(
            f"{what}: expected an array of real numbers, got {type(x).__name__}: {e}"
        ) from e
    if a.dtype.kind not in "iuf":
        raise ShapeError(
            f"{what}: expected real numbers (float or int), got an array of dtype {a.dtype}"
        )
    return np.ascontiguousarray(a, dtype=np.float64)


def check_finite(a: np.ndarray, what: str) -> None:
    """Raises :class:`ShapeError` naming the first NaN or inf entry of ``a``."""
    if not np.isfinite(a).all():
        idx = tuple(int(i) for i in np.argwhere(~np.isfinite(a))[0])
        where = ", ".join(map(str, idx))
        v = float(a[idx])
        shown = "NaN" if v != v else ("inf" if v > 0 else "-inf")
        raise ShapeError(f"{what}[{where}] is {shown}: expected a finite number")


def joint_array(x: Any, n: int, what: str = "q") -> np.ndarray:
    """A joint vector ``(n,)`` or batch ``(N, n)`` as float64, checked for shape (not finiteness)."""
    a = as_f64(x, what)
    if a.ndim == 1:
        if a.shape[0] != n:
            raise ShapeError(f"{what}: expected {n} joint values, got {a.shape[0]}")
    elif a.ndim == 2:
        if a.shape[1] != n:
            raise ShapeError(f"{what}: expected shape (N, {n}), got {a.shape}")
    else:
        raise ShapeError(f"{what}: expected shape ({n},) or (N, {n}), got {a.shape}")
    return a


def matrix(x: Any, shape: tuple[int, ...], what: str) -> np.ndarray:
    """``x`` as a finite float64 array of exactly ``shape``."""
    a = as_f64(x, what)
    if a.shape != shape:
        raise ShapeError(f"{what}: expected shape {shape}, got {a.shape}")
    check_finite(a, what)
    return a


def real(x: Any, what: str, *, low: float = -np.inf, high: float = np.inf, unit: str = "") -> float:
    """``x`` as a finite float within ``[low, high]``: any real number (Python or numpy scalar, or a
    0-d array; not a bool); raises :class:`~armlab.errors.ArgumentError` naming ``what``, the range
    and what was given."""
    value = x.item() if isinstance(x, np.ndarray) and x.ndim == 0 else x
    shown = f" ({unit})" if unit else ""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ArgumentError(f"{what}: expected a number{shown}, got {type(x).__name__} {x!r}")
    f = float(value)
    if not (low <= f <= high):  # False for NaN as well
        lo = "" if low == -np.inf else f">= {low:g}"
        hi = "" if high == np.inf else f"<= {high:g}"
        bounds = " and ".join(b for b in (lo, hi) if b) or "finite"
        raise ArgumentError(f"{what}: expected a number {bounds}{shown}, got {x!r}")
    if not np.isfinite(f):
        raise ArgumentError(f"{what}: expected a finite number{shown}, got {x!r}")
    return f


def count(x: Any, what: str, *, low: int = 0) -> int:
    """``x`` as an int >= ``low`` (a Python or numpy integer, not a bool or a float); raises
    :class:`~armlab.errors.ArgumentError` naming ``what``."""
    if isinstance(x, (bool, np.bool_)):
        raise ArgumentError(f"{what}: expected an integer >= {low}, got {x!r}")
    try:
        k = operator.index(x)
    except TypeError:
        raise ArgumentError(
            f"{what}: expected an integer >= {low}, got {type(x).__name__} {x!r}"
        ) from None
    if k < low:
        raise ArgumentError(f"{what}: expected an integer >= {low}, got {k}")
    return k
