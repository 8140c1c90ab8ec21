"""Writing files so that nothing a user owns is lost or half-written: one atomic writer for every output.

Data goes to a temporary file in the target's folder (same file system), is
flushed to disk, and replaces the target in one ``os.replace``; on any failure
the temporary file is removed and the old target, if any, is untouched.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from rbcad.errors import RbcadError

__all__ = ["writable_target", "atomic_path", "atomic_write"]


def writable_target(path: str | os.PathLike[str], error: type[RbcadError] = RbcadError) -> Path:
    """``path`` as a Path whose folder exists and which is not itself a folder, or ``error`` saying why not."""
    target = Path(path)
    if not target.parent.is_dir():
        raise error(f"cannot write {str(target)!r}: the folder {str(target.parent)!r} does not exist")
    if target.is_dir():
        raise error(f"cannot write {str(target)!r}: it is a folder")
    return target


@contextmanager
def atomic_path(target: Path) -> Iterator[Path]:
    """A temporary path beside ``target`` to write to; on success it replaces ``target``, on failure it is removed."""
    descriptor, temporary = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp" + target.suffix, dir=target.parent)
    os.close(descriptor)
    try:
        yield Path(temporary)
        with open(temporary, "rb+") as handle:
            os.fsync(handle.fileno())
        os.replace(temporary, target)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def atomic_write(target: Path, data: bytes | str) -> Path:
    """Write ``data`` (text is UTF-8 encoded) to ``target`` atomically; returns ``target``."""
    payload = data.encode() if isinstance(data, str) else data
    with atomic_path(target) as temporary:
        temporary.write_bytes(payload)
    return target
