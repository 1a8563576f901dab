"""Gain tuning: the objective's definition, one batch per generation, reproducibility, the same result
on a Dask cluster, and the command."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import armlab
from armlab.study import DaskRunner, Experiment, Objective, chunks
from armlab.study.metrics import trajectory_metrics
from armlab.viz import plot_tuning

FAST = Experiment(duration=0.5)


@pytest.fixture(scope="module")
def robot():
    return armlab.load("prrr")


def test_objective_text_form_and_errors():
    o = Objective.parse("settling=2, sse=0.5, aggregate=max")
    assert o.weights == (("settling", 2.0), ("steady_state", 0.5)) and o.aggregate == "max"
    assert Objective.parse("default") == Objective() == Objective.parse(None)
    assert "1*settling" in Objective().describe()
    for bad in ("speed=1", "settling=-1", "settling=abc", "settling=0"):
        with pytest.raises(armlab.ArgumentError):
            Objective.parse(bad)


def test_objective_is_the_stated_formula_of_the_step_metrics():
    """A 1 kg slider under PD (wn = 10 rad/s, zeta = 0.2, no gravity): J is computed from
    armlab.step_metrics exactly as the docstring says."""
    slider = armlab.Robot.from_dh(
        [dict(type="prismatic")],
        "modified",
        masses=[1.0],
        coms=[[0, 0, 0]],
        inertias=[np.eye(3) * 0.01],
        gravity_vector=[0, 0, 0],
        limits=[[-2.0, 2.0]],
    )
    exp = Experiment(
        gains={"kp": [100.0], "kd": [4.0]}, q0=[0.0], goal=[1.0], duration=3.0, dt=1e-4
    )
    setup = exp.resolve(slider)
    traj = armlab.simulate(
        slider, armlab.PD([100.0], [4.0]), armlab.Step([1.0]), q0=[0.0], duration=3.0, dt=1e-4
    )
    m = armlab.step_metrics(traj)
    weights = (("settling", 1.0), ("overshoot", 2.0), ("steady_state", 3.0), ("rise", 0.5))
    metrics, terms = trajectory_metrics(slider, traj, setup, Objective(weights))
    expected = (
        min(m.settling_time[0], 3.0) / 3.0
        + 2.0 * m.overshoot_percent[0] / 100
        + 3.0 * abs(m.steady_state_error[0]) / 1.0
        + 0.5 * m.rise_time[0] / 3.0
    )
    assert metrics["objective"] == pytest.approx(expected, rel=1e-12)
    z = 0.2
    assert terms["overshoot"] == pytest.approx(
        math.exp(-z * math.pi / math.sqrt(1 - z * z)), rel=3e-3
    )
    assert metrics["saturation_fraction"] == 0.0  # no effort limit


def test_each_generation_is_one_batch_and_the_result_improves(robot, monkeypatch, tmp_path):
    calls = []
    real = chunks.simulate_batch

    def counting(rbt, controllers, *a, **kw):
        calls.append(len(controllers))
        return real(rbt, controllers, *a, **kw)

    monkeypatch.setattr(chunks, "simulate_batch", counting)
    res = armlab.tune(robot, experiment=FAST, generations=3, population=12, seed=4)
    assert calls == [12] * 4  # the first population and three generations, one core call each
    assert res.evaluations == 48 and len(res.history) == 4
    assert res.value <= res.initial_value and res.value < 0.9 * res.initial_value
    assert [h["best"] for h in res.history] == sorted(
        (h["best"] for h in res.history), reverse=True
    )
    np.testing.assert_array_equal(res.initial_gains["kp"], robot.gains["pd"]["kp"])
    for k in ("kp", "kd"):
        ratio = res.gains[k] / res.initial_gains[k]
        assert ((ratio >= 0.1 - 1e-12) & (ratio <= 10 + 1e-12)).all()
    # the reported value is that of the tuned controller's own run
    again = armlab.simulate(
        robot, res.controller, armlab.Step(res.setup["goal"]), q0=res.setup["q0"], duration=0.5
    )
    assert trajectory_metrics(robot, again, res.setup, res.objective)[0]["objective"] == res.value
    fig = plot_tuning(res, tmp_path / "tune.svg")
    assert (tmp_path / "tune.svg").read_text().startswith("<?xml") and len(fig.axes) == 10
    assert "[controller.pd]" in res.gains_toml()


@pytest.mark.parametrize("method", ["de", "cmaes"])
def test_same_seed_same_result(robot, method):
    if method == "cmaes":
        pytest.importorskip("cma")
    state = np.random.get_state()[1].copy()  # noqa: NPY002
    a = armlab.tune(robot, experiment=FAST, method=method, generations=2, population=10, seed=7)
    b = armlab.tune(robot, experiment=FAST, method=method, generations=2, population=10, seed=7)
    for k in a.gains:
        np.testing.assert_array_equal(a.gains[k], b.gains[k])
    assert a.history == b.history and a.value == b.value
    c = armlab.tune(robot, experiment=FAST, method=method, generations=2, population=10, seed=8)
    assert c.history != a.history
    np.testing.assert_array_equal(np.random.get_state()[1], state)  # noqa: NPY002


def test_other_controllers_and_references(robot):
    res = armlab.tune(
        robot,
        "pd_gravity",
        reference="quintic",
        experiment=FAST,
        generations=1,
        population=10,
        seed=0,
        objective="tracking=1,saturation=1",
    )
    assert res.controller_kind == "pd_gravity" and isinstance(res.controller, armlab.PDGravity)
    assert res.value <= res.initial_value
    pid = armlab.tune(robot, "pid", experiment=FAST, generations=0, population=6, seed=0)
    assert set(pid.gains) == {"kp", "ki", "kd"} and pid.evaluations == 6
    with pytest.raises(armlab.ArgumentError, match="method"):
        armlab.tune(robot, method="newton")


def test_dask_cluster_gives_the_local_result(robot, dask_client):
    kw = dict(experiment=FAST, generations=2, population=10, seed=3)
    local = armlab.tune(robot, **kw)
    remote = armlab.tune(robot, runner=DaskRunner(client=dask_client), chunk_size=3, **kw)
    assert remote.runner == "dask" and remote.history == local.history
    for k in local.gains:
        np.testing.assert_array_equal(remote.gains[k], local.gains[k])


def test_tune_command(tmp_path, monkeypatch):
    import typer
    from typer.testing import CliRunner

    from armlab.cli.study import register

    app = typer.Typer()
    register(app)
    monkeypatch.chdir(tmp_path)
    r = CliRunner().invoke(
        app,
        [
            "tune",
            "prrr",
            "--controller",
            "pd",
            "--reference",
            "step",
            "--objective",
            "settling=1,overshoot=1,sse=1,saturation=1",
            "--generations",
            "2",
            "--population",
            "10",
            "--duration",
            "0.5",
            "--save-gains",
            "gains.toml",
        ],
    )
    assert r.exit_code == 0, r.output
    for text in ("gains (SI)", "kp before", "step response before", "step response after", "J"):
        assert text in r.output
    assert (tmp_path / "tune-prrr.png").stat().st_size > 20_000
    assert "[controller.pd]" in (tmp_path / "gains.toml").read_text()
    r = CliRunner().invoke(
        app,
        [
            "tune",
            "prrr",
            "--generations",
            "0",
            "--population",
            "5",
            "--duration",
            "0.3",
            "--json",
            "--no-plot",
        ],
    )
    assert r.exit_code == 0 and '"evaluations": 5' in r.output
    r = CliRunner().invoke(app, ["tune", "prrr", "--objective", "speed=1"])
    assert r.exit_code == 2 and "unknown term" in r.output


def test_example_runs(tmp_path):
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "examples" / "tune_prrr.py"
    spec = importlib.util.spec_from_file_location("tune_prrr_example", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    out = module.main(["--quick", "--out", str(tmp_path)])
    assert out["tune"].value <= out["tune"].initial_value
    for name in ("tune_prrr.png", "tuned_gains.toml", "montecarlo.csv", "sweep.csv", "sweep.png"):
        assert (tmp_path / name).stat().st_size > 0
