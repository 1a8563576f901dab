"""Pinocchio (Carpentier et al., an independent rigid-body library) loading armlab's URDF export.

:class:`PinOracle` is the report's :class:`~armlab.report.agreement.PinocchioAdapter` (a
``pin.Model`` from ``armlab.io.urdf.to_urdf(robot)`` or any URDF text or file, in armlab's joint
order; continuous joints converted to Pinocchio's ``(cos, sin)`` pair; gravity
``robot.gravity_vector`` given in frame 0) with what the tests need beyond it. Frame 0 is the link
``base_frame`` (the URDF export's ``base``; with its ``world`` link Pinocchio's universe is the world,
so poses are re-expressed in frame 0) and spatial vectors are linear first.

Kinematics: :meth:`fk`, :meth:`fk_all`, :meth:`jacobian` ("base": ``LOCAL_WORLD_ALIGNED`` rotated into
frame-0 axes; "tool": ``LOCAL``). Dynamics, for the same model: the adapter's :meth:`mass_matrix`
(CRBA), :meth:`rnea`, :meth:`gravity_torque` and :meth:`aba`, and :meth:`coriolis` (Pinocchio's
Christoffel-consistent C, from :class:`PinCoriolis`, which ``dynamics_oracles.PinDynamics`` shares).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from armlab.report.agreement import PinocchioAdapter


class PinCoriolis:
    """Pinocchio's Christoffel-consistent C(q, qd) for a :class:`PinocchioAdapter`."""

    def coriolis(self, q, qd) -> np.ndarray:
        """C(q, qd) (n, n), Christoffel-consistent (``Mdot - 2C`` skew)."""
        c = self.pin.computeCoriolisMatrix(self.model, self.data, self.config(q), self.velocity(qd))
        return self.joint_matrix(c)


class PinOracle(PinCoriolis, PinocchioAdapter):
    """Pinocchio's view of a URDF. ``robot`` supplies the joint names (in armlab order), the
    link-frame offsets ``post`` of the export (for :meth:`fk_all`) and the gravity; ``urdf`` is URDF text
    or a path (default: ``to_urdf(robot)``). ``tool_frame``/``base_frame`` name the URDF links of the
    tool point and of frame 0. ``post``: link frame i in the URDF child link frame of joint i (default:
    the export's ``joint.post``; give identities for a URDF imported by armlab)."""

    def __init__(
        self,
        robot,
        urdf: str | Path | None = None,
        *,
        tool_frame: str = "tool",
        base_frame: str = "base",
        post=None,
    ) -> None:
        super().__init__(robot, urdf, base_frame=base_frame)
        self.robot = robot
        self.tool_id = self.frame_id(tool_frame)
        self.base_id = self.frame_id(base_frame)
        self.post = [np.asarray(j.post) for j in robot.joints] if post is None else list(post)

    # ------------------------------------------------------------------ kinematics

    def _to_frame0(self, t_u: np.ndarray) -> np.ndarray:
        return np.linalg.solve(self.t_u0, t_u)

    def fk(self, q) -> np.ndarray:
        """``T_0_P`` (4, 4)."""
        pin = self.pin
        pin.framesForwardKinematics(self.model, self.data, self.config(q))
        return self._to_frame0(self.data.oMf[self.tool_id].homogeneous)

    def fk_all(self, q) -> np.ndarray:
        """Frames 0..n and the tool in frame 0, (n + 2, 4, 4), as ``robot.fk_all``: link frame i is
        Pinocchio's joint i frame times ``post_i``."""
        pin = self.pin
        pin.framesForwardKinematics(self.model, self.data, self.config(q))
        out = [np.eye(4)]
        for jid, post in zip(self.joint_ids, self.post):
            out.append(self._to_frame0(self.data.oMi[jid].homogeneous) @ post)
        out.append(self._to_frame0(self.data.oMf[self.tool_id].homogeneous))
        return np.array(out)

    def jacobian(self, q, frame: str = "base") -> np.ndarray:
        """(6, n), linear rows first: the tool point's ``[v; w]`` in frame-0 axes ("base") or in the
        tool axes ("tool")."""
        pin = self.pin
        x = self.config(q)
        pin.computeJointJacobians(self.model, self.data, x)
        pin.updateFramePlacements(self.model, self.data)
        if frame == "base":
            j = pin.getFrameJacobian(self.model, self.data, self.tool_id, pin.LOCAL_WORLD_ALIGNED)
            j = np.asarray(j).reshape(6, -1)  # (6, 1) comes back as (6,)
            r = self.t_u0[:3, :3].T
            j = np.vstack([r @ j[:3], r @ j[3:]])
        elif frame == "tool":
            j = np.asarray(pin.getFrameJacobian(self.model, self.data, self.tool_id, pin.LOCAL))
            j = j.reshape(6, -1)
        else:
            raise ValueError(frame)
        return j[:, self.cols]

    # ------------------------------------------------------------------ dynamics

    def inertias(self) -> list[tuple[float, np.ndarray, np.ndarray]]:
        """Per armlab joint: (mass, lever = CoM in the joint frame, inertia about the CoM in joint axes)."""
        out = []
        for jid in self.joint_ids:
            y = self.model.inertias[jid]
            out.append((float(y.mass), np.array(y.lever), np.array(y.inertia)))
        return out

    def gravity_torque(self, q) -> np.ndarray:
        """g(q) (n,): the torque that holds the arm still."""
        return self.gravity(q)
