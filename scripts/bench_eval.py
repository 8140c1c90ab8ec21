#!/usr/bin/env python
"""Evaluation throughput: rbcad beside splipy, geomdl and OCP's Geom_BSplineCurve.

For each degree 2..12 one random rational Bézier curve in 3-D (positive weights
in [0.5, 2], one span, clamped knots) is evaluated at the same uniformly random
parameters by every library.  Points per second = parameters / median wall time
of the repetitions.  rbcad and splipy are vectorised and get all 10^6
parameters; geomdl (pure Python) and OCP (one ``Value(u)`` call per point from
Python) get a slice of them and their rate is scaled per point (their cost is
linear in the number of points).  Every peer's points are compared with
rbcad's on the shared parameters (column "max diff").

Run it through ``scripts/bench`` (which creates ``.venv-bench`` with the peers);
a peer that is not installed is reported as missing, never silently dropped.
"""

from __future__ import annotations

import argparse
import importlib.metadata as metadata
import os
import platform
import statistics
import sys
import time

import numpy as np

import rbcad


def timed(function, repeat: int) -> tuple[float, object]:
    times = []
    result = None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def make_curve(degree: int, rng: np.random.Generator) -> tuple[np.ndarray, list[float]]:
    points = rng.uniform(-10, 10, size=(degree + 1, 3))
    weights = rng.uniform(0.5, 2.0, size=degree + 1)
    rows = np.c_[points * weights[:, None], weights]
    knots = [0.0] * (degree + 1) + [1.0] * (degree + 1)
    return rows, knots


def peer_splipy(rows, knots, degree):
    try:
        from splipy import BSplineBasis, Curve
    except ImportError:
        return None
    curve = Curve(BSplineBasis(degree + 1, knots), rows, rational=True)
    return lambda t: curve(t)


def peer_geomdl(rows, knots, degree):
    try:
        from geomdl import NURBS
    except ImportError:
        return None
    curve = NURBS.Curve()
    curve.degree = degree
    curve.ctrlptsw = rows.tolist()
    curve.knotvector = knots
    return lambda t: np.array(curve.evaluate_list(t.tolist()))


def peer_ocp(rows, knots, degree):
    try:
        from OCP.Geom import Geom_BSplineCurve
        from OCP.gp import gp_Pnt

        from rbcad.occ._compat import Array1OfInteger, Array1OfPnt, Array1OfReal
    except ImportError:
        return None
    n = rows.shape[0]
    poles = Array1OfPnt(1, n)
    weights = Array1OfReal(1, n)
    for i, row in enumerate(rows):
        poles.SetValue(i + 1, gp_Pnt(*(row[:3] / row[3])))
        weights.SetValue(i + 1, float(row[3]))
    values = Array1OfReal(1, 2)
    values.SetValue(1, 0.0)
    values.SetValue(2, 1.0)
    mults = Array1OfInteger(1, 2)
    mults.SetValue(1, degree + 1)
    mults.SetValue(2, degree + 1)
    curve = Geom_BSplineCurve(poles, weights, values, mults, degree)

    def evaluate(t):
        out = np.empty((t.shape[0], 3))
        for i, u in enumerate(t.tolist()):
            p = curve.Value(u)
            out[i] = (p.X(), p.Y(), p.Z())
        return out

    return evaluate


PEERS = {"splipy": (peer_splipy, 1.0), "geomdl": (peer_geomdl, 0.01), "OCP per point": (peer_ocp, 0.1)}


def version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "not installed"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=1_000_000, help="parameters per degree (default 10^6)")
    parser.add_argument("--repeat", type=int, default=5, help="repetitions, median reported (default 5)")
    parser.add_argument("--degrees", default="2-12", help="degree range, e.g. 2-12 or 5")
    parser.add_argument("--json", default=None, help="also write the measured rates to this JSON file")
    args = parser.parse_args()
    lo, _, hi = args.degrees.partition("-")
    degrees = range(int(lo), int(hi or lo) + 1)
    rng = np.random.default_rng(20261212)
    t = rng.uniform(0.0, 1.0, args.points)

    print("## 3. Evaluation throughput (points per second)")
    print()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.python_implementation()} {platform.python_version()}")
    print(
        f"versions: rbcad {rbcad.__version__}, numpy {np.__version__}, splipy {version('splipy')}, "
        f"geomdl {version('geomdl')}, OCP {version('cadquery-ocp-novtk') if version('cadquery-ocp-novtk') != 'not installed' else version('cadquery-ocp')}"
    )
    print(f"parameters: {args.points} uniform random per degree; median of {args.repeat} runs (geomdl: 1%, OCP: 10% of them)")
    print()
    header = "| degree | rbcad Bezier | rbcad B-spline | splipy | geomdl | OCP per point | rbcad / fastest peer | max diff |"
    print(header)
    print("|---|---|---|---|---|---|---|---|")
    ratios = {}
    measured: dict[str, dict[str, float | None]] = {}
    for degree in degrees:
        rows, knots = make_curve(degree, rng)
        bezier = rbcad.RationalBezier.from_homogeneous(rows)
        spline = rbcad.RationalBSpline(degree, rows, knots)
        seconds, reference = timed(lambda: bezier(t), args.repeat)
        rate_bezier = args.points / seconds
        seconds, _ = timed(lambda: spline(t), args.repeat)
        rate_spline = args.points / seconds
        rates: dict[str, float | None] = {}
        worst = 0.0
        for name, (factory, share) in PEERS.items():
            evaluate = factory(rows, knots, degree)
            if evaluate is None:
                rates[name] = None
                continue
            m = max(1000, int(args.points * share))
            sub = t[:m]
            evaluate(sub[:10])  # warm up
            seconds, points = timed(lambda: evaluate(sub), args.repeat if share == 1.0 else 3)
            rates[name] = m / seconds
            scale = float(np.max(np.abs(reference[:m])))
            worst = max(worst, float(np.max(np.abs(np.asarray(points) - reference[:m]))) / scale)
        available = [r for r in rates.values() if r]
        ratio = rate_bezier / max(available) if available else float("nan")
        ratios[degree] = ratio
        measured[str(degree)] = {"rbcad Bezier": rate_bezier, "rbcad B-spline": rate_spline, **rates}
        cells = [f"{r:.3g}" if r else "missing" for r in rates.values()]
        print(f"| {degree} | {rate_bezier:.3g} | {rate_spline:.3g} | " + " | ".join(cells) + f" | {ratio:.1f}x | {worst:.1e} |")
    print()
    print("max diff: largest |peer - rbcad| over the shared parameters, relative to the largest coordinate.")
    if args.json:
        import json

        with open(args.json, "w") as handle:
            json.dump(measured, handle, indent=1)
    if 5 in ratios:
        print(f"headline: at degree 5 rbcad evaluates {ratios[5]:.1f}x as many points per second as the fastest peer (target >= 10x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
