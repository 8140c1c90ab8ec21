"""One file's job in a child process of its own, under a wall-clock and an address-space limit; many files at once.

OpenCascade can abort the whole process on a damaged file, hang on a hostile number, or grow without bound.
In a child, that costs the child only: the parent gets one line naming the file and what happened, and a batch
goes on with the next file.

* :func:`run_in_child` — ``module:function(*args)`` in a child forked from a server that imported OpenCascade
  once (~10 ms per child instead of ~1.5 s of interpreter start and imports); the function's JSON-ready dict, or
  an :class:`~rbcad.errors.RbcadError` of one line: the time or memory limit, the signal that killed the child, or
  the rbcad error the job raised (its class and message kept).
* :func:`stream_batch` — a job for each of many files, ``jobs`` at a time, as they are done (in the order given:
  :meth:`rbcad.cli.engines.Engine.ordered`); a file that fails is its error report in its place.  Within a batch
  each worker's files go to one *resident* child, one after another (no fork, exit and fresh memory for each file:
  ~50 ms a file of the corpus); the limits hold for each file as for a child of its own, a file's peak memory is its
  own (``VmHWM`` reset), a death, memory failure or unexpected exception after other files is judged again in a
  fresh child (what a file is said to do is what it does alone), and a child retires after
  :data:`_JOBS_PER_CHILD` files or when earlier files left it less than 3/4 of a fresh child's room.

Threads (not processes) of the parent wait for the children: the work, and the GIL that OCP holds, are there.

Ctrl-C and SIGTERM (:mod:`rbcad.cli.interrupts` has the contract): the children ignore SIGINT, the parent kills
every running child on any exception (SIGKILL, then waits for it) and removes what it was writing; a batch starts
no child once it is interrupted.
"""

from __future__ import annotations

import contextlib
import importlib
import itertools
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
    """In a fresh child: limit the address space, run ``job(*args, **kwargs)``, send its dict (or the failure) as JSON."""
    _prepare(stderr_fd, memory_mb)
    sender.send_bytes(_encoded(_outcome(job, args, kwargs, workers)))


def _serve(connection: Any, stderr_fd: int, memory_mb: int) -> None:
    """In a resident child: one job after another as the parent sends them (``(job, args, kwargs, workers)``), each
    answered as :func:`_child` answers, until the parent closes the connection or the child retires itself.

    The answer's ``last`` says the child ends after it: a failure other than rbcad's own refusal (its state is not
    trusted further), :data:`_JOBS_PER_CHILD` jobs done, or less than 3/4 of a fresh child's room left under
    ``memory_mb`` (what earlier files left in its address space)."""
    _prepare(stderr_fd, memory_mb)
    fresh_room = memory_mb - _address_space_mb()
    for done in itertools.count(1):
        try:
            job, args, kwargs, workers = connection.recv()
        except EOFError:  # the parent is done with this child, or gone
            return
        os.ftruncate(2, 0)  # the stderr of this job only: its last line names what killed the child
        os.lseek(2, 0, os.SEEK_SET)
        message = _outcome(job, args, kwargs, workers)
        cramped = memory_mb - _address_space_mb() < 0.75 * fresh_room
        message["last"] = message.get("failure") not in (None, "rbcad") or done >= _JOBS_PER_CHILD or cramped
        connection.send_bytes(_encoded(message))
        if message["last"]:
            return


def _prepare(stderr_fd: int, memory_mb: int) -> None:
    """A child's set-up: SIGINT ignored, OpenCascade's output away from the command's, stderr to ``stderr_fd``, the
    address space limited to ``memory_mb`` MiB."""
    import resource

    interrupts.child_ignores()  # first (SIGINT is ignored since the fork already: rbcad.cli._fork_server)
    quiet = os.open(os.devnull, os.O_WRONLY)
    os.dup2(quiet, 1)  # OpenCascade's messages must not reach the command's output
    os.dup2(stderr_fd, 2)
    resource.setrlimit(resource.RLIMIT_AS, (memory_mb << 20, memory_mb << 20))


def _outcome(job: str, args: tuple[Any, ...], kwargs: dict[str, Any], workers: int) -> dict[str, Any]:
    """``{"report": job(*args, **kwargs)}`` with its ``resources`` (seconds and peak resident memory in this child), or
    ``{"failure": ...}``: ``"memory"``, ``"rbcad"`` (with the error's class and line) or ``"other"``."""
    from rbcad._forked import set_workers

    set_workers(workers)
    _reset_peak_memory()
    start = time.perf_counter()
    try:
        module, name = job.split(":")
        report = getattr(importlib.import_module(module), name)(*args, **kwargs)
        report["resources"] = {"child_seconds": time.perf_counter() - start, "peak_memory_mb": _peak_memory_mb()}
        return {"report": report}
    except MemoryError:
        return {"failure": "memory"}
    except RbcadError as exc:
        return {"failure": "rbcad", "kind": type(exc).__name__, "text": _one_line(exc)}
    except BaseException as exc:  # anything else: its one line, for the parent's message
        return {"failure": "other", "text": f"{type(exc).__name__}: {_one_line(exc)}"}


def _encoded(message: dict[str, Any]) -> bytes:
    return json.dumps(_finite(message), allow_nan=False).encode()


def _reset_peak_memory() -> None:
    """Start this process's peak resident memory (``VmHWM``) again from its present resident memory (Linux >= 4.0:
    ``/proc/self/clear_refs``), so that a resident child's peak is its present job's; elsewhere it stays the process's."""
    with contextlib.suppress(OSError), open("/proc/self/clear_refs", "w") as handle:
        handle.write("5")


def _peak_memory_mb() -> float:
    """The peak resident memory (MiB) since :func:`_reset_peak_memory` (``VmHWM``), else of the process (``ru_maxrss``)."""
    import resource

    kib = _status_kib("VmHWM")
    return (kib if kib is not None else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) / 1024


def _address_space_mb() -> float:
    """This process's address space in MiB (``VmSize``; 0 where /proc does not say): what ``RLIMIT_AS`` limits."""
    kib = _status_kib("VmSize")
    return (kib or 0) / 1024


def _status_kib(field: str) -> int | None:
    """A ``kB`` field of ``/proc/self/status``, or None."""
    try:
        with open("/proc/self/status") as handle:
            for line in handle:
                if line.startswith(field + ":"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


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
    start = time.perf_counter()
    request = (job, tuple(args), dict(kwargs or {}), _workers())
    resident = _resident(int(limits.memory_mb)) if getattr(_batch, "reuses", False) else None
    if resident is None:
        message = _in_fresh_child(request, source, limits, cleanup)
    else:
        message = _in_resident(resident, request, source, limits, cleanup)
    report: dict[str, Any] = _reported(message, source, limits)
    report["resources"]["seconds"] = time.perf_counter() - start
    return report


def _workers() -> int:
    """The forked workers (:mod:`rbcad._forked`) a child may use: its share of the cores among the running jobs."""
    from rbcad._forked import MAX_WORKERS, usable_cores

    return max(1, min(MAX_WORKERS, usable_cores() // _running_jobs))


def _in_fresh_child(request: tuple[Any, ...], source: Path, limits: Limits, cleanup: Callable[[], object] | None) -> dict[str, Any]:
    """The message of ``request`` done in a child of its own, which ends with it."""
    context = _children()
    receiver, sender = context.Pipe(duplex=False)
    with tempfile.TemporaryFile() as stderr:  # unnamed (O_TMPFILE): nothing is left behind, even after a SIGKILL
        job, args, kwargs, workers = request
        child = context.Process(
            target=_child, args=(job, args, kwargs, int(limits.memory_mb), _Inherited(stderr.fileno()), sender, workers), daemon=True
        )
        started = False
        try:
            with interrupts.mask_kept():  # multiprocessing unblocks SIGINT, SIGTERM (see interrupts.mask_kept)
                child.start()
            started = True
            _register(child)
            sender.close()
            if not receiver.poll(limits.timeout):
                raise _timed_out(source, limits)
            return _receive(receiver, child, source, limits, stderr)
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


class _Resident:
    """A child that does one job after another (:func:`_serve`), for the files of a batch: a file then costs no fork,
    no exit and no fresh memory of its own (~50 ms a file, measured).  ``done`` counts the jobs it answered."""

    def __init__(self, memory_mb: int) -> None:
        context = _children()
        self.memory_mb = memory_mb
        self.done = 0
        # unnamed, as a fresh child's, held for the child's life (closed by end); the child empties it at each job
        self.stderr = tempfile.TemporaryFile()  # noqa: SIM115
        self.connection, theirs = context.Pipe(duplex=True)
        self.process = context.Process(target=_serve, args=(theirs, _Inherited(self.stderr.fileno()), memory_mb), daemon=True)
        try:
            with interrupts.mask_kept():
                self.process.start()
        except BaseException:
            self.connection.close()
            self.stderr.close()
            raise
        finally:
            theirs.close()
        _register(self.process)

    def end(self) -> None:
        """Kill the child (idle, or in a job that must stop) and wait for it."""
        _unregister(self.process)
        if self.process.is_alive():
            self.process.kill()
        self.process.join()
        self.connection.close()
        self.stderr.close()


#: The batch threads' own state (:func:`stream_batch`): ``reuses`` (its files go to a resident child) and ``resident``.
_batch = threading.local()
#: Every resident child of the running batch, ended with it.
_residents: set[_Resident] = set()
#: A resident child retires after this many files (what a process accumulates stays bounded).
_JOBS_PER_CHILD = 100


def _resident(memory_mb: int) -> _Resident:
    """This batch thread's resident child for jobs limited to ``memory_mb`` MiB, started when it has none."""
    resident: _Resident | None = getattr(_batch, "resident", None)
    if resident is not None and resident.memory_mb != memory_mb:
        _retire(resident)
        resident = None
    if resident is None:
        resident = _Resident(memory_mb)
        with _live_lock:
            _residents.add(resident)
        _batch.resident = resident
    return resident


def _retire(resident: _Resident) -> None:
    """End ``resident``; the thread's next job starts another."""
    if getattr(_batch, "resident", None) is resident:
        _batch.resident = None
    with _live_lock:
        _residents.discard(resident)
    resident.end()


def _in_resident(
    resident: _Resident, request: tuple[Any, ...], source: Path, limits: Limits, cleanup: Callable[[], object] | None
) -> dict[str, Any]:
    """The message of ``request`` done by ``resident``.

    A failure of a child that did other files before (a death, memory, an exception other than rbcad's refusal) is
    judged again in a fresh child, so that what a file is said to do is what it does on its own; a timeout is not
    (the file had its time)."""
    earlier = resident.done > 0
    try:
        resident.connection.send(request)
    except OSError:  # it died between two files (killed from outside): a fresh child does this one
        _retire(resident)
        return _in_fresh_child(request, source, limits, cleanup)
    try:
        answered = resident.connection.poll(limits.timeout)
        message = _receive(resident.connection, resident.process, source, limits, resident.stderr) if answered else {}
    except errors.StepError:  # the child died: judged again in a fresh child if this one had done other files
        _abandon(resident, cleanup)
        if not earlier:
            raise
        return _in_fresh_child(request, source, limits, cleanup)
    except BaseException:  # Ctrl-C / SIGTERM in this thread
        _abandon(resident, cleanup)
        raise
    if not answered:  # out of time: the child ends, what it was writing goes
        _abandon(resident, cleanup)
        raise _timed_out(source, limits)
    resident.done += 1
    if message.pop("last", False):
        _retire(resident)
    if earlier and message.get("failure") not in (None, "rbcad"):
        return _in_fresh_child(request, source, limits, cleanup)
    return message


def _abandon(resident: _Resident, cleanup: Callable[[], object] | None) -> None:
    """End ``resident`` in the middle of a job, and remove what the job was writing."""
    _retire(resident)
    if cleanup is not None:
        cleanup()


def _timed_out(source: Path, limits: Limits) -> errors.StepError:
    return errors.StepError(f"{source}: {limits.doing} took longer than --timeout {limits.timeout:g} s (raise --timeout)")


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
    """The child's message (it has one, or died), or the one-line error of a child that died without a word."""
    try:
        message: dict[str, Any] = json.loads(receiver.recv_bytes())
        return message
    except (EOFError, ConnectionResetError):  # the child died without a word: a signal, or OpenCascade aborted it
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
    pool = ThreadPoolExecutor(max_workers=jobs, initializer=_batch_thread)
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
        _end_residents()
        with _live_lock:
            _stopping = False
        _running_jobs = 1


def _batch_thread() -> None:
    """A batch thread: SIGINT and SIGTERM blocked (the main thread acts on them), its files done by a resident child."""
    interrupts.block_in_thread()
    _batch.reuses = True


def _end_residents() -> None:
    """End every resident child of the batch (idle now: its threads are done)."""
    with _live_lock:
        ending = list(_residents)
        _residents.clear()
    for resident in ending:
        resident.end()
