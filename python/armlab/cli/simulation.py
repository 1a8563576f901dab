"""``armlab simulate`` and ``armlab scenario``: closed-loop runs in the Rust core.

    armlab simulate prrr --controller pd --reference step --plot   # the model's step experiment
    armlab scenario pick-and-place prrr --payload 2                # a ready-made task

Units are SI (m, rad, s, N, N m). :func:`register` adds both commands to the ``armlab`` typer app;
:func:`metrics_table` and :func:`write_figures` serve other commands (``armlab demo``).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.table import Table

import armlab
from armlab.cli._common import ROBOT_HELP, console, err_console, fail, load_robot, print_json
from armlab.cli._figures import check_plotting, write_figures
from armlab.cli._lazy import np
from armlab.cli._tables import table
from armlab.errors import ArmlabError

if TYPE_CHECKING:
    import numpy as np  # noqa: F811

__all__ = [
    "CONTROLLERS",
    "REFERENCES",
    "make_controller",
    "make_reference",
    "metrics_table",
    "register",
    "scenario",
    "simulate_command",
    "write_figures",
]

CONTROLLERS = {
    "pd": "PD (the model's gains)",
    "pid": "PID",
    "pdg": "PD + gravity compensation",
    "ctc": "computed torque",
}
REFERENCES = ("step", "quintic", "trapezoid", "sine")


def make_controller(r: armlab.Robot, name: str, derivative: str, wn: float) -> Any:
    """The controller of ``armlab simulate --controller NAME``: PD, PID and PD + gravity with the
    model's PD gains (or gains designed for bandwidth ``wn``, rad/s, when it has none), computed
    torque at bandwidth ``wn``."""
    if name not in CONTROLLERS:
        fail(f"--controller: expected one of {', '.join(CONTROLLERS)}, got {name!r}")
    if name == "ctc":
        return armlab.ComputedTorque.from_bandwidth(wn, 1.0)
    if "pd" in r.gains:
        kp, kd = r.gains["pd"]["kp"], r.gains["pd"]["kd"]
    else:
        g = armlab.design_pd_gains(r, wn, 1.0)
        kp, kd = g["kp"], g["kd"]
    if name == "pd":
        return armlab.PD(kp, kd, derivative)
    if name == "pdg":
        return armlab.PDGravity(kp, kd)
    return armlab.PID(kp, kp * 2.0, kd, integral_limit=r.effort_limits.copy())


def make_reference(
    r: armlab.Robot, name: str, q0: np.ndarray, goal: np.ndarray, t_step: float, move: float
) -> Any:
    """The reference of ``armlab simulate --reference NAME`` from ``q0`` to ``goal`` (n,), starting
    at ``t_step`` s; a smooth move takes ``move`` s."""
    if name == "step":
        return armlab.Step(goal, t=t_step, start=q0)
    if name == "quintic":
        return armlab.Quintic(q0, goal, t0=t_step, t1=t_step + move)
    if name == "trapezoid":
        span = np.abs(goal - q0)
        return armlab.Trapezoid(
            goal,
            vmax=np.maximum(span / move * 1.5, 1e-6),
            amax=np.maximum(span / move**2 * 6, 1e-6),
            t0=t_step,
            start=q0,
        )
    if name == "sine":
        return armlab.Sine(q0, (goal - q0), 1.0 / max(move, 1e-3))
    fail(f"--reference: expected one of {', '.join(REFERENCES)}, got {name!r}")


def metrics_table(m: Any, title: str) -> Table:
    """A rich table of step metrics."""
    return table(title, m.HEADER, left=m.HEADER[:1], rows=m.rows())


# ----------------------------------------------------------------------------------------------------
# simulate


_Controller = Annotated[
    str,
    typer.Option(
        "--controller",
        help="pd (the model's gains), pid, pdg (PD + gravity compensation) or ctc (computed torque).",
    ),
]
_Reference = Annotated[
    str,
    typer.Option(
        "--reference", help="step, quintic, trapezoid or sine (from the start to the goal)."
    ),
]
_Experiment = Annotated[
    str,
    typer.Option(
        "--experiment", help="The model's named step experiment giving start, goal and timing."
    ),
]
_Goal = Annotated[
    list[float],
    typer.Option(
        "--goal", help="Goal joint values (n numbers, m and rad), instead of the experiment's."
    ),
]
_Duration = Annotated[
    float, typer.Option("--duration", help="Simulated time, s (default: the experiment's).")
]
_Dt = Annotated[
    float,
    typer.Option("--dt", help="Physics step and output interval, s (default: the experiment's)."),
]
_Integrator = Annotated[
    str, typer.Option("--integrator", help="semi_implicit_euler, rk4 or dopri5.")
]
_ControlDt = Annotated[
    float, typer.Option("--control-dt", help="Controller period, s (a multiple of dt).")
]
_Derivative = Annotated[
    str,
    typer.Option(
        "--derivative",
        help="PD derivative term: error_rate, error_difference (as a Simulink derivative block) or velocity.",
    ),
]
_NoLimits = Annotated[
    bool, typer.Option("--no-effort-limits", help="Do not clamp efforts to the model's limits.")
]
_Noise = Annotated[
    float,
    typer.Option(
        "--noise", help="Standard deviation of the position measurement noise (m or rad)."
    ),
]
_Wn = Annotated[
    float,
    typer.Option(
        "--wn",
        help="Bandwidth (rad/s) for computed torque, or for designed PD gains when the model has none.",
    ),
]
_Plot = Annotated[bool, typer.Option("--plot", help="Write the figures (PNG) into --out.")]
_Svg = Annotated[bool, typer.Option("--svg", help="With --plot, write SVG copies of the figures.")]
_Out = Annotated[Path, typer.Option("--out", help="Folder for figures and data.")]
_Save = Annotated[
    Path, typer.Option("--save", help="Write the trajectory to this .csv or .npz file.")
]
_Animate = Annotated[
    Path, typer.Option("--animate", help="Write an animation of the run to this .gif or .mp4 file.")
]


def _experiment_setup(
    r: armlab.Robot,
    experiment: str,
    goal: list[float] | None,
    duration: float | None,
    dt: float | None,
) -> tuple[np.ndarray, np.ndarray, float, float, float]:
    """Start and goal (n,), step time, duration and step (s) of a run: the model's named step
    experiment, overridden by the options given (without experiments: the home pose, t = 0, 5 s at
    1 ms)."""
    try:
        e = r.step_experiment(experiment) if r.experiments else None
    except ArmlabError as err:
        fail(str(err))
    q0 = e["q0"] if e else (r.pose("home") if "home" in r.poses else np.zeros(r.n))
    target = np.array(goal, dtype=float) if goal else (e["goal"] if e else None)
    if target is None or target.shape != (r.n,):
        fail(f"--goal: expected {r.n} joint values ({', '.join(r.joint_names)})")
    t_step = e["t_step"] if e else 0.0
    dur = duration if duration is not None else (e["duration"] if e else 5.0)
    step_dt = dt if dt is not None else (e["dt"] if e else 1e-3)
    return q0, target, t_step, dur, step_dt


def _simulate_with_spinner(
    r: armlab.Robot, ctrl: Any, ref: Any, q0: np.ndarray, quiet: bool, **options: Any
) -> Any:
    """``armlab.simulate`` with a spinner on stderr while it runs (none when ``quiet``)."""
    from rich.progress import Progress, SpinnerColumn, TimeElapsedColumn

    with Progress(
        SpinnerColumn(),
        "[progress.description]{task.description}",
        TimeElapsedColumn(),
        console=err_console(),
        transient=True,
        disable=quiet,
    ) as progress:
        progress.add_task(
            f"simulating {options['duration']:g} s at dt = {options['dt']:g} s "
            f"({options['integrator']})",
            total=None,
        )
        return armlab.simulate(r, ctrl, ref, q0=q0, **options)


def _write_run_files(
    traj: Any,
    stem: str,
    save: Path | None,
    plot_: bool,
    out: Path,
    animate: Path | None,
    svg: bool = False,
) -> list[Path]:
    """The files a run asks for: the trajectory (``--save``, .csv or .npz), the figures
    (``--plot`` into ``out``, PNG, and SVG with ``svg``) and the
    animation (``--animate``, .gif or .mp4)."""
    written: list[Path] = []
    if save is not None:
        try:
            written.append(traj.to_npz(save) if save.suffix == ".npz" else traj.to_csv(save))
        except OSError as err:
            fail(f"--save {save}: cannot be written: {err.strerror or err}")
    if plot_:
        written += write_figures(traj, out, stem, svg=svg)
    if animate is not None:
        from armlab import viz

        try:
            written.append(viz.animate(traj, animate, fps=10))
        except ArmlabError as err:
            fail(str(err))
    return written


def _check_outputs(wn: float, save: Path | None) -> None:
    """Ends the command for a bandwidth that is not a number > 0 or a ``--save`` file that could
    not be written, before anything is simulated."""
    if not (math.isfinite(wn) and wn > 0):
        fail(f"--wn: expected a bandwidth > 0 rad/s, got {wn}")
    if save is not None:
        if save.suffix not in (".csv", ".npz"):
            fail(f"--save {save}: expected a file name ending in .csv or .npz")
        if not save.parent.is_dir():
            fail(f"--save {save}: the folder {save.parent} does not exist")


def simulate_command(
    robot: Annotated[str, typer.Argument(help=ROBOT_HELP)],
    controller: _Controller = "pd",
    reference: _Reference = "step",
    experiment: _Experiment = "step",
    goal: _Goal = None,
    duration: _Duration = None,
    dt: _Dt = None,
    integrator: _Integrator = "rk4",
    control_dt: _ControlDt = None,
    derivative: _Derivative = "error_rate",
    no_limits: _NoLimits = False,
    noise: _Noise = 0.0,
    wn: _Wn = 20.0,
    plot_: _Plot = False,
    svg: _Svg = False,
    out: _Out = Path("out"),
    save: _Save = None,
    animate: _Animate = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the metrics as JSON (SI units).")
    ] = False,
) -> None:
    """Simulate a step (or smooth) move under a controller, in the Rust core, and print the
    step-response metrics per joint (rise, overshoot, settling, steady-state error, peak effort,
    energy). Units: SI (m, rad, s, N, N m)."""
    if plot_:
        check_plotting()  # before anything is simulated
    r = load_robot(robot)
    _check_outputs(wn, save)
    q0, target, t_step, dur, step_dt = _experiment_setup(r, experiment, goal, duration, dt)
    try:
        ctrl = make_controller(r, controller, derivative, wn)
        ref = make_reference(r, reference, q0, target, t_step, 1.0)
        traj = _simulate_with_spinner(
            r,
            ctrl,
            ref,
            q0,
            as_json,
            duration=dur,
            dt=step_dt,
            integrator=integrator,
            control_dt=control_dt,
            noise=noise,
            effort_limits=not no_limits,
        )
    except ArmlabError as err:
        fail(str(err))
    m = armlab.step_metrics(traj)
    stem = f"{r.name}_{controller}_{reference}"
    written = _write_run_files(traj, stem, save, plot_, out, animate, svg)
    if as_json:
        print_json({"metrics": m.as_dict(), "files": [str(p) for p in written]})
        return
    title = (
        f"{r.name}: {CONTROLLERS[controller]}, {reference} reference, "
        f"{dur:g} s at {1 / step_dt:g} Hz, {integrator}"
    )
    console.print(metrics_table(m, title))
    for p in written:
        console.print(f"wrote {p}")


# ----------------------------------------------------------------------------------------------------
# scenario


def _phase_row(run: Any, p: Any) -> tuple[str, ...]:
    """A phase of a pick and place: its times (s), whether the payload is held, where the tool
    ends (m) and its largest distance from the planned line (mm)."""
    tr, err = run.trajectory, run.tool_error
    sel = (tr.t >= p.t0) & (tr.t <= p.t1)
    end = tr.tool_position[np.nonzero(sel)[0][-1]]
    return (
        p.name,
        f"{p.t0:.2f}",
        f"{p.t1:.2f}",
        "held" if p.carrying else "-",
        ", ".join(f"{v:.4f}" for v in end),
        f"{err[sel].max() * 1e3:.3f}",
    )


def _phases_table(r: armlab.Robot, run: Any, payload: float) -> Table:
    """Each phase of a pick and place, a row each (see :func:`_phase_row`)."""
    return table(
        f"{r.name}: pick and place with {payload:g} kg",
        ("phase", "from (s)", "to (s)", "payload", "tool at the end (m)", "max tool error (mm)"),
        left=("phase", "payload"),
        rows=[_phase_row(run, p) for p in run.phases],
    )


def scenario(
    name: Annotated[str, typer.Argument(help="The scenario: pick-and-place.")],
    robot: Annotated[str, typer.Argument(help=ROBOT_HELP)] = "prrr",
    payload: Annotated[float, typer.Option("--payload", help="Payload mass, kg.")] = 2.0,
    plot_: _Plot = False,
    svg: _Svg = False,
    out: _Out = Path("out"),
) -> None:
    """Run a ready-made scenario: pick-and-place (approach, descend, grasp, lift, transfer, place,
    release, retreat, with the payload carried in between), straight tool lines solved by IK."""
    from armlab.sim import scenarios

    if name != "pick-and-place":
        fail(f"scenario: expected pick-and-place, got {name!r}")
    if plot_:
        check_plotting()  # before anything is computed
    r = load_robot(robot)
    try:
        run = scenarios.pick_and_place(r, payload_mass=payload)
    except ArmlabError as e:
        fail(str(e))
    console.print(_phases_table(r, run, payload))
    if plot_:
        stem = f"{r.name}_pick_and_place"
        for f in write_figures(run.trajectory, out, stem, svg=svg):
            console.print(f"wrote {f}")


def register(app: typer.Typer) -> None:
    """Adds ``simulate`` and ``scenario`` to ``app``."""
    app.command(name="simulate")(simulate_command)
    app.command(name="scenario")(scenario)
