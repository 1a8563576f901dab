"""2D panels of the raster figures, laid out as matplotlib lays out its axes with armlab's style (the
default rc settings: 10 pt text, 0.8 pt frames, ticks 3.5 pt long outside the frame, a light grid),
so that a raster figure reads as its matplotlib twin: the data limits with 5 % margins, ticks at
round steps (:func:`nice_ticks`, as ``MaxNLocator``), tick labels as matplotlib's default formatter
prints them (:func:`tick_labels`), lines (solid, dashed, dotted), horizontal lines and bands, a
legend at the place where it hides the least data, titles and axis labels.

Pixel coordinates: x right, y down, from the picture's top-left corner; sizes of text and line widths
are points (1/72 in), as matplotlib takes them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from armlab.viz.raster.canvas import DPI, Picture, px, rgba

__all__ = ["Panel", "grid_of_panels", "nice_ticks", "tick_labels"]

#: matplotlib's default rc values the panels use (points, or fractions of the font size for the
#: legend's spacing).
TICK_LENGTH, TICK_PAD, FRAME_WIDTH, LABEL_PAD, TITLE_PAD = 3.5, 3.5, 0.8, 4.0, 6.0
GRID_COLOR, GRID_WIDTH, GRID_ALPHA = "#b0b0b0", 0.8, 0.3
DASHED, DOTTED = (3.7, 1.6), (1.0, 1.65)  # on, off, in line widths
#: The steps :func:`nice_ticks` takes, times a power of ten.
STEPS = (1.0, 2.0, 2.5, 5.0, 10.0)


def nice_ticks(lo: float, hi: float, nbins: int, *, three_d: bool = False) -> np.ndarray:
    """The ticks inside ``[lo, hi]`` as matplotlib's ``MaxNLocator(nbins, steps=[1, 2, 2.5, 5, 10])``
    chooses them (keeping those in the view): the smallest round step (1, 2, 2.5 or 5 times a power
    of ten) at least ``(hi - lo) / nbins`` (times 23/24 on a 3D axis, as mplot3d asks), or a smaller
    one when that leaves fewer than two ticks in the view."""
    if not (math.isfinite(lo) and math.isfinite(hi)) or nbins < 1:
        return np.zeros(0)
    if hi < lo:
        lo, hi = hi, lo
    if hi - lo <= 1e-12 * max(abs(lo), abs(hi), 1e-300):
        return np.array([lo])
    raw = (hi - lo) / nbins * (23.0 / 24.0 if three_d else 1.0)
    scale = 10.0 ** math.floor(math.log10((hi - lo) / nbins))
    steps = [0.1 * s for s in STEPS[:-1]] + list(STEPS) + [10.0 * STEPS[1]]
    big = [k for k, s in enumerate(steps) if s * scale >= raw]
    first = big[0] if big else len(steps) - 1
    eps = 1e-9 * (hi - lo)
    locs = np.zeros(0)
    for k in range(first, -1, -1):
        step = steps[k] * scale
        n0, n1 = math.ceil((lo - eps) / step), math.floor((hi + eps) / step)
        locs = np.arange(n0, n1 + 1) * step
        if np.count_nonzero((locs >= lo) & (locs <= hi)) >= 2:  # counted in the view exactly
            break
    locs[np.abs(locs) < 1e-9 * scale] = 0.0
    return locs


def tick_labels(locs: Sequence[float]) -> list[str]:
    """The labels of ticks ``locs`` as matplotlib's default formatter prints them for a plain range:
    as many decimals as the step needs (all labels alike) and the minus sign U+2212; very large or
    very small ticks in ``1e5`` form."""
    locs = np.asarray(locs, dtype=float)
    if len(locs) == 0:
        return []
    big = float(np.abs(locs).max())
    step = float(np.min(np.diff(locs))) if len(locs) > 1 else (abs(locs[0]) or 1.0)
    if big >= 1e5 or (big > 0 and big < 1e-4):
        return [_minus(f"{v:.3g}".replace("e+0", "e").replace("e-0", "e-")) for v in locs]
    decimals = 0
    while (
        decimals < 12
        and abs(step * 10**decimals - round(step * 10**decimals)) > 1e-6 * step * 10**decimals
    ):
        decimals += 1
    return [_minus(f"{0.0 if abs(v) < 0.5 * 10**-decimals else v:.{decimals}f}") for v in locs]


def _minus(s: str) -> str:
    return s.replace("-", "\u2212")


@dataclass
class _Item:
    """One thing drawn in a panel: a line (x, y arrays), a horizontal line or a horizontal band."""

    kind: str  # "line", "hline", "hspan"
    x: np.ndarray
    y: np.ndarray
    color: Any
    width: float = 1.5
    style: str = "-"
    alpha: float = 1.0
    label: str | None = None


@dataclass
class Panel:
    """A 2D panel at the pixel box ``(x0, y0, x1, y1)`` of a :class:`Picture`: add lines, horizontal
    lines and bands in data units, then :meth:`finish` the limits and ticks and :meth:`draw`."""

    box: tuple[float, float, float, float]
    items: list[_Item] = field(default_factory=list)
    xlim: tuple[float, float] | None = None
    ylim: tuple[float, float] | None = None
    xticks: np.ndarray = field(default_factory=lambda: np.zeros(0))
    yticks: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def line(self, x: Any, y: Any, color: Any, width: float = 1.5, style: str = "-",
             label: str | None = None) -> None:  # fmt: skip
        """A line through the points (x, y) (N,) in data units; ``style`` "-", "--" or ":";
        ``width`` in points."""
        self.items.append(_Item("line", np.asarray(x, float), np.asarray(y, float), color, width,
                                style, label=label))  # fmt: skip

    def hline(self, y: float, color: Any, width: float = 1.0, style: str = "-") -> None:
        """A horizontal line across the panel at ``y`` (data units)."""
        self.items.append(_Item("hline", np.zeros(0), np.array([y], float), color, width, style))

    def hspan(
        self, y0: float, y1: float, color: Any, alpha: float, label: str | None = None
    ) -> None:
        """A band across the panel from ``y0`` to ``y1`` (data units) in ``color`` at ``alpha``."""
        self.items.append(_Item("hspan", np.zeros(0), np.array([y0, y1], float), color, 0.0, "-",
                                alpha, label))  # fmt: skip

    def data_range(self, axis: str) -> tuple[float, float]:
        """The range of the data along "x" or "y" (finite values), or (0, 1) when there is none."""
        vals = [it.x if axis == "x" else it.y for it in self.items]
        vals = [v[np.isfinite(v)] for v in vals if len(v)]
        vals = [v for v in vals if len(v)]
        if not vals:
            return (0.0, 1.0)
        return (float(min(v.min() for v in vals)), float(max(v.max() for v in vals)))

    def finish(
        self, xbins: int = 5, ybins: int = 5, xlim: tuple[float, float] | None = None
    ) -> None:
        """Sets the limits (the data's range with 5 % margins, or ``xlim``) and the ticks."""
        self.xlim = xlim or _with_margins(*self.data_range("x"))
        self.ylim = _with_margins(*self.data_range("y"))
        self.xticks = nice_ticks(*self.xlim, xbins)
        self.yticks = nice_ticks(*self.ylim, ybins)

    def to_px(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(N, 2) pixel positions of the data points (x, y)."""
        assert self.xlim is not None and self.ylim is not None
        x0, y0, x1, y1 = self.box
        (a, b), (c, d) = self.xlim, self.ylim
        return np.column_stack(
            [x0 + (x - a) / (b - a) * (x1 - x0), y1 - (y - c) / (d - c) * (y1 - y0)]
        )


def _with_margins(lo: float, hi: float, margin: float = 0.05) -> tuple[float, float]:
    """The range ``lo..hi`` widened by ``margin`` of its span on each side (matplotlib's
    ``axes.xmargin``). A flat range (a joint held still) is first opened as matplotlib opens it,
    by 5 % of its value on each side (0.05 around 0)."""
    if hi - lo <= 1e-15 * max(abs(lo), abs(hi), 1.0):
        d = 0.05 * abs(lo) if lo != 0 else 0.05
        lo, hi = lo - d, hi + d
    d = margin * (hi - lo)
    return (lo - d, hi + d)


def grid_of_panels(
    width: float,
    height: float,
    rows: int,
    cols: int,
    *,
    left: float = 0.8,
    right: float = 0.2,
    top: float = 0.65,
    bottom: float = 0.55,
    wspace: float = 0.4,
    hspace: float = 0.3,
) -> list[list[Panel]]:
    """``rows`` x ``cols`` panels on a picture ``width`` x ``height`` px, with fixed margins
    (inches) and gaps (fractions of a panel's width or height), as ``Figure.subplots_adjust``
    places them (armlab.viz.style.grid_margins)."""
    dpi = DPI
    w, h = width, height
    aw = (w - (left + right) * dpi) / (cols + wspace * (cols - 1))
    ah = (h - (top + bottom) * dpi) / (rows + hspace * (rows - 1))
    out = []
    for r in range(rows):
        y0 = top * dpi + r * ah * (1 + hspace)
        out.append([
            Panel((left * dpi + c * aw * (1 + wspace), y0, left * dpi + c * aw * (1 + wspace) + aw,
                   y0 + ah))
            for c in range(cols)
        ])  # fmt: skip
    return out


# ----------------------------------------------------------------------------------------------------
# drawing


def _dash(style: str, width: float) -> tuple[float, float] | None:
    """The (on, off) pixels of a line style at ``width`` points (matplotlib scales its dashes by the
    line width)."""
    if style == "--":
        return (px(DASHED[0] * width), px(DASHED[1] * width))
    if style == ":":
        return (px(DOTTED[0] * width), px(DOTTED[1] * width))
    return None


def draw_grid(pic: Picture, p: Panel, x: bool = True, y: bool = True) -> None:
    """The panel's grid lines at its ticks, light, below the data."""
    x0, y0, x1, y1 = p.box
    segs = []
    if x:
        segs += [((u, y0), (u, y1)) for u in p.to_px(p.xticks, np.zeros(len(p.xticks)))[:, 0]]
    if y:
        segs += [((x0, v), (x1, v)) for v in p.to_px(np.zeros(len(p.yticks)), p.yticks)[:, 1]]
    if segs:
        xy = _snap(np.array(segs, float), px(GRID_WIDTH))
        pic.canvas.segments(xy, rgba(GRID_COLOR, GRID_ALPHA), px(GRID_WIDTH), clip=p.box)


def _snap(xy: np.ndarray, width_px: float) -> np.ndarray:
    """Axis-aligned segments moved onto whole pixels (as matplotlib snaps grid lines and ticks):
    a line of an odd number of pixels centred on a pixel's centre."""
    w = max(1, round(width_px))
    off = 0.5 if w % 2 else 0.0
    return np.floor(xy) + off


def draw_items(pic: Picture, p: Panel) -> None:
    """The panel's bands, horizontal lines and lines, in the order they were added."""
    x0, y0, x1, y1 = p.box
    for it in p.items:
        color = rgba(it.color, it.alpha)
        if it.kind == "hspan":
            (_, ya), (_, yb) = p.to_px(np.zeros(2), it.y)
            pic.canvas.fill_rect(x0, min(ya, yb), x1, max(ya, yb), color, clip=p.box)
        elif it.kind == "hline":
            v = p.to_px(np.zeros(1), it.y)[0, 1]
            xy = np.array([[x0, v], [x1, v]])
            pic.canvas.polyline(xy, color, px(it.width), dash=_dash(it.style, it.width), clip=p.box)
        else:
            xy = p.to_px(it.x, it.y)
            pic.canvas.polyline(
                xy, color, px(it.width), dash=_dash(it.style, it.width), cap="butt", clip=p.box
            )


def draw_frame(pic: Picture, p: Panel, *, xlabels: bool = True, size: float = 10.0) -> None:
    """The panel's frame, its ticks outside it and the tick labels (x labels only with
    ``xlabels``; the x ticks too, then)."""
    x0, y0, x1, y1 = p.box
    w = px(FRAME_WIDTH)
    black = rgba("#000000")
    frame = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]])
    pic.canvas.polyline(_snap(frame, w), black, w, cap="square")
    tl = px(TICK_LENGTH)
    segs = []
    if xlabels:
        xs = p.to_px(p.xticks, np.zeros(len(p.xticks)))[:, 0]
        segs += [((u, y1), (u, y1 + tl)) for u in xs]
        for u, s in zip(xs, tick_labels(p.xticks)):
            pic.text(s, u, y1 + tl + px(TICK_PAD), size, ha=0.5, va="top")
    ys = p.to_px(np.zeros(len(p.yticks)), p.yticks)[:, 1]
    segs += [((x0 - tl, v), (x0, v)) for v in ys]
    for v, s in zip(ys, tick_labels(p.yticks)):
        pic.text(s, x0 - tl - px(TICK_PAD), v, size, ha=1.0, va="center")
    if segs:
        pic.canvas.segments(_snap(np.array(segs, float), w), black, w)


def tick_label_width(pic: Picture, p: Panel, size: float = 10.0) -> float:
    """The widest y tick label of the panel (px)."""
    return max((pic.text_width(s, size) for s in tick_labels(p.yticks)), default=0.0)


def draw_labels(
    pic: Picture,
    p: Panel,
    *,
    xlabel: str | None = None,
    ylabel: str | None = None,
    ylabel_size: float = 10.0,
    title: str | None = None,
    title_loc: str = "center",
    title_size: float = 10.0,
    tick_size: float = 10.0,
) -> None:
    """The axis labels beyond the tick labels (and their pads, as matplotlib places them) and the
    title above the panel."""
    x0, y0, x1, y1 = p.box
    if xlabel:
        asc_desc = sum(pic.canvas.text_extent("lp", px(tick_size))[1:])
        y = y1 + px(TICK_LENGTH + TICK_PAD + LABEL_PAD) + asc_desc
        pic.text(xlabel, (x0 + x1) / 2, y, 10.0, ha=0.5, va="top")
    if ylabel:
        x = x0 - px(TICK_LENGTH + TICK_PAD + LABEL_PAD) - tick_label_width(pic, p, tick_size)
        pic.text(ylabel, x, (y0 + y1) / 2, ylabel_size, ha=0.5, va="bottom", rotation=90.0)
    if title:
        x, ha = {"left": (x0, 0.0), "center": ((x0 + x1) / 2, 0.5)}[title_loc]
        pic.text(title, x, y0 - px(TITLE_PAD), title_size, ha=ha, va="bottom")


#: matplotlib's legend locations in its order of preference for "best": (x, y) of the box's
#: anchor as fractions of the panel (0 left / bottom, 1 right / top).
_PLACES = (
    (1, 1),
    (0, 1),
    (0, 0),
    (1, 0),
    (1, 0.5),
    (0, 0.5),
    (1, 0.5),
    (0.5, 0),
    (0.5, 1),
    (0.5, 0.5),
)


def draw_legend(pic: Picture, p: Panel, size: float = 8.0) -> None:
    """A legend of the labelled items (a line sample, or a patch for a band) at the place among
    matplotlib's nine that covers the fewest data points, framed and over the data."""
    entries = [it for it in p.items if it.label]
    if not entries:
        return
    fs = px(size)
    pad, spacing, handle, gap, border = 0.4 * fs, 0.5 * fs, 2.0 * fs, 0.8 * fs, 0.5 * fs
    _, asc, desc = pic.canvas.text_extent("lp", fs)
    row = asc + desc
    text_w = max(pic.text_width(it.label or "", size) for it in entries)
    bw = 2 * pad + handle + gap + text_w
    bh = 2 * pad + len(entries) * row + (len(entries) - 1) * spacing
    x0, y0, x1, y1 = p.box
    lines = [p.to_px(it.x, it.y) for it in p.items if it.kind == "line"]
    lines += [p.to_px(np.array(p.xlim), np.repeat(it.y, 2)) for it in p.items if it.kind == "hline"]
    bands = [p.to_px(np.array(p.xlim), it.y)[:, 1] for it in p.items if it.kind == "hspan"]
    pts = np.concatenate(lines) if lines else np.zeros((0, 2))
    best, where = None, (0.0, 0.0)
    for fx, fy in _PLACES:
        bx = x0 + border + fx * (x1 - x0 - 2 * border - bw)
        by = y1 - border - bh - fy * (y1 - y0 - 2 * border - bh)
        rect = (bx, by, bx + bw, by + bh)
        # matplotlib's badness: the data vertices inside, the bands overlapping, the lines crossing
        inside = int(np.count_nonzero((pts[:, 0] >= bx) & (pts[:, 0] <= bx + bw)
                                      & (pts[:, 1] >= by) & (pts[:, 1] <= by + bh)))  # fmt: skip
        inside += sum(1 for b in bands if min(b) <= by + bh and max(b) >= by)
        inside += sum(1 for xy in lines if _crosses(xy, rect))
        if best is None or inside < best:
            best, where = inside, (bx, by)
        if best == 0:
            break
    bx, by = where
    box = np.array([[bx, by], [bx + bw, by], [bx + bw, by + bh], [bx, by + bh]])
    pic.canvas.polygons(box[None], rgba("#ffffff", 0.8), edge_width=px(FRAME_WIDTH),
                        edge_rgba=rgba("0.8", 0.8))  # fmt: skip
    for k, it in enumerate(entries):
        yc = by + pad + k * (row + spacing) + row / 2
        hx = bx + pad
        if it.kind == "hspan":
            pic.canvas.fill_rect(hx, yc - 0.35 * row, hx + handle, yc + 0.35 * row,
                                 rgba(it.color, it.alpha))  # fmt: skip
        else:
            xy = np.array([[hx, yc], [hx + handle, yc]])
            pic.canvas.polyline(xy, rgba(it.color), px(it.width), dash=_dash(it.style, it.width))
        pic.text(it.label or "", hx + handle + gap, yc, size, ha=0.0, va="center")


def _crosses(xy: np.ndarray, rect: tuple[float, float, float, float]) -> bool:
    """Whether the polyline ``xy`` (N, 2) px passes through the rectangle ``(x0, y0, x1, y1)``:
    some segment meets it (Liang and Barsky's clipping of each segment, all at once)."""
    if len(xy) < 2:
        return False
    a, b = xy[:-1], xy[1:]
    d = b - a
    t0, t1 = np.zeros(len(a)), np.ones(len(a))
    ok = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
    for k, (lo, hi) in enumerate(((rect[0], rect[2]), (rect[1], rect[3]))):
        for pk, qk in ((-d[:, k], a[:, k] - lo), (d[:, k], hi - a[:, k])):
            par = pk == 0
            ok &= ~(par & (qk < 0))
            with np.errstate(divide="ignore", invalid="ignore"):
                r = np.where(par, 0.0, qk / np.where(par, 1.0, pk))
            t0 = np.where(~par & (pk < 0), np.maximum(t0, r), t0)
            t1 = np.where(~par & (pk > 0), np.minimum(t1, r), t1)
    return bool(np.any(ok & (t0 <= t1)))
