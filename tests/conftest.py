"""Hypothesis profiles and the test tiers.

Profiles: ``ci`` (60 examples a property, derandomized, reproducible) when ``CI`` is set (``.ci/run`` sets it);
``fast`` (a sixth of them, random) for ``scripts/test --fast``, chosen by ``HYPOTHESIS_PROFILE=fast``; else ``dev``
(a third, random: a developer's run, which new random examples keep exploring).
A test that sets its own ``max_examples`` takes :func:`tests.helpers.examples` of it, which the profile scales.

Tiers (markers registered in ``pyproject.toml``): ``slow`` (seconds per test and more: whole STEP samples
converted and verified, the crash corpus, fuzzing), ``cli`` (the command in a fresh interpreter), ``corpus``
(real files of other CAD systems, tests/data).  ``scripts/test --fast`` runs the rest, in parallel; the plain
``scripts/test`` (CI) runs everything in both environments but two kinds of test it runs in ``.venv`` only
(``RBCAD_ONCE_DONE=1`` deselects them in the second): the ``pure`` modules (:mod:`tests.tiers`: they reach no
OpenCascade and no CAD library, so the OCP version cannot change them) and the ``once`` ones (rbcad's own
command-line and file handling: argument checks before any work, atomic writes, folder batches; each module says
why).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

from tests.tiers import is_pure

settings.register_profile("ci", max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("fast", max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE") or ("ci" if os.environ.get("CI") else "dev"))


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark the tests of pure modules ``pure``; with ``RBCAD_ONCE_DONE=1``, deselect them and the ``once`` tests; with
    ``RBCAD_SECOND_ELSEWHERE=1`` (the first environment of scripts/test, the second running beside it), the ``second``
    tests: each OCP-independent test runs in one environment, chosen so that the two take about as long."""
    for item in items:
        if is_pure(Path(item.path)):
            item.add_marker(pytest.mark.pure)
        if item.get_closest_marker("second") and (item.get_closest_marker("pure") or item.get_closest_marker("once")):
            raise pytest.UsageError(f"{item.nodeid} is 'second' and 'pure' or 'once': scripts/test would run it in neither environment")
    if os.environ.get("RBCAD_SECOND_ELSEWHERE") == "1":
        elsewhere = [item for item in items if item.get_closest_marker("second")]
        if elsewhere:
            config.hook.pytest_deselected(items=elsewhere)
            items[:] = [item for item in items if item not in elsewhere]
    if os.environ.get("RBCAD_ONCE_DONE") == "1":
        done = [item for item in items if item.get_closest_marker("pure") or item.get_closest_marker("once")]
        if done:
            config.hook.pytest_deselected(items=done)
            items[:] = [item for item in items if item not in done]
