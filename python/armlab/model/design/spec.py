"""A :class:`~armlab.model.design.shapes.Shape` from its model-file table, every key checked."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from armlab.errors import ParseError, did_you_mean
from armlab.model.design.shapes import (
    _ALL_KINDS,
    _COMMON_KEYS,
    _DIAMETERS,
    _SPEC_DIM_KEYS,
    KINDS,
    MATERIALS,
    ROLES,
    MeshData,
    Shape,
    _at,
    _check_dim_relations,
    _describe,
    _frozen_array,
    _number,
    _pose,
    _triple,
)

__all__ = ["shape_from_spec"]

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
            ``inertial`` (bool, default true); ``role`` (``"visual"`` or ``"collision"``, default
            both). A ``mesh`` has ``file`` (a path or URI, loaded by :mod:`armlab.io.meshes`),
            ``scale`` (a number or 3, default 1) and, instead of or besides a file, ``vertices``
            and ``faces`` (lists of triples).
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
    kind = _kind(spec, where)
    _check_keys(spec, kind, where)
    dims = _mesh_dims(spec, where) if kind == "mesh" else _dims(spec, kind, where)
    if "role" in spec:
        if spec["role"] not in ROLES:
            raise ParseError(
                f"{_at(where, 'role')}: expected one of {list(ROLES)}, got {_describe(spec['role'])}"
            )
        dims["role"] = spec["role"]
    xyz = _triple(spec.get("xyz", (0.0, 0.0, 0.0)), _at(where, "xyz"), "m", positive=False)
    rpy = _triple(spec.get("rpy", (0.0, 0.0, 0.0)), _at(where, "rpy"), "rad", positive=False)
    inertial = spec.get("inertial", True)
    if not isinstance(inertial, (bool, np.bool_)):
        raise ParseError(
            f"{_at(where, 'inertial')}: expected true or false, got {_describe(inertial)}"
        )
    material, density = _material(spec, where, bool(inertial), materials)
    return _make_shape(kind, dims, xyz, rpy, density, material, bool(inertial))


def _kind(spec: Any, where: str) -> str:
    """The ``kind`` of a shape table, checked."""
    if not isinstance(spec, Mapping):
        raise ParseError(f"{where}: expected a table, got {_describe(spec)}")
    if "kind" not in spec:
        raise ParseError(
            f"{_at(where, 'kind')}: missing key (expected one of {sorted(_ALL_KINDS)})"
        )
    kind = spec["kind"]
    if not isinstance(kind, str):
        raise ParseError(f"{_at(where, 'kind')}: expected a string, got {_describe(kind)}")
    if kind not in _ALL_KINDS:
        raise ParseError(
            f"{_at(where, 'kind')}: expected one of {sorted(_ALL_KINDS)}, got {kind!r}"
            + did_you_mean(kind, _ALL_KINDS)
        )
    return kind


def _check_keys(spec: Mapping[str, Any], kind: str, where: str) -> None:
    """ParseError for an unknown key, or a key of another kind."""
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


def _dims(spec: Mapping[str, Any], kind: str, where: str) -> dict[str, Any]:
    """The dimensions (m) under canonical keys, a diameter halved into its radius, checked."""
    dims: dict[str, Any] = {}
    names: dict[str, str] = {}  # the key the user wrote, for messages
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
    return dims


def _mesh_dims(spec: Mapping[str, Any], where: str) -> dict[str, Any]:
    """The dims of a ``mesh`` table: its file, scale and, when given, its triangles."""
    file = spec.get("file")
    if file is not None and not isinstance(file, str):
        raise ParseError(f"{_at(where, 'file')}: expected a path string, got {_describe(file)}")
    scale = spec.get("scale", 1.0)
    if isinstance(scale, (int, float)) and not isinstance(scale, bool):
        scale = (scale, scale, scale)
    scale = _triple(scale, _at(where, "scale"), "factor", positive=True)
    data = None
    if ("vertices" in spec) != ("faces" in spec):
        raise ParseError(f"{where}: give both 'vertices' and 'faces', or neither")
    if "vertices" in spec:
        try:
            data = MeshData(spec["vertices"], spec["faces"])
        except (TypeError, ValueError) as exc:
            raise ParseError(f"{_at(where, 'vertices')}: {exc}") from None
    if file is None and data is None:
        raise ParseError(f"{_at(where, 'file')}: missing key 'file' (or 'vertices' and 'faces')")
    return {"file": file, "scale": scale, "data": data}


def _material(
    spec: Mapping[str, Any], where: str, inertial: bool, materials: Mapping[str, float] | None
) -> tuple[str | None, float | None]:
    """``(material, density)`` of a shape table: a named material's density (kg/m^3) or the given
    density; neither for a non-inertial shape without one."""
    if "material" in spec and "density" in spec:
        raise ParseError(
            f"{_at(where, 'material')}: give material or density, not both (got material = "
            f"{spec['material']!r} and density = {spec['density']!r})"
        )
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
        return material, _number(table[material], f"materials.{material}", "kg/m^3", positive=True)
    if "density" in spec:
        return None, _number(spec["density"], _at(where, "density"), "kg/m^3", positive=True)
    if inertial:
        raise ParseError(
            f"{_at(where, 'material')}: missing key 'material' (or 'density', kg/m^3); an inertial "
            "shape needs one (or set inertial = false)"
        )
    return None, None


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
