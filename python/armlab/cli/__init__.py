"""The ``armlab`` command: :data:`app` (a Typer application) and :func:`main`, with one module per
command group (:mod:`~armlab.cli.app` holds the core commands).
"""

from armlab.cli.app import app, main

__all__ = ["app", "main"]
