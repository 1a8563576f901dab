"""A stable short name for JSON-ready data: the sweep id of a results table and the keys of the
caches of parsed robots and workspace volumes.

>>> from armlab.study.digest import digest
>>> digest({"b": 1, "a": [2.0]}) == digest({"a": [2.0], "b": 1})
True
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

__all__ = ["digest"]


def digest(obj: Any) -> str:
    """The SHA-256 hex digest (64 characters) of ``obj`` as JSON with sorted keys (values JSON does
    not know are written with ``str``)."""
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()
