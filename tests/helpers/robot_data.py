"""Files of the installed ``example-robot-data`` package (real arm descriptions as shipped), found
through its distribution's file list, so no path of this machine is written down."""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

import pytest


def erd(relative: str) -> Path:
    """The file ``robots/<relative>`` of example-robot-data (``"panda_description/urdf/panda.urdf"``);
    skips the calling test when the package or the file is not installed."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed")
    for f in dist.files or ():
        if str(f).endswith(f"example-robot-data/robots/{relative}"):
            return Path(dist.locate_file(f))
    pytest.skip(f"example-robot-data has no {relative}")


PANDA = "panda_description/urdf/panda.urdf"
UR5 = "ur_description/urdf/ur5_robot.urdf"
