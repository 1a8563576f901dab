"""armlab._core.Canvas, the compiled raster canvas of the CLI's figures, end to end.

Expected pixels come from coverage computed by hand (areas of overlap, the source-over formula);
text metrics from the font's own tables, read with fontTools; PNG files are read back with PIL.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fontTools.ttLib import TTFont  # type: ignore[import-untyped]
from PIL import Image

from armlab._core import Canvas
from armlab.errors import ArgumentError, ShapeError

FONT_PATH = (
    Path(importlib.util.find_spec("matplotlib").submodule_search_locations[0])  # type: ignore[index,union-attr]
    / "mpl-data/fonts/ttf/DejaVuSans.ttf"
)
BLACK = (0.0, 0.0, 0.0, 1.0)


@pytest.fixture(scope="module")
def font() -> bytes:
    return FONT_PATH.read_bytes()


@pytest.fixture(scope="module")
def tables() -> TTFont:
    return TTFont(FONT_PATH)


def darkness(c: Canvas) -> np.ndarray:
    """(255 - red) / 255 per pixel: how much black covers it, for black drawn on white."""
    return (255.0 - c.pixels()[:, :, 0].astype(float)) / 255.0


def ink_box(c: Canvas, level: float = 0.02) -> tuple[int, int, int, int]:
    """(i0, j0, i1, j1), inclusive, of the pixels darker than level."""
    js, is_ = np.nonzero(darkness(c) > level)
    return int(is_.min()), int(js.min()), int(is_.max()), int(js.max())


def overlap(a0: float, a1: float, b0: np.ndarray, b1: np.ndarray) -> np.ndarray:
    return np.clip(np.minimum(a1, b1) - np.maximum(a0, b0), 0.0, None)


def test_a_new_canvas_is_opaque_white(font: bytes) -> None:
    c = Canvas(37, 21, font)
    assert (c.width, c.height) == (37, 21)
    p = c.pixels()
    assert p.shape == (21, 37, 4) and p.dtype == np.uint8
    assert (p == 255).all()


def test_fill_rect_covers_its_pixels_by_their_covered_fraction(font: bytes) -> None:
    c = Canvas(24, 20, font)
    x0, y0, x1, y1 = 2.25, 3.0, 10.5, 8.75
    c.fill_rect(x1, y1, x0, y0, BLACK)  # corners in either order
    i = np.arange(24.0)
    j = np.arange(20.0)
    want = overlap(x0, x1, i, i + 1)[None, :] * overlap(y0, y1, j, j + 1)[:, None]
    got = darkness(c)
    exact = (want == 0) | (want == 1)
    assert np.array_equal(got[exact], want[exact])
    assert np.abs(got - want).max() <= 1 / 255 + 1e-12


def test_pixels_are_source_over_in_straight_alpha(font: bytes) -> None:
    c = Canvas(8, 8, font)
    under = np.array([0.2, 0.4, 0.6, 1.0])
    over = np.array([0.9, 0.1, 0.3, 0.5])
    c.fill_rect(0, 0, 8, 8, tuple(under))
    c.fill_rect(2, 2, 6, 6, tuple(over))
    p = c.pixels()
    want = over[:3] * over[3] + under[:3] * (1 - over[3])
    assert np.abs(p[3, 3, :3] / 255 - want).max() <= 1 / 255
    assert p[3, 3, 3] == 255
    assert np.abs(p[0, 0, :3] / 255 - under[:3]).max() <= 0.5 / 255


def test_a_line_covers_the_rows_of_its_width(font: bytes) -> None:
    for y, w in [(10.5, 2.0), (10.5, 3.0), (10.25, 1.5)]:
        c = Canvas(32, 24, font)
        c.polyline(np.array([[2.0, y], [30.0, y]]), BLACK, w)
        rows = darkness(c)[:, 6:25]
        j = np.arange(24.0)
        want = overlap(y - w / 2, y + w / 2, j, j + 1)
        assert np.abs(rows - want[:, None]).max() <= 1 / 255 + 1e-12, (y, w)


def test_polyline_dashes_caps_and_breaks(font: bytes) -> None:
    c = Canvas(220, 20, font)
    xs = [0.0, 7.0, 13.0, 31.0, 77.0, 150.0, 200.0]
    c.polyline([[x, 10.5] for x in xs], BLACK, 3.0, dash=(10.0, 5.0))
    row = darkness(c)[10, :200]
    phase = np.arange(200) % 15
    assert (row[phase < 10] == 1).all() and (row[phase >= 10] == 0).all()
    # a NaN row breaks the line: nothing between the pieces
    c = Canvas(64, 20, font)
    xy = np.array([[5, 10.5], [20, 10.5], [np.nan, 0], [40, 10.5], [60, 10.5]])
    c.polyline(xy, BLACK, 3.0)
    d = darkness(c)
    want = np.zeros((20, 64))
    want[9:12, 5:20] = 1
    want[9:12, 40:60] = 1
    assert np.array_equal(d, want)
    # square caps reach half the width past the ends, round ones as far (on the axis)
    for cap, reach in [("butt", 0), ("square", 2), ("round", 2)]:
        c = Canvas(40, 20, font)
        c.polyline(np.array([[10.0, 10.0], [30.0, 10.0]]), BLACK, 4.0, cap=cap)
        i0, _, i1, _ = ink_box(c, 0.5)
        assert (i0, i1 + 1) == (10 - reach, 30 + reach), cap
    # no points, one point: nothing
    c = Canvas(10, 10, font)
    c.polyline(np.zeros((0, 2)), BLACK, 1.0)
    c.polyline(np.array([[5.0, 5.0]]), BLACK, 3.0, cap="round")
    assert (c.pixels() == 255).all()


def test_segments_each_in_its_colour(font: bytes) -> None:
    c = Canvas(40, 20, font)
    xy = np.array([[[2, 5.5], [30, 5.5]], [[2, 10.5], [np.inf, 10.5]], [[2, 15.5], [30, 15.5]]])
    cols = np.array([[1, 0, 0, 1], [0, 1, 0, 1], [0, 0, 1, 1.0]])
    c.segments(xy, cols, 1.0)
    p = c.pixels()
    assert p[5, 10].tolist() == [255, 0, 0, 255]
    assert p[10, 10].tolist() == [255, 255, 255, 255]
    assert p[15, 10].tolist() == [0, 0, 255, 255]
    c.segments(xy[:1], (0.0, 1.0, 0.0, 1.0), 1.0)
    assert c.pixels()[5, 10].tolist() == [0, 255, 0, 255]


def test_polygons_cover_their_area_in_order(font: bytes, rng: np.random.Generator) -> None:
    c = Canvas(64, 64, font)
    tri = np.array([[[3.3, 4.1], [58.2, 12.7], [20.9, 60.4]]])
    c.polygons(tri, BLACK)
    (a, b, d) = tri[0]
    area = 0.5 * abs((b[0] - a[0]) * (d[1] - a[1]) - (d[0] - a[0]) * (b[1] - a[1]))
    assert abs(darkness(c).sum() - area) <= 0.01 * area
    # later polygons over earlier ones; the edge in its own colour
    c = Canvas(30, 30, font)
    squares = np.array(
        [[[2, 2], [20, 2], [20, 20], [2, 20]], [[10, 10], [28, 10], [28, 28], [10, 28]]], float
    )
    cols = np.array([[1, 0, 0, 1], [0, 0, 1, 1.0]])
    c.polygons(squares, cols, edge_width=2.0, edge_rgba=(0.0, 1.0, 0.0, 1.0))
    p = c.pixels()
    assert p[5, 5].tolist() == [255, 0, 0, 255]
    assert p[15, 15].tolist() == [0, 0, 255, 255]
    assert p[5, 1].tolist() == [0, 255, 0, 255]  # the first square's left edge, x in [1, 3]
    # edge in the fill colour when edge_rgba is None: the square grown by 1 px
    c = Canvas(30, 30, font)
    c.polygons(squares[:1], BLACK, edge_width=2.0)
    d = darkness(c)
    assert (d[3:19, 1:21] == 1).all() and (d[3:19, 0] == 0).all()
    # a polygon with a NaN vertex is skipped
    c = Canvas(30, 30, font)
    bad = squares.copy()
    bad[1, 2, 0] = np.nan
    c.polygons(bad, cols)
    p = c.pixels()
    assert p[25, 25].tolist() == [255, 255, 255, 255] and p[5, 5].tolist() == [255, 0, 0, 255]


def test_clip_bounds_every_call(font: bytes) -> None:
    clip = (5.0, 4.0, 12.0, 9.0)
    inside = np.zeros((16, 20), bool)
    inside[4:9, 5:12] = True
    calls = [
        lambda c: c.fill_rect(0, 0, 20, 16, BLACK, clip=clip),
        lambda c: c.polyline(np.array([[0, 0], [20, 16.0]]), BLACK, 6.0, clip=clip),
        lambda c: c.segments(np.array([[[0, 6.5], [20, 6.5]]]), BLACK, 3.0, clip=clip),
        lambda c: c.polygons(np.array([[[-5, -5], [40, -5], [-5, 40.0]]]), BLACK, 1.0, clip=clip),
        lambda c: c.text("MMMM", 0.0, 14.0, 20.0, BLACK, clip=clip),
    ]
    for draw in calls:
        c = Canvas(20, 16, font)
        draw(c)
        d = darkness(c)
        assert (d[~inside] == 0).all() and (d[inside] > 0).any()


def test_text_extent_is_the_fonts_advances_and_kerning(font: bytes, tables: TTFont) -> None:
    c = Canvas(10, 10, font)
    upem = tables["head"].unitsPerEm
    cmap = tables.getBestCmap()
    kern = tables["kern"].kernTables[0].kernTable
    for s, size in [("AV", 20.0), ("Tokyo", 13.0), ("x = 1.25", 9.5)]:
        names = [cmap[ord(ch)] for ch in s]
        units = sum(tables["hmtx"][n][0] for n in names)
        units += sum(kern.get((a, b), 0) for a, b in zip(names, names[1:]))
        w, asc, desc = c.text_extent(s, size)
        assert w == pytest.approx(units * size / upem, abs=1e-4)
        assert asc == pytest.approx(tables["hhea"].ascent * size / upem, abs=1e-9)
        assert desc == pytest.approx(-tables["hhea"].descent * size / upem, abs=1e-9)


def test_text_is_anchored_and_turned(font: bytes, tables: TTFont) -> None:
    upem = tables["head"].unitsPerEm
    glyph = tables["glyf"][tables.getBestCmap()[ord("H")]]
    advance = tables["hmtx"][tables.getBestCmap()[ord("H")]][0]
    size = 40.0
    rsb = (advance - glyph.xMax) * size / upem
    top = glyph.yMax * size / upem
    c = Canvas(200, 100, font)
    c.text("HH", 150.0, 70.0, size, BLACK, ha=1.0)
    _, j0, i1, j1 = ink_box(c)
    assert abs(i1 + 1 - (150.0 - rsb)) <= 1 and abs(j1 + 1 - 70.0) <= 1
    assert abs(j0 - (70.0 - top)) <= 1
    w, asc, desc = c.text_extent("H", 30.0)
    for va, baseline in [
        ("top", 50 + asc),
        ("bottom", 50 - desc),
        ("center", 50 + (asc - desc) / 2),
    ]:
        c = Canvas(60, 100, font)
        c.text("H", 10.0, 50.0, 30.0, BLACK, va=va)
        assert abs(ink_box(c)[3] + 1 - baseline) <= 1, va
    flat = Canvas(200, 200, font)
    flat.text("Height", 40.0, 100.0, 24.0, BLACK)
    a0, b0, a1, b1 = ink_box(flat)
    up = Canvas(200, 200, font)
    up.text("Height", 100.0, 150.0, 24.0, BLACK, rotation=90.0)
    c0, d0, c1, d1 = ink_box(up)
    assert abs((c1 - c0) - (b1 - b0)) <= 1 and abs((d1 - d0) - (a1 - a0)) <= 1
    assert d1 < 151 and c0 < 100 < c1  # reading upwards from the anchor, baseline at x = 100


def test_png_holds_the_pixels(font: bytes, tmp_path: Path) -> None:
    c = Canvas(61, 33, font)
    c.fill_rect(3.3, 2.0, 40.7, 21.1, (0.1, 0.5, 0.9, 0.7))
    c.polyline(np.array([[0, 0], [61, 33.0]]), (0.8, 0.2, 0.1, 1.0), 2.5, cap="round")
    c.text("ab", 30, 30, 12, BLACK)
    path = tmp_path / "f.png"
    c.png(str(path))
    with Image.open(path) as im:
        assert im.mode == "RGB" and im.size == (61, 33)
        back = np.asarray(im)
    assert np.array_equal(back, c.pixels()[:, :, :3])
    missing = tmp_path / "no-such-dir" / "f.png"
    with pytest.raises(OSError, match="no-such-dir"):
        c.png(str(missing))


def test_bad_input_names_the_argument(font: bytes) -> None:
    c = Canvas(10, 10, font)
    xy = np.zeros((2, 2))
    bad_rgba: Any = (0.0, 0.0, 0.0)
    bad_clip: Any = (0.0, 1.0)
    shape_cases: list[tuple[Callable[[], object], str]] = [
        (
            lambda: c.polyline(np.zeros((5, 3)), BLACK, 1.0),
            r"xy: expected an \(N, 2\) array, got \(5, 3\)",
        ),
        (
            lambda: c.segments(np.zeros((4, 2)), BLACK, 1.0),
            r"xy: expected an \(M, 2, 2\) array, got \(4, 2\)",
        ),
        (
            lambda: c.polygons(np.zeros((3, 2)), BLACK),
            r"xy: expected an \(M, K, 2\) array, got \(3, 2\)",
        ),
        (
            lambda: c.segments(np.zeros((3, 2, 2)), np.ones((2, 4)), 1.0),
            r"rgba: .*M = 3.*got \(2, 4\)",
        ),
        (
            lambda: c.polygons(np.zeros((2, 3, 2)), BLACK, 1.0, np.ones((3, 4))),
            r"edge_rgba: .*\(3, 4\)",
        ),
        (lambda: c.fill_rect(0, 0, 1, 1, bad_rgba), r"rgba: .*got shape \(3,\)"),
    ]
    for call, message in shape_cases:
        with pytest.raises(ShapeError, match=message):
            call()
    argument_cases: list[tuple[Callable[[], object], str]] = [
        (
            lambda: c.polyline(xy, BLACK, 1.0, cap="flat"),
            r'cap: expected "butt", "round" or "square"',
        ),
        (lambda: c.segments(np.zeros((1, 2, 2)), BLACK, 1.0, cap="x"), r"cap: .*\"butt\""),
        (
            lambda: c.text("a", 1, 1, 10, BLACK, va="middle"),
            r'va: expected "baseline", "top", "bottom" or "center"',
        ),
        (lambda: c.polyline(xy, BLACK, 0.0), r"width: expected a finite number > 0, got 0"),
        (lambda: c.segments(np.zeros((1, 2, 2)), BLACK, -1.0), r"width: .*got -1"),
        (lambda: c.polyline(xy, BLACK, float("nan")), r"width: "),
        (lambda: c.polygons(np.zeros((1, 3, 2)), BLACK, -0.5), r"edge_width: "),
        (lambda: c.text("a", 1, 1, 0.0, BLACK), r"size: expected a finite number > 0"),
        (lambda: c.text_extent("a", -2.0), r"size: "),
        (lambda: c.text("a", float("inf"), 1, 10, BLACK), r"x: expected a finite number"),
        (lambda: c.fill_rect(0, float("nan"), 1, 1, BLACK), r"y0: "),
        (
            lambda: c.text("a", 1, 1, 10, (0.0, 0.0, 1.5, 1.0)),
            r"rgba: expected 4 numbers .* in \[0, 1\]",
        ),
        (lambda: c.fill_rect(0, 0, 1, 1, (0.0, float("nan"), 0.0, 1.0)), r"rgba: "),
        (
            lambda: c.segments(np.zeros((2, 2, 2)), np.array([[0, 0, 0, 1], [0, 0, 0, 2.0]]), 1.0),
            r"rgba\[1\]: ",
        ),
        (lambda: c.text("a\nb", 1, 1, 10, BLACK), r"s: a line break \('\\n'\) is not supported"),
        (lambda: c.text_extent("a\nb", 10), r"s: "),
        (lambda: c.polyline(xy, BLACK, 1.0, dash=(-1.0, 2.0)), r"dash: "),
        (lambda: c.fill_rect(0, 0, 1, 1, BLACK, clip=(5.0, 0.0, 1.0, 1.0)), r"clip: "),
        (lambda: c.fill_rect(0, 0, 1, 1, BLACK, clip=bad_clip), r"clip: "),
        (
            lambda: Canvas(0, 10, font),
            r"width: expected a whole number of pixels in 1..=16384, got 0",
        ),
        (lambda: Canvas(10, 16385, font), r"height: .*got 16385"),
        (lambda: Canvas(10, -1, font), r"height: "),
        (lambda: Canvas(10, 10, b"not a font"), r"font: "),
    ]
    for call, message in argument_cases:
        with pytest.raises(ArgumentError, match=message):
            call()
    assert (c.pixels() == 255).all()
