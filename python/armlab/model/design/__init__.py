"""Link geometry: mass, centre of mass and inertia from geometric primitives and a material.

A link is described by one or more :class:`Shape` objects: a primitive (cylinder, tube, box, hollow
box, sphere) of known dimensions, placed in the link frame by a pose, made of a material of known
density. :func:`mass_properties` gives the mass properties of one shape in closed form,
:func:`combine` adds several with the parallel-axis theorem, and :func:`link_mass_properties` does
both for the inertial shapes of one link. :func:`shape_mesh` gives a closed triangle mesh of a shape
for drawing and for URDF/MJCF export. The modules: :mod:`~armlab.model.design.shapes` (the
primitives, materials and rotations), :mod:`~armlab.model.design.spec` (a shape from its model-file
table), :mod:`~armlab.model.design.mass` and :mod:`~armlab.model.design.mesh`.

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
mesh          ``file``, ``scale``, ``data``                 the triangles of a mesh file
                                                           (:class:`MeshData`), drawn and exported;
                                                           its mass only when asked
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

from armlab.model.design.mass import MassProperties, combine, link_mass_properties, mass_properties
from armlab.model.design.mesh import shape_mesh, simplify_mesh
from armlab.model.design.shapes import (
    KINDS,
    MATERIALS,
    ROLES,
    MeshData,
    Shape,
    matrix_to_rpy,
    rpy_to_matrix,
)
from armlab.model.design.spec import shape_from_spec

__all__ = [
    "MATERIALS",
    "KINDS",
    "ROLES",
    "MassProperties",
    "MeshData",
    "Shape",
    "shape_from_spec",
    "rpy_to_matrix",
    "matrix_to_rpy",
    "mass_properties",
    "combine",
    "link_mass_properties",
    "shape_mesh",
    "simplify_mesh",
]
