"""``python -m rbcad.cli``: the same as the ``rbcad`` command."""

from rbcad.cli.main import command

command()
