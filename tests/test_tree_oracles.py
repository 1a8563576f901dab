"""Kinematic trees against two independent engines: first the engines against each other, then armlab
against both.

Trees: ``helpers.trees.random_tree`` (branching at several depths, fixed joints mid-tree and at the
leaves, prismatic branches, axes off z and negative, massless frames, mimic joints), written as URDF
for Pinocchio and as MJCF for MuJoCo by ``helpers.trees``; the engines' views are
``oracles.tree_oracles.PinTree`` and ``MujocoTree``, in the description's joint order (the non-fixed,
non-mimic joints as the description lists them), which is neither engine's own order.

1. **Peer against peer.** Pinocchio and MuJoCo agree on trees without mimic joints (FK of every link
   from ``xpos``/``xquat``, Jacobians, M, bias, g, inverse and forward dynamics) to 1e-9 relative
   (observed on 300 seeds: FK, Jacobians, M, g below 6e-15, RNEA and bias below 2e-14, forward
   dynamics below 3e-14), and both agree with the FK composed directly from the description: the
   generator writes the same tree in both formats. Mimic trees: Pinocchio's mimic support against
   MuJoCo's free tree reduced by the coupling (MuJoCo's own joint equality is soft, see
   ``test_mujoco_joint_equality_is_soft``), and the two defects of Pinocchio 4.1's CRBA on mimic
   models that ``PinTree`` works around (``test_pinocchio_mimic_crba``).
2. **armlab against both** (``armlab.load`` of the URDF): every frame both have (FK and Jacobian in
   base axes), RNEA, M, g and forward dynamics, to 1e-9 relative; mimic trees against Pinocchio's
   mimic support and MuJoCo's free tree reduced by the coupling (never MuJoCo's soft joint
   equality). These skip, saying why, while armlab cannot load a tree (or a
   mimic tree) yet.

Error measure: ``max |a - ref| / max(1, max |ref|)`` (``relative_error``).
"""

from __future__ import annotations

import tempfile
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from helpers.trees import (
    Joint,
    Link,
    Mimic,
    Tree,
    link_poses,
    random_state,
    random_tree,
    to_mjcf,
    to_urdf,
    urdf_order,
)
from oracles.tree_oracles import MujocoTree, PinTree, mujoco_equality_tree, relative_error

TOL = 1e-9
SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
ARMLAB_SETTINGS = settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
seeds = st.integers(0, 2**31 - 1)


@st.composite
def trees(draw, mimic: int = 0) -> Tree:
    """A random tree: its seed, 1 to 10 moving joints and 0 to 4 fixed ones drawn by Hypothesis."""
    moving = draw(st.integers(1, 10))
    fixed = draw(st.integers(0, 4))
    return random_tree(draw(seeds), moving=(moving, moving), fixed=(fixed, fixed), mimic=mimic)


#: Trees without mimic joints: 1 and 10 have every feature of ``Tree.features`` but "mimic", and in 2, 7
#: and 10 Pinocchio, MuJoCo and the description order the joints three different ways.
FIXED_SEEDS = (1, 2, 7, 10)
#: Mimic trees (``mimic=2``): in 4, 13 and 76 the body of a mimic joint has two moving children (76:
#: one of them mimicking the same primary), on which Pinocchio's own mimic CRBA is wrong.
FIXED_MIMIC_SEEDS = (2, 4, 13, 76)
FEATURES = {
    "branch",
    "branch_deep",
    "fixed_mid",
    "fixed_leaf",
    "prismatic_branch",
    "axis_off",
    "axis_negative",
    "massless",
}


def states(tree: Tree, seed: int, count: int = 2):
    rng = np.random.default_rng(seed)
    return [random_state(tree, rng) for _ in range(count)]


# ----------------------------------------------------------------------------------------------------
# the generator


@pytest.mark.parametrize("seed", range(30))
def test_random_trees_are_valid(seed):
    for tree in (random_tree(seed), random_tree(seed, mimic=2)):
        placed = {tree.root}
        for j in tree.joints:  # topological order, one parent per link
            assert j.parent in placed and j.child not in placed
            placed.add(j.child)
            if j.type != "fixed":
                assert abs(np.linalg.norm(j.axis) - 1.0) < 1e-15
                assert j.lower < j.upper
        assert placed == set(tree.link_names)
        for link in tree.links:
            p = np.linalg.eigvalsh(link.inertia_matrix)
            assert np.allclose(link.inertia_matrix, link.inertia_matrix.T, rtol=0, atol=0)
            if link.mass == 0.0:
                assert not p.any()
                continue
            assert p.min() > 0 and p[0] + p[1] >= p[2]
        independent = set(tree.independent)
        for j in tree.mimics:  # couplings of independent joints, primary first in URDF order
            assert j.mimic.joint in independent
            order = [x.name for x in urdf_order(tree)]
            assert order.index(j.mimic.joint) < order.index(j.name)
        g, b = tree.coupling()
        assert g.shape == (len(tree.moving), tree.n) and b.shape == (len(tree.moving),)


def test_fixed_seeds_cover_every_feature():
    seen = set().union(*(random_tree(s).features() for s in FIXED_SEEDS))
    assert seen >= FEATURES
    for s in (1, 10):
        assert random_tree(s).features() >= FEATURES
    for s in FIXED_MIMIC_SEEDS:
        assert "mimic" in random_tree(s, mimic=2).features()
    for s in (2, 7, 10):
        tree = random_tree(s)
        moving = [j.name for j in tree.moving]
        assert PinTree(tree).order != moving and MujocoTree(tree).order != moving
        assert PinTree(tree).order != MujocoTree(tree).order


def test_writers_are_well_formed():
    import xml.etree.ElementTree as ET

    tree = random_tree(10, mimic=2)
    urdf, mjcf = ET.fromstring(to_urdf(tree)), ET.fromstring(to_mjcf(tree))
    assert len(urdf.findall("link")) == len(tree.links) == len(mjcf.findall(".//body"))
    assert len(urdf.findall("joint")) == len(tree.joints)
    assert len(mjcf.findall(".//joint")) == len(tree.moving) + len(tree.mimics)  # + equalities
    assert (
        len(urdf.findall("joint/mimic")) == len(tree.mimics) == len(mjcf.findall("equality/joint"))
    )
    assert mjcf.find("option/flag").get("contact") == "disable"


# ----------------------------------------------------------------------------------------------------
# peer against peer


def jacobian_fd(fk, q, h=1e-3):
    """Jacobians of every frame of ``fk(q) -> {name: T}`` by sixth-order central differences: ``[v;
    w]`` of the frame origin in world axes (``w`` from ``dR/dq R^T``)."""
    q = np.asarray(q, dtype=float)
    n = len(q)
    t0 = fk(q)
    out = {k: np.zeros((6, n)) for k in t0}
    weights = ((1, 45.0), (2, -9.0), (3, 1.0))
    for i in range(n):
        d = {k: np.zeros((4, 4)) for k in t0}
        for m, w in weights:
            e = np.zeros(n)
            e[i] = m * h
            tp, tm = fk(q + e), fk(q - e)
            for k in t0:
                d[k] += w * (tp[k] - tm[k])
        for k, t in t0.items():
            dt = d[k] / (60 * h)
            w = dt[:3, :3] @ t[:3, :3].T
            out[k][:3, i] = dt[:3, 3]
            out[k][3:, i] = [w[2, 1], w[0, 2], w[1, 0]]
    return out


def check_peers(tree: Tree, seed: int) -> None:
    """Pinocchio and MuJoCo (reduced free tree for mimic trees) agree with each other and with the
    description's own FK; the Jacobians are the derivatives of FK."""
    pin, mj = PinTree(tree), MujocoTree(tree)
    for q, qd, qdd, tau in states(tree, seed):
        ref = link_poses(tree, q)
        fp, fm = pin.fk(q), mj.fk(q)
        assert set(fp) == set(fm) == set(tree.link_names)
        for k in ref:
            assert relative_error(fp[k], ref[k]) <= TOL, k
            assert relative_error(fm[k], ref[k]) <= TOL, k
        jp, jm = pin.jacobians(q), mj.jacobians(q)
        for k in jp:
            assert jp[k].shape == (6, tree.n)
            assert relative_error(jp[k], jm[k]) <= TOL, k
        m = mj.mass_matrix(q)
        assert relative_error(pin.mass_matrix(q), m) <= TOL
        assert np.linalg.eigvalsh(m).min() > 0
        assert relative_error(pin.gravity(q), mj.gravity(q)) <= TOL
        assert relative_error(pin.bias(q, qd), mj.bias(q, qd)) <= TOL
        tau_ref = mj.rnea(q, qd, qdd)
        assert relative_error(pin.rnea(q, qd, qdd), tau_ref) <= TOL
        # inverse and forward dynamics of each engine are consistent with its own M and bias
        assert relative_error(m @ qdd + mj.bias(q, qd), tau_ref) <= TOL
        cond = max(1.0, float(np.linalg.cond(m)))
        qdd_ref = mj.aba(q, qd, tau)
        assert relative_error(pin.aba(q, qd, tau), qdd_ref) <= TOL * cond
        assert relative_error(mj.aba(q, qd, tau_ref), qdd) <= TOL * cond


@pytest.mark.parametrize("seed", FIXED_SEEDS)
def test_pinocchio_and_mujoco_agree(seed):
    check_peers(random_tree(seed), seed)


@SETTINGS
@given(tree=trees())
def test_pinocchio_and_mujoco_agree_on_random_trees(tree):
    check_peers(tree, tree.seed)


@pytest.mark.parametrize("seed", FIXED_MIMIC_SEEDS)
def test_pinocchio_mimic_and_mujoco_reduced_agree(seed):
    check_peers(random_tree(seed, mimic=2), seed)


@SETTINGS
@given(tree=trees(mimic=2))
def test_pinocchio_mimic_and_mujoco_reduced_agree_on_random_trees(tree):
    check_peers(tree, tree.seed)


@pytest.mark.parametrize(("seed", "mimic"), [(10, 0), (13, 2)])
def test_jacobians_are_derivatives_of_fk(seed, mimic):
    tree = random_tree(seed, mimic=mimic)
    pin, mj = PinTree(tree), MujocoTree(tree)
    q = states(tree, seed, 1)[0][0]
    fd = jacobian_fd(lambda x: link_poses(tree, x), q)
    for jac in (pin.jacobians(q), mj.jacobians(q)):
        for k in fd:
            assert relative_error(jac[k], fd[k]) <= 1e-9, k


def _tiny(joints: tuple[Joint, ...]) -> Tree:
    inertia = ((0.02, 0.0, 0.0), (0.0, 0.03, 0.0), (0.0, 0.0, 0.04))
    names = ["l0"] + [j.child for j in joints]
    links = tuple(Link(name, 1.0, (0.1, 0.0, 0.05), inertia) for name in names)
    return Tree("tiny", links, joints)


def _rev(name, parent, child, axis, mimic=None) -> Joint:
    return Joint(
        name, "revolute", parent, child, (0.3, 0.0, 0.1), (0.0, 0.0, 0.0), axis, -2, 2, mimic
    )


X, Y, Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
#: a; b mimicking a on a's body; c on b's body.
MIMIC_CHAIN = _tiny(
    (
        _rev("a", "l0", "l1", Z),
        _rev("b", "l1", "l2", Y, Mimic("a", 1.0, 0.0)),
        _rev("c", "l2", "l3", X),
    )
)
#: a; b mimicking a on a's body; c and d both on b's body.
MIMIC_FORK = _tiny(
    (
        _rev("a", "l0", "l1", Z),
        _rev("b", "l1", "l2", Y, Mimic("a", 1.0, 0.0)),
        _rev("c", "l2", "l3", X),
        _rev("d", "l2", "l4", X),
    )
)


def test_pinocchio_mimic_crba():
    """Pinocchio 4.1's ``crba`` on mimic models (the evidence for ``PinTree``'s workaround; when
    Pinocchio fixes either defect, this fails and the workaround can go). The reference is MuJoCo's
    free tree reduced by G, which Pinocchio's own RNEA columns match to 1e-14."""
    import pinocchio

    def rnea_columns(pin, q):
        g = pin.gravity(q)
        z = np.zeros(len(q))
        return np.column_stack([pin.rnea(q, z, e) - g for e in np.eye(len(q))])

    # 1. a Data used by an earlier crba: M[a, c] gets the coupling terms added again
    pin, mj = PinTree(MIMIC_CHAIN), MujocoTree(MIMIC_CHAIN)
    q = np.array([0.3, -0.4])
    ref = mj.mass_matrix(q)
    assert relative_error(rnea_columns(pin, q), ref) <= 1e-12
    data = pin.model.createData()
    first = pin.matrix(pinocchio.crba(pin.model, data, pin.config(q)))
    again = pin.matrix(pinocchio.crba(pin.model, data, pin.config(q)))
    assert relative_error(first, ref) <= 1e-12  # a fresh Data is right on this chain
    assert round(ref[0, 1], 4) == -0.0472 and round(again[0, 1], 4) == -0.0866
    # rnea, Jacobians, gravity and bias on a Data do not spoil a later crba on it
    data = pin.model.createData()
    x, v = pin.config(q), pin.velocity(np.ones(2))
    pinocchio.rnea(pin.model, data, x, v, v)
    pinocchio.computeJointJacobians(pin.model, data, x)
    pinocchio.nonLinearEffects(pin.model, data, x, v)
    pinocchio.computeGeneralizedGravity(pin.model, data, x)
    assert relative_error(pin.matrix(pinocchio.crba(pin.model, data, x)), ref) <= 1e-12

    # 2. a fresh Data, but the mimic joint's body has two moving children: M[a, d] is wrong
    pin, mj = PinTree(MIMIC_FORK), MujocoTree(MIMIC_FORK)
    q = np.array([0.3, -0.4, 0.5])
    ref = mj.mass_matrix(q)
    assert relative_error(rnea_columns(pin, q), ref) <= 1e-12
    native = pin.crba(q)
    assert round(ref[0, 2], 4) == -0.0283 and round(native[0, 2], 4) == -0.0379
    wrong = np.zeros(native.shape, dtype=bool)
    wrong[0, 2] = wrong[2, 0] = True
    assert np.abs(native - ref)[~wrong].max() <= 1e-12  # every other entry is right
    # PinTree's M (G^T M_full G from the model without mimic support) is right in both cases
    assert relative_error(pin.mass_matrix(q), ref) <= 1e-12
    chain = PinTree(MIMIC_CHAIN).mass_matrix(q[:2])
    assert relative_error(chain, MujocoTree(MIMIC_CHAIN).mass_matrix(q[:2])) <= 1e-12


def moving_children(tree: Tree, link: str) -> list[Joint]:
    """The moving joints on the body of ``link`` once fixed joints are merged."""
    out: list[Joint] = []
    for j in tree.children(link):
        out += moving_children(tree, j.child) if j.type == "fixed" else [j]
    return out


def test_pinocchio_mimic_crba_on_random_trees():
    """Pinocchio's own mimic CRBA (fresh Data) is right where no mimic joint's body has two moving
    children, and wrong on the fixed seeds where one has."""
    checked = 0
    for seed in range(40):
        tree = random_tree(seed, mimic=2)
        pin = PinTree(tree)
        q = states(tree, seed, 1)[0][0]
        if any(len(moving_children(tree, j.child)) >= 2 for j in tree.mimics):
            continue
        assert relative_error(pin.crba(q), pin.mass_matrix(q)) <= TOL, seed
        checked += 1
    assert checked >= 20
    for seed in FIXED_MIMIC_SEEDS[1:]:
        tree = random_tree(seed, mimic=2)
        pin = PinTree(tree)
        q = states(tree, seed, 1)[0][0]
        assert relative_error(pin.crba(q), pin.mass_matrix(q)) > 1e-4, seed


def test_mujoco_joint_equality_is_soft():
    """Why mimic trees are compared with MuJoCo's free tree reduced by G and not with MuJoCo's own
    joint equality: with it, ``mj_forward`` from a state that satisfies the coupling gives
    accelerations that break it by O(1) (a soft constraint with the default solver impedance)."""
    import mujoco

    tree = random_tree(2, mimic=2)
    model, data = mujoco_equality_tree(tree)
    mj = MujocoTree(tree)
    q, qd, _, tau = states(tree, 2, 1)[0]
    independent = [i for i, j in enumerate(tree.moving) if j.mimic is None]
    data.qpos[mj.qpos_index] = mj.G @ q + mj.b
    data.qvel[mj.dof_index] = mj.G @ qd
    data.qfrc_applied[mj.dof_index[independent]] = tau
    mujoco.mj_forward(model, data)
    qacc = data.qacc[mj.dof_index]
    assert data.nefc == len(tree.mimics)
    assert np.abs(qacc - mj.G @ qacc[independent]).max() > 1e-3
    assert relative_error(qacc[independent], mj.aba(q, qd, tau)) > 1e-4


# ----------------------------------------------------------------------------------------------------
# armlab against both


def _load(tree: Tree):
    import armlab

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / f"{tree.name}.urdf"
        path.write_text(to_urdf(tree), encoding="utf-8")
        return armlab.load(path)


@cache
def _cannot_load(mimic: bool) -> str | None:
    """Why armlab cannot load a tree (with mimic joints when ``mimic``), or None when it can."""
    tree = random_tree(10, mimic=2) if mimic else random_tree(10)
    kind = "a tree with mimic joints" if mimic else "a branching tree"
    try:
        robot = _load(tree)
    except Exception as e:  # any refusal of the loader means "not yet"
        return f"armlab cannot load {kind} yet: {type(e).__name__}: {e}"
    if not hasattr(robot, "frames"):
        return f"armlab loads {kind} but has no robot.frames yet"
    return None


def armlab_tree(tree: Tree):
    reason = _cannot_load(tree.has_mimic)
    if reason:
        pytest.skip(reason)
    return _load(tree)


def check_armlab(tree: Tree, seed: int) -> None:
    robot = armlab_tree(tree)
    assert robot.n == tree.n
    assert tuple(robot.joint_names) == tree.independent
    pin = PinTree(tree)
    # MuJoCo's free tree reduced by G is the second reference for mimic trees too
    mj = MujocoTree(tree)
    frames = [f for f in robot.frames if f in set(tree.link_names)]
    assert frames, f"no frame of armlab's {list(robot.frames)} is a link of the URDF"
    for q, qd, qdd, tau in states(tree, seed):
        fp, fm = pin.fk(q), mj.fk(q)
        jp, jm = pin.jacobians(q), mj.jacobians(q)
        for name in frames:
            t = np.asarray(robot.fk(q, frame=name))
            assert relative_error(t, fp[name]) <= TOL, name
            assert relative_error(t, fm[name]) <= TOL, name
            j = np.asarray(robot.jacobian(q, frame=name, axes="base"))
            assert j.shape == (6, tree.n)
            assert relative_error(j, jp[name]) <= TOL, name
            assert relative_error(j, jm[name]) <= TOL, name
        m = np.asarray(robot.mass_matrix(q))
        for ref in (pin, mj):
            assert relative_error(robot.rnea(q, qd, qdd), ref.rnea(q, qd, qdd)) <= TOL
            assert relative_error(m, ref.mass_matrix(q)) <= TOL
            assert relative_error(robot.gravity(q), ref.gravity(q)) <= TOL
        cond = max(1.0, float(np.linalg.cond(m)))
        for ref in (pin, mj):
            qdd_ref = ref.aba(q, qd, tau)
            assert relative_error(robot.forward_dynamics(q, qd, tau), qdd_ref) <= TOL * cond


def test_armlab_frames_cover_the_links():
    """Every URDF link but the root is a frame of armlab's model, named after the link (a moving
    joint's child link or a merged fixed joint's child link)."""
    tree = random_tree(10)
    robot = armlab_tree(tree)
    missing = set(tree.link_names[1:]) - set(robot.frames)
    assert not missing, f"links without an armlab frame: {sorted(missing)}"


@pytest.mark.parametrize("seed", FIXED_SEEDS)
def test_armlab_tree_against_peers(seed):
    check_armlab(random_tree(seed), seed)


@ARMLAB_SETTINGS
@given(tree=trees())
def test_armlab_tree_against_peers_on_random_trees(tree):
    check_armlab(tree, tree.seed)


@pytest.mark.parametrize("seed", FIXED_MIMIC_SEEDS)
def test_armlab_mimic_tree_against_peers(seed):
    check_armlab(random_tree(seed, mimic=2), seed)


@ARMLAB_SETTINGS
@given(tree=trees(mimic=2))
def test_armlab_mimic_tree_against_peers_on_random_trees(tree):
    check_armlab(tree, tree.seed)
