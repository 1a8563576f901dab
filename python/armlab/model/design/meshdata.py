"""The triangles of a mesh shape (:class:`MeshData`) and the checks of a mesh shape's dimensions."""

from __future__ import annotations

import hashlib
import math
import numbers
from collections.abc import Mapping
from typing import Any

import numpy as np

from armlab.errors import ModelError

__all__ = ["MeshData", "mesh_dims"]


class MeshData:
    """The triangles of a mesh as read from its file: ``vertices`` (k, 3) float64 in the file's own
    units and axes (the shape's scale and pose not applied) and ``faces`` (m, 3) int64 vertex
    indices, counter-clockwise seen from outside. Both are read-only. Two values are equal when
    their arrays are; the hash is that of their bytes, so shapes holding meshes can be compared
    and hashed cheaply.

    >>> import numpy as np
    >>> d = MeshData(np.eye(3), [[0, 1, 2]])
    >>> d, d == MeshData(np.eye(3), [[0, 1, 2]])
    (MeshData(3 vertices, 1 faces), True)
    """

    __slots__ = ("vertices", "faces", "_key")

    def __init__(self, vertices: Any, faces: Any) -> None:
        v = np.array(vertices, dtype=np.float64)
        f = np.array(faces, dtype=np.int64)
        if v.ndim != 2 or v.shape[1] != 3:
            raise ModelError(f"MeshData.vertices: expected shape (k, 3), got {v.shape}")
        if f.ndim != 2 or f.shape[1] != 3:
            raise ModelError(f"MeshData.faces: expected shape (m, 3), got {f.shape}")
        if not np.all(np.isfinite(v)):
            raise ModelError("MeshData.vertices: expected finite values")
        if f.size and (f.min() < 0 or f.max() >= len(v)):
            raise ModelError(
                f"MeshData.faces: expected indices in [0, {len(v)}), got {f.min()}..{f.max()}"
            )
        v.setflags(write=False)
        f.setflags(write=False)
        digest = hashlib.blake2b(digest_size=16)
        digest.update(np.array(v.shape + f.shape).tobytes())
        digest.update((v + 0.0).tobytes())
        digest.update(f.tobytes())
        self.vertices, self.faces, self._key = v, f, digest.digest()

    def __setattr__(self, name: str, value: Any) -> None:
        if hasattr(self, "_key"):
            raise AttributeError("MeshData is read-only")
        object.__setattr__(self, name, value)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MeshData):
            return NotImplemented
        return self._key == other._key

    def __hash__(self) -> int:
        return hash(self._key)

    def __repr__(self) -> str:
        return f"MeshData({len(self.vertices)} vertices, {len(self.faces)} faces)"


def _scale(value: Any, where: str) -> tuple[float, float, float]:
    """Three positive finite scale factors from a number or 3 numbers."""
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        value = (value, value, value)
    try:
        items = [float(x) for x in value]
    except (TypeError, ValueError):
        raise ModelError(f"{where}.scale: expected 3 positive numbers, got {value!r}") from None
    if len(items) != 3 or not all(math.isfinite(x) and x > 0.0 for x in items):
        raise ModelError(f"{where}.scale: expected 3 positive finite numbers, got {value!r}")
    return items[0], items[1], items[2]


def mesh_dims(dims: Mapping[str, Any], where: str) -> dict[str, Any]:
    """The canonical dimensions of a ``mesh`` shape: ``file`` (a path or URI as written, or None),
    ``scale`` (3 positive floats, default 1) and ``data`` (a :class:`MeshData` or None, the
    triangles before scale and pose); at least one of ``file`` and ``data``."""
    extra = sorted(set(dims) - {"file", "scale", "data"})
    if extra:
        raise ModelError(
            f"{where}.dims: kind 'mesh' expects keys ['file', 'scale', 'data'], got {sorted(dims)}"
        )
    file, data = dims.get("file"), dims.get("data")
    if file is not None and not isinstance(file, str):
        raise ModelError(f"{where}.file: expected a path or URI string, got {file!r}")
    if data is not None and not isinstance(data, MeshData):
        raise ModelError(f"{where}.data: expected a MeshData, got {type(data).__name__}")
    if file is None and data is None:
        raise ModelError(f"{where}: a mesh shape needs a file or its data (MeshData)")
    return {"file": file, "scale": _scale(dims.get("scale", 1.0), where), "data": data}
