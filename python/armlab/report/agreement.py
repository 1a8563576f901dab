"""The peer engines of the agreement section: Pinocchio loading armlab's URDF export and MuJoCo
compiling its MJCF export, each behind the same four calls (``mass_matrix``, ``rnea``, ``gravity``,
``aba``) in armlab's joint order and frame 0, and :func:`measure_agreement`, which compares them with
armlab's core on random states."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from armlab.report.numeric import random_states, rel

__all__ = ["AGREEMENT_QUANTITIES", "MujocoAdapter", "PinocchioAdapter", "measure_agreement"]


class PinocchioAdapter:
    """Pinocchio loading ``armlab.io.urdf.to_urdf(robot)``, in armlab's joint order and frame 0."""

    name = "Pinocchio"

    def __init__(self, robot: Any) -> None:
        import pinocchio as pin

        from armlab.io.urdf import to_urdf

        self.pin = pin
        self.version = str(getattr(pin, "__version__", "?"))
        self.model = pin.buildModelFromXML(to_urdf(robot))
        self.data = self.model.createData()
        base = self.model.getFrameId("base")
        pin.framesForwardKinematics(self.model, self.data, pin.neutral(self.model))
        r_u0 = self.data.oMf[base].homogeneous[:3, :3]
        self.model.gravity.linear = r_u0 @ np.asarray(robot.gravity_vector, dtype=float)
        self.joints = [self.model.joints[self.model.getJointId(j)] for j in robot.joint_names]
        self.cols = [j.idx_v for j in self.joints]

    def _q(self, q: np.ndarray) -> np.ndarray:
        out = self.pin.neutral(self.model)
        for qi, j in zip(q, self.joints):
            if j.nq == 2:  # a continuous joint: (cos, sin)
                out[j.idx_q : j.idx_q + 2] = math.cos(qi), math.sin(qi)
            else:
                out[j.idx_q] = qi
        return out

    def _v(self, v: np.ndarray) -> np.ndarray:
        out = np.zeros(self.model.nv)
        out[self.cols] = v
        return out

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        m = np.asarray(self.pin.crba(self.model, self.data, self._q(q)))
        m = np.triu(m) + np.triu(m, 1).T
        return m[np.ix_(self.cols, self.cols)]

    def rnea(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        tau = self.pin.rnea(self.model, self.data, self._q(q), self._v(qd), self._v(qdd))
        return np.asarray(tau)[self.cols]

    def gravity(self, q: np.ndarray) -> np.ndarray:
        g = self.pin.computeGeneralizedGravity(self.model, self.data, self._q(q))
        return np.asarray(g)[self.cols]

    def aba(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        qdd = self.pin.aba(self.model, self.data, self._q(q), self._v(qd), self._v(tau))
        return np.asarray(qdd)[self.cols]


class MujocoAdapter:
    """MuJoCo compiling ``armlab.io.mjcf.to_mjcf(robot)`` (its world frame is frame 0), with joint
    limits and actuators disabled: the free chain's dynamics."""

    name = "MuJoCo"

    def __init__(self, robot: Any) -> None:
        import mujoco

        from armlab.io.mjcf import to_mjcf

        self.mj = mujoco
        self.version = str(getattr(mujoco, "__version__", "?"))
        self.model = mujoco.MjModel.from_xml_string(to_mjcf(robot))
        off = mujoco.mjtDisableBit
        self.model.opt.disableflags |= int(off.mjDSBL_CONSTRAINT) | int(off.mjDSBL_ACTUATION)
        self.data = mujoco.MjData(self.model)
        ids = [
            mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in robot.joint_names
        ]
        if min(ids) < 0:
            raise KeyError(f"joints {robot.joint_names} not all in the MJCF export")
        self.qadr = [int(self.model.jnt_qposadr[j]) for j in ids]
        self.dadr = [int(self.model.jnt_dofadr[j]) for j in ids]

    def _set(self, q: np.ndarray, qd: Any = None, qdd: Any = None, tau: Any = None) -> None:
        d = self.data
        for arr in (d.qpos, d.qvel, d.qacc, d.qfrc_applied, d.ctrl):
            arr[:] = 0.0
        d.qpos[self.qadr] = q
        if qd is not None:
            d.qvel[self.dadr] = qd
        if qdd is not None:
            d.qacc[self.dadr] = qdd
        if tau is not None:
            d.qfrc_applied[self.dadr] = tau

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        mj, m, d = self.mj, self.model, self.data
        self._set(q)
        mj.mj_fwdPosition(m, d)
        full = np.zeros((m.nv, m.nv))
        try:
            mj.mj_fullM(m, d, full)  # MuJoCo >= 3.3: mj_fullM(m, d, dst)
        except TypeError:
            mj.mj_fullM(m, full, d.qM)  # older: mj_fullM(m, dst, qM)
        return full[np.ix_(self.dadr, self.dadr)]

    def rnea(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        self._set(q, qd, qdd)
        self.mj.mj_inverse(self.model, self.data)
        return self.data.qfrc_inverse[self.dadr].copy()

    def gravity(self, q: np.ndarray) -> np.ndarray:
        z = np.zeros(len(self.dadr))
        return self.rnea(q, z, z)

    def aba(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        self._set(q, qd, tau=tau)
        self.mj.mj_forward(self.model, self.data)
        return self.data.qacc[self.dadr].copy()


#: The quantities compared with the peers: name -> description.
AGREEMENT_QUANTITIES = {
    "M": "mass matrix M(q) (CRBA; MuJoCo mj_fullM)",
    "RNEA": "inverse dynamics τ = M q̈ + C q̇ + g",
    "g": "gravity torque g(q)",
    "ABA": "forward dynamics q̈ (articulated-body algorithm; MuJoCo mj_forward)",
}


def measure_agreement(robot: Any, count: int = 100, seed: int = 0) -> dict[str, dict[str, Any]]:
    """armlab's dynamics against Pinocchio (loading armlab's URDF export) and MuJoCo (loading its
    MJCF export) on ``count`` random states (``q`` uniform within the limits, ``qd``, ``qdd`` standard
    normal, ``tau`` the gravity torque plus noise of 10 N m / N).

    Returns ``{engine: {"available": bool, "version": str, "reason": str, "M": err, "RNEA": err,
    "g": err, "ABA": err}}`` with ``err`` the largest ``max |armlab - peer| / max(1, max |peer|)`` over
    the states. An engine that is not installed (or fails to load the export) has ``available =
    False`` and the reason."""
    states = random_states(robot, count, seed)
    out: dict[str, dict[str, Any]] = {}
    for cls in (PinocchioAdapter, MujocoAdapter):
        entry: dict[str, Any] = {"available": False, "version": "", "reason": ""}
        try:
            engine = cls(robot)
        except ImportError as e:
            entry["reason"] = f"not installed ({e.name or e})"
            out[cls.name] = entry
            continue
        except Exception as e:  # noqa: BLE001  (a peer that cannot load the export: say so)
            entry["reason"] = f"could not load armlab's export: {type(e).__name__}: {e}"
            out[cls.name] = entry
            continue
        errs = {k: 0.0 for k in AGREEMENT_QUANTITIES}
        for q, qd, qdd, tau in states:
            errs["M"] = max(errs["M"], rel(robot.mass_matrix(q), engine.mass_matrix(q)))
            errs["RNEA"] = max(errs["RNEA"], rel(robot.rnea(q, qd, qdd), engine.rnea(q, qd, qdd)))
            errs["g"] = max(errs["g"], rel(robot.gravity(q), engine.gravity(q)))
            errs["ABA"] = max(
                errs["ABA"], rel(robot.forward_dynamics(q, qd, tau), engine.aba(q, qd, tau))
            )
        entry.update(errs, available=True, version=engine.version, states=len(states))
        out[cls.name] = entry
    return out
