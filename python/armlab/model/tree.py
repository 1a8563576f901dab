"""Kinematic trees: the checks of a robot's tree (parents, named frames, mimic couplings), the
merging of fixed joints into their parent bodies, and the robots derived from a tree by locking
joints (:func:`locked`) or keeping one branch (:func:`subtree`).

A robot's moving joints are numbered in topological order (a parent before its children).
``parents[i]`` is the joint whose body joint ``i`` hangs from (-1: the base); ``joints[i].pre`` is
then the pose of joint frame ``i`` in that parent's *link* frame (frame 0 for the base). Frames
have names: the base, one link frame per moving joint (its link's name), the tool, then the extra
frames (:class:`~armlab.model.parts.Frame`, each fixed to a link or to the base), the order of
``robot.fk_all``. A mimic joint ``j`` follows its source ``s``: ``q_j = multiplier * q_s +
offset``; the independent coordinates ``q`` (``robot.n`` of them) give every joint's value by
``q_full = G q + b`` (``robot.coupling``).

A fixed joint is merged into the body it hangs from: the child link's mass properties are moved
into that body's link frame and combined by the parallel-axis theorem
(:func:`armlab.model.design.combine`), its shapes move with it, and its frame is kept as an extra
named frame.

>>> import numpy as np
>>> from armlab.model.parts import general_joint
>>> from armlab.model.robot import Robot
>>> j = [general_joint(f"j{i}", "revolute", (-3, 3), (0, 0, 0.5), (0, 0, 0), (0, 0, 1)) for i in range(3)]
>>> arm = Robot(name="y", convention="general", joints=j, parents=[-1, 0, 0])
>>> arm.frames
('base', 'link1', 'link2', 'link3', 'tool')
>>> arm.locked({"j1": 0.0}).n
2
"""

from __future__ import annotations

import dataclasses
import math
import operator
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from armlab.errors import ModelError, did_you_mean
from armlab.model import design as _design
from armlab.model.parts import (
    JOINT_TYPES,
    Frame,
    Joint,
    Link,
    as_general,
    combine_parts,
    joint_motion,
    unsupported_joint,
)

if TYPE_CHECKING:
    from armlab.model.robot import Robot

__all__ = ["Element", "Merged", "Tree", "locked", "merge_fixed", "resolve", "subtree"]


# ----------------------------------------------------------------------------------------------------
# the checked tree of a robot


@dataclasses.dataclass(frozen=True, eq=False)
class Tree:
    """A robot's checked tree. ``parents`` (nb,) ints (-1: the base); ``mimic``: joint name ->
    ``(source name, multiplier, offset)``; ``frames`` the extra frames; ``tool_index`` the joint whose
    link carries the tool; ``independent`` the joint index of each coordinate (n,); ``G`` (nb, n) and
    ``b`` (nb,) with ``q_full = G q + b``; ``frame_names`` every frame name in ``fk_all`` order."""

    parents: tuple[int, ...]
    mimic: dict[str, tuple[str, float, float]]
    frames: tuple[Frame, ...]
    tool_index: int
    independent: tuple[int, ...]
    G: np.ndarray
    b: np.ndarray
    frame_names: tuple[str, ...]
    joint_names: tuple[str, ...]

    @property
    def link_names(self) -> tuple[str, ...]:
        """The frame name of each link (nb,)."""
        return self.frame_names[1 : len(self.parents) + 1]

    @property
    def is_chain(self) -> bool:
        """Whether ``parents[i] == i - 1`` for every joint."""
        return self.parents == tuple(range(-1, len(self.parents) - 1))


def resolve(
    joints: Sequence[Joint],
    link_names: Sequence[str],
    parents: Sequence[int] | None,
    frames: Sequence[Frame] | None,
    mimic: Mapping[str, Any] | None,
    names: tuple[str, str, str | None],
) -> Tree:
    """Checks a robot's tree and resolves it: ``joints`` (nb) and their ``link_names`` (nb),
    ``parents`` (None: a chain), extra ``frames``, ``mimic`` (joint name -> ``(source,
    multiplier=1, offset=0)``), ``names = (base_name, tool_name, tool_link or None)``. Raises
    :class:`ModelError` naming the joint, frame or link at fault."""
    for j in joints:
        if j.type not in JOINT_TYPES:
            if j.type in ("floating", "planar", "ball", "free", "spherical"):
                raise ModelError(unsupported_joint(j.name, j.type))
            raise ModelError(
                f"joint {j.name!r}: type must be 'revolute' or 'prismatic', got {j.type!r}"
            )
    jnames = [j.name for j in joints]
    par = _parents(jnames, parents)
    couplings = _mimic(jnames, mimic)
    base_name, tool_name, tool_link = names
    if base_name == tool_name:
        raise ModelError(f"base_name and tool_name are both {base_name!r}")
    link_names = frame_link_names(link_names, base_name, tool_name)
    extra = tuple(frames or ())
    for f in extra:
        if not isinstance(f, Frame):
            raise ModelError(f"frames: expected armlab.model.parts.Frame values, got {f!r}")
    all_names = (base_name, *link_names, tool_name, *(f.name for f in extra))
    _distinct(all_names)
    bodies = (base_name, *link_names)
    for f in extra:
        if f.parent not in bodies:
            hint = did_you_mean(f.parent, bodies)
            raise ModelError(
                f"frame {f.name!r}: its parent {f.parent!r} is not a link{hint}; links: "
                f"{list(bodies)}"
            )
    if tool_link is None:
        tool_index = len(joints) - 1
    elif tool_link in link_names:
        tool_index = list(link_names).index(tool_link)
    else:
        hint = did_you_mean(tool_link, link_names)
        raise ModelError(
            f"tool_link: no link named {tool_link!r}{hint} (the tool is fixed to a moving link); "
            f"links: {list(link_names)}"
        )
    independent, G, b = _coupling(jnames, couplings)
    G.flags.writeable = False
    b.flags.writeable = False
    return Tree(par, couplings, extra, tool_index, independent, G, b, all_names, tuple(jnames))


def _parents(names: Sequence[str], parents: Sequence[int] | None) -> tuple[int, ...]:
    """The checked parent index of each joint (-1: the base), parents before children."""
    nb = len(names)
    if parents is None:
        return tuple(range(-1, nb - 1))
    if isinstance(parents, (str, bytes)) or len(parents) != nb:
        got = len(parents) if not isinstance(parents, (str, bytes)) else repr(parents)
        raise ModelError(f"parents: expected one parent index per joint ({nb}), got {got}")
    out = []
    for i, p in enumerate(parents):
        try:
            if isinstance(p, bool):
                raise TypeError
            p = operator.index(p)
        except TypeError:
            raise ModelError(
                f"parents[{i}] (joint {names[i]!r}): expected a joint index or -1 (the base), "
                f"got {p!r}"
            ) from None
        if not -1 <= p < nb:
            raise ModelError(
                f"parents[{i}]: joint {names[i]!r} hangs from joint {p}, which does not exist "
                f"(expected -1 for the base or 0..{nb - 1})"
            )
        if p == i:
            raise ModelError(f"parents[{i}]: joint {names[i]!r} cannot be its own parent")
        out.append(p)
    for i in range(nb):  # a cycle: following the parents from i comes back to i
        path, k = [i], out[i]
        while k != -1 and len(path) <= nb:
            if k == i:
                loop = " -> ".join(repr(names[m]) for m in [*path, i])
                raise ModelError(f"parents: the joints form a cycle ({loop}); a tree has none")
            path.append(k)
            k = out[k]
    for i, p in enumerate(out):
        if p > i:
            raise ModelError(
                f"parents[{i}]: joint {names[i]!r} comes before its parent {names[p]!r}; list the "
                "joints in topological order (each parent before its children)"
            )
    return tuple(out)


def _mimic(names: Sequence[str], mimic: Mapping[str, Any] | None) -> dict[str, tuple]:
    """The checked mimic couplings: joint name -> ``(source, multiplier, offset)``, no loop."""
    out: dict[str, tuple[str, float, float]] = {}
    for j, spec in (mimic or {}).items():
        if j not in names:
            raise ModelError(f"mimic: no joint named {j!r}{did_you_mean(j, names)}")
        spec = (spec,) if isinstance(spec, str) else tuple(spec)
        if not 1 <= len(spec) <= 3 or not isinstance(spec[0], str):
            raise ModelError(
                f"mimic joint {j!r}: expected (source joint name, multiplier, offset), got {spec!r}"
            )
        src = spec[0]
        mult = float(spec[1]) if len(spec) > 1 else 1.0
        off = float(spec[2]) if len(spec) > 2 else 0.0
        if src not in names:
            raise ModelError(
                f"mimic joint {j!r}: its source joint {src!r} does not exist"
                f"{did_you_mean(src, names)}"
            )
        if src == j:
            raise ModelError(f"mimic joint {j!r} cannot mimic itself")
        if not (math.isfinite(mult) and math.isfinite(off)):
            raise ModelError(
                f"mimic joint {j!r}: multiplier and offset must be finite, got {mult} and {off}"
            )
        out[j] = (src, mult, off)
    for j in out:
        path = [j]
        while path[-1] in out:
            nxt = out[path[-1]][0]
            if nxt in path:
                loop = " -> ".join(repr(m) for m in [*path[path.index(nxt) :], nxt])
                raise ModelError(f"mimic: the couplings form a loop ({loop}), no joint is free")
            path.append(nxt)
    return out


def _coupling(
    names: Sequence[str], mimic: Mapping[str, tuple[str, float, float]]
) -> tuple[tuple[int, ...], np.ndarray, np.ndarray]:
    """``(independent, G, b)``: the joint of each coordinate and ``q_full = G q + b``, a mimic of a
    mimic followed to its independent joint."""
    independent = tuple(i for i, name in enumerate(names) if name not in mimic)
    column = {names[i]: c for c, i in enumerate(independent)}
    G = np.zeros((len(names), len(independent)))
    b = np.zeros(len(names))
    for i, name in enumerate(names):
        mult, off, k = 1.0, 0.0, name
        while k in mimic:  # q_k = m q_s + o, so q_name = mult (m q_s + o) + off
            s, m, o = mimic[k]
            off += mult * o
            mult *= m
            k = s
        G[i, column[k]] = mult
        b[i] = off
    return independent, G, b


def frame_link_names(names: Sequence[str], base_name: str, tool_name: str) -> list[str]:
    """The frame name of each link: its name unless it is empty or taken (by the base, the tool or
    an earlier link), then ``link{i+1}`` (made unique)."""
    used = {base_name, tool_name}
    out = []
    for i, name in enumerate(names):
        if not name or name in used:
            name, k = f"link{i + 1}", 2
            while name in used:
                name, k = f"link{i + 1}_{k}", k + 1
        used.add(name)
        out.append(name)
    return out


def _distinct(names: Sequence[str]) -> None:
    """Raises ModelError naming the first frame name given twice (base, links, tool, frames)."""
    seen: set[str] = set()
    for name in names:
        if not isinstance(name, str) or not name:
            raise ModelError(f"frame names must be non-empty strings, got {name!r}")
        if name in seen:
            raise ModelError(
                f"two frames are named {name!r} (the base, the links, the tool and the extra "
                "frames share one namespace)"
            )
        seen.add(name)


def core_options(tree: Tree, names: tuple[str, str], link_names: Sequence[str]) -> dict[str, Any]:
    """The tree keywords of ``armlab._core.Model`` that differ from a plain chain's defaults."""
    nb = len(tree.parents)
    out: dict[str, Any] = {}
    if not tree.is_chain:
        out["parents"] = list(tree.parents)
    if (names[0], list(link_names), names[1]) != (
        "base",
        [f"link{i + 1}" for i in range(nb)],
        "tool",
    ):
        out["frame_names"] = (names[0], list(link_names), names[1])
    if tree.frames:
        index = {name: i for i, name in enumerate(link_names)}
        out["frames"] = [
            (f.name, index.get(f.parent, -1), np.ascontiguousarray(f.pose)) for f in tree.frames
        ]
    if tree.mimic:
        pos = {name: i for i, name in enumerate(tree.joint_names)}
        out["mimic"] = [(pos[j], pos[s], m, o) for j, (s, m, o) in tree.mimic.items()]
    if tree.tool_index != nb - 1:
        out["tool_joint"] = tree.tool_index
    return out


# ----------------------------------------------------------------------------------------------------
# merging fixed joints


@dataclasses.dataclass(frozen=True, eq=False)
class Element:
    """One joint of a tree description before merging. ``parent`` and ``child``: link names.
    ``joint``: the moving joint (its ``pre`` in the parent link frame), or None for a fixed joint
    whose child link frame is at ``origin`` (4, 4) in the parent link frame. ``mass``: the child
    link's mass properties in its frame (None: massless); ``shapes`` its geometry."""

    name: str
    parent: str
    child: str
    joint: Joint | None
    origin: np.ndarray | None = None
    mass: _design.MassProperties | None = None
    shapes: tuple[_design.Shape, ...] = ()


@dataclasses.dataclass
class Merged:
    """A tree description with its fixed joints merged. ``joints`` (nb, general convention),
    ``link_names`` (nb), ``parents`` (nb); ``parts[k]``: the mass properties merged into body k, in
    its link frame, with the link each came from; ``shapes[k]`` and ``base_shapes``; ``frames``: one
    :class:`Frame` per fixed joint's child link; ``where``: each link name -> (body index, -1 the
    base; pose (4, 4) of that link's frame in the body's link frame)."""

    joints: list[Joint]
    link_names: list[str]
    parents: list[int]
    parts: list[list[tuple[_design.MassProperties, str]]]
    shapes: list[list[_design.Shape]]
    base_shapes: list[_design.Shape]
    frames: list[Frame]
    where: dict[str, tuple[int, np.ndarray]]
    base_name: str

    def body_name(self, k: int) -> str:
        """The link name of body ``k`` (the base's name for -1)."""
        return self.base_name if k < 0 else self.link_names[k]

    def place(self, link: str, pose: np.ndarray) -> tuple[str, np.ndarray]:
        """``(body link name, pose)`` of a frame at ``pose`` (4, 4) in ``link``'s frame."""
        k, x = self.where[link]
        return self.body_name(k), x @ pose


def merge_fixed(base_name: str, elements: Sequence[Element]) -> Merged:
    """Merges the fixed joints of a tree description (``elements`` in topological order, the root
    link named ``base_name``): each fixed child link joins the body it hangs from, with its frame
    kept (:class:`Merged`). The moving joints are re-placed in their new parent link frames and
    written in the general convention (their motion unchanged)."""
    m = Merged([], [], [], [], [], [], [], {base_name: (-1, np.eye(4))}, base_name)
    for e in elements:
        if e.parent not in m.where:
            raise ModelError(f"joint {e.name!r}: its parent link {e.parent!r} comes after it")
        k, x = m.where[e.parent]
        if e.joint is None:
            origin = np.asarray(e.origin, dtype=float)
            xc = x @ origin
            m.where[e.child] = (k, xc)
            m.frames.append(Frame(e.child, m.body_name(k), xc))
        else:
            identity = np.array_equal(x, np.eye(4))
            m.joints.append(as_general(e.joint, None if identity else x))
            m.link_names.append(e.child)
            m.parents.append(k)
            m.parts.append([])
            m.shapes.append([])
            k, xc = len(m.joints) - 1, np.eye(4)
            m.where[e.child] = (k, xc)
        _add_body(m, k, xc, e)
    return m


def _add_body(m: Merged, k: int, x: np.ndarray, e: Element) -> None:
    """Adds the mass (not to the base, which does not move) and the shapes of ``e``'s child link,
    whose frame is ``x`` in body ``k``'s link frame."""
    r, p = x[:3, :3], x[:3, 3]
    if e.mass is not None and k >= 0:
        props = _design.MassProperties(
            e.mass.mass, r @ np.asarray(e.mass.com) + p, r @ np.asarray(e.mass.inertia) @ r.T
        )
        m.parts[k].append((props, e.child))
    moved = [
        _design.Shape(s.kind, dict(s.dims), x @ s.pose, s.density, s.material, s.inertial)
        for s in e.shapes
    ]
    (m.base_shapes if k < 0 else m.shapes[k]).extend(moved)


def merged_links(m: Merged) -> list[Link]:
    """One :class:`Link` per body of ``m``, its parts combined (parallel-axis theorem); a body
    without parts is massless (mass 0, zero inertia)."""
    out = []
    for k, name in enumerate(m.link_names):
        parts = [p for p, _ in m.parts[k]]
        props = (
            combine_parts(parts)
            if parts
            else _design.MassProperties(0.0, np.zeros(3), np.zeros((3, 3)))
        )
        out.append(
            Link(
                name,
                float(props.mass),
                np.array(props.com),
                np.array(props.inertia),
                tuple(m.shapes[k]),
                explicit=True,
            )
        )
    return out


# ----------------------------------------------------------------------------------------------------
# locking joints, keeping a branch


def _elements(robot: Robot, fixed: Mapping[int, float]) -> list[Element]:
    """The robot's joints as a tree description, the joints ``fixed`` (index -> full joint value)
    written as fixed joints at that value."""
    out = []
    names = robot.link_names
    for i, (j, link) in enumerate(zip(robot.joints, robot.links)):
        parent = robot.base_name if robot.parents[i] < 0 else names[robot.parents[i]]
        mass = (
            _design.MassProperties(link.mass, link.com, link.inertia) if robot.has_inertia else None
        )
        origin = None
        if i in fixed:
            origin = j.pre @ joint_motion(j.type, fixed[i] + j.offset) @ j.post
        out.append(
            Element(j.name, parent, names[i], None if i in fixed else j, origin, mass, link.shapes)
        )
    return out


def locked(robot: Robot, values: Mapping[str, float]) -> Robot:
    """``robot`` with the joints of ``values`` (joint name -> value, m or rad, within its limits)
    fixed there and merged into their parent bodies (:func:`merge_fixed`); a locked joint's mimics
    are locked at ``multiplier * value + offset``. The locked links' frames stay as extra frames
    (after the robot's own), the children of a locked link hang from its parent body with their
    placements composed, and the named poses, gains and experiments keep the other coordinates."""
    if not isinstance(values, Mapping):
        raise ModelError(f"{robot.name}: locked: expected a mapping joint name -> value")
    all_names = [j.name for j in robot.joints]
    q = np.zeros(robot.n)
    chosen: list[int] = []
    for name, v in values.items():
        if name not in all_names:
            raise ModelError(
                f"{robot.name}: locked: no joint named {name!r}"
                f"{did_you_mean(str(name), robot.joint_names)}; joints: {list(robot.joint_names)}"
            )
        if name in robot.mimic:
            raise ModelError(
                f"{robot.name}: locked: joint {name!r} is a mimic of {robot.mimic[name][0]!r}; "
                "lock the joint it follows"
            )
        c = robot.joint_names.index(name)
        v = float(v)
        lo, hi = robot.limits[c]
        if not lo <= v <= hi:
            unit = "m" if robot.joint_types[c] == "prismatic" else "rad"
            raise ModelError(
                f"{robot.name}: locked: {name} = {v} {unit} is outside its limits [{lo}, {hi}]"
            )
        q[c] = v
        chosen.append(c)
    if not chosen:
        return robot
    full = robot.coupling[0] @ q + robot.coupling[1]
    column = np.argmax(np.abs(robot.coupling[0]) > 0, axis=1)
    fixed = {i: float(full[i]) for i in range(robot.nb) if column[i] in chosen}
    if len(fixed) == robot.nb:
        raise ModelError(f"{robot.name}: locked: locking every joint leaves no moving joint")
    m = merge_fixed(robot.base_name, _elements(robot, fixed))
    keep = [c for c in range(robot.n) if c not in chosen]
    return _derived(robot, m, keep, m.frames)


def subtree(robot: Robot, tip: str) -> Robot:
    """The chain from the base to the frame ``tip`` (a name of ``robot.frames``) with everything
    rigidly attached to its bodies (their extra frames); the other branches are dropped. The tool
    is ``tip`` (unless ``tip`` is the base). A mimic joint whose source is dropped becomes
    independent; named poses, gains and experiments keep the coordinates that remain."""
    if tip not in robot.frames:
        raise ModelError(
            f"{robot.name}: subtree: no frame named {tip!r}{did_you_mean(tip, robot.frames)}; "
            f"frames: {list(robot.frames)}"
        )
    k = robot.frames.index(tip)
    link_names = list(robot.link_names)
    if k == 0 or (
        k > robot.nb + 1 and robot.extra_frames[k - robot.nb - 2].parent == robot.base_name
    ):
        raise ModelError(f"{robot.name}: subtree: frame {tip!r} is on the base, no joint moves it")
    if k <= robot.nb:
        body, pose = k - 1, np.eye(4)
    elif k == robot.nb + 1:
        body, pose = robot.tree.tool_index, robot.tool
    else:
        f = robot.extra_frames[k - robot.nb - 2]
        body, pose = link_names.index(f.parent), f.pose
    path = [body]
    while robot.parents[path[-1]] >= 0:
        path.append(robot.parents[path[-1]])
    kept = sorted(path)
    elements = [e for i, e in enumerate(_elements(robot, {})) if i in kept]
    m = merge_fixed(robot.base_name, elements)
    convention = "general"
    if robot.dh is not None:  # a DH chain: its first joints, as they are
        m.joints, convention = list(robot.joints[: len(kept)]), robot.convention
    kept_names = {robot.joints[i].name for i in kept}
    mimic = {j: s for j, s in robot.mimic.items() if j in kept_names and s[0] in kept_names}
    indep = [i for i in kept if robot.joints[i].name not in mimic]
    column = np.argmax(np.abs(robot.coupling[0]) > 0, axis=1)
    return _derived(
        robot, m, [int(column[i]) for i in indep], (), tool=(link_names[body], pose),
        mimic=mimic, coordinate_joints=indep, convention=convention,
    )  # fmt: skip


def _derived(
    robot: Robot,
    m: Merged,
    keep: Sequence[int],
    new_frames: Sequence[Frame],
    *,
    tool: tuple[str, np.ndarray] | None = None,
    mimic: Mapping[str, tuple] | None = None,
    coordinate_joints: Sequence[int] | None = None,
    convention: str = "general",
) -> Robot:
    """The robot of the merged tree ``m``: its coordinates are the old coordinates ``keep``
    (indices), with the named poses, gains and experiments cut to them."""
    frames = [
        Frame(f.name, *m.place(f.parent, f.pose)) for f in robot.extra_frames if f.parent in m.where
    ]
    frames += list(new_frames)
    tool_link, tool_pose = m.place(*(tool or (robot.tool_link, robot.tool)))
    if tool_link == robot.base_name:
        raise ModelError(f"{robot.name}: the tool would be fixed to the base (no joint moves it)")
    if mimic is None:
        kept_joints = {j.name for j in m.joints}
        mimic = {j: s for j, s in robot.mimic.items() if j in kept_joints}
    idx = list(keep)

    def cut(a: Any) -> np.ndarray:
        if coordinate_joints is not None:  # full joint values of the joints that are coordinates
            return (robot.coupling[0] @ np.asarray(a, float) + robot.coupling[1])[coordinate_joints]
        return np.asarray(a, dtype=float)[idx]

    def cut_gain(a: Any) -> np.ndarray:
        return np.asarray(a, dtype=float)[idx]

    def cut_step(a: Any) -> np.ndarray:
        if coordinate_joints is not None:
            return (robot.coupling[0] @ np.asarray(a, float))[coordinate_joints]
        return np.asarray(a, dtype=float)[idx]

    experiments = {
        k: {
            **e,
            "start": e["start"] if isinstance(e["start"], str) else cut(e["start"]),
            "step": cut_step(e["step"]),
        }
        for k, e in robot.experiments.items()
    }
    return robot._replaced(
        convention=convention,
        joints=m.joints,
        links=merged_links(m) if robot.has_inertia else None,
        link_names=m.link_names,
        parents=m.parents,
        frames=frames,
        mimic=mimic,
        tool=tool_pose,
        tool_link=tool_link,
        base_shapes=[*robot.base_shapes, *m.base_shapes],
        poses={k: cut(v) for k, v in robot.poses.items()},
        gains={c: {k: cut_gain(v) for k, v in g.items()} for c, g in robot.gains.items()},
        experiments=experiments,
    )
