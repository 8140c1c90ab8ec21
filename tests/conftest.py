"""Hypothesis profiles and the test tiers.

Profiles: ``ci`` (derandomized, reproducible) when ``CI`` is set; ``fast`` (a sixth of the examples, random) for
``scripts/test --fast``, chosen by ``HYPOTHESIS_PROFILE=fast``; else ``dev`` (random, as many examples as ``ci``).
A test that sets its own ``max_examples`` takes :func:`tests.helpers.examples` of it, which the profile scales.

Tiers (markers registered in ``pyproject.toml``): ``slow`` (seconds per test and more: whole STEP samples
converted and verified, the crash corpus, fuzzing), ``cli`` (the command in a fresh interpreter), ``corpus``
(real files of other CAD systems, tests/data).  ``scripts/test --fast`` runs the rest, in parallel; the plain
``scripts/test`` (CI) runs everything in both environments.
"""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

settings.register_profile("ci", max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("fast", max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE") or ("ci" if os.environ.get("CI") else "dev"))
