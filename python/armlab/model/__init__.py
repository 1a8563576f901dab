"""The robot description: :class:`Robot` (joints, links, limits, poses, gains, and the calls into the
compiled core), its parts (:class:`Joint`, :class:`Link`, :class:`DHRow`), and mass properties from
geometry (:mod:`armlab.model.design`).

The modules: :mod:`~armlab.model.robot` (the class), :mod:`~armlab.model.parts` (DH rows, joints,
links, their checks, SE(3) helpers), :mod:`~armlab.model.compiled` (the methods that are the core's),
:mod:`~armlab.model.convert` (the other DH convention), :mod:`~armlab.model.description` (the
description as data) and :mod:`~armlab.model.design`.
"""

from armlab.model.parts import DHRow, Joint, Link, pose_matrix, rpy_of
from armlab.model.robot import Robot

__all__ = ["DHRow", "Joint", "Link", "Robot", "pose_matrix", "rpy_of"]
