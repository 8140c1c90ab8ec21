"""Many files on a Ray cluster (or a Ray started here): the engine beside :func:`rbcad.cli.children.stream_batch`.

* :func:`ray_batch` — ``one(item)`` for every item as a Ray task of one CPU, a bounded number in flight, each
  report handed to ``on_result`` as it is done (in the order of completion; none kept).  ``one`` is the same
  function the local engine runs (paths in, JSON-ready dicts out: OpenCascade's shapes do not pickle); it starts
  its bounded child (:func:`rbcad.cli.children.run_in_child`) in the Ray worker, so ``--timeout`` and ``--memory``
  hold there and a file that crashes OpenCascade kills that child only.
* A task whose Ray worker (or node) is lost — killed, out of memory, a machine gone — is run again, up to
  ``max_retries`` times; one lost every time is ``{"file": ITEM, "error": "ITEM: lost its Ray worker N times
  (WorkerCrashedError)"}``, never missing.  What ``one`` raises is not retried: rbcad's failures are its results.

Ray is an optional dependency (the ``cluster`` extra) imported only when :func:`ray_batch` runs: without it,
``import rbcad.cli`` works and :func:`ray_batch` raises one line saying how to install it.

Ctrl-C and SIGTERM (:mod:`rbcad.cli.interrupts`): the tasks not done are cancelled (``force=True``: their workers
are killed, and with them the children they started), a Ray started here is shut down, and the
:class:`KeyboardInterrupt` goes on to the caller, whose line counts the files reported.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterable, Iterator, Sized
from types import FrameType
from typing import Any, TypeVar

from rbcad.cli import interrupts
from rbcad.errors import RbcadError

__all__ = ["ray_batch", "NEEDS_RAY", "IN_FLIGHT_PER_CPU"]

#: The error without Ray installed.
NEEDS_RAY = "--engine ray needs Ray: pip install 'rbcad[cluster]'"
#: Tasks in flight per CPU of the cluster: enough that a CPU never waits for the next task to be sent.
IN_FLIGHT_PER_CPU = 2
#: How long the driver waits for a task before it looks at the signals again (s): Ctrl-C is acted on within it.
_POLL_SECONDS = 0.2
Item = TypeVar("Item")


def ray_batch(
    items: Iterable[Item],
    one: Callable[[Item], dict[str, Any]],
    *,
    address: str | None,
    on_result: Callable[[dict[str, Any]], None],
    in_flight: int | None = None,
    max_retries: int = 3,
    total: int | None = None,
    lost: Callable[[Item, str], dict[str, Any]] | None = None,
) -> None:
    """``one(item)`` for every item as a Ray task (one CPU each); each report to ``on_result`` as it is done.

    Parameters
    ----------
    items : iterable
        The items (paths, or small picklable records of paths), read lazily: no more than ``in_flight`` are
        taken ahead of the reports.
    one : callable
        ``one(item) -> dict``: the item's JSON-ready report, or its failure as ``{"file": ..., "error": ...}``
        (as for :func:`rbcad.cli.children.stream_batch`).  Pickled once (cloudpickle) and run in Ray's worker
        processes: it and the modules it names must be importable there.  What it raises is not retried and ends
        the batch, raised here as it was raised there (Ray's traceback text dropped).
    address : str or None
        ``None`` or ``"local"``: start a Ray here with as many CPUs as this process may use, shut down at the
        end; ``"auto"`` (the cluster this machine belongs to, or ``RAY_ADDRESS``) or ``"HOST:PORT"``: connect to
        a cluster, and disconnect at the end.  If this process is connected to Ray already (its own
        :func:`ray.init`), that connection is used and left open, whatever ``address`` says.
    on_result : callable
        Called with each report in the driver's main thread, in the order of completion.
    in_flight : int, optional
        The most tasks submitted and not yet reported; by default :data:`IN_FLIGHT_PER_CPU` times the
        cluster's CPUs.
    max_retries : int
        How many times a task whose worker or node was lost is run again (Ray's ``max_retries``).
    total : int, optional
        How many items there are, for the interrupt line (``N of M files done``); ``len(items)`` by default
        when ``items`` has one, else the line gives no count.
    lost : callable, optional
        ``lost(item, message)``: the report of an item that lost its worker every time; by default
        ``{"file": str(item), "error": message}``.

    Raises
    ------
    RbcadError
        Ray is not installed (:data:`NEEDS_RAY`), an argument is out of range, or Ray could not be started or
        reached (one line).
    KeyboardInterrupt
        Ctrl-C or SIGTERM (:class:`rbcad.cli.interrupts.Interrupted`), after the tasks were cancelled.
    """
    if in_flight is not None and in_flight < 1:
        raise RbcadError(f"in_flight must be at least 1, got {in_flight}")
    if max_retries < 0:
        raise RbcadError(f"max_retries must be at least 0, got {max_retries}")
    ray = _import_ray()
    if total is None and isinstance(items, Sized):
        total = len(items)
    started_here = not ray.is_initialized() and address in (None, "local")
    with _quiet(ray), _connected(ray, address), _handlers_raise_their_own():
        task = ray.remote(num_cpus=1, max_retries=max_retries, retry_exceptions=False)(_run)
        limit = in_flight or IN_FLIGHT_PER_CPU * max(1, int(ray.cluster_resources().get("CPU", 1)))
        shared = ray.put(one)
        pending: dict[Any, Item] = {}
        try:
            with interrupts.batch(total or 0) as progress:
                for item, report, why in _streamed(ray, iter(items), lambda item: task.remote(shared, item), pending, limit):
                    if report is None:
                        report = (lost or _lost)(item, f"{item}: lost its Ray worker {max_retries + 1} times ({why})")
                    with interrupts.deferred():  # the report and the progress step whole, and none after the signal
                        progress.done += 1
                        on_result(report)
        except BaseException:  # Ctrl-C, SIGTERM, a raising one: nothing more starts, the tasks under way end
            # Trap (Ray 2.60): cancelling tasks that the terminal's SIGINT is ending in their workers at the same
            # moment can fail a check in the driver's task manager ("Tried to complete task that was not pending"),
            # which prints Ray's bug notice and aborts the command; a Ray started here is shut down instead (its
            # workers, and their children, end with it), a cluster's tasks are cancelled
            if not started_here:
                for ref in pending:
                    with contextlib.suppress(Exception):
                        ray.cancel(ref, force=True)
            raise


def _streamed(
    ray: Any, items: Iterator[Item], submit: Callable[[Item], Any], pending: dict[Any, Item], limit: int
) -> Iterator[tuple[Item, dict[str, Any] | None, str]]:
    """Each item with its report as its task completes, ``limit`` tasks in flight; the report None and the name of
    Ray's error when the item's worker (or node) was lost on every attempt.

    ``pending`` holds the tasks submitted and not yet yielded (the caller cancels them when interrupted).
    """
    exhausted = False
    while True:
        while not exhausted and len(pending) < limit:
            item = next(items, _END)
            if item is _END:
                exhausted = True
            else:
                pending[submit(item)] = item
        if not pending:
            return
        done, _ = ray.wait(list(pending), num_returns=1, timeout=_POLL_SECONDS)
        for ref in done:
            report: dict[str, Any] | None = None
            why = ""
            try:
                report = ray.get(ref)
            except ray.exceptions.RayTaskError as exc:  # one raised: the batch ends, as under the local engine
                # out of ``pending`` first: the caller cancels what is pending, and cancelling a task that has ended
                # can fail the check of Ray 2.60's task manager ("Tried to complete task that was not pending"),
                # which aborts the driver (seen in 1 of 2 runs of the test after other batches)
                pending.pop(ref)
                cause = getattr(exc, "cause", None)
                raise (cause if isinstance(cause, Exception) else exc) from None  # its own class and line, not Ray's traceback
            except ray.exceptions.RayError as exc:  # the worker or its node lost on every attempt
                why = type(exc).__name__
            yield pending.pop(ref), report, why


#: The end of the items (``next``'s default).
_END: Any = object()


def _lost(item: object, message: str) -> dict[str, Any]:
    return {"file": str(item), "error": message}


def _run(one: Callable[[Any], dict[str, Any]], item: Any) -> dict[str, Any]:
    """The task: ``one(item)`` in a Ray worker (its report crosses back as a plain dict); its child's forked workers
    are its share of the node's cores, the node running one task per CPU (:func:`rbcad.cli.children.sharing_cores`)."""
    from rbcad._forked import usable_cores
    from rbcad.cli.children import sharing_cores

    with _main_not_run_again(), sharing_cores(usable_cores()):
        return one(item)


@contextlib.contextmanager
def _main_not_run_again() -> Iterator[None]:
    """The children of rbcad's fork server, started in the block, do not run this process's ``__main__`` again.

    Trap (multiprocessing, in a Ray worker): a child of a fork server first runs its parent's main script again, by
    its path, as ``__mp_main__``; a Ray worker's is Ray's ``default_worker.py``, which imports all of Ray: ~1 s more
    for every file (18 ms without).  Without a ``__file__`` on ``__main__`` for the block, multiprocessing has no
    script to run; rbcad's jobs are named by module (``"module:function"``) and need none.
    """
    main = sys.modules.get("__main__")
    path = getattr(main, "__file__", None)
    if main is None or path is None or getattr(main, "__spec__", None) is not None:
        yield
        return
    del main.__file__
    try:
        yield
    finally:
        main.__file__ = path


def _import_ray() -> Any:
    """The ``ray`` module, or the one-line :class:`~rbcad.errors.RbcadError` saying how to install it."""
    try:
        import ray
    except ImportError:
        raise RbcadError(NEEDS_RAY) from None
    return ray


@contextlib.contextmanager
def _connected(ray: Any, address: str | None) -> Iterator[None]:
    """Ray started or reached for the block (see :func:`ray_batch`'s ``address``), quiet; shut down or left after it."""
    if ray.is_initialized():
        yield
        return
    local = address in (None, "local")
    options: dict[str, Any] = {
        "log_to_driver": False,  # the workers' output (OpenCascade's messages) stays out of the command's
        "logging_level": logging.ERROR,  # no banner, no notice of Ray's defaults (its token authentication)
        "include_dashboard": False,
    }
    if local:
        from rbcad._forked import usable_cores

        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # a Ray started for one command reports nothing
        options |= {"address": "local", "num_cpus": usable_cores()}
    else:
        options["address"] = address
    with _handlers_kept():  # ray.init sets its own SIGTERM handler: the command's (rbcad.cli.interrupts) stay
        try:
            ray.init(**options)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            ray.shutdown()
            where = "start Ray here" if local else f"reach the Ray cluster at {address}"
            raise RbcadError(f"--engine ray: cannot {where}: {_one_line(exc)}") from None
    try:
        yield
    finally:
        with _handlers_kept():
            ray.shutdown()  # a Ray started here ends (its workers and their children with it); a cluster stays


@contextlib.contextmanager
def _quiet(ray: Any) -> Iterator[None]:
    """No line of Ray's on the command's stdout or stderr during the block.

    Trap (Ray 2.60): even with ``log_to_driver=False`` the driver prints what the cluster publishes about its
    workers (``(raylet) A worker died or was killed ...``, ``Task _run failed. There are 1 retries remaining``) on
    *stdout*, from a thread of its own, where ``--json`` output goes.  Ray's debugger silences the same printer
    with this module flag (``ray.util.rpdb``); a Ray without it prints them (tests/test_ray_engine.py would see it).
    """
    module = ray._private.worker
    old = getattr(module, "_worker_logs_enabled", None)
    if old is not None:
        module._worker_logs_enabled = False
    try:
        yield
    finally:
        if old is not None:
            module._worker_logs_enabled = old


@contextlib.contextmanager
def _handlers_raise_their_own() -> Iterator[None]:
    """What a SIGINT or SIGTERM handler raises comes out of the block as it was raised.

    Trap (Ray 2.60): a signal that comes while the driver waits in Ray's C++ code (``ray.wait``, ``ray.get``) has
    its handler run there, and Ray replaces what the handler raised by a plain :class:`KeyboardInterrupt`: the
    command's :class:`~rbcad.cli.interrupts.Interrupted` (SIGTERM's exit code 143 with it) would be lost.  The
    handlers are wrapped for the block so that the exception they raise is kept, and raised in place of Ray's.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    raised: list[BaseException] = []
    old = {number: signal.getsignal(number) for number in interrupts.SIGNALS}

    def keeping(handler: Callable[[int, FrameType | None], Any]) -> Callable[[int, FrameType | None], Any]:
        def kept(signum: int, frame: FrameType | None) -> Any:
            try:
                return handler(signum, frame)
            except BaseException as exc:
                raised.append(exc)
                raise

        return kept

    for number, handler in old.items():
        if callable(handler):
            signal.signal(number, keeping(handler))
    try:
        yield
    except KeyboardInterrupt as exc:
        if raised and exc is not raised[0]:
            raise raised[0].with_traceback(None) from None
        raise
    finally:
        for number, handler in old.items():
            if callable(handler):
                signal.signal(number, handler)


@contextlib.contextmanager
def _handlers_kept() -> Iterator[None]:
    """The SIGINT and SIGTERM handlers after the block as before it (when called in the main thread)."""
    try:
        old = {number: signal.getsignal(number) for number in interrupts.SIGNALS}
    except ValueError:
        old = {}
    try:
        yield
    finally:
        for number, handler in old.items():
            with contextlib.suppress(ValueError, TypeError):  # not the main thread; a handler set from C
                signal.signal(number, handler)


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__
