"""The Ray engine (:func:`rbcad.cli.ray_engine.ray_batch`) on a Ray cluster of 2 CPUs started for this module.

The cluster is ``ray start --head --block`` in a session of its own, with a token of its own (token authentication,
as Ray 2.60 has it by default) and a temporary folder of its own; the tests reach it by address, as a user reaches
a cluster, and it is ended by its process id (SIGTERM: ``ray start --block`` ends what it started).  Checked:

* the reports of ``rbcad check``'s per-file function over the STEP files of tests/data are those of the local
  engine (:meth:`rbcad.cli.engines.Engine.ordered`), file for file: ``run_in_child`` works inside a Ray worker;
* a worker SIGKILLed while its task runs (in a bounded child of rbcad's fork server) is replaced, the task runs
  again and succeeds, every item is reported once, and the child of the killed worker does not outlive it; the
  bounded children of a worker do not run Ray's worker script again (a trap of multiprocessing, 1 s a file);
* a task that kills its worker every time is the one-line error after ``max_retries``, never missing; nothing of
  Ray's reaches stdout or stderr; what ``one`` raises is not retried and comes out as it was raised;
* Ctrl-C cancels the tasks under way (their workers end) and raises :class:`~rbcad.cli.interrupts.Interrupted`,
  the batch's count right;
* a Ray started here (``address=None``) says nothing and leaves nothing; without Ray, one line.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from functools import partial
from pathlib import Path
from typing import Any

import pytest

pytestmark = pytest.mark.cli

pytest.importorskip("OCP")
pytest.importorskip("ray")

from rbcad.cli import interrupts
from rbcad.cli.check import check_file
from rbcad.cli.children import Limits, run_in_child
from rbcad.cli.engines import Engine
from rbcad.cli.ray_engine import NEEDS_RAY, ray_batch
from rbcad.errors import RbcadError

REPOSITORY = Path(__file__).resolve().parent.parent
DATA = REPOSITORY / "tests" / "data"
#: The longest a step may take on a loaded machine: a limit against hanging, never an assertion on time.
PATIENCE = 300.0


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port: int = probe.getsockname()[1]
        return port


def _alive(pid: int) -> bool:
    """The process exists and is not a zombie."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state != "Z"


def _wait_for(condition: Any, what: str, patience: float = PATIENCE) -> None:
    deadline = time.monotonic() + patience
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"waited {patience:g} s for {what}")
        time.sleep(0.05)


def _children_of(pid: int) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        with contextlib.suppress(OSError, IndexError, ValueError):
            if entry.name.isdigit() and int(entry.joinpath("stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                found.append(int(entry.name))
    return found


def _ray_processes(folder: Path) -> list[int]:
    """The processes whose command line names ``folder`` (the cluster's temporary folder: GCS, raylet, agents)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            with contextlib.suppress(OSError):
                if str(folder) in entry.joinpath("cmdline").read_bytes().decode(errors="replace") and _alive(int(entry.name)):
                    found.append(int(entry.name))
    return found


def _ray_reads_its_environment() -> None:
    """Trap (Ray 2.60): Ray reads ``RAY_AUTH_MODE`` once, when it is imported (at this module's import, here); a
    driver that sets it later must make Ray read it again, as Ray itself does when it turns token auth on."""
    importlib.import_module("ray._raylet").Config.initialize("")


@pytest.fixture(scope="module")
def cluster() -> Iterator[str]:
    """The address (``127.0.0.1:PORT``) of a 2-CPU Ray head started for the module; ended, and checked gone, after it."""
    folder = Path(tempfile.mkdtemp(prefix="rbcad-ray-"))  # short: Ray's socket paths lie under it
    token = folder / "token"
    token.write_text(secrets.token_hex(32))
    environment = {
        "RAY_AUTH_MODE": "token",
        "RAY_AUTH_TOKEN_PATH": str(token),
        "RAY_USAGE_STATS_ENABLED": "0",
        "PYTHONPATH": os.pathsep.join(filter(None, [str(REPOSITORY), os.environ.get("PYTHONPATH")])),
    }
    port = _free_port()
    log = folder / "head.log"
    ray = Path(sys.executable).parent / "ray"
    command = [str(ray), "start", "--head", "--block", "--port", str(port), "--num-cpus", "2", "--include-dashboard", "false"]
    command += ["--disable-usage-stats", "--temp-dir", str(folder)]
    with log.open("w") as output:
        head = subprocess.Popen(command, env=os.environ | environment, stdout=output, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        _wait_for(lambda: "Ray runtime started" in log.read_text() or head.poll() is not None, "the Ray head to start")
        assert head.poll() is None, log.read_text()
        with pytest.MonkeyPatch.context() as patch:  # this process, a driver, finds the token as the head has it
            for name, value in environment.items():
                patch.setenv(name, value)
            _ray_reads_its_environment()
            yield f"127.0.0.1:{port}"
        _ray_reads_its_environment()
    finally:
        head.terminate()
        try:
            head.wait(timeout=60)
        except subprocess.TimeoutExpired:
            os.killpg(head.pid, signal.SIGKILL)
            head.wait()
        _wait_for(lambda: not _ray_processes(folder), "the cluster's processes to end", 60)
        shutil.rmtree(folder, ignore_errors=True)


# --- what the tasks run (module-level: the workers import this module by name) ---


def checked(path: Path) -> dict[str, Any]:
    """``rbcad check``'s per-file function (:func:`rbcad.cli.check.check_batch`): the report, or the error line."""
    try:
        return check_file(path)
    except RbcadError as exc:
        return {"file": str(path), "error": str(exc)}


def _note(path: Path, value: object) -> None:
    """``value`` written to ``path`` whole (a reader never sees half of it)."""
    part = path.with_name(path.name + ".part")
    part.write_text(str(value))
    part.rename(path)


def victim_once(folder: Path, item: str) -> dict[str, Any]:
    """``victim``'s first attempt notes its worker's pid and sleeps in a bounded child (rbcad's fork server, in the
    worker); every other run answers what a bounded child of the worker saw (:func:`tests.helpers.main_script`)."""
    with (folder / "attempts").open("a") as attempts:
        attempts.write(f"{item} {os.getpid()}\n")
    if item == "victim" and not (folder / "worker.pid").exists():
        _note(folder / "worker.pid", os.getpid())
        run_in_child("time:sleep", (PATIENCE,), Path(item), Limits(PATIENCE, 2048))
    child = run_in_child("tests.helpers:main_script", (), Path(item), Limits(PATIENCE, 2048))  # a bounded child, in the worker
    return {"file": item, "worker": os.getpid(), "main_script": child["main_script"]}


def doomed(item: str) -> dict[str, Any]:
    """``doomed`` kills its worker (every time); every other item answers."""
    if item == "doomed":
        os.kill(os.getpid(), signal.SIGKILL)
    return {"file": item}


def raising(folder: Path, item: str) -> dict[str, Any]:
    """``one`` that notes its attempt, then raises (rbcad's own ``one`` functions return their errors instead)."""
    with (folder / "attempts").open("a") as attempts:
        attempts.write(f"{item}\n")
    raise RbcadError(f"{item}: raised in the worker")


def sleeper(folder: Path, item: str) -> dict[str, Any]:
    """Note the worker's pid in ``folder/ITEM.pid``, then sleep (until cancelled)."""
    _note(folder / f"{item}.pid", os.getpid())
    time.sleep(PATIENCE)
    return {"file": item}


# --- the tests ---


def _without_timing(report: dict[str, Any]) -> dict[str, Any]:
    return {key: value for key, value in report.items() if key != "resources"}


def test_the_reports_are_the_local_engines_file_for_file(cluster: str) -> None:
    files = sorted([*DATA.glob("*.step"), *DATA.glob("*.stp"), *(DATA / "samples").iterdir()])
    assert len(files) >= 20 and any(not p.suffix.lower().startswith(".st") for p in files)  # the samples' README: an error
    local = Engine("local", 2).ordered(files, checked)
    reports: list[dict[str, Any]] = []
    ray_batch(iter(files), checked, address=cluster, on_result=reports.append, total=len(files))
    assert len(reports) == len(files)
    by_file = {r["file"]: _without_timing(r) for r in reports}
    assert by_file == {r["file"]: _without_timing(r) for r in local}
    assert all("resources" in r for r in reports if "error" not in r)  # each from a bounded child in a Ray worker
    assert sum("error" in r for r in reports) == sum("error" in r for r in local) >= 1


def test_a_worker_killed_mid_task_is_replaced_and_the_task_done_again(cluster: str, tmp_path: Path) -> None:
    items = ["a", "b", "victim", "c", "d", "e"]
    killed: list[int] = []

    def grandchildren(worker: int) -> list[int]:  # the fork server's children: the victim's child
        return [child for server in _children_of(worker) for child in _children_of(server)]

    def kill_the_victims_worker() -> None:
        _wait_for(lambda: (tmp_path / "worker.pid").exists(), "the victim's task to start")
        worker = int((tmp_path / "worker.pid").read_text())
        _wait_for(lambda: grandchildren(worker), "the victim's child to start")
        killed.extend([worker, *grandchildren(worker)])
        os.kill(worker, signal.SIGKILL)

    killer = threading.Thread(target=kill_the_victims_worker, daemon=True)
    killer.start()
    reports: list[dict[str, Any]] = []
    ray_batch(items, partial(victim_once, tmp_path), address=cluster, on_result=reports.append, max_retries=2)
    killer.join(timeout=PATIENCE)
    assert sorted(r["file"] for r in reports) == sorted(items)  # each once
    assert all("error" not in r for r in reports), reports
    # trap: a fork server's child runs its parent's main script again, Ray's default_worker.py here (1 s a file)
    assert [r["main_script"] for r in reports] == [None] * len(items)
    victim = next(r for r in reports if r["file"] == "victim")
    attempts = [line.split() for line in (tmp_path / "attempts").read_text().splitlines()]
    assert [int(pid) for item, pid in attempts if item == "victim"] == [killed[0], victim["worker"]]
    assert victim["worker"] != killed[0]
    assert len(killed) >= 2
    _wait_for(lambda: not any(map(_alive, killed[1:])), "the killed worker's child to end", 30)  # it dies with its worker


def test_a_task_that_always_kills_its_worker_is_an_error_line(cluster: str, capfd: pytest.CaptureFixture[str]) -> None:
    reports: list[dict[str, Any]] = []
    ray_batch(["a", "doomed", "b"], doomed, address=cluster, on_result=reports.append, max_retries=1)
    assert sorted(reports, key=lambda r: r["file"]) == [
        {"file": "a"},
        {"file": "b"},
        {"file": "doomed", "error": "doomed: lost its Ray worker 2 times (WorkerCrashedError)"},
    ]
    time.sleep(1.0)  # what Ray publishes about the dead worker reaches the driver within this
    out, err = capfd.readouterr()
    assert (out, err) == ("", "")


def test_what_one_raises_ends_the_batch_as_it_was_raised(cluster: str, tmp_path: Path) -> None:
    with pytest.raises(RbcadError) as raised:
        ray_batch(["a"], partial(raising, tmp_path), address=cluster, on_result=lambda report: None, max_retries=2)
    assert type(raised.value) is RbcadError and str(raised.value) == "a: raised in the worker"
    assert (tmp_path / "attempts").read_text() == "a\n"  # not retried


@pytest.mark.parametrize(("signum", "line", "code"), [(signal.SIGINT, "interrupted", 130), (signal.SIGTERM, "terminated", 143)])
def test_ctrl_c_and_sigterm_cancel_the_tasks_under_way(
    cluster: str, tmp_path: Path, capsys: pytest.CaptureFixture[str], signum: int, line: str, code: int
) -> None:
    items = [f"item{index}" for index in range(6)]
    before = {number: signal.getsignal(number) for number in interrupts.SIGNALS}

    def interrupt_when_both_run() -> None:
        _wait_for(lambda: len(list(tmp_path.glob("*.pid"))) >= 2, "two tasks to start")
        os.kill(os.getpid(), signum)

    threading.Thread(target=interrupt_when_both_run, daemon=True).start()
    with interrupts.handling():
        with pytest.raises(interrupts.Interrupted) as raised:  # the command's own, not Ray's KeyboardInterrupt
            ray_batch(items, partial(sleeper, tmp_path), address=cluster, on_result=lambda report: None)
        assert interrupts.report(raised.value) == code
    assert capsys.readouterr().err == f"rbcad: {line}: 0 of 6 files done; nothing half-written\n"
    workers = [int(path.read_text()) for path in tmp_path.glob("*.pid")]
    assert len(workers) >= 2  # two CPUs: two ran
    _wait_for(lambda: not any(map(_alive, workers)), "the cancelled tasks' workers to end", 30)
    assert {number: signal.getsignal(number) for number in interrupts.SIGNALS} == before


def test_without_ray_one_line_says_how_to_install_it(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    with pytest.raises(RbcadError) as raised:
        ray_batch(["a"], doomed, address=None, on_result=lambda report: None)
    assert str(raised.value) == NEEDS_RAY == "--engine ray needs Ray: pip install 'rbcad[cluster]'"
    code = "import sys; sys.modules['ray'] = None\nimport rbcad, rbcad.cli, rbcad.cli.main, rbcad.cli.ray_engine\n"
    result = subprocess.run([sys.executable, "-c", code], env=os.environ | {"PYTHONPATH": str(REPOSITORY)}, capture_output=True, text=True)
    assert result.returncode == 0 and result.stderr == "", result.stderr


def test_bad_arguments_are_one_line_before_any_ray() -> None:
    with pytest.raises(RbcadError, match=r"^in_flight must be at least 1, got 0$"):
        ray_batch(["a"], doomed, address=None, on_result=lambda report: None, in_flight=0)
    with pytest.raises(RbcadError, match=r"^max_retries must be at least 0, got -1$"):
        ray_batch(["a"], doomed, address=None, on_result=lambda report: None, max_retries=-1)
