"""The ``rbcad`` command: :mod:`rbcad.cli.main` parses and prints, :mod:`rbcad.cli.jobs` does the work."""

from rbcad.cli.main import build_parser, command, main

__all__ = ["main", "build_parser", "command"]
