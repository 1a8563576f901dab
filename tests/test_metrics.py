"""Step and tracking metrics (armlab.sim.metrics) on responses whose metrics are known in closed form,
and on a simulated second-order joint.

Synthetic responses are sampled finely (1e-5 s), so the metrics, which interpolate crossings linearly,
match the closed forms to about the sampling interval.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import armlab
from armlab.sim.metrics import tracking_rms


@pytest.fixture(scope="module")
def slider():
    """One prismatic joint of 1 kg without gravity."""
    return armlab.Robot.from_dh(
        [dict(type="prismatic")],
        "modified",
        masses=[1.0],
        coms=[[0, 0, 0]],
        inertias=[np.eye(3) * 0.01],
        gravity_vector=[0, 0, 0],
        names=["x"],
    )


def _run(robot, t, q, q_ref, tau=None, qd=None):
    """A Trajectory of one joint from sampled arrays (the metrics read t, q, qd, tau, q_ref)."""
    col = lambda a: np.asarray(a, float).reshape(-1, 1)  # noqa: E731
    qd = np.gradient(q, t) if qd is None else qd
    tau = np.zeros_like(q) if tau is None else tau
    z = np.zeros((t.size, 1))
    return armlab.Trajectory(robot, t, col(q), col(qd), z, col(tau), col(q_ref), z)


def test_first_order_response(slider):
    """x = 1 - exp(-t / T): rise (10-90 %) T ln 9, 2 % settling T ln 50, no overshoot."""
    T, step_at = 0.2, 0.1
    t = np.arange(0.0, 3.0, 1e-5)
    s = np.clip(t - step_at, 0.0, None)
    q = 0.5 * (1 - np.exp(-s / T))
    q_ref = np.where(t >= step_at, 0.5, 0.0)
    m = armlab.step_metrics(_run(slider, t, q, q_ref))
    assert m.step[0] == pytest.approx(0.5, abs=1e-12)
    assert m.rise_time[0] == pytest.approx(T * math.log(9), abs=2e-5)
    assert m.settling_time[0] == pytest.approx(T * math.log(50), abs=2e-5)
    assert m.overshoot_percent[0] == 0.0
    assert m.steady_state_error[0] == pytest.approx(0.5 * math.exp(-(3.0 - 1e-5 - step_at) / T))
    m5 = armlab.step_metrics(_run(slider, t, q, q_ref), band=0.05)
    assert m5.settling_time[0] == pytest.approx(T * math.log(20), abs=2e-5)


def test_underdamped_response_and_a_response_that_never_settles(slider):
    z, wn = 0.3, 6.0
    wd = wn * math.sqrt(1 - z * z)
    t = np.arange(0.0, 4.0, 1e-5)
    x = 1 - np.exp(-z * wn * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t))
    m = armlab.step_metrics(_run(slider, t, x, np.ones_like(t)), t_step=0.0)
    assert m.overshoot_percent[0] == pytest.approx(
        100 * math.exp(-z * math.pi / math.sqrt(1 - z * z)), rel=1e-6
    )
    # settling: the last time |x - 1| > 2 %, found on the samples independently of the metric
    outside = np.nonzero(np.abs(x - 1) > 0.02)[0]
    assert m.settling_time[0] == pytest.approx(t[outside[-1] + 1], abs=1e-12)
    drifting = armlab.step_metrics(_run(slider, t, 1.1 * x, np.ones_like(t)), t_step=0.0)
    assert drifting.settling_time[0] == math.inf  # 10 % off at the end: never inside the band


def test_effort_energy_and_tracking_rms_against_numpy(slider):
    rng = np.random.default_rng(7)
    t = np.linspace(0.0, 1.0, 1001)
    q, q_ref = rng.normal(size=t.size), rng.normal(size=t.size)
    tau, qd = rng.normal(size=t.size), rng.normal(size=t.size)
    run = _run(slider, t, q, q_ref, tau=tau, qd=qd)
    m = armlab.step_metrics(run)
    dt = np.diff(t, append=t[-1])  # each effort held until the next sample
    assert m.energy[0] == pytest.approx(float(np.sum(np.abs(tau * qd) * dt)), rel=1e-12)
    assert m.peak_effort[0] == float(np.abs(tau).max())
    expected = math.sqrt(float(np.mean((q_ref - q) ** 2)))
    assert m.tracking_rms[0] == pytest.approx(expected, rel=1e-12)
    assert tracking_rms(run)[0] == pytest.approx(expected, rel=1e-12)


def test_step_metrics_of_a_known_second_order_response(slider):
    """A simulated PD-controlled mass: overshoot and settling of its closed-form response."""
    kp, kd = 100.0, 4.0  # wn = 10 rad/s, zeta = 0.2
    traj = armlab.simulate(
        slider,
        armlab.PD([kp], [kd]),
        armlab.Step([1.0], t=0.0, start=[0.0]),
        duration=10.0,
        dt=1e-4,
        hard_stop="none",
    )
    met = armlab.step_metrics(traj)
    z, wn = 0.2, 10.0
    assert met.overshoot_percent[0] == pytest.approx(
        100 * math.exp(-z * math.pi / math.sqrt(1 - z * z)), rel=2e-3
    )
    # 2 % settling of the envelope: about 4 / (zeta wn) = 2 s (within one oscillation period)
    envelope = 4 / (z * wn)  # 2 s
    assert 0.7 * envelope < met.settling_time[0] < 1.1 * envelope
    assert abs(met.steady_state_error[0]) < 1e-6
    assert met.peak_effort[0] == pytest.approx(kp, rel=1e-9)


def test_rows_and_dict_name_the_joints_and_units(slider):
    t = np.linspace(0.0, 1.0, 101)
    m = armlab.step_metrics(_run(slider, t, np.minimum(t * 2, 1.0), np.ones_like(t)), t_step=0.0)
    assert list(m.as_dict()) == ["x"] and set(m.as_dict()["x"]) >= {
        "rise_time",
        "overshoot_percent",
    }
    row = m.rows()[0]
    assert row[0] == "x" and row[1].endswith(" m") and row[6].endswith(" N")


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(band=float("nan")), "band: expected a number >= 0 and <= 1"),
        (dict(band=-0.1), "band: expected a number >= 0 and <= 1"),
        (dict(band=0.0), "band: expected a fraction of the step > 0"),
        (dict(band="2 %"), "band: expected a number"),
        (dict(t_step=float("nan")), r"t_step\[0\] is NaN"),
        (dict(t_step=[0.1, 0.2]), "t_step: expected one time or 1"),
    ],
)
def test_bad_metric_options_name_the_argument(slider, kwargs, message):
    t = np.linspace(0.0, 1.0, 101)
    run = _run(slider, t, np.minimum(t * 2, 1.0), np.ones_like(t))
    with pytest.raises(armlab.ArmlabError, match=message):
        armlab.step_metrics(run, **kwargs)
    with pytest.raises(armlab.ArgumentError, match="traj: expected a Trajectory"):
        armlab.step_metrics(None)


def test_numpy_scalars_are_numbers(slider):
    t = np.linspace(0.0, 1.0, 101)
    run = _run(slider, t, np.minimum(t * 2, 1.0), np.ones_like(t))
    a = armlab.step_metrics(run, band=0.05, t_step=0.0)
    b = armlab.step_metrics(run, band=np.float32(0.05), t_step=np.array(0.0))
    assert a.settling_time[0] == pytest.approx(b.settling_time[0], abs=1e-6)
