"""Interactive web viewer of an arm (viser): a teach pendant, live inverse kinematics, trajectory
playback and the DH frames, in the browser.

>>> import armlab
>>> from armlab import viewer
>>> v = viewer.view(armlab.load("prrr"), port=0, block=False)   # port 0: any free port
>>> v.url.startswith("http://127.0.0.1:")
True
>>> v.set_q([0.4, 0.5, -0.7, 0.2])
>>> v.close()

The arm is drawn from its design geometry (each link's shapes, meshed by
:func:`armlab.model.design.shape_mesh` and placed by forward kinematics), in the colours of
:mod:`armlab.plot`; links without shapes are drawn as sticks, as in the pictures. The controls:

- **Joints**: a slider per joint (prismatic in m, revolute in degrees) and the named poses.
- **Target (IK)**: a draggable target (transform controls) whose IK solution appears live. When the
  solver succeeds the arm moves to the solution nearest its current configuration; an unreachable
  target turns red and the readout gives the residual per axis and the reason.
- **Trajectory**: play, pause and scrub a simulated :class:`armlab.Trajectory`, or simulate a PD step
  to a named pose with the model's gains.
- **Display**: the DH frames 0..n, the tool frame P, the geometry, translucency, the floor grid.

The server binds 127.0.0.1 (this machine only) unless another address is asked for; a non-loopback
address makes the viewer reachable from the network and prints a warning. This module imports viser,
trimesh and matplotlib (for the palette of :mod:`armlab.plot`); ``import armlab`` imports none of them.
Units are SI in the API; the sliders and readouts show degrees and millimetres where they say so.
"""

from __future__ import annotations

import contextlib
import html
import io
import ipaddress
import math
import os
import socket
import sys
import threading
import time
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

from armlab import _arrays
from armlab.errors import ArgumentError, ShapeError
from armlab.model import design as _design
from armlab.model.robot import rpy_of

__all__ = ["Viewer", "view", "is_loopback", "host_warning", "DEFAULT_HOST", "DEFAULT_PORT"]

#: The address the viewer binds unless asked otherwise: this machine only.
DEFAULT_HOST = "127.0.0.1"
#: The default port (the next free one is taken when it is busy; ``0`` asks the OS for any).
DEFAULT_PORT = 8080

_OK_RGB = (47, 158, 68)  # reachable target
_BAD_RGB = (224, 49, 49)  # unreachable target
_IDLE_RGB = (134, 142, 150)  # no target solved yet
_FPS = 30.0  # trajectory playback rate
_SEGMENTS = 40  # sides of the round shapes
_SPEEDS = ("0.1x", "0.25x", "0.5x", "1x", "2x")
_TASK_POSE = "pose (6 axes)"
_TASK_POSITION = "position (3 axes)"


# ----------------------------------------------------------------------------------------------------
# the address


def is_loopback(host: str) -> bool:
    """True when ``host`` names this machine only: ``localhost`` or an address of 127.0.0.0/8 or ::1."""
    h = host.strip().strip("[]").lower()
    if h == "localhost" or h.endswith(".localhost"):
        return True
    try:
        return ipaddress.ip_address(h).is_loopback
    except ValueError:
        return False


def host_warning(host: str) -> str | None:
    """The warning to print when the viewer would be reachable from other machines, else None."""
    if is_loopback(host):
        return None
    return (
        f"the viewer binds {host}, which is not a loopback address: anyone who can reach this "
        "machine on that address can see and move the arm in the viewer (it has no "
        f"authentication). Use --host {DEFAULT_HOST} to keep it on this machine."
    )


def _check_bind(host: str) -> None:
    """Raises :class:`ArgumentError` unless ``host`` resolves to an address of this machine that a
    server can bind (viser itself would retry forever on an address it cannot bind)."""
    try:
        infos = socket.getaddrinfo(host, 0, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except (socket.gaierror, UnicodeError) as e:
        raise ArgumentError(f"host {host!r}: not an address or a known name ({e})") from None
    errors = []
    for family, kind, proto, _name, addr in infos:
        try:
            with socket.socket(family, kind, proto) as s:
                s.bind((addr[0], 0, *addr[2:]))  # the address only; the port is tried by viser
            return
        except OSError as e:
            errors.append(f"{addr[0]}: {e.strerror or e}")
    raise ArgumentError(
        f"host {host!r}: cannot bind it on this machine ({'; '.join(errors)}); use "
        f"{DEFAULT_HOST} or an address of one of this machine's interfaces"
    )


# ----------------------------------------------------------------------------------------------------
# geometry helpers


def _wxyz(t: np.ndarray) -> np.ndarray:
    """The unit quaternion (w, x, y, z) of the rotation of a (4, 4) or (3, 3) matrix (Shepperd)."""
    r = np.asarray(t, dtype=float)[:3, :3]
    tr = r[0, 0] + r[1, 1] + r[2, 2]
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = (0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s)
    elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
        s = 2.0 * math.sqrt(max(1.0 + r[0, 0] - r[1, 1] - r[2, 2], 1e-300))
        q = ((r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s)
    elif r[1, 1] > r[2, 2]:
        s = 2.0 * math.sqrt(max(1.0 + r[1, 1] - r[0, 0] - r[2, 2], 1e-300))
        q = ((r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s)
    else:
        s = 2.0 * math.sqrt(max(1.0 + r[2, 2] - r[0, 0] - r[1, 1], 1e-300))
        q = ((r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s)
    out = np.array(q)
    out /= np.linalg.norm(out)
    return out if out[0] >= 0 else -out


def _matrix(wxyz: Sequence[float], position: Sequence[float]) -> np.ndarray:
    """The (4, 4) transform of a quaternion (w, x, y, z) and a translation."""
    w, x, y, z = np.asarray(wxyz, dtype=float) / np.linalg.norm(wxyz)
    t = np.eye(4)
    t[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]
    t[:3, 3] = position
    return t


def _rgb255(color: str | Sequence[float]) -> tuple[int, int, int]:
    from matplotlib import colors as mcolors

    r, g, b = mcolors.to_rgb(color)
    return (round(r * 255), round(g * 255), round(b * 255))


def _mesh(shapes: Sequence[_design.Shape], to_body: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One mesh of ``shapes`` (each in the frame that ``to_body`` maps into the body frame), with its
    vertices split along sharp edges so that the browser's smooth normals keep flat faces flat."""
    import trimesh

    verts, faces, base = [], [], 0
    for s in shapes:
        v, f = _design.shape_mesh(s, _SEGMENTS)
        m = trimesh.Trimesh(v @ to_body[:3, :3].T + to_body[:3, 3], f, process=False)
        m = m.smooth_shaded
        verts.append(np.asarray(m.vertices, dtype=float))
        faces.append(np.asarray(m.faces, dtype=np.int64) + base)
        base += len(m.vertices)
    if not verts:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    return np.concatenate(verts), np.concatenate(faces)


def _format_q(robot: Any, q: np.ndarray) -> str:
    parts = []
    for name, jt, v in zip(robot.joint_names, robot.joint_types, q):
        parts.append(
            f"{name} = {v:.4f} m" if jt == "prismatic" else f"{name} = {math.degrees(v):.2f}°"
        )
    return ", ".join(parts)


# ----------------------------------------------------------------------------------------------------
# the viewer


class Viewer:
    """A running viewer: ``server`` (the :class:`viser.ViserServer`), ``url``, the GUI handles
    (``sliders``, one per joint, in display units: m for prismatic, degrees for revolute joints), and
    methods to drive it from Python. Build one with :func:`view`; :meth:`close` stops the server (also
    on leaving a ``with`` block).

    Joint values in and out of the methods are SI (m, rad); targets are tool poses ``T_0_P`` (4, 4)
    in frame 0, as :meth:`armlab.Robot.fk` returns them.
    """

    def __init__(
        self,
        robot: Any,
        *,
        host: str = DEFAULT_HOST,
        port: int = DEFAULT_PORT,
        trajectory: Any = None,
        q: Any = None,
        label: str | None = None,
    ) -> None:
        import viser

        from armlab.viz import mesh as _vmesh
        from armlab.viz import style as _style

        if isinstance(robot, (str, os.PathLike)):
            from armlab.io.load import load

            robot = load(robot)
        self.robot = robot
        n = robot.n
        self._lock = threading.RLock()
        self._closed = False
        self._syncing = False  # True while the viewer itself moves the sliders
        q0 = robot.pose("home") if q is None and "home" in robot.poses else q
        self._q = np.zeros(n) if q0 is None else self._check_q(q0)
        self._scale = float(_vmesh.robot_scale(robot))
        self._palette = [_rgb255(_style.PALETTE[i % len(_style.PALETTE)]) for i in range(n)]
        self._ik_result: Any = None
        self._ik_index = 0
        self._target = np.asarray(robot.fk(self._q), dtype=float).copy()
        self._ik_text = "IK: no target solved yet"
        self._traj: Any = None
        self._time = 0.0
        self._playing = False
        self._last_stick_key: tuple[float, ...] | None = None
        self._stick_meshes: dict[int, Any] = {}
        self._stick_verts: dict[int, np.ndarray] = {}
        self._ik_pending: np.ndarray | None = None
        self._ik_wake = threading.Condition(self._lock)

        port = int(port)
        if not 0 <= port <= 65535:
            raise ArgumentError(f"port: expected 0..65535, got {port}")
        self.host = host
        _check_bind(host)
        with contextlib.redirect_stdout(io.StringIO()):  # viser prints its own banner
            self.server = viser.ViserServer(
                host=host, port=port, label=label or f"armlab · {robot.name}", verbose=False
            )
        try:
            self.port = int(self.server.get_port())
            shown = f"[{host}]" if ":" in host else host
            if host in ("0.0.0.0", "::", ""):
                shown = DEFAULT_HOST
            self.url = f"http://{shown}:{self.port}"
            self._build_scene(_vmesh, _style)
            self._build_gui(expand_trajectory=trajectory is not None)
            self._apply_q(self._q)
            self._set_target_pose(self._target)
            with self._lock:
                self._solve(self._target, move=False)  # the readout of the target at the tool
            self._ik_thread = threading.Thread(
                target=self._ik_worker, name="armlab-viewer-ik", daemon=True
            )
            self._ik_thread.start()
            self._play_thread = threading.Thread(
                target=self._play_worker, name="armlab-viewer-play", daemon=True
            )
            self._play_thread.start()
            if trajectory is not None:
                self.load_trajectory(trajectory)
        except BaseException:
            self._stop_server()
            raise

    # ------------------------------------------------------------------ checks

    def _check_q(self, q: Any) -> np.ndarray:
        a = _arrays.joint_array(q, self.robot.n, "q")
        if a.ndim != 1:
            raise ShapeError(f"q: expected one configuration ({self.robot.n},), got {a.shape}")
        _arrays.check_finite(a, "q")
        return np.array(a, dtype=float)

    # ------------------------------------------------------------------ the scene

    def _build_scene(self, _vmesh: Any, _style: Any) -> None:
        robot, scene, n = self.robot, self.server.scene, self.robot.n
        scene.set_up_direction("+z")
        scene.configure_environment_map("studio", environment_intensity=0.55)
        scene.configure_default_lights(enabled=True, cast_shadow=True)
        frames = np.asarray(robot.fk_all(self._q))
        world = robot.base @ frames

        # the floor (world z = 0) and the arm's root at frame 0
        half = max(1.0, math.ceil(1.2 * self._scale * 2.0) / 2.0)
        self._grid = scene.add_grid(
            "/floor",
            width=2 * half,
            height=2 * half,
            plane="xy",
            cell_size=0.1,
            section_size=0.5,
            cell_color=(214, 217, 222),
            section_color=(170, 175, 183),
            shadow_opacity=0.18,
            position=(float(robot.base[0, 3]), float(robot.base[1, 3]), 0.0),
        )
        self._root = scene.add_frame(
            "/arm",
            show_axes=False,
            wxyz=_wxyz(robot.base),
            position=robot.base[:3, 3],
        )

        # the bodies: design shapes meshed once in their link frame, sticks where a body has none
        self._bodies = []
        self._meshes: list[Any] = []
        self._stick_bodies: list[int] = []
        base_rgb = self._base_rgb = _rgb255(_style.BASE_COLOR)
        for b in range(n + 1):
            node = scene.add_frame(f"/arm/body{b}", show_axes=False)
            self._bodies.append(node)
            shapes = robot.base_shapes if b == 0 else robot.links[b - 1].shapes
            if not shapes:
                self._stick_bodies.append(b)
                continue
            groups: dict[tuple[int, int, int], list[_design.Shape]] = {}
            for s in shapes:
                rgb = self._palette[b - 1] if b > 0 else base_rgb
                if b == 0 and s.material in _style.MATERIAL_COLORS:
                    rgb = _rgb255(_style.MATERIAL_COLORS[s.material])
                groups.setdefault(rgb, []).append(s)
            for k, (rgb, group) in enumerate(groups.items()):
                v, f = _mesh(group, np.eye(4))
                self._meshes.append(
                    scene.add_mesh_simple(
                        f"/arm/body{b}/shape{k}",
                        v,
                        f,
                        color=rgb,
                        material="standard",
                        side="double",
                        cast_shadow=True,
                        receive_shadow=True,
                    )
                )
        if self._stick_bodies and not robot.base_shapes and robot.base[2, 3] > 1e-9:
            # a pedestal from the floor up to frame 0, as in the pictures
            o0 = robot.base[:3, 3]
            pose, length = _vmesh.frame_along(np.array([o0[0], o0[1], 0.0]), o0)
            ped = _vmesh.drawn_shape(
                "cylinder", {"radius": 0.05 * self._scale, "length": length}, pose
            )
            v, f = _mesh([ped], np.eye(4))
            self._meshes.append(scene.add_mesh_simple("/pedestal", v, f, color=base_rgb))
        self._stick_fn = _vmesh.stick_shapes

        # the frames: DH frames 0..n and the tool frame P (x red, y green, z blue)
        axis_len = 0.09 * self._scale
        radius = 0.035 * axis_len
        self._frames = [
            scene.add_frame(
                f"/arm/frames/F{i}",
                axes_length=axis_len,
                axes_radius=radius,
                origin_radius=1.8 * radius,
                visible=False,
            )
            for i in range(n + 1)
        ]
        self._tool_frame = scene.add_frame(
            "/arm/frames/P",
            axes_length=1.3 * axis_len,
            axes_radius=1.1 * radius,
            origin_radius=2.2 * radius,
            origin_color=(30, 30, 30),
            visible=True,
        )
        # frames whose origins always coincide share a label ("1, 2")
        other = np.asarray(robot.fk_all(robot.random_q(seed=7)))
        groups_o: list[list[int]] = []
        for i in range(n + 1):
            for g in groups_o:
                j = g[0]
                tol = 1e-9 * max(1.0, self._scale)
                if (
                    np.linalg.norm(frames[i, :3, 3] - frames[j, :3, 3]) < tol
                    and np.linalg.norm(other[i, :3, 3] - other[j, :3, 3]) < tol
                ):
                    g.append(i)
                    break
            else:
                groups_o.append([i])
        self._label_groups = groups_o
        self._labels = [
            scene.add_label(
                f"/arm/frames/L{g[0]}",
                ", ".join(str(i) for i in g),
                font_screen_scale=0.9,
                anchor="bottom-left",
                visible=False,
            )
            for g in groups_o
        ]
        self._tool_label = scene.add_label(
            "/arm/frames/LP", "P", font_screen_scale=0.9, anchor="bottom-left", visible=True
        )

        # the IK target: transform controls in frame 0, a marker, and the miss line
        self._target_ctrl = scene.add_transform_controls(
            "/arm/target",
            scale=0.17 * self._scale,
            line_width=2.0,
            depth_test=False,
            disable_rotations=robot.n < 6,
        )
        self._marker = scene.add_icosphere(
            "/arm/target/marker",
            radius=0.018 * self._scale,
            color=_IDLE_RGB,
            cast_shadow=False,
            receive_shadow=False,
        )
        self._miss = scene.add_line_segments(
            "/arm/miss",
            points=np.zeros((1, 2, 3), dtype=np.float32),
            colors=_BAD_RGB,
            thickness=3.0,
            thickness_units="screen",
            visible=False,
        )
        self._target_ctrl.on_update(self._on_target_drag)

        # the camera: the pictures' view direction (elevation 22°, azimuth -58°), framing the arm's
        # geometry, the floor under it and the frames' reach over the joint ranges, a little to the
        # left of the centre (the panel is on the right)
        reach = robot.base @ np.asarray(robot.fk_all(robot.random_q(64, seed=0)))
        pts = [world[:, :3, 3]]
        for b in range(n + 1):
            shapes = robot.base_shapes if b == 0 else robot.links[b - 1].shapes
            for sh in shapes:
                v, _f = _design.shape_mesh(sh, 8)
                pts.append(v @ world[b, :3, :3].T + world[b, :3, 3])
        pts = np.concatenate(pts)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        lo[2] = min(lo[2], 0.0)
        r_lo = reach[:, :, :3, 3].reshape(-1, 3).min(axis=0)
        r_hi = reach[:, :, :3, 3].reshape(-1, 3).max(axis=0)
        r_lo, r_hi = np.minimum(r_lo, lo), np.maximum(r_hi, hi)
        centre = 0.5 * ((lo + hi) / 2.0 + (r_lo + r_hi) / 2.0)
        radius = max(
            0.6 * float(np.linalg.norm(hi - lo)),
            0.36 * float(np.linalg.norm(r_hi - r_lo)),
            0.15,
        )
        fov = math.radians(45.0)
        dist = 0.95 * radius / math.sin(fov / 2.0)
        toward = _style.view_vector(22.0, -58.0)
        right = np.cross(-toward, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        look = centre + right * 0.32 * dist * math.tan(fov / 2.0) * 1.6
        eye = look + dist * toward
        self.server.initial_camera.fov = fov
        self.server.initial_camera.position = tuple(float(v) for v in eye)
        self.server.initial_camera.look_at = tuple(float(v) for v in look)
        self.server.initial_camera.near = 0.01 * radius
        self.server.initial_camera.far = 100.0 * radius

    # ------------------------------------------------------------------ the GUI

    def _build_gui(self, expand_trajectory: bool) -> None:
        robot, gui = self.robot, self.server.gui
        gui.configure_theme(
            control_width="medium",
            show_logo=False,
            show_share_button=False,
            brand_color=(74, 123, 183),
        )
        kinds = "".join("P" if t == "prismatic" else "R" for t in robot.joint_types)
        conv = robot.convention
        gui.add_markdown(
            f"**{html.escape(robot.name)}**: {robot.n} joints ({kinds}), "
            + (f"{conv} DH" if conv != "general" else "general chain")
        )

        # the teach pendant
        self.sliders = []
        with gui.add_folder("Joints"):
            for i, (name, jt) in enumerate(zip(robot.joint_names, robot.joint_types)):
                lo, hi = (float(v) for v in robot.limits[i])
                if jt == "prismatic":
                    lo = lo if math.isfinite(lo) else -1.0
                    hi = hi if math.isfinite(hi) else 1.0
                    unit, step, now = "m", 0.001, float(self._q[i])
                else:
                    lo = math.degrees(lo) if math.isfinite(lo) else -180.0
                    hi = math.degrees(hi) if math.isfinite(hi) else 180.0
                    unit, step, now = "deg", 0.1, math.degrees(self._q[i])
                lo, hi = round(lo, 6), round(hi, 6)
                s = gui.add_slider(
                    f"{name} ({unit})",
                    min=lo,
                    max=hi,
                    step=step,
                    initial_value=min(max(now, lo), hi),
                    hint=f"joint {i + 1}, {jt}: {lo:g} to {hi:g} {unit}",
                )
                s.on_update(self._slider_callback(i))
                self.sliders.append(s)
            if robot.poses:
                self._poses = gui.add_button_group("Poses", options=list(robot.poses))
                self._poses.on_click(self._on_pose)
            self._tool_md = gui.add_markdown("")

        # inverse kinematics
        with gui.add_folder("Target (IK)"):
            tasks = [_TASK_POSITION, _TASK_POSE]
            self._task = gui.add_dropdown(
                "Task",
                options=tasks,
                initial_value=_TASK_POSE if robot.n >= 6 else _TASK_POSITION,
                hint="pose: position and orientation (robot.ik); position: the tool point only"
                + (" (closed form, the roll theta4 held)" if robot.ik_family else " (numeric)"),
            )
            self._task.on_update(self._on_task)
            self._follow = gui.add_checkbox(
                "Follow target", True, hint="move the arm to each IK solution"
            )
            self._to_tool = gui.add_button("Target to tool", hint="put the target at the tool P")
            self._to_tool.on_click(lambda _e: self.set_target(None, wait=False))
            self._next = gui.add_button(
                "Next solution", disabled=True, hint="show the next IK solution (branch)"
            )
            self._next.on_click(self._on_next_solution)
            self._readout = gui.add_html(self._readout_html())

        # trajectory playback
        with gui.add_folder("Trajectory", expand_by_default=expand_trajectory):
            self._play = gui.add_button("Play", disabled=True, icon=None)
            self._play.on_click(self._on_play)
            self._time_slider = gui.add_slider(
                "t (s)", min=0.0, max=1.0, step=0.001, initial_value=0.0, disabled=True
            )
            self._time_slider.on_update(self._on_time)
            self._speed = gui.add_dropdown("Speed", options=_SPEEDS, initial_value="1x")
            self._loop = gui.add_checkbox("Loop", True)
            self._traj_md = gui.add_markdown("*No trajectory loaded.*")
            can_sim = robot.has_inertia and "pd" in robot.gains and bool(robot.poses)
            if can_sim:
                names = list(robot.poses)
                self._sim_pose = gui.add_dropdown(
                    "PD step to",
                    options=names,
                    initial_value="reach" if "reach" in names else names[-1],
                    hint="simulate 3 s of the model's PD controller from the current q",
                )
                self._sim_button = gui.add_button("Simulate")
                self._sim_button.on_click(self._on_simulate)

        # what is shown
        with gui.add_folder("Display", expand_by_default=True):
            label = "DH frames" + (f" ({robot.convention})" if robot.dh is not None else "")
            self._show_frames = gui.add_checkbox(
                label, False, hint="frames 0..n, x red y green z blue"
            )
            self._show_frames.on_update(lambda _e: self._update_visibility())
            self._show_tool = gui.add_checkbox("Tool frame P", True)
            self._show_tool.on_update(lambda _e: self._update_visibility())
            self._show_geometry = gui.add_checkbox("Geometry", True)
            self._show_geometry.on_update(lambda _e: self._update_visibility())
            self._translucent = gui.add_checkbox("Translucent links", False)
            self._translucent.on_update(lambda _e: self._update_visibility())
            self._show_floor = gui.add_checkbox("Floor grid", True)
            self._show_floor.on_update(lambda _e: self._update_visibility())

    # ------------------------------------------------------------------ state -> scene

    def _apply_q(self, q: np.ndarray) -> None:
        """Moves the arm to ``q`` (SI): the bodies, the frames, the sliders and the tool readout."""
        with self._lock:
            self._q = np.array(q, dtype=float)
            frames = np.asarray(self.robot.fk_all(self._q))
            with self.server.atomic():
                for b, node in enumerate(self._bodies):
                    node.wxyz = _wxyz(frames[b])
                    node.position = frames[b, :3, 3]
                for i, f in enumerate(self._frames):
                    f.wxyz = _wxyz(frames[i])
                    f.position = frames[i, :3, 3]
                off = 0.012 * self._scale
                for g, lab in zip(self._label_groups, self._labels):
                    lab.position = frames[g[0], :3, 3] + off
                tool = frames[-1]
                self._tool_frame.wxyz = _wxyz(tool)
                self._tool_frame.position = tool[:3, 3]
                self._tool_label.position = tool[:3, 3] + off
                self._update_sticks(frames)
                self._update_miss()
                self._syncing = True
                try:
                    for i, s in enumerate(self.sliders):
                        v = self._q[i]
                        if self.robot.joint_types[i] == "revolute":
                            v = math.degrees(v)
                        s.value = float(min(max(v, s.min), s.max))
                finally:
                    self._syncing = False
                p = tool[:3, 3]
                rpy = np.degrees(rpy_of(tool))
                self._tool_md.content = (
                    f"Tool P: ({p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f}) m, roll/pitch/yaw "
                    f"({rpy[0]:.1f}, {rpy[1]:.1f}, {rpy[2]:.1f})°"
                )

    def _update_sticks(self, frames: np.ndarray) -> None:
        """Sticks of the bodies without shapes, in their link frames; only a prismatic joint changes
        them (the stroke), so they are re-sent only when a prismatic value changed."""
        if not self._stick_bodies:
            return
        key = tuple(
            round(float(v), 9) for v, t in zip(self._q, self.robot.joint_types) if t == "prismatic"
        )
        if key == self._last_stick_key:
            return
        self._last_stick_key = key
        shapes = self._stick_fn(self.robot, self._q, frames)
        for b in self._stick_bodies:
            if not shapes.get(b):
                continue
            v, f = _mesh(shapes[b], np.linalg.inv(frames[b]))
            old = self._stick_verts.get(b)
            if old is not None and old.shape == v.shape and np.allclose(old, v, atol=1e-9):
                continue
            self._stick_verts[b] = v
            rgb = self._palette[b - 1] if b > 0 else self._base_rgb
            self._stick_meshes[b] = self.server.scene.add_mesh_simple(
                f"/arm/body{b}/stick", v, f, color=rgb, side="double"
            )
            self._style_mesh(self._stick_meshes[b])

    def _style_mesh(self, m: Any) -> None:
        m.visible = bool(self._show_geometry.value)
        m.opacity = 0.35 if self._translucent.value else None

    def _update_visibility(self) -> None:
        with self._lock, self.server.atomic():
            frames_on = bool(self._show_frames.value)
            for f in self._frames:
                f.visible = frames_on
            for lab in self._labels:
                lab.visible = frames_on
            self._tool_frame.visible = bool(self._show_tool.value)
            self._tool_label.visible = bool(self._show_tool.value)
            for m in [*self._meshes, *self._stick_meshes.values()]:
                self._style_mesh(m)
            self._grid.visible = bool(self._show_floor.value)

    def _update_miss(self) -> None:
        """The red line from the tool to an unreachable target."""
        res = self._ik_result
        if res is None or res.success:
            self._miss.visible = False
            return
        p = np.asarray(self.robot.fk(self._q))[:3, 3]
        self._miss.points = np.array([[p, self._target[:3, 3]]], dtype=np.float32)
        self._miss.visible = True

    # ------------------------------------------------------------------ callbacks

    def _slider_callback(self, i: int):
        def cb(event: Any) -> None:
            with self._lock:
                if self._syncing or self._closed:
                    return
                if getattr(event, "client", None) is not None:
                    self._pause()
                q = self._q.copy()
                v = float(self.sliders[i].value)
                q[i] = math.radians(v) if self.robot.joint_types[i] == "revolute" else v
                self._apply_q(q)

        return cb

    def _on_pose(self, event: Any) -> None:
        name = event.target.value
        if name in self.robot.poses:
            self._pause()
            self.set_q(self.robot.pose(name))

    def _on_target_drag(self, _event: Any) -> None:
        # callbacks may run out of order in viser's thread pool: read the gizmo's latest pose
        c = self._target_ctrl
        self._request_ik(_matrix(c.wxyz, c.position))

    def _on_task(self, _event: Any) -> None:
        with self._lock:
            self._target_ctrl.disable_rotations = self._task.value == _TASK_POSITION
            self._ik_pending = None
            self._solve(self._target)

    def _on_next_solution(self, _event: Any) -> None:
        with self._lock:
            res = self._ik_result
            if res is None or not res.success or len(res.solutions) < 2:
                return
            self._ik_index = (self._ik_index + 1) % len(res.solutions)
            self._pause()
            self._apply_q(res.solutions[self._ik_index])
            self._readout.content = self._readout_html()

    def _on_play(self, _event: Any) -> None:
        if self._playing:
            self.pause()
        else:
            self.play()

    def _on_time(self, _event: Any) -> None:
        with self._lock:
            if self._syncing or self._traj is None or self._closed:
                return
            self._show_time(float(self._time_slider.value))

    def _on_simulate(self, _event: Any) -> None:
        from armlab.sim.control import PD
        from armlab.sim.simulate import simulate
        from armlab.sim.trajectory import Step

        robot = self.robot
        goal = robot.pose(self._sim_pose.value)
        self._sim_button.disabled = True
        try:
            traj = simulate(
                robot,
                controller=PD.from_robot(robot),
                reference=Step(goal),
                q0=self.q,
                duration=3.0,
                dt=1e-3,
            )
        except Exception as e:  # a diverging run is reported, the viewer goes on
            self._traj_md.content = f"Simulation failed: {e}"
            return
        finally:
            self._sim_button.disabled = False
        self.load_trajectory(traj, info=f"PD step to the pose {self._sim_pose.value}, 3 s")
        self.play()

    # ------------------------------------------------------------------ inverse kinematics

    def _request_ik(self, target: np.ndarray) -> None:
        with self._lock:
            self._ik_pending = np.array(target, dtype=float)
            self._ik_wake.notify()

    def _ik_worker(self) -> None:
        while True:
            with self._lock:
                while self._ik_pending is None and not self._closed:
                    self._ik_wake.wait(timeout=0.5)
                if self._closed:
                    return
                target, self._ik_pending = self._ik_pending, None
                try:
                    self._solve(target)
                except Exception as e:  # the viewer stays up; the readout says what happened
                    self._ik_text = f"IK failed: {e}"
                    self._readout.content = (
                        f'<div style="font-size:0.85em">{html.escape(self._ik_text)}</div>'
                    )

    def _solve(self, target: np.ndarray, move: bool = True) -> Any:
        """Solves the IK of ``target`` (T_0_P) for the chosen task and shows it. Holds the lock."""
        robot, q_now = self.robot, self._q.copy()
        self._target = np.array(target, dtype=float)
        closed = robot.ik_family is not None
        if self._task.value == _TASK_POSE:
            res = robot.ik(target) if closed else robot.ik(target, q0=q_now, attempts=20)
        elif closed:  # the PRRR family: closed form with the roll (joint 4) held
            res = robot.ik_position(target[:3, 3], theta4=float(q_now[3]))
        else:
            res = robot.ik_numeric(target, task="position", q0=q_now, attempts=20)
        self._ik_result = res
        self._ik_index = 0
        if res.success and len(res.solutions):
            d = np.abs(np.asarray(res.solutions) - q_now).sum(axis=1)
            self._ik_index = int(np.argmin(d))
        with self.server.atomic():
            self._marker.color = _OK_RGB if res.success else _BAD_RGB
            self._next.disabled = not (res.success and len(res.solutions) > 1)
            if res.success and self._follow.value and move:
                self._pause()
                sol = res.solutions[self._ik_index] if len(res.solutions) else res.q
                self._apply_q(sol)
            else:
                self._update_miss()
            self._readout.content = self._readout_html()
        return res

    def _readout_html(self) -> str:
        res = self._ik_result
        if res is None:
            self._ik_text = "IK: drag the target"
            return (
                '<div style="font-size:0.85em;color:#555">IK: drag the target (the gizmo at the '
                "tool) to solve for it.</div>"
            )
        ok = bool(res.success)
        colour = "#2f9e44" if ok else "#e03131"
        k = len(res.solutions)
        if ok:
            verdict = f"reachable: {k} solution{'s' if k != 1 else ''}"
            if k > 1:
                verdict += f", showing {self._ik_index + 1} of {k}"
        else:
            verdict = "unreachable"
        rows = []
        for axis, r in zip(res.axes, np.asarray(res.residual, dtype=float)):
            if axis.startswith("r"):
                rows.append((axis, f"{math.degrees(r):+.3f}", "deg"))
            else:
                rows.append((axis, f"{1e3 * r:+.3f}", "mm"))
        text = [f"IK {verdict}"]
        text.append(
            f"position error {1e3 * res.position_error:.3f} mm, orientation error "
            f"{math.degrees(res.orientation_error):.3f} deg"
        )
        text.append("residual " + ", ".join(f"{a} {v} {u}" for a, v, u in rows))
        q_show = res.solutions[self._ik_index] if ok and k else res.q
        text.append(("q = " if ok else "nearest q = ") + _format_q(self.robot, np.asarray(q_show)))
        if not ok:
            text.append(str(res.reason))
        self._ik_text = "\n".join(text)
        table = "".join(
            f'<tr><td style="padding:0 8px 0 0">{a}</td><td style="text-align:right;'
            f'font-family:monospace">{v}</td><td style="padding-left:4px">{u}</td></tr>'
            for a, v, u in rows
        )
        method = html.escape(f"{res.method}, {res.task}")
        body = (
            f'<div style="font-size:0.85em;line-height:1.35">'
            f'<div data-ik-verdict="{"ok" if ok else "unreachable"}" style="font-weight:600;'
            f'color:{colour}">IK {html.escape(verdict)}</div>'
            f'<div style="color:#666">{method}</div>'
            f"<div>position error {1e3 * res.position_error:.3f} mm, orientation error "
            f"{math.degrees(res.orientation_error):.3f} deg</div>"
            f'<div style="margin-top:2px">residual (target − reached):</div>'
            f'<table style="border-collapse:collapse;margin-left:6px">{table}</table>'
            f'<div style="margin-top:2px">{"q" if ok else "nearest q"}: '
            f"{html.escape(_format_q(self.robot, np.asarray(q_show)))}</div>"
        )
        if not ok:
            body += (
                '<details style="color:#a61e1e;margin-top:2px"><summary>why</summary>'
                f"{html.escape(str(res.reason))}</details>"
            )
        return body + "</div>"

    def _set_target_pose(self, target: np.ndarray) -> None:
        self._target = np.array(target, dtype=float)
        self._target_ctrl.wxyz = _wxyz(self._target)
        self._target_ctrl.position = self._target[:3, 3]

    # ------------------------------------------------------------------ playback

    def _pause(self) -> None:
        if self._playing:
            self._playing = False
            self._play.label = "Play"

    def _show_time(self, t: float) -> None:
        traj = self._traj
        tt = np.asarray(traj.t, dtype=float)
        t = float(min(max(t, tt[0]), tt[-1]))
        self._time = t
        qq = np.asarray(traj.q, dtype=float)
        q = np.array([np.interp(t, tt, qq[:, i]) for i in range(self.robot.n)])
        self._apply_q(q)

    def _play_worker(self) -> None:
        last = time.monotonic()
        while not self._closed:
            time.sleep(1.0 / _FPS)
            now = time.monotonic()
            dt_wall, last = now - last, now
            with self._lock:
                if self._closed or not self._playing or self._traj is None:
                    continue
                speed = float(self._speed.value.rstrip("x"))
                t0, t1 = float(self._traj.t[0]), float(self._traj.t[-1])
                t = self._time + dt_wall * speed
                if t >= t1:
                    if self._loop.value:
                        t = t0 + (t - t1) % max(t1 - t0, 1e-9)
                    else:
                        t = t1
                        self._pause()
                self._set_time_slider(t)
                self._show_time(t)

    def _set_time_slider(self, t: float) -> None:
        self._syncing = True
        try:
            self._time_slider.value = float(t)
        finally:
            self._syncing = False

    # ------------------------------------------------------------------ the public methods

    @property
    def q(self) -> np.ndarray:
        """The configuration shown (n,), SI (a copy)."""
        with self._lock:
            return self._q.copy()

    @property
    def target(self) -> np.ndarray:
        """The IK target ``T_0_P`` (4, 4), frame 0 (a copy)."""
        with self._lock:
            return self._target.copy()

    @property
    def ik_result(self) -> Any:
        """The :class:`armlab.ik.IkResult` of the last target solved, or None."""
        with self._lock:
            return self._ik_result

    @property
    def ik_text(self) -> str:
        """The IK readout as plain text (what the page shows, in words)."""
        with self._lock:
            return self._ik_text

    @property
    def trajectory(self) -> Any:
        """The trajectory loaded for playback, or None."""
        return self._traj

    @property
    def playing(self) -> bool:
        """True while the trajectory plays."""
        return self._playing

    def set_q(self, q: Any) -> None:
        """Shows the arm at ``q`` (n,) in SI (m, rad): the sliders follow. Limits are not enforced
        (a slider shows its end when q is outside)."""
        q = self._check_q(q)
        with self._lock:
            self._apply_q(q)

    def set_target(self, target: Any = None, *, wait: bool = True) -> Any:
        """Moves the IK target to ``target`` (4, 4) ``T_0_P`` (None: the current tool pose) and
        solves it as when it is dragged. With ``wait`` (default) solves now and returns the
        :class:`armlab.ik.IkResult`; otherwise queues it and returns None."""
        with self._lock:
            t = np.asarray(self.robot.fk(self._q)) if target is None else target
            t = _arrays.matrix(t, (4, 4), "target")
            _arrays.check_finite(t, "target")
            self._set_target_pose(t)
            if not wait:
                self._request_ik(t)
                return None
            self._ik_pending = None  # this target supersedes any queued one
            return self._solve(t)

    def set_task(self, task: str) -> None:
        """The IK task: ``"pose"`` (position and orientation, :meth:`armlab.Robot.ik`) or
        ``"position"`` (the tool point only); the current target is solved again."""
        names = {"pose": _TASK_POSE, "position": _TASK_POSITION}
        if task not in names:
            raise ArgumentError(f"task: expected 'pose' or 'position', got {task!r}")
        with self._lock:
            self._task.value = names[task]

    def load_trajectory(self, trajectory: Any, *, info: str | None = None) -> None:
        """Loads a :class:`armlab.Trajectory` (anything with ``t`` (N,) s and ``q`` (N, n)) for
        playback and shows its first sample."""
        t = np.asarray(getattr(trajectory, "t", None), dtype=float)
        q = np.asarray(getattr(trajectory, "q", None), dtype=float)
        n = self.robot.n
        if t.ndim != 1 or t.size < 1 or q.shape != (t.size, n):
            raise ShapeError(
                f"trajectory: expected t (N,) and q (N, {n}), got t {t.shape} and q {q.shape}"
            )
        if not (np.isfinite(t).all() and np.isfinite(q).all()):
            raise ShapeError("trajectory: t and q must be finite")
        if np.any(np.diff(t) <= 0):
            raise ShapeError("trajectory: t must increase")
        with self._lock:
            self._pause()
            self._traj = trajectory
            t0, t1 = float(t[0]), float(t[-1])
            with self.server.atomic():
                self._time_slider.min = t0
                self._time_slider.max = max(t1, t0 + 1e-6)
                self._time_slider.step = max((t1 - t0) / 1000.0, 1e-4)
                self._time_slider.disabled = t.size < 2
                self._play.disabled = t.size < 2
                self._set_time_slider(t0)
                what = info or "trajectory"
                self._traj_md.content = f"{html.escape(what)}: {t.size} samples, {t0:g} to {t1:g} s"
            self._show_time(t0)

    def play(self) -> None:
        """Plays the loaded trajectory from the current time (from its start when at its end)."""
        with self._lock:
            if self._traj is None:
                raise ArgumentError("play: no trajectory loaded (view(..., trajectory=traj))")
            if self._time >= float(self._traj.t[-1]):
                self._set_time_slider(float(self._traj.t[0]))
                self._show_time(float(self._traj.t[0]))
            self._playing = True
            self._play.label = "Pause"

    def pause(self) -> None:
        """Pauses the playback."""
        with self._lock:
            self._pause()

    def set_time(self, t: float) -> None:
        """Shows the loaded trajectory at time ``t`` (s), interpolated linearly between samples."""
        with self._lock:
            if self._traj is None:
                raise ArgumentError("set_time: no trajectory loaded")
            self._set_time_slider(float(t))
            self._show_time(float(t))

    def show_frames(self, dh: bool | None = None, tool: bool | None = None) -> None:
        """Shows or hides the DH frames 0..n and the tool frame P (None leaves one as it is)."""
        with self._lock:
            if dh is not None:
                self._show_frames.value = bool(dh)
            if tool is not None:
                self._show_tool.value = bool(tool)

    def wait_idle(self, timeout: float = 10.0) -> bool:
        """Waits until every queued IK target is solved and shown (at most ``timeout`` s)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            with self._lock:
                if self._ik_pending is None:
                    return True
            time.sleep(0.02)
        return False

    def wait_for_client(self, timeout: float = 10.0) -> bool:
        """Waits until a browser is connected (at most ``timeout`` s); True if one is."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.server.get_clients():
                return True
            time.sleep(0.05)
        return bool(self.server.get_clients())

    def close(self) -> None:
        """Stops the server and the viewer's threads (idempotent)."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            self._playing = False
            self._ik_wake.notify_all()
        for th in (getattr(self, "_ik_thread", None), getattr(self, "_play_thread", None)):
            if th is not None and th is not threading.current_thread():
                th.join(timeout=2.0)
        self._stop_server()

    def _stop_server(self) -> None:
        with contextlib.redirect_stdout(io.StringIO()):  # and "Server stopped"
            self.server.stop()

    @property
    def closed(self) -> bool:
        """True once :meth:`close` ran."""
        return self._closed

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self._closed else self.url
        return f"<armlab Viewer of {self.robot.name!r} at {state}>"


def view(
    robot: Any,
    *,
    host: str = DEFAULT_HOST,
    port: int = DEFAULT_PORT,
    trajectory: Any = None,
    block: bool = True,
    q: Any = None,
) -> Viewer | None:
    """Opens the interactive viewer of ``robot`` (an :class:`armlab.Robot`, or a bundled model name
    or file path) at ``http://host:port``.

    ``host``: the address to bind, 127.0.0.1 (this machine only) by default; any other address makes
    the viewer reachable from the network, and a warning says so. ``port``: 8080 by default (the next
    free port when it is busy; 0 for any free port). ``trajectory``: an :class:`armlab.Trajectory` to
    play. ``q`` (n,): the first configuration (default: the ``home`` pose, else zeros).

    ``block=True`` (default) prints the address and serves until Ctrl+C, then closes and returns
    None; ``block=False`` returns the running :class:`Viewer` (call :meth:`Viewer.close`, or use it
    in a ``with`` block)."""
    msg = host_warning(host)
    if msg is not None:
        warnings.warn(msg, UserWarning, stacklevel=2)
    v = Viewer(robot, host=host, port=port, trajectory=trajectory, q=q)
    if not block:
        return v
    print(f"armlab viewer of {v.robot.name}: {v.url}  (Ctrl+C to stop)", file=sys.stderr)
    try:
        while not v.closed:
            time.sleep(0.2)
    except KeyboardInterrupt:
        pass
    finally:
        v.close()
    return None
