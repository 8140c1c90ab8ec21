"""The crash corpus: everyday chains of CadQuery and build123d operations on rbcad circles, each in a child process.

Every chain of :mod:`tests.chains` is built with the library's native circle and with rbcad's at degrees 2, 5 and 8
in every representation, in one child process per chain (forked from a server that imported the library once, :func:`tests.commands.run_module`): a signal death (OpenCascade's segfaults, docs/opencascade.md
§14) fails the test and names the case it died in.  Each rbcad case must give a valid part whose OpenCascade volume
(area, for a section) lies within the chain's bound of the native twin's, or fail with one of the errors pinned below;
the exact route (``...-exactly``: the operation on the native twins, the result back to exact NURBS) also has the
twin's face count at degrees 5 and 8.

The bounds are the measured deviations (both OCP versions) rounded up, so a regression fails; where they exceed
1e-10 OpenCascade approximates on B-spline input what it computes in closed form on native circles (the intersection
of a plane and a surface of extrusion in ``split`` and ``section``, the offset surfaces of ``shell``, fillets, lofts
and sweeps), which issue 23 item 3 is to close.  The representation's own floor comes on top
(:mod:`rbcad.occ.representation`): OpenCascade's 18-point rule over a lateral face is 3e-3 off for one edge of a
degree-2 circle, 3e-6 for the degree-5 "as-built" knots and 1e-10 for degree 5 "measurable".
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path
from typing import Any

import pytest

from tests import chains
from tests.commands import run_module

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parent.parent

#: The deviation of OpenCascade's volume from the native twin's allowed for each chain, relative (see the module).
BOUNDS = {
    # exact on both: the holes, booleans with boxes, 2-D offsets and twin prisms
    "cutBlind": 1e-10,
    "cut-holes": 1e-10,
    "cut-blind": 1e-10,
    "hole": 1e-10,
    "cboreHole": 1e-10,
    "cskHole": 1e-10,
    "counterbore": 1e-10,
    "cut-box": 1e-10,
    "union-box": 1e-10,
    "offset2D": 1e-10,
    "mirror": 1e-10,
    "revolve": 1e-10,
    # booleans of two rbcad cylinders, a plane through an rbcad prism (box-cut, split), the untapered draft prisms
    # (cutThruAll, cutBlind-last: BRepFeat_MakePrism, rbcad.occ.evolved): each crossing and section put exactly by
    # the adapters (rbcad.occ.crossings, docs/opencascade.md §42; measured <= 1.3e-14: a few hundred Gauss terms
    # of rounding), where OpenCascade alone was up to 2e-9 (crossings), 1e-6 (plane sections) and 1.1e-8 off
    "union": 1e-13,
    "intersect": 1e-13,
    "cut": 1e-13,
    "box-cut": 1e-13,
    "split": 1e-13,
    "cutThruAll": 1e-13,
    "cutBlind-last": 1e-13,
    # a tapered draft prism (BRepFill_Evolved approximates the draft's faces)
    "taper": 6e-6,
    # a face of a plane through a surface of extrusion, alone: OpenCascade's intersection curve approximated
    # (measured 6e-6 .. 2e-7), with no lateral face in the result to take the exact curve from
    "section": 2e-5,
    # surfaces OpenCascade builds by approximation
    "twistExtrude": 2e-8,
    "twist": 2e-8,
    "shell": 4e-5,
    "fillet": 3e-7,
    "chamfer": 1e-4,
    "fillet-tee": 2e-5,
    "loft-circle": 5e-6,
    "sweep-path": 1e-5,
    "sweep-profile": 5e-7,
    # a loft from a circle to a rectangle follows the circle's parametrization: not the native twin's surface
    "loft-rect": 0.3,
    # the exact route: the operation on the native twins (to_native), the result exact NURBS (to_nurbs); measured
    # <= 4e-15 at degrees 5 and 8 (a few hundred Gauss terms of rounding allowed), the twin's face count
    **dict.fromkeys(
        [f"{name}-exactly" for name in ("union", "cut", "box-cut", "split", "section", "shell", "fillet", "chamfer", "loft-circle")], 1e-13
    ),
}

#: Chains whose rbcad part, in one edge per circle ("measurable", "as-built") at degrees 5 and 8, has the native
#: twin's face count: now that their sections are exact curves (the draft prisms were three faces a hole).
TWIN_FACES = {"cutThruAll", "cutBlind-last", "box-cut", "split", "cut"}
#: ... and those with one face more: a lateral face the boolean cut at its seam stays two faces, which a closed
#: non-periodic curve has and a native circle does not (docs/opencascade.md §40).
SEAM_FACES = {"union", "intersect"}

#: Errors OpenCascade raises for a case (chain, degree, representations): measured, pinned.
PINNED_ERRORS = {
    # BRepOffset (shell) refuses the side of a prism over one edge of the degree-2 circle (a spline of four arcs)
    ("shell", 2, "measurable"): ("command not done", "offset Error"),
    ("shell", 2, "as-built"): ("command not done", "offset Error"),
}


def _floor(chain: str, case: dict[str, Any]) -> float:
    """How far OpenCascade measures the representation itself off (:mod:`rbcad.occ.representation`); a result of
    ``to_nurbs`` at degree 2 has arcs of two or four pieces whatever the input's representation (3.9e-4 measured)."""
    one_edge = case["representation"] != "per-span" or chain.endswith("-exactly")
    if case["degree"] == 2 and one_edge:
        return 1e-2
    if case["degree"] == 5 and case["representation"] == "as-built":
        return 1e-5
    if case["degree"] == 5 and one_edge:
        return 3e-10
    return 0.0


def _library_chains() -> list[tuple[str, str]]:
    """(library, chain) for each library installed here."""
    return [
        (library, chain)
        for library, (make_chains, _, _) in chains.LIBRARIES.items()
        if importlib.util.find_spec(library) is not None
        for chain in make_chains()
    ]


def _outcomes(library: str, chain: str) -> list[dict[str, Any]]:
    """The child's outcome lines; a signal death or error fails, naming the case it died in."""
    # forked from a server that imported the library once (a fresh interpreter's start is ~3 s of a chain's ~10)
    run = run_module("tests.chains", library, chain, preload=(library,), cwd=ROOT, timeout=900)
    lines = [json.loads(line) for line in run.stdout.splitlines() if line.startswith("{")]
    started = [line["start"] for line in lines if "start" in line]
    assert run.returncode == 0, f"{library} {chain} died ({run.returncode}) in {started[-1] if started else None}: {run.stderr[-1500:]}"
    return [line for line in lines if "case" in line]


def _check(chain: str, native: dict[str, Any], outcome: dict[str, Any]) -> str | None:
    """What is wrong with one rbcad case's outcome, or None."""
    case = outcome["case"]
    if "error" in outcome:
        pinned = PINNED_ERRORS.get((chain, case["degree"], case["representation"]), ())
        return None if any(fragment in outcome["error"] for fragment in pinned) else f"{case}: {outcome['error']}"
    if (chain, case["degree"], case["representation"]) in PINNED_ERRORS:
        return None
    if not outcome["valid"]:
        return f"{case}: not valid"
    one_edge = case["degree"] >= 5 and case["representation"] != "per-span"
    if one_edge and (chain.endswith("-exactly") or chain in TWIN_FACES) and outcome["faces"] != native["faces"]:
        return f"{case}: {outcome['faces']} faces, the native twin {native['faces']}"
    if one_edge and chain in SEAM_FACES and outcome["faces"] != native["faces"] + 1:
        return f"{case}: {outcome['faces']} faces, the native twin {native['faces']} and one cut at the seam"
    key = "volume" if "volume" in native else "area"
    deviation = abs(outcome[key] / native[key] - 1)
    bound = max(BOUNDS[chain], _floor(chain, case))
    return None if deviation <= bound else f"{case}: {key} {deviation:.1e} off the native twin's (bound {bound:.0e})"


@pytest.mark.parametrize(("library", "chain"), _library_chains())
def test_a_chain_on_rbcad_circles_gives_the_native_twins_part(library: str, chain: str) -> None:
    """No signal death; the native part valid; every rbcad case valid and within its bound, or a pinned error."""
    native, *cases = _outcomes(library, chain)
    assert native["case"] == {"circle": "native"} and native.get("valid"), native
    assert len(cases) == len(chains.cases()) - 1
    problems = [problem for outcome in cases if (problem := _check(chain, native, outcome))]
    assert not problems, "\n".join(problems)


def test_every_chain_has_a_bound() -> None:
    """Each chain of each library installed here has its bound, with its reason, in :data:`BOUNDS`."""
    assert {chain for _, chain in _library_chains()} <= set(BOUNDS)
