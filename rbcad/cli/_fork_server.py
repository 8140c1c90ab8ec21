"""Imported by the fork server of :mod:`rbcad.cli.children` only (the last of its preloaded modules), never by the
command itself: SIGINT ignored.

The server sets its own handlers after its preloads and gives each child it forks back the ones it had before: with
this, SIGINT ignored, so that a child ignores a terminal's Ctrl-C from its first instruction, before its job starts
(:func:`rbcad.cli.interrupts.child_ignores` explains why that matters).
"""

import signal

signal.signal(signal.SIGINT, signal.SIG_IGN)
