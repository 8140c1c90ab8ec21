"""The ``rbcad`` command (or any ``python -m MODULE``) as typed, many times, at the cost of one interpreter start.

``python -m rbcad.cli ...`` spends ~1.2 s of its ~1.3 s on a bad input starting Python and importing OpenCascade.
:func:`run` gives the same result — a fresh process, ``sys.argv`` as typed, the console script's own entry
(:func:`rbcad.cli.main.command`: exit code, flushed output, ``os._exit``), stdout and stderr apart, no terminal, stdin
empty, a signal's death as a negative exit code — by forking it from a server (one per test process) that imported
the command and OpenCascade once and runs no thread, so each child starts as a fresh interpreter would, with those
modules already loaded.  :func:`run_module` does the same for ``python -m MODULE ARGS`` (the crash corpus of
tests/test_chains.py) and :func:`run_code` for ``python -c CODE`` (the README's examples), with the libraries they
name imported into the server first.

Tests where the interpreter itself is the point (the entry point, start-up cost, memory, signals) run
``python -m rbcad.cli`` instead (:func:`run_fresh`).
"""

from __future__ import annotations

import atexit
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

#: The server: reads one JSON request per line, forks a child per request, answers with the exit code.
SERVER = r"""
import importlib, json, os, runpy, sys, time
sys.path.insert(0, sys.argv[1])  # the repository: tests.* importable whatever the caller's folder
import rbcad.cli.jobs, rbcad.occ.step  # the command and OpenCascade, loaded once
from rbcad.cli.main import command  # (the package's attribute ``main`` is the function, not the module)
import OCP.STEPControl, OCP.BRepBuilderAPI, OCP.BRepGProp  # noqa: E401

def child(request):
    os.chdir(request["cwd"])
    os.environ.update(request["env"])
    os.dup2(os.open(os.devnull, os.O_RDONLY), 0)
    for fd, path in ((1, request["stdout"]), (2, request["stderr"])):
        os.dup2(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600), fd)
    try:
        if request["module"] == "rbcad.cli":
            sys.argv = ["rbcad", *request["argv"]]
            command()
        if request["module"] == "-c":  # python -c CODE: the code as __main__, sys.path[0] the folder
            sys.argv, sys.path[0] = ["-c"], ""
            exec(compile(request["argv"][0], "<string>", "exec"), {"__name__": "__main__", "__builtins__": __builtins__})
            sys.stdout.flush(); sys.stderr.flush()
            os._exit(0)
        sys.argv = [request["module"], *request["argv"]]
        runpy.run_module(request["module"], run_name="__main__", alter_sys=True)
        code = 0
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except BaseException:
        import traceback
        traceback.print_exc()
        code = 1
    sys.stdout.flush(); sys.stderr.flush()
    os._exit(code)

for line in sys.stdin:
    request = json.loads(line)
    for name in request["preload"]:
        importlib.import_module(name)
    pid = os.fork()
    if pid == 0:
        child(request)
    deadline = time.monotonic() + request["timeout"]
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            code = os.waitstatus_to_exitcode(status)
            break
        if time.monotonic() > deadline:
            os.kill(pid, 9)
            os.waitpid(pid, 0)
            code = None
            break
        time.sleep(0.005)
    sys.stdout.write(json.dumps({"returncode": code}) + "\n")
    sys.stdout.flush()
"""

_server: subprocess.Popen[str] | None = None


def _started() -> subprocess.Popen[str]:
    global _server
    if _server is None or _server.poll() is not None:
        root = str(Path(__file__).resolve().parent.parent)
        _server = subprocess.Popen([sys.executable, "-c", SERVER, root], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        atexit.register(_server.kill)
    return _server


def run(
    *args: Any, cwd: str | os.PathLike[str] | None = None, env: dict[str, str] | None = None, timeout: float = 600
) -> subprocess.CompletedProcess[str]:
    """``rbcad ARGS`` in a fresh process forked from the server; like ``subprocess.run(..., capture_output=True, text=True)``.

    A child still running after ``timeout`` seconds is killed and :class:`subprocess.TimeoutExpired` raised.
    """
    return run_module("rbcad.cli", *args, cwd=cwd, env=env, timeout=timeout)


def run_module(
    module: str,
    *args: Any,
    preload: tuple[str, ...] = (),
    cwd: str | os.PathLike[str] | None = None,
    env: dict[str, str] | None = None,
    timeout: float = 600,
) -> subprocess.CompletedProcess[str]:
    """``python -m MODULE ARGS`` in a fresh process forked from the server, the modules ``preload`` names (a CAD
    library) imported into the server first; killed and :class:`subprocess.TimeoutExpired` after ``timeout`` s."""
    argv = [str(a) for a in args]
    shown = ["rbcad", *argv] if module == "rbcad.cli" else ["python", "-m", module, *argv]
    server = _started()
    with tempfile.TemporaryDirectory(prefix="rbcad-command-") as scratch:
        out, err = Path(scratch) / "stdout", Path(scratch) / "stderr"
        request = {
            "module": module,
            "argv": argv,
            "preload": list(preload),
            "cwd": str(cwd or os.getcwd()),
            "env": env or {},
            "stdout": str(out),
            "stderr": str(err),
            "timeout": timeout,
        }
        assert server.stdin is not None and server.stdout is not None
        server.stdin.write(json.dumps(request) + "\n")
        server.stdin.flush()
        answer = json.loads(server.stdout.readline())
        if answer["returncode"] is None:
            raise subprocess.TimeoutExpired(shown, timeout)
        return subprocess.CompletedProcess(shown, answer["returncode"], out.read_text(), err.read_text())


def run_code(
    code: str, preload: tuple[str, ...] = (), cwd: str | os.PathLike[str] | None = None, timeout: float = 300
) -> subprocess.CompletedProcess[str]:
    """``python -c CODE`` in a fresh process forked from the server (``preload``: modules imported into it first)."""
    return run_module("-c", code, preload=preload, cwd=cwd, timeout=timeout)


def run_fresh(*args: Any, cwd: str | os.PathLike[str] | None = None, timeout: float = 600) -> subprocess.CompletedProcess[str]:
    """``python -m rbcad.cli ARGS`` in a new interpreter, for tests where the interpreter's start is the point."""
    return subprocess.run([sys.executable, "-m", "rbcad.cli", *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=timeout)
