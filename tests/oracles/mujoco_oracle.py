"""MuJoCo (Todorov et al., an independent simulator) loading armlab's MJCF export.

:class:`MujocoOracle` is the report's :class:`~armlab.report.agreement.MujocoAdapter` compiling
``armlab.io.mjcf.to_mjcf(robot)`` (or given MJCF text), with what the tests need beyond it. MuJoCo's
world frame is armlab's frame 0 in the export, so no base transform is needed; ``qpos`` equals
armlab's ``q``; MuJoCo's Jacobians ``jacp``, ``jacr`` are stacked linear first. Constraints (joint
limits) and actuators are disabled, so the dynamics are those of the free chain.

Kinematics: :meth:`fk`, :meth:`fk_all` (body i frame times ``post_i``), :meth:`jacobian` ("base", or
"tool" = rotated into the site's axes). Dynamics, the adapter's: :meth:`mass_matrix` (``mj_fullM``),
:meth:`rnea` (``mj_inverse``), :meth:`gravity_torque`, :meth:`bias` (``C qd + g``) and :meth:`aba`
(``mj_forward`` with ``qfrc_applied = tau``); :meth:`body_inertia`.
"""

from __future__ import annotations

import numpy as np

from armlab.report.agreement import MujocoAdapter


class MujocoOracle(MujocoAdapter):
    """MuJoCo's view of an MJCF. ``robot`` supplies the joint names and the ``post`` offsets;
    ``xml`` defaults to ``to_mjcf(robot, **export_options)``."""

    def __init__(self, robot, xml: str | None = None, **export_options) -> None:
        from armlab.io.mjcf import to_mjcf

        super().__init__(robot, to_mjcf(robot, **export_options) if xml is None else xml)
        self.robot = robot
        self.post = [np.asarray(j.post) for j in robot.joints]

    def _pose(self, pos, mat) -> np.ndarray:
        t = np.eye(4)
        t[:3, :3] = np.asarray(mat).reshape(3, 3)
        t[:3, 3] = pos
        return t

    # ------------------------------------------------------------------ kinematics

    def fk(self, q) -> np.ndarray:
        """``T_0_P`` (4, 4): the site ``tool``."""
        self._set(q)
        self.mj.mj_kinematics(self.model, self.data)
        return self._pose(self.data.site_xpos[self.site], self.data.site_xmat[self.site])

    def fk_all(self, q) -> np.ndarray:
        """Frames 0..n and the tool, (n + 2, 4, 4), as ``robot.fk_all``."""
        self._set(q)
        self.mj.mj_kinematics(self.model, self.data)
        d = self.data
        out = [np.eye(4)]
        for b, post in zip(self.bodies, self.post):
            out.append(self._pose(d.xpos[b], d.xmat[b]) @ post)
        out.append(self._pose(d.site_xpos[self.site], d.site_xmat[self.site]))
        return np.array(out)

    def jacobian(self, q, frame: str = "base") -> np.ndarray:
        """(6, n), linear rows first, of the tool point, in frame-0 ("base") or tool ("tool") axes."""
        mj, m, d = self.mj, self.model, self.data
        self._set(q)
        mj.mj_kinematics(m, d)
        mj.mj_comPos(m, d)
        jacp = np.zeros((3, m.nv))
        jacr = np.zeros((3, m.nv))
        mj.mj_jacSite(m, d, jacp, jacr, self.site)
        j = np.vstack([jacp, jacr])[:, self.dadr]
        if frame == "base":
            return j
        if frame == "tool":
            r = d.site_xmat[self.site].reshape(3, 3)
            return np.vstack([r.T @ j[:3], r.T @ j[3:]])
        raise ValueError(frame)

    # ------------------------------------------------------------------ dynamics

    def body_inertia(self, k: int) -> tuple[float, np.ndarray, np.ndarray]:
        """Body of joint k: (mass, CoM in the body frame, inertia about the CoM in body axes),
        rebuilt from MuJoCo's principal moments and ``body_iquat``."""
        mj, m = self.mj, self.model
        b = self.bodies[k]
        r = np.zeros(9)
        mj.mju_quat2Mat(r, m.body_iquat[b])
        r = r.reshape(3, 3)
        return float(m.body_mass[b]), np.array(m.body_ipos[b]), r @ np.diag(m.body_inertia[b]) @ r.T

    def gravity_torque(self, q) -> np.ndarray:
        """g(q) (n,)."""
        return self.gravity(q)
