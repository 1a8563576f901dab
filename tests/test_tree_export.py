"""URDF and MJCF export of kinematic trees, named frames and mimic joints: Pinocchio and MuJoCo load
armlab's exports of trees and agree with armlab.

Robots: a 3-joint branching tree (two branches on the first body, one prismatic with an offset, axes off
z, a named frame on a link and one on the base, the tool on a middle body) and a 7-joint arm with a
hand frame and two prismatic fingers, the second mimicking the first; and the Franka Panda of
example-robot-data (skipped without that package).

What is checked:
- the URDF's structure: each moving joint names its real parent link, a ``<mimic>`` with the
  coupling, the tool and each named frame an empty link on a fixed joint;
- Pinocchio (``buildModelFromXML``, with ``mimic=True`` for the mimic arm) against armlab: the pose of
  every frame of ``robot.frames`` (a link frame is the URDF link, the joint frame, times
  ``joint.post``, see :mod:`armlab.io.urdf`), RNEA, M and g;
- MuJoCo (``MjModel.from_xml_string``) against armlab: a body per link, a site per named frame at
  its pose, M and the bias forces ``C qd + g`` (the tree without mimic joints: MuJoCo's joint
  equality is a soft constraint), and for the mimic arm the joint equality and the free tree's M
  reduced by the coupling, ``G^T M_full G``.

Tolerance: 1e-9 relative (to the largest entry, or 1 when that is smaller); the engines agree with
armlab to about 1e-15 on these robots.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import armlab
from armlab.errors import ArmlabError
from armlab.io.mjcf import to_mjcf
from armlab.io.urdf import to_urdf
from armlab.model.parts import Frame, Link, general_joint, pose_matrix

TOL = 1e-9


def assert_rel(a, b, what):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, f"{what}: shapes {a.shape} and {b.shape}"
    err = float(np.abs(a - b).max()) / max(1.0, float(np.abs(b).max()))
    assert err <= TOL, f"{what}: relative error {err:.3g} > {TOL:g}"


def _link(rng, name):
    p = rng.uniform(0.01, 0.05, 3)
    inertia = np.diag([p[0] + p[1], p[1] + p[2], p[0] + p[2]])
    return Link(name, float(rng.uniform(0.5, 2.0)), rng.uniform(-0.05, 0.05, 3), inertia)


def branching_tree() -> armlab.Robot:
    """Three joints: j0 on the base, j1 (revolute about y) and j2 (prismatic off z, offset 0.1 m)
    both on j0's body; a camera frame on l1, a mount frame on the base, the tool on l1."""
    rng = np.random.default_rng(3)
    joints = [
        general_joint("j0", "revolute", (-3, 3), (0, 0, 0.3), (0.1, 0.2, 0), (0, 0, 1)),
        general_joint("j1", "revolute", (-3, 3), (0.1, 0, 0.4), (0, 0.3, 0), (0, 1, 0)),
        general_joint(
            "j2", "prismatic", (-0.5, 0.5), (-0.1, 0.2, 0.3), (0.2, 0, 0.1), (1, 0, 1), offset=0.1
        ),
    ]
    frames = [
        Frame("camera", "l1", pose_matrix((0.1, 0, 0.05), (0, 0.5, 0))),
        Frame("mount", "base", pose_matrix((0.2, 0, 0), (0, 0, 0.3))),
    ]
    return armlab.Robot(
        name="branching",
        convention="general",
        joints=joints,
        links=[_link(rng, f"l{i}") for i in range(3)],
        parents=[-1, 0, 0],
        frames=frames,
        tool_link="l1",
        tool=pose_matrix((0, 0, 0.2), (0, 0, 0)),
    )


def arm_with_fingers() -> armlab.Robot:
    """A 7-joint arm (axes alternating z and y, one negative), a hand frame on its last link, and
    two prismatic fingers on that link, finger2 = -1 * finger1 + 0.02 m; the tool on finger1."""
    rng = np.random.default_rng(5)
    axes = [(0, 0, 1), (0, 1, 0), (0, 0, 1), (0, -1, 0), (0, 0, 1), (0, 1, 0), (0, 0, 1)]
    joints = [
        general_joint(
            f"a{i + 1}", "revolute", (-2.8, 2.8), (0, 0.02 * i, 0.15), (0.1 * i, 0, 0), ax
        )
        for i, ax in enumerate(axes)
    ]
    joints += [
        general_joint("finger1", "prismatic", (0, 0.04), (0, 0.03, 0.1), (0, 0, 0), (0, 1, 0)),
        general_joint(
            "finger2", "prismatic", (-0.02, 0.02), (0, -0.03, 0.1), (0, 0, 0), (0, -1, 0)
        ),
    ]
    links = [_link(rng, f"arm{i + 1}") for i in range(7)]
    links += [_link(rng, "left_finger"), _link(rng, "right_finger")]
    return armlab.Robot(
        name="arm7",
        convention="general",
        joints=joints,
        links=links,
        parents=[-1, 0, 1, 2, 3, 4, 5, 6, 6],
        frames=[Frame("hand", "arm7", pose_matrix((0, 0, 0.08), (0, 0, -math.pi / 4)))],
        mimic={"finger2": ("finger1", -1.0, 0.02)},
        tool_link="left_finger",
        tool=pose_matrix((0, 0, 0.05), (0, 0, 0)),
    )


ROBOTS = {"branching": branching_tree, "arm7": arm_with_fingers}


@pytest.fixture(params=sorted(ROBOTS))
def robot(request):
    return ROBOTS[request.param]()


def states(robot, count, seed):
    rng = np.random.default_rng(seed)
    q = robot.random_q(count, seed=seed)
    return [(q[k], rng.uniform(-1, 1, robot.n), rng.uniform(-1, 1, robot.n)) for k in range(count)]


def require_tree_dynamics(robot):
    """Skips when armlab's dynamics cannot run on this tree yet."""
    try:
        robot.mass_matrix(np.zeros(robot.n))
    except ArmlabError as e:  # pragma: no cover - only before the core's tree dynamics
        pytest.skip(f"armlab's dynamics of trees are not available yet: {e}")


# ----------------------------------------------------------------------------------------------------
# the URDF


def test_urdf_structure_of_a_tree():
    robot = arm_with_fingers()
    root = ET.fromstring(to_urdf(robot))
    parent = {j.get("name"): j.find("parent").get("link") for j in root.iter("joint")}
    child = {j.get("name"): j.find("child").get("link") for j in root.iter("joint")}
    for i, joint in enumerate(robot.joints):
        p = robot.parents[i]
        assert parent[joint.name] == (robot.base_name if p < 0 else robot.link_names[p])
        assert child[joint.name] == robot.link_names[i]
    mimic = root.find("joint[@name='finger2']/mimic")
    assert mimic.attrib == {"joint": "finger1", "multiplier": "-1.0", "offset": "0.02"}
    assert root.find("joint[@name='finger1']/mimic") is None
    assert parent["hand_joint"] == "arm7" and child["hand_joint"] == "hand"
    assert parent["tool_joint"] == "left_finger" and child["tool_joint"] == "tool"
    for name in ("hand", "tool"):  # massless links
        assert root.find(f"link[@name='{name}']/inertial") is None
    base = branching_tree()
    root = ET.fromstring(to_urdf(base))
    assert root.find("joint[@name='mount_joint']/parent").get("link") == "base"
    assert root.find("joint[@name='j2']/parent").get("link") == "l0"


def test_urdf_mimic_of_a_mimic_is_written_against_the_independent_joint():
    joints = [
        general_joint(f"j{i}", "revolute", (-3, 3), (0, 0, 0.2), (0, 0, 0), (0, 0, 1))
        for i in range(3)
    ]
    robot = armlab.Robot(
        name="m",
        convention="general",
        joints=joints,
        parents=[-1, 0, 0],
        mimic={"j1": ("j0", 2.0, 0.1), "j2": ("j1", 0.5, -0.3)},
    )
    root = ET.fromstring(to_urdf(robot))
    m = root.find("joint[@name='j2']/mimic").attrib
    assert m["joint"] == "j0"
    assert float(m["multiplier"]) == 1.0 and float(m["offset"]) == pytest.approx(-0.25)


class PinTree:
    """Pinocchio's model of an export: coordinates by joint name, every frame by name in frame 0."""

    def __init__(self, robot, urdf, mimic):
        import pinocchio as pin

        self.pin, self.robot = pin, robot
        self.model = pin.buildModelFromXML(urdf, mimic=mimic)
        self.data = self.model.createData()
        assert self.model.nq == robot.n
        self.q_idx = [self.model.idx_qs[self.model.getJointId(n)] for n in robot.joint_names]
        self.v_idx = [self.model.idx_vs[self.model.getJointId(n)] for n in robot.joint_names]

    def _x(self, q, idx, size):
        x = np.zeros(size)
        x[idx] = q
        return x

    def frames(self, q):
        """(F, 4, 4) the poses of ``robot.frames`` in frame 0."""
        pin, model, data, robot = self.pin, self.model, self.data, self.robot
        pin.framesForwardKinematics(model, data, self._x(q, self.q_idx, model.nq))
        pose = {f.name: data.oMf[k].homogeneous for k, f in enumerate(model.frames)}
        to0 = np.linalg.inv(pose[robot.base_name])
        out = [to0 @ pose[name] for name in robot.frames]
        for i, joint in enumerate(robot.joints):  # the URDF link is the joint frame
            out[i + 1] = out[i + 1] @ joint.post
        return np.array(out)

    def rnea(self, q, qd, qdd):
        nv = self.model.nv
        x = self._x(q, self.q_idx, self.model.nq)
        v, a = self._x(qd, self.v_idx, nv), self._x(qdd, self.v_idx, nv)
        return np.asarray(self.pin.rnea(self.model, self.data, x, v, a))[self.v_idx]

    def gravity(self, q):
        x = self._x(q, self.q_idx, self.model.nq)
        return np.asarray(self.pin.computeGeneralizedGravity(self.model, self.data, x))[self.v_idx]


def test_urdf_export_of_a_tree_matches_pinocchio_kinematics(robot):
    pytest.importorskip("pinocchio")
    pin = PinTree(robot, to_urdf(robot), mimic=bool(robot.mimic))
    for q, _qd, _qdd in states(robot, 20, seed=1):
        assert_rel(pin.frames(q), robot.fk_all(q), "every frame")
        assert_rel(pin.frames(q)[robot.frames.index("tool")], robot.fk(q), "tool")


def test_urdf_export_of_a_tree_matches_pinocchio_dynamics(robot):
    pytest.importorskip("pinocchio")
    require_tree_dynamics(robot)
    urdf = to_urdf(robot)
    pin = PinTree(robot, urdf, mimic=bool(robot.mimic))
    # Pinocchio 4.1's CRBA on mimic models adds coupling terms twice (see
    # tests/oracles/tree_oracles.py); M is taken from the model without mimic support, reduced by
    # the coupling: M = G^T M_full G.
    full = pin.pin.buildModelFromXML(urdf)
    full_idx = [full.idx_vs[full.getJointId(j.name)] for j in robot.joints]
    g_mat, b = robot.coupling
    for q, qd, qdd in states(robot, 10, seed=2):
        assert_rel(robot.rnea(q, qd, qdd), pin.rnea(q, qd, qdd), "RNEA")
        assert_rel(robot.gravity(q), pin.gravity(q), "g")
        x = np.zeros(full.nq)
        x[full_idx] = g_mat @ q + b
        m = np.array(pin.pin.crba(full, full.createData(), x))
        m = (np.triu(m) + np.triu(m, 1).T)[np.ix_(full_idx, full_idx)]
        assert_rel(robot.mass_matrix(q), g_mat.T @ m @ g_mat, "M")


def test_urdf_export_of_a_chain_is_unchanged_by_the_tree_writer():
    prrr = armlab.load("prrr")
    root = ET.fromstring(to_urdf(prrr))
    names = [j.get("name") for j in root.iter("joint")]
    assert names == ["world_joint", *prrr.joint_names, "tool_joint"]
    assert [link.get("name") for link in root.iter("link")][:2] == ["world", "base"]


# ----------------------------------------------------------------------------------------------------
# the MJCF


def mj_state(robot, model, q, qd=None):
    """MuJoCo's qpos, qvel of all moving joints (mimic ones from the coupling)."""
    import mujoco

    data = mujoco.MjData(model)
    g_mat, b = robot.coupling
    for k, joint in enumerate(robot.joints):
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint.name)
        data.qpos[model.jnt_qposadr[jid]] = (g_mat @ q + b)[k]
        if qd is not None:
            data.qvel[model.jnt_dofadr[jid]] = (g_mat @ qd)[k]
    return data


def full_mass_matrix(model, data):
    """MuJoCo's M (nv, nv) of all moving joints."""
    import mujoco

    m = np.zeros((model.nv, model.nv))
    try:
        mujoco.mj_fullM(model, data, m)  # MuJoCo >= 3.3: mj_fullM(m, d, dst)
    except TypeError:
        mujoco.mj_fullM(model, m, data.qM)
    return m


def dof_index(robot, model):
    import mujoco

    return [
        model.jnt_dofadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j.name)]
        for j in robot.joints
    ]


def test_mjcf_export_of_a_tree_nests_the_bodies_and_places_the_sites(robot):
    mujoco = pytest.importorskip("mujoco")
    model = mujoco.MjModel.from_xml_string(to_mjcf(robot))
    # the world, one body per link, one per frame (the tool and the extra frames)
    assert model.nbody == 1 + robot.nb + 1 + len(robot.extra_frames)
    assert model.njnt == robot.nb
    for i in range(robot.nb):
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, robot.link_names[i])
        p = robot.parents[i]
        expected = (
            0 if p < 0 else mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, robot.link_names[p])
        )
        assert model.body_parentid[bid] == expected
    for q, _qd, _qdd in states(robot, 5, seed=3):
        data = mj_state(robot, model, q)
        mujoco.mj_kinematics(model, data)
        ts = robot.fk_all(q)
        for k, name in enumerate(robot.frames[robot.nb + 1 :], start=robot.nb + 1):
            sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
            assert sid >= 0, name
            assert_rel(data.site_xpos[sid], ts[k, :3, 3], f"site {name}")
            assert_rel(data.site_xmat[sid].reshape(3, 3), ts[k, :3, :3], f"site {name} axes")


def test_mjcf_export_of_a_tree_matches_mujoco_dynamics():
    mujoco = pytest.importorskip("mujoco")
    robot = branching_tree()
    require_tree_dynamics(robot)
    model = mujoco.MjModel.from_xml_string(to_mjcf(robot))
    idx = dof_index(robot, model)
    for q, qd, _qdd in states(robot, 10, seed=4):
        data = mj_state(robot, model, q, qd)
        mujoco.mj_forward(model, data)
        m = full_mass_matrix(model, data)
        assert_rel(robot.mass_matrix(q), m[np.ix_(idx, idx)], "M")
        assert_rel(robot.bias(q, qd), data.qfrc_bias[idx], "C qd + g")


def test_mjcf_export_of_mimic_joints_writes_joint_equalities():
    mujoco = pytest.importorskip("mujoco")
    robot = arm_with_fingers()
    root = ET.fromstring(to_mjcf(robot))
    eq = root.findall("equality/joint")
    assert [(e.get("joint1"), e.get("joint2")) for e in eq] == [("finger2", "finger1")]
    assert [float(v) for v in eq[0].get("polycoef").split()] == [0.02, -1.0, 0.0, 0.0, 0.0]
    model = mujoco.MjModel.from_xml_string(to_mjcf(robot, actuators="motor"))
    assert model.neq == 1 and model.nv == robot.nb
    assert model.nu == robot.n  # one actuator per independent coordinate
    require_tree_dynamics(robot)
    idx = dof_index(robot, model)
    g_mat = robot.coupling[0]
    for q, _qd, _qdd in states(robot, 5, seed=5):
        data = mj_state(robot, model, q)
        mujoco.mj_forward(model, data)
        m = full_mass_matrix(model, data)
        assert_rel(robot.mass_matrix(q), g_mat.T @ m[np.ix_(idx, idx)] @ g_mat, "G^T M G")


def _example_robot(relative):
    """A file of the example-robot-data package (the test extra), or a skip."""
    import sys
    from pathlib import Path

    for entry in sys.path:
        path = Path(entry) / "cmeel.prefix/share/example-robot-data/robots" / relative
        if path.is_file():
            return path
    pytest.skip(f"example-robot-data is not installed (no robots/{relative})")


def test_panda_with_mimic_fingers_exports_and_reloads():
    """The Franka Panda of example-robot-data (7 joints, a hand, two fingers, one a mimic): loaded,
    exported and read back by Pinocchio with mimic support and by MuJoCo."""
    pytest.importorskip("pinocchio")
    mujoco = pytest.importorskip("mujoco")
    path = _example_robot("panda_description/urdf/panda.urdf")
    try:
        robot = armlab.load(path)
    except ArmlabError as e:  # pragma: no cover - only before armlab reads trees
        pytest.skip(f"armlab cannot load the Panda's tree yet: {e}")
    assert robot.is_tree and robot.mimic
    pin = PinTree(robot, to_urdf(robot), mimic=True)
    for q, qd, qdd in states(robot, 5, seed=6):
        assert_rel(pin.frames(q), robot.fk_all(q), "every frame")
        # the file's <dynamics damping friction> are the drives' friction, which Pinocchio does not apply
        G = robot.coupling[0]
        fr = G.T @ np.array([j.friction(v) for j, v in zip(robot.joints, G @ qd)])
        assert_rel(robot.rnea(q, qd, qdd) - fr, pin.rnea(q, qd, qdd), "RNEA")
    model = mujoco.MjModel.from_xml_string(to_mjcf(robot))
    assert model.nv == robot.nb and model.neq == len(robot.mimic)
