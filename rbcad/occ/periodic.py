"""Periodic B-splines as clamped ones: OpenCascade's periodic curves and surfaces cut to a clamped copy that covers the
parameters an edge or a face uses (on the same parameters, exactly)."""

from __future__ import annotations

from typing import Any

from OCP.Geom import Geom_BSplineSurface

__all__ = ["clamped_copy"]


def clamped_copy(geom: Any, window: tuple[float, ...] | None = None) -> Any:
    """A copy of a periodic B-spline curve or surface made clamped on the same parameters, exactly: ``SetNotPeriodic``
    leaves the ends unclamped (multiplicity 1, knots past the period), ``Segment`` over the period clamps them
    (docs/opencascade.md §34: ``IncreaseDegree`` moves a periodic curve or surface by 0.79 of its size).

    Where the edge or face uses parameters past the end of the period (``window``: a face of period 1 over v in [0.697,
    1.080], bug24595_281390.stp; an edge over [0.975, 1.105] of a curve of period 1), the period is taken from the
    window's start, ``Segment`` cutting the periodic copy itself (after ``SetNotPeriodic`` it refuses); see
    :func:`_covering` for the windows that keep the surface's own period."""

    copy = geom.Copy()
    if isinstance(copy, Geom_BSplineSurface):
        u0, u1, v0, v1 = copy.Bounds()
        periodic = (copy.IsUPeriodic(), copy.IsVPeriodic())
        periods = (copy.UPeriod() if periodic[0] else 0.0, copy.VPeriod() if periodic[1] else 0.0)
        (a0, a1), (b0, b1) = (u0, u1), (v0, v1)
        if window is not None:
            (a0, a1), (b0, b1) = _covering((u0, u1), periods[0], window[0:2]), _covering((v0, v1), periods[1], window[2:4])
        if (a0, a1, b0, b1) == (u0, u1, v0, v1):
            if periodic[0]:
                copy.SetUNotPeriodic()
            if periodic[1]:
                copy.SetVNotPeriodic()
        copy.Segment(a0, a1, b0, b1)
        if copy.IsUPeriodic():
            copy.SetUNotPeriodic()
        if copy.IsVPeriodic():
            copy.SetVNotPeriodic()
        return copy
    first, last = copy.FirstParameter(), copy.LastParameter()
    start, end = _covering((first, last), last - first, window) if window is not None else (first, last)
    if (start, end) == (first, last):
        copy.SetNotPeriodic()
    copy.Segment(start, end)
    if copy.IsPeriodic():
        copy.SetNotPeriodic()
    return copy


def _covering(domain: tuple[float, float], period: float, used: tuple[float, ...]) -> tuple[float, float]:
    """The parameter range of a clamped copy: one period from the used range's start where that range runs past the
    end of the ``domain`` (by more than 1e-6 of the period: a pcurve's wiggle of 2.3e-8 past a period of 1 is the
    domain's, bug27453_165-174_piattello.stp), else the ``domain`` — also where the direction is not periodic
    (``period`` 0), where the range is longer than a period, and where it starts before the domain: ``Segment``
    moves a window that starts there by a period, away from the edge's or face's own parameters."""
    low, high = float(used[0]), float(used[1])
    slack = 1e-6 * period
    if not period or high <= domain[1] + slack or low < domain[0] - slack or high - low > period + slack:
        return domain
    return low, low + period
