"""Pinocchio and MuJoCo views of a random tree (:mod:`helpers.trees`), in the tree's own coordinates.

Both engines read the text written by ``helpers.trees`` (``to_urdf`` for Pinocchio, ``to_mjcf`` for
MuJoCo) and nothing of armlab, so they are an independent reference for armlab's tree loading.

**Coordinates.** ``q``, ``qd``, ``qdd``, ``tau`` are in the order of ``tree.independent``: the
non-fixed, non-mimic joints in the order the description lists them. Neither engine uses that order:
Pinocchio numbers joints depth-first through the URDF tree (children in urdfdom's order, by joint
name), MuJoCo in XML body order (depth-first, children as written). Each view maps its own indices to
the description's by joint name (``PinTree.q_index``, ``MujocoTree.dof_index``).

**Frames.** One per link, named after it, the root link being the world: ``fk(q)`` gives every
link frame's pose (4, 4) in the world; ``jacobians(q)`` every link frame's Jacobian (6, n), linear rows
first, in world axes, at the frame origin (Pinocchio's ``LOCAL_WORLD_ALIGNED``; MuJoCo's
``mj_jacBody``, which is taken at the body origin ``xpos``).

**Dynamics.** ``rnea(q, qd, qdd)``, ``mass_matrix(q)``, ``gravity(q)`` (the torque that holds the tree
still), ``bias(q, qd) = C qd + g`` and ``aba(q, qd, tau)``; gravity ``(0, 0, -9.81)`` in the world.

**Mimic joints** (``q_full = G q + b``, ``tree.coupling()``): Pinocchio loads the URDF with
``mimic=True``, so a mimic joint has no coordinate of its own and the algorithms work on the
reduced system (``tau = G^T tau_full``, ``M = G^T M_full G``); its ABA refuses mimic models and its
CRBA has two defects on them, worked around in :class:`PinTree`. MuJoCo's joint equality is a soft
constraint (its forward dynamics let the coupling drift by the solver's impedance and its inverse
dynamics add a constraint force), so MuJoCo's own mimic model is not a reference at 1e-9. For mimic
trees :class:`MujocoTree` instead evaluates MuJoCo's *free* tree (every moving joint a coordinate,
constraints disabled) at ``q_full = G q + b``, ``qd_full = G qd``, ``qdd_full = G qdd`` and reduces
it with G exactly (``G`` is constant, so ``Gdot qd = 0``): the same system, computed by an engine that
knows nothing of mimic joints. :func:`mujoco_equality_tree` gives MuJoCo's soft-constraint model for
anyone who wants to look at it.
"""

from __future__ import annotations

import numpy as np

from helpers.trees import Tree, quat_matrix, to_mjcf, to_urdf


def relative_error(a, b) -> float:
    """``max |a - b| / max(1, max |b|)``: the error measure of the cross-checks (the same as
    ``oracles.dynamics_oracles.relative_error``, repeated so that nothing here imports armlab)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


__all__ = [
    "MujocoTree",
    "PinTree",
    "mujoco_equality_tree",
    "relative_error",
]


# ----------------------------------------------------------------------------------------------------
# Pinocchio


class PinTree:
    """Pinocchio's model of a tree, from its URDF (``urdf``: text, default ``to_urdf(tree)``), loaded
    with ``mimic=True`` when the tree has mimic joints.

    **CRBA on mimic models.** Pinocchio 4.1's ``crba`` on a mimic model is wrong in two ways
    (``test_tree_oracles.test_pinocchio_mimic_crba``, which keeps the evidence and fails once
    Pinocchio changes):

    1. On a ``Data`` that an earlier ``crba`` has used, the primary joint's row of M comes back with
       the earlier call's coupling terms added again (a chain ``a``, ``b`` mimicking ``a``, ``c``:
       ``M[a, c]`` -0.0866 instead of -0.0472 on the second call at the same q; ``rnea``,
       ``computeJointJacobians``, ``nonLinearEffects`` before it do no harm). So every call here gets a
       fresh ``Data``.
    2. Even on a fresh ``Data``, when the body of a mimic joint (fixed joints merged) has two moving
       children or more, the primary's row of M is wrong for the independent joints of the second and
       later branches (a fork ``a``; ``b`` mimicking ``a``; ``c``, ``d`` on ``b``'s body: ``M[a, d]``
       -0.0379 where the RNEA columns ``rnea(q, 0, e_d) - g`` of the same model and MuJoCo both give
       -0.0283; the error is proportional to the multiplier). 27 of the 400 trees ``random_tree(seed,
       mimic=2)``, seeds 0 to 399, hit this, and none without such a branching mimic body.

    So :meth:`mass_matrix` is ``G^T M_full G`` with ``M_full`` from ``crba`` on the same URDF loaded
    without mimic support (every moving joint a coordinate, each call a fresh ``Data``), and
    :meth:`crba` gives Pinocchio's own mimic CRBA (fresh ``Data``) for comparison. Pinocchio's
    ``aba`` refuses mimic models ("This algorithm does not support Joint Mimic type in the model"),
    so :meth:`aba` of a mimic tree is ``solve(M, tau - nonLinearEffects)``. FK, Jacobians, ``rnea``,
    ``computeGeneralizedGravity`` and ``nonLinearEffects`` are Pinocchio's mimic algorithms, and agree
    with MuJoCo's reduced free tree to 1e-14."""

    def __init__(self, tree: Tree, urdf: str | None = None) -> None:
        import pinocchio as pin

        self.pin = pin
        self.tree = tree
        self.mimic = tree.has_mimic
        text = to_urdf(tree) if urdf is None else urdf
        self.model = pin.buildModelFromXML(text, mimic=self.mimic)
        self.data = self.model.createData()
        model = self.model
        if model.nq != tree.n or model.nv != tree.n:
            raise AssertionError(
                f"Pinocchio has nq={model.nq}, nv={model.nv} for {tree.n} independent joints"
            )
        names = list(model.names)
        ids = [names.index(name) for name in tree.independent]
        #: Pinocchio's joint ids of ``tree.independent``.
        self.joint_ids = ids
        #: ``x[q_index[k]]`` is coordinate k of the description (every joint here has nq = nv = 1).
        self.q_index = np.array([model.idx_qs[i] for i in ids], dtype=int)
        self.v_index = np.array([model.idx_vs[i] for i in ids], dtype=int)
        #: Pinocchio's joint order (depth-first), by name, universe excluded.
        self.order = names[1:]
        self.frame_ids = {
            link: model.getFrameId(link, pin.FrameType.BODY) for link in tree.link_names
        }
        missing = [k for k, v in self.frame_ids.items() if v >= model.nframes]
        if missing:
            raise AssertionError(f"Pinocchio has no BODY frame for {missing}")
        # The same URDF without mimic support, for M of a mimic tree: moving joints in tree.moving
        # order, reduced by (G, b).
        self.G, self.b = tree.coupling()
        if self.mimic:
            self.full = pin.buildModelFromXML(text)
            full_names = list(self.full.names)
            self.full_v_index = np.array(
                [self.full.idx_vs[full_names.index(j.name)] for j in tree.moving], dtype=int
            )
            self.full_q_index = np.array(
                [self.full.idx_qs[full_names.index(j.name)] for j in tree.moving], dtype=int
            )

    # -- coordinates

    def config(self, q) -> np.ndarray:
        x = np.zeros(self.model.nq)
        x[self.q_index] = np.asarray(q, dtype=float)
        return x

    def velocity(self, v) -> np.ndarray:
        x = np.zeros(self.model.nv)
        x[self.v_index] = np.asarray(v, dtype=float)
        return x

    def vector(self, tau) -> np.ndarray:
        """A generalised force or acceleration from Pinocchio's order into the description's."""
        return np.asarray(tau, dtype=float).reshape(-1)[self.v_index]

    def matrix(self, m) -> np.ndarray:
        return np.asarray(m, dtype=float)[np.ix_(self.v_index, self.v_index)]

    # -- kinematics

    def fk(self, q) -> dict[str, np.ndarray]:
        """Every link frame in the world, (4, 4) by link name."""
        pin, model, data = self.pin, self.model, self.data
        pin.framesForwardKinematics(model, data, self.config(q))
        return {k: np.array(data.oMf[f].homogeneous) for k, f in self.frame_ids.items()}

    def jacobians(self, q) -> dict[str, np.ndarray]:
        """Every link frame's Jacobian (6, n): ``[v; w]`` of the frame origin, world axes."""
        pin, model, data = self.pin, self.model, self.data
        pin.computeJointJacobians(model, data, self.config(q))
        pin.updateFramePlacements(model, data)
        out = {}
        for k, f in self.frame_ids.items():
            j = np.asarray(pin.getFrameJacobian(model, data, f, pin.LOCAL_WORLD_ALIGNED))
            out[k] = j.reshape(6, -1)[:, self.v_index]
        return out

    # -- dynamics

    def rnea(self, q, qd, qdd) -> np.ndarray:
        pin = self.pin
        tau = pin.rnea(self.model, self.data, self.config(q), self.velocity(qd), self.velocity(qdd))
        return self.vector(tau)

    @staticmethod
    def _crba(pin, model, x) -> np.ndarray:
        """``crba`` on a fresh Data, symmetrised from its upper triangle."""
        m = np.array(pin.crba(model, model.createData(), x))
        return np.triu(m) + np.triu(m, 1).T

    def crba(self, q) -> np.ndarray:
        """Pinocchio's own CRBA of this model (mimic support included), on a fresh Data."""
        return self.matrix(self._crba(self.pin, self.model, self.config(q)))

    def mass_matrix(self, q) -> np.ndarray:
        """M (n, n): :meth:`crba` without mimic joints, ``G^T M_full G`` with them (see the class
        docstring)."""
        if not self.mimic:
            return self.crba(q)
        x = np.zeros(self.full.nq)
        x[self.full_q_index] = self.G @ np.asarray(q, dtype=float) + self.b
        full = self._crba(self.pin, self.full, x)[np.ix_(self.full_v_index, self.full_v_index)]
        return self.G.T @ full @ self.G

    def gravity(self, q) -> np.ndarray:
        g = self.pin.computeGeneralizedGravity(self.model, self.data, self.config(q))
        return self.vector(g)

    def bias(self, q, qd) -> np.ndarray:
        b = self.pin.nonLinearEffects(self.model, self.data, self.config(q), self.velocity(qd))
        return self.vector(b)

    def aba(self, q, qd, tau) -> np.ndarray:
        """Pinocchio's ABA; on a mimic model (which Pinocchio 4.1's ``aba`` refuses: "This algorithm
        does not support Joint Mimic type in the model") ``solve(M, tau - bias)`` of the reduced
        system from its CRBA and ``nonLinearEffects``."""
        if self.mimic:
            tau = np.asarray(tau, dtype=float)
            return np.linalg.solve(self.mass_matrix(q), tau - self.bias(q, qd))
        qdd = self.pin.aba(
            self.model, self.data, self.config(q), self.velocity(qd), self.velocity(tau)
        )
        return self.vector(qdd)


# ----------------------------------------------------------------------------------------------------
# MuJoCo


class MujocoTree:
    """MuJoCo's model of a tree, compiled from its MJCF (``xml``: text, default ``to_mjcf(tree)``),
    with every constraint (limits, contacts, the mimic equalities) disabled: the free tree of all
    moving joints, reduced to the independent coordinates by ``(G, b)`` (the identity for a tree
    without mimic joints). ``aba`` is MuJoCo's ``mj_forward`` (``qfrc_applied = tau``) for a tree
    without mimic joints and ``solve(M, tau - bias)`` of the reduced system otherwise."""

    def __init__(self, tree: Tree, xml: str | None = None) -> None:
        import mujoco

        self.mj = mujoco
        self.tree = tree
        self.model = mujoco.MjModel.from_xml_string(to_mjcf(tree) if xml is None else xml)
        self.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
        self.data = mujoco.MjData(self.model)
        m = self.model
        moving = [j.name for j in tree.moving]
        if m.nv != len(moving) or m.nq != len(moving):
            raise AssertionError(f"MuJoCo has nq={m.nq}, nv={m.nv} for {len(moving)} moving joints")
        jids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name) for name in moving]
        #: ``qpos[qpos_index[i]]`` is moving joint i of the description (``tree.moving`` order).
        self.qpos_index = np.array([m.jnt_qposadr[j] for j in jids], dtype=int)
        self.dof_index = np.array([m.jnt_dofadr[j] for j in jids], dtype=int)
        #: MuJoCo's joint order, by name.
        self.order = [m.joint(i).name for i in range(m.njnt)]
        self.body_ids = {
            link: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, link) for link in tree.link_names
        }
        self.G, self.b = tree.coupling()
        self.mimic = tree.has_mimic

    # -- coordinates

    def _set(self, q, qd=None, qdd=None) -> None:
        d = self.data
        d.qpos[self.qpos_index] = self.G @ np.asarray(q, dtype=float) + self.b
        d.qvel[:] = 0.0
        d.qacc[:] = 0.0
        d.qfrc_applied[:] = 0.0
        if qd is not None:
            d.qvel[self.dof_index] = self.G @ np.asarray(qd, dtype=float)
        if qdd is not None:
            d.qacc[self.dof_index] = self.G @ np.asarray(qdd, dtype=float)

    def _reduce(self, tau_full) -> np.ndarray:
        return self.G.T @ np.asarray(tau_full)[self.dof_index]

    # -- kinematics

    def fk(self, q) -> dict[str, np.ndarray]:
        """Every link frame in the world from ``xpos`` and ``xquat``, (4, 4) by link name."""
        self._set(q)
        self.mj.mj_kinematics(self.model, self.data)
        out = {}
        for k, b in self.body_ids.items():
            t = np.eye(4)
            t[:3, :3] = quat_matrix(self.data.xquat[b])
            t[:3, 3] = self.data.xpos[b]
            out[k] = t
        return out

    def jacobians(self, q) -> dict[str, np.ndarray]:
        """Every link frame's Jacobian (6, n) at its origin, world axes, linear rows first."""
        mj, m, d = self.mj, self.model, self.data
        self._set(q)
        mj.mj_kinematics(m, d)
        mj.mj_comPos(m, d)
        out = {}
        for k, b in self.body_ids.items():
            jacp = np.zeros((3, m.nv))
            jacr = np.zeros((3, m.nv))
            mj.mj_jacBody(m, d, jacp, jacr, b)
            out[k] = np.vstack([jacp, jacr])[:, self.dof_index] @ self.G
        return out

    # -- dynamics

    def rnea(self, q, qd, qdd) -> np.ndarray:
        """``mj_inverse``'s ``qfrc_inverse``, reduced."""
        self._set(q, qd, qdd)
        self.mj.mj_inverse(self.model, self.data)
        return self._reduce(self.data.qfrc_inverse)

    def mass_matrix(self, q) -> np.ndarray:
        """``mj_fullM`` of ``qM``, reduced: ``G^T M_full G``."""
        mj, m, d = self.mj, self.model, self.data
        self._set(q)
        mj.mj_kinematics(m, d)
        mj.mj_comPos(m, d)
        mj.mj_crb(m, d)
        full = np.zeros((m.nv, m.nv))
        try:
            mj.mj_fullM(m, d, full)  # MuJoCo >= 3.3: mj_fullM(m, d, dst)
        except TypeError:
            mj.mj_fullM(m, full, d.qM)  # older: mj_fullM(m, dst, qM)
        full = full[np.ix_(self.dof_index, self.dof_index)]
        return self.G.T @ full @ self.G

    def bias(self, q, qd) -> np.ndarray:
        """``qfrc_bias`` (``C qd + g``), reduced."""
        self._set(q, qd)
        self.mj.mj_forward(self.model, self.data)
        return self._reduce(self.data.qfrc_bias)

    def gravity(self, q) -> np.ndarray:
        """``qfrc_bias`` at ``qd = 0``, reduced."""
        return self.bias(q, np.zeros(self.tree.n))

    def aba(self, q, qd, tau) -> np.ndarray:
        """``qacc`` of ``mj_forward`` with ``qfrc_applied = tau`` (no mimic), else the reduced solve."""
        tau = np.asarray(tau, dtype=float)
        if self.mimic:
            return np.linalg.solve(self.mass_matrix(q), tau - self.bias(q, qd))
        self._set(q, qd)
        self.data.qfrc_applied[self.dof_index] = tau
        self.mj.mj_forward(self.model, self.data)
        return np.array(self.data.qacc[self.dof_index])


def mujoco_equality_tree(tree: Tree):
    """``(model, data)``: MuJoCo's own model of a mimic tree, joint equalities active (soft), limits
    and contacts off. Not a reference at 1e-9 (see the module docstring)."""
    import mujoco

    model = mujoco.MjModel.from_xml_string(to_mjcf(tree))
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_LIMIT)
    return model, mujoco.MjData(model)
