"""The raster figures over time (armlab.viz.raster.time, drawn without matplotlib) against matplotlib
itself, the independent engine whose look they follow: the same ticks (MaxNLocator) and tick labels
(ScalarFormatter), the same panel boxes (subplots_adjust), the same data limits (autoscaling with 5 %
margins, horizontal lines and bands included); and against the data: each line's pixels where the
data maps, the band, the reference's dashes. The figures draw without importing matplotlib."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import matplotlib
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

matplotlib.use("Agg")
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

import armlab  # noqa: E402
from armlab.errors import ArgumentError  # noqa: E402
from armlab.viz.look import PALETTE, to_rgb  # noqa: E402
from armlab.viz.raster import panels  # noqa: E402
from armlab.viz.raster.canvas import DPI  # noqa: E402
from armlab.viz.style import grid_margins  # noqa: E402
from raster_data import Traj as _Traj  # noqa: E402

_span = st.floats(1e-3, 1e5)


@settings(max_examples=400, deadline=None)
@given(
    centre=st.floats(-1e4, 1e4),
    below=_span,
    above=_span,
    nbins=st.integers(2, 9),
)
def test_ticks_are_matplotlibs_maxnlocator(centre, below, above, nbins):
    lo, hi = centre - below, centre + above
    ref = MaxNLocator(nbins, steps=[1, 2, 2.5, 5, 10]).tick_values(lo, hi)
    eps = 1e-9 * (hi - lo)
    ref = ref[(ref >= lo - eps) & (ref <= hi + eps)]
    ours = panels.nice_ticks(lo, hi, nbins)
    assert len(ours) == len(ref)
    assert np.abs(ours - ref).max() <= 1e-9 * (hi - lo) + 1e-12 * np.abs(ref).max()


@pytest.mark.parametrize(
    "lo, hi",
    [(0.29, 0.43), (-1.1, 1.4), (-1300, 1300), (-0.03, 0.11), (-35, 2), (-0.1, 2.1), (12, 570),
     (-0.004, 0.0021), (-95, 95), (0.0, 2.5)],
)  # fmt: skip
def test_tick_labels_are_matplotlibs(lo, hi):
    fig = Figure()
    ax = fig.add_subplot()
    ax.set_ylim(lo, hi)
    ax.yaxis.set_major_locator(MaxNLocator(5, steps=[1, 2, 2.5, 5, 10]))
    fig.canvas.draw()
    theirs = [t.get_text() for t in ax.get_yticklabels() if lo <= t.get_position()[1] <= hi]
    assert panels.tick_labels(panels.nice_ticks(lo, hi, 5)) == theirs


@pytest.mark.parametrize("rows, cols, wspace, hspace", [(2, 2, 0.25, 0.45), (4, 4, 0.45, 0.15)])
def test_panel_boxes_are_matplotlibs(rows, cols, wspace, hspace):
    w, h = (6.0 * cols, 2.8 * rows + 0.6) if cols == 2 else (3.4 * cols, 2.3 * rows + 0.6)
    fig = Figure(figsize=(w, h))
    axes = fig.subplots(rows, cols, squeeze=False)
    grid_margins(fig, wspace=wspace, hspace=hspace)

    ours = panels.grid_of_panels(w * DPI, h * DPI, rows, cols, wspace=wspace, hspace=hspace)
    for r in range(rows):
        for c in range(cols):
            x0, y0, x1, y1 = axes[r, c].get_position().extents
            theirs = (x0 * w * DPI, (1 - y1) * h * DPI, x1 * w * DPI, (1 - y0) * h * DPI)
            assert np.allclose(ours[r][c].box, theirs, atol=1e-9)


def test_limits_are_matplotlibs_autoscaling():
    t = np.linspace(0.0, 2.0, 401)
    y = 3.0 + np.sin(4 * t)
    fig = Figure()
    ax = fig.add_subplot()
    ax.plot(t, y)
    ax.axhline(4.5)
    ax.axhspan(1.2, 1.4)
    p = panels.Panel((0.0, 0.0, 100.0, 100.0))
    p.line(t, y, "#000000")
    p.hline(4.5, "#000000")
    p.hspan(1.2, 1.4, "#000000", 0.1)
    p.finish()
    assert np.allclose(p.xlim, ax.get_xlim(), rtol=0, atol=1e-12)
    assert np.allclose(p.ylim, ax.get_ylim(), rtol=0, atol=1e-12)


@pytest.mark.parametrize("level", [3.0, 0.0, -2.0, 1e-3])
def test_limits_of_a_flat_line_are_matplotlibs(level):
    t = np.linspace(0.0, 2.0, 11)
    ax = Figure().add_subplot()
    ax.plot(t, np.full_like(t, level))
    p = panels.Panel((0.0, 0.0, 100.0, 100.0))
    p.line(t, np.full_like(t, level), "#000000")
    p.finish()
    assert np.allclose(p.ylim, ax.get_ylim(), rtol=1e-12, atol=1e-15)


def _read(path) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB"), dtype=float) / 255.0


def _near(img: np.ndarray, x: float, y: float, rgb: np.ndarray, radius: int = 2) -> float:
    """The smallest colour distance to ``rgb`` among the pixels within ``radius`` of (x, y)."""
    i, j = int(y), int(x)
    patch = img[i - radius : i + radius + 1, j - radius : j + radius + 1]
    return float(np.min(np.linalg.norm(patch - rgb, axis=2)))


def test_responses_lines_are_where_the_data_maps(tmp_path):
    from armlab.viz.raster.time import draw_joint_responses, response_panels

    traj = _Traj()
    path = draw_joint_responses(traj, tmp_path / "r.png")
    img = _read(path)
    assert img.shape == (round((2.8 + 0.6) * DPI), round(12.0 * DPI), 3)
    boxes = response_panels(traj)
    slide = boxes[0]
    colour = to_rgb(PALETTE[1])
    for k in range(50, 1950, 97):  # the joint's line (1.8 pt wide) at its samples
        ((x, y),) = slide.to_px(traj.t[k : k + 1], traj.q[k : k + 1, 0])
        assert _near(img, x, y, colour) < 0.08, (k, x, y)
    # the 2 % band about the final reference (0.1 m), the step being 0.1 - 0 m: +-0.002 m, pale
    ((x, y),) = slide.to_px(np.array([1.9]), np.array([0.1 + 0.0015]))
    band = 1 - 0.12 * (1 - colour)  # the colour at 12 % over white
    assert (
        np.abs(img[int(y), int(x)] - band).max() < 0.1 or _near(img, x, y, to_rgb("#595959")) < 0.1
    )


def test_figures_draw_without_matplotlib(tmp_path):
    code = textwrap.dedent(
        f"""
        import sys
        import numpy as np
        sys.path.insert(0, {str(__import__("pathlib").Path(__file__).parent)!r})
        from raster_data import Traj as _Traj
        from armlab.viz.raster.time import draw_joint_responses, draw_trajectory
        draw_joint_responses(_Traj(), {str(tmp_path / "a.png")!r})
        draw_trajectory(_Traj(), {str(tmp_path / "b.png")!r})
        print(sorted(m for m in sys.modules if m.split(".")[0] == "matplotlib"))
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
    assert (tmp_path / "a.png").stat().st_size > 10_000


def test_trajectory_grid_size_and_effort_limits(tmp_path):
    from armlab.viz.raster.time import draw_trajectory, trajectory_panels

    traj = _Traj()
    img = _read(draw_trajectory(traj, tmp_path / "t.png"))
    assert img.shape == (round((2.3 * 4 + 0.6) * DPI), round(3.4 * 2 * DPI), 3)
    grid = trajectory_panels(traj)
    effort = grid[2][0]  # the slide's effort: its limit +-50 N dotted in grey 0.6
    assert effort.ylim[0] < -50 and effort.ylim[1] > 50
    x0, _, x1, _ = effort.box
    ((_, y),) = effort.to_px(np.zeros(1), np.array([50.0]))
    row = img[int(y), int(x0) + 5 : int(x1) - 5]
    grey = np.linalg.norm(row - 0.6, axis=1) < 0.25
    assert 0.2 < grey.mean() < 0.8  # dotted: about half of the row drawn


def test_non_finite_runs_are_refused(tmp_path):
    from armlab.viz.raster.time import draw_joint_responses, draw_trajectory

    traj = _Traj()
    traj.q[7, 1] = np.nan
    with pytest.raises(ArgumentError, match=r"trajectory\.q: expected finite values.*sample 7"):
        draw_joint_responses(traj, tmp_path / "x.png")
    with pytest.raises(ArgumentError, match=r"trajectory\.q"):
        draw_trajectory(traj, tmp_path / "y.png")
    assert not (tmp_path / "x.png").exists()


def test_a_real_run_draws(tmp_path):
    from armlab.viz.raster.time import draw_joint_responses, draw_trajectory

    robot = armlab.load("prrr")
    traj = armlab.simulate(
        robot,
        armlab.PD.from_robot(robot),
        armlab.Step(robot.pose("home") + 0.1, t=0.2),
        duration=1.0,
    )
    for f in (draw_joint_responses, draw_trajectory):
        img = _read(f(traj, tmp_path / f"{f.__name__}.png"))
        assert 0.5 < img.mean() < 0.99  # mostly white, with something drawn
