"""Test helpers: tolerances in ulps."""

from __future__ import annotations

import numpy as np


def ulps(a: np.ndarray, b: np.ndarray, scale: float) -> float:
    """``max|a - b|`` in units of the float64 spacing at ``scale``."""
    diff = np.max(np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float)))
    return float(diff / np.spacing(float(scale)))
