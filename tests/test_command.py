"""The rbcad command end to end, in subprocesses: list, build, plot, gallery, check, bad input.

Every bad input must give exit code 2 and one line on stderr, never a traceback.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("OCP")

SAMPLES = Path(__file__).resolve().parent.parent.parent / "shared" / "step-samples"
CONSTRUCTIONS = [
    "quadratic-arc",
    "quadratic-circle",
    "quartic-circle",
    "quintic-circle",
    "cubic-arc",
    "cubic-semicircle",
    "cubic-semicircle-ruler",
    "circle",
    "arc",
]


def rbcad(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "rbcad.cli", *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=600)


def assert_bad_input(result, fragment):
    assert result.returncode == 2, result.stdout + result.stderr
    assert "Traceback" not in result.stderr and "Traceback" not in result.stdout
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and fragment in lines[0], result.stderr


def test_list_names_every_construction():
    out = rbcad("list")
    assert out.returncode == 0
    for name in CONSTRUCTIONS:
        assert name in out.stdout
    data = json.loads(rbcad("list", "--json").stdout)
    assert {c["name"] for c in data} >= set(CONSTRUCTIONS)
    assert all("valid" in p for c in data for p in c["parameters"])


@pytest.mark.parametrize("name", CONSTRUCTIONS)
def test_build_then_check_round_trip(name, tmp_path):
    step = tmp_path / f"{name}.step"
    out = rbcad("build", name, "--radius", 7.5, "--center", "1,2,3", "--normal", "0,1,1", "-o", step, "--json")
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    assert report["edge"]["recognized"] and report["certificate"]["is_zero"]
    assert max(report["edge"]["max_distance"], report["edge"]["max_distance_native"]) <= 1e-12 * 7.5 * 10
    checked = json.loads(rbcad("check", step, "--json").stdout)
    (entry,) = checked["files"]
    assert entry["summary"]["exact"] == 1 and entry["summary"]["near"] == 0
    (curve,) = entry["curves"]
    assert curve["status"] == "exact" and abs(curve["radius"] - 7.5) <= 1e-9 * 7.5
    assert max(abs(a - b) for a, b in zip(curve["center"], (1, 2, 3))) <= 1e-9 * 7.5


def test_build_solids_stl_png_and_text_report(tmp_path):
    out = rbcad(
        "build",
        "quintic-circle",
        "--solid",
        "extrude",
        "--height",
        3,
        "-o",
        tmp_path / "c.step",
        "--stl",
        tmp_path / "c.stl",
        "--png",
        tmp_path / "c.png",
    )
    assert out.returncode == 0, out.stderr
    assert "solid extrude: volume error" in out.stdout and "recognized as a circle: yes" in out.stdout
    assert (tmp_path / "c.stl").stat().st_size > 1000 and (tmp_path / "c.png").stat().st_size > 1000
    for solid in ("nurbs-sphere", "torus"):
        report = json.loads(
            rbcad("build", "circle", "--param", "degree=7", "--solid", solid, "-o", tmp_path / f"{solid}.step", "--json").stdout
        )
        assert report["solid"]["valid"] and report["solid"]["volume_rel_error"] <= 1e-9
    report = json.loads(rbcad("build", "cubic-semicircle", "--solid", "revolve", "-o", tmp_path / "s.step", "--json").stdout)
    assert report["solid"]["volume_rel_error"] <= 1e-9
    report = json.loads(rbcad("build", "cubic-arc", "--param", "sweep=4*pi/3-1e-6", "-o", tmp_path / "a.step", "--json").stdout)
    assert report["weight_range"][0] > 0


def test_plot(tmp_path):
    assert rbcad("plot", "quartic-circle", "-o", tmp_path / "q.svg").returncode == 0
    assert rbcad("plot", "circle", "--param", "degree=8", "--speed", "-o", tmp_path / "s.png").returncode == 0
    assert (tmp_path / "q.svg").read_text().startswith("<?xml")


def test_gallery_is_deterministic(tmp_path):
    first = rbcad("gallery", "--out", tmp_path)
    assert first.returncode == 0, first.stderr
    files = sorted(p for p in tmp_path.rglob("*") if p.is_file())
    snapshot = {p: p.read_bytes() for p in files}
    assert (tmp_path / "README.md").exists() and any(p.suffix == ".stl" for p in files) and any(p.suffix == ".png" for p in files)
    second = rbcad("gallery", "--out", tmp_path)
    assert second.returncode == 0
    assert {p: p.read_bytes() for p in sorted(p for p in tmp_path.rglob("*") if p.is_file())} == snapshot
    assert "[22/22] README.md" in first.stderr  # the progress (one line per model when not a terminal)


@pytest.mark.skipif(not SAMPLES.is_dir(), reason="shared/step-samples not present")
def test_check_on_real_files():
    out = rbcad(
        "check",
        "--json",
        *(SAMPLES / f for f in ["as1-oc-214.stp", "as1_pe_203.stp", "screw.step", "base_interface_AP214.STEP", "featuretype.STEP"]),
    )
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["schema"] == "rbcad-check" and data["version"] == 1
    by_name = {Path(f["file"]).name: f for f in data["files"]}
    as1 = by_name["as1-oc-214.stp"]["summary"]
    assert (as1["exact"], as1["near"], as1["not_circle"], as1["pcurves"]) == (28, 0, 0, 28)
    assert as1["bspline_surfaces"] == 28 and as1["surfaces_exact"]["cylinder"] == 28
    assert sorted({round(c["radius"], 6) for c in by_name["as1-oc-214.stp"]["curves"]}) == [5.0, 7.5]
    pe = by_name["as1_pe_203.stp"]
    assert pe["file_unit"] == "INCH" and pe["length_unit"] == "mm" and pe["summary"]["native_circles"] == 56
    assert pe["summary"]["native_circle_radii"] == [127.0, 190.5]  # 5 and 7.5 inches, reported in mm
    screw = by_name["screw.step"]["summary"]
    assert (screw["exact"], screw["near"], screw["pcurves"], screw["native_circles"]) == (0, 4, 8, 10)
    assert by_name["base_interface_AP214.STEP"]["summary"]["native_circles"] == 44
    assert by_name["featuretype.STEP"]["summary"]["native_circles"] == 92
    for item in by_name["as1-oc-214.stp"]["curves"]:
        assert set(item) >= {"status", "radius", "center", "normal", "sweep", "max_rel_deviation"}
    strict = rbcad("check", "--strict", SAMPLES / "screw.step")
    assert strict.returncode == 1 and "near" in strict.stdout
    assert rbcad("check", "--strict", SAMPLES / "as1-oc-214.stp").returncode == 0
    text = rbcad("check", SAMPLES / "as1_pe_203.stp").stdout
    assert "file unit INCH" in text


def test_check_finds_a_non_circle(tmp_path):
    from rbcad import RationalBezier
    from rbcad.occ.curves import to_topods_edge
    from rbcad.occ.step import export_step

    ellipse = RationalBezier([[2, 0], [2, 1], [0, 1]], [1, 2**-0.5, 1])
    export_step(to_topods_edge(ellipse), tmp_path / "e.step")
    data = json.loads(rbcad("check", "--json", tmp_path / "e.step").stdout)
    assert data["files"][0]["summary"]["not_circle"] == 1


def test_bad_inputs_exit_2_with_one_line(tmp_path):
    (tmp_path / "empty.step").write_bytes(b"")
    (tmp_path / "binary.step").write_bytes(b"\x00\x01\x02ISO")
    (tmp_path / "text.step").write_text("hello world\n")
    good = tmp_path / "good.step"
    assert rbcad("build", "quadratic-circle", "-o", good).returncode == 0
    (tmp_path / "truncated.step").write_bytes(good.read_bytes()[: len(good.read_bytes()) // 2])
    (tmp_path / "folder.step").mkdir()
    assert_bad_input(rbcad("check", tmp_path / "missing.step"), "no such file")
    assert_bad_input(rbcad("check", tmp_path / "empty.step"), "empty")
    assert_bad_input(rbcad("check", tmp_path / "binary.step"), "binary")
    assert_bad_input(rbcad("check", tmp_path / "text.step"), "not a STEP file")
    assert_bad_input(rbcad("check", tmp_path / "truncated.step"), "truncated")
    assert_bad_input(rbcad("check", tmp_path / "folder.step"), "folder")
    assert_bad_input(rbcad("check", good, "--tol", "-1"), "--tol must be > 0")
    assert_bad_input(rbcad("build", "nope", "-o", tmp_path / "x.step"), "unknown construction")
    assert_bad_input(rbcad("build", "quadratic-arc", "--param", "sweep=4", "-o", tmp_path / "x.step"), "sweep must lie in")
    assert_bad_input(rbcad("build", "quadratic-arc", "--param", "zz=1", "-o", tmp_path / "x.step"), "no parameter 'zz'")
    assert_bad_input(rbcad("build", "quadratic-arc", "--param", "sweep=abc", "-o", tmp_path / "x.step"), "must be a float")
    assert_bad_input(rbcad("build", "quadratic-circle", "--radius", "-2", "-o", tmp_path / "x.step"), "--radius must be > 0")
    assert_bad_input(rbcad("build", "quadratic-circle", "--center", "1,2", "-o", tmp_path / "x.step"), "X,Y,Z")
    assert_bad_input(rbcad("build", "quadratic-arc", "--solid", "extrude", "-o", tmp_path / "x.step"), "needs a full circle")
    assert_bad_input(rbcad("build", "quadratic-circle", "-o", tmp_path / "missing" / "x.step"), "does not exist")
    assert_bad_input(rbcad("gallery", "--out", tmp_path / "missing"), "no such folder")
    assert_bad_input(rbcad("plot", "quadratic-arc", "-o", tmp_path / "x.jpg"), ".png or .svg")
    assert_bad_input(rbcad("frobnicate"), "invalid choice")


@pytest.mark.parametrize("command", ["list", "build", "plot", "gallery", "check", "selfcheck"])
def test_every_subcommand_has_help(command):
    out = rbcad(command, "--help")
    assert out.returncode == 0 and "usage: rbcad" in out.stdout


# ------------------------------------------------------------ hostile files (issue: check survives them)
def _hostile(tmp_path, kind):
    """A copy of the CAx-IF sample with one number pushed to an extreme."""
    import re

    text = (SAMPLES / "as1-oc-214.stp").read_text()
    if kind.startswith("weight"):
        match = re.search(r"RATIONAL_B_SPLINE_CURVE\s*\(\s*\(([^)]*)\)", text)
        weights = match.group(1).split(",")
        weights[1] = {"weight-1e300": "1.E300", "weight-1e8": "1.E8", "weight-0": "0."}[kind]
        text = text[: match.start(1)] + ",".join(weights) + text[match.end(1) :]
    else:
        match = re.search(r"CARTESIAN_POINT\s*\(\s*'[^']*'\s*,\s*\(\s*([-+0-9.E]+)", text)
        text = text[: match.start(1)] + "1.E400" + text[match.end(1) :]
    path = tmp_path / f"{kind}.stp"
    path.write_text(text)
    return path


@pytest.mark.skipif(not SAMPLES.is_dir(), reason="shared/step-samples not present")
def test_extreme_weights_are_never_exact_and_memory_stays_bounded(tmp_path):
    """A weight of 1e300 used to give 'exact' (every sample on one pole); 1e8 made the child grow to 24 GB (a full
    N x N SVD).  Now: not exact, and the whole check fits in 1 GiB of address space."""
    for kind in ("weight-1e300", "weight-1e8"):
        out = rbcad("check", "--json", "--memory", "1024", _hostile(tmp_path, kind))
        assert out.returncode == 0, out.stderr
        summary = json.loads(out.stdout)["files"][0]["summary"]
        assert summary["exact"] == 27 and summary["near"] + summary["not_circle"] == 1
        assert rbcad("check", "--strict", _hostile(tmp_path, kind)).returncode == 1


@pytest.mark.skipif(not SAMPLES.is_dir(), reason="shared/step-samples not present")
def test_nothing_is_dropped_silently(tmp_path):
    """A weight of 0 makes OpenCascade's reader drop two edges; a coordinate of 1e400 makes 56 curves unreadable:
    both are counted and explained (text and JSON), and --strict fails."""
    for kind, count in (("weight-0", 1), ("point-1e400", 56)):
        path = _hostile(tmp_path, kind)
        data = json.loads(rbcad("check", "--json", path).stdout)["files"][0]
        assert data["summary"]["unreadable"] == count == len(data["unreadable"])
        assert all(problem["reason"] for problem in data["unreadable"])
        text = rbcad("check", path)
        assert text.returncode == 0 and "could not read or classify" in text.stdout
        assert rbcad("check", "--strict", path).returncode == 1
    ok = json.loads(rbcad("check", "--json", SAMPLES / "as1-oc-214.stp").stdout)["files"][0]
    assert ok["summary"]["unreadable"] == 0 and ok["unreadable"] == []


@pytest.mark.skipif(not SAMPLES.is_dir(), reason="shared/step-samples not present")
def test_check_limits_are_one_line_errors():
    sample = SAMPLES / "as1-oc-214.stp"
    assert_bad_input(rbcad("check", "--timeout", "0.05", sample), "took longer than --timeout 0.05 s")
    assert_bad_input(rbcad("check", "--timeout", "-1", sample), "--timeout must be > 0")
    assert_bad_input(rbcad("check", "--memory", "10", sample), "--memory must lie in [1024, 1048576]")


@pytest.mark.skipif(not SAMPLES.is_dir(), reason="shared/step-samples not present")
def test_part21_comments_first_and_keywords_in_any_case_are_accepted(tmp_path):
    """Part 21 treats comments as white space and keywords case-insensitively; OpenCascade reads such files."""
    text = (SAMPLES / "as1-oc-214.stp").read_text()
    path = tmp_path / "commented.stp"
    path.write_text("/* written by a tool that comments first */\n" + text.replace("END-ISO-10303-21;", "End-ISO-10303-21;"))
    out = rbcad("check", "--json", path)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["files"][0]["summary"]["exact"] == 28


def test_tolerance_has_a_range(tmp_path):
    from rbcad import RationalBezier
    from rbcad.occ.curves import to_topods_edge
    from rbcad.occ.step import export_step

    good = export_step(to_topods_edge(RationalBezier([[0, 0], [1, 1], [2, 0]], [1, 0.5, 1])), tmp_path / "g.step")
    assert_bad_input(rbcad("check", good, "--tol", "1e10"), "--tol must be > 0 and < 0.001")
