"""``rbcad convert IN_DIR OUT_DIR`` and ``rbcad export IN_DIR OUT_DIR --format F`` as typed: a child per file, limits,
JSON lines, the summary table, exit 2 when a file failed, up-to-date outputs skipped, nothing half-written."""

from __future__ import annotations

import json
import os
import subprocess
import time
from pathlib import Path
from typing import Any

import pytest

from tests.commands import run

# once: the batch (a child per file, limits, skipping, the table) is rbcad's own; the conversions it runs are
# tested on both OCP versions by test_convert_command.py, test_nurbs.py and test_native.py (tests/conftest.py)
pytestmark = [pytest.mark.cli, pytest.mark.once]

pytest.importorskip("OCP")


def rbcad(*args: Any, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return run(*args, cwd=cwd, timeout=900)  # as typed, forked from a server that loaded OpenCascade once


def assert_bad_input(result: subprocess.CompletedProcess[str], fragment: str) -> None:
    assert result.returncode == 2, result.stdout + result.stderr
    assert "Traceback" not in result.stderr + result.stdout
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and fragment in lines[0], result.stderr


@pytest.fixture(scope="module")
def models(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder as users have them: a cylinder, a torus in a sub-folder (``.STP``), a truncated file, a text file."""
    from rbcad.cli.jobs import build

    folder = tmp_path_factory.mktemp("models")
    (folder / "sub").mkdir()
    build("circle", folder / "cylinder.step", solid="extrude")
    build("circle", folder / "sub" / "torus.STP", solid="torus", major_radius=3.0)
    whole = (folder / "cylinder.step").read_bytes()
    (folder / "cut.step").write_bytes(whole[: len(whole) // 2])
    (folder / "notes.txt").write_text("not a model\n")
    return folder


def _lines(result: subprocess.CompletedProcess[str]) -> dict[str, dict[str, Any]]:
    entries = [json.loads(line) for line in result.stdout.splitlines() if line.strip()]
    return {Path(e["input"]).name: e for e in entries}


def _valid_volume(path: Path) -> float:
    from rbcad.occ.shapes import compound, is_valid
    from rbcad.occ.step import import_step
    from rbcad.occ.verify import measures

    shape = compound([item.shape for item in import_step(path)])
    assert is_valid(shape), path
    return measures(shape).volume


def test_a_folder_converts_file_by_file_and_a_bad_file_is_its_own_error(models: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    result = rbcad("convert", models, out, "--to", "nurbs", "--jobs", "2", "--jsonl")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    entries = _lines(result)
    assert set(entries) == {"cylinder.step", "torus.STP", "cut.step"}  # the text file is not a model
    assert "truncated" in entries["cut.step"]["error"] and entries["cut.step"]["error"].startswith(str(models / "cut.step"))
    assert not (out / "cut.step").exists()
    for name, relative in (("cylinder.step", "cylinder.step"), ("torus.STP", "sub/torus.STP")):
        entry = entries[name]
        assert entry["output"] == str(out / relative) and entry["exact_faces"] == entry["faces"] and entry["degree"] == 8
        assert entry["file"]["valid"] and entry["resources"]["peak_memory_mb"] > 0
        before = _valid_volume(models / relative)
        assert abs(_valid_volume(out / relative) - before) <= 1e-9 * before  # the file as written, read back
    assert not [p for p in out.rglob("*") if p.name.endswith(".rbcad-tmp")]
    assert result.stderr.strip().splitlines()[-1].startswith("rbcad: error: 1 of 3 files failed (first: ")


def test_a_second_run_skips_what_is_up_to_date_and_force_redoes_it(models: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    rbcad("convert", models, out, "--to", "nurbs")
    written = {p: p.stat().st_mtime_ns for p in out.rglob("*.*")}
    again = rbcad("convert", models, out, "--to", "nurbs")
    assert again.returncode == 2  # the truncated file still fails
    table = again.stdout.splitlines()
    assert "skipped (up to date)" in next(line for line in table if "cylinder.step" in line)
    assert table[-1].startswith("3 files in ") and "0 written, 2 skipped" in table[-1] and "1 failed" in table[-1]
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*.*")} == written
    later = time.time() + 5
    os.utime(models / "cylinder.step", (later, later))  # the input changed after its output was written
    try:
        entries = _lines(rbcad("convert", models, out, "--to", "nurbs", "--jsonl"))
        assert "skipped" not in entries["cylinder.step"] and entries["torus.STP"]["skipped"] == "up to date"
        forced = _lines(rbcad("convert", models, out, "--to", "nurbs", "--jsonl", "--force"))
        assert not any("skipped" in e for e in forced.values())
    finally:
        now = time.time() - 60
        os.utime(models / "cylinder.step", (now, now))


def test_the_summary_table_has_a_row_per_file_and_the_totals(models: Path, tmp_path: Path) -> None:
    result = rbcad("convert", models / "sub", tmp_path / "native", "--to", "native")
    assert result.returncode == 0, result.stderr
    header, row, totals = result.stdout.splitlines()
    assert header.split()[:2] == ["file", "done"] and "torus.STP" in row and row.rstrip().endswith("ok")
    assert totals.startswith("1 file in ") and "1 written, 0 skipped" in totals and "0 failed" in totals


def test_a_file_over_the_time_limit_is_its_error_and_leaves_nothing(models: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    result = rbcad("convert", models / "sub", out, "--to", "nurbs", "--timeout", "0.05", "--jsonl")
    assert result.returncode == 2
    (entry,) = _lines(result).values()
    assert entry["error"] == f"{models / 'sub' / 'torus.STP'}: converting it took longer than --timeout 0.05 s (raise --timeout)"
    assert not [p for p in out.rglob("*") if p.is_file()]


def test_one_file_runs_in_a_child_when_a_limit_is_given_and_goes_into_a_folder_named(models: Path, tmp_path: Path) -> None:
    assert_bad_input(
        rbcad("convert", models / "cylinder.step", tmp_path / "c.step", "--to", "nurbs", "--timeout", "0.05"),
        "converting it took longer than --timeout 0.05 s",
    )
    assert not list(tmp_path.iterdir())
    result = rbcad("convert", models / "cylinder.step", tmp_path, "--to", "nurbs", "--degree", "4", "--memory", "4096", "--json")
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["output"] == str(tmp_path / "cylinder.step") and (tmp_path / "cylinder.step").is_file()


def test_a_killed_child_leaves_no_temporary_file_and_the_old_output_intact(tmp_path: Path) -> None:
    from rbcad.cli.children import Limits
    from rbcad.cli.folders import FileJob, run_file
    from rbcad.errors import StepError

    source, target = tmp_path / "in.step", tmp_path / "out" / "in.step"
    source.write_text("ISO-10303-21;\nEND-ISO-10303-21;\n")
    target.parent.mkdir()
    target.write_text("the user's old file\n")
    job = FileJob(source, target)
    with pytest.raises(StepError, match=r"in\.step: writing it took longer than --timeout 2 s"):
        run_file("tests.test_folders:write_and_hang", job, {}, Limits(2.0, 2048, "writing it"))
    assert sorted(p.name for p in target.parent.iterdir()) == ["in.step"] and target.read_text() == "the user's old file\n"


def write_and_hang(source: str, target: str) -> dict[str, Any]:
    """A job killed mid-write: it opens the output's hidden temporary and never finishes."""
    from rbcad._files import atomic_path

    with atomic_path(target) as temporary:
        temporary.write_text("half")
        time.sleep(600)
    return {}


def test_a_child_that_dies_is_named_by_its_last_stderr_line_kept_in_no_named_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The child's stderr goes to an unnamed temporary (nothing to leave behind when the command is SIGKILLed): the
    temporary folder holds nothing of the child's while it runs, and its last line names the death.  (This process
    is not the command: the fork server's folder stays until it ends.)"""
    import tempfile

    from rbcad.cli.children import Limits, run_in_child
    from rbcad.errors import StepError

    temporaries = tmp_path / "tmp"
    temporaries.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(temporaries))
    source = tmp_path / "in.step"
    with pytest.raises(StepError) as caught:
        run_in_child("tests.test_folders:list_and_die", (str(temporaries),), source, Limits(120.0, 2048))
    assert str(caught.value) == f"{source}: it could not be read or checked (exit 3: the temporary folder holds [])"
    assert not _besides_the_fork_server(str(temporaries))


@pytest.mark.parametrize("where", ["short", "too long for a socket"])
def test_a_command_that_ran_children_leaves_nothing_in_the_temporary_folder(models: Path, tmp_path: Path, where: str) -> None:
    """``rbcad check --jobs 2`` as typed (a fork server, a child per file, the command's ``os._exit``) with TMPDIR
    a folder of its own: empty afterwards (the fork server's ``pymp-*`` folder and socket removed, no child's file).
    A TMPDIR too long for the server's socket path (108 bytes) works too: the socket goes to /tmp."""
    import shutil
    import sys
    import tempfile

    if where == "short":
        temporaries = Path(tempfile.mkdtemp(prefix="rbcad-test-", dir="/tmp"))
    else:
        temporaries = tmp_path / ("long-" * 16)
        temporaries.mkdir()
        assert len(str(temporaries)) > 108
    files = [models / "cylinder.step", models / "sub" / "torus.STP"]
    result = subprocess.run(
        [sys.executable, "-m", "rbcad.cli", "check", "--jobs", "2", *map(str, files)],
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "TMPDIR": str(temporaries)},
    )
    left = list(temporaries.iterdir())
    if where == "short":
        shutil.rmtree(temporaries)
    assert result.returncode == 0, result.stderr
    assert not left


def test_a_script_without_a_main_guard_is_told_so(models: Path, tmp_path: Path) -> None:
    """A script that calls a batch function at its top level: each child imports it again and multiprocessing refuses
    to start it before the job begins (nothing on the child's own stderr); the file's error says what to do."""
    import sys

    script = tmp_path / "unguarded.py"
    script.write_text(
        "from pathlib import Path\n"
        "from rbcad.cli.check import check_batch\n"
        f"print(check_batch([Path({str(models / 'cylinder.step')!r})])[0]['error'])\n"
    )
    result = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().endswith(
        """(exit 1: it ended before its job began: a script that calls rbcad's batch functions must do so under 'if __name__ == "__main__":' (the child imports the script again))"""
    )


def _besides_the_fork_server(folder: str) -> list[str]:
    """What ``folder`` holds but the fork server's own ``pymp-*`` folder (its socket, there while the process lives)."""
    return sorted(name for name in os.listdir(folder) if not name.startswith("pymp-"))


def list_and_die(folder: str) -> dict[str, Any]:
    """A job that dies without a report, its last stderr line what ``folder`` holds."""
    import sys

    print("a first line", file=sys.stderr)
    print(f"the temporary folder holds {_besides_the_fork_server(folder)}", file=sys.stderr, flush=True)
    os._exit(3)


def test_an_export_folder_writes_each_model_in_the_format_asked(models: Path, tmp_path: Path) -> None:
    out = tmp_path / "iges"
    result = rbcad("export", models / "sub", out, "--format", "igs", "--jsonl")
    assert result.returncode == 0, result.stderr
    (entry,) = _lines(result).values()
    assert entry["output"] == str(out / "torus.igs") and entry["format"] == "iges" and entry["exact_faces"] == entry["faces"]
    from rbcad.occ.iges import import_iges
    from rbcad.occ.shapes import is_valid

    assert is_valid(import_iges(out / "torus.igs"))


@pytest.mark.parametrize(
    ("arguments", "fragment"),
    [
        (("convert", "{models}", "{models}/out", "--to", "nurbs"), "must not be INPUT"),
        (("convert", "{models}", "{models}/cylinder.step", "--to", "nurbs"), "OUTPUT must be a folder when INPUT is one"),
        (("convert", "{models}", "{tmp}/no/such/out", "--to", "nurbs"), "its parent folder"),
        (("convert", "{tmp}/empty", "{tmp}/out", "--to", "nurbs"), "a folder with no STEP files"),
        (("convert", "{models}", "{tmp}/out", "--to", "nurbs", "--jobs", "0"), "--jobs must lie in [1, 64]"),
        (("convert", "{models}", "{tmp}/out", "--to", "nurbs", "--timeout", "-1"), "--timeout"),
        (("convert", "{models}", "{tmp}/out", "--to", "nurbs", "--memory", "10"), "--memory must lie in [1024, 1048576] (MiB"),
        (("convert", "{models}", "{tmp}/out", "--to", "nurbs", "--degree", "13"), "--degree must lie in [2, 12]"),
        (("export", "{models}", "{tmp}/out"), "--format names the format"),
        (("export", "{models}", "{tmp}/out", "--format", "dxf"), "--format must be one of"),
        (("export", "{models}/cylinder.step", "{tmp}/c.igs", "--format", "igs"), "--format is for a folder"),
    ],
)
def test_bad_folder_options_are_one_line_and_write_nothing(models: Path, tmp_path: Path, arguments: tuple[str, ...], fragment: str) -> None:
    (tmp_path / "empty").mkdir()
    typed = [a.format(models=models, tmp=tmp_path) for a in arguments]
    assert_bad_input(rbcad(*typed), fragment)
    assert not (tmp_path / "out").exists() and not (models / "out").exists()
