"""The rbcad command end to end, as typed: list, build, plot, gallery, check, bad input.

Each command runs in a fresh process forked from a server that loaded the command and OpenCascade once
(:func:`tests.commands.run`); the listing and every subcommand's ``--help`` run in a new interpreter
(``python -m rbcad.cli``, :func:`tests.commands.run_fresh`), the entry point itself.

Every bad input must give exit code 2 and one line on stderr, never a traceback.  The tests of rbcad's own argument
checks and batch handling are ``second`` (tests/conftest.py): the OCP version cannot change them, so scripts/test
runs them in one environment.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("OCP")

from tests.commands import run, run_fresh
from tests.helpers import SAMPLES, known

pytestmark = pytest.mark.cli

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


def rbcad(*args: object, cwd: str | os.PathLike[str] | None = None) -> subprocess.CompletedProcess[str]:
    return run(*args, cwd=cwd, timeout=600)


def assert_bad_input(result: subprocess.CompletedProcess[str], fragment: str) -> None:
    assert result.returncode == 2, result.stdout + result.stderr
    assert "Traceback" not in result.stderr and "Traceback" not in result.stdout
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and fragment in lines[0], result.stderr


def test_list_names_every_construction() -> None:
    out = run_fresh("list")
    assert out.returncode == 0
    for name in CONSTRUCTIONS:
        assert name in out.stdout
    data = json.loads(rbcad("list", "--json").stdout)
    assert {c["name"] for c in data} >= set(CONSTRUCTIONS)
    assert all("valid" in p for c in data for p in c["parameters"])


def test_build_then_check_round_trip(tmp_path: Path) -> None:
    """Every construction built as typed, then one ``rbcad check`` of all the files (one child per file, as for any
    batch): each file's one curve exact, of the radius and centre it was built with."""
    steps = []
    for name in CONSTRUCTIONS:
        step = tmp_path / f"{name}.step"
        out = rbcad("build", name, "--radius", 7.5, "--center", "1,2,3", "--normal", "0,1,1", "-o", step, "--json")
        assert out.returncode == 0, (name, out.stderr)
        report = json.loads(out.stdout)
        assert report["edge"]["recognized"] and report["certificate"]["is_zero"], name
        assert max(report["edge"]["max_distance"], report["edge"]["max_distance_native"]) <= 1e-12 * 7.5 * 10, name
        steps.append(step)
    checked = json.loads(rbcad("check", *steps, "--json").stdout)
    assert sorted(Path(entry["file"]).stem for entry in checked["files"]) == sorted(CONSTRUCTIONS)
    for entry in checked["files"]:
        name = Path(entry["file"]).stem
        assert entry["summary"]["exact"] == 1 and entry["summary"]["near"] == 0, name
        (curve,) = entry["curves"]
        assert curve["status"] == "exact" and abs(curve["radius"] - 7.5) <= 1e-9 * 7.5, name
        assert max(abs(a - b) for a, b in zip(curve["center"], (1, 2, 3))) <= 1e-9 * 7.5, name


def test_build_solids_stl_png_and_text_report(tmp_path: Path) -> None:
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


def test_plot(tmp_path: Path) -> None:
    assert rbcad("plot", "quartic-circle", "-o", tmp_path / "q.svg").returncode == 0
    assert rbcad("plot", "circle", "--param", "degree=8", "--speed", "-o", tmp_path / "s.png").returncode == 0
    assert (tmp_path / "q.svg").read_text().startswith("<?xml")


#: The volume of every STL mesh the gallery writes, per OpenCascade version (the STL files are not committed; its
#: STEP, PNG and README are, in exports/). ``RBCAD_UPDATE_GOLDEN=1`` rewrites this OCP version's lines.
GALLERY_STL = Path(__file__).resolve().parent / "data" / "gallery-stl.txt"
EXPORTS = Path(__file__).resolve().parent.parent / "exports"
NUMBER = re.compile(rb"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


def ocp_version(step: Path) -> str:
    """The OpenCascade version a STEP file was written by (its header's 'Open CASCADE STEP processor X.Y')."""
    found = re.search(rb"Open CASCADE STEP processor ([\d.]+)", step.read_bytes())
    assert found, step
    return found.group(1).decode()


def stl_volume(path: Path) -> float:
    """The volume a binary STL mesh encloses: the sum of its facets' signed tetrahedra, v0 · (v1 × v2) / 6."""
    data = path.read_bytes()
    count = int(np.frombuffer(data[80:84], dtype="<u4")[0])
    records = np.frombuffer(data[84 : 84 + 50 * count], dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]))
    v = records["v"].astype(float)
    return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6)


def golden_volumes(version: str, volumes: dict[str, float]) -> dict[str, float]:
    """This OCP version's mesh volumes from GALLERY_STL; rewritten from ``volumes`` when RBCAD_UPDATE_GOLDEN=1."""
    lines = GALLERY_STL.read_text().splitlines() if GALLERY_STL.exists() else []
    if os.environ.get("RBCAD_UPDATE_GOLDEN") == "1":
        kept = [line for line in lines if not line.startswith(f"{version} ")]
        GALLERY_STL.write_text("".join(f"{line}\n" for line in [*kept, *(f"{version} {v!r} {n}" for n, v in volumes.items())]))
        lines = GALLERY_STL.read_text().splitlines()
    return {name: float(value) for v, value, name in (line.split() for line in lines) if v == version}


def same_but_rounding(fresh: bytes, golden: bytes) -> bool:
    """Equal text but for the last bits of its numbers, which another CPU's libm and SIMD may round otherwise.

    Numbers (the STEP file's 17-digit coordinates, the README's measured errors) match when within 1e-13 of their
    size (at least 1: the models have radius 1), so an error of 3.3e-16 printed as 2.2e-16 elsewhere matches and a
    moved pole does not; every other byte must be equal.  The STEP header's 'Open CASCADE STEP processor X.Y' (the
    one place the OCP version shows) is left out.
    """
    mask = rb"'Open CASCADE STEP processor [\d.]+','Open CASCADE [\d.]+'"
    fresh, golden = re.sub(mask, b"'OCP'", fresh), re.sub(mask, b"'OCP'", golden)
    if NUMBER.split(fresh) != NUMBER.split(golden):
        return False
    a = np.array([float(x) for x in NUMBER.findall(fresh)])
    b = np.array([float(x) for x in NUMBER.findall(golden)])
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= 1e-13 * np.maximum(1.0, np.abs(b))))


def same_image(fresh: Path, golden: Path) -> bool:
    """The same picture: equal pixels but at most one in 10^4 (antialiasing of an edge a rounding moves)."""
    from matplotlib.image import imread

    a, b = imread(fresh), imread(golden)
    return a.shape == b.shape and np.count_nonzero(np.any(a != b, axis=-1)) <= a.shape[0] * a.shape[1] // 10_000


def test_gallery_is_deterministic(tmp_path: Path) -> None:
    """The gallery once, compared with golden files: the committed exports/ (STEP, PNG, README) as written now on
    any machine (:func:`same_but_rounding`, :func:`same_image`), and the STL meshes' volumes of
    tests/data/gallery-stl.txt to 1e-9."""
    first = rbcad("gallery", "--out", tmp_path)
    assert first.returncode == 0, first.stderr
    files = sorted(p for p in tmp_path.rglob("*") if p.is_file())
    assert (tmp_path / "README.md").exists() and any(p.suffix == ".stl" for p in files) and any(p.suffix == ".png" for p in files)
    written = {p.relative_to(tmp_path) for p in files if p.suffix != ".stl"}
    committed = {p.relative_to(EXPORTS) for p in EXPORTS.rglob("*") if p.is_file() and p.relative_to(EXPORTS) in written}
    assert committed == written, f"written but not in exports/: {sorted(map(str, written - committed))} (run scripts/demo)"
    for rel in sorted(written):
        fresh, golden = tmp_path / rel, EXPORTS / rel
        same = same_image(fresh, golden) if rel.suffix == ".png" else same_but_rounding(fresh.read_bytes(), golden.read_bytes())
        assert same, f"exports/{rel} differs from what the gallery writes now (run scripts/demo)"
    volumes = {p.name: stl_volume(p) for p in sorted(tmp_path.glob("*.stl"))}
    expected = golden_volumes(ocp_version(tmp_path / "circle.step"), volumes)
    assert expected.keys() == volumes.keys()
    for name, volume in volumes.items():
        assert abs(volume - expected[name]) <= 1e-9 * abs(expected[name]), (name, volume, expected[name])
    from rbcad.cli.jobs import gallery_jobs

    total = len(gallery_jobs())
    lines = first.stderr.splitlines()  # the progress: one line per model when not a terminal
    assert len(lines) == total and lines[0].startswith(f"[1/{total}] ") and lines[-1] == f"[{total}/{total}] circle-nurbs-cone"


def test_check_on_real_files() -> None:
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


def test_check_finds_a_non_circle(tmp_path: Path) -> None:
    from rbcad import RationalBezier
    from rbcad.occ.curves import to_topods_edge
    from rbcad.occ.step import export_step

    ellipse = RationalBezier([[2, 0], [2, 1], [0, 1]], [1, 2**-0.5, 1])
    export_step(to_topods_edge(ellipse), tmp_path / "e.step")
    data = json.loads(rbcad("check", "--json", tmp_path / "e.step").stdout)
    assert data["files"][0]["summary"]["not_circle"] == 1


@pytest.mark.second  # rbcad's own argument and batch handling: the same on either OCP version
def test_bad_inputs_exit_2_with_one_line(tmp_path: Path) -> None:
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
    assert_bad_input(rbcad("check", good, "--tol", "-1"), "--tol must lie in (0, 0.001)")
    assert_bad_input(rbcad("build", "nope", "-o", tmp_path / "x.step"), "NAME must be a construction of 'rbcad list'")
    assert_bad_input(rbcad("build", "quadratic-arc", "--param", "sweep=4", "-o", tmp_path / "x.step"), "sweep must lie in")
    assert_bad_input(
        rbcad("build", "quadratic-arc", "--param", "zz=1", "-o", tmp_path / "x.step"), "--param must name a parameter of quadratic-arc"
    )
    assert_bad_input(rbcad("build", "quadratic-arc", "--param", "sweep=abc", "-o", tmp_path / "x.step"), "must be a float")
    assert_bad_input(rbcad("build", "quadratic-circle", "--radius", "-2", "-o", tmp_path / "x.step"), "--radius must be > 0")
    assert_bad_input(rbcad("build", "quadratic-circle", "--center", "1,2", "-o", tmp_path / "x.step"), "X,Y,Z")
    assert_bad_input(rbcad("build", "quadratic-arc", "--solid", "extrude", "-o", tmp_path / "x.step"), "needs a full circle")
    assert_bad_input(rbcad("build", "quadratic-circle", "-o", tmp_path / "missing" / "x.step"), "does not exist")
    (tmp_path / "file.txt").write_text("a file")
    assert_bad_input(rbcad("gallery", "--out", tmp_path / "file.txt"), "--out must be a folder (made if missing)")
    assert_bad_input(rbcad("plot", "quadratic-arc", "-o", tmp_path / "x.jpg"), ".png or .svg")
    assert_bad_input(rbcad("frobnicate"), "COMMAND must be one of list, build,")


@pytest.mark.second  # rbcad's own argument and batch handling: the same on either OCP version
@pytest.mark.parametrize("command", ["list", "build", "plot", "gallery", "check", "selfcheck"])
def test_every_subcommand_has_help(command: str) -> None:
    out = run_fresh(command, "--help")
    assert out.returncode == 0 and "usage: rbcad" in out.stdout


# ------------------------------------------------------------ hostile files (issue: check survives them)
def _hostile(tmp_path: Path, kind: str) -> Path:
    """A copy of the CAx-IF sample with one number pushed to an extreme."""
    import re

    text = (SAMPLES / "as1-oc-214.stp").read_text()
    if kind.startswith("weight"):
        match = known(re.search(r"RATIONAL_B_SPLINE_CURVE\s*\(\s*\(([^)]*)\)", text))
        weights = match.group(1).split(",")
        weights[1] = {"weight-1e300": "1.E300", "weight-1e8": "1.E8", "weight-0": "0."}[kind]
        text = text[: match.start(1)] + ",".join(weights) + text[match.end(1) :]
    else:
        match = known(re.search(r"CARTESIAN_POINT\s*\(\s*'[^']*'\s*,\s*\(\s*([-+0-9.E]+)", text))
        text = text[: match.start(1)] + "1.E400" + text[match.end(1) :]
    path = tmp_path / f"{kind}.stp"
    path.write_text(text)
    return path


def test_extreme_weights_are_never_exact_and_memory_stays_bounded(tmp_path: Path) -> None:
    """A weight of 1e300 used to give 'exact' (every sample on one pole); 1e8 made the child grow to 24 GB (a full
    N x N SVD).  Now: not exact, and the whole check fits in 1 GiB of address space."""
    for kind in ("weight-1e300", "weight-1e8"):
        out = rbcad("check", "--json", "--strict", "--memory", "1024", _hostile(tmp_path, kind))
        assert out.returncode == 1, out.stderr  # --strict: a curve not exact
        summary = json.loads(out.stdout)["files"][0]["summary"]
        assert summary["exact"] == 27 and summary["near"] + summary["not_circle"] == 1


def test_nothing_is_dropped_silently(tmp_path: Path) -> None:
    """A weight of 0 makes OpenCascade's reader drop two edges (the curve's and its face's other one); a coordinate
    of 1e400 makes 56 curves unreadable: each is counted, named by #id and explained (text and JSON), and --strict fails."""
    import re

    from rbcad.occ.steptext import edge_rational_curves, entities

    reports = {}
    for kind, count in (("weight-0", 2), ("point-1e400", 56)):
        path = _hostile(tmp_path, kind)
        data = json.loads(rbcad("check", "--json", path).stdout)["files"][0]
        assert data["summary"]["unreadable"] == count == len(data["unreadable"])
        assert all(problem["reason"] for problem in data["unreadable"])
        # each one named by the #id of its EDGE_CURVE and of its curve, as the file has them
        table = entities(path.read_text())
        edges = edge_rational_curves(table)
        for problem in data["unreadable"]:
            if problem["kind"] == "face":
                assert table[problem["id"]].startswith("ADVANCED_FACE") and problem["curve"] is None
            else:
                assert edges[problem["curve"]] == problem["id"]
        text = rbcad("check", "--strict", path)
        assert text.returncode == 1 and "could not read or classify" in text.stdout  # --strict: an entity unreadable
        assert f"#{data['unreadable'][0]['id']} (curve #{data['unreadable'][0]['curve']})" in text.stdout
        reports[kind] = data
    # the weight 0 is in the file's first rational curve: that is the one named
    first = next(i for i, body in table.items() if "RATIONAL_B_SPLINE_CURVE" in body and i in edges)
    weight_0 = reports["weight-0"]
    assert first == weight_0["unreadable"][0]["curve"] and weight_0["summary"]["exact"] == 26
    assert all(re.search(r"dropped this edge", p["reason"]) for p in weight_0["unreadable"])
    ok = json.loads(rbcad("check", "--json", SAMPLES / "as1-oc-214.stp").stdout)["files"][0]
    assert ok["summary"]["unreadable"] == 0 and ok["unreadable"] == []
    assert sorted(c["curve"] for c in ok["curves"]) == sorted(
        edge_rational_curves(ok_table := entities((SAMPLES / "as1-oc-214.stp").read_text()))
    )
    assert all(ok_table[s["id"]].startswith("ADVANCED_FACE") for s in ok["surfaces"])


def test_entity_ids_follow_the_file_order_not_the_numbers(tmp_path: Path) -> None:
    """The ids come from the record's position in the file (OCP's ``Interface_InterfaceModel.Number`` answers 0):
    renumbered and shuffled records still give each curve its own #id."""
    import random
    import re

    from rbcad.occ.steptext import edge_rational_curves, entities

    text = (SAMPLES / "as1-oc-214.stp").read_text()
    head, rest = text.split("DATA;", 1)
    data, tail = rest.split("ENDSEC;", 1)
    records = re.findall(r"#\d+\s*=.*?;\s*(?=#\d+\s*=|$)", data, re.S)
    random.Random(1).shuffle(records)
    records = [re.sub(r"#(\d+)", lambda m: f"#{int(m.group(1)) * 10 + 7}", r) for r in records]
    path = tmp_path / "shuffled.stp"
    path.write_text(head + "DATA;\n" + "".join(records) + "ENDSEC;" + tail)
    report = json.loads(rbcad("check", "--json", path).stdout)["files"][0]
    assert report["summary"]["exact"] == 28 and report["summary"]["unreadable"] == 0
    edges = edge_rational_curves(entities(path.read_text()))
    assert sorted(c["curve"] for c in report["curves"]) == sorted(edges)
    assert all(edges[c["curve"]] == c["id"] for c in report["curves"])


@pytest.mark.second  # rbcad's own argument and batch handling: the same on either OCP version
def test_check_limits_are_one_line_errors() -> None:
    sample = SAMPLES / "as1-oc-214.stp"
    assert_bad_input(rbcad("check", "--timeout", "0.05", sample), "took longer than --timeout 0.05 s")
    assert_bad_input(rbcad("check", "--timeout", "-1", sample), "--timeout must be > 0")
    assert_bad_input(rbcad("check", "--memory", "10", sample), "--memory must lie in [1024, 1048576]")


def test_part21_comments_first_and_keywords_in_any_case_are_accepted(tmp_path: Path) -> None:
    """Part 21 treats comments as white space and keywords case-insensitively; OpenCascade reads such files."""
    text = (SAMPLES / "as1-oc-214.stp").read_text()
    path = tmp_path / "commented.stp"
    path.write_text("/* written by a tool that comments first */\n" + text.replace("END-ISO-10303-21;", "End-ISO-10303-21;"))
    out = rbcad("check", "--json", path)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["files"][0]["summary"]["exact"] == 28


@pytest.mark.second  # rbcad's own argument and batch handling: the same on either OCP version
def test_tolerance_has_a_range(tmp_path: Path) -> None:
    from rbcad import RationalBezier
    from rbcad.occ.curves import to_topods_edge
    from rbcad.occ.step import export_step

    good = export_step(to_topods_edge(RationalBezier([[0, 0], [1, 1], [2, 0]], [1, 0.5, 1])), tmp_path / "g.step")
    assert_bad_input(rbcad("check", good, "--tol", "1e10"), "--tol must lie in (0, 0.001)")


# ------------------------------------------------------------ batches: folders, --jobs, JSON lines, summary
def _batch_folder(tmp_path: Path) -> Path:
    """A folder of models as QA meets them: two good files (one in a sub-folder, one .STP), one truncated, one that hangs."""
    folder = tmp_path / "models"
    (folder / "sub").mkdir(parents=True)
    assert rbcad("build", "quadratic-circle", "-o", folder / "a.step").returncode == 0
    assert rbcad("build", "circle", "--param", "degree=5", "-o", folder / "sub" / "B.STP").returncode == 0
    good = (folder / "a.step").read_bytes()
    (folder / "cut.step").write_bytes(good[: len(good) // 2])
    (folder / "notes.txt").write_text("not a model")
    return folder


@pytest.mark.second  # rbcad's own argument and batch handling: the same on either OCP version
def test_batch_over_a_folder_goes_on_past_a_bad_file(tmp_path: Path) -> None:
    folder = _batch_folder(tmp_path)
    out = rbcad("check", folder, "--jobs", "2")
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert out.stderr.strip().splitlines()[-1].startswith("rbcad: error: 1 of 3 files could not be checked")
    rows = {line.split()[0]: line for line in out.stdout.splitlines() if line.startswith(str(folder))}
    assert set(rows) == {str(folder / "a.step"), str(folder / "cut.step"), str(folder / "sub" / "B.STP")}  # notes.txt is not STEP
    assert rows[str(folder / "a.step")].split()[1] == "1" and rows[str(folder / "a.step")].endswith("ok")
    assert "error: truncated" in rows[str(folder / "cut.step")]
    assert "3 files in" in out.stdout and "2 ok" in out.stdout and "1 could not be checked" in out.stdout


@pytest.mark.second  # rbcad's own argument and batch handling: the same on either OCP version
def test_batch_json_lines_and_document_name_every_file(tmp_path: Path) -> None:
    folder = _batch_folder(tmp_path)
    lines = rbcad("check", folder, "--jsonl", "--jobs", "2")
    assert lines.returncode == 2
    entries = [json.loads(line) for line in lines.stdout.splitlines()]
    assert len(entries) == 3 and sorted(e["file"] for e in entries) == sorted(
        str(p) for p in folder.rglob("*") if p.suffix.lower() in (".step", ".stp")
    )
    errors = [e for e in entries if "error" in e]
    assert len(errors) == 1 and "truncated" in errors[0]["error"]
    good = [e for e in entries if "error" not in e]
    assert all(e["summary"]["exact"] == 1 and e["resources"]["peak_memory_mb"] > 0 and e["resources"]["seconds"] > 0 for e in good)
    document = json.loads(rbcad("check", folder, "--json").stdout)
    assert [f["file"] for f in document["files"]] == sorted(e["file"] for e in entries)  # sorted, whatever the order of completion


def test_a_hanging_file_costs_the_batch_only_its_timeout(tmp_path: Path) -> None:
    """One control point of a rational curve written 5.E999 makes OpenCascade's reader hang (more than 11 minutes
    measured): in a batch, that file is an error after --timeout and the others are checked.  Should a future OCP
    stop hanging on it, this test says so."""
    import re

    folder = tmp_path / "models"
    folder.mkdir()
    text = (SAMPLES / "as1-oc-214.stp").read_text()
    (folder / "good.stp").write_text(text)
    curve = known(re.search(r"B_SPLINE_CURVE\(\s*\d+\s*,\s*\(\s*#(\d+)", text))
    pole = known(re.search(rf"#{curve.group(1)}\s*=\s*CARTESIAN_POINT\s*\(\s*'[^']*'\s*,\s*\(\s*([-+0-9.E]+)", text))
    (folder / "hang.stp").write_text(text[: pole.start(1)] + "5.E999" + text[pole.end(1) :])
    out = rbcad("check", folder, "--jsonl", "--timeout", "20", "--jobs", "2")
    entries = {Path(e["file"]).name: e for e in map(json.loads, out.stdout.splitlines())}
    assert entries["good.stp"]["summary"]["exact"] == 28
    assert "took longer than --timeout 20 s" in entries["hang.stp"]["error"]
    assert out.returncode == 2 and "1 of 2 files could not be checked" in out.stderr


@pytest.mark.second  # rbcad's own argument and batch handling: the same on either OCP version
def test_batch_arguments_are_checked_up_front(tmp_path: Path) -> None:
    (tmp_path / "empty").mkdir()
    assert_bad_input(rbcad("check", tmp_path / "empty"), "a folder with no STEP files")
    assert_bad_input(rbcad("check", tmp_path / "nope"), "no such file or folder")
    sample = tmp_path / "a.step"
    assert rbcad("build", "quadratic-circle", "-o", sample).returncode == 0
    assert_bad_input(rbcad("check", sample, "--jobs", "0"), "--jobs must lie in [1, 64]")
    assert_bad_input(rbcad("check", sample, "--jobs", "two"), "--jobs must be an integer, got 'two'")


@pytest.mark.second  # rbcad's own argument and batch handling: the same on either OCP version
def test_check_batch_under_concurrent_futures(tmp_path: Path) -> None:
    """examples/check_batch.py: the per-file function under an engine of one's own."""
    folder = _batch_folder(tmp_path)
    example = Path(__file__).resolve().parent.parent / "examples" / "check_batch.py"
    out = subprocess.run([sys.executable, str(example), str(folder), "--jobs", "2"], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    entries = [json.loads(line) for line in out.stdout.splitlines()]
    assert len(entries) == 3 and sum(1 for e in entries if e["exact"] == 1) == 2 and sum(1 for e in entries if e["error"]) == 1


def test_a_child_killed_mid_read_is_one_line_naming_the_signal(tmp_path: Path) -> None:
    """A child that dies (here: kill -9 while OpenCascade's reader hangs) is that file's one-line error, not a hang."""
    import re
    import threading

    psutil = pytest.importorskip("psutil")
    from rbcad.cli.check import check_file
    from rbcad.errors import StepError

    text = (SAMPLES / "as1-oc-214.stp").read_text()
    curve = known(re.search(r"B_SPLINE_CURVE\(\s*\d+\s*,\s*\(\s*#(\d+)", text))
    pole = known(re.search(rf"#{curve.group(1)}\s*=\s*CARTESIAN_POINT\s*\(\s*'[^']*'\s*,\s*\(\s*([-+0-9.E]+)", text))
    hang = tmp_path / "hang.stp"
    hang.write_text(text[: pole.start(1)] + "5.E999" + text[pole.end(1) :])
    before = {p.pid for p in psutil.Process().children(recursive=True)}
    errors: list[BaseException] = []

    def check() -> None:
        with pytest.raises(StepError) as caught:
            check_file(hang, timeout=120)
        errors.append(caught.value)

    worker = threading.Thread(target=check)
    worker.start()
    deadline = time.time() + 60
    victim = None
    while victim is None and time.time() < deadline:
        time.sleep(0.5)
        servers = [p for p in psutil.Process().children() if "forkserver" in " ".join(p.cmdline())]
        fresh = [c for server in servers for c in server.children() if c.pid not in before]  # the file's child: forked by the server
        victim = fresh[0] if fresh else None
    assert victim is not None, "no child appeared"
    time.sleep(1.0)  # inside the reader by now
    victim.kill()
    worker.join(60)
    assert not worker.is_alive() and errors
    message = str(errors[0])
    assert message.startswith(f"{hang}: it could not be read or checked (signal 9") and "\n" not in message


def test_a_thousand_arc_spline_builds_and_checks_within_bounds(tmp_path: Path) -> None:
    """rbcad's own `quadratic-circle --param pieces=1000` output (302 KB) needed 30 GB to check and 350 s to build:
    now both finish in seconds (no time is asserted: benchmarks/RESULTS.md §8 has the numbers; a build as slow as
    it was would only end in the helper's 600 s timeout) and the check fits in the smallest --memory."""
    path = tmp_path / "q1000.step"
    built = rbcad("build", "quadratic-circle", "--param", "pieces=1000", "-o", path)
    assert built.returncode == 0, built.stderr
    out = rbcad("check", "--json", "--memory", "1024", path)
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)["files"][0]
    assert report["summary"]["exact"] == 1 and report["summary"]["unreadable"] == 0
    assert report["curves"][0]["poles"] >= 2000 and report["resources"]["peak_memory_mb"] < 1024


def test_check_names_an_ellipse_with_its_semi_axes(tmp_path: Path) -> None:
    """The quarter ellipse x^2/4 + y^2 = 1 is not a circle, and `check` says which conic it is (docs/check.md §3)."""
    from rbcad import RationalBezier
    from rbcad.occ.curves import to_topods_edge
    from rbcad.occ.step import export_step

    ellipse = RationalBezier([[2, 0], [2, 1], [0, 1]], [1, 2**-0.5, 1]).place((1, 2, 3), (0, 1, 1), (1, 0, 0))
    export_step(to_topods_edge(ellipse), tmp_path / "e.step")
    out = rbcad("check", "--json", tmp_path / "e.step")
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)["files"][0]
    assert report["summary"]["not_circle"] == 1 and report["summary"]["conics"] == {"ellipse": 1, "parabola": 0, "hyperbola": 0}
    conic = report["curves"][0]["conic"]
    assert conic["kind"] == "ellipse" and conic["reason"] is None
    assert abs(conic["semi_axes"][0] - 2) <= 1e-9 and abs(conic["semi_axes"][1] - 1) <= 1e-9
    assert all(abs(a - b) <= 1e-9 for a, b in zip(conic["center"], (1, 2, 3)))
    assert abs(abs(conic["axes"][0][0]) - 1) <= 1e-9  # the major axis is the placed x axis
    text = rbcad("check", tmp_path / "e.step").stdout
    assert "1 ellipse" in text and "ellipse #" in text and "semi-axes 2, 1 mm at (1, 2, 3)" in text


def test_a_rational_curve_with_equal_weights_is_classified_not_lost(tmp_path: Path) -> None:
    """A RATIONAL_B_SPLINE_CURVE whose weights are all equal reaches OpenCascade as a polynomial B-spline (trap
    docs/opencascade.md §2); check still classifies it — here a quadratic spline on a circle's poles: not a circle."""
    import re

    from rbcad.occ.steptext import edge_rational_curves, entities

    source = tmp_path / "q.step"
    assert rbcad("build", "quadratic-circle", "--solid", "extrude", "-o", source).returncode == 0
    text = source.read_text()
    curve = min(edge_rational_curves(entities(text)))
    record = known(re.search(rf"#{curve}\s*=.*?RATIONAL_B_SPLINE_CURVE\s*\(\s*\(([^)]*)\)", text, re.S))
    count = len(record.group(1).split(","))
    path = tmp_path / "equal.step"
    path.write_text(text[: record.start(1)] + ",".join(["1."] * count) + text[record.end(1) :])
    report = json.loads(rbcad("check", "--json", path).stdout)["files"][0]
    original = json.loads(rbcad("check", "--json", source).stdout)["files"][0]
    assert report["unreadable"] == [] and sorted(c["curve"] for c in report["curves"]) == sorted(c["curve"] for c in original["curves"])
    assert {c["curve"]: c["status"] for c in report["curves"]}[curve] == "not_circle"
    assert report["summary"]["other_curves"] == original["summary"]["other_curves"]
