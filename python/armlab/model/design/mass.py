"""Mass properties of shapes in closed form (:func:`mass_properties`), their sum by the parallel-axis
theorem (:func:`combine`) and a link's (:func:`link_mass_properties`). See :mod:`armlab.model.design`."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from armlab.errors import ModelError
from armlab.model.design.shapes import Shape, _frozen_array, _hash_array

__all__ = ["MassProperties", "combine", "link_mass_properties", "mass_properties"]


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

    A ``mesh`` shape (its triangles loaded, closed and wound outwards) is integrated as the signed
    sum of the tetrahedra from its origin to each triangle (:func:`_mesh_mass_properties`); this
    happens only when asked, never for a URDF's visuals.

    Args:
        shape: the shape; it must have a density (``inertial`` is not looked at here).

    Returns:
        MassProperties: mass (kg), com (3,) m in the link frame, inertia (3, 3) kg m^2 about the
        CoM in link axes.

    Raises:
        ModelError: the shape has no density, or its mass is not a positive finite number (for
            example dimensions so small that the volume underflows).
    """
    if shape.kind == "mesh":
        return _mesh_mass_properties(shape)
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


# Second moments of the unit tetrahedron (0, e1, e2, e3): integral of x_i x_j over it, times 6
# (Tonon, "Explicit exact formulas for the 3-D tetrahedron inertia tensor", J. Math. Stat. 2004).
_TET_COVARIANCE = (np.ones((3, 3)) + np.eye(3)) / 20.0


def _mesh_mass_properties(shape: Shape) -> MassProperties:
    """Mass properties of a closed mesh: each triangle (a, b, c) spans the tetrahedron (0, a, b,
    c) of signed volume det[a b c] / 6, centroid (a + b + c) / 4 and second moment
    det A . A C A^T / 6 with A = [a b c]; the sums give the solid (mass, CoM, then the inertia
    trace(S) E - S moved to the CoM)."""
    data = shape.dims["data"]
    if data is None:
        raise ModelError(f"mesh shape {shape.dims['file']!r}: its triangles are not loaded")
    v = data.vertices * np.asarray(shape.dims["scale"])
    v = v @ shape.pose[:3, :3].T + shape.pose[:3, 3]
    a = v[data.faces]  # (m, 3 corners, 3 coordinates): rows of A^T
    det = np.linalg.det(a)
    volume = det.sum() / 6.0
    m = float(shape.density) * volume if shape.density is not None else 0.0
    if not (math.isfinite(m) and m > 0.0):
        raise ModelError(
            f"mesh shape {shape.dims['file']!r}: expected a closed mesh wound outwards with a "
            f"density, got volume {volume:.6g} m^3 and density {shape.density} kg/m^3"
        )
    com = (det[:, None] * a.sum(axis=1)).sum(axis=0) / (24.0 * volume)
    second = np.einsum("t,tki,kl,tlj->ij", det, a, _TET_COVARIANCE, a) / 6.0 * shape.density
    inertia = np.trace(second) * np.eye(3) - second
    inertia -= m * (float(com @ com) * np.eye(3) - np.outer(com, com))  # to the CoM
    return MassProperties(mass=m, com=com, inertia=0.5 * (inertia + inertia.T))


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
