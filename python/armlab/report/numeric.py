"""Numeric helpers of the report: pose errors, the error measure of the peer comparisons, the
report's lengths of a PRRR-family arm, random states, and the report's inverse kinematics run
literally."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = [
    "home_q",
    "lengths",
    "pose_error",
    "random_states",
    "rel",
    "report_ik_procedure",
    "rot_angle",
]


def rot_angle(r: np.ndarray) -> float:
    """Angle (rad) of a rotation matrix."""
    c = (float(np.trace(r)) - 1.0) / 2.0
    return math.acos(max(-1.0, min(1.0, c)))


def pose_error(target: np.ndarray, reached: np.ndarray) -> tuple[float, float]:
    """(position error m, orientation error rad) between two poses."""
    dp = float(np.linalg.norm(target[:3, 3] - reached[:3, 3]))
    return dp, rot_angle(target[:3, :3] @ reached[:3, :3].T)


def rel(a: Any, b: Any) -> float:
    """``max |a - b| / max(1, max |b|)``: the error measure of the errata's peer comparisons."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def lengths(robot: Any) -> dict[str, float]:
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


def random_states(robot: Any, count: int, seed: int) -> list[tuple[np.ndarray, ...]]:
    """``count`` random states ``(q, qd, qdd, tau)``, each (n,): ``q`` uniform within the limits,
    ``qd`` and ``qdd`` standard normal, ``tau`` the gravity torque plus noise of 10 N m (or N)."""
    rng = np.random.default_rng(seed)
    qs = robot.random_q(count, seed=seed)
    out = []
    for q in qs:
        qd, qdd = rng.normal(size=robot.n), rng.normal(size=robot.n)
        tau = robot.rnea(q, np.zeros(robot.n), np.zeros(robot.n)) + rng.normal(size=robot.n) * 10.0
        out.append((q, qd, qdd, tau))
    return out


def home_q(robot: Any) -> np.ndarray:
    """The arm's ``home`` pose (zeros when the model names none): ``(n,)`` m, rad."""
    return robot.pose("home") if "home" in robot.poses else np.zeros(robot.n)
