"""URDF export and import of serial chains: :mod:`~armlab.io.urdf.export` and
:mod:`~armlab.io.urdf.read`, with what they share with MJCF in :mod:`armlab.io._xml`.

>>> import armlab
>>> from armlab.io.urdf import to_urdf, load_urdf
>>> robot = armlab.load("prrr")
>>> again = load_urdf(to_urdf(robot))
>>> bool(abs(again.fk([0.1, 0.2, -0.3, 0.4]) - robot.fk([0.1, 0.2, -0.3, 0.4])).max() < 1e-12)
True

Export (:func:`to_urdf`, :func:`write_urdf`)
============================================

armlab writes joint ``i`` as ``T_{i-1,i}(q) = pre_i Motion_z(q_i + offset_i) post_i``. A URDF joint
rotates (or slides) its child link frame about (along) an axis through that frame's origin, so the
URDF child link of joint ``i`` is armlab's *joint frame* ``i`` (after the motion), and ``post_i`` is
absorbed on both sides:

- joint ``i``: ``<origin>`` = ``post_{i-1} @ pre_i @ Motion_z(offset_i)`` (``post_0`` = identity, the
  offset baked in, so the URDF joint value equals armlab's ``q_i`` and the limits carry over
  unchanged), ``<axis xyz="0 0 1"/>``;
- link ``i``: the inertial (CoM ``post_i @ com``, inertia ``R I R^T`` with ``R`` the rotation of
  ``post_i``, written with ``rpy="0 0 0"``) and the shapes (``post_i @ shape.pose``) are expressed in
  the joint frame;
- a fixed joint ``tool_joint`` to an empty link ``tool`` at ``post_n @ robot.tool``: the tool point.

For the modified DH convention ``post`` is the identity and the URDF link frames are armlab's link
frames. The link ``base`` is frame 0; it carries ``robot.base_shapes``. With ``world=True`` (default)
an empty root link ``world`` and a fixed joint ``world_joint`` with ``<origin>`` = ``robot.base`` place
frame 0 in the world (this is how :func:`load_urdf` reads ``robot.base`` back); with ``world=False``
the root is ``base`` and ``robot.base`` is not written. URDF has no gravity; ``robot.gravity_vector`` is only
noted in a comment.

Limits: revolute joints with both limits infinite become ``continuous``. urdfdom (and so Pinocchio
and ROS) cannot read ``inf``, so an infinite limit, velocity or effort is written as
``+-1.7976931348623157e308`` (the largest double) and read back as infinite.

Geometry: each shape becomes a ``<visual>`` and an identical ``<collision>``. Cylinders, boxes and
spheres are URDF primitives (same conventions: centred, cylinder along z). Tubes and hollow boxes
have no URDF primitive: with ``mesh_dir`` they are written there as binary STL files of
:func:`armlab.model.design.shape_mesh` (in the shape's own frame; the visual's ``<origin>`` places it); without
``mesh_dir`` :func:`to_urdf` approximates them by their outer cylinder / box, and says so in the
visual's ``name``. :func:`write_urdf` always writes meshes, into ``<stem>_meshes/`` next to the file,
referenced by relative paths.

Numbers are written exactly: the shortest decimal that reads back as the same double (at most 17
significant digits).

Import (:func:`load_urdf`)
==========================

A serial chain (every link has at most one child joint) of ``revolute``, ``continuous``,
``prismatic`` and ``fixed`` joints becomes a ``general`` robot: armlab link frame ``i`` is the URDF
frame of the link moved by the ``i``-th moving joint, the joint's placement and axis (any direction
and sign, normalised; URDF's default is ``1 0 0``) go to ``Joint.xyz``, ``rpy`` and ``axis``, and the
offset is 0. Fixed joints are merged:

- inside the chain, the fixed child's transform goes into the next joint's placement, its inertial
  into the moving link before it (masses add, CoMs average, inertias combine by the parallel-axis
  theorem) and its visuals into that link's shapes;
- after the last moving joint the fixed transforms make ``robot.tool`` (the frame of the last link);
- before the first moving joint they go into the first joint's placement; their visuals become
  ``robot.base_shapes`` and their inertials are dropped (the base does not move).

An empty root link named ``world`` joined to the next link by a fixed joint is read as the world
placement ``robot.base``; gravity is then ``R_base^T (0, 0, -9.81)`` in frame 0 (ROS's z-up world),
else ``(0, 0, -9.81)``. Inertials are read from their ``<origin>`` as ``com = xyz`` and
``inertia = R I R^T``. Box, cylinder and sphere visuals become visual-only shapes; meshes,
``<collision>``, ``<dynamics>``, ``<transmission>`` and other extensions are ignored. If no link has an
inertial, the robot is kinematic only (``robot.has_inertia`` is False). A ``velocity`` or ``effort`` of
0, which some exporters write for "unspecified", is read as no limit.

Rejected, with a :class:`~armlab.ParseError` naming the file and the element: malformed XML, a root
that is not ``<robot>``, missing or non-numeric attributes, ``floating`` and ``planar`` joints,
``<mimic>``, branching trees, several roots, cycles, unknown links, a revolute or prismatic joint
without ``<limit>``. Non-physical values (a negative mass, an inertia that is not positive
definite or breaks the triangle inequality, a moving link without mass in a robot with masses,
``lower >= upper``, a zero axis) raise :class:`~armlab.ModelError`, also naming file and element.
"""

from armlab.io.urdf.export import to_urdf, write_urdf
from armlab.io.urdf.read import load_urdf

__all__ = ["load_urdf", "to_urdf", "write_urdf"]
