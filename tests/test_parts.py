"""Real parts from rbcad circles beside their native twins (examples/build123d_parts.py, examples/cadquery_parts.py).

Each part must be valid, have the twin's face count, and have OpenCascade's own volume (build123d ``.volume``,
CadQuery ``.Volume()``: BRepGProp without eps) within 1e-12 of the twin's — the issue's bound; measured
<= 1.1e-15.  Where OpenCascade approximates (fillets and chamfers on B-spline edges, the offset face of a
shell) the bound is 1e-8, measured 2.5e-9 (fillet), 2.0e-10 (chamfer), 9.6e-10 (shell, build123d) and
4.1e-11 (shell, CadQuery): the geometry stays exact (the shell's inner face is an offset surface, 8 +- 1e-14
from the axis circle), OpenCascade's integration of those faces is what differs.  Every part is written to
STEP, read back, and must still be valid with the same volume (1e-12).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from tests.helpers import gmsh_volumes

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "examples"))

EXACT = {
    "flange": math.pi * (50**2 - 6 * 5**2 - 15**2) * 10,
    "slot_plate": (100 * 60 - (40 * 12 + math.pi * 6**2)) * 8,
    "pulley": math.pi * (40**2 - 10**2) * 20 - 2 * math.pi * (40 - 4 * 5 / (3 * math.pi)) * (math.pi * 5**2 / 2),
    "bent_pipe": math.pi * (10**2 - 8**2) * 40 * math.pi / 2,
}
#: Relative bound on OpenCascade's volume against the twin's: 1e-12, or 1e-8 where OpenCascade approximates.
BOUND = {"flange": 1e-12, "slot_plate": 1e-12, "pulley": 1e-12, "bent_pipe": 1e-8}


def _round_trip(shape: Any, tmp_path: Path, valid: Callable[[Any], bool], volume: Callable[[Any], float]) -> tuple[bool, float]:
    from rbcad.occ.step import export_step, import_step

    path = export_step({"part": shape}, tmp_path / "part.step")
    again = import_step(path)[0].shape
    return valid(again), volume(again)


@pytest.mark.parametrize("name", EXACT)
def test_build123d_part_equals_its_native_twin(name: str, tmp_path: Path) -> None:
    pytest.importorskip("build123d")
    import build123d_parts as parts
    from build123d import Solid

    ours, twin = getattr(parts, name)(), getattr(parts, name)(native=True)
    assert ours.is_valid and len(ours.faces()) == len(twin.faces())
    assert abs(ours.volume - twin.volume) / twin.volume <= BOUND[name]
    assert abs(twin.volume - EXACT[name]) / EXACT[name] <= 1e-12
    valid, volume = _round_trip(ours, tmp_path, lambda s: Solid(s).is_valid, lambda s: Solid(s).volume)
    assert valid and abs(volume - ours.volume) / ours.volume <= 1e-12


@pytest.mark.parametrize("fillet_radius, chamfer_length", [(2.0, 0.0), (0.0, 1.0), (2.0, 1.0)])
def test_build123d_flange_with_fillet_and_chamfer(fillet_radius: float, chamfer_length: float, tmp_path: Path) -> None:
    pytest.importorskip("build123d")
    import build123d_parts as parts
    from build123d import Solid

    ours = parts.flange(fillet_radius=fillet_radius, chamfer_length=chamfer_length)
    twin = parts.flange(native=True, fillet_radius=fillet_radius, chamfer_length=chamfer_length)
    assert ours.is_valid and len(ours.faces()) == len(twin.faces())
    assert abs(ours.volume - twin.volume) / twin.volume <= 1e-8
    valid, volume = _round_trip(ours, tmp_path, lambda s: Solid(s).is_valid, lambda s: Solid(s).volume)
    assert valid and abs(volume - ours.volume) / ours.volume <= 1e-12


@pytest.mark.parametrize("name", EXACT)
def test_cadquery_part_equals_its_native_twin(name: str, tmp_path: Path) -> None:
    cq = pytest.importorskip("cadquery")
    import cadquery_parts as parts

    ours, twin = getattr(parts, name)(), getattr(parts, name)(native=True)
    assert ours.isValid() and len(ours.Faces()) == len(twin.Faces())
    assert abs(ours.Volume() - twin.Volume()) / twin.Volume() <= BOUND[name]
    assert abs(twin.Volume() - EXACT[name]) / EXACT[name] <= 1e-12
    valid, volume = _round_trip(ours, tmp_path, lambda s: cq.Shape.cast(s).isValid(), lambda s: cq.Shape.cast(s).Volume())
    assert valid and abs(volume - ours.Volume()) / ours.Volume() <= 1e-12


@pytest.mark.parametrize("fillet_radius, chamfer_length", [(2.0, 0.0), (0.0, 1.0)])
def test_cadquery_flange_with_fillet_and_chamfer(fillet_radius: float, chamfer_length: float) -> None:
    pytest.importorskip("cadquery")
    import cadquery_parts as parts

    ours = parts.flange(fillet_radius=fillet_radius, chamfer_length=chamfer_length)
    twin = parts.flange(native=True, fillet_radius=fillet_radius, chamfer_length=chamfer_length)
    assert ours.isValid() and len(ours.Faces()) == len(twin.Faces())
    assert abs(ours.Volume() - twin.Volume()) / twin.Volume() <= 1e-8


#: The hub flange (issue 23's): OpenCascade's volume of the rbcad part against the twin's, measured 8.34e-10 in both
#: libraries (was 1.8e-8 in CadQuery before its booleans and ``cutThruAll`` ran on twins, docs/opencascade.md §48): the
#: fillet's and the chamfer's faces are OpenCascade's approximations on B-spline faces; issue 23's bound for those.
HUB_FLANGE_BOUND = 1e-9
#: Its faces, rbcad's against the twin's: 14 both (the bore was two faces where the plate and the hub meet, §41, until
#: the fuse on twins wrote both coaxial cylinders back as one surface, which the unifier merges).
HUB_FLANGE_FACES = {"build123d": (14, 14), "cadquery": (14, 14)}


def test_build123d_hub_flange_is_valid_and_its_native_twin_within_the_fillets_bound(tmp_path: Path) -> None:
    pytest.importorskip("build123d")
    import build123d_parts as parts
    from build123d import Solid

    ours, twin = parts.hub_flange(), parts.hub_flange(native=True)
    assert ours.is_valid and twin.is_valid
    assert abs(ours.volume - twin.volume) / twin.volume <= HUB_FLANGE_BOUND
    assert (len(ours.faces()), len(twin.faces())) == HUB_FLANGE_FACES["build123d"]
    valid, volume = _round_trip(ours, tmp_path, lambda s: Solid(s).is_valid, lambda s: Solid(s).volume)
    assert valid and abs(volume - ours.volume) / ours.volume <= 1e-12


def test_cadquery_hub_flange_is_valid_and_its_native_twin_within_the_fillets_bound(tmp_path: Path) -> None:
    cq = pytest.importorskip("cadquery")
    import cadquery_parts as parts

    ours, twin = parts.hub_flange(), parts.hub_flange(native=True)
    assert ours.isValid() and twin.isValid()
    assert abs(ours.Volume() - twin.Volume()) / twin.Volume() <= HUB_FLANGE_BOUND
    assert (len(ours.Faces()), len(twin.Faces())) == HUB_FLANGE_FACES["cadquery"]
    valid, volume = _round_trip(ours, tmp_path, lambda s: cq.Shape.cast(s).isValid(), lambda s: cq.Shape.cast(s).Volume())
    assert valid and abs(volume - ours.Volume()) / ours.Volume() <= 1e-12


@pytest.mark.parametrize("name", EXACT)
def test_gmsh_reads_the_written_part_with_the_exact_volume(name: str, tmp_path: Path) -> None:
    """A second reader: gmsh (its own OpenCascade build) imports the STEP file rbcad wrote and measures the same
    volume as the exact one (1e-12; the shelled pipe 1e-8, as OpenCascade's own) — before the representation
    policy, gmsh measured the default extruded disc 3.0e-3 off."""
    pytest.importorskip("build123d")
    gmsh = pytest.importorskip("gmsh")
    import build123d_parts as parts

    from rbcad.occ.step import export_step

    path = export_step({name: getattr(parts, name)()}, tmp_path / f"{name}.step")
    (measured,) = gmsh_volumes(gmsh, path)
    assert abs(measured - EXACT[name]) / EXACT[name] <= BOUND[name]
