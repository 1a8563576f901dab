"""The winding's thermal filter of the sizing (:func:`winding_torque`, re-exported by
:mod:`armlab.drives.sizing`): the equivalent continuous torque of a duty cycle repeated back to back
through a first-order thermal model of the winding."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["winding_torque"]


#: The largest decay exponent (``-log a`` times the samples) one block of :func:`_filter_uniform`
#: spans: ``a^-k`` stays below e^40 (no overflow, and the sums keep their relative precision).
_BLOCK_EXPONENT = 40.0


def _filter_uniform(a: float, ubar: np.ndarray, powers: np.ndarray | None = None) -> np.ndarray:
    """``x_{k+1} = a x_k + (1 - a) ubar_k`` from ``x_0 = 0``, (len(ubar) + 1,), for ``0 < a < 1``
    and ``ubar >= 0`` (squares of torques): in closed form by blocks, ``x_{s+k} = a^k (x_s + (1 -
    a) sum_{j<k} a^{-(j+1)} ubar_{s+j})``, each block short enough that ``a^-k`` stays below
    ``e^40``; the sum's terms are all non-negative, so it keeps its relative precision (scipy's
    ``lfilter`` runs the same recurrence, but importing scipy.signal takes about a second).
    ``powers``: ``a^k`` for k = 0..len(ubar), when the caller has them (one block then, if the last
    is above ``e^-40``)."""
    n = ubar.size
    out = np.empty(n + 1)
    out[0] = 0.0
    if n == 0:
        return out
    if not 0.0 < a < 1.0:
        x = 0.0
        for k in range(n):  # a = 0 (no memory) or 1 (no decay): the recurrence itself
            x = a * x + (1.0 - a) * ubar[k]
            out[k + 1] = x
        return out
    if powers is not None and powers.size == n + 1 and powers[-1] > np.exp(-_BLOCK_EXPONENT):
        out[1:] = powers[1:] * ((1.0 - a) * np.cumsum(ubar / powers[1:]))
        return out
    rate = -np.log(a)
    block = max(1, int(_BLOCK_EXPONENT / rate))
    x = 0.0
    for s in range(0, n, block):
        u = ubar[s : s + block]
        k = np.arange(1, u.size + 1)
        grow = np.exp(k * rate)  # a^-k
        out[s + 1 : s + 1 + u.size] = (x + (1.0 - a) * np.cumsum(u * grow)) / grow
        x = out[s + u.size]
    return out


def _winding_grid(t: np.ndarray, time_constant: float) -> tuple:
    """What :func:`winding_torque` needs of the time axis ``t`` (N >= 2,) alone: whether it is
    uniform, the decay over each interval (a scalar when uniform), the decay over the whole cycle
    and, when uniform, the start's decay at each sample ``a^k``."""
    dt = np.diff(t)
    a = np.exp(-dt / time_constant)
    decay = float(np.prod(a))
    if bool(np.all(np.abs(dt - dt[0]) <= 1e-9 * dt[0])):
        return True, float(a[0]), decay, np.exp(-np.arange(t.size) * (dt[0] / time_constant))
    return False, a, decay, None


def winding_torque(
    tau_m: Any, t: Any, time_constant: float, grid: tuple | None = None,
    squares: np.ndarray | None = None,
) -> float:  # fmt: skip
    """The equivalent continuous torque of a duty cycle repeated back to back, for a winding of
    thermal ``time_constant`` (s): ``sqrt(max_t x(t))`` with ``x' = (tau_m^2 - x) / time_constant``
    in its periodic steady state (``x(T) = x(0)``), integrated exactly over each sample interval
    with ``tau_m^2`` at the interval's mean. ``tau_m`` (N,) N m, ``t`` (N,) s. It tends to the RMS
    for a time constant long against the cycle and to the peak for a short one; a single sample (a
    held load) gives ``|tau_m|``. ``grid``: what the time axis gives alone (``_winding_grid(t,
    time_constant)``), kept by the sizing for the many torques of one load case; ``squares``:
    ``tau_m^2`` when the caller has it."""
    u = np.asarray(tau_m, dtype=float) ** 2 if squares is None else squares
    t = np.asarray(t, dtype=float)
    if u.size < 2:
        return float(np.sqrt(u.max()))
    uniform, a, decay, start = grid if grid is not None else _winding_grid(t, time_constant)
    ubar = 0.5 * (u[1:] + u[:-1])
    if uniform:  # the response to the load from rest, plus the start's own decay x0 a^k
        rest = _filter_uniform(a, ubar, start)
        x0 = rest[-1] / (1.0 - decay) if decay < 1.0 else float(ubar.mean())
        x = rest + x0 * start
        return float(np.sqrt(x.max()))

    def run(x0: float) -> np.ndarray:
        x = np.empty(u.size)
        x[0] = x0
        for k in range(a.size):
            x[k + 1] = a[k] * x[k] + (1.0 - a[k]) * ubar[k]
        return x

    x0 = run(0.0)[-1] / (1.0 - decay) if decay < 1.0 else float(ubar.mean())
    return float(np.sqrt(run(x0).max()))
