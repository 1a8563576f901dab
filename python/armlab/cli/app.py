"""The ``armlab`` command line.

    armlab info prrr                      # DH table, joints, limits, links' mass properties
    armlab fk prrr --q 0.3 0.5 0.4 -0.3   # tool pose, Jacobian, manipulability (q in m and rad)
    armlab ik prrr --pose 0.8 0 0.2 0 0 0 # every IK solution with its residuals, and the verdict
    armlab export prrr --urdf prrr.urdf --mjcf prrr.xml
    armlab demo                           # the flagship workflow

Every command prints tables for people, or JSON with ``--json``. Units are SI (m, rad, kg) unless an
option says otherwise (``--deg``).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

import armlab
from armlab.errors import ArmlabError

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="armlab: design, model, control and simulate serial robot arms. Units are SI "
    "(m, kg, s, rad) unless an option says otherwise.",
    context_settings={"help_option_names": ["-h", "--help"]},
)
console = Console(width=max(Console().width, 132))
ROBOT_HELP = (
    "A bundled model name (" + ", ".join(armlab.bundled_models()) + ") or a .toml/.urdf path."
)
_EXTRA = {"allow_extra_args": True, "ignore_unknown_options": True}


def _load(robot: str) -> armlab.Robot:
    try:
        return armlab.load(robot)
    except ArmlabError as e:
        _fail(str(e))


def _fail(msg: str) -> None:
    Console(stderr=True).print(f"[bold red]error:[/] {msg}", highlight=False)
    raise typer.Exit(2)


def _fmt(v: float, digits: int = 6) -> str:
    if not math.isfinite(v):
        return "inf" if v > 0 else "-inf"
    return f"{v:.{digits}g}"


def _small(v: float, m: np.ndarray) -> str:
    """A product of inertia, printed as 0 when it is rounding noise relative to the tensor."""
    return "0" if abs(v) <= 1e-12 * float(np.abs(m).max()) else f"{v:.3g}"


def _unit(joint_type: str) -> str:
    return "m" if joint_type == "prismatic" else "rad"


def _joint_values(
    ctx: typer.Context, q: list[float] | None, robot: armlab.Robot, deg: bool
) -> np.ndarray:
    values = list(q or [])
    for extra in ctx.args:
        try:
            values.append(float(extra))
        except ValueError:
            _fail(f"unexpected argument {extra!r}: expected joint values after --q")
    if not values:
        _fail(f"--q: expected {robot.n} joint values ({', '.join(robot.joint_names)})")
    if len(values) != robot.n:
        _fail(
            f"--q: expected {robot.n} joint values ({', '.join(robot.joint_names)}), got {len(values)}"
        )
    out = np.array(values, dtype=float)
    if deg:
        for i, t in enumerate(robot.joint_types):
            if t == "revolute":
                out[i] = math.radians(out[i])
    return out


def _matrix_table(
    title: str, m: np.ndarray, cols: list[str] | None = None, rows: list[str] | None = None
) -> Table:
    t = Table(title=title, show_header=cols is not None, title_justify="left")
    if rows is not None:
        t.add_column("")
    for c in cols or [""] * m.shape[1]:
        t.add_column(c, justify="right")
    for i, r in enumerate(m):
        cells = [f"{v: .6f}" for v in r]
        t.add_row(*(([rows[i]] if rows is not None else []) + cells))
    return t


def _print_json(obj: Any) -> None:
    def default(o: Any) -> Any:
        if isinstance(o, np.ndarray):
            return o.tolist()
        if isinstance(o, (np.floating, np.integer)):
            return o.item()
        raise TypeError(type(o).__name__)

    sys.stdout.write(json.dumps(obj, indent=2, default=default, allow_nan=True) + "\n")


# ----------------------------------------------------------------------------------------------------
# info


def info_dict(robot: armlab.Robot) -> dict[str, Any]:
    """The model summary printed by ``armlab info`` (SI units)."""
    links = []
    for link in robot.links:
        links.append(
            dict(
                name=link.name,
                mass_kg=link.mass,
                com_m=link.com,
                inertia_kg_m2=link.inertia,
                principal_moments_kg_m2=np.sort(np.linalg.eigvalsh(link.inertia)),
                from_geometry=not link.explicit,
            )
        )
    joints = []
    for j in robot.joints:
        d: dict[str, Any] = dict(name=j.name, type=j.type, limits=j.limits, offset=j.offset)
        d["velocity_limit"] = j.velocity_limit
        d["effort_limit"] = j.effort_limit
        if j.dh is not None:
            d.update(a=j.dh.a, alpha=j.dh.alpha, d=j.dh.d, theta=j.dh.theta)
        joints.append(d)
    return dict(
        name=robot.name,
        description=robot.description,
        source=robot.source,
        convention=robot.convention,
        n=robot.n,
        joints=joints,
        links=links if robot.has_inertia else None,
        tool=robot.tool,
        base=robot.base,
        gravity=robot.gravity_vector,
        poses=robot.poses,
        gains=robot.gains,
    )


@app.command()
def info(
    robot: str = typer.Argument(..., help=ROBOT_HELP),
    as_json: bool = typer.Option(False, "--json", help="Print JSON (SI units) instead of tables."),
) -> None:
    """Show a robot: its DH table, joints and limits, and each link's mass properties."""
    r = _load(robot)
    if as_json:
        _print_json(info_dict(r))
        return
    kinds = "".join("P" if t == "prismatic" else "R" for t in r.joint_types)
    console.print(f"[bold]{r.name}[/]: {r.n} joints ({kinds}), {r.convention} DH convention")
    if r.description:
        console.print(r.description, highlight=False)
    if r.source:
        console.print(f"[dim]source: {r.source}[/]", highlight=False)
    if r.dh is not None:
        formula = (
            "T_{i-1,i} = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(theta_i) TransZ(d_i)"
            if r.convention == "modified"
            else "T_{i-1,i} = RotZ(theta_i) TransZ(d_i) TransX(a_i) RotX(alpha_i)"
        )
        a_name, al_name = (
            ("a_{i-1} (m)", "alpha_{i-1} (deg)")
            if r.convention == "modified"
            else ("a_i (m)", "alpha_i (deg)")
        )
        t = Table(title=f"DH table ({r.convention}: {formula})", title_justify="left")
        for c in ("i", "joint", "type", a_name, al_name, "d_i (m)", "theta_i (deg)", "offset"):
            t.add_column(c, justify="right" if c not in ("joint", "type") else "left")
        for i, (j, row) in enumerate(zip(r.joints, r.dh)):
            d = "q" if row.joint_type == "prismatic" else _fmt(row.d)
            th = "q" if row.joint_type == "revolute" else _fmt(math.degrees(row.theta))
            off = _fmt(row.offset) + (" m" if row.joint_type == "prismatic" else " rad")
            t.add_row(
                str(i + 1),
                j.name,
                row.joint_type,
                _fmt(row.a),
                _fmt(math.degrees(row.alpha)),
                d,
                th,
                off,
            )
        console.print(t)
    t = Table(title="Joints", title_justify="left")
    for c in ("joint", "type", "min", "max", "velocity limit", "effort limit"):
        t.add_column(c, justify="right" if c not in ("joint", "type") else "left")
    for j in r.joints:
        lo, hi = j.limits
        if j.type == "revolute":
            rng = (f"{_fmt(math.degrees(lo), 5)} deg", f"{_fmt(math.degrees(hi), 5)} deg")
            vel, eff = f"{_fmt(j.velocity_limit)} rad/s", f"{_fmt(j.effort_limit)} N m"
        else:
            rng = (f"{_fmt(lo)} m", f"{_fmt(hi)} m")
            vel, eff = f"{_fmt(j.velocity_limit)} m/s", f"{_fmt(j.effort_limit)} N"
        t.add_row(j.name, j.type, *rng, vel, eff)
    console.print(t)
    if r.has_inertia:
        t = Table(
            title="Links (mass properties in link frames; inertia about the CoM, kg m^2)",
            title_justify="left",
        )
        for c in ("link", "mass (kg)", "CoM (m)", "Ixx, Iyy, Izz", "Ixy, Ixz, Iyz", "from"):
            t.add_column(c, justify="right" if c not in ("link", "from") else "left")
        for link in r.links:
            i = link.inertia
            t.add_row(
                link.name,
                f"{link.mass:.4g}",
                ", ".join(f"{v:.4f}" for v in link.com),
                ", ".join(f"{v:.4g}" for v in (i[0, 0], i[1, 1], i[2, 2])),
                ", ".join(_small(v, i) for v in (i[0, 1], i[0, 2], i[1, 2])),
                "geometry" if not link.explicit else "given",
            )
        console.print(t)
    else:
        console.print("[dim]no inertial parameters: a kinematics-only model[/]")
    tp = r.tool[:3, 3]
    console.print(
        f"tool T_n_P: xyz = ({', '.join(_fmt(v) for v in tp)}) m;  gravity = {r.gravity_vector.tolist()} m/s^2 in frame 0"
    )
    if r.poses:
        console.print(
            "poses: " + ", ".join(f"{k} = {np.round(v, 6).tolist()}" for k, v in r.poses.items()),
            highlight=False,
        )
    if "pd" in r.gains:
        g = r.gains["pd"]
        console.print(
            f"PD gains: kp = {g['kp'].tolist()}, kd = {g['kd'].tolist()}", highlight=False
        )


# ----------------------------------------------------------------------------------------------------
# fk


def fk_dict(robot: armlab.Robot, q: np.ndarray) -> dict[str, Any]:
    """What ``armlab fk`` reports, in SI units."""
    t = robot.fk(q)
    j = robot.jacobian(q)
    s = armlab.kinematics.singular_values(robot, q)
    rpy = armlab.model.robot.rpy_of(t)
    return dict(
        q=q,
        tool_pose=t,
        position_m=t[:3, 3],
        rpy_rad=rpy,
        rpy_deg=np.degrees(rpy),
        jacobian_base=j,
        manipulability=float(np.prod(s)),
        manipulability_position=robot.manipulability(q, axes="trans"),
        singular_values=s,
        condition_number=float(s[0] / s[-1]) if s[-1] > 0 else math.inf,
        limit_violations=robot.check_limits(q),
    )


@app.command(context_settings=_EXTRA)
def fk(
    ctx: typer.Context,
    robot: str = typer.Argument(..., help=ROBOT_HELP),
    q: list[float] = typer.Option(
        None,
        "--q",
        help="Joint values, n numbers: m for prismatic, rad for revolute joints (see --deg).",
    ),
    deg: bool = typer.Option(False, "--deg", help="Revolute values of --q are in degrees."),
    pose: str = typer.Option(None, "--pose", help="Use a named pose of the model instead of --q."),
    as_json: bool = typer.Option(False, "--json", help="Print JSON (SI units)."),
) -> None:
    """Forward kinematics: the tool pose T_0_P (matrix, position, roll-pitch-yaw), the geometric
    Jacobian in base axes (linear rows first) and the manipulability."""
    r = _load(robot)
    if pose is not None:
        try:
            qv = r.pose(pose)
        except KeyError as e:
            _fail(str(e.args[0]))
    else:
        qv = _joint_values(ctx, q, r, deg)
    try:
        out = fk_dict(r, qv)
    except ArmlabError as e:
        _fail(str(e))
    if as_json:
        _print_json(out)
        return
    print_fk(r, out)


def print_fk(r: armlab.Robot, out: dict[str, Any]) -> None:
    """Prints the tables of ``armlab fk``."""
    q = out["q"]
    parts = [f"{n} = {_fmt(v)} {_unit(t)}" for n, v, t in zip(r.joint_names, q, r.joint_types)]
    console.print("q: " + ", ".join(parts), highlight=False)
    for msg in out["limit_violations"]:
        console.print(f"[yellow]warning:[/] {msg}", highlight=False)
    console.print(_matrix_table("Tool pose T_0_P (m)", out["tool_pose"]))
    p, rpy = out["position_m"], out["rpy_deg"]
    console.print(
        f"position = ({', '.join(f'{v:.6f}' for v in p)}) m;  roll, pitch, yaw = "
        f"({', '.join(f'{v:.3f}' for v in rpy)}) deg",
        highlight=False,
    )
    console.print(
        _matrix_table(
            "Jacobian in base axes, J (6 x n): \\[v; w] = J qd",
            out["jacobian_base"],
            cols=list(r.joint_names),
            rows=["vx", "vy", "vz", "wx", "wy", "wz"],
        )
    )
    console.print(
        f"manipulability = {out['manipulability']:.6g} (all rows), {out['manipulability_position']:.6g} "
        f"(position rows); singular values = {np.round(out['singular_values'], 6).tolist()}; "
        f"condition number = {out['condition_number']:.4g}",
        highlight=False,
    )


# ----------------------------------------------------------------------------------------------------
# ik

_Pose6 = tuple[float, float, float, float, float, float]
_Vec3 = tuple[float, float, float]
_Mat16 = tuple[
    float, float, float, float, float, float, float, float,
    float, float, float, float, float, float, float, float,
]  # fmt: skip


def ik_target(
    robot: armlab.Robot,
    pose: _Pose6 | None,
    matrix: _Mat16 | None,
    position: _Vec3 | None,
    deg: bool,
) -> tuple[str, np.ndarray]:
    """The target of ``armlab ik``: ``("pose", (4, 4))`` or ``("position", (3,))``, SI units."""
    given = [n for n, v in (("--pose", pose), ("--matrix", matrix), ("--position", position)) if v]
    if len(given) != 1:
        _fail(
            "give exactly one target: --pose X Y Z ROLL PITCH YAW, --matrix (16 numbers, row-major "
            f"4x4) or --position X Y Z; got {', '.join(given) if given else 'none'}"
        )
    if pose is not None:
        rpy = [math.radians(a) if deg else a for a in pose[3:]]
        return "pose", armlab.model.robot.pose_matrix(pose[:3], rpy)
    if matrix is not None:
        return "pose", np.array(matrix, dtype=float).reshape(4, 4)
    return "position", np.array(position, dtype=float)


def ik_dict(
    robot: armlab.Robot,
    kind: str,
    target: np.ndarray,
    fixed: dict[str, float],
    numeric: bool,
    task: str | None,
    seed: int,
    attempts: int,
    tol: float,
) -> tuple[dict[str, Any], Any]:
    """What ``armlab ik`` reports (SI units) and the result it comes from."""
    from armlab import ik as _ik

    closed = robot.ik_family is not None
    if kind == "position":
        if fixed and not numeric and closed:
            res = robot.ik_position(target, tol=tol, **fixed)
        else:
            if fixed:
                _fail(
                    f"--{next(iter(fixed))} fixes a joint of the closed form of the PRRR family; "
                    + (
                        "drop it for a numeric position solve"
                        if closed
                        else f"{robot.name} has none ({_ik.why_not(robot)}); drop it to solve the "
                        "position numerically"
                    )
                )
            if closed and not numeric:
                _fail(
                    "a position target of a PRRR-family arm needs one more scalar: --theta4, "
                    "--theta3 or --tilt (or --numeric for a least-squares position solve)"
                )
            t = np.eye(4)
            t[:3, 3] = target
            res = robot.ik_numeric(
                t, task="position", seed=seed, attempts=attempts, tol=tol, all_solutions=True
            )
    elif numeric or not closed:
        res = robot.ik_numeric(
            target, task=task or "pose", seed=seed, attempts=attempts, tol=tol, all_solutions=True
        )
    else:
        if task not in (None, "pose"):
            _fail("--task applies to the numeric solver: add --numeric")
        res = robot.ik(target, tol=tol)
    out = dict(
        robot=robot.name,
        target_kind=kind,
        target=target,
        fixed=fixed,
        joint_names=list(robot.joint_names),
        **res.to_dict(),
    )
    return out, res


@app.command(name="ik")
def ik_command(
    robot: str = typer.Argument(..., help=ROBOT_HELP),
    pose: _Pose6 = typer.Option(
        None,
        "--pose",
        help="Target tool pose T_0_P: X Y Z (m) ROLL PITCH YAW (rad, or deg with --deg), "
        "R = Rz(yaw) Ry(pitch) Rx(roll).",
    ),
    matrix: _Mat16 = typer.Option(
        None,
        "--matrix",
        help="Target tool pose T_0_P as 16 numbers, the 4x4 matrix row by row (m).",
    ),
    position: _Vec3 = typer.Option(
        None, "--position", help="Target tool-point position X Y Z (m) in frame 0."
    ),
    theta4: float = typer.Option(
        None,
        "--theta4",
        help="With --position: fix the roll joint theta4 (rad, or deg with --deg).",
    ),
    theta3: float = typer.Option(
        None, "--theta3", help="With --position: fix joint theta3 (rad, or deg with --deg)."
    ),
    tilt: float = typer.Option(
        None,
        "--tilt",
        help="With --position: fix the tilt of the roll axis from straight down, in [0, pi] rad "
        "(or deg with --deg); both signs of theta3.",
    ),
    deg: bool = typer.Option(
        False,
        "--deg",
        help="Angles of --pose, --theta4, --theta3, --tilt and the tables in degrees.",
    ),
    numeric: bool = typer.Option(
        False,
        "--numeric",
        help="Use numeric IK (Levenberg-Marquardt) even where a closed form exists.",
    ),
    task: str = typer.Option(
        None,
        "--task",
        help="Numeric task: pose, position, position+axis, or axes like x+y+z+rz (default pose).",
    ),
    seed: int = typer.Option(0, "--seed", help="Seed of the numeric solver's random restarts."),
    attempts: int = typer.Option(100, "--attempts", help="Attempts of the numeric solver."),
    tol: float = typer.Option(
        1e-9, "--tol", help="Tolerance: m for position, rad for orientation."
    ),
    as_json: bool = typer.Option(False, "--json", help="Print JSON (SI units)."),
) -> None:
    """Inverse kinematics: every solution with its position and orientation residual, and the
    verdict. Uses the closed form where the arm has one (the PRRR family), numeric IK otherwise.
    Exit code 0 when a solution within the joint limits reproduces the target, 1 when none does,
    2 for bad input."""
    r = _load(robot)
    kind, target = ik_target(r, pose, matrix, position, deg)
    fixed = {
        k: (math.radians(v) if deg else v)
        for k, v in (("theta4", theta4), ("theta3", theta3), ("tilt", tilt))
        if v is not None
    }
    if len(fixed) > 1:
        _fail(f"fix at most one of --theta4, --theta3, --tilt; got {', '.join(sorted(fixed))}")
    if fixed and kind != "position":
        _fail(f"--{next(iter(fixed))} applies to a --position target")
    try:
        out, res = ik_dict(r, kind, target, fixed, numeric, task, seed, attempts, tol)
    except ArmlabError as e:
        _fail(str(e))
    if as_json:
        _print_json(out)
    else:
        print_ik(r, out, res, deg)
    if not res.success:
        raise typer.Exit(1)


def print_ik(r: armlab.Robot, out: dict[str, Any], res: Any, deg: bool) -> None:
    """Prints the tables of ``armlab ik``."""
    target = out["target"]
    if out["target_kind"] == "pose":
        console.print(_matrix_table("Target tool pose T_0_P (m)", target))
        rpy = armlab.model.robot.rpy_of(target)
        console.print(
            f"position = ({', '.join(f'{v:.6f}' for v in target[:3, 3])}) m;  roll, pitch, yaw = "
            f"({', '.join(f'{v:.3f}' for v in np.degrees(rpy))}) deg",
            highlight=False,
        )
    else:
        fixed = ", ".join(
            f"{k} = {_fmt(math.degrees(v) if deg else v)} {'deg' if deg else 'rad'}"
            for k, v in out["fixed"].items()
        )
        console.print(
            f"target position = ({', '.join(f'{v:.6f}' for v in target)}) m"
            + (f" with {fixed}" if fixed else ""),
            highlight=False,
        )
    console.print(f"method: {res.method}; task: {res.task}", highlight=False)
    t = Table(title="Candidates (every branch considered)", title_justify="left")
    t.add_column("#", justify="right")
    for name, jt in zip(r.joint_names, r.joint_types):
        unit = "m" if jt == "prismatic" else ("deg" if deg else "rad")
        t.add_column(f"{name} ({unit})", justify="right")
    for c in ("pos. error (m)", "rot. error (rad)", "exact", "limits", "note"):
        t.add_column(c, justify="left" if c in ("note", "exact", "limits") else "right")
    for k, c in enumerate(res.candidates):
        vals = [
            f"{math.degrees(v):.4f}" if (deg and jt == "revolute") else f"{v:.6f}"
            for v, jt in zip(c.q, r.joint_types)
        ]
        t.add_row(
            str(k + 1),
            *vals,
            f"{c.position_error:.3e}",
            f"{c.orientation_error:.3e}",
            "yes" if c.exact else "no",
            "ok" if c.within_limits else f"[yellow]{escape(_short_violations(r, c.q, deg))}[/]",
            escape(c.note),
        )
    console.print(t)
    res_axes = ", ".join(f"{a} {v:.3e}" for a, v in zip(res.axes, res.residual))
    if res.success:
        console.print(
            f"[bold green]verdict: solved[/], {len(res.solutions)} solution(s) within the joint "
            f"limits; q = {np.round(res.q, 6).tolist()}; residual {res_axes}",
            highlight=False,
        )
    else:
        console.print(
            f"[bold red]verdict: no solution[/]; nearest q = {np.round(res.q, 6).tolist()}; "
            f"residual {res_axes}",
            highlight=False,
        )
    console.print(res.reason, highlight=False, markup=False)


def _short_violations(r: armlab.Robot, q: np.ndarray, deg: bool) -> str:
    """The joints of ``q`` outside their limits, briefly: ``"theta3 75 deg above"``."""
    parts = []
    for name, jt, v, (lo, hi) in zip(r.joint_names, r.joint_types, q, r.limits):
        by, side = (lo - v, "below") if v < lo else (v - hi, "above")
        if by <= 0:
            continue
        if jt == "revolute":
            amount = f"{math.degrees(by):.4g} deg" if deg else f"{by:.4g} rad"
        else:
            amount = f"{by:.4g} m"
        parts.append(f"{name} {amount} {side}")
    return ", ".join(parts)


# ----------------------------------------------------------------------------------------------------
# export


@app.command()
def export(
    robot: str = typer.Argument(..., help=ROBOT_HELP),
    urdf: Path = typer.Option(None, "--urdf", help="Write a URDF file here (meshes beside it)."),
    mjcf: Path = typer.Option(None, "--mjcf", help="Write a MuJoCo MJCF file here."),
    toml: Path = typer.Option(
        None, "--toml", help="Write the model as an armlab TOML file (SI keys)."
    ),
) -> None:
    """Export a robot to URDF, MJCF or armlab TOML, with kinematics, limits, inertials and geometry."""
    r = _load(robot)
    if urdf is None and mjcf is None and toml is None:
        _fail("nothing to do: give --urdf PATH, --mjcf PATH and/or --toml PATH")
    try:
        if urdf is not None:
            from armlab.io import urdf as _urdf

            _urdf.write_urdf(r, urdf)
            console.print(f"wrote {urdf}")
        if mjcf is not None:
            from armlab.io import mjcf as _mjcf

            _mjcf.write_mjcf(r, mjcf)
            console.print(f"wrote {mjcf}")
        if toml is not None:
            armlab.save(r, toml)
            console.print(f"wrote {toml}")
    except (ArmlabError, OSError) as e:
        _fail(str(e))


# ----------------------------------------------------------------------------------------------------
# simulate

CONTROLLERS = {
    "pd": "PD (the model's gains)",
    "pid": "PID",
    "pdg": "PD + gravity compensation",
    "ctc": "computed torque",
}
REFERENCES = ("step", "quintic", "trapezoid", "sine")


def make_controller(r: armlab.Robot, name: str, derivative: str, wn: float) -> Any:
    """The controller of ``armlab simulate --controller NAME``."""
    if name not in CONTROLLERS:
        _fail(f"--controller: expected one of {', '.join(CONTROLLERS)}, got {name!r}")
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
    """The reference of ``armlab simulate --reference NAME`` from ``q0`` to ``goal``."""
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
    _fail(f"--reference: expected one of {', '.join(REFERENCES)}, got {name!r}")


def metrics_table(m: Any, title: str) -> Table:
    """A rich table of step metrics."""
    t = Table(title=title, title_justify="left")
    for k, h in enumerate(m.HEADER):
        t.add_column(h, justify="left" if k == 0 else "right")
    for row in m.rows():
        t.add_row(*row)
    return t


def _write_figures(traj: Any, out: Path, stem: str) -> list[Path]:
    from armlab.viz import plot

    out.mkdir(parents=True, exist_ok=True)
    paths: list[Path] = []
    for name, fn in (
        ("responses", plot.plot_joint_responses),
        ("trajectory", plot.plot_trajectory),
        ("tool_path", plot.plot_tool_path),
    ):
        files = [out / f"{stem}_{name}.png", out / f"{stem}_{name}.svg"]
        fn(traj, files)
        paths += files
    return paths


@app.command(name="simulate")
def simulate_command(
    robot: str = typer.Argument(..., help=ROBOT_HELP),
    controller: str = typer.Option(
        "pd",
        "--controller",
        help="pd (the model's gains), pid, pdg (PD + gravity compensation) or ctc (computed torque).",
    ),
    reference: str = typer.Option(
        "step", "--reference", help="step, quintic, trapezoid or sine (from the start to the goal)."
    ),
    experiment: str = typer.Option(
        "step",
        "--experiment",
        help="The model's named step experiment giving start, goal and timing.",
    ),
    goal: list[float] = typer.Option(
        None,
        "--goal",
        help="Goal joint values (n numbers, m and rad), instead of the experiment's.",
    ),
    duration: float = typer.Option(
        None, "--duration", help="Simulated time, s (default: the experiment's)."
    ),
    dt: float = typer.Option(
        None, "--dt", help="Physics step and output interval, s (default: the experiment's)."
    ),
    integrator: str = typer.Option(
        "rk4", "--integrator", help="semi_implicit_euler, rk4 or dopri5."
    ),
    control_dt: float = typer.Option(
        None, "--control-dt", help="Controller period, s (a multiple of dt)."
    ),
    derivative: str = typer.Option(
        "error_rate",
        "--derivative",
        help="PD derivative term: error_rate, error_difference (as a Simulink derivative block) or velocity.",
    ),
    no_limits: bool = typer.Option(
        False, "--no-effort-limits", help="Do not clamp efforts to the model's limits."
    ),
    noise: float = typer.Option(
        0.0, "--noise", help="Standard deviation of the position measurement noise (m or rad)."
    ),
    wn: float = typer.Option(
        20.0,
        "--wn",
        help="Bandwidth (rad/s) for computed torque, or for designed PD gains when the model has none.",
    ),
    plot_: bool = typer.Option(False, "--plot", help="Write the figures (PNG and SVG) into --out."),
    out: Path = typer.Option(Path("out"), "--out", help="Folder for figures and data."),
    save: Path = typer.Option(
        None, "--save", help="Write the trajectory to this .csv or .npz file."
    ),
    animate: Path = typer.Option(
        None, "--animate", help="Write an animation of the run to this .gif or .mp4 file."
    ),
    as_json: bool = typer.Option(False, "--json", help="Print the metrics as JSON (SI units)."),
) -> None:
    """Simulate a step (or smooth) move under a controller, in the Rust core, and print the
    step-response metrics per joint (rise, overshoot, settling, steady-state error, peak effort,
    energy). Units: SI (m, rad, s, N, N m)."""
    r = _load(robot)
    try:
        e = r.step_experiment(experiment) if r.experiments else None
    except ArmlabError as err:
        _fail(str(err))
    q0 = e["q0"] if e else (r.pose("home") if "home" in r.poses else np.zeros(r.n))
    target = np.array(goal, dtype=float) if goal else (e["goal"] if e else None)
    if target is None or target.shape != (r.n,):
        _fail(f"--goal: expected {r.n} joint values ({', '.join(r.joint_names)})")
    t_step = e["t_step"] if e else 0.0
    dur = duration if duration is not None else (e["duration"] if e else 5.0)
    step_dt = dt if dt is not None else (e["dt"] if e else 1e-3)
    try:
        ctrl = make_controller(r, controller, derivative, wn)
        ref = make_reference(r, reference, q0, target, t_step, 1.0)
        from rich.progress import Progress, SpinnerColumn, TimeElapsedColumn

        with Progress(
            SpinnerColumn(),
            "[progress.description]{task.description}",
            TimeElapsedColumn(),
            console=Console(stderr=True),
            transient=True,
            disable=as_json,
        ) as progress:
            progress.add_task(
                f"simulating {dur:g} s at dt = {step_dt:g} s ({integrator})", total=None
            )
            traj = armlab.simulate(
                r,
                ctrl,
                ref,
                q0=q0,
                duration=dur,
                dt=step_dt,
                integrator=integrator,
                control_dt=control_dt,
                noise=noise,
                effort_limits=not no_limits,
            )
    except ArmlabError as err:
        _fail(str(err))
    m = armlab.step_metrics(traj)
    written: list[Path] = []
    if save is not None:
        written.append(traj.to_npz(save) if save.suffix == ".npz" else traj.to_csv(save))
    if plot_:
        written += _write_figures(traj, out, f"{r.name}_{controller}_{reference}")
    if animate is not None:
        from armlab.viz import animation as _animate

        try:
            written.append(_animate.animate(traj, animate, fps=10))
        except ArmlabError as err:
            _fail(str(err))
    if as_json:
        _print_json({"metrics": m.as_dict(), "files": [str(p) for p in written]})
        return
    console.print(
        metrics_table(
            m,
            f"{r.name}: {CONTROLLERS[controller]}, {reference} reference, "
            f"{dur:g} s at {1 / step_dt:g} Hz, {integrator}",
        )
    )
    for p in written:
        console.print(f"wrote {p}")


@app.command()
def scenario(
    name: str = typer.Argument(..., help="The scenario: pick-and-place."),
    robot: str = typer.Argument("prrr", help=ROBOT_HELP),
    payload: float = typer.Option(2.0, "--payload", help="Payload mass, kg."),
    plot_: bool = typer.Option(False, "--plot", help="Write the figures (PNG and SVG) into --out."),
    out: Path = typer.Option(Path("out"), "--out", help="Folder for figures and data."),
) -> None:
    """Run a ready-made scenario: pick-and-place (approach, descend, grasp, lift, transfer, place,
    release, retreat, with the payload carried in between), straight tool lines solved by IK."""
    from armlab.sim import scenarios

    if name != "pick-and-place":
        _fail(f"scenario: expected pick-and-place, got {name!r}")
    r = _load(robot)
    try:
        run = scenarios.pick_and_place(r, payload_mass=payload)
    except ArmlabError as e:
        _fail(str(e))
    t = Table(title=f"{r.name}: pick and place with {payload:g} kg", title_justify="left")
    for c in (
        "phase",
        "from (s)",
        "to (s)",
        "payload",
        "tool at the end (m)",
        "max tool error (mm)",
    ):
        t.add_column(c, justify="left" if c in ("phase", "payload") else "right")
    tr, err = run.trajectory, run.tool_error
    for p in run.phases:
        sel = (tr.t >= p.t0) & (tr.t <= p.t1)
        end = tr.tool_position[np.nonzero(sel)[0][-1]]
        t.add_row(
            p.name,
            f"{p.t0:.2f}",
            f"{p.t1:.2f}",
            "held" if p.carrying else "-",
            ", ".join(f"{v:.4f}" for v in end),
            f"{err[sel].max() * 1e3:.3f}",
        )
    console.print(t)
    if plot_:
        for f in _write_figures(tr, out, f"{r.name}_pick_and_place"):
            console.print(f"wrote {f}")


# ----------------------------------------------------------------------------------------------------
# demo

REPORT_IK_TARGET = np.array(
    [[0.0, 0.0, -1.0, 0.3], [0.0, -1.0, 0.0, 0.1], [-1.0, 0.0, 0.0, 0.2], [0.0, 0.0, 0.0, 1.0]]
)


@app.command()
def demo(
    robot: str = typer.Argument("prrr", help=ROBOT_HELP),
    out: Path = typer.Option(Path("out"), "--out", help="Folder for the figures."),
) -> None:
    """The flagship workflow on the PRRR arm: the model, its kinematics, the report's IK example solved
    correctly, the report's PD step experiment (5 s at 1 kHz) with its metrics, and the figures."""
    import time

    from armlab.viz import plot

    started = time.perf_counter()
    r = _load(robot)
    console.rule(f"[bold]armlab demo: {r.name}")
    info(robot, as_json=False)
    home = r.pose("home") if "home" in r.poses else np.zeros(r.n)
    console.rule("forward kinematics at the home pose")
    print_fk(r, fk_dict(r, home))
    written: list[Path] = []
    out.mkdir(parents=True, exist_ok=True)
    files = [out / f"{r.name}.png", out / f"{r.name}.svg"]
    plot.save_robot_figure(r, home, files)
    written += files
    files = [out / f"{r.name}_frames.png"]
    plot.save_robot_figure(r, home, files, frames=True, alpha=0.45)
    written += files
    if r.name == "prrr":
        console.rule("the report's inverse-kinematics example, solved")
        console.print(
            "The report asks for R = [[0, 0, -1], [0, -1, 0], [-1, 0, 0]] at p = (0.3, 0.1, 0.2) m. A 4-joint "
            "arm reaches only a 4-dimensional set of poses: armlab finds every branch and says what misses.",
            highlight=False,
        )
        res = r.ik(REPORT_IK_TARGET)
        print_ik(r, dict(target=REPORT_IK_TARGET, target_kind="pose"), res, deg=True)
    if r.experiments and r.has_inertia:
        e = r.step_experiment(next(iter(r.experiments)))
        console.rule("the report's PD step experiment")
        step = ", ".join(
            f"{n} {'+' if d >= 0 else ''}{d:.4g} m"
            if jt == "prismatic"
            else f"{n} {math.degrees(d):+.4g} deg"
            for n, jt, d in zip(r.joint_names, r.joint_types, e["goal"] - e["q0"])
        )
        console.print(
            f"from {np.round(e['q0'], 6).tolist()} a step of ({step}) at t = {e['t_step']} s; "
            f"{e['duration']} s at {1 / e['dt']:g} Hz, RK4, the report's PD gains",
            highlight=False,
        )
        ctrl = armlab.PD.from_robot(r)
        ref = armlab.Step(e["goal"], t=e["t_step"], start=e["q0"])
        t0 = time.perf_counter()
        traj = armlab.simulate(r, ctrl, ref, q0=e["q0"], duration=e["duration"], dt=e["dt"])
        elapsed = time.perf_counter() - t0
        console.print(
            metrics_table(
                armlab.step_metrics(traj),
                f"with the effort limits of the design (simulated in {elapsed * 1e3:.0f} ms)",
            )
        )
        free = armlab.simulate(
            r, ctrl, ref, q0=e["q0"], duration=e["duration"], dt=e["dt"], effort_limits=False
        )
        console.print(
            metrics_table(
                armlab.step_metrics(free),
                "without effort limits (as in the report's Simscape model)",
            )
        )
        d = armlab.damping_ratios(r, ctrl.kp, ctrl.kd, e["goal"])
        console.print(
            "damping ratio of each joint at the goal (decoupled estimate): "
            + ", ".join(f"{n} {z:.3g}" for n, z in zip(r.joint_names, d["zeta"]))
            + "; a PD without gravity compensation settles g(q)/Kp away from its goal.",
            highlight=False,
        )
        written += _write_figures(traj, out, f"{r.name}_pd_step")
        written.append(traj.to_csv(out / f"{r.name}_pd_step.csv"))
    if r.name == "prrr" or r.ik_family is not None:
        from armlab import report as _report

        console.rule("the design report, redone")
        try:
            written.append(_report.build_report(r, out))
        except ArmlabError as err:
            console.print(f"[yellow]report not written:[/] {err}", highlight=False)
    console.rule("files")
    for p in written:
        console.print(f"wrote {p}")
    console.print(f"[dim]done in {time.perf_counter() - started:.1f} s[/]")


from armlab.cli.derive import register as _register_derive  # noqa: E402
from armlab.cli.report import register as _register_report  # noqa: E402
from armlab.cli.study import register as _register_study  # noqa: E402  (commands defined in their modules)
from armlab.cli.view import register as _register_view  # noqa: E402

_register_study(app)
_register_view(app)
_register_derive(app)
_register_report(app)


def main() -> None:
    """Entry point of the ``armlab`` command."""
    app()


if __name__ == "__main__":  # pragma: no cover
    main()
