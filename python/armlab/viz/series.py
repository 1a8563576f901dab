"""What the figures over time show, with no plotting library: each joint's display units by
quantity, the quantities' names, and the thinning of long series to what a figure can show. The
matplotlib figures (:mod:`armlab.viz.time`) and the raster ones (:mod:`armlab.viz.raster.time`)
both read it."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from armlab.errors import ArgumentError

__all__ = ["THIN_POINTS", "TITLES", "joint_scale", "thin"]


def joint_scale(robot: Any, i: int, quantity: str) -> tuple[float, str]:
    """The display factor and unit of joint ``i`` of ``robot`` for a quantity ("q", "q_ref",
    "error", "qd", "qd_ref", "qdd", "tau"): revolute angles in degrees, prismatic joints in
    metres, efforts in N m or N. Values shown are the SI values times the factor."""
    prismatic = robot.joint_types[i] == "prismatic"
    if quantity in ("q", "q_ref", "error"):
        return (1.0, "m") if prismatic else (180.0 / math.pi, "deg")
    if quantity in ("qd", "qd_ref"):
        return (1.0, "m/s") if prismatic else (180.0 / math.pi, "deg/s")
    if quantity == "qdd":
        return (1.0, "m/s²") if prismatic else (180.0 / math.pi, "deg/s²")
    if quantity == "tau":
        return (1.0, "N") if prismatic else (1.0, "N m")
    raise ArgumentError(f"quantity: expected q, qd, qdd, tau or error, got {quantity!r}")


THIN_POINTS = 2000
"""The most points a line of a time plot keeps (:func:`thin`): more than a figure's pixels across."""


def thin(t: np.ndarray, y: np.ndarray, points: int = THIN_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """``(t, y)`` with at most about ``points`` samples, keeping each stretch's smallest and largest
    value in time order (so peaks, steps and the saturation plateaus stay as drawn); the first and
    last samples are kept. Short series come back unchanged."""
    n = len(t)
    if n <= points:
        return t, y
    k = max(2, int(np.ceil(2 * n / points)))  # samples per stretch; two kept per stretch
    m = (n - 2) // k * k
    body = np.arange(1, 1 + m).reshape(-1, k)
    vals = y[body]
    lo, hi = body[np.arange(len(body)), vals.argmin(1)], body[np.arange(len(body)), vals.argmax(1)]
    keep = np.sort(np.concatenate([[0], lo, hi, np.arange(1 + m, n)]))
    keep = keep[np.r_[True, keep[1:] != keep[:-1]]]  # (np.unique would import numpy.ma: 20 ms)
    return t[keep], y[keep]


#: The name of each quantity as a panel's axis label shows it.
TITLES = {
    "q": "position",
    "qd": "velocity",
    "qdd": "acceleration",
    "tau": "effort",
    "error": "error, ref − q",
}
