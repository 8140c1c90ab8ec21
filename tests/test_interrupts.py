"""Ctrl-C typed at a terminal, and SIGTERM, during ``rbcad check`` and ``rbcad convert`` (:mod:`rbcad.cli.interrupts`).

The command runs as typed, ``python -m rbcad.cli ...`` in a real pseudo-terminal: it is a session leader with the
terminal as its controlling terminal, stdin and stderr on it (so the progress bar is drawn), stdout to a file (as
``> out.jsonl``).  Once it has demonstrably started work (a bar step, a JSON line, seconds of CPU), the test writes
``^C`` to the terminal: the terminal driver sends SIGINT to the whole foreground process group, the command's
children included, as when a user presses Ctrl-C.  Then: exit 130 (143 for SIGTERM), one line on the terminal and
no traceback, whole JSON lines, no temporary file left, and no process of the session left running.

Never timed: the waits are for events, with generous limits (a shared machine may be slow).
"""

from __future__ import annotations

import fcntl
import json
import os
import re
import signal
import struct
import subprocess
import sys
import termios
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest

# the command in a fresh interpreter, and the one-file case interrupts OpenCascade's own calls: both OCP versions
pytestmark = pytest.mark.cli

pytest.importorskip("OCP")

DATA = Path(__file__).resolve().parent / "data"
#: The longest any step may take on a loaded machine: a limit against hanging, never an assertion on time.
PATIENCE = 600.0
ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


@dataclass
class Typed:
    """A command run in a pseudo-terminal and interrupted: its exit code, the terminal's text, stdout."""

    returncode: int
    terminal: str
    stdout: str

    def visible_lines(self) -> list[str]:
        """The terminal's lines as shown: each line's text after its last carriage return, escapes dropped."""
        return [ANSI.sub("", line.rstrip("\r")).rsplit("\r", 1)[-1] for line in self.terminal.split("\n")]

    def rbcad_lines(self) -> list[str]:
        return [line for line in self.visible_lines() if "rbcad" in line]


def _cpu_seconds(pid: int) -> float:
    """The user + system CPU time of the process so far (0 once it is gone)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _session(sid: int) -> list[str]:
    """The processes of session ``sid`` (the command is its leader): pid and command line of each."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if int(fields[3]) == sid and fields[0] != "Z":
            found.append(f"{entry.name} {cmdline[:200]}")
    return found


#: Run in the new session (``setsid``) before the command, which it becomes (``exec``: the same pid): stdin, the
#: terminal, becomes the session's controlling terminal and its process group the foreground one.  (Not a
#: ``preexec_fn``: that is unsafe in a process with threads, as this one may have.)
CONTROLLING_TERMINAL = "import fcntl, os, sys, termios; fcntl.ioctl(0, termios.TIOCSCTTY, 0); os.execv(sys.argv[1], sys.argv[1:])"


def typed(
    args: list[str], stdout: Path, ready: Callable[[str, str, int], bool], send: Callable[[int, int], None], cwd: Path | None = None
) -> Typed:
    """``python -m rbcad.cli ARGS`` in a pseudo-terminal; once ``ready(terminal, stdout, pid)``, ``send(master, pid)``.

    Returns when the command has ended and no process of its session is left (the test fails otherwise).
    """
    master, slave = os.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 120, 0, 0))
    seen = bytearray()

    def read() -> None:
        while True:
            try:
                data = os.read(master, 1 << 16)
            except OSError:  # EIO: every process has closed the terminal
                return
            if not data:
                return
            seen.extend(data)

    with stdout.open("wb") as out:
        process = subprocess.Popen(
            [sys.executable, "-c", CONTROLLING_TERMINAL, sys.executable, "-m", "rbcad.cli", *args],
            stdin=slave,
            stdout=out,
            stderr=slave,
            cwd=cwd,
            start_new_session=True,
        )
    os.close(slave)
    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        deadline = time.monotonic() + PATIENCE
        while not ready(seen.decode(errors="replace"), stdout.read_text(errors="replace"), process.pid):
            assert process.poll() is None, f"ended before it was interrupted: {process.returncode}\n{seen.decode(errors='replace')}"
            assert time.monotonic() < deadline, f"never ready: {seen.decode(errors='replace')}"
            time.sleep(0.05)
        send(master, process.pid)
        returncode = process.wait(timeout=PATIENCE)
        reader.join(PATIENCE)
        deadline = time.monotonic() + PATIENCE
        while (left := _session(process.pid)) and time.monotonic() < deadline:  # the fork server ends after the command
            time.sleep(0.1)
        assert not left, f"processes left running: {left}"
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
        os.close(master)
    return Typed(returncode, seen.decode(errors="replace"), stdout.read_text(errors="replace"))


def ctrl_c(master: int, pid: int) -> None:
    """Ctrl-C typed at the terminal: its driver sends SIGINT to the foreground process group."""
    os.write(master, b"\x03")


def sigterm(master: int, pid: int) -> None:
    """``kill PID``: SIGTERM to the command alone, not to its children."""
    os.kill(pid, signal.SIGTERM)


def _folder(path: Path, files: list[tuple[str, Path]]) -> Path:
    """A folder of links to real STEP files, by the names given (sorted: the order of the batch)."""
    path.mkdir()
    for name, source in files:
        (path / name).symlink_to(source)
    return path


def assert_clean(result: Typed, code: int, line: str) -> re.Match[str]:
    """Exit ``code``, one rbcad line on the terminal matching ``line``, at the start of a line, and no traceback."""
    assert result.returncode == code, result.terminal
    for word in ("Traceback", "KeyboardInterrupt"):
        assert word not in result.terminal + result.stdout, result.terminal + result.stdout[-2000:]
    assert "error" not in result.terminal.lower(), result.terminal  # no file reported failed (a child killed by the signal)
    lines = result.rbcad_lines()
    assert len(lines) == 1, result.terminal
    match = re.fullmatch(line, lines[0])
    assert match is not None, repr(result.terminal)
    return match


def assert_no_temporaries(folder: Path) -> None:
    hidden = [p for p in folder.rglob("*") if p.name.startswith(".") or "tmp" in p.name]
    assert not hidden, hidden


def _json_lines(stdout: str) -> list[dict[str, object]]:
    """Every line of ``--jsonl`` output, each whole and valid."""
    assert stdout == "" or stdout.endswith("\n"), stdout[-200:]
    entries = [json.loads(line) for line in stdout.splitlines()]
    assert all(isinstance(e, dict) for e in entries)
    return entries


def test_ctrl_c_during_check_of_folders_and_files(tmp_path: Path) -> None:
    """``rbcad check --jobs 2 FOLDER FILE`` (61 files, ~0.3 s each): Ctrl-C once the bar has a step."""
    sources = [DATA / "bug29241.stp", DATA / "trj3_s1-md-214.stp", DATA / "samples" / "as1-oc-214.stp"]
    folder = _folder(tmp_path / "models", [(f"{k:02d}_{sources[k % 3].name}", sources[k % 3]) for k in range(60)])
    args = ["check", "--jobs", "2", str(folder), str(DATA / "samples" / "screw.step")]

    def ready(terminal: str, stdout: str, pid: int) -> bool:
        return re.search(r"\b[1-9]\d*/61\b", terminal) is not None  # the bar: a file done

    result = typed(args, tmp_path / "stdout", ready, ctrl_c)
    match = assert_clean(result, 130, r"rbcad: interrupted: (\d+) of 61 files done; nothing half-written")
    assert 1 <= int(match[1]) < 61
    assert result.stdout == ""  # no table: the batch did not end


def test_ctrl_c_during_convert_of_a_folder_jsonl(tmp_path: Path) -> None:
    """``rbcad convert IN OUT --to nurbs --jsonl --jobs 2``: Ctrl-C once the first line is out; the lines whole, as many
    as the interrupt line says, each output written whole, no temporary left."""
    files = [DATA / "trj9_io1-tu-214.stp", DATA / "trj5_k1-ug-214.stp", DATA / "trj3_s1-md-214.stp", DATA / "bug29241.stp"]
    folder = _folder(tmp_path / "in", [(f"{k}_{path.name}", path) for k, path in enumerate(files)])
    out = tmp_path / "out"

    def ready(terminal: str, stdout: str, pid: int) -> bool:
        return "\n" in stdout  # a file's report is out

    result = typed(["convert", str(folder), str(out), "--to", "nurbs", "--jsonl", "--jobs", "2"], tmp_path / "stdout", ready, ctrl_c)
    match = assert_clean(result, 130, r"rbcad: interrupted: (\d+) of 4 files done; nothing half-written")
    entries = _json_lines(result.stdout)
    assert 1 <= len(entries) == int(match[1]) < 4
    for entry in entries:  # a file may fail on its own (trj5_k1-ug-214 on OCP 7.9), never for the signal
        if "error" in entry:
            assert not re.search(r"signal|interrupt", str(entry["error"]), re.IGNORECASE), entry["error"]
        else:
            assert Path(str(entry["output"])).stat().st_size > 0
    assert_no_temporaries(out)


def test_sigterm_during_convert_of_a_folder(tmp_path: Path) -> None:
    """``kill PID`` reaches the command alone: it ends its children itself; exit 143, one line."""
    files = [DATA / "trj9_io1-tu-214.stp", DATA / "trj3_s1-md-214.stp", DATA / "bug29241.stp"]
    folder = _folder(tmp_path / "in", [(f"{k}_{path.name}", path) for k, path in enumerate(files)])
    out = tmp_path / "out"

    def ready(terminal: str, stdout: str, pid: int) -> bool:
        return "\n" in stdout

    result = typed(["convert", str(folder), str(out), "--to", "nurbs", "--jsonl"], tmp_path / "stdout", ready, sigterm)
    match = assert_clean(result, 143, r"rbcad: terminated: (\d+) of 3 files done; nothing half-written")
    assert len(_json_lines(result.stdout)) == int(match[1]) >= 1
    assert_no_temporaries(out)


def test_ctrl_c_during_convert_of_one_file(tmp_path: Path) -> None:
    """``rbcad convert FILE OUT --to nurbs`` (in the command's own process, ~9 s of its CPU and its forked workers'):
    Ctrl-C after 2.5 s of CPU, past the interpreter's start and the imports (~1.3 s); the workers get the SIGINT too;
    nothing written."""
    out = tmp_path / "out"
    out.mkdir()

    def ready(terminal: str, stdout: str, pid: int) -> bool:
        return _cpu_seconds(pid) >= 2.5

    args = ["convert", str(DATA / "bug29241.stp"), str(out / "bug29241.stp"), "--to", "nurbs"]
    result = typed(args, tmp_path / "stdout", ready, ctrl_c)
    assert_clean(result, 130, r"rbcad: interrupted; nothing half-written")
    assert result.stdout == ""
    assert not list(out.iterdir())
