"""Private numerical layer ("hazmat").

Functions here assume validated input: arrays of the right shape, finite,
sorted knots.  They do no checking and raise no rbcad errors; the public classes
(:mod:`rbcad.kernel.bezier`, :mod:`rbcad.kernel.bspline`) validate first and then call them.
Every function works on ``float64`` arrays and, where the maths is exact, on
``object`` arrays of :class:`fractions.Fraction` or sympy numbers.
"""
