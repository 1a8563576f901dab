"""The ``armlab tune``, ``armlab sweep`` and ``armlab montecarlo`` commands.

    armlab tune prrr --controller pd --reference step --objective settling=1,overshoot=1,sse=1
    armlab sweep prrr --vary l3=0.3:0.7:9 --vary payload_mass=0:5:6 --duration 2 --seed 3 \\
        --out results.csv
    armlab montecarlo prrr --samples 200 --mass 0.1 --noise 1e-4

``register(app)`` adds them to a Typer app (the main ``armlab`` command calls it). Each prints
tables by default and JSON with ``--json``; ``--dask tcp://host:8786`` runs the rollouts on a Dask
cluster. Units are SI.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["register", "tune", "sweep", "montecarlo"]

console = Console(width=max(Console().width, 120))
_ROBOT_HELP = "A bundled model name (e.g. prrr) or a .toml/.urdf path."


def _fail(msg: str) -> None:
    Console(stderr=True).print(f"[bold red]error:[/] {escape(msg)}", highlight=False)
    raise typer.Exit(2)


def _load(robot: str) -> Any:
    import armlab

    try:
        return armlab.load(robot)
    except armlab.ArmlabError as e:
        _fail(str(e))


def _json(obj: Any) -> None:
    def default(o: Any) -> Any:
        if isinstance(o, np.ndarray):
            return o.tolist()
        if isinstance(o, (np.floating, np.integer)):
            return o.item()
        if isinstance(o, Path):
            return str(o)
        raise TypeError(type(o).__name__)

    sys.stdout.write(json.dumps(obj, indent=2, default=default, allow_nan=True) + "\n")


def _num(v: Any, digits: int = 4) -> str:
    if v is None:
        return ""
    if isinstance(v, str):
        return v
    v = float(v)
    if math.isnan(v):
        return "n/a"
    if math.isinf(v):
        return "never" if v > 0 else "-inf"
    return f"{v:.{digits}g}"


def _floats(text: str | None, what: str) -> list[float] | None:
    if text is None:
        return None
    try:
        return [float(x) for x in text.replace(",", " ").split()]
    except ValueError:
        _fail(f"{what}: expected numbers separated by commas, got {text!r}")
    return None


def _range(text: str, what: str) -> tuple[float, float]:
    parts = text.split(":")
    try:
        if len(parts) == 1:
            return float(parts[0]), float(parts[0])
        if len(parts) == 2:
            return float(parts[0]), float(parts[1])
    except ValueError:
        pass
    _fail(f"{what}: expected LOW:HIGH, got {text!r}")
    return (0.0, 0.0)


class _Progress:
    """A rich progress bar on stderr (nothing when the output is JSON)."""

    def __init__(self, label: str, enabled: bool) -> None:
        self.enabled = enabled
        self.label = label
        self.bar: Any = None
        self.task: Any = None

    def __enter__(self) -> _Progress:
        if self.enabled:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

            self.bar = Progress(
                "[progress.description]{task.description}",
                BarColumn(),
                MofNCompleteColumn(),
                TimeElapsedColumn(),
                console=Console(stderr=True),
                transient=True,
            )
            self.bar.__enter__()
            self.task = self.bar.add_task(self.label, total=None)
        return self

    def __call__(self, done: int, total: int) -> None:
        if self.bar is not None:
            self.bar.update(self.task, completed=done, total=total)

    def __exit__(self, *exc: Any) -> None:
        if self.bar is not None:
            self.bar.__exit__(*exc)


def _runner(dask: str | None, retries: int) -> Any:
    from armlab.study.sweep import make_runner

    try:
        return make_runner(dask, retries=retries)
    except Exception as e:  # noqa: BLE001
        _fail(str(e))


_Dask = Annotated[
    str | None,
    typer.Option(
        "--dask",
        help="Run the rollouts on a Dask cluster at this scheduler address (tcp://host:8786); "
        "needs the 'distributed' package.",
    ),
]
_Retries = Annotated[int, typer.Option(help="Dask retries of a chunk whose task fails.")]
_Json = Annotated[bool, typer.Option("--json", help="Print JSON instead of tables.")]
_Duration = Annotated[float, typer.Option(help="Length of each simulated run, s.")]
_Dt = Annotated[float, typer.Option(help="Physics and control step, s.")]
_Integrator = Annotated[str, typer.Option(help="semi_implicit_euler, rk4 or dopri5.")]
_StepFraction = Annotated[
    float,
    typer.Option(help="The default step: this fraction of each joint's range, from the home pose."),
]
_Controller = Annotated[str, typer.Option(help="pd, pd_gravity, pid or computed_torque.")]
_Reference = Annotated[str, typer.Option(help="step, or quintic (a minimum-jerk move).")]
_Objective = Annotated[
    str,
    typer.Option(
        help="TERM=WEIGHT,... over settling, overshoot, steady_state (sse), saturation, rise, "
        "effort, tracking; add aggregate=max for the worst joint instead of the mean."
    ),
]


def _experiment(**kw: Any) -> Any:
    from armlab.study.sweep import Experiment

    return Experiment(**{k: v for k, v in kw.items() if v is not None})


# ----------------------------------------------------------------------------------------------------
# tune


def tune(
    robot: Annotated[str, typer.Argument(help=_ROBOT_HELP)],
    controller: _Controller = "pd",
    reference: _Reference = "step",
    objective: _Objective = "default",
    method: Annotated[str, typer.Option(help="de (differential evolution) or cmaes.")] = "de",
    generations: Annotated[int, typer.Option(help="Generations after the first.")] = 20,
    population: Annotated[
        int | None, typer.Option(help="Candidates per generation (one batch).")
    ] = None,
    search_range: Annotated[
        str,
        typer.Option("--range", help="LOW:HIGH factors on every baseline gain searched."),
    ] = "0.1:10",
    seed: Annotated[int, typer.Option(help="Seed of the optimiser.")] = 0,
    duration: _Duration = 2.0,
    dt: _Dt = 1e-3,
    integrator: _Integrator = "rk4",
    step_fraction: _StepFraction = 0.1,
    dask: _Dask = None,
    retries: _Retries = 2,
    chunk_size: Annotated[int | None, typer.Option(help="Candidates per Dask task.")] = None,
    plot: Annotated[
        Path | None,
        typer.Option(help="Step responses before and after (PNG/SVG); default tune-ROBOT.png."),
    ] = None,
    no_plot: Annotated[bool, typer.Option("--no-plot", help="Write no picture.")] = False,
    save_gains: Annotated[
        Path | None, typer.Option(help="Write the tuned gains as a [controller.*] TOML table.")
    ] = None,
    as_json: _Json = False,
) -> None:
    """Tune controller gains on the step experiment with a real optimiser (differential evolution
    or CMA-ES), each generation simulated as one batch; prints the gains and metrics before and
    after, and plots the step responses side by side."""
    import armlab
    from armlab.study.tune import tune_gains

    r = _load(robot)
    lo, hi = _range(search_range, "--range")
    runner = _runner(dask, retries)
    try:
        exp = _experiment(
            duration=duration, dt=dt, integrator=integrator, step_fraction=step_fraction
        )
        with _Progress(f"tuning {r.name} ({method})", not as_json) as prog:
            res = tune_gains(
                r,
                controller,
                reference=reference,
                objective=objective,
                experiment=exp,
                method=method,
                generations=generations,
                population=population,
                bounds=(lo, hi),
                seed=seed,
                runner=runner,
                chunk_size=chunk_size,
                progress=prog,
            )
    except armlab.ArmlabError as e:
        _fail(str(e))
    finally:
        runner.close()
    picture = None
    if not no_plot:
        picture = plot or Path(f"tune-{r.name}.png")
        res.plot(picture)
    if save_gains is not None:
        save_gains.write_text(res.gains_toml())
    if as_json:
        out = res.to_dict()
        out["plot"] = str(picture) if picture else None
        _json(out)
        return
    _print_tune(res, picture, save_gains)


def _print_tune(res: Any, picture: Path | None, save_gains: Path | None) -> None:
    from armlab.sim.metrics import StepMetrics

    r = res.robot
    console.rule(f"[bold]armlab tune: {r.name}, {res.controller_kind}, {res.method}")
    console.print(f"objective: {escape(res.objective.describe())}", highlight=False)
    t = Table(title="gains (SI)", title_justify="left")
    t.add_column("joint")
    for k in res.gains:
        t.add_column(f"{k} before", justify="right")
        t.add_column(f"{k} after", justify="right")
    for i, name in enumerate(r.joint_names):
        cells = []
        for k in res.gains:
            cells += [_num(res.initial_gains[k][i], 5), _num(res.gains[k][i], 5)]
        t.add_row(name, *cells)
    console.print(t)
    for label, m in (("before", res.initial_metrics), ("after", res.metrics)):
        mt = Table(title=f"step response {label}", title_justify="left")
        for h in StepMetrics.HEADER:
            mt.add_column(h, justify="left" if h == "joint" else "right")
        for row in m.rows():
            mt.add_row(*row)
        console.print(mt)
    ot = Table(title="objective J (lower is better)", title_justify="left")
    ot.add_column("term")
    ot.add_column("weight", justify="right")
    ot.add_column("before", justify="right")
    ot.add_column("after", justify="right")
    for term, w in res.objective.weights:
        ot.add_row(term, _num(w), _num(res.initial_terms[term]), _num(res.terms[term]))
    ot.add_row("[bold]J", "", f"[bold]{_num(res.initial_value)}", f"[bold]{_num(res.value)}")
    console.print(ot)
    console.print(
        f"{res.generations + 1} generations, {res.evaluations} rollouts in {res.elapsed:.2f} s "
        f"({res.rollouts_per_second:.0f} rollouts/s, {res.runner}); seed {res.seed}",
        highlight=False,
    )
    if picture:
        console.print(f"step responses: {picture}", highlight=False)
    if save_gains:
        console.print(f"tuned gains: {save_gains}", highlight=False)


# ----------------------------------------------------------------------------------------------------
# sweep


def sweep(
    robot: Annotated[str, typer.Argument(help=_ROBOT_HELP)],
    vary: Annotated[
        list[str],
        typer.Option(
            "--vary",
            help="NAME=LOW:HIGH:COUNT (a grid axis), NAME=V1,V2,... or NAME=LOW:HIGH (with "
            "--random). Names: lK/aK, dK (DH a, d of row K; K = n+1: the tool offset), tool_x|y|z, "
            "payload_mass, material[_K], density[_K], mass_scale[_K], kpK, kdK, kiK, kp_scale, "
            "kd_scale, noise. Repeat for more axes.",
        ),
    ],
    random: Annotated[
        int | None, typer.Option(help="Draw this many random points instead of a grid.")
    ] = None,
    seed: Annotated[
        int, typer.Option(help="Seed of the random points, the noise, the workspace.")
    ] = 0,
    duration: _Duration = 2.0,
    dt: _Dt = 1e-3,
    integrator: _Integrator = "rk4",
    step_fraction: _StepFraction = 0.1,
    controller: _Controller = "pd",
    reference: _Reference = "step",
    objective: _Objective = "default",
    out: Annotated[
        Path | None, typer.Option(help="Results table: .csv or .parquet (one row a point).")
    ] = None,
    resume: Annotated[bool, typer.Option(help="Continue the sweep in --out.")] = False,
    overwrite: Annotated[bool, typer.Option(help="Replace an existing --out.")] = False,
    plot: Annotated[
        Path | None, typer.Option(help="Heat maps (PNG/SVG); default: --out with .png.")
    ] = None,
    no_plot: Annotated[bool, typer.Option("--no-plot", help="Write no picture.")] = False,
    workspace_samples: Annotated[
        int, typer.Option(help="Joint samples for each workspace volume (0: none).")
    ] = 20_000,
    workspace_cell: Annotated[float, typer.Option(help="Workspace voxel size, m.")] = 0.1,
    dask: _Dask = None,
    retries: _Retries = 2,
    chunk_size: Annotated[int | None, typer.Option(help="Points per chunk (task).")] = None,
    as_json: _Json = False,
) -> None:
    """Sweep design parameters and gains (a grid or random points), one simulated step experiment
    per point; writes the table (CSV or Parquet) and heat maps of settling time, peak effort, time
    at the effort limit and workspace volume."""
    import armlab
    from armlab.study.sweep import Objective, run_sweep

    r = _load(robot)
    if not vary:
        _fail("give at least one --vary NAME=...")
    runner = _runner(dask, retries)
    try:
        exp = _experiment(
            duration=duration,
            dt=dt,
            integrator=integrator,
            controller=controller,
            reference=reference,
            step_fraction=step_fraction,
        )
        with _Progress(f"sweep of {r.name}", not as_json) as prog:
            res = run_sweep(
                r,
                vary,
                random=random,
                seed=seed,
                experiment=exp,
                objective=Objective.parse(objective),
                out=out,
                resume=resume,
                overwrite=overwrite,
                runner=runner,
                chunk_size=chunk_size,
                workspace_samples=workspace_samples,
                workspace_cell=workspace_cell,
                progress=prog,
            )
    except armlab.ArmlabError as e:
        _fail(str(e))
    finally:
        runner.close()
    picture = None
    if not no_plot and (plot is not None or out is not None):
        picture = plot or out.with_suffix(".png")
        try:
            res.plot(picture)
        except armlab.ArmlabError as e:
            Console(stderr=True).print(f"[yellow]no plot:[/] {escape(str(e))}", highlight=False)
            picture = None
    if as_json:
        _json(
            {
                "robot": r.name,
                "sweep_id": res.sweep_id,
                "points": len(res.rows),
                "computed": res.computed,
                "skipped": res.skipped,
                "elapsed_s": res.elapsed,
                "runner": res.runner,
                "out": res.path,
                "plot": picture,
                "columns": res.columns,
                "rows": res.rows,
            }
        )
        return
    _print_sweep(res, picture)


_SHOWN = (
    "settling_time",
    "overshoot_percent",
    "steady_state_error_rel",
    "peak_effort_ratio",
    "saturation_fraction",
    "workspace_volume",
    "objective",
)


def _print_sweep(res: Any, picture: Path | None, limit: int = 30) -> None:
    console.rule(f"[bold]armlab sweep: {len(res.rows)} points")
    t = Table(
        title=f"results{' (first ' + str(limit) + ')' if len(res.rows) > limit else ''}",
        title_justify="left",
    )
    t.add_column("point", justify="right")
    for name in res.parameters:
        t.add_column(name, justify="right", min_width=len(name), no_wrap=True)
    t.add_column("status")
    heads = {
        "settling_time": "settling (s)",
        "overshoot_percent": "overshoot (%)",
        "steady_state_error_rel": "ss error / step",
        "peak_effort_ratio": "peak / limit",
        "saturation_fraction": "at limit",
        "workspace_volume": "workspace (m^3)",
        "objective": "J",
    }
    for m in _SHOWN:
        t.add_column(heads[m], justify="right")
    for row in res.rows[:limit]:
        status = row["status"] if row["status"] == "ok" else f"[red]{row['status']}"
        t.add_row(
            str(row["point"]),
            *(_num(row[p]) for p in res.parameters),
            status,
            *(_num(row[m]) for m in _SHOWN),
        )
    console.print(t)
    fails = res.failures
    if fails:
        ft = Table(title=f"{len(fails)} points not ok", title_justify="left")
        ft.add_column("point", justify="right")
        ft.add_column("status")
        ft.add_column("reason")
        for row in fails[:10]:
            ft.add_row(str(row["point"]), row["status"], escape(row["reason"][:160]))
        console.print(ft)
    console.print(
        f"{res.computed} points simulated, {res.skipped} found done, in {res.elapsed:.2f} s "
        f"({res.rollouts_per_second:.0f} points/s, {res.runner}); sweep_id {res.sweep_id}",
        highlight=False,
    )
    if res.path:
        console.print(f"table: {res.path}", highlight=False)
    if picture:
        console.print(f"heat maps: {picture}", highlight=False)


# ----------------------------------------------------------------------------------------------------
# montecarlo


def montecarlo(
    robot: Annotated[str, typer.Argument(help=_ROBOT_HELP)],
    samples: Annotated[int, typer.Option(help="Perturbed runs.")] = 100,
    mass: Annotated[
        float, typer.Option(help="Relative spread of each link's mass and inertia.")
    ] = 0.1,
    com: Annotated[float, typer.Option(help="Largest shift of each CoM coordinate, m.")] = 0.0,
    payload: Annotated[
        str, typer.Option(help="Payload mass range at the tool, LOW:HIGH kg.")
    ] = "0:0",
    viscous: Annotated[
        str, typer.Option(help="Viscous friction range per joint, LOW:HIGH (N s/m or N m s/rad).")
    ] = "0:0",
    coulomb: Annotated[
        str, typer.Option(help="Coulomb friction range per joint, LOW:HIGH (N or N m).")
    ] = "0:0",
    noise: Annotated[float, typer.Option(help="Sensor noise sd on q (m or rad).")] = 0.0,
    noise_qd: Annotated[float, typer.Option(help="Sensor noise sd on qd.")] = 0.0,
    controller: _Controller = "pd",
    kp: Annotated[str | None, typer.Option(help="Gains kp, comma separated (SI).")] = None,
    kd: Annotated[str | None, typer.Option(help="Gains kd, comma separated (SI).")] = None,
    ki: Annotated[str | None, typer.Option(help="Gains ki (pid), comma separated (SI).")] = None,
    gains: Annotated[
        Path | None,
        typer.Option(help="A TOML file with [controller.KIND] gains (tune --save-gains)."),
    ] = None,
    seed: Annotated[int, typer.Option(help="Seed of the perturbations and the noise.")] = 0,
    duration: _Duration = 2.0,
    dt: _Dt = 1e-3,
    integrator: _Integrator = "rk4",
    step_fraction: _StepFraction = 0.1,
    out: Annotated[
        Path | None, typer.Option(help="Write every sample's row (.csv/.parquet).")
    ] = None,
    dask: _Dask = None,
    retries: _Retries = 2,
    chunk_size: Annotated[int | None, typer.Option(help="Samples per chunk (task).")] = None,
    as_json: _Json = False,
) -> None:
    """Monte Carlo robustness of a controller: perturb link masses (and CoMs, payload, sensor noise)
    within stated bounds and report the spread of the step-response metrics. The model file's joint
    friction is used as it is unless --viscous/--coulomb ranges are given."""
    import armlab
    from armlab.study.robustness import Perturbation, monte_carlo

    r = _load(robot)
    g: dict[str, list[float]] = {}
    if gains is not None:
        try:
            data = tomllib.loads(gains.read_text())
        except (OSError, tomllib.TOMLDecodeError) as e:
            _fail(f"--gains {gains}: {e}")
        table = data.get("controller", {}).get(controller)
        if table is None:
            _fail(f"--gains {gains}: no [controller.{controller}] table")
        g.update({k: [float(x) for x in v] for k, v in table.items()})
    for key, text in (("kp", kp), ("kd", kd), ("ki", ki)):
        vals = _floats(text, f"--{key}")
        if vals is not None:
            g[key] = vals
    runner = _runner(dask, retries)
    try:
        pert = Perturbation(
            mass=mass,
            com=com,
            payload=_range(payload, "--payload"),
            noise=noise,
            noise_qd=noise_qd,
            viscous=_range(viscous, "--viscous"),
            coulomb=_range(coulomb, "--coulomb"),
        )
        exp = _experiment(
            duration=duration,
            dt=dt,
            integrator=integrator,
            controller=controller,
            step_fraction=step_fraction,
            gains=g or None,
        )
        with _Progress(f"Monte Carlo of {r.name}", not as_json) as prog:
            res = monte_carlo(
                r,
                samples=samples,
                perturbation=pert,
                experiment=exp,
                seed=seed,
                runner=runner,
                chunk_size=chunk_size,
                progress=prog,
            )
    except armlab.ArmlabError as e:
        _fail(str(e))
    finally:
        runner.close()
    if out is not None:
        res.to_table(out)
    if as_json:
        d = res.to_dict()
        d["out"] = out
        _json(d)
        return
    console.rule(f"[bold]armlab montecarlo: {r.name}, {samples} samples")
    console.print(f"perturbations: {escape(res.perturbation.describe())}", highlight=False)
    t = Table(title="spread of the metrics (runs that finished)", title_justify="left")
    for h in ("metric", "nominal", "mean", "std", "p5", "p50", "p95", "min", "max", "inf"):
        t.add_column(h, justify="left" if h == "metric" else "right")
    for m, s in res.summary.items():
        t.add_row(
            m,
            _num(res.nominal.get(m)),
            *(_num(s[k]) for k in ("mean", "std", "p5", "p50", "p95", "min", "max")),
            str(int(s["n_inf"])),
        )
    console.print(t)
    if res.failures:
        console.print(
            f"[red]{len(res.failures)} runs failed[/]: "
            + escape("; ".join(f"{f['point']}: {f['reason'][:80]}" for f in res.failures[:5])),
            highlight=False,
        )
    console.print(
        f"{samples + 1} runs in {res.elapsed:.2f} s ({res.rollouts_per_second:.0f} runs/s, "
        f"{res.runner}); 'inf' counts runs whose metric is infinite (never settled)",
        highlight=False,
    )
    if out is not None:
        console.print(f"table: {out}", highlight=False)


def register(app: typer.Typer) -> None:
    """Adds ``tune``, ``sweep`` and ``montecarlo`` to ``app``."""
    for name, fn in (("tune", tune), ("sweep", sweep), ("montecarlo", montecarlo)):
        # one paragraph: the help panel keeps a docstring's line breaks
        app.command(name=name, help=" ".join((fn.__doc__ or "").split()))(fn)
