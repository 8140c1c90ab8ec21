r"""The sphere, cylinder, cone or torus that best fits points in space: geometric least squares, by Gauss–Newton.

A surface of revolution about the axis through :math:`a` with unit direction :math:`d` is described, for a point
:math:`p`, by its height :math:`h = (p - a)\cdot d` along the axis and its distance :math:`\rho = |p - a - h d|`
from it.  The signed distance of :math:`p` to each surface (mm) is

* sphere (centre :math:`c`, radius :math:`r`): :math:`|p - c| - r`;
* cylinder (axis :math:`a, d`, radius :math:`r`): :math:`\rho - r`;
* cone (axis :math:`a, d`, radius :math:`r` at :math:`a`, semi-angle :math:`\alpha`, so that the radius at height
  :math:`h` is :math:`r + h \tan\alpha`, OpenCascade's ``Geom_ConicalSurface``): :math:`(\rho - r - h\tan\alpha)\cos\alpha`;
* torus (centre :math:`a`, axis :math:`d`, major radius :math:`R`, minor :math:`r`): :math:`\sqrt{(\rho - R)^2 + h^2} - r`.

:func:`fit_surface` minimises the sum of their squares from a first guess (OpenCascade's own fit, whose result is
not the best one: 3.0e-8 mm off a torus that lies within 3.6e-9 mm of the best, issue 22) by Gauss–Newton steps,
each the minimum-norm least-squares solution (``numpy.linalg.lstsq``: the parametrisation is redundant along the
axis and in the length of :math:`d`, the steps simply do not move there), its Jacobian by central differences;
it stops when a step no longer lowers the largest distance.  :attr:`SurfaceFit.deviation` is the largest distance
of the points to the fitted surface.  No OpenCascade here: the points come from the caller.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from rbcad._validate import shown
from rbcad.errors import ParameterRangeError, ShapeError

__all__ = ["SurfaceFit", "KINDS", "distances", "fit_surface", "sphere_guess"]

#: The surfaces fitted.
KINDS = ("sphere", "cylinder", "cone", "torus")
_STEPS = 12


@dataclass(frozen=True)
class SurfaceFit:
    """One fitted surface: ``kind``, ``origin`` (centre, or a point of the axis), unit ``axis``, ``radius`` (the
    sphere's or cylinder's; the cone's at ``origin``; the torus's minor), ``major`` (torus), ``angle`` (the cone's
    semi-angle, rad) and ``deviation``, the largest distance of the fitted points to it (mm)."""

    kind: str
    origin: np.ndarray
    axis: np.ndarray
    radius: float
    major: float = 0.0
    angle: float = 0.0
    deviation: float = float("inf")

    def parameters(self) -> np.ndarray:
        """The vector :func:`fit_surface` moves: origin, axis, then the radii and angle of the kind."""
        extra = {"sphere": [self.radius], "cylinder": [self.radius], "cone": [self.radius, self.angle], "torus": [self.major, self.radius]}
        axis = [] if self.kind == "sphere" else list(self.axis)
        return np.array([*self.origin, *axis, *extra[self.kind]], dtype=float)


def _axial(points: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(h, rho)`` of ``points`` about the axis ``x[:3]`` + t ``x[3:6]`` (the direction normalised)."""
    direction = x[3:6] / np.linalg.norm(x[3:6])
    relative = points - x[:3]
    height = relative @ direction
    return height, np.linalg.norm(relative - height[:, None] * direction, axis=1)


def _distance_function(kind: str) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """The signed distance of points to the surface ``kind`` of parameters ``x`` (see the module)."""
    if kind == "sphere":
        return lambda points, x: np.linalg.norm(points - x[:3], axis=1) - x[3]

    def revolved(points: np.ndarray, x: np.ndarray) -> np.ndarray:
        height, rho = _axial(points, x)
        if kind == "cylinder":
            return rho - x[6]
        if kind == "cone":
            return (rho - x[6] - height * np.tan(x[7])) * np.cos(x[7])
        return np.hypot(rho - x[6], height) - x[7]

    return revolved


def distances(fit: SurfaceFit, points: np.ndarray) -> np.ndarray:
    """Signed distances (mm) of ``points`` (N, 3) to the surface ``fit``."""
    return _distance_function(fit.kind)(np.asarray(points, dtype=float), fit.parameters())


def _steps(kind: str, scale: float) -> np.ndarray:
    """The difference step of each parameter: 1e-6 of the model's ``scale`` for a length, 1e-6 for the axis's
    components and the cone's angle."""
    if kind == "sphere":
        return np.full(4, 1e-6 * scale)
    lengths = {"cylinder": [scale], "cone": [scale, 1.0], "torus": [scale, scale]}[kind]
    return 1e-6 * np.array([scale, scale, scale, 1.0, 1.0, 1.0, *lengths])


def _jacobian(distance: Callable[[np.ndarray, np.ndarray], np.ndarray], points: np.ndarray, x: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """Central differences of ``distance`` in each parameter: (N, len(x))."""
    columns = []
    for j, step in enumerate(steps):
        forward, backward = x.copy(), x.copy()
        forward[j] += step
        backward[j] -= step
        columns.append((distance(points, forward) - distance(points, backward)) / (2 * step))
    return np.stack(columns, axis=1)


def _checked(kind: str, points: np.ndarray) -> np.ndarray:
    if kind not in KINDS:
        raise ParameterRangeError(f"kind must be one of {', '.join(KINDS)}, got {shown(kind)}")
    cloud = np.asarray(points, dtype=float)
    if cloud.ndim != 2 or cloud.shape[1] != 3 or len(cloud) < 8:
        raise ShapeError(f"points must be an (N, 3) array with N >= 8, got shape {cloud.shape}")
    if not np.all(np.isfinite(cloud)):
        raise ParameterRangeError("points must be finite")
    return cloud


def fit_surface(points: np.ndarray, guess: SurfaceFit) -> SurfaceFit:
    """The ``guess.kind`` surface that fits ``points`` (N, 3) best in least squares, from ``guess`` (see the module).

    Returns the fit with its :attr:`~SurfaceFit.deviation` (the largest distance of ``points`` to it, mm); the axis
    keeps the guess's sense.  A guess that the points do not improve is returned with its own deviation.
    """
    cloud = _checked(guess.kind, points)
    distance = _distance_function(guess.kind)
    steps = _steps(guess.kind, float(np.max(np.ptp(cloud, axis=0))) or 1.0)
    x = guess.parameters()
    best, worst = x, float(np.max(np.abs(distance(cloud, x))))
    for _ in range(_STEPS):
        residual = distance(cloud, x)
        step = np.linalg.lstsq(_jacobian(distance, cloud, x, steps), -residual, rcond=1e-9)[0]  # the redundant directions: ~1e-10
        if not np.all(np.isfinite(step)):
            break
        x = x + step
        if guess.kind != "sphere":
            x[3:6] /= np.linalg.norm(x[3:6])
        now = float(np.max(np.abs(distance(cloud, x))))
        if not now < worst:
            break
        best, worst = x.copy(), now
    return _from_parameters(guess, best, worst)


def _from_parameters(guess: SurfaceFit, x: np.ndarray, deviation: float) -> SurfaceFit:
    """The fit of parameters ``x`` (its axis normalised), the axis turned to the guess's sense (a cone's angle with it)."""
    if guess.kind == "sphere":
        return SurfaceFit("sphere", x[:3], guess.axis, float(x[3]), deviation=deviation)
    axis = x[3:6] / np.linalg.norm(x[3:6])
    sense = 1.0 if axis @ guess.axis >= 0 else -1.0
    if guess.kind == "cylinder":
        return SurfaceFit("cylinder", x[:3], sense * axis, float(x[6]), deviation=deviation)
    if guess.kind == "cone":
        return SurfaceFit("cone", x[:3], sense * axis, float(x[6]), angle=sense * float(x[7]), deviation=deviation)
    return SurfaceFit("torus", x[:3], sense * axis, float(x[7]), major=float(x[6]), deviation=deviation)


def sphere_guess(points: np.ndarray) -> SurfaceFit:
    r"""The algebraic sphere of ``points`` (N, 3): :math:`|p|^2 = 2 c \cdot p + k` solved in least squares,
    :math:`r = \sqrt{k + |c|^2}` — a first guess that needs no other fit."""
    cloud = _checked("sphere", points)
    shift = cloud.mean(axis=0)
    local = cloud - shift
    matrix = np.column_stack([2 * local, np.ones(len(local))])
    solution = np.linalg.lstsq(matrix, np.sum(local * local, axis=1), rcond=None)[0]
    centre = solution[:3]
    radius = float(np.sqrt(max(solution[3] + centre @ centre, 0.0)))
    guess = SurfaceFit("sphere", centre + shift, np.array([0.0, 0.0, 1.0]), radius)
    return SurfaceFit("sphere", guess.origin, guess.axis, radius, deviation=float(np.max(np.abs(distances(guess, cloud)))))
