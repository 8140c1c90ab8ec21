"""Where the files of a batch are done: here (``--engine local``: threads, each waiting for a bounded child) or on
a Ray cluster (``--engine ray``: tasks, each running the same bounded child on a node).

Either way the per-file work is the same function of a path (``one(item) -> dict``, the file's JSON-ready report
or its error), so ``--timeout`` and ``--memory`` hold on every node, and the results are the same file for file.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from rbcad.cli.children import stream_batch
from rbcad.errors import RbcadError

__all__ = ["Engine", "ENGINES", "Indexed", "failed"]

#: The engines ``--engine`` chooses from.
ENGINES = ("local", "ray")


@dataclass(frozen=True)
class Engine:
    """``name`` (:data:`ENGINES`), ``jobs`` files at a time (local), the Ray cluster's ``address`` (ray: ``None`` or
    ``"local"`` starts one on this machine, ``"auto"`` or ``HOST:PORT`` joins one)."""

    name: str = "local"
    jobs: int = 1
    address: str | None = None

    def __post_init__(self) -> None:
        if self.name not in ENGINES:
            raise RbcadError(f"--engine must be one of {', '.join(ENGINES)}, got {self.name!r}")
        if self.address is not None and self.name != "ray":
            raise RbcadError(f"--address is for --engine ray, got --address {self.address!r} with --engine {self.name}")

    def stream(
        self,
        items: Iterable[Any],
        one: Callable[[Any], Any],
        on_result: Callable[[Any], None],
        total: int | None = None,
        lost: Callable[[Any, str], Any] | None = None,
    ) -> None:
        """``one(item)`` for every item, ``on_result`` with each result as it is done (no result kept).

        ``lost(item, message)`` is the result of an item whose Ray worker was lost on every try (ray only).
        """
        if self.name == "local":
            stream_batch(items, one, self.jobs, on_result, total)
            return
        from rbcad.cli.ray_engine import ray_batch

        ray_batch(items, one, address=self.address, on_result=on_result, total=total, lost=lost)

    def ordered(
        self, items: Sequence[Any], one: Callable[[Any], dict[str, Any]], on_result: Callable[[dict[str, Any]], None] | None = None
    ) -> list[dict[str, Any]]:
        """``one(item)`` for every item; the results in ``items``' order (``on_result`` with each as it is done)."""
        reports: list[dict[str, Any] | None] = [None] * len(items)

        def done(pair: tuple[int, dict[str, Any]]) -> None:
            reports[pair[0]] = pair[1]
            if on_result is not None:
                on_result(pair[1])

        def lost(pair: tuple[int, Any], message: str) -> tuple[int, dict[str, Any]]:
            return pair[0], failed(one, pair[1], message)

        self.stream(enumerate(items), Indexed(one), done, total=len(items), lost=lost)
        return [r for r in reports if r is not None]


@dataclass(frozen=True)
class Indexed:
    """``one`` of an ``(index, item)`` pair: ``(index, one(item))`` (picklable, for a Ray task)."""

    one: Callable[[Any], dict[str, Any]]

    def __call__(self, pair: tuple[int, Any]) -> tuple[int, dict[str, Any]]:
        return pair[0], self.one(pair[1])


def failed(one: Callable[[Any], dict[str, Any]], item: Any, message: str) -> dict[str, Any]:
    """The report of an item that could not be done at all: ``one.failed(item, message)`` where the job says how
    (:class:`rbcad.cli.check.CheckJob`, :class:`rbcad.cli.folders.FolderJob`), else ``{"file", "error"}``."""
    how = getattr(one, "failed", None)
    return how(item, message) if how is not None else {"file": str(item), "error": message}
