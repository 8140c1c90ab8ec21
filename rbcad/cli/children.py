"""One file's job in a child process of its own, under a wall-clock and an address-space limit; many files at once.

OpenCascade can abort the whole process on a damaged file, hang on a hostile number, or grow without bound.
In a child, that costs the child only: the parent gets one line naming the file and what happened, and a batch
goes on with the next file.

* :func:`run_in_child` — ``module:function(*args)`` in a child forked from a server that imported OpenCascade
  once (~10 ms per child instead of ~1.5 s of interpreter start and imports); the function's JSON-ready dict, or
  an :class:`~rbcad.errors.RbcadError` of one line: the time or memory limit, the signal that killed the child, or
  the rbcad error the job raised (its class and message kept).
* :func:`stream_batch` — a job for each of many files, ``jobs`` at a time, as they are done (in the order given:
  :meth:`rbcad.cli.engines.Engine.ordered`); a file that fails is its error report in its place.

Threads (not processes) of the parent wait for the children: the work, and the GIL that OCP holds, are there.

Ctrl-C and SIGTERM (:mod:`rbcad.cli.interrupts` has the contract): the children ignore SIGINT, the parent kills
every running child on any exception (SIGKILL, then waits for it) and removes what it was writing; a batch starts
no child once it is interrupted.
"""

from __future__ import annotations

import contextlib
import importlib
import json
import multiprocessing
import multiprocessing.reduction
import multiprocessing.util
import os
import shutil
import tempfile
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, TypeVar

from rbcad import errors
from rbcad.cli import interrupts
from rbcad.cli.arguments import ranged_int
from rbcad.errors import RbcadError

__all__ = ["Limits", "run_in_child", "stream_batch", "sharing_cores", "checked_jobs", "remove_temporaries", "MAX_JOBS"]

#: Upper bound of ``--jobs``: each job is a child of up to ``--memory`` MiB.
MAX_JOBS = 64


def checked_jobs(jobs: int) -> int:
    """``jobs`` when it lies in [1, :data:`MAX_JOBS`], else ``--jobs must lie in [1, 64] (...), got JOBS``."""
    return ranged_int("--jobs", jobs, 1, MAX_JOBS, "each job is a child of up to --memory MiB")


#: What the fork server imports once, so that each child starts with OpenCascade loaded.
_PRELOAD = [
    "rbcad.occ.stepcheck",
    "rbcad.occ.step",
    "rbcad.occ.convert.to_nurbs",
    "rbcad.occ.convert.to_native",
    "rbcad.occ.verify",
    "rbcad.analysis.recognize",
    "OCP.STEPCAFControl",
    "OCP.XCAFDoc",
    "OCP.GeomConvert",
    "rbcad.cli.children",
    # last: SIGINT ignored in the server before it saves the handlers its children get back (rbcad.cli._fork_server)
    "rbcad.cli._fork_server",
]
#: Why a child died without a line on its stderr, by exit code: exit 1 before its job began (which opens the file)
#: is multiprocessing failing to start it, in practice a script that started children from its top level (the
#: child imports the script again, and it would start children of its own: multiprocessing refuses).
_NO_MESSAGE = {
    1: "it ended before its job began: a script that calls rbcad's batch functions must do so under "
    "'if __name__ == \"__main__\":' (the child imports the script again)"
}
_SIGNS_OF_MEMORY = ("bad_alloc", "failed to map segment", "Cannot allocate memory")
_context: Any = None
_context_lock = threading.Lock()
_temporaries: list[str] = []  # the folders of the fork server's socket (remove_temporaries)
#: How many children run at once (:func:`stream_batch`'s ``jobs``): each gets its share of the cores for its own
#: forked workers (:mod:`rbcad._forked`), so that ``--jobs 2`` on 2 cores makes 2 processes, not 4.
_running_jobs = 1
#: The children running now, and whether a batch was interrupted (then a child started is killed at once).
_live: set[Any] = set()
_live_lock = threading.Lock()
_stopping = False
Item = TypeVar("Item")
#: The end of the items of :func:`stream_batch`.
_END = object()


@dataclass(frozen=True)
class Limits:
    """What one child may use: ``timeout`` seconds of wall clock and ``memory_mb`` MiB of address space.

    ``doing`` and ``failed`` word the one-line errors: ``FILE: {doing} took longer than --timeout T s``,
    ``FILE: {doing} needs more than --memory M MiB``, ``FILE: {failed} (signal 11: LAST STDERR LINE)``.
    """

    timeout: float
    memory_mb: int
    doing: str = "reading it"
    failed: str = "it could not be read or checked"


def _children() -> Any:
    """The multiprocessing context that makes each child: a fork server with OpenCascade preloaded."""
    global _context
    with _context_lock:
        if _context is None:
            context = multiprocessing.get_context("forkserver")
            context.set_forkserver_preload(_PRELOAD)
            _temporaries.append(_socket_folder())
            _context = context
        return _context


#: The longest temporary folder a fork server's socket path fits under: Linux holds 108 bytes for it, and
#: multiprocessing adds ``/pymp-XXXXXXXX/listener-XXXXXXXX`` (32 bytes).
_SOCKET_ROOM = 108 - 1 - 32


def _socket_folder() -> str:
    """multiprocessing's temporary folder, where the fork server's socket will be: under the temporary folder of
    ``TMPDIR``, or ``/tmp`` when that path is too long for a socket (Python 3.11 fails then with "AF_UNIX path too
    long"; 3.12 falls back likewise)."""
    if len(os.fsencode(tempfile.gettempdir())) <= _SOCKET_ROOM or not os.path.isdir("/tmp"):
        return multiprocessing.util.get_temp_dir()
    saved, tempfile.tempdir = tempfile.tempdir, "/tmp"
    try:
        return multiprocessing.util.get_temp_dir()
    finally:
        tempfile.tempdir = saved


def remove_temporaries() -> None:
    """Remove the folder of the fork server's socket (``/tmp/pymp-*``), made with the first child.

    multiprocessing removes it when the interpreter exits, which the ``rbcad`` command skips
    (:func:`rbcad.cli.main.command` ends with ``os._exit``): without this, each command that ran a child left one
    behind.  The server, if still running, keeps its socket open; it ends when this process does."""
    while _temporaries:
        shutil.rmtree(_temporaries.pop(), ignore_errors=True)


class _Inherited:
    """A file descriptor of the parent's that the child receives when it starts (multiprocessing passes it to the
    fork server, as it passes a pipe's end); unpickled in the child, it is the child's own descriptor number."""

    def __init__(self, fd: int) -> None:
        self.fd = fd

    def __reduce__(self) -> tuple[Any, ...]:
        return (_descriptor, (multiprocessing.reduction.DupFd(self.fd),))


def _descriptor(duplicate: Any) -> int:
    """The child's descriptor of an :class:`_Inherited` one."""
    fd: int = duplicate.detach()
    return fd


def _child(job: str, args: tuple[Any, ...], kwargs: dict[str, Any], memory_mb: int, stderr_fd: int, sender: Any, workers: int) -> None:
    """In the child: limit the address space and the workers, run ``job(*args, **kwargs)``, send its dict (or the
    failure) as JSON."""
    import resource

    from rbcad._forked import set_workers

    interrupts.child_ignores()  # first (SIGINT is ignored since the fork already: rbcad.cli._fork_server)
    set_workers(workers)
    start = time.perf_counter()
    quiet = os.open(os.devnull, os.O_WRONLY)
    os.dup2(quiet, 1)  # OpenCascade's messages must not reach the command's output
    os.dup2(stderr_fd, 2)
    resource.setrlimit(resource.RLIMIT_AS, (memory_mb << 20, memory_mb << 20))
    message: dict[str, Any]
    try:
        module, name = job.split(":")
        report = getattr(importlib.import_module(module), name)(*args, **kwargs)
        report["resources"] = {
            "child_seconds": time.perf_counter() - start,
            "peak_memory_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        }
        message = {"report": report}
    except MemoryError:
        message = {"failure": "memory"}
    except RbcadError as exc:
        message = {"failure": "rbcad", "kind": type(exc).__name__, "text": _one_line(exc)}
    except BaseException as exc:  # anything else: its one line, for the parent's message
        message = {"failure": "other", "text": f"{type(exc).__name__}: {_one_line(exc)}"}
    sender.send_bytes(json.dumps(_finite(message), allow_nan=False).encode())


def _finite(value: Any) -> Any:
    """``value`` with every NaN or infinity replaced by None (strict JSON has neither)."""
    if isinstance(value, float):
        return value if value == value and abs(value) != float("inf") else None
    if isinstance(value, dict):
        return {key: _finite(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(item) for item in value]
    return value


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else "no message"


def run_in_child(
    job: str,
    args: Sequence[Any],
    source: Path,
    limits: Limits,
    cleanup: Callable[[], object] | None = None,
    kwargs: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """``job(*args, **kwargs)`` (``job`` = ``"module:function"``, arguments picklable) in a child of its own; its dict.

    Parameters
    ----------
    job : str
        The function to run, by import name; it returns a JSON-ready dict.
    args : sequence
        Its arguments.
    source : Path
        The file the job is about: every error message starts with it.
    limits : Limits
        The child's wall clock (s) and address space (MiB), and the words of the errors.
    cleanup : callable, optional
        Called when the child was killed or died (a half-written temporary file to remove).
    kwargs : dict, optional
        Its keyword arguments.

    Returns
    -------
    dict
        The job's dict with ``resources``: ``seconds`` (wall clock in the caller), ``child_seconds`` and
        ``peak_memory_mb`` (the child's peak resident set).

    Raises
    ------
    RbcadError
        One line starting with ``source``: the limit exceeded, the signal or exit code and the child's last
        stderr line, or the rbcad error the job raised (the same class, e.g. ``ConversionError``).
    """
    from rbcad._forked import MAX_WORKERS, usable_cores

    context = _children()
    start = time.perf_counter()
    receiver, sender = context.Pipe(duplex=False)
    workers = max(1, min(MAX_WORKERS, usable_cores() // _running_jobs))
    with tempfile.TemporaryFile() as stderr:  # unnamed (O_TMPFILE): nothing is left behind, even after a SIGKILL
        child = context.Process(
            target=_child,
            args=(job, tuple(args), dict(kwargs or {}), int(limits.memory_mb), _Inherited(stderr.fileno()), sender, workers),
            daemon=True,
        )
        started = False
        try:
            with interrupts.mask_kept():  # multiprocessing unblocks SIGINT, SIGTERM (see interrupts.mask_kept)
                child.start()
            started = True
            _register(child)
            sender.close()
            message = _receive(receiver, child, source, limits, stderr)
        except BaseException:  # a limit, a death, or Ctrl-C / SIGTERM in this thread: the child ends, its temporary goes
            if started:
                child.kill()
                child.join()
                if cleanup is not None:
                    cleanup()
            raise
        finally:
            sender.close()
            if started:
                _unregister(child)
                if child.is_alive():
                    child.kill()
                child.join()
            receiver.close()
    report: dict[str, Any] = _reported(message, source, limits)
    report["resources"]["seconds"] = time.perf_counter() - start
    return report


@contextlib.contextmanager
def sharing_cores(jobs: int) -> Iterator[None]:
    """Within the block, a child takes its share of the cores for its own forked workers as if ``jobs`` children
    ran at once (a Ray worker: its node runs one task per CPU, each with one child)."""
    global _running_jobs
    before, _running_jobs = _running_jobs, max(1, jobs)
    try:
        yield
    finally:
        _running_jobs = before


def _register(child: Any) -> None:
    """Count ``child`` among the running ones; kill it at once if its batch was interrupted meanwhile."""
    with _live_lock:
        _live.add(child)
        if _stopping:
            child.kill()


def _unregister(child: Any) -> None:
    with _live_lock:
        _live.discard(child)


def _stop_children() -> None:
    """Kill every running child (their threads then see them die at once and remove their temporaries)."""
    global _stopping
    with _live_lock:
        _stopping = True
        for child in _live:
            child.kill()


def _receive(receiver: Any, child: Any, source: Path, limits: Limits, stderr: IO[bytes]) -> dict[str, Any]:
    """The child's message, or the one-line error of a child that ran out of time or died without a word."""
    if not receiver.poll(limits.timeout):
        raise errors.StepError(f"{source}: {limits.doing} took longer than --timeout {limits.timeout:g} s (raise --timeout)")
    try:
        message: dict[str, Any] = json.loads(receiver.recv_bytes())
        return message
    except EOFError:  # the child died without a word: a signal, or OpenCascade aborted it
        child.join()
        stderr.seek(0)
        lines = stderr.read().decode(errors="replace").strip().splitlines() or [_NO_MESSAGE.get(child.exitcode, "no message")]
        if any(sign in line for line in lines for sign in _SIGNS_OF_MEMORY):
            raise errors.StepError(f"{source}: {limits.doing} needs more than --memory {limits.memory_mb} MiB (raise --memory)") from None
        code = child.exitcode or 0
        how = f"signal {-code}" if code < 0 else f"exit {code}"
        raise errors.StepError(f"{source}: {limits.failed} ({how}: {lines[-1]})") from None


def _reported(message: dict[str, Any], source: Path, limits: Limits) -> dict[str, Any]:
    """The report in the child's message, or its failure raised as one line."""
    failure = message.get("failure")
    if failure is None:
        report: dict[str, Any] = message["report"]
        return report
    if failure == "memory":
        raise errors.StepError(f"{source}: {limits.doing} needs more than --memory {limits.memory_mb} MiB (raise --memory)")
    if failure == "rbcad":
        kind = getattr(errors, message["kind"], RbcadError)
        text = message["text"]
        raise (kind(text) if isinstance(kind, type) and issubclass(kind, RbcadError) else RbcadError(text))
    raise errors.StepError(f"{source}: {limits.failed} ({message['text']})")


def stream_batch(
    items: Iterable[Any],
    one: Callable[[Any], Any],
    jobs: int = 1,
    on_result: Callable[[Any], None] | None = None,
    total: int | None = None,
) -> int:
    """``one(item)`` for every item of a lazy iterable, ``jobs`` at a time (threads waiting for children),
    ``on_result`` with each result as it is done (in the order of completion: a progress bar, JSON lines); the
    number done.  At most ``2 * jobs`` items are taken from ``items`` ahead of their results, and no result is kept:
    memory is flat in the number of items (a million files).  ``total``, when known, is what the interrupt line
    counts against.

    ``one`` returns the item's report, or its error as a report (it should not raise; an
    :class:`~rbcad.errors.RbcadError` it raises ends the batch).  On Ctrl-C or SIGTERM (:mod:`rbcad.cli.interrupts`)
    the items not started are not started, the running children are killed and waited for, and ``on_result`` is not
    called again; a call under way is finished first.  The results in the items' order:
    :meth:`rbcad.cli.engines.Engine.ordered`."""
    jobs = checked_jobs(jobs)
    global _running_jobs, _stopping
    # the threads block SIGINT and SIGTERM: the main thread, waiting for them, gets the signals and acts at once
    pool = ThreadPoolExecutor(max_workers=jobs, initializer=interrupts.block_in_thread)
    _running_jobs = jobs
    source = iter(items)
    pending: set[Future[Any]] = set()

    def refill() -> None:
        while len(pending) < 2 * jobs:
            item = next(source, _END)
            if item is _END:
                return
            pending.add(pool.submit(one, item))

    try:
        with interrupts.batch(total or 0) as progress:
            refill()
            while pending:
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in finished:
                    pending.discard(future)
                    result = future.result()
                    with interrupts.deferred():  # the line and the progress step whole, and none after the signal
                        progress.done += 1
                        if on_result is not None:
                            on_result(result)
                refill()
            return progress.done
    except BaseException:  # Ctrl-C, SIGTERM: nothing more starts, the running children are killed
        pool.shutdown(wait=False, cancel_futures=True)
        _stop_children()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
        with _live_lock:
            _stopping = False
        _running_jobs = 1
