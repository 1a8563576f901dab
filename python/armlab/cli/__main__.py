"""``python -m armlab.cli``: the ``armlab`` command."""

from armlab.cli.app import main

main()
