"""rbcad's solids as exact trivariate NURBS (``rbcad.circles.volumes``, issue 14 item 1): on their surfaces to
rounding, positive Jacobians, and handed to splipy (``Volume``, ``.g2``) and G+Smo (``TensorNurbs3``), read back and
measured by them.

Tolerances: boundary points lie on the exact cylinder / sphere / torus to 16 ulps of the solid's size (rows are
rounded once, evaluation adds a few ulps); other libraries' evaluations of the same rows and knots agree to 32 ulps
of a size of 4 (measured: splipy and .g2 12.7, G+Smo 14.7 ulps of each solid's size; their own basis recurrences,
G+Smo's Euclidean points, splipy's 16-digit .g2).  splipy's ``Volume.volume()``
integrates with a Gauss rule per knot span that is exact for polynomials only: on the unrefined rational patch it is
off by up to 2.7e-5 (measured), after its own exact knot refinement (``refine(15)``) within 1e-14 of the closed form,
which only an exact geometry can reach (an approximate one stalls at its geometry error).
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rbcad.circles import volumes
from rbcad.errors import KnotVectorError, NonFiniteError, ParameterRangeError, ShapeError
from rbcad.kernel.volume import RationalBSplineVolume

EPS = float(np.finfo(float).eps)
G = np.linspace(0.0, 1.0, 7)
INSIDE = np.linspace(0.05, 0.95, 5)

# name -> (volume, closed-form volume, size)
CASES: dict[str, Any] = {
    "cylinder p2": (lambda: volumes.cylinder(2.0, 3.0, 2), 12 * math.pi, 3.0),
    "cylinder p6": (lambda: volumes.cylinder(2.0, 3.0, 6), 12 * math.pi, 3.0),
    "tube p5": (lambda: volumes.tube(1.0, 2.0, 3.0, 5), 9 * math.pi, 3.0),
    "torus p4": (lambda: volumes.torus(3.0, 1.0, 4), 6 * math.pi**2, 4.0),
    "torus p2": (lambda: volumes.torus(3.0, 1.0, 2), 6 * math.pi**2, 4.0),
    "ball p3": (lambda: volumes.ball(1.5, 3), 4.5 * math.pi, 1.5),
    "ball p8": (lambda: volumes.ball(1.5, 8), 4.5 * math.pi, 1.5),
}


def _boundary_error(name: str, points: np.ndarray) -> float:
    """The largest distance of the patch's outer side (u = 1) from its exact surface."""
    outer = points[-1]
    rho = np.hypot(outer[..., 0], outer[..., 1])
    if name.startswith("cylinder"):
        return float(np.max(np.abs(rho - 2.0)))
    if name.startswith("tube"):
        return float(max(np.max(np.abs(rho - 2.0)), np.max(np.abs(np.hypot(points[0][..., 0], points[0][..., 1]) - 1.0))))
    if name.startswith("torus"):
        return float(np.max(np.abs(np.hypot(rho - 3.0, outer[..., 2]) - 1.0)))
    return float(np.max(np.abs(np.linalg.norm(outer, axis=-1) - 1.5)))


@pytest.mark.parametrize("name", sorted(CASES))
def test_volume_patch_is_the_solid(name: str) -> None:
    make, _, size = CASES[name]
    volume = make()
    degree = int(name.split("p")[-1])
    assert volume.degrees == (degree, degree, degree) and np.all(volume.weights > 0)
    assert all(box == (0.0, 1.0) for box in volume.domain)
    assert _boundary_error(name, volume(G, G, G)) <= 16 * EPS * size
    # a positive Jacobian inside, by central differences (relative step 1e-6: the sign, not the value, is tested)
    h = 1e-6
    u = INSIDE
    du = (volume(u + h, u, u) - volume(u - h, u, u)) / (2 * h)
    dv = (volume(u, u + h, u) - volume(u, u - h, u)) / (2 * h)
    dw = (volume(u, u, u + h) - volume(u, u, u - h)) / (2 * h)
    jacobian = np.einsum("...i,...i->...", np.cross(du, dv), dw)
    assert np.all(jacobian > 0), name


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(CASES))
def test_splipy_measures_the_closed_form_volume(name: str) -> None:
    pytest.importorskip("splipy", reason="splipy is in the [iga] extra")
    from rbcad.interop.splipy import to_splipy

    make, exact, _ = CASES[name]
    theirs = to_splipy(make())
    assert type(theirs).__name__ == "Volume" and theirs.rational
    assert np.max(np.abs(theirs(G, G, G) - make()(G, G, G))) <= 32 * EPS * 4.0
    theirs.refine(15)
    assert abs(theirs.volume() / exact - 1) <= 1e-14


def test_volumes_read_back_from_g2_and_gismo_xml(tmp_path: Path) -> None:
    pytest.importorskip("splipy", reason="splipy is in the [iga] extra")
    pytest.importorskip("pygismo", reason="pygismo is in the [iga] extra")
    from rbcad.interop.gismo import gismo_xml, read_gismo, write_gismo
    from rbcad.interop.splipy import read_g2, write_g2

    solids = [CASES[name][0]() for name in sorted(CASES)]
    write_g2(solids, tmp_path / "solids.g2")
    write_gismo(solids, tmp_path / "solids.xml")
    assert re.search(r'<MultiPatch parDim="3"', gismo_xml(solids[0]))
    g2, gismo = read_g2(tmp_path / "solids.g2"), read_gismo(tmp_path / "solids.xml")
    assert len(g2) == len(gismo) == len(solids)
    uu, vv, ww = np.meshgrid(G, G, G, indexing="ij")
    grid = np.vstack([uu.ravel(), vv.ravel(), ww.ravel()])
    for k, solid in enumerate(solids):
        ours = solid(G, G, G)
        assert np.max(np.abs(g2[k](G, G, G) - ours)) <= 32 * EPS * 4.0
        assert gismo[k].parDim() == 3
        assert np.max(np.abs(gismo[k].eval(grid).T.reshape(ours.shape) - ours)) <= 32 * EPS * 4.0


@given(st.integers(1, 4), st.integers(1, 3), st.integers(1, 3), st.integers(0, 3), st.integers(0, 2**32 - 1))
def test_volume_evaluates_as_splipy_does(p: int, q: int, r: int, extra: int, seed: int) -> None:
    pytest.importorskip("splipy", reason="splipy is in the [iga] extra")
    from rbcad.interop.splipy import to_splipy

    rng = np.random.default_rng(seed)
    counts = (p + 1 + extra, q + 1, r + 2)
    knots = []
    for degree, count in zip((p, q, r), counts, strict=True):
        inner = np.sort(rng.choice(np.arange(1, 20), count - degree - 1, replace=False)) / 20.0
        knots.append(np.r_[np.zeros(degree + 1), inner, np.ones(degree + 1)])
    rows = np.empty((*counts, 4))
    rows[..., 3] = rng.uniform(0.2, 3.0, counts)
    rows[..., :3] = rng.uniform(-5.0, 5.0, (*counts, 3)) * rows[..., 3:]
    volume = RationalBSplineVolume((p, q, r), rows, *knots)
    ours = volume(G, G, G)
    assert np.max(np.abs(to_splipy(volume)(G, G, G) - ours)) <= 1e-12 * max(1.0, float(np.max(np.abs(ours))))


@pytest.mark.parametrize(
    ("call", "error", "fragment"),
    [
        (lambda: volumes.cylinder(2.0, 3.0, 1), ParameterRangeError, "degree must lie in [2, 12]"),
        (lambda: volumes.cylinder(2.0, -3.0), ParameterRangeError, "height must be > 0, got -3.0"),
        (lambda: volumes.tube(0.0, 2.0, 3.0), ParameterRangeError, "inner must be > 0, got 0.0"),
        (lambda: volumes.annulus(3.0, 2.0), ParameterRangeError, "inner must lie in [0, outer) = [0, 2.0), got 3.0"),
        (lambda: volumes.torus(1.0, 1.0), ParameterRangeError, "minor_radius must be < major_radius = 1.0, got 1.0"),
        (lambda: volumes.ball(float("nan")), NonFiniteError, "radius must be finite"),
        (lambda: RationalBSplineVolume((1, 1), np.ones((2, 2, 2, 4)), *[[0, 0, 1, 1]] * 3), ShapeError, "degrees must be a triple"),
        (lambda: RationalBSplineVolume((1, 1, 1), np.ones((2, 2, 2, 3)), *[[0, 0, 1, 1]] * 3), ShapeError, "shape (N, M, L, 4)"),
        (
            lambda: RationalBSplineVolume((1, 1, 1), np.ones((2, 2, 2, 4)), [0, 0, 1, 1], [0, 0, 1, 1], [0, 1, 1]),
            KnotVectorError,
            "knots_w must have 2 + 1 + 1 = 4 entries",
        ),
    ],
)
def test_bad_input_names_the_parameter(call: Any, error: type[Exception], fragment: str) -> None:
    with pytest.raises(error, match=re.escape(fragment)):
        call()


@pytest.mark.parametrize("name", sorted(CASES))
def test_gismo_seams_are_the_ones_gismo_computes(name: str, tmp_path: Path) -> None:
    """The interfaces and boundary rbcad writes for one volume (its seams: around the axis, and around the torus's
    tube) are line for line what G+Smo's ``computeTopology`` finds on the bare patch (pygismo)."""
    pygismo = pytest.importorskip("pygismo", reason="pygismo is in the [iga] extra")
    from rbcad.interop.gismo import gismo_xml, read_gismo

    xml = gismo_xml(CASES[name][0]())
    bare = re.sub(r"\n<boundary>.*?</boundary>", "", re.sub(r"\n<interfaces>.*?</interfaces>", "", xml, flags=re.S), flags=re.S)
    (tmp_path / "bare.xml").write_text(bare)
    patch = read_gismo(tmp_path / "bare.xml")
    assert patch.multipatch.computeTopology(1e-9, False, False)
    data = pygismo.io.gsFileData()
    data.add(patch.multipatch)
    data.save(str(tmp_path / "gismo"))
    theirs = (tmp_path / "gismo.xml").read_text()
    for tag in ("interfaces", "boundary"):
        ours_found, theirs_found = (re.search(rf"<{tag}>(.*?)</{tag}>", text, re.S) for text in (xml, theirs))
        assert (ours_found.group(1).split() if ours_found else []) == (theirs_found.group(1).split() if theirs_found else []), tag
    expected_seams = 2 if name.startswith("torus") else 1
    interfaces = re.search(r"<interfaces>(.*?)</interfaces>", xml, re.S)
    assert xml.count("\n") and interfaces is not None and len(interfaces.group(1).split()) == 10 * expected_seams


def test_seams_bad_input_names_the_parameter() -> None:
    from rbcad.kernel.multipatch import Interface, seams

    tube = volumes.tube(1.0, 2.0, 3.0, 2)
    with pytest.raises(ShapeError, match="tensor must be a RationalBSplineSurface or RationalBSplineVolume, got str"):
        seams("tube")  # type: ignore[arg-type]
    with pytest.raises(ParameterRangeError, match=re.escape("tolerance must lie in (0, 0.001) (relative), got -1.0")):
        seams(tube, tolerance=-1.0)
    with pytest.raises(ParameterRangeError, match="patch must be >= 0, got -1"):
        seams(tube, patch=-1)
    with pytest.raises(ShapeError, match="between sides of one direction only"):
        Interface(0, 1, 0, 3, True, 3).gismo()
