"""The rbcad command, run as a user runs it (a subprocess)."""

import subprocess
import sys

import pytest

import rbcad

pytestmark = pytest.mark.cli


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "rbcad.cli", *args], capture_output=True, text=True)


def test_version() -> None:
    out = run("--version")
    assert out.returncode == 0 and out.stdout.strip() == f"rbcad {rbcad.__version__}"


def test_selfcheck_prints_a_table_and_passes() -> None:
    out = run("selfcheck", "--samples", "2001")
    assert out.returncode == 0, out.stdout + out.stderr
    assert "7 passed, 0 failed" in out.stdout
    assert "quadratic circle spline" in out.stdout


def test_no_command_is_bad_input() -> None:
    out = run()
    assert out.returncode == 2 and "usage" in out.stdout


def test_bad_option_value_is_exit_2_without_traceback() -> None:
    out = run("selfcheck", "--samples", "many")
    assert out.returncode == 2 and "Traceback" not in out.stderr


def test_too_few_samples_is_an_rbcad_error_exit_2() -> None:
    out = run("selfcheck", "--samples", "1")
    assert out.returncode == 2 and "samples must lie in [101, 2000001]" in out.stderr and "Traceback" not in out.stderr


def test_the_progress_label_never_cuts_a_word() -> None:
    from rbcad.cli.progress import short_label

    assert short_label("models/as1-oc-214.stp") == "models/as1-oc-214.stp"
    assert short_label("/a/very/long/folder/name/for/the/models/as1-oc-214.stp") == "…/as1-oc-214.stp"
    long = "Connector_PinHeader_2.54mm_PinHeader_2x20_P2.54mm_Vertical_SMD.step"
    shown = short_label("kicad/" + long)
    assert len(shown) <= 40 and shown.endswith("…") and long.startswith(shown[:-1]) and long[len(shown) - 1] in " -_."
