"""Pinocchio, MuJoCo and Robotics Toolbox models of an armlab robot for checking its dynamics, built
here directly from the robot's description (``robot.joints[i].pre``, ``.post``, ``.offset``,
``robot.links[i]``, ``robot.tool``, ``robot.gravity_vector``), independently of armlab's URDF and MJCF
exporters and of the Rust model builder.

Frames: each body lives in its *joint frame* ``J_i``: at ``q = 0`` it sits at ``post_{i-1} @ pre_i @
Motion_z(offset_i)`` in ``J_{i-1}`` (frame 0 for the first joint), and the joint turns about or slides
along its z axis, so the engines' joint value equals armlab's ``q``. A link's CoM and inertia, given in
link frame i, are moved into ``J_i`` by ``post_i``. Frame 0 is each engine's world frame; gravity is
``robot.gravity_vector`` in frame 0.

The tool wrench ``f_tool = [f; n]`` (base axes, moment about the tool point P) is handed to each
engine in its own form: Pinocchio's ``fext`` (a spatial force per joint, in the joint's local frame,
moment about its origin, angular part second), MuJoCo's ``mj_applyFT`` (a force and a torque at a
world point) and RTB's ``fext``.
"""

from __future__ import annotations

import math

import numpy as np

from armlab.report.agreement import MujocoAdapter, PinocchioAdapter
from oracles.pin_oracle import PinCoriolis


def _motion(joint_type: str, value: float) -> np.ndarray:
    t = np.eye(4)
    if joint_type == "revolute":
        c, s = math.cos(value), math.sin(value)
        t[:2, :2] = [[c, -s], [s, c]]
    else:
        t[2, 3] = value
    return t


def joint_frame_bodies(
    robot,
) -> tuple[list[tuple[np.ndarray, float, np.ndarray, np.ndarray]], np.ndarray]:
    """Per joint: ``(origin, mass, com, inertia)`` in joint frames (``origin`` (4, 4): joint frame i at
    q = 0 in joint frame i-1; ``com`` (3,) m and ``inertia`` (3, 3) kg m^2 about the CoM, in joint
    axes), and the tool pose (4, 4) in the last joint frame."""
    out = []
    prev_post = np.eye(4)
    for joint, link in zip(robot.joints, robot.links):
        origin = prev_post @ np.asarray(joint.pre) @ _motion(joint.type, joint.offset)
        post = np.asarray(joint.post, dtype=float)
        r = post[:3, :3]
        com = r @ np.asarray(link.com, dtype=float) + post[:3, 3]
        inertia = r @ np.asarray(link.inertia, dtype=float) @ r.T
        out.append((origin, float(link.mass), com, 0.5 * (inertia + inertia.T)))
        prev_post = post
    return out, prev_post @ np.asarray(robot.tool, dtype=float)


# ----------------------------------------------------------------------------------------------------
# Pinocchio


class PinDynamics(PinCoriolis, PinocchioAdapter):
    """A ``pin.Model`` built joint by joint with ``addJoint`` (``JointModelRZ`` / ``JointModelPZ``)
    and ``appendBodyToJoint``, the joints ``j1``..``jn``; the tool point is the frame ``tool``.
    The report's :class:`~armlab.report.agreement.PinocchioAdapter` computes its dynamics
    (``mass_matrix``, ``rnea``, ``gravity``, ``aba``; here with an optional tool wrench)."""

    def __init__(self, robot) -> None:
        import pinocchio as pin

        self.n = robot.n
        bodies, tool = joint_frame_bodies(robot)
        model = pin.Model()
        parent = 0
        for k, (origin, mass, com, inertia) in enumerate(bodies):
            jtype = pin.JointModelRZ() if robot.joint_types[k] == "revolute" else pin.JointModelPZ()
            placement = pin.SE3(origin[:3, :3].copy(), origin[:3, 3].copy())
            jid = model.addJoint(parent, jtype, placement, f"j{k + 1}")
            model.appendBodyToJoint(jid, pin.Inertia(mass, com, inertia), pin.SE3.Identity())
            parent = jid
        self.tool_in_last = tool
        self.tool_id = model.addFrame(
            pin.Frame(
                "tool",
                parent,
                0,
                pin.SE3(tool[:3, :3].copy(), tool[:3, 3].copy()),
                pin.FrameType.OP_FRAME,
            )
        )
        # Frame 0 is the universe; the adapter sets the gravity, robot.gravity_vector.
        joint_names = [f"j{k + 1}" for k in range(robot.n)]
        super().__init__(robot, model, joint_names=joint_names, base_frame=None)

    def _fext(self, q, f_tool):
        """Pinocchio's external forces: the tool wrench as a spatial force on the last joint, in its
        local frame about its origin (``None`` without a wrench)."""
        if f_tool is None:
            return None
        pin = self.pin
        fext = [pin.Force.Zero() for _ in range(self.model.njoints)]
        pin.forwardKinematics(self.model, self.data, self.config(q))
        o = self.data.oMi[self.n]
        r, p = o.rotation, o.translation
        p_tool = r @ self.tool_in_last[:3, 3] + p
        f = np.asarray(f_tool[:3], dtype=float)
        n = np.asarray(f_tool[3:], dtype=float) + np.cross(p_tool - p, f)
        fext[self.n] = pin.Force(r.T @ f, r.T @ n)
        return fext

    def rnea(self, q, qd, qdd, f_tool=None):
        return super().rnea(q, qd, qdd, self._fext(q, f_tool))

    def aba(self, q, qd, tau, f_tool=None):
        return super().aba(q, qd, tau, self._fext(q, f_tool))

    def inverse_mass_matrix(self, q):
        m = self.pin.computeMinverse(self.model, self.data, self.config(q))
        return self.joint_matrix(np.triu(m) + np.triu(m, 1).T)

    def kinetic_energy(self, q, qd):
        return float(
            self.pin.computeKineticEnergy(self.model, self.data, self.config(q), self.velocity(qd))
        )

    def potential_energy(self, q):
        return float(self.pin.computePotentialEnergy(self.model, self.data, self.config(q)))

    def tool_jacobian(self, q):
        """(6, n) base Jacobian of the tool point, linear rows first (``LOCAL_WORLD_ALIGNED``)."""
        pin = self.pin
        pin.computeJointJacobians(self.model, self.data, self.config(q))
        pin.updateFramePlacements(self.model, self.data)
        return pin.getFrameJacobian(self.model, self.data, self.tool_id, pin.LOCAL_WORLD_ALIGNED)


# ----------------------------------------------------------------------------------------------------
# MuJoCo


def _num(x: float) -> str:
    return repr(float(x))


def _nums(xs) -> str:
    return " ".join(_num(x) for x in np.ravel(xs))


def mjcf(robot) -> str:
    """An MJCF text of the robot: nested bodies in joint frames (``pos``/``quat``), a ``hinge`` or
    ``slide`` joint along z with zero damping, armature and friction, an explicit ``<inertial>`` with
    ``fullinertia`` per body, no geoms (so no contacts) and the site ``tool``."""
    import mujoco

    bodies, tool = joint_frame_bodies(robot)

    def place(t):
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, np.ascontiguousarray(t[:3, :3]).ravel())
        return f'pos="{_nums(t[:3, 3])}" quat="{_nums(quat)}"'

    lines = [
        f'<mujoco model="{robot.name}">',
        '  <compiler angle="radian" inertiafromgeom="false" autolimits="false"/>',
        f'  <option gravity="{_nums(robot.gravity_vector)}" timestep="0.001" integrator="Euler"/>',
        "  <worldbody>",
    ]
    indent = "    "
    for k, (origin, mass, com, inertia) in enumerate(bodies):
        kind = "hinge" if robot.joint_types[k] == "revolute" else "slide"
        i = inertia
        full = [i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]
        lines += [
            f'{indent}<body name="b{k + 1}" {place(origin)}>',
            f'{indent}  <joint name="j{k + 1}" type="{kind}" axis="0 0 1" pos="0 0 0" '
            'limited="false" damping="0" armature="0" frictionloss="0" stiffness="0"/>',
            f'{indent}  <inertial pos="{_nums(com)}" mass="{_num(mass)}" fullinertia="{_nums(full)}"/>',
        ]
        indent += "  "
    lines.append(f'{indent}<site name="tool" {place(tool)}/>')
    for _ in bodies:
        indent = indent[:-2]
        lines.append(f"{indent}</body>")
    lines += ["  </worldbody>", "</mujoco>"]
    return "\n".join(lines) + "\n"


class MujocoDynamics(MujocoAdapter):
    """MuJoCo's dynamics of :func:`mjcf` (or of given MJCF text whose joints are named like
    ``joint_names`` and whose tool point is the site ``tool``), computed by the report's
    :class:`~armlab.report.agreement.MujocoAdapter` (constraints and actuation disabled):
    ``mj_fullM``, ``mj_inverse``, ``qfrc_bias`` and ``mj_forward`` with ``qfrc_applied = tau``, each
    with an optional tool wrench. Joint damping or armature is refused."""

    def __init__(self, robot, xml: str | None = None, joint_names=None) -> None:
        names = joint_names or [f"j{k + 1}" for k in range(robot.n)]
        super().__init__(robot, mjcf(robot) if xml is None else xml, joint_names=names)
        m = self.model
        self.last_body = self.bodies[-1]
        if np.any(m.dof_damping != 0) or np.any(m.dof_armature != 0):
            raise ValueError("the MJCF has joint damping or armature: not rigid-body dynamics")


# ----------------------------------------------------------------------------------------------------
# Robotics Toolbox for Python


def rtb_dynamics(robot):
    """An ``rtb.DHRobot`` of a DH robot with its links' mass, CoM ``r`` and inertia ``I`` (link
    frames), motor inertia ``Jm = 0``, gear ratio ``G = 1``, no friction, and the robot's gravity."""
    import roboticstoolbox as rtb
    from spatialmath import SE3

    if robot.dh is None:
        raise ValueError(f"{robot.name}: RTB needs a DH table")
    links = []
    modified = robot.convention == "modified"
    for row, link in zip(robot.dh, robot.links):
        kw = dict(
            a=row.a,
            alpha=row.alpha,
            offset=row.offset,
            m=float(link.mass),
            r=np.asarray(link.com, dtype=float).tolist(),
            I=np.asarray(link.inertia, dtype=float),
            G=1.0,
            Jm=0.0,
            B=0.0,
            Tc=[0.0, 0.0],
        )
        if row.joint_type == "revolute":
            cls = rtb.RevoluteMDH if modified else rtb.RevoluteDH
            links.append(cls(d=row.d, **kw))
        else:
            cls = rtb.PrismaticMDH if modified else rtb.PrismaticDH
            links.append(cls(theta=row.theta, **kw))
    return rtb.DHRobot(
        links,
        name=robot.name,
        tool=SE3(np.asarray(robot.tool, dtype=float), check=False),
        gravity=np.asarray(robot.gravity_vector, dtype=float).tolist(),
    )


def relative_error(a, b) -> float:
    """``max |a - b| / max(1, max |b|)``: the error measure of the dynamics cross-checks."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))
