"""The robot description: :class:`Robot` (joints, links, limits, poses, gains, and the calls into the
compiled core), its parts (:class:`Joint`, :class:`Link`, :class:`DHRow`), and mass properties from
geometry (:mod:`armlab.model.design`).
"""

from armlab.model.parts import DHRow, Joint, Link, pose_matrix, rpy_of
from armlab.model.robot import Robot

__all__ = ["DHRow", "Joint", "Link", "Robot", "pose_matrix", "rpy_of"]
