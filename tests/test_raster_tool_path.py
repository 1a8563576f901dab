"""Tests of the tool path figure drawn without matplotlib (armlab.viz.raster.tool_path).

The raster figure's camera is checked against mplot3d's own (an independent engine): the same view,
limits and box aspect in a matplotlib 3D axes, drawn, give the projection matrix ``ax.M``; random
points projected by both agree up to one 2D similarity, and in pixels once laid out as
``plot_tool_path`` lays out its axes (with the colour bar). The panes, axis edges, tick marks and
label anchors are compared with what mplot3d computes at its draw. The picture's pixels are read at
places matplotlib's drawing of the same run projects (the end point, the links' middles, the colour
bar), and the viridis table is compared with matplotlib's map.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib import cm  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from mpl_toolkits.mplot3d import proj3d  # noqa: E402
from PIL import Image  # noqa: E402

from armlab.errors import ArgumentError  # noqa: E402
from armlab.viz.arm_faces import arm_layers, drawing_box  # noqa: E402
from armlab.viz.look import (  # noqa: E402
    DEFAULT_VIEW,
    default_light,
    face_colors,
    link_colors,
    view_vector,
)
from armlab.viz.mesh import robot_mesh  # noqa: E402
from armlab.viz.raster.axes3d import (  # noqa: E402
    Frame3D,
    label_point,
    tick_label_points,
    tick_marks,
)
from armlab.viz.raster.camera import Camera, equal_limits  # noqa: E402
from armlab.viz.raster.colormap import viridis  # noqa: E402
from armlab.viz.raster.tool_path import (  # noqa: E402
    draw_tool_path,
    figure_layout,
    tool_path_camera,
)
from armlab.viz.time import _in_view_locator  # noqa: E402

SIZE = 1050  # px: 7 in at 150 dpi

RUN = """
import armlab
r = armlab.load("prrr")
e = r.step_experiment(next(iter(r.experiments)))
ref = armlab.Step(e["goal"], t=e["t_step"], start=e["q0"])
traj = armlab.simulate(r, armlab.PD.from_robot(r), ref, q0=e["q0"], duration=2.0, dt=e["dt"])
"""


def _run() -> object:
    scope: dict = {}
    exec(RUN, scope)
    return scope["traj"]


@pytest.fixture(scope="module")
def traj():
    return _run()


@pytest.fixture(scope="module")
def drawn(traj, tmp_path_factory) -> np.ndarray:
    """(H, W, 3) int: the raster figure's pixels."""
    path = draw_tool_path(traj, tmp_path_factory.mktemp("tp") / "tool_path.png")
    return np.asarray(Image.open(path).convert("RGB")).astype(int)


@pytest.fixture(scope="module")
def mpl_fig(traj):
    """matplotlib's drawing of the same figure at 150 dpi (its axes' projection is final)."""
    from armlab.viz.time import plot_tool_path

    fig = plot_tool_path(traj)
    FigureCanvasAgg(fig)
    fig.set_dpi(150)
    fig.canvas.draw()
    return fig


def mpl_px(fig, ax, points: np.ndarray) -> np.ndarray:
    """(k, 2) pixel positions (x right, y down) of world points (k, 3) as matplotlib draws them."""
    xs, ys, _ = proj3d.proj_transform(points[:, 0], points[:, 1], points[:, 2], ax.M)
    disp = ax.transData.transform(np.column_stack([xs, ys]))
    return np.column_stack([disp[:, 0], fig.bbox.height - disp[:, 1]])


def mpl_axes(elev: float, azim: float, limits: np.ndarray, aspect: np.ndarray, size=7.0):
    """A drawn matplotlib 3D axes with that view, limits and box aspect."""
    fig = Figure(figsize=(size, size), dpi=150)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="3d")
    ax.view_init(elev=elev, azim=azim)
    ax.set_xlim(*limits[0])
    ax.set_ylim(*limits[1])
    ax.set_zlim(*limits[2])
    ax.set_box_aspect(aspect)
    fig.canvas.draw()
    return fig, ax


def square_of(fig, ax) -> tuple[float, float, float]:
    x0, y0, w, h = ax.bbox.bounds
    assert abs(w - h) < 1e-9
    return (x0, fig.bbox.height - y0 - h, w)


VIEWS = [(22.0, -58.0), (35.0, 20.0), (-15.0, 130.0), (60.0, -160.0), (5.0, 88.0)]


# ----------------------------------------------------------------------------------------------------
# the file


def test_the_file_is_a_1050_px_png_drawn_without_matplotlib(tmp_path):
    out = tmp_path / "tp.png"
    code = RUN + textwrap.dedent(f"""
        import sys
        from armlab.viz.raster.tool_path import draw_tool_path
        p = draw_tool_path(traj, {str(out)!r})
        print(p, "matplotlib" in sys.modules)
    """)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    path, imported = res.stdout.split()
    assert Path(path) == out and imported == "False"
    im = Image.open(out)
    assert im.format == "PNG" and im.size == (SIZE, SIZE)


def test_non_finite_tool_poses_are_refused(traj, tmp_path):
    poses = np.array(traj.tool_pose, copy=True)
    poses[7, 0, 3] = np.nan
    bad = SimpleNamespace(robot=traj.robot, t=traj.t, q=traj.q, tool_pose=poses)
    with pytest.raises(ArgumentError, match=r"traj\.tool_pose: expected finite poses.*t = "):
        draw_tool_path(bad, tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()
    short = SimpleNamespace(robot=traj.robot, t=traj.t, q=traj.q[:-1], tool_pose=traj.tool_pose)
    shape = rf"\({len(traj.t)}, {traj.robot.n}\)"
    with pytest.raises(ArgumentError, match=rf"traj\.q: expected {shape} joint values"):
        draw_tool_path(short, tmp_path / "x.png")
    with pytest.raises(ArgumentError, match="every: expected a positive whole number"):
        draw_tool_path(traj, tmp_path / "x.png", every=0)
    with pytest.raises(ArgumentError, match=r"expected a file name ending in \.png"):
        draw_tool_path(traj, tmp_path / "x.svg")


# ----------------------------------------------------------------------------------------------------
# the camera against mplot3d's


@pytest.mark.parametrize("elev, azim", VIEWS)
def test_projection_equals_mplot3d_up_to_a_similarity(elev, azim):
    rng = np.random.default_rng(abs(int(elev * 10 + azim)))
    limits = np.sort(rng.uniform(-2.0, 2.0, (3, 2)), axis=1)
    limits[:, 1] += 0.2
    aspect = rng.uniform(0.5, 2.0, 3)
    fig, ax = mpl_axes(elev, azim, limits, aspect)
    pts = rng.uniform(limits[:, 0] - 0.5, limits[:, 1] + 0.5, (200, 3))
    xs, ys, zs = proj3d.proj_transform(pts[:, 0], pts[:, 1], pts[:, 2], ax.M)
    cam = Camera(limits, aspect, elev, azim, (10.0, 20.0, 500.0))
    mine = cam.to_px(pts)
    # one similarity without rotation: mine = s * (xs, -ys) + (tx, ty), by least squares
    a = np.zeros((400, 3))
    a[0::2, 0], a[0::2, 1] = xs, 1.0
    a[1::2, 0], a[1::2, 2] = -ys, 1.0
    (s, tx, ty), *_ = np.linalg.lstsq(a, mine.reshape(-1), rcond=None)
    fit = np.column_stack([s * xs + tx, -s * ys + ty])
    assert np.abs(fit - mine).max() < 1e-9 * SIZE
    # depth: the same order as mplot3d's projected z (larger is farther in both)
    assert np.array_equal(np.argsort(cam.depth(pts)), np.argsort(zs))


@pytest.mark.parametrize("elev, azim", VIEWS[:3])
def test_pixels_equal_mplot3d_in_the_figures_layout(elev, azim):
    lo, hi = np.array([-0.4, -0.6, 0.0]), np.array([1.1, 0.8, 1.45])
    limits, aspect = equal_limits(lo, hi, 0.0)
    fig = Figure(figsize=(7.0, 7.0), dpi=150)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="3d")
    ax.view_init(elev=elev, azim=azim)
    from armlab.viz.style import update_bounds

    update_bounds(ax, lo, hi, 0.0)
    bar = fig.colorbar(cm.ScalarMappable(cmap="viridis"), ax=ax, shrink=0.6, pad=0.08)
    fig.canvas.draw()
    assert np.allclose(limits, [ax.get_xlim(), ax.get_ylim(), ax.get_zlim()], atol=1e-12)
    square, box = figure_layout(SIZE, SIZE)
    assert np.allclose(square, square_of(fig, ax), atol=1e-9)
    x0, y0, w, h = bar.ax.bbox.bounds
    assert np.allclose(box, (x0, SIZE - y0 - h, x0 + w, SIZE - y0), atol=1e-9)
    pts = np.random.default_rng(3).uniform(lo, hi, (100, 3))
    cam = Camera(limits, aspect, elev, azim, square)
    assert np.abs(cam.to_px(pts) - mpl_px(fig, ax, pts)).max() < 1e-9 * SIZE


@pytest.mark.parametrize("elev, azim", VIEWS)
def test_panes_edges_ticks_and_labels_where_mplot3d_puts_them(elev, azim):
    limits = np.array([[-0.5, 1.2], [-0.9, 0.8], [0.0, 1.6]])
    aspect = limits[:, 1] - limits[:, 0]
    fig, ax = mpl_axes(elev, azim, limits, aspect)
    ax.tick_params(pad=1)
    ax.set(xlabel="x (m)", ylabel="y (m)", zlabel="z (m)")
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(_in_view_locator(5))  # plot_tool_path's ticks
    fig.canvas.draw()
    fr = Frame3D(Camera(limits, aspect, elev, azim, square_of(fig, ax)))
    for i, axis in enumerate((ax.xaxis, ax.yaxis, ax.zaxis)):
        _, loc = axis.active_pane()  # the pane mplot3d draws: at the far side
        assert fr.far[i] == pytest.approx(loc, abs=1e-12)
        ends = fr.cam.projected(np.array(fr.edge(i)))
        assert np.allclose(np.array(axis.line.get_data()).T, ends, atol=1e-12)
        n = len(fr.ticks[i])
        ticks = axis.majorTicks[:n]  # as drawn (reading the labels would lay them out again)
        assert np.allclose(fr.ticks[i], axis.get_majorticklocs(), atol=1e-12)
        marks = fr.cam.projected(tick_marks(fr, i))  # (T, 2 ends, 2)
        drawn = np.array([np.array(t.tick1line.get_data()).T for t in ticks])
        assert np.allclose(drawn, marks, atol=1e-12)
        labels = np.array([t.label1.get_position() for t in ticks])
        assert np.allclose(labels, fr.cam.projected(tick_label_points(fr, i)), atol=1e-12)
        assert np.allclose(axis.label.get_position(), fr.cam.projected(label_point(fr, i)))


def test_the_figure_is_framed_as_matplotlib_frames_it(traj, mpl_fig):
    """Limits (both poses on the floor, equal scaling), the axes' square and the ticks of the
    raster figure are those of plot_tool_path's axes."""
    ax = mpl_fig.axes[0]
    cam = tool_path_camera(traj)
    assert np.allclose(cam.limits, [ax.get_xlim(), ax.get_ylim(), ax.get_zlim()], atol=1e-12)
    assert np.allclose(cam.square, square_of(mpl_fig, ax), atol=1e-9)
    fr = Frame3D(cam)
    for i, axis in enumerate((ax.xaxis, ax.yaxis, ax.zaxis)):
        assert np.allclose(fr.ticks[i], axis.get_majorticklocs(), atol=1e-12)
    pts = (traj.robot.base @ traj.tool_pose[::50])[:, :3, 3]
    assert np.abs(cam.to_px(pts) - mpl_px(mpl_fig, ax, pts)).max() < 1e-9 * SIZE


# ----------------------------------------------------------------------------------------------------
# pixels


@pytest.mark.parametrize("which, kind", [(0, "start"), (-1, "end")])
def test_markers_at_the_projected_start_and_end_points(traj, drawn, mpl_fig, which, kind):
    ax = mpl_fig.axes[0]
    point = (traj.robot.base @ traj.tool_pose[which])[:3, 3]
    x, y = mpl_px(mpl_fig, ax, point[None])[0]
    patch = drawn[int(y) - 1 : int(y) + 2, int(x) - 1 : int(x) + 2].reshape(-1, 3)
    fill = np.array(cm.viridis(0.0 if kind == "start" else 1.0)[:3]) * 255
    assert np.abs(patch - fill).max() <= 3, kind


def test_one_pipeline_matplotlib_draws_the_same_faces(traj):
    """draw_robot's sorted collections hold the triangles, colours and biases of arm_layers."""
    from armlab.viz.robot import draw_robot

    fig = Figure(figsize=(4, 4))
    ax = fig.add_subplot(projection="3d")
    draw_robot(traj.robot, traj.q[-1], ax, legend=False)
    theirs = [c for c in ax.collections if c.get_gid() == "armlab-robot"]
    mesh = robot_mesh(traj.robot, traj.q[-1], world=True)
    lo, hi = drawing_box(traj.robot, traj.q[-1], mesh)
    ours = arm_layers(
        mesh,
        face_colors(mesh, link_colors(traj.robot, None)),
        default_light(*DEFAULT_VIEW),
        view_vector(*DEFAULT_VIEW),
        floor_z=min(0.0, float(lo[2])),
        size=float(np.max(hi - lo)),
    )
    assert len(theirs) == len(ours) == 2  # the plate, then the rest
    for c, layer in zip(theirs, ours):
        assert c.get_zorder() == layer.zorder
        assert np.array_equal(c._triangles, layer.triangles)
        assert np.array_equal(c._rgba, layer.rgba)
        assert np.array_equal(c._bias, layer.bias)


def _link_middles(traj) -> list[tuple[int, np.ndarray]]:
    """(link, point (3,) m) for each link of the last pose: the centre of its largest face turned
    towards the camera (on the link, and in view unless another link hides it)."""
    mesh = robot_mesh(traj.robot, traj.q[-1], world=True)
    tris = mesh.triangles
    cross = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    area = np.linalg.norm(cross, axis=1)
    facing = cross @ view_vector(*DEFAULT_VIEW) > 0.5 * area
    out = []
    for b in range(1, traj.robot.nb + 1):
        mine = np.flatnonzero((mesh.link == b) & facing)
        k = mine[np.argmax(area[mine])]
        out.append((b, tris[k].mean(axis=0)))
    return out


def test_the_last_poses_links_show_their_colours(traj, drawn, mpl_fig):
    """At the projected middle of each link of the last pose: the link's shaded colour, as
    matplotlib's drawing of the same faces shows it there, not the background."""
    ax = mpl_fig.axes[0]
    mpl = np.asarray(mpl_fig.canvas.buffer_rgba())[..., :3].astype(int)
    background = drawn[5, 5]
    rgb_of = link_colors(traj.robot, None)
    for b, middle in _link_middles(traj):
        x, y = mpl_px(mpl_fig, ax, middle[None])[0]
        pixel, theirs = drawn[int(y), int(x)], mpl[int(y), int(x)]
        assert np.abs(pixel - background).max() > 40, (b, pixel)
        assert np.abs(pixel - theirs).max() <= 6, (b, pixel, theirs)
        # shaded: the link's colour scaled by the light plus a grey highlight keeps its hue order
        assert np.array_equal(np.argsort(pixel), np.argsort(rgb_of[b])), (b, pixel)


def test_colour_bar_runs_from_viridis_0_to_1(drawn, mpl_fig):
    cax = mpl_fig.axes[1]
    x0, y0, w, h = cax.bbox.bounds
    col = int(x0 + w / 2)
    top, bottom = SIZE - (y0 + h), SIZE - y0
    rows = np.arange(int(top) + 3, int(bottom) - 3)
    frac = (bottom - (rows + 0.5)) / h
    expect = np.array(cm.viridis(frac))[:, :3] * 255
    assert np.abs(drawn[rows, col] - expect).max() <= 4
    assert np.abs(drawn[int(bottom) - 3, col] - np.array(cm.viridis(0.0)[:3]) * 255).max() <= 3
    assert np.abs(drawn[int(top) + 3, col] - np.array(cm.viridis(1.0)[:3]) * 255).max() <= 3


def test_viridis_table_against_matplotlib():
    x = np.arange(256) / 255.0
    assert np.abs(viridis(x) - cm.viridis(x)).max() <= 2.0 / 255.0
    ends = viridis(np.array([-1.0, 2.0]))  # clipped to the ends of the map
    assert np.abs(ends - cm.viridis(np.array([0.0, 1.0]))).max() <= 2.0 / 255.0


@pytest.mark.parametrize("along", [0.3, 0.5, 0.7])
def test_the_path_shows_its_times_colour(traj, drawn, mpl_fig, along):
    """On the path's centre line, a fraction ``along`` of its length from the start (away from the
    markers), the pixel is the map's colour of that time (opaque: not faded towards what lies
    under the line)."""
    p = (traj.robot.base @ traj.tool_pose)[:, :3, 3]
    length = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))]
    k = int(np.searchsorted(length, along * length[-1]))
    x, y = mpl_px(mpl_fig, mpl_fig.axes[0], p[k][None])[0]
    frac = (traj.t[k] - traj.t[0]) / (traj.t[-1] - traj.t[0])
    expect = np.array(cm.viridis(frac)[:3]) * 255
    assert np.abs(drawn[int(y), int(x)] - expect).max() <= 6, (drawn[int(y), int(x)], expect)
