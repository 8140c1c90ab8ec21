"""The one writer of every output (:mod:`rbcad._files`): what it replaces, the modes it gives, and faults.

Faults are injected three ways: the kernel's own (``/dev/full``, ``RLIMIT_FSIZE``, a
full or read-only tmpfs in a private mount namespace, a folder its owner made ``chmod
0555``, as root without the capability that ignores modes), monkeypatched system calls raising
``OSError`` at each step, and ``kill -9`` of a process in the middle of a write.
After every fault the user's file must be byte-identical and no temporary file left
(only ``kill -9`` may leave one, recognisable by its name).
"""

from __future__ import annotations

import errno
import importlib.util
import os
import re
import shutil
import signal
import socket
import stat
import subprocess
import sys
import tempfile
import textwrap
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from rbcad import RbcadError, StepError, WriteError
from rbcad._files import TEMPORARY_SUFFIX, atomic_path, atomic_write, writable_target

# once: the writer is rbcad's own (rbcad/_files.py), the same on either OCP version (tests/conftest.py)
pytestmark = pytest.mark.once

ROOT = Path(__file__).resolve().parent.parent
OLD = b"precious user data\n" * 1000
TEMPORARY = re.compile(r"\..+\.[0-9a-f]{8}" + re.escape(TEMPORARY_SUFFIX))
needs_ocp = pytest.mark.skipif(importlib.util.find_spec("OCP") is None, reason="the rbcad command's build needs OpenCascade (OCP)")
SYSTEM_DEVICES = {"/dev/null": (1, 3), "/dev/full": (1, 7)}  # Linux's numbers
needs_dev_full = pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full on this system (Linux has one)")


def _is_device(path: str, numbers: tuple[int, int]) -> bool:
    try:
        status = os.lstat(path)
    except FileNotFoundError:
        return False
    return stat.S_ISCHR(status.st_mode) and (os.major(status.st_rdev), os.minor(status.st_rdev)) == numbers


@pytest.fixture(autouse=True)
def system_devices_survive() -> Iterator[None]:
    """Fail any test after which /dev/null or /dev/full is no longer the device (the bug of issue 12), and repair it.

    As root, a writer that replaces devices would replace the machine's own; the repair keeps one
    regression from breaking every later run on the machine.
    """
    present = [path for path, numbers in SYSTEM_DEVICES.items() if _is_device(path, numbers)]
    yield
    broken = [path for path in present if not _is_device(path, SYSTEM_DEVICES[path])]
    for path in broken:
        if os.geteuid() == 0:
            spare = f"{path}.rbcad-test-repair"
            os.mknod(spare, 0o666 | stat.S_IFCHR, os.makedev(*SYSTEM_DEVICES[path]))
            os.chmod(spare, 0o666)
            os.replace(spare, path)
    if broken:
        pytest.fail(f"the test replaced {', '.join(broken)} (repaired: {os.geteuid() == 0})")


def temporaries(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(TEMPORARY_SUFFIX))


@pytest.fixture
def umask() -> Iterator[None]:
    old = os.umask(0o022)
    yield
    os.umask(old)


# ------------------------------------------------------------------ regular files and modes
@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002, 0o027, 0o000])
def test_a_new_file_gets_0666_minus_the_umask(tmp_path: Path, umask: None, mask: int) -> None:
    os.umask(mask)
    written = atomic_write(tmp_path / "new.step", "data")
    assert written == tmp_path / "new.step" and written.read_text() == "data"
    assert stat.S_IMODE(written.stat().st_mode) == 0o666 & ~mask
    with atomic_path(tmp_path / "figure.png") as temporary:
        temporary.write_bytes(b"png")
    assert stat.S_IMODE((tmp_path / "figure.png").stat().st_mode) == 0o666 & ~mask
    assert temporaries(tmp_path) == []


def test_a_umask_that_forbids_writing_still_lets_atomic_path_write(tmp_path: Path, umask: None) -> None:
    os.umask(0o222)
    with atomic_path(tmp_path / "x.svg") as temporary:
        temporary.write_text("<svg/>")  # the caller reopens the temporary by name
    assert (tmp_path / "x.svg").read_text() == "<svg/>"
    assert stat.S_IMODE((tmp_path / "x.svg").stat().st_mode) == 0o444
    atomic_write(tmp_path / "y.step", "y")
    assert stat.S_IMODE((tmp_path / "y.step").stat().st_mode) == 0o444


@pytest.mark.parametrize("mode", [0o600, 0o640, 0o644, 0o755, 0o664])
def test_a_replaced_file_keeps_its_own_mode_and_is_replaced_in_one_rename(tmp_path: Path, umask: None, mode: int) -> None:
    target = tmp_path / "part.step"
    target.write_bytes(OLD)
    target.chmod(mode)
    before = target.stat()
    atomic_write(target, b"new")
    after = target.stat()
    assert target.read_bytes() == b"new" and stat.S_IMODE(after.st_mode) == mode
    assert after.st_ino != before.st_ino  # a new file renamed over the old one, not rewritten in place
    assert (after.st_uid, after.st_gid) == (before.st_uid, before.st_gid)
    with atomic_path(target) as temporary:
        assert temporary.parent == tmp_path and TEMPORARY.fullmatch(temporary.name), temporary.name
        temporary.write_bytes(b"again")
    assert target.read_bytes() == b"again" and stat.S_IMODE(target.stat().st_mode) == mode
    assert temporaries(tmp_path) == []


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0, reason="only root may give a file to another owner")
def test_a_file_root_replaces_keeps_its_owner_and_group(tmp_path: Path) -> None:
    target = tmp_path / "theirs.step"
    target.write_bytes(OLD)
    os.chown(target, 65534, 65534)
    target.chmod(0o4640)  # chown clears set-id bits: they must come back
    atomic_write(target, b"new")
    after = target.stat()
    assert (after.st_uid, after.st_gid, stat.S_IMODE(after.st_mode)) == (65534, 65534, 0o4640) and target.read_bytes() == b"new"


def test_a_very_long_name_still_gets_a_temporary_beside_it(tmp_path: Path) -> None:
    target = tmp_path / ("p" * 250 + ".step")  # 255 bytes: no room for a prefix and a suffix
    atomic_write(target, "long")
    assert target.read_text() == "long" and temporaries(tmp_path) == []


def test_folders_and_missing_folders_are_refused_naming_the_path(tmp_path: Path) -> None:
    with pytest.raises(WriteError, match=r"cannot write '.*missing/x\.step': the folder '.*missing' does not exist"):
        atomic_write(tmp_path / "missing" / "x.step", "x")
    with pytest.raises(StepError, match="does not exist"):  # writable_target raises the caller's error class
        writable_target(tmp_path / "missing" / "x.step", StepError)
    with pytest.raises(WriteError, match="it is a folder"):
        atomic_write(tmp_path, "x")
    (tmp_path / "file").write_text("f")
    with pytest.raises(WriteError, match=r"cannot write '.*file/x': Not a directory"):
        atomic_write(tmp_path / "file" / "x", "x")
    assert issubclass(WriteError, RbcadError) and issubclass(WriteError, ValueError)


# ------------------------------------------------------------------ symbolic links
def test_a_link_is_kept_and_the_file_it_points_to_is_replaced_in_its_own_folder(
    tmp_path: Path, umask: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    shared = tmp_path / "shared"
    work = tmp_path / "work"
    shared.mkdir()
    work.mkdir()
    real = shared / "v2.step"
    real.write_bytes(OLD)
    real.chmod(0o640)
    (work / "part.step").symlink_to("../shared/v2.step")  # relative, as users make them
    (work / "latest.step").symlink_to(work / "part.step")  # a chain of two links
    renames: list[tuple[str, str]] = []
    replace = os.replace

    def recording_replace(a: str | os.PathLike[str], b: str | os.PathLike[str]) -> None:
        renames.append((os.fspath(a), os.fspath(b)))
        replace(a, b)

    monkeypatch.setattr(os, "replace", recording_replace)
    for link in (work / "part.step", work / "latest.step"):
        atomic_write(link, link.name)
        assert real.read_text() == link.name and stat.S_IMODE(real.stat().st_mode) == 0o640
    assert os.readlink(work / "part.step") == "../shared/v2.step" and os.readlink(work / "latest.step") == str(work / "part.step")
    assert all(Path(a).parent == shared and Path(b) == real.resolve() for a, b in renames) and len(renames) == 2
    assert temporaries(shared) == temporaries(work) == []


def test_a_dangling_link_creates_its_target_and_a_link_into_nowhere_is_refused(tmp_path: Path) -> None:
    (tmp_path / "out.step").symlink_to("made.step")
    atomic_write(tmp_path / "out.step", "made")
    assert (tmp_path / "out.step").is_symlink() and (tmp_path / "made.step").read_text() == "made"
    (tmp_path / "lost.step").symlink_to("no/such/folder.step")
    with pytest.raises(
        WriteError, match=r"cannot write '.*lost\.step': it is a link to '.*no/such/folder\.step', whose folder does not exist"
    ):
        atomic_write(tmp_path / "lost.step", "x")
    (tmp_path / "loop.step").symlink_to("loop.step")
    with pytest.raises(WriteError, match=r"cannot write '.*loop\.step': Too many levels of symbolic links"):
        writable_target(tmp_path / "loop.step")


# ------------------------------------------------------------------ devices, FIFOs, descriptors
@needs_dev_full
def test_dev_null_and_dev_full_are_written_through_and_stay_devices() -> None:
    atomic_write("/dev/null", b"x" * 3_000_000)
    with pytest.raises(WriteError) as caught:
        atomic_write("/dev/full", "data")
    assert str(caught.value) == "cannot write '/dev/full': No space left on device"
    assert caught.value.errno == errno.ENOSPC and caught.value.path == "/dev/full"
    with pytest.raises(WriteError, match=r"^cannot write '/dev/full': No space left on device$"), atomic_path("/dev/full") as temporary:
        temporary.write_bytes(b"figure")
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode) and stat.S_ISCHR(os.stat("/dev/null").st_mode)


@needs_dev_full
def test_a_link_to_dev_full_names_the_link_and_stays_a_link(tmp_path: Path) -> None:
    (tmp_path / "out.step").symlink_to("/dev/full")
    with pytest.raises(WriteError, match=r"^cannot write '.*out\.step': No space left on device$"):
        atomic_write(tmp_path / "out.step", "data")
    assert os.readlink(tmp_path / "out.step") == "/dev/full" and temporaries(tmp_path) == []


def fifo_reader(fifo: Path) -> tuple[threading.Thread, bytearray]:
    """A thread reading ``fifo`` to its end into the returned buffer (a daemon: never holds up the exit if no writer comes)."""
    received = bytearray()

    def read() -> None:
        with open(fifo, "rb") as source:
            received.extend(source.read())

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    return reader, received


def test_a_fifo_is_written_through_and_gets_nothing_from_a_failed_body(tmp_path: Path) -> None:
    fifo = tmp_path / "viewer.fifo"
    os.mkfifo(fifo)
    payload = os.urandom(300_000)  # more than a pipe holds: the reader must run alongside
    reader, received = fifo_reader(fifo)
    atomic_write(fifo, payload)
    reader.join(10)
    assert bytes(received) == payload and stat.S_ISFIFO(fifo.lstat().st_mode)
    descriptor = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)  # a reader, so a writer would not block
    try:
        with pytest.raises(ZeroDivisionError), atomic_path(fifo) as temporary:
            temporary.write_bytes(b"half a figure")
            raise ZeroDivisionError
        assert os.read(descriptor, 100) == b""  # nothing was sent
        with atomic_path(fifo) as temporary:
            temporary.write_bytes(b"whole figure")
        assert os.read(descriptor, 100) == b"whole figure"
    finally:
        os.close(descriptor)
    assert stat.S_ISFIFO(fifo.lstat().st_mode) and temporaries(tmp_path) == []


def test_a_descriptor_is_written_to_itself() -> None:
    read_end, write_end = os.pipe()
    try:
        atomic_write(f"/dev/fd/{write_end}", b"through /dev/fd")
        atomic_write(f"/proc/self/fd/{write_end}", b" and /proc/self/fd")
        assert os.read(read_end, 100) == b"through /dev/fd and /proc/self/fd"
    finally:
        os.close(read_end)
        os.close(write_end)
    with pytest.raises(WriteError, match=r"^cannot write '/dev/fd/987': Bad file descriptor$"):
        atomic_write("/dev/fd/987", "x")


@pytest.mark.cli
def test_dev_stdout_appends_when_the_shell_appends_and_keeps_the_order(tmp_path: Path) -> None:
    log = tmp_path / "all.step"
    log.write_bytes(b"earlier\n")
    code = "import sys; from rbcad._files import atomic_write; print('before'); atomic_write('/dev/stdout', 'STEP\\n'); print('after')"
    with open(log, "ab") as append:
        subprocess.run([sys.executable, "-c", code], stdout=append, check=True, timeout=120, cwd=ROOT)
    assert log.read_bytes() == b"earlier\nbefore\nSTEP\nafter\n"
    piped = subprocess.run([sys.executable, "-c", code], capture_output=True, check=True, timeout=120, cwd=ROOT)
    assert piped.stdout == b"before\nSTEP\nafter\n"


def test_block_devices_and_sockets_are_refused(tmp_path: Path) -> None:
    device = tmp_path / "disk"
    try:
        os.mknod(device, 0o600 | stat.S_IFBLK, os.makedev(7, 200))
    except PermissionError:
        pass  # creating a device node needs CAP_MKNOD; the socket below is still checked
    else:
        with pytest.raises(WriteError, match=r"^cannot write '.*disk': it is a block device"):
            atomic_write(device, "x")
        with pytest.raises(StepError, match="it is a block device"):
            writable_target(device, StepError)
        assert stat.S_ISBLK(device.lstat().st_mode)
    server = socket.socket(socket.AF_UNIX)
    try:
        server.bind(str(tmp_path / "s"))
        with pytest.raises(WriteError, match=r"^cannot write '.*s': it is a socket$"):
            atomic_write(tmp_path / "s", "x")
    finally:
        server.close()


# ------------------------------------------------------------------ faults injected in system calls
def _is_temporary(descriptor: int) -> bool:
    try:
        return os.readlink(f"/proc/self/fd/{descriptor}").endswith(TEMPORARY_SUFFIX)
    except OSError:
        return False


@pytest.mark.skipif(not os.path.isdir("/proc/self/fd"), reason="finds the temporary file's descriptor through /proc")
@pytest.mark.parametrize("code", [errno.ENOSPC, errno.EIO, errno.EDQUOT])
@pytest.mark.parametrize("step", ["write", "fsync", "fchmod", "close", "replace"])
@pytest.mark.parametrize("how", ["atomic_write", "atomic_path"])
def test_a_failing_system_call_leaves_the_file_intact(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, umask: None, code: int, step: str, how: str
) -> None:
    target = tmp_path / "keep.step"
    target.write_bytes(OLD)
    target.chmod(0o640 if step == "fchmod" else 0o644)  # fchmod is only called when the mode must change
    inode = target.stat().st_ino
    real = getattr(os, step)
    calls = []

    def failing(*args: Any, **kwargs: Any) -> Any:
        first = args[0]
        if _is_temporary(first) if isinstance(first, int) else os.fspath(first).endswith(TEMPORARY_SUFFIX):
            calls.append(step)
            if step == "write" and len(calls) == 1:
                return real(*args, **kwargs)  # the first MiB goes to disk, then the disk is full
            if step == "close":
                real(*args, **kwargs)
            raise OSError(code, os.strerror(code))
        return real(*args, **kwargs)

    monkeypatch.setattr(os, step, failing)
    payload = os.urandom(3 * 2**20 + 5)
    with pytest.raises(WriteError) as caught:
        if how == "atomic_write":
            atomic_write(target, payload)
        else:
            with atomic_path(target) as temporary:
                descriptor = os.open(temporary, os.O_WRONLY)
                try:
                    os.write(descriptor, payload[: 2**20])
                    os.write(descriptor, payload[2**20 :])
                finally:
                    os.close(descriptor)
    monkeypatch.undo()
    assert calls, f"os.{step} was never called on the temporary file"
    assert str(caught.value) == f"cannot write {str(target)!r}: {os.strerror(code)}"
    assert caught.value.errno == code and isinstance(caught.value.__cause__, OSError)
    assert target.read_bytes() == OLD and target.stat().st_ino == inode
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.step"]


@pytest.mark.parametrize("code", [errno.EACCES, errno.EROFS, errno.ENOSPC])
def test_a_folder_that_refuses_new_files_is_named_with_the_reason(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, code: int) -> None:
    """The monkeypatched variant of the read-only folder (runs as root too; the kernel's own is below)."""
    target = tmp_path / "keep.step"
    target.write_bytes(OLD)
    real = os.open

    def refusing(path: str | os.PathLike[str], flags: int, *args: Any, **kwargs: Any) -> int:
        if flags & os.O_CREAT:
            raise OSError(code, os.strerror(code), os.fspath(path))
        return real(path, flags, *args, **kwargs)

    monkeypatch.setattr(os, "open", refusing)
    with pytest.raises(WriteError) as caught:
        atomic_write(target, b"new")
    monkeypatch.undo()
    assert str(caught.value) == f"cannot write {str(target)!r}: {os.strerror(code)} (cannot create a file in the folder {str(tmp_path)!r})"
    assert target.read_bytes() == OLD and sorted(p.name for p in tmp_path.iterdir()) == ["keep.step"]


def test_an_error_in_the_body_names_the_users_path_not_the_temporary(tmp_path: Path) -> None:
    target = tmp_path / "fig.png"
    target.write_bytes(OLD)
    with pytest.raises(WriteError) as caught, atomic_path(target) as temporary:
        raise OSError(errno.ENOSPC, "No space left on device", str(temporary))  # as matplotlib's savefig raises it
    assert str(caught.value) == f"cannot write {str(target)!r}: No space left on device"
    with pytest.raises(WriteError, match=r"No such file or directory: '/no/font\.ttf'"), atomic_path(target):
        raise FileNotFoundError(errno.ENOENT, "No such file or directory", "/no/font.ttf")  # another file: named too
    for error in (ValueError("bad figure"), KeyboardInterrupt()):
        with pytest.raises(type(error)), atomic_path(target) as temporary:
            temporary.write_bytes(b"half")
            raise error
    assert target.read_bytes() == OLD and sorted(p.name for p in tmp_path.iterdir()) == ["fig.png"]


@needs_dev_full
def test_a_figure_to_a_link_to_dev_full_is_one_write_error(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    from rbcad import circles, plot

    (tmp_path / "fig.png").symlink_to("/dev/full")  # plot.save wants a .png or .svg name
    with pytest.raises(WriteError, match=r"^cannot write '.*fig\.png': No space left on device$"):
        plot.save(plot.curve_figure(circles.quartic_circle()), tmp_path / "fig.png")
    assert os.readlink(tmp_path / "fig.png") == "/dev/full"


# ------------------------------------------------------------------ the kernel's own faults, in child processes
def python(code: str, **kwargs: Any) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=300, cwd=ROOT, **kwargs)


def limit_file_size(size: int) -> Callable[[], None]:
    import resource

    def set_limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (size, size))  # Python ignores SIGXFSZ: write() fails with EFBIG

    return set_limit


def test_a_file_size_limit_is_a_write_error_and_the_file_is_kept(tmp_path: Path) -> None:
    target = tmp_path / "keep.step"
    target.write_bytes(OLD)
    code = f"""
        from rbcad._files import atomic_write
        from rbcad.errors import WriteError
        try:
            atomic_write({str(target)!r}, b"x" * 1_000_000)
        except WriteError as exc:
            print(exc)
        """
    out = python(code, preexec_fn=limit_file_size(65536))
    assert out.stdout.strip() == f"cannot write {str(target)!r}: File too large", out.stderr
    assert target.read_bytes() == OLD and sorted(p.name for p in tmp_path.iterdir()) == ["keep.step"]


def _private_tmpfs_works() -> bool:
    if shutil.which("unshare") is None or not sys.platform.startswith("linux"):
        return False
    probe = subprocess.run(["unshare", "-m", "sh", "-c", "mount -t tmpfs -o size=4k tmpfs /mnt"], capture_output=True, timeout=30)
    return probe.returncode == 0


needs_tmpfs = pytest.mark.skipif(
    not _private_tmpfs_works(), reason="a real full or read-only file system needs 'unshare -m' and mount (root or a user namespace)"
)


def in_small_tmpfs(folder: Path, script: str, *, read_only: bool = False) -> subprocess.CompletedProcess[str]:
    """Run ``script`` (sh) with ``folder`` a full 16 KiB tmpfs holding ``keep.step`` (or read-only), in a private mount namespace."""
    setup = f"""
        set -e
        mount -t tmpfs -o size=16k tmpfs '{folder}'
        printf 'precious user data\\n' > '{folder}/keep.step'
        head -c 12288 /dev/zero > '{folder}/filler'
        {f"mount -o remount,ro '{folder}'" if read_only else ""}
        df -B1 --output=avail '{folder}' | tail -1 | tr -d ' '
        set +e
        """
    return subprocess.run(
        ["unshare", "-m", "sh", "-c", textwrap.dedent(setup) + script], capture_output=True, text=True, timeout=300, cwd=ROOT
    )


@pytest.mark.cli
@needs_tmpfs
@pytest.mark.parametrize("read_only", [False, True], ids=["full", "read-only"])
def test_a_full_or_read_only_file_system_is_a_write_error_and_the_file_is_kept(tmp_path: Path, read_only: bool) -> None:
    folder = tmp_path / "disk"
    folder.mkdir()
    write = tmp_path / "write.py"
    write.write_text(
        textwrap.dedent(f"""
            from rbcad._files import atomic_write
            from rbcad.errors import WriteError
            for name in ("keep.step", "new.step"):
                try:
                    atomic_write({str(folder)!r} + "/" + name, b"x" * 100_000)
                except WriteError as exc:
                    print(exc)
            """)
    )
    script = f"""
        '{sys.executable}' '{write}'
        cat '{folder}/keep.step'
        ls -a '{folder}'
        """
    out = in_small_tmpfs(folder, script, read_only=read_only)
    lines = out.stdout.splitlines()
    assert out.returncode == 0 and lines[0] == "0", out.stdout + out.stderr  # the file system is full to the last byte
    reason = "Read-only file system" if read_only else "No space left on device"
    assert lines[1] == f"cannot write {str(folder / 'keep.step')!r}: {reason}", out.stdout
    assert lines[2].startswith(f"cannot write {str(folder / 'new.step')!r}: {reason}"), out.stdout
    assert lines[3] == "precious user data" and lines[4:] == [".", "..", "filler", "keep.step"], out.stdout


_DAC_CAPABILITIES = (1, 2)  # CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH: what lets root write where the mode forbids it


def _without_dac_override() -> None:
    """In the child, before exec: drop the capabilities that let root ignore file modes (root then obeys chmod)."""
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    for capability in _DAC_CAPABILITIES:
        if libc.prctl(24, capability, 0, 0, 0) != 0:  # PR_CAPBSET_DROP: exec then leaves it out of root's capabilities
            raise OSError(ctypes.get_errno(), os.strerror(ctypes.get_errno()))


def as_owner() -> dict[str, Any]:
    """subprocess.run arguments under which the owner of a ``chmod 0555`` folder cannot write into it.

    Without privileges, nothing is needed.  As root (tests often run so), chmod does not stop
    writing: the child runs without CAP_DAC_OVERRIDE, as root does under a hardened service,
    and so obeys the mode bits like any user.
    """
    return {"preexec_fn": _without_dac_override} if os.geteuid() == 0 else {}


def _chmod_stops_a_child() -> bool:
    with tempfile.TemporaryDirectory() as base:
        Path(base).chmod(0o555)
        try:
            probe = subprocess.run(["touch", f"{base}/probe"], capture_output=True, timeout=30, **as_owner())
        except (OSError, subprocess.SubprocessError):
            return False
        finally:
            Path(base).chmod(0o755)
        return probe.returncode != 0


@pytest.fixture
def read_only_folder(tmp_path: Path) -> Iterator[Path]:
    """A folder its owner made read-only (``chmod 0555``), holding the owner's ``keep.step``; see :func:`as_owner`."""
    if not _chmod_stops_a_child():
        pytest.skip("chmod 0555 does not stop this user from writing (root, and the capability to ignore modes cannot be dropped)")
    folder = tmp_path / "ro"
    folder.mkdir()
    (folder / "keep.step").write_bytes(OLD)
    folder.chmod(0o555)
    yield folder
    folder.chmod(0o755)


def test_a_read_only_folder_is_a_write_error_and_the_file_is_kept(read_only_folder: Path) -> None:
    folder = read_only_folder
    code = f"""
        import os
        from rbcad._files import atomic_write
        from rbcad.errors import WriteError
        try:
            open({str(folder / "probe")!r}, "x")
        except PermissionError:
            pass
        else:
            raise SystemExit("chmod 0555 does not stop this process from writing")
        for name in ("keep.step", "new.step"):
            try:
                atomic_write(os.path.join({str(folder)!r}, name), b"new")
            except WriteError as exc:
                print(exc)
        """
    out = python(code, **as_owner())
    reason = f"Permission denied (cannot create a file in the folder {str(folder)!r})"
    assert out.stdout.splitlines() == [f"cannot write {str(folder / n)!r}: {reason}" for n in ("keep.step", "new.step")], out.stderr
    assert (folder / "keep.step").read_bytes() == OLD and sorted(p.name for p in folder.iterdir()) == ["keep.step"]


def test_a_read_only_file_is_refused_though_its_folder_would_allow_the_rename(read_only_folder: Path) -> None:
    folder = read_only_folder
    folder.chmod(0o755)  # the folder writable, the file not
    (folder / "keep.step").chmod(0o444)
    code = f"""
        from rbcad._files import atomic_write
        from rbcad.errors import WriteError
        try:
            atomic_write({str(folder / "keep.step")!r}, b"new")
        except WriteError as exc:
            print(exc)
        """
    out = python(code, **as_owner())
    assert out.stdout.strip() == f"cannot write {str(folder / 'keep.step')!r}: Permission denied (the file is read-only)", out.stderr
    assert (folder / "keep.step").read_bytes() == OLD and sorted(p.name for p in folder.iterdir()) == ["keep.step"]


# ------------------------------------------------------------------ kill -9 in the middle of a write
WRITER = """
import os, sys, time
from rbcad import _files

slow = int(sys.argv[2])
real = os.write
calls = [0]

def write(descriptor, data):
    calls[0] += 1
    if calls[0] == 2:
        print("writing", flush=True)  # one MiB is on disk, the rest is to come
    if slow:
        time.sleep(0.005)
    return real(descriptor, data)

os.write = write
print("ready", flush=True)
_files.atomic_write(sys.argv[1], b"N" * (64 << 20))
print("done", flush=True)
"""


def _start_writer(target: Path, slow: bool) -> subprocess.Popen[str]:
    writer = subprocess.Popen([sys.executable, "-c", WRITER, str(target), str(int(slow))], stdout=subprocess.PIPE, text=True, cwd=ROOT)
    assert writer.stdout is not None
    assert writer.stdout.readline() == "ready\n"
    return writer


def test_kill_9_in_the_middle_of_a_write_leaves_the_old_file_and_at_most_one_named_temporary(tmp_path: Path) -> None:
    target = tmp_path / "keep.step"
    target.write_bytes(OLD)
    writer = _start_writer(target, slow=True)
    assert writer.stdout is not None and writer.stdout.readline() == "writing\n"
    left = temporaries(tmp_path)
    assert len(left) == 1 and TEMPORARY.fullmatch(left[0]) and left[0].startswith(".keep.step.")
    assert (tmp_path / left[0]).stat().st_size >= 2**20  # killed with data half written
    writer.send_signal(signal.SIGKILL)
    assert writer.wait(30) == -signal.SIGKILL
    assert target.read_bytes() == OLD
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["keep.step", *left])


@pytest.mark.slow
def test_kill_9_at_any_moment_gives_the_old_file_or_the_whole_new_one(tmp_path: Path) -> None:
    """Writes at full speed, killed at moments spread over the whole write (data, fsync, rename, exit)."""
    target = tmp_path / "keep.step"
    target.write_bytes(OLD)
    writer = _start_writer(target, slow=False)
    start = time.perf_counter()
    assert writer.wait(120) == 0
    duration = time.perf_counter() - start  # from the call of atomic_write to the end of the process
    new = target.read_bytes()
    assert new == b"N" * (64 << 20)
    outcomes = set()
    for k in range(8):
        target.write_bytes(OLD)
        for name in temporaries(tmp_path):
            (tmp_path / name).unlink()
        writer = _start_writer(target, slow=False)
        time.sleep(duration * k / 7)
        writer.send_signal(signal.SIGKILL)
        writer.wait(30)
        content = target.read_bytes()
        assert content in (OLD, new)
        left = temporaries(tmp_path)
        assert len(left) <= 1 and all(TEMPORARY.fullmatch(n) for n in left)
        outcomes.add("old" if content == OLD else "new")
    assert "old" in outcomes  # at least one kill landed before the rename


# ------------------------------------------------------------------ the command as typed
def command(*args: object, **kwargs: Any) -> subprocess.CompletedProcess[str]:
    script = Path(sys.executable).with_name("rbcad")
    head = [str(script)] if script.exists() else [sys.executable, "-m", "rbcad.cli"]
    return subprocess.run([*head, *map(str, args)], capture_output=True, text=True, timeout=600, **kwargs)


def assert_one_line_error(result: subprocess.CompletedProcess[str], expected: str) -> None:
    assert result.returncode == 2, result.stdout + result.stderr
    assert "Traceback" not in result.stderr + result.stdout
    assert result.stderr.splitlines() == [f"rbcad: error: {expected}"], result.stderr


@pytest.mark.slow
@needs_ocp
@needs_dev_full
def test_command_dev_full_a_link_to_it_and_a_block_device(tmp_path: Path) -> None:
    assert_one_line_error(command("build", "circle", "-o", "/dev/full"), "cannot write '/dev/full': No space left on device")
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)
    (tmp_path / "out.step").symlink_to("/dev/full")
    out = command("build", "circle", "-o", "out.step", cwd=tmp_path)
    assert_one_line_error(out, "cannot write 'out.step': No space left on device")
    assert os.readlink(tmp_path / "out.step") == "/dev/full" and temporaries(tmp_path) == []
    try:
        os.mknod(tmp_path / "disk", 0o600 | stat.S_IFBLK, os.makedev(7, 200))
    except PermissionError:
        return  # creating a block device node needs CAP_MKNOD
    out = command("build", "circle", "-o", "disk", cwd=tmp_path)
    assert out.returncode == 2 and out.stderr.startswith("rbcad: error: cannot write 'disk': it is a block device"), out.stderr
    assert len(out.stderr.splitlines()) == 1 and stat.S_ISBLK((tmp_path / "disk").lstat().st_mode)


@pytest.mark.slow
@needs_ocp
def test_command_writes_through_a_link_and_a_fifo(tmp_path: Path, umask: None) -> None:
    (tmp_path / "v1.step").write_bytes(OLD)
    (tmp_path / "v1.step").chmod(0o640)
    (tmp_path / "part.step").symlink_to("v1.step")
    fifo = tmp_path / "viewer"
    os.mkfifo(fifo)
    reader, received = fifo_reader(fifo)
    out = command("build", "circle", "-o", "viewer", "--png", "part.png", cwd=tmp_path)
    reader.join(60)
    assert out.returncode == 0, out.stderr
    assert bytes(received).startswith(b"ISO-10303-21;") and stat.S_ISFIFO(fifo.lstat().st_mode)
    assert stat.S_IMODE((tmp_path / "part.png").stat().st_mode) == 0o644  # 0666 & ~022, not mkstemp's 0600
    out = command("build", "circle", "-o", "part.step", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert os.readlink(tmp_path / "part.step") == "v1.step"
    assert (tmp_path / "v1.step").read_bytes().startswith(b"ISO-10303-21;") and stat.S_IMODE((tmp_path / "v1.step").stat().st_mode) == 0o640
    assert temporaries(tmp_path) == []


@pytest.mark.slow
@needs_ocp
def test_command_read_only_folder_keeps_the_file(read_only_folder: Path) -> None:
    out = command("build", "circle", "-o", "keep.step", cwd=read_only_folder, **as_owner())
    assert_one_line_error(out, f"cannot write 'keep.step': Permission denied (cannot create a file in the folder {'.'!r})")
    assert (read_only_folder / "keep.step").read_bytes() == OLD and sorted(p.name for p in read_only_folder.iterdir()) == ["keep.step"]


@pytest.mark.slow
@needs_ocp
def test_command_file_size_limit_keeps_the_file(tmp_path: Path) -> None:
    (tmp_path / "keep.step").write_bytes(b"old\n")
    out = command("build", "circle", "-o", "keep.step", cwd=tmp_path, preexec_fn=limit_file_size(1000))  # the STEP file is ~3.9 kB
    assert_one_line_error(out, "cannot write 'keep.step': File too large")
    assert (tmp_path / "keep.step").read_bytes() == b"old\n" and temporaries(tmp_path) == []


@pytest.mark.cli
@needs_ocp
@needs_tmpfs
@pytest.mark.parametrize("read_only", [False, True], ids=["full", "read-only"])
def test_command_full_or_read_only_file_system_keeps_the_file(tmp_path: Path, read_only: bool) -> None:
    folder = tmp_path / "disk"
    folder.mkdir()
    rbcad = Path(sys.executable).with_name("rbcad")
    if not rbcad.exists():
        pytest.skip(f"no rbcad script beside {sys.executable}")
    script = f"""
        cd '{folder}'
        '{rbcad}' build circle -o keep.step 2>&1
        echo "exit $?"
        cat keep.step
        ls -a
        """
    out = in_small_tmpfs(folder, script, read_only=read_only)
    lines = out.stdout.splitlines()
    reason = "Read-only file system" if read_only else "No space left on device"
    assert lines[0] == "0" and "Traceback" not in out.stdout, out.stdout + out.stderr
    assert lines[1:] == [
        f"rbcad: error: cannot write 'keep.step': {reason}",
        "exit 2",
        "precious user data",
        ".",
        "..",
        "filler",
        "keep.step",
    ]
