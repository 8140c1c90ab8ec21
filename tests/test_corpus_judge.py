"""The corpus run's judge (scripts/corpus.py): what it calls an invalid result reported as success.

The judge compares plain OpenCascade's measurement of an output with that of its input; these are its rules on
measurements written out by hand (no OpenCascade needed), each a case the corpus run met.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest


@pytest.fixture(scope="module")
def corpus() -> ModuleType:
    path = Path(__file__).resolve().parents[1] / "scripts" / "corpus.py"
    spec = importlib.util.spec_from_file_location("corpus_script", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["corpus_script"] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def _measure(**values: Any) -> dict[str, Any]:
    measured = {"valid": True, "faces": 12, "solids": 0, "volume": 100.0, "area": 50.0}
    measured.update(values)
    return measured


def test_an_open_model_is_judged_by_its_area_not_by_its_origin_dependent_volume(corpus: ModuleType) -> None:
    """OpenCascade's "volume" of open shells moves with the origin; the area of the same faces does not."""
    source = _measure(volume_adaptive=100.0, area_adaptive=50.0)
    moved_volume = _measure(volume_adaptive=100.0 * (1 + 3.8e-6), area_adaptive=50.0 * (1 + 1e-12))
    changes, reasons = corpus.judge(source, moved_volume)
    assert reasons == []
    assert changes["volume_measure"] == "adaptive area"
    assert changes["volume_change"] == pytest.approx(1e-12, rel=1e-3)
    moved_area = _measure(volume_adaptive=100.0, area_adaptive=50.0 * (1 + 2e-6))
    assert corpus.judge(source, moved_area)[1] == ["area changed by 2.0e-06"]


def test_a_solid_is_still_judged_by_its_volume(corpus: ModuleType) -> None:
    source = _measure(solids=1, volume_adaptive=100.0, area_adaptive=50.0)
    output = _measure(solids=1, volume_adaptive=100.0 * (1 + 2e-6), area_adaptive=50.0)
    changes, reasons = corpus.judge(source, output)
    assert changes["volume_measure"] == "adaptive"
    assert reasons == ["volume changed by 2.0e-06"]


def test_an_input_measured_before_areas_were_falls_back_to_the_volume(corpus: ModuleType) -> None:
    source = {k: v for k, v in _measure(volume_adaptive=100.0).items() if k != "area"}
    changes, reasons = corpus.judge(source, _measure(volume_adaptive=100.0 * (1 + 2e-6)))
    assert changes["volume_measure"] == "adaptive" and reasons == ["volume changed by 2.0e-06"]


def test_a_lost_face_or_an_invalid_output_is_named(corpus: ModuleType) -> None:
    reasons = corpus.judge(_measure(), _measure(faces=11, valid=False))[1]
    assert reasons == ["invalid output (BRepCheck) from a valid input", "faces 12 -> 11"]


def test_a_solid_shared_by_two_products_written_once_per_product_is_listed_not_invalid(corpus: ModuleType) -> None:
    # trj10_ap209-eb.stp: one solid of 115 faces used by two products at one place (docs/opencascade.md §38); the
    # writer writes it once per product, which reads back as two solids, every use whole
    source = _measure(faces=115, solids=1, face_uses=230, solid_uses=2)
    output = _measure(faces=230, solids=2, face_uses=230, solid_uses=2)
    changes, reasons = corpus.judge(source, output)
    assert reasons == [] and changes["unshared"] == ["faces 115 -> 230", "solids 1 -> 2"]


@pytest.mark.parametrize(
    ("source", "output"),
    [
        ({"faces": 115, "face_uses": 230}, {"faces": 229, "face_uses": 229}),  # a use lost
        ({"faces": 115, "face_uses": 230}, {"faces": 114, "face_uses": 230}),  # fewer distinct faces: merged or lost
        ({"faces": 115}, {"faces": 230, "face_uses": 230}),  # an input measured before uses were: the old rule
    ],
)
def test_other_face_counts_stay_invalid(corpus: ModuleType, source: dict[str, Any], output: dict[str, Any]) -> None:
    reasons = corpus.judge(_measure(**source), _measure(**output))[1]
    assert reasons == [f"faces {source['faces']} -> {output['faces']}"]


@pytest.mark.parametrize(
    ("report", "claims"),
    [
        # a single cylinder wall (trj7_c2-tu-203.stp): rbcad's volume 0 -> -3.4e-12 mm^3 beside an area of 5067 mm^2
        ({"volume_before": 0.0, "volume_after": -3.44e-12, "area_before": 5067.07, "area_after": 5067.07}, 0),
        ({"volume_before": 0.0, "volume_after": -3.44e-2, "area_before": 5067.07, "area_after": 5067.07}, 1),
        ({"volume_before": 0.0, "volume_after": 1e-30}, 1),  # no area to scale by: any change is one
        ({"volume_before": 10.0, "volume_after": 10.0, "area_before": 5.0, "area_after": 5.0 * (1 + 2e-6)}, 1),
        ({"volume_before": 10.0, "volume_after": 10.0 * (1 + 1e-12), "area_before": 5.0, "area_after": 5.0}, 0),
        ({"valid_before": True, "valid_after": False}, 1),
    ],
)
def test_rbcads_own_report_against_its_exit_code(corpus: ModuleType, report: dict[str, Any], claims: int) -> None:
    assert len(corpus.own_claims(report)) == claims


def test_an_open_model_whose_input_opencascade_cannot_measure_is_unverified(corpus: ModuleType) -> None:
    """trj5_k1-ec-214.stp: OpenCascade's plain and adaptive areas of the input, 9.05534 and 9.05877 mm^2."""
    source = _measure(area=9.055343826935502, area_adaptive=9.058774327310626)
    changes, reasons = corpus.judge(source, _measure(area=9.05528814270953, area_adaptive=9.055171846431126))
    assert reasons == [] and "differ by 3.8e-04" in changes["unverified_why"]
    far = corpus.judge(source, _measure(area=9.055343826935502 * 1.01, area_adaptive=9.058774327310626 * 1.01))
    assert far[1] == ["area changed by 1.0e-02"]  # beyond twice the input's uncertainty: judged
    fewer = _measure(faces=11, area=9.05528814270953, area_adaptive=9.055171846431126)
    assert corpus.judge(source, fewer)[1] == ["faces 12 -> 11"]  # what it can still tell


def test_a_change_within_the_inputs_own_volume_uncertainty_is_unverified(corpus: ModuleType) -> None:
    """trj3_s1-id-203.stp: the input's adaptive and Gauss-Kronrod volumes 935017.19 and 935019.69 (2.7e-6 apart)."""
    source = _measure(solids=11, volume_adaptive=935017.1912160848, volume_gk=935019.6886304981)
    why = corpus.unmeasurable("volume", source, "volume_adaptive", "volume_gk", 4.1e-6)
    assert why is not None and "differ by 2.7e-06" in why
    assert corpus.unmeasurable("volume", source, "volume_adaptive", "volume_gk", 1e-3) is None
    agreed = _measure(solids=11, volume_adaptive=935017.0, volume_gk=935017.0 * (1 + 1e-9))
    assert corpus.unmeasurable("volume", agreed, "volume_adaptive", "volume_gk", 4.1e-6) is None
    assert corpus.unmeasurable("volume", source, "volume_adaptive", "volume_gk", 1e-7) is None  # unchanged: judged


def test_an_open_model_may_agree_with_its_inputs_nurbs_convert_copy(corpus: ModuleType) -> None:
    """trj4_k1_top-tc-214.stp: OpenCascade's adaptive area of the input 5841.67163, of its NurbsConvert copy (and of
    rbcad's output, and rbcad's span by span) 5841.66403."""
    source = _measure(area=5841.674799779197, area_adaptive=5841.671633992704, area_adaptive_nurbs=5841.664032538)
    changes, reasons = corpus.judge(source, _measure(area=5841.6742384571235, area_adaptive=5841.664032538582))
    assert reasons == [] and changes["volume_change"] < 1e-12


def test_the_xcaf_reading_judges_where_the_plain_reader_got_the_inputs_solids_wrong(corpus: ModuleType) -> None:
    """Inductor_Wurth-HCI-1350.stp: the plain reader gives the input every solid twice (574 faces, 6 solids; the
    XCAF reader and the output 287, 3); read by the XCAF reader, only the volume moved, and that is then judged (by the
    Gauss-Kronrod third opinion).  A face lost in both readings stays invalid, and a plain reading that found only a
    volume change is judged as it was."""
    plain = ["faces 574 -> 287", "solids 6 -> 3", "volume changed by 4.9e-01"]
    assert corpus.second_reading_judges(plain, ["volume changed by 1.0e-06"])
    assert not corpus.second_reading_judges(plain, ["faces 287 -> 286", "volume changed by 1.0e-03"])
    assert not corpus.second_reading_judges(["volume changed by 2.0e-06"], ["volume changed by 1.0e-06"])
    assert not corpus.second_reading_judges(plain, [])  # nothing against the output: plain_reader_only, as before


def test_an_adaptive_change_without_a_third_opinion_is_judged_against_the_inputs_uncertainty(corpus: ModuleType) -> None:
    """kicad/Inductor_Wurth-HCI-1350.stp as exact degree-3 NURBS read by XCAF: the input's adaptive and Gauss-Kronrod
    volumes 664.04409 and 664.04332 (1.2e-6 apart), the output's adaptive one +1.0e-6; the output's Gauss-Kronrod
    volume (296 s) not measured."""
    source = _measure(solids=3, volume_adaptive=664.0440864344354, volume_gk=664.04331941222)
    why = corpus.judged_by_third_opinion(source, 1.0025499759133462e-06, None)
    assert why is not None and "differ by 1.2e-06" in why
    assert corpus.judged_by_third_opinion(source, 1.0e-4, None) is None  # beyond the uncertainty: it stands
    assert corpus.judged_by_third_opinion(source, 1.0e-4, 9e-14) == ""  # Gauss-Kronrod unchanged
    assert corpus.judged_by_third_opinion(source, 1.0e-4, 1.0e-4) is None
