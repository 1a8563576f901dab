"""The model description as SymPy: DH rows, joints, the tool transform and parameter paths.

What :class:`armlab.symbolic.kinematics.SymbolicChain` is built from. A DH row is a mapping or an
object with ``a``, ``alpha``, ``d``, ``theta``, ``offset`` (m and rad) and ``joint_type``; numbers are
made exact by :func:`armlab.symbolic.exact.number`. A parameter path names one value of the model to
keep symbolic: ``joint[i].a``, ``joint[i].alpha``, ``joint[i].d``, ``joint[i].theta``,
``joint[i].offset`` (i from 0) or ``tool.x``, ``tool.y``, ``tool.z``.

Conventions (see ``docs/model-format.md``): ``modified`` (Craig 2005, eq. 3.6),
``T_{i-1,i} = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(theta_i) TransZ(d_i)``; ``standard`` (Spong,
Hutchinson and Vidyasagar 2006, eq. 3.10), ``T_{i-1,i} = RotZ(theta_i) TransZ(d_i) TransX(a_i)
RotX(alpha_i)``. The joint variable is ``q_i + offset_i``, in the slot of theta (revolute, rad) or d
(prismatic, m), which holds 0 in the row.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from armlab.errors import ArgumentError, ModelError, ShapeError
from armlab.symbolic.exact import number

__all__ = [
    "CONVENTIONS",
    "DH_FIELDS",
    "JOINT_TYPES",
    "TOOL_FIELDS",
    "SymbolicJoint",
    "check_convention",
    "check_joint_type",
    "dh_transform",
    "joint_from_row",
    "parameter_symbol",
    "parse_symbols",
    "row_field",
    "tool_matrix",
]

CONVENTIONS = ("modified", "standard")
JOINT_TYPES = ("revolute", "prismatic")

# The fields of a DH row, and the entry of T_n_P that each tool path names.
DH_FIELDS = ("a", "alpha", "d", "theta", "offset")
TOOL_FIELDS = {"x": (0, 3), "y": (1, 3), "z": (2, 3)}
_PATH_RE = re.compile(r"^joint\[(\d+)\]\.(a|alpha|d|theta|offset)$|^tool\.(x|y|z)$")


def _name_of(value: Any) -> str:
    """A convention or joint type (a string or an enum, "JointType.REVOLUTE" too), lower case."""
    raw = getattr(value, "value", value)
    if not isinstance(raw, str):
        raw = getattr(value, "name", str(value))
    return str(raw).strip().lower().rsplit(".", 1)[-1]


def check_joint_type(value: Any, what: str) -> str:
    name = _name_of(value)
    name = {"r": "revolute", "p": "prismatic"}.get(name, name)
    if name not in JOINT_TYPES:
        raise ModelError(f"{what}: expected joint type 'revolute' or 'prismatic', got {value!r}")
    return name


def check_convention(value: Any) -> str:
    name = _name_of(value)
    if name not in CONVENTIONS:
        raise ModelError(
            f"convention: expected 'modified' or 'standard' (a DH table), got {value!r}; a "
            "'general' chain has no DH table to derive from"
        )
    return name


def row_field(row: Any, key: str, index: int) -> Any:
    """Field ``key`` of a DH row given as a mapping or an object; DH values default to 0."""
    keys = (key, "type") if key == "joint_type" else (key,)
    for k in keys:
        if isinstance(row, Mapping):
            if k in row:
                return row[k]
        elif hasattr(row, k):
            return getattr(row, k)
    if key == "joint_type":
        raise ModelError(f"joint[{index}]: the DH row has no joint_type")
    return 0.0


def dh_transform(convention: str, a: Any, alpha: Any, d: Any, theta: Any) -> sp.Matrix:
    """The 4 x 4 homogeneous transform ``T_{i-1,i}`` of one DH row (lengths in m, angles in rad).

    ``modified`` (Craig eq. 3.6): ``RotX(alpha) TransX(a) RotZ(theta) TransZ(d)``, with
    ``alpha = alpha_{i-1}``, ``a = a_{i-1}``.
    ``standard`` (Spong eq. 3.10): ``RotZ(theta) TransZ(d) TransX(a) RotX(alpha)``.
    """
    convention = check_convention(convention)
    ct, st = sp.cos(theta), sp.sin(theta)
    ca, sa = sp.cos(alpha), sp.sin(alpha)
    if convention == "modified":
        # Craig eq. 3.6, multiplied out.
        return sp.Matrix(
            [
                [ct, -st, 0, a],
                [st * ca, ct * ca, -sa, -sa * d],
                [st * sa, ct * sa, ca, ca * d],
                [0, 0, 0, 1],
            ]
        )
    # Spong eq. 3.10, multiplied out.
    return sp.Matrix(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0, sa, ca, d],
            [0, 0, 0, 1],
        ]
    )


@dataclass(frozen=True)
class SymbolicJoint:
    """One joint of a :class:`SymbolicChain`: its DH row as SymPy expressions and its variable.

    ``a``, ``d`` in m and ``alpha``, ``theta`` in rad as stored in the row (0 in the variable's
    slot); ``offset`` is added to ``q``: ``theta = q + offset`` (revolute), ``d = q + offset``
    (prismatic).
    """

    name: str
    joint_type: str
    q: sp.Symbol
    a: sp.Expr
    alpha: sp.Expr
    d: sp.Expr
    theta: sp.Expr
    offset: sp.Expr

    @property
    def theta_total(self) -> sp.Expr:
        """theta_i of the DH formula: ``q + offset`` for a revolute joint, else the row's theta."""
        return self.q + self.offset if self.joint_type == "revolute" else self.theta

    @property
    def d_total(self) -> sp.Expr:
        """d_i of the DH formula: ``q + offset`` for a prismatic joint, else the row's d."""
        return self.q + self.offset if self.joint_type == "prismatic" else self.d


def parameter_symbol(value: Any, path: str) -> sp.Expr:
    """A user's replacement for a parameter: a name (a real symbol) or a SymPy expression."""
    if isinstance(value, str):
        if not value.strip():
            raise ArgumentError(f"symbols[{path!r}]: the symbol name is empty")
        return sp.Symbol(value, real=True)
    if isinstance(value, sp.Basic):
        return value
    raise ArgumentError(f"symbols[{path!r}]: expected a name or a SymPy expression, got {value!r}")


def parse_symbols(symbols: Mapping[str, Any] | None, n: int) -> dict[str, sp.Expr]:
    """Check the keys of ``symbols`` (``joint[i].a`` ... ``tool.z``, i from 0), build the values."""
    out: dict[str, sp.Expr] = {}
    for path, value in (symbols or {}).items():
        match = _PATH_RE.match(path)
        if match is None:
            raise ArgumentError(
                f"symbols: unknown parameter path {path!r}; expected 'joint[i].a', "
                "'joint[i].alpha', 'joint[i].d', 'joint[i].theta', 'joint[i].offset' (i from 0) or "
                "'tool.x', 'tool.y', 'tool.z'"
            )
        if match.group(1) is not None and int(match.group(1)) >= n:
            raise ArgumentError(
                f"symbols: {path!r} names joint {match.group(1)} of a {n}-joint chain"
            )
        out[path] = parameter_symbol(value, path)
    return out


def joint_from_row(
    row: Any, index: int, name: str, replaced: Mapping[str, sp.Expr], exact: bool
) -> SymbolicJoint:
    """Joint ``index`` (from 0), named ``name``, from its DH row; the values of the parameter paths
    in ``replaced`` take the place of the row's. The joint variable's slot must hold 0."""
    joint_type = check_joint_type(row_field(row, "joint_type", index), f"joint[{index}].joint_type")
    variable = "theta" if joint_type == "revolute" else "d"
    values: dict[str, sp.Expr] = {}
    for key in DH_FIELDS:
        path = f"joint[{index}].{key}"
        raw = row_field(row, key, index)
        is_angle = key in ("alpha", "theta") or (key == "offset" and joint_type == "revolute")
        value = number(raw, "angle" if is_angle else "length", exact, path)
        if key == variable:
            if path in replaced:
                raise ArgumentError(
                    f"symbols: {path!r} is the variable of {joint_type} joint {name!r}; "
                    f"name joint[{index}].offset for a constant"
                )
            if value != 0:
                raise ModelError(
                    f"{path}: the variable of {joint_type} joint {name!r} must be 0 in the "
                    f"DH row (got {raw!r}); put a constant in offset"
                )
        values[key] = replaced.get(path, value)
    return SymbolicJoint(name, joint_type, sp.Symbol(name, real=True), **values)


def tool_matrix(tool: Any, exact: bool, replaced: Mapping[str, sp.Expr]) -> sp.Matrix:
    """T_n_P as a mutable SymPy Matrix (None is the identity), with the values of the paths
    ``tool.x``, ``tool.y``, ``tool.z`` in ``replaced`` in place; a numeric tool is checked to be a
    rigid transform and its numbers made exact if asked (rotation entries as units)."""
    out = _given_tool(tool, exact)
    for axis, (r, c) in TOOL_FIELDS.items():
        if f"tool.{axis}" in replaced:
            out[r, c] = replaced[f"tool.{axis}"]
    return out


def _given_tool(tool: Any, exact: bool) -> sp.Matrix:
    """T_n_P as given, a mutable SymPy Matrix; a numeric tool is checked to be a rigid transform."""
    if tool is None:
        return sp.eye(4)
    if isinstance(tool, sp.MatrixBase):
        if tool.shape != (4, 4):
            raise ShapeError(f"tool: expected a (4, 4) transform T_n_P, got shape {tool.shape}")
        return sp.Matrix(tool)
    arr = np.asarray(tool, dtype=np.float64)
    if arr.shape != (4, 4):
        raise ShapeError(f"tool: expected a (4, 4) transform T_n_P, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ShapeError("tool: the transform holds NaN or inf")
    rot = arr[:3, :3]
    if not np.allclose(arr[3], [0.0, 0.0, 0.0, 1.0], atol=1e-12, rtol=0.0) or not np.allclose(
        rot.T @ rot, np.eye(3), atol=1e-9, rtol=0.0
    ):
        raise ModelError("tool: T_n_P is not a rigid transform (bottom row or rotation part)")
    out = sp.eye(4)
    for r in range(3):
        for c in range(4):
            kind = "unit" if c < 3 else "length"
            out[r, c] = number(arr[r, c], kind, exact, f"tool[{r}, {c}]")
    return out
