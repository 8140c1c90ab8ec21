"""A list mapped on several cores: forked children and the caller take its items one by one from a shared counter.

rbcad verifies every conversion by integrating each face of the input and of the result (:mod:`rbcad.occ.verify`);
that is most of what ``rbcad convert`` costs, and the faces are independent.  OpenCascade's shapes do not pickle,
but a forked child has them already: :func:`forked_map` forks one child per extra core; then every process, the
caller too, takes the next index from a counter in shared memory and computes ``function(items[index])``, so that a
few dear items (a whole-shape check, a B-spline face beside planes: best put first) do not leave the others idle.  Each child sends its ``(index, result)`` pairs, pickled, through a pipe; the results come back in
``items``' order.

A child that fails for any reason (an exception, a signal, a short pipe) costs nothing but time: the caller computes
the items it did not deliver, so an error is raised in the caller, with its own type and message, exactly as
without children.  A child dies with its parent (Linux ``PR_SET_PDEATHSIG``) and never runs the parent's exit
handlers or flushes its buffers (``os._exit``).  Everything runs in the caller without ``os.fork`` (Windows), with
one usable core, with fewer than ``2 * min_share`` items, and in a process that runs other Python threads (a
Jupyter kernel, a thread pool): a thread could hold a lock (an import, a logger) at the fork, which the child would
then wait for forever.  :func:`run_tasks` is the same for a list of calls; :func:`start_call` begins one call in a child while the caller goes on
(writing a file and reading it back leave a core idle), its result taken later.

How many processes: :func:`set_workers` (``rbcad check``/``convert`` on a folder give each file's child its share
of the cores), else the environment variable ``RBCAD_WORKERS``, else the usable cores (``os.sched_getaffinity``), at
most :data:`MAX_WORKERS`.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import pickle
import signal
import threading
from collections.abc import Callable, Sequence
from typing import Any, Generic, TypeVar

from rbcad._validate import shown
from rbcad.errors import ParameterRangeError

__all__ = ["forked_map", "run_tasks", "start_call", "Pending", "set_workers", "workers", "usable_cores", "MAX_WORKERS"]

#: The most processes one map uses: the faces of a model are a few hundred to a few thousand, ~1-10 ms each.
MAX_WORKERS = 4
_Item = TypeVar("_Item")
_Result = TypeVar("_Result")
_workers: int | None = None


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity where the system tells it, else ``os.cpu_count()``)."""
    affinity = getattr(os, "sched_getaffinity", None)
    return max(1, len(affinity(0)) if affinity is not None else (os.cpu_count() or 1))


def set_workers(count: int | None) -> None:
    """Use ``count`` processes per map from now on (1: none but the caller; None: the default, see the module)."""
    global _workers
    if count is not None and not 1 <= count <= MAX_WORKERS:
        raise ParameterRangeError(f"workers must lie in [1, {MAX_WORKERS}] or be None, got {shown(count)}")
    _workers = count


def workers() -> int:
    """How many processes a map uses now (see the module)."""
    if _workers is not None:
        return _workers
    text = os.environ.get("RBCAD_WORKERS", "").strip()
    if text:
        if not text.isdigit() or not 1 <= int(text) <= MAX_WORKERS:
            raise ParameterRangeError(f"RBCAD_WORKERS must be an integer in [1, {MAX_WORKERS}], got {shown(text)}")
        return int(text)
    return min(usable_cores(), MAX_WORKERS)


def forked_map(function: Callable[[_Item], _Result], items: Sequence[_Item], *, min_share: int = 2) -> list[_Result]:
    """``[function(item) for item in items]``, computed on up to :func:`workers` cores.

    Parameters
    ----------
    function : callable
        Applied to each item; its results must pickle (numbers, tuples, arrays).
    items : sequence
        The work, in any form (a child inherits it by ``fork``; only the results are pickled); the dearest first.
    min_share : int
        The fewest items worth a process of their own (a fork of a large process costs ~5 ms).

    Returns
    -------
    list
        The results in ``items``' order.
    """
    count = min(workers(), len(items) // max(min_share, 1)) if _may_fork() else 1
    if count < 2:
        return [function(item) for item in items]
    counter = multiprocessing.get_context("fork").Value("q", 0)
    children = [_start(function, items, counter) for _ in range(1, count)]
    try:
        found = dict(_take(function, items, counter))
        for child in children:
            found.update(_finish(child))
        return [found[k] if k in found else function(item) for k, item in enumerate(items)]
    finally:
        for child in children:
            _end(child)


def run_tasks(tasks: Sequence[Callable[[], _Result]], *, min_share: int = 2) -> list[_Result]:
    """``[task() for task in tasks]``, computed on up to :func:`workers` cores (:func:`forked_map`)."""
    return forked_map(_call, tasks, min_share=min_share)


def _call(task: Callable[[], _Result]) -> _Result:
    return task()


class Pending(Generic[_Result]):
    """A call begun by :func:`start_call`: :meth:`result` waits for it; :meth:`close` (or leaving a ``with`` block)
    kills and reaps a child whose result was not taken."""

    def __init__(self, task: Callable[[], _Result], child: _Child | None) -> None:
        self._task, self._child = task, child
        self._value: list[_Result] = []

    @property
    def pid(self) -> int | None:
        """The child's process id while it has one (None where the call is made here, or after :meth:`close`)."""
        return self._child.pid if self._child is not None else None

    def result(self) -> _Result:
        """The call's result: the child's, or computed here where there was no child or it delivered none."""
        if not self._value:
            pairs = _finish(self._child) if self._child is not None else []
            self.close()
            self._value.append(pairs[0][1] if pairs else self._task())
        return self._value[0]

    def close(self) -> None:
        """End the child (killed if it is still running) and close its pipe."""
        if self._child is not None:
            _end(self._child)
            self._child = None

    def __enter__(self) -> Pending[_Result]:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()


def start_call(task: Callable[[], _Result]) -> Pending[_Result]:
    """``task()`` begun in a forked child while the caller goes on (work that would leave a core idle: writing a file,
    reading it back), where this process may fork (see the module) and has a second core (:func:`workers`); else it
    is computed by :meth:`Pending.result`.  The child sees the caller's memory as it is at this call: what the
    caller changes after it does not reach the task.  Its result must pickle."""
    if not _may_fork() or workers() < 2:
        return Pending(task, None)
    counter = multiprocessing.get_context("fork").Value("q", 0)
    return Pending(task, _start(_call, [task], counter))


def _may_fork() -> bool:
    """Whether this process may fork its workers: it can, and runs no other Python thread (see the module)."""
    return hasattr(os, "fork") and threading.active_count() == 1


def _take(function: Callable[[Any], Any], items: Sequence[Any], counter: Any) -> list[tuple[int, Any]]:
    """``(index, function(items[index]))`` for each index this process takes from ``counter`` until none is left."""
    done: list[tuple[int, Any]] = []
    while True:
        with counter.get_lock():
            index = counter.value
            counter.value = index + 1
        if index >= len(items):
            return done
        done.append((index, function(items[index])))


class _Child:
    """A forked child: its pid, the read end of its pipe, and whether it was reaped."""

    def __init__(self, pid: int, reader: int) -> None:
        self.pid, self.reader, self.reaped = pid, reader, False


def _start(function: Callable[[Any], Any], items: Sequence[Any], counter: Any) -> _Child:
    """Fork a child taking items from ``counter``, its pickled ``(index, result)`` pairs written to a pipe."""
    reader, writer = os.pipe()
    parent = os.getpid()
    pid = os.fork()
    if pid == 0:  # the child: compute, send, leave without running anything of the parent's
        code = 1
        try:
            os.close(reader)
            _die_with(parent)
            data = pickle.dumps(_take(function, items, counter), protocol=pickle.HIGHEST_PROTOCOL)
            view = memoryview(data)
            while view:
                view = view[os.write(writer, view) :]
            code = 0
        except BaseException:  # any: the caller computes what this child took and raises there
            code = 1
        finally:
            os._exit(code)
    os.close(writer)
    return _Child(pid, reader)


def _die_with(parent: int) -> None:
    """Have the kernel kill this child when its parent dies (Linux); leave at once if it is already gone."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:
        os._exit(1)


def _finish(child: _Child) -> list[tuple[int, Any]]:
    """The child's ``(index, result)`` pairs; none when it did not deliver them whole (the caller computes those)."""
    chunks = []
    while chunk := os.read(child.reader, 1 << 20):
        chunks.append(chunk)
    _, status = os.waitpid(child.pid, 0)
    child.reaped = True
    if os.waitstatus_to_exitcode(status) != 0:
        return []
    try:
        pairs = pickle.loads(b"".join(chunks))
    except Exception:  # a short or damaged message
        return []
    return pairs if isinstance(pairs, list) else []


def _end(child: _Child) -> None:
    """Close the pipe and reap the child (killed first: if it is not reaped yet, the caller was interrupted)."""
    with contextlib.suppress(OSError):
        os.close(child.reader)
    if not child.reaped:
        with contextlib.suppress(ProcessLookupError, ChildProcessError):
            os.kill(child.pid, signal.SIGKILL)
            os.waitpid(child.pid, 0)
        child.reaped = True
