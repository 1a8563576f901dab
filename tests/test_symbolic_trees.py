"""The symbolic derivation (SymPy) of kinematic trees against the compiled core: a 3-joint tree that
branches at its first body (one branch prismatic), and a small tree with mimic joints (a revolute
one and a gripper's second finger), each with extra named frames.

The symbolic side reads the model description only (joints' xyz, rpy and axes, parents, mimic
couplings, frames, links); its FK of every frame, its frame Jacobians, M, C and g are evaluated and
compared with ``robot.fk_all``, ``robot.fk``, ``robot.jacobian``, ``robot.mass_matrix``,
``robot.coriolis`` and ``robot.gravity`` at random states to 1e-10 relative
(``max |sym - core| / max(1, max |core|)``). Symbolic identities (M symmetric, Mdot - 2C skew, the
branches' zero block of M) are checked exactly: the expressions expand to 0.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

import armlab
from armlab.errors import ArgumentError, ModelError
from armlab.model.parts import Frame, Link, general_joint
from armlab.symbolic import SymbolicChain
from armlab.symbolic.dynamics import SymbolicDynamics
from armlab.symbolic.tree import SymbolicTree

TOL = 1e-10


def relative_error(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.abs(a - b).max() / max(1.0, float(np.abs(b).max())))


def _link(name, mass, com, inertia):
    return Link(name, mass, np.array(com, dtype=float), np.diag(inertia).astype(float))


def _pose(rotation, xyz):
    out = np.eye(4)
    out[:3, :3] = rotation
    out[:3, 3] = xyz
    return out


def branching_robot() -> armlab.Robot:
    """Joint 0 (revolute, off the base) carries two branches: joint 1 (revolute about y, a
    30 degree roll in its placement) and joint 2 (prismatic along (1, 0, 1)); the tool sits on
    branch 1, a camera on the first body and a marker on the base."""
    joints = [
        general_joint("yaw", "revolute", (-3, 3), (0, 0, 0.5), (0, 0, math.pi / 2), (0, 0, 1)),
        general_joint(
            "pitch", "revolute", (-3, 3), (0.3, 0, 0.1), (math.pi / 6, 0, 0), (0, 1, 0),
            offset=0.1,
        ),
        general_joint(
            "slide", "prismatic", (-0.5, 0.5), (0, 0.2, 0.1), (0, math.pi / 4, 0), (1, 0, 1)
        ),
    ]  # fmt: skip
    links = [
        _link("body", 2.0, [0.1, 0.0, 0.05], [0.01, 0.02, 0.025]),
        _link("arm", 1.5, [0.2, 0.02, 0.0], [0.004, 0.03, 0.03]),
        _link("rail", 0.8, [0.0, 0.05, 0.1], [0.006, 0.005, 0.002]),
    ]
    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    frames = [
        Frame("camera", "body", _pose(turn, (0.05, 0.0, 0.2))),
        Frame("marker", "base", _pose(np.eye(3), (0.4, 0.1, 0.0))),
    ]
    return armlab.Robot(
        name="branching", convention="general", joints=joints, links=links,
        parents=[-1, 0, 0], frames=frames, tool=_pose(np.eye(3), (0.35, 0.0, 0.0)),
        tool_link="arm", gravity_vector=(0.0, 0.0, -9.81),
    )  # fmt: skip


def mimic_robot() -> armlab.Robot:
    """A shoulder with an elbow driven from it (``elbow = 0.5 shoulder + 0.2``) and two fingers on
    the forearm, the second following the first (``finger_b = -finger_a + 0.01``): 2 coordinates,
    4 moving joints."""
    joints = [
        general_joint("shoulder", "revolute", (-3, 3), (0, 0, 0.4), (0, 0, 0), (0, 0, 1)),
        general_joint(
            "elbow", "revolute", (-3, 3), (0.5, 0, 0), (math.pi / 2, 0, 0), (0, 0, 1), offset=0.1
        ),
        general_joint("finger_a", "prismatic", (-0.1, 0.1), (0.3, 0, 0), (0, 0, 0), (0, 1, 0)),
        general_joint(
            "finger_b", "prismatic", (-0.1, 0.1), (0.3, 0, 0), (0, 0, math.pi), (0, 1, 0)
        ),
    ]
    links = [
        _link("upper", 2.0, [0.2, 0.0, 0.05], [0.01, 0.03, 0.03]),
        _link("fore", 1.5, [0.15, 0.01, 0.0], [0.005, 0.02, 0.02]),
        _link("pad_a", 0.2, [0.01, 0.02, 0.0], [1e-4, 2e-4, 2e-4]),
        _link("pad_b", 0.25, [0.0, 0.02, 0.01], [1e-4, 1.5e-4, 2e-4]),
    ]
    down = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    return armlab.Robot(
        name="gripper", convention="general", joints=joints, links=links,
        parents=[-1, 0, 1, 1], mimic={"elbow": ("shoulder", 0.5, 0.2),
                                      "finger_b": ("finger_a", -1.0, 0.01)},
        frames=[Frame("camera", "fore", _pose(down, (0.1, 0.0, 0.05)))], tool_link="pad_a",
    )  # fmt: skip


ROBOTS = {"branching": branching_robot, "mimic": mimic_robot}


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def case(request):
    """``(robot, tree, dynamics)``, unsimplified (the raw products, evaluated exactly)."""
    robot = ROBOTS[request.param]()
    return robot, SymbolicTree.from_robot(robot, simplify=False), _dynamics(robot)


_DYNAMICS: dict[str, SymbolicDynamics] = {}


def _dynamics(robot) -> SymbolicDynamics:
    if robot.name not in _DYNAMICS:
        _DYNAMICS[robot.name] = SymbolicDynamics.from_robot(robot, simplify=False)
    return _DYNAMICS[robot.name]


def _states(robot, count=6, seed=3):
    rng = np.random.default_rng(seed)
    return robot.random_q(count, seed=seed), rng.uniform(-2, 2, (count, robot.n))


# ----------------------------------------------------------------------------------------------------
# kinematics


def test_fk_of_every_frame(case):
    robot, tree, _ = case
    assert tree.frame_names == robot.frames
    fk_all = tree.fk_all_function()
    qs, _ = _states(robot)
    np.testing.assert_allclose(fk_all(qs), robot.fk_all(qs), rtol=0, atol=TOL)
    f_tool = tree.lambdify("fk")
    for q in qs:
        assert relative_error(f_tool(q), robot.fk(q)) <= TOL
        for name in ("camera", robot.link_names[-1]):
            assert relative_error(tree.lambdify(name)(q), robot.fk(q, frame=name)) <= TOL


def test_jacobians_of_every_frame(case):
    robot, tree, _ = case
    qs, _ = _states(robot, count=3)
    for name in robot.frames:
        for axes in ("base", "local"):
            f = tree.lambdify(tree.jacobian(name, axes))
            core = robot.jacobian(qs, frame=name, axes=axes)
            assert relative_error(f(qs), core) <= TOL, (name, axes)


def test_jacobian_columns_off_the_support_are_zero():
    robot = branching_robot()
    tree = SymbolicTree.from_robot(robot, simplify=False)
    # The tool sits on branch 1 (joint "pitch"): the prismatic branch does not move it.
    assert tree.support(tree.tool_joint) == (0, 1)
    assert tree.jacobian("tool")[:, 2] == sp.zeros(6, 1)
    assert tree.jacobian("rail")[:, 1] == sp.zeros(6, 1)
    assert tree.jacobian("marker") == sp.zeros(6, 3)


def test_simplified_tool_pose_is_the_raw_one():
    robot = branching_robot()
    raw = SymbolicTree.from_robot(robot, simplify=False).tool_transform()
    simplified = SymbolicTree.from_robot(robot).tool_transform()
    assert (raw - simplified).applyfunc(lambda e: sp.simplify(sp.expand_trig(e))) == sp.zeros(4, 4)


def test_a_dh_chain_as_a_tree_is_the_chain():
    """The tree derivation of the PRRR arm (its DH rows split into placements and motions) gives
    the chain derivation's link and tool poses identically."""
    robot = armlab.load("prrr")
    tree = SymbolicTree.from_robot(robot, simplify=False)
    chain = SymbolicChain.from_robot(robot, simplify=False)
    assert tree.q == chain.q
    for a, b in zip(tree.link_transforms() + [tree.tool_transform()],
                    chain.link_transforms() + [chain.tool_transform()]):  # fmt: skip
        assert (a - b).applyfunc(sp.expand) == sp.zeros(4, 4)


# ----------------------------------------------------------------------------------------------------
# dynamics


def test_dynamics_match_the_core(case):
    robot, _, dyn = case
    f_m, f_c, f_g, f_b = (dyn.lambdify(x) for x in ("mass_matrix", "coriolis", "gravity", "bias"))
    f_t = dyn.lambdify("kinetic_energy")
    qs, qds = _states(robot)
    np.testing.assert_allclose(f_m(qs), robot.mass_matrix(qs), rtol=0, atol=TOL)
    for q, qd in zip(qs, qds):
        assert relative_error(f_m(q), robot.mass_matrix(q)) <= TOL
        assert relative_error(f_c(q, qd), robot.coriolis(q, qd)) <= TOL
        assert relative_error(f_g(q)[:, 0], robot.gravity(q)) <= TOL
        assert relative_error(f_b(q, qd)[:, 0], robot.bias(q, qd)) <= TOL
        assert relative_error(f_t(q, qd)[0, 0], robot.kinetic_energy(q, qd)) <= TOL


def test_mass_matrix_symmetric_and_mdot_minus_2c_skew(case):
    _, _, dyn = case
    m, c = dyn.mass_matrix(), dyn.coriolis()
    k = len(dyn.q)
    assert (m - m.T).applyfunc(sp.expand) == sp.zeros(k, k)
    mdot = sum((m.diff(q) * qd for q, qd in zip(dyn.q, dyn.qd)), sp.zeros(k, k))
    n = mdot - 2 * c
    assert (n + n.T).applyfunc(sp.expand) == sp.zeros(k, k)


def test_branches_are_decoupled():
    """The two branches of the first body share no term of M (Featherstone 2008, sec. 6.2:
    branch-induced sparsity): M_12 = 0 identically."""
    dyn = _dynamics(branching_robot())
    assert sp.expand(dyn.mass_matrix()[1, 2]) == 0
    assert sp.expand(dyn.mass_matrix()[0, 2]) != 0


def test_mimic_is_the_reduced_system():
    """With the mimic couplings, M = G^T M_full G and g = G^T g_full, M_full and g_full those of the
    same tree with every joint free, at q_full = G q + b (Pinocchio 3's mimic joints)."""
    robot = mimic_robot()
    free = robot._replaced(mimic={})
    reduced, full = _dynamics(robot), SymbolicDynamics.from_robot(free, simplify=False)
    G, b = robot.coupling
    f_m, f_g = reduced.lambdify("mass_matrix"), reduced.lambdify("gravity")
    f_mf, f_gf = full.lambdify("mass_matrix"), full.lambdify("gravity")
    for q in _states(robot)[0]:
        q_full = G @ q + b
        assert relative_error(f_m(q), G.T @ f_mf(q_full) @ G) <= TOL
        assert relative_error(f_g(q), G.T @ f_gf(q_full)) <= TOL


def test_lock_a_coordinate_of_a_tree():
    """Locking the prismatic branch gives the dynamics of the robot with that joint fixed."""
    robot = branching_robot()
    dyn = SymbolicDynamics.from_robot(robot, lock={"slide": 0.1}, simplify=False)
    held = robot.locked({"slide": 0.1})
    f_m, f_g = dyn.lambdify("mass_matrix"), dyn.lambdify("gravity")
    for q in held.random_q(4, seed=5):
        assert relative_error(f_m(q), held.mass_matrix(q)) <= TOL
        assert relative_error(f_g(q)[:, 0], held.gravity(q)) <= TOL


def test_outputs_of_a_tree():
    """A frame's pose as a standalone numpy function, LaTeX and the dynamics' Markdown page."""
    robot = mimic_robot()
    tree = SymbolicTree.from_robot(robot, simplify=False)
    namespace: dict = {}
    exec(tree.to_python("camera", name="camera_pose"), namespace)
    q = robot.random_q(seed=2)
    assert relative_error(namespace["camera_pose"](q), robot.fk(q, frame="camera")) <= TOL
    assert tree.to_latex("fk", name="T_{0P}").startswith("T_{0P} = ")
    page = _dynamics(robot).to_markdown()
    assert page.startswith("# Dynamics of RRPP (a tree)")
    assert "Free joints: $shoulder$, $finger_{a}$." in page


# ----------------------------------------------------------------------------------------------------
# errors


def test_errors_name_the_problem():
    robot = mimic_robot()
    with pytest.raises(ArgumentError, match="'elbow' is a mimic joint"):
        SymbolicDynamics.from_robot(robot, lock={"elbow": 0.0})
    with pytest.raises(ArgumentError, match="only a DH chain's kinematic parameters"):
        SymbolicDynamics.from_robot(robot, symbols={"joint[0].a": "l1"})
    tree = SymbolicTree.from_robot(robot, simplify=False)
    with pytest.raises(ArgumentError, match="no frame named 'hand'"):
        tree.frame_transform("hand")
    with pytest.raises(ArgumentError, match="axes"):
        tree.jacobian("tool", axes="world")
    # A joint whose pre no longer places it where its xyz says (1 cm higher).
    moved = general_joint("shoulder", "revolute", (-3, 3), (0, 0, 0.4), (0, 0, 0), (0, 0, 1))
    shifted = moved.pre.copy()
    shifted[2, 3] += 0.01
    object.__setattr__(moved, "pre", shifted)
    broken = robot._replaced(joints=[moved, *robot.joints[1:]])
    with pytest.raises(ModelError, match="'shoulder': its pre differs"):
        SymbolicTree.from_robot(broken)
