"""Values that the library and the command share, each defined once.

* :data:`CHECK_TOLERANCE` — ``rbcad check``'s relative tolerance for "an exact
  circle": exporters print 11–12 significant digits, so exact circles read back
  from real files deviate by up to ~1e-10 of their radius; 1e-9 keeps a factor
  10 of margin and is still far below any modelling tolerance.
* :data:`NEAR_TOLERANCE` — below it (and above the first) a curve is a
  "near-circle".
* :data:`CHECK_SCHEMA_VERSION` — version of the JSON document of
  ``rbcad check --json`` (schema in :mod:`rbcad.cli.main`).
* :data:`CHECK_TIMEOUT`, :data:`CHECK_MEMORY_MB` — the wall-clock limit (s) and the address-space limit
  (MiB) of the child process that reads one file for ``rbcad check``: OpenCascade's reader can hang on a
  hostile number (``5.E999``) or grow without bound; reading and classifying the CAx-IF sample takes
  1.1 s and 280 MB resident (700 MB of address space, mostly OpenCascade's libraries).
* :data:`CONVERT_TIMEOUT`, :data:`CONVERT_MEMORY_MB` — the same limits for the child that converts (or exports)
  one file of a folder (``rbcad convert IN_DIR OUT_DIR``): a conversion reads, converts, verifies, writes and
  reads back, so it is given twice the time and memory of a check (KiCad models as typed: 15–200 s on a busy
  2-core machine).
* :data:`MODEL_LENGTH_MIN`, :data:`MODEL_LENGTH_MAX` — the lengths (mm) a shape handed to OpenCascade may
  have, and how far from the origin it may reach. OpenCascade works to an absolute tolerance of
  ``Precision::Confusion()`` = 1e-7 mm (vertices, edges, distances): a radius of 1e-5 mm is already
  measured 0.9 % off by its own distance tool, 1e-4 mm is right to 3e-15 (measured), so lengths start at
  1000 × that tolerance. A point 1e7 mm (10 km) from the origin is known to float64's spacing 1.9e-9 mm,
  50 × below the tolerance; beyond ~4.5e8 mm the spacing exceeds it, and BRepCheck already rejects a
  cylinder of radius 1 and height 1e9 (measured), so the model ends at 1e7 mm.
* :data:`SOLID_KINDS` — the solids ``rbcad build --solid`` makes.
* :data:`DEFAULT_DEGREE` — the degree of a circle or arc when none is asked
  (build123d and CadQuery objects, ``rbcad build circle``): 8, the lowest degree
  whose one-edge circle OpenCascade's own integrators measure to ~1e-16 (degree 6:
  ~7e-14, degree 4-5: ~1e-10, degree 2-3: ~3e-3; :mod:`rbcad.occ.representation`),
  with all weights positive and 10 poles in the measurable representation.
* :data:`MIN_DEGREE`, :data:`MAX_DEGREE` — the degrees rbcad makes circles, arcs and whole models of: 2 (the
  quadratic arcs of the NURBS Book) to 12 (the optimal parametrizations are tabulated to degree 12).
"""

from __future__ import annotations

__all__ = [
    "MIN_DEGREE",
    "MAX_DEGREE",
    "CHECK_TOLERANCE",
    "NEAR_TOLERANCE",
    "CHECK_SCHEMA_VERSION",
    "CHECK_TIMEOUT",
    "CHECK_MEMORY_MB",
    "CONVERT_TIMEOUT",
    "CONVERT_MEMORY_MB",
    "MODEL_LENGTH_MIN",
    "MODEL_LENGTH_MAX",
    "SOLID_KINDS",
    "DEFAULT_DEGREE",
    "STEP_SUFFIXES",
    "SELFCHECK_SAMPLES",
]

CHECK_TOLERANCE = 1e-9
NEAR_TOLERANCE = 1e-3
CHECK_SCHEMA_VERSION = 1
CHECK_TIMEOUT = 300.0
CHECK_MEMORY_MB = 2048
CONVERT_TIMEOUT = 2 * CHECK_TIMEOUT
CONVERT_MEMORY_MB = 2 * CHECK_MEMORY_MB
MODEL_LENGTH_MIN = 1e-4
MODEL_LENGTH_MAX = 1e7
SOLID_KINDS = ("extrude", "revolve", "torus", "nurbs-cylinder", "nurbs-sphere", "nurbs-torus", "nurbs-cone")
DEFAULT_DEGREE = 8
MIN_DEGREE = 2
MAX_DEGREE = 12
#: The suffixes of STEP files (any case) that folders are searched for and a STEP OUTPUT may have.
STEP_SUFFIXES = (".step", ".stp")
#: The parameters per curve ``rbcad selfcheck`` may sample: fewer than 101 leave no sample strictly inside the
#: quartic's domain; 2 000 001 make the command peak at 286 MB resident (:func:`rbcad.analysis.selfcheck.run_checks`).
SELFCHECK_SAMPLES = (101, 2_000_001)
