"""Studies over many simulations, run locally or on Dask: design sweeps, gain tuning and Monte Carlo
robustness. The three studies are :func:`armlab.sweep`, :func:`armlab.tune` and
:func:`armlab.monte_carlo` (the ``armlab sweep|tune|montecarlo`` commands); this package is the
public face of what they take and give, so callers write ``from armlab.study import Experiment``,
not the modules inside it.

>>> import armlab
>>> from armlab.study import Experiment
>>> res = armlab.sweep("prrr", ["payload_mass=0,2"], experiment=Experiment(duration=0.3),
...                    workspace_samples=0)
>>> [r["status"] for r in res.rows]
['ok', 'ok']

The modules, by concern: ``objective`` (the cost), ``experiment`` (what a point simulates),
``parameters`` (names, ``--vary`` grammar, grids and random points), ``variants`` (the robot of a
point), ``metrics`` (the columns of a row), ``chunks`` (one chunk of points, the function a worker
runs), ``runners`` (local and Dask), ``table`` (results files and resuming), and one module a study:
``sweep``, ``tune``, ``robustness``.
"""

from armlab.study.experiment import CONTROLLERS, REFERENCES, Experiment
from armlab.study.metrics import workspace_volume
from armlab.study.objective import OBJECTIVE_TERMS, Objective
from armlab.study.parameters import (
    Parameter,
    grid_points,
    parameter_names,
    parse_vary,
    random_points,
)
from armlab.study.robustness import MonteCarloResult, Perturbation, summarise
from armlab.study.runners import DaskRunner, LocalRunner, make_runner
from armlab.study.sweep import SweepResult
from armlab.study.table import read_table
from armlab.study.tune import METHODS, TuneResult
from armlab.study.variants import build_robot

__all__ = [
    "CONTROLLERS",
    "METHODS",
    "OBJECTIVE_TERMS",
    "REFERENCES",
    "DaskRunner",
    "Experiment",
    "LocalRunner",
    "MonteCarloResult",
    "Objective",
    "Parameter",
    "Perturbation",
    "SweepResult",
    "TuneResult",
    "build_robot",
    "grid_points",
    "make_runner",
    "parameter_names",
    "parse_vary",
    "random_points",
    "read_table",
    "summarise",
    "workspace_volume",
]
