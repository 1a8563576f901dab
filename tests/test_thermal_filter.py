"""The winding's thermal filter (armlab.drives._thermal._filter_uniform: the first-order recurrence
x_{k+1} = a x_k + (1 - a) u_k from rest, in closed form by blocks) against scipy.signal.lfilter
running the same recurrence, on random loads and decays from a millionth to e^-30 a sample."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.signal import lfilter

from armlab.drives._thermal import _filter_uniform


@settings(max_examples=300, deadline=None)
@given(
    n=st.integers(0, 30_000),
    log_rate=st.floats(-6.5, 1.5),
    scale=st.floats(-3, 6),
    seed=st.integers(0, 2**32 - 1),
    powers=st.booleans(),
)
def test_the_filter_is_the_recurrence(n, log_rate, scale, seed, powers):
    a = float(np.exp(-(10.0**log_rate)))
    u = np.random.default_rng(seed).uniform(0.0, 1.0, n) ** 2 * 10.0**scale
    ref = np.r_[0.0, lfilter([1.0 - a], [1.0, -a], u)] if n else np.zeros(1)
    ours = _filter_uniform(a, u, a ** np.arange(n + 1) if powers else None)
    assert ours.shape == (n + 1,)
    # every term is non-negative: relative agreement sample by sample
    assert np.all(np.abs(ours - ref) <= 1e-12 * ref + 1e-300)


def test_no_decay_and_no_memory_are_the_recurrence():
    u = np.array([1.0, 4.0, 9.0])
    assert np.array_equal(_filter_uniform(1.0, u), np.zeros(4))  # a = 1: x stays at rest
    assert np.array_equal(_filter_uniform(0.0, u), np.r_[0.0, u])  # a = 0: x follows u
