r"""Why exact circles matter in isogeometric analysis: Poisson's equation on a quarter annulus, in nutils.

The domain :math:`\Omega = \{1 < r < 2,\ 0 < \theta < \pi/2\}` and the manufactured solution

.. math:: u(x, y) = (x^2 + y^2 - 1)(x^2 + y^2 - 4)\, x y, \qquad -\Delta u = f \text{ in } \Omega,
          \qquad u = 0 \text{ on } \partial\Omega

(it vanishes on both circles and both axes).  Two geometries of the same degree :math:`p`, each one Bézier
patch of degree 1 (radial) × :math:`p` (angular):

* **exact**: rbcad's quarter circle of degree :math:`p` (``rbcad.circles.any_degree.arc``: the rational
  quadratic, the cubic, and the optimal parametrizations from degree 4), scaled to radii 1 and 2;
* **polynomial**: the least-squares polynomial Bézier of the same degree at the same parameters, ends
  interpolated: a non-rational spline of that degree, as a polynomial-only pipeline would hold the circles.

Each is refined uniformly (:math:`k \times k` elements, :math:`k = 2 \dots 32`) and solved with the NURBS (resp.
B-spline) basis of degree :math:`p` (:mod:`rbcad.interop.nutils`), the boundary condition imposed on the
geometry's own boundary by an :math:`L^2` projection.  On the exact circles the errors fall at the optimal rates
(:math:`h^{p+1}` in :math:`L^2`, :math:`h^p` in the :math:`H^1` seminorm); on the polynomial ones they stall at
the level the geometry error sets, whatever the refinement.

Run ``python examples/iga_poisson.py --out exports`` (``scripts/demo`` does): it prints the table, writes
``figures/iga-poisson.png`` and ``iga-poisson.md`` under ``--out``.
"""

from __future__ import annotations

import argparse
import sys
from math import comb
from pathlib import Path
from typing import Any

import numpy as np

from rbcad._files import atomic_write
from rbcad.circles.any_degree import arc
from rbcad.kernel.surface import RationalBezierSurface

DEGREES = (2, 3, 4, 5)
ELEMENTS = (2, 4, 8, 16, 32)
INNER, OUTER = 1.0, 2.0


def _bernstein_matrix(degree: int, t: np.ndarray) -> np.ndarray:
    i = np.arange(degree + 1)
    coefficients = np.array([comb(degree, k) for k in i], dtype=float)
    return coefficients * t[:, None] ** i * (1 - t[:, None]) ** (degree - i)


def quarter_circle(degree: int, rational: bool = True) -> np.ndarray:
    r"""Homogeneous rows ``(degree + 1, 3)`` of the unit quarter circle from :math:`(1, 0)` to :math:`(0, 1)`.

    ``rational=False``: the polynomial Bézier (weights 1) minimising :math:`\sum_s |Q(t_s) - C(t_s)|^2` over 401
    parameters :math:`t_s` of rbcad's arc :math:`C`, with :math:`Q(0) = C(0)` and :math:`Q(1) = C(1)`.
    """
    exact = arc(np.pi / 2, degree=degree).rotate(np.pi / 4)
    rows = np.asarray(exact.float_homogeneous, dtype=float)
    if rational:
        return rows
    t = np.linspace(0.0, 1.0, 401)
    points = exact(t)
    basis = _bernstein_matrix(degree, t)
    ends = np.outer(basis[:, 0], points[0]) + np.outer(basis[:, -1], points[-1])
    inner = np.linalg.lstsq(basis[:, 1:-1], points - ends, rcond=None)[0]
    control = np.vstack([points[0], inner, points[-1]])
    return np.hstack([control, np.ones((degree + 1, 1))])


def quarter_annulus(degree: int, rational: bool = True) -> RationalBezierSurface:
    """The quarter annulus between radii 1 and 2 as one patch of degrees (1, ``degree``): u radial, v angular."""
    circle = quarter_circle(degree, rational)
    rows = np.zeros((2, degree + 1, 4))
    for i, radius in enumerate((INNER, OUTER)):
        rows[i, :, :2] = radius * circle[:, :2]
        rows[i, :, 3] = circle[:, 2]
    return RationalBezierSurface(rows)


def radial_deviation(surface: RationalBezierSurface) -> float:
    """The largest :math:`|\\,|x| - R\\,|` on the inner and outer arcs (mm of a domain of radii 1 and 2), at 2001 points."""
    v = np.linspace(0.0, 1.0, 2001)
    points = surface(np.array([0.0, 1.0]), v)
    radii = np.linalg.norm(points[..., :2], axis=-1)
    return float(np.max(np.abs(radii - np.array([[INNER], [OUTER]]))))


def solve(surface: RationalBezierSurface, degree: int, elements: int) -> tuple[int, float, float]:
    r"""Solve on ``surface`` with ``elements`` × ``elements`` elements: (degrees of freedom, :math:`\|u_h - u\|_{L^2}`,
    :math:`|u_h - u|_{H^1}`), integrated by Gauss rules of degree :math:`2p + 4` per element."""
    import treelog
    from nutils import function, mesh, solver
    from nutils.expression_v2 import Namespace

    from rbcad.interop.nutils import nurbs_basis, nutils_geometry

    topology, reference = mesh.rectilinear([np.linspace(0.0, 1.0, elements + 1)] * 2)
    x, weight = nutils_geometry(surface, reference)
    ns = Namespace()
    ns.δ = function.eye(2)
    ns.x = x
    ns.define_for("x", gradient="∇", normal="n", jacobians=("dV", "dS"))
    ns.basis = nurbs_basis(topology, degree, weight)
    ns.u = function.dotarg("lhs", ns.basis)
    ns.uexact = "(x_i x_i - 1) (x_j x_j - 4) x_0 x_1"
    ns.f = "-∇_i(∇_i(uexact))"
    rule = 2 * degree + 4
    with treelog.set(treelog.NullLog()):
        constraints = solver.optimize("lhs", topology.boundary.integral("u^2 dS" @ ns, degree=rule), droptol=1e-15)
        residual = topology.integral("(∇_i(basis_n) ∇_i(u) - basis_n f) dV" @ ns, degree=rule)
        lhs = solver.solve_linear("lhs", residual, constrain=constraints)
        values = {"lhs": lhs}
        l2 = topology.integral("(u - uexact)^2 dV" @ ns, degree=rule).eval(arguments=values)
        h1 = topology.integral("∇_i(u - uexact) ∇_i(u - uexact) dV" @ ns, degree=rule).eval(arguments=values)
    return len(lhs), float(np.sqrt(l2)), float(np.sqrt(h1))


def study(degrees: tuple[int, ...] = DEGREES, elements: tuple[int, ...] = ELEMENTS) -> list[dict[str, Any]]:
    """Every degree × geometry × refinement: a row each."""
    rows = []
    for degree in degrees:
        for rational in (True, False):
            surface = quarter_annulus(degree, rational)
            deviation = radial_deviation(surface)
            for k in elements:
                dofs, l2, h1 = solve(surface, degree, k)
                rows.append(
                    {"degree": degree, "geometry": "exact" if rational else "polynomial", "elements": k, "dofs": dofs}
                    | {"l2": l2, "h1": h1, "geometry_error": deviation}
                )
    return rows


def rates(rows: list[dict[str, Any]], norm: str, last: int = 3) -> dict[tuple[int, str], float]:
    """The convergence rate in :math:`h = 1/k` of ``norm`` (``"l2"`` or ``"h1"``): the least-squares slope of
    :math:`\\log e` against :math:`\\log h` over the ``last`` refinements of each degree and geometry."""
    found: dict[tuple[int, str], float] = {}
    for key in sorted({(r["degree"], r["geometry"]) for r in rows}):
        series = [r for r in rows if (r["degree"], r["geometry"]) == key][-last:]
        h = np.log([1.0 / r["elements"] for r in series])
        e = np.log([r[norm] for r in series])
        found[key] = float(np.polyfit(h, e, 1)[0])
    return found


def table(rows: list[dict[str, Any]]) -> str:
    """The rates and the finest errors as a Markdown table."""
    l2, h1 = rates(rows, "l2"), rates(rows, "h1")
    lines = [
        "| degree p | geometry | circle error | L2 rate (optimal p+1) | H1 rate (optimal p) | finest L2 error | finest H1 error | dofs |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for key in sorted(l2, key=lambda k: (k[0], k[1] != "exact")):
        finest = [r for r in rows if (r["degree"], r["geometry"]) == key][-1]
        deviation = f"{finest['geometry_error']:.1e}"
        lines.append(
            f"| {key[0]} | {key[1]} | {deviation} | {l2[key]:.2f} | {h1[key]:.2f} | "
            f"{finest['l2']:.2e} | {finest['h1']:.2e} | {finest['dofs']} |"
        )
    return "\n".join(lines)


def plot(rows: list[dict[str, Any]], path: Path) -> None:
    """Errors against degrees of freedom, both norms; solid exact, dashed polynomial."""
    import matplotlib

    from rbcad.plot import save

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, 2, figsize=(11, 4.6), constrained_layout=True)
    colours = plt.get_cmap("viridis")(np.linspace(0.0, 0.85, len({r["degree"] for r in rows})))
    for ax, norm, label in zip(axes, ("l2", "h1"), ("$\\|u_h - u\\|_{L^2}$", "$|u_h - u|_{H^1}$"), strict=True):
        for colour, degree in zip(colours, sorted({r["degree"] for r in rows}), strict=True):
            for geometry, style in (("exact", "-o"), ("polynomial", "--s")):
                series = [r for r in rows if r["degree"] == degree and r["geometry"] == geometry]
                ax.loglog(
                    [r["dofs"] for r in series], [r[norm] for r in series], style, color=colour, ms=4, label=f"p = {degree}, {geometry}"
                )
        ax.set_xlabel("degrees of freedom")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7, ncol=2)
    figure.suptitle("Poisson on a quarter annulus: exact rational circles (rbcad) vs polynomial circles of the same degree")
    save(figure, path)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Poisson on a quarter annulus: exact rational vs polynomial circles, in nutils.")
    parser.add_argument("--out", type=Path, default=Path("exports"), help="folder for figures/iga-poisson.png and iga-poisson.md")
    parser.add_argument("--degrees", type=int, nargs="+", default=list(DEGREES), choices=range(2, 13), metavar="P", help="degrees 2..12")
    parser.add_argument("--elements", type=int, nargs="+", default=list(ELEMENTS), metavar="K", help="elements per direction, each 1..256")
    args = parser.parse_args(argv)
    elements = sorted(set(args.elements))
    if len(elements) < 2 or elements[0] < 1 or elements[-1] > 256:
        parser.error(f"--elements needs at least two different values in 1..256, got {args.elements}")
    rows = study(tuple(sorted(set(args.degrees))), tuple(elements))
    text = table(rows)
    print(text)
    (args.out / "figures").mkdir(parents=True, exist_ok=True)
    plot(rows, args.out / "figures" / "iga-poisson.png")
    note = [
        "# Isogeometric analysis on exact circles",
        "",
        "Written by `examples/iga_poisson.py` (which `scripts/demo` runs), with nutils 9 and `rbcad.interop.nutils`.",
        "",
        "Poisson's equation -Δu = f on the quarter annulus 1 < r < 2, 0 < θ < π/2, with the manufactured solution",
        "u = (x² + y² - 1)(x² + y² - 4) x y (zero on both circles and both axes, so u = 0 on the boundary).",
        "Each geometry is one patch of degrees 1 (radial) × p (angular), refined to k × k elements (k = 2 … 32) and",
        "solved with the NURBS basis of degree p (B-splines on the polynomial geometry), u = 0 imposed on the",
        "geometry's own boundary. *exact*: rbcad's quarter circle of degree p (`rbcad.circles.any_degree.arc`);",
        "*polynomial*: the least-squares polynomial Bézier of the same degree at the same parameters, ends",
        "interpolated. On the exact circles the errors fall at the optimal rates, h^(p+1) in L² and h^p in the H¹",
        "seminorm; on the polynomial circles they stop falling at the level the geometry error sets.",
        "",
        "![errors against degrees of freedom](figures/iga-poisson.png)",
        "",
        f"Rates in h = 1/k: least-squares slopes over the last three refinements (k = {', '.join(map(str, elements[-3:]))}). Circle error: the",
        "largest distance |r - R| of the patch's arcs from the circles R = 1 and 2, at 2001 points.",
        "",
        text,
        "",
    ]
    atomic_write(args.out / "iga-poisson.md", "\n".join(note))
    return 0


if __name__ == "__main__":
    sys.exit(main())
