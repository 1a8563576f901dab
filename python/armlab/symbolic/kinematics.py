"""Symbolic forward kinematics and geometric Jacobians of serial DH chains (SymPy).

This module derives, from the model description alone, the closed-form expressions that the Rust
core evaluates numerically: the pose of every link frame, the pose of the tool point P and the
geometric Jacobian. It never imports ``armlab._core``, so it is an independent check on the core.

Conventions (see ``docs/model-format.md`` and ``DESIGN.md``):

- ``modified`` (Craig 2005, eq. 3.6), row i holds ``alpha_{i-1}`` and ``a_{i-1}``::

      T_{i-1,i} = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(theta_i) TransZ(d_i)

  joint i moves about / along ``z_i`` through the origin ``o_i`` of frame i.
- ``standard`` (Spong, Hutchinson and Vidyasagar 2006, eq. 3.10; Corke)::

      T_{i-1,i} = RotZ(theta_i) TransZ(d_i) TransX(a_i) RotX(alpha_i)

  joint i moves about / along ``z_{i-1}`` through ``o_{i-1}``.
- The joint variable is ``q_i + offset_i``: it is ``theta_i`` for a revolute joint (rad) and ``d_i``
  for a prismatic joint (m). The DH row holds 0 in that slot.
- The tool point P is fixed in the last link frame: ``T_0_P = T_0_n @ T_n_P``.
- The geometric Jacobian is linear rows first, ``[v; w] = J qd`` with ``v`` the velocity of P:
  a revolute column is ``[z_i x (p_P - p_i); z_i]``, a prismatic column ``[z_i; 0]`` (Craig eq.
  5.64, Spong eq. 4.52), in base axes. The tool-frame (body) Jacobian is ``blockdiag(R^T, R^T) J``
  with ``R = R_0_P``.

Example::

    from armlab.symbolic import SymbolicChain
    chain = SymbolicChain.from_robot(robot, symbols={"joint[2].a": "l3", "tool.x": "l5"})
    T = chain.tool_transform()              # 4 x 4 sympy Matrix in q and l3, l5
    fk = chain.lambdify(T, parameters={"l3": 0.5, "l5": 0.3})
    fk([0.2, 0.5, -0.8, 1.2])               # (4, 4) ndarray
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import sympy as sp

from armlab.errors import ArgumentError, ModelError, ShapeError
from armlab.symbolic import codegen
from armlab.symbolic.dh import (
    CONVENTIONS,
    DH_FIELDS,
    JOINT_TYPES,
    SymbolicJoint,
    check_convention,
    dh_transform,
    joint_from_row,
    parse_symbols,
    tool_matrix,
)

__all__ = ["SymbolicChain", "SymbolicJoint", "dh_transform", "CONVENTIONS", "JOINT_TYPES"]


class SymbolicChain:
    """A serial DH chain as SymPy expressions: link poses, tool pose and geometric Jacobians.

    Build one with :meth:`from_dh` (a plain DH table) or :meth:`from_robot` (an ``armlab.Robot``).
    The results are cached; with ``simplify=True`` (the default) every entry is passed through
    ``sympy.trigsimp`` (seconds for six joints); ``simplify=False`` keeps the raw products.

    Attributes:
        n: number of joints.
        convention: ``"modified"`` or ``"standard"``.
        joints: the :class:`SymbolicJoint` rows, base to tip.
        q: the joint variables, a tuple of n real symbols named after the joints (m or rad).
        tool: ``T_n_P``, 4 x 4 SymPy Matrix.
        parameters: the parameters replaced by symbols, ``{"joint[2].a": l3, ...}``.
    """

    def __init__(
        self,
        joints: Sequence[SymbolicJoint],
        convention: str,
        tool: sp.Matrix,
        *,
        parameters: Mapping[str, sp.Expr] | None = None,
        simplify: bool = True,
    ) -> None:
        self.convention = check_convention(convention)
        self.joints = tuple(joints)
        self.n = len(self.joints)
        if self.n == 0:
            raise ModelError("a chain needs at least one joint")
        self.q = tuple(j.q for j in self.joints)
        if len(set(self.q)) != self.n:
            raise ModelError(f"joint variables must be distinct, got {[str(s) for s in self.q]}")
        self.tool = sp.ImmutableMatrix(tool)
        if self.tool.shape != (4, 4):
            raise ShapeError(
                f"tool: expected a (4, 4) transform T_n_P, got shape {self.tool.shape}"
            )
        self.parameters = dict(parameters or {})
        clash = {str(s) for s in self._model_symbols()} & {str(s) for s in self.q}
        if clash:
            raise ModelError(
                f"the parameter symbols {sorted(clash)} have the names of joint variables"
            )
        self.simplify = simplify
        self._cache: dict[Any, Any] = {}

    # -- construction ------------------------------------------------------------------------------

    @classmethod
    def from_dh(
        cls,
        rows: Sequence[Any],
        convention: str,
        tool: Any = None,
        *,
        joint_names: Sequence[str] | None = None,
        symbols: Mapping[str, Any] | None = None,
        exact: bool = True,
        simplify: bool = True,
    ) -> SymbolicChain:
        """A chain from a DH table.

        Args:
            rows: one per joint, base to tip: mappings or objects with ``a``, ``alpha``, ``d``,
                ``theta``, ``offset`` (numbers or SymPy expressions; m and rad; missing ones are 0)
                and ``joint_type`` (``"revolute"`` or ``"prismatic"``; the key ``type`` also works).
                In the modified convention row i holds ``alpha_{i-1}``, ``a_{i-1}``. The joint
                variable's slot (theta of a revolute, d of a prismatic joint) must be 0: put
                constants in ``offset``.
            convention: ``"modified"`` or ``"standard"``.
            tool: ``T_n_P``, a (4, 4) array or SymPy Matrix; None is the identity.
            joint_names: the joint variables' names (default ``q1 .. qn``), each a real symbol.
            symbols: parameters to keep symbolic, by path: ``{"joint[2].a": "l3", "joint[3].d":
                "d4", "tool.x": "l5", "tool.z": "d5"}`` (joint index from 0, as in model-file key
                paths). A value is a symbol name (a real symbol) or any SymPy expression.
            exact: make numbers exact: lengths become the rational they print as (0.3 -> 3/10),
                angles within 1e-12 of k pi / n (n <= 360) become exactly that (-1.5707963... ->
                -pi/2), tool rotation entries 0, +-1, +-1/2, +-sqrt(2)/2, +-sqrt(3)/2 exactly; other
                values stay floats. With ``exact=False`` every number stays a float.
            simplify: pass results through ``trigsimp``.
        """
        convention = check_convention(convention)
        n = len(rows)
        if joint_names is None:
            joint_names = [f"q{i + 1}" for i in range(n)]
        joint_names = [str(s) for s in joint_names]
        if len(joint_names) != n:
            raise ModelError(f"joint_names: expected {n} names, got {len(joint_names)}")
        if len(set(joint_names)) != n:
            raise ModelError(f"joint_names: names must be distinct, got {joint_names}")
        replaced = parse_symbols(symbols, n)
        joints = [
            joint_from_row(row, i, name, replaced, exact)
            for i, (row, name) in enumerate(zip(rows, joint_names, strict=True))
        ]
        t_n_p = tool_matrix(tool, exact, replaced)
        return cls(joints, convention, t_n_p, parameters=replaced, simplify=simplify)

    @classmethod
    def from_robot(
        cls,
        robot: Any,
        *,
        symbols: Mapping[str, Any] | None = None,
        exact: bool = True,
        simplify: bool = True,
    ) -> SymbolicChain:
        """A chain from an ``armlab.Robot``: reads ``robot.dh``, ``robot.convention``,
        ``robot.tool`` ((4, 4) T_n_P) and ``robot.joint_names``. The base pose is not included:
        results are in frame 0, like ``robot.fk``. ``symbols``, ``exact``, ``simplify`` as in
        :meth:`from_dh`."""
        if getattr(robot, "dh", None) is None:
            raise ModelError(
                f"convention: {getattr(robot, 'convention', None)!r} robot has no DH table to "
                "derive from"
            )
        return cls.from_dh(
            tuple(robot.dh),
            robot.convention,
            getattr(robot, "tool", None),
            joint_names=tuple(robot.joint_names),
            symbols=symbols,
            exact=exact,
            simplify=simplify,
        )

    # -- properties --------------------------------------------------------------------------------

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @property
    def joint_types(self) -> tuple[str, ...]:
        return tuple(j.joint_type for j in self.joints)

    @property
    def parents(self) -> tuple[int, ...]:
        """Each joint's parent joint (-1: the base): ``i - 1`` in a chain."""
        return tuple(range(-1, self.n - 1))

    @property
    def joint_values(self) -> tuple[sp.Symbol, ...]:
        """Each joint's value in the coordinates: the joint variables themselves in a chain."""
        return self.q

    @property
    def free_parameters(self) -> set[sp.Symbol]:
        """Every symbol of the model other than the joint variables (the symbolic lengths, ...)."""
        return self._model_symbols() - set(self.q)

    def _model_symbols(self) -> set[sp.Symbol]:
        """The free symbols of the tool transform and of every DH value."""
        free: set[sp.Symbol] = set(self.tool.free_symbols)
        for j in self.joints:
            for key in DH_FIELDS:
                free |= getattr(j, key).free_symbols
        return free

    def __repr__(self) -> str:
        types = self.repr_types()
        params = ", ".join(f"{k}={v}" for k, v in self.parameters.items())
        return (
            f"SymbolicChain({types}, {self.convention}, q=({', '.join(self.joint_names)})"
            + (f", {params}" if params else "")
            + ")"
        )

    # -- kinematics --------------------------------------------------------------------------------

    def _simp(self, m: sp.MatrixBase) -> sp.ImmutableMatrix:
        return sp.ImmutableMatrix(m.applyfunc(sp.trigsimp) if self.simplify else m)

    def joint_transforms(self) -> list[sp.ImmutableMatrix]:
        """``T_{i-1,i}`` for i = 1..n: n SymPy 4 x 4 matrices (m)."""
        if "joint" not in self._cache:
            self._cache["joint"] = [
                sp.ImmutableMatrix(
                    dh_transform(self.convention, j.a, j.alpha, j.d_total, j.theta_total)
                )
                for j in self.joints
            ]
        return list(self._cache["joint"])

    def link_transforms(self) -> list[sp.ImmutableMatrix]:
        """``T_0_i`` for i = 0..n: n + 1 SymPy 4 x 4 matrices, the first one the identity (m)."""
        if "link" not in self._cache:
            # T_0_i = T_0_{i-1} T_{i-1,i}, simplified at every step so expressions stay small.
            poses = [sp.ImmutableMatrix(sp.eye(4))]
            for a in self.joint_transforms():
                poses.append(self._simp(poses[-1] * a))
            self._cache["link"] = poses
        return list(self._cache["link"])

    def tool_transform(self) -> sp.ImmutableMatrix:
        """``T_0_P = T_0_n T_n_P``: the pose of the tool point in frame 0, SymPy 4 x 4 (m)."""
        if "tool" not in self._cache:
            self._cache["tool"] = self._simp(self.link_transforms()[-1] * self.tool)
        return self._cache["tool"]

    def joint_axes(self) -> list[tuple[sp.ImmutableMatrix, sp.ImmutableMatrix]]:
        """``(z_i, p_i)`` per joint in base axes: the unit axis of joint i and a point on it (m).

        Modified DH: the z axis and origin of frame i; standard DH: those of frame i-1.
        """
        poses = self.link_transforms()
        first = 1 if self.convention == "modified" else 0
        return [(poses[first + i][:3, 2], poses[first + i][:3, 3]) for i in range(self.n)]

    def jacobian(self, frame: str = "base") -> sp.ImmutableMatrix:
        """The geometric Jacobian of the tool point P, 6 x n, linear rows first: ``[v; w] = J qd``.

        ``v`` (m/s) is the velocity of P and ``w`` (rad/s) the angular velocity, per unit joint rate
        (rad/s or m/s). ``frame="base"``: both in frame 0 axes (Corke's ``jacob0``);
        ``frame="tool"``: both in tool axes, ``blockdiag(R^T, R^T) J_base`` with ``R = R_0_P``.
        """
        if frame not in ("base", "tool"):
            raise ArgumentError(f"frame: expected 'base' or 'tool', got {frame!r}")
        key = ("jacobian", frame)
        if key in self._cache:
            return self._cache[key]
        if frame == "base":
            p_tool = self.tool_transform()[:3, 3]
            columns = []
            for joint, (z, p) in zip(self.joints, self.joint_axes(), strict=True):
                if joint.joint_type == "revolute":
                    # Revolute: v = z_i x (p_P - p_i), w = z_i.
                    columns.append(sp.Matrix.vstack(z.cross(p_tool - p), z))
                else:
                    # Prismatic: v = z_i, w = 0.
                    columns.append(sp.Matrix.vstack(z, sp.zeros(3, 1)))
            jac = self._simp(sp.Matrix.hstack(*columns))
        else:
            # Body axes: rotate both halves by R_0_P^T.
            rt = self.tool_transform()[:3, :3].T
            base = self.jacobian("base")
            jac = self._simp(sp.Matrix.vstack(rt * base[:3, :], rt * base[3:, :]))
        self._cache[key] = jac
        return jac

    # -- output ------------------------------------------------------------------------------------

    def _resolve(self, expr: Any) -> sp.MatrixBase:
        """An expression given as a Matrix, a scalar, or one of the names below."""
        named: dict[str, Callable[[], sp.MatrixBase]] = {
            "tool_transform": self.tool_transform,
            "fk": self.tool_transform,
            "jacobian": self.jacobian,
            "jacobian_tool": lambda: self.jacobian("tool"),
        }
        return codegen.resolve(expr, named, sorted(named))

    def _taken(self, m: sp.MatrixBase) -> set[sp.Symbol]:
        """The symbols that new symbols for ``m`` must not be named as: its own and the model's."""
        return set(m.free_symbols) | set(self.q) | self.free_parameters

    def cse(
        self, expr: Any, *, prefix: str = "x", start: int = 0
    ) -> tuple[list[tuple[sp.Symbol, sp.Expr]], sp.ImmutableMatrix]:
        """Common subexpressions of ``expr`` (a Matrix or a name as in :meth:`lambdify`).

        Returns ``(replacements, reduced)``: a list of ``(symbol, expression)`` to evaluate in
        order, and the matrix in those symbols. Symbols are ``prefix<start>, prefix<start + 1>,
        ...``, avoiding the model's names.
        """
        m = self._resolve(expr)
        return codegen.cse_matrix(m, self._taken(m), prefix, start)

    def to_latex(self, expr: Any = None, *, name: str | None = None, cse: bool = False) -> str:
        """LaTeX of ``expr`` (a Matrix or a name as in :meth:`cse`), as ``name = ...`` if named.

        With ``cse=True`` the matrix is written in ``\\sigma_k`` and each ``\\sigma_k = ...``
        follows on its own line (``\\\\``-separated, for an ``aligned`` environment). With no
        ``expr``: the whole derivation (each ``T_{i-1,i}``, ``T_{0P}``, ``J``) as one ``aligned``
        block.
        """
        if expr is None:
            return self._latex_derivation()
        m = self._resolve(expr)
        if not cse:
            return codegen.latex_equation(m, name)
        return codegen.latex_with_cse(m, self._taken(m), name)

    def _latex_derivation(self) -> str:
        """Each ``T_{i-1,i}``, ``T_{nP}``, ``T_{0P}`` and ``J`` in one ``aligned`` block."""
        parts = [
            self.to_latex(a, name=f"T_{{{i}{i + 1}}}")
            for i, a in enumerate(self.joint_transforms())
        ]
        parts.append(self.to_latex(self.tool, name=f"T_{{{self.n}P}}"))
        parts.append(self.to_latex(self.tool_transform(), name="T_{0P}"))
        parts.append(self.to_latex(self.jacobian(), name="J"))
        body = " \\\\\n".join(p.replace(" = ", " &= ", 1) for p in parts)
        return "\\begin{aligned}\n" + body + "\n\\end{aligned}"

    def to_markdown(self, expr: Any = None, *, name: str | None = None, cse: bool = False) -> str:
        """Markdown with ``$$ ... $$`` display math of ``expr`` (as :meth:`to_latex`).

        With no ``expr``: a page with the DH table, each ``T_{i-1,i}``, ``T_{0P}``, the Jacobians.
        """
        if expr is None:
            return self._markdown_page()
        m = self._resolve(expr)
        if not cse:
            return codegen.display_math(self.to_latex(m, name=name))
        replacements, reduced = self.cse(m, prefix="sigma", start=1)
        out = codegen.display_math(codegen.latex_equation(reduced, name))
        if replacements:
            out += "\nwhere\n\n" + "".join(
                codegen.display_math(codegen.latex_equation(e, sp.latex(s)))
                for s, e in replacements
            )
        return out

    def _markdown_page(self) -> str:
        """The DH table, each ``T_{i-1,i}``, ``T_{nP}``, ``T_{0P}`` and the Jacobians, in Markdown."""
        formula = {
            "modified": "T_{i-1,i} = R_x(\\alpha_{i-1}) D_x(a_{i-1}) R_z(\\theta_i) D_z(d_i)",
            "standard": "T_{i-1,i} = R_z(\\theta_i) D_z(d_i) D_x(a_i) R_x(\\alpha_i)",
        }[self.convention]
        lines = [
            f"# Kinematics of {self.repr_types()} ({self.convention} DH)",
            "",
            f"${formula}$; joint variables ${', '.join(sp.latex(s) for s in self.q)}$.",
            "",
            "| i | joint | type | a | alpha | d | theta |",
            "|---|---|---|---|---|---|---|",
        ]
        for i, j in enumerate(self.joints):
            cells = [sp.latex(x) for x in (j.a, j.alpha, j.d_total, j.theta_total)]
            lines.append(
                f"| {i + 1} | {j.name} | {j.joint_type} | "
                + " | ".join(f"${c}$" for c in cells)
                + " |"
            )
        lines.append("")
        for i, a in enumerate(self.joint_transforms()):
            lines.append(self.to_markdown(a, name=f"T_{{{i}{i + 1}}}"))
        lines.append(self.to_markdown(self.tool, name=f"T_{{{self.n}P}}"))
        lines.append(self.to_markdown(self.tool_transform(), name="T_{0P}"))
        lines.append("Geometric Jacobian of P, base axes, linear rows first:\n")
        lines.append(self.to_markdown(self.jacobian("base"), name="J"))
        lines.append("In tool axes:\n")
        lines.append(self.to_markdown(self.jacobian("tool"), name="J_P"))
        return "\n".join(lines)

    def repr_types(self) -> str:
        """The joint types as letters, base to tip (``"PRRR"``)."""
        return "".join(t[0].upper() for t in self.joint_types)

    def to_python(self, expr: Any, *, name: str = "f", cse: bool = True) -> str:
        """Source of a standalone Python function ``name(q, *, <parameters>)`` evaluating ``expr``.

        ``expr`` is a Matrix in the joint variables (or a name as in :meth:`cse`). The function
        needs only numpy. ``q`` has shape ``(n,)`` or ``(N, n)``; the result has shape
        ``expr.shape`` or ``(N,) + expr.shape``, float64. Free parameters (symbolic lengths) become
        keyword-only arguments named after their symbols, which must then be Python identifiers.
        """
        codegen.check_function_name(name)
        return codegen.q_function_source(name, self._resolve(expr), self.q, cse=cse)

    def lambdify(
        self, expr: Any, *, parameters: Mapping[str | sp.Symbol, float] | None = None
    ) -> Callable[[Any], np.ndarray]:
        """A numpy function of q evaluating ``expr`` (a Matrix, or ``"fk"``, ``"jacobian"``,
        ``"jacobian_tool"``): ``f(q)`` with q of shape ``(n,)`` (m, rad) gives ``expr.shape``, q of
        shape ``(N, n)`` gives ``(N,) + expr.shape``, float64.

        ``parameters`` binds every free parameter symbol (by name or symbol) to a value (m, rad).
        """
        m = codegen.bind_parameters(
            self._resolve(expr),
            parameters,
            variables=self.q,
            known=self.free_parameters,
            what="chain",
        )
        source = codegen.q_function_source("f", m, self.q)
        raw = codegen.function_from_source(source, "f", "<armlab.symbolic>")
        doc = f"Evaluate a {m.shape} expression of {self!r} at q."
        return codegen.checked_q_function(raw, self.n, doc)

    def fk_function(self, **parameters: float) -> Callable[[Any], np.ndarray]:
        """``lambdify(tool_transform())``: q (n,) or (N, n) -> T_0_P (4, 4) or (N, 4, 4)."""
        return self.lambdify(self.tool_transform(), parameters=parameters)

    def jacobian_function(self, frame: str = "base", **parameters: float) -> Callable:
        """``lambdify(jacobian(frame))``: q (n,) or (N, n) -> J (6, n) or (N, 6, n)."""
        return self.lambdify(self.jacobian(frame), parameters=parameters)
