"""Simulation, controllers, sweeps and Monte Carlo on kinematic trees: the Franka Panda of
example-robot-data (finger 2 a mimic of finger 1: n = 8 coordinates, nb = 9 joints), the UR5 (a
chain with fixed frames) and a hand-built branching tree with a mimic joint. Gains are (n,), one per
independent coordinate; every state is (n,).

Tolerances: a pose held by PD + gravity compensation to 2e-5 m or rad after 2 s from a 0.01
offset; computed-torque tracking of a quintic within 5e-4 (the torque is held over each 1 ms
period); the energy of a passive tree (tau = 0, no friction, no hard stops) conserved over 1 s to
2e-7 (rk4, dt = 1 ms) and 1e-9 (dopri5) of its kinetic energy scale; the simulated accelerations
equal ``robot.forward_dynamics`` to 1e-9; the reduced (mimic) model's trajectory mapped to the full
tree by ``q_full = G q + b`` satisfies the full tree's equations of motion projected by ``G^T``
to 1e-8 of the torque scale."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import armlab
from armlab.io import toml
from armlab.model.parts import Frame, Link, general_joint, pose_matrix
from armlab.model.robot import Robot
from armlab.sim import scenarios
from armlab.sim.simulate import INTEGRATORS
from armlab.study import Experiment, Perturbation, build_robot
from helpers.robot_data import PANDA, UR5, erd


def _link(name: str, mass: float, rng: np.random.Generator) -> Link:
    """A link with a random CoM and a random physical inertia (triangle inequality met)."""
    r = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    p = rng.uniform(0.5, 1.0, 3)
    p[2] = min(p[2], p[0] + p[1])
    return Link(name, mass, rng.uniform(-0.05, 0.05, 3), r @ np.diag(p * 0.01) @ r.T)


def branching_tree() -> Robot:
    """Five joints, four coordinates: ``j1`` on the base; ``j2`` and the prismatic ``f1`` both on
    link ``a`` (a branch); ``j3`` on ``b``; the prismatic ``f2`` on ``a`` mimics ``f1`` (``f2 =
    -f1 + 0``); a named frame on ``c``; the tool on ``d``; the model's own PD gains."""
    rng = np.random.default_rng(11)
    joints = [
        general_joint("j1", "revolute", (-3, 3), (0, 0, 0.2), (0, 0, 0), (0, 0, 1)),
        general_joint("j2", "revolute", (-3, 3), (0.1, 0, 0.2), (0, 0.3, 0), (0, 1, 0)),
        general_joint("f1", "prismatic", (-0.05, 0.05), (-0.1, 0.05, 0.1), (0, 0, 0), (1, 0, 0)),
        general_joint("j3", "revolute", (-3, 3), (0, 0, 0.3), (0.2, 0, 0), (1, 0, 1)),
        general_joint("f2", "prismatic", (-0.05, 0.05), (-0.1, -0.05, 0.1), (0, 0, 0), (1, 0, 0)),
    ]
    links = [
        _link(k, m, rng) for k, m in (("a", 2.0), ("b", 1.2), ("c", 0.3), ("d", 0.6), ("e", 0.3))
    ]
    return Robot(
        name="branching", convention="general", joints=joints, links=links,
        parents=[-1, 0, 0, 1, 0], mimic={"f2": ("f1", -1.0, 0.0)},
        frames=[Frame("pad", "c", pose_matrix((0, 0, 0.04), (0, 0, 0)))],
        tool=pose_matrix((0.05, 0.15, 0)), tool_link="d",
        gains={"pd": {"kp": [60.0, 40.0, 30.0, 8.0], "kd": [8.0, 5.0, 2.0, 1.0]}},
        poses={"home": [0.3, 0.4, 0.01, -0.2]},
    )  # fmt: skip


@pytest.fixture(scope="module")
def panda() -> Robot:
    return armlab.load(erd(PANDA))


@pytest.fixture(scope="module")
def ur5() -> Robot:
    return armlab.load(erd(UR5))


@pytest.fixture(scope="module")
def tree() -> Robot:
    return branching_tree()


@pytest.fixture(params=["panda", "ur5", "tree"])
def robot(request) -> Robot:
    return request.getfixturevalue(request.param)


def _pose(robot: Robot) -> np.ndarray:
    """A pose (n,) inside the limits: the middle of each bounded range, 0.4 rad for the UR5's
    +-2 pi joints, the model's ``home`` when it has one."""
    if "home" in robot.poses:
        return robot.pose("home")
    lo, hi = robot.limits.T
    return np.where(hi - lo < 6.3, 0.5 * (lo + hi), 0.4)


def _offset(robot: Robot, size: float) -> np.ndarray:
    """``size`` per coordinate (rad), a tenth of it on prismatic ones (m)."""
    return np.where(np.array(robot.joint_types) == "prismatic", 0.1 * size, size)


def _gains(robot: Robot, q: np.ndarray, wn: float = 10.0) -> tuple[np.ndarray, np.ndarray]:
    """PD gains (n,) for ``wn`` rad/s, critically damped, at the inertia ``M_ii(q)``."""
    m = np.diag(robot.mass_matrix(q))
    return m * wn**2, 2 * wn * m


def _full_tree(robot: Robot) -> Robot:
    """The same tree with every mimic joint read as a coordinate of its own (nb coordinates)."""
    d = robot.to_dict()
    for key in ("poses", "controller", "experiment"):  # (n,) each: not of the full tree
        d.pop(key, None)
    for j in d["joint"]:
        j.pop("mimic", None)
    return toml.parse(d, f"<{robot.name} without mimic>")


def test_the_models(panda, ur5, tree):
    assert (panda.n, panda.nb, panda.is_tree) == (8, 9, True)
    assert (ur5.n, ur5.nb) == (6, 6)
    assert (tree.n, tree.nb, tree.is_tree) == (4, 5, True)
    assert tree.coupling[0].shape == (5, 4)


# ------------------------------------------------------------------ controllers


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_pd_gravity_holds_a_pose(robot, integrator):
    q0 = _pose(robot)
    kp, kd = _gains(robot, q0)
    ctrl = armlab.PDGravity(kp, kd)
    start = q0 + _offset(robot, 0.01)
    traj = armlab.simulate(
        robot, ctrl, armlab.Step(q0), q0=start, duration=2.0, integrator=integrator
    )
    assert traj.q.shape == (2001, robot.n) and traj.tau.shape == (2001, robot.n)
    assert np.abs(traj.q[-1] - q0).max() < 2e-5
    assert np.abs(traj.qd[-1]).max() < 1e-4
    # at the pose already, the torque is g(q) from the first sample and nothing moves
    still = armlab.simulate(robot, ctrl, armlab.Step(q0), q0=q0, duration=0.2)
    assert np.abs(still.q - q0).max() < 1e-12
    np.testing.assert_allclose(still.tau[0], robot.gravity(q0), rtol=0, atol=1e-12)


def test_gains_from_the_model(tree):
    q0 = tree.pose("home")
    ctrl = armlab.PDGravity.from_robot(tree)
    assert np.shape(ctrl.kp) == (tree.n,)
    traj = armlab.simulate(tree, ctrl, armlab.Step(q0), q0=q0 + _offset(tree, 0.01), duration=2.0)
    assert np.abs(traj.q[-1] - q0).max() < 2e-5
    pd = armlab.PD.from_robot(tree)  # no gravity compensation: a steady-state error
    traj = armlab.simulate(tree, pd, armlab.Step(q0), q0=q0, duration=3.0)
    e_ss = np.linalg.solve(np.diag(pd.kp), tree.gravity(traj.q[-1]))
    np.testing.assert_allclose(q0 - traj.q[-1], e_ss, atol=1e-6)
    with pytest.raises(armlab.ShapeError, match="kp: expected 4 gains, got 5"):
        armlab.simulate(tree, armlab.PD(np.ones(tree.nb), 1.0), armlab.Step(q0), duration=0.1)


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_computed_torque_tracks_a_quintic(robot, integrator):
    q0 = _pose(robot)
    q1 = q0 + _offset(robot, 0.2)
    ref = armlab.Quintic(q0, q1, 0.0, 1.0)
    ctrl = armlab.ComputedTorque.from_bandwidth(20.0, 1.0)
    traj = armlab.simulate(
        robot, ctrl, ref, q0=q0, duration=1.2, integrator=integrator, effort_limits=False
    )
    assert np.abs(traj.error).max() < 5e-4
    assert np.abs(traj.q[-1] - q1).max() < 1e-5


def test_task_space_pd_holds_the_tool(robot):
    q0 = _pose(robot)
    ctrl = armlab.TaskSpacePD(kp=400.0, kd=40.0, joint_kd=0.5)
    traj = armlab.simulate(robot, ctrl, armlab.Step(q0), q0=q0, duration=0.3)
    np.testing.assert_allclose(
        traj.tool_position, np.tile(robot.fk(q0)[:3, 3], (301, 1)), atol=1e-9
    )


def test_batch_runs_equal_single_runs(panda):
    q0 = _pose(panda)
    kp, kd = _gains(panda, q0)
    ctrls = [armlab.PDGravity(kp * f, kd * f) for f in (0.5, 1.0)]
    start = q0 + _offset(panda, 0.02)
    batch = armlab.simulate_batch(panda, ctrls, armlab.Step(q0), q0=start, duration=0.3)
    for c, b in zip(ctrls, batch):
        single = armlab.simulate(panda, c, armlab.Step(q0), q0=start, duration=0.3)
        np.testing.assert_array_equal(b.q, single.q)
    cols = batch[0].columns()
    assert "q_panda_finger_joint1" in cols and "q_panda_finger_joint2" not in cols


# ------------------------------------------------------------------ dynamics of the loop


@pytest.mark.parametrize(("integrator", "tol"), [("rk4", 2e-7), ("dopri5", 1e-9)])
def test_a_passive_tree_conserves_energy(robot, integrator, tol):
    # the files' joint damping taken out: a passive tree without friction keeps its energy
    bare = [dataclasses.replace(j, viscous=0.0, coulomb=0.0, stribeck=0.0) for j in robot.joints]
    robot = robot._replaced(joints=bare)
    assert not (robot.viscous.any() or robot.coulomb.any() or robot.stribeck.any())
    q0 = _pose(robot)
    qd0 = _offset(robot, 0.5)
    traj = armlab.simulate(
        robot, armlab.PD(0.0, 0.0), armlab.Step(q0), q0=q0, qd0=qd0, duration=1.0,
        integrator=integrator, hard_stop="none", effort_limits=False,
    )  # fmt: skip
    assert not traj.tau.any()
    kinetic = robot.kinetic_energy(traj.q, traj.qd)
    energy = kinetic + robot.potential_energy(traj.q)
    scale = max(kinetic.max(), 1.0)
    assert np.abs(energy - energy[0]).max() < tol * scale
    assert np.ptp(kinetic) > 1e-3 * scale  # energy really moved between kinetic and potential


def test_simulated_accelerations_are_the_forward_dynamics(robot):
    q0 = _pose(robot)
    kp, kd = _gains(robot, q0, wn=5.0)
    traj = armlab.simulate(
        robot, armlab.PD(kp, kd), armlab.Step(q0 + _offset(robot, 0.1)), q0=q0, duration=0.5,
        hard_stop="none",
    )  # fmt: skip
    assert np.abs(traj.tau).max() > 0.1
    qdd = robot.forward_dynamics(traj.q, traj.qd, traj.tau)
    np.testing.assert_allclose(traj.qdd, qdd, rtol=0, atol=1e-9 * max(1.0, np.abs(qdd).max()))
    # and they satisfy tau = M qdd + C qd + g
    tau = robot.rnea(traj.q, traj.qd, traj.qdd)
    np.testing.assert_allclose(tau, traj.tau, rtol=0, atol=1e-8 * max(1.0, np.abs(tau).max()))


@pytest.mark.parametrize("name", ["panda", "tree"])
def test_the_mimic_model_moves_as_the_full_tree(request, name):
    """The reduced model's run, mapped to every joint by ``q_full = G q + b`` (rates and
    accelerations by G), satisfies the full tree's equations of motion projected by ``G^T``: the
    constraint keeps the mimic joints coupled, and its force does no work along the coordinates."""
    robot = request.getfixturevalue(name)
    full = _full_tree(robot)
    assert (full.n, full.nb) == (robot.nb, robot.nb)
    G, b = robot.coupling
    q0 = _pose(robot)
    kp, kd = _gains(robot, q0, wn=5.0)
    traj = armlab.simulate(
        robot, armlab.PDGravity(kp, kd), armlab.Quintic(q0, q0 + _offset(robot, 0.3), 0.0, 0.5),
        q0=q0, qd0=_offset(robot, 0.2), duration=0.6, hard_stop="none",
    )  # fmt: skip
    q_full = traj.q @ G.T + b
    qd_full, qdd_full = traj.qd @ G.T, traj.qdd @ G.T
    tau_full = full.rnea(q_full, qd_full, qdd_full)
    residual = tau_full @ G - traj.tau
    assert np.abs(residual).max() < 1e-8 * max(1.0, np.abs(tau_full).max())
    # the same states give the same energies and tool poses in both models
    np.testing.assert_allclose(
        full.kinetic_energy(q_full, qd_full), robot.kinetic_energy(traj.q, traj.qd), rtol=1e-12
    )
    np.testing.assert_allclose(full.fk(q_full[::50]), robot.fk(traj.q[::50]), atol=1e-12)
    # without the coupling the full tree does not keep it: the same efforts on the independent
    # joints (none on the mimic joints) accelerate the mimic joints otherwise
    independent = [int(np.flatnonzero(G[:, c])[0]) for c in range(robot.n)]
    applied = np.zeros_like(tau_full)
    applied[:, independent] = traj.tau
    qdd_free = full.forward_dynamics(q_full[::20], qd_full[::20], applied[::20])
    assert np.abs(qdd_free - qdd_full[::20]).max() > 1e-3


# ------------------------------------------------------------------ metrics, sweeps, Monte Carlo


def test_step_metrics_per_coordinate(panda):
    q0 = _pose(panda)
    goal = q0 + _offset(panda, 0.1)
    kp, kd = _gains(panda, q0)
    traj = armlab.simulate(panda, armlab.PDGravity(kp, kd), armlab.Step(goal, t=0.1), q0=q0)
    m = armlab.step_metrics(traj)
    assert m.joint_names == panda.joint_names and len(m.joint_names) == panda.n
    for field in ("step", "rise_time", "settling_time", "steady_state_error", "peak_effort"):
        assert getattr(m, field).shape == (panda.n,)
    np.testing.assert_allclose(m.step, goal - q0, atol=1e-12)
    np.testing.assert_allclose(m.steady_state_error, goal - traj.q[-1], atol=1e-15)
    assert (m.settling_time < 1.5).all() and (np.abs(m.steady_state_error) < 1e-5).all()
    np.testing.assert_allclose(m.peak_effort, np.abs(traj.tau).max(axis=0))


def test_a_sweep_over_link_masses_and_payload(panda):
    exp = Experiment(controller="computed_torque", reference="quintic", duration=0.8)
    res = armlab.sweep(
        panda, ["mass_scale_panda_leftfinger=0.5,2", "payload_mass=0,1", "mass_scale_7=1,1.2"],
        experiment=exp, workspace_samples=0,
    )  # fmt: skip
    assert [r["status"] for r in res.rows] == ["ok"] * 8
    masses = np.array([lk.mass for lk in panda.links])
    for r in res.rows:
        scale = np.ones(panda.nb)
        scale[7] = r["mass_scale_panda_leftfinger"]
        scale[6] = r["mass_scale_7"]
        assert r["total_mass"] == pytest.approx(scale @ masses + r["payload_mass"], rel=1e-12)
        assert f"settling_time_{panda.joint_names[-1]}" in r
    with pytest.raises(armlab.ArgumentError, match="did you mean 'panda_leftfinger'"):
        armlab.sweep(panda, ["mass_scale_panda_leftfingr=1,2"], experiment=exp)
    with pytest.raises(armlab.ArgumentError, match="links are 1..9"):
        armlab.sweep(panda, ["com_x_10=0,0.01"], experiment=exp)


def test_a_point_keeps_the_tree(panda, tree):
    for robot in (panda, tree):
        v = build_robot(robot, {"mass_scale": 1.1, "com_z_1": 0.01, "payload_mass": 0.5})
        assert (v.n, v.nb, v.parents, v.mimic, v.frames) == (
            robot.n, robot.nb, robot.parents, robot.mimic, robot.frames
        )  # fmt: skip
        assert v.tool_link == robot.tool_link
        k = robot.link_names.index(robot.tool_link)
        grown = [lk.mass - 1.1 * lk0.mass for lk, lk0 in zip(v.links, robot.links)]
        np.testing.assert_allclose(np.delete(grown, k), 0.0, atol=1e-12)
        assert grown[k] == pytest.approx(0.5)
    # friction of a coordinate goes to its joint and to the joints that mimic it
    v = build_robot(tree, {"viscous_3": 0.4, "coulomb": 0.1})
    assert [j.viscous for j in v.joints] == [0.0, 0.0, 0.4, 0.0, 0.4]
    assert [j.coulomb for j in v.joints] == [0.1] * 5
    assert v.mimic == tree.mimic and v.viscous.tolist() == [0.0, 0.0, 0.4, 0.0]


def test_monte_carlo_perturbs_every_body(panda):
    pert = Perturbation(mass=0.2, com=0.005)
    exp = Experiment(controller="computed_torque", reference="quintic", duration=0.5)
    mc = armlab.monte_carlo(panda, samples=6, perturbation=pert, experiment=exp, seed=4)
    assert not mc.failures
    masses = np.array([lk.mass for lk in panda.links])  # link7 holds the hand merged into it
    for r in mc.rows:
        scale = np.array([r[f"mass_scale_{k}"] for k in range(1, panda.nb + 1)])
        assert ((scale >= 0.8) & (scale <= 1.2)).all()
        assert all(abs(r[f"com_{a}_{k}"]) <= 0.005 for a in "xyz" for k in range(1, panda.nb + 1))
        assert r["total_mass"] == pytest.approx(scale @ masses, rel=1e-12)
        point = {k: v for k, v in r.items() if k.startswith(("mass_scale_", "com_"))}
        v = build_robot(panda, point)
        assert (v.n, v.nb, v.mimic) == (panda.n, panda.nb, panda.mimic)
        np.testing.assert_allclose([lk.mass for lk in v.links], scale * masses, rtol=1e-12)
    assert mc.nominal["total_mass"] == pytest.approx(masses.sum(), rel=1e-12)
    assert math.isfinite(mc.summary["objective"]["mean"])


def test_monte_carlo_with_friction_on_a_tree(tree):
    pert = Perturbation(mass=0.1, viscous=(0.0, 0.2))
    exp = Experiment(duration=0.4)
    mc = armlab.monte_carlo(tree, samples=4, perturbation=pert, experiment=exp, seed=1)
    assert not mc.failures
    row = mc.rows[0]
    assert [f"viscous_{k}" in row for k in range(1, 6)] == [True] * 4 + [False]
    assert [f"mass_scale_{k}" in row for k in range(1, 6)] == [True] * 5


def test_tuning_the_gains_of_a_tree(tree):
    res = armlab.tune(
        tree, "pd_gravity", experiment=Experiment(duration=0.5), generations=2, population=8,
        seed=1,
    )  # fmt: skip
    assert res.gains["kp"].shape == (tree.n,) and res.gains["kd"].shape == (tree.n,)
    assert res.value <= res.initial_value
    assert res.metrics.joint_names == tree.joint_names


def test_a_cartesian_line_on_a_tree(tree):
    q0 = tree.pose("home")
    p0 = tree.fk(q0)[:3, 3]
    p1 = p0 + [0.0, 0.0, 0.02]
    ref = scenarios.cartesian_line(tree, p0, p1, q0, samples=20)
    assert ref.q.shape == (20, tree.n)
    p = tree.fk(ref.q)[:, :3, 3]
    np.testing.assert_allclose(p[:, :2], np.tile(p0[:2], (20, 1)), atol=1e-8)
    ctrl = armlab.ComputedTorque.from_bandwidth(20.0)
    traj = armlab.simulate(tree, ctrl, ref, q0=q0, duration=1.2)
    np.testing.assert_allclose(traj.tool_position[-1], p1, atol=1e-5)
    line = (traj.tool_position - p0) @ (p1 - p0) / 0.02**2
    off = traj.tool_position - p0 - np.outer(line, p1 - p0)
    assert np.abs(off).max() < 1e-4  # the tool stays on the segment
