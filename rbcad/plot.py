"""Pictures of rational curves (matplotlib, the ``plot`` extra).

:func:`curve_figure` draws a construction: the curve, its control polygon with
every weight written beside its point, points at infinity as arrows (a row
with weight 0 is a direction), and the reference circle.  :func:`speed_figure`
draws the speed profile :math:`|C'(t)|`.  :func:`save` writes PNG or SVG
atomically (temporary file, then replace) and deterministically (no dates in
the metadata, fixed SVG ids), so regenerating a figure gives the same bytes.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from rbcad._files import atomic_path, writable_target
from rbcad._hazmat.exact import to_float_array
from rbcad.errors import RbcadError, ShapeError
from rbcad.kernel.curve import RationalCurve, float_domain

__all__ = ["curve_figure", "speed_figure", "save", "figure_target", "FIGURE_SUFFIXES"]

#: The picture formats :func:`save` writes, by suffix (any case).
FIGURE_SUFFIXES = (".png", ".svg")


def _pyplot() -> Any:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise RbcadError("rbcad.plot needs matplotlib: pip install 'rbcad[plot]'") from exc
    return plt


def _label(w: float) -> str:
    return f"w={w:.4g}" if w != 0 else "w=0 (∞)"


def curve_figure(
    curve: RationalCurve,
    *,
    center: Any = (0.0, 0.0),
    radius: float = 1.0,
    title: str | None = None,
    samples: int = 2001,
) -> Any:
    """A matplotlib Figure of a planar curve with its control polygon, weights and reference circle."""
    if curve.dim != 2:
        raise ShapeError(f"curve_figure draws planar (d = 2) curves, this one has d = {curve.dim}")
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5.2, 5.2), dpi=100)
    c = np.asarray(center, dtype=float)
    angle = np.linspace(0, 2 * np.pi, 721)
    ax.plot(c[0] + radius * np.cos(angle), c[1] + radius * np.sin(angle), ls="--", lw=0.8, color="0.6", label="circle")
    lo, hi = float_domain(curve)
    pts = curve(np.linspace(lo, hi, samples))
    ax.plot(pts[:, 0], pts[:, 1], lw=2.2, color="tab:blue", label=f"degree {curve.degree}")
    rows = to_float_array(curve.homogeneous)
    finite = rows[:, -1] != 0
    points = np.where(finite[:, None], rows[:, :2] / np.where(finite, rows[:, -1], 1.0)[:, None], np.nan)
    ax.plot(points[finite, 0], points[finite, 1], "o-", color="tab:red", ms=5, lw=0.9, label="control polygon")
    scale = float(np.nanmax(np.abs(points))) if finite.any() else radius
    for i, row in enumerate(rows):
        w = float(row[-1])
        if finite[i]:
            ax.annotate(_label(w), points[i], textcoords="offset points", xytext=(6, 6), fontsize=8, color="tab:red")
            continue
        # a point at infinity: an arrow from the previous finite point along its direction
        j = max((k for k in range(i) if finite[k]), default=None)
        base = points[j] if j is not None else c
        direction = row[:2] / (np.linalg.norm(row[:2]) or 1.0)
        tip = base + 0.6 * radius * direction
        ax.annotate("", xy=tip, xytext=base, arrowprops={"arrowstyle": "-|>", "color": "tab:purple", "lw": 1.4})
        ax.annotate(f"P{i}: " + _label(w), tip, textcoords="offset points", xytext=(4, -10), fontsize=8, color="tab:purple")
    ax.set_aspect("equal")
    margin = 0.15 * max(scale, radius)
    ax.set_xlim(
        min(np.nanmin(points[:, 0]) if finite.any() else c[0] - radius, c[0] - radius) - margin,
        max(np.nanmax(points[:, 0]) if finite.any() else c[0] + radius, c[0] + radius) + margin,
    )
    ax.set_ylim(
        min(np.nanmin(points[:, 1]) if finite.any() else c[1] - radius, c[1] - radius) - margin,
        max(np.nanmax(points[:, 1]) if finite.any() else c[1] + radius, c[1] + radius) + margin,
    )
    ax.grid(True, lw=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.06), ncol=3, fontsize=8, frameon=False)
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return fig


def speed_figure(curve: RationalCurve, *, title: str | None = None, samples: int = 2001) -> Any:
    """A matplotlib Figure of the speed :math:`|C'(t)|` over the domain."""
    plt = _pyplot()
    lo, hi = float_domain(curve)
    t = np.linspace(lo, hi, samples)
    speed = np.linalg.norm(curve.derivative(t, 1), axis=1)
    fig, ax = plt.subplots(figsize=(5.2, 2.6), dpi=100)
    ax.plot(t, speed, color="tab:green")
    ax.set_xlabel("t")
    ax.set_ylabel("|C'(t)|")
    ax.set_ylim(0, 1.1 * speed.max())
    ax.grid(True, lw=0.3)
    ax.set_title(title or f"speed ratio {speed.max() / speed.min():.6g}", fontsize=10)
    fig.tight_layout()
    return fig


def figure_target(path: str | os.PathLike[str]) -> Path:
    """``path`` when a figure can be written there (``.png`` or ``.svg``, in a folder that exists), else an rbcad error."""
    if Path(path).suffix.lower() not in FIGURE_SUFFIXES:
        raise ShapeError(f"path must end in .png or .svg, got {Path(path).name!r}")
    return writable_target(path)


def save(fig: Any, path: str | os.PathLike[str]) -> Path:
    """Write ``fig`` to ``path`` (``.png`` or ``.svg``) atomically and deterministically, then close it."""
    target = figure_target(path)
    suffix = target.suffix.lower()
    plt = _pyplot()
    import matplotlib

    metadata = {"Software": None} if suffix == ".png" else {"Date": None, "Creator": None}
    try:
        with atomic_path(target) as temporary, matplotlib.rc_context({"svg.hashsalt": "rbcad", "svg.fonttype": "none"}):
            fig.savefig(temporary, format=suffix[1:], metadata=metadata)
    finally:
        plt.close(fig)
    return target
