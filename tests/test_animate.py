"""Animations of trajectories: GIF and MP4 written with the expected frames, the arm moving and the
camera not, the overlay showing each frame's time, and bad arguments refused."""

from __future__ import annotations

import sys

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from PIL import Image

import armlab
from armlab import viz
from armlab.sim.simulate import Trajectory
from armlab.viz.animation import animation_figure


@pytest.fixture(scope="module")
def robot():
    return armlab.load("prrr")


def make_traj(robot, q_end, duration=0.4, dt=0.01):
    """A trajectory from home to ``q_end`` in a straight line in joint space (no simulation)."""
    t = np.arange(0.0, duration + dt / 2, dt)
    q0 = np.asarray(robot.pose("home"), float)
    s = (t / t[-1])[:, None]
    q = q0 + s * (np.asarray(q_end, float) - q0)
    z = np.zeros_like(q)
    return Trajectory(robot, t, q, z, z, z, q.copy(), z)


@pytest.fixture(scope="module")
def moving(robot):
    return make_traj(robot, [0.45, 0.8, -0.9, 0.6])


@pytest.fixture(scope="module")
def still(robot):
    return make_traj(robot, robot.pose("home"))


def gif_frames(path) -> list[np.ndarray]:
    out = []
    with Image.open(path) as im:
        for k in range(im.n_frames):
            im.seek(k)
            out.append(np.asarray(im.convert("RGB"), dtype=int))
    return out


def strip_rows(robot, shape) -> int:
    """Pixel rows of the overlay strip above the 3D axes in a frame of ``shape``."""
    fig, ax, _ = animation_figure(robot)
    return int(round(shape[0] * (1.0 - ax.get_position().y1)))


def test_frame_times(moving):
    t = viz.frame_times(moving, fps=10)
    assert np.allclose(t, np.arange(5) * 0.1)  # 0.4 s at 10 frames per simulated second
    assert np.allclose(viz.frame_times(moving, fps=10, speed=0.5), np.arange(9) * 0.05)
    assert np.allclose(viz.frame_times(moving, fps=10, speed=2.0), [0.0, 0.2, 0.4])
    assert np.allclose(viz.frame_times(moving, every=10), moving.t[::10])
    with pytest.raises(armlab.ArgumentError):
        viz.frame_times(moving, every=10, speed=2.0)
    for bad in ({"fps": 0}, {"speed": -1.0}, {"every": 0}, {"fps": float("nan")}):
        with pytest.raises(armlab.ArgumentError):
            viz.frame_times(moving, **bad)


def test_overlay_lines_have_units(robot):
    lines = viz.overlay_lines(robot, 0.25, [0.3, np.pi / 2, -np.pi / 4, 0.0])
    assert lines == [
        "t = 0.25 s",
        "d1 =  0.300 m",
        "theta2 =   90.0 deg",
        "theta3 =  -45.0 deg",
        "theta4 =    0.0 deg",
    ]
    assert viz.overlay_lines(robot, 0.125, np.zeros(4), decimals=3)[0] == "t = 0.125 s"


def test_gif_frames_and_motion(moving, still, robot, tmp_path):
    path = viz.animate(moving, tmp_path / "sub" / "run.gif", fps=10, dpi=50)
    assert path == tmp_path / "sub" / "run.gif" and path.stat().st_size > 0
    frames = gif_frames(path)
    assert len(frames) == 5
    top = strip_rows(robot, frames[0].shape)
    scene = [f[top:] for f in frames]
    # the arm moves: consecutive frames differ in the scene
    for a, b in zip(scene[:-1], scene[1:]):
        assert (np.abs(a - b).sum(axis=2) > 60).sum() > 50
    # the same run standing still: the scene is the same in every frame (fixed camera and limits),
    # up to a few pixels of the GIF's per-frame palette
    still_frames = gif_frames(viz.animate(still, tmp_path / "still.gif", fps=10, dpi=50))
    assert len(still_frames) == 5
    for f in still_frames[1:]:
        assert (np.abs(f[top:] - still_frames[0][top:]).sum(axis=2) > 60).mean() < 0.001
    # the moving arm changes a part of the picture, not all of it (the axes, panes and ticks stay)
    changed = (np.abs(scene[-1] - scene[0]).sum(axis=2) > 60).mean()
    assert 0.01 < changed < 0.3


def test_the_camera_holds_every_pose(robot, tmp_path):
    """A run whose arm swings far out: the limits are the same in every frame and hold every pose,
    so no frame's arm touches the picture's edge."""
    traj = make_traj(robot, [0.6, 3.0, -1.5, 1.5], duration=0.3)
    frames = gif_frames(viz.animate(traj, tmp_path / "swing.gif", fps=10, dpi=40))
    top = strip_rows(robot, frames[0].shape)
    for f in frames:
        border = np.concatenate([f[top:, :3].reshape(-1, 3), f[top:, -3:].reshape(-1, 3)])
        border = np.concatenate([border, f[-3:].reshape(-1, 3)])
        assert (border.min(axis=1) > 200).all()  # white or light grey only, no arm colour


def render_strip(robot, lines, shape, dpi):
    fig, ax, texts = animation_figure(robot)
    ax.set_visible(False)
    for txt, line in zip(texts, lines):
        txt.set_text(line)
    canvas = FigureCanvasAgg(fig)
    fig.set_dpi(dpi)
    canvas.draw()
    img = np.asarray(canvas.buffer_rgba())[..., :3].astype(int)
    assert img.shape[:2] == shape[:2]
    return img[: strip_rows(robot, shape)]


def test_overlay_shows_each_frames_time(moving, robot, tmp_path):
    frames = gif_frames(viz.animate(moving, tmp_path / "run.gif", fps=10, dpi=50))
    times = viz.frame_times(moving, fps=10)
    qs = np.array([np.interp(times, moving.t, moving.q[:, i]) for i in range(4)]).T
    refs = [
        render_strip(robot, viz.overlay_lines(robot, t, q), frames[0].shape, 50)
        for t, q in zip(times, qs)
    ]
    top = refs[0].shape[0]
    for k, f in enumerate(frames):
        dist = [np.abs(f[:top] - r).mean() for r in refs]
        assert int(np.argmin(dist)) == k
        assert dist[k] < 2.0  # the same text, up to the GIF's palette
    # the strip really holds text (dark pixels), and its time part changes from frame to frame
    assert (frames[0][:top].min(axis=2) < 100).sum() > 100


def test_mp4(moving, tmp_path):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    path = viz.animate(moving, tmp_path / "run.mp4", fps=10, dpi=50)
    data = path.read_bytes()
    assert data[4:8] == b"ftyp" and len(data) > 2000
    count, seconds = imageio_ffmpeg.count_frames_and_secs(str(path))
    assert count == 5
    assert seconds == pytest.approx(0.5, abs=0.05)


def test_mp4_without_imageio_ffmpeg(moving, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # import fails
    with pytest.raises(armlab.ArgumentError, match="imageio-ffmpeg"):
        viz.animate(moving, tmp_path / "run.mp4")
    assert not (tmp_path / "run.mp4").exists()


@pytest.mark.parametrize("name", ["run.png", "run.avi", "run"])
def test_bad_suffix(moving, tmp_path, name):
    with pytest.raises(armlab.ArgumentError, match="gif"):
        viz.animate(moving, tmp_path / name)
    assert not (tmp_path / name).exists()


def test_every_and_frames(moving, tmp_path):
    path = viz.animate(moving, tmp_path / "every.gif", every=20, frames=True, dpi=40)
    assert len(gif_frames(path)) == len(moving.t[::20])


def test_tree_with_mimic_fingers_animates(tmp_path):
    from test_tree_export import arm_with_fingers

    arm = arm_with_fingers()
    t = np.linspace(0.0, 0.3, 4)
    q0, q1 = arm.random_q(seed=1), arm.random_q(seed=2)
    q = q0 + (t / t[-1])[:, None] * (q1 - q0)
    z = np.zeros_like(q)
    traj = Trajectory(arm, t, q, z, z, z, q.copy(), z)
    frames = gif_frames(viz.animate(traj, tmp_path / "tree.gif", fps=10, dpi=40, frames=True))
    assert len(frames) == 4
    top = strip_rows(arm, frames[0].shape)
    assert (np.abs(frames[-1][top:] - frames[0][top:]).sum(axis=2) > 60).sum() > 50
    _fig, _ax, texts = animation_figure(arm)
    assert len(texts) == 1 + arm.n  # the time, then one line per independent coordinate
