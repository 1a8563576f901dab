"""The arm's faces ready to draw, for either renderer: matplotlib's sorted collection
(:func:`armlab.viz.robot.draw_robot`) and the compiled raster figures (:mod:`armlab.viz.raster`)
take the same triangles, colours and depth biases from here, so the two pictures agree.

The pipeline: base parts lying flat on the floor (a plate) become a layer of their own under the
rest, the faces standing in the plate are cut off at its top, every primitive is cut across its long
axis at a common spacing and split until small (:mod:`armlab.viz.faces`), and each face is shaded
(:func:`armlab.viz.look.shade`). Numbers only (numpy): no plotting library is imported.

Lengths are metres; triangles are (M, 3, 3) arrays of vertices, counter-clockwise seen from outside;
colours are RGB or RGBA in [0, 1].
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from armlab.viz.faces import face_normals, over_box, slice_parts, split_at, subdivide
from armlab.viz.look import shade
from armlab.viz.mesh import RobotMesh

__all__ = [
    "ArmLayer",
    "arm_layers",
    "drawing_box",
    "flat_base_parts",
    "cut_at_plate",
    "shadow_triangles",
]

#: The draw order (matplotlib zorder) of the base parts lying flat on the floor, and of the rest.
PLATE_ZORDER, ARM_ZORDER = 1.8, 2.0


class ArmLayer(NamedTuple):
    """One layer of the arm's faces, drawn after the layers of lower ``zorder``.

    Attributes:
        triangles: (M, 3, 3) m, the faces, outward wound.
        rgba: (M, 4) shaded colour and opacity of each face, in [0, 1].
        bias: (M,) m, how far each face's depth is pushed back along the view before the painter's
            sort (:func:`armlab.viz.faces.sort_points`): the bore width of inner walls, else 0.
        zorder: the layer's draw order (the plate under the rest).
        edges: whether the faces' outlines are stroked in their own colour (hiding the hairline
            seams between adjacent faces; not for translucent faces, whose outlines would show).
    """

    triangles: np.ndarray
    rgba: np.ndarray
    bias: np.ndarray
    zorder: float
    edges: bool


def drawing_box(
    robot: Any,
    q: np.ndarray,
    mesh: RobotMesh,
    world: bool = True,
    frames: bool = False,
    frame_scale: float = 0.1,
) -> tuple[np.ndarray, np.ndarray]:
    """The box ``(lo, hi)``, each (3,) m, holding the arm's triangles and, with ``frames``, the
    frames' axes (``frame_scale`` m long) of ``robot.fk_all(q)`` (q: (n,) m, rad), in the world
    frame when ``world`` else frame 0. An arm without triangles gives the origin."""
    tris = mesh.triangles
    lo = tris.reshape(-1, 3).min(axis=0) if len(tris) else np.zeros(3)
    hi = tris.reshape(-1, 3).max(axis=0) if len(tris) else np.zeros(3)
    if frames:
        frames_all = np.asarray(robot.fk_all(q))
        if world:
            frames_all = robot.base @ frames_all
        origins = frames_all[:, :3, 3]
        lo = np.minimum(lo, origins.min(axis=0) - frame_scale)
        hi = np.maximum(hi, origins.max(axis=0) + frame_scale)
    return lo, hi


def flat_base_parts(mesh: RobotMesh, floor_z: float | None, size: float) -> np.ndarray:
    """(M,) bool: the triangles of base parts lying flat on the floor at ``floor_z`` m (a plate),
    within 3 % of the arm's ``size`` (m) above it; none when there is no floor (None)."""
    tris = mesh.triangles
    flat = np.zeros(len(tris), bool)
    if floor_z is None:
        return flat
    # the base's primitives in increasing order (np.unique would import numpy.ma: ~20 ms)
    for k in np.flatnonzero(np.bincount(mesh.part[mesh.link == 0])):
        sel = mesh.part == k
        z = tris[sel][:, :, 2]
        if z.min() >= floor_z - 1e-9 and z.max() <= floor_z + 0.03 * size:
            flat |= sel
    return flat


def cut_at_plate(
    t: np.ndarray, keep: list[np.ndarray], plate: np.ndarray
) -> tuple[np.ndarray, list[np.ndarray]]:
    """The triangles ``t`` (M, 3, 3) m cut off at the top of the plate's triangles ``plate``
    (P, 3, 3) m inside its footprint, the arrays ``keep`` (one value per triangle) following them:
    the painter's sort cannot order faces that pass through each other (the column standing in the
    plate)."""
    fl = plate.reshape(-1, 3)
    top = float(fl[:, 2].max())
    box = (fl[:, :2].min(axis=0), fl[:, :2].max(axis=0))
    t, keep = split_at(t, keep, t[:, :, 2] - top, over_box(t, box))
    hidden = over_box(t, box) & (t[:, :, 2].max(axis=1) <= top + 1e-9)
    return t[~hidden], [x[~hidden] for x in keep]


def arm_layers(
    mesh: RobotMesh,
    rgb: np.ndarray,
    light: np.ndarray,
    eye: np.ndarray,
    *,
    alpha: float = 1.0,
    max_edge: float | None = None,
    floor_z: float | None = None,
    size: float = 1.0,
) -> list[ArmLayer]:
    """The arm's faces as layers to draw in order: base parts lying flat on the floor first (when
    there is a floor and such parts), then the rest, cut off at the plate's top.

    Args:
        mesh: the arm's :class:`~armlab.viz.mesh.RobotMesh` (M triangles).
        rgb: (M, 3) base colour of each triangle (:func:`armlab.viz.look.face_colors`).
        light: (3,) direction towards the light; eye: (3,) direction towards the camera.
        alpha: opacity of the faces, in [0, 1].
        max_edge: m, the spacing at which each primitive is cut across its long axis (larger faces
            are then split to at most 1.5 times it); default 1/8 of ``size``.
        floor_z: m, the floor's height (None: no floor, no plate layer).
        size: m, the arm's size (the largest side of its box).

    Returns:
        A list of :class:`ArmLayer`, in draw order.
    """
    edge = max_edge if max_edge is not None else size / 8.0
    tris = mesh.triangles
    normals = face_normals(tris)
    flat = flat_base_parts(mesh, floor_z, size)
    groups = [(flat, PLATE_ZORDER), (~flat, ARM_ZORDER)] if flat.any() else [(~flat, ARM_ZORDER)]
    out = []
    for sel, zorder in groups:
        t, part = tris[sel], mesh.part[sel]
        keep = [normals[sel], rgb[sel], mesh.bore[sel], part]
        if zorder == ARM_ZORDER and flat.any():
            t, keep = cut_at_plate(t, keep, tris[flat])
        t, keep = slice_parts(t, keep[:3], keep[3], mesh.axis, edge)
        t, (nrm, face_rgb, bias) = subdivide(t, keep, 1.5 * edge)
        face = shade(nrm, face_rgb, light, eye)
        rgba = np.column_stack([face, np.full(len(face), float(alpha))])
        out.append(ArmLayer(t, rgba, bias, zorder, bool(alpha >= 1.0)))
    return out


def shadow_triangles(tris: np.ndarray, z: float) -> np.ndarray:
    """(S, 3, 3) m: the shadow of the triangles ``tris`` (M, 3, 3) m cast straight down onto the
    floor at height ``z`` m: the triangles reaching above the floor, flattened onto it, keeping
    those with an area seen from above."""
    if not len(tris):
        return np.zeros((0, 3, 3))
    above = tris[:, :, 2].max(axis=1) > z + 1e-6
    flat = tris[above].copy()
    flat[:, :, 2] = z
    area = np.cross(flat[:, 1] - flat[:, 0], flat[:, 2] - flat[:, 0])[:, 2]
    return flat[np.abs(area) > 1e-12]
