"""Link geometry: mass, centre of mass and inertia from geometric primitives and a material.

A link is described by one or more :class:`Shape` objects: a primitive (cylinder, tube, box, hollow
box, sphere) of known dimensions, placed in the link frame by a pose, made of a material of known
density. :func:`mass_properties` gives the mass properties of one shape in closed form,
:func:`combine` adds several with the parallel-axis theorem, and :func:`link_mass_properties` does
both for the inertial shapes of one link. :func:`shape_mesh` gives a closed triangle mesh of a shape
for drawing and for URDF/MJCF export.

Every primitive is centred on its own origin with its long axis along its local z axis:

============  ==========================================  ==========================================
kind          dims (SI, metres)                            solid
============  ==========================================  ==========================================
cylinder      ``radius``, ``length``                       solid circular cylinder
tube          ``outer_radius``, ``inner_radius``,          hollow circular cylinder (open bore)
              ``length``
box           ``size = (x, y, z)``                         solid cuboid
hollow_box    ``size = (x, y, z)``, ``wall``               rectangular hollow section: four walls of
                                                           thickness ``wall`` parallel to z, open at
                                                           both z ends
sphere        ``radius``                                   solid sphere
============  ==========================================  ==========================================

Units are SI throughout: metres, kilograms, kg/m^3, kg m^2. Inertia tensors are about the centre of
mass, expressed in the axes of the frame they are given in (the link frame for
:class:`MassProperties` returned here).

Example (a 6061 aluminium tube, 250 mm outside and 200 mm inside diameter, 1 m long)::

    >>> from armlab.model.design import shape_from_spec, mass_properties
    >>> s = shape_from_spec({"kind": "tube", "outer_diameter": 0.25, "inner_diameter": 0.2,
    ...                      "length": 1.0, "xyz": [0, 0, -0.5], "material": "aluminium_6061"},
    ...                     where="example")
    >>> round(mass_properties(s).mass, 3)   # 2700 * pi * (0.125^2 - 0.1^2) * 1.0
    47.713
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from armlab.errors import ArgumentError, ModelError, ParseError, ShapeError, did_you_mean

__all__ = [
    "MATERIALS",
    "KINDS",
    "MassProperties",
    "Shape",
    "shape_from_spec",
    "rpy_to_matrix",
    "matrix_to_rpy",
    "mass_properties",
    "combine",
    "link_mass_properties",
    "shape_mesh",
]

#: Densities of the bundled materials, kg/m^3 (typical handbook values, e.g. ASM Handbook vol. 2 for
#: 6061 aluminium, MatWeb for the polymers and a typical carbon-fibre/epoxy laminate).
MATERIALS: dict[str, float] = {
    "aluminium_6061": 2700.0,
    "steel": 7850.0,
    "stainless_304": 8000.0,
    "abs": 1040.0,
    "pla": 1240.0,
    "carbon_fibre": 1600.0,
}

#: Canonical dimension keys of each shape kind (SI). ``size`` is a tuple of 3 floats.
KINDS: dict[str, tuple[str, ...]] = {
    "cylinder": ("radius", "length"),
    "tube": ("outer_radius", "inner_radius", "length"),
    "box": ("size",),
    "hollow_box": ("size", "wall"),
    "sphere": ("radius",),
}

# Keys a spec may use for a dimension, and the canonical radius key a diameter key maps to.
_DIAMETERS = {
    "diameter": "radius",
    "outer_diameter": "outer_radius",
    "inner_diameter": "inner_radius",
}
_SPEC_DIM_KEYS: dict[str, tuple[str, ...]] = {
    "cylinder": ("radius", "diameter", "length"),
    "tube": ("outer_radius", "outer_diameter", "inner_radius", "inner_diameter", "length"),
    "box": ("size",),
    "hollow_box": ("size", "wall"),
    "sphere": ("radius", "diameter"),
}
_COMMON_KEYS = ("kind", "xyz", "rpy", "material", "density", "inertial")

# Tolerance on R^T R = I for a pose given as a matrix.
_ORTHO_TOL = 1e-9


# --------------------------------------------------------------------------------------------------
# Value types
# --------------------------------------------------------------------------------------------------


def _frozen_array(value: Any, shape: tuple[int, ...], what: str) -> np.ndarray:
    """Copy ``value`` into a read-only float64 array of ``shape``; ShapeError if it does not fit."""
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{what}: expected a float array of shape {shape}, got {value!r}") from exc
    if arr.shape != shape:
        raise ShapeError(f"{what}: expected shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ShapeError(f"{what}: expected finite values, got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


def _hash_array(arr: np.ndarray) -> bytes:
    # Adding 0.0 maps -0.0 to 0.0, so arrays that compare equal hash equal.
    return (arr + 0.0).tobytes()


@dataclass(frozen=True)
class MassProperties:
    """Mass properties of a rigid body.

    Attributes:
        mass: kg, > 0.
        com: (3,) m, centre of mass in the frame the body is described in (the link frame).
        inertia: (3, 3) kg m^2, inertia tensor about the centre of mass, in the axes of that frame.

    The arrays are read-only copies. Two values are equal when every number is equal.
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", float(self.mass))
        object.__setattr__(self, "com", _frozen_array(self.com, (3,), "MassProperties.com"))
        object.__setattr__(
            self, "inertia", _frozen_array(self.inertia, (3, 3), "MassProperties.inertia")
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MassProperties):
            return NotImplemented
        return (
            self.mass == other.mass
            and np.array_equal(self.com, other.com)
            and np.array_equal(self.inertia, other.inertia)
        )

    def __hash__(self) -> int:
        return hash((self.mass + 0.0, _hash_array(self.com), _hash_array(self.inertia)))


@dataclass(frozen=True)
class Shape:
    """A geometric primitive placed in a link frame, with its material.

    Attributes:
        kind: one of ``cylinder``, ``tube``, ``box``, ``hollow_box``, ``sphere``.
        dims: the dimensions in metres under their canonical keys (see :data:`KINDS`): ``radius``,
            ``length``, ``outer_radius``, ``inner_radius``, ``size`` (a tuple of 3 floats: x, y, z),
            ``wall``.
        pose: (4, 4) pose of the shape's own frame in the link frame, ``p_link = pose @ p_shape``.
        density: kg/m^3, or None for a bundled ``material`` (then filled in from
            :data:`MATERIALS`) or for a shape with ``inertial=False`` and no material.
        material: material name, or None when the density is given directly.
        inertial: False for a shape that is drawn and exported but adds no mass.

    The pose is stored as the rigid transform rebuilt from its translation and roll-pitch-yaw angles
    (:attr:`xyz`, :attr:`rpy`, ``R = Rz(yaw) Ry(pitch) Rx(roll)``), so that :meth:`to_spec` and
    :func:`shape_from_spec` reproduce a shape exactly. A pose whose rotation part is not orthonormal
    to 1e-9 is rejected. Constructing a Shape validates it and raises
    :class:`~armlab.errors.ModelError` (bad kind, dimensions, density) or
    :class:`~armlab.errors.ShapeError` (pose not a (4, 4) rigid transform).
    """

    kind: str
    dims: dict[str, Any]
    pose: np.ndarray
    density: float | None = None
    material: str | None = None
    inertial: bool = True

    def __post_init__(self) -> None:
        where = "Shape"
        if self.kind not in KINDS:
            raise ModelError(
                f"{where}.kind: expected one of {sorted(KINDS)}, got {self.kind!r}"
                + did_you_mean(str(self.kind), KINDS)
            )
        dims = _canonical_dims(self.kind, self.dims, where)
        _check_dim_relations(self.kind, dims, where, names=None)
        object.__setattr__(self, "dims", dims)

        pose = _frozen_array(self.pose, (4, 4), f"{where}.pose")
        if not np.array_equal(pose[3], [0.0, 0.0, 0.0, 1.0]):
            raise ShapeError(
                f"{where}.pose: expected last row [0, 0, 0, 1], got {pose[3].tolist()}"
            )
        rot = pose[:3, :3]
        err = float(np.max(np.abs(rot.T @ rot - np.eye(3))))
        if err > _ORTHO_TOL or np.linalg.det(rot) <= 0.0:
            raise ShapeError(
                f"{where}.pose: expected a rotation (orthonormal to {_ORTHO_TOL:g}, det +1), got "
                f"max |R^T R - I| = {err:.3g}, det = {np.linalg.det(rot):.6g}"
            )
        rpy = getattr(self, "_rpy", None)
        if rpy is None:
            rpy = _frozen_array(matrix_to_rpy(rot), (3,), f"{where}.rpy")
        canonical = _pose(pose[:3, 3], rpy)
        drift = float(np.max(np.abs(canonical - pose)))
        if drift > 1e3 * _ORTHO_TOL:  # cannot happen for a valid rotation; guards matrix_to_rpy
            raise ShapeError(
                f"{where}.pose: its roll-pitch-yaw angles rebuild it only to {drift:.3g}"
            )
        object.__setattr__(self, "_rpy", rpy)
        object.__setattr__(self, "pose", canonical)

        if self.material is not None and not isinstance(self.material, str):
            raise ModelError(f"{where}.material: expected a string, got {self.material!r}")
        density = self.density
        if density is None and self.material is not None:
            if self.material not in MATERIALS:
                raise ModelError(
                    f"{where}.material: unknown material {self.material!r} (give density for a "
                    f"material that is not bundled)" + did_you_mean(self.material, MATERIALS)
                )
            density = MATERIALS[self.material]
        if density is not None:
            if not _is_number(density) or not math.isfinite(density) or density <= 0.0:
                raise ModelError(
                    f"{where}.density: expected a positive finite number (kg/m^3), got {density!r}"
                )
            density = float(density)
        object.__setattr__(self, "density", density)
        if not isinstance(self.inertial, bool):
            raise ModelError(f"{where}.inertial: expected true or false, got {self.inertial!r}")
        if self.inertial and density is None:
            raise ModelError(f"{where}: an inertial shape needs a material or a density")

    @property
    def xyz(self) -> np.ndarray:
        """(3,) m: origin of the shape in the link frame (a copy)."""
        return self.pose[:3, 3].copy()

    @property
    def rpy(self) -> np.ndarray:
        """(3,) rad: roll, pitch, yaw of the shape in the link frame, ``R = Rz Ry Rx`` (a copy)."""
        return np.array(self._rpy)  # type: ignore[attr-defined]

    def to_spec(self) -> dict[str, Any]:
        """The model-file table of this shape, in SI keys.

        Returns a dict with ``kind``, the canonical dimension keys (``size`` as a list of 3 floats),
        ``xyz`` and ``rpy`` (lists of 3 floats, m and rad), ``material`` if the shape has one, else
        ``density`` (if any), and ``inertial = False`` only for a non-inertial shape.
        ``shape_from_spec(shape.to_spec(), where=..., materials=...)`` returns a shape equal to this
        one (pass the same extra materials if the material is not bundled).
        """
        spec: dict[str, Any] = {"kind": self.kind}
        for key in KINDS[self.kind]:
            value = self.dims[key]
            spec[key] = list(value) if key == "size" else value
        spec["xyz"] = [float(v) for v in self.pose[:3, 3]]
        spec["rpy"] = [float(v) for v in self._rpy]  # type: ignore[attr-defined]
        if self.material is not None:
            spec["material"] = self.material
        elif self.density is not None:
            spec["density"] = self.density
        if not self.inertial:
            spec["inertial"] = False
        return spec

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Shape):
            return NotImplemented
        return (
            self.kind == other.kind
            and self.dims == other.dims
            and np.array_equal(self.pose, other.pose)
            and self.density == other.density
            and self.material == other.material
            and self.inertial == other.inertial
        )

    def __hash__(self) -> int:
        dims = tuple(sorted(self.dims.items()))
        return hash(
            (self.kind, dims, _hash_array(self.pose), self.density, self.material, self.inertial)
        )


# --------------------------------------------------------------------------------------------------
# Validation helpers
# --------------------------------------------------------------------------------------------------


def _at(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


def _is_number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _describe(value: Any) -> str:
    return f"{value!r} ({type(value).__name__})"


def _number(value: Any, path: str, unit: str, *, positive: bool) -> float:
    """A finite float from ``value``; ParseError if not a finite number, ModelError if <= 0."""
    if not _is_number(value):
        raise ParseError(f"{path}: expected a number ({unit}), got {_describe(value)}")
    out = float(value)
    if not math.isfinite(out):
        raise ParseError(f"{path}: expected a finite number ({unit}), got {out}")
    if positive and out <= 0.0:
        raise ModelError(f"{path}: expected a positive number ({unit}), got {out}")
    return out


def _triple(value: Any, path: str, unit: str, *, positive: bool) -> tuple[float, float, float]:
    """Three finite floats from a list/tuple/array ``value``."""
    if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__len__"):
        raise ParseError(f"{path}: expected a list of 3 numbers ({unit}), got {_describe(value)}")
    items = list(value)
    if len(items) != 3:
        raise ParseError(
            f"{path}: expected a list of 3 numbers ({unit}), got {len(items)} values: {items!r}"
        )
    out = tuple(_number(v, f"{path}[{i}]", unit, positive=positive) for i, v in enumerate(items))
    return out  # type: ignore[return-value]


def _canonical_dims(kind: str, dims: Mapping[str, Any], where: str) -> dict[str, Any]:
    """Check a Shape's dims dict (canonical keys only) and return a clean copy of floats."""
    if not isinstance(dims, Mapping):
        raise ModelError(f"{where}.dims: expected a mapping, got {_describe(dims)}")
    expected = KINDS[kind]
    extra = sorted(set(dims) - set(expected))
    missing = [k for k in expected if k not in dims]
    if extra or missing:
        raise ModelError(
            f"{where}.dims: kind {kind!r} expects keys {list(expected)}, got {sorted(dims)}"
        )
    out: dict[str, Any] = {}
    try:
        for key in expected:
            if key == "size":
                out[key] = _triple(dims[key], _at(where, key), "m", positive=True)
            else:
                out[key] = _number(dims[key], _at(where, key), "m", positive=True)
    except ParseError as exc:
        raise ModelError(str(exc)) from None
    return out


def _check_dim_relations(
    kind: str, dims: Mapping[str, Any], where: str, names: Mapping[str, str] | None
) -> None:
    """ModelError if a tube's bore is not inside its outside, or a hollow box's wall is too thick.

    ``names`` maps canonical keys to the keys the user wrote (``inner_diameter``, ...).
    """
    names = names or {}
    if kind == "tube":
        r_out, r_in = dims["outer_radius"], dims["inner_radius"]
        if r_in >= r_out:
            n_out = names.get("outer_radius", "outer_radius")
            n_in = names.get("inner_radius", "inner_radius")
            f_out = 2.0 if n_out.endswith("diameter") else 1.0
            f_in = 2.0 if n_in.endswith("diameter") else 1.0
            raise ModelError(
                f"{_at(where, n_in)}: expected less than {n_out} = {f_out * r_out} m, got "
                f"{f_in * r_in} m (a tube's bore must be smaller than its outside)"
            )
    elif kind == "hollow_box":
        sx, sy, _ = dims["size"]
        wall = dims["wall"]
        if 2.0 * wall >= min(sx, sy):
            raise ModelError(
                f"{_at(where, 'wall')}: wall too thick: expected less than half the smaller "
                f"section side, min(size[0], size[1]) / 2 = {min(sx, sy) / 2.0} m, got {wall} m "
                "(use kind = 'box' for a solid section)"
            )


# --------------------------------------------------------------------------------------------------
# Parsing
# --------------------------------------------------------------------------------------------------


def shape_from_spec(
    spec: Mapping[str, Any],
    *,
    where: str,
    materials: Mapping[str, float] | None = None,
) -> Shape:
    """Build a :class:`Shape` from its model-file table, validating every key.

    Args:
        spec: the TOML table of one shape, with SI keys (the loader has already converted unit
            suffixes: ``_mm`` to metres, ``_deg`` to radians). Keys: ``kind``; the dimensions of
            that kind, where ``radius``/``outer_radius``/``inner_radius`` may be given as
            ``diameter``/``outer_diameter``/``inner_diameter`` instead (m); ``size`` (3 floats, m);
            ``wall`` (m); ``xyz`` (3 floats, m, default 0); ``rpy`` (3 floats, rad, default 0);
            ``material`` (a name) or ``density`` (kg/m^3), required unless ``inertial = false``;
            ``inertial`` (bool, default true).
        where: the location for messages, e.g. ``"prrr.toml: link[1].shape[0]"``; a key is appended
            as ``where.key``.
        materials: extra materials, ``name -> density`` in kg/m^3, merged over :data:`MATERIALS`.

    Returns:
        The shape, with dimensions under canonical keys in metres.

    Raises:
        ParseError: the table is not a valid shape: not a table, unknown kind or key (with a
            "did you mean"), a key that belongs to another kind, a missing key, a wrong type, NaN
            or inf, both a radius and its diameter, both ``material`` and ``density``, an unknown
            material.
        ModelError: the values are not physical: a dimension or density <= 0, a tube's inner radius
            not less than its outer radius, a hollow box's wall not less than half its smaller side.
    """
    if not isinstance(spec, Mapping):
        raise ParseError(f"{where}: expected a table, got {_describe(spec)}")
    if "kind" not in spec:
        raise ParseError(f"{_at(where, 'kind')}: missing key (expected one of {sorted(KINDS)})")
    kind = spec["kind"]
    if not isinstance(kind, str):
        raise ParseError(f"{_at(where, 'kind')}: expected a string, got {_describe(kind)}")
    if kind not in KINDS:
        raise ParseError(
            f"{_at(where, 'kind')}: expected one of {sorted(KINDS)}, got {kind!r}"
            + did_you_mean(kind, KINDS)
        )

    # Unknown keys, and keys of another kind.
    allowed = _COMMON_KEYS + _SPEC_DIM_KEYS[kind]
    for key in spec:
        if not isinstance(key, str):
            raise ParseError(f"{where}: expected string keys, got {_describe(key)}")
        if key in allowed:
            continue
        owners = [k for k, keys in _SPEC_DIM_KEYS.items() if key in keys]
        if owners:
            raise ParseError(
                f"{_at(where, key)}: key does not apply to kind {kind!r} (it belongs to "
                f"{' and '.join(owners)}); expected one of {list(allowed)}"
            )
        raise ParseError(
            f"{_at(where, key)}: unknown key for kind {kind!r}"
            + did_you_mean(key, allowed)
            + f"; expected one of {list(allowed)}"
        )

    # Dimensions, under canonical keys; `names` remembers the key the user wrote.
    dims: dict[str, Any] = {}
    names: dict[str, str] = {}
    for canon in KINDS[kind]:
        diameter = next((d for d, r in _DIAMETERS.items() if r == canon), None)
        has_r = canon in spec
        has_d = diameter is not None and diameter in spec
        if has_r and has_d:
            raise ParseError(
                f"{_at(where, canon)}: give {canon} or {diameter}, not both "
                f"(got {canon} = {spec[canon]!r} and {diameter} = {spec[diameter]!r})"
            )
        if not has_r and not has_d:
            alt = f" (or {diameter!r})" if diameter else ""
            raise ParseError(f"{_at(where, canon)}: missing key {canon!r}{alt} for kind {kind!r}")
        if canon == "size":
            dims[canon] = _triple(spec[canon], _at(where, canon), "m", positive=True)
            names[canon] = canon
        elif has_d:
            assert diameter is not None
            dims[canon] = _number(spec[diameter], _at(where, diameter), "m", positive=True) / 2.0
            names[canon] = diameter
        else:
            dims[canon] = _number(spec[canon], _at(where, canon), "m", positive=True)
            names[canon] = canon
    _check_dim_relations(kind, dims, where, names)

    # Pose.
    xyz = _triple(spec.get("xyz", (0.0, 0.0, 0.0)), _at(where, "xyz"), "m", positive=False)
    rpy = _triple(spec.get("rpy", (0.0, 0.0, 0.0)), _at(where, "rpy"), "rad", positive=False)

    # Material or density.
    inertial = spec.get("inertial", True)
    if not isinstance(inertial, (bool, np.bool_)):
        raise ParseError(
            f"{_at(where, 'inertial')}: expected true or false, got {_describe(inertial)}"
        )
    inertial = bool(inertial)
    if "material" in spec and "density" in spec:
        raise ParseError(
            f"{_at(where, 'material')}: give material or density, not both (got material = "
            f"{spec['material']!r} and density = {spec['density']!r})"
        )
    material: str | None = None
    density: float | None = None
    if "material" in spec:
        material = spec["material"]
        if not isinstance(material, str):
            raise ParseError(
                f"{_at(where, 'material')}: expected a material name, got {_describe(material)}"
            )
        table = dict(MATERIALS)
        if materials is not None:
            table.update(materials)
        if material not in table:
            raise ParseError(
                f"{_at(where, 'material')}: unknown material {material!r}"
                + did_you_mean(material, table)
                + f"; expected one of {sorted(table)} or a density"
            )
        density = _number(table[material], f"materials.{material}", "kg/m^3", positive=True)
    elif "density" in spec:
        density = _number(spec["density"], _at(where, "density"), "kg/m^3", positive=True)
    elif inertial:
        raise ParseError(
            f"{_at(where, 'material')}: missing key 'material' (or 'density', kg/m^3); an inertial "
            "shape needs one (or set inertial = false)"
        )

    return _make_shape(kind, dims, xyz, rpy, density, material, inertial)


def _make_shape(
    kind: str,
    dims: dict[str, Any],
    xyz: Sequence[float],
    rpy: Sequence[float],
    density: float | None,
    material: str | None,
    inertial: bool,
) -> Shape:
    """A Shape whose pose is built from exactly these roll-pitch-yaw angles."""
    rpy_arr = _frozen_array(rpy, (3,), "rpy")
    shape = Shape.__new__(Shape)
    # The angles are set before validation so that __post_init__ keeps them (no re-extraction).
    object.__setattr__(shape, "_rpy", rpy_arr)
    shape.__init__(  # type: ignore[misc]
        kind=kind,
        dims=dims,
        pose=_pose(np.asarray(xyz, dtype=np.float64), rpy_arr),
        density=density,
        material=material,
        inertial=inertial,
    )
    return shape


# --------------------------------------------------------------------------------------------------
# Rotations
# --------------------------------------------------------------------------------------------------


def rpy_to_matrix(rpy: Any) -> np.ndarray:
    """Rotation matrix from roll, pitch, yaw about fixed x, y, z axes (URDF convention).

    ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``.

    Args:
        rpy: (3,) rad, ``(roll, pitch, yaw)``.

    Returns:
        (3, 3) rotation matrix.

    Example: ``rpy_to_matrix([0, pi/2, 0])`` maps the local z axis onto +x.
    """
    roll, pitch, yaw = _frozen_array(rpy, (3,), "rpy")
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    # Product Rz(yaw) Ry(pitch) Rx(roll) written out (e.g. LaValle, Planning Algorithms, eq. 3.42).
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def matrix_to_rpy(rotation: Any) -> np.ndarray:
    """Roll, pitch, yaw of a rotation matrix, the inverse of :func:`rpy_to_matrix`.

    Args:
        rotation: (3, 3) rotation matrix.

    Returns:
        (3,) rad, ``(roll, pitch, yaw)`` with pitch in [-pi/2, pi/2]. At pitch = +-pi/2 (gimbal
        lock) roll and yaw turn about the same axis; yaw is then 0.
    """
    r = _frozen_array(rotation, (3, 3), "rotation")
    cos_pitch = math.hypot(r[0, 0], r[1, 0])
    pitch = math.atan2(-r[2, 0], cos_pitch)
    yaw = math.atan2(r[1, 0], r[0, 0]) if cos_pitch > 1e-12 else 0.0
    # Roll from what is left once yaw and pitch are undone, M = Ry^T Rz^T R = Rx(roll): this stays
    # accurate near gimbal lock, where the direct formula atan2(r21, r22) loses all digits.
    m = rpy_to_matrix([0.0, pitch, yaw]).T @ r
    roll = math.atan2(m[2, 1] - m[1, 2], m[1, 1] + m[2, 2])
    return np.array([roll, pitch, yaw])


def _pose(xyz: np.ndarray, rpy: np.ndarray) -> np.ndarray:
    """(4, 4) read-only rigid transform from a translation (m) and roll-pitch-yaw angles (rad)."""
    pose = np.eye(4)
    pose[:3, :3] = rpy_to_matrix(rpy) + 0.0  # + 0.0 turns -0.0 into 0.0
    pose[:3, 3] = xyz
    pose.setflags(write=False)
    return pose


# --------------------------------------------------------------------------------------------------
# Mass properties
# --------------------------------------------------------------------------------------------------


def _local_mass_properties(shape: Shape) -> tuple[float, np.ndarray]:
    """Mass (kg) and principal moments (3,) kg m^2 about the shape's own centred axes."""
    rho = shape.density
    if rho is None:
        raise ModelError(f"{shape.kind} shape: no material or density, so no mass")
    d = shape.dims
    if shape.kind == "cylinder":
        # Solid cylinder, radius r, length L along z: m = rho pi r^2 L, Izz = m r^2 / 2,
        # Ixx = Iyy = m (3 r^2 + L^2) / 12 (Meriam & Kraige, Engineering Mechanics: Dynamics,
        # Appendix D, Table D/4; Wikipedia "List of moments of inertia", solid cylinder).
        r, length = d["radius"], d["length"]
        m = rho * math.pi * r * r * length
        ixx = m * (3.0 * r * r + length * length) / 12.0
        return m, np.array([ixx, ixx, m * r * r / 2.0])
    if shape.kind == "tube":
        # Thick-walled cylindrical tube, radii r1 < r2, length L: m = rho pi (r2^2 - r1^2) L,
        # Izz = m (r1^2 + r2^2) / 2, Ixx = Iyy = m (3 (r1^2 + r2^2) + L^2) / 12 (Wikipedia "List of
        # moments of inertia", thick-walled cylindrical tube with open ends; it is the solid
        # cylinder of radius r2 minus the one of radius r1). r2^2 - r1^2 is factored as
        # (r2 - r1)(r2 + r1) to keep thin walls accurate.
        r2, r1, length = d["outer_radius"], d["inner_radius"], d["length"]
        m = rho * math.pi * (r2 - r1) * (r2 + r1) * length
        s = r1 * r1 + r2 * r2
        ixx = m * (3.0 * s + length * length) / 12.0
        return m, np.array([ixx, ixx, m * s / 2.0])
    if shape.kind == "box":
        # Solid cuboid, sides a, b, c along x, y, z: m = rho a b c, Ixx = m (b^2 + c^2) / 12,
        # Iyy = m (a^2 + c^2) / 12, Izz = m (a^2 + b^2) / 12 (Meriam & Kraige, Table D/4;
        # Wikipedia "List of moments of inertia", solid cuboid).
        a, b, c = d["size"]
        m = rho * a * b * c
        return m, np.array(
            [m * (b * b + c * c) / 12.0, m * (a * a + c * c) / 12.0, m * (a * a + b * b) / 12.0]
        )
    if shape.kind == "hollow_box":
        # Rectangular hollow section = the cuboid a x b x c minus the cuboid a' x b' x c with
        # a' = a - 2t, b' = b - 2t (superposition of two solid cuboids, formula above). Per cuboid
        # rho/12 * [a b c (b^2 + c^2)] etc.; the differences are factored so that thin walls lose
        # no digits: a b - a' b' = 2t (a + b - 2t) and
        # a b^3 - a' b'^3 = 2t b^3 + a' 2t (b^2 + b b' + b'^2)  (as b - b' = 2t).
        a, b, c = d["size"]
        t = d["wall"]
        ai, bi = a - 2.0 * t, b - 2.0 * t
        area = 2.0 * t * (a + b - 2.0 * t)  # a b - a' b'
        ab3 = 2.0 * t * b**3 + ai * 2.0 * t * (b * b + b * bi + bi * bi)  # a b^3 - a' b'^3
        a3b = 2.0 * t * a**3 + bi * 2.0 * t * (a * a + a * ai + ai * ai)  # a^3 b - a'^3 b'
        m = rho * area * c
        k = rho * c / 12.0
        ixx = k * (ab3 + area * c * c)  # rho c/12 [a b (b^2 + c^2) - a' b' (b'^2 + c^2)]
        iyy = k * (a3b + area * c * c)  # rho c/12 [a b (a^2 + c^2) - a' b' (a'^2 + c^2)]
        izz = k * (a3b + ab3)  # rho c/12 [a b (a^2 + b^2) - a' b' (a'^2 + b'^2)]
        return m, np.array([ixx, iyy, izz])
    if shape.kind == "sphere":
        # Solid sphere, radius r: m = 4/3 pi r^3 rho, I = 2/5 m r^2 about any diameter
        # (Meriam & Kraige, Table D/4; Wikipedia "List of moments of inertia", solid sphere).
        r = d["radius"]
        m = rho * 4.0 / 3.0 * math.pi * r**3
        i = 0.4 * m * r * r
        return m, np.array([i, i, i])
    raise ModelError(f"unknown shape kind {shape.kind!r}")  # unreachable: Shape validates kind


def mass_properties(shape: Shape) -> MassProperties:
    """Mass properties of one shape, in the link frame.

    The mass and the principal moments come in closed form from the shape's dimensions (formulas
    and sources in the code); the centre of mass is the shape's origin (every primitive is centred
    on it), and the inertia is rotated into link axes as ``I_link = R I_shape R^T`` with ``R`` the
    rotation of ``shape.pose``.

    Args:
        shape: the shape; it must have a density (``inertial`` is not looked at here).

    Returns:
        MassProperties: mass (kg), com (3,) m in the link frame, inertia (3, 3) kg m^2 about the
        CoM in link axes.

    Raises:
        ModelError: the shape has no density, or its mass is not a positive finite number (for
            example dimensions so small that the volume underflows).
    """
    m, principal = _local_mass_properties(shape)
    if not (math.isfinite(m) and m > 0.0) or not np.all(np.isfinite(principal)):
        raise ModelError(
            f"{shape.kind} shape: expected a positive finite mass, got {m} kg "
            f"(dims {shape.dims}, density {shape.density} kg/m^3)"
        )
    rot = shape.pose[:3, :3]
    inertia = (rot * principal) @ rot.T  # R diag(I) R^T
    inertia = 0.5 * (inertia + inertia.T)
    return MassProperties(mass=m, com=shape.pose[:3, 3], inertia=inertia)


def combine(parts: Iterable[MassProperties]) -> MassProperties:
    """Mass properties of a rigid union of bodies given in one frame.

    Masses add, the centre of mass is the mass-weighted mean, and each inertia is moved from its own
    CoM to the common CoM by the parallel-axis theorem (Huygens-Steiner; Craig, Introduction to
    Robotics, 3rd ed., eq. 6.25): ``I = sum_i [I_i + m_i (|d_i|^2 E - d_i d_i^T)]``, with
    ``d_i = c_i - c``.

    Args:
        parts: MassProperties, all expressed in the same frame (bodies must not overlap, or the
            overlap is counted twice).

    Returns:
        MassProperties of the union in that frame.

    Raises:
        ModelError: ``parts`` is empty.
    """
    items = list(parts)
    if not items:
        raise ModelError("combine: expected at least one part, got none")
    masses = np.array([p.mass for p in items])
    coms = np.array([p.com for p in items])
    mass = float(masses.sum())
    com = (masses[:, None] * coms).sum(axis=0) / mass
    inertia = np.zeros((3, 3))
    for p in items:
        d = p.com - com
        inertia += p.inertia + p.mass * (float(d @ d) * np.eye(3) - np.outer(d, d))
    inertia = 0.5 * (inertia + inertia.T)
    return MassProperties(mass=mass, com=com, inertia=inertia)


def link_mass_properties(shapes: Sequence[Shape], *, where: str = "link") -> MassProperties:
    """Mass properties of a link from its shapes: :func:`combine` of the inertial ones.

    Args:
        shapes: the link's shapes; those with ``inertial=False`` are skipped.
        where: location for the error message, e.g. ``"prrr.toml: link[1]"``.

    Returns:
        MassProperties in the link frame: mass (kg), com (3,) m, inertia (3, 3) kg m^2 about the
        CoM.

    Raises:
        ModelError: no shape is inertial.
    """
    inertial = [s for s in shapes if s.inertial]
    if not inertial:
        raise ModelError(
            f"{where}: expected at least one inertial shape (or an explicit mass), got "
            f"{len(shapes)} shape(s), none inertial"
        )
    return combine(mass_properties(s) for s in inertial)


# --------------------------------------------------------------------------------------------------
# Meshes
# --------------------------------------------------------------------------------------------------


def _circle(radius: float, n: int) -> np.ndarray:
    """(n, 2) vertices of the regular n-gon inscribed in a circle, counter-clockwise."""
    phi = 2.0 * math.pi * np.arange(n) / n
    return radius * np.column_stack([np.cos(phi), np.sin(phi)])


def _rectangle(sx: float, sy: float) -> np.ndarray:
    """(4, 2) corners of an sx x sy rectangle centred on the origin, counter-clockwise."""
    hx, hy = sx / 2.0, sy / 2.0
    return np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])


def _prism(poly: np.ndarray, length: float, *, centre_fan: bool) -> tuple[np.ndarray, np.ndarray]:
    """Closed prism over a convex counter-clockwise polygon, z from -length/2 to +length/2.

    Caps are fans from the polygon's centre (``centre_fan``, for circles) or from vertex 0.
    """
    n = len(poly)
    h = length / 2.0
    bottom = np.column_stack([poly, np.full(n, -h)])
    top = np.column_stack([poly, np.full(n, h)])
    verts = [bottom, top]
    i = np.arange(n)
    j = (i + 1) % n
    # Side quads (b_i, b_j, t_j, t_i): counter-clockwise seen from outside.
    faces = [np.column_stack([i, j, n + j]), np.column_stack([i, n + j, n + i])]
    if centre_fan:
        cb, ct = 2 * n, 2 * n + 1
        verts.append(np.array([[0.0, 0.0, -h], [0.0, 0.0, h]]))
        faces.append(np.column_stack([np.full(n, cb), j, i]))  # bottom, normal -z
        faces.append(np.column_stack([np.full(n, ct), n + i, n + j]))  # top, normal +z
    else:
        k = np.arange(1, n - 1)
        faces.append(np.column_stack([np.zeros(n - 2, dtype=np.int64), k + 1, k]))  # bottom
        faces.append(np.column_stack([np.full(n - 2, n), n + k, n + k + 1]))  # top
    return np.vstack(verts), np.vstack(faces)


def _annular_prism(
    outer: np.ndarray, inner: np.ndarray, length: float
) -> tuple[np.ndarray, np.ndarray]:
    """Closed prism over the region between two counter-clockwise polygons of equal vertex count."""
    n = len(outer)
    h = length / 2.0
    # Vertex blocks: outer bottom 0, outer top n, inner bottom 2n, inner top 3n.
    verts = np.vstack(
        [
            np.column_stack([outer, np.full(n, -h)]),
            np.column_stack([outer, np.full(n, h)]),
            np.column_stack([inner, np.full(n, -h)]),
            np.column_stack([inner, np.full(n, h)]),
        ]
    )
    i = np.arange(n)
    j = (i + 1) % n
    ob, ot, ib, it = i, n + i, 2 * n + i, 3 * n + i
    obj, otj, ibj, itj = j, n + j, 2 * n + j, 3 * n + j
    faces = np.vstack(
        [
            np.column_stack([ob, obj, otj]),  # outer wall, normal away from the axis
            np.column_stack([ob, otj, ot]),
            np.column_stack([ib, itj, ibj]),  # inner wall, normal toward the axis
            np.column_stack([ib, it, itj]),
            np.column_stack([ot, otj, itj]),  # top face, normal +z
            np.column_stack([ot, itj, it]),
            np.column_stack([ob, ibj, obj]),  # bottom face, normal -z
            np.column_stack([ob, ib, ibj]),
        ]
    )
    return verts, faces


def _uv_sphere(radius: float, n_lon: int) -> tuple[np.ndarray, np.ndarray]:
    """Closed UV sphere: n_lon meridians, n_lon // 2 (at least 2) latitude bands, single poles."""
    n_lat = max(n_lon // 2, 2)
    theta = math.pi * np.arange(1, n_lat) / n_lat  # polar angles of the rings
    phi = 2.0 * math.pi * np.arange(n_lon) / n_lon
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    x = st * np.cos(phi)[None, :]
    y = st * np.sin(phi)[None, :]
    z = np.broadcast_to(ct, x.shape)
    rings = radius * np.stack([x, y, z], axis=-1).reshape(-1, 3)  # ring k holds n_lon vertices
    north, south = len(rings), len(rings) + 1
    verts = np.vstack([rings, [[0.0, 0.0, radius], [0.0, 0.0, -radius]]])
    i = np.arange(n_lon)
    j = (i + 1) % n_lon
    faces = [np.column_stack([np.full(n_lon, north), i, j])]  # north cap
    for k in range(n_lat - 2):
        a, b = k * n_lon, (k + 1) * n_lon
        faces.append(np.column_stack([a + i, b + i, b + j]))
        faces.append(np.column_stack([a + i, b + j, a + j]))
    last = (n_lat - 2) * n_lon
    faces.append(np.column_stack([np.full(n_lon, south), last + j, last + i]))  # south cap
    return verts, np.vstack(faces)


def shape_mesh(shape: Shape, segments: int = 48) -> tuple[np.ndarray, np.ndarray]:
    """A closed triangle mesh of a shape, in the link frame.

    The mesh is watertight (every edge shared by exactly two triangles), consistently wound with
    outward normals (counter-clockwise seen from outside), and has no duplicate vertices. Round
    shapes are inscribed polygons: cylinders and tubes use ``segments`` sides, spheres ``segments``
    meridians and ``segments // 2`` latitude bands; boxes are exact.

    Args:
        shape: the shape.
        segments: number of sides of a circle, an int >= 3.

    Returns:
        ``(V, F)``: V (k, 3) float64 vertex positions in metres in the link frame (the shape's pose
        applied), F (m, 3) int64 vertex indices of each triangle.

    Raises:
        ArgumentError: ``segments`` is not an int >= 3.
    """
    if isinstance(segments, bool) or not isinstance(segments, numbers.Integral) or segments < 3:
        raise ArgumentError(f"shape_mesh: segments: expected an int >= 3, got {segments!r}")
    n = int(segments)
    d = shape.dims
    if shape.kind == "cylinder":
        verts, faces = _prism(_circle(d["radius"], n), d["length"], centre_fan=True)
    elif shape.kind == "tube":
        verts, faces = _annular_prism(
            _circle(d["outer_radius"], n), _circle(d["inner_radius"], n), d["length"]
        )
    elif shape.kind == "box":
        sx, sy, sz = d["size"]
        verts, faces = _prism(_rectangle(sx, sy), sz, centre_fan=False)
    elif shape.kind == "hollow_box":
        sx, sy, sz = d["size"]
        t = d["wall"]
        verts, faces = _annular_prism(
            _rectangle(sx, sy), _rectangle(sx - 2.0 * t, sy - 2.0 * t), sz
        )
    elif shape.kind == "sphere":
        verts, faces = _uv_sphere(d["radius"], n)
    else:  # unreachable: Shape validates kind
        raise ModelError(f"unknown shape kind {shape.kind!r}")
    rot, pos = shape.pose[:3, :3], shape.pose[:3, 3]
    return verts @ rot.T + pos, faces.astype(np.int64)
