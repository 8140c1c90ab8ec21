"""A fuzz corpus kept in the tests: mutated STEP files through ``rbcad check`` as typed, mutated API inputs in process.

STEP mutations (deterministic: seeded, built from an rbcad-written model and the CAx-IF sample): numbers of
B-spline curves pushed to extremes (0, -1, 1e-300, 1e300, 1e400, 5e999), entities deleted, references broken,
entity names garbled, files truncated at every section (with the closing keyword put back, so that the
reader, not the guard, meets the damage).  Every file of the batch must end in a clear one-line error or a
report in which nothing is dropped silently (every rational edge curve of the file is classified or listed
as unreadable), the batch within its time bound and each child within its memory bound.

API mutations (hypothesis): curves with extreme, zero, negative and non-finite weights and coordinates,
noisy and broken knot vectors — each construction and each classification ends in a correct answer or an
:class:`~rbcad.errors.RbcadError`, never another exception.
"""

from __future__ import annotations

import json
import random
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rbcad import RationalBezier, RationalBSpline
from rbcad.analysis.recognize import classify_circle
from rbcad.errors import RbcadError
from tests.helpers import SAMPLES, examples

pytestmark = [pytest.mark.slow, pytest.mark.cli]

EXTREMES = ["0.", "-1.", "1.E-300", "1.E300", "1.E400", "5.E999", "1.E8", "-0."]
#: Wall-clock bound of one file in the fuzz batch (a reader that hangs is cut there: a clear error).
FILE_TIMEOUT = 30
#: Memory bound of one child (MiB): the default of ``rbcad check``.
FILE_MEMORY = 2048

_RECORD = re.compile(r"#(\d+)\s*=\s*(.*?);\s*(?=#\d+\s*=|ENDSEC)", re.S)


def _records(text: str) -> list[re.Match[str]]:
    return list(_RECORD.finditer(text, text.index("DATA;")))


def _curve_numbers(text: str) -> list[tuple[int, int]]:
    """Spans (start, end) of every REAL literal inside a B_SPLINE_CURVE record or a CARTESIAN_POINT record."""
    spans = []
    for record in _records(text):
        body = record.group(2)
        if "B_SPLINE_CURVE" in body or body.startswith("CARTESIAN_POINT"):
            for number in re.finditer(r"(?<![#\w.])[-+]?\d+\.\d*(?:E[-+]?\d+)?", body):
                spans.append((record.start(2) + number.start(), record.start(2) + number.end()))
    return spans


def mutations(text: str, name: str, rng: random.Random, count: int) -> dict[str, str]:
    """``count`` mutants of each kind of one STEP text, by name."""
    out: dict[str, str] = {}
    numbers = _curve_numbers(text)
    records = _records(text)
    for i in range(count):
        start, end = rng.choice(numbers)
        out[f"{name}-number{i}"] = text[:start] + rng.choice(EXTREMES) + text[end:]
        record = rng.choice(records)
        out[f"{name}-deleted{i}"] = text[: record.start()] + text[record.end() :]
        refs = [m for m in re.finditer(r"#\d+", text[text.index("DATA;") :])]
        ref = rng.choice(refs)
        offset = text.index("DATA;")
        out[f"{name}-dangling{i}"] = text[: offset + ref.start()] + "#99999999" + text[offset + ref.end() :]
        record = rng.choice(records)
        out[f"{name}-garbled{i}"] = text[: record.start(2)] + "NOT_AN_ENTITY" + text[record.start(2) :]
    data, endsec = text.index("DATA;"), text.rindex("ENDSEC;")
    for label, cut in (("header", text.index("HEADER;") + 7), ("data", data + 5), ("middle", (data + endsec) // 2), ("endsec", endsec)):
        out[f"{name}-truncated-{label}"] = text[:cut] + "\nEND-ISO-10303-21;\n"
    return out


def curve_mutations(text: str, name: str, rng: random.Random, count: int) -> dict[str, tuple[str, int]]:
    """Mutants that change one rational edge curve for sure — a weight or a pole coordinate pushed far from its value —
    with the ``#id`` of that curve: it must never stay 'exact'."""
    from rbcad.occ.steptext import edge_rational_curves, entities

    table = entities(text)
    curves = sorted(edge_rational_curves(table))
    records = {int(m.group(1)): m for m in _records(text)}
    out: dict[str, tuple[str, int]] = {}
    for i in range(count):
        curve = rng.choice(curves)
        record = records[curve]
        body = record.group(2)
        if i % 2 == 0:  # a weight
            group = re.search(r"RATIONAL_B_SPLINE_CURVE\s*\(\s*\(([^)]*)\)", body)
            assert group is not None  # every record chosen is a rational curve
            weights = list(re.finditer(r"[^,\s]+", group.group(1)))
            weight = rng.choice(weights)
            start = record.start(2) + group.start(1) + weight.start()
            value = rng.choice(["1.E300", "1.E8", "-1.", "0.", "1.E-300"])
            out[f"{name}-weight{i}"] = (text[:start] + value + text[start + len(weight.group()) :], curve)
        else:  # a coordinate of a pole
            pole_list = re.search(r"B_SPLINE_CURVE\s*\(\s*\d+\s*,\s*\(([^)]*)\)", body)
            assert pole_list is not None
            poles = [int(k) for k in re.findall(r"#(\d+)", pole_list.group(1))]
            pole = records[rng.choice(poles)]
            number = re.search(r"\(\s*([-+0-9.E]+)", pole.group(2))
            assert number is not None
            start = pole.start(2) + number.start(1)
            value = rng.choice(["1.E300", "1.E8", "-7.5"])
            out[f"{name}-pole{i}"] = (text[:start] + value + text[start + len(number.group(1)) :], curve)
    return out


def _rational_edges(path: Path) -> int:
    from rbcad.occ.steptext import edge_rational_curves

    return len(edge_rational_curves(path.read_text(errors="replace")))


#: The checked batch: its files, the finished command, its JSON lines, its seconds, the #id each mutation changed.
FuzzBatch = tuple[list[Path], subprocess.CompletedProcess[str], list[dict[str, Any]], float, dict[str, int]]


@pytest.fixture(scope="module")
def fuzz_batch(tmp_path_factory: pytest.TempPathFactory) -> FuzzBatch:
    """The mutated corpus, checked once as one batch: ``rbcad check FOLDER --jsonl --jobs 2``."""
    pytest.importorskip("OCP")
    folder = tmp_path_factory.mktemp("fuzz")
    model = folder / "model.source"
    run = [sys.executable, "-m", "rbcad.cli"]
    built = subprocess.run(
        [*run, "build", "quadratic-circle", "--solid", "extrude", "-o", str(model.with_suffix(".step"))], capture_output=True
    )
    assert built.returncode == 0, built.stderr
    sources = {"rbcad": model.with_suffix(".step").read_text()}
    model.with_suffix(".step").rename(model)  # the source is not part of the batch
    sources["cax-if"] = (SAMPLES / "as1-oc-214.stp").read_text()
    rng = random.Random(20261216)
    changed: dict[str, int] = {}  # file stem -> #id of the rational curve its mutation changed for sure
    for name, text in sources.items():
        for label, mutant in mutations(text, name, rng, count=5 if name == "rbcad" else 2).items():
            (folder / f"{label}.step").write_text(mutant)
        for label, (mutant, curve) in curve_mutations(text, name, rng, count=6 if name == "rbcad" else 4).items():
            (folder / f"{label}.step").write_text(mutant)
            changed[label] = curve
    start = time.perf_counter()
    out = subprocess.run(
        [*run, "check", str(folder), "--jsonl", "--jobs", "2", "--timeout", str(FILE_TIMEOUT), "--memory", str(FILE_MEMORY)],
        capture_output=True,
        text=True,
        timeout=3600,
    )
    seconds = time.perf_counter() - start
    files = sorted(folder.glob("*.step"))
    return files, out, [json.loads(line) for line in out.stdout.splitlines()], seconds, changed


def test_fuzz_batch_ends_every_file_in_an_error_or_an_answer(fuzz_batch: FuzzBatch) -> None:
    files, out, entries, seconds, _ = fuzz_batch
    assert out.returncode in (0, 2) and "Traceback" not in out.stderr + out.stdout
    assert sorted(e["file"] for e in entries) == [str(f) for f in files]  # one entry per file, none lost
    # time bound: every file within its timeout, two at a time
    assert seconds < (len(files) / 2 + 1) * (FILE_TIMEOUT + 10)
    for entry in entries:
        if "error" in entry:
            assert entry["error"].startswith(entry["file"] + ": ") and "\n" not in entry["error"]
            continue
        s = entry["summary"]
        assert entry["resources"]["peak_memory_mb"] < FILE_MEMORY
        # nothing dropped silently: every rational edge curve of the file is classified or listed as unreadable
        classified = s["exact"] + s["near"] + s["not_circle"]
        listed = sum(1 for u in entry["unreadable"] if u["kind"] == "rational curve")
        assert classified + listed >= _rational_edges(Path(entry["file"])), entry["file"]
        assert s["unreadable"] == len(entry["unreadable"]) and all(u["reason"] for u in entry["unreadable"])


def test_fuzz_batch_finds_what_the_mutations_did(fuzz_batch: FuzzBatch) -> None:
    """Correct answers, not just survival: a curve whose weight or pole was pushed far away is never 'exact'
    (it is near, not a circle, unreadable or dropped — and then listed by its #id); a file cut before its
    DATA has nothing to classify."""
    _, _, entries, _, changed = fuzz_batch
    by_name = {Path(e["file"]).stem: e for e in entries}
    assert len(changed) == 10
    for name, curve in changed.items():
        entry = by_name[name]
        if "error" in entry:
            continue
        verdicts = [c["status"] for c in entry["curves"] if c["curve"] == curve]
        listed = [u for u in entry["unreadable"] if u["curve"] == curve]
        assert "exact" not in verdicts and (verdicts or listed), (name, curve, verdicts, listed)
    for name in ("rbcad-truncated-header", "rbcad-truncated-data"):
        entry = by_name[name]
        assert "error" in entry or entry["summary"]["exact"] + entry["summary"]["near"] + entry["summary"]["not_circle"] == 0


# ------------------------------------------------------------ mutated API inputs
_extreme = st.sampled_from([0.0, -1.0, 1e-300, 1e300, -1e300, 1e-8, 1e8, float("nan"), float("inf"), 1.0, 0.5, 2.0])


@settings(max_examples=examples(200))
@given(
    degree=st.integers(1, 6),
    data=st.data(),
)
def test_mutated_bezier_inputs_give_an_answer_or_an_rbcad_error(degree: int, data: st.DataObject) -> None:
    points = np.array(data.draw(st.lists(st.lists(_extreme, min_size=3, max_size=3), min_size=degree + 1, max_size=degree + 1)))
    weights = np.array(data.draw(st.lists(_extreme, min_size=degree + 1, max_size=degree + 1)))
    try:
        curve = RationalBezier(points, weights)
    except RbcadError:
        return
    try:
        fit = classify_circle(curve)
    except RbcadError:
        return
    assert fit.status in ("exact", "near", "not_circle")
    if fit.status == "exact":  # then it really is: every sample on the fitted circle
        assert fit.center is not None and fit.normal is not None and fit.radius is not None  # set when exact
        t = np.linspace(0, 1, 257)
        p = np.asarray(curve(t), dtype=float)
        assert np.all(np.isfinite(p))
        distance = np.abs(np.linalg.norm(np.cross(p - fit.center, fit.normal), axis=1) - fit.radius)
        assert np.max(distance) <= 1e-6 * fit.radius


@settings(max_examples=examples(200))
@given(degree=st.integers(1, 5), extra=st.integers(0, 4), data=st.data())
def test_mutated_knot_vectors_give_an_answer_or_an_rbcad_error(degree: int, extra: int, data: st.DataObject) -> None:
    n = degree + 1 + extra
    rows = np.column_stack([np.cos(np.arange(n)), np.sin(np.arange(n)), np.ones(n)])
    knots = sorted(data.draw(st.lists(st.floats(0, 1), min_size=n + degree + 1, max_size=n + degree + 1)))
    kind = data.draw(st.sampled_from(["sorted", "swap", "nan", "short", "noise"]))
    if kind == "swap" and len(knots) > 2:
        knots[1], knots[-2] = knots[-2], knots[1]
    elif kind == "nan":
        knots[len(knots) // 2] = float("nan")
    elif kind == "short":
        knots = knots[:-1]
    elif kind == "noise":
        knots = [k + 1e-15 * (-1) ** i for i, k in enumerate(knots)]
    try:
        curve = RationalBSpline(degree, rows, knots)
        lo, hi = (float(v) for v in curve.domain)
        points = curve(np.linspace(lo, hi, 33))
        pieces = curve.beziers()
    except RbcadError:
        return
    assert np.all(np.isfinite(points)) and len(pieces) >= 1
