"""Exceptions raised by rbcad.

Every error rbcad raises derives from :class:`RbcadError`, itself a
:class:`ValueError`, so ``except ValueError`` keeps working for callers that do
not know rbcad.  Each message names the offending parameter, the value received
and the range or form that is allowed.
"""

from __future__ import annotations

__all__ = [
    "RbcadError",
    "ShapeError",
    "NonFiniteError",
    "ParameterRangeError",
    "NonPositiveWeightError",
    "ZeroDenominatorError",
    "KnotVectorError",
    "NotPlanarError",
    "OpenCascadeError",
    "StepError",
    "WriteError",
    "ConversionError",
]


class RbcadError(ValueError):
    """Base class of every rbcad error."""


class ShapeError(RbcadError):
    """An array has the wrong number of dimensions or the wrong length."""


class NonFiniteError(RbcadError):
    """An input contains NaN or an infinity where finite numbers are required."""


class ParameterRangeError(RbcadError):
    """A scalar parameter lies outside its valid range (the message gives the range)."""


class NonPositiveWeightError(RbcadError):
    """A weight (or a denominator) is zero or negative where positivity is required."""


class ZeroDenominatorError(NonPositiveWeightError):
    """The denominator W(t) of a rational curve vanishes where a point is asked.

    At such a parameter the curve passes through a point at infinity, so no
    Euclidean point (nor derivative) exists there.
    """


class KnotVectorError(RbcadError):
    """A knot vector is not finite, not non-decreasing, has the wrong length or
    a multiplicity that is not allowed."""


class OpenCascadeError(RbcadError):
    """OpenCascade refused an operation; the message says which and with what input."""


class StepError(RbcadError):
    """A STEP file could not be written or read (missing folder, not STEP, truncated, ...)."""


class NotPlanarError(RbcadError):
    """A curve that must lie in a plane (to bound a face, to be a circle) does not."""


class WriteError(RbcadError):
    """A file could not be written; the message names the path the caller gave and the reason.

    ``path`` is that path and ``errno`` the operating system's error number
    (``None`` when the refusal is rbcad's own, e.g. a block device).
    """

    def __init__(self, message: str, *, path: str | None = None, errno: int | None = None) -> None:
        super().__init__(message)
        self.path = path
        self.errno = errno


class ConversionError(RbcadError):
    """A converted shape failed its verification against the input (not valid, a face's area or volume changed, a
    face lost): nothing is returned or written.  ``face`` is the index of the face named in the message (in
    ``TopExp_Explorer`` order), or None when the shape as a whole is at fault; ``detail`` is what is wrong with it
    (the message without the name, for callers that name the face their own way, e.g. by its STEP ``#id``)."""

    def __init__(self, message: str, face: int | None = None, detail: str = "") -> None:
        super().__init__(message)
        self.face = face
        self.detail = detail or message
