"""Every subcommand over a corpus of bad inputs, as typed: exit 2, one line on stderr naming what is wrong, no traceback.

The rows of issue 12 ("tracebacks instead of one line", "silent nonsense with exit 0") are here with the
fragment of the message that must name the parameter and its valid range.  Each command runs in a fresh process
as typed, forked from a server that loaded the command and OpenCascade once (:func:`tests.commands.run`: 0.1 s
a case where a new interpreter takes 1.3 s).
"""

from __future__ import annotations

from pathlib import Path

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
    (["build", "circle", "--center", "1e308,0,0", "-o", OUT], "it must stay within 1e+07 mm"),
    (["build", "circle", "--center", "nan,0,0", "-o", OUT], "--center must be finite"),
    (["build", "circle", "--center", "1,2", "-o", OUT], "X,Y,Z"),
    (["build", "circle", "--normal", "0,0,0", "-o", OUT], "normal must be a non-zero vector"),
    (["build", "circle", "--normal", "inf,0,0", "-o", OUT], "normal must be finite"),
    (["build", "circle", "--solid", "extrude", "--height", "1e300", "-o", OUT], "--height must lie in [0.0001, 1e+07] mm"),
    (["build", "circle", "--solid", "extrude", "--height", "0", "-o", OUT], "--height must be > 0"),
    (["build", "circle", "--solid", "torus", "--major-radius", "1e300", "-o", OUT], "--major-radius must lie in"),
    (["build", "circle", "--radius", "9e6", "--solid", "extrude", "--height", "9e6", "-o", OUT], "it must stay within 1e+07 mm"),
    (["build", "quadratic-arc", "--param", "sweep=1e-300", "-o", OUT], "OpenCascade needs at least 0.0001 mm"),
    (["build", "quadratic-arc", "--param", "sweep=1e-20", "-o", OUT], "OpenCascade needs at least 0.0001 mm"),
    (["build", "arc", "--param", "sweep=1e-9", "-o", OUT], "OpenCascade needs at least 0.0001 mm"),
    (["build", "quadratic-arc", "--param", "sweep=4", "-o", OUT], "sweep must lie in"),
    (["build", "quadratic-arc", "--param", "sweep=abc", "-o", OUT], "--param sweep must be a float"),
    (["build", "circle", "--param", "degree=x", "-o", OUT], "--param degree must be an int"),
    (["build", "circle", "--param", "degree=1000", "-o", OUT], "degree must be >= 2 and <= 12"),
    (["build", "circle", "--param", "degree", "-o", OUT], "KEY=VALUE"),
    (["build", "quadratic-circle", "--param", "pieces=2", "-o", OUT], "pieces must be >= 3"),
    (["build", "quartic-circle", "--param", "weight=0", "-o", OUT], "no parameter 'weight'"),
    (["build", "nope", "-o", OUT], "unknown construction"),
    (["build", "circle", "--stl", "{tmp}/x.stl", "-o", OUT], "--stl needs --solid"),
    (["build", "circle", "-o", "{tmp}"], "it is a folder"),
    (["build", "circle", "-o", "{tmp}/missing/x.step"], "does not exist"),
    (["build", "circle", "--png", "{tmp}/missing/x.png", "-o", OUT], "does not exist"),
    (["build", "circle", "--solid", "extrude", "--stl", "{tmp}/missing/x.stl", "-o", OUT], "does not exist"),
    (["build", "circle", "--solid", "cube", "-o", OUT], "invalid choice"),
    (["build", "circle"], "-o/--output"),
    # plot
    (["plot", "circle", "--param", "degree=13", "-o", "{tmp}/x.png"], "degree must be >= 2 and <= 12"),
    (["plot", "circle", "-o", "{tmp}/x.pdf"], ".png or .svg"),
    (["plot", "circle", "-o", "{tmp}/missing/x.png"], "does not exist"),
    # gallery
    (["gallery", "--out", "{tmp}/missing"], "no such folder"),
    (["gallery", "--out", "{tmp}/file.txt"], "no such folder"),
    # check
    (["check", "{tmp}/missing.step"], "no such file or folder"),
    (["check", "{tmp}/empty"], "a folder with no STEP files"),
    (["check", "{tmp}/file.txt"], "not a STEP file"),
    (["check", "--tol", "1e10", "{tmp}/file.txt"], "--tol must be > 0 and < 0.001"),
    (["check", "--tol", "nan", "{tmp}/file.txt"], "--tol must be > 0 and < 0.001"),
    (["check", "--tol", "0", "{tmp}/file.txt"], "--tol must be > 0 and < 0.001"),
    (["check", "--timeout", "nan", "{tmp}/file.txt"], "--timeout must be finite"),
    (["check", "--timeout", "-1", "{tmp}/file.txt"], "--timeout must be > 0"),
    (["check", "--memory", "10", "{tmp}/file.txt"], "--memory must lie in [1024, 1048576]"),
    (["check", "--memory", "99999999999", "{tmp}/file.txt"], "--memory must lie in [1024, 1048576]"),
    (["check", "--jobs", "0", "{tmp}/file.txt"], "--jobs must lie in [1, 64]"),
    (["check", "--jobs", "1000", "{tmp}/file.txt"], "--jobs must lie in [1, 64]"),
    (["check"], "the following arguments are required"),
    # selfcheck, list, the command itself
    (["selfcheck", "--samples", "0"], "samples must be >= 101 and <= 2000001"),
    (["selfcheck", "--samples", "2"], "samples must be >= 101 and <= 2000001"),
    (["selfcheck", "--samples", "100000000000"], "samples must be >= 101 and <= 2000001"),
    (["selfcheck", "--samples", "many"], "invalid int value"),
    (["list", "--bogus"], "unrecognized arguments: --bogus"),
    (["frobnicate"], "invalid choice"),
]


def test_every_bad_input_is_one_line_naming_it(tmp_path: Path) -> None:
    (tmp_path / "empty").mkdir()
    (tmp_path / "file.txt").write_text("not a model\n")
    cases = [([a.format(tmp=tmp_path) for a in argv], fragment) for argv, fragment in BAD]
    results = [run(*argv, timeout=300) for argv, _ in cases]
    failures = []
    for (argv, fragment), out in zip(cases, results):
        lines = [line for line in out.stderr.splitlines() if line.strip()]
        ok = out.returncode == 2 and "Traceback" not in out.stderr + out.stdout and len(lines) == 1 and fragment in lines[0]
        if not ok:
            failures.append(f"rbcad {' '.join(argv)} -> exit {out.returncode}: {out.stderr.strip()[-300:]!r}")
    assert not failures, "\n".join(failures)
    assert not (tmp_path / "x.step").exists()  # nothing was written by a refused command
