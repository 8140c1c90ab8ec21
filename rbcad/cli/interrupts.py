"""Ctrl-C and SIGTERM in the ``rbcad`` command: one line, exit 130 or 143, nothing half-written, no child left.

The contract
------------
Ctrl-C (SIGINT, which a terminal sends to the whole foreground process group, children included) or SIGTERM
(``kill PID``: the command alone) ends ``rbcad`` with one line on stderr and exit code 130 (128 + SIGINT) or 143
(128 + SIGTERM), never a traceback::

    rbcad: interrupted: 12 of 70 files done; nothing half-written
    rbcad: interrupted; nothing half-written

(``terminated`` for SIGTERM; the count for a batch of several files, "done" being the files already reported: a
progress step, a ``--jsonl`` line).  Every output written before stays, whole; the one being written is not
written: outputs go to a hidden temporary renamed over the target (:mod:`rbcad._files`), and the temporary is
removed, by the writer or, for a child killed mid-write, by the parent.  ``--jsonl`` output is whole lines, and no
file is reported once the signal has come (a file's line and its progress step are one :func:`deferred`
section).  The children that do the files (:mod:`rbcad.cli.children`) ignore SIGINT: the parent alone decides,
starts no more, kills every running child (SIGKILL) and waits for it before it prints the line, so that none is
left running and none is reported as a failed file.  A progress bar is cleared first: the line starts a line of
its own.  A second Ctrl-C while that is done is ignored.  The signal is acted on when Python next runs in the
main thread: in the single-file command (``convert``/``export`` of one file without ``--timeout``, in the
command's own process) a call into OpenCascade under way is finished first.  ``kill -9`` ends the children too
(they die with the fork server, which ends with the command) but may leave a temporary behind, as
:mod:`rbcad._files` says.

How: :func:`handling` (set by :func:`rbcad.cli.main.main`) makes both signals raise :class:`Interrupted` (a
:class:`KeyboardInterrupt`) once, in the main thread, outside a :func:`deferred` section; later signals are only
noted, so that the clean-up is not itself cut.  The threads that wait for children block both signals
(:func:`block_in_thread`), so the kernel delivers them to the main thread.  OpenCascade installs no handler of its
own for either signal (OCP does not call ``OSD::SetSignal``, nor does rbcad: checked in ``/proc/PID/status``).
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from types import FrameType
from typing import Any

__all__ = [
    "Interrupted",
    "handling",
    "deferred",
    "batch",
    "exit_code",
    "report",
    "ignore_signals",
    "block_in_thread",
    "mask_kept",
    "child_ignores",
    "SIGNALS",
]

#: The signals that end the command cleanly.
SIGNALS = (signal.SIGINT, signal.SIGTERM)
_WORDS: dict[int, str] = {signal.SIGINT: "interrupted", signal.SIGTERM: "terminated"}
#: Linux ``prctl`` option: a signal the kernel sends this process when its parent dies.
_PR_SET_PDEATHSIG = 1


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM received: raised once in the main thread by the handler of :func:`handling`."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


@dataclass
class _State:
    """What the handler saw: the first signal, whether it was raised, the depth of :func:`deferred`, the batch."""

    signum: int | None = None
    raised: bool = False
    deferring: int = 0
    done: int = 0
    total: int = 0


_state = _State()


def _handler(signum: int, frame: FrameType | None) -> None:
    """Note the signal; raise :class:`Interrupted` for the first one, unless in a :func:`deferred` section."""
    if _state.signum is None:
        _state.signum = signum
    if not _state.raised and _state.deferring == 0:
        _state.raised = True
        raise Interrupted(_state.signum)


@contextlib.contextmanager
def handling() -> Iterator[None]:
    """SIGINT and SIGTERM raise :class:`Interrupted` (see the module) within the block; the old handlers after it.

    Only the main thread may set handlers: elsewhere (a caller's thread) the block runs with the handlers as they are.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    global _state
    _state = _State()
    old = {number: signal.signal(number, _handler) for number in SIGNALS}
    try:
        yield
    finally:
        for number, previous in old.items():
            signal.signal(number, previous)


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """A section that a signal does not cut (one file's ``--jsonl`` line and progress step).

    A signal received before it raises :class:`Interrupted` at its start, so that nothing more is reported; one
    received during it, at its end.
    """
    _raise_pending()
    _state.deferring += 1
    try:
        yield
    finally:
        _state.deferring -= 1
    _raise_pending()


def _raise_pending() -> None:
    if _state.signum is not None and not _state.raised and _state.deferring == 0:
        _state.raised = True
        raise Interrupted(_state.signum)


@contextlib.contextmanager
def batch(total: int) -> Iterator[_State]:
    """A batch of ``total`` files: its ``done`` count (the caller raises it) is what the interrupt line says."""
    _state.total, _state.done = total, 0
    try:
        yield _state
    finally:
        if _state.signum is None:
            _state.total = 0


def exit_code(error: KeyboardInterrupt) -> int:
    """130 for SIGINT (and a plain :class:`KeyboardInterrupt`), 143 for SIGTERM: 128 + the signal, as shells say."""
    return 128 + (error.signum if isinstance(error, Interrupted) else signal.SIGINT)


def report(error: KeyboardInterrupt) -> int:
    """Print the interrupt line on stderr (at the start of a line on a terminal); the exit code."""
    signum = error.signum if isinstance(error, Interrupted) else signal.SIGINT
    if _state.total > 1:
        done = f": {_state.done} of {_state.total} files done"
    else:  # a batch of files found as it goes (--results): how many were done, or nothing for one file
        done = f": {_state.done} {'file' if _state.done == 1 else 'files'} done" if _state.done else ""
    start = "\r" if _isatty(sys.stderr) else ""  # over the terminal's echoed ^C (a progress bar is cleared already)
    with contextlib.suppress(OSError, ValueError):  # stderr gone (a closed terminal): the exit code still says it
        sys.stderr.write(f"{start}rbcad: {_WORDS.get(signum, 'interrupted')}{done}; nothing half-written\n")
        sys.stderr.flush()
    return exit_code(error)


def _isatty(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (OSError, ValueError, AttributeError):
        return False


def ignore_signals() -> None:
    """Ignore SIGINT and SIGTERM from now on (the command has its exit code and only flushes its output)."""
    if threading.current_thread() is threading.main_thread():
        for number in SIGNALS:
            signal.signal(number, signal.SIG_IGN)


@contextlib.contextmanager
def mask_kept() -> Iterator[None]:
    """The calling thread's signal mask after the block as it was before it.

    Trap (multiprocessing): ``Process.start()`` starts the resource tracker on first use (and again if it died), and
    ``resource_tracker.ensure_running`` blocks SIGINT and SIGTERM around that spawn, then *unblocks* them instead of
    restoring the mask: a thread of :func:`block_in_thread` could take the signals again, and the main thread, which
    waits for the threads, would then not wake until a file is done.
    """
    old = signal.pthread_sigmask(signal.SIG_BLOCK, ())
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def block_in_thread() -> None:
    """Block SIGINT and SIGTERM in the calling thread for good (a thread that waits for children): the kernel then
    delivers them to the main thread, which acts on them at once (a signal delivered to another thread does not
    wake the main thread from its wait)."""
    signal.pthread_sigmask(signal.SIG_BLOCK, SIGNALS)


def child_ignores() -> None:
    """In a child doing one file: ignore SIGINT (the parent kills the child when it is interrupted), and die with
    the fork server, which ends with the parent.

    Trap (multiprocessing): a child of the fork server gets back the handlers the server had before it set its own
    (SIGINT ignored), i.e. the default SIGINT handler (``KeyboardInterrupt``), and runs Python (it waits for its job
    from the parent, unpickles it, and multiprocessing's bootstrap prints a traceback of what the job raises) before
    this can run: a terminal's Ctrl-C there would print a traceback.  So the server imports
    :mod:`rbcad.cli._fork_server` first, which ignores SIGINT before the server saves its handlers, and every child
    ignores SIGINT from its first instruction; this call makes sure of it whatever started the server.  (Blocking
    SIGINT in the thread that starts the server is no way round: multiprocessing unblocks it there first, see
    :func:`mask_kept`.)

    The fork server's children are its own, not the command's: without ``PR_SET_PDEATHSIG`` a child would outlive a
    command killed by SIGKILL until its ``--timeout``.  Workers it forks itself (:mod:`rbcad._forked`) inherit the
    ignored SIGINT and die with it.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = os.getppid()
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):  # not Linux: the parent's kill is the only end
        pass
    if os.getppid() != parent:  # the server died before the request took effect
        os._exit(1)
