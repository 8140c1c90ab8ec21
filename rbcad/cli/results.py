"""Resumable results of a batch: one JSON line per finished file, appended as each is done (``--results FILE``).

A corpus run stops — a node lost, Ctrl-C, a time limit, ``kill -9`` — and must not start again from zero. With
``--results FILE.jsonl`` every file of ``check``, ``convert`` or ``export`` is appended to FILE as soon as it is
done, as one line::

    {"path": PATH, "size": BYTES, "mtime_ns": NS, "sha256": HEX, "outcome": WORD, "result": REPORT}   (or "error": MESSAGE)

``outcome`` is the file's verdict in one word (``check``: ok, review, error; ``convert``/``export``: written,
incomplete, skipped, error), so that a summary of a million lines counts them without parsing the reports.

A second run with the same FILE skips every file recorded with the same path, size and modification time and does
the rest; so a run killed at any point and started again ends with every file recorded exactly once (a file
changed in between is recorded again, and its latest line counts). The line is written with one ``write`` on a
file opened for appending and flushed at once; a line cut short by a kill of the writer is cut off when FILE is
opened again. Memory is flat in the number of files: what was recorded is kept as one 64-bit key per file
(:class:`Recorded`, 8 MB for a million files), the folders are walked lazily (:func:`walk`), and the summary is
read back from FILE as a stream (:func:`tally`: the outcomes, one pass; :func:`latest`: the records).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from array import array
from collections import Counter
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rbcad.cli.engines import Engine, failed
from rbcad.constants import STEP_SUFFIXES
from rbcad.errors import StepError

__all__ = ["Results", "Recorded", "Fingerprinted", "record_each", "walk", "latest", "tally", "file_key", "path_key", "fingerprint"]

#: Bytes read at a time when a file is hashed.
_CHUNK = 1 << 20


def path_key(path: str) -> int:
    """A 64-bit key of ``path`` (BLAKE2b): what identifies a file's lines in FILE."""
    return int.from_bytes(hashlib.blake2b(path.encode("utf-8", "surrogateescape"), digest_size=8).digest(), "little")


def file_key(path: str, size: int, mtime_ns: int) -> int:
    """A 64-bit key of a file as it was: its path, size and modification time (BLAKE2b)."""
    text = f"{path}\0{size}\0{mtime_ns}".encode("utf-8", "surrogateescape")
    return int.from_bytes(hashlib.blake2b(text, digest_size=8).digest(), "little")


def fingerprint(path: str | os.PathLike[str]) -> dict[str, Any]:
    """``{"path", "size", "mtime_ns", "sha256"}`` of a file (its absolute path): what its line in FILE starts with."""
    status = os.stat(path)
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        while chunk := handle.read(_CHUNK):
            digest.update(chunk)
    return {"path": os.path.abspath(path), "size": status.st_size, "mtime_ns": status.st_mtime_ns, "sha256": digest.hexdigest()}


@dataclass(frozen=True)
class Fingerprinted:
    """``one`` of an item, with the :func:`fingerprint` of its file taken where it runs: ``(stamp, one(item))``
    (picklable, for a Ray task: the file is hashed on the node that reads it)."""

    one: Callable[[Any], dict[str, Any]]
    source_of: Callable[[Any], str | os.PathLike[str]]

    def __call__(self, item: Any) -> tuple[dict[str, Any], dict[str, Any]]:
        return fingerprint(self.source_of(item)), self.one(item)


class Recorded:
    """The files FILE records, as sorted 64-bit keys (:func:`file_key`): ``path in recorded`` if it is unchanged."""

    def __init__(self, keys: Iterable[int]) -> None:
        self._keys = np.unique(np.fromiter(keys, dtype=np.uint64))

    def __len__(self) -> int:
        return int(self._keys.shape[0])

    def __contains__(self, path: object) -> bool:
        try:
            status = os.stat(str(path))
        except OSError:
            return False
        key = np.uint64(file_key(os.path.abspath(str(path)), status.st_size, status.st_mtime_ns))
        where = int(np.searchsorted(self._keys, key))
        return where < self._keys.shape[0] and self._keys[where] == key


#: The start of every line :meth:`Results.append` writes: read without parsing the rest (a check report is kilobytes).
_STAMP = re.compile(rb'\{"path": ("(?:[^"\\]|\\.)*"), "size": (-?\d+), "mtime_ns": (-?\d+)(?:, "sha256": "[0-9a-f]*", "outcome": "(\w+)")?')


def _entries(path: Path) -> Iterator[tuple[bytes, tuple[str, int, int], str]]:
    """``(line, (path, size, mtime_ns), outcome)`` of every whole line of FILE that records a file, in order, read
    from the line's start alone where it has the form :meth:`Results.append` writes, else from the line parsed; a
    line cut short (the last one, of a killed writer) or not JSON is passed over."""
    with open(path, "rb") as handle:
        for raw in handle:
            if not raw.endswith(b"\n"):
                return
            match = _STAMP.match(raw)
            if match:
                yield raw, (json.loads(match.group(1)), int(match.group(2)), int(match.group(3))), (match.group(4) or b"").decode()
                continue
            try:
                record = json.loads(raw)
            except ValueError:
                continue
            if isinstance(record, dict) and isinstance(record.get("path"), str):
                stamp = (record["path"], int(record.get("size", -1)), int(record.get("mtime_ns", -1)))
                yield raw, stamp, str(record.get("outcome", ""))


def latest(path: str | os.PathLike[str]) -> Iterator[dict[str, Any]]:
    """The lines of FILE, the latest one of each path only, in file order: two passes, 8 bytes per line kept, and
    only the lines kept parsed whole."""
    source = Path(path)
    keep = _last_of_each_path(np.fromiter((path_key(stamp[0]) for _, stamp, _ in _entries(source)), dtype=np.uint64))
    for index, (raw, _, _) in enumerate(_entries(source)):
        if index < keep.shape[0] and keep[index]:
            try:
                record = json.loads(raw)
            except ValueError:  # its start was whole, its rest is not
                continue
            if isinstance(record, dict):
                yield record


def _last_of_each_path(keys: np.ndarray) -> np.ndarray:
    """A mask of ``keys`` (one path key per line): True at the last line of each path."""
    keep = np.zeros(keys.shape[0], dtype=bool)
    if keys.shape[0]:
        _, first_from_end = np.unique(keys[::-1], return_index=True)
        keep[keys.shape[0] - 1 - first_from_end] = True
    return keep


class _Outcomes:
    """Each line's path key and outcome, 9 bytes a line: the latest outcome of each path counted at the end."""

    def __init__(self) -> None:
        self.words: dict[str, int] = {}
        self.keys, self.codes = array("Q"), array("B")

    def add(self, path: str, outcome: str) -> None:
        self.keys.append(path_key(path))
        self.codes.append(self.words.setdefault(outcome, len(self.words)) % 256)

    def counts(self) -> Counter[str]:
        if not self.keys:
            return Counter()
        mask = _last_of_each_path(np.frombuffer(self.keys, dtype=np.uint64))
        counts = np.bincount(np.frombuffer(self.codes, dtype=np.uint8)[mask], minlength=len(self.words))
        return Counter({word: int(counts[code]) for word, code in self.words.items() if counts[code]})


def tally(path: str | os.PathLike[str]) -> Counter[str]:
    """How many files FILE records with each outcome, the latest line of each path only: one pass over FILE reading
    each line's start alone (9 bytes kept per line), for a summary of a million lines in seconds."""
    outcomes = _Outcomes()
    for _, stamp, outcome in _entries(Path(path)):
        outcomes.add(stamp[0], outcome)
    return outcomes.counts()


class Results:
    """FILE, opened for a run: what it records already (:attr:`recorded`) and :meth:`append` for each file done.

    Opening cuts off a last line left unfinished by a writer that was killed; a FILE that is a folder, or cannot be
    written, is a one-line :class:`~rbcad.errors.StepError` naming ``--results``.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        if self.path.is_dir():
            raise StepError(f"--results must be a file (JSON lines), got the folder {str(path)!r}")
        try:
            self._cut_unfinished_line()
            self._handle = open(self.path, "ab", buffering=0)  # noqa: SIM115 (open for the run; close() and __exit__ end it)
        except OSError as exc:
            raise StepError(f"--results {str(path)!r}: cannot be written ({exc.strerror})") from None
        self._outcomes = _Outcomes()
        self.recorded = Recorded(self._read_stamps())

    def _read_stamps(self) -> Iterator[int]:
        for _, stamp, outcome in _entries(self.path):
            self._outcomes.add(stamp[0], outcome)
            yield file_key(*stamp)

    def _cut_unfinished_line(self) -> None:
        if not self.path.exists():
            return
        with open(self.path, "rb+") as handle:
            size = handle.seek(0, os.SEEK_END)
            if size == 0:
                return
            handle.seek(max(0, size - _CHUNK))
            tail = handle.read()
            if tail.endswith(b"\n"):
                return
            cut = tail.rfind(b"\n")
            handle.truncate(size - len(tail) + cut + 1 if cut >= 0 else max(0, size - len(tail)))

    def append(self, stamp: dict[str, Any], outcome: str, report: dict[str, Any]) -> None:
        """One line: the file's ``stamp`` (:func:`fingerprint`), its ``outcome`` (one word) and its ``report``, or its
        ``"error"``."""
        entry = stamp | {"outcome": outcome} | ({"error": report["error"]} if "error" in report else {"result": report})
        self._handle.write((json.dumps(entry) + "\n").encode())
        self._outcomes.add(stamp["path"], outcome)

    def tally(self) -> Counter[str]:
        """:func:`tally` of FILE as it stands (what it recorded when opened and every line appended since), without
        reading it again."""
        return self._outcomes.counts()

    def close(self) -> None:
        """Flush FILE to the disk and close it."""
        os.fsync(self._handle.fileno())
        self._handle.close()

    def __enter__(self) -> Results:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def record_each(
    path: str | os.PathLike[str],
    engine: Engine,
    items: Iterable[Any],
    one: Callable[[Any], dict[str, Any]],
    source_of: Callable[[Any], Path],
    outcome: Callable[[dict[str, Any]], str],
    on_done: Callable[[dict[str, Any], str], None],
) -> tuple[int, Counter[str]]:
    """``one(item)`` by ``engine`` for every item whose file (``source_of(item)``) the results file ``path`` does not
    record unchanged, each report appended with its ``outcome`` as it is done, then ``on_done(report, file)``; a task whose
    worker is lost every time is recorded with ``one``'s own form of the error (:func:`rbcad.cli.engines.failed`).

    Returns how many files ``path`` recorded before, and how many of its files have each outcome now (its latest
    line per file, :meth:`Results.tally`)."""
    with Results(path) as results:
        recorded = results.recorded

        def done(pair: tuple[dict[str, Any], dict[str, Any]]) -> None:
            stamp, report = pair
            results.append(stamp, outcome(report), report)
            on_done(report, stamp["path"])

        def lost(item: Any, message: str) -> tuple[dict[str, Any], dict[str, Any]]:
            return fingerprint(source_of(item)), failed(one, item, message)

        engine.stream((item for item in items if source_of(item) not in recorded), Fingerprinted(one, source_of), done, lost=lost)
        return len(recorded), results.tally()


def walk(paths: Iterable[str | os.PathLike[str]], recorded: Recorded | None = None) -> Iterator[Path]:
    """The STEP files named and under the folders named (``*.step`` / ``*.stp``, any case), lazily, in a stable order
    (each folder's entries sorted), those in ``recorded`` left out; a path that does not exist is an error."""
    for given in paths:
        root = Path(given)
        if not root.exists():
            raise StepError(f"{root}: no such file or folder")
        files = [root] if not root.is_dir() else _under(root)
        for path in files:
            if recorded is None or path not in recorded:
                yield path


def _under(root: Path) -> Iterator[Path]:
    for folder, folders, names in os.walk(root):
        folders.sort()
        for name in sorted(names):
            if os.path.splitext(name)[1].lower() in STEP_SUFFIXES:
                path = Path(folder) / name
                if path.is_file():
                    yield path
