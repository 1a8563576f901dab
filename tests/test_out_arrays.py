"""``out=`` arrays: the compiled calls write into a caller's buffer instead of a new array, with the
same values, and reject buffers of the wrong shape, dtype or layout, read-only ones and ones that
share memory with an input."""

from __future__ import annotations

import numpy as np
import pytest

import armlab
from armlab.errors import ShapeError


@pytest.fixture(scope="module")
def robot():
    return armlab.load("prrr")


def _calls(robot, q, qd, qdd):
    return {
        "fk": (robot.fk, (q,)),
        "fk_all": (robot.fk_all, (q,)),
        "jacobian": (robot.jacobian, (q,)),
        "rnea": (robot.rnea, (q, qd, qdd)),
        "mass_matrix": (robot.mass_matrix, (q,)),
        "inverse_mass_matrix": (robot.inverse_mass_matrix, (q,)),
        "coriolis": (robot.coriolis, (q, qd)),
        "gravity": (robot.gravity, (q,)),
        "bias": (robot.bias, (q, qd)),
        "forward_dynamics": (robot.forward_dynamics, (q, qd, qdd)),
    }


@pytest.mark.parametrize("rows", [None, 7])
def test_out_matches_new_arrays(robot, rows):
    rng = np.random.default_rng(3)
    shape = (robot.n,) if rows is None else (rows, robot.n)
    q = robot.random_q(rows, seed=1) if rows else robot.random_q(seed=1)
    qd, qdd = rng.uniform(-1, 1, shape), rng.uniform(-1, 1, shape)
    for name, (fn, args) in _calls(robot, q, qd, qdd).items():
        expected = fn(*args)
        out = np.full(expected.shape, np.nan)
        got = fn(*args, out=out)
        assert got is out, name
        np.testing.assert_array_equal(out, expected, err_msg=name)
        # the class methods (robots without inertia use them) pass out= through as well
        again = np.full(expected.shape, np.nan)
        getattr(armlab.Robot, name)(robot, *args, out=again)
        np.testing.assert_array_equal(again, expected, err_msg=name)
    if rows:
        for name in ("kinetic_energy", "potential_energy"):
            fn = getattr(robot, name)
            args = (q, qd) if name == "kinetic_energy" else (q,)
            out = np.full(rows, np.nan)
            assert fn(*args, out=out) is out
            np.testing.assert_array_equal(out, fn(*args), err_msg=name)


def test_bad_out_arrays_are_rejected(robot):
    q = robot.random_q(seed=2)
    qs = robot.random_q(5, seed=2)
    cases = [
        (lambda o: robot.mass_matrix(q, out=o), np.zeros((4, 3)), "shape (4, 4)"),
        (lambda o: robot.mass_matrix(q, out=o), np.zeros((4, 4), dtype=np.float32), "float64"),
        (lambda o: robot.mass_matrix(q, out=o), np.zeros((4, 4), order="F"), "C-contiguous"),
        (lambda o: robot.fk(qs, out=o), np.zeros((4, 4)), "shape (5, 4, 4)"),
        (lambda o: robot.gravity(q, out=o), [0.0, 0.0, 0.0, 0.0], "float64 numpy array"),
    ]
    for call, out, words in cases:
        with pytest.raises(
            ShapeError, match="out: .*" + words.replace("(", r"\(").replace(")", r"\)")
        ):
            call(out)
    frozen = np.zeros(4)
    frozen.flags.writeable = False
    with pytest.raises(ShapeError, match="not writeable"):
        robot.gravity(q, out=frozen)
    with pytest.raises(ShapeError, match="out: not supported"):
        robot.kinetic_energy(q, q, out=np.zeros(1))


def test_out_may_not_alias_an_input(robot):
    q = robot.random_q(seed=4)
    qd = np.zeros(robot.n)
    with pytest.raises(ShapeError, match="shares memory"):
        robot.rnea(q, qd, qd.copy(), out=qd)
    qs = robot.random_q(6, seed=4)
    qds = np.zeros_like(qs)
    with pytest.raises(ShapeError, match="out: "):
        robot.bias(qs, qds, out=qds)
    # nothing was written
    assert not qds.any()
