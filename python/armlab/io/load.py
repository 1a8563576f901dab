"""Opening and saving robots: the bundled models by name, armlab's TOML model files and URDF files
(:func:`load`), and writing a robot to any of the formats armlab writes (:func:`save`).

>>> import armlab
>>> armlab.bundled_models()
['planar2r', 'prrr', 'puma560', 'scara']
>>> armlab.load("prrr").n
4
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from armlab.errors import ArgumentError, ParseError, did_you_mean
from armlab.io import toml
from armlab.model.robot import Robot

__all__ = ["MODELS_DIR", "bundled_models", "load", "save"]

#: Where the bundled model files live (package data).
MODELS_DIR = Path(__file__).resolve().parents[1] / "models"


def bundled_models() -> list[str]:
    """Names of the models shipped with armlab (``armlab.load(name)`` loads one)."""
    return sorted(p.stem for p in MODELS_DIR.glob("*.toml"))


def load(name_or_path: str | Path, *, tip: str | None = None, root: str | None = None) -> Robot:
    """A robot: a bundled model by name (``"prrr"``, see :func:`bundled_models`), a ``.toml`` model
    file (``docs/model-format.md``), or a ``.urdf`` (a chain or a tree). For a URDF, ``tip`` names
    the link whose frame is the tool (default: the tip of a chain, else the last link of the
    longest chain from the root) and ``root`` the link whose subtree is the robot (default: the
    file's root). Raises :class:`~armlab.ParseError` or :class:`~armlab.ModelError` naming the file,
    the key and the problem."""
    p = Path(name_or_path)
    if p.suffix.lower() == ".urdf":
        from armlab.io import urdf

        return urdf.load_urdf(p, tip=tip, root=root)
    if tip is not None or root is not None:
        raise ArgumentError(
            "load: tip= and root= choose the tool and the root of a URDF tree; for another model "
            "use robot.subtree(tip)"
        )
    if p.suffix == "" and not p.exists():
        candidate = MODELS_DIR / f"{name_or_path}.toml"
        if not candidate.exists():
            names = bundled_models()
            hint = did_you_mean(str(name_or_path), names)
            raise ParseError(
                f"no bundled model named {str(name_or_path)!r}{hint}; bundled models: {names} "
                "(or pass a path to a .toml or .urdf file)"
            )
        p = candidate
    if not p.exists():
        raise ParseError(f"{p}: no such file")
    return toml.load_file(p)


def save(robot: Robot, path: str | Path, **options: Any) -> Path:
    """Writes ``robot`` to ``path`` in the format its suffix names, creating missing parent folders:
    ``.toml`` (armlab's model file, SI keys; :func:`load` reads it back to an equal robot), ``.urdf``
    (:func:`armlab.io.urdf.write_urdf`) or ``.xml`` (MuJoCo MJCF, :func:`armlab.io.mjcf.write_mjcf``).
    ``options`` go to the URDF or MJCF writer. Returns ``path``."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".toml":
        if options:
            raise ArgumentError(f"save: a .toml file takes no options, got {sorted(options)}")
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(toml.dumps(robot))
        return path
    if suffix == ".urdf":
        from armlab.io import urdf

        urdf.write_urdf(robot, path, **options)
        return path
    if suffix == ".xml":
        from armlab.io import mjcf

        return mjcf.write_mjcf(robot, path, **options)
    raise ArgumentError(
        f"save: expected a path ending in .toml, .urdf or .xml (MJCF), got {str(path)!r}"
    )
