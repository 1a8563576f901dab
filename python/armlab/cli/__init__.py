"""The ``armlab`` command: :data:`app` (a Typer application) and :func:`main`, with one module per
command group (:mod:`~armlab.cli.app` builds the app from them; :mod:`~armlab.cli._common` holds what
they share).
"""

from armlab.cli.app import app, main

__all__ = ["app", "main"]
