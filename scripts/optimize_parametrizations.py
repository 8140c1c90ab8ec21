#!/usr/bin/env python
"""Compute the optimal (minimax speed ratio) parametrizations stored in rbcad/data/.

For every even degree 2k = 4..12 this minimises the speed ratio
max|C'| / min|C'| of the composed circle (rbcad.circles.composition) over the free
symmetric coefficients of N and D, for the full circle and for arcs of sweep
1, 2, ..., 359 degrees, subject to all weights >= MARGIN * max weight where
that is possible (degree 4 full circles cannot have positive weights; they are
optimised without the constraint).  Nelder-Mead (scipy) from several starts,
warm-started along the sweep; the speed is sampled at 4001 parameters here and
the stored ratio is re-measured with rbcad.analysis.speed_ratio (10^5 samples,
refined).  Output: rbcad/circles/data/optimal_parametrizations.json (deterministic:
same input, same file).

Run: .venv/bin/python scripts/optimize_parametrizations.py
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares, minimize

from rbcad import analysis
from rbcad._files import atomic_write
from rbcad.circles import composition

MARGIN = 1e-3
GRID = np.linspace(0.0, 1.0, 4001)
OUT = Path(__file__).resolve().parent.parent / "rbcad" / "circles" / "data" / "optimal_parametrizations.json"


def polynomials(k: int, params: np.ndarray, sweep: float | None):
    if sweep is None:
        return composition.circle_polynomials(k, list(params))
    return composition.arc_polynomials(k, math.tan(sweep / 4), list(params))


def objective(params: np.ndarray, k: int, sweep: float | None, constrain: bool) -> float:
    n, d = polynomials(k, params, sweep)
    if sweep is not None and np.min(np.asarray(d, dtype=float)) <= 0:
        return 1e6 + float(-np.min(d))
    speed = composition.speed_profile(n, d, GRID)
    if not np.all(np.isfinite(speed)) or speed.min() <= 1e-12:
        return 1e6
    value = math.log(speed.max() / speed.min())
    if constrain:
        w = composition.rows_from_polynomials(n, d, full=sweep is None)[:, -1]
        shortfall = MARGIN * np.max(np.abs(w)) - np.min(w)
        if shortfall > 0:
            value += 1e3 * shortfall + 1.0
    return value


def flatness(params: np.ndarray, k: int, sweep: float | None) -> np.ndarray:
    """Residuals log|C'| - mean: a smooth least-squares stand-in for the speed ratio."""
    n, d = polynomials(k, params, sweep)
    speed = composition.speed_profile(n, d, GRID[::8])
    if not np.all(np.isfinite(speed)) or speed.min() <= 1e-12:
        return np.full(speed.shape, 1e3)
    logs = np.log(speed)
    return logs - logs.mean()


def optimise(k: int, sweep: float | None, starts: list[np.ndarray], constrain: bool) -> np.ndarray:
    best = None
    for start in starts:
        smooth = least_squares(flatness, start, args=(k, sweep), xtol=1e-15, ftol=1e-15, gtol=1e-15)
        if objective(smooth.x, k, sweep, constrain) < objective(start, k, sweep, constrain):
            start = smooth.x
        result = minimize(
            objective,
            start,
            args=(k, sweep, constrain),
            method="Nelder-Mead",
            options={"xatol": 1e-12, "fatol": 1e-14, "maxiter": 20000, "maxfev": 40000},
        )
        for _ in range(3):  # restarts from the optimum shake Nelder-Mead out of false convergence
            result = minimize(
                objective,
                result.x,
                args=(k, sweep, constrain),
                method="Nelder-Mead",
                options={"xatol": 1e-13, "fatol": 1e-15, "maxiter": 20000, "maxfev": 40000},
            )
        if best is None or result.fun < best.fun:
            best = result
    return best.x


def circle_starts(k: int) -> list[np.ndarray]:
    count = composition.free_parameter_count(k)
    rng = np.random.default_rng(k)
    # a tan-like start: D ~ t(1-t) bump, N ~ linear
    base = np.concatenate([np.full(k // 2, 1.0), np.linspace(-1, 1, k + 1)[1 : (k + 1) // 2]])
    return [base] + [base + 0.3 * rng.normal(size=count) for _ in range(5)]


def record(k: int, sweep: float | None, params: np.ndarray) -> dict:
    n, d = polynomials(k, params, sweep)
    curve = composition.curve_from_polynomials(n, d, full=sweep is None)
    w = np.asarray(curve.weights, dtype=float)
    return {
        "params": [float(v) for v in params],
        "speed_ratio": analysis.speed_ratio(curve, samples=100_001),
        "weight_min": float(w.min()),
        "weight_max": float(w.max()),
        "radial_error": analysis.radial_error(curve, samples=20_001),
    }


def optimise_degree(k: int) -> tuple[int, dict, list[dict]]:
    """The full circle and every arc (1..359 degrees, warm-started along the sweep) of degree 2k."""
    degree = 2 * k
    params = optimise(k, None, circle_starts(k), degree >= 6)
    full = record(k, None, params)
    arcs = []
    # start: D = 1, N = tan(sweep/4) (2t - 1), the elevated quadratic arc
    previous = np.concatenate([np.ones(k // 2), np.array([-1 + 2 * i / k for i in range(1, (k + 1) // 2)])])
    for degrees in range(1, 360):
        sweep = math.radians(degrees)
        params = optimise(k, sweep, [previous], True)
        previous = params
        entry = record(k, sweep, params)
        entry["sweep_degrees"] = degrees
        arcs.append(entry)
    return degree, full, arcs


def compact_json(data: dict) -> str:
    """The stored form: sorted keys, no spaces (floats as Python's shortest round-trip repr), one final newline."""
    return json.dumps(data, sort_keys=True, separators=(",", ":")) + "\n"


def main() -> int:
    import argparse
    from multiprocessing import Pool

    parser = argparse.ArgumentParser(description="optimise and store the speed-ratio-optimal circles and arcs")
    parser.add_argument("--processes", type=int, default=2)
    args = parser.parse_args()
    data: dict = {"generated_by": "scripts/optimize_parametrizations.py", "margin": MARGIN, "circle": {}, "arc": {}}
    with Pool(args.processes) as pool:
        results = pool.map(optimise_degree, range(2, 7))
    for degree, full, arcs in results:
        data["circle"][str(degree)] = full
        data["arc"][str(degree)] = arcs
        print(
            f"degree {degree}: circle speed ratio {full['speed_ratio']:.9f} (weights {full['weight_min']:.4f}..{full['weight_max']:.4f}); "
            "arcs 90/180/270/350 deg: " + ", ".join(f"{a['speed_ratio']:.7f}" for a in arcs if a["sweep_degrees"] in (90, 180, 270, 350))
        )
    atomic_write(OUT, compact_json(data))
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
