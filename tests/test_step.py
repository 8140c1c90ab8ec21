"""Full-precision STEP: round trips bit for bit, valid REAL literals, names, atomic writes, errors."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("OCP")

from rbcad import ShapeError, StepError, analysis, circles
from rbcad.circles import registry
from rbcad.occ.curves import curve_of_edge, from_geom, to_geom, to_topods_edge
from rbcad.occ.shapes import edges_of
from rbcad.occ.step import export_step, import_step, step_reals

CURVES = {name: c.build for name, c in registry.CONSTRUCTIONS.items()}
CURVES.update({f"circle({n})": (lambda n=n: circles.circle(n, radius=7.5)) for n in (2, 5, 8, 12)})


def geom_data(geom):
    n = geom.NbPoles()
    poles = np.array([[*geom.Pole(i).Coord(), geom.Weight(i)] for i in range(1, n + 1)])
    knots = [geom.Knot(i) for i in range(1, geom.NbKnots() + 1)]
    mults = [geom.Multiplicity(i) for i in range(1, geom.NbKnots() + 1)]
    return poles, knots, mults


def read_back(path):
    (edge,) = list(edges_of(import_step(path)[0].shape))
    geom, _, _ = curve_of_edge(edge)
    return geom


def ulps(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b) / np.spacing(np.maximum(np.abs(a), np.abs(b)) + 1e-300)))


@pytest.mark.parametrize("name", CURVES)
@pytest.mark.parametrize("schema", ["AP214", "AP242"])
def test_round_trip_keeps_poles_weights_knots_within_one_ulp(name, schema, tmp_path):
    curve = CURVES[name]().place((1.0, -2.0, 0.5), (0, 0, 1), (1, 1, 0))
    original = to_geom(curve)
    path = export_step(to_topods_edge(curve), tmp_path / "c.step", schema)
    geom = read_back(path)
    if geom.IsPeriodic() and not original.IsPeriodic():  # the reader re-periodises closed curves (pinned)
        original = original.Copy()
        original.SetPeriodic()
    a, b = geom_data(original), geom_data(geom)
    assert a[2] == b[2]
    assert ulps(a[0], b[0]) <= 1 and ulps(a[1], b[1]) <= 1
    # the re-read curve is still an exact circle: certificate and distance
    spline = from_geom(geom)
    centre = np.array([1.0, -2.0, 0.5])
    radius = 7.5 if name.startswith("circle(") else 1.0
    cert = analysis.certificate(spline, center=centre, radius=radius, normal=(0, 0, 1))
    assert cert.is_zero and cert.relative <= 1e-15
    assert analysis.radial_error(spline.to_float(), center=centre, radius=radius, samples=2001) <= 1e-14


def test_default_writer_loses_digits_and_ours_does_not(tmp_path):
    curve = circles.circle(6, radius=3)
    original = geom_data(to_geom(curve, periodic=True))
    ours = geom_data(read_back(export_step(to_topods_edge(curve, periodic=True), tmp_path / "a.step")))
    theirs = geom_data(read_back(export_step(to_topods_edge(curve, periodic=True), tmp_path / "b.step", full_precision=False)))
    assert ulps(original[0], ours[0]) == 0
    assert ulps(original[0], theirs[0]) > 50


def test_every_real_keeps_its_decimal_point_and_17_digits(tmp_path):
    path = export_step(to_topods_edge(circles.circle(7, radius=1 / 3)), tmp_path / "c.step", "AP242")
    text = path.read_text()
    assert text.startswith("ISO-10303-21;") and "AP242" in text.upper()
    reals = list(step_reals(path))
    assert len(reals) > 20
    assert all("." in r for r in reals)
    mantissas = [r.split("E")[0].lstrip("-+") for r in reals if "E" in r]
    assert mantissas and all(len(m.replace(".", "")) == 17 for m in mantissas)


def test_names_survive(tmp_path):
    shapes = {"rim": to_topods_edge(circles.circle(6, radius=5)), "hub": to_topods_edge(circles.circle(5, radius=1))}
    path = export_step(shapes, tmp_path / "named.step")
    assert sorted(s.name for s in import_step(path)) == ["hub", "rim"]
    path = export_step([to_topods_edge(circles.circle(6))], tmp_path / "unnamed.step")
    assert [s.name for s in import_step(path)] == ["shape-1"]


def test_writes_are_atomic_and_errors_are_clear(tmp_path):
    target = tmp_path / "keep.step"
    target.write_text("precious")
    with pytest.raises(ShapeError):
        export_step("not a shape", target)
    assert target.read_text() == "precious"  # a failed export leaves the user's file alone
    with pytest.raises(StepError, match="does not exist"):
        export_step(to_topods_edge(circles.circle(6)), tmp_path / "missing" / "x.step")
    with pytest.raises(ShapeError, match="schema must be one of"):
        export_step(to_topods_edge(circles.circle(6)), tmp_path / "x.step", "AP999")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.step"]  # no temporary left behind
    with pytest.raises(StepError, match="no such file"):
        import_step(tmp_path / "nope.step")
    (tmp_path / "empty.step").write_bytes(b"")
    with pytest.raises(StepError, match="empty"):
        import_step(tmp_path / "empty.step")
    (tmp_path / "text.step").write_text("hello")
    with pytest.raises(StepError, match="not a STEP file"):
        import_step(tmp_path / "text.step")
