#!/usr/bin/env python
"""Circle benchmarks beside the peers: exactness, parametrization (Pareto), STEP precision.

Prints Markdown sections (used by scripts/bench for benchmarks/RESULTS.md):

1. **Exactness** — max radial error (10^5 samples + refinement) of every rbcad
   construction and every peer circle, evaluated by its own library and by
   rbcad's evaluator from the same poles, weights and knots.
2. **Parametrization** — for full circles and 90/180/240/270-degree arcs:
   degree, poles, spans, parametric continuity at the knots and the seam,
   weight range, speed ratio max|C'|/min|C'|, rbcad and peers side by side.
6. **STEP precision** — round-trip error of poles/weights/knots (in ulps)
   with OpenCascade's default writer and with rbcad's.

Peers: OpenCascade (GeomConvert for each Convert_ParameterisationType),
splipy (curve_factory.circle p2C0, p4C1, circle_segment), geomdl-shapes
(full_circle, full_circle2), rhino3dm (NurbsCurve.CreateFromCircle / Arc).
A peer that is not installed is reported as missing.
"""

from __future__ import annotations

import contextlib
import math
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from rbcad import RationalBSpline, RbcadError, analysis, circles
from rbcad.circles import registry

SAMPLES = 100_001


def radial(points: np.ndarray, radius: float = 1.0) -> float:
    return float(np.max(np.abs(np.linalg.norm(points[:, :2], axis=1) - radius)) / radius)


def own_error(evaluate: Callable[[np.ndarray], np.ndarray], lo: float, hi: float) -> float:
    return radial(np.asarray(evaluate(np.linspace(lo, hi, 20001))))


# ---------------------------------------------------------------- peers
def occ_curves() -> list[tuple[str, Any, Any]]:
    """(name, rbcad spline, own evaluator) for every Convert type; full circles then arcs."""
    try:
        from OCP.Convert import Convert_ParameterisationType as P
        from OCP.Geom import Geom_Circle, Geom_TrimmedCurve
        from OCP.GeomConvert import GeomConvert
        from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt
    except ImportError:
        return []
    from rbcad.occ.curves import from_geom

    out = []
    base = Geom_Circle(gp_Ax2(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), 1.0)
    for name in [
        "TgtThetaOver2",
        "TgtThetaOver2_1",
        "TgtThetaOver2_2",
        "TgtThetaOver2_3",
        "TgtThetaOver2_4",
        "QuasiAngular",
        "RationalC1",
        "Polynomial",
    ]:
        kind = getattr(P, f"Convert_{name}")
        for sweep in (None, 90, 180, 240, 270):
            try:
                curve = base if sweep is None else Geom_TrimmedCurve(base, 0.0, math.radians(sweep))
                geom = GeomConvert.CurveToBSplineCurve_s(curve, kind)
            except Exception:
                continue
            spline = from_geom(geom)

            def own(t: np.ndarray, g: Any = geom) -> np.ndarray:
                return np.array([g.Value(float(x)).Coord() for x in t])

            out.append((f"OCC {name}", sweep, spline, own))
    return out


def splipy_curves() -> list[tuple[str, Any, Any, Any]]:
    try:
        from splipy import curve_factory as cf
    except ImportError:
        return []
    out = []
    for label, curve, sweep in [
        ("splipy circle p2C0", cf.circle(type="p2C0"), None),
        ("splipy circle p4C1", cf.circle(type="p4C1"), None),
    ] + [("splipy circle_segment", cf.circle_segment(math.radians(s)), s) for s in (90, 180, 240, 270)]:
        basis = curve.bases[0]
        rows = np.asarray(curve.controlpoints, dtype=float)
        knots = np.asarray(basis.knots, dtype=float)
        p = basis.order - 1
        if basis.periodic >= 0:
            rows = np.vstack([rows, rows[: basis.periodic + 1]])
        try:
            spline = RationalBSpline(p, rows, knots)
        except Exception:
            spline = None

        def own(t: np.ndarray, c: Any = curve) -> np.ndarray:
            return np.asarray(c(t))

        out.append((label, sweep, spline, own))
    return out


def geomdl_curves() -> list[tuple[str, Any, Any, Any]]:
    try:
        from geomdl.shapes import curve2d
    except ImportError:
        return []
    out = []
    for name in ("full_circle", "full_circle2"):
        curve = getattr(curve2d, name)(radius=1)
        rows = np.array(curve.ctrlptsw, dtype=float)
        spline = RationalBSpline(curve.degree, rows, curve.knotvector)

        def own(t: np.ndarray, c: Any = curve) -> np.ndarray:
            return np.array(c.evaluate_list(list(map(float, t))))

        out.append((f"geomdl-shapes {name}", None, spline, own))
    return out


def rhino_curves() -> list[tuple[str, Any, Any, Any]]:
    try:
        import rhino3dm as r
    except ImportError:
        return []
    out = []
    for sweep in (None, 90, 180, 240, 270):
        circle = r.Circle(1.0)
        curve = r.NurbsCurve.CreateFromCircle(circle) if sweep is None else r.Arc(circle, math.radians(sweep)).ToNurbsCurve()
        rows = np.array([[p.X, p.Y, p.Z, p.W] for p in curve.Points])
        knots = list(curve.Knots)
        knots = [knots[0]] + knots + [knots[-1]]
        spline = RationalBSpline(curve.Degree, rows, knots)

        def own(t: np.ndarray, c: Any = curve) -> np.ndarray:
            return np.array([[q.X, q.Y, q.Z] for q in (c.PointAt(float(x)) for x in t)])

        out.append(("rhino3dm " + ("CreateFromCircle" if sweep is None else "Arc.ToNurbsCurve"), sweep, spline, own))
    return out


def rbcad_curves() -> list[tuple[str, Any, Any, Any]]:
    """rbcad's full circles (named constructions and every degree) and arcs, single span and k-span splines."""
    out = []
    for name, construction in registry.CONSTRUCTIONS.items():
        if construction.kind == "circle" and name != "circle":
            out.append((f"rbcad {name}", None, construction.build(), None))
    for n in range(2, 13):
        out.append((f"rbcad circle({n})", None, circles.circle(n), None))
    for sweep in (None, 90, 180, 240, 270):
        total = 360 if sweep is None else sweep
        if sweep is not None:
            for n in range(2, 13):
                with contextlib.suppress(RbcadError):  # degree 2 and 3 have sweep limits
                    out.append((f"rbcad arc({sweep}, {n})", sweep, circles.arc(math.radians(sweep), n), None))
        for k in (2, 3, 4):
            for n in range(2, 7):
                piece = total / k
                try:
                    arcs = [
                        circles.arc(math.radians(piece), n).rotate(math.radians(piece * (i + 0.5) - (0 if sweep is None else total / 2)))
                        for i in range(k)
                    ]
                except Exception:
                    continue
                out.append((f"rbcad {k} x arc({piece:g}, {n})", sweep, RationalBSpline.from_beziers(arcs), None))
    return out


def describe(spline: Any) -> dict[str, Any]:
    s = spline if isinstance(spline, RationalBSpline) else RationalBSpline.from_beziers([spline])
    joints = s.continuity()
    interior = [j.parametric for j in joints if not j.seam]
    seam = [j.parametric for j in joints if j.seam]
    lo, hi = analysis.weight_range(s)
    return {
        "degree": s.degree,
        "poles": s.periodic_data()[0].shape[0] if s.is_periodic else s.homogeneous.shape[0],
        "spans": len(s.bezier_intervals()),
        "knots": f"C{min(interior)}" if interior else "-",
        "seam": f"C{seam[0]}" if seam else "-",
        "weights": f"{lo + 0.0:.4g} .. {hi + 0.0:.4g}",
        "speed": analysis.speed_ratio(s.to_float(), samples=20001),
    }


def exactness_table(rows: list[tuple[str, Any, Any, Any]]) -> list[str]:
    lines = [
        "## 1. Exactness",
        "",
        "Max radial error |(|C| - 1)| on 10^5 refined samples (rbcad's evaluator) and on 20001 samples (the library's own evaluator).",
        "",
        "| curve | sweep | rbcad evaluator | own evaluator |",
        "|---|---|---|---|",
    ]
    for name, sweep, spline, own in rows:
        if spline is None:
            lines.append(f"| {name} | {sweep or 'full'} | (not convertible) | |")
            continue
        s = spline.to_float()
        lo, hi = (float(v) for v in s.domain)
        mine = analysis.radial_error(_planar(s), samples=SAMPLES)
        theirs = own_error(own, lo, hi) if own is not None else float("nan")
        lines.append(f"| {name} | {sweep or 'full'} | {mine:.1e} | {'' if own is None else f'{theirs:.1e}'} |")
    return lines + [""]


def _planar(spline: RationalBSpline) -> RationalBSpline:
    if spline.dim == 2:
        return spline
    return spline.transform(np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]]))


PARETO: dict[str, list[dict[str, Any]]] = {}


def pareto_table(rows: list[tuple[str, Any, Any, Any]]) -> list[str]:
    lines = [
        "## 2. Parametrization (a Pareto table)",
        "",
        "Speed ratio max|C'|/min|C'| (1 = arc length) in each curve's own parameter; continuity: the lowest parametric C^k at interior knots, and at the seam of a closed curve.",
        "",
    ]
    for sweep in (None, 90, 180, 240, 270):
        lines += [
            f"### {'full circle' if sweep is None else f'{sweep}-degree arc'}",
            "",
            "| curve | degree | poles | spans | knots | seam | weights | speed ratio |",
            "|---|---|---|---|---|---|---|---|",
        ]
        entries = []
        for name, s, spline, _ in rows:
            if s != sweep or spline is None:
                continue
            try:
                d = describe(_planar(spline.to_float()) if isinstance(spline, RationalBSpline) else spline)
            except Exception as exc:  # a peer curve rbcad cannot analyse is said so
                lines.append(f"| {name} | (analysis failed: {type(exc).__name__}) | | | | | | |")
                continue
            entries.append((d["degree"], d["speed"], name, d))
        PARETO["full" if sweep is None else str(sweep)] = [{"name": name, **d} for _, _, name, d in entries]
        for _, _, name, d in sorted(entries, key=lambda e: (e[0], e[1])):
            lines.append(
                f"| {name} | {d['degree']} | {d['poles']} | {d['spans']} | {d['knots']} | {d['seam']} | {d['weights']} | {d['speed']:.7f} |"
            )
        lines.append("")
    return lines


def step_table() -> list[str]:
    try:
        from rbcad.occ.curves import curve_of_edge, to_geom, to_topods_edge
        from rbcad.occ.shapes import edges_of
        from rbcad.occ.step import export_step, import_step
    except ImportError:
        return ["## 6. STEP precision", "", "OCP missing.", ""]
    lines = [
        "## 6. STEP precision",
        "",
        "Largest round-trip error of poles, weights and knots, in ulps, after writing and re-reading (radius 7.5, centre (1, -2, 0.5)).",
        "",
        "| curve | OpenCascade writer (12 digits) | rbcad writer (17 digits) |",
        "|---|---|---|",
    ]
    with tempfile.TemporaryDirectory() as folder:
        for name, curve in [
            ("quadratic-circle", circles.quadratic_circle()),
            ("circle(6)", circles.circle(6)),
            ("circle(12)", circles.circle(12)),
            ("arc(270, 8)", circles.arc(math.radians(270), 8)),
        ]:
            placed = curve.scale(7.5).place((1.0, -2.0, 0.5))
            original = to_geom(placed, periodic=True) if curve.degree and _closed(curve) else to_geom(placed)
            cells = []
            for full in (False, True):
                path = export_step(to_topods_edge(placed, periodic=_closed(curve)), Path(folder) / "c.step", full_precision=full)
                (edge,) = list(edges_of(import_step(path)[0].shape))
                geom, _, _ = curve_of_edge(edge)
                cells.append(_ulps(_data(original), _data(geom)))
            lines.append(f"| {name} | {cells[0]:.0f} | {cells[1]:.0f} |")
    return lines + [""]


def _closed(curve: Any) -> bool:
    return (isinstance(curve, RationalBSpline) and curve.is_closed()) or (
        not isinstance(curve, RationalBSpline) and bool(np.allclose(curve(0.0), curve(1.0)))
    )


def _data(geom: Any) -> np.ndarray:
    n = geom.NbPoles()
    values = [c for i in range(1, n + 1) for c in (*geom.Pole(i).Coord(), geom.Weight(i))]
    values += [geom.Knot(i) for i in range(1, geom.NbKnots() + 1)]
    return np.array(values)


def _ulps(a: np.ndarray, b: np.ndarray) -> float:
    if a.shape != b.shape:
        return float("nan")
    return float(np.max(np.abs(a - b) / np.spacing(np.maximum(np.abs(a), np.abs(b)) + 1e-300)))


def main() -> int:
    import argparse
    import json

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", default=None, help="also write the Pareto data to this JSON file")
    args = parser.parse_args()
    rows = rbcad_curves() + occ_curves() + splipy_curves() + geomdl_curves() + rhino_curves()
    lines = exactness_table(rows) + pareto_table(rows) + step_table()
    print("\n".join(lines))
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(PARETO, handle, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
