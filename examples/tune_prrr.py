"""Tune the PRRR arm's PD gains, check how robust they are, and sweep the design around them.

1. Differential evolution tunes the PD gains on the step experiment (one batch of rollouts per
   generation) and the step responses before and after are drawn side by side.
2. A Monte Carlo study (link masses +-10 %, a payload of 0..2 kg, sensor noise) compares the spread
   of the metrics for the report's gains and the tuned ones.
3. A grid sweep of the arm length l3 and the payload mass with the tuned gains writes a results
   table and heat maps.

Writes into ./out (or the folder given with --out): tune_prrr.png, tuned_gains.toml,
montecarlo.csv, sweep.csv, sweep.png.

Run:

    .venv/bin/python examples/tune_prrr.py              # about a minute on two cores
    .venv/bin/python examples/tune_prrr.py --quick      # a few seconds, coarser everything
    .venv/bin/python examples/tune_prrr.py --dask tcp://scheduler:8786
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no window

import armlab  # noqa: E402
from armlab.study import Experiment, Perturbation, make_runner  # noqa: E402
from armlab.viz import plot_sweep, plot_tuning  # noqa: E402


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out"))
    ap.add_argument("--quick", action="store_true", help="short runs, few generations and points")
    ap.add_argument("--dask", default=None, help="a Dask scheduler address (tcp://host:8786)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    quick = args.quick
    robot = armlab.load("prrr")
    experiment = Experiment(duration=1.0 if quick else 2.0)
    runner = make_runner(args.dask)
    try:
        # 1. tune
        res = armlab.tune(
            robot,
            "pd",
            experiment=experiment,
            objective="settling=1,overshoot=1,steady_state=1,saturation=1",
            generations=3 if quick else 25,
            population=12 if quick else None,
            seed=args.seed,
            runner=runner,
        )
        plot_tuning(res, args.out / "tune_prrr.png")
        (args.out / "tuned_gains.toml").write_text(res.gains_toml())
        print(f"objective: {res.objective.describe()}")
        print(
            f"J: {res.initial_value:.3f} with the report's gains -> {res.value:.3f} tuned "
            f"({res.evaluations} rollouts, {res.rollouts_per_second:.0f} rollouts/s)"
        )
        for k in res.gains:
            print(
                f"  {k}: {res.initial_gains[k].round(1).tolist()} -> {res.gains[k].round(1).tolist()}"
            )

        # 2. Monte Carlo of both controllers
        pert = Perturbation(mass=0.1, payload=(0.0, 2.0), noise=1e-4)
        samples = 8 if quick else 100
        spread = {}
        for label, gains in (("report", res.initial_gains), ("tuned", res.gains)):
            mc = armlab.monte_carlo(
                robot,
                gains,
                samples=samples,
                perturbation=pert,
                experiment=experiment,
                seed=args.seed,
                runner=runner,
            )
            spread[label] = mc.summary
            if label == "tuned":
                mc.to_table(args.out / "montecarlo.csv")
            s = mc.summary["objective"]
            print(
                f"Monte Carlo ({label} gains, {pert.describe()}): J mean {s['mean']:.3f}, "
                f"std {s['std']:.3f}, p95 {s['p95']:.3f}; {len(mc.failures)} failed"
            )

        # 3. design sweep around the tuned gains
        tuned = Experiment(**{**experiment.to_dict(), "gains": res.gains})
        vary = (
            ["l3=0.3:0.7:3", "payload_mass=0:4:2"]
            if quick
            else ["l3=0.3:0.7:9", "payload_mass=0:5:6"]
        )
        sw = armlab.sweep(
            robot,
            vary,
            experiment=tuned,
            seed=args.seed,
            out=args.out / "sweep.csv",
            overwrite=True,
            runner=runner,
            workspace_samples=5_000 if quick else 50_000,
        )
        plot_sweep(sw, args.out / "sweep.png")
        print(
            f"sweep: {len(sw.rows)} points, {len(sw.failures)} not ok, {sw.elapsed:.1f} s -> "
            f"{sw.path}"
        )
    finally:
        runner.close()
    return {"tune": res, "montecarlo": spread, "sweep": sw}


if __name__ == "__main__":
    main()
