"""``--results FILE.jsonl``: a batch killed at any point and started again ends with every file recorded exactly once.

The file format and its reading (rbcad.cli.results) directly; then the command as typed in a pseudo-terminal
(tests/test_interrupts.py's ``typed``): ``check`` and ``convert`` of a folder killed with SIGKILL (the whole
process group: a lost node) or interrupted with Ctrl-C after a few files, then run again with the same FILE.
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import shutil
import signal
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from rbcad.cli.results import Recorded, Results, file_key, fingerprint, latest, tally, walk
from tests.helpers import DATA

pytestmark = pytest.mark.cli

MODELS = sorted(p for p in DATA.rglob("*") if p.suffix.lower() in (".step", ".stp"))
#: The one-face models of tests/data (under 40 kB): each converts in about a second.
SMALL = [p for p in MODELS if p.stat().st_size < 40_000]


def _corpus(folder: Path, copies: int, models: list[Path] = MODELS) -> Path:
    """``copies`` sub-folders of links to ``models`` (every STEP file of tests/data): a folder a batch takes a while over."""
    for copy in range(copies):
        sub = folder / f"part{copy}"
        sub.mkdir(parents=True)
        for model in models:
            (sub / f"{model.parent.name}-{model.name}").symlink_to(model)
    return folder


def _lines(path: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def _naming(folder: Path) -> list[int]:
    """The live processes whose command line names ``folder`` (a Ray started with its files there)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            with contextlib.suppress(OSError):
                status = entry.joinpath("stat").read_text().rsplit(")", 1)[1].split()[0]
                if status != "Z" and str(folder) in entry.joinpath("cmdline").read_bytes().decode(errors="replace"):
                    found.append(int(entry.name))
    return found


def _waited(condition: Callable[[], bool], seconds: float = 60) -> bool:
    deadline = time.monotonic() + seconds
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.2)
    return True


def _comparable(report: dict[str, Any]) -> dict[str, Any]:
    """A report without what differs from run to run (time, memory)."""
    return {k: v for k, v in report.items() if k not in ("resources", "seconds")}


def test_a_line_cut_short_is_cut_off_and_the_file_done_again(tmp_path: Path) -> None:
    model = tmp_path / "a.step"
    model.write_text("ISO-10303-21;\nEND-ISO-10303-21;\n")
    results = tmp_path / "r.jsonl"
    stamp = fingerprint(model)
    results.write_text(json.dumps(stamp | {"outcome": "ok", "result": {"file": str(model)}}) + "\n" + '{"path": "/x", "si')
    with Results(results) as opened:
        assert len(opened.recorded) == 1 and model in opened.recorded
    assert results.read_text().endswith("}}\n")  # the unfinished line is gone: the next one starts on its own line
    os.utime(model, ns=(1, 1))  # changed: no longer recorded
    assert model not in Results(results).recorded


def test_latest_and_tally_keep_the_last_line_of_each_path(tmp_path: Path) -> None:
    results = tmp_path / "r.jsonl"
    outcomes = ["error", "ok", "ok", "review", "ok"]
    rows = [{"path": p, "size": 1, "mtime_ns": n, "sha256": "", "outcome": outcomes[n], "result": {"n": n}} for n, p in enumerate("abcab")]
    text = "".join(json.dumps(r) + "\n" for r in rows)
    results.write_text(text + "not json\n" + '{"path": "d", "size": 1, "mtime_ns": 1, "sha256": "", "outcome": "ok", "res')
    assert [(r["path"], r["result"]["n"]) for r in latest(results)] == [("c", 2), ("a", 3), ("b", 4)]
    assert tally(results) == {"ok": 2, "review": 1}  # a: review (its last line), b: ok, c: ok; d cut short
    with Results(results) as opened:  # the line cut short is cut off: d is not recorded
        assert len(opened.recorded) == 5 and opened.tally() == tally(results)
        opened.append({"path": "c", "size": 1, "mtime_ns": 9, "sha256": ""}, "error", {"error": "c: broken"})
        assert opened.tally() == {"ok": 1, "review": 1, "error": 1}
    assert tally(results) == {"ok": 1, "review": 1, "error": 1}


def test_recorded_keys_take_eight_bytes_a_file() -> None:
    recorded = Recorded(file_key(f"/corpus/{i}.step", i, i) for i in range(100_000))
    assert len(recorded) == 100_000 and recorded._keys.nbytes == 800_000


def test_the_walk_is_lazy_sorted_and_leaves_out_what_is_recorded(tmp_path: Path) -> None:
    folder = _corpus(tmp_path / "models", 2)
    files = list(walk([folder]))
    assert files == sorted(files) and len(files) == 2 * len(MODELS)
    first = walk([folder])
    assert next(first) == files[0]  # one file found without walking the rest
    recorded = Recorded(file_key(fingerprint(p)["path"], p.stat().st_size, p.stat().st_mtime_ns) for p in files[:5])
    assert list(walk([folder], recorded)) == files[5:]


@pytest.mark.once  # the orchestration of files is rbcad's own: the OCP version does not change it
@pytest.mark.parametrize("how", ["sigkill", "ctrl-c", "ray"])
def test_check_killed_and_started_again_records_every_file_once(tmp_path: Path, how: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """Stopped after five files (SIGKILL of the whole process group: a node lost; Ctrl-C; Ctrl-C with the Ray
    engine, which the second run uses too), then run again: every file once, and (SIGKILL, Ray) FILE as one clean
    run of the local engine writes it, file for file.  The Ray that the command starts on this machine prints
    nothing and leaves no process (its token and files in a folder of the test's, not the user's ~/.ray)."""
    pytest.importorskip("OCP")
    if how == "ray":
        pytest.importorskip("ray")
        ray_folder = Path(tempfile.mkdtemp(prefix="rbcad-ray-"))  # short: Ray's socket paths lie under it
        (ray_folder / "token").write_text(secrets.token_hex(32))
        for key in [key for key in os.environ if key.startswith("RAY_")]:
            monkeypatch.delenv(key)
        monkeypatch.setenv("RAY_AUTH_TOKEN_PATH", str(ray_folder / "token"))
        monkeypatch.setenv("RAY_TMPDIR", str(ray_folder))
        # Ray runs its workers at nice 15: beside a busy test suite they got almost no CPU (193 s, 27 s idle)
        monkeypatch.setenv("RAY_worker_niceness", "0")
    from tests.test_interrupts import ctrl_c, typed

    folder = _corpus(tmp_path / "models", 1 if how == "ray" else 2)
    results = tmp_path / "check.jsonl"
    argv = ["check", str(folder), "--results", str(results), *(["--engine", "ray"] if how == "ray" else ["--jobs", "2"])]

    def ready(terminal: str, stdout: str, pid: int) -> bool:
        return results.exists() and results.read_text().count("\n") >= 5

    def kill(master: int, pid: int) -> None:
        os.killpg(pid, signal.SIGKILL)  # the command, its fork server and its children at once: a node lost

    first = typed(argv, tmp_path / "out1.txt", ready, kill if how == "sigkill" else ctrl_c)  # no process left after
    assert first.returncode == (-signal.SIGKILL if how == "sigkill" else 130), first.terminal
    done_first = len(_lines(results))
    assert 5 <= done_first < len(list(walk([folder]))), done_first
    from tests.commands import run

    second = run(*argv, timeout=900, env=dict(os.environ))
    assert second.returncode == 0, second.stderr
    if how == "ray":
        said = first.terminal + second.stderr
        assert not [word for word in ("raylet", "Ray ", "ray.", "WARNING", "INFO", "Traceback") if word in said], said  # quiet
        assert (ray_folder / "ray").is_dir() and _waited(lambda: not _naming(ray_folder)), _naming(ray_folder)
        shutil.rmtree(ray_folder, ignore_errors=True)
    lines = _lines(results)
    paths = [line["path"] for line in lines]
    expected = sorted(os.path.abspath(p) for p in walk([folder]))
    assert sorted(paths) == expected  # every file exactly once
    assert f"{len(expected) - done_first} done now, {done_first} recorded before" in second.stdout
    if how == "ctrl-c":
        return
    clean = tmp_path / "clean.jsonl"
    assert run("check", str(folder), "--results", str(clean), "--jobs", "2", timeout=900).returncode == 0
    by_path = {line["path"]: _comparable(line["result"]) for line in _lines(clean)}
    assert {line["path"]: _comparable(line["result"]) for line in lines} == by_path  # as one uninterrupted run


@pytest.mark.once
def test_convert_of_a_folder_killed_and_started_again_writes_and_records_every_file_once(tmp_path: Path) -> None:
    pytest.importorskip("OCP")
    from tests.commands import run
    from tests.test_interrupts import typed

    folder = _corpus(tmp_path / "models", 2, SMALL)
    out, results = tmp_path / "out", tmp_path / "convert.jsonl"
    argv = ["convert", str(folder), str(out), "--to", "nurbs", "--degree", "5", "--results", str(results), "--jobs", "2"]

    def ready(terminal: str, stdout: str, pid: int) -> bool:
        return results.exists() and results.read_text().count("\n") >= 2

    first = typed(argv, tmp_path / "out1.txt", ready, lambda master, pid: os.killpg(pid, signal.SIGKILL))
    assert first.returncode == -signal.SIGKILL  # a child killed mid-write may have left its hidden temporary
    second = run(*argv, timeout=1800)
    assert second.returncode in (0, 2), second.stderr  # 2: a model of tests/data that cannot be converted
    lines = _lines(results)
    assert sorted(line["path"] for line in lines) == sorted(os.path.abspath(p) for p in walk([folder]))
    for line in lines:
        if "result" in line:
            assert Path(line["result"]["output"]).is_file(), line["path"]
    assert not [p.name for p in out.rglob(".*") if p.is_file()]  # the resumed run removed what the killed one left
