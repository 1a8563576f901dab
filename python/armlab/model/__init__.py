"""The robot description: :class:`Robot` (joints, links, limits, poses, gains, and the calls into the
compiled core), its parts (:class:`Joint`, :class:`Link`, :class:`DHRow`), and mass properties from
geometry (:mod:`armlab.model.design`).
"""

from armlab.model.robot import DHRow, Joint, Link, Robot, pose_matrix, rpy_of

__all__ = ["DHRow", "Joint", "Link", "Robot", "pose_matrix", "rpy_of"]
