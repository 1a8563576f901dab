"""Random fixed-base kinematic trees for the tree tests, described once and written as URDF and MJCF.

:func:`random_tree` draws a :class:`Tree` from a seed: links with a mass, a centre of mass and an inertia
(``R diag(p) R^T`` with principal moments meeting the triangle inequality ``p1 + p2 >= p3``), and
revolute, prismatic and fixed joints, each with a parent link, an origin (``xyz``, ``rpy``), a unit
axis in any direction (off z, negative, or along a signed coordinate axis), limits and optionally a
mimic coupling ``q_joint = multiplier * q_primary + offset``. Each new joint hangs off a link drawn
uniformly among those already placed, so the trees branch at several depths, fixed joints sit mid-tree
and prismatic joints start branches. The joints are listed in the order they were drawn: a topological
order that is in general neither Pinocchio's (depth-first) nor MuJoCo's (XML body order).

Conventions (those of URDF): the child link frame of a joint is its joint frame, placed at
``T(xyz) Rz(yaw) Ry(pitch) Rx(roll)`` in the parent link frame at ``q = 0``, then moved by
``Rot(axis, q)`` (revolute) or ``Trans(q axis)`` (prismatic). The CoM and the inertia (about the CoM)
are in link axes. Gravity is ``(0, 0, -9.81)`` in the root link frame, which is the world.

**Coordinates.** The independent coordinates ``q`` (:attr:`Tree.independent`) are the non-fixed,
non-mimic joints in the order of :attr:`Tree.joints`. The moving joints (:attr:`Tree.moving`, mimic
ones included, same order) take ``q_full = G q + b`` (:meth:`Tree.coupling`).

No damping or armature: URDF has no armature and Pinocchio's RNEA and ABA ignore ``<dynamics
damping>`` while MuJoCo's ``mj_inverse`` subtracts joint damping, so the engines would not describe
the same system.

:func:`to_urdf` and :func:`to_mjcf` write the same tree (numbers with 17 significant digits, so both
parsers read the values drawn here bit for bit). In MJCF every link is a body (a fixed joint's child
is a plain child body without a joint), a body's inertial is ``fullinertia``, a mimic joint is an
``<equality><joint joint1=mimic joint2=primary polycoef="offset multiplier 0 0 0"/>``, contacts are
disabled and gravity is ``0 0 -9.81``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

GRAVITY = (0.0, 0.0, -9.81)
MOVING = ("revolute", "prismatic")


@dataclass(frozen=True)
class Link:
    """A body: ``mass`` kg, ``com`` (3,) m in link axes, ``inertia`` (3, 3) kg m^2 about the CoM in
    link axes. ``mass == 0`` (a frame without an inertial) is drawn only for leaves hung by a fixed
    joint."""

    name: str
    mass: float
    com: tuple[float, float, float]
    inertia: tuple[tuple[float, float, float], ...]

    @property
    def inertia_matrix(self) -> np.ndarray:
        return np.array(self.inertia, dtype=float)


@dataclass(frozen=True)
class Mimic:
    """``q_joint = multiplier * q_primary + offset`` (URDF ``<mimic joint=primary>``)."""

    joint: str
    multiplier: float
    offset: float


@dataclass(frozen=True)
class Joint:
    """A joint from link ``parent`` to link ``child``. ``type``: "revolute", "prismatic" or "fixed";
    ``xyz``, ``rpy``: the origin in the parent link frame; ``axis``: unit vector in the joint frame
    (unused for "fixed"); ``lower``, ``upper``: limits (rad or m)."""

    name: str
    type: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    lower: float = 0.0
    upper: float = 0.0
    mimic: Mimic | None = None

    @property
    def origin(self) -> np.ndarray:
        """(4, 4): the child link frame in the parent link frame at q = 0."""
        t = np.eye(4)
        t[:3, :3] = rpy_matrix(self.rpy)
        t[:3, 3] = self.xyz
        return t


@dataclass(frozen=True)
class Tree:
    """A fixed-base tree: ``links[0]`` is the root (fixed to the world), ``joints`` in a topological
    order (every parent link is the root or the child of an earlier joint)."""

    name: str
    links: tuple[Link, ...]
    joints: tuple[Joint, ...]
    gravity: tuple[float, float, float] = GRAVITY
    seed: int | None = field(default=None, compare=False)

    def __repr__(self) -> str:
        kinds = [j.type[0] for j in self.joints]
        return (
            f"Tree({self.name!r}: {len(self.links)} links, joints {''.join(kinds)}, "
            f"{len(self.mimics)} mimic, seed {self.seed})"
        )

    @property
    def root(self) -> str:
        return self.links[0].name

    @property
    def link_names(self) -> tuple[str, ...]:
        return tuple(link.name for link in self.links)

    @property
    def moving(self) -> tuple[Joint, ...]:
        """The revolute and prismatic joints (mimic ones included), in ``joints`` order."""
        return tuple(j for j in self.joints if j.type in MOVING)

    @property
    def independent(self) -> tuple[str, ...]:
        """Names of the independent coordinates: the non-fixed, non-mimic joints in ``joints`` order."""
        return tuple(j.name for j in self.moving if j.mimic is None)

    @property
    def n(self) -> int:
        return len(self.independent)

    @property
    def mimics(self) -> tuple[Joint, ...]:
        return tuple(j for j in self.moving if j.mimic is not None)

    @property
    def has_mimic(self) -> bool:
        return bool(self.mimics)

    def joint(self, name: str) -> Joint:
        return next(j for j in self.joints if j.name == name)

    def parent_joint(self, link: str) -> Joint | None:
        return next((j for j in self.joints if j.child == link), None)

    def children(self, link: str) -> tuple[Joint, ...]:
        return tuple(j for j in self.joints if j.parent == link)

    def coupling(self) -> tuple[np.ndarray, np.ndarray]:
        """``(G, b)`` with ``q_full = G q + b``: ``G`` (len(moving), n), ``b`` (len(moving),), rows in
        :attr:`moving` order, columns in :attr:`independent` order."""
        col = {name: k for k, name in enumerate(self.independent)}
        moving = self.moving
        g = np.zeros((len(moving), self.n))
        b = np.zeros(len(moving))
        for i, j in enumerate(moving):
            if j.mimic is None:
                g[i, col[j.name]] = 1.0
            else:
                g[i, col[j.mimic.joint]] = j.mimic.multiplier
                b[i] = j.mimic.offset
        return g, b

    def limits(self) -> np.ndarray:
        """(n, 2): lower and upper limits of the independent coordinates."""
        return np.array([[self.joint(n).lower, self.joint(n).upper] for n in self.independent])

    def features(self) -> set[str]:
        """What the tree exercises: "branch" (a link with two children or more), "branch_deep" (a
        branch below the root), "fixed_mid" (a fixed joint whose child has children), "fixed_leaf",
        "prismatic_branch" (a prismatic joint out of a link with two children or more, or one whose
        child branches), "axis_off" (an axis not along a coordinate axis), "axis_negative" (an axis
        with a negative component), "mimic", "massless"."""
        out: set[str] = set()
        for link in self.links:
            kids = self.children(link.name)
            if len(kids) >= 2:
                out.add("branch")
                if link.name != self.root:
                    out.add("branch_deep")
                if any(k.type == "prismatic" for k in kids):
                    out.add("prismatic_branch")
            if link.mass == 0.0:
                out.add("massless")
        for j in self.joints:
            kids = self.children(j.child)
            if j.type == "fixed":
                out.add("fixed_mid" if kids else "fixed_leaf")
                continue
            if j.type == "prismatic" and len(kids) >= 2:
                out.add("prismatic_branch")
            a = np.array(j.axis)
            if np.count_nonzero(a) > 1:
                out.add("axis_off")
            if (a < 0).any():
                out.add("axis_negative")
            if j.mimic is not None:
                out.add("mimic")
        return out


# ----------------------------------------------------------------------------------------------------
# rotations (written here so the reference side shares no code with armlab)


def rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rpy_matrix(rpy) -> np.ndarray:
    """URDF's fixed-axis roll-pitch-yaw: ``Rz(yaw) Ry(pitch) Rx(roll)``."""
    r, p, y = rpy
    return rot_z(y) @ rot_y(p) @ rot_x(r)


def matrix_quat(r: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z), w >= 0, of a rotation matrix (Shepperd's method)."""
    r = np.asarray(r, dtype=float)
    tr = np.trace(r)
    k = int(np.argmax([tr, r[0, 0], r[1, 1], r[2, 2]]))
    if k == 0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q = [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
    elif k == 1:
        s = 2.0 * math.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
        q = [(r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s]
    elif k == 2:
        s = 2.0 * math.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2])
        q = [(r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1])
        q = [(r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s]
    q = np.array(q)
    q /= np.linalg.norm(q)
    return -q if q[0] < 0 else q


def quat_matrix(q) -> np.ndarray:
    """Rotation matrix of a quaternion (w, x, y, z)."""
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def axis_motion(joint: Joint, value: float) -> np.ndarray:
    """(4, 4): the joint's motion ``Rot(axis, value)`` or ``Trans(value axis)`` (Rodrigues)."""
    t = np.eye(4)
    a = np.array(joint.axis, dtype=float)
    if joint.type == "revolute":
        k = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
        t[:3, :3] = np.eye(3) + math.sin(value) * k + (1.0 - math.cos(value)) * (k @ k)
    elif joint.type == "prismatic":
        t[:3, 3] = value * a
    return t


def link_poses(tree: Tree, q) -> dict[str, np.ndarray]:
    """Every link frame in the world (the root link) at independent coordinates ``q``, composed
    directly from the description: a third, plain reference for the engines' FK."""
    g, b = tree.coupling()
    full = dict(zip((j.name for j in tree.moving), g @ np.asarray(q, dtype=float) + b))
    out = {tree.root: np.eye(4)}
    for j in tree.joints:
        out[j.child] = out[j.parent] @ j.origin @ axis_motion(j, full.get(j.name, 0.0))
    return out


# ----------------------------------------------------------------------------------------------------
# the generator


def _unit(v) -> tuple[float, float, float]:
    v = np.asarray(v, dtype=float)
    v = v / np.linalg.norm(v)
    return (float(v[0]), float(v[1]), float(v[2]))


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    return quat_matrix(rng.normal(size=4))


def random_inertia(rng: np.random.Generator, mass: float) -> np.ndarray:
    """``R diag(p) R^T`` with random principal axes R and principal moments p (kg m^2) of a body of
    that mass: ``p1, p2`` in mass * [0.002, 0.05] and ``p3`` between ``|p1 - p2|`` and ``p1 + p2``
    (kept 1 % inside, so rounding in an engine's eigen-decomposition never breaks the triangle
    inequality), in a random order."""
    p1, p2 = mass * rng.uniform(0.002, 0.05, size=2)
    lo, hi = abs(p1 - p2), p1 + p2
    p3 = rng.uniform(lo + 0.01 * (hi - lo), hi - 0.01 * (hi - lo))
    p = rng.permutation([p1, p2, p3])
    r = _random_rotation(rng)
    i = r @ np.diag(p) @ r.T
    return 0.5 * (i + i.T)


def _random_axis(rng: np.random.Generator) -> tuple[float, float, float]:
    u = rng.uniform()
    if u < 0.3:  # along a signed coordinate axis (Pinocchio then builds RX/RY/RZ, PX/PY/PZ joints)
        a = np.zeros(3)
        a[rng.integers(3)] = rng.choice([-1.0, 1.0])
        return _unit(a)
    if u < 0.45:  # in a coordinate plane, one component negative
        a = rng.normal(size=3)
        a[rng.integers(3)] = 0.0
        a[np.argmax(np.abs(a))] = -abs(a[np.argmax(np.abs(a))])
        return _unit(a)
    return _unit(rng.normal(size=3))


def random_tree(
    seed: int,
    *,
    moving: tuple[int, int] = (3, 8),
    fixed: tuple[int, int] = (1, 3),
    mimic: int = 0,
    prismatic: float = 0.3,
    massless: float = 0.3,
) -> Tree:
    """A random tree from ``seed``: ``moving`` (lo, hi) revolute or prismatic joints (a fraction
    ``prismatic`` of them prismatic), ``fixed`` (lo, hi) fixed joints, up to ``mimic`` mimic joints
    (each coupled to an independent joint; none when there are too few joints), and each fixed leaf
    massless with probability ``massless``. Trees of three joints or more always branch."""
    rng = np.random.default_rng(seed)
    n_moving = int(rng.integers(moving[0], moving[1] + 1))
    n_fixed = int(rng.integers(fixed[0], fixed[1] + 1))
    kinds = ["prismatic" if rng.uniform() < prismatic else "revolute" for _ in range(n_moving)]
    kinds += ["fixed"] * n_fixed
    kinds = [str(k) for k in rng.permutation(kinds)]
    total = len(kinds)

    # Topology: joint k hangs off link p < k + 1 (0 = root); redraw until some link has two children.
    while True:
        parents = [int(rng.integers(0, k + 1)) for k in range(total)]
        if total < 3 or max(np.bincount(parents)) >= 2:
            break

    names = ["root"] + [f"link{k + 1}" for k in range(total)]
    has_children = set(parents)
    joints: list[Joint] = []
    for k, kind in enumerate(kinds):
        u = rng.uniform()
        if u < 0.1:
            xyz, rpy = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        elif u < 0.2:
            xyz = tuple(float(x) for x in rng.uniform(-0.5, 0.5, 3))
            rpy = (0.0, 0.0, 0.0)
        else:
            xyz = tuple(float(x) for x in rng.uniform(-0.5, 0.5, 3))
            rpy = (
                float(rng.uniform(-math.pi, math.pi)),
                float(rng.uniform(-0.5 * math.pi, 0.5 * math.pi)),
                float(rng.uniform(-math.pi, math.pi)),
            )
        if kind == "revolute":
            lower, upper = -float(rng.uniform(0.5, 3.0)), float(rng.uniform(0.5, 3.0))
        elif kind == "prismatic":
            lower, upper = -float(rng.uniform(0.05, 0.5)), float(rng.uniform(0.05, 0.5))
        else:
            lower = upper = 0.0
        joints.append(
            Joint(
                name=f"{kind}{k + 1}",  # by name, urdfdom orders kinds before numbers
                type=kind,
                parent=names[parents[k]],
                child=names[k + 1],
                xyz=xyz,  # type: ignore[arg-type]
                rpy=rpy,  # type: ignore[arg-type]
                axis=_random_axis(rng) if kind != "fixed" else (0.0, 0.0, 1.0),
                lower=lower,
                upper=upper,
            )
        )

    # Mimic couplings: a moving joint follows an independent one that comes before it in URDF
    # depth-first order (Pinocchio 4.1 refuses a mimic whose primary it has not parsed yet: "The
    # parent joint of the mimic joint is not in the kinematic tree"); in ``joints`` order the primary
    # may come before or after.
    dfs = [j.name for j in _urdf_order(names[0], joints)]
    moving_idx = [k for k, j in enumerate(joints) if j.type in MOVING]
    n_mimic = min(mimic, max(0, len(moving_idx) - 2))
    if n_mimic:
        by_dfs = sorted(moving_idx, key=lambda k: dfs.index(joints[k].name))
        followers = [int(k) for k in rng.choice(by_dfs[1:], size=n_mimic, replace=False)]
        for k in followers:
            before = [i for i in by_dfs[: by_dfs.index(k)] if i not in followers]
            if not before:
                continue
            p = joints[int(rng.choice(before))]
            m = float(rng.choice([-1.0, 1.0]) * rng.uniform(0.3, 2.0))
            off = float(rng.uniform(-0.3, 0.3)) if rng.uniform() < 0.7 else 0.0
            j = joints[k]
            joints[k] = Joint(**{**j.__dict__, "mimic": Mimic(p.name, m, off)})

    links = []
    for k, name in enumerate(names):
        leaf_fixed = k > 0 and kinds[k - 1] == "fixed" and k not in has_children
        if leaf_fixed and rng.uniform() < massless:
            links.append(Link(name, 0.0, (0.0, 0.0, 0.0), ((0.0,) * 3,) * 3))
            continue
        mass = float(rng.uniform(0.1, 5.0))
        com = tuple(float(x) for x in rng.uniform(-0.2, 0.2, 3))
        inertia = random_inertia(rng, mass)
        links.append(Link(name, mass, com, tuple(tuple(float(x) for x in row) for row in inertia)))  # type: ignore[arg-type]
    return Tree(name=f"tree{seed}", links=tuple(links), joints=tuple(joints), seed=seed)


def _urdf_order(root: str, joints) -> list[Joint]:
    """The joints depth-first from ``root``, children by joint name: the order in which urdfdom hands
    a tree to Pinocchio (its joints live in a map sorted by name)."""
    out: list[Joint] = []

    def visit(link: str) -> None:
        for j in sorted((j for j in joints if j.parent == link), key=lambda j: j.name):
            out.append(j)
            visit(j.child)

    visit(root)
    return out


def urdf_order(tree: Tree) -> list[Joint]:
    """The tree's joints in the order urdfdom (and so Pinocchio) visits them."""
    return _urdf_order(tree.root, tree.joints)


def random_state(tree: Tree, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    """``(q, qd, qdd, tau)`` for the independent coordinates: q inside the limits."""
    lim = tree.limits()
    n = tree.n
    q = rng.uniform(lim[:, 0], lim[:, 1]) if n else np.zeros(0)
    return q, rng.uniform(-2, 2, n), rng.uniform(-3, 3, n), rng.uniform(-5, 5, n)


# ----------------------------------------------------------------------------------------------------
# writers


def _f(x: float) -> str:
    return repr(float(x))


def _v(xs) -> str:
    return " ".join(_f(x) for x in xs)


def to_urdf(tree: Tree) -> str:
    """The tree as URDF text (a massless link has no ``<inertial>``)."""
    out = [f'<robot name="{tree.name}">']
    for link in tree.links:
        if link.mass == 0.0:
            out.append(f'  <link name="{link.name}"/>')
            continue
        i = link.inertia_matrix
        out += [
            f'  <link name="{link.name}">',
            "    <inertial>",
            f'      <origin xyz="{_v(link.com)}" rpy="0 0 0"/>',
            f'      <mass value="{_f(link.mass)}"/>',
            f'      <inertia ixx="{_f(i[0, 0])}" ixy="{_f(i[0, 1])}" ixz="{_f(i[0, 2])}" '
            f'iyy="{_f(i[1, 1])}" iyz="{_f(i[1, 2])}" izz="{_f(i[2, 2])}"/>',
            "    </inertial>",
            "  </link>",
        ]
    for j in tree.joints:
        out += [
            f'  <joint name="{j.name}" type="{j.type}">',
            f'    <parent link="{j.parent}"/>',
            f'    <child link="{j.child}"/>',
            f'    <origin xyz="{_v(j.xyz)}" rpy="{_v(j.rpy)}"/>',
        ]
        if j.type in MOVING:
            out += [
                f'    <axis xyz="{_v(j.axis)}"/>',
                f'    <limit lower="{_f(j.lower)}" upper="{_f(j.upper)}" effort="100" velocity="10"/>',
            ]
        if j.mimic is not None:
            m = j.mimic
            out.append(
                f'    <mimic joint="{m.joint}" multiplier="{_f(m.multiplier)}" offset="{_f(m.offset)}"/>'
            )
        out.append("  </joint>")
    out.append("</robot>")
    return "\n".join(out) + "\n"


def to_mjcf(tree: Tree) -> str:
    """The tree as MJCF text: nested bodies in ``joints`` order, ``hinge``/``slide`` joints at the body
    origin, ``fullinertia`` inertials (none for a massless link), mimic joints as joint equalities."""
    out = [
        f'<mujoco model="{tree.name}">',
        '  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>',
        f'  <option gravity="{_v(tree.gravity)}">',
        '    <flag contact="disable"/>',
        "  </option>",
        "  <worldbody>",
    ]

    def inertial(link: Link, pad: str) -> list[str]:
        if link.mass == 0.0:
            return []
        i = link.inertia_matrix
        full = (i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2])
        return [
            f'{pad}<inertial pos="{_v(link.com)}" mass="{_f(link.mass)}" fullinertia="{_v(full)}"/>'
        ]

    links = {link.name: link for link in tree.links}

    def body(name: str, pos, quat, joint: Joint | None, depth: int) -> None:
        pad = "  " * depth
        out.append(f'{pad}<body name="{name}" pos="{_v(pos)}" quat="{_v(quat)}">')
        if joint is not None and joint.type in MOVING:
            kind = "hinge" if joint.type == "revolute" else "slide"
            out.append(
                f'{pad}  <joint name="{joint.name}" type="{kind}" pos="0 0 0" axis="{_v(joint.axis)}" '
                f'range="{_f(joint.lower)} {_f(joint.upper)}"/>'
            )
        out.extend(inertial(links[name], pad + "  "))
        for child in tree.children(name):
            body(child.child, child.xyz, matrix_quat(rpy_matrix(child.rpy)), child, depth + 1)
        out.append(f"{pad}</body>")

    body(tree.root, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), None, 2)
    out.append("  </worldbody>")
    if tree.has_mimic:
        out.append("  <equality>")
        for j in tree.mimics:
            m = j.mimic
            assert m is not None
            out.append(
                f'    <joint joint1="{j.name}" joint2="{m.joint}" '
                f'polycoef="{_f(m.offset)} {_f(m.multiplier)} 0 0 0"/>'
            )
        out.append("  </equality>")
    out.append("</mujoco>")
    return "\n".join(out) + "\n"
