"""The viridis colour map of the raster figures (times along a tool path, the colour bar): a compact
table of the published map (viridis, by Stéfan van der Walt and Nathaniel Smith, is released to the
public domain, CC0) interpolated linearly, within one level of 255 of its 256 published colours."""

from __future__ import annotations

import numpy as np

__all__ = ["viridis"]

#: (position of the published map's colour, 0..255; that colour), chosen so that linear
#: interpolation between them stays within one level of 255 of every published colour.
_VIRIDIS = (
    (0, "#440154"), (19, "#481c6e"), (35, "#46307e"), (53, "#404688"), (78, "#34618d"),
    (120, "#23898e"), (141, "#1e9d89"), (154, "#23a983"), (166, "#2fb47c"), (181, "#48c16e"),
    (197, "#69cd5b"), (216, "#98d83e"), (234, "#c8e020"), (242, "#dde318"), (248, "#ece51b"),
    (254, "#fbe723"), (255, "#fde725"),
)  # fmt: skip
_AT = np.array([k for k, _ in _VIRIDIS], dtype=float) / 255.0
_RGB = np.array([[int(h[j : j + 2], 16) / 255.0 for j in (1, 3, 5)] for _, h in _VIRIDIS])


def viridis(x: np.ndarray | float) -> np.ndarray:
    """(..., 4) RGBA in [0, 1] (opaque) of the values ``x`` (...) in [0, 1] (values outside are
    clipped to it; NaN gives NaN)."""
    v = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
    out = np.empty((*v.shape, 4))
    for c in range(3):
        out[..., c] = np.interp(v, _AT, _RGB[:, c])
    out[..., 3] = 1.0
    return out
