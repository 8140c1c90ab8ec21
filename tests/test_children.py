"""The files of a batch done by resident children (:mod:`rbcad.cli.children`): one child for many files, and what a
file is said to do is what it does in a child of its own.

A resident child does one file after another (no fork, no exit, no fresh memory for each: ~50 ms a file of the
corpus, measured); a death, a memory failure or an unexpected exception of a child that did other files before is
judged again in a fresh child; a timeout ends the child; the peak memory of a file is its own; a child retires
when earlier files left it cramped or after :data:`rbcad.cli.children._JOBS_PER_CHILD` files; no child outlives
its batch.
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path
from typing import Any

import pytest

from rbcad.cli.children import Limits, run_in_child, stream_batch

# rbcad's own batch mechanics (processes, pipes, limits): the OCP version cannot change them
pytestmark = [pytest.mark.second, pytest.mark.slow]

#: A minute and 2 GiB a file (the check's default memory).
LIMITS = Limits(60.0, 2048)


def _batch(jobs: list[tuple[str, Any]], limits: Limits = LIMITS, workers: int = 1, pause: float = 0.0) -> list[dict[str, Any]]:
    """Each ``(job, argument)`` through :func:`stream_batch` and :func:`run_in_child` (a failure as ``{"error"}``), in
    order; ``pause`` seconds in the parent before each file after the first."""
    results: dict[int, dict[str, Any]] = {}

    def one(pair: tuple[int, tuple[str, Any]]) -> tuple[int, dict[str, Any]]:
        index, (job, argument) = pair
        time.sleep(pause if index else 0.0)
        try:
            return index, run_in_child(f"tests.child_jobs:{job}", (argument,), Path(f"file-{index}.step"), limits)
        except Exception as exc:
            return index, {"error": str(exc)}

    stream_batch(enumerate(jobs), one, workers, on_result=lambda pair: results.__setitem__(*pair))
    return [results[i] for i in range(len(jobs))]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def _gone(pids: set[int], wait: float = 10.0) -> bool:
    deadline = time.monotonic() + wait
    while time.monotonic() < deadline:
        if not any(_alive(pid) for pid in pids):
            return True
        time.sleep(0.05)
    return False


def test_one_child_does_the_files_of_a_worker_and_none_outlives_the_batch() -> None:
    """20 files on 1 worker: one child; on 2 workers: two; all of them gone when the batch returns."""
    one = _batch([("whoami", "")] * 20)
    assert len({r["pid"] for r in one}) == 1 and one[0]["pid"] != os.getpid()
    two = _batch([("whoami", "")] * 20, workers=2)
    assert len({r["pid"] for r in two}) == 2
    assert _gone({r["pid"] for r in one + two})


@pytest.mark.parametrize("signal_number", [signal.SIGSEGV, signal.SIGABRT])
def test_a_death_after_other_files_is_judged_again_in_a_fresh_child(signal_number: int) -> None:
    """A file that would crash a child only because of earlier files succeeds, in a fresh child; the files after it
    go on in that worker's next child."""
    results = _batch([("mark_done", ""), ("die_unless_first", signal_number), ("whoami", "")])
    assert "error" not in results[1] and results[1]["fresh"]
    assert len({r["pid"] for r in results}) == 3


def test_a_file_that_crashes_any_child_is_its_error_and_the_batch_goes_on() -> None:
    """A file that kills every child, after other files: the fresh child's error (its signal), and the next file done."""
    results = _batch([("whoami", ""), ("die", ""), ("whoami", "")])
    assert results[1] == {"error": "file-1.step: it could not be read or checked (signal 11: no message)"}
    assert "pid" in results[2] and results[2]["pid"] != results[0]["pid"]


def test_a_refusal_keeps_the_child_and_a_timeout_ends_it() -> None:
    """rbcad's own refusal of a file is an answer (the child does the next file); a file past ``--timeout`` ends its
    child, with the timeout's line (not judged again: it had its time)."""
    refused = _batch([("whoami", ""), ("refuse", ""), ("whoami", "")])
    assert refused[1] == {"error": "not a STEP file"} and refused[0]["pid"] == refused[2]["pid"]
    timed = _batch([("whoami", ""), ("sleep", 600.0), ("whoami", "")], limits=Limits(5.0, 2048))
    assert timed[1] == {"error": "file-1.step: reading it took longer than --timeout 5 s (raise --timeout)"}
    assert timed[0]["pid"] != timed[2]["pid"] and _gone({timed[0]["pid"]})  # the sleeping child was killed


def test_a_file_peak_memory_is_its_own() -> None:
    """A file that touches 300 MiB, then one that touches none, in one child: the second's peak is ~300 MiB less."""
    big, small = _batch([("touch", 300), ("whoami", "")])
    assert big["pid"] == small["pid"]
    assert big["resources"]["peak_memory_mb"] - small["resources"]["peak_memory_mb"] > 250


def test_a_child_left_cramped_by_earlier_files_retires() -> None:
    """A file that leaves 40 % of ``--memory`` held in its child: the next file goes to a new child (it would have
    less than 3/4 of a fresh child's room)."""
    results = _batch([("hold", 800), ("whoami", ""), ("whoami", "")], limits=LIMITS)
    assert results[0]["pid"] != results[1]["pid"] == results[2]["pid"]


def test_a_child_retires_after_its_share_of_files() -> None:
    """:data:`~rbcad.cli.children._JOBS_PER_CHILD` files a child at most: what a process accumulates stays bounded."""
    from rbcad.cli.children import _JOBS_PER_CHILD

    results = _batch([("whoami", "")] * (_JOBS_PER_CHILD + 1))
    pids = [r["pid"] for r in results]
    assert len(set(pids[:_JOBS_PER_CHILD])) == 1 and pids[-1] != pids[0]


def test_a_child_killed_from_outside_between_files_costs_nothing() -> None:
    """A worker's idle child killed (the OOM killer, a user): the next file is done by a new child, not failed."""
    results = _batch([("die_when_idle", ""), ("whoami", ""), ("whoami", "")], pause=1.0)
    assert "error" not in results[1] and results[1]["pid"] != results[0]["pid"] == results[0]["idle_killer"]
