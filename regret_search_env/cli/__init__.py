"""The ``regret-search`` command line: one module per sub-command, assembled in ``main``.

:func:`cli_entry` is the console script; :func:`main` runs it and lets a ``ValueError``
through (for callers); :func:`build_parser` builds the parser.
"""

from regret_search_env.cli.main import build_parser, cli_entry, main

__all__ = ["build_parser", "cli_entry", "main"]
