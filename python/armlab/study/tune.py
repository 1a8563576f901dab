"""Gain tuning by a real optimiser over batches of simulated step experiments.

:func:`tune_gains` searches the gains of a joint-space controller (PD by default) that minimise an
:class:`~armlab.study.sweep.Objective` of the step experiment (:class:`~armlab.study.sweep.Experiment`) with
differential evolution (``scipy.optimize.differential_evolution``, the default) or CMA-ES (the
``cma`` package). Every generation's candidates are simulated as one batch: one
:func:`armlab.simulate_batch` call on all cores here, or chunks of it as tasks on a Dask cluster.

>>> import armlab
>>> from armlab.sweep import Experiment
>>> from armlab.tune import tune_gains
>>> robot = armlab.load("prrr")
>>> res = tune_gains(robot, experiment=Experiment(duration=0.5), generations=2, population=10, seed=1)
>>> res.value <= res.initial_value
True

The objective (default ``settling + overshoot + steady_state + saturation``, each averaged over the
joints that move; see :class:`~armlab.study.sweep.Objective` for the exact terms) is

``J = mean_i min(t_s,i, W) / W + mean_i OS_i / 100 + mean_i |e_ss,i| / |S_i| + mean_i sat_i``

with ``t_s,i`` the 2 % settling time of joint i, ``W`` the time from the step to the end of the run,
``OS_i`` the overshoot in %, ``e_ss,i`` the error at the end of the run, ``S_i`` the step and
``sat_i`` the fraction of samples at which the joint's effort sits at its limit (the simulation
clamps efforts to the model's effort limits; this term keeps the tuned controller under them rather
than riding them). A diverging run scores 1000.

Search space: each gain as ``g = g0 * 10^x`` with ``g0`` the baseline gain (the model's, see
:class:`~armlab.study.sweep.Experiment`) and ``x`` in ``[log10(low), log10(high)]`` (default a factor of 10
either way), so the optimiser works on orders of magnitude; the baseline (``x = 0``) is always among
the first generation, so the result is never worse than the model's gains on this objective.

Reproducible: the same ``seed`` gives the same candidates, hence the same result, here or on a
cluster (differential evolution draws from ``numpy.random.default_rng(seed)``; CMA-ES is seeded with
``seed + 1``, because ``cma`` reads 0 as "from the clock", and the global NumPy random state that
``cma`` uses is restored afterwards).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from armlab.errors import ArgumentError
from armlab.io.load import load
from armlab.model.robot import Robot
from armlab.sim.metrics import StepMetrics, step_metrics
from armlab.sim.simulate import Trajectory, simulate
from armlab.study.sweep import (
    Experiment,
    Objective,
    _controller,
    _reference,
    make_runner,
    run_points,
    trajectory_metrics,
)

__all__ = ["METHODS", "TuneResult", "tune_gains", "plot_responses", "Objective", "Experiment"]

METHODS = ("de", "cmaes")


@dataclass
class TuneResult:
    """What :func:`tune_gains` found.

    ``gains`` / ``initial_gains``: ``{"kp": (n,), "kd": (n,)[, "ki": (n,)]}`` in SI, tuned and
    baseline; ``value`` / ``initial_value``: the objective J of each; ``terms`` /
    ``initial_terms``: J's weighted terms before weighting (``{term: value}``); ``metrics`` /
    ``initial_metrics``: :class:`~armlab.sim.metrics.StepMetrics` of each step response; ``history``:
    one dict per generation (``generation``, ``evaluations`` so far, ``best`` so far, ``median`` of
    the generation); ``evaluations``: rollouts run; ``generations``; ``elapsed`` (s, wall time of the
    search); ``method``, ``seed``, ``runner`` ("local" or "dask"); ``setup``: the resolved experiment."""

    robot: Robot
    controller_kind: str
    method: str
    objective: Objective
    setup: dict[str, Any]
    initial_gains: dict[str, np.ndarray]
    gains: dict[str, np.ndarray]
    initial_value: float
    value: float
    initial_terms: dict[str, float]
    terms: dict[str, float]
    initial_metrics: StepMetrics
    metrics: StepMetrics
    history: list[dict[str, float]] = field(default_factory=list)
    evaluations: int = 0
    generations: int = 0
    elapsed: float = 0.0
    seed: int = 0
    runner: str = "local"
    _trajectories: tuple[Trajectory, Trajectory] | None = field(default=None, repr=False)

    @property
    def controller(self) -> Any:
        """The tuned controller (an armlab controller object)."""
        return _controller(self.setup | {"gains": _lists(self.gains)}, {}, self.robot.n)

    @property
    def initial_controller(self) -> Any:
        """The baseline controller."""
        return _controller(self.setup | {"gains": _lists(self.initial_gains)}, {}, self.robot.n)

    @property
    def rollouts_per_second(self) -> float:
        return self.evaluations / self.elapsed if self.elapsed > 0 else math.nan

    def trajectories(self) -> tuple[Trajectory, Trajectory]:
        """The step responses ``(baseline, tuned)``, simulated once and kept."""
        if self._trajectories is None:
            self._trajectories = (
                _simulate(self.robot, self.setup, self.initial_controller),
                _simulate(self.robot, self.setup, self.controller),
            )
        return self._trajectories

    def plot(self, path: str | Path | None = None) -> Any:
        """:func:`plot_responses` of this result."""
        return plot_responses(self, path)

    def gains_toml(self) -> str:
        """The tuned gains as a model-file table (``[controller.<kind>]``) to paste into a model."""
        lines = [
            f"[controller.{self.controller_kind}]   # tuned: J = {self.value:.4g} "
            f"({self.objective.describe()})"
        ]
        for k, v in self.gains.items():
            lines.append(f"{k} = [{', '.join(repr(float(x)) for x in v)}]")
        return "\n".join(lines) + "\n"

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready summary (SI)."""
        return {
            "robot": self.robot.name,
            "controller": self.controller_kind,
            "method": self.method,
            "objective": self.objective.describe(),
            "seed": self.seed,
            "runner": self.runner,
            "initial": {
                "gains": _lists(self.initial_gains),
                "value": self.initial_value,
                "terms": self.initial_terms,
                "metrics": self.initial_metrics.as_dict(),
            },
            "tuned": {
                "gains": _lists(self.gains),
                "value": self.value,
                "terms": self.terms,
                "metrics": self.metrics.as_dict(),
            },
            "generations": self.generations,
            "evaluations": self.evaluations,
            "elapsed_s": self.elapsed,
            "rollouts_per_second": self.rollouts_per_second,
            "history": self.history,
            "experiment": {k: v for k, v in self.setup.items() if k != "gains"},
        }


def _lists(g: Mapping[str, Any]) -> dict[str, list[float]]:
    return {k: [float(x) for x in v] for k, v in g.items()}


def _simulate(robot: Robot, setup: Mapping[str, Any], controller: Any) -> Trajectory:
    opts = dict(setup["options"])
    opts.setdefault("seed", 0)
    return simulate(robot, controller, _reference(setup), q0=setup["q0"], **opts)


def _lhs(rng: np.random.Generator, count: int, dims: int) -> np.ndarray:
    """A Latin hypercube of ``count`` points in ``[0, 1)^dims``."""
    strata = np.argsort(rng.random((count, dims)), axis=0)
    return (strata + rng.random((count, dims))) / count


def tune_gains(
    robot: Robot | str,
    controller: str = "pd",
    *,
    reference: str = "step",
    objective: Objective | str | None = None,
    experiment: Experiment | None = None,
    method: str = "de",
    generations: int = 20,
    population: int | None = None,
    bounds: tuple[float, float] = (0.1, 10.0),
    seed: int = 0,
    runner: Any = None,
    dask: str | Any | None = None,
    chunk_size: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> TuneResult:
    """Tunes the gains of ``controller`` (``"pd"``, ``"pd_gravity"``, ``"pid"`` or
    ``"computed_torque"``) for ``robot`` on the step experiment (``reference="step"``, or
    ``"quintic"``; other settings in ``experiment``, whose controller and reference these two
    override) by minimising ``objective`` (an :class:`~armlab.study.sweep.Objective` or its text form;
    see the module docstring for the default).

    ``method``: ``"de"`` (differential evolution, best1bin, mutation 0.5..1, recombination 0.7,
    deferred updating, no polishing) or ``"cmaes"`` (CMA-ES, step size a quarter of the range).
    ``generations``: iterations after the first population; ``population``: candidates per
    generation (default ``max(10, 4 * dims)`` for DE, CMA-ES's ``4 + 3 ln(dims)``), with ``dims``
    the number of gains. ``bounds``: ``(low, high)`` factors on every baseline gain. ``runner`` or
    ``dask`` (a scheduler address or client): where the rollouts run (see :mod:`armlab.sweep`);
    ``chunk_size``: candidates per Dask task. ``progress(generation, generations)`` after each
    generation. Returns a :class:`TuneResult`."""
    from scipy.optimize import differential_evolution

    t0 = time.perf_counter()
    robot = load(robot) if isinstance(robot, str) else robot
    if method not in METHODS:
        raise ArgumentError(f"method: expected one of {METHODS}, got {method!r}")
    if isinstance(objective, str) or objective is None:
        objective = Objective.parse(objective)
    base = experiment or Experiment()
    exp = Experiment(**{**base.to_dict(), "controller": controller, "reference": reference})
    setup = exp.resolve(robot)
    lo_f, hi_f = (float(b) for b in bounds)
    if not (0 < lo_f < hi_f and math.isfinite(hi_f)):
        raise ArgumentError(f"bounds: expected 0 < low < high factors, got {bounds}")
    families = list(setup["gains"])  # kp, (ki,) kd
    g0 = {k: np.array(v, float) for k, v in setup["gains"].items()}
    for k, v in g0.items():
        if (v <= 0).any():
            raise ArgumentError(
                f"{k}: the baseline gains must be > 0 to search around them, got {v.tolist()}"
            )
    n = robot.n
    dims = len(families) * n
    lo, hi = math.log10(lo_f), math.log10(hi_f)
    generations = int(generations)
    if generations < 0:
        raise ArgumentError(f"generations: expected >= 0, got {generations}")
    own = runner is None
    runner = runner or make_runner(dask)

    def gains_of(x: np.ndarray) -> dict[str, np.ndarray]:
        return {k: g0[k] * 10.0 ** x[j * n : (j + 1) * n] for j, k in enumerate(families)}

    def point_of(x: np.ndarray) -> dict[str, float]:
        g = gains_of(x)
        return {f"{k}{i + 1}": float(g[k][i]) for k in families for i in range(n)}

    state = {"evaluations": 0, "generation": 0, "best": math.inf, "best_x": np.zeros(dims)}
    history: list[dict[str, float]] = []

    def evaluate(xs: np.ndarray) -> np.ndarray:
        """One generation: (P, dims) -> (P,) objective values, one batch of P rollouts."""
        xs = np.clip(np.atleast_2d(xs), lo, hi)
        rows = run_points(
            robot,
            [point_of(x) for x in xs],
            setup=setup,
            objective=objective,
            runner=runner,
            chunk_size=chunk_size,
            seed=0,
        )
        f = np.array([r["objective"] if r["status"] == "ok" else objective.failure for r in rows])
        f = np.where(np.isfinite(f), f, objective.failure)
        state["evaluations"] += len(f)
        k = int(np.argmin(f))
        if f[k] < state["best"]:
            state["best"], state["best_x"] = float(f[k]), xs[k].copy()
        history.append(
            {
                "generation": state["generation"],
                "evaluations": state["evaluations"],
                "best": state["best"],
                "median": float(np.median(f)),
            }
        )
        if progress is not None:
            progress(state["generation"], generations)
        state["generation"] += 1
        return f

    try:
        if method == "de":
            rng = np.random.default_rng(seed)
            size = max(10, 4 * dims) if population is None else int(population)
            if size < 5:
                raise ArgumentError(f"population: differential evolution needs >= 5, got {size}")
            init = lo + (hi - lo) * _lhs(rng, size, dims)
            init[0] = 0.0  # the baseline gains
            differential_evolution(
                lambda x: evaluate(x.T),
                bounds=[(lo, hi)] * dims,
                maxiter=generations,
                init=init,
                tol=0.0,
                atol=0.0,
                mutation=(0.5, 1.0),
                recombination=0.7,
                polish=False,
                vectorized=True,
                updating="deferred",
                rng=rng,
            )
        else:
            import cma

            saved = np.random.get_state()  # noqa: NPY002  (cma seeds the global state)
            try:
                opts = {
                    "seed": int(seed) + 1,
                    "bounds": [lo, hi],
                    "maxiter": max(generations, 1),
                    "verbose": -9,
                    "tolfun": 0.0,
                    "tolfunhist": 0.0,
                    "tolx": 1e-12,
                }
                if population is not None:
                    opts["popsize"] = int(population)
                es = cma.CMAEvolutionStrategy(np.zeros(dims), 0.25 * (hi - lo), opts)
                first = True
                while not es.stop():
                    xs = np.array(es.ask())
                    if first:  # the baseline joins the first generation's batch
                        f = evaluate(np.vstack([np.zeros(dims), xs]))[1:]
                        first = False
                    else:
                        f = evaluate(xs)
                    es.tell(list(xs), f.tolist())
            finally:
                np.random.set_state(saved)  # noqa: NPY002
    finally:
        if own:
            runner.close()
    elapsed = time.perf_counter() - t0
    best_gains = gains_of(state["best_x"])
    result_trajs = (
        _simulate(robot, setup, _controller(setup, {}, n)),
        _simulate(robot, setup, _controller(setup | {"gains": _lists(best_gains)}, {}, n)),
    )
    (m0, t0_terms), (m1, t1_terms) = (
        trajectory_metrics(robot, tr, setup, objective) for tr in result_trajs
    )
    return TuneResult(
        robot=robot,
        controller_kind=controller,
        method=method,
        objective=objective,
        setup=setup,
        initial_gains=g0,
        gains=best_gains,
        initial_value=m0["objective"],
        value=m1["objective"],
        initial_terms=t0_terms,
        terms=t1_terms,
        initial_metrics=step_metrics(result_trajs[0], band=setup["band"], t_step=setup["t_step"]),
        metrics=step_metrics(result_trajs[1], band=setup["band"], t_step=setup["t_step"]),
        history=history,
        evaluations=state["evaluations"],
        generations=max(0, state["generation"] - 1),
        elapsed=elapsed,
        seed=seed,
        runner=runner.name,
        _trajectories=result_trajs,
    )


def plot_responses(result: TuneResult, path: str | Path | None = None) -> Any:
    """The step responses before (left) and after tuning (right): one row per joint (position and
    reference against time, m or rad), and a last row with every joint's effort as a fraction of its
    limit. Returns the matplotlib Figure; saves it to ``path`` (PNG, SVG or PDF by suffix)."""
    from matplotlib.figure import Figure

    before, after = result.trajectories()
    robot = result.robot
    n = robot.n
    fig = Figure(figsize=(11, 2.1 * (n + 1)), layout="constrained")
    axes = fig.subplots(n + 1, 2, sharex=True, squeeze=False)
    titles = (
        f"before: J = {result.initial_value:.3g}",
        f"after ({result.method}): J = {result.value:.3g}",
    )
    limits = np.where(np.isfinite(robot.effort_limits), robot.effort_limits, np.nan)
    for col, (traj, title) in enumerate(zip((before, after), titles)):
        for i in range(n):
            ax = axes[i, col]
            unit = "m" if robot.joint_types[i] == "prismatic" else "rad"
            ax.plot(traj.t, traj.q_ref[:, i], "--", color="0.4", lw=1, label="reference")
            ax.plot(traj.t, traj.q[:, i], color=f"C{i}", lw=1.5, label=robot.joint_names[i])
            ax.set_ylabel(f"{robot.joint_names[i]} ({unit})")
            ax.grid(alpha=0.3)
            if i == 0:
                ax.set_title(title, fontsize=10)
        ax = axes[n, col]
        for i in range(n):
            ax.plot(
                traj.t, traj.tau[:, i] / limits[i], color=f"C{i}", lw=1, label=robot.joint_names[i]
            )
        ax.axhline(1, color="crimson", lw=0.8, ls=":")
        ax.axhline(-1, color="crimson", lw=0.8, ls=":")
        ax.set_ylabel("effort / limit")
        ax.set_xlabel("t (s)")
        ax.grid(alpha=0.3)
        if col == 1:
            ax.legend(fontsize=7, ncol=n, loc="lower right")
    if path is not None:
        p = Path(path)
        fig.savefig(p, dpi=130, format=(p.suffix.lower()[1:] or "png"), facecolor="white")
    return fig
