"""Monte Carlo robustness: perturbations within their bounds, reproducible spreads, and the command."""

from __future__ import annotations

import numpy as np
import pytest

import armlab
from armlab.study import DaskRunner, Experiment, Perturbation, build_robot, summarise

FAST = Experiment(duration=0.3)


@pytest.fixture(scope="module")
def robot():
    return armlab.load("prrr")


def test_perturbations_stay_within_their_bounds(robot):
    pert = Perturbation(mass=0.2, com=0.01, payload=(0.5, 1.5), noise=1e-4)
    mc = armlab.monte_carlo(robot, samples=20, perturbation=pert, experiment=FAST, seed=1)
    assert len(mc.rows) == 20 and not mc.failures
    masses = np.array([link.mass for link in robot.links])
    for r in mc.rows:
        scale = np.array([r[f"mass_scale_{k}"] for k in range(1, 5)])
        assert ((scale >= 0.8) & (scale <= 1.2)).all()
        assert all(abs(r[f"com_{a}_{k}"]) <= 0.01 for a in "xyz" for k in range(1, 5))
        assert 0.5 <= r["payload_mass"] <= 1.5
        assert r["total_mass"] == pytest.approx(scale @ masses + r["payload_mass"], rel=1e-12)
    assert mc.nominal["total_mass"] == pytest.approx(masses.sum(), rel=1e-12)
    assert "friction" not in pert.describe()  # the model's own friction is kept


def test_spread_statistics_and_reproducibility(robot):
    pert = Perturbation(mass=0.1, noise=2e-4)
    a = armlab.monte_carlo(robot, samples=16, perturbation=pert, experiment=FAST, seed=3)
    b = armlab.monte_carlo(robot, samples=16, perturbation=pert, experiment=FAST, seed=3)
    assert a.summary == b.summary
    energy = np.array([r["energy"] for r in a.rows])
    s = a.summary["energy"]
    assert s["mean"] == pytest.approx(energy.mean()) and s["std"] == pytest.approx(
        energy.std(ddof=1)
    )
    assert s["p5"] <= s["p50"] <= s["p95"] and s["n"] == 16 and s["std"] > 0
    assert summarise(a.rows, ["energy"])["energy"] == s
    # no perturbation, no noise: every sample is the nominal run
    still = armlab.monte_carlo(
        robot, samples=4, perturbation=Perturbation(mass=0.0), experiment=FAST
    )
    assert still.summary["objective"]["std"] == 0.0
    assert still.summary["objective"]["mean"] == still.nominal["objective"]


def test_controller_objects_and_gains(robot, tmp_path):
    kp, kd = robot.gains["pd"]["kp"] * 2, robot.gains["pd"]["kd"] * 2
    a = armlab.monte_carlo(robot, armlab.PD(kp, kd), samples=4, experiment=FAST, seed=0)
    b = armlab.monte_carlo(robot, {"kp": kp, "kd": kd}, samples=4, experiment=FAST, seed=0)
    assert a.summary == b.summary
    c = armlab.monte_carlo(robot, samples=4, experiment=FAST, seed=0)
    assert c.summary != a.summary
    with pytest.raises(armlab.ArgumentError, match="Monte Carlo runs"):
        armlab.monte_carlo(robot, armlab.TaskSpacePD(100.0, 10.0), samples=2, experiment=FAST)
    with pytest.raises(armlab.ArgumentError, match="mass"):
        Perturbation(mass=1.5)
    path = a.to_table(tmp_path / "mc.csv")
    assert len(path.read_text().splitlines()) == 5


def test_dask_cluster_gives_the_local_spread(robot, dask_client):
    pert = Perturbation(mass=0.1, payload=(0.0, 2.0), noise=1e-4)
    remote = armlab.monte_carlo(
        robot,
        samples=10,
        perturbation=pert,
        experiment=FAST,
        seed=5,
        runner=DaskRunner(client=dask_client),
        chunk_size=3,
    )
    local = armlab.monte_carlo(robot, samples=10, perturbation=pert, experiment=FAST, seed=5)
    assert remote.summary == local.summary and remote.runner == "dask"


def test_montecarlo_command(tmp_path):
    import typer
    from typer.testing import CliRunner

    from armlab.cli.study import register

    app = typer.Typer()
    register(app)
    gains = tmp_path / "gains.toml"
    gains.write_text(
        "[controller.pd]\nkp = [300000.0, 500.0, 2000.0, 1500.0]\n"
        "kd = [2000.0, 20.0, 1700.0, 50.0]\n"
    )
    args = [
        "montecarlo",
        "prrr",
        "--samples",
        "6",
        "--mass",
        "0.1",
        "--noise",
        "1e-4",
        "--duration",
        "0.3",
        "--gains",
        str(gains),
        "--out",
        str(tmp_path / "mc.csv"),
    ]
    r = CliRunner().invoke(app, args)
    assert r.exit_code == 0, r.output
    for text in ("spread of the metrics", "settling_time", "p95"):
        assert text in r.output
    assert len((tmp_path / "mc.csv").read_text().splitlines()) == 7
    r = CliRunner().invoke(
        app,
        [
            "montecarlo",
            "prrr",
            "--samples",
            "3",
            "--duration",
            "0.3",
            "--json",
            "--kp",
            "1e5,400,2000,1000",
        ],
    )
    assert r.exit_code == 0 and '"samples": 3' in r.output


def test_friction_is_perturbed_within_its_bounds():
    robot = armlab.load("prrr")
    res = armlab.monte_carlo(
        robot,
        armlab.PD.from_robot(robot),
        samples=4,
        perturbation=Perturbation(mass=0.0, viscous=(5.0, 10.0), coulomb=(0.5, 1.0)),
        experiment=Experiment(duration=0.3),
        seed=1,
    )
    assert all(r["status"] == "ok" for r in res.rows)
    for r in res.rows:
        assert 5.0 <= r["viscous_1"] <= 10.0 and 0.5 <= r["coulomb_4"] <= 1.0
    # the perturbed robot really carries that friction
    r0 = res.rows[0]
    perturbed = build_robot(robot, {k: r0[k] for k in r0 if k.startswith(("viscous_", "coulomb_"))})
    assert perturbed.joints[0].viscous == r0["viscous_1"]
    assert perturbed.joints[3].coulomb == r0["coulomb_4"]
    assert "viscous friction U[5, 10]" in res.perturbation.describe()
