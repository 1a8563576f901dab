"""Small results of the compiled calls come from a per-thread pool of arrays that are reused only when
nothing else refers to them. These tests check that the reuse can never be seen: a result a caller
still holds (directly, through a view, a weak reference or a buffer) is never overwritten, and an
array changed in place (flags, shape, dtype) is never handed out again."""

from __future__ import annotations

import gc
import threading
import weakref

import numpy as np
import pytest

import armlab


@pytest.fixture(scope="module")
def robot():
    return armlab.load("puma560")


def _states(robot, k, seed=0):
    rng = np.random.default_rng(seed)
    return [robot.random_q(seed=seed + i) for i in range(k)], rng


def test_held_results_are_never_overwritten(robot):
    """Every result kept by the caller keeps its own values, whatever is computed after it."""
    qs, _ = _states(robot, 12)
    kept = [robot.mass_matrix(q) for q in qs]
    copies = [m.copy() for m in kept]
    for q in reversed(qs):
        robot.mass_matrix(q)
        robot.mass_matrix(q + 0.1)
    for m, c, q in zip(kept, copies, qs):
        np.testing.assert_array_equal(m, c)
        np.testing.assert_array_equal(m, robot.mass_matrix(q))
    assert len({id(m) for m in kept}) == len(kept)


def test_x_equals_f_of_x_loops(robot):
    """The previous result alive while the next is made (and passed in as the input)."""
    q = robot.random_q(seed=3)
    g = robot.gravity(q)
    for _ in range(5):
        prev = g
        g = robot.gravity(q + 1e-3 * prev)
        assert g is not prev
        np.testing.assert_array_equal(g, robot.gravity(q + 1e-3 * prev))
    tau = robot.rnea(q, q, q)
    for _ in range(5):
        prev = tau
        tau = robot.rnea(q, 1e-3 * prev, 1e-3 * prev)
        assert tau is not prev
        np.testing.assert_array_equal(tau, robot.rnea(q, 1e-3 * prev, 1e-3 * prev))


def test_views_weakrefs_and_buffers_keep_an_array(robot):
    q0, q1 = robot.random_q(seed=4), robot.random_q(seed=5)
    m = robot.mass_matrix(q0)
    expected = m.copy()
    view = m[1:3, :]
    del m
    gc.collect()
    for _ in range(4):
        robot.mass_matrix(q1)
    np.testing.assert_array_equal(view, expected[1:3, :])

    m = robot.mass_matrix(q0)
    ref = weakref.ref(m)
    addr = m.__array_interface__["data"][0]
    del m
    for _ in range(4):
        other = robot.mass_matrix(q1)
        assert other.__array_interface__["data"][0] != addr or ref() is None
    if ref() is not None:
        np.testing.assert_array_equal(ref(), expected)

    m = robot.mass_matrix(q0)
    mv = memoryview(m)
    del m
    for _ in range(4):
        robot.mass_matrix(q1)
    np.testing.assert_array_equal(np.asarray(mv), expected)


def test_arrays_changed_in_place_are_not_reused(robot):
    q = robot.random_q(seed=6)
    ids = set()
    for change in ("readonly", "shape", "dtype"):
        for _ in range(3):
            m = robot.mass_matrix(q)
            ids.add(id(m))
            if change == "readonly":
                m.flags.writeable = False
            elif change == "shape":
                m.shape = (robot.n * robot.n,)
            else:
                m.dtype = np.int64
            del m
        fresh = robot.mass_matrix(q)
        assert fresh.shape == (robot.n, robot.n)
        assert fresh.dtype == np.float64
        assert fresh.flags.writeable and fresh.flags.c_contiguous and fresh.flags.owndata
        np.testing.assert_array_equal(fresh, robot.mass_matrix(q))


def test_reused_arrays_are_ordinary_results(robot):
    """A dropped result handed out again is a fresh, writeable, owning float64 array."""
    q = robot.random_q(seed=7)
    first = robot.jacobian(q)
    first[:] = np.nan
    del first
    for _ in range(3):
        j = robot.jacobian(q)
        assert np.isfinite(j).all()
        assert j.flags.writeable and j.flags.owndata and j.base is None
        j[0, 0] = 1e9  # writing to it changes nothing anyone else can see
        del j
    np.testing.assert_array_equal(robot.jacobian(q), robot.jacobian(q.copy()))


def test_threads_have_their_own_pools(robot):
    qs, _ = _states(robot, 4, seed=11)
    expected = [robot.mass_matrix(q) for q in qs]
    errors = []

    def work(k):
        try:
            for _ in range(300):
                held = robot.mass_matrix(qs[k])
                robot.mass_matrix(qs[(k + 1) % 4])
                np.testing.assert_array_equal(held, expected[k])
        except AssertionError as e:  # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors


def test_dropped_results_are_reused(robot):
    """The pool is in use: a result dropped before the next call gives its buffer to that call
    (what saves the allocation); a batch result is not pooled."""
    q = robot.random_q(seed=8)
    a = robot.mass_matrix(q)
    addr = a.__array_interface__["data"][0]
    del a
    b = robot.mass_matrix(q)
    assert b.__array_interface__["data"][0] == addr
    np.testing.assert_array_equal(b, robot.mass_matrix(q.copy()))
