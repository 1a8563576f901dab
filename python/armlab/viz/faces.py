"""Faces for a painter's sort: cutting and splitting triangles so that drawing them far to near
orders them right, and that order (numbers only: matplotlib's collection that uses it at every draw
is :class:`armlab.viz.sorted_mesh.SortedMesh3D`; the compiled raster figures use it too).

mplot3d draws polygons in the order of their depth, which goes wrong for large faces and for faces
that pass through each other. The arm's faces are therefore cut across each primitive's long axis at
a common spacing (parallel parts are cut at the same places), split until small, and drawn by
:func:`painter_order`. Triangles are (M, 3, 3) arrays of vertices in metres, counter-clockwise seen
from outside; the arrays "kept" alongside them hold one value per triangle and follow their triangle.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = [
    "face_normals",
    "over_box",
    "split_at",
    "slice_along",
    "slice_parts",
    "subdivide",
    "painter_order",
    "sort_points",
]


def face_normals(tris: np.ndarray) -> np.ndarray:
    """(M, 3) unit outward normals of the triangles (M, 3, 3) (zero for degenerate ones)."""
    n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return n / np.where(length > 0, length, 1.0)


def over_box(tris: np.ndarray, box: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """(M,) bool: whether each triangle's centroid lies over the (x, y) box ``(lo, hi)`` (m)."""
    c = tris[:, :, :2].mean(axis=1)
    return np.all((c >= box[0]) & (c <= box[1]), axis=1)


def split_at(tris: np.ndarray, keep: list[np.ndarray], d: np.ndarray, sel: np.ndarray):
    """Splits the triangles selected by ``sel`` (M,) where the signed distances ``d`` (M, 3) of
    their vertices to a plane change sign (each into a triangle and a quad, two triangles), keeping
    the winding; triangles not selected, or not crossing, are unchanged. Returns the triangles and
    the kept arrays."""
    up = d > 0.0
    nup = up.sum(axis=1)
    cross = sel & (nup > 0) & (nup < 3)
    out_t, out_k = [tris[~cross]], [[x[~cross] for x in keep]]
    if cross.any():
        t, u, dd = tris[cross], up[cross], d[cross]
        # the lone vertex (alone on its side) first, rotating cyclically so the winding stays
        lone = np.where(u.sum(axis=1) == 1, np.argmax(u, axis=1), np.argmax(~u, axis=1))
        i = np.arange(len(t))
        a, b, c = t[i, lone], t[i, (lone + 1) % 3], t[i, (lone + 2) % 3]
        da, db, dc = dd[i, lone], dd[i, (lone + 1) % 3], dd[i, (lone + 2) % 3]
        ab = a + (da / (da - db))[:, None] * (b - a)
        ac = a + (da / (da - dc))[:, None] * (c - a)
        for piece in (np.stack([a, ab, ac], 1), np.stack([ab, b, c], 1), np.stack([ab, c, ac], 1)):
            out_t.append(piece)
            out_k.append([x[cross] for x in keep])
    return np.concatenate(out_t), [np.concatenate([k[j] for k in out_k]) for j in range(len(keep))]


def slice_along(tris: np.ndarray, keep: list[np.ndarray], axis: np.ndarray, spacing: float):
    """Cuts triangles by the planes ``p . axis = k * spacing`` (k integer). Shapes with parallel axes
    (a sleeve on its column) are cut at the same places, so their faces pair up in depth and the
    painter's sort orders them right."""
    for _ in range(200):
        s = tris @ axis  # (M, 3)
        k = np.floor(s.min(axis=1) / spacing + 1.0 + 1e-9)  # first plane above the lowest vertex
        h = k * spacing
        crossing = h < s.max(axis=1) - 1e-9 * spacing
        if not crossing.any():
            break
        tris, keep = split_at(tris, keep, s - h[:, None], crossing)
    return tris, keep


def subdivide(tris: np.ndarray, keep: Sequence[np.ndarray], max_edge: float):
    """Split triangles at the midpoint of their longest edge until no edge exceeds ``max_edge``, so
    that the painter's sort of mplot3d (by mean depth) sees small faces. Winding is kept; the arrays
    in ``keep`` (one value per triangle) follow their triangle."""
    keep = list(keep)
    for _ in range(24):
        e = np.linalg.norm(tris[:, [1, 2, 0]] - tris, axis=2)  # edge k: vertex k -> k+1
        k = np.argmax(e, axis=1)
        big = e[np.arange(len(tris)), k] > max_edge
        if not big.any():
            break
        t = tris[big]
        kk = k[big]
        idx = np.arange(len(t))
        a = t[idx, kk]
        b = t[idx, (kk + 1) % 3]
        c = t[idx, (kk + 2) % 3]
        m = (a + b) / 2.0
        new = np.concatenate([np.stack([a, m, c], 1), np.stack([m, b, c], 1)])
        tris = np.concatenate([tris[~big], new])
        keep = [np.concatenate([x[~big], x[big], x[big]]) for x in keep]
    return tris, keep


def painter_order(screen: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """The triangles to draw and their order, far to near: indices into the triangles whose screen
    vertices ``screen`` (M, 3, 2) (x right, y up) turn counter-clockwise (faces turned away from the
    camera are left out), by decreasing ``depth`` (M,) (larger is farther) of their
    :func:`sort_points`."""
    a = screen[:, 1] - screen[:, 0]
    b = screen[:, 2] - screen[:, 0]
    front = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0] > 0.0  # counter-clockwise on the screen
    order = np.argsort(depth, kind="stable")[::-1]
    return order[front[order]]


def sort_points(tris: np.ndarray, bias: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """(M, 3) m: the point of each triangle (M, 3, 3) m whose depth orders it, the centre of its
    bounding box pushed back by its ``bias`` (M,) m along ``eye`` (3,), the unit vector towards the
    camera. The two halves of a quad get the same depth, so parallel walls cut at the same places (a
    sleeve on its column) sort by distance alone; the inner walls of tubes and hollow sections get
    their bore width as bias, so that they are always drawn before the outer walls that hide them."""
    return (tris.min(axis=1) + tris.max(axis=1)) / 2.0 - bias[:, None] * eye


def slice_parts(
    tris: np.ndarray,
    keep: list[np.ndarray],
    part: np.ndarray,
    axes: np.ndarray,
    spacing: float,
):
    """Cuts each primitive's triangles (``part`` (M,): which primitive) across its long axis
    ``axes[part]`` at the planes ``spacing`` (m) apart (:func:`slice_along`). Returns the triangles
    and the kept arrays, grouped by primitive in increasing order."""
    pieces_t, pieces_k = [], []
    for k in np.flatnonzero(np.bincount(part)):  # the primitives present, in order
        mine = part == k
        tk, kk = slice_along(tris[mine], [x[mine] for x in keep], axes[k], spacing)
        pieces_t.append(tk)
        pieces_k.append(kk)
    out = np.concatenate(pieces_t)
    return out, [np.concatenate([kk[j] for kk in pieces_k]) for j in range(len(keep))]
