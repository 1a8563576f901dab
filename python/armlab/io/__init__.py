"""Robots in and out of files: :func:`load` (bundled names, armlab's TOML model files, URDF) and
:func:`save`; the formats themselves in :mod:`armlab.io.toml`, :mod:`armlab.io.urdf` (export and
import) and :mod:`armlab.io.mjcf` (MuJoCo MJCF export). They read the model description only (joints,
links, shapes).

>>> import armlab
>>> from armlab.io import to_urdf, load_urdf, to_mjcf
>>> robot = armlab.load("prrr")
>>> load_urdf(to_urdf(robot)).joint_names
('d1', 'theta2', 'theta3', 'theta4')
"""

from armlab.io.load import MODELS_DIR, bundled_models, load, save
from armlab.io.mjcf import to_mjcf, write_mjcf
from armlab.io.urdf import load_urdf, to_urdf, write_urdf

__all__ = [
    "MODELS_DIR",
    "bundled_models",
    "load",
    "load_urdf",
    "save",
    "to_mjcf",
    "to_urdf",
    "write_mjcf",
    "write_urdf",
]
