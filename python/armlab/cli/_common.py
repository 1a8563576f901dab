"""What every command group of the ``armlab`` command shares: how an error ends a command
(:func:`fail`), how the ROBOT argument becomes a model (:func:`load_robot`), how ``--json`` output is
written (:func:`print_json`), the consoles, and the help strings used by more than one command.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
import typer
from rich.console import Console
from rich.markup import escape

import armlab
from armlab.errors import ArmlabError

__all__ = [
    "EXIT_USAGE",
    "JSON_HELP",
    "ROBOT_HELP",
    "console",
    "err_console",
    "fail",
    "load_robot",
    "print_json",
]

EXIT_USAGE = 2
"""The exit code of a command given bad input (a model that does not load, a bad option value)."""

console = Console(width=max(Console().width, 132))
"""Standard output, at least 132 columns wide so that the tables do not wrap in a narrow terminal."""


def err_console() -> Console:
    """A console on standard error, for errors, warnings and progress bars (so that ``--json``
    output stays clean). Made at each call, so that its colours follow the stream of that moment."""
    return Console(stderr=True)


ROBOT_HELP = (
    "A bundled model name (" + ", ".join(armlab.bundled_models()) + "), an arm of an installed "
    "description package (armlab models lists them) or a .toml/.urdf/.xml (MJCF) path."
)
JSON_HELP = "Print JSON (SI units)."


def fail(msg: str) -> NoReturn:
    """Prints ``error: <msg>`` on standard error and ends the command with exit code 2.

    The message is printed as written (square brackets in it are not read as rich markup)."""
    err_console().print(f"[bold red]error:[/] {escape(msg)}", highlight=False)
    raise typer.Exit(EXIT_USAGE)


def load_robot(robot: str) -> armlab.Robot:
    """The model named by a ROBOT argument: a bundled name or a path (see :func:`armlab.load`).

    An :class:`~armlab.errors.ArmlabError` (unknown name, missing or malformed file) ends the command
    through :func:`fail`."""
    try:
        return armlab.load(robot)
    except ArmlabError as e:
        fail(str(e))


def _to_json(o: Any) -> Any:
    """The JSON form of what :func:`json.dumps` does not know: numpy arrays as (nested) lists,
    numpy scalars as Python numbers, paths as strings."""
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(type(o).__name__)


def print_json(obj: Any) -> None:
    """Writes ``obj`` to standard output as indented JSON and a newline. Non-finite floats are
    written as ``NaN``, ``Infinity`` and ``-Infinity`` (as Python's :mod:`json` reads them)."""
    sys.stdout.write(json.dumps(obj, indent=2, default=_to_json, allow_nan=True) + "\n")
