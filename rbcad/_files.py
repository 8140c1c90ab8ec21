"""Writing files so that nothing a user owns is lost or half-written: one writer for every output.

Every file rbcad writes (STEP, meshes, figures, the gallery README, the optima
JSON) goes through :func:`atomic_write` or :func:`atomic_path`.  What happens
depends on what the path names when the write starts:

A regular file, or nothing yet
    The data goes to a hidden temporary file in the same folder,
    ``.NAME.XXXXXXXX.rbcad-tmp`` (recognisable, and ignored by tools that
    watch ``*.step``), is flushed to disk (``fsync``) and renames over the
    target in one ``os.replace``; the folder is then flushed too.  Readers see
    the old file or the new one, never a mixture; on any failure (disk full,
    read-only folder, an exception while the caller writes) the temporary file
    is removed and the old file is untouched.  Only ``kill -9`` or a power cut
    during the write can leave the temporary file behind (the old file is still
    intact); delete it by hand.

    A new file gets the mode ``0666 & ~umask`` (the kernel applies the umask,
    and a folder's default ACL, exactly as for ``open``); a file that is
    replaced keeps its own mode bits, and its owner and group where the
    process may set them.  An existing file that the process may not write
    (e.g. ``chmod a-w``) is refused, as ``cp`` or a shell redirection would
    refuse it, although the folder would allow the rename.  A file with other
    hard links is replaced by a new file: the other names keep the old
    content (as in every editor that saves atomically).

A symbolic link
    The link is kept and the file it points to is replaced, atomically, in the
    link target's folder, with the target's mode: users link ``part.step`` to
    a versioned file or into a shared folder, and expect writing "to the link"
    to update what it points to, as ``open`` does, not to turn the link into a
    local copy.  A dangling link creates its target, as a shell redirection
    does, if that folder exists.

A character device or a FIFO (``/dev/null``, ``/dev/full``, ``/dev/tty``, a named pipe)
    Written straight through, in order, with no temporary file: such a path is
    a stream, not a file to be replaced, and writing to it is what every Unix
    tool does (``-o /dev/null`` to time a run, a FIFO read by a viewer or a
    converter).  No atomicity is possible there: on a failure the reader may
    have received part of the data, and the error says so.  A FIFO with no
    reader blocks until one opens it, as ``cat > fifo`` does.  ``/dev/full``
    gives the error "No space left on device" and stays a device.

An open descriptor (``/dev/stdout``, ``/dev/stderr``, ``/dev/fd/N``, ``/proc/self/fd/N``)
    Written to that descriptor itself (a duplicate of it), as bash treats these
    names: ``rbcad build circle -o /dev/stdout | gzip`` pipes the STEP file,
    and ``-o /dev/stdout >> all.step`` appends instead of truncating.
    Python's own buffered ``sys.stdout``/``sys.stderr`` are flushed first, so
    the order of the output is kept.

A block device, a socket, a folder
    Refused with one line: writing a STEP file over a disk partition is never
    what a user means, and a socket cannot be opened as a file.

Every failure is a :class:`~rbcad.errors.WriteError` (or the error class the
caller gives to :func:`writable_target`) with a one-line message that names
the path the caller gave, never the temporary file, and the operating
system's reason, e.g. ``cannot write 'out.step': No space left on device``.
"""

from __future__ import annotations

import contextlib
import errno
import glob
import os
import re
import secrets
import stat
import sys
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from rbcad.errors import RbcadError, WriteError

__all__ = ["TEMPORARY_SUFFIX", "writable_target", "atomic_path", "atomic_write", "checked_write", "remove_temporaries"]

TEMPORARY_SUFFIX = ".rbcad-tmp"
"""How the name of every temporary file rbcad writes ends: ``.NAME.XXXXXXXX.rbcad-tmp``."""

_CHUNK = 1 << 20  # bytes per os.write: partial writes are resumed, memory is not copied
_CLOEXEC = getattr(os, "O_CLOEXEC", 0)
_DESCRIPTOR_FOLDER = re.compile(r"/proc/(?P<pid>\d+)(/task/\d+)?/fd|/dev/fd")


@dataclass(frozen=True)
class _Plan:
    """Where and how a write to the path ``given`` goes (see the module docstring)."""

    given: str
    """The path as the caller gave it: what every message names."""
    path: Path
    """The regular file to replace or create (a link resolved), or the stream to write through."""
    existing: os.stat_result | None
    """The file being replaced, or the stream; ``None`` for a new file."""
    stream: bool
    """Write straight through (a device, a FIFO, a descriptor), without a temporary file."""
    descriptor: int | None = None
    """For ``/dev/stdout``, ``/dev/fd/N``, ...: this process's descriptor ``N``, written to directly."""
    linked: bool = False
    """``given`` is a symbolic link to ``path``."""

    @property
    def label(self) -> str:
        """``'given'``, with the file it points to if it is a link."""
        return f"{self.given!r} (a link to {str(self.path)!r})" if self.linked else repr(self.given)


def _descriptor(path: str) -> tuple[bool, int | None]:
    """Whether ``path`` names an open descriptor (through ``/dev/fd`` or ``/proc/PID/fd``), and its number if it is this process's."""
    current = os.path.abspath(path)
    for _ in range(40):  # the kernel's own limit on links in one path
        folder = os.path.realpath(os.path.dirname(current))
        match = _DESCRIPTOR_FOLDER.fullmatch(folder)
        if match is not None:
            ours = match.group("pid") in (None, str(os.getpid()))
            name = os.path.basename(current)
            return True, int(name) if ours and name.isdigit() else None
        if not os.path.islink(current):
            return False, None
        current = os.path.join(os.path.dirname(current), os.readlink(current))
    return False, None


def _inspect(path: str | os.PathLike[str], error: type[RbcadError]) -> _Plan:
    """What ``path`` names now, and how to write to it; ``error`` (one line, naming ``path``) if it cannot be written."""
    given = os.fspath(path)

    def refuse(reason: str, code: int | None = None) -> RbcadError:
        exc = error(f"cannot write {given!r}: {reason}")
        if isinstance(exc, WriteError):
            exc.path, exc.errno = given, code
        return exc

    is_descriptor, number = _descriptor(given)
    try:
        status: os.stat_result | None = os.stat(given)
    except FileNotFoundError:
        status = None
    except OSError as exc:  # a loop of links, a file used as a folder, a folder that may not be searched
        raise refuse(exc.strerror or str(exc), exc.errno) from exc
    if is_descriptor:
        if status is None:
            raise refuse(os.strerror(errno.EBADF), errno.EBADF)
        return _Plan(given, Path(given), status, stream=True, descriptor=number)
    linked = os.path.islink(given)
    real = Path(os.path.realpath(given)) if linked else Path(given)
    if status is None:
        if not real.parent.is_dir():
            if linked:
                raise refuse(f"it is a link to {str(real)!r}, whose folder does not exist")
            raise refuse(f"the folder {str(real.parent)!r} does not exist")
        return _Plan(given, real, None, stream=False, linked=linked)
    return _existing_plan(given, real, status, linked, refuse)


def _existing_plan(given: str, real: Path, status: os.stat_result, linked: bool, refuse: Callable[..., RbcadError]) -> _Plan:
    """How to write to ``given``, which exists (``real`` once its links are followed): a stream, or a regular file
    that may be written; ``refuse(reason, errno)`` otherwise."""
    mode = status.st_mode
    if stat.S_ISDIR(mode):
        raise refuse("it is a folder")
    if stat.S_ISCHR(mode) or stat.S_ISFIFO(mode):
        return _Plan(given, Path(given), status, stream=True)
    if stat.S_ISBLK(mode):
        raise refuse("it is a block device (rbcad writes regular files, or streams: character devices, FIFOs, /dev/stdout)")
    if not stat.S_ISREG(mode):
        raise refuse("it is a socket" if stat.S_ISSOCK(mode) else "it is not a regular file")
    if not os.access(real, os.W_OK, effective_ids=os.access in os.supports_effective_ids):
        if _read_only_file_system(real.parent):
            raise refuse(os.strerror(errno.EROFS), errno.EROFS)
        raise refuse(f"{os.strerror(errno.EACCES)} (the file is read-only)", errno.EACCES)
    return _Plan(given, real, status, stream=False, linked=linked)


def _read_only_file_system(folder: Path) -> bool:
    try:
        return bool(os.statvfs(folder).f_flag & getattr(os, "ST_RDONLY", 0))
    except (OSError, AttributeError):
        return False


def _failure(plan: _Plan, exc: BaseException, temporary: str | None = None, creating: bool = False) -> WriteError:
    """The one-line :class:`WriteError` for ``exc`` raised while writing ``plan``: the caller's path and the reason."""
    if not isinstance(exc, OSError):
        return WriteError(f"cannot write {plan.label}: {exc}", path=plan.given)
    reason = exc.strerror or str(exc)
    if creating:
        reason += f" (cannot create a file in the folder {str(plan.path.parent)!r})"
    elif exc.filename is not None and os.fspath(exc.filename) not in (temporary, plan.given, str(plan.path)):
        reason += f": {os.fspath(exc.filename)!r}"
    return WriteError(f"cannot write {plan.label}: {reason}", path=plan.given, errno=exc.errno)


def _name_max(folder: Path) -> int:
    try:
        return int(os.pathconf(folder, "PC_NAME_MAX"))
    except (OSError, ValueError, AttributeError):
        return 255


def _create_temporary(plan: _Plan) -> tuple[int, str]:
    """A new, empty, hidden file beside ``plan.path`` (mode ``0666 & ~umask``, applied by the kernel), open for writing."""
    folder = plan.path.parent
    limit = _name_max(folder)
    for _ in range(100):
        token = secrets.token_hex(4)
        stem = plan.path.name
        while stem and len(os.fsencode(f".{stem}.{token}{TEMPORARY_SUFFIX}")) > limit:
            stem = stem[:-1]
        temporary = str(folder / f".{stem}.{token}{TEMPORARY_SUFFIX}")
        try:
            return os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL | _CLOEXEC, 0o666), temporary
        except FileExistsError:
            continue
        except OSError as exc:
            raise _failure(plan, exc, creating=True) from exc
    raise WriteError(f"cannot write {plan.label}: no unused temporary name in {str(folder)!r}", path=plan.given)  # pragma: no cover


def _write_all(descriptor: int, payload: bytes) -> None:
    view = memoryview(payload)
    while view:
        written = os.write(descriptor, view[:_CHUNK])
        view = view[written:]


def _keep_mode(descriptor: int, existing: os.stat_result | None) -> None:
    """Give the temporary file the replaced file's mode bits (and owner and group, where allowed)."""
    if existing is None:
        return  # a new file keeps what the kernel gave it: 0666 & ~umask
    own = os.fstat(descriptor)
    if hasattr(os, "fchown") and (own.st_uid, own.st_gid) != (existing.st_uid, existing.st_gid):
        with contextlib.suppress(PermissionError):  # only root may give a file away; the group, if it is one of ours
            os.fchown(descriptor, existing.st_uid, existing.st_gid)
    wanted = stat.S_IMODE(existing.st_mode)
    if stat.S_IMODE(os.fstat(descriptor).st_mode) != wanted:  # fchown may have cleared set-id bits
        os.fchmod(descriptor, wanted)


def _sync_folder(folder: Path) -> None:
    """Flush the rename to disk; best effort (some file systems refuse ``fsync`` on a folder, the data is already safe)."""
    try:
        descriptor = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | _CLOEXEC)
    except OSError:
        return
    try:
        os.fsync(descriptor)
    except OSError:
        pass
    finally:
        os.close(descriptor)


def _finish(plan: _Plan, descriptor: int, temporary: str) -> None:
    """Mode, ``fsync``, close and rename the temporary file over the target (closes ``descriptor`` in any case)."""
    try:
        _keep_mode(descriptor, plan.existing)
        os.fsync(descriptor)
    except BaseException:
        os.close(descriptor)
        raise
    os.close(descriptor)  # may report a delayed write error (NFS): then nothing is renamed
    os.replace(temporary, plan.path)
    _sync_folder(plan.path.parent)


def _flush_python_streams(number: int) -> None:
    for stream in (sys.stdout, sys.stderr, sys.__stdout__, sys.__stderr__):
        with contextlib.suppress(AttributeError, OSError, ValueError):
            if stream is not None and stream.fileno() == number:
                stream.flush()


def _write_stream(plan: _Plan, payload: bytes) -> None:
    """Write ``payload`` straight through to the device, FIFO or descriptor of ``plan``."""
    if plan.descriptor is not None:
        _flush_python_streams(plan.descriptor)
        descriptor = os.dup(plan.descriptor)
    else:
        regular = plan.existing is not None and stat.S_ISREG(plan.existing.st_mode)  # another process's descriptor
        descriptor = os.open(plan.path, os.O_WRONLY | _CLOEXEC | (os.O_TRUNC if regular else 0))
    try:
        _write_all(descriptor, payload)
    except BaseException:
        os.close(descriptor)
        raise
    os.close(descriptor)


def _remove(temporary: str) -> None:
    with contextlib.suppress(OSError):
        os.unlink(temporary)


def writable_target(path: str | os.PathLike[str], error: type[RbcadError] = WriteError) -> Path:
    """``path`` as a Path, checked before any work is done: that it can be written as the module docstring says.

    Parameters
    ----------
    path : path
        The file to write.
    error : type of RbcadError
        The error raised, with a one-line message naming ``path``, when its
        folder does not exist, it is a folder, a block device or a socket, it
        is a read-only file, or a link that cannot be followed.

    Returns
    -------
    pathlib.Path
        ``Path(path)``, to hand to :func:`atomic_write` or :func:`atomic_path`
        (which look again when they write).
    """
    _inspect(path, error)
    return Path(path)


@contextmanager
def atomic_path(target: str | os.PathLike[str]) -> Iterator[Path]:
    """A path for the caller to write ``target``'s content to; on success it becomes ``target``.

    For a regular file (or a link to one, or a new file) the path is a hidden
    temporary file beside the file; when the ``with`` body ends without an
    exception it is flushed and renamed over the file, with the file's mode
    (or ``0666 & ~umask``).  For a stream (a device, a FIFO, ``/dev/stdout``)
    it is a private temporary file whose content is written to the stream once
    the body is done, so the stream gets nothing from a body that fails.  On
    any failure the temporary file is removed, ``target`` is left as it was,
    and an ``OSError`` (from the body or from the writing) becomes a
    :class:`~rbcad.errors.WriteError` naming ``target``.

    Raises
    ------
    WriteError
        ``target`` cannot be written, or writing failed; the message names
        ``target`` and the reason.
    """
    plan = _inspect(target, WriteError)
    temporary: str | None = None
    try:
        if plan.stream:
            descriptor, temporary = tempfile.mkstemp(prefix="rbcad-", suffix=TEMPORARY_SUFFIX)
            os.close(descriptor)
            yield Path(temporary)
            _write_stream(plan, Path(temporary).read_bytes())
            _remove(temporary)
            return
        descriptor, temporary = _create_temporary(plan)
        mode = stat.S_IMODE(os.fstat(descriptor).st_mode)
        os.close(descriptor)
        if not mode & stat.S_IWUSR:  # a umask of 0222: the caller must still be able to open it for writing
            os.chmod(temporary, mode | stat.S_IWUSR)
        yield Path(temporary)
        descriptor = os.open(temporary, os.O_RDONLY | _CLOEXEC)
        if not mode & stat.S_IWUSR and plan.existing is None:
            os.fchmod(descriptor, mode)
        _finish(plan, descriptor, temporary)
    except WriteError:
        if temporary is not None:
            _remove(temporary)
        raise
    except OSError as exc:
        if temporary is not None:
            _remove(temporary)
        raise _failure(plan, exc, temporary) from exc
    except BaseException:
        if temporary is not None:
            _remove(temporary)
        raise


def atomic_write(target: str | os.PathLike[str], data: bytes | str) -> Path:
    """Write ``data`` (text is UTF-8 encoded) to ``target`` as the module docstring says; returns ``Path(target)``.

    Raises
    ------
    WriteError
        ``target`` cannot be written, or writing failed (the old file, if any,
        is intact); the message names ``target`` and the reason.
    """
    payload = data.encode() if isinstance(data, str) else data
    plan = _inspect(target, WriteError)
    if plan.stream:
        try:
            _write_stream(plan, payload)
        except OSError as exc:
            raise _failure(plan, exc) from exc
        return Path(target)
    descriptor, temporary = _create_temporary(plan)
    try:
        try:
            _write_all(descriptor, payload)
        except BaseException:
            os.close(descriptor)
            raise
        _finish(plan, descriptor, temporary)
    except OSError as exc:
        _remove(temporary)
        raise _failure(plan, exc, temporary) from exc
    except BaseException:
        _remove(temporary)
        raise
    return Path(target)


def checked_write(target: str | os.PathLike[str], data: bytes | str, check: Callable[[Path], object] | None = None) -> Path:
    """:func:`atomic_write`, with ``check(path)`` called on the file as written (the hidden temporary, flushed) before
    it replaces ``target``; if ``check`` raises, ``target`` is left as it was and the temporary removed."""
    if check is None:
        return atomic_write(target, data)
    with atomic_path(target) as temporary:
        temporary.write_bytes(data.encode() if isinstance(data, str) else data)
        check(temporary)
    return Path(target)


def remove_temporaries(target: str | os.PathLike[str]) -> int:
    """Remove the hidden temporary files that a writer of ``target`` killed mid-write left beside it; how many.

    Only names of the form ``.NAME.XXXXXXXX.rbcad-tmp`` (``NAME`` = ``target``'s name, ``X`` hexadecimal) in
    ``target``'s folder are touched: a batch calls this after it killed the child that was writing ``target``.
    """
    path = Path(target)
    removed = 0
    for leftover in path.parent.glob(f".{glob.escape(path.name)}.{'[0-9a-f]' * 8}{TEMPORARY_SUFFIX}"):
        with contextlib.suppress(FileNotFoundError):
            leftover.unlink()
            removed += 1
    return removed
