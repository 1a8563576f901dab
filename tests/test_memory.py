"""Sizes that come from the user never abort the process: results too large for the memory there is
are a ``MemoryError`` that says how much was asked for (run in a child process under an address-space
limit, so nothing here needs that memory)."""

from __future__ import annotations

import subprocess
import sys

import pytest

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="RLIMIT_AS is Linux's")

LIMITED = """
import resource
resource.setrlimit(resource.RLIMIT_AS, (3 * 2**30, 3 * 2**30))
import numpy as np, armlab
r = armlab.load("prrr")
try:
    {call}
except MemoryError as e:
    print("MemoryError:", e)
"""


@pytest.mark.parametrize(
    ("call", "message"),
    [
        ("r.fk_all(np.zeros((10**7, 4)))", "could not allocate 7.68 GB for a result of shape"),
        (
            "armlab.simulate(r, armlab.PD.from_robot(r), armlab.Step(r.pose('home')), "
            "q0=r.pose('home'), duration=5e4, dt=1e-3)",
            "could not allocate",
        ),
    ],
)
def test_a_result_too_large_is_a_memory_error_not_an_abort(call, message):
    p = subprocess.run(
        [sys.executable, "-c", LIMITED.format(call=call)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr[-2000:]
    assert "MemoryError:" in p.stdout and message in p.stdout, p.stdout
    assert "panicked" not in p.stderr and "PanicException" not in p.stderr
