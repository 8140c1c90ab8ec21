"""The jobs of :mod:`tests.test_children`, each run in a child of :mod:`rbcad.cli.children`.

A module of its own that imports nothing but the standard library: a child imports it at its first job, inside
that job's ``--timeout`` (test_children's timeout of a few seconds must not be spent importing pytest on a busy
machine).
"""

from __future__ import annotations

import os
import signal
import time
from typing import Any

#: What this process (a child's) was asked to do before: the state a resident child carries from file to file.
_kept: list[Any] = []


def whoami(_: str) -> dict[str, Any]:
    """A job: the child's pid."""
    return {"pid": os.getpid()}


def die_unless_first(signal_number: int) -> dict[str, Any]:
    """A job that kills its child with ``signal_number`` where the child did other jobs before, and succeeds in a
    fresh child (a crash caused by what earlier files left behind)."""
    if _kept:
        os.kill(os.getpid(), signal_number)
    _kept.append(signal_number)
    return {"pid": os.getpid(), "fresh": True}


def mark_done(_: str) -> dict[str, Any]:
    """A job that leaves a mark in its child (for :func:`die_unless_first`)."""
    _kept.append("done")
    return {"pid": os.getpid()}


def die(_: str) -> dict[str, Any]:
    """A job that always kills its child (a file that crashes OpenCascade)."""
    os.kill(os.getpid(), signal.SIGSEGV)
    return {}


def hold(megabytes: int) -> dict[str, Any]:
    """A job that touches ``megabytes`` MiB and keeps them in its child's address space (a leak)."""
    _kept.append(bytearray(megabytes << 20))
    return {"pid": os.getpid()}


def touch(megabytes: int) -> dict[str, Any]:
    """A job that touches ``megabytes`` MiB and frees them."""
    block = bytearray(megabytes << 20)
    del block
    return {"pid": os.getpid()}


def refuse(_: str) -> dict[str, Any]:
    """A job that refuses its file as rbcad refuses one."""
    from rbcad.errors import StepError

    raise StepError("not a STEP file")


def sleep(seconds: float) -> dict[str, Any]:
    """A job that takes ``seconds``."""
    time.sleep(seconds)
    return {}


def die_when_idle(_: str) -> dict[str, Any]:
    """A job that answers, then has its child killed 0.2 s later (while it waits for the next file)."""
    import threading

    threading.Timer(0.2, os.kill, (os.getpid(), signal.SIGKILL)).start()
    return {"pid": os.getpid(), "idle_killer": os.getpid()}
