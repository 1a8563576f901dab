"""The canvas of the raster figures: a picture of a size in inches at :data:`DPI`, its font (DejaVu
Sans, the font matplotlib ships and draws with, read from matplotlib's package data without importing
matplotlib), and the conversions from points and colours to what ``armlab._core.Canvas`` takes
(pixels, RGBA in [0, 1])."""

from __future__ import annotations

import functools
import importlib.util
from pathlib import Path
from typing import Any

from armlab import _core
from armlab._extras import message
from armlab.errors import MissingExtraError
from armlab.viz.look import to_rgb

__all__ = ["DPI", "Picture", "font_bytes", "px", "rgba"]

#: Pixels per inch of the raster figures (that of matplotlib's saved figures, ``SAVE_DPI``).
DPI = 150.0
#: The font file, inside matplotlib's package.
_FONT = Path("mpl-data") / "fonts" / "ttf" / "DejaVuSans.ttf"


@functools.cache
def font_bytes() -> bytes:
    """The bytes of DejaVu Sans from matplotlib's package data (the ``plot`` extra installs it).
    Raises :class:`~armlab.errors.MissingExtraError` when matplotlib is not installed."""
    try:
        spec = importlib.util.find_spec("matplotlib")
    except (ImportError, ValueError):
        spec = None
    if spec is None or not spec.submodule_search_locations:
        raise MissingExtraError(message("plotting", "plot"))
    for folder in spec.submodule_search_locations:
        path = Path(folder) / _FONT
        if path.is_file():
            return path.read_bytes()
    raise MissingExtraError(message("plotting", "plot"))


def px(points: float) -> float:
    """A length in points (1/72 in) as pixels at :data:`DPI`."""
    return points * DPI / 72.0


def rgba(color: Any, alpha: float = 1.0) -> tuple[float, float, float, float]:
    """``color`` (``"#rrggbb"``, a grey level string such as ``"0.35"``, or an RGB triple in [0, 1])
    with opacity ``alpha`` in [0, 1], as the canvas takes it."""
    if isinstance(color, str) and _is_grey(color):
        g = float(color)
        return (g, g, g, float(alpha))
    r, g, b = (float(v) for v in to_rgb(color))
    return (r, g, b, float(alpha))


def _is_grey(s: str) -> bool:
    try:
        return 0.0 <= float(s) <= 1.0
    except ValueError:
        return False


class Picture:
    """A white picture ``width`` x ``height`` inches at :data:`DPI` (``canvas``: the compiled
    canvas, drawn on in pixels) with text in points."""

    def __init__(self, width: float, height: float) -> None:
        self.width_px = max(1, round(width * DPI))
        self.height_px = max(1, round(height * DPI))
        self.canvas = _core.Canvas(self.width_px, self.height_px, font_bytes())

    def text(
        self,
        s: str,
        x: float,
        y: float,
        size: float,
        color: Any = "#000000",
        *,
        ha: float = 0.0,
        va: str = "baseline",
        rotation: float = 0.0,
    ) -> None:
        """Draws ``s`` at ``size`` points anchored at (x, y) px (see ``Canvas.text``)."""
        self.canvas.text(s, x, y, px(size), rgba(color), ha=ha, va=va, rotation=rotation)

    def text_width(self, s: str, size: float) -> float:
        """The advance width (px) of ``s`` at ``size`` points."""
        return self.canvas.text_extent(s, px(size))[0]

    def save(self, path: Path | str) -> Path:
        """Writes the picture as a PNG file at ``path`` (its folder made when missing)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        self.canvas.png(str(path))
        return path
