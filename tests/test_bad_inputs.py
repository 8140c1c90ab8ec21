"""Every subcommand over a corpus of bad inputs, as typed: exit 2, one line on stderr naming what is wrong, no traceback,
nothing written -- and the same mistake in the same words in every subcommand (the contract of docs/cli.md).

:data:`BAD` holds the rows of issue 12 ("tracebacks instead of one line", "silent nonsense with exit 0") with the
fragment of the message that must name the parameter and its valid range; :data:`SAME_MISTAKE` one mistake made in
every subcommand that can make it, with the one line each must print.  Each command runs in a fresh process
as typed, forked from a server that loaded the command and OpenCascade once (:func:`tests.commands.run`: 0.1 s
a case where a new interpreter takes 1.3 s).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from tests.commands import run

# once: every case is refused by rbcad's own checks before OpenCascade does any work (tests/conftest.py)
pytestmark = [pytest.mark.cli, pytest.mark.once]

pytest.importorskip("OCP")

OUT = "{tmp}/x.step"
#: (argv, fragment of the one-line message)
BAD = [
    # build: sizes OpenCascade cannot represent, refused up front with the valid range
    (["build", "circle", "--radius", "1e-300", "-o", OUT], "--radius must lie in [0.0001, 1e+07] mm"),
    (["build", "circle", "--radius", "1e-30", "-o", OUT], "--radius must lie in [0.0001, 1e+07] mm"),
    (["build", "circle", "--radius", "1e300", "-o", OUT], "--radius must lie in [0.0001, 1e+07] mm"),
    (["build", "circle", "--radius", "nan", "-o", OUT], "--radius must be finite"),
    (["build", "circle", "--radius", "inf", "-o", OUT], "--radius must be finite"),
    (["build", "circle", "--radius", "-2", "-o", OUT], "--radius must be > 0"),
    (["build", "circle", "--radius", "abc", "-o", OUT], "--radius must be a number, got 'abc'"),
    (["build", "circle", "--center", "1e308,0,0", "-o", OUT], "it must stay within 1e+07 mm"),
    (["build", "circle", "--center", "nan,0,0", "-o", OUT], "--center must be finite"),
    (["build", "circle", "--center", "1,2", "-o", OUT], "--center must be three numbers X,Y,Z, got '1,2'"),
    (["build", "circle", "--normal", "0,0,0", "-o", OUT], "--normal must be a non-zero vector, got 0,0,0"),
    (["build", "circle", "--normal", "inf,0,0", "-o", OUT], "--normal must be finite"),
    (["build", "circle", "--solid", "extrude", "--height", "1e300", "-o", OUT], "--height must lie in [0.0001, 1e+07] mm"),
    (["build", "circle", "--solid", "extrude", "--height", "0", "-o", OUT], "--height must be > 0"),
    (["build", "circle", "--solid", "torus", "--major-radius", "1e300", "-o", OUT], "--major-radius must lie in"),
    (["build", "circle", "--radius", "9e6", "--solid", "extrude", "--height", "9e6", "-o", OUT], "it must stay within 1e+07 mm"),
    (["build", "quadratic-arc", "--param", "sweep=1e-300", "-o", OUT], "OpenCascade needs at least 0.0001 mm"),
    (["build", "quadratic-arc", "--param", "sweep=1e-20", "-o", OUT], "OpenCascade needs at least 0.0001 mm"),
    (["build", "arc", "--param", "sweep=1e-9", "-o", OUT], "OpenCascade needs at least 0.0001 mm"),
    (["build", "quadratic-arc", "--param", "sweep=4", "-o", OUT], "--param sweep must lie in"),
    (["build", "quadratic-arc", "--param", "sweep=abc", "-o", OUT], "--param sweep must be a float"),
    (["build", "circle", "--param", "degree=x", "-o", OUT], "--param degree must be an int"),
    (["build", "circle", "--param", "degree=1000", "-o", OUT], "--param degree must lie in [2, 12], got 1000"),
    (["build", "circle", "--param", "degree", "-o", OUT], "--param must look like KEY=VALUE, got 'degree'"),
    (["build", "quadratic-circle", "--param", "pieces=2", "-o", OUT], "--param pieces must be >= 3"),
    # weights so far apart that OpenCascade's evaluation of the curve breaks down: refused, not written as a circle
    (["build", "quartic-circle", "--param", "w2=1e300", "-o", OUT], "the curve as OpenCascade holds it lies 1.41 mm from the circle"),
    (["build", "quartic-circle", "--param", "w2=1e12", "-o", OUT], "mm from the circle it must be (at most 1e-07 mm"),
    (["build", "quartic-circle", "--param", "weight=0", "-o", OUT], "--param must name a parameter of quartic-circle"),
    (["build", "nope", "-o", OUT], "NAME must be a construction of 'rbcad list' (quadratic-arc, "),
    (["build", "circle", "--stl", "{tmp}/x.stl", "-o", OUT], "--stl needs --solid"),
    (["build", "circle", "-o", "{tmp}"], "-o/--output must end in .step or .stp (STEP), got"),
    (["build", "circle", "-o", "{tmp}/missing/x.step"], "does not exist"),
    (["build", "circle", "--png", "{tmp}/missing/x.png", "-o", OUT], "does not exist"),
    (["build", "circle", "--solid", "extrude", "--stl", "{tmp}/missing/x.stl", "-o", OUT], "does not exist"),
    (["build", "circle", "--solid", "cube", "-o", OUT], "--solid must be one of extrude, revolve, torus, nurbs-cylinder"),
    (["build", "circle"], "-o/--output must be given"),
    (["build", "circle", "-o"], "-o/--output needs a value"),
    # plot
    (["plot", "circle", "--param", "degree=13", "-o", "{tmp}/x.png"], "--param degree must lie in [2, 12], got 13"),
    (["plot", "circle", "-o", "{tmp}/x.pdf"], "-o/--output must end in .png or .svg (a picture), got"),
    (["plot", "circle", "-o", "{tmp}/missing/x.png"], "does not exist"),
    # gallery
    (["gallery", "--out", "{tmp}/file.txt"], "--out must be a folder (made if missing), got the file"),
    # check
    (["check", "--tol", "1e10", "{tmp}/file.txt"], "--tol must lie in (0, 0.001)"),
    (["check", "--tol", "nan", "{tmp}/file.txt"], "--tol must lie in (0, 0.001)"),
    (["check", "--tol", "0", "{tmp}/file.txt"], "--tol must lie in (0, 0.001)"),
    (["check", "--timeout", "nan", "{tmp}/file.txt"], "--timeout must be finite"),
    (["check", "--memory", "99999999999", "{tmp}/file.txt"], "--memory must lie in [1024, 1048576]"),
    (["check", "--jobs", "1000", "{tmp}/file.txt"], "--jobs must lie in [1, 64]"),
    (["check"], "PATH must be given"),
    # corpora: --results, --engine, --address
    (["check", "{tmp}/models", "--results", "{tmp}/r.jsonl", "--json"], "--json must not be given with --results"),
    (["check", "{tmp}/models", "--results", "{tmp}/empty"], "--results must be a file (JSON lines), got the folder"),
    (["check", "{tmp}/models", "--engine", "spark"], "--engine must be one of local, ray, got 'spark'"),
    (["check", "{tmp}/models", "--address", "auto"], "--address is for --engine ray, got --address 'auto' with --engine local"),
    (["convert", "{tmp}/models", "{tmp}/out", "--to", "nurbs", "--address", "auto"], "--address is for --engine ray"),
    # selfcheck, list, the command itself
    (["selfcheck", "--samples", "0"], "--samples must lie in [101, 2000001], got 0"),
    (["selfcheck", "--samples", "2"], "--samples must lie in [101, 2000001], got 2"),
    (["selfcheck", "--samples", "100000000000"], "--samples must lie in [101, 2000001], got 100000000000"),
    (["selfcheck", "--samples", "many"], "--samples must be an integer, got 'many'"),
    (["list", "--bogus"], "unrecognized arguments: --bogus"),
    (["frobnicate"], "COMMAND must be one of list, build, plot, gallery, check, convert, export, selfcheck, got 'frobnicate'"),
]

STEP = "{tmp}/model.step"
#: A mistake -> the one line every subcommand must print for it (``{tmp}`` the test's folder), and the command lines
#: that make it.  Refused before OpenCascade reads anything.
SAME_MISTAKE: dict[str, tuple[str, list[list[str]]]] = {
    "a missing file": (
        "{tmp}/missing.step: no such file or folder",
        [
            ["check", "{tmp}/missing.step"],
            ["convert", "{tmp}/missing.step", OUT, "--to", "nurbs"],
            ["export", "{tmp}/missing.step", "{tmp}/x.g2"],
        ],
    ),
    "a text file": (
        "{tmp}/file.txt: not a STEP file (it does not start with ISO-10303-21)",
        [["check", "{tmp}/file.txt"], ["convert", "{tmp}/file.txt", OUT, "--to", "nurbs"], ["export", "{tmp}/file.txt", "{tmp}/x.g2"]],
    ),
    "a truncated file": (
        "{tmp}/truncated.step: truncated (no END-ISO-10303-21 at the end)",
        [
            ["check", "{tmp}/truncated.step"],
            ["convert", "{tmp}/truncated.step", OUT, "--to", "native"],
            ["export", "{tmp}/truncated.step", "{tmp}/x.igs"],
        ],
    ),
    "an empty file": (
        "{tmp}/void.step: the file is empty",
        [["check", "{tmp}/void.step"], ["convert", "{tmp}/void.step", OUT, "--to", "nurbs"], ["export", "{tmp}/void.step", "{tmp}/x.step"]],
    ),
    "a binary file": (
        "{tmp}/binary.stp: a binary file, not STEP (ISO 10303-21) text",
        [
            ["check", "{tmp}/binary.stp"],
            ["convert", "{tmp}/binary.stp", OUT, "--to", "nurbs"],
            ["export", "{tmp}/binary.stp", "{tmp}/x.xml"],
        ],
    ),
    "a folder without STEP files": (
        "{tmp}/empty: a folder with no STEP files (*.step, *.stp, any case)",
        [
            ["check", "{tmp}/empty"],
            ["convert", "{tmp}/empty", "{tmp}/out", "--to", "nurbs"],
            ["export", "{tmp}/empty", "{tmp}/out", "--format", "igs"],
        ],
    ),
    "a degree out of range": (
        "must lie in [2, 12], got 99",
        [
            ["convert", STEP, OUT, "--to", "nurbs", "--degree", "99"],
            ["export", STEP, "{tmp}/x.g2", "--degree", "99"],
            ["export", "circle", "{tmp}/x.g2", "--degree", "99"],
            ["export", "circle", "{tmp}/x.g2", "--param", "degree=99"],
            ["build", "circle", "--param", "degree=99", "-o", OUT],
            ["plot", "circle", "--param", "degree=99", "-o", "{tmp}/x.png"],
        ],
    ),
    "a degree that is no integer": (
        "--degree must be an integer, got 'five'",
        [["convert", STEP, OUT, "--to", "nurbs", "--degree", "five"], ["export", STEP, "{tmp}/x.g2", "--degree", "five"]],
    ),
    "too many jobs": (
        "--jobs must lie in [1, 64] (each job is a child of up to --memory MiB), got 0",
        [
            ["check", "--jobs", "0", STEP],
            ["convert", STEP, OUT, "--to", "nurbs", "--jobs", "0"],
            ["export", STEP, "{tmp}/x.g2", "--jobs", "0"],
            ["convert", "{tmp}/models", "{tmp}/out", "--to", "nurbs", "--jobs", "0"],
        ],
    ),
    "too little memory": (
        "--memory must lie in [1024, 1048576] (MiB; OpenCascade alone maps ~700 MiB), got 10",
        [
            ["check", "--memory", "10", STEP],
            ["convert", STEP, OUT, "--to", "nurbs", "--memory", "10"],
            ["export", STEP, "{tmp}/x.g2", "--memory", "10"],
        ],
    ),
    "a negative time limit": (
        "--timeout must be > 0, got -1.0",
        [
            ["check", "--timeout", "-1", STEP],
            ["convert", STEP, OUT, "--to", "nurbs", "--timeout", "-1"],
            ["export", STEP, "{tmp}/x.g2", "--timeout", "-1"],
        ],
    ),
    "a zero normal": (
        "--normal must be a non-zero vector, got 0,0,0",
        [["build", "circle", "--normal", "0,0,0", "-o", OUT], ["export", "circle", "{tmp}/x.g2", "--normal", "0,0,0"]],
    ),
    "an unknown construction": (
        "NAME must be a construction of 'rbcad list' (quadratic-arc, quadratic-circle, quartic-circle, quintic-circle, "
        "cubic-arc, cubic-semicircle, cubic-semicircle-ruler, circle, arc), got 'nope'",
        [["build", "nope", "-o", OUT], ["plot", "nope", "-o", "{tmp}/x.png"], ["export", "nope", "{tmp}/x.g2"]],
    ),
    "a STEP output with another suffix": (
        "must end in .step or .stp (",
        [
            ["build", "circle", "-o", "{tmp}/x.stl"],
            ["convert", STEP, "{tmp}/x.stl", "--to", "nurbs"],
            ["convert", STEP, "{tmp}/x", "--to", "nurbs"],
        ],
    ),
    "an output of no format": (
        "must end in ",
        [
            ["build", "circle", "-o", "{tmp}/x.txt"],
            ["convert", STEP, "{tmp}/x.txt", "--to", "native"],
            ["export", STEP, "{tmp}/x.txt"],
            ["export", "circle", "{tmp}/x"],
            ["plot", "circle", "-o", "{tmp}/x.jpg"],
            ["build", "circle", "--png", "{tmp}/x.jpg", "-o", OUT],
            ["build", "circle", "--solid", "extrude", "--stl", "{tmp}/x.txt", "-o", OUT],
        ],
    ),
    "an output in a missing folder": (
        "the folder '{tmp}/missing' does not exist",
        [
            ["build", "circle", "-o", "{tmp}/missing/x.step"],
            ["convert", STEP, "{tmp}/missing/x.step", "--to", "nurbs"],
            ["export", "circle", "{tmp}/missing/x.g2"],
            ["export", STEP, "{tmp}/missing/x.igs"],
            ["plot", "circle", "-o", "{tmp}/missing/x.png"],
        ],
    ),
}


def _files(tmp_path: Path) -> None:
    """The inputs the command lines name: a text file, an empty, a binary, a truncated STEP file, an empty folder, and
    a STEP file that passes the first look (it is refused by something else before it is read)."""
    (tmp_path / "empty").mkdir()
    (tmp_path / "models").mkdir()
    (tmp_path / "file.txt").write_text("not a model\n")
    (tmp_path / "void.step").write_bytes(b"")
    (tmp_path / "binary.stp").write_bytes(b"\x89PNG\r\n\x1a\n\0\0")
    (tmp_path / "truncated.step").write_text("ISO-10303-21;\nHEADER;\nENDSEC;\nDATA;\n#1=CARTESIAN_POINT('',(0.,0.,")
    (tmp_path / "model.step").write_text("ISO-10303-21;\nHEADER;\nENDSEC;\nDATA;\nENDSEC;\nEND-ISO-10303-21;\n")
    (tmp_path / "models" / "a.step").write_text((tmp_path / "model.step").read_text())


def _refused(tmp_path: Path, argv: list[str]) -> tuple[str | None, str]:
    """``(the one line on stderr without 'rbcad: error: ', or None when the refusal broke the contract, why)``."""
    out = run(*(a.format(tmp=tmp_path) for a in argv), timeout=300)
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    why = f"rbcad {' '.join(argv)} -> exit {out.returncode}: {out.stderr.strip()[-300:]!r}"
    if out.returncode != 2 or "Traceback" in out.stderr + out.stdout or len(lines) != 1 or not lines[0].startswith("rbcad: error: "):
        return None, why
    return lines[0].removeprefix("rbcad: error: ").replace(str(tmp_path), "{tmp}"), why


def _written(tmp_path: Path) -> list[str]:
    return sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*"))


def test_every_bad_input_is_one_line_naming_it(tmp_path: Path) -> None:
    _files(tmp_path)
    before = _written(tmp_path)
    failures = []
    for argv, fragment in BAD:
        line, why = _refused(tmp_path, argv)
        if line is None or fragment not in line:
            failures.append(why)
    assert not failures, "\n".join(failures)
    assert _written(tmp_path) == before  # nothing was written by a refused command


@pytest.mark.parametrize("mistake", list(SAME_MISTAKE))
def test_the_same_mistake_reads_the_same_in_every_subcommand(tmp_path: Path, mistake: str) -> None:
    """Each command line of the mistake prints one line holding the mistake's words; for a file to read, the
    line is those words and nothing else."""
    _files(tmp_path)
    before = _written(tmp_path)
    words, commands = SAME_MISTAKE[mistake]
    lines, failures = [], []
    for argv in commands:
        line, why = _refused(tmp_path, argv)
        if line is None or words not in line:
            failures.append(why)
        lines.append(line)
    assert not failures, "\n".join(failures)
    if words.startswith("{tmp}/"):  # a mistake of a file to read: the whole line is the mistake's
        assert set(lines) == {words}, lines
    assert _written(tmp_path) == before


def test_numbers_in_messages_are_shown_as_python_numbers() -> None:
    """numpy 2 prints a scalar as ``np.float64(1.5)``; a message shows the number a user typed or passed
    (:func:`rbcad._validate.shown`), whatever type it came in."""
    import numpy as np

    from rbcad import circles
    from rbcad._validate import shown
    from rbcad.errors import RbcadError

    def numpy_int(value: int) -> Any:  # what a numpy caller passes where an int is typed
        return np.int64(value)

    assert shown(np.float64(1.5)) == "1.5" and shown(np.int64(3)) == "3" and shown("a.jpg") == "'a.jpg'"
    for call in (
        lambda: circles.circle(numpy_int(13)),
        lambda: circles.arc(np.float64(7.0)),
        lambda: circles.quadratic_circle(numpy_int(2)),
    ):
        with pytest.raises(RbcadError) as caught:
            call()
        assert "np." not in str(caught.value), caught.value
