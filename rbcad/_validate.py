"""Input validation shared by the public classes; every failure is an rbcad error."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from rbcad._hazmat.exact import demands_exact, exact_array, is_sympy
from rbcad.constants import MAX_DEGREE, MIN_DEGREE
from rbcad.errors import KnotVectorError, NonFiniteError, ParameterRangeError, ShapeError

__all__ = [
    "as_rows",
    "as_parameters",
    "finite_float",
    "positive_float",
    "positive_number",
    "model_length",
    "model_reach",
    "as_knots",
    "direction_knots",
    "relative_tolerance",
    "integer",
    "true_or_false",
    "degree",
    "vector",
    "shown",
]


def shown(value: Any) -> str:
    """``value`` as a message shows it: ``repr`` of the value, a numpy scalar as the Python number it holds
    (``1.5``, not numpy 2's ``np.float64(1.5)``)."""
    if isinstance(value, np.generic):
        value = value.item()
    return repr(value)


def _has_exact_entries(array: np.ndarray) -> bool:
    """An object array is exact unless every entry is a float (ints in an object array were asked for)."""
    if array.dtype != object:
        return False
    return any(not isinstance(v, (float, np.floating)) for v in array.ravel())


def as_rows(name: str, values: Any, *, ndim: int = 2, min_rows: int = 1) -> np.ndarray:
    """A finite float64 array, or an exact object array, of ``ndim`` dimensions.

    Values that are Fractions, Python ints given in an object array, or sympy
    numbers give an exact (object) array; anything else gives float64.
    """
    try:
        array = np.asarray(values)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name} must be an array of numbers: {exc}") from None
    if array.dtype == object or any(is_sympy(v) for v in np.ravel(array)[:1]):
        if _has_exact_entries(array):
            try:
                array = exact_array(array)
            except TypeError as exc:
                raise ShapeError(f"{name}: {exc}") from None
        else:
            array = np.asarray(array, dtype=float)
    elif array.dtype.kind in "iub":
        if array.dtype.kind == "b":
            raise ShapeError(f"{name} must hold numbers, not booleans")
        array = array.astype(float)
    elif array.dtype.kind == "f":
        array = array.astype(float, copy=True)
    else:
        raise ShapeError(f"{name} must hold real numbers, got dtype {array.dtype}")
    if array.ndim != ndim:
        raise ShapeError(f"{name} must be {ndim}-dimensional, got shape {array.shape}")
    if array.shape[0] < min_rows:
        raise ShapeError(f"{name} needs at least {min_rows} rows, got {array.shape[0]}")
    _check_finite(name, array)
    return array


def _check_finite(name: str, array: np.ndarray) -> None:
    if array.dtype == object:
        for v in array.ravel():
            if is_sympy(v) and (v.is_finite is False or v.is_extended_real is False):
                raise NonFiniteError(f"{name} must be finite real numbers, got {v}")
        return
    if not np.all(np.isfinite(array)):
        bad = np.argwhere(~np.isfinite(array))[0]
        raise NonFiniteError(f"{name} must be finite, got {array[tuple(bad)]} at index {tuple(int(i) for i in bad)}")


def as_parameters(name: str, t: Any, low: float, high: float) -> tuple[np.ndarray, bool]:
    """A 1-D float array of parameters in ``[low, high]`` and whether ``t`` was a scalar."""
    try:
        array = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise ParameterRangeError(f"{name} must be a real number or an array of them, got {shown(t)}") from None
    scalar = array.ndim == 0
    flat = array.reshape(-1)
    if not np.all(np.isfinite(flat)):
        raise NonFiniteError(f"{name} must be finite, got {flat[~np.isfinite(flat)][0]}")
    if flat.size and (flat.min() < low or flat.max() > high):
        bad = flat[(flat < low) | (flat > high)][0]
        raise ParameterRangeError(f"{name} must lie in [{low}, {high}] (the curve's domain), got {bad}")
    return flat, scalar


def relative_tolerance(name: str, value: Any, high: float, meaning: str = "relative") -> float:
    """``value`` as a float in the open interval ``(0, high)``: the one check of every relative tolerance
    (``to_native``'s ``tol``, ``rbcad check`` and ``rbcad convert``'s ``--tol``, ``classify_conic``'s ``tol``)."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if isinstance(value, bool) or not (math.isfinite(number) and 0 < number < high):
        raise ParameterRangeError(f"{name} must lie in (0, {high:g}) ({meaning}), got {shown(value)}")
    return number


def finite_float(name: str, value: Any) -> float:
    """``value`` as a finite float, or an rbcad error naming ``name``."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ParameterRangeError(f"{name} must be a real number, got {shown(value)}") from None
    if not math.isfinite(number):
        raise NonFiniteError(f"{name} must be finite, got {shown(value)}")
    return number


def positive_float(name: str, value: Any) -> float:
    """``value`` as a finite float > 0 (the one positivity check of every size: radii, heights, tolerances)."""
    number = finite_float(name, value)
    if number <= 0:
        raise ParameterRangeError(f"{name} must be > 0, got {shown(value)}")
    return number


def model_length(name: str, value: Any) -> float:
    """A length handed to OpenCascade (mm): a finite float in [MODEL_LENGTH_MIN, MODEL_LENGTH_MAX] (:mod:`rbcad.constants` says why)."""
    from rbcad.constants import MODEL_LENGTH_MAX, MODEL_LENGTH_MIN

    number = positive_float(name, value)
    if not MODEL_LENGTH_MIN <= number <= MODEL_LENGTH_MAX:
        raise ParameterRangeError(
            f"{name} must lie in [{MODEL_LENGTH_MIN:g}, {MODEL_LENGTH_MAX:g}] mm (OpenCascade works to 1e-7 mm), got {shown(value)}"
        )
    return number


def model_reach(name: str, center: Any, extent: float) -> np.ndarray:
    """``center`` (a 3-vector) of a shape ``extent`` mm in size, when the shape stays within MODEL_LENGTH_MAX of the origin."""
    from rbcad.constants import MODEL_LENGTH_MAX

    point = vector(name, center, 3)
    reach = float(np.max(np.abs(point))) + extent
    if not reach <= MODEL_LENGTH_MAX:
        raise ParameterRangeError(
            f"{name} {tuple(float(v) for v in point)} puts the shape {reach:.9g} mm from the origin; it must stay within "
            f"{MODEL_LENGTH_MAX:g} mm (float64 holds it to OpenCascade's 1e-7 mm there)"
        )
    return point


def positive_number(name: str, value: Any) -> Any:
    """Like :func:`positive_float`, but a Fraction or sympy number stays exact (and an integer stays an int)."""
    if demands_exact(value):
        if not value > 0:
            raise ParameterRangeError(f"{name} must be > 0, got {value}")
        return value
    number = positive_float(name, value)
    return int(number) if isinstance(value, (int, np.integer)) and not isinstance(value, bool) else number


def vector(name: str, value: Any, size: int) -> np.ndarray:
    """``value`` as a finite float array of ``size`` entries, or an rbcad error naming ``name``."""
    array = np.asarray(as_rows(name, value, ndim=1), dtype=float)
    if array.shape != (size,):
        raise ShapeError(f"{name} must be a {size}-vector, got {array.shape[0]} entries")
    return array


def degree(name: str, value: Any) -> int:
    """``value`` as a degree rbcad makes: an int in [:data:`~rbcad.constants.MIN_DEGREE`,
    :data:`~rbcad.constants.MAX_DEGREE`], or an rbcad error naming ``name``."""
    return integer(name, value, MIN_DEGREE, MAX_DEGREE)


def integer(name: str, value: Any, low: int, high: int | None = None) -> int:
    """``value`` as an int in ``[low, high]`` (``high=None``: no upper bound)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ParameterRangeError(f"{name} must be an integer, got {shown(value)}")
    number = int(value)
    if high is None and number < low:
        raise ParameterRangeError(f"{name} must be >= {low}, got {number}")
    if high is not None and not low <= number <= high:
        raise ParameterRangeError(f"{name} must lie in [{low}, {high}], got {number}")
    return number


def true_or_false(name: str, value: Any) -> bool:
    """``value`` as a bool (``True``/``False``, numpy's too), or an rbcad error naming ``name``: a string or a number
    is not taken for one (``"no"`` would be true)."""
    if not isinstance(value, (bool, np.bool_)):
        raise ParameterRangeError(f"{name} must be True or False, got {shown(value)}")
    return bool(value)


def as_knots(name: str, values: Any) -> np.ndarray:
    """A finite, non-decreasing 1-D knot array (float64, or exact object)."""
    try:
        array = as_rows(name, values, ndim=1, min_rows=2)
    except (ShapeError, NonFiniteError) as exc:
        raise KnotVectorError(str(exc)) from None
    steps = array[1:] - array[:-1]
    decreasing = [i for i, step in enumerate(steps) if step < 0]
    if decreasing:
        i = decreasing[0]
        raise KnotVectorError(f"{name} must be non-decreasing, but {name}[{i}] = {array[i]} > {name}[{i + 1}] = {array[i + 1]}")
    return array


def direction_knots(name: str, values: Any, degree: int, count: int) -> np.ndarray:
    """The read-only float knot vector of one direction of a tensor-product spline of ``count`` rows of ``degree``:
    ``count + degree + 1`` non-decreasing knots, a domain of positive length, no interior knot more than ``degree`` times."""
    from rbcad._hazmat.bspline import distinct

    u = np.asarray(as_knots(name, values), dtype=float)
    if u.shape[0] != count + degree + 1:
        raise KnotVectorError(
            f"{name} must have {count} + {degree} + 1 = {count + degree + 1} entries for {count} rows of degree {degree}, got {u.shape[0]}"
        )
    if not u[degree] < u[count]:
        raise KnotVectorError(f"{name}: the domain [{u[degree]}, {u[count]}] must have positive length")
    values_, counts = distinct(u[degree + 1 : count])
    for value, repeated in zip(values_, counts, strict=True):
        if u[degree] < value < u[count] and repeated > degree:
            raise KnotVectorError(f"{name}: the interior knot {value} is repeated {repeated} times, more than the degree {degree}")
    u.setflags(write=False)
    return u
