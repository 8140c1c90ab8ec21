"""rbcad._forked: a list mapped on several cores by forked children gives what the plain map gives, in order, and a
child that fails or dies costs time only (its share is computed again in the caller, whose error is the user's)."""

from __future__ import annotations

import functools
import os
import signal
import threading
import time
from collections.abc import Iterator

import numpy as np
import pytest

from rbcad import _forked
from rbcad._forked import MAX_WORKERS, forked_map, run_tasks, set_workers, workers
from rbcad.errors import ParameterRangeError
from tests.helpers import SAMPLES

pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="no os.fork on this system")
CALLER = os.getpid()


@pytest.fixture
def three_workers(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """Three processes per map, also where the test runner keeps a thread of its own (pytest-xdist's workers)."""
    monkeypatch.setattr(_forked, "_may_fork", lambda: True)
    set_workers(3)
    yield
    set_workers(None)


def _square_and_pid(x: int) -> tuple[int, int]:
    time.sleep(0.005)  # long enough for every process to take items
    return x * x, os.getpid()


def test_the_map_is_the_plain_map_in_order_and_runs_in_as_many_processes(three_workers: None) -> None:
    items = list(range(60))
    results = forked_map(_square_and_pid, items, min_share=4)
    assert [r for r, _ in results] == [x * x for x in items]
    pids = {pid for _, pid in results}
    assert len(pids) == 3 and CALLER in pids  # the caller's items, and two children's
    for pid in pids - {CALLER}:  # every child reaped: no zombie left behind
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)


def test_a_short_list_stays_in_the_caller(three_workers: None) -> None:
    results = forked_map(_square_and_pid, list(range(7)), min_share=4)  # fewer than 2 x min_share
    assert {pid for _, pid in results} == {CALLER}


def test_a_process_with_other_threads_is_not_forked() -> None:
    """A thread could hold a lock at the fork that the child would wait for forever: no child then."""
    set_workers(3)
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    try:
        results = forked_map(_square_and_pid, list(range(30)), min_share=4)
    finally:
        stop.set()
        other.join()
        set_workers(None)
    assert {pid for _, pid in results} == {CALLER}


def _raise_on_four(x: int) -> int:
    time.sleep(0.002)
    if x == 4:
        raise ValueError(f"item {x} raised in the {'caller' if os.getpid() == CALLER else 'child'}")
    return x


def test_an_error_is_raised_in_the_caller_with_its_own_type(three_workers: None) -> None:
    # whoever takes item 4 fails; a child's failure makes the caller compute that item again and raise there
    with pytest.raises(ValueError, match="item 4 raised in the caller"):
        forked_map(_raise_on_four, list(range(30)), min_share=4)


def _die_in_a_child(x: int) -> int:
    if os.getpid() != CALLER:
        os.kill(os.getpid(), signal.SIGKILL)
    return -x


def test_children_killed_by_a_signal_cost_time_only(three_workers: None) -> None:
    results = run_tasks([lambda: time.sleep(0.05)] + [functools.partial(_die_in_a_child, x) for x in range(30)])
    assert results[0] is None
    results = results[1:]
    assert results == [-x for x in range(30)]  # every item the children took computed again in the caller


def _big(x: int) -> np.ndarray:
    return np.full(40_000, float(x))  # 320 kB each: many times a pipe's buffer


def test_results_larger_than_a_pipe_come_back_whole(three_workers: None) -> None:
    results = forked_map(_big, list(range(24)))
    assert all(np.array_equal(r, np.full(40_000, float(x))) for x, r in enumerate(results))


def test_the_number_of_workers_is_checked_where_it_is_set(monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(ParameterRangeError, match=rf"workers must lie in \[1, {MAX_WORKERS}\] or be None, got 0"):
        set_workers(0)
    monkeypatch.setenv("RBCAD_WORKERS", "two")
    with pytest.raises(ParameterRangeError, match=r"RBCAD_WORKERS must be an integer in \[1, 4\], got 'two'"):
        workers()
    monkeypatch.setenv("RBCAD_WORKERS", "1")
    assert workers() == 1
    monkeypatch.delenv("RBCAD_WORKERS")
    assert workers() == min(_forked.usable_cores(), MAX_WORKERS)


def test_measures_on_several_cores_are_those_on_one_bit_for_bit(three_workers: None) -> None:
    """The verification's integrals (rbcad.occ.verify.measures) split across processes: the same numbers."""
    from rbcad.occ.shapes import compound
    from rbcad.occ.step import read_step
    from rbcad.occ.verify import measures

    shape = compound([s.shape for s in read_step(SAMPLES / "as1-oc-214.stp").shapes])
    several = measures(shape)
    set_workers(1)
    one = measures(shape)
    assert np.array_equal(several.areas, one.areas) and np.array_equal(several.volumes, one.volumes)
    assert several.valid == one.valid


def _pid_and(value: list[int]) -> tuple[int, list[int]]:
    return os.getpid(), list(value)


def test_a_call_started_runs_in_a_child_beside_the_caller_on_memory_as_it_was(three_workers: None) -> None:
    """:func:`rbcad._forked.start_call`: the call runs in a forked child while the caller goes on, on the caller's
    memory as it was when it began (what the caller changes after reaches it not: a conversion's ``copy=False`` changes
    the shape the child measures only in the caller), its result taken once and kept, the child reaped."""
    values = [1, 2, 3]
    pending = _forked.start_call(functools.partial(_pid_and, values))
    values.append(4)
    child = pending.pid
    pid, seen = pending.result()
    assert pid == child and pid != CALLER and seen == [1, 2, 3]
    assert pending.result() == (pid, seen)
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)


def test_a_started_call_stays_in_the_caller_on_one_worker() -> None:
    """With one worker (``RBCAD_WORKERS=1``, a folder's child given one core) the call is made by ``result()``."""
    set_workers(1)
    try:
        pending = _forked.start_call(functools.partial(_pid_and, [5]))
        assert pending.result() == (CALLER, [5])
    finally:
        set_workers(None)


def _fails_in_a_child() -> int:
    if os.getpid() != CALLER:
        raise RuntimeError("in the child")
    return 7


def _slow() -> int:
    time.sleep(30)
    return 0


def test_a_started_call_whose_child_fails_is_made_again_by_the_caller_and_a_closed_one_is_killed(three_workers: None) -> None:
    """A child that raises (or dies) delivers nothing: ``result()`` makes the call itself, so an error is the caller's
    own; leaving the ``with`` block before taking the result kills and reaps a child still running."""
    assert _forked.start_call(_fails_in_a_child).result() == 7
    with _forked.start_call(_slow) as pending:
        pid = pending.pid
        assert pid is not None and pid != CALLER
    assert pending.pid is None
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)
