"""matplotlib's 3D collection of an arm's faces: at every draw, the triangles projected with the
axes' projection and drawn in :func:`armlab.viz.faces.painter_order` (far to near, faces turned
away left out)."""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.collections import PolyCollection
from mpl_toolkits.mplot3d import proj3d
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from armlab.viz.faces import painter_order, sort_points
from armlab.viz.look import view_vector

__all__ = ["SortedMesh3D"]


class SortedMesh3D(Poly3DCollection):
    """Closed, outward-wound triangles drawn with their own painter's sort and back-face culling.

    At every draw the triangles are projected with the axes' projection; faces wound clockwise on
    the screen (turned away from the camera) are hidden, and the rest are drawn far to near by the
    depth of the centre of their bounding box, each pushed back by its ``bias`` (m) along the view
    direction first:
    the inner walls of tubes and hollow sections get their bore width, so that they are always drawn
    before the outer walls that hide them."""

    def __init__(self, triangles: np.ndarray, rgba: np.ndarray, bias: np.ndarray, **kw: Any):
        self._triangles = np.asarray(triangles, float)
        self._rgba = np.asarray(rgba, float)
        self._bias = np.asarray(bias, float)
        self._edges = kw.pop("edges", True)
        super().__init__(self._triangles, facecolors=self._rgba, **kw)

    def do_3d_projection(self):
        ax = self.axes
        t = self._triangles
        if not len(t):
            return np.nan
        flat = t.reshape(-1, 3)
        xs, ys, _ = proj3d.proj_transform(flat[:, 0], flat[:, 1], flat[:, 2], ax.M)
        v = np.column_stack([xs, ys]).reshape(-1, 3, 2)
        c = sort_points(t, self._bias, view_vector(ax.elev, ax.azim))
        _, _, cz = proj3d.proj_transform(c[:, 0], c[:, 1], c[:, 2], ax.M)
        order = painter_order(v, cz)
        PolyCollection.set_verts(self, v[order], True)
        self._facecolors2d = self._rgba[order]
        self._edgecolors2d = self._rgba[order] if self._edges else np.zeros((0, 4))
        return float(np.min(cz)) if len(cz) else np.nan
