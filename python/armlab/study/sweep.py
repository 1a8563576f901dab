"""Design and gain sweeps: many simulated step experiments over a grid (or a random sample) of design
parameters and controller gains, on this machine or on a Dask cluster, with every point's outcome
recorded, and results files that a later run resumes.

>>> import armlab
>>> from armlab.sweep import Experiment, parse_vary, run_sweep
>>> robot = armlab.load("prrr")
>>> res = run_sweep(robot, [parse_vary("l3=0.4:0.6:3"), parse_vary("payload_mass=0,2")],
...                 experiment=Experiment(duration=0.3), seed=3, workspace_samples=0)
>>> len(res.rows), res.rows[0]["l3"], res.rows[0]["payload_mass"], res.rows[0]["status"]
(6, 0.4, 0.0, 'ok')

Each point is one experiment (:class:`Experiment`): by default the step experiment, defined as

- start ``q0`` and goal: the model's own step experiment (``[experiment.step]`` in its file: for the
  PRRR arm +0.1 m, +30, -30, +30 deg from ``home``) when it has one; otherwise
- start ``q0``: the model's ``home`` pose, else the middle of each joint's limits (0 where unlimited),
- goal: ``q0 + s_i`` with ``|s_i| = step_fraction * (max_i - min_i)`` (10 % of each joint's range;
  2 pi rad or 1 m for an unlimited joint), toward the farther limit, clipped to the limits; the goal
  is a :class:`~armlab.sim.trajectory.Step` at ``t_step = 0`` (or a :class:`~armlab.sim.trajectory.Quintic`
  move over ``move_time`` s with ``reference="quintic"``);
- the model's PD gains (``[controller.pd]``; gains designed for 10 rad/s, critically damped, by
  :func:`armlab.design_pd_gains` when the model has none), the model's effort limits, hard stops
  clamped, no sensor noise, 2 s at ``dt = 1 ms`` with RK4.

The step itself starts at ``t_step = 0`` of the sweep's (shorter) run, whatever the model's
experiment says about its timing.

Parameters (``--vary NAME=...``; SI units; K counts from 1 as in the model file):

===================  ==============================================================================
``lK``, ``aK``       the ``a`` entry of DH row K (m). ``l{n+1}``/``a{n+1}`` is the tool's x offset
                     (for the PRRR arm: ``l3`` = a_2 the arm length, ``l5`` = the end effector's offset)
``dK``               the ``d`` entry of DH row K (m; not of a prismatic joint, where d is the joint
                     variable). ``d{n+1}`` is the tool's z offset (PRRR: ``d4`` forearm, ``d5``)
``tool_x|y|z``       the tool point's offset T_n_P in frame n (m)
``payload_mass``     a point mass at the tool point P (kg, >= 0; 0 is no payload)
``material[_K]``     the material of every inertial shape of the moving links (of link K): a name of
                     :data:`armlab.model.design.MATERIALS` (or of the model's ``[materials]``)
``density[_K]``      the density of those shapes (kg/m^3)
``mass_scale[_K]``   scales the mass and the inertia of every link (of link K), CoM unchanged
``com_x|y|z_K``      shifts link K's centre of mass along its link axes (m), inertia about it unchanged
``viscous[_K]``,     joint friction of every joint (of joint K): viscous (N s/m or N m s/rad) and
``coulomb[_K]``      smooth Coulomb (N or N m), as the model file's keys of the same names
``kpK``, ``kdK``,    gain of joint K (SI: N/m, N s/m, N/(m s) for a prismatic joint; N m/rad, ... for a
``kiK``              revolute one); ``kp_scale``, ``kd_scale``, ``ki_scale`` multiply every gain
``noise``,           standard deviation of the sensor noise on the measured q (m or rad) and qd, every
``noise_qd``         joint
===================  ==============================================================================

Geometry. When a length changes, the link that carries it keeps a consistent geometry where that is
well defined (a modified-DH table, which is the convention of the PRRR arm, and the tool offset): the
length is a segment of one link's frame (``a_{K-1}`` along x_{K-1} in link K-1, ``d_K`` of a revolute
joint along its axis, also fixed in link K-1; the tool offset along an axis of link n), and that
link's shapes are split at the segment's middle: shapes centred in its far half move with its far
end, beams along it (cylinders, tubes, boxes whose long axis is parallel to it) keep their near end
and stretch or shrink so that their far end moves with it (the gap to the joint hub stays), and the
rest stays. The link's mass, centre of mass and inertia are then recomputed from the new shapes by
:mod:`armlab.design`. A beam that would shrink to nothing makes the point ``invalid`` (its reason
says which). Not done: standard-DH and general chains, and links whose mass properties are given as
numbers (the PUMA 560, SCARA and planar 2R models), keep their shapes and mass properties; only their
frames move. Effort limits, joint limits and named poses never change.

Metrics of a point (columns of the table; each ``*_<joint>`` is per joint; see :mod:`armlab.metrics`):
``settling_time`` (s, the slowest joint; inf when one never settles), ``overshoot_percent`` (the
largest), ``steady_state_error_rel`` (max ``|e_ss| / |step|``), ``rise_time`` (s, the slowest),
``peak_effort_ratio`` and ``rms_effort_ratio`` (max over joints of the peak and RMS effort over the
effort limit), ``saturation_fraction`` (the largest fraction of samples a joint spends at its effort
limit), ``energy`` (J, all joints), ``objective`` (:class:`Objective`, the tuning objective),
``total_mass`` (kg, the moving links and the payload) and ``workspace_volume`` (m^3,
:func:`workspace_volume`). ``status`` is ``ok``, ``diverged`` (the simulation blew up; the core's
message, naming the time and joint, is in ``reason``), ``invalid`` (the parameters give no valid
robot or controller), ``error`` (anything else) or ``lost`` (its chunk could not be run on the
cluster; a resumed sweep runs it again). The metrics of a point that is not ``ok`` are NaN.

Execution: :class:`LocalRunner` (the default) runs chunks of points here: points that share a robot
(gain sweeps, tuning generations) go to the core as one :func:`armlab.simulate_batch` call on all
cores, points with different robots run as concurrent calls (the core releases the interpreter
lock). :class:`DaskRunner` submits the same chunks as tasks to a Dask distributed cluster (the workers
must have armlab installed); both run the same function on the same inputs, so for the same seed
they give the same table.

Seeds: ``seed`` draws the random points, seeds the sensor noise (every point sees the same noise
realisation: common random numbers, so that points differ only by their parameters) and the
workspace samples.
"""

from __future__ import annotations

import copy
import csv
import hashlib
import io
import itertools
import json
import math
import os
import re
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from armlab.errors import ArgumentError, ArmlabError, ModelError, NumericalError
from armlab.io.load import load
from armlab.model import design as _design
from armlab.model.robot import Link, Robot
from armlab.sim.control import PD, PID, ComputedTorque, Controller, PDGravity, design_pd_gains
from armlab.sim.metrics import step_metrics
from armlab.sim.simulate import simulate_batch
from armlab.sim.trajectory import Quintic, Step

__all__ = [
    "CONTROLLERS",
    "REFERENCES",
    "OBJECTIVE_TERMS",
    "Objective",
    "Experiment",
    "Parameter",
    "parse_vary",
    "grid_points",
    "random_points",
    "parameter_names",
    "check_parameters",
    "build_robot",
    "workspace_volume",
    "LocalRunner",
    "DaskRunner",
    "make_runner",
    "run_points",
    "run_chunk",
    "SweepResult",
    "run_sweep",
    "read_table",
    "plot_sweep",
]

CONTROLLERS = ("pd", "pd_gravity", "pid", "computed_torque")
REFERENCES = ("step", "quintic")
STATUSES = ("ok", "diverged", "invalid", "error", "lost")

# ----------------------------------------------------------------------------------------------------
# the objective


#: The terms an :class:`Objective` can weigh, each a dimensionless number per joint that moves
#: (``W`` is the time from the step to the end of the run, s).
OBJECTIVE_TERMS: dict[str, str] = {
    "settling": "min(2 % settling time, W) / W (1 when the joint never settles)",
    "overshoot": "overshoot in % / 100 (a fraction of the step)",
    "steady_state": "|steady-state error| / |step|, at the end of the run",
    "saturation": "fraction of the samples at which the joint's effort is at its limit",
    "rise": "min(10-90 % rise time, W) / W",
    "effort": "RMS effort / effort limit (0 for a joint without a limit)",
    "tracking": "RMS tracking error / |step|",
}
_TERM_ALIASES = {"sse": "steady_state", "ss": "steady_state", "settle": "settling"}
DEFAULT_WEIGHTS = (
    ("settling", 1.0),
    ("overshoot", 1.0),
    ("steady_state", 1.0),
    ("saturation", 1.0),
)


@dataclass(frozen=True)
class Objective:
    """A step-response cost to minimise (dimensionless):

    ``J = sum_t w_t * A_i(term_t,i)``

    over the terms t of :data:`OBJECTIVE_TERMS` with weights ``w_t`` (default ``settling = 1``,
    ``overshoot = 1``, ``steady_state = 1``, ``saturation = 1``), where ``A_i`` is the mean
    (``aggregate="mean"``, the default) or the maximum (``"max"``) over the joints whose step is not
    zero. Every term is 0 for an ideal response: for example a joint that settles in 10 % of the time
    after the step, overshoots by 5 %, ends 1 % short and spends 2 % of the run at its effort limit
    contributes ``0.1 + 0.05 + 0.01 + 0.02``. A run that fails (diverges, or is not a valid
    controller) scores ``failure`` (1000). The efforts are always clamped to the model's effort
    limits in the simulation; the ``saturation`` term is how the objective keeps a design under them.

    ``Objective.parse("settling=1,overshoot=2,aggregate=max")`` reads the CLI form."""

    weights: tuple[tuple[str, float], ...] = DEFAULT_WEIGHTS
    aggregate: str = "mean"
    failure: float = 1000.0

    def __post_init__(self) -> None:
        clean = []
        for name, w in self.weights:
            term = _TERM_ALIASES.get(name, name)
            if term not in OBJECTIVE_TERMS:
                raise ArgumentError(
                    f"objective: unknown term {name!r}; terms: {', '.join(OBJECTIVE_TERMS)}"
                )
            w = float(w)
            if not math.isfinite(w) or w < 0:
                raise ArgumentError(f"objective: weight of {name!r} must be >= 0, got {w}")
            clean.append((term, w))
        if not clean or all(w == 0 for _, w in clean):
            raise ArgumentError("objective: give at least one term with a weight > 0")
        object.__setattr__(self, "weights", tuple(clean))
        if self.aggregate not in ("mean", "max"):
            raise ArgumentError(
                f"objective: aggregate must be 'mean' or 'max', got {self.aggregate!r}"
            )

    @classmethod
    def parse(cls, text: str | None) -> Objective:
        """``"settling=1,overshoot=1,steady_state=1,saturation=1"`` (any terms of
        :data:`OBJECTIVE_TERMS`, ``sse`` for ``steady_state``), optionally ``aggregate=max`` and
        ``failure=1000``; ``"default"`` or an empty text gives the default objective."""
        if text is None or text.strip() in ("", "default"):
            return cls()
        weights: list[tuple[str, float]] = []
        kw: dict[str, Any] = {}
        for part in text.replace(";", ",").split(","):
            part = part.strip()
            if not part:
                continue
            key, sep, value = part.partition("=")
            key = key.strip()
            if not sep:
                value = "1"
            if key == "aggregate":
                kw["aggregate"] = value.strip()
                continue
            try:
                v = float(value)
            except ValueError:
                raise ArgumentError(f"objective: {part!r}: expected TERM=WEIGHT") from None
            if key == "failure":
                kw["failure"] = v
            else:
                weights.append((key, v))
        return cls(tuple(weights) if weights else DEFAULT_WEIGHTS, **kw)

    def describe(self) -> str:
        """The objective as a formula, e.g. ``1*settling + 1*overshoot (mean over joints)``."""
        body = " + ".join(f"{w:g}*{t}" for t, w in self.weights if w)
        return f"{body} ({self.aggregate} over the joints that move)"

    def to_dict(self) -> dict[str, Any]:
        return {
            "weights": [list(p) for p in self.weights],
            "aggregate": self.aggregate,
            "failure": self.failure,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Objective:
        return cls(tuple((str(t), float(w)) for t, w in d["weights"]), d["aggregate"], d["failure"])

    def terms(self, per_joint: Mapping[str, np.ndarray], active: np.ndarray) -> dict[str, float]:
        """Each weighted term aggregated over the ``active`` joints (bool (n,)): ``{term: value}``.
        ``per_joint`` maps term names to (n,) arrays (see :data:`OBJECTIVE_TERMS`)."""
        out = {}
        for t, _ in self.weights:
            v = np.asarray(per_joint[t], float)[active]
            if v.size == 0:
                out[t] = 0.0
            else:
                out[t] = float(v.max() if self.aggregate == "max" else v.mean())
        return out

    def value_of(self, terms: Mapping[str, float]) -> float:
        """``J`` from the aggregated terms (``failure`` when any is not finite)."""
        j = sum(w * terms[t] for t, w in self.weights)
        return float(j) if math.isfinite(j) else float(self.failure)


# ----------------------------------------------------------------------------------------------------
# the experiment


@dataclass(frozen=True)
class Experiment:
    """One simulated experiment per point (see the module docstring for the default step).

    ``controller``: one of :data:`CONTROLLERS` (``pd``: :class:`~armlab.PD`, ``pd_gravity``,
    ``pid``, ``computed_torque``). ``gains``: the baseline gains ``{"kp": (n,), "kd": (n,),
    "ki": (n,)}`` in SI (default: the model's ``[controller.pd]``; for ``pid`` ``ki = kp * 1 s^-1``
    unless given; for ``computed_torque`` ``kp = 400 s^-2``, ``kd = 40 s^-1``, i.e. 20 rad/s
    critically damped). ``derivative``: see :data:`armlab.sim.control.DERIVATIVES` (default: the
    controller's). ``reference``: ``"step"`` or ``"quintic"``. ``q0``, ``goal``: (n,) SI, or None for
    the default step of ``step_fraction`` of each joint's range. ``t_step`` (s): when the step (or the
    quintic move, lasting ``move_time`` s) starts. ``duration``, ``dt`` (s), ``integrator``,
    ``noise``/``noise_qd`` (standard deviations, m or rad and per second), ``hard_stop``,
    ``effort_limits``: as in :func:`armlab.simulate`. ``band``: the settling band (0.02 = 2 %)."""

    controller: str = "pd"
    gains: Mapping[str, Sequence[float]] | None = None
    derivative: str | None = None
    reference: str = "step"
    q0: Sequence[float] | None = None
    goal: Sequence[float] | None = None
    step_fraction: float = 0.1
    t_step: float = 0.0
    move_time: float = 0.5
    duration: float = 2.0
    dt: float = 1e-3
    integrator: str = "rk4"
    noise: float = 0.0
    noise_qd: float = 0.0
    hard_stop: str = "clamp"
    effort_limits: bool = True
    band: float = 0.02

    def resolve(self, robot: Robot) -> dict[str, Any]:
        """The experiment made concrete for ``robot``: a JSON-ready dict with ``q0``, ``goal``,
        ``gains`` (lists, SI) and the simulation options (what every chunk of a sweep receives)."""
        if self.controller not in CONTROLLERS:
            raise ArgumentError(
                f"controller: expected one of {CONTROLLERS}, got {self.controller!r}"
            )
        if self.reference not in REFERENCES:
            raise ArgumentError(f"reference: expected one of {REFERENCES}, got {self.reference!r}")
        if not (0 <= self.t_step < self.duration):
            raise ArgumentError(f"t_step: expected 0 <= t_step < duration, got {self.t_step} s")
        n = robot.n
        lo, hi = robot.limits[:, 0], robot.limits[:, 1]
        model_step = robot.step_experiment() if "step" in robot.experiments else None
        if self.q0 is not None:
            q0 = np.asarray(self.q0, float).reshape(-1)
        elif model_step is not None:
            q0 = model_step["q0"]
        elif "home" in robot.poses:
            q0 = robot.pose("home")
        else:
            q0 = np.where(np.isfinite(lo) & np.isfinite(hi), (lo + hi) / 2, 0.0)
            q0 = np.clip(q0, lo, hi)
        if q0.shape != (n,):
            raise ArgumentError(f"q0: expected {n} joint values, got {q0.size}")
        if self.goal is not None:
            goal = np.asarray(self.goal, float).reshape(-1)
        elif model_step is not None and self.q0 is None:
            goal = model_step["goal"]
        else:
            full = np.where(np.array(robot.joint_types) == "prismatic", 1.0, 2 * math.pi)
            span = np.where(np.isfinite(hi - lo), hi - lo, full)
            sign = np.where(hi - q0 >= q0 - lo, 1.0, -1.0)
            goal = np.clip(q0 + sign * self.step_fraction * span, lo, hi)
        if goal.shape != (n,):
            raise ArgumentError(f"goal: expected {n} joint values, got {goal.size}")
        gains = _baseline_gains(robot, self.controller, self.gains)
        derivative = self.derivative or {"pd": "error_rate"}.get(self.controller, "velocity")
        return {
            "controller": self.controller,
            "gains": {k: [float(x) for x in v] for k, v in gains.items()},
            "derivative": derivative,
            "reference": self.reference,
            "q0": q0.tolist(),
            "goal": goal.tolist(),
            "t_step": float(self.t_step),
            "move_time": float(self.move_time),
            "band": float(self.band),
            "options": {
                "duration": float(self.duration),
                "dt": float(self.dt),
                "integrator": self.integrator,
                "noise": float(self.noise),
                "noise_qd": float(self.noise_qd),
                "hard_stop": self.hard_stop,
                "effort_limits": bool(self.effort_limits),
            },
        }

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        if d["gains"] is not None:
            d["gains"] = {k: [float(x) for x in v] for k, v in d["gains"].items()}
        for k in ("q0", "goal"):
            if d[k] is not None:
                d[k] = [float(x) for x in d[k]]
        return d


def _baseline_gains(
    robot: Robot, kind: str, given: Mapping[str, Sequence[float]] | None
) -> dict[str, np.ndarray]:
    n = robot.n
    need = ("kp", "ki", "kd") if kind == "pid" else ("kp", "kd")
    out: dict[str, np.ndarray] = {}
    if given:
        for k, v in given.items():
            if k not in need:
                raise ArgumentError(f"gains: {kind} takes {', '.join(need)}, not {k!r}")
            a = np.broadcast_to(np.asarray(v, float).reshape(-1), (n,)).copy()
            out[k] = a
    if kind == "computed_torque":
        out.setdefault("kp", np.full(n, 400.0))
        out.setdefault("kd", np.full(n, 40.0))
    else:
        if "kp" not in out or "kd" not in out:
            if "pd" in robot.gains:
                base = {k: robot.gains["pd"][k] for k in ("kp", "kd")}
            else:
                g = design_pd_gains(robot, 10.0, 1.0)
                base = {"kp": g["kp"], "kd": g["kd"]}
            for k in ("kp", "kd"):
                out.setdefault(k, np.array(base[k], float))
        if kind == "pid":
            out.setdefault("ki", out["kp"] * 1.0)
    return {k: out[k] for k in need}


def _controller(setup: Mapping[str, Any], params: Mapping[str, Any], n: int) -> Controller:
    """The controller of a point: the baseline gains with the point's gain parameters applied."""
    g = {k: np.array(v, float) for k, v in setup["gains"].items()}
    for name, value in params.items():
        m = _GAIN.match(name)
        if m:
            key, k = m.group(1), int(m.group(2))
            if key not in g:
                raise ArgumentError(f"{name}: a {setup['controller']} controller has no {key}")
            g[key][k - 1] = float(value)
    for name, value in params.items():
        m = _GAIN_SCALE.match(name)
        if m:
            if m.group(1) not in g:
                raise ArgumentError(
                    f"{name}: a {setup['controller']} controller has no {m.group(1)}"
                )
            g[m.group(1)] = g[m.group(1)] * float(value)
    kind, der = setup["controller"], setup["derivative"]
    if kind == "pd":
        return PD(g["kp"], g["kd"], der)
    if kind == "pd_gravity":
        return PDGravity(g["kp"], g["kd"], der)
    if kind == "pid":
        return PID(g["kp"], g["ki"], g["kd"], derivative=der)
    return ComputedTorque(g["kp"], g["kd"])


def _reference(setup: Mapping[str, Any]) -> Any:
    if setup["reference"] == "quintic":
        t0 = setup["t_step"]
        return Quintic(setup["q0"], setup["goal"], t0=t0, t1=t0 + setup["move_time"])
    return Step(setup["goal"], t=setup["t_step"])


# ----------------------------------------------------------------------------------------------------
# parameters


@dataclass(frozen=True)
class Parameter:
    """One varied quantity (names in the module docstring). ``values``: the grid axis (numbers, or
    names for ``material``); ``low``, ``high``: the range that ``--random`` samples uniformly (when
    only ``values`` are given, random points pick among them)."""

    name: str
    values: tuple[Any, ...] = ()
    low: float | None = None
    high: float | None = None

    def grid(self) -> tuple[Any, ...]:
        if not self.values:
            raise ArgumentError(
                f"--vary {self.name}: a grid needs values (NAME=LOW:HIGH:COUNT or NAME=V1,V2,...); "
                "LOW:HIGH alone is for --random"
            )
        return self.values


_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


def parse_vary(text: str) -> Parameter:
    """A :class:`Parameter` from ``NAME=LOW:HIGH:COUNT`` (COUNT values from LOW to HIGH, both
    included), ``NAME=LOW:HIGH`` (a range, for random sampling), ``NAME=V1,V2,...`` or ``NAME=V``."""
    name, sep, spec = text.partition("=")
    name, spec = name.strip(), spec.strip()
    if not sep or not name or not spec:
        raise ArgumentError(
            f"--vary {text!r}: expected NAME=LOW:HIGH:COUNT, NAME=LOW:HIGH or NAME=V1,V2,..."
        )
    textual = _kind_of(name)[0] == "material"
    if ":" in spec:
        parts = spec.split(":")
        if (
            textual
            or len(parts) not in (2, 3)
            or not all(re.fullmatch(_NUM, p.strip()) for p in parts)
        ):
            raise ArgumentError(f"--vary {text!r}: expected LOW:HIGH or LOW:HIGH:COUNT (numbers)")
        lo, hi = float(parts[0]), float(parts[1])
        if len(parts) == 2:
            return Parameter(name, (), lo, hi)
        count = float(parts[2])
        if count != int(count) or count < 1:
            raise ArgumentError(f"--vary {text!r}: COUNT must be a whole number >= 1")
        values = tuple(float(v) for v in np.linspace(lo, hi, int(count)))
        return Parameter(name, values, lo, hi)
    items = [p.strip() for p in spec.split(",") if p.strip()]
    if textual:
        return Parameter(name, tuple(items))
    values = []
    for p in items:
        if not re.fullmatch(_NUM, p) and p.lower() not in ("inf", "-inf"):
            raise ArgumentError(f"--vary {text!r}: {p!r} is not a number")
        values.append(float(p))
    return Parameter(name, tuple(values))


def grid_points(parameters: Sequence[Parameter]) -> list[dict[str, Any]]:
    """Every combination of the parameters' values, the first parameter varying slowest (as nested
    loops in the order given): a list of ``{name: value}``."""
    names = [p.name for p in parameters]
    return [dict(zip(names, combo)) for combo in itertools.product(*(p.grid() for p in parameters))]


def random_points(parameters: Sequence[Parameter], count: int, seed: int) -> list[dict[str, Any]]:
    """``count`` points drawn with ``numpy.random.default_rng(seed)``: each parameter in turn draws
    ``count`` values, uniform on ``[low, high)`` when it has a range, else picked among its values."""
    if count < 1:
        raise ArgumentError(f"--random: expected a count >= 1, got {count}")
    rng = np.random.default_rng(seed)
    cols: list[list[Any]] = []
    for p in parameters:
        if p.low is not None and p.high is not None:
            cols.append([float(v) for v in rng.uniform(p.low, p.high, size=count)])
        elif p.values:
            idx = rng.integers(len(p.values), size=count)
            cols.append([p.values[i] for i in idx])
        else:
            raise ArgumentError(f"--vary {p.name}: give a range or values")
    names = [p.name for p in parameters]
    return [dict(zip(names, row)) for row in zip(*cols)]


_LEN_A = re.compile(r"^[la](\d+)$")
_LEN_D = re.compile(r"^d(\d+)$")
_TOOL = re.compile(r"^tool_([xyz])$")
_MATERIAL = re.compile(r"^material(?:_(\d+))?$")
_DENSITY = re.compile(r"^density(?:_(\d+))?$")
_MASS_SCALE = re.compile(r"^mass_scale(?:_(\d+))?$")
_COM = re.compile(r"^com_([xyz])_(\d+)$")
_DRIVE = re.compile(r"^(viscous|coulomb)(?:_(\d+))?$")
_GAIN = re.compile(r"^(kp|kd|ki)(\d+)$")
_GAIN_SCALE = re.compile(r"^(kp|kd|ki)_scale$")


def _kind_of(name: str) -> tuple[str, Any]:
    """``(kind, detail)`` of a parameter name, without checking it against a robot."""
    if m := _LEN_A.match(name):
        return "dh_a", int(m.group(1))
    if m := _LEN_D.match(name):
        return "dh_d", int(m.group(1))
    if m := _TOOL.match(name):
        return "tool", "xyz".index(m.group(1))
    if name == "payload_mass":
        return "payload", None
    if m := _MATERIAL.match(name):
        return "material", int(m.group(1)) if m.group(1) else None
    if m := _DENSITY.match(name):
        return "density", int(m.group(1)) if m.group(1) else None
    if m := _MASS_SCALE.match(name):
        return "mass_scale", int(m.group(1)) if m.group(1) else None
    if m := _COM.match(name):
        return "com", ("xyz".index(m.group(1)), int(m.group(2)))
    if m := _DRIVE.match(name):
        return "drive", (m.group(1), int(m.group(2)) if m.group(2) else None)
    if m := _GAIN.match(name):
        return "gain", (m.group(1), int(m.group(2)))
    if m := _GAIN_SCALE.match(name):
        return "gain_scale", m.group(1)
    if name in ("noise", "noise_qd", "noise_seed"):
        return name, None
    return "unknown", None


#: Parameter kinds that change the robot (the rest change the controller or the options).
_ROBOT_KINDS = (
    "dh_a",
    "dh_d",
    "tool",
    "payload",
    "material",
    "density",
    "mass_scale",
    "com",
    "drive",
)


def parameter_names(robot: Robot) -> list[str]:
    """The parameter names that apply to ``robot`` (one example per family)."""
    n = robot.n
    out = []
    if robot.convention != "general":
        for k, row in enumerate(robot.dh, start=1):
            out.append(f"l{k}")
            if row.joint_type == "revolute":
                out.append(f"d{k}")
        out += [f"l{n + 1}", f"d{n + 1}"]
    out += ["tool_x", "tool_y", "tool_z", "payload_mass"]
    if any(not link.explicit for link in robot.links):
        out += ["material", "material_K", "density", "density_K"]
    out += ["mass_scale", "mass_scale_K", "com_x_K", "com_y_K", "com_z_K"]
    out += ["viscous", "viscous_K", "coulomb", "coulomb_K"]
    out += [f"kp{k}" for k in range(1, n + 1)] + [f"kd{k}" for k in range(1, n + 1)]
    out += ["kiK (pid)", "kp_scale", "kd_scale", "ki_scale", "noise", "noise_qd"]
    return out


def check_parameters(robot: Robot, names: Iterable[str], controller: str = "pd") -> None:
    """Raises :class:`ArgumentError` naming the first parameter that does not apply to ``robot``."""
    n = robot.n
    if not robot.has_inertia:
        raise ModelError(f"{robot.name}: sweeps simulate, so they need inertial parameters")
    seen = set()
    for name in names:
        if name in seen:
            raise ArgumentError(f"--vary {name}: given twice")
        seen.add(name)
        kind, detail = _kind_of(name)
        hint = f"; parameters of {robot.name}: {', '.join(parameter_names(robot))}"
        if kind == "unknown":
            import difflib

            close = difflib.get_close_matches(name, parameter_names(robot), n=1)
            dym = f" (did you mean {close[0]!r}?)" if close else ""
            raise ArgumentError(f"--vary {name}: unknown parameter{dym}{hint}")
        if kind in ("dh_a", "dh_d"):
            k = detail
            if robot.convention == "general":
                raise ArgumentError(f"--vary {name}: {robot.name} is a general chain: no DH table")
            if not 1 <= k <= n + 1:
                raise ArgumentError(f"--vary {name}: DH rows are 1..{n} (and {n + 1} for the tool)")
            if kind == "dh_d" and k <= n and robot.dh[k - 1].joint_type == "prismatic":
                raise ArgumentError(
                    f"--vary {name}: d of row {k} is the variable of prismatic joint {k} "
                    f"({robot.joint_names[k - 1]}), not a design length"
                )
        if kind in ("material", "density", "mass_scale") and detail is not None:
            if not 1 <= detail <= n:
                raise ArgumentError(f"--vary {name}: links are 1..{n}")
        if kind == "com" and not 1 <= detail[1] <= n:
            raise ArgumentError(f"--vary {name}: links are 1..{n}")
        if kind == "drive" and detail[1] is not None and not 1 <= detail[1] <= n:
            raise ArgumentError(f"--vary {name}: joints are 1..{n}")
        if kind in ("material", "density"):
            links = [detail] if detail else range(1, n + 1)
            if detail is None and all(robot.links[k - 1].explicit for k in links):
                raise ArgumentError(
                    f"--vary {name}: {robot.name}'s links give their mass properties as numbers, "
                    "so a material or density does not change them"
                )
            if detail is not None and robot.links[detail - 1].explicit:
                raise ArgumentError(
                    f"--vary {name}: link {detail} ({robot.links[detail - 1].name}) gives its mass "
                    "properties as numbers, so a material or density does not change it"
                )
        if kind == "gain":
            key, k = detail
            if not 1 <= k <= n:
                raise ArgumentError(f"--vary {name}: joints are 1..{n}")
            if key == "ki" and controller != "pid":
                raise ArgumentError(f"--vary {name}: only the pid controller has ki")
        if kind == "gain_scale" and detail == "ki" and controller != "pid":
            raise ArgumentError(f"--vary {name}: only the pid controller has ki")


# ----------------------------------------------------------------------------------------------------
# building the robot of a point


def _stretch(
    shapes: list[dict[str, Any]],
    start: np.ndarray,
    u: np.ndarray,
    length: float,
    delta: float,
    where: str,
    what: str,
) -> None:
    """In place: the shapes (model-file specs, SI, link frame) along the segment
    ``start + s u, 0 <= s <= length`` (m) when its far end moves by ``delta`` along ``u``. Shapes
    centred in the far half move with it; beams along ``u`` keep their near end and change length."""
    if length == 0.0 or delta == 0.0:
        return
    for k, s in enumerate(shapes):
        c = np.array(s.get("xyz", [0.0, 0.0, 0.0]), float)
        z = _design.rpy_to_matrix(s.get("rpy", [0.0, 0.0, 0.0]))[:, 2]
        long_key = (
            "length" if "length" in s else ("size" if s["kind"] in ("box", "hollow_box") else None)
        )
        if long_key is not None and abs(float(z @ u)) > 1 - 1e-9:
            half = 0.5 * (s["length"] if long_key == "length" else s["size"][2])
            ends = [c - half * z, c + half * z]
            far = [float((e - start) @ u) / length > 0.5 for e in ends]
            if far[0] == far[1]:  # the whole beam is on one side: it moves or stays, rigidly
                if far[0]:
                    s["xyz"] = [float(v) for v in c + delta * u]
                continue
            moved = [e + delta * u if f else e for e, f in zip(ends, far)]
            new_len = float((moved[1] - moved[0]) @ z)
            if new_len <= 1e-9:
                raise ModelError(
                    f"{where}.shape[{k}] ({s['kind']}): {what} leaves it a length of {new_len:.4g} m; "
                    "the link's other parts no longer fit"
                )
            c = 0.5 * (moved[0] + moved[1])
            if long_key == "length":
                s["length"] = new_len
            else:
                s["size"] = [float(s["size"][0]), float(s["size"][1]), new_len]
        elif float((c - start) @ u) / length > 0.5:
            c = c + delta * u
        s["xyz"] = [float(v) for v in c]


def _shapes_of(d: dict[str, Any], link: int) -> list[dict[str, Any]]:
    """The shape specs of link ``link`` (1-based; 0 is the base) in the model dict ``d``."""
    if link == 0:
        return d.setdefault("base_shape", [])
    return d["link"][link - 1].setdefault("shape", []) if "link" in d else []


def _set_length(d: dict[str, Any], n: int, kind: str, k: int, value: float, name: str) -> None:
    """Sets a DH ``a``/``d`` entry (or the tool offset for row n + 1) in the model dict, moving the
    carrying link's shapes consistently for a modified-DH table (see the module docstring)."""
    if k == n + 1:
        _set_tool(d, n, 0 if kind == "dh_a" else 2, value, name)
        return
    row = d["joint"][k - 1]
    key = "a" if kind == "dh_a" else "d"
    old = float(row[key])
    row[key] = float(value)
    if d["convention"] != "modified":
        return
    if kind == "dh_a":
        start, u = np.zeros(3), np.array([1.0, 0.0, 0.0])
    else:
        al = float(row["alpha"])
        start = np.array([float(row["a"]), 0.0, 0.0])
        u = np.array([0.0, -math.sin(al), math.cos(al)])
    where = f"link[{k - 2}]" if k > 1 else "base_shape"
    _stretch(
        _shapes_of(d, k - 1), start, u, old, float(value) - old, where, f"{name} = {value:g} m"
    )


def _set_tool(d: dict[str, Any], n: int, axis: int, value: float, name: str) -> None:
    tool = d.setdefault("tool", {"xyz": [0.0, 0.0, 0.0], "rpy": [0.0, 0.0, 0.0]})
    if "matrix" in tool:
        old = float(tool["matrix"][axis][3])
        tool["matrix"][axis][3] = float(value)
    else:
        xyz = [float(v) for v in tool.get("xyz", [0.0, 0.0, 0.0])]
        old = xyz[axis]
        xyz[axis] = float(value)
        tool["xyz"] = xyz
    u = np.zeros(3)
    u[axis] = 1.0
    _stretch(
        _shapes_of(d, n),
        np.zeros(3),
        u,
        old,
        float(value) - old,
        f"link[{n - 1}]",
        f"{name} = {value:g} m",
    )


def _set_material(d: dict[str, Any], n: int, link: int | None, key: str, value: Any) -> None:
    for k in [link] if link else range(1, n + 1):
        spec = d["link"][k - 1]
        if "mass" in spec:  # given as numbers: a material does not apply
            continue
        for s in spec.get("shape", []):
            if not s.get("inertial", True):
                continue
            s.pop("material", None)
            s.pop("density", None)
            s[key] = value if key == "material" else float(value)


def _set_drive(
    d: dict[str, Any], n: int, detail: tuple[str, int | None], value: float, name: str
) -> None:
    """Sets a friction coefficient (``viscous`` N s/m or N m s/rad, ``coulomb`` N or N m) of one joint
    or of all joints in the model description."""
    key, k = detail
    if not (math.isfinite(value) and value >= 0):
        raise ModelError(f"{name}: expected a friction coefficient >= 0, got {value}")
    for j in [k] if k else range(1, n + 1):
        d["joint"][j - 1][key] = value


def _with_links(robot: Robot, links: Sequence[Link]) -> Robot:
    return Robot(
        name=robot.name,
        convention=robot.convention,
        joints=robot.joints,
        links=links,
        tool=robot.tool,
        base=robot.base,
        gravity=robot.gravity_vector,
        description=robot.description,
        source=robot.source,
        units=robot.units,
        poses=robot.poses,
        gains=robot.gains,
        base_shapes=robot.base_shapes,
        materials=robot.materials,
        experiments=robot.experiments,
    )


def build_robot(base: Robot | Mapping[str, Any], params: Mapping[str, Any]) -> Robot:
    """The robot of one point: ``base`` (a robot, or its :meth:`~armlab.Robot.to_dict`) with the
    design parameters in ``params`` applied (see the module docstring; controller and option
    parameters are ignored here). Raises :class:`ModelError` when they give no valid robot."""

    base_dict = base.to_dict() if isinstance(base, Robot) else base
    n = len(base_dict["joint"])
    design = [(k, v) for k, v in params.items() if _kind_of(k)[0] in _ROBOT_KINDS]
    if not design:
        return base if isinstance(base, Robot) else _cached_robot(base_dict)
    dict_level = [
        (k, v)
        for k, v in design
        if _kind_of(k)[0] in ("dh_a", "dh_d", "tool", "material", "density", "drive")
    ]
    if dict_level:
        d = copy.deepcopy(dict(base_dict))
        for name, value in dict_level:
            kind, detail = _kind_of(name)
            if kind in ("dh_a", "dh_d"):
                _set_length(d, n, kind, detail, float(value), name)
            elif kind == "tool":
                _set_tool(d, n, detail, float(value), name)
            elif kind == "drive":
                _set_drive(d, n, detail, float(value), name)
            else:
                _set_material(d, n, detail, kind, value)
        robot = _cached_robot(d, f"<{d['name']} with {', '.join(k for k, _ in dict_level)}>")
    else:
        robot = base if isinstance(base, Robot) else _cached_robot(base_dict)
    scale = np.ones(robot.n)
    shift = np.zeros((robot.n, 3))
    for name, value in design:
        kind, detail = _kind_of(name)
        if kind == "mass_scale":
            v = float(value)
            if not (math.isfinite(v) and v > 0):
                raise ModelError(f"{name}: expected a factor > 0, got {v}")
            if detail is None:
                scale *= v
            else:
                scale[detail - 1] *= v
        elif kind == "com":
            shift[detail[1] - 1, detail[0]] += float(value)
    if (scale != 1).any() or (shift != 0).any():
        links = [
            Link(lk.name, lk.mass * f, lk.com + dc, lk.inertia * f, lk.shapes, True)
            for lk, f, dc in zip(robot.links, scale, shift)
        ]
        robot = _with_links(robot, links)
    for name, value in design:
        if name == "payload_mass":
            m = float(value)
            if m < 0 or not math.isfinite(m):
                raise ModelError(f"payload_mass: expected a mass >= 0 kg, got {m}")
            if m > 0:
                robot = robot.with_payload(m)
    return robot


_ROBOT_CACHE: dict[str, Robot] = {}


def _digest(obj: Any) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()


def _cached_robot(d: Mapping[str, Any], label: str | None = None) -> Robot:
    """The robot of a model dict, parsed once per process (the workers of a cluster keep theirs);
    ``label`` names it in error messages."""
    from armlab.io import toml as _toml

    key = _digest(d)
    robot = _ROBOT_CACHE.get(key)
    if robot is None:
        robot = _toml.parse(copy.deepcopy(dict(d)), label or f"<{d['name']}>")
        if len(_ROBOT_CACHE) > 64:
            _ROBOT_CACHE.clear()
        _ROBOT_CACHE[key] = robot
    return robot


# ----------------------------------------------------------------------------------------------------
# workspace volume

_VOLUME_CACHE: dict[str, float] = {}


def workspace_volume(
    robot: Robot, samples: int = 100_000, cell: float = 0.1, seed: int = 0
) -> float:
    """An estimate of the reachable workspace's volume (m^3) of the tool point P: ``samples`` joint
    vectors drawn uniformly within the limits (``robot.random_q(samples, seed=seed)``), one batch FK
    call, the positions binned into cubic cells of ``cell`` m, the occupied cells closed by one cell
    (a 3 x 3 x 3 morphological closing, which fills cells left empty only by sparse sampling), and
    the count of occupied cells times ``cell^3``. It converges slowly and is biased by about half a
    cell around the boundary: use it to compare designs sampled alike (as a sweep does), not as an
    absolute volume. For the PRRR arm: 9.4 m^3 (100,000 samples, 0.1 m cells); 8.1 m^3 with
    500,000 samples in 0.05 m cells."""
    from scipy import ndimage

    if samples <= 0:
        return math.nan
    key = _digest(
        [
            [list(r) for r in robot.dh] if robot.dh else None,
            robot.tool.tolist(),
            [[j.pre.tolist(), j.post.tolist()] for j in robot.joints],
            robot.limits.tolist(),
            samples,
            cell,
            seed,
        ]
    )
    if key in _VOLUME_CACHE:
        return _VOLUME_CACHE[key]
    qs = robot.random_q(samples, seed=seed)
    p = robot.fk(qs)[:, :3, 3]
    idx = np.floor(p / cell).astype(np.int64)
    idx -= idx.min(axis=0) - 1
    grid = np.zeros(tuple(idx.max(axis=0) + 2), dtype=bool)
    grid[tuple(idx.T)] = True
    grid = ndimage.binary_closing(grid, structure=np.ones((3, 3, 3), dtype=bool))
    vol = float(grid.sum()) * cell**3
    if len(_VOLUME_CACHE) > 256:
        _VOLUME_CACHE.clear()
    _VOLUME_CACHE[key] = vol
    return vol


# ----------------------------------------------------------------------------------------------------
# one chunk of points

AGGREGATES = (
    "objective",
    "settling_time",
    "overshoot_percent",
    "steady_state_error_rel",
    "rise_time",
    "peak_effort_ratio",
    "rms_effort_ratio",
    "saturation_fraction",
    "energy",
    "total_mass",
    "workspace_volume",
)
PER_JOINT = (
    "settling_time",
    "overshoot_percent",
    "steady_state_error",
    "rise_time",
    "peak_effort",
    "saturation_fraction",
)


def metric_columns(joint_names: Sequence[str]) -> list[str]:
    """The metric columns of a table, in order: the aggregates, then each per-joint metric."""
    return list(AGGREGATES) + [f"{m}_{j}" for m in PER_JOINT for j in joint_names]


def trajectory_metrics(
    robot: Robot, traj: Any, setup: Mapping[str, Any], objective: Objective
) -> tuple[dict[str, float], dict[str, float]]:
    """``(metrics, terms)`` of one run: the metric columns (see the module docstring) and the
    objective's aggregated terms."""
    m = step_metrics(traj, band=setup["band"], t_step=setup["t_step"])
    lim = robot.effort_limits
    tau = np.abs(traj.tau)
    finite = np.isfinite(lim)
    with np.errstate(divide="ignore", invalid="ignore"):
        sat = np.where(finite, (tau >= lim * (1 - 1e-9)).mean(axis=0), 0.0)
        rms = np.sqrt(np.mean(traj.tau**2, axis=0))
        rms_ratio = np.where(finite, rms / lim, 0.0)
        peak_ratio = np.where(finite, m.peak_effort / lim, np.nan)
        step = np.abs(m.step)
        active = step > 0
        window = setup["options"]["duration"] - setup["t_step"]
        per_joint = {
            "settling": np.minimum(m.settling_time, window) / window,
            "overshoot": np.nan_to_num(m.overshoot_percent, nan=0.0) / 100.0,
            "steady_state": np.abs(m.steady_state_error) / np.where(active, step, 1.0),
            "saturation": sat,
            "rise": np.minimum(np.nan_to_num(m.rise_time, nan=window), window) / window,
            "effort": rms_ratio,
            "tracking": m.tracking_rms / np.where(active, step, 1.0),
        }
    terms = objective.terms(per_joint, active)

    def worst(a: np.ndarray, mask: np.ndarray = active) -> float:
        v = a[mask]
        v = v[~np.isnan(v)]
        return float(v.max()) if v.size else math.nan

    out = {
        "objective": objective.value_of(terms),
        "settling_time": worst(m.settling_time),
        "overshoot_percent": worst(m.overshoot_percent),
        "steady_state_error_rel": worst(per_joint["steady_state"]),
        "rise_time": worst(m.rise_time),
        "peak_effort_ratio": worst(peak_ratio, finite),
        "rms_effort_ratio": worst(rms_ratio, finite),
        "saturation_fraction": worst(sat, np.ones(robot.n, bool)),
        "energy": float(m.energy.sum()),
    }
    for name, arr in (
        ("settling_time", m.settling_time),
        ("overshoot_percent", m.overshoot_percent),
        ("steady_state_error", m.steady_state_error),
        ("rise_time", m.rise_time),
        ("peak_effort", m.peak_effort),
        ("saturation_fraction", sat),
    ):
        for j, v in zip(robot.joint_names, arr):
            out[f"{name}_{j}"] = float(v)
    return out, terms


def _status(e: BaseException) -> str:
    if isinstance(e, NumericalError):
        return "diverged"
    if isinstance(e, (ArmlabError, ValueError)):
        return "invalid"
    return "error"


def _reason(e: BaseException) -> str:
    return f"{type(e).__name__}: {e}".replace("\n", " ")


def run_chunk(task: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Runs one chunk of points; the function a Dask worker runs. ``task``: ``robot`` (the base
    model's :meth:`~armlab.Robot.to_dict`), ``setup`` (:meth:`Experiment.resolve`), ``objective``
    (:meth:`Objective.to_dict`), ``points`` (a list of ``[index, {name: value}]``), ``workspace``
    (``{"samples", "cell", "seed"}``), ``seed`` (the noise seed) and ``threads`` (how many robots to
    simulate at once, default the number of cores). Returns one row (a dict) per point, in order:
    ``point``, ``status``, ``reason`` and the metric columns (no parameter columns)."""
    base = _cached_robot(task["robot"])
    setup = task["setup"]
    objective = Objective.from_dict(task["objective"])
    ws = task.get("workspace") or {"samples": 0, "cell": 0.1, "seed": 0}
    columns = metric_columns(base.joint_names)
    groups: dict[str, list[tuple[int, dict[str, Any]]]] = {}
    for index, params in task["points"]:
        design = {k: v for k, v in params.items() if _kind_of(k)[0] in _ROBOT_KINDS}
        sim = {k: params[k] for k in ("noise", "noise_qd", "noise_seed") if k in params}
        key = json.dumps([sorted(design.items()), sorted(sim.items())], default=str)
        groups.setdefault(key, []).append((int(index), dict(params)))

    def empty(index: int, status: str, reason: str) -> dict[str, Any]:
        row: dict[str, Any] = {"point": index, "status": status, "reason": reason}
        row.update({c: math.nan for c in columns})
        return row

    def run_group(members: list[tuple[int, dict[str, Any]]]) -> list[dict[str, Any]]:
        params0 = members[0][1]
        try:
            robot = build_robot(task["robot"], params0)
        except Exception as e:  # noqa: BLE001  (recorded, not raised: the sweep goes on)
            return [empty(i, _status(e), _reason(e)) for i, _ in members]
        opts = dict(setup["options"])
        opts["seed"] = int(params0.get("noise_seed", task.get("seed", 0)))
        for k in ("noise", "noise_qd"):
            if k in params0:
                opts[k] = float(params0[k])
        ctrls, ok_members, rows = [], [], {}
        for i, params in members:
            try:
                c = _controller(setup, params, robot.n)
                c.spec(robot)  # validates the gains
                ctrls.append(c)
                ok_members.append(i)
            except Exception as e:  # noqa: BLE001
                rows[i] = empty(i, _status(e), _reason(e))
        if ctrls:
            try:
                results = simulate_batch(robot, ctrls, _reference(setup), q0=setup["q0"], **opts)
            except Exception as e:  # noqa: BLE001
                results = [e] * len(ctrls)
            volume = math.nan
            if ws["samples"] > 0:
                try:
                    volume = workspace_volume(robot, ws["samples"], ws["cell"], ws["seed"])
                except Exception:  # noqa: BLE001
                    volume = math.nan
            total_mass = float(sum(lk.mass for lk in robot.links))
            for i, res in zip(ok_members, results):
                if isinstance(res, BaseException):
                    rows[i] = empty(i, _status(res), _reason(res))
                    continue
                try:
                    metrics, _ = trajectory_metrics(robot, res, setup, objective)
                except Exception as e:  # noqa: BLE001
                    rows[i] = empty(i, "error", _reason(e))
                    continue
                row = {"point": i, "status": "ok", "reason": ""}
                row.update({c: math.nan for c in columns})
                row.update(metrics)
                row["total_mass"] = total_mass
                row["workspace_volume"] = volume
                rows[i] = row
        return [rows[i] for i, _ in members]

    threads = int(task.get("threads") or os.cpu_count() or 1)
    group_list = list(groups.values())
    if len(group_list) > 1 and threads > 1:
        with ThreadPoolExecutor(max_workers=min(threads, len(group_list))) as ex:
            parts = list(ex.map(run_group, group_list))
    else:
        parts = [run_group(g) for g in group_list]
    by_index = {r["point"]: r for part in parts for r in part}
    return [by_index[int(i)] for i, _ in task["points"]]


# ----------------------------------------------------------------------------------------------------
# runners


@dataclass
class ChunkFailure:
    """A chunk that could not be run (its task failed after its retries, or its workers kept dying)."""

    reason: str


class LocalRunner:
    """Runs chunks on this machine, one after another; each chunk uses every core (see the module
    docstring). ``threads``: robots simulated at once within a chunk (default: the core count)."""

    name = "local"

    def __init__(self, threads: int | None = None) -> None:
        self.threads = threads
        self.workers = 1

    def imap(
        self, fn: Callable[[Any], Any], tasks: Sequence[Any]
    ) -> Iterator[tuple[int, Any | ChunkFailure]]:
        """Yields ``(task index, result)`` as each task finishes (here: in order)."""
        for i, t in enumerate(tasks):
            if self.threads is not None:
                t = {**t, "threads": self.threads}
            yield i, fn(t)

    def close(self) -> None:
        pass


class DaskRunner:
    """Submits chunks as tasks to a Dask distributed cluster (``pip install distributed``).

    ``address``: the scheduler (``tcp://host:8786``), or pass ``client`` (a ``distributed.Client``).
    ``retries``: how many times a task that raised is run again (Dask's ``retries``). A task whose
    worker dies is rescheduled on another worker by the scheduler, up to its
    ``distributed.scheduler.allowed-failures`` (3 by default); after that its chunk is recorded as
    ``lost``. Results come back as the tasks finish and are put in order by the caller."""

    name = "dask"

    def __init__(
        self,
        address: str | None = None,
        *,
        client: Any = None,
        retries: int = 2,
        timeout: float = 30.0,
    ) -> None:
        try:
            import distributed
        except ImportError:  # pragma: no cover - depends on the environment
            raise ArgumentError(
                "--dask needs the 'distributed' package: pip install 'armlab[dask]' "
                "(or pip install distributed)"
            ) from None
        self._distributed = distributed
        self._own = client is None
        if client is None:
            if not address:
                raise ArgumentError("DaskRunner: give a scheduler address or a client")
            try:
                client = distributed.Client(address, timeout=timeout)
            except (OSError, TimeoutError) as e:
                raise ArgumentError(f"--dask {address}: cannot reach the scheduler: {e}") from None
        self.client = client
        self.retries = int(retries)

    @property
    def workers(self) -> int:
        return max(1, len(self.client.scheduler_info().get("workers", {})))

    def imap(
        self, fn: Callable[[Any], Any], tasks: Sequence[Any]
    ) -> Iterator[tuple[int, Any | ChunkFailure]]:
        """Submits every task, then yields ``(task index, result)`` as each finishes."""
        tag = _digest([time.time_ns(), id(self)])[:10]
        futures = [
            self.client.submit(
                fn, t, key=f"armlab-chunk-{tag}-{i}", pure=False, retries=self.retries
            )
            for i, t in enumerate(tasks)
        ]
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for fut in self._distributed.as_completed(futures):
                i = index[fut.key]
                try:
                    yield i, fut.result()
                except Exception as e:  # noqa: BLE001  (a lost chunk is recorded, not raised)
                    yield i, ChunkFailure(_reason(e))
        finally:
            self.client.cancel([f for f in futures if not f.done()])

    def close(self) -> None:
        if self._own:
            self.client.close()


def make_runner(dask: str | Any | None = None, *, retries: int = 2) -> LocalRunner | DaskRunner:
    """:class:`LocalRunner` for None, else a :class:`DaskRunner` for a scheduler address or client."""
    if dask is None or dask == "":
        return LocalRunner()
    if isinstance(dask, (LocalRunner, DaskRunner)):
        return dask
    if isinstance(dask, str):
        return DaskRunner(dask, retries=retries)
    return DaskRunner(client=dask, retries=retries)


def run_points(
    robot: Robot,
    points: Sequence[Mapping[str, Any]],
    *,
    setup: Mapping[str, Any],
    objective: Objective,
    runner: LocalRunner | DaskRunner | None = None,
    chunk_size: int | None = None,
    seed: int = 0,
    workspace: Mapping[str, Any] | None = None,
    indices: Sequence[int] | None = None,
    progress: Callable[[int, int], None] | None = None,
    on_chunk: Callable[[list[dict[str, Any]]], None] | None = None,
) -> list[dict[str, Any]]:
    """Runs ``points`` (``{name: value}`` each) of ``robot`` under ``setup`` and returns their rows
    in order (see :func:`run_chunk`; each row also holds the point's parameters). ``chunk_size``:
    points per task (default: all in one chunk locally; about four chunks per worker on a
    cluster). ``on_chunk(rows)`` sees each chunk's rows as it finishes and ``progress(done,
    total)`` counts points."""
    runner = runner or LocalRunner()
    total = len(points)
    if total == 0:
        return []
    idx = list(range(total)) if indices is None else [int(i) for i in indices]
    if chunk_size is None:
        chunk_size = (
            total if runner.name == "local" else max(1, math.ceil(total / (4 * runner.workers)))
        )
    chunk_size = max(1, int(chunk_size))
    robot_dict = robot.to_dict()
    tasks = []
    for s in range(0, total, chunk_size):
        tasks.append(
            {
                "robot": robot_dict,
                "setup": dict(setup),
                "objective": objective.to_dict(),
                "points": [[idx[k], dict(points[k])] for k in range(s, min(s + chunk_size, total))],
                "workspace": dict(workspace or {"samples": 0, "cell": 0.1, "seed": seed}),
                "seed": int(seed),
            }
        )
    results: list[list[dict[str, Any]] | None] = [None] * len(tasks)
    done = 0
    for i, res in runner.imap(run_chunk, tasks):
        pts = tasks[i]["points"]
        if isinstance(res, ChunkFailure):
            res = [
                {
                    "point": k,
                    "status": "lost",
                    "reason": res.reason,
                    **{c: math.nan for c in metric_columns(robot.joint_names)},
                }
                for k, _ in pts
            ]
        rows = [{**params, **row} for (k, params), row in zip(pts, res)]
        results[i] = rows
        if on_chunk is not None:
            on_chunk(rows)
        done += len(rows)
        if progress is not None:
            progress(done, total)
    return [r for part in results for r in (part or [])]


# ----------------------------------------------------------------------------------------------------
# tables


def _cell(v: Any) -> str:
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return str(v)


def _typed(col: str, text: str, text_cols: set[str]) -> Any:
    if col == "point":
        return int(text)
    if col in text_cols:
        return text
    return float(text)


def _journal_path(out: Path) -> Path:
    return out if out.suffix.lower() == ".csv" else out.with_name(out.name + ".partial.csv")


def _read_csv_rows(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    """Header and complete rows of a CSV journal (a last line cut short by an interruption is
    dropped, and the file truncated to its last complete line)."""
    raw = path.read_bytes()
    if raw and not raw.endswith(b"\n"):
        raw = raw[: raw.rfind(b"\n") + 1]
        with open(path, "r+b") as f:
            f.truncate(len(raw))
    text = raw.decode()
    if not text.strip():
        return [], []
    reader = csv.reader(io.StringIO(text))
    header = next(reader)
    rows = [dict(zip(header, r)) for r in reader if len(r) == len(header)]
    return header, rows


def read_table(path: str | Path) -> dict[str, list[Any]]:
    """A results table (CSV or Parquet) as ``{column: values}``; numbers as floats (``point`` int)."""
    path = Path(path)
    if path.suffix.lower() in (".parquet", ".pq"):
        import pyarrow.parquet as pq

        return pq.read_table(path).to_pydict()
    header, rows = _read_csv_rows(path)
    text_cols = {"status", "reason", "sweep_id"}
    for c in header:
        if any(r[c] and not _looks_numeric(r[c]) for r in rows):
            text_cols.add(c)
    return {c: [_typed(c, r[c], text_cols) for r in rows] for c in header}


def _looks_numeric(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


@dataclass
class SweepResult:
    """The table of a sweep: ``columns`` and ``rows`` (dicts, one per point in point order, typed).
    ``parameters``: the varied names; ``path``: the results file (or None); ``sweep_id``: the hash
    of everything that defines the sweep; ``computed``/``skipped``: points run now / found done in
    the results file; ``elapsed`` (s); ``runner``: "local" or "dask"."""

    columns: list[str]
    rows: list[dict[str, Any]]
    parameters: list[str]
    path: Path | None = None
    sweep_id: str = ""
    computed: int = 0
    skipped: int = 0
    elapsed: float = 0.0
    runner: str = "local"
    setup: dict[str, Any] = field(default_factory=dict)

    def column(self, name: str) -> np.ndarray:
        """One column as an array (float for numbers, object for text)."""
        vals = [r[name] for r in self.rows]
        try:
            return np.array(vals, dtype=float)
        except (TypeError, ValueError):
            return np.array(vals, dtype=object)

    @property
    def failures(self) -> list[dict[str, Any]]:
        """The rows whose status is not ``ok``."""
        return [r for r in self.rows if r["status"] != "ok"]

    @property
    def rollouts_per_second(self) -> float:
        return self.computed / self.elapsed if self.elapsed > 0 else math.nan

    def plot(self, path: str | Path | None = None, **kw: Any) -> Any:
        """:func:`plot_sweep` of this table."""
        return plot_sweep(self, path, **kw)


def _write_table(
    path: Path, columns: list[str], rows: list[dict[str, Any]], text_cols: set[str]
) -> None:
    tmp = path.with_name(path.name + ".tmp")
    if path.suffix.lower() in (".parquet", ".pq"):
        import pyarrow as pa
        import pyarrow.parquet as pq

        arrays = {}
        for c in columns:
            vals = [r[c] for r in rows]
            if c == "point":
                arrays[c] = pa.array(vals, pa.int64())
            elif c in text_cols:
                arrays[c] = pa.array([str(v) for v in vals], pa.string())
            else:
                arrays[c] = pa.array([float(v) for v in vals], pa.float64())
        pq.write_table(pa.table(arrays), tmp)
    else:
        with open(tmp, "w", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(columns)
            for r in rows:
                w.writerow([_cell(r[c]) for c in columns])
    os.replace(tmp, path)


def run_sweep(
    robot: Robot | str,
    parameters: Sequence[Parameter | str],
    *,
    random: int | None = None,
    seed: int = 0,
    experiment: Experiment | None = None,
    objective: Objective | None = None,
    out: str | Path | None = None,
    resume: bool = False,
    overwrite: bool = False,
    runner: LocalRunner | DaskRunner | None = None,
    dask: str | Any | None = None,
    chunk_size: int | None = None,
    workspace_samples: int = 20_000,
    workspace_cell: float = 0.1,
    progress: Callable[[int, int], None] | None = None,
) -> SweepResult:
    """A grid sweep (or ``random`` points) over ``parameters`` (:class:`Parameter` or
    ``"NAME=..."`` texts, see :func:`parse_vary`), each point one ``experiment`` (default: the step
    experiment of the module docstring), scored by ``objective`` (default :class:`Objective`).

    ``out``: a ``.csv`` or ``.parquet`` results file, one row a point: ``point`` (its index), the
    parameters, ``status``, ``reason``, the metrics and ``sweep_id``. Finished chunks are appended to
    the CSV (for Parquet, to ``<out>.partial.csv``) as they complete, and the file is rewritten in
    point order at the end. An existing file is an error unless ``resume`` (run only the points not
    in it; rows ``lost`` are run again; the sweep must be the same: same ``sweep_id``) or
    ``overwrite``. ``runner`` (or ``dask``: a scheduler address or a ``distributed.Client``) chooses
    where to run; ``chunk_size``: points per chunk (default 32 locally, about four chunks per worker
    on a cluster). ``workspace_samples``, ``workspace_cell``: :func:`workspace_volume` per robot (0
    samples: no volume). ``progress(done, total)`` is called after each chunk."""
    t0 = time.perf_counter()
    robot = load(robot) if isinstance(robot, str) else robot
    params = [parse_vary(p) if isinstance(p, str) else p for p in parameters]
    experiment = experiment or Experiment()
    objective = objective or Objective()
    names = [p.name for p in params]
    check_parameters(robot, names, experiment.controller)
    points = random_points(params, random, seed) if random else grid_points(params)
    setup = experiment.resolve(robot)
    workspace = {
        "samples": int(workspace_samples),
        "cell": float(workspace_cell),
        "seed": int(seed),
    }
    text_params = {p.name for p in params if _kind_of(p.name)[0] == "material"}
    sweep_id = _digest(
        {
            "robot": robot.to_dict(),
            "setup": setup,
            "objective": objective.to_dict(),
            "parameters": [asdict(p) for p in params],
            "random": random,
            "seed": seed,
            "workspace": workspace,
            "points": len(points),
        }
    )[:16]
    columns = ["point", *names, "status", "reason", *metric_columns(robot.joint_names), "sweep_id"]
    text_cols = {"status", "reason", "sweep_id"} | text_params

    path = Path(out) if out is not None else None
    done_rows: dict[int, dict[str, Any]] = {}
    journal = None
    if path is not None:
        if path.suffix.lower() not in (".csv", ".parquet", ".pq"):
            raise ArgumentError(f"--out {path}: expected a .csv or .parquet file")
        path.parent.mkdir(parents=True, exist_ok=True)
        journal = _journal_path(path)
        existing = [p for p in dict.fromkeys((journal, path)) if p.exists()]
        if existing and not (resume or overwrite):
            raise ArgumentError(
                f"{existing[0]} exists: resume the sweep (--resume) or start again (--overwrite)"
            )
        if overwrite:
            for p in existing:
                p.unlink()
        elif resume:
            found: list[dict[str, Any]] = []
            if journal.exists():
                header, raw = _read_csv_rows(journal)
                if header and header != columns:
                    raise ArgumentError(f"{journal}: its columns are not those of this sweep")
                found = [{c: _typed(c, r[c], text_cols) for c in columns} for r in raw]
            elif path.exists():
                t = read_table(path)
                if list(t) != columns:
                    raise ArgumentError(f"{path}: its columns are not those of this sweep")
                found = [dict(zip(t, vals)) for vals in zip(*t.values())]
                # carry the finished rows into a journal so that new chunks can be appended
                _write_table(journal, columns, found, text_cols)
            for r in found:
                if r["sweep_id"] != sweep_id:
                    raise ArgumentError(
                        f"{path}: written by a different sweep (sweep_id {r['sweep_id']}, this one "
                        f"is {sweep_id}); use --overwrite or another --out"
                    )
                if r["status"] != "lost":
                    done_rows[int(r["point"])] = r
            if any(r["status"] == "lost" for r in found):
                _write_table(journal, columns, list(done_rows.values()), text_cols)
    todo = [i for i in range(len(points)) if i not in done_rows]

    def append(rows: list[dict[str, Any]]) -> None:
        for r in rows:
            r["sweep_id"] = sweep_id
        if journal is None:
            return
        new = not journal.exists() or journal.stat().st_size == 0
        with open(journal, "a", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            if new:
                w.writerow(columns)
            for r in rows:
                w.writerow([_cell(r[c]) for c in columns])
            f.flush()
            os.fsync(f.fileno())

    own_runner = runner is None
    runner = runner or make_runner(dask)
    if chunk_size is None:
        chunk_size = (
            32 if runner.name == "local" else max(1, math.ceil(len(todo) / (4 * runner.workers)))
        )
    skipped = len(points) - len(todo)

    def report(done: int, total: int) -> None:
        if progress is not None:
            progress(skipped + done, len(points))

    try:
        new_rows = run_points(
            robot,
            [points[i] for i in todo],
            setup=setup,
            objective=objective,
            runner=runner,
            chunk_size=chunk_size,
            seed=seed,
            workspace=workspace,
            indices=todo,
            progress=report,
            on_chunk=append,
        )
    finally:
        if own_runner:
            runner.close()
    for r in new_rows:
        r["sweep_id"] = sweep_id
        done_rows[int(r["point"])] = r
    rows = [{c: done_rows[i][c] for c in columns} for i in sorted(done_rows)]
    if path is not None:
        _write_table(path, columns, rows, text_cols)
        if journal is not None and journal != path and journal.exists():
            journal.unlink()
    return SweepResult(
        columns=columns,
        rows=rows,
        parameters=names,
        path=path,
        sweep_id=sweep_id,
        computed=len(todo),
        skipped=skipped,
        elapsed=time.perf_counter() - t0,
        runner=runner.name,
        setup=setup,
    )


# ----------------------------------------------------------------------------------------------------
# plots

_TITLES = {
    "settling_time": "settling time, slowest joint (s)",
    "peak_effort_ratio": "peak effort / limit, largest (1: saturated)",
    "rms_effort_ratio": "RMS effort / limit, largest",
    "saturation_fraction": "time at the effort limit (fraction)",
    "workspace_volume": "workspace volume (m$^3$)",
    "objective": "objective",
    "overshoot_percent": "overshoot, largest (%)",
    "steady_state_error_rel": "steady-state error / step, largest",
    "energy": "actuator energy (J)",
    "total_mass": "moving mass (kg)",
}
PLOT_METRICS = ("settling_time", "peak_effort_ratio", "saturation_fraction", "workspace_volume")


def plot_sweep(
    result: SweepResult | Mapping[str, Sequence[Any]],
    path: str | Path | None = None,
    *,
    x: str | None = None,
    y: str | None = None,
    metrics: Sequence[str] = PLOT_METRICS,
    parameters: Sequence[str] | None = None,
) -> Any:
    """Heat maps of ``metrics`` (default: settling time, peak effort ratio, time at the effort limit,
    workspace volume) over two parameters ``x``, ``y`` (default: the first two varied numeric
    parameters with more than one value) of a grid sweep: each cell the mean over the points with
    those two values (and any values of the other parameters), grey where no point is ``ok``, a
    cross where the arm never settled. One parameter gives curves; a random sweep gives scatter
    plots coloured by the metric. Returns the matplotlib Figure; saves it to ``path`` (PNG, SVG or
    PDF by suffix) when given."""
    from matplotlib.figure import Figure

    if isinstance(result, SweepResult):
        table = {c: [r[c] for r in result.rows] for c in result.columns}
        names = list(result.parameters)
    else:
        table = {k: list(v) for k, v in result.items()}
        names = list(parameters or [])
    ok = np.array([s == "ok" for s in table["status"]])

    def numeric(name: str) -> np.ndarray | None:
        try:
            return np.array(table[name], dtype=float)
        except (TypeError, ValueError):
            return None

    axes_names = [n for n in names if numeric(n) is not None and len(set(table[n])) > 1]
    x = x or (axes_names[0] if axes_names else None)
    y = y or next((n for n in axes_names if n != x), None)
    if x is None:
        raise ArgumentError("plot_sweep: no numeric parameter with more than one value to plot")
    metrics = [m for m in metrics if m in table]
    cols = min(len(metrics), 2)
    rows_n = math.ceil(len(metrics) / cols)
    fig = Figure(figsize=(5.2 * cols, 4.2 * rows_n), layout="constrained")
    xs = numeric(x)
    ys = numeric(y) if y is not None else None
    n_cells = np.unique(xs).size * (np.unique(ys).size if ys is not None else 1)
    grid = ys is not None and n_cells <= len(ok)
    for k, m in enumerate(metrics):
        ax = fig.add_subplot(rows_n, cols, k + 1)
        vals = np.where(ok, numeric(m), np.nan)
        title = _TITLES.get(m, m)
        if ys is None:
            ux = np.unique(xs)
            mean, never = [], []
            for u in ux:
                cell = vals[(xs == u) & ok]
                fin = cell[np.isfinite(cell)]
                mean.append(fin.mean() if fin.size else np.nan)
                never.append(bool(np.isinf(cell).any()))
            ax.plot(ux, mean, "o-")
            if any(never):
                ax.plot(
                    ux[never],
                    np.zeros(int(np.sum(never))),
                    "x",
                    color="crimson",
                    label="never settles",
                )
                ax.legend(loc="best", fontsize=7)
            ax.set_xlabel(_label(x))
            ax.set_ylabel(title)
        elif not grid:
            fin = np.isfinite(vals)
            sc = ax.scatter(xs[fin], ys[fin], c=vals[fin], s=18, cmap="viridis")
            if fin.any():
                fig.colorbar(sc, ax=ax)
            inf = np.isinf(vals)
            if inf.any():
                ax.plot(xs[inf], ys[inf], "x", color="crimson", ms=6, label="never settles")
                ax.legend(loc="upper right", fontsize=7)
            bad = ~ok
            if bad.any():
                ax.plot(xs[bad], ys[bad], ".", color="0.6", label="not ok")
            ax.set_xlabel(_label(x))
            ax.set_ylabel(_label(y))
        else:
            ux, uy = np.unique(xs), np.unique(ys)
            z = np.full((uy.size, ux.size), np.nan)
            never = np.zeros_like(z, dtype=bool)
            for i, u in enumerate(ux):
                for j, v in enumerate(uy):
                    sel = (xs == u) & (ys == v) & ok
                    if not sel.any():
                        continue
                    cell = vals[sel]
                    never[j, i] = bool(np.isinf(cell).any())
                    fin = cell[np.isfinite(cell)]
                    z[j, i] = fin.mean() if fin.size else np.nan
            ax.set_facecolor("0.85")
            if np.isfinite(z).any():
                mesh = ax.pcolormesh(
                    _edges(ux), _edges(uy), np.ma.masked_invalid(z), cmap="viridis", shading="flat"
                )
                fig.colorbar(mesh, ax=ax)
            else:
                e = (_edges(ux), _edges(uy))
                ax.set_xlim(e[0][0], e[0][-1])
                ax.set_ylim(e[1][0], e[1][-1])
            jj, ii = np.nonzero(never)
            if jj.size:
                ax.plot(ux[ii], uy[jj], "x", color="crimson", ms=7, label="never settles (inf)")
                ax.legend(loc="upper right", fontsize=7)
            ax.set_xlabel(_label(x))
            ax.set_ylabel(_label(y))
        ax.set_title(title, fontsize=10)
    if path is not None:
        p = Path(path)
        fig.savefig(p, dpi=130, format=(p.suffix.lower()[1:] or "png"), facecolor="white")
    return fig


def _label(name: str) -> str:
    """An axis label with the parameter's unit."""
    kind = _kind_of(name)[0]
    unit = {
        "dh_a": "m",
        "dh_d": "m",
        "tool": "m",
        "com": "m",
        "payload": "kg",
        "density": "kg/m$^3$",
        "noise": "m or rad",
        "noise_qd": "m/s or rad/s",
    }.get(kind)
    if kind == "gain":
        unit = "SI"
    return f"{name} ({unit})" if unit else name


def _edges(u: np.ndarray) -> np.ndarray:
    if u.size == 1:
        return np.array([u[0] - 0.5, u[0] + 0.5])
    mid = (u[1:] + u[:-1]) / 2
    return np.concatenate([[u[0] - (mid[0] - u[0])], mid, [u[-1] + (u[-1] - mid[-1])]])
