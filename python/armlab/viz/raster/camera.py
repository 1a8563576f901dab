"""The camera of the raster 3D figures: the perspective view mplot3d takes for an elevation and an
azimuth, a box aspect and axis limits, mapped onto a square of the picture as a 3D axes lays it
out, so that a raster figure frames the arm as its matplotlib twin does.

The model (that of mplot3d, written here from its description): the axis limits are scaled into a
box whose sides are the box aspect, normalised to a fixed diagonal; the eye sits 10 box units from
the box's centre towards (elevation, azimuth), its screen "up" the projection of +z; points are
projected in perspective with a focal length of 1 and the square of the axes shows the window
-0.095..0.09 of the projected plane in both directions. Lengths are metres, angles degrees, screen
positions pixels (x right, y down).
"""

from __future__ import annotations

import math

import numpy as np

from armlab.errors import ArgumentError

__all__ = ["Camera", "equal_limits", "BOX_DIAGONAL", "EYE_DISTANCE", "VIEW_WINDOW"]

#: The length of the box's diagonal (box units) whatever its aspect: mplot3d's scale
#: 1.8294640721620434 times 25/24 (its margins since matplotlib 3.9).
BOX_DIAGONAL = 1.8294640721620434 * 25.0 / 24.0
#: The eye's distance from the box's centre (box units); the focal length is 1.
EYE_DISTANCE = 10.0
#: The part of the projected plane the axes' square shows, in both directions.
VIEW_WINDOW = (-0.95 / EYE_DISTANCE, 0.9 / EYE_DISTANCE)


def equal_limits(
    lo: np.ndarray, hi: np.ndarray, floor_z: float | None
) -> tuple[np.ndarray, np.ndarray]:
    """The axis limits (3, 2) m and the box aspect (3,) that frame the box ``lo``..``hi`` (3,) m with
    equal scaling (1 m as long on x, y and z): x and y a square around the box's centre, 6 % of its
    largest side beyond it, z from the floor ``floor_z`` (m; when given and at the box's bottom)
    or that margin below, to the margin above (as :func:`armlab.viz.style.update_bounds`)."""
    lo = np.array(lo, dtype=float)
    hi = np.array(hi, dtype=float)
    if lo.shape != (3,) or hi.shape != (3,) or not np.all(np.isfinite(np.r_[lo, hi])):
        raise ArgumentError(f"lo, hi: expected two finite (3,) points, got {lo!r} and {hi!r}")
    if floor_z is not None:
        lo[2] = min(lo[2], floor_z)
    span = hi - lo
    pad = 0.06 * max(float(span.max()), 1e-6)
    centre = (lo + hi) / 2.0
    half = max(span[0], span[1]) / 2.0 + pad
    on_floor = floor_z is not None and abs(lo[2] - floor_z) < 1e-12
    zlo = lo[2] if on_floor else lo[2] - pad
    zhi = hi[2] + pad
    limits = np.array(
        [[centre[0] - half, centre[0] + half], [centre[1] - half, centre[1] + half], [zlo, zhi]]
    )
    return limits, limits[:, 1] - limits[:, 0]


class Camera:
    """The projection of a 3D axes onto the picture.

    Args:
        limits: (3, 2) the x, y and z axis limits, m (each lower < upper).
        aspect: (3,) the box aspect (the sides' ratios; scaled here to :data:`BOX_DIAGONAL`).
        elev, azim: the camera's elevation and azimuth, degrees (mplot3d's convention).
        square: ``(x0, y0, side)`` px: the axes' square on the picture, its top-left corner and side.
    """

    def __init__(
        self,
        limits: np.ndarray,
        aspect: np.ndarray,
        elev: float,
        azim: float,
        square: tuple[float, float, float],
    ) -> None:
        limits = np.asarray(limits, dtype=float)
        aspect = np.asarray(aspect, dtype=float)
        if limits.shape != (3, 2) or not np.all(np.isfinite(limits)):
            raise ArgumentError(f"limits: expected finite (3, 2) limits, got {limits!r}")
        if not np.all(limits[:, 1] > limits[:, 0]):
            raise ArgumentError(f"limits: expected each lower limit below its upper, got {limits}")
        if aspect.shape != (3,) or not np.all(np.isfinite(aspect) & (aspect > 0)):
            raise ArgumentError(f"aspect: expected three positive numbers, got {aspect!r}")
        if not (math.isfinite(elev) and math.isfinite(azim)):
            raise ArgumentError(f"elev, azim: expected finite angles, got {elev!r}, {azim!r}")
        self.limits = limits
        self.elev, self.azim = float(elev), float(azim)
        self.square = tuple(float(v) for v in square)
        box = aspect * BOX_DIAGONAL / np.linalg.norm(aspect)
        e, a = math.radians(elev), math.radians(azim)
        towards = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
        right = np.cross([0.0, 0.0, 1.0], towards)
        right /= np.linalg.norm(right)
        up = np.cross(towards, right)
        eye = box / 2.0 + EYE_DISTANCE * towards
        # data (m) -> box units -> the eye's axes (right, up, towards): one affine map
        scale = box / (limits[:, 1] - limits[:, 0])
        rot = np.array([right, up, towards])
        self._a = rot * scale  # (3, 3): rot @ diag(scale)
        self._b = -rot @ (limits[:, 0] * scale + eye)
        self.eye = towards

    def view(self, points: np.ndarray) -> np.ndarray:
        """(..., 3) the points (..., 3) m in the eye's axes (right, up, towards the eye), box units
        (the eye at the origin; points in front have a negative third coordinate)."""
        return np.asarray(points, dtype=float) @ self._a.T + self._b

    def projected(self, points: np.ndarray) -> np.ndarray:
        """(..., 2) the points (..., 3) m on the projected plane (x right, y up; focal length 1),
        where :data:`VIEW_WINDOW` is the axes' square."""
        v = self.view(points)
        return v[..., :2] / -v[..., 2:3]

    def depth(self, points: np.ndarray) -> np.ndarray:
        """(...,) the distance of the points (..., 3) m from the eye along the view, box units
        (larger is farther)."""
        return -self.view(points)[..., 2]

    def to_px(self, points: np.ndarray) -> np.ndarray:
        """(..., 2) the pixel positions (x right, y down) of the points (..., 3) m."""
        p = self.projected(points)
        x0, y0, side = self.square
        lo, hi = VIEW_WINDOW
        k = side / (hi - lo)
        return np.stack([x0 + (p[..., 0] - lo) * k, y0 + (hi - p[..., 1]) * k], axis=-1)
