"""Small hand-built trees for the tests: a branching tree (``y_tree``), a 7-joint arm with two
prismatic fingers, one a mimic of the other (``gripper_arm``), and a UR-like chain with fixed base,
flange and tool frames (``ur_like``, from the elements of ``ur_elements``)."""

from __future__ import annotations

import math

import numpy as np

from armlab.model import design
from armlab.model.parts import Frame, Link, general_joint, pose_matrix
from armlab.model.robot import Robot
from armlab.model.tree import Element, merge_fixed, merged_links


def _link(name: str, mass: float, rng: np.random.Generator) -> Link:
    """A link with a random CoM and a random physical inertia."""
    r = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    p = rng.uniform(0.5, 1.0, 3)
    p[2] = min(p[2], p[0] + p[1])  # triangle inequality
    return Link(name, mass, rng.uniform(-0.1, 0.1, 3), r @ np.diag(p * 0.01) @ r.T)


def y_tree() -> Robot:
    """Three revolute joints: j1 on the base, j2 and j3 both on link a (a branching tree)."""
    rng = np.random.default_rng(1)
    joints = [
        general_joint("j1", "revolute", (-3, 3), (0, 0, 0.3), (0, 0, 0.2), (0, 0, 1)),
        general_joint("j2", "revolute", (-3, 3), (0.2, 0.1, 0.1), (0.3, 0, 0), (0, 1, 0)),
        general_joint("j3", "prismatic", (-0.5, 0.5), (-0.2, 0, 0.1), (0, 0.4, 0), (1, 0, -1)),
    ]
    links = [_link(k, m, rng) for k, m in (("a", 2.0), ("b", 1.0), ("c", 0.5))]
    frames = [Frame("sensor", "a", pose_matrix((0, 0, 0.05), (0.1, 0.2, 0.3)))]
    return Robot(
        name="y", convention="general", joints=joints, links=links, parents=[-1, 0, 0],
        frames=frames, tool=pose_matrix((0.1, 0, 0), (0, 0, 0.5)), tool_link="b",
        poses={"zero": [0, 0, 0]},
    )  # fmt: skip


def gripper_arm(mimic: bool = True) -> Robot:
    """A 7-joint arm with a hand frame and two prismatic fingers on link 7; finger2 mimics finger1
    (``mimic``) or is independent."""
    rng = np.random.default_rng(2)
    joints = []
    for i in range(7):
        axis = (0, 0, 1) if i % 2 == 0 else (0, 1, 0)
        xyz = (0.0, 0.0, 0.3) if i else (0.0, 0.0, 0.1)
        joints.append(general_joint(f"j{i + 1}", "revolute", (-2.8, 2.8), xyz, (0, 0, 0), axis))
    hand = pose_matrix((0, 0, 0.1), (0, 0, -math.pi / 4))
    for k, sign in (("finger1", 1.0), ("finger2", -1.0)):
        joints.append(
            general_joint(k, "prismatic", (0.0, 0.04), (0, 0, 0.16), (0, 0, -math.pi / 4),
                          (0, sign, 0))
        )  # fmt: skip
    links = [_link(f"link{i + 1}", 1.0 + 0.1 * i, rng) for i in range(7)]
    links += [_link("left", 0.015, rng), _link("right", 0.015, rng)]
    return Robot(
        name="gripper", convention="general", joints=joints, links=links,
        parents=[-1, 0, 1, 2, 3, 4, 5, 6, 6], frames=[Frame("hand", "link7", hand)],
        mimic={"finger2": ("finger1", 1.0, 0.0)} if mimic else None,
        tool=pose_matrix((0, 0, 0.2)), tool_link="link7",
    )  # fmt: skip


def ur_elements() -> tuple[list[Element], np.ndarray]:
    """A UR-like chain of six revolute joints with fixed frames: ``base`` on the base, ``flange``
    and ``tool0`` after the last joint (tool0 carries a mass), as a tree description."""
    rng = np.random.default_rng(3)
    places = [
        ((0, 0, 0.089), (0, 0, 0), (0, 0, 1)),
        ((0, 0.136, 0), (0, math.pi / 2, 0), (0, 1, 0)),
        ((0, -0.12, 0.425), (0, 0, 0), (0, 1, 0)),
        ((0, 0, 0.392), (0, math.pi / 2, 0), (0, 1, 0)),
        ((0, 0.093, 0), (0, 0, 0), (0, 0, 1)),
        ((0, 0, 0.095), (0, 0, 0), (0, 1, 0)),
    ]
    el = [Element("base_fixed", "base_link", "base", None, pose_matrix((0, 0, 0), (0, 0, math.pi)))]
    parent = "base_link"
    for i, (xyz, rpy, axis) in enumerate(places):
        j = general_joint(f"q{i + 1}", "revolute", (-6, 6), xyz, rpy, axis)
        link = _link(f"l{i + 1}", 3.0 - 0.4 * i, rng)
        props = design.MassProperties(link.mass, link.com, link.inertia)
        el.append(Element(j.name, parent, link.name, j, None, props))
        parent = link.name
    flange = pose_matrix((0, 0.082, 0), (0, 0, math.pi / 2))
    tool0 = pose_matrix((0, 0, 0.05), (-math.pi / 2, 0, 0))
    payload = design.MassProperties(0.3, np.array([0, 0, 0.02]), np.diag([1e-3, 1e-3, 5e-4]))
    el.append(Element("flange_fixed", "l6", "flange", None, flange))
    el.append(Element("tool_fixed", "flange", "tool0", None, tool0, payload))
    return el, flange @ tool0


def ur_like() -> Robot:
    """The UR-like chain with its fixed joints merged."""
    el, tool = ur_elements()
    m = merge_fixed("base_link", el)
    return Robot(
        name="ur", convention="general", joints=m.joints, links=merged_links(m),
        parents=m.parents, frames=m.frames, base_name="base_link", tool=tool,
    )  # fmt: skip


ROBOTS = {"y": y_tree, "gripper": gripper_arm, "ur": ur_like}
