"""Ready-to-run scenarios: Cartesian straight lines through IK, and a pick-and-place task.

>>> import armlab
>>> from armlab.sim import scenarios
>>> run = scenarios.pick_and_place(armlab.load("prrr"), duration_scale=0.5)
>>> [p.name for p in run.phases]
['approach', 'descend', 'grasp', 'lift', 'transfer', 'place', 'release', 'retreat']
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from armlab import _arrays
from armlab.errors import ArgumentError, NumericalError
from armlab.sim.control import ComputedTorque, Controller
from armlab.sim.simulate import Trajectory, simulate
from armlab.sim.trajectory import Constant, Quintic, Samples

__all__ = ["cartesian_line", "solve_position", "Phase", "ScenarioRun", "pick_and_place"]


def solve_position(robot: Any, p: Any, q_seed: Any, *, tol: float = 1e-9) -> np.ndarray:
    """Joint values (n,) that put the tool point at ``p`` (3,) m in frame 0, within the limits, closest
    to ``q_seed`` (numeric position IK seeded there). Raises :class:`NumericalError` naming the point
    when it is out of reach."""
    t = np.eye(4)
    t[:3, 3] = _arrays.matrix(p, (3,), "p")
    res = robot.ik_numeric(t, task="position", q0=np.asarray(q_seed, float), seed=0, tol=tol)
    if not res.success:
        raise NumericalError(
            f"the point {np.round(t[:3, 3], 6).tolist()} m is out of reach within the joint limits: "
            f"{res.reason}"
        )
    return np.asarray(res.q, float)


def cartesian_line(
    robot: Any,
    start: Any,
    end: Any,
    q_start: Any,
    *,
    t0: float = 0.0,
    duration: float = 1.0,
    samples: int = 100,
) -> Samples:
    """A joint reference that moves the tool point along the straight segment from ``start`` to
    ``end`` (3,) m in frame 0, with a quintic (rest-to-rest, minimum-jerk) time scaling over
    ``duration`` s from ``t0``. Each of ``samples`` points is solved by position IK seeded with the
    previous solution (from ``q_start``), so the joint path is continuous; velocities and
    accelerations follow by differentiation. Raises :class:`NumericalError` if a point is out of reach."""
    a = _arrays.matrix(start, (3,), "start")
    b = _arrays.matrix(end, (3,), "end")
    if not (duration > 0) or samples < 2:
        raise ArgumentError(
            f"cartesian_line: expected duration > 0 and samples >= 2, got {duration}, {samples}"
        )
    tau = np.linspace(0.0, 1.0, samples)
    s = tau**3 * (10 - 15 * tau + 6 * tau**2)
    q = np.zeros((samples, robot.n))
    seed = np.asarray(q_start, float)
    for k, sk in enumerate(s):
        seed = solve_position(robot, a + sk * (b - a), seed)
        q[k] = seed
    t = t0 + tau * duration
    qd = np.gradient(q, t, axis=0)
    qd[0] = qd[-1] = 0.0
    qdd = np.gradient(qd, t, axis=0)
    qdd[0] = qdd[-1] = 0.0  # at rest at both ends (the reference is held there)
    return Samples(t, q, qd, qdd)


@dataclass
class Phase:
    """One phase of a scenario: ``name``, start and end time (s), and whether the payload is held."""

    name: str
    t0: float
    t1: float
    carrying: bool


@dataclass
class ScenarioRun:
    """A simulated scenario: the whole :class:`~armlab.sim.simulate.Trajectory` (phases joined, times
    continuous) and its :class:`Phase` list; ``tool_error`` (N,) m is the distance of the tool point
    from where the reference puts it."""

    trajectory: Trajectory
    phases: list[Phase] = field(default_factory=list)

    @property
    def tool_error(self) -> np.ndarray:
        traj = self.trajectory
        p_ref = traj.robot.fk(traj.q_ref)[:, :3, 3]
        return np.linalg.norm(traj.tool_position - p_ref, axis=1)


def _join(robot: Any, parts: list[Trajectory]) -> Trajectory:
    keys = ("q", "qd", "qdd", "tau", "q_ref", "qd_ref")
    t, arrays = [], {k: [] for k in keys}
    offset = 0.0
    for i, p in enumerate(parts):
        cut = slice(0 if i == 0 else 1, None)  # each part starts where the last ended
        t.append(p.t[cut] + offset)
        for k in keys:
            arrays[k].append(getattr(p, k)[cut])
        offset += p.t[-1]
    return Trajectory(robot, np.concatenate(t), *(np.concatenate(arrays[k]) for k in keys))


def pick_and_place(
    robot: Any,
    pick: Any = (0.75, 0.25, -0.85),
    place: Any = (-0.15, 0.75, -0.85),
    *,
    payload_mass: float = 2.0,
    lift: float = 0.2,
    q0: Any = None,
    controller: Controller | None = None,
    duration_scale: float = 1.0,
    dt: float = 1e-3,
    effort_limits: bool = True,
) -> ScenarioRun:
    """Picks a payload of ``payload_mass`` kg up at ``pick`` and puts it down at ``place`` (tool-point
    positions in frame 0, m): approach above the pick point (a joint-space quintic move), descend
    ``lift`` m in a straight line, grasp (hold 0.3 s; the payload is attached at the tool from then
    on), lift, transfer above the place point (joint-space), place (straight line down), release (hold;
    the payload is left behind) and retreat. Each phase is simulated with the model of its moment
    (with or without the payload) by ``controller`` (default: computed torque at 20 rad/s, critically
    damped, using the model that knows the payload), the state carried from phase to phase.
    ``duration_scale`` stretches every phase's time; ``effort_limits`` clamps efforts to the model's
    limits (the default task stays within the PRRR design's limits). Returns a :class:`ScenarioRun`."""
    pick_p = _arrays.matrix(pick, (3,), "pick")
    place_p = _arrays.matrix(place, (3,), "place")
    up = np.array([0.0, 0.0, lift])
    start = (
        robot.pose("home")
        if q0 is None and "home" in robot.poses
        else np.asarray(q0 if q0 is not None else np.zeros(robot.n), float)
    )
    ctrl = controller or ComputedTorque.from_bandwidth(20.0, 1.0)
    loaded = robot.with_payload(payload_mass)
    if not float(duration_scale) > 0:
        raise ArgumentError(f"duration_scale: expected a value > 0, got {duration_scale}")

    plan = _pick_and_place_plan(robot, loaded, pick_p, place_p, up, start, float(duration_scale))
    return _run_phases(robot, loaded, plan, start, ctrl, dt, effort_limits)


def _pick_and_place_plan(
    robot: Any,
    loaded: Any,
    pick_p: np.ndarray,
    place_p: np.ndarray,
    up: np.ndarray,
    start: np.ndarray,
    k: float,
) -> list[tuple[str, Any, Any, float]]:
    """The phases of :func:`pick_and_place`: ``(name, model, reference from the start state, s)``."""
    q_above_pick = solve_position(robot, pick_p + up, start)
    q_pick = solve_position(robot, pick_p, q_above_pick)
    q_above_place = solve_position(robot, place_p + up, q_pick)

    def line(a: np.ndarray, b: np.ndarray):
        return lambda q: cartesian_line(robot, a, b, q, duration=1.0 * k)

    return [
        ("approach", robot, lambda q: Quintic(q, q_above_pick, 0.0, 1.5 * k), 1.5 * k + 0.2),
        ("descend", robot, line(pick_p + up, pick_p), 1.0 * k + 0.2),
        ("grasp", robot, lambda q: Constant(q_pick), 0.3 * k),
        ("lift", loaded, line(pick_p, pick_p + up), 1.0 * k + 0.2),
        ("transfer", loaded, lambda q: Quintic(q, q_above_place, 0.0, 2.0 * k), 2.0 * k + 0.2),
        ("place", loaded, line(place_p + up, place_p), 1.0 * k + 0.2),
        ("release", loaded, lambda q: Constant(q), 0.3 * k),
        ("retreat", robot, line(place_p, place_p + up), 1.0 * k + 0.2),
    ]


def _run_phases(
    robot: Any,
    loaded: Any,
    plan: list[tuple[str, Any, Any, float]],
    start: np.ndarray,
    ctrl: Controller,
    dt: float,
    effort_limits: bool,
) -> ScenarioRun:
    """Simulates each phase of ``plan`` from where the last one ended, and joins them."""
    parts: list[Trajectory] = []
    phases: list[Phase] = []
    q, qd, t = start.copy(), np.zeros(robot.n), 0.0
    for name, model, make_ref, seconds in plan:
        ref = make_ref(q)
        traj = simulate(
            model, ctrl, ref, q0=q, qd0=qd, duration=seconds, dt=dt, effort_limits=effort_limits
        )
        parts.append(traj)
        phases.append(Phase(name, t, t + traj.t[-1], model is loaded))
        t += traj.t[-1]
        q, qd = traj.q[-1].copy(), traj.qd[-1].copy()
    return ScenarioRun(_join(robot, parts), phases)
