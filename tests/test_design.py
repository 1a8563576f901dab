"""Tests of armlab.design: mass properties of geometric primitives.

Each primitive is checked against its textbook closed form written out here (and its thin limits),
against trimesh's mass properties of the same solid as a mesh, and by property tests on random
shapes and poses. The bundled PRRR model's shapes are checked against hand calculations.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import hypothesis.strategies as st
import numpy as np
import pytest
import trimesh
from hypothesis import given, settings

from armlab.errors import ArgumentError, ModelError, ParseError, ShapeError
from armlab.model.design import (
    KINDS,
    MATERIALS,
    MassProperties,
    Shape,
    combine,
    link_mass_properties,
    mass_properties,
    matrix_to_rpy,
    rpy_to_matrix,
    shape_from_spec,
    shape_mesh,
)

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

PRRR = Path(__file__).resolve().parents[1] / "python" / "armlab" / "models" / "prrr.toml"
RHO = 2700.0
PI = math.pi


def make(**spec: Any) -> Shape:
    """A shape from SI keys, density 2700 kg/m^3 unless the spec says otherwise."""
    if "material" not in spec and "density" not in spec:
        spec["density"] = RHO
    return shape_from_spec(spec, where="test")


def trimesh_props(shape: Shape, segments: int = 48) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, CoM and inertia about the CoM of the shape's mesh, computed by trimesh."""
    v, f = shape_mesh(shape, segments)
    mesh = trimesh.Trimesh(v, f, process=False)
    mesh.density = shape.density
    return float(mesh.mass), np.asarray(mesh.center_mass), np.asarray(mesh.moment_inertia)


def assert_props(mp: MassProperties, mass: float, com: Any, inertia: Any, rtol: float) -> None:
    """mp matches (mass, com, inertia) to rtol, with com and inertia compared to their scale."""
    assert mp.mass == pytest.approx(mass, rel=rtol)
    scale_c = max(1.0, float(np.max(np.abs(com))))
    np.testing.assert_allclose(mp.com, com, rtol=0, atol=rtol * scale_c)
    scale_i = float(np.max(np.abs(inertia)))
    np.testing.assert_allclose(mp.inertia, inertia, rtol=0, atol=rtol * scale_i)


def rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


# --------------------------------------------------------------------------------------------------
# Closed forms, written independently of the implementation
# --------------------------------------------------------------------------------------------------


def test_cylinder_closed_form():
    r, length = 0.1, 0.5
    mp = mass_properties(make(kind="cylinder", radius=r, length=length))
    m = RHO * PI * r**2 * length
    ixx = m * (3 * r**2 + length**2) / 12
    assert_props(mp, m, [0, 0, 0], np.diag([ixx, ixx, m * r**2 / 2]), 1e-14)


def test_cylinder_thin_rod_and_thin_disc_limits():
    # Thin rod (r -> 0): I about a transverse axis -> m L^2 / 12, about its axis -> 0.
    rod = mass_properties(make(kind="cylinder", radius=1e-5, length=2.0))
    assert rod.inertia[0, 0] == pytest.approx(rod.mass * 2.0**2 / 12, rel=1e-9)
    assert rod.inertia[2, 2] / rod.inertia[0, 0] < 1e-9
    # Thin disc (L -> 0): I about a diameter -> m r^2 / 4, about the axis m r^2 / 2.
    disc = mass_properties(make(kind="cylinder", radius=0.5, length=1e-6))
    assert disc.inertia[0, 0] == pytest.approx(disc.mass * 0.25 / 4, rel=1e-9)
    assert disc.inertia[2, 2] == pytest.approx(disc.mass * 0.25 / 2, rel=1e-14)


def test_tube_is_cylinder_minus_cylinder():
    r2, r1, length = 0.15, 0.125, 0.1
    tube = mass_properties(make(kind="tube", outer_radius=r2, inner_radius=r1, length=length))
    outer = mass_properties(make(kind="cylinder", radius=r2, length=length))
    inner = mass_properties(make(kind="cylinder", radius=r1, length=length))
    assert tube.mass == pytest.approx(outer.mass - inner.mass, rel=1e-13)
    np.testing.assert_allclose(tube.inertia, outer.inertia - inner.inertia, rtol=0, atol=1e-15)


def test_tube_thin_shell_limit():
    # A thin-walled tube of mean radius r: m = rho 2 pi r t L, Izz -> m r^2,
    # Ixx -> m (r^2 / 2 + L^2 / 12) (thin cylindrical shell).
    r, t, length = 0.1, 1e-7, 0.8
    mp = mass_properties(
        make(kind="tube", outer_radius=r + t / 2, inner_radius=r - t / 2, length=length)
    )
    m = RHO * 2 * PI * r * t * length
    assert mp.mass == pytest.approx(m, rel=1e-9)
    assert mp.inertia[2, 2] == pytest.approx(m * r**2, rel=1e-9)
    assert mp.inertia[0, 0] == pytest.approx(m * (r**2 / 2 + length**2 / 12), rel=1e-9)


def test_box_closed_form():
    a, b, c = 0.1, 0.2, 0.3
    mp = mass_properties(make(kind="box", size=[a, b, c]))
    m = RHO * a * b * c
    expected = np.diag([m * (b**2 + c**2), m * (a**2 + c**2), m * (a**2 + b**2)]) / 12
    assert_props(mp, m, [0, 0, 0], expected, 1e-14)
    cube = mass_properties(make(kind="box", size=[0.2, 0.2, 0.2]))
    np.testing.assert_allclose(cube.inertia, np.eye(3) * cube.mass * 0.2**2 / 6, rtol=1e-14)


def test_hollow_box_is_box_minus_box():
    a, b, c, w = 0.1, 0.14, 0.5, 0.005
    hollow = mass_properties(make(kind="hollow_box", size=[a, b, c], wall=w))
    outer = mass_properties(make(kind="box", size=[a, b, c]))
    inner = mass_properties(make(kind="box", size=[a - 2 * w, b - 2 * w, c]))
    assert hollow.mass == pytest.approx(outer.mass - inner.mass, rel=1e-13)
    np.testing.assert_allclose(hollow.inertia, outer.inertia - inner.inertia, rtol=0, atol=1e-15)


def test_hollow_box_thin_wall_limit():
    # Four thin plates on the wall's centre lines (am = a - t, bm = b - t), length c:
    # m = rho c 2 t (am + bm); Izz = rho t c (am^3/6 + am bm^2/2 + bm^3/6 + bm am^2/2).
    # The plate model neglects terms of relative order (t / side)^2.
    a, b, c, t = 0.1, 0.2, 0.6, 1e-6
    am, bm = a - t, b - t
    mp = mass_properties(make(kind="hollow_box", size=[a, b, c], wall=t))
    m = RHO * c * 2 * t * (am + bm)
    izz = RHO * t * c * (am**3 / 6 + am * bm**2 / 2 + bm**3 / 6 + bm * am**2 / 2)
    assert mp.mass == pytest.approx(m, rel=1e-9)
    assert mp.inertia[2, 2] == pytest.approx(izz, rel=1e-8)
    # About x: walls along y (2 plates a x c at y = +-bm/2) and walls along x (2 plates b x c).
    ixx = RHO * t * c * (2 * am * (bm**2 / 4 + c**2 / 12) + 2 * bm * (bm**2 / 12 + c**2 / 12))
    assert mp.inertia[0, 0] == pytest.approx(ixx, rel=1e-8)


def test_sphere_closed_form():
    r = 0.2
    mp = mass_properties(make(kind="sphere", radius=r, xyz=[1, 2, 3], rpy=[0.3, 0.2, 0.1]))
    m = RHO * 4 / 3 * PI * r**3
    assert_props(mp, m, [1, 2, 3], np.eye(3) * 0.4 * m * r**2, 1e-14)


def test_diameter_keys_equal_radius_keys():
    a = make(kind="tube", outer_diameter=0.25, inner_diameter=0.2, length=1.0)
    b = make(kind="tube", outer_radius=0.125, inner_radius=0.1, length=1.0)
    assert a == b
    assert make(kind="sphere", diameter=0.3) == make(kind="sphere", radius=0.15)
    assert make(kind="cylinder", diameter=0.08, length=0.1).dims == {"radius": 0.04, "length": 0.1}


def test_material_density_and_extra_materials():
    s = shape_from_spec({"kind": "box", "size": [1, 1, 1], "material": "steel"}, where="test")
    assert s.density == MATERIALS["steel"] == 7850.0
    assert mass_properties(s).mass == pytest.approx(7850.0)
    custom = shape_from_spec(
        {"kind": "box", "size": [1, 1, 1], "material": "oak"}, where="t", materials={"oak": 700.0}
    )
    assert custom.density == 700.0 and custom.material == "oak"
    assert set(MATERIALS) == {
        "aluminium_6061",
        "steel",
        "stainless_304",
        "abs",
        "pla",
        "carbon_fibre",
    }


def test_pose_places_com_and_rotates_inertia():
    # A rod along local z, rotated by pitch 90 deg, lies along x of the link frame.
    rod = make(kind="cylinder", radius=0.01, length=1.0, xyz=[0.5, 0, 0], rpy=[0, PI / 2, 0])
    mp = mass_properties(rod)
    np.testing.assert_array_equal(mp.com, [0.5, 0, 0])
    assert mp.inertia[0, 0] == pytest.approx(mp.mass * 0.01**2 / 2, rel=1e-12)
    assert mp.inertia[1, 1] == pytest.approx(mp.inertia[2, 2], rel=1e-12)
    assert mp.inertia[1, 1] == pytest.approx(mp.mass * (3 * 0.01**2 + 1) / 12, rel=1e-12)


def test_combine_two_halves_equal_whole():
    whole = mass_properties(make(kind="box", size=[0.2, 0.3, 0.4], xyz=[0.1, -0.2, 0.3]))
    halves = [
        mass_properties(make(kind="box", size=[0.2, 0.3, 0.2], xyz=[0.1, -0.2, 0.3 + dz]))
        for dz in (-0.1, 0.1)
    ]
    c = combine(halves)
    assert_props(c, whole.mass, whole.com, whole.inertia, 1e-13)


def test_combine_point_masses_parallel_axis():
    # Two tiny spheres of mass m at +-d on x: I about the centre = 2 m d^2 about y and z.
    parts = [MassProperties(mass=2.0, com=[d, 0, 0], inertia=np.zeros((3, 3))) for d in (-0.5, 0.5)]
    c = combine(parts)
    assert c.mass == 4.0
    np.testing.assert_array_equal(c.com, [0, 0, 0])
    np.testing.assert_allclose(c.inertia, np.diag([0.0, 1.0, 1.0]), atol=1e-15)


def test_link_mass_properties_skips_non_inertial():
    a = make(kind="box", size=[0.1, 0.1, 0.1])
    b = shape_from_spec(
        {"kind": "sphere", "radius": 5.0, "xyz": [9, 9, 9], "inertial": False}, where="t"
    )
    assert link_mass_properties([a, b]) == mass_properties(a)
    with pytest.raises(ModelError, match="link\\[3\\].*inertial"):
        link_mass_properties([b], where="link[3]")
    with pytest.raises(ModelError, match="no material or density"):
        mass_properties(b)
    with pytest.raises(ModelError, match="at least one part"):
        combine([])


def test_rpy_to_matrix_is_rz_ry_rx():
    r, p, y = 0.3, -1.1, 2.4
    np.testing.assert_allclose(
        rpy_to_matrix([r, p, y]), rot_z(y) @ rot_y(p) @ rot_x(r), rtol=0, atol=1e-15
    )
    np.testing.assert_allclose(rpy_to_matrix([0, PI / 2, 0]) @ [0, 0, 1], [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(matrix_to_rpy(rpy_to_matrix([r, p, y])), [r, p, y], atol=1e-14)
    with pytest.raises(ShapeError):
        rpy_to_matrix([0, 0])
    with pytest.raises(ShapeError):
        rpy_to_matrix([0, 0, math.nan])


def test_values_are_frozen_and_hashable():
    s = make(kind="box", size=[0.1, 0.2, 0.3], xyz=[1, 2, 3])
    assert not s.pose.flags.writeable
    with pytest.raises(ValueError):
        s.pose[0, 3] = 5.0
    assert hash(s) == hash(make(kind="box", size=[0.1, 0.2, 0.3], xyz=[1, 2, 3]))
    mp = mass_properties(s)
    assert not mp.inertia.flags.writeable and not mp.com.flags.writeable
    assert mp == mass_properties(s) and hash(mp) == hash(mass_properties(s))


def test_shape_constructed_directly():
    pose = np.eye(4)
    pose[:3, :3] = rot_z(0.5) @ rot_x(0.2)
    pose[:3, 3] = [0.1, 0.2, 0.3]
    s = Shape("box", {"size": (0.1, 0.2, 0.3)}, pose, material="pla")
    assert s.density == 1240.0
    np.testing.assert_allclose(s.pose, pose, atol=1e-15)
    assert shape_from_spec(s.to_spec(), where="t") == s
    bad = pose.copy()
    bad[:3, :3] *= 1.01
    with pytest.raises(ShapeError, match="rotation"):
        Shape("box", {"size": (0.1, 0.2, 0.3)}, bad, density=1.0)
    with pytest.raises(ShapeError, match="shape"):
        Shape("box", {"size": (0.1, 0.2, 0.3)}, np.eye(3), density=1.0)
    with pytest.raises(ModelError, match="kind"):
        Shape("cone", {"radius": 1.0}, np.eye(4), density=1.0)
    with pytest.raises(ModelError, match="radius"):
        Shape("cylinder", {"radius": -1.0, "length": 1.0}, np.eye(4), density=1.0)
    with pytest.raises(ModelError, match="inner_radius"):
        Shape("tube", {"outer_radius": 1, "inner_radius": 1, "length": 1}, np.eye(4), density=1.0)
    with pytest.raises(ModelError, match="material or a density"):
        Shape("sphere", {"radius": 1.0}, np.eye(4))


# --------------------------------------------------------------------------------------------------
# Against trimesh
# --------------------------------------------------------------------------------------------------


def polygon_prism(radius: float, length: float, n: int, rho: float) -> tuple[float, np.ndarray]:
    """Exact mass and centred inertia of a prism over the regular n-gon inscribed in a circle.

    The n-gon is n triangles (0, p_i, p_i+1) with |p| = r and apex angle th = 2 pi / n. A triangle
    with a vertex at the origin has polar moment (A / 6)(p1.p1 + p2.p2 + p1.p2), so the polygon has
    area A = n r^2 sin(th) / 2 and polar moment J = n r^4 sin(th) (2 + cos(th)) / 12; for n >= 3 its
    second moment is isotropic, J/2 about each in-plane axis.
    """
    th = 2 * PI / n
    area = n * radius**2 * math.sin(th) / 2
    polar = n * radius**4 * math.sin(th) * (2 + math.cos(th)) / 12
    m = rho * area * length
    ixx = rho * length * polar / 2 + m * length**2 / 12
    return m, np.diag([ixx, ixx, rho * length * polar])


@pytest.mark.parametrize(
    "spec",
    [
        {"kind": "box", "size": [0.1, 0.2, 0.3]},
        {"kind": "box", "size": [0.6, 0.6, 0.02], "xyz": [0, 0, -0.99], "rpy": [0.1, 0.2, 0.3]},
        {"kind": "hollow_box", "size": [0.1, 0.1, 0.41], "wall": 0.005},
        {"kind": "hollow_box", "size": [0.3, 0.12, 0.2], "wall": 0.05, "rpy": [1, -2, 3]},
    ],
)
def test_boxes_match_trimesh_exactly(spec):
    shape = make(**{"xyz": [0.3, -0.2, 0.1], **spec})
    m, c, inertia = trimesh_props(shape)
    assert_props(mass_properties(shape), m, c, inertia, 1e-9)


@pytest.mark.parametrize("n", [3, 7, 48, 256])
def test_round_meshes_are_exact_inscribed_polygon_prisms(n):
    # shape_mesh of a cylinder and a tube is the inscribed n-gon prism: trimesh must give the exact
    # polygon-prism values to rounding (1e-9).
    r2, r1, length = 0.15, 0.125, 0.4
    cyl = make(kind="cylinder", radius=r2, length=length)
    m, c, inertia = trimesh_props(cyl, n)
    m_ex, i_ex = polygon_prism(r2, length, n, RHO)
    assert m == pytest.approx(m_ex, rel=1e-9)
    np.testing.assert_allclose(c, 0, atol=1e-12)
    np.testing.assert_allclose(inertia, i_ex, rtol=0, atol=1e-9 * i_ex.max())

    tube = make(kind="tube", outer_radius=r2, inner_radius=r1, length=length)
    m, c, inertia = trimesh_props(tube, n)
    m_out, i_out = polygon_prism(r2, length, n, RHO)
    m_in, i_in = polygon_prism(r1, length, n, RHO)
    assert m == pytest.approx(m_out - m_in, rel=1e-9)
    np.testing.assert_allclose(inertia, i_out - i_in, rtol=0, atol=1e-9 * i_out.max())


@pytest.mark.parametrize(
    "spec",
    [
        {"kind": "cylinder", "radius": 0.1, "length": 0.5},
        {"kind": "cylinder", "radius": 0.04, "length": 0.1, "rpy": [-PI / 2, 0, 0]},
        {"kind": "tube", "outer_radius": 0.125, "inner_radius": 0.1, "length": 1.0},
        {"kind": "tube", "outer_radius": 0.15, "inner_radius": 0.125, "length": 0.1},
        {"kind": "sphere", "radius": 0.2},
    ],
)
def test_round_shapes_match_trimesh_within_polygon_error(spec):
    # The inscribed n-gon lacks a fraction 1 - sin(th)/th ~ th^2/6 of the circle's area and about
    # th^2/3 of its polar moment (th = 2 pi / n): at n = 256 that is 1e-4 and 2e-4, so th^2/2 bounds
    # both. The UV sphere has the same step in both angles and its error is below 2 th^2.
    n = 256
    th = 2 * PI / n
    rtol = 2 * th**2 if spec["kind"] == "sphere" else th**2 / 2
    shape = make(**spec, xyz=[0.2, 0.1, -0.3])
    m, c, inertia = trimesh_props(shape, n)
    mp = mass_properties(shape)
    assert_props(mp, m, c, inertia, rtol)
    # The polygon lies inside the circle, so the mesh always has less mass.
    assert m < mp.mass


@pytest.mark.parametrize("kind", sorted(KINDS))
@pytest.mark.parametrize("segments", [3, 4, 48])
def test_meshes_are_closed_and_outward(kind, segments):
    spec = {
        "cylinder": {"radius": 0.1, "length": 0.3},
        "tube": {"outer_radius": 0.1, "inner_radius": 0.05, "length": 0.3},
        "box": {"size": [0.1, 0.2, 0.3]},
        "hollow_box": {"size": [0.1, 0.2, 0.3], "wall": 0.01},
        "sphere": {"radius": 0.1},
    }[kind]
    v, f = shape_mesh(make(kind=kind, **spec, xyz=[1, 2, 3], rpy=[0.4, 0.5, 0.6]), segments)
    assert v.dtype == np.float64 and v.ndim == 2 and v.shape[1] == 3
    assert f.dtype == np.int64 and f.ndim == 2 and f.shape[1] == 3
    mesh = trimesh.Trimesh(v, f, process=False)
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.is_volume
    assert mesh.volume > 0  # outward normals
    assert len(np.unique(v.round(12), axis=0)) == len(v)  # no duplicate vertices
    genus = 1 if kind in ("tube", "hollow_box") else 0
    assert mesh.euler_number == 2 - 2 * genus


def test_shape_mesh_rejects_bad_segments():
    s = make(kind="sphere", radius=1.0)
    for bad in (2, 0, 3.5, True):
        with pytest.raises(ArgumentError, match="segments"):
            shape_mesh(s, bad)


# --------------------------------------------------------------------------------------------------
# Property tests
# --------------------------------------------------------------------------------------------------

DIM = st.floats(0.01, 1.0)
FRACTION = st.floats(0.05, 0.95)
COORD = st.floats(-2.0, 2.0)
ANGLE = st.floats(-4.0, 4.0)  # beyond +-pi on purpose: the spec keeps the angles it was given


@st.composite
def specs(draw, kinds=tuple(KINDS), diameters=True):
    """A random valid shape spec (SI keys)."""
    kind = draw(st.sampled_from(kinds))
    spec: dict[str, Any] = {"kind": kind}
    if kind == "cylinder":
        spec.update(radius=draw(DIM), length=draw(DIM))
    elif kind == "tube":
        r2 = draw(DIM)
        spec.update(outer_radius=r2, inner_radius=r2 * draw(FRACTION), length=draw(DIM))
    elif kind == "box":
        spec.update(size=[draw(DIM), draw(DIM), draw(DIM)])
    elif kind == "hollow_box":
        size = [draw(DIM), draw(DIM), draw(DIM)]
        spec.update(size=size, wall=draw(FRACTION) * min(size[:2]) / 2)
    else:
        spec.update(radius=draw(DIM))
    if diameters and draw(st.booleans()):
        for key in ("radius", "outer_radius", "inner_radius"):
            if key in spec:
                spec[key.replace("radius", "diameter")] = 2 * spec.pop(key)
    spec["xyz"] = [draw(COORD) for _ in range(3)]
    spec["rpy"] = [draw(ANGLE) for _ in range(3)]
    if draw(st.booleans()):
        spec["material"] = draw(st.sampled_from(sorted(MATERIALS)))
    else:
        spec["density"] = draw(st.floats(100.0, 20000.0))
    return spec


def build(spec: dict[str, Any]) -> Shape:
    return shape_from_spec(spec, where="prop")


@settings(max_examples=60, deadline=None)
@given(st.lists(specs(kinds=("box", "hollow_box"), diameters=False), min_size=1, max_size=4))
def test_combine_equals_trimesh_of_disjoint_boxes(parts):
    # Boxes mesh exactly, so combine() must match trimesh of the union to rounding.
    shapes = []
    for k, spec in enumerate(parts):
        spec = dict(spec, density=RHO, xyz=[spec["xyz"][0] + 6.0 * k, *spec["xyz"][1:]])
        spec.pop("material", None)
        shapes.append(build(spec))
    meshes = [trimesh.Trimesh(*shape_mesh(s), process=False) for s in shapes]
    union = trimesh.util.concatenate(meshes)
    union.density = RHO
    c = combine(mass_properties(s) for s in shapes)
    scale = np.abs(union.moment_inertia).max()
    assert c.mass == pytest.approx(union.mass, rel=1e-9)
    np.testing.assert_allclose(c.com, union.center_mass, rtol=0, atol=1e-9 * 10)
    np.testing.assert_allclose(c.inertia, union.moment_inertia, rtol=0, atol=1e-9 * scale)


@pytest.mark.slow
@settings(max_examples=40, deadline=None)
@given(st.lists(specs(diameters=False), min_size=1, max_size=4))
def test_combine_equals_trimesh_of_disjoint_shapes(parts):
    # Any kinds, meshed with 512 segments: every part's mesh is within th^2/2 (sphere 2 th^2) of the
    # exact solid, and so is their union, compared against the inertia's largest entry.
    n = 512
    th = 2 * PI / n
    shapes = []
    for k, spec in enumerate(parts):
        spec = dict(spec, density=RHO, xyz=[spec["xyz"][0] + 6.0 * k, *spec["xyz"][1:]])
        spec.pop("material", None)
        shapes.append(build(spec))
    union = trimesh.util.concatenate(
        [trimesh.Trimesh(*shape_mesh(s, n), process=False) for s in shapes]
    )
    union.density = RHO
    c = combine(mass_properties(s) for s in shapes)
    rtol = 2 * th**2
    assert c.mass == pytest.approx(union.mass, rel=rtol)
    np.testing.assert_allclose(c.com, union.center_mass, rtol=0, atol=rtol * 20)
    scale = np.abs(c.inertia).max()
    np.testing.assert_allclose(c.inertia, union.moment_inertia, rtol=0, atol=rtol * scale)


@settings(max_examples=200, deadline=None)
@given(st.lists(specs(), min_size=1, max_size=4))
def test_inertia_is_symmetric_positive_definite_and_meets_triangle_inequality(parts):
    for mp in [mass_properties(build(s)) for s in parts] + [
        combine(mass_properties(build(s)) for s in parts)
    ]:
        assert mp.mass > 0
        np.testing.assert_array_equal(mp.inertia, mp.inertia.T)
        lam = np.linalg.eigvalsh(mp.inertia)
        assert lam[0] > 0
        assert lam[0] + lam[1] >= lam[2] * (1 - 1e-12)


@settings(max_examples=200, deadline=None)
@given(specs())
def test_rotation_rotates_inertia_and_mass_is_pose_free(spec):
    shape = build(spec)
    at_origin = build(dict(spec, xyz=[0, 0, 0], rpy=[0, 0, 0]))
    mp, mp0 = mass_properties(shape), mass_properties(at_origin)
    r = rot_z(spec["rpy"][2]) @ rot_y(spec["rpy"][1]) @ rot_x(spec["rpy"][0])
    assert mp.mass == mp0.mass
    np.testing.assert_array_equal(mp.com, spec["xyz"])
    scale = np.abs(mp0.inertia).max()
    np.testing.assert_allclose(mp.inertia, r @ mp0.inertia @ r.T, rtol=0, atol=1e-13 * scale)
    # The principal moments do not depend on the pose.
    np.testing.assert_allclose(
        np.linalg.eigvalsh(mp.inertia), np.linalg.eigvalsh(mp0.inertia), atol=1e-13 * scale
    )


@settings(max_examples=300, deadline=None)
@given(specs(), st.booleans())
def test_spec_round_trip_is_exact(spec, inertial):
    if not inertial:
        spec = dict(spec, inertial=False)
    shape = build(spec)
    out = shape.to_spec()
    assert set(out) <= {"kind", *KINDS[shape.kind], "xyz", "rpy", "material", "density", "inertial"}
    assert ("inertial" in out) == (not inertial)
    again = build(out)
    assert again == shape and hash(again) == hash(shape)
    assert again.to_spec() == out
    np.testing.assert_array_equal(out["rpy"], spec["rpy"])


@settings(max_examples=200, deadline=None)
@given(specs(), st.floats(-PI / 2, PI / 2), st.sampled_from([0.0, 1e-9, -1e-9, 1e-6]))
def test_direct_pose_round_trip_is_exact(spec, pitch, near):
    # A shape made from a pose matrix (not angles), including poses at and near gimbal lock.
    base = build(spec)
    pose = np.eye(4)
    angle = PI / 2 + near if abs(pitch) > 1.5 else pitch
    pose[:3, :3] = rot_z(0.7) @ rot_y(angle) @ rot_x(-0.4)
    pose[:3, 3] = spec["xyz"]
    shape = Shape(base.kind, base.dims, pose, base.density, base.material, base.inertial)
    np.testing.assert_allclose(shape.pose, pose, rtol=0, atol=1e-12)
    assert build(shape.to_spec()) == shape


# --------------------------------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------------------------------

GOOD = {"kind": "tube", "outer_radius": 0.15, "inner_radius": 0.125, "length": 0.1, "density": 1.0}
WHERE = "prrr.toml: link[1].shape[0]"


def edit(base: dict[str, Any], **changes: Any) -> dict[str, Any]:
    out = dict(base)
    for k, v in changes.items():
        if v is ...:
            out.pop(k)
        else:
            out[k] = v
    return out


BAD = [
    # (spec, exception, words the message must contain)
    (edit(GOOD, kind="tub"), ParseError, ["kind", "did you mean 'tube'"]),
    (edit(GOOD, kind=3), ParseError, ["kind", "string", "int"]),
    (edit(GOOD, kind=...), ParseError, ["kind", "missing"]),
    (edit(GOOD, lenght=0.1), ParseError, ["lenght", "did you mean 'length'"]),
    (edit(GOOD, length_mm=100), ParseError, ["length_mm", "did you mean 'length'"]),
    (edit(GOOD, wall=0.01), ParseError, ["wall", "hollow_box"]),
    (edit(GOOD, length=...), ParseError, ["length", "missing"]),
    (edit(GOOD, inner_radius=...), ParseError, ["inner_radius", "inner_diameter", "missing"]),
    (edit(GOOD, length="0.1"), ParseError, ["length", "expected a number", "str"]),
    (edit(GOOD, length=True), ParseError, ["length", "expected a number", "bool"]),
    (edit(GOOD, length=math.nan), ParseError, ["length", "finite", "nan"]),
    (edit(GOOD, outer_radius=math.inf), ParseError, ["outer_radius", "finite", "inf"]),
    (edit(GOOD, xyz=[0, 0]), ParseError, ["xyz", "3 numbers", "2 values"]),
    (edit(GOOD, xyz="0 0 0"), ParseError, ["xyz", "3 numbers", "str"]),
    (edit(GOOD, rpy=[0, math.nan, 0]), ParseError, ["rpy[1]", "finite"]),
    (edit(GOOD, inertial="yes"), ParseError, ["inertial", "true or false"]),
    (edit(GOOD, density=math.inf), ParseError, ["density", "finite"]),
    (edit(GOOD, length=0.0), ModelError, ["length", "positive", "0.0"]),
    (edit(GOOD, length=-1.0), ModelError, ["length", "positive", "-1.0"]),
    (edit(GOOD, density=0.0), ModelError, ["density", "positive"]),
    (edit(GOOD, inner_radius=0.15), ModelError, ["inner_radius", "less than outer_radius"]),
    (edit(GOOD, inner_radius=0.2), ModelError, ["inner_radius", "0.2", "0.15"]),
    (
        edit(GOOD, outer_radius=..., inner_radius=..., outer_diameter=0.25, inner_diameter=0.3),
        ModelError,
        ["inner_diameter", "less than outer_diameter", "0.25", "0.3"],
    ),
    (edit(GOOD, outer_diameter=0.3), ParseError, ["outer_radius", "outer_diameter", "not both"]),
    (edit(GOOD, material="steel"), ParseError, ["material", "density", "not both"]),
    (
        edit(GOOD, density=..., material="aluminum_6061"),
        ParseError,
        ["did you mean 'aluminium_6061'"],
    ),
    (edit(GOOD, density=..., material=7850), ParseError, ["material", "name", "int"]),
    (edit(GOOD, density=...), ParseError, ["material", "missing", "density"]),
    ({"kind": "box", "size": [0.1, 0.1], "density": 1}, ParseError, ["size", "3 numbers"]),
    ({"kind": "box", "size": [0.1, 0.0, 1], "density": 1}, ModelError, ["size[1]", "positive"]),
    ({"kind": "box", "size": 0.1, "density": 1}, ParseError, ["size", "3 numbers", "float"]),
    (
        {"kind": "hollow_box", "size": [0.1, 0.08, 1], "wall": 0.04, "density": 1},
        ModelError,
        ["wall", "0.04", "too thick", "box"],
    ),
    ({"kind": "hollow_box", "size": [0.1, 0.1, 1], "density": 1}, ParseError, ["wall", "missing"]),
    (
        {"kind": "cylinder", "radius": 0.1, "diameter": 0.2, "length": 1, "density": 1},
        ParseError,
        ["radius", "diameter", "not both"],
    ),
    (
        {"kind": "sphere", "radius": 0.1, "length": 1, "density": 1},
        ParseError,
        ["length", "does not apply", "sphere"],
    ),
]


@pytest.mark.parametrize(("spec", "exc", "words"), BAD)
def test_bad_specs_raise_with_key_and_location(spec, exc, words):
    with pytest.raises(exc) as info:
        shape_from_spec(spec, where=WHERE)
    msg = str(info.value)
    assert msg.startswith(WHERE), msg
    for word in words:
        assert word in msg, (word, msg)
    assert isinstance(info.value, ValueError)


def test_bad_spec_not_a_table():
    with pytest.raises(ParseError, match="expected a table"):
        shape_from_spec([1, 2, 3], where=WHERE)  # type: ignore[arg-type]


def test_non_inertial_shape_needs_no_material():
    s = shape_from_spec({"kind": "sphere", "radius": 0.1, "inertial": False}, where=WHERE)
    assert s.density is None and s.material is None and not s.inertial
    assert s.to_spec() == {
        "kind": "sphere",
        "radius": 0.1,
        "xyz": [0.0, 0.0, 0.0],
        "rpy": [0.0, 0.0, 0.0],
        "inertial": False,
    }


# --------------------------------------------------------------------------------------------------
# The bundled PRRR model
# --------------------------------------------------------------------------------------------------


def to_si(value: Any) -> Any:
    """Convert a parsed TOML table's ``_mm`` keys to metres and ``_deg`` keys to radians."""
    if isinstance(value, dict):
        out = {}
        for key, v in value.items():
            if key.endswith("_mm"):
                out[key[:-3]] = _scale(v, lambda x: x / 1000)
            elif key.endswith("_deg"):
                out[key[:-4]] = _scale(v, math.radians)
            else:
                out[key] = to_si(v)
        return out
    if isinstance(value, list):
        return [to_si(v) for v in value]
    return value


def _scale(v: Any, f: Any) -> Any:
    return [_scale(x, f) for x in v] if isinstance(v, list) else f(v)


@pytest.fixture(scope="module")
def prrr() -> dict[str, Any]:
    with open(PRRR, "rb") as fh:
        return to_si(tomllib.load(fh))


@pytest.fixture(scope="module")
def prrr_links(prrr) -> list[MassProperties]:
    return [
        link_mass_properties(
            [shape_from_spec(s, where=f"link[{i}].shape[{k}]") for k, s in enumerate(link["shape"])]
        )
        for i, link in enumerate(prrr["link"])
    ]


def test_prrr_masses_by_hand(prrr, prrr_links):
    names = [link["name"] for link in prrr["link"]]
    assert names == ["sleeve", "arm", "forearm", "end_effector"]
    rho = 2700.0
    # Sleeve: tube OD 250, ID 200, 1000 long: rho pi (0.125^2 - 0.1^2) 1.0 = 47.713 kg, CoM 0.5 m
    # below frame 1 (the sleeve's top).
    sleeve = rho * PI * (0.125**2 - 0.1**2) * 1.0
    assert sleeve == pytest.approx(47.713, abs=1e-3)
    assert prrr_links[0].mass == pytest.approx(sleeve, rel=1e-12)
    np.testing.assert_allclose(prrr_links[0].com, [0, 0, -0.5], atol=1e-15)
    # Arm: ring OD 300, ID 250, 100 tall (rho pi (0.15^2 - 0.125^2) 0.1 = 5.832 kg), beam
    # 100 x 100 x 5 over 310 mm (rho (0.1^2 - 0.09^2) 0.31 = 1.590 kg), hub 80 x 100
    # (rho pi 0.04^2 0.1 = 1.357 kg).
    ring = rho * PI * (0.15**2 - 0.125**2) * 0.1
    beam = rho * (0.1**2 - 0.09**2) * 0.31
    hub = rho * PI * 0.04**2 * 0.1
    assert ring == pytest.approx(5.832, abs=1e-3)
    arm_shapes = [shape_from_spec(s, where="arm") for s in prrr["link"][1]["shape"]]
    assert mass_properties(arm_shapes[0]).mass == pytest.approx(ring, rel=1e-12)
    assert prrr_links[1].mass == pytest.approx(ring + beam + hub, rel=1e-12)
    arm_com_x = (beam * 0.305 + hub * 0.5) / (ring + beam + hub)
    np.testing.assert_allclose(prrr_links[1].com, [arm_com_x, 0, 0], atol=1e-15)
    # Forearm: beam over 410 mm and hub 80 x 50; end effector: beams over 450 and 350 mm.
    forearm = rho * (0.1**2 - 0.09**2) * 0.41 + rho * PI * 0.04**2 * 0.05
    assert prrr_links[2].mass == pytest.approx(forearm, rel=1e-12)
    effector = rho * (0.1**2 - 0.09**2) * (0.45 + 0.35)
    assert prrr_links[3].mass == pytest.approx(effector, rel=1e-12)
    # Each link's inertia is physical.
    for mp in prrr_links:
        lam = np.linalg.eigvalsh(mp.inertia)
        assert lam[0] > 0 and lam[0] + lam[1] >= lam[2]


def test_prrr_base_shapes(prrr):
    shapes = [shape_from_spec(s, where="base_shape") for s in prrr["base_shape"]]
    column = mass_properties(shapes[0])
    assert shapes[0].kind == "cylinder" and shapes[0].dims == {"radius": 0.1, "length": 1.0}
    # The column spans z0 = -1.0 .. 0.
    v, _ = shape_mesh(shapes[0])
    assert v[:, 2].min() == pytest.approx(-1.0) and v[:, 2].max() == pytest.approx(0.0, abs=1e-15)
    assert column.mass == pytest.approx(2700 * PI * 0.1**2 * 1.0, rel=1e-12)
    assert all(s.inertial for s in shapes[:1]) and not any(s.inertial for s in shapes[1:])


def _dh_modified(alpha: float, a: float, theta: float, d: float) -> np.ndarray:
    """Craig's T_{i-1,i} = RotX(alpha) TransX(a) RotZ(theta) TransZ(d)."""
    t = np.eye(4)
    t[:3, :3] = rot_x(alpha) @ rot_z(theta)
    t[:3, 3] = [a, -math.sin(alpha) * d, math.cos(alpha) * d]
    return t


def _gravity_loads(prrr, links, q) -> np.ndarray:
    """Static joint loads |dV/dq| from the links' CoMs, by the Jacobian columns of each joint."""
    g = np.array(prrr["gravity"])
    frames, t = [], np.eye(4)
    for i, j in enumerate(prrr["joint"]):
        rev = j["type"] == "revolute"
        t = t @ _dh_modified(j["alpha"], j["a"], j["theta"] + q[i] * rev, j["d"] + q[i] * (not rev))
        frames.append(t)
    tau = np.zeros(4)
    for i, ti in enumerate(frames):
        z, o = ti[:3, 2], ti[:3, 3]
        for k in range(i, 4):
            c = frames[k][:3, :3] @ links[k].com + frames[k][:3, 3]
            col = z if prrr["joint"][i]["type"] == "prismatic" else np.cross(z, c - o)
            tau[i] -= col @ (links[k].mass * g)
    return tau


@pytest.mark.slow
def test_prrr_effort_limits_cover_twice_the_static_loads(prrr, prrr_links):
    joints = prrr["joint"]
    lo3, hi3 = joints[2]["limits"]
    lo4, hi4 = joints[3]["limits"]
    worst = np.zeros(4)
    for t3 in np.linspace(lo3, hi3, 151):
        for t4 in np.linspace(lo4, hi4, 121):
            worst = np.maximum(worst, np.abs(_gravity_loads(prrr, prrr_links, [0.3, 0.5, t3, t4])))
    # The worst-case loads stated in prrr.toml.
    assert worst[0] == pytest.approx(621.7, abs=0.05)
    assert worst[1] == pytest.approx(0.0, abs=1e-9)
    assert worst[2] == pytest.approx(42.3, abs=0.05)
    assert worst[3] == pytest.approx(2.20, abs=0.005)
    effort = np.array([j["effort_limit"] for j in joints])
    assert np.all(effort[[0, 2, 3]] >= 2 * worst[[0, 2, 3]])
    assert effort[1] > 0
