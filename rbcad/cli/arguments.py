"""What a user typed, checked in one place and refused in one wording (the contract of ``docs/cli.md``).

Every subcommand checks its arguments here before any work, so a refused command writes nothing and the same
mistake reads the same in every subcommand.  Each refusal is an :class:`~rbcad.errors.RbcadError` of one line,
which :func:`rbcad.cli.main.main` prints as ``rbcad: error: MESSAGE`` with exit code 2:

* a value: ``OPTION must RULE (WHY), got VALUE`` -- ``OPTION`` as typed (``--degree``, ``--param sweep``,
  ``INPUT``), ``RULE`` what is allowed (``lie in [2, 12]``, ``be > 0``, ``be a non-zero vector``), ``WHY`` (where
  the rule is not obvious) the reason, ``VALUE`` as typed;
* a file to read: ``PATH: PROBLEM`` -- one of :data:`READ_PROBLEMS` (the classification of
  :func:`rbcad.occ.steptext.refuse_unreadable`, which ``rbcad check`` applies to every file of a batch too);
* a file to write: ``OPTION must end in SUFFIXES (WHAT), got 'PATH'`` for a wrong suffix, checked against what
  the subcommand writes; ``cannot write 'PATH': REASON`` for a folder that does not exist, a read-only file, ...
  (:func:`rbcad._files.writable_target`).
"""

from __future__ import annotations

import os
import re
import stat
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from rbcad._validate import integer, shown, vector
from rbcad.constants import STEP_SUFFIXES
from rbcad.errors import ParameterRangeError, RbcadError, StepError

__all__ = [
    "step_input",
    "step_files",
    "output_suffix",
    "output_folder",
    "distinct_output",
    "ranged_int",
    "direction",
    "as_options",
    "construction",
    "usage_error",
    "suffixes",
    "READ_PROBLEMS",
]

#: Every way a file to read is refused, as the message ends (``PATH: PROBLEM``); ``docs/cli.md`` lists them.
READ_PROBLEMS = (
    "no such file or folder",
    "is a folder, not a STEP file",
    "the file is empty",
    "a binary file, not STEP (ISO 10303-21) text",
    "not a STEP file (it does not start with ISO-10303-21)",
    "truncated (no END-ISO-10303-21 at the end)",
    "cannot be read (REASON)",
    "a folder with no STEP files (*.step, *.stp, any case)",
)


def suffixes(allowed: Sequence[str]) -> str:
    """``.a``, ``.a or .b``, ``.a, .b or .c``: the suffixes of a message."""
    return allowed[0] if len(allowed) == 1 else f"{', '.join(allowed[:-1])} or {allowed[-1]}"


def step_input(path: str | os.PathLike[str], *, folders: bool = True) -> Path:
    """``path`` when it is a STEP file (complete, by its first and last bytes) or, with ``folders``, a folder.

    Raises
    ------
    StepError
        ``PATH: no such file or folder``, ``PATH: is a folder, not a STEP file`` (without ``folders``), or the
        problem :func:`rbcad.occ.steptext.refuse_unreadable` finds: empty, binary, not STEP, truncated.
    """
    from rbcad.occ.steptext import refuse_unreadable

    source = Path(path)
    if source.is_dir() and folders:
        return source
    if not source.is_dir() and not source.exists():
        raise StepError(f"{source}: no such file or folder")
    refuse_unreadable(source)
    return source


def step_files(folder: Path) -> list[Path]:
    """Every ``*.step`` / ``*.stp`` file (any case) under ``folder``, sorted; none is ``PATH: a folder with no STEP files``."""
    found = sorted(p for p in folder.rglob("*") if p.suffix.lower() in STEP_SUFFIXES and p.is_file())
    if not found:
        raise StepError(f"{folder}: a folder with no STEP files ({', '.join('*' + s for s in STEP_SUFFIXES)}, any case)")
    return found


def output_suffix(option: str, path: str | os.PathLike[str], allowed: Sequence[str], what: str) -> Path:
    """``path`` when its suffix (any case) is one of ``allowed`` and its folder can be written, before any work
    (a special file -- a character device such as ``/dev/stdout``, a FIFO, a link to one -- whatever its name).

    ``what`` says what the subcommand writes there (``"STEP"``, ``"the format"``).  Raises
    ``OPTION must end in .a or .b (WHAT), got 'PATH'``, or the :class:`~rbcad.errors.WriteError` of
    :func:`rbcad._files.writable_target`.
    """
    from rbcad._files import writable_target

    target = Path(path)
    if target.suffix.lower() not in allowed and not _is_special(target):
        raise ParameterRangeError(f"{option} must end in {suffixes(allowed)} ({what}), got {str(path)!r}")
    return writable_target(target)


def _is_special(path: Path) -> bool:
    """``path`` is (or links to) a special file: a stream (a character device such as ``/dev/stdout``, a FIFO a
    viewer reads), whose name says nothing of the format, or what :func:`rbcad._files.writable_target` refuses by
    what it is (a block device, a socket)."""
    try:
        mode = path.stat().st_mode
    except OSError:
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


def output_folder(option: str, path: str | os.PathLike[str]) -> Path:
    """The folder ``path``, made (with its parents) when it is missing; a file there is ``OPTION must be a folder``."""
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise ParameterRangeError(f"{option} must be a folder (made if missing), got the file {str(path)!r}")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise StepError(f"{option} {str(path)!r}: cannot make the folder ({exc.strerror})") from None
    return folder


def distinct_output(source: str | os.PathLike[str], target: str | os.PathLike[str]) -> None:
    """Nothing when ``target`` is not ``source`` (links resolved), else ``OUTPUT must differ from INPUT``."""
    if Path(source).resolve() == Path(target).resolve():
        raise RbcadError(f"OUTPUT must differ from INPUT (the input is never overwritten), got {shown(str(target))} for both")


def ranged_int(option: str, value: int, low: int, high: int, why: str = "") -> int:
    """``value`` when ``low <= value <= high``, else ``OPTION must lie in [LOW, HIGH] (WHY), got VALUE``."""
    try:
        return integer(option, value, low, high)
    except ParameterRangeError:
        if not why:
            raise
        raise ParameterRangeError(f"{option} must lie in [{low}, {high}] ({why}), got {value}") from None


def direction(option: str, value: Any) -> tuple[float, float, float]:
    """A finite, non-zero 3-vector (a plane's normal), else ``OPTION must be a non-zero vector, got (X, Y, Z)``."""
    array = vector(option, value, 3)
    if not np.any(array):
        raise ParameterRangeError(f"{option} must be a non-zero vector, got {','.join(f'{v:g}' for v in array)}")
    return (float(array[0]), float(array[1]), float(array[2]))


@contextmanager
def as_options(options: Mapping[str, str]) -> Iterator[None]:
    """Inside, an rbcad error whose message starts with a library parameter's name names the option instead.

    ``options`` maps the parameter to the option as typed (``{"degree": "--param degree"}``): the library's
    ``degree must lie in [2, 12], got 99`` reaches the user as ``--param degree must lie in [2, 12], got 99``.
    """
    try:
        yield
    except RbcadError as exc:
        message = str(exc)
        for parameter, option in options.items():
            if message.startswith(f"{parameter} "):
                raise type(exc)(option + message[len(parameter) :]) from None
        raise


def construction(option: str, name: str) -> Any:
    """The named construction (:mod:`rbcad.circles.registry`), else ``OPTION must be one of NAMES, got 'NAME'``."""
    from rbcad.circles.registry import CONSTRUCTIONS

    if name not in CONSTRUCTIONS:
        raise ParameterRangeError(f"{option} must be a construction of 'rbcad list' ({', '.join(CONSTRUCTIONS)}), got {shown(name)}")
    return CONSTRUCTIONS[name]


#: argparse's own refusals -> the contract's words (Python 3.11's wording; anything else passes as it is).
_ARGPARSE_WORDS = (
    (
        re.compile(r"argument (?P<option>\S+): invalid choice: (?P<value>.+?) \(choose from (?P<choices>.+)\)$"),
        "{option} must be one of {choices}, got {value}",
    ),
    (re.compile(r"argument (?P<option>\S+): invalid int value: (?P<value>.+)$"), "{option} must be an integer, got {value}"),
    (re.compile(r"argument (?P<option>\S+): invalid float value: (?P<value>.+)$"), "{option} must be a number, got {value}"),
    (re.compile(r"argument (?P<option>\S+): (?P<rule>must .+)$"), "{option} {rule}"),
    (re.compile(r"argument (?P<option>\S+): expected one argument$"), "{option} needs a value"),
    (re.compile(r"the following arguments are required: (?P<options>.+)$"), "{options} must be given"),
)


def usage_error(message: str) -> str:
    """argparse's message for a bad command line in the contract's words: ``OPTION must RULE, got VALUE``."""
    for pattern, words in _ARGPARSE_WORDS:
        match = pattern.match(message)
        if match:
            found = match.groupdict()
            if "choices" in found:
                found["choices"] = found["choices"].replace("'", "")
            return words.format(**found)
    return message
